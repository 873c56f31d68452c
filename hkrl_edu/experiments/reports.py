"""A results folder read to its checkpoints, finished or still running: the numbers a
``--resume`` keeps, and their tables.

* :func:`read_parts` -- every run's trial values up to its job's last checkpoint, its occupancy
  counts and its trials done, read through :func:`~hkrl_edu.experiments.checkpoint_rows`;
  :func:`run_arrays` -- the same as one (runs, trials) array per controller;
  :func:`run_checkpoint` -- the checkpoint that holds one run most advanced;
* :func:`interval_cell`, :func:`window_table`, :func:`occupancy_lines`, :func:`partial_report` --
  mean speed over trial windows, Student-t 95 % intervals over the runs followed by each run's
  mean, and the occupancy entropy of the visited cells.

The scripts of the repository's ``analysis/`` folder build their reports on these.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hkrl_edu.agents import CONTROLLERS
from hkrl_edu.experiments.checkpoints import checkpoint_rows
from hkrl_edu.experiments.stats import occupancy_entropy, t_interval

__all__ = ["read_parts", "run_arrays", "run_checkpoint", "interval_cell", "window_table",
           "occupancy_lines", "partial_report"]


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


def run_checkpoint(out, controller: str, run: int) -> Path:
    """The checkpoint in ``out/parts`` that holds ``run`` of ``controller`` most advanced (as
    ``--resume`` takes it, when the run was saved by several batchings)."""
    hit = _latest_rows(out).get((controller, int(run)))
    if hit is None:
        raise ValueError(f"no checkpoint in {Path(out) / 'parts'} holds {controller} run {run}")
    return hit[0]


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
