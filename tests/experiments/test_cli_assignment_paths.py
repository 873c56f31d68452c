"""hkrl-edu assignment: a --source that is no notebook, and an output under a file or in a
read-only folder, are refused before any work, in one line naming the path, exit 2, nothing
written. A read-only folder is a real one: a read-only bind mount (bubblewrap), which binds root
too (chmod does not)."""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest
from conftest import ROOT

from hkrl_edu.cli import main

NOTEBOOKS = ROOT / "notebooks"


def _files(folder):
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*"))


def _submission(tmp_path):
    sub = tmp_path / "sub.py"
    sub.write_text("def command(a, n, sigma, u_max=1.0):\n    return a\n")
    return sub


def test_grade_source_that_is_no_notebook_is_refused_naming_it(tmp_path, capsys):
    sub, readme = _submission(tmp_path), tmp_path / "README.md"
    readme.write_text("# not a notebook\n")
    before = _files(tmp_path)
    for source, why in ((readme, "is not a notebook (.ipynb)"), (tmp_path / "nope", "does not exist")):
        assert main(["assignment", "grade", str(sub), "--source", str(source),
                     "--python-guards-only"]) == 2
        err = capsys.readouterr().err.strip()
        assert err == (f"hkrl-edu assignment: error: --source {source} {why}: give the reference "
                       "notebooks, a folder or one .ipynb file")
    assert _files(tmp_path) == before


@pytest.mark.parametrize("option", ["--gradebook", "--messages", "--report"])
def test_grade_output_under_a_file_is_refused_naming_it(tmp_path, capsys, option):
    sub, blocker = _submission(tmp_path), tmp_path / "afile"
    blocker.write_text("x")
    before = _files(tmp_path)
    out = blocker / "out.csv"
    assert main(["assignment", "grade", str(sub), option, str(out), "--python-guards-only"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"hkrl-edu assignment: error: {option} {out}: {blocker} is a file, not a folder"]
    assert _files(tmp_path) == before


def test_make_out_under_a_file_is_refused_naming_it(tmp_path, capsys):
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    assert main(["assignment", "make", str(NOTEBOOKS), "--out", str(blocker / "student")]) == 2
    assert capsys.readouterr().err.strip() == (f"hkrl-edu assignment: error: --out "
                                               f"{blocker / 'student'}: {blocker} is a file, "
                                               "not a folder")
    assert _files(tmp_path) == ["afile"]


def _read_only(folder, *argv):
    """``python -m hkrl_edu ARGV`` with ``folder`` bound read-only (the rest as it is)."""
    bwrap = shutil.which("bwrap")
    if bwrap is None:
        pytest.skip("bubblewrap is not installed (.ci/run installs it)")
    cmd = [bwrap, "--bind", "/", "/", "--ro-bind", str(folder), str(folder), "--dev", "/dev",
           "--proc", "/proc", "--", sys.executable, "-m", "hkrl_edu", *argv]
    probe = subprocess.run([bwrap, "--bind", "/", "/", "--dev", "/dev", "--proc", "/proc", "--",
                            "true"], capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip(f"bubblewrap cannot make a mount namespace here: {probe.stderr.strip()}")
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def test_make_out_and_grade_gradebook_in_a_read_only_folder_are_refused(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    res = _read_only(ro, "assignment", "make", str(NOTEBOOKS), "--out", str(ro / "student"))
    assert res.returncode == 2, res.stderr
    assert res.stderr.strip() == (f"hkrl-edu assignment: error: --out {ro / 'student'}: the "
                                  f"folder {ro} is not writable")
    sub = _submission(tmp_path)
    res = _read_only(ro, "assignment", "grade", str(sub), "--gradebook", str(ro / "gb.csv"),
                     "--python-guards-only")
    assert res.returncode == 2, res.stderr
    assert res.stderr.strip().splitlines()[-1] == (f"hkrl-edu assignment: error: --gradebook "
                                                   f"{ro / 'gb.csv'}: the folder {ro} is not "
                                                   "writable")
    assert _files(ro) == []
