"""Section 3, learning in motor space: Eq. (5)-(10), J, nu, E, the dC/dC0 rules and model learning.

Each equation test checks mathematics (a finite difference, a closed form, an invariant); the
controller tests pin down the time indices, masking, checkpointing, the robust safeguards and the
behaviour the paper relies on (the HK controller alone makes a resting pendulum swing).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hkrl_edu import hk_controller
from hkrl_edu import homeokinesis as hk
from hkrl_edu.hk_controller import HomeokineticController
from hkrl_edu.hk_params import ROBUST_LAMBDA_R, HomeokineticParams, g_prime_regularised
from hkrl_edu.homeokinesis import (
    bias_update,
    controller_update,
    error_from_eta,
    error_from_shift,
    g_prime,
    loop_jacobian,
    model_prediction,
    model_update,
    motor_command,
    motor_error,
    motor_error_residual,
    probe,
    response_chi_nu,
    shift,
)
from hkrl_edu.pendulum import PendulumParams, energy, simulate, wrap_angle


def _rng(seed=0):
    return np.random.default_rng(seed)


def _well_conditioned(rng, m, k, scale=0.3):
    """A random m x k matrix I_{m x k} + scale * N(0, 1/k): full rank, condition number near 1."""
    return np.eye(m, k) + scale * rng.standard_normal((m, k)) / np.sqrt(k)


# ------------------------------------------------------------------------------------------------
# Eq. (5), (6), (7)


@pytest.mark.equation("5")
def test_eq5_motor_command_is_s_of_actor_plus_sigma_probe():
    rng = _rng(1)
    A = rng.standard_normal((7, 3)) * 2
    K = np.tanh(rng.standard_normal((7, 3)))
    for sigma in (0.0, 0.5, 2.0):
        u = motor_command(A, K, sigma)
        # closed form of s(x) = (2/pi) arctan(pi x / 2)
        np.testing.assert_allclose(u, 2 / np.pi * np.arctan(np.pi / 2 * (A + sigma * K)), rtol=1e-14)
        assert np.all(np.abs(u) < 1)
    # s'(0) = 1: for small arguments u = A + sigma K to second order (s is odd, so the error is cubic)
    a, k = 1e-4, 2e-4
    assert abs(motor_command(a, k, 0.5) - (a + 0.5 * k)) < 1e-11
    # sigma = 0 removes the probe entirely
    np.testing.assert_array_equal(motor_command(A, K, 0.0), motor_command(A, 0 * K, 1.0))


@pytest.mark.equation("6")
def test_eq6_probe_is_tanh_of_affine_map_and_broadcasts():
    rng = _rng(2)
    C = rng.standard_normal((5, 3, 4))
    C0 = rng.standard_normal((5, 3))
    x = rng.standard_normal((5, 4))
    K = probe(x, C, C0)
    for b in range(5):
        np.testing.assert_allclose(K[b], np.tanh(C[b] @ x[b] + C0[b]), rtol=1e-14)
    # odd symmetry of g = tanh: K(-x; C, -C0) = -K(x; C, C0)
    np.testing.assert_allclose(probe(-x, C, -C0), -K, rtol=1e-14)
    # one shared C broadcasts over a batch of x
    np.testing.assert_allclose(probe(x, C[0], C0[0]), np.tanh(x @ C[0].T + C0[0]), rtol=1e-14)


@pytest.mark.equation("7")
def test_eq7_model_is_affine_in_u():
    rng = _rng(3)
    D, D0 = rng.standard_normal((4, 2)), rng.standard_normal(4)
    u1, u2 = rng.standard_normal(2), rng.standard_normal(2)
    np.testing.assert_allclose(model_prediction(np.zeros(2), D, D0), D0)
    a = 0.3
    lhs = model_prediction(a * u1 + (1 - a) * u2, D, D0)
    rhs = a * model_prediction(u1, D, D0) + (1 - a) * model_prediction(u2, D, D0)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-13)
    np.testing.assert_allclose(model_prediction(u1, D, D0), D @ u1 + D0, rtol=1e-14)


# ------------------------------------------------------------------------------------------------
# Eq. (dD): model learning (not in the paper)


@pytest.mark.equation("dD")
def test_dD_is_gradient_step_on_half_squared_prediction_error():
    rng = _rng(4)
    n, m = 3, 2
    D, D0 = rng.standard_normal((n, m)), rng.standard_normal(n)
    u, x = rng.standard_normal(m), rng.standard_normal(n)
    xi = model_prediction(u, D, D0) - x
    dD, dD0 = model_update(xi, u, eps_D=1.0, eps_D0=1.0)

    def loss(D_, D0_):
        r = model_prediction(u, D_, D0_) - x
        return 0.5 * r @ r

    h = 1e-6
    for i in range(n):
        for j in range(m):
            e = np.zeros((n, m))
            e[i, j] = h
            fd = (loss(D + e, D0) - loss(D - e, D0)) / (2 * h)
            assert dD[i, j] == pytest.approx(-fd, rel=1e-7, abs=1e-9)
        e0 = np.zeros(n)
        e0[i] = h
        fd0 = (loss(D, D0 + e0) - loss(D, D0 - e0)) / (2 * h)
        assert dD0[i] == pytest.approx(-fd0, rel=1e-7, abs=1e-9)
    # default D0 rate is 0.2 eps_D
    _, dD0_default = model_update(xi, u, eps_D=0.1)
    np.testing.assert_allclose(dD0_default, -0.02 * xi, rtol=1e-15)


@pytest.mark.equation("dD")
def test_dD_learns_a_fixed_linear_map_from_noisy_data():
    rng = _rng(5)
    n, m, B = 4, 3, 8
    D_true = rng.standard_normal((B, n, m))
    D0_true = rng.standard_normal((B, n))
    D = np.broadcast_to(np.eye(n, m), (B, n, m)).copy()
    D0 = np.zeros((B, n))
    for _ in range(4000):
        u = rng.uniform(-1, 1, (B, m))
        x = model_prediction(u, D_true, D0_true) + 0.01 * rng.standard_normal((B, n))
        xi = model_prediction(u, D, D0) - x
        dD, dD0 = model_update(xi, u, eps_D=0.1)
        D, D0 = D + dD, D0 + dD0
    # LMS with step 0.1 and noise 0.01 leaves a steady-state error of order 1e-2
    assert np.max(np.abs(D - D_true)) < 0.02
    assert np.max(np.abs(D0 - D0_true)) < 0.02


# ------------------------------------------------------------------------------------------------
# Eq. (8), (9)


@pytest.mark.equation("8", "9")
def test_eq8_holds_for_eq9_eta_when_xi_is_in_the_range_of_D():
    rng = _rng(6)
    n, m = 5, 2
    D = rng.standard_normal((n, m))  # full column rank (almost surely)
    D0, u = rng.standard_normal(n), rng.standard_normal(m)
    xi = D @ rng.standard_normal(m)  # in the range of D
    eta = motor_error(xi, D, lambda_D=0.0)
    np.testing.assert_allclose(motor_error_residual(u, eta, xi, D, D0), 0.0, atol=1e-12)
    # with the default regularisation lambda_D = 1e-6 it holds to O(lambda_D)
    eta_reg = motor_error(xi, D)
    assert np.max(np.abs(motor_error_residual(u, eta_reg, xi, D, D0))) < 1e-5 * np.max(np.abs(xi))
    # a wrong eta violates Eq. (8)
    assert np.max(np.abs(motor_error_residual(u, eta + 0.1, xi, D, D0))) > 1e-3


@pytest.mark.equation("8", "9")
def test_eq8_square_invertible_D_holds_for_any_xi_and_least_squares_otherwise():
    rng = _rng(7)
    # n = m, D invertible: M(u + eta) = M(u) + xi for every xi (the 12-dim hexapod case)
    D = _well_conditioned(rng, 12, 12)
    D0, u, xi = rng.standard_normal(12), rng.standard_normal(12), rng.standard_normal(12)
    r = motor_error_residual(u, motor_error(xi, D, 0.0), xi, D, D0)
    np.testing.assert_allclose(r, 0.0, atol=1e-12)
    # n > m, general xi: Eq. (8) has no solution ("may be empty"); Eq. (9) gives the least-squares
    # eta, so the residual is orthogonal to the columns of D and eta equals the Moore-Penrose solution
    D = rng.standard_normal((2, 1))
    xi = rng.standard_normal(2)
    eta = motor_error(xi, D, 0.0)
    r = motor_error_residual(np.zeros(1), eta, xi, D, np.zeros(2))
    np.testing.assert_allclose(D.T @ r, 0.0, atol=1e-13)
    np.testing.assert_allclose(eta, np.linalg.pinv(D) @ xi, rtol=1e-13)


@pytest.mark.equation("9")
def test_eq9_pseudo_inverse_projects_onto_range_and_matches_closed_form():
    rng = _rng(8)
    for n, m in [(2, 1), (4, 3), (12, 12), (6, 6)]:
        D = rng.standard_normal((10, n, m))
        v = rng.standard_normal((10, m))
        xi = model_prediction(v, D, np.zeros(n))  # D v: in the range of D
        eta = motor_error(xi, D, lambda_D=0.0)
        # D D^+ xi = xi for xi in the range of D
        np.testing.assert_allclose(model_prediction(eta, D, 0 * xi), xi, rtol=1e-9, atol=1e-9)
        # the regularised form (D^T D + lambda I)^{-1} D^T, batch row by batch row
        lam = 0.3
        eta_l = motor_error(xi, D, lambda_D=lam)
        for b in range(10):
            ref = np.linalg.solve(D[b].T @ D[b] + lam * np.eye(m), D[b].T @ xi[b])
            np.testing.assert_allclose(eta_l[b], ref, rtol=1e-12)


# ------------------------------------------------------------------------------------------------
# J, nu, Eq. (10), E


@pytest.mark.equation("J")
def test_J_is_the_jacobian_of_the_motor_space_loop():
    """J = G' C D is d y_{t+1} / d y_t of the loop y -> g(C (D y + D0) + C0) (model as world)."""
    rng = _rng(9)
    n, m = 4, 3
    C, D = rng.standard_normal((m, n)) * 0.5, rng.standard_normal((n, m))
    C0, D0 = rng.standard_normal(m) * 0.2, rng.standard_normal(n) * 0.2
    y = np.tanh(rng.standard_normal(m))

    def loop(y_):
        return probe(model_prediction(y_, D, D0), C, C0)

    z = C @ model_prediction(y, D, D0) + C0
    J = loop_jacobian(g_prime(z), C, D)
    h = 1e-6
    fd = np.stack([(loop(y + h * e) - loop(y - h * e)) / (2 * h) for e in np.eye(m)], axis=1)
    np.testing.assert_allclose(J, fd, rtol=1e-7, atol=1e-9)


