"""The swing-up task for ``n`` pendulums at once: the experiments' hot path (Fig. 2).

:class:`PendulumSwingUpBatch` is :class:`hkrl_edu.pendulum.PendulumSwingUp` vectorised: one
integrator call (:mod:`hkrl_edu._dop853`) steps every row, and each row has its own clock, trial and
penalty, so that a row's numbers do not depend on the batch it shares (docs/design.md,
"Randomness and batches").  ``tests/unit/test_pendulum.py`` holds a row to the single env's numbers, bit
for bit.
"""

from __future__ import annotations

import numpy as np

from hkrl_edu._dop853 import integrate
from hkrl_edu._numerics import row_mask, wrap_angle
from hkrl_edu._validate import as_finite, check_int, check_positive, whole_steps
from hkrl_edu.pendulum import (
    _DEFAULT_PARAMS,
    PENALTY_DURATION,
    THETA_LIMIT,
    PendulumParams,
    _check_params,
    swing_up_rule,
)

__all__ = ["PendulumSwingUpBatch"]


class PendulumSwingUpBatch:
    """``n`` independent swing-up tasks, stepped together with one integrator call per step.

    This is the vectorised form of :class:`~hkrl_edu.pendulum.PendulumSwingUp` (see there for the
    task); the
    experiments run their batch of independent experiments through it.  Row ``i`` is experiment
    ``i``; the rows share nothing, and each row's numbers do not depend on the other rows (the
    integrator controls each row's step size separately).

    Parameters
    ----------
    n : int
        Number of pendulums, >= 1.
    params : PendulumParams
        Physical constants.
    dt : float
        Control step in s, > 0 (0.02 in the paper).  The torque is held constant over a step.
    trial_duration : float
        Trial length in s, a whole number of steps (20 s = 1000 steps).
    penalty_duration : float
        Length in s of the penalty after an over-rotation, a whole number of steps (1 s = 50 steps).
    theta_limit : float
        Over-rotation threshold on the unwrapped angle, > 0 (5 pi).
    starts : sequence of n numpy Generators, optional
        Row ``i``'s start angles, drawn by :meth:`reset` when it is given no ``rngs`` (the
        experiments' loop resets rows as their trials end, with ``reset(rows=done)``).

    Attributes
    ----------
    state : ndarray (n, 2)
        Unwrapped theta (0 upright) and omega.  A view of the internal (2, n) array; assigning to
        it or to its elements is allowed.
    steps : ndarray (n,) int
        Control steps taken in the current trial.
    time : ndarray (n,) float
        The trial clock, ``steps * dt`` in s.
    steps_up, t_up : ndarray (n,)
        Steps (int) and seconds (``steps_up * dt``) with ``|wrap(theta)| < pi/4`` so far in the
        current trial, counted only before an over-rotation.
    over_rotated : ndarray (n,) bool
        The row exceeded ``|theta| > theta_limit`` in the current trial.
    penalty_left : ndarray (n,) int
        Penalty steps still to come (0 outside a penalty).

    Notes
    -----
    **Step convention.**  A step integrates every row over ``dt`` under its torque, then looks at
    the new state:

    1. a row whose unwrapped ``|theta| > theta_limit`` for the first time is *over-rotated*; its
       penalty starts with ``penalty_left = P = round(penalty_duration / dt)`` (50);
    2. reward ``r = cos(theta_new)``, or ``-1`` for an over-rotated row (the detecting step already
       pays -1);
    3. ``t_up`` grows by ``dt`` if ``|wrap(theta_new)| < pi/4`` and the row is not over-rotated
       (the detecting step does not count);
    4. an over-rotated row uses up one penalty step; the step that brings ``penalty_left`` to 0 ends
       the trial (``done``).  So a penalty is exactly ``P`` steps with reward -1, the detecting step
       included, and the dynamics go on under the caller's torques throughout;
    5. a row that is not over-rotated ends its trial on the step that brings its clock to
       ``trial_duration``.  An over-rotation on or before that step starts a full penalty, which
       runs past ``trial_duration`` (a trial lasts at most ``trial_duration + penalty_duration``).

    ``done`` is raised once; the caller resets done rows with :meth:`reset` before stepping them
    again (a row that is not reset keeps stepping, with reward -1 if it over-rotated).
    """

    def __init__(self, n: int, params: PendulumParams = _DEFAULT_PARAMS, dt: float = 0.02,
                 trial_duration: float = 20.0, penalty_duration: float = PENALTY_DURATION,
                 theta_limit: float = THETA_LIMIT, starts=None):
        self.n = check_int("n", n, lo=1)
        if starts is not None and (len(starts) != self.n or not all(
                isinstance(g, np.random.Generator) for g in starts)):
            raise ValueError(f"starts must be {self.n} numpy Generators (one per row), got {starts!r}")
        self.starts = None if starts is None else list(starts)
        self.params = _check_params(params)
        self.dt = check_positive("dt", dt)
        self.trial_duration = check_positive("trial_duration", trial_duration)
        self.penalty_duration = check_positive("penalty_duration", penalty_duration)
        self.theta_limit = check_positive("theta_limit", theta_limit)
        self.trial_steps = whole_steps("trial_duration", self.trial_duration, self.dt)
        self.penalty_steps = whole_steps("penalty_duration", self.penalty_duration, self.dt)
        self._y = np.zeros((2, self.n))  # row 0 theta, row 1 omega (contiguous for the integrator)
        self._y[0] = np.pi
        self.steps = np.zeros(self.n, dtype=np.int64)
        self.steps_up = np.zeros(self.n, dtype=np.int64)
        self.over_rotated = np.zeros(self.n, dtype=bool)
        self.penalty_left = np.zeros(self.n, dtype=np.int64)
        self._was_reset = np.zeros(self.n, dtype=bool)
        self._all_reset = False
        self._obs = np.empty((self.n, 2))

    # state, time and t_up are derived views ------------------------------------------------
    @property
    def state(self) -> np.ndarray:
        return self._y.T

    @state.setter
    def state(self, value):
        v = as_finite("state", value, shape_tail=(2,))
        if v.shape != (self.n, 2):
            raise ValueError(f"state must have shape ({self.n}, 2), got {v.shape}")
        self._y[:] = v.T

    @property
    def time(self) -> np.ndarray:
        return self.steps * self.dt

    @property
    def t_up(self) -> np.ndarray:
        return self.steps_up * self.dt

    def observation(self) -> np.ndarray:
        """The observation of every row, (n, 2) float64: ``[wrap(theta) in [-pi, pi), omega]``."""
        return np.stack([wrap_angle(self._y[0]), self._y[1]], axis=1)

    def reset(self, rngs=None, rows=None, *, state=None) -> np.ndarray:
        """Start a new trial in the given rows; return the observation of **all** rows, (n, 2).

        Parameters
        ----------
        rngs : sequence of numpy.random.Generator, length n, or one Generator, or None
            Row ``i`` draws its start angle ``rngs[i].uniform(-pi, pi)`` (one generator per row, so
            a row's trials do not depend on the batch composition).  A single Generator is used
            for the reset rows in increasing row order.  None: the ``starts`` given at
            construction (or, with ``state``, none needed).
        rows : None, boolean mask (n,) or index array
            The rows to reset; None resets all (:func:`~hkrl_edu._numerics.row_mask`).
        state : array_like (len(rows), 2), optional
            Start states to use instead of the random draw (for tests and demonstrations).
        """
        idx = np.flatnonzero(row_mask(rows, (self.n,)))
        if state is not None:
            s = as_finite("state", state, shape_tail=(2,)).reshape(-1, 2)
            if s.shape[0] not in (1, idx.size):
                raise ValueError(f"state must have shape ({idx.size}, 2), got {np.shape(state)}")
            self._y[:, idx] = np.broadcast_to(s, (idx.size, 2)).T
        else:
            rngs = self.starts if rngs is None else rngs
            if isinstance(rngs, np.random.Generator):
                theta0 = rngs.uniform(-np.pi, np.pi, size=idx.size)
            else:
                if rngs is None or len(rngs) != self.n:
                    raise ValueError(f"rngs must be a sequence of {self.n} numpy Generators "
                                     f"(one per row) or a single Generator, got {rngs!r}")
                theta0 = np.array([rngs[i].uniform(-np.pi, np.pi) for i in idx], dtype=float)
            # start: theta uniform in [-pi, pi], omega = 0
            self._y[0, idx] = theta0
            self._y[1, idx] = 0.0
        self.steps[idx] = 0
        self.steps_up[idx] = 0
        self.over_rotated[idx] = False
        self.penalty_left[idx] = 0
        self._was_reset[idx] = True
        return self.observation()

    def step(self, u):
        """Apply the normalised commands ``u`` (n,) for one control step ``dt``.

        Returns
        -------
        obs : ndarray (n, 2) float64
            ``[wrap(theta), omega]`` after the step.
        reward : ndarray (n,)
            ``cos(theta)``, or -1 for over-rotated rows.
        done : ndarray (n,) bool
            The row's trial ended with this step (see the class notes).
        info : dict of ndarrays (n,)
            ``"t_up"`` seconds up in the trial (final for done rows), ``"over_rotated"``,
            ``"in_penalty"`` (the row is in its penalty after this step: more penalty steps
            follow), ``"penalised"`` (this step's reward was the penalty -1), ``"time"``.
        """
        if not self._all_reset:
            if not self._was_reset.all():
                raise RuntimeError("call reset() for every row before step()")
            self._all_reset = True
        u = np.asarray(u, dtype=float)
        if u.shape != (self.n,):
            if u.shape not in ((), (self.n, 1)):
                raise ValueError(f"u must have shape ({self.n},), got {u.shape}")
            u = np.broadcast_to(u.reshape(-1), (self.n,))
        if not np.isfinite(u).all():
            raise ValueError(f"u must be finite (no NaN or inf), got {u!r}")
        # torque = u_max * clip(u, -1, 1), held over the step; one integrator call for all rows
        torque = np.maximum(u, -1.0)
        np.minimum(torque, 1.0, out=torque)
        torque *= self.params.u_max
        integrate(self._y, torque, self.dt, self.params)
        self.steps += 1
        theta, omega = self._y
        obs = self._obs
        wrapped = obs[:, 0]
        np.add(theta, np.pi, out=wrapped)
        np.mod(wrapped, 2.0 * np.pi, out=wrapped)
        wrapped -= np.pi  # wrap(theta) in [-pi, pi)
        obs[:, 1] = omega
        reward, penalised, up, terminated, truncated = swing_up_rule(
            theta, wrapped, self.steps, self.over_rotated, self.penalty_left,
            trial_steps=self.trial_steps, penalty_steps=self.penalty_steps,
            theta_limit=self.theta_limit)
        self.steps_up += up
        done = terminated | truncated
        over, pen = self.over_rotated, self.penalty_left
        info = {
            "t_up": self.steps_up * self.dt,
            "over_rotated": over.copy(),
            "in_penalty": over & (pen > 0),
            "penalised": penalised,
            "time": self.steps * self.dt,
        }
        obs = obs.copy()
        return obs, reward, done, info
