"""The hexapod's numbers are held bitwise: short runs at 100, 200 and 400 Hz physics against CSVs
and learner digests written by the reference code, and a run interrupted by that code resumed by
this one.  The pendulum's short run is held too, so a change of its numbers is seen (and then
re-recorded on purpose, with Fig. 2 rerun)."""

from __future__ import annotations

import json
import shutil

import pytest
from _golden import (
    GOLDEN,
    HEXAPOD_ARGS,
    HEXAPOD_HZ,
    INTERRUPTED_HZ,
    hexapod_run,
    learner_digest,
    pendulum_run,
    run_cli,
)


def _this_machine_is_the_golden_one() -> None:
    """Bitwise equality holds per machine (numpy's SIMD kernels differ between CPUs): on another
    machine the golden files must first be re-recorded from the reference commit (machine.json
    says how). Skipped with that instruction rather than failed, so a new machine is not a red
    suite; the skip reason is shown by ``-ra``."""
    from hkrl_edu.experiments.runner import machine_info

    ref = json.loads((GOLDEN / "machine.json").read_text())
    here = machine_info()
    if (here["cpu"], here["numpy_simd"]) != (ref["cpu"], ref["numpy_simd"]):
        pytest.skip(f"golden files are from {ref['cpu']} {ref['numpy_simd']}, this is "
                    f"{here['cpu']} {here['numpy_simd']}: {ref['note']}")


def _same(out, name: str, task: str) -> None:
    _this_machine_is_the_golden_one()
    assert (out / f"{task}.csv").read_text() == (GOLDEN / f"{name}.csv").read_text()
    assert learner_digest(out / "parts") == json.loads((GOLDEN / f"{name}.digest.json").read_text())


@pytest.mark.parametrize("hz", HEXAPOD_HZ)
def test_hexapod_matches_golden(tmp_path, hz):
    _same(hexapod_run(hz, tmp_path / "out"), f"hexapod_{hz}hz", "hexapod")


def test_pendulum_matches_golden(tmp_path):
    _same(pendulum_run(tmp_path / "out"), "pendulum", "pendulum")


def test_resume_of_a_checkpoint_written_by_the_reference_code(tmp_path):
    """Checkpoints of the reference code (rl stopped after 1 of 3 trials, hk after 2; their
    results folder's flat hexapod.config.json) continue to the uninterrupted run's bits."""
    out = tmp_path / "out"
    shutil.copytree(GOLDEN / f"interrupted_{INTERRUPTED_HZ}hz", out)
    run_cli(["hexapod", *HEXAPOD_ARGS, "--set", f"physics_hz={INTERRUPTED_HZ}", "--out", str(out),
             "--resume"])
    _same(out, f"hexapod_{INTERRUPTED_HZ}hz", "hexapod")



def test_a_run_resumed_with_more_trials_continues_bitwise(tmp_path):
    """A finished 2-trial run resumed with --trials 3 equals the 3-trial run: its rows end at
    a trial boundary with the next trial's first command chosen, so going on is exact (the way
    a long run is extended)."""
    out = tmp_path / "out"
    args = [a if a != "3" else "2" for a in HEXAPOD_ARGS]  # --trials 2
    run_cli(["hexapod", *args, "--set", f"physics_hz={INTERRUPTED_HZ}", "--out", str(out)])
    run_cli(["hexapod", *HEXAPOD_ARGS, "--set", f"physics_hz={INTERRUPTED_HZ}", "--out", str(out),
             "--resume"])
    _same(out, f"hexapod_{INTERRUPTED_HZ}hz", "hexapod")
