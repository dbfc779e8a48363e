"""Experiment reports in the form of the paper's Tables 1/2 and Figs. 4/6, from a run store.

For every (motion, basis, N, algorithm variant, robust setting) group of finished runs:
evaluations (mean), min / avg / std of the best error, mean torso and joint errors (rad^2),
success by the automatic flag (share not fallen), success by human labels (share labelled
``success`` among the labelled runs, where any), and robustness (mean share of perturbed replays
that stay up, from :mod:`optim.experiments.robustness` assessments, where any). Learning curves: mean and
std over seeds of the best error against evaluations, one figure per (motion, basis, N, robust),
as PNG and SVG. ``summary.md`` holds the tables and links the figures; ``table.csv`` and
``summary.json`` hold the same numbers.
"""

from __future__ import annotations

import csv
import json
import math
import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nao_workbench.optim.experiments.cross_robot import stored_cross_checks
from nao_workbench.optim.experiments.grid_index import GridIndex
from nao_workbench.optim.experiments.league_table import LEAGUE_COLUMNS, league_markdown, league_rows
from nao_workbench.optim.experiments.robustness import stored_assessments
from nao_workbench.optim.league.listing import league_dir, list_league_runs
from nao_workbench.optim.store import RunRecord, RunStore
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.robots import DEFAULT_ROBOT

__all__ = [
    "GroupRow",
    "Curve",
    "ReportFiles",
    "group_runs",
    "summarise",
    "table_rows",
    "learning_curves",
    "write_report",
    "COLUMNS",
]

COLUMNS = (
    "motion",
    "basis",
    "N",
    "algorithm",
    "robust",
    "runs",
    "evals",
    "min_err",
    "avg_err",
    "std",
    "torso_err",
    "joint_err",
    "success_auto",
    "success_labels",
    "labelled",
    "robustness",
    "assessed",
    "method",
    "success",
    "assessed_success",
    "kept_ratio",
    "stand_joint_err",
    "stand_success",
    "hold0_success",
    "fit_success",
    "label_agreement",
    "mpjpe_mm",
    "wall_s",
    "robot",
    "stands_on_both",
    "success_on_both",
    "cross_checked",
    "margin",
)
"""Columns of ``table.csv`` (the paper's, plus grouping and robustness, then the success test:
``success`` = share of runs passing :mod:`optim.success` (among ``assessed_success`` runs that carry
an assessment), ``success_auto`` = the fall-only flag (share whose best motion does not fall in
motion + hold), ``kept_ratio`` = mean joint error / stand-still joint error, ``stand_joint_err`` =
the stand-still baseline's joint error, ``*_success`` = share of runs whose baseline passes the same
test, ``label_agreement`` = share of labelled runs whose label agrees with ``success``; ``robot`` = the robot
profile the runs were stabilised on; ``stands_on_both`` / ``success_on_both`` = share of the
``cross_checked`` runs (:mod:`optim.experiments.cross_robot`) that stand / pass the success test on
their own robot *and* on the other one); ``margin`` = mean share of the success test's perturbed replays
that pass (its criterion 4, real-robot sizes; runs judged before the margin test have none)."""

