"""Exporters: a `Motion` plus its run metadata to the files other people load.

Formats (registry :data:`EXPORT_FORMATS`):

* ``csv``: dense 50 Hz CSV, NAOqi names and signs, rad, plus a JSON sidecar ``OUT.json``;
* ``naoqi`` / ``naoqi-py``: keyframes for the real NAO's ``ALMotion`` (JSON / runnable script);
* ``skl``: UT Austin Villa skill file; ``fcp``: FC Portugal slot behaviour (SimSpark teams);
* ``basis``: the basis functions and parameters, with a self-check, and the motion itself;
* ``choregraphe``: a Choregraphe behaviour (``.xar``) whose box holds the motion as a timeline of keyframes.

The formats that play on the real Nao (``naoqi``, ``naoqi-py``, ``choregraphe``) respect its limits
(:mod:`export.real_robot`: nominal speeds less a margin, HeadPitch by HeadYaw, one HipYawPitch motor); the exact
formats (``csv``, ``basis``) stay the motion as simulated and, for a motion for ``nao-h25``, warn about what breaks
those limits (the CSV sidecar records it under ``real_robot_check``).

Every number a reader turns back into the motion is written as the float64 itself (the shortest
decimal that reads back identically), so the lossless formats (``csv``, ``basis``) read back to the
exported motion bit for bit and replay as it does; ``naoqi`` is a keyframe reduction within its
stated bound, ``skl`` / ``fcp`` carry the float64 degrees (tests/test_export_replay.py replays each).

Renderers are pure (motion, info, cfg) -> text; :func:`export_motion` checks the output
paths, writes atomically and refuses to overwrite without ``force``. Anything the user should
know (clamping, unlabelled or failed runs, ...) is an :class:`ExportWarning`.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from nao_workbench.export._common import portable_info, portable_motion, resample
from nao_workbench.export.basis import read_basis, render_basis
from nao_workbench.export.choregraphe import read_choregraphe, render_choregraphe
from nao_workbench.export.config import ExportCfg, KeyframeCfg, SimSparkCfg
from nao_workbench.export.dense_csv import read_dense_csv, render_dense_csv
from nao_workbench.export.errors import ExportError, ExportWarning
from nao_workbench.export.fcp import read_fcp, render_fcp
from nao_workbench.export.info import ExportInfo, base_robot_name
from nao_workbench.export.naoqi import read_naoqi, render_naoqi_json, render_naoqi_script
from nao_workbench.export.real_robot import REAL_ROBOTS, check_motion
from nao_workbench.export.skl import read_skl, render_skl
from nao_workbench.sim.files.atomic import atomic_write_bytes
from nao_workbench.sim.files.outputs import check_output_paths
from nao_workbench.sim.motion import Motion

__all__ = [
    "EXPORT_FORMATS",
    "ExportFormat",
    "ExportCfg",
    "KeyframeCfg",
    "SimSparkCfg",
    "ExportInfo",
    "ExportError",
    "ExportWarning",
    "export_motion",
    "output_paths",
    "get_format",
    "read_dense_csv",
    "read_naoqi",
    "read_skl",
    "read_fcp",
    "read_basis",
    "read_choregraphe",
]

Renderer = Callable[[Motion, "ExportInfo | None", ExportCfg], dict[str, str]]


@dataclass(frozen=True)
class ExportFormat:
    """One export format.

    Attributes:
        name: format name used on the command line.
        description: one line for help texts.
        render: pure function (motion, info, cfg) -> {suffix added to the output path: file text}.
        suffixes: the keys ``render`` returns ("" = the output path itself), known before rendering.
        read: reader of the main file back to a `Motion`, or None.
        extension: the main file's usual extension (``".csv"``), for default and download file names.
    """

    name: str
    description: str
    render: Renderer
    suffixes: tuple[str, ...]
    read: Callable[[Path], Motion] | None
    extension: str

    def file_name(self, stem: str) -> str:
        """``stem`` with this format's extension (``kick`` -> ``kick.skl``)."""
        return stem + self.extension


