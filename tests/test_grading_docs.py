"""Every recipe in docs/teaching.md runs as written: its bash and python blocks, in order, in a
folder with the reference notebooks in notebooks/ and two submissions in submissions/ (alice: the
reference notebook 03, bob: its student version).  A block after ``<!-- slow -->`` (nbgrader's
command line, about a minute) runs in the slow test only."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from _grading_support import NOTEBOOKS, ROOT

from hkrl_edu.equations import EQUATIONS
from hkrl_edu.grading import TOLERANCES, make_assignment
from hkrl_edu.grading.cases import tolerance

DOC = ROOT / "docs" / "teaching.md"
BLOCK = re.compile(r"(<!-- slow -->\s*\n)?```(bash|python)\n(.*?)```", re.DOTALL)


def _blocks():
    return [(bool(m.group(1)), m.group(2), m.group(3)) for m in BLOCK.finditer(DOC.read_text())]


def _folder(tmp_path: Path) -> Path:
    shutil.copytree(NOTEBOOKS, tmp_path / "notebooks")
    (tmp_path / "submissions").mkdir()
    shutil.copy(NOTEBOOKS / "03_pendulum.ipynb", tmp_path / "submissions" / "alice.ipynb")
    make_assignment(NOTEBOOKS / "03_pendulum.ipynb", tmp_path / "stu", verbose=False)
    shutil.copy(tmp_path / "stu" / "03_pendulum.ipynb", tmp_path / "submissions" / "bob.ipynb")
    return tmp_path


def _run(tmp_path: Path, with_slow: bool) -> list[str]:
    outputs = []
    for i, (slow, lang, code) in enumerate(_blocks()):
        if slow and not with_slow:
            continue
        if lang == "bash":
            cmd = ["bash", "-e", "-o", "pipefail", "-c", code]
        else:
            script = tmp_path / f"recipe_{i}.py"
            script.write_text(code)
            cmd = [sys.executable, str(script)]
        proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=900)
        assert proc.returncode == 0, f"block {i} of teaching.md failed:\n{code}\n{proc.stderr[-3000:]}"
        outputs.append(proc.stdout)
    return outputs


def test_the_recipes_in_teaching_md_run_as_written(tmp_path):
    blocks = _blocks()
    assert sum(lang == "bash" for _, lang, _ in blocks) >= 5
    assert sum(lang == "python" for _, lang, _ in blocks) >= 3
    out = "\n".join(_run(_folder(tmp_path), with_slow=False))
    assert (tmp_path / "student" / "01_continuous_rl.ipynb").is_file()
    rows = (tmp_path / "grades.csv").read_text().splitlines()[1:]
    assert [r.split(",")[:6] for r in rows] == [["alice", "4", "4", "8", "8", "bubblewrap"],
                                                ["bob", "0", "0", "0", "8", "bubblewrap"]]
    # alice handed in the reference notebook itself: flagged for the teacher
    assert "is the reference implementation up to names and layout" in rows[0]
    assert rows[1].endswith(",bubblewrap,")
    assert "8/8 alice" in out and "bob,submissions/bob.ipynb,11,0,4,not implemented yet" in out
    assert (tmp_path / "reports" / "alice.csv").is_file()
    assert (tmp_path / "reports" / "alice.json").is_file()


@pytest.mark.slow
def test_the_recipes_in_teaching_md_run_as_written_with_nbgrader(tmp_path):
    pytest.importorskip("nbgrader")
    _run(_folder(tmp_path), with_slow=True)
    grades = (tmp_path / "course" / "grades.csv").read_text().splitlines()
    rows = [line.split(",") for line in grades[1:]]
    scores = {r[3]: (r[-2], r[-1]) for r in rows}  # student_id: (score, max_score)
    assert scores == {"carol": ("0.0", "8.0"), "dave": ("8.0", "8.0")}, grades


def test_the_tolerance_table_is_the_code_s():
    rows = re.findall(r"^\| ([\w, ]+) \| ([0-9.e+-]+) \| ([0-9.e+-]+) \|$", DOC.read_text(), re.M)
    seen = {}
    for labels, rtol, atol in rows:
        for label in (x.strip() for x in labels.split(",")):
            seen[label] = (float(rtol), float(atol))
    assert sorted(seen) == sorted(EQUATIONS)
    assert all(seen[label] == tolerance(label) for label in EQUATIONS), seen
    assert set(TOLERANCES) <= set(EQUATIONS)
