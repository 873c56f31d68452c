"""The hexapod's physics step: the knee damper does not chatter at the candidate steps (200 and
400 Hz, the convergence study of docs/benchmarks_hexapod.md), and does at 10 ms, where the
explicit damper's per-step velocity factor 1 - c dt / I is negative; standing and the servo hold at
400 Hz as at the other rates (tests/test_hexapod.py checks 100 and 200 Hz)."""

import numpy as np
import pytest

from hkrl_edu.hexapod import HexapodEnv, p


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


@pytest.mark.parametrize("axis", [0, 1], ids=["lift", "swing"])
def test_servo_step_response_at_400_hz(axis):
    """As tests/test_hexapod.py at 100 and 200 Hz: t63 0.14 s, within 5 % after 0.5 s, within
    0.01 rad after 1 s (the lift sags 0.0025 rad at 400 Hz), no overshoot, the others still."""
    env = HexapodEnv(physics_hz=400, reset_angle_scale=0.0, reset_velocity=0.0, reset_height=0.5)
    try:
        env.reset(seed=0)
        p.createConstraint(env.robot_id, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                           [0, 0, 0.5], physicsClientId=env.client_id)
        a = np.zeros(12)
        a[axis] = 1.0
        target = env.axis_limits[axis]
        q = np.array([env.step(a)[0][axis] for _ in range(50)])
        t = np.arange(1, 51) * env.control_dt
        assert 0.12 <= t[np.argmax(q >= 0.632 * target)] <= 0.16
        assert q[24] >= 0.95 * target
        assert abs(q[-1] - target) < 0.005
        assert q.max() <= target + 0.01
        assert np.all(np.abs(np.delete(env.step(a)[0][:12], axis)) < 0.01)
    finally:
        env.close()


def test_standing_at_400_hz():
    """Zero commands for 5 s: thorax above 0.095 m after 1 s, still within 0.5 mm after 2 s."""
    env = HexapodEnv(physics_hz=400)
    try:
        env.reset(seed=1)
        z = np.array([env.step(np.zeros(12))[4]["base_pos"][2] for _ in range(250)])
        assert z[50:].min() > 0.095 and np.ptp(z[100:]) < 5e-4
        up = np.array(p.getMatrixFromQuaternion(env.base_orientation)).reshape(3, 3)[2, 2]
        assert up > 0.99
    finally:
        env.close()
