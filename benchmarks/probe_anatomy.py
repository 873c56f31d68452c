"""Anatomy of learned hexapod policies: what the probe does to the commands, and the gait it makes.

    python benchmarks/probe_anatomy.py results/variants/hexapod/3runs_200hz/parts/hk_0.ckpt results/variants/hexapod/3runs_200hz/parts/rl_0.ckpt \
        [--trials 3] [--out docs/probe_anatomy.md]

For each checkpoint of a Fig. 4 job (the folder's ``hexapod.config.json`` gives its configuration)
the learner is restored and driven for ``--trials`` evaluation trials from the same reset states
(seeds independent of the training trials, the same for every checkpoint), learning as in
training (the homeokinetic probe's behaviour *is* its learning dynamics: frozen, C and D give
another motion), or with ``--frozen`` with all learning off. Reported per checkpoint, averaged
over the trials:

* speed: the trial's mean x-y speed (m/s), the quantity of Fig. 4;
* sigma: mean probe strength (Eq. sigma) and the value V it comes from;
* |A|, |sigma n|: root mean square of the actor output and of the probe term of the command
  (Eq. 1 / Eq. 5), i.e. which of the two shapes the command;
* sat(n), sat(u): fraction of probe values |n| > 0.9 (for hk: a saturated tanh) and of commands
  |u| > 0.9;
* rms_du: root mean square rate of change of the commands (1/s), a measure of how much they
  shake (vibration, as opposed to slow posture changes);
* f_swing: the dominant frequency (Hz) of the swing axes (mean over legs, FFT peak of the angle);
* lift_up: mean lift angle over its limit (+1: every foot held up, -1: pressed down), the posture;
* amp_swing: standard deviation of the swing angles over the joint limit;
* corr(lift, swing'): per leg, the correlation of the lift angle with the swing velocity (a
  stepping cycle lifts the foot while it swings one way, so |corr| near 1 means a coherent cycle),
  mean of |corr| over legs;
* tripod: mean correlation of swing angles within the tripods (L1, R2, L3 / R1, L2, R3) minus the
  mean between them (2 for a perfect alternating tripod, 0 for no pattern);
* for hk also the controller: mean diagonal of C, mean |off-diagonal|, spectral radius of R = C D.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hkrl_edu.experiments import HexapodConfig, checkpoint_rows, trial_seed
from hkrl_edu.hexapod import AXIS_LIMITS, tripod_gait

EVAL_RUN = 10_000  # a run index no experiment uses: evaluation reset states differ from training's


def load(ckpt: Path):
    cfg_path = ckpt.parent.parent / "hexapod.config.json"
    fields = json.loads(cfg_path.read_text())
    fields["controllers"] = tuple(fields["controllers"])
    cfg = HexapodConfig(**fields)
    controller = ckpt.stem.split("_", 1)[0]
    run, row = next(iter(checkpoint_rows(ckpt).items()))  # the first run of the job
    learner = cfg.learner(controller)
    learner.set_state(row["learner"])
    return cfg, controller, learner, row["trial"]


def evaluate(cfg, learner, trials: int, seed: int = 0, learn: bool = True):
    env = cfg.env()
    rows = []
    try:
        for k in range(trials):
            obs, _ = env.reset(seed=trial_seed(cfg.seed, EVAL_RUN, k))
            obs = obs.astype(float)[None]
            learner.start_trial()
            u = learner.step(obs, np.zeros(1), learn=False, learn_probe=False)
            A, P, S, U, TH, OM = [], [], [], [], [], []
            truncated = False
            while not truncated:
                ac = learner.ac
                A.append(ac.actor(ac.b_prev)[0])
                P.append(ac.p_prev[0])
                S.append(float(ac.sigma(ac.V_prev)[0]))
                U.append(u[0])
                o, r, _, truncated, info = env.step(u[0])
                obs = o.astype(float)[None]
                TH.append(obs[0, :12])
                OM.append(obs[0, 12:24])
                u = learner.step(obs, np.array([r]), learn=learn, learn_probe=learn)
            rows.append(_metrics(np.array(A), np.array(P), np.array(S), np.array(U), np.array(TH),
                                 np.array(OM), info["mean_speed"], cfg.control_hz))
    finally:
        env.close()
    return {key: float(np.mean([r[key] for r in rows])) for key in rows[0]}


def evaluate_tripod(cfg, trials: int, frequency: float = 1.0):
    """The same metrics for the scripted tripod gait (a reference that walks: tripod index ~2)."""
    env = cfg.env()
    rows = []
    try:
        for k in range(trials):
            obs, _ = env.reset(seed=trial_seed(cfg.seed, EVAL_RUN, k))
            U, TH, OM = [], [], []
            truncated, step = False, 0
            while not truncated:
                u = tripod_gait(step / cfg.control_hz, frequency)
                o, r, _, truncated, info = env.step(u)
                U.append(u)
                TH.append(o[:12])
                OM.append(o[12:24])
                step += 1
            U = np.array(U)
            rows.append(_metrics(U, np.zeros_like(U), np.zeros(len(U)), U, np.array(TH),
                                 np.array(OM), info["mean_speed"], cfg.control_hz))
    finally:
        env.close()
    return {key: float(np.mean([r[key] for r in rows])) for key in rows[0]}


def _corr(a, b):
    a, b = a - a.mean(), b - b.mean()
    den = np.sqrt((a * a).sum() * (b * b).sum())
    return float((a * b).sum() / den) if den > 0 else 0.0


def _metrics(A, P, S, U, TH, OM, speed, hz):
    probe_term = S[:, None] * P
    lift, swing = TH[:, 0::2], TH[:, 1::2]
    swing_vel = OM[:, 1::2]
    spec = np.abs(np.fft.rfft(swing - swing.mean(0), axis=0)) ** 2
    freqs = np.fft.rfftfreq(len(swing), d=1.0 / hz)
    f_peak = freqs[1:][np.argmax(spec[1:], axis=0)]
    coherence = [abs(_corr(lift[:, leg], swing_vel[:, leg])) for leg in range(6)]
    # LEGS order L1 L2 L3 R1 R2 R3; tripods A = L1 R2 L3 (0, 4, 2), B = R1 L2 R3 (3, 1, 5)
    groups = ((0, 4, 2), (3, 1, 5))
    within = [_corr(swing[:, i], swing[:, j]) for g in groups for i in g for j in g if i < j]
    between = [_corr(swing[:, i], swing[:, j]) for i in groups[0] for j in groups[1]]
    return {
        "speed": speed, "sigma": S.mean(), "rms_A": np.sqrt((A * A).mean()),
        "rms_probe": np.sqrt((probe_term ** 2).mean()),
        "sat_n": (np.abs(P) > 0.9).mean(), "sat_u": (np.abs(U) > 0.9).mean(),
        "rms_du": np.sqrt((np.diff(U, axis=0) ** 2).mean()) * hz,
        "f_swing": f_peak.mean(), "lift_up": (lift.mean(0) / AXIS_LIMITS[0::2]).mean(),
        "amp_swing": (swing.std(0) / AXIS_LIMITS[1::2]).mean(),
        "coherence": float(np.mean(coherence)), "tripod": float(np.mean(within) - np.mean(between)),
    }


def controller_stats(learner):
    hk = learner.hk
    C, D = hk.C[0], hk.D[0]
    off = C[~np.eye(C.shape[0], dtype=bool)]
    return {"C_diag": float(np.diag(C).mean()), "C_off": float(np.abs(off).mean()),
            "rho_CD": float(np.max(np.abs(np.linalg.eigvals(C @ D))))}


COLUMNS = ("speed", "sigma", "rms_A", "rms_probe", "sat_n", "sat_u", "rms_du", "f_swing", "lift_up",
           "amp_swing", "coherence", "tripod", "C_diag", "C_off", "rho_CD")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ckpts", nargs="*", type=Path, help="checkpoints OUT/parts/<job>.ckpt")
    ap.add_argument("--trials", type=int, default=3, help="evaluation trials per checkpoint")
    ap.add_argument("--tripod", action="store_true",
                    help="add the scripted tripod gait as a reference row")
    ap.add_argument("--frozen", action="store_true", help="no learning during the evaluation")
    ap.add_argument("--out", type=Path, help="also write the markdown table here")
    args = ap.parse_args(argv)
    if args.trials < 1:
        ap.error(f"--trials must be >= 1, got {args.trials}")
    lines = ["| checkpoint | eps_C | trials learned | " + " | ".join(COLUMNS) + " |",
             "|---|---|---|" + "---|" * len(COLUMNS)]
    if args.tripod:
        stats = evaluate_tripod(HexapodConfig(), args.trials)
        cells = [f"{stats[c]:.3g}" if c in stats else "" for c in COLUMNS]
        lines.append("| scripted tripod gait, 1 Hz | - | - | " + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    for ckpt in args.ckpts:
        cfg, controller, learner, done = load(ckpt)
        stats = evaluate(cfg, learner, args.trials, learn=not args.frozen)
        if controller == "hk":
            stats.update(controller_stats(learner))
        eps = cfg.eps_C if controller == "hk" else "-"
        cells = [f"{stats[c]:.3g}" if c in stats else "" for c in COLUMNS]
        lines.append(f"| {ckpt.parent.parent.name}/{ckpt.stem} | {eps} | {done} | "
                     + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        mode = "frozen learners" if args.frozen else "learners learning as in training"
        args.out.write_text(f"{mode}, {args.trials} evaluation trials each "
                            f"(`python benchmarks/probe_anatomy.py ...`; columns: see the script's "
                            f"docstring).\n\n{text}")


if __name__ == "__main__":
    main()
