"""The 3-D scene: the Nao drawn from its MJCF geoms, its kinematic-target ghost, the human skeleton, a ground
grid, and a second robot for side-by-side comparison (:meth:`Scene.set_compare`) on the same frame.

Everything a displayed frame needs is precomputed once per replay (:class:`Track`): body and geom
poses of the robot (from ``mj_kinematics`` of each recorded ``Replay.qpos`` row), of the ghost (the
target angles standing on the ground at the robot's place and heading, :func:`align_to_heading`),
and the skeleton drawn on the robot (:func:`aligned_skeleton`). :meth:`Scene.show` is then array
indexing plus handle assignments inside one ``server.atomic()`` block. :func:`camera_pose` gives
the camera presets, :func:`fall_text` the robot's fate in words.

Two ways to draw a robot (:data:`DRAW_MODES`):

* ``"batched"`` (default): the geoms grouped by shape (every box is one unit box scaled per axis,
  every sphere one unit sphere), each group one viser batched mesh with per-instance colour, pose
  and scale. A frame is 2 messages per group (positions, orientations): 6 for the Nao.
* ``"frames"``: one viser frame per body with its geoms as children, 2 messages per body (26 for
  the Nao). The first implementation; kept so that ``bench/gui.py`` measures both side by side.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Literal, get_args

import mujoco
import numpy as np
import trimesh
import viser

from nao_workbench.mapping.frames import NAO_SKELETON_POINTS, robot_torso_rotation, unit
from nao_workbench.sim.errors import ModelError
from nao_workbench.sim.model import load_model, qpos_for_pose
from nao_workbench.sim.motion import SKELETON_JOINTS

__all__ = ["Track", "Scene", "DrawMode", "DRAW_MODES", "body_poses", "link_poses", "drawn_bodies", "drawn_geoms",
           "SKELETON_BONES", "robot_points", "aligned_skeleton", "align_to_heading", "fall_text",
           "CameraPreset", "CAMERA_PRESETS", "camera_pose", "COMPARE_OFFSET"]

DrawMode = Literal["batched", "frames"]
DRAW_MODES: tuple[str, ...] = get_args(DrawMode)

_G = mujoco.mjtGeom

SKELETON_BONES: tuple[tuple[str, str], ...] = (
    ("head", "neck"), ("neck", "torso"),
    ("neck", "l_shoulder"), ("l_shoulder", "l_elbow"), ("l_elbow", "l_hand"),
    ("neck", "r_shoulder"), ("r_shoulder", "r_elbow"), ("r_elbow", "r_hand"),
    ("torso", "l_hip"), ("l_hip", "l_knee"), ("l_knee", "l_foot"),
    ("torso", "r_hip"), ("r_hip", "r_knee"), ("r_knee", "r_foot"),
    ("l_hip", "r_hip"),
)
_BONE_IDX = np.array([[SKELETON_JOINTS.index(a), SKELETON_JOINTS.index(b)] for a, b in SKELETON_BONES])

def _geom_mesh(m: mujoco.MjModel, g: int) -> trimesh.Trimesh | None:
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
        return trimesh.Trimesh(m.mesh_vert[v:v + m.mesh_vertnum[i]], m.mesh_face[f:f + m.mesh_facenum[i]], process=False)
    return None


def drawn_bodies(m: mujoco.MjModel) -> np.ndarray:
    """Ids of the robot bodies that carry at least one drawable geom (the world excluded)."""
    ids = sorted({int(m.geom_bodyid[g]) for g in range(m.ngeom) if m.geom_bodyid[g] > 0 and _geom_mesh(m, g) is not None})
    return np.array(ids, dtype=int)


def drawn_geoms(m: mujoco.MjModel) -> np.ndarray:
    """Ids of the drawable geoms of the robot's bodies (the world's floor excluded)."""
    return np.array([g for g in range(m.ngeom) if m.geom_bodyid[g] > 0 and _geom_mesh(m, g) is not None], dtype=int)


def link_poses(m: mujoco.MjModel, qpos: np.ndarray, bodies: np.ndarray, geoms: np.ndarray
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
    ("l_shoulder", "l_elbow", "upper"), ("l_elbow", "l_hand", "upper"),
    ("r_shoulder", "r_elbow", "upper"), ("r_elbow", "r_hand", "upper"),
    ("l_hip", "l_knee", "lower"), ("l_knee", "l_foot", "lower"),
    ("r_hip", "r_knee", "lower"), ("r_knee", "r_foot", "lower"),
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


def align_to_heading(pos: np.ndarray, quat: np.ndarray, torso_pos: np.ndarray, torso_rot: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Poses (F, n, 3) / (F, n, 4) standing at the origin, moved per frame to the robot's torso position
    (x, y) and turned to its heading (yaw of ``torso_rot`` (F, 3, 3)); heights and tilts are kept."""
    yaw = np.arctan2(torso_rot[:, 1, 0], torso_rot[:, 0, 0])
    c, s = np.cos(yaw), np.sin(yaw)
    x, y = pos[..., 0], pos[..., 1]
    out_pos = np.stack([c[:, None] * x - s[:, None] * y + torso_pos[:, None, 0],
                        s[:, None] * x + c[:, None] * y + torso_pos[:, None, 1], pos[..., 2]], axis=-1)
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
        return (f"**falls during the settle**, {into:.2f} s after the start, before the motion begins: moving from "
                f"the zero pose to the motion's first frame already tips it over")
    return f"**falls** at {fall_time:.2f} s into the motion"


