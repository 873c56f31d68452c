"""The paper's loop: a batched learner acting on a batched task, trial after trial.

:func:`run` is the whole of it, for both experiments.  Each control step::

    obs, r, done, info = env.step(u)        # the command acts; x_{t+1} and r_{t+1} are observed
    obs_new = env.reset(rows=done)          # rows whose trial ended start their next one
    u = learner.step(obs, r, ...)           # observe (Eq. 2); TD error (11); critic (12);
                                            # actor (3); the probe: noise or hk.step;
                                            # the command (1), which is (5) for the hk probe
    for cb in callbacks: cb(state)          # CSV rows, occupancy counts, checkpoints

:meth:`hkrl_edu.agents.Learner.step` writes the learner's part line by line.  What is recorded or
saved hangs on the loop as callbacks, called after every step with a :class:`LoopState`.

The env is batched: ``reset(rows=None) -> obs`` (the observation of every row, after the rows given
started a trial) and ``step(u) -> (obs, reward, done, info)`` with arrays over rows, as
:class:`~hkrl_edu.pendulum_batch.PendulumSwingUpBatch` and :class:`~hkrl_edu.hexapod_batch.HexapodBatch`
have it.  An ``info["penalised"]`` (the pendulum's over-rotation penalty) freezes the probe's
learning in those rows; an env attribute ``restarts = False`` (the hexapod without restarts) means
a reset opens a new trial window but the learner goes on without a trial boundary.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LoopState", "first_command", "run"]


@dataclass
class LoopState:
    """What a callback of :func:`run` sees after a control step."""

    steps: int             #: control steps taken in this call of :func:`run`
    trial: np.ndarray      #: (B,) each row's finished trials, after this step
    counted: np.ndarray    #: (B,) bool: this step belongs to a trial within the rows' budget
    obs: np.ndarray        #: (B, obs_dim) the observations reached, x_{t+1}
    reward: np.ndarray     #: (B,) the rewards for reaching them
    done: np.ndarray       #: (B,) bool: the row's trial ended with this step
    info: dict             #: the env's info of this step (the trial's measure where done)
    u: np.ndarray          #: the next command, chosen by the learner after this step


def first_command(env, learner, rows=None):
    """Start the trials of every row and return the first command, chosen without learning."""
    obs = env.reset(rows)
    learner.start_trial()
    return learner.step(obs, np.zeros(len(obs)), learn=False, learn_probe=False)


def run(env, learner, trials: int, *, u=None, trial=None, learn=True, reset_done: bool = True,
        callbacks=(), max_steps: int | None = None, check=None):
    """Run the learner on the env until every row has finished ``trials`` trials.

    Parameters
    ----------
    env : batched env
        ``reset(rows=None)``, ``step(u)`` (see the module's docstring).
    learner : Learner
        One row per env row.
    trials : int
        The trial budget: the loop ends once every row has finished this many.  Rows that reach it
        first go on stepping (and learning) with the others; their steps are not ``counted``.
    u : ndarray, optional
        The first command, already chosen on the env's current state (a run that goes on); None:
        :func:`first_command` starts every row's trial.
    trial : array (B,) of int, optional
        Each row's finished trials so far (default zeros).
    learn : bool
        Whether the learner (actor-critic and probe) learns.
    reset_done : bool, default True
        Whether rows whose trial ends start their next trial (False: the last step of a single
        trial is learned from without a reset, and no trial starts).
    callbacks : sequence of callables ``cb(state: LoopState)``
        Called in order after every step.
    max_steps : int, optional
        Stop after this many control steps.
    check : callable, optional
        Called before every step (the runner's stop check raises there when interrupted).

    Returns
    -------
    LoopState
        The state after the last step (``u`` the next command).
    """
    if u is None:
        u = first_command(env, learner)
    trial = np.zeros(env.n, dtype=np.int64) if trial is None else np.array(trial, dtype=np.int64)
    restarts = getattr(env, "restarts", True)
    state, steps = None, 0
    while np.any(trial < trials) and (max_steps is None or steps < max_steps):
        if check is not None:
            check()
        # the command acts; the next state and its reward are observed
        obs, r, done, info = env.step(u)
        steps += 1
        counted = trial < trials
        trial = trial + (done & counted)
        # rows whose trial ended start the next one: the learner acts on its first state
        obs_new = env.reset(rows=done) if reset_done and done.any() else None
        new_trial = done if reset_done and restarts else None
        # the probe does not learn from a penalty (the pendulum's over-rotation)
        learn_probe = ~info["penalised"] if learn and "penalised" in info else learn
        # observe; TD error (11); critic (12); actor (3); the probe; the command (1)/(5)
        u = learner.step(obs, r, learn=learn, learn_probe=learn_probe, new_trial=new_trial,
                         obs_new=obs_new)
        state = LoopState(steps, trial, counted, obs, r, done, info, u)
        for cb in callbacks:
            cb(state)
    return state
