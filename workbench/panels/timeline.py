"""Timeline panel: which replay is shown, one Play/Pause button (its label says what a click does) and keys
to step, a time slider in seconds with the replay's phases and first fall marked, under it the capture's
lifted feet, flight and lean (what the success test judges), and the per-frame errors under a cursor (in a
folder, closed at first).

The panel stands above the tabs, so it is kept short: at 1600 x 1000 the tab bar must show on the first
load without scrolling. Speed, loop and what the scene draws (skeleton, ghost) are the View tab's
(:class:`workbench.panels.view.ViewPanel`); the error plot opens on a click."""

from __future__ import annotations

import math
import time

import numpy as np
import viser

from nao_workbench.sim.motion import Motion
from nao_workbench.workbench.capture_phases import CapturePhases, capture_phases, strip_html
from nao_workbench.workbench.display import Display
from nao_workbench.workbench.player import Player
from nao_workbench.workbench.scene import Track
from nao_workbench.workbench.state import SHOW_NAMES, WorkbenchState
from nao_workbench.workbench.viser_private import set_slider_marks

__all__ = [
    "TimelinePanel",
    "SHOW_OPTIONS",
    "KEYS",
    "PLAY_LABEL",
    "PAUSE_LABEL",
    "PLOT_FOLDER",
    "Phases",
    "plot_data",
    "plot_top",
]

SHOW_OPTIONS = SHOW_NAMES
"""What the player shows: the captured motion replayed, the least-squares model, an optimised result."""

KEYS = "**Space** play / pause · **←/→** one frame · **Shift+←/→** ten frames"
"""The timeline's keys (viser command-palette hotkeys; ignored while a text field has the focus)."""

PLAY_LABEL = "Play"
"""The Play/Pause button's label while paused (a click plays)."""
PAUSE_LABEL = "Pause"
"""The Play/Pause button's label while playing (a click pauses)."""
PLOT_FOLDER = "Per-frame error"
"""The folder of the per-frame error plot (closed on the first load)."""

BIG_STEP = 10
"""Frames moved by Shift+arrow."""

PLOT_PERIOD_S = 0.15
"""Least time between two redraws of the error plot's cursor while playing, s (a paused cursor redraws at once)."""


class Phases:
    """Where a track's phases lie on its time axis (s from the first motion frame).

    Attributes:
        settle: s of settling before time 0 (not recorded: the track starts at the first motion frame).
        period: s between frames.
        motion_end: time of the first hold frame, s (the end of the track if it has no hold).
        end: time of the last frame, s.
        fall: time of the first fall frame, s (None: no fall; 0 for a fall during the settle).
        fell_in_settle: the robot fell before the motion started.
    """

    def __init__(self, track: Track, motion_frames: int, settle: float) -> None:
        self.settle = float(settle)
        self.period = 1.0 / track.fps
        self.motion_end = min(motion_frames, track.num_frames - 1) / track.fps
        self.end = track.duration
        ft = float(track.fall_time)
        self.fell_in_settle = track.fallen and math.isfinite(ft) and ft < 0
        self.fall = None if not track.fallen or not math.isfinite(ft) else max(ft, 0.0)

    def marks(self) -> tuple[tuple[float, str], ...]:
        """Slider marks: start, hold, fall (the end is the slider's end; its time is in :meth:`describe`)."""
        out: list[tuple[float, str]] = [(0.0, "0 s")]
        if self.motion_end < self.end:
            out.append((self.motion_end, "hold"))
        if self.fall is not None:
            out.append((self.fall, "fall"))
        return tuple(out)

    def describe(self) -> str:
        """One line: settle, motion and hold spans and the fall."""
        parts = [f"settle {self.settle:.2f} s before 0 (not shown)"]
        if self.motion_end < self.end:
            parts += [f"motion 0–{self.motion_end - self.period:.2f} s", f"hold {self.motion_end:.2f}–{self.end:.2f} s"]
        else:
            parts.append(f"motion 0–{self.end:.2f} s")
        parts.append(f"end {self.end:.2f} s")
        if self.fell_in_settle:
            parts.append("**fell during the settle**, before the motion starts")
        elif self.fall is not None:
            parts.append(f"**first fall frame at {self.fall:.2f} s**")
        else:
            parts.append("no fall")
        return " · ".join(parts)


def plot_top(track: Track) -> float:
    """Top of the error plot's y axis, rad^2 (fixed per track: the marker lines' NaN must not drive uPlot's autoscale)."""
    return float(max(np.nanmax(track.torso_error), np.nanmax(track.joint_error), 1e-6)) * 1.05


