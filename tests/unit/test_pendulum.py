"""Physics and task tests for :mod:`hkrl_edu.pendulum` (the paper's Section 4.1, Doya 2000).

The physics tests check the integrator against mathematics: the Jacobi-elliptic closed form, the
energy invariant and the energy balance, the harmonic limit, time reversal, the period formula.
The task tests pin down the protocol of docs/design.md, "The swing-up task".
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hkrl_edu.pendulum import (
    PendulumParams,
    PendulumSwingUp,
    elliptic_solution,
    energy,
    period,
    simulate,
    simulate_trajectory,
    video,
    wrap_angle,
)
from hkrl_edu.pendulum_batch import PendulumSwingUpBatch
from hkrl_edu.render import animate_pendulum

P = PendulumParams()
FRICTIONLESS = PendulumParams(mu=0.0)
DT = 0.02


def run_steps(state, torques, params=P, dt=DT):
    """Chain simulate over control steps; returns the states after each step, (T, ..., 2)."""
    s = np.asarray(state, dtype=float)
    out = []
    for u in torques:
        s = simulate(s, u, dt, params)
        out.append(s)
    return np.array(out)


# ------------------------------------------------------------------------------------------------
# Closed forms
# ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("phi0", [0.1, 0.5, 1.0, 2.0, 2.5, 3.0])
def test_simulate_matches_elliptic_solution_over_ten_periods(phi0):
    """Frictionless, torque-free release from rest: theta(t) = pi - phi(t) (Jacobi sn)."""
    T = period(phi0, FRICTIONLESS)
    n = int(np.ceil(10 * T / DT))
    traj = run_steps([np.pi - phi0, 0.0], np.zeros(n), FRICTIONLESS)
    t = DT * np.arange(1, n + 1)
    phi, phidot = elliptic_solution(phi0, t, FRICTIONLESS, return_velocity=True)
    assert np.max(np.abs((np.pi - traj[:, 0]) - phi)) < 1e-8
    assert np.max(np.abs(-traj[:, 1] - phidot)) < 1e-8


def test_elliptic_solution_solves_the_pendulum_equation():
    """phi'' = -(g/l) sin(phi), phi(0) = phi0, phi'(0) = 0, checked by finite differences."""
    phi0, h = 2.0, 1e-4
    t = np.linspace(0.0, 5.0, 101)
    phi, phidot = elliptic_solution(phi0, t, P, return_velocity=True)
    fd1 = (elliptic_solution(phi0, t + h, P) - elliptic_solution(phi0, t - h, P)) / (2 * h)
    fd2 = (elliptic_solution(phi0, t + h, P) - 2 * phi + elliptic_solution(phi0, t - h, P)) / h**2
    assert np.allclose(fd1, phidot, atol=1e-7)
    assert np.allclose(fd2, -(P.g / P.l) * np.sin(phi), atol=1e-5)
    assert phi[0] == pytest.approx(phi0, abs=1e-14) and abs(phidot[0]) < 1e-14


def test_period_limits_and_periodicity():
    T0 = 2 * np.pi * np.sqrt(P.l / P.g)
    assert period(1e-6) == pytest.approx(T0, rel=1e-12)
    # second-order expansion T = T0 (1 + phi0^2 / 16 + 11 phi0^4 / 3072)
    assert period(0.1) == pytest.approx(T0 * (1 + 0.1**2 / 16 + 11 * 0.1**4 / 3072), rel=1e-8)
    assert period(3.1) > 3 * T0  # diverges towards the upright
    for phi0 in (0.3, 2.9):
        T = period(phi0)
        t = np.linspace(0, 3, 17)
        assert np.allclose(elliptic_solution(phi0, t + T), elliptic_solution(phi0, t), atol=1e-10)


