"""The web app: :func:`build_app` puts the scene, the player and the panels on a viser server.

The app holds handles, layout and callbacks only; motions come from :mod:`mapping`, replays from
:mod:`sim`, runs from :mod:`optim`. All GUI state lives on the server (``server.gui``), so every
browser tab sees the same motion, runs and labels; a tab that closes changes nothing.
"""

from __future__ import annotations

import logging
import os
import threading
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import viser

from nao_workbench.optim.store import RunStore
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.joints import LEG_JOINTS
from nao_workbench.sim.motion import Motion
from nao_workbench.sim.rollout import ReplayEngine
from nao_workbench.workbench.panels.motion import MotionPanel
from nao_workbench.workbench.panels.optimise import OptimisePanel
from nao_workbench.workbench.panels.results import ResultsPanel
from nao_workbench.workbench.panels.timeline import TimelinePanel
from nao_workbench.workbench.player import Player
from nao_workbench.workbench.scene import Scene, Track
from nao_workbench.mapping.source import SourceSpec
from nao_workbench.workbench.workspace import UPLOAD_LIMIT, Workspace

__all__ = ["App", "build_app", "DEFAULT_HOST", "DEFAULT_PORT", "default_captures_dir"]

log = logging.getLogger("nao-workbench")

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080


def optimiser_threads() -> int:
    """Physics threads for optimisation runs: all cores but one, which stays free for the page and the GUI."""
    return max(1, (os.cpu_count() or 2) - 1)


def default_captures_dir() -> Path | None:
    """``../shared/mocap`` beside the repository, if it exists."""
    p = Path(__file__).resolve().parents[2] / "shared" / "mocap"
    return p if p.is_dir() else None


@dataclass(eq=False)
class App:
    """Handles of a running workbench (shared by the command line and the tests)."""

    server: viser.ViserServer
    store: RunStore
    scene: Scene
    player: Player
    workspace: Workspace
    optimiser_engine: ReplayEngine
    messages: viser.GuiMarkdownHandle
    timeline: TimelinePanel = field(init=False)
    motion: MotionPanel = field(init=False)
    optimise: OptimisePanel = field(init=False)
    results: ResultsPanel = field(init=False)
    result_track: Track | None = None
    last_message: str = ""
    last_error: str = ""

    # ------------------------------------------------------------------ messages
    def message(self, text: str, *, error: bool = False, event: viser.GuiEvent | None = None) -> None:
        """Show ``text`` in the page (the message line every tab sees, and a notification in the acting tab)."""
        self.last_message = text
        if error:
            self.last_error = text
        self.messages.content = ("**⚠ Error:** " if error else "ℹ ") + text
        client = getattr(event, "client", None)
        if client is not None:
            try:
                client.add_notification("Error" if error else "Info", text, auto_close_seconds=8.0,
                                        color="red" if error else "blue")
            except Exception:  # the tab may have closed
                pass

    def run_guarded(self, event: viser.GuiEvent | None, what: str, fn: Callable[[], object]) -> bool:
        """Run a callback body; bad input (WorkbenchError) or a bug becomes a message, never a crash."""
        try:
            fn()
            return True
        except WorkbenchError as e:
            self.message(f"{what}: {e}", error=True, event=event)
        except Exception as e:  # keep serving whatever happens
            log.error("%s failed:\n%s", what, traceback.format_exc())
            self.message(f"{what} failed: {type(e).__name__}: {e}", error=True, event=event)
        return False

    # ------------------------------------------------------------------ motions and tracks
    def load_motion(self, spec: SourceSpec) -> Motion:
        motion = self.workspace.load(spec)
        self.workspace.set_motion(motion, spec)
        self.result_track = None
        self._display(self.workspace.track("captured"), "captured", keep_time=False)
        self.messages.content = f"ℹ loaded **{motion.name}** ({motion.num_frames} frames)"
        return motion

    def _display(self, track: Track, show: str, *, keep_time: bool = True) -> None:
        self.player.set_track(track, keep_time=keep_time)
        self.timeline.set_show(show)
        self.timeline.track_changed()

    def show(self, which: str) -> None:
        """Display the ``"captured"``, ``"initial fit"`` or ``"result"`` track of the current motion."""
        if which == "captured":
            self._display(self.workspace.track("captured"), which)
        elif which == "initial fit":
            basis, n = self.optimise.basis_settings()
            self._display(self.workspace.track("initial", basis=basis, num_params=n, joints=self.optimise.joints()), which)
        elif which == "result":
            if self.result_track is None:
                self.timeline.set_show(self._show_name())
                raise WorkbenchError("no result to show yet: select a run under Results and press Replay run, "
                                     "or Replay best so far during a run")
            self._display(self.result_track, which)
        else:
            raise WorkbenchError(f"unknown view {which!r}")

    def _show_name(self) -> str:
        tr = self.player.track
        if tr is None or tr.label == "captured":
            return "captured"
        return "initial fit" if tr.label.startswith("initial") else "result"

    def show_result_motion(self, source: Motion, angles: np.ndarray, label: str, *,
                           joints: Sequence[str] = LEG_JOINTS) -> None:
        """Replay ``angles`` against ``source`` (made the current motion if it is not) and display it."""
        cur = self.workspace.motion
        if cur is None or cur.num_frames != source.num_frames or not np.array_equal(cur.angles, source.angles):
            self.workspace.set_motion(source)
            self.motion.describe()
        track = self.workspace.replay_track(label, angles, joints=tuple(joints))
        self.result_track = track
        self._display(track, "result")

    def refresh_results(self, select: str | None = None) -> None:
        try:
            self.results.refresh(select=select)
        except Exception:
            log.error("results refresh failed:\n%s", traceback.format_exc())

    def start_store_watch(self, period: float = 2.0) -> None:
        """Refresh the results when the store changes behind the app (another process, another app)."""
        self._closed = threading.Event()

        def watch() -> None:
            last = None
            while not self._closed.wait(period):
                try:
                    sig = tuple((r.id, r.status, r.label, r.note, r.evaluations) for r in self.store.list_runs())
                except Exception:
                    continue
                if last is not None and sig != last:
                    self.refresh_results()
                last = sig

        threading.Thread(target=watch, name="store-watch", daemon=True).start()

    # ------------------------------------------------------------------ lifetime
    def close(self, *, stop_run: bool = True) -> None:
        """Stop the player (and any run, waiting for it) so the server can be stopped."""
        closed = getattr(self, "_closed", None)
        if closed is not None:
            closed.set()
        self.player.close()
        if stop_run and self.optimise.active is not None:
            self.optimise.active.run.stop()
            self.optimise.wait(30)


