"""The library behind benchmarks/: the reports of results folders and the gait metrics
(hkrl_edu.experiments.reports), and the shared trial loop (hkrl_edu.experiments.trial)."""

from __future__ import annotations

import json
import math
import pickle

import numpy as np
import pytest

from hkrl_edu.experiments import HexapodConfig, checkpoint_rows, hexapod_job, trial_seed
from hkrl_edu.experiments.reports import gait_metrics, partial_report, read_parts, sweep_table
from hkrl_edu.experiments.trial import run_trial
from hkrl_edu.hexapod import AXIS_LIMITS, tripod_gait


def _metrics(theta, hz=50):
    omega = np.gradient(theta, 1.0 / hz, axis=0)
    U = theta / AXIS_LIMITS
    zeros = np.zeros_like(U)
    return gait_metrics(U, zeros, np.zeros(len(U)), U, theta, omega, 0.0, hz)


def test_ideal_tripod_has_tripod_index_two_and_coherent_cycles():
    t = np.arange(1000) / 50.0
    theta = 0.5 * tripod_gait(t, frequency=1.5) * AXIS_LIMITS
    m = _metrics(theta)
    assert m["tripod"] == pytest.approx(2.0, abs=1e-9)
    assert m["coherence"] == pytest.approx(1.0, abs=1e-3)  # lift = swing's velocity, in phase
    assert m["f_swing"] == pytest.approx(1.5, abs=0.05)
    assert m["amp_swing"] == pytest.approx(0.5 / math.sqrt(2), rel=1e-2)  # std of 0.5 sin
    assert m["lift_up"] == pytest.approx(0.0, abs=1e-2)
    assert m["rms_du"] > 0


def test_independent_noise_has_no_pattern_and_posture_is_signed():
    rng = np.random.default_rng(0)
    theta = 0.2 * rng.standard_normal((20000, 12)) * AXIS_LIMITS
    theta[:, 0::2] += 0.5 * AXIS_LIMITS[0::2]  # every foot held half-way up
    m = _metrics(theta)
    assert abs(m["tripod"]) < 0.05
    assert m["coherence"] < 0.05
    assert m["lift_up"] == pytest.approx(0.5, abs=0.01)


def _folder(path, levels, trials=4, config=None):
    """A results folder of one-run parts (row checkpoints of one row each): run r's trials all
    have speed levels[r], and each CSV part has one row past its checkpoint."""
    parts = path / "parts"
    parts.mkdir(parents=True)
    for run, level in enumerate(levels):
        rows = "".join(f"rl,{run},{t},{level}\n" for t in range(1, trials + 1))
        text = "controller,experiment,trial,speed\n" + rows
        (parts / f"rl_{run}.csv").write_text(text + "rl,0,5,99.0\n")  # a row after the checkpoint
        ck = {"rows": {run: {"progress": trials, "trial": trials, "learner": None,
                             "counts": None}}}
        (parts / f"rl_{run}.ckpt").write_bytes(pickle.dumps(ck))
    if config is not None:
        (path / "hexapod.config.json").write_text(json.dumps(config))
    return path


def test_partial_report_reads_rows_to_the_checkpoint_and_gives_t_intervals(tmp_path):
    out = _folder(tmp_path / "run", (1.0, 2.0, 3.0))
    data, _, done = read_parts(out)
    assert done == {"rl_0": 4, "rl_1": 4, "rl_2": 4}  # the row past the checkpoint is not counted
    assert [list(data["rl"][r]) for r in range(3)] == [[1.0] * 4, [2.0] * 4, [3.0] * 4]
    text = "\n".join(partial_report(out, window=2))
    assert "rl_0 4, rl_1 4, rl_2 4" in text
    half = 4.302653 / math.sqrt(3)  # t_{0.975, 2} s / sqrt(3) with s = 1, not 1.96 s / sqrt(3)
    # the mean over runs, its Student-t interval, then each run's mean
    assert f"| 1-2 | 2.0000 +- {half:.4f} (1.0000 / 2.0000 / 3.0000) |" in text
    assert "| 3-4 |" in text and "| 5-6 |" not in text


def test_read_parts_takes_a_run_saved_by_two_batchings_from_its_most_advanced_file(tmp_path):
    # a run first batched as 0-9, then resumed as 0-4: rl_0-4 (sorted first) holds 3 trials of
    # runs 0 and 1, rl_0-9 the 2 it had reached before; --resume continues the 3, so must the report
    from hkrl_edu.experiments.checkpoints import write_row_checkpoint

    parts = tmp_path / "parts"
    parts.mkdir()
    for job, trials, level in (("rl_0-4", 3, 1.0), ("rl_0-9", 2, 7.0)):
        rows = "".join(f"rl,{r},{t},{level + r}\n" for r in (0, 1) for t in range(1, trials + 1))
        (parts / f"{job}.csv").write_text("controller,experiment,trial,speed\n" + rows)
        write_row_checkpoint(parts / f"{job}.ckpt", {r: {"trial": trials, "progress": trials}
                                                     for r in (0, 1)})
    data, _, done = read_parts(tmp_path)
    assert done == {"rl_0": 3, "rl_1": 3}
    assert [list(data["rl"][r]) for r in (0, 1)] == [[1.0] * 3, [2.0] * 3]