@pytest.mark.parametrize("phi0", [0.2, 1.5, 3.0])
def test_period_formula_matches_measured_zero_crossings(phi0):
    """Zero crossings of phi = pi - theta (Newton steps on the integrator) are T/2 apart."""
    T = period(phi0, FRICTIONLESS)
    n = int(np.ceil(10.6 * T / DT))
    traj = run_steps([np.pi - phi0, 0.0], np.zeros(n), FRICTIONLESS)
    phi = np.pi - traj[:, 0]
    k = np.flatnonzero(np.sign(phi[:-1]) != np.sign(phi[1:]))  # crossing in (t_k, t_k+1]
    crossings = []
    for i in k:
        t_c, s = DT * (i + 1), traj[i]
        dt_c = 0.0
        for _ in range(6):  # Newton on phi(t_c + dt_c) = 0 with phi' = -omega
            s_c = simulate(s, 0.0, dt_c, FRICTIONLESS) if dt_c >= 0 else None
            if s_c is None:
                s_c = simulate(traj[i - 1], 0.0, dt_c + DT, FRICTIONLESS)
            dt_c += (np.pi - s_c[0]) / s_c[1]
        crossings.append(t_c + dt_c)
    crossings = np.array(crossings)
    assert len(crossings) >= 21
    T_meas = (crossings[20] - crossings[0]) / 10
    assert T_meas == pytest.approx(T, abs=1e-8)
    # first crossing a quarter period after release
    assert crossings[0] == pytest.approx(T / 4, abs=1e-8)


# ------------------------------------------------------------------------------------------------
# Invariants and limits
# ------------------------------------------------------------------------------------------------


def test_energy_values():
    assert energy([0.0, 0.0]) == pytest.approx(P.m * P.g * P.l)
    assert energy([np.pi, 0.0]) == pytest.approx(-P.m * P.g * P.l)
    assert energy([[np.pi, 2.0], [0.0, 0.0]]).shape == (2,)


@pytest.mark.parametrize("state", [[np.pi - 2.5, 0.0], [0.3, 0.0], [np.pi, 7.0], [1.0, -9.0]])
def test_energy_conserved_without_friction_and_torque(state):
    """100 s in 0.02 s steps: relative energy drift < 1e-9 (oscillating and rotating motions)."""
    traj = run_steps(state, np.zeros(5000), FRICTIONLESS)
    E0 = energy(state, FRICTIONLESS)
    E = energy(traj, FRICTIONLESS)
    assert np.max(np.abs(E - E0)) / max(abs(E0), P.m * P.g * P.l) < 1e-9


def test_energy_balance_with_friction_and_torque():
    """E(T) - E(0) = int (-mu omega^2 + u omega) dt along a trajectory with piecewise-constant u.

    Under a constant torque over a step, int u omega dt = u (theta_end - theta_start) exactly; the
    friction integral uses 6-point Gauss-Legendre quadrature in each step (exact to degree 11),
    its nodes evaluated by the integrator itself.
    """
    params = PendulumParams(mu=0.2)
    rng = np.random.default_rng(3)
    n = 500
    torques = params.u_max * rng.uniform(-1, 1, n)
    s0 = np.array([2.0, 1.0])
    traj = run_steps(s0, torques, params)
    starts = np.vstack([s0, traj[:-1]])
    work = np.sum(torques * (traj[:, 0] - starts[:, 0]))
    x, w = np.polynomial.legendre.leggauss(6)
    dissipated = 0.0
    for xj, wj in zip(x, w):
        nodes = simulate(starts, torques, DT * (xj + 1) / 2, params)  # all steps in one call
        dissipated += wj * DT / 2 * np.sum(params.mu * nodes[:, 1] ** 2)
    dE = energy(traj[-1], params) - energy(s0, params)
    assert abs(dissipated) > 1.0  # the friction term matters
    assert dE == pytest.approx(work - dissipated, abs=1e-8)


@pytest.mark.parametrize("phi0", [1e-2, 1e-3])
def test_small_angle_limit_is_the_damped_harmonic_oscillator(phi0):
    """phi'' + (mu / m l^2) phi' + (g / l) phi = 0 near the hanging position; error O(phi0^3)."""
    n = 500  # 10 s
    traj = run_steps([np.pi - phi0, 0.0], np.zeros(n), P)
    t = DT * np.arange(1, n + 1)
    gamma = P.mu / (2 * P.m * P.l**2)
    wd = np.sqrt(P.g / P.l - gamma**2)
    phi_ho = phi0 * np.exp(-gamma * t) * (np.cos(wd * t) + gamma / wd * np.sin(wd * t))
    rel = np.max(np.abs((np.pi - traj[:, 0]) - phi_ho)) / phi0
    # the period grows by phi0^2/16: phase error omega0 t phi0^2 / 16 ~ 2 phi0^2 after 10 s
    assert rel < 3 * phi0**2
    assert rel > 0.3 * phi0**2  # and it is the nonlinearity, not noise, that we see