@pytest.mark.equation("nu")
def test_nu_solves_J_nu_eq_eta_and_equals_R_transpose_chi():
    rng = _rng(10)
    for n, m in [(2, 1), (4, 3), (12, 12)]:
        C, D = _well_conditioned(rng, m, n), _well_conditioned(rng, n, m)
        gp = g_prime(rng.standard_normal(m))
        eta = rng.standard_normal(m)
        J = loop_jacobian(gp, C, D)
        nu = shift(eta, J)
        np.testing.assert_allclose(J @ nu, eta, rtol=1e-10, atol=1e-12)
        # the LpzRobots route: chi = (R R^T)^{-1} G'^{-1} eta, nu = R^T chi with R = C D
        R = C @ D
        chi, nu2 = response_chi_nu(eta, gp, R, lambda_R=0.0)
        np.testing.assert_allclose(nu2, nu, rtol=1e-9, atol=1e-12)
        # chi = (R^T)^{-1} nu, the paper's definition
        np.testing.assert_allclose(R.T @ chi, nu, rtol=1e-9, atol=1e-12)
        # J = G' R
        np.testing.assert_allclose(J, gp[:, None] * R, rtol=1e-14)


@pytest.mark.equation("10", "E")
def test_eq10_equals_nu_transpose_nu_for_invertible_J():
    rng = _rng(11)
    for m in (1, 2, 3, 12):
        J = rng.standard_normal((20, m, m)) + 2 * np.eye(m)
        eta = rng.standard_normal((20, m))
        E10 = error_from_eta(eta, J)
        E = error_from_shift(shift(eta, J))
        np.testing.assert_allclose(E10, E, rtol=1e-9)
        assert np.all(E10 > 0)
    # m = 1 closed form: E = (eta / J)^2
    assert error_from_eta(np.array([0.3]), np.array([[2.0]])) == pytest.approx(0.0225)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 6), st.integers(0, 2**32 - 1))
