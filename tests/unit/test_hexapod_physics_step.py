"""The hexapod's physics step: the knee damper does not chatter at the candidate steps (200 and
400 Hz, the convergence study of docs/benchmarks_hexapod.md), and does at 10 ms, where the
explicit damper's per-step velocity factor 1 - c dt / I is negative. (Standing and the servo at
100, 200 and 400 Hz are checked in test_hexapod.py.)"""

import numpy as np
import pytest

from hkrl_edu.hexapod import HexapodEnv


class _KneeRecording(HexapodEnv):
    """The env, recording the six knee velocities after every physics step (one
    ``_simulate(n)`` is ``n`` calls of ``_simulate(1)``: bitwise the same motion)."""

    def _simulate(self, nsteps: int) -> None:
        for _ in range(nsteps):
            super()._simulate(1)
            self.knee_v.append([s[1] for s in self._knee_state])


def _lag1(x: np.ndarray) -> float:
    return float(np.mean([np.corrcoef(x[:-1, j], x[1:, j])[0, 1] for j in range(x.shape[1])]))


def _knee_velocity(hz: int, seed: int = 0, duration: float = 5.0) -> np.ndarray:
    env = _KneeRecording(physics_hz=hz, trial_duration=duration)
    env.knee_v = []
    try:
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for _ in range(env.trial_steps):
            env.step(rng.uniform(-1.0, 1.0, 12))
        return np.array(env.knee_v)
    finally:
        env.close()


@pytest.fixture(scope="module")
def knee():
    return {hz: _knee_velocity(hz) for hz in (100, 200, 400)}


def test_knee_chatters_at_10_ms_only(knee):
    """Measured (5 s of random commands, seeds 0-1): lag-1 correlation of the knee velocity per
    physics step -0.34 to -0.38 at 100 Hz, +0.41/+0.42 at 200 Hz, +0.73/+0.74 at 400 Hz; on a
    10 ms grid +0.08 at 200 Hz and +0.13 to +0.15 at 400 Hz."""
    assert _lag1(knee[100]) < -0.2  # a sign flip at half the physics rate
    assert _lag1(knee[200]) > 0.3 and _lag1(knee[400]) > 0.6
    assert _lag1(knee[200][::2]) > 0.03 and _lag1(knee[400][::4]) > 0.08
    flips = {hz: float((np.sign(v[1:]) != np.sign(v[:-1])).mean()) for hz, v in knee.items()}
    assert flips[100] > 0.5 > 0.35 > flips[200] > flips[400]


def test_knee_speed_converges_with_the_step(knee):
    """The knee's RMS speed: 2.8 rad/s at 100 Hz, 1.7-1.8 at 200 Hz, 1.5 at 400 Hz (the study's
    criterion: within 25 % of 400 Hz)."""
    rms = {hz: float(np.sqrt((v ** 2).mean())) for hz, v in knee.items()}
    assert abs(rms[200] / rms[400] - 1) < 0.25
    assert rms[100] / rms[400] > 1.5
