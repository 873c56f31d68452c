"""analysis/fig4_reports.py: the pre-registered result as docs/results.md prints it, the runs a
figure of learned motions shows, the tables of parameter sweeps."""

from __future__ import annotations

import numpy as np
import pytest
from _results_support import results_folder as _folder
from conftest import analysis_module

fr = analysis_module("fig4_reports")


def test_sweep_table_uses_the_first_trials_of_the_runs_that_have_them(tmp_path):
    a = _folder(tmp_path / "a", (1.0, 3.0), config={"eps_C": 0.1})
    b = _folder(tmp_path / "b", (5.0,), trials=2, config={"eps_C": 0.01})
    lines = fr.sweep_table([a, b], trials=4, window=2)
    assert lines[0] == "| learner | runs | trials 1-2 | trials 3-4 | entropy (bits) |"
    half = 12.706205  # t_{0.975, 1} s / sqrt(2) with s = sqrt(2)
    assert lines[2] == (f"| rl (a) | 2 | 2.0000 +- {half:.4f} (1.0000 / 3.0000) | "
                        f"2.0000 +- {half:.4f} (1.0000 / 3.0000) |  |")
    assert len(lines) == 3  # b's run has only 2 of the 4 trials: no row
    with pytest.raises(ValueError, match="multiple"):
        fr.sweep_table([a], trials=3, window=2)


def test_fig4_result_follows_the_plan_with_the_exact_mann_whitney_p(tmp_path):
    from scipy.special import comb

    from hkrl_edu.experiments.fig4 import summarise_hexapod

    rng = np.random.default_rng(3)
    T = 4000
    rl = 0.03 + 0.001 * rng.random((10, T))
    hk = 0.05 + 0.001 * rng.random((10, T))
    hk[9, 1800:2000] = 0.01  # one hk run below every rl run in the secondary window only
    lines = fr.fig4_result_lines(summarise_hexapod({"rl": rl, "hk": hk}))
    text = "\n".join(lines)
    # primary: every hk run above every rl run, U = 100, exact p = 1 / C(20, 10)
    p = 1 / comb(20, 10)
    assert f"**Primary, trials 3801-4000:** U = 100, one-sided p = {p:.3g} (exact, n = 10 + 10)" \
        ": significant" in text
    assert "hk runs above the best rl run: 10 of 10." in text
    # secondary: U = 90; P(U >= 90) counts the orderings with at most 10 (hk, rl) inversions, the
    # partitions of k = 0..10 into at most 10 parts of at most 10: 1+1+2+3+5+7+11+15+22+30+42 = 139
    assert f"**Secondary, trials 1801-2000:** U = 90, one-sided p = {139 / comb(20, 10):.3g}" in text
    assert "hk runs above the best rl run: 9 of 10." in text
    ratio = hk[:, 3800:].mean() / rl[:, 3800:].mean()
    assert f"Ratio of means hk / rl = {ratio:.2f}" in text
    assert lines[-1].startswith("**Reading (fixed by the plan):** the paper's claim is *reproduced*")
    # the plan's reading follows the primary test only
    hk[:, 3800:] = 0.02 + 0.001 * rng.random((10, T - 3800))
    lines = fr.fig4_result_lines(summarise_hexapod({"rl": rl, "hk": hk}))
    assert "U = 0, one-sided p = 1 (exact" in "\n".join(lines)
    assert "*not reproduced*: the primary test is not significant" in lines[-1]
    with pytest.raises(ValueError, match="3801-4000"):
        fr.fig4_result_lines(summarise_hexapod({"rl": rl[:, :300], "hk": hk[:, :300]}))


def test_showcase_runs_ranks_by_mean_and_takes_the_lower_middle_run():
    assert fr.showcase_runs([0.03, 0.09, 0.01, 0.05]) == {"best": 1, "median": 0, "worst": 2}
    assert fr.showcase_runs([0.2, 0.1, 0.3]) == {"best": 2, "median": 0, "worst": 1}
    assert fr.showcase_runs([0.4]) == {"best": 0, "median": 0, "worst": 0}
    with pytest.raises(ValueError, match="empty"):
        fr.showcase_runs([])
