"""The ask/tell optimiser contract shared by CMA-ES, xNES and PSO (the registry is :mod:`.registry`).

Every optimiser minimises. The caller owns evaluation::

    opt = make_optimizer("xnes", x0, sigma0=0.06, popsize=50, seed=1)
    while opt.evaluations < budget and not opt.stop():
        X = opt.ask()                      # (P, d) candidates
        opt.tell(X, evaluate(X))           # (P,) costs, lower is better

Conventions:
    * ``tell`` must get back exactly the array the preceding ``ask`` returned.
    * NaN costs (failed rollouts) count as +inf, so they rank last.
    * Optional box bounds ``lower <= x <= upper``. CMA-ES samples inside the box (pycma's
      ``BoundTransform``); xNES and PSO follow the "infeasible is not evaluated" rule: a
      candidate outside the box gets cost +inf whatever the caller passes, so the caller may
      skip its rollout (see :meth:`Optimizer.feasible`). Every candidate of every ``ask``
      counts as an evaluation.
    * Each optimiser owns one ``numpy.random.Generator`` seeded from ``seed``; the global
      ``np.random`` state is never used. Same seed, same costs -> identical runs.
"""

from __future__ import annotations

import abc
import dataclasses
import math
from collections.abc import Callable
from typing import Any, ClassVar, Literal, get_args

import numpy as np

from nao_workbench.sim.errors import WorkbenchError

__all__ = [
    "OptimizerError",
    "OptimizerName",
    "OPTIMIZER_NAMES",
    "Optimizer",
    "check_number",
]

OptimizerName = Literal["cmaes", "xnes", "pso"]
OPTIMIZER_NAMES: tuple[str, ...] = get_args(OptimizerName)


class OptimizerError(WorkbenchError):
    """An optimiser setting is invalid, or ask/tell was used out of order."""


def check_number(
    owner: str, value: Any, low: float, high: float, *, low_open: bool = True, high_open: bool = False
) -> float:
    """``value`` as a float inside the interval (low, high] (ends as given); else :class:`OptimizerError`.

    Args:
        owner: the setting's name for the message, e.g. ``"XNESCfg.as_c"``.
    """
    interval = f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise OptimizerError(f"{owner} must be a number in {interval}, got {value!r}")
    v = float(value)
    ok_low = v > low if low_open else v >= low
    ok_high = v < high if high_open else v <= high
    if not (ok_low and ok_high) or math.isnan(v):
        raise OptimizerError(f"{owner} must be a number in {interval}, got {value!r}")
    return v


def _as_bound(value: Any, dim: int, which: str) -> np.ndarray | None:
    if value is None:
        return None
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(dim, float(arr))
    if arr.shape != (dim,):
        raise OptimizerError(f"{which} bound must be a scalar or have shape ({dim},), got shape {arr.shape}")
    if np.any(np.isnan(arr)):
        raise OptimizerError(f"{which} bound contains NaN")
    arr.setflags(write=False)
    return arr


