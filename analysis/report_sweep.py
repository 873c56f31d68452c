"""Table of a parameter sweep of hexapod runs: mean speed per window, mean +- 95 % CI over runs.

    python analysis/report_sweep.py results/variants/hexapod/3runs_200hz results/sweeps/hexapod_epsC_200hz/hk_epsC_* \
        --trials 300 --window 100

Each folder is a ``hkrl-edu hexapod`` results folder (finished or not: rows up to each job's last
checkpoint, as in ``report_partial.py``). Every (folder, controller) pair is one row, labelled with
the configuration fields in which the folder differs from the first one; only the first
``--trials`` trials of each run are used, so that runs of different lengths compare on the same
trials. The last column is the occupancy entropy of the visited (theta, omega) cells (bits, mean
over axes and runs; from the checkpoints, so it covers each run's whole length, which need not be
``--trials``). Intervals are Student-t 95 % intervals over the runs, followed by each run's mean
(:func:`fig4_reports.sweep_table`; this script parses its arguments and prints).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from fig4_reports import sweep_table


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path, help="results folders (other paths are skipped)")
    ap.add_argument("--trials", type=int, default=300, help="first trials of each run to use")
    ap.add_argument("--window", type=int, default=100, help="trials per column")
    args = ap.parse_args(argv)
    if args.trials < 1 or args.window < 1 or args.trials % args.window:
        ap.error(f"--trials ({args.trials}) must be a positive multiple of --window ({args.window})")
    folders = [f for f in args.folders if (f / "hexapod.config.json").is_file()]
    if not folders:
        ap.error("no hexapod results folder (with hexapod.config.json) among the paths given")
    print("\n".join(sweep_table(folders, args.trials, args.window)))


if __name__ == "__main__":
    main()
