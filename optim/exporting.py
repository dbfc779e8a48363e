"""Exports of stored runs: the run metadata that travels with an exported motion.

One place knows how a :class:`optim.store.RunRecord` becomes :class:`sim.export.ExportInfo`;
the command line and the web app both use it.
"""

from __future__ import annotations

from typing import Any

from optim.store import RunRecord
from sim.export import ExportInfo
from sim.joints import JOINT_NAMES

__all__ = ["export_info_from_record", "segment_of"]


def segment_of(segment: dict[str, Any] | None) -> tuple[float, float] | None:
    """(start, end) of a motion's segment metadata, s: the times its frames cover, else the requested ones."""
    seg = segment or {}
    for lo, hi in (("first_frame_s", "last_frame_s"), ("start", "end")):
        if seg.get(lo) is not None and seg.get(hi) is not None:
            return float(seg[lo]), float(seg[hi])
    return None


def export_info_from_record(record: RunRecord) -> ExportInfo:
    """The :class:`ExportInfo` of a run-store record."""
    basis = record.basis_description or {}
    sigmoid = record.config.basis == "sigmoid" and bool(basis.get("centres"))
    return ExportInfo(
        run_id=record.id,
        source_capture=record.motion_source or None,
        segment=segment_of(record.segment),
        basis=record.config.basis,
        n_basis=record.config.num_params,
        basis_mu=tuple(basis["centres"]) if sigmoid else None,
        basis_s=basis.get("scale") if sigmoid else None,
        basis_input="normalised",  # optim.basis maps frame t of T onto x = 2 t / (T - 1) - 1 for every basis
        parameters=dict(zip(JOINT_NAMES, map(tuple, record.params_table))) if record.params_table else {},
        algorithm=record.config.algorithm,
        variant=record.variant,
        seed=record.config.seed,
        total_error=record.best_error,
        torso_error=record.torso_error,
        joint_error=record.joint_error,
        fell=record.fallen,
        label=record.label,
        note=record.note,
    )
