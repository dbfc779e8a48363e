"""`Display`: puts replays of the current motion on the player, and keeps the shared state in step.

It is the one writer of the current motion (:meth:`load`, :meth:`show_result`), of what the
player shows (:meth:`show`) and of the second robot beside it (:meth:`compare_with`: the captured
replay, the initial fit or a stored run of the same motion, on the same timeline). Panels call it;
they learn of its changes through :class:`~nao_workbench.workbench.state.WorkbenchState`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from nao_workbench.mapping.source import SourceSpec
from nao_workbench.optim.league.listing import LeagueRunRecord
from nao_workbench.optim.store import RunStore
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.joints import LEG_JOINTS
from nao_workbench.sim.motion import Motion
from nao_workbench.sim.pd_replay import PDReplayEngine
from nao_workbench.workbench.league_view import league_track, read_league_verdict
from nao_workbench.workbench.player import Player
from nao_workbench.workbench.state import WorkbenchState
from nao_workbench.workbench.track import Track
from nao_workbench.workbench.workspace import Workspace

__all__ = ["Display", "COMPARE_NONE", "COMPARE_FIXED", "RUN_PREFIX"]

COMPARE_NONE = "none"
COMPARE_FIXED: tuple[str, ...] = ("captured", "initial fit")
"""Replays of the current motion that can stand beside the shown one; stored runs follow as ``run <id>``."""
RUN_PREFIX = "run "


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
        self._run_tracks: dict[str, Track] = {}
        self._on_motion: dict[str, bool] = {}  # run id -> its source is the current motion (read once per motion)
        self.league_track: Track | None = None  # the league run last shown (Show: league run)
        self._league_engines: dict[str, PDReplayEngine] = {}
        self._league_shown = False  # the scene draws a league robot, not the workspace's Nao
        self._league_robot = ""  # the robot of league_track
        self.reframe: Callable[[], None] = lambda: None
        """Frames the view on what is shown; called after the scene changed robot (the app: the View tab's framing)."""

    def _set_motion(self, motion: Motion, spec: SourceSpec | None) -> None:
        self.workspace.set_motion(motion, spec)
        self.result_track = None
        self._run_tracks = {}
        self._on_motion = {}
        self.player.scene.set_compare(None)
        self.state.set_compare(None)
        self.state.set_motion(motion, spec)

    # ------------------------------------------------------------------ side by side
    def compare_choices(self) -> tuple[str, ...]:
        """What can stand beside the shown replay: none, the captured replay, the initial fit, and each
        stored run with a result on the current motion (``run <id>``), newest first."""
        motion = self.state.motion
        if motion is None:
            return (COMPARE_NONE,)
        runs = []
        for rec in self.store.list_runs():
            if rec.best_motion is None or rec.motion_name != motion.name or rec.config.robot != self.workspace.robot:
                continue
            same = self._on_motion.get(rec.id)
            if same is None:
                try:
                    same = _same_motion(self.store.load_motion(rec.id, "source"), motion)
                except WorkbenchError:
                    same = False
                self._on_motion[rec.id] = same
            if same:
                runs.append(f"{RUN_PREFIX}{rec.id}")
        return (COMPARE_NONE, *COMPARE_FIXED, *runs)

    def compare_with(self, which: str) -> None:
        """Put ``which`` (:meth:`compare_choices`) beside the shown replay, on the same timeline; ``"none"`` removes it."""
        if self._league_shown and which != COMPARE_NONE:
            raise WorkbenchError(
                "a league run is shown (another robot): show a Nao replay (Show: captured) to compare beside it"
            )
        if which == COMPARE_NONE:
            self.player.scene.set_compare(None)
            self.state.set_compare(None)
            return
        if which == "captured":
            track = self.workspace.track("captured")
        elif which == "initial fit":
            st = self.state.settings
            track = self.workspace.track(
                "initial", basis=st.value("basis"), num_params=st.value("num_params"), joints=st.joints
            )
        elif which.startswith(RUN_PREFIX):
            track = self._run_track(which[len(RUN_PREFIX) :])
        else:
            raise WorkbenchError(f"unknown comparison {which!r}; valid: {', '.join(self.compare_choices())}")
        self.player.scene.set_compare(track)
        self.state.set_compare(which)

    def _run_track(self, run_id: str) -> Track:
        """The replay of stored run ``run_id``'s best on the current motion (which must be the run's own)."""
        track = self._run_tracks.get(run_id)
        if track is not None:
            return track
        rec = self.store.get_run(run_id)
        if rec.best_motion is None:
            raise WorkbenchError(f"run {run_id} has no result yet (status {rec.status})")
        if not _same_motion(self.state.motion, self.store.load_motion(run_id, "source")):
            current = self.state.motion.name if self.state.motion is not None else "nothing"
            raise WorkbenchError(
                f"run {run_id} is a result on {rec.motion_name}, not on the loaded {current}; "
                "load its motion (Results: Replay run) to compare on it"
            )
        track = self.workspace.replay_track(
            f"run {run_id}", self.store.load_motion(run_id, "best").angles, joints=tuple(rec.config.joints)
        )
        self._run_tracks[run_id] = track
        return track

    def _put(self, track: Track, shown: str, *, keep_time: bool = True) -> None:
        if self._league_shown and shown != "league run":  # back to the Nao after a league run
            self._league_shown = False
            self.player.scene.set_model(self.workspace.engine.model)
            self.player.set_track(track, keep_time=False)
            self.state.set_shown(shown)  # type: ignore[arg-type]
            self.reframe()
            return
        self.player.set_track(track, keep_time=keep_time)
        self.state.set_shown(shown)  # type: ignore[arg-type]

    def show_league(self, folder: str | Path) -> LeagueRunRecord:
        """Show the league run in ``folder``: its Booster, drawn with its meshes, replaying the result in our physics
        (:func:`workbench.league_view.league_track`); Show's "captured" (or any Nao replay) brings the Nao back."""
        rec, text = read_league_verdict(folder)
        if not rec.judged:
            raise WorkbenchError(f"league run {rec.id} has no judged result yet (status {rec.status})")
        engine = self._league_engines.get(rec.robot)
        if engine is None:
            engine = self._league_engines[rec.robot] = PDReplayEngine(rec.robot)
        track = league_track(folder, engine)
        self.player.scene.set_compare(None)
        self.state.set_compare(None)
        self.player.scene.set_model(engine.model)
        self._league_shown = True
        self.league_track, self._league_robot = track, rec.robot
        self._put(track, "league run", keep_time=False)
        self.reframe()  # another robot, another size
        self.state.post(f"league run **{rec.id}**: {text}")
        return rec

    def set_robot(self, robot: str) -> None:
        """Replay and draw robot profile ``robot`` (the run settings' Robot): the scene draws its model, and the
        current motion is mapped to it again (a capture) or replayed on it (a motion file or run)."""
        if robot == self.workspace.robot:
            return
        self.workspace.set_robot(robot)
        self.player.scene.set_model(self.workspace.engine.model)
        self.result_track = None
        motion, spec = self.state.motion, self.state.spec
        if spec is not None:
            self.load(spec)
        elif motion is not None:
            self._set_motion(motion, None)
            self._put(self.workspace.track("captured"), "captured", keep_time=False)
        self.state.post(f"robot: **{robot}** ({self.workspace.engine.robot.description})")

    def load(self, spec: SourceSpec) -> Motion:
        """Load the motion ``spec`` names (a capture mapped to the current robot), make it current and show its captured replay."""
        if spec.mapping.robot != self.workspace.robot:
            spec = replace(spec, mapping=replace(spec.mapping, robot=self.workspace.robot))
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
            self._put(
                self.workspace.track(
                    "initial", basis=s.value("basis"), num_params=s.value("num_params"), joints=s.joints
                ),
                which,
            )
        elif which == "league run":
            if self.league_track is None:
                raise WorkbenchError("no league run shown yet: pick one under Results, League runs")
            self.player.scene.set_model(self._league_engines[self._league_robot].model)
            self._league_shown = True
            self._put(self.league_track, which, keep_time=False)
            self.reframe()
        elif which == "result":
            if self.result_track is None:
                raise WorkbenchError(
                    "no result to show yet: select a run under Results and press Replay run, "
                    "or Replay best so far during a run"
                )
            self._put(self.result_track, which)
        else:
            raise WorkbenchError(f"unknown view {which!r}; valid: captured, initial fit, result")

    def show_result(
        self,
        source: Motion,
        angles: np.ndarray,
        label: str,
        *,
        joints: Sequence[str] = LEG_JOINTS,
        robot: str | None = None,
    ) -> None:
        """Replay ``angles`` against ``source`` and show it. A result belongs to its own motion: when
        ``source`` is not the current motion it becomes the current one, and the page says so.
        ``robot``: the profile the result was stabilised on; another than the current one is an error that says so."""
        if robot is not None and robot != self.workspace.robot:
            raise WorkbenchError(
                f"{label} was stabilised on the {robot} robot profile; choose Robot {robot} "
                f"(Optimize tab) to replay it (shown now: {self.workspace.robot})"
            )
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
            raise WorkbenchError(
                f"run {run_id} has no result yet (status {rec.status}); use Replay best so far while it runs"
            )
        source = self.store.load_motion(run_id, "source")
        best = self.store.load_motion(run_id, "best")
        self.show_result(source, best.angles, f"run {run_id}", joints=rec.config.joints, robot=rec.config.robot)
