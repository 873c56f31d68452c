"""Table of a parameter sweep of hexapod runs: mean speed per window, mean +- 95 % CI over runs.

    python benchmarks/report_sweep.py results/variants/hexapod/3runs_200hz results/sweeps/hexapod_epsC_200hz/hk_epsC_* \
        --trials 300 --window 100

Each folder is a ``hkrl-edu hexapod`` results folder (finished or not: rows up to each job's last
checkpoint, as in ``report_partial.py``). Every (folder, controller) pair is one row, labelled with
the configuration fields in which the folder differs from the first one; only the first
``--trials`` trials of each run are used, so that runs of different lengths compare on the same
trials. The last column is the occupancy entropy of the visited (theta, omega) cells (bits, mean
over axes and runs; from the checkpoints, so it covers each run's whole length, which need not be
``--trials``). Intervals are Student-t 95 % intervals over the runs, followed by each run's mean.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from report_partial import interval_cell, read_parts  # noqa: E402

from hkrl_edu.experiments import HexapodConfig, occupancy_entropy  # noqa: E402

#: fields added to the configuration after a run started are at their defaults in that run
DEFAULTS = {f.name: f.default for f in dataclasses.fields(HexapodConfig)}


def _config(folder: Path) -> dict:
    return {**DEFAULTS, **json.loads((folder / "hexapod.config.json").read_text())}


def _label(cfg: dict, ref: dict, controller: str) -> str:
    if controller == "rl":
        return "rl"
    keys = ("eps_C", "eps_D", "model_input", "hk_timing", "hk_sensor_noise", "hk_mode", "c_init")
    diff = [f"{k} = {cfg.get(k)}" for k in keys if k in cfg]
    return "hk, " + ", ".join(diff[:1] + [d for d, k in zip(diff[1:], keys[1:])
                                          if cfg.get(k) != ref.get(k)])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path, help="results folders (other paths are skipped)")
    ap.add_argument("--trials", type=int, default=300, help="first trials of each run to use")
    ap.add_argument("--window", type=int, default=100, help="trials per column")
    args = ap.parse_args(argv)
    if args.trials < 1 or args.window < 1 or args.trials % args.window:
        ap.error(f"--trials ({args.trials}) must be a positive multiple of --window ({args.window})")
    args.folders = [f for f in args.folders if (f / "hexapod.config.json").is_file()]
    if not args.folders:
        ap.error("no hexapod results folder (with hexapod.config.json) among the paths given")
    ref = _config(args.folders[0])
    wins = [(a, a + args.window) for a in range(0, args.trials, args.window)]
    print("| learner | runs | " + " | ".join(f"trials {a + 1}-{b}" for a, b in wins)
          + " | entropy (bits) |")
    print("|---|---|" + "---|" * len(wins) + "---|")
    for folder in args.folders:
        cfg = _config(folder)
        data, counts, _ = read_parts(folder)
        for c, runs in data.items():
            full = [v for _, v in sorted(runs.items()) if len(v) >= args.trials]
            if not full:
                continue
            cells = []
            for a, b in wins:
                per_run = np.array([v[a:b].mean() for v in full])
                cells.append(interval_cell(per_run) if len(full) > 1 else f"{per_run.mean():.4f}")
            ents = [occupancy_entropy(v).mean() for v in counts[c].values() if v is not None]
            ent = f"{np.mean(ents):.2f}" if ents else ""
            print(f"| {_label(cfg, ref, c)} ({folder.name}) | {len(full)} | " + " | ".join(cells)
                  + f" | {ent} |")


if __name__ == "__main__":
    main()
