"""The grid of EE poses of a workspace map and what is computed at each pose.

At each pose (y, z, θ), for the static wrench w = (0, M g, 0) the cables must supply:

- massless cables: the exact tension margin (``feasibility``), whether W is singular, and the
  condition number of W with its moment row divided by the EE's radius of gyration √(J/M)
  (so that both rows are forces per unit acceleration);
- massive cables: the exact margin of the sagging cables' statics (``sag``, with
  ``statics_modes`` sine modes and the consistent end force);
- the natural modes of the massive plant (the scenario's ``[massive]`` options) linearised
  about its own start equilibrium there (tensions nearest Pott's distribution, as a run would
  start), when that equilibrium exists (``frequencies``): the lowest coupled ones, the EE's
  own on quasi-static cables and the cables' own with the EE held.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MODES_KEPT = 6
"""Natural frequencies stored per pose (the lowest ones) [-]."""
SHORTEST_CHORD = 0.01
"""Poses where a cable is shorter than this share of the frame's span are not evaluated (the
attachment point sits on its anchor) [-]."""
STATICS_MODES = 16
"""Sine modes of the sagging-cable statics: the EE-end tensions then agree with Irvine's
elastic catenary to ≤ 1e-6 for the paper's cables at 500 N or more (docs/workspace.md) [-]."""


@dataclass(frozen=True)
class Grid:
    """EE positions y, z [m] (each ascending, every ``step``) and orientations theta [rad]."""

    y: np.ndarray
    z: np.ndarray
    theta: np.ndarray
    step: float

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.theta.size, self.z.size, self.y.size)

    def poses(self) -> np.ndarray:
        """Every pose (θ, z, y order, y fastest) as rows (y, z, θ) [m, m, rad]."""
        t, z, y = np.meshgrid(self.theta, self.z, self.y, indexing="ij")
        return np.column_stack([y.ravel(), z.ravel(), t.ravel()])


POINTS_ACROSS = 150
"""The default step is the largest of 1, 2, 2.5, 5 × 10^k [m] that puts at least this many
poses across the frame's width [-] (0.25 m for the paper's case 1, 0.05 m for case 2)."""


def default_step(robot) -> float:
    """The grid step [m] of ``POINTS_ACROSS``."""
    width = float(np.ptp(robot.anchors, axis=0).max()) / POINTS_ACROSS
    decade = 10.0 ** np.floor(np.log10(width))
    return float(max(f * decade for f in (1.0, 2.0, 2.5, 5.0) if f * decade <= width * 1.000001))


MAX_POSES = 1_000_000
"""Most poses of one map [-]: 10 to 25 ms each on one core (the sagging cables' statics and
the natural modes), hours on a few cores."""
POSE_BYTES = 1024
"""Memory of one pose of a map [B]: the 13 stored quantities (171 B) in the parts, the
assembled dataset, the NetCDF writer and the figures, and the pose itself (traced peaks of
146, 224 and 485 MiB for 0.15, 0.60 and 0.94 million poses, docs/reliability.md)."""
STEP_ALLOWED = "give a grid step [m], a finite number > 0"
MAP_BYTES = 256 * 2**20
"""Memory of a map whatever its size: the figures, xarray, the plants' tables [B]."""


@dataclass(frozen=True)
class GridPlan:
    """A grid before it is built: region ((y0, y1), (z0, z1)) [m], step [m], orientations
    theta [rad] and the number of positions along y and z [-] (math.inf when beyond count)."""

    region: tuple[tuple[float, float], tuple[float, float]]
    step: float
    theta: np.ndarray
    counts: tuple[float, float]

    @property
    def poses(self) -> float:
        return self.counts[0] * self.counts[1] * self.theta.size

    @property
    def memory(self) -> float:
        """Estimated peak memory of the map [B] (``POSE_BYTES`` a pose and ``MAP_BYTES``)."""
        return MAP_BYTES + POSE_BYTES * self.poses

    def grid(self) -> Grid:
        (y0, y1), (z0, z1) = self.region
        return Grid(_axis(y0, y1, self.step), _axis(z0, z1, self.step), self.theta, self.step)


