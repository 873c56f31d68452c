"""The committed full-scale Fig. 4 runs as package data: what the quickstart and notebook 04 show.

    python analysis/full_scale_summary.py            # rewrite hkrl_edu/data/ from results/
    python analysis/full_scale_summary.py --check    # exit 1 if hkrl_edu/data/ is out of date

Reads each folder of :data:`RUNS` and writes ``hkrl_edu/data/fig4_full_scale.json`` (one entry
per run: folder, protocol, physics rate, status, trials done, the whole-claim test of
``stats.fig4_claim`` once finished, the mean speed per 200-trial block, who is ahead and from
which block) and copies each run's figure beside it. A run is

* ``finished`` when its ``hexapod.csv`` exists (the numbers are the CSV's);
* ``running`` when it has checkpoints only: the trials every run has reached at the last
  committed checkpoint (the numbers a ``--resume`` keeps), with no test (the plan judges a
  finished run only);
* ``not started`` when its folder does not exist yet (the protocol is the one planned).

The file's ``classroom`` entry is the classroom study's verdict on the classroom preset
(``HexapodConfig.SCALES["classroom"]``): how many of the collection's seeds run with that protocol
order the two learners as the decisive run :data:`CLASSROOM_FULL` ends (``stats.protocol_agreement``
over the last ``stats.CLASSROOM_WINDOW`` trials), so the quickstart can set a class's run against it.

The package (:mod:`hkrl_edu.experiments.full_scale`) reads the file and fills generic sentences
from it; this script is where the runs are named. ``tests/analysis/test_full_scale_summary.py``
checks that the shipped file is what this script makes of the committed results. Rerun it after
committing new checkpoints of a running folder.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import numpy as np

from hkrl_edu.experiments import HexapodConfig, load_csv
from hkrl_edu.experiments.reports import read_parts, run_arrays
from hkrl_edu.experiments.stats import (
    CLASSROOM_WINDOW,
    fig4_claim,
    lead_from_block,
    protocol_agreement,
)

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "hkrl_edu" / "data"
NAME = "fig4_full_scale.json"
BLOCK = 200  # trials per block: the figure's and the plans' blocks

#: The committed full-scale runs, newest first: the folder, how the quickstart names it, whether
#: the whole-claim plan was fixed before its data, the protocol planned (for a folder that does not
#: exist yet), the figure's source and its name in the package.
RUNS = (
    {"folder": "results/fig4", "label": "the second decisive run, at the converged physics step",
     "plan_before_data": True,
     "planned": {"runs": 10, "trials": 4000, "trial_duration": 20.0, "seed": 0},
     "figure_source": "results/fig4/hexapod.png", "figure": "fig4_whole_claim.png"},
    {"folder": "results/variants/hexapod/10runs_100hz", "label": "the first decisive run",
     "plan_before_data": False, "planned": None,
     "figure_source": "results/variants/hexapod/10runs_100hz/hexapod.png",
     "figure": "fig4_10runs_100hz.png"},
    {"folder": "results/variants/hexapod/3runs_200hz",
     "label": "the 3-run full-scale set",
     "plan_before_data": False, "planned": None,
     "figure_source": "docs/figures/fig4_3runs_200hz.png", "figure": "fig4_3runs_200hz.png"},
)


#: The classroom study: its collection of many short runs at seed 1, and the decisive run whose
#: ordering at the end (trials 3801-4000) a classroom run is to show.
CLASSROOM_COLLECTION = "results/sweeps/classroom_L10_400hz"
CLASSROOM_FULL = "results/fig4"


def _g(x: float, digits: int = 6) -> float:
    """``x`` to ``digits`` significant digits: the file does not depend on the last bits of a
    machine's sums."""
    return float(f"{float(x):.{digits}g}")


def ahead(data: dict, block: int = BLOCK) -> dict | None:
    """Who is ahead in the last complete block of ``block`` trials (by the mean over runs), and
    the first trial of the block from which it stays ahead in every later one. None before the
    first complete block."""
    T = min(data["rl"].shape[1], data["hk"].shape[1]) // block * block
    if T == 0:
        return None
    rl, hk = data["rl"][:, :T], data["hk"][:, :T]
    leader = "hk" if hk[:, T - block:].mean() > rl[:, T - block:].mean() else "rl"
    first = lead_from_block(hk, rl, block) if leader == "hk" else lead_from_block(rl, hk, block)
    return {"controller": leader, "from_trial": first, "block": block, "through_trial": T}


def block_means(data: dict, block: int = BLOCK) -> dict:
    """controller -> the mean speed over runs of each complete block of ``block`` trials."""
    return {c: [_g(a[:, lo:lo + block].mean()) for lo in range(0, a.shape[1] - block + 1, block)]
            for c, a in data.items()}


def claim(data: dict) -> dict:
    """What the quickstart shows of :func:`~hkrl_edu.experiments.stats.fig4_claim`."""
    res = fig4_claim(data)
    out = {"reading": res["reading"], "alpha": res["alpha"], "n_hk": res["n_hk"],
           "n_rl": res["n_rl"], "lead_from_trial": res["lead_from_trial"]}
    for name in ("A", "B"):
        w = res["windows"][name]
        r = w["ratio_of_means"]
        out[name] = {"trials": w["trials"], "U": w["mann_whitney"]["U"],
                     "p": _g(w["mann_whitney"]["p"], 4), "p_holm": _g(res["holm"][name]["p_adj"], 4),
                     "significant": res["holm"][name]["reject"],
                     "mean": {c: _g(w["mean"][c]) for c in ("rl", "hk")},
                     "ratio": _g(r["ratio"], 4), "ratio_ci95": [_g(v, 4) for v in r["ci95"]],
                     "hk_above_best_rl": w["hk_above_best_rl"]}
    return out


