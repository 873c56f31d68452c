"""Packaging: the wheel carries the package, its data and urdf/hexapod.urdf, and works installed;
the two tasks are registered with gymnasium; requires-python names what is tested."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tomllib
import warnings
import zipfile
from pathlib import Path

import pytest
from conftest import ROOT

PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


# ------------------------------------------------------------------------------------------------
# The wheel


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel built from this checkout (pip's isolated build: hatchling from the index)."""
    out = tmp_path_factory.mktemp("wheel")
    res = subprocess.run([sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "-q",
                          "-w", str(out)], capture_output=True, text=True, timeout=300)
    if res.returncode != 0 and "hatchling" in res.stderr and "satisf" in res.stderr:
        pytest.skip(f"the build backend (hatchling) cannot be installed here: {res.stderr[-300:]}")
    assert res.returncode == 0, res.stdout + res.stderr
    (path,) = out.glob("hkrl_edu-*.whl")
    return path


def test_urdf_is_no_python_package():
    assert not (ROOT / "urdf" / "__init__.py").exists()
    assert (ROOT / "urdf" / "hexapod.urdf").is_file()


def test_wheel_holds_every_subpackage_its_data_and_the_urdf(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "hkrl_edu/urdf/hexapod.urdf" in names
    assert not any(n.startswith("urdf/") for n in names), "no top-level urdf package"
    assert "hkrl_edu/equation_map.json" in names
    shipped_data = {p.relative_to(ROOT).as_posix() for p in (ROOT / "hkrl_edu" / "data").iterdir()}
    assert "hkrl_edu/data/fig4_full_scale.json" in shipped_data and shipped_data <= names
    modules = {p.relative_to(ROOT).as_posix() for p in (ROOT / "hkrl_edu").rglob("*.py")
               if "__pycache__" not in p.parts}
    assert modules <= names, f"missing from the wheel: {sorted(modules - names)}"
    shipped = zipfile.ZipFile(wheel).read("hkrl_edu/urdf/hexapod.urdf")
    assert shipped == (ROOT / "urdf" / "hexapod.urdf").read_bytes()
    entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
    assert "hkrl-edu = hkrl_edu.cli:main" in zipfile.ZipFile(wheel).read(entry_points).decode()


def _venv_seeing_this_environment(venv: Path) -> Path:
    """A fresh venv whose only extra path is this (the test) environment's site-packages.

    ``python -m venv --system-site-packages`` from inside a venv would expose the *base*
    interpreter's site-packages, which on a fresh machine hold none of the dependencies. Instead
    the new venv gets a ``.pth`` file naming the running interpreter's own site-packages: the
    dependencies come from the environment the tests were installed into, whatever the base
    interpreter holds, and the venv's own site-packages (where the wheel goes) comes first."""
    import site
    import sysconfig

    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True,
                   timeout=120)
    bindir = venv / ("Scripts" if os.name == "nt" else "bin")
    python = bindir / "python"
    purelib = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                             check=True, capture_output=True, text=True, timeout=60).stdout.strip()
    ours = [p for p in {*site.getsitepackages(), sysconfig.get_paths()["purelib"],
                        sysconfig.get_paths()["platlib"]} if Path(p).is_dir()]
    Path(purelib, "_test_env_dependencies.pth").write_text("\n".join(sorted(ours)) + "\n",
                                                           encoding="utf-8")
    return bindir


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory):
    """The wheel installed without dependencies in a fresh venv that sees the test environment's
    dependencies (numpy, pybullet, ...) but not the base interpreter's; returns ``(venv, bindir,
    env, work)``: ``work`` is a folder outside the checkout, ``env`` the environment without
    PYTHONPATH."""
    venv = tmp_path_factory.mktemp("installed") / "venv"
    bindir = _venv_seeing_this_environment(venv)
    # the test environment's pip installs into the new venv (it has none of its own)
    # --ignore-installed: the test environment's own hkrl-edu (visible through the .pth file)
    # must not satisfy the requirement, or pip installs nothing and no hkrl-edu script appears
    subprocess.run([sys.executable, "-m", "pip", "--python", str(bindir / "python"), "install",
                    "-q", "--no-deps", "--ignore-installed", str(wheel)],
                   check=True, capture_output=True, timeout=300)
    work = venv.parent / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return venv, bindir, env, work


