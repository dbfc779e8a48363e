"""The Booster T1 / K1 kinematics the mapping needs, read from their MJCFs (rcsssmj 0.2.1's models).

Both robots share one joint layout by actuator name (:func:`sim.pd_replay.booster_layout`, the
robot's actuator order): ``he1 he2`` head yaw, pitch; per arm ``ae1..ae4`` shoulder pitch, shoulder
roll, upper-arm twist (the MJCF's ``*_Elbow_Pitch``: its axis runs along the upper arm) and elbow
bend (``*_Elbow_Yaw``); ``te1`` the T1's waist yaw (the legs hang from the waist body); per leg
``le1..le6`` hip pitch, hip roll, hip yaw, knee, ankle pitch, ankle roll. Zero pose: arms out
sideways (a T-pose), legs straight down.

The 15 OpenNI points of a Booster (:data:`BOOSTER_POINTS`, :func:`booster_skeleton`, MuJoCo forward
kinematics) are the counterparts of :data:`mapping.frames.NAO_SKELETON_POINTS`: the torso is the
centre of the shoulders and hips (the Nao's torso centre is; the T1's torso body origin sits 6 cm
behind its hips and shoulders, which would pitch its lower-body frame by 28 deg), the shoulder is the
shoulder-roll anchor (it lies on the pitch axis, so both shoulder joints turn the arm about it),
the elbow the elbow-bend anchor, the hand the tip of the hand link's collision geometry on the
forearm axis; hip, knee and foot the hip-pitch, knee and ankle-pitch anchors. Their frames at the
zero pose are the robot's own rest frames (:func:`booster_rest_frames`), which the torso target
compares with the human's as for the Nao.

:class:`Hinge` holds each joint's zero-pose anchor and axis in torso coordinates (torso at the
origin, upright; the T1's waist at 0, where its waist-body coordinates equal the torso's), which
make the chain's forward kinematics a product of exponentials (:func:`chain_rotation`,
:func:`hip_key`). :func:`booster_leg_table` is the paper's leg lookup table for these legs, built by
MuJoCo over a grid of the three hip angles.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial import cKDTree

from nao_workbench.mapping.frames import axis_rotation, rest_frames_of, unit
from nao_workbench.sim.errors import ModelError
from nao_workbench.sim.motion import SKELETON_JOINTS
from nao_workbench.sim.pd_replay import BoosterRobot, booster, booster_layout, load_booster_model

__all__ = [
    "SIDES",
    "ARM_ACTUATORS",
    "LEG_ACTUATORS",
    "BOOSTER_POINTS",
    "LEG_TABLE_STEP_DEG",
    "Hinge",
    "BoosterGeometry",
    "booster_geometry",
    "booster_skeleton",
    "booster_rest_frames",
    "chain_rotation",
    "hip_key",
    "BoosterLegTable",
    "booster_leg_table",
]

SIDES: tuple[str, ...] = ("l", "r")
"""Sides as the actuator names spell them (``lae1``, ``rle4``)."""

ARM_ACTUATORS: tuple[str, ...] = ("ae1", "ae2", "ae3", "ae4")
"""One arm's actuators after the side letter, chain order: shoulder pitch, roll, upper-arm twist, elbow bend."""

LEG_ACTUATORS: tuple[str, ...] = ("le1", "le2", "le3", "le4", "le5", "le6")
"""One leg's actuators after the side letter, chain order: hip pitch, roll, yaw, knee, ankle pitch, roll."""

BOOSTER_POINTS: dict[str, tuple[str, str]] = {
    "head": ("site", "head-vismarker"),
    "neck": ("joint", "he1"),
    "torso": ("centre", "shoulders and hips"),
    "l_shoulder": ("joint", "lae2"),
    "l_elbow": ("joint", "lae4"),
    "l_hand": ("hand", "l"),
    "r_shoulder": ("joint", "rae2"),
    "r_elbow": ("joint", "rae4"),
    "r_hand": ("hand", "r"),
    "l_hip": ("joint", "lle1"),
    "l_knee": ("joint", "lle4"),
    "l_foot": ("joint", "lle5"),
    "r_hip": ("joint", "rle1"),
    "r_knee": ("joint", "rle4"),
    "r_foot": ("joint", "rle5"),
}
"""Which point of a Booster stands for each OpenNI joint: (kind, name); a joint by its actuator's name,
``hand`` the hand tip of that side, ``centre`` the mean of both shoulders and hips (the module docstring)."""

