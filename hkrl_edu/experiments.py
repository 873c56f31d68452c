"""The paper's experiments: trial protocol, runs, results files, checkpoint/resume, executors.

Fig. 2 (pendulum swing-up) and Fig. 4 (hexapod walking), each for the two probes ``rl``
(coloured noise) and ``hk`` (homeokinetic).  A run is split into *jobs*: for the pendulum one job
is a vectorised batch of ``batch_size`` experiments of one controller; for the hexapod one job is one
run of one controller.  Jobs are independent and run on any :class:`concurrent.futures.Executor`
(local processes by default; a Dask ``distributed.Client.get_executor()`` works unchanged), so the
results never depend on the number of workers: the batch composition is part of the configuration.

Files in the results folder ``OUT``:

* ``parts/<job>.csv`` -- one row per finished trial, appended and flushed as the trial ends;
* ``parts/<job>.ckpt`` -- the job's full state (learners, environment, random generators, the CSV
  offset), written atomically every ``checkpoint_steps`` control steps and at the end;
* ``<task>.csv`` -- all rows, sorted (controller, experiment/run, trial), written when all jobs end;
* ``<task>.json`` -- configuration, seed, package versions, wall time; ``<task>.png`` -- the figure.

``--resume`` restores each unfinished job from its checkpoint, truncates its CSV part to the
checkpoint's offset and continues; the result is bitwise the same as an uninterrupted run.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import json
import os
import pickle
import platform
import shutil
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hkrl_edu._streams import row_seed
from hkrl_edu.agents import CONTROLLERS, Learner, PendulumSensors
from hkrl_edu.ngnet import Grid
from hkrl_edu.stats import fig4_test, fmt_interval, t_interval

__all__ = [
    "PendulumConfig", "run_pendulum", "summarise_pendulum", "HexapodConfig", "run_hexapod",
    "summarise_hexapod", "t_interval", "trial_seed", "occupancy_entropy", "load_csv",
    "checkpoint_rows",
    "cli_pendulum", "cli_hexapod", "cli_quickstart",
]


# ==============================================================================================
# configuration
# ==============================================================================================
def _check_controllers(controllers) -> tuple:
    controllers = tuple(controllers)
    for c in controllers:
        if c not in CONTROLLERS:
            raise ValueError(f"controllers must be drawn from {CONTROLLERS}, got {c!r}")
    if not controllers:
        raise ValueError("controllers must name at least one of 'rl', 'hk'")
    return controllers


@dataclass
class PendulumConfig:
    """Fig. 2: pendulum swing-up.  Defaults: the paper's caption; Doya (2000) where it is silent."""

    # -- scale --
    experiments: int = 50          #: independent experiments per controller (paper: 50)
    trials: int = 400              #: trials per experiment (paper: 400)
    seed: int = 0                  #: root seed; experiment e uses SeedSequence(seed, spawn_key=(e,))
    batch_size: int = 50           #: experiments per vectorised job: speed only, not the results
    controllers: tuple = ("rl", "hk")  #: which probes to run
    checkpoint_steps: int = 2000   #: control steps between checkpoints
    # -- task (paper Fig. 2 caption; Doya 2000) --
    m: float = 1.0                 #: pendulum mass (kg)
    g: float = 9.8                 #: gravitational acceleration (m/s^2), the paper's gamma
    l: float = 1.0                 #: length (m)
    mu: float = 0.01               #: friction coefficient (N m s)
    u_max: float = 5.0             #: torque limit (N m), < m g l
    dt: float = 0.02               #: control and learning time step (s)
    trial_duration: float = 20.0   #: trial length (s)
    penalty_duration: float = 1.0  #: reward -1 for this long after over-rotation (s)
    theta_limit: float = 5 * np.pi  #: over-rotation threshold on the unwrapped angle (rad)
    success_t_up: float = 10.0     #: a trial with t_up above this is a success (Doya 2000)
    # -- actor-critic (paper; Doya's rates) --
    tau: float = 1.0               #: discount time constant (s)
    sigma0: float = 0.5            #: maximal probe strength
    V0: float = -1.0               #: value at which the probe is full (paper: -1; Doya: 0)
    V1: float = 1.0                #: value at which the probe vanishes
    eta_A: float = 5.0             #: actor rate (Doya 2000; the paper gives none)
    eta_C: float = 1.0             #: critic rate (Doya 2000; the paper gives none)
    kappa: float | None = None     #: eligibility-trace time constant (s); None = TD(0), Eq. (12)
    n_grid: int = 15               #: NGnet centres per dimension (15 x 15)
    omega_max: float = 2 * np.pi   #: NGnet omega range [-omega_max, omega_max] (paper: 2 pi)
    width_factor: float = 1.0      #: NGnet widths as a multiple of the grid spacing
    tau_n: float = 0.1             #: correlation time of the coloured noise (s) (rl)
    # -- homeokinetic probe (hk) --
    eps_C: float = 0.01            #: controller rate (paper Fig. 2 caption)
    eps_D: float = 0.1             #: model rate (not in the paper; LpzRobots' default)
    c_init: float = 1.0            #: C = c_init on the angle channel (LpzRobots NStep)
    hk_mode: str = "robust"        #: "robust" (LpzRobots safeguards) or "exact"
    model_input: str = "u"         #: "u" (Eq. 7: executed command) or "y" (probe K(x), Fig. 1)
    lambda_R: float = 1e-3         #: regularisation of (R R^T + lambda I)^-1 (robust)
    hk_omega_scale: float = 2 * np.pi  #: the HK sees omega / hk_omega_scale
    hk_timing: str = "lpz"         #: dC time indices: "lpz" (g, g', x at z_t) or "paper" (at z_{t-1})

    def __post_init__(self):
        from hkrl_edu._validate import check_int, check_positive

        for name in ("experiments", "trials", "batch_size", "checkpoint_steps", "n_grid"):
            check_int(name, getattr(self, name), lo=2 if name == "n_grid" else 1)
        check_int("seed", self.seed, lo=0)
        for name in ("m", "g", "l", "u_max", "dt", "trial_duration", "tau", "eta_C", "tau_n",
                     "omega_max", "width_factor", "theta_limit", "hk_omega_scale"):
            check_positive(name, getattr(self, name))
        self.controllers = _check_controllers(self.controllers)
        if self.hk_timing not in ("lpz", "paper"):
            raise ValueError(f"hk_timing must be 'lpz' or 'paper', got {self.hk_timing!r}")

    # -- builders --
    def params(self):
        from hkrl_edu.pendulum import PendulumParams

        return PendulumParams(m=self.m, g=self.g, l=self.l, mu=self.mu, u_max=self.u_max)

    def learner(self, controller: str, batch: int, seeds=None) -> Learner:
        """The learners of ``batch`` experiments; ``seeds`` their streams (row_seed by default)."""
        if seeds is None:
            seeds = [row_seed(self.seed, e, CONTROLLERS.index(controller)) for e in range(batch)]
        grid = Grid.pendulum(self.n_grid, self.omega_max, self.width_factor)
        ac = dict(dt=self.dt, tau=self.tau, eta_A=self.eta_A, eta_C=self.eta_C,
                  sigma0=self.sigma0, V0=self.V0, V1=self.V1, kappa=self.kappa)
        hk = dict(eps_C=self.eps_C, eps_D=self.eps_D, c_init=self.c_init, mode=self.hk_mode,
                  model_input=self.model_input, timing=self.hk_timing)
        if self.hk_mode == "robust":
            hk["lambda_R"] = self.lambda_R
        return Learner(controller, grid, PendulumSensors(self.hk_omega_scale), batch, ac=ac,
                       tau_n=self.tau_n, hk=hk, seeds=seeds)

    def jobs(self):
        """(controller, first experiment, batch size) for every job."""
        return [(c, start, size) for c in self.controllers
                for start, size in batch_ranges(self.experiments, self.batch_size)]


