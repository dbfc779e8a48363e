"""Batched physics replay of joint-angle motions with SimSpark's agent loop and the paper's protocol.

One call replays ``B`` candidate motions at once on :class:`mujoco.batch.Batch` (all cores, the
controller vectorised over the batch: Python runs once per 20 ms agent cycle, never per candidate
or per physics step). Episode protocol (paper §4):

1. *settle*: every candidate starts from the same state (zero pose, torso upright, soles on the
   ground) and commands the angles of its frame 0 for ``settle_time``;
2. *motion*: frame ``t`` is commanded in cycle ``t`` (50 Hz);
3. *hold*: the last frame is commanded for ``hold_time``.

Agent loop per cycle (SimSpark, nao-model.md §1.4-1.5): the agent reads the joint angles ``q``,
sends ``v = clip(K (q_target - q), +-6.1395 rad/s)``, and the server applies ``v`` in the *next*
cycle (one cycle of delay). Hinge velocity servos are the model's actuators (10 N m cap). Body
drag ``F = -c v, tau = -c w`` (c = 0.01) is computed per cycle, as SimSpark's one 20 ms ODE step
does, and applied as generalized forces.

Position controller (``ControllerConfig.kind == "position"``, the real Nao H25, :mod:`sim.robots`):
the commanded angle ``s`` moves toward the target by at most ``v_max_j * 20 ms`` per cycle
(``s += clip(q_target - s, +-v_max_j h)``), and the model's position servos track it. The model's
actuators are MuJoCo ``intvelocity`` servos, whose set-point integrates the commanded rate
``(s_k - s_{k-1}) / h``: within a cycle the set-point ramps linearly instead of jumping, as the
real robot's interpolation does, so a step command never drives a joint faster than its limit.

Balance feedback (:mod:`sim.feedback`, optional): from the first motion frame on, the agent adds to the
leg targets a correction of its torso's deviation from a reference (tilt and rate, read after each
cycle's physics), which then goes through the delay like any command.

Recorded per frame of motion + hold (after the cycle's physics): joint angles, torso position and
orientation, torso tilt and rate as the agent reads them, foot contact forces. Targets outside the joint ranges are clipped and the largest
excursion is reported per candidate (``Replay.target_clip``).
"""

from __future__ import annotations

import math
import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, fields
from typing import TypedDict, Unpack

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from nao_workbench.sim.errors import MotionError
from nao_workbench.sim.feedback import BalanceFeedback, FeedbackReference, feedback_corrections
from nao_workbench.sim.joints import NUM_JOINTS
from nao_workbench.sim.model import (
    AGENT_CYCLE,
    QPOS_JOINT0,
    QVEL_JOINT0,
    actuated_joints,
    load_model,
    robot_of_model,
    standing_qpos,
)
from nao_workbench.sim.orientation import rpy_from_quat, tilt_from_quat
from nao_workbench.sim.robots import ROBOTS, SIMSPARK_MAX_SPEED, ControllerKind, RobotProfile
from nao_workbench.sim.robots import robot as robot_profile

__all__ = [
    "ControllerConfig",
    "EpisodeConfig",
    "FallCriteria",
    "FeedbackRows",
    "Replay",
    "ReplayEngine",
    "TorsoPush",
    "check_targets",
    "episode_config",
]

MAX_SPEED = SIMSPARK_MAX_SPEED
"""SimSpark hinge speed clamp, rad/s (:data:`sim.robots.SIMSPARK_MAX_SPEED`)."""


