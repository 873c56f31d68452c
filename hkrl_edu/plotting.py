"""Figures of the paper (Fig. 1, 2, 4) and small plotting helpers, so notebooks stay thin.

Everything draws on the Agg backend when no display is set (scripts, tests, CI).
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

if not os.environ.get("DISPLAY") and "MPLBACKEND" not in os.environ:
    import matplotlib

    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

__all__ = ["COLORS", "LABELS", "plot_pendulum", "plot_hexapod", "plot_learning_curve",
           "sensorimotor_loop"]

#: Colours as in the paper: RL green, the combined controller red.
COLORS = {"rl": "tab:green", "hk": "tab:red"}
LABELS = {"rl": "RL (coloured-noise probe)", "hk": "RL + homeokinetic probe"}


def _binned(arr: np.ndarray, every: int):
    """Mean over experiments of trial blocks of ``every`` trials; error = sd over experiments."""
    n_exp, T = arr.shape
    nb = T // every
    if nb == 0:
        return np.arange(1, T + 1), np.nanmean(arr, 0), np.nanstd(arr, 0)
    # NaN marks trials a run has not reached yet (a run in progress): averaged over the others
    blocks = arr[:, : nb * every].reshape(n_exp, nb, every).mean(-1)
    x = (np.arange(nb) + 1) * every
    n = np.sum(~np.isnan(blocks), axis=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(blocks, axis=0)  # NaN (not drawn) where no run has the block yet
        sd = np.nanstd(blocks, axis=0, ddof=1) if n_exp > 1 else np.zeros(nb)
    return x, mean, np.where(n > 1, sd, 0.0)


def plot_learning_curve(ax, data: dict, every: int, ylabel: str, *, steps_axis=None):
    """Mean per block of trials with error bars over experiments/runs, one trace per controller."""
    for c, arr in data.items():
        x, m, sd = _binned(arr, every)
        ax.errorbar(x, m, yerr=sd, color=COLORS.get(c), label=LABELS.get(c, c), marker="o",
                    ms=3, capsize=2, lw=1.2)
    ax.set_xlabel("Trial")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)


def _finish(fig, ax, ylabel: str, path):
    """Label the right-hand panel, lay out, and save (and close) the figure if ``path`` is given."""
    ax.set_xlabel("Trial")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig


def plot_pendulum(data: dict, path=None, cfg=None, every: int | None = None):
    """Fig. 2: mean t_up per trial (points every 20 trials, error bars = sd over experiments), and
    the fraction of successful trials (t_up > 10 s, Doya's criterion)."""
    T = data[next(iter(data))].shape[1]
    every = every or (20 if T >= 40 else max(1, T // 10))
    success = getattr(cfg, "success_t_up", 10.0)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    plot_learning_curve(a1, data, every, "time up, t_up (s)")
    sec = a1.secondary_yaxis("right", functions=(lambda s: s * 100, lambda k: k / 100))
    sec.set_ylabel("10 ms steps (the paper's 'Time up' unit, probably)")
    n_exp = {c: a.shape[0] for c, a in data.items()}
    a1.set_title(f"Fig. 2: swing-up, mean over {max(n_exp.values())} experiments")
    for c, arr in data.items():
        x, m, _ = _binned((arr > success).astype(float), every)
        a2.plot(x, m, color=COLORS.get(c), marker="o", ms=3, label=LABELS.get(c, c))
    a2.set_ylim(-0.02, 1.02)
    return _finish(fig, a2, f"fraction of trials with t_up > {success:g} s", path)


def plot_hexapod(data: dict, path=None, every: int | None = None, window: int = 50):
    """Fig. 4: average speed per trial (points every 200 trials, error bars over runs) and a
    moving average of the per-trial mean over runs (thick) and of each run (thin): with three
    runs the spread between runs says more than an error bar."""
    T = data[next(iter(data))].shape[1]
    every = every or (200 if T >= 400 else max(1, T // 10))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    plot_learning_curve(a1, data, every, "mean speed per trial (m/s)")
    a1.set_title("Fig. 4: hexapod, mean +- s.d. over runs")
    for c, arr in data.items():
        with warnings.catch_warnings():  # trials no run has reached yet are NaN
            warnings.simplefilter("ignore", RuntimeWarning)
            m = np.nanmean(arr, 0)
        m = m[~np.isnan(m)]
        T = len(m)
        w = max(1, min(window, T))
        ma = np.convolve(m, np.ones(w) / w, mode="valid")
        a2.plot(np.arange(w, T + 1), ma, color=COLORS.get(c), lw=2, label=LABELS.get(c, c))
        if arr.shape[0] > 1:
            for row in arr:
                row = row[~np.isnan(row)]
                if len(row) >= w:
                    a2.plot(np.arange(w, len(row) + 1), np.convolve(row, np.ones(w) / w, "valid"),
                            color=COLORS.get(c), lw=0.6, alpha=0.6)
    return _finish(fig, a2, f"moving average over {window} trials (m/s); thin: each run", path)


def sensorimotor_loop(ax=None):
    """Fig. 1: the sensorimotor loop of the combined controller, drawn with boxes and arrows."""
    if ax is None:
        _, ax = plt.subplots(figsize=(8, 4))
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 6)
    ax.axis("off")
    boxes = {
        "World": (0.5, 2.5), "RL: u = s(A(x) + sigma n)": (3.8, 4.3),
        "HK: K(x) = g(Cx + C0)": (3.8, 2.5), "Model: x_hat = D u + D0": (3.8, 0.7),
        "TD error delta, critic V(x)": (7.3, 4.3),
    }
    for text, (x, y) in boxes.items():
        ax.text(x, y, text, ha="left", va="center", fontsize=9,
                bbox=dict(boxstyle="round", fc="#eef", ec="k"))

    def arrow(a, b, label=""):
        ax.annotate("", xy=b, xytext=a, arrowprops=dict(arrowstyle="->", lw=1.2))
        if label:
            ax.text((a[0] + b[0]) / 2, (a[1] + b[1]) / 2 + 0.15, label, fontsize=8, ha="center")

    arrow((1.3, 2.8), (3.7, 4.2), "x_t")
    arrow((1.3, 2.5), (3.7, 2.5), "x_t")
    arrow((5.5, 2.8), (5.0, 4.0), "n_t = K(x_t)")
    arrow((3.7, 4.5), (1.0, 3.0), "u_t")
    arrow((1.3, 2.2), (3.7, 0.8), "x_{t+1}")
    arrow((5.5, 1.0), (5.5, 2.2), "xi -> eta -> nu: dC, dC0")
    arrow((6.9, 4.3), (7.2, 4.3))
    ax.set_title("Fig. 1: the sensorimotor loop (RL actor-critic probed by HK)")
    return ax


def save(fig, path: Path | str) -> Path:
    """Save and close a figure; returns the path."""
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)
