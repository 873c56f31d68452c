"""The gait metrics of benchmarks/probe_anatomy.py on synthetic joint trajectories with known answers."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from hkrl_edu.hexapod import AXIS_LIMITS, tripod_gait

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def anatomy():
    spec = importlib.util.spec_from_file_location("probe_anatomy",
                                                  ROOT / "benchmarks" / "probe_anatomy.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _run(anatomy, theta, hz=50):
    omega = np.gradient(theta, 1.0 / hz, axis=0)
    U = theta / AXIS_LIMITS
    zeros = np.zeros_like(U)
    return anatomy._metrics(U, zeros, np.zeros(len(U)), U, theta, omega, 0.0, hz)


def test_ideal_tripod_has_tripod_index_two_and_coherent_cycles(anatomy):
    t = np.arange(1000) / 50.0
    theta = 0.5 * tripod_gait(t, frequency=1.5) * AXIS_LIMITS
    m = _run(anatomy, theta)
    assert m["tripod"] == pytest.approx(2.0, abs=1e-9)
    assert m["coherence"] == pytest.approx(1.0, abs=1e-3)  # lift = swing's velocity, in phase
    assert m["f_swing"] == pytest.approx(1.5, abs=0.05)
    assert m["amp_swing"] == pytest.approx(0.5 / math.sqrt(2), rel=1e-2)  # std of 0.5 sin
    assert m["lift_up"] == pytest.approx(0.0, abs=1e-2)
    assert m["rms_du"] > 0


def test_independent_noise_has_no_pattern_and_posture_is_signed(anatomy):
    rng = np.random.default_rng(0)
    theta = 0.2 * rng.standard_normal((20000, 12)) * AXIS_LIMITS
    theta[:, 0::2] += 0.5 * AXIS_LIMITS[0::2]  # every foot held half-way up
    m = _run(anatomy, theta)
    assert abs(m["tripod"]) < 0.05
    assert m["coherence"] < 0.05
    assert m["lift_up"] == pytest.approx(0.5, abs=0.01)


def test_report_partial_reads_rows_to_the_checkpoint_and_gives_t_intervals(tmp_path, capsys):
    import pickle

    spec = importlib.util.spec_from_file_location("report_partial",
                                                  ROOT / "benchmarks" / "report_partial.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    parts = tmp_path / "parts"
    parts.mkdir()
    for run, level in enumerate((1.0, 2.0, 3.0)):
        rows = "".join(f"rl,{run},{t},{level}\n" for t in range(1, 5))
        text = "controller,experiment,trial,speed\n" + rows
        (parts / f"rl_{run}.csv").write_text(text + "rl,0,5,99.0\n")  # a row after the checkpoint
        ck = {"csv_offset": len(text.encode()), "counts": None}
        (parts / f"rl_{run}.ckpt").write_bytes(pickle.dumps(ck))
    mod.main([str(tmp_path), "--window", "2"])
    out = capsys.readouterr().out
    assert "rl_0 4, rl_1 4, rl_2 4" in out  # the row past the checkpoint is not counted
    half = 4.302653 / math.sqrt(3)  # t_{0.975, 2} s / sqrt(3) with s = 1
    assert f"| 1-2 | 2.0000 +- {half:.4f} (1.0000 / 2.0000 / 3.0000) |" in out
    assert "| 3-4 |" in out and "| 5-6 |" not in out
