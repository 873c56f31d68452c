"""The second Fig. 4 plan (docs/results.md, "Fig. 4, the whole claim"): its functions on fixed
synthetic samples, in both directions, against scipy.stats and hand-computed values."""

import math

import numpy as np
import pytest
from scipy import stats as ss

from hkrl_edu.experiments.stats import (
    CLAIM_READINGS,
    fig4_claim,
    holm,
    lead_from_block,
    permutation_mean_diff,
    step_converged,
    welch_greater,
)


def test_holm_by_hand():
    # p_(1) = 0.01 -> 2 x 0.01 = 0.02; p_(2) = 0.04 -> max(0.02, 0.04): both rejected
    r = holm({"A": 0.01, "B": 0.04})
    assert (r["A"]["p_adj"], r["B"]["p_adj"]) == pytest.approx((0.02, 0.04))
    assert r["A"]["reject"] and r["B"]["reject"]
    # both below 0.05 unadjusted, but 2 x 0.03 = 0.06: Holm stops at the first, rejects neither
    r = holm({"A": 0.03, "B": 0.04})
    assert (r["A"]["p_adj"], r["B"]["p_adj"]) == pytest.approx((0.06, 0.06))
    assert not r["A"]["reject"] and not r["B"]["reject"]
    # the running maximum: B's own (m - 1) p = 0.021 is raised to A's 0.04
    r = holm({"A": 0.02, "B": 0.021})
    assert r["B"]["p_adj"] == pytest.approx(0.04) and r["B"]["reject"]
    # the smaller p-value is tested first, whichever name it has
    r = holm({"A": 0.2, "B": 0.01})
    assert r["B"]["p_adj"] == pytest.approx(0.02) and r["B"]["reject"]
    assert r["A"]["p_adj"] == pytest.approx(0.2) and not r["A"]["reject"]
    assert holm({"A": 0.9, "B": 0.8})["A"]["p_adj"] == 1.0  # capped at 1
    with pytest.raises(ValueError, match="alpha"):
        holm({"A": 0.1}, alpha=1.5)
    with pytest.raises(ValueError, match="p-value 'A'"):
        holm({"A": 1.5})


HK = np.array([0.052, 0.061, 0.047, 0.071, 0.058, 0.066, 0.049, 0.083, 0.055, 0.060])
RL = np.array([0.041, 0.046, 0.039, 0.050, 0.044, 0.037, 0.048, 0.043, 0.062, 0.040])


def test_welch_by_hand_in_both_directions():
    v1, v2 = HK.var(ddof=1) / 10, RL.var(ddof=1) / 10
    t = (HK.mean() - RL.mean()) / math.sqrt(v1 + v2)
    df = (v1 + v2) ** 2 / (v1 ** 2 / 9 + v2 ** 2 / 9)
    r = welch_greater(HK, RL)
    assert r["t"] == pytest.approx(t, rel=1e-12) and r["df"] == pytest.approx(df, rel=1e-12)
    assert r["p"] == pytest.approx(ss.t.sf(t, df), rel=1e-10)
    back = welch_greater(RL, HK)
    assert back["t"] == pytest.approx(-t) and back["p"] == pytest.approx(1 - r["p"], rel=1e-10)


def test_permutation_mean_diff_by_hand_and_against_scipy():
    # hk = (3, 4), rl = (1, 2): of the C(4, 2) = 6 splits only the observed one reaches 2
    assert permutation_mean_diff([3.0, 4.0], [1.0, 2.0]) == {"diff": 2.0, "p": 1 / 6,
                                                              "splits": 6}
    assert permutation_mean_diff([1.0, 2.0], [3.0, 4.0])["p"] == 1.0
    # 7 + 6 (C(13, 7) = 1716 splits): scipy's exact permutation test on the difference of means
    hk, rl = HK[:7], RL[:6]
    for a, b in ((hk, rl), (rl, hk)):
        ref = ss.permutation_test((a, b), lambda x, y: x.mean() - y.mean(), n_resamples=np.inf,
                                  permutation_type="independent", alternative="greater")
        r = permutation_mean_diff(a, b)
        assert r["splits"] == math.comb(13, len(a))
        assert r["p"] == pytest.approx(ref.pvalue, rel=1e-9)
    assert permutation_mean_diff(hk, rl)["p"] < 0.01 < 0.99 < permutation_mean_diff(rl, hk)["p"]
    assert permutation_mean_diff(HK, RL)["splits"] == math.comb(20, 10)


