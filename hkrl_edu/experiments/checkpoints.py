"""Row checkpoints: a job's state kept per experiment/run, so that --resume works with any batching.

A job checkpoint ``parts/<controller>_<first>-<last>.ckpt`` holds ``{"rows": {index: row}}``: each
row's learner state (batch-first, one row), its progress and what the job keeps beside the learner
(the pendulum's env row and start-angle generator, the hexapod's occupancy counts). A row's
finished trials are its lines in the job's CSV part, flushed before the checkpoint is written.
"""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np

from hkrl_edu.experiments.runner import atomic_write

__all__ = ["slice_row", "stack_rows", "write_row_checkpoint", "read_row_checkpoints",
           "restore_rows", "save_rows", "checkpoint_rows", "TrialRows", "Checkpoints"]


def slice_row(tree, i: int):
    """Row ``i`` of a state tree (dicts and lists of arrays, every array and list batch-first)."""
    if isinstance(tree, dict):
        return {k: slice_row(v, i) for k, v in tree.items()}
    if isinstance(tree, list):
        return tree[i:i + 1]  # a list of per-row objects stays a list (of one)
    return np.array(tree[i], copy=True)


def stack_rows(rows: list):
    """The inverse of :func:`slice_row`: a batch state tree from a list of row trees."""
    first = rows[0]
    if isinstance(first, dict):
        return {k: stack_rows([r[k] for r in rows]) for k in first}
    if isinstance(first, list):
        return [obj for r in rows for obj in r]  # per-row objects (generator states)
    return np.stack([np.asarray(r) for r in rows])


def write_row_checkpoint(path: Path, rows: dict) -> None:
    """Write ``{index: row state}`` atomically (one file per job, beside its CSV part).

    A row's finished trials are not repeated here: they are the first ``row["trial"]`` lines of
    that row in the job's CSV part, which is flushed before the checkpoint is written.
    """
    atomic_write(path, pickle.dumps({"rows": rows}, protocol=pickle.HIGHEST_PROTOCOL))


def load_pickle(path: Path) -> dict:
    """A checkpoint file's dict, or a ValueError naming the file when it cannot be one (empty,
    truncated by an interruption, or not a checkpoint at all)."""
    path = Path(path)
    try:
        ck = pickle.loads(path.read_bytes())
    except (pickle.UnpicklingError, EOFError, AttributeError, ImportError, IndexError,
            TypeError, ValueError, KeyError, MemoryError) as exc:
        raise ValueError(f"{path} is not a readable checkpoint ({type(exc).__name__}: "
                         f"{str(exc)[:80] or 'empty or truncated'}); a checkpoint cut short by an "
                         "interruption or a full disk cannot be continued: remove it (and its .csv "
                         "part) to run that job again, or use --force") from exc
    if not isinstance(ck, dict):
        raise ValueError(f"{path} is not a checkpoint (it holds a {type(ck).__name__}, not a dict)")
    return ck


def _part_lines(csv_path: Path, rows: dict) -> dict:
    """Each row's first ``trial`` lines in a CSV part (lines past the checkpoint are dropped)."""
    by_row = {idx: [] for idx in rows}
    try:
        with open(csv_path, encoding="utf-8") as fh:
            next(fh, None)
            for n, line in enumerate(fh, start=2):
                fields = line.rstrip("\n").split(",")
                if len(fields) != 4 or not line.endswith("\n"):
                    continue  # empty, or cut short by an interruption (always past the checkpoint)
                line = line.rstrip("\n")
                try:
                    idx = int(fields[1])
                    float(fields[3])
                except ValueError:
                    raise ValueError(f"{csv_path}, line {n}: not controller,index,trial,value "
                                     f"({line[:60]!r})") from None
                if idx in by_row and len(by_row[idx]) < rows[idx]["trial"]:
                    by_row[idx].append(line)
    except UnicodeDecodeError as exc:
        raise ValueError(f"{csv_path}: not a text CSV part ({exc.reason} at byte {exc.start})") \
            from exc
    for idx, lines in by_row.items():
        if len(lines) != rows[idx]["trial"]:
            raise ValueError(f"{csv_path} holds {len(lines)} finished trials of row {idx}, its "
                             f"checkpoint {rows[idx]['trial']}: the part and checkpoint disagree")
    return by_row


def read_row_checkpoints(parts: Path, controller: str) -> dict:
    """Every row state of ``controller`` found in ``parts/<controller>_*.ckpt``, by index, each
    with ``lines``: the CSV lines of its finished trials.

    A row saved by several files (the run was resumed with another batch_size) is taken from the
    most advanced one (largest ``progress``), which continues the others.
    """
    best = {}
    for f in sorted(Path(parts).glob(f"{controller}_*.ckpt")):
        rows = load_pickle(f).get("rows", {})
        lines = _part_lines(f.with_suffix(".csv"), rows)
        for idx, row in rows.items():
            if idx not in best or row["progress"] > best[idx]["progress"]:
                best[idx] = dict(row, lines=lines[idx])
    return best


