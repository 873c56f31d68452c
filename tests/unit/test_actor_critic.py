"""Section 2 and 4 of the paper: s, Eq. (1)-(4), (11), (12), the sigma schedule, coloured noise."""

import numpy as np
import pytest
from _ac_steps import act as _act
from _ac_steps import observe as _observe
from hypothesis import given, settings
from hypothesis import strategies as st

from hkrl_edu.actor_critic import (
    ActorCritic,
    ActorCriticParams,
    actor_update,
    command,
    critic_update,
    probe_strength,
    s,
    s_prime,
    td_error,
    td_error_euler,
)
from hkrl_edu.ngnet import Grid, features, features_dx, ngnet, ngnet_dx, wrap_angle
from hkrl_edu.noise import ColouredNoise, coloured_noise_step


# --- s(x) -------------------------------------------------------------------------------------
@pytest.mark.equation("s")
def test_s_derivative_matches_finite_difference_and_limits():
    x = np.linspace(-6, 6, 241)
    h = 1e-6
    fd = (s(x + h) - s(x - h)) / (2 * h)
    np.testing.assert_allclose(s_prime(x), fd, rtol=1e-8, atol=1e-10)
    assert s(np.inf) == pytest.approx(1.0) and s(-np.inf) == pytest.approx(-1.0)
    assert s(0.0) == 0.0 and s_prime(0.0) == 1.0
    # odd function, strictly inside (-1, 1)
    np.testing.assert_allclose(s(-x), -s(x), atol=0)
    assert np.all(np.abs(s(x)) < 1)
    # known value: s(2/pi) = (2/pi) arctan(1) = 1/2
    assert s(2 / np.pi) == pytest.approx(0.5, rel=1e-14)


@given(st.floats(-1e3, 1e3))
def test_s_is_monotone_and_bounded(x):
    assert abs(s(x)) < 1.0 or abs(x) > 1e2
    assert s(x + 1e-3) > s(x) or abs(x) > 1e2


# --- Eq. (1) ----------------------------------------------------------------------------------
@pytest.mark.equation("1")
def test_command_is_scaled_squashed_sum():
    rng = np.random.default_rng(0)
    A, n, sig = rng.normal(size=(3, 100))
    sig = np.abs(sig)
    u = command(A, n, sig, u_max=5.0)
    np.testing.assert_allclose(u, 5.0 * (2 / np.pi) * np.arctan(np.pi / 2 * (A + sig * n)), rtol=1e-14)
    assert np.all(np.abs(u) < 5.0)
    # zero probe strength gives the deterministic policy
    np.testing.assert_array_equal(command(A, n, 0.0), s(A))


# --- Eq. (2): NGnet -------------------------------------------------------------------------
@pytest.mark.equation("2")
def test_ngnet_normalised_periodic_and_fd_gradient():
    grid = Grid.pendulum()
    rng = np.random.default_rng(1)
    x = np.column_stack([rng.uniform(-np.pi, np.pi, 200), rng.uniform(-7, 7, 200)])
    b = features(x, grid)
    assert b.shape == (200, 225)
    np.testing.assert_allclose(b.sum(-1), 1.0, rtol=1e-13)
    assert np.all(b >= 0)
    # periodic in theta: x and x + 2 pi give the same basis
    np.testing.assert_allclose(features(x + [2 * np.pi, 0], grid), b, atol=1e-13)
    # d/dx against central differences, for the basis and for the output A = w . b
    w = rng.normal(size=225)
    h = 1e-6
    dA = ngnet_dx(w, x, grid)
    for d in range(2):
        e = np.zeros(2)
        e[d] = h
        fd = (ngnet(w, features(x + e, grid)) - ngnet(w, features(x - e, grid))) / (2 * h)
        np.testing.assert_allclose(dA[:, d], fd, rtol=1e-6, atol=1e-8)
    db = features_dx(x[:5], grid)
    fd0 = (features(x[:5] + [h, 0], grid) - features(x[:5] - [h, 0], grid)) / (2 * h)
    np.testing.assert_allclose(db[..., 0], fd0, atol=1e-7)
    # derivative of a normalised basis sums to zero (the basis sums to one everywhere)
    np.testing.assert_allclose(db.sum(-2), 0.0, atol=1e-12)