@dataclass(frozen=True)
class ControllerConfig:
    """The agent's joint controller.

    Attributes:
        kind: ``"velocity"`` (SimSpark's velocity servos, the default) or ``"position"`` (speed-limited
            commanded angles tracked by position servos, the real H25); it must match the model's actuators.
        gain: K of ``v = K (q_target - q)``, 1/s (velocity kind). With one cycle of delay the discrete
            loop ``z^2 - z + K h = 0`` (h = 0.02 s) has real poles for ``K h <= 0.25``; 10 /s (K h = 0.2)
            tracks without overshoot.
        max_speed: speed clamp, rad/s: one value for every joint or 22 (one per joint).
        delay_cycles: cycles between reading q and the command taking effect (SimSpark: 1).
    """

    kind: ControllerKind = "velocity"
    gain: float = 10.0
    max_speed: float | tuple[float, ...] = MAX_SPEED
    delay_cycles: int = 1

    def __post_init__(self) -> None:
        if self.kind not in ("velocity", "position"):
            raise ValueError(f"controller kind must be one of velocity, position; got {self.kind!r}")
        if not (self.gain > 0 and math.isfinite(self.gain)):
            raise ValueError(f"controller gain must be > 0, got {self.gain}")
        speeds = np.atleast_1d(np.asarray(self.max_speed, dtype=float))
        if speeds.shape not in ((1,), (NUM_JOINTS,)) or not np.all(speeds > 0) or not np.all(np.isfinite(speeds)):
            raise ValueError(
                f"controller max_speed must be one or {NUM_JOINTS} finite values > 0 rad/s, got {self.max_speed}"
            )
        if self.delay_cycles not in (0, 1, 2, 3):
            raise ValueError(f"controller delay_cycles must be 0..3, got {self.delay_cycles}")


@dataclass(frozen=True)
class FallCriteria:
    """When a replay counts as a fall (checked on every recorded frame, settle included).

    Attributes:
        max_tilt: largest angle between the torso's up axis and the vertical, rad (default 60 deg:
            beyond the deepest lean of the paper's motions, and a Nao past it does not recover).
        min_height: lowest torso-centre height, m (default 0.20: the torso centre stands at 0.385,
            a deep squat keeps it above 0.25, a sitting or lying Nao is below 0.2).
    """

    max_tilt: float = ROBOTS["simspark"].fall_max_tilt
    min_height: float = ROBOTS["simspark"].fall_min_height


@dataclass(frozen=True)
class EpisodeConfig:
    """The replay protocol (paper §4)."""

    settle_time: float = 0.5
    """Time commanding frame 0 before the motion starts, s."""
    hold_time: float = 0.5
    """Time the last frame is held after the motion, s (errors still accumulate)."""
    drag: float = ROBOTS["simspark"].drag
    """SimSpark body drag coefficient (N s/m and N m s/rad)."""
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    fall: FallCriteria = field(default_factory=FallCriteria)
    stop_fallen: bool = False
    """Stop a candidate's physics at its fall (frozen there, like a diverged one; its records repeat
    the state at the fall). Saves the cost of simulating robots that cannot become good motions;
    the paper simulates every episode to its end (False)."""

    def __post_init__(self) -> None:
        for name in ("settle_time", "hold_time"):
            v = getattr(self, name)
            if not (0 <= v <= 10 and math.isfinite(v)):
                raise ValueError(f"episode {name} must be within 0..10 s, got {v}")
        if not self.drag >= 0:
            raise ValueError(f"episode drag must be >= 0, got {self.drag}")

    @property
    def settle_cycles(self) -> int:
        """Number of 20 ms settle cycles."""
        return int(round(self.settle_time / AGENT_CYCLE))

    @property
    def hold_cycles(self) -> int:
        """Number of 20 ms hold cycles."""
        return int(round(self.hold_time / AGENT_CYCLE))


class EpisodeProtocol(TypedDict, total=False):
    """The keyword arguments of :func:`episode_config`: the protocol fields of :class:`EpisodeConfig`."""

    settle_time: float
    hold_time: float


def episode_config(robot: "str | RobotProfile | None" = None, **protocol: Unpack[EpisodeProtocol]) -> EpisodeConfig:
    """The episode of a robot profile (default ``"simspark"``: equal to ``EpisodeConfig()``).

    The robot fixes the controller kind and speed limits, the fall thresholds, the drag and the
    default settle time (:attr:`RobotProfile.settle_time`); ``protocol`` sets ``settle_time`` and ``hold_time``.
    """
    p = robot_profile(robot)
    protocol.setdefault("settle_time", p.settle_time)
    speeds = p.speed_limits if len(set(p.speed_limits)) > 1 else p.speed_limits[0]
    return EpisodeConfig(
        drag=p.drag,
        controller=ControllerConfig(kind=p.controller, max_speed=speeds),
        fall=FallCriteria(max_tilt=p.fall_max_tilt, min_height=p.fall_min_height),
        **protocol,
    )


