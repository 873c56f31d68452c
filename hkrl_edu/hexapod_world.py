"""The hexapod's PyBullet world: the client, the ground, the robot and its joints, the pictures.

:class:`hkrl_edu.hexapod.HexapodEnv` builds its world from these steps, in this order:
:func:`connect` (a ``DIRECT`` client, its physics settings, the ground), :func:`load_robot`,
:func:`configure_joints` and, for images, :func:`add_checkered_floor`; :func:`camera_image`
renders it.  Every function takes the client id: there is no global PyBullet client.  :data:`p`
is the ``pybullet`` module, imported with its banner silenced.

World
-----
Gravity -9.81 m/s^2; the ground is an infinite static plane made with
``createCollisionShape(GEOM_PLANE)`` (lateral friction 1.0), so no data files (``pybullet_data``)
are needed; ``render_mode="rgb_array"`` adds a checkered, visual-only floor (no collision, and
bitwise the same physics).  ``numSolverIterations`` 50 (the env's ``num_solver_iterations``),
self-collision off, no link damping.

Solver iterations, the sequential-impulse passes per physics step over the contacts, joint limits
and servo motors, were chosen by the behaviour checks at 100 Hz (docs/benchmarks_hexapod.md): 50
passes all of them; 40 and 30 leave the lift servo 0.017 and 0.035 rad short of its target under
the leg's weight (check: < 0.01), 20 also lets the standing thorax sink 1.4 mm, 10 creeps up to
1.8 mm/s and fails the knee checks.  Each iteration costs about 0.7-1 % of a trial's CPU at 100 Hz
(30 would save 14-16 %); 60 matches the servo accuracy of 200 Hz / 50 at +8-10 %.

Physics rate
------------
The default is 400 Hz, the step whose learning statistics the step-convergence check accepted
(docs/benchmarks_hexapod.md, "Physics step convergence"; docs/derivation.md): at 100 Hz the
explicit knee damper chatters (its velocity's lag-1 correlation is negative), and 200 Hz moves the
learners' speeds by 5-16 %.  For the coarser steps, 100 Hz against 200 Hz (the env's ``physics_hz``; docs/benchmarks_hexapod.md, "Physics step"): the
same standing height (0.1046 vs 0.1048 m), servo time constant (t63 0.14-0.16 s) and speeds
(tripod 0.212 vs 0.206 m/s, random commands 0.038 vs 0.038 m/s), at 0.52-0.54 of the CPU per
trial.  What the coarser step costs: the lift servo holds a load 0.009 rad short instead of 0.005
(the solver converges less per step; 60 iterations would restore 200 Hz's figure), and the
explicit knee spring-damper sits much nearer its stability limit (it explodes from c = 0.023 or
k = 1.5 at 100 Hz, from c = 0.05 or k = 14 at 200 Hz; defaults c = 0.02, k = 1; no explosion at
the defaults in 180 stress trials).

Determinism
-----------
The env snapshots the freshly built world (``saveState``) and every full reset restores it
(``restoreState``, 0.1 ms) before it sets the random hip angles with ``resetJointState``.  The
snapshot includes Bullet's contact manifolds (the cached contact points whose impulses warm-start
the solver), so nothing of the previous trial survives, and ``reset(seed=s)`` followed by the same
actions gives bitwise-identical observations whatever the env did before (tests/unit/test_hexapod.py
checks this after other trials, across two envs and across processes).  Two settings here serve
the same end: sleeping is disabled (a sleep timer is hidden state) and
``deterministicOverlappingPairs=1`` sorts the broadphase pairs.  (Measured: a plain
``resetBasePositionAndOrientation`` + ``resetJointState`` reset was bitwise reproducible too, even
after a flipped robot, because PyBullet drops a teleported body's cached contacts; the snapshot
makes this independent of that implementation detail.)

Pitfalls met (and handled)
--------------------------
* The import banner goes to **stderr** in pybullet 3.2.7 (stdout in older builds): both fds are
  silenced around the import (:func:`import_quietly`).
* Without ``URDF_USE_INERTIA_FROM_FILE`` PyBullet silently recomputes every inertia from the
  collision shapes (the collision-less coxa gets ~1e-8 instead of 5.8e-7 kg m^2).
* ``positionGain`` acts per physics step: the same kp is 20 % slower at 200 Hz than at 240 Hz, so
  the env's default kp scales with the rate.  The URDF's joint velocity limit is ignored by
  ``POSITION_CONTROL`` (measured), and the array form of the motor call has no maxVelocity.
* The explicit knee spring-damper explodes well inside the isolated-tibia bound c dt / I < 2:
  the femur and the floating thorax recoil, so a knee torque sees a smaller inertia.  The env
  refuses (c, k) beyond the measured boundary (:func:`hkrl_edu.hexapod_model.check_knee_stability`).
* Bullet clears applied torques after every ``stepSimulation``: the env re-applies the knee
  torques before every physics step, not once per control step.
"""

