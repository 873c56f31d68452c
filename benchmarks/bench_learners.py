"""Per-step cost of the learners, split by part, and the learners' overhead on the hexapod env.

    python benchmarks/bench_learners.py [--steps N] [--physics-hz 100 200 400] [--out docs/benchmarks_learners.md]
    python benchmarks/bench_learners.py --hexapod-only --runs 10 --physics-hz 100 200 400

1. Pendulum (Fig. 2): one vectorised batch of B = 50 experiments per controller, profiled with
   cProfile; the time per control step is split into the exact solver (pendulum.simulate), the
   NGnet (features, output), the learning rules (TD error, critic, actor; HK updates) and the rest.
2. Hexapod (Fig. 4): env.step alone against env.step + learner.step, measured side by side in the
   same process on the same trajectory length (the issue's target: the learner adds <= 15 %).
3. Fig. 2's ratio (``--fig2-ratio`` runs this part alone): the Fig. 2 loop
   (PendulumSwingUpBatch.step + Learner.step, B = 50) against the integration-only loop over the
   same steps (the env alone, replaying the commands the learner chose), interleaved, best of
   ``--repeats``, in wall and in CPU time (the CPU time of this process is the steadier figure on a
   loaded machine). The target: at most 2.0x.
"""

from __future__ import annotations

import argparse
import cProfile
import datetime
import platform
import pstats
import time
from pathlib import Path

import numpy as np

from hkrl_edu.experiments import HexapodConfig, PendulumConfig

GROUPS = {
    "solver (pendulum.simulate)": ("pendulum.py", "pendulum_batch.py", "_dop853.py"),
    "NGnet (Eq. 2)": ("ngnet.py",),
    "actor-critic rules (Eq. 1, 3, 11, 12, sigma)": ("actor_critic.py",),
    "homeokinetic probe (Eq. 5-10, dC, dC0, dD)": ("homeokinesis.py", "hk_controller.py",
                                                   "hk_params.py"),
    "coloured noise": ("noise.py",),
    "agents / loop": ("agents.py", "_streams.py", "fig2.py"),
}


def _pendulum_start(cfg, controller: str, B: int):
    """A batch of B pendulums and learners at their first trial, with its first command."""
    from hkrl_edu.pendulum_batch import PendulumSwingUpBatch

    env = PendulumSwingUpBatch(B, cfg.params())
    learner = cfg.learner(controller, B)
    rngs = [np.random.default_rng(i) for i in range(B)]
    learner.start_trial()
    u = learner.step(env.reset(rngs), np.zeros(B), learn=False, learn_probe=False)
    return env, learner, rngs, u


def _pendulum_loop(controller: str, B: int, steps: int):

    cfg = PendulumConfig()
    env, learner, rngs, u = _pendulum_start(cfg, controller, B)
    for _ in range(steps):
        obs, r, done, info = env.step(u)
        obs_new = env.reset(rngs, rows=done) if done.any() else None
        u = learner.step(obs, r, learn_probe=~info["penalised"], new_trial=done,
                         obs_new=obs_new)


def profile_pendulum(controller: str, B: int, steps: int):
    t0 = time.perf_counter()
    _pendulum_loop(controller, B, steps)
    wall = time.perf_counter() - t0
    prof = cProfile.Profile()
    prof.enable()
    _pendulum_loop(controller, B, steps)
    prof.disable()
    st = pstats.Stats(prof)
    total = sum(v[2] for v in st.stats.values())  # tottime sum
    split = {g: 0.0 for g in GROUPS}
    split["numpy / other"] = 0.0
    for (fname, _, _), v in st.stats.items():
        for g, keys in GROUPS.items():
            if any(fname.endswith(k) for k in keys):
                split[g] += v[2]
                break
        else:
            split["numpy / other"] += v[2]
    return wall / steps * 1e6, {g: 100 * t / total for g, t in split.items()}


def replay_pendulum(cfg, commands) -> tuple[float, float]:
    """The integration-only loop: a fresh batch of pendulums from the same start states as
    :func:`_pendulum_start`'s, stepped with ``commands`` (the done rows reset, no learner).
    Returns its wall and CPU time (s)."""
    from hkrl_edu.pendulum_batch import PendulumSwingUpBatch

    B = len(commands[0])
    env = PendulumSwingUpBatch(B, cfg.params())
    rngs = [np.random.default_rng(i) for i in range(B)]
    env.reset(rngs)
    w0, c0 = time.perf_counter(), time.process_time()
    for u in commands:
        _, _, done, _ = env.step(u)
        if done.any():
            env.reset(rngs, rows=done)
    return time.perf_counter() - w0, time.process_time() - c0


