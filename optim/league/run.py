"""Stabilise a Booster motion: the search loop, its verdict beside the baselines, and the run folder.

:func:`run_league` builds the :class:`optim.league.problem.LeagueProblem`, searches it with a project
optimiser behind the ask/tell interface (:func:`optim.optimizers.registry.make_optimizer`; CMA-ES,
population 50, sigma0 0.06, started at the fit's parameters, i.e. at the capture), a budget in
evaluations, then judges the best candidate and the baselines (:func:`optim.league.verdict.judge_commands`).
With ``out`` every generation's best is written to the run folder (:mod:`optim.league.result`).

**The success test during the search**, as the Nao's run does it (:class:`optim.run.OptimizationRun`): each best
so far whose nominal replay passes criteria 1-3 (stands through hold + 2 s, kept ratio, leg ranges and lean) is judged
in the margin's 50 worlds too (criterion 4); the first that passes the whole test is the run's **first success**
(evaluations, wall time), and the run ends there unless ``stop_at_success`` is off. The first candidate whose nominal
replay passes 1-3 is recorded beside it (``first_nominal_success``). CMA-ES is elitist by default, as in ``ours``:
every candidate is judged in the same worlds, so the best so far stays in the population.

**Worlds that grow, and restarts**, as ``ours`` on the Nao: when a best passes 1-3 nominally and fails the margin, the
run judges every candidate in ``grow_worlds`` (16) worlds from then on (``grown_at``); with ``restart_after`` G (off by
default, see :class:`LeagueRunCfg`), when the best so far has fallen in every world for G generations in a row, the
search starts again from the capture with another seed (``restarted_at``), the best so far kept.
"""

from __future__ import annotations

import math
import os
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from nao_workbench.mapping.booster import BoosterMotion
from nao_workbench.optim.league.episode import episode_commands
from nao_workbench.optim.league.problem import LeagueProblem, LeagueProblemCfg, score_replays
from nao_workbench.optim.league.result import problem_cfg_dict, write_result
from nao_workbench.optim.league.verdict import (
    DEFAULT_CRITERIA,
    LEAGUE_BASELINES,
    LeagueVerdict,
    baseline_commands,
    judge_commands,
    passes_nominal,
)
from nao_workbench.optim.optimizers.base import OPTIMIZER_NAMES
from nao_workbench.optim.optimizers.registry import elitist_options, make_optimizer
from nao_workbench.optim.run import MAX_RESTART_AFTER, TestOutcome, continued_step, restart_seed
from nao_workbench.optim.success import SuccessCriteria
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.pd_replay import PDReplayEngine

__all__ = ["LeagueRunCfg", "Generation", "LeagueResult", "run_league"]