def config_from_overrides(cls, base: dict, overrides: list[str]):
    """Build a config dataclass from keyword values and ``FIELD=VALUE`` strings (CLI ``--set``)."""
    fields = {f.name: f for f in dataclasses.fields(cls)}
    kw = dict(base)
    for item in overrides:
        if "=" not in item:
            raise ValueError(f"--set expects FIELD=VALUE, got {item!r}")
        key, text = item.split("=", 1)
        if key not in fields:
            raise ValueError(f"--set: unknown field {key!r}; fields are {sorted(fields)}")
        default = fields[key].default
        kind = type(default).__name__ if default is not None else "float or None"
        try:
            if text.lower() == "none":
                kw[key] = None
            elif isinstance(default, bool):
                if text.lower() not in ("1", "true", "yes", "0", "false", "no"):
                    raise ValueError(text)
                kw[key] = text.lower() in ("1", "true", "yes")
            elif isinstance(default, int):
                kw[key] = int(text)
            elif isinstance(default, float) or default is None:
                kw[key] = float(text)
            elif isinstance(default, tuple):
                kw[key] = tuple(t for t in text.split(",") if t)
            else:
                kw[key] = text
        except ValueError:
            raise ValueError(f"--set {key}: expected a value of type {kind} "
                             f"(default {default!r}), got {text!r}") from None
    return cls(**kw)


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
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _rng_state(rng):
    return rng.bit_generator.state


def _set_rng_state(rng, state):
    rng.bit_generator.state = state


