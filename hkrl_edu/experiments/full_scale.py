"""The committed full-scale Fig. 4 runs, shipped with the package: what the quickstart and
notebook 04 show of them, wherever hkrl_edu is installed.

The package data ``hkrl_edu/data/fig4_full_scale.json`` holds one entry per committed run (its
folder in the repository, protocol, physics rate, status ``finished`` / ``running`` / ``not
started``, trials done, the whole-claim test of :func:`~hkrl_edu.experiments.stats.fig4_claim`
once finished, the mean speed per 200-trial block, who is ahead and from which block); the
figures of the finished runs lie beside it. The repository's ``analysis/full_scale_summary.py``
writes them from its results/ (checkpoints stay there). Here they are only read, and every
sentence is filled from them:

* :func:`load`, :func:`figure_bytes` -- the data and a figure;
* :func:`run_lines` -- one run's state and result in plain sentences; :func:`report` -- all runs;
* :func:`first_trials_note` -- a short run's ordering set against the full-scale runs';
* :func:`copy_figures` -- the figures into a folder, as the quickstart does.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

__all__ = ["DATA_FILE", "load", "figure_bytes", "run_lines", "report", "first_trials_note",
           "copy_figures"]

#: The data file, in the package's ``data`` folder.
DATA_FILE = "fig4_full_scale.json"


def _data(name: str):
    return resources.files("hkrl_edu").joinpath("data", name)


def load() -> dict:
    """The shipped data: ``{"block": trials per block, "runs": [entry, ...]}``, newest run first."""
    return json.loads(_data(DATA_FILE).read_text(encoding="utf-8"))


def figure_bytes(name: str) -> bytes:
    """The PNG bytes of a shipped figure (an entry's ``"figure"``)."""
    return _data(name).read_bytes()


def _protocol(run: dict) -> str:
    p = run["protocol"]
    hz = (f"{run['physics_hz']} Hz physics" if run["physics_hz"] is not None
          else "a physics rate not yet chosen")
    return (f"{p['runs']} runs x {p['trials']} trials of {p['trial_duration']:g} s per "
            f"controller at {hz}")


def _lead(ahead: dict | None) -> str:
    if ahead is None:
        return "No block of trials is complete yet."
    if ahead["from_trial"] is None:
        return f"The two are level over trials {ahead['through_trial'] - ahead['block'] + 1}-" \
               f"{ahead['through_trial']}."
    since = "" if ahead["from_trial"] == 1 else f" from trial {ahead['from_trial']}"
    return (f"{ahead['controller']} is ahead in every {ahead['block']}-trial block{since} "
            f"through trial {ahead['through_trial']}.")


def _result(run: dict) -> str:
    r = run["result"]
    a, b = r["A"], r["B"]
    when = "fixed before its data" if run["plan_before_data"] else "applied after its data"
    return (f"The whole-claim test ({when}; docs/results.md, \"Fig. 4, the whole claim\") reads: "
            f"{r['reading']}. Over trials {b['trials']} hk walks at {b['mean']['hk']:.3f} and rl "
            f"at {b['mean']['rl']:.3f} m/s: one-sided Mann-Whitney p = {b['p']:.3g} (Holm "
            f"{b['p_holm']:.3g}, {'' if b['significant'] else 'not '}significant at alpha = "
            f"{r['alpha']:g}), ratio of means hk / rl {b['ratio']:.2f} (bootstrap 95 % "
            f"{b['ratio_ci95'][0]:.2f}-{b['ratio_ci95'][1]:.2f}), {b['hk_above_best_rl']} of "
            f"{r['n_hk']} hk runs above the best rl run. Over all trials ({a['trials']}) p = "
            f"{a['p']:.3g} (Holm {a['p_holm']:.3g}, "
            f"{'' if a['significant'] else 'not '}significant).")


def run_lines(run: dict) -> list[str]:
    """One run of the data as sentences: what it is and its state, its result, who is ahead."""
    head = f"{run['label'][0].upper()}{run['label'][1:]} ({run['folder']}): {_protocol(run)}"
    if run["status"] == "not started":
        return [f"{head}; not started yet."]
    if run["status"] == "running":
        return [f"{head}; still running: every run has {run['trials_done']} of its "
                f"{run['protocol']['trials']} trials at the last committed checkpoint. The plan "
                "judges it once it has finished; so far, not judged:", _lead(run["ahead"])]
    return [f"{head}; finished.", _result(run), _lead(run["ahead"])]


def report(data: dict | None = None) -> list[str]:
    """:func:`run_lines` of every run, one paragraph (a string) each."""
    data = load() if data is None else data
    return [" ".join(run_lines(run)) for run in data["runs"]]


def _leader(summary: dict) -> str:
    """Who is ahead over the last window of a run's summary (``run_hexapod``'s)."""
    last = {c: list(summary[c]["windows"].values())[-1]["mean"] for c in ("rl", "hk")}
    return "hk" if last["hk"] > last["rl"] else "rl"


def first_trials_note(summary: dict, trials: int, data: dict | None = None) -> str:
    """A short run (``trials`` per run, its ``summary``) set against the full-scale runs: who is
    ahead at its end, who was ahead in the full-scale runs' first block, and which full-scale runs
    end otherwise, from which trial."""
    data = load() if data is None else data
    here = _leader(summary)
    block = data["block"]
    runs = [r for r in data["runs"] if r["block_means"]]
    first = [("hk" if r["block_means"]["hk"][0] > r["block_means"]["rl"][0] else "rl")
             for r in runs]
    text = [f"This run shows a hexapod's first {trials} trials only; at its end {here} is ahead."]
    if runs:
        text.append(f"Over trials 1-{block}, {here} was ahead in {first.count(here)} of the "
                    f"{len(runs)} full-scale runs with data.")
    for r in runs:
        a = r["ahead"]
        if a is None or a["controller"] == here:
            continue
        state = "ends" if r["status"] == "finished" else "is, so far,"
        beyond = f": beyond the {trials} trials here" if (a["from_trial"] or 0) > trials else ""
        text.append(f"{r['label'][0].upper()}{r['label'][1:]} {state} with {a['controller']} "
                    f"ahead, from trial {a['from_trial']} on{beyond}.")
    return " ".join(text)


def copy_figures(out, data: dict | None = None) -> list[str]:
    """Write the shipped figures into the folder ``out`` as ``full_scale_<name>``; one line per
    run: the file written, or why there is none."""
    data = load() if data is None else data
    out = Path(out)
    lines = []
    for run in data["runs"]:
        if run["figure"]:
            path = out / f"full_scale_{run['figure']}"
            path.write_bytes(figure_bytes(run["figure"]))
            lines.append(f"{path}: {run['label']} ({run['folder']})")
        else:
            lines.append(f"{run['label']} ({run['folder']}): no figure yet, it is "
                         f"{run['status']}")
    return lines
