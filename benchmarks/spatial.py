"""Real-time factor of the spatial robots' closed loop on massless and massive cables, beside
the planar paper case 1 measured in the same run.

    python benchmarks/spatial.py [--rounds 15]

Each round runs every case once (interleaved, so that the slow phases of a shared machine hit
them alike); the loop's wall time is the result's ``wall_time`` (set-up excluded). Printed per
case: the real-time factor (simulated time / wall time) as median [min – max], the time per
controller tick [µs], and the median ratio of its tick time to the planar case's (on the
same plant).
"""

from __future__ import annotations

import argparse

import numpy as np

import cdpr

CASES = tuple(
    (name, plant, kind)
    for plant in ("massless", "massive")
    for name, kind in (("paper-case1", "planar reference"), ("cogiro", "spatial"),
                       ("ipanema3", "spatial"))
)  # fmt: skip
"""(scenario, plant, kind) in the order printed; each plant's first row is its planar
reference."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=15)
    rounds = parser.parse_args().rounds
    scenarios = [cdpr.load(name) for name, _, _ in CASES]
    for s, (_, plant, _) in zip(scenarios, CASES, strict=True):  # compile or load the kernels
        cdpr.simulate(s.override({"simulation.duration": 0.1}), plant)
    walls = np.zeros((rounds, len(CASES)))
    ticks = np.zeros(len(CASES))
    simulated = np.zeros(len(CASES))
    for k in range(rounds):
        for j, (s, (_, plant, _)) in enumerate(zip(scenarios, CASES, strict=True)):
            r = cdpr.simulate(s, plant)
            walls[k, j] = r.metadata["wall_time"]
            simulated[j], ticks[j] = r.t[-1], len(r.t)
    per_tick = walls / ticks  # [s]
    print(
        f"{'case':<14} {'plant':<9} {'kind':<17} {'RTF median [min – max]':>28} {'µs/tick':>8} "
        f"{'× planar':>9}"
    )
    for j, (name, plant, kind) in enumerate(CASES):
        rtf = simulated[j] / walls[:, j]
        reference = next(k for k, case in enumerate(CASES) if case[1] == plant)
        ratio = np.median(per_tick[:, j] / per_tick[:, reference])
        print(
            f"{name:<14} {plant:<9} {kind:<17} {np.median(rtf):>10.0f} [{rtf.min():.0f} – "
            f"{rtf.max():.0f}]{'':>6} {1e6 * np.median(per_tick[:, j]):>8.2f} {ratio:>9.2f}"
        )


if __name__ == "__main__":
    main()
