"""The pendulum of the paper's Section 4.1: exact physics and Doya's (2000) swing-up task.

Physics
-------
A rigid pendulum of mass ``m`` at distance ``l`` from a frictional pivot, driven by a torque ``u``.
The angle ``theta`` is measured from the **upright** position (``theta = 0`` up, ``theta = pi``
hanging), ``omega = d theta / dt``, and

.. math::  m l^2 \\ddot\\theta = -\\mu \\dot\\theta + m g l \\sin\\theta + u .

:func:`simulate` integrates this to solver tolerance with the torque held constant over the
interval (zero-order hold, as a control step applies it).  :func:`energy`,
:func:`elliptic_solution` and :func:`period` are the closed forms the tests and notebooks check it
against.

Task
----
:class:`PendulumSwingUp` is the swing-up task as a Gymnasium environment (one pendulum);
:class:`PendulumSwingUpBatch` runs ``n`` independent tasks with one integrator call per control
step, which is what the experiments use.  Both follow REFERENCE.md section 5 and items 13-15 of
section 8 (over-rotation on the unwrapped angle, reward and ``t_up`` on the wrapped one).

:func:`animate` and :func:`video` draw trajectories as GIF files (matplotlib, Agg backend).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.integrate
import scipy.special

from hkrl_edu._validate import as_finite, check_int, check_nonnegative, check_positive

try:  # gymnasium is the optional [gym] extra: without it the envs still work.
    import gymnasium as _gym
    from gymnasium import spaces as _spaces

    _EnvBase = _gym.Env
except ImportError:  # pragma: no cover - exercised only where gymnasium is missing
    _gym = None
    _spaces = None
    _EnvBase = object

__all__ = [
    "PendulumParams",
    "simulate",
    "simulate_trajectory",
    "wrap_angle",
    "energy",
    "elliptic_solution",
    "period",
    "PendulumSwingUp",
    "PendulumSwingUpBatch",
    "animate",
    "video",
]


# ----------------------------------------------------------------------------------------------
# Parameters
# ----------------------------------------------------------------------------------------------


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


def wrap_angle(theta):
    """Wrap an angle to [-pi, pi): ``(theta + pi) mod 2 pi - pi``.  Broadcasts."""
    return np.mod(np.asarray(theta, dtype=float) + np.pi, 2.0 * np.pi) - np.pi


# ----------------------------------------------------------------------------------------------
# The integrator
# ----------------------------------------------------------------------------------------------

# Dormand-Prince 8(5,3) tableau, taken from scipy's public DOP853 class so that the two agree.
_DOP = scipy.integrate.DOP853
_NS = _DOP.n_stages  # 12 stages, the 13th evaluation is f(y_new) (FSAL) used by the error estimate
_A = np.ascontiguousarray(_DOP.A)
_B = np.ascontiguousarray(_DOP.B)
_E3 = np.ascontiguousarray(_DOP.E3)
_E5 = np.ascontiguousarray(_DOP.E5)
# All stage weights in one (15, 13) matrix: rows 0-11 the stages (A), row 12 the 8th-order
# solution (B), rows 13 and 14 the 5th- and 3rd-order error estimators (E5, E3).
_NACC = _NS + 3
_COEF = np.zeros((_NACC, _NS + 1))
_COEF[:_NS, :_NS] = _A
_COEF[_NS, :_NS] = _B
_COEF[_NS + 1] = _E5
_COEF[_NS + 2] = _E3
_ERR_EXP = -1.0 / (_DOP.error_estimator_order + 1)  # -1/8
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0  # scipy's step-size controller constants


class _Workspace:
    """Preallocated buffers and their per-stage views for :func:`_dop853_step` with N columns.

    The hot path calls the integrator 50 000 times per trial batch with the same N; building the
    buffers and slicing the views once removes most of the Python overhead of a step.
    """

    def __init__(self, n: int):
        self.acc = np.empty((_NACC, 2, n))  # stage states y_s (s < 12), y_new (12), e5, e3
        self.Kj = np.empty((2, n))  # the stage derivative K_j = (omega_j, alpha_j)
        self.prod = np.empty((_NACC - 1, 2, n))
        self.tmp = np.empty(n)
        self.coef = np.empty_like(_COEF)
        self.th = [self.acc[j, 0] for j in range(_NS + 1)]
        self.om = [self.acc[j, 1] for j in range(_NS + 1)]
        self.later = [self.acc[j + 1:] for j in range(_NS + 1)]  # accumulators fed by K_j
        self.prods = [self.prod[: _NACC - j - 1] for j in range(_NS + 1)]
        self.cols = [self.coef[j + 1:, j, None, None] for j in range(_NS + 1)]
        self.cols0 = [_COEF[j + 1:, j, None, None] for j in range(_NS + 1)]


_LOCAL = threading.local()  # one set of workspaces per thread: safe under threaded executors


def _workspace(n: int) -> _Workspace:
    cache = getattr(_LOCAL, "cache", None)
    if cache is None:
        cache = _LOCAL.cache = {}
    ws = cache.get(n)
    if ws is None:
        if len(cache) > 16:
            cache.clear()
        ws = cache[n] = _Workspace(n)
    return ws


def _dop853_step(y, c, a, b, h, rtol, atol):
    """One Dormand-Prince 8(5,3) step of size ``h`` for every column ``j`` of ``y``.

    ``y`` (2, N): row 0 theta, row 1 omega; ``c`` (N,); ``h`` a scalar (the first step of a call,
    the same for all columns) or (N,).  The right-hand side is ``theta' = omega``,
    ``omega' = alpha = a omega + b sin(theta) + c``.  Returns ``(y_new, err)`` with ``err`` (N,)
    scipy's DOP853 error norm of each column separately (accept where ``err < 1``).

    Every operation is element-wise per column (no BLAS dot, no reduction along the batch), so a
    column's numbers are bit for bit the same whatever the other columns are: a batch of pendulums
    gives exactly the numbers of single-pendulum calls.  Instead of forming each stage's
    combination ``y + h sum_j A_sj K_j`` when it is needed, each new stage derivative ``K_j`` is
    added at once into the accumulators of all later stages, of ``y_new`` and of the two error
    estimates: one multiply and one add per stage, 8 numpy calls per stage in all.
    """
    ws = _workspace(y.shape[1])
    acc, Kj, tmp = ws.acc, ws.Kj, ws.tmp
    K_om, K_al = Kj
    acc[:_NS + 1] = y
    acc[_NS + 1:] = 0.0
    scalar_h = np.ndim(h) == 0
    if scalar_h:
        np.multiply(_COEF, h, out=ws.coef)  # coef[s, j] = h * weight of K_j in accumulator s
        cols = ws.cols
    else:
        cols = ws.cols0
    for j in range(_NS + 1):
        om_j = ws.om[j]
        np.copyto(K_om, om_j)
        # alpha_j = (-mu omega_j + m g l sin(theta_j) + u) / (m l^2)
        #         = a omega_j + b sin(theta_j) + c
        np.multiply(om_j, a, out=tmp)
        np.add(tmp, c, out=tmp)
        np.sin(ws.th[j], out=K_al)
        np.multiply(K_al, b, out=K_al)
        np.add(K_al, tmp, out=K_al)
        if not scalar_h:
            np.multiply(Kj, h, out=Kj)
        # acc_s += h coef_sj K_j for every later stage s, for y_new and for the error estimates
        p = ws.prods[j]
        np.multiply(cols[j], Kj, out=p)
        np.add(ws.later[j], p, out=ws.later[j])
    y_new = acc[_NS].copy()
    # error norm: scale = atol + rtol max(|y|, |y_new|); with e = h E K,
    # err = |e5|^2 / sqrt(2 (|e5|^2 + |e3|^2 / 100))   (scipy's DOP853 norm, per column)
    scale = np.maximum(np.abs(y), np.abs(y_new))
    scale *= rtol
    scale += atol
    e = acc[_NS + 1:]
    e /= scale
    e *= e
    e5n = e[0, 0] + e[0, 1]
    denom = e[1, 0] + e[1, 1]
    denom *= 0.01
    denom += e5n
    with np.errstate(divide="ignore", invalid="ignore"):
        err = e5n / np.sqrt(2.0 * denom)
    err[denom == 0] = 0.0
    return y_new, err


def _dop853_rows(y, c, a, b, duration, rtol, atol):
    """Integrate every column of ``y`` (2, N) over ``[0, duration]``; ``y`` is overwritten.

    Each column has its own step size and error norm (scipy's DOP853 controller: safety 0.9, step
    factors in [0.2, 10], no growth right after a rejection), starting from ``h = duration``.  In
    the common case every column accepts that first step and the call is one 12-stage step; the
    columns that reject continue alone on a shrinking index set.
    """
    n = y.shape[1]
    y_new, err = _dop853_step(y, c, a, b, duration, rtol, atol)
    ok = err < 1.0
    if ok.all():  # the fast path: one step of length duration for every pendulum
        y[:] = y_new
        return y
    # the general path, on the columns not yet at t = duration
    t = np.zeros(n)
    h = np.full(n, duration)
    rejected = np.zeros(n, dtype=bool)
    idx = np.arange(n)
    for _ in range(1_000_000):
        with np.errstate(divide="ignore"):
            factor = np.where(err > 0, _SAFETY * err**_ERR_EXP, _MAX_FACTOR)
        grow = np.minimum(_MAX_FACTOR, factor)
        grow = np.where(rejected[idx], np.minimum(1.0, grow), grow)
        ha = h[idx]
        t_new = np.where(ha >= duration - t[idx], duration, t[idx] + ha)
        acc = idx[ok]
        y[:, acc] = y_new[:, ok]
        t[acc] = t_new[ok]
        h[idx] = np.where(ok, ha * grow, ha * np.maximum(_MIN_FACTOR, factor))
        rejected[idx] = ~ok
        idx = idx[t[idx] < duration]
        if idx.size == 0:
            return y
        ta = t[idx]
        hmin = 10.0 * np.abs(np.nextafter(ta, np.inf) - ta)
        if np.any(h[idx] < hmin):
            raise RuntimeError("simulate: the step size fell below the floating-point limit")
        h[idx] = np.minimum(h[idx], duration - ta)
        y_new, err = _dop853_step(y[:, idx], c[idx], a, b, h[idx], rtol, atol)
        ok = err < 1.0
    raise RuntimeError("simulate: too many integrator steps")  # pragma: no cover


def _solve_ivp_rows(y, c, a, b, duration, rtol, atol, method):
    """The same integration in ONE scipy ``solve_ivp`` call over the flattened batch (reference)."""
    n = y.shape[1]
    y0 = y.reshape(-1)  # [theta_1..theta_N, omega_1..omega_N]

    def rhs(t, z):
        th, om = z[:n], z[n:]
        return np.concatenate([om, a * om + b * np.sin(th) + c])

    def jac(t, z):
        J = np.zeros((2 * n, 2 * n))
        i = np.arange(n)
        J[i, n + i] = 1.0
        J[n + i, i] = b * np.cos(z[:n])
        J[n + i, n + i] = a
        return J

    kw = {}
    if method in ("Radau", "BDF", "LSODA"):
        kw["jac"] = jac
    else:
        kw["first_step"] = duration
    sol = scipy.integrate.solve_ivp(rhs, (0.0, duration), y0, method=method, rtol=rtol,
                                    atol=atol, **kw)
    if not sol.success:  # pragma: no cover
        raise RuntimeError(f"simulate: solve_ivp failed: {sol.message}")
    return sol.y[:, -1].reshape(2, n)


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
    **Why this method** (measured by ``benchmarks/bench_pendulum.py`` on the 2-core Xeon VM: 50
    pendulums, one 0.02 s control step, rtol 1e-10, atol 1e-12).  scipy's ``solve_ivp`` on the
    flattened batch costs about 140 us with DOP853 and ``first_step = dt`` (one 12-stage step
    covers the whole 0.02 s at this tolerance), 190 us with RK45 (about three steps), 350 us with
    LSODA and 3 ms with Radau (the problem is not stiff, so implicit methods only add Jacobians and
    Newton iterations).  DOP853 is therefore the scheme.  solve_ivp's controller, however, uses one
    RMS error norm over the whole flattened batch, so a pendulum's result would depend (within
    the tolerance) on which other pendulums share the call.  The default runs the same DOP853
    tableau and the same controller (error norm, safety factor 0.9, step factors in [0.2, 10]) on
    each pendulum separately, using only element-wise numpy operations, so a pendulum's numbers
    are bit for bit those of a one-pendulum call whatever the batch (on a given machine and numpy).
    Without the solve_ivp bookkeeping it is also cheaper: about 90 us per batched step.  Each call
    starts with the step ``h = duration`` (durations above ``MAX_FIRST_STEP`` = 0.02 s are
    integrated in equal pieces of at most that length); in the task (``|omega|`` up to about 20 rad/s) that
    first step is accepted, with an estimated error around 1e-4 of the tolerance.  Faster pendulums
    reject it and continue with smaller steps on their own.  No state is kept between calls, so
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
    if method is not None and method not in _SOLVE_IVP_METHODS:
        raise ValueError(f"method must be None or one of {', '.join(_SOLVE_IVP_METHODS)}, "
                         f"got {method!r}")
    y = np.array(st.reshape(-1, 2).T, dtype=float, order="C")  # (2, N), a fresh copy
    c = np.array(tq.reshape(-1), dtype=float)
    _integrate(y, c, duration, params, rtol, atol, method)
    return np.ascontiguousarray(y.T).reshape(st.shape)


#: Longest single integrator call (s); longer durations are integrated in equal pieces.  The task's
#: control step, 0.02 s, is one piece, so the task's numbers do not depend on this setting.
MAX_FIRST_STEP = 0.02

_SOLVE_IVP_METHODS = ("DOP853", "RK45", "RK23", "LSODA", "Radau", "BDF")


def _integrate(y, torque, duration, params, rtol=1e-10, atol=1e-12, method=None):
    """:func:`simulate` without input checks, in place on ``y`` (2, N); ``torque`` (N,) in N m."""
    if duration == 0.0 or y.shape[1] == 0:
        return y
    inertia = params.m * params.l**2
    a = -params.mu / inertia  # omega' = a omega + b sin(theta) + c
    b = params.m * params.g * params.l / inertia
    c = torque / inertia
    if method is None:
        # long durations in equal pieces of at most MAX_FIRST_STEP: a first trial step much longer
        # than the task's 0.02 s can be accepted by the error estimate with a larger true error
        # (seen: 2e-8 rad after one 0.25 s step at omega = 9 rad/s, rtol 1e-10)
        pieces = max(1, int(np.ceil(duration / MAX_FIRST_STEP - 1e-9)))
        for _ in range(pieces):
            _dop853_rows(y, c, a, b, duration / pieces, rtol, atol)
        return y
    y[:] = _solve_ivp_rows(y, c, a, b, duration, rtol, atol, method)
    return y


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
# The swing-up task, batched (the experiments' hot path)
# ----------------------------------------------------------------------------------------------

#: Half-width of the "up" region: the pendulum counts as up while |wrap(theta)| < pi/4.
UP_ANGLE = np.pi / 4


def _steps_of(name: str, duration: float, dt: float) -> int:
    """``duration / dt`` as an integer number of control steps (it must be a whole number)."""
    k = round(duration / dt)
    if abs(k * dt - duration) > 1e-9 * max(1.0, duration):
        raise ValueError(f"{name} must be a whole number of control steps dt = {dt}, "
                         f"got {duration!r}")
    return int(k)


class PendulumSwingUpBatch:
    """``n`` independent swing-up tasks, stepped together with one :func:`simulate` call per step.

    This is the vectorised form of :class:`PendulumSwingUp` (see there for the task); the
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
                 trial_duration: float = 20.0, penalty_duration: float = 1.0,
                 theta_limit: float = 5 * np.pi):
        self.n = check_int("n", n, lo=1)
        self.params = _check_params(params)
        self.dt = check_positive("dt", dt)
        self.trial_duration = check_positive("trial_duration", trial_duration)
        self.penalty_duration = check_positive("penalty_duration", penalty_duration)
        self.theta_limit = check_positive("theta_limit", theta_limit)
        self.trial_steps = _steps_of("trial_duration", self.trial_duration, self.dt)
        self.penalty_steps = _steps_of("penalty_duration", self.penalty_duration, self.dt)
        if self.trial_steps < 1 or self.penalty_steps < 1:
            raise ValueError(f"trial_duration and penalty_duration must be at least one step "
                             f"dt = {self.dt}, got {trial_duration!r}, {penalty_duration!r}")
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

    def _rows(self, rows) -> np.ndarray:
        if rows is None:
            return np.arange(self.n)
        r = np.asarray(rows)
        if r.dtype == bool:
            if r.shape != (self.n,):
                raise ValueError(f"rows as a boolean mask must have shape ({self.n},), "
                                 f"got {r.shape}")
            return np.flatnonzero(r)
        if r.dtype.kind not in "iu" or r.ndim > 1:
            raise ValueError(f"rows must be None, a boolean mask or an index array, got {rows!r}")
        r = r.reshape(-1)
        if r.size and (r.min() < -self.n or r.max() >= self.n):
            raise ValueError(f"rows must be indices in [0, {self.n}), got {rows!r}")
        return np.unique(r % self.n)

    def reset(self, rngs, rows=None, *, state=None) -> np.ndarray:
        """Start a new trial in the given rows; return the observation of **all** rows, (n, 2).

        Parameters
        ----------
        rngs : sequence of numpy.random.Generator, length n, or one Generator, or None
            Row ``i`` draws its start angle ``rngs[i].uniform(-pi, pi)`` (one generator per row, so
            a row's trials do not depend on the batch composition).  A single Generator is used
            for the reset rows in increasing row order.  May be None when ``state`` is given.
        rows : None, boolean mask (n,) or index array
            The rows to reset; None resets all.
        state : array_like (len(rows), 2), optional
            Start states to use instead of the random draw (for tests and demonstrations).
        """
        idx = self._rows(rows)
        if state is not None:
            s = as_finite("state", state, shape_tail=(2,)).reshape(-1, 2)
            if s.shape[0] not in (1, idx.size):
                raise ValueError(f"state must have shape ({idx.size}, 2), got {np.shape(state)}")
            self._y[:, idx] = np.broadcast_to(s, (idx.size, 2)).T
        else:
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
        _integrate(self._y, torque, self.dt, self.params)
        self.steps += 1
        theta, omega = self._y
        over = self.over_rotated
        # over-rotation on the unwrapped angle; the detecting step starts the penalty
        newly = np.abs(theta) > self.theta_limit
        newly &= ~over
        over |= newly
        pen = self.penalty_left
        pen += newly * self.penalty_steps
        penalised = over.copy()
        # r = cos(theta), or -1 during the penalty
        reward = np.cos(theta)
        reward[penalised] = -1.0
        obs = self._obs
        wrapped = obs[:, 0]
        np.add(theta, np.pi, out=wrapped)
        np.mod(wrapped, 2.0 * np.pi, out=wrapped)
        wrapped -= np.pi  # wrap(theta) in [-pi, pi)
        obs[:, 1] = omega
        # t_up counts |wrap(theta)| < pi/4 before any over-rotation
        self.steps_up += (np.abs(wrapped) < UP_ANGLE) & ~over
        active = pen > 0
        active &= penalised
        pen -= active
        done = active & (pen == 0)
        done |= (self.steps == self.trial_steps) & ~over
        info = {
            "t_up": self.steps_up * self.dt,
            "over_rotated": over.copy(),
            "in_penalty": over & (pen > 0),
            "penalised": penalised,
            "time": self.steps * self.dt,
        }
        obs = obs.copy()
        return obs, reward, done, info


