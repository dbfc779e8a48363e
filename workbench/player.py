"""`Player`: owns the displayed track and the one time cursor (robot and skeleton), and plays it."""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable

from nao_workbench.workbench.scene import Scene, Track

__all__ = ["Player", "SPEEDS"]

SPEEDS: tuple[float, ...] = (0.25, 0.5, 1.0, 1.5, 2.0)
"""Playback speeds offered."""


class Player:
    """Time cursor over the current :class:`Track`; a daemon thread advances it while playing.

    ``on_frame(i)`` listeners are called (from whichever thread moved the cursor) after each
    displayed frame; they must be cheap. ``on_track()`` listeners after the track changed.
    """

    def __init__(self, scene: Scene, *, tick_hz: float = 30.0) -> None:
        self.scene = scene
        self._lock = threading.RLock()
        self._track: Track | None = None
        self._time = 0.0
        self._frame = 0
        self.speed = 1.0
        self.loop = True
        self._playing = False
        self._listeners: list[Callable[[int], None]] = []
        self._track_listeners: list[Callable[[], None]] = []
        self._playing_listeners: list[Callable[[bool], None]] = []
        self._tick = 1.0 / tick_hz
        self._stop = threading.Event()
        self._wake = threading.Event()
        self._thread = threading.Thread(target=self._run, name="player", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ state
    @property
    def track(self) -> Track | None:
        return self._track

    @property
    def frame_index(self) -> int:
        return self._frame

    @property
    def playing(self) -> bool:
        return self._playing

    @property
    def num_frames(self) -> int:
        return self._track.num_frames if self._track is not None else 0

    def on_frame(self, fn: Callable[[int], None]) -> None:
        self._listeners.append(fn)

    def on_track(self, fn: Callable[[], None]) -> None:
        self._track_listeners.append(fn)

    def on_playing(self, fn: Callable[[bool], None]) -> None:
        """``fn(playing)`` after playback starts or stops (a pause, the end of a clip without loop)."""
        self._playing_listeners.append(fn)

    def _set_playing(self, playing: bool) -> None:
        changed = playing != self._playing
        self._playing = playing
        if changed:
            for fn in list(self._playing_listeners):
                with contextlib.suppress(Exception):
                    fn(playing)

    @property
    def time(self) -> float:
        """The cursor's time, s from the first frame of the track."""
        tr = self._track
        return self._frame / tr.fps if tr is not None else 0.0

    def set_track(self, track: Track | None, *, keep_time: bool = True) -> None:
        """Display ``track``; the cursor keeps its time (clipped) unless ``keep_time`` is False."""
        with self._lock:
            self._track = track
            if not keep_time:
                self._time = 0.0
            self.scene.set_track(track)
            if track is not None:
                self._time = min(self._time, track.duration)
                self._show(int(round(self._time * track.fps)))
        for fn in list(self._track_listeners):
            fn()

    def set_speed(self, speed: float) -> None:
        if not 0.05 <= float(speed) <= 10:
            raise ValueError(f"speed must be within 0.05..10, got {speed}")
        self.speed = float(speed)

    def play(self) -> None:
        with self._lock:
            if self._track is None:
                return
            if self._frame >= self._track.num_frames - 1:
                self._time = 0.0
            self._set_playing(True)
        self._wake.set()

    def pause(self) -> None:
        self._set_playing(False)

    def toggle(self) -> None:
        """Play if paused, pause if playing."""
        if self._playing:
            self.pause()
        else:
            self.play()

    def step(self, frames: int) -> int:
        """Pause and move the cursor by ``frames`` (negative: back), clipped; returns the frame shown."""
        self.pause()
        with self._lock:
            return self.seek(self._frame + int(frames))

    def seek(self, frame: int) -> int:
        """Move the cursor to ``frame`` (clipped) and display it; returns the frame shown."""
        with self._lock:
            if self._track is None:
                return 0
            f = int(min(max(int(frame), 0), self._track.num_frames - 1))
            self._time = f / self._track.fps
            return self._show(f)

    def _show(self, f: int) -> int:
        shown = self.scene.show(f)
        self._frame = max(shown, 0)
        for fn in list(self._listeners):
            with contextlib.suppress(Exception):  # a listener must never stop playback
                fn(self._frame)
        return self._frame

    # ------------------------------------------------------------------ thread
    def _run(self) -> None:
        last = time.perf_counter()
        while not self._stop.is_set():
            if not self._playing:
                self._wake.wait(0.2)
                self._wake.clear()
                last = time.perf_counter()
                continue
            time.sleep(self._tick)
            now = time.perf_counter()
            dt, last = now - last, now
            with self._lock:
                tr = self._track
                if tr is None or not self._playing:
                    continue
                self._time += dt * self.speed
                if self._time > tr.duration:
                    if self.loop:
                        self._time = self._time % max(tr.duration, 1e-9)
                    else:
                        self._time = tr.duration
                        self._set_playing(False)
                self._show(int(round(self._time * tr.fps)))

    def close(self) -> None:
        self._stop.set()
        self._wake.set()
        self._set_playing(False)
