"""Summaries of stored runs in the paper's Table 1/2 columns, grouped by (motion, basis, algorithm).

Columns: runs, evals (mean evaluations), min err (lowest best error), avg err (mean best error),
std (population standard deviation of the best errors), torso err and joint err (means of the
best candidates' terms), success (auto): share of runs whose best candidate did not fall, and
success (human): share of the *labelled* runs labelled ``success`` (with the labelled count).
Only runs with a best error (at least one generation) count.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from optim.store import RunRecord

__all__ = ["SummaryRow", "summarise_runs", "run_rows", "ALGORITHM_LABELS"]

ALGORITHM_LABELS = {"cmaes": "CMA-ES", "xnes": "xNES", "xnes+as": "xNES+as", "pso": "PSO"}
"""Display names of the optimisers (as in the paper)."""


@dataclass(frozen=True)
class SummaryRow:
    motion: str
    basis: str
    algorithm: str
    runs: int
    evals: float
    min_err: float
    avg_err: float
    std: float
    torso_err: float
    joint_err: float
    success_auto: float | None
    success_human: float | None
    labelled: int


def summarise_runs(records: Iterable[RunRecord]) -> list[SummaryRow]:
    """One :class:`SummaryRow` per (motion, basis, algorithm) group, sorted by those keys."""
    groups: dict[tuple[str, str, str], list[RunRecord]] = {}
    for r in records:
        if r.best_error is None:
            continue
        key = (r.motion_name, r.config.basis, ALGORITHM_LABELS.get(r.variant, r.variant))
        groups.setdefault(key, []).append(r)
    rows = []
    for key in sorted(groups):
        rs = groups[key]
        best = np.array([r.best_error for r in rs], float)
        torso = np.array([r.torso_error if r.torso_error is not None else np.nan for r in rs], float)
        joint = np.array([r.joint_error if r.joint_error is not None else np.nan for r in rs], float)
        fallen = [r.fallen for r in rs if r.fallen is not None]
        labelled = [r.label for r in rs if r.label is not None]
        rows.append(SummaryRow(
            motion=key[0], basis=key[1], algorithm=key[2], runs=len(rs),
            evals=float(np.mean([r.evaluations for r in rs])), min_err=float(best.min()), avg_err=float(best.mean()),
            std=float(best.std()), torso_err=float(np.nanmean(torso)) if np.isfinite(torso).any() else float("nan"),
            joint_err=float(np.nanmean(joint)) if np.isfinite(joint).any() else float("nan"),
            success_auto=(sum(not f for f in fallen) / len(fallen)) if fallen else None,
            success_human=(labelled.count("success") / len(labelled)) if labelled else None,
            labelled=len(labelled),
        ))
    return rows


def run_rows(records: Iterable[RunRecord]) -> list[dict[str, object]]:
    """One flat dict per run for a results table (configuration, errors, fall flag, label)."""
    out = []
    for r in records:
        out.append({
            "id": r.id, "status": r.status, "motion": r.motion_name, "basis": r.config.basis, "N": r.config.num_params,
            "algorithm": ALGORITHM_LABELS.get(r.variant, r.variant), "popsize": r.config.popsize, "seed": r.config.seed,
            "evals": r.evaluations, "best": r.best_error, "torso": r.torso_error, "joint": r.joint_error,
            "fallen": r.fallen, "label": r.label, "note": r.note,
        })
    return out
