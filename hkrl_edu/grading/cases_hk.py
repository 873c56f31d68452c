"""Cases of the Section 3 (homeokinetic) equations: Eq. (5)-(10), J, nu, E, dC, dC0, dD.

See :mod:`hkrl_edu.grading.cases` for the families.  n = 4 sensors and m = 3 motors, so that a
transposed matrix has the wrong shape; n = m, where only the values reveal a transpose; and the
pendulum's n = 2, m = 1.
"""

from __future__ import annotations

import numpy as np

from hkrl_edu.grading.case_kit import BATCH, ONE, Case, Registry, _randn, _wellcond

#: This module's templates and edge cases (:mod:`hkrl_edu.grading.cases` puts the registries together).
REGISTRY = Registry()
_template = REGISTRY.template
_edges = REGISTRY.edge_cases


# Eq. (5): motor_command(A, K, sigma)
@_template("5", family=ONE)
def _c5_single(rng):
    return Case("one sample, m = 3", (_randn(rng, 3), rng.uniform(-1, 1, 3), 0.5))


@_template("5", family=BATCH)
def _c5_batch(rng):
    return Case(
        "batch of 4, m = 2, sigma (4, 1)",
        (_randn(rng, 4, 2), rng.uniform(-1, 1, (4, 2)), rng.uniform(0, 1, (4, 1))),
    )


@_edges("5")
def _e5(rng):
    k = int(rng.integers(2, 5))
    return [
        Case("sigma = 0: u = s(A)", (_randn(rng, 3, scale=2.0), _randn(rng, 3), 0.0)),
        Case("A = 0: u = s(sigma K)", (np.zeros(k), _randn(rng, k), float(rng.uniform(0.1, 1)))),
    ]


# Eq. (6): probe(x, C, C0)
@_template("6", family=ONE)
def _c6_single(rng):
    return Case("one sample, n = 4, m = 3", (_randn(rng, 4), _randn(rng, 3, 4), _randn(rng, 3)))


@_template("6", family=ONE)
def _c6_pendulum(rng):
    return Case("one sample, n = 2, m = 1", (_randn(rng, 2), _randn(rng, 1, 2), _randn(rng, 1)))


@_template("6", family=BATCH)
def _c6_batch(rng):
    return Case(
        "batch of 5, n = 4, m = 3", (_randn(rng, 5, 4), _randn(rng, 5, 3, 4), _randn(rng, 5, 3))
    )


@_template("6", family=BATCH)
def _c6_shared(rng):
    return Case(
        "batch of 5 sensor vectors, shared C (3, 4) and C0 (3,)",
        (_randn(rng, 5, 4), _randn(rng, 3, 4), _randn(rng, 3)),
    )


@_edges("6")
def _e6(rng):
    return [
        Case("C = 0: K = tanh(C0)", (_randn(rng, 4), np.zeros((3, 4)), _randn(rng, 3))),
        Case("C = I, C0 = 0: K = tanh(x)", (_randn(rng, 2), np.eye(2), np.zeros(2))),
    ]


# Eq. (7): model_prediction(u, D, D0)
@_template("7", family=ONE)
def _c7_single(rng):
    return Case(
        "one sample, n = 4, m = 3", (rng.uniform(-1, 1, 3), _randn(rng, 4, 3), _randn(rng, 4))
    )


@_template("7", family=BATCH)
def _c7_batch(rng):
    return Case(
        "batch of 5, n = 4, m = 3",
        (rng.uniform(-1, 1, (5, 3)), _randn(rng, 5, 4, 3), _randn(rng, 5, 4)),
    )


@_template("7", family=BATCH)
def _c7_pendulum(rng):
    return Case(
        "batch of 3, n = 2, m = 1",
        (rng.uniform(-1, 1, (3, 1)), _randn(rng, 3, 2, 1), _randn(rng, 3, 2)),
    )


@_edges("7")
def _e7(rng):
    return [Case("u = 0: x_hat = D0", (np.zeros(3), _randn(rng, 4, 3), _randn(rng, 4)))]


# Eq. (dD): model_update(xi, u, eps_D=0.1, eps_D0=None)
@_template("dD", family=ONE)
def _cdD_single(rng):
    return Case("one sample, n = 4, m = 3, default rates", (_randn(rng, 4), rng.uniform(-1, 1, 3)))


@_template("dD", family=BATCH)
def _cdD_batch(rng):
    return Case(
        "batch of 5, n = 4, m = 3, eps_D = 0.05",
        (_randn(rng, 5, 4), rng.uniform(-1, 1, (5, 3)), 0.05),
    )


