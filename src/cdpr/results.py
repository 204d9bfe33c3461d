"""Simulation results: arrays, metadata, summary metrics, NetCDF and CSV files.

Array convention (everywhere in the package): time along axis 0. Poses are the motion
pattern's (``cdpr.geometry``): (y, z, θ) [m, m, rad] in the plane, (x, y, z, q_x, q_y, q_z,
q_w) [m, -] in space, and rates (ẏ, ż, θ̇) or (v, ω) [m/s, rad/s]; cable arrays are (time,
cable); cable shapes are (shape time, cable, point, d) with d = 2 or 3 coordinates. A result's
``layout`` names its axes.
"""

from __future__ import annotations

import csv
import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .atomic import atomic_write, write_bytes
from .memory import available_bytes
from .netcdf import bytes_of
from .owned import FileRefusedError, check_regular, read_whole

CSV_EXPANSION = 8
"""A CSV result read whole takes up to this many times its size in memory (text, lines, cells,
the array) [-]."""
SIDECAR_BYTES = 64 * 2**20
"""The largest metadata file read beside a CSV result [B]."""


def csv_bytes() -> int:
    """The largest CSV result read [B]: what fits in the free memory (1 GiB if unknown)."""
    free = available_bytes()
    return (free if free is not None else CSV_EXPANSION * 2**30) // CSV_EXPANSION


FORMAT_VERSION = 1
"""Version of the result file layout; loading refuses files of another version."""

AXES = ("y", "z", "theta")
"""The planar pose's axes (``Layout``)."""


@dataclass(frozen=True)
class Layout:
    """The names and units of a result's pose and rate axes and of a point's coordinates,
    by its motion pattern."""

    pose: tuple[str, ...]
    pose_units: tuple[str, ...]
    rate: tuple[str, ...]
    rate_units: tuple[str, ...]
    coords: tuple[str, ...]
    rate_columns: tuple[str, ...]
    """The CSV's names of the rate's columns."""
    rate_words: tuple[str, ...]
    """What each rate entry is, in words."""

    @property
    def dimension(self) -> int:
        """Coordinates of a point [-]."""
        return len(self.coords)


PLANAR = Layout(
    AXES, ("m", "m", "rad"), AXES, ("m/s", "m/s", "rad/s"), ("y", "z"),
    tuple(f"v_{a}" for a in AXES), tuple(f"end-effector {a} rate" for a in AXES),
)  # fmt: skip
SPATIAL = Layout(
    ("x", "y", "z", "qx", "qy", "qz", "qw"),
    ("m", "m", "m", "1", "1", "1", "1"),
    ("x", "y", "z", "wx", "wy", "wz"),
    ("m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"),
    ("x", "y", "z"),
    ("v_x", "v_y", "v_z", "w_x", "w_y", "w_z"),
    tuple(f"end-effector velocity along {a}" for a in "xyz")
    + tuple(f"end-effector angular velocity about {a}" for a in "xyz"),
)
"""The spatial pose (position, unit quaternion scalar last) and rate (P's velocity, the
angular velocity ω, fixed frame)."""


def layout_of(pose: np.ndarray) -> Layout:
    """The layout of poses (..., 3) or (..., 7)."""
    return SPATIAL if np.shape(pose)[-1] == len(SPATIAL.pose) else PLANAR


VARIABLES = {
    "time": ("s", "time since the start of the run"),
    "pose": ("m, m, rad", "end-effector pose (y, z, theta)"),
    "velocity": ("m/s, m/s, rad/s", "end-effector velocity (y, z, theta rates)"),
    "reference": ("m, m, rad", "reference pose of the trajectory (y, z, theta)"),
    "tracking_error": ("m", "position tracking error |p* - p|"),
    "tensions_commanded": ("N", "cable tension commanded by the controller"),
    "tensions_end": ("N", "cable tension at the end-effector end"),
    "tensions_min": ("N", "smallest tension along the cable"),
    "tensions_max": ("N", "largest tension along the cable"),
    "feasible": (None, "force distribution feasible at the tick (1) or clamped (0)"),
    "slack": (None, "some part of the cable carries no tension (1) or none (0)"),
    "shapes": ("m", "cable shape: positions along the cable in the fixed frame"),
    "shape_time": ("s", "time of the sampled cable shapes"),
    "cable": (None, "cable number (from anchor 1)"),
    "axis": (None, "pose coordinate"),
    "coord": (None, "coordinate of a point of a cable"),
    "point": (None, "sampled point along the cable, anchor (0) to end-effector"),
}
"""Units (None: dimensionless) and long names of the variables of a result's dataset."""
SPATIAL_VARIABLES = {
    "pose": ("m, m, m, 1, 1, 1, 1", "end-effector pose (x, y, z, unit quaternion qx, qy, qz, qw)"),
    "velocity": (
        "m/s, m/s, m/s, rad/s, rad/s, rad/s",
        "end-effector velocity and angular velocity",
    ),
    "reference": (
        "m, m, m, 1, 1, 1, 1",
        "reference pose of the trajectory (x, y, z, qx, qy, qz, qw)",
    ),
    "rate_axis": (None, "velocity coordinate"),
}
"""What differs in a spatial result's dataset."""


