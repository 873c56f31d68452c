"""Cases of the Section 2 and 4 equations: s, Eq. (1)-(4), sigma, noise, Eq. (11), (12).

See :mod:`hkrl_edu.grading.cases` for the families.  Eq. (2)'s exercise also implements the
normalised Gaussian basis, ``ngnet_basis(x, mu, rho)``, whose reference is :func:`ngnet_basis` here.
"""

from __future__ import annotations

import numpy as np

from hkrl_edu.grading.case_kit import BATCH, ONE, Case, Registry, _basis, _randn

#: This module's templates and edge cases (:mod:`hkrl_edu.grading.cases` puts the registries together).
REGISTRY = Registry()
_template = REGISTRY.template
_edges = REGISTRY.edge_cases


# Eq. (1): command(A, n, sigma, u_max=1.0)
@_template("1", family=ONE)
def _c1_single(rng):
    return Case("one sample", (float(_randn(rng)), float(_randn(rng)), float(rng.uniform(0, 1))))


@_template("1", family=BATCH)
def _c1_batch(rng):
    return Case(
        "batch of 6, u_max = 5",
        (_randn(rng, 6), _randn(rng, 6), rng.uniform(0, 1, 6)),
        {"u_max": 5.0},
    )


@_template("1", family=BATCH)
def _c1_axes(rng):
    return Case(
        "batch (4, 3) with shared sigma (4, 1), u_max = 2.5",
        (_randn(rng, 4, 3), _randn(rng, 4, 3), rng.uniform(0, 1, (4, 1)), 2.5),
    )


@_edges("1")
def _e1(rng):
    sig, u_max = float(rng.uniform(0.1, 1)), float(rng.uniform(1, 6))
    return [
        Case("A = n = 0 gives u = 0", (0.0, 0.0, sig)),
        Case("sigma = 0: no probe", (_randn(rng, 2), _randn(rng, 2, scale=5.0), 0.0, u_max)),
        Case("a large A saturates at u_max",
             (np.array([1e6, -1e6]) * rng.uniform(1, 10), np.zeros(2), sig, u_max)),
    ]


# Eq. (2): ngnet(w, b)
@_template("2", family=ONE)
def _c2_single(rng):
    return Case("one NGnet, K = 9", (_randn(rng, 9), _basis(rng, 9)))


@_template("2", family=BATCH)
def _c2_batch(rng):
    return Case("batch of 5, K = 9", (_randn(rng, 5, 9), _basis(rng, 5, 9)))


@_template("2", family=BATCH)
def _c2_axes(rng):
    return Case(
        "batch of 2 x 3 NGnets (axes), K = 4", (_randn(rng, 2, 3, 4), _basis(rng, 2, 3, 4))
    )


@_template("2", family=BATCH)
def _c2_shared(rng):
    return Case(
        "shared weights (K,) against a batch of bases (5, K)", (_randn(rng, 7), _basis(rng, 5, 7))
    )


@_edges("2")
def _e2(rng):
    c, k = float(np.round(rng.uniform(-3, 3), 3)), int(rng.integers(3, 10))
    return [Case(f"constant weights w_i = {c:g}: A = {c:g} (the basis sums to 1)",
                 (np.full(k, c), _basis(rng, k)))]


# Eq. (3): actor_update(delta, n, dA_dw, eta_A, dt)
@_template("3", family=ONE)
def _c3_single(rng):
    return Case(
        "one sample, K = 8", (float(_randn(rng)), float(_randn(rng)), _basis(rng, 8), 5.0, 0.02)
    )


@_template("3", family=BATCH)
def _c3_batch(rng):
    return Case(
        "batch of 6, K = 8", (_randn(rng, 6), _randn(rng, 6), _basis(rng, 6, 8), 1.5, 0.05)
    )


@_template("3", family=BATCH)
def _c3_axes(rng):
    return Case(
        "batch of 4 with 3 actor outputs, delta (4, 1), K = 5",
        (_randn(rng, 4, 1), _randn(rng, 4, 3), _basis(rng, 4, 3, 5), 5.0, 0.02),
    )


@_edges("3")
def _e3(rng):
    k, eta, dt = int(rng.integers(3, 9)), float(rng.uniform(1, 10)), float(rng.uniform(0.005, 0.05))
    return [
        Case("delta = 0: no update", (0.0, float(_randn(rng)), _basis(rng, k), eta, dt)),
        Case("delta = n = 1: dw = eta_A dt dA/dw", (1.0, 1.0, _basis(rng, k), eta, dt)),
    ]


# Eq. (4): td_error(r, V, V_dot, tau)
@_template("4", family=ONE)
def _c4_single(rng):
    return Case(
        "one sample, tau = 0.5", (float(_randn(rng)), float(_randn(rng)), float(_randn(rng)), 0.5)
    )