def test_small_angle_limit_converges_quadratically():
    errs = []
    for phi0 in (1e-2, 1e-3):
        traj = run_steps([np.pi - phi0, 0.0], np.zeros(250), FRICTIONLESS)
        t = DT * np.arange(1, 251)
        errs.append(np.max(np.abs((np.pi - traj[:, 0]) - phi0 * np.cos(P.omega0 * t))) / phi0)
    assert 70 < errs[0] / errs[1] < 130


def test_time_reversal_without_friction():
    """mu = 0: run forward, flip omega, replay the torques backwards, flip: back at the start."""
    rng = np.random.default_rng(7)
    torques = FRICTIONLESS.u_max * rng.uniform(-1, 1, 250)
    s0 = np.array([2.5, -1.0])
    fwd = run_steps(s0, torques, FRICTIONLESS)[-1]
    back = run_steps(fwd * [1, -1], torques[::-1], FRICTIONLESS)[-1] * [1, -1]
    assert np.max(np.abs(back - s0)) < 1e-9


def test_free_rotor_closed_form():
    """g = 0: omega' = (u - mu omega) / (m l^2), solved by exponentials (friction and torque)."""
    params = PendulumParams(g=0.0, mu=0.3, m=2.0, l=0.5)
    tau = params.m * params.l**2 / params.mu
    u, w0, th0 = 1.5, -2.0, 0.7
    w_inf = u / params.mu
    t = np.array([0.02, 0.5, 3.0, 10.0])
    out = np.array([simulate([th0, w0], u, ti, params) for ti in t])
    decay = np.exp(-t / tau)
    assert np.allclose(out[:, 1], w_inf + (w0 - w_inf) * decay, rtol=1e-9, atol=1e-9)
    assert np.allclose(out[:, 0], th0 + w_inf * t + (w0 - w_inf) * tau * (1 - decay),
                       rtol=1e-9, atol=1e-9)


def test_hanging_and_upright_equilibria_are_exact():
    s = simulate([[np.pi, 0.0], [0.0, 0.0]], 0.0, 20.0)
    assert s[1, 0] == 0.0 and s[1, 1] == 0.0
    # sin(float(pi)) = 1.2e-16, not 0: the hanging state moves by rounding only
    assert abs(s[0, 0] - np.pi) < 1e-10 and abs(s[0, 1]) < 1e-10


# ------------------------------------------------------------------------------------------------
# The integrator itself: tolerance, batching, composition
# ------------------------------------------------------------------------------------------------


def reference(state, torque, duration, params=P, pieces=16):
    """A much tighter reference: rtol 1e-13, the interval cut into ``pieces`` chained calls."""
    s = np.asarray(state, dtype=float)
    for _ in range(pieces):
        s = simulate(s, torque, duration / pieces, params, rtol=1e-13, atol=1e-15)
    return s


def test_one_control_step_meets_the_tolerance():
    rng = np.random.default_rng(0)
    n = 1000
    states = np.stack([rng.uniform(-5 * np.pi, 5 * np.pi, n), rng.uniform(-20, 20, n)], axis=1)
    u = rng.uniform(-P.u_max, P.u_max, n)
    states[:100, 1] *= 4  # up to 80 rad/s: these reject the first step and take several
    err = np.abs(simulate(states, u, DT) - reference(states, u, DT))
    assert np.all(err <= 1e-10 * (1 + np.abs(states)))
    # the scipy solve_ivp route gives the same answer
    ivp = simulate(states[:200], u[:200], DT, method="DOP853")
    err = np.abs(ivp - reference(states[:200], u[:200], DT))
    assert np.all(err <= 1e-10 * (1 + np.abs(states[:200])))