# ----------------------------------------------------------------------------------------------
# The swing-up task as a Gymnasium environment
# ----------------------------------------------------------------------------------------------


class _Box:
    """Stand-in for ``gymnasium.spaces.Box`` when gymnasium is not installed."""

    def __init__(self, low, high, shape=None, dtype=np.float32):
        self.dtype = np.dtype(dtype)
        shape = tuple(shape) if shape is not None else np.shape(low)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), shape).copy()
        self.shape = shape

    def contains(self, x) -> bool:
        x = np.asarray(x)
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))

    def sample(self, rng=None):
        rng = np.random.default_rng() if rng is None else rng
        lo = np.where(np.isfinite(self.low), self.low, -1.0)
        hi = np.where(np.isfinite(self.high), self.high, 1.0)
        return rng.uniform(lo, hi).astype(self.dtype)

    def __repr__(self):
        return f"Box({self.low}, {self.high}, {self.shape}, {self.dtype})"


def _box(low, high, shape):
    low = np.broadcast_to(np.asarray(low, np.float32), shape).copy()
    high = np.broadcast_to(np.asarray(high, np.float32), shape).copy()
    if _spaces is not None:
        return _spaces.Box(low=low, high=high, shape=shape, dtype=np.float32)
    return _Box(low, high, shape, np.float32)


