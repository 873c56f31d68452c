"""Reports on Fig. 4 results folders, finished or still running, and the anatomy of learned gaits.

The library behind ``benchmarks/report_partial.py``, ``analysis/report_sweep.py`` and
``analysis/probe_anatomy.py`` (those scripts parse their arguments and print):

* :func:`read_parts` -- every run's trial values up to its job's last checkpoint (the numbers a
  ``--resume`` keeps), its occupancy counts and its trials done, read through
  :func:`~hkrl_edu.experiments.checkpoint_rows`;
* :func:`interval_cell`, :func:`window_table`, :func:`partial_report` -- mean speed over trial
  windows, Student-t 95 % intervals over the runs followed by each run's mean;
* :func:`fig4_result_lines` -- the pre-registered Fig. 4 result of a finished run, in the plan's
  order (``benchmarks/report_fig4.py``), :func:`decided_report` -- what the committed decisive run
  says now, finished or not (notebook 04, the quickstart), and :func:`showcase_runs`, :func:`run_checkpoint` -- which
  runs its GIFs show and where their learned state is (``analysis/render_fig4_gifs.py``);
* :func:`sweep_table` -- one row per (folder, controller) of a parameter sweep;
* :func:`gait_metrics`, :func:`controller_stats`, :func:`anatomy`, :func:`tripod_anatomy` -- what
  the probe does to the commands and the gait it makes (the columns :data:`ANATOMY_COLUMNS`).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from hkrl_edu.agents import CONTROLLERS
from hkrl_edu.experiments import checkpoint_rows
from hkrl_edu.experiments.fig4 import HexapodConfig, trial_seed
from hkrl_edu.experiments.stats import occupancy_entropy, t_interval
from hkrl_edu.experiments.trial import run_trial

__all__ = ["decided_report", "fig4_result_lines", "showcase_runs", "run_checkpoint", "read_parts", "run_arrays", "interval_cell", "window_table", "occupancy_lines",
           "partial_report", "folder_config", "sweep_label", "sweep_table", "ANATOMY_COLUMNS",
           "EVAL_RUN", "load_learner", "gait_metrics", "controller_stats", "anatomy",
           "tripod_anatomy"]


# ------------------------------------------------------------------------------------------------
# Reading a results folder


def read_parts(out) -> tuple[dict, dict, dict]:
    """What the checkpoints of the results folder ``out`` hold, run by run.

    Returns
    -------
    data : dict controller -> {run: ndarray (trials done,)}
        Each run's mean speed per trial, up to its job's last checkpoint (rows the CSV part has
        past it are not counted: a ``--resume`` redoes them). A run saved by several files (it
        was resumed with another batch_size) is read from the most advanced one, as ``--resume``
        takes it.
    counts : dict controller -> {run: ndarray (12, cells) or None}
        The occupancy counts of the visited (theta, omega) cells per axis.
    done : dict "controller_run" -> int
        Trials done per run.
    """
    data, counts, done = {}, {}, {}
    for (controller, run), (_, row) in _latest_rows(out).items():
        data.setdefault(controller, {})[run] = np.array(row["values"])
        counts.setdefault(controller, {})[run] = row.get("counts")
        done[f"{controller}_{run}"] = len(row["values"])
    return data, counts, done


def _latest_rows(out) -> dict:
    """``(controller, run) -> (checkpoint path, row)`` over ``out/parts/*.ckpt``: a run saved by
    several files (resumed with another batch_size) from the most advanced one, as ``--resume``
    takes it."""
    best = {}
    for ck_path in sorted((Path(out) / "parts").glob("*.ckpt")):
        controller = ck_path.stem.split("_", 1)[0]
        for run, row in checkpoint_rows(ck_path).items():
            key = (controller, int(run))
            if key not in best or len(row["values"]) > len(best[key][1]["values"]):
                best[key] = (ck_path, row)
    return best


def run_arrays(data: dict) -> dict:
    """controller -> ndarray (runs, T) of :func:`read_parts`'s ``data``, NaN past a run's end."""
    T = max((len(v) for runs in data.values() for v in runs.values()), default=0)
    arrays = {}
    for c in CONTROLLERS:
        if c not in data:
            continue
        arr = np.full((len(data[c]), T), np.nan)
        for i, r in enumerate(sorted(data[c])):
            arr[i, :len(data[c][r])] = data[c][r]
        arrays[c] = arr
    return arrays


# ------------------------------------------------------------------------------------------------
# Tables


def interval_cell(per_run) -> str:
    """``"mean +- half-width (run 0 / run 1 / ...)"`` over two or more runs' means.

    The half-width is the Student-t 95 % interval of the mean over the runs
    (:func:`~hkrl_edu.experiments.stats.t_interval`), ``(n/a)`` where it is not defined.
    """
    half = t_interval(per_run)
    return (f"{np.mean(per_run):.4f} " + (f"+- {half:.4f}" if half is not None else "(n/a)") + " ("
            + " / ".join(f"{v:.4f}" for v in per_run) + ")")


def window_table(arrays: dict, window: int) -> list[str]:
    """Markdown table: mean speed per window of ``window`` trials, one column per controller.

    ``arrays`` as :func:`run_arrays` returns. Each window's cell is over the runs that have
    completed it: :func:`interval_cell` for two or more, the value with "(1 run)" for one.
    """
    T = max((a.shape[1] for a in arrays.values()), default=0)
    rows = {}
    for c, arr in arrays.items():
        for a in range(0, T - window + 1, window):
            per_run = np.array([row[a:a + window].mean() for row in arr
                                if not np.isnan(row[a + window - 1])])
            if len(per_run) == 0:
                cell = ""
            elif len(per_run) == 1:
                cell = f"{per_run[0]:.4f} (1 run)"
            else:
                cell = interval_cell(per_run)
            rows.setdefault(a, {})[c] = cell
    names = list(arrays)
    lines = ["| trials | " + " | ".join(f"{c}: mean speed (m/s) +- 95% CI (each run)"
                                       for c in names) + " |",
             "|---|" + "---|" * len(names)]
    for a, cells in rows.items():
        lines.append(f"| {a + 1}-{a + window} | " + " | ".join(cells.get(c, "") for c in names)
                     + " |")
    return lines


def occupancy_lines(counts: dict) -> list[str]:
    """One line per controller: each run's occupancy entropy (bits, mean over the 12 axes)."""
    lines = ["occupancy entropy (bits, 225 cells per axis; max 7.81), mean over axes, per run:"]
    for c, runs in counts.items():
        ents = [float(occupancy_entropy(v).mean()) for _, v in sorted(runs.items())
                if v is not None]
        lines.append(f"  {c}: " + ", ".join(f"{e:.2f}" for e in ents))
    return lines


def partial_report(out, window: int = 200) -> list[str]:
    """The report of a run in progress: trials done, :func:`window_table`, occupancy entropy."""
    data, counts, done = read_parts(out)
    return (["trials done (to the last checkpoint): "
             + ", ".join(f"{k} {v}" for k, v in done.items()), ""]
            + window_table(run_arrays(data), window) + [""] + occupancy_lines(counts))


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


# ------------------------------------------------------------------------------------------------
# The anatomy of a learned gait

#: The columns of :func:`anatomy` (and :func:`controller_stats` for hk); see probe_anatomy.py.
ANATOMY_COLUMNS = ("speed", "sigma", "rms_A", "rms_probe", "sat_n", "sat_u", "rms_du", "f_swing",
                   "lift_up", "amp_swing", "coherence", "tripod", "C_diag", "C_off", "rho_CD")

#: A run index no experiment uses: evaluation reset states differ from training's.
EVAL_RUN = 10_000


def load_learner(ckpt):
    """The learner of the first run in the Fig. 4 checkpoint ``OUT/parts/<job>.ckpt``.

    Returns ``(cfg, controller, learner, trials learned)``; the configuration is the folder's
    ``hexapod.config.json``.
    """
    ckpt = Path(ckpt)
    cfg = HexapodConfig.from_dict(json.loads((ckpt.parent.parent / "hexapod.config.json").read_text()))
    controller = ckpt.stem.split("_", 1)[0]
    _, row = next(iter(checkpoint_rows(ckpt).items()))
    learner = cfg.learner(controller)
    learner.set_state(row["learner"])
    return cfg, controller, learner, row["trial"]


def _corr(a, b) -> float:
    a, b = a - a.mean(), b - b.mean()
    den = np.sqrt((a * a).sum() * (b * b).sum())
    return float((a * b).sum() / den) if den > 0 else 0.0


def gait_metrics(A, P, S, U, TH, OM, speed, hz) -> dict:
    """The anatomy of one trial from its per-step records.

    Parameters
    ----------
    A, P, U : ndarray (steps, 12)
        Actor output, probe and command (normalised) of each step.
    S : ndarray (steps,)
        Probe strength sigma.
    TH, OM : ndarray (steps, 12)
        Joint angles and angular velocities (rad, rad/s), in the env's axis order (lift, swing
        of L1, L2, L3, R1, R2, R3).
    speed : float
        The trial's mean speed (m/s).
    hz : float
        Control rate (Hz).

    Returns
    -------
    dict
        speed; sigma (mean); rms_A and rms_probe (of A and of sigma P); sat_n and sat_u (fraction
        of |P|, |U| > 0.9); rms_du (1/s); f_swing (Hz, the swing angles' FFT peak, mean over
        legs); lift_up (mean lift over its limit); amp_swing (swing std over its limit);
        coherence (mean over legs of |corr(lift, swing velocity)|); tripod (mean swing
        correlation within the tripods L1 R2 L3 / R1 L2 R3 minus that between them: 2 for an
        alternating tripod, 0 for no pattern).
    """
    from hkrl_edu.hexapod import AXIS_LIMITS

    probe_term = S[:, None] * P
    lift, swing = TH[:, 0::2], TH[:, 1::2]
    swing_vel = OM[:, 1::2]
    spec = np.abs(np.fft.rfft(swing - swing.mean(0), axis=0)) ** 2
    freqs = np.fft.rfftfreq(len(swing), d=1.0 / hz)
    f_peak = freqs[1:][np.argmax(spec[1:], axis=0)]
    coherence = [abs(_corr(lift[:, leg], swing_vel[:, leg])) for leg in range(6)]
    # LEGS order L1 L2 L3 R1 R2 R3; tripods A = L1 R2 L3 (0, 4, 2), B = R1 L2 R3 (3, 1, 5)
    groups = ((0, 4, 2), (3, 1, 5))
    within = [_corr(swing[:, i], swing[:, j]) for g in groups for i in g for j in g if i < j]
    between = [_corr(swing[:, i], swing[:, j]) for i in groups[0] for j in groups[1]]
    return {
        "speed": speed, "sigma": S.mean(), "rms_A": np.sqrt((A * A).mean()),
        "rms_probe": np.sqrt((probe_term ** 2).mean()),
        "sat_n": (np.abs(P) > 0.9).mean(), "sat_u": (np.abs(U) > 0.9).mean(),
        "rms_du": np.sqrt((np.diff(U, axis=0) ** 2).mean()) * hz,
        "f_swing": f_peak.mean(), "lift_up": (lift.mean(0) / AXIS_LIMITS[0::2]).mean(),
        "amp_swing": (swing.std(0) / AXIS_LIMITS[1::2]).mean(),
        "coherence": float(np.mean(coherence)), "tripod": float(np.mean(within) - np.mean(between)),
    }


def controller_stats(learner) -> dict:
    """The homeokinetic controller of row 0: mean diagonal of C, mean |off-diagonal|, and the
    spectral radius of R = C D."""
    C, D = learner.hk.C[0], learner.hk.D[0]
    off = C[~np.eye(C.shape[0], dtype=bool)]
    return {"C_diag": float(np.diag(C).mean()), "C_off": float(np.abs(off).mean()),
            "rho_CD": float(np.max(np.abs(np.linalg.eigvals(C @ D))))}


def _mean_rows(rows: list[dict]) -> dict:
    return {key: float(np.mean([r[key] for r in rows])) for key in rows[0]}


def anatomy(cfg: HexapodConfig, learner, trials: int, learn: bool = True) -> dict:
    """:func:`gait_metrics` of ``learner`` (one row) over ``trials`` evaluation trials, averaged.

    Trial k starts from ``trial_seed(cfg.seed, EVAL_RUN, k)`` (the same for every learner, none
    of the training's); the learner learns as in training, or nothing with ``learn=False``.
    """
    env = cfg.env()
    rows = []
    try:
        for k in range(trials):
            res = run_trial([env], learner, [trial_seed(cfg.seed, EVAL_RUN, k)], learn=learn,
                            record=("actor", "probe", "sigma", "u", "obs"))
            r = {name: v[:, 0] for name, v in res.records.items()}
            rows.append(gait_metrics(r["actor"], r["probe"], r["sigma"], r["u"],
                                     r["obs"][:, :12], r["obs"][:, 12:24], float(res.speed[0]),
                                     cfg.control_hz))
    finally:
        env.close()
    return _mean_rows(rows)


def tripod_anatomy(cfg: HexapodConfig, trials: int, frequency: float = 1.0) -> dict:
    """:func:`gait_metrics` of the scripted tripod gait (a reference that walks: tripod ~2)."""
    from hkrl_edu.hexapod import tripod_gait

    env = cfg.env()
    rows = []
    try:
        for k in range(trials):
            env.reset(seed=trial_seed(cfg.seed, EVAL_RUN, k))
            U, TH, OM = [], [], []
            truncated, step = False, 0
            while not truncated:
                u = tripod_gait(step / cfg.control_hz, frequency)
                o, _, _, truncated, info = env.step(u)
                U.append(u)
                TH.append(o[:12])
                OM.append(o[12:24])
                step += 1
            U = np.array(U)
            rows.append(gait_metrics(U, np.zeros_like(U), np.zeros(len(U)), U, np.array(TH),
                                     np.array(OM), info["mean_speed"], cfg.control_hz))
    finally:
        env.close()
    return _mean_rows(rows)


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


def run_checkpoint(out, controller: str, run: int) -> Path:
    """The checkpoint in ``out/parts`` that holds ``run`` of ``controller`` most advanced (as
    ``--resume`` takes it, when the run was saved by several batchings)."""
    hit = _latest_rows(out).get((controller, int(run)))
    if hit is None:
        raise ValueError(f"no checkpoint in {Path(out) / 'parts'} holds {controller} run {run}")
    return hit[0]


def decided_report(out) -> list[str]:
    """What the committed decisive Fig. 4 run (``results/fig4``) says now, as markdown lines.

    Finished (its ``hexapod.csv`` exists): :func:`fig4_result_lines`, the pre-registered result.
    Still running: a line saying so, the trials done and the 200-trial :func:`window_table` up to
    the last committed checkpoint, which the plan does not judge. No folder: a line saying where
    the results live.
    """
    out = Path(out)
    if (out / "hexapod.csv").exists():
        return fig4_result_lines(json.loads((out / "hexapod.json").read_text())["summary"])
    if not (out / "parts").is_dir():
        return [f"`{out}` is not here (hkrl_edu installed without its repository): the results "
                "are in the repository's docs/results.md, \"Fig. 4 decided\"."]
    data, _, done = read_parts(out)
    least = min(done.values(), default=0)
    return ([f"**The decisive run is still running** (continued with `--resume` across sessions): "
             f"every run has at least {least} of its 4000 trials at the last committed checkpoint. "
             "The plan judges trials 1801-2000 and 3801-4000 only once all runs have them; the "
             "windows so far:", ""] + window_table(run_arrays(data), 200))


#: The classroom study's finding (docs/results.md, "A classroom run"): in every short protocol
#: measured (up to 3 runs x 200 trials of 10 s, 40 seeds) the noise-probed learner was ahead.
CLASSROOM_AHEAD = "rl"


def lead_since(data: dict, block: int = 200) -> tuple[str, int]:
    """Who is ahead at the end, by the mean over runs of the last ``block`` trials, and the first
    trial of the earliest block from which that controller is ahead in every later block.
    ``data``: {"rl": (runs, trials), "hk": (runs, trials)} speeds."""
    m = {c: np.nanmean(np.asarray(data[c], dtype=float), axis=0) for c in ("rl", "hk")}
    starts = range(0, len(m["rl"]), block)
    gap = [m["hk"][lo:lo + block].mean() - m["rl"][lo:lo + block].mean() for lo in starts]
    sign = 1.0 if gap[-1] > 0 else -1.0
    k = len(gap) - 1
    while k > 0 and sign * gap[k - 1] > 0:
        k -= 1
    return ("hk" if sign > 0 else "rl"), starts[k] + 1


def decided_agreement(out) -> str:
    """Whether the classroom runs order the two learners as the finished decisive run at ``out``
    does (:data:`CLASSROOM_AHEAD` against its last window), as one markdown paragraph."""
    from hkrl_edu.experiments import load_csv

    out = Path(out)
    if not (out / "hexapod.csv").exists():
        return ("Whether the classroom runs show the full-scale result is not known here: the "
                "decisive run has not finished (or is not in this installation).")
    meta = json.loads((out / "hexapod.json").read_text())
    data, w = load_csv(out / "hexapod.csv"), PLAN_WINDOWS[0][1]
    test, mean = meta["summary"]["hk"]["test"][w], {
        c: meta["summary"][c]["windows"][w]["mean"] for c in ("rl", "hk")}
    ahead, since = lead_since(data)
    runs, trials = data["hk"].shape
    text = (f"The decisive run ({runs} runs x {trials} trials of "
            f"{meta['config']['trial_duration']:g} s per controller) ends with {ahead} ahead: over "
            f"trials {w} hk walks at {mean['hk']:.3f} and rl at {mean['rl']:.3f} m/s (one-sided "
            f"Mann-Whitney p = {test['mann_whitney']['p']:.3g}, "
            f"{'' if test['significant'] else 'not '}significant at alpha = {test['alpha']:g}), "
            f"and {ahead} is ahead in every 200-trial block from trial {since} on. ")
    if ahead == CLASSROOM_AHEAD:
        return text + ("The classroom runs show the same ordering: rl was ahead in every short "
                       "protocol measured and in every seed (docs/results.md, \"A classroom run\").")
    late = (f" In the full run hk takes the lead only after {since - 1} trials of "
            f"{meta['config']['trial_duration']:g} s, far beyond the quickstart's 10 minutes; the "
            "full-scale figure shows it.") if since > 200 else ""
    return text + ("**The classroom run does not show this, and no short protocol measured "
                   "does**: in every one of them (up to 3 runs x 200 trials of 10 s) and in every "
                   "seed rl was ahead (docs/results.md, \"A classroom run\")." + late)
