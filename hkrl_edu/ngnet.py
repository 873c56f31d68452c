r"""Normalised Gaussian network (NGnet) on a regular grid: Eq. (2) of the paper.

The actor and the critic are both NGnets (Doya 2000, Section 2.3; the paper, Section 4):

.. math::

    A(x; w) = N(x) \sum_i w_i \exp\Big(-\sum_d \frac{(x_d - \mu_{i,d})^2}{2\rho_d^2}\Big),\qquad
    N(x) = \Big(\sum_i \exp\Big(-\sum_d \frac{(x_d - \mu_{i,d})^2}{2\rho_d^2}\Big)\Big)^{-1}.

The paper writes one isotropic width, :math:`\|x - \mu_i\|^2 / 2\rho_i^2`; the code, like Doya's
:math:`\exp(-\|s_k^\top (x - c_k)\|^2)`, has one width per dimension :math:`d` (the same for every
centre), :math:`\exp(-\sum_d ((x_d - \mu_{i,d}) / \Delta_d)^2)` with :math:`\Delta_d` the grid
spacing times a width factor, so :math:`\rho_d = \Delta_d / \sqrt 2` (docs/derivation.md, item 26).  The
pendulum's two axes have different units (rad and rad/s), so one width would not fit both.  Because
the Gaussian of a grid factorises over dimensions, so does the normalised basis,
:math:`b_i(x) = \prod_d b^{(d)}_{i_d}(x_d)`, with each 1-D factor normalised on its own axis.  The
code uses that: ``D`` one-dimensional softmax-like factors and an outer product, instead of
``prod n_d`` exponentials.

A periodic axis (the pendulum angle) uses wrapped differences ``wrap(x - mu)`` in
:math:`[-\pi, \pi)`, so the state space is a cylinder, as in Doya (2000).

Grids may carry leading "axis" dimensions: the hexapod has twelve independent 2-D NGnets (one per
joint axis), evaluated in one call by giving the centres shape ``(12, n_d)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from hkrl_edu._numerics import wrap_angle  # re-exported: the periodic axis's wrapped differences
from hkrl_edu._validate import as_finite, check_int, check_positive
from hkrl_edu.equations import equation

__all__ = ["Grid", "features", "features_dx", "ngnet", "ngnet_dx", "wrap_angle"]


@dataclass(frozen=True)
class Grid:
    """A regular grid of NGnet centres.

    Attributes
    ----------
    centres : tuple of ndarray
        One array per input dimension ``d``, shape ``(*axes, n_d)``: the centre coordinates along
        ``d``.  ``axes`` are optional leading dimensions for several independent NGnets (one per
        hexapod joint axis).
    widths : tuple of ndarray
        One array per dimension, shape ``(*axes,)`` or scalar: :math:`\\Delta_d` in
        ``exp(-((x_d - mu_d) / Delta_d)^2)``.
    periodic : tuple of bool
        Whether dimension ``d`` is an angle with period 2 pi (wrapped differences).
    """

    centres: tuple
    widths: tuple
    periodic: tuple

    @cached_property
    def dims(self) -> int:
        """Number of input dimensions D."""
        return len(self.centres)

    @cached_property
    def axes(self) -> tuple:
        """Leading shape of independent NGnets (``()`` for a single one); read on every step, so
        computed once (the grid is immutable)."""
        return np.shape(self.centres[0])[:-1]

    @property
    def size(self) -> int:
        """Number of basis functions K = prod n_d of one NGnet."""
        return int(np.prod([np.shape(c)[-1] for c in self.centres]))

    @classmethod
    def regular(cls, lows, highs, counts, periodic=None, width_factor: float = 1.0) -> Grid:
        """A grid with ``counts[d]`` centres per dimension over ``[lows[d], highs[d]]``.

        ``lows`` and ``highs`` may be arrays of shape ``(*axes, D)`` for several NGnets.  On a
        periodic axis the centres are ``low + k (high - low) / n`` (k = 0..n-1, so ``low`` and
        ``high`` are the same point); otherwise ``linspace(low, high, n)``.  Widths are the grid
        spacing times ``width_factor``.
        """
        lows = np.asarray(lows, dtype=float)
        highs = np.asarray(highs, dtype=float)
        D = lows.shape[-1]
        counts = tuple(check_int(f"counts[{d}]", int(c), lo=2) for d, c in enumerate(counts))
        if len(counts) != D or highs.shape != lows.shape:
            raise ValueError(f"lows, highs and counts must describe the same {D} dimensions")
        if np.any(highs <= lows):
            raise ValueError(f"highs must exceed lows, got lows={lows}, highs={highs}")
        check_positive("width_factor", width_factor)
        periodic = tuple(bool(p) for p in (periodic or (False,) * D))
        centres, widths = [], []
        for d in range(D):
            lo, hi, n = lows[..., d], highs[..., d], counts[d]
            if periodic[d]:
                k = np.arange(n)
                c = lo[..., None] + (hi - lo)[..., None] * k / n
                spacing = (hi - lo) / n
            else:
                t = np.linspace(0.0, 1.0, n)
                c = lo[..., None] + (hi - lo)[..., None] * t
                spacing = (hi - lo) / (n - 1)
            centres.append(c)
            widths.append(width_factor * spacing)
        return cls(tuple(centres), tuple(widths), periodic)

    @classmethod
    def pendulum(cls, n: int = 15, omega_max: float = 2 * np.pi, width_factor: float = 1.0) -> Grid:
        """The paper's 15 x 15 grid over theta in [-pi, pi) (periodic) x omega in [-2 pi, 2 pi]."""
        return cls.regular([-np.pi, -omega_max], [np.pi, omega_max], (n, n), (True, False),
                           width_factor)

    @classmethod
    def hexapod(cls, limits, n: int = 15, omega_max: float = 1.25 * np.pi,
                width_factor: float = 1.0) -> Grid:
        """Per-axis 15 x 15 grids over [-limit, limit] x [-5 pi/4, 5 pi/4] (the paper, Sec. 4.2).

        ``limits`` has one entry per joint axis (pi/8 for lift, pi/4 for swing).
        """
        lim = np.asarray(limits, dtype=float)
        lows = np.stack([-lim, np.full_like(lim, -omega_max)], axis=-1)
        highs = np.stack([lim, np.full_like(lim, omega_max)], axis=-1)
        return cls.regular(lows, highs, (n, n), (False, False), width_factor)

    @cached_property
    def _stacked(self):
        """Centres (*axes, D, n) and widths (*axes, D, 1) of all dimensions at once, if every
        dimension has the same number n of centres (else None); built once (the grid is immutable).
        """
        if len({np.shape(c)[-1] for c in self.centres}) != 1:
            return None
        centres = np.stack([np.asarray(c, dtype=float) for c in self.centres], axis=-2)
        widths = np.stack([np.broadcast_to(np.asarray(w, dtype=float), self.axes)
                           for w in self.widths], axis=-1)[..., None]
        return centres, widths

    def _check_x(self, x):
        return as_finite("x", x, shape_tail=tuple(self.axes) + (self.dims,))


