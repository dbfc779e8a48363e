"""Captures stabilised on the league's Booster T1 / K1 (``optim/league/``) and proven on the real RCSSServerMJ.

Fast: the episode equals what the exported agent plays, the perturbed and early-stopped replay, bad input; a run
ends at its first result that passes the whole test (its start, or a best found by the search), or spends its budget.
``slow``: ``nao-workbench league optimize`` on the catalogue's leg lift (CMU 13_29 22.9-24.75 s) on the T1 with a
small budget improves on the fit, judges the baselines, writes its folder; ``league verify`` plays it on the
server (skips with the set-up line without the server's venv) and states the sim-to-sim gap; ``league export``.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from league_support import slow_squat

import nao_workbench.optim.league.run as league_run
from nao_workbench.export.league import agent_trajectory, league_motion, read_league_motion
from nao_workbench.optim.league.episode import LeagueEpisodeCfg, episode_commands, episode_window
from nao_workbench.optim.league.problem import LeagueProblemCfg
from nao_workbench.optim.league.result import RESULT_JSON, read_result
from nao_workbench.optim.league.run import LeagueRunCfg, run_league
from nao_workbench.optim.league.verdict import DEFAULT_CRITERIA
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.league_server import SETUP_COMMAND, ServerNotInstalled, server_environment
from nao_workbench.sim.pd_replay import PDPerturbations, PDReplayEngine, booster, stand_trajectory
from nao_workbench.workbench.cli import main

LEG_LIFT = ("cmu/CMU_13_29.bvh", 22.9, 24.75)  # examples/paper-tables.toml's "leg"


@pytest.fixture(scope="module")
def t1() -> PDReplayEngine:
    engine = PDReplayEngine("booster-t1", nthread=2)
    yield engine
    engine.close()


def test_a_run_ends_at_its_first_success_or_spends_its_budget(t1, tmp_path, monkeypatch):
    motion = slow_squat("booster-t1")
    cfg = LeagueRunCfg(problem=LeagueProblemCfg(worlds=2), evals=8, popsize=4, seed=1)
    # the captured squat passes as it is: the start is the result, at 0 evaluations, as on the Nao
    res = run_league(motion, cfg, engine=t1, out=tmp_path / "start")
    assert res.ended_at_success and res.evals == 0 and res.verdict is not None and res.verdict.success
    assert (
        res.first_success is not None and res.first_success["evals"] == 0 and res.first_success["margin_share"] >= 0.96
    )
    assert res.first_nominal_success is not None and res.first_nominal_success["evals"] == 0
    assert np.array_equal(res.commands, read_result(tmp_path / "start")[1]["commands"])  # written with the run
    assert not res.baselines["stand_still"].success and res.baselines["captured"].success  # judged beside it
    # both knees move 40 deg and both hips 0.35 rad (just over 20 deg; the ankles are the mapping's, not judged): their
    # ranges are judged on either leg, as on the Nao, so holding frame 0 fails on them whatever its kept ratio
    assert res.meta["moving_joints"] == ["lle1", "lle4", "rle1", "rle4"] and res.meta["moving_leg"] is None
    held = res.baselines["hold_frame0"]
    assert not held.success and max(held.kept_range.values()) < 0.65 and res.verdict.kept_lean is None
    # the whole budget when asked: the first success is still recorded, the best is no worse than the start
    full = run_league(
        motion, LeagueRunCfg(problem=LeagueProblemCfg(worlds=2), evals=8, popsize=4, stop_at_success=False), engine=t1
    )
    assert not full.ended_at_success and full.evals == 8 and full.first_success["evals"] == 0
    assert full.cost <= res.cost + 1e-12
    # a start that fails the test (here: judged so): the search's first best that passes ends the run
    real, calls = league_run.judge_commands, []

    def start_fails(problem, commands, criteria):
        out = real(problem, commands, criteria)
        calls.append(sum(c.shape[0] for c in commands.values()))
        if len(calls) == 1:
            out["result"] = replace(out["result"], success=False, nominal_success=False)
        return out

    monkeypatch.setattr(league_run, "judge_commands", start_fails)
    found = run_league(motion, replace(cfg, sigma0=0.005), engine=t1)  # (at 0.06 the T1 falls off this squat)
    assert found.ended_at_success and found.evals == 4 and found.first_success["evals"] == 4
    assert found.first_nominal_success["evals"] == 4 and found.verdict.success and len(calls) == 3  # start, best, final
    with pytest.raises(WorkbenchError, match="stop_at_success must be true or false"):
        LeagueRunCfg(stop_at_success="yes")


def test_a_captured_lean_is_judged_and_charged(t1):
    from nao_workbench.optim.league.problem import LeagueProblem
    from nao_workbench.optim.league.verdict import baseline_commands, judge_commands
    from nao_workbench.sim.range_fitness import RangeCharge

    squat = slow_squat("booster-t1", frames=40)
    leaning = replace(squat, torso=np.column_stack([np.zeros(40), np.linspace(0.0, 0.3, 40)]))  # pitch to 17 deg
    problem = LeagueProblem(leaning, LeagueProblemCfg(worlds=1), engine=t1)
    assert problem.features.lean_peak == pytest.approx(0.3)
    judged = judge_commands(problem, baseline_commands(problem), replace(DEFAULT_CRITERIA, margin_replays=0))
    # the robot replays the squat upright: it keeps under half of the captured lean, and fails on it alone
    captured = judged["captured"]
    assert captured.stands and captured.kept_lean < 0.5 and min(captured.kept_range.values()) > 0.65
    assert not captured.nominal_success
    # the search is charged for it: the same commands cost more with the charge than without
    plain = LeagueProblem(leaning, LeagueProblemCfg(worlds=1, range_charge=None), engine=t1)
    x0 = problem.x0()[None]
    charged, free = problem.evaluate(x0)[0][0], plain.evaluate(x0)[0][0]
    lean = captured.kept_lean
    assert charged - free == pytest.approx(RangeCharge().charge_ratios(np.ones((1, 2)), np.array([lean]))[0], rel=1e-6)


def test_episode_is_what_the_exported_agent_plays():
    cfg = LeagueEpisodeCfg()
    layout = PDReplayEngine("booster-t1", nthread=1).layout
    commands = np.random.default_rng(3).uniform(layout.lower, layout.upper, (40, 23))
    ours = episode_commands(cfg, "booster-t1", commands)
    agent = agent_trajectory(league_motion("booster-t1", cfg.league_q(commands, "booster-t1")), cfg.ramp_s, 0.0)
    assert np.array_equal(ours, agent)  # the same floats: the export plays the episode that was judged
    w = episode_window(cfg, "booster-t1", 40)
    assert w.motion_start == 50 + 80 and w.scored_end == w.motion_start + 40 + 25 and w.cycles == w.scored_end + 100
    assert np.array_equal(ours[w.motion], commands)
    assert np.array_equal(episode_commands(cfg, "booster-t1", commands[None])[0], ours)


def test_fall_criteria_and_settle_are_the_profiles():
    for name, height in (("booster-t1", 0.345), ("booster-k1", 0.286)):
        prof = booster(name)
        assert prof.fall_min_height == pytest.approx(height) and prof.fall_max_tilt == pytest.approx(np.pi / 3)
        assert prof.command_lead == pytest.approx(0.02) and 1.0 <= prof.settle_time <= 2.0


def test_nominal_perturbations_replay_as_none_and_the_fallen_stop(t1):
    stand = stand_trajectory("booster-t1", 60)
    zero = np.zeros_like(stand)
    plain = t1.replay(np.stack([stand, zero]), kp=50.0, kd=1.0)
    sets = PDPerturbations.none(2, t1.model.nbody, 23)
    same = t1.replay(np.stack([stand, zero]), kp=50.0, kd=1.0, perturbations=sets)
    assert np.array_equal(plain.joint_angles, same.joint_angles) and np.array_equal(plain.torso_pos, same.torso_pos)
    assert not plain.fallen.any()  # 1.2 s: the kp-50 zero pose has not fallen yet
    long = np.zeros((150, 23))
    full = t1.replay(long, kp=50.0, kd=1.0)
    stopped = t1.replay(long, kp=50.0, kd=1.0, stop_fallen=True)
    k = int(full.fall_cycle[0])
    assert full.fallen[0] and 50 < k < 150 and stopped.fall_cycle[0] == k  # the reference's forward fall
    assert np.array_equal(stopped.torso_pos[0, : k + 1], full.torso_pos[0, : k + 1])
    assert np.all(stopped.torso_pos[0, k:] == stopped.torso_pos[0, k])  # frozen at the fall


def test_a_push_and_a_delay_change_the_replay(t1):
    stand = np.linspace(0.0, 1.0, 40)[:, None] * stand_trajectory("booster-t1", 40)  # from the beam to the stand
    sets = PDPerturbations.none(3, t1.model.nbody, 23)
    sets = PDPerturbations(
        sets.friction,
        sets.mass,
        sets.joint_offset,
        np.array([0, 1, 0]),
        np.array([[0, 0, 0], [0, 0, 0], [200.0, 0, 0]]),
        np.array([0, 0, 10]),
        5,
    )
    tr = t1.replay(np.repeat(stand[None], 3, axis=0), perturbations=sets)
    assert not np.array_equal(tr.joint_angles[1], tr.joint_angles[0])  # one cycle late
    assert tr.torso_pos[2, -1, 0] > tr.torso_pos[0, -1, 0] + 0.005  # pushed forward (+x)


def test_bad_input_is_a_clear_error(tmp_path, capsys):
    with pytest.raises(WorkbenchError, match="worlds must be an integer in 1..32"):
        LeagueProblemCfg(worlds=0)
    with pytest.raises(WorkbenchError, match="unknown basis kind 'spline'; valid kinds: polynomial, sigmoid"):
        LeagueProblemCfg(basis="spline")
    with pytest.raises(WorkbenchError, match="algorithm 'adam' is unknown; valid: cmaes, xnes, pso"):
        LeagueRunCfg(algorithm="adam")
    with pytest.raises(WorkbenchError, match="evals must be an integer >= 1"):
        LeagueRunCfg(evals=0)
    with pytest.raises(WorkbenchError, match="settle_s must be a number of seconds"):
        LeagueEpisodeCfg(settle_s=-1.0)
    with pytest.raises(WorkbenchError, match="no such result folder"):
        read_result(tmp_path / "missing")
    with pytest.raises(WorkbenchError, match="no result.json; not a league result folder"):
        read_result(tmp_path)
    (tmp_path / RESULT_JSON).write_text(json.dumps({"format": "something"}))
    with pytest.raises(WorkbenchError, match="not a league result"):
        read_result(tmp_path)
    assert main(["league", "optimize", str(tmp_path / "none.bvh"), "--robot", "booster-t1"]) == 2
    assert "none.bvh: no such file" in capsys.readouterr().err
    assert main(["league", "verify", str(tmp_path / "none")]) == 2
    assert "no such result folder" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["league", "optimize", "x.bvh", "--robot", "booster-t2"])
    assert "invalid choice: 'booster-t2'" in capsys.readouterr().err


@pytest.mark.slow
def test_leg_lift_on_the_t1_improves_on_the_fit_and_is_verified_on_the_server(mocap_dir, tmp_path, capsys):
    path, start, end = LEG_LIFT
    store = tmp_path / "store"  # no --out: the run goes to the store's league/, where runs and report find it
    out = store / "league" / "CMU_13_29-22.9-24.75-booster-t1-s1"
    argv = ["league", "optimize", str(mocap_dir / path), "--robot", "booster-t1", "--start", str(start)]
    argv += ["--end", str(end), "--evals", "100", "--worlds", "2", "--seed", "1", "--store", str(store), "--json"]
    argv += ["--full-budget"]
    code = main(argv)
    report = json.loads(capsys.readouterr().out)
    assert code == (0 if report["verdict"]["success"] else 1)
    meta, arrays = read_result(out)
    assert meta["status"] == "done" and meta["evals"] == 100 and meta["moving_leg"] == "right"
    assert meta["searched"] == ["lle1", "lle2", "lle3", "lle4", "lle5", "lle6", "rle3", "rle5", "rle6"]
    v, base = meta["verdict"], meta["baselines"]
    assert set(base) == {"stand_still", "hold_frame0", "fit", "captured"}
    assert v["fitness"] < base["fit"]["fitness"] and v["fitness"] < base["captured"]["fitness"]  # improves on the fit
    assert base["stand_still"]["stands"] and base["stand_still"]["kept_ratio"] == pytest.approx(1.0)
    assert not base["stand_still"]["success"] and not base["hold_frame0"]["success"]  # the leg does not lift
    assert not base["captured"]["stands"]  # the capture as it is falls on the T1: what the search is for
    assert all(b["margin_replays"] == 50 for b in base.values())
    assert arrays["commands"].shape == arrays["captured"].shape == (93, 23)

    target = tmp_path / "lift"
    assert main(["league", "export", str(out), str(target)]) == 0
    exported = read_league_motion(tmp_path / "lift.json")
    cfg = LeagueEpisodeCfg()
    assert np.array_equal(agent_trajectory(exported, cfg.ramp_s, 0.0), arrays["episode"])

    try:
        server_environment()
    except ServerNotInstalled as e:
        pytest.skip(f"{e}. CI sets it up: {SETUP_COMMAND}")
    capsys.readouterr()
    code = main(["league", "verify", str(out), "--json"])
    proof = json.loads(capsys.readouterr().out)
    assert code == (0 if proof["on_server"]["stands"] else 1)
    assert proof["agree"] and proof["on_server"]["stands"] == v["stands"]
    gap = proof["gap"]["episode"]
    # the server truncates to 0.001 m and 0.01 deg; the T1's contacts are primitives, the same in both mujocos
    assert gap["height_max_m"] <= 0.002 and gap["joint_max_rad"] <= np.radians(0.02)
    assert abs(proof["on_server"]["joint_error"] - proof["our_replay"]["joint_error"]) < 1e-4
    assert json.loads((out / "verify.json").read_text())["gap"] == proof["gap"]
    capsys.readouterr()
    assert main(["runs", "--store", str(store), "--json"]) == 0  # the server's verdict is listed with the run
    (row,) = json.loads(capsys.readouterr().out)
    assert row["server_stands"] == proof["on_server"]["stands"] and row["server_agrees"] is True
    print(
        f"sim-to-sim gap: height {gap['height_max_m'] * 1000:.2f} mm, joints {np.degrees(gap['joint_max_rad']):.4f} deg"
    )
