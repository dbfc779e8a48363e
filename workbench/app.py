"""The web app: :func:`build_app` puts the scene, the player and the panels on a viser server.

:func:`build_app` only builds and wires: the panels share a :class:`WorkbenchState` (current motion
and source, run settings, selected run, what is shown, messages) and a :class:`Display`; no panel
imports another or reads its widgets. Motions come from :mod:`mapping`, replays from :mod:`sim`,
runs from :mod:`optim`. All GUI state lives on the server (``server.gui``), so every browser tab
sees the same motion, runs and labels; a tab that closes changes nothing.
"""

from __future__ import annotations

import contextlib
import os
import re
import threading
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import viser

from nao_workbench.mapping.bvh import JointSource
from nao_workbench.optim.store import RunStore
from nao_workbench.sim.model import load_model
from nao_workbench.sim.robots import DEFAULT_ROBOT
from nao_workbench.sim.robots import robot as robot_profile
from nao_workbench.sim.rollout import ReplayEngine
from nao_workbench.workbench.display import Display
from nao_workbench.workbench.first_load import FirstLoad, FirstLoadRun
from nao_workbench.workbench.page_keys import keep_keys_off_the_camera
from nao_workbench.workbench.panels.league import LeaguePanel
from nao_workbench.workbench.panels.motion import MotionPanel
from nao_workbench.workbench.panels.optimize import OptimizePanel
from nao_workbench.workbench.panels.results import ResultsPanel
from nao_workbench.workbench.panels.timeline import TimelinePanel
from nao_workbench.workbench.panels.view import AboutText, ViewPanel
from nao_workbench.workbench.player import Player
from nao_workbench.workbench.scene import CAMERA_FOV, Scene, camera_pose
from nao_workbench.workbench.state import WorkbenchState
from nao_workbench.workbench.upload_guard import guard_uploads
from nao_workbench.workbench.video_view import VideoView
from nao_workbench.workbench.viewport_size import ViewportSizes
from nao_workbench.workbench.workspace import UPLOAD_LIMIT, Workspace, upload_too_large

__all__ = ["App", "build_app", "DEFAULT_HOST", "DEFAULT_PORT", "default_captures_dir", "notification_text"]


DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080


def optimizer_threads() -> int:
    """Physics threads for optimisation runs: all cores but one, which stays free for the page and the GUI."""
    return max(1, (os.cpu_count() or 2) - 1)


def default_captures_dir() -> Path | None:
    """``../shared/mocap`` beside the repository, if it exists."""
    p = Path(__file__).resolve().parents[2] / "shared" / "mocap"
    return p if p.is_dir() else None


@dataclass(eq=False)
class App:
    """Handles of a running workbench (shared by the command line and the tests), built once by :func:`build_app`."""

    server: viser.ViserServer
    store: RunStore
    state: WorkbenchState
    scene: Scene
    player: Player
    workspace: Workspace
    display: Display
    optimizer_engine: ReplayEngine
    messages: viser.GuiMarkdownHandle
    timeline: TimelinePanel
    motion: MotionPanel
    optimize: OptimizePanel
    results: ResultsPanel
    league: LeaguePanel
    video: VideoView
    view: ViewPanel
    about: AboutText
    _closed: threading.Event = field(default_factory=threading.Event)
    first_load: FirstLoad | None = None

    @property
    def last_message(self) -> str:
        return self.state.message.text

    @property
    def last_error(self) -> str:
        return self.state.last_error

    def run_guarded(self, event: viser.GuiEvent | None, what: str, fn: Callable[[], object]) -> bool:
        """:meth:`WorkbenchState.guard`: bad input or a bug becomes a message in the page, never a crash."""
        return self.state.guard(event, what, fn)

    def start_store_watch(self, period: float = 2.0) -> None:
        """Tell the panels when the store changes behind the app (another process, another app)."""

        def watch() -> None:
            last = None
            while not self._closed.wait(period):
                try:
                    sig = tuple((r.id, r.status, r.label, r.note, r.evaluations) for r in self.store.list_runs())
                except Exception:
                    continue
                if last is not None and sig != last:
                    self.state.runs_changed()
                last = sig

        threading.Thread(target=watch, name="store-watch", daemon=True).start()

    def close(self, *, stop_run: bool = True) -> None:
        """Stop the player (and any run, waiting for it) so the server can be stopped."""
        self._closed.set()
        self.video.close()
        self.player.close()
        if stop_run and self.optimize.active is not None:
            self.optimize.active.run.stop()
            self.optimize.wait(30)


