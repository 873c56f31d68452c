"""What the environments share with Gymnasium, also when it is not installed.

gymnasium is the optional ``[gym]`` extra (shared/DESIGN.md, "Gymnasium API"): without it the envs
still work, on the stand-ins below.

* :data:`gym`, :data:`spaces`: the gymnasium modules, or None; :data:`EnvBase`: ``gymnasium.Env``
  or ``object``.
* :func:`box`: a float32 ``gymnasium.spaces.Box``, or :class:`Box`, its stand-in.
* :func:`make_rng`: the generator ``gymnasium.Env.reset(seed=...)`` makes.
* :func:`whole_steps`: a duration as a whole number of control steps.
"""

from __future__ import annotations

import numpy as np

try:  # gymnasium is the optional [gym] extra: without it the envs still work.
    import gymnasium as gym
    from gymnasium import spaces

    EnvBase = gym.Env
except ImportError:  # pragma: no cover - exercised only where gymnasium is missing
    gym = None
    spaces = None
    EnvBase = object

__all__ = ["gym", "spaces", "EnvBase", "Box", "box", "make_rng", "whole_steps"]


def make_rng(seed=None) -> np.random.Generator:
    """The generator gymnasium's ``reset(seed=...)`` makes (``gymnasium.utils.seeding.np_random``).

    ``PCG64(SeedSequence(seed))``; ``seed=None`` draws fresh entropy.
    """
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))


class Box:
    """Stand-in for ``gymnasium.spaces.Box`` when gymnasium is not installed.

    The same API as far as the envs and their users need it: ``low``, ``high``, ``shape``,
    ``dtype``, ``contains(x)``, ``seed(seed)`` and ``sample()`` (uniform in the bounds; an infinite
    bound is replaced by +-1).
    """

    def __init__(self, low, high, shape, dtype=np.float32):
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()
        self._rng = make_rng()

    def seed(self, seed=None) -> list:
        self._rng = make_rng(seed)
        return [seed]

    def sample(self) -> np.ndarray:
        lo = np.where(np.isfinite(self.low), self.low, -1.0)
        hi = np.where(np.isfinite(self.high), self.high, 1.0)
        return self._rng.uniform(lo, hi).astype(self.dtype)

    def contains(self, x) -> bool:
        x = np.asarray(x)
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


def box(low, high, shape):
    """A float32 Box of ``shape`` with bounds ``low``, ``high`` (broadcast): gymnasium's, or ours."""
    low = np.broadcast_to(np.asarray(low, np.float32), shape).copy()
    high = np.broadcast_to(np.asarray(high, np.float32), shape).copy()
    if spaces is not None:
        return spaces.Box(low=low, high=high, shape=tuple(shape), dtype=np.float32)
    return Box(low, high, shape, np.float32)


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
