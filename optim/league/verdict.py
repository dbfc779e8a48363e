"""The success test on the league's robots, and the baselines every result is judged beside.

The Nao's test (:mod:`optim.success`) with its thresholds (:class:`optim.success.SuccessCriteria`), on what a
Booster replay measures. A replay **succeeds** when

1. it does not fall anywhere in the episode: the ramp, the settle, the motion, the 0.5 s hold and the 2 s
   fall check (:mod:`optim.league.episode`; the fall criteria are the robot's,
   :attr:`sim.pd_replay.BoosterRobot.fall_min_height` and ``fall_max_tilt``);
2. its **kept ratio** (leg joint error / the stand-still baseline's, nominal world) is at most 0.35;
3. the motion follows the capture, on either leg and the trunk, as on the Nao (:mod:`optim.success` 3a, 3d):
   every hip pitch, hip roll, hip yaw and knee that moves more than 20 deg in the capture keeps at least 65 % of its
   captured range (over the motion), and a captured peak torso lean of 10 deg or more keeps at least half of it
   (over the motion and hold);
4. **with a margin**: of 50 perturbed worlds (the real-robot sizes, one fixed set drawn from
   ``margin_seed`` for every result and baseline, never a run's own worlds), at least 96 % pass 1-3.

Not judged on the Boosters yet: the Nao's world-frame foot checks (a lifted phase lifts, planted feet stay planted),
torso error and MPJPE bounds, and flight; they need the contact schedule in the Booster's world frame.

Baselines (:data:`LEAGUE_BASELINES`): ``stand_still`` (legs, head and waist at the stand pose, arms as
captured), ``hold_frame0`` (every joint at the captured frame 0), ``fit`` (the least-squares basis fit of
every trace, not led) and ``captured`` (the capture itself, led by the PD loop's lag: the search's start).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from nao_workbench.optim.league.problem import LeagueProblem, ReplayScores, score_replays
from nao_workbench.optim.success import SuccessCriteria
from nao_workbench.sim.pd_replay import PDPerturbations

__all__ = [
    "LEAGUE_BASELINES",
    "DEFAULT_CRITERIA",
    "LeagueVerdict",
    "baseline_commands",
    "margin_worlds",
    "judge_commands",
    "passes_nominal",
]

LEAGUE_BASELINES: tuple[str, ...] = ("stand_still", "hold_frame0", "fit", "captured")
"""The baselines (the module docstring)."""
DEFAULT_CRITERIA = SuccessCriteria()
"""The Nao's thresholds, used unchanged."""


@dataclass(frozen=True)
class LeagueVerdict:
    """One replay judged (rad^2 for errors).

    Attributes:
        stands: no fall through the hold and the 2 s fall check (nominal world).
        fall_time: s from the motion's start to the fall (negative: before it), None if it stands.
        fitness: torso + joint error (+ fall charge) over motion + hold, nominal world.
        joint_error: leg joint error over motion + hold.
        torso_error: torso (roll, pitch) error over motion + hold.
        kept_ratio: joint_error / stand-still's.
        kept_range: share of each judged leg joint's captured range kept, by actuator.
        kept_lean: share of the captured peak torso lean kept (None: the capture leans less than 10 deg).
        nominal_success: criteria 1-3 in the nominal world.
        margin_share: share of the perturbed worlds passing 1-3 (NaN without a margin test).
        margin_replays: perturbed worlds replayed.
        success: criteria 1-4.
    """

    stands: bool
    fall_time: float | None
    fitness: float
    joint_error: float
    torso_error: float
    kept_ratio: float
    kept_range: dict[str, float]
    kept_lean: float | None
    nominal_success: bool
    margin_share: float
    margin_replays: int
    success: bool

    def as_dict(self) -> dict[str, Any]:
        """JSON-serialisable (NaN as None)."""
        d = asdict(self)
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in d.items()}