from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path

import numpy as np

from hkrl_edu.hexapod_model import AXIS_NAMES, KNEE_NAMES

__all__ = ["add_checkered_floor", "camera_image", "configure_joints", "connect", "import_quietly",
           "load_robot", "p"]


def import_quietly():
    """Import pybullet with file descriptors 1 and 2 redirected to /dev/null.

    pybullet's C code prints "pybullet build time: ..." at import (pybullet 3.2.7 writes it to
    stderr, older builds to stdout).  Redirecting ``sys.stdout`` / ``sys.stderr`` does not catch C
    output, so we dup2 /dev/null onto fds 1 and 2 around the import, and flush the C stdio buffers
    before restoring them (otherwise, with a buffered pipe, the banner would appear after the
    restore).  An ImportError is still raised normally, after the descriptors are restored.
    """
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(AttributeError, OSError, ValueError):  # closed or exotic streams
            stream.flush()
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # pragma: no cover - no fds 1/2 (some embedded interpreters)
        import pybullet

        return pybullet
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        import pybullet
    finally:
        with contextlib.suppress(OSError, AttributeError, TypeError):  # no libc lookup (Windows)
            import ctypes

            ctypes.CDLL(None).fflush(None)  # flush C stdio while the fds still point to /dev/null
        for fd, fd_saved in zip((1, 2), saved):
            os.dup2(fd_saved, fd)
            os.close(fd_saved)
        os.close(devnull)
    return pybullet


p = import_quietly()


# --------------------------------------------------------------------------------------------
# building the world
# --------------------------------------------------------------------------------------------
def connect(physics_dt: float, num_solver_iterations: int) -> tuple[int, int]:
    """A new ``DIRECT`` client with its physics settings and the ground: ``(client, ground)``."""
    cid = p.connect(p.DIRECT)
    if cid < 0:  # pragma: no cover
        raise RuntimeError("pybullet.connect(DIRECT) failed")
    p.setPhysicsEngineParameter(
        fixedTimeStep=physics_dt,
        numSubSteps=0,
        numSolverIterations=num_solver_iterations,
        deterministicOverlappingPairs=1,
        physicsClientId=cid,
    )
    p.setGravity(0.0, 0.0, -9.81, physicsClientId=cid)
    # ground: an infinite static plane from a GEOM_PLANE collision shape (no data files)
    plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
    ground = p.createMultiBody(0.0, plane, physicsClientId=cid)
    p.changeDynamics(ground, -1, lateralFriction=1.0, physicsClientId=cid)
    return cid, ground