def restore_rows(learner, saved: dict, index: list, restore) -> list:
    """Give the rows of ``index`` found in ``saved`` (:func:`read_row_checkpoints`) their state.

    The learner's rows are replaced in one :meth:`set_state`; ``restore(i, row)`` restores what a
    job keeps beside the learner (env, counters) for batch row ``i``. Rows not in ``saved`` keep
    their fresh start. Returns each row's CSV lines of finished trials.
    """
    lines = [[] for _ in index]
    hits = [(i, saved[e]) for i, e in enumerate(index) if e in saved]
    if hits:
        state = learner.get_state()
        rows = [slice_row(state, i) for i in range(len(index))]
        for i, row in hits:
            rows[i] = row["learner"]
            lines[i] = list(row["lines"])
            restore(i, row)
        learner.set_state(stack_rows(rows))
    return lines


def save_rows(path: Path, learner, index: list, fields) -> None:
    """Write each row's learner state and ``fields(i)`` (its own progress, counters) to ``path``."""
    state = learner.get_state()
    write_row_checkpoint(path, {e: dict(fields(i), learner=slice_row(state, i))
                                for i, e in enumerate(index)})


def checkpoint_rows(path) -> dict:
    """The rows of a job checkpoint ``parts/<job>.ckpt``, by experiment/run index.

    Each row holds ``trial`` (finished trials), ``values`` (the metric of each finished trial, in
    order, as the CSV has it), ``learner`` (that row's learner state) and, for the hexapod,
    ``counts`` (occupancy).  (The one-run-per-file checkpoints of the earliest runs were converted
    to this format by ``analysis/convert_row_checkpoints.py``.)
    """
    path = Path(path)
    ck = load_pickle(path)
    if "rows" not in ck:
        raise ValueError(f"checkpoint must be a row checkpoint {{'rows': ...}}, got {path} with the "
                         f"keys {sorted(ck)} (convert it with analysis/convert_row_checkpoints.py)")
    lines = _part_lines(path.with_suffix(".csv"), ck["rows"])
    return {idx: dict(row, values=[float(ln.split(",")[3]) for ln in lines[idx]])
            for idx, row in ck["rows"].items()}


# ==============================================================================================
# the loop's callbacks: CSV rows and checkpoints hang on hkrl_edu.loop.run from outside
# ==============================================================================================
class TrialRows:
    """Callback: one CSV line ``controller,index,trial,value`` per trial ended within the budget.

    ``key`` names the trial's measure in the env's info (``"t_up"``, ``"mean_speed"``), ``fmt`` its
    format; ``lines[i]`` collects row ``i``'s lines (its finished trials, for the checkpoints).
    """

    def __init__(self, csv, lines: list, controller: str, index: list, key: str, fmt: str):
        self.csv, self.lines, self.controller, self.index = csv, lines, controller, index
        self.key, self.fmt = key, fmt

    def __call__(self, state) -> None:
        for i in np.flatnonzero(state.done & state.counted):
            value = format(state.info[self.key][i], self.fmt)
            line = f"{self.controller},{self.index[i]},{state.trial[i]},{value}"
            self.csv.write(line)
            self.lines[i].append(line)


class Checkpoints:
    """Callback: the job's checkpoint every ``every`` trial ends (``unit="trials"``) or control
    steps (``unit="steps"``), and when every row has finished its budget.

    ``save()`` flushes the CSV part and writes every row's learner state with ``fields(i)`` (what
    the job keeps beside the learner). ``stop_after`` (tests) interrupts the job with
    ``KeyboardInterrupt`` right after the first checkpoint at or past that many trials or steps.
    """

    def __init__(self, path: Path, csv, learner, index: list, fields, *, every: int, unit: str,
                 budget: int, stop_after: int | None = None):
        if unit not in ("trials", "steps"):
            raise ValueError(f"unit must be 'trials' or 'steps', got {unit!r}")
        self.path, self.csv, self.learner, self.index, self.fields = path, csv, learner, index, fields
        self.every, self.unit, self.budget, self.stop_after = every, unit, budget, stop_after
        self.count = 0

    def save(self) -> None:
        self.csv.flush()
        save_rows(self.path, self.learner, self.index, self.fields)

    def __call__(self, state) -> None:
        if self.unit == "steps":
            self.count += 1
        elif state.done.any():
            self.count += 1
        else:
            return
        if self.count % self.every == 0 or np.all(state.trial >= self.budget):
            self.save()
            if self.stop_after is not None and self.count >= self.stop_after:
                raise KeyboardInterrupt(f"stopped after {self.count} {self.unit} (test)")
