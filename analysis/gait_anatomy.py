"""The anatomy of a learned gait: what the probe does to the commands and the gait it makes.

A library of ``probe_anatomy.py`` beside it: :func:`gait_metrics` of one trial's records,
:func:`controller_stats` of a homeokinetic controller, :func:`anatomy` of a learner over
evaluation trials and :func:`tripod_anatomy` of the scripted gait (the columns
:data:`ANATOMY_COLUMNS`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hkrl_edu.experiments import checkpoint_rows
from hkrl_edu.experiments.fig4 import HexapodConfig, trial_seed
from hkrl_edu.experiments.trial import run_trial

__all__ = ["ANATOMY_COLUMNS", "EVAL_RUN", "load_learner", "gait_metrics", "controller_stats",
           "anatomy", "tripod_anatomy"]


#: The columns of :func:`anatomy` (and :func:`controller_stats` for hk); see probe_anatomy.py.
ANATOMY_COLUMNS = ("speed", "sigma", "rms_A", "rms_probe", "sat_n", "sat_u", "rms_du", "f_swing",
                   "lift_up", "amp_swing", "coherence", "tripod", "C_diag", "C_off", "rho_CD")

#: A run index no experiment uses: evaluation reset states differ from training's.
EVAL_RUN = 10_000


def load_learner(ckpt):
    """The learner of the first run in the Fig. 4 checkpoint ``OUT/parts/<job>.ckpt``.

    Returns ``(cfg, controller, learner, trials learned)``; the configuration is the folder's
    ``hexapod.config.json``.
    """
    ckpt = Path(ckpt)
    cfg = HexapodConfig.from_dict(json.loads((ckpt.parent.parent / "hexapod.config.json").read_text()))
    controller = ckpt.stem.split("_", 1)[0]
    _, row = next(iter(checkpoint_rows(ckpt).items()))
    learner = cfg.learner(controller)
    learner.set_state(row["learner"])
    return cfg, controller, learner, row["trial"]


def _corr(a, b) -> float:
    a, b = a - a.mean(), b - b.mean()
    den = np.sqrt((a * a).sum() * (b * b).sum())
    return float((a * b).sum() / den) if den > 0 else 0.0


def gait_metrics(A, P, S, U, TH, OM, speed, hz) -> dict:
    """The anatomy of one trial from its per-step records.

    Parameters
    ----------
    A, P, U : ndarray (steps, 12)
        Actor output, probe and command (normalised) of each step.
    S : ndarray (steps,)
        Probe strength sigma.
    TH, OM : ndarray (steps, 12)
        Joint angles and angular velocities (rad, rad/s), in the env's axis order (lift, swing
        of L1, L2, L3, R1, R2, R3).
    speed : float
        The trial's mean speed (m/s).
    hz : float
        Control rate (Hz).

    Returns
    -------
    dict
        speed; sigma (mean); rms_A and rms_probe (of A and of sigma P); sat_n and sat_u (fraction
        of |P|, |U| > 0.9); rms_du (1/s); f_swing (Hz, the swing angles' FFT peak, mean over
        legs); lift_up (mean lift over its limit); amp_swing (swing std over its limit);
        coherence (mean over legs of |corr(lift, swing velocity)|); tripod (mean swing
        correlation within the tripods L1 R2 L3 / R1 L2 R3 minus that between them: 2 for an
        alternating tripod, 0 for no pattern).
    """
    from hkrl_edu.hexapod import AXIS_LIMITS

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


def controller_stats(learner) -> dict:
    """The homeokinetic controller of row 0: mean diagonal of C, mean |off-diagonal|, and the
    spectral radius of R = C D."""
    C, D = learner.hk.C[0], learner.hk.D[0]
    off = C[~np.eye(C.shape[0], dtype=bool)]
    return {"C_diag": float(np.diag(C).mean()), "C_off": float(np.abs(off).mean()),
            "rho_CD": float(np.max(np.abs(np.linalg.eigvals(C @ D))))}


def _mean_rows(rows: list[dict]) -> dict:
    return {key: float(np.mean([r[key] for r in rows])) for key in rows[0]}


def anatomy(cfg: HexapodConfig, learner, trials: int, learn: bool = True) -> dict:
    """:func:`gait_metrics` of ``learner`` (one row) over ``trials`` evaluation trials, averaged.

    Trial k starts from ``trial_seed(cfg.seed, EVAL_RUN, k)`` (the same for every learner, none
    of the training's); the learner learns as in training, or nothing with ``learn=False``.
    """
    env = cfg.env()
    rows = []
    try:
        for k in range(trials):
            res = run_trial([env], learner, [trial_seed(cfg.seed, EVAL_RUN, k)], learn=learn,
                            record=("actor", "probe", "sigma", "u", "obs"))
            r = {name: v[:, 0] for name, v in res.records.items()}
            rows.append(gait_metrics(r["actor"], r["probe"], r["sigma"], r["u"],
                                     r["obs"][:, :12], r["obs"][:, 12:24], float(res.speed[0]),
                                     cfg.control_hz))
    finally:
        env.close()
    return _mean_rows(rows)


def tripod_anatomy(cfg: HexapodConfig, trials: int, frequency: float = 1.0) -> dict:
    """:func:`gait_metrics` of the scripted tripod gait (a reference that walks: tripod ~2)."""
    from hkrl_edu.hexapod import tripod_gait

    env = cfg.env()
    rows = []
    try:
        for k in range(trials):
            env.reset(seed=trial_seed(cfg.seed, EVAL_RUN, k))
            U, TH, OM = [], [], []
            truncated, step = False, 0
            while not truncated:
                u = tripod_gait(step / cfg.control_hz, frequency)
                o, _, _, truncated, info = env.step(u)
                U.append(u)
                TH.append(o[:12])
                OM.append(o[12:24])
                step += 1
            U = np.array(U)
            rows.append(gait_metrics(U, np.zeros_like(U), np.zeros(len(U)), U, np.array(TH),
                                     np.array(OM), info["mean_speed"], cfg.control_hz))
    finally:
        env.close()
    return _mean_rows(rows)
