"""A replay precomputed for display (:class:`Track`) and the geometry it needs, without a server.

The robot's geoms as meshes (:func:`drawn_geoms`, MuJoCo to trimesh), body and geom poses of every
recorded ``Replay.qpos`` row (:func:`link_poses`, ``mj_kinematics``), the kinematic-target ghost at the
robot's place and heading (:func:`align_to_heading`), the human skeleton drawn on the robot
(:func:`aligned_skeleton`) and the robot's fate in words (:func:`fall_text`). :mod:`workbench.scene`
draws them.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh

from nao_workbench.mapping.frames import NAO_SKELETON_POINTS, robot_torso_rotation, unit
from nao_workbench.sim.errors import ModelError
from nao_workbench.sim.model import load_model, qpos_for_pose
from nao_workbench.sim.motion import SKELETON_JOINTS

__all__ = [
    "Track",
    "geom_mesh",
    "body_poses",
    "link_poses",
    "drawn_bodies",
    "drawn_geoms",
    "SKELETON_BONES",
    "robot_points",
    "aligned_skeleton",
    "align_to_heading",
    "fall_text",
    "BESIDE_OFFSET",
    "COMPARE_OFFSET",
]

_G = mujoco.mjtGeom

SKELETON_BONES: tuple[tuple[str, str], ...] = (
    ("head", "neck"),
    ("neck", "torso"),
    ("neck", "l_shoulder"),
    ("l_shoulder", "l_elbow"),
    ("l_elbow", "l_hand"),
    ("neck", "r_shoulder"),
    ("r_shoulder", "r_elbow"),
    ("r_elbow", "r_hand"),
    ("torso", "l_hip"),
    ("l_hip", "l_knee"),
    ("l_knee", "l_foot"),
    ("torso", "r_hip"),
    ("r_hip", "r_knee"),
    ("r_knee", "r_foot"),
    ("l_hip", "r_hip"),
)
_BONE_IDX = np.array([[SKELETON_JOINTS.index(a), SKELETON_JOINTS.index(b)] for a, b in SKELETON_BONES])


def geom_mesh(m: mujoco.MjModel, g: int) -> trimesh.Trimesh | None:
    t, s = m.geom_type[g], m.geom_size[g]
    if t == _G.mjGEOM_BOX:
        return trimesh.creation.box(extents=2 * s)
    if t == _G.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=2, radius=s[0])
    if t == _G.mjGEOM_CAPSULE:
        return trimesh.creation.capsule(height=2 * s[1], radius=s[0], count=[12, 12])
    if t == _G.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=s[0], height=2 * s[1], sections=16)
    if t == _G.mjGEOM_ELLIPSOID:
        return trimesh.creation.icosphere(subdivisions=2).apply_scale(s)
    if t == _G.mjGEOM_MESH:
        i = m.geom_dataid[g]
        v, f = m.mesh_vertadr[i], m.mesh_faceadr[i]
        return trimesh.Trimesh(
            m.mesh_vert[v : v + m.mesh_vertnum[i]], m.mesh_face[f : f + m.mesh_facenum[i]], process=False
        )
    return None


def drawn_bodies(m: mujoco.MjModel) -> np.ndarray:
    """Ids of the robot bodies that carry at least one drawable geom (the world excluded)."""
    ids = sorted(
        {int(m.geom_bodyid[g]) for g in range(m.ngeom) if m.geom_bodyid[g] > 0 and geom_mesh(m, g) is not None}
    )
    return np.array(ids, dtype=int)


def drawn_geoms(m: mujoco.MjModel) -> np.ndarray:
    """Ids of the drawable geoms of the robot's bodies (the world's floor excluded)."""
    return np.array([g for g in range(m.ngeom) if m.geom_bodyid[g] > 0 and geom_mesh(m, g) is not None], dtype=int)


def link_poses(
    m: mujoco.MjModel, qpos: np.ndarray, bodies: np.ndarray, geoms: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """World poses for each qpos row (F, nq): body positions (F, nb, 3) and quaternions w,x,y,z (F, nb, 4),
    then geom positions (F, ng, 3) and quaternions (F, ng, 4), m."""
    qpos = np.asarray(qpos, dtype=float)
    d = mujoco.MjData(m)
    F = qpos.shape[0]
    bpos, bquat = np.empty((F, len(bodies), 3)), np.empty((F, len(bodies), 4))
    gpos, gquat = np.empty((F, len(geoms), 3)), np.empty((F, len(geoms), 4))
    q = np.empty(4)
    for i in range(F):
        d.qpos[:] = qpos[i]
        mujoco.mj_kinematics(m, d)
        bpos[i] = d.xpos[bodies]
        bquat[i] = d.xquat[bodies]
        gpos[i] = d.geom_xpos[geoms]
        for k, g in enumerate(geoms):
            mujoco.mju_mat2Quat(q, d.geom_xmat[g])
            gquat[i, k] = q
    return bpos, bquat, gpos, gquat


def body_poses(m: mujoco.MjModel, qpos: np.ndarray, bodies: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World positions (F, nb, 3) and quaternions w,x,y,z (F, nb, 4) of ``bodies`` for each qpos row (F, nq)."""
    bpos, bquat, _, _ = link_poses(m, qpos, bodies, np.zeros(0, dtype=int))
    return bpos, bquat


