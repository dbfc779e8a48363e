"""Timeline panel: play/pause, scrub, speed, loop, which replay is shown, view toggles, per-frame errors."""

from __future__ import annotations

import numpy as np
import viser

from nao_workbench.workbench.display import Display
from nao_workbench.workbench.player import SPEEDS, Player
from nao_workbench.workbench.scene import Scene
from nao_workbench.workbench.state import SHOW_NAMES, WorkbenchState

__all__ = ["TimelinePanel", "SHOW_OPTIONS"]

SHOW_OPTIONS = SHOW_NAMES
"""What the player shows: the captured motion replayed, the least-squares model, an optimised result."""


def _speed_label(s: float) -> str:
    return f"{s:g}x"


class TimelinePanel:
    """Writes the player's cursor and track into its widgets; a widget holding what the player already
    shows is no request (that is how the panel's own write-backs end, without guards)."""

    def __init__(self, server: viser.ViserServer, state: WorkbenchState, player: Player, scene: Scene,
                 display: Display) -> None:
        self.state, self.player = state, player
        gui = server.gui
        with gui.add_folder("Timeline", expand_by_default=True):
            self.show = gui.add_dropdown("Show", options=SHOW_OPTIONS, initial_value=state.shown,
                                         hint="captured: the mapped angles replayed in physics; initial fit: the "
                                              "least-squares basis model; result: the selected optimised run")
            self.play = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY, color="green")
            self.pause = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE)
            self.frame = gui.add_slider("Frame", min=0, max=1, step=1, initial_value=0)
            self.speed = gui.add_dropdown("Speed", options=tuple(_speed_label(s) for s in SPEEDS), initial_value="1x")
            self.loop = gui.add_checkbox("Loop", initial_value=True)
            self.skeleton = gui.add_checkbox("Show skeleton", initial_value=True)
            self.beside = gui.add_checkbox("Skeleton beside robot", initial_value=False)
            self.ghost = gui.add_checkbox("Show target ghost", initial_value=True)
            self.status = gui.add_markdown("*no motion loaded*")
            self.plot = gui.add_uplot(
                data=(np.zeros(2), np.zeros(2), np.zeros(2)),
                series=({"label": "time (s)"}, {"label": "torso err", "stroke": "#d9480f", "width": 2},
                        {"label": "joint err", "stroke": "#1c7ed6", "width": 2}),
                scales={"x": {"time": False}}, title="Per-frame error (rad²)", height=170,
            )
        self.play.on_click(lambda _: player.play())
        self.pause.on_click(lambda _: player.pause())
        self.frame.on_update(self._on_scrub)
        self.speed.on_update(lambda _: player.set_speed(float(self.speed.value.rstrip("x"))))
        self.loop.on_update(lambda _: setattr(player, "loop", bool(self.loop.value)))
        self.skeleton.on_update(lambda _: scene.set_skeleton_visible(self.skeleton.value))
        self.beside.on_update(lambda _: scene.set_skeleton_beside(self.beside.value))
        self.ghost.on_update(lambda _: scene.set_ghost_visible(self.ghost.value))
        self.show.on_update(lambda ev: self._on_show(ev, display))
        scene.set_ghost_visible(self.ghost.value)
        player.on_frame(self._on_frame)
        player.on_track(self._on_track)
        state.subscribe("shown", self._on_shown)

    # ------------------------------------------------------------------ widgets -> player
    def _on_scrub(self, _ev: viser.GuiEvent) -> None:
        f = int(self.frame.value)
        if f == self.player.frame_index:
            return  # the player's own cursor written back, or nothing to do
        self.player.pause()
        self.player.seek(f)

    def _on_show(self, ev: viser.GuiEvent, display: Display) -> None:
        which = str(self.show.value)
        if which == self.state.shown:
            return
        if not self.state.guard(ev, "Show", lambda: display.show(which)):
            self.show.value = self.state.shown  # refused: the dropdown says what is shown

    # ------------------------------------------------------------------ player / state -> widgets
    def _on_frame(self, i: int) -> None:
        self.frame.value = int(i)

    def _on_shown(self) -> None:
        self.show.value = self.state.shown

    def _on_track(self) -> None:
        tr = self.player.track
        if tr is None:
            self.status.content = "*no motion loaded*"
            return
        self.frame.max = max(tr.num_frames - 1, 1)
        self.status.content = (
            f"**{tr.label}** — {tr.num_frames} frames ({tr.duration:.2f} s at {tr.fps:g} Hz, motion + hold); robot {tr.fate}; "
            f"mean torso err {tr.torso_error.mean():.4f}, joint err {tr.joint_error.mean():.4f} rad²"
        )
        t = np.arange(tr.num_frames) / tr.fps
        self.plot.data = (t, tr.torso_error, tr.joint_error)
