"""The statistics of the reproductions: one interval over runs, and the pre-registered Fig. 4 test.

* :func:`t_interval` -- the half-width of the Student-t 95 % interval of a mean over runs, used by
  every summary (Fig. 2 over experiments, Fig. 4 over runs, the report scripts).
* :func:`occupancy_entropy` -- the Shannon entropy of the visited (theta, omega) cells.
* :func:`fig4_test` -- the analysis plan of docs/results.md ("Fig. 4 decided", committed before
  the data it judges): a one-sided Mann-Whitney U test, hk > rl, on the per-run mean speeds of a
  window; the ratio of means with a bootstrap 95 % interval over runs; how many hk runs exceed
  the best rl run.
"""

from __future__ import annotations

import numpy as np

__all__ = ["t_interval", "fmt_interval", "mann_whitney_greater", "bootstrap_ratio_ci",
           "fig4_test", "occupancy_entropy", "wilson_interval", "protocol_agreement"]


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
