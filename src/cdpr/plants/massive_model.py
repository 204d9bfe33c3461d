"""Parameters and state layout of the massive-cable plant (shared by kernel and reference).

State y = (pose, rate, q, q̇) with the pose and rate of the robot's motion pattern (planar:
(p_y, p_z, θ) and (ṗ_y, ṗ_z, θ̇); spatial: (p, quaternion) and (v, ω)) and q the modal
coordinates q_{i,k} of every cable, vectors of the pattern's points, stored as (n, m, d)
arrays (d = 2 or 3) flattened in C order.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from functools import cached_property

import numpy as np

from ..cable import CableProperties, commanded_length
from ..kernels.massive import MassiveParams
from ..robot import GRAVITY, Robot
from .galerkin import GalerkinBasis


class CableInput(IntEnum):
    """What the per-cable input u_i means."""

    TENSION_PAPER = 0  # force T [N]; L = l (1 − T/EA)  (paper's first-order law)
    TENSION_EXACT = 1  # force T [N]; L = l / (1 + T/EA) (straight elastic cable)
    LENGTH = 2  # unstretched length L [m], held


@dataclass(frozen=True)
class MassiveModel:
    """Robot, cables and discretisation of the massive-cable plant.

    consistent: EE coupled through the Galerkin equation of the q₀ trial function (Ritz);
    otherwise through the end force n_i(1) of the truncated series (the paper's form).
    tension_only: N = EA max(ν − 1, 0), else bilateral N = EA (ν − 1).
    strain_stop: strain ν − 1 at which the plant stops as a runaway [-] (no cable survives it;
    the physical limit of a scenario, ``massive.strain_limit``, is reported, not enforced).
    """

    robot: Robot
    cable: CableProperties
    basis: GalerkinBasis
    gravity: float = GRAVITY
    tension_only: bool = True
    consistent: bool = True
    strain_stop: float = 1.0

    @property
    def n(self) -> int:
        return self.robot.n_cables

    @property
    def m(self) -> int:
        return self.basis.modes

    @property
    def dimension(self) -> int:
        """Coordinates of a point, and of a cable's modal vector q_{i,k} (2 or 3)."""
        return self.robot.pattern.DIMENSION

    @property
    def state_size(self) -> int:
        pattern = self.robot.pattern
        return pattern.POSE_SIZE + pattern.DOF + 2 * self.dimension * self.n * self.m

    def split(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Views (pose, pose rate, q, q̇) of a state; q and q̇ have shape (n, m, d). A state's
        derivative splits alike, its first part the pose's derivative."""
        pattern = self.robot.pattern
        p, e = pattern.POSE_SIZE, pattern.POSE_SIZE + pattern.DOF
        k = self.dimension * self.n * self.m
        shape = (self.n, self.m, self.dimension)
        return y[:p], y[p:e], y[e : e + k].reshape(shape), y[e + k :].reshape(shape)

    def join(self, pose, rate, q, qdot) -> np.ndarray:
        return np.concatenate([pose, rate, np.ravel(q), np.ravel(qdot)]).astype(float)

    def chords(self, pose: np.ndarray) -> np.ndarray:
        """q_{i,0} = p + r_i − x_i for every cable [m], shape (n, DIMENSION)."""
        r = self.robot
        return pose[: r.pattern.DIMENSION] + r.attachment_vectors(pose) - r.anchors

    def lengths(self, pose: np.ndarray, u: np.ndarray, kind: CableInput) -> np.ndarray:
        """Unstretched lengths L_i [m] for the input u under its law:
        paper L = l (1 − T/EA), exact L = l / (1 + T/EA), or L = u held."""
        if kind is CableInput.LENGTH:
            return np.asarray(u, dtype=float)
        chord = np.linalg.norm(self.chords(pose), axis=1)
        law = "paper" if kind is CableInput.TENSION_PAPER else "exact"
        return commanded_length(u, chord, self.cable.EA, law)

    def excess(self, pose: np.ndarray, u: np.ndarray, kind: CableInput) -> np.ndarray:
        """Chord minus unstretched length, l_i − L_i [m], formed without cancellation."""
        chord = np.linalg.norm(self.chords(pose), axis=1)
        u = np.asarray(u, dtype=float)
        if kind is CableInput.LENGTH:
            return chord - u
        if kind is CableInput.TENSION_PAPER:
            return chord * u / self.cable.EA
        return self.lengths(pose, u, kind) * u / self.cable.EA

    def rhs_work(self):
        """Scratch of ``compiled_rhs`` for this model's motion pattern."""
        if self.dimension == 2:
            from ..kernels.massive import make_rhs_work as make
        else:
            from ..kernels.massive_spatial import make_spatial_rhs_work as make
        return make(self.n, self.m, self.basis.quadrature)

    def compiled_rhs(self, state, u, kind, out, forces, lowest, slack, work, failure):
        """The pattern's compiled right-hand side at ``state`` under the input u (``kind``) into
        out, with the forces on the cables' ends (n, d) [N], the smallest tension along each
        cable (n,) [N] and whether it is slack (n,); work from ``rhs_work``. Returns (status,
        the largest tension along each cable (n,) [N])."""
        if self.dimension == 2:
            from ..kernels.massive import massive_rhs

            status = massive_rhs(state, u, int(kind), self.params, out, forces, lowest, slack,
                                 work, failure)  # fmt: skip
            return status, work.ends[:, 5]
        from ..kernels.massive_spatial import spatial_massive_rhs

        body = self.robot.body
        status = spatial_massive_rhs(
            state, u, int(kind), self.params, np.asarray(body.inertia, dtype=float),
            np.asarray(body.com, dtype=float), out, forces, lowest, slack, work, failure,
        )  # fmt: skip
        return status, work.ends[:, 7]

    @cached_property
    def params(self) -> MassiveParams:
        """The parameters of the compiled kernels (``cdpr.kernels.massive.MassiveParams``)."""
        r, c, b = self.robot, self.cable, self.basis
        return MassiveParams(
            anchors=r.anchors,
            attachments=r.attachments,
            mass=float(r.mass),
            # a spatial robot's tensor: no plant kernel takes it yet (the cable statics,
            # which the spatial sag margin uses, read the cable's entries alone)
            inertia=float(r.inertia) if np.ndim(r.inertia) == 0 else np.nan,
            gravity=float(self.gravity),
            EA=float(c.EA),
            rhoA=float(c.rhoA),
            damping=float(c.damping),
            weights=b.weights,
            kpi_cos=np.ascontiguousarray(b.k_pi[:, None] * b.cos_table),
            w_cos=np.ascontiguousarray(b.weights[None, :] * b.cos_table),
            k_pi=b.k_pi,
            kpi_end=b.k_pi * b.end_sign,
            b=b.b,
            g=b.g,
            end_mass_fraction=float(b.end_mass_fraction),
            tension_only=bool(self.tension_only),
            consistent=bool(self.consistent),
            strain_stop=float(self.strain_stop),
        )
