"""``nao-workbench map``: a capture file to Nao joint angles (the paper's mapping), as a motion file or CSV.

``nao-workbench map CAPTURE [--start S] [--end S] [--units U] [--smooth HZ] [--sole-parallel]
[--shared-hip-yaw-pitch] -o OUT``

``OUT.npz`` (or any other suffix): the project motion file (:meth:`sim.motion.Motion.save`).
``OUT.csv``: the dense CSV of :mod:`sim.export.dense_csv` (a ``#`` comment line, then the header
``time`` + the 22 NAOqi joint names, radians, 50 Hz, one line per frame) with its JSON sidecar
``OUT.csv.json`` (mapping options, clamp report). The clamp report is also printed.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from mapping.retarget import MappingOptions, format_clamp_report, map_capture
from mapping.skeleton import UNITS
from sim.export import export_motion, output_paths
from sim.outputs import check_output_paths

__all__ = ["add_parser", "run"]


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Register the ``map`` subcommand."""
    p = sub.add_parser(
        "map",
        help="map a capture (BVH, CAD-60, CSV, NPZ) to Nao joint angles at 50 Hz",
        description="Map a human motion capture to the Nao's 22 joint angles (paper section 2) and write a motion file or CSV.",
    )
    p.add_argument("capture", type=Path, metavar="CAPTURE", help="capture file: .bvh, CAD-60 .txt, .csv or .npz")
    p.add_argument("--start", type=float, default=None, metavar="S", help="first time to keep, s in the file's clock")
    p.add_argument("--end", type=float, default=None, metavar="S", help="last time to keep, s in the file's clock")
    p.add_argument(
        "--units", default=None, metavar="U",
        help=f"length unit of the file: {', '.join(UNITS)} or metres per unit (default: detected / the format's)",
    )
    p.add_argument("--smooth", type=float, default=None, metavar="HZ", help="low-pass cut-off before mapping, Hz (Kinect: 6)")
    p.add_argument("--sole-parallel", action="store_true", help="ankles that keep the soles parallel to the ground (default: ankles 0)")
    p.add_argument("--shared-hip-yaw-pitch", action="store_true", help="one HipYawPitch for both legs (the mean), as the real Nao")
    p.add_argument("-o", "--output", required=True, type=Path, metavar="OUT", help="OUT.npz (motion file) or OUT.csv (dense CSV)")
    p.add_argument("--force", action="store_true", help="overwrite existing output files (never the capture itself)")
    return p


def _units(text: str | None) -> str | float | None:
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        return text


def run(args: argparse.Namespace) -> int:
    """Map the capture, write OUT, print the clamp report."""
    out: Path = args.output
    csv = out.suffix.lower() == ".csv"
    check_output_paths(output_paths("csv", out) if csv else [out], force=args.force, inputs=[args.capture])
    options = MappingOptions(sole_parallel=args.sole_parallel, shared_hip_yaw_pitch=args.shared_hip_yaw_pitch)
    motion = map_capture(
        args.capture, start=args.start, end=args.end, options=options, units=_units(args.units), smooth_hz=args.smooth
    )
    if csv:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a mapped capture is no run: the "unlabelled" warning does not apply
            export_motion(motion, "csv", out, info=None, force=args.force)
    else:
        motion.save(out)
    mapping = motion.meta["mapping"]
    print(f"mapped {args.capture}: {motion.num_frames} frames at {motion.fps:g} Hz ({motion.duration:.2f} s) -> {out}")
    print(format_clamp_report(mapping["clamp"], mapping["leg_plane_misfit"]))
    return 0
