"""Fig. 4: the hexapod walking task, rl against hk (the paper's Section 4 and its Fig. 4)."""

from __future__ import annotations

import json
import platform
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from hkrl_edu._streams import row_seed
from hkrl_edu.actor_critic import ActorCriticParams
from hkrl_edu.agents import CONTROLLERS, Learner
from hkrl_edu.experiments.checkpoints import (
    Checkpoints,
    TrialRows,
    read_row_checkpoints,
    restore_rows,
)
from hkrl_edu.experiments.config import RunConfig
from hkrl_edu.experiments.runner import (
    _check_resume_config,
    _check_stop,
    _job_part,
    _restart_part,
    _versions,
    atomic_write,
    batch_ranges,
    extra_simd,
    load_csv,
    machine_info,
    merge_parts,
    prepare_out,
    run_jobs,
)
from hkrl_edu.experiments.stats import fig4_test, occupancy_entropy, t_interval
from hkrl_edu.hk_controller import HomeokineticParams
from hkrl_edu.loop import first_command, run
from hkrl_edu.ngnet import Grid

__all__ = ["SCALES", "HexapodConfig", "hexapod_job", "run_hexapod", "summarise_hexapod", "trial_seed",
           "HEXAPOD_HEADER"]


@dataclass
class HexapodConfig(RunConfig):
    """Fig. 4: hexapod walking.  Defaults: the paper where it speaks (4000 trials x 3 runs, 20 s
    trials, eps_C = 0.1, 15 x 15 per-axis NGnets); our measured choices where it is silent.

    The learners' parameters: ``ac`` with the value scale of walking (V0 = 0 standing still,
    V1 = 0.3 about the tripod gait's speed) and the critic rate per axis NGnet (1/12: the
    additive critic sums 12 nets); ``ac.dt`` is the control step, 1 / 50 Hz.  ``hk`` feeds the
    model the probe (``model_input = "y"``, Fig. 1) and adds sensor noise 0.05: the standing robot
    is a fixed point that a noise-free controller never leaves.
    """

    # -- scale --
    runs: int = 3                  #: independent runs per controller (paper: 3)
    trials: int = 4000             #: trials per run (paper: 4000)
    batch_size: int = 5            #: runs per job, one batched learner: speed only, not the results
    checkpoint_trials: int = 5     #: trials between checkpoints
    no_restart: bool = False       #: one continuous run: the robot is never reset between trials
    # -- task --
    physics_hz: int = 400          #: physics rate (Hz): the converged step (2.5 ms, 8 substeps per control step)
    knee_c: float = 0.02           #: knee damping (N m s/rad), the env's default; a variant's knob
    omega_max: float = 1.25 * np.pi  #: NGnet omega range [-5 pi/4, 5 pi/4] (rad/s; paper)
    # -- the learners --
    ac: ActorCriticParams = field(default_factory=lambda: ActorCriticParams(
        V0=0.0, V1=0.3, eta_C=1.0 / 12))  #: the actor-critic's; the control step is ac.dt
    hk: HomeokineticParams = field(default_factory=lambda: HomeokineticParams(
        model_input="y", sensor_noise=0.05))  #: the probe's, n = m = 12

    #: the presets: the paper's protocol (the defaults) and the classroom's 1 run x 300 trials of
    #: 10 s at the default physics, the cheapest protocol that orders the two learners as the
    #: decisive run ends (docs/results.md, "Fig. 4, the whole claim", plan section 4)
    SCALES: ClassVar[dict] = {"paper": {},
                              "classroom": dict(runs=1, trials=300, trial_duration=10.0)}

    def __post_init__(self):
        from hkrl_edu._validate import check_int

        super().__post_init__()
        for name in ("runs", "checkpoint_trials", "physics_hz"):
            check_int(name, getattr(self, name), lo=1)
        hz = 1.0 / self.ac.dt
        if abs(hz - round(hz)) > 1e-9 * hz:
            raise ValueError(f"ac.dt must be 1 / (a whole control rate in Hz), got {self.ac.dt}")

    @property
    def control_hz(self) -> int:
        """The control and learning rate (Hz): 1 / ``ac.dt``."""
        return int(round(1.0 / self.ac.dt))

    def learner(self, controller: str, batch: int = 1, seeds=None) -> Learner:
        """The learners of ``batch`` runs; ``seeds`` their streams (row_seed of runs 0.. by default)."""
        from hkrl_edu.agents import HexapodSensors
        from hkrl_edu.hexapod import AXIS_LIMITS

        grid = Grid.hexapod(AXIS_LIMITS, self.n_grid, self.omega_max, self.width_factor)
        if seeds is None:
            seeds = [row_seed(self.seed, r, CONTROLLERS.index(controller)) for r in range(batch)]
        return Learner(controller, grid, HexapodSensors(AXIS_LIMITS), batch, ac=self.ac,
                       tau_n=self.tau_n, hk=self.hk, seeds=seeds)

    def env(self):
        from hkrl_edu.hexapod import HexapodEnv

        return HexapodEnv(physics_hz=self.physics_hz, control_hz=self.control_hz,
                          trial_duration=self.trial_duration, no_restart=self.no_restart,
                          knee_c=self.knee_c)

    def batch_env(self, runs: list):
        """The runs ``runs`` as one batched env: one HexapodEnv each, trial k of run r starting
        from ``trial_seed(seed, r, k)``."""
        from hkrl_edu.hexapod_batch import HexapodBatch

        return HexapodBatch([self.env() for _ in runs],
                            lambda i, k: trial_seed(self.seed, runs[i], k))

    def jobs(self):
        """(controller, first run, batch size) for every job, in the order they are started.

        Batch by batch, so that rl and hk progress together, and within a batch the slower
        controller first (hk: its learner costs more per step, docs/benchmarks.md): the longest
        jobs start first and the workers end together. The order changes no number.
        """
        slow_first = sorted(self.controllers, key=lambda c: c != "hk")
        return [(c, start, size) for start, size in batch_ranges(self.runs, self.batch_size)
                for c in slow_first]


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


