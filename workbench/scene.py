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
from typing import Literal, get_args

import mujoco
import numpy as np
import trimesh
import viser

from nao_workbench.sim.model import load_model, qpos_for_pose
from nao_workbench.sim.motion import SKELETON_JOINTS
from nao_workbench.workbench.camera import (  # noqa: F401  (re-exported: the scene's presets)
    CAMERA_FOV,
    CAMERA_PRESETS,
    PANEL_SHIFT,
    SIDE_COMPARE_OFFSET,
    VIEW_FILL,
    VIEW_MARGIN,
    CameraPreset,
    camera_pose,
    frame_pose,
    view_axes,
)
from nao_workbench.workbench.track import (  # noqa: F401  (re-exported: what the scene draws)
    BESIDE_OFFSET,
    COMPARE_OFFSET,
    SKELETON_BONES,
    Track,
    align_to_heading,
    aligned_skeleton,
    body_poses,
    drawn_bodies,
    drawn_geoms,
    fall_text,
    geom_mesh,
    link_poses,
    robot_points,
)

__all__ = [
    "Track",
    "Scene",
    "DrawMode",
    "DRAW_MODES",
    "body_poses",
    "link_poses",
    "drawn_bodies",
    "drawn_geoms",
    "SKELETON_BONES",
    "robot_points",
    "aligned_skeleton",
    "align_to_heading",
    "fall_text",
    "CameraPreset",
    "CAMERA_PRESETS",
    "camera_pose",
    "COMPARE_OFFSET",
    "SIDE_COMPARE_OFFSET",
    "frame_pose",
    "view_axes",
]

DrawMode = Literal["batched", "frames"]
DRAW_MODES: tuple[str, ...] = get_args(DrawMode)

_G = mujoco.mjtGeom