@pytest.mark.equation("10", "E")
def test_eq10_equals_E_property(m, seed):
    rng = np.random.default_rng(seed)
    J = rng.standard_normal((m, m))
    J += np.eye(m) * (1.0 + np.abs(np.linalg.eigvals(J)).max())  # keep it invertible
    eta = rng.standard_normal(m)
    E10 = error_from_eta(eta, J)
    E = error_from_shift(shift(eta, J))
    assert E10 == pytest.approx(E, rel=1e-7)


# ------------------------------------------------------------------------------------------------
# dC, dC0: the rules are -1/2 the gradient of E(C, C0) with eta, D, x fixed and exact g'


def _E_of_C(C, C0, x, D, eta):
    """E(C, C0) = |(G'(C x + C0) C D)^{-1} eta|^2 with exact g' and eta, D, x held fixed."""
    gp = g_prime(C @ x + C0)
    return error_from_shift(shift(eta, loop_jacobian(gp, C, D)))


def _rule(C, C0, x, D, eta, eps_C=1.0):
    z = C @ x + C0
    gp = g_prime(z)
    chi, nu = response_chi_nu(eta, gp, C @ D, lambda_R=0.0)
    dC = controller_update(chi, nu, eta, np.tanh(z), gp, x, D, eps_C)
    dC0 = bias_update(chi, eta, np.tanh(z), gp, eps_C)
    return dC, dC0


@pytest.mark.equation("dC", "dC0")
@pytest.mark.parametrize("n,m", [(2, 1), (4, 3), (12, 12)])
def test_dC_dC0_are_minus_half_the_finite_difference_gradient_of_E(n, m):
    rng = _rng(100 + 10 * n + m)
    C = _well_conditioned(rng, m, n, 0.5)
    D = _well_conditioned(rng, n, m, 0.5)
    C0 = 0.3 * rng.standard_normal(m)
    x = 0.5 * rng.standard_normal(n)
    eta = 0.2 * rng.standard_normal(m)
    dC, dC0 = _rule(C, C0, x, D, eta)
    h = 1e-6
    fdC = np.zeros((m, n))
    for i in range(m):
        for j in range(n):
            e = np.zeros((m, n))
            e[i, j] = h
            fdC[i, j] = (_E_of_C(C + e, C0, x, D, eta) - _E_of_C(C - e, C0, x, D, eta)) / (2 * h)
    fdC0 = np.zeros(m)
    for i in range(m):
        e = np.zeros(m)
        e[i] = h
        fdC0[i] = (_E_of_C(C, C0 + e, x, D, eta) - _E_of_C(C, C0 - e, x, D, eta)) / (2 * h)
    # relative to the largest gradient entry, 1e-6
    assert np.max(np.abs(dC - (-0.5 * fdC))) <= 1e-6 * np.max(np.abs(fdC))
    assert np.max(np.abs(dC0 - (-0.5 * fdC0))) <= 1e-6 * np.max(np.abs(fdC0))
    # eps_C scales the rule linearly
    dC2, dC02 = _rule(C, C0, x, D, eta, eps_C=0.01)
    np.testing.assert_allclose(dC2, 0.01 * dC, rtol=1e-13)
    np.testing.assert_allclose(dC02, 0.01 * dC0, rtol=1e-13)


@pytest.mark.equation("dC", "dC0")
def test_dC_step_decreases_E():
    """A small step along the rule lowers E(C, C0) (it is a descent direction)."""
    rng = _rng(12)
    n, m = 4, 3
    C, D = _well_conditioned(rng, m, n, 0.5), _well_conditioned(rng, n, m, 0.5)
    C0, x, eta = 0.3 * rng.standard_normal(m), rng.standard_normal(n), rng.standard_normal(m)
    E0 = _E_of_C(C, C0, x, D, eta)
    dC, dC0 = _rule(C, C0, x, D, eta, eps_C=1e-3)
    assert _E_of_C(C + dC, C0 + dC0, x, D, eta) < E0


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 4), st.integers(0, 2**32 - 1))
@pytest.mark.equation("dC", "dC0")
def test_dC_is_invariant_to_the_sign_of_xi(m, seed):
    """E is quadratic in eta, so flipping the sign convention of xi (hence eta) leaves the rule."""
    rng = np.random.default_rng(seed)
    n = m + 1
    C, D = _well_conditioned(rng, m, n), _well_conditioned(rng, n, m)
    C0, x, eta = 0.3 * rng.standard_normal(m), rng.standard_normal(n), rng.standard_normal(m)
    a, a0 = _rule(C, C0, x, D, eta)
    b, b0 = _rule(C, C0, x, D, -eta)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(a0, b0, rtol=1e-12, atol=1e-14)


def test_regularised_g_prime_matches_lpzrobots_form_and_is_floored():
    z = np.array([-10.0, -1.0, 0.0, 0.5, 10.0])
    e = np.array([0.3, -5.0, 0.0, 0.2, 2.0])
    ref = 1 / np.cosh(np.clip(z, -3, 3) + np.clip(e, -1, 1)) ** 2  # = 1 - tanh^2 without cancellation
    np.testing.assert_allclose(g_prime_regularised(z, e), ref, rtol=1e-14)
    np.testing.assert_allclose(g_prime(z[1:4]), 1 - np.tanh(z[1:4]) ** 2, rtol=1e-14)
    assert g_prime(np.array([40.0]))[0] == hk.G_PRIME_FLOOR


# ------------------------------------------------------------------------------------------------
# The controller: time indices, masks, state, safeguards


