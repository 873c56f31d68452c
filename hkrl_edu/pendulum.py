"""The pendulum of the paper's Section 4.1: exact physics and Doya's (2000) swing-up task.

Physics
-------
A rigid pendulum of mass ``m`` at distance ``l`` from a frictional pivot, driven by a torque ``u``.
The angle ``theta`` is measured from the **upright** position (``theta = 0`` up, ``theta = pi``
hanging), ``omega = d theta / dt``, and

.. math::  m l^2 \\ddot\\theta = -\\mu \\dot\\theta + m g l \\sin\\theta + u .

:func:`simulate` integrates this to solver tolerance with the torque held constant over the
interval (zero-order hold, as a control step applies it); its stepper is in
:mod:`hkrl_edu._dop853`.  :func:`energy`, :func:`elliptic_solution` and :func:`period` are the
closed forms the tests and notebooks check it against.

Task
----
:class:`PendulumSwingUp` is the swing-up task as a Gymnasium environment (one pendulum), following
docs/design.md, "The swing-up task" (over-rotation on the unwrapped angle, reward
and ``t_up`` on the wrapped one).  The experiments run :mod:`hkrl_edu.pendulum_batch`, the same
task for ``n`` pendulums per integrator call; a test holds the two to the same numbers.

:func:`video` runs the env and saves the motion as a GIF (drawing: :mod:`hkrl_edu.render`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import scipy.special

from hkrl_edu import render
from hkrl_edu._dop853 import SOLVE_IVP_METHODS, integrate
from hkrl_edu._numerics import wrap_angle
from hkrl_edu._validate import as_finite, box, check_nonnegative, check_positive, whole_steps

__all__ = [
    "PendulumParams", "simulate", "simulate_trajectory", "wrap_angle", "energy", "elliptic_solution",
    "period", "UP_ANGLE", "THETA_LIMIT", "PENALTY_DURATION", "PendulumSwingUp", "video",
]


@dataclass(frozen=True)
class PendulumParams:
    """Physical constants of the pendulum (Doya 2000; the paper's Section 4.1).

    Parameters
    ----------
    m : float
        Mass in kg, > 0.
    g : float
        Gravitational acceleration in m/s^2, >= 0.
    l : float
        Distance of the mass from the pivot in m, > 0.
    mu : float
        Viscous friction coefficient at the pivot in N m s/rad, >= 0.
    u_max : float
        Largest torque magnitude in N m, > 0.  A normalised command ``u`` in [-1, 1] becomes the
        torque ``u_max * u``.  With the defaults ``u_max = 5 < m g l = 9.8``: the pendulum cannot
        be lifted directly and must be swung up.
    """

    m: float = 1.0
    g: float = 9.8
    l: float = 1.0
    mu: float = 0.01
    u_max: float = 5.0

    def __post_init__(self):
        # frozen: validated values are written back through object.__setattr__
        object.__setattr__(self, "m", check_positive("m", self.m))
        object.__setattr__(self, "g", check_nonnegative("g", self.g))
        object.__setattr__(self, "l", check_positive("l", self.l))
        object.__setattr__(self, "mu", check_nonnegative("mu", self.mu))
        object.__setattr__(self, "u_max", check_positive("u_max", self.u_max))

    @property
    def inertia(self) -> float:
        """Moment of inertia about the pivot, ``m l^2``."""
        return self.m * self.l**2

    @property
    def omega0(self) -> float:
        """Small-oscillation angular frequency about the hanging position, ``sqrt(g / l)``."""
        return math.sqrt(self.g / self.l)


_DEFAULT_PARAMS = PendulumParams()


def _check_params(params) -> PendulumParams:
    if not isinstance(params, PendulumParams):
        raise ValueError(f"params must be a PendulumParams instance, got {params!r}")
    return params


# ----------------------------------------------------------------------------------------------
# The physics
# ----------------------------------------------------------------------------------------------


def simulate(state, torque, duration, params: PendulumParams = _DEFAULT_PARAMS, rtol=1e-10,
             atol=1e-12, *, method: str | None = None):
    """Integrate the pendulum for ``duration`` seconds under a constant torque (zero-order hold).

    Solves ``theta' = omega``, ``m l^2 omega' = -mu omega + m g l sin(theta) + u`` to the solver
    tolerance: every step's local error is below ``atol + rtol * |y|`` in each component (scipy's
    DOP853 error norm).

    Parameters
    ----------
    state : array_like, shape (..., 2)
        ``state[..., 0]`` the unwrapped angle theta in rad (0 upright, pi hanging),
        ``state[..., 1]`` the angular velocity omega in rad/s.  Leading axes are a batch.
    torque : array_like, broadcastable to ``state.shape[:-1]``
        The torque ``u`` in N m (not normalised; not clipped to ``u_max``), held constant.
    duration : float
        Integration time in s, >= 0.
    params : PendulumParams
        Physical constants.
    rtol, atol : float
        Relative tolerance in (0, 1) and absolute tolerance > 0 of the error control.
    method : None or str
        ``None`` (default): the package's vectorised Dormand-Prince 8(5,3) with a per-pendulum step
        size.  ``"DOP853"``, ``"RK45"``, ``"LSODA"``, ``"Radau"``, ``"BDF"``: one scipy
        ``solve_ivp`` call on the flattened batch (for comparison; its step size depends on the
        whole batch).

    Returns
    -------
    numpy.ndarray, shape like ``state``
        The state after ``duration``; theta stays unwrapped.

    Notes
    -----
    The default method runs scipy's DOP853 tableau and step-size controller on each pendulum
    separately with element-wise numpy operations only, so a pendulum's numbers are bit for bit
    those of a one-pendulum call whatever the batch; each call starts with the step
    ``h = duration``, which the task's 0.02 s steps accept.  Why this method, and what it costs
    against ``solve_ivp``: :mod:`hkrl_edu._dop853`.  No state is kept between calls, so
    ``simulate`` is a pure function of its arguments.

    Examples
    --------
    >>> import numpy as np
    >>> s = simulate([np.pi - 0.1, 0.0], 0.0, period(0.1), PendulumParams(mu=0.0))
    >>> bool(np.allclose(s, [np.pi - 0.1, 0.0], atol=1e-9))
    True
    """
    params = _check_params(params)
    st = as_finite("state", state, shape_tail=(2,))
    duration = check_nonnegative("duration", duration)
    rtol = float(rtol)
    if not (np.isfinite(rtol) and 0.0 < rtol < 1.0):
        raise ValueError(f"rtol must lie in (0, 1), got {rtol!r}")
    atol = check_positive("atol", atol)
    batch = st.shape[:-1]
    tq = as_finite("torque", torque)
    try:
        tq = np.broadcast_to(tq, batch)
    except ValueError as exc:
        raise ValueError(f"torque of shape {tq.shape} does not broadcast to the batch shape "
                         f"{batch} of state") from exc
    if method is not None and method not in SOLVE_IVP_METHODS:
        raise ValueError(f"method must be None or one of {', '.join(SOLVE_IVP_METHODS)}, "
                         f"got {method!r}")
    y = np.array(st.reshape(-1, 2).T, dtype=float, order="C")  # (2, N), a fresh copy
    c = np.array(tq.reshape(-1), dtype=float)
    integrate(y, c, duration, params, rtol, atol, method)
    return np.ascontiguousarray(y.T).reshape(st.shape)


def simulate_trajectory(state, torque, t_eval, params: PendulumParams = _DEFAULT_PARAMS,
                        rtol=1e-10, atol=1e-12):
    """The states at the times ``t_eval`` under constant torque, by chained :func:`simulate` calls.

    Parameters
    ----------
    state : array_like, shape (..., 2)
        Initial state at time 0 (see :func:`simulate`).
    torque : array_like, broadcastable to ``state.shape[:-1]``
        Constant torque in N m.
    t_eval : array_like, shape (T,)
        Non-decreasing times >= 0 in s.
    params, rtol, atol
        As for :func:`simulate`.

    Returns
    -------
    numpy.ndarray, shape (T, ..., 2)
        ``out[i]`` is the state at ``t_eval[i]``.  Each interval between consecutive times is one
        :func:`simulate` call, so the result is what a controller stepping at those times sees.
    """
    t = as_finite("t_eval", t_eval).reshape(-1)
    if t.size and (t[0] < 0 or np.any(np.diff(t) < 0)):
        raise ValueError("t_eval must be non-decreasing and >= 0")
    s = as_finite("state", state, shape_tail=(2,))
    out = np.empty((t.size,) + s.shape)
    prev = 0.0
    for i, ti in enumerate(t):
        s = simulate(s, torque, ti - prev, params, rtol, atol)
        out[i] = s
        prev = ti
    return out


# ----------------------------------------------------------------------------------------------
# Closed forms
# ----------------------------------------------------------------------------------------------


def energy(state, params: PendulumParams = _DEFAULT_PARAMS):
    """Mechanical energy ``E = 1/2 m l^2 omega^2 + m g l cos(theta)`` in J.

    Parameters
    ----------
    state : array_like, shape (..., 2)
        theta (0 upright) and omega.
    params : PendulumParams

    Returns
    -------
    numpy.ndarray, shape ``state.shape[:-1]``
        The energy; ``m g l`` upright at rest, ``-m g l`` hanging at rest.  Along a solution,
        ``dE/dt = -mu omega^2 + u omega``.
    """
    params = _check_params(params)
    s = as_finite("state", state, shape_tail=(2,))
    theta, omega = s[..., 0], s[..., 1]
    # E = 1/2 m l^2 omega^2 + m g l cos(theta)
    return 0.5 * params.m * params.l**2 * omega**2 + params.m * params.g * params.l * np.cos(theta)


def _check_amplitude(phi0) -> np.ndarray:
    p = as_finite("phi0", phi0)
    if np.any(np.abs(p) >= np.pi):
        raise ValueError(f"phi0 must lie in (-pi, pi) (an oscillation, not a rotation), "
                         f"got {phi0!r}")
    return p


def elliptic_solution(phi0, t, params: PendulumParams = _DEFAULT_PARAMS, *,
                      return_velocity: bool = False):
    """Frictionless, torque-free motion released from rest at amplitude ``phi0`` (Jacobi sn).

    The angle is measured from the **hanging** position, ``phi = pi - theta``, so that
    ``phi'' = -(g / l) sin(phi)``.  Released at rest at ``phi(0) = phi0``,

    .. math:: \\phi(t) = 2 \\arcsin\\big(k\\, \\mathrm{sn}(K(k) - \\omega_0 t;\\, k)\\big), \\qquad
              \\dot\\phi(t) = -2 k \\omega_0\\, \\mathrm{cn}(K(k) - \\omega_0 t;\\, k),

    with ``k = sin(phi0 / 2)``, ``omega0 = sqrt(g / l)`` and ``K`` the complete elliptic integral of
    the first kind.  scipy's ``ellipj`` and ``ellipk`` take the parameter ``m = k^2``.

    Parameters
    ----------
    phi0 : array_like
        Amplitude in rad, ``|phi0| < pi``.
    t : array_like
        Times in s (broadcast against ``phi0``).
    params : PendulumParams
        Only ``g`` and ``l`` enter (``m`` cancels; the formula assumes ``mu = 0`` and no torque).
    return_velocity : bool
        Also return ``dphi/dt``.

    Returns
    -------
    phi : numpy.ndarray
        The angle from the hanging position; ``theta = pi - phi`` and ``omega = -dphi/dt``.
    phidot : numpy.ndarray
        Only if ``return_velocity``.
    """
    params = _check_params(params)
    p0 = _check_amplitude(phi0)
    tt = as_finite("t", t)
    k = np.sin(p0 / 2.0)
    m = k * k  # scipy's parameter convention: m = k^2
    K = scipy.special.ellipk(m)
    sn, cn, _dn, _ph = scipy.special.ellipj(K - params.omega0 * tt, m)
    # phi(t) = 2 arcsin(k sn(K - omega0 t, m))
    phi = 2.0 * np.arcsin(k * sn)
    if not return_velocity:
        return phi
    # dphi/dt = -2 k omega0 cn(K - omega0 t, m)
    return phi, -2.0 * k * params.omega0 * cn


def period(phi0, params: PendulumParams = _DEFAULT_PARAMS):
    """Period of the frictionless oscillation of amplitude ``phi0``: ``T = 4 sqrt(l/g) K(k^2)``.

    Parameters
    ----------
    phi0 : array_like
        Amplitude from the hanging position in rad, ``|phi0| < pi``; ``k = sin(phi0 / 2)``.
    params : PendulumParams
        Only ``g`` and ``l`` enter; ``g`` must be > 0.

    Returns
    -------
    numpy.ndarray or float
        The period in s; ``2 pi sqrt(l/g)`` in the small-amplitude limit, infinite as
        ``|phi0| -> pi``.
    """
    params = _check_params(params)
    if params.g <= 0:
        raise ValueError(f"params.g must be > 0 for a period, got {params.g!r}")
    p0 = _check_amplitude(phi0)
    # T = 4 sqrt(l/g) K(m), m = k^2 = sin^2(phi0/2)
    T = 4.0 * math.sqrt(params.l / params.g) * scipy.special.ellipk(np.sin(p0 / 2.0) ** 2)
    return T if np.ndim(T) else float(T)


# ----------------------------------------------------------------------------------------------
# The swing-up task (docs/design.md, "The swing-up task")
# ----------------------------------------------------------------------------------------------

#: Half-width of the "up" region: the pendulum counts as up while |wrap(theta)| < pi/4.
UP_ANGLE = np.pi / 4
#: Over-rotation threshold on the unwrapped angle (rad): the trial ends in a penalty beyond 5 pi.
THETA_LIMIT = 5 * np.pi
#: Length of the penalty after an over-rotation (s): reward -1 for 50 steps, then the trial ends.
PENALTY_DURATION = 1.0


def swing_up_rule(theta, wrapped, steps, over, penalty_left, *, trial_steps: int,
                  penalty_steps: int, theta_limit: float = THETA_LIMIT):
    """The swing-up task's rule after a step, for a row of pendulums (arrays ``(n,)``).

    :class:`PendulumSwingUp` (one row) and :class:`~hkrl_edu.pendulum_batch.PendulumSwingUpBatch`
    (``n`` rows) both end their steps with it, so the two cannot disagree.

    Parameters
    ----------
    theta, wrapped : ndarray (n,)
        The unwrapped angle after the step and ``wrap(theta)``.
    steps : ndarray (n,) int
        Control steps taken in the trial, this one included.
    over, penalty_left : ndarray (n,) bool and int
        Whether the row has over-rotated in this trial, and its penalty steps still to come;
        updated in place.
    trial_steps, penalty_steps : int
        The trial's and the penalty's lengths in steps.
    theta_limit : float
        Over-rotation threshold on the unwrapped angle (rad).

    Returns
    -------
    reward, penalised, up, terminated, truncated : ndarrays (n,)
        ``cos(theta)`` or -1 in the penalty; whether the reward was the penalty; whether the step
        counts towards ``t_up``; whether the penalty's last step ended the trial; whether the
        trial reached ``trial_steps`` without over-rotation.
    """
    # over-rotation on the unwrapped angle; the detecting step starts the penalty
    newly = np.abs(theta) > theta_limit
    newly &= ~over
    over |= newly
    penalty_left += newly * penalty_steps
    penalised = over.copy()
    # r = cos(theta), or -1 during the penalty
    reward = np.cos(theta)
    reward[penalised] = -1.0
    # t_up counts |wrap(theta)| < pi/4 before any over-rotation
    up = np.abs(wrapped) < UP_ANGLE
    up &= ~over
    # the penalty's last step ends the trial; without over-rotation it ends at trial_steps
    counting = penalty_left > 0
    counting &= penalised
    penalty_left -= counting
    terminated = counting & (penalty_left == 0)
    truncated = (steps == trial_steps) & ~over
    return reward, penalised, up, terminated, truncated


class PendulumSwingUp(gym.Env):
    """Doya's (2000) pendulum swing-up with limited torque, as in the paper's Section 4.1.

    ## Description

    A pendulum of mass ``m`` at length ``l`` hangs from a pivot with viscous friction ``mu``.  The
    agent applies a torque of at most ``u_max = 5 N m``, about half of ``m g l``, so it has to pump
    energy over several swings before it can hold the pendulum upright.  The physics is integrated
    exactly (to ``rtol = 1e-10``) by :func:`simulate` with the torque held over each 0.02 s step,
    not by Euler steps.  The angle ``theta`` is measured from the **upright** position
    (counter-clockwise positive) and the dynamics are
    ``m l^2 theta'' = -mu theta' + m g l sin(theta) + u``.

    ## Action Space

    An ``ndarray`` of shape ``(1,)``: the normalised command; torque = ``u_max * clip(u, -1, 1)``.

    | Num | Action                       | Min  | Max |
    |-----|------------------------------|------|-----|
    | 0   | normalised torque command u  | -1.0 | 1.0 |

    ## Observation Space

    An ``ndarray`` of shape ``(2,)``, float32:

    | Num | Observation                               | Min  | Max  |
    |-----|-------------------------------------------|------|------|
    | 0   | wrapped angle wrap(theta), 0 upright (rad) | -pi  | pi   |
    | 1   | angular velocity omega (rad/s)            | -inf | inf  |

    The environment keeps the unwrapped angle in ``state`` for the over-rotation test.

    ## Rewards

    ``r = cos(theta)`` after each step: 1 upright, -1 hanging.  During the over-rotation penalty
    ``r = -1``.

    ## Starting State

    ``theta`` uniform in ``[-pi, pi]`` from the env's seeded generator, ``omega = 0``.  With
    ``options={"state": (theta, omega)}`` the trial starts from the given state instead.

    ## Episode End

    - **Termination**: over-rotation, ``|unwrapped theta| > 5 pi``.  The dynamics go on for 1 s
      (50 steps, the detecting step included) with ``r = -1``; the 50th of these steps returns
      ``terminated = True``.  A late over-rotation still gets its full second.
    - **Truncation**: the trial reaches 20 s (1000 steps) without over-rotation.

    ``info`` holds ``t_up`` (seconds with ``|wrap(theta)| < pi/4`` so far, counted only before an
    over-rotation; the paper's performance measure), ``over_rotated``, ``in_penalty`` and ``time``.

    ## Arguments

    - ``params``: :class:`PendulumParams` (m, g, l, mu, u_max); defaults are Doya's.
    - ``dt``: control step in s (0.02).
    - ``trial_duration``: trial length in s (20.0).
    - ``render_mode``: ``None`` or ``"rgb_array"`` (a 500 x 500 x 3 uint8 image drawn with
      matplotlib's Agg backend).

    ```python
    >>> env = PendulumSwingUp()
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, obs.dtype
    ((2,), dtype('float32'))
    >>> obs, reward, terminated, truncated, info = env.step(np.array([1.0], dtype=np.float32))
    >>> terminated, truncated
    (False, False)

    ```

    :class:`hkrl_edu.pendulum_batch.PendulumSwingUpBatch` is the same task for ``n`` pendulums at
    once (the experiments' hot path); ``tests/unit/test_pendulum.py`` holds the two to the same numbers.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, params: PendulumParams = _DEFAULT_PARAMS, dt: float = 0.02,
                 trial_duration: float = 20.0, render_mode: str | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.params = _check_params(params)
        self.dt = check_positive("dt", dt)
        self.trial_duration = check_positive("trial_duration", trial_duration)
        self._trial_steps = whole_steps("trial_duration", self.trial_duration, self.dt)
        self._penalty_steps = whole_steps("penalty_duration", PENALTY_DURATION, self.dt)
        self.action_space = box(-1.0, 1.0, (1,))
        self.observation_space = box([-np.pi, -np.inf], [np.pi, np.inf], (2,))
        self._y = np.array([[np.pi], [0.0]])  # (2, 1): theta, omega, as the integrator takes them
        self._steps = -1  # control steps in the trial; -1 before the first reset
        self._steps_up = 0  # steps with |wrap(theta)| < pi/4 before any over-rotation
        self._over = np.zeros(1, dtype=bool)  # over-rotated in this trial (one row)
        self._penalty_left = np.zeros(1, dtype=np.int64)  # penalty steps still to come
        self._last_u = 0.0
        self._picture = None  # the render.PendulumPicture of render(), made on first use

    @property
    def state(self) -> np.ndarray:
        """The state (2,): unwrapped theta and omega (a copy)."""
        return self._y[:, 0].copy()

    @property
    def t_up(self) -> float:
        """Seconds with ``|wrap(theta)| < pi/4`` so far in the trial, before any over-rotation."""
        return self._steps_up * self.dt

    @property
    def time(self) -> float:
        """The trial clock in s."""
        return max(self._steps, 0) * self.dt

    @property
    def over_rotated(self) -> bool:
        return bool(self._over[0])

    def _obs(self) -> np.ndarray:
        o = np.array([wrap_angle(self._y[0])[0], self._y[1, 0]], dtype=np.float32)
        # float32 rounding can carry a wrapped angle just below pi up to float32(pi); keep it inside
        return np.clip(o, self.observation_space.low, self.observation_space.high)

    def _info(self) -> dict:
        over = bool(self._over[0])
        return {"t_up": float(self.t_up), "over_rotated": over,
                "in_penalty": over and bool(self._penalty_left[0] > 0), "time": float(self.time)}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if options and "state" in options:
            self._y[:, 0] = as_finite("state", options["state"]).reshape(2)
        else:
            # start: theta uniform in [-pi, pi], omega = 0
            self._y[:, 0] = self.np_random.uniform(-np.pi, np.pi), 0.0
        self._steps, self._steps_up = 0, 0
        self._over[:], self._penalty_left[:] = False, 0
        self._last_u = 0.0
        return self._obs(), self._info()

    def step(self, action):
        if self._steps < 0:
            raise RuntimeError("call reset() before step()")
        a = as_finite("action", action).reshape(-1)
        if a.size != 1:
            raise ValueError(f"action must have shape (1,), got {np.shape(action)}")
        u = self._last_u = float(np.clip(a[0], -1.0, 1.0))
        # torque = u_max * clip(u, -1, 1), held over the step
        integrate(self._y, np.array([u * self.params.u_max]), self.dt, self.params)
        self._steps += 1
        theta = self._y[0]  # shape (1,): the same array operations as a batch row
        reward, _, up, terminated, truncated = swing_up_rule(
            theta, wrap_angle(theta), np.array([self._steps]), self._over, self._penalty_left,
            trial_steps=self._trial_steps, penalty_steps=self._penalty_steps)
        self._steps_up += int(up[0])
        return self._obs(), float(reward[0]), bool(terminated[0]), bool(truncated[0]), self._info()

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; use render_mode='rgb_array'")
            return None
        if self._picture is None:
            self._picture = render.PendulumPicture(self.params.l, up_angle=UP_ANGLE)
        return self._picture.draw(self._y[0, 0], self._last_u, self.time)

    def close(self):
        self._picture = None
        super().close()


def video(out_path, seconds: float = 10.0, seed: int = 0, fps: int = 25,
          policy: Callable[[np.ndarray], float] | None = None,
          params: PendulumParams = _DEFAULT_PARAMS):
    """Run :class:`PendulumSwingUp` for ``seconds`` and save the motion as a GIF at ``out_path``.

    ``seconds`` > 0 (a new trial starts whenever one ends); ``seed`` seeds ``env.reset`` (the start
    angle); ``fps`` is the GIF's frame rate; ``policy(obs) -> u`` maps the observation
    ``[wrap(theta), omega]`` to a normalised command in [-1, 1] (without it the pendulum swings
    freely, zero torque).  Returns the written file's path.  Used by ``hkrl-edu video pendulum``.
    """
    seconds = check_positive("seconds", seconds)
    env = PendulumSwingUp(params=params)
    obs, _ = env.reset(seed=int(seed))
    n = max(1, round(seconds / env.dt))
    thetas, us = np.empty(n), np.empty(n)
    for k in range(n):
        u = 0.0 if policy is None else float(np.clip(policy(obs), -1.0, 1.0))
        obs, _r, terminated, truncated, _info = env.step(np.array([u], dtype=np.float32))
        thetas[k], us[k] = env.state[0], u
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
    return render.animate_pendulum(thetas, env.dt, out_path, fps=fps, l=params.l,
                                   up_angle=UP_ANGLE, commands=us,
                                   title="free swing\nno controller" if policy is None else None)