def _count(start: float, stop: float, step: float) -> float:
    """How many multiples of ``step`` ``_axis`` puts in [start, stop], without making them."""
    if stop - start > 1e15 * step:
        return math.inf
    first, last = math.ceil(start / step - 1e-9), math.floor(stop / step + 1e-9)
    return float(max(0, last - first + 1))


def plan_grid(robot, step: float | None, theta, region=None) -> GridPlan:
    """The grid ``make_grid`` would build, checked before anything is allocated: the step
    finite and positive and no wider than the region, the region within the frame, and the
    map within ``MAX_POSES`` and the memory this machine has free. Raises ``FieldProblem``
    (field ``step``, ``region`` or ``orientation``) saying what is allowed."""
    from ..memory import USABLE_SHARE, available_bytes, size_text
    from ..sections import FieldProblem

    low, high = robot.frame().min(axis=0), robot.frame().max(axis=0)
    frame = f"y {low[0]:g} … {high[0]:g} m, z {low[1]:g} … {high[1]:g} m"
    if region is None:
        inset = np.abs(robot.attachments).max()
        region = ((low[0] + inset, high[0] - inset), (low[1] + inset, high[1] - inset))
    try:
        (y0, y1), (z0, z1) = ((float(a), float(b)) for a, b in region)
    except (TypeError, ValueError):
        raise FieldProblem("region", region, "give ((y0, y1), (z0, z1)) in metres") from None
    region = ((y0, y1), (z0, z1))
    if not all(math.isfinite(v) for v in (y0, y1, z0, z1)) or not (y1 > y0 and z1 > z0):
        raise FieldProblem("region", region, "needs finite y0 < y1 and z0 < z1 [m]")
    slack = 1e-9 * float(np.ptp(robot.frame(), axis=0).max())
    if y0 < low[0] - slack or y1 > high[0] + slack or z0 < low[1] - slack or z1 > high[1] + slack:
        raise FieldProblem("region", region, f"must lie within the frame ({frame})")
    theta = np.atleast_1d(np.asarray(theta, dtype=float)).ravel()
    if theta.size == 0 or not np.all(np.isfinite(theta)):
        raise FieldProblem("orientation", theta.tolist(), "give one or more finite angles [rad]")
    given = step is not None
    step = default_step(robot) if step is None else step
    try:
        step = float(step)
    except (TypeError, ValueError):
        raise FieldProblem("step", step, STEP_ALLOWED) from None
    if not (math.isfinite(step) and step > 0):
        raise FieldProblem("step", step, STEP_ALLOWED)
    narrower = min(y1 - y0, z1 - z0)
    if step > narrower:
        if given:
            raise FieldProblem(
                "step",
                step,
                f"wider than the region ({_sides(region)}); give a step ≤ {narrower:.4g} m",
            )
        raise FieldProblem(
            "region",
            region,
            f"narrower ({_sides(region)}) than the default step {step:g} m; give a step ≤ "
            f"{narrower:.4g} m",
        )
    plan = GridPlan(region, step, theta, (_count(y0, y1, step), _count(z0, z1, step)))
    free = available_bytes()
    limit, bound = MAX_POSES, f"the {MAX_POSES:,} a map may have".replace(",", " ")
    if free is not None:
        fits = int((USABLE_SHARE * free - MAP_BYTES) // POSE_BYTES)
        if fits < limit:
            limit = max(fits, 0)
            bound = f"the {size_text(free)} of memory this machine has free"
    if plan.poses > limit:
        need = f"{_number(plan.poses)} poses ({_shape(plan)})"
        if bound.endswith("free"):
            need += f", about {size_text(plan.memory)}"
        smallest = _smallest_step(plan, limit)
        fix = f"the smallest step that fits is {smallest:.2g} m" if smallest else "map fewer poses"
        field = "step" if given else "region"
        value = step if given else region
        raise FieldProblem(
            field,
            value,
            f"the map would have {need}, more than {bound}; {fix} (or a smaller region)",
        )
    return plan


def _sides(region) -> str:
    (y0, y1), (z0, z1) = region
    return f"{y1 - y0:.4g} × {z1 - z0:.4g} m"


def _number(count: float) -> str:
    return f"{count:,.0f}".replace(",", " ") if count < 1e12 else f"{count:.2g}"


def _shape(plan: GridPlan) -> str:
    ny, nz = plan.counts
    shape = f"{_number(ny)} × {_number(nz)}"
    return shape + (f" × {plan.theta.size} orientations" if plan.theta.size > 1 else "")


def _smallest_step(plan: GridPlan, limit: int) -> float | None:
    """The smallest step of two significant digits whose grid has at most ``limit`` poses."""
    if limit < plan.theta.size:
        return None
    (y0, y1), (z0, z1) = plan.region
    width, height, per = y1 - y0, z1 - z0, limit / plan.theta.size
    # (w/s + 1)(h/s + 1) = per: the root of (per − 1) s² − (w + h) s − w h = 0
    a = max(per - 1.0, 1e-12)
    step = ((width + height) + math.sqrt((width + height) ** 2 + 4 * a * width * height)) / (2 * a)
    for _ in range(200):
        decade = 10.0 ** (math.floor(math.log10(step)) - 1)
        nice = math.ceil(step / decade * (1 - 1e-12)) * decade
        if nice > min(width, height):
            return None
        count = _count(y0, y1, nice) * _count(z0, z1, nice) * plan.theta.size
        if count <= limit:
            return float(f"{nice:.2g}")
        step = nice * 1.01
    return None


def make_grid(robot, step: float | None, theta, region=None) -> Grid:
    """Positions every ``step`` [m] (default ``default_step``) over ``region``
    ((y0, y1), (z0, z1)) [m], by default the frame's bounding box (``Robot.frame``: for a
    suspended robot it reaches a span width below the anchors) inset by the EE's size; theta
    [rad], a value or a list. Checked first (``plan_grid``)."""
    return plan_grid(robot, step, theta, region).grid()


def _axis(start: float, stop: float, step: float) -> np.ndarray:
    """Multiples of ``step`` within [start, stop] (so that grids of one step line up) [m]."""
    first, last = np.ceil(start / step - 1e-9), np.floor(stop / step + 1e-9)
    return np.round(np.arange(first, last + 1) * step, 12)  # 7.8, not 7.800000000000001


def evaluate_poses(scenario, poses: np.ndarray, statics_modes: int, frequencies: bool) -> dict:
    """Everything the map stores at each pose (rows (y, z, θ)), as arrays over the poses."""
    from ..plants import make_plant
    from ..robot import condition_number

    robot = scenario.make_robot()
    f_min, f_max = scenario.cables.f_min, scenario.cables.f_max
    count = len(poses)
    wrench, reach, W, massless = massless_margin(scenario, robot, poses)
    out = {
        "reachable": reach,
        "margin_massless": np.where(reach, massless.margin, np.nan),
        "singular": massless.singular & reach,
        "condition": np.where(reach, condition_number(robot, W), np.nan),
        **sag_arrays(count),
        "frequencies": np.full((count, MODES_KEPT), np.nan),
        "ee_share": np.full((count, MODES_KEPT), np.nan),
        "ee_frequency": np.full(count, np.nan),
        "cable_frequency": np.full(count, np.nan),
    }
    statics = statics_model(scenario, robot, statics_modes)
    plant = make_plant(scenario, "massive", robot=robot) if frequencies else None
    for k, pose in enumerate(poses):
        if not reach[k]:
            continue
        sag = store_sag_margin(out, k, statics, pose, wrench, f_min, f_max, massless.tensions[k])
        if plant is not None and np.isfinite(massless.margin[k]):
            _modes(out, k, plant, pose, sag.tensions if sag.feasible else None)
    return out


def massless_margin(scenario, robot, poses: np.ndarray):
    """The EE's weight as a wrench [N, N, N·m], where the map evaluates (no cable shorter than
    ``SHORTEST_CHORD`` of the frame's span), the structure matrices there (an identity block
    elsewhere) and the massless tension margin of the weight at every pose (``Margin``)."""
    from .feasibility import tension_margin

    wrench = np.array([0.0, robot.mass * scenario.simulation.gravity, 0.0])
    span = np.ptp(robot.anchors, axis=0).max()
    reach = robot.chord_lengths_along(poses).min(axis=1) >= SHORTEST_CHORD * span
    W = np.array(
        [
            robot.structure_matrix(p) if ok else np.eye(3, robot.n_cables)
            for p, ok in zip(poses, reach, strict=True)
        ]
    )
    margin = tension_margin(W, wrench, scenario.cables.f_min, scenario.cables.f_max)
    return wrench, reach, W, margin


SAG_VARIABLES = (
    "margin_massive", "massive_converged", "massive_residual", "tension_ee_min",
    "tension_winch_max",
)  # fmt: skip
"""What a map keeps of the sagging cables' statics at each pose (``store_sag_margin``)."""


def sag_arrays(count: int) -> dict:
    """The ``SAG_VARIABLES`` at ``count`` poses, unset (NaN; not converged)."""
    return {
        name: np.zeros(count, dtype=bool) if name == "massive_converged" else np.full(count, np.nan)
        for name in SAG_VARIABLES
    }


def statics_model(scenario, robot, modes):
    """The massive model of the maps' statics: the scenario's cables, ``modes`` sine modes,
    the consistent end force."""
    from ..cable import CableProperties
    from ..plants.galerkin import GalerkinBasis
    from ..plants.massive_model import MassiveModel

    c = scenario.cables
    return MassiveModel(
        robot,
        CableProperties(c.EA, c.rhoA, c.damping),
        GalerkinBasis.build(modes),
        scenario.simulation.gravity,
        scenario.massive.tension_only,
        consistent=True,
    )


def store_sag_margin(out, k, model, pose, wrench, f_min, f_max, start):
    """The sagging cables' margin at ``pose`` (``sag.sagging_margin`` from the massless
    tensions ``start``) into pose k of the ``sag_arrays`` in ``out``; returns it."""
    from .sag import sagging_margin

    sag = sagging_margin(model, pose, wrench, f_min, f_max, start)
    out["margin_massive"][k] = sag.margin
    out["massive_converged"][k] = sag.converged
    out["massive_residual"][k] = sag.residual
    out["tension_ee_min"][k] = np.min(sag.tensions)
    out["tension_winch_max"][k] = np.max(sag.anchor_tensions)
    return sag


def _modes(out, k, plant, pose, fallback) -> None:
    """The modes about the plant's start equilibrium, or, where Pott's distribution finds no
    tensions, about the equilibrium nearest the sagging cables' feasible ones."""
    from ..plants import PlantError
    from ..plants.equilibrium import EquilibriumError, static_equilibrium
    from .frequencies import natural_modes

    try:
        eq = plant.equilibrium(pose)
    except EquilibriumError:
        if fallback is None:
            return
        try:
            eq = static_equilibrium(plant.model, pose, plant.f_min, plant.f_max, near=fallback)
        except EquilibriumError:
            return
    try:
        modes = natural_modes(plant, eq)
    except PlantError:
        return  # an equilibrium the plant's right-hand side refuses (e.g. tension ≥ EA)
    kept = min(MODES_KEPT, modes.frequencies.size)
    out["frequencies"][k, :kept] = modes.frequencies[:kept]
    out["ee_share"][k, :kept] = modes.ee_share[:kept]
    out["ee_frequency"][k] = modes.ee_frequencies[0]
    out["cable_frequency"][k] = modes.cable_frequencies[:, 0].min()