class PendulumSwingUp(_EnvBase):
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

    :class:`PendulumSwingUpBatch` is the same task for ``n`` pendulums at once.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, params: PendulumParams = _DEFAULT_PARAMS, dt: float = 0.02,
                 trial_duration: float = 20.0, render_mode: str | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self._batch = PendulumSwingUpBatch(1, params, dt, trial_duration)
        self.params = self._batch.params
        self.dt = self._batch.dt
        self.trial_duration = self._batch.trial_duration
        self.action_space = _box(-1.0, 1.0, (1,))
        self.observation_space = _box([-np.pi, -np.inf], [np.pi, np.inf], (2,))
        self._last_u = 0.0
        self._fig = None
        if _gym is None:
            self._rng = np.random.default_rng()

    if _gym is None:  # pragma: no cover - only without gymnasium

        @property
        def np_random(self) -> np.random.Generator:
            return self._rng

    # convenience views of the single row
    @property
    def state(self) -> np.ndarray:
        """The state (2,): unwrapped theta and omega (a copy)."""
        return self._batch.state[0].copy()

    @property
    def t_up(self) -> float:
        return float(self._batch.t_up[0])

    @property
    def time(self) -> float:
        return float(self._batch.time[0])

    @property
    def over_rotated(self) -> bool:
        return bool(self._batch.over_rotated[0])

    def _obs(self, obs64) -> np.ndarray:
        o = np.asarray(obs64[0], dtype=np.float32)
        # float32 rounding can carry a wrapped angle just below pi up to float32(pi); keep it inside
        return np.clip(o, self.observation_space.low, self.observation_space.high)

    def _info(self, info=None) -> dict:
        b = self._batch
        return {
            "t_up": float(b.t_up[0]),
            "over_rotated": bool(b.over_rotated[0]),
            "in_penalty": bool(b.over_rotated[0] and b.penalty_left[0] > 0),
            "time": float(b.time[0]),
        }

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if _gym is not None:
            super().reset(seed=seed)
        elif seed is not None:  # pragma: no cover
            self._rng = np.random.default_rng(seed)
        state = None
        if options and "state" in options:
            state = np.asarray(options["state"], dtype=float).reshape(1, 2)
        obs = self._batch.reset([self.np_random], state=state)
        self._last_u = 0.0
        return self._obs(obs), self._info()

    def step(self, action):
        a = as_finite("action", action).reshape(-1)
        if a.size != 1:
            raise ValueError(f"action must have shape (1,), got {np.shape(action)}")
        self._last_u = float(np.clip(a[0], -1.0, 1.0))
        obs, reward, done, _info = self._batch.step(a)
        terminated = bool(done[0] and self._batch.over_rotated[0])
        truncated = bool(done[0] and not self._batch.over_rotated[0])
        return self._obs(obs), float(reward[0]), terminated, truncated, self._info()

    def render(self):
        if self.render_mode is None:
            if _gym is not None:
                _gym.logger.warn("render() called without render_mode; use render_mode='rgb_array'")
            return None
        return _render_frame(self, self._batch.state[0, 0], self._last_u, self.time)

    def close(self):
        self._fig = None
        if _gym is not None:
            super().close()


