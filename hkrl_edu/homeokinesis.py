"""Section 3 of the paper, "Learning in motor space": the homeokinetic (HK) probe and its learning rule.

One function per equation, in the order the paper introduces them:

==========  =================================  ==================================================
label       function                           formula
==========  =================================  ==================================================
``5``       :func:`motor_command`              u = s(A + sigma K)
``6``       :func:`probe`                      K(x) = g(C x + C0), g = tanh
``7``       :func:`model_prediction`           x_hat = M(u) = D u + D0
``dD``      :func:`model_update`               delta rule for D, D0 (not in the paper)
``8``       :func:`motor_error_residual`       M(u + eta) - M(u) - xi (zero when Eq. 8 holds)
``9``       :func:`motor_error`                eta = D^+ xi, regularised pseudo-inverse
``J``       :func:`loop_jacobian`              J = G' C D, G' = diag(g'(z))
``nu``      :func:`shift`                      nu = J^{-1} eta
``10``      :func:`error_from_eta`             E = eta^T (J J^T)^{-1} eta
``E``       :func:`error_from_shift`           E = nu^T nu
``dC``      :func:`controller_update`          eps_C [chi (D nu)^T - 2 (chi o g o g'^{-1} o eta) x^T]
``dC0``     :func:`bias_update`                -2 eps_C (chi o g o g'^{-1} o eta)
==========  =================================  ==================================================

:func:`response_chi_nu` computes the auxiliary vector chi = (R^T)^{-1} nu of the dC rule (R = C D)
the way LpzRobots does, chi = (R R^T + lambda_R I)^{-1} G'^{-1} eta, nu = R^T chi.  :func:`g` and
:func:`g_prime` are the controller's activation tanh and its derivative.

This module holds the equations only.  :class:`~hkrl_edu.hk_controller.HomeokineticController`
(in :mod:`hkrl_edu.hk_controller`) composes them into the on-line learner the agents use, with the
robust mode's safeguards (``ROBUST_*``); those names can still be imported from here.

Shapes are batch-first: every function is written for one sample (x of shape (n,), C of shape
(m, n), ...) and broadcasts over any leading batch axes, so that independent experiments run as one
vectorised batch. n is the number of sensors, m the number of motors.

Time indices (``docs/derivation.md``): the update made after observing x_{t+1} uses
xi_{t+1} = D u_t + D0 - x_{t+1}, the eta computed from it, and g, g', x at z_t = C x_t + C0, the input
that produced the command u_t. The paper's subscript t-2 is read as an index slip (the default,
``timing="lpz"``); ``timing="paper"`` takes the printed indices literally and uses g, g', x one step
older, at z_{t-1} = C x_{t-1} + C0.
"""

from __future__ import annotations

import numpy as np

from hkrl_edu._numerics import affine, eye, mv, rate, solve
from hkrl_edu._numerics import sech2 as _sech2
from hkrl_edu.actor_critic import s  # s(x) = (2/pi) arctan(pi x / 2), registered as Eq. (s)
from hkrl_edu.equations import equation

__all__ = [
    "EPS_C",
    "EPS_D",
    "LAMBDA_D",
    "G_PRIME_FLOOR",
    "g",
    "g_prime",
    "motor_command",
    "probe",
    "model_prediction",
    "model_update",
    "motor_error_residual",
    "motor_error",
    "loop_jacobian",
    "shift",
    "error_from_eta",
    "error_from_shift",
    "response_chi_nu",
    "controller_update",
    "bias_update",
]

#: Default controller rate eps_C of Eq. (dC), (dC0) (LpzRobots' default; the paper: 0.01 for the
#: pendulum, 0.1 for the hexapod, which the experiment configs set).
EPS_C = 0.1
#: Default model rate eps_D of Eq. (dD) (not in the paper; LpzRobots' epsA).
EPS_D = 0.1
#: Default Tikhonov regularisation lambda_D of the pseudo-inverse of D in Eq. (9) (our choice).
LAMBDA_D = 1e-6
#: Lower bound applied to g'(z) wherever the code divides by it (both modes). With exact
#: g' = 1 - tanh^2, |z| > ~19 gives g' = 0 in float64 and eta / g' would be inf; the floor keeps the
#: update finite (it never acts for |z| < ~14).
G_PRIME_FLOOR = 1e-12


def g(z):
    """The controller's activation g(z) = tanh(z) (paper Section 4: "g(.) = tanh(.) is used")."""
    return np.tanh(z)


def g_prime(z):
    """Exact derivative g'(z) = 1 - tanh^2(z) = sech^2(z), floored at :data:`G_PRIME_FLOOR`.

    Computed as sech^2 (:func:`hkrl_edu._numerics.sech2`), which keeps full relative precision at
    large |z|.

    Parameters
    ----------
    z : array (..., m)
        Controller input z = C x + C0, any finite value.
    """
    return np.maximum(_sech2(z), G_PRIME_FLOOR)


