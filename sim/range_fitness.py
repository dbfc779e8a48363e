"""A fitness charge for what the capture moves: each captured leg joint that moves keeps its range, a leaning trunk its lean.

The success test (:mod:`optim.success`, criterion 1) fails a result when a leg joint whose captured range exceeds
:data:`sim.metrics.MOVING_JOINT_RANGE` (20 deg) keeps less than 65 % of it; the paper's fitness (the mean squared
joint error) lets the search trade a joint's swing for balance as long as the mean stays low. :class:`RangeCharge`
charges each replay, per such joint (ankles left out, as the test leaves them), ``((range_share - ratio) /
range_share)^2`` when the replay's range is less than ``range_share`` of the captured one (0 above it), the sum times
``weight`` (rad^2). The ranges are measured as the test measures them: max - min of the replay's joint angles over
its scored window (motion and hold).

The trunk's lean likewise (criterion 4d): a capture whose torso leans 10 deg or more
(:data:`sim.metrics.LEAN_MIN`) fails a replay whose peak lean keeps less than half of the captured peak; the charge
adds ``((lean_share - ratio) / lean_share)^2`` below ``lean_share`` of it, with the same ``weight``. The torso error
of the paper's fitness charges a lean missed too, but as a mean over every frame: a 30 deg lean held for a fifth of a
motion and left out costs 0.05 rad^2 there (the retiré's seed 4 kept 37 % of its lean).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from nao_workbench.sim.joints import joint_index
from nao_workbench.sim.metrics import LEAN_MIN, torso_lean
from nao_workbench.sim.rollout import Replay

__all__ = ["RangeCharge", "DEFAULT_RANGE_CHARGE"]


@dataclass(frozen=True)
class RangeCharge:
    """Weight (rad^2) and free share of the ranges' charge (see the module docstring)."""

    weight: float = 1.0
    """rad^2 per joint that keeps none of its captured range (squared, the charge is small near the bound: a joint
    keeping 58 % of its range costs 0.05 of this; at 0.1 the catalogue's retiré kept 58 % of its stance hip roll)."""
    range_share: float = 0.75
    """Share of the captured range below which a joint is charged (the success test needs 0.65)."""
    lean_share: float = 0.6
    """Share of the captured peak lean below which the trunk is charged (the success test needs 0.5; 0: never)."""

    def __post_init__(self) -> None:
        for name in ("weight", "range_share", "lean_share"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v >= 0):
                raise ValueError(f"RangeCharge.{name} must be a finite number >= 0, got {v!r}")
        if not 0 < self.range_share <= 1:
            raise ValueError(f"RangeCharge.range_share must be within (0, 1], got {self.range_share!r}")
        if not 0 <= self.lean_share <= 1:
            raise ValueError(f"RangeCharge.lean_share must be within [0, 1], got {self.lean_share!r}")

    def charges(self, replay: Replay, ranges: Mapping[str, float], lean_peak: float = 0.0) -> np.ndarray:
        """(B,) the charge of every replay row; ``ranges``: captured range (rad) of each moving leg joint
        (:attr:`sim.metrics.ReferenceFeatures.ranges`); ``lean_peak``: the capture's peak torso lean, rad
        (:attr:`sim.metrics.ReferenceFeatures.lean_peak`; below :data:`sim.metrics.LEAN_MIN` no lean is charged)."""
        out = np.zeros(replay.batch_size)
        if self.weight == 0.0:
            return out
        judged = [(n, c) for n, c in ranges.items() if "Ankle" not in n and c > 0]
        ratios = np.zeros((replay.batch_size, len(judged)))
        for k, (name, captured) in enumerate(judged):
            a = replay.joint_angles[:, :, joint_index(name)]
            ratios[:, k] = (np.nanmax(a, axis=1) - np.nanmin(a, axis=1)) / captured
        lean_ratio = None
        if lean_peak >= LEAN_MIN:
            lean = torso_lean(replay.torso_rpy[:, :, 0], replay.torso_rpy[:, :, 1])
            lean_ratio = np.nanmax(lean, axis=1) / lean_peak
        return self.charge_ratios(ratios, lean_ratio)

    def charge_ratios(self, range_ratios: np.ndarray, lean_ratio: np.ndarray | None = None) -> np.ndarray:
        """(B,) the charge from the kept shares themselves: ``range_ratios`` (B, J), each judged joint's replayed range
        over its captured one; ``lean_ratio`` (B,), the replayed peak lean over the captured one (None: no lean
        judged). NaN counts as nothing kept."""
        r = np.nan_to_num(np.asarray(range_ratios, dtype=float), nan=0.0)
        out = ((np.maximum(self.range_share - r, 0.0) / self.range_share) ** 2).sum(axis=1)
        if lean_ratio is not None and self.lean_share > 0:
            lean = np.nan_to_num(np.asarray(lean_ratio, dtype=float), nan=0.0)
            out = out + (np.maximum(self.lean_share - lean, 0.0) / self.lean_share) ** 2
        return self.weight * out


DEFAULT_RANGE_CHARGE = RangeCharge()
