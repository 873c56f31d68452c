"""The statistics of the reproductions: one interval over runs, and the pre-registered Fig. 4 test.

* :func:`t_interval` -- the half-width of the Student-t 95 % interval of a mean over runs, used by
  every summary (Fig. 2 over experiments, Fig. 4 over runs, the report scripts).
* :func:`occupancy_entropy` -- the Shannon entropy of the visited (theta, omega) cells.
* :func:`fig4_test` -- the analysis plan of docs/results.md ("Fig. 4 decided", committed before
  the data it judges): a one-sided Mann-Whitney U test, hk > rl, on the per-run mean speeds of a
  window; the ratio of means with a bootstrap 95 % interval over runs; how many hk runs exceed
  the best rl run.
* :func:`fig4_claim` -- the second plan (docs/results.md, "Fig. 4, the whole claim", committed
  before its data): two primary tests, "throughout" (all trials) and "at the end" (the last 200),
  Holm-corrected, and what is reported beside them.
* :func:`step_converged` -- whether a physics step's learning statistics agree with a finer
  step's on paired runs (the step-convergence rule of the same plan).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["t_interval", "fmt_interval", "mann_whitney_greater", "bootstrap_ratio_ci",
           "fig4_test", "occupancy_entropy", "wilson_interval", "protocol_agreement",
           "holm", "welch_greater", "permutation_mean_diff", "lead_from_block", "fig4_claim",
           "step_converged", "CLAIM_READINGS", "CLASSROOM_WINDOW"]


def t_interval(values) -> float | None:
    """Half-width of the Student-t 95 % interval of the mean of ``values``, or None for one value.

    ``t_{0.975, n-1} s / sqrt(n)``: t = 4.30 for the paper's 3 runs (not the normal 1.96), 2.26 for
    10 runs, 2.01 for 50 experiments. A single value has no interval (None, printed "n/a").
    """
    from scipy.stats import t as student_t

    values = np.asarray(values, dtype=float)
    n = len(values)
    if n < 2:
        return None
    return float(student_t.ppf(0.975, n - 1) * values.std(ddof=1) / np.sqrt(n))


def fmt_interval(mean, half, digits: int = 3) -> str:
    """``"mean +- half"``, or ``"mean (n/a)"`` when there is no interval (one run)."""
    if mean is None or not np.isfinite(mean):
        return "n/a"
    return f"{mean:.{digits}f} +- {half:.{digits}f}" if half is not None else f"{mean:.{digits}f} (n/a)"


def mann_whitney_greater(hk, rl) -> dict:
    """One-sided Mann-Whitney U test of hk > rl (scipy.stats.mannwhitneyu, alternative="greater").

    Returns ``{"U": U of hk, "p": p-value, "method": ..., "n_hk": ..., "n_rl": ...}``. The p-value
    is exact (the permutation distribution of U, ``method="exact"``) when the samples have no ties,
    as mean speeds of different runs do not; with ties scipy's normal approximation with tie
    correction (``method="asymptotic"``). scipy's own default switches to the approximation from 8
    per group on, which for 10 against 10 is 17 times off in the tail (9e-5 against 5.4e-6).
    """
    from scipy.stats import mannwhitneyu

    hk, rl = np.asarray(hk, dtype=float), np.asarray(rl, dtype=float)
    ties = len(np.unique(np.concatenate([hk, rl]))) < len(hk) + len(rl)
    method = "asymptotic" if ties else "exact"
    res = mannwhitneyu(hk, rl, alternative="greater", method=method)
    return {"U": float(res.statistic), "p": float(res.pvalue), "method": method,
            "n_hk": int(len(hk)), "n_rl": int(len(rl))}


def bootstrap_ratio_ci(hk, rl, *, n_boot: int = 10_000, seed: int = 0) -> dict:
    """Ratio of means mean(hk) / mean(rl) with a percentile bootstrap 95 % interval over runs.

    Each replicate resamples the hk runs and the rl runs with replacement (independently) and takes
    the ratio of their means. Seeded: the same samples give the same interval.
    """
    hk, rl = np.asarray(hk, dtype=float), np.asarray(rl, dtype=float)
    rng = np.random.default_rng(seed)
    bh = hk[rng.integers(0, len(hk), (n_boot, len(hk)))].mean(axis=1)
    br = rl[rng.integers(0, len(rl), (n_boot, len(rl)))].mean(axis=1)
    lo, hi = np.percentile(bh / br, [2.5, 97.5])
    return {"ratio": float(hk.mean() / rl.mean()), "ci95": [float(lo), float(hi)],
            "n_boot": int(n_boot), "seed": int(seed)}


def fig4_test(per_run: dict, alpha: float = 0.05) -> dict:
    """The pre-registered comparison of one window: ``per_run = {"rl": [...], "hk": [...]}``.

    Returns the Mann-Whitney result, whether it is significant at ``alpha``, the ratio of means with
    its bootstrap interval, and how many hk runs exceed the best rl run.
    """
    hk, rl = np.asarray(per_run["hk"], float), np.asarray(per_run["rl"], float)
    mw = mann_whitney_greater(hk, rl)
    return {"mann_whitney": mw, "alpha": alpha, "significant": bool(mw["p"] < alpha),
            "ratio_of_means": bootstrap_ratio_ci(hk, rl),
            "hk_above_best_rl": int((hk > rl.max()).sum()), "n_hk": len(hk), "n_rl": len(rl)}


def occupancy_entropy(counts) -> np.ndarray:
    """Shannon entropy (bits) of each axis's occupancy histogram, counts shape (..., cells)."""
    c = np.asarray(counts, dtype=float)
    p = c / np.maximum(c.sum(-1, keepdims=True), 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = -np.where(p > 0, p * np.log2(p), 0.0).sum(-1)
    return h


def wilson_interval(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson score 95 % interval of a proportion k / n (n >= 1)."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return float(centre - half), float(centre + half)


#: A short protocol's ordering: the mean over its last 25 trials (the classroom study's window,
#: fixed with its first collection; docs/results.md, "A classroom run").
CLASSROOM_WINDOW = 25


def protocol_agreement(data: dict, runs: int, trials: int, window: int, full: int) -> dict:
    """How often a short protocol orders the two controllers as the full run does.

    ``data = {"rl": (N, T), "hk": (N, T)}`` holds the per-trial speeds of N independent runs per
    controller (T >= ``trials``). The runs are cut into N // ``runs`` seeds of ``runs`` runs each;
    a seed's protocol keeps each run's first ``trials`` trials (a shorter run is a prefix of a
    longer one: the same learner, trial for trial, so one long collection serves every length)
    and orders hk against rl by the mean over the last ``window`` of them. ``full`` is +1 if the
    full run has hk above rl, -1 if below. Returns the number of seeds, how many agree, the
    fraction and its Wilson 95 % interval.
    """
    if full not in (1, -1):
        raise ValueError(f"full must be +1 (hk above rl) or -1 (below), got {full!r}")
    rl, hk = np.asarray(data["rl"], float), np.asarray(data["hk"], float)
    n = min(len(rl), len(hk)) // runs
    if n < 1 or trials > min(rl.shape[1], hk.shape[1]) or not 1 <= window <= trials:
        raise ValueError(f"need runs <= {min(len(rl), len(hk))}, trials <= the data's "
                         f"{min(rl.shape[1], hk.shape[1])} and 1 <= window <= trials; got runs "
                         f"{runs}, trials {trials}, window {window}")
    last = slice(trials - window, trials)
    m_rl = rl[: n * runs, last].mean(axis=1).reshape(n, runs).mean(axis=1)
    m_hk = hk[: n * runs, last].mean(axis=1).reshape(n, runs).mean(axis=1)
    agree = int((np.sign(m_hk - m_rl) == full).sum())
    return {"seeds": n, "agree": agree, "fraction": agree / n, "ci95": wilson_interval(agree, n)}


# ------------------------------------------------------------------------------------------------
# The second Fig. 4 plan: the whole claim


#: The reading of :func:`fig4_claim`, by which primary tests are significant after Holm's
#: correction: (A "throughout", B "at the end").  Fixed with the plan, before its data.
CLAIM_READINGS = {
    (True, True): "reproduced",
    (False, True): "reproduced at the end only",
    (True, False): "ahead throughout but not at the end: not reproduced at the end",
    (False, False): "not reproduced",
}


def holm(pvalues: dict, alpha: float = 0.05) -> dict:
    """Holm's step-down correction: ``{name: p}`` -> ``{name: {"p", "p_adj", "reject"}}``.

    The p-values are sorted, p_(1) <= ... <= p_(m); the adjusted p_(i) is
    ``max_{j <= i} min(1, (m - j + 1) p_(j))``, and a hypothesis is rejected where its adjusted
    p-value is below ``alpha`` (equivalently: reject while p_(i) < alpha / (m - i + 1), then stop).
    """
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha must lie in (0, 1), got {alpha!r}")
    names = sorted(pvalues, key=lambda k: (pvalues[k], k))
    m, running, out = len(names), 0.0, {}
    for i, name in enumerate(names):
        p = float(pvalues[name])
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"p-value {name!r} must lie in [0, 1], got {p!r}")
        running = max(running, min(1.0, (m - i) * p))
        out[name] = {"p": p, "p_adj": running, "reject": bool(running < alpha)}
    return out


def welch_greater(hk, rl) -> dict:
    """One-sided Welch t-test of mean(hk) > mean(rl) (unequal variances)."""
    from scipy.stats import ttest_ind

    res = ttest_ind(np.asarray(hk, float), np.asarray(rl, float), equal_var=False,
                    alternative="greater")
    return {"t": float(res.statistic), "p": float(res.pvalue), "df": float(res.df)}


def permutation_mean_diff(hk, rl) -> dict:
    """One-sided exact permutation test of mean(hk) - mean(rl) > 0.

    Every split of the pooled runs into groups of the two sizes is enumerated (C(20, 10) =
    184 756 for 10 + 10); p is the fraction of splits whose difference of means is at least the
    observed one (the observed split included, so p >= 1 / C(n, k)).
    """
    from itertools import combinations

    hk, rl = np.asarray(hk, float), np.asarray(rl, float)
    pooled, n, k = np.concatenate([hk, rl]), len(hk) + len(rl), len(hk)
    if math.comb(n, k) > 2_000_000:
        raise ValueError(f"exact enumeration of C({n}, {k}) splits is too large; at most 2e6")
    idx = np.array(list(combinations(range(n), k)))
    sum_hk = pooled[idx].sum(axis=1)
    diff = sum_hk / k - (pooled.sum() - sum_hk) / (n - k)
    observed = hk.mean() - rl.mean()
    # a tolerance of a few ulps counts the observed split (and exact ties) as "at least"
    tol = 1e-12 * max(1.0, float(np.abs(pooled).max()))
    return {"diff": float(observed), "p": float((diff >= observed - tol).mean()),
            "splits": int(len(idx))}


def lead_from_block(hk, rl, block: int = 200) -> int | None:
    """The first trial (1-based) of the block from which hk's mean over runs stays above rl's in
    every later block, or None if hk is not ahead in the last block.  ``hk``, ``rl``: (runs,
    trials) per-trial speeds; blocks of ``block`` trials (a shorter last block counts)."""
    hk, rl = np.asarray(hk, float), np.asarray(rl, float)
    T = min(hk.shape[1], rl.shape[1])
    starts = list(range(0, T, block))
    ahead = [hk[:, s:s + block].mean() > rl[:, s:s + block].mean() for s in starts]
    first = None
    for s, a in zip(reversed(starts), reversed(ahead)):
        if not a:
            break
        first = s + 1
    return first


def _per_run(a, lo: int, hi: int) -> np.ndarray:
    """Per-run mean over trials lo..hi (1-based, inclusive)."""
    return np.asarray(a, float)[:, lo - 1:hi].mean(axis=1)


def fig4_claim(data: dict, alpha: float = 0.05, block: int = 200) -> dict:
    """The second pre-registered Fig. 4 plan on ``data = {"rl": (N, T), "hk": (N, T)}``.

    Primary A ("throughout"): per-run mean over all T trials; primary B ("at the end"): over the
    last 200 trials (3801-4000 for T = 4000).  Each is a one-sided exact Mann-Whitney test,
    hk > rl (:func:`mann_whitney_greater`); both are corrected together by :func:`holm` at
    ``alpha``, and the reading is :data:`CLAIM_READINGS` of the two decisions.  Reported beside
    them, not decisive: Welch's test and the exact permutation test on the difference of means,
    the medians, the ratio of means with its bootstrap interval (B's window), the first block
    from which hk stays ahead, the number of hk runs above the best rl run (B's window), and the
    same tests over trials 201-400 (the classroom window).
    """
    rl, hk = np.asarray(data["rl"], float), np.asarray(data["hk"], float)
    if rl.ndim != 2 or hk.ndim != 2 or rl.shape[1] != hk.shape[1] or rl.shape[1] < 400:
        raise ValueError(f"data must hold (runs, trials) arrays with the same trials >= 400, got "
                         f"rl {rl.shape}, hk {hk.shape}")
    T = rl.shape[1]
    windows = {"A": (1, T), "B": (T - 199, T), "classroom": (201, 400)}
    out = {"alpha": alpha, "trials": T, "n_hk": len(hk), "n_rl": len(rl), "windows": {}}
    for name, (lo, hi) in windows.items():
        h, r = _per_run(hk, lo, hi), _per_run(rl, lo, hi)
        out["windows"][name] = {
            "trials": f"{lo}-{hi}", "mann_whitney": mann_whitney_greater(h, r),
            "welch": welch_greater(h, r), "permutation": permutation_mean_diff(h, r),
            "mean": {"hk": float(h.mean()), "rl": float(r.mean())},
            "median": {"hk": float(np.median(h)), "rl": float(np.median(r))},
            "ratio_of_means": bootstrap_ratio_ci(h, r),
            "hk_above_best_rl": int((h > r.max()).sum()),
            "per_run": {"hk": h.tolist(), "rl": r.tolist()}}
    out["holm"] = holm({k: out["windows"][k]["mann_whitney"]["p"] for k in ("A", "B")}, alpha)
    decision = (out["holm"]["A"]["reject"], out["holm"]["B"]["reject"])
    out["reading"] = CLAIM_READINGS[decision]
    out["lead_from_trial"] = lead_from_block(hk, rl, block)
    return out


def step_converged(coarse, fine, *, p_min: float = 0.2, rel_tol: float = 0.10) -> dict:
    """Whether a coarser physics step's per-run means agree with a finer step's (paired runs).

    ``coarse``, ``fine``: per-run means (the same seeds, in the same order) over the window the
    plan fixes (trials 201-300).  Converged if the two-sided Wilcoxon signed-rank test on the
    pairs gives p > ``p_min`` AND |mean(coarse) - mean(fine)| <= ``rel_tol`` * |mean(fine)|.
    The Wilcoxon p is exact (no ties or zero differences among 10 continuous pairs); with them,
    scipy's normal approximation.
    """
    from scipy.stats import wilcoxon

    coarse, fine = np.asarray(coarse, float), np.asarray(fine, float)
    if coarse.shape != fine.shape or coarse.ndim != 1 or len(coarse) < 2:
        raise ValueError(f"coarse and fine must be paired 1-d samples of the same length >= 2, "
                         f"got {coarse.shape} and {fine.shape}")
    d = coarse - fine
    exact = bool(np.all(d != 0) and len(np.unique(np.abs(d))) == len(d))
    res = wilcoxon(coarse, fine, alternative="two-sided", method="exact" if exact else "approx")
    rel = float(abs(coarse.mean() - fine.mean()) / abs(fine.mean()))
    return {"wilcoxon_p": float(res.pvalue), "method": "exact" if exact else "approx",
            "mean_coarse": float(coarse.mean()), "mean_fine": float(fine.mean()),
            "rel_diff": rel, "faster_coarse": int((d > 0).sum()), "n": int(len(d)),
            "converged": bool(res.pvalue > p_min and rel <= rel_tol)}
