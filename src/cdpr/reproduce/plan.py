"""The plan of the reproduction: the paper's two case studies, the gain rule and a
sensitivity study, as ``simulate`` runs, and running them.

Every number of the reproduction report comes from a ``cdpr.simulate`` call listed here
(scenario name, plant, overrides); the runs execute in parallel processes.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..controllers.options import TERMS
from ..results import Result
from ..scenario import Scenario, load
from ..workers import process_pool, resolved

CASES = ("paper-case1", "paper-case2")
PLANTS = ("massless", "massive")
SPEC_ERROR = 0.010
"""The paper's specification for the massless closed loop: max tracking error [m]."""


@dataclass(frozen=True)
class Settings:
    """What the reproduction runs.

    natural_frequency [rad/s] with feed-forward: the named reproduction setting.
    bandwidths [rad/s]: scan with feed-forward; pid_bandwidths [rad/s]: scan without it.
    dampings [N·s/m²], mode_counts: sensitivity of the massive plant at the named setting.
    kinds: the compensating controllers scanned over the bandwidths (massive plant); every
    combination of the compensated controller's terms at the named setting (the ablation);
    mismatches [-]: relative errors of the controllers' EA and ρA, case 1 at
    mismatch_frequency [rad/s].
    """

    natural_frequency: float = 3.0
    modes: int = 8
    hold: float = 1.0
    bandwidths: tuple[float, ...] = (1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 7.0, 10.0, 15.0, 20.0)
    pid_bandwidths: tuple[float, ...] = (20.0, 30.0, 50.0, 75.0, 100.0)
    dampings: tuple[float, ...] = (0.0, 0.01, 0.1, 0.3, 1.0)
    mode_counts: tuple[int, ...] = (2, 4, 8, 16)
    kinds: tuple[str, ...] = ("compensated", "model-based")
    mismatches: tuple[float, ...] = (-0.10, -0.05, -0.02, -0.01, 0.01, 0.02, 0.05, 0.10)
    mismatch_frequency: float = 5.0
    label: str = "default"

    @classmethod
    def fast(cls) -> Settings:
        """Fewer modes, a shorter hold and coarse scans (for tests and quick looks)."""
        return cls(
            modes=4,
            hold=0.3,
            bandwidths=(2.0, 3.0, 10.0),
            pid_bandwidths=(50.0, 75.0),
            dampings=(0.0, 0.3),
            mode_counts=(2, 4),
            mismatches=(-0.10, -0.01, 0.01, 0.10),
            label="fast",
        )

    def base(self) -> dict[str, Any]:
        """Overrides shared by every run."""
        return {
            "massive.modes": self.modes,
            "trajectory.hold": self.hold,
            "controller.feedforward": True,
        }

    def named(self) -> dict[str, Any]:
        """Overrides of the named reproduction setting."""
        return self.base() | {"controller.natural_frequency": self.natural_frequency}


@dataclass(frozen=True)
class Run:
    """One simulate call: scenario name, plant, shared overrides ``base`` and the run's own
    ``changes``; ``group`` says what it is for; ``keep`` keeps the whole Result (figures)."""

    group: str
    case: str
    plant: str
    base: tuple[tuple[str, Any], ...]
    changes: tuple[tuple[str, Any], ...] = ()
    keep: bool = False

    def scenario(self) -> Scenario:
        changes = dict(self.base) | dict(self.changes)
        return load(self.case).override(
            {k: list(v) if isinstance(v, tuple) else v for k, v in changes.items()}
        )

    @property
    def key(self) -> tuple:
        return (self.group, self.case, self.plant, self.changes)


def _items(d: dict[str, Any]) -> tuple[tuple[str, Any], ...]:
    return tuple(sorted(d.items()))


def term_subsets() -> list[tuple[str, ...]]:
    """Every combination of the compensated controller's terms, from none to all."""
    return [c for k in range(len(TERMS) + 1) for c in itertools.combinations(TERMS, k)]


def kind_run(case: str, kind: str, wn: float, base) -> Run:
    return Run(
        "kind",
        case,
        "massive",
        base,
        _items({"controller.kind": kind, "controller.natural_frequency": wn}),
    )


def ablation_run(case: str, terms: tuple[str, ...], named) -> Run:
    return Run(
        "ablation",
        case,
        "massive",
        named,
        _items({"controller.kind": "compensated", "controller.terms": terms}),
    )


