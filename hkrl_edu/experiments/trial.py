"""One trial of a batch of envs driven by one batched learner: the loop the benchmarks share.

:func:`run_trial` steps R environments (one PyBullet client each, for the hexapod) with one
:class:`~hkrl_edu.agents.Learner` of R rows until their trial ends, in the order the Fig. 4 job
uses: every env steps on its row's command, then the learner learns from the R transitions and
chooses the next commands. ``benchmarks/probe_anatomy.py`` (the gait of a learned policy) and
``benchmarks/bench_learners.py`` (the learner's overhead on the env) and the Fig. 4 job itself
run their trials with it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["RECORDS", "TrialResult", "run_trial"]

#: What :func:`run_trial` can record at each control step, as arrays (steps, R, ...):
#: ``u`` the command applied, ``actor`` A(x) (Eq. 1), ``probe`` the probe n or K(x), ``sigma`` the
#: probe strength (Eq. sigma), all three those the command was made of; ``obs`` the observation
#: reached and ``reward`` the reward for reaching it.
RECORDS = ("u", "actor", "probe", "sigma", "obs", "reward")


@dataclass
class TrialResult:
    """What :func:`run_trial` returns."""

    speed: np.ndarray   #: (R,) each env's ``info["mean_speed"]`` at the trial's end (NaN if absent)
    steps: int          #: control steps taken
    records: dict = field(default_factory=dict)  #: name -> array (steps, R, ...), the names asked
    u: np.ndarray | None = None  #: the next trial's first command (with ``next_seeds``)


def run_trial(envs, learner, seeds=None, *, learn: bool = True, record=(), u=None,
              next_seeds=None, restart: bool = True, on_step=None,
              max_steps: int | None = None) -> TrialResult:
    """Run one trial of the envs ``envs`` with the batched ``learner`` (one row per env).

    Parameters
    ----------
    envs : sequence of R Gymnasium-style envs
        ``step(action) -> (obs, reward, terminated, truncated, info)``; the trial ends when they
        truncate, all at the same step (a RuntimeError otherwise).
    learner : Learner
        R rows, one per env.
    seeds : sequence of R int, optional
        With ``u`` None: env i starts with ``reset(seed=seeds[i])``, the learner's histories are
        cleared (``start_trial``) and the first command is chosen without learning.
    learn : bool
        Whether the learner (actor-critic and probe) learns from the trial's transitions.
    record : iterable of names from :data:`RECORDS`
        Per-step quantities to return in ``records``.
    u : ndarray (R, m), optional
        The trial's first command, already chosen on the envs' current state (a run that goes on
        from trial to trial): nothing is reset at the start.
    next_seeds : sequence of R int, optional
        At the trial's end reset env i with ``seeds=next_seeds[i]`` and let the learner's last
        step start the new trials there (``new_trial``, ``obs_new``): it learns from the last
        transition and returns the next trial's first command in ``u``.
    restart : bool, default True
        With ``next_seeds``: whether the learner starts new trials there. False for a run without
        restarts (``no_restart``), whose envs keep the robot and only open a new window.
    on_step : callable, optional
        ``on_step(obs)`` after every control step, on the (R, obs_dim) observations reached.
    max_steps : int, optional
        Stop after this many control steps if the trial has not ended.

    Returns
    -------
    TrialResult
    """
    unknown = set(record) - set(RECORDS)
    if unknown:
        raise ValueError(f"record must name some of {RECORDS}, got {sorted(unknown)}")
    R = len(envs)
    if u is None:
        obs = np.stack([env.reset(seed=s)[0].astype(float) for env, s in zip(envs, seeds)])
        learner.start_trial()
        u = learner.step(obs, np.zeros(R), learn=False, learn_probe=False)
    else:
        obs = np.zeros((R,) + envs[0].observation_space.shape)
    rec = {name: [] for name in record}
    rewards, speed, truncated, steps = np.zeros(R), np.full(R, np.nan), np.zeros(R, bool), 0
    while not truncated.any() and (max_steps is None or steps < max_steps):
        _record_command(rec, learner.ac, u)
        for i, env in enumerate(envs):
            o, rewards[i], _, truncated[i], info = env.step(u[i])
            obs[i] = o
            if truncated[i]:
                speed[i] = info.get("mean_speed", np.nan)
        steps += 1
        for name, value in (("obs", obs), ("reward", rewards)):
            if name in rec:
                rec[name].append(value.copy())
        if on_step is not None:
            on_step(obs)
        if truncated.any() and not truncated.all():
            raise RuntimeError("the envs of a batch must end their trials together")
        if truncated.any() and next_seeds is not None:
            obs_new = np.stack([env.reset(seed=s)[0].astype(float)
                                for env, s in zip(envs, next_seeds)])
            new = np.ones(R, dtype=bool) if restart else None
        else:
            new = obs_new = None
        u = learner.step(obs, rewards.copy(), learn=learn, learn_probe=learn, new_trial=new,
                         obs_new=obs_new)
    return TrialResult(speed=speed, steps=steps,
                       records={k: np.array(v) for k, v in rec.items()},
                       u=u if next_seeds is not None else None)


def _record_command(rec: dict, ac, u) -> None:
    """Append to ``rec`` what the command ``u`` was made of (the names ``rec`` asks for)."""
    for name, value in (("u", u), ("probe", ac.p_prev)):
        if name in rec:
            rec[name].append(np.array(value))
    for name, fn, arg in (("actor", ac.actor, ac.b_prev), ("sigma", ac.sigma, ac.V_prev)):
        if name in rec:
            rec[name].append(fn(arg))