CameraPreset = Literal["front", "side", "top", "reset"]
CAMERA_PRESETS: tuple[str, ...] = get_args(CameraPreset)
CAMERA_FOV = np.deg2rad(45.0)
"""Vertical field of view of the presets, rad (narrower than three.js's 75 deg: a 0.57 m robot fills the view)."""
# From the target to the camera. The side view looks at the robot's left a little from the front: a
# compared robot (on the right, :data:`COMPARE_OFFSET`) stands behind it, offset on the view.
_VIEW_DIRS = {"front": np.array([1.0, 0.0, 0.12]), "side": np.array([0.6, 1.0, 0.15]),
              "top": np.array([0.02, 0.0, 1.0]), "reset": np.array([1.0, 0.5, 0.4])}
PANEL_SHIFT = 0.3
"""Share of the view's height by which the presets move what is shown to the left of the view's centre
(the control panel covers the right third of a 1100-pixel-wide window)."""


def camera_pose(preset: str, target: np.ndarray | tuple[float, float, float], *, width: float = 0.0, height: float = 0.57
                ) -> tuple[np.ndarray, np.ndarray]:
    """Camera (position, look_at), m, for ``preset`` (:data:`CAMERA_PRESETS`) around ``target`` (the middle
    of what is shown): far enough that a robot of ``height`` m fills about 60 % of the view height, and
    ``width`` m of side-by-side robots fit across it."""
    if preset not in _VIEW_DIRS:
        raise ValueError(f"unknown camera preset {preset!r}; valid: {', '.join(CAMERA_PRESETS)}")
    target = np.asarray(target, dtype=float)
    span = max(height / 0.6, (width + 0.45) / 0.95)  # m of the scene across the view's height
    dist = span / (2 * np.tan(CAMERA_FOV / 2))
    d = _VIEW_DIRS[preset] / np.linalg.norm(_VIEW_DIRS[preset])
    right = np.array([-d[1], d[0], 0.0]) / np.hypot(d[0], d[1])  # the view's rightward axis
    look_at = target + PANEL_SHIFT * span * right
    return look_at + dist * d, look_at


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
    ) -> "Track":
        """Precompute a track from one replay's qpos (F, nq), its targets (T, 22) and skeleton (T, 15, 3)."""
        m = model or load_model()
        bodies, geoms = drawn_bodies(m), drawn_geoms(m)
        F = qpos.shape[0]
        f32 = np.float32
        rp, rq, rgp, rgq = link_poses(m, qpos, bodies, geoms)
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
            sp = np.ascontiguousarray(_aligned(np.asarray(skeleton, dtype=float), pts, trot, _rest_points(m)), dtype=np.float32)
            ss = np.ascontiguousarray(sp[:, _BONE_IDX], dtype=np.float32)
        return cls(
            label=label, robot_pos=rp, robot_quat=rq, robot_geom_pos=rgp.astype(f32), robot_geom_quat=rgq.astype(f32),
            ghost_pos=gp, ghost_quat=gq, ghost_geom_pos=ggp, ghost_geom_quat=ggq, skeleton_points=sp,
            skeleton_segments=ss, torso_error=np.asarray(torso_error, float), joint_error=np.asarray(joint_error, float),
            fallen=bool(fallen), fall_time=float(fall_time), torso_pos=tpos, fps=fps, settle_time=float(settle_time),
        )