@pytest.mark.parametrize("method", ["RK45", "LSODA", "Radau"])
def test_solve_ivp_methods_agree(method):
    rng = np.random.default_rng(1)
    states = np.stack([rng.uniform(-np.pi, np.pi, 8), rng.uniform(-8, 8, 8)], axis=1)
    u = rng.uniform(-5, 5, 8)
    a = simulate(states, u, 0.5, method=method)
    b = simulate(states, u, 0.5)
    assert np.max(np.abs(a - b)) < 1e-7


def test_batch_of_50_equals_50_single_integrations():
    """Each row has its own step size and error norm, so the batch does not change its numbers."""
    rng = np.random.default_rng(2)
    states = np.stack([rng.uniform(-np.pi, np.pi, 50), rng.uniform(-8, 8, 50)], axis=1)
    states[:5, 1] *= 5  # some fast rows that need several integrator steps
    u = rng.uniform(-5, 5, 50)
    for duration in (DT, 0.5):
        batch = simulate(states, u, duration)
        single = np.array([simulate(states[i], u[i], duration) for i in range(50)])
        assert np.max(np.abs(batch - single)) < 1e-12
    # over 200 control steps with changing torques
    s_b = states.copy()
    s_1 = states.copy()
    for k in range(200):
        uk = rng.uniform(-5, 5, 50)
        s_b = simulate(s_b, uk, DT)
        s_1 = np.array([simulate(s_1[i], uk[i], DT) for i in range(50)])
    assert np.max(np.abs(s_b - s_1)) < 1e-12


def test_broadcasting_shapes():
    s = np.zeros((3, 4, 2))
    s[..., 0] = np.pi - 0.5
    out = simulate(s, 1.0, DT)
    assert out.shape == (3, 4, 2)
    out2 = simulate(s, np.linspace(-1, 1, 4), DT)
    assert np.allclose(out2[0], out2[2])
    assert np.array_equal(simulate(s, 0.0, 0.0), s)
    traj = simulate_trajectory(s[0], 0.0, [0.0, 0.1, 0.2])
    assert traj.shape == (3, 4, 2) and np.array_equal(traj[0], s[0])


@settings(max_examples=30, deadline=None)
@given(theta=st.floats(-10, 10), omega=st.floats(-10, 10), u=st.floats(-5, 5),
       t1=st.floats(0.0, 0.3), t2=st.floats(0.0, 0.3))
def test_flow_composition(theta, omega, u, t1, t2):
    """The flow is a semigroup: simulate(simulate(s, t1), t2) = simulate(s, t1 + t2)."""
    s = np.array([theta, omega])
    a = simulate(simulate(s, u, t1), u, t2)
    b = simulate(s, u, t1 + t2)
    assert np.allclose(a, b, rtol=1e-9, atol=1e-9)


# ------------------------------------------------------------------------------------------------
# Bad input
# ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("kw, name", [
    ({"m": 0.0}, "m"), ({"l": -1.0}, "l"), ({"mu": -0.1}, "mu"), ({"u_max": 0.0}, "u_max"),
    ({"g": float("nan")}, "g"), ({"m": float("inf")}, "m"),
])
def test_params_validation_names_the_parameter(kw, name):
    with pytest.raises(ValueError, match=rf"^{name} must"):
        PendulumParams(**kw)


def test_params_are_frozen():
    import dataclasses

    with pytest.raises(dataclasses.FrozenInstanceError):
        P.m = 2.0


@pytest.mark.parametrize("args, kwargs, name", [
    (([np.nan, 0.0], 0.0, DT), {}, "state"),
    (([0.0, np.inf], 0.0, DT), {}, "state"),
    (([0.0, 0.0, 0.0], 0.0, DT), {}, "state"),
    (([0.0, 0.0], 0.0, -DT), {}, "duration"),
    (([0.0, 0.0], np.nan, DT), {}, "torque"),
    (([[0.0, 0.0]] * 3, [1.0, 2.0], DT), {}, "torque"),
    (([0.0, 0.0], 0.0, DT), {"rtol": 0.0}, "rtol"),
    (([0.0, 0.0], 0.0, DT), {"atol": -1.0}, "atol"),
    (([0.0, 0.0], 0.0, DT), {"method": "Euler"}, "method"),
    (([0.0, 0.0], 0.0, DT), {"params": "P"}, "params"),
])
def test_simulate_bad_input(args, kwargs, name):
    with pytest.raises(ValueError, match=name):
        simulate(*args, **kwargs)


