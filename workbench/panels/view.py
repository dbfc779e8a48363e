"""View panel: camera presets (front, side, top, reset) and follow-torso, the second robot beside the
shown one ("Compare with"), playback speed and loop, what the scene draws (skeleton, beside the robot or
on it, target ghost), and the text above the panels that says what the scene shows (:class:`AboutText`).

Speed, loop and the drawing toggles were the timeline's; they live here so that the timeline above the
tabs stays short (the tab bar shows on the first load at 1600 x 1000)."""

from __future__ import annotations

import contextlib
import threading
from dataclasses import dataclass

import numpy as np
import viser

from nao_workbench.workbench.display import COMPARE_NONE, Display
from nao_workbench.workbench.player import SPEEDS, Player
from nao_workbench.workbench.scene import (
    CAMERA_FOV,
    CAMERA_PRESETS,
    COMPARE_OFFSET,
    SIDE_COMPARE_OFFSET,
    Scene,
    frame_pose,
)
from nao_workbench.workbench.state import WorkbenchState
from nao_workbench.workbench.viewport_size import ViewportSizes

__all__ = [
    "ViewPanel",
    "AboutText",
    "FramedView",
    "frame_view",
    "view_size",
    "free_share",
    "speed_label",
    "FOLLOW_STEP",
]

FOLLOW_STEP = 0.005
"""m: the follow-torso camera moves once the torso has moved this far (not on every frame)."""


def speed_label(speed: float) -> str:
    """The Speed dropdown's text of a playback speed (1.5 -> "1.5x")."""
    return f"{speed:g}x"


PANEL_PX = 24 * 16 + 24
"""px the control panel covers at the view's right edge (viser's ``control_width="large"``: 24 em, and its margin)."""
NOTES_PX = 20 * 16 + 32
"""px the notifications cover at the view's left edge (viser shows them there, 20 em wide)."""


def free_share(width: float) -> tuple[float, float]:
    """The part of a view ``width`` CSS px wide (left, right edges, 0..1) that neither the control panel nor,
    where the view is wide enough to spare it, the notifications' column covers."""
    w = max(float(width), 1.0)
    right = max(0.4, (w - PANEL_PX) / w)
    left = NOTES_PX / w if (right * w - NOTES_PX) >= 0.45 * w else 0.0
    return left, right


@dataclass(frozen=True)
class FramedView:
    """A preset view sent to one tab, with what it was computed from (the tab's view then, the scene's box)."""

    client_id: int
    preset: str
    aspect: float
    """The tab's view width / height when the preset was chosen."""
    width: float
    """CSS px across the tab's view, as its page measured it (:mod:`workbench.viewport_size`; before the page's first
    report, viser's canvas pixels)."""
    lo: np.ndarray
    hi: np.ndarray
    """The box (m) shown: the scene's :meth:`Scene.bounds` when the preset was chosen."""
    position: np.ndarray
    look_at: np.ndarray
    """The camera pose sent, m."""


def view_size(client: viser.ClientHandle | None, sizes: ViewportSizes | None = None) -> tuple[float, float]:
    """(aspect, width in CSS px) of ``client``'s view: the size its page reported to ``sizes``; before that, the
    camera's canvas pixels; None, or a tab that has not reported its camera yet: a 1600 x 1000 view."""
    if client is None:
        return 1.6, 1600.0
    size = sizes.size(client) if sizes is not None else None
    if size is not None:
        return size[0] / size[1], float(size[0])
    with contextlib.suppress(Exception):
        return float(client.camera.aspect), float(client.camera.image_width)
    return 1.6, 1600.0