@_template("dD", family=ONE)
def _cdD_rates(rng):
    return Case(
        "one sample, n = 2, m = 1, eps_D = 0.3, eps_D0 = 0.01",
        (_randn(rng, 2), rng.uniform(-1, 1, 1)),
        {"eps_D": 0.3, "eps_D0": 0.01},
    )


@_edges("dD")
def _edD(rng):
    return [
        Case("xi = 0: no change", (np.zeros(4), rng.uniform(-1, 1, 3))),
        Case("eps_D0 = None means 0.2 eps_D",
             (_randn(rng, 2), rng.uniform(-1, 1, 2), float(rng.uniform(0.1, 1)), None)),
    ]


# Eq. (8): motor_error_residual(u, eta, xi, D, D0)
@_template("8", family=ONE)
def _c8_single(rng):
    return Case(
        "one sample, n = 4, m = 3",
        (
            rng.uniform(-1, 1, 3),
            _randn(rng, 3, scale=0.1),
            _randn(rng, 4, scale=0.1),
            _randn(rng, 4, 3),
            _randn(rng, 4),
        ),
    )


@_template("8", family=BATCH)
def _c8_batch(rng):
    return Case(
        "batch of 5, n = 4, m = 3",
        (
            rng.uniform(-1, 1, (5, 3)),
            _randn(rng, 5, 3, scale=0.1),
            _randn(rng, 5, 4, scale=0.1),
            _randn(rng, 5, 4, 3),
            _randn(rng, 5, 4),
        ),
    )


@_edges("8")
def _e8(rng):
    D, eta = _randn(rng, 3, 2), _randn(rng, 2, scale=0.2)
    return [
        Case(
            "xi = D eta: Eq. (8) holds, residual 0",
            (rng.uniform(-1, 1, 2), eta, D @ eta, D, _randn(rng, 3)),
        )
    ]


# Eq. (9): motor_error(xi, D, lambda_D=1e-6)
@_template("9", family=ONE)
def _c9_single(rng):
    return Case("one sample, n = 4, m = 3", (_randn(rng, 4), _wellcond(rng, (), 4, 3)))


@_template("9", family=ONE)
def _c9_pendulum(rng):
    return Case("one sample, n = 2, m = 1", (_randn(rng, 2), _wellcond(rng, (), 2, 1)))


@_template("9", family=BATCH)
def _c9_batch(rng):
    return Case(
        "batch of 5, n = 4, m = 3, lambda_D = 0.5",
        (_randn(rng, 5, 4), _wellcond(rng, (5,), 4, 3), 0.5),
    )


@_template("9", family=BATCH)
def _c9_square(rng):
    return Case(
        "batch of 3, n = m = 2, lambda_D = 0",
        (_randn(rng, 3, 2), _wellcond(rng, (3,), 2, 2)),
        {"lambda_D": 0.0},
    )


@_edges("9")
def _e9(rng):
    D = _wellcond(rng, (), 3, 2)
    return [Case("xi = D e with lambda_D = 0: eta = e", (D @ _randn(rng, 2), D, 0.0))]


# Eq. (J): loop_jacobian(gp, C, D)
@_template("J", family=ONE)
def _cJ_single(rng):
    return Case(
        "one sample, n = 4, m = 3", (rng.uniform(0.2, 1, 3), _randn(rng, 3, 4), _randn(rng, 4, 3))
    )


@_template("J", family=BATCH)
def _cJ_batch(rng):
    return Case(
        "batch of 5, n = 4, m = 3",
        (rng.uniform(0.2, 1, (5, 3)), _randn(rng, 5, 3, 4), _randn(rng, 5, 4, 3)),
    )


@_template("J", family=BATCH)
def _cJ_pendulum(rng):
    return Case(
        "batch of 3, n = 2, m = 1",
        (rng.uniform(0.2, 1, (3, 1)), _randn(rng, 3, 1, 2), _randn(rng, 3, 2, 1)),
    )


@_edges("J")
def _eJ(rng):
    return [Case("g' = 1: J = C D", (np.ones(2), _randn(rng, 2, 3), _randn(rng, 3, 2)))]


# Eq. (nu): shift(eta, J) and Eq. (10): error_from_eta(eta, J) take the same inputs
@_template("nu", "10", family=ONE)
def _cnu_single(rng):
    return Case("one sample, m = 3", (_randn(rng, 3), _wellcond(rng, (), 3, 3)))


