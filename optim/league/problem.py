"""A Booster motion to stabilise: its leg traces as basis models, and the replays that judge candidates.

The project's method (``ours``, :mod:`optim.methods`) on the league's robots, every setting as there:

* **traces**: each searched leg trace is a linear basis model (:func:`optim.basis.design_matrix`,
  :func:`optim.basis.fit_traces`: the same maths as the Nao's, on the Booster's columns), fitted by least
  squares; the commanded trace is the *residual* ``captured + model(x) - model(x0)``, so the search starts
  from the capture itself (``x0``: the fit's parameters);
* **searched**: the 12 leg traces (6 per leg) except the moving leg's hip pitch, hip roll and knee
  (``keep_moving_leg``: commanded as captured, so the search cannot give the kick or the lift up); the
  rest of the body (head, arms, the T1's waist) as captured;
* **lead**: the commands run ahead of the capture by the PD loop's lag (:attr:`sim.pd_replay.BoosterRobot.command_lead`),
  errors measured against the capture as recorded; commands clipped to the MJCF ranges;
* **worlds**: every candidate replayed in K worlds, the nominal one and K - 1 perturbed by the real-robot
  sizes (:class:`sim.perturb.PerturbationConfig`, drawn once per run from its seed), P x K replays in one
  batched call (:class:`sim.pd_replay.PDReplayEngine`), the protocol of :mod:`optim.league.episode`;
* **fitness** per replay: torso error (roll, pitch against the capture's torso target) + joint error (the 12
  leg joints) over motion + hold, rad^2; a fallen replay is stopped at its fall, charged the torso error of a
  robot lying down (:data:`sim.fitness.FALLEN_TORSO_ERROR`) from there and ``fall_penalty`` per share of the
  cycles from the fall to the end of the fall check, plus (``range_charge``, as ``ours`` on the Nao) the charge for
  each judged leg joint's captured range and the trunk's captured lean it does not keep
  (:class:`sim.range_fitness.RangeCharge`); per candidate the mean over its K replays plus
  :data:`optim.problem.FALL_RATE_COST` x the share that fell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import NamedTuple

import numpy as np

from nao_workbench.mapping.booster import BoosterMotion
from nao_workbench.mapping.booster_kinematics import booster_skeleton
from nao_workbench.optim.basis import BasisSpec, design_matrix, fit_traces
from nao_workbench.optim.league.episode import EpisodeWindow, LeagueEpisodeCfg, episode_commands, episode_window
from nao_workbench.optim.problem import FALL_RATE_COST, led_angles
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.fitness import DIVERGED_PENALTY, FALLEN_TORSO_ERROR, hold_extend
from nao_workbench.sim.metrics import LEAN_MIN, MOVING_JOINT_RANGE, SWING_MIN_HEIGHT, torso_lean
from nao_workbench.sim.motion import SKELETON_JOINTS
from nao_workbench.sim.orientation import rpy_from_quat
from nao_workbench.sim.pd_replay import (
    AGENT_CYCLE,
    PDPerturbations,
    PDReplayEngine,
    PDTrace,
    booster,
    load_booster_model,
    sample_pd_perturbations,
)
from nao_workbench.sim.perturb import PerturbationConfig
from nao_workbench.sim.range_fitness import DEFAULT_RANGE_CHARGE, RangeCharge

__all__ = [
    "LEG_PREFIXES",
    "MOVING_LEG_JOINTS",
    "LeagueProblemCfg",
    "MotionFeatures",
    "motion_features",
    "ReplayScores",
    "LeagueEvaluation",
    "frame_errors",
    "score_replays",
    "LeagueProblem",
]

LEG_PREFIXES: tuple[str, ...] = ("lle", "rle")
"""Actuator name prefixes of the left and right leg (``lle1`` ... ``rle6``)."""
MOVING_LEG_JOINTS: tuple[str, ...] = ("1", "2", "4")
"""The moving leg's hip pitch, hip roll and knee, by the digit after the prefix (``rle1``, ``rle2``, ``rle4``)."""
RANGE_JUDGED_JOINTS: tuple[str, ...] = ("1", "2", "3", "4")
"""Hip pitch, hip roll, hip yaw and knee, by digit: a leg's joints whose captured ranges the success test judges."""
_WORLD_SEED = 0x1EA6E  # mixed with the run's seed: the run's K - 1 perturbed worlds


