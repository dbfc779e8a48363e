"""Results panel: a run browser (sortable, filterable table whose rows select their run on a click, through
the Run dropdown: :mod:`workbench.row_pick`; learning curves of several runs overlaid),
replay, fast labelling (hotkeys, next unlabelled, a confirmation where the automatic verdicts disagree),
the paper-style summary of comparable runs, exports (every file of a format in one download) and the
command line that reproduces a run."""

from __future__ import annotations

import html
import io
import math
import threading
import zipfile
from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from nao_workbench.export import EXPORT_FORMATS
from nao_workbench.export.source import export_run_files
from nao_workbench.optim.experiments.report import summarise
from nao_workbench.optim.request import request_of_run
from nao_workbench.optim.store import RunRecord, RunStore
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.workbench.display import Display
from nao_workbench.workbench.row_pick import ROW_ATTRIBUTE, pick_by_row_click
from nao_workbench.workbench.run_table import (  # noqa: F401  (re-exported: the panel's rows)
    ALGORITHM_LABELS,
    COLUMNS,
    LABEL_OPTIONS,
    MAX_ROWS,
    NO_RUNS,
    OVERLAY_COLOURS,
    PLOT_PADDING,
    SORT_KEYS,
    OverlayPlot,
    RunRow,
    comparable_key,
    label_doubts,
    number_text,
    overlay_plot,
    share_text,
)
from nao_workbench.workbench.state import WorkbenchState
from nao_workbench.workbench.verdict import export_warnings, verdict_line, verdict_summary

__all__ = [
    "ResultsPanel",
    "NO_RUNS",
    "LABEL_OPTIONS",
    "SORT_KEYS",
    "RunRow",
    "label_doubts",
    "comparable_key",
    "OVERLAY_COLOURS",
    "OverlayPlot",
    "overlay_plot",
    "TABLE_CSS",
]

TABLE_CSS = (
    f"table.nao-runs tbody tr[{ROW_ATTRIBUTE}] {{ cursor: pointer; }}"
    f" table.nao-runs tbody tr[{ROW_ATTRIBUTE}]:hover {{ background: #f1f3f5; }}"
    " table.nao-runs tbody tr.nao-selected, table.nao-runs tbody tr.nao-selected:hover { background: #d0ebff; }"
    " table.nao-runs tbody tr.nao-selected td:first-child { box-shadow: inset 3px 0 0 #1c7ed6; }"
)
"""The run browser's rows: a pointer over a row (a click selects its run), the selected row in blue, edged."""


