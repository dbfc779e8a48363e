"""`Display`: puts replays of the current motion on the player, and keeps the shared state in step.

It is the one writer of the current motion (:meth:`load`, :meth:`show_result`) and of what the
player shows (:meth:`show`). Panels call it; they learn of its changes through
:class:`~nao_workbench.workbench.state.WorkbenchState`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from nao_workbench.mapping.source import SourceSpec
from nao_workbench.optim.store import RunStore
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.joints import LEG_JOINTS
from nao_workbench.sim.motion import Motion
from nao_workbench.workbench.player import Player
from nao_workbench.workbench.scene import Track
from nao_workbench.workbench.state import WorkbenchState
from nao_workbench.workbench.workspace import Workspace

__all__ = ["Display"]


def _same_motion(a: Motion | None, b: Motion) -> bool:
    return a is not None and (a is b or (a.num_frames == b.num_frames and np.array_equal(a.angles, b.angles)))


class Display:
    """Loads motions and shows their captured / initial-fit / result replays on the player."""

    def __init__(self, state: WorkbenchState, workspace: Workspace, player: Player, store: RunStore) -> None:
        self.state = state
        self.workspace = workspace
        self.player = player
        self.store = store
        self.result_track: Track | None = None

    def _set_motion(self, motion: Motion, spec: SourceSpec | None) -> None:
        self.workspace.set_motion(motion, spec)
        self.result_track = None
        self.state.set_motion(motion, spec)

    def _put(self, track: Track, shown: str, *, keep_time: bool = True) -> None:
        self.player.set_track(track, keep_time=keep_time)
        self.state.set_shown(shown)  # type: ignore[arg-type]

    def load(self, spec: SourceSpec) -> Motion:
        """Load the motion ``spec`` names, make it current and show its captured replay."""
        motion = self.workspace.load(spec)
        self._set_motion(motion, spec)
        self._put(self.workspace.track("captured"), "captured", keep_time=False)
        self.state.post(f"loaded **{motion.name}** ({motion.num_frames} frames)")
        return motion

    def show(self, which: str) -> None:
        """Show the ``"captured"``, ``"initial fit"`` or ``"result"`` replay of the current motion."""
        if which == "captured":
            self._put(self.workspace.track("captured"), which)
        elif which == "initial fit":
            s = self.state.settings
            self._put(self.workspace.track("initial", basis=s.value("basis"), num_params=s.value("num_params"),
                                           joints=s.joints), which)
        elif which == "result":
            if self.result_track is None:
                raise WorkbenchError("no result to show yet: select a run under Results and press Replay run, "
                                     "or Replay best so far during a run")
            self._put(self.result_track, which)
        else:
            raise WorkbenchError(f"unknown view {which!r}; valid: captured, initial fit, result")

    def show_result(self, source: Motion, angles: np.ndarray, label: str, *, joints: Sequence[str] = LEG_JOINTS) -> None:
        """Replay ``angles`` against ``source`` and show it. A result belongs to its own motion: when
        ``source`` is not the current motion it becomes the current one, and the page says so."""
        current = self.state.motion
        switched = not _same_motion(current, source)
        if switched:
            self._set_motion(source, None)
        track = self.workspace.replay_track(label, angles, joints=tuple(joints))
        self.result_track = track
        self._put(track, "result")
        if switched:
            was = f" (was **{current.name}**)" if current is not None else ""
            self.state.post(f"{label} is a result on **{source.name}**: that motion is now loaded{was}")

    def replay_run(self, run_id: str) -> None:
        """Show the stored best of run ``run_id`` on its own source motion."""
        rec = self.store.get_run(run_id)
        if rec.best_motion is None:
            raise WorkbenchError(f"run {run_id} has no result yet (status {rec.status}); use Replay best so far while it runs")
        source = self.store.load_motion(run_id, "source")
        best = self.store.load_motion(run_id, "best")
        self.show_result(source, best.angles, f"run {run_id}", joints=rec.config.joints)
