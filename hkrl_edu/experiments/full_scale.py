"""The committed full-scale Fig. 4 runs, shipped with the package: what the quickstart and
notebook 04 show of them, wherever hkrl_edu is installed.

The package data ``hkrl_edu/data/fig4_full_scale.json`` holds one entry per committed run (its
folder in the repository, protocol, physics rate, status ``finished`` / ``running`` / ``not
started``, trials done, the whole-claim test of :func:`~hkrl_edu.experiments.stats.fig4_claim`
once finished, the mean speed per 200-trial block, who is ahead and from which block), and the
classroom study's verdict on the classroom preset (``"classroom"``: in how many of its seeds that
protocol orders the learners as the decisive run ends); the
figures of the finished runs lie beside it. The repository's ``analysis/full_scale_summary.py``
writes them from its results/ (checkpoints stay there). Here they are only read, and every
sentence is filled from them:

* :func:`load`, :func:`figure_bytes` -- the data and a figure;
* :func:`run_lines` -- one run's state and result in plain sentences; :func:`report` -- all runs;
* :func:`first_trials_note` -- a short run's ordering set against the classroom study's and the
  full-scale runs';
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


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def first_trials_note(speeds: dict, cfg, data: dict | None = None) -> str:
    """A short run set against the full-scale runs, in sentences.

    ``speeds = {"rl": (runs, trials), "hk": (runs, trials)}`` are its per-trial speeds (m/s) and
    ``cfg`` its :class:`~hkrl_edu.experiments.fig4.HexapodConfig`. It orders the learners by
    their means over its last ``window`` trials (the classroom study's, ``data["classroom"]``).
    If its protocol is the one the classroom study judged, the note says how often that protocol
    orders them as the decisive run ends; otherwise that no such measurement exists, and which
    full-scale runs end with the other learner ahead.
    """
    import numpy as np

    from hkrl_edu.experiments.stats import CLASSROOM_WINDOW

    data = load() if data is None else data
    room = data.get("classroom")
    T = min(np.shape(a)[1] for a in speeds.values())
    R = min(np.shape(a)[0] for a in speeds.values())
    w = min(room["window"] if room else CLASSROOM_WINDOW, T)
    mean = {c: float(np.mean(np.asarray(speeds[c], float)[:, T - w:T])) for c in ("rl", "hk")}
    here = "hk" if mean["hk"] > mean["rl"] else "rl"
    text = [f"This run ({_plural(R, 'run')} x {T} trials of {cfg.trial_duration:g} s per "
            f"controller, {cfg.physics_hz} Hz physics): over its last {w} trials hk walks at "
            f"{mean['hk']:.3f} and rl at {mean['rl']:.3f} m/s, so {here} is ahead."]
    p = room["protocol"] if room else None
    if p and (R, T, cfg.trial_duration, cfg.physics_hz) == (
            p["runs"], p["trials"], p["trial_duration"], p["physics_hz"]):
        full = room["full"]
        label = next((r["label"] for r in data["runs"] if r["folder"] == full["folder"]),
                     full["folder"])
        lo, hi = room["ci95"]
        text.append(f"The full-scale run it is judged against, {label} ({full['folder']}), "
                    f"ends with {full['leader']} ahead over trials {full['trials']}. The "
                    f"classroom study ran this protocol "
                    f"{room['seeds']} times ({room['collection']}, seed "
                    f"{room['collection_seed']}): {full['leader']} was ahead over the last {w} "
                    f"trials in {room['agree']} of {room['seeds']} (Wilson 95 % "
                    f"{lo:.2f}-{hi:.2f}).")
        if here != full["leader"]:
            text.append(f"This run is one of the few that order them otherwise ("
                        f"{room['seeds'] - room['agree']} of {room['seeds']} in the study): run "
                        "it again with another --seed.")
        return " ".join(text)
    text.append("The classroom study did not measure this protocol, so how often it orders the "
                "learners as the full-scale runs end is not known.")
    for r in (r for r in data["runs"] if r["block_means"]):
        a = r["ahead"]
        if a is None or a["controller"] == here:
            continue
        state = "ends" if r["status"] == "finished" else "is, so far,"
        beyond = f": beyond the {T} trials here" if (a["from_trial"] or 0) > T else ""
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
