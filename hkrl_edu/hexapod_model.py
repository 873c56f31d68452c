"""The hexapod robot's facts, shared with ``urdf/hexapod.urdf``: names, limits, the knee, the gait.

No PyBullet here: what the robot *is* (its axes in the learners' order, their limits, the rest
height, the knee spring-damper's stability bounds) and the scripted tripod gait that shows it can
walk.  The environment that simulates it is :class:`hkrl_edu.hexapod.HexapodEnv`, which also
hands out every name below.

Axis order (the learners depend on it)
--------------------------------------
Legs ``L1, L2, L3, R1, R2, R3`` (left then right, front to back); axis ``i = 2 * leg + j`` with
``j = 0`` lift and ``j = 1`` swing.  So ``AXIS_NAMES = ("L1_lift", "L1_swing", "L2_lift", ...)``.
Signs are the same on every leg: lift + = foot up, swing + = foot forward (+x, towards the
antennae).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hkrl_edu._validate import as_finite, check_nonnegative, check_range

__all__ = [
    "AXIS_LIMITS",
    "AXIS_NAMES",
    "KNEE_INERTIA_FRACTION",
    "KNEE_NAMES",
    "LEGS",
    "LIFT_LIMIT",
    "MAX_SPEED",
    "REST_HEIGHT",
    "SWING_LIMIT",
    "check_knee_stability",
    "tibia_inertia_about_knee",
    "tripod_gait",
    "urdf_path",
]

#: Leg names, the learners' order: left front to back, then right front to back.
LEGS: tuple[str, ...] = ("L1", "L2", "L3", "R1", "R2", "R3")
#: Hip axis names in observation/action order: axis i = 2 * leg + j, j = 0 lift, j = 1 swing.
AXIS_NAMES: tuple[str, ...] = tuple(f"{leg}_{j}" for leg in LEGS for j in ("lift", "swing"))
#: Joint limit of the lift axis (up/down movement; LpzRobots coxaJointLimitV), rad.
LIFT_LIMIT = math.pi / 8
#: Joint limit of the swing axis (fore/aft movement; LpzRobots coxaJointLimitH), rad.
SWING_LIMIT = math.pi / 4
#: (12,) joint limits in axis order: pi/8 for lift, pi/4 for swing.
AXIS_LIMITS = np.array([LIFT_LIMIT, SWING_LIMIT] * len(LEGS))
AXIS_LIMITS.setflags(write=False)
#: Height of the thorax centre in the rest pose (all joint angles 0, feet touching the ground), m.
REST_HEIGHT = 0.105
#: Bound of the observation space's angular velocities, rad/s (the default servos stay below
#: ~15 rad/s; a servo with kp 0.3 reaches ~65 rad/s).  Not enforced: it only declares the space.
MAX_SPEED = 100.0
#: The knee spring-damper's stability bounds (:func:`check_knee_stability`) are those of an
#: isolated tibia with this fraction of its inertia about the knee: a knee torque also moves the
#: femur and the floating thorax.  Measured (docs/benchmarks_hexapod.md, c scans at k = 1 and k
#: scans at c = 0.01 and 0.02, at 100 and 200 Hz and 10-60 solver iterations): every exploding
#: setting needs a fraction >= 0.814 to be stable as an isolated tibia, so 0.8 refuses them all;
#: some stable settings reach 0.84.
KNEE_INERTIA_FRACTION = 0.8
#: Knee names in leg order.
KNEE_NAMES: tuple[str, ...] = tuple(f"{leg}_knee" for leg in LEGS)


def urdf_path() -> Path:
    """Path of ``hexapod.urdf``: the installed ``hkrl_edu.urdf`` package data, else repo urdf/."""
    try:
        from importlib.resources import files

        candidate = Path(str(files("hkrl_edu.urdf") / "hexapod.urdf"))
        if candidate.is_file():
            return candidate
    except (ImportError, ModuleNotFoundError, TypeError):  # pragma: no cover
        pass
    return Path(__file__).resolve().parent.parent / "urdf" / "hexapod.urdf"


# --------------------------------------------------------------------------------------------
# the knee: a passive spring-damper
# --------------------------------------------------------------------------------------------
def tibia_inertia_about_knee(path: Path) -> float:
    """I_eff of the tibia (with foot) about the knee axis, from the URDF's inertial block.

    The knee axis is the tibia frame's y axis (URDF axis (0 -1 0)), so
    I_eff = Iyy + m (x_c^2 + z_c^2) (parallel axes), with (x_c, y_c, z_c) the centre of mass.
    """
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    link = next(lk for lk in root.iter("link") if lk.get("name") == "L1_tibia")
    inertial = link.find("inertial")
    m = float(inertial.find("mass").get("value"))
    iyy = float(inertial.find("inertia").get("iyy"))
    xc, _, zc = (float(v) for v in inertial.find("origin").get("xyz").split())
    return iyy + m * (xc * xc + zc * zc)


def check_knee_stability(knee_k: float, knee_c: float, physics_hz: int, inertia: float) -> None:
    """Refuse a knee spring-damper (k, c) that the explicit torque would make explode.

    The torque tau = -k (q - q0) - c qdot comes from the state after the last physics step, so
    with a = k dt^2 / I and b = c dt / I it is stable only for b < 2 f and a + 2 b < 4 f
    (symplectic Euler).  An isolated tibia on a fixed femur has f = 1; in the robot the femur and
    the floating thorax recoil, and the measured explosions (stress trials with random, bang-bang
    and alternating commands, docs/benchmarks_hexapod.md) fit the same bounds with
    f = :data:`KNEE_INERTIA_FRACTION` = 0.8: b < 1.6 and a + 2 b < 3.2 (the bounds this gives at
    100 and 200 Hz: :class:`hkrl_edu.hexapod.HexapodEnv`, ``knee_c``).  Halving c at 100 Hz
    (0.01: the per-step damping c dt / I of 200 Hz) would restore 200 Hz's margins (c x 2.3,
    k x 3.5) and passes the same behaviour checks.

    Parameters
    ----------
    knee_k : float
        Spring stiffness k >= 0, N m / rad.
    knee_c : float
        Damping c >= 0, N m s / rad.
    physics_hz : int
        Physics rate; dt = 1 / physics_hz.
    inertia : float
        I, the tibia's inertia about the knee (:func:`tibia_inertia_about_knee`), kg m^2.

    Raises
    ------
    ValueError
        Naming ``knee_c`` or ``knee_k`` and the range allowed at this rate.
    """
    dt, f = 1.0 / physics_hz, KNEE_INERTIA_FRACTION
    c_max = 2.0 * f * inertia / dt
    if knee_c >= c_max:
        raise ValueError(
            f"knee_c must lie in [0, {c_max:.4g}) at physics_hz={physics_hz} "
            f"(explicit damper stability c dt / I < {2 * f:g}, I = {inertia:.4g} kg m^2), "
            f"got {knee_c!r}"
        )
    k_max = (4.0 * f - 2.0 * knee_c * dt / inertia) * inertia / dt**2
    if knee_k >= k_max:
        raise ValueError(
            f"knee_k must lie in [0, {k_max:.4g}) at physics_hz={physics_hz} and "
            f"knee_c={knee_c} (explicit spring stability k dt^2/I + 2 c dt/I < "
            f"{4 * f:g}), got {knee_k!r}"
        )


# --------------------------------------------------------------------------------------------
# scripted gait
# --------------------------------------------------------------------------------------------
#: Tripod groups: A = L1, R2, L3 at phase 0; B = R1, L2, R3 at phase pi (in LEGS order).
_TRIPOD_PHASE = np.array([0.0, math.pi, 0.0, math.pi, 0.0, math.pi])


def tripod_gait(t, frequency: float = 1.0, amplitude: float = 1.0) -> np.ndarray:
    """Open-loop tripod gait: the action (12,) at time ``t`` (in command units, [-1, 1]).

    swing_i = A sin(2 pi f t + phi_i), lift_i = A sin(2 pi f t + phi_i + pi/2): the lift leads the
    swing by a quarter period, so each foot is up while it swings forward and down while it pushes
    back.  Group A = L1, R2, L3 has phi = 0, group B = R1, L2, R3 has phi = pi, so three legs always
    stand.  Ideal speed 2 x stride x f with stride = 2 x 0.105 m x sin(A pi / 4); the measured
    speed is about 0.21 m/s at f = 1 Hz, A = 1 (docs/benchmarks_hexapod.md).

    Parameters
    ----------
    t : float or array_like, shape (...)
        Time in seconds.
    frequency : float
        Gait frequency f in Hz, >= 0.
    amplitude : float
        A in [0, 1], the fraction of each joint's range.

    Returns
    -------
    numpy.ndarray, shape (..., 12)
        Action in axis order (i = 2 * leg + j, j = 0 lift, j = 1 swing).
    """
    f = check_nonnegative("frequency", frequency)
    a = check_range("amplitude", amplitude, 0.0, 1.0)
    t = as_finite("t", t)
    phase = 2.0 * math.pi * f * t[..., None] + _TRIPOD_PHASE  # (..., 6)
    out = np.empty(phase.shape[:-1] + (12,))
    out[..., 0::2] = a * np.sin(phase + 0.5 * math.pi)  # lift leads by a quarter period
    out[..., 1::2] = a * np.sin(phase)  # swing
    return out
