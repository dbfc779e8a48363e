"""Exponential natural evolution strategy (xNES, Glasmachers et al. 2010), with optional
adaptation sampling (xNES-as; Wierstra et al. JMLR 2014, Schaul BBOB 2012).

Search distribution N(mu, sigma^2 B B^T) with det B = 1. One generation (minimisation):

1. sample s_k ~ N(0, I), z_k = mu + sigma B s_k;
2. rank by cost, best first; utility of rank i:
   u_i = max(0, ln(lam/2 + 1) - ln i) / sum_j max(0, ln(lam/2 + 1) - ln j) - 1/lam;
3. G_delta = sum u_i s_i, G_M = sum u_i (s_i s_i^T - I), G_sigma = tr(G_M)/d, G_B = G_M - G_sigma I;
4. mu += eta_mu sigma B G_delta, sigma *= exp(eta_sigma/2 G_sigma), B = B expm(eta_B/2 G_B).

Defaults: lam = 4 + floor(3 ln d), eta_mu = 1, eta_sigma = eta_B = (9 + 3 ln d)/(5 d sqrt d).
Adaptation sampling (generation t >= 2, before the update) tests whether the step size the
previous update would have reached with 1.5 eta_sigma, sigma' = sigma_t (sigma_t/sigma_{t-1})^(1/2),
would have ranked the current samples better (weighted Mann-Whitney test, importance weights
w_k = r^d exp(-(r^2 - 1)|s_k|^2 / 2), r = sigma_t/sigma'); if p < rho it decays
eta_sigma <- (1 - c) eta_sigma + c eta_sigma_init, else grows eta_sigma <- min(1, (1 + c) eta_sigma),
with c = 0.1 and rho = 1/2 - 1/(3(d + 1)). Only eta_sigma is adapted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from nao_workbench.optim.optimizers.base import Optimizer, OptimizerError, check_number

__all__ = [
    "XNESCfg",
    "XNES",
    "default_popsize",
    "default_learning_rate",
    "utilities",
    "adaptation_sampling_p_value",
]


def default_popsize(dim: int) -> int:
    """lam = 4 + floor(3 ln d)."""
    return 4 + int(math.floor(3.0 * math.log(dim)))


def default_learning_rate(dim: int) -> float:
    """eta_sigma = eta_B = (9 + 3 ln d) / (5 d sqrt(d))."""
    return (9.0 + 3.0 * math.log(dim)) / (5.0 * dim * math.sqrt(dim))


def utilities(popsize: int) -> np.ndarray:
    """(lam,) rank-based utilities, best rank first; they sum to 0."""
    lam = int(popsize)
    ranks = np.arange(1, lam + 1)
    raw = np.maximum(0.0, math.log(lam / 2.0 + 1.0) - np.log(ranks))
    return raw / raw.sum() - 1.0 / lam


def adaptation_sampling_p_value(s_sorted: np.ndarray, sigma: float, sigma_prev: float) -> float:
    """p-value of the weighted Mann-Whitney test of adaptation sampling.

    Args:
        s_sorted: (lam, d) local-coordinate samples, best first.
        sigma: current step size sigma_t.
        sigma_prev: previous step size sigma_{t-1}.

    Returns:
        Phi((U - E[U]) / sqrt(Var[U])); small means the 1.5x-eta_sigma step would rank worse.
    """
    lam, d = s_sorted.shape
    r = math.sqrt(sigma_prev / sigma)  # sigma / sigma', sigma' = sigma (sigma / sigma_prev)^(1/2)
    log_w = d * math.log(r) - 0.5 * (r * r - 1.0) * np.einsum("ij,ij->i", s_sorted, s_sorted)
    w = np.exp(log_w)
    rank_from_worst = np.arange(lam, 0, -1, dtype=float)  # best sample has rank lam, worst 1
    n, n_w = float(lam), float(w.sum())
    u_stat = float(np.dot(w, rank_from_worst - 0.5))
    mean = n * n_w / 2.0
    std = math.sqrt(n * n_w * (n + n_w + 1.0) / 12.0)
    return 0.5 * (1.0 + math.erf((u_stat - mean) / (std * math.sqrt(2.0))))


@dataclass(frozen=True)
class XNESCfg:
    """xNES settings (record them with every run).

    Attributes:
        adaptation_sampling: adapt eta_sigma online (xNES-as); False is plain xNES.
        eta_mu: mean learning rate.
        eta_sigma: initial step-size learning rate; None = (9 + 3 ln d)/(5 d sqrt d).
        eta_b: shape learning rate; None = the same default as eta_sigma.
        as_c: adaptation-sampling rate change c' per generation.
        as_rho: adaptation-sampling significance level; None = 1/2 - 1/(3(d + 1)).
        tol_sigma: stop when sigma * ||B||_2 < tol_sigma (parameter units).
    """

    adaptation_sampling: bool = False
    eta_mu: float = 1.0
    eta_sigma: float | None = None
    eta_b: float | None = None
    as_c: float = 0.1
    as_rho: float | None = None
    tol_sigma: float = 1e-14

    def __post_init__(self) -> None:
        if not isinstance(self.adaptation_sampling, bool):
            raise OptimizerError(f"XNESCfg.adaptation_sampling must be True or False, got {self.adaptation_sampling!r}")
        check_number("XNESCfg.eta_mu", self.eta_mu, 0.0, 2.0)
        for name in ("eta_sigma", "eta_b"):
            if getattr(self, name) is not None:
                check_number(f"XNESCfg.{name}", getattr(self, name), 0.0, 1.0)
        check_number("XNESCfg.as_c", self.as_c, 0.0, 1.0, high_open=True)
        if self.as_rho is not None:
            check_number("XNESCfg.as_rho", self.as_rho, 0.0, 1.0, high_open=True)
        check_number("XNESCfg.tol_sigma", self.tol_sigma, 0.0, math.inf, low_open=False)


def _expm_symmetric(m: np.ndarray) -> np.ndarray:
    vals, vecs = np.linalg.eigh(0.5 * (m + m.T))
    return (vecs * np.exp(vals)) @ vecs.T


class XNES(Optimizer):
    """xNES with ask/tell (see module docstring for the update).

    Args:
        x0: (d,) start mean.
        sigma0: initial step size (B = I, so the initial covariance is sigma0^2 I).
        popsize: lam; None = 4 + floor(3 ln d).
        seed: seed of the sampler.
        lower, upper: optional box; samples outside get cost +inf.
        cfg: :class:`XNESCfg`.
    """

    name = "xnes"

    def __init__(
        self,
        x0: np.ndarray,
        sigma0: float,
        popsize: int | None = None,
        seed: int = 0,
        lower: np.ndarray | float | None = None,
        upper: np.ndarray | float | None = None,
        cfg: XNESCfg = XNESCfg(),
    ) -> None:
        if not isinstance(cfg, XNESCfg):
            raise OptimizerError(f"cfg must be an XNESCfg, got {type(cfg).__name__}")
        d = np.asarray(x0).size
        super().__init__(x0, sigma0, default_popsize(max(d, 1)) if popsize is None else popsize, seed, lower, upper)
        self.cfg = cfg
        d = self.dim
        self._mu = np.array(self._x0)
        self._sigma = self._sigma0
        self._sigma_prev: float | None = None
        self._b = np.eye(d)
        self._eta_mu = float(cfg.eta_mu)
        self._eta_sigma_init = float(cfg.eta_sigma) if cfg.eta_sigma is not None else default_learning_rate(d)
        self._eta_sigma = self._eta_sigma_init
        self._eta_b = float(cfg.eta_b) if cfg.eta_b is not None else default_learning_rate(d)
        self._rho = float(cfg.as_rho) if cfg.as_rho is not None else 0.5 - 1.0 / (3.0 * (d + 1))
        self._utilities = utilities(self.popsize)
        self._s: np.ndarray | None = None

    @property
    def mean(self) -> np.ndarray:
        return self._mu.copy()

    @property
    def step_size(self) -> float:
        return self._sigma

    @property
    def sigma(self) -> float:
        """Scalar step size sigma."""
        return self._sigma

    @property
    def shape_matrix(self) -> np.ndarray:
        """(d, d) B with det B = 1."""
        return self._b.copy()

    @property
    def covariance(self) -> np.ndarray:
        """(d, d) sigma^2 B B^T."""
        return self._sigma**2 * (self._b @ self._b.T)

    @property
    def eta_sigma(self) -> float:
        """Current step-size learning rate (changes only with adaptation sampling)."""
        return self._eta_sigma

    def _ask(self) -> np.ndarray:
        self._s = self._rng.standard_normal((self.popsize, self.dim))
        return self._mu + self._sigma * (self._s @ self._b.T)

    def _tell(self, candidates: np.ndarray, costs: np.ndarray) -> None:
        assert self._s is not None
        order = np.argsort(costs, kind="stable")
        s = self._s[order]
        u = self._utilities
        d = self.dim
        if self.cfg.adaptation_sampling and self._sigma_prev is not None:
            p = adaptation_sampling_p_value(s, self._sigma, self._sigma_prev)
            c = self.cfg.as_c
            if p < self._rho:
                self._eta_sigma = (1.0 - c) * self._eta_sigma + c * self._eta_sigma_init
            else:
                self._eta_sigma = min(1.0, (1.0 + c) * self._eta_sigma)
        g_delta = u @ s
        g_m = (s.T * u) @ s - u.sum() * np.eye(d)
        g_sigma = float(np.trace(g_m)) / d
        g_b = g_m - g_sigma * np.eye(d)
        self._mu = self._mu + self._eta_mu * self._sigma * (self._b @ g_delta)
        self._sigma_prev = self._sigma
        self._sigma = self._sigma * math.exp(0.5 * self._eta_sigma * g_sigma)
        self._b = self._b @ _expm_symmetric(0.5 * self._eta_b * g_b)
        self._s = None

    def stop(self) -> dict[str, Any]:
        scale = self._sigma * float(np.linalg.norm(self._b, 2))
        if scale < self.cfg.tol_sigma:
            return {"tol_sigma": scale}
        return {}

    def _summary_extra(self) -> dict[str, Any]:
        return {
            "sigma": self._sigma,
            "eta_sigma": self._eta_sigma,
            "eta_sigma_init": self._eta_sigma_init,
            "eta_b": self._eta_b,
            "adaptation_sampling": self.cfg.adaptation_sampling,
        }