def test_lead_from_block():
    rl = np.full((3, 1000), 1.0)
    hk = np.full((3, 1000), 2.0)
    assert lead_from_block(hk, rl) == 1
    hk[:, :400] = 0.5  # behind in blocks 1-2, ahead from trial 401
    assert lead_from_block(hk, rl) == 401
    hk[:, 600:800] = 0.9  # behind again in block 4: the lead that stays starts at 801
    assert lead_from_block(hk, rl) == 801
    hk[:, 800:] = 1.0  # level (not ahead) in the last block
    assert lead_from_block(hk, rl) is None
    assert lead_from_block(hk, rl, block=100) is None


def _synthetic(behind_until: int, late_gain: float, seed: int = 3):
    """10 runs x 4000 trials: hk below rl up to ``behind_until``, then ``late_gain`` above."""
    rng = np.random.default_rng(seed)
    rl = 0.03 + 0.004 * rng.standard_normal((10, 1)) + 0.002 * rng.standard_normal((10, 4000))
    hk = 0.03 + 0.004 * rng.standard_normal((10, 1)) + 0.002 * rng.standard_normal((10, 4000))
    hk[:, :behind_until] -= 0.02
    hk[:, behind_until:] += late_gain
    return {"rl": rl, "hk": hk}


def test_fig4_claim_at_the_end_only_and_reversed():
    data = _synthetic(behind_until=3000, late_gain=0.03)
    r = fig4_claim(data)
    assert r["windows"]["A"]["trials"] == "1-4000" and r["windows"]["B"]["trials"] == "3801-4000"
    assert r["windows"]["classroom"]["trials"] == "201-400"
    for w, (lo, hi) in {"A": (1, 4000), "B": (3801, 4000), "classroom": (201, 400)}.items():
        h, q = data["hk"][:, lo - 1:hi].mean(1), data["rl"][:, lo - 1:hi].mean(1)
        ref = ss.mannwhitneyu(h, q, alternative="greater", method="exact")
        assert r["windows"][w]["mann_whitney"]["U"] == ref.statistic
        assert r["windows"][w]["mann_whitney"]["p"] == pytest.approx(ref.pvalue, rel=1e-12)
        assert r["windows"][w]["median"]["hk"] == pytest.approx(np.median(h))
        assert r["windows"][w]["ratio_of_means"]["ratio"] == pytest.approx(h.mean() / q.mean())
    # mean over all trials: 0.75 x (-0.02) + 0.25 x 0.03 < 0, so A fails; B is 10 of 10 above
    assert r["windows"]["B"]["mann_whitney"]["U"] == 100.0
    assert r["windows"]["B"]["hk_above_best_rl"] == 10
    assert not r["holm"]["A"]["reject"] and r["holm"]["B"]["reject"]
    assert r["reading"] == CLAIM_READINGS[(False, True)] == "reproduced at the end only"
    assert r["lead_from_trial"] == 3001
    # the same runs with the names swapped: ahead over all trials, behind at the end
    back = fig4_claim({"rl": data["hk"], "hk": data["rl"]})
    assert back["holm"]["A"]["reject"] and not back["holm"]["B"]["reject"]
    assert back["reading"] == CLAIM_READINGS[(True, False)] and back["lead_from_trial"] is None
    # behind throughout: neither
    never = fig4_claim(_synthetic(behind_until=4000, late_gain=0.0))
    assert never["reading"] == "not reproduced" and never["lead_from_trial"] is None
    # ahead from trial 1: both
    both = fig4_claim(_synthetic(behind_until=0, late_gain=0.02))
    assert both["reading"] == "reproduced" and both["lead_from_trial"] == 1
    with pytest.raises(ValueError, match="trials >= 400"):
        fig4_claim({"rl": data["rl"][:, :300], "hk": data["hk"][:, :300]})