def prepare_out(out: Path, resume: bool, force: bool, task: str) -> Path:
    """Check the results folder: never overwrite existing results without --resume or --force."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out must be a folder, but {out} is a file")
    existing = out.exists() and any(out.iterdir())
    if existing and not (resume or force):
        raise ValueError(f"--out {out} already holds results; pass --resume to continue them or "
                         "--force to overwrite them")
    if force and out.exists():
        for p in (out / "parts", out / f"{task}.csv", out / f"{task}.json", out / f"{task}.png"):
            if p.is_dir():
                shutil.rmtree(p)
            elif p.exists():
                p.unlink()
    (out / "parts").mkdir(parents=True, exist_ok=True)
    return out


#: Config fields that change the speed of a run, never its numbers: a run may resume with others.
_SPEED_ONLY = ("batch_size",)


def _check_resume_config(out: Path, task: str, cfg) -> None:
    """Refuse to resume with another configuration.

    A field added to the config class since the run started is accepted when it has its default
    value (the default keeps the old behaviour), so runs resume across package versions.
    """
    path = out / f"{task}.config.json"
    mine = _jsonable(dataclasses.asdict(cfg))
    if not path.exists():
        atomic_write(path, json.dumps(mine, sort_keys=True).encode())
        return
    theirs = json.loads(path.read_text())
    defaults = {f.name: _jsonable(f.default) for f in dataclasses.fields(cfg)}
    differ = sorted(k for k in set(mine) | set(theirs) if k not in _SPEED_ONLY
                    and (theirs[k] if k in theirs else defaults.get(k)) != mine.get(k, object()))
    if differ:
        raise ValueError(f"--resume: the configuration differs from the one in {path} "
                         f"(fields {differ}); use the same options, or --force to start again")


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    return obj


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
    v.update(_machine())
    return v


def _machine() -> dict:
    """The CPU and the SIMD extensions numpy dispatches to on it.

    Results are bitwise reproducible on one machine; on another CPU numpy's SIMD kernels (tanh,
    exp, ...) can differ in the last bit, and a long hexapod run amplifies that into other (equally
    valid) trajectories within a few trials (docs/results.md, Fig. 4). So the metadata records it.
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
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

        simd = [f for f in __cpu_dispatch__ if __cpu_features__.get(f)]
    except ImportError:  # pragma: no cover - another numpy layout
        simd = []
    return {"cpu": cpu, "numpy_simd": simd}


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
                    else cf.ProcessPoolExecutor(workers))
    parts = [Path(out) / "parts" / f"{_job_name(job)}.csv" for job in jobs]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        # on --resume the rows already written are the bar's start, so rate and ETA count only
        # this session's trials
        bar = tqdm(total=total_rows, initial=sum(_count_rows(p) for p in parts), desc=desc,
                   unit="trial", dynamic_ncols=True)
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
    with open(path) as fh:
        next(fh)
        for line in fh:
            if not line.strip():
                continue
            c, e, t, v = line.strip().split(",")
            data.setdefault(c, {}).setdefault(int(e), {})[int(t)] = float(v)
    out = {}
    for c, exps in data.items():
        n_t = max(max(ts) for ts in exps.values())
        arr = np.full((len(exps), n_t), np.nan)
        for i, e in enumerate(sorted(exps)):
            for t, v in exps[e].items():
                arr[i, t - 1] = v
        out[c] = arr
    return out


# ==============================================================================================
# row checkpoints: a job's state kept per experiment/run, so that --resume works with any batching
# ==============================================================================================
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
    """Write ``{index: row state}`` atomically (one file per job)."""
    atomic_write(path, pickle.dumps({"rows": rows}, protocol=pickle.HIGHEST_PROTOCOL))


def read_row_checkpoints(parts: Path, controller: str) -> dict:
    """Every row state of ``controller`` found in ``parts/<controller>_*.ckpt``, by index.

    A row saved by several files (the run was resumed with another batch_size) is taken from the
    most advanced one (largest ``progress``), which continues the others.
    """
    best = {}
    for f in sorted(Path(parts).glob(f"{controller}_*.ckpt")):
        ck = pickle.loads(f.read_bytes())
        for idx, row in ck.get("rows", {}).items():
            if idx not in best or row["progress"] > best[idx]["progress"]:
                best[idx] = row
    return best


def checkpoint_rows(path) -> dict:
    """The rows of a job checkpoint ``parts/<job>.ckpt``, by experiment/run index.

    Each row holds ``trial`` (finished trials), ``values`` (the metric of each finished trial, in
    order, as the CSV has it), ``learner`` (that row's learner state) and, for the hexapod,
    ``counts`` (occupancy). Reads both this format and the one-run-per-file checkpoints of runs
    made before batch-invariant jobs (their CSV part is read up to the checkpoint's offset).
    """
    path = Path(path)
    ck = pickle.loads(path.read_bytes())
    if "rows" in ck:
        return {idx: dict(row, values=[float(ln.split(",")[3]) for ln in row["lines"]])
                for idx, row in ck["rows"].items()}
    with open(path.with_suffix(".csv"), "rb") as fh:  # the earlier format: one run per file
        text = fh.read(ck["csv_offset"]).decode()
    values = [float(line.split(",")[3]) for line in text.strip().splitlines()[1:]]
    index = int(path.stem.rsplit("_", 1)[1])
    return {index: {"trial": ck.get("trial", len(values)), "values": values,
                    "learner": ck.get("learner"), "counts": ck.get("counts")}}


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


# ==============================================================================================
# Fig. 2: the pendulum
# ==============================================================================================
PENDULUM_HEADER = "controller,experiment,trial,t_up"


def _pendulum_resets(cfg: PendulumConfig, start: int, size: int) -> list:
    # experiment e's start angles: SeedSequence(seed, spawn_key=(e,)); the same for both
    # controllers, so rl and hk see the same sequence of initial states (a paired comparison)
    return [np.random.default_rng(np.random.SeedSequence(cfg.seed, spawn_key=(start + i,)))
            for i in range(size)]


_PENDULUM_ENV_ROW = ("steps", "steps_up", "over_rotated", "penalty_left")


def _pendulum_env_rows(env, i: int) -> dict:
    return {"y": env._y[:, i].copy(), **{k: getattr(env, k)[i].copy() for k in _PENDULUM_ENV_ROW}}


def _set_pendulum_env_row(env, i: int, row: dict) -> None:
    env._y[:, i] = row["y"]
    for k in _PENDULUM_ENV_ROW:
        getattr(env, k)[i] = row[k]