class _FrameBodySet:
    """``"frames"`` drawing: one viser frame per drawn body, the geoms as child meshes at their constant local pose."""

    def __init__(self, server: viser.ViserServer, m: mujoco.MjModel, root: str, *, opacity: float | None,
                 color: tuple[int, int, int] | None) -> None:
        self.bodies = drawn_bodies(m)
        self.frames: list[viser.FrameHandle] = []
        for b in self.bodies:
            name = m.body(int(b)).name
            fr = server.scene.add_frame(f"{root}/{name}", show_axes=False)
            self.frames.append(fr)
            for g in np.flatnonzero(m.geom_bodyid == b):
                mesh = _geom_mesh(m, int(g))
                if mesh is None:
                    continue
                rgba = m.geom_rgba[g]
                rgb = color or (int(255 * rgba[0]), int(255 * rgba[1]), int(255 * rgba[2]))
                server.scene.add_mesh_simple(
                    f"{root}/{name}/g{int(g)}", mesh.vertices, mesh.faces, color=rgb, opacity=opacity,
                    position=m.geom_pos[g], wxyz=m.geom_quat[g], flat_shading=False,
                    cast_shadow=opacity is None, receive_shadow=opacity is None,
                )

    def show(self, tr: Track, i: int, ghost: bool) -> None:
        pos, quat = (tr.ghost_pos, tr.ghost_quat) if ghost else (tr.robot_pos, tr.robot_quat)
        assert pos is not None and quat is not None  # the ghost is shown only for a track that has one
        self.set_pose(pos[i], quat[i])

    def set_pose(self, pos: np.ndarray, quat: np.ndarray) -> None:
        """Body positions (nb, 3) and quaternions (nb, 4), m."""
        for k, fr in enumerate(self.frames):
            fr.position = pos[k]
            fr.wxyz = quat[k]

    def first_position(self) -> np.ndarray:
        return np.array(self.frames[0].position)

    def handles(self) -> list[viser.FrameHandle]:
        """The scene nodes of this set (removing them removes the set)."""
        return list(self.frames)


def _shape_key(m: mujoco.MjModel, g: int) -> tuple[str, np.ndarray]:
    """Which shared shape geom ``g`` is an instance of, and its per-axis scale: every box is a unit box,
    every sphere and ellipsoid a unit sphere; any other geom is a shape of its own."""
    t, s = m.geom_type[g], m.geom_size[g]
    if t == _G.mjGEOM_BOX:
        return "box", 2 * s
    if t == _G.mjGEOM_SPHERE:
        return "sphere", np.full(3, s[0])
    if t == _G.mjGEOM_ELLIPSOID:
        return "sphere", s.copy()
    return f"g{g}", np.ones(3)


_UNIT_SHAPES = {"box": lambda: trimesh.creation.box(extents=np.ones(3)),
                "sphere": lambda: trimesh.creation.icosphere(subdivisions=2, radius=1.0)}


class _BatchedBodySet:
    """``"batched"`` drawing: the drawn geoms grouped by shape, one viser batched mesh per group
    (per-instance colour, scale and pose); a frame's update is 2 messages per group."""

    def __init__(self, server: viser.ViserServer, m: mujoco.MjModel, root: str, *, opacity: float | None,
                 color: tuple[int, int, int] | None) -> None:
        self.geoms = drawn_geoms(m)
        groups: dict[str, list[int]] = {}
        scales: dict[str, list[np.ndarray]] = {}
        for k, g in enumerate(self.geoms):
            key, scale = _shape_key(m, int(g))
            groups.setdefault(key, []).append(k)
            scales.setdefault(key, []).append(scale)
        self.groups: list[tuple[viser.BatchedMeshHandle, np.ndarray]] = []
        for key, cols in groups.items():
            mesh = _UNIT_SHAPES[key]() if key in _UNIT_SHAPES else _geom_mesh(m, int(self.geoms[cols[0]]))
            assert mesh is not None  # drawn_geoms keeps only geoms that have a mesh
            idx = np.array(cols, dtype=int)
            n = len(idx)
            rgb = (np.tile(np.array(color, np.uint8), (n, 1)) if color is not None else
                   (255 * m.geom_rgba[self.geoms[idx], :3]).astype(np.uint8))
            h = server.scene.add_batched_meshes_simple(
                f"{root}/{key}", np.asarray(mesh.vertices, np.float32), np.asarray(mesh.faces, np.uint32),
                batched_wxyzs=np.tile(np.array([1, 0, 0, 0], np.float32), (n, 1)),
                batched_positions=np.zeros((n, 3), np.float32),
                batched_scales=np.asarray(scales[key], np.float32), batched_colors=rgb, lod="off",
                opacity=opacity, flat_shading=False, cast_shadow=opacity is None, receive_shadow=opacity is None,
            )
            self.groups.append((h, idx))

    def show(self, tr: Track, i: int, ghost: bool) -> None:
        pos, quat = (tr.ghost_geom_pos, tr.ghost_geom_quat) if ghost else (tr.robot_geom_pos, tr.robot_geom_quat)
        assert pos is not None and quat is not None  # the ghost is shown only for a track that has one
        self.set_pose(pos[i], quat[i])

    def set_pose(self, pos: np.ndarray, quat: np.ndarray) -> None:
        """Geom positions (ng, 3) and quaternions (ng, 4), m."""
        for h, idx in self.groups:
            h.batched_positions = pos[idx]
            h.batched_wxyzs = quat[idx]

    def first_position(self) -> np.ndarray:
        for h, idx in self.groups:
            hit = np.flatnonzero(idx == 0)
            if hit.size:
                return np.array(h.batched_positions[hit[0]], dtype=float)
        raise AssertionError("no drawn geom")

    def handles(self) -> list[viser.BatchedMeshHandle]:
        """The scene nodes of this set (removing them removes the set)."""
        return [h for h, _ in self.groups]


