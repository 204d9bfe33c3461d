"""Real-time factor of the spatial robots' closed loop (massless cables), beside the planar
paper case 1 measured in the same run.

    python benchmarks/spatial.py [--rounds 15]

Each round runs every case once (interleaved, so that the slow phases of a shared machine hit
them alike); the loop's wall time is the result's ``wall_time`` (set-up excluded). Printed per
case: the real-time factor (simulated time / wall time) as median [min – max], the time per
controller tick [µs], and the median ratio of its tick time to the planar case's.
"""

from __future__ import annotations

import argparse

import numpy as np

import cdpr

CASES = (("paper-case1", "planar reference"), ("cogiro", "spatial"), ("ipanema3", "spatial"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=15)
    rounds = parser.parse_args().rounds
    scenarios = [cdpr.load(name) for name, _ in CASES]
    for s in scenarios:  # compile or load the kernels
        cdpr.simulate(s.override({"simulation.duration": 0.1}), "massless")
    walls = np.zeros((rounds, len(CASES)))
    ticks = np.zeros(len(CASES))
    simulated = np.zeros(len(CASES))
    for k in range(rounds):
        for j, s in enumerate(scenarios):
            r = cdpr.simulate(s, "massless")
            walls[k, j] = r.metadata["wall_time"]
            simulated[j], ticks[j] = r.t[-1], len(r.t)
    per_tick = walls / ticks  # [s]
    print(
        f"{'case':<14} {'kind':<17} {'RTF median [min – max]':>28} {'µs/tick':>8} {'× planar':>9}"
    )
    for j, (name, kind) in enumerate(CASES):
        rtf = simulated[j] / walls[:, j]
        ratio = np.median(per_tick[:, j] / per_tick[:, 0])
        print(
            f"{name:<14} {kind:<17} {np.median(rtf):>10.0f} [{rtf.min():.0f} – {rtf.max():.0f}]"
            f"{'':>6} {1e6 * np.median(per_tick[:, j]):>8.2f} {ratio:>9.2f}"
        )


if __name__ == "__main__":
    main()