def fig2_ratio(controller: str, B: int = 50, steps: int = 2000, repeats: int = 3) -> dict:
    """Fig. 2's loop against the integration-only loop over the same steps, side by side.

    The Fig. 2 loop is the pendulum job's: env.step, the done rows reset, learner.step (its
    commands recorded); the integration-only loop steps a fresh env from the same start states
    with those commands (the same integrations and resets, no learner). Interleaved, ``repeats``
    times. Returns the best per-step times (us, wall and CPU) of both loops and their ratios.
    """
    cfg = PendulumConfig()
    best = {"full_wall": np.inf, "full_cpu": np.inf, "env_wall": np.inf, "env_cpu": np.inf}

    def clocks():
        return time.perf_counter(), time.process_time()

    for _ in range(repeats):
        env, learner, rngs, u = _pendulum_start(cfg, controller, B)
        commands = []
        w0, c0 = clocks()
        for _ in range(steps):
            commands.append(u)
            obs, r, done, info = env.step(u)
            obs_new = env.reset(rngs, rows=done) if done.any() else None
            u = learner.step(obs, r, learn_probe=~info["penalised"], new_trial=done,
                             obs_new=obs_new)
        w1, c1 = clocks()
        best["full_wall"] = min(best["full_wall"], w1 - w0)
        best["full_cpu"] = min(best["full_cpu"], c1 - c0)
        wall, cpu = replay_pendulum(cfg, commands)
        best["env_wall"] = min(best["env_wall"], wall)
        best["env_cpu"] = min(best["env_cpu"], cpu)
    out = {k: v / steps * 1e6 for k, v in best.items()}
    out["ratio_wall"] = best["full_wall"] / best["env_wall"]
    out["ratio_cpu"] = best["full_cpu"] / best["env_cpu"]
    return out


def fig2_ratio_lines(steps: int, repeats: int) -> list[str]:
    """The markdown table of :func:`fig2_ratio` for both controllers, with the load."""
    import os

    load0 = os.getloadavg()
    lines = ["| controller | Fig. 2 loop, wall / CPU (us per step) | integration-only loop, wall / "
             "CPU (us per step) | ratio, wall | ratio, CPU |", "|---|---|---|---|---|"]
    for c in ("rl", "hk"):
        m = fig2_ratio(c, 50, steps, repeats)
        lines.append(f"| {c} | {m['full_wall']:.0f} / {m['full_cpu']:.0f} | {m['env_wall']:.0f} / "
                     f"{m['env_cpu']:.0f} | {m['ratio_wall']:.2f}x | {m['ratio_cpu']:.2f}x |")
        print(lines[-1], flush=True)
    load1 = os.getloadavg()
    lines += ["", f"B = 50, {steps} control steps, best of {repeats}; load average (1/5/15 min) "
              f"{'/'.join(f'{v:.2f}' for v in load0)} before, "
              f"{'/'.join(f'{v:.2f}' for v in load1)} after, {os.cpu_count()} logical CPUs."]
    return lines


def hexapod_overhead(controller: str, steps: int, repeats: int = 3, runs: int = 1,
                     physics_hz: int | None = None):
    """``runs`` envs stepped with one batched learner of ``runs`` rows (one trial of
    :func:`~hkrl_edu.experiments.trial.run_trial`, at most ``steps`` steps), then the same envs
    alone replaying the same actions (so the physics does exactly the same work: its cost depends
    on the motion), interleaved, best of ``repeats``. Both timings include the resets. Times are
    per run and control step: wall (env, env + learner, overhead in %) and the same three in the
    CPU time of this process (PyBullet runs in it; the steadier figure on a loaded machine)."""
    from hkrl_edu.experiments.trial import run_trial

    kw = {} if physics_hz is None else {"physics_hz": physics_hz}
    cfg = HexapodConfig(**kw)
    seeds = [1 + i for i in range(runs)]
    env_only, env_learner, cpu_env, cpu_learner = [], [], [], []
    for _ in range(repeats):
        envs = [cfg.env() for _ in range(runs)]
        learner = cfg.learner(controller, runs)
        t, c = time.perf_counter(), time.process_time()
        actions = run_trial(envs, learner, seeds, record=("u",), max_steps=steps).records["u"]
        env_learner.append(time.perf_counter() - t)
        cpu_learner.append(time.process_time() - c)
        for env in envs:
            env.close()

        envs = [cfg.env() for _ in range(runs)]
        t, c = time.perf_counter(), time.process_time()
        for env, seed in zip(envs, seeds):
            env.reset(seed=seed)
        for a in actions:
            for i, env in enumerate(envs):
                env.step(a[i])
        env_only.append(time.perf_counter() - t)
        cpu_env.append(time.process_time() - c)
        for env in envs:
            env.close()
    n = len(actions) * runs
    out = []
    for env_t, full_t in ((env_only, env_learner), (cpu_env, cpu_learner)):
        a, b = min(env_t), min(full_t)
        out += [a / n * 1e6, b / n * 1e6, 100 * (b - a) / a]
    return tuple(out)


def hexapod_lines(controllers, runs, steps: int, physics_hz, repeats: int = 3) -> list[str]:
    """The markdown table of :func:`hexapod_overhead` at each physics rate, with the load."""
    import os

    lines = ["| controller | physics (Hz) | runs per batch R | env.step, wall / CPU (us) | "
             "env.step + learner.step, wall / CPU (us) | learner overhead, wall | "
             "learner overhead, CPU | load (1 min) |", "|---|---|---|---|---|---|---|---|"]
    for hz in physics_hz:
        for c in controllers:
            for R in runs:
                aw, bw, pw, ac, bc, pc = hexapod_overhead(c, steps, repeats, runs=R, physics_hz=hz)
                lines.append(f"| {c} | {hz} | {R} | {aw:.0f} / {ac:.0f} | {bw:.0f} / {bc:.0f} | "
                             f"{pw:+.1f} % | {pc:+.1f} % | {os.getloadavg()[0]:.2f} |")
                print(lines[-1], flush=True)
    return lines