def test_update_after_x_t_plus_1_uses_x_t_and_z_t():
    """The C update made on seeing x_{t+1} uses xi_{t+1} = D u_t + D0 - x_{t+1} and x_t, z_t."""
    rng = _rng(13)
    n, m = 3, 2
    c = HomeokineticController(n, m, (), HomeokineticParams(mode="exact", eps_C=0.05, eps_D=0.1), C_init=_well_conditioned(rng, m, n, 0.5))
    x0, x1, x2 = (0.5 * rng.standard_normal(n) for _ in range(3))
    K0 = c.step(x0)
    C_t, C0_t, D_t, D0_t = c.C.copy(), c.C0.copy(), c.D.copy(), c.D0.copy()
    np.testing.assert_array_equal(C_t, c.get_state()["C"])  # nothing learned without history
    u0 = motor_command(0.1 * rng.standard_normal(m), K0, 0.7)
    c.step(x1, u_prev=u0)

    z0 = C_t @ x0 + C0_t
    xi = D_t @ u0 + D0_t - x1
    eta = motor_error(xi, D_t)
    gp = g_prime(z0)
    chi, nu = response_chi_nu(eta, gp, C_t @ D_t, 0.0)
    dC = controller_update(chi, nu, eta, np.tanh(z0), gp, x0, D_t, 0.05)
    dC0 = bias_update(chi, eta, np.tanh(z0), gp, 0.05)
    dD, dD0 = model_update(xi, u0, 0.1)
    np.testing.assert_allclose(c.C, C_t + dC, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(c.C0, C0_t + dC0, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(c.D, D_t + dD, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(c.D0, D0_t + dD0, rtol=1e-13, atol=1e-15)
    assert c.last_E == pytest.approx(float(nu @ nu))

    # the alternative reading (g, g' and x at the new input z_{t+1}) gives a different update
    z1 = C_t @ x1 + C0_t
    gp1 = g_prime(z1)
    chi1, nu1 = response_chi_nu(eta, gp1, C_t @ D_t, 0.0)
    wrong = controller_update(chi1, nu1, eta, np.tanh(z1), gp1, x1, D_t, 0.05)
    assert np.max(np.abs(wrong - dC)) > 1e-3 * np.max(np.abs(dC))

    # the probe returned after learning uses the updated C, C0, and is stored for the next step
    K2 = c.step(x2, u_prev=np.zeros(m), learn=False)
    np.testing.assert_allclose(K2, np.tanh(c.C @ x2 + c.C0), rtol=1e-14)


def test_paper_timing_uses_x_t_minus_1_and_z_t_minus_1():
    """timing="paper": the update on seeing x_{t+1} uses eta_t from xi_{t+1} but g, g', x at z_{t-1}."""
    rng = _rng(21)
    n, m = 3, 2
    eps_C, eps_D = 0.05, 0.1
    c = HomeokineticController(n, m, (), HomeokineticParams(mode="exact", eps_C=eps_C, eps_D=eps_D, timing="paper"), C_init=_well_conditioned(rng, m, n, 0.5))
    xs = [0.5 * rng.standard_normal(n) for _ in range(4)]
    us = [motor_command(0.1 * rng.standard_normal(m), 0.3 * rng.standard_normal(m), 0.7)
          for _ in range(3)]
    # the first two steps learn nothing: no history, then only a one-step history
    s0 = c.get_state()
    c.step(xs[0])
    c.step(xs[1], u_prev=us[0])
    for k in ("C", "C0", "D", "D0"):
        np.testing.assert_array_equal(c.get_state()[k], s0[k], err_msg=k)
    assert np.isnan(c.last_E)

    def expected(C, C0, D, D0, C_old, C0_old, x_old, x_t, u_t, x_new):
        """The update by hand from the registered functions, with z_{t-1} = C_old x_old + C0_old."""
        z_old = C_old @ x_old + C0_old
        g_old = probe(x_old, C_old, C0_old)  # g(z_{t-1})
        xi = model_prediction(u_t, D, D0) - x_new  # xi_{t+1} = D u_t + D0 - x_{t+1}
        eta = motor_error(xi, D)
        gp = g_prime(z_old)
        chi, nu = response_chi_nu(eta, gp, C @ D, 0.0)
        dC = controller_update(chi, nu, eta, g_old, gp, x_old, D, eps_C)
        dC0 = bias_update(chi, eta, g_old, gp, eps_C)
        dD, dD0 = model_update(xi, u_t, eps_D)
        # the same eta with the default timing (g, g', x at z_t) for comparison
        z_t = C @ x_t + C0
        chi_t, nu_t = response_chi_nu(eta, g_prime(z_t), C @ D, 0.0)
        dC_lpz = controller_update(chi_t, nu_t, eta, np.tanh(z_t), g_prime(z_t), x_t, D, eps_C)
        return C + dC, C0 + dC0, D + dD, D0 + dD0, float(nu @ nu), dC, dC_lpz

    # third step: x_{t+1} = x2, u_t = u1, the older step is (x0, z0) with the initial C, C0
    C1, C01, D1, D01 = c.C.copy(), c.C0.copy(), c.D.copy(), c.D0.copy()
    np.testing.assert_array_equal(c.z_prev2, C1 @ xs[0] + C01)
    c.step(xs[2], u_prev=us[1])
    C2, C02, D2, D02, E, dC, dC_lpz = expected(C1, C01, D1, D01, C1, C01, xs[0], xs[1], us[1], xs[2])
    tol = dict(rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(c.C, C2, **tol)
    np.testing.assert_allclose(c.C0, C02, **tol)
    np.testing.assert_allclose(c.D, D2, **tol)
    np.testing.assert_allclose(c.D0, D02, **tol)
    assert c.last_E == pytest.approx(E)
    # x_{t-1} != x_t and z_{t-1} != z_t here, and the two timings give different updates
    assert np.max(np.abs(dC - dC_lpz)) > 1e-3 * np.max(np.abs(dC))

    # fourth step: the older step is now (x1, z1), z1 computed with the C, C0 of step 2; R = C2 D2
    Cs, C0s, Ds, D0s = c.C.copy(), c.C0.copy(), c.D.copy(), c.D0.copy()
    c.step(xs[3], u_prev=us[2])
    C3, C03, D3, D03, E, _, _ = expected(Cs, C0s, Ds, D0s, C1, C01, xs[1], xs[2], us[2], xs[3])
    np.testing.assert_allclose(c.C, C3, **tol)
    np.testing.assert_allclose(c.C0, C03, **tol)
    np.testing.assert_allclose(c.D, D3, **tol)
    np.testing.assert_allclose(c.D0, D03, **tol)
    assert c.last_E == pytest.approx(E)
    # the returned probe is still K(x_{t+1}) with the updated C, C0
    np.testing.assert_allclose(c.y_prev, np.tanh(c.C @ xs[3] + c.C0), rtol=1e-14)


def test_paper_timing_learns_nothing_in_the_first_two_steps_after_reset_history():
    rng = _rng(22)
    B = (4,)
    c = HomeokineticController(2, 1, B, HomeokineticParams(timing="paper"))
    u = np.full(B + (1,), 0.2)
    for _ in range(3):
        c.step(rng.standard_normal(B + (2,)) * 0.3, u_prev=u)
    assert c.valid.all() and c.valid2.all()
    reset = np.array([True, False, True, False])
    c.reset_history(np.array([0, 2]))
    np.testing.assert_array_equal(c.valid2, ~reset)
    for k in range(3):  # steps 1 and 2 after the reset skip the reset rows, step 3 learns
        before = c.get_state()
        c.step(rng.standard_normal(B + (2,)) * 0.3, u_prev=u)
        changed = np.any((c.C != before["C"]).reshape(4, -1), axis=1)
        changed_D = np.any((c.D != before["D"]).reshape(4, -1), axis=1)
        want = ~reset if k < 2 else np.ones(4, dtype=bool)
        np.testing.assert_array_equal(changed, want)
        np.testing.assert_array_equal(changed_D, want)
        np.testing.assert_array_equal(np.isnan(c.last_E), ~want)
    # the boolean-mask and "all rows" forms clear the two-step history too
    c.reset_history(np.array([False, True, False, False]))
    np.testing.assert_array_equal(c.valid2, [True, False, True, True])
    c.reset_history()
    assert not c.valid.any() and not c.valid2.any()
    c.step(np.zeros(B + (2,)))  # no history: u_prev is not needed
    c.step(np.zeros(B + (2,)))  # one-step history only: u_prev is not needed either
    with pytest.raises(ValueError, match="u_prev must be given"):
        c.step(np.zeros(B + (2,)))


def test_paper_timing_get_state_set_state_roundtrip_with_two_step_history():
    rng = _rng(23)
    B, n, m = (3,), 4, 3
    xs = rng.standard_normal((40,) + B + (n,)) * 0.3
    a = HomeokineticController(n, m, B, HomeokineticParams(timing="paper", sensor_noise=0.01))
    noise_rng = _rng(98)
    u = np.zeros(B + (m,))
    for t in range(20):
        u = motor_command(0.0, a.step(xs[t], u_prev=u, rng=noise_rng), 1.0)
    a.reset_history(np.array([1]))
    u = motor_command(0.0, a.step(xs[20], u_prev=u, rng=noise_rng), 1.0)  # row 1: one step only
    state = a.get_state()
    assert set(state) == set(hk_controller._STATE_KEYS + hk_controller._PAPER_STATE_KEYS)
    np.testing.assert_array_equal(state["valid2"], [True, False, True])
    np.testing.assert_array_equal(state["x_prev2"], a.x_prev2)
    np.testing.assert_array_equal(state["z_prev2"], a.z_prev2)
    rng_state = noise_rng.bit_generator.state
    b = HomeokineticController(n, m, B, HomeokineticParams(timing="paper", sensor_noise=0.01))
    b.set_state(state)
    rng_b = np.random.default_rng()
    rng_b.bit_generator.state = rng_state
    ua, ub = u.copy(), u.copy()
    for t in range(21, 40):
        ua = motor_command(0.0, a.step(xs[t], u_prev=ua, rng=noise_rng), 1.0)
        ub = motor_command(0.0, b.step(xs[t], u_prev=ub, rng=rng_b), 1.0)
    for k, v in a.get_state().items():
        np.testing.assert_array_equal(v, b.get_state()[k], err_msg=k)
    np.testing.assert_array_equal(ua, ub)
    # the state is a copy
    state["x_prev2"][...] = 0.0
    assert np.any(b.x_prev2 != 0)
    # a state without the two-step history does not load into timing="paper", and vice versa
    lpz = HomeokineticController(n, m, B)
    with pytest.raises(ValueError, match=r"missing \['x_prev2', 'z_prev2', 'valid2'\]"):
        b.set_state(lpz.get_state())
    with pytest.raises(ValueError, match="of timing='paper'"):
        lpz.set_state(b.get_state())
    bad = b.get_state()
    bad["z_prev2"] = np.zeros(B + (n,))
    with pytest.raises(ValueError, match=r"state\['z_prev2'\] must have shape \(3, 3\)"):
        b.set_state(bad)


def test_default_timing_is_lpz_and_its_state_is_unchanged():
    """The default keeps the one-step history and the state keys of before the option existed."""
    rng = _rng(24)
    a = HomeokineticController(3, 2, (2,))
    b = HomeokineticController(3, 2, (2,), HomeokineticParams(timing="lpz"))
    assert a.timing == "lpz" and not hasattr(a, "valid2")
    assert tuple(a.get_state()) == ("C", "C0", "D", "D0", "x_prev", "z_prev", "y_prev", "valid")
    u = np.zeros((2, 2))
    for _ in range(10):
        x = rng.standard_normal((2, 3)) * 0.4
        ua = motor_command(0.0, a.step(x, u_prev=u), 1.0)
        ub = motor_command(0.0, b.step(x, u_prev=u), 1.0)
        np.testing.assert_array_equal(ua, ub)
        u = ua
    for k, v in a.get_state().items():
        np.testing.assert_array_equal(v, b.get_state()[k], err_msg=k)


def test_model_input_y_feeds_the_previous_probe_to_the_model():
    rng = _rng(14)
    c = HomeokineticController(2, 1, (), HomeokineticParams(mode="exact", eps_C=0.0, eps_D=0.1, model_input="y"))
    x0, x1 = rng.standard_normal(2) * 0.3, rng.standard_normal(2) * 0.3
    y0 = c.step(x0)
    c.step(x1, u_prev=np.array([123.0]))  # ignored with model_input="y"
    xi = np.eye(2, 1) @ y0 - x1
    dD, dD0 = model_update(xi, y0, 0.1)
    np.testing.assert_allclose(c.D, np.eye(2, 1) + dD, rtol=1e-14)
    np.testing.assert_allclose(c.D0, dD0, rtol=1e-14)
    np.testing.assert_array_equal(c.C, np.eye(1, 2))  # eps_C = 0 freezes C


def test_learn_mask_and_reset_history_skip_rows():
    rng = _rng(15)
    B = (4,)
    c = HomeokineticController(2, 1, B)
    u = np.zeros(B + (1,))
    c.step(rng.standard_normal(B + (2,)) * 0.3)
    before = c.get_state()
    learn = np.array([True, False, True, False])
    c.step(rng.standard_normal(B + (2,)) * 0.3, u_prev=u + 0.2, learn=learn)
    for k in ("C", "C0", "D", "D0"):
        changed = np.any((c.get_state()[k] != before[k]).reshape(4, -1), axis=1)
        np.testing.assert_array_equal(changed, learn, err_msg=k)
    assert np.isnan(c.last_E[1]) and np.isfinite(c.last_E[0])
    # after reset_history the reset rows do not learn from the transition spanning the boundary
    c.reset_history(np.array([0, 2]))
    np.testing.assert_array_equal(c.valid, [False, True, False, True])
    before = c.get_state()
    c.step(rng.standard_normal(B + (2,)) * 0.3, u_prev=u + 0.2)
    changed = np.any((c.C != before["C"]).reshape(4, -1), axis=1)
    np.testing.assert_array_equal(changed, [False, True, False, True])
    # boolean-mask form and the "all rows" form
    c.reset_history(np.array([True, False, False, False]))
    np.testing.assert_array_equal(c.valid, [False, True, True, True])
    c.reset_history()
    assert not c.valid.any()
    c.step(np.zeros(B + (2,)))  # no history: u_prev is not needed
    # learn=False skips every row
    before = c.get_state()
    c.step(np.ones(B + (2,)) * 0.1, u_prev=u, learn=False)
    np.testing.assert_array_equal(c.C, before["C"])


def test_get_state_set_state_resume_bitwise():
    rng = _rng(16)
    B, n, m = (3,), 12, 12
    xs = rng.standard_normal((40,) + B + (n,)) * 0.3
    a = HomeokineticController(n, m, B, HomeokineticParams(sensor_noise=0.01))
    noise_rng = _rng(99)
    u = np.zeros(B + (m,))
    for t in range(20):
        u = motor_command(0.0, a.step(xs[t], u_prev=u, rng=noise_rng), 1.0)
    state = a.get_state()
    rng_state = noise_rng.bit_generator.state
    b = HomeokineticController(n, m, B, HomeokineticParams(sensor_noise=0.01))
    b.set_state(state)
    rng_b = np.random.default_rng()
    rng_b.bit_generator.state = rng_state
    ua, ub = u.copy(), u.copy()
    for t in range(20, 40):
        ua = motor_command(0.0, a.step(xs[t], u_prev=ua, rng=noise_rng), 1.0)
        ub = motor_command(0.0, b.step(xs[t], u_prev=ub, rng=rng_b), 1.0)
    for k, v in a.get_state().items():
        np.testing.assert_array_equal(v, b.get_state()[k], err_msg=k)
    np.testing.assert_array_equal(ua, ub)
    # the state is a copy: mutating it does not touch the controller
    state["C"][...] = 0.0
    assert np.any(b.C != 0)


def test_robust_mode_clips_updates_elementwise():
    rng = _rng(17)
    c = HomeokineticController(4, 3, (5,), HomeokineticParams(eps_C=10.0, eps_D=10.0))  # huge rates
    c.step(rng.standard_normal((5, 4)))
    s0 = c.get_state()
    c.step(5 * rng.standard_normal((5, 4)), u_prev=rng.uniform(-1, 1, (5, 3)))
    s1 = c.get_state()
    assert np.max(np.abs(s1["C"] - s0["C"])) <= 0.01 + 1e-15
    assert np.max(np.abs(s1["D"] - s0["D"])) <= 0.01 + 1e-15
    assert np.max(np.abs(s1["C0"] - s0["C0"])) <= 0.1 + 1e-15
    assert np.max(np.abs(s1["D0"] - s0["D0"])) <= 0.1 + 1e-15
    assert np.max(np.abs(s1["C"] - s0["C"])) == pytest.approx(0.01)  # the clip is active


def test_more_motors_than_sensors_runs_in_robust_mode():
    """m > n: R = C D is singular (rank <= n), so only lambda_R > 0 keeps chi finite."""
    rng = _rng(19)
    c = HomeokineticController(2, 3, (4,))
    u = None
    for _ in range(200):
        u = motor_command(0.0, c.step(0.5 * rng.standard_normal((4, 2)), u_prev=u), 1.0)
    assert all(np.all(np.isfinite(v)) for v in c.get_state().values())
    assert np.linalg.matrix_rank(c.C[0] @ c.D[0]) <= 2


def test_initialisation_and_lambda_defaults():
    c = HomeokineticController(3, 2, (2,), HomeokineticParams(c_init=0.4))
    np.testing.assert_array_equal(c.C, np.broadcast_to(0.4 * np.eye(2, 3), (2, 2, 3)))
    np.testing.assert_array_equal(c.D, np.broadcast_to(np.eye(3, 2), (2, 3, 2)))
    assert not c.C0.any() and not c.D0.any() and not c.valid.any()
    assert c.lambda_R == 1e-3 and c.lambda_D == 1e-6
    assert HomeokineticController(3, 2, (), HomeokineticParams(mode="exact")).lambda_R == 0.0
    c = HomeokineticController(2, 1, 7, C_init=[[0.0, 1.0]])
    assert c.batch_shape == (7,)
    np.testing.assert_array_equal(c.C[3], [[0.0, 1.0]])
    for n, m in [(2, 1), (4, 3)]:  # float32 stays float32 through learning, noise included
        c32 = HomeokineticController(n, m, (2,), HomeokineticParams(sensor_noise=0.01), dtype=np.float32)
        rng = _rng(0)
        u = np.zeros((2, m))
        for _ in range(3):
            u = c32.step(rng.standard_normal((2, n)), u_prev=u, rng=rng)
        assert u.dtype == np.float32 and c32.last_E.dtype == np.float32
        assert all(v.dtype == np.float32 for k, v in c32.get_state().items() if k != "valid")


# ------------------------------------------------------------------------------------------------
# Bad inputs


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"n": 0, "m": 1}, "n must be an integer"),
        ({"n": 2, "m": 1.5}, "m must be an integer"),
        ({"n": 2, "m": 1, "batch_shape": (0,)}, "batch_shape"),
        ({"n": 2, "m": 1, "eps_C": -0.1}, "eps_C must be a finite number >= 0"),
        ({"n": 2, "m": 1, "eps_D": np.nan}, "eps_D must be a finite number >= 0"),
        ({"n": 2, "m": 1, "lambda_R": -1.0}, "lambda_R"),
        ({"n": 2, "m": 1, "lambda_D": -1.0}, "lambda_D"),
        ({"n": 2, "m": 1, "sensor_noise": -0.1}, "sensor_noise"),
        ({"n": 2, "m": 1, "mode": "fast"}, "mode must be 'robust' or 'exact'"),
        ({"n": 2, "m": 1, "model_input": "x"}, "model_input must be 'u' or 'y'"),
        ({"n": 2, "m": 1, "timing": "t-2"}, "timing must be 'lpz' or 'paper'"),
        ({"n": 2, "m": 1, "C_init": np.ones((2, 1))}, r"C_init must have shape \(\.\.\., 1, 2\)"),
        ({"n": 2, "m": 1, "C_init": [[np.inf, 0.0]]}, "C_init must be finite"),
        ({"n": 2, "m": 1, "c_init": np.nan}, "c_init must be a finite number"),
        ({"n": 2, "m": 3, "mode": "exact"}, "lambda_R must be > 0 when m > n"),
        ({"n": 2, "m": 1, "dtype": np.int64}, "dtype must be a floating-point dtype"),
    ],
)
def test_bad_constructor_arguments_raise(kwargs, match):
    """The controller's own arguments are checked by it, the parameters by HomeokineticParams
    (once, when it is made)."""
    own = {k: kwargs.pop(k) for k in ("n", "m", "batch_shape", "dtype", "C_init") if k in kwargs}
    with pytest.raises(ValueError, match=match):
        HomeokineticController(**own, params=HomeokineticParams(**kwargs))


