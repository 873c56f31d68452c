"""Which short protocol orders rl and hk as the full Fig. 4 run does, and how often.

    # 1. collect: many independent short runs per controller (seed 1: not the decisive run's)
    hkrl-edu hexapod --runs 40 --trials 300 --set trial_duration=10 --set seed=1 \\
        --set batch_size=10 --workers 2 --out results/sweeps/classroom_L10
    # 2. judge every (runs, trials) protocol inside it against the full run's ordering
    python benchmarks/classroom_study.py results/sweeps/classroom_L10 --full results/fig4

A protocol of R runs x T trials of length L is one seed's group of R consecutive runs, cut to
their first T trials (a shorter run is a prefix of a longer one, trial for trial), so one
collection of N runs x T_max trials at trial length L judges every R <= N and T <= T_max at that
L. The full run's ordering is the sign of hk - rl over trials 3801-4000 in its summary (``--full``
a results folder, or ``--full hk`` / ``--full rl``). Each protocol's agreement is the fraction of
its N // R seeds that order the controllers the same way, with a Wilson 95 % interval; its cost is
the CPU time of the quickstart's hexapod part, from the per-trial costs in docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hkrl_edu.experiments.reports import read_parts, run_arrays
from hkrl_edu.experiments.stats import protocol_agreement

#: CPU seconds per simulated second, per run, with R = 5 runs in a batch (docs/benchmarks.md:
#: 379 us (rl) and 492 us (hk) per 20 ms control step).
CPU_PER_SIM_SECOND = {"rl": 0.379e-3 / 0.02, "hk": 0.492e-3 / 0.02}


def full_ordering(arg: str) -> int:
    """+1 if the full run has hk above rl over trials 3801-4000, -1 if below."""
    if arg in ("hk", "rl"):
        return 1 if arg == "hk" else -1
    summary = json.loads((Path(arg) / "hexapod.json").read_text())["summary"]
    w = "3801-4000"
    return 1 if summary["hk"]["windows"][w]["mean"] > summary["rl"]["windows"][w]["mean"] else -1


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("collection", type=Path, help="results folder of many short runs")
    ap.add_argument("--full", required=True, help="the full run's folder, or hk / rl")
    ap.add_argument("--runs", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--trials", type=int, nargs="+", default=[25, 50, 100, 150, 200, 300])
    ap.add_argument("--window", type=int, default=25, help="trials averaged at the end")
    args = ap.parse_args(argv)
    cfg = json.loads((args.collection / "hexapod.config.json").read_text())
    data = run_arrays(read_parts(args.collection)[0])
    full = full_ordering(args.full)
    print(f"full run: hk {'above' if full > 0 else 'below'} rl; collection: "
          f"{ {c: a.shape for c, a in data.items()} } runs x trials of {cfg['trial_duration']:g} s")
    print("| runs | trials | seeds | agree | fraction (95 % interval) | CPU per protocol (min) |")
    print("|---|---|---|---|---|---|")
    for R in args.runs:
        for T in args.trials:
            # a collection still running: only the runs that have finished T trials
            done = {c: a[np.isfinite(a[:, :T]).all(axis=1)] for c, a in data.items()}
            if min(len(a) for a in done.values()) < R or T > min(a.shape[1] for a in done.values()):
                continue
            a = protocol_agreement(done, R, T, min(args.window, T), full)
            cpu = R * T * cfg["trial_duration"] * sum(CPU_PER_SIM_SECOND.values()) / 60
            print(f"| {R} | {T} | {a['seeds']} | {a['agree']} | {a['fraction']:.2f} "
                  f"({a['ci95'][0]:.2f}-{a['ci95'][1]:.2f}) | {cpu:.1f} |")


if __name__ == "__main__":
    main()