LEG_TABLE_STEP_DEG = 3.0
"""Grid step of the Booster leg table in hip pitch, roll and yaw, deg (the mapping refines the entry it finds)."""

_PARALLEL_TOLERANCE_DEG = 2.0  # largest angle between an axis and the segment it must run along / across


@dataclass(frozen=True, eq=False)
class Hinge:
    """One actuated joint at the zero pose, torso coordinates.

    Attributes:
        actuator: the name an agent commands, e.g. ``"lle4"``.
        joint: the MJCF joint, e.g. ``"Left_Knee_Pitch"``.
        index: its column in the robot's actuator order.
        anchor: (3,) a point on the axis, m.
        axis: (3,) unit axis.
        lower, upper: the MJCF range, rad.
    """

    actuator: str
    joint: str
    index: int
    anchor: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float

    def clip(self, angle: np.ndarray) -> np.ndarray:
        """``angle`` (rad) clipped to the joint's range."""
        return np.clip(angle, self.lower, self.upper)

    def excursion(self, angle: np.ndarray) -> np.ndarray:
        """How far ``angle`` lies beyond the range, rad (0 inside)."""
        return np.maximum(np.maximum(self.lower - angle, angle - self.upper), 0.0)


@dataclass(frozen=True, eq=False)
class BoosterGeometry:
    """What the mapping reads from a Booster's MJCF.

    Attributes:
        robot: the profile (:data:`sim.pd_replay.BOOSTERS`).
        actuators: actuator names, the robot's actuator order.
        joints: the MJCF joint names, same order.
        lower, upper: (n,) joint ranges, rad.
        hinges: actuator name -> :class:`Hinge`.
        hand_tip: side -> the hand tip in the hand link's body coordinates, (3,) m.
        sole_up: side -> the foot's up axis (the sole's normal) at the zero pose, torso coordinates, (3,).
        points: (15, 3) the skeleton points at the zero pose, torso at the origin, upright, m.
    """

    robot: BoosterRobot
    actuators: tuple[str, ...]
    joints: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    hinges: dict[str, Hinge]
    hand_tip: dict[str, np.ndarray]
    sole_up: dict[str, np.ndarray]
    points: np.ndarray

    @property
    def num_actuated(self) -> int:
        return len(self.actuators)

    def has(self, actuator: str) -> bool:
        """Whether the robot has this actuator (the K1 has no ``te1``)."""
        return actuator in self.hinges


def _zero_data(m: mujoco.MjModel) -> mujoco.MjData:
    d = mujoco.MjData(m)
    d.qpos[:] = 0.0
    d.qpos[3] = 1.0
    mujoco.mj_kinematics(m, d)
    return d


def _hand_tip(m: mujoco.MjModel, d: mujoco.MjData, side: str, hinges: dict[str, Hinge]) -> np.ndarray:
    """The farthest point of the hand link's geoms along the zero-pose forearm axis, on that axis (body coordinates)."""
    elbow = hinges[side + "ae4"]
    body = int(m.jnt_bodyid[m.joint(elbow.joint).id])
    direction = unit(elbow.anchor - hinges[side + "ae2"].anchor)  # a straight arm at the zero pose
    reach = 0.0
    for g in np.nonzero(m.geom_bodyid == body)[0]:
        centre, half = m.geom_aabb[g, :3], m.geom_aabb[g, 3:]
        corners = centre + half * np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)])
        world = d.geom_xpos[g] + corners @ d.geom_xmat[g].reshape(3, 3).T
        reach = max(reach, float(np.max((world - elbow.anchor) @ direction)))
    if reach <= 0.0:
        raise ModelError(f"{m.joint(elbow.joint).name}: the hand link has no geometry beyond the elbow")
    tip_world = elbow.anchor + reach * direction
    return d.xmat[body].reshape(3, 3).T @ (tip_world - d.xpos[body])