@pytest.mark.equation("2")
def test_ngnet_matches_paper_formula_with_rho():
    """Eq. (2) literally: N(x) sum_i w_i exp(-|x - mu_i|^2 / (2 rho^2)), rho = Delta / sqrt 2."""
    grid = Grid.regular([-1.0, -2.0], [1.0, 2.0], (5, 7))
    mu = np.array([[a, b] for a in grid.centres[0] for b in grid.centres[1]])
    rho = np.array([grid.widths[0], grid.widths[1]]) / np.sqrt(2)
    rng = np.random.default_rng(2)
    w = rng.normal(size=35)
    x = rng.uniform(-1.5, 1.5, size=(20, 2))
    g = np.exp(-(((x[:, None, :] - mu[None]) / rho) ** 2).sum(-1) / 2)
    A_paper = (g * w).sum(-1) / g.sum(-1)
    np.testing.assert_allclose(ngnet(w, features(x, grid)), A_paper, rtol=1e-12)
    # a constant weight vector gives a constant output (normalisation)
    np.testing.assert_allclose(ngnet(np.full(35, 3.0), features(x, grid)), 3.0, rtol=1e-13)


def test_ngnet_per_axis_grids_match_separate_grids():
    limits = np.array([np.pi / 8, np.pi / 4] * 6)
    grid = Grid.hexapod(limits)
    rng = np.random.default_rng(3)
    x = rng.normal(size=(4, 12, 2))
    b = features(x, grid)
    assert b.shape == (4, 12, 225)
    for a in (0, 1, 7):
        g1 = Grid.regular([-limits[a], -1.25 * np.pi], [limits[a], 1.25 * np.pi], (15, 15))
        np.testing.assert_allclose(b[:, a], features(x[:, a], g1), rtol=1e-13)


@pytest.mark.parametrize("grid", [Grid.pendulum(), Grid.hexapod(np.array([np.pi / 8, np.pi / 4] * 6)),
                                  Grid.regular([-1.0, -2.0], [1.0, 2.0], (5, 5), (True, False))])
def test_ngnet_all_dimensions_at_once_equals_one_at_a_time(grid):
    # the stacked fast path (equal centre counts) must give the per-dimension numbers bit for bit
    from hkrl_edu.ngnet import _axis_factors, _factor

    rng = np.random.default_rng(4)
    x = rng.normal(size=(3, *grid.axes, grid.dims)) * 3
    fast, fast_d = _axis_factors(x, grid, True)
    for d in range(grid.dims):
        b, db = _factor(x[..., d, None], grid.centres[d], np.asarray(grid.widths[d])[..., None],
                        grid.periodic[d], True)
        assert np.array_equal(fast[d], b) and np.array_equal(fast_d[d], db)
    # a grid with unequal counts takes the per-dimension path and still sums to one
    g2 = Grid.regular([-1.0, -2.0], [1.0, 2.0], (4, 6))
    assert g2._stacked is None
    np.testing.assert_allclose(features(x[:2, ..., :2].reshape(-1, 2)[:5], g2).sum(-1), 1.0,
                               rtol=1e-12)


def test_grid_and_features_reject_bad_input():
    with pytest.raises(ValueError, match="width_factor"):
        Grid.pendulum(width_factor=-1.0)
    with pytest.raises(ValueError, match="counts"):
        Grid.regular([0.0], [1.0], (1,))
    with pytest.raises(ValueError, match="highs"):
        Grid.regular([1.0], [0.0], (3,))
    with pytest.raises(ValueError, match="x must have shape"):
        features(np.zeros((3, 3)), Grid.pendulum())
    with pytest.raises(ValueError, match="x must be finite"):
        features(np.array([np.nan, 0.0]), Grid.pendulum())