def build_app(
    server: viser.ViserServer,
    *,
    store: RunStore | str | Path,
    captures_dir: str | Path | None = None,
    initial_sources: Sequence[str] = (),
    upload_limit: int = UPLOAD_LIMIT,
    load_initial: bool = True,
    shadows: bool = True,
) -> App:
    """Build the workbench on ``server``: scene, player, panels; load the first source (a demo by default).

    Args:
        store: the run store (or its folder).
        captures_dir: folder whose capture files the page offers (None: none).
        initial_sources: capture files offered first; the first is loaded (default: the first demo).
        upload_limit: largest upload, bytes.
        load_initial: load the first source now.
        shadows: let the default lights cast shadows (off: cheaper frames on software WebGL).
    """
    store = store if isinstance(store, RunStore) else RunStore(store)
    captures = Path(captures_dir) if captures_dir is not None else None
    gui = server.gui
    gui.configure_theme(control_width="large", show_share_button=False, dark_mode=False,
                        brand_color=(28, 126, 214))
    server.initial_camera.position = (1.0, -0.85, 0.62)
    server.initial_camera.look_at = (0.0, 0.12, 0.26)
    if not shadows:  # cheaper frames for software-WebGL browsers (headless tests)
        server.scene.configure_default_lights(True, cast_shadow=False)
    scene = Scene(server)
    player = Player(scene)
    messages = gui.add_markdown("Nao Motion Workbench — choose a motion under **Motion**, press **Load motion**, then **Play**.")
    app = App(server=server, store=store, scene=scene, player=player, workspace=Workspace(),
              optimiser_engine=ReplayEngine(nthread=optimiser_threads()), messages=messages)
    app.timeline = TimelinePanel(server, app)
    tabs = gui.add_tab_group()
    with tabs.add_tab("Motion", viser.Icon.WALK):
        app.motion = MotionPanel(server, app, captures_dir=captures, initial_sources=list(initial_sources),
                                 uploads_dir=store.root / "uploads", upload_limit=upload_limit)
    with tabs.add_tab("Optimise", viser.Icon.CHART_LINE):
        app.optimise = OptimisePanel(server, app)
    with tabs.add_tab("Results", viser.Icon.TABLE):
        app.results = ResultsPanel(server, app)
    app.refresh_results()
    app.start_store_watch()
    if load_initial:
        app.run_guarded(None, "Load motion", app.motion.load_selected)
    return app
