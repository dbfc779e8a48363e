"""`ExportInfo`: the run metadata that travels with an exported motion."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from types import MappingProxyType
from typing import Any

import numpy as np

from nao_workbench.export.errors import ExportError
from nao_workbench.optim.basis import BASIS_KINDS
from nao_workbench.sim.feedback import BalanceFeedback, FeedbackReference
from nao_workbench.sim.joints import JOINT_NAMES, NUM_JOINTS
from nao_workbench.sim.robots import robot as robot_profile
from nao_workbench.sim.robots import robot_choices, robot_names

__all__ = ["ExportInfo", "LABELS", "BASIS_KINDS", "BASIS_INPUTS", "base_robot_name", "is_robot_name"]

LABELS: tuple[str, ...] = ("success", "failure")
"""Human labels of a run; ``None`` means unlabelled."""

BASIS_INPUTS: tuple[str, ...] = ("normalised", "frame")
"""What the basis input ``x`` is for frame k of T: ``"normalised"`` = 2 k / (T - 1) - 1 in [-1, 1]
(the project's :mod:`optim.basis`), ``"frame"`` = k (the paper's raw frame number)."""


def _opt_float(name: str, value: Any) -> float | None:
    if value is None:
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ExportError(f"ExportInfo.{name} must be a number or None, got {value!r}") from None
    if not math.isfinite(v):
        raise ExportError(f"ExportInfo.{name} must be finite, got {v}")
    return v


def _choice(name: str, value: Any, valid: tuple[str, ...]) -> str | None:
    if value is None:
        return None
    if value not in valid:
        raise ExportError(f"ExportInfo.{name} {value!r} is not valid; valid values: {', '.join(valid)} (or None)")
    return str(value)


def is_robot_name(name: Any) -> bool:
    """A robot profile name (:func:`sim.robots.robot`: ``NAME`` or ``NAME:VARIANT``)."""
    if not isinstance(name, str):
        return False
    try:
        robot_profile(name)
    except ValueError:
        return False
    return True


def base_robot_name(name: str | None) -> str | None:
    """The robot of a profile name without its servo variant (``nao-h25`` for ``nao-h25:hulks``)."""
    return None if name is None else name.split(":", 1)[0]


@dataclass(frozen=True)
class ExportInfo:
    """Run metadata written beside (or into) an export. Every field is optional.

    Attributes:
        run_id: id of the optimisation run in the run store.
        source_capture: capture file (or id) the motion was mapped from.
        segment: (start, end) of the used part of the capture, s.
        basis: basis family, one of :data:`BASIS_KINDS`.
        n_basis: N, parameters per joint (including the constant term ``phi_0 = 1``).
        basis_mu: sigmoid centres ``mu_1 .. mu_{N-1}`` (N - 1 values, unit of ``x``).
        basis_s: sigmoid scale s (unit of ``x``).
        basis_input: what ``x`` is, one of :data:`BASIS_INPUTS`.
        parameters: per joint (NAOqi name) the N basis parameters, rad; all 22 joints or the
            optimised subset. A (22, N) array is accepted and keyed by :data:`sim.joints.JOINT_NAMES`.
        algorithm: optimiser ("cma-es", "xnes", "pso", ...).
        variant: optimiser variant (e.g. "adaptation-sampling").
        seed: random seed of the run.
        total_error, torso_error, joint_error: fitness components as the optimiser reports them.
        fell: whether the robot fell in the final evaluation.
        label: human label, one of :data:`LABELS`, or None (unlabelled).
        note: free-text human note.
        model_id: id or hash of the robot model the run was simulated with.
        robot: the robot profile (:mod:`sim.robots`) the motion was stabilised on, or None (unknown).
        success_on: per robot profile, whether the motion passes the success test there (its own
            robot's test and the cross-robot checks, :mod:`optim.experiments.cross_robot`).
        margin_share: share of the success test's perturbed replays (real-robot sizes) that stand and
            keep the motion, on the run's own robot; None where the margin test was not run.
        feedback: the balance feedback the motion was stabilised with and plays with
            (:meth:`sim.feedback.BalanceFeedback.to_dict`: gains, low-pass, cap in rad), or None: open loop.
            Its angles alone are the open-loop part of a closed-loop motion.
        feedback_reference: what the law holds the robot to, per 20 ms frame from the motion's first
            (:meth:`sim.feedback.FeedbackReference.to_dict`: torso roll and pitch, rad; torso rate, rad/s).
    """

    run_id: str | None = None
    source_capture: str | None = None
    segment: tuple[float, float] | None = None
    basis: str | None = None
    n_basis: int | None = None
    basis_mu: tuple[float, ...] | None = None
    basis_s: float | None = None
    basis_input: str = "normalised"
    parameters: Mapping[str, tuple[float, ...]] = field(default_factory=dict)
    algorithm: str | None = None
    variant: str | None = None
    seed: int | None = None
    total_error: float | None = None
    torso_error: float | None = None
    joint_error: float | None = None
    fell: bool | None = None
    label: str | None = None
    note: str = ""
    model_id: str | None = None
    robot: str | None = None
    success_on: Mapping[str, bool] = field(default_factory=dict)
    margin_share: float | None = None
    feedback: Mapping[str, float] | None = None
    feedback_reference: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        _choice("label", self.label, LABELS)
        _choice("basis", self.basis, BASIS_KINDS)
        if self.basis_input not in BASIS_INPUTS:
            raise ExportError(
                f"ExportInfo.basis_input {self.basis_input!r} is not valid; valid values: {', '.join(BASIS_INPUTS)}"
            )
        if self.segment is not None:
            seg = tuple(_opt_float("segment", v) for v in self.segment)
            if len(seg) != 2:
                raise ExportError(f"ExportInfo.segment must be (start_s, end_s), got {self.segment!r}")
            self._set("segment", seg)
        for name in ("basis_s", "total_error", "torso_error", "joint_error", "margin_share"):
            self._set(name, _opt_float(name, getattr(self, name)))
        if self.basis_s is not None and self.basis_s <= 0:
            raise ExportError(f"ExportInfo.basis_s must be > 0, got {self.basis_s}")
        if self.n_basis is not None:
            if int(self.n_basis) != self.n_basis or self.n_basis < 1:
                raise ExportError(f"ExportInfo.n_basis must be a positive integer, got {self.n_basis!r}")
            self._set("n_basis", int(self.n_basis))
        if self.seed is not None:
            self._set("seed", int(self.seed))
        if self.fell is not None:
            self._set("fell", bool(self.fell))
        if self.basis_mu is not None:
            self._set("basis_mu", tuple(float(v) for v in self.basis_mu))
            if not all(math.isfinite(v) for v in self.basis_mu):
                raise ExportError("ExportInfo.basis_mu must be finite")
        self._set("parameters", MappingProxyType(self._normalised_parameters()))
        if self.robot is not None and not is_robot_name(self.robot):
            raise ExportError(
                f"ExportInfo.robot {self.robot!r} is not valid; valid values: {', '.join(robot_choices())}"
                " or ROBOT:variant-file.toml (or None)"
            )
        bad = sorted(r for r in self.success_on if not is_robot_name(r))
        if bad:
            raise ExportError(
                f"ExportInfo.success_on: unknown robot(s) {', '.join(bad)}; valid robots: {', '.join(robot_names())}"
                f" (servo variants: {', '.join(robot_choices()[len(robot_names()) :])})"
            )
        self._set("success_on", MappingProxyType({k: bool(v) for k, v in self.success_on.items()}))
        if self.feedback is not None:
            try:
                fb = BalanceFeedback.from_dict(dict(self.feedback))
            except (TypeError, ValueError) as e:
                raise ExportError(f"ExportInfo.feedback: {e}") from None
            assert fb is not None
            self._set("feedback", MappingProxyType(fb.to_dict()))
        if self.feedback_reference is not None:
            try:
                ref = FeedbackReference.from_dict(dict(self.feedback_reference))
            except (TypeError, ValueError) as e:
                raise ExportError(f"ExportInfo.feedback_reference: {e}") from None
            assert ref is not None
            self._set("feedback_reference", MappingProxyType(ref.to_dict()))
        mu, n = self.basis_mu, self.n_basis
        if self.basis == "sigmoid" and n is not None and mu is not None and len(mu) != n - 1:
            raise ExportError(
                f"ExportInfo.basis_mu must hold N - 1 = {n - 1} sigmoid centres (mu_1 .. mu_N-1; "
                f"phi_0 = 1 has none), got {len(mu)}"
            )

    def _set(self, name: str, value: Any) -> None:
        """Normalise a field of the frozen instance during ``__post_init__``."""
        object.__setattr__(self, name, value)

    def _normalised_parameters(self) -> dict[str, tuple[float, ...]]:
        p = self.parameters
        if isinstance(p, np.ndarray) or (isinstance(p, Sequence) and not isinstance(p, str)):
            arr = np.asarray(p, dtype=float)
            if arr.ndim != 2 or arr.shape[0] != NUM_JOINTS:
                raise ExportError(
                    f"ExportInfo.parameters as an array must have shape ({NUM_JOINTS}, N), got {arr.shape}"
                )
            p = {name: arr[i] for i, name in enumerate(JOINT_NAMES)}
        out: dict[str, tuple[float, ...]] = {}
        for name, values in dict(p).items():
            if name not in JOINT_NAMES:
                raise ExportError(
                    f"ExportInfo.parameters: unknown joint {name!r}; valid joints: {', '.join(JOINT_NAMES)}"
                )
            vals = tuple(float(v) for v in np.atleast_1d(np.asarray(values, dtype=float)))
            if not all(math.isfinite(v) for v in vals):
                raise ExportError(f"ExportInfo.parameters[{name!r}] contains NaN or inf")
            if self.n_basis is not None and len(vals) != self.n_basis:
                raise ExportError(
                    f"ExportInfo.parameters[{name!r}] has {len(vals)} values, expected N = {self.n_basis}"
                )
            out[name] = vals
        # Keep the project joint order whatever order the caller used.
        return {n: out[n] for n in JOINT_NAMES if n in out}

    # ------------------------------------------------------------------ dict form
    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable dict of every field (parameters as lists, joint order of the project)."""
        d: dict[str, Any] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "parameters":
                v = {k: list(vals) for k, vals in v.items()}
            elif f.name in ("success_on", "feedback", "feedback_reference") and v is not None:
                v = dict(v)
            elif isinstance(v, tuple):
                v = list(v)
            d[f.name] = v
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, strict: bool = True) -> ExportInfo:
        """Build from :meth:`to_dict` output; unknown keys are an error unless ``strict=False`` (then ignored)."""
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown and strict:
            raise ExportError(
                f"unknown ExportInfo field(s) {', '.join(unknown)}; valid fields: {', '.join(sorted(names))}"
            )
        kwargs = {k: v for k, v in data.items() if k in names}
        for k in ("segment", "basis_mu"):
            if kwargs.get(k) is not None:
                kwargs[k] = tuple(kwargs[k])
        return cls(**kwargs)
