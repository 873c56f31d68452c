"""Does the explicit knee damper chatter at the physics step? 100 Hz against 200 Hz.

    python benchmarks/bench_knee_chatter.py [--seeds 5]   # writes a section of docs/benchmarks_hexapod.md

The knee torque tau = -k (q - q0) - c qdot is computed from the state after the previous physics
step (hkrl_edu.hexapod_world). On an isolated tibia one step multiplies the knee's velocity by
about 1 - c dt / I: positive at 200 Hz (c dt / I = 0.61), negative at 100 Hz (1.23), and in the
robot the knee sees a smaller inertia still (docs/benchmarks_hexapod.md, "Where the knee
spring-damper really explodes"). A negative factor flips the velocity's sign every step: the knee
chatters at half the physics rate, which no stability check sees. This measures it in 20 s trials
of random commands (U[-1, 1] per control step) and of the tripod gait, per physics step (the
lag-1 correlation of knee velocity, the fraction of steps whose sign flips, its RMS) and at the
learners' 50 Hz (the lag-1 correlation and RMS of the hip velocities they observe, the speed).
Behaviour only: nothing here is timed.
"""

from __future__ import annotations

import argparse
import datetime as _dt
from pathlib import Path

import numpy as np
from bench_hexapod import RecordingEnv, _actions, lag1, machine, splice_section

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "benchmarks_hexapod.md"
HEADING = "## Knee chatter: the explicit damper at 100 Hz and 200 Hz"
SETTINGS = (("200 Hz, c 0.02", dict(physics_hz=200)), ("100 Hz, c 0.02", dict(physics_hz=100)),
            ("100 Hz, c 0.01", dict(physics_hz=100, knee_c=0.01)))


def chatter(kind: str, seed: int, **env_kw) -> dict:
    env = RecordingEnv(**env_kw)
    try:
        env.reset(seed=seed)
        env.knee_v = []
        hip_v, speed = [], None
        for a in _actions(kind, env.trial_steps, env.control_dt, seed):
            obs, _, _, truncated, info = env.step(a)
            hip_v.append(obs[12:].astype(float))
            if truncated:
                speed = info["mean_speed"]
        v, h = np.array(env.knee_v), np.array(hip_v)
    finally:
        env.close()
    return {"knee_lag1": lag1(v), "knee_flips": float((np.sign(v[1:]) != np.sign(v[:-1])).mean()),
            "knee_rms": float(np.sqrt((v ** 2).mean())), "hip_lag1": lag1(h),
            "hip_rms": float(np.sqrt((h ** 2).mean())), "speed": speed}


def table(seeds: int) -> list[str]:
    cols = [("knee_lag1", "knee velocity lag-1 corr. (physics step)", "{:+.2f}"),
            ("knee_flips", "knee velocity sign flips per physics step", "{:.2f}"),
            ("knee_rms", "knee speed RMS (rad/s)", "{:.2f}"),
            ("hip_lag1", "observed hip velocity lag-1 corr. (50 Hz)", "{:+.3f}"),
            ("hip_rms", "observed hip speed RMS (rad/s)", "{:.2f}"),
            ("speed", "trial mean speed (m/s)", "{:.4f}")]
    lines = ["| workload | setting | " + " | ".join(c[1] for c in cols) + " |",
             "|---|---|" + "---|" * len(cols)]
    for kind, n in (("random", seeds), ("gait", 1)):
        for name, kw in SETTINGS:
            res = [chatter(kind, s, **kw) for s in range(n)]
            cells = [fmt.format(np.mean([r[key] for r in res])) for key, _, fmt in cols]
            label = f"random U[-1,1], seeds 0-{n - 1}" if kind == "random" else "tripod 1 Hz"
            lines.append(f"| {label} | {name} | " + " | ".join(cells) + " |")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5, help="random-command trials per setting")
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args(argv)
    section = [HEADING, "",
               f"- date: {_dt.datetime.now():%Y-%m-%d %H:%M}", f"- machine: {machine()}",
               "- command: `python benchmarks/bench_knee_chatter.py`", "",
               "Means over the trials (20 s each, reset(seed=s)); the env's defaults otherwise "
               "(k 1.0, 50 solver iterations, 50 Hz control).", ""] + table(args.seeds)
    print("\n".join(section))
    if not args.no_write:
        DOC.write_text(splice_section(DOC, HEADING, section))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
