r"""Section 2 and 4: the continuous actor-critic of Doya (2000) as the paper uses it.

Equations: the output function s(x), the control command (1), the actor update (3), the continuous
TD error (4), its backward-Euler form (11), the critic update (12) and the probe-strength schedule
sigma(V).  The NGnet of Eq. (2) is in :mod:`hkrl_edu.ngnet`, the coloured noise in
:mod:`hkrl_edu.noise`.

Rates are applied as Euler steps of the continuous-time rules: a rule
:math:`\dot w = \eta\, \delta\, \partial V/\partial w` becomes
:math:`\Delta w = \eta\, \delta\, \partial V/\partial w\, \Delta t` (REFERENCE.md 8.10).

:class:`ActorCritic` composes these functions for a batch of independent learners (one per
experiment) and holds their weights per batch row.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hkrl_edu._numerics import row_mask
from hkrl_edu._validate import as_finite, check_nonnegative, check_positive
from hkrl_edu.equations import equation
from hkrl_edu.ngnet import Grid, features, ngnet

__all__ = [
    "s", "s_prime", "command", "actor_update", "td_error", "td_error_euler", "critic_update",
    "probe_strength", "ActorCriticParams", "ActorCritic",
]


@equation("s", r"s(x) = \frac{2}{\pi} \arctan\left(\frac{\pi}{2} x\right)")
def s(x):
    r"""Eq. (s): the output function s(x) = (2/pi) arctan(pi x / 2).

    It maps the real line onto (-1, 1), with s(0) = 0, s'(0) = 1 and s(+-inf) = +-1.

    Parameters
    ----------
    x : array_like
        Pre-activation (actor output plus probe), any shape.

    Returns
    -------
    ndarray
        s(x), same shape, in (-1, 1).
    """
    return (2.0 / np.pi) * np.arctan(0.5 * np.pi * np.asarray(x, dtype=float))


def s_prime(x):
    """Derivative of Eq. (s): s'(x) = 1 / (1 + (pi x / 2)^2)."""
    h = 0.5 * np.pi * np.asarray(x, dtype=float)
    return 1.0 / (1.0 + h * h)


@equation("1", r"u_t = U_t(x_t) = s\left(A(x_t; w^A) + \sigma \mathbf{n}_t\right)")
def command(A, n, sigma, u_max: float = 1.0):
    r"""Eq. (1): the control command u = u_max s(A(x; w^A) + sigma n).

    Parameters
    ----------
    A : array_like, shape (...)
        Actor output :math:`A(x_t; w^A)` (Eq. 2).
    n : array_like, shape (...)
        Probing input :math:`\mathbf n_t` (coloured noise, or the homeokinetic K(x), Eq. 5).
    sigma : array_like, shape (...)
        Probe strength :math:`\sigma` (Eq. sigma), >= 0.
    u_max : float, > 0
        Torque limit the normalised command is multiplied by (the paper's Sec. 4.1: "this maximum
        force is multiplied to Eq. 5"); 1 gives the normalised command in (-1, 1).

    Returns
    -------
    ndarray
        :math:`u_t`, in (-u_max, u_max).
    """
    return u_max * s(np.asarray(A) + np.asarray(sigma) * np.asarray(n))


@equation("3", r"\Delta w_i^A = \eta^A \delta_t \mathbf{n}_t "
               r"\frac{\partial A(x_t; w^A)}{\partial w_i^A}")