# --------------------------------------------------------------------------------------------------
# the equations of Section 3, in the paper's order


@equation("5", r"u_t = s\left(A(x_t; w^A) + \sigma K(x_t)\right)")
def motor_command(A, K, sigma):
    """Eq. (5): the motor command u = s(A + sigma K), the actor output modulated by the HK probe.

    Parameters
    ----------
    A : array (..., m)
        Actor output A(x_t; w^A), any finite value.
    K : array (..., m)
        Homeokinetic probe K(x_t) = g(C x_t + C0), in [-1, 1] (Eq. 6).
    sigma : float or array broadcastable to (..., m)
        Probe strength sigma >= 0.

    Returns
    -------
    u : array (..., m)
        Normalised command u_t in (-1, 1); the torque is u_max * u_t.
    """
    return s(A + sigma * K)


@equation("6", r"K(x_t) = g\left(C x_t + C_0\right),\quad g = \tanh")
def probe(x, C, C0):
    """Eq. (6): the exploratory (homeokinetic) controller K(x) = g(C x + C0) with g = tanh.

    Parameters
    ----------
    x : array (..., n)
        Sensor vector x_t (scaled to about [-1, 1]).
    C : array (..., m, n)
        Controller matrix C.
    C0 : array (..., m)
        Controller bias C0.

    Returns
    -------
    K : array (..., m)
        The probe K(x_t), in [-1, 1].
    """
    return g(affine(C, x, C0))


@equation("7", r"\hat{x}_{t+1} = M(u_t) = D u_t + D_0")
def model_prediction(u, D, D0):
    """Eq. (7): the linear world model's prediction x_hat_{t+1} = M(u_t) = D u_t + D0.

    Parameters
    ----------
    u : array (..., m)
        Model input u_t: the executed normalised command (Eq. 5), or the probe K(x_t) when the
        controller uses ``model_input="y"``.
    D : array (..., n, m)
        Model matrix D.
    D0 : array (..., n)
        Model bias D0.

    Returns
    -------
    x_hat : array (..., n)
        Predicted next sensor vector.
    """
    return affine(D, u, D0)


@equation(
    "dD",
    r"\Delta D = -\varepsilon_D\, \xi_{t+1} u_t^\top,\quad \Delta D_0 = -\varepsilon_{D_0}\, \xi_{t+1}",
)
def model_update(xi, u, eps_D=EPS_D, eps_D0=None):
    """Eq. (dD): delta rule for the world model; NOT in the paper (taken from LpzRobots).

    Gradient descent on |xi|^2 / 2 with xi = x_hat - x = D u + D0 - x: dD = -eps_D xi u^T,
    dD0 = -eps_D0 xi. The paper gives no model learning rule and no rate; the defaults
    eps_D = 0.1 and eps_D0 = 0.2 eps_D are LpzRobots' epsA and factorB (``docs/derivation.md``).

    Parameters
    ----------
    xi : array (..., n)
        Prediction error xi_{t+1} = x_hat_{t+1} - x_{t+1} (the paper's sign: predicted minus actual).
    u : array (..., m)
        The model input u_t that produced the prediction.
    eps_D : float, >= 0
        Learning rate eps_D of D.
    eps_D0 : float >= 0 or None
        Learning rate of D0; None means 0.2 * eps_D.

    Returns
    -------
    dD : array (..., n, m)
        Increment of D.
    dD0 : array (..., n)
        Increment of D0.
    """
    eps_D = rate("eps_D", eps_D)
    eps_D0 = 0.2 * eps_D if eps_D0 is None else rate("eps_D0", eps_D0)
    # dD = -eps_D xi u^T  (outer product over the last axes)
    dD = -eps_D * xi[..., :, None] * u[..., None, :]
    return dD, -eps_D0 * xi


@equation("8", r"M(u_t) + \xi_{t+1} = M(u_t + \eta_t)")
def motor_error_residual(u, eta, xi, D, D0):
    """Eq. (8): residual M(u + eta) - M(u) - xi of the implicit definition of the motor error eta.

    Eq. (8) defines eta as the change of the model input that would move the prediction by the
    sensor-space error xi. It holds exactly when this residual is zero. For n > m it can only be
    satisfied when xi lies in the range of D; Eq. (9) then gives the least-squares eta, whose
    residual is orthogonal to the columns of D.

    Parameters
    ----------
    u : array (..., m)
        Model input u_t.
    eta : array (..., m)
        Candidate motor error eta_t.
    xi : array (..., n)
        Prediction error xi_{t+1}.
    D : array (..., n, m)
        Model matrix D.
    D0 : array (..., n)
        Model bias D0.

    Returns
    -------
    residual : array (..., n)
        M(u + eta) - M(u) - xi; zero where Eq. (8) holds.
    """
    return model_prediction(u + eta, D, D0) - model_prediction(u, D, D0) - xi


