"""Results panel: the store's runs, replay of a run, human labels, the paper-style summary, export downloads."""

from __future__ import annotations

import math
import tempfile
import threading
import warnings
from pathlib import Path

import viser

from nao_workbench.export import EXPORT_FORMATS, ExportWarning, export_motion, get_format
from nao_workbench.export.source import export_info_from_record
from nao_workbench.optim.experiments.report import summarise
from nao_workbench.optim.store import RunStore
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.workbench.display import Display
from nao_workbench.workbench.state import WorkbenchState

__all__ = ["ResultsPanel", "NO_RUNS", "LABEL_OPTIONS"]

NO_RUNS = "(no runs)"
LABEL_OPTIONS = ("unlabelled", "success", "failure")


def _f(v: float | None, digits: int = 4) -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


ALGORITHM_LABELS = {"cmaes": "CMA-ES", "xnes": "xNES", "xnes+as": "xNES+as", "pso": "PSO"}
"""Display names of the optimiser variants (as in the paper)."""


def _pct(v: float | None) -> str:
    return "–" if v is None else f"{100 * v:.0f}%"


class ResultsPanel:
    """The store's runs; the Run dropdown publishes the selected run, and shows the state's selection."""

    def __init__(self, server: viser.ViserServer, state: WorkbenchState, store: RunStore, display: Display) -> None:
        self.state, self.store, self.display = state, store, display
        self._lock = threading.RLock()
        self._loaded: tuple[str, str | None, str] | None = None  # (run, label, note) last put in the widgets
        gui = server.gui
        self.refresh_button = gui.add_button("Refresh runs", icon=viser.Icon.REFRESH)
        self.table = gui.add_markdown("*no runs yet*")
        self.run = gui.add_dropdown("Run", options=(NO_RUNS,), initial_value=NO_RUNS)
        self.replay = gui.add_button("Replay run", icon=viser.Icon.PLAYER_PLAY)
        self.label = gui.add_dropdown("Label", options=LABEL_OPTIONS, initial_value="unlabelled")
        self.note = gui.add_text("Note", initial_value="")
        self.save_label = gui.add_button("Save label", icon=viser.Icon.DEVICE_FLOPPY)
        self.format = gui.add_dropdown("Export format", options=tuple(EXPORT_FORMATS), initial_value="csv")
        self.export = gui.add_button("Download export", icon=viser.Icon.FILE_DOWNLOAD)
        self.export_status = gui.add_markdown("")
        self.summary = gui.add_markdown("")

        # viser types click handlers as returning None; state.guard's bool is not needed here
        def on_refresh(ev: viser.GuiEvent) -> None:
            state.guard(ev, "Refresh", self.refresh)

        def on_replay(ev: viser.GuiEvent) -> None:
            state.guard(ev, "Replay run", self.replay_selected)

        def on_save_label(ev: viser.GuiEvent) -> None:
            state.guard(ev, "Save label", self.store_label)

        def on_export(ev: viser.GuiEvent) -> None:
            state.guard(ev, "Export", lambda: self.download(ev))

        self.refresh_button.on_click(on_refresh)
        self.replay.on_click(on_replay)
        self.save_label.on_click(on_save_label)
        self.export.on_click(on_export)
        self.run.on_update(lambda _ev: state.select_run(None if self.run.value == NO_RUNS else str(self.run.value)))
        state.subscribe("selected_run", self._on_selected)
        state.subscribe("runs", self.refresh_quietly)

    # ------------------------------------------------------------------ table
    def selected_id(self) -> str:
        rid = self.state.selected_run
        if rid is None:
            raise WorkbenchError("no run selected (start an optimization first)")
        return rid

    def refresh_quietly(self) -> None:
        """:meth:`refresh`, a failure logged (a store read behind a notification must not break its sender)."""
        self.state.guard(None, "Refresh runs", self.refresh)

    def refresh(self) -> None:
        """Re-read the store and redraw the runs table, the run list and the summary (every tab sees it);
        keep the state's selected run if it is listed, else select the newest."""
        with self._lock:
            records = self.store.list_runs()
            if records:
                head = "| run | status | motion | basis | N | algo | pop | seed | evals | best err | torso | joint | fell | success | label |\n"
                head += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
                lines = []
                for r in records[:50]:
                    fell = "–" if r.fallen is None else ("**yes**" if r.fallen else "no")
                    ok = "–" if r.success is None else ("**yes**" if r.success else "no")
                    label = r.label or "–"
                    if r.note:
                        label += f" ({r.note[:30]})"
                    lines.append(
                        f"| `{r.id}` | {r.status} | {r.motion_name} | {r.config.basis} | {r.config.num_params} | "
                        f"{ALGORITHM_LABELS.get(r.variant, r.variant)} | {r.config.popsize} | {r.config.seed} | "
                        f"{r.evaluations} | {_f(r.best_error)} | {_f(r.torso_error)} | {_f(r.joint_error)} | {fell} | {ok} | {label} |"
                    )
                self.table.content = head + "\n".join(lines)
            else:
                self.table.content = "*no runs yet*"
            ids = tuple(r.id for r in records) or (NO_RUNS,)
            selected = self.state.selected_run
            target = selected if selected in ids else ids[0]
            self.run.options = ids
            self.run.value = target
            self.state.select_run(None if target == NO_RUNS else target)
            self._load_label_widgets()
            srows = summarise(records)
            if srows:
                s = "**Summary** (paper Table 1/2 columns; success: human labels / not fallen)\n\n"
                s += "| motion | basis | N | algorithm | runs | evals | min err | avg err | std | torso err | joint err | success (human) | success (auto) |\n"
                s += "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
                for row in srows:
                    human = f"{_pct(row.success_labels)} of {row.labelled}" if row.labelled else "–"
                    s += (f"| {row.motion} | {row.basis} | {row.N} | {ALGORITHM_LABELS.get(row.algorithm, row.algorithm)} | {row.runs} | "
                          f"{row.evals:.0f} | {_f(row.min_err, 3)} | "
                          f"{_f(row.avg_err, 3)} | {_f(row.std, 3)} | {_f(row.torso_err, 3)} | {_f(row.joint_err, 3)} | {human} | "
                          f"{_pct(row.success_auto)} |\n")
                self.summary.content = s
            else:
                self.summary.content = ""

    def _load_label_widgets(self, force: bool = False) -> None:
        """Show the selected run's stored label and note, unless they are unchanged (keeps edits in progress)."""
        rid = self.state.selected_run
        if rid is None:
            return
        try:
            rec = self.store.get_run(rid)
        except WorkbenchError:
            return
        state = (rid, rec.label, rec.note or "")
        if not force and state == self._loaded:
            return
        self._loaded = state
        self.label.value = rec.label or "unlabelled"
        self.note.value = rec.note or ""

    def _on_selected(self) -> None:
        rid = self.state.selected_run
        if rid is not None and rid in self.run.options:
            self.run.value = rid
        self._load_label_widgets(force=True)

    # ------------------------------------------------------------------ actions
    def replay_selected(self) -> None:
        self.display.replay_run(self.selected_id())

    def store_label(self) -> None:
        rid = self.selected_id()
        label = None if self.label.value == "unlabelled" else str(self.label.value)
        self.store.set_label(rid, label, str(self.note.value))
        self.refresh()
        self.state.post(f"Run {rid} labelled **{label or 'unlabelled'}**.")

    def export_bytes(self, run_id: str, fmt: str) -> tuple[str, bytes, list[str]]:
        """Render the run's best motion as ``fmt``: (file name, bytes, warnings)."""
        rec = self.store.get_run(run_id)
        if rec.best_motion is None:
            raise WorkbenchError(f"run {run_id} has no result to export yet (status {rec.status})")
        motion = self.store.load_motion(run_id, "best")
        info = export_info_from_record(rec)
        name = get_format(fmt).file_name(run_id)
        with tempfile.TemporaryDirectory(prefix="nao-export-") as tmp, warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ExportWarning)
            paths = export_motion(motion, fmt, Path(tmp) / name, info=info, force=True)
            data = paths[0].read_bytes()
        notes = [str(w.message) for w in caught if issubclass(w.category, ExportWarning)]
        return name, data, notes

    def download(self, ev: viser.GuiEvent) -> None:
        rid = self.selected_id()
        name, data, notes = self.export_bytes(rid, str(self.format.value))
        rec = self.store.get_run(rid)
        warn = []
        if rec.label is None:
            warn.append("this run is **unlabelled**: check the replay and label it before using the motion")
        elif rec.label == "failure":
            warn.append("this run is labelled **failure**: the exported motion may not work")
        warn += [n for n in notes if "label" not in n]
        self.export_status.content = (f"exported `{name}` ({len(data)} bytes)" +
                                      ("\n\n⚠ " + "\n\n⚠ ".join(warn) if warn else ""))
        if warn:
            self.state.post("Export warning: " + " ".join(warn), error=True, client=ev.client)
        if ev.client is not None:
            ev.client.send_file_download(name, data, save_immediately=True)
