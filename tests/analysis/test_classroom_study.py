"""analysis/classroom_study.py on hand-made collections: each protocol's agreement with the full
run's ordering, its cost, and the cheapest protocol that qualifies."""

from __future__ import annotations

import pytest
from _results_support import results_folder
from conftest import analysis_module

cs = analysis_module("classroom_study")

CONFIG = {"trial_duration": 10.0, "physics_hz": 400, "ac": {"dt": 0.02}}


def _collection(path, rl, hk, trials=4):
    results_folder(path, rl, trials=trials, controller="rl")
    return results_folder(path, hk, trials=trials, config=CONFIG, controller="hk")


def _table(capsys, argv):
    cs.main(argv)
    lines = capsys.readouterr().out.splitlines()
    rows = {tuple(int(x) for x in line.split("|")[1:3]): line.split("|")[3:-1]
            for line in lines if line.startswith("| ") and line[2].isdigit()}
    return rows, lines[-1]


def test_protocol_minutes_is_the_hk_job_on_its_core():
    # 2 runs x 200 trials x 10 s at 50 Hz = 200 000 control steps of hk at 1922 us
    assert cs.protocol_minutes(2, 200, 10.0, 400) == pytest.approx(2e5 * 1922e-6 / 60)
    with pytest.raises(ValueError, match="physics_hz"):
        cs.protocol_minutes(2, 200, 10.0, 200)
    with pytest.raises(ValueError, match="control_hz"):
        cs.protocol_minutes(2, 200, 10.0, 400, control_hz=100)


def test_ten_seeds_all_agreeing_qualify_as_one_run_and_five_do_not(tmp_path, capsys):
    folder = _collection(tmp_path / "c", [1.0] * 10, [2.0] * 10)
    rows, last = _table(capsys, [str(folder), "--full", "hk", "--runs", "1", "2",
                                 "--trials", "4", "--window", "2"])
    # 10 of 10 seeds: Wilson lower 0.72 >= 0.6; R = 2 gives 5 of 5, lower 0.57 < 0.6
    assert [c.strip() for c in rows[(1, 4)]] == ["10", "10", "1.00 (0.72-1.00)", "0.1", "yes"]
    assert [c.strip() for c in rows[(2, 4)]] == ["5", "5", "1.00 (0.57-1.00)", "0.1", "no"]
    assert last == "cheapest qualifying protocol at L = 10 s: 1 runs x 4 trials (0.1 min)"
    # the other ordering: no seed agrees, nothing qualifies
    rows, last = _table(capsys, [str(folder), "--full", "rl", "--runs", "1", "--trials", "4"])
    assert [c.strip() for c in rows[(1, 4)]][:3] == ["10", "0", "0.00 (0.00-0.28)"]
    assert last.endswith("none")


def test_seeds_are_groups_of_consecutive_runs(tmp_path, capsys):
    # hk above in runs 0-7, far below in runs 8-9: one run per seed agrees 8 of 10; two runs per
    # seed average runs (8, 9) into one seed that disagrees, 4 of 5
    folder = _collection(tmp_path / "c", [1.0] * 10, [2.0] * 8 + [0.0, 0.0])
    rows, last = _table(capsys, [str(folder), "--full", "hk", "--runs", "1", "2",
                                 "--trials", "4"])
    assert [c.strip() for c in rows[(1, 4)]][:3] == ["10", "8", "0.80 (0.49-0.94)"]
    assert [c.strip() for c in rows[(2, 4)]][:3] == ["5", "4", "0.80 (0.38-0.96)"]
    assert last.endswith("none")
