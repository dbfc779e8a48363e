"""League runs panel (in the Results tab): the run store's league runs (Booster T1 / K1, ``league optimize`` and grids),
each with its verdict and the real server's, and a button that shows the picked one: its robot drawn with its own
meshes, replaying the result in our physics (:meth:`workbench.display.Display.show_league`)."""

from __future__ import annotations

from pathlib import Path

import viser

from nao_workbench.optim.league.listing import LeagueRunRecord, league_dir, list_league_runs
from nao_workbench.optim.store import RunStore
from nao_workbench.workbench.display import Display
from nao_workbench.workbench.league_view import league_verdict_text
from nao_workbench.workbench.state import WorkbenchState

__all__ = ["LeaguePanel", "NO_LEAGUE_RUNS"]

NO_LEAGUE_RUNS = "(no league runs)"


def _option(r: LeagueRunRecord) -> str:
    """A run's line in the dropdown: its folder (relative to the store's league/), robot and verdict."""
    ok = "-" if r.success is None else ("success" if r.success else "fails")
    return f"{r.id} · {r.robot} · {ok}"


class LeaguePanel:
    """The store's league runs: pick one, read its verdict, replay it on its robot."""

    def __init__(self, server: viser.ViserServer, state: WorkbenchState, store: RunStore, display: Display) -> None:
        self.state, self.store, self.display = state, store, display
        self.records: dict[str, LeagueRunRecord] = {}

        gui = server.gui
        with gui.add_folder("League runs", expand_by_default=False):
            gui.add_markdown(
                "Booster T1 / K1 runs of this store (`nao-workbench league optimize`, grids with league robots); "
                "replayed in our physics, drawn with the robot's own meshes."
            )
            self.run = gui.add_dropdown("League run", options=(NO_LEAGUE_RUNS,), initial_value=NO_LEAGUE_RUNS)
            self.verdict = gui.add_markdown("")
            self.replay = gui.add_button("Replay league run", icon=viser.Icon.PLAYER_PLAY, disabled=True)
            self.refresh_button = gui.add_button("Refresh league runs", icon=viser.Icon.REFRESH)

        guarded = state.callback
        self.run.on_update(guarded("League run", lambda _ev: self._show_verdict()))
        self.replay.on_click(guarded("Replay league run", lambda _ev: self.replay_selected()))
        self.refresh_button.on_click(guarded("Refresh league runs", lambda _ev: self.refresh()))
        self.refresh()

    @property
    def folder(self) -> Path:
        return league_dir(self.store.root)

    def refresh(self) -> None:
        """Read the store's league runs again (a damaged folder is said, not raised)."""
        records, problems = list_league_runs(self.folder)
        self.records = {_option(r): r for r in records}
        options = tuple(self.records) or (NO_LEAGUE_RUNS,)
        keep = self.run.value if self.run.value in options else options[0]
        self.run.options = options
        self.run.value = keep
        self.replay.disabled = not records
        self._show_verdict()
        if problems:
            self.state.post("League runs: skipped " + "; ".join(problems), warning=True)

    def _show_verdict(self) -> None:
        rec = self.records.get(str(self.run.value))
        self.verdict.content = "" if rec is None else league_verdict_text(rec)

    def select(self, run_id: str) -> None:
        """Pick the league run whose folder is ``run_id``."""
        for option, rec in self.records.items():
            if rec.id == run_id:
                self.run.value = option
                self._show_verdict()
                return
        raise KeyError(run_id)

    def replay_selected(self) -> None:
        """Show the picked league run on its robot."""
        rec = self.records.get(str(self.run.value))
        if rec is None:
            self.state.post("League runs: none in this store yet (`nao-workbench league optimize CAPTURE --robot ...`)")
            return
        self.display.show_league(rec.folder)