def _complete(data: dict) -> dict:
    """Each controller's runs cut to the trials every run of both has (no NaN)."""
    T = min(int(np.isfinite(a).all(axis=0).cumprod().sum()) for a in data.values())
    return {c: a[:, :T] for c, a in data.items()}


def summarise(root: Path, spec: dict) -> dict:
    """One entry of the data file: the folder ``spec["folder"]`` under ``root``."""
    folder = Path(root) / spec["folder"]
    entry = {"folder": spec["folder"], "label": spec["label"],
             "plan_before_data": spec["plan_before_data"], "figure": None}
    if not (folder / "hexapod.config.json").exists():
        return {**entry, "status": "not started", "protocol": spec["planned"], "physics_hz": None,
                "trials_done": 0, "result": None, "block_means": None, "ahead": None}
    cfg = json.loads((folder / "hexapod.config.json").read_text())
    entry["protocol"] = {k: cfg[k] for k in ("runs", "trials", "trial_duration", "seed")}
    entry["physics_hz"] = cfg["physics_hz"]
    if (folder / "hexapod.csv").exists():
        data = _complete(load_csv(folder / "hexapod.csv"))
        entry["status"] = "finished"
        entry["result"] = claim(data)
        if (Path(root) / spec["figure_source"]).exists():
            entry["figure"] = spec["figure"]
    else:
        data = _complete(run_arrays(read_parts(folder)[0]))
        entry["status"] = "running"
        entry["result"] = None
    entry["trials_done"] = int(min(a.shape[1] for a in data.values()))
    entry["block_means"] = block_means(data)
    entry["ahead"] = ahead(data)
    return entry


def classroom(root: Path, collection: str = CLASSROOM_COLLECTION,
              full: str = CLASSROOM_FULL) -> dict:
    """The classroom study's verdict on the classroom preset: of the collection's seeds run with
    the preset's protocol, how many order the learners as the finished run ``full`` does over its
    last 200 trials (its last block of :func:`ahead`; the plan's window B for 4000 trials)."""
    preset = HexapodConfig.at_scale("classroom")
    folder = Path(root) / collection
    cfg = json.loads((folder / "hexapod.config.json").read_text())
    for name in ("trial_duration", "physics_hz"):
        if cfg[name] != getattr(preset, name):
            raise ValueError(f"{collection} has {name} = {cfg[name]!r}, the classroom preset "
                             f"{getattr(preset, name)!r}: it cannot judge the preset")
    data = _complete(load_csv(folder / "hexapod.csv"))
    end = ahead(_complete(load_csv(Path(root) / full / "hexapod.csv")))
    leader, last = end["controller"], end["through_trial"]
    window = min(CLASSROOM_WINDOW, preset.trials)
    a = protocol_agreement(data, preset.runs, preset.trials, window, 1 if leader == "hk" else -1)
    return {"collection": collection, "collection_runs": int(min(len(v) for v in data.values())),
            "collection_seed": cfg["seed"],
            "protocol": {"runs": preset.runs, "trials": preset.trials,
                         "trial_duration": preset.trial_duration, "physics_hz": preset.physics_hz},
            "window": window,
            "full": {"folder": full, "trials": f"{last - BLOCK + 1}-{last}", "leader": leader},
            "seeds": a["seeds"], "agree": a["agree"], "ci95": [_g(v, 4) for v in a["ci95"]]}


def build(root: Path = ROOT) -> dict:
    """The data file's content, from the results under ``root``."""
    return {"about": "the committed full-scale Fig. 4 runs; written by "
                     "analysis/full_scale_summary.py from results/, do not edit",
            "block": BLOCK, "runs": [summarise(root, spec) for spec in RUNS],
            "classroom": classroom(root)}


def figures(root: Path, content: dict) -> dict:
    """The figures the data file names: package file name -> source path under ``root``."""
    sources = {spec["figure"]: spec["figure_source"] for spec in RUNS}
    return {run["figure"]: Path(root) / sources[run["figure"]] for run in content["runs"]
            if run["figure"]}


def text(content: dict) -> str:
    return json.dumps(content, indent=1, sort_keys=True) + "\n"


def write(root: Path = ROOT, data: Path = DATA) -> list[Path]:
    """Rewrite the data file and its figures in ``data``; remove figures it no longer names."""
    content = build(root)
    data.mkdir(parents=True, exist_ok=True)
    (data / NAME).write_text(text(content), encoding="utf-8")
    named = figures(root, content)
    for name, source in named.items():
        shutil.copyfile(source, data / name)
    for stale in data.glob("fig4_*.png"):
        if stale.name not in named:
            stale.unlink()
    return [data / NAME, *(data / n for n in named)]


def stale(root: Path = ROOT, data: Path = DATA) -> list[str]:
    """What in ``data`` differs from what :func:`write` would write there (empty if nothing)."""
    content = build(root)
    out = []
    path = data / NAME
    if not path.exists() or path.read_text(encoding="utf-8") != text(content):
        out.append(str(path))
    named = figures(root, content)
    for name, source in named.items():
        if not (data / name).exists() or (data / name).read_bytes() != source.read_bytes():
            out.append(str(data / name))
    out += [str(p) for p in data.glob("fig4_*.png") if p.name not in named]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true",
                    help="write nothing; exit 1 naming the files that are out of date")
    args = ap.parse_args(argv)
    if args.check:
        out = stale()
        for path in out:
            print(f"out of date: {path} (run python analysis/full_scale_summary.py)")
        return 1 if out else 0
    for path in write():
        print(f"wrote {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