PAPER_TABLES: dict[tuple[str, int], dict[tuple[str, str], tuple[int, float, float, float, float, float, float]]] = {
    ("polynomial", 5): {
        ("leg", "cmaes"): (2989, 0.009, 0.016, 0.004, 0.006, 0.009, 0.83),
        ("leg", "pso"): (2987, 0.006, 0.058, 0.154, 0.049, 0.009, 0.70),
        ("leg", "xnes"): (2990, 0.013, 0.017, 0.003, 0.007, 0.010, 0.86),
        ("kick", "cmaes"): (4926, 0.018, 0.027, 0.005, 0.011, 0.016, 0.60),
        ("kick", "pso"): (4924, 0.015, 0.135, 0.210, 0.106, 0.029, 0.46),
        ("kick", "xnes"): (4931, 0.023, 0.037, 0.047, 0.020, 0.017, 0.60),
        ("balance", "cmaes"): (2970, 0.051, 0.096, 0.076, 0.046, 0.050, 0.60),
        ("balance", "pso"): (2971, 0.072, 0.807, 0.403, 0.720, 0.088, 0.13),
        ("balance", "xnes"): (2971, 0.047, 0.089, 0.153, 0.050, 0.039, 0.60),
        ("side", "cmaes"): (1816, 0.432, 1.351, 0.466, 1.203, 0.149, 0.0),
        ("side", "pso"): (1816, 0.474, 1.634, 0.370, 1.505, 0.129, 0.0),
        ("side", "xnes"): (1816, 0.401, 1.229, 0.490, 1.092, 0.137, 0.0),
    },
    ("sigmoid", 8): {
        ("leg", "cmaes"): (1781, 0.011, 0.016, 0.004, 0.007, 0.008, 0.93),
        ("leg", "pso"): (1782, 0.005, 0.051, 0.149, 0.044, 0.007, 0.76),
        ("leg", "xnes"): (1782, 0.012, 0.042, 0.086, 0.027, 0.014, 0.70),
        ("kick", "cmaes"): (2935, 0.029, 0.150, 0.206, 0.124, 0.027, 0.53),
        ("kick", "pso"): (2935, 0.012, 0.038, 0.068, 0.029, 0.009, 0.43),
        ("kick", "xnes"): (2940, 0.037, 0.047, 0.007, 0.025, 0.023, 0.40),
        ("balance", "cmaes"): (2970, 0.029, 0.042, 0.016, 0.018, 0.024, 0.93),
        ("balance", "pso"): (2971, 0.027, 0.119, 0.256, 0.092, 0.027, 0.73),
        ("balance", "xnes"): (2971, 0.030, 0.041, 0.009, 0.020, 0.020, 0.76),
        ("side", "cmaes"): (1816, 0.041, 0.099, 0.060, 0.073, 0.026, 0.70),
        ("side", "pso"): (1816, 0.024, 0.093, 0.085, 0.064, 0.029, 0.60),
        ("side", "xnes"): (1817, 0.038, 0.102, 0.062, 0.078, 0.024, 0.40),
    },
}
"""The paper's Tables 1 (polynomial, N = 5) and 2 (sigmoid, N = 8): per (motion, algorithm)
(evals, min err, avg err, std, torso err, joint err, success by a person's judgement)."""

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
    method: str = "paper"
    success: float | None = None
    assessed_success: int = 0
    kept_ratio: float | None = None
    stand_joint_err: float | None = None
    stand_success: float | None = None
    hold0_success: float | None = None
    fit_success: float | None = None
    label_agreement: float | None = None
    mpjpe_mm: float | None = None
    wall_s: float | None = None
    robot: str = DEFAULT_ROBOT
    stands_on_both: float | None = None
    success_on_both: float | None = None
    cross_checked: int = 0
    margin: float | None = None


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
    league: Path | None = None
    """``league.csv``, where there are league runs."""


def _robust_label(meta: dict | None) -> str:
    if not meta or not meta.get("robust"):
        return "-"
    r = meta["robust"]
    return f"K={r['replays']}" + ("~" if r.get("resample") else "")


ALL_SERVO_VARIANTS_LABEL = "all servo variants"
"""The robust label's note of a run on every servo variant at once (``RunConfig.all_servo_variants``)."""

GroupKey = tuple[str, str, int, str, str, str, str]
"""(motion, basis, N, algorithm variant, robust label, method, robot)."""


def group_runs(
    records: Iterable[RunRecord], robust_of: Callable[[RunRecord], str] | None = None
) -> dict[GroupKey, list[RunRecord]]:
    """Finished (or stopped) runs with a result, grouped by :data:`GroupKey`, sorted."""
    groups: dict[GroupKey, list[RunRecord]] = {}
    for r in records:
        if r.status not in _DONE or r.best_error is None:
            continue
        robust = robust_of(r) if robust_of else "-"
        if r.config.all_servo_variants:  # a run on every servo variant at once is a cell of its own
            robust = ALL_SERVO_VARIANTS_LABEL if robust == "-" else f"{robust}, {ALL_SERVO_VARIANTS_LABEL}"
        key = (r.motion_name, r.config.basis, r.config.num_params, r.variant, robust, r.config.method(), r.config.robot)
        groups.setdefault(key, []).append(r)
    return dict(sorted(groups.items()))


def _variant_checks(r: RunRecord) -> dict[str, dict[str, Any]]:
    """A run on every servo variant (``RunConfig.all_servo_variants``): its result's verdict on each, as cross checks
    (``{robot: {success, stands}}``) for the "on both" columns."""
    got = (r.assessment or {}).get("servo_variants") or {}
    return {name: {"success": bool(v["success"]), "stands": not v["fallen_extended"]} for name, v in got.items()}


def _verdicts(r: RunRecord) -> dict[str, Any]:
    """The verdicts of an assessed run (one of ``judged`` in :func:`summarise`)."""
    assert r.assessment is not None  # only runs with an assessment are judged
    return r.assessment["verdicts"]


