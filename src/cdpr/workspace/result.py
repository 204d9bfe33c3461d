"""A workspace map as one xarray dataset (dims theta, z, y; frequencies also over mode), its
summary figures and its NetCDF file."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..atomic import netcdf_bytes, write_bytes

FORMAT = "cdpr-workspace-1"
"""Layout of the workspace file; loading refuses another."""

VARIABLES = {
    # name: (long name, units)
    "reachable": ("every cable longer than 1 % of the frame's span (evaluated)", "1"),
    "margin_massless": ("tension margin with massless cables", "N"),
    "feasible_massless": ("static wrench feasible with massless cables, W regular", "1"),
    "singular": ("structure matrix singular", "1"),
    "condition": ("condition number of W (moment row / radius of gyration)", "1"),
    "margin_massive": ("tension margin with sagging cables", "N"),
    "feasible_massive": ("static equilibrium within limits, sagging cables, W regular", "1"),
    "massive_converged": ("sagging-cable statics converged", "1"),
    "massive_residual": ("wrench residual of the sagging-cable statics", "N"),
    "tension_ee_min": ("smallest EE-end tension, sagging cables", "N"),
    "tension_winch_max": ("largest winch-end tension, sagging cables", "N"),
    "lowest_frequency": ("lowest natural frequency, massive plant", "Hz"),
    "ee_frequency": ("lowest natural frequency of the EE on quasi-static cables", "Hz"),
    "cable_frequency": ("lowest natural frequency of the cables, EE held", "Hz"),
    "frequencies": ("lowest natural frequencies, massive plant", "Hz"),
    "ee_share": ("share of the mode's kinetic energy in the EE", "1"),
}


@dataclass
class WorkspaceResult:
    """A workspace map: ``dataset`` (xarray) and the time it took [s]."""

    dataset: object
    wall_time: float = float("nan")

    @classmethod
    def assemble(cls, scenario, grid, values, step, statics_modes, wall_time):
        import xarray as xr

        from ..provenance import versions

        shape = grid.shape
        arrays = dict(values)
        # a singular pose holds only wrenches in the plane of W: not a pose to work at
        regular = ~arrays["singular"]
        arrays["feasible_massless"] = (arrays["margin_massless"] >= 0.0) & regular
        arrays["feasible_massive"] = (
            (arrays["margin_massive"] >= 0.0) & arrays["massive_converged"] & regular
        )
        arrays["lowest_frequency"] = arrays["frequencies"][:, 0]
        data = {}
        for name, (long_name, units) in VARIABLES.items():
            value = np.asarray(arrays[name])
            dims = ("theta", "z", "y") + (("mode",) if value.ndim == 2 else ())
            data[name] = (dims, value.reshape(shape + value.shape[1:]), _attrs(long_name, units))
        modes = np.arange(1, values["frequencies"].shape[1] + 1)
        ds = xr.Dataset(
            data,
            coords={
                "theta": ("theta", grid.theta, _attrs("EE orientation", "rad")),
                "z": ("z", grid.z, _attrs("EE height", "m")),
                "y": ("y", grid.y, _attrs("EE horizontal position", "m")),
                "mode": ("mode", modes, _attrs("mode number, ascending frequency", "1")),
            },
            attrs={
                "format": FORMAT,
                "title": f"{scenario.name}: workspace map",
                "scenario": scenario.to_toml(),
                "step": float(step),
                "statics_modes": int(statics_modes),
                "wrench": "static: (0, M g, 0), the EE's weight",
                "f_min": float(scenario.cables.f_min),
                "f_max": float(scenario.cables.f_max),
                "versions": json.dumps(versions()),
                "Conventions": "CF-1.10",
            },
        )
        return cls(ds, wall_time)

    # -- summary --------------------------------------------------------------------------
    @property
    def step(self) -> float:
        return float(self.dataset.attrs["step"])

    def summary(self) -> dict:
        """Areas [m²] feasible for every orientation of the map, with massless and sagging
        cables, and the lowest frequencies [Hz] over the poses feasible with sagging cables,
        with where they occur (y, z [m], θ [rad])."""
        ds = self.dataset
        cell = self.step**2
        massless = ds.feasible_massless.all("theta")
        massive = ds.feasible_massive.all("theta")
        out = {
            "poses": int(ds.margin_massless.size),
            "area_massless": float(massless.sum()) * cell,
            "area_massive": float(massive.sum()) * cell,
            "area_massless_only": float((massless & ~massive).sum()) * cell,
            "area_massive_only": float((massive & ~massless).sum()) * cell,
            "singular_poses": int(ds.singular.sum()),
            "wall_time": self.wall_time,
        }
        for name in ("lowest_frequency", "ee_frequency", "cable_frequency"):
            values = ds[name].where(ds.feasible_massive)
            if bool(values.notnull().any()):
                where = values.argmin(...)
                out[name] = float(values.isel(where))
                out[f"{name}_at"] = tuple(float(ds[k][where[k]]) for k in ("y", "z", "theta"))
            else:
                out[name] = float("nan")
                out[f"{name}_at"] = None
        return out

    # -- files ----------------------------------------------------------------------------
    def to_netcdf(self, path: str | Path) -> Path:
        """Write the map as NetCDF-4 (h5netcdf), atomically (built in memory: a full disk is
        an ``OutputError``, see ``cdpr.atomic``)."""
        return write_map(path, self.dataset, self.wall_time)

    @classmethod
    def load(cls, path: str | Path) -> WorkspaceResult:
        return cls(*read_map(path, FORMAT, "a cdpr workspace map"))

    def plot(self, out_dir: str | Path, formats=("png", "svg"), path=None) -> list[Path]:
        """The feasible regions, the tension margin and the frequency maps (``plots``)."""
        from ..plots.workspace import plot_workspace

        return plot_workspace(self, Path(out_dir), formats, path)


def write_map(path: str | Path, dataset, wall_time: float) -> Path:
    """A map's dataset (and the time it took [s]) as NetCDF-4 (h5netcdf), atomically (built in
    memory: a full disk is an ``OutputError``, see ``cdpr.atomic``)."""
    ds = encoded(dataset)
    ds.attrs["wall_time"] = wall_time
    return write_bytes(path, netcdf_bytes(ds))


def read_map(path: str | Path, layout: str, what: str):
    """(dataset, wall time [s]) of a map written by ``write_map`` whose ``format`` attribute
    is ``layout`` (a ValueError naming ``what`` else)."""
    import xarray as xr

    with xr.open_dataset(path, engine="h5netcdf") as opened:
        ds = opened.load()
    if ds.attrs.get("format") != layout:
        raise ValueError(f"{path}: not {what} (format {layout} expected)")
    return decoded(ds), float(ds.attrs.pop("wall_time", float("nan")))


def encoded(dataset):
    """A copy of ``dataset`` for NetCDF, which has no booleans: each boolean variable as 0/1
    bytes marked ``boolean`` (``decoded`` reads it back)."""
    ds = dataset.copy()
    for name in ds.data_vars:
        if ds[name].dtype == bool:
            ds[name] = ds[name].astype("i1").assign_attrs(ds[name].attrs | {"boolean": 1})
    return ds


def decoded(dataset):
    """``encoded``'s dataset with its boolean variables back, in place."""
    for name in dataset.data_vars:
        if dataset[name].attrs.pop("boolean", 0):
            dataset[name] = dataset[name].astype(bool)
    return dataset


def _attrs(long_name: str, units: str) -> dict:
    return {"long_name": long_name, "units": units}
