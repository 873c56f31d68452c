r"""Coloured probing noise: the "RL" baseline's probe n_t in Eq. (1).

The paper uses "coloured noise with a correlation length of 0.1"; Doya (2000) writes the low-pass
filter :math:`\tau_n \dot n = -n + N(t)`.  We take the Ornstein-Uhlenbeck process with correlation
time :math:`\tau_n = 0.1` s and unit stationary variance, and discretise it *exactly* on the control
grid (docs/design.md, "Probing noise"):

.. math::  n_{t+\Delta t} = a\, n_t + \sqrt{1 - a^2}\, N_t, \qquad a = e^{-\Delta t / \tau_n},
           \qquad N_t \sim \mathcal N(0, 1).

Its autocorrelation is :math:`E[n_t n_{t+k\Delta t}] = a^k = e^{-k \Delta t/\tau_n}` and its
stationary variance is 1, whatever :math:`\Delta t`.  An Euler discretisation of the same SDE with
N(0, 1) increments has stationary variance :math:`(\Delta t/\tau_n)/(2 - \Delta t/\tau_n)` instead
(0.11 for dt = 0.02, tau_n = 0.1), which learned much worse in our pendulum prototype.
"""

from __future__ import annotations

import functools

import numpy as np

from hkrl_edu._numerics import row_mask
from hkrl_edu._validate import as_finite, check_positive
from hkrl_edu.equations import equation

__all__ = ["TAU_N", "coloured_noise_step", "ColouredNoise"]

#: Correlation time of the probing noise in s: the paper's "correlation length of 0.1".
TAU_N = 0.1


@equation("noise", r"n_{t+\Delta t} = e^{-\Delta t/\tau_n} n_t + \sqrt{1 - e^{-2\Delta t/\tau_n}}\,"
                   r"N_t,\quad N_t \sim \mathcal{N}(0, 1)")
def coloured_noise_step(n, N, dt: float, tau_n: float = TAU_N):
    r"""Eq. (noise): one exact Ornstein-Uhlenbeck step of the coloured probing noise.

    :math:`n_{t+\Delta t} = a n_t + \sqrt{1 - a^2} N_t` with :math:`a = e^{-\Delta t/\tau_n}`.
    The stationary law is :math:`\mathcal N(0, 1)` (variance exactly 1) and the autocorrelation at
    lag :math:`k \Delta t` is :math:`e^{-k\Delta t/\tau_n}`.

    Parameters
    ----------
    n : array_like, shape (...)
        Current noise value :math:`n_t`.
    N : array_like, shape (...)
        Independent standard normal draws :math:`N_t` (broadcast with ``n``).
    dt : float, > 0
        Control time step :math:`\Delta t` in seconds.
    tau_n : float, > 0
        Correlation time :math:`\tau_n` in seconds (the paper's "correlation length of 0.1").

    Returns
    -------
    ndarray
        :math:`n_{t+\Delta t}`.
    """
    a, b = _ou_coefficients(float(dt), float(tau_n))
    # n_{t + dt} = a n_t + sqrt(1 - a^2) N_t
    return a * np.asarray(n) + b * np.asarray(N)


@functools.lru_cache(maxsize=16)
def _ou_coefficients(dt, tau_n):
    """(a, sqrt(1 - a^2)) with a = exp(-dt / tau_n), checked and computed once per (dt, tau_n)
    (every control step asks for the same two numbers)."""
    check_positive("dt", dt)
    check_positive("tau_n", tau_n)
    a = np.exp(-dt / tau_n)
    return a, np.sqrt(1.0 - a * a)


class ColouredNoise:
    """A batch of independent coloured-noise probes driven by :func:`coloured_noise_step`.

    Parameters
    ----------
    shape : tuple
        Shape of the noise, e.g. ``(B,)`` for B pendulums or ``(12,)`` for the hexapod's axes.
    dt, tau_n : float
        As in :func:`coloured_noise_step`.

    The value is drawn from the stationary law N(0, 1) on :meth:`reset` (every trial start).
    """

    def __init__(self, shape, dt: float = 0.02, tau_n: float = TAU_N):
        self.shape = tuple(np.atleast_1d(shape).astype(int)) if np.ndim(shape) else (int(shape),)
        self.dt = check_positive("dt", dt)
        self.tau_n = check_positive("tau_n", tau_n)
        self.value = np.zeros(self.shape)

    def reset(self, rng: np.random.Generator | None = None, rows=None, *, N=None) -> np.ndarray:
        """Draw ``value`` (or the given rows of it) from the stationary N(0, 1).

        ``rows`` selects along the first axis: None (all), a boolean mask or indices
        (:func:`~hkrl_edu._numerics.row_mask`). The standard-normal draws come from ``N`` (the
        full shape, or the rows' shape, in increasing row order) if given, else from ``rng``.
        """
        if rows is None:
            self.value = self._draws("N", N, rng, self.shape)
        else:
            idx = np.flatnonzero(row_mask(rows, self.shape[:1]))
            self.value[idx] = self._draws("N", N, rng, (len(idx),) + self.shape[1:])
        return self.value

    def step(self, rng: np.random.Generator | None = None, *, N=None) -> np.ndarray:
        """Advance by one control step and return the new value (draws from ``N`` or ``rng``)."""
        self.value = coloured_noise_step(self.value, self._draws("N", N, rng, self.shape),
                                         self.dt, self.tau_n)
        return self.value

    @staticmethod
    def _draws(name, N, rng, shape):
        if N is None:
            if not isinstance(rng, np.random.Generator):
                raise ValueError(f"rng must be a numpy.random.Generator when {name} is not given, "
                                 f"got {rng!r}")
            return rng.standard_normal(shape)
        N = np.asarray(N, dtype=float)
        if N.shape != tuple(shape):
            raise ValueError(f"{name} must have shape {tuple(shape)}, got shape {N.shape}")
        return N

    def get_state(self) -> dict:
        return {"value": self.value.copy()}

    def set_state(self, state: dict) -> None:
        self.value = as_finite("state['value']", state["value"]).copy()