BESIDE_OFFSET = np.array([0.0, 0.45, 0.0])
"""Where the skeleton stands in 'beside' mode, relative to the robot it follows, m (world axes)."""
COMPARE_OFFSET = np.array([0.0, -0.75, 0.0])
"""Where the second robot of a side-by-side comparison stands, relative to the first, m (world axes: on its
right, which is the view's left from the front and the first view: away from the control panel)."""

# The skeleton drawn on the robot: the points carried by the torso are the robot's own (root, hips,
# shoulders), each limb bone hangs from its parent with the robot's length and the capture's direction,
# measured in the body frame the mapping reads that limb against (arms: upper body, legs: lower body).
_TORSO_POINTS = ("torso", "neck", "l_shoulder", "r_shoulder", "l_hip", "r_hip")
_LIMB_BONES: tuple[tuple[str, str, str], ...] = (
    ("neck", "head", "upper"),
    ("l_shoulder", "l_elbow", "upper"),
    ("l_elbow", "l_hand", "upper"),
    ("r_shoulder", "r_elbow", "upper"),
    ("r_elbow", "r_hand", "upper"),
    ("l_hip", "l_knee", "lower"),
    ("l_knee", "l_foot", "lower"),
    ("r_hip", "r_knee", "lower"),
    ("r_knee", "r_foot", "lower"),
)
_J = SKELETON_JOINTS.index


def _point_ids(m: mujoco.MjModel) -> list[tuple[str, int]]:
    """(kind, id) in ``m`` of each OpenNI point's stand-in (:data:`mapping.frames.NAO_SKELETON_POINTS`)."""
    ids = []
    for joint in SKELETON_JOINTS:
        kind, name = NAO_SKELETON_POINTS[joint]
        try:
            ids.append((kind, int({"body": m.body, "joint": m.joint, "site": m.site}[kind](name).id)))
        except KeyError:
            raise ModelError(f"the robot model has no {kind} {name!r} (the skeleton point {joint!r})") from None
    return ids


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    """(3, 3) rotation matrix of a w, x, y, z quaternion."""
    out = np.empty(9)
    mujoco.mju_quat2Mat(out, np.asarray(q, dtype=float))
    return out.reshape(3, 3)


