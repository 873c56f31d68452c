"""Speed and accuracy of the exact pendulum (hkrl_edu.pendulum); writes docs/benchmarks_pendulum.md.

Measures, in one run on this machine:

1. **Integrator cost** of one 0.02 s control step for a batch of 50 pendulums: the package's
   per-pendulum DOP853 (``simulate``) against scipy ``solve_ivp`` on the flattened batch with DOP853
   (``first_step = dt``), RK45, LSODA and Radau, all at rtol 1e-10, atol 1e-12.  This is the
   measurement behind the method choice in ``simulate``'s docstring.
2. **Pendulum-steps per second**: ``PendulumSwingUpBatch.step`` at B = 50 and B = 100 (one exact
   integration of all rows per control step, with the task bookkeeping, done rows reset) against
   gymnasium's ``Pendulum-v1`` ``env.step`` (semi-implicit Euler, one pendulum per call), through
   ``gymnasium.make`` (with its wrappers, as people use it) and on the unwrapped env.  The
   commands are precomputed, so the controller's cost is excluded from both.
3. **Accuracy after 20 s** against a reference computed independently of the package's
   integrator: scipy ``solve_ivp`` DOP853 at rtol 1e-13, atol 1e-15, each 0.02 s step cut into 4
   chained pieces (10 for Pendulum-v1's 0.05 s steps):

   a. the package's ``simulate`` at its defaults, 1000 control steps of 0.02 s;
   b. Pendulum-v1's scheme (semi-implicit Euler: ``omega += dt * alpha``, then
      ``theta += dt * omega``) applied to **our** dynamics at our dt = 0.02 s: the comparable
      number, same physics and same step, only the scheme differs;
   c. Pendulum-v1 itself (its own ODE ``theta'' = 3 g / (2 l) sin(theta) + 3 u / (m l^2)``,
      g = 10, dt = 0.05 s, speed clipped to 8 rad/s) against the exact solution of that ODE, for
      the record: the clipping makes its trajectories a different system whenever |omega| hits 8.

   Two torque programmes, 50 pendulums each, start angles uniform in [-pi, pi], omega 0: free
   swinging (zero torque) and a random piecewise-constant torque (smooth random commands, as a
   learning controller produces).  Errors are |theta - theta_ref| on the unwrapped angle.

Usage::

    python benchmarks/bench_pendulum.py              # full (about a minute)
    python benchmarks/bench_pendulum.py --quick      # a smoke run
    python benchmarks/bench_pendulum.py --out FILE.md
"""

from __future__ import annotations

import argparse
import datetime as _dt
import os
import platform
import sys
import time
import timeit
from pathlib import Path

import numpy as np
import scipy

from hkrl_edu.pendulum import PendulumParams, simulate
from hkrl_edu.pendulum_batch import PendulumSwingUpBatch

ROOT = Path(__file__).resolve().parent.parent
DT = 0.02
P = PendulumParams()


def machine() -> str:
    from hkrl_edu.experiments.runner import machine_info

    cpu = machine_info()["cpu"]
    try:
        import gymnasium

        gv = gymnasium.__version__
    except ImportError:  # pragma: no cover
        gv = "not installed"
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (f"{cpu}, {os.cpu_count()} logical CPUs, {platform.system()} {platform.release()}; "
            f"Python {platform.python_version()}, numpy {np.__version__}, "
            f"scipy {scipy.__version__}, "
            f"gymnasium {gv}; load average at start {load:.2f}")