@dataclass(frozen=True, eq=False)
class Replay:
    """Measured result of a batched replay. F = motion frames + hold frames, recorded at 50 Hz.

    Attributes:
        qpos: (B, F, nq) full state positions per frame (torso pose + joint angles), for display.
        joint_angles: (B, F, 22) measured joint angles, rad.
        torso_rpy: (B, F, 3) torso (roll, pitch, yaw), rad (:mod:`sim.orientation`).
        torso_height: (B, F) torso-centre height above the ground, m.
        foot_forces: (B, F, 2) summed normal contact force on the left and right sole, N.
        fallen: (B,) fall flag (:class:`FallCriteria`, over settle + motion + hold).
        fall_time: (B,) time of the first fall frame from the motion start, s (NaN if none; negative: during settle).
        diverged: (B,) the simulation went unstable (NaN / runaway); its records after that repeat the last good frame.
        target_clip: (B,) largest target excursion beyond a joint range that was clipped, rad.
        num_motion_frames: frames of the motion (the rest of F is the hold).
        max_joint_speed: (B, F, 22) largest |joint velocity| over each cycle's physics steps, rad/s
            (only with ``diagnostics=True``, else None).
        max_torque: (B, F, 22) largest |actuator torque| over each cycle's physics steps, N m (idem).
        torso_rate: (B, F, 3) torso angular velocity in the torso frame, rad/s (what a gyro reads), or None.
        torso_tilt: (B, F, 2) torso roll and pitch as the agent loop reads them, rad, or None.
    """

    qpos: np.ndarray
    joint_angles: np.ndarray
    torso_rpy: np.ndarray
    torso_height: np.ndarray
    foot_forces: np.ndarray
    fallen: np.ndarray
    fall_time: np.ndarray
    diverged: np.ndarray
    target_clip: np.ndarray
    num_motion_frames: int
    max_joint_speed: np.ndarray | None = None
    max_torque: np.ndarray | None = None
    torso_rate: np.ndarray | None = None
    torso_tilt: np.ndarray | None = None

    @property
    def batch_size(self) -> int:
        return int(self.qpos.shape[0])

    @property
    def num_frames(self) -> int:
        return int(self.qpos.shape[1])

    def rows(self, idx: np.ndarray | slice) -> "Replay":
        """The replays of the candidates ``idx`` (an index array or slice)."""

        def opt(a: np.ndarray | None) -> np.ndarray | None:
            return None if a is None else a[idx]

        return Replay(
            self.qpos[idx],
            self.joint_angles[idx],
            self.torso_rpy[idx],
            self.torso_height[idx],
            self.foot_forces[idx],
            self.fallen[idx],
            self.fall_time[idx],
            self.diverged[idx],
            self.target_clip[idx],
            self.num_motion_frames,
            opt(self.max_joint_speed),
            opt(self.max_torque),
            opt(self.torso_rate),
            opt(self.torso_tilt),
        )

    @classmethod
    def concat(cls, parts: "list[Replay]") -> "Replay":
        """The replays of several batches as one, in order."""

        def cat(name: str) -> np.ndarray | None:
            arrays = [getattr(p, name) for p in parts]
            return None if arrays[0] is None else np.concatenate(arrays)

        names = [f.name for f in fields(cls) if f.name != "num_motion_frames"]
        # cat gives None only for the optional arrays (None in every part), which the dataclass cannot express per key
        return cls(**{n: cat(n) for n in names}, num_motion_frames=parts[0].num_motion_frames)  # type: ignore[arg-type]

    def candidate(self, i: int) -> "Replay":
        """The replay of candidate ``i`` alone (batch size 1)."""
        return self.rows(slice(i, i + 1))

    def feedback_reference(self, i: int = 0) -> FeedbackReference:
        """What the torso of replay ``i`` does per frame (:class:`sim.feedback.FeedbackReference`): the reference
        the balance feedback holds a perturbed replay of the same targets to."""
        if self.torso_rate is None or self.torso_tilt is None:
            raise ValueError("this replay recorded no torso rate and tilt")
        return FeedbackReference(self.torso_tilt[i], self.torso_rate[i])


