"""Speed and behaviour of the hexapod env (hkrl_edu.hexapod); writes docs/benchmarks_hexapod.md.

Measures, in one run on this machine:

1. env steps/s and real-time factor (RTF = simulated s / wall s) of ``HexapodEnv`` against a bare
   PyBullet loop of the same URDF and settings (the knee springs, ``stepSimulation`` and, where the
   scenario needs it, one ``setJointMotorControlArray`` for the hip targets per control step), for
   three workloads: standing (zero commands), the tripod gait and random commands.  The bare loop is
   checked to produce the bitwise-same thorax trajectory, so both do the same physics and the
   difference is the env's Python overhead (target <= 15 %).  The controller's cost is excluded
   (actions are precomputed).
2. the wall time of one paper-scale run (4000 trials x 20 s) implied by these figures, and of
   Fig. 4 (6 runs) with two processes on two cores (measured side by side);
3. physics rate: 100 Hz and 200 Hz / 50 Hz control against 240 Hz / 48 Hz (RTF and gait speed);
4. behaviour: standing height, tripod gait speeds, random-command speeds, servo step response;
5. with ``--step-study`` only: every check that depends on the physics step (standing for 60 s,
   servo step response, knee spring-damper stability, snapshot reset, check_env, speeds) and the
   CPU per trial, side by side for several physics rates and solver iteration counts.
   This replaces only its own section of the output file.

Usage::

    python benchmarks/bench_hexapod.py                 # full (a few minutes)
    python benchmarks/bench_hexapod.py --quick         # a smoke run (< 1 min)
    python benchmarks/bench_hexapod.py --out FILE.md
    python benchmarks/bench_hexapod.py --step-study    # the physics-step study (~20 min)
    python benchmarks/bench_hexapod.py --step-study --configs 200:50,100:50,100:30 --no-scan
"""

from __future__ import annotations

import argparse
import datetime as _dt
import inspect
import math
import multiprocessing as mp
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from hkrl_edu.hexapod import KNEE_INERTIA_FRACTION, HexapodEnv, p, tripod_gait

ROOT = Path(__file__).resolve().parent.parent


# ------------------------------------------------------------------------------------ env variants
class ImplicitKneeEnv(HexapodEnv):
    """The env with a linearly implicit (backward-Euler) knee spring-damper: a study candidate.

    The package's knee torque ``tau = -k (q - q0) - c qdot`` is explicit: it uses the state after
    the previous physics step, and on a tibia of inertia I one step multiplies the knee velocity by
    about ``1 - c dt / I``, negative (a sign flip every step: chatter) once ``c dt / I > 1``.  Here
    the torque is evaluated at the end of the step, with the tibia's own inertia ``I`` about the
    knee standing in for the robot's: ``tau = -k (q + dt v' - q0) - c v'`` with
    ``v' = v + dt tau / I`` solved for ``tau``,

        tau = (-k (q - q0) - (c + k dt) qdot) / (1 + (c dt + k dt^2) / I),

    which damps without a sign flip for any step (velocity factor ``1 / (1 + c dt / I)`` on the
    isolated tibia) and tends to the explicit torque as ``dt -> 0``.  It is not in the package:
    the study measures whether it converges like a finer step (docs/benchmarks_hexapod.md).
    """

    def _simulate(self, nsteps: int) -> None:
        cid, robot, knee_idx = self._cid, self._robot, self._knee_idx
        k, c, q0, dt, inertia = (self.knee_k, self.knee_c, self.knee_rest, self.physics_dt,
                                 self.knee_inertia)
        gain = 1.0 / (1.0 + (c * dt + k * dt * dt) / inertia)
        state = self._knee_state
        for _ in range(nsteps):
            tau = [gain * (k * (q0 - s[0]) - (c + k * dt) * s[1]) for s in state]
            p.setJointMotorControlArray(robot, knee_idx, p.TORQUE_CONTROL, forces=tau,
                                        physicsClientId=cid)
            p.stepSimulation(physicsClientId=cid)
            state = p.getJointStates(robot, knee_idx, physicsClientId=cid)
        self._knee_state = state


def _recording(base: type) -> type:
    class Recording(base):
        """``base``, recording the six knee velocities after every physics step (bitwise the same
        motion: one ``_simulate(n)`` is ``n`` calls of ``_simulate(1)``)."""

        knee_v: list

        def _simulate(self, nsteps: int) -> None:
            for _ in range(nsteps):
                super()._simulate(1)
                self.knee_v.append([s[1] for s in self._knee_state])

    Recording.__name__ = f"Recording{base.__name__}"
    return Recording


RecordingEnv = _recording(HexapodEnv)
RecordingImplicitKneeEnv = _recording(ImplicitKneeEnv)


def make_env(*, knee_implicit: bool = False, record: bool = False, **kw) -> HexapodEnv:
    """A study env: the package's HexapodEnv, or the implicit-knee candidate; optionally recording
    the knee velocities after each physics step (``env.knee_v``)."""
    cls = {(False, False): HexapodEnv, (True, False): ImplicitKneeEnv,
           (False, True): RecordingEnv, (True, True): RecordingImplicitKneeEnv}[
        (bool(knee_implicit), bool(record))]
    env = cls(**kw)
    if record:
        env.knee_v = []
    return env


# ------------------------------------------------------------------------------------ workloads
def _rate(physics_hz) -> dict:
    """Keyword arguments for HexapodEnv: the given physics rate, or the env's default."""
    return {} if physics_hz is None else {"physics_hz": physics_hz}


def _actions(kind: str, n: int, control_dt: float, seed: int = 0) -> np.ndarray:
    if kind == "standing":
        return np.zeros((n, 12))
    if kind == "gait":
        return tripod_gait(np.arange(n) * control_dt)
    if kind == "random":
        return np.random.default_rng(seed).uniform(-1.0, 1.0, (n, 12))
    raise ValueError(kind)


def time_env(kind: str, physics_hz=None, control_hz=50, seed=0) -> tuple[float, float, np.ndarray]:
    """Wall time and CPU time of one 20 s trial of HexapodEnv, and the final thorax position."""
    env = HexapodEnv(control_hz=control_hz, **_rate(physics_hz))
    try:
        actions = _actions(kind, env.trial_steps, env.control_dt, seed)
        env.reset(seed=seed)
        t0, c0 = time.perf_counter(), time.process_time()
        for a in actions:
            env.step(a)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        return wall, cpu, env.base_position
    finally:
        env.close()