@dataclass(frozen=True)
class LeagueProblemCfg:
    """How a Booster motion is stabilised (the module docstring).

    Attributes:
        basis: basis kind, ``"sigmoid"`` or ``"polynomial"``.
        num_params: N, parameters per searched trace.
        keep_moving_leg: command the moving leg's hip pitch, hip roll and knee as captured (not searched).
        worlds: K replays per candidate (the nominal one and K - 1 perturbed), 1..32.
        fall_penalty: rad^2 per share of the cycles from a fall to the end of the fall check.
        fall_rate_cost: rad^2 per unit of the share of a candidate's K replays that fell.
        command_lead: s the commands run ahead of the capture; None: the robot's ``command_lead``.
        episode: the replay protocol.
        perturbation: the sizes of the perturbed worlds.
        range_charge: charge each replay for the judged leg joints' ranges and the trunk's lean it does not keep
            (:class:`sim.range_fitness.RangeCharge`, as ``ours`` on the Nao; None: not charged).
    """

    basis: str = "sigmoid"
    num_params: int = 8
    keep_moving_leg: bool = True
    worlds: int = 8
    fall_penalty: float = 1.0
    fall_rate_cost: float = FALL_RATE_COST
    command_lead: float | None = None
    episode: LeagueEpisodeCfg = field(default_factory=LeagueEpisodeCfg)
    perturbation: PerturbationConfig = field(default_factory=PerturbationConfig)
    range_charge: RangeCharge | None = DEFAULT_RANGE_CHARGE

    def __post_init__(self) -> None:
        BasisSpec(self.basis, self.num_params)  # type: ignore[arg-type]  # an unknown kind or N: BasisError naming it
        if isinstance(self.worlds, bool) or not isinstance(self.worlds, int) or not 1 <= self.worlds <= 32:
            raise WorkbenchError(f"LeagueProblemCfg.worlds must be an integer in 1..32, got {self.worlds!r}")
        for name in ("fall_penalty", "fall_rate_cost"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v >= 0):
                raise WorkbenchError(f"LeagueProblemCfg.{name} must be a number >= 0 rad^2, got {v!r}")
        lead = self.command_lead
        if lead is not None and not (isinstance(lead, (int, float)) and 0 <= lead <= 0.5):
            raise WorkbenchError(f"LeagueProblemCfg.command_lead must be None or 0..0.5 s, got {lead!r}")

    @property
    def spec(self) -> BasisSpec:
        """The basis."""
        return BasisSpec(self.basis, self.num_params)  # type: ignore[arg-type]

    def lead_frames(self, robot: str) -> int:
        """The lead in whole 20 ms frames."""
        lead = booster(robot).command_lead if self.command_lead is None else self.command_lead
        return int(round(lead / AGENT_CYCLE))


@dataclass(frozen=True)
class MotionFeatures:
    """What the captured Booster motion does.

    Attributes:
        leg_columns: the 12 leg actuators' columns (left hip pitch ... right ankle roll).
        moving_leg: ``"left"``, ``"right"`` or None: the leg whose ankle rises at least
            :data:`sim.metrics.SWING_MIN_HEIGHT` above the other's (the robot posed as captured, torso upright).
        swing_peak: that lift, m.
        moving_joints: every hip pitch, hip roll, hip yaw and knee, on either leg, whose captured range exceeds
            :data:`sim.metrics.MOVING_JOINT_RANGE` (20 deg): the joints whose ranges the success test judges, as on
            the Nao (the ankles are the mapping's sole-parallel ones, not the capture's), actuator names.
        ranges: their captured ranges, rad.
        lean_peak: the capture's peak torso lean (angle of its up axis from the vertical, from the torso target), rad.
    """

    leg_columns: tuple[int, ...]
    moving_leg: str | None
    swing_peak: float
    moving_joints: tuple[str, ...]
    ranges: dict[str, float]
    lean_peak: float = 0.0


