"""Basis-form export (``basis``, JSON): the motion as basis functions and their parameters, and its reader.

The paper's linear basis model (§3.1): per joint ``angle(x) = sum_i p[i] * phi_i(x)`` with
``phi_0 = 1`` and either polynomials ``phi_i(x) = x**i`` or sigmoids
``phi_i(x) = sigma((x - mu_i) / s)``, ``sigma(a) = 1 / (1 + exp(-a))``. For frame k of T,
``x = 2 k / (T - 1) - 1`` (``basis_input = "normalised"``, as :mod:`optim.basis` fits it) or
``x = k`` (``"frame"``, the paper's raw frame number). Joints without
parameters (not optimised) carry their dense 50 Hz trace instead. The file holds the formula as
text and as a Python expression, and a self-check: a few (joint, frame, x, angle) samples
computed from the formula, so whoever re-implements it can test their code.

The file also holds the exported motion itself (``trajectory``: every joint at 50 Hz), which
:func:`read_basis` returns, so a replay of the file is the replay of the motion bit for bit. The
formula cannot promise that: its last bits depend on the machine's ``tanh``/``exp`` and matrix
products, and a run's commanded motion need not be the formula at all (a residual run commands
the capture plus the basis change, a coupled joint commands its leader's trace); how far the
formula is from the motion is in ``max_abs_difference_to_motion_rad`` (to 1e-10 rad). The numbers
a reader turns into the motion (parameters, ``mu``, ``s``, traces, trajectory) are written as the
float64 itself (JSON floats read back exactly); the self-check samples carry 12 significant digits.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from nao_workbench.export._common import EXPORT_FPS, json_text, motion_summary, resample, rounded
from nao_workbench.export.config import ExportCfg
from nao_workbench.export.errors import ExportError, ExportWarning
from nao_workbench.export.info import BASIS_INPUTS, ExportInfo
from nao_workbench.optim.basis import BASIS_KINDS, BasisError, basis_functions
from nao_workbench.sim.joints import JOINT_NAMES
from nao_workbench.sim.motion import Motion
from nao_workbench.sim.robots import robot as robot_profile

__all__ = ["render_basis", "read_basis", "basis_matrix", "basis_input", "BASIS_TAG", "FORMULAS", "TRAJECTORY_NOTE"]

BASIS_TAG = "nao-motion-workbench/basis"

FORMULAS: dict[str, dict[str, str]] = {
    "polynomial": {
        "text": "angle(x) = sum_{i=0}^{N-1} p[i] * x^i",
        "python": "sum(p[i] * x ** i for i in range(N))",
    },
    "sigmoid": {
        "text": "angle(x) = p[0] + sum_{i=1}^{N-1} p[i] * sigma((x - mu[i-1]) / s),  sigma(a) = 1 / (1 + exp(-a))",
        "python": "p[0] + sum(p[i] / (1 + math.exp(-(x - mu[i - 1]) / s)) for i in range(1, N))",
    },
}
"""Formula per basis kind as text and as a Python expression in ``p``, ``x``, ``N``, ``mu``, ``s``."""

_INPUT_TEXT = {
    "normalised": (
        "x = 2 k / (frames - 1) - 1 in [-1, 1], k the frame index 0 .. frames-1 at rate_hz (x = 0 if frames = 1)"
    ),
    "frame": "x = k, the frame index 0 .. frames-1 at rate_hz (time t = k / rate_hz s)",
}
TRAJECTORY_NOTE = (
    "the exported motion: every joint at rate_hz, rad, each number the float64 itself; a replay uses it "
    "(read_basis), the formula reproduces it to max_abs_difference_to_motion_rad"
)
_AGREEMENT_TOLERANCE = 1e-6  # rad: above this the parameters do not reproduce the exported motion


def basis_input(num_frames: int, kind: str) -> np.ndarray:
    """(T,) basis input x for frames 0..T-1; ``kind`` one of :data:`BASIS_INPUTS`."""
    k = np.arange(num_frames, dtype=float)
    if kind == "frame":
        return k
    if kind == "normalised":
        return 2.0 * k / (num_frames - 1) - 1.0 if num_frames > 1 else np.zeros(num_frames)
    raise ExportError(f"unknown basis input {kind!r}; valid: {', '.join(BASIS_INPUTS)}")


def basis_matrix(
    kind: str, n: int, x: np.ndarray, *, mu: tuple[float, ...] | None = None, s: float | None = None
) -> np.ndarray:
    """(len(x), N) basis functions phi_0..phi_{N-1} at x (``mu``: N - 1 sigmoid centres, ``s``: scale).

    The one implementation is :func:`optim.basis.basis_functions`; an exported sigmoid basis names its centres and scale.
    """
    if kind == "sigmoid" and (mu is None or s is None):
        raise ExportError(f"sigmoid basis needs N - 1 = {n - 1} centres mu and a scale s > 0")
    try:
        return basis_functions(kind, n, x, centres=mu, scale=s)
    except BasisError as e:
        raise ExportError(str(e)) from None


def _require_basis(info: ExportInfo | None) -> ExportInfo:
    if info is None or info.basis is None or info.n_basis is None or not info.parameters:
        raise ExportError(
            "the basis export needs run metadata with the basis: ExportInfo.basis (one of "
            f"{', '.join(BASIS_KINDS)}), n_basis and parameters (and basis_mu, basis_s for sigmoid)"
        )
    if info.basis == "sigmoid" and (info.basis_mu is None or info.basis_s is None):
        raise ExportError("the sigmoid basis export needs ExportInfo.basis_mu (N - 1 centres) and basis_s")
    return info


def _sig(v: float) -> float:
    """A self-check number: 12 significant digits (its tolerance is 1e-9; the formula's last bits vary by machine)."""
    return float(f"{v:.12g}")


def render_basis(motion: Motion, info: ExportInfo | None, cfg: ExportCfg) -> dict[str, str]:
    """The basis JSON text (key "" = the output path); warns if the parameters do not reproduce the motion."""
    del cfg  # no settings
    info = _require_basis(info)
    m = resample(motion, EXPORT_FPS)
    n, kind = info.n_basis, info.basis
    assert n is not None and kind is not None
    x = basis_input(m.num_frames, info.basis_input)
    phi = basis_matrix(kind, n, x, mu=info.basis_mu, s=info.basis_s)
    agreement: dict[str, float] = {}
    self_check: list[dict[str, Any]] = []
    sample_frames = sorted({0, m.num_frames // 2, m.num_frames - 1})
    for name, p in info.parameters.items():
        values = phi @ np.asarray(p)
        agreement[name] = rounded(float(np.max(np.abs(values - m.joint(name)))), 10)
        for k in sample_frames:
            self_check.append({"joint": name, "frame": k, "x": _sig(x[k]), "angle_rad": _sig(values[k])})
    off = {n_: v for n_, v in agreement.items() if v > _AGREEMENT_TOLERANCE}
    if off:
        parts = ", ".join(f"{n_} {math.degrees(v):.4f} deg" for n_, v in off.items())
        warnings.warn(
            ExportWarning(
                f"the basis parameters do not reproduce the exported motion (largest difference): {parts}; "
                "the file's trajectory holds the motion itself"
            ),
            stacklevel=3,
        )
    traces = {name: m.joint(name).tolist() for name in JOINT_NAMES if name not in info.parameters}
    profile = robot_profile(info.robot)  # the robot the motion was stabilised on (unknown: the default, SimSpark)
    lo, hi = profile.lower_limits(), profile.upper_limits()
    doc = {
        "format": BASIS_TAG,
        "version": 1,
        "convention": "NAOqi joint names and signs",
        "units": {"angles": "rad", "x": "see 'x'", "mu, s": "unit of x"},
        "motion": motion_summary(m),
        "rate_hz": m.fps,
        "frames": m.num_frames,
        "basis": {
            "kind": kind,
            "N": n,
            "mu": list(info.basis_mu) if kind == "sigmoid" and info.basis_mu is not None else None,
            "s": info.basis_s if kind == "sigmoid" else None,
            "input": info.basis_input,
        },
        "formula": FORMULAS[kind]["text"],
        "python": FORMULAS[kind]["python"],
        "x": _INPUT_TEXT[info.basis_input],
        "parameters": {name: list(p) for name, p in info.parameters.items()},
        "traces": traces,
        "traces_note": "joints without parameters: dense trace at rate_hz, rad",
        "self_check": self_check,
        "self_check_tolerance_rad": 1e-9,
        "max_abs_difference_to_motion_rad": agreement,
        "joint_ranges_rad": {name: [float(lo[j]), float(hi[j])] for j, name in enumerate(JOINT_NAMES)},
        "joint_ranges_note": f"ranges of the {profile.name} robot profile (NAOqi signs); the basis itself is unbounded",
        "trajectory": {name: m.joint(name).tolist() for name in JOINT_NAMES},
        "trajectory_note": TRAJECTORY_NOTE,
        "run": info.to_dict(),
    }
    return {"": json_text(doc)}


def read_basis(path: str | os.PathLike[str], *, formula: bool = False) -> Motion:
    """The motion of a basis JSON file: its ``trajectory`` (exact), or with ``formula`` (or a file without
    one) the motion regenerated from the formula for parameterised joints and the traces for the rest."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise ExportError(f"{path}: cannot read basis file: {e.strerror or e}") from None
    except ValueError as e:
        raise ExportError(f"{path}: not JSON: {e}") from None
    if not isinstance(doc, dict) or doc.get("format") != BASIS_TAG:
        raise ExportError(f"{path}: not a basis export (format tag must be {BASIS_TAG!r})")
    try:
        b, frames, fps = doc["basis"], int(doc["frames"]), float(doc["rate_hz"])
        params, traces = doc["parameters"], doc["traces"]
        x = basis_input(frames, b["input"])
        mu = tuple(b["mu"]) if b.get("mu") is not None else None
        phi = basis_matrix(b["kind"], int(b["N"]), x, mu=mu, s=b.get("s"))
    except (KeyError, TypeError, ValueError) as e:
        raise ExportError(f"{path}: basis file is missing or has a bad field: {e}") from None
    motion_name = (doc.get("motion") or {}).get("name", path.stem)
    run = doc.get("run")
    meta = {  # the balance law the angles play with and its reference (sim.feedback)
        k: run[k] for k in ("feedback", "feedback_reference") if isinstance(run, dict) and run.get(k) is not None
    }
    trajectory = doc.get("trajectory")
    if trajectory is not None and not formula:
        return Motion(
            angles=_trajectory(trajectory, frames, path), fps=fps, name=motion_name, source=str(path), meta=meta
        )
    missing = [n for n in JOINT_NAMES if n not in params and n not in traces]
    if missing:
        raise ExportError(f"{path}: joints with neither parameters nor a trace: {', '.join(missing)}")
    angles = np.empty((frames, len(JOINT_NAMES)))
    for j, name in enumerate(JOINT_NAMES):
        if name in params:
            angles[:, j] = phi @ np.asarray(params[name], dtype=float)
        else:
            trace = np.asarray(traces[name], dtype=float)
            if trace.shape != (frames,):
                raise ExportError(f"{path}: trace of {name} has {trace.size} values, expected {frames}")
            angles[:, j] = trace
    return Motion(angles=angles, fps=fps, name=motion_name, source=str(path), meta=meta)


def _trajectory(trajectory: Any, frames: int, path: Path) -> np.ndarray:
    """(frames, 22) angles of a basis file's ``trajectory`` (joint name -> values)."""
    if not isinstance(trajectory, dict) or sorted(trajectory) != sorted(JOINT_NAMES):
        raise ExportError(f"{path}: trajectory must hold the 22 joints {', '.join(JOINT_NAMES)}")
    try:
        angles = np.ascontiguousarray(np.array([trajectory[n] for n in JOINT_NAMES], dtype=float).T)
    except (TypeError, ValueError) as e:
        raise ExportError(f"{path}: trajectory values must be numbers: {e}") from None
    if angles.shape != (frames, len(JOINT_NAMES)):
        raise ExportError(f"{path}: trajectory must have {frames} values per joint")
    return angles
