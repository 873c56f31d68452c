"""The GIFs of a finished Fig. 4 run: the best, median and worst run of each controller.

    python analysis/render_fig4_gifs.py results/fig4 --prefix docs/figures/fig4

Runs are ranked by their mean speed over the last 200 trials (the summary's last window in
``hexapod.json``; the median of an even number is the lower middle run). Each GIF shows the run's
checkpoint at its last trial under the policy of training (``hkrl-edu video hexapod
--checkpoint ...``, whose title names the policy) and is written as
``PREFIX_<controller>_<rank>_run<R>.gif``. Prints each file with the run's window mean.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from fig4_reports import showcase_runs

from hkrl_edu.experiments.reports import run_checkpoint
from hkrl_edu.experiments.video import hexapod_video

SHOWN = {"hk": ("best", "median", "worst"), "rl": ("best", "median", "worst")}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="results folder of a finished hexapod run")
    ap.add_argument("--prefix", type=Path, required=True, help="GIF path prefix")
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per GIF")
    args = ap.parse_args(argv)
    summary = json.loads((args.out / "hexapod.json").read_text())["summary"]
    for c, ranks in SHOWN.items():
        window = list(summary[c]["windows"])[-1]
        per_run = summary[c]["windows"][window]["per_run"]
        picked = showcase_runs(per_run)
        for rank in ranks:
            run = picked[rank]
            path = Path(f"{args.prefix}_{c}_{rank}_run{run}.gif")
            hexapod_video(run_checkpoint(args.out, c, run), path, run=run, seconds=args.seconds)
            print(f"{path}: {c} run {run}, {per_run[run]:.4f} m/s over trials {window} "
                  f"({path.stat().st_size / 1e6:.2f} MB)")


if __name__ == "__main__":
    main()
