"""Experiment reports in the form of the paper's Tables 1/2 and Figs. 4/6, from a run store.

For every (motion, basis, N, algorithm variant, robust setting) group of finished runs:
evaluations (mean), min / avg / std of the best error, mean torso and joint errors (rad^2),
success by the automatic flag (share not fallen), success by human labels (share labelled
``success`` among the labelled runs, where any), and robustness (mean share of perturbed replays
that stay up, from :mod:`optim.robustness` assessments, where any). Learning curves: mean and
std over seeds of the best error against evaluations, one figure per (motion, basis, N, robust),
as PNG and SVG. ``summary.md`` holds the tables and links the figures; ``table.csv`` and
``summary.json`` hold the same numbers.
"""

from __future__ import annotations

import csv
import json
import math
import re
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from nao_workbench.optim.experiments.grid_index import GridIndex
from nao_workbench.optim.experiments.robustness import stored_assessments
from nao_workbench.optim.store import RunRecord, RunStore
from nao_workbench.sim.errors import WorkbenchError

__all__ = ["GroupRow", "Curve", "ReportFiles", "group_runs", "summarise", "table_rows", "learning_curves", "write_report", "COLUMNS"]

COLUMNS = ("motion", "basis", "N", "algorithm", "robust", "runs", "evals", "min_err", "avg_err", "std",
           "torso_err", "joint_err", "success_auto", "success_labels", "labelled", "robustness", "assessed")
"""Columns of ``table.csv`` (the paper's, plus grouping and robustness)."""

_DONE = ("finished", "stopped")


@dataclass(frozen=True)
class GroupRow:
    """One row of Table 1/2 (errors in rad^2, shares in 0..1, None where nothing to show)."""

    motion: str
    basis: str
    N: int
    algorithm: str
    robust: str
    runs: int
    evals: float
    min_err: float
    avg_err: float
    std: float
    torso_err: float
    joint_err: float
    success_auto: float
    success_labels: float | None
    labelled: int
    robustness: float | None
    assessed: int


@dataclass(frozen=True, eq=False)
class Curve:
    """Mean and std over seeds of the best error (rad^2) at each evaluation count."""

    algorithm: str
    evaluations: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    runs: int


@dataclass(frozen=True)
class ReportFiles:
    """Paths written by :func:`write_report`."""

    summary: Path
    table: Path
    json: Path
    figures: tuple[Path, ...]


def _robust_label(meta: dict | None) -> str:
    if not meta or not meta.get("robust"):
        return "-"
    r = meta["robust"]
    return f"K={r['replays']}" + ("~" if r.get("resample") else "")


GroupKey = tuple[str, str, int, str, str]
"""(motion, basis, N, algorithm variant, robust label)."""


def group_runs(records: Iterable[RunRecord], robust_of: Callable[[RunRecord], str] | None = None) -> dict[GroupKey, list[RunRecord]]:
    """Finished (or stopped) runs with a result, grouped by :data:`GroupKey`, sorted."""
    groups: dict[GroupKey, list[RunRecord]] = {}
    for r in records:
        if r.status not in _DONE or r.best_error is None:
            continue
        key = (r.motion_name, r.config.basis, r.config.num_params, r.variant, robust_of(r) if robust_of else "-")
        groups.setdefault(key, []).append(r)
    return dict(sorted(groups.items()))


def summarise(
    records: Iterable[RunRecord],
    *,
    robust_of: Callable[[RunRecord], str] | None = None,
    assessments: dict[str, list[dict]] | None = None,
) -> list[GroupRow]:
    """Table 1/2 rows of finished (or stopped) runs, one per (motion, basis, N, algorithm, robust) group.

    Args:
        records: the runs to summarise (e.g. the store's, or those a page shows).
        robust_of: a run's robust-optimisation label (default: "-" for every run).
        assessments: robustness assessments by run id (:func:`optim.robustness.stored_assessments`).
    """
    assess = assessments or {}
    rows = []
    for (motion, basis, n, algo, robust), runs in group_runs(records, robust_of).items():
        best = np.array([r.best_error for r in runs])
        labelled = [r for r in runs if r.label is not None]
        shares = [assess[r.id][-1]["share_up"] for r in runs if r.id in assess]
        rows.append(GroupRow(
            motion=motion, basis=basis, N=n, algorithm=algo, robust=robust, runs=len(runs),
            evals=float(np.mean([r.evaluations for r in runs])), min_err=float(best.min()), avg_err=float(best.mean()),
            std=float(best.std()), torso_err=float(np.mean([r.torso_error for r in runs])),
            joint_err=float(np.mean([r.joint_error for r in runs])),
            success_auto=float(np.mean([not r.fallen for r in runs])),
            success_labels=float(np.mean([r.label == "success" for r in labelled])) if labelled else None,
            labelled=len(labelled), robustness=float(np.mean(shares)) if shares else None, assessed=len(shares),
        ))
    return rows


def _robust_labels(store: RunStore) -> Callable[[RunRecord], str]:
    idx = GridIndex(store)
    try:
        meta = idx.runs()
    finally:
        idx.close()
    return lambda r: _robust_label(meta.get(r.id))


def table_rows(store: RunStore) -> list[GroupRow]:
    """The store's table, one row per group, sorted by motion, basis, N, algorithm."""
    return summarise(store.list_runs(), robust_of=_robust_labels(store), assessments=stored_assessments(store))


def _best_at(evals: np.ndarray, best: np.ndarray, grid: np.ndarray) -> np.ndarray:
    i = np.searchsorted(evals, grid, side="right") - 1
    return best[np.clip(i, 0, len(best) - 1)]