def test_bad_step_arguments_raise():
    c = HomeokineticController(2, 1, (3,), HomeokineticParams(sensor_noise=0.1))
    with pytest.raises(ValueError, match=r"x must have shape \(3, 2\)"):
        c.step(np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"x must have shape \(3, 2\)"):
        c.step(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="x must be finite"):
        c.step(np.full((3, 2), np.nan))
    with pytest.raises(ValueError, match="rng must be a numpy.random.Generator"):
        c.step(np.zeros((3, 2)))
    rng = _rng()
    c.step(np.zeros((3, 2)), rng=rng)
    with pytest.raises(ValueError, match="u_prev must be given"):
        c.step(np.zeros((3, 2)), rng=rng)
    with pytest.raises(ValueError, match=r"u_prev must have shape \(3, 1\)"):
        c.step(np.zeros((3, 2)), u_prev=np.zeros((3, 2)), rng=rng)
    with pytest.raises(ValueError, match="u_prev must be finite"):
        c.step(np.zeros((3, 2)), u_prev=np.full((3, 1), np.inf), rng=rng)
    with pytest.raises(ValueError, match="learn must be a bool or a boolean array of shape"):
        c.step(np.zeros((3, 2)), u_prev=np.zeros((3, 1)), learn=np.array([1, 0, 1]), rng=rng)
    with pytest.raises(ValueError, match="rows must be"):
        c.reset_history(np.array([True, False]))
    with pytest.raises(ValueError, match="rows must be indices"):
        c.reset_history(np.array([5]))
    with pytest.raises(ValueError, match="state must contain the keys"):
        c.set_state({"C": c.C})
    bad = c.get_state()
    bad["D"] = np.zeros((3, 1, 2))
    with pytest.raises(ValueError, match=r"state\['D'\] must have shape \(3, 2, 1\)"):
        c.set_state(bad)


