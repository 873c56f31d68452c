"""A results folder read to its checkpoints (hkrl_edu.experiments.reports), and the shared trial
loop (hkrl_edu.experiments.trial)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _results_support import results_folder as _folder

from hkrl_edu.experiments import HexapodConfig, checkpoint_rows, hexapod_job, trial_seed
from hkrl_edu.experiments.reports import partial_report, read_parts
from hkrl_edu.experiments.trial import run_trial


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