NOTIFICATION_CHARS = 240
"""Longest notification body; a longer message is cut there (the message line above the panels has it all)."""


def notification_text(markdown: str, limit: int = NOTIFICATION_CHARS) -> str:
    """A message for a notification pop-up, which shows text as it is: the markdown marks (bold, italics,
    code) taken out, and cut at ``limit`` characters so the pop-up fits the window."""
    text = re.sub(r"\*\*(.+?)\*\*", r"\1", markdown)
    text = re.sub(r"`([^`]*)`", r"\1", text)
    text = re.sub(r"(?<![\w*])\*(\S(?:.*?\S)?)\*(?![\w*])", r"\1", text)
    text = " ".join(text.split())
    if len(text) > limit:
        text = text[: limit - 1].rstrip() + "… (the whole message is above the panels)"
    return text


STICKY_NOTIFICATIONS = 2
"""Warnings a tab keeps on screen (they stay until closed): a newer one removes the oldest beyond this, so a stack of
them never runs out of the window (each is up to ~190 px high; the message line above the panels has the latest)."""


def _show_messages(
    state: WorkbenchState, messages: viser.GuiMarkdownHandle, sticky: dict[int, list[Any]] | None = None
) -> None:
    """The message line every tab sees, and a notification in the tab that acted (``sticky``: each tab's warnings
    on screen, oldest first, at most :data:`STICKY_NOTIFICATIONS`)."""
    m = state.message
    if not m.text:  # cleared (an error or warning that no longer applies)
        messages.content = ""
        return
    title, color, seconds = (
        ("Error", "red", 8.0) if m.error else ("Warning", "yellow", None) if m.warning else ("Info", "blue", 8.0)
    )
    messages.content = {"Error": "**⚠ Error:** ", "Warning": "**⚠ Warning:** "}.get(title, "ℹ ") + m.text
    if m.client is not None:
        with contextlib.suppress(Exception):  # the tab may have closed; a warning stays until closed
            note = m.client.add_notification(title, notification_text(m.text), auto_close_seconds=seconds, color=color)
            if seconds is None and sticky is not None:
                shown = sticky.setdefault(m.client.client_id, [])
                shown.append(note)
                while len(shown) > STICKY_NOTIFICATIONS:
                    with contextlib.suppress(Exception):  # closed by the user already
                        shown.pop(0).remove()


