"""What the learned gaits of a finished Fig. 4 run do: walk, shuffle or turn, in numbers.

    python analysis/describe_motions.py results/fig4 [--seconds 20]

For the best, median and worst run of each controller (ranked by the mean speed over the last 200
trials, as the GIFs are), the run's last checkpoint plays one trial under the policy of training
with learning off, from the reset of the run's next trial (as ``hkrl-edu video hexapod
--checkpoint`` does). Per run it prints a markdown row: the trial's mean speed (Fig. 4's measure),
the net displacement and the path length of the thorax in the x-y plane (each per second), their
ratio (1 = a straight line), the net change of heading, and a word for the motion:

* **walk**: straightness >= 0.5 and net speed >= 0.03 m/s;
* **turn**: the heading changes by more than 90 degrees over the trial;
* **shuffle**: anything else (the thorax moves, but gets nowhere in particular).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from fig4_reports import showcase_runs

from hkrl_edu.experiments.fig4 import trial_seed
from hkrl_edu.experiments.reports import run_checkpoint
from hkrl_edu.experiments.video import _learner, _row, checkpoint_policy, load_checkpoint
from hkrl_edu.hexapod import p


def motion(checkpoint: Path, run: int, seconds: float) -> dict:
    cfg, controller, rows = load_checkpoint(checkpoint, "hexapod")
    run, row = _row(rows, run, "run", checkpoint)
    act = checkpoint_policy(_learner(cfg, controller, run, row), "training")
    from hkrl_edu.hexapod import HexapodEnv

    env = HexapodEnv(physics_hz=cfg.physics_hz, control_hz=cfg.control_hz,
                     trial_duration=seconds, knee_c=cfg.knee_c)
    try:
        obs, info = env.reset(seed=trial_seed(cfg.seed, run, row["trial"]))
        pos = [np.array(info["base_pos"][:2])]
        yaw = [p.getEulerFromQuaternion(env.base_orientation)[2]]
        speed = None
        for _ in range(int(round(seconds * env.control_hz))):
            obs, _, _, truncated, info = env.step(act(obs))
            pos.append(np.array(info["base_pos"][:2]))
            yaw.append(p.getEulerFromQuaternion(env.base_orientation)[2])
            speed = info.get("mean_speed", speed)
    finally:
        env.close()
    pos = np.array(pos)
    path = float(np.linalg.norm(np.diff(pos, axis=0), axis=1).sum())
    net = float(np.linalg.norm(pos[-1] - pos[0]))
    turn = float(np.degrees(np.unwrap(np.array(yaw))[-1] - yaw[0]))
    straight = net / path if path > 0 else 0.0
    if abs(turn) > 90:
        word = "turn"
    elif straight >= 0.5 and net / seconds >= 0.03:
        word = "walk"
    else:
        word = "shuffle"
    return {"trial": row["trial"], "speed": speed, "net": net / seconds, "path": path / seconds,
            "straight": straight, "turn": turn, "word": word}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="results folder of a finished hexapod run")
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds (default 20)")
    args = ap.parse_args(argv)
    summary = json.loads((args.out / "hexapod.json").read_text())["summary"]
    print("| controller | rank | run | window mean (m/s) | this trial's mean speed (m/s) | net "
          "(m/s) | path (m/s) | net / path | heading change (deg) | motion |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for c in ("rl", "hk"):
        window = list(summary[c]["windows"])[-1]
        per_run = summary[c]["windows"][window]["per_run"]
        for rank, run in showcase_runs(per_run).items():
            m = motion(run_checkpoint(args.out, c, run), run, args.seconds)
            print(f"| {c} | {rank} | {run} | {per_run[run]:.4f} | {m['speed']:.4f} | "
                  f"{m['net']:.4f} | {m['path']:.4f} | {m['straight']:.2f} | {m['turn']:+.0f} | "
                  f"{m['word']} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