def test_closed_forms_bad_input():
    with pytest.raises(ValueError, match="phi0"):
        period(np.pi)
    with pytest.raises(ValueError, match="phi0"):
        elliptic_solution(4.0, 1.0)
    with pytest.raises(ValueError, match="state"):
        energy([1.0])


@pytest.mark.parametrize("kw, name", [
    ({"n": 0}, "n"), ({"n": 2.5}, "n"), ({"n": 2, "dt": 0.0}, "dt"),
    ({"n": 2, "dt": 0.03}, "trial_duration"), ({"n": 2, "penalty_duration": 0.05}, "penalty"),
    ({"n": 2, "theta_limit": -1.0}, "theta_limit"),
])
def test_batch_env_bad_arguments(kw, name):
    with pytest.raises(ValueError, match=name):
        PendulumSwingUpBatch(**kw)


def test_batch_env_bad_step_and_reset_input():
    env = PendulumSwingUpBatch(3)
    with pytest.raises(RuntimeError):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="rngs"):
        env.reset([np.random.default_rng(0)] * 2)
    env.reset([np.random.default_rng(i) for i in range(3)])
    with pytest.raises(ValueError, match="u must"):
        env.step([0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="u must"):
        env.step(np.zeros(4))
    with pytest.raises(ValueError, match="rows"):
        env.reset(None, rows=[5], state=[[0.0, 0.0]])
    with pytest.raises(ValueError, match="render_mode"):
        PendulumSwingUp(render_mode="human")


# ------------------------------------------------------------------------------------------------
# The single-pendulum Gymnasium env
# ------------------------------------------------------------------------------------------------


def test_check_env_passes():
    gym_checker = pytest.importorskip("gymnasium.utils.env_checker")
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinity.*")  # omega is unbounded
        warnings.filterwarnings("ignore", message=".*spec.*")
        gym_checker.check_env(PendulumSwingUp(render_mode="rgb_array"), skip_render_check=False)


def test_spaces_and_reset_determinism():
    env = PendulumSwingUp()
    assert env.action_space.shape == (1,) and env.action_space.dtype == np.float32
    assert env.observation_space.shape == (2,) and env.observation_space.dtype == np.float32
    o1, info = env.reset(seed=42)
    o2, _ = env.reset(seed=42)
    o3, _ = env.reset(seed=43)
    assert np.array_equal(o1, o2) and not np.array_equal(o1, o3)
    assert o1.dtype == np.float32 and o1[1] == 0.0 and -np.pi <= o1[0] < np.pi
    assert info == {"t_up": 0.0, "over_rotated": False, "in_penalty": False, "time": 0.0}
    # the start angle is the first uniform(-pi, pi) draw of the seeded generator
    assert o1[0] == np.float32(np.random.default_rng(42).uniform(-np.pi, np.pi))
    # unseeded resets continue the stream, deterministically
    env.reset(seed=5)
    seq_a = [env.reset()[0][0] for _ in range(3)]
    env.reset(seed=5)
    seq_b = [env.reset()[0][0] for _ in range(3)]
    assert seq_a == seq_b and len(set(seq_a)) == 3


def test_start_angles_cover_the_circle():
    env = PendulumSwingUp()
    env.reset(seed=0)
    th = np.array([env.reset()[0][0] for _ in range(400)])
    assert th.min() < -2.9 and th.max() > 2.9 and abs(th.mean()) < 0.3


def test_env_step_matches_simulate_and_clips_the_command():
    env = PendulumSwingUp()
    obs, _ = env.reset(options={"state": (2.0, 0.5)})
    obs, r, term, trunc, info = env.step(np.array([3.0], dtype=np.float32))  # clipped to 1
    s = simulate([2.0, 0.5], P.u_max * 1.0, DT)
    assert np.allclose(env.state, s, rtol=0, atol=0)
    assert obs[0] == np.float32(wrap_angle(s[0])) and obs[1] == np.float32(s[1])
    assert r == pytest.approx(np.cos(s[0]))
    assert info["time"] == pytest.approx(DT) and not term and not trunc


def test_balanced_upright_trial_truncates_after_20_s_with_full_t_up():
    env = PendulumSwingUp()
    env.reset(options={"state": (0.0, 0.0)})  # the upright equilibrium, exact under zero torque
    for k in range(1000):
        obs, r, term, trunc, info = env.step(np.zeros(1, dtype=np.float32))
        assert r == 1.0 and not term
        assert trunc == (k == 999)
    assert info["t_up"] == pytest.approx(20.0) and info["time"] == pytest.approx(20.0)


def test_t_up_on_a_constructed_trajectory():
    """A pendulum released near the top under a torque sequence: count |wrap| < pi/4 by hand."""
    rng = np.random.default_rng(11)
    u = rng.uniform(-1, 1, 1000).astype(np.float32)  # the env's actions are float32
    s0 = np.array([0.3, 0.0])
    traj = run_steps(s0, P.u_max * u.astype(float))
    assert np.all(np.abs(traj[:, 0]) <= 5 * np.pi)  # this sequence does not over-rotate
    up = np.abs(wrap_angle(traj[:, 0])) < np.pi / 4
    assert 0 < up.sum() < 1000
    env = PendulumSwingUp()
    env.reset(options={"state": s0})
    rewards = []
    for k in range(1000):
        _, r, term, trunc, info = env.step(np.array([u[k]], dtype=np.float32))
        rewards.append(r)
    assert trunc and not term
    assert info["t_up"] == pytest.approx(DT * up.sum(), abs=1e-12)
    assert np.allclose(rewards, np.cos(traj[:, 0]), atol=1e-12)


def pump(omega):
    """Bang-bang energy pumping, u = sign(omega): swings up, then spins and over-rotates."""
    return np.where(np.asarray(omega) >= 0, 1.0, -1.0)


def test_over_rotation_branch():
    """Pumping energy: over-rotation, then exactly 50 steps of r = -1, then terminated."""
    env = PendulumSwingUp()
    obs, _ = env.reset(options={"state": (np.pi - 0.1, 0.0)})
    rewards, thetas, infos = [], [], []
    for k in range(1100):
        obs, r, term, trunc, info = env.step(pump(obs[1:2]).astype(np.float32))
        rewards.append(r)
        thetas.append(env.state[0])
        infos.append(info)
        if term or trunc:
            break
    assert term and not trunc
    thetas = np.array(thetas)
    k0 = int(np.argmax(np.abs(thetas) > 5 * np.pi))  # the detecting step
    assert len(rewards) == k0 + 50
    assert np.all(np.array(rewards[k0:]) == -1.0) and rewards[k0 - 1] > -1.0
    up_before = np.sum(np.abs(wrap_angle(thetas[:k0])) < np.pi / 4)
    assert infos[-1]["t_up"] == pytest.approx(DT * up_before)
    assert not infos[k0 - 1]["over_rotated"] and infos[k0]["over_rotated"]
    assert all(i["in_penalty"] for i in infos[k0:-1]) and not infos[-1]["in_penalty"]
    # the dynamics went on during the penalty (the pendulum keeps spinning under the torque)
    assert abs(thetas[-1]) > abs(thetas[k0]) + 1.0


def test_render_rgb_array():
    env = PendulumSwingUp(render_mode="rgb_array")
    env.reset(seed=0)
    img0 = env.render()
    env.step(np.ones(1, dtype=np.float32))
    for _ in range(20):
        env.step(np.ones(1, dtype=np.float32))
    img1 = env.render()
    assert img0.shape == (500, 500, 3) and img0.dtype == np.uint8
    assert not np.array_equal(img0, img1)
    env.close()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium warns about render() without render_mode
        assert PendulumSwingUp().render() is None


# ------------------------------------------------------------------------------------------------
# The batched task
# ------------------------------------------------------------------------------------------------


def rngs(n, seed=0):
    return [np.random.default_rng([seed, i]) for i in range(n)]


def test_batch_reset_draws_one_generator_per_row():
    env = PendulumSwingUpBatch(4)
    obs = env.reset(rngs(4))
    expect = [np.random.default_rng([0, i]).uniform(-np.pi, np.pi) for i in range(4)]
    assert obs.shape == (4, 2) and obs.dtype == np.float64
    assert np.array_equal(env.state[:, 0], expect) and np.all(env.state[:, 1] == 0)


def test_batch_reset_of_selected_rows_and_independent_clocks():
    env = PendulumSwingUpBatch(3)
    g = rngs(3, seed=1)
    env.reset(g)
    for _ in range(10):
        env.step(np.array([0.5, -0.5, 1.0]))
    before = env.state.copy()
    env.reset(g, rows=np.array([False, True, False]))
    assert np.array_equal(env.state[[0, 2]], before[[0, 2]])
    assert env.state[1, 1] == 0.0 and env.state[1, 0] != before[1, 0]
    assert list(env.steps) == [10, 0, 10]
    assert np.allclose(env.time, [0.2, 0.0, 0.2])
    env.reset(g, rows=[0])
    assert list(env.steps) == [0, 0, 10]
    # clocks run independently: row 2 finishes 10 steps before rows 0 and 1
    env.state = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]])  # balanced: no over-rotation
    up_before = env.steps_up.copy()
    done_at = {}
    for k in range(1, 1001):
        _, r, done, info = env.step(np.zeros(3))
        for i in np.flatnonzero(done):
            done_at[i] = k
            assert info["t_up"][i] == pytest.approx(DT * (up_before[i] + k))
    assert done_at == {2: 990, 0: 1000, 1: 1000}


