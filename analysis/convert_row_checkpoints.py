"""Convert the one-run-per-file checkpoints of the earliest hexapod runs to row checkpoints.

    python analysis/convert_row_checkpoints.py results/variants/hexapod/3runs_200hz [more folders]

Runs made before batch-invariant jobs wrote ``parts/<controller>_<run>.ckpt`` holding one run's
state (``trial``, ``u``, ``learner``, ``counts``, ``csv_offset``, ...).  The package reads only row
checkpoints, ``{"rows": {run: row}}`` (``hkrl_edu.experiments.checkpoints``), so this rewrites each
such file in place, under the same name, as a row checkpoint of its one run:

* the learner's state batch-first, one row, with the per-row random streams a fresh learner of that
  run starts with (the earliest learners had one generator per job, not kept per row; a learner
  restored from the old file by the earlier code started its streams fresh in the same way, so
  ``hkrl-edu video --checkpoint`` shows the same motion);
* ``trial`` and ``progress`` the finished trials, ``u`` the next command, ``counts`` the
  occupancy counts.

Files already in the row format are left as they are.  The CSV part beside each file is not
changed: its first ``trial`` lines of the run are the run's finished trials.
"""

from __future__ import annotations

import argparse
import json
import pickle
import sys
from pathlib import Path

import numpy as np

from hkrl_edu._streams import row_seed
from hkrl_edu.agents import CONTROLLERS
from hkrl_edu.experiments.checkpoints import stack_rows, write_row_checkpoint
from hkrl_edu.experiments.fig4 import HexapodConfig


def convert(path: Path, cfg: HexapodConfig) -> bool:
    """Rewrite one old-format checkpoint as a row checkpoint; False if it is one already."""
    ck = pickle.loads(path.read_bytes())
    if "rows" in ck:
        return False
    controller, run = path.stem.rsplit("_", 1)
    run = int(run)
    state = ck["learner"]
    if np.ndim(state["ac"]["V_prev"]) == 0:  # an unbatched learner state: one row of a batch
        state = stack_rows([state])
    fresh = cfg.learner(controller, 1, seeds=[row_seed(cfg.seed, run,
                                                        CONTROLLERS.index(controller))])
    state = dict(state, streams=fresh.get_state()["streams"])
    fresh.set_state(state)  # it loads: the shapes are the learner's
    trial = int(ck["trial"])
    row = {"progress": trial, "trial": trial, "u": np.asarray(ck["u"]).reshape(-1).copy(),
           "counts": np.asarray(ck["counts"]).copy(), "learner": fresh.get_state()}
    write_row_checkpoint(path, {run: {**row, "learner": _row0(row["learner"])}})
    return True


def _row0(tree):
    from hkrl_edu.experiments.checkpoints import slice_row

    return slice_row(tree, 0)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folders", type=Path, nargs="+", help="hexapod results folders")
    args = p.parse_args(argv)
    for folder in args.folders:
        cfg = HexapodConfig.from_dict(json.loads((folder / "hexapod.config.json").read_text()))
        for f in sorted((folder / "parts").glob("*.ckpt")):
            if convert(f, cfg):
                print("converted", f, file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
