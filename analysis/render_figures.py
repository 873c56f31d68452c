"""Redraw the committed results' figures from their CSVs, with the package's current plotting.

    python analysis/render_figures.py results/fig2 results/fig4 ...   # or no argument: every folder

A results folder holds ``<task>.csv`` (the per-trial results) and ``<task>.config.json`` (the run's
configuration); the figure ``<task>.png`` is drawn from them alone, so a change of the plotting code
redraws every committed figure without rerunning anything.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from types import SimpleNamespace

from hkrl_edu import plotting
from hkrl_edu.experiments import load_csv

ROOT = Path(__file__).resolve().parent.parent


def render(folder: Path) -> list[Path]:
    done = []
    for task, plot in (("pendulum", plotting.plot_pendulum), ("hexapod", plotting.plot_hexapod)):
        csv, cfg_path = folder / f"{task}.csv", folder / f"{task}.config.json"
        if not csv.exists():
            continue
        cfg = SimpleNamespace(**json.loads(cfg_path.read_text())) if cfg_path.exists() else None
        plot(load_csv(csv), folder / f"{task}.png", cfg=cfg)
        done.append(folder / f"{task}.png")
    return done


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="*", type=Path,
                    help="results folders (default: every folder under results/ with a CSV)")
    args = ap.parse_args(argv)
    folders = args.folders or sorted({p.parent for p in (ROOT / "results").rglob("*.csv")
                                      if p.stem in ("pendulum", "hexapod")})
    for folder in folders:
        for png in render(folder):
            print(png, file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
