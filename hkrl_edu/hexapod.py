"""The hexapod walking task of Section 4.2 (Fig. 3, Fig. 4) as a PyBullet environment.

The robot (``urdf/hexapod.urdf``) is an insect-like walker: a thorax, two fixed antennae and three
pairs of legs.  Each leg meets the thorax in a two-axis hip driven by two position servos, the
*lift* axis (up/down movement, the paper's "vertical movement", +-pi/8) and the *swing* axis
(fore/aft movement, "horizontal movement", +-pi/4), followed by a femur, an unactuated spring
knee and a tibia with a foot.  The learner sees the 12 hip angles and angular velocities and
commands the 12 hip servos (n = m = 12, as in the paper).  :class:`HexapodEnv` documents the task;
:func:`video` films it.

Beside it: :mod:`hkrl_edu.hexapod_model`, the robot's facts (names in the learners' axis order,
limits, the knee's stability bounds) and the scripted :func:`tripod_gait`, all handed out here
too; :mod:`hkrl_edu.hexapod_world`, the PyBullet side (the client, the ground, the robot, the
pictures; its world, determinism and the pitfalls met).  Every env owns its own ``DIRECT`` client
and disconnects on :meth:`HexapodEnv.close`: the module has no global state.

Example
-------
>>> from hkrl_edu.hexapod import HexapodEnv, tripod_gait
>>> env = HexapodEnv()
>>> obs, info = env.reset(seed=0)
>>> obs.shape, obs.dtype.name
((24,), 'float32')
>>> for n in range(50):
...     obs, r, terminated, truncated, info = env.step(tripod_gait(n * env.control_dt))
>>> bool(info["speed"] >= 0.0)
True
>>> env.close()
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from hkrl_edu import hexapod_world as world
from hkrl_edu._validate import (
    box,
    check_int,
    check_nonnegative,
    check_positive,
    check_range,
    whole_steps,
)
from hkrl_edu.hexapod_model import (
    AXIS_LIMITS,
    AXIS_NAMES,
    KNEE_INERTIA_FRACTION,
    KNEE_NAMES,
    LEGS,
    LIFT_LIMIT,
    MAX_SPEED,
    REST_HEIGHT,
    SWING_LIMIT,
    check_knee_stability,
    tibia_inertia_about_knee,
    tripod_gait,
    urdf_path,
)
from hkrl_edu.hexapod_world import p
from hkrl_edu.render import save_gif

__all__ = [
    "HexapodEnv", "video", "TRIPOD_TITLE", "save_gif", "tripod_gait", "urdf_path", "AXIS_LIMITS",
    "AXIS_NAMES", "KNEE_INERTIA_FRACTION", "KNEE_NAMES", "LEGS", "LIFT_LIMIT", "MAX_SPEED",
    "REST_HEIGHT", "SWING_LIMIT",
]


class HexapodEnv(gym.Env):
    r"""The hexapod walking task of Smith & Herrmann (2011), Section 4.2, gymnasium API.

    Observation
    -----------
    ``Box(float32, (24,))``: ``obs[:12]`` are the 12 hip angles relative to the rest pose (rad),
    ``obs[12:]`` the 12 hip angular velocities (rad/s), both in axis order (``axis_names``):
    axis ``i = 2 * leg + j``, legs L1 L2 L3 R1 R2 R3, j = 0 lift, j = 1 swing.  Angles stay
    within ``axis_limits`` up to small joint-limit overshoot; the space's bounds are +-pi for angles
    and +-100 rad/s for velocities (the default servos stay below ~15 rad/s).  Controllers use
    ``angles = obs[:12]``, ``velocities = obs[12:]``.

    Action
    ------
    ``Box(float32, [-1, 1], (12,))``, same axis order.  Command ``a_i`` sets the position-servo
    target ``a_i * axis_limits[i]`` (values outside [-1, 1] are clipped).  A wrong shape or a
    non-finite value raises ``ValueError``.

    Reward
    ------
    The thorax's x-y displacement over the last ``speed_window`` (1 s) divided by that window, in
    m/s (LpzRobots measures speed this way; an instantaneous velocity would pay for jitter).  For
    the first second of a trial the displacement since the trial's start is divided by the full
    1 s (so the reward ramps up from 0 rather than being inflated by short windows).  The trial's
    performance ``info["mean_speed"]`` (the paper's "average speed of the trial") is the mean reward
    over the trial.

    Start state
    -----------
    :meth:`reset` resets the robot in place (no reload): thorax at (0, 0, ``reset_height``) with
    identity orientation and zero velocity, knees at rest, hip angles drawn uniformly from
    ``+- reset_angle_scale * axis_limits`` and hip velocities from ``+- reset_velocity``, both from
    ``self.np_random`` (seeded by ``reset(seed=...)``).  The robot then drops onto its feet
    (about 0.1 s).  Physics is bitwise deterministic: ``reset(seed=s)`` followed by the same
    actions gives bitwise-identical observations, whatever the env did before (see ``reset``).

    ``reset(options={"continue": True})`` (or ``no_restart=True``) starts a new trial window
    without touching the robot, for one continuous run (the experiments' ``--no-restart`` mode).

    Episode end
    -----------
    No termination.  ``truncated`` is True after ``trial_duration`` (20 s = 1000 control steps);
    ``info["mean_speed"]`` is then added.  Call :meth:`reset` before stepping further.

    Info
    ----
    ``"speed"`` (the reward, m/s), ``"base_pos"`` (thorax position (3,), m), ``"t"`` (time since
    the trial's start, s) and, at the end of a trial, ``"mean_speed"`` (m/s).

    Time steps
    ----------
    * **physics step** ``physics_dt = 1 / physics_hz`` (default 400 Hz, 2.5 ms: the step at which
      the learners' statistics agree with a finer one; LpzRobots' default 10 ms is not converged): one ``stepSimulation``.  The knee spring-damper torques are recomputed
      and applied before *every* physics step (an explicit spring needs this; Bullet clears
      applied torques after each step).
    * **control step** ``control_dt = 1 / control_hz`` (default 50 Hz, 20 ms, the paper's
      dt = 0.02 s): one :meth:`step`.  The 12 servo targets are set once, then
      ``substeps = physics_hz / control_hz`` physics steps run (8 at the defaults, 2 at 100 Hz;
      240 Hz would give 48 Hz control, since 240 / 50 is not an integer).

    Parameters
    ----------
    render_mode : None or "rgb_array"
        ``"rgb_array"``: :meth:`render` returns an (H, W, 3) uint8 image from PyBullet's CPU
        ``ER_TINY_RENDERER``, a camera following the thorax, over a checkered floor (visual only).
    physics_hz : int
        Physics rate, a multiple of ``control_hz`` (default 400: 8 substeps per control step, the
        step whose learning statistics the step-convergence check accepted; 100, LpzRobots' 10 ms
        step, gives 2 and lets the knee damper chatter).  What the rate changes:
        :mod:`hkrl_edu.hexapod_world`, "Physics rate".
    control_hz : int
        Control rate (default 50 Hz, dt = 0.02 s as in the paper).
    trial_duration : float
        Trial length in s (default 20.0); must be a whole number of control steps.
    servo_force : float
        Maximum torque of each hip servo, N m (default 2.0; standing needs ~0.2 per lift axis,
        the gait saturates the lift servos, 0.5-5 walk alike).
    position_gain : float or None
        Bullet POSITION_CONTROL ``positionGain`` kp (a per-physics-step gain).  None (default)
        gives kp = 7.2 / physics_hz (0.018 at 400 Hz, 0.072 at 100 Hz), which keeps the servo's
        time constant at about physics_dt / kp = 0.14 s whatever the physics rate.  A faster servo
        (kp 0.3) makes random commands thrash and "walk" at 0.1-0.3 m/s; 0.036 keeps random
        commands near 0.04 m/s (1 s windows) while the tripod gait walks at ~0.2 m/s.
    velocity_gain : float
        ``velocityGain`` kd (default 1.0).
    knee_k : float
        Knee spring stiffness k, N m / rad (default 1.0; >= 0.3 keeps the knees off their stops;
        at most 1.21 at 100 Hz with c = 0.02, 12.8 at 200 Hz, see ``knee_c``).
    knee_c : float
        Knee damping c, N m s / rad (default 0.02).  The spring-damper is explicit (its torque
        comes from the state after the last physics step), so it is stable only for small
        k dt^2 / I and c dt / I (I = 1.63e-4 kg m^2, the tibia about the knee); beyond the
        measured bounds (:func:`~hkrl_edu.hexapod_model.check_knee_stability`) the constructor
        raises ValueError.  At 100 Hz that allows c < 0.0211 (k = 1) and k < 1.21 (c = 0.02): the
        defaults are 5 % inside (no explosion in 180 stress trials); c = 0.023 and k = 1.5
        explode.  At 200 Hz c < 0.0496 and k < 12.8 (c = 0.0505 and k = 14 explode).
    knee_rest : float
        Knee rest angle q0, rad, in [-pi/4, pi/4] (default 0: tibia vertical).
    foot_friction : float
        Lateral friction of the tibia/foot link (default 1.0).  The ground has 1.0 and Bullet
        multiplies the two, so this is the contact's mu.
    speed_window : float
        Reward window in s (default 1.0); a whole number of control steps.
    num_solver_iterations : int
        Bullet's ``numSolverIterations`` (default 50), the sequential-impulse passes per physics
        step; 50 passes every behaviour check at 100 Hz, 40 and fewer leave the lift servo short
        of its target (:mod:`hkrl_edu.hexapod_world`, "World").
    reset_height : float
        Thorax height at reset, m (default 0.15: every foot clears the ground at any hip angle).
    reset_angle_scale : float
        Random start hip angles are drawn from +- this fraction of each joint range (default 1.0).
    reset_velocity : float
        Random start hip velocities are drawn from +- this value, rad/s (default 1.0).
    no_restart : bool
        If True, every reset after the first is a ``{"continue": True}`` reset.
    render_width, render_height : int
        Image size of :meth:`render` (default 320 x 240).
    urdf : str or Path or None
        URDF file (default: the packaged ``hexapod.urdf``).

    Attributes
    ----------
    axis_names : tuple of str, (12,)
        ``("L1_lift", "L1_swing", ..., "R3_swing")``, the observation/action order.
    axis_limits : numpy.ndarray, (12,)
        Joint limits in axis order: pi/8 (lift), pi/4 (swing).
    physics_dt, control_dt : float
        Physics and control time steps, s.
    substeps : int
        Physics steps per control step.
    trial_steps, window_steps : int
        Control steps per trial and per reward window.
    position_gain : float
        The servo gain in use (after the rate-dependent default).
    knee_inertia : float
        I_eff of tibia + foot about the knee axis from the URDF, kg m^2 (1.63e-4).
    """

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(
        self,
        render_mode: str | None = None,
        physics_hz: int = 400,
        control_hz: int = 50,
        trial_duration: float = 20.0,
        servo_force: float = 2.0,
        position_gain: float | None = None,
        velocity_gain: float = 1.0,
        knee_k: float = 1.0,
        knee_c: float = 0.02,
        knee_rest: float = 0.0,
        foot_friction: float = 1.0,
        speed_window: float = 1.0,
        num_solver_iterations: int = 50,
        reset_height: float = 0.15,
        reset_angle_scale: float = 1.0,
        reset_velocity: float = 1.0,
        no_restart: bool = False,
        render_width: int = 320,
        render_height: int = 240,
        urdf: str | os.PathLike | None = None,
    ):
        self._cid = None  # set first so that close() works even if validation fails
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self._set_time_steps(physics_hz, control_hz, trial_duration, speed_window)
        self._set_servos(servo_force, position_gain, velocity_gain)
        self._set_robot(knee_k, knee_c, knee_rest, foot_friction, urdf)
        self.num_solver_iterations = check_int("num_solver_iterations", num_solver_iterations, 1)
        self.reset_height = check_range("reset_height", reset_height, 0.05, 1.0)
        self.reset_angle_scale = check_range("reset_angle_scale", reset_angle_scale, 0.0, 1.0)
        self.reset_velocity = check_nonnegative("reset_velocity", reset_velocity)
        self.no_restart = bool(no_restart)
        self.render_width = check_int("render_width", render_width, 16, 4096)
        self.render_height = check_int("render_height", render_height, 16, 4096)
        self._make_spaces()
        self._build_world()
        self._steps = -1  # no trial yet: step() before reset() raises

    # ----------------------------------------------------------------------- construction
    def _set_time_steps(self, physics_hz, control_hz, trial_duration, speed_window) -> None:
        """The physics and control rates, and the trial and reward window in control steps."""
        self.physics_hz = check_int("physics_hz", physics_hz, 10, 10000)
        self.control_hz = check_int("control_hz", control_hz, 1, self.physics_hz)
        if self.physics_hz % self.control_hz:
            raise ValueError(
                f"physics_hz must be a multiple of control_hz={self.control_hz}, got {physics_hz!r}"
            )
        #: physics substeps per control step
        self.substeps = self.physics_hz // self.control_hz
        #: physics time step, s
        self.physics_dt = 1.0 / self.physics_hz
        #: control time step, s (one call of step())
        self.control_dt = 1.0 / self.control_hz
        self.trial_duration = check_positive("trial_duration", trial_duration)
        self.trial_steps = whole_steps("trial_duration", self.trial_duration, self.control_dt)
        self.speed_window = check_positive("speed_window", speed_window)
        self.window_steps = whole_steps("speed_window", self.speed_window, self.control_dt)

    def _set_servos(self, servo_force, position_gain, velocity_gain) -> None:
        """The hip servos' force and gains (kp by default from the physics rate)."""
        self.servo_force = check_positive("servo_force", servo_force)
        if position_gain is None:
            position_gain = 7.2 / self.physics_hz  # servo time constant physics_dt / kp = 0.14 s
        self.position_gain = check_range("position_gain", position_gain, 0.0, 1.0, lo_open=True)
        self.velocity_gain = check_range("velocity_gain", velocity_gain, 0.0, 10.0)
        # the motor call's arguments that never change
        self._servo_forces = [self.servo_force] * 12
        self._servo_kp = [self.position_gain] * 12
        self._servo_kd = [self.velocity_gain] * 12
        self._zero12 = [0.0] * 12

    def _set_robot(self, knee_k, knee_c, knee_rest, foot_friction, urdf) -> None:
        """The URDF, the knee spring-damper (refused beyond its stability bounds), the feet."""
        self.knee_k = check_nonnegative("knee_k", knee_k)
        self.knee_c = check_nonnegative("knee_c", knee_c)
        self.knee_rest = check_range("knee_rest", knee_rest, -math.pi / 4, math.pi / 4)
        self.foot_friction = check_nonnegative("foot_friction", foot_friction)
        self.urdf = Path(urdf) if urdf is not None else urdf_path()
        if not self.urdf.is_file():
            raise ValueError(f"urdf must be an existing file, got {str(self.urdf)!r}")
        self.knee_inertia = tibia_inertia_about_knee(self.urdf)
        check_knee_stability(self.knee_k, self.knee_c, self.physics_hz, self.knee_inertia)

    def _make_spaces(self) -> None:
        """The axes, their rest pose and limits, and the observation and action spaces."""
        self.axis_names = AXIS_NAMES
        self.axis_limits = AXIS_LIMITS.copy()
        self._hip_rest = np.zeros(12)  # rest pose of the hips (all angles 0, see the URDF)
        self._hip_rest_list = self._hip_rest.tolist()
        self.observation_space = box(
            np.r_[np.full(12, -np.pi), np.full(12, -MAX_SPEED)],
            np.r_[np.full(12, np.pi), np.full(12, MAX_SPEED)],
            (24,),
        )
        self.action_space = box(-1.0, 1.0, (12,))

    def _build_world(self) -> None:
        """The PyBullet world, step by step (:mod:`hkrl_edu.hexapod_world`), and its snapshot."""
        self._cid, self._ground = world.connect(self.physics_dt, self.num_solver_iterations)
        self._robot, self._hip_idx, self._knee_idx = world.load_robot(
            self._cid, self.urdf, self.reset_height)
        world.configure_joints(self._cid, self._robot, self._knee_idx, self.foot_friction)
        if self.render_mode == "rgb_array":
            world.add_checkered_floor(self._cid)
        # snapshot of the freshly built world: every reset restores it (see reset()).
        self._initial_state = p.saveState(physicsClientId=self._cid)
        self._knee_state = self._hip_state = None

    # ----------------------------------------------------------------------- gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start a trial; return ``(obs, info)``.

        Parameters
        ----------
        seed : int or None
            Reseeds ``self.np_random`` (which draws the random start angles and velocities).
        options : dict or None
            ``{"continue": True}``: start a new trial window (step counter, speed window, trial
            mean) without moving the robot, for one continuous run.  Also the behaviour of every
            reset after the first when ``no_restart=True``.  The first reset is always a full one.

        Notes
        -----
        A full reset works in place (no reload, no ``resetSimulation``): it restores the in-memory
        snapshot of the freshly built world and then sets the random hip angles and velocities
        with ``resetJointState``, so ``reset(seed=s)`` followed by the same actions gives
        bitwise-identical observations whatever the env did before (:mod:`hkrl_edu.hexapod_world`,
        "Determinism").
        """
        self._check_open()
        super().reset(seed=seed)
        options = options or {}
        cont = bool(options.get("continue", False)) or self.no_restart
        if cont and self._knee_state is not None:
            self._start_trial()
            return self._observation(), self._info()

        cid, robot = self._cid, self._robot
        p.restoreState(stateId=self._initial_state, physicsClientId=cid)
        rng = self.np_random
        q = self._hip_rest + rng.uniform(-1.0, 1.0, 12) * self.reset_angle_scale * self.axis_limits
        qd = rng.uniform(-1.0, 1.0, 12) * self.reset_velocity
        for j, qj, qdj in zip(self._hip_idx, q.tolist(), qd.tolist()):
            p.resetJointState(robot, j, qj, qdj, physicsClientId=cid)
        for j in self._knee_idx:
            p.resetJointState(robot, j, self.knee_rest, 0.0, physicsClientId=cid)
        self._set_servo_targets(q.tolist())  # hold the start angles until the first action
        self._read_joints()
        self._start_trial()
        return self._observation(), self._info()

    def _read_joints(self) -> None:
        """Read the joint states (after a reset, or after joints were moved from outside)."""
        cid, robot = self._cid, self._robot
        self._knee_state = p.getJointStates(robot, self._knee_idx, physicsClientId=cid)
        self._hip_state = p.getJointStates(robot, self._hip_idx, physicsClientId=cid)

    def _start_trial(self) -> None:
        pos = p.getBasePositionAndOrientation(self._robot, physicsClientId=self._cid)[0]
        self._base_pos = pos
        # ring buffer of thorax x-y positions, one per control step; slot n % W holds p_n
        self._ring = np.empty((self.window_steps, 2))
        self._ring[0] = pos[0], pos[1]
        self._steps = 0
        self._speed = 0.0
        self._speed_sum = 0.0

    def step(self, action):
        """Apply ``action`` for one control step.

        Returns ``(obs, reward, terminated, truncated, info)``; see the class docstring.
        """
        if self._steps < 0 or self._cid is None:
            self._check_open()
            raise RuntimeError("call reset() before step()")
        if self._steps >= self.trial_steps:
            raise RuntimeError(
                "the trial has ended (truncated=True); call reset() "
                "(or reset(options={'continue': True}) to keep the robot where it is)"
            )
        a = np.asarray(action, dtype=float)
        if a.shape != (12,):
            raise ValueError(f"action must have shape (12,), got shape {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError(f"action must be finite (no NaN or inf), got {action!r}")
        # servo targets: a_i * limit_i (+ rest), a clipped to [-1, 1]
        target = (self._hip_rest + np.clip(a, -1.0, 1.0) * self.axis_limits).tolist()
        self._set_servo_targets(target)
        cid, robot = self._cid, self._robot
        self._simulate(self.substeps)
        self._hip_state = p.getJointStates(robot, self._hip_idx, physicsClientId=cid)

        pos = p.getBasePositionAndOrientation(robot, physicsClientId=cid)[0]
        self._base_pos = pos
        n = self._steps + 1
        w = self.window_steps
        slot = n % w
        # reward r_n = |p_n - p_{n-W}| / T_w, with p_{n-W} := p_0 while n < W
        old = self._ring[slot] if n >= w else self._ring[0]
        speed = math.hypot(pos[0] - old[0], pos[1] - old[1]) / self.speed_window
        self._ring[slot] = pos[0], pos[1]
        self._steps = n
        self._speed = speed
        self._speed_sum += speed
        truncated = n >= self.trial_steps
        info = self._info()
        if truncated:
            info["mean_speed"] = self._speed_sum / n
        return self._observation(), speed, False, truncated, info

    def _set_servo_targets(self, target: list[float]) -> None:
        """The 12 hip servos' target angles (rad, axis order), held until the next call."""
        p.setJointMotorControlArray(
            self._robot, self._hip_idx, p.POSITION_CONTROL, targetPositions=target,
            targetVelocities=self._zero12, forces=self._servo_forces,
            positionGains=self._servo_kp, velocityGains=self._servo_kd, physicsClientId=self._cid,
        )

    def _simulate(self, nsteps: int) -> None:
        """Run ``nsteps`` physics steps with the knee spring-damper torque applied before each."""
        cid, robot = self._cid, self._robot
        knee_idx = self._knee_idx
        k, c, q0 = self.knee_k, self.knee_c, self.knee_rest
        torque = p.TORQUE_CONTROL
        state = self._knee_state
        for _ in range(nsteps):
            # knee spring-damper: tau = -k (q - q0) - c qdot, from the state after the last step
            tau = [k * (q0 - s[0]) - c * s[1] for s in state]
            p.setJointMotorControlArray(robot, knee_idx, torque, forces=tau, physicsClientId=cid)
            p.stepSimulation(physicsClientId=cid)
            state = p.getJointStates(robot, knee_idx, physicsClientId=cid)
        self._knee_state = state

    def _observation(self) -> np.ndarray:
        # obs = [q_i - q_rest_i (12 angles), qdot_i (12 velocities)], float32, axis order
        s = self._hip_state
        obs = np.empty(24, dtype=np.float32)
        obs[:12] = [si[0] - ri for si, ri in zip(s, self._hip_rest_list)]
        obs[12:] = [si[1] for si in s]
        return obs

    def _info(self) -> dict[str, Any]:
        return {
            "speed": self._speed,
            "base_pos": np.array(self._base_pos),
            "t": self._steps * self.control_dt,
        }

    # ----------------------------------------------------------------------- extras
    @property
    def base_position(self) -> np.ndarray:
        """Thorax position (3,), m."""
        self._check_open()
        return np.array(p.getBasePositionAndOrientation(self._robot, physicsClientId=self._cid)[0])

    @property
    def base_orientation(self) -> np.ndarray:
        """Thorax orientation quaternion (x, y, z, w)."""
        self._check_open()
        return np.array(p.getBasePositionAndOrientation(self._robot, physicsClientId=self._cid)[1])

    @property
    def knee_angles(self) -> np.ndarray:
        """The six knee angles (rad, + = foot outward) in leg order, after the last physics step."""
        self._check_open()
        if self._knee_state is None:
            raise RuntimeError("call reset() first")
        return np.array([s[0] for s in self._knee_state])

    @property
    def client_id(self) -> int:
        """The env's PyBullet physicsClientId (for tests and inspection)."""
        self._check_open()
        return self._cid

    @property
    def robot_id(self) -> int:
        """The robot's PyBullet body id."""
        return self._robot

    def render(self):
        """An (H, W, 3) uint8 image (render_mode "rgb_array"), camera following the thorax."""
        self._check_open()
        if self.render_mode != "rgb_array":
            return None
        target = list(p.getBasePositionAndOrientation(self._robot, physicsClientId=self._cid)[0])
        target[2] = 0.05
        return world.camera_image(self._cid, target, self.render_width, self.render_height)

    def _check_open(self) -> None:
        if self._cid is None:
            raise RuntimeError("the environment is closed")

    def close(self) -> None:
        """Disconnect the PyBullet client.  Calling it again does nothing."""
        cid, self._cid = self._cid, None
        self._steps = -1
        if cid is not None:
            with contextlib.suppress(p.error):  # already disconnected
                p.disconnect(physicsClientId=cid)

    def __del__(self):
        # at interpreter shutdown the pybullet module may already be torn down
        with contextlib.suppress(Exception):
            self.close()



# --------------------------------------------------------------------------------------------
# GIF helpers (the writer itself is hkrl_edu.render.save_gif, re-exported here)
# --------------------------------------------------------------------------------------------
#: The default policy's caption.
TRIPOD_TITLE = "scripted tripod gait, 1 Hz (not learned)"


def video(
    out_path: str | os.PathLike,
    seconds: float = 5.0,
    seed: int = 0,
    policy: Callable[[float, np.ndarray], np.ndarray] | None = None,
    fps: float = 25.0,
    *,
    title: str | Sequence[str] | None = None,
    colours: int | None = None,
    **env_kwargs,
) -> Path:
    """Render the hexapod under ``policy`` for ``seconds`` and save a GIF at ``out_path``.

    ``policy(t, obs) -> action`` gets the time since the start (s) and the observation; the default
    is the tripod gait at 1 Hz (:func:`tripod_gait`).  The clip is one trial of ``seconds``
    (rounded to whole control steps) from ``reset(seed=seed)``.  Frames: the reset state, then one
    every ``round(control_hz / fps)`` control steps, ``1 + steps // every`` in all.  Each frame
    carries ``title`` (a string with newlines, or lines; default :data:`TRIPOD_TITLE` for the
    default policy, none otherwise), the time, and the clip's mean speed (Fig. 4's measure, the
    trial's ``info["mean_speed"]``); the title and the speed are also the GIF's comment.
    ``colours`` and ``fps`` go to :func:`hkrl_edu.render.save_gif`, ``env_kwargs`` to
    :class:`HexapodEnv` (for example ``physics_hz`` or ``render_width``).  Used by ``hkrl-edu
    video hexapod``, with and without ``--checkpoint``.
    """
    from hkrl_edu.render import caption

    seconds = check_positive("seconds", seconds)
    fps = check_range("fps", fps, 0.0, 100.0, lo_open=True)
    if policy is None:
        title = TRIPOD_TITLE if title is None else title

        def policy(t, obs):
            return tripod_gait(t)
    lines = [] if title is None else (title.split("\n") if isinstance(title, str) else list(title))
    control_hz = env_kwargs.get("control_hz", 50)
    steps = max(1, round(seconds * control_hz))
    env = HexapodEnv(render_mode="rgb_array", trial_duration=steps / control_hz, **env_kwargs)
    try:
        obs, _ = env.reset(seed=seed)
        every = max(1, round(env.control_hz / fps))
        frames, times = [env.render()], [0.0]
        for n in range(steps):
            obs, _r, _term, _trunc, info = env.step(policy(n * env.control_dt, obs))
            if (n + 1) % every == 0:
                frames.append(env.render())
                times.append((n + 1) * env.control_dt)
    finally:
        env.close()
    speed = f"mean speed {info['mean_speed']:.3f} m/s over {steps * env.control_dt:g} s"
    frames = [caption(f, lines + [f"t = {t:5.2f} s   {speed}"]) for f, t in zip(frames, times)]
    return save_gif(frames, out_path, fps=env.control_hz / every, colours=colours,
                    comment="\n".join(lines + [speed]))