def actor_update(delta, n, dA_dw, eta_A: float, dt: float):
    r"""Eq. (3): actor update, Delta w^A = eta^A delta n dA/dw^A (times dt, an Euler step).

    The correlation of the TD error :math:`\delta` with the probe :math:`\mathbf n` that shaped the
    command estimates the direction in which the actor output should move (Gullapalli's SRV rule).

    Parameters
    ----------
    delta : array_like, shape (...)
        TD error :math:`\delta_t` (Eq. 11), broadcast against ``n``.
    n : array_like, shape (..., *out)
        The probe that shaped the command whose consequence ``delta`` measures.
    dA_dw : array_like, shape (..., *out, K)
        :math:`\partial A / \partial w^A_i`, the NGnet basis b(x) of the same step.
    eta_A : float, >= 0
        Actor learning rate :math:`\eta^A`.
    dt : float, > 0
        Time step: the continuous rule is applied as an Euler step.

    Returns
    -------
    ndarray, shape (..., *out, K)
        :math:`\Delta w^A`.
    """
    return (eta_A * dt) * (np.asarray(delta) * np.asarray(n))[..., None] * np.asarray(dA_dw)


@equation("4", r"\delta_t = r_t - \frac{1}{\tau} V_t + \dot{V}_t")
def td_error(r, V, V_dot, tau: float):
    r"""Eq. (4): continuous-time TD error, delta = r - V / tau + dV/dt.

    Parameters
    ----------
    r : array_like
        Reward :math:`r_t`.
    V : array_like
        Value :math:`V_t`.
    V_dot : array_like
        Time derivative :math:`\dot V_t`.
    tau : float, > 0
        Discount time constant :math:`\tau` (s).
    """
    return np.asarray(r) - np.asarray(V) / tau + np.asarray(V_dot)


@equation("11", r"\delta(t) = r(t) + \frac{1}{\Delta t}\left[\left(1 - \frac{\Delta t}{\tau}\right)"
                r"V(t) - V(t - \Delta t)\right]")
def td_error_euler(r, V, V_prev, dt: float, tau: float):
    r"""Eq. (11): backward-Euler TD error, delta = r + [(1 - dt/tau) V(t) - V(t - dt)] / dt.

    It is Eq. (4) with :math:`\dot V \approx (V(t) - V(t - \Delta t))/\Delta t`, and tends to
    Eq. (4) as :math:`\Delta t \to 0`.

    Parameters
    ----------
    r : array_like
        Reward :math:`r(t)` for arriving in the state :math:`x(t)`.
    V, V_prev : array_like
        :math:`V(x(t))` and :math:`V(x(t - \Delta t))`.
    dt : float, > 0
        :math:`\Delta t` (s).
    tau : float, > 0
        Discount time constant :math:`\tau` (s).
    """
    return np.asarray(r) + ((1.0 - dt / tau) * np.asarray(V) - np.asarray(V_prev)) / dt


@equation("12", r"\dot{w}_i = \eta^C \delta(t) \frac{\partial V(x(t - \Delta t); w)}{\partial w_i}")
def critic_update(delta, dV_dw_prev, eta_C: float, dt: float):
    r"""Eq. (12): critic update, Delta w = eta^C delta(t) dV(x(t - dt); w)/dw * dt (TD(0)).

    This is Doya's (2000) "single-step eligibility" rule (his Eq. 15), applied as an Euler step.

    Parameters
    ----------
    delta : array_like, shape (...)
        TD error :math:`\delta(t)` (Eq. 11).
    dV_dw_prev : array_like, shape (..., *F)
        :math:`\partial V(x(t-\Delta t))/\partial w`: the NGnet basis of the previous state (or an
        eligibility trace of it).
    eta_C : float, >= 0
        Critic learning rate :math:`\eta^C`.
    dt : float, > 0
        Time step (s).
    """
    g = np.asarray(dV_dw_prev)
    d = np.asarray(delta)
    return (eta_C * dt) * d.reshape(d.shape + (1,) * (g.ndim - d.ndim)) * g


@equation("sigma", r"\sigma = \sigma_0 \min\left\{1, \max\left\{0, \frac{V_1 - V(t)}{V_1 - V_0}"
                   r"\right\}\right\}")