@_template("4", family=BATCH)
def _c4_batch(rng):
    return Case("batch of 7, tau = 2", (_randn(rng, 7), _randn(rng, 7), _randn(rng, 7), 2.0))


@_template("4", family=BATCH)
def _c4_broadcast(rng):
    return Case(
        "r (3, 1) against V, V_dot (3, 4), tau = 1",
        (_randn(rng, 3, 1), _randn(rng, 3, 4), _randn(rng, 3, 4), 1.0),
    )


@_edges("4")
def _e4(rng):
    tau = float(rng.uniform(0.2, 3))
    return [
        Case("V = V_dot = 0: delta = r", (_randn(rng, 2), np.zeros(2), np.zeros(2), tau)),
        Case("r = V_dot = 0, V = 1: delta = -1/tau", (0.0, 1.0, 0.0, tau)),
    ]


# Eq. (s): s(x)
@_template("s", family=ONE)
def _cs_single(rng):
    return Case("one value", (float(_randn(rng, scale=2.0)),))


@_template("s", family=BATCH)
def _cs_batch(rng):
    return Case("array (3, 5)", (_randn(rng, 3, 5, scale=3.0),))


@_edges("s")
def _es(rng):
    k = int(rng.integers(2, 7))
    sign = rng.choice([-1.0, 1.0], k)
    return [
        Case("s(0) = 0", (np.zeros(int(rng.integers(1, 4))),)),
        Case("s(2/pi) = 1/2 and s(-2/pi) = -1/2", (sign * (2 / np.pi),)),
        Case("s(+-1e8) -> +-1", (sign * 10.0 ** rng.uniform(7, 9, k),)),
    ]


# Eq. (sigma): probe_strength(V, sigma0, V0, V1)
@_template("sigma", family=ONE)
def _csig_single(rng):
    return Case("one value inside [V0, V1]", (float(rng.uniform(-1, 1)), 0.5, -1.0, 1.0))


@_template("sigma", family=BATCH)
def _csig_batch(rng):
    return Case(
        "batch of 9 spanning below V0 to above V1, V0 = -0.5, V1 = 2",
        (rng.uniform(-2, 3.5, 9), 0.8, -0.5, 2.0),
    )


@_edges("sigma")
def _esig(rng):
    V0 = float(rng.uniform(-2, -0.5))
    V1, s0 = V0 + float(rng.uniform(0.5, 3)), float(rng.uniform(0.1, 1))
    out = np.concatenate([V0 - rng.uniform(0.1, 5, 2), V1 + rng.uniform(0.1, 5, 2)])
    return [
        Case("V = V0 gives sigma0, V = V1 gives 0", (np.array([V0, V1]), s0, V0, V1)),
        Case("below V0 stays sigma0, above V1 stays 0 (clipped)", (out, s0, V0, V1)),
        Case("halfway: sigma0 / 2", (0.5 * (V0 + V1), s0, V0, V1)),
    ]


# Eq. (noise): coloured_noise_step(n, N, dt, tau_n=0.1)
@_template("noise", family=ONE)
def _cn_single(rng):
    return Case(
        "one value, dt = 0.02, tau_n = 0.1", (float(_randn(rng)), float(_randn(rng)), 0.02, 0.1)
    )


@_template("noise", family=BATCH)
def _cn_batch(rng):
    return Case("batch of 8, dt = 0.05, default tau_n", (_randn(rng, 8), _randn(rng, 8), 0.05))


@_template("noise", family=BATCH)
def _cn_axes(rng):
    return Case(
        "batch (3, 12), dt = 0.01, tau_n = 0.3",
        (_randn(rng, 3, 12), _randn(rng, 3, 12), 0.01),
        {"tau_n": 0.3},
    )


@_edges("noise")
def _en(rng):
    dt, tau_n = float(rng.uniform(0.005, 0.05)), float(rng.uniform(0.05, 0.5))
    return [
        Case("N = 0: pure decay n exp(-dt/tau_n)", (_randn(rng, 2), np.zeros(2), dt, tau_n)),
        Case("n = 0: the innovation sqrt(1 - a^2) N", (0.0, float(_randn(rng)), dt, tau_n)),
    ]


# Eq. (11): td_error_euler(r, V, V_prev, dt, tau)
@_template("11", family=ONE)
def _c11_single(rng):
    return Case(
        "one sample, dt = 0.02, tau = 1",
        (float(_randn(rng)), float(_randn(rng)), float(_randn(rng)), 0.02, 1.0),
    )


@_template("11", family=BATCH)
def _c11_batch(rng):
    return Case(
        "batch of 7, dt = 0.1, tau = 0.5",
        (_randn(rng, 7), _randn(rng, 7), _randn(rng, 7), 0.1, 0.5),
    )