def summarise(
    records: Iterable[RunRecord],
    *,
    robust_of: Callable[[RunRecord], str] | None = None,
    assessments: dict[str, list[dict]] | None = None,
    cross: dict[str, dict[str, dict[str, Any]]] | None = None,
) -> list[GroupRow]:
    """Table 1/2 rows of finished (or stopped) runs, one per (motion, basis, N, algorithm, robust) group.

    Args:
        records: the runs to summarise (e.g. the store's, or those a page shows).
        robust_of: a run's robust-optimisation label (default: "-" for every run).
        assessments: robustness assessments by run id (:func:`optim.experiments.robustness.stored_assessments`).
        cross: cross-robot checks by run id and robot (:func:`optim.experiments.cross_robot.stored_cross_checks`).
    """
    assess = assessments or {}
    crossed = cross or {}
    rows = []
    for (motion, basis, n, algo, robust, method, robot), runs in group_runs(records, robust_of).items():
        best = np.array([r.best_error for r in runs])
        labelled = [r for r in runs if r.label is not None]
        shares = [assess[r.id][-1]["share_up"] for r in runs if r.id in assess]
        judged = [r for r in runs if r.assessment is not None]

        def share(name: str, judged: list[RunRecord] = judged) -> float | None:
            return float(np.mean([_verdicts(r)[name]["success"] for r in judged])) if judged else None

        def mean_of(get: Callable[[RunRecord], float | None], judged: list[RunRecord] = judged) -> float | None:
            vals = [v for v in (get(r) for r in judged) if v is not None]
            return float(np.mean(vals)) if vals else None

        agree = [r for r in labelled if r.success is not None]
        both = [
            (r, others)
            for r in judged
            if (
                others := [
                    c for rb, c in {**_variant_checks(r), **crossed.get(r.id, {})}.items() if rb != r.config.robot
                ]
            )
        ]
        rows.append(
            GroupRow(
                motion=motion,
                basis=basis,
                N=n,
                algorithm=algo,
                robust=robust,
                runs=len(runs),
                evals=float(np.mean([r.evaluations for r in runs])),
                min_err=float(best.min()),
                avg_err=float(best.mean()),
                std=float(best.std()),
                torso_err=float(np.mean(np.array([r.torso_error for r in runs], dtype=float))),
                joint_err=float(np.mean(np.array([r.joint_error for r in runs], dtype=float))),
                success_auto=float(np.mean([not r.fallen for r in runs])),
                success_labels=float(np.mean([r.label == "success" for r in labelled])) if labelled else None,
                labelled=len(labelled),
                robustness=float(np.mean(shares)) if shares else None,
                assessed=len(shares),
                method=method,
                success=share("result"),
                assessed_success=len(judged),
                kept_ratio=mean_of(lambda r: r.kept_ratio),
                stand_joint_err=mean_of(lambda r: _verdicts(r)["stand_still"]["joint_error"]),
                stand_success=share("stand_still"),
                hold0_success=share("hold_frame0"),
                fit_success=share("fit") if all("fit" in _verdicts(r) for r in judged) else None,
                label_agreement=float(np.mean([(r.label == "success") == r.success for r in agree])) if agree else None,
                mpjpe_mm=mean_of(lambda r: _verdicts(r)["result"]["mpjpe_mm"]),
                wall_s=float(np.mean([r.wall_s for r in runs if r.wall_s is not None]))
                if any(r.wall_s for r in runs)
                else None,
                robot=robot,
                cross_checked=len(both),
                margin=mean_of(lambda r: r.margin_share),
                stands_on_both=float(np.mean([not r.fallen_extended and all(c["stands"] for c in o) for r, o in both]))
                if both
                else None,
                success_on_both=float(np.mean([bool(r.success) and all(c["success"] for c in o) for r, o in both]))
                if both
                else None,
            )
        )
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
    return summarise(
        store.list_runs(),
        robust_of=_robust_labels(store),
        assessments=stored_assessments(store),
        cross=stored_cross_checks(store),
    )