def test_sweep_table_uses_the_first_trials_of_the_runs_that_have_them(tmp_path):
    a = _folder(tmp_path / "a", (1.0, 3.0), config={"eps_C": 0.1})
    b = _folder(tmp_path / "b", (5.0,), trials=2, config={"eps_C": 0.01})
    lines = sweep_table([a, b], trials=4, window=2)
    assert lines[0] == "| learner | runs | trials 1-2 | trials 3-4 | entropy (bits) |"
    half = 12.706205  # t_{0.975, 1} s / sqrt(2) with s = sqrt(2)
    assert lines[2] == (f"| rl (a) | 2 | 2.0000 +- {half:.4f} (1.0000 / 3.0000) | "
                        f"2.0000 +- {half:.4f} (1.0000 / 3.0000) |  |")
    assert len(lines) == 3  # b's run has only 2 of the 4 trials: no row
    with pytest.raises(ValueError, match="multiple"):
        sweep_table([a], trials=3, window=2)


def test_run_trial_continued_from_trial_to_trial_is_the_fig4_job(tmp_path):
    # how hexapod_job could run its trials: the same commands, speeds and learner, bitwise
    cfg = HexapodConfig(runs=2, trials=2, batch_size=2, trial_duration=0.1, controllers=("hk",),
                        checkpoint_trials=1)
    (tmp_path / "parts").mkdir()
    hexapod_job(cfg, "hk", 0, 2, str(tmp_path), False)
    saved = checkpoint_rows(tmp_path / "parts" / "hk_0-1.ckpt")
    envs = [cfg.env() for _ in range(2)]
    try:
        learner = cfg.learner("hk", 2)
        res = run_trial(envs, learner, [trial_seed(cfg.seed, r, 0) for r in range(2)],
                        next_seeds=[trial_seed(cfg.seed, r, 1) for r in range(2)])
        speeds = [res.speed]
        res = run_trial(envs, learner, u=res.u, next_seeds=[trial_seed(cfg.seed, r, 2)
                                                           for r in range(2)])
        speeds.append(res.speed)
    finally:
        for env in envs:
            env.close()
    assert res.steps == 5
    for r in range(2):
        assert saved[r]["values"] == [float(f"{s[r]:.6f}") for s in speeds]
        assert np.array_equal(saved[r]["u"], res.u[r])
        for k, v in learner.get_state()["hk"].items():
            assert np.array_equal(saved[r]["learner"]["hk"][k], v[r]), k


def test_run_trial_records_and_checks_its_arguments():
    cfg = HexapodConfig(trial_duration=0.1)
    env = cfg.env()
    try:
        learner = cfg.learner("rl")
        res = run_trial([env], learner, [1], record=("u", "sigma", "obs"), max_steps=3)
        assert res.steps == 3 and np.isnan(res.speed[0])  # stopped before the trial's end
        assert res.records["u"].shape == (3, 1, 12) and res.records["sigma"].shape == (3, 1)
        assert res.records["obs"].shape == (3, 1, 24) and res.u is None
        with pytest.raises(ValueError, match="record must name"):
            run_trial([env], learner, [1], record=("speed",))
    finally:
        env.close()


def test_fig4_result_follows_the_plan_with_the_exact_mann_whitney_p(tmp_path):
    from scipy.special import comb

    from hkrl_edu.experiments.fig4 import summarise_hexapod
    from hkrl_edu.experiments.reports import fig4_result_lines

    rng = np.random.default_rng(3)
    T = 4000
    rl = 0.03 + 0.001 * rng.random((10, T))
    hk = 0.05 + 0.001 * rng.random((10, T))
    hk[9, 1800:2000] = 0.01  # one hk run below every rl run in the secondary window only
    lines = fig4_result_lines(summarise_hexapod({"rl": rl, "hk": hk}))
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
    lines = fig4_result_lines(summarise_hexapod({"rl": rl, "hk": hk}))
    assert "U = 0, one-sided p = 1 (exact" in "\n".join(lines)
    assert "*not reproduced*: the primary test is not significant" in lines[-1]
    with pytest.raises(ValueError, match="3801-4000"):
        fig4_result_lines(summarise_hexapod({"rl": rl[:, :300], "hk": hk[:, :300]}))


def test_showcase_runs_ranks_by_mean_and_takes_the_lower_middle_run():
    from hkrl_edu.experiments.reports import showcase_runs

    assert showcase_runs([0.03, 0.09, 0.01, 0.05]) == {"best": 1, "median": 0, "worst": 2}
    assert showcase_runs([0.2, 0.1, 0.3]) == {"best": 2, "median": 0, "worst": 1}
    assert showcase_runs([0.4]) == {"best": 0, "median": 0, "worst": 0}
    with pytest.raises(ValueError, match="empty"):
        showcase_runs([])


