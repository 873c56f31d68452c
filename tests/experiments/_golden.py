"""The golden runs: short hexapod and pendulum runs through the command line, and the digest of
their learners' final state.  ``tests/experiments/test_golden.py`` holds the current code to the
files under ``tests/data/golden/``; ``python tests/experiments/_golden.py`` wrote them (only ever
from a commit whose numbers are the reference)."""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

GOLDEN = Path(__file__).resolve().parent.parent / "data" / "golden"
#: hexapod: 2 runs x 3 trials of 2 s per controller at each physics rate (Hz)
HEXAPOD_HZ = (100, 200, 400)
HEXAPOD_ARGS = ["--runs", "2", "--trials", "3", "--set", "trial_duration=2",
                "--set", "checkpoint_trials=1"]
#: pendulum: 3 experiments x 3 trials of 20 s per controller
PENDULUM_ARGS = ["--experiments", "3", "--trials", "3", "--set", "batch_size=3",
                 "--set", "checkpoint_steps=1000"]
#: the interrupted hexapod run (committed under tests/data/golden/interrupted_200hz): rl stopped
#: after 1 trial, hk after 2, each at a checkpoint
INTERRUPTED_HZ = 200
INTERRUPTED_STOPS = {"rl": 1, "hk": 2}

#: the learner arrays the digest covers, by part of the state: the weights and the models
_DIGEST_KEYS = {"ac": ("w_A", "w_V", "b_prev", "V_prev", "p_prev"),
                "hk": ("C", "C0", "D", "D0", "x_prev", "z_prev", "y_prev"),
                "noise": None}


def learner_digest(parts: Path) -> dict:
    """sha256 of every row's final learner arrays and next command, by checkpoint file name."""
    out = {}
    for f in sorted(Path(parts).glob("*.ckpt")):
        rows = pickle.loads(f.read_bytes())["rows"]
        h = hashlib.sha256()
        for idx in sorted(rows):
            row = rows[idx]
            h.update(np.ascontiguousarray(row["u"], dtype=float).tobytes())
            for part, keys in _DIGEST_KEYS.items():
                state = row["learner"].get(part)
                if state is None:
                    continue
                for k in (keys or sorted(state)):
                    h.update(np.ascontiguousarray(state[k], dtype=float).tobytes())
        out[f.name] = h.hexdigest()
    return out


def _machine_in(env: dict | None) -> dict:
    """machine_info() as a fresh interpreter with ``env``'s variables reports it."""
    code = ("import json; from hkrl_edu.experiments.runner import machine_info; "
            "print(json.dumps(machine_info()))")
    done = subprocess.run([sys.executable, "-c", code], env={**os.environ, **(env or {})},
                          capture_output=True, text=True, check=True)
    return json.loads(done.stdout)


def golden_machine_env(ref: dict, here: dict) -> dict | None:
    """The environment in which this machine computes the golden machine's bits, or None.

    ``{}`` on the golden machine itself. On the same CPU family with more SIMD extensions (say
    AVX-512 besides X86_V3), numpy can be told not to dispatch to the extra ones
    (``NPY_DISABLE_CPU_FEATURES``); that is returned if a fresh interpreter with it set reports
    the golden machine's extensions. None when this machine lacks one of them, or numpy refuses.
    """
    from hkrl_edu.experiments.runner import extra_simd

    key = ("cpu", "numpy_simd")
    if all(here[k] == ref[k] for k in key):
        return {}
    extra = extra_simd(ref, here)
    if not extra:
        return None
    env = {"NPY_DISABLE_CPU_FEATURES": " ".join(extra)}
    try:
        seen = _machine_in(env)
    except (subprocess.CalledProcessError, ValueError):
        return None
    return env if all(seen[k] == ref[k] for k in key) else None


def run_cli(argv: list, env: dict | None = None) -> None:
    """``hkrl-edu argv --no-progress``: in this process, or in a fresh interpreter when ``env``
    has variables to set (numpy reads its dispatch settings once, at import)."""
    argv = argv + ["--no-progress"]
    if env:
        done = subprocess.run([sys.executable, "-m", "hkrl_edu", *argv],
                              env={**os.environ, **env}, capture_output=True, text=True)
        rc, why = done.returncode, done.stderr[-2000:]
    else:
        from hkrl_edu.cli import main

        rc, why = main(argv), ""
    if rc not in (0, None):
        raise RuntimeError(f"hkrl-edu {' '.join(argv)} returned {rc}\n{why}")


def hexapod_run(hz: int, out: Path, env: dict | None = None) -> Path:
    run_cli(["hexapod", *HEXAPOD_ARGS, "--set", f"physics_hz={hz}", "--out", str(out)], env)
    return out


def pendulum_run(out: Path, env: dict | None = None) -> Path:
    run_cli(["pendulum", *PENDULUM_ARGS, "--out", str(out)], env)
    return out


def _write(out: Path, name: str, task: str) -> None:
    shutil.copy(out / f"{task}.csv", GOLDEN / f"{name}.csv")
    (GOLDEN / f"{name}.digest.json").write_text(
        json.dumps(learner_digest(out / "parts"), indent=1, sort_keys=True) + "\n")


def _interrupted(out: Path) -> None:
    """Today's code's checkpoints of an interrupted run (the format --resume must keep reading)."""
    from hkrl_edu.experiments.fig4 import HexapodConfig, hexapod_job
    from hkrl_edu.experiments.runner import _check_resume_config, prepare_out

    cfg = HexapodConfig(runs=2, trials=3, trial_duration=2.0, checkpoint_trials=1,
                        physics_hz=INTERRUPTED_HZ)
    prepare_out(out, False, False, "hexapod")
    _check_resume_config(out, "hexapod", cfg)  # writes hexapod.config.json as the CLI does
    for c, stop in INTERRUPTED_STOPS.items():
        try:
            hexapod_job(cfg, c, 0, 2, str(out), False, stop_after_trials=stop)
        except KeyboardInterrupt:
            pass


if __name__ == "__main__":  # pragma: no cover - run once, from the reference commit
    import tempfile

    GOLDEN.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for hz in HEXAPOD_HZ:
            _write(hexapod_run(hz, tmp / f"h{hz}"), f"hexapod_{hz}hz", "hexapod")
        _write(pendulum_run(tmp / "p"), "pendulum", "pendulum")
    dest = GOLDEN / f"interrupted_{INTERRUPTED_HZ}hz"
    if dest.exists():
        shutil.rmtree(dest)
    _interrupted(dest)
    for f in dest.glob("parts/*.npy"):
        f.unlink()
    print("wrote", GOLDEN, file=sys.stderr)
