"""The on-line learning steps and the robust mode's safeguards, pinned by mathematics.

Each safeguard of ``mode="robust"`` (docs/derivation.md section 6) has a test that fails when its
value or its sign changes: the controller's update is compared with one written out here with numpy
from the formulas (docs/derivation.md section 6, LpzRobots' InvertMotorNStep), with the safeguard values written
as literals, never imported, and each test first checks that its inputs make the safeguard decide:
the hand update with the value changed (x10, /10, the sign flipped, the safeguard removed) differs
from the true one by far more than the tolerance. The same for the actor-critic's learning step
(time indices, eligibility-trace gain) on states that change from step to step, the precision of
g' against mpmath, and the exact mode's divergence error.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from _ac_steps import act as _act
from _ac_steps import observe as _observe

from hkrl_edu.actor_critic import ActorCritic, ActorCriticParams
from hkrl_edu.hk_controller import HomeokineticController
from hkrl_edu.hk_params import (
    DivergenceError,
    DivergenceWarning,
    HomeokineticParams,
    g_prime_regularised,
)
from hkrl_edu.homeokinesis import _sech2, g_prime, motor_command
from hkrl_edu.ngnet import Grid, features

#: Tolerance of "the controller equals the hand-computed update", relative to the update's size.
TOL = 1e-10
#: A changed safeguard must move the hand-computed update by more than this (relative): 1e6 x TOL.
DECISIVE = 1e-4


# ------------------------------------------------------------------------------------------------
# One learning step of HomeokineticController, written out by hand


def _clip(a, c):
    return np.clip(a, -c, c)


def _hk_step(C, C0, D, D0, x_t, u_t, x_new, eps_C, eps_D, *, robust=True, z_clip=3.0, eta_clip=1.0,
             eta_sign=-1.0, regularised=True, nu_clip=1.0, c_clip=0.01, d_clip=0.01, c0_clip=0.1,
             d0_clip=0.1, lambda_R=1e-3, floor=1e-12, E_from_clipped_nu=False, lambda_D=1e-6,
             apply_sign=+1.0):
    """The update made on observing x_new after the command u_t was computed from x_t.

    docs/derivation.md sections 3-6, one sample, default timing: xi = D u_t + D0 - x_new,
    eta = (D^T D + lambda_D I)^{-1} D^T xi, z = C x_t + C0, y = tanh z, and in robust mode
    g' = sech^2(clip(z, +-3) + clip(-eta, +-1)) floored at 1e-12 (exact mode: sech^2(z), floored),
    R = C D, chi = (R R^T + lambda_R I)^{-1} G'^{-1} eta, nu = R^T chi, E = nu^T nu (before the nu
    clip), Delta C = eps_C [chi (D nu)^T - 2 (chi o y o eta / g') x_t^T],
    Delta C0 = -2 eps_C chi o y o eta / g', Delta D = -eps_D xi u_t^T, Delta D0 = -0.2 eps_D xi, each
    clipped element-wise in robust mode. The keyword arguments are the safeguards, so that a test can
    compute what a changed value would give. Returns (C, C0, D, D0) after the update, E, and a dict
    of eta, z and the unclipped nu.
    """
    m = D.shape[1]
    if not robust:
        z_clip = eta_clip = nu_clip = c_clip = d_clip = c0_clip = d0_clip = np.inf
        regularised, lambda_R = False, 0.0
    xi = D @ u_t + D0 - x_new
    eta = np.linalg.solve(D.T @ D + lambda_D * np.eye(m), D.T @ xi)
    z = C @ x_t + C0
    y = np.tanh(z)
    arg = _clip(z, z_clip) + _clip(eta_sign * eta, eta_clip) if regularised else z
    gp = np.maximum(1.0 / np.cosh(arg) ** 2, floor)
    R = C @ D
    chi = np.linalg.solve(R @ R.T + lambda_R * np.eye(m), eta / gp)
    nu = R.T @ chi
    nu_c = _clip(nu, nu_clip)
    E = nu_c @ nu_c if E_from_clipped_nu else nu @ nu
    w = chi * y * eta / gp
    dC = _clip(eps_C * (np.outer(chi, D @ nu_c) - 2.0 * np.outer(w, x_t)), c_clip)
    dC0 = _clip(-2.0 * eps_C * w, c0_clip)
    dD = _clip(-eps_D * np.outer(xi, u_t), d_clip)
    dD0 = _clip(-0.2 * eps_D * xi, d0_clip)
    s = apply_sign
    parts = dict(eta=eta, z=z, nu=nu)
    return (C + s * dC, C0 + s * dC0, D + s * dD, D0 + s * dD0), E, parts


def _controller_at(C, C0, D, D0, x_t, batch=(), mode="robust", eps_C=0.01, eps_D=0.1):
    """A controller whose history is x_t, z_t = C x_t + C0 (as if step(x_t) had just run)."""
    n, m = x_t.shape[-1], C0.shape[-1]
    c = HomeokineticController(n, m, batch, HomeokineticParams(mode=mode, eps_C=eps_C, eps_D=eps_D))
    z = C @ x_t + C0
    c.set_state({"C": _tile(C, batch), "C0": _tile(C0, batch), "D": _tile(D, batch),
                 "D0": _tile(D0, batch), "x_prev": _tile(x_t, batch), "z_prev": _tile(z, batch),
                 "y_prev": _tile(np.tanh(z), batch), "valid": np.ones(batch, bool)})
    return c


def _tile(a, batch):
    """``a`` repeated over the leading batch axes ``batch``."""
    return np.array(np.broadcast_to(a, batch + np.shape(a)))


def _rel(a, b):
    """max |a - b| relative to max |b| (b != 0)."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


def _increments(before, after):
    return [a - b for a, b in zip(after, before)]


def _base(seed, n=3, m=3):
    """C, C0, D, D0, x_t, u_t near the package's working range (C, D near the identity)."""
    rng = np.random.default_rng(seed)
    C = np.eye(m, n) + 0.3 * rng.standard_normal((m, n)) / np.sqrt(n)
    D = np.eye(n, m) + 0.3 * rng.standard_normal((n, m)) / np.sqrt(m)
    C0 = 0.1 * rng.standard_normal(m)
    D0 = 0.1 * rng.standard_normal(n)
    x_t = 0.5 * rng.standard_normal(n)
    u_t = rng.uniform(-0.8, 0.8, m)
    return C, C0, D, D0, x_t, u_t


def _x_new_for(D, D0, u_t, eta):
    """The x_new for which xi = D u_t + D0 - x_new = D eta, hence Eq. (9) gives (almost) eta."""
    return D @ u_t + D0 - D @ eta


def _scenario(name):
    """Inputs (C, C0, D, D0, x_t, u_t, x_new, eps_C, eps_D) on which safeguard ``name`` decides.

    n = m = 3 (m > 1, so that a transposition error shows); "inside" keeps every clip inactive.
    """
    C, C0, D, D0, x_t, u_t = _base({"z_clip": 1, "eta_clip": 2, "nu_clip": 3, "c_clip": 4,
                                    "d_clip": 5, "c0_clip": 6, "d0_clip": 7, "inside": 8}[name])
    if name == "z_clip":
        # z = (4.5, -3.8, 0.6): two entries beyond +-3; eta small, so z + eta stays beyond too
        C0 = np.array([4.5, -3.8, 0.6]) - C @ x_t
        x_new, eps_C, eps_D = _x_new_for(D, D0, u_t, np.array([0.2, -0.15, 0.1])), 1e-5, 0.01
    elif name == "eta_clip":
        # eta = (1.8, -0.4, -2.5): two entries beyond +-1; z moderate and not symmetric
        C0 = np.array([0.4, -0.7, 0.25]) - C @ x_t
        x_new, eps_C, eps_D = _x_new_for(D, D0, u_t, np.array([1.8, -0.4, -2.5])), 1e-4, 1e-3
    elif name == "nu_clip":
        # g'(z + eta) small in two entries, so |nu| ~ |eta| / g' is well beyond 1 there
        C0 = np.array([2.2, -0.3, -1.9]) - C @ x_t
        x_new, eps_C, eps_D = _x_new_for(D, D0, u_t, np.array([-0.5, 0.2, 0.6])), 1e-5, 0.01
    elif name in ("c_clip", "c0_clip"):
        # large rates: some entries of Delta C beyond 0.01, of Delta C0 beyond 0.1, others inside
        C0 = np.array([0.5, -0.8, 0.3]) - C @ x_t
        x_new = _x_new_for(D, D0, u_t, np.array([0.3, -0.25, 0.05]))
        eps_C, eps_D = (0.06, 0.01) if name == "c_clip" else (1.0, 0.01)
    elif name in ("d_clip", "d0_clip"):
        # large prediction error: some entries of Delta D beyond 0.01, of Delta D0 beyond 0.1
        x_new = _x_new_for(D, D0, u_t, np.array([0.6, -0.05, 0.3]))
        eps_C, eps_D = 1e-3, (0.05 if name == "d_clip" else 2.0)
    elif name == "inside":
        # for lambda_R, the g' regulariser and the sign of its eta: every clip inside its range
        C = 0.6 * C  # R = C D of order 0.6: lambda_R = 1e-3 moves chi by about 3e-3 (relative)
        C0 = np.array([0.6, -0.9, 0.35]) - C @ x_t
        x_new, eps_C, eps_D = _x_new_for(D, D0, u_t, np.array([0.2, -0.3, 0.15])), 1e-3, 0.01
    else:
        raise ValueError(name)
    return C, C0, D, D0, x_t, u_t, x_new, eps_C, eps_D


#: safeguard -> (scenario, the changed values that must be detected). Each change is a mutant: the
#: value x10 and /10, its sign flipped (a clip to [-c, c] with c < 0 gives -|c| everywhere), or the
#: safeguard removed.
SAFEGUARDS = {
    "z_clip=3": ("z_clip", [dict(z_clip=30.0), dict(z_clip=0.3), dict(z_clip=-3.0),
                            dict(z_clip=3.3), dict(z_clip=np.inf)]),
    "eta_clip=1": ("eta_clip", [dict(eta_clip=10.0), dict(eta_clip=0.1), dict(eta_clip=-1.0),
                                dict(eta_clip=1.1), dict(eta_clip=np.inf)]),
    "g_prime_fed_minus_eta": ("inside", [dict(eta_sign=+1.0), dict(eta_sign=0.0)]),
    "g_prime_regularised": ("inside", [dict(regularised=False)]),
    "nu_clip=1": ("nu_clip", [dict(nu_clip=10.0), dict(nu_clip=0.1), dict(nu_clip=-1.0),
                              dict(nu_clip=1.1), dict(nu_clip=np.inf)]),
    "dC_clip=0.01": ("c_clip", [dict(c_clip=0.1), dict(c_clip=0.001), dict(c_clip=-0.01),
                                     dict(c_clip=0.011), dict(c_clip=np.inf)]),
    "dD_clip=0.01": ("d_clip", [dict(d_clip=0.1), dict(d_clip=0.001), dict(d_clip=-0.01),
                                     dict(d_clip=0.011), dict(d_clip=np.inf)]),
    "dC0_clip=0.1": ("c0_clip", [dict(c0_clip=1.0), dict(c0_clip=0.01), dict(c0_clip=-0.1),
                                      dict(c0_clip=0.11), dict(c0_clip=np.inf)]),
    "dD0_clip=0.1": ("d0_clip", [dict(d0_clip=1.0), dict(d0_clip=0.01), dict(d0_clip=-0.1),
                                      dict(d0_clip=0.11), dict(d0_clip=np.inf)]),
    "lambda_R=1e-3": ("inside", [dict(lambda_R=0.1), dict(lambda_R=1e-4), dict(lambda_R=0.0),
                                   dict(lambda_R=1.1e-3)]),
    "applied_as_plus_delta": ("inside", [dict(apply_sign=-1.0), dict(apply_sign=0.0)]),
}


@pytest.mark.parametrize("batch", [(), (4,)], ids=["one_row", "batch_row1_masked"])
@pytest.mark.parametrize("safeguard", list(SAFEGUARDS))
def test_robust_step_equals_the_hand_computed_update_and_each_safeguard_decides(safeguard, batch):
    """The robust update equals the formula with the literal safeguard values, to 1e-10 relative;
    with any one value changed the formula moves by more than 1e-4, so that change fails this test.

    With a batch, row 1 is masked (learn=False): it must stay as it was, and the other rows take the
    masked path of the update (np.where), which must apply the same formula.
    """
    scenario, changes = SAFEGUARDS[safeguard]
    C, C0, D, D0, x_t, u_t, x_new, eps_C, eps_D = _scenario(scenario)
    args = (C, C0, D, D0, x_t, u_t, x_new, eps_C, eps_D)
    before = (C, C0, D, D0)
    want, E, _ = _hk_step(*args)
    dwant = _increments(before, want)
    for change in changes:  # the scenario is one on which this safeguard decides
        other, _, _ = _hk_step(*args, **change)
        moved = max(_rel(d_o, d) for d_o, d in zip(_increments(before, other), dwant) if np.any(d))
        assert moved > DECISIVE, (safeguard, change, moved)

    c = _controller_at(C, C0, D, D0, x_t, batch, eps_C=eps_C, eps_D=eps_D)
    learn = True if not batch else np.arange(batch[0]) != 1
    c.step(_tile(x_new, batch), u_prev=_tile(u_t, batch), learn=learn)
    got = (c.C, c.C0, c.D, c.D0)
    rows = [()] if not batch else [(i,) for i in range(batch[0]) if i != 1]
    for r in rows:
        for name, g_, b_, d in zip(("C", "C0", "D", "D0"), got, before, dwant):
            assert _rel(g_[r] - b_, d) <= TOL, (safeguard, name, r)
        assert abs(c.last_E[r] - E) <= TOL * E
    if batch:  # the masked row learned nothing
        for name, g_, b_ in zip(("C", "C0", "D", "D0"), got, before):
            np.testing.assert_array_equal(g_[1], b_, err_msg=name)
        assert np.isnan(c.last_E[1])


def test_scenarios_make_their_safeguard_active():
    """The scenarios do what their comments say: each clip acts on some entries and not on others."""
    _, _, parts = _hk_step(*_scenario("z_clip"))
    assert np.sum(np.abs(parts["z"]) > 3.0) == 2
    _, _, parts = _hk_step(*_scenario("eta_clip"))
    assert np.sum(np.abs(parts["eta"]) > 1.0) == 2
    _, _, parts = _hk_step(*_scenario("nu_clip"))
    assert np.sum(np.abs(parts["nu"]) > 1.1) >= 2, parts["nu"]
    for name, k, bound in [("c_clip", 0, 0.01), ("c0_clip", 1, 0.1), ("d_clip", 2, 0.01),
                           ("d0_clip", 3, 0.1)]:
        args = _scenario(name)
        raw = _increments(args[:4], _hk_step(*args, **{name: np.inf})[0])[k]
        assert np.any(np.abs(raw) > bound) and np.any(np.abs(raw) < bound), (name, raw)
    # the "inside" scenario is inside every clip: its update is the unclipped formula
    args = _scenario("inside")
    _, _, parts = _hk_step(*args)
    assert np.all(np.abs(parts["z"]) < 3.0) and np.all(np.abs(parts["eta"]) < 1.0)
    assert np.all(np.abs(parts["nu"]) < 1.0)


def test_last_E_is_from_the_unclipped_nu():
    """E = nu^T nu is recorded before nu is clipped to +-1 (docs/derivation.md section 6)."""
    C, C0, D, D0, x_t, u_t, x_new, eps_C, eps_D = _scenario("nu_clip")
    _, E, _ = _hk_step(C, C0, D, D0, x_t, u_t, x_new, eps_C, eps_D)
    _, E_clipped, _ = _hk_step(C, C0, D, D0, x_t, u_t, x_new, eps_C, eps_D, E_from_clipped_nu=True)
    assert E > 1.5 * E_clipped  # the clip decides E here
    for batch in [(), (3,)]:
        c = _controller_at(C, C0, D, D0, x_t, batch, eps_C=eps_C, eps_D=eps_D)
        c.step(_tile(x_new, batch), u_prev=_tile(u_t, batch))
        np.testing.assert_allclose(c.last_E, E, rtol=1e-12)


def test_robust_lambda_R_default_is_1e_minus_3():
    assert HomeokineticController(3, 3).lambda_R == 1e-3
    assert HomeokineticController(3, 3, (), HomeokineticParams(mode="exact")).lambda_R == 0.0


# ------------------------------------------------------------------------------------------------
# Several on-line steps: the controller applies C + Delta C and D + Delta D, then K(x) with the new C


@pytest.mark.parametrize("mode", ["robust", "exact"])
def test_online_steps_apply_plus_delta_and_return_the_probe_of_the_updated_C(mode):
    """Eight steps of the on-line loop from construction against the hand-computed updates.

    The loop: K_t = step(x_t, u_{t-1}) learns from (x_{t-1}, u_{t-1}) -> x_t, then returns
    tanh(C x_t + C0) with the updated C, C0; u_t = s(A_t + K_t). Both modes, n = 4 sensors,
    m = 3 motors; the hand loop keeps its own C, C0, D, D0.
    """
    rng = np.random.default_rng(31)
    n, m, T = 4, 3, 8
    eps_C, eps_D = 0.05, 0.2
    C = np.eye(m, n) + 0.3 * rng.standard_normal((m, n)) / 2
    c = HomeokineticController(n, m, (), HomeokineticParams(mode=mode, eps_C=eps_C, eps_D=eps_D), C_init=C)
    C0, D, D0 = np.zeros(m), np.eye(n, m), np.zeros(n)
    xs = 0.6 * rng.standard_normal((T, n))
    As = 0.3 * rng.standard_normal((T, m))
    u = x_prev = None
    smallest = np.inf
    for t in range(T):
        K = c.step(xs[t], u_prev=u)
        if t > 0:
            (C_n, C0_n, D_n, D0_n), E, _ = _hk_step(C, C0, D, D0, x_prev, u, xs[t], eps_C, eps_D,
                                                    robust=mode == "robust")
            smallest = min(smallest, np.abs(C_n - C).max(), np.abs(D_n - D).max())
            C, C0, D, D0 = C_n, C0_n, D_n, D0_n
            for name, got, want in (("C", c.C, C), ("C0", c.C0, C0), ("D", c.D, D), ("D0", c.D0, D0)):
                np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14, err_msg=f"{name} t={t}")
            assert c.last_E == pytest.approx(E, rel=1e-12)
        np.testing.assert_allclose(K, np.tanh(C @ xs[t] + C0), rtol=1e-12, atol=1e-14)
        u = motor_command(As[t], K, 1.0)
        x_prev = xs[t]
    # every step moves C and D by more than 1e-3 somewhere: C - Delta C or D - Delta D is 2e-3 off
    assert smallest > 1e-3


def test_exact_step_lowers_E_and_minus_delta_raises_it():
    """An invariant: for fixed eta, x and D a small exact step C + Delta C lowers E(C, C0)."""
    C, C0, D, D0, x_t, u_t = _base(41, 4, 3)
    x_new = _x_new_for(D, D0, u_t, np.array([0.3, -0.2, 0.25])) + 0.05 * np.ones(4)
    xi = D @ u_t + D0 - x_new
    eta = np.linalg.solve(D.T @ D + 1e-6 * np.eye(3), D.T @ xi)

    def E_of(C, C0):
        J = (1 / np.cosh(C @ x_t + C0) ** 2)[:, None] * (C @ D)
        nu = np.linalg.solve(J, eta)
        return nu @ nu

    c = _controller_at(C, C0, D, D0, x_t, mode="exact", eps_C=1e-3, eps_D=0.1)
    c.step(x_new, u_prev=u_t)
    E0 = E_of(C, C0)
    assert c.last_E == pytest.approx(E0, rel=1e-12)
    dC, dC0 = c.C - C, c.C0 - C0
    assert E_of(C + dC, C0 + dC0) < E0 < E_of(C - dC, C0 - dC0)
    # and the model step lowers the squared prediction error of the same transition
    assert np.sum((c.D @ u_t + c.D0 - x_new) ** 2) < np.sum(xi ** 2)


# ------------------------------------------------------------------------------------------------
# g' = sech^2: precision against mpmath, and the floor


def _sech2_mp(z):
    mpmath = pytest.importorskip("mpmath")
    with mpmath.workdps(50):
        return float(mpmath.sech(mpmath.mpf(float(z))) ** 2)


def test_sech2_matches_mpmath_to_a_few_ulp():
    zs = np.array([0.0, 0.5, 3.0, 10.0, 14.0, 18.0, 0.1, 1.0, 2.77, 7.3, 25.0, 300.0])
    zs = np.concatenate([zs, -zs])
    ref = np.array([_sech2_mp(z) for z in zs])
    rel = np.abs(_sech2(zs) - ref) / ref
    assert rel.max() < 1e-15, dict(zip(zs, rel))
    # 1 - tanh^2, the form it replaced, is 1e-8 off at |z| = 10 and 1e-5 at |z| = 14
    old = 1.0 - np.tanh(np.array([10.0, 14.0])) ** 2
    assert np.all(np.abs(old - ref[[3, 4]]) / ref[[3, 4]] > 1e-9)


def test_g_prime_is_sech2_above_the_floor_and_the_floor_below_it():
    # above the floor 1e-12: sech^2 to a few ulp (|z| <= 14: sech^2(14) = 2.77e-12)
    for z in (0.0, 0.5, 3.0, 10.0, 14.0, -14.0):
        assert abs(g_prime(np.array([z]))[0] - _sech2_mp(z)) <= 1e-15 * _sech2_mp(z), z
    # below it the floor, exactly 1e-12: sech^2(14.6) = 8.3e-13, sech^2(18) = 9.3e-16, sech^2(400) = 0
    for z in (14.6, 18.0, -18.0, 40.0, 400.0):
        assert g_prime(np.array([z]))[0] == 1e-12, z
    # the regularised g' takes sech^2 at clip(z, +-3) + clip(eta, +-1), |.| <= 4: never floored
    z = np.array([-10.0, -1.0, 0.0, 0.5, 10.0, 2.5])
    e = np.array([0.3, -5.0, 0.0, 0.2, 2.0, -0.7])
    want = [_sech2_mp(a) for a in np.clip(z, -3, 3) + np.clip(e, -1, 1)]
    np.testing.assert_allclose(g_prime_regularised(z, e), want, rtol=1e-15, atol=0)
    assert g_prime_regularised(np.array([50.0]), np.array([50.0]))[0] == pytest.approx(
        _sech2_mp(4.0), rel=1e-15)


def test_exact_step_uses_the_floored_g_prime_in_a_saturated_channel():
    """z_0 = 16 (g' = sech^2(16) = 5e-14 < 1e-12): the exact update divides by the floor 1e-12."""
    C, C0, D, D0, x_t, u_t = _base(43)
    C0 = np.array([16.0, -0.4, 0.3]) - C @ x_t
    x_new = _x_new_for(D, D0, u_t, np.array([1e-9, 0.2, -0.3]))
    args = (C, C0, D, D0, x_t, u_t, x_new, 1e-6, 0.01)
    want, _, _ = _hk_step(*args, robust=False)
    for floor in (1e-11, 1e-13, -1e-12):
        other, _, _ = _hk_step(*args, robust=False, floor=floor)
        assert _rel(other[0] - C, want[0] - C) > DECISIVE, floor
    c = _controller_at(C, C0, D, D0, x_t, mode="exact", eps_C=1e-6, eps_D=0.01)
    c.step(x_new, u_prev=u_t)
    assert _rel(c.C - C, want[0] - C) <= TOL
    assert _rel(c.C0 - C0, want[1] - C0) <= TOL


# ------------------------------------------------------------------------------------------------
# Exact mode: divergence is reported, with the step and the quantity


def _measured_case(on_divergence, steps=40):
    """n = m = 12, C = I + 0.3 N(0, 1), eps_C = 0.05, exact mode, on a linear system
    x_{t+1} = 0.5 x_t + D_true u_t + 0.01 N(0, 1), u = s(K). Returns the controller, the max|C|
    after every completed step, and the exception or None."""
    rng = np.random.default_rng(0)
    n = m = 12
    C = np.eye(n) + 0.3 * rng.standard_normal((m, n))
    c = HomeokineticController(n, m, (), HomeokineticParams(mode="exact", eps_C=0.05, on_divergence=on_divergence), C_init=C)
    D_true = rng.standard_normal((n, m)) / np.sqrt(m)
    x, u, maxC = np.zeros(n), None, []
    for _ in range(steps):
        try:
            K = c.step(x, u_prev=u)
        except DivergenceError as exc:
            return c, maxC, exc
        maxC.append(np.abs(c.C).max())
        u = motor_command(0.0, K, 1.0)
        x = 0.5 * x + D_true @ u + 0.01 * rng.standard_normal(n)
    return c, maxC, None


def test_exact_mode_divergence_warns_with_the_step_then_a_singular_loop_raises():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with np.errstate(all="ignore"):
            c, maxC, exc = _measured_case("warn", steps=60)
    maxC = np.array(maxC)
    k = int(np.argmax(maxC > 1e6))  # index of the first step whose update ran over 1e6
    assert maxC[k] > 1e6 and np.all(maxC[:k] < 20)  # silent before: a jump of many decades
    div = [w for w in caught if issubclass(w.category, DivergenceWarning)]
    assert len(div) == 1  # once per controller
    msg = str(div[0].message)
    assert msg.startswith(f"exact mode diverged at step {k + 1}: max|C| = {maxC[k]:.3g} exceeds 1e+06")
    assert f"before this update max|C| = {maxC[k - 1]:.3g}" in msg and "g'(z)" in msg
    assert "mode='robust'" in msg
    # it went on (warn); here the saturated loop's R R^T became singular at step 29 (the
    # earlier code raised a bare LinAlgError at step 20): now a DivergenceError naming its step. When that
    # happens depends on rounding, so it is only checked if it happens within the 60 steps.
    assert c.steps > k + 1
    if exc is not None:
        assert isinstance(exc, DivergenceError) and isinstance(exc, FloatingPointError)
        assert str(exc).startswith(f"exact mode diverged at step {c.steps}: the loop matrix R R^T")


def test_exact_mode_divergence_raises_before_applying_the_update():
    with np.errstate(all="ignore"):
        c, maxC, exc = _measured_case("raise")
    assert isinstance(exc, DivergenceError)
    assert str(exc).startswith(f"exact mode diverged at step {c.steps}: max|C| = ")
    # the controller keeps the last C before the runaway update: finite and of order one
    assert len(maxC) == c.steps - 1 and np.all(np.isfinite(c.C))
    assert np.abs(c.C).max() == maxC[-1] < 20


def test_exact_mode_singular_loop_and_zero_response_are_reported():
    # m = 2: C of rank one, so R R^T is singular
    c = HomeokineticController(2, 2, (), HomeokineticParams(mode="exact"), C_init=[[1.0, 1.0], [1.0, 1.0]])
    c.step(np.array([0.1, 0.1]))
    with pytest.raises(DivergenceError, match=r"at step 2: the loop matrix R R\^T \(R = C D\) is "
                                              r"singular"):
        c.step(np.array([0.2, 0.2]), u_prev=np.array([0.3, 0.3]))
    # m = 1, R = C D = 0: chi = eta / (g' R^2) is infinite, C not finite, named per row
    c = HomeokineticController(2, 1, (3,), HomeokineticParams(mode="exact", on_divergence="raise"), C_init=[[0.0, 1.0]])
    c.step(np.full((3, 2), 0.1))
    with np.errstate(all="ignore"):
        with pytest.raises(DivergenceError, match=r"at step 2: max\|C\| = nan \(not finite\) in rows "
                                                  r"\[0, 1, 2\]"):
            c.step(np.full((3, 2), 0.2), u_prev=np.full((3, 1), 0.3))
    np.testing.assert_array_equal(c.C, np.broadcast_to([[0.0, 1.0]], (3, 1, 2)))
    with pytest.raises(ValueError, match="on_divergence must be 'warn' or 'raise'"):
        HomeokineticController(2, 1, (), HomeokineticParams(on_divergence="ignore"))


def test_robust_mode_never_checks_divergence():
    """Robust mode has no bound check: even a C set far beyond 1e6 learns on without a warning."""
    c = HomeokineticController(2, 2, (), HomeokineticParams(on_divergence="raise"), C_init=1e7 * np.eye(2))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for t in range(3):
            c.step(np.array([0.1, -0.2]) * (t + 1), u_prev=None if t == 0 else np.array([0.1, 0.2]))
    assert c.steps == 3 and np.abs(c.C).max() > 1e6


# ------------------------------------------------------------------------------------------------
# The actor-critic's learning step, on states that change from step to step


def _ac_by_hand(w_V, w_A, b, rs, probes, sigmas, dt, tau, eta_C, eta_A, kappa, *,
                grad_step=-1, trace_gain=None):
    """Doya's actor-critic as the package applies it (docs/derivation.md items 21-): per step t,
    V_t = w_V . b_t; from t = 1 on delta_t = r_t + ((1 - dt/tau) V_t - V_{t-1}) / dt and, with the
    basis b_{t-1} and probe p_{t-1} of the previous state x(t - dt), TD(0):
    Delta w_V = eta_C dt delta b_{t-1}, Delta w_A = eta_A dt delta p_{t-1} b_{t-1}; with traces of
    unit gain (k = dt / kappa): e_V <- (1 - k) e_V + k b_{t-1}, e_A <- (1 - k) e_A + k p_{t-1} b_{t-1},
    Delta w_V = eta_C dt delta e_V, Delta w_A = eta_A dt delta e_A. Then u_t = s(w_A . b_t +
    sigma_t p_t) with the updated w_A, s(x) = (2/pi) arctan(pi x / 2).

    ``grad_step=0`` takes the gradient at x(t) instead, ``trace_gain`` replaces the trace's input
    gain dt / kappa (a mutant each). Returns w_V, w_A, the deltas (t >= 1), the commands, e_V, e_A.
    """
    e_V, e_A = np.zeros_like(w_V), np.zeros_like(w_A)
    gain = dt / kappa if trace_gain is None and kappa else trace_gain
    deltas, us, V_prev = [], [], None
    for t in range(len(b)):
        V = np.einsum("bk,bk->b", w_V, b[t])
        if t > 0:
            delta = rs[t] + ((1.0 - dt / tau) * V - V_prev) / dt
            g, p = b[t + grad_step], probes[t - 1]
            if kappa is None:
                w_V = w_V + eta_C * dt * delta[:, None] * g
                w_A = w_A + eta_A * dt * (delta * p)[:, None] * g
            else:
                k = dt / kappa
                e_V = (1 - k) * e_V + gain * g
                e_A = (1 - k) * e_A + gain * p[:, None] * g
                w_V = w_V + eta_C * dt * delta[:, None] * e_V
                w_A = w_A + eta_A * dt * delta[:, None] * e_A
            deltas.append(delta)
        A = np.einsum("bk,bk->b", w_A, b[t])
        us.append(2 / np.pi * np.arctan(np.pi / 2 * (A + sigmas[t] * probes[t])))
        V_prev = V
    return w_V, w_A, np.array(deltas), np.array(us), e_V, e_A


@pytest.mark.parametrize("kappa", [None, 0.1], ids=["TD0", "traces_kappa=0.1"])
def test_actor_critic_steps_on_varying_states_equal_the_hand_computed_updates(kappa):
    """Twelve steps of observe/act on a moving pendulum state (b_t != b_{t-1}) against the rules
    written out by hand: the critic and actor gradients are those of x(t - dt), the traces have
    gain dt / kappa. The wrong time index or Doya's literal gain dt would move w by far more than
    the tolerance (checked on the hand loop)."""
    rng = np.random.default_rng(51)
    grid, B, T = Grid.pendulum(), 2, 12
    dt, tau, eta_C, eta_A = 0.02, 1.0, 1.0, 5.0
    w_V = rng.standard_normal((B, grid.size))
    w_A = rng.standard_normal((B, grid.size))
    # a swinging pendulum: theta and omega move by about a grid spacing per step
    t_ = np.arange(T)[:, None]
    xs = np.stack([0.4 * t_ + [0.0, 2.0], 2.0 * np.cos(0.5 * t_ + [0.0, 1.0])], axis=-1)
    rs = np.cos(xs[..., 0])
    probes = rng.uniform(-1, 1, (T, B))
    sigmas = rng.uniform(0.1, 0.5, (T, B))
    ac = ActorCritic(grid, (B,), ActorCriticParams(dt=dt, tau=tau, eta_C=eta_C, eta_A=eta_A, kappa=kappa))
    ac.set_state({"w_V": w_V.copy(), "w_A": w_A.copy()})
    deltas, us = [], []
    for t in range(T):
        bt, V, delta = _observe(ac, xs[t], rs[t])
        if t > 0:
            deltas.append(delta)
        us.append(_act(ac, bt, V, probes[t], sigmas[t]))
    b = np.stack([features(x, grid) for x in xs])  # (T, B, K)
    rates = (dt, tau, eta_C, eta_A, kappa)
    hw_V, hw_A, hdeltas, hus, he_V, he_A = _ac_by_hand(w_V, w_A, b, rs, probes, sigmas, *rates)
    np.testing.assert_allclose(ac.w_V, hw_V, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(ac.w_A, hw_A, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(np.array(deltas), hdeltas, rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(np.array(us), hus, rtol=1e-12, atol=1e-14)
    if kappa is not None:
        np.testing.assert_allclose(ac.e_V, he_V, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(ac.e_A, he_A, rtol=1e-12, atol=1e-15)
    # the inputs decide: consecutive bases differ by more than half their mass, and each mutant
    # moves both weight updates by more than 1e-4 relative
    assert np.min(np.abs(b[1:] - b[:-1]).sum(-1)) > 0.5
    mutants = [dict(grad_step=0)] + ([dict(trace_gain=dt)] if kappa else [])
    for mutant in mutants:
        mw_V, mw_A, *_ = _ac_by_hand(w_V, w_A, b, rs, probes, sigmas, *rates, **mutant)
        assert _rel(mw_V - w_V, hw_V - w_V) > DECISIVE, mutant
        assert _rel(mw_A - w_A, hw_A - w_A) > DECISIVE, mutant


def test_actor_critic_masked_row_learns_nothing_on_varying_states():
    """learn=False for one row: its weights and traces stay, the other row takes the hand update."""
    rng = np.random.default_rng(52)
    grid = Grid.pendulum()
    for kappa in (None, 0.1):
        ac = ActorCritic(grid, (2,), ActorCriticParams(kappa=kappa))
        w_V, w_A = rng.standard_normal((2, grid.size)), rng.standard_normal((2, grid.size))
        ac.set_state({"w_V": w_V.copy(), "w_A": w_A.copy()})
        x0, x1 = np.array([[0.1, 1.0], [-2.0, 3.0]]), np.array([[0.5, -1.0], [-1.5, 4.0]])
        b0, V0, _ = _observe(ac, x0, np.zeros(2))
        _act(ac, b0, V0, np.array([0.7, -0.4]), 0.3)
        _observe(ac, x1, np.ones(2), learn=np.array([True, False]))
        np.testing.assert_array_equal(ac.w_V[1], w_V[1])
        np.testing.assert_array_equal(ac.w_A[1], w_A[1])
        b = np.stack([features(x0, grid), features(x1, grid)])
        hw_V, hw_A, *_ = _ac_by_hand(w_V, w_A, b, np.array([np.zeros(2), np.ones(2)]),
                                     np.array([[0.7, -0.4], [0.0, 0.0]]), np.full((2, 2), 0.3),
                                     0.02, 1.0, 1.0, 5.0, kappa)
        np.testing.assert_allclose(ac.w_V[0], hw_V[0], rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(ac.w_A[0], hw_A[0], rtol=1e-12, atol=1e-13)
        if kappa:
            assert not ac.e_V[1].any() and not ac.e_A[1].any()


def test_eligibility_trace_has_unit_gain():
    """An invariant: with a constant gradient b the trace e <- (1 - dt/kappa) e + (dt/kappa) b tends
    to b itself (unit gain), whatever kappa; after N steps e = (1 - (1 - dt/kappa)^N) b exactly."""
    grid = Grid.pendulum()
    x = np.array([[0.3, -1.0], [2.0, 4.0]])
    b = features(x, grid)
    for kappa in (0.1, 0.5):
        ac = ActorCritic(grid, (2,), ActorCriticParams(kappa=kappa, eta_C=0.0, eta_A=0.0))
        for _ in range(60):
            bb, V, _ = _observe(ac, x, np.zeros(2))
            _act(ac, bb, V, np.ones(2), 0.0)
        N = 59  # learning steps (the first observe has no previous step)
        np.testing.assert_allclose(ac.e_V, (1 - (1 - 0.02 / kappa) ** N) * b, rtol=1e-12)
        np.testing.assert_allclose(ac.e_A, (1 - (1 - 0.02 / kappa) ** N) * b, rtol=1e-12)