# ----------------------------------------------------------------------------------------------
# Drawing
# ----------------------------------------------------------------------------------------------


def _pendulum_figure(l: float, size_px: int = 500):
    """A matplotlib Figure on an Agg canvas (no pyplot, no global state) and its moving artists."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(size_px / 100, size_px / 100), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    r = 1.25 * l
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.add_patch(_circle((0, 0), l, fill=False, ls=":", color="0.8"))
    # the "up" sector |theta| < pi/4
    ax.plot([0, -l * np.sin(UP_ANGLE)], [0, l * np.cos(UP_ANGLE)], color="0.85", lw=1)
    ax.plot([0, l * np.sin(UP_ANGLE)], [0, l * np.cos(UP_ANGLE)], color="0.85", lw=1)
    (rod,) = ax.plot([], [], color="tab:blue", lw=6, solid_capstyle="round")
    (bob,) = ax.plot([], [], "o", color="tab:red", ms=18)
    ax.plot([0], [0], "ko", ms=6)
    text = ax.text(-r * 0.95, r * 0.95, "", fontsize=12, family="monospace", va="top")
    torque = ax.barh([-r * 0.9], [0.0], height=0.08 * l, color="tab:orange")[0]
    return fig, rod, bob, text, torque


def _circle(xy, radius, **kw):
    from matplotlib.patches import Circle

    return Circle(xy, radius, **kw)


def _draw_state(artists, theta: float, u: float, t: float, l: float):
    _fig, rod, bob, text, torque = artists
    # tip position with theta = 0 upright, counter-clockwise positive
    x, y = -l * np.sin(theta), l * np.cos(theta)
    rod.set_data([0, x], [0, y])
    bob.set_data([x], [y])
    text.set_text(f"t = {t:5.2f} s\nu = {u:+.2f}")
    torque.set_width(-u * l)  # drawn in the direction the torque pushes the tip


def _render_frame(env, theta, u, t):
    if env._fig is None:
        env._fig = _pendulum_figure(env.params.l)
    _draw_state(env._fig, float(theta), float(u), float(t), env.params.l)
    fig = env._fig[0]
    fig.canvas.draw()
    return np.array(fig.canvas.buffer_rgba())[..., :3].copy()


def animate(trajectory_thetas, dt: float, path, *, fps: int = 25, l: float = 1.0,
            commands=None, title: str | None = None):
    """Save a pendulum trajectory as an animated GIF (matplotlib ``PillowWriter``, Agg canvas).

    Parameters
    ----------
    trajectory_thetas : array_like (T,)
        Angles theta (0 upright) sampled every ``dt`` seconds; wrapped or not.
    dt : float
        Sampling interval of the trajectory in s, > 0.
    path : str or Path
        Output file (``.gif``).
    fps : int
        Frames per second of the GIF, >= 1.  Every ``round(1 / (fps dt))``-th sample becomes a
        frame, so the GIF plays in real time (at ``1 / (stride dt)`` frames/s).
    l : float
        Drawn rod length.
    commands : array_like (T,), optional
        Normalised commands to show as a bar and a number.
    title : str, optional
        Written in the top right corner of every frame (what the animation shows).

    Returns
    -------
    pathlib.Path
        The written file.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    th = as_finite("trajectory_thetas", trajectory_thetas).reshape(-1)
    if th.size == 0:
        raise ValueError("trajectory_thetas must contain at least one angle")
    dt = check_positive("dt", dt)
    fps = check_int("fps", fps, lo=1)
    us = np.zeros_like(th) if commands is None else as_finite("commands", commands).reshape(-1)
    if us.shape != th.shape:
        raise ValueError(f"commands must have shape {th.shape}, got {us.shape}")
    stride = max(1, round(1.0 / (fps * dt)))
    frames = np.arange(0, th.size, stride)
    artists = _pendulum_figure(l, size_px=300)
    fig = artists[0]
    if title:
        fig.text(0.98, 0.98, title, ha="right", va="top", fontsize=10)

    def update(i):
        _draw_state(artists, th[i], us[i], i * dt, l)
        return artists[1:]

    anim = FuncAnimation(fig, update, frames=frames, blit=False)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    anim.save(str(path), writer=PillowWriter(fps=max(1, round(1.0 / (stride * dt)))))
    return path


