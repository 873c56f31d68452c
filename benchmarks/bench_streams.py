"""The cost of per-row random streams (batch invariance) against one shared generator.

    python benchmarks/bench_streams.py [--steps N]

Per control step a learner needs one standard-normal vector per row: B = 50 numbers for the
pendulum's rl batch, 12 per run for the hexapod. "shared" is what the package did before batch
invariance (one ``rng.standard_normal`` call for the whole batch per step, which ties a row's
numbers to the batch); "per row" is :class:`hkrl_edu._streams.RowStreams` (one generator per row,
drawn in blocks of 1000). Both are timed side by side, interleaved, best of 5; the ratio is the
number to read. The learner step it sits in costs about 100-400 us (docs/benchmarks_learners.md).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from hkrl_edu._streams import RowStreams


def _time(fn, steps):
    t = time.perf_counter()
    for _ in range(steps):
        fn()
    return (time.perf_counter() - t) / steps * 1e6


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    args = ap.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.2f}")
    print("| batch | numbers per row | shared generator (us/step) | per-row streams (us/step) | ratio |")
    print("|---|---|---|---|---|")
    for B, k in ((50, 1), (10, 12), (1, 12)):
        rng = np.random.default_rng(0)
        streams = RowStreams(range(B), k)
        shared, per_row = [], []
        for _ in range(5):
            shared.append(_time(lambda B=B, k=k, rng=rng: rng.standard_normal((B, k)), args.steps))
            per_row.append(_time(streams.draw, args.steps))
        a, b = min(shared), min(per_row)
        print(f"| {B} | {k} | {a:.2f} | {b:.2f} | {b / a:.2f} |")


if __name__ == "__main__":
    main()