@equation(
    "9",
    r"\eta_t = M'^{+}\xi_{t+1} = \left(D^\top D + \lambda_D I\right)^{-1} D^\top \xi_{t+1}",
)
def motor_error(xi, D, lambda_D=LAMBDA_D):
    """Eq. (9): the motor-space error eta = D^+ xi with a regularised pseudo-inverse of D.

    D^+ = (D^T D + lambda_D I)^{-1} D^T. The paper asks for "a regularised inverse" without saying
    which; lambda_D = 1e-6 (always on) is this package's choice (``docs/derivation.md``).

    Parameters
    ----------
    xi : array (..., n)
        Prediction error xi_{t+1} in sensor space.
    D : array (..., n, m)
        Model matrix D = M'.
    lambda_D : float, >= 0
        Tikhonov regularisation; 0 gives the Moore-Penrose pseudo-inverse when D has full column rank.

    Returns
    -------
    eta : array (..., m)
        Motor error eta_t.
    """
    lambda_D = rate("lambda_D", lambda_D)
    m = D.shape[-1]
    if m == 1:
        # one motor: eta = d^T xi / (d^T d + lambda_D), d the single column of D
        d = D[..., 0]
        # (the ndarray .sum method is np.sum's add.reduce without its Python wrapper)
        return (d * xi).sum(axis=-1, keepdims=True) / ((d * d).sum(axis=-1, keepdims=True) + lambda_D)
    Dt = np.swapaxes(D, -1, -2)
    # (D^T D + lambda_D I) eta = D^T xi
    return solve(Dt @ D + lambda_D * eye(m, D.dtype), mv(Dt, xi))


@equation("J", r"J_t = G'_t C_t D_t,\quad G'_t = \operatorname{diag}\left(g'(z_t)\right)")
def loop_jacobian(gp, C, D):
    """Eq. (J): the sensorimotor loop Jacobian in motor space, J = G' C D with G' = diag(g'(z)).

    The paper's J = (dA/dx + sigma g' o C) D with sigma, s' and dA/dx dropped (``docs/derivation.md``).

    Parameters
    ----------
    gp : array (..., m)
        g'(z_t), the derivative of g at z_t = C x_t + C0, in (0, 1].
    C : array (..., m, n)
        Controller matrix C.
    D : array (..., n, m)
        Model matrix D.

    Returns
    -------
    J : array (..., m, m)
        Loop Jacobian; row i of C D scaled by g'_i.
    """
    return gp[..., :, None] * (C @ D)


@equation("nu", r"\nu_{t-1} = J_t^{-1} \eta_t")
def shift(eta, J):
    """Eq. (nu): the shift nu = J^{-1} eta, the motor error carried back one step through the loop.

    Parameters
    ----------
    eta : array (..., m)
        Motor error eta_t (Eq. 9).
    J : array (..., m, m)
        Loop Jacobian J_t (Eq. J), invertible.

    Returns
    -------
    nu : array (..., m)
        Shift nu_{t-1}.
    """
    return solve(J, eta)


@equation("10", r"E_t = \eta_t^\top \left(J_t J_t^\top\right)^{-1} \eta_t")
def error_from_eta(eta, J):
    """Eq. (10): the homeokinetic error E = eta^T (J J^T)^{-1} eta.

    Parameters
    ----------
    eta : array (..., m)
        Motor error eta_t.
    J : array (..., m, m)
        Loop Jacobian J_t, invertible.

    Returns
    -------
    E : array (...)
        Error E_t >= 0.
    """
    JJt = J @ np.swapaxes(J, -1, -2)
    return np.sum(eta * solve(JJt, eta), axis=-1)


@equation("E", r"E_t = \nu_{t-1}^\top \nu_{t-1}")
def error_from_shift(nu):
    """Eq. (E): the homeokinetic error written with the shift, E = nu^T nu (equal to Eq. 10).

    Parameters
    ----------
    nu : array (..., m)
        Shift nu_{t-1} = J_t^{-1} eta_t.

    Returns
    -------
    E : array (...)
        Error E_t >= 0.
    """
    nu = np.asarray(nu)
    return (nu * nu).sum(axis=-1)