def columns(n: int, layout: Layout = PLANAR) -> list[tuple[str, str | None, str]]:
    """The CSV's columns for ``n`` cables: (name, units, description)."""
    cols = [("t", "s", "time since the start of the run [s]")]
    pose = tuple(zip(layout.pose, layout.pose_units, strict=True))
    rate = tuple(zip(layout.rate_columns, layout.rate_units, layout.rate_words, strict=True))
    cols += [(a, u, f"end-effector {a} [{u}]") for a, u in pose]
    cols += [(name, u, f"{words} [{u}]") for name, u, words in rate]
    cols += [(f"{a}_ref", u, f"reference {a} [{u}]") for a, u in pose]
    cols += [("tracking_error", "m", "position tracking error |p* - p| [m]")]
    cols += [("feasible", None, "force distribution feasible (1) or clamped (0)")]
    for prefix, text in (
        ("T_cmd", "tension commanded"),
        ("T_end", "tension at the end-effector end"),
        ("T_min", "smallest tension along"),
        ("T_max", "largest tension along"),
    ):
        cols += [(f"{prefix}_{i + 1}", "N", f"{text} cable {i + 1} [N]") for i in range(n)]
    cols += [
        (f"slack_{i + 1}", None, f"cable {i + 1} partly slack (1) or taut (0)") for i in range(n)
    ]
    return cols


def metadata_path(csv_path: str | Path) -> Path:
    """The sidecar of a CSV result: ``<name>.csv-metadata.json`` beside it."""
    csv_path = Path(csv_path)
    return csv_path.with_name(csv_path.name + "-metadata.json")


@dataclass(frozen=True)
class Pin:
    """A default that changed: a result stored before its metadata held ``marker`` ran with
    ``changes`` where ``applies(scenario)``, and reruns with them (``Result.stored_run``),
    saying so (``note(scenario)``)."""

    marker: str
    applies: Callable[[Any], bool]
    changes: dict[str, Any]
    note: Callable[[Any], str]


PINS = (
    Pin(
        "controller_length_law",
        lambda s: (
            s.controller.kind in ("compensated", "model-based")
            and s.controller.model.length_law is None
            and s.massive.length_law != "paper"
        ),
        {"controller.model.length_law": "paper"},
        lambda s: (
            f"made when the {s.controller.kind} controller always inverted the paper's "
            'length law; rerunning it as it ran (controller.model.length_law = "paper"; leave it '
            "unset to follow the plant's law)"
        ),
    ),
    Pin(
        "waypoints",
        lambda s: s.trajectory.path == "waypoints" and not s.trajectory.interpolation,
        {"trajectory.interpolation": "spline"},
        lambda s: (
            "made when waypoints were always joined by a cubic spline; rerunning it as it "
            'ran (trajectory.interpolation = "spline"; the default is now "polyline", which stays '
            "inside the waypoints' hull)"
        ),
    ),
)
"""The changed defaults a stored run is pinned to."""


class ResultFileError(ValueError):
    """A results file that is not a complete cdpr result of a supported format."""