@_edges("11")
def _e11(rng):
    dt, tau = float(rng.uniform(0.005, 0.05)), float(rng.uniform(0.3, 3))
    return [
        Case("V = V_prev = 0: delta = r", (_randn(rng, 2), np.zeros(2), np.zeros(2), dt, tau)),
        Case("r = 0, V = V_prev = 1: delta = -1/tau", (0.0, 1.0, 1.0, dt, tau)),
    ]


# Eq. (12): critic_update(delta, dV_dw_prev, eta_C, dt)
@_template("12", family=ONE)
def _c12_single(rng):
    return Case("one sample, K = 8", (float(_randn(rng)), _basis(rng, 8), 1.0, 0.02))


@_template("12", family=BATCH)
def _c12_batch(rng):
    return Case("batch of 6, K = 8", (_randn(rng, 6), _basis(rng, 6, 8), 2.0, 0.05))


@_template("12", family=BATCH)
def _c12_axes(rng):
    return Case(
        "batch of 4, dV_dw_prev (4, 3, 5): several NGnets per learner",
        (_randn(rng, 4), _basis(rng, 4, 3, 5), 1.0, 0.02),
    )


@_edges("12")
def _e12(rng):
    k = int(rng.integers(3, 9))
    return [Case("delta = 0: no update", (0.0, _basis(rng, k), float(rng.uniform(0.1, 2)),
                                          float(rng.uniform(0.005, 0.05))))]


# Eq. (2), the basis: ngnet_basis(x, mu, rho)
def ngnet_basis(x, mu, rho):
    r"""Reference of Eq. (2)'s basis: b_i(x) = N(x) exp(-sum_d (x_d - mu_id)^2 / (2 rho_d^2)).

    ``x`` (..., D), centres ``mu`` (..., K, D), widths ``rho`` (..., D) -> ``b`` (..., K), summing to
    1 over the last axis.  The same numbers as :func:`hkrl_edu.ngnet.features` on a non-periodic
    grid with ``rho = Delta / sqrt(2)`` (a test keeps them in step).
    """
    x, mu, rho = (np.asarray(v, dtype=float) for v in (x, mu, rho))
    q = (x[..., None, :] - mu) / rho[..., None, :]
    logits = -0.5 * np.sum(q * q, axis=-1)
    # subtract the largest exponent: it cancels in the ratio, and exp cannot underflow to 0 / 0
    a = np.exp(logits - logits.max(axis=-1, keepdims=True))
    return a / a.sum(axis=-1, keepdims=True)


#: ``label -> {function name: reference}`` of the exercise functions besides the registered one.
EXTRA_FUNCTIONS = {"2": {"ngnet_basis": ngnet_basis}}


def _centres(rng, *shape):
    return rng.uniform(-2, 2, shape)


@_template("2", family=ONE)
def _c2b_single(rng):
    return Case(
        "the basis at one state, D = 2, K = 9",
        (_randn(rng, 2), _centres(rng, 9, 2), rng.uniform(0.5, 1.5, 2)),
        fn="ngnet_basis",
    )


@_template("2", family=ONE)
def _c2b_one_dim(rng):
    return Case(
        "the basis at one state, D = 1, K = 5",
        (_randn(rng, 1), _centres(rng, 5, 1), rng.uniform(0.5, 1.5, 1)),
        fn="ngnet_basis",
    )


@_template("2", family=BATCH)
def _c2b_batch(rng):
    return Case(
        "the basis at a batch of 6 states, shared centres (9, 2)",
        (_randn(rng, 6, 2), _centres(rng, 9, 2), rng.uniform(0.5, 1.5, 2)),
        fn="ngnet_basis",
    )


@_template("2", family=BATCH)
def _c2b_axes(rng):
    return Case(
        "the basis of 3 NGnets (axes) at a batch of 4 states: x (4, 3, 2), mu (3, 7, 2), "
        "rho (3, 2)",
        (_randn(rng, 4, 3, 2), _centres(rng, 3, 7, 2), rng.uniform(0.5, 1.5, (3, 2))),
        fn="ngnet_basis",
    )


@_edges("2")
def _e2b(rng):
    c, r = _randn(rng, 2), float(rng.uniform(0.5, 2))
    mu = c + np.array([[0.0, 0.0], [r, 0.0], [0.0, r]])
    far = c + np.array([rng.choice([-1.0, 1.0]) * rng.uniform(200, 400), float(_randn(rng))])
    return [
        Case("one centre (K = 1): b = 1", (_randn(rng, 2), mu[:1], rng.uniform(0.5, 2, 2)),
             fn="ngnet_basis"),
        Case(
            "far from every centre (|x - mu| > 200): the basis still sums to 1",
            (far, mu, np.full(2, rng.uniform(0.3, 0.8))),
            fn="ngnet_basis",
        ),
        Case(
            "x on a centre, equal widths: the basis is symmetric in the other two",
            (c.copy(), mu, np.full(2, rng.uniform(0.5, 2))),
            fn="ngnet_basis",
        ),
    ]
