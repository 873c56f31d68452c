"""Anatomy of learned hexapod policies: what the probe does to the commands, and the gait it makes.

    python analysis/probe_anatomy.py results/variants/hexapod/3runs_200hz/parts/hk_0.ckpt results/variants/hexapod/3runs_200hz/parts/rl_0.ckpt \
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

The trials run through :func:`hkrl_edu.experiments.trial.run_trial` and the metrics are
``gait_anatomy.py`` beside it (``anatomy``, ``gait_metrics``, ``controller_stats``); this
script parses its arguments and writes the table.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from gait_anatomy import (
    ANATOMY_COLUMNS,
    anatomy,
    controller_stats,
    load_learner,
    tripod_anatomy,
)

from hkrl_edu.experiments import HexapodConfig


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
    lines = ["| checkpoint | eps_C | trials learned | " + " | ".join(ANATOMY_COLUMNS) + " |",
             "|---|---|---|" + "---|" * len(ANATOMY_COLUMNS)]
    if args.tripod:
        stats = tripod_anatomy(HexapodConfig(), args.trials)
        cells = [f"{stats[c]:.3g}" if c in stats else "" for c in ANATOMY_COLUMNS]
        lines.append("| scripted tripod gait, 1 Hz | - | - | " + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    for ckpt in args.ckpts:
        cfg, controller, learner, done = load_learner(ckpt)
        stats = anatomy(cfg, learner, args.trials, learn=not args.frozen)
        if controller == "hk":
            stats.update(controller_stats(learner))
        eps = cfg.hk.eps_C if controller == "hk" else "-"
        cells = [f"{stats[c]:.3g}" if c in stats else "" for c in ANATOMY_COLUMNS]
        lines.append(f"| {ckpt.parent.parent.name}/{ckpt.stem} | {eps} | {done} | "
                     + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        mode = "frozen learners" if args.frozen else "learners learning as in training"
        args.out.write_text(f"{mode}, {args.trials} evaluation trials each "
                            f"(`python analysis/probe_anatomy.py ...`; columns: see the script's "
                            f"docstring).\n\n{text}")


if __name__ == "__main__":
    main()
