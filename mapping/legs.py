"""Leg angles by the paper's lookup table, built from forward kinematics of our MuJoCo Nao.

Paper §2: hip, knee and foot span the *leg plane*. HipYawPitch and HipRoll set its orientation,
HipPitch and KneePitch move the leg inside it. A table over a grid of (HipYawPitch, HipRoll)
stores, for each pair, the leg-plane normal (the key) and the thigh vector at HipPitch = 0; a
frame's normal ``thigh x tibia`` finds the nearest key (a :class:`scipy.spatial.cKDTree` query),
KneePitch is the thigh-tibia angle and HipPitch the signed angle from the stored thigh to the
frame's thigh about the normal.

Our model (:func:`sim.model.load_model`, ``mujoco.mj_kinematics`` over the grid, torso upright at the
origin): the hip yaw-pitch, roll and pitch axes meet at the hip; the leg-plane normal is the
HipPitch axis (= the KneePitch axis), oriented so that knee flexion (KneePitch > 0) is a positive
rotation of the tibia about it, i.e. ``thigh x tibia`` points along it. Segment vectors are those
of :data:`mapping.frames.NAO_SKELETON_POINTS`: thigh = hip to knee anchor, tibia = knee to ankle-pitch
anchor. The knee anchor sits 5 mm in front of the hip-ankle line, so the straight-leg
thigh-tibia angle is 2.39 deg (``knee_offset``): KneePitch = signed thigh-tibia angle minus it (the
robot's three leg points then make the human's angle).

The grid spans exactly the joint ranges (HipYawPitch -90..1 deg, HipRoll -25..45 left, -45..25
right) in :data:`TABLE_STEP_DEG` steps; (HipYawPitch, HipRoll) -> normal is one-to-one there (it is
not beyond: at HipRoll -45 deg left / +45 right the normal lies on the HipYawPitch axis). A leg
plane the robot cannot reach gets the nearest reachable one; the angle between them is reported
as the leg-plane misfit. Table normals all point to the robot's left half-space (``y >= 0``).

Straight legs (singular: the plane is undefined, noise decides it): below ``straight_knee_deg``
of bend the measured normal is oriented towards the fallback normal (a normal pointing the other
way means a hyperextended knee: negative bend; a knee bent further is always taken as flexed, as
a human knee cannot hyperextend that far) and blended with a fallback plane, the one through the thigh that is closest to the
sagittal plane (normal = the torso's left axis with its thigh component removed), with the weight
:func:`mapping.frames.bend_weight` of the knee bend (``straight_knee_deg``).

Options: ``shared_hip_yaw_pitch`` (the real Nao has one motor for both hips): both legs get the
mean of their table values, HipRoll is solved again for the fixed HipYawPitch (closed form from
the model's axes, product of exponentials) and HipPitch is measured in the resulting plane.
``sole_parallel``: ankle pitch and roll that turn the sole parallel to the ground (world
horizontal, the torso oriented as the human pelvis says), from the clamped leg chain; otherwise
the ankles stay at 0 as in the paper. Angles are returned unclamped (:mod:`mapping.retarget`
clamps); what depends on an upstream joint is computed from its clamped value (HipPitch in the
plane of the clamped HipRoll, the ankles from the clamped hip and knee).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial import cKDTree

from nao_workbench.mapping.frames import (
    axis_rotation,
    bend_weight,
    joint_positions,
    nao_zero_pose_joints,
    to_body,
    unit,
)
from nao_workbench.sim.errors import ModelError, WorkbenchError
from nao_workbench.sim.model import load_model
from nao_workbench.sim.robots import DEFAULT_ROBOT
from nao_workbench.sim.robots import robot as robot_profile

__all__ = [
    "LEG_JOINT_SUFFIXES",
    "LEG_SIDES",
    "TABLE_STEP_DEG",
    "LegAngles",
    "LegChain",
    "LegTable",
    "leg_chain",
    "leg_plane",
    "leg_tables",
    "map_legs",
    "plane_for",
    "table_build_seconds",
]

LEG_SIDES: tuple[str, ...] = ("L", "R")
"""Leg sides: NAOqi joint-name prefixes."""

LEG_JOINT_SUFFIXES: tuple[str, ...] = ("HipYawPitch", "HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll")
"""The six joints of one leg, chain order."""

TABLE_STEP_DEG = 0.5
"""Grid step of the lookup table in HipYawPitch and HipRoll, deg."""

_PRINCIPAL = {
    "HipRoll": (1, 0, 0),
    "HipPitch": (0, 1, 0),
    "KneePitch": (0, 1, 0),
    "AnklePitch": (0, 1, 0),
    "AnkleRoll": (1, 0, 0),
}


def _check_side(side: str) -> str:
    if side not in LEG_SIDES:
        raise WorkbenchError(f"unknown leg side {side!r}; valid: {', '.join(LEG_SIDES)}")
    return side


def _range(name: str, robot: str = DEFAULT_ROBOT) -> tuple[float, float]:
    """The joint's range on the robot, rad."""
    return robot_profile(robot).joint_range(name)