@dataclass
class Result:
    """One simulation run.

    t [s]; pose, velocity, reference [m, m, rad] (and rates); tensions_commanded, tensions_end
    [N] per cable; tensions_min, tensions_max [N]: smallest and largest along each cable;
    feasible: force distribution feasible at the tick; slack: some part of the cable carries no
    tension. shapes [m]: sampled cable shapes at ``shape_time``. metadata: scenario (TOML),
    plant, versions, integration details, events (see ``cdpr.events``), status and message.
    """

    t: np.ndarray
    pose: np.ndarray
    velocity: np.ndarray
    reference: np.ndarray
    tensions_commanded: np.ndarray
    tensions_end: np.ndarray
    tensions_min: np.ndarray
    feasible: np.ndarray
    slack: np.ndarray
    shape_time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    shapes: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0, 2)))
    """(shape time, cable, point, d) [m]."""
    metadata: dict[str, Any] = field(default_factory=dict)
    tensions_max: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    # -- metrics --------------------------------------------------------------------------
    @property
    def layout(self) -> Layout:
        """The names and units of the pose's and rate's axes."""
        return layout_of(self.pose)

    @property
    def tracking_error(self) -> np.ndarray:
        """Position error norm |p* − p| [m]."""
        d = self.layout.dimension
        return np.linalg.norm(self.reference[:, :d] - self.pose[:, :d], axis=1)

    @property
    def orientation_error(self) -> np.ndarray:
        """Orientation error [rad]: θ* − θ in the plane; in space the angle of R* Rᵀ (≥ 0)."""
        if self.layout is PLANAR:
            return self.reference[:, 2] - self.pose[:, 2]
        from scipy.spatial.transform import Rotation

        if not len(self.t):
            return np.zeros(0)
        error = (
            Rotation.from_quat(self.reference[:, 3:7]) * Rotation.from_quat(self.pose[:, 3:7]).inv()
        )
        return error.magnitude()

    @property
    def max_tracking_error(self) -> float:
        """Largest position error over the run [m]."""
        return float(self.tracking_error.max()) if len(self.t) else float("nan")

    @property
    def rms_tracking_error(self) -> float:
        """Root-mean-square position error over the run [m]."""
        return float(np.sqrt(np.mean(self.tracking_error**2))) if len(self.t) else float("nan")

    @property
    def infeasible_ticks(self) -> int:
        """Recorded ticks where the force distribution was infeasible [-]."""
        return int(np.count_nonzero(~self.feasible))

    @property
    def slack_events(self) -> int:
        """Transitions of a cable from taut to (partly) slack [-]."""
        if len(self.t) < 2:
            return int(self.slack.any()) if len(self.t) else 0
        onsets = self.slack[1:] & ~self.slack[:-1]
        return int(onsets.sum() + self.slack[0].sum())

    @property
    def status(self) -> str:
        return self.metadata.get("status", "ok")

    @property
    def plant(self) -> str:
        return self.metadata.get("plant", "?")

    def summary(self) -> dict[str, float | int | str]:
        """Headline figures of the run (SI units)."""
        return {
            "plant": self.plant,
            "status": self.status,
            "duration": float(self.t[-1]) if len(self.t) else 0.0,
            "max_tracking_error": self.max_tracking_error,
            "rms_tracking_error": self.rms_tracking_error,
            "max_orientation_error": float(np.abs(self.orientation_error).max())
            if len(self.t)
            else float("nan"),
            "tension_end_min": float(self.tensions_end.min()) if self.tensions_end.size else 0.0,
            "tension_end_max": float(self.tensions_end.max()) if self.tensions_end.size else 0.0,
            "tension_along_min": float(self.tensions_min.min()) if self.tensions_min.size else 0.0,
            "tension_commanded_min": float(self.tensions_commanded.min())
            if self.tensions_commanded.size
            else 0.0,
            "tension_commanded_max": float(self.tensions_commanded.max())
            if self.tensions_commanded.size
            else 0.0,
            "infeasible_ticks": self.infeasible_ticks,
            "slack_events": self.slack_events,
            "overstretched_cables": sum(e["kind"] == "overstretch" for e in self.events),
        }

    @property
    def limits(self) -> tuple[float, float]:
        """Tension limits (f_min, f_max) of the run [N]."""
        if "limits" in self.metadata:
            return tuple(self.metadata["limits"])
        cables = self._stored_scenario().cables
        return cables.f_min, cables.f_max

    @property
    def anchors(self) -> np.ndarray:
        """Cable anchors of the run's robot in the fixed frame [m] (n, d)."""
        if "anchors" in self.metadata:
            return np.asarray(self.metadata["anchors"], dtype=float)
        return self._stored_scenario().make_robot().anchors

    @property
    def waypoints(self) -> np.ndarray:
        """The waypoints of the run's path [m] (k, d), robot.scale applied; (0, d) for a
        path of another kind."""
        if "waypoints" in self.metadata:
            stored = self.metadata["waypoints"]
            points = [] if stored is None else stored["points"]
        else:
            scenario = self._stored_scenario()
            trajectory = scenario.trajectory
            points = trajectory.points if trajectory.path == "waypoints" else []
            points = [[scenario.robot.scale * x for x in point] for point in points]
        return np.asarray(points, dtype=float).reshape(-1, self.layout.dimension)

    @property
    def name(self) -> str:
        """The scenario's name."""
        return self.metadata.get("scenario_name", "run")

    @property
    def plant_style(self) -> dict[str, Any]:
        """Label and colour of the plant in figures."""
        return self.metadata.get("plant_style", {"label": self.plant, "color": None})

    def _stored_scenario(self):
        """The scenario stored with the result (files written before the metadata had
        limits and anchors)."""
        from .scenario import from_toml

        return from_toml(self.metadata["scenario"], "result metadata")

    @property
    def events(self) -> list[dict[str, Any]]:
        """Guards that fired during the run (time, cable, message); see ``cdpr.events``."""
        return self.metadata.get("events", [])

    def plot(self, out_dir: str | Path, **kwargs: Any) -> list[Path]:
        """Write the standard figures into ``out_dir``; see ``cdpr.plots.plot_result``."""
        from .plots.results import plot_result

        return plot_result(self, out_dir, **kwargs)

    # -- xarray, pandas and files -----------------------------------------------------------
    def to_xarray(self):
        """The run as an ``xarray.Dataset``: every variable with CF ``units`` and ``long_name``,
        the metadata as JSON in the ``metadata`` attribute."""
        import xarray as xr

        variables, attrs = self._netcdf_parts()
        coords = {k: v for k, v in variables.items() if k in v[0]}
        data = {k: v for k, v in variables.items() if k not in coords}
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def _netcdf_parts(self):
        """The variables (data, then coordinates: ``dims, values, attrs``) and the global
        attributes of ``to_xarray`` and ``to_netcdf``."""
        n = self.tensions_commanded.shape[1]
        layout = self.layout
        rate_dim = "axis" if layout is PLANAR else "rate_axis"  # the plane's rates share axis
        values = {
            "pose": (("time", "axis"), self.pose),
            "velocity": (("time", rate_dim), self.velocity),
            "reference": (("time", "axis"), self.reference),
            "tracking_error": (("time",), self.tracking_error),
            "tensions_commanded": (("time", "cable"), self.tensions_commanded),
            "tensions_end": (("time", "cable"), self.tensions_end),
            "tensions_min": (("time", "cable"), self.tensions_min),
            "tensions_max": (("time", "cable"), self.tensions_max),
            "feasible": (("time",), self.feasible.astype(np.int8)),
            "slack": (("time", "cable"), self.slack.astype(np.int8)),
            "shapes": (("shape_time", "cable", "point", "coord"), self.shapes),
            "time": (("time",), self.t),
            "axis": (("axis",), np.array(layout.pose)),
            "cable": (("cable",), np.arange(1, n + 1)),
            "shape_time": (("shape_time",), self.shape_time),
            "coord": (("coord",), np.array(layout.coords)),
        }
        if layout is not PLANAR:
            values["rate_axis"] = (("rate_axis",), np.array(layout.rate))
        described_as = VARIABLES | (SPATIAL_VARIABLES if layout is not PLANAR else {})
        variables = {}
        for name, (dims, array) in values.items():
            units, long_name = described_as[name]
            described = {"long_name": long_name} | ({"units": units} if units else {})
            variables[name] = (dims, array, described)
        attrs = {
            "format_version": FORMAT_VERSION,
            "Conventions": "CF-1.10",
            "title": f"cdpr run of {self.name} on the {self.plant} plant",
            "metadata": json.dumps(self.metadata, default=_jsonable),
        }
        return variables, attrs

    def to_dataframe(self):
        """The recorded ticks as a ``pandas.DataFrame`` (one row per tick; the columns of
        ``columns``: t [s], pose, velocity, reference, error, flags and tensions per cable)."""
        import pandas as pd

        described = columns(self.tensions_commanded.shape[1], self.layout)
        frame = pd.DataFrame(np.column_stack(self._blocks()), columns=[c[0] for c in described])
        flags = [name for name, units, _ in described if units is None]  # 0/1 columns
        return frame.astype(dict.fromkeys(flags, np.int8))

    def _blocks(self) -> list[np.ndarray]:
        """The columns of ``columns`` as 2-D blocks, one row per tick."""
        return [
            self.t[:, None],
            self.pose,
            self.velocity,
            self.reference,
            self.tracking_error[:, None],
            self.feasible[:, None].astype(np.int8),
            self.tensions_commanded,
            self.tensions_end,
            self.tensions_min,
            self.tensions_max,
            self.slack.astype(np.int8),
        ]

    def to_netcdf(self, path: str | Path) -> Path:
        """Write the result as NetCDF-4 (h5netcdf), atomically (built in memory: a full
        disk is an ``OutputError``, see ``cdpr.atomic``): the file of ``to_xarray``, written
        without xarray (``cdpr.netcdf``)."""
        return write_bytes(path, bytes_of(*self._netcdf_parts()))

    def to_csv(self, path: str | Path) -> Path:
        """Write the recorded ticks as plain CSV (one header row, then numbers: what pandas
        and spreadsheets read as-is) and, beside it, ``<name>.csv-metadata.json``: the
        columns with their units (W3C CSV on the Web) and the run's metadata. Atomically."""
        path = Path(path)
        described = columns(self.tensions_commanded.shape[1], self.layout)
        sidecar = {
            "@context": "http://www.w3.org/ns/csvw",
            "url": path.name,
            "dc:title": f"cdpr run of {self.name} on the {self.plant} plant",
            "tableSchema": {
                "columns": [
                    {"name": name, "titles": name, "datatype": "double", "dc:description": text}
                    | ({"unit": units} if units else {})
                    for name, units, text in described
                ]
            },
            "cdpr:format_version": FORMAT_VERSION,
            "cdpr:metadata": self.metadata,
        }
        names, flags = [c[0] for c in described], [c[1] is None for c in described]
        table = np.column_stack(self._blocks())
        atomic_write(
            metadata_path(path),
            lambda tmp: Path(tmp).write_text(json.dumps(sidecar, indent=1, default=_jsonable)),
        )
        return atomic_write(path, lambda tmp: _write_csv(tmp, names, flags, table))

    @classmethod
    def load(cls, path: str | Path) -> Result:
        """Read a result written by ``to_netcdf`` (``.nc``) or ``to_csv`` (``.csv``); any
        file that is not one is a ``ResultFileError`` naming what is wrong."""
        path = Path(path)
        if not path.exists():
            raise ResultFileError(f"{path}: no such result file")
        try:
            if path.suffix == ".csv":
                return _load_csv(path)
            return _load_netcdf(path)
        except FileRefusedError as exc:
            raise ResultFileError(str(exc)) from None
        except (KeyError, IndexError, ValueError, TypeError, RecursionError) as exc:
            if isinstance(exc, ResultFileError):
                text = str(exc)
                message = text if text.startswith(str(path)) else f"{path}: {text}"
                raise ResultFileError(message) from None
            if isinstance(exc, KeyError):
                what = str(exc.args[0]).split(". Variables")[0] if exc.args else "a variable"
            else:
                what = type(exc).__name__
            raise ResultFileError(f"{path}: not a cdpr result ({what})") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise ResultFileError(f"{path}: cannot be read ({exc})") from None

    def stored_run(self, source: str, named: str | None = None) -> tuple[Any, str, list[str]]:
        """The scenario and plant stored with the result (what ``cdpr run --from`` reruns),
        and notes on how the rerun may differ: the stored scenario edited since it ran (its
        digest does not match), or a compensating controller made before the controllers
        followed the plant's length law (pinned to the paper's law it then inverted), or a
        waypoint path made when waypoints were always joined by a spline (pinned to it). A run
        that the stored scenario and plant alone would not repeat (an open-loop run, a start
        offset, a controller handed to ``cdpr.simulate``, a user's controller whose code is
        not the one that ran or not in the current folder, unless ``named``: the kind of
        ``--controller``) is a ResultFileError saying why."""
        from .scenario import from_toml

        text, plant = self.metadata.get("scenario"), self.metadata.get("plant")
        if not isinstance(text, str) or not isinstance(plant, str):
            raise ResultFileError(f"{source}: holds no stored scenario and plant to rerun")
        digest = self.metadata.get("scenario_sha256")
        notes = []
        if isinstance(digest, str) and digest != hashlib.sha256(text.encode()).hexdigest():
            notes.append(
                f"{source}: its stored scenario was edited since it ran (its digest does not "
                "match); rerunning it as it is now"
            )
        scenario = from_toml(text, f"{source} (stored scenario)")
        self._check_rerun(source, scenario.controller.kind, named)
        for pin in PINS:
            if pin.marker not in self.metadata and pin.applies(scenario):
                notes.append(f"{source}: {pin.note(scenario)}")
                scenario = scenario.override(pin.changes)
        return scenario, plant, notes

    def _check_rerun(self, source: str, kind: str, named: str | None) -> None:
        """A ResultFileError if the stored scenario of controller ``kind`` and its plant
        alone would not repeat this run (``stored_run``)."""
        from .controllers import user

        meta = self.metadata
        open_loop = meta.get("open_loop", "closed loop")
        if open_loop != "closed loop":
            raise ResultFileError(
                f"{source}: an open-loop run ({open_loop}); --from reruns closed-loop runs "
                "(rerun it from Python with cdpr.simulate(open_loop=...))"
            )
        if meta.get("initial_offset") is not None:
            raise ResultFileError(
                f"{source}: started {meta['initial_offset']} off the reference, which --from "
                "cannot repeat (rerun it from Python with cdpr.simulate(initial_offset=...))"
            )
        name = meta.get("controller")
        given = meta["controller_kind"] is None if "controller_kind" in meta else name != kind
        if given:
            raise ResultFileError(
                f"{source}: made by a controller handed to cdpr.simulate ({name}), which the "
                "result cannot name; rerun it from Python, or name its factory as controller."
                'kind = "python:MODULE:FACTORY" (--controller) to make results --from reruns'
            )
        if named is not None and named != kind:
            raise ResultFileError(
                f"--controller {named.removeprefix(user.PREFIX)}: {source} was made by the "
                f"controller {kind}; --from reruns a stored run as it was"
            )
        if user.is_user_kind(kind):
            problem = user.rerun_problem(
                kind, meta.get("controller_source"), named is not None, source
            )
            if problem is not None:
                raise ResultFileError(problem)


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return str(value)


