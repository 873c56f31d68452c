"""``hkrl-edu quickstart`` end to end, at presets cut to a few trials: both experiments run and
write their folders, the hexapod figure's moving average is the classroom study's window, and the
note compares exactly the means over the run's last trials that the CSV holds, citing the study's
count when the protocol is the one it measured and saying so when it is not."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from hkrl_edu import plotting
from hkrl_edu.cli import main
from hkrl_edu.experiments import HexapodConfig, PendulumConfig, full_scale, load_csv
from hkrl_edu.experiments.stats import CLASSROOM_WINDOW

TINY_HEXAPOD = dict(runs=1, trials=3, trial_duration=0.5)


@pytest.fixture
def tiny_presets(monkeypatch):
    monkeypatch.setitem(PendulumConfig.SCALES, "classroom",
                        dict(experiments=2, trials=2, batch_size=2, trial_duration=1.0))
    monkeypatch.setitem(HexapodConfig.SCALES, "classroom", TINY_HEXAPOD)
    windows = []
    real = plotting.plot_hexapod

    def spy(data, path=None, every=None, window=50, cfg=None):
        windows.append(window)
        return real(data, path, every, window, cfg)

    monkeypatch.setattr(plotting, "plot_hexapod", spy)
    return windows


def _quickstart(out, capsys) -> str:
    assert main(["quickstart", "--out", str(out), "--no-progress", "--workers", "1"]) == 0
    return " ".join(capsys.readouterr().out.split())


def test_quickstart_writes_both_experiments_and_notes_a_protocol_the_study_did_not_measure(
        tmp_path, tiny_presets, capsys):
    text = _quickstart(tmp_path / "q", capsys)
    assert load_csv(tmp_path / "q" / "pendulum" / "pendulum.csv")["rl"].shape == (2, 2)
    speeds = load_csv(tmp_path / "q" / "hexapod" / "hexapod.csv")
    assert speeds["rl"].shape == speeds["hk"].shape == (1, 3)
    assert (tmp_path / "q" / "hexapod" / "hexapod.png").is_file()
    assert tiny_presets == [CLASSROOM_WINDOW]  # the figure's window is the note's
    m = {c: speeds[c][:, -3:].mean() for c in ("rl", "hk")}  # 3 trials: fewer than the window
    leader = "hk" if m["hk"] > m["rl"] else "rl"
    assert (f"This run (1 run x 3 trials of 0.5 s per controller, 400 Hz physics): over its last 3 "
            f"trials hk walks at {m['hk']:.3f} and rl at {m['rl']:.3f} m/s, so {leader} is "
            f"ahead. The classroom study did not measure this protocol") in text
    for run in full_scale.load()["runs"]:
        if run["figure"]:
            assert (tmp_path / "q" / f"full_scale_{run['figure']}").read_bytes() == \
                full_scale.figure_bytes(run["figure"])


def test_quickstart_cites_the_studys_count_for_the_protocol_it_measured(
        tmp_path, tiny_presets, capsys, monkeypatch):
    data = copy.deepcopy(full_scale.load())
    room = data["classroom"]
    room["protocol"] = dict(TINY_HEXAPOD, physics_hz=HexapodConfig().physics_hz)
    monkeypatch.setattr(full_scale, "load", lambda: data)
    text = _quickstart(tmp_path / "q", capsys)
    lo, hi = room["ci95"]
    assert (f"The classroom study ran this protocol {room['seeds']} times ({room['collection']}, "
            f"seed {room['collection_seed']}): {room['full']['leader']} was ahead over the last 3 "
            f"trials in {room['agree']} of {room['seeds']} (Wilson 95 % {lo:.2f}-{hi:.2f}).") in text
    assert "did not measure" not in text
    speeds = load_csv(tmp_path / "q" / "hexapod" / "hexapod.csv")
    ahead = "hk" if np.mean(speeds["hk"]) > np.mean(speeds["rl"]) else "rl"
    assert ("one of the few that order them otherwise" in text) == (ahead != room["full"]["leader"])
