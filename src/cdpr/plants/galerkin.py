"""The Galerkin basis of one cable: trial functions σ and sin(kπσ), k = 1..m, on σ ∈ [0, 1].

p(σ) = q₀ σ + Σₖ sin(kπσ) q_k. Projections used by the model:
b_k = ∫ σ sin(kπσ) dσ = (−1)^{k+1}/(kπ),  g_k = ∫ sin(kπσ) dσ = (1 − (−1)^k)/(kπ),
∫ sin(jπσ) sin(kπσ) dσ = δ_jk/2. Integrals of the axial force use Gauss–Legendre points.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np


@dataclass(frozen=True)
class GalerkinBasis:
    """Tables of the basis for ``modes`` sine modes and ``quadrature`` Gauss–Legendre points."""

    modes: int
    quadrature: int
    nodes: np.ndarray  # σ_q, (Q,)
    weights: np.ndarray  # w_q, (Q,), sum 1
    k_pi: np.ndarray  # kπ, (m,)
    cos_table: np.ndarray  # cos(kπσ_q), (m, Q)
    b: np.ndarray  # b_k, (m,)
    g: np.ndarray  # g_k, (m,)
    end_sign: np.ndarray  # cos(kπ) = (−1)^k, (m,)

    @classmethod
    def build(cls, modes: int, quadrature: int | None = None) -> GalerkinBasis:
        """The basis for ``modes`` modes; built once per size and shared, so never modify it."""
        if modes < 1:
            raise ValueError(f"modes must be ≥ 1, got {modes}")
        return _build(cls, int(modes), int(quadrature or 2 * modes + 4))

    @classmethod
    def _tables(cls, modes: int, quadrature: int) -> GalerkinBasis:
        x, w = np.polynomial.legendre.leggauss(quadrature)
        nodes, weights = (x + 1) / 2, w / 2
        k = np.arange(1, modes + 1)
        k_pi = k * np.pi
        sign = (-1.0) ** k
        return cls(
            modes=modes,
            quadrature=quadrature,
            nodes=nodes,
            weights=weights,
            k_pi=k_pi,
            cos_table=np.cos(np.outer(k_pi, nodes)),
            b=-sign / k_pi,
            g=(1 - sign) / k_pi,
            end_sign=sign,
        )

    @property
    def end_mass_fraction(self) -> float:
        """1/3 − 2 Σ b_k²: share of the cable mass ρA L felt at the EE end [-] (→ 0 as m → ∞)."""
        return 1.0 / 3.0 - 2.0 * float(np.sum(self.b**2))

    def sines(self, sigma: np.ndarray) -> np.ndarray:
        """sin(kπσ) at the given σ, shape (len(σ), m)."""
        return np.sin(np.outer(np.asarray(sigma, dtype=float), self.k_pi))

    def shape(self, q0: np.ndarray, q: np.ndarray, sigma: np.ndarray) -> np.ndarray:
        """Positions p(σ) relative to the anchor [m], shape (len(σ), 2); q: (m, 2)."""
        sigma = np.asarray(sigma, dtype=float)
        return np.outer(sigma, q0) + self.sines(sigma) @ q

    def project(self, displacement) -> np.ndarray:
        """Sine coefficients q_k = 2 ∫ d(σ) sin(kπσ) dσ of a function d: σ ↦ (.., 2) [m]."""
        nodes, weights = np.polynomial.legendre.leggauss(4 * self.modes + 16)
        sigma, w = (nodes + 1) / 2, weights / 2
        return 2 * (self.sines(sigma) * w[:, None]).T @ displacement(sigma)


@lru_cache(maxsize=64)
def _build(cls: type[GalerkinBasis], modes: int, quadrature: int) -> GalerkinBasis:
    return cls._tables(modes, quadrature)