def best_of(fn, number: int, repeat: int) -> float:
    """Seconds per call: the minimum over ``repeat`` timings of ``number`` calls."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def commands(n_steps: int, n: int, seed: int) -> np.ndarray:
    """Smooth random normalised commands in [-1, 1] (an AR(1) process), shape (n_steps, n)."""
    rng = np.random.default_rng(seed)
    u = np.zeros((n_steps, n))
    x = np.zeros(n)
    a = np.exp(-DT / 0.1)
    for k in range(n_steps):
        x = a * x + np.sqrt(1 - a * a) * rng.normal(size=n)
        u[k] = np.clip(x, -1, 1)
    return u


# ------------------------------------------------------------------------------------ 1. methods
def integrator_costs(B: int, repeat: int) -> list[tuple[str, float, float]]:
    rng = np.random.default_rng(0)
    st = np.stack([rng.uniform(-np.pi, np.pi, B), rng.uniform(-8, 8, B)], axis=1)
    tq = P.u_max * rng.uniform(-1, 1, B)
    ref = st.copy()
    for _ in range(8):
        ref = simulate(ref, tq, DT / 8, P, rtol=1e-13, atol=1e-15, method="DOP853")
    rows = []
    for label, method, number in [("hkrl_edu simulate (per-pendulum DOP853)", None, 300),
                                  ("solve_ivp DOP853, first_step = dt", "DOP853", 200),
                                  ("solve_ivp RK45, first_step = dt", "RK45", 200),
                                  ("solve_ivp LSODA (analytic Jacobian)", "LSODA", 50),
                                  ("solve_ivp Radau (analytic Jacobian)", "Radau", 3)]:
        t = best_of(lambda method=method: simulate(st, tq, DT, P, method=method), number, repeat)
        err = float(np.max(np.abs(simulate(st, tq, DT, P, method=method) - ref)))
        rows.append((label, t * 1e6, err))
    return rows


# ------------------------------------------------------------------------------- 2. throughput
def batch_throughput(B: int, n_steps: int, repeat: int) -> float:
    """Pendulum-steps per second of PendulumSwingUpBatch(B).step, done rows reset."""
    U = commands(n_steps, B, seed=B)
    best = np.inf
    for r in range(repeat):
        env = PendulumSwingUpBatch(B)
        rngs = [np.random.default_rng([r, i]) for i in range(B)]
        env.reset(rngs)
        t0 = time.perf_counter()
        for k in range(n_steps):
            _obs, _r, done, _info = env.step(U[k])
            if done.any():
                env.reset(rngs, rows=done)
        best = min(best, time.perf_counter() - t0)
    return B * n_steps / best


def gym_throughput(n_steps: int, repeat: int, unwrapped: bool) -> float:
    import gymnasium as gym

    env = gym.make("Pendulum-v1")
    if unwrapped:
        env = env.unwrapped
    U = (2.0 * commands(n_steps, 1, seed=1)).astype(np.float32)  # Pendulum-v1 torque in [-2, 2]
    best = np.inf
    for _ in range(repeat):
        env.reset(seed=0)
        t0 = time.perf_counter()
        for k in range(n_steps):
            _o, _r, term, trunc, _i = env.step(U[k])
            if term or trunc:
                env.reset()
        best = min(best, time.perf_counter() - t0)
    env.close()
    return n_steps / best


# --------------------------------------------------------------------------------- 3. accuracy
def alpha(theta, omega, torque, params=P):
    # m l^2 theta'' = -mu omega + m g l sin(theta) + u
    return (-params.mu * omega + params.m * params.g * params.l * np.sin(theta) + torque) / (
        params.m * params.l**2)


def accuracy(n: int, seed: int) -> dict[str, tuple[float, float]]:
    """Median and max |theta(20 s) - theta_ref(20 s)| over n pendulums, for each scheme."""
    rng = np.random.default_rng(seed)
    theta0 = rng.uniform(-np.pi, np.pi, n)
    out = {}
    n_steps = 1000
    for prog in ("free", "random"):
        U = np.zeros((n_steps, n)) if prog == "free" else commands(n_steps, n, seed + 1)
        tq = P.u_max * U
        s0 = np.stack([theta0, np.zeros(n)], axis=1)
        ref, ours = s0.copy(), s0.copy()
        th_e, om_e = theta0.copy(), np.zeros(n)
        for k in range(n_steps):
            for _ in range(4):
                ref = simulate(ref, tq[k], DT / 4, P, rtol=1e-13, atol=1e-15, method="DOP853")
            ours = simulate(ours, tq[k], DT, P)
            # Pendulum-v1's semi-implicit Euler on our dynamics
            om_e = om_e + DT * alpha(th_e, om_e, tq[k])
            th_e = th_e + DT * om_e
        e_ours = np.abs(ours[:, 0] - ref[:, 0])
        e_eul = np.abs(th_e - ref[:, 0])
        out[f"hkrl_edu simulate, {prog}"] = (float(np.median(e_ours)), float(np.max(e_ours)))
        out[f"semi-implicit Euler (Pendulum-v1 scheme), our dynamics, {prog}"] = (
            float(np.median(e_eul)), float(np.max(e_eul)))
    # c. Pendulum-v1 itself against the exact solution of its own ODE
    g, m, l, dtg, steps = 10.0, 1.0, 1.0, 0.05, 400  # 20 s
    # theta'' = 3g/(2l) sin(theta) + 3u/(m l^2)
    gp = PendulumParams(m=1.0, g=1.5 * g, l=1.0, mu=0.0)
    for prog in ("free", "random"):
        U = np.zeros((steps, n)) if prog == "free" else commands(steps, n, seed + 2)
        tq = 2.0 * U  # Pendulum-v1 torque in [-2, 2] N m
        th, om = theta0.copy(), np.zeros(n)
        ref = np.stack([theta0, np.zeros(n)], axis=1)
        clipped = np.zeros(n, dtype=bool)
        for k in range(steps):
            om = om + (3 * g / (2 * l) * np.sin(th) + 3.0 / (m * l**2) * tq[k]) * dtg
            clipped |= np.abs(om) > 8
            om = np.clip(om, -8, 8)
            th = th + om * dtg
            for _ in range(10):
                ref = simulate(ref, 3.0 * tq[k], dtg / 10, gp, rtol=1e-13, atol=1e-15,
                               method="DOP853")
        e = np.abs(th - ref[:, 0])
        out[f"Pendulum-v1 (its ODE, dt 0.05, speed clip) vs its exact solution, {prog}"] = (
            float(np.median(e)), float(np.max(e)))
        out[f"  (rows that hit the 8 rad/s clip, {prog})"] = (float(clipped.mean()), float("nan"))
    return out


# ------------------------------------------------------------------------------------- report
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a smoke run with few repeats")
    ap.add_argument("--out", default=str(ROOT / "docs" / "benchmarks_pendulum.md"))
    args = ap.parse_args(argv)
    repeat = 2 if args.quick else 7
    n_steps = 300 if args.quick else 2000
    started = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    info = machine()
    t_all = time.perf_counter()

    costs = integrator_costs(50, repeat)
    for row in costs:
        print(f"{row[0]:45s} {row[1]:9.1f} us  max err {row[2]:.1e}", flush=True)
    thr = {B: batch_throughput(B, n_steps, max(2, repeat // 2)) for B in (50, 100)}
    gym_w = gym_throughput(5 * n_steps, max(2, repeat // 2), unwrapped=False)
    gym_u = gym_throughput(5 * n_steps, max(2, repeat // 2), unwrapped=True)
    for B, v in thr.items():
        print(f"PendulumSwingUpBatch({B}).step: {v:,.0f} pendulum-steps/s", flush=True)
    print(f"Pendulum-v1 (gym.make): {gym_w:,.0f} steps/s; unwrapped {gym_u:,.0f} steps/s",
          flush=True)
    acc = accuracy(10 if args.quick else 50, seed=0)
    for k, (med, mx) in acc.items():
        print(f"{k:80s} median {med:.1e}  max {mx:.1e}", flush=True)
    wall = time.perf_counter() - t_all

    ours_acc = max(v[1] for k, v in acc.items() if k.startswith("hkrl_edu"))
    euler_acc = min(v[0] for k, v in acc.items() if k.startswith("semi-implicit"))
    lines = [
        "## Pendulum: exact integrator against Pendulum-v1",
        "",
        f"- Date: {started}; wall time of the benchmark {wall:.0f} s.",
        f"- Machine: {info}.",
        f"- Command: `python benchmarks/bench_pendulum.py{' --quick' if args.quick else ''}`.",
        "- Timings are the best of several repeats (the machine is shared; the best run is the "
        "least disturbed one).",
        "",
        "### One 0.02 s control step of 50 pendulums (rtol 1e-10, atol 1e-12)",
        "",
        "| integrator | us per batched step | us per pendulum-step "
        "| max error vs 1e-13 reference |",
        "|---|---:|---:|---:|",
    ]
    for label, us, err in costs:
        lines.append(f"| {label} | {us:.0f} | {us / 50:.2f} | {err:.1e} |")
    lines += [
        "",
        "DOP853 takes the whole 0.02 s in one 12-stage step at this tolerance for the speeds of "
        "the "
        "task (|omega| up to about 20 rad/s); RK45 needs about three steps, and the implicit "
        "methods pay for Jacobians and Newton iterations that a non-stiff problem does not need. "
        "`simulate` runs the DOP853 tableau and controller per pendulum, element-wise, without the "
        "solve_ivp machinery: cheaper, and each pendulum's numbers do not depend on the batch "
        "(bitwise on this machine).",
        "",
        "### Throughput: pendulum-steps per second",
        "",
        "| what | pendulum-steps/s | ratio to Pendulum-v1 (gym.make) |",
        "|---|---:|---:|",
    ]
    for B, v in thr.items():
        lines.append(f"| `PendulumSwingUpBatch({B}).step` (exact, task bookkeeping included) | "
                     f"{v:,.0f} | {v / gym_w:.1f}x |")
    lines += [
        f"| `gym.make('Pendulum-v1').step` (semi-implicit Euler, wrappers) | {gym_w:,.0f} | 1.0x |",
        f"| `Pendulum-v1` unwrapped `.step` | {gym_u:,.0f} | {gym_u / gym_w:.1f}x |",
        "",
        f"Per control step of the batch: {1e6 * 50 / thr[50]:.0f} us at B = 50 and "
        f"{1e6 * 100 / thr[100]:.0f} us at B = 100 (a paper-scale batch, 400 trials x 1000 steps, "
        f"spends {400 * 1000 * 50 / thr[50] / 60:.1f} min of physics at B = 50).",
        "",
        "### Accuracy: |theta(20 s) - theta_ref(20 s)| in rad, 50 pendulums",
        "",
        "Reference: scipy `solve_ivp` DOP853 at rtol 1e-13, atol 1e-15, four chained pieces per "
        "0.02 s step (independent of the package's integrator). Start angles uniform in "
        "[-pi, pi], omega 0; 'free' is zero torque, 'random' a smooth random command "
        "(AR(1), correlation time 0.1 s) times u_max.",
        "",
        "| scheme, torque programme | median | max |",
        "|---|---:|---:|",
    ]
    for k, (med, mx) in acc.items():
        if k.startswith("  "):
            lines.append(f"| {k.strip()} | {med:.0%} | |")
        else:
            lines.append(f"| {k} | {med:.1e} | {mx:.1e} |")
    lines += [
        "",
        "The comparable pair is the package's integrator and Pendulum-v1's semi-implicit Euler "
        "scheme on the same dynamics and the same 0.02 s step: the exact integrator's worst error "
        f"({ours_acc:.0e} rad) is {np.log10(euler_acc / ours_acc):.0f} orders of magnitude below "
        f"Euler's median error ({euler_acc:.0e} rad). Pendulum-v1 itself is a different system "
        "(3 g / 2 l, g = 10, dt = 0.05 s, speeds clipped to 8 rad/s); its distance from the exact "
        "solution of its own ODE is given for the record.",
        "",
    ]
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text("\n".join(lines))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    sys.exit(main())