class _FrameBodySet:
    """``"frames"`` drawing: one viser frame per drawn body, the geoms as child meshes at their constant local pose."""

    def __init__(
        self,
        server: viser.ViserServer,
        m: mujoco.MjModel,
        root: str,
        *,
        opacity: float | None,
        color: tuple[int, int, int] | None,
    ) -> None:
        self.bodies = drawn_bodies(m)
        self.frames: list[viser.FrameHandle] = []
        for b in self.bodies:
            name = m.body(int(b)).name
            fr = server.scene.add_frame(f"{root}/{name}", show_axes=False)
            self.frames.append(fr)
            for g in np.flatnonzero(m.geom_bodyid == b):
                mesh = geom_mesh(m, int(g))
                if mesh is None:
                    continue
                rgba = m.geom_rgba[g]
                rgb = color or (int(255 * rgba[0]), int(255 * rgba[1]), int(255 * rgba[2]))
                server.scene.add_mesh_simple(
                    f"{root}/{name}/g{int(g)}",
                    mesh.vertices,
                    mesh.faces,
                    color=rgb,
                    opacity=opacity,
                    position=m.geom_pos[g],
                    wxyz=m.geom_quat[g],
                    flat_shading=False,
                    cast_shadow=opacity is None,
                    receive_shadow=opacity is None,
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


_UNIT_SHAPES = {
    "box": lambda: trimesh.creation.box(extents=np.ones(3)),
    "sphere": lambda: trimesh.creation.icosphere(subdivisions=2, radius=1.0),
}


class _BatchedBodySet:
    """``"batched"`` drawing: the drawn geoms grouped by shape, one viser batched mesh per group
    (per-instance colour, scale and pose); a frame's update is 2 messages per group."""

    def __init__(
        self,
        server: viser.ViserServer,
        m: mujoco.MjModel,
        root: str,
        *,
        opacity: float | None,
        color: tuple[int, int, int] | None,
    ) -> None:
        self.geoms = drawn_geoms(m)
        groups: dict[str, list[int]] = {}
        scales: dict[str, list[np.ndarray]] = {}
        for k, g in enumerate(self.geoms):
            key, scale = _shape_key(m, int(g))
            groups.setdefault(key, []).append(k)
            scales.setdefault(key, []).append(scale)
        self.groups: list[tuple[viser.BatchedMeshHandle, np.ndarray]] = []
        for key, cols in groups.items():
            mesh = _UNIT_SHAPES[key]() if key in _UNIT_SHAPES else geom_mesh(m, int(self.geoms[cols[0]]))
            assert mesh is not None  # drawn_geoms keeps only geoms that have a mesh
            idx = np.array(cols, dtype=int)
            n = len(idx)
            rgb = (
                np.tile(np.array(color, np.uint8), (n, 1))
                if color is not None
                else (255 * m.geom_rgba[self.geoms[idx], :3]).astype(np.uint8)
            )
            h = server.scene.add_batched_meshes_simple(
                f"{root}/{key}",
                np.asarray(mesh.vertices, np.float32),
                np.asarray(mesh.faces, np.uint32),
                batched_wxyzs=np.tile(np.array([1, 0, 0, 0], np.float32), (n, 1)),
                batched_positions=np.zeros((n, 3), np.float32),
                batched_scales=np.asarray(scales[key], np.float32),
                batched_colors=rgb,
                lod="off",
                opacity=opacity,
                flat_shading=False,
                cast_shadow=opacity is None,
                receive_shadow=opacity is None,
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


def _is_nao(m: mujoco.MjModel) -> bool:
    """Whether ``m`` is a Nao model (its foot geoms), not a league robot's."""
    try:
        m.geom("l_foot_geom")
    except KeyError:
        return False
    return True


class Scene:
    """The robot, ghost, skeleton and ground, and the per-frame update (``draw``: see :data:`DRAW_MODES`)."""

    def __init__(
        self, server: viser.ViserServer, model: mujoco.MjModel | None = None, *, draw: DrawMode = "batched"
    ) -> None:
        if draw not in DRAW_MODES:
            raise ValueError(f"unknown draw mode {draw!r}; valid: {', '.join(DRAW_MODES)}")
        self.server = server
        self.model = model or load_model()
        self.draw = draw
        self._lock = threading.Lock()
        s = server.scene
        s.set_up_direction("+z")
        self.grid = s.add_grid(
            "/ground",
            width=4.0,
            height=4.0,
            cell_size=0.1,
            section_size=0.5,
            cell_color=(210, 210, 210),
            section_color=(150, 150, 150),
            plane_opacity=0.0,
        )
        self._build_robot()
        self.skeleton_root = s.add_frame("/skeleton", show_axes=False)
        n_bones = len(SKELETON_BONES)
        self.bones = s.add_line_segments(
            "/skeleton/bones",
            np.zeros((n_bones, 2, 3), np.float32),
            colors=(255, 140, 0),
            thickness=5.0,
            thickness_units="screen",
        )
        self.joints = s.add_point_cloud(
            "/skeleton/joints",
            np.zeros((len(SKELETON_JOINTS), 3), np.float32),
            colors=(220, 40, 40),
            point_size=0.018,
            point_shape="circle",
            precision="float32",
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
        """The robot and ghost standing in the zero pose (before a track is shown; a model that is not a Nao's: its
        MJCF's own start pose)."""
        q0 = qpos_for_pose(np.zeros(22), self.model) if _is_nao(self.model) else self.model.qpos0.copy()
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
            if track is not None:  # a track without a skeleton or ghost (a league run's) hides the last one's
                has_skeleton = track.skeleton_segments is not None
                self.bones.visible = self.joints.visible = has_skeleton
                self.ghost_root.visible = self._ghost_on and track.ghost_pos is not None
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

    def set_compare_offset(self, offset: np.ndarray) -> None:
        """Stand the second robot at ``offset`` from the first (:data:`COMPARE_OFFSET`, or :data:`SIDE_COMPARE_OFFSET`
        for the side view)."""
        if not np.allclose(self.compare_root.position, offset):
            self.compare_root.position = np.asarray(offset, dtype=float)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Box (lo, hi) around the shown robot(s) at the current frame, from the ground to above their name tags, m."""
        with self._lock:
            tr, cmp, i = self.track, self.compare_track, max(self.frame_index, 0)
            if tr is None:
                return np.array([-0.15, -0.15, 0.0]), np.array([0.15, 0.15, 0.6])
            pts = [np.asarray(tr.robot_geom_pos[min(i, tr.num_frames - 1)], dtype=float)]
            if cmp is not None:
                off = np.asarray(self.compare_root.position, dtype=float)
                pts.append(np.asarray(cmp.robot_geom_pos[min(i, cmp.num_frames - 1)], dtype=float) + off)
                pts.append(np.array([[0.0, 0.0, 0.76], off + (0.0, 0.0, 0.76)]))  # the name tags above both
        p = np.concatenate(pts)
        lo, hi = p.min(axis=0) - 0.07, p.max(axis=0) + 0.07  # geom centres: add about a link's half size
        lo[2] = min(lo[2], 0.0)
        return lo, hi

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
            other = c.torso_pos[min(i, c.num_frames - 1)] + np.asarray(self.compare_root.position, dtype=float)
            mid = 0.5 * (torso + other)
            return np.array([mid[0], mid[1], 0.28]), float(np.linalg.norm((torso - other)[:2]))
