"""Particle swarm optimisation, the standard of Bratton & Kennedy 2007 (IEEE SIS, 120-127).

Per particle i and dimension j, with fresh r1, r2 ~ U(0, 1) for every i and j:

    v_ij <- chi [v_ij + c1 r1 (p_ij - x_ij) + c2 r2 (l_ij - x_ij)],   x_ij <- x_ij + v_ij

with constriction chi = 2 / |2 - phi - sqrt(phi^2 - 4 phi)| = 0.72984, phi = c1 + c2 = 4.1,
c1 = c2 = 2.05 (inertia form: w = 0.72984, c = 1.49618); p_i the personal best, l_i the best
personal best in i's neighbourhood: the index ring {i-1, i, i+1} (mod n) by default. No
velocity clamp. Updates are synchronous: all l_i come from the personal bests after this
generation's costs, then every particle moves.

Start (paper: the start mean and sigma 0.06 as for the ESs): x_i = x0 + sigma0 xi_i,
xi_i ~ N(0, I), p_i = x_i, v_i = 0 (or half the difference of two such draws). For the
Bratton-Kennedy benchmark protocol, ``init_box`` draws x_i uniformly in a sub-box instead.
Boundaries ("let particles fly"): a particle outside the box is not evaluated (cost +inf,
so it never becomes a personal or neighbourhood best); the attractors pull it back. It
still counts as an evaluation (n x generations in all). Initial positions are clipped into
the box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np

from nao_workbench.optim.optimizers.base import Optimizer, OptimizerError

__all__ = [
    "PSOCfg",
    "PSO",
    "Topology",
    "VelocityInit",
    "Boundary",
    "C1",
    "C2",
    "CONSTRICTION",
    "DEFAULT_SWARM_SIZE",
    "constriction_factor",
    "ring_neighbours",
    "neighbourhood_best",
    "velocity_update",
]

C1 = 2.05
"""Cognitive acceleration coefficient (inside the constriction bracket)."""
C2 = 2.05
"""Social acceleration coefficient (inside the constriction bracket)."""
DEFAULT_SWARM_SIZE = 50
"""Bratton & Kennedy's swarm size (also the paper's population)."""

Topology = Literal["ring", "gbest"]
VelocityInit = Literal["zero", "half_diff"]
Boundary = Literal["infeasible", "clamp"]


def constriction_factor(phi: float) -> float:
    """Clerc-Kennedy constriction chi = 2 / |2 - phi - sqrt(phi^2 - 4 phi)|, phi > 4."""
    if not phi > 4.0:
        raise OptimizerError(f"constriction needs phi = c1 + c2 > 4, got {phi}")
    return 2.0 / abs(2.0 - phi - math.sqrt(phi * phi - 4.0 * phi))


CONSTRICTION = constriction_factor(C1 + C2)
"""chi = 0.72984 for phi = 4.1."""


def ring_neighbours(n: int) -> np.ndarray:
    """(n, 3) index ring: row i is (i-1, i, i+1) mod n."""
    i = np.arange(n)
    return np.stack([(i - 1) % n, i, (i + 1) % n], axis=1)


def _neighbours(topology: Topology, n: int) -> np.ndarray:
    if topology == "ring":
        return ring_neighbours(n)
    return np.broadcast_to(np.arange(n), (n, n))


def neighbourhood_best(best_costs: np.ndarray, neighbours: np.ndarray) -> np.ndarray:
    """(n,) index of the lowest personal-best cost in each particle's neighbourhood.

    Args:
        best_costs: (n,) personal-best costs.
        neighbours: (n, k) particle indices of each neighbourhood.
    """
    rows = np.arange(neighbours.shape[0])
    return neighbours[rows, np.argmin(best_costs[neighbours], axis=1)]


def velocity_update(
    v: np.ndarray, x: np.ndarray, p: np.ndarray, l: np.ndarray, r1: np.ndarray, r2: np.ndarray
) -> np.ndarray:
    """Constricted velocity chi (v + c1 r1 (p - x) + c2 r2 (l - x)); all arrays (n, d)."""
    return CONSTRICTION * (v + C1 * r1 * (p - x) + C2 * r2 * (l - x))


@dataclass(frozen=True)
class PSOCfg:
    """PSO settings (record them with every run); the constants chi, c1, c2 are fixed.

    Attributes:
        topology: ``"ring"`` (lbest, Bratton & Kennedy's standard) or ``"gbest"`` (for comparison).
        velocity_init: ``"zero"`` or ``"half_diff"`` (v_i = (x'_i - x_i)/2, x'_i a second start draw).
        boundary: ``"infeasible"`` (B&K: outside the box is not evaluated) or ``"clamp"``
            (SPSO-07: clip the position into the box and zero that velocity component).
        include_mean: put x0 itself in as particle 0.
        init_box: (low, high): draw start positions uniformly in [low, high]^d instead of
            N(x0, sigma0^2 I) (the benchmark protocol's asymmetric initialisation).
    """

    topology: Topology = "ring"
    velocity_init: VelocityInit = "zero"
    boundary: Boundary = "infeasible"
    include_mean: bool = False
    init_box: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        for name, kind in (("topology", Topology), ("velocity_init", VelocityInit), ("boundary", Boundary)):
            value, valid = getattr(self, name), get_args(kind)
            if value not in valid:
                raise OptimizerError(f"unknown PSOCfg.{name} {value!r}; valid choices: {', '.join(valid)}")
        if not isinstance(self.include_mean, bool):
            raise OptimizerError(f"PSOCfg.include_mean must be True or False, got {self.include_mean!r}")
        if self.init_box is not None:
            box = tuple(self.init_box) if isinstance(self.init_box, (tuple, list)) else ()
            finite = all(isinstance(b, (int, float)) and math.isfinite(b) for b in box)
            if len(box) != 2 or not finite or box[0] >= box[1]:
                raise OptimizerError(
                    f"PSOCfg.init_box must be (low, high) with finite low < high, got {self.init_box!r}"
                )
            object.__setattr__(self, "init_box", (float(box[0]), float(box[1])))


class PSO(Optimizer):
    """Bratton-Kennedy PSO with ask/tell: ``ask`` returns the current positions, ``tell``
    updates personal and neighbourhood bests and moves the swarm.

    Args:
        x0: (d,) centre of the initial swarm.
        sigma0: standard deviation of the initial positions around x0.
        popsize: swarm size n; None = 50. The ring needs n >= 3.
        seed: seed of the initial draw and of r1, r2.
        lower, upper: optional box (see :class:`PSOCfg` ``boundary``).
        cfg: :class:`PSOCfg`.
    """

    name = "pso"

    def __init__(
        self,
        x0: np.ndarray,
        sigma0: float,
        popsize: int | None = None,
        seed: int = 0,
        lower: np.ndarray | float | None = None,
        upper: np.ndarray | float | None = None,
        cfg: PSOCfg = PSOCfg(),
    ) -> None:
        if not isinstance(cfg, PSOCfg):
            raise OptimizerError(f"cfg must be a PSOCfg, got {type(cfg).__name__}")
        super().__init__(x0, sigma0, DEFAULT_SWARM_SIZE if popsize is None else popsize, seed, lower, upper)
        if cfg.topology == "ring" and self.popsize < 3:
            raise OptimizerError(f"a ring topology needs a swarm of at least 3 particles, got popsize {self.popsize}")
        self.cfg = cfg
        self.penalise_infeasible = cfg.boundary == "infeasible"
        n, d = self.popsize, self.dim
        self._neighbours = _neighbours(cfg.topology, n)
        self._x = self._initial_positions()
        if cfg.velocity_init == "zero":
            self._v = np.zeros((n, d))
        else:
            self._v = 0.5 * (self._initial_positions() - self._x)
        self._p = self._x.copy()
        self._fp = np.full(n, math.inf)

    def _initial_positions(self) -> np.ndarray:
        n, d = self.popsize, self.dim
        if self.cfg.init_box is None:
            x = self._x0 + self._sigma0 * self._rng.standard_normal((n, d))
        else:
            x = self._rng.uniform(self.cfg.init_box[0], self.cfg.init_box[1], size=(n, d))
        if self.cfg.include_mean:
            x[0] = self._x0
        return self._clip(x)

    def _clip(self, x: np.ndarray) -> np.ndarray:
        lo = -np.inf if self._lower is None else self._lower
        hi = np.inf if self._upper is None else self._upper
        return np.clip(x, lo, hi)

    @property
    def mean(self) -> np.ndarray:
        return self._x.mean(axis=0)

    @property
    def step_size(self) -> float:
        """RMS over coordinates of the positions' standard deviation across the swarm."""
        return float(np.sqrt(np.mean(np.var(self._x, axis=0))))

    @property
    def positions(self) -> np.ndarray:
        """(n, d) current positions."""
        return self._x.copy()

    @property
    def velocities(self) -> np.ndarray:
        """(n, d) current velocities."""
        return self._v.copy()

    @property
    def personal_bests(self) -> tuple[np.ndarray, np.ndarray]:
        """(n, d) personal-best positions and (n,) their costs (+inf: none evaluated yet)."""
        return self._p.copy(), self._fp.copy()

    @property
    def neighbours(self) -> np.ndarray:
        """(n, k) particle indices of each neighbourhood."""
        return np.array(self._neighbours)

    def _ask(self) -> np.ndarray:
        return self._x

    def _tell(self, candidates: np.ndarray, costs: np.ndarray) -> None:
        improved = costs < self._fp
        self._p[improved] = self._x[improved]
        self._fp[improved] = costs[improved]
        l = self._p[neighbourhood_best(self._fp, self._neighbours)]
        r1 = self._rng.random(self._x.shape)
        r2 = self._rng.random(self._x.shape)
        self._v = velocity_update(self._v, self._x, self._p, l, r1, r2)
        x = self._x + self._v
        if self.cfg.boundary == "clamp":
            clipped = self._clip(x)
            self._v[clipped != x] = 0.0
            x = clipped
        self._x = x

    def _summary_extra(self) -> dict[str, Any]:
        return {
            "constriction": CONSTRICTION,
            "c1": C1,
            "c2": C2,
            "topology": self.cfg.topology,
            "spread": self.step_size,
        }
