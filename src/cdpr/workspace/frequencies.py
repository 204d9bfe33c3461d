"""Natural frequencies of the massive plant linearised about a static equilibrium.

With the unstretched lengths held (winches locked) the plant's accelerations near an
equilibrium are a ≈ A x for the positions x = (the EE's pose coordinates, q_{i,k}): in the
plane (p, θ) (``MassivePlant.jacobian``, central differences of the compiled right-hand side);
in space (p, φ) with φ a small rotation vector in the fixed frame, the pose turned by it
(``position_jacobian``, central differences of the plant's compiled right-hand side). The
kinetic energy is ½ ẋᵀ M ẋ with

    M = M_EE + Σ_i ρA L_i [Bᵢᵀ Bᵢ / 3,  b_k Bᵢᵀ ;  b_k Bᵢ,  I/2]

(M_EE the body's mass matrix, diag(M, M, J) in the plane; Bᵢ maps the EE's rate to the
attachment velocity q̇₀ᵢ, [I, E r_i] in the plane and [I, −[r_i]×] in space;
b_k = ∫ σ sin kπσ dσ), so the stiffness is K = −M A, symmetric for the consistent end force
(a conservative model; its asymmetry is reported). Three spectra come from K and M:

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

from ..geometry import planar
from ..plants.equilibrium import Equilibrium
from ..plants.massive_model import CableInput


@dataclass(frozen=True)
class Modes:
    """Undamped natural modes at an equilibrium.

    frequencies [Hz] (K,): the coupled modes, ascending; ee_share [-] (K,): share of each
    one's kinetic energy in the EE. ee_frequencies [Hz] (DOF,): the EE's own modes on
    quasi-static cables. cable_frequencies [Hz] (n, d m): each cable's modes with the EE held,
    ascending (in space both transverse fields and the axial one).
    asymmetry [-]: |K − Kᵀ| / |K| of the linearised stiffness."""

    frequencies: np.ndarray
    ee_share: np.ndarray
    ee_frequencies: np.ndarray
    cable_frequencies: np.ndarray
    asymmetry: float


def position_indices(n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the planar positions (p, θ, q) and of their rates in the plant's state."""
    k = 2 * n * m
    return np.r_[0:3, 6 : 6 + k], np.r_[3:6, 6 + k : 6 + 2 * k]


def mass_matrix(plant, eq: Equilibrium) -> np.ndarray:
    """M of the kinetic energy ½ ẋᵀ M ẋ in the positions (the EE's DOF, q) [kg, kg·m,
    kg·m²]."""
    model = plant.model
    n, m, d, robot = model.n, model.m, model.dimension, model.robot
    pattern = robot.pattern
    dof = pattern.DOF
    size = dof + d * n * m
    mass = np.zeros((size, size))
    mass[:dof, :dof] = pattern.mass_matrix(robot.body, eq.pose)
    r = robot.attachment_vectors(eq.pose)
    b = model.basis.b
    for i in range(n):
        rho_l = model.cable.rhoA * eq.unstretched_lengths[i]
        # q̇₀ = B rate: B's columns the point's velocity at each unit rate
        B = np.column_stack([pattern.point_velocities(r[i : i + 1], e)[0] for e in np.eye(dof)])
        mass[:dof, :dof] += rho_l * B.T @ B / 3
        for k in range(m):
            j = dof + d * (i * m + k)
            mass[:dof, j : j + d] += rho_l * b[k] * B.T
            mass[j : j + d, :dof] += rho_l * b[k] * B
            mass[j : j + d, j : j + d] += rho_l / 2 * np.eye(d)
    return mass


def position_jacobian(plant, eq: Equilibrium) -> np.ndarray:
    """∂(rate derivative, q̈)/∂(p, φ, q) at the spatial equilibrium ``eq``, its lengths held,
    by central differences (steps 1e-7 of max(|x|, 1e-3)); φ turns the pose about the fixed
    frame's axes, q' = exp(φ) q [SI]."""
    from scipy.spatial.transform import Rotation

    model = plant.model
    pattern = model.robot.pattern
    p, dof = pattern.POSE_SIZE, pattern.DOF
    lengths = eq.unstretched_lengths
    base = np.array(eq.state, dtype=float)
    modes = slice(p + dof, p + dof + model.dimension * model.n * model.m)
    x0 = np.concatenate([base[:3], np.zeros(3), base[modes]])
    turn = Rotation.from_quat(base[3:7])

    def accelerations(x):
        y = base.copy()
        y[:3] = x[:3]
        if x[3:6].any():  # only the rotation's own columns turn the pose
            y[3:7] = (Rotation.from_rotvec(x[3:6]) * turn).as_quat()
        y[modes] = x[6:]
        out = plant.rhs(y, lengths, CableInput.LENGTH)
        return np.concatenate([out[p : p + dof], out[modes.stop :]])

    jacobian = np.empty((x0.size, x0.size))
    for j in range(x0.size):
        h = max(abs(x0[j]), 1e-3) * 1e-7
        up, down = x0.copy(), x0.copy()
        up[j] += h
        down[j] -= h
        jacobian[:, j] = (accelerations(up) - accelerations(down)) / (2 * h)
    return jacobian


def natural_modes(plant, eq: Equilibrium) -> Modes:
    """The natural modes of ``plant`` (a ``MassivePlant``) about its equilibrium ``eq``."""
    stiffness, mass, asymmetry = _linearised(plant, eq)
    omega2, vectors = eigh(stiffness, mass)
    robot = plant.model.robot
    dof = robot.pattern.DOF
    body = robot.pattern.mass_matrix(robot.body, eq.pose)
    ee = vectors[:dof]
    share = np.einsum("ik,ij,jk->k", ee, body, ee)  # the vectors are M-normalised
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
    mass = mass_matrix(plant, eq)
    if model.robot.pattern is planar:
        jacobian = plant.jacobian(eq.state, eq.unstretched_lengths)
        positions, rates = position_indices(model.n, model.m)
        jacobian = jacobian[np.ix_(rates, positions)]
    else:
        jacobian = position_jacobian(plant, eq)
    stiffness = -mass @ jacobian
    asymmetry = float(np.abs(stiffness - stiffness.T).max() / np.abs(stiffness).max())
    return (stiffness + stiffness.T) / 2, mass, asymmetry


def _own_modes(plant, stiffness: np.ndarray, mass: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The EE's modes (Guyan reduction) and the cables' with the EE held [Hz]."""
    model = plant.model
    e = model.robot.pattern.DOF
    k_cc, k_ce = stiffness[e:, e:], stiffness[e:, :e]
    follow = np.vstack([np.eye(e), -np.linalg.solve(k_cc, k_ce)])  # T
    ee_omega2 = eigh(follow.T @ stiffness @ follow, follow.T @ mass @ follow, eigvals_only=True)
    size = model.dimension * model.m  # with the EE held the cables decouple: one block each
    cables = np.array(
        [
            eigh(
                k_cc[j : j + size, j : j + size],
                mass[e + j : e + j + size, e + j : e + j + size],
                eigvals_only=True,
            )
            for j in range(0, model.n * size, size)
        ]
    )
    return _hertz(ee_omega2), _hertz(cables)


def _hertz(omega2: np.ndarray) -> np.ndarray:
    return np.sqrt(np.maximum(omega2, 0.0)) / (2 * np.pi)
