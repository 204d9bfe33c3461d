"""Workspace maps of a spatial robot: horizontal slices of EE positions at given heights, for
one or more orientations.

At each pose, for the static wrench the cables must supply (the weight at the centre of mass:
w = (0, 0, m g, c × (0, 0, m g))): the exact tension margin in 6-D with massless cables
(``feasibility``) and with sagging ones (``sag``: each cable Irvine's elastic catenary in its
vertical plane, to ``STATICS_MODES`` modes; EE-end tensions ≥ f_min, winch-end
≤ f_max), whether W is singular, its condition number (``robot.condition_number``), and
whether two cables interfere: their straight segments closer than ``CLEARANCE`` (two cables
sharing an anchor or an attachment point are not compared). A pose is usable where the
sagging cables hold the EE within the limits and no two cables interfere. The natural
frequencies, which ``workspace.frequencies`` gives in space too (70 ms a pose on CoGiRo),
are not mapped yet: ``cdpr check`` reports them along the path.

The dataset has dims (orientation, z, y, x); ``orientation`` holds the EE's orientations as
roll, pitch, yaw [deg].
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .grid import (
    MAP_BYTES,
    MAX_POSES,
    SAG_VARIABLES,
    SHORTEST_CHORD,
    default_step,
    sag_arrays,
    statics_model,
    store_sag_margin,
)
from .result import VARIABLES as MAP_VARIABLES

CLEARANCE = 0.01
"""Two cables closer than this are reported as interfering [m]: a cable's diameter and a
margin (CoGiRo's are 4 mm)."""
LEVELS = 5
"""Heights mapped by default, evenly inside the frame's vertical extent [-]."""
STATICS_MODES = 8
"""Sine modes of the sagging cables' statics in a spatial map and check [-]: on CoGiRo's map
(step 1 m) their margins are 16 modes' to 4.4e-6 N, in a third of the time (the planar maps
keep ``grid.STATICS_MODES``, 16, for their documented tables)."""
POSE_SECONDS = 0.003
"""Work of a spatial map's pose in this process [s] (measured 2.6 ms on CoGiRo, most of it the
sagging cables' statics; it decides only whether a pool pays: ``workspace.POOL_PAYS``)."""
SPATIAL_POSE_BYTES = 512
"""Memory of one pose of a spatial map [B]: its 6 stored quantities in the parts, the
dataset, the writer and the figures (an upper bound of the planar map's measured share)."""


@dataclass(frozen=True)
class SpatialGrid:
    """EE positions x, y (each ascending, every ``step``) at heights z [m], for orientations
    given as unit quaternions (k, 4) (x, y, z, w) and as roll, pitch, yaw [deg] (k, 3)."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    quaternions: np.ndarray
    rpy_deg: np.ndarray
    step: float

    @property
    def shape(self) -> tuple[int, int, int, int]:
        return (len(self.quaternions), self.z.size, self.y.size, self.x.size)

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    def poses(self) -> np.ndarray:
        """Every pose (orientation, z, y, x order, x fastest) as rows (x, y, z, q) [m, -]."""
        o, z, y, x = np.meshgrid(
            np.arange(len(self.quaternions)), self.z, self.y, self.x, indexing="ij"
        )
        return np.column_stack([x.ravel(), y.ravel(), z.ravel(), self.quaternions[o.ravel()]])


def spatial_grid(robot, step: float | None, levels, rpy_deg) -> SpatialGrid:
    """The grid, checked before anything is allocated (``FieldProblem`` naming ``step``,
    ``levels`` or ``orientation``): x and y over the frame's horizontal extent inset by the EE's
    size, every ``step`` [m] (default ``grid.default_step``); ``levels``: heights [m] (None:
    ``LEVELS`` inside the frame); ``rpy_deg``: orientations (k, 3) [deg]. At most
    ``MAX_POSES`` poses and the memory this machine has free."""
    from scipy.spatial.transform import Rotation

    from ..memory import USABLE_SHARE, available_bytes, size_text
    from ..sections import FieldProblem
    from .grid import _axis

    frame = robot.frame()
    low, high = frame.min(axis=0), frame.max(axis=0)
    inset = float(np.abs(robot.attachments).max())
    if levels is None:
        levels = np.round(np.linspace(low[2], high[2], LEVELS + 2)[1:-1], 2)
    levels = np.atleast_1d(np.asarray(levels, dtype=float)).ravel()
    if levels.size == 0 or not np.all(np.isfinite(levels)):
        raise FieldProblem("levels", levels.tolist(), "give one or more finite heights [m]")
    outside = levels[(levels < low[2]) | (levels > high[2])]
    if outside.size:
        raise FieldProblem(
            "levels", float(outside[0]), f"must lie within the frame, z {low[2]:g} … {high[2]:g} m"
        )
    angles = np.atleast_2d(np.asarray(rpy_deg, dtype=float))
    if angles.shape[-1] != 3 or not np.all(np.isfinite(angles)):
        raise FieldProblem(
            "orientation", angles.tolist(), "give roll, pitch, yaw [deg]: three finite numbers"
        )
    step = default_step(robot) if step is None else float(step)
    if not (math.isfinite(step) and step > 0):
        raise FieldProblem("step", step, "give a grid step [m], a finite number > 0")
    x = _axis(low[0] + inset, high[0] - inset, step)
    y = _axis(low[1] + inset, high[1] - inset, step)
    if x.size == 0 or y.size == 0:
        raise FieldProblem("step", step, "wider than the frame less the EE's size")
    quaternions = Rotation.from_euler("xyz", angles, degrees=True).as_quat()
    grid = SpatialGrid(x, y, np.sort(levels), quaternions, angles, step)
    free = available_bytes()
    limit = MAX_POSES
    if free is not None:
        limit = min(limit, max(0, int((USABLE_SHARE * free - MAP_BYTES) // SPATIAL_POSE_BYTES)))
    if grid.size > limit:
        raise FieldProblem(
            "step",
            step,
            f"the map would have {grid.size:,} poses ({' × '.join(map(str, grid.shape))}, "
            f"about {size_text(MAP_BYTES + SPATIAL_POSE_BYTES * grid.size)}), more than "
            f"{limit:,} (the limit, or what this machine's free memory holds); give a larger "
            "step or fewer levels",
        )
    return grid


def segment_distances(a0, a1, b0, b1) -> np.ndarray:
    """Distances [m] between segments a0–a1 and b0–b1 (..., 3) (closest points, clamped to
    the segments; Lumelsky, Inf. Process. Lett. 21, 1985)."""
    d1, d2, r = a1 - a0, b1 - b0, a0 - b0
    a = np.einsum("...i,...i", d1, d1)
    e = np.einsum("...i,...i", d2, d2)
    f = np.einsum("...i,...i", d2, r)
    c = np.einsum("...i,...i", d1, r)
    b = np.einsum("...i,...i", d1, d2)
    denominator = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denominator > 1e-12 * a * e, np.clip((b * f - c * e) / denominator, 0, 1), 0)
        t = (b * s + f) / e
        s = np.where(t < 0, np.clip(-c / a, 0, 1), np.where(t > 1, np.clip((b - c) / a, 0, 1), s))
    t = np.clip(t, 0, 1)
    gap = a0 + d1 * s[..., None] - b0 - d2 * t[..., None]
    return np.linalg.norm(gap, axis=-1)


def closest_cables(robot, poses: np.ndarray) -> np.ndarray:
    """The smallest distance [m] between two of the robot's straight cables at each pose
    (k,), pairs that share an anchor or an attachment point left out (inf when none is left)."""
    n = robot.n_cables
    ends = poses[:, None, :3] + robot.attachment_vectors_along(poses)  # (k, n, 3)
    pairs = [
        (i, j)
        for i in range(n)
        for j in range(i + 1, n)
        if not np.allclose(robot.anchors[i], robot.anchors[j])
        and not np.allclose(robot.attachments[i], robot.attachments[j])
    ]
    if not pairs:
        return np.full(len(poses), np.inf)
    first, second = np.array(pairs).T
    anchors = robot.anchors
    distances = segment_distances(
        anchors[first][None], ends[:, first], anchors[second][None], ends[:, second]
    )
    return distances.min(axis=1)


def evaluate_spatial_poses(scenario, poses: np.ndarray) -> dict:
    """Everything the spatial map stores at each pose (rows (x, y, z, q)), as arrays."""
    from scipy.spatial.transform import Rotation

    from ..robot import condition_number
    from .feasibility import tension_margin

    robot = scenario.make_robot()
    weight = robot.mass * scenario.simulation.gravity
    span = np.ptp(robot.anchors, axis=0).max()
    reach = robot.chord_lengths_along(poses).min(axis=1) >= SHORTEST_CHORD * span
    W = robot.structure_matrices_along(poses)
    W[~reach] = np.eye(6, robot.n_cables)
    com = Rotation.from_quat(poses[:, 3:7]).apply(np.array(robot.com))  # c_w (k, 3)
    force = np.array([0.0, 0.0, weight])
    wrench = np.column_stack([np.broadcast_to(force, (len(poses), 3)), np.cross(com, force)])
    f_min, f_max = scenario.cables.f_min, scenario.cables.f_max
    margin = tension_margin(W, wrench, f_min, f_max)
    out = {
        "reachable": reach,
        "margin_massless": np.where(reach, margin.margin, np.nan),
        "singular": margin.singular & reach,
        "condition": np.where(reach, condition_number(robot, W), np.nan),
        "cable_distance": np.where(reach, closest_cables(robot, poses), np.nan),
        **sag_arrays(len(poses)),
    }
    statics = statics_model(scenario, robot, STATICS_MODES)
    for k in np.flatnonzero(reach):
        store_sag_margin(out, k, statics, poses[k], wrench[k], f_min, f_max, margin.tensions[k])
    return out


VARIABLES = {
    "reachable": ("every cable longer than 1 % of the frame's span (evaluated)", "1"),
    "margin_massless": ("tension margin with massless cables", "N"),
    "feasible_massless": ("static wrench feasible with massless cables, W regular", "1"),
    **{name: MAP_VARIABLES[name] for name in (*SAG_VARIABLES, "feasible_massive")},
    "singular": ("structure matrix singular", "1"),
    "condition": ("condition number of W (moment rows / radius of gyration)", "1"),
    "cable_distance": ("smallest distance between two cables", "m"),
    "interference": (f"two cables closer than {CLEARANCE:g} m", "1"),
}


def spatial_workspace(
    scenario,
    step: float | None = None,
    levels: Sequence[float] | None = None,
    rpy_deg=(0.0, 0.0, 0.0),
    workers: int | None = 1,
    client=None,
    progress=None,
):
    """The spatial map of ``scenario``'s robot as an xarray dataset (module docstring), its
    poses in batches on ``workers`` local processes or ``client``'s cluster (as the planar
    maps'; 1: this process)."""
    import time

    import xarray as xr

    from . import evaluated

    grid = spatial_grid(scenario.make_robot(), step, levels, rpy_deg)
    started = time.perf_counter()

    def local(batch):
        return evaluate_spatial_poses(scenario, batch)

    values = evaluated(
        scenario, grid.poses(), local, client, workers, progress, remote=_evaluate_toml,
        pose_seconds=POSE_SECONDS,
    )  # fmt: skip
    values["feasible_massless"] = (values["margin_massless"] >= 0) & ~values["singular"]
    values["feasible_massive"] = (
        (values["margin_massive"] >= 0) & values["massive_converged"] & ~values["singular"]
    )
    values["interference"] = values["cable_distance"] < CLEARANCE
    dims = ("orientation", "z", "y", "x")
    data = {
        name: (dims, values[name].reshape(grid.shape), {"long_name": text, "units": units})
        for name, (text, units) in VARIABLES.items()
    }
    coords = {
        "orientation": np.arange(len(grid.quaternions)),
        "z": ("z", grid.z, {"units": "m"}),
        "y": ("y", grid.y, {"units": "m"}),
        "x": ("x", grid.x, {"units": "m"}),
        "rpy_deg": (("orientation", "angle"), grid.rpy_deg, {"units": "degree"}),
    }
    dataset = xr.Dataset(
        data,
        coords=coords,
        attrs={
            "format": FORMAT,
            "title": f"{scenario.name}: spatial workspace map",
            "scenario": scenario.to_toml(),
            "step": grid.step,
            "wrench": "static: the EE's weight at its centre of mass",
            "f_min": float(scenario.cables.f_min),
            "f_max": float(scenario.cables.f_max),
            "clearance": CLEARANCE,
            "Conventions": "CF-1.10",
        },
    )
    return SpatialMap(dataset, time.perf_counter() - started)


def _evaluate_toml(toml: str, poses: np.ndarray, *_):
    from ..scenario import from_toml

    return evaluate_spatial_poses(from_toml(toml), poses)


FORMAT = "cdpr-spatial-workspace-2"
"""Layout of the spatial workspace file; loading refuses another."""


@dataclass
class SpatialMap:
    """A spatial workspace map: ``dataset`` (xarray, module docstring) and the time it took
    [s]."""

    dataset: object
    wall_time: float = float("nan")

    @property
    def usable(self):
        """Poses feasible with sagging cables and free of interference for every orientation
        (z, y, x)."""
        ds = self.dataset
        return (ds.feasible_massive & ~ds.interference).all("orientation")

    def area(self, massless: bool = False):
        """The usable area at each level [m²] (z,); ``massless``: where the massless cables
        are feasible instead of the sagging ones (interference excluded alike)."""
        ds = self.dataset
        usable = (
            (ds.feasible_massless & ~ds.interference).all("orientation")
            if massless
            else (self.usable)
        )
        return usable.sum(("y", "x")).values * float(ds.attrs["step"]) ** 2

    def summary(self) -> dict:
        """The usable area per level [m²], the poses singular or interfering, the smallest
        margin where feasible [N] and the closest cables [m], with where (x, y, z [m])."""
        ds = self.dataset
        out = {
            "poses": int(ds.margin_massless.size),
            "levels": [float(z) for z in ds.z.values],
            "area": [float(a) for a in self.area()],
            "area_massless": [float(a) for a in self.area(massless=True)],
            "singular_poses": int(ds.singular.sum()),
            "interfering_poses": int(ds.interference.sum()),
            "wall_time": self.wall_time,
        }
        for name, where in (
            ("margin_massless", ds.feasible_massless),
            ("margin_massive", ds.feasible_massive),
            ("cable_distance", ds.reachable),
        ):
            values = ds[name].where(where)
            if bool(values.notnull().any()):
                at = values.argmin(...)
                out[name] = float(values.isel(at))
                out[f"{name}_at"] = tuple(float(ds[k][at[k]]) for k in ("x", "y", "z"))
            else:
                out[name], out[f"{name}_at"] = float("nan"), None
        return out

    def to_netcdf(self, path):
        """Write the map as NetCDF-4 (h5netcdf), atomically."""
        from .result import write_map

        return write_map(path, self.dataset, self.wall_time)

    @classmethod
    def load(cls, path) -> SpatialMap:
        from .result import read_map

        return cls(*read_map(path, FORMAT, "a cdpr spatial workspace map"))

    def plot(self, out_dir, formats=("png",), path=None) -> list:
        """The levels' margin maps, infeasible and interfering poses marked, and a
        perspective of the usable region's outlines (``plots.spatial``); ``path`` (k, 3) [m]
        drawn if given."""
        from pathlib import Path

        from ..plots.spatial import plot_spatial_workspace, plot_usable_volume
        from ..scenario import from_toml

        robot = from_toml(self.dataset.attrs["scenario"], "map").make_robot()
        return plot_spatial_workspace(
            self, robot, Path(out_dir), formats, path
        ) + plot_usable_volume(self, robot, Path(out_dir), formats, path)