@functools.lru_cache(maxsize=4)
def _geometry(name: str) -> BoosterGeometry:
    prof = booster(name)
    m = load_booster_model(prof)
    layout = booster_layout(m)
    d = _zero_data(m)
    hinges = {}
    for i, (a, j) in enumerate(zip(layout.actuators, layout.joints)):
        jid = m.joint(j).id
        anchor, axis = d.xanchor[jid].copy(), unit(d.xaxis[jid].copy())
        for v in (anchor, axis):
            v.setflags(write=False)
        hinges[a] = Hinge(a, j, i, anchor, axis, float(layout.lower[i]), float(layout.upper[i]))
    required = ["he1", *(s + p for s in SIDES for p in ARM_ACTUATORS + LEG_ACTUATORS)]
    missing = [a for a in required if a not in hinges]
    if missing:
        raise ModelError(f"{prof.name}: no actuators {', '.join(missing)}; the Booster mapping needs them")
    tips = {s: _hand_tip(m, d, s, hinges) for s in SIDES}
    soles = {
        s: d.xmat[int(m.jnt_bodyid[m.joint(hinges[s + "le6"].joint).id])].reshape(3, 3)[:, 2].copy() for s in SIDES
    }
    for s in SIDES:
        tips[s].setflags(write=False)
        soles[s].setflags(write=False)
    geo = BoosterGeometry(
        robot=prof,
        actuators=layout.actuators,
        joints=layout.joints,
        lower=layout.lower.copy(),
        upper=layout.upper.copy(),
        hinges=hinges,
        hand_tip=tips,
        sole_up=soles,
        points=np.empty((0, 3)),
    )
    points = _skeleton(geo, m, np.zeros((1, geo.num_actuated)), np.zeros((1, 3)), np.array([[1.0, 0, 0, 0]]))[0]
    points.setflags(write=False)
    object.__setattr__(geo, "points", points)
    _check_chains(geo)
    for limits in (geo.lower, geo.upper):
        limits.setflags(write=False)
    return geo


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return math.degrees(math.acos(float(np.clip(abs(unit(a) @ unit(b)), 0.0, 1.0))))


def _check_chains(geo: BoosterGeometry) -> None:
    """What the mapping assumes of the axes: twist along the upper arm, knee axis across thigh and shank."""
    p = dict(zip(SKELETON_JOINTS, geo.points))
    h = geo.hinges
    for s in SIDES:
        upper_arm = p[f"{s}_elbow"] - p[f"{s}_shoulder"]
        if _angle_deg(h[s + "ae3"].axis, upper_arm) > _PARALLEL_TOLERANCE_DEG:
            raise ModelError(f"{geo.robot.name}: {h[s + 'ae3'].joint} does not run along the upper arm")
        for seg in (p[f"{s}_knee"] - p[f"{s}_hip"], p[f"{s}_foot"] - p[f"{s}_knee"]):
            if 90.0 - _angle_deg(h[s + "le4"].axis, seg) > _PARALLEL_TOLERANCE_DEG:
                raise ModelError(f"{geo.robot.name}: {h[s + 'le4'].joint} is not across the {s} leg; not planar")


def booster_geometry(robot: str | BoosterRobot) -> BoosterGeometry:
    """The :class:`BoosterGeometry` of ``"booster-t1"`` or ``"booster-k1"`` (cached)."""
    return _geometry(booster(robot).name)


