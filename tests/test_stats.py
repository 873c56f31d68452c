"""The statistics of the reproductions, against scipy.stats and hand-computed values."""

import math

import numpy as np
import pytest

from hkrl_edu.experiments.stats import (
    bootstrap_ratio_ci,
    fig4_test,
    fmt_interval,
    mann_whitney_greater,
    t_interval,
)


def test_t_interval_known_values():
    # s = 1 for (1, 2, 3): half-width t_{0.975, 2} / sqrt(3), t = 4.302653 (tables)
    assert t_interval([1.0, 2.0, 3.0]) == pytest.approx(4.302653 / math.sqrt(3), rel=1e-6)
    # 10 runs: t_{0.975, 9} = 2.262157
    x = np.arange(10.0)
    assert t_interval(x) == pytest.approx(2.262157 * x.std(ddof=1) / math.sqrt(10), rel=1e-6)
    assert t_interval([0.5]) is None
    assert fmt_interval(0.5, None) == "0.500 (n/a)" and fmt_interval(None, None) == "n/a"
    assert fmt_interval(0.5, 0.25, 2) == "0.50 +- 0.25"


def test_mann_whitney_exact_small_samples():
    # hk all above rl: U = n_hk n_rl = 9; exact one-sided p = 1 / C(6, 3) = 0.05
    r = mann_whitney_greater([4.0, 5.0, 6.0], [1.0, 2.0, 3.0])
    assert r["U"] == 9.0 and r["p"] == pytest.approx(1 / 20)
    # 2.5 is below 3 and 4: U = 7; U >= 7 in 4 of the C(6, 3) = 20 orderings (U = 9, 8, 7, 7)
    r = mann_whitney_greater([2.5, 5.0, 6.0], [1.0, 3.0, 4.0])
    assert r["U"] == 7.0 and r["p"] == pytest.approx(4 / 20)
    # the reverse ordering is far from significant
    assert mann_whitney_greater([1.0, 2.0, 3.0], [4.0, 5.0, 6.0])["p"] == pytest.approx(1.0)
    # 10 against 10, all above: p = 1 / C(20, 10)
    r = mann_whitney_greater(np.arange(10.0) + 10, np.arange(10.0))
    assert r["U"] == 100.0 and r["p"] == pytest.approx(1 / math.comb(20, 10))


def test_bootstrap_ratio_interval():
    hk, rl = np.array([2.0, 2.0, 2.0]), np.array([1.0, 1.0, 1.0])
    b = bootstrap_ratio_ci(hk, rl)
    assert b["ratio"] == 2.0 and b["ci95"] == [2.0, 2.0]  # no spread, no interval width
    hk, rl = np.array([1.0, 2.0, 3.0, 4.0]), np.array([1.0, 1.5, 2.0])
    b = bootstrap_ratio_ci(hk, rl, n_boot=4000)
    assert b["ratio"] == pytest.approx(2.5 / 1.5)
    lo, hi = b["ci95"]
    assert lo < b["ratio"] < hi and lo > 1.0 / 2.0 and hi < 4.0 / 1.0  # within the extreme ratios
    assert bootstrap_ratio_ci(hk, rl, n_boot=4000) == b  # seeded


def test_fig4_test_counts_runs_above_the_best_rl_run():
    t = fig4_test({"rl": [0.03, 0.04, 0.045], "hk": [0.02, 0.05, 0.09]})
    assert t["hk_above_best_rl"] == 2 and t["n_hk"] == 3 and t["n_rl"] == 3
    assert t["significant"] == (t["mann_whitney"]["p"] < 0.05)
    assert t["mann_whitney"]["U"] == 6.0


def test_hexapod_summary_holds_the_pre_registered_test_per_window():
    from hkrl_edu.experiments import summarise_hexapod

    T = 4000
    rl = np.tile(np.linspace(0.02, 0.04, T), (10, 1)) + np.arange(10)[:, None] * 1e-4
    hk = rl + 0.02 + np.arange(10)[:, None] * 1e-4  # every hk run above every rl run, no ties
    s = summarise_hexapod({"rl": rl, "hk": hk})
    assert set(s["hk"]["test"]) == {"1-200", "1801-2000", "3801-4000"} and "test" not in s["rl"]
    t = s["hk"]["test"]["3801-4000"]
    assert t["mann_whitney"]["U"] == 100.0 and t["mann_whitney"]["n_hk"] == 10
    assert t["mann_whitney"]["p"] == pytest.approx(1 / math.comb(20, 10)) and t["significant"]
    assert t["hk_above_best_rl"] == 10
    assert t["ratio_of_means"]["ratio"] == pytest.approx(hk[:, 3800:].mean() / rl[:, 3800:].mean())
    # one run per controller: no test (and a single run has no interval)
    one = summarise_hexapod({"rl": rl[:1], "hk": hk[:1]})
    assert "test" not in one["hk"] and one["hk"]["windows"]["1-200"]["ci95"] is None


def test_mann_whitney_uses_the_tie_corrected_approximation_only_with_ties():
    from scipy.stats import mannwhitneyu

    tied = mann_whitney_greater([2.0, 3.0, 3.0], [1.0, 2.0, 3.0])
    assert tied["method"] == "asymptotic"
    ref = mannwhitneyu([2.0, 3.0, 3.0], [1.0, 2.0, 3.0], alternative="greater", method="asymptotic")
    assert tied["p"] == pytest.approx(ref.pvalue) and tied["U"] == ref.statistic
    assert mann_whitney_greater([2.0, 3.5, 3.0], [1.0, 2.5, 0.5])["method"] == "exact"


def test_wilson_interval_known_values():
    from hkrl_edu.experiments.stats import wilson_interval

    lo, hi = wilson_interval(10, 20)  # p = 0.5, n = 20: 0.299-0.701 (tables)
    assert lo == pytest.approx(0.2993, abs=1e-4) and hi == pytest.approx(0.7007, abs=1e-4)
    lo, hi = wilson_interval(20, 20)
    assert hi == pytest.approx(1.0) and lo == pytest.approx(0.8389, abs=1e-4)


def test_protocol_agreement_counts_seeds_ordered_as_the_full_run():
    from hkrl_edu.experiments.stats import protocol_agreement

    T = 100
    rl = np.full((6, T), 0.03)
    hk = np.tile(np.linspace(0.0, 0.06, T), (6, 1))  # below rl for the first half, above after
    hk[4:] = 0.0  # the third seed (runs 4, 5 at 2 runs per seed) never overtakes
    late = protocol_agreement({"rl": rl, "hk": hk}, runs=2, trials=100, window=20, full=1)
    assert (late["seeds"], late["agree"]) == (3, 2) and late["fraction"] == pytest.approx(2 / 3)
    early = protocol_agreement({"rl": rl, "hk": hk}, runs=2, trials=40, window=20, full=1)
    assert early["agree"] == 0  # a short protocol sees only the start, where rl leads
    one = protocol_agreement({"rl": rl, "hk": hk}, runs=1, trials=100, window=20, full=-1)
    assert (one["seeds"], one["agree"]) == (6, 2)
    with pytest.raises(ValueError, match="trials"):
        protocol_agreement({"rl": rl, "hk": hk}, runs=2, trials=200, window=20, full=1)