@_template("nu", "10", family=BATCH)
def _cnu_batch(rng):
    return Case("batch of 5, m = 3", (_randn(rng, 5, 3), _wellcond(rng, (5,), 3, 3)))


@_template("nu", "10", family=BATCH)
def _cnu_pendulum(rng):
    return Case("batch of 4, m = 1", (_randn(rng, 4, 1), _wellcond(rng, (4,), 1, 1)))


@_edges("nu")
def _enu(rng):
    c = float(np.round(rng.uniform(0.5, 3), 3))
    return [Case(f"J = {c:g} I: nu = eta / {c:g}", (_randn(rng, 2), c * np.eye(2)))]


# Eq. (10): error_from_eta(eta, J); its random cases are those of Eq. (nu) above
@_edges("10")
def _e10(rng):
    return [
        Case("J = I: E = |eta|^2", (_randn(rng, 2), np.eye(2))),
        Case("eta = 0: E = 0", (np.zeros(3), np.diag(rng.uniform(0.5, 3, 3)))),
    ]


# Eq. (E): error_from_shift(nu)
@_template("E", family=ONE)
def _cE_single(rng):
    return Case("one sample, m = 3", (_randn(rng, 3),))


@_template("E", family=BATCH)
def _cE_batch(rng):
    return Case("batch (2, 5), m = 3", (_randn(rng, 2, 5, 3),))


@_edges("E")
def _eE(rng):
    a = float(np.round(rng.uniform(0.5, 2), 3))
    return [
        Case(f"nu = ({3 * a:g}, {4 * a:g}): E = {25 * a * a:g}", (np.array([3.0, 4.0]) * a,)),
        Case("nu = 0: E = 0", (np.zeros(int(rng.integers(1, 4))),)),
    ]


def _hk_inputs(rng, batch, n, m):
    """chi, nu, eta, g, gp, x, D for the controller updates (random, valid ranges)."""
    b = tuple(batch)
    return (
        _randn(rng, *b, m),
        _randn(rng, *b, m),
        _randn(rng, *b, m, scale=0.3),
        rng.uniform(-0.9, 0.9, b + (m,)),
        rng.uniform(0.2, 1.0, b + (m,)),
        rng.uniform(-1, 1, b + (n,)),
        _randn(rng, *b, n, m),
    )


# Eq. (dC): controller_update(chi, nu, eta, g, gp, x, D, eps_C=0.1)
@_template("dC", family=ONE)
def _cdC_single(rng):
    return Case("one sample, n = 4, m = 3, default eps_C", _hk_inputs(rng, (), 4, 3))


@_template("dC", family=BATCH)
def _cdC_batch(rng):
    return Case("batch of 5, n = 4, m = 3, eps_C = 0.01", _hk_inputs(rng, (5,), 4, 3) + (0.01,))


@_template("dC", family=ONE)
def _cdC_square(rng):
    return Case("one sample, n = m = 3, eps_C = 0.2", _hk_inputs(rng, (), 3, 3), {"eps_C": 0.2})


@_template("dC", family=BATCH)
def _cdC_pendulum(rng):
    return Case("batch of 3, n = 2, m = 1", _hk_inputs(rng, (3,), 2, 1))


@_edges("dC")
def _edC(rng):
    chi, _, _, g, gp, x, D = _hk_inputs(rng, (), 4, 3)
    return [Case("eta = 0 and nu = 0: no change", (chi, np.zeros(3), np.zeros(3), g, gp, x, D))]


# Eq. (dC0): bias_update(chi, eta, g, gp, eps_C=0.1)
@_template("dC0", family=ONE)
def _cdC0_single(rng):
    chi, _, eta, g, gp, _, _ = _hk_inputs(rng, (), 4, 3)
    return Case("one sample, m = 3, default eps_C", (chi, eta, g, gp))


@_template("dC0", family=BATCH)
def _cdC0_batch(rng):
    chi, _, eta, g, gp, _, _ = _hk_inputs(rng, (5,), 4, 2)
    return Case("batch of 5, m = 2, eps_C = 0.01", (chi, eta, g, gp, 0.01))


@_edges("dC0")
def _edC0(rng):
    eps = float(np.round(rng.uniform(0.05, 0.5), 3))
    return [
        Case("g = 0 (z = 0): no change",
             (_randn(rng, 2), _randn(rng, 2), np.zeros(2), rng.uniform(0.2, 1, 2))),
        Case(
            f"chi = eta = g = gp = 1, eps_C = {eps:g}: dC0 = {-2 * eps:g}",
            (np.ones(1), np.ones(1), np.ones(1), np.ones(1), eps),
        ),
    ]