def _skeleton(
    geo: BoosterGeometry, m: mujoco.MjModel, angles: np.ndarray, pos: np.ndarray, quat: np.ndarray
) -> np.ndarray:
    layout = booster_layout(m)
    d = mujoco.MjData(m)
    refs: list[tuple[str, int, np.ndarray | None]] = []
    for joint in SKELETON_JOINTS:
        kind, name = BOOSTER_POINTS[joint]
        if kind == "centre":
            refs.append((kind, -1, None))
        elif kind == "joint":
            refs.append((kind, m.joint(geo.hinges[name].joint).id, None))
        elif kind == "hand":
            body = int(m.jnt_bodyid[m.joint(geo.hinges[name + "ae4"].joint).id])
            refs.append((kind, body, geo.hand_tip[name]))
        else:
            try:
                refs.append((kind, {"body": m.body, "site": m.site}[kind](name).id, None))
            except KeyError:
                raise ModelError(
                    f"{geo.robot.name}: the model has no {kind} {name!r} (skeleton point {joint!r})"
                ) from None
    out = np.empty((angles.shape[0], len(SKELETON_JOINTS), 3))
    for i in range(angles.shape[0]):
        d.qpos[0:3] = pos[i]
        d.qpos[3:7] = quat[i] / np.linalg.norm(quat[i])
        d.qpos[layout.qpos_adr] = angles[i]
        mujoco.mj_kinematics(m, d)
        for j, (kind, ident, tip) in enumerate(refs):
            if kind == "joint":
                out[i, j] = d.xanchor[ident]
            elif kind == "hand":
                out[i, j] = d.xpos[ident] + d.xmat[ident].reshape(3, 3) @ tip
            elif kind == "body":
                out[i, j] = d.xpos[ident]
            elif kind == "site":
                out[i, j] = d.site_xpos[ident]
    centre = [SKELETON_JOINTS.index(j) for j in ("l_shoulder", "r_shoulder", "l_hip", "r_hip")]
    out[:, SKELETON_JOINTS.index("torso")] = out[:, centre].mean(axis=1)
    return out


def booster_skeleton(
    robot: str | BoosterRobot,
    angles: np.ndarray,
    root_pos: np.ndarray | None = None,
    root_quat: np.ndarray | None = None,
) -> np.ndarray:
    """The 15 OpenNI points of a Booster by MuJoCo forward kinematics (:data:`BOOSTER_POINTS`), m.

    Args:
        robot: ``"booster-t1"`` or ``"booster-k1"``.
        angles: (N, n) or (n,) joint angles, rad, the robot's actuator order.
        root_pos: (N, 3) or (3,) torso position, m (default the origin).
        root_quat: (N, 4) or (4,) torso orientation, wxyz (default upright).

    Returns (N, 15, 3) (or (15, 3) for one pose), :data:`sim.motion.SKELETON_JOINTS` order, world frame.
    """
    geo = booster_geometry(robot)
    a = np.asarray(angles, dtype=float)
    single = a.ndim == 1
    a = np.atleast_2d(a)
    if a.ndim != 2 or a.shape[1] != geo.num_actuated:
        raise ModelError(f"angles: shape {np.shape(angles)}, expected (N, {geo.num_actuated}) for {geo.robot.name}")
    n = a.shape[0]
    pos = np.broadcast_to(np.zeros(3) if root_pos is None else np.asarray(root_pos, float), (n, 3))
    quat = np.broadcast_to(np.array([1.0, 0, 0, 0]) if root_quat is None else np.asarray(root_quat, float), (n, 4))
    out = _skeleton(geo, load_booster_model(geo.robot), a, pos, quat)
    return out[0] if single else out


def booster_rest_frames(robot: str | BoosterRobot) -> dict[str, np.ndarray]:
    """The Booster's own body frames in its torso coordinates (``upper``, ``lower``, ``lower_neck``), (3, 3) each."""
    geo = booster_geometry(robot)
    return rest_frames_of(geo.points[None], geo.robot.name)


def chain_rotation(hinges: list[Hinge], angles: list[np.ndarray]) -> np.ndarray:
    """(T, 3, 3) rotation of the last link of a chain, torso coordinates: the product of the zero-pose axis rotations."""
    rot = np.eye(3)
    for h, a in zip(hinges, angles):
        rot = rot @ axis_rotation(h.axis, a)
    return rot