def time_bare(kind: str, physics_hz=None, control_hz=50, seed=0) -> tuple[float, float, np.ndarray]:
    """The same trial as a bare loop: knee springs + stepSimulation (+ hip targets if needed).

    The world is built by HexapodEnv (identical URDF, ground, solver settings and start state);
    only the stepping loop differs.  Hip targets are sent once per control step except when
    standing, where the targets are constant and sent once.
    """
    env = HexapodEnv(control_hz=control_hz, **_rate(physics_hz))
    try:
        actions = _actions(kind, env.trial_steps, env.control_dt, seed)
        env.reset(seed=seed)
        cid, robot = env.client_id, env.robot_id
        hips, knees, sub = env._hip_idx, env._knee_idx, env.substeps
        k, c, q0 = env.knee_k, env.knee_c, env.knee_rest
        limits = env.axis_limits
        forces, kp, kd, zero = ([env.servo_force] * 12, [env.position_gain] * 12,
                                [env.velocity_gain] * 12, [0.0] * 12)
        targets = (np.clip(actions, -1, 1) * limits).tolist()
        torque, position = p.TORQUE_CONTROL, p.POSITION_CONTROL
        set_array, step, states = p.setJointMotorControlArray, p.stepSimulation, p.getJointStates
        send = kind != "standing"
        t0, c0 = time.perf_counter(), time.process_time()
        if not send:
            set_array(robot, hips, position, targetPositions=targets[0], targetVelocities=zero,
                      forces=forces, positionGains=kp, velocityGains=kd, physicsClientId=cid)
        s = states(robot, knees, physicsClientId=cid)
        for target in targets:
            if send:
                set_array(robot, hips, position, targetPositions=target, targetVelocities=zero,
                          forces=forces, positionGains=kp, velocityGains=kd, physicsClientId=cid)
            for _ in range(sub):
                tau = [k * (q0 - si[0]) - c * si[1] for si in s]
                set_array(robot, knees, torque, forces=tau, physicsClientId=cid)
                step(physicsClientId=cid)
                s = states(robot, knees, physicsClientId=cid)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        return wall, cpu, env.base_position
    finally:
        env.close()


def _best(fn, kind, repeats, **kw):
    """Minimum wall and CPU time over ``repeats`` trials (the least disturbed), final position."""
    walls, cpus, pos = [], [], None
    for _ in range(repeats):
        w, c, pos = fn(kind, **kw)
        walls.append(w)
        cpus.append(c)
    return min(walls), min(cpus), pos


def python_cost(kind: str, repeats: int) -> tuple[float, float, float]:
    """CPU microseconds per control step outside ``stepSimulation``: (env, bare loop, physics).

    ``stepSimulation`` is swapped for a no-op while the env and the bare loop run, which leaves
    exactly the Python and API-call cost of each loop; the physics cost is timed separately as
    ``substeps`` plain ``stepSimulation`` calls per control step.  Independent of machine load,
    unlike the end-to-end ratio.
    """
    real = p.stepSimulation
    p.stepSimulation = lambda physicsClientId=0: None
    try:
        env_us = min(time_env(kind)[1] for _ in range(repeats)) * 1e3  # 1000 steps: s -> us/step
        bare_us = min(time_bare(kind)[1] for _ in range(repeats)) * 1e3
    finally:
        p.stepSimulation = real
    env = HexapodEnv()
    try:
        env.reset(seed=0)
        phys = []
        for _ in range(repeats):
            c0 = time.process_time()
            for _ in range(1000 * env.substeps):
                real(physicsClientId=env.client_id)
            phys.append((time.process_time() - c0) * 1e3)
    finally:
        env.close()
    return env_us, bare_us, min(phys)


def _bench_worker(args):
    kind, trials = args
    t0 = time.perf_counter()
    for seed in range(trials):
        time_env(kind, seed=seed)
    return time.perf_counter() - t0


# ------------------------------------------------------------------------------------ behaviour
def mean_speed(actions_fn, seed=0, trial=20.0, **env_kw) -> dict:
    """Trial mean reward, net speed and path speed of one trial."""
    env = make_env(trial_duration=trial, **env_kw)
    try:
        _, info = env.reset(seed=seed)
        start = info["base_pos"][:2]
        prev, path, z, up = start, 0.0, [], []
        for n in range(env.trial_steps):
            *_, info = env.step(actions_fn(n * env.control_dt, n))
            pos = info["base_pos"]
            path += math.hypot(*(pos[:2] - prev))
            prev = pos[:2]
            if n >= env.control_hz:  # after 1 s of settling
                z.append(pos[2])
                up.append(np.array(p.getMatrixFromQuaternion(env.base_orientation))[8])
        net = math.hypot(*(prev - start)) / env.trial_duration
        return {"mean_speed": info["mean_speed"], "net": net, "path": path / env.trial_duration,
                "z_mean": float(np.mean(z)), "z_min": float(np.min(z)),
                "z_std": float(np.std(z)), "up_min": float(np.min(up))}
    finally:
        env.close()


def servo_step(axis: int) -> dict:
    """The servo table's row: :func:`servo_check` at the env's defaults, with the axis and target."""
    env = HexapodEnv()
    name, target = env.axis_names[axis], env.axis_limits[axis]
    env.close()
    return dict(servo_check(axis), axis=name, target=target)


# ------------------------------------------------------------------------------------ step study
# The physics step: every check that depends on it, side by side for several
# (physics_hz, numSolverIterations[, knee_c]) settings.  `python benchmarks/bench_hexapod.py
# --step-study` runs only this and splices its section into docs/benchmarks_hexapod.md.
STUDY_CONFIGS = "400:50,100:50,100:50:i,200:50,200:40,200:35,400:25,800:50"
STUDY_HEADING = "## Physics step convergence: every candidate against 400 Hz"
MAIN_HEADING = "## Hexapod environment (`hkrl_edu.hexapod`)"


def parse_configs(text: str) -> list[dict]:
    """``"200:50,100:30"`` -> [{physics_hz: 200, num_solver_iterations: 50}, ...]; an optional
    third field sets knee_c (``"100:50:0.01"``), or ``i`` the implicit knee (``"100:50:i"``)."""
    out = []
    for item in text.split(","):
        parts = item.strip().split(":")
        kw = {"physics_hz": int(parts[0]), "num_solver_iterations": int(parts[1])}
        if len(parts) > 2 and parts[2] == "i":
            kw["knee_implicit"] = True
        elif len(parts) > 2:
            kw["knee_c"] = float(parts[2])
        out.append(kw)
    return out


def config_name(kw: dict) -> str:
    name = f"{kw['physics_hz']} Hz / {kw['num_solver_iterations']} it"
    if "knee_c" in kw:
        name += f" / c {kw['knee_c']:g}"
    if kw.get("knee_implicit"):
        name += " / implicit knee"
    return name


def _up_z(env) -> float:
    return float(np.array(p.getMatrixFromQuaternion(env.base_orientation))[8])