def test_wrap_angle_range():
    x = np.linspace(-20, 20, 1001)
    w = wrap_angle(x)
    assert np.all(w >= -np.pi) and np.all(w < np.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(x), atol=1e-12)


# --- Eq. (3) ----------------------------------------------------------------------------------
@pytest.mark.equation("3")
def test_actor_update_moves_output_along_delta_times_n():
    grid = Grid.pendulum()
    rng = np.random.default_rng(4)
    x = np.array([0.3, -1.0])
    b = features(x, grid)
    w = rng.normal(size=225)
    for delta, n in [(1.0, 0.5), (-2.0, 0.5), (0.7, -1.2), (-0.3, -0.8)]:
        dw = actor_update(delta, n, b, eta_A=5.0, dt=0.02)
        change = ngnet(w + dw, b) - ngnet(w, b)
        assert np.sign(change) == np.sign(delta * n)
        # exact: Delta A = eta dt delta n |b|^2
        assert change == pytest.approx(5.0 * 0.02 * delta * n * (b @ b), rel=1e-12)


# --- Eq. (4) and (11) -------------------------------------------------------------------------
@pytest.mark.equation("4", "11")
def test_euler_td_error_converges_to_continuous_td_error():
    tau = 1.0
    V = lambda t: np.sin(3 * t) + 0.5 * t**2  # noqa: E731
    Vdot = lambda t: 3 * np.cos(3 * t) + t  # noqa: E731
    t, r = 0.7, 0.25
    exact = td_error(r, V(t), Vdot(t), tau)
    errs = []
    for dt in [1e-1, 1e-2, 1e-3, 1e-4]:
        errs.append(abs(td_error_euler(r, V(t), V(t - dt), dt, tau) - exact))
    # first-order convergence: each tenfold smaller dt cuts the error about tenfold
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all(ratios > 8) and np.all(ratios < 12)
    assert errs[-1] < 1e-3
    # known value of Eq. (4)
    assert td_error(1.0, 2.0, 0.5, 2.0) == pytest.approx(0.5)


@pytest.mark.equation("11")
def test_euler_td_error_zero_for_exact_value_of_constant_reward():
    """With constant reward r the true value is V = r tau; the exact discrete fixed point of Eq. (11)
    is V* = r dt / (dt/tau) = r tau as well, so delta vanishes there."""
    for dt in (0.02, 0.1):
        assert td_error_euler(0.4, 0.4 * 1.0, 0.4 * 1.0, dt, 1.0) == pytest.approx(0.0, abs=1e-14)


# --- Eq. (12) ---------------------------------------------------------------------------------
@pytest.mark.equation("12")
def test_critic_step_reduces_squared_td_error():
    grid = Grid.pendulum()
    rng = np.random.default_rng(5)
    w = rng.normal(scale=0.3, size=225)
    x_prev, x_now = np.array([0.5, 1.0]), np.array([0.52, 1.1])
    b_prev, b_now = features(x_prev, grid), features(x_now, grid)
    r, dt, tau = 0.8, 0.02, 1.0

    def delta(w):
        return td_error_euler(r, ngnet(w, b_now), ngnet(w, b_prev), dt, tau)

    d0 = delta(w)
    w1 = w + critic_update(d0, b_prev, eta_C=1.0, dt=dt)
    assert delta(w1) ** 2 < d0**2
    # and the step is eta dt delta b_prev exactly
    np.testing.assert_allclose(w1 - w, 1.0 * dt * d0 * b_prev, rtol=1e-12, atol=1e-15)


# --- sigma ------------------------------------------------------------------------------------
@pytest.mark.equation("sigma")
def test_sigma_schedule_limits_and_linear_part():
    V = np.array([-5.0, -1.0, 0.0, 0.5, 1.0, 3.0])
    sig = probe_strength(V, 0.5, -1.0, 1.0)
    np.testing.assert_allclose(sig, [0.5, 0.5, 0.25, 0.125, 0.0, 0.0])