def baseline_commands(problem: LeagueProblem) -> dict[str, np.ndarray]:
    """(T, n) motion commands of each baseline (:data:`LEAGUE_BASELINES`), rad."""
    m = problem.motion
    stand = np.repeat(np.asarray(problem.robot.stand_pose, dtype=float)[None], m.num_frames, axis=0)
    still = np.array(m.angles)
    arms = [i for i, a in enumerate(m.actuators) if a[1:3] == "ae"]
    rest = [i for i in range(len(m.actuators)) if i not in arms]
    still[:, rest] = stand[:, rest]
    return {
        "stand_still": still,
        "hold_frame0": np.repeat(m.angles[:1], m.num_frames, axis=0),
        "fit": problem.fit_commands(),
        "captured": problem.commands(problem.x0()[None])[0],
    }


def margin_worlds(problem: LeagueProblem, criteria: SuccessCriteria = DEFAULT_CRITERIA) -> PDPerturbations:
    """The margin test's fixed perturbed worlds for this motion (``criteria.margin_replays`` of them)."""
    return problem.draw_worlds(criteria.margin_replays, np.random.default_rng(criteria.margin_seed))


def passes_nominal(s: ReplayScores, still_joint: float, criteria: SuccessCriteria = DEFAULT_CRITERIA) -> np.ndarray:
    """(B,) criteria 1-3 of each scored replay; ``still_joint``: the stand-still baseline's joint error (rad^2)."""
    kept = s.joint / max(still_joint, 1e-12)
    ranges = np.all(s.kept_range >= criteria.min_range_ratio, axis=1)
    lean = np.isnan(s.kept_lean) | (s.kept_lean >= criteria.min_lean_ratio)
    return ~s.fallen & (kept <= criteria.max_kept_ratio) & ranges & lean


def judge_commands(
    problem: LeagueProblem, commands: dict[str, np.ndarray], criteria: SuccessCriteria = DEFAULT_CRITERIA
) -> dict[str, LeagueVerdict]:
    """Judge (T, n) motion commands by name.

    One batched call replays every entry in the nominal world and in the margin test's worlds; the stand-still
    baseline (the kept ratio's reference) is replayed nominally beside them when it is not one of the entries.
    """
    names = list(commands)
    extra = [] if "stand_still" in commands else [baseline_commands(problem)["stand_still"]]
    c = np.stack([np.clip(commands[k], problem.lower, problem.upper) for k in names] + extra)
    R, M = len(names), criteria.margin_replays
    m = problem.robot.num_actuated
    nominal = PDPerturbations.none(R + len(extra), problem.engine.model.nbody, m)
    rows = [nominal]
    if M:
        rows.append(margin_worlds(problem, criteria).take(np.tile(np.arange(M), R)))
    worlds = PDPerturbations.concat(rows)
    # replayed to the end, fallen or not (as the server plays them): errors as ``league verify`` measures them
    trace = problem.replay(np.concatenate([c, np.repeat(c[:R], M, axis=0)]), worlds, stop=False)
    s = score_replays(
        trace, problem.motion, problem.window, problem.features, fall_penalty=problem.cfg.fall_penalty, stopped=False
    )
    R0 = R + len(extra)  # where the margin's replays start
    still = float(s.joint[names.index("stand_still") if not extra else R])
    ok, kept = passes_nominal(s, still, criteria), s.joint / max(still, 1e-12)
    out: dict[str, LeagueVerdict] = {}
    for i, name in enumerate(names):
        margin = ok[R0 + i * M : R0 + (i + 1) * M] if M else np.zeros(0, bool)
        share = float(margin.mean()) if M else math.nan
        ft = float(s.fall_time[i])
        out[name] = LeagueVerdict(
            stands=not bool(s.fallen[i]),
            fall_time=None if not math.isfinite(ft) else round(ft, 3),
            fitness=float(s.total[i]),
            joint_error=float(s.joint[i]),
            torso_error=float(s.torso[i]),
            kept_ratio=float(kept[i]),
            kept_range={j: float(v) for j, v in zip(problem.features.moving_joints, s.kept_range[i])},
            kept_lean=None if np.isnan(s.kept_lean[i]) else float(s.kept_lean[i]),
            nominal_success=bool(ok[i]),
            margin_share=share,
            margin_replays=M,
            success=bool(ok[i]) and (not M or share >= criteria.min_margin_share),
        )
    return out
