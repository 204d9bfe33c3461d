"""Snapshot the numbers that a refactor must keep, and compare two snapshots.

    python tools/snapshot.py capture OUT.npz      # run the cases below with the cdpr on the path
    python tools/snapshot.py compare A.npz B.npz  # largest differences, per case and array

Cases: both paper cases, both plants, at the default gains and at the reproduction setting,
plant options, recording options, a line path, failures (their messages and partial results),
open-loop runs, and the compensating controllers on both plants. Uses only the public API
(``cdpr.load``, ``cdpr.simulate``), so that the same script runs against the code before and
after a change.
"""

from __future__ import annotations

import json
import sys
import warnings

import numpy as np

ARRAYS = (
    "t",
    "pose",
    "velocity",
    "reference",
    "tensions_commanded",
    "tensions_end",
    "tensions_min",
    "tensions_max",
    "feasible",
    "slack",
    "shape_time",
    "shapes",
)
NAMED = {
    "controller.natural_frequency": 3.0,
    "massive.modes": 8,
    "trajectory.hold": 1.0,
    "controller.feedforward": True,
}
LINE = {
    "trajectory.path": "line",
    "trajectory.center": None,
    "trajectory.radius": None,
    "trajectory.start": [18.0, 4.0],
    "trajectory.end": [23.0, 6.0],
    "controller.kp": [50.0, 60.0, 70.0],
    "controller.kd": [10.0, 12.0, 14.0],
    "controller.ki": [5.0, 6.0, 7.0],
    "controller.feedforward": False,
}


def cases():
    """(label, scenario name, overrides, plant, simulate keywords)."""
    out = []
    for case in ("paper-case1", "paper-case2"):
        for plant in ("massless", "massive"):
            out.append((f"{case}-{plant}-default", case, {}, plant, {}))
            out.append((f"{case}-{plant}-named", case, NAMED, plant, {}))
    one = "paper-case1"
    out += [
        (
            "options",
            one,
            {"massive.end_force": "paper", "massive.length_law": "exact", "cables.damping": 0.3},
            "massive",
            {},
        ),
        (
            "recording",
            one,
            {"simulation.record_every": 7, "massive.shape_every": 13, "massive.shape_points": 5},
            "massive",
            {},
        ),
        (
            "bilateral",
            one,
            {"controller.natural_frequency": 3.0, "massive.tension_only": False},
            "massive",
            {},
        ),
        ("line-massive", one, LINE | {"simulation.duration": 1.5}, "massive", {}),
        ("line-massless", one, LINE, "massless", {}),
        ("modes16-etd", one, {"massive.modes": 16}, "massive", {}),
        ("case2-rk4", "paper-case2", {"massive.integrator": "rk4"}, "massive", {}),
        (
            "slack",
            one,
            {"cables.f_min": 0.0, "controller.natural_frequency": 2.0, "simulation.duration": 2.5},
            "massive",
            {},
        ),
        (
            "strain-events",
            one,
            {"controller.natural_frequency": 3.0, "massive.strain_limit": 0.02},
            "massive",
            {},
        ),
        ("python-massless", one, {}, "massless", {"engine": "python"}),
        (
            "python-massive",
            "paper-case2",
            {"simulation.duration": 1.0},
            "massive",
            {"engine": "python"},
        ),
        (
            "fail-infeasible",
            one,
            {"controller.infeasible": "error", "controller.natural_frequency": 3.0},
            "massive",
            {},
        ),
        (
            "fail-diverging",
            "paper-case2",
            {"massive.modes": 16, "simulation.substeps": 1},
            "massive",
            {},
        ),
        (
            "open-lengths",
            one,
            {"simulation.duration": 0.5},
            "massive",
            {"open_loop": "lengths", "initial_offset": (0.05, 0.0, 0.0)},
        ),
    ]
    for kind in ("compensated", "model-based"):
        for case in ("paper-case1", "paper-case2"):
            changes = {"controller.kind": kind, "controller.natural_frequency": 3.0}
            out.append((f"{kind}-{case}", case, changes, "massive", {}))
        out.append((f"{kind}-massless", one, {"controller.kind": kind}, "massless", {}))
    return out


def capture(path: str) -> None:
    import cdpr

    arrays, meta = {}, {}
    for label, case, changes, plant, kwargs in cases():
        scenario = cdpr.load(case).override(changes)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            try:
                result = cdpr.simulate(scenario, plant, **kwargs)
                message = ""
            except cdpr.SimulationError as exc:
                result, message = exc.result, str(exc)
        for name in ARRAYS:
            arrays[f"{label}/{name}"] = np.asarray(getattr(result, name))
        info = result.metadata.get("integration", {})
        meta[label] = {
            "status": result.status,
            "message": message,
            "events": result.events,
            "integration": {k: v for k, v in info.items() if k != "notes"}
            | {"notes": info.get("notes", {})},
        }
        print(f"{label}: max error {1e3 * result.max_tracking_error:.6f} mm", flush=True)
    arrays["__meta__"] = np.array(json.dumps(meta, default=str))
    np.savez_compressed(path, **arrays)


def compare(a_path: str, b_path: str) -> int:
    a, b = np.load(a_path), np.load(b_path)
    worst = 0.0
    found = [{k.split("/")[0] for k in z.files if "/" in k} for z in (a, b)]
    for label in sorted(found[0] ^ found[1]):
        print(f"{label}: in one snapshot only")
    labels = sorted(found[0] & found[1])
    for label in labels:
        row = []
        for name in ARRAYS:
            x, y = a[f"{label}/{name}"].astype(float), b[f"{label}/{name}"].astype(float)
            if x.shape != y.shape:
                row.append(f"{name}: shape {x.shape} vs {y.shape}")
                worst = np.inf
                continue
            if x.size:
                scale = max(1.0, float(np.abs(x).max()))
                diff = float(np.abs(x - y).max()) / scale
                worst = max(worst, diff)
                if diff > 0:
                    row.append(f"{name} {diff:.1e}")
        print(f"{label}: " + (", ".join(row) or "identical"))
    ma, mb = json.loads(str(a["__meta__"])), json.loads(str(b["__meta__"]))
    for label in labels:
        for key in ("status", "message"):
            if ma[label][key] != mb[label][key]:
                print(f"{label}: {key} differs:\n  {ma[label][key]}\n  {mb[label][key]}")
        ea, eb = ma[label]["events"], mb[label]["events"]
        if [(e["kind"], e.get("cable"), e["time"]) for e in ea] != [
            (e["kind"], e.get("cable"), e["time"]) for e in eb
        ]:
            print(f"{label}: events differ:\n  {ea}\n  {eb}")
    print(f"largest difference, relative to each array's largest value: {worst:.2e}")
    return 0 if worst <= 1e-9 else 1


def main() -> int:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    commands.add_parser("capture", help="run the cases, store their arrays").add_argument("out")
    both = commands.add_parser("compare", help="largest differences of two snapshots")
    both.add_argument("a")
    both.add_argument("b")
    args = parser.parse_args()
    if args.command == "capture":
        capture(args.out)
        return 0
    return compare(args.a, args.b)


if __name__ == "__main__":
    sys.exit(main())