def build_app(
    server: viser.ViserServer,
    *,
    store: RunStore | str | Path,
    captures_dir: str | Path | None = None,
    initial_sources: Sequence[str] = (),
    upload_limit: int = UPLOAD_LIMIT,
    load_initial: bool = True,
    shadows: bool = True,
    first_load: FirstLoadRun | None = None,
    robot: str = DEFAULT_ROBOT,
    joint_map: Mapping[str, JointSource] | None = None,
) -> App:
    """Build the workbench on ``server``: scene, player, panels; load the first source (a demo by default).

    Args:
        store: the run store (or its folder).
        captures_dir: folder whose capture files the page offers (None: none).
        initial_sources: capture files offered first; the first is loaded (default: the first demo).
        upload_limit: largest upload, bytes.
        load_initial: load the first source now.
        shadows: let the default lights cast shadows (off: cheaper frames on software WebGL).
        first_load: on the first loaded demo, show a stabilised version beside its captured replay: the best
            stored successful run, else one optimised now in the background with these settings
            (:mod:`workbench.first_load`; ``nao-workbench serve`` does; None: off, as in the tests).
        robot: the robot profile shown first (the Robot setting of the Optimize tab changes it).
        joint_map: joint map for the BVH files of ``initial_sources`` (:func:`mapping.rigs.read_joint_map`).
    """
    robot = robot_profile(robot).name
    store = store if isinstance(store, RunStore) else RunStore(store)
    captures = Path(captures_dir) if captures_dir is not None else None
    gui = server.gui
    gui.configure_theme(control_width="large", show_share_button=False, dark_mode=False, brand_color=(28, 126, 214))
    keep_keys_off_the_camera(server)  # the timeline's arrows and the label keys must not move the camera too
    position, look_at = camera_pose("reset", (0.0, 0.0, 0.28))  # the standing robot fills ~60 % of the view height
    server.initial_camera.fov = float(CAMERA_FOV)
    server.initial_camera.position = tuple(position)
    server.initial_camera.look_at = tuple(look_at)
    if not shadows:  # cheaper frames for software-WebGL browsers (headless tests)
        server.scene.configure_default_lights(True, cast_shadow=False)
    state = WorkbenchState()
    scene = Scene(server, load_model(robot=robot))
    player = Player(scene)
    workspace = Workspace(engine=ReplayEngine(robot=robot))
    display = Display(state, workspace, player, store)
    engine = ReplayEngine(nthread=optimizer_threads(), robot=robot)
    messages = gui.add_markdown(
        "Nao Motion Workbench — choose a motion under **Motion**, press **Load motion**, then **Play**."
    )
    sticky: dict[int, list[Any]] = {}
    state.subscribe("message", lambda: _show_messages(state, messages, sticky))

    @server.on_client_disconnect
    def _forget_sticky(client: viser.ClientHandle) -> None:
        sticky.pop(client.client_id, None)

    about = AboutText(server, state, player, scene)
    timeline = TimelinePanel(server, state, player, display)
    video = VideoView(server, state, player)
    tabs = gui.add_tab_group()
    with tabs.add_tab("Motion", viser.Icon.WALK):
        motion = MotionPanel(
            server,
            state,
            display,
            captures_dir=captures,
            initial_sources=list(initial_sources),
            uploads_dir=store.root / "uploads",
            upload_limit=upload_limit,
            joint_map=joint_map,
        )
    with tabs.add_tab("Optimize", viser.Icon.CHART_LINE):
        optimize = OptimizePanel(server, state, store, engine, display)
    with tabs.add_tab("Results", viser.Icon.TABLE):
        results = ResultsPanel(server, state, store, display)
        league = LeaguePanel(server, state, store, display)
    viewport = ViewportSizes(server)  # top level, below the tabs: hidden by its page script, always in the page
    with tabs.add_tab("View", viser.Icon.CAMERA):
        view = ViewPanel(server, state, player, scene, display, viewport)
    display.reframe = lambda: view.frame(view.preset)  # after the scene changes robot (a league run and back)
    app = App(
        server=server,
        store=store,
        state=state,
        scene=scene,
        player=player,
        workspace=workspace,
        display=display,
        optimizer_engine=engine,
        messages=messages,
        timeline=timeline,
        motion=motion,
        optimize=optimize,
        results=results,
        league=league,
        video=video,
        view=view,
        about=about,
    )
    optimize.widgets["robot"].value = robot
    state.set_settings(optimize.settings())

    # the Robot setting picks what the scene draws and what the motion is mapped to and replayed on
    def on_settings() -> None:
        state.guard(None, "Robot", lambda: display.set_robot(state.settings.value("robot")))

    state.subscribe("settings", on_settings)
    results.refresh_quietly()
    app.start_store_watch()
    guard_uploads(
        server,
        upload_limit,
        lambda client, name, size: state.post(upload_too_large(name, size, upload_limit), error=True, client=client),
    )
    if load_initial:
        state.guard(None, "Load motion", motion.load_selected)
        if first_load is not None and state.motion is not None:

            def start_first_load() -> None:
                app.first_load = FirstLoad(
                    state, display, optimize, about, first_load, reframe=lambda: view.frame(view.preset)
                )

            state.guard(None, "First start", start_first_load)
    return app