def frame_view(
    server: viser.ViserServer,
    scene: Scene,
    preset: str,
    clients: list[viser.ClientHandle] | None = None,
    sizes: ViewportSizes | None = None,
) -> list[FramedView]:
    """Point the camera of ``clients`` (default: every tab) at what the scene shows, from ``preset`` (both robots
    of a comparison inside the view: the side view stands the second one in front of the first, so the two
    stand side by side); ``reset`` is also where viser's own Reset View returns. Returns what each tab was sent."""
    scene.set_compare_offset(SIDE_COMPARE_OFFSET if preset == "side" else COMPARE_OFFSET)
    targets = clients if clients is not None else list(server.get_clients().values())
    lo, hi = scene.bounds()

    def pose(client: viser.ClientHandle | None) -> tuple[float, float, np.ndarray, np.ndarray]:
        aspect, width = view_size(client, sizes)
        return (aspect, width, *frame_pose(preset, lo, hi, aspect=aspect, free=free_share(width)))

    if preset == "reset":
        _, _, position, look_at = pose(targets[0] if targets else None)
        server.initial_camera.position = tuple(position)
        server.initial_camera.look_at = tuple(look_at)
    framed = []
    for client in targets:
        aspect, width, position, look_at = pose(client)
        with (
            contextlib.suppress(Exception),
            client.atomic(),
        ):  # a tab that closed, or one that has not reported its camera yet
            client.camera.fov = float(CAMERA_FOV)
            client.camera.up_direction = (0.0, 0.0, 1.0)
            client.camera.position = tuple(position)
            client.camera.look_at = tuple(look_at)
            framed.append(FramedView(client.client_id, preset, aspect, width, lo, hi, position, look_at))
    return framed


class ViewPanel:
    """Camera and comparison widgets; the comparison itself is :meth:`Display.compare_with`."""

    def __init__(
        self,
        server: viser.ViserServer,
        state: WorkbenchState,
        player: Player,
        scene: Scene,
        display: Display,
        sizes: ViewportSizes | None = None,
    ) -> None:
        self.server, self.state, self.player, self.scene, self.display = server, state, player, scene, display
        self.sizes = sizes
        self._lock = threading.Lock()
        self._followed: np.ndarray | None = None
        gui = server.gui
        self.camera = gui.add_button_group(
            "Camera", options=CAMERA_PRESETS, hint="front, side or top view of the robot(s); reset: the first view"
        )
        self.follow = gui.add_checkbox(
            "Follow torso", initial_value=False, hint="the camera moves with the robot's torso (keeping its direction)"
        )
        self.compare = gui.add_dropdown(
            "Compare with",
            options=display.compare_choices(),
            initial_value=COMPARE_NONE,
            hint="a second robot beside the shown one, on the same timeline: the captured replay, the "
            "initial fit, or a stored run of this motion (run A vs run B: show run A with Results: Replay run)",
        )
        with gui.add_folder("Playback and drawing", expand_by_default=True):
            self.speed = gui.add_dropdown(
                "Speed", options=tuple(speed_label(s) for s in SPEEDS), initial_value=speed_label(player.speed)
            )
            self.loop = gui.add_checkbox("Loop", initial_value=player.loop, hint="start again at the end")
            self.skeleton = gui.add_checkbox("Show skeleton", initial_value=True)
            self.beside = gui.add_checkbox("Skeleton beside robot", initial_value=False)
            self.ghost = gui.add_checkbox("Show target ghost", initial_value=True)
        self.preset = "reset"  # the last preset chosen: a new comparison is framed from it
        self.framed: dict[int, FramedView] = {}
        """What each tab (by client id) was last sent by a preset, a new comparison or the first start's reset."""
        self.camera.on_click(state.callback("Camera", lambda _ev: self.frame(str(self.camera.value))))
        self.follow.on_update(lambda _ev: self._start_follow())
        self.compare.on_update(self._on_compare)
        self.speed.on_update(lambda _: player.set_speed(float(str(self.speed.value).rstrip("x"))))
        self.loop.on_update(lambda _: setattr(player, "loop", bool(self.loop.value)))
        self.skeleton.on_update(lambda _: scene.set_skeleton_visible(self.skeleton.value))
        self.beside.on_update(lambda _: scene.set_skeleton_beside(self.beside.value))
        self.ghost.on_update(lambda _: scene.set_ghost_visible(self.ghost.value))
        scene.set_ghost_visible(self.ghost.value)
        player.on_frame(self._on_frame)
        state.subscribe("motion", self._refresh_choices)
        state.subscribe("runs", self._refresh_choices)
        state.subscribe("compare", self._on_state_compare)

    # ------------------------------------------------------------------ comparison
    def _on_compare(self, ev: viser.GuiEvent) -> None:
        which = str(self.compare.value)
        if which == (self.state.compare or COMPARE_NONE):
            return  # the state's value written back
        if self.state.guard(ev, "Compare with", lambda: self.display.compare_with(which)):
            self.frame(self.preset)  # every tab sees the second robot: frame it in each
        else:
            self.compare.value = self.state.compare or COMPARE_NONE  # refused: the dropdown says what is shown

    def _on_state_compare(self) -> None:
        which = self.state.compare or COMPARE_NONE
        if which not in self.compare.options:
            self.compare.options = (*self.compare.options, which)
        self.compare.value = which

    def _refresh_choices(self) -> None:
        choices = self.display.compare_choices()
        current = self.state.compare or COMPARE_NONE
        if current not in choices:
            choices = (*choices, current)
        if tuple(self.compare.options) != choices:
            self.compare.options = choices
            self.compare.value = current

    def frame(self, preset: str) -> None:
        """Frame every tab's view from ``preset`` (:func:`frame_view`), and remember it as the last preset."""
        self.preset = preset
        for f in frame_view(self.server, self.scene, preset, sizes=self.sizes):
            self.framed[f.client_id] = f

    # ------------------------------------------------------------------ follow
    def _start_follow(self) -> None:
        self._followed = self.scene.focus()[0] if self.follow.value else None

    def _on_frame(self, _i: int) -> None:
        last = self._followed
        if last is None or not self.follow.value:
            return
        target = self.scene.focus()[0]
        step = target - last
        if float(np.linalg.norm(step)) < FOLLOW_STEP:
            return
        self._followed = target
        for client in list(self.server.get_clients().values()):
            with contextlib.suppress(Exception):  # position moves look_at with it: the view direction is kept
                client.camera.position = np.asarray(client.camera.position) + step


