"""A Nao that cannot fall: the torso welded to the world where it stands.

Used as the reference of what a motion looks like when balance is no issue (the "captured motion
on a robot that cannot fall" of the success test, :mod:`optim.success`): same bodies, joints,
actuators and state layout as :func:`sim.model.load_model` (so :class:`sim.rollout.ReplayEngine`
replays on it unchanged), plus one weld equality constraint that holds the torso at its standing
pose (upright, at the robot profile's stand height). The legs still touch the floor and push on it.

:func:`capture_welded_engine` holds the torso on the *captured* torso's path instead (the captured roll and pitch, the
root where the captured pose stands on its support foot, :func:`sim.metrics.reference_world_qpos`): the captured
motion performed with its lean, lifts and planted feet in the world, balance still no issue. The success test's
world-frame criteria (lifts, planted feet, lean; :mod:`optim.success`) are measured on it: on the upright weld a lean is
removed by construction and a leaning stance foot leaves the floor.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import mujoco
import numpy as np

from nao_workbench.sim.motion import Motion
from nao_workbench.sim.robots import RobotProfile, robot
from nao_workbench.sim.rollout import FeedbackRows, ReplayEngine
from nao_workbench.sim.servos import ServoModel, apply_servos

ANCHOR = "torso_anchor"
"""The mocap body the torso of :func:`capture_welded_model` is welded to."""

__all__ = ["welded_torso_model", "capture_welded_model", "capture_welded_engine", "CaptureWeldedEngine"]


def welded_torso_model(robot_name: "str | RobotProfile | None" = None, *, lift: float = 0.0) -> mujoco.MjModel:
    """The Nao model of a robot profile (default ``"simspark"``) with its torso welded to the world at
    the standing pose (cached; do not modify); ``lift`` (m) holds it that much higher (``lift`` 0.1: the
    feet hang free, as a robot held up for servo identification). A servo variant's servos are applied."""
    if not (math.isfinite(lift) and 0.0 <= lift <= 1.0):
        raise ValueError(f"lift must be within 0..1 m, got {lift}")
    profile = robot(robot_name)
    m = _welded(profile.base_name, float(lift))
    return m if profile.servos is None else _with_servos(m, profile.servos)


@functools.lru_cache(maxsize=4)
def _with_servos(m: mujoco.MjModel, servos: ServoModel) -> mujoco.MjModel:
    return apply_servos(m, servos)


@functools.lru_cache(maxsize=4)
def _welded(name: str, lift: float = 0.0) -> mujoco.MjModel:
    spec = mujoco.MjSpec.from_file(str(robot(name).model_path))
    eq = spec.add_equality()
    eq.type = mujoco.mjtEq.mjEQ_WELD
    eq.objtype = mujoco.mjtObj.mjOBJ_BODY
    eq.name1 = "torso"
    eq.name2 = "world"
    eq.solref = np.array([0.002, 1.0])
    # data: anchor (3), relative pose (3 + 4), torque scale; an all-zero quaternion means "the pose at
    # qpos0", which is the standing torso (upright, at the profile's stand height: the zero pose stands on its soles)
    data = np.zeros(12)
    data[10] = 1.0
    if lift:  # the world's pose in the torso frame: the standing torso raised by lift
        data[3:6] = (0.0, 0.0, -(robot(name).stand_height + lift))
        data[6] = 1.0
    eq.data = data
    return spec.compile()


def capture_welded_model(robot_name: "str | RobotProfile | None" = None) -> mujoco.MjModel:
    """The Nao model of a robot profile with its torso welded to a mocap body (:data:`ANCHOR`, the last body, so every
    other body keeps its id) that :class:`CaptureWeldedEngine` moves along a path (cached; do not modify)."""
    profile = robot(robot_name)
    m = _anchored(profile.base_name)
    return m if profile.servos is None else _with_servos(m, profile.servos)


@functools.lru_cache(maxsize=4)
def _anchored(name: str) -> mujoco.MjModel:
    spec = mujoco.MjSpec.from_file(str(robot(name).model_path))
    spec.worldbody.add_body(name=ANCHOR, mocap=True)
    eq = spec.add_equality()
    eq.type = mujoco.mjtEq.mjEQ_WELD
    eq.objtype = mujoco.mjtObj.mjOBJ_BODY
    eq.name1 = "torso"
    eq.name2 = ANCHOR
    eq.solref = np.array([0.002, 1.0])
    data = np.zeros(12)  # the torso's pose in the anchor's frame: the same pose (identity), full torque scale
    data[6] = 1.0
    data[10] = 1.0
    eq.data = data
    return spec.compile()


