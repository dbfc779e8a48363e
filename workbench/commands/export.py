"""``nao-workbench export``: write a motion (project file or optimisation run) in another format.

``nao-workbench export RUN_ID_OR_MOTION --format FORMAT -o OUT [--force] [--store DIR]``.
Warnings (unlabelled or failed run, clamped angles, ...) go to stderr as
``nao-workbench: warning: ...``; the written paths go to stdout.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from optim.exporting import export_info_from_record
from optim.store import RunStore, StoreError, default_store_dir
from sim.errors import WorkbenchError
from sim.export import (
    EXPORT_FORMATS,
    ExportCfg,
    ExportError,
    ExportInfo,
    ExportWarning,
    KeyframeCfg,
    export_motion,
    output_paths,
)
from sim.motion import Motion
from sim.outputs import check_output_paths

__all__ = [
    "add_parser",
    "run",
    "resolve_export_source",
    "info_from_motion_meta",
    "EXPORT_INFO_KEY",
]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the ``export`` subcommand."""
    formats = "\n".join(f"  {f.name:<9} {f.description}" for f in EXPORT_FORMATS.values())
    p = subparsers.add_parser(
        "export",
        help="write a motion for NAOqi, SimSpark teams (UT .skl, FC Portugal), CSV or as its basis",
        description="Export a project motion file (.npz) or the best motion of a run.\n\nformats:\n" + formats,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("source", metavar="RUN_ID_OR_MOTION", help="a motion file (.npz) or a run id of the run store")
    p.add_argument("--format", "-f", required=True, metavar="FORMAT", help=f"one of: {', '.join(EXPORT_FORMATS)}")
    p.add_argument(
        "-o", "--output", required=True, type=Path, metavar="OUT", help="output file (csv also writes OUT.json)"
    )
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.add_argument(
        "--store",
        type=Path,
        default=None,
        metavar="DIR",
        help="run store folder (default $NAO_WORKBENCH_STORE or ~/.local/share/nao-workbench/store)",
    )
    p.add_argument(
        "--max-error-deg",
        type=float,
        default=KeyframeCfg().max_error_deg,
        metavar="DEG",
        help="keyframe reduction bound for naoqi/naoqi-py, deg (default %(default)s)",
    )
    return p


EXPORT_INFO_KEY = "export_info"
"""Key of a motion's ``meta`` that may hold :class:`ExportInfo` fields (a motion file carrying its run metadata)."""


def info_from_motion_meta(meta: Mapping[str, Any]) -> ExportInfo | None:
    """Run metadata stored in a motion file: ``meta["export_info"]`` holding :class:`ExportInfo` fields, else None."""
    run_meta = meta.get(EXPORT_INFO_KEY)
    if run_meta is None:
        return None
    if not isinstance(run_meta, Mapping):
        raise ExportError(
            f"motion meta {EXPORT_INFO_KEY!r} must be a mapping of ExportInfo fields, got {type(run_meta).__name__}"
        )
    return ExportInfo.from_dict(run_meta, strict=False)


def _looks_like_path(arg: str) -> bool:
    return arg.endswith(".npz") or "/" in arg or "\\" in arg


def _open_store(store_dir: str | Path | None, what: str) -> RunStore:
    root = Path(store_dir) if store_dir is not None else default_store_dir()
    if not (root / "runs.sqlite").is_file():  # do not create a store as a side effect of an export
        raise ExportError(f"{what}: there is no run store at {root} (use --store DIR)")
    return RunStore(root)


def _stored_info(run_id: str, store_dir: str | Path | None) -> ExportInfo | None:
    """Metadata of ``run_id`` if a store holds it, else None (a motion file copied out of its store)."""
    try:
        return export_info_from_record(_open_store(store_dir, run_id).get_run(run_id))
    except WorkbenchError:
        return None


def resolve_export_source(arg: str, store_dir: str | Path | None) -> tuple[Motion, ExportInfo | None]:
    """The motion (and its run metadata, if known) that ``arg`` names.

    ``arg`` is a motion file if it exists as a file, ends with ``.npz`` or contains a path
    separator; otherwise a run id, whose best motion and record come from the run store at
    ``store_dir`` (None: the default store). A motion file's metadata is the store's record of
    its ``meta["run_id"]`` if the store holds that run, else ``meta["export_info"]``
    (:class:`ExportInfo` fields), else None.

    Raises:
        ExportError: the file, the store or the run does not exist, or the run has no best motion yet.
    """
    path = Path(arg)
    if path.is_file():
        motion = Motion.load(path)
        run_id = motion.meta.get("run_id")
        info = _stored_info(run_id, store_dir) if isinstance(run_id, str) else None
        return motion, info or info_from_motion_meta(motion.meta)
    if path.is_dir():
        raise ExportError(f"{arg} is a folder; give a motion file (.npz) or a run id")
    if _looks_like_path(arg):
        raise ExportError(f"motion file not found: {arg}")
    store = _open_store(store_dir, f"{arg!r} is neither a file nor a run id")
    try:
        record = store.get_run(arg)
        motion = store.load_motion(arg, "best")
    except StoreError as e:
        raise ExportError(f"run {arg!r}: {e}") from None
    return motion, export_info_from_record(record)


def run(args: argparse.Namespace) -> int:
    """Run ``export``: resolve the source, export it, report warnings on stderr and the written paths on stdout."""
    motion, info = resolve_export_source(args.source, args.store)
    if Path(args.source).is_file():
        check_output_paths(output_paths(args.format, args.output) if args.format in EXPORT_FORMATS else [args.output],
                           force=args.force, inputs=[args.source], error=ExportError)
    cfg = ExportCfg(keyframes=KeyframeCfg(max_error_deg=args.max_error_deg))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ExportWarning)
        try:
            paths = export_motion(motion, args.format, args.output, info=info, force=args.force, cfg=cfg)
        finally:
            for w in caught:
                if issubclass(w.category, ExportWarning):
                    print(f"nao-workbench: warning: {w.message}", file=sys.stderr)
                else:
                    warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    for p in paths:
        print(p)
    return 0