def mismatch_run(kind: str, quantity: str, error: float, settings: Settings, base) -> Run:
    value = float(f"{getattr(load('paper-case1').cables, quantity) * (1 + error):.12g}")
    return Run(
        "mismatch",
        "paper-case1",
        "massive",
        base,
        _items(
            {
                "controller.kind": kind,
                "controller.natural_frequency": settings.mismatch_frequency,
                f"controller.model.{quantity}": value,
            }
        ),
    )


def plan(settings: Settings) -> list[Run]:
    """Every run of the reproduction."""
    base, named = _items(settings.base()), _items(settings.named())
    runs: list[Run] = []
    for case in CASES:
        for plant in PLANTS:
            runs.append(Run("named", case, plant, named, keep=True))
            for wn in settings.bandwidths:
                runs.append(
                    Run(
                        "bandwidth", case, plant, base, _items({"controller.natural_frequency": wn})
                    )
                )
            for wn in settings.pid_bandwidths:
                runs.append(
                    Run(
                        "pid",
                        case,
                        plant,
                        base,
                        _items(
                            {"controller.natural_frequency": wn, "controller.feedforward": False}
                        ),
                    )
                )
        for c in settings.dampings:
            runs.append(Run("damping", case, "massive", named, _items({"cables.damping": c})))
        for m in settings.mode_counts:
            runs.append(Run("modes", case, "massive", named, _items({"massive.modes": m})))
        for key, value in (
            ("massive.length_law", "exact"),
            ("massive.tension_only", False),
            ("massive.end_force", "paper"),
        ):
            runs.append(Run("choice", case, "massive", named, _items({key: value})))
        runs += [kind_run(case, k, wn, base) for k in settings.kinds for wn in settings.bandwidths]
        runs += [ablation_run(case, terms, named) for terms in term_subsets()]
    runs += [
        mismatch_run(kind, quantity, error, settings, base)
        for kind in settings.kinds
        for quantity in ("EA", "rhoA")
        for error in settings.mismatches
    ]
    return runs


@dataclass(frozen=True)
class Outcome:
    """The summary of one run (and its Result when kept)."""

    run: Run
    summary: dict[str, Any]
    result: Result | None = None


def time_at_limits(result: Result, f_min: float, f_max: float) -> float:
    """Time during which some commanded tension sits at a limit [s]."""
    if len(result.t) < 2:
        return 0.0
    tol = 1e-6 * f_max
    at = np.any(
        (result.tensions_commanded <= f_min + tol) | (result.tensions_commanded >= f_max - tol),
        axis=1,
    )
    return float(at[:-1].sum() * (result.t[1] - result.t[0]))


def execute(run: Run) -> Outcome:
    """Run one simulation and summarise it (top level, so that worker processes can call it)."""
    from ..simulate import SimulationError, simulate

    scenario = run.scenario()
    try:
        result = simulate(scenario, run.plant)
    except SimulationError as exc:
        result = exc.result
    summary = result.summary() | {
        "time_at_limits": time_at_limits(result, scenario.cables.f_min, scenario.cables.f_max),
        "wall_time": result.metadata.get("wall_time", float("nan")),
        "message": result.metadata.get("message", ""),
    }
    return Outcome(run, summary, result if run.keep else None)


@dataclass
class Reproduction:
    """All outcomes of a reproduction, indexed by run key."""

    settings: Settings
    outcomes: dict[tuple, Outcome] = field(default_factory=dict)

    def find(self, group: str, case: str, plant: str, **changes: Any) -> Outcome:
        """The outcome of a run by its group, case, plant and own overrides."""
        return self.outcomes[(group, case, plant, _items(changes))]

    def named(self, case: str, plant: str) -> Outcome:
        """A run at the named reproduction setting."""
        return self.find("named", case, plant)

    def summary(self, group: str, case: str, plant: str, **changes: Any) -> dict[str, Any]:
        return self.find(group, case, plant, **changes).summary


def reproduce(
    settings: Settings | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Reproduction:
    """Run every simulation of the reproduction, in ``workers`` processes (default: all cores)."""
    settings = settings or Settings()
    runs = plan(settings)
    workers = resolved(workers)
    out = Reproduction(settings)
    if workers == 1:
        outcomes = map(execute, runs)
        for k, outcome in enumerate(outcomes):
            out.outcomes[outcome.run.key] = outcome
            if progress:
                progress(k + 1, len(runs))
        return out
    # the longest runs first keeps both cores busy until the end
    order = sorted(runs, key=lambda r: (r.plant != "massive", r.case != "paper-case2"))
    with process_pool(workers) as pool:
        for k, outcome in enumerate(pool.map(execute, order, chunksize=1)):
            out.outcomes[outcome.run.key] = outcome
            if progress:
                progress(k + 1, len(runs))
    return out
