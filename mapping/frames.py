"""Body frames of a skeleton (the paper's f, r, u) and the torso orientation derived from them.

Paper §2 (Seekircher et al. 2012), for the 15 OpenNI joints, per frame:

* upper body (used for the arms): ``f = (l_shoulder - torso) x (r_shoulder - torso)``,
  ``r = r_shoulder - neck``, ``u = r x f``;
* lower body (used for the legs): ``f = (r_hip - torso) x (l_hip - torso)``,
  ``r = r_hip - l_hip``, ``u = r x f``;

each normalised to unit length (:func:`upper_body_axes`, :func:`lower_body_axes`). One addition:
where the torso point lies on the line through the hips (closer to it than
:data:`LOWER_FRAME_MIN_TORSO_HEIGHT` hip widths) the lower frame's ``f`` is undefined, and the
neck takes the torso's place in it (:func:`lower_frame_uses_neck`). That happens in Kinect BVH
files whose exporter template puts TORSO at the hip centre; real NiTE skeletons, CMU and Bandai
clips and our Nao have the torso a hip width or more above that line. ``u`` is
perpendicular to ``f`` and ``r``; in the lower frame ``r`` is perpendicular to ``f`` too (it lies in
the plane of the three points), in the upper frame it is not in general (the neck need not lie
in the plane of the torso and the shoulders), so :func:`body_rotation` keeps ``f`` and ``u`` and
takes ``left = u x f`` (``-r`` with its ``f`` component removed). Rotation matrices have the
columns (forward, left, up), as in :mod:`sim.orientation`.

The same definitions applied to our Nao's own 15 points (:func:`nao_skeleton`) are not aligned with
its torso body: the hips sit 1 cm behind and 11.5 cm below the torso centre (lower frame pitched
5.0 deg forward) and ``r = r_shoulder - neck`` is not horizontal (upper frame rolled 8.7 deg). The
mapping therefore compares like with like: the human frame ``H`` corresponds to the robot frame
``N`` (in robot-torso coordinates, :func:`nao_rest_frames`), and the robot torso that puts the
robot's frame where the human's is has the orientation ``H N^T`` (:func:`robot_torso_rotation`).

**Torso orientation** (:func:`torso_orientation`): from either frame; the mapping
(:class:`mapping.retarget.MappingOptions.torso_frame`) uses the **upper-body frame** (the trunk)
by default. The Nao's torso is one rigid body carrying both hips and shoulders; a human trunk
leans (the paper's side motion) while the pelvis may hike with a lifted leg (CMU 05_14's
arabesque rolls the pelvis 30 deg while the trunk stays within 12 deg of upright). The robot
should keep its trunk like the human's, not copy the pelvis: with the trunk target the optimiser
finds standing arabesques, with the pelvis target it did not. The lower frame (the one the leg
angles are measured against) is available as ``frame="lower"``.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import mujoco
import numpy as np

from nao_workbench.mapping.errors import CaptureError
from nao_workbench.sim.errors import ModelError, WorkbenchError
from nao_workbench.sim.joints import NUM_JOINTS
from nao_workbench.sim.model import QPOS_JOINT0, load_model
from nao_workbench.sim.motion import SKELETON_JOINTS
from nao_workbench.sim.orientation import rpy_from_matrix
from nao_workbench.sim.robots import DEFAULT_ROBOT

__all__ = [
    "LOWER_FRAME_MIN_TORSO_HEIGHT",
    "NAO_SKELETON_POINTS",
    "TORSO_FRAMES",
    "BodyAxes",
    "axis_rotation",
    "bend_weight",
    "body_rotation",
    "joint_positions",
    "lower_body_axes",
    "lower_body_rotation",
    "lower_frame_uses_neck",
    "nao_rest_frames",
    "nao_skeleton",
    "nao_zero_pose_joints",
    "rest_frames_of",
    "robot_torso_rotation",
    "to_body",
    "torso_orientation",
    "torso_rotation_for_rest",
    "unit",
    "upper_body_axes",
    "upper_body_rotation",
]

TORSO_FRAMES: tuple[str, ...] = ("lower", "upper")
"""Frames that can define the torso orientation: the lower-body (pelvis) or upper-body frame."""

LOWER_FRAME_MIN_TORSO_HEIGHT = 0.25
"""Distance of the torso point from the hip line, in hip widths, below which the neck replaces it in the lower frame."""

_MIN_LENGTH = 1e-9  # m (or m^2 for cross products): below this a frame axis is undefined

NAO_SKELETON_POINTS: dict[str, tuple[str, str]] = {
    "head": ("body", "head"),  # centre of the head sphere
    "neck": ("joint", "HeadYaw"),  # neck yaw axis on top of the torso (= neck body origin)
    "torso": ("body", "torso"),  # centre of the torso box (the free body's origin)
    "l_shoulder": ("joint", "LShoulderPitch"),  # shoulder pitch = roll anchor
    "l_elbow": ("joint", "LElbowYaw"),  # elbow yaw = roll anchor
    "l_hand": ("site", "l_hand"),  # tip of the forearm box
    "r_shoulder": ("joint", "RShoulderPitch"),
    "r_elbow": ("joint", "RElbowYaw"),
    "r_hand": ("site", "r_hand"),
    "l_hip": ("joint", "LHipYawPitch"),  # hip yaw-pitch = roll = pitch anchor
    "l_knee": ("joint", "LKneePitch"),
    "l_foot": ("joint", "LAnklePitch"),  # ankle pitch anchor (the roll axis is 5 mm lower)
    "r_hip": ("joint", "RHipYawPitch"),
    "r_knee": ("joint", "RKneePitch"),
    "r_foot": ("joint", "RAnklePitch"),
}
"""Which point of our MuJoCo Nao stands for each OpenNI joint: (kind, MuJoCo name), kind body/joint/site."""


class BodyAxes(NamedTuple):
    """The paper's unit vectors of one body frame, each (T, 3): forward, right, up (world coordinates)."""

    f: np.ndarray
    r: np.ndarray
    u: np.ndarray


