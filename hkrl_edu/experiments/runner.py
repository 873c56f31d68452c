"""The machinery every experiment shares: jobs, results files, checkpoints, resume, executors.

A run is split into *jobs* (a batch of experiments or runs of one controller). Jobs are
independent and run on any :class:`concurrent.futures.Executor` (local processes by default; a
Dask ``distributed.Client.get_executor()`` works unchanged). Each row of a job (one experiment or
run) has its own random streams and its own state, so neither the number of workers nor the
batch size changes a number (docs/design.md, "Randomness and batches").

Files in the results folder ``OUT``:

* ``parts/<controller>_<first>-<last>.csv`` -- one row per finished trial, appended and flushed as
  the trial ends;
* ``parts/<controller>_<first>-<last>.ckpt`` -- every row's full state (learner, environment,
  random generators, the CSV lines of its finished trials), written atomically;
* ``<task>.csv``, ``<task>.json`` (configuration, seed, package versions, machines, wall time) and
  ``<task>.png`` when all jobs end.

``--resume`` restores each row from the most advanced checkpoint that holds it, whatever batching
wrote it, and continues; the result is bitwise the same as an uninterrupted run on one machine.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
import platform
import shutil
import sys
import threading
from pathlib import Path

import numpy as np

from hkrl_edu.agents import CONTROLLERS


# ==============================================================================================
# results files shared by both tasks
# ==============================================================================================
class CsvPart:
    """A job's CSV part: rows appended and flushed one per finished trial."""

    def __init__(self, path: Path, header: str, offset: int | None):
        self.path = Path(path)
        if offset is None or not self.path.exists():
            self.fh = open(self.path, "w", newline="")
            self.fh.write(header + "\n")
        else:
            self.fh = open(self.path, "r+", newline="")
            self.fh.truncate(offset)
            self.fh.seek(offset)
        self.fh.flush()

    def write(self, line: str) -> None:
        self.fh.write(line + "\n")

    def flush(self) -> int:
        self.fh.flush()
        os.fsync(self.fh.fileno())
        return self.fh.tell()

    def close(self) -> None:
        self.fh.close()


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file, fsync, rename)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:  # a full disk, an interruption: no half-written .tmp is left behind
        tmp.unlink(missing_ok=True)
        raise


def _rng_state(rng):
    return rng.bit_generator.state


def _set_rng_state(rng, state):
    rng.bit_generator.state = state


#: What a results folder of either task holds: ``--force`` removes exactly these.
_RESULT_NAMES = tuple(f"{t}.{ext}" for t in ("pendulum", "hexapod")
                      for ext in ("config.json", "csv", "json", "png")) + ("parts",)


