"""The paper's Fig. 4 claims, run by run: the table of docs/results.md, written from the runs.

    python analysis/fig4_claims.py [--update-doc docs/results.md]

Each full-scale run of 10 x 4000 trials (``RUNS``: the 100 Hz run, and the run at the converged
step in ``results/fig4``) is judged by :func:`hkrl_edu.experiments.stats.fig4_claim`, the second
pre-registered plan (docs/results.md, "Fig. 4, the whole claim"). A run still going gets "running"
and how far it has got: the plan judges a run only once every run has all its trials.  The one
exception is the classroom window (trials 201-400, reported, not decisive): once every run has
passed trial 400 its numbers are final, the same as the finished run's, and they are shown.
``--update-doc`` replaces the block between the ``fig4-claims: begin`` / ``end`` markers.

How a claim is read (the paper's words: ahead "throughout", about 2-2.5 times as fast at the end,
its runs above the best RL run):

- the ordering at the end and the lead throughout: primary B and A, Holm-corrected;
- the ratio: consistent with 2-2.5 if its bootstrap interval reaches into [2, 2.5], otherwise it
  fails (below or above);
- above RL's best run: holds if every hk run is, in part if some are, fails if none is.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from _docblock import block_main

from hkrl_edu.experiments import load_csv
from hkrl_edu.experiments.reports import read_parts, run_arrays
from hkrl_edu.experiments.stats import fig4_claim

ROOT = Path(__file__).resolve().parent.parent
#: (column title, folder) of each full-scale run, left to right.
RUNS = (("100 Hz run (10 x 4000, 2026-12-16)", ROOT / "results" / "variants" / "hexapod" / "10runs_100hz"),
        ("converged-physics run (10 x 4000)", ROOT / "results" / "fig4"))
PAPER_RATIO = (2.0, 2.5)


def _rank(name: str, w: dict, r: dict) -> str:
    mw, adj = w["mann_whitney"], r["holm"][name]
    return (f"U = {mw['U']:.0f}, p = {mw['p']:.4f} (Holm {adj['p_adj']:.3f}): "
            f"**{'holds' if adj['reject'] else 'fails'}**")


def cells(r: dict) -> dict:
    """The table's cells of one finished run, from its :func:`fig4_claim` result ``r``."""
    A, B, room = (r["windows"][k] for k in ("A", "B", "classroom"))
    means_differ = B["welch"]["p"] < r["alpha"] and B["permutation"]["p"] < r["alpha"]
    end = (f"{_rank('B', B, r)} as a rank order; means {B['mean']['hk']:.3f} against "
           f"{B['mean']['rl']:.3f} m/s {'differ' if means_differ else 'do not differ'} "
           f"(Welch p = {B['welch']['p']:.2g}, permutation p = {B['permutation']['p']:.3f}); "
           f"medians {B['median']['hk']:.3f} against {B['median']['rl']:.3f}")
    lead = r["lead_from_trial"]
    lead_text = ("hk is not ahead in the last 200-trial block" if lead is None else
                 "hk ahead in every 200-trial block" if lead == 1 else
                 f"hk ahead from {lead} on, in every 200-trial block from there")
    throughout = (f"{_rank('A', A, r)}; {lead_text}; ratio over all trials "
                  f"{A['ratio_of_means']['ratio']:.2f}")
    ratio, (lo, hi) = B["ratio_of_means"]["ratio"], B["ratio_of_means"]["ci95"]
    if hi < PAPER_RATIO[0]:
        verdict = "**fails**, the interval lies below 2"
    elif lo > PAPER_RATIO[1]:
        verdict = "**fails**, the interval lies above 2.5"
    else:
        verdict = "**consistent**: the interval reaches 2-2.5"
    best = int(np.argmax(B["per_run"]["rl"]))
    k, n = B["hk_above_best_rl"], r["n_hk"]
    above = (f"{k} of {n}: **{'holds' if k == n else 'in part' if k else 'fails'}** (the best rl "
             f"run, run {best}, at {B['per_run']['rl'][best]:.3f} m/s)")
    return {"ordering at the end": end, "ahead throughout": throughout,
            "about 2-2.5 times as fast": f"{ratio:.2f} ({lo:.2f}-{hi:.2f}): {verdict}",
            "above RL's best run": above, "the classroom window": _classroom(room),
            "**reading** (second plan)": f"**{r['reading']}**"}


def _classroom(room: dict) -> str:
    """The classroom window's cell, from :func:`fig4_claim`'s ``windows["classroom"]``."""
    ahead = "hk" if room["mean"]["hk"] > room["mean"]["rl"] else "rl"
    lo, hi = room["ratio_of_means"]["ci95"]
    return (f"{ahead} ahead: U = {room['mann_whitney']['U']:.0f}, ratio "
            f"{room['ratio_of_means']['ratio']:.2f} ({lo:.2f}-{hi:.2f})")


TESTS = {"ordering at the end": "B: Mann-Whitney hk > rl, trials 3801-4000",
         "ahead throughout": "A: the same test on all 4000 trials",
         "about 2-2.5 times as fast": "ratio of means, 3801-4000, bootstrap 95 %",
         "above RL's best run": "hk runs above the best rl run, 3801-4000",
         "the classroom window": "trials 201-400",
         "**reading** (second plan)": "Holm over A and B"}


def _running(folder: Path) -> dict:
    """The cells of a run that has not finished: the trials every run has at the last checkpoint
    (:func:`~hkrl_edu.experiments.reports.read_parts`, the numbers a ``--resume`` keeps), and the
    classroom window's numbers once every run has passed trial 400."""
    cfg_path = folder / "hexapod.config.json"
    if not cfg_path.exists():
        return dict.fromkeys(TESTS, "not started")
    cfg = json.loads(cfg_path.read_text())
    data, _, done = read_parts(folder)
    least = min(done.values()) if len(done) == 2 * cfg["runs"] else 0
    col = dict.fromkeys(TESTS, f"running: every run has at least {least} of {cfg['trials']} trials")
    if least >= 400:
        first = {c: a[:, :400] for c, a in run_arrays(data).items()}
        col["the classroom window"] = (_classroom(fig4_claim(first)["windows"]["classroom"])
                                       + " (complete: every run is past trial 400)")
    return col


def table() -> list[str]:
    columns = []
    for _, folder in RUNS:
        if (folder / "hexapod.csv").exists():
            columns.append(cells(fig4_claim(load_csv(folder / "hexapod.csv"))))
        else:
            columns.append(_running(folder))
    lines = ["| claim (paper) | test | " + " | ".join(t for t, _ in RUNS) + " |",
             "|---|---|" + "---|" * len(RUNS)]
    for claim, test in TESTS.items():
        lines.append(f"| {claim} | {test} | " + " | ".join(col[claim] for col in columns) + " |")
    return lines


def main(argv=None) -> int:
    return block_main(argv, __doc__.splitlines()[0], "fig4-claims", table)


if __name__ == "__main__":
    raise SystemExit(main())