def best_at(evals: np.ndarray, best: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """``best`` (per generation, at ``evals`` evaluations) at each evaluation count of ``grid``: the value of the
    last generation at or before it (the first one's before it)."""
    i = np.searchsorted(evals, grid, side="right") - 1
    return best[np.clip(i, 0, len(best) - 1)]


def learning_curves(store: RunStore, *, robot: str | None = None) -> dict[tuple[str, str, int, str], list[Curve]]:
    """Per (motion, basis, N, robust): one curve per algorithm (and method and robot), on the evaluation counts all
    its runs reached (``robot``: only that robot's runs)."""
    figs: dict[tuple[str, str, int, str], list[Curve]] = {}
    records = [r for r in store.list_runs() if robot is None or r.config.robot == robot]
    methods = {r.config.method() for r in records}
    robots = {r.config.robot for r in records}
    for (motion, basis, n, algo, robust, method, robot), runs in group_runs(records, _robust_labels(store)).items():
        hist = [store.generations(r.id) for r in runs]
        hist = [h for h in hist if h]
        if not hist:
            continue
        last = min(h[-1].evaluations for h in hist)
        grid = np.unique(np.concatenate([[g.evaluations for g in h if g.evaluations <= last] for h in hist]))
        ys = np.stack(
            [best_at(np.array([g.evaluations for g in h]), np.array([g.best for g in h]), grid) for h in hist]
        )
        label = algo if len(methods) == 1 else f"{algo} {method}"
        label = label if len(robots) == 1 else f"{label} {robot}"
        figs.setdefault((motion, basis, n, robust), []).append(
            Curve(label, grid, ys.mean(axis=0), ys.std(axis=0), len(hist))
        )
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
        ax.errorbar(
            c.evaluations,
            c.mean,
            yerr=c.std,
            label=f"{c.algorithm} ({c.runs} runs)",
            capsize=2,
            errorevery=max(1, len(c.evaluations) // 12),
            linewidth=1.4,
        )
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


def _f3(v: float | None) -> str:
    return "-" if v is None else f"{v:.3f}"


def _markdown(rows: list[GroupRow], figs: dict[tuple[str, str, int, str], list[Path]], store: RunStore) -> str:
    lines = [
        "# Experiment report",
        "",
        f"Store: `{store.root}`; {sum(r.runs for r in rows)} finished runs.",
        "",
        "Errors in rad^2 (best error per run: min / mean / std over runs; torso and joint: means).",
        "*success*: share of runs whose best motion passes the success test (`optim.success`: no fall through",
        "settle, motion, hold and 2 s more; joint error <= 0.35 x stand-still's; the moving leg keeps >= 65 % of",
        "its hip and knee ranges and >= 50 % of its lift); *fall-only*: share whose best motion does not fall in",
        "motion + hold (the old flag); *kept*: mean joint error / stand-still joint error; *stand-still*: that",
        "baseline's joint error; *baselines*: share of runs in which stand-still / hold-frame-0 / the least-squares",
        "fit pass the same test (a result is only a result where these are 0 %); *labels*: share labelled",
        "success among the labelled runs, and the share of those labels the test agrees with; *paper*: the",
        "paper's own Table 1/2 figures for that cell (evals, avg err, joint err, success judged by a person).",
        "*robot*: the robot profile the runs were stabilised on (`sim.robots`); *on both*: of the runs replayed on",
        "the other robot too (`nao-workbench robustness RUN_ID --on ROBOT`), the share that stands on both robots /",
        "passes the success test on both (and how many were replayed). *margin*: mean share of the success test's",
        "perturbed replays (real-robot sizes, `sim.perturb`) that stand and keep the motion; success needs 96 % (48 of 50).",
        "",
    ]
    head = (
        "| motion | algorithm | robust opt. | method | robot | runs | evals | min. err. | avg. err. | stddev | torso err. | "
        "joint err. | success | margin | fall-only | kept | stand-still | baselines | MPJPE mm | labels | on both: stands / success |"
        " paper: evals / avg / joint / success |"
    )
    sep = "|" + "---|" * 22
    for basis, n in sorted({(r.basis, r.N) for r in rows}):
        table = {("polynomial", 5): "Table 1: ", ("sigmoid", 8): "Table 2: "}.get((basis, n), "")
        lines += [f"## {table}{basis} basis, N = {n}", "", head, sep]
        paper = PAPER_TABLES.get((basis, n), {})
        for r in (r for r in rows if (r.basis, r.N) == (basis, n)):
            lab = "-"
            if r.labelled:
                lab = f"{_pct(r.success_labels)} ({r.labelled})" + (
                    "" if r.label_agreement is None else f", agree {_pct(r.label_agreement)}"
                )
            base = (
                "-"
                if r.stand_success is None
                else f"{_pct(r.stand_success)} / {_pct(r.hold0_success)} / {_pct(r.fit_success)}"
            )
            pp = paper.get((r.motion, r.algorithm))
            ptxt = "-" if pp is None else f"{pp[0]} / {pp[2]:.3f} / {pp[5]:.3f} / {100 * pp[6]:.0f}%"
            succ = (
                "-"
                if r.success is None
                else _pct(r.success) + ("" if r.assessed_success == r.runs else f" ({r.assessed_success})")
            )
            both = (
                "-"
                if not r.cross_checked
                else f"{_pct(r.stands_on_both)} / {_pct(r.success_on_both)} ({r.cross_checked})"
            )
            lines.append(
                f"| {r.motion} | {r.algorithm} | {r.robust} | {r.method} | {r.robot} | {r.runs} | {r.evals:.0f} | "
                f"{r.min_err:.3f} | {r.avg_err:.3f} | {r.std:.3f} | {r.torso_err:.3f} | {r.joint_err:.3f} | "
                f"{succ} | {'-' if r.margin is None else _pct(r.margin)} | {_pct(r.success_auto)} | {_f3(r.kept_ratio)} | {_f3(r.stand_joint_err)} | {base} | "
                f"{'-' if r.mpjpe_mm is None else f'{r.mpjpe_mm:.0f}'} | {lab} | {both} | {ptxt} |"
            )
        lines.append("")
        for (motion, b, nn, robust), paths in figs.items():
            if (b, nn) != (basis, n):
                continue
            png, svg = paths
            cap = f"{motion}, {basis} N = {n}" + ("" if robust == "-" else f", robust {robust}")
            lines += [
                f"![learning curves: {cap}]({png.name})",
                "",
                f"Learning curves, {cap}: mean and std over seeds of the best error ([SVG]({svg.name})).",
                "",
            ]
    rob = [r for r in rows if r.assessed]
    if rob:
        lines += [
            "## Robustness",
            "",
            "| motion | robot | basis | N | algorithm | method | robust share (assessed runs) |",
            "|---|---|---|---|---|---|---|",
        ]
        lines += [
            f"| {r.motion} | {r.robot} | {r.basis} | {r.N} | {r.algorithm} | {r.method} | {_pct(r.robustness)}"
            f" ({r.assessed}) |"
            for r in rob
        ]
        lines.append("")
    return "\n".join(lines) + "\n"


def _cell(v: object) -> object:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return " ".join(map(str, v)) if isinstance(v, tuple) else v


def _write_csv(path: Path, columns: Sequence[str], rows: Iterable[Any]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for r in rows:
            w.writerow([_cell(v) for v in asdict(r).values()])


def write_report(
    store: RunStore, out_dir: str | Path, *, robot: str | None = None, league: Sequence[str | Path] = ()
) -> ReportFiles:
    """Write ``summary.md``, ``table.csv``, ``summary.json`` and the curve figures into ``out_dir``
    (``robot``: only the runs stabilised on that robot profile; default all, grouped by robot). League runs
    (Booster T1 / K1) of the store's ``league/`` folder, and of the folders ``league``, get their own section and
    ``league.csv``."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise WorkbenchError(f"{out}: cannot create the report folder: {e.strerror or e}") from None
    rows = [r for r in table_rows(store) if robot is None or r.robot == robot]
    records, problems = list_league_runs(league_dir(store.root), *league)
    lrows = league_rows(records, robot=robot)
    if not rows and not lrows:
        on = "" if robot is None else f" on robot {robot}"
        raise WorkbenchError(f"no finished runs{on} in the store {store.root}; nothing to report")
    figs = {k: _plot(k, c, out) for k, c in learning_curves(store, robot=robot).items()}
    table = out / "table.csv"
    _write_csv(table, COLUMNS, rows)
    league_csv = out / "league.csv"
    if lrows:
        _write_csv(league_csv, LEAGUE_COLUMNS, lrows)
    else:
        league_csv.unlink(missing_ok=True)  # a former report's, not this one's
    summary = out / "summary.md"
    text = _markdown(rows, figs, store) if rows else "# Experiment report\n\n"
    summary.write_text(text + "\n".join(league_markdown(lrows, problems)), encoding="utf-8")
    js = out / "summary.json"

    def clean(v: object) -> object:
        return None if isinstance(v, float) and not math.isfinite(v) else v

    js.write_text(
        json.dumps(
            {
                "rows": [{k: clean(v) for k, v in asdict(r).items()} for r in rows],
                "league": [{k: clean(v) for k, v in asdict(r).items()} for r in lrows],
                "figures": [str(p.name) for ps in figs.values() for p in ps],
            },
            indent=1,
        )
    )
    return ReportFiles(summary, table, js, tuple(p for ps in figs.values() for p in ps), league_csv if lrows else None)