def test_batch_penalty_convention_and_late_over_rotation():
    """Over-rotation at step k: reward -1 on steps k..k+49, done on step k+49, even past 20 s."""
    # where does the pumped pendulum over-rotate?  (index k0 = step k0 + 1)
    probe = PendulumSwingUpBatch(1)
    obs = probe.reset(None, state=[[np.pi - 0.1, 0.0]])
    for k0 in range(1000):
        obs, *_ = probe.step(pump(obs[:, 1]))
        if probe.over_rotated[0]:
            break
    env = PendulumSwingUpBatch(2)
    obs = env.reset(None, state=[[np.pi - 0.1, 0.0], [np.pi - 0.1, 0.0]])
    # late clocks: row 0 over-rotates on its 1000th step (the last of the trial), row 1 ten steps
    # before; both penalties run their full 50 steps past 20 s
    env.steps[:] = [1000 - (k0 + 1), 1000 - (k0 + 1) - 10]
    rewards, dones, pens, ors, penalised, times = [], [], [], [], [], []
    for _ in range(400):
        obs, r, done, info = env.step(pump(obs[:, 1]))
        times.append(info["time"])
        rewards.append(r), dones.append(done), pens.append(info["in_penalty"])
        ors.append(info["over_rotated"]), penalised.append(info["penalised"])
    rewards, dones, pens, ors = map(np.array, (rewards, dones, pens, ors))
    for i in range(2):
        k0 = int(np.argmax(ors[:, i]))
        assert np.all(rewards[k0:k0 + 50, i] == -1.0) and rewards[k0 - 1, i] > -1.0
        assert np.flatnonzero(dones[:, i]).tolist() == [k0 + 49]
        assert np.all(pens[k0:k0 + 49, i]) and not pens[k0 + 49, i] and not pens[k0 - 1, i]
        assert np.all(np.array(penalised)[k0:k0 + 50, i])
    assert np.argmax(ors[:, 0]) == k0 and env.penalty_left.tolist() == [0, 0]
    assert times[k0 + 49][0] == pytest.approx(20.0 + 49 * DT)  # the trial lasted 20.98 s