class Scene:
    """The robot, ghost, skeleton and ground, and the per-frame update (``draw``: see :data:`DRAW_MODES`)."""

    def __init__(self, server: viser.ViserServer, model: mujoco.MjModel | None = None, *,
                 draw: DrawMode = "batched") -> None:
        if draw not in DRAW_MODES:
            raise ValueError(f"unknown draw mode {draw!r}; valid: {', '.join(DRAW_MODES)}")
        self.server = server
        self.model = model or load_model()
        self.draw = draw
        self._lock = threading.Lock()
        s = server.scene
        s.set_up_direction("+z")
        self.grid = s.add_grid("/ground", width=4.0, height=4.0, cell_size=0.1, section_size=0.5,
                               cell_color=(210, 210, 210), section_color=(150, 150, 150), plane_opacity=0.0)
        self._build_robot()
        self.skeleton_root = s.add_frame("/skeleton", show_axes=False)
        n_bones = len(SKELETON_BONES)
        self.bones = s.add_line_segments(
            "/skeleton/bones", np.zeros((n_bones, 2, 3), np.float32), colors=(255, 140, 0), thickness=5.0,
            thickness_units="screen",
        )
        self.joints = s.add_point_cloud(
            "/skeleton/joints", np.zeros((len(SKELETON_JOINTS), 3), np.float32), colors=(220, 40, 40),
            point_size=0.018, point_shape="circle", precision="float32",
        )
        # the second robot of a side-by-side comparison (captured vs result, run A vs run B), hidden until used
        self.compare_root = s.add_frame("/compare", show_axes=False, position=COMPARE_OFFSET, visible=False)
        self.compare = self._body_set()(server, self.model, "/compare", opacity=None, color=None)
        label_at = (0.0, 0.0, 0.68)
        self.robot_label = s.add_label("/robot_label", "", position=label_at, anchor="bottom-center", visible=False)
        self.compare_label = s.add_label("/compare/label", "", position=label_at, anchor="bottom-center")
        self.track: Track | None = None
        self.compare_track: Track | None = None
        self.frame_index = -1
        self.compare_frame_index = -1
        self._ghost_on = False
        self._beside = False
        self.set_skeleton_beside(False)
        self._stand()
        self.ghost_root.visible = False

    # ------------------------------------------------------------------ the robot model
    def _body_set(self) -> "type[_BatchedBodySet] | type[_FrameBodySet]":
        return _BatchedBodySet if self.draw == "batched" else _FrameBodySet

    def _build_robot(self) -> None:
        """The robot and ghost of :attr:`model` (their scene nodes)."""
        body_set = self._body_set()
        s = self.server.scene
        self.robot_root = s.add_frame("/robot", show_axes=False)
        self.robot = body_set(self.server, self.model, "/robot", opacity=None, color=None)
        self.ghost_root = s.add_frame("/ghost", show_axes=False)
        self.ghost = body_set(self.server, self.model, "/ghost", opacity=0.28, color=(120, 200, 255))

    def _stand(self) -> None:
        """The robot and ghost standing in the zero pose (before a track is shown)."""
        q0 = qpos_for_pose(np.zeros(22), self.model)
        bp, bq, gp, gq = link_poses(self.model, q0[None], drawn_bodies(self.model), drawn_geoms(self.model))
        p, q = (gp, gq) if self.draw == "batched" else (bp, bq)
        with self.server.atomic():
            self.robot.set_pose(p[0], q[0])
            self.ghost.set_pose(p[0], q[0])
            self.compare.set_pose(p[0], q[0])

    def set_model(self, model: mujoco.MjModel) -> None:
        """Draw ``model`` from now on (the web app's robot profile): the robot, ghost and compared robot are rebuilt
        standing, the tracks are cleared (their poses belong to the old model) and the comparison is hidden."""
        if model is self.model:
            return
        with self._lock:
            ghost_on = self.ghost_root.visible
            self.track, self.frame_index = None, -1
            self.compare_track, self.compare_frame_index = None, -1
            self.robot_root.remove()  # and the robot's meshes beneath it
            self.ghost_root.remove()
            for handle in self.compare.handles():  # not /compare itself: its label stays
                handle.remove()
            self.model = model
            self._build_robot()
            self.compare = self._body_set()(self.server, self.model, "/compare", opacity=None, color=None)
            self.compare_root.visible = False
            self.robot_label.visible = False
            self._stand()
            self.ghost_root.visible = ghost_on

    # ------------------------------------------------------------------ toggles
    def set_skeleton_visible(self, visible: bool) -> None:
        self.skeleton_root.visible = bool(visible)

    def set_ghost_visible(self, visible: bool) -> None:
        self.ghost_root.visible = bool(visible)
        self._ghost_on = bool(visible)
        if visible and self.frame_index >= 0:
            self.show(self.frame_index)  # the ghost is not updated while hidden

    def set_skeleton_beside(self, beside: bool) -> None:
        """Skeleton on the robot (False) or following it at :data:`BESIDE_OFFSET` (True)."""
        self._beside = bool(beside)
        self.skeleton_root.position = BESIDE_OFFSET if beside else np.zeros(3)

    @property
    def skeleton_beside(self) -> bool:
        return self._beside

    # ------------------------------------------------------------------ frames
    def set_track(self, track: Track | None) -> None:
        with self._lock:
            self.track = track
            self.frame_index = -1
        if track is not None:
            self.show(0)

    def set_compare(self, track: Track | None) -> None:
        """Show ``track`` as a second robot at :data:`COMPARE_OFFSET`, on the same frame as the first (None: hide it)."""
        with self._lock:
            self.compare_track = track
            self.compare_frame_index = -1
            self.compare_root.visible = track is not None
            self.robot_label.visible = track is not None
            if track is not None:
                self.compare_label.text = track.label
        self._label_main()
        if track is not None and self.frame_index >= 0:
            self.show(self.frame_index)

    def _label_main(self) -> None:
        tr = self.track
        if tr is not None and self.compare_track is not None:
            self.robot_label.text = tr.label

    def show(self, i: int) -> int:
        """Display frame ``i`` (clipped) of the current track, and of the compared one; returns the index shown."""
        with self._lock:
            tr = self.track
            if tr is None:
                return -1
            i = int(min(max(i, 0), tr.num_frames - 1))
            cmp = self.compare_track
            with self.server.atomic():
                self.robot.show(tr, i, ghost=False)
                if tr.ghost_pos is not None and self._ghost_on:
                    self.ghost.show(tr, i, ghost=True)
                if tr.skeleton_segments is not None:
                    assert tr.skeleton_points is not None  # Track.build sets points and segments together
                    self.bones.points = tr.skeleton_segments[i]
                    self.joints.points = tr.skeleton_points[i]
                if cmp is not None:
                    k = min(i, cmp.num_frames - 1)
                    self.compare.show(cmp, k, ghost=False)
                    self.compare_frame_index = k
            if self.frame_index < 0:
                self._label_main()
            self.frame_index = i
            return i

    def torso_position(self) -> np.ndarray:
        """Position the server last sent for the robot's torso (its frame, or its geom when batched), m (for tests)."""
        return self.robot.first_position()

    def compare_torso_position(self) -> np.ndarray:
        """The same for the compared robot, in world coordinates (its offset included), m (for tests)."""
        return self.compare.first_position() + np.asarray(self.compare_root.position, dtype=float)

    def focus(self) -> tuple[np.ndarray, float]:
        """Where the shown robots stand at the current frame: (middle point (3,), m; width across them, m)."""
        with self._lock:
            tr, i = self.track, max(self.frame_index, 0)
            if tr is None:
                return np.array([0.0, 0.0, 0.28]), 0.0
            torso = tr.torso_pos[min(i, tr.num_frames - 1)]
            if self.compare_track is None:
                return np.array([torso[0], torso[1], 0.28]), 0.0
            c = self.compare_track
            other = c.torso_pos[min(i, c.num_frames - 1)] + COMPARE_OFFSET
            mid = 0.5 * (torso + other)
            return np.array([mid[0], mid[1], 0.28]), float(np.linalg.norm((torso - other)[:2]))
