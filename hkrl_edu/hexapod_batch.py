"""``R`` hexapods stepped together: the batched-env API of the experiments' loop.

:class:`HexapodBatch` puts ``R`` :class:`~hkrl_edu.hexapod.HexapodEnv` (one PyBullet client each)
behind the interface of :class:`~hkrl_edu.pendulum_batch.PendulumSwingUpBatch`:
``reset(rows=None) -> obs`` and ``step(u) -> (obs, reward, done, info)``, arrays over rows, so that
one loop (:func:`hkrl_edu.loop.run`) drives both tasks.  Each row's trials start from its own
seeds, ``trial_seed(row, k)`` for its ``k``-th trial, and a reset is bitwise independent of the
env's history, so a row's numbers do not depend on the rows beside it.
"""

from __future__ import annotations

import numpy as np

from hkrl_edu._numerics import row_mask

__all__ = ["HexapodBatch"]


class HexapodBatch:
    """``R`` hexapod envs as one batched env.

    Parameters
    ----------
    envs : sequence of R HexapodEnv
        One per row (each has its own PyBullet client).
    trial_seed : callable ``(row, k) -> int``
        The reset seed of row ``row``'s ``k``-th trial (``k = 0`` the first).

    Attributes
    ----------
    next_trial : ndarray (R,) int
        The index ``k`` of the trial each row's next :meth:`reset` starts.
    restarts : bool
        Whether a new trial puts the robot back (False for envs with ``no_restart``: a reset only
        opens a new window of the same run, and the learner goes on without a trial boundary).
    """

    def __init__(self, envs, trial_seed):
        self.envs = list(envs)
        if not self.envs:
            raise ValueError("envs must hold at least one HexapodEnv")
        self.n = len(self.envs)
        self.trial_seed = trial_seed
        self.next_trial = np.zeros(self.n, dtype=np.int64)
        self.restarts = not any(env.no_restart for env in self.envs)
        self.observation_space = self.envs[0].observation_space
        self._obs = np.zeros((self.n,) + self.observation_space.shape)

    def reset(self, rows=None) -> np.ndarray:
        """Start the next trial of the rows given (all if None); return every row's observation."""
        idx = np.flatnonzero(row_mask(rows, (self.n,)))
        for i in idx:
            seed = self.trial_seed(i, int(self.next_trial[i]))
            self._obs[i] = self.envs[i].reset(seed=seed)[0].astype(float)
            self.next_trial[i] += 1
        return self._obs.copy()

    def step(self, u):
        """Every row's env steps on its command ``u[i]`` (12,).

        Returns ``obs`` (R, 24), ``reward`` (R,), ``done`` (R,) (the trial's window ended: all
        rows at once) and ``info`` with ``"mean_speed"`` (R,), each row's trial speed where done,
        NaN elsewhere.
        """
        reward, done = np.zeros(self.n), np.zeros(self.n, dtype=bool)
        speed = np.full(self.n, np.nan)
        for i, env in enumerate(self.envs):
            o, reward[i], _, done[i], info = env.step(u[i])
            self._obs[i] = o
            if done[i]:
                speed[i] = info.get("mean_speed", np.nan)
        if done.any() and not done.all():
            raise RuntimeError("the envs of a batch must end their trials together")
        return self._obs.copy(), reward, done, {"mean_speed": speed}

    def close(self) -> None:
        for env in self.envs:
            env.close()