def response_chi_nu(eta, gp, R, lambda_R=0.0):
    """Auxiliary vectors of the dC rule: chi = (R R^T + lambda_R I)^{-1} G'^{-1} eta and nu = R^T chi.

    With R = C D (the "linear response" matrix, J = G' R) and lambda_R = 0 this is the paper's
    chi = (R^T)^{-1} nu together with nu = J^{-1} eta (Eq. nu), computed without inverting J.
    lambda_R > 0 (LpzRobots uses 1e-3) keeps it finite when R is near-singular, at the price of an
    O(lambda_R) departure from the exact gradient. Not a registered equation: chi is defined inside the
    paper's dC rule.

    Parameters
    ----------
    eta : array (..., m)
        Motor error eta_t.
    gp : array (..., m)
        g'(z_t) > 0 (floored at :data:`G_PRIME_FLOOR` by :func:`g_prime`).
    R : array (..., m, m)
        R = C D.
    lambda_R : float, >= 0
        Regularisation of R R^T.

    Returns
    -------
    chi : array (..., m)
    nu : array (..., m)
    """
    lambda_R = rate("lambda_R", lambda_R)
    m = R.shape[-1]
    if m == 1:
        # one motor, R a scalar r: chi = (eta / g') / (r^2 + lambda_R), nu = r chi
        r = R[..., 0]
        chi = (eta / gp) / (r * r + lambda_R)
        return chi, r * chi
    Rt = np.swapaxes(R, -1, -2)
    # chi = (R R^T + lambda_R I)^{-1} G'^{-1} eta
    chi = solve(R @ Rt + lambda_R * eye(m, R.dtype), eta / gp)
    # nu = R^T chi
    return chi, mv(Rt, chi)


@equation(
    "dC",
    r"\frac{1}{\varepsilon_C}\Delta C = \chi_{t-1}\left(D_t \nu_{t-2}\right)^\top"
    r" - 2\left(\chi_{t-1} \circ g_{t-2} \circ \left(g'_{t-2}\right)^{-1} \circ \eta_{t-1}\right)"
    r" x_{t-2}^\top",
)
def controller_update(chi, nu, eta, g, gp, x, D, eps_C=EPS_C):
    """Eq. (dC): the controller update dC = eps_C [chi (D nu)^T - 2 (chi o g o g'^{-1} o eta) x^T].

    This is -(eps_C / 2) dE/dC of E = nu^T nu with eta, D and x held fixed (``docs/derivation.md``;
    the paper absorbs the factor 2 into eps_C). chi = (R^T)^{-1} nu with R = C D
    (:func:`response_chi_nu`). Time indices: eta from xi_{t+1}; g, g' and x at the step that produced
    the command u_t (the paper's t-2 is read as t-1 = this package's t).

    Parameters
    ----------
    chi : array (..., m)
        chi = (R^T)^{-1} nu.
    nu : array (..., m)
        Shift nu = J^{-1} eta.
    eta : array (..., m)
        Motor error eta (Eq. 9).
    g : array (..., m)
        g(z) = tanh(z) at z = C x + C0, in [-1, 1].
    gp : array (..., m)
        g'(z), in (0, 1].
    x : array (..., n)
        The sensor vector that produced z.
    D : array (..., n, m)
        Model matrix D.
    eps_C : float, >= 0
        Learning rate eps_C.

    Returns
    -------
    dC : array (..., m, n)
        Increment of C.
    """
    eps_C = rate("eps_C", eps_C)
    Dnu = mv(D, nu)
    # chi o g o g'^{-1} o eta
    w = chi * g * eta / gp
    # chi (D nu)^T - 2 w x^T
    return eps_C * (chi[..., :, None] * Dnu[..., None, :] - 2.0 * w[..., :, None] * x[..., None, :])


@equation(
    "dC0",
    r"\frac{1}{\varepsilon_C}\Delta C_{0} = "
    r"-2\left(\chi_{t-1} \circ g_{t-2} \circ \left(g'_{t-2}\right)^{-1} \circ \eta_{t-1}\right)",
)
def bias_update(chi, eta, g, gp, eps_C=EPS_C):
    """Eq. (dC0): the bias update dC0 = -2 eps_C (chi o g o g'^{-1} o eta) = -(eps_C / 2) dE/dC0.

    Parameters
    ----------
    chi : array (..., m)
        chi = (R^T)^{-1} nu.
    eta : array (..., m)
        Motor error eta (Eq. 9).
    g : array (..., m)
        g(z) = tanh(z) at z = C x + C0, in [-1, 1].
    gp : array (..., m)
        g'(z), in (0, 1].
    eps_C : float, >= 0
        Learning rate eps_C.

    Returns
    -------
    dC0 : array (..., m)
        Increment of C0.
    """
    eps_C = rate("eps_C", eps_C)
    return -2.0 * eps_C * (chi * g * eta / gp)