@dataclass(frozen=True)
class LeagueRunCfg:
    """One league run.

    Attributes:
        problem: what is searched and how candidates are judged.
        algorithm: ``"cmaes"``, ``"xnes"`` or ``"pso"``.
        evals: budget, candidate evaluations (each replayed in ``problem.worlds`` worlds).
        popsize: candidates per generation.
        sigma0: initial step size, rad (the basis parameters' unit).
        seed: the optimiser's seed and the run's perturbed worlds'.
        elitist: CMA-ES keeps the best candidate so far in its population (pycma's ``CMA_elitist``; other
            algorithms ignore it).
        stop_at_success: end the run at its first result that passes the whole success test, margin included.
        grow_worlds: 0, or the worlds every candidate is judged in once a best candidate passes criteria 1-3 in its
            nominal replay and fails the margin (it stands in the run's worlds and not in others): ``grow_worlds`` -
            ``problem.worlds`` more are drawn, the best is judged again in all of them and the search goes on from it
            at the step size reached, as ``ours`` does on the Nao (``RunConfig.grow_worlds``; once per run).
        restart_after: 0 (the default), or the generations in a row the search may go on while its best so far falls
            in every one of its worlds; then it starts again from the capture at ``sigma0`` with seed ``seed + 1000 k``
            (the best so far is kept), as ``ours`` does on the Nao (``RunConfig.restart_after``, 15 there). Off on the
            Boosters: their best so far falls everywhere for 30 generations and more before it stands (the K1's leg
            lift and squat-and-scoop, which pass), and with 15 the K1's leg lift failed where it passed without.
    """

    problem: LeagueProblemCfg = field(default_factory=LeagueProblemCfg)
    algorithm: str = "cmaes"
    evals: int = 3000
    popsize: int = 50
    sigma0: float = 0.06
    seed: int = 1
    elitist: bool = True
    stop_at_success: bool = True
    grow_worlds: int = 16
    restart_after: int = 0

    def __post_init__(self) -> None:
        if self.algorithm not in OPTIMIZER_NAMES:
            raise WorkbenchError(
                f"LeagueRunCfg.algorithm {self.algorithm!r} is unknown; valid: {', '.join(OPTIMIZER_NAMES)}"
            )
        for name, low in (("evals", 1), ("popsize", 2), ("seed", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise WorkbenchError(f"LeagueRunCfg.{name} must be an integer >= {low}, got {v!r}")
        g = self.grow_worlds
        if isinstance(g, bool) or not isinstance(g, int) or not (g == 0 or self.problem.worlds < g <= 32):
            raise WorkbenchError(
                f"LeagueRunCfg.grow_worlds must be 0 (off) or an integer in {self.problem.worlds + 1}..32 (more than "
                f"problem.worlds = {self.problem.worlds}), got {g!r}"
            )
        r = self.restart_after
        if isinstance(r, bool) or not isinstance(r, int) or not (0 <= r <= MAX_RESTART_AFTER):
            raise WorkbenchError(
                f"LeagueRunCfg.restart_after must be an integer within 0..{MAX_RESTART_AFTER} generations (0: off), "
                f"got {r!r}"
            )
        for name in ("elitist", "stop_at_success"):
            if not isinstance(getattr(self, name), bool):
                raise WorkbenchError(f"LeagueRunCfg.{name} must be true or false, got {getattr(self, name)!r}")
        s = self.sigma0
        if isinstance(s, bool) or not isinstance(s, (int, float)) or not (math.isfinite(s) and s > 0):
            raise WorkbenchError(f"LeagueRunCfg.sigma0 must be a number > 0 rad, got {s!r}")


@dataclass(frozen=True)
class Generation:
    """One generation's record: ``evals`` so far, its best and mean cost (rad^2), the share of its candidates
    whose nominal replay stood, wall time since the start (s), the share of its worlds the best so far stands in."""

    evals: int
    best: float
    mean: float
    stood: float
    wall_s: float
    best_stood: float = 0.0


@dataclass(frozen=True, eq=False)
class LeagueResult:
    """A finished (or interrupted) run.

    Attributes:
        robot: the robot.
        commands: (T, n) the best candidate's motion commands, rad.
        cost: its cost (mean over the run's worlds + the fall-rate charge), rad^2.
        verdict: the best candidate judged (None if interrupted before judging).
        baselines: each baseline judged.
        evals: evaluations spent.
        wall_s: wall time, s.
        first_success: ``{"evals", "wall_s", "margin_share"}`` of the first best that passed the whole success test
            (margin included), or None.
        first_nominal_success: ``{"evals", "wall_s"}`` of the first candidate passing criteria 1-3 nominally, or None.
        ended_at_success: the run ended at its first success (``stop_at_success``).
        grown_at: ``{"evals", "wall_s"}`` when the run's worlds grew to ``cfg.grow_worlds``, or None.
        restarted_at: ``{"evals", "wall_s"}`` of each restart from the capture (``cfg.restart_after``).
        history: per generation.
        folder: the run folder, or None.
        meta: what ``result.json`` holds.
    """

    robot: str
    commands: np.ndarray
    cost: float
    verdict: LeagueVerdict | None
    baselines: dict[str, LeagueVerdict]
    evals: int
    wall_s: float
    first_success: dict[str, float] | None
    first_nominal_success: dict[str, float] | None
    ended_at_success: bool
    grown_at: dict[str, float] | None
    restarted_at: tuple[dict[str, float], ...]
    history: tuple[Generation, ...]
    folder: Path | None
    meta: dict[str, Any]


def run_league(
    motion: BoosterMotion,
    cfg: LeagueRunCfg = LeagueRunCfg(),
    *,
    out: str | Path | None = None,
    engine: PDReplayEngine | None = None,
    criteria: SuccessCriteria = DEFAULT_CRITERIA,
    progress: Callable[[Generation], None] | None = None,
    source: dict[str, Any] | None = None,
    name: str | None = None,
) -> LeagueResult:
    """Stabilise ``motion`` (the module docstring); ``out``: the run folder (created; files replaced atomically).

    ``source``: JSON facts about where the motion came from (file, segment), stored with the run; ``name``: the
    motion's name in listings and reports (default: the source file's stem). A Ctrl-C
    stops the search (the generation in flight is dropped) and the best so far is judged and written.
    """
    t0 = time.monotonic()
    folder = Path(out) if out is not None else None
    if folder is not None and folder.exists() and not folder.is_dir():
        raise WorkbenchError(f"{folder}: exists and is not a folder")
    problem = LeagueProblem(motion, cfg.problem, seed=cfg.seed, engine=engine)
    base = baseline_commands(problem)
    x0 = problem.x0()
    still = problem.replay(base["stand_still"][None], stop=True)
    still_joint = float(score_replays(still, motion, problem.window, problem.features).joint[0])
    meta: dict[str, Any] = {
        "status": "running",
        "motion_name": name or Path(motion.source).stem,
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "robot": motion.robot,
        "source": motion.source,
        "segment": source or {},
        "cfg": {
            "problem": problem_cfg_dict(cfg.problem),
            "algorithm": cfg.algorithm,
            "evals": cfg.evals,
            "popsize": cfg.popsize,
            "sigma0": cfg.sigma0,
            "seed": cfg.seed,
            "elitist": cfg.elitist,
            "stop_at_success": cfg.stop_at_success,
            "grow_worlds": cfg.grow_worlds,
            "restart_after": cfg.restart_after,
        },
        "criteria": criteria.as_dict(),
        "actuators": list(motion.actuators),
        "searched": list(problem.searched_actuators),
        "moving_leg": problem.features.moving_leg,
        "moving_joints": list(problem.features.moving_joints),
        "lead_frames": problem.lead_frames,
        "window": {
            "motion_start": problem.window.motion_start,
            "frames": problem.window.frames,
            "scored_end": problem.window.scored_end,
            "cycles": problem.window.cycles,
        },
        "stand_still_joint_error": still_joint,
    }
    best_x, best_cost = x0, math.inf
    history: list[Generation] = []
    first: dict[str, float] | None = None
    first_nominal: dict[str, float] | None = None
    grown_at: dict[str, float] | None = None
    restarted_at: list[dict[str, float]] = []
    ended_at_success = False
    check_s = 0.0
    evals = 0

    def arrays() -> dict[str, np.ndarray]:
        commands = problem.commands(best_x[None])[0]
        return {
            "commands": commands,
            "episode": episode_commands(cfg.problem.episode, problem.robot, commands),
            "captured": motion.angles,
            "torso": motion.torso,
            "fit": base["fit"],
            "x": best_x,
            "x0": x0,
        }

    def save(status: str, **extra: Any) -> None:
        meta.update(
            status=status,
            evals=evals,
            wall_s=round(time.monotonic() - t0, 3),
            best_cost=None if not math.isfinite(best_cost) else best_cost,
            first_success=first,
            first_nominal_success=first_nominal,
            ended_at_success=ended_at_success,
            grown_at=grown_at,
            restarted_at=restarted_at,
            worlds=problem.worlds.size,
            check_s=round(check_s, 3),
            history=[vars(g) for g in history],
            **extra,
        )
        if folder is not None:
            write_result(folder, meta, arrays())

    save("running")
    options = elitist_options(cfg.algorithm) if cfg.elitist else {}

    def optimizer(start: np.ndarray, sigma: float, seed: int) -> Any:
        """The run's optimiser from ``start`` at ``sigma`` (the first, after the worlds grew, after a restart)."""
        return make_optimizer(cfg.algorithm, start, sigma, popsize=cfg.popsize, seed=seed, **options)

    opt = optimizer(x0, cfg.sigma0, cfg.seed)
    status = "done"

    def whole_test(x: np.ndarray) -> TestOutcome:
        """Judge ``x`` by the whole test (nominal replay and margin worlds); records the first success."""
        nonlocal first, first_nominal, check_s
        c0 = time.monotonic()
        judged = judge_commands(problem, {"result": problem.commands(x[None])[0]}, criteria)["result"]
        check_s += time.monotonic() - c0
        now = {"evals": evals, "wall_s": round(time.monotonic() - t0, 3)}
        if judged.nominal_success and first_nominal is None:
            first_nominal = now
        if judged.success and first is None:
            first = {**now, "margin_share": judged.margin_share}
        return "passes" if judged.success else "fails the margin" if judged.nominal_success else "fails"

    def grow_worlds() -> bool:
        """Judge every candidate in ``cfg.grow_worlds`` worlds from now on (once per run); whether they grew."""
        nonlocal grown_at
        if not cfg.grow_worlds or grown_at is not None:
            return False
        problem.grow_worlds(cfg.grow_worlds)
        grown_at = {"evals": evals, "wall_s": round(time.monotonic() - t0, 3)}
        return True

    try:
        # the start (the capture, led) may pass already: then it is the result, at 0 evaluations
        falling_for, best_stood = 0, 0.0  # generations in a row the best so far fell in every world; its share stood
        outcome = whole_test(x0)
        if outcome == "passes":
            start = problem.evaluate(x0[None])
            best_cost, best_stood = float(start.cost[0]), float(start.stood[0])
            ended_at_success = cfg.stop_at_success
        elif outcome == "fails the margin":
            grow_worlds()  # the search has not begun: it starts in all the worlds
        while evals < cfg.evals and not opt.stop() and not ended_at_success:
            X = opt.ask()
            cost, nominal, stood = problem.evaluate(X)
            opt.tell(X, cost)
            evals += X.shape[0]
            i = int(np.argmin(cost))
            improved = bool(cost[i] < best_cost)
            if improved:
                best_x, best_cost, best_stood = np.array(X[i]), float(cost[i]), float(stood[i])
            passed = passes_nominal(nominal, still_joint, criteria)
            wall = time.monotonic() - t0
            if first_nominal is None and passed.any():
                first_nominal = {"evals": evals, "wall_s": round(wall, 3)}
            # a new best that passes 1-3 nominally is judged in the margin's worlds too; where it fails them, the
            # run's worlds grow, the best is judged again in all of them and the search goes on from it
            if first is None and improved and passed[i] and whole_test(best_x) == "fails the margin" and grow_worlds():
                again = problem.evaluate(best_x[None])
                best_cost, best_stood = float(again.cost[0]), float(again.stood[0])
                opt = optimizer(best_x, continued_step(opt.step_size, cfg.sigma0), cfg.seed + 1)
            falling_for = 0 if best_stood > 0 else falling_for + 1
            if cfg.restart_after and falling_for >= cfg.restart_after and evals < cfg.evals:
                # the best so far has fallen in every world for restart_after generations: the search starts again
                # from the capture with another seed (the best so far is kept)
                restarted_at.append({"evals": evals, "wall_s": round(wall, 3)})
                falling_for = 0
                opt = optimizer(x0, cfg.sigma0, restart_seed(cfg.seed, len(restarted_at)))
            g = Generation(
                evals,
                float(cost.min()),
                float(np.mean(cost)),
                float(np.mean(~nominal.fallen)),
                round(wall, 3),
                best_stood,
            )
            history.append(g)
            save("running")
            if progress is not None:
                progress(g)
            if first is not None and cfg.stop_at_success:
                ended_at_success = True
                break
    except KeyboardInterrupt:
        status = "interrupted"
    save("judging" if status == "done" else status)
    best = problem.commands(best_x[None])[0]
    verdicts = judge_commands(problem, {"result": best, **base}, criteria)
    verdict = verdicts.pop("result")
    baselines = {k: verdicts[k] for k in LEAGUE_BASELINES}
    save(status, verdict=verdict.as_dict(), baselines={k: v.as_dict() for k, v in baselines.items()})
    return LeagueResult(
        robot=motion.robot,
        commands=best,
        cost=best_cost,
        verdict=verdict,
        baselines=baselines,
        evals=evals,
        wall_s=float(meta["wall_s"]),
        first_success=first,
        first_nominal_success=first_nominal,
        ended_at_success=ended_at_success,
        grown_at=grown_at,
        restarted_at=tuple(restarted_at),
        history=tuple(history),
        folder=folder,
        meta=dict(meta),
    )
