"""Small numerical helpers shared by the package (not equations of the paper).

All are batch-first: they act on the last one or two axes and broadcast over the leading ones.

* :func:`wrap_angle`, re-exported by :mod:`hkrl_edu.pendulum` and :mod:`hkrl_edu.ngnet`.
* :func:`mv`, :func:`affine`, :func:`solve`, :func:`eye`: batched linear algebra.
* :func:`clip`, :func:`sech2`: element-wise helpers of the homeokinetic equations.
* :func:`rate`: the check of a learning rate, cheap on the hot path.
* :func:`row_mask`: the rows a reset or a trial start acts on (None, a boolean mask or indices).

Only numpy's public API is used (``tests/repo/test_structure.py`` checks the package for private numpy
imports).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from hkrl_edu._validate import check_nonnegative

__all__ = ["wrap_angle", "mv", "affine", "solve", "eye", "clip", "sech2", "rate", "row_mask"]


#: 2 pi, the period of :func:`wrap_angle`.
TWO_PI = 2.0 * np.pi


def wrap_angle(theta):
    """Wrap an angle to [-pi, pi): ``(theta + pi) mod 2 pi - pi``, in float64.  Broadcasts.

    The mod is numpy's (``np.mod``: the result has the divisor's sign), computed as numpy computes
    it, the exact ``fmod`` plus 2 pi where that is negative, but without ``np.mod``'s floor
    division: the same bits, in about three quarters of the time (this runs on every NGnet
    evaluation of the pendulum).
    """
    # mod(t, 2 pi) = fmod(t, 2 pi) (exact) + 2 pi where it is negative;  wrap = mod(theta + pi) - pi
    m = np.fmod(np.asarray(theta, dtype=float) + np.pi, TWO_PI)
    return np.where(m < 0.0, m + TWO_PI, m) - np.pi


def mv(A, v):
    """Matrix-vector product A v over leading batch axes: A (..., p, q), v (..., q) -> (..., p)."""
    return (A @ v[..., None])[..., 0]


def affine(M, v, b):
    """M v + b over leading batch axes."""
    return mv(M, v) + b


def solve(A, b):
    """Solve A y = b over leading batch axes: A (..., k, k), b (..., k) -> y (..., k).

    For k = 1 (the pendulum) this is a division, which is much cheaper than a batched LU solve;
    otherwise ``np.linalg.solve``, which raises ``LinAlgError`` for a singular system.
    """
    if A.shape[-1] == 1:
        return b / A[..., 0, :]
    return np.linalg.solve(A, b[..., None])[..., 0]


@functools.lru_cache(maxsize=64)
def eye(m, dtype):
    """The m x m identity of ``dtype``, built once and shared (read-only)."""
    out = np.eye(m, dtype=dtype)
    out.setflags(write=False)
    return out


def clip(a, c):
    """Element-wise clip of ``a`` to [-c, c] (np.minimum/np.maximum: cheaper than np.clip here)."""
    return np.minimum(np.maximum(a, -c), c)


def sech2(z):
    """sech^2(z) = 1 / cosh^2(z) = 4 e / (1 + e)^2 with e = exp(-2 |z|), accurate to a few ulp.

    ``1 - tanh(z)**2`` cancels: its relative error is about 1e-8 at |z| = 10 and 1e-5 at |z| = 14
    (tanh^2 is within 1e-8 of 1 there); this form has no cancellation and does not overflow.
    """
    e = np.exp(-2.0 * np.abs(z))
    one_e = 1.0 + e
    return 4.0 * e / (one_e * one_e)


def rate(name, value):
    """:func:`~hkrl_edu._validate.check_nonnegative` with a fast path for a finite Python float >= 0.

    Returns the same value as ``check_nonnegative(name, value)`` and raises the same error.
    """
    if type(value) is float and 0.0 <= value < math.inf:
        return value
    return check_nonnegative(name, value)


def row_mask(rows, batch_shape, name="rows"):
    """The rows a reset or a trial start acts on, as a boolean mask of ``batch_shape``.

    The one reading of a ``rows`` argument (the batched pendulum's reset, the learners'
    ``reset_history``, the coloured noise's reset), with one set of error messages.

    Parameters
    ----------
    rows : None, boolean array of shape ``batch_shape``, or 1-D integer index array
        None selects every row. Indices run along the first batch axis, in
        [-batch_shape[0], batch_shape[0] - 1] (negative ones count from the end); their order
        and repeats do not matter.
    batch_shape : tuple of int
        The shape of the batch the rows belong to.
    name : str
        The parameter's name, for the error messages.

    Returns
    -------
    numpy.ndarray of bool, shape ``batch_shape``
        True in the rows selected. A boolean ``rows`` is returned as given (not copied): read it,
        do not write to it.

    Raises
    ------
    ValueError
        For a boolean mask of another shape, indices out of range, or anything else.
    """
    batch_shape = tuple(batch_shape)
    if rows is None:
        return np.ones(batch_shape, dtype=bool)
    arr = np.asarray(rows)
    if arr.dtype == bool:
        if arr.shape != batch_shape:
            raise ValueError(f"{name} must be a boolean mask of shape {batch_shape}, "
                             f"got shape {arr.shape}")
        return arr
    if arr.ndim != 1 or not batch_shape or (arr.size and arr.dtype.kind not in "iu"):
        raise ValueError(f"{name} must be None, a boolean mask of shape {batch_shape} or a 1-D "
                         f"integer index array along the first batch axis, got {rows!r}")
    size = batch_shape[0]
    if arr.size and (arr.min() < -size or arr.max() >= size):
        raise ValueError(f"{name} must be indices in [-{size}, {size - 1}], got {rows!r}")
    mask = np.zeros(batch_shape, dtype=bool)
    mask[arr.astype(np.intp)] = True
    return mask