def pendulum_job(cfg: PendulumConfig, controller: str, start: int, size: int, out: str,
                 resume: bool, stop_after_steps: int | None = None) -> str:
    """Run experiments ``start .. start + size - 1`` of one controller as one vectorised batch.

    Returns the CSV part's path. Each experiment's numbers depend only on the configuration, the
    seed and its index (not on ``size``): its start angles, its learner streams and its state are
    its own. The checkpoint holds every row's state separately (with the CSV lines of its finished
    trials), so ``--resume`` continues a run whatever ``batch_size`` it is given.

    ``stop_after_steps`` interrupts the job (``KeyboardInterrupt``) after that many control steps,
    right after a checkpoint; the tests use it to stand in for a killed run.
    """
    from hkrl_edu.pendulum import PendulumSwingUpBatch

    part_path, ckpt_path = _job_part(out, controller, start, size)
    cid = CONTROLLERS.index(controller)
    index = list(range(start, start + size))
    env = PendulumSwingUpBatch(size, cfg.params(), dt=cfg.dt, trial_duration=cfg.trial_duration,
                               penalty_duration=cfg.penalty_duration, theta_limit=cfg.theta_limit)
    learner = cfg.learner(controller, size, seeds=[row_seed(cfg.seed, e, cid) for e in index])
    resets = _pendulum_resets(cfg, start, size)
    # a fresh start for every row; rows with a checkpoint then take their saved state
    trial = np.zeros(size, dtype=int)
    progress = np.zeros(size, dtype=np.int64)  # each row's control steps so far
    lines = [[] for _ in index]
    obs = env.reset(resets)
    learner.start_trial()
    u = learner.step(obs, np.zeros(size), learn=False, learn_probe=False)
    saved = read_row_checkpoints(Path(out) / "parts", controller) if resume else {}
    if any(e in saved for e in index):
        state = learner.get_state()
        rows = [slice_row(state, i) for i in range(size)]
        for i, e in enumerate(index):
            if e in saved:
                row = saved[e]
                rows[i] = row["learner"]
                _set_pendulum_env_row(env, i, row["env"])
                _set_rng_state(resets[i], row["reset_rng"])
                trial[i], u[i], progress[i] = row["trial"], row["u"], row["progress"]
                lines[i] = list(row["lines"])
        learner.set_state(stack_rows(rows))
    if np.all(trial >= cfg.trials):
        _restart_part(part_path, PENDULUM_HEADER, [ln for rl in lines for ln in rl]).close()
        return str(part_path)
    csv = _restart_part(part_path, PENDULUM_HEADER, [ln for rl in lines for ln in rl])

    def checkpoint():
        csv.flush()
        state = learner.get_state()
        write_row_checkpoint(ckpt_path, {
            e: {"progress": int(progress[i]), "trial": int(trial[i]), "u": u[i].copy(),
                "lines": list(lines[i]), "learner": slice_row(state, i),
                "env": _pendulum_env_rows(env, i), "reset_rng": _rng_state(resets[i])}
            for i, e in enumerate(index)})

    steps = 0
    try:
        while np.any(trial < cfg.trials):
            _check_stop()
            obs, r, done, info = env.step(u)
            steps += 1
            progress += 1
            fin = done & (trial < cfg.trials)
            for i in np.flatnonzero(fin):
                line = f"{controller},{start + i},{trial[i] + 1},{info['t_up'][i]:.2f}"
                csv.write(line)
                lines[i].append(line)
            trial[fin] += 1
            obs_new = env.reset(resets, rows=done) if done.any() else None
            u = learner.step(obs, r, learn=True, learn_probe=~info["penalised"],
                             new_trial=done, obs_new=obs_new)
            if steps % cfg.checkpoint_steps == 0:
                checkpoint()
                if stop_after_steps is not None and steps >= stop_after_steps:
                    raise KeyboardInterrupt(f"stopped after {steps} steps (test)")
        checkpoint()
    finally:
        csv.close()
    return str(part_path)


def run_pendulum(cfg: PendulumConfig, out, *, executor=None, workers: int = 1,
                 resume: bool = False, force: bool = False, progress: bool = True) -> dict:
    """Run Fig. 2 as configured; write CSV, JSON and figure to ``out``; return the summary."""
    out = prepare_out(Path(out), resume, force, "pendulum")
    _check_resume_config(out, "pendulum", cfg)
    jobs = [(cfg, c, start, size) for c, start, size in cfg.jobs()]
    t0 = time.time()
    prev_wall = 0.0
    meta_path = out / "pendulum.json"
    if resume and meta_path.exists():
        prev_wall = json.loads(meta_path.read_text()).get("wall_time_s", 0.0)
    total = cfg.experiments * cfg.trials * len(cfg.controllers)
    run_jobs(pendulum_job, [j + (str(out), resume) for j in jobs], out, total,
             executor=executor, workers=workers, progress=progress, desc="pendulum trials")
    csv_path = merge_parts(out, "pendulum", PENDULUM_HEADER, jobs)
    wall = prev_wall + time.time() - t0
    summary = summarise_pendulum(load_csv(csv_path), cfg)
    meta = {"task": "pendulum", "config": _jsonable(dataclasses.asdict(cfg)), "seed": cfg.seed,
            "versions": _versions(), "wall_time_s": wall, "workers": workers,
            "summary": summary, "command": " ".join(sys.argv)}
    atomic_write(meta_path, json.dumps(meta, indent=2).encode())
    from hkrl_edu import plotting

    plotting.plot_pendulum(load_csv(csv_path), out / "pendulum.png", cfg)
    return summary