def test_step_converged_both_criteria():
    rng = np.random.default_rng(7)
    fine = 0.03 + 0.005 * rng.standard_normal(10)
    noise = 0.002 * rng.standard_normal(10)
    ok = step_converged(fine + noise, fine)
    ref = ss.wilcoxon(fine + noise, fine, alternative="two-sided", method="exact")
    assert ok["wilcoxon_p"] == pytest.approx(ref.pvalue) and ok["method"] == "exact"
    assert ok["converged"] == (ref.pvalue > 0.2 and abs(noise.mean()) <= 0.1 * abs(fine.mean()))
    assert ok["converged"]
    # a small but consistent shift (3 %, every pair the same sign): p = 2 / 2^10, not converged
    shifted = step_converged(fine * 1.03, fine)
    assert shifted["rel_diff"] == pytest.approx(0.03) and shifted["faster_coarse"] == 10
    assert shifted["wilcoxon_p"] == pytest.approx(2 / 1024) and not shifted["converged"]
    # the pairs disagree in sign (p large), but one run far off moves the mean by more than 10 %
    coarse = fine + np.where(np.arange(10) % 2 == 0, 0.001, -0.001) * (1 + np.arange(10) / 10)
    coarse[9] += 0.05
    far = step_converged(coarse, fine)
    assert far["wilcoxon_p"] > 0.2 and far["rel_diff"] > 0.10 and not far["converged"]
    # symmetric in the direction of the shift
    assert not step_converged(fine / 1.03, fine)["converged"]
    with pytest.raises(ValueError, match="paired"):
        step_converged(fine[:5], fine)


def test_claim_table_of_the_100_hz_run_is_what_its_csv_gives():
    """docs/results.md, "the paper's claims, run by run": the 100 Hz run's column."""
    from conftest import ROOT

    from hkrl_edu.experiments import load_csv

    csv = ROOT / "results" / "variants" / "hexapod" / "10runs_100hz" / "hexapod.csv"
    r = fig4_claim(load_csv(csv))
    A, B, room = (r["windows"][k] for k in ("A", "B", "classroom"))
    doc = (ROOT / "docs" / "results.md").read_text(encoding="utf-8")
    table = doc[doc.index("## Fig. 4: the paper's claims, run by run"):
                doc.index("## Fig. 4, the whole claim: analysis plan")]
    row = {line.split("|")[1].strip(): line for line in table.splitlines() if line.startswith("| ")}
    end = row["ordering at the end"]
    assert f"U = {B['mann_whitney']['U']:.0f}, p = {B['mann_whitney']['p']:.4f}" in end
    assert f"(Holm {r['holm']['B']['p_adj']:.3f})" in end
    assert f"Welch p = {B['welch']['p']:.2f}" in end
    assert f"permutation p = {B['permutation']['p']:.3f}" in end
    assert f"{B['mean']['hk']:.3f} against {B['mean']['rl']:.3f}" in end
    assert f"medians {B['median']['hk']:.3f} against {B['median']['rl']:.3f}" in end
    thr = row["ahead throughout"]
    assert f"U = {A['mann_whitney']['U']:.0f}, p = {A['mann_whitney']['p']:.2f}" in thr
    assert f"ahead from {r['lead_from_trial']}" in thr
    assert f"ratio over all trials {A['ratio_of_means']['ratio']:.2f}" in thr
    lo, hi = B["ratio_of_means"]["ci95"]
    assert f"{B['ratio_of_means']['ratio']:.2f} ({lo:.2f}-{hi:.2f})" in row["about 2-2.5 times as fast"]
    assert f"{B['hk_above_best_rl']} of 10" in row["above RL's best run"]
    assert f"U = {room['mann_whitney']['U']:.0f}, ratio {room['ratio_of_means']['ratio']:.2f}" in row["the classroom window"]
    assert f"**{r['reading']}**" in row["**reading** (second plan)"]