EXPORT_FORMATS: dict[str, ExportFormat] = {
    f.name: f
    for f in (
        ExportFormat(
            "csv",
            "dense 50 Hz CSV (NAOqi names, rad) + JSON sidecar OUT.json",
            render_dense_csv,
            ("", ".json"),
            read_dense_csv,
            ".csv",
        ),
        ExportFormat(
            "naoqi",
            "NAOqi keyframes (names/times/keys) as JSON, real H25 ranges",
            render_naoqi_json,
            ("",),
            read_naoqi,
            ".json",
        ),
        ExportFormat(
            "naoqi-py",
            "runnable Python script for ALMotion.angleInterpolationBezier",
            render_naoqi_script,
            ("",),
            read_naoqi,
            ".py",
        ),
        ExportFormat(
            "skl", "UT Austin Villa skill file (SimSpark effectors, deg)", render_skl, ("",), read_skl, ".skl"
        ),
        ExportFormat(
            "fcp", "FC Portugal slot behaviour XML (FCP indices and signs, deg)", render_fcp, ("",), read_fcp, ".xml"
        ),
        ExportFormat(
            "basis",
            "basis functions + parameters per joint (JSON) with a self-check",
            render_basis,
            ("",),
            read_basis,
            ".json",
        ),
        ExportFormat(
            "choregraphe",
            "Choregraphe behaviour (.xar): a box with the motion as a timeline of keyframes (deg)",
            render_choregraphe,
            ("",),
            read_choregraphe,
            ".xar",
        ),
    )
}
"""Every export format by name."""


def get_format(fmt: str) -> ExportFormat:
    """The format named ``fmt``; raises :class:`ExportError` listing the valid formats."""
    try:
        return EXPORT_FORMATS[fmt]
    except KeyError:
        raise ExportError(f"unknown export format {fmt!r}; valid formats: {', '.join(EXPORT_FORMATS)}") from None


def output_paths(fmt: str, out_path: str | os.PathLike[str]) -> list[Path]:
    """The files an export to ``out_path`` writes (the output path first, then sidecars)."""
    out = Path(out_path)
    return [out.with_name(out.name + s) if s else out for s in get_format(fmt).suffixes]


def _warn_label(info: ExportInfo | None) -> None:
    if info is None or info.label is None:
        run = f"run {info.run_id}" if info is not None and info.run_id else "this motion"
        warnings.warn(ExportWarning(f"{run} has no human label (success/failure): check it before use"), stacklevel=3)
    elif info.label == "failure":
        run = f"run {info.run_id}" if info.run_id else "this motion"
        note = f" (note: {info.note})" if info.note else ""
        warnings.warn(
            ExportWarning(f"{run} is labelled 'failure'{note}: the exported motion may not work"), stacklevel=3
        )
    if info is not None and info.fell:  # whatever its label: a person may have labelled a fallen run success
        run = f"run {info.run_id}" if info.run_id else "this motion"
        warnings.warn(
            ExportWarning(f"{run} already falls in simulation: expect it to fall on the robot too"), stacklevel=3
        )


NAOQI_FORMATS = ("naoqi", "naoqi-py", "choregraphe")
"""Formats for the real Nao (H25 V5): a motion stabilised only on the SimSpark profile is warned about."""
REAL_ROBOT = "nao-h25"
"""The robot profile of the real Nao the NAOqi formats drive."""


