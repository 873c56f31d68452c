"""hkrl_edu.experiments.full_scale and the quickstart's full-scale part: every sentence is filled
from the shipped data, for each state of a run (not started, running, finished)."""

from __future__ import annotations

import copy
from types import SimpleNamespace

import numpy as np
import pytest

from hkrl_edu.experiments import full_scale

RESULT = {"reading": "reproduced at the end only", "alpha": 0.05, "n_hk": 10, "n_rl": 10,
          "lead_from_trial": 2601,
          "A": {"trials": "1-4000", "U": 44.0, "p": 0.6847, "p_holm": 0.6847, "significant": False,
                "mean": {"rl": 0.0382, "hk": 0.0354}, "ratio": 0.9278, "ratio_ci95": [0.736, 1.122],
                "hk_above_best_rl": 0},
          "B": {"trials": "3801-4000", "U": 81.0, "p": 0.009272, "p_holm": 0.01854,
                "significant": True, "mean": {"rl": 0.048586, "hk": 0.058009}, "ratio": 1.194,
                "ratio_ci95": [0.7563, 1.777], "hk_above_best_rl": 0}}


def _data():
    protocol = {"runs": 10, "trials": 4000, "trial_duration": 20.0, "seed": 0}
    return {"block": 200, "runs": [
        {"folder": "results/new", "label": "the new run", "plan_before_data": True,
         "status": "running", "protocol": protocol, "physics_hz": 400, "trials_done": 730,
         "result": None, "figure": None,
         "block_means": {"rl": [0.03, 0.035, 0.04], "hk": [0.02, 0.03, 0.045]},
         "ahead": {"controller": "hk", "from_trial": 401, "block": 200, "through_trial": 600}},
        {"folder": "results/old", "label": "the old run", "plan_before_data": False,
         "status": "finished", "protocol": protocol, "physics_hz": 100, "trials_done": 4000,
         "result": RESULT, "figure": "fig4_10runs_100hz.png",
         "block_means": {"rl": [0.025] * 20, "hk": [0.015] * 13 + [0.05] * 7},
         "ahead": {"controller": "hk", "from_trial": 2601, "block": 200, "through_trial": 4000}},
        {"folder": "results/next", "label": "the next run", "plan_before_data": True,
         "status": "not started", "protocol": protocol, "physics_hz": None, "trials_done": 0,
         "result": None, "figure": None, "block_means": None, "ahead": None},
    ], "classroom": {
        "collection": "results/room", "collection_runs": 40, "collection_seed": 1,
        "protocol": {"runs": 1, "trials": 300, "trial_duration": 10.0, "physics_hz": 400},
        "window": 25, "full": {"folder": "results/new", "trials": "3801-4000", "leader": "hk"},
        "seeds": 40, "agree": 39, "ci95": [0.8712, 0.9956]}}

#: the classroom protocol of _data()["classroom"], and another one the study did not measure
ROOM_CFG = SimpleNamespace(runs=1, trials=300, trial_duration=10.0, physics_hz=400)
OTHER_CFG = SimpleNamespace(runs=2, trials=50, trial_duration=10.0, physics_hz=400)


def _speeds(runs, trials, hk_last):
    """rl at 0.03 m/s throughout; hk at 0.02, and at ``hk_last`` over the last 25 trials only (so
    any longer window than the study's 25 puts rl ahead)."""
    hk = np.full((runs, trials), 0.02)
    hk[:, -25:] = hk_last
    return {"rl": np.full((runs, trials), 0.03), "hk": hk}


def test_a_running_run_says_how_many_trials_every_run_has_and_that_it_is_not_judged():
    lines = full_scale.run_lines(_data()["runs"][0])
    assert lines[0] == ("The new run (results/new): 10 runs x 4000 trials of 20 s per controller "
                        "at 400 Hz physics; still running: every run has 730 of its 4000 trials "
                        "at the last committed checkpoint. The plan judges it once it has "
                        "finished; so far, not judged:")
    assert lines[1] == "hk is ahead in every 200-trial block from trial 401 through trial 600."
    assert not any("reads:" in line for line in lines)


def test_a_finished_run_gives_the_tests_reading_and_numbers_from_the_data():
    lines = full_scale.run_lines(_data()["runs"][1])
    assert lines[0].endswith("at 100 Hz physics; finished.")
    assert "(applied after its data; " in lines[1] and "reads: reproduced at the end only." in lines[1]
    assert "hk walks at 0.058 and rl at 0.049 m/s" in lines[1]
    assert "p = 0.00927 (Holm 0.0185, significant at alpha = 0.05)" in lines[1]
    assert "ratio of means hk / rl 1.19 (bootstrap 95 % 0.76-1.78)" in lines[1]
    assert "Over all trials (1-4000) p = 0.685 (Holm 0.685, not significant)." in lines[1]
    assert lines[2] == "hk is ahead in every 200-trial block from trial 2601 through trial 4000."
    other = copy.deepcopy(_data()["runs"][1])
    other["result"]["reading"] = "not reproduced"
    other["plan_before_data"] = True
    assert "(fixed before its data; " in full_scale.run_lines(other)[1]
    assert "reads: not reproduced." in full_scale.run_lines(other)[1]


