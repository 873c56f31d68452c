"""Which short protocol orders rl and hk as the full Fig. 4 run does, and how often.

    # 1. collect: many independent short runs per controller (seed 1: not the decisive run's)
    hkrl-edu hexapod --runs 40 --trials 200 --set trial_duration=10 --set seed=1 \\
        --set physics_hz=400 --set batch_size=10 --workers 2 --out results/sweeps/classroom_L10_400hz
    # 2. judge every (runs, trials) protocol inside it against the full run's ordering
    python analysis/classroom_study.py results/sweeps/classroom_L10_400hz --full results/fig4

A protocol of R runs x T trials of length L is one seed's group of R consecutive runs, cut to
their first T trials (a shorter run is a prefix of a longer one, trial for trial), so one
collection of N runs x T_max trials at trial length L judges every R <= N and T <= T_max at that
L. The full run's ordering is the sign of hk - rl over trials 3801-4000 in its summary (``--full``
a results folder, or ``--full hk`` / ``--full rl``). Each protocol's agreement is the fraction of
its N // R seeds that order the controllers the same way, with a Wilson 95 % interval.  Its cost
is the wall time on 2 cores, one controller per core (the hk job is the longer), from the
measured CPU time per run and control step at the collection's physics rate (``CPU_PER_STEP``).
A protocol *qualifies* when it agrees in at least 80 % of its seeds, its Wilson lower bound is at
least 0.6, and it takes at most 10 minutes; the cheapest one that qualifies is named at the end.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hkrl_edu.experiments.reports import read_parts, run_arrays
from hkrl_edu.experiments.stats import CLASSROOM_WINDOW, protocol_agreement

#: CPU seconds per run and 20 ms control step (env + learner), R = 10 runs in a batch, by physics
#: rate; measured on idle cores on 2026-12-18 (docs/benchmarks_learners.md, third session).  A
#: classroom's R = 1-3 runs share less of the learner's cost, so these read low for it: on idle
#: cores on 2026-12-24, 20 trials of 10 s at 400 Hz took 24.5 s (R = 1) and 43.9 s (R = 2) with
#: the whole CLI, about 12 % and 6 % above this model once its 3 s start-up is taken off.  A
#: protocol's own wall time is measured in full before it is chosen: 1 run x 300 trials of 10 s
#: at 400 Hz took 4 min 41 s on idle cores on 2026-12-25 (another machine, with AVX-512), 4.8 here.
CPU_PER_STEP = {100: {"rl": 549e-6, "hk": 660e-6}, 400: {"rl": 1543e-6, "hk": 1922e-6}}
#: The protocol's targets (docs/results.md, the plan's section 4).
MIN_AGREEMENT, MIN_WILSON_LOWER, MAX_MINUTES = 0.8, 0.6, 10.0


def protocol_minutes(runs: int, trials: int, trial_duration: float, physics_hz: int,
                     control_hz: int = 50) -> float:
    """Wall minutes of R runs x T trials of L seconds per controller, one controller per core
    (``CPU_PER_STEP`` is per control step at 50 Hz, the paper's)."""
    if physics_hz not in CPU_PER_STEP:
        raise ValueError(f"physics_hz must be one of {sorted(CPU_PER_STEP)} (the measured rates), "
                         f"got {physics_hz!r}")
    if control_hz != 50:
        raise ValueError(f"control_hz must be 50 (the measured rate), got {control_hz!r}")
    steps = runs * trials * trial_duration * control_hz
    return max(steps * c for c in CPU_PER_STEP[physics_hz].values()) / 60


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
    ap.add_argument("--window", type=int, default=CLASSROOM_WINDOW,
                    help="trials averaged at the end")
    args = ap.parse_args(argv)
    cfg = json.loads((args.collection / "hexapod.config.json").read_text())
    data = run_arrays(read_parts(args.collection)[0])
    full = full_ordering(args.full)
    control_hz = round(1.0 / cfg["ac"]["dt"])  # the config stores the control step, ac.dt
    print(f"full run: hk {'above' if full > 0 else 'below'} rl; collection: "
          f"{ {c: a.shape for c, a in data.items()} } runs x trials of {cfg['trial_duration']:g} s")
    print("| runs | trials | seeds | agree | fraction (95 % interval) | wall on 2 cores (min) | qualifies |")
    print("|---|---|---|---|---|---|---|")
    best = None
    for R in args.runs:
        for T in args.trials:
            # a collection still running: only the runs that have finished T trials
            done = {c: a[np.isfinite(a[:, :T]).all(axis=1)] for c, a in data.items()}
            if min(len(a) for a in done.values()) < R or T > min(a.shape[1] for a in done.values()):
                continue
            a = protocol_agreement(done, R, T, min(args.window, T), full)
            minutes = protocol_minutes(R, T, cfg["trial_duration"], cfg["physics_hz"],
                                       control_hz)
            ok = (a["fraction"] >= MIN_AGREEMENT and a["ci95"][0] >= MIN_WILSON_LOWER
                  and minutes <= MAX_MINUTES)
            if ok and (best is None or minutes < best[0]):
                best = (minutes, R, T)
            print(f"| {R} | {T} | {a['seeds']} | {a['agree']} | {a['fraction']:.2f} "
                  f"({a['ci95'][0]:.2f}-{a['ci95'][1]:.2f}) | {minutes:.1f} | {'yes' if ok else 'no'} |")
    L = cfg["trial_duration"]
    print()
    print(f"cheapest qualifying protocol at L = {L:g} s: " +
          (f"{best[1]} runs x {best[2]} trials ({best[0]:.1f} min)" if best else "none"))


if __name__ == "__main__":
    main()
