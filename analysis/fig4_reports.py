"""The Fig. 4 reports of the analysis scripts: the pre-registered result as docs/results.md
prints it, the runs a figure of learned motions shows, and the tables of parameter sweeps.

A library of the scripts beside it (``report_fig4.py``, ``report_sweep.py``,
``render_fig4_gifs.py``, ``describe_motions.py``), on the package's reading of a results folder
(:mod:`hkrl_edu.experiments.reports`).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from hkrl_edu.experiments.fig4 import HexapodConfig
from hkrl_edu.experiments.reports import interval_cell, read_parts
from hkrl_edu.experiments.stats import occupancy_entropy

__all__ = ["PLAN_WINDOWS", "fig4_result_lines", "showcase_runs", "SWEEP_KEYS", "folder_config",
           "sweep_label", "sweep_table"]


# ------------------------------------------------------------------------------------------------
# The pre-registered Fig. 4 result (docs/results.md, "Fig. 4 decided: analysis plan")

#: The plan's windows: the primary test's, then the secondary's.
PLAN_WINDOWS = (("primary", "3801-4000"), ("secondary", "1801-2000"))


def fig4_result_lines(summary: dict, plan_windows=PLAN_WINDOWS) -> list[str]:
    """The analysis plan's result, in its own order, from a run's summary (``hexapod.json``).

    For each window of the plan: the one-sided Mann-Whitney U of hk > rl with its p-value, n and
    method, whether it is significant at the plan's alpha, the ratio of means (hk / rl) with its
    bootstrap interval, how many hk runs exceed the best rl run, and both controllers' mean,
    Student-t interval and run means. Ends with the plan's reading of the primary test. Raises
    ``ValueError`` naming the window if the summary lacks it (a run that has not finished).
    """
    tests = summary.get("hk", {}).get("test", {})
    lines = []
    for role, w in plan_windows:
        if w not in tests:
            raise ValueError(f"summary has no test over trials {w} (it has {sorted(tests)}): "
                             "the run has not reached the plan's windows")
        t, mw, r = tests[w], tests[w]["mann_whitney"], tests[w]["ratio_of_means"]
        verdict = "significant" if t["significant"] else "not significant"
        lines += [f"**{role.capitalize()}, trials {w}:** U = {mw['U']:g}, one-sided p = "
                  f"{mw['p']:.3g} ({mw['method']}, n = {mw['n_hk']} + {mw['n_rl']}): {verdict} "
                  f"at alpha = {t['alpha']:g}. Ratio of means hk / rl = {r['ratio']:.2f} "
                  f"(bootstrap 95 % interval {r['ci95'][0]:.2f}-{r['ci95'][1]:.2f}). hk runs "
                  f"above the best rl run: {t['hk_above_best_rl']} of {t['n_hk']}.", ""]
        for c in ("rl", "hk"):
            lines += [f"- {c}: {interval_cell(summary[c]['windows'][w]['per_run'])} m/s"]
        lines += [""]
    primary = tests[plan_windows[0][1]]
    lines.append("**Reading (fixed by the plan):** the paper's claim is "
                 + ("*reproduced*" if primary["significant"] else "*not reproduced*")
                 + f": the primary test is {'' if primary['significant'] else 'not '}"
                 f"significant.")
    return lines


def showcase_runs(per_run) -> dict:
    """The runs a figure of learned motions shows: ``{"best", "median", "worst"}`` -> run index.

    ``per_run`` holds each run's mean speed (over the last window). With an even number of runs
    the median is the lower of the two middle runs (rank ``(n - 1) // 2`` from the slowest), so it
    is always a run that exists.
    """
    order = np.argsort(np.asarray(per_run, dtype=float), kind="stable")
    if len(order) == 0:
        raise ValueError("per_run is empty: no run to show")
    return {"best": int(order[-1]), "median": int(order[(len(order) - 1) // 2]),
            "worst": int(order[0])}


# ------------------------------------------------------------------------------------------------
# Sweeps

#: the configuration fields that label a sweep's rows, in this order
SWEEP_KEYS = ("eps_C", "eps_D", "model_input", "hk_timing", "hk_sensor_noise", "hk_mode", "c_init")


def folder_config(folder) -> dict:
    """The configuration of a results folder (``hexapod.config.json``); fields added to
    :class:`HexapodConfig` after the run started are at their defaults in it."""
    defaults = {f.name: f.default for f in dataclasses.fields(HexapodConfig)}
    return {**defaults, **json.loads((Path(folder) / "hexapod.config.json").read_text())}


def sweep_label(cfg: dict, ref: dict, controller: str) -> str:
    """``rl``, or ``hk, eps_C = ..`` with the :data:`SWEEP_KEYS` in which ``cfg`` differs from
    ``ref``."""
    if controller == "rl":
        return "rl"
    diff = [f"{k} = {cfg.get(k)}" for k in SWEEP_KEYS if k in cfg]
    return "hk, " + ", ".join(diff[:1] + [d for d, k in zip(diff[1:], SWEEP_KEYS[1:])
                                          if cfg.get(k) != ref.get(k)])


def sweep_table(folders, trials: int = 300, window: int = 100) -> list[str]:
    """Markdown table of a sweep: one row per (folder, controller) with ``trials`` done.

    Columns: the runs counted (those with at least ``trials`` trials), the mean speed per window
    of the first ``trials`` trials (:func:`interval_cell` over the runs, the mean for one run),
    and the occupancy entropy (bits, mean over axes and runs, over each run's whole length).
    The labels come from :func:`sweep_label` against the first folder.
    """
    if trials < 1 or window < 1 or trials % window:
        raise ValueError(f"trials ({trials}) must be a positive multiple of window ({window})")
    folders = [Path(f) for f in folders]
    ref = folder_config(folders[0])
    wins = [(a, a + window) for a in range(0, trials, window)]
    lines = ["| learner | runs | " + " | ".join(f"trials {a + 1}-{b}" for a, b in wins)
             + " | entropy (bits) |",
             "|---|---|" + "---|" * len(wins) + "---|"]
    for folder in folders:
        cfg = folder_config(folder)
        data, counts, _ = read_parts(folder)
        for c, runs in data.items():
            full = [v for _, v in sorted(runs.items()) if len(v) >= trials]
            if not full:
                continue
            cells = []
            for a, b in wins:
                per_run = np.array([v[a:b].mean() for v in full])
                cells.append(interval_cell(per_run) if len(full) > 1 else f"{per_run.mean():.4f}")
            ents = [occupancy_entropy(v).mean() for v in counts[c].values() if v is not None]
            ent = f"{np.mean(ents):.2f}" if ents else ""
            lines.append(f"| {sweep_label(cfg, ref, c)} ({folder.name}) | {len(full)} | "
                         + " | ".join(cells) + f" | {ent} |")
    return lines