class ResultsPanel:
    """The store's runs; the Run dropdown publishes the selected run, and shows the state's selection."""

    def __init__(self, server: viser.ViserServer, state: WorkbenchState, store: RunStore, display: Display) -> None:
        self.state, self.store, self.display = state, store, display
        self._server = server
        self._lock = threading.RLock()
        self._loaded: tuple[str, str | None, str] | None = None  # (run, label, note) last put in the widgets
        self.overlay: list[str] = []  # runs whose learning curves are overlaid
        self.pending: tuple[str, str, str] | None = None  # (run, label, note) waiting for a confirmation
        self._modals: list[Any] = []
        self._exported: tuple[str, str | None] | None = None  # (run, label) the Export box speaks of
        self.rows: list[RunRow] = []  # the table as shown (filtered, sorted)
        gui = server.gui
        with gui.add_folder("Run browser", expand_by_default=True):
            self.filter = gui.add_text(
                "Filter",
                initial_value="",
                hint="words every shown run contains; column:text looks in one column "
                "(e.g. status:finished label:unlabelled algorithm:cma)",
            )
            self.sort = gui.add_dropdown("Sort by", options=SORT_KEYS, initial_value="newest")
            self.descending = gui.add_checkbox(
                "Descending", initial_value=False, hint="newest: the newest first unless ticked"
            )
            self.refresh_button = gui.add_button("Refresh runs", icon=viser.Icon.REFRESH)
            self.table = gui.add_html("<p><i>no runs yet</i></p>")
            self.run = gui.add_dropdown("Run", options=(NO_RUNS,), initial_value=NO_RUNS)
            self.verdict = gui.add_markdown("")
            self.replay = gui.add_button("Replay run", icon=viser.Icon.PLAYER_PLAY)
            self.next_unlabelled = gui.add_button(
                "Next unlabelled run",
                icon=viser.Icon.PLAYER_TRACK_NEXT,
                hint="select and replay the newest run with no label (key N)",
            )
            self.compare = gui.add_button(
                "Overlay learning curve",
                icon=viser.Icon.CHART_LINE,
                hint=f"add the selected run's curve to the plot below (up to {len(OVERLAY_COLOURS)}); again: remove it",
            )
            self.clear_overlay = gui.add_button("Clear overlay", icon=viser.Icon.X)
            self.curves = gui.add_uplot(
                data=(np.zeros(2), np.zeros(2)),
                series=({"label": "evaluations"}, {"label": "best"}),
                scales={"x": {"time": False}, "y": {"distr": 1}},
                axes=({"label": "evaluations"}, {"label": "best error (rad²)", "size": 60}),
                title="Learning curves (best so far)",
                height=200,
                padding=PLOT_PADDING,
                visible=False,
                legend={"live": False},
            )
        with gui.add_folder("Label", expand_by_default=True):
            self.label = gui.add_dropdown("Label", options=LABEL_OPTIONS, initial_value="unlabelled")
            self.note = gui.add_text("Note", initial_value="")
            self.save_label = gui.add_button("Save label", icon=viser.Icon.DEVICE_FLOPPY)
            gui.add_markdown(
                "Keys: **S** success · **F** failure (each stored, then the next unlabelled run) · **N** skip to the next unlabelled"
            )
        with gui.add_folder("Export", expand_by_default=True):
            self.format = gui.add_dropdown("Export format", options=tuple(EXPORT_FORMATS), initial_value="csv")
            self.export = gui.add_button("Download export", icon=viser.Icon.FILE_DOWNLOAD)
            self.export_status = gui.add_markdown("")
            self.command = gui.add_text(
                "CLI command",
                initial_value="",
                hint="the nao-workbench optimize command that repeats the selected run: select it and copy",
            )
        self.summary = gui.add_html("")
        self.keys = (
            gui.add_command(
                "Label success", hotkey="S", description="label the selected run success, then the next unlabelled"
            ),
            gui.add_command(
                "Label failure", hotkey="F", description="label the selected run failure, then the next unlabelled"
            ),
            gui.add_command("Next unlabelled run", hotkey="N", description="skip to the next run with no label"),
        )

        guarded = state.callback
        self.refresh_button.on_click(guarded("Refresh", lambda _ev: self.refresh()))
        self.replay.on_click(guarded("Replay run", lambda _ev: self.replay_selected()))
        self.next_unlabelled.on_click(guarded("Next unlabelled run", lambda _ev: self.go_next_unlabelled()))
        self.compare.on_click(guarded("Overlay", lambda _ev: self.toggle_overlay()))
        self.clear_overlay.on_click(guarded("Overlay", lambda _ev: self.set_overlay([])))
        self.save_label.on_click(
            guarded(
                "Save label",
                lambda ev: self.request_label(
                    None if self.label.value == "unlabelled" else str(self.label.value),
                    str(self.note.value),
                    client=ev.client,
                ),
            )
        )
        self.export.on_click(guarded("Export", self.download))
        self.keys[0].on_trigger(guarded("Label success", lambda ev: self.label_and_next("success", ev.client)))
        self.keys[1].on_trigger(guarded("Label failure", lambda ev: self.label_and_next("failure", ev.client)))
        self.keys[2].on_trigger(guarded("Next unlabelled run", lambda _ev: self.go_next_unlabelled()))
        for h in (self.filter, self.sort, self.descending):
            h.on_update(guarded("Run browser", lambda _ev: self.refresh()))
        self.command.on_update(lambda _ev: self._show_command())  # a read-only field: an edit is put back
        self.run.on_update(lambda _ev: state.select_run(None if self.run.value == NO_RUNS else str(self.run.value)))
        pick_by_row_click(server, self.run)  # a row click picks its run in the Run dropdown, in the page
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

    def _visible_rows(self, records: list[RunRecord]) -> list[RunRow]:
        rows = [RunRow.of(r, k) for k, r in enumerate(records)]
        terms = str(self.filter.value).split()
        rows = [r for r in rows if r.matches(terms)]
        key = str(self.sort.value) if self.sort.value in SORT_KEYS else "newest"
        rows.sort(key=lambda r: r.keys[key], reverse=bool(self.descending.value))
        return rows[:MAX_ROWS]

    def _table_html(self, rows: list[RunRow], total: int) -> str:
        """The run browser: every column of :data:`COLUMNS` in six two-line cells, so the table fits the panel."""
        if not rows:
            return "<p><i>no runs yet</i></p>" if total == 0 else f"<p><i>no run of {total} matches the filter</i></p>"
        selected = self.state.selected_run
        heads = (
            ("run", "status"),
            ("motion", "segment"),
            ("basis · N", "algorithm"),
            ("best err", "evals"),
            ("fell", "test · ratio"),
            ("label", "note"),
        )
        th = "text-align:left;padding:1px 2px;border-bottom:1px solid #adb5bd;white-space:nowrap;vertical-align:bottom"
        head = "".join(
            f"<th style='{th}'>{a}<br><span style='font-weight:400;color:#868e96'>{b}</span></th>" for a, b in heads
        )

        def esc(text: str, limit: int = 0, title: str | None = None) -> str:
            short = text if not limit or len(text) <= limit else text[: limit - 1] + "…"
            return f"<span title='{html.escape(title or text)}'>{html.escape(short)}</span>"

        def two(a: str, b: str) -> str:
            return f"{a}<br><span style='color:#868e96'>{b}</span>"

        def flag(text: str, bad: bool) -> str:
            return (
                f"<b style='color:{'#c92a2a' if bad else '#2b8a3e'}'>{html.escape(text)}</b>"
                if text in ("yes", "no")
                else text
            )

        body = []
        for r in rows:
            c, p = r.cells, r.parts
            dot = ""
            if r.id in self.overlay:
                dot = f"<span style='color:{OVERLAY_COLOURS[self.overlay.index(r.id)]}'>●</span>"
            note = f"<span style='white-space:normal'>{esc(p['note'], 24)}</span>" if p["note"] else ""
            cells = (
                two(f"{dot}<span title='{html.escape(r.id)}'>{html.escape(r.id[-6:])}</span>", esc(c["status"])),
                two(esc(p["name"], 11), esc(p["segment"])),
                two(esc(f"{c['basis']} · {c['N']}"), esc(c["algorithm"], 0, f"{c['algorithm']}, budget {c['budget']}")),
                two(
                    esc(
                        number_text(r.keys["best err"] if math.isfinite(r.keys["best err"]) else None, 3),
                        0,
                        c["best err"],
                    ),
                    esc(c["evals"]),
                ),
                two(
                    flag(c["fell"], c["fell"] == "yes"),
                    f"{flag(c['success'], c['success'] == 'no')} · {esc(c['kept'])}",
                ),
                two(esc(p["label"]), note),
            )
            picked = " class='nao-selected'" if r.id == selected else ""
            tds = "".join(f"<td style='padding:1px 2px;white-space:nowrap;vertical-align:top'>{x}</td>" for x in cells)
            body.append(
                f"<tr {ROW_ATTRIBUTE}='{html.escape(r.id)}'{picked} style='border-bottom:1px solid #e9ecef'>{tds}</tr>"
            )
        shown = f"{len(rows)} of {total} runs" if len(rows) < total else f"{total} runs"
        return (
            f"<style>{TABLE_CSS}</style>"
            f"<div style='overflow-x:auto;max-height:340px;overflow-y:auto'>"
            f"<table class='nao-runs' style='font-size:12px;line-height:1.3;border-collapse:collapse;font-variant-numeric:tabular-nums'>"
            f"<thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table></div>"
            f"<div style='font-size:11px;color:#868e96'>{shown}; sorted by {html.escape(str(self.sort.value))}"
            f"{' (descending)' if self.descending.value else ''}; click a row to select its run, hover a cell for "
            "its full text</div>"
        )

    def refresh(self) -> None:
        """Re-read the store and redraw the run browser, the run list and the summary (every tab sees it);
        keep the state's selected run if it is listed, else select the newest shown."""
        with self._lock:
            records = self.store.list_runs()
            rows = self._visible_rows(records)
            self.rows = rows
            ids = tuple(r.id for r in rows) or (NO_RUNS,)
            selected = self.state.selected_run
            if selected is not None and selected not in ids and any(r.id == selected for r in records):
                ids = (*ids, selected)  # the selection stays, though the filter hides it
            target = selected if selected in ids else ids[0]
            self.run.options = ids
            self.run.value = target
            self.state.select_run(None if target == NO_RUNS else target)
            self.table.content = self._table_html(rows, len(records))
            self._load_label_widgets()
            self._show_verdict()
            self._draw_overlay()
            self.summary.content = self._summary_html(records)

    def _summary_html(self, records: list[RunRecord]) -> str:
        groups: dict[tuple[str, str, str, str], list[RunRecord]] = {}
        for r in records:
            groups.setdefault(comparable_key(r), []).append(r)
        lines = []
        grey = "<br><span style='color:#868e96'>{}</span>"
        td = "<td style='padding:1px 3px;vertical-align:top;white-space:nowrap'>{}</td>"
        head = (
            ("success test", "not fallen"),
            ("success", "(person)"),
            ("basis · N", "algorithm"),
            ("runs", "evals"),
            ("min err", "avg ± std"),
        )
        for (motion, segment, budget, done), recs in sorted(groups.items()):
            # one group row per motion segment, budget and finished/stopped: the rows below share them
            lines.append(
                f"<tr><td colspan='{len(head)}' style='padding:4px 3px 1px;white-space:normal;"
                f"word-break:break-all;font-weight:600'>{html.escape(f'{motion} {segment}')}"
                f"<span style='font-weight:400;color:#868e96'> · {html.escape(budget)} · {html.escape(done)}"
                "</span></td></tr>"
            )
            for row in summarise(recs):
                human = f"{share_text(row.success_labels)} of {row.labelled}" if row.labelled else "–"
                cells = (  # the verdicts first: they are what the summary is read for
                    f"<b>{html.escape(share_text(row.success))}</b>"
                    + grey.format(html.escape(share_text(row.success_auto))),
                    html.escape(human),
                    html.escape(f"{row.basis} · {row.N}")
                    + grey.format(html.escape(ALGORITHM_LABELS.get(row.algorithm, row.algorithm))),
                    html.escape(str(row.runs)) + grey.format(html.escape(f"{row.evals:.0f}")),
                    html.escape(number_text(row.min_err, 3))
                    + grey.format(html.escape(f"{number_text(row.avg_err, 3)} ± {number_text(row.std, 3)}")),
                )
                lines.append(
                    "<tr style='border-bottom:1px solid #e9ecef'>" + "".join(td.format(c) for c in cells) + "</tr>"
                )
        if not lines:
            return ""
        th = "text-align:left;padding:1px 3px;border-bottom:1px solid #adb5bd;vertical-align:bottom;white-space:nowrap"
        return (
            "<b>Summary</b> (paper Table 1/2 columns; each row: runs of one motion segment, basis, N, algorithm "
            "and budget; stopped runs apart from finished ones)"
            "<div style='overflow-x:auto'><table class='nao-summary' style='font-size:12px;line-height:1.3;"
            "border-collapse:collapse;font-variant-numeric:tabular-nums'>"
            "<thead><tr>"
            + "".join(
                f"<th style='{th}'>{html.escape(a)}<br><span style='font-weight:400;color:#868e96'>"
                f"{html.escape(b)}</span></th>"
                for a, b in head
            )
            + "</tr></thead>"
            "<tbody>" + "".join(lines) + "</tbody></table></div>"
        )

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

    def verdict_line(self, rec: RunRecord) -> str:
        """The person's label beside the automatic verdicts, explained (:func:`workbench.verdict.verdict_line`)."""
        return verdict_line(rec)

    def _show_verdict(self) -> None:
        rid = self.state.selected_run
        try:
            rec = self.store.get_run(rid) if rid is not None else None
        except WorkbenchError:
            rec = None
        self.verdict.content = self.verdict_line(rec) if rec is not None else ""
        if self._exported is not None and (rec is None or self._exported != (rec.id, rec.label)):
            self._exported = None  # about another run, or a label since changed
            self.export_status.content = ""
        self._show_command(rec)

    def _show_command(self, rec: RunRecord | None = None) -> None:
        rid = self.state.selected_run
        if rec is None and rid is not None:
            try:
                rec = self.store.get_run(rid)
            except WorkbenchError:
                rec = None
        cmd = ""
        if rec is not None:
            meta: dict[str, Any] = {}
            if rec.source_motion is not None:
                try:
                    meta = dict(self.store.load_motion(rec.id, "source").meta)
                except WorkbenchError:
                    meta = {}
            cmd = request_of_run(rec, meta).command_line()
        self.command.value = cmd

    def _on_selected(self) -> None:
        rid = self.state.selected_run
        if rid is not None and rid in self.run.options:
            self.run.value = rid
        self._load_label_widgets(force=True)
        self._show_verdict()
        rows = self.rows
        if rows:
            self.table.content = self._table_html(rows, len(self.store.list_runs()))

    # ------------------------------------------------------------------ overlay
    def set_overlay(self, ids: list[str]) -> None:
        """Overlay the learning curves of ``ids`` (at most one per colour)."""
        if len(ids) > len(OVERLAY_COLOURS):
            raise WorkbenchError(f"at most {len(OVERLAY_COLOURS)} curves can be overlaid; clear some first")
        self.overlay = list(ids)
        self.refresh()

    def toggle_overlay(self) -> None:
        rid = self.selected_id()
        ids = [r for r in self.overlay if r != rid] if rid in self.overlay else [*self.overlay, rid]
        self.set_overlay(ids)

    def _draw_overlay(self) -> None:
        curves = []
        for rid in self.overlay:
            gens = self.store.generations(rid)
            curves.append((np.array([g.evaluations for g in gens], float), np.array([g.best for g in gens], float)))
        plot = overlay_plot(self.overlay, curves)
        if plot is None:
            self.curves.visible = False
            return
        with self._server.atomic():  # series, axes and data change together (their counts must agree)
            self.curves.scales = plot.scales
            self.curves.axes = plot.axes
            self.curves.series = plot.series
            self.curves.data = plot.data
        self.curves.visible = True

    # ------------------------------------------------------------------ actions
    def replay_selected(self) -> None:
        rid = self.selected_id()
        self.display.replay_run(rid)
        rec = self.store.get_run(rid)
        self.state.post(
            f"showing run `{rid}` — label **{rec.label or 'unlabelled'}**; automatic: {verdict_summary(rec)}"
        )

    def next_unlabelled_id(self) -> str | None:
        """The first unlabelled run with a result after the selected one in the table's order (wrapping), else None."""
        ids = [r.id for r in self.rows]
        records = {r.id: r for r in self.store.list_runs()}
        cur = self.state.selected_run
        start = ids.index(cur) + 1 if cur in ids else 0
        for rid in ids[start:] + ids[:start]:
            rec = records.get(rid)
            if rec is not None and rec.label is None and rec.best_motion is not None and rid != cur:
                return rid
        return None

    def go_next_unlabelled(self) -> None:
        rid = self.next_unlabelled_id()
        if rid is None:
            self.state.post("every shown run with a result is labelled")
            return
        self.state.select_run(rid)
        self.replay_selected()

    def request_label(self, label: str | None, note: str, *, client: Any = None) -> bool:
        """Store ``label`` for the selected run, unless it calls a run success that fell or failed the success
        test: then ask (a modal in ``client``'s tab) and store only on :meth:`confirm`. True if stored now."""
        rid = self.selected_id()
        rec = self.store.get_run(rid)
        doubts = label_doubts(rec) if label == "success" else []
        if not doubts:
            self._store_label(rid, label, note)
            return True
        self.pending = (rid, str(label), note)
        why = " and ".join(doubts)
        self.state.post(f"Run {rid}: {why}. Label it success anyway? (confirm or cancel)", warning=True, client=None)
        if client is not None:
            self._ask(client, rid, why)
        return False

    def _ask(self, client: Any, rid: str, why: str) -> None:
        modal = client.gui.add_modal("Label this run success?")
        self._modals.append(modal)
        with modal:
            client.gui.add_markdown(
                f"Run `{rid}`: {why}.\n\nA success label says the motion works; the automatic verdicts say it does not."
            )
            no = client.gui.add_button("Cancel")  # first: the dialog's focus, so Enter keeps the old label
            yes = client.gui.add_button("Label success anyway", color="orange")

        def answer(ok: bool) -> Callable[[viser.GuiEvent], None]:
            def cb(ev: viser.GuiEvent) -> None:
                self.state.guard(ev, "Save label", lambda: self.confirm(ok))  # closes the modal

            return cb

        yes.on_click(answer(True))
        no.on_click(answer(False))

    def confirm(self, ok: bool) -> None:
        """Answer the pending confirmation: store the label (``ok``) or keep the run's old one."""
        pending, self.pending = self.pending, None
        for m in self._modals:
            m.close()
        self._modals = []
        if pending is None:
            return
        rid, label, note = pending
        if ok:
            self._store_label(rid, label, note)
        else:
            self._load_label_widgets(force=True)
            old = self.store.get_run(rid).label
            self.state.post(f"Run {rid} keeps its label **{old or 'unlabelled'}**.")

    def _store_label(self, rid: str, label: str | None, note: str) -> None:
        self.store.set_label(rid, label, note)
        self.refresh()
        self.state.post(f"Run {rid} labelled **{label or 'unlabelled'}**.")

    def label_and_next(self, label: str, client: Any = None) -> None:
        """A label key: store ``label`` for the selected run (asking first where the verdicts disagree), then
        go to the next unlabelled run."""
        if self.request_label(label, str(self.note.value), client=client):
            self.go_next_unlabelled()

    def store_label(self) -> None:
        """The Label and Note widgets' values for the selected run, without confirmation (scripts and tests)."""
        rid = self.selected_id()
        self._store_label(
            rid, None if self.label.value == "unlabelled" else str(self.label.value), str(self.note.value)
        )

    # ------------------------------------------------------------------ exports
    def export_files(self, run_id: str, fmt: str) -> tuple[list[tuple[str, bytes]], list[str]]:
        """Render the run's best motion as ``fmt``: every file of the format as (name, bytes), and the warnings."""
        return export_run_files(self.store, run_id, fmt)

    def export_bytes(self, run_id: str, fmt: str) -> tuple[str, bytes, list[str]]:
        """The download of ``fmt``: one file as it is, several (a CSV and its sidecar) as one zip; and the warnings."""
        files, notes = self.export_files(run_id, fmt)
        if len(files) == 1:
            return files[0][0], files[0][1], notes
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            for n, data in files:
                z.writestr(n, data)
        return f"{files[0][0]}.zip", buf.getvalue(), notes

    def download(self, ev: viser.GuiEvent) -> None:
        rid = self.selected_id()
        name, data, notes = self.export_bytes(rid, str(self.format.value))
        rec = self.store.get_run(rid)
        warn = []
        if rec.label is None:
            warn.append("this run is **unlabelled**: check the replay and label it before using the motion")
        elif rec.label == "failure":
            warn.append("this run is labelled **failure**: the exported motion may not work")
        warn += export_warnings(rec)  # a fallen or failing run says so, whatever its label
        warn += [n for n in notes if "label" not in n and "falls in simulation" not in n]  # said above, with when
        self._exported = (rid, rec.label)
        self.export_status.content = f"exported `{name}` ({len(data)} bytes)" + (
            "\n\n⚠ " + "\n\n⚠ ".join(warn) if warn else ""
        )
        if warn:
            self.state.post(f"exported `{name}`, with warnings: " + "; ".join(warn), warning=True, client=ev.client)
        if ev.client is not None:
            ev.client.send_file_download(name, data, save_immediately=True)