def _load_netcdf(path: Path) -> Result:
    """The result in a NetCDF file read with h5py alone (xarray's reader took 0.15 s of a
    short run's file, and importing xarray 1 s): each variable as stored, a float
    variable's ``_FillValue`` read as NaN (as xarray decodes it)."""
    import h5py

    check_regular(path)  # a FIFO would keep HDF5 waiting
    try:
        with h5py.File(path, "r") as file:
            attrs = {key: _unwrapped(value) for key, value in file.attrs.items()}
            data = {
                name: _decoded(item)
                for name, item in file.items()
                if isinstance(item, h5py.Dataset)
            }
    except Exception as exc:  # noqa: BLE001 - any reader failure means an unusable file
        raise ResultFileError(f"{path}: not a readable NetCDF result ({exc})") from None
    _check_version(attrs.get("format_version"), path)
    missing = [name for name in NETCDF_VARIABLES if name not in data]
    if missing:
        raise ResultFileError(f"{path}: not a cdpr result (no variable named {missing[0]!r})")
    return Result(
        t=data["time"],
        pose=data["pose"],
        velocity=data["velocity"],
        reference=data["reference"],
        tensions_commanded=data["tensions_commanded"],
        tensions_end=data["tensions_end"],
        tensions_min=data["tensions_min"],
        tensions_max=data["tensions_max"],
        feasible=data["feasible"].astype(bool),
        slack=data["slack"].astype(bool),
        shape_time=data["shape_time"],
        shapes=data["shapes"],
        metadata=_json_object(json.loads(attrs["metadata"]), "metadata"),
    )


