"""Draw full-scale Fig. 4 runs side by side, on one y scale from 0 (each run, median and
interquartile range per 200-trial block), as far as each run has got::

    python analysis/render_fig4_comparison.py results/variants/hexapod/10runs_100hz results/fig4 \
        --out docs/figures/fig4_side_by_side.png

A finished run is read from its ``hexapod.csv``; a run still going from its checkpoints, up to
each job's last one (``reports.read_parts``, as the claim table and the package data count it),
padded with NaN up to the trials its configuration asks for.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hkrl_edu.experiments import load_csv
from hkrl_edu.experiments.reports import read_parts, run_arrays


def run_data(folder: Path) -> tuple[dict, int]:
    """({"rl": (runs, trials), "hk": ...} with NaN where not reached, physics rate in Hz) of the
    Fig. 4 results folder ``folder``."""
    cfg = json.loads((folder / "hexapod.config.json").read_text())
    runs, trials = cfg["runs"], cfg["trials"]
    if (folder / "hexapod.csv").exists():
        arrays = load_csv(folder / "hexapod.csv")
    elif list((folder / "parts").glob("*.ckpt")):
        arrays = run_arrays(read_parts(folder)[0])
    else:
        raise SystemExit(f"{folder}: neither hexapod.csv nor parts/*.ckpt")
    data = {}
    for c in ("rl", "hk"):
        data[c] = np.full((runs, trials), np.nan)
        a = arrays.get(c)
        if a is not None:
            T = min(a.shape[1], trials)
            data[c][:len(a), :T] = a[:, :T]
    return data, cfg.get("physics_hz")


def main(argv=None) -> int:
    from hkrl_edu import plotting

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", type=Path, nargs="+", help="Fig. 4 results folders, left to right")
    ap.add_argument("--out", type=Path, default=Path("docs/figures/fig4_side_by_side.png"))
    ap.add_argument("--every", type=int, default=200, help="trials per block (default 200)")
    args = ap.parse_args(argv)
    panels = [run_data(f) for f in args.folders]
    plotting.plot_hexapod_side_by_side(panels, args.out, every=args.every)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
