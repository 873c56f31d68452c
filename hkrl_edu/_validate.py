"""Input checks shared by the package: every error names the parameter and the allowed range."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["as_finite", "check_positive", "check_nonnegative", "check_range", "check_int"]


def as_finite(name: str, value, dtype=float, shape_tail: tuple | None = None) -> np.ndarray:
    """Return ``value`` as an array, raising ValueError if it is not finite or has the wrong tail shape.

    ``shape_tail`` gives the required trailing dimensions (``None`` entries match any size); leading
    dimensions are batch axes and are left free.
    """
    try:
        arr = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array, got {value!r}") from exc
    if shape_tail is not None:
        k = len(shape_tail)
        tail = arr.shape[arr.ndim - k:] if arr.ndim >= k else None
        if tail is None or any(s is not None and s != t for s, t in zip(shape_tail, tail)):
            want = "(..., " + ", ".join("*" if s is None else str(s) for s in shape_tail) + ")"
            raise ValueError(f"{name} must have shape {want}, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite (no NaN or inf), got {value!r}")
    return arr


def check_positive(name: str, value) -> float:
    """A finite scalar > 0."""
    v = float(value)
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def check_nonnegative(name: str, value) -> float:
    """A finite scalar >= 0."""
    v = float(value)
    if not math.isfinite(v) or v < 0:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return v


def check_range(name: str, value, lo: float, hi: float, *, lo_open=False, hi_open=False) -> float:
    """A finite scalar in [lo, hi] (or open at either end)."""
    v = float(value)
    bad = (not np.isfinite(v)) or (v < lo or (lo_open and v == lo)) or (v > hi or (hi_open and v == hi))
    if bad:
        lb, rb = ("(" if lo_open else "["), (")" if hi_open else "]")
        raise ValueError(f"{name} must lie in {lb}{lo}, {hi}{rb}, got {value!r}")
    return v


def check_int(name: str, value, lo: int = 1, hi: int | None = None) -> int:
    """An integer in [lo, hi]."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer >= {lo}, got {value!r}")
    v = int(value)
    if v < lo or (hi is not None and v > hi):
        rng = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise ValueError(f"{name} must be an integer {rng}, got {value!r}")
    return v


def whole_steps(name: str, duration: float, dt: float) -> int:
    """``duration / dt`` as a whole number >= 1 of control steps ``dt``, or ValueError naming ``name``.

    A duration counts as whole when ``round(duration / dt) * dt`` is within ``1e-9 max(1, duration)``
    of it (so 20 s at dt = 0.02 s is 1000 steps despite rounding).
    """
    k = round(duration / dt)
    if k < 1 or abs(k * dt - duration) > 1e-9 * max(1.0, duration):
        raise ValueError(f"{name} must be a whole number >= 1 of control steps dt = {dt:g} s "
                         f"({dt:g}, {2 * dt:g}, {3 * dt:g}, ... s), got {duration!r}")
    return int(k)


def box(low, high, shape):
    """A float32 ``gymnasium.spaces.Box`` of ``shape`` with bounds ``low``, ``high`` (broadcast)."""
    from gymnasium import spaces

    low = np.broadcast_to(np.asarray(low, np.float32), shape).copy()
    high = np.broadcast_to(np.asarray(high, np.float32), shape).copy()
    return spaces.Box(low=low, high=high, shape=tuple(shape), dtype=np.float32)
