"""Fig. 2: the pendulum swing-up, rl against hk (the paper's Section 4 and its Fig. 2 caption)."""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from hkrl_edu._streams import row_seed
from hkrl_edu.actor_critic import ActorCriticParams
from hkrl_edu.agents import CONTROLLERS, Learner, PendulumSensors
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
    _rng_state,
    _set_rng_state,
    _versions,
    atomic_write,
    batch_ranges,
    load_csv,
    merge_parts,
    prepare_out,
    run_jobs,
)
from hkrl_edu.experiments.stats import t_interval
from hkrl_edu.hk_controller import HomeokineticParams
from hkrl_edu.loop import first_command, run
from hkrl_edu.ngnet import Grid

__all__ = ["SCALES", "PendulumConfig", "pendulum_job", "run_pendulum", "summarise_pendulum",
           "PENDULUM_HEADER"]


@dataclass
class PendulumConfig(RunConfig):
    """Fig. 2: pendulum swing-up.  Defaults: the paper's caption; Doya (2000) where it is silent.

    The learners' parameters are ``ac`` (the paper's probe schedule and Doya's rates are
    :class:`~hkrl_edu.actor_critic.ActorCriticParams`' defaults; ``ac.dt`` is the control step)
    and ``hk`` (``eps_C = 0.01``, the paper's Fig. 2 caption; the rest
    :class:`~hkrl_edu.hk_params.HomeokineticParams`' defaults).
    """

    # -- scale --
    experiments: int = 50          #: independent experiments per controller (paper: 50)
    trials: int = 400              #: trials per experiment (paper: 400)
    batch_size: int = 50           #: experiments per vectorised job: speed only, not the results
    checkpoint_steps: int = 2000   #: control steps between checkpoints
    # -- task (paper Fig. 2 caption; Doya 2000) --
    m: float = 1.0                 #: pendulum mass (kg)
    g: float = 9.8                 #: gravitational acceleration (m/s^2), the paper's gamma
    l: float = 1.0                 #: length (m)
    mu: float = 0.01               #: friction coefficient (N m s)
    u_max: float = 5.0             #: torque limit (N m), < m g l
    penalty_duration: float = 1.0  #: reward -1 for this long after over-rotation (s)
    theta_limit: float = 5 * np.pi  #: over-rotation threshold on the unwrapped angle (rad)
    success_t_up: float = 10.0     #: a trial with t_up above this is a success (s; Doya 2000)
    hk_omega_scale: float = 2 * np.pi  #: the homeokinetic probe sees omega / hk_omega_scale (rad/s)
    # -- the learners --
    ac: ActorCriticParams = field(default_factory=ActorCriticParams)  #: the actor-critic's
    hk: HomeokineticParams = field(
        default_factory=lambda: HomeokineticParams(eps_C=0.01))  #: the probe's; eps_C of Fig. 2

    #: the presets: the paper's protocol (the defaults) and the classroom's 10 experiments x 60
    #: trials, RL's fast rise and the combined controller's slow start (about a minute on 2 cores)
    SCALES: ClassVar[dict] = {"paper": {}, "classroom": dict(experiments=10, trials=60, batch_size=10)}

    def __post_init__(self):
        from hkrl_edu._validate import check_int, check_positive

        super().__post_init__()
        for name in ("experiments", "checkpoint_steps"):
            check_int(name, getattr(self, name), lo=1)
        for name in ("m", "g", "l", "u_max", "theta_limit", "hk_omega_scale"):
            check_positive(name, getattr(self, name))

    @property
    def dt(self) -> float:
        """The control and learning step (s): ``ac.dt``."""
        return self.ac.dt

    # -- builders --
    def params(self):
        from hkrl_edu.pendulum import PendulumParams

        return PendulumParams(m=self.m, g=self.g, l=self.l, mu=self.mu, u_max=self.u_max)

    def learner(self, controller: str, batch: int, seeds=None) -> Learner:
        """The learners of ``batch`` experiments; ``seeds`` their streams (row_seed by default)."""
        if seeds is None:
            seeds = [row_seed(self.seed, e, CONTROLLERS.index(controller)) for e in range(batch)]
        grid = Grid.pendulum(self.n_grid, self.omega_max, self.width_factor)
        return Learner(controller, grid, PendulumSensors(self.hk_omega_scale), batch, ac=self.ac,
                       tau_n=self.tau_n, hk=self.hk, seeds=seeds)

    def batch_env(self, start: int, size: int):
        """Experiments ``start .. start + size - 1`` as one batched env; experiment e's start
        angles come from SeedSequence(seed, spawn_key=(e,)), the same for both controllers, so rl
        and hk see the same sequence of initial states (a paired comparison)."""
        from hkrl_edu.pendulum_batch import PendulumSwingUpBatch

        starts = [np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(start + i,)))
                  for i in range(size)]
        return PendulumSwingUpBatch(size, self.params(), dt=self.dt,
                                    trial_duration=self.trial_duration,
                                    penalty_duration=self.penalty_duration,
                                    theta_limit=self.theta_limit, starts=starts)

    def jobs(self):
        """(controller, first experiment, batch size) for every job."""
        return [(c, start, size) for c in self.controllers
                for start, size in batch_ranges(self.experiments, self.batch_size)]



