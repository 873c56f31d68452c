"""The learners' contracts with their callers, beyond the equations: a result does not depend on
how an input is passed, and a divergence warning points at the caller's line. Each test kills a
mutant that the sampled mutation run (tests/repo/mutation_sample.py) found surviving."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from hkrl_edu.hk_controller import HomeokineticController
from hkrl_edu.hk_params import DivergenceError, DivergenceWarning, HomeokineticParams
from hkrl_edu.homeokinesis import motor_command


def _two():
    # the model fed the probe (model_input "y"): steps need no executed command
    return [HomeokineticController(2, 2, (3,), HomeokineticParams(model_input="y"))
            for _ in range(2)]


def test_a_sensor_vector_given_as_a_list_is_the_same_vector_as_an_array():
    """hk.step on nested lists of floats (the validating path) equals hk.step on the float64
    array (the fast path), step after step: the same probe K = tanh(C x + C0) and the same
    parameters learned."""
    a, b = _two()
    rng = np.random.default_rng(3)
    for _ in range(4):
        x = rng.uniform(-0.5, 0.5, (3, 2))
        Ka, Kb = a.step(x.tolist()), b.step(x)
        np.testing.assert_array_equal(Ka, Kb)
        assert np.all(np.abs(Ka) < 1) and np.any(Ka != 0)
    for name in ("C", "C0", "D", "D0"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_the_begin_trial_vector_given_as_a_list_is_the_same_vector_as_an_array():
    a, b = _two()
    x = np.array([[0.1, -0.2], [0.3, 0.1], [-0.2, 0.2]])
    rows = np.array([True, False, True])
    np.testing.assert_array_equal(a.begin_trial(x.tolist(), rows), b.begin_trial(x, rows))


def test_an_exact_mode_divergence_warning_points_at_the_callers_line():
    """on_divergence="warn": the one DivergenceWarning is attributed to the line that called
    hk.step (this file), not to a line inside the package. The runaway case: n = m = 12, exact
    mode, eps_C = 0.05 on a linear system x' = 0.5 x + D u + noise, u = s(K)."""
    rng = np.random.default_rng(0)
    n = m = 12
    C = np.eye(n) + 0.3 * rng.standard_normal((m, n))
    c = HomeokineticController(n, m, (), HomeokineticParams(mode="exact", eps_C=0.05), C_init=C)
    D_true = rng.standard_normal((n, m)) / np.sqrt(m)
    x, u = np.zeros(n), None
    with warnings.catch_warnings(record=True) as caught, np.errstate(all="ignore"):
        warnings.simplefilter("always")
        for _ in range(40):
            try:
                K = c.step(x, u_prev=u)
            except DivergenceError:  # later, the saturated loop's R R^T turns singular
                break
            u = motor_command(0.0, K, 1.0)
            x = 0.5 * x + D_true @ u + 0.01 * rng.standard_normal(n)
    hits = [w for w in caught if issubclass(w.category, DivergenceWarning)]
    assert len(hits) == 1, [str(w.message) for w in caught]
    assert hits[0].filename == __file__, hits[0].filename
    assert "exceeds 1e+06" in str(hits[0].message)


@pytest.mark.parametrize("bad", [[[0.1, np.nan]] * 3, [[0.1, 0.2]] * 2])
def test_a_list_that_is_not_a_finite_vector_of_the_batch_is_refused(bad):
    c = HomeokineticController(2, 2, (3,), HomeokineticParams())
    with pytest.raises(ValueError, match="x"):
        c.step(bad)


@pytest.mark.parametrize("controller", ["rl", "hk"])
def test_a_learner_restored_from_a_state_goes_on_as_the_original_would(controller):
    """Learner.get_state -> set_state into a learner built with other seeds: the next commands are
    the original's, bit for bit (the random streams are part of the state: a restored rl learner
    draws the original's next noise)."""
    from hkrl_edu.experiments import PendulumConfig

    cfg = PendulumConfig() if controller == "rl" else PendulumConfig(
        hk=HomeokineticParams(model_input="y", sensor_noise=0.05))
    rng = np.random.default_rng(4)
    xs = np.stack([rng.uniform(-np.pi, np.pi, (10, 2)), rng.uniform(-6, 6, (10, 2))], axis=-1)
    a, b = cfg.learner(controller, 2, seeds=[1, 2]), cfg.learner(controller, 2, seeds=[7, 8])
    a.start_trial()
    a.step(xs[0], np.zeros(2), learn=False, learn_probe=False)
    for x in xs[1:5]:
        a.step(x, np.cos(x[:, 0]))
    b.set_state(a.get_state())
    for x in xs[5:]:
        np.testing.assert_array_equal(a.step(x, np.cos(x[:, 0])), b.step(x, np.cos(x[:, 0])))


def test_a_hexapod_learners_rows_do_not_depend_on_the_batch():
    """The hk learner on the hexapod's 12 axes (n = m = 12, the command fed back as u_prev):
    row 1 of a batch of 2 commands, step after step, what the same row alone commands."""
    from hkrl_edu.experiments import HexapodConfig

    cfg = HexapodConfig()
    rng = np.random.default_rng(5)
    obs = rng.uniform(-0.3, 0.3, (6, 2, 24))
    pair, alone = cfg.learner("hk", 2, seeds=[3, 4]), cfg.learner("hk", 1, seeds=[4])
    for ln in (pair, alone):
        ln.start_trial()
    u2 = pair.step(obs[0], np.zeros(2), learn=False, learn_probe=False)
    u1 = alone.step(obs[0, 1:], np.zeros(1), learn=False, learn_probe=False)
    for o in obs[1:]:
        np.testing.assert_array_equal(u2[1:], u1)
        assert u2.shape == (2, 12) and np.all(np.abs(u2) < 1)
        u2, u1 = pair.step(o, o[:, 0]), alone.step(o[1:], o[1:, 0])
    np.testing.assert_array_equal(u2[1:], u1)
    np.testing.assert_array_equal(pair.hk.C[1], alone.hk.C[0])


@pytest.mark.parametrize("controller", ["rl", "hk"])
def test_a_new_trial_in_one_row_starts_it_there_and_leaves_the_other_alone(controller):
    """new_trial in row 0 of 2: row 1 commands what it commands without a trial boundary; row 0
    starts its new trial (a fresh noise draw for rl, a cleared history for hk) and commands
    otherwise."""
    from hkrl_edu.experiments import PendulumConfig

    cfg = PendulumConfig()
    rng = np.random.default_rng(9)
    xs = np.stack([rng.uniform(-np.pi, np.pi, (6, 2)), rng.uniform(-6, 6, (6, 2))], axis=-1)
    a, b = cfg.learner(controller, 2, seeds=[1, 2]), cfg.learner(controller, 2, seeds=[1, 2])
    for ln in (a, b):
        ln.start_trial()
        ln.step(xs[0], np.zeros(2), learn=False, learn_probe=False)
    for x in xs[1:5]:
        a.step(x, np.cos(x[:, 0]))
        b.step(x, np.cos(x[:, 0]))
    ua = a.step(xs[5], np.ones(2), new_trial=np.array([True, False]), obs_new=xs[0])
    ub = b.step(xs[5], np.ones(2))
    assert ua[1] == ub[1] and ua[0] != ub[0]
    assert np.all(np.abs(ua) < 1)