def test_bad_rates_in_equation_functions_raise():
    xi, u = np.zeros(2), np.zeros(1)
    with pytest.raises(ValueError, match="eps_D must be a finite number >= 0"):
        model_update(xi, u, eps_D=-1.0)
    with pytest.raises(ValueError, match="eps_D0"):
        model_update(xi, u, eps_D=0.1, eps_D0=-1.0)
    with pytest.raises(ValueError, match="lambda_D"):
        motor_error(xi, np.ones((2, 1)), lambda_D=-1.0)
    with pytest.raises(ValueError, match="lambda_R"):
        response_chi_nu(u, np.ones(1), np.ones((1, 1)), lambda_R=-1.0)
    with pytest.raises(ValueError, match="eps_C"):
        controller_update(u, u, u, u, np.ones(1), xi, np.ones((2, 1)), eps_C=-1.0)
    with pytest.raises(ValueError, match="eps_C"):
        bias_update(u, u, u, np.ones(1), eps_C=-1.0)


# ------------------------------------------------------------------------------------------------
# Behaviour


_PARAMS = PendulumParams()  # m = l = 1, g = 9.8, mu = 0.01, u_max = 5


def _hk_sensors(state):
    """x = (wrap(theta - pi) / pi, omega / (2 pi)): angle from the hanging position, cut at the top."""
    return np.stack([wrap_angle(state[..., 0] - np.pi) / np.pi, state[..., 1] / (2 * np.pi)], axis=-1)


