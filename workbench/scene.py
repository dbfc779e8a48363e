"""The 3-D scene: the Nao drawn from its MJCF geoms, its kinematic-target ghost, the human skeleton, a ground grid.

Everything a displayed frame needs is precomputed once per replay (:class:`Track`): body and geom
poses of the robot (from ``mj_kinematics`` of each recorded ``Replay.qpos`` row) and of the ghost
(the target angles standing on the ground), and the skeleton's segments. :meth:`Scene.show` is then
array indexing plus handle assignments inside one ``server.atomic()`` block.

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

from nao_workbench.sim.model import load_model, qpos_for_pose
from nao_workbench.sim.motion import SKELETON_JOINTS

__all__ = ["Track", "Scene", "DrawMode", "DRAW_MODES", "body_poses", "link_poses", "drawn_bodies", "drawn_geoms",
           "SKELETON_BONES", "skeleton_display_points"]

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

ROBOT_HEIGHT = 0.57
"""Approximate standing height of the Nao, m (the skeleton is scaled to it)."""
BESIDE_OFFSET = np.array([0.0, 0.55, 0.0])
"""Where the skeleton stands in 'beside' mode, relative to the robot's start, m."""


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


def skeleton_display_points(skeleton: np.ndarray, *, height: float = ROBOT_HEIGHT) -> np.ndarray:
    """(T, 15, 3) skeleton scaled to the robot's height, its first-frame hip centre at x = y = 0, feet at z = 0."""
    s = np.asarray(skeleton, dtype=float)
    hips = s[0, [SKELETON_JOINTS.index("l_hip"), SKELETON_JOINTS.index("r_hip")]].mean(axis=0)
    z0 = float(np.nanmin(s[:, :, 2]))
    stature = float(np.nanmax(s[0, :, 2]) - np.nanmin(s[0, :, 2]))
    k = height / stature if stature > 0.2 else 1.0
    out = (s - np.array([hips[0], hips[1], z0])) * k
    return out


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
        fallen: the robot fell; fall_time: when (s from the motion start) or NaN.
        fps: frame rate (50).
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
    fps: float = 50.0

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
    ) -> "Track":
        """Precompute a track from one replay's qpos (F, nq), its targets (T, 22) and skeleton (T, 15, 3)."""
        m = model or load_model()
        bodies, geoms = drawn_bodies(m), drawn_geoms(m)
        F = qpos.shape[0]
        f32 = np.float32
        rp, rq, rgp, rgq = link_poses(m, qpos, bodies, geoms)
        gp = gq = ggp = ggq = None
        if targets is not None:
            t = np.asarray(targets, dtype=float)
            idx = np.minimum(np.arange(F), t.shape[0] - 1)
            uniq, inv = np.unique(idx, return_inverse=True)
            gq_rows = np.stack([qpos_for_pose(t[k], m) for k in uniq])
            gp, gq, ggp, ggq = (a[inv] for a in link_poses(m, gq_rows, bodies, geoms))
            ggp, ggq = ggp.astype(f32), ggq.astype(f32)
        sp = ss = None
        if skeleton is not None:
            pts = skeleton_display_points(skeleton)
            idx = np.minimum(np.arange(F), pts.shape[0] - 1)
            sp = np.ascontiguousarray(pts[idx], dtype=np.float32)
            ss = np.ascontiguousarray(sp[:, _BONE_IDX], dtype=np.float32)
        return cls(
            label=label, robot_pos=rp, robot_quat=rq, robot_geom_pos=rgp.astype(f32), robot_geom_quat=rgq.astype(f32),
            ghost_pos=gp, ghost_quat=gq, ghost_geom_pos=ggp, ghost_geom_quat=ggq, skeleton_points=sp,
            skeleton_segments=ss, torso_error=np.asarray(torso_error, float), joint_error=np.asarray(joint_error, float),
            fallen=bool(fallen), fall_time=float(fall_time), fps=fps,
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


class Scene:
    """The robot, ghost, skeleton and ground, and the per-frame update (``draw``: see :data:`DRAW_MODES`)."""

    def __init__(self, server: viser.ViserServer, model: mujoco.MjModel | None = None, *,
                 draw: DrawMode = "batched") -> None:
        if draw not in DRAW_MODES:
            raise ValueError(f"unknown draw mode {draw!r}; valid: {', '.join(DRAW_MODES)}")
        self.server = server
        self.model = model or load_model()
        self.draw = draw
        body_set = _BatchedBodySet if draw == "batched" else _FrameBodySet
        self._lock = threading.Lock()
        s = server.scene
        s.set_up_direction("+z")
        self.grid = s.add_grid("/ground", width=4.0, height=4.0, cell_size=0.1, section_size=0.5,
                               cell_color=(210, 210, 210), section_color=(150, 150, 150), plane_opacity=0.0)
        self.robot_root = s.add_frame("/robot", show_axes=False)
        self.robot = body_set(server, self.model, "/robot", opacity=None, color=None)
        self.ghost_root = s.add_frame("/ghost", show_axes=False)
        self.ghost = body_set(server, self.model, "/ghost", opacity=0.28, color=(120, 200, 255))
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
        self.track: Track | None = None
        self.frame_index = -1
        self._ghost_on = False
        self._beside = False
        self.set_skeleton_beside(False)
        # a standing robot before anything is loaded
        q0 = qpos_for_pose(np.zeros(22), self.model)
        bp, bq, gp, gq = link_poses(self.model, q0[None], drawn_bodies(self.model), drawn_geoms(self.model))
        p, q = (gp, gq) if draw == "batched" else (bp, bq)
        with server.atomic():
            self.robot.set_pose(p[0], q[0])
            self.ghost.set_pose(p[0], q[0])
        self.ghost_root.visible = False

    # ------------------------------------------------------------------ toggles
    def set_skeleton_visible(self, visible: bool) -> None:
        self.skeleton_root.visible = bool(visible)

    def set_ghost_visible(self, visible: bool) -> None:
        self.ghost_root.visible = bool(visible)
        self._ghost_on = bool(visible)
        if visible and self.frame_index >= 0:
            self.show(self.frame_index)  # the ghost is not updated while hidden

    def set_skeleton_beside(self, beside: bool) -> None:
        """Skeleton overlaid on the robot (False) or standing beside it (True)."""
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

    def show(self, i: int) -> int:
        """Display frame ``i`` (clipped) of the current track; returns the index shown."""
        with self._lock:
            tr = self.track
            if tr is None:
                return -1
            i = int(min(max(i, 0), tr.num_frames - 1))
            with self.server.atomic():
                self.robot.show(tr, i, ghost=False)
                if tr.ghost_pos is not None and self._ghost_on:
                    self.ghost.show(tr, i, ghost=True)
                if tr.skeleton_segments is not None:
                    assert tr.skeleton_points is not None  # Track.build sets points and segments together
                    self.bones.points = tr.skeleton_segments[i]
                    self.joints.points = tr.skeleton_points[i]
            self.frame_index = i
            return i

    def torso_position(self) -> np.ndarray:
        """Position the server last sent for the robot's torso (its frame, or its geom when batched), m (for tests)."""
        return self.robot.first_position()