def _say(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def prepare_out(out: Path, resume: bool, force: bool, task: str) -> Path:
    """Check the results folder: never overwrite existing results without --resume or --force.

    ``--force`` starts over whatever the folder holds: it removes every result of either task
    (``parts/``, ``<task>.config.json``, ``.csv``, ``.json``, ``.png``) and says what it removed;
    other files are left alone. ``--resume`` refuses a folder that holds the other task's run,
    and says so when there is nothing to resume (the run then starts fresh).
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out must be a folder, but {out} is a file")
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ValueError(f"--out {out}: {parent} is a file, not a folder")
            break
    existing = out.exists() and any(out.iterdir())
    if existing and not (resume or force):
        raise ValueError(f"--out {out} already holds results; pass --resume to continue them or "
                         "--force to overwrite them")
    other = "hexapod" if task == "pendulum" else "pendulum"
    if resume and out.exists() and not (out / f"{task}.config.json").exists() \
            and (out / f"{other}.config.json").exists():
        raise ValueError(f"--resume: {out} holds a {other} run ({other}.config.json), not a "
                         f"{task} one; resume it with `hkrl-edu {other} --resume`, or choose "
                         "another --out")
    if resume and not (out / f"{task}.config.json").exists():
        _say(f"--resume: {out} holds no {task} run to continue; starting a new one there")
    if force and out.exists():
        removed = []
        for name in _RESULT_NAMES:
            path = out / name
            if path.is_dir():
                shutil.rmtree(path)
            elif path.exists():
                path.unlink()
            else:
                continue
            removed.append(name + ("/" if name == "parts" else ""))
        if removed:
            _say(f"--force: removed {', '.join(removed)} from {out}")
    (out / "parts").mkdir(parents=True, exist_ok=True)
    return out


#: Config fields that change the speed of a run, never its numbers: a run may resume with others.
_SPEED_ONLY = ("batch_size",)


def _check_resume_config(out: Path, task: str, cfg) -> None:
    """Refuse to resume with another configuration; write it when the folder has none.

    The folder's ``<task>.config.json`` may be nested or hold the flat keys of earlier runs
    (:meth:`~hkrl_edu.experiments.config.RunConfig.from_dict` reads both); a field added to the
    config class since the run started takes its default (which keeps the old behaviour), so runs
    resume across package versions. ``trials`` may grow: the rows go on from their last trial, as
    if the run had been started with the larger number (the folder's file is then rewritten).
    """
    path = out / f"{task}.config.json"
    mine = cfg.to_dict()
    if not path.exists():
        atomic_write(path, json.dumps(mine, sort_keys=True).encode())
        return
    theirs = type(cfg).from_dict(json.loads(path.read_text())).to_dict()
    differ = _differ(theirs, mine, skip=_SPEED_ONLY + ("trials",))
    if mine["trials"] < theirs["trials"]:
        differ.append("trials")
    if differ:
        raise ValueError(f"--resume: the configuration differs from the one in {path} "
                         f"(fields {differ}); use the same options, or --force to start again")
    if mine["trials"] > theirs["trials"]:
        atomic_write(path, json.dumps(mine, sort_keys=True).encode())


def _differ(a: dict, b: dict, skip=(), prefix: str = "") -> list:
    """The (dotted) keys whose values differ between two nested dicts."""
    out = []
    for k in sorted(set(a) | set(b)):
        if k in skip:
            continue
        if isinstance(a.get(k), dict) and isinstance(b.get(k), dict):
            out += _differ(a[k], b[k], prefix=f"{prefix}{k}.")
        elif a.get(k, object()) != b.get(k, object()):
            out.append(prefix + k)
    return out


def _versions() -> dict:
    import matplotlib
    import scipy

    import hkrl_edu

    v = {"python": sys.version.split()[0], "numpy": np.__version__, "scipy": scipy.__version__,
         "matplotlib": matplotlib.__version__, "hkrl_edu": hkrl_edu.__version__,
         "platform": platform.platform(), "cpus": os.cpu_count()}
    try:  # the version without importing pybullet (whose import prints a banner)
        from importlib.metadata import version

        v["pybullet"] = version("pybullet")
    except Exception:  # pragma: no cover
        pass
    v.update(machine_info())
    return v


def machine_info() -> dict:
    """``{"cpu": model name, "numpy_simd": [the SIMD extensions numpy dispatches to]}``.

    Results are bitwise reproducible on one machine; on another CPU numpy's SIMD kernels (tanh,
    exp, ...) can differ in the last bit, and a long hexapod run amplifies that into other (equally
    valid) trajectories within a few trials (docs/results.md, Fig. 4). So the metadata records it;
    the benchmarks name the machine with it.
    """
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:  # pragma: no cover - not Linux
        pass
    try:  # numpy's public report of the SIMD extensions it found on this CPU (numpy >= 1.26)
        simd = list(np.show_config(mode="dicts")["SIMD Extensions"]["found"])
    except (TypeError, KeyError):  # pragma: no cover - an older numpy: not recorded
        simd = []
    return {"cpu": cpu, "numpy_simd": simd}


def extra_simd(first: dict, here: dict) -> list | None:
    """The SIMD extensions this machine (``here``, a :func:`machine_info`) has beyond ``first``'s.

    ``[]`` for the same machine; None for another CPU or one that lacks an extension of
    ``first``'s. Otherwise numpy started with ``NPY_DISABLE_CPU_FEATURES`` set to them dispatches
    as on the first machine, and so computes its bits.
    """
    mine, theirs = list(here.get("numpy_simd") or []), list(first.get("numpy_simd") or [])
    if here.get("cpu") != first.get("cpu") or not set(theirs) <= set(mine):
        return None
    return [f for f in mine if f not in theirs]


def _count_rows(path: Path) -> int:
    try:
        with open(path, "rb") as fh:
            return max(0, fh.read().count(b"\n") - 1)
    except FileNotFoundError:
        return 0


#: Set when :func:`run_jobs` is interrupted; jobs running in threads of this process (``workers=1``)
#: see it at their next check (:func:`_check_stop`, once per trial or control step) and stop there.
_STOP = threading.Event()


def _check_stop() -> None:
    if _STOP.is_set():
        raise KeyboardInterrupt("the run was interrupted")


def _stop_workers(executor) -> None:
    """End a process pool's workers now (their jobs' work is in the checkpoints, which are written
    atomically; rows written after a checkpoint are dropped on ``--resume``)."""
    procs = list((getattr(executor, "_processes", None) or {}).values())  # private: no public API
    for proc in procs:
        proc.terminate()
    for proc in procs:
        proc.join(10)


def _worker_signals() -> None:
    """A worker process ends at once on SIGTERM (its parent's :func:`_stop_workers`) and leaves
    Ctrl-C (SIGINT, sent to the whole terminal group) to its parent, which stops it that way. A
    worker that inherited the CLI's SIGTERM -> KeyboardInterrupt handler would instead catch it
    in its job and go on with the next queued one."""
    import signal

    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_jobs(func, jobs: list, out: Path, total_rows: int, *, executor=None, workers: int = 1,
             progress: bool = True, desc: str = "trials", on_poll=None):
    """Run ``func(*job)`` for every job on ``executor`` with a progress bar over finished trials.

    ``executor`` may be any :class:`concurrent.futures.Executor`; if None, a process pool of
    ``workers`` processes (a thread for ``workers == 1``) is made and shut down here.
    ``on_poll()`` is called about twice a second while the jobs run.

    Interrupted (Ctrl-C, or any error), it cancels the jobs not started and stops the running ones
    of its own executor promptly: a thread job at its next check, a process pool's workers at once.
    Nothing checkpointed is lost; ``--resume`` continues from the last checkpoints.
    """
    own = executor is None
    if own:
        executor = (cf.ThreadPoolExecutor(1) if workers == 1
                    else cf.ProcessPoolExecutor(workers, initializer=_worker_signals))
    parts = [Path(out) / "parts" / f"{_job_name(job)}.csv" for job in jobs]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        # on --resume the rows already written are the bar's start, so rate and ETA count only
        # this session's trials
        # smoothing=0: the ETA is the average rate of the whole session, not of the last few
        # updates (the first trials of a job are not typical of its rate)
        bar = tqdm(total=total_rows, initial=sum(_count_rows(p) for p in parts), desc=desc,
                   unit="trial", dynamic_ncols=True, smoothing=0.0)
    _STOP.clear()
    futures = []
    try:
        futures = [executor.submit(func, *job) for job in jobs]
        pending = set(futures)
        while pending:
            done, pending = cf.wait(pending, timeout=0.5)
            for f in done:
                f.result()  # re-raise a job's error here
            if bar is not None:
                n = sum(_count_rows(p) for p in parts)
                bar.update(n - bar.n)
            if on_poll is not None:
                on_poll()
        return [f.result() for f in futures]
    except BaseException:
        _STOP.set()
        if own and isinstance(executor, cf.ProcessPoolExecutor):
            # the broken pool fails every job it has not finished, and starts none; cancelling them
            # here first would trip a bug of Python 3.11's pool (InvalidStateError in its thread)
            _stop_workers(executor)
        else:
            for f in futures:
                f.cancel()
        raise
    finally:
        if bar is not None:
            bar.update(sum(_count_rows(p) for p in parts) - bar.n)
            bar.close()
        if own:
            executor.shutdown(wait=True, cancel_futures=True)


def _job_name(job) -> str:
    """``<controller>_<first>-<last>``: the job (cfg, controller, start, size, ...)'s rows."""
    return f"{job[1]}_{job[2]}-{job[2] + job[3] - 1}"


def merge_parts(out: Path, task: str, header: str, jobs: list) -> Path:
    """Concatenate the parts into ``<task>.csv``, sorted by controller (rl first), index, trial."""
    rows = []
    for job in jobs:
        with open(Path(out) / "parts" / f"{_job_name(job)}.csv") as fh:
            next(fh)
            rows.extend(line.rstrip("\n") for line in fh if line.strip())
    order = {c: i for i, c in enumerate(CONTROLLERS)}

    def key(line):
        c, e, t, _ = line.split(",")
        return order[c], int(e), int(t)

    rows.sort(key=key)
    path = Path(out) / f"{task}.csv"
    atomic_write(path, ("\n".join([header] + rows) + "\n").encode())
    return path


def load_csv(path) -> dict:
    """Read a results CSV into {controller: array (n_index, n_trials)} of the value column."""
    data: dict = {}
    try:
        with open(path, encoding="utf-8") as fh:
            next(fh)
            for n, line in enumerate(fh, start=2):
                if not line.strip():
                    continue
                try:
                    c, e, t, v = line.strip().split(",")
                    data.setdefault(c, {}).setdefault(int(e), {})[int(t)] = float(v)
                except ValueError as exc:
                    raise ValueError(f"{path}, line {n}: not controller,index,trial,value "
                                     f"({line.strip()[:60]!r})") from exc
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not a text CSV ({exc.reason} at byte {exc.start})") from exc
    except StopIteration:
        raise ValueError(f"{path}: empty, not a results CSV") from None
    out = {}
    for c, exps in data.items():
        n_t = max(max(ts) for ts in exps.values())
        arr = np.full((len(exps), n_t), np.nan)
        for i, e in enumerate(sorted(exps)):
            for t, v in exps[e].items():
                arr[i, t - 1] = v
        out[c] = arr
    return out


def batch_ranges(n: int, batch_size: int) -> list:
    """(start, size) of the batches of ``n`` rows, ``batch_size`` at a time."""
    return [(start, min(batch_size, n - start)) for start in range(0, n, batch_size)]


def _job_part(out, controller: str, start: int, size: int) -> tuple:
    name = f"{controller}_{start}-{start + size - 1}"
    return Path(out) / "parts" / f"{name}.csv", Path(out) / "parts" / f"{name}.ckpt"


def _restart_part(part_path: Path, header: str, lines: list) -> CsvPart:
    """A job's CSV part holding exactly ``lines`` (the restored rows' finished trials)."""
    atomic_write(part_path, ("\n".join([header] + lines) + "\n").encode() if lines
                 else (header + "\n").encode())
    return CsvPart(part_path, header, part_path.stat().st_size)