def load_robot(cid: int, urdf: Path, height: float) -> tuple[int, list[int], list[int]]:
    """Load the URDF upright at ``height``: ``(robot, hip joints in axis order, knees in leg order)``."""
    # URDF_USE_INERTIA_FROM_FILE: otherwise PyBullet recomputes inertias from collision shapes
    robot = p.loadURDF(
        str(urdf),
        [0.0, 0.0, height],
        [0.0, 0.0, 0.0, 1.0],
        flags=p.URDF_USE_INERTIA_FROM_FILE,
        physicsClientId=cid,
    )
    index = {}
    for j in range(p.getNumJoints(robot, physicsClientId=cid)):
        info = p.getJointInfo(robot, j, physicsClientId=cid)
        index[info[1].decode()] = j
    return robot, [index[name] for name in AXIS_NAMES], [index[name] for name in KNEE_NAMES]


def configure_joints(cid: int, robot: int, knee_idx: list[int], foot_friction: float) -> None:
    """No sleeping, the feet's friction, and passive knees (their default motors disabled once)."""
    # no sleeping: a resting robot must not freeze (and the sleep timer is hidden state)
    p.changeDynamics(robot, -1, activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING,
                     physicsClientId=cid)
    for j in knee_idx:
        link = j  # link index == joint index in PyBullet; the tibia carries the foot
        p.changeDynamics(robot, link, lateralFriction=foot_friction, physicsClientId=cid)
    # knees are passive: disable the default velocity motor once (force 0) ...
    p.setJointMotorControlArray(
        robot, knee_idx, p.VELOCITY_CONTROL,
        targetVelocities=[0.0] * 6, forces=[0.0] * 6, physicsClientId=cid,
    )
    # ... and the env drives the spring-damper by TORQUE_CONTROL every physics step.


# --------------------------------------------------------------------------------------------
# pictures
# --------------------------------------------------------------------------------------------
def add_checkered_floor(cid: int, tile: float = 0.1, n: int = 40) -> None:
    """A checkered floor of ``n x n`` tiles of ``tile`` m around the origin: visual-only bodies.

    No collision shape and no mass, so contacts, and with them the physics, do not change.
    """
    light = p.createVisualShape(p.GEOM_BOX, halfExtents=[n * tile / 2, n * tile / 2, 0.0005],
                                rgbaColor=[0.85, 0.85, 0.85, 1], physicsClientId=cid)
    p.createMultiBody(0.0, -1, light, basePosition=[0, 0, -0.0006], physicsClientId=cid)
    verts, idx = [], []
    for i in range(n):
        for j in range(n):
            if (i + j) % 2:
                continue
            x0, y0 = (i - n / 2) * tile, (j - n / 2) * tile
            k = len(verts)
            verts += [[x0, y0, 0], [x0 + tile, y0, 0], [x0 + tile, y0 + tile, 0],
                      [x0, y0 + tile, 0]]
            idx += [k, k + 1, k + 2, k, k + 2, k + 3]
    dark = p.createVisualShape(p.GEOM_MESH, vertices=verts, indices=idx,
                               rgbaColor=[0.45, 0.5, 0.6, 1], physicsClientId=cid)
    p.createMultiBody(0.0, -1, dark, basePosition=[0, 0, 0.0001], physicsClientId=cid)


def camera_image(cid: int, target, width: int, height: int) -> np.ndarray:
    """An (height, width, 3) uint8 image of a camera 0.7 m from ``target`` (x, y, z).

    Yaw 30 deg, pitch -30 deg, a 60 deg field of view, rendered by ``ER_TINY_RENDERER`` (CPU, no
    display needed).
    """
    view = p.computeViewMatrixFromYawPitchRoll(
        cameraTargetPosition=list(target), distance=0.7, yaw=30.0, pitch=-30.0, roll=0.0,
        upAxisIndex=2, physicsClientId=cid,
    )
    proj = p.computeProjectionMatrixFOV(
        fov=60.0, aspect=width / height, nearVal=0.02, farVal=10.0, physicsClientId=cid,
    )
    _, _, rgba, _, _ = p.getCameraImage(
        width, height, view, proj, renderer=p.ER_TINY_RENDERER, physicsClientId=cid,
    )
    img = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)
    return img[:, :, :3].copy()