def probe_strength(V, sigma0: float, V0: float, V1: float):
    r"""Eq. (sigma): probe strength sigma = sigma0 min{1, max{0, (V1 - V) / (V1 - V0)}}.

    The probe fades as the expected return approaches its maximum (Gullapalli 1990): sigma = sigma0
    for V <= V0 and sigma = 0 for V >= V1.

    Parameters
    ----------
    V : array_like
        Current value :math:`V(t)`.
    sigma0 : float, >= 0
        Maximal probe strength :math:`\sigma_0`.
    V0, V1 : float, V0 < V1
        The value levels at which the probe is full and vanishes.
    """
    # min{1, max{0, .}} as written (np.minimum/np.maximum: np.clip's result, less overhead)
    return sigma0 * np.minimum(np.maximum((V1 - np.asarray(V)) / (V1 - V0), 0.0), 1.0)


@dataclass(frozen=True)
class ActorCriticParams:
    """The actor-critic's parameters, one line each: the single source of their defaults.

    The defaults are Doya's (2000) pendulum values and the paper's probe schedule; the experiment
    configs (:class:`~hkrl_edu.experiments.PendulumConfig`, ``HexapodConfig``) build one from their
    fields.  Invalid values raise ``ValueError`` naming the field.
    """

    dt: float = 0.02  #: control time step (s), > 0 (the paper's 0.02)
    tau: float = 1.0  #: discount time constant (s), > 0
    eta_A: float = 5.0  #: actor rate, >= 0 (Doya's; the paper gives none)
    eta_C: float = 1.0  #: critic rate, >= 0 (Doya's; the paper gives none)
    sigma0: float = 0.5  #: maximal probe strength, >= 0 (paper)
    V0: float = -1.0  #: value at which the probe is full (paper), < V1
    V1: float = 1.0  #: value at which the probe vanishes (paper)
    u_max: float = 1.0  #: command scale of Eq. (1), > 0; 1 gives the normalised command
    kappa: float | None = None  #: eligibility-trace time constant (s), >= dt; None: TD(0), Eq. (12)

    def __post_init__(self):
        # frozen: validated values are written back through object.__setattr__
        for name, check in (("dt", check_positive), ("tau", check_positive),
                            ("eta_A", check_nonnegative), ("eta_C", check_nonnegative),
                            ("sigma0", check_nonnegative)):
            object.__setattr__(self, name, check(name, getattr(self, name)))
        if not self.V0 < self.V1:
            raise ValueError(f"V0 must be < V1, got V0={self.V0}, V1={self.V1}")
        object.__setattr__(self, "V0", float(self.V0))
        object.__setattr__(self, "V1", float(self.V1))
        object.__setattr__(self, "u_max", check_positive("u_max", self.u_max))
        if self.kappa is not None:
            kappa = check_positive("kappa", self.kappa)
            if kappa < self.dt:
                raise ValueError(f"kappa must be >= dt={self.dt}, got {kappa}")
            object.__setattr__(self, "kappa", kappa)


