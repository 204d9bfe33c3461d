"""What checked mode costs a user's compiled step: ``cdpr.CompiledController`` checked (the
default) against ``checked=False``, measured in one run.

    python benchmarks/plugins.py                 # print the table (a few minutes)
    python benchmarks/plugins.py --write docs/performance.md

The user's step is examples/pd_gravity.py's PD. Two measures, each from interleaved rounds
(checked and unchecked alternate, so that the slow phases of a shared machine hit both
alike): the closed loop's wall time per tick (each round the best of 3 runs of 3 s, set-up
excluded), and the step alone, called on the recorded states of a massive run and timed call
by call with a monotonic clock (each round's median over the ticks, the clock's own cost
subtracted). Ratio = checked / unchecked in the same round (above 1: checked is slower):
the median and range over the rounds.
"""

from __future__ import annotations

import argparse

import numpy as np
from run import CASES, _clock, _replay, pd_example

import cdpr

ROUNDS = 15
SECTION = "## A user's step in checked mode"


def controllers(pd, scenario: cdpr.Scenario) -> dict[str, cdpr.CompiledController]:
    """The example's PD for the scenario, checked and unchecked."""
    gains = scenario.controller_settings().gains
    checked = pd.pd_controller(scenario, kp=gains.kp[0], kd=gains.kd[0])
    unchecked = cdpr.CompiledController(
        checked.step, checked.params, name=checked.name, checked=False
    )
    return {"checked": checked, "unchecked": unchecked}


def loop_rows(pd) -> list[list[str]]:
    """µs per tick of the closed loop, checked and unchecked, per case and plant."""
    rows = []
    for case in CASES:
        base = cdpr.load(case)
        for plant in ("massless", "massive"):
            pair = controllers(pd, base)
            per_tick = {name: [] for name in pair}
            for _ in range(ROUNDS):
                for name, controller in pair.items():
                    best = np.inf
                    for _ in range(3):
                        r = cdpr.simulate(base, plant, controller=controller)
                        assert r.metadata["engine"] == "compiled"
                        best = min(best, r.metadata["wall_time"] / (len(r.t) - 1))
                    per_tick[name].append(best)
            rows.append(row(case, f"closed loop, {plant}", per_tick))
    return rows


def step_rows(pd) -> list[list[str]]:
    """µs per call of the step alone, checked and unchecked, on a massive run's states."""
    from cdpr.engine.reference import References

    replay, clock_cost = _replay()
    overhead = float(np.median(clock_cost(100_000)))
    rows = []
    for case in CASES:
        base = cdpr.load(case)
        pair = controllers(pd, base)
        recorded = cdpr.simulate(base, "massive", controller=pair["unchecked"])
        ticks = len(recorded.t)
        trajectory = base.make_trajectory()
        references = References(trajectory, 1e-3, (0.0,), ticks - 1).chunk(0)[:ticks]
        arrays = (
            np.ascontiguousarray(recorded.t),
            np.ascontiguousarray(recorded.pose),
            np.ascontiguousarray(recorded.velocity),
            np.ascontiguousarray(references),
            np.zeros(base.make_robot().n_cables),
        )
        per_call = {name: [] for name in pair}
        for _ in range(ROUNDS):
            for name, controller in pair.items():
                face = controller.face()
                costs = np.zeros(ticks, dtype=np.int64)
                replay(face.step, face.params, face.state, *arrays, costs)
                per_call[name].append(np.median((costs - overhead) / 1e9))
        rows.append(row(case, "the step alone", per_call))
    return rows


def row(case: str, what: str, seconds: dict[str, list[float]]) -> list[str]:
    checked, unchecked = np.array(seconds["checked"]), np.array(seconds["unchecked"])
    ratio = checked / unchecked
    out = [
        case,
        what,
        f"{1e6 * np.median(unchecked):.3f}",
        f"{1e6 * np.median(checked):.3f}",
        f"{np.median(ratio):.2f}",
        f"{ratio.min():.2f}–{ratio.max():.2f}",
    ]
    print(" | ".join(out), flush=True)
    return out


def markdown(rows: list[list[str]]) -> str:
    header = ["case", "measure", "unchecked [µs]", "checked [µs]", "checked / unchecked", "range"]
    lines = [
        SECTION,
        "",
        "Measured by `python benchmarks/plugins.py`: examples/pd_gravity.py's PD as a "
        "`cdpr.CompiledController`, checked (the default: bounds checks in the step, pose, "
        "velocity and reference read-only, the forces checked finite every tick) against "
        f"`checked=False`, in {ROUNDS} interleaved rounds. The closed loop: wall time per "
        "tick, each round the best of 3 runs of 3 s; the step alone: each round's median over "
        "the ticks of a massive run's recorded states, each call timed. The ratio is taken "
        "within a round; its median and range over the rounds.",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
        *("| " + " | ".join(r) + " |" for r in rows),
    ]
    return "\n".join(lines) + "\n\n"  # a blank line before the next section


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", help="put the table into this Markdown file (its own section)")
    args = parser.parse_args()
    _clock()  # compile the clock first
    pd = pd_example()
    print("case | measure | unchecked [us] | checked [us] | checked / unchecked | range")
    rows = loop_rows(pd) + step_rows(pd)
    text = markdown(rows)
    print(text)
    if args.write:
        from pathlib import Path

        from compare import write_section

        write_section(Path(args.write), SECTION, text)


if __name__ == "__main__":
    main()
