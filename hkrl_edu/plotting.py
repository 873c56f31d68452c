"""Figures of the paper (Fig. 1, 2, 4) and small plotting helpers, so notebooks stay thin.

Everything draws on the Agg backend when no display is set (scripts, tests, CI).
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

# The package's one backend choice (nbplots takes its pyplot from here): Agg when there is no
# display and the user has not chosen a backend with MPLBACKEND (scripts, tests, CI, headless
# notebooks), matplotlib's own choice otherwise.
if not os.environ.get("DISPLAY") and "MPLBACKEND" not in os.environ:
    import matplotlib

    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

__all__ = ["COLORS", "LABELS", "plot_pendulum", "plot_hexapod", "plot_learning_curve",
           "sensorimotor_loop"]

#: Colours as in the paper: RL green, the combined controller red.
COLORS = {"rl": "tab:green", "hk": "tab:red"}
LABELS = {"rl": "RL (coloured-noise probe)", "hk": "RL + homeokinetic probe"}


def _blocks(arr: np.ndarray, every: int):
    """Per-run means of consecutive blocks of ``every`` trials: ``(x, blocks)``, x the last trial
    of each block, blocks of shape (runs, blocks); NaN where a run has not reached a trial yet."""
    n_exp, T = arr.shape
    every = max(1, min(every, T))
    nb = T // every
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        blocks = np.nanmean(arr[:, : nb * every].reshape(n_exp, nb, every), axis=-1)
    return (np.arange(nb) + 1) * every, blocks


def _binned(arr: np.ndarray, every: int):
    """Mean over experiments of trial blocks of ``every`` trials and the half-width of its
    Student-t 95 % interval (0 where fewer than two experiments have the block)."""
    from scipy.stats import t as student_t

    x, blocks = _blocks(arr, every)
    n = np.sum(~np.isnan(blocks), axis=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(blocks, axis=0)  # NaN (not drawn) where no run has the block yet
        sd = np.nanstd(blocks, axis=0, ddof=1)
    half = np.where(n > 1, student_t.ppf(0.975, np.maximum(n - 1, 1)) * sd
                    / np.sqrt(np.maximum(n, 1)), 0.0)
    return x, mean, np.nan_to_num(half)


def _integer_trials(ax) -> None:
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))


def plot_learning_curve(ax, data: dict, every: int, ylabel: str, *, steps_axis=None,
                        floor: float | None = None):
    """Mean per block of trials with its Student-t 95 % interval over experiments/runs as error
    bars, one trace per controller; ``floor`` clips the bars' lower ends where the quantity
    cannot go (t_up >= 0 s), and the legend says so."""
    for c, arr in data.items():
        x, m, half = _binned(arr, every)
        lo = m - half if floor is None else np.minimum(half, m - floor)
        ax.errorbar(x, m, yerr=[lo, half], color=COLORS.get(c), label=LABELS.get(c, c),
                    marker="o", ms=3, capsize=2, lw=1.2)
    n = max(a.shape[0] for a in data.values())
    clip = f", clipped at {floor:g}" if floor is not None else ""
    ax.plot([], [], " ", label=f"bars: 95 % t-interval of the mean over {n}{clip}")
    ax.set_xlabel(f"trial (points: means of {every}-trial blocks, at the block's last trial)")
    ax.set_ylabel(ylabel)
    _integer_trials(ax)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)


def _finish(fig, ax, ylabel: str, path, caption: str | None = None):
    """Label the right-hand panel, lay out, and save (and close) the figure if ``path`` is given."""
    ax.set_xlabel("trial")
    ax.set_ylabel(ylabel)
    _integer_trials(ax)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if caption:
        fig.text(0.01, 0.01, caption, fontsize=7.5, ha="left", va="bottom", wrap=True)
        fig.tight_layout(rect=(0, 0.07, 1, 1))
    else:
        fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig


def plot_pendulum(data: dict, path=None, cfg=None, every: int | None = None):
    """Fig. 2: mean t_up per block of trials (every 20 trials; error bars: the Student-t 95 %
    interval of the mean over experiments, clipped at 0 s), and the fraction of successful trials
    (t_up > 10 s, Doya's criterion)."""
    T = data[next(iter(data))].shape[1]
    every = every or (20 if T >= 40 else max(1, T // 10))
    success = getattr(cfg, "success_t_up", 10.0)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.6))
    plot_learning_curve(a1, data, every, "time up, t_up (s)", floor=0.0)
    a1.set_ylim(bottom=0)
    sec = a1.secondary_yaxis("right", functions=(lambda s: s * 100, lambda k: k / 100))
    sec.set_ylabel("t_up in 10 ms steps")
    n_exp = max(a.shape[0] for a in data.values())
    a1.set_title(f"Fig. 2: swing-up, {n_exp} experiments x {T} trials per controller")
    for c, arr in data.items():
        x, m, _ = _binned((arr > success).astype(float), every)
        a2.plot(x, m, color=COLORS.get(c), marker="o", ms=3, label=LABELS.get(c, c))
    a2.set_ylim(-0.02, 1.02)
    caption = ("t_up: the time in a trial with the pendulum within 45 degrees of upright. The "
               "paper's axis, 'Time up', has no unit; its plateau (~1300) matches 10 ms steps, "
               "hence the right-hand scale (s x 100).")
    return _finish(fig, a2, f"fraction of trials with t_up > {success:g} s", path, caption)


def _runs_and_quartiles(ax, data: dict, every: int) -> None:
    """Each run's mean speed per block of ``every`` trials (dots), and the median over runs with
    the interquartile range as bars, per controller; y from 0, labelled with units."""
    for k, (c, arr) in enumerate(data.items()):
        x, blocks = _blocks(arr, every)
        shift = (k - 0.5) * 0.12 * every  # the two controllers' points side by side
        for row in blocks:
            ax.plot(x + shift, row, ".", color=COLORS.get(c), ms=3, alpha=0.5)
        if len(blocks) == 1:  # one run: its block means, no spread to show
            ax.plot(x + shift, blocks[0], color=COLORS.get(c), marker="o", ms=4, lw=1.2,
                    label=LABELS.get(c, c))
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            q1, med, q3 = np.nanpercentile(blocks, [25, 50, 75], axis=0)
        ax.errorbar(x + shift, med, yerr=[med - q1, q3 - med], color=COLORS.get(c), marker="o",
                    ms=4, capsize=2, lw=1.2, label=LABELS.get(c, c))
    if max(len(a) for a in data.values()) == 1:
        ax.plot([], [], " ", label="one run per controller: no spread to show")
    else:
        ax.plot([], [], " ", label="median, bars: interquartile range; dots: each run")
    ax.set_xlabel(f"trial (means of {every}-trial blocks, at the block's last trial)")
    ax.set_ylabel("mean speed per trial (m/s)")
    ax.set_ylim(bottom=0)
    _integer_trials(ax)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)