class AboutText:
    """The short text above the panels: what the scene shows and what to try (kept up to date)."""

    def __init__(self, server: viser.ViserServer, state: WorkbenchState, player: Player, scene: Scene) -> None:
        self.state, self.player, self.scene = state, player, scene
        self.note = ""
        self._note_scene: tuple[object, ...] | None = None  # what was shown when the note was set
        self.markdown = server.gui.add_markdown(self.text())
        player.on_track(self.refresh)
        state.subscribe("compare", self.refresh)
        state.subscribe("motion", self.refresh)

    def _scene(self) -> tuple[object, ...]:
        tr, cmp = self.player.track, self.scene.compare_track
        return id(self.state.motion), tr.label if tr is not None else None, cmp.label if cmp is not None else None

    def set_note(self, note: str) -> None:
        """A line about what is going on (the first start's background run), shown under the description
        while the scene shows what it was written about (the motion, the shown replay and the one beside it):
        once another motion, replay or comparison is shown, the note is dropped."""
        self.note = note
        self._note_scene = self._scene()
        self.refresh()

    def text(self) -> str:
        motion, tr, cmp = self.state.motion, self.player.track, self.scene.compare_track
        if motion is None or tr is None:
            return "Choose a motion under **Motion** and press **Load motion**."
        lines = [
            f"**{motion.name}** in MuJoCo physics: *{tr.label}* {tr.fate}"
            + (f"; beside it *{cmp.label}* {cmp.fate}, on the same timeline." if cmp is not None else ".")
        ]
        lines.append(
            "Ghost: the target pose at the robot's place; orange: the human skeleton on the robot "
            "(its bone lengths, the capture's directions), to compare joint by joint."
        )
        if self.note and self._scene() != self._note_scene:
            self.note = ""  # about something no longer shown
        if self.note:
            lines.append(self.note)
        lines.append(
            "*Try*: **Play**, drag **Time** (or Space, ←/→); **View**: camera, **Compare with**; **Optimize**: **Start**."
        )
        return "  \n".join(lines)

    def refresh(self) -> None:
        self.markdown.content = self.text()
