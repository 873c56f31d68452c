"""The vectorised Dormand-Prince 8(5,3) stepper behind :func:`hkrl_edu.pendulum.simulate` (private).

It integrates the pendulum's equation of motion, written per column ``j`` of a (2, N) array as

    theta' = omega,    omega' = a omega + b sin(theta) + c,

with ``a = -mu / (m l^2)``, ``b = g / l`` and ``c = u / (m l^2)`` (``m l^2 theta'' = -mu omega +
m g l sin(theta) + u``).  :func:`integrate` is the entry point; :func:`simulate` in
:mod:`hkrl_edu.pendulum` checks its inputs and calls it, and so does the batched task.

Why this method
---------------
Measured by ``benchmarks/bench_pendulum.py`` on the 2-core Xeon VM: 50 pendulums, one 0.02 s control
step, rtol 1e-10, atol 1e-12.  scipy's ``solve_ivp`` on the flattened batch costs about 140 us with
DOP853 and ``first_step = dt`` (one 12-stage step covers the whole 0.02 s at this tolerance), 190 us
with RK45 (about three steps), 350 us with LSODA and 3 ms with Radau (the problem is not stiff, so
implicit methods only add Jacobians and Newton iterations).  DOP853 is therefore the scheme.
solve_ivp's controller, however, uses one RMS error norm over the whole flattened batch, so a
pendulum's result would depend (within the tolerance) on which other pendulums share the call.
:func:`integrate` runs the same DOP853 tableau and the same controller (error norm, safety factor
0.9, step factors in [0.2, 10]) on each pendulum separately, using only element-wise numpy
operations, so a pendulum's numbers are bit for bit those of a one-pendulum call whatever the batch
(on a given machine and numpy).  Without the solve_ivp bookkeeping it is also cheaper: about 90 us
per batched step.  Each call starts with the step ``h = duration`` (durations above
:data:`MAX_FIRST_STEP` = 0.02 s are integrated in equal pieces of at most that length); in the task
(``|omega|`` up to about 20 rad/s) that first step is accepted, with an estimated error around 1e-4
of the tolerance.  Faster pendulums reject it and continue with smaller steps on their own.  No state
is kept between calls.
"""

from __future__ import annotations

import threading

import numpy as np
import scipy.integrate

__all__ = ["MAX_FIRST_STEP", "SOLVE_IVP_METHODS", "integrate"]

#: Longest single integrator call (s); longer durations are integrated in equal pieces.  The task's
#: control step, 0.02 s, is one piece, so the task's numbers do not depend on this setting.
MAX_FIRST_STEP = 0.02

#: The scipy ``solve_ivp`` methods :func:`integrate` can run instead, for comparison.
SOLVE_IVP_METHODS = ("DOP853", "RK45", "RK23", "LSODA", "Radau", "BDF")


def integrate(y, torque, duration, params, rtol=1e-10, atol=1e-12, method=None):
    """Integrate every column of ``y`` (2, N) over ``duration`` under constant torques, in place.

    ``y[0]`` theta, ``y[1]`` omega; ``torque`` (N,) in N m; ``params`` a
    :class:`~hkrl_edu.pendulum.PendulumParams` (m, g, l, mu are read).  No input checks: callers
    check (see :func:`hkrl_edu.pendulum.simulate`).  ``method=None`` is the per-column DOP853 of
    this module; a name of :data:`SOLVE_IVP_METHODS` is one scipy ``solve_ivp`` call on the
    flattened batch.  Returns ``y``.
    """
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