def plot_data(track: Track, phases: Phases, cursor: float) -> tuple[np.ndarray, ...]:
    """The error plot's arrays: time, torso and joint error, and one vertical line each for the cursor,
    the start of the hold and the first fall (two points at the marker's time, NaN elsewhere; the
    error curves are interpolated at the inserted times so they stay continuous)."""
    t = np.arange(track.num_frames) / track.fps
    top = plot_top(track)
    markers = [
        cursor,
        phases.motion_end if phases.motion_end < phases.end else math.nan,
        phases.fall if phases.fall is not None else math.nan,
    ]
    extra = np.repeat(np.nan_to_num(markers, nan=-1.0), 2)  # a missing marker sits off the axis, at -1 s
    x = np.concatenate([t, extra])
    order = np.argsort(x, kind="stable")
    series = [np.interp(x, t, track.torso_error), np.interp(x, t, track.joint_error)]
    for k, m in enumerate(markers):
        line = np.full(x.shape, np.nan)
        if not math.isnan(m):
            line[len(t) + 2 * k : len(t) + 2 * k + 2] = (0.0, top)
        series.append(line)
    keep = x[order] >= 0
    return tuple(a[order][keep] for a in (x, *series))


class TimelinePanel:
    """Writes the player's cursor and track into its widgets; a widget holding what the player already
    shows is no request (that is how the panel's own write-backs end, without guards)."""

    def __init__(self, server: viser.ViserServer, state: WorkbenchState, player: Player, display: Display) -> None:
        self.state, self.player, self.display = state, player, display
        self._server = server
        self.settle = float(display.workspace.engine.config.settle_time)
        self.phases: Phases | None = None
        self._capture: tuple[Motion, CapturePhases] | None = None  # the current motion's, computed once
        self._plot_at = 0.0
        gui = server.gui
        with gui.add_folder("Timeline", expand_by_default=True):
            self.show = gui.add_dropdown(
                "Show",
                options=self.show_options(),
                initial_value=state.shown,
                hint="captured: the mapped angles replayed in physics; initial fit: the "
                "least-squares basis model; result: the selected optimised run; league run: the Booster run "
                "picked under Results, League runs",
            )
            self.play_pause = gui.add_button(
                PLAY_LABEL, icon=viser.Icon.PLAYER_PLAY, color="green", hint="play or pause the replay (Space)"
            )
            self.time = gui.add_slider(
                "Time (s)",
                min=0.0,
                max=1.0,
                step=0.02,
                initial_value=0.0,
                hint="s from the first motion frame; the marks show where the hold starts and the first fall, "
                "the strip below what the capture does then (feet lifted, flight, lean)",
            )
            self.capture = gui.add_html("")
            self.phase_info = gui.add_markdown("")
            self.status = gui.add_markdown("*no motion loaded*")
            with gui.add_folder(PLOT_FOLDER, expand_by_default=False):  # closed: the tabs stay above the fold
                self.plot = gui.add_uplot(
                    data=(np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2)),
                    series=(
                        {"label": "time (s)"},
                        {"label": "torso err", "stroke": "#d9480f", "width": 2},
                        {"label": "joint err", "stroke": "#1c7ed6", "width": 2},
                        {"label": "now", "stroke": "#212529", "width": 1.5},
                        {"label": "hold", "stroke": "#868e96", "width": 1, "dash": (4.0, 4.0)},
                        {"label": "fall", "stroke": "#e03131", "width": 2},
                    ),
                    scales={"x": {"time": False}},
                    axes=({"label": "time (s)"}, {"label": "error (rad²)", "size": 60}),
                    title="torso and joint error per frame",
                    height=190,
                    padding=(14, 28, 0, 0),
                )
        self.keys = (
            gui.add_command("Play / pause", hotkey="space", description="the timeline's play and pause"),
            gui.add_command("Previous frame", hotkey="arrowleft", description="pause and step one frame back"),
            gui.add_command("Next frame", hotkey="arrowright", description="pause and step one frame on"),
            gui.add_command("Back ten frames", hotkey="arrowleft", modifier="shift"),
            gui.add_command("On ten frames", hotkey="arrowright", modifier="shift"),
        )
        for cmd, fn in zip(
            self.keys,
            (
                player.toggle,
                lambda: player.step(-1),
                lambda: player.step(1),
                lambda: player.step(-BIG_STEP),
                lambda: player.step(BIG_STEP),
            ),
        ):
            cmd.on_trigger(lambda _ev, fn=fn: fn())
        self.play_pause.on_click(lambda _: player.toggle())
        self.time.on_update(self._on_scrub)
        self.show.on_update(lambda ev: self._on_show(ev, display))
        player.on_frame(self._on_frame)
        player.on_track(self._on_track)
        player.on_playing(self._on_playing)
        state.subscribe("shown", self._on_shown)
        self._on_playing(player.playing)

    # ------------------------------------------------------------------ widgets -> player
    def _frame_of(self, t: float) -> int:
        tr = self.player.track
        return int(round(float(t) * (tr.fps if tr is not None else 50.0)))

    def _on_scrub(self, _ev: viser.GuiEvent) -> None:
        f = self._frame_of(self.time.value)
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
    def _on_playing(self, playing: bool) -> None:
        """The Play/Pause button says what a click does: Pause while playing, Play while paused."""
        with self._server.atomic():  # label, icon and colour in one update: never "Pause" with the play icon
            self.play_pause.label = PAUSE_LABEL if playing else PLAY_LABEL
            self.play_pause.icon = viser.Icon.PLAYER_PAUSE if playing else viser.Icon.PLAYER_PLAY
            self.play_pause.color = None if playing else "green"
        self._draw_plot()

    def _on_frame(self, i: int) -> None:
        tr = self.player.track
        if tr is not None:
            self.time.value = round(i / tr.fps, 4)
        now = time.monotonic()
        if not self.player.playing or now - self._plot_at >= PLOT_PERIOD_S:
            self._draw_plot()

    def _draw_plot(self) -> None:
        tr, ph = self.player.track, self.phases
        if tr is None or ph is None or tr.num_frames < 2:
            return
        self._plot_at = time.monotonic()
        self.plot.data = plot_data(tr, ph, self.player.frame_index / tr.fps)

    def show_options(self) -> tuple[str, ...]:
        """What Show offers: the captured replay and the initial fit, and "result" once there is one to show
        (a run replayed or a best so far shown, on this motion)."""
        has = self.display.result_track is not None or self.state.shown == "result"
        league = self.display.league_track is not None or self.state.shown == "league run"
        return tuple(o for o in SHOW_OPTIONS if (o != "result" or has) and (o != "league run" or league))

    def _on_shown(self) -> None:
        self._update_show_options()
        self.show.value = self.state.shown

    def capture_phases(self) -> CapturePhases | None:
        """The current motion's contact schedule and lean (:func:`workbench.capture_phases.capture_phases`),
        computed once per motion; None without a motion."""
        m = self.state.motion
        if m is None:
            return None
        if self._capture is None or self._capture[0] is not m:
            self._capture = (m, capture_phases(m))
        return self._capture[1]

    def _update_show_options(self) -> None:
        options = self.show_options()
        if tuple(self.show.options) != options:
            self.show.options = options
            self.show.value = self.state.shown

    def _on_track(self) -> None:
        self._update_show_options()
        tr = self.player.track
        if tr is None:
            self.status.content = "*no motion loaded*"
            self.phase_info.content = ""
            self.capture.content = ""
            self.phases = None
            return
        m = self.state.motion
        motion_frames = m.num_frames if m is not None and m.num_frames <= tr.num_frames else tr.num_frames
        own = tr.motion_frames is not None  # a league run's track: its own motion and settle, not the Nao's
        if own:
            motion_frames = min(int(tr.motion_frames or 0), tr.num_frames)
        ph = self.phases = Phases(tr, motion_frames, tr.settle_time if own else self.settle)
        self.time.step = 1.0 / tr.fps
        self.time.max = max(ph.end, 1.0 / tr.fps)
        set_slider_marks(self.time, ph.marks())  # viser sets marks only at creation
        cp = None if own else self.capture_phases()
        self.capture.content = (
            ""
            if cp is None
            else strip_html(cp, self.time.max, hold=ph.motion_end if ph.motion_end < ph.end else None, fall=ph.fall)
        )
        self.phase_info.content = f"{ph.describe()}  \n{KEYS}"
        self.plot.scales = {"x": {"time": False}, "y": {"range": (0.0, plot_top(tr))}}
        self.status.content = (
            f"**{tr.label}** — {tr.duration:.2f} s ({tr.num_frames} frames at {tr.fps:g} Hz, motion + hold); robot {tr.fate}; "
            f"mean torso err {tr.torso_error.mean():.4f}, joint err {tr.joint_error.mean():.4f} rad²"
        )
        self._draw_plot()