def _run_hk_alone(c, state, steps, rng, sigma=1.0, params=_PARAMS):
    """u = s(sigma K(x)) u_max, no actor; returns the final state and the energy after every step."""
    u, energies = None, []
    for _ in range(steps):
        u = motor_command(0.0, c.step(_hk_sensors(state), u_prev=u, rng=rng), sigma)
        state = simulate(state, params.u_max * u[:, 0], 0.02, params)
        energies.append(energy(state, params))
    return state, np.array(energies)


def test_hk_alone_swings_a_resting_pendulum():
    """The controller alone (no actor, sigma = 1, robust mode) pumps a hanging pendulum up.

    As our pendulum prototype found: with C = (c_init, 0) it does not swing; with C on the velocity channel,
    C = (0, 1), it does. Sensors x = (wrap(theta - pi) / pi, omega / (2 pi)), u = s(sigma K) u_max
    with u_max = 5 < m g l = 9.8, m = l = 1, mu = 0.01, dt = 0.02 s. Eight pendulums start at rest
    (theta = pi + 0.01 N(0, 1), omega = 0), sensor noise 0.001 per channel, eps_C = 0.01 (the
    paper's pendulum value), 60 s.
    """
    rng = _rng(2011)
    S, params = 8, PendulumParams()
    mgl = params.m * params.g * params.l
    state = np.stack([np.pi + 0.01 * rng.standard_normal(S), np.zeros(S)], axis=-1)
    c = HomeokineticController(2, 1, (S,), HomeokineticParams(eps_C=0.01, sensor_noise=0.001), C_init=[[0.0, 1.0]])
    _, E = _run_hk_alone(c, state, 3000, rng)
    assert np.all(np.isfinite(E)) and np.all(np.isfinite(c.C))
    late = E[-500:].mean(axis=0)  # mean energy over 50-60 s; at rest E = -m g l = -9.8 J
    # sustained: above the upright energy +m g l (going over the top) in most runs; the prototype
    # reports that some noisy runs settle back to rest, so a minority is allowed to
    assert np.sum(late > mgl) >= 6, late
    assert np.median(late) > 10 * mgl, late
    # contrast (the prototype's): the same run from the default init C = (c_init, 0) = (1, 0)
    # stays at rest; the model sees u correlated with the angle only and never grows a velocity gain
    state = np.stack([np.pi + 0.01 * rng.standard_normal(S), np.zeros(S)], axis=-1)
    c = HomeokineticController(2, 1, (S,), HomeokineticParams(eps_C=0.01, sensor_noise=0.001))
    state, E = _run_hk_alone(c, state, 3000, rng)
    assert np.max(np.abs(wrap_angle(state[:, 0] - np.pi))) < 0.1
    assert np.max(E) < -mgl + 0.5


