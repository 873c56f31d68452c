"""hkrl_edu.agents: Learner.step is the paper's step, the registered equations in the paper's
order, checked to the last bit against the same step written out here from the equations."""

from __future__ import annotations

import numpy as np
import pytest

from hkrl_edu._streams import RowStreams
from hkrl_edu.actor_critic import (
    actor_update,
    command,
    critic_update,
    probe_strength,
    td_error_euler,
)
from hkrl_edu.experiments import PendulumConfig
from hkrl_edu.hk_controller import HomeokineticController
from hkrl_edu.ngnet import features, ngnet
from hkrl_edu.noise import coloured_noise_step


def _by_hand(controller, cfg, seeds, xs, rs):
    """The commands of a pendulum learner (TD(0)) written out from the equations: observe (2);
    TD error (11); critic (12) and actor (3) on the previous basis and probe; the probe; Eq. (1)
    with sigma from the value before the update and A after it."""
    p, grid = cfg.ac, PendulumConfig().learner(controller, 1).ac.grid
    B, K = len(seeds), grid.size
    w_A, w_V = np.zeros((B, K)), np.zeros((B, K))
    streams = RowStreams(seeds, 1 if controller == "rl" else 0, 1000)
    hk = HomeokineticController(2, 1, (B,), cfg.hk)
    sensors = PendulumConfig().learner(controller, 1).sensors
    n = streams.draw()[:, 0] if controller == "rl" else None  # the trial's stationary noise draw
    b_prev = n_prev = V_prev = u = None
    us = []
    for t, (x, r) in enumerate(zip(xs, rs)):
        b = features(x, grid)                                             # Eq. (2)
        V = ngnet(w_V, b)
        if t > 0:
            delta = td_error_euler(r, V, V_prev, p.dt, p.tau)             # Eq. (11)
            w_V = w_V + critic_update(delta, b_prev, p.eta_C, p.dt)       # Eq. (12)
            w_A = w_A + actor_update(delta, n_prev, b_prev, p.eta_A, p.dt)  # Eq. (3)
        if controller == "rl":
            n = coloured_noise_step(n, streams.draw()[:, 0], p.dt, cfg.tau_n)  # Eq. (noise)
        else:
            n = hk.step(sensors.hk_input(x), u_prev=None if u is None else u[:, None],
                        learn=t > 0)[:, 0]                                # Eq. (6), dC, dC0, dD
        u = command(ngnet(w_A, b), n, probe_strength(V, p.sigma0, p.V0, p.V1))  # Eq. (1) / (5)
        us.append(u)
        b_prev, n_prev, V_prev = b, n, V
    return np.array(us)


@pytest.mark.parametrize("controller", ["rl", "hk"])
def test_learner_step_is_the_papers_step_to_the_last_bit(controller):
    cfg = PendulumConfig()
    rng = np.random.default_rng(8)
    xs = np.stack([rng.uniform(-np.pi, np.pi, (12, 3)), rng.uniform(-6, 6, (12, 3))], axis=-1)
    rs = np.cos(xs[..., 0])
    seeds = [11, 12, 13]
    learner = cfg.learner(controller, 3, seeds=seeds)
    learner.start_trial()
    us = [learner.step(xs[0], np.zeros(3), learn=False, learn_probe=False)]
    us += [learner.step(x, r) for x, r in zip(xs[1:], rs[1:])]
    np.testing.assert_array_equal(np.array(us), _by_hand(controller, cfg, seeds, xs, rs))


def test_a_new_trial_in_one_row_leaves_the_others_alone():
    """new_trial in row 0: row 1's command is the one it makes without any trial boundary."""
    cfg = PendulumConfig()
    rng = np.random.default_rng(9)
    xs = np.stack([rng.uniform(-np.pi, np.pi, (6, 2)), rng.uniform(-6, 6, (6, 2))], axis=-1)
    a, b = cfg.learner("hk", 2, seeds=[1, 2]), cfg.learner("hk", 2, seeds=[1, 2])
    for ln in (a, b):
        ln.start_trial()
        ln.step(xs[0], np.zeros(2), learn=False, learn_probe=False)
    for x in xs[1:5]:
        ua, ub = a.step(x, np.cos(x[:, 0])), b.step(x, np.cos(x[:, 0]))
    ua = a.step(xs[5], np.ones(2), new_trial=np.array([True, False]), obs_new=xs[0])
    ub = b.step(xs[5], np.ones(2))
    assert ua[1] == ub[1] and ua[0] != ub[0]