class Optimizer(abc.ABC):
    """Base of every optimiser: validation, ask/tell pairing, best-so-far and counters.

    Subclasses implement :meth:`_ask`, :meth:`_tell`, :attr:`mean` and :attr:`step_size`.

    Args:
        x0: (d,) start point (the start mean; PSO: centre of the initial swarm), parameter units.
        sigma0: initial standard deviation per coordinate, parameter units, > 0.
        popsize: candidates per ``ask``, >= 2.
        seed: non-negative integer seeding this optimiser's own random generator.
        lower: optional lower box bound, scalar or (d,).
        upper: optional upper box bound, scalar or (d,).
    """

    name: ClassVar[str]
    penalise_infeasible: bool = True
    """Whether candidates outside the box are given cost +inf in ``tell`` (set per instance)."""

    def __init__(
        self,
        x0: np.ndarray,
        sigma0: float,
        popsize: int,
        seed: int,
        lower: np.ndarray | float | None = None,
        upper: np.ndarray | float | None = None,
    ) -> None:
        x = np.array(x0, dtype=float, copy=True)
        if x.ndim != 1 or x.size < 1:
            raise OptimizerError(f"x0 must be a non-empty 1-D array, got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise OptimizerError("x0 must be finite")
        if isinstance(sigma0, bool) or not isinstance(sigma0, (int, float, np.floating, np.integer)):
            raise OptimizerError(f"sigma0 must be a positive number, got {sigma0!r}")
        if not (math.isfinite(float(sigma0)) and float(sigma0) > 0):
            raise OptimizerError(f"sigma0 must be a finite number > 0, got {sigma0!r}")
        if isinstance(popsize, bool) or not isinstance(popsize, (int, np.integer)) or popsize < 2:
            raise OptimizerError(f"popsize must be an integer >= 2, got {popsize!r}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise OptimizerError(f"seed must be a non-negative integer, got {seed!r}")
        d = x.size
        lo = _as_bound(lower, d, "lower")
        hi = _as_bound(upper, d, "upper")
        if lo is not None and hi is not None and np.any(lo >= hi):
            i = int(np.argmax(lo >= hi))
            raise OptimizerError(
                f"lower bound must be < upper bound in every coordinate; coordinate {i}: {lo[i]} >= {hi[i]}"
            )
        self._lower, self._upper = lo, hi
        x.setflags(write=False)
        self._x0 = x
        self._sigma0 = float(sigma0)
        self._popsize = int(popsize)
        self._seed = int(seed)
        if not bool(self.feasible(x[None, :])[0]):
            raise OptimizerError("x0 lies outside the box bounds")
        self._rng = np.random.default_rng(self._seed)
        self._pending: np.ndarray | None = None
        self._evaluations = 0
        self._generation = 0
        self._best_x = x.copy()
        self._best_f = math.inf

    # -- the contract ---------------------------------------------------------------------

    def ask(self) -> np.ndarray:
        """Candidates to evaluate next; shape (popsize, d), parameter units."""
        if self._pending is not None:
            raise OptimizerError("ask() called twice: tell() the costs of the previous ask() first")
        cand = np.array(self._ask(), dtype=float)
        if cand.shape != (self._popsize, self.dim):
            raise AssertionError(f"{type(self).__name__}._ask returned shape {cand.shape}")
        cand.setflags(write=False)
        self._pending = cand
        return cand.copy()

    def tell(self, candidates: np.ndarray, costs: np.ndarray) -> None:
        """Report the costs of the candidates from the last :meth:`ask`.

        Args:
            candidates: (popsize, d) exactly as returned by ``ask``.
            costs: (popsize,) costs, lower is better; NaN means failed (ranked last).
        """
        if self._pending is None:
            raise OptimizerError("tell() without a preceding ask()")
        cand = np.asarray(candidates, dtype=float)
        if cand.shape != self._pending.shape or not np.array_equal(cand, self._pending):
            raise OptimizerError("tell() needs the candidates returned by the last ask(), unchanged and in order")
        f = np.array(costs, dtype=float, copy=True).reshape(-1)
        if f.shape != (self._popsize,):
            raise OptimizerError(f"tell() needs {self._popsize} costs, got {np.asarray(costs).size}")
        f[np.isnan(f)] = math.inf
        if self.penalise_infeasible:
            f[~self.feasible(cand)] = math.inf
        i = int(np.argmin(f))
        if f[i] < self._best_f:
            self._best_f = float(f[i])
            self._best_x = cand[i].copy()
        self._tell(self._pending, f)
        self._pending = None
        self._evaluations += self._popsize
        self._generation += 1

    def stop(self) -> dict[str, Any]:
        """Termination criteria the algorithm itself considers met (empty: keep going).

        Budgets (evaluations, wall time, target cost) belong to the caller.
        """
        return {}

    def optimize(
        self,
        evaluate: Callable[[np.ndarray], np.ndarray],
        max_evaluations: int,
        f_target: float = -math.inf,
        callback: Callable[["Optimizer"], None] | None = None,
    ) -> "Optimizer":
        """Run ask/evaluate/tell until the budget, the target or :meth:`stop`.

        Args:
            evaluate: maps (P, d) candidates to (P,) costs.
            max_evaluations: stop once this many candidates have been evaluated.
            f_target: stop once the best cost is <= this.
            callback: called with the optimiser after each generation.
        """
        while self._evaluations < max_evaluations and self._best_f > f_target and not self.stop():
            cand = self.ask()
            self.tell(cand, evaluate(cand))
            if callback is not None:
                callback(self)
        return self

    # -- state ----------------------------------------------------------------------------

    @property
    def dim(self) -> int:
        """d, number of parameters."""
        return int(self._x0.size)

    @property
    def popsize(self) -> int:
        """Candidates per ask."""
        return self._popsize

    @property
    def seed(self) -> int:
        """Seed of this optimiser's random generator."""
        return self._seed

    @property
    def sigma0(self) -> float:
        """Initial standard deviation, parameter units."""
        return self._sigma0

    @property
    def x0(self) -> np.ndarray:
        """(d,) start point."""
        return self._x0.copy()

    @property
    def lower(self) -> np.ndarray | None:
        """(d,) lower box bound, or None."""
        return None if self._lower is None else self._lower.copy()

    @property
    def upper(self) -> np.ndarray | None:
        """(d,) upper box bound, or None."""
        return None if self._upper is None else self._upper.copy()

    @property
    def best_x(self) -> np.ndarray:
        """(d,) best candidate evaluated so far (x0 before the first tell)."""
        return self._best_x.copy()

    @property
    def best_f(self) -> float:
        """Cost of :attr:`best_x` (+inf before the first tell)."""
        return self._best_f

    @property
    def evaluations(self) -> int:
        """Candidates told so far (popsize x generation)."""
        return self._evaluations

    @property
    def generation(self) -> int:
        """Completed ask/tell rounds."""
        return self._generation

    @property
    @abc.abstractmethod
    def mean(self) -> np.ndarray:
        """(d,) centre of the search distribution (PSO: centroid of the swarm)."""

    @property
    @abc.abstractmethod
    def step_size(self) -> float:
        """Current overall search scale, parameter units (CMA-ES/xNES sigma, PSO swarm spread)."""

    def feasible(self, candidates: np.ndarray) -> np.ndarray:
        """(P,) True where a candidate lies inside the box (all True without bounds)."""
        x = np.asarray(candidates, dtype=float)
        ok = np.ones(x.shape[0], dtype=bool)
        if self._lower is not None:
            ok &= np.all(x >= self._lower, axis=1)
        if self._upper is not None:
            ok &= np.all(x <= self._upper, axis=1)
        return ok

    def summary(self) -> dict[str, Any]:
        """JSON-serialisable state: settings, counters, best cost, step size, algorithm extras."""
        cfg = getattr(self, "cfg", None)
        out: dict[str, Any] = {
            "name": self.name,
            "dim": self.dim,
            "popsize": self.popsize,
            "seed": self.seed,
            "sigma0": self.sigma0,
            "bounded": self._lower is not None or self._upper is not None,
            "generation": self.generation,
            "evaluations": self.evaluations,
            "best_f": self.best_f,
            "step_size": self.step_size,
            "options": dataclasses.asdict(cfg) if cfg is not None else {},
        }
        out.update(self._summary_extra())
        return out

    def _summary_extra(self) -> dict[str, Any]:
        return {}

    # -- to implement ---------------------------------------------------------------------

    @abc.abstractmethod
    def _ask(self) -> np.ndarray:
        """(popsize, d) new candidates."""

    @abc.abstractmethod
    def _tell(self, candidates: np.ndarray, costs: np.ndarray) -> None:
        """Update from (popsize, d) candidates and (popsize,) costs (NaN already mapped to +inf)."""