# --- coloured noise ---------------------------------------------------------------------------
@pytest.mark.equation("noise")
def test_noise_autocorrelation_and_variance():
    dt, tau = 0.02, 0.1
    rng = np.random.default_rng(6)
    T, B = 20000, 20
    n = rng.standard_normal(B)
    xs = np.empty((T, B))
    for t in range(T):
        n = coloured_noise_step(n, rng.standard_normal(B), dt, tau)
        xs[t] = n
    N = T * B
    var = xs.var()
    # stationary variance 1; standard error of the variance ~ sqrt(2 (1 + a^2)/(1 - a^2) / N)
    a = np.exp(-dt / tau)
    se = np.sqrt(2 * (1 + a * a) / (1 - a * a) / N)
    assert abs(var - 1.0) < 5 * se
    for k in (1, 2, 5, 10):
        ac = (xs[:-k] * xs[k:]).mean() / var
        assert ac == pytest.approx(np.exp(-k * dt / tau), abs=0.02)


def test_noise_class_reset_and_checkpoint():
    rng = np.random.default_rng(7)
    cn = ColouredNoise((5,), dt=0.02, tau_n=0.1)
    cn.reset(rng)
    st_ = cn.get_state()
    a = cn.step(np.random.default_rng(1)).copy()
    cn.set_state(st_)
    np.testing.assert_array_equal(cn.step(np.random.default_rng(1)), a)
    with pytest.raises(ValueError, match="tau_n"):
        ColouredNoise((2,), tau_n=0.0)
    with pytest.raises(ValueError, match="dt"):
        coloured_noise_step(0.0, 0.0, dt=-1.0)


# --- the ActorCritic composition --------------------------------------------------------------
def test_actor_critic_learns_value_of_constant_reward():
    """Constant reward r = 1 on a fixed state: V converges to the discrete fixed point r tau."""
    ac = ActorCritic(Grid.pendulum(), (3,), ActorCriticParams(eta_C=1.0, eta_A=0.0))
    x = np.array([[0.1, 0.0], [2.0, 1.0], [-3.0, -5.0]])
    for _ in range(3000):
        b, V, _ = _observe(ac, x, np.ones(3))
        _act(ac, b, V, np.zeros(3))
    np.testing.assert_allclose(V, 1.0, rtol=1e-3)


def test_actor_critic_history_is_not_learned_across_reset_and_checkpoint_roundtrip():
    ac = ActorCritic(Grid.pendulum(), (2,), ActorCriticParams(kappa=0.1))
    x = np.array([[0.1, 0.0], [2.0, 1.0]])
    b, V, d = _observe(ac, x, np.ones(2))
    assert np.all(d == 0)  # no previous step yet
    _act(ac, b, V, np.ones(2))
    ac.reset_history(np.array([True, False]))
    b, V, d = _observe(ac, x, np.ones(2))
    assert d[0] == 0 and d[1] != 0
    st_ = ac.get_state()
    _act(ac, b, V, np.ones(2))
    u1 = _observe(ac, x, np.zeros(2))[2]
    ac.set_state(st_)
    _act(ac, b, V, np.ones(2))
    np.testing.assert_array_equal(_observe(ac, x, np.zeros(2))[2], u1)


def test_actor_critic_rejects_bad_parameters():
    g = Grid.pendulum()
    for kw, name in [({"dt": 0.0}, "dt"), ({"eta_A": -1.0}, "eta_A"), ({"eta_C": -1.0}, "eta_C"),
                     ({"tau": -1.0}, "tau"), ({"kappa": 0.001}, "kappa")]:
        with pytest.raises(ValueError, match=name):
            ActorCritic(g, (1,), ActorCriticParams(**kw))
    with pytest.raises(ValueError, match="V0"):
        ActorCritic(g, (1,), ActorCriticParams(V0=1.0, V1=1.0))
    ac = ActorCritic(g, (1,))
    with pytest.raises(ValueError, match="r must be finite"):
        _observe(ac, np.zeros((1, 2)), np.array([np.nan]))