def standing_check(seed: int, duration: float = 60.0, **env_kw) -> dict:
    """Zero commands for ``duration`` s after ``reset(seed)``; drift measured from t = 2 s.

    Returns the test's quantities (min height after 1 s, height range and the largest 1 s-window
    speed after 2 s, final up-vector z) and the 60 s ones: mean height after 2 s, height change
    and x-y displacement from 2 s to the end.
    """
    env = make_env(trial_duration=duration, **env_kw)
    try:
        env.reset(seed=seed)
        pos, speed, up = [], [], 1.0
        for _ in range(env.trial_steps):
            _, r, *_, info = env.step(np.zeros(12))
            pos.append(info["base_pos"])
            speed.append(r)
            up = min(up, _up_z(env))
        pos = np.array(pos)
        i1, i2 = env.control_hz, 2 * env.control_hz
        return {"z_min_1s": float(pos[i1:, 2].min()), "z_mean": float(pos[i2:, 2].mean()),
                "z_ptp": float(np.ptp(pos[i2:, 2])), "dz": float(pos[-1, 2] - pos[i2, 2]),
                "dxy": float(math.hypot(*(pos[-1, :2] - pos[i2, :2]))),
                "v_max": float(max(speed[i2:])), "up_min": up,
                "creep": float(math.hypot(*(pos[-1, :2] - pos[i2, :2])) / (duration - 2.0))}
    finally:
        env.close()


def servo_check(axis: int, **env_kw) -> dict:
    """Full-range step on one hip axis, thorax fixed in the air (as tests/test_hexapod.py)."""
    env = make_env(reset_angle_scale=0.0, reset_velocity=0.0, reset_height=0.5, **env_kw)
    try:
        env.reset(seed=0)
        p.createConstraint(env.robot_id, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                           [0, 0, 0.5], physicsClientId=env.client_id)
        a = np.zeros(12)
        a[axis] = 1.0
        target = env.axis_limits[axis]
        obs = np.array([env.step(a)[0] for _ in range(50)])  # 1 s
        q = obs[:, axis]
        t = np.arange(1, 51) * env.control_dt
        return {"t63": float(t[np.argmax(q >= 0.632 * target)]),
                "t95": float(t[np.argmax(q >= 0.95 * target)]) if q.max() >= 0.95 * target
                else float("inf"),
                "q_05": float(q[24] / target), "err_1s": float(abs(q[-1] - target)),
                "overshoot": float(q.max() - target),
                "others": float(np.abs(np.delete(obs[-1, :12], axis)).max())}
    finally:
        env.close()


def knee_ring(**env_kw) -> dict:
    """Deflect the L2 knee of a robot fixed in the air by 0.3 rad and release it (c = 0.002).

    Period against 2 pi sqrt(I / k) and the residual after 1-2 s, one physics step per env step
    (as test_knee_spring_oscillation_and_return).  Also the default damper: all six knees released
    from -0.5 rad, the largest |q| after 0.5 s.
    """
    hz = env_kw.get("physics_hz", 100)
    it = env_kw.get("num_solver_iterations", 50)
    env = make_env(knee_implicit=env_kw.get("knee_implicit", False), physics_hz=hz,
                   control_hz=hz, num_solver_iterations=it, knee_k=1.0,
                     knee_c=0.002, reset_angle_scale=0.0, reset_velocity=0.0, reset_height=0.5)
    try:
        env.reset(seed=0)
        p.createConstraint(env.robot_id, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                           [0, 0, 0.5], physicsClientId=env.client_id)
        p.resetJointState(env.robot_id, env._knee_idx[1], 0.3, 0.0, physicsClientId=env.client_id)
        env._read_joints()
        q = []
        for _ in range(2 * hz):
            env.step(np.zeros(12))
            q.append(env.knee_angles[1])
        q = np.array(q)
        t = np.arange(1, len(q) + 1) * env.physics_dt
        cross = np.nonzero(np.diff(np.sign(q)))[0]
        t_cross = t[cross] - q[cross] * env.physics_dt / (q[cross + 1] - q[cross])
        period = 2.0 * float(np.mean(np.diff(t_cross[:6])))
        ring = {"period_ratio": period / (2 * math.pi * math.sqrt(env.knee_inertia / 1.0)),
                "residual": float(np.abs(q[hz:]).max())}
    finally:
        env.close()
    env = make_env(reset_angle_scale=0.0, reset_velocity=0.0, reset_height=0.5, **env_kw)
    try:
        env.reset(seed=0)
        p.createConstraint(env.robot_id, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                           [0, 0, 0.5], physicsClientId=env.client_id)
        for j in env._knee_idx:
            p.resetJointState(env.robot_id, j, -0.5, 0.0, physicsClientId=env.client_id)
        env._read_joints()
        for _ in range(25):
            env.step(np.zeros(12))
        ring["damped_05s"] = float(np.abs(env.knee_angles).max())
    finally:
        env.close()
    return ring


#: Stress workloads for the knee spring-damper (kind, seed): random commands, random +-1
#: (bang-bang), +-1 alternating every control step (the hardest shaking a 50 Hz learner can
#: command), the tripod gait at 1 and 2 Hz, standing.
KNEE_STRESS = ([("random", s) for s in range(8)] + [("bang", s) for s in range(4)]
               + [("alternate", s) for s in range(2)] + [("gait1", 0), ("gait2", 0),
                                                           ("standing", 0)])