NETCDF_VARIABLES = (
    "time", "pose", "velocity", "reference", "tensions_commanded", "tensions_end",
    "tensions_min", "tensions_max", "feasible", "slack", "shape_time", "shapes",
)  # fmt: skip
"""The variables of a result's NetCDF file that ``Result.load`` reads."""


def _unwrapped(value: Any) -> Any:
    """A NetCDF attribute as h5netcdf reads it: a one-element array as its element."""
    if isinstance(value, np.ndarray) and value.size == 1:
        return value.reshape(-1)[0]
    return value


def _decoded(dataset) -> np.ndarray:
    """A NetCDF variable's values, its ``_FillValue`` NaN where it is a float's."""
    values = dataset[()]
    fill = dataset.attrs.get("_FillValue")
    if values.dtype.kind == "f" and fill is not None and not np.isnan(fill).all():
        values = np.where(values == fill, np.nan, values)
    return values


def _json_object(value: Any, what: str | Path) -> dict[str, Any]:
    """``value`` (parsed JSON) if it is an object; else a ResultFileError naming ``what``."""
    if not isinstance(value, dict):
        raise ResultFileError(f"{what} is a JSON {type(value).__name__}, not an object")
    return value


def _check_version(version: Any, where: str | Path) -> None:
    """A ResultFileError unless ``version`` is this cdpr's result format version."""
    if not isinstance(version, int | np.integer) or int(version) != FORMAT_VERSION:
        raise ResultFileError(
            f"{where}: result format version {version!r}, this cdpr reads version {FORMAT_VERSION}"
        )


