"""The figures a student sees: what the error bars are, where the axes start, what the title says."""

from types import SimpleNamespace

import numpy as np
from scipy.stats import t as student_t

from hkrl_edu import plotting


def _bars(ax, label):
    """(x, y, lower end, upper end) of the errorbar container labelled ``label``."""
    (cont,) = [c for c in ax.containers if c.get_label() == label]
    line, _, (segments,) = cont.lines[0], cont.lines[1], cont.lines[2]
    ends = np.array([seg[:, 1] for seg in segments.get_segments()])
    return line.get_xdata(), line.get_ydata(), ends.min(1), ends.max(1)


def test_fig2_bars_are_t_intervals_clipped_at_zero_and_ticks_are_whole_trials():
    rng = np.random.default_rng(0)
    # skewed t_up: many zeros, a few long swings -> mean - t-interval would go below 0
    arr = np.where(rng.random((6, 40)) < 0.8, 0.0, rng.uniform(5, 20, (6, 40)))
    fig = plotting.plot_pendulum({"rl": arr, "hk": arr * 0.5}, every=4)
    a1, a2 = fig.axes[:2]
    x, y, lo, hi = _bars(a1, plotting.LABELS["rl"])
    blocks = arr.reshape(6, 10, 4).mean(-1)
    half = student_t.ppf(0.975, 5) * blocks.std(0, ddof=1) / np.sqrt(6)
    assert np.allclose(x, np.arange(1, 11) * 4) and np.allclose(y, blocks.mean(0))
    assert np.allclose(hi, blocks.mean(0) + half)
    assert np.allclose(lo, np.maximum(blocks.mean(0) - half, 0.0)) and lo.min() == 0.0
    assert (blocks.mean(0) - half).min() < 0  # the clip did something here
    assert a1.get_ylim()[0] == 0
    for ax in (a1, a2):
        ticks = ax.get_xticks()
        assert np.allclose(ticks, np.round(ticks)), ticks
    texts = " ".join(t.get_text() for t in fig.texts) + a1.get_ylabel()
    assert "probably" not in texts and "no unit" in texts
    assert any("95 % t-interval" in t.get_text() for t in a1.get_legend().get_texts())


def test_fig4_spread_is_median_and_iqr_axes_from_zero_title_names_the_protocol():
    rng = np.random.default_rng(1)
    rl = 0.03 + 0.01 * rng.random((5, 400))
    hk = 0.02 + 0.05 * rng.random((5, 400)) ** 4  # skewed
    fig = plotting.plot_hexapod({"rl": rl, "hk": hk}, every=40, cfg=SimpleNamespace(physics_hz=200))
    a1, a2 = fig.axes[:2]
    x, y, lo, hi = _bars(a1, plotting.LABELS["hk"])
    blocks = hk.reshape(5, 10, 40).mean(-1)
    q1, med, q3 = np.percentile(blocks, [25, 50, 75], axis=0)
    assert np.allclose(y, med) and np.allclose(lo, q1) and np.allclose(hi, q3)
    assert a1.get_ylim()[0] == 0 and a2.get_ylim()[0] == 0
    title = a1.get_title()
    assert "5 runs" in title and "400 trials" in title and "200 Hz" in title
    for ax in (a1, a2):
        assert ax.get_xlabel() and "(m/s)" in ax.get_ylabel()


def test_fig4_side_by_side_shares_a_y_axis_from_zero_and_draws_only_whole_blocks_of_a_running_run():
    rng = np.random.default_rng(2)
    done = {c: 0.02 + 0.04 * rng.random((4, 400)) for c in ("rl", "hk")}
    running = {c: 0.02 + 0.08 * rng.random((3, 400)) for c in ("rl", "hk")}
    for a in running.values():
        a[:, 130:] = np.nan  # every run has trials 1-130
    fig = plotting.plot_hexapod_side_by_side([(done, 100), (running, 400)], every=40)
    a1, a2 = fig.axes[:2]
    assert a1.get_ylim() == a2.get_ylim() and a1.get_ylim()[0] == 0
    x, y, lo, hi = _bars(a2, plotting.LABELS["rl"])
    blocks = running["rl"][:, :120].reshape(3, 3, 40).mean(-1)  # blocks 1-3 whole, the 4th not
    assert len(y) == 3 and np.allclose(y, np.median(blocks, axis=0))
    assert "4 runs x 400 trials" in a1.get_title() and "100 Hz" in a1.get_title()
    assert "running" not in a1.get_title()
    assert "3 runs x 400 trials" in a2.get_title() and "400 Hz" in a2.get_title()
    assert "trials 1-130 so far" in a2.get_title()
    for ax in (a1, a2):
        assert ax.get_xlabel() and "(m/s)" in ax.get_ylabel()


def test_fig4_of_one_run_draws_its_block_means_says_there_is_no_spread_and_names_the_trial_length():
    rng = np.random.default_rng(3)
    data = {"rl": 0.02 + 0.01 * rng.random((1, 300)), "hk": 0.01 + 0.03 * rng.random((1, 300))}
    cfg = SimpleNamespace(physics_hz=400, trial_duration=10.0)
    fig = plotting.plot_hexapod(data, cfg=cfg, window=25)
    a1, a2 = fig.axes[:2]
    for c, arr in data.items():
        line = next(ln for ln in a1.get_lines() if ln.get_label() == plotting.LABELS[c])
        assert np.allclose(line.get_ydata(), arr.reshape(10, 30).mean(-1))  # 30-trial blocks
        ma = next(ln for ln in a2.get_lines() if ln.get_label() == plotting.LABELS[c])
        assert np.isclose(ma.get_ydata()[-1], arr[0, -25:].mean())  # the note's window
    legend = " ".join(t.get_text() for t in a1.get_legend().get_texts())
    assert "no spread" in legend and "interquartile" not in legend
    assert "1 run x 300 trials" in a1.get_title() and "1 runs" not in a1.get_title()
    assert "10 s trial" in " ".join(t.get_text() for t in fig.texts)
    assert a1.get_ylim()[0] == 0 and a2.get_ylim()[0] == 0