def test_batch_equals_single_rows_to_1e_12():
    """A batch of 20 and 20 batches of one give the same trial, row by row, over 1000 steps."""
    n = 20
    cmd_rng = np.random.default_rng(9)
    cmds = np.clip(np.cumsum(cmd_rng.normal(0, 0.3, (1000, n)), axis=0), -1.5, 1.5)
    big = PendulumSwingUpBatch(n)
    smalls = [PendulumSwingUpBatch(1) for _ in range(n)]
    big.reset(rngs(n, 4))
    for i, s in enumerate(smalls):
        s.reset([np.random.default_rng([4, i])])
    worst = 0.0
    for k in range(1000):
        ob, rb, db, ib = big.step(cmds[k])
        for i, s in enumerate(smalls):
            o1, r1, d1, i1 = s.step(cmds[k, i:i + 1])
            worst = max(worst, np.max(np.abs(ob[i] - o1[0])), abs(rb[i] - r1[0]))
            assert db[i] == d1[0] and ib["over_rotated"][i] == i1["over_rotated"][0]
        if db.any():
            big.reset(rngs(n, 5 + k), rows=db)
            for i in np.flatnonzero(db):
                smalls[i].reset([np.random.default_rng([5 + k, i])])
    assert worst < 1e-12
    assert np.allclose(big.t_up, [s.t_up[0] for s in smalls], atol=1e-12)