def _signed_angle(a: np.ndarray, b: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Signed angle from a to b about axis (right-handed), rad; (..., 3) each."""
    return np.arctan2(np.sum(np.cross(a, b) * axis, axis=-1), np.sum(a * b, axis=-1))


@dataclass(frozen=True, eq=False)
class LegChain:
    """One leg of our Nao at the zero pose, robot torso coordinates (unit axes, m).

    Attributes:
        side: ``"L"`` or ``"R"``.
        axes: joint suffix (:data:`LEG_JOINT_SUFFIXES`) -> zero-pose unit axis (3,).
        thigh: hip to knee anchor (3,), m.
        tibia: knee to ankle-pitch anchor (3,), m.
        knee_offset: signed thigh-tibia angle at KneePitch = 0, rad (about the HipPitch axis).
    """

    side: str
    axes: dict[str, np.ndarray]
    thigh: np.ndarray
    tibia: np.ndarray
    knee_offset: float


@functools.lru_cache(maxsize=8)
def leg_chain(side: str, robot: str = DEFAULT_ROBOT) -> LegChain:
    """The leg's zero-pose geometry read from the robot's MuJoCo model, checked against what the mapping assumes."""
    _check_side(side)
    joints = nao_zero_pose_joints(robot)
    axes = {s: joints[side + s][1] for s in LEG_JOINT_SUFFIXES}
    for s, want in _PRINCIPAL.items():
        if not np.allclose(axes[s], want, atol=1e-9):
            raise ModelError(
                f"{side}{s} axis is {axes[s].round(4).tolist()} at the zero pose; the leg mapping assumes {want}"
            )
    hip = joints[side + "HipYawPitch"][0]
    for s in ("HipRoll", "HipPitch"):
        if not np.allclose(joints[side + s][0], hip, atol=1e-9):
            raise ModelError(
                f"{side}{s} anchor is not at the hip yaw-pitch anchor; the leg mapping assumes the hip axes meet"
            )
    thigh = joints[side + "KneePitch"][0] - hip
    tibia = joints[side + "AnklePitch"][0] - joints[side + "KneePitch"][0]
    n0 = axes["HipPitch"]
    if abs(thigh @ n0) > 1e-9 or abs(tibia @ n0) > 1e-9:
        raise ModelError(
            f"{side} leg: thigh or tibia is not perpendicular to the hip pitch axis; the leg is not planar"
        )
    offset = float(_signed_angle(thigh, tibia, n0))
    return LegChain(side, axes, thigh, tibia, offset)


@dataclass(frozen=True, eq=False)
class LegTable:
    """The paper's lookup table for one leg.

    Attributes:
        side: ``"L"`` or ``"R"``.
        hip_yaw_pitch: (K,) HipYawPitch of each entry, rad.
        hip_roll: (K,) HipRoll of each entry, rad.
        normal: (K, 3) leg-plane normal (the key), unit, robot torso coordinates.
        thigh: (K, 3) thigh vector at HipPitch = 0, m, robot torso coordinates.
        tree: :class:`cKDTree` over ``normal``.
        step_deg: grid step, deg.
    """

    side: str
    hip_yaw_pitch: np.ndarray
    hip_roll: np.ndarray
    normal: np.ndarray
    thigh: np.ndarray
    tree: cKDTree
    step_deg: float


def _grid(lo: float, hi: float, step: float) -> np.ndarray:
    n = math.floor((hi - lo) / step + 1e-9) + 1
    g = lo + step * np.arange(n)
    return g if g[-1] >= hi - 1e-12 else np.append(g, hi)


@functools.lru_cache(maxsize=4)
def _build(step_deg: float, robot: str) -> tuple[dict[str, LegTable], float]:
    t0 = time.perf_counter()
    m = load_model(robot=robot)
    d = mujoco.MjData(m)
    step = math.radians(step_deg)
    ids = {}
    grids = {}
    for side in LEG_SIDES:
        hyp = _grid(*_range(side + "HipYawPitch", robot), step)
        roll = _grid(*_range(side + "HipRoll", robot), step)
        hh, rr = np.meshgrid(hyp, roll, indexing="ij")
        grids[side] = (hh.ravel(), rr.ravel())
        ids[side] = tuple(m.joint(side + s).id for s in ("HipYawPitch", "HipRoll", "HipPitch", "KneePitch"))
    count = max(len(g[0]) for g in grids.values())
    normal = {s: np.empty((len(grids[s][0]), 3)) for s in LEG_SIDES}
    thigh = {s: np.empty((len(grids[s][0]), 3)) for s in LEG_SIDES}
    d.qpos[:] = 0.0
    d.qpos[3] = 1.0
    qadr = {s: (m.jnt_qposadr[ids[s][0]], m.jnt_qposadr[ids[s][1]]) for s in LEG_SIDES}
    for k in range(count):
        for s in LEG_SIDES:
            if k < len(grids[s][0]):
                d.qpos[qadr[s][0]] = grids[s][0][k]
                d.qpos[qadr[s][1]] = grids[s][1][k]
        mujoco.mj_kinematics(m, d)
        for s in LEG_SIDES:
            if k < len(grids[s][0]):
                _, _, pitch, knee = ids[s]
                normal[s][k] = d.xaxis[pitch]
                thigh[s][k] = d.xanchor[knee] - d.xanchor[pitch]
    tables = {}
    for s in LEG_SIDES:
        n = unit(normal[s])
        for a in (grids[s][0], grids[s][1], n, thigh[s]):
            a.setflags(write=False)
        tables[s] = LegTable(s, grids[s][0], grids[s][1], n, thigh[s], cKDTree(n), step_deg)
    return tables, time.perf_counter() - t0


def leg_tables(step_deg: float = TABLE_STEP_DEG, robot: str = DEFAULT_ROBOT) -> dict[str, LegTable]:
    """The lookup tables of both legs from the robot's kinematics (built once per step size and robot, cached)."""
    return _build(float(step_deg), robot_profile(robot).name)[0]


def table_build_seconds(step_deg: float = TABLE_STEP_DEG, robot: str = DEFAULT_ROBOT) -> float:
    """Wall time the (cached) table build took, s."""
    return _build(float(step_deg), robot_profile(robot).name)[1]


def plane_for(
    side: str, hip_yaw_pitch: np.ndarray, hip_roll: np.ndarray, robot: str = DEFAULT_ROBOT
) -> tuple[np.ndarray, np.ndarray]:
    """Leg-plane normal and HipPitch-0 thigh, (T, 3) each, for given angles (product of exponentials)."""
    c = leg_chain(side, robot)
    rot = axis_rotation(c.axes["HipYawPitch"], hip_yaw_pitch) @ axis_rotation(c.axes["HipRoll"], hip_roll)
    return rot @ c.axes["HipPitch"], rot @ c.thigh


def _roll_for_fixed_hip_yaw_pitch(side: str, hip_yaw_pitch: np.ndarray, normal: np.ndarray, robot: str) -> np.ndarray:
    """HipRoll that brings the leg-plane normal closest to ``normal`` for a given HipYawPitch, rad."""
    c = leg_chain(side, robot)
    local = to_body(axis_rotation(c.axes["HipYawPitch"], hip_yaw_pitch), normal)
    n0, roll_axis = c.axes["HipPitch"], c.axes["HipRoll"]
    return np.arctan2(local @ np.cross(roll_axis, n0), local @ n0)


@dataclass(frozen=True, eq=False)
class LegAngles:
    """Result of :func:`map_legs`.

    Attributes:
        angles: NAOqi joint name -> (T,) rad (12 leg joints, unclamped).
        plane_misfit: side -> (T,) angle between the frame's leg plane and the robot's, rad.
    """

    angles: dict[str, np.ndarray]
    plane_misfit: dict[str, np.ndarray]


def _sole_parallel_ankles(
    side: str, chain_angles: list[np.ndarray], up: np.ndarray, robot: str
) -> tuple[np.ndarray, np.ndarray]:
    """AnklePitch, AnkleRoll that make the foot's up axis ``up`` (T, 3, torso coordinates)."""
    c = leg_chain(side, robot)
    rot = np.eye(3)
    for suffix, angle in zip(LEG_JOINT_SUFFIXES[:4], chain_angles):
        rot = rot @ axis_rotation(c.axes[suffix], angle)
    g = to_body(rot, up)  # world up in the shank frame
    # Ry(pitch) Rx(roll) e_z = (cos r sin p, -sin r, cos r cos p)
    roll = -np.arcsin(np.clip(g[:, 1], -1.0, 1.0))
    pitch = np.arctan2(g[:, 0], g[:, 2])
    return pitch, roll


def leg_plane(
    thigh: np.ndarray, tibia: np.ndarray, *, straight_knee_deg: float = 15.0
) -> tuple[np.ndarray, np.ndarray]:
    """The leg-plane normal (T, 3) and the signed knee bend (T,), rad, of unit thigh and tibia vectors (T, 3).

    Both vectors in torso coordinates (x forward, y left, z up). The normal is ``thigh x tibia``
    (it points left for a flexed knee), faded to the fallback plane below ``straight_knee_deg`` of
    bend, as the module docstring says; the bend is negative for a hyperextended straight knee.
    """
    t, b = thigh, tibia
    left = np.array([0.0, 1.0, 0.0])
    cross = np.cross(t, b)
    s = np.linalg.norm(cross, axis=-1)
    bend = np.arctan2(s, np.sum(t * b, axis=-1))
    ref = left - (t @ left)[:, None] * t
    sideways = np.linalg.norm(ref, axis=-1) < 1e-6
    ref = np.where(sideways[:, None], np.cross(t, [1.0, 0.0, 0.0]), ref)
    ref = unit(ref)
    raw = np.where((s > 1e-12)[:, None], cross / np.maximum(s, 1e-12)[:, None], ref)
    straightish = bend < math.radians(straight_knee_deg)
    orient = np.where((np.sum(raw * ref, axis=-1) < 0) & straightish, -1.0, 1.0)
    raw = raw * orient[:, None]
    w = bend_weight(bend, math.radians(straight_knee_deg))[:, None]
    return unit(w * raw + (1.0 - w) * ref), orient * bend


def map_legs(
    positions: np.ndarray,
    torso: np.ndarray,
    *,
    sole_parallel: bool = False,
    shared_hip_yaw_pitch: bool = False,
    straight_knee_deg: float = 15.0,
    robot: str = DEFAULT_ROBOT,
) -> LegAngles:
    """The 12 leg angles of a skeleton.

    Args:
        positions: (T, 15, 3) skeleton, m, z up.
        torso: (T, 3, 3) robot torso orientation for the legs (lower-body frame,
            :func:`mapping.frames.robot_torso_rotation`).
        sole_parallel: ankles that keep the soles parallel to the ground (else 0).
        shared_hip_yaw_pitch: one HipYawPitch for both legs (the mean), HipRoll re-solved.
        straight_knee_deg: knee bend (deg) below which the leg plane fades to the fallback plane.
        robot: the robot profile whose kinematics and ranges the table and the angles use.
    """
    robot = robot_profile(robot).name
    tables = leg_tables(robot=robot)
    lookups = {}
    for side in LEG_SIDES:
        lo = side.lower()
        hip, knee, foot = (joint_positions(positions, f"{lo}_{j}") for j in ("hip", "knee", "foot"))
        t = unit(to_body(torso, knee - hip))
        b = unit(to_body(torso, foot - knee))
        normal, bend = leg_plane(t, b, straight_knee_deg=straight_knee_deg)
        dist, idx = tables[side].tree.query(normal)
        lookups[side] = (t, bend, normal, idx, 2.0 * np.arcsin(np.clip(dist / 2.0, 0.0, 1.0)))

    angles: dict[str, np.ndarray] = {}
    misfit: dict[str, np.ndarray] = {}
    hyp = {s: tables[s].hip_yaw_pitch[lookups[s][3]] for s in LEG_SIDES}
    if shared_hip_yaw_pitch:
        mean = 0.5 * (hyp["L"] + hyp["R"])
        hyp = {s: np.clip(mean, *_range(s + "HipYawPitch", robot)) for s in LEG_SIDES}
    up = torso[:, 2, :]  # world up in torso coordinates (the third row of each rotation)
    for side in LEG_SIDES:
        t, bend, normal, idx, table_misfit = lookups[side]
        table = tables[side]
        if shared_hip_yaw_pitch:
            roll = _roll_for_fixed_hip_yaw_pitch(side, hyp[side], normal, robot)
            roll_used = np.clip(roll, *_range(side + "HipRoll", robot))
            plane_n, thigh0 = plane_for(side, hyp[side], roll_used, robot)
            misfit[side] = np.arccos(np.clip(np.sum(plane_n * normal, axis=-1), -1.0, 1.0))
        else:
            roll = table.hip_roll[idx]
            plane_n, thigh0 = table.normal[idx], table.thigh[idx]
            misfit[side] = table_misfit
        pitch = _signed_angle(thigh0, t, plane_n)
        knee = bend - leg_chain(side, robot).knee_offset
        names = [side + s for s in LEG_JOINT_SUFFIXES]
        angles[names[0]], angles[names[1]], angles[names[2]], angles[names[3]] = hyp[side], roll, pitch, knee
        if sole_parallel:
            chain = [np.clip(angles[n], *_range(n, robot)) for n in names[:4]]
            angles[names[4]], angles[names[5]] = _sole_parallel_ankles(side, chain, up, robot)
        else:
            angles[names[4]] = angles[names[5]] = np.zeros(t.shape[0])
    return LegAngles(angles, misfit)
