"""The optimiser registry: names -> (class, options dataclass), and :func:`make_optimizer`."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from nao_workbench.optim.optimizers.base import OPTIMIZER_NAMES, Optimizer, OptimizerError
from nao_workbench.optim.optimizers.cmaes import CMAES, CMAESCfg
from nao_workbench.optim.optimizers.pso import PSO, PSOCfg
from nao_workbench.optim.optimizers.xnes import XNES, XNESCfg

__all__ = ["make_optimizer", "options_class", "elitist_options"]


def elitist_options(algorithm: str, options: dict[str, Any] | None = None) -> dict[str, Any]:
    """``options`` (the algorithm's option fields) with pycma's ``CMA_elitist`` on for CMA-ES (unless the options set
    it): the best candidate so far stays in the population. PSO keeps its bests by design, xNES has no such option:
    their options are returned as they are."""
    out = dict(options or {})
    if algorithm == "cmaes":
        out["pycma_options"] = {"CMA_elitist": True, **out.get("pycma_options", {})}
    return out


def options_class(name: str) -> type:
    """The frozen options dataclass of optimiser ``name``."""
    return _registry(name)[1]


def _registry(name: str) -> tuple[Callable[..., Optimizer], type]:
    if name == "cmaes":
        return CMAES, CMAESCfg
    if name == "xnes":
        return XNES, XNESCfg
    if name == "pso":
        return PSO, PSOCfg
    raise OptimizerError(f"unknown optimiser {name!r}; valid optimisers: {', '.join(OPTIMIZER_NAMES)}")


def make_optimizer(
    name: str,
    x0: np.ndarray,
    sigma0: float,
    popsize: int | None = None,
    seed: int = 0,
    *,
    lower: np.ndarray | float | None = None,
    upper: np.ndarray | float | None = None,
    **options: Any,
) -> Optimizer:
    """Build an optimiser by name.

    Args:
        name: one of :data:`OPTIMIZER_NAMES` (``"cmaes"``, ``"xnes"``, ``"pso"``).
        x0: (d,) start mean, parameter units (the least-squares basis parameters).
        sigma0: initial standard deviation, parameter units (paper: 0.06).
        popsize: candidates per generation; None = the algorithm's default
            (CMA-ES and xNES 4 + floor(3 ln d), PSO 50; the paper uses 50 for all three).
        seed: seed of the optimiser's own random generator.
        lower, upper: optional box bounds, scalars or (d,).
        **options: fields of the algorithm's options dataclass
            (:class:`optim.optimizers.cmaes.CMAESCfg`, :class:`optim.optimizers.xnes.XNESCfg`, :class:`optim.optimizers.pso.PSOCfg`).
    """
    cls, cfg_cls = _registry(name)
    valid = [f.name for f in dataclasses.fields(cfg_cls)]
    unknown = sorted(set(options) - set(valid))
    if unknown:
        raise OptimizerError(
            f"unknown option(s) {', '.join(unknown)} for optimiser {name!r}; valid options: {', '.join(valid)}"
        )
    cfg = cfg_cls(**options)
    return cls(x0, sigma0, popsize=popsize, seed=seed, lower=lower, upper=upper, cfg=cfg)