def test_installed_wheel_runs_equations_and_a_hexapod_step(installed):
    """Run from outside the checkout: the table has its test and notebook columns, and the
    hexapod loads the URDF shipped in the wheel."""
    venv, bindir, env, work = installed
    python = bindir / "python"
    table = subprocess.run([str(bindir / "hkrl-edu"), "equations"], cwd=work, env=env,
                           capture_output=True, text=True, timeout=120, check=True).stdout
    assert re.search(r"^dC\s+hkrl_edu\.homeokinesis\.controller_update\n\s+test:\s+"
                     r"test_homeokinesis\.py::\s+test_dC", table, re.MULTILINE), table
    assert "02_homeokinesis.ipynb" in table
    code = (
        "import numpy as np, hkrl_edu\n"
        "from hkrl_edu.hexapod import HexapodEnv, urdf_path\n"
        "print(hkrl_edu.__file__); print(urdf_path())\n"
        "env = HexapodEnv(); obs, _ = env.reset(seed=0)\n"
        "obs, r, term, trunc, info = env.step(np.zeros(12, dtype=np.float32))\n"
        "assert obs.shape == (24,) and np.isfinite(obs).all() and np.isfinite(r)\n"
        "env.close(); print('ok')\n"
    )
    out = subprocess.run([str(python), "-c", code], cwd=work, env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    package, urdf, ok = out.stdout.split()[-3:]
    assert Path(package).is_relative_to(venv) and Path(urdf).is_relative_to(venv), out.stdout
    assert Path(urdf).parts[-3:] == ("hkrl_edu", "urdf", "hexapod.urdf") and ok == "ok"


QUICKSTART_PART = """\
import json, sys
from pathlib import Path
import hkrl_edu
from hkrl_edu.cli import _full_scale_lines
import numpy as np
from hkrl_edu.experiments import HexapodConfig, full_scale
cfg = HexapodConfig.at_scale("classroom")
speeds = {"rl": np.full((cfg.runs, cfg.trials), 0.03), "hk": np.full((cfg.runs, cfg.trials), 0.04)}
out = Path.cwd() / "q"
out.mkdir()
lines = _full_scale_lines(out, speeds, cfg)
print(json.dumps({"package": hkrl_edu.__file__, "lines": lines, "report": full_scale.report(),
                  "copied": sorted(p.name for p in out.iterdir())}))
"""


def test_installed_wheel_tells_the_committed_full_scale_runs_as_the_checkout_does(installed):
    """The quickstart's committed-results part, run from the installed wheel outside the
    checkout, reads the package data: the same sentences as the checkout's, a finished run said
    finished, and its figure copied byte for byte from the one results/ holds."""
    import json

    import numpy as np

    from hkrl_edu.cli import _full_scale_lines
    from hkrl_edu.experiments import HexapodConfig, full_scale

    venv, bindir, env, work = installed
    res = subprocess.run([str(bindir / "python"), "-c", QUICKSTART_PART], cwd=work, env=env,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    got = json.loads(res.stdout)
    assert Path(got["package"]).is_relative_to(venv)
    assert got["report"] == full_scale.report()  # the checkout's data: test_full_scale_summary
    data = full_scale.load()
    for run, paragraph in zip(data["runs"], got["report"]):
        folder = ROOT / run["folder"]
        if (folder / "hexapod.csv").exists():
            assert "; finished." in paragraph and run["result"]["reading"] in paragraph
            copied = work / "q" / f"full_scale_{run['figure']}"
            assert copied.read_bytes() == full_scale.figure_bytes(run["figure"])
        elif (folder / "parts").is_dir():
            assert f"every run has {run['trials_done']} of its" in paragraph
        else:
            assert "not started yet" in paragraph
    cfg = HexapodConfig.at_scale("classroom")
    speeds = {"rl": np.full((cfg.runs, cfg.trials), 0.03),
              "hk": np.full((cfg.runs, cfg.trials), 0.04)}
    (work / "m").mkdir()  # a name as long as "q": the lines wrap alike
    mine = _full_scale_lines(work / "m", speeds, cfg)
    assert [line.replace(str(work / "q"), "OUT") for line in got["lines"]] == \
        [line.replace(str(work / "m"), "OUT") for line in mine]
    assert not any("not here" in line or "installed without" in line for line in got["lines"])
    # the classroom study's count for the preset, from the installed package data
    room = data["classroom"]
    assert f"in {room['agree']} of {room['seeds']} (Wilson" in " ".join(" ".join(got["lines"]).split())


# ------------------------------------------------------------------------------------------------
# Python versions


def test_requires_python_admits_this_interpreter_and_names_only_what_is_tested():
    """pybullet 3.2.7 ships binary wheels for Python 3.11 only: that is what the suite runs on."""
    spec = PYPROJECT["project"]["requires-python"]
    assert spec.replace(" ", "") == ">=3.11,<3.12", spec
    assert sys.version_info[:2] == (3, 11)
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "3.12" in readme and "3.13" in readme, "README.md says what to do on 3.12 and 3.13"


# ------------------------------------------------------------------------------------------------
# Gymnasium registration


@pytest.mark.parametrize("env_id", ["hkrl_edu/PendulumSwingUp-v0", "hkrl_edu/Hexapod-v1"])
def test_gymnasium_make_gives_an_env_that_passes_check_env(env_id):
    gym = pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    import hkrl_edu

    assert env_id in hkrl_edu.GYM_ENVS
    env = gym.make(env_id)
    try:
        module, cls = hkrl_edu.GYM_ENVS[env_id].split(":")
        assert type(env.unwrapped).__name__ == cls and type(env.unwrapped).__module__ == module
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*infinity.*")  # the pendulum's omega
            warnings.filterwarnings("ignore", message=".*different from the unwrapped.*")
            check_env(env)
    finally:
        env.close()


def test_gymnasium_make_with_the_module_prefix_needs_no_import():
    pytest.importorskip("gymnasium")
    code = ("import gymnasium as gym\n"
            "env = gym.make('hkrl_edu:hkrl_edu/PendulumSwingUp-v0')\n"
            "obs, info = env.reset(seed=0); print(type(env.unwrapped).__name__, obs.shape)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["PendulumSwingUp", "(2,)"]
