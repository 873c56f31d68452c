"""analysis/full_scale_summary.py: the package data of the committed full-scale Fig. 4 runs is what
results/ gives (so it cannot go stale), and each state of a run (not started, running, finished)
is read as it is."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import ROOT, analysis_module

from hkrl_edu.experiments.checkpoints import write_row_checkpoint

fs = analysis_module("full_scale_summary")

SPEC = {"folder": "run", "label": "a run", "plan_before_data": True,
        "planned": {"runs": 2, "trials": 600, "trial_duration": 20.0, "seed": 0},
        "figure_source": "run/hexapod.png", "figure": "fig4_run.png"}


def test_the_shipped_data_is_what_the_committed_results_give():
    out_of_date = fs.stale()
    assert out_of_date == [], (f"{out_of_date}: run `python analysis/full_scale_summary.py` "
                               "and commit hkrl_edu/data/ with the results it reads")
    shipped = json.loads((ROOT / "hkrl_edu" / "data" / fs.NAME).read_text())
    assert [r["folder"] for r in shipped["runs"]] == [s["folder"] for s in fs.RUNS]
    for run in shipped["runs"]:
        folder = ROOT / run["folder"]
        if run["status"] == "finished":
            assert (folder / "hexapod.csv").is_file() and run["trials_done"] == 4000
            assert (ROOT / "hkrl_edu" / "data" / run["figure"]).is_file()
        elif run["status"] == "running":
            assert (folder / "parts").is_dir() and not (folder / "hexapod.csv").exists()
        else:
            assert not folder.exists()


def _config(folder, runs, trials, hz=400):
    folder.mkdir(parents=True)
    cfg = {"runs": runs, "trials": trials, "trial_duration": 20.0, "seed": 0, "physics_hz": hz,
           "ac": {"dt": 0.02}, "hk": {"eps_C": 0.1}}  # nested, as the current code writes it
    (folder / "hexapod.config.json").write_text(json.dumps(cfg))


def _speeds(runs, trials, rng, lead_from=401):
    rl = 0.03 + 0.001 * rng.random((runs, trials))
    hk = 0.02 + 0.001 * rng.random((runs, trials))
    hk[:, lead_from - 1:] += 0.05  # hk ahead from trial lead_from on
    return {"rl": rl, "hk": hk}


def test_a_folder_not_there_is_not_started_with_the_planned_protocol(tmp_path):
    entry = fs.summarise(tmp_path, SPEC)
    assert entry["status"] == "not started" and entry["trials_done"] == 0
    assert entry["protocol"] == SPEC["planned"] and entry["physics_hz"] is None
    assert entry["result"] is None and entry["ahead"] is None and entry["figure"] is None


def test_a_running_folder_counts_the_trials_every_run_has_at_its_checkpoints(tmp_path):
    folder = tmp_path / "run"
    _config(folder, runs=2, trials=600)
    parts = folder / "parts"
    parts.mkdir()
    data = _speeds(2, 600, np.random.default_rng(0), lead_from=201)
    # rl's runs reached trials 500 and 430, hk's 450 and 460; each CSV has rows past its checkpoint
    reached = {"rl": (500, 430), "hk": (450, 460)}
    for c, done in reached.items():
        rows = "".join(f"{c},{r},{t + 1},{data[c][r, t]:.6f}\n" for r in (0, 1)
                       for t in range(done[r] + 3))
        (parts / f"{c}_0-1.csv").write_text("controller,run,trial,mean_speed\n" + rows)
        write_row_checkpoint(parts / f"{c}_0-1.ckpt",
                             {r: {"trial": done[r], "progress": done[r]} for r in (0, 1)})
    entry = fs.summarise(tmp_path, SPEC)
    assert entry["status"] == "running" and entry["trials_done"] == 430
    assert entry["protocol"] == {"runs": 2, "trials": 600, "trial_duration": 20.0, "seed": 0}
    assert entry["physics_hz"] == 400 and entry["result"] is None and entry["figure"] is None
    # two complete 200-trial blocks of the 430 trials: rl ahead in the first, hk in the second
    cut = {c: np.round(a[:, :400], 6) for c, a in data.items()}
    for c in ("rl", "hk"):
        assert entry["block_means"][c] == pytest.approx([cut[c][:, :200].mean(),
                                                         cut[c][:, 200:400].mean()], rel=1e-5)
    assert entry["ahead"] == {"controller": "hk", "from_trial": 201, "block": 200,
                              "through_trial": 400}


def test_a_finished_folder_carries_the_whole_claim_test_and_its_figure(tmp_path):
    from hkrl_edu.experiments.stats import fig4_claim

    folder = tmp_path / "run"
    _config(folder, runs=3, trials=600)
    data = _speeds(3, 600, np.random.default_rng(1))
    rows = "".join(f"{c},{r},{t + 1},{float(a[r, t])!r}\n" for c, a in data.items() for r in range(3)
                   for t in range(600))
    (folder / "hexapod.csv").write_text("controller,run,trial,mean_speed\n" + rows)
    entry = fs.summarise(tmp_path, SPEC)
    assert entry["status"] == "finished" and entry["trials_done"] == 600
    assert entry["figure"] is None  # no figure written: none named
    claim = fig4_claim(data)
    r = entry["result"]
    assert r["reading"] == claim["reading"] and r["n_hk"] == 3
    assert r["B"]["trials"] == "401-600" and r["A"]["trials"] == "1-600"
    assert r["B"]["U"] == 9.0 and r["B"]["hk_above_best_rl"] == 3  # every hk run above every rl
    assert r["B"]["p"] == pytest.approx(claim["windows"]["B"]["mann_whitney"]["p"], rel=1e-3)
    assert r["B"]["mean"]["hk"] == pytest.approx(data["hk"][:, 400:].mean(), rel=1e-5)
    assert entry["ahead"] == {"controller": "hk", "from_trial": 401, "block": 200,
                              "through_trial": 600}
    (folder / "hexapod.png").write_bytes(b"png")
    assert fs.summarise(tmp_path, SPEC)["figure"] == "fig4_run.png"


def test_ahead_names_the_leader_of_the_last_block_and_the_block_it_leads_from():
    rl = np.ones((2, 8))
    hk = np.array([[0, 0, 2, 2, 0, 0, 2, 2], [0, 0, 2, 2, 2, 2, 2, 2]], float)
    # blocks of 2: hk - rl = -1, 1, 0, 1 -> hk ahead in the last block, from trial 7 on
    assert fs.ahead({"rl": rl, "hk": hk}, block=2) == {"controller": "hk", "from_trial": 7,
                                                        "block": 2, "through_trial": 8}
    assert fs.ahead({"rl": hk, "hk": rl}, block=2)["controller"] == "rl"
    assert fs.ahead({"rl": rl, "hk": hk}, block=3)["through_trial"] == 6  # the last block of 2 is cut
    assert fs.ahead({"rl": rl[:, :1], "hk": hk[:, :1]}, block=2) is None


def _finished(folder, data, trial_duration=20.0, seed=0, hz=400):
    folder.mkdir(parents=True)
    runs, trials = data["rl"].shape
    cfg = {"runs": runs, "trials": trials, "trial_duration": trial_duration, "seed": seed,
           "physics_hz": hz, "ac": {"dt": 0.02}, "hk": {"eps_C": 0.1}}
    (folder / "hexapod.config.json").write_text(json.dumps(cfg))
    rows = "".join(f"{c},{r},{t + 1},{float(a[r, t])!r}\n" for c, a in data.items()
                   for r in range(runs) for t in range(trials))
    (folder / "hexapod.csv").write_text("controller,run,trial,mean_speed\n" + rows)


def test_classroom_counts_the_seeds_of_the_preset_that_order_the_learners_as_the_full_run_ends(
        tmp_path):
    from hkrl_edu.experiments import HexapodConfig

    preset = HexapodConfig.at_scale("classroom")
    R, T = preset.runs, preset.trials
    # the full run: hk ahead over its last 200 trials only
    _finished(tmp_path / "full", _speeds(3, 600, np.random.default_rng(2)))
    # the collection: 5 seeds of the preset; rl ahead up to trial T - 25, then hk ahead over the
    # last 25 trials in seeds 0-2 only (a window of more than 25 trials would see rl ahead in all)
    rl = np.full((5 * R, T + 20), 0.03)
    hk = np.full((5 * R, T + 20), 0.02)
    hk[: 3 * R, T - 25:T] = 0.05
    _finished(tmp_path / "room", {"rl": rl, "hk": hk}, preset.trial_duration, 1, preset.physics_hz)
    room = fs.classroom(tmp_path, "room", "full")
    assert (room["seeds"], room["agree"]) == (5, 3)
    assert room["full"] == {"folder": "full", "trials": "401-600", "leader": "hk"}
    assert room["window"] == 25 and room["collection_seed"] == 1 and room["collection_runs"] == 5 * R
    assert room["protocol"] == {"runs": R, "trials": T, "trial_duration": preset.trial_duration,
                                "physics_hz": preset.physics_hz}
    assert room["ci95"] == pytest.approx([0.2307, 0.8824], abs=1e-4)  # Wilson, 3 of 5
    # the full run with rl ahead at the end: the other two seeds agree
    _finished(tmp_path / "flip", {"rl": _speeds(3, 600, np.random.default_rng(2))["hk"],
                                  "hk": _speeds(3, 600, np.random.default_rng(2))["rl"]})
    flip = fs.classroom(tmp_path, "room", "flip")
    assert flip["full"]["leader"] == "rl" and flip["agree"] == 2


def test_classroom_refuses_a_collection_at_another_trial_length(tmp_path):
    _finished(tmp_path / "full", _speeds(3, 600, np.random.default_rng(2)))
    _finished(tmp_path / "room", _speeds(4, 400, np.random.default_rng(3)), trial_duration=20.0)
    with pytest.raises(ValueError, match="trial_duration"):
        fs.classroom(tmp_path, "room", "full")
