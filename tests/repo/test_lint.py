"""The code and the notebooks pass the project's lint rules (pyproject.toml [tool.ruff.lint])."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT


def test_ruff_check_is_clean():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(ruff).exists():
        pytest.skip("ruff is not installed (it is in the dev extra)")
    res = subprocess.run([ruff, "check", "hkrl_edu", "tests", "benchmarks", "analysis", "notebooks"], cwd=ROOT,
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