PENDULUM_HEADER = "controller,experiment,trial,t_up"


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
    its own. The checkpoint holds every row's state separately (its finished trials are its lines
    in the CSV part), so ``--resume`` continues a run whatever ``batch_size`` it is given.

    ``stop_after_steps`` interrupts the job (``KeyboardInterrupt``) after that many control steps,
    right after a checkpoint; the tests use it to stand in for a killed run.
    """
    part_path, ckpt_path = _job_part(out, controller, start, size)
    cid = CONTROLLERS.index(controller)
    index = list(range(start, start + size))
    env = cfg.batch_env(start, size)
    learner = cfg.learner(controller, size, seeds=[row_seed(cfg.seed, e, cid) for e in index])
    # a fresh start for every row; rows with a checkpoint then take their saved state
    trial = np.zeros(size, dtype=np.int64)
    progress = np.zeros(size, dtype=np.int64)  # each row's control steps so far
    u = first_command(env, learner)

    def restore(i, row):
        _set_pendulum_env_row(env, i, row["env"])
        _set_rng_state(env.starts[i], row["reset_rng"])
        trial[i], u[i], progress[i] = row["trial"], row["u"], row["progress"]

    saved = read_row_checkpoints(Path(out) / "parts", controller) if resume else {}
    lines = restore_rows(learner, saved, index, restore)
    csv = _restart_part(part_path, PENDULUM_HEADER, [ln for rl in lines for ln in rl])
    try:
        checkpoints = Checkpoints(ckpt_path, csv, learner, index, lambda i: {
            "progress": int(progress[i]), "trial": int(trial[i]), "u": u[i].copy(),
            "env": _pendulum_env_rows(env, i), "reset_rng": _rng_state(env.starts[i])},
            every=cfg.checkpoint_steps, unit="steps", budget=cfg.trials,
            stop_after=stop_after_steps)

        def keep(state):  # what the checkpoints read: each row's steps, trials, next command
            progress[:] += 1
            trial[:], u[:] = state.trial, state.u

        run(env, learner, cfg.trials, u=u, trial=trial, check=_check_stop, callbacks=[
            TrialRows(csv, lines, controller, index, "t_up", ".2f"), keep, checkpoints])
    finally:
        csv.close()
    return str(part_path)


def run_pendulum(cfg: PendulumConfig, out, *, executor=None, workers: int = 1,
                 resume: bool = False, force: bool = False, progress: bool = True) -> dict:
    """Run Fig. 2 as configured; write CSV, JSON and figure to ``out``; return the summary."""
    # everything a job builds, built once first: a value the task or a learner refuses is refused
    # before the results folder is touched
    cfg.batch_env(0, 1)
    for c in cfg.controllers:
        cfg.learner(c, 1)
    out = prepare_out(Path(out), resume, force, "pendulum")
    if resume:  # every checkpoint read once first: a damaged one is named before anything runs
        for c in cfg.controllers:
            read_row_checkpoints(out / "parts", c)
    _check_resume_config(out, "pendulum", cfg)
    jobs = [(cfg, c, start, size) for c, start, size in cfg.jobs()]
    t0 = time.time()
    prev_wall = 0.0
    meta_path = out / "pendulum.json"
    if resume and meta_path.exists():
        prev_wall = json.loads(meta_path.read_text()).get("wall_time_s", 0.0)
    total = cfg.experiments * cfg.trials * len(cfg.controllers)
    run_jobs(pendulum_job, [j + (str(out), resume) for j in jobs], out, total,
             executor=executor, workers=workers, progress=progress,
             desc=f"pendulum trials, {' + '.join(cfg.controllers)} together")
    csv_path = merge_parts(out, "pendulum", PENDULUM_HEADER, jobs)
    wall = prev_wall + time.time() - t0
    summary = summarise_pendulum(load_csv(csv_path), cfg)
    meta = {"task": "pendulum", "config": cfg.to_dict(), "seed": cfg.seed,
            "versions": _versions(), "wall_time_s": wall, "workers": workers,
            "summary": summary, "command": " ".join(sys.argv)}
    atomic_write(meta_path, json.dumps(meta, indent=2).encode())
    from hkrl_edu import plotting

    plotting.plot_pendulum(load_csv(csv_path), out / "pendulum.png", cfg)
    return summary


def summarise_pendulum(data: dict, cfg: PendulumConfig) -> dict:
    """Mean t_up over trial windows with the Student-t 95 % interval over experiments
    (:func:`~hkrl_edu.experiments.stats.t_interval`), and trials until ten successes (Doya 2000)."""
    out = {}
    T = data[next(iter(data))].shape[1]
    # the first, middle and last of the figure's blocks (20 trials; T // 10 for a short run)
    b = 20 if T >= 40 else max(1, T // 10)
    nb = T // b
    k = max(1, nb // 2)
    windows = list(dict.fromkeys([(1, b), ((k - 1) * b + 1, k * b), ((nb - 1) * b + 1, nb * b)]))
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


#: The presets of PendulumConfig (:meth:`~hkrl_edu.experiments.config.RunConfig.at_scale`).
SCALES = PendulumConfig.SCALES