class ActorCritic:
    """A batch of continuous actor-critic learners (Doya 2000) on NGnet features.

    Shapes: ``B`` independent learners (``batch_shape``), feature arrays ``(B, *F)`` with
    ``F = (K,)`` for one NGnet or ``(axes, K)`` for several (the hexapod's 12 axes).  The actor has
    one output per NGnet (``A`` of shape ``(B,)`` or ``(B, axes)``); the critic is one value per
    learner, the sum of its NGnets' outputs (for the hexapod an additive value over axes).

    Per control step the learner is used as::

        b, V, delta = ac.observe(x, r)      # TD error of the transition just completed; learn
        sigma = ac.sigma(V)
        u = ac.act(b, V, probe, sigma)      # Eq. (1); remembers b, V, probe for the next step

    Parameters
    ----------
    grid : Grid
        NGnet centres and widths (Eq. 2).
    batch_shape : tuple
        Number of independent learners, e.g. ``(50,)``.
    dt, tau, eta_A, eta_C, sigma0, V0, V1, u_max, kappa
        The fields of :class:`ActorCriticParams` (their defaults are there); kept as attributes
        and together as ``params``.  :meth:`from_params` builds the learners from one.  Traces
        (``kappa`` not None) use unit gain, ``e <- (1 - dt/kappa) e + (dt/kappa) grad``
        (PENDULUM.md: Doya's literal gain ``kappa`` cuts the effective rates tenfold).
    """

    def __init__(self, grid: Grid, batch_shape=(1,), *, dt=ActorCriticParams.dt,
                 tau=ActorCriticParams.tau, eta_A=ActorCriticParams.eta_A,
                 eta_C=ActorCriticParams.eta_C, sigma0=ActorCriticParams.sigma0,
                 V0=ActorCriticParams.V0, V1=ActorCriticParams.V1, u_max=ActorCriticParams.u_max,
                 kappa=ActorCriticParams.kappa):
        self.grid = grid
        self.batch_shape = tuple(batch_shape)
        self.params = ActorCriticParams(dt=dt, tau=tau, eta_A=eta_A, eta_C=eta_C, sigma0=sigma0,
                                        V0=V0, V1=V1, u_max=u_max, kappa=kappa)
        p = self.params
        self.dt, self.tau, self.eta_A, self.eta_C = p.dt, p.tau, p.eta_A, p.eta_C
        self.sigma0, self.V0, self.V1, self.u_max, self.kappa = p.sigma0, p.V0, p.V1, p.u_max, p.kappa
        fshape = self.batch_shape + tuple(grid.axes) + (grid.size,)
        self.w_A = np.zeros(fshape)
        self.w_V = np.zeros(fshape)
        self.b_prev = np.zeros(fshape)
        self.V_prev = np.zeros(self.batch_shape)
        self.p_prev = np.zeros(self.batch_shape + tuple(grid.axes))
        self.valid = np.zeros(self.batch_shape, dtype=bool)
        self.e_V = np.zeros(fshape) if self.kappa else None
        self.e_A = np.zeros(fshape) if self.kappa else None

    @classmethod
    def from_params(cls, grid: Grid, batch_shape, params: ActorCriticParams) -> ActorCritic:
        """The learners of ``batch_shape`` on ``grid`` with the parameters ``params``."""
        return cls(grid, batch_shape, dt=params.dt, tau=params.tau, eta_A=params.eta_A,
                   eta_C=params.eta_C, sigma0=params.sigma0, V0=params.V0, V1=params.V1,
                   u_max=params.u_max, kappa=params.kappa)

    # -- pieces ---------------------------------------------------------------------------------
    def features(self, x) -> np.ndarray:
        """NGnet basis b(x) (Eq. 2), shape ``(B, *F)``."""
        return features(x, self.grid)

    def value(self, b) -> np.ndarray:
        """V(x) = sum over NGnets of w^V . b, shape ``(B,)``."""
        V = ngnet(self.w_V, b)
        return V.reshape(self.batch_shape + (-1,)).sum(-1) if self.grid.axes else V

    def actor(self, b) -> np.ndarray:
        """A(x; w^A) (Eq. 2), shape ``(B,)`` or ``(B, axes)``."""
        return ngnet(self.w_A, b)

    def sigma(self, V) -> np.ndarray:
        """Probe strength (Eq. sigma) for the current value."""
        return probe_strength(V, self.sigma0, self.V0, self.V1)

    # -- the per-step protocol ------------------------------------------------------------------
    def observe(self, x, r, learn=True):
        """Features and value of the new state; TD error and learning for the transition just done.

        Parameters
        ----------
        x : ndarray, shape (B, *axes, D)
            The new state x(t).
        r : ndarray, shape (B,)
            The reward r(t) for arriving in x(t).
        learn : bool or ndarray of bool, shape (B,)
            Rows that may learn this step (rows without a previous step never learn).

        Returns
        -------
        b, V, delta : ndarrays
            Basis (B, *F), value (B,), TD error (B,) (zero where nothing was learned).
        """
        b = self.features(x)
        V = self.value(b)
        r = as_finite("r", r)
        mask = self.valid if learn is True else self.valid & np.asarray(learn, dtype=bool)
        # Eq. (11) with V(t - dt) as computed at the previous step
        delta = np.where(mask, td_error_euler(r, V, self.V_prev, self.dt, self.tau), 0.0)
        if mask.any():
            self._learn(delta, mask)
        return b, V, delta

    def _learn(self, delta, mask):
        # delta broadcast against the probe's shape, (B,) or (B, axes)
        d = delta.reshape(delta.shape + (1,) * (self.p_prev.ndim - delta.ndim))
        if self.kappa is None:
            # Eq. (12): critic, on the basis of the previous state
            self.w_V += critic_update(delta, self.b_prev, self.eta_C, self.dt)
            # Eq. (3): actor, correlating delta with the probe that shaped the previous command
            self.w_A += actor_update(d, self.p_prev, self.b_prev, self.eta_A, self.dt)
            return
        # eligibility traces with unit gain: e <- (1 - dt/kappa) e + (dt/kappa) grad
        k = self.dt / self.kappa
        m = mask.reshape(mask.shape + (1,) * (self.e_V.ndim - mask.ndim))
        self.e_V = np.where(m, (1 - k) * self.e_V + k * self.b_prev, self.e_V)
        self.e_A = np.where(m, (1 - k) * self.e_A + k * self.p_prev[..., None] * self.b_prev,
                            self.e_A)
        self.w_V += critic_update(delta, self.e_V, self.eta_C, self.dt)
        # Eq. (3) with the trace of n dA/dw in place of n dA/dw (the probe is inside the trace)
        self.w_A += actor_update(d, 1.0, self.e_A, self.eta_A, self.dt)

    def act(self, b, V, probe, sigma=None, command_fn=None):
        """Eq. (1): command u = u_max s(A + sigma probe); remembers (b, V, probe) for learning.

        ``probe`` has the actor's output shape, ``(B,)`` or ``(B, axes)``.  ``command_fn(A, probe,
        sigma)`` replaces Eq. (1) by another registered form of it (the homeokinetic learner passes
        Eq. (5), :func:`hkrl_edu.homeokinesis.motor_command`); its result is scaled by ``u_max``.
        """
        if sigma is None:
            sigma = self.sigma(V)
        probe = np.asarray(probe, dtype=float)
        sig = np.asarray(sigma)
        sig = sig.reshape(sig.shape + (1,) * (probe.ndim - sig.ndim))
        if command_fn is None:
            u = command(self.actor(b), probe, sig, self.u_max)
        else:
            u = self.u_max * command_fn(self.actor(b), probe, sig)
        self.b_prev, self.V_prev, self.p_prev = b, V, probe
        self.valid = np.ones(self.batch_shape, dtype=bool)
        return u

    def reset_history(self, rows=None):
        """Forget the previous step (trial start): no TD update spans two trials.

        ``rows``: None (all), a boolean mask of batch_shape or indices along the first batch axis
        (:func:`~hkrl_edu._numerics.row_mask`).
        """
        rows_mask = row_mask(rows, self.batch_shape)
        self.valid[rows_mask] = False
        if self.kappa is not None:
            self.e_V[rows_mask] = 0.0
            self.e_A[rows_mask] = 0.0

    # -- checkpoints ----------------------------------------------------------------------------
    _STATE = ("w_A", "w_V", "b_prev", "V_prev", "p_prev", "valid", "e_V", "e_A")

    def get_state(self) -> dict:
        """All arrays needed to continue bitwise-exactly (copies)."""
        return {k: getattr(self, k).copy() for k in self._STATE if getattr(self, k) is not None}

    def set_state(self, state: dict) -> None:
        for k, v in state.items():
            if k not in self._STATE:
                raise ValueError(f"unknown ActorCritic state key {k!r}")
            setattr(self, k, np.array(v))