def hexapod_job(cfg: HexapodConfig, controller: str, start: int, size: int, out: str,
                resume: bool, stop_after_trials: int | None = None) -> str:
    """Run runs ``start .. start + size - 1`` of one controller as one batched learner.

    Returns the CSV part's path. Each run has its own PyBullet client (one HexapodEnv per run), its
    own learner row and stream, and its trials start from ``env.reset(seed=trial_seed(...))``, which
    is bitwise independent of the env's history: a run's numbers do not depend on the runs it
    shares the batch with, and a resumed run equals an uninterrupted one. Checkpoints, at trial
    boundaries, hold each run's learner row and occupancy counts separately (its finished trials
    are its lines in the CSV part), so a run may resume with another ``batch_size``. With
    ``no_restart`` the robot is never reset, so a resume cannot be exact and is refused.

    ``stop_after_trials`` interrupts the job (``KeyboardInterrupt``) right after the checkpoint
    at or past that many trials (the tests' stand-in for a killed run).
    """
    part_path, ckpt_path = _job_part(out, controller, start, size)
    cid = CONTROLLERS.index(controller)
    runs = list(range(start, start + size))
    learner = cfg.learner(controller, size, seeds=[row_seed(cfg.seed, r, cid) for r in runs])
    saved = read_row_checkpoints(Path(out) / "parts", controller) if resume else {}
    if saved and cfg.no_restart and any(r in saved for r in runs):
        raise ValueError("--resume is not possible with --no-restart (the robot's state "
                         "between trials is not checkpointed); start again with --force")
    env = cfg.batch_env(runs)
    counts = np.zeros((size, 12, learner.ac.grid.size), dtype=np.int64)
    trial = np.zeros(size, dtype=np.int64)  # each run's finished trials
    try:
        u = first_command(env, learner)

        def restore(i, row):
            trial[i], u[i], counts[i] = row["trial"], row["u"], row["counts"]
            if trial[i] < cfg.trials:  # the trial to continue: u was chosen on its start
                env.next_trial[i] = trial[i]
                env.reset(rows=[i])

        lines = restore_rows(learner, saved, runs, restore)
        csv = _restart_part(part_path, HEXAPOD_HEADER, [ln for rl in lines for ln in rl])
        try:
            # at a trial boundary the learner has already chosen each new trial's first command u
            checkpoints = Checkpoints(ckpt_path, csv, learner, runs, lambda i: {
                "progress": int(trial[i]), "trial": int(trial[i]), "u": u[i].copy(),
                "counts": counts[i].copy()}, every=cfg.checkpoint_trials, unit="trials",
                budget=cfg.trials, stop_after=stop_after_trials)

            def keep(state):  # what the checkpoints read: each run's trials and next command
                trial[:], u[:] = state.trial, state.u

            run(env, learner, cfg.trials, u=u, trial=trial, check=_check_stop, callbacks=[
                Occupancy(learner, counts), TrialRows(csv, lines, controller, runs, "mean_speed",
                                                      ".6f"), keep, checkpoints])
        finally:
            csv.close()
    finally:
        env.close()
    for i, r in enumerate(runs):
        np.save(Path(out) / "parts" / f"{controller}_{r}.occupancy.npy", counts[i])
    return str(part_path)