def unit(v: np.ndarray) -> np.ndarray:
    """(..., 3) vectors scaled to unit length (zero vectors become NaN)."""
    v = np.asarray(v, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _positions(positions: np.ndarray, origin: str) -> np.ndarray:
    p = np.asarray(positions, dtype=float)
    if p.ndim == 2:
        p = p[None]
    if p.ndim != 3 or p.shape[1:] != (len(SKELETON_JOINTS), 3):
        raise CaptureError(
            f"{origin}: skeleton positions must have shape (frames, {len(SKELETON_JOINTS)}, 3), got {p.shape}"
        )
    if p.shape[0] == 0:
        raise CaptureError(f"{origin}: the skeleton has no frames")
    if not np.all(np.isfinite(p)):
        frames, joints, _ = np.nonzero(~np.isfinite(p))
        names = sorted({SKELETON_JOINTS[j] for j in joints}, key=SKELETON_JOINTS.index)
        raise CaptureError(
            f"{origin}: skeleton positions are NaN or infinite (joints {', '.join(names)}; first at frame"
            f" {int(frames.min())}); fill dropouts first (mapping.capture.load_capture does)"
        )
    return p


def joint_positions(positions: np.ndarray, name: str) -> np.ndarray:
    """(T, 3) positions of one OpenNI joint (a name of :data:`SKELETON_JOINTS`) from (T, 15, 3)."""
    try:
        return positions[:, SKELETON_JOINTS.index(name)]
    except ValueError:
        raise CaptureError(f"unknown skeleton joint {name!r}; valid: {', '.join(SKELETON_JOINTS)}") from None


def _axes(f: np.ndarray, r: np.ndarray, what: str, origin: str) -> BodyAxes:
    u = np.cross(r, f)
    for name, v in (("f", f), ("r", r), ("u", u)):
        n = np.linalg.norm(v, axis=-1)
        bad = ~(n > _MIN_LENGTH)
        if np.any(bad):
            raise CaptureError(
                f"{origin}: the {what} frame is undefined ({name} has zero length: the joints defining it coincide or"
                f" are collinear) in {int(bad.sum())} frame(s), first at frame {int(np.argmax(bad))}"
            )
    return BodyAxes(unit(f), unit(r), unit(u))


def upper_body_axes(positions: np.ndarray, *, origin: str = "<skeleton>") -> BodyAxes:
    """The paper's upper-body (f, r, u), unit, from (T, 15, 3) positions (m)."""
    p = _positions(positions, origin)
    torso = joint_positions(p, "torso")
    f = np.cross(joint_positions(p, "l_shoulder") - torso, joint_positions(p, "r_shoulder") - torso)
    r = joint_positions(p, "r_shoulder") - joint_positions(p, "neck")
    return _axes(f, r, "upper-body", origin)


def lower_frame_uses_neck(positions: np.ndarray, *, origin: str = "<skeleton>") -> np.ndarray:
    """(T,) bool: frames whose torso point lies on the hip line, where the neck replaces it in the lower frame."""
    p = _positions(positions, origin)
    r_hip, l_hip, torso = (joint_positions(p, n) for n in ("r_hip", "l_hip", "torso"))
    r = r_hip - l_hip
    # distance of the torso from the hip line = |r x (torso - l_hip)| / |r|, compared with the width |r|
    height = np.linalg.norm(np.cross(r, torso - l_hip), axis=-1)
    return height < LOWER_FRAME_MIN_TORSO_HEIGHT * np.sum(r * r, axis=-1)


def lower_body_axes(positions: np.ndarray, *, origin: str = "<skeleton>") -> BodyAxes:
    """The paper's lower-body (f, r, u), unit, from (T, 15, 3) positions (m) (neck for torso where needed)."""
    p = _positions(positions, origin)
    top = np.where(
        lower_frame_uses_neck(p, origin=origin)[:, None], joint_positions(p, "neck"), joint_positions(p, "torso")
    )
    f = np.cross(joint_positions(p, "r_hip") - top, joint_positions(p, "l_hip") - top)
    r = joint_positions(p, "r_hip") - joint_positions(p, "l_hip")
    return _axes(f, r, "lower-body", origin)


def body_rotation(axes: BodyAxes) -> np.ndarray:
    """(T, 3, 3) rotation with the columns (forward, left, up): ``f``, ``u x f``, ``u``."""
    left = np.cross(axes.u, axes.f)
    return np.stack([axes.f, unit(left), axes.u], axis=-1)


def upper_body_rotation(positions: np.ndarray, *, origin: str = "<skeleton>") -> np.ndarray:
    """(T, 3, 3) upper-body frame, columns (forward, left, up)."""
    return body_rotation(upper_body_axes(positions, origin=origin))


def lower_body_rotation(positions: np.ndarray, *, origin: str = "<skeleton>") -> np.ndarray:
    """(T, 3, 3) lower-body frame, columns (forward, left, up)."""
    return body_rotation(lower_body_axes(positions, origin=origin))


def axis_rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations by ``angle`` (rad, any shape) about one unit ``axis`` (3,) (Rodrigues)."""
    a = unit(np.asarray(axis, dtype=float))
    angle = np.asarray(angle, dtype=float)
    k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    s, c = np.sin(angle)[..., None, None], np.cos(angle)[..., None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def to_body(rotation: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """(T, 3) world vectors in the body coordinates of (T, 3, 3) rotations (columns = body axes): ``R^T x``."""
    return np.einsum("tji,tj->ti", rotation, vectors)


def bend_weight(bend: np.ndarray, threshold: float) -> np.ndarray:
    """Trust in a bend plane (elbow, knee): 0 for a straight joint, smoothstep up to 1 at ``threshold``.

    ``bend`` and ``threshold`` in rad. Near a straight joint the plane through the two segments is
    undefined (noise decides it); the mappings fade from their fallback plane to the measured one.
    ``threshold <= 0`` trusts every measured plane.
    """
    bend = np.abs(np.asarray(bend, dtype=float))
    if threshold <= 0:
        return np.ones_like(bend)
    x = np.clip(bend / threshold, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


@functools.lru_cache(maxsize=4)
def _point_ids(robot: str) -> tuple[tuple[str, int], ...]:
    m = load_model(robot=robot)
    ids = []
    for joint in SKELETON_JOINTS:
        kind, name = NAO_SKELETON_POINTS[joint]
        try:
            ident = {"body": m.body, "joint": m.joint, "site": m.site}[kind](name).id
        except KeyError:
            raise ModelError(
                f"the Nao model has no {kind} {name!r} (needed for the skeleton point {joint!r})"
            ) from None
        ids.append((kind, ident))
    return tuple(ids)


def nao_skeleton(
    angles: np.ndarray,
    root_pos: np.ndarray | None = None,
    root_quat: np.ndarray | None = None,
    *,
    robot: str = DEFAULT_ROBOT,
) -> np.ndarray:
    """The 15 OpenNI points of our Nao by forward kinematics (:data:`NAO_SKELETON_POINTS`), m.

    Args:
        angles: (N, 22) or (22,) joint angles, rad, NAOqi signs.
        root_pos: (N, 3) or (3,) torso-centre position, m (default the origin).
        root_quat: (N, 4) or (4,) torso orientation, MuJoCo (w, x, y, z) (default upright).
        robot: the robot profile whose model is posed (:mod:`sim.robots`).

    Returns (N, 15, 3) (or (15, 3) for one pose) in :data:`SKELETON_JOINTS` order, world frame.
    """
    a = np.asarray(angles, dtype=float)
    single = a.ndim == 1
    a = np.atleast_2d(a)
    if a.shape[1] != NUM_JOINTS:
        raise ModelError(f"angles must have shape (N, {NUM_JOINTS}), got {np.shape(angles)}")
    n = a.shape[0]
    pos = np.broadcast_to(np.zeros(3) if root_pos is None else np.asarray(root_pos, float), (n, 3))
    quat = np.broadcast_to(np.array([1.0, 0, 0, 0]) if root_quat is None else np.asarray(root_quat, float), (n, 4))
    m = load_model(robot=robot)
    d = mujoco.MjData(m)
    ids = _point_ids(robot)
    out = np.empty((n, len(SKELETON_JOINTS), 3))
    for i in range(n):
        d.qpos[0:3] = pos[i]
        d.qpos[3:7] = quat[i] / np.linalg.norm(quat[i])
        d.qpos[QPOS_JOINT0:] = a[i]
        mujoco.mj_kinematics(m, d)
        for j, (kind, ident) in enumerate(ids):
            out[i, j] = d.xpos[ident] if kind == "body" else d.xanchor[ident] if kind == "joint" else d.site_xpos[ident]
    return out[0] if single else out


@functools.lru_cache(maxsize=4)
def _rest_frames(robot: str) -> tuple[tuple[str, np.ndarray], ...]:
    return tuple(rest_frames_of(nao_skeleton(np.zeros((1, NUM_JOINTS)), robot=robot), "the Nao").items())


def rest_frames_of(p: np.ndarray, what: str) -> dict[str, np.ndarray]:
    """A robot's own body frames (``upper``, ``lower``, ``lower_neck``), (3, 3) read-only each, from its (1, 15, 3) points.

    ``p``: the robot's skeleton points at its zero pose, torso at the origin, upright; ``what`` names
    the robot in errors.
    """
    if lower_frame_uses_neck(p)[0]:
        raise ModelError(f"{what}'s torso centre lies on its hip line; the lower-body frame is undefined")
    on_hip_line = p.copy()
    hips = 0.5 * (joint_positions(p, "l_hip") + joint_positions(p, "r_hip"))
    on_hip_line[:, SKELETON_JOINTS.index("torso")] = hips
    frames = {
        "upper": upper_body_rotation(p)[0],
        "lower": lower_body_rotation(p)[0],
        "lower_neck": lower_body_rotation(on_hip_line)[0],
    }
    for r in frames.values():
        r.setflags(write=False)
    return frames


@functools.lru_cache(maxsize=4)
def _zero_pose_joints(robot: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    m = load_model(robot=robot)
    d = mujoco.MjData(m)
    d.qpos[:] = 0.0
    d.qpos[3] = 1.0
    mujoco.mj_kinematics(m, d)
    out = {}
    for j in range(1, m.njnt):
        anchor, axis = d.xanchor[j].copy(), d.xaxis[j].copy()
        anchor.setflags(write=False)
        axis.setflags(write=False)
        out[m.joint(j).name] = (anchor, axis)
    return out


def nao_zero_pose_joints(robot: str = DEFAULT_ROBOT) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per NAOqi joint, its (anchor (3,) m, unit axis (3,)) at the zero pose, torso centre at the origin, upright."""
    return dict(_zero_pose_joints(robot))


def nao_rest_frames(robot: str = DEFAULT_ROBOT) -> dict[str, np.ndarray]:
    """Our Nao's own body frames in its torso coordinates, (3, 3) each (zero pose).

    Keys: ``upper``, ``lower`` and ``lower_neck`` (the lower frame with the neck in the torso's
    place, see :func:`lower_frame_uses_neck`).
    """
    return dict(_rest_frames(robot))


def _check_frame(frame: str) -> str:
    if frame not in TORSO_FRAMES:
        raise WorkbenchError(f"unknown torso frame {frame!r}; valid: {', '.join(TORSO_FRAMES)}")
    return frame


def robot_torso_rotation(
    positions: np.ndarray, frame: str = "lower", *, origin: str = "<skeleton>", robot: str = DEFAULT_ROBOT
) -> np.ndarray:
    """(T, 3, 3) orientation of the robot torso whose own ``frame`` coincides with the human's: ``H N^T``.

    Columns: the robot torso's forward, left and up axes in world coordinates. Vectors ``x`` of the
    skeleton in that torso's coordinates are ``R^T x``.
    """
    return torso_rotation_for_rest(positions, frame, nao_rest_frames(robot), origin=origin)


def torso_rotation_for_rest(
    positions: np.ndarray, frame: str, rest: dict[str, np.ndarray], *, origin: str = "<skeleton>"
) -> np.ndarray:
    """(T, 3, 3) ``H N^T`` for a robot whose own frames in its torso coordinates are ``rest``.

    ``rest`` as :func:`nao_rest_frames` returns it (``upper``, ``lower``, ``lower_neck``), for any robot.
    """
    _check_frame(frame)
    if frame == "upper":
        return upper_body_rotation(positions, origin=origin) @ rest["upper"].T
    human = lower_body_rotation(positions, origin=origin)
    neck = lower_frame_uses_neck(positions, origin=origin)
    nao = np.where(neck[:, None, None], rest["lower_neck"], rest["lower"])
    return human @ np.swapaxes(nao, -1, -2)


def torso_orientation(
    positions: np.ndarray, frame: str = "upper", *, origin: str = "<skeleton>", robot: str = DEFAULT_ROBOT
) -> np.ndarray:
    """(T, 3) human torso (roll, pitch, yaw), rad, in the :mod:`sim.orientation` convention.

    It is the orientation the robot's torso must have for the robot's own ``frame`` (default the
    upper-body frame, see the module docstring) to coincide with the human's; positive pitch leans
    forward, positive roll leans right. For a skeleton of our Nao (:func:`nao_skeleton`) it is the
    robot torso's own orientation.
    """
    return rpy_from_matrix(robot_torso_rotation(positions, frame, origin=origin, robot=robot))