def motion_features(motion: BoosterMotion) -> MotionFeatures:
    """The :class:`MotionFeatures` of a mapped motion."""
    acts = motion.actuators
    legs = tuple(acts.index(p + str(i)) for p in LEG_PREFIXES for i in range(1, 7))
    points = booster_skeleton(motion.robot, motion.angles)
    feet = points[:, [SKELETON_JOINTS.index("l_foot"), SKELETON_JOINTS.index("r_foot")], 2]
    lift = np.stack([feet[:, 0] - feet[:, 1], feet[:, 1] - feet[:, 0]], axis=1).max(axis=0)
    side = int(np.argmax(lift))
    peak = float(lift[side])
    moving = ("left", "right")[side] if peak >= SWING_MIN_HEIGHT else None
    joints: tuple[str, ...] = ()
    ranges: dict[str, float] = {}
    for prefix in LEG_PREFIXES:
        for digit in RANGE_JUDGED_JOINTS:
            name = prefix + digit
            r = float(np.ptp(motion.joint(name)))
            if r > MOVING_JOINT_RANGE:
                joints += (name,)
                ranges[name] = r
    lean = float(torso_lean(motion.torso[:, 0], motion.torso[:, 1]).max())
    return MotionFeatures(legs, moving, peak if moving else 0.0, joints, ranges, lean)


@dataclass(frozen=True, eq=False)
class ReplayScores:
    """Per replay (B,): the fitness terms and what the success test needs, rad^2 unless said.

    Attributes:
        total: torso + joint + fall penalty.
        torso: torso error over motion + hold.
        joint: joint error over the 12 leg joints, motion + hold.
        fallen: fell anywhere in the episode (ramp to the end of the fall check) or diverged.
        fall_time: s from the motion's start to the fall (negative: before it), NaN if none.
        kept_range: (B, J) share of each judged leg joint's captured range the replay keeps (over the motion).
        kept_lean: (B,) the replay's peak torso lean over the motion and hold / the capture's peak; NaN when the
            capture leans less than :data:`sim.metrics.LEAN_MIN` (10 deg: not judged).
    """

    total: np.ndarray
    torso: np.ndarray
    joint: np.ndarray
    fallen: np.ndarray
    fall_time: np.ndarray
    kept_range: np.ndarray
    kept_lean: np.ndarray

    def take(self, rows: np.ndarray) -> "ReplayScores":
        """The scores of replays ``rows``."""
        return ReplayScores(*(getattr(self, f.name)[rows] for f in fields(self)))


def frame_errors(
    trace: PDTrace, motion: BoosterMotion, window: EpisodeWindow, features: MotionFeatures
) -> tuple[np.ndarray, np.ndarray]:
    """(B, F) joint error (the 12 leg joints) and torso error (roll, pitch) of each scored cycle (motion + hold, the
    hold against the capture's last frame), rad^2, as the replays are (a fall not charged)."""
    w = window.scored
    F = window.scored_frames
    legs = list(features.leg_columns)
    ref = hold_extend(motion.angles, F)[:, legs]
    je = np.mean((trace.joint_angles[:, w][:, :, legs] - ref[None]) ** 2, axis=2)
    rp = rpy_from_quat(trace.torso_quat[:, w])[..., :2]
    te = np.mean((rp - hold_extend(motion.torso, F)[None]) ** 2, axis=2)
    return je, te


def score_replays(
    trace: PDTrace,
    motion: BoosterMotion,
    window: EpisodeWindow,
    features: MotionFeatures,
    *,
    fall_penalty: float = 0.0,
    stopped: bool = True,
    range_charge: RangeCharge | None = None,
) -> ReplayScores:
    """Score replays of the episode (:func:`optim.league.episode.episode_commands`) against the capture.

    ``stopped``: the fallen replays were stopped at the fall, so each frame from there is charged
    :data:`sim.fitness.FALLEN_TORSO_ERROR` for the torso (their joints repeat the state at the fall).
    ``range_charge``: add the ranges' and the lean's charge (:class:`sim.range_fitness.RangeCharge`) to ``total``.
    """
    w = window.scored
    F = window.scored_frames
    je_frames, te_frames = frame_errors(trace, motion, window, features)
    fallen = np.asarray(trace.fallen) if trace.fallen is not None else np.zeros(trace.torso_pos.shape[0], bool)
    cycle = np.asarray(trace.fall_cycle) if trace.fall_cycle is not None else np.full(fallen.shape, -1)
    first = np.where(fallen, np.clip(cycle - window.motion_start, 0, F), F)
    if stopped:
        te_frames = np.where(np.arange(F)[None] >= first[:, None], FALLEN_TORSO_ERROR, te_frames)
    je, te = je_frames.mean(axis=1), te_frames.mean(axis=1)
    after = window.cycles - window.motion_start
    share = (after - np.clip(cycle - window.motion_start, 0, after)) / after
    total = je + te + np.where(fallen, fall_penalty * share, 0.0)
    m = window.motion
    kept = np.ones((fallen.shape[0], len(features.moving_joints)))
    for j, name in enumerate(features.moving_joints):
        col = motion.actuators.index(name)
        kept[:, j] = np.ptp(trace.joint_angles[:, m, col], axis=1) / features.ranges[name]
    lean = np.full(fallen.shape[0], np.nan)
    if features.lean_peak >= LEAN_MIN:
        rp_all = rpy_from_quat(trace.torso_quat[:, w])
        lean = torso_lean(rp_all[..., 0], rp_all[..., 1]).max(axis=1) / features.lean_peak
    if range_charge is not None:
        total = total + range_charge.charge_ratios(kept, None if np.isnan(lean).all() else lean)
    diverged = (trace.diverged if trace.diverged is not None else np.zeros_like(fallen)) | ~np.isfinite(total)
    total = np.where(diverged, DIVERGED_PENALTY, total)
    fall_time = np.where(fallen, (cycle - window.motion_start + 1) * AGENT_CYCLE, np.nan)
    return ReplayScores(total, te, je, fallen | diverged, fall_time, kept, lean)


