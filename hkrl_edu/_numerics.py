"""Small numerical helpers shared by the package (not equations of the paper).

:func:`wrap_angle` is re-exported by :mod:`hkrl_edu.pendulum` and :mod:`hkrl_edu.ngnet`, where
users meet it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["wrap_angle"]


def wrap_angle(theta):
    """Wrap an angle to [-pi, pi): ``(theta + pi) mod 2 pi - pi``, in float64.  Broadcasts."""
    return np.mod(np.asarray(theta, dtype=float) + np.pi, 2.0 * np.pi) - np.pi
