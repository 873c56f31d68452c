"""analysis/gait_anatomy.py: the anatomy of a gait from its per-step records."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import analysis_module

from hkrl_edu.hexapod import AXIS_LIMITS, tripod_gait

ga = analysis_module("gait_anatomy")


def _metrics(theta, hz=50):
    omega = np.gradient(theta, 1.0 / hz, axis=0)
    U = theta / AXIS_LIMITS
    zeros = np.zeros_like(U)
    return ga.gait_metrics(U, zeros, np.zeros(len(U)), U, theta, omega, 0.0, hz)


def test_ideal_tripod_has_tripod_index_two_and_coherent_cycles():
    t = np.arange(1000) / 50.0
    theta = 0.5 * tripod_gait(t, frequency=1.5) * AXIS_LIMITS
    m = _metrics(theta)
    assert m["tripod"] == pytest.approx(2.0, abs=1e-9)
    assert m["coherence"] == pytest.approx(1.0, abs=1e-3)  # lift = swing's velocity, in phase
    assert m["f_swing"] == pytest.approx(1.5, abs=0.05)
    assert m["amp_swing"] == pytest.approx(0.5 / math.sqrt(2), rel=1e-2)  # std of 0.5 sin
    assert m["lift_up"] == pytest.approx(0.0, abs=1e-2)
    assert m["rms_du"] > 0


def test_independent_noise_has_no_pattern_and_posture_is_signed():
    rng = np.random.default_rng(0)
    theta = 0.2 * rng.standard_normal((20000, 12)) * AXIS_LIMITS
    theta[:, 0::2] += 0.5 * AXIS_LIMITS[0::2]  # every foot held half-way up
    m = _metrics(theta)
    assert abs(m["tripod"]) < 0.05
    assert m["coherence"] < 0.05
    assert m["lift_up"] == pytest.approx(0.5, abs=0.01)