def check_targets(targets: np.ndarray) -> np.ndarray:
    """Validate replay targets: (B, T, 22) or (T, 22), finite; returns them as (B, T, 22) floats."""
    t = np.asarray(targets, dtype=float)
    if t.ndim == 2:
        t = t[None]
    if t.ndim != 3 or t.shape[2] != NUM_JOINTS:
        raise MotionError(
            f"replay targets must have shape (batch, frames, {NUM_JOINTS}) or (frames, {NUM_JOINTS}), got {t.shape}"
        )
    if t.shape[0] < 1 or t.shape[1] < 1:
        raise MotionError(f"replay targets need at least one candidate and one frame, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        bad = np.argwhere(~np.isfinite(t))[0]
        raise MotionError(f"replay targets contain NaN or inf (candidate {bad[0]}, frame {bad[1]}, joint {bad[2]})")
    return t


def dof_ancestry(m: mujoco.MjModel) -> np.ndarray:
    """(nv, nbody) 0/1 matrix: dof j moves body b (its body is b or an ancestor of b)."""
    A = np.zeros((m.nv, m.nbody))
    for b in range(1, m.nbody):
        a = b
        while a > 0:
            for j in range(m.body_dofadr[a], m.body_dofadr[a] + m.body_dofnum[a]):
                A[j, b] = 1.0
            a = m.body_parentid[a]
    return A


def _drag_generalized(
    cvel: np.ndarray,
    cdof: np.ndarray,
    xipos: np.ndarray,
    subtree_com: np.ndarray,
    ancestry: np.ndarray,
    c: float,
    qfrc: np.ndarray,
) -> None:
    """SimSpark's body drag ``F = -c v``, ``tau = -c w`` at every body's CoM, as generalized forces (B, nv).

    ``cvel`` rows are [angular w, linear velocity of the point at the root's subtree CoM ``p``];
    the CoM velocity is ``v = v_p + w x r`` with ``r = xipos - p``. The body wrench, taken to ``p``,
    is ``[tau + r x F, F]``, and dof j (motion axis ``cdof[j]`` about ``p``) feels the sum of the
    wrenches of the bodies it moves: ``qfrc_j = cdof_j . sum_b A[j, b] wrench_b``. Computed once per
    20 ms cycle and held (as SimSpark's drag acts once per 20 ms ODE step), this costs one small
    matrix product instead of a body Jacobian per body and physics step.
    """
    w = cvel[:, 1:, :3]
    r = xipos[:, 1:] - subtree_com[:, 1:2]
    v = cvel[:, 1:, 3:].copy()
    v[..., 0] += w[..., 1] * r[..., 2] - w[..., 2] * r[..., 1]
    v[..., 1] += w[..., 2] * r[..., 0] - w[..., 0] * r[..., 2]
    v[..., 2] += w[..., 0] * r[..., 1] - w[..., 1] * r[..., 0]
    wrench = np.empty_like(cvel[:, 1:])
    # torque about p: -c w + r x (-c v)
    wrench[..., 0] = w[..., 0] + r[..., 1] * v[..., 2] - r[..., 2] * v[..., 1]
    wrench[..., 1] = w[..., 1] + r[..., 2] * v[..., 0] - r[..., 0] * v[..., 2]
    wrench[..., 2] = w[..., 2] + r[..., 0] * v[..., 1] - r[..., 1] * v[..., 0]
    wrench[..., 3:] = v
    wrench *= -c
    per_dof = ancestry[:, 1:] @ wrench  # (B, nv, 6): the wrenches each dof carries
    np.einsum("bjk,bjk->bj", cdof, per_dof, out=qfrc)


@dataclass(frozen=True, eq=False)
class FeedbackRows:
    """Balance feedback of each simulation of a batch (:mod:`sim.feedback`): gains and reference per row,
    one filter and cap.

    Attributes:
        gains: (B, 8) in :data:`sim.feedback.GAIN_NAMES` order.
        smoothing: weight of the newest rate reading in the low-pass.
        max_correction: cap of each joint's correction, rad.
        tilt: (B, F', 2) reference torso roll and pitch per recorded frame, rad, or None (upright).
        rate: (B, F', 3) reference torso rate per recorded frame, rad/s, or None (still).
    """

    gains: np.ndarray
    smoothing: float
    max_correction: float
    tilt: np.ndarray | None = None
    rate: np.ndarray | None = None

    @classmethod
    def of(
        cls,
        feedback: "BalanceFeedback | FeedbackRows | None",
        batch: int,
        reference: "FeedbackReference | None" = None,
    ) -> "FeedbackRows | None":
        """Rows for a batch of ``batch``: one feedback (and ``reference``) for all, or rows as given (checked);
        None: open loop."""
        if feedback is None:
            return None
        if isinstance(feedback, BalanceFeedback):
            if not feedback.active:
                return None
            rows = cls(np.repeat(feedback.gains()[None], batch, axis=0), feedback.smoothing, feedback.max_correction)
            if reference is not None:
                rows = rows.with_reference(
                    np.repeat(reference.tilt[None], batch, axis=0), np.repeat(reference.rate[None], batch, axis=0)
                )
            return rows
        g = np.asarray(feedback.gains, dtype=float)
        if g.shape != (batch, 8) or not np.all(np.isfinite(g)):
            raise ValueError(f"feedback gains must be finite and of shape ({batch}, 8), got {g.shape}")
        if (feedback.tilt is None) != (feedback.rate is None) or (
            feedback.tilt is not None and (feedback.tilt.shape[0] != batch or feedback.rate.shape[0] != batch)  # type: ignore[union-attr]
        ):
            raise ValueError(f"feedback references must come as tilt and rate, one row per simulation ({batch})")
        return cls(g, float(feedback.smoothing), float(feedback.max_correction), feedback.tilt, feedback.rate)

    def with_reference(self, tilt: np.ndarray, rate: np.ndarray) -> "FeedbackRows":
        """These rows with the (B, F', 2) tilt and (B, F', 3) rate references."""
        return FeedbackRows(self.gains, self.smoothing, self.max_correction, tilt, rate)

    def take(self, ids: np.ndarray) -> "FeedbackRows":
        def sub(a: np.ndarray | None) -> np.ndarray | None:
            return None if a is None else a[ids]

        return FeedbackRows(self.gains[ids], self.smoothing, self.max_correction, sub(self.tilt), sub(self.rate))


@dataclass(frozen=True, eq=False)
class TorsoPush:
    """A horizontal force on the torso of each simulation for a few cycles of the motion.

    Attributes:
        force: (B, 3) world-frame force, N.
        start: (B,) first motion frame (cycle after the settle phase) of the push.
        cycles: number of 20 ms cycles it lasts.
    """

    force: np.ndarray
    start: np.ndarray
    cycles: int


class ReplayEngine:
    """Reusable batched replayer on all cores.

    A replay of B candidates is split into one shard per worker thread (``nthread``, 0 = all CPUs);
    each shard is one single-threaded :class:`mujoco.batch.Batch` (kept between calls) driven by
    its own agent loop. ``Batch.step`` releases the GIL, so one shard's Python controller overlaps
    with the other shards' physics; every simulation is independent, so the result does not depend
    on the split. Not shared between Python threads: each thread (the optimiser, the GUI) owns its
    engine; a lock serialises accidental concurrent use.
    """

    def __init__(
        self,
        config: EpisodeConfig | None = None,
        *,
        nthread: int = 0,
        model: mujoco.MjModel | None = None,
        robot: "str | RobotProfile | None" = None,
    ):
        """``robot`` picks the profile (default: the one ``model`` was built for, else ``"simspark"``);
        ``model`` replaces the profile's model; ``config`` defaults to :func:`episode_config` of the robot."""
        self.robot = robot_profile(robot) if robot is not None or model is None else robot_of_model(model)
        self.config = config or episode_config(self.robot)
        self.model = model or load_model(robot=self.robot)
        kind, na = self.config.controller.kind, self.model.na
        if (kind == "position") != (na == self.model.nu and na > 0):
            raise ValueError(
                f"controller kind {kind!r} does not fit the model of robot {self.robot.name!r} "
                f"({'position' if na else 'velocity'} servos); use episode_config({self.robot.name!r})"
            )
        if isinstance(nthread, bool) or not isinstance(nthread, int) or nthread < 0:
            raise ValueError(f"nthread must be 0 (all CPUs) or a positive number of threads, got {nthread!r}")
        self.nthread = nthread
        self.workers = nthread or os.cpu_count() or 1
        self._pool: ThreadPoolExecutor | None = None
        steps = AGENT_CYCLE / self.model.opt.timestep
        if abs(steps - round(steps)) > 1e-9:
            raise ValueError(f"the physics timestep {self.model.opt.timestep} s does not divide the 20 ms agent cycle")
        self.substeps = int(round(steps))
        self._batches: dict[tuple[int, int], mjbatch.Batch] = {}
        self._lock = threading.Lock()
        self._q0 = standing_qpos(self.model)
        self._lo, self._hi = self.robot.lower_limits(), self.robot.upper_limits()
        cols = actuated_joints(self.model)
        self._act_joints = None if np.array_equal(cols, np.arange(NUM_JOINTS)) else cols
        m = self.model
        self._sensor = {
            name: slice(m.sensor(name).adr[0], m.sensor(name).adr[0] + m.sensor(name).dim[0])
            for name in ("l_foot_force", "r_foot_force")
        }
        self._torso = m.body("torso").id
        self._ancestry = dof_ancestry(m)
        self._stop_fallen = bool(self.config.stop_fallen)

    def _batch(self, shard: int, ids: np.ndarray) -> mjbatch.Batch:
        """The single-threaded batch of shard ``shard`` for the simulations ``ids`` (one per size)."""
        key = (shard, len(ids))
        b = self._batches.get(key)
        if b is None:
            b = mjbatch.Batch(self.model, nsim=len(ids), nthread=1, persistent=True)
            self._batches[key] = b
        return b

    def _sharded(
        self,
        targets: np.ndarray,
        delays: np.ndarray,
        push: "TorsoPush | None",
        diagnostics: bool,
        batch_for: "Callable[[int, np.ndarray], mjbatch.Batch]",
        feedback: "FeedbackRows | None" = None,
    ) -> Replay:
        """Run :meth:`_episode` on one shard per worker, in parallel, and join the results in order."""
        B = targets.shape[0]
        shards = [ids for ids in np.array_split(np.arange(B), min(self.workers, B)) if len(ids)]

        def run(shard: int) -> Replay:
            ids = shards[shard]
            sub = None if push is None else TorsoPush(push.force[ids], push.start[ids], push.cycles)
            fb = None if feedback is None else feedback.take(ids)
            return self._episode(batch_for(shard, ids), targets[ids], delays[ids], sub, diagnostics, fb)

        if len(shards) == 1:
            return run(0)
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=self.workers, thread_name_prefix="replay")
        return Replay.concat(list(self._pool.map(run, range(len(shards)))))

    def close(self) -> None:
        """Stop the worker threads (the engine can still be used; they start again)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    @property
    def physics_steps_per_frame(self) -> int:
        """Physics steps per 20 ms agent cycle."""
        return self.substeps

    def episode_cycles(self, num_frames: int) -> int:
        """Agent cycles of one episode for a motion of ``num_frames`` frames (settle + motion + hold)."""
        return self.config.settle_cycles + num_frames + self.config.hold_cycles

    def replay(
        self,
        targets: np.ndarray,
        *,
        diagnostics: bool = False,
        stop_fallen: bool | None = None,
        feedback: "BalanceFeedback | FeedbackRows | None" = None,
        reference: "FeedbackReference | None" = None,
    ) -> Replay:
        """Replay (B, T, 22) or (T, 22) target angles (rad, NAOqi); see the module docstring.

        With ``diagnostics`` the physics steps one substep at a time to record the largest joint
        speed and actuator torque within each cycle (slower; for tests of the motor model).
        ``stop_fallen`` overrides :attr:`EpisodeConfig.stop_fallen` for this call. ``feedback``
        closes the balance loop (:mod:`sim.feedback`) around ``reference`` (default: upright and still): one
        for every simulation, or one row each.
        """
        t = check_targets(targets)
        fb = FeedbackRows.of(feedback, t.shape[0], reference)
        with self._lock:
            self._stop_fallen = bool(self.config.stop_fallen if stop_fallen is None else stop_fallen)
            try:
                return self._replay(t, diagnostics, fb)
            finally:
                self._stop_fallen = bool(self.config.stop_fallen)

    def _replay(self, targets: np.ndarray, diagnostics: bool, feedback: "FeedbackRows | None" = None) -> Replay:
        delays = np.full(targets.shape[0], self.config.controller.delay_cycles, dtype=int)
        return self._sharded(targets, delays, None, diagnostics, self._batch, feedback)

    def _episode(
        self,
        b: mjbatch.Batch,
        targets: np.ndarray,
        delays: np.ndarray,
        push: TorsoPush | None,
        diagnostics: bool = False,
        feedback: FeedbackRows | None = None,
    ) -> Replay:
        """The agent loop over one batch: ``delays`` (B,) cycles per simulation, an optional torso push
        and balance feedback."""
        cfg, m = self.config, self.model
        B, T, _ = targets.shape
        clipped = np.clip(targets, self._lo, self._hi)
        target_clip = np.abs(clipped - targets).reshape(B, -1).max(axis=1)
        S, H = cfg.settle_cycles, cfg.hold_cycles
        F = T + H
        b.reset(keyframe=0, stage=mujoco.mjtStage.mjSTAGE_NONE)
        qpos, qvel, ctrl, xfrc = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl"), b.bind("xfrc_applied")
        qfrc = b.bind("qfrc_applied")
        qpos[:] = self._q0
        qvel[:] = 0.0
        ctrl[:] = 0.0
        xfrc[:] = 0.0
        qfrc[:] = 0.0
        b.forward(stage=mujoco.mjtStage.mjSTAGE_VEL)
        cvel, xipos, subtree_com, sensordata = (
            b.bind("cvel"),
            b.bind("xipos"),
            b.bind("subtree_com"),
            b.bind("sensordata"),
        )
        cdof = b.bind("cdof")

        out_qpos = np.empty((B, F, m.nq))
        out_force = np.empty((B, F, 2))
        fallen = np.zeros(B, dtype=bool)
        fall_cycle = np.full(B, -1, dtype=int)
        diverged = np.zeros(B, dtype=bool)
        last_good = qpos.copy()
        delays = np.asarray(delays, dtype=int)
        ring = int(delays.max(initial=0)) + 1
        history = np.zeros((ring, B, NUM_JOINTS))  # history[k % ring]: the command computed in cycle k
        rows = np.arange(B)
        K, drag = cfg.controller.gain, cfg.drag
        vmax = np.broadcast_to(np.asarray(cfg.controller.max_speed, dtype=float), (NUM_JOINTS,))
        act_joints = slice(None) if self._act_joints is None else self._act_joints
        position = cfg.controller.kind == "position"
        if position:  # the commanded angles start at the start pose; the servos' set-points with them
            setpoint = np.repeat(self._q0[None, QPOS_JOINT0:], B, axis=0)
            step_max = vmax * AGENT_CYCLE
            b.bind("act")[:] = setpoint[:, act_joints]
        cos_max_tilt, min_h = math.cos(cfg.fall.max_tilt), cfg.fall.min_height
        feet = np.array([self._sensor["l_foot_force"].start, self._sensor["r_foot_force"].start])
        torso = self._torso
        stop_fallen = self._stop_fallen
        alive = np.ones(B, dtype=bool)
        if diagnostics:
            act_force = b.bind("actuator_force")
            out_speed = np.zeros((B, F, NUM_JOINTS))
            out_torque = np.zeros((B, F, NUM_JOINTS))
        joints_q = qpos[:, QPOS_JOINT0:]
        out_rate = np.empty((B, F, 3))
        out_tilt = np.empty((B, F, 2))
        if feedback is not None:  # deviations from the reference: tilt (rad) and low-passed rate (rad/s, torso frame)
            rate_error = np.zeros((B, 3))
            tilt_error = np.zeros((B, 2))
            smoothing, cap = feedback.smoothing, feedback.max_correction
            last_ref = None if feedback.tilt is None else feedback.tilt.shape[1] - 1
        for k in range(S + T + H):
            frame = min(max(k - S, 0), T - 1)
            command = history[k % ring]
            goal = clipped[:, frame]
            if feedback is not None and k > S:  # closed from the first motion frame's reading: the settle is the stand
                goal = np.clip(
                    goal + feedback_corrections(feedback.gains, tilt_error, rate_error, cap), self._lo, self._hi
                )
            if position:  # rate of the commanded angle, which moves at most v_max h per cycle
                np.subtract(goal, setpoint, out=command)
                np.clip(command, -step_max, step_max, out=command)
                setpoint += command
                command /= AGENT_CYCLE
            else:
                np.subtract(goal, joints_q, out=command)
                command *= K
                np.clip(command, -vmax, vmax, out=command)
            applied = history[(k - delays) % ring, rows]  # slots not yet written hold zeros
            ctrl[:] = applied if self._act_joints is None else applied[:, self._act_joints]
            if drag > 0:
                _drag_generalized(cvel, cdof, xipos, subtree_com, self._ancestry, drag, qfrc)
            if push is not None:
                on = (k - S >= push.start) & (k - S < push.start + push.cycles)
                xfrc[:, torso, :3] = np.where(on[:, None], push.force, 0.0)
            ids = None if alive.all() else np.flatnonzero(alive)
            if ids is None or ids.size:
                if diagnostics:
                    f = max(k - S, 0)
                    for _ in range(self.substeps):
                        b.step(ids=ids, nstep=1, stage=mujoco.mjtStage.mjSTAGE_VEL)
                        if k >= S:
                            np.maximum(out_speed[:, f], np.abs(qvel[:, QVEL_JOINT0:]), out=out_speed[:, f])
                            out_torque[:, f, act_joints] = np.maximum(out_torque[:, f, act_joints], np.abs(act_force))
                else:
                    b.step(ids=ids, nstep=self.substeps, stage=mujoco.mjtStage.mjSTAGE_VEL)
            # divergence: non-finite or runaway state (NaN fails the comparison); freeze the last good state
            bad = alive & ~((np.abs(qvel).max(axis=1) < 1e3) & np.isfinite(qpos.sum(axis=1)))
            if bad.any():
                diverged |= bad
                alive &= ~bad
                qpos[bad] = last_good[bad]
                qvel[bad] = 0.0
            np.copyto(last_good, qpos, where=alive[:, None])
            if k >= S:  # what an agent's IMU reads after this cycle (the reference of the balance feedback)
                tilt_now = tilt_from_quat(qpos[:, 3:7])
            if feedback is not None and k >= S:  # its deviations from the reference
                tilt_error[:] = tilt_now
                rate = qvel[:, 3:6]
                if last_ref is not None:
                    r = min(k - S, last_ref)
                    tilt_error -= feedback.tilt[:, r]  # type: ignore[index]
                    rate = rate - feedback.rate[:, r]  # type: ignore[index]
                rate_error *= 1.0 - smoothing
                rate_error += smoothing * rate
            quat = qpos[:, 3:7]
            up_z = 1.0 - 2.0 * (quat[:, 1] ** 2 + quat[:, 2] ** 2) / np.einsum("ij,ij->i", quat, quat)
            down = alive & ~fallen & ((up_z < cos_max_tilt) | (qpos[:, 2] < min_h))
            if down.any():
                fallen |= down
                fall_cycle[down] = k
                if stop_fallen:
                    alive &= ~down
            if k >= S:
                f = k - S
                out_qpos[:, f] = qpos
                out_rate[:, f] = qvel[:, 3:6]
                out_tilt[:, f] = tilt_now
                out_force[:, f] = sensordata[:, feet]
                out_force[diverged, f] = 0.0
        fallen |= diverged
        fall_time = np.where(fall_cycle >= 0, (fall_cycle - S + 1) * AGENT_CYCLE, np.nan)
        fall_time = np.where(diverged & np.isnan(fall_time), 0.0, fall_time)
        return Replay(
            qpos=out_qpos,
            joint_angles=out_qpos[:, :, QPOS_JOINT0:],
            torso_rpy=rpy_from_quat(out_qpos[:, :, 3:7]),
            torso_height=out_qpos[:, :, 2].copy(),
            foot_forces=out_force,
            fallen=fallen,
            fall_time=fall_time,
            diverged=diverged,
            target_clip=target_clip,
            num_motion_frames=T,
            max_joint_speed=out_speed if diagnostics else None,
            max_torque=out_torque if diagnostics else None,
            torso_rate=out_rate,
            torso_tilt=out_tilt,
        )