def test_run_checkpoint_is_the_most_advanced_file_holding_the_run(tmp_path):
    from hkrl_edu.experiments.checkpoints import write_row_checkpoint
    from hkrl_edu.experiments.reports import run_checkpoint

    parts = tmp_path / "parts"
    parts.mkdir()
    for job, runs, trials in (("hk_0-4", (0, 1), 3), ("hk_0-9", (0, 1, 5), 2), ("hk_5-9", (5,), 1)):
        rows = "".join(f"hk,{r},{t},0.01\n" for r in runs for t in range(1, trials + 1))
        (parts / f"{job}.csv").write_text("controller,run,trial,mean_speed\n" + rows)
        write_row_checkpoint(parts / f"{job}.ckpt", {r: {"trial": trials, "progress": trials}
                                                     for r in runs})
    assert run_checkpoint(tmp_path, "hk", 1).name == "hk_0-4.ckpt"
    assert run_checkpoint(tmp_path, "hk", 5).name == "hk_0-9.ckpt"
    with pytest.raises(ValueError, match="rl run 0"):
        run_checkpoint(tmp_path, "rl", 0)


def test_decided_report_is_the_plan_once_finished_and_the_windows_before(tmp_path):
    from hkrl_edu.experiments.fig4 import summarise_hexapod
    from hkrl_edu.experiments.reports import (
        decided_report,
        fig4_result_lines,
        run_arrays,
        window_table,
    )

    assert "not here" in decided_report(tmp_path / "missing")[0]
    out = _folder(tmp_path / "run", (1.0, 2.0, 3.0))  # 3 runs x 4 trials, still running
    lines = decided_report(out)
    assert "still running" in lines[0] and "at least 4 of its 4000 trials" in lines[0]
    assert lines[2:] == window_table(run_arrays(read_parts(out)[0]), 200)
    rng = np.random.default_rng(0)
    summary = summarise_hexapod({"rl": rng.random((10, 4000)), "hk": rng.random((10, 4000))})
    (out / "hexapod.json").write_text(json.dumps({"summary": summary}))
    (out / "hexapod.csv").write_text("")
    assert decided_report(out) == fig4_result_lines(summary)



def test_lead_since_finds_the_block_from_which_the_final_leader_stays_ahead():
    from hkrl_edu.experiments.reports import lead_since

    rl = np.full((2, 10), 1.0)
    hk = np.array([[0, 2, 0, 0, 2, 2, 2, 2, 0, 2], [0, 2, 0, 0, 2, 2, 2, 2, 2, 2]], float)
    # blocks of 2 trials: hk - rl = 0, -1, 1, 1, 0.5 -> hk ahead from block 3 (trial 5) on
    assert lead_since({"rl": rl, "hk": hk}, block=2) == ("hk", 5)
    assert lead_since({"rl": rl, "hk": hk}, block=1) == ("hk", 10)  # trial 9 ties: not ahead
    assert lead_since({"rl": hk, "hk": rl}, block=2) == ("rl", 5)
    assert lead_since({"rl": rl, "hk": rl + 1}, block=3) == ("hk", 1)


def test_decided_agreement_follows_the_decisive_runs_last_window(tmp_path):
    from hkrl_edu.experiments.fig4 import summarise_hexapod
    from hkrl_edu.experiments.reports import decided_agreement

    assert "not known" in decided_agreement(tmp_path)
    rng = np.random.default_rng(1)
    rl = 0.03 + 0.001 * rng.random((10, 4000))
    hk = 0.02 + 0.001 * rng.random((10, 4000))
    hk[:, 2600:] += 0.04  # hk ahead from trial 2601 on
    for data, ahead in (({"rl": rl, "hk": hk}, "hk"), ({"rl": hk, "hk": rl}, "rl")):
        rows = "".join(f"{c},{r},{t + 1},{v}\n" for c, a in data.items()
                       for r in range(10) for t, v in enumerate(a[r]))
        (tmp_path / "hexapod.csv").write_text("controller,run,trial,mean_speed\n" + rows)
        summary = json.loads(json.dumps(summarise_hexapod(data)))
        meta = {"summary": summary, "config": {"trial_duration": 20.0}}
        (tmp_path / "hexapod.json").write_text(json.dumps(meta))
        text = decided_agreement(tmp_path)
        m = {c: summary[c]["windows"]["3801-4000"]["mean"] for c in ("rl", "hk")}
        assert text.startswith(f"The decisive run (10 runs x 4000 trials of 20 s per controller) "
                               f"ends with {ahead} ahead: over trials 3801-4000 hk walks at "
                               f"{m['hk']:.3f} and rl at {m['rl']:.3f} m/s")
        if ahead == "hk":
            assert f"p = {1 / 184756:.3g}, significant" in text
            assert "from trial 2601 on" in text and "does not show this" in text
            assert "only after 2600 trials of 20 s" in text
        else:
            assert "p = 1, not significant" in text and "from trial 2601 on" in text
            assert "show the same ordering" in text