def robot_points(m: mujoco.MjModel, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The robot's own 15 OpenNI points for each qpos row (F, nq): (F, 15, 3) m, world frame, then the
    torso body's position (F, 3) and rotation matrix (F, 3, 3) (columns: its forward, left, up axes)."""
    qpos = np.atleast_2d(np.asarray(qpos, dtype=float))
    ids = _point_ids(m)
    torso = m.body("torso").id
    d = mujoco.MjData(m)
    F = qpos.shape[0]
    pts, tpos, trot = np.empty((F, len(ids), 3)), np.empty((F, 3)), np.empty((F, 3, 3))
    for i in range(F):
        d.qpos[:] = qpos[i]
        mujoco.mj_kinematics(m, d)
        for j, (kind, ident) in enumerate(ids):
            pts[i, j] = d.xpos[ident] if kind == "body" else d.xanchor[ident] if kind == "joint" else d.site_xpos[ident]
        tpos[i] = d.xpos[torso]
        trot[i] = d.xmat[torso].reshape(3, 3)
    return pts, tpos, trot


def _rest_points(m: mujoco.MjModel) -> np.ndarray:
    """(15, 3) the robot's points at the zero pose in its torso's coordinates, m."""
    q = np.zeros(m.nq)
    q[3] = 1.0
    pts, tpos, trot = robot_points(m, q)
    return (pts[0] - tpos[0]) @ trot[0]


def aligned_skeleton(skeleton: np.ndarray, qpos: np.ndarray, m: mujoco.MjModel) -> np.ndarray:
    """The human skeleton drawn on the robot, per robot frame: (F, 15, 3) m, world frame.

    Root, hips, shoulders and neck are the robot's (they ride on its torso, whatever the physics does
    with it); every limb bone (neck-head, shoulder-elbow-hand, hip-knee-foot) has the robot's length and
    the capture's direction, taken in the human body frame the mapping reads that limb against (arms:
    upper body, legs: lower body, :func:`mapping.frames.robot_torso_rotation`) and put in the robot torso's
    frame. Poses are thus compared joint by joint: for a robot posed with the mapped angles the skeleton's
    elbows, hands, knees and feet land on the robot's (up to the mapping's clamps and table step).

    Args:
        skeleton: (T, 15, 3) captured positions, m (:data:`SKELETON_JOINTS` order).
        qpos: (F, nq) robot states; frame ``i`` uses capture frame ``min(i, T - 1)`` (the hold repeats the last).
        m: the robot model (its points: :data:`mapping.frames.NAO_SKELETON_POINTS`).
    """
    pts, _tpos, trot = robot_points(m, qpos)
    return _aligned(np.asarray(skeleton, dtype=float), pts, trot, _rest_points(m))


def _aligned(s: np.ndarray, pts: np.ndarray, trot: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """:func:`aligned_skeleton` from the robot's points (F, 15, 3) and torso rotations (F, 3, 3)."""
    F = pts.shape[0]
    idx = np.minimum(np.arange(F), s.shape[0] - 1)
    frames = {"upper": robot_torso_rotation(s, "upper"), "lower": robot_torso_rotation(s, "lower")}
    out = np.empty((F, len(SKELETON_JOINTS), 3))
    for j in _TORSO_POINTS:
        out[:, _J(j)] = pts[:, _J(j)]
    for a, b, frame in _LIMB_BONES:
        length = float(np.linalg.norm(rest[_J(b)] - rest[_J(a)]))
        local = np.einsum("tji,tj->ti", frames[frame], unit(s[:, _J(b)] - s[:, _J(a)]))  # R^T d: robot-torso axes
        out[:, _J(b)] = out[:, _J(a)] + length * np.einsum("fij,fj->fi", trot, local[idx])
    return out


def align_to_heading(
    pos: np.ndarray, quat: np.ndarray, torso_pos: np.ndarray, torso_rot: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Poses (F, n, 3) / (F, n, 4) standing at the origin, moved per frame to the robot's torso position
    (x, y) and turned to its heading (yaw of ``torso_rot`` (F, 3, 3)); heights and tilts are kept."""
    yaw = np.arctan2(torso_rot[:, 1, 0], torso_rot[:, 0, 0])
    c, s = np.cos(yaw), np.sin(yaw)
    x, y = pos[..., 0], pos[..., 1]
    out_pos = np.stack(
        [
            c[:, None] * x - s[:, None] * y + torso_pos[:, None, 0],
            s[:, None] * x + c[:, None] * y + torso_pos[:, None, 1],
            pos[..., 2],
        ],
        axis=-1,
    )
    w, z = np.cos(yaw / 2)[:, None], np.sin(yaw / 2)[:, None]  # (w, 0, 0, z) * q
    qw, qx, qy, qz = quat[..., 0], quat[..., 1], quat[..., 2], quat[..., 3]
    out_quat = np.stack([w * qw - z * qz, w * qx - z * qy, w * qy + z * qx, w * qz + z * qw], axis=-1)
    return out_pos, out_quat


def fall_text(fallen: bool, fall_time: float, *, settle_time: float = 0.5) -> str:
    """The robot's fate in words. ``fall_time`` is the replay's (s from the motion start; negative: during
    the settle, when the robot moves from the zero pose to the motion's first frame for ``settle_time``)."""
    if not fallen:
        return "stays up"
    if not np.isfinite(fall_time):
        return "**falls**"
    if fall_time <= 0:
        into = settle_time + fall_time
        return (
            f"**falls during the settle**, {into:.2f} s after the start, before the motion begins: moving from "
            f"the zero pose to the motion's first frame already tips it over"
        )
    return f"**falls** at {fall_time:.2f} s into the motion"


@dataclass(frozen=True, eq=False)
class Track:
    """Everything needed to display one replay, frame by frame (precomputed).

    Attributes:
        label: what is shown (e.g. ``"captured"``, ``"initial fit"``, a run id).
        robot_pos, robot_quat: (F, nb, 3) / (F, nb, 4) body poses of the simulated robot (``"frames"`` drawing).
        robot_geom_pos, robot_geom_quat: (F, ng, 3) / (F, ng, 4) float32 geom poses (``"batched"`` drawing).
        ghost_pos, ghost_quat, ghost_geom_pos, ghost_geom_quat: the same for the kinematic target (target
            angles, soles on the ground), or None.
        skeleton_points: (F, 15, 3) float32 display skeleton, or None.
        skeleton_segments: (F, nbones, 2, 3) float32, or None.
        torso_error, joint_error: (F,) per-frame errors, rad^2.
        torso_pos: (F, 3) the robot torso's centre, m (camera framing).
        fallen: the robot fell; fall_time: when (s from the motion start; negative: during the settle) or NaN.
        fps: frame rate (50).
        settle_time: the replay's settle before the motion (frame 0 commanded from the zero pose), s.
        motion_frames: the motion's own frames (a league run's track; None: the current motion's).

    The ghost stands at the robot's torso position and heading (soles on the ground), and the skeleton
    rides on the robot (:func:`aligned_skeleton`), so the three are compared where the robot is.
    """

    label: str
    robot_pos: np.ndarray
    robot_quat: np.ndarray
    robot_geom_pos: np.ndarray
    robot_geom_quat: np.ndarray
    ghost_pos: np.ndarray | None
    ghost_quat: np.ndarray | None
    ghost_geom_pos: np.ndarray | None
    ghost_geom_quat: np.ndarray | None
    skeleton_points: np.ndarray | None
    skeleton_segments: np.ndarray | None
    torso_error: np.ndarray
    joint_error: np.ndarray
    fallen: bool
    fall_time: float
    torso_pos: np.ndarray
    fps: float = 50.0
    settle_time: float = 0.5
    motion_frames: int | None = None
    """Frames of the motion itself after the settle (None: the current motion's, a Nao track); a league run's track
    sets it (its robot is not the workbench's Nao)."""

    @property
    def fate(self) -> str:
        """Whether and when the robot falls, in words (:func:`fall_text`)."""
        return fall_text(self.fallen, self.fall_time, settle_time=self.settle_time)

    @property
    def num_frames(self) -> int:
        return int(self.robot_pos.shape[0])

    @property
    def duration(self) -> float:
        return (self.num_frames - 1) / self.fps

    @classmethod
    def build(
        cls,
        label: str,
        qpos: np.ndarray,
        *,
        targets: np.ndarray | None,
        skeleton: np.ndarray | None,
        torso_error: np.ndarray,
        joint_error: np.ndarray,
        fallen: bool,
        fall_time: float,
        model: mujoco.MjModel | None = None,
        fps: float = 50.0,
        settle_time: float = 0.5,
        motion_frames: int | None = None,
    ) -> "Track":
        """Precompute a track from one replay's qpos (F, nq), its targets (T, 22) and skeleton (T, 15, 3); without
        either, ``model`` may be any robot's (the first body carries the torso)."""
        m = model or load_model()
        bodies, geoms = drawn_bodies(m), drawn_geoms(m)
        F = qpos.shape[0]
        f32 = np.float32
        rp, rq, rgp, rgq = link_poses(m, qpos, bodies, geoms)
        if targets is None and skeleton is None:  # nothing to align: any robot (a league robot has no Nao points)
            root = np.flatnonzero(bodies == 1)  # the first body carries the torso; drawn, its poses are there already
            tp, tq = (
                (rp[:, root[0]], rq[:, root[0]]) if root.size else (a[:, 0] for a in body_poses(m, qpos, np.array([1])))
            )
            tpos, trot = tp, np.stack([_quat_matrix(q) for q in tq])
        else:
            pts, tpos, trot = robot_points(m, qpos)
        gp = gq = ggp = ggq = None
        if targets is not None:
            t = np.asarray(targets, dtype=float)
            idx = np.minimum(np.arange(F), t.shape[0] - 1)
            uniq, inv = np.unique(idx, return_inverse=True)
            gq_rows = np.stack([qpos_for_pose(t[k], m) for k in uniq])
            gp, gq, ggp, ggq = (a[inv] for a in link_poses(m, gq_rows, bodies, geoms))
            gp, gq = align_to_heading(gp, gq, tpos, trot)
            ggp, ggq = align_to_heading(ggp, ggq, tpos, trot)
            ggp, ggq = ggp.astype(f32), ggq.astype(f32)
        sp = ss = None
        if skeleton is not None:
            sp = np.ascontiguousarray(
                _aligned(np.asarray(skeleton, dtype=float), pts, trot, _rest_points(m)), dtype=np.float32
            )
            ss = np.ascontiguousarray(sp[:, _BONE_IDX], dtype=np.float32)
        return cls(
            label=label,
            robot_pos=rp,
            robot_quat=rq,
            robot_geom_pos=rgp.astype(f32),
            robot_geom_quat=rgq.astype(f32),
            ghost_pos=gp,
            ghost_quat=gq,
            ghost_geom_pos=ggp,
            ghost_geom_quat=ggq,
            skeleton_points=sp,
            skeleton_segments=ss,
            torso_error=np.asarray(torso_error, float),
            joint_error=np.asarray(joint_error, float),
            fallen=bool(fallen),
            fall_time=float(fall_time),
            torso_pos=tpos,
            fps=fps,
            settle_time=float(settle_time),
            motion_frames=motion_frames,
        )
