"""A league run's worlds grow once a best fails the margin, and its search restarts when its best falls everywhere,
as ``ours`` does on the Nao (``optim/league/run.py``; real MuJoCo on the Booster T1)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from league_support import slow_squat

import nao_workbench.optim.league.run as league_run
from nao_workbench.optim.league.problem import LeagueProblem, LeagueProblemCfg
from nao_workbench.optim.league.run import LeagueRunCfg, run_league
from nao_workbench.optim.league.verdict import DEFAULT_CRITERIA
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.pd_replay import PDReplayEngine


@pytest.fixture(scope="module")
def t1() -> PDReplayEngine:
    engine = PDReplayEngine("booster-t1", nthread=2)
    yield engine
    engine.close()


CRITERIA = replace(DEFAULT_CRITERIA, margin_replays=10)  # the mechanics, not the margin's size, are tested here


def _record_optimizers(monkeypatch) -> list[tuple[np.ndarray, float, int]]:
    made: list[tuple[np.ndarray, float, int]] = []
    real = league_run.make_optimizer

    def make(name, start, sigma, **kw):
        made.append((np.array(start), float(sigma), kw["seed"]))
        return real(name, start, sigma, **kw)

    monkeypatch.setattr(league_run, "make_optimizer", make)
    return made


def test_the_worlds_grow_once_when_a_best_fails_the_margin(t1, monkeypatch):
    motion = slow_squat("booster-t1")
    cfg = LeagueRunCfg(problem=LeagueProblemCfg(worlds=2), evals=12, popsize=4, seed=1, sigma0=0.005, grow_worlds=5)
    real, calls = league_run.judge_commands, []

    def judged(problem, commands, criteria):
        out = real(problem, commands, criteria)
        calls.append(problem.worlds.size)
        if len(calls) == 1:  # the start: judged failing outright (no growth)
            out["result"] = replace(out["result"], success=False, nominal_success=False)
        elif len(calls) == 2:  # the first best: passes 1-3 nominally, fails the margin
            out["result"] = replace(out["result"], success=False)
        return out

    monkeypatch.setattr(league_run, "judge_commands", judged)
    made = _record_optimizers(monkeypatch)
    res = run_league(motion, cfg, engine=t1, criteria=CRITERIA)
    # grown once, at the first best's check, from 2 worlds to 5; every check after it runs with the 5
    assert res.grown_at is not None and res.grown_at["evals"] == 4 and res.meta["worlds"] == 5
    assert calls[:2] == [2, 2] and all(n == 5 for n in calls[2:])
    # the search goes on from that best, at the step size reached, with another seed
    assert [m[2] for m in made] == [1, 2] and not np.allclose(made[1][0], made[0][0]) and 0 < made[1][1] < 0.01
    assert res.meta["grown_at"] == res.grown_at and res.meta["cfg"]["grow_worlds"] == 5
    # off, the same run keeps its 2 worlds
    calls.clear()
    off = run_league(motion, replace(cfg, grow_worlds=0), engine=t1, criteria=CRITERIA)
    assert off.grown_at is None and off.meta["worlds"] == 2


def test_the_search_restarts_when_its_best_falls_in_every_world(t1, monkeypatch):
    made = _record_optimizers(monkeypatch)
    falling = slow_squat(
        "booster-t1", hip_pitch=-1.35
    )  # the T1 falls forward off it, in every world, whatever sigma 0.06 finds
    cfg = LeagueRunCfg(problem=LeagueProblemCfg(worlds=2), evals=12, popsize=4, seed=3, restart_after=1)
    res = run_league(falling, cfg, engine=t1, criteria=CRITERIA)
    assert all(g.best_stood == 0.0 for g in res.history)
    # a restart after each generation but the last: from the capture, at sigma0, seeds 1003 and 2003
    assert [r["evals"] for r in res.restarted_at] == [4, 8] and res.meta["restarted_at"] == list(res.restarted_at)
    x0 = LeagueProblem(falling, cfg.problem, engine=t1).x0()
    assert [(np.array_equal(m[0], x0), m[1], m[2]) for m in made] == [
        (True, 0.06, 3),
        (True, 0.06, 1003),
        (True, 0.06, 2003),
    ]
    # a best that stands somewhere never restarts
    made.clear()
    keeps = run_league(
        slow_squat("booster-t1"), replace(cfg, stop_at_success=False, sigma0=0.005), engine=t1, criteria=CRITERIA
    )
    assert keeps.restarted_at == () and all(g.best_stood > 0 for g in keeps.history) and len(made) == 1


def test_bad_growth_and_restart_settings_name_the_field():
    with pytest.raises(WorkbenchError, match=r"grow_worlds must be 0 \(off\) or an integer in 9..32"):
        LeagueRunCfg(grow_worlds=8)
    with pytest.raises(WorkbenchError, match="restart_after must be an integer within 0..1000"):
        LeagueRunCfg(restart_after=-1)
    # the worlds grow as ours' on the Nao; restarts are off: the Boosters' best falls everywhere for longer
    assert LeagueRunCfg().grow_worlds == 16 and LeagueRunCfg().restart_after == 0
