"""Optimisers behind one ask/tell contract: CMA-ES (pycma), xNES and Bratton-Kennedy PSO (our own)."""

from nao_workbench.optim.optimizers.base import OPTIMIZER_NAMES, Optimizer, OptimizerError, OptimizerName
from nao_workbench.optim.optimizers.registry import make_optimizer, options_class

__all__ = ["OPTIMIZER_NAMES", "Optimizer", "OptimizerError", "OptimizerName", "make_optimizer", "options_class"]