CSV_ROWS = 10_000
"""Rows ``_write_csv`` formats at a time [-]."""


def _write_csv(path, names: list[str], flags: list[bool], table: np.ndarray) -> None:
    """``table`` (rows, columns) as CSV under a header of ``names``: each number the shortest
    text that reads back as the same float (Python's repr, as pandas writes them), the 0/1
    flag columns as integers, a missing value as an empty field: the bytes pandas' writer
    gives (a test compares), in a third to a half of its time. ``CSV_ROWS`` at a time."""
    row = ",".join("%d" if flag else "%r" for flag in flags) + "\n"
    with open(path, "w", newline="") as out:
        out.write(",".join(names) + "\n")
        for start in range(0, len(table), CSV_ROWS):
            block = table[start : start + CSV_ROWS]
            rows = [row % values for values in map(tuple, block.tolist())]
            if not np.isfinite(block).all():  # pandas' empty field for NaN; inf as it is
                rows = [
                    ",".join("" if text == "nan" else text for text in line[:-1].split(",")) + "\n"
                    for line in rows
                ]
            out.writelines(rows)


def _load_csv(path: Path) -> Result:
    lines = read_whole(path, csv_bytes(), "a CSV result read whole").decode().splitlines()
    if lines and lines[0].startswith("# "):  # older files: metadata on the first line
        metadata, lines = _json_object(json.loads(lines[0][2:]), "metadata"), lines[1:]
    else:
        sidecar = metadata_path(path)
        if not sidecar.is_file():
            raise ResultFileError(f"{path}: not a cdpr CSV result (no {sidecar.name} beside it)")
        described = _json_object(
            json.loads(read_whole(sidecar, SIDECAR_BYTES, "a result's metadata")), sidecar
        )
        _check_version(described.get("cdpr:format_version"), sidecar)
        metadata = _json_object(described.get("cdpr:metadata"), "metadata")
    rows = list(csv.reader(lines))
    if len(rows) < 2:
        raise ResultFileError(f"{path}: a CSV result without rows")
    header, data = rows[0], np.array(rows[1:], dtype=float).reshape(-1, len(rows[0]))
    col = {name: k for k, name in enumerate(header)}
    n = sum(name.startswith("T_cmd_") for name in header)
    layout = PLANAR if "theta" in col else SPATIAL
    rates = list(layout.rate_columns)
    velocity = (
        data[:, [col[c] for c in rates]]
        if all(c in col for c in rates)
        else np.full((len(data), len(rates)), np.nan)
    )

    def block(prefix: str) -> np.ndarray:
        return data[:, [col[f"{prefix}{i + 1}"] for i in range(n)]]

    return Result(
        t=data[:, col["t"]],
        pose=data[:, [col[a] for a in layout.pose]],
        velocity=velocity,
        reference=data[:, [col[f"{a}_ref"] for a in layout.pose]],
        tensions_commanded=block("T_cmd_"),
        tensions_end=block("T_end_"),
        tensions_min=block("T_min_"),
        tensions_max=block("T_max_"),
        feasible=data[:, col["feasible"]].astype(bool),
        slack=block("slack_").astype(bool),
        metadata=metadata,
    )