def _axis_factors(x, grid: Grid, with_grad: bool):
    """1-D normalised factors b^(d) (..., n_d) and, optionally, their derivatives d b^(d)/d x_d.

    All D dimensions are computed in one set of array operations when they have the same number of
    centres (the paper's 15 x 15 grids), otherwise one dimension at a time; the numbers are the same.
    """
    stacked = grid._stacked
    if stacked is None:
        factors = [_factor(x[..., d, None], grid.centres[d], np.asarray(grid.widths[d])[..., None],
                           grid.periodic[d], with_grad) for d in range(grid.dims)]
        return [f[0] for f in factors], [f[1] for f in factors]
    centres, widths = stacked
    diff = x[..., None] - centres  # (..., *axes, D, n)
    for d in range(grid.dims):
        if grid.periodic[d]:
            diff[..., d, :] = wrap_angle(diff[..., d, :])
    b, db = _factor(diff, None, widths, False, with_grad)
    out = [b[..., d, :] for d in range(grid.dims)]
    return out, ([db[..., d, :] for d in range(grid.dims)] if with_grad else [])


def _factor(x, centres, width, periodic, with_grad):
    """One 1-D normalised factor b_k = a_k / sum_j a_j, a_k = exp(-((x - mu_k)/Delta)^2), over the
    last axis, and (optionally) its derivative; ``centres=None`` means ``x`` is already x - mu."""
    diff = x if centres is None else x - centres
    if periodic:
        diff = wrap_angle(diff)
    q = diff / width
    # a_k = exp(-q_k^2 - max_j(-q_j^2)) = exp(min_j q_j^2 - q_k^2): the exponents shifted by their
    # max for numerical safety (negation is exact, so these are the bits of the shifted logits)
    sq = q * q
    a = np.exp(_min_last(sq) - sq)
    b = a / a.sum(axis=-1, keepdims=True)
    if not with_grad:
        return b, None
    # d log a_k / dx = -2 (x - mu_k) / Delta^2;  db_k/dx = b_k (g_k - sum_j b_j g_j)
    gk = -2.0 * q / width
    return b, b * (gk - (b * gk).sum(axis=-1, keepdims=True))