def test_single_env_is_batch_of_one():
    """The env and a one-row batch are two implementations of the task: the same numbers, bit for
    bit, through swings, an over-rotation and its penalty, truncation and new trials."""
    env = PendulumSwingUp()
    obs, _ = env.reset(seed=3)
    b = PendulumSwingUpBatch(1)
    b.reset(None, state=env.state[None])
    ends = {"terminated": 0, "truncated": 0}
    for k in range(3000):
        # pump energy until the first over-rotation, then gentle swings that run to 20 s
        u = np.float32(np.sign(obs[1]) if not ends["terminated"] else 0.3 * np.sin(0.1 * k))
        obs, r, term, trunc, info = env.step(np.array([u], dtype=np.float32))
        ob, rb, db, ib = b.step(np.array([u]))
        assert np.array_equal(env.state, b.state[0]) and r == rb[0]
        space = env.observation_space
        assert np.array_equal(obs, np.clip(ob[0].astype(np.float32), space.low, space.high))
        assert (term or trunc) == db[0] and term == (db[0] and ib["over_rotated"][0])
        assert info == {"t_up": ib["t_up"][0], "over_rotated": ib["over_rotated"][0],
                        "in_penalty": ib["in_penalty"][0], "time": ib["time"][0]}
        if term or trunc:
            ends["terminated" if term else "truncated"] += 1
            obs, _ = env.reset()
            b.reset(None, state=env.state[None])
    assert ends["terminated"] >= 1 and ends["truncated"] >= 1, ends


# ------------------------------------------------------------------------------------------------
# Animation
# ------------------------------------------------------------------------------------------------


def test_animate_and_video_write_gifs(tmp_path):
    from PIL import Image

    th = np.pi + 0.5 * np.cos(np.linspace(0, 4, 25))
    p = animate_pendulum(th, 0.04, tmp_path / "a.gif", fps=25)
    with Image.open(p) as im:
        assert im.n_frames == 25
    q = video(tmp_path / "v.gif", seconds=0.4, seed=1, fps=25, policy=lambda obs: 1.0)
    with Image.open(q) as im:
        assert im.n_frames == 10


def test_simulate_is_thread_safe():
    """The integrator's buffers are per thread: concurrent calls give the single-thread numbers."""
    from concurrent.futures import ThreadPoolExecutor

    rng = np.random.default_rng(5)
    jobs = [(np.stack([rng.uniform(-3, 3, 50), rng.uniform(-8, 8, 50)], axis=1),
             rng.uniform(-5, 5, 50)) for _ in range(8)]

    def run(job):
        s, u = job
        for _ in range(50):
            s = simulate(s, u, DT)
        return s

    expect = [run(j) for j in jobs]
    with ThreadPoolExecutor(4) as ex:
        got = list(ex.map(run, jobs))
    assert all(np.array_equal(a, b) for a, b in zip(expect, got))