def learning_curves(store: RunStore) -> dict[tuple[str, str, int, str], list[Curve]]:
    """Per (motion, basis, N, robust): one curve per algorithm, on the evaluation counts all its runs reached."""
    figs: dict[tuple[str, str, int, str], list[Curve]] = {}
    for (motion, basis, n, algo, robust), runs in group_runs(store.list_runs(), _robust_labels(store)).items():
        hist = [store.generations(r.id) for r in runs]
        hist = [h for h in hist if h]
        if not hist:
            continue
        last = min(h[-1].evaluations for h in hist)
        grid = np.unique(np.concatenate([[g.evaluations for g in h if g.evaluations <= last] for h in hist]))
        ys = np.stack([_best_at(np.array([g.evaluations for g in h]), np.array([g.best for g in h]), grid) for h in hist])
        figs.setdefault((motion, basis, n, robust), []).append(
            Curve(algo, grid, ys.mean(axis=0), ys.std(axis=0), len(hist)))
    return figs


def _slug(*parts: object) -> str:
    return re.sub(r"[^A-Za-z0-9_.=-]+", "_", "-".join(str(p) for p in parts if str(p))).strip("_")


def _plot(key: tuple[str, str, int, str], curves: list[Curve], out_dir: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    motion, basis, n, robust = key
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for c in curves:
        ax.errorbar(c.evaluations, c.mean, yerr=c.std, label=f"{c.algorithm} ({c.runs} runs)", capsize=2,
                    errorevery=max(1, len(c.evaluations) // 12), linewidth=1.4)
    ax.set_xlabel("evaluations")
    ax.set_ylabel("best error (torso + joint MSE), rad$^2$")
    ax.set_yscale("log")
    title = f"{motion}: {basis}, N = {n}" + ("" if robust == "-" else f", robust {robust}")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    stem = "curves-" + _slug(motion, basis, f"N{n}", "" if robust == "-" else f"robust{robust}")
    paths = [out_dir / f"{stem}.png", out_dir / f"{stem}.svg"]
    for p in paths:
        fig.savefig(p)
    plt.close(fig)
    return paths


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{100 * v:.0f}%"


def _markdown(rows: list[GroupRow], figs: dict[tuple[str, str, int, str], list[Path]], store: RunStore) -> str:
    lines = ["# Experiment report", "", f"Store: `{store.root}`; {sum(r.runs for r in rows)} finished runs.", "",
             "Errors in rad^2 (best error per run: min / mean / std over runs; torso and joint: means).",
             "*success (auto)*: share of runs whose best motion does not fall; *success (labels)*: share labelled",
             "success among the labelled runs; *robust*: mean share of perturbed replays that stay up",
             "(`nao-workbench robustness`), over the assessed runs.", ""]
    head = ("| motion | algorithm | robust opt. | runs | evals | min. err. | avg. err. | stddev | torso err. | "
            "joint err. | success (auto) | success (labels) | robust |")
    sep = "|" + "---|" * 13
    for basis, n in sorted({(r.basis, r.N) for r in rows}):
        lines += [f"## {basis} basis, N = {n}", "", head, sep]
        for r in (r for r in rows if (r.basis, r.N) == (basis, n)):
            lab = f"{_pct(r.success_labels)} ({r.labelled})" if r.labelled else "-"
            rob = f"{_pct(r.robustness)} ({r.assessed})" if r.assessed else "-"
            lines.append(f"| {r.motion} | {r.algorithm} | {r.robust} | {r.runs} | {r.evals:.0f} | {r.min_err:.3f} | "
                         f"{r.avg_err:.3f} | {r.std:.3f} | {r.torso_err:.3f} | {r.joint_err:.3f} | "
                         f"{_pct(r.success_auto)} | {lab} | {rob} |")
        lines.append("")
        for (motion, b, nn, robust), paths in figs.items():
            if (b, nn) != (basis, n):
                continue
            png, svg = paths
            cap = f"{motion}, {basis} N = {n}" + ("" if robust == "-" else f", robust {robust}")
            lines += [f"![learning curves: {cap}]({png.name})", "",
                      f"Learning curves, {cap}: mean and std over seeds of the best error ([SVG]({svg.name})).", ""]
    return "\n".join(lines) + "\n"


def write_report(store: RunStore, out_dir: str | Path) -> ReportFiles:
    """Write ``summary.md``, ``table.csv``, ``summary.json`` and the curve figures into ``out_dir``."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise WorkbenchError(f"{out}: cannot create the report folder: {e.strerror or e}") from None
    rows = table_rows(store)
    if not rows:
        raise WorkbenchError(f"no finished runs in the store {store.root}; nothing to report")
    figs = {k: _plot(k, c, out) for k, c in learning_curves(store).items()}
    table = out / "table.csv"
    with open(table, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow(["" if v is None else (f"{v:.6g}" if isinstance(v, float) else v) for v in asdict(r).values()])
    summary = out / "summary.md"
    summary.write_text(_markdown(rows, figs, store), encoding="utf-8")
    js = out / "summary.json"

    def clean(v: object) -> object:
        return None if isinstance(v, float) and not math.isfinite(v) else v

    js.write_text(json.dumps({"rows": [{k: clean(v) for k, v in asdict(r).items()} for r in rows],
                              "figures": [str(p.name) for ps in figs.values() for p in ps]}, indent=1))
    return ReportFiles(summary, table, js, tuple(p for ps in figs.values() for p in ps))