def _min_last(a):
    """``a.min(axis=-1, keepdims=True)``, computed on a copy with the last axis first.

    numpy reduces a short last axis one row at a time (slow for the pendulum's 100 rows of 15
    centres), but a first axis element-wise across rows; the minimum is exact either way.
    """
    return np.minimum.reduce(np.ascontiguousarray(np.moveaxis(a, -1, 0)), axis=0)[..., None]


def _outer(factors):
    """prod_d b^(d) over all index combinations, (..., n_0 n_1 ...): the basis of Eq. (2).

    Each entry is one product of two numbers, so every way of forming them gives the same bits;
    einsum's outer product is the cheapest of them at the pendulum's sizes (50 x 15 x 15).
    """
    b = factors[0]
    for f in factors[1:]:
        b = np.einsum("...i,...j->...ij", b, f).reshape(*b.shape[:-1], -1)
    return b


def features(x, grid: Grid) -> np.ndarray:
    """Normalised basis b(x) = N(x) a(x) of Eq. (2), shape ``(..., *axes, K)``; it sums to 1.

    This is also the gradient of Eq. (2) with respect to its weights, dA/dw_i = b_i(x).
    """
    x = grid._check_x(x)
    return _outer(_axis_factors(x, grid, False)[0])


def features_dx(x, grid: Grid) -> np.ndarray:
    """Derivatives d b_i / d x_d, shape ``(..., *axes, K, D)``."""
    x = grid._check_x(x)
    facs, grads = _axis_factors(x, grid, True)
    cols = []
    for d in range(grid.dims):
        parts = [grads[e] if e == d else facs[e] for e in range(grid.dims)]
        cols.append(_outer(parts))
    return np.stack(cols, axis=-1)


@equation("2", r"A(x; w^A) = N(x) \sum_i w_i^A \exp\Big(-\sum_d \frac{(x_d - \mu_{i,d})^2}{2\rho_d^2}\Big),"
               r"\quad N(x) = \Big(\sum_i \exp\big(-\sum_d \tfrac{(x_d - \mu_{i,d})^2}{2\rho_d^2}\big)\Big)^{-1}")
def ngnet(w, b):
    r"""Eq. (2): output of the normalised Gaussian network, A(x; w) = sum_i w_i b_i(x).

    Parameters
    ----------
    w : ndarray, shape (..., K)
        Weights :math:`w_i` (one NGnet) or (..., *axes, K) for several.
    b : ndarray, shape (..., K)
        Normalised basis :math:`b_i(x) = N(x) \exp(-\sum_d (x_d - \mu_{i,d})^2 / 2\rho_d^2)` (one
        width per dimension d; a periodic dimension uses the wrapped difference) from
        :func:`features`; it is also :math:`\partial A / \partial w_i`.

    Returns
    -------
    ndarray, shape (...,)
        :math:`A(x; w)`.
    """
    # A = N(x) sum_i w_i exp(...) = sum_i w_i b_i(x)
    return np.einsum("...k,...k->...", w, b)


def ngnet_dx(w, x, grid: Grid) -> np.ndarray:
    """dA/dx of Eq. (2), shape ``(..., *axes, D)``: sum_i w_i d b_i / d x (used for the Jacobian)."""
    return np.einsum("...k,...kd->...d", w, features_dx(x, grid))