def _analysis(name: str):
    """The script ``analysis/<name>.py`` as a module (run as a script, its folder is on sys.path
    for its own helpers; so it is here)."""
    import importlib.util
    import sys

    from conftest import ROOT

    if str(ROOT / "analysis") not in sys.path:
        sys.path.insert(0, str(ROOT / "analysis"))
    spec = importlib.util.spec_from_file_location(name, ROOT / "analysis" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_step_convergence_reads_the_window_of_every_run(tmp_path):
    sc = _analysis("step_convergence")
    (tmp_path / "parts").mkdir()
    lines = ["controller,run,trial,mean_speed"]
    for r in range(3):
        lines += [f"hk,{r},{t},{0.01 * r + t * 1e-4:.6f}" for t in range(1, 301 - r)]
    (tmp_path / "parts" / "hk_0-2.csv").write_text("\n".join(lines) + "\n")
    assert sc.window_means(tmp_path, "hk", runs=3) is None  # runs 1 and 2 stop short of 300
    assert sc.window_means(tmp_path, "hk", runs=1) == pytest.approx([250.5e-4])
    (tmp_path / "parts" / "bad.csv").write_text("controller,run,trial,mean_speed\nhk,x,1,0.1\n")
    with pytest.raises(ValueError, match="bad.csv"):
        sc.window_means(tmp_path, "hk", runs=1)


def test_step_convergence_block_in_results_md_is_what_the_runs_give():
    from conftest import ROOT

    sc = _analysis("step_convergence")
    doc = (ROOT / "docs" / "results.md").read_text(encoding="utf-8")
    begin = doc.index("\n", doc.index("<!-- step-convergence: begin")) + 1
    block = doc[begin:doc.index("<!-- step-convergence: end -->")]
    lines, _ = sc.report()
    assert block.strip() == "\n".join(lines).strip()


def test_claim_table_in_results_md_is_what_the_runs_give_and_reads_each_claim():
    """The block is analysis/fig4_claims.py's table of the committed runs (a running run shown
    with how far it has got), and its reading rules hold on hand-made results."""
    from conftest import ROOT

    fc = _analysis("fig4_claims")
    doc = (ROOT / "docs" / "results.md").read_text(encoding="utf-8")
    block = doc[doc.index("\n", doc.index("<!-- fig4-claims: begin")) + 1:
                doc.index("<!-- fig4-claims: end -->")]
    assert block.rstrip("\n").split("\n") == fc.table()
    rng = np.random.default_rng(3)
    rl = 0.03 + 0.002 * rng.standard_normal((10, 400))
    hk = 2.2 * rl[::-1] + 0.001  # every hk run above every rl run, ratio about 2.2
    cells = fc.cells(fig4_claim({"rl": rl, "hk": hk}))
    assert "**holds**" in cells["ordering at the end"] and "means" in cells["ordering at the end"]
    assert "differ (Welch" in cells["ordering at the end"]
    assert "hk ahead in every 200-trial block" in cells["ahead throughout"]
    assert "**consistent**" in cells["about 2-2.5 times as fast"]
    assert cells["above RL's best run"].startswith("10 of 10: **holds**")
    assert cells["the classroom window"].startswith("hk ahead")
    cells = fc.cells(fig4_claim({"rl": hk, "hk": rl}))  # the other way round
    assert "**fails**" in cells["ordering at the end"] and "**fails**" in cells["ahead throughout"]
    assert "below 2" in cells["about 2-2.5 times as fast"]
    assert cells["above RL's best run"].startswith("0 of 10: **fails**")
    assert "not ahead in the last" in cells["ahead throughout"]


def test_claim_table_shows_a_running_runs_classroom_window_once_every_run_is_past_400(tmp_path):
    """A running run: "running" with the least trials of any run; the classroom window (201-400)
    appears once every run has passed trial 400, with the numbers the finished run will have."""
    from _results_support import results_folder

    fc = _analysis("fig4_claims")
    cfg = {"runs": 3, "trials": 4000}
    rl, hk = [0.030, 0.031, 0.032], [0.040, 0.041, 0.042]

    def column(folder):
        fc.RUNS = (("run", folder),)
        return {line.split(" | ")[0][2:]: line.split(" | ")[2].removesuffix(" |") for line in fc.table()[2:]}

    short = tmp_path / "short"
    results_folder(short, rl, trials=450, config=cfg)
    results_folder(short, hk, trials=399, config=cfg, controller="hk")
    col = column(short)
    assert col["the classroom window"] == "running: every run has at least 399 of 4000 trials"
    past = tmp_path / "past"
    results_folder(past, rl, trials=450, config=cfg)
    results_folder(past, hk, trials=401, config=cfg, controller="hk")
    col = column(past)
    assert col["ordering at the end"] == "running: every run has at least 401 of 4000 trials"
    room = fig4_claim({"rl": np.repeat(np.array(rl)[:, None], 400, 1),
                       "hk": np.repeat(np.array(hk)[:, None], 400, 1)})["windows"]["classroom"]
    assert room["mann_whitney"]["U"] == 9
    assert col["the classroom window"].startswith(
        f"hk ahead: U = 9, ratio {room['ratio_of_means']['ratio']:.2f}")
    assert "complete" in col["the classroom window"]
    results_folder(tmp_path / "flip", hk, trials=400, config=cfg)  # rl faster: the other way
    results_folder(tmp_path / "flip", rl, trials=400, config=cfg, controller="hk")
    assert column(tmp_path / "flip")["the classroom window"].startswith("rl ahead: U = 0")