def test_robust_mode_stays_bounded_on_a_12_dim_linear_system():
    """1e5 robust steps on x_{t+1} = 0.5 x_t + D_true u_t + noise (n = m = 12, random D_true)."""
    rng = _rng(18)
    n = m = 12
    D_true = rng.standard_normal((n, m)) / np.sqrt(m)
    c = HomeokineticController(n, m, (), HomeokineticParams(eps_C=0.1, eps_D=0.1))
    x = np.zeros(n)
    u = None
    maxC = 0.0
    for t in range(100_000):
        K = c.step(x, u_prev=u)
        u = motor_command(0.0, K, 1.0)
        x = 0.5 * x + D_true @ u + 0.01 * rng.standard_normal(n)
        if t % 1000 == 0:
            maxC = max(maxC, np.max(np.abs(c.C)))
    for k, v in c.get_state().items():
        assert np.all(np.isfinite(v)), k
    assert np.all(np.isfinite(c.last_E))
    assert maxC < 20 and np.max(np.abs(c.C)) < 20, maxC


def test_solve_helper_equals_numpy_solve_and_raises_on_singular():
    # the equations' batched solve is np.linalg.solve (public API), a division for k = 1
    from hkrl_edu._numerics import solve as _solve

    rng = np.random.default_rng(5)
    A = rng.normal(size=(4, 12, 12)) + 4 * np.eye(12)
    b = rng.normal(size=(4, 12))
    assert np.array_equal(_solve(A, b), np.linalg.solve(A, b[..., None])[..., 0])
    np.testing.assert_allclose(np.einsum("bij,bj->bi", A, _solve(A, b)), b, atol=1e-12)
    with pytest.raises(np.linalg.LinAlgError):
        _solve(np.zeros((2, 3, 3)), np.ones((2, 3)))
    A1, b1 = rng.normal(size=(5, 1, 1)), rng.normal(size=(5, 1))
    assert np.array_equal(_solve(A1, b1), b1 / A1[..., 0, :])


def test_homeokinetic_params_are_the_one_source_of_defaults():
    """The controller takes one HomeokineticParams, kept as given, and the equations' rate
    defaults are its defaults."""
    import inspect

    d = HomeokineticParams()
    for func, name, value in [(controller_update, "eps_C", d.eps_C), (bias_update, "eps_C", d.eps_C),
                              (model_update, "eps_D", d.eps_D), (motor_error, "lambda_D", d.lambda_D)]:
        assert inspect.signature(func).parameters[name].default == value, (func.__name__, name)
    p = HomeokineticParams(eps_C=0.03, mode="exact", timing="paper", sensor_noise=0.01)
    c = HomeokineticController(3, 2, (4,), p)
    assert c.params is p and (c.eps_C, c.mode, c.timing, c.sensor_noise) == (0.03, "exact", "paper", 0.01)
    assert c.lambda_R == 0.0 and HomeokineticController(3, 2).lambda_R == ROBUST_LAMBDA_R
    assert HomeokineticController(3, 2).params == HomeokineticParams()
    with pytest.raises(ValueError, match="params must be a HomeokineticParams"):
        HomeokineticController(3, 2, (4,), {"eps_C": 0.03})
    with pytest.raises(ValueError, match="eps_C"):
        HomeokineticParams(eps_C=-1.0)


@pytest.mark.parametrize("task", ["pendulum", "hexapod"])
def test_eps_C_travels_from_the_config_to_the_controller(task):
    """The learners' parameter objects, from the config to the learner: what the config says is
    what the controller and the actor-critic use, and --set hk.NAME / ac.NAME set them."""
    from dataclasses import replace

    from hkrl_edu.experiments import HexapodConfig, PendulumConfig, config_from_overrides

    cls = PendulumConfig if task == "pendulum" else HexapodConfig
    d = cls()
    cfg = cls(hk=replace(d.hk, eps_C=0.037, mode="exact"), ac=replace(d.ac, eta_A=4.5))
    learner = cfg.learner("hk", 2)
    assert learner.hk.params is cfg.hk and learner.ac.params is cfg.ac
    assert learner.hk.eps_C == 0.037 and learner.hk.mode == "exact" and learner.hk.lambda_R == 0.0
    assert learner.ac.params.eta_A == 4.5
    robust = cls(hk=replace(d.hk, lambda_R=0.002))
    assert robust.learner("hk", 1).hk.lambda_R == 0.002
    over = config_from_overrides(cls, d.to_dict(), ["hk.eps_C=0.05", "ac.eta_A=2"])
    assert over.hk == replace(d.hk, eps_C=0.05) and over.ac == replace(d.ac, eta_A=2.0)
    with pytest.raises(ValueError, match=r"unknown field 'eps_C' \(now hk.eps_C\)"):
        config_from_overrides(cls, d.to_dict(), ["eps_C=0.05"])
    with pytest.raises(ValueError, match="eps_C must be a finite number >= 0"):
        config_from_overrides(cls, d.to_dict(), ["hk.eps_C=-1"])
