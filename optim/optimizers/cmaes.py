"""CMA-ES through pycma (package ``cma``), wrapped in the project's ask/tell contract.

The wrapper keeps pycma quiet and self-contained:
    * ``verbose=-9`` (and ``verb_disp = verb_log = verb_plot = 0``): no console output and no
      ``outcmaes/`` files; ``signals_filename=None``: never reads ``cma_signals.in``;
    * ``randn`` draws from this optimiser's own ``numpy.random.Generator`` and ``seed=nan``,
      so pycma never seeds or draws from the global ``np.random``;
    * box bounds go to pycma's ``bounds`` option (its ``BoundTransform`` returns in-box samples).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import cma
import numpy as np

from nao_workbench.optim.optimizers.base import Optimizer, OptimizerError

__all__ = ["CMAESCfg", "CMAES", "MANAGED_PYCMA_OPTIONS"]

MANAGED_PYCMA_OPTIONS: tuple[str, ...] = (
    "popsize",
    "seed",
    "randn",
    "bounds",
    "verbose",
    "verb_disp",
    "verb_log",
    "verb_plot",
    "verb_filenameprefix",
    "verb_append",
    "signals_filename",
    "CMA_diagonal",
    "CMA_diagonal_decoding",
)
"""pycma options this wrapper sets itself (use the constructor arguments or CMAESCfg fields)."""

_NO_TOL_STOPS: dict[str, Any] = {
    "tolfun": 0.0,
    "tolfunhist": 0.0,
    "tolfunrel": 0.0,
    "tolx": 0.0,
    "tolstagnation": 10**12,
    "tolflatfitness": 10**12,
}


@dataclass(frozen=True)
class CMAESCfg:
    """CMA-ES settings (record them with every run).

    Attributes:
        diagonal: separable CMA-ES (pycma ``CMA_diagonal=True``): diagonal covariance,
            larger learning rates; False is full CMA-ES (the paper's setting).
        diagonal_decoding: dd-CMA (pycma ``CMA_diagonal_decoding=1``).
        tol_stops: keep pycma's f- and x-based stops (tolfun, tolfunhist, tolx, tolstagnation,
            tolflatfitness); False turns them off for fixed-budget runs.
        pycma_options: further pycma options by name (see ``cma.CMAOptions()``), except those in
            :data:`MANAGED_PYCMA_OPTIONS`.
    """

    diagonal: bool = False
    diagonal_decoding: bool = False
    tol_stops: bool = True
    pycma_options: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("diagonal", "diagonal_decoding", "tol_stops"):
            if not isinstance(getattr(self, name), bool):
                raise OptimizerError(f"CMAESCfg.{name} must be True or False, got {getattr(self, name)!r}")
        if not isinstance(self.pycma_options, dict):
            raise OptimizerError(f"CMAESCfg.pycma_options must be a dict, got {type(self.pycma_options).__name__}")
        known = set(cma.CMAOptions.defaults())
        unknown = sorted(k for k in self.pycma_options if k not in known)
        if unknown:
            raise OptimizerError(
                f"unknown pycma option(s) {', '.join(unknown)}; valid names are the keys of cma.CMAOptions()"
            )
        managed = sorted(k for k in self.pycma_options if k in MANAGED_PYCMA_OPTIONS)
        if managed:
            raise OptimizerError(
                f"pycma option(s) {', '.join(managed)} are set by the wrapper; use popsize/seed/lower/upper "
                "and the CMAESCfg fields diagonal, diagonal_decoding instead"
            )
        object.__setattr__(self, "pycma_options", dict(self.pycma_options))


class CMAES(Optimizer):
    """CMA-ES (pycma) with the project's ask/tell contract.

    Args:
        x0: (d,) start mean.
        sigma0: initial step size (pycma: the optimum should lie within x0 +- 3 sigma0).
        popsize: lam; None = pycma's default 4 + floor(3 ln d).
        seed: seed of the sampler.
        lower, upper: optional box, passed to pycma's ``bounds``.
        cfg: :class:`CMAESCfg`.
    """

    name = "cmaes"
    penalise_infeasible = False  # pycma's BoundTransform already samples inside the box

    def __init__(
        self,
        x0: np.ndarray,
        sigma0: float,
        popsize: int | None = None,
        seed: int = 0,
        lower: np.ndarray | float | None = None,
        upper: np.ndarray | float | None = None,
        cfg: CMAESCfg = CMAESCfg(),
    ) -> None:
        if not isinstance(cfg, CMAESCfg):
            raise OptimizerError(f"cfg must be a CMAESCfg, got {type(cfg).__name__}")
        d = np.asarray(x0).size
        default = 4 + int(math.floor(3.0 * math.log(max(d, 1))))
        super().__init__(x0, sigma0, default if popsize is None else popsize, seed, lower, upper)
        self.cfg = cfg
        rng = self._rng
        opts: dict[str, Any] = {
            "popsize": self.popsize,
            "seed": math.nan,
            "randn": lambda lam, n: rng.standard_normal((lam, n)),
            "verbose": -9,
            "verb_disp": 0,
            "verb_log": 0,
            "verb_plot": 0,
            "signals_filename": None,
            "CMA_diagonal": cfg.diagonal,
            "CMA_diagonal_decoding": 1 if cfg.diagonal_decoding else 0,
        }
        if self._lower is not None or self._upper is not None:
            opts["bounds"] = [
                None if self._lower is None else list(self._lower),
                None if self._upper is None else list(self._upper),
            ]
        if not cfg.tol_stops:
            opts.update(_NO_TOL_STOPS)
        opts.update(cfg.pycma_options)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self._es = cma.CMAEvolutionStrategy(np.array(self._x0), self._sigma0, opts)

    @property
    def mean(self) -> np.ndarray:
        return np.array(self._es.result.xfavorite, dtype=float)

    @property
    def step_size(self) -> float:
        return float(self._es.sigma)

    @property
    def es(self) -> cma.CMAEvolutionStrategy:
        """The wrapped pycma object (read its state; do not ask/tell it directly)."""
        return self._es

    def _ask(self) -> np.ndarray:
        return np.array(self._es.ask(), dtype=float)

    def _tell(self, candidates: np.ndarray, costs: np.ndarray) -> None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self._es.tell([np.array(x) for x in candidates], costs.tolist())

    def stop(self) -> dict[str, Any]:
        if self.generation == 0:
            return {}
        return {str(k): v for k, v in dict(self._es.stop()).items()}

    def _summary_extra(self) -> dict[str, Any]:
        return {
            "sigma": float(self._es.sigma),
            "covariance_condition": float(self._es.sm.condition_number),
        }
