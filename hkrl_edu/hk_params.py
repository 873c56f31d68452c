"""The homeokinetic controller's parameters and safeguards (used by :mod:`hkrl_edu.hk_controller`).

* :class:`HomeokineticParams`: every parameter of the on-line controller, one documented field
  each; the single source of their defaults.
* The robust mode's safeguards (LpzRobots'): the ``ROBUST_*`` constants, cited in
  ``docs/derivation.md``, and :func:`g_prime_regularised`, the robust mode's g'.
* The exact mode's divergence report: :data:`EXACT_C_BOUND`, :class:`DivergenceError`,
  :class:`DivergenceWarning`.

:mod:`hkrl_edu.hk_controller` re-exports :class:`HomeokineticParams`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hkrl_edu._numerics import clip
from hkrl_edu._numerics import sech2 as _sech2
from hkrl_edu._validate import check_nonnegative
from hkrl_edu.homeokinesis import EPS_C, EPS_D, G_PRIME_FLOOR, LAMBDA_D

__all__ = [
    "ROBUST_Z_CLIP",
    "ROBUST_ETA_CLIP",
    "ROBUST_NU_CLIP",
    "ROBUST_C_CLIP",
    "ROBUST_D_CLIP",
    "ROBUST_C0_CLIP",
    "ROBUST_D0_CLIP",
    "ROBUST_LAMBDA_R",
    "EXACT_C_BOUND",
    "TIMINGS",
    "DivergenceError",
    "DivergenceWarning",
    "g_prime_regularised",
    "HomeokineticParams",
]

# The safeguards of ``mode="robust"`` (docs/derivation.md section 6 and deviation 10). Each is pinned
# by a test in tests/unit/test_safeguards.py that fails when its value or its sign changes.
#: |z| clip inside the regularised g' (LpzRobots' g'(z, eta), InvertMotorSpace/NStep/SeMoX).
ROBUST_Z_CLIP = 3.0
#: |eta_lpz| clip inside the regularised g' (the same LpzRobots formula).
ROBUST_ETA_CLIP = 1.0
#: Element-wise clip of the shift nu before Delta C (InvertMotorNStep clips v to +-1; SeMoX +-3).
ROBUST_NU_CLIP = 1.0
#: Element-wise clip of Delta C (InvertMotorNStep/SeMoX: squashsize = 0.01).
ROBUST_C_CLIP = 0.01
#: Element-wise clip of Delta D (InvertMotorNStep/SeMoX clip Delta A to squashsize = 0.01).
ROBUST_D_CLIP = 0.01
#: Element-wise clip of Delta C0 (InvertMotorNStep/SeMoX clip Delta H to 10 * squashsize = 0.1).
ROBUST_C0_CLIP = 0.1
#: Element-wise clip of Delta D0 (InvertMotorSpace's 0.1 for B; InvertMotorNStep clips B at 0.01).
ROBUST_D0_CLIP = 0.1
#: Default lambda_R of (R R^T + lambda_R I)^{-1} (InvertMotorNStep/SeMoX; InvertMotorSpace has none).
ROBUST_LAMBDA_R = 1e-3
#: ``mode="exact"`` reports divergence when max|C| exceeds this bound or is not finite (the exact
#: rule has no safeguard; with C of order one a C beyond 1e6 is a runaway, not learning).
EXACT_C_BOUND = 1e6


class DivergenceError(FloatingPointError):
    """``mode="exact"`` diverged: C ran over :data:`EXACT_C_BOUND`, or the loop matrix is singular."""


class DivergenceWarning(RuntimeWarning):
    """``mode="exact"`` diverged (``on_divergence="warn"``): C ran over :data:`EXACT_C_BOUND`."""


def g_prime_regularised(z, eta_lpz):
    """LpzRobots' regularised derivative g'(z, eta) = 1 - tanh^2(clip(z, +-3) + clip(eta, +-1)).

    The derivative is taken at the shifted point z + eta (a mean-value-theorem estimate of
    (g(z + eta) - g(z)) / eta), with both arguments clipped (:data:`ROBUST_Z_CLIP`,
    :data:`ROBUST_ETA_CLIP`), then floored at :data:`~hkrl_edu.homeokinesis.G_PRIME_FLOOR`.
    Computed as sech^2 (:func:`hkrl_edu._numerics.sech2`).  The robust mode's g'.

    Parameters
    ----------
    z : array (..., m)
        Controller input z = C x + C0.
    eta_lpz : array (..., m)
        Motor error in LpzRobots' sign convention (actual minus predicted), i.e. minus the paper's eta.
    """
    # g'(z, eta) = sech^2(clip(z, +-3) + clip(eta, +-1)), floored
    return np.maximum(_sech2(clip(z, ROBUST_Z_CLIP) + clip(eta_lpz, ROBUST_ETA_CLIP)), G_PRIME_FLOOR)


#: The two readings of the dC rule's time indices (``docs/derivation.md`` section 4).
TIMINGS = ("lpz", "paper")


@dataclass(frozen=True)
class HomeokineticParams:
    """The homeokinetic controller's parameters, one line each: the single source of their defaults.

    The experiment configs (:class:`~hkrl_edu.experiments.PendulumConfig`, ``HexapodConfig``) build
    one from their fields; ``HomeokineticController(n, m, batch_shape, params)`` takes it.
    Invalid values raise ``ValueError`` naming the field.

    Notes on the fields
    -------------------
    mode
        "exact": g' = 1 - tanh^2, lambda_R = 0, no clipping; the updates are exactly -(eps / 2)
        times the gradients (used by the gradient tests; it can diverge on long runs). "robust":
        LpzRobots' safeguards, g' = 1 - tanh^2(clip(z, +-3) + clip(eta_lpz, +-1)), nu clipped to
        +-1, element-wise update clipping (C, D: +-0.01; C0, D0: +-0.1), lambda_R = 1e-3 (the
        ``ROBUST_*`` constants).
    model_input
        What the model M is fed: "u" the executed command (Eq. 7; the controller's ``step`` then
        needs ``u_prev``), "y" the previous probe K(x_prev) (the paper's Fig. 1 and its 2013
        follow-up).
    timing
        Time indices of the dC, dC0 rule (``docs/derivation.md`` section 4). The update made on
        observing x_{t+1} always uses eta_t from xi_{t+1} = D m_t + D0 - x_{t+1}, R = C_t D_t and
        the model update from the same xi. "lpz": g, g' and x at z_t = C x_t + C0, the step that
        produced the command u_t (LpzRobots' InvertMotorNStep/SeMoX; the gradient of Section 3).
        "paper": the paper's printed indices taken literally (eta_{t-1} with g_{t-2}, g'_{t-2},
        x_{t-2}), i.e. g, g' and x at z_{t-1} = C x_{t-1} + C0, one step older than the step that
        produced u_t. This needs a two-step history, so after construction or ``reset_history``
        the first *two* calls of ``step`` learn nothing (no C, C0, D or D0 update) for the rows
        concerned.
    on_divergence
        What ``mode="exact"`` does when an update takes max|C| over :data:`EXACT_C_BOUND` (or to a
        non-finite value): "warn" issues one :class:`DivergenceWarning` naming the step and the
        quantities and goes on; "raise" raises :class:`DivergenceError` before applying the update
        (C, C0, D, D0 keep their last values). Either way a singular loop matrix R R^T raises
        :class:`DivergenceError`. Robust mode never checks (its clipping bounds every update).
    """

    eps_C: float = EPS_C  #: controller rate, >= 0 (paper: 0.01 pendulum, 0.1 hexapod)
    eps_D: float = EPS_D  #: model rate, >= 0 (not in the paper); D0 learns at 0.2 eps_D
    c_init: float = 1.0  #: initial C = c_init I_{m x n} (LpzRobots' InvertMotorNStep default)
    mode: str = "robust"  #: "robust" (LpzRobots' safeguards) or "exact" (see the notes)
    model_input: str = "u"  #: "u" (the executed command, Eq. 7) or "y" (the probe, Fig. 1)
    lambda_R: float | None = None  #: regularisation of R R^T, >= 0; None: 0 exact, 1e-3 robust
    lambda_D: float = LAMBDA_D  #: regularisation of the pseudo-inverse of D (Eq. 9), >= 0
    sensor_noise: float = 0.0  #: std of Gaussian noise added to every sensor in step(), >= 0
    timing: str = "lpz"  #: the dC rule's time indices, "lpz" or "paper" (see the notes)
    on_divergence: str = "warn"  #: exact mode's runaway C: "warn" or "raise" (see the notes)

    def __post_init__(self):
        # frozen: validated values are written back through object.__setattr__
        for name in ("eps_C", "eps_D", "lambda_D", "sensor_noise"):
            object.__setattr__(self, name, check_nonnegative(name, getattr(self, name)))
        if self.lambda_R is not None:
            object.__setattr__(self, "lambda_R", check_nonnegative("lambda_R", self.lambda_R))
        if self.mode not in ("robust", "exact"):
            raise ValueError(f"mode must be 'robust' or 'exact', got {self.mode!r}")
        if self.model_input not in ("u", "y"):
            raise ValueError(f"model_input must be 'u' or 'y', got {self.model_input!r}")
        if not isinstance(self.timing, str) or self.timing not in TIMINGS:
            raise ValueError(f"timing must be 'lpz' or 'paper', got {self.timing!r}")
        if not isinstance(self.on_divergence, str) or self.on_divergence not in ("warn", "raise"):
            raise ValueError(f"on_divergence must be 'warn' or 'raise', got {self.on_divergence!r}")
        c = float(self.c_init)
        if not np.isfinite(c):
            raise ValueError(f"c_init must be a finite number, got {self.c_init!r}")
        object.__setattr__(self, "c_init", c)
