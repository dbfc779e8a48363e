"""Perturbed batched replay: every simulation of a batch under its own randomised conditions.

Perturbations (one set per simulation, drawn by :func:`sample_perturbations`):

* ground friction: every geom's sliding friction scaled by one factor (MuJoCo takes the larger
  of the two geoms' coefficients, so all are scaled alike);
* link masses: each robot body's mass and inertia scaled by its own factor (same shape, other density);
* joint offsets: a constant angle added to every target (calibration error), rad;
* motor delay: 0 or more extra 20 ms cycles between reading the joints and the command acting;
* a push: a horizontal force on the torso for a short time during the motion, N.

:class:`PerturbedReplayEngine` replays (B, T, 22) targets with B perturbations in one call on
:class:`mujoco.batch.Batch` (per-simulation model values through ``Batch.expand``). Its agent
loop is :class:`sim.rollout.ReplayEngine`'s own (per-simulation delays and a torso push are its
inputs); with :meth:`Perturbations.none` it reproduces ``ReplayEngine.replay`` exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from nao_workbench.sim.joints import NUM_JOINTS
from nao_workbench.sim.model import AGENT_CYCLE
from nao_workbench.sim.robots import RobotProfile
from nao_workbench.sim.rollout import EpisodeConfig, Replay, ReplayEngine, TorsoPush, check_targets

__all__ = ["PerturbationConfig", "Perturbations", "PerturbedReplayEngine", "sample_perturbations"]

MAX_DELAY = 3
"""Largest total controller delay the loop supports, cycles."""


@dataclass(frozen=True)
class PerturbationConfig:
    """Ranges of the random perturbations (all drawn uniformly and independently).

    Attributes:
        friction: (low, high) factor on every geom's sliding friction (nominal 1.0).
        mass: relative change of each link's mass, the factor is within 1 +- mass.
        joint_offset: largest constant offset added to each joint's targets, rad.
        extra_delay: largest number of extra motor-delay cycles (each count equally likely), 0..2.
        push_force: largest horizontal force on the torso, N (its direction is uniform).
        push_duration: how long the push lasts, s (it starts at a uniform time within the motion).
    """

    friction: tuple[float, float] = (0.7, 1.3)
    mass: float = 0.1
    joint_offset: float = 0.03
    extra_delay: int = 1
    push_force: float = 4.0
    push_duration: float = 0.1

    def __post_init__(self) -> None:
        lo, hi = self.friction
        if not (0 < lo <= hi and math.isfinite(hi)):
            raise ValueError(f"perturbation friction must be (low, high) with 0 < low <= high, got {self.friction}")
        if not 0 <= self.mass < 1:
            raise ValueError(f"perturbation mass must be within [0, 1), got {self.mass}")
        if not (0 <= self.joint_offset <= 0.5):
            raise ValueError(f"perturbation joint_offset must be within 0..0.5 rad, got {self.joint_offset}")
        if isinstance(self.extra_delay, bool) or self.extra_delay not in (0, 1, 2):
            raise ValueError(f"perturbation extra_delay must be 0, 1 or 2 cycles, got {self.extra_delay!r}")
        if not (0 <= self.push_force <= 200 and math.isfinite(self.push_force)):
            raise ValueError(f"perturbation push_force must be within 0..200 N, got {self.push_force}")
        if not (AGENT_CYCLE <= self.push_duration <= 2.0):
            raise ValueError(f"perturbation push_duration must be within 0.02..2 s, got {self.push_duration}")

    def to_dict(self) -> dict:
        return {"friction": list(self.friction), "mass": self.mass, "joint_offset": self.joint_offset,
                "extra_delay": self.extra_delay, "push_force": self.push_force, "push_duration": self.push_duration}

    @classmethod
    def from_dict(cls, d: dict) -> "PerturbationConfig":
        d = dict(d)
        if "friction" in d:
            d["friction"] = tuple(d["friction"])
        return cls(**d)


@dataclass(frozen=True, eq=False)
class Perturbations:
    """B sets of perturbations (one per simulation).

    Attributes:
        friction: (B,) sliding-friction factor.
        mass: (B, nbody) mass factor per body (1 for the world).
        joint_offset: (B, 22) target offsets, rad.
        extra_delay: (B,) extra motor-delay cycles.
        push_force: (B, 3) torso force, N (world frame, horizontal).
        push_start: (B,) first motion frame of the push.
        push_cycles: number of 20 ms cycles the push lasts.
    """

    friction: np.ndarray
    mass: np.ndarray
    joint_offset: np.ndarray
    extra_delay: np.ndarray
    push_force: np.ndarray
    push_start: np.ndarray
    push_cycles: int

    @property
    def size(self) -> int:
        return int(self.friction.shape[0])

    @classmethod
    def none(cls, size: int, nbody: int) -> "Perturbations":
        """``size`` nominal sets (no perturbation at all)."""
        return cls(np.ones(size), np.ones((size, nbody)), np.zeros((size, NUM_JOINTS)), np.zeros(size, dtype=int),
                   np.zeros((size, 3)), np.zeros(size, dtype=int), 1)

    def take(self, idx: np.ndarray) -> "Perturbations":
        """The sets at ``idx`` (e.g. ``np.tile(np.arange(K), P)`` repeats K sets for P candidates)."""
        idx = np.asarray(idx, dtype=int)
        return Perturbations(self.friction[idx], self.mass[idx], self.joint_offset[idx], self.extra_delay[idx],
                             self.push_force[idx], self.push_start[idx], self.push_cycles)


def sample_perturbations(
    config: PerturbationConfig, size: int, num_frames: int, nbody: int, rng: np.random.Generator
) -> Perturbations:
    """Draw ``size`` perturbation sets for a motion of ``num_frames`` frames (body 0, the world, is never scaled)."""
    lo, hi = config.friction
    friction = rng.uniform(lo, hi, size)
    mass = 1.0 + rng.uniform(-config.mass, config.mass, (size, nbody))
    mass[:, 0] = 1.0
    offset = rng.uniform(-config.joint_offset, config.joint_offset, (size, NUM_JOINTS))
    delay = rng.integers(0, config.extra_delay + 1, size)
    angle = rng.uniform(0, 2 * np.pi, size)
    mag = rng.uniform(0, config.push_force, size)
    force = np.stack([mag * np.cos(angle), mag * np.sin(angle), np.zeros(size)], axis=1)
    start = rng.integers(0, max(1, num_frames), size)
    cycles = max(1, int(round(config.push_duration / AGENT_CYCLE)))
    return Perturbations(friction, mass, offset, delay, force, start, cycles)


class PerturbedReplayEngine(ReplayEngine):
    """A :class:`ReplayEngine` that replays each simulation under its own :class:`Perturbations`."""

    def __init__(self, config: EpisodeConfig | None = None, *, nthread: int = 0, model: mujoco.MjModel | None = None,
                 robot: "str | RobotProfile | None" = None):
        super().__init__(config, nthread=nthread, model=model, robot=robot)
        self._pbatches: dict[tuple[int, int], mjbatch.Batch] = {}

    def _perturbed_batch(self, p: Perturbations, shard: int, ids: np.ndarray) -> mjbatch.Batch:
        """Shard ``shard``'s batch with the model values of perturbation sets ``ids``."""
        key = (shard, len(ids))
        b = self._pbatches.get(key)
        if b is None:
            b = mjbatch.Batch(self.model, nsim=len(ids), nthread=1, persistent=True)
            self._pbatches[key] = b
        m = self.model
        fr = b.expand("geom_friction")
        fr[:] = m.geom_friction[None]
        fr[:, :, 0] *= p.friction[ids, None]
        b.expand("body_mass")[:] = m.body_mass[None] * p.mass[ids]
        b.expand("body_inertia")[:] = m.body_inertia[None] * p.mass[ids, :, None]
        b.set_const()
        return b

    def replay_perturbed(self, targets: np.ndarray, perturbations: Perturbations) -> Replay:
        """Replay (B, T, 22) targets, simulation i under ``perturbations`` set i (B sets), in one batched call."""
        t = check_targets(targets)
        if perturbations.size != t.shape[0]:
            raise ValueError(f"{perturbations.size} perturbation sets for {t.shape[0]} target traces; give one set per trace")
        if self.config.controller.delay_cycles + int(perturbations.extra_delay.max(initial=0)) > MAX_DELAY:
            raise ValueError(f"controller delay plus extra delay must be at most {MAX_DELAY} cycles")
        with self._lock:
            return self._replay_perturbed(t + perturbations.joint_offset[:, None, :], perturbations)

    def _replay_perturbed(self, targets: np.ndarray, p: Perturbations) -> Replay:
        delays = self.config.controller.delay_cycles + p.extra_delay.astype(int)
        push = TorsoPush(force=p.push_force, start=p.push_start, cycles=p.push_cycles)
        return self._sharded(targets, delays, push, False, lambda shard, ids: self._perturbed_batch(p, shard, ids))