def video(out_path, seconds: float = 10.0, seed: int = 0, fps: int = 25,
          policy: Callable[[np.ndarray], float] | None = None,
          params: PendulumParams = _DEFAULT_PARAMS):
    """Run :class:`PendulumSwingUp` for ``seconds`` and save the motion as a GIF.

    Parameters
    ----------
    out_path : str or Path
        The GIF file to write.
    seconds : float
        Length of the run in s, > 0 (a new trial starts whenever one ends).
    seed : int
        Seed of ``env.reset`` (the start angle).
    fps : int
        GIF frame rate.
    policy : callable obs -> u, optional
        Maps the observation ``[wrap(theta), omega]`` to a normalised command in [-1, 1].  Without
        it the pendulum swings freely (zero torque).
    params : PendulumParams

    Returns
    -------
    pathlib.Path
        The written file.  Used by ``hkrl-edu video pendulum --out FILE.gif``.
    """
    seconds = check_positive("seconds", seconds)
    env = PendulumSwingUp(params=params)
    obs, _ = env.reset(seed=int(seed))
    n = max(1, round(seconds / env.dt))
    thetas = np.empty(n)
    us = np.empty(n)
    for k in range(n):
        u = 0.0 if policy is None else float(np.clip(policy(obs), -1.0, 1.0))
        obs, _r, terminated, truncated, _info = env.step(np.array([u], dtype=np.float32))
        thetas[k] = env.state[0]
        us[k] = u
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
    return animate(thetas, env.dt, out_path, fps=fps, l=params.l, commands=us,
                   title="free swing\nno controller" if policy is None else None)