class LeagueEvaluation(NamedTuple):
    """A population judged in the problem's worlds: ``cost`` (P,) rad^2, ``nominal`` the nominal replays' scores,
    ``stood`` (P,) the share of the K worlds in which each candidate stood."""

    cost: np.ndarray
    nominal: ReplayScores
    stood: np.ndarray


class LeagueProblem:
    """A :class:`mapping.booster.BoosterMotion`, its basis model and the batched replays that judge candidates.

    Args:
        motion: the mapped capture (50 Hz); its angles and torso target are the references.
        cfg: :class:`LeagueProblemCfg`.
        seed: the run's seed (draws its K - 1 perturbed worlds).
        engine: the replay engine (a new one on all cores if None).
    """

    def __init__(
        self,
        motion: BoosterMotion,
        cfg: LeagueProblemCfg = LeagueProblemCfg(),
        *,
        seed: int = 1,
        engine: PDReplayEngine | None = None,
    ) -> None:
        if not isinstance(motion, BoosterMotion):
            raise WorkbenchError(f"motion must be a mapping.booster.BoosterMotion, got {type(motion).__name__}")
        if abs(motion.fps - 1.0 / AGENT_CYCLE) > 1e-9:
            raise WorkbenchError(f"motion is at {motion.fps} Hz; the league's robots need 50 Hz frames")
        spec = cfg.spec
        if motion.num_frames < max(2, spec.num_params):
            raise WorkbenchError(
                f"the motion has {motion.num_frames} frames; a {spec.kind} basis with N = {spec.num_params} needs at "
                f"least {max(2, spec.num_params)} (use fewer parameters or a longer segment)"
            )
        self.motion, self.cfg, self.robot = motion, cfg, booster(motion.robot)
        self.engine = engine or PDReplayEngine(self.robot)
        if self.engine.robot.name != self.robot.name:
            raise WorkbenchError(f"engine: replays {self.engine.robot.name}, the motion is for {self.robot.name}")
        self.features = motion_features(motion)
        keep: set[str] = set()
        if cfg.keep_moving_leg and self.features.moving_leg is not None:
            side = LEG_PREFIXES[("left", "right").index(self.features.moving_leg)]
            keep = {side + d for d in MOVING_LEG_JOINTS}
        self.searched = tuple(
            c for c in self.features.leg_columns if motion.actuators[c] not in keep
        )  # columns of the searched traces
        self.lead_frames = cfg.lead_frames(self.robot.name)
        self.reference = led_angles(motion.angles, self.lead_frames)  # (T, n) the capture, led
        self.design = design_matrix(spec, motion.num_frames)  # (T, N)
        self.params0 = fit_traces(spec, self.reference[:, list(self.searched)])  # (L, N)
        self.window = episode_window(cfg.episode, self.robot, motion.num_frames)
        layout = self.engine.layout
        self.lower, self.upper = layout.lower, layout.upper
        m = load_booster_model(self.robot)
        self.seed = int(seed)
        rng = np.random.default_rng([int(seed), _WORLD_SEED])
        nominal = PDPerturbations.none(1, m.nbody, self.robot.num_actuated)
        drawn = self.draw_worlds(cfg.worlds - 1, rng) if cfg.worlds > 1 else None
        self.worlds = nominal if drawn is None else PDPerturbations.concat([nominal, drawn])

    @property
    def dim(self) -> int:
        """Length of a parameter vector, N x searched traces."""
        return int(self.params0.size)

    @property
    def searched_actuators(self) -> tuple[str, ...]:
        """Names of the searched traces."""
        return tuple(self.motion.actuators[c] for c in self.searched)

    def x0(self) -> np.ndarray:
        """The fit's parameters, trace-major (the search's start; its commands are the capture, led)."""
        return self.params0.reshape(-1).copy()

    def draw_worlds(self, size: int, rng: np.random.Generator) -> PDPerturbations:
        """``size`` perturbed worlds of this motion's episode (the push starts within the motion)."""
        return sample_pd_perturbations(
            self.cfg.perturbation,
            self.robot,
            size,
            self.window.cycles,
            rng,
            push_window=(self.window.motion_start, self.window.motion_start + self.motion.num_frames - 1),
        )

    def grow_worlds(self, total: int) -> None:
        """Judge every candidate in ``total`` worlds from now on: the run's K and ``total`` - K more, drawn from the
        same sizes with another stream of the run's seed (never the success test's margin worlds)."""
        extra = total - self.worlds.size
        if extra <= 0:
            raise WorkbenchError(f"grow_worlds: {total} worlds is not more than the {self.worlds.size} judged now")
        rng = np.random.default_rng([self.seed, _WORLD_SEED, 2])
        self.worlds = PDPerturbations.concat([self.worlds, self.draw_worlds(extra, rng)])

    def commands(self, population: np.ndarray) -> np.ndarray:
        """(P, T, n) commanded motion frames of (P, dim) parameter vectors, rad, within the joint ranges."""
        pop = np.atleast_2d(np.asarray(population, dtype=float))
        if pop.shape[1] != self.dim:
            raise WorkbenchError(f"a population must have shape (P, {self.dim}), got {pop.shape}")
        theta = pop.reshape(pop.shape[0], len(self.searched), -1) - self.params0[None]
        out = np.repeat(self.reference[None], pop.shape[0], axis=0)
        out[:, :, list(self.searched)] += np.matmul(theta, self.design.T).transpose(0, 2, 1)
        return np.clip(out, self.lower, self.upper)

    def fit_commands(self) -> np.ndarray:
        """(T, n) the least-squares fit of every trace (the "fit" baseline; no lead), within the ranges."""
        coef = fit_traces(self.cfg.spec, self.motion.angles)
        return np.clip(self.design @ coef.T, self.lower, self.upper)

    def replay(self, commands: np.ndarray, worlds: PDPerturbations | None = None, *, stop: bool = True) -> PDTrace:
        """Replay (B, T, n) motion commands in the episode; ``worlds``: one set per row (None: nominal)."""
        targets = episode_commands(self.cfg.episode, self.robot, commands)
        return self.engine.replay(targets, perturbations=worlds, stop_fallen=stop)

    def evaluate_commands(self, commands: np.ndarray) -> "LeagueEvaluation":
        """Costs (P,) of (P, T, n) commands in the K worlds, the nominal replays' scores, the share that stood."""
        c = np.asarray(commands, dtype=float)
        P, K = c.shape[0], self.worlds.size
        trace = self.replay(np.repeat(c, K, axis=0), self.worlds.take(np.tile(np.arange(K), P)))
        s = score_replays(
            trace,
            self.motion,
            self.window,
            self.features,
            fall_penalty=self.cfg.fall_penalty,
            range_charge=self.cfg.range_charge,
        )
        fell = s.fallen.reshape(P, K)
        cost = s.total.reshape(P, K).mean(axis=1) + self.cfg.fall_rate_cost * fell.mean(axis=1)
        return LeagueEvaluation(cost, s.take(np.arange(P) * K), 1.0 - fell.mean(axis=1))

    def evaluate(self, population: np.ndarray) -> "LeagueEvaluation":
        """Costs (P,) of (P, dim) parameter vectors, their nominal replays' scores, the share of worlds that stood."""
        return self.evaluate_commands(self.commands(population))
