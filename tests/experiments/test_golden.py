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
    golden_machine_env,
    hexapod_run,
    learner_digest,
    pendulum_run,
    run_cli,
)


@pytest.fixture(scope="module")
def golden_env() -> dict:
    """The environment in which this machine computes the golden machine's bits.

    Bitwise equality holds per machine (numpy's SIMD kernels differ between CPUs). On the golden
    machine that is ``{}``; on one with more SIMD extensions of the same family, numpy is told
    not to use the extra ones (``golden_machine_env``) and the runs go through a fresh
    interpreter. Elsewhere the golden files must first be re-recorded from the reference commit
    (machine.json says how): skipped with that instruction rather than failed, so a new machine
    is not a red suite; the skip reason is shown by ``-ra``."""
    from hkrl_edu.experiments.runner import machine_info

    ref = json.loads((GOLDEN / "machine.json").read_text())
    here = machine_info()
    env = golden_machine_env(ref, here)
    if env is None:
        pytest.skip(f"golden files are from {ref['cpu']} {ref['numpy_simd']}, this is "
                    f"{here['cpu']} {here['numpy_simd']}: {ref['note']}")
    return env


def _same(out, name: str, task: str) -> None:
    assert (out / f"{task}.csv").read_text() == (GOLDEN / f"{name}.csv").read_text()
    assert learner_digest(out / "parts") == json.loads((GOLDEN / f"{name}.digest.json").read_text())


@pytest.mark.parametrize("hz", HEXAPOD_HZ)
def test_hexapod_matches_golden(tmp_path, hz, golden_env):
    _same(hexapod_run(hz, tmp_path / "out", golden_env), f"hexapod_{hz}hz", "hexapod")


def test_pendulum_matches_golden(tmp_path, golden_env):
    _same(pendulum_run(tmp_path / "out", golden_env), "pendulum", "pendulum")


def test_resume_of_a_checkpoint_written_by_the_reference_code(tmp_path, golden_env):
    """Checkpoints of the reference code (rl stopped after 1 of 3 trials, hk after 2; their
    results folder's flat hexapod.config.json) continue to the uninterrupted run's bits."""
    out = tmp_path / "out"
    shutil.copytree(GOLDEN / f"interrupted_{INTERRUPTED_HZ}hz", out)
    run_cli(["hexapod", *HEXAPOD_ARGS, "--set", f"physics_hz={INTERRUPTED_HZ}", "--out", str(out),
             "--resume"], golden_env)
    _same(out, f"hexapod_{INTERRUPTED_HZ}hz", "hexapod")


def test_a_run_resumed_with_more_trials_continues_bitwise(tmp_path, golden_env):
    """A finished 2-trial run resumed with --trials 3 equals the 3-trial run: its rows end at
    a trial boundary with the next trial's first command chosen, so going on is exact (the way
    a long run is extended)."""
    out = tmp_path / "out"
    args = [a if a != "3" else "2" for a in HEXAPOD_ARGS]  # --trials 2
    run_cli(["hexapod", *args, "--set", f"physics_hz={INTERRUPTED_HZ}", "--out", str(out)],
            golden_env)
    run_cli(["hexapod", *HEXAPOD_ARGS, "--set", f"physics_hz={INTERRUPTED_HZ}", "--out", str(out),
             "--resume"], golden_env)
    _same(out, f"hexapod_{INTERRUPTED_HZ}hz", "hexapod")


def test_golden_machine_env_only_narrows_to_the_golden_machine():
    """{} on the golden machine; None for another CPU or a missing extension; on a superset of
    the golden extensions, the variable that makes a fresh numpy report exactly the golden ones."""
    from hkrl_edu.experiments.runner import machine_info

    here = machine_info()
    assert golden_machine_env(dict(here), here) == {}
    assert golden_machine_env(dict(here, cpu=here["cpu"] + " (other)"), here) is None
    assert golden_machine_env(dict(here, numpy_simd=[*here["numpy_simd"], "NO_SUCH_EXT"]),
                              here) is None
    if len(here["numpy_simd"]) < 2:
        pytest.skip(f"this CPU's numpy finds one SIMD group ({here['numpy_simd']}): nothing to narrow")
    ref = dict(here, numpy_simd=here["numpy_simd"][:1])
    env = golden_machine_env(ref, here)
    assert env == {"NPY_DISABLE_CPU_FEATURES": " ".join(here["numpy_simd"][1:])}
