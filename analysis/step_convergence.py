"""The learning check of the physics step: is 200 Hz converged against 400 Hz?

    python analysis/step_convergence.py [--update-doc docs/results.md]

Reads the per-trial speeds of ``results/sweeps/step_convergence_200hz`` and
``results/sweeps/step_convergence_400hz`` (their CSV parts: the runs were stopped once every run
had 300 trials), takes each run's mean speed over trials 201-300, and applies the rule fixed in
docs/results.md ("Fig. 4, the whole claim", section 1) with
:func:`hkrl_edu.experiments.stats.step_converged`, per controller: a two-sided Wilcoxon signed-rank
p > 0.2 on the pairs (the same seed gives the same run index at both steps) and a difference of the
means within 10 % of the 400 Hz mean. Prints a markdown block and the decision;
``--update-doc`` replaces the block between the ``step-convergence: begin`` / ``end`` markers.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
from _docblock import block_main

from hkrl_edu.experiments.stats import step_converged

ROOT = Path(__file__).resolve().parent.parent
FOLDERS = {hz: ROOT / "results" / "sweeps" / f"step_convergence_{hz}hz" for hz in (200, 400)}
WINDOW = (201, 300)


def per_trial(folder: Path) -> dict:
    """``{(controller, run): {trial: speed}}`` from every CSV part of ``folder``."""
    out: dict = {}
    for f in sorted((folder / "parts").glob("*.csv")):
        with open(f, newline="") as fh:
            for row in csv.DictReader(fh):
                try:
                    key = (row["controller"], int(row["run"]))
                    out.setdefault(key, {})[int(row["trial"])] = float(row["mean_speed"])
                except (KeyError, ValueError) as exc:
                    raise ValueError(f"{f}: a row that is not controller,run,trial,mean_speed: "
                                     f"{row!r}") from exc
    return out


def window_means(folder: Path, controller: str, runs: int = 10) -> np.ndarray | None:
    """Each run's mean over WINDOW, or None while some run has not reached its end."""
    data = per_trial(folder)
    lo, hi = WINDOW
    means = []
    for r in range(runs):
        trials = data.get((controller, r), {})
        if any(t not in trials for t in range(lo, hi + 1)):
            return None
        means.append(np.mean([trials[t] for t in range(lo, hi + 1)]))
    return np.array(means)


def report() -> tuple[list[str], str | None]:
    lines = ["| controller | 200 Hz mean (m/s) | 400 Hz mean (m/s) | difference / 400 Hz mean | "
             "pairs faster at 200 Hz | Wilcoxon p (two-sided) | converged |", "|---|---|---|---|---|---|---|"]
    verdicts = []
    for c in ("rl", "hk"):
        coarse, fine = window_means(FOLDERS[200], c), window_means(FOLDERS[400], c)
        if coarse is None or fine is None:
            lines.append(f"| {c} | " + ("pending" if coarse is None else f"{coarse.mean():.4f}")
                         + " | " + ("pending" if fine is None else f"{fine.mean():.4f}")
                         + " | - | - | - | not yet |")
            verdicts.append(None)
            continue
        r = step_converged(coarse, fine)
        lines.append(f"| {c} | {r['mean_coarse']:.4f} | {r['mean_fine']:.4f} | "
                     f"{100 * (r['mean_coarse'] - r['mean_fine']) / r['mean_fine']:+.1f} % | "
                     f"{r['faster_coarse']} of {r['n']} | {r['wilcoxon_p']:.3f} ({r['method']}) | "
                     f"{'yes' if r['converged'] else 'no'} |")
        verdicts.append(r["converged"])
    if None in verdicts:
        decision = None
        lines += ["", "The check is not complete: the decision waits for both steps' runs."]
    else:
        decision = "200 Hz" if all(verdicts) else "400 Hz"
        lines += ["", f"**Decision by the rule: {decision}** "
                  f"({'both controllers converged at 200 Hz' if all(verdicts) else 'not every controller converged at 200 Hz'})."]
    return lines, decision


def main(argv=None) -> int:
    return block_main(argv, __doc__.splitlines()[0], "step-convergence", lambda: report()[0])


if __name__ == "__main__":
    raise SystemExit(main())