def _stress_actions(kind: str, seed: int, n: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if kind == "random":
        return rng.uniform(-1.0, 1.0, (n, 12))
    if kind == "bang":
        return np.sign(rng.uniform(-1.0, 1.0, (n, 12)))
    if kind == "alternate":
        s = np.sign(rng.uniform(-1.0, 1.0, 12))
        return s * (-1.0) ** np.arange(n)[:, None]
    if kind == "gait1":
        return tripod_gait(np.arange(n) * 0.02)
    if kind == "gait2":
        return tripod_gait(np.arange(n) * 0.02, frequency=2.0)
    return np.zeros((n, 12))


def knee_stress(workloads=KNEE_STRESS, unchecked=False, **env_kw) -> dict:
    """20 s trials of ``workloads``: how many explode (thorax above 0.5 m or a non-finite
    observation), the largest knee speed (rad/s) and knee deflection (rad) in the others.

    ``unchecked=True`` sets knee_k / knee_c after construction, bypassing the constructor's
    stability validation (to find where the damper really explodes).
    """
    kk, kc = env_kw.pop("knee_k", None), env_kw.pop("knee_c", None)
    exploded, qd_max, q_max = 0, 0.0, 0.0
    for kind, seed in workloads:
        if unchecked:
            env = make_env(**env_kw)
            if kk is not None:
                env.knee_k = kk
            if kc is not None:
                env.knee_c = kc
        else:
            kw = dict(env_kw)
            if kk is not None:
                kw["knee_k"] = kk
            if kc is not None:
                kw["knee_c"] = kc
            env = make_env(**kw)
        try:
            env.reset(seed=seed)
            bad, qd, q = False, 0.0, 0.0
            for a in _stress_actions(kind, seed, env.trial_steps):
                obs, _, _, _, info = env.step(a)
                if info["base_pos"][2] > 0.5 or not np.isfinite(obs).all():
                    bad = True
                    break
                qd = max(qd, max(abs(s[1]) for s in env._knee_state))
                q = max(q, float(np.abs(env.knee_angles - env.knee_rest).max()))
        finally:
            env.close()
        if bad:
            exploded += 1
        else:
            qd_max, q_max = max(qd_max, qd), max(q_max, q)
    return {"exploded": exploded, "n": len(workloads), "qd_max": qd_max, "q_max": q_max}


def knee_threshold(param: str, values, **env_kw) -> list[tuple[float, dict]]:
    """Scan ``param`` ("knee_c" or "knee_k") over ``values`` (rising) with the stress workloads
    minus the gaits and standing (which never explode first); stop at the first explosion."""
    loads = [w for w in KNEE_STRESS if w[0] in ("random", "bang", "alternate")]
    out = []
    for v in values:
        r = knee_stress(loads, unchecked=True, **{**env_kw, param: v})
        out.append((v, r))
        print(f"  {config_name(env_kw)} {param} {v:.4g}: {r}", file=sys.stderr)
        if r["exploded"]:
            break
    return out


def lag1(x: np.ndarray) -> float:
    """Mean over columns of the lag-1 correlation of ``x`` (steps, columns)."""
    return float(np.mean([np.corrcoef(x[:-1, j], x[1:, j])[0, 1] for j in range(x.shape[1])]))


def knee_chatter(seeds=range(5), **env_kw) -> dict:
    """Random commands U[-1, 1] (20 s, ``reset(seed=s)``): the knee velocity after every physics
    step, its lag-1 correlation and sign flips per physics step and on a 10 ms grid (every
    ``physics_hz / 100``-th step, so that settings compare on one time base), and its RMS."""
    res = []
    for seed in seeds:
        env = make_env(record=True, **env_kw)
        try:
            env.reset(seed=seed)
            for a in _actions("random", env.trial_steps, env.control_dt, seed):
                env.step(a)
            v = np.array(env.knee_v)
            every = max(1, round(env.physics_hz / 100))
        finally:
            env.close()
        g = v[::every]
        res.append({"lag1": lag1(v), "flips": float((np.sign(v[1:]) != np.sign(v[:-1])).mean()),
                    "lag1_10ms": lag1(g),
                    "flips_10ms": float((np.sign(g[1:]) != np.sign(g[:-1])).mean()),
                    "rms": float(np.sqrt((v ** 2).mean()))})
    return {k: float(np.mean([r[k] for r in res])) for k in res[0]} | {"n": len(res)}


def reset_bitwise(**env_kw) -> bool:
    """reset(seed) + 200 random actions: bitwise equal in a fresh env and in one that ran other
    trials, including a robot flipped onto its back (as test_reset_is_independent_of_history)."""
    acts = np.random.default_rng(1).uniform(-1.0, 1.0, (200, 12))

    def run(env, seed, actions):
        out = [env.reset(seed=seed)[0]]
        out += [env.step(a)[0] for a in actions]
        return np.array(out)

    fresh, used = make_env(**env_kw), make_env(**env_kw)
    try:
        ref = run(fresh, 7, acts)
        run(used, 1, np.random.default_rng(2).uniform(-1.0, 1.0, (500, 12)))
        used.reset(seed=3)
        p.resetBasePositionAndOrientation(used.robot_id, [0.2, 0.1, 0.06],
                                          p.getQuaternionFromEuler([3.0, 0.2, 0.0]),
                                          physicsClientId=used.client_id)
        for a in np.random.default_rng(3).uniform(-1.0, 1.0, (100, 12)):
            used.step(a)
        return bool(np.array_equal(run(used, 7, acts), ref))
    finally:
        fresh.close()
        used.close()


def check_env_ok(**env_kw) -> str:
    """gymnasium's check_env on both render modes; "pass", or the first warning/error."""
    import warnings

    try:
        from gymnasium.utils.env_checker import check_env
    except ImportError:
        return "n/a (no gymnasium)"
    for mode in (None, "rgb_array"):
        env = make_env(render_mode=mode, render_width=64, render_height=48, **env_kw)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                warnings.filterwarnings("ignore", message=".*spec.*")
                check_env(env, skip_render_check=mode is None)
        except Exception as exc:  # noqa: BLE001 - reported in the table
            return f"FAIL ({type(exc).__name__}: {exc})"[:80]
        finally:
            env.close()
    return "pass"


def speed_checks(n_random: int, **env_kw) -> dict:
    """Tripod (1 Hz, A 1) and random-command trial means (1 s windows), 20 s trials, with the
    lowest up-vector z seen and the largest knee deflection."""
    gait = [mean_speed(lambda t, n: tripod_gait(t), seed=s, **env_kw) for s in range(3)]
    rnd = []
    for seed in range(n_random):
        acts = np.random.default_rng(seed).uniform(-1, 1, (1000, 12))
        rnd.append(mean_speed(lambda t, n, acts=acts: acts[n], seed=seed, **env_kw))
    g = np.array([m["mean_speed"] for m in gait])
    r = np.array([m["mean_speed"] for m in rnd])
    return {"gait": float(g.mean()), "gait_sd": float(g.std()), "gait_z": gait[0]["z_mean"],
            "random": float(r.mean()), "random_sd": float(r.std()),
            "up_min": min(m["up_min"] for m in gait + rnd)}


def cpu_per_trial(configs: list[dict], repeats: int) -> dict:
    """CPU s per 20 s trial (standing, gait, random), interleaved: every repeat runs every config
    once per workload, so a load change hits all configs alike.  Returns, per config index and
    workload, (median CPU s, median of the per-repeat ratios to configs[0] and to configs[1])."""
    cpu = {(i, k): [] for i in range(len(configs)) for k in ("standing", "gait", "random")}
    for _ in range(repeats):
        for kind in ("standing", "gait", "random"):
            for i, kw in enumerate(configs):
                env = make_env(**kw)
                try:
                    actions = _actions(kind, env.trial_steps, env.control_dt, 0)
                    env.reset(seed=0)
                    c0 = time.process_time()
                    for a in actions:
                        env.step(a)
                    cpu[i, kind].append(time.process_time() - c0)
                finally:
                    env.close()
    out = {}
    for (i, kind), v in cpu.items():
        ratios = [a / b for a, b in zip(v, cpu[0, kind])]
        ratios1 = [a / b for a, b in zip(v, cpu[min(1, len(configs) - 1), kind])]
        out[i, kind] = (statistics.median(v), statistics.median(ratios),
                        statistics.median(ratios1))
    return out


def _load() -> str:
    if not hasattr(os, "getloadavg"):
        return "n/a"
    return "/".join(f"{x:.2f}" for x in os.getloadavg())


def step_study(configs: list[dict], repeats: int, n_random: int, seeds=(0, 1, 2),
               scan: bool = True) -> list[str]:
    """The markdown section of the physics-step study (see STUDY_HEADING)."""
    lines = []
    out = lines.append
    loads = [_load()]
    names = [config_name(kw) for kw in configs]
    verdict: dict[str, list[bool]] = {n: [] for n in names}
    res = []
    for kw in configs:
        print(f"step study: {config_name(kw)} (load {_load()})", file=sys.stderr)
        r = {"stand": [standing_check(s, **kw) for s in seeds],
             "servo": [servo_check(a, **kw) for a in (0, 1)],
             "ring": knee_ring(**kw), "stress": knee_stress(**kw),
             "reset": reset_bitwise(**kw), "check_env": check_env_ok(**kw),
             "speed": speed_checks(n_random, **kw), "chatter": knee_chatter(**kw)}
        probe = make_env(**kw)
        r["env"] = {"c": probe.knee_c, "k": probe.knee_k, "I": probe.knee_inertia,
                    "dt": probe.physics_dt, "kp": probe.position_gain}
        probe.close()
        res.append(r)
    loads.append(_load())
    z_ref = float(np.mean([s["z_mean"] for s in res[0]["stand"]]))
    t63_ref = [s["t63"] for s in res[0]["servo"]]
    spd_ref = res[0]["speed"]

    for name, r in zip(names, res):
        st, sv, ring, stress, sp = r["stand"], r["servo"], r["ring"], r["stress"], r["speed"]
        ok_stand_test = all(s["z_min_1s"] > 0.095 and s["z_ptp"] < 1e-3 and s["v_max"] < 0.005
                            and s["up_min"] > 0.99 for s in st)
        z_mean = float(np.mean([s["z_mean"] for s in st]))
        ok_height = abs(z_mean - z_ref) < 1e-3
        creep = max(s["creep"] for s in st)
        ok_creep = creep < 0.01 * spd_ref["random"]
        ok_axis = [0.08 <= s["t63"] <= 0.2 and s["q_05"] >= 0.95 and s["err_1s"] < 0.01
                   and s["overshoot"] <= 0.01 and s["others"] < 0.01
                   and abs(s["t63"] - t) <= 0.0201 for s, t in zip(sv, t63_ref)]
        ok_lift, ok_swing = ok_axis
        ok_ring = abs(ring["period_ratio"] - 1) < 0.10 and ring["residual"] < 0.01 \
            and ring["damped_05s"] < 0.01
        ok_stress = stress["exploded"] == 0
        ok_speed = (sp["gait"] >= 0.1 and abs(sp["gait"] / spd_ref["gait"] - 1) < 0.10
                    and abs(sp["random"] / spd_ref["random"] - 1) < 0.20 and sp["up_min"] > 0.9)
        ch, ch_ref = r["chatter"], res[0]["chatter"]
        ok_chatter = ch["lag1_10ms"] > 0 and abs(ch["rms"] / ch_ref["rms"] - 1) < 0.25
        verdict[name] = [ok_stand_test, ok_height, ok_creep, ok_lift, ok_swing, ok_ring,
                         ok_stress, r["reset"], r["check_env"] == "pass", ok_speed, ok_chatter]
        r["summary"] = dict(z_mean=z_mean, creep=creep)

    def mark(ok):
        return "" if ok else " **FAIL**"

    def col(fn):
        return [fn(r) for r in res]

    out(f"{STUDY_HEADING}\n")
    out("Each column is one setting (physics rate / numSolverIterations); everything else is the "
        "env default (servo kp = 7.2 / physics_hz, knees k 1.0 / c 0.02, 50 Hz control). A "
        "**FAIL** marks a check that does not hold; the criteria are listed below the table.\n")
    out("| check | " + " | ".join(names) + " |")
    out("|---|" + "---|" * len(names))
    v = verdict

    def put(label, cells):
        out(f"| {label} | " + " | ".join(cells) + " |")

    put(f"standing, test's checks (seeds {', '.join(map(str, seeds))})",
        [("pass" if v[n][0] else "**FAIL**") for n in names])
    put("standing 60 s: thorax z mean after 2 s (m)",
        [f"{r['summary']['z_mean']:.4f}{mark(v[n][1])}" for n, r in zip(names, res)])
    put("standing 60 s: z range after 2 s / z change 2-60 s (mm, worst seed)",
        col(lambda r: f"{1e3 * max(s['z_ptp'] for s in r['stand']):.2f} / "
                      f"{1e3 * min(s['dz'] for s in r['stand']):+.2f}"))
    put("standing 60 s: x-y drift 2-60 s (mm, per seed)",
        [", ".join(f"{1e3 * s['dxy']:.1f}" for s in r["stand"]) + mark(v[n][2])
         for n, r in zip(names, res)])
    put("standing: largest 1 s-window speed after 2 s (mm/s)",
        col(lambda r: f"{1e3 * max(s['v_max'] for s in r['stand']):.2f}"))
    for j, axis in enumerate(("lift", "swing")):
        put(f"servo step, {axis}: t63 / t95 (s), error at 1 s (rad), overshoot (rad)",
            [f"{r['servo'][j]['t63']:.2f} / {r['servo'][j]['t95']:.2f}, "
             f"{r['servo'][j]['err_1s']:.4f}, {max(r['servo'][j]['overshoot'], 0):.4f}"
             + mark(v[n][3 + j]) for n, r in zip(names, res)])
    put("knee ring-down (c 0.002): period / 2 pi sqrt(I/k); residual after 1 s (rad)",
        [f"{r['ring']['period_ratio']:.3f}; {r['ring']['residual']:.4f}" + mark(v[n][5])
         for n, r in zip(names, res)])
    put("knee default damper: largest |q| 0.5 s after -0.5 rad (rad)",
        col(lambda r: f"{r['ring']['damped_05s']:.4f}"))
    put("knee c dt / I and k dt^2 / I (isolated tibia, I = 1.63e-4)",
        col(lambda r: f"{r['env']['c'] * r['env']['dt'] / r['env']['I']:.2f}, "
                      f"{r['env']['k'] * r['env']['dt'] ** 2 / r['env']['I']:.3f}"))
    put(f"knee stress, {len(KNEE_STRESS)} x 20 s: exploded; max knee speed (rad/s), deflection "
        "(rad)",
        [f"{r['stress']['exploded']}/{r['stress']['n']}; {r['stress']['qd_max']:.1f}, "
         f"{r['stress']['q_max']:.2f}" + mark(v[n][6]) for n, r in zip(names, res)])
    put("snapshot reset bitwise after other trials and a flip",
        [("yes" if r["reset"] else "**NO**") for r in res])
    put("gymnasium check_env (both render modes)", col(lambda r: r["check_env"]))
    put("tripod 1 Hz A 1, seeds 0-2: trial mean speed (m/s)",
        [f"{r['speed']['gait']:.4f} +- {r['speed']['gait_sd']:.4f}" + mark(v[n][9])
         for n, r in zip(names, res)])
    put(f"random U[-1,1], {n_random} seeds: trial mean speed (m/s)",
        col(lambda r: f"{r['speed']['random']:.4f} +- {r['speed']['random_sd']:.4f}"))
    put("lowest up-vector z (gait and random trials)", col(lambda r: f"{r['speed']['up_min']:.3f}"))
    g_ref, r_ref = spd_ref["gait"], spd_ref["random"]
    put("tripod / random speed against the reference",
        col(lambda r: f"{100 * (r['speed']['gait'] / g_ref - 1):+.1f} % / "
                      f"{100 * (r['speed']['random'] / r_ref - 1):+.1f} %"))
    nch = res[0]["chatter"]["n"]
    put(f"knee velocity, random U[-1,1] seeds 0-{nch - 1}: lag-1 corr. / sign flips per physics "
        "step",
        col(lambda r: f"{r['chatter']['lag1']:+.2f} / {r['chatter']['flips']:.2f}"))
    put("knee velocity on a 10 ms grid: lag-1 corr. / sign flips",
        [f"{r['chatter']['lag1_10ms']:+.2f} / {r['chatter']['flips_10ms']:.2f}"
         + mark(r["chatter"]["lag1_10ms"] > 0) for r in res])
    k_ref = res[0]["chatter"]["rms"]
    put("knee speed RMS (rad/s), against the reference",
        [f"{r['chatter']['rms']:.2f} ({100 * (r['chatter']['rms'] / k_ref - 1):+.0f} %)"
         + mark(abs(r["chatter"]["rms"] / k_ref - 1) < 0.25) for r in res])
    put("**all behaviour checks**",
        [("**pass**" if all(v[n]) else "**FAIL**") for n in names])
    out("")
    out("Criteria (each column against the first, the reference):\n")
    out("- standing: the test's checks on every seed (z > 0.095 m after 1 s; z range < 1 mm, "
        "1 s-window speed < 5 mm/s after 2 s; up-vector z > 0.99); mean height within 1 mm of "
        "the reference; x-y creep from 2 s to 60 s below 1 % of the reference's random-command "
        f"speed ({10 * spd_ref['random']:.2f} mm/s, i.e. {0.58 * 1e3 * spd_ref['random']:.0f} mm "
        "over 58 s);")
    out("- servo: the test's checks (0.08 s <= t63 <= 0.2 s, >= 95 % of the step at 0.5 s, "
        "within 0.01 rad at 1 s, overshoot <= 0.01 rad, the other axes within 0.01 rad) and t63 "
        "within one control step of the reference;")
    out("- knee: ring-down period within 10 % of 2 pi sqrt(I/k), residual < 0.01 rad after "
        "1 s, default damper back within 0.01 rad in 0.5 s; no explosion in the stress "
        "trials (random commands x 8, random +-1 x 4, +-1 alternating every control step x 2, "
        "tripod at 1 and 2 Hz, standing);")
    out("- snapshot reset bitwise; check_env without warnings;")
    out("- speeds: tripod >= 0.1 m/s and within 10 % of the reference, random commands within "
        "20 % of the reference, up-vector z > 0.9 throughout;")
    out("- knee chatter: the knee velocity's lag-1 correlation on a 10 ms grid is positive (a "
        "negative one is a sign flip at the physics rate), and its RMS under random commands is "
        "within 25 % of the reference.\n")

    if scan:
        out("### Where the knee spring-damper really explodes\n")
        out("An isolated tibia on a fixed femur (explicit spring-damper, a = k dt^2 / I, "
            "b = c dt / I, I = 1.63e-4 kg m^2) is stable for b < 2 and a + 2 b < 4. In the robot "
            "the femur, the hip servos and the floating thorax recoil, so a knee torque sees a "
            "smaller inertia (1 / (M^-1)_kk from PyBullet's mass matrix: 0.97-1.21e-4 kg m^2 with "
            "every other joint free, 1.5e-4 with the hips locked). Scan of knee_c and knee_k "
            "(the other at the setting's value) with the stress trials above, without the gaits "
            "and standing, which never explode first; the scan stops at the first explosion. "
            "f = (a + 2 b) / 4 is the fraction of I at which an isolated tibia would be at its "
            "bound; the constructor refuses f >= KNEE_INERTIA_FRACTION "
            f"= {KNEE_INERTIA_FRACTION}.\n")
        out("| setting | scanned | last stable values (max knee speed, rad/s) | first explosion "
            "(trials exploded) | default's margin | f at last stable / first explosion | "
            "constructor's limit |")
        out("|---|---|---|---|---|---|---|")
        for i, kw in enumerate(configs):
            hz = kw["physics_hz"]
            dt = 1.0 / hz
            inertia, c0, k0 = res[i]["env"]["I"], res[i]["env"]["c"], res[i]["env"]["k"]
            fr = KNEE_INERTIA_FRACTION

            def frac(c, k, dt=dt, inertia=inertia):
                return (k * dt * dt / inertia + 2 * c * dt / inertia) / 4

            for param, default, grid, limit in (
                ("knee_c", c0,
                 [round(f * 2 * inertia / dt, 4) for f in np.arange(0.55, 1.0001, 0.025)],
                 (4 * fr - k0 * dt * dt / inertia) / 2 * inertia / dt),
                ("knee_k", k0,
                 [1.1, 1.25, 1.4, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0, 16.0,
                  20.0],
                 (4 * fr - 2 * c0 * dt / inertia) * inertia / dt**2),
            ):
                scan_res = knee_threshold(param, grid, **kw)
                stable = [(x, r) for x, r in scan_res if not r["exploded"]]
                boom = [(x, r) for x, r in scan_res if r["exploded"]]

                def f_of(x, param=param, frac=frac, c0=c0, k0=k0):
                    return frac(x, k0) if param == "knee_c" else frac(c0, x)

                first = (f"{boom[0][0]:.4g} ({boom[0][1]['exploded']}/{boom[0][1]['n']})"
                         if boom else "none")
                margin = f"x {boom[0][0] / default:.2f}" if boom else "> scan"
                fs = (f"{f_of(stable[-1][0]):.3f}" if stable else "-") + " / " + (
                    f"{f_of(boom[0][0]):.3f}" if boom else "-")
                out(f"| {config_name(kw)} | {param} | "
                    + ", ".join(f"{x:.4g} ({r['qd_max']:.0f})" for x, r in stable[-3:])
                    + f" | {first} | {margin} | {fs} | < {limit:.4g} |")
        out("")

    # CPU
    out("### CPU per 20 s trial\n")
    cpu = cpu_per_trial(configs, repeats)
    loads.append(_load())
    out(f"Median CPU seconds of this process per 20 s trial (1000 control steps, controller cost "
        f"excluded) over {repeats} interleaved repeats, and in brackets the median of the "
        f"per-repeat ratios to {names[0]}. The machine is shared: 2 logical CPUs, load averages "
        f"(1/5/15 min) {loads[0]} at the start, {loads[-2]} before and {loads[-1]} after the "
        "timing; ratios measured side by side are the figures to trust.\n")
    other = names[min(1, len(names) - 1)]
    out(f"| setting | standing | gait | random | gait / random against {other} | "
        "80 000 random trials, physics only, 2 cores |")
    out("|---|---|---|---|---|---|")
    for i, name in enumerate(names):
        cells = [f"{cpu[i, k][0]:.3f} s ({cpu[i, k][1]:.2f})" for k in ("standing", "gait",
                                                                          "random")]
        vs = f"{100 * (cpu[i, 'gait'][2] - 1):+.0f} % / {100 * (cpu[i, 'random'][2] - 1):+.0f} %"
        hours = 80000 * cpu[i, "random"][0] / 2 / 3600
        out(f"| {name} | " + " | ".join(cells) + f" | {vs} | {hours:.1f} h |")
    out("")
    return lines


def splice_section(path: Path, heading: str, section: list[str]) -> str:
    """Replace the section that starts with ``heading`` (up to the next line starting with
    ``## ``) in ``path``'s text, or append it; return the new text."""
    text = path.read_text() if path.exists() else ""
    lines = text.splitlines()
    try:
        start = lines.index(heading)
    except ValueError:
        return text.rstrip("\n") + "\n\n" + "\n".join(section).rstrip("\n") + "\n"
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")),
               len(lines))
    new = lines[:start] + section + lines[end:]
    return "\n".join(new).rstrip("\n") + "\n"