def hip_key(geo: BoosterGeometry, side: str, hip: np.ndarray) -> np.ndarray:
    """(T, 6) the table key of hip angles (T, 3) (pitch, roll, yaw; rad): unit thigh and leg-plane normal.

    Forward kinematics as a product of exponentials about the zero-pose axes and anchors; the thigh
    runs from the hip-pitch anchor (fixed in the torso) to the knee anchor, the normal is the knee axis.
    """
    h = [geo.hinges[side + a] for a in LEG_ACTUATORS[:4]]
    knee = np.broadcast_to(h[3].anchor, (hip.shape[0], 3))
    normal = np.broadcast_to(h[3].axis, (hip.shape[0], 3))
    for k in (2, 1, 0):  # yaw first, then roll, then pitch: x -> c + R (x - c), outermost last
        rot = axis_rotation(h[k].axis, hip[:, k])
        knee = h[k].anchor + np.einsum("tij,tj->ti", rot, knee - h[k].anchor)
        normal = np.einsum("tij,tj->ti", rot, normal)
    return np.concatenate([unit(knee - h[0].anchor), normal], axis=-1)


@dataclass(frozen=True, eq=False)
class BoosterLegTable:
    """The leg lookup table of one Booster leg, built by MuJoCo forward kinematics.

    Attributes:
        side: ``"l"`` or ``"r"``.
        hip: (K, 3) hip pitch, roll, yaw of each entry, rad (a grid over the joint ranges).
        key: (K, 6) unit thigh (hip-pitch anchor to knee anchor) and leg-plane normal (knee axis), torso coordinates.
        tree: :class:`cKDTree` over ``key``.
        step_deg: grid step, deg.
        build_s: wall time of the build, s.
    """

    side: str
    hip: np.ndarray
    key: np.ndarray
    tree: cKDTree
    step_deg: float
    build_s: float


def _grid(lo: float, hi: float, step: float) -> np.ndarray:
    n = math.floor((hi - lo) / step + 1e-9) + 1
    g = lo + step * np.arange(n)
    return g if g[-1] >= hi - 1e-12 else np.append(g, hi)


@functools.lru_cache(maxsize=8)
def _leg_tables(name: str, step_deg: float) -> dict[str, BoosterLegTable]:
    t0 = time.perf_counter()
    geo = booster_geometry(name)
    m = load_booster_model(geo.robot)
    layout = booster_layout(m)
    d = _zero_data(m)
    step = math.radians(step_deg)
    grids, adr, ids = {}, {}, {}
    for s in SIDES:
        h = [geo.hinges[s + a] for a in LEG_ACTUATORS[:4]]
        axes = np.meshgrid(*(_grid(x.lower, x.upper, step) for x in h[:3]), indexing="ij")
        grids[s] = np.stack([a.ravel() for a in axes], axis=-1)
        adr[s] = layout.qpos_adr[[x.index for x in h[:3]]]
        ids[s] = (m.joint(h[0].joint).id, m.joint(h[3].joint).id)
    count = max(len(g) for g in grids.values())
    keys = {s: np.empty((len(grids[s]), 6)) for s in SIDES}
    for k in range(count):
        for s in SIDES:
            if k < len(grids[s]):
                d.qpos[adr[s]] = grids[s][k]
        mujoco.mj_kinematics(m, d)
        for s in SIDES:
            if k < len(grids[s]):
                hip, knee = ids[s]
                keys[s][k, :3] = d.xanchor[knee] - d.xanchor[hip]
                keys[s][k, 3:] = d.xaxis[knee]
    out = {}
    build = time.perf_counter() - t0
    for s in SIDES:
        key = np.concatenate([unit(keys[s][:, :3]), unit(keys[s][:, 3:])], axis=-1)
        for a in (grids[s], key):
            a.setflags(write=False)
        out[s] = BoosterLegTable(s, grids[s], key, cKDTree(key), step_deg, build)
    return out


def booster_leg_table(robot: str | BoosterRobot, side: str, step_deg: float = LEG_TABLE_STEP_DEG) -> BoosterLegTable:
    """The leg table of one side (``"l"``, ``"r"``) of a Booster (built once per robot and step, cached)."""
    if side not in SIDES:
        raise ModelError(f"side: {side!r} is not a leg side; valid choices: {', '.join(SIDES)}")
    if not (isinstance(step_deg, (int, float)) and 0.5 <= step_deg <= 15.0):
        raise ModelError(f"step_deg: {step_deg!r} must be a number of degrees in 0.5..15")
    return _leg_tables(booster(robot).name, float(step_deg))[side]