class _AnchoredBatch:
    """A :class:`mujoco.batch.Batch` whose anchor follows ``path`` ((N, 7) root pose per motion frame): before each
    agent cycle's step the anchor is put at the frame that cycle records (the settle ramps from the standing pose to
    frame 0, the hold keeps the last frame)."""

    def __init__(self, batch: Any, path: np.ndarray, stand: np.ndarray, settle: int) -> None:
        self._b, self._path, self._stand, self._settle, self._cycle = batch, path, stand, settle, 0
        self._pos, self._quat = batch.bind("mocap_pos"), batch.bind("mocap_quat")

    def __getattr__(self, name: str) -> Any:
        return getattr(self._b, name)

    def _place(self) -> None:
        f = self._cycle - self._settle
        if f >= 0:
            pose = self._path[min(f, len(self._path) - 1)]
        else:  # settle: from the stand to frame 0 over its first half, then held
            w = min(1.0, (self._cycle + 1) / max(1, self._settle // 2))
            pose = np.concatenate(
                [(1 - w) * self._stand[:3] + w * self._path[0, :3], _slerp(self._stand[3:], self._path[0, 3:], w)]
            )
        self._pos[:] = pose[:3]
        self._quat[:] = pose[3:7]

    def reset(self, *args: Any, **kwargs: Any) -> None:
        self._b.reset(*args, **kwargs)
        self._cycle = 0
        self._place()

    def step(self, ids: Any = None, nstep: int = 1, stage: int = 0) -> None:
        self._place()
        self._b.step(ids=ids, nstep=nstep, stage=stage)
        self._cycle += 1


def _slerp(q0: np.ndarray, q1: np.ndarray, w: float) -> np.ndarray:
    d = float(np.dot(q0, q1))
    if d < 0:
        q1, d = -q1, -d
    if d > 0.9995:
        q = q0 + w * (q1 - q0)
    else:
        th = math.acos(d)
        q = (math.sin((1 - w) * th) * q0 + math.sin(w * th) * q1) / math.sin(th)
    return q / np.linalg.norm(q)


class CaptureWeldedEngine(ReplayEngine):
    """A :class:`sim.rollout.ReplayEngine` on :func:`capture_welded_model` whose torso follows ``path`` ((N, 7) root
    position and quaternion per motion frame, the hold keeping the last): balance is no issue, and the torso leans and
    moves as captured. Only :meth:`replay` (one nominal world per target); no perturbed replays."""

    def __init__(self, path: np.ndarray, *, robot_name: "str | RobotProfile | None" = None, nthread: int = 0) -> None:
        super().__init__(model=capture_welded_model(robot_name), robot=robot(robot_name), nthread=nthread)
        p = np.asarray(path, dtype=float)
        if p.ndim != 2 or p.shape[1] < 7 or not len(p) or not np.isfinite(p[:, :7]).all():
            raise ValueError(f"the torso path must be a finite (N, 7) array, got shape {p.shape}")
        self.path = p[:, :7].copy()

    def _replay(self, targets: np.ndarray, diagnostics: bool, feedback: FeedbackRows | None = None) -> Any:
        delays = np.full(targets.shape[0], self.config.controller.delay_cycles, dtype=int)
        stand = self._q0[:7]
        settle = self.config.settle_cycles

        def anchored(shard: int, ids: np.ndarray) -> Any:
            return _AnchoredBatch(self._batch(shard, ids), self.path, stand, settle)

        return self._sharded(targets, delays, None, diagnostics, anchored, feedback)


def capture_welded_engine(
    motion: Motion,
    robot_name: "str | RobotProfile | None" = None,
    *,
    pelvis: np.ndarray | None = None,
    upright: bool = False,
    nthread: int = 0,
) -> CaptureWeldedEngine:
    """The :class:`CaptureWeldedEngine` of ``motion``: its torso on the captured pose's world path
    (:func:`sim.metrics.reference_world_qpos` with ``pelvis``, the mapped lower-body orientation:
    :func:`optim.success.capture_pelvis`); ``upright``: the torso held upright on that path (the lean removed)."""
    from nao_workbench.sim.metrics import reference_world_qpos

    model = capture_welded_model(robot_name)
    tilt = np.zeros((motion.num_frames, 2)) if upright else pelvis
    return CaptureWeldedEngine(
        reference_world_qpos(motion, model, pelvis=tilt)[:, :7], robot_name=robot_name, nthread=nthread
    )
