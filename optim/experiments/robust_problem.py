"""Noisy-fitness optimisation (the paper's future work, §6): judge each candidate by the mean fitness
over K perturbed replays instead of one nominal replay.

:class:`RobustProblem` wraps a :class:`~optim.problem.StabilisationProblem`: a population of P
candidates is replayed as P x K simulations in one batched call (:mod:`sim.perturb`). Each
generation draws K fresh perturbation sets, shared by all candidates of that generation (common
random numbers: candidates are compared under the same conditions) when ``resample`` is on; by
default the K sets are drawn once per run (a sample-average objective: deterministic, so the
best-so-far is not a lucky draw of the noise).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nao_workbench.optim.problem import Evaluation, StabilisationProblem
from nao_workbench.optim.run import OptimizationRun, RunConfig
from nao_workbench.sim.fitness import FitnessTerms, fitness
from nao_workbench.sim.motion import Motion
from nao_workbench.sim.perturb import PerturbationConfig, PerturbedReplayEngine, sample_perturbations

__all__ = ["RobustSpec", "RobustProblem", "make_run"]


@dataclass(frozen=True)
class RobustSpec:
    """Settings of robust optimisation.

    Attributes:
        replays: K, perturbed replays per candidate (>= 1).
        seed: seed of the perturbation draws.
        perturbation: ranges of the perturbations.
        resample: draw K fresh sets every generation (a noisy objective) instead of once per run.
    """

    replays: int = 8
    seed: int = 0
    perturbation: PerturbationConfig = field(default_factory=PerturbationConfig)
    resample: bool = False

    def __post_init__(self) -> None:
        if isinstance(self.replays, bool) or not isinstance(self.replays, int) or not 1 <= self.replays <= 100:
            raise ValueError(f"robust replays must be an integer within 1..100, got {self.replays!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"robust seed must be a non-negative integer, got {self.seed!r}")
        if not isinstance(self.resample, bool):
            raise ValueError(f"robust resample must be true or false, got {self.resample!r}")

    def to_dict(self) -> dict:
        return {"replays": self.replays, "seed": self.seed, "perturbation": self.perturbation.to_dict(),
                "resample": self.resample}

    @classmethod
    def from_dict(cls, d: dict) -> "RobustSpec":
        return cls(replays=int(d["replays"]), seed=int(d.get("seed", 0)),
                   perturbation=PerturbationConfig.from_dict(d.get("perturbation", {})), resample=bool(d.get("resample", False)))


class RobustProblem:
    """A stabilisation problem whose fitness is the mean over K perturbed replays (rad^2).

    ``terms.fallen`` of a candidate is True when it falls in at least half of its K replays; the
    replay returned per candidate is its first perturbed one. It offers the interface
    :class:`~optim.run.OptimizationRun` uses (``x0``, ``evaluate``, ``evaluate_targets``,
    ``motion_for``, ``model``, ``episode_time``).
    """

    def __init__(self, base: StabilisationProblem, spec: RobustSpec, *, engine: PerturbedReplayEngine | None = None) -> None:
        self.base = base
        self.spec = spec
        self.engine = engine or PerturbedReplayEngine(nthread=base.engine.nthread, robot=base.engine.robot)
        self._rng = np.random.default_rng(spec.seed)
        self._fixed = None if spec.resample else sample_perturbations(
            spec.perturbation, spec.replays, base.motion.num_frames, self.engine.model.nbody, self._rng)

    # the wrapped problem's description
    @property
    def model(self):  # noqa: ANN201 - TraceModel
        return self.base.model

    @property
    def motion(self) -> Motion:
        return self.base.motion

    @property
    def dim(self) -> int:
        return self.base.dim

    @property
    def episode_time(self) -> float:
        """Simulated time of one evaluation: K episodes, s."""
        return self.base.episode_time * self.spec.replays

    def x0(self) -> np.ndarray:
        return self.base.x0()

    def motion_for(self, vector: np.ndarray, *, name: str | None = None, meta: dict | None = None) -> Motion:
        return self.base.motion_for(vector, name=name, meta=meta)

    def evaluate(self, population: np.ndarray) -> Evaluation:
        """Replay (P, dim) vectors as P x K perturbed simulations in one call; mean fitness per candidate."""
        return self.evaluate_targets(self.base.traces(np.atleast_2d(population)))

    def evaluate_targets(self, targets: np.ndarray) -> Evaluation:
        """Replay (P, T, 22) targets, each under the same K perturbation sets (fresh ones with ``resample``)."""
        targets = np.asarray(targets, dtype=float)
        P, T, _ = targets.shape
        K = self.spec.replays
        sets = self._fixed if self._fixed is not None else sample_perturbations(
            self.spec.perturbation, K, T, self.engine.model.nbody, self._rng)
        r = self.engine.replay_perturbed(np.repeat(targets, K, axis=0), sets.take(np.tile(np.arange(K), P)))
        m = self.base.motion
        t = fitness(r, m.angles, m.torso, self.base.error_joints)

        def mean(x: np.ndarray) -> np.ndarray:
            return x.reshape(P, K).mean(axis=1)

        terms = FitnessTerms(
            total=mean(t.total), torso=mean(t.torso), joint=mean(t.joint),
            fallen=mean(t.fallen.astype(float)) >= 0.5, diverged=np.asarray(t.diverged.reshape(P, K).any(axis=1)),
        )
        return Evaluation(terms=terms, replay=r.rows(np.arange(P) * K), targets=targets)


def make_run(motion: Motion, config: RunConfig, robust: RobustSpec | None = None, *, nthread: int = 0) -> OptimizationRun:
    """An :class:`OptimizationRun`, judged by :class:`RobustProblem` when ``robust`` is given.

    With a simulated-time budget the evaluation budget counts K episodes per evaluation.
    """
    from nao_workbench.sim.rollout import ReplayEngine

    engine = ReplayEngine(nthread=nthread, robot=config.robot)
    if robust is None:
        return OptimizationRun(motion, config, engine=engine)
    base = StabilisationProblem(motion, config.spec, joints=config.joints, engine=engine)
    problem = RobustProblem(base, robust, engine=PerturbedReplayEngine(nthread=nthread, robot=config.robot))
    return OptimizationRun(motion, config, problem=problem)  # type: ignore[arg-type]  # same interface