def plot_hexapod_side_by_side(panels, path=None, every: int = 200):
    """Full-scale Fig. 4 runs side by side, one panel each, on one y scale from 0: each run's mean
    speed per block of ``every`` trials and the median with the interquartile range over runs.
    ``panels``: ``(data, physics_hz)`` pairs, ``data`` = {"rl": (runs, trials), "hk": ...} with
    NaN for trials not reached yet (a run still going is drawn as far as it has got, and its
    title says how far)."""
    fig, axes = plt.subplots(1, len(panels), figsize=(5.6 * len(panels), 4.6), sharey=True,
                             squeeze=False)
    for ax, (data, hz) in zip(axes[0], panels):
        runs = max(a.shape[0] for a in data.values())
        T = max(a.shape[1] for a in data.values())
        done = min(int(np.sum(~np.isnan(row))) for a in data.values() for row in a)
        # a run still going: only the blocks every run has completed (a part-block is not a mean
        # over the same trials as the others)
        _runs_and_quartiles(ax, {c: a[:, :done] for c, a in data.items()}, every)
        sofar = "" if done == T else (f"\n(running: trials 1-{done} so far; whole {every}-trial "
                                      "blocks drawn)")
        ax.set_title(f"{runs} runs x {T} trials per controller, {hz} Hz physics{sofar}",
                     fontsize=10)
        ax.set_xlim(0, T * 1.03)
    axes[0][0].set_ylim(bottom=0)
    fig.suptitle("Fig. 4 at full scale: the hexapod's mean speed per trial, run by run", fontsize=11)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig


def plot_hexapod(data: dict, path=None, every: int | None = None, window: int = 50, cfg=None):
    """Fig. 4: each run's mean speed per block of trials (every 200 trials) with the median and
    interquartile range over runs (the spread as it is, skew included), and a moving average of
    each run (thin) and of the mean over runs (thick). Both y axes start at 0; the title names
    the runs, trials and physics rate (``cfg.physics_hz``, when ``cfg`` is given)."""
    T = data[next(iter(data))].shape[1]
    every = every or (200 if T >= 400 else max(1, T // 10))
    # a short run gets a shorter window, so that the moving average has points to draw
    window = max(1, min(window, (T + 1) // 2))
    runs = max(a.shape[0] for a in data.values())
    hz = getattr(cfg, "physics_hz", None)
    physics = f", {hz} Hz physics" if hz else ""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.6))
    _runs_and_quartiles(a1, data, every)
    a1.set_title(f"Fig. 4: hexapod, {runs} run{'' if runs == 1 else 's'} x {T} trials per "
                 f"controller{physics}", fontsize=10)
    for c, arr in data.items():
        with warnings.catch_warnings():  # trials no run has reached yet are NaN
            warnings.simplefilter("ignore", RuntimeWarning)
            m = np.nanmean(arr, 0)
        m = m[~np.isnan(m)]
        T = len(m)
        w = max(1, min(window, T))
        ma = np.convolve(m, np.ones(w) / w, mode="valid")
        a2.plot(np.arange(w, T + 1), ma, color=COLORS.get(c), lw=2, label=LABELS.get(c, c),
                marker="o" if len(ma) < 20 else None, ms=3)
        if arr.shape[0] > 1:
            for row in arr:
                row = row[~np.isnan(row)]
                if len(row) >= w:
                    a2.plot(np.arange(w, len(row) + 1), np.convolve(row, np.ones(w) / w, "valid"),
                            color=COLORS.get(c), lw=0.6, alpha=0.6)
    a2.set_ylim(bottom=0)
    a2.plot([], [], " ", label="thick: mean over runs; thin: each run" if runs > 1 else "one run")
    length = getattr(cfg, "trial_duration", None)
    caption = ("Speed: the thorax's x-y displacement over the last 1 s, per control step, "
               f"averaged over the {f'{length:g} s ' if length else ''}trial (m/s).")
    return _finish(fig, a2, f"speed, moving average over {window} trials (m/s)", path, caption)


def sensorimotor_loop(ax=None):
    """Fig. 1: the sensorimotor loop of the combined controller, drawn with boxes and arrows.

    The world sends the state x_t to the critic, the actor and the homeokinetic controller (HK) and
    the reward r_t to the critic; the critic's TD error delta_t teaches the actor; HK's probe
    n_t = K(x_t) modulates the actor's command u_t, which drives the world and feeds the model; the
    model's prediction error xi (Eq. 7-10) teaches HK.  Every label sits beside its arrow.
    Returns the axes.
    """
    from matplotlib.patches import FancyBboxPatch

    if ax is None:
        _, ax = plt.subplots(figsize=(9, 5.6))
    ax.set_xlim(0, 12.8)
    ax.set_ylim(0, 8.4)
    ax.axis("off")
    # name: (centre x, centre y, width, height, text)
    boxes = {
        "world": (1.3, 4.0, 1.8, 1.3, "world\n(pendulum or\nhexapod)"),
        "critic": (5.8, 7.0, 3.6, 0.8, "critic $V(x_t)$, TD error $\\delta_t$\n(Eq. 4, 11, 12)"),
        "actor": (5.8, 5.3, 3.6, 0.8, "RL actor $u_t = s(A(x_t) + \\sigma n_t)$\n(Eq. 1, 2, 3, 5)"),
        "hk": (5.8, 3.4, 3.6, 0.8, "HK $n_t = K(x_t) = g(Cx_t + C_0)$\n(Eq. 6)"),
        "error": (5.8, 1.4, 3.6, 0.8,
                  "$\\xi_{t+1} = \\hat x_{t+1} - x_{t+1}\\ \\to\\ \\eta_t\\ \\to\\ \\nu$\n(Eq. 8-10, J, nu, E)"),
        "model": (10.3, 1.4, 2.8, 0.8, "model $\\hat x_{t+1} = D u_t + D_0$\n(Eq. 7, dD)"),
    }
    for cx, cy, w, h, text in boxes.values():
        ax.add_patch(FancyBboxPatch((cx - w / 2, cy - h / 2), w, h, boxstyle="round,pad=0.05",
                                    fc="#eef", ec="k", lw=1.0))
        ax.text(cx, cy, text, ha="center", va="center", fontsize=8.5)

    def edge(name, side, offset=0.0):
        cx, cy, w, h, _ = boxes[name]
        return {"left": (cx - w / 2 - 0.05, cy + offset), "right": (cx + w / 2 + 0.05, cy + offset),
                "top": (cx + offset, cy + h / 2 + 0.05), "bottom": (cx + offset, cy - h / 2 - 0.05)}[side]

    def path(*points, arrow=True):
        """A polyline through ``points``; the last segment ends in an arrow head."""
        xs, ys = zip(*points)
        if not arrow:
            ax.plot(xs, ys, color="k", lw=1.1)
            return
        if len(points) > 2:
            ax.plot(xs[:-1], ys[:-1], color="k", lw=1.1)
        ax.annotate("", xy=points[-1], xytext=points[-2],
                    arrowprops=dict(arrowstyle="-|>", lw=1.1, color="k", shrinkA=0, shrinkB=0))

    def label(x, y, text, **kw):
        kw = {"fontsize": 10, "ha": "center", "va": "center", **kw}
        ax.text(x, y, text, **kw)

    bus = 3.2  # the state x_t, from the world to every learner
    path(edge("world", "right"), (bus, 4.0), arrow=False)
    ax.plot([bus, bus], [1.4, 7.0], color="k", lw=1.1)
    for name in ("critic", "actor", "hk", "error"):
        path((bus, boxes[name][1]), edge(name, "left"))
    label(2.7, 4.3, "$x_t$")
    label(3.6, 1.7, "$x_{t+1}$")
    # the reward, into the critic
    path(edge("world", "top", 0.3), (1.6, 7.9), (5.8, 7.9), edge("critic", "top"))
    label(1.35, 6.3, "$r_t$", ha="right")
    # the TD error teaches the actor; the probe modulates its command
    path(edge("critic", "bottom"), edge("actor", "top"))
    label(6.0, 6.15, "$\\delta_t$", ha="left")
    path(edge("hk", "top"), edge("actor", "bottom"))
    label(6.0, 4.35, "$n_t = K(x_t)$", ha="left")
    # the command drives the world and feeds the model
    right = 12.2
    path(edge("actor", "right"), (right, 5.3), (right, 0.35), (1.3, 0.35), edge("world", "bottom"))
    path((right, 1.4), edge("model", "right"))
    label(right + 0.15, 3.4, "$u_t$", ha="left")
    label(6.5, 0.1, "torque $u^{\\max} u_t$", fontsize=8)
    # the model's prediction, compared with x_{t+1}; the error teaches HK
    path(edge("model", "left"), edge("error", "right"))
    label(8.25, 1.7, "$\\hat x_{t+1}$")
    path(edge("error", "top"), edge("hk", "bottom"))
    label(6.0, 2.4, "$\\Delta C,\\ \\Delta C_0$ (Eq. dC, dC0)", ha="left")
    ax.set_title("Fig. 1: the sensorimotor loop of the combined controller (RL actor-critic "
                 "probed by HK)", fontsize=10)
    return ax


def save(fig, path: Path | str) -> Path:
    """Save and close a figure; returns the path."""
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)