# ------------------------------------------------------------------------------------ main
def machine() -> str:
    from hkrl_edu.experiments.runner import machine_info

    cpu = machine_info()["cpu"]
    from importlib.metadata import version

    return (f"{cpu}, {os.cpu_count()} logical CPUs; {platform.system()} {platform.release()}; "
            f"Python {platform.python_version()}, numpy {np.__version__}, "
            f"pybullet {version('pybullet')}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5,
                    help="timing repeats (the best is kept), default 5")
    ap.add_argument("--quick", action="store_true", help="smoke run: 1 repeat, few seeds")
    ap.add_argument("--out", default=str(ROOT / "docs" / "benchmarks_hexapod.md"),
                    help="markdown file to write (default docs/benchmarks_hexapod.md)")
    ap.add_argument("--step-study", action="store_true",
                    help="run only the physics-step study and replace its section "
                         "in --out, keeping the rest of the file")
    ap.add_argument("--configs", default=STUDY_CONFIGS,
                    help="settings of the step study, PHYSICS_HZ:ITERATIONS[:KNEE_C] separated by "
                         f"commas, the first is the reference (default {STUDY_CONFIGS})")
    ap.add_argument("--no-scan", action="store_true",
                    help="step study without the knee explosion scan (the slowest part)")
    ap.add_argument("--knee-soak", type=int, metavar="N", default=0,
                    help="only print a soak test of the knee spring-damper at the env defaults: "
                         "N x 20 s trials each of random, random +-1 and alternating +-1 "
                         "commands (seeds 100...), per setting of --configs")
    args = ap.parse_args(argv)
    if args.knee_soak:
        print(f"load averages {_load()}")
        for kw in parse_configs(args.configs):
            for kind in ("random", "bang", "alternate"):
                r = knee_stress([(kind, 100 + s) for s in range(args.knee_soak)], **kw)
                print(f"{config_name(kw)}, {kind}: exploded {r['exploded']}/{r['n']}, "
                      f"max knee speed {r['qd_max']:.1f} rad/s, deflection {r['q_max']:.2f} rad",
                      flush=True)
        print(f"load averages {_load()}")
        return 0
    repeats = 1 if args.quick else args.repeats
    n_random = 2 if args.quick else 10
    started = time.perf_counter()
    if args.step_study:
        cmd = ("python benchmarks/bench_hexapod.py --step-study"
               + (f" --configs {args.configs}" if args.configs != STUDY_CONFIGS else "")
               + (" --quick" if args.quick else "")
               + (f" --repeats {args.repeats}" if args.repeats != 5 and not args.quick else "")
               + (" --no-scan" if args.no_scan else ""))
        section = step_study(parse_configs(args.configs), repeats, n_random,
                             seeds=(0,) if args.quick else (0, 1, 2), scan=not args.no_scan)
        section[1:1] = [f"- date: {_dt.datetime.now().strftime('%Y-%m-%d %H:%M')}",
                        f"- machine: {machine()}", f"- command: `{cmd}`",
                        f"- wall time: {time.perf_counter() - started:.0f} s\n"]
        path = Path(args.out)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(splice_section(path, STUDY_HEADING, section))
        print("\n".join(section))
        print(f"wrote {path}", file=sys.stderr)
        return 0
    lines = []
    out = lines.append

    cmd = "python benchmarks/bench_hexapod.py" + (" --quick" if args.quick else "") + (
        f" --repeats {args.repeats}" if args.repeats != 5 and not args.quick else "")
    d = HexapodEnv()
    defaults = (f"{d.physics_hz} Hz physics, {d.control_hz} Hz control ({d.substeps} substeps), "
                f"{d.num_solver_iterations} solver iterations, servos {d.servo_force:g} N m / "
                f"kp {d.position_gain:.3f} / kd {d.velocity_gain:g}, knees k {d.knee_k:g} / "
                f"c {d.knee_c:g}")
    d.close()
    out(MAIN_HEADING + "\n")
    out(f"- date: {_dt.datetime.now().strftime('%Y-%m-%d %H:%M')}")
    out(f"- machine: {machine()}")
    out(f"- command: `{cmd}`")
    out(f"- defaults: {defaults}; one trial = 20 s = 1000 steps; timings are the best of "
        f"{repeats} trial(s), one process, controller cost excluded; load averages "
        f"(1/5/15 min) {_load()} at the start on {os.cpu_count()} CPUs.\n")

    # 1. env vs bare loop
    out("### Env against a bare PyBullet loop (same URDF, same physics)\n")
    out("| workload | bare loop RTF | env RTF | env steps/s | env overhead | same trajectory |")
    out("|---|---|---|---|---|---|")
    rtf = {}
    overheads = []
    load0 = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    for kind in ("standing", "gait", "random"):
        env_w, env_c, bare_w, bare_c = [], [], [], []
        for _ in range(repeats):  # interleaved, so that a load change hits both alike
            w, c, pos_env = time_env(kind)
            env_w.append(w)
            env_c.append(c)
            w, c, pos_bare = time_bare(kind)
            bare_w.append(w)
            bare_c.append(c)
        same = bool(np.array_equal(pos_env, pos_bare))
        over = min(env_c) / min(bare_c) - 1.0
        overheads.append(over)
        rtf[kind] = 20.0 / min(env_c)
        out(f"| {kind} | {20.0 / min(bare_w):.1f} ({20.0 / min(bare_c):.1f}) | "
            f"{20.0 / min(env_w):.1f} ({20.0 / min(env_c):.1f}) | {1000 / min(env_w):.0f} | "
            f"{100 * over:+.1f} % | {'yes' if same else 'NO'} |")
        print(f"{kind}: bare {20 / min(bare_c):.1f}x, env {20 / min(env_c):.1f}x (CPU), "
              f"overhead {100 * over:+.1f} %", file=sys.stderr)
    load1 = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    out("")
    out(f"RTF = simulated time / wall time (in brackets: / CPU time of this process), best of "
        f"{repeats} interleaved trials; steps/s counts control steps (env.step calls) per wall "
        f"second; the end-to-end overhead compares CPU times. On a shared machine these ratios "
        f"scatter by +-10 % (load average {load0:.1f} before, {load1:.1f} after, "
        f"{os.cpu_count()} CPUs), so the env's overhead is measured directly below.\n")
    out("Cost per control step outside the physics (CPU us per env.step; stepSimulation replaced "
        f"by a no-op), against the physics itself ({d.substeps} real stepSimulation calls):\n")
    out(f"| workload | env: Python + API calls | bare loop: same | physics ({d.substeps} steps) | "
        "env overhead = extra / (bare + physics) |")
    out("|---|---|---|---|---|")
    direct = []
    for kind in ("standing", "random"):
        e_us, b_us, ph_us = python_cost(kind, repeats)
        direct.append((e_us - b_us) / (b_us + ph_us))
        out(f"| {kind} | {e_us:.0f} | {b_us:.0f} | {ph_us:.0f} | {100 * direct[-1]:.1f} % |")
    out("")
    out(f"**Env overhead above the bare loop: {100 * max(direct):.1f} % (direct), "
        f"{100 * max(overheads):+.1f} % at most end to end (noisy); target <= 15 %.**\n")

    # 2. paper-scale wall time
    worst, typical = min(rtf.values()), statistics.median(rtf.values())
    one_run_h = 4000 * 20.0 / typical / 3600
    out("### Implied wall time of the paper's runs (simulation only)\n")
    out(f"- one run, 4000 trials x 20 s = 80 000 s simulated: {one_run_h:.2f} h at the median RTF "
        f"{typical:.1f} ({4000 * 20.0 / worst / 3600:.2f} h at the slowest workload, "
        f"RTF {worst:.1f}), one process on an otherwise idle core (RTF per CPU second).")
    trials2 = 2 if args.quick else 5
    ctx = mp.get_context("spawn")
    with ctx.Pool(2) as pool:
        walls = pool.map(_bench_worker, [("random", trials2)] * 2)
    rtf2 = trials2 * 20.0 / statistics.mean(walls)
    fig4_h = 6 * 4000 * 20.0 / (2 * rtf2) / 3600
    out(f"- two processes side by side (random commands, {trials2} trials each): RTF {rtf2:.1f} "
        f"per process; Fig. 4 (6 runs x 4000 trials) on 2 cores: {fig4_h:.1f} h "
        "plus the learners' own cost.\n")

    # 3. physics rate
    out("### Physics rate: 100 Hz and 200 Hz / 50 Hz control against 240 Hz / 48 Hz\n")
    out("RTF here per CPU second, best of the repeats.\n")
    out("| physics / control | kp | standing RTF | gait RTF | random RTF | gait mean speed (m/s) |")
    out("|---|---|---|---|---|---|")
    for hz, ctrl in ((100, 50), (200, 50), (240, 48)):
        r = {k: 20.0 / _best(time_env, k, repeats, physics_hz=hz, control_hz=ctrl)[1]
             for k in ("standing", "gait", "random")}
        g = mean_speed(lambda t, n: tripod_gait(t), physics_hz=hz, control_hz=ctrl)
        out(f"| {hz} Hz / {ctrl} Hz | {7.2 / hz:.3f} | {r['standing']:.1f} | {r['gait']:.1f} | "
            f"{r['random']:.1f} | {g['mean_speed']:.3f} |")
    default_hz = inspect.signature(HexapodEnv).parameters["physics_hz"].default
    out(f"\n{default_hz} Hz is the env's default physics rate; "
        "see the physics-step study below for every check that depends on the step.\n")

    # 4. behaviour
    out("### Behaviour (one 20 s trial each, reset(seed=0); speeds in m/s)\n")
    out("`mean_speed` is the trial mean of the reward (x-y displacement over the last 1 s / 1 s); "
        "`net` = |x-y displacement over the trial| / 20 s; "
        "`path` = summed per-step x-y path / 20 s; "
        "heights after 1 s of settling.\n")
    out("| commands | mean_speed | net | path | thorax z mean (min, std) m | min up-vector z |")
    out("|---|---|---|---|---|---|")
    def gait(f, a):
        return lambda t, n: tripod_gait(t, frequency=f, amplitude=a)

    rows = [("zero (standing)", lambda t, n: np.zeros(12))]
    for f, a in ((0.5, 1.0), (1.0, 0.5), (1.0, 1.0), (1.5, 1.0), (2.0, 1.0)):
        rows.append((f"tripod f {f} Hz, A {a}", gait(f, a)))
    for name, fn in rows:
        m = mean_speed(fn)
        out(f"| {name} | {m['mean_speed']:.4f} | {m['net']:.4f} | {m['path']:.4f} | "
            f"{m['z_mean']:.4f} ({m['z_min']:.4f}, {m['z_std']:.1e}) | {m['up_min']:.3f} |")
    rnd = []
    for seed in range(n_random):
        acts = np.random.default_rng(seed).uniform(-1, 1, (1000, 12))
        rnd.append(mean_speed(lambda t, n, acts=acts: acts[n], seed=seed))
    ms = np.array([[r["mean_speed"], r["net"], r["path"]] for r in rnd])
    mu, sd = ms.mean(0), ms.std(0)
    out(f"| random U[-1,1] each step, {n_random} seeds (mean +- sd) | {mu[0]:.4f} +- {sd[0]:.4f} | "
        f"{mu[1]:.4f} +- {sd[1]:.4f} | {mu[2]:.3f} | {np.mean([r['z_mean'] for r in rnd]):.4f} | "
        f"{min(r['up_min'] for r in rnd):.3f} |")
    out("")
    out("Servo step response (full-range step, robot fixed in the air):\n")
    out("| axis | target (rad) | t63 (s) | t95 (s) | error after 1 s (rad) |")
    out("|---|---|---|---|---|")
    for axis in (0, 1):
        s = servo_step(axis)
        out(f"| {s['axis']} | {s['target']:.4f} | {s['t63']:.2f} | {s['t95']:.2f} | "
            f"{s['err_1s']:.4f} |")
    out(f"\nBenchmark wall time: {time.perf_counter() - started:.0f} s.\n")

    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = splice_section(path, MAIN_HEADING, lines)  # keeps the step study and notes below
    path.write_text(text)
    print(text)
    print(f"wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