def _warn_robot(info: ExportInfo | None) -> None:
    """A NAOqi export of a motion not shown to stand on the H25 profile."""
    run = f"run {info.run_id}" if info is not None and info.run_id else "this motion"
    check = (
        f"optimise it with --robot {REAL_ROBOT}, or check it first with `nao-workbench robustness "
        f"{info.run_id if info is not None and info.run_id else 'RUN_ID'} --on {REAL_ROBOT}`"
    )
    if info is None or info.robot is None:
        warnings.warn(
            ExportWarning(
                f"{run}: it is not known which robot profile it was stabilised on; it was not shown to"
                f" stand on the real Nao's profile ({REAL_ROBOT}): {check}"
            ),
            stacklevel=3,
        )
        return
    on_h25 = info.success_on.get(REAL_ROBOT)
    own = base_robot_name(info.robot)
    if own != REAL_ROBOT and on_h25 is None:
        warnings.warn(
            ExportWarning(
                f"{run} was stabilised only on the {info.robot} profile, not on the real Nao H25 this"
                f" file drives: it may fall on the robot; {check}"
            ),
            stacklevel=3,
        )
    elif on_h25 is False:
        where = "its own" if own == REAL_ROBOT else "the cross-robot"
        warnings.warn(
            ExportWarning(
                f"{run} fails the success test on the {REAL_ROBOT} profile ({where} check): it may fall"
                " or lose the motion on the real robot"
            ),
            stacklevel=3,
        )


EXACT_FORMATS = ("csv", "basis")
"""Formats that carry the motion as simulated, bit for bit: never changed to meet the real robot's limits, only warned."""


def _warn_real_robot_limits(motion: Motion, fmt: str) -> None:
    """An exact export of a motion for the real Nao that breaks its limits: say so, and what plays on the robot."""
    check = check_motion(resample(motion), REAL_ROBOTS[0])
    if not check.ok:
        counts = ", ".join(f"{n} {k}" for k, n in check.counts().items())
        warnings.warn(
            ExportWarning(
                f"the {fmt} export is the motion as simulated and breaks the real Nao's limits ({counts} violations; "
                f"`nao-workbench check FILE --robot {REAL_ROBOTS[0]}` lists them); the naoqi, naoqi-py and choregraphe "
                "exports are conformed to them"
            ),
            stacklevel=3,
        )


def export_motion(
    motion: Motion,
    fmt: str,
    out_path: str | os.PathLike[str],
    *,
    info: ExportInfo | None,
    force: bool = False,
    cfg: ExportCfg | None = None,
) -> list[Path]:
    """Export ``motion`` as ``fmt`` to ``out_path`` (and sidecars); returns the written paths.

    Raises:
        ExportError: unknown format, an output file exists and ``force`` is False, the output
            path is a folder or cannot be written, or the format needs data the motion or
            ``info`` lacks.

    Warns (:class:`ExportWarning`): unlabelled or failed run, clamped angles, speeds above a cap, a NAOqi
    export of a motion not shown to pass the success test on the H25 profile.
    """
    spec = get_format(fmt)
    paths = output_paths(fmt, out_path)
    check_output_paths(paths, force=force, error=ExportError)
    feedback = motion.feedback
    if feedback is not None:  # the law travels in the metadata; the angles alone are its open-loop part
        info = replace(
            info or ExportInfo(),
            feedback=feedback.to_dict(),
            feedback_reference=motion.meta.get("feedback_reference"),
        )
        warnings.warn(
            f"{motion.name}: stabilised with {feedback.describe()}; the {fmt} file holds the open-loop angles,"
            " and the law is in its metadata ('feedback'): played without it, the motion may fall",
            ExportWarning,
            stacklevel=2,
        )
    _warn_label(info)
    if fmt in NAOQI_FORMATS:
        _warn_robot(info)
    elif fmt in EXACT_FORMATS and info is not None and base_robot_name(info.robot) in REAL_ROBOTS:
        _warn_real_robot_limits(motion, fmt)
    # exported files name captures by file name: no folder of this machine travels with them
    texts = spec.render(portable_motion(motion), portable_info(info), cfg or ExportCfg())
    for p, suffix in zip(paths, spec.suffixes):
        try:
            atomic_write_bytes(p, texts[suffix].encode("utf-8"))
        except OSError as e:
            raise ExportError(f"cannot write {p}: {e.strerror or e}") from None
    return paths
