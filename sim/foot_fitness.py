"""A fitness charge for what the feet do, phase by phase of the capture's contact schedule (world frame).

The paper's fitness (joint error + torso error, :mod:`sim.fitness`) says nothing of the feet: a search may keep the
robot up by sliding its stance foot, rocking it onto an edge or leaving a lifted foot on the floor, and the success
test (:mod:`optim.success`, criteria 2 and 3) then fails the result. :class:`FootCharge` charges a replay, per phase
of the reference's feet (:attr:`sim.metrics.ReferenceFeatures.feet`, measured on our Nao posed as captured), what the
success test judges there, each relative to the test's own bound:

* a lifted phase that the captured pose lifts at least ``lift_judged`` (5 cm, as the success test's ``LIFT_JUDGED``):
  ``((lift_share - ratio) / lift_share)^2`` when the replay's sole reaches less than ``lift_share`` of the captured
  height (0 above it);
* a planted phase: ``(rise / rise_bound)^2`` for the sole rising beyond the captured pose's own height plus
  ``rise_free``, and ``(slide / slide_bound)^2`` for its centre sliding beyond the captured pose's own slide plus
  ``slide_free``.

The lifted phases' sum times ``lift_weight`` and the planted phases' sum times ``weight`` (rad^2) are added to each
replay's fitness. Heights and slides are measured as
the success test measures them (:func:`sim.metrics._replay_feet`, the sole's lowest corner and centre by forward
kinematics of the replay's qpos), all rows in one forward-kinematics pass.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from nao_workbench.sim.metrics import LIFT_WINDOW, FootPhase, _kin
from nao_workbench.sim.model import AGENT_CYCLE
from nao_workbench.sim.rollout import Replay

__all__ = ["FootCharge", "DEFAULT_FOOT_CHARGE"]


@dataclass(frozen=True)
class FootCharge:
    """Weights and free allowances of the feet's charge (see the module docstring); lengths m, weight rad^2."""

    weight: float = 0.1
    """rad^2 per planted phase whose sole slides or rises one bound too far."""
    lift_weight: float = 0.1
    """rad^2 per lifted phase whose sole reaches none of the captured lift (a lift at 47 % of it costs 0.047 of this)."""
    lift_share: float = 0.6
    """Share of the captured lift below which a lifted phase is charged (the success test needs 0.5)."""
    lift_judged: float = 0.05
    """Captured lifts lower than this (m, robot scale) are not charged (the success test does not judge them)."""
    rise_free: float = 0.005
    rise_bound: float = 0.02
    slide_free: float = 0.01
    slide_bound: float = 0.06

    def __post_init__(self) -> None:
        for name in (
            "weight",
            "lift_weight",
            "lift_share",
            "lift_judged",
            "rise_free",
            "rise_bound",
            "slide_free",
            "slide_bound",
        ):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v >= 0):
                raise ValueError(f"FootCharge.{name} must be a finite number >= 0, got {v!r}")
        for name in ("rise_bound", "slide_bound", "lift_share"):
            if getattr(self, name) <= 0:
                raise ValueError(f"FootCharge.{name} must be > 0, got {getattr(self, name)!r}")

    def charges(self, replay: Replay, phases: tuple[FootPhase, ...], model: mujoco.MjModel | None = None) -> np.ndarray:
        """(B,) the charge of every replay row (its scored window: motion + hold frames), rad^2."""
        B, F = replay.batch_size, replay.num_frames
        planted, lifted = np.zeros(B), np.zeros(B)
        if not phases or self.weight == self.lift_weight == 0.0:
            return planted
        _, soles, low = _kin(model).run(replay.qpos.reshape(B * F, -1))
        soles, low = soles.reshape(B, F, 2, 3), low.reshape(B, F, 2)
        widen = int(round(LIFT_WINDOW / AGENT_CYCLE))
        for p in phases:
            k = 0 if p.foot == "left" else 1
            a, b = int(round(p.start / AGENT_CYCLE)), int(round(p.end / AGENT_CYCLE)) + 1
            if p.lifted:
                if p.height < self.lift_judged:
                    continue
                a, b = max(a - widen, 0), b + widen
            a, b = min(a, F - 1), max(min(b, F), min(a, F - 1) + 1)
            h = low[:, a:b, k].max(axis=1)
            if p.lifted:
                short = np.maximum(self.lift_share - h / p.height, 0.0) / self.lift_share
                lifted += short**2
                continue
            rise = np.maximum(h - max(p.height, 0.0) - self.rise_free, 0.0) / self.rise_bound
            slide = np.linalg.norm(soles[:, a:b, k, :2] - soles[:, a : a + 1, k, :2], axis=2).max(axis=1)
            over = np.maximum(slide - p.slide - self.slide_free, 0.0) / self.slide_bound
            planted += rise**2 + over**2
        return self.weight * planted + self.lift_weight * lifted


DEFAULT_FOOT_CHARGE = FootCharge()
