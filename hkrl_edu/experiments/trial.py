"""One trial of a batch of envs driven by one batched learner: the loop the benchmarks share.

:func:`run_trial` steps R environments (one PyBullet client each, for the hexapod) with one
:class:`~hkrl_edu.agents.Learner` of R rows until their trial ends, in the order the Fig. 4 job
uses: every env steps on its row's command, then the learner learns from the R transitions and
chooses the next commands. ``analysis/probe_anatomy.py`` (the gait of a learned policy) and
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
    from hkrl_edu.hexapod_batch import HexapodBatch
    from hkrl_edu.loop import first_command, run

    env = HexapodBatch(envs, lambda i, k: seeds[i] if k == 0 else next_seeds[i])
    env.restarts = env.restarts and restart
    if u is None:
        u = first_command(env, learner)
    else:
        env.next_trial[:] = 1  # the envs are in a trial already: a reset starts the next one
    rec = {name: [] for name in record}
    speed = np.full(env.n, np.nan)

    def command_parts(u):  # what the command u was made of (the names rec asks for)
        ac = learner.ac
        for name, fn in (("u", lambda: np.array(u)), ("probe", lambda: np.array(ac.p_prev)),
                         ("actor", lambda: ac.actor(ac.b_prev)),
                         ("sigma", lambda: ac.sigma(ac.V_prev))):
            if name in rec:
                rec[name].append(fn())

    def record_step(state):
        for name, value in (("obs", state.obs), ("reward", state.reward)):
            if name in rec:
                rec[name].append(value.copy())
        speed[state.done] = state.info["mean_speed"][state.done]
        if on_step is not None:
            on_step(state.obs)
        if not state.done.any():
            command_parts(state.u)  # the command of the next step of this trial

    command_parts(u)
    state = run(env, learner, 1, u=u, learn=learn, reset_done=next_seeds is not None,
                callbacks=[record_step], max_steps=max_steps)
    steps = 0 if state is None else state.steps
    if state is not None and not state.done.any():  # stopped by max_steps: the last command
        for name in ("u", "probe", "actor", "sigma"):  # was not applied
            if name in rec:
                rec[name].pop()
    return TrialResult(speed=speed, steps=steps, records={k: np.array(v) for k, v in rec.items()},
                       u=state.u if next_seeds is not None and state is not None else None)