def summarise_pendulum(data: dict, cfg: PendulumConfig) -> dict:
    """Mean t_up over trial windows with the Student-t 95 % interval over experiments
    (:func:`~hkrl_edu.stats.t_interval`), and trials until ten successes (Doya 2000)."""
    out = {}
    T = data[next(iter(data))].shape[1]
    mid = max(1, T // 2)
    windows = [(1, min(20, T)), (max(1, mid - 19), mid), (max(1, T - 19), T)]
    for c, arr in data.items():
        res = {"windows": {}}
        for lo, hi in windows:
            per_exp = np.nanmean(arr[:, lo - 1:hi], axis=1)
            res["windows"][f"{lo}-{hi}"] = {"mean": float(per_exp.mean()),
                                            "ci95": t_interval(per_exp)}
        succ = arr > cfg.success_t_up
        csum = np.cumsum(succ, axis=1)
        tenth = [int(np.argmax(row >= 10)) + 1 if row[-1] >= 10 else None for row in csum]
        reached = [t for t in tenth if t is not None]
        res["trials_to_10_successes"] = {
            "median": float(np.median(reached)) if reached else None,
            "min": min(reached) if reached else None, "max": max(reached) if reached else None,
            "reached": len(reached), "experiments": len(tenth)}
        res["success_fraction_last20"] = float(succ[:, -20:].mean())
        out[c] = res
    return out


# ==============================================================================================
# Fig. 4: the hexapod
# ==============================================================================================
@dataclass
class HexapodConfig:
    """Fig. 4: hexapod walking.  Defaults: the paper where it speaks (4000 trials x 3 runs, 20 s
    trials, eps_C = 0.1, 15 x 15 per-axis NGnets); our measured choices where it is silent."""

    # -- scale --
    runs: int = 3                  #: independent runs per controller (paper: 3)
    trials: int = 4000             #: trials per run (paper: 4000)
    seed: int = 0                  #: root seed; trial k of run r starts from SeedSequence(seed, (r, k))
    controllers: tuple = ("rl", "hk")  #: which probes to run
    batch_size: int = 5            #: runs per job, one batched learner: speed only, not the results
    checkpoint_trials: int = 5     #: trials between checkpoints
    no_restart: bool = False       #: one continuous run: the robot is never reset between trials
    # -- task --
    trial_duration: float = 20.0   #: trial length (s), paper
    physics_hz: int = 200          #: physics rate (Hz); 4 substeps per control step
    control_hz: int = 50           #: control and learning rate (Hz), dt = 0.02 s as for the pendulum
    # -- actor-critic --
    tau: float = 1.0               #: discount time constant (s)
    sigma0: float = 0.5            #: maximal probe strength (as the pendulum)
    V0: float = 0.0                #: value (m/s x s) at which the probe is full: standing still
    V1: float = 0.3                #: value at which the probe vanishes: about the tripod gait's speed
    eta_A: float = 5.0             #: actor rate (as the pendulum)
    eta_C: float = 1.0 / 12        #: critic rate per axis NGnet (the additive critic sums 12 nets)
    kappa: float | None = None     #: eligibility-trace time constant (s); None = TD(0)
    n_grid: int = 15               #: NGnet centres per dimension (15 x 15 per axis, paper)
    omega_max: float = 1.25 * np.pi  #: NGnet omega range [-5 pi/4, 5 pi/4] (paper)
    width_factor: float = 1.0      #: NGnet widths as a multiple of the grid spacing
    tau_n: float = 0.1             #: correlation time of the coloured noise (s) (rl)
    # -- homeokinetic probe (hk), n = m = 12 --
    eps_C: float = 0.1             #: controller rate (paper, Fig. 4 caption)
    eps_D: float = 0.1             #: model rate (not in the paper; LpzRobots' default)
    c_init: float = 1.0            #: C = c_init I (LpzRobots NStep)
    hk_mode: str = "robust"        #: "robust" (LpzRobots safeguards) or "exact"
    model_input: str = "y"         #: "y" (the probe K(x), Fig. 1): the model then sees sigma
    lambda_R: float = 1e-3         #: regularisation of (R R^T + lambda I)^-1 (robust)
    hk_sensor_noise: float = 0.05  #: std of noise on the HK's sensors; the standing robot is a
                                   #: fixed point that a noise-free controller never leaves
    hk_timing: str = "lpz"         #: dC time indices: "lpz" (g, g', x at z_t) or "paper" (at z_{t-1})

    def __post_init__(self):
        from hkrl_edu._validate import check_int, check_positive

        for name in ("runs", "trials", "batch_size", "checkpoint_trials", "physics_hz",
                     "control_hz"):
            check_int(name, getattr(self, name), lo=1)
        check_int("seed", self.seed, lo=0)
        check_int("n_grid", self.n_grid, lo=2)
        for name in ("trial_duration", "tau", "eta_C", "tau_n", "omega_max", "width_factor"):
            check_positive(name, getattr(self, name))
        self.controllers = _check_controllers(self.controllers)
        if self.hk_timing not in ("lpz", "paper"):
            raise ValueError(f"hk_timing must be 'lpz' or 'paper', got {self.hk_timing!r}")

    def learner(self, controller: str, batch: int = 1, seeds=None) -> Learner:
        """The learners of ``batch`` runs; ``seeds`` their streams (row_seed of runs 0.. by default)."""
        from hkrl_edu.agents import HexapodSensors
        from hkrl_edu.hexapod import AXIS_LIMITS

        grid = Grid.hexapod(AXIS_LIMITS, self.n_grid, self.omega_max, self.width_factor)
        ac = dict(dt=1.0 / self.control_hz, tau=self.tau, eta_A=self.eta_A, eta_C=self.eta_C,
                  sigma0=self.sigma0, V0=self.V0, V1=self.V1, kappa=self.kappa)
        hk = dict(eps_C=self.eps_C, eps_D=self.eps_D, c_init=self.c_init, mode=self.hk_mode,
                  model_input=self.model_input, sensor_noise=self.hk_sensor_noise,
                  timing=self.hk_timing)
        if self.hk_mode == "robust":
            hk["lambda_R"] = self.lambda_R
        if seeds is None:
            seeds = [row_seed(self.seed, r, CONTROLLERS.index(controller)) for r in range(batch)]
        return Learner(controller, grid, HexapodSensors(AXIS_LIMITS), batch, ac=ac,
                       tau_n=self.tau_n, hk=hk, seeds=seeds)

    def env(self):
        from hkrl_edu.hexapod import HexapodEnv

        return HexapodEnv(physics_hz=self.physics_hz, control_hz=self.control_hz,
                          trial_duration=self.trial_duration, no_restart=self.no_restart)

    def jobs(self):
        """(controller, first run, batch size) for every job, so that rl and hk progress together."""
        return [(c, start, size) for start, size in batch_ranges(self.runs, self.batch_size)
                for c in self.controllers]


HEXAPOD_HEADER = "controller,run,trial,mean_speed"


def trial_seed(seed: int, run: int, trial: int) -> int:
    """The reset seed of trial ``trial`` of run ``run`` (the same for both controllers)."""
    return int(np.random.SeedSequence(seed, spawn_key=(run, trial)).generate_state(1)[0])


def _occupancy_cells(grid: Grid):
    """Per dimension (lo, hi - lo, n) of the centres, for :func:`_occupancy_index`."""
    return [(c[..., 0], c[..., -1] - c[..., 0], c.shape[-1]) for c in grid.centres]


def _occupancy_index(x, grid: Grid, cells=None):
    """Index of the nearest grid cell of each axis's (theta, omega), shape (12,).

    ``cells`` is ``_occupancy_cells(grid)``, computed once per run (it is the same every step).
    """
    idx = []
    for d, (lo, span, n) in enumerate(cells or _occupancy_cells(grid)):
        k = np.rint((x[..., d] - lo) / span * (n - 1)).astype(int)
        idx.append(np.minimum(np.maximum(k, 0), n - 1))
    return idx[0] * grid.centres[1].shape[-1] + idx[1]


def occupancy_entropy(counts) -> np.ndarray:
    """Shannon entropy (bits) of each axis's occupancy histogram, counts shape (..., cells)."""
    c = np.asarray(counts, dtype=float)
    p = c / np.maximum(c.sum(-1, keepdims=True), 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = -np.where(p > 0, p * np.log2(p), 0.0).sum(-1)
    return h


def hexapod_job(cfg: HexapodConfig, controller: str, start: int, size: int, out: str,
                resume: bool, stop_after_trials: int | None = None) -> str:
    """Run runs ``start .. start + size - 1`` of one controller as one batched learner.

    Returns the CSV part's path. Each run has its own PyBullet client (one HexapodEnv per run), its
    own learner row and stream, and its trials start from ``env.reset(seed=trial_seed(...))``, which
    is bitwise independent of the env's history: a run's numbers do not depend on the runs it
    shares the batch with, and a resumed run equals an uninterrupted one. Checkpoints, at trial
    boundaries, hold each run's learner row, occupancy counts and CSV lines separately, so a run
    may resume with another ``batch_size``. With ``no_restart`` the robot is never reset, so a
    resume cannot be exact and is refused.
    """
    part_path, ckpt_path = _job_part(out, controller, start, size)
    cid = CONTROLLERS.index(controller)
    runs = list(range(start, start + size))
    learner = cfg.learner(controller, size, seeds=[row_seed(cfg.seed, r, cid) for r in runs])
    grid = learner.ac.grid
    counts = np.zeros((size, 12, grid.size), dtype=np.int64)
    trial = np.zeros(size, dtype=int)  # each run's finished trials
    lines = [[] for _ in runs]
    saved = read_row_checkpoints(Path(out) / "parts", controller) if resume else {}
    if saved and cfg.no_restart and any(r in saved for r in runs):
        raise ValueError("--resume is not possible with --no-restart (the robot's state "
                         "between trials is not checkpointed); start again with --force")
    envs = []
    try:
        envs = [cfg.env() for _ in runs]
        obs = np.stack([env.reset(seed=trial_seed(cfg.seed, r, 0))[0].astype(float)
                        for env, r in zip(envs, runs)])
        learner.start_trial()
        u = learner.step(obs, np.zeros(size), learn=False, learn_probe=False)
        if any(r in saved for r in runs):
            state = learner.get_state()
            rows = [slice_row(state, i) for i in range(size)]
            for i, r in enumerate(runs):
                if r in saved:
                    row = saved[r]
                    rows[i] = row["learner"]
                    trial[i], u[i], counts[i] = row["trial"], row["u"], row["counts"]
                    lines[i] = list(row["lines"])
                    # the trial to continue: u was chosen on its first observation
                    if trial[i] < cfg.trials:
                        envs[i].reset(seed=trial_seed(cfg.seed, r, int(trial[i])))
            learner.set_state(stack_rows(rows))
        csv = _restart_part(part_path, HEXAPOD_HEADER, [ln for rl in lines for ln in rl])
    except BaseException:
        for env in envs:
            env.close()
        raise

    def checkpoint():
        # at a trial boundary: the learner has already chosen each new trial's first command u
        csv.flush()
        state = learner.get_state()
        write_row_checkpoint(ckpt_path, {
            r: {"progress": int(trial[i]), "trial": int(trial[i]), "u": u[i].copy(),
                "lines": list(lines[i]), "learner": slice_row(state, i),
                "counts": counts[i].copy()}
            for i, r in enumerate(runs)})

    idx12 = np.arange(12)
    cells = _occupancy_cells(grid)
    rewards = np.zeros(size)
    done_here = 0
    try:
        while np.any(trial < cfg.trials):
            _check_stop()
            truncated = np.zeros(size, dtype=bool)
            while not truncated.any():
                for i, env in enumerate(envs):
                    o, rewards[i], _, truncated[i], info = env.step(u[i])
                    obs[i] = o
                    if truncated[i]:
                        speed = info["mean_speed"]
                        if trial[i] < cfg.trials:
                            line = f"{controller},{runs[i]},{trial[i] + 1},{speed:.6f}"
                            csv.write(line)
                            lines[i].append(line)
                x = learner.sensors.net_input(obs)
                for i in np.flatnonzero(trial < cfg.trials):
                    counts[i, idx12, _occupancy_index(x[i], grid, cells)] += 1
                new = obs_new = None
                if truncated.any():
                    if not truncated.all():
                        raise RuntimeError("the runs of a batch must end their trials together")
                    trial += 1
                    if not cfg.no_restart:
                        obs_new = np.stack([
                            env.reset(seed=trial_seed(cfg.seed, r, int(k)))[0].astype(float)
                            for env, r, k in zip(envs, runs, trial)])
                        new = np.ones(size, dtype=bool)
                u = learner.step(obs, rewards.copy(), new_trial=new, obs_new=obs_new)
            done_here += 1
            if done_here % cfg.checkpoint_trials == 0 or np.all(trial >= cfg.trials):
                checkpoint()
                if stop_after_trials is not None and done_here >= stop_after_trials:
                    raise KeyboardInterrupt(f"stopped after {done_here} trials (test)")
    finally:
        csv.close()
        for env in envs:
            env.close()
    for i, r in enumerate(runs):
        np.save(Path(out) / "parts" / f"{controller}_{r}.occupancy.npy", counts[i])
    return str(part_path)


def run_hexapod(cfg: HexapodConfig, out, *, executor=None, workers: int = 1, resume: bool = False,
                force: bool = False, progress: bool = True) -> dict:
    """Run Fig. 4 as configured; write CSV, JSON and figure to ``out``; return the summary."""
    out = prepare_out(Path(out), resume, force, "hexapod")
    _check_resume_config(out, "hexapod", cfg)
    jobs = [(cfg, c, start, size) for c, start, size in cfg.jobs()]
    t0 = time.time()
    meta_path = out / "hexapod.json"
    prev = json.loads(meta_path.read_text()) if (resume and meta_path.exists()) else {}
    prev_wall = prev.get("wall_time_s", 0.0)
    machines = _machines_used(prev)
    total = cfg.runs * cfg.trials * len(cfg.controllers)
    last = [0.0]

    def record_wall(every: float = 60.0):
        # the wall time so far, also while running (a killed run keeps it), so --resume adds up
        now = time.time()
        if now - last[0] < every:
            return
        last[0] = now
        meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
        meta.update({"task": "hexapod", "config": _jsonable(dataclasses.asdict(cfg)),
                     "seed": cfg.seed, "versions": _versions(),
                     "wall_time_s": prev_wall + now - t0, "workers": workers,
                     "machines": machines, "command": " ".join(sys.argv)})
        atomic_write(meta_path, json.dumps(meta, indent=2).encode())

    try:
        run_jobs(hexapod_job, [j + (str(out), resume) for j in jobs], out, total,
                 executor=executor, workers=workers, progress=progress, desc="hexapod trials",
                 on_poll=record_wall)
    finally:
        record_wall(every=0.0)
    csv_path = merge_parts(out, "hexapod", HEXAPOD_HEADER, jobs)
    data = load_csv(csv_path)
    summary = summarise_hexapod(data)
    coverage = {}
    for c in cfg.controllers:
        for r in range(cfg.runs):
            f = out / "parts" / f"{c}_{r}.occupancy.npy"
            if not f.exists():
                continue
            h = occupancy_entropy(np.load(f))
            coverage.setdefault(c, []).append([float(v) for v in h])
    meta = json.loads(meta_path.read_text())
    meta.update({"summary": summary, "occupancy_entropy_bits": coverage})
    atomic_write(meta_path, json.dumps(meta, indent=2).encode())
    from hkrl_edu import plotting

    plotting.plot_hexapod(data, out / "hexapod.png")
    return summary


def _machines_used(prev: dict) -> list:
    """The machines (CPU, numpy SIMD) of a run's sessions so far, this one last; warns when this
    session's differs from the last one's (the run goes on validly, but not bitwise as it would
    have on the first machine)."""
    machines = list(prev.get("machines") or [])
    if not machines and "versions" in prev:  # metadata written before machines were recorded
        v = prev["versions"]
        machines = [{"cpu": v.get("cpu", "unrecorded"), "numpy_simd": v.get("numpy_simd"),
                     "platform": v.get("platform")}]
    here = dict(_machine(), platform=platform.platform())
    key = ("cpu", "numpy_simd")  # not the platform string: a kernel update changes no result
    last = machines[-1] if machines else None
    changed = last is None or any(last.get(k) != here[k] for k in key)
    if changed and last is not None and last.get("cpu") != "unrecorded":
        import warnings

        warnings.warn(f"resuming on another machine ({here['cpu']}, numpy SIMD "
                      f"{here['numpy_simd']}) than the last session's ({machines[-1]['cpu']}, "
                      f"{machines[-1]['numpy_simd']}): the run continues from its checkpoints, "
                      "but its numbers will not be bitwise those of a run on one machine",
                      RuntimeWarning, stacklevel=3)
    if changed:
        machines.append(here)
    return machines


def summarise_hexapod(data: dict) -> dict:
    """Mean speed over runs in the first, middle and last 200-trial windows, with each run's mean.

    ``ci95`` is the half-width of the Student-t 95 % interval of the mean over runs
    (:func:`t_interval`).
    """
    out = {}
    T = data[next(iter(data))].shape[1]
    w = min(200, T)
    mid = max(w, T // 2)
    windows = [(1, w), (mid - w + 1, mid), (T - w + 1, T)]
    for c, arr in data.items():
        res = {"windows": {}}
        for lo, hi in windows:
            per_run = np.nanmean(arr[:, lo - 1:hi], axis=1)
            res["windows"][f"{lo}-{hi}"] = {"mean": float(per_run.mean()),
                                            "ci95": t_interval(per_run),
                                            "per_run": [float(v) for v in per_run]}
        out[c] = res
    if {"rl", "hk"} <= set(out) and min(len(data["rl"]), len(data["hk"])) >= 2:
        # the pre-registered test (docs/results.md, "Analysis plan"), on the hk entry
        out["hk"]["test"] = {
            w: fig4_test({c: out[c]["windows"][w]["per_run"] for c in ("rl", "hk")})
            for w in out["hk"]["windows"]}
    return out


# ==============================================================================================
# command line
# ==============================================================================================
def _controllers(arg: str) -> tuple:
    return CONTROLLERS if arg == "both" else (arg,)


def cli_pendulum(args) -> int:
    base = dict(experiments=args.experiments, trials=args.trials, seed=args.seed,
                controllers=_controllers(args.controller))
    cfg = config_from_overrides(PendulumConfig, base, args.set)
    summary = run_pendulum(cfg, args.out, workers=args.workers, resume=args.resume,
                           force=args.force, progress=not args.no_progress)
    _print_summary("pendulum", summary, "t_up (s)")
    print(f"wrote {args.out}/pendulum.csv, pendulum.png, pendulum.json")
    return 0


def _print_summary(task: str, summary: dict, unit: str) -> None:
    for c, res in summary.items():
        cells = ", ".join(f"trials {w}: {fmt_interval(v['mean'], v['ci95'])}"
                          for w, v in res["windows"].items())
        print(f"{task} {c}: mean {unit} {cells}")
        if "trials_to_10_successes" in res:
            t = res["trials_to_10_successes"]
            if t["reached"]:
                print(f"  trials to ten successes: median {t['median']} "
                      f"[{t['min']}-{t['max']}], {t['reached']}/{t['experiments']} reached")
            else:
                print(f"  trials to ten successes: median n/a, 0/{t['experiments']} reached")
        if "test" in res:
            for w, tst in res["test"].items():
                mw, ratio = tst["mann_whitney"], tst["ratio_of_means"]
                print(f"  trials {w}: Mann-Whitney hk > rl U = {mw['U']:.1f}, p = {mw['p']:.4f} "
                      f"(n = {mw['n_hk']} + {mw['n_rl']}); ratio of means {ratio['ratio']:.2f} "
                      f"[{ratio['ci95'][0]:.2f}, {ratio['ci95'][1]:.2f}]; "
                      f"{tst['hk_above_best_rl']}/{tst['n_hk']} hk runs above the best rl run")


def cli_hexapod(args) -> int:
    base = dict(runs=args.runs, trials=args.trials, seed=args.seed,
                controllers=_controllers(args.controller), no_restart=args.no_restart)
    cfg = config_from_overrides(HexapodConfig, base, args.set)
    summary = run_hexapod(cfg, args.out, workers=args.workers, resume=args.resume,
                          force=args.force, progress=not args.no_progress)
    _print_summary("hexapod", summary, "speed (m/s)")
    print(f"wrote {args.out}/hexapod.csv, hexapod.png, hexapod.json")
    return 0


def cli_quickstart(args) -> int:
    out = Path(args.out)
    t0 = time.time()
    print("Fig. 2 (classroom scale): pendulum swing-up, 10 experiments x 60 trials per controller")
    resume, force = getattr(args, "resume", False), getattr(args, "force", False)
    if out.exists() and any(out.iterdir()) and not (resume or force):
        raise ValueError(f"--out {out} already holds results; pass --resume to continue them or "
                         "--force to overwrite them")
    cfg = PendulumConfig(experiments=10, trials=60, seed=args.seed, batch_size=10)
    summary = run_pendulum(cfg, out / "pendulum", workers=args.workers, resume=resume,
                           force=force, progress=not args.no_progress)
    _print_summary("pendulum", summary, "t_up (s)")
    print("Fig. 4 (classroom scale): hexapod walking, 1 run x 6 trials of 10 s per controller")
    hcfg = HexapodConfig(runs=1, trials=6, trial_duration=10.0, seed=args.seed)
    hsummary = run_hexapod(hcfg, out / "hexapod", workers=args.workers, resume=resume,
                           force=force, progress=not args.no_progress)
    _print_summary("hexapod", hsummary, "speed (m/s)")
    print(f"quickstart done in {time.time() - t0:.0f} s; figures in {out}")
    return 0
