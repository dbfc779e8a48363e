"""Perturbed batched replay: every simulation of a batch under its own randomised conditions.

Perturbations (one set per simulation, drawn by :func:`sample_perturbations`):

* ground friction: every geom's sliding friction scaled by one factor (MuJoCo takes the larger
  of the two geoms' coefficients, so all are scaled alike);
* link masses: each robot body's mass and inertia scaled by its own factor (same shape, other density);
* joint offsets: a constant angle added to every target (calibration error), rad;
* motor delay: 0 or more extra 20 ms cycles between reading the joints and the command acting;
* a push: a horizontal force on the torso for a short time during the motion, N;
* encoder noise: Gaussian noise on every commanded angle of every frame (what a 12-bit encoder's
  reading error does to ``v = K (q_target - q)``), rad;
* servos (optional, not drawn): a servo variant's parameters (:class:`sim.servos.ServoModel`: kp,
  damping, armature, friction, torque cap) instead of the model's own, so one batched call replays a
  candidate on every servo variant of a robot (``RunConfig.all_servo_variants``).

The default sizes (:class:`PerturbationConfig`) are what a real robot sees, each with its source
(``shared/reference/robustness.md``, ``docs/results/robust.md``):

==================  ==============  ==========================================================
perturbation        default         where the number comes from
==================  ==============  ==========================================================
friction            x0.7-1.3        no measured carpet value exists; +-30 % around the model's
                                    nominal, narrower than RL's 0.3-1.6 (legged_gym 0.5-1.25)
link masses         +-5 % each      the model's masses are the datasheet's; per-robot spread
                                    (battery, padding, wear) is unpublished; Booster Gym
                                    randomises links x0.98-1.02 and the base x0.8-1.2
joint offsets       +-0.01 rad      calibration: mjlab / BeyondMimic draw qpos0 +-0.01 rad;
                                    B-Human's reference joint play is 0.017-0.024 rad
extra motor delay   0-1 cycle       NAOqi DCM 10 ms, LoLA 12 ms against SimSpark's 20 ms cycle:
                                    a real loop's latency differs by up to one cycle
push                <= 4 N, 0.1 s   dv <= 0.07 m/s on the 5.5 kg Nao: a brush, not a shove
encoder noise       sigma 0.5 mrad  12-bit magnetic encoders, 0.1 deg = 1.7 mrad a step: the
                                    rounding error's sigma is 1.7 / sqrt(12) = 0.5 mrad
==================  ==============  ==========================================================

:class:`PerturbedReplayEngine` replays (B, T, 22) targets with B perturbations in one call on
:class:`mujoco.batch.Batch` (per-simulation model values through ``Batch.expand``). Its agent
loop is :class:`sim.rollout.ReplayEngine`'s own (per-simulation delays and a torso push are its
inputs); with :meth:`Perturbations.none` it reproduces ``ReplayEngine.replay`` exactly.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from nao_workbench.sim.feedback import BalanceFeedback, FeedbackReference
from nao_workbench.sim.joints import NUM_JOINTS
from nao_workbench.sim.model import AGENT_CYCLE
from nao_workbench.sim.robots import RobotProfile
from nao_workbench.sim.rollout import EpisodeConfig, FeedbackRows, Replay, ReplayEngine, TorsoPush, check_targets
from nao_workbench.sim.servos import ServoModel, servo_arrays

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
        joint_noise: standard deviation of the Gaussian noise on every commanded angle of every frame, rad.

    The defaults are the sizes a real robot sees (the module docstring gives their sources).
    """

    friction: tuple[float, float] = (0.7, 1.3)
    mass: float = 0.05
    joint_offset: float = 0.01
    extra_delay: int = 1
    push_force: float = 4.0
    push_duration: float = 0.1
    joint_noise: float = 0.0005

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
        if not (0 <= self.joint_noise <= 0.1 and math.isfinite(self.joint_noise)):
            raise ValueError(f"perturbation joint_noise must be within 0..0.1 rad, got {self.joint_noise}")

    def to_dict(self) -> dict:
        return {
            "friction": list(self.friction),
            "mass": self.mass,
            "joint_offset": self.joint_offset,
            "extra_delay": self.extra_delay,
            "push_force": self.push_force,
            "push_duration": self.push_duration,
            "joint_noise": self.joint_noise,
        }

    def draw(self, size: int, nbody: int, joints: int, starts: tuple[int, int], rng: np.random.Generator) -> dict:
        """``size`` worlds drawn from these sizes, as the fields of a perturbation set: ``friction`` (B,), ``mass``
        (B, nbody; body 0, the world, never scaled), ``joint_offset`` (B, joints) rad, ``extra_delay`` (B,) cycles,
        ``push_force`` (B, 3) N, ``push_start`` (B,) a cycle within ``starts`` = [first, end), ``push_cycles``."""
        lo, hi = self.friction
        friction = rng.uniform(lo, hi, size)
        mass = 1.0 + rng.uniform(-self.mass, self.mass, (size, nbody))
        mass[:, 0] = 1.0
        offset = rng.uniform(-self.joint_offset, self.joint_offset, (size, joints))
        delay = rng.integers(0, self.extra_delay + 1, size)
        angle = rng.uniform(0, 2 * np.pi, size)
        mag = rng.uniform(0, self.push_force, size)
        force = np.stack([mag * np.cos(angle), mag * np.sin(angle), np.zeros(size)], axis=1)
        first, end = starts
        return {
            "friction": friction,
            "mass": mass,
            "joint_offset": offset,
            "extra_delay": delay,
            "push_force": force,
            "push_start": rng.integers(first, max(first + 1, end), size),
            "push_cycles": max(1, int(round(self.push_duration / AGENT_CYCLE))),
        }

    def describe(self) -> str:
        """The sizes in words, for reports."""
        lo, hi = self.friction
        return (
            f"friction x{lo:g}-{hi:g}, link masses +-{100 * self.mass:g} %, joint offsets +-{self.joint_offset:g} rad,"
            f" 0-{self.extra_delay} extra cycle(s) of delay, a push of up to {self.push_force:g} N for"
            f" {self.push_duration:g} s, encoder noise sigma {1000 * self.joint_noise:g} mrad"
        )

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
        noise_seed: (B,) seed of each set's encoder noise (the same set gives the same noise).
        joint_noise: standard deviation of the encoder noise, rad (0: none).
        servos: (B,) servo set of each simulation (None in a slot: the model's own), or None: every
            simulation with the model's own servos (:func:`sim.servos.servo_arrays`).
    """

    friction: np.ndarray
    mass: np.ndarray
    joint_offset: np.ndarray
    extra_delay: np.ndarray
    push_force: np.ndarray
    push_start: np.ndarray
    push_cycles: int
    noise_seed: np.ndarray | None = None
    joint_noise: float = 0.0
    servos: tuple[ServoModel | None, ...] | None = None

    def __post_init__(self) -> None:
        if self.servos is not None and len(self.servos) != self.size:
            raise ValueError(f"{len(self.servos)} servo sets for {self.size} perturbation sets")

    @property
    def size(self) -> int:
        return int(self.friction.shape[0])

    def with_servos(self, servos: ServoModel | None) -> "Perturbations":
        """These sets with every simulation on the servo set ``servos`` (None: the model's own)."""
        return replace(self, servos=None if servos is None else (servos,) * self.size)

    def _servo_slots(self) -> tuple[ServoModel | None, ...]:
        return (None,) * self.size if self.servos is None else self.servos

    @classmethod
    def none(cls, size: int, nbody: int) -> "Perturbations":
        """``size`` nominal sets (no perturbation at all)."""
        return cls(
            np.ones(size),
            np.ones((size, nbody)),
            np.zeros((size, NUM_JOINTS)),
            np.zeros(size, dtype=int),
            np.zeros((size, 3)),
            np.zeros(size, dtype=int),
            1,
            np.zeros(size, dtype=np.int64),
            0.0,
        )

    @classmethod
    def concat(cls, parts: "list[Perturbations]") -> "Perturbations":
        """The sets of ``parts`` one after the other (one push length and noise size, the largest)."""
        return cls(
            np.concatenate([p.friction for p in parts]),
            np.concatenate([p.mass for p in parts]),
            np.concatenate([p.joint_offset for p in parts]),
            np.concatenate([p.extra_delay for p in parts]),
            np.concatenate([p.push_force for p in parts]),
            np.concatenate([p.push_start for p in parts]),
            max(p.push_cycles for p in parts),
            np.concatenate([p._seeds() for p in parts]),
            max(p.joint_noise for p in parts),
            None if all(p.servos is None for p in parts) else tuple(s for p in parts for s in p._servo_slots()),
        )

    def _seeds(self) -> np.ndarray:
        return np.zeros(self.size, dtype=np.int64) if self.noise_seed is None else self.noise_seed

    def noise(self, shape: tuple[int, int]) -> np.ndarray:
        """(B, T, 22) encoder noise of every set for ``shape`` = (T, 22) targets, rad (zeros without noise).

        A set whose noise seed is 0 (the nominal set of :meth:`none`) gets none."""
        out = np.zeros((self.size, *shape))
        if self.joint_noise > 0:
            for i, seed in enumerate(self._seeds()):
                if seed:
                    out[i] = _encoder_noise(int(seed), shape, self.joint_noise)
        return out

    def take(self, idx: np.ndarray) -> "Perturbations":
        """The sets at ``idx`` (e.g. ``np.tile(np.arange(K), P)`` repeats K sets for P candidates)."""
        idx = np.asarray(idx, dtype=int)
        return Perturbations(
            self.friction[idx],
            self.mass[idx],
            self.joint_offset[idx],
            self.extra_delay[idx],
            self.push_force[idx],
            self.push_start[idx],
            self.push_cycles,
            self._seeds()[idx],
            self.joint_noise,
            None if self.servos is None else tuple(self.servos[i] for i in idx),
        )


def sample_perturbations(
    config: PerturbationConfig, size: int, num_frames: int, nbody: int, rng: np.random.Generator
) -> Perturbations:
    """Draw ``size`` perturbation sets for a motion of ``num_frames`` frames (body 0, the world, is never scaled)."""
    drawn = config.draw(size, nbody, NUM_JOINTS, (0, num_frames), rng)
    return Perturbations(**drawn, noise_seed=rng.integers(1, 2**62, size), joint_noise=config.joint_noise)


class PerturbedReplayEngine(ReplayEngine):
    """A :class:`ReplayEngine` that replays each simulation under its own :class:`Perturbations`."""

    def __init__(
        self,
        config: EpisodeConfig | None = None,
        *,
        nthread: int = 0,
        model: mujoco.MjModel | None = None,
        robot: "str | RobotProfile | None" = None,
    ):
        super().__init__(config, nthread=nthread, model=model, robot=robot)
        self._pbatches: dict[tuple[int, int], mjbatch.Batch] = {}
        self._servo_batches: set[tuple[int, int]] = set()  # batches whose servo fields were expanded
        self._servo_values: dict[int, tuple[ServoModel, dict[str, np.ndarray]]] = {}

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
        if p.servos is not None or key in self._servo_batches:
            self._servo_batches.add(key)
            slots = p._servo_slots()
            per = [self._servo_fields(slots[i]) for i in ids]
            for name in per[0]:
                b.expand(name)[:] = np.stack([f[name] for f in per])
        b.set_const()
        return b

    def _servo_fields(self, servos: ServoModel | None) -> dict[str, np.ndarray]:
        """The model fields of servo set ``servos`` on this engine's model (None: the model's own), cached."""
        if servos is None:
            m = self.model
            return {
                name: getattr(m, name)
                for name in (
                    "actuator_gainprm",
                    "actuator_biasprm",
                    "actuator_forcerange",
                    "dof_damping",
                    "dof_armature",
                    "dof_frictionloss",
                )
            }
        found = self._servo_values.get(id(servos))
        if found is None or found[0] is not servos:
            found = (servos, servo_arrays(self.model, servos))
            self._servo_values[id(servos)] = found
        return found[1]

    def replay_perturbed(
        self,
        targets: np.ndarray,
        perturbations: Perturbations,
        *,
        stop_fallen: bool | None = None,
        feedback: "BalanceFeedback | FeedbackRows | None" = None,
        reference: "FeedbackReference | None" = None,
    ) -> Replay:
        """Replay (B, T, 22) targets, simulation i under ``perturbations`` set i (B sets), in one batched call.

        ``stop_fallen`` overrides :attr:`sim.rollout.EpisodeConfig.stop_fallen` for this call; ``feedback``
        closes the balance loop (:mod:`sim.feedback`) around ``reference`` (typically the nominal replay's,
        :meth:`sim.rollout.Replay.feedback_reference`), one for all or one row each."""
        t = check_targets(targets)
        if perturbations.size != t.shape[0]:
            raise ValueError(
                f"{perturbations.size} perturbation sets for {t.shape[0]} target traces; give one set per trace"
            )
        if self.config.controller.delay_cycles + int(perturbations.extra_delay.max(initial=0)) > MAX_DELAY:
            raise ValueError(f"controller delay plus extra delay must be at most {MAX_DELAY} cycles")
        noisy = t + perturbations.joint_offset[:, None, :] + perturbations.noise(t.shape[1:])
        fb = FeedbackRows.of(feedback, t.shape[0], reference)
        with self._lock:
            self._stop_fallen = bool(self.config.stop_fallen if stop_fallen is None else stop_fallen)
            try:
                return self._replay_perturbed(noisy, perturbations, fb)
            finally:
                self._stop_fallen = bool(self.config.stop_fallen)

    def _replay_perturbed(self, targets: np.ndarray, p: Perturbations, feedback: FeedbackRows | None = None) -> Replay:
        delays = self.config.controller.delay_cycles + p.extra_delay.astype(int)
        push = TorsoPush(force=p.push_force, start=p.push_start, cycles=p.push_cycles)
        return self._sharded(
            targets, delays, push, False, lambda shard, ids: self._perturbed_batch(p, shard, ids), feedback
        )


@functools.lru_cache(maxsize=256)
def _encoder_noise(seed: int, shape: tuple[int, int], sigma: float) -> np.ndarray:
    """One set's encoder noise (cached: every candidate of a generation replays the same K sets)."""
    out = np.random.default_rng(seed).normal(0.0, sigma, shape)
    out.flags.writeable = False
    return out
