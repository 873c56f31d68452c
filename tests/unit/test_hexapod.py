"""Tests of the hexapod task (Section 4.2): the URDF, the physics, the env contract, determinism.

Measured numbers quoted in comments come from benchmarks/bench_hexapod.py
(docs/benchmarks_hexapod.md).
"""

from __future__ import annotations

import hashlib
import math
import subprocess
import sys
import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from hkrl_edu import hexapod
from hkrl_edu.hexapod import (
    AXIS_LIMITS,
    AXIS_NAMES,
    KNEE_INERTIA_FRACTION,
    LEGS,
    HexapodEnv,
    p,
    save_gif,
    tripod_gait,
    urdf_path,
    video,
)

URDF = urdf_path()


# ------------------------------------------------------------------------------------ helpers
def _urdf_root():
    return ET.parse(URDF).getroot()


def _inertial(link):
    """(mass, 3x3 inertia tensor, com xyz) of a URDF <link>."""
    inertial = link.find("inertial")
    m = float(inertial.find("mass").get("value"))
    a = inertial.find("inertia")
    g = {k: float(a.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    inertia = np.array([
        [g["ixx"], g["ixy"], g["ixz"]],
        [g["ixy"], g["iyy"], g["iyz"]],
        [g["ixz"], g["iyz"], g["izz"]],
    ])
    origin = inertial.find("origin")
    xyz = np.zeros(3) if origin is None else np.array([float(v) for v in origin.get("xyz").split()])
    rpy = origin.get("rpy") if origin is not None else None
    assert rpy is None or all(float(v) == 0 for v in rpy.split()), "inertia frames are unrotated"
    return m, inertia, xyz


def _fixed_in_air(env, height=0.5):
    """Hold the thorax fixed in the air by a world constraint."""
    return p.createConstraint(env.robot_id, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                              [0, 0, height], physicsClientId=env.client_id)


def _run(env, seed, actions):
    """Observations (n+1, 24) of reset(seed) followed by ``actions``."""
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, *_ = env.step(a)
        out.append(obs)
    return np.array(out)


def _random_actions(seed, n):
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (n, 12))


@pytest.fixture
def env():
    e = HexapodEnv()
    yield e
    e.close()


# ------------------------------------------------------------------------------------ URDF
def test_urdf_is_packaged():
    assert URDF.name == "hexapod.urdf" and URDF.is_file()


def test_urdf_joint_structure_and_limits():
    cid = p.connect(p.DIRECT)
    try:
        robot = p.loadURDF(str(URDF), flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
        joints = {}
        for j in range(p.getNumJoints(robot, physicsClientId=cid)):
            info = p.getJointInfo(robot, j, physicsClientId=cid)
            joints[info[1].decode()] = info
    finally:
        p.disconnect(physicsClientId=cid)
    assert len(joints) == 20  # 2 fixed antennae + 6 legs x (swing, lift, knee)
    fixed = [n for n, i in joints.items() if i[2] == p.JOINT_FIXED]
    assert sorted(fixed) == ["antenna_left_fixed", "antenna_right_fixed"]
    revolute = [n for n, i in joints.items() if i[2] == p.JOINT_REVOLUTE]
    assert len(revolute) == 18
    for leg in LEGS:
        for name, limit in ((f"{leg}_lift", math.pi / 8), (f"{leg}_swing", math.pi / 4),
                            (f"{leg}_knee", math.pi / 4)):
            info = joints[name]
            assert info[2] == p.JOINT_REVOLUTE
            assert info[8] == pytest.approx(-limit) and info[9] == pytest.approx(limit)
        # swing axis vertical, lift and knee axes horizontal
        assert abs(joints[f"{leg}_swing"][13][2]) == pytest.approx(1.0)
        assert joints[f"{leg}_lift"][13][2] == pytest.approx(0.0)
        assert joints[f"{leg}_knee"][13][2] == pytest.approx(0.0)
        # links: thorax -> coxa -> femur -> tibia
        assert joints[f"{leg}_swing"][12].decode() == f"{leg}_coxa"
        assert joints[f"{leg}_lift"][12].decode() == f"{leg}_femur"
        assert joints[f"{leg}_knee"][12].decode() == f"{leg}_tibia"


def test_env_axis_order_and_limits(env):
    assert env.axis_names == AXIS_NAMES
    assert env.axis_names[:4] == ("L1_lift", "L1_swing", "L2_lift", "L2_swing")
    assert [n[:2] for n in env.axis_names[::2]] == ["L1", "L2", "L3", "R1", "R2", "R3"]
    assert env.axis_limits.shape == (12,)
    np.testing.assert_allclose(env.axis_limits[0::2], math.pi / 8)
    np.testing.assert_allclose(env.axis_limits[1::2], math.pi / 4)
    np.testing.assert_array_equal(env.axis_limits, AXIS_LIMITS)
    # the env's joint indices follow the names exactly
    for i, j in enumerate(env._hip_idx):
        name = p.getJointInfo(env.robot_id, j, physicsClientId=env.client_id)[1].decode()
        assert name == env.axis_names[i]
    assert env.observation_space.shape == (24,) and env.action_space.shape == (12,)
    assert env.observation_space.dtype == np.float32


def test_joint_signs_by_forward_kinematics():
    """On every leg: swing + moves the foot forward, lift + moves it up, knee + moves it outward."""
    cid = p.connect(p.DIRECT)
    try:
        robot = p.loadURDF(str(URDF), [0, 0, 1], useFixedBase=True, physicsClientId=cid)
        idx = {p.getJointInfo(robot, j, physicsClientId=cid)[1].decode(): j
               for j in range(p.getNumJoints(robot, physicsClientId=cid))}

        def foot(leg):
            ls = p.getLinkState(robot, idx[f"{leg}_knee"], computeForwardKinematics=True,
                                physicsClientId=cid)
            rot = np.array(p.getMatrixFromQuaternion(ls[5])).reshape(3, 3)
            return np.array(ls[4]) + rot @ [0, 0, -0.09]

        for leg in LEGS:
            rest = foot(leg)
            side = 1.0 if leg[0] == "L" else -1.0
            for joint, q, axis, sign in (("swing", 0.5, 0, 1.0), ("lift", 0.3, 2, 1.0),
                                         ("knee", 0.3, 1, side)):
                p.resetJointState(robot, idx[f"{leg}_{joint}"], q, physicsClientId=cid)
                moved = foot(leg)
                p.resetJointState(robot, idx[f"{leg}_{joint}"], 0.0, physicsClientId=cid)
                assert sign * (moved[axis] - rest[axis]) > 0.01, (leg, joint)
    finally:
        p.disconnect(physicsClientId=cid)


def test_every_inertia_is_physically_valid():
    links = list(_urdf_root().iter("link"))
    assert len(links) == 21  # thorax + 2 antennae + 6 x (coxa, femur, tibia)
    total = 0.0
    for link in links:
        m, inertia, _ = _inertial(link)
        total += m
        assert m > 0, link.get("name")
        np.testing.assert_allclose(inertia, inertia.T)
        principal = np.linalg.eigvalsh(inertia)
        assert np.all(principal > 0), link.get("name")  # positive definite
        a, b, c = principal
        assert a + b >= c and a + c >= b and b + c >= a, link.get("name")  # triangle inequality
    assert total == pytest.approx(1.01, abs=1e-9)


def test_inertias_are_taken_from_the_file(env):
    """URDF_USE_INERTIA_FROM_FILE: PyBullet uses the URDF's tensors, not collision-shape guesses."""
    root = _urdf_root()
    cid, robot = env.client_id, env.robot_id
    by_name = {p.getJointInfo(robot, j, physicsClientId=cid)[12].decode(): j
               for j in range(p.getNumJoints(robot, physicsClientId=cid))}
    by_name["thorax"] = -1
    for link in root.iter("link"):
        m, inertia, _ = _inertial(link)
        info = p.getDynamicsInfo(robot, by_name[link.get("name")], physicsClientId=cid)
        assert info[0] == pytest.approx(m)
        np.testing.assert_allclose(info[2], np.diag(inertia), rtol=1e-6)


def test_foot_friction(env):
    for j in env._knee_idx:  # link index == joint index; the tibia carries the foot
        assert p.getDynamicsInfo(env.robot_id, j, physicsClientId=env.client_id)[1] == 1.0


# ------------------------------------------------------------------------------------ physics
def _tibia_inertia_about_knee_from_urdf():
    """I_eff = Iyy + m (x_c^2 + z_c^2): tibia + foot about the knee axis (the tibia frame's y)."""
    tibia = next(lk for lk in _urdf_root().iter("link") if lk.get("name") == "L1_tibia")
    m, inertia, com = _inertial(tibia)
    return inertia[1, 1] + m * (com[0] ** 2 + com[2] ** 2)


@pytest.mark.parametrize("hz", [100, 200])
def test_knee_spring_oscillation_and_return(hz):
    """Deflect a knee of a robot fixed in the air and release it.

    Lightly damped (c = 0.002, zeta ~ 0.08) the oscillation period is 2 pi sqrt(I_eff / k) within
    10 % (measured 3 % shorter at 200 Hz, 7 % at 100 Hz: gravity adds m g d = 0.022 N m/rad, the
    femur yields a little, and the explicit step, 8 per period at 100 Hz, shortens it).  The knee
    returns to its rest angle.
    """
    i_eff = _tibia_inertia_about_knee_from_urdf()
    assert i_eff == pytest.approx(1.629e-4, rel=1e-3)
    k = 1.0
    env = HexapodEnv(physics_hz=hz, control_hz=hz, knee_k=k, knee_c=0.002,
                     reset_angle_scale=0.0, reset_velocity=0.0, reset_height=0.5)
    try:
        env.reset(seed=0)
        _fixed_in_air(env)
        knee = env._knee_idx[1]  # L2
        p.resetJointState(env.robot_id, knee, 0.3, 0.0, physicsClientId=env.client_id)
        env._read_joints()  # the env reads joint states once per physics step
        q = []
        for _ in range(2 * hz):  # 2 s, one physics step per env step
            env.step(np.zeros(12))
            q.append(env.knee_angles[1])
        q = np.array(q)
        t = np.arange(1, len(q) + 1) * env.physics_dt
        cross = np.nonzero(np.diff(np.sign(q)))[0]
        t_cross = t[cross] - q[cross] * env.physics_dt / (q[cross + 1] - q[cross])
        assert len(t_cross) >= 6
        period = 2.0 * np.mean(np.diff(t_cross[:6]))
        expected = 2.0 * math.pi * math.sqrt(i_eff / k)
        assert period == pytest.approx(expected, rel=0.10)
        assert abs(q[-1]) < 0.005  # back at rest (q0 = 0)
        assert np.all(np.abs(q[hz:]) < 0.01)
    finally:
        env.close()


@pytest.mark.parametrize("hz", [100, 200])
def test_knee_default_damping_returns_to_rest(hz):
    env = HexapodEnv(physics_hz=hz, reset_angle_scale=0.0, reset_velocity=0.0, reset_height=0.5)
    try:
        env.reset(seed=0)
        _fixed_in_air(env)
        for knee in env._knee_idx:
            p.resetJointState(env.robot_id, knee, -0.5, 0.0, physicsClientId=env.client_id)
        env._read_joints()  # the env reads joint states once per physics step
        for _ in range(25):  # 0.5 s
            env.step(np.zeros(12))
        assert np.all(np.abs(env.knee_angles) < 0.01)
    finally:
        env.close()


@pytest.mark.parametrize(("hz", "c_boom", "k_boom", "c_ok", "k_ok"),
                         [(100, 0.0228, 1.5, 0.021, 1.2), (200, 0.0505, 14.0, 0.048, 12.0)])
def test_knee_stability_bound_is_validated(hz, c_boom, k_boom, c_ok, k_ok):
    """The constructor refuses the knee settings that were measured to explode (stress trials,
    docs/benchmarks_hexapod.md): c = 0.0228 or k = 1.5 at 100 Hz, c = 0.0505 or k = 14 at
    200 Hz, the other at its default.  Stable settings near the bound are accepted."""
    env = HexapodEnv(physics_hz=hz)  # the defaults (k 1, c 0.02) lie inside the bound
    env.close()
    for kw in ({"knee_c": c_ok}, {"knee_k": k_ok}):
        HexapodEnv(physics_hz=hz, **kw).close()
    with pytest.raises(ValueError, match="knee_c"):
        HexapodEnv(physics_hz=hz, knee_c=c_boom)
    with pytest.raises(ValueError, match="knee_k"):
        HexapodEnv(physics_hz=hz, knee_k=k_boom)
    with pytest.raises(ValueError, match="knee_c"):
        HexapodEnv(physics_hz=hz, knee_c=0.1)
    with pytest.raises(ValueError, match="knee_k"):
        HexapodEnv(physics_hz=hz, knee_k=50.0)
    # the bound is the isolated tibia's with KNEE_INERTIA_FRACTION of its inertia
    env = HexapodEnv(physics_hz=hz)
    try:
        c_max = 2 * KNEE_INERTIA_FRACTION * env.knee_inertia / env.physics_dt
    finally:
        env.close()
    with pytest.raises(ValueError, match="knee_c"):
        HexapodEnv(physics_hz=hz, knee_k=0.0, knee_c=c_max)
    HexapodEnv(physics_hz=hz, knee_k=0.0, knee_c=0.99 * c_max).close()


@pytest.mark.parametrize("hz", [100, 200])
def test_knee_damper_is_stable_under_alternating_commands(hz):
    """The hardest shaking a 50 Hz controller can command (every axis +-1, flipping each control
    step) for 5 s: no explosion, and the knees stay slow (measured over 60 x 20 s at 100 Hz:
    <= 26 rad/s; the unstable mode, just beyond the bound, runs at 60-100 rad/s)."""
    env = HexapodEnv(physics_hz=hz)
    try:
        env.reset(seed=0)
        sign = np.sign(np.random.default_rng(0).uniform(-1.0, 1.0, 12))
        knee_speed = 0.0
        for n in range(250):
            _, _, _, _, info = env.step(sign * (-1.0) ** n)
            knee_speed = max(knee_speed, max(abs(s[1]) for s in env._knee_state))
            assert info["base_pos"][2] < 0.3
        assert knee_speed < 40.0
        assert np.all(np.abs(env.knee_angles) < math.pi / 4)
    finally:
        env.close()


def test_default_physics_step_is_the_converged_2_5_ms():
    """400 Hz physics (the step the convergence check chose), 8 substeps per 20 ms control step,
    50 solver iterations, and the servo gain 7.2 / physics_hz."""
    env = HexapodEnv()
    try:
        assert env.physics_hz == 400 and env.physics_dt == pytest.approx(0.0025)
        assert env.substeps == 8 and env.control_dt == pytest.approx(0.02)
        assert env.num_solver_iterations == 50
        assert env.position_gain == pytest.approx(0.018)
        from hkrl_edu.experiments import HexapodConfig

        assert HexapodConfig().physics_hz == env.physics_hz
    finally:
        env.close()


@pytest.mark.parametrize("hz", [100, 200, 400])
@pytest.mark.parametrize("axis", [0, 1], ids=["lift", "swing"])
def test_servo_step_response(axis, hz):
    """A full-range step on one hip axis of a robot fixed in the air.

    Documented servo (kp 7.2 / physics_hz, kd 1, 2 N m): time constant ~0.14 s (t63 0.16 s for
    the lift at 100 Hz); within 5 % of the step after 0.5 s; within 0.01 rad after 1 s (the lift
    servo sags under the leg's weight, 0.005 rad at 200 Hz and 0.009 at 100 Hz: the solver
    converges less per step; 30 iterations at 100 Hz would leave 0.035).
    """
    env = HexapodEnv(physics_hz=hz, reset_angle_scale=0.0, reset_velocity=0.0, reset_height=0.5)
    try:
        env.reset(seed=0)
        _fixed_in_air(env)
        a = np.zeros(12)
        a[axis] = 1.0
        target = env.axis_limits[axis]
        q = np.array([env.step(a)[0][axis] for _ in range(50)])  # 1 s
        t = np.arange(1, 51) * env.control_dt
        assert 0.08 <= t[np.argmax(q >= 0.632 * target)] <= 0.2
        assert q[24] >= 0.95 * target  # t = 0.5 s
        assert abs(q[-1] - target) < 0.01
        assert q.max() <= target + 0.01  # no overshoot
        # the other axes hold still
        assert np.all(np.abs(np.delete(env.step(a)[0][:12], axis)) < 0.01)
    finally:
        env.close()


@pytest.mark.parametrize("hz", [100, 200, 400])
def test_standing_with_zero_commands(hz):
    """Zero commands for 10 s: after 1 s of settling the thorax stays above 0.095 m (rest 0.105)."""
    env = HexapodEnv(physics_hz=hz)
    try:
        env.reset(seed=1)
        z, speed = [], []
        for _ in range(500):
            _, r, terminated, truncated, info = env.step(np.zeros(12))
            z.append(info["base_pos"][2])
            speed.append(r)
            assert not terminated and not truncated
        z = np.array(z)
        assert z[50:].min() > 0.095
        assert np.ptp(z[100:]) < 1e-3  # still
        assert max(speed[100:]) < 0.005  # not creeping
        up = np.array(p.getMatrixFromQuaternion(env.base_orientation)).reshape(3, 3)[2, 2]
        assert up > 0.99
    finally:
        env.close()


def test_standing_for_a_minute_at_100_hz():
    """Zero commands for 60 s at 100 Hz (the coarsest step in use): the thorax rides within 1 mm of its 200 Hz
    height (0.1048 m; measured 0.1046-0.1047) and creeps less than 20 mm from 2 s to 60 s
    (measured 5.9-9.5 mm over seeds 0-2; 200 Hz 0.3-6.2 mm), far below the random-command speed
    of ~0.04 m/s."""
    env = HexapodEnv(physics_hz=100, trial_duration=60.0)
    try:
        env.reset(seed=2)
        pos = np.array([env.step(np.zeros(12))[4]["base_pos"] for _ in range(env.trial_steps)])
    finally:
        env.close()
    assert abs(pos[100:, 2].mean() - 0.1048) < 1e-3
    assert np.ptp(pos[100:, 2]) < 1e-3
    assert np.hypot(*(pos[-1, :2] - pos[100, :2])) < 0.020


def test_tripod_gait_walks(env):
    """The scripted tripod gait (1 Hz, A = 1) walks >= 0.05 m/s over 10 s (measured ~0.2 m/s)."""
    env.reset(seed=2)
    rewards = [env.step(tripod_gait(n * env.control_dt))[1] for n in range(500)]
    assert np.mean(rewards) >= 0.05
    assert np.mean(rewards[100:]) >= 0.1


def test_tripod_gait_function():
    t = np.linspace(0.0, 2.0, 101)
    a = tripod_gait(t, frequency=1.0, amplitude=0.5)
    assert a.shape == (101, 12)
    assert np.abs(a).max() <= 0.5 + 1e-12
    assert tripod_gait(0.3).shape == (12,)
    lift, swing = a[:, 0::2], a[:, 1::2]
    # groups A = L1, R2, L3 (indices 0, 4, 2) and B = R1, L2, R3 (3, 1, 5) in antiphase
    for i, j in ((0, 4), (0, 2), (3, 1), (3, 5)):
        np.testing.assert_allclose(swing[:, i], swing[:, j], atol=1e-12)
    np.testing.assert_allclose(swing[:, 0], -swing[:, 3], atol=1e-12)
    # lift leads swing by a quarter period: lift(t) = swing(t + T/4)
    np.testing.assert_allclose(lift[:, 0], 0.5 * np.sin(2 * np.pi * (t + 0.25)), atol=1e-12)
    np.testing.assert_allclose(tripod_gait(0.25)[1], 1.0)  # L1 swing at its forward peak
    with pytest.raises(ValueError, match="amplitude"):
        tripod_gait(0.0, amplitude=1.5)


# ------------------------------------------------------------------------------------ reward
def test_reward_is_windowed_displacement_and_trial_mean():
    env = HexapodEnv(trial_duration=2.0)
    try:
        _, info = env.reset(seed=3)
        p0 = info["base_pos"][:2]
        pos, rewards = [p0], []
        truncated = False
        for n in range(100):
            assert not truncated
            _, r, terminated, truncated, info = env.step(tripod_gait(n * env.control_dt))
            pos.append(info["base_pos"][:2])
            rewards.append(r)
            assert r == info["speed"] and not terminated
            # r_n = |p_n - p_{n-50}| / 1 s, and |p_n - p_0| / 1 s during the first second
            ref = pos[max(n + 1 - 50, 0)]
            assert r == pytest.approx(np.hypot(*(pos[-1] - ref)) / 1.0, abs=1e-12)
        assert truncated and info["t"] == pytest.approx(2.0)
        assert info["mean_speed"] == pytest.approx(np.mean(rewards), rel=1e-12)
        with pytest.raises(RuntimeError, match="reset"):
            env.step(np.zeros(12))
    finally:
        env.close()


def test_continue_mode_keeps_the_robot():
    env = HexapodEnv(trial_duration=0.5)
    try:
        env.reset(seed=4)
        for n in range(25):
            obs, *_, info = env.step(tripod_gait(n * env.control_dt))
        obs2, info2 = env.reset(options={"continue": True})
        np.testing.assert_array_equal(obs2, obs)
        np.testing.assert_array_equal(info2["base_pos"], info["base_pos"])
        assert info2["t"] == 0.0 and info2["speed"] == 0.0
        _, r, *_ = env.step(tripod_gait(0.5))
        assert r < 0.05  # a fresh 1 s window: one step of displacement / 1 s
    finally:
        env.close()
    env = HexapodEnv(trial_duration=0.5, no_restart=True)
    try:
        env.reset(seed=4)
        for n in range(25):
            obs, *_ = env.step(np.zeros(12))
        obs2, _ = env.reset(seed=99)
        np.testing.assert_array_equal(obs2, obs)
    finally:
        env.close()


# ------------------------------------------------------------------------------------ determinism
def test_same_seed_same_actions_bitwise_identical():
    actions = _random_actions(0, 200)
    a, b = HexapodEnv(), HexapodEnv()
    try:
        ref = _run(a, 5, actions)
        np.testing.assert_array_equal(_run(b, 5, actions), ref)
        np.testing.assert_array_equal(_run(a, 5, actions), ref)  # same env again
        assert not np.array_equal(_run(b, 6, actions), ref)  # the seed matters
        assert ref.dtype == np.float32
    finally:
        a.close()
        b.close()


@pytest.mark.parametrize("hz", [100, 200])
def test_reset_is_independent_of_history(hz):
    """reset(seed=s) + the same actions is bitwise identical after other trials (also a flip)."""
    actions = _random_actions(1, 200)
    fresh = HexapodEnv(physics_hz=hz)
    used = HexapodEnv(physics_hz=hz)
    try:
        ref = _run(fresh, 7, actions)
        _run(used, 1, _random_actions(2, 500))
        _run(used, 2, [tripod_gait(n * 0.02) for n in range(300)])
        used.reset(seed=3)  # flip the robot onto its back and let it struggle
        p.resetBasePositionAndOrientation(used.robot_id, [0.2, 0.1, 0.06],
                                          p.getQuaternionFromEuler([3.0, 0.2, 0.0]),
                                          physicsClientId=used.client_id)
        for a in _random_actions(3, 100):
            used.step(a)
        np.testing.assert_array_equal(_run(used, 7, actions), ref)
    finally:
        fresh.close()
        used.close()


def test_two_envs_do_not_interfere():
    actions = _random_actions(4, 150)
    solo = HexapodEnv()
    try:
        ref_a, ref_b = _run(solo, 10, actions), _run(solo, 11, actions[::-1])
    finally:
        solo.close()
    a, b = HexapodEnv(), HexapodEnv()
    try:
        out_a, out_b = [a.reset(seed=10)[0]], [b.reset(seed=11)[0]]
        for x, y in zip(actions, actions[::-1]):
            out_a.append(a.step(x)[0])
            out_b.append(b.step(y)[0])
        np.testing.assert_array_equal(np.array(out_a), ref_a)
        np.testing.assert_array_equal(np.array(out_b), ref_b)
        assert a.client_id != b.client_id
    finally:
        a.close()
        b.close()


_DIGEST_SCRIPT = """
import hashlib, numpy as np
from hkrl_edu.hexapod import HexapodEnv
env = HexapodEnv()
obs, _ = env.reset(seed=5)
h = hashlib.sha256(obs.tobytes())
for a in np.random.default_rng(0).uniform(-1, 1, (200, 12)):
    obs, *_ = env.step(a)
    h.update(obs.tobytes())
print(h.hexdigest())
"""


def test_bitwise_identical_across_processes():
    env = HexapodEnv()
    try:
        obs = _run(env, 5, _random_actions(0, 200))
    finally:
        env.close()
    h = hashlib.sha256()
    for o in obs:
        h.update(o.tobytes())
    out = subprocess.run([sys.executable, "-c", _DIGEST_SCRIPT], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.strip() == h.hexdigest()


def test_render_mode_does_not_change_physics():
    actions = _random_actions(5, 100)
    a, b = HexapodEnv(), HexapodEnv(render_mode="rgb_array", render_width=64, render_height=48)
    try:
        np.testing.assert_array_equal(_run(a, 8, actions), _run(b, 8, actions))
    finally:
        a.close()
        b.close()


# ------------------------------------------------------------------------------------ API
@pytest.mark.parametrize("hz", [100, 200])
def test_check_env(hz):
    from gymnasium.utils.env_checker import check_env

    for mode in (None, "rgb_array"):
        env = HexapodEnv(physics_hz=hz, render_mode=mode, render_width=64, render_height=48)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # any checker warning fails the test, except
                warnings.filterwarnings("ignore", message=".*spec.*")  # "no spec: use make()"
                check_env(env, skip_render_check=mode is None)
        finally:
            env.close()


def test_bad_actions_raise(env):
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(12))
    env.reset(seed=0)
    for bad in (np.zeros(11), np.zeros((1, 12)), np.zeros(24), 0.0):
        with pytest.raises(ValueError, match="shape"):
            env.step(bad)
    for value in (np.nan, np.inf):
        a = np.zeros(12)
        a[3] = value
        with pytest.raises(ValueError, match="finite"):
            env.step(a)
    env.step(np.full(12, 5.0))  # out of range: clipped, not an error


def test_bad_parameters_raise():
    with pytest.raises(ValueError, match="physics_hz"):
        HexapodEnv(physics_hz=240, control_hz=50)
    with pytest.raises(ValueError, match="trial_duration"):
        HexapodEnv(trial_duration=0.011)
    with pytest.raises(ValueError, match="servo_force"):
        HexapodEnv(servo_force=-1.0)
    with pytest.raises(ValueError, match="render_mode"):
        HexapodEnv(render_mode="human")


def test_close_twice_and_use_after_close():
    env = HexapodEnv()
    env.reset(seed=0)
    env.close()
    env.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.reset(seed=0)
    with pytest.raises(RuntimeError, match="closed"):
        env.step(np.zeros(12))


def test_obs_layout(env):
    """obs[:12] are the hip angles relative to rest, obs[12:] the angular velocities."""
    obs, _ = env.reset(seed=9)
    states = p.getJointStates(env.robot_id, env._hip_idx, physicsClientId=env.client_id)
    np.testing.assert_array_equal(obs[:12], np.float32([s[0] for s in states]))
    np.testing.assert_array_equal(obs[12:], np.float32([s[1] for s in states]))
    # random start angles within the joint ranges, drawn from np_random
    assert np.all(np.abs(obs[:12]) <= env.axis_limits)
    assert np.abs(obs[12:]).max() <= 1.0
    assert obs.shape == (24,) and obs.dtype == np.float32


def test_render_and_gif(tmp_path):
    env = HexapodEnv(render_mode="rgb_array", render_width=64, render_height=48)
    try:
        env.reset(seed=0)
        frames = [env.render()]
        env.step(np.zeros(12))
        frames.append(env.render())
    finally:
        env.close()
    assert frames[0].shape == (48, 64, 3) and frames[0].dtype == np.uint8
    assert frames[0].std() > 0  # not a blank image
    path = save_gif(frames, tmp_path / "a.gif", fps=10)
    assert path.read_bytes()[:6] == b"GIF89a"
    out = video(tmp_path / "b.gif", seconds=0.2, seed=1, render_width=64, render_height=48)
    assert out.stat().st_size > 0
    with pytest.raises(ValueError, match="frames"):
        save_gif([], tmp_path / "c.gif")


def test_no_render_mode_renders_nothing(env):
    env.reset(seed=0)
    assert env.render() is None


def test_import_banner_is_silenced():
    out = subprocess.run([sys.executable, "-c", "import hkrl_edu.hexapod"], capture_output=True,
                         text=True, check=True, timeout=60)
    assert "pybullet build time" not in out.stdout + out.stderr


# ------------------------------------------------------------------------------------ slow
@pytest.mark.slow
def test_random_actions_are_a_slow_baseline():
    """Random commands creep (~0.04 m/s per 1 s window) far below the gait (~0.2 m/s)."""
    env = HexapodEnv()
    try:
        speeds = []
        for seed in range(5):
            env.reset(seed=seed)
            rng = np.random.default_rng(seed)
            for _ in range(env.trial_steps):
                *_, truncated, info = env.step(rng.uniform(-1, 1, 12))
            assert truncated
            speeds.append(info["mean_speed"])
        assert 0.005 < np.mean(speeds) < 0.1
    finally:
        env.close()


@pytest.mark.slow
def test_physics_rate_barely_matters():
    """100 Hz (kp 0.072), 200 Hz (kp 0.036) and 240 Hz (48 Hz control, kp 0.030) give gait
    speeds within 5 % of each other (measured 20 s trials: 0.212, 0.206, 0.204 m/s)."""
    speeds = []
    for hz, ctrl in ((100, 50), (200, 50), (240, 48)):
        env = HexapodEnv(physics_hz=hz, control_hz=ctrl, trial_duration=10.0)
        try:
            env.reset(seed=0)
            for n in range(env.trial_steps):
                *_, info = env.step(tripod_gait(n * env.control_dt))
            speeds.append(info["mean_speed"])
        finally:
            env.close()
    assert max(speeds) == pytest.approx(min(speeds), rel=0.05)


def test_module_has_no_global_client():
    assert not hasattr(hexapod, "CLIENT")
    env = HexapodEnv()
    cid = env.client_id
    env.close()
    assert not p.isConnected(physicsClientId=cid)