def test_a_run_not_started_names_its_planned_protocol_and_that_the_step_is_not_chosen():
    assert full_scale.run_lines(_data()["runs"][2]) == [
        "The next run (results/next): 10 runs x 4000 trials of 20 s per controller at a physics "
        "rate not yet chosen; not started yet."]


def test_first_trials_note_orders_by_the_studys_last_25_trials_and_cites_its_agreement():
    note = full_scale.first_trials_note(_speeds(1, 300, 0.05), ROOM_CFG, _data())
    assert note.startswith("This run (1 run x 300 trials of 10 s per controller, 400 Hz physics): "
                           "over its last 25 trials hk walks at 0.050 and rl at 0.030 m/s, so hk "
                           "is ahead.")
    assert ("The full-scale run it is judged against, the new run (results/new), ends with hk "
            "ahead over trials 3801-4000. The classroom study ran this protocol 40 times (results/room, seed 1): hk was ahead over the last "
            "25 trials in 39 of 40 (Wilson 95 % 0.87-1.00).") in note
    assert "otherwise" not in note
    # hk behind over the last 25 trials: this run is one of the study's exceptions
    note = full_scale.first_trials_note(_speeds(1, 300, 0.025), ROOM_CFG, _data())
    assert "hk walks at 0.025 and rl at 0.030 m/s, so rl is ahead." in note
    assert "one of the few that order them otherwise (1 of 40 in the study)" in note


def test_first_trials_note_on_a_protocol_the_study_did_not_measure():
    note = full_scale.first_trials_note(_speeds(2, 50, 0.025), OTHER_CFG, _data())
    assert note.startswith("This run (2 runs x 50 trials of 10 s per controller, 400 Hz physics): "
                           "over its last 25 trials hk walks at 0.025 and rl at 0.030 m/s, so rl "
                           "is ahead. The classroom study did not measure this protocol")
    assert "The new run is, so far, with hk ahead, from trial 401 on: beyond the 50 trials" in note
    assert "The old run ends with hk ahead, from trial 2601 on: beyond the 50 trials here." in note
    assert "classroom study ran" not in note
    note = full_scale.first_trials_note(_speeds(2, 50, 0.05), OTHER_CFG, _data())
    assert "so hk is ahead" in note and "ends with" not in note  # nothing ends otherwise
    # a run shorter than the window is judged on all its trials
    short = {"rl": np.full((1, 10), 0.03), "hk": np.full((1, 10), 0.04)}
    assert "over its last 10 trials hk walks at 0.040" in full_scale.first_trials_note(
        short, SimpleNamespace(trial_duration=10.0, physics_hz=400), _data())


def test_the_shipped_data_loads_and_names_shipped_figures():
    data = full_scale.load()
    assert data["block"] == 200 and data["runs"]
    for run in data["runs"]:
        assert run["status"] in ("finished", "running", "not started")
        if run["figure"]:
            assert full_scale.figure_bytes(run["figure"])[:8] == b"\x89PNG\r\n\x1a\n"
        assert full_scale.run_lines(run)


def test_quickstart_part_copies_the_shipped_figures_and_wraps_plain_text(tmp_path, monkeypatch):
    from hkrl_edu import cli

    monkeypatch.setattr(full_scale, "load", _data)
    lines = cli._full_scale_lines(tmp_path, _speeds(1, 300, 0.05), ROOM_CFG)
    text = "\n".join(lines)
    assert (tmp_path / "full_scale_fig4_10runs_100hz.png").read_bytes() == \
        full_scale.figure_bytes("fig4_10runs_100hz.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["full_scale_fig4_10runs_100hz.png"]
    assert "still running: every run has 730 of its 4000 trials" in " ".join(text.split())
    assert "the next run (results/next): no figure yet, it is not started" in text
    assert "in 39 of 40 (Wilson 95 % 0.87-1.00)" in " ".join(text.split())
    assert "**" not in text and "decides:" not in text
    assert all(line.startswith("  ") and len(line) <= 98 for line in lines), text


@pytest.mark.parametrize("status", ["finished", "running", "not started"])
def test_every_state_reads_as_sentences(status):
    run = next(r for r in _data()["runs"] if r["status"] == status)
    for line in full_scale.run_lines(run):
        assert line[0].isupper() or line[:2] in ("hk", "rl"), line
        assert line.endswith((".", ":")), line