class Occupancy:
    """Callback: the visits of each axis's (theta, omega) grid cells, per run, within the budget."""

    def __init__(self, learner: Learner, counts: np.ndarray):
        self.learner, self.counts = learner, counts
        self.grid = learner.ac.grid
        self.cells = _occupancy_cells(self.grid)
        self.axes = np.arange(counts.shape[1])

    def __call__(self, state) -> None:
        x = self.learner.sensors.net_input(state.obs)
        for i in np.flatnonzero(state.counted):
            self.counts[i, self.axes, _occupancy_index(x[i], self.grid, self.cells)] += 1


def run_hexapod(cfg: HexapodConfig, out, *, executor=None, workers: int = 1, resume: bool = False,
                force: bool = False, progress: bool = True, plot_window: int = 50) -> dict:
    """Run Fig. 4 as configured; write CSV, JSON and figure to ``out``; return the summary.
    ``plot_window``: the trials of the figure's moving average (the quickstart's is the classroom
    study's 25, so that its last point is the mean the quickstart's note compares)."""
    # everything a job builds, built once first: a value the env or a learner refuses is refused
    # before the results folder is touched
    cfg.env().close()
    for c in cfg.controllers:
        cfg.learner(c, 1)
    out = prepare_out(Path(out), resume, force, "hexapod")
    if resume:  # every checkpoint read once first: a damaged one is named before anything runs
        for c in cfg.controllers:
            read_row_checkpoints(out / "parts", c)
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
        meta.update({"task": "hexapod", "config": cfg.to_dict(),
                     "seed": cfg.seed, "versions": _versions(),
                     "wall_time_s": prev_wall + now - t0, "workers": workers,
                     "machines": machines, "command": " ".join(sys.argv)})
        atomic_write(meta_path, json.dumps(meta, indent=2).encode())

    try:
        run_jobs(hexapod_job, [j + (str(out), resume) for j in jobs], out, total,
                 executor=executor, workers=workers, progress=progress,
                 desc=f"hexapod trials, {' + '.join(cfg.controllers)} together",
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

    plotting.plot_hexapod(data, out / "hexapod.png", window=plot_window, cfg=cfg)
    return summary


def _machines_used(prev: dict) -> list:
    """The machines (CPU, numpy SIMD) of a run's sessions so far, this one last; warns when this
    session's differs from the last one's (the run goes on validly, but not bitwise as it would
    have on the first machine)."""
    machines = list(prev.get("machines") or [])
    here = dict(machine_info(), platform=platform.platform())
    key = ("cpu", "numpy_simd")  # not the platform string: a kernel update changes no result
    last = machines[-1] if machines else None
    changed = last is None or any(last.get(k) != here[k] for k in key)
    if changed and last is not None:
        import warnings

        extra = extra_simd(last, here)
        hint = ""
        if extra:
            hint = (f"; this CPU only adds SIMD extensions, so restarting with "
                    f"NPY_DISABLE_CPU_FEATURES=\"{' '.join(extra)}\" set would keep the bits")
        warnings.warn(f"resuming on another machine ({here['cpu']}, numpy SIMD "
                      f"{here['numpy_simd']}) than the last session's ({last['cpu']}, "
                      f"{last['numpy_simd']}): the run continues from its checkpoints, "
                      f"but its numbers will not be bitwise those of a run on one machine{hint}",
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


#: The presets of HexapodConfig (:meth:`~hkrl_edu.experiments.config.RunConfig.at_scale`).
SCALES = HexapodConfig.SCALES
