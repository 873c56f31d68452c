r"""Section 2 and 4: the continuous actor-critic of Doya (2000) as the paper uses it.

Equations: the output function s(x), the control command (1), the actor update (3), the continuous
TD error (4), its backward-Euler form (11), the critic update (12) and the probe-strength schedule
sigma(V).  The NGnet of Eq. (2) is in :mod:`hkrl_edu.ngnet`, the coloured noise in
:mod:`hkrl_edu.noise`.

Rates are applied as Euler steps of the continuous-time rules: a rule
:math:`\dot w = \eta\, \delta\, \partial V/\partial w` becomes
:math:`\Delta w = \eta\, \delta\, \partial V/\partial w\, \Delta t` (docs/derivation.md, item 21).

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
def actor_update(delta, n, dA_dw, eta_A: float, dt: float, out=None):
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
    out : ndarray, shape (..., *out, K), optional
        Where to write the result (numpy's ``out``: the same bits, no new array; the learners
        reuse one buffer per step).

    Returns
    -------
    ndarray, shape (..., *out, K)
        :math:`\Delta w^A`.
    """
    # Delta w^A = (eta^A dt) delta n dA/dw
    return np.multiply((eta_A * dt) * (np.asarray(delta) * np.asarray(n))[..., None],
                       np.asarray(dA_dw), out=out)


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
def critic_update(delta, dV_dw_prev, eta_C: float, dt: float, out=None):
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
    out : ndarray, shape (..., *F), optional
        Where to write the result (numpy's ``out``, as in :func:`actor_update`).
    """
    g = np.asarray(dV_dw_prev)
    d = np.asarray(delta)
    # Delta w = (eta^C dt) delta(t) dV(x(t - dt))/dw
    return np.multiply((eta_C * dt) * d.reshape(d.shape + (1,) * (g.ndim - d.ndim)), g, out=out)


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
    """The weights of a batch of continuous actor-critic learners (Doya 2000) on NGnet features.

    Shapes: ``B`` independent learners (``batch_shape``), feature arrays ``(B, *F)`` with
    ``F = (K,)`` for one NGnet or ``(axes, K)`` for several (the hexapod's 12 axes).  The actor has
    one output per NGnet (``A`` of shape ``(B,)`` or ``(B, axes)``); the critic is one value per
    learner, the sum of its NGnets' outputs (for the hexapod an additive value over axes).

    One control step, as :meth:`hkrl_edu.agents.Learner.step` writes it::

        b = ac.features(x); V = ac.value(b)            # observe x_t (Eq. 2)
        delta = ac.learn(V, r)                         # TD error (11), critic (12), actor (3)
        u = command(ac.actor(b), n, ac.per_output(ac.sigma(V)))  # Eq. (1)
        ac.remember(b, V, n)                           # what the next step learns from

    Parameters
    ----------
    grid : Grid
        NGnet centres and widths (Eq. 2).
    batch_shape : tuple
        Number of independent learners, e.g. ``(50,)``.
    params : ActorCriticParams, optional
        The rates, time constants and probe schedule (default ``ActorCriticParams()``), validated
        when it is made.  Traces (``kappa`` not None) use unit gain,
        ``e <- (1 - dt/kappa) e + (dt/kappa) grad`` (Doya's literal gain ``kappa`` cuts the
        effective rates tenfold; docs/design.md).
    """

    def __init__(self, grid: Grid, batch_shape=(1,), params: ActorCriticParams | None = None):
        if params is None:
            params = ActorCriticParams()
        if not isinstance(params, ActorCriticParams):
            raise ValueError(f"params must be an ActorCriticParams, got {params!r}")
        self.grid = grid
        self.batch_shape = tuple(batch_shape)
        self.params = params
        fshape = self.batch_shape + tuple(grid.axes) + (grid.size,)
        self.w_A = np.zeros(fshape)
        self.w_V = np.zeros(fshape)
        self.b_prev = np.zeros(fshape)
        self.V_prev = np.zeros(self.batch_shape)
        self.p_prev = np.zeros(self.batch_shape + tuple(grid.axes))
        self.valid = np.zeros(self.batch_shape, dtype=bool)
        self.e_V = np.zeros(fshape) if params.kappa else None
        self.e_A = np.zeros(fshape) if params.kappa else None
        self._dw = np.empty(fshape)  # the buffer of each step's critic and actor increments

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
        """Probe strength (Eq. sigma) for the value ``V``, shape ``(B,)``."""
        p = self.params
        return probe_strength(V, p.sigma0, p.V0, p.V1)

    def per_output(self, v) -> np.ndarray:
        """A per-learner array ``(B,)`` shaped to broadcast against the actor's output."""
        v = np.asarray(v)
        return v.reshape(v.shape + (1,) * (len(self.batch_shape) + len(self.grid.axes) - v.ndim))

    # -- learning -------------------------------------------------------------------------------
    def learn(self, V, r, learn=True) -> np.ndarray:
        """Learn from the transition just completed, x(t - dt) -> x(t); return the TD error.

        Parameters
        ----------
        V : ndarray, shape (B,)
            The value of the new state, V(x(t)) (:meth:`value`).
        r : ndarray, shape (B,)
            The reward r(t) for arriving in x(t).
        learn : bool or ndarray of bool, shape (B,)
            Rows that may learn this step (rows without a previous step never learn).

        Returns
        -------
        delta : ndarray (B,)
            The TD error, zero where nothing was learned.
        """
        p = self.params
        r = as_finite("r", r)
        rows = self.valid if learn is True else self.valid & np.asarray(learn, dtype=bool)
        # Eq. (11), with V(t - dt) as remembered at the previous step
        delta = np.where(rows, td_error_euler(r, V, self.V_prev, p.dt, p.tau), 0.0)
        if rows.any():
            dV_dw, n, dA_dw = self._gradients(rows)
            # Eq. (12): critic, on the basis of the previous state (its increment in self._dw)
            self.w_V += critic_update(delta, dV_dw, p.eta_C, p.dt, out=self._dw)
            # Eq. (3): actor, correlating delta with the probe that shaped the previous command
            self.w_A += actor_update(self.per_output(delta), n, dA_dw, p.eta_A, p.dt, out=self._dw)
        return delta

    def _gradients(self, rows):
        """dV/dw, the probe n and dA/dw of the previous step; with ``kappa``, their traces."""
        if self.params.kappa is None:
            return self.b_prev, self.p_prev, self.b_prev
        # eligibility traces with unit gain: e <- (1 - dt/kappa) e + (dt/kappa) grad, in ``rows``
        k = self.params.dt / self.params.kappa
        m = rows.reshape(rows.shape + (1,) * (self.e_V.ndim - rows.ndim))
        self.e_V = np.where(m, (1 - k) * self.e_V + k * self.b_prev, self.e_V)
        self.e_A = np.where(m, (1 - k) * self.e_A + k * self.p_prev[..., None] * self.b_prev,
                            self.e_A)
        return self.e_V, 1.0, self.e_A  # the probe is inside the actor's trace

    def remember(self, b, V, n) -> None:
        """Keep the basis, value and probe of the command just made: the next step learns from them."""
        self.b_prev, self.V_prev, self.p_prev = b, V, np.asarray(n, dtype=float)
        self.valid = np.ones(self.batch_shape, dtype=bool)

    def reset_history(self, rows=None):
        """Forget the previous step (trial start): no TD update spans two trials.

        ``rows``: None (all), a boolean mask of batch_shape or indices along the first batch axis
        (:func:`~hkrl_edu._numerics.row_mask`).
        """
        rows_mask = row_mask(rows, self.batch_shape)
        self.valid[rows_mask] = False
        if self.params.kappa is not None:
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
