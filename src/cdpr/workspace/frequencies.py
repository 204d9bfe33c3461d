"""Natural frequencies of the massive plant linearised about a static equilibrium.

With the unstretched lengths held (winches locked) the plant's accelerations near an
equilibrium are a ≈ A x for the positions x = (p, θ, q_{i,k}) (``MassivePlant.jacobian``,
central differences of the compiled right-hand side). The kinetic energy is ½ ẋᵀ M ẋ with

    M = diag(M, M, J) + Σ_i ρA L_i [Bᵢᵀ Bᵢ / 3,  b_k Bᵢᵀ ;  b_k Bᵢ,  I/2]

(Bᵢ = [I, E r_i] maps (ṗ, θ̇) to the attachment velocity q̇₀ᵢ, b_k = ∫ σ sin kπσ dσ), so the
stiffness is K = −M A, symmetric for the consistent end force (a conservative model; its
asymmetry is reported). Three spectra come from K and M:

- the coupled modes, K v = ω² M v, with the share of each mode's kinetic energy in the EE;
- the EE's own modes: the cables follow the EE quasi-statically (Guyan reduction onto (p, θ):
  K_EE = K_ee − K_ec K_cc⁻¹ K_ce, M_EE = Tᵀ M T with T = [I; −K_cc⁻¹ K_ce]), which keeps the
  cables' sag compliance and part of their mass;
- the cables' own modes with the EE held (K_cc, M_cc): each cable between fixed ends, the
  spectrum Irvine and Caughey give for a sagging cable.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh

from ..geometry.planar import perp
from ..plants.equilibrium import Equilibrium


@dataclass(frozen=True)
class Modes:
    """Undamped natural modes at an equilibrium.

    frequencies [Hz] (K,): the coupled modes, ascending; ee_share [-] (K,): share of each
    one's kinetic energy in the EE. ee_frequencies [Hz] (3,): the EE's own modes on
    quasi-static cables. cable_frequencies [Hz] (n, 2m): each cable's modes with the EE held,
    ascending.
    asymmetry [-]: |K − Kᵀ| / |K| of the linearised stiffness."""

    frequencies: np.ndarray
    ee_share: np.ndarray
    ee_frequencies: np.ndarray
    cable_frequencies: np.ndarray
    asymmetry: float


def position_indices(n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the positions (p, θ, q) and of their rates in the plant's state."""
    k = 2 * n * m
    return np.r_[0:3, 6 : 6 + k], np.r_[3:6, 6 + k : 6 + 2 * k]


def mass_matrix(plant, eq: Equilibrium) -> np.ndarray:
    """M of the kinetic energy ½ ẋᵀ M ẋ in the positions (p, θ, q) [kg, kg·m, kg·m²]."""
    model = plant.model
    n, m, robot = model.n, model.m, model.robot
    size = 3 + 2 * n * m
    mass = np.zeros((size, size))
    mass[0, 0] = mass[1, 1] = robot.mass
    mass[2, 2] = robot.inertia
    r = robot.attachment_vectors(eq.pose)
    b = model.basis.b
    for i in range(n):
        rho_l = model.cable.rhoA * eq.unstretched_lengths[i]
        B = np.column_stack([np.eye(2), perp(r[i])])  # q̇₀ = B (ṗ, θ̇)
        mass[:3, :3] += rho_l * B.T @ B / 3
        for k in range(m):
            j = 3 + 2 * (i * m + k)
            mass[:3, j : j + 2] += rho_l * b[k] * B.T
            mass[j : j + 2, :3] += rho_l * b[k] * B
            mass[j : j + 2, j : j + 2] += rho_l / 2 * np.eye(2)
    return mass


def natural_modes(plant, eq: Equilibrium) -> Modes:
    """The natural modes of ``plant`` (a ``MassivePlant``) about its equilibrium ``eq``."""
    stiffness, mass, asymmetry = _linearised(plant, eq)
    omega2, vectors = eigh(stiffness, mass)
    robot = plant.model.robot
    ee = np.array([robot.mass, robot.mass, robot.inertia])
    share = (ee[:, None] * vectors[:3] ** 2).sum(axis=0)  # the vectors are M-normalised
    ee_hertz, cable_hertz = _own_modes(plant, stiffness, mass)
    return Modes(_hertz(omega2), share, ee_hertz, cable_hertz, asymmetry)


def own_modes(plant, eq: Equilibrium) -> tuple[np.ndarray, np.ndarray]:
    """``natural_modes``' EE modes on quasi-static cables (3,) and cables' modes with the EE
    held (n, 2m) [Hz], without the coupled spectrum (its eigenvectors cost the most)."""
    stiffness, mass, _ = _linearised(plant, eq)
    return _own_modes(plant, stiffness, mass)


def _linearised(plant, eq: Equilibrium) -> tuple[np.ndarray, np.ndarray, float]:
    """The symmetrised stiffness K, the mass matrix M and K's asymmetry at ``eq``."""
    model = plant.model
    jacobian = plant.jacobian(eq.state, eq.unstretched_lengths)
    positions, rates = position_indices(model.n, model.m)
    mass = mass_matrix(plant, eq)
    stiffness = -mass @ jacobian[np.ix_(rates, positions)]
    asymmetry = float(np.abs(stiffness - stiffness.T).max() / np.abs(stiffness).max())
    return (stiffness + stiffness.T) / 2, mass, asymmetry


def _own_modes(plant, stiffness: np.ndarray, mass: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The EE's modes (Guyan reduction) and the cables' with the EE held [Hz]."""
    model = plant.model
    k_cc, k_ce = stiffness[3:, 3:], stiffness[3:, :3]
    follow = np.vstack([np.eye(3), -np.linalg.solve(k_cc, k_ce)])  # T
    ee_omega2 = eigh(follow.T @ stiffness @ follow, follow.T @ mass @ follow, eigvals_only=True)
    size = 2 * model.m  # with the EE held the cables decouple: one block each
    cables = np.array(
        [
            eigh(
                k_cc[j : j + size, j : j + size],
                mass[3 + j : 3 + j + size, 3 + j : 3 + j + size],
                eigvals_only=True,
            )
            for j in range(0, model.n * size, size)
        ]
    )
    return _hertz(ee_omega2), _hertz(cables)


def _hertz(omega2: np.ndarray) -> np.ndarray:
    return np.sqrt(np.maximum(omega2, 0.0)) / (2 * np.pi)