@settings(max_examples=30, deadline=None)
@given(st.floats(-3, 3), st.floats(-3, 3))
def test_critic_update_is_linear_in_delta(d1, d2):
    g = np.linspace(0, 1, 9)
    np.testing.assert_allclose(critic_update(d1 + d2, g, 1.0, 0.02),
                               critic_update(d1, g, 1.0, 0.02) + critic_update(d2, g, 1.0, 0.02),
                               atol=1e-12)


def test_actor_critic_takes_one_parameter_object_validated_when_made():
    """ActorCritic(grid, batch_shape, params): the params object is kept as given (validated once,
    when it was made); the default is ActorCriticParams(); anything else is refused."""
    p = ActorCriticParams(eta_A=2.0, kappa=0.1)
    a = ActorCritic(Grid.pendulum(), (2,), p)
    assert a.params is p and a.e_V is not None
    assert ActorCritic(Grid.pendulum(), (2,)).params == ActorCriticParams()
    assert ActorCritic(Grid.pendulum(), (2,)).e_V is None
    with pytest.raises(ValueError, match="params must be an ActorCriticParams"):
        ActorCritic(Grid.pendulum(), (2,), {"eta_A": 2.0})
    for kw, name in [({"dt": 0.0}, "dt"), ({"eta_C": -1.0}, "eta_C"), ({"V0": 1.0}, "V0"),
                     ({"kappa": 0.001}, "kappa")]:
        with pytest.raises(ValueError, match=name):
            ActorCriticParams(**kw)


def test_coloured_noise_default_correlation_time_is_tau_n():
    import inspect

    from hkrl_edu.noise import TAU_N, coloured_noise_step

    assert ColouredNoise((2,)).tau_n == TAU_N == 0.1
    assert inspect.signature(coloured_noise_step).parameters["tau_n"].default == TAU_N


def test_row_mask_reads_none_masks_and_indices_and_names_the_parameter():
    from hkrl_edu._numerics import row_mask

    np.testing.assert_array_equal(row_mask(None, (3,)), [True, True, True])
    m = np.array([True, False, True])
    assert row_mask(m, (3,)) is m
    np.testing.assert_array_equal(row_mask(np.array([2, -3, 2]), (3,)), [True, False, True])
    np.testing.assert_array_equal(row_mask(np.array([], dtype=int), (3,)), [False] * 3)
    with pytest.raises(ValueError, match=r"rows_x.*\(3,\)"):
        row_mask(np.array([True, False]), (3,), name="rows_x")
    with pytest.raises(ValueError, match=r"rows.*\[-3, 2\]"):
        row_mask(np.array([3]), (3,))
    with pytest.raises(ValueError, match="rows"):
        row_mask("all", (3,))


def test_updates_written_into_out_equal_the_plain_equations_to_the_last_bit():
    """critic_update / actor_update with ``out=`` (the learners' reused buffer) give the bits of the
    plain expressions of Eq. (12) and Eq. (3), for one NGnet and for per-axis NGnets."""
    rng = np.random.default_rng(5)
    for fshape in ((7, 225), (4, 12, 225)):
        delta = rng.standard_normal(fshape[:1])
        g = rng.random(fshape)
        n = rng.standard_normal(fshape[:-1])
        d = delta.reshape(delta.shape + (1,) * (len(fshape) - 1))
        out = np.empty(fshape)
        # Eq. (12): (eta_C dt) delta dV/dw, written out
        plain_c = (1.0 * 0.02) * d * g
        assert critic_update(delta, g, 1.0, 0.02, out=out) is out
        assert np.array_equal(out, plain_c) and np.array_equal(critic_update(delta, g, 1.0, 0.02), plain_c)
        # Eq. (3): (eta_A dt) delta n dA/dw, written out
        dn = delta.reshape(delta.shape + (1,) * (n.ndim - 1)) * n
        plain_a = (5.0 * 0.02) * dn[..., None] * g
        assert actor_update(delta.reshape(dn.shape[:1] + (1,) * (n.ndim - 1)), n, g, 5.0, 0.02,
                            out=out) is out
        assert np.array_equal(out, plain_a)