def _cpu_model() -> str:
    """The CPU's model name (``lscpu``'s "Model name", from /proc/cpuinfo), else the machine."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000, help="pendulum control steps per profile")
    ap.add_argument("--hex-steps", type=int, default=1000,
                    help="hexapod control steps per repeat (at most one trial: 1000 at 20 s, 50 Hz)")
    ap.add_argument("--runs", type=int, nargs="+", default=[1, 5, 10],
                    help="hexapod runs per batched learner")
    ap.add_argument("--out", type=Path, default=Path("docs/benchmarks_learners.md"))
    ap.add_argument("--repeats", type=int, default=3, help="repeats of the Fig. 2 ratio (best kept)")
    ap.add_argument("--fig2-ratio", action="store_true",
                    help="only Fig. 2's ratio to the integration-only loop: print its table")
    ap.add_argument("--physics-hz", type=int, nargs="+", default=[HexapodConfig().physics_hz],
                    help="hexapod physics rates to measure the overhead at (default: the config's)")
    ap.add_argument("--hexapod-only", action="store_true",
                    help="only the hexapod overhead table (--runs, --physics-hz): print it")
    ap.add_argument("--controllers", nargs="+", default=["rl", "hk"], choices=["rl", "hk"],
                    help="controllers of the hexapod table")
    ap.add_argument("--append", action="store_true",
                    help="with --fig2-ratio or --hexapod-only: append the table to --out as a dated "
                         "section (command, CPU model, load) instead of only printing it")
    args = ap.parse_args(argv)
    if args.fig2_ratio or args.hexapod_only:
        import os
        import sys

        load0 = os.getloadavg()
        if args.fig2_ratio:
            part = fig2_ratio_lines(args.steps, args.repeats)
        else:
            part = hexapod_lines(args.controllers, args.runs, args.hex_steps, args.physics_hz)
        print("\n".join(part))
        if args.append:
            cmd = " ".join(["python benchmarks/bench_learners.py"] + sys.argv[1:])
            head = [f"## {datetime.date.today()}, {_cpu_model()}, {os.cpu_count()} CPUs: `{cmd}`", "",
                    f"Load average (1/5/15 min) {'/'.join(f'{v:.2f}' for v in load0)} at the start, "
                    f"{'/'.join(f'{v:.2f}' for v in os.getloadavg())} at the end.", ""]
            with args.out.open("a") as f:
                f.write("\n" + "\n".join(head + part) + "\n")
            print(f"appended to {args.out}")
        return
    import os

    load0 = os.getloadavg()[0]
    lines = [f"## Learners: per-step cost ({datetime.date.today()}, {_cpu_model()}, "
             f"{os.cpu_count()} CPUs, `python benchmarks/bench_learners.py --steps {args.steps} "
             f"--hex-steps {args.hex_steps} --runs {' '.join(map(str, args.runs))} --physics-hz "
             f"{' '.join(map(str, args.physics_hz))}`)", "", "LOAD_LINE", ""]
    lines += ["### Pendulum, B = 50 experiments per batch (one process)", "",
              "| controller | us per control step (whole batch) | " + " | ".join(GROUPS) + " | numpy / other |",
              "|---|---|" + "---|" * (len(GROUPS) + 1)]
    for c in ("rl", "hk"):
        us, split = profile_pendulum(c, 50, args.steps)
        lines.append(f"| {c} | {us:.0f} | " + " | ".join(f"{split[g]:.0f} %" for g in GROUPS)
                     + f" | {split['numpy / other']:.0f} % |")
        print(lines[-1], flush=True)
    lines += ["", "Shares are of the profiled time (cProfile tottime, which inflates Python-level "
              "overhead); the wall column is measured without the profiler.", ""]
    lines += ["### Hexapod: env alone (replaying the learner's actions) vs env + learner, side by side (best of 3)", "",
              "Per run and control step; R runs share one batched learner (one PyBullet client "
              f"per run); the default physics rate is {HexapodConfig().physics_hz} Hz. Wall and "
              "CPU time of the process (PyBullet runs in it); the load average (1 min) after each "
              "row.", ""]
    lines += hexapod_lines(args.controllers, args.runs, args.hex_steps, args.physics_hz)
    lines += ["", "### Fig. 2: the loop against the integration-only loop over the same steps", ""]
    lines += fig2_ratio_lines(args.steps, args.repeats)
    lines[2] = (f"Load average at start {load0:.2f}, at end {os.getloadavg()[0]:.2f} (a load above "
                "the 2 CPUs means the timings include waiting for a core; the side-by-side ratios "
                "are more robust than the absolute times).")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
