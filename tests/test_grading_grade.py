"""grade(): a submission, equation by equation, whatever it does; the single-submission CLI."""

from __future__ import annotations

import csv
import json
import shutil
import time

import nbformat
import pytest
from _grading_support import NOTEBOOKS, STUDENT_SOLUTIONS, submission

from hkrl_edu.cli import main as cli_main
from hkrl_edu.equations import EQUATIONS
from hkrl_edu.grading import grade, make_assignment

LABELS = list(EQUATIONS)
GOOD_11 = "return r + ((1 - dt / tau) * V - V_prev) / dt"


@pytest.fixture(scope="module")
def repo_notebooks(tmp_path_factory):
    """The reference notebooks with exercises, and their student versions."""
    tmp = tmp_path_factory.mktemp("repo")
    paths = [NOTEBOOKS / n for n in ("01_continuous_rl.ipynb", "02_homeokinesis.ipynb",
                                     "03_pendulum.ipynb")]
    make_assignment(NOTEBOOKS, tmp / "student", verbose=False)
    return paths, tmp / "student"


def test_the_reference_notebooks_score_full_marks_and_their_student_versions_zero(repo_notebooks):
    paths, student = repo_notebooks
    seen = []
    for p in paths:
        ref = grade(p, timeout=60, source=NOTEBOOKS)
        assert ref.results and ref.total == ref.max_total == 4 * len(ref.results), ref.table()
        stu = grade(student / p.name, timeout=60, source=NOTEBOOKS)
        assert stu.total == 0 and [r.label for r in stu.results] == [r.label for r in ref.results]
        assert all(r.message == "not implemented yet" for r in stu.results), stu.table()
        seen += [r.label for r in ref.results]
    assert sorted(seen) == sorted(LABELS)  # all 21 exercises, each stubbed


def test_without_source_the_hidden_tests_are_left_out(repo_notebooks):
    rep = grade(repo_notebooks[0][2], timeout=60)
    assert rep.total == rep.max_total == 3 * len(rep.results)
    assert all("hidden" not in [f.family for f in r.families] for r in rep.results)


def test_a_hidden_test_failure_says_what_was_expected(tmp_path):
    # right on the check's cases, wrong for 225 basis functions (what the hidden test uses)
    cheat = ("if np.shape(dA_dw)[-1] == 225:\n    return 0 * dA_dw\n"
             "return eta_A * dt * np.expand_dims(delta * n, -1) * dA_dw")
    sub = submission(tmp_path / "01_continuous_rl.ipynb", {"3": cheat})
    rep = grade(sub, timeout=60, source=NOTEBOOKS)
    res = rep["3"]
    assert res.points == 3 and res.max_points == 4, rep.table()
    hidden = [f for f in res.families if f.family == "hidden tests"][0]
    assert hidden.message.startswith("case 'hidden test: 4 learners with 12 actor outputs each")
    assert "expected" in hidden.message and "got 0" in hidden.message
    # the source's other exercises are expected: the missing ones are reported
    assert rep["s"].message == "s is not defined" and rep["s"].max_points == 4


def test_an_exercise_whose_first_line_was_changed_is_found_with_the_source(repo_notebooks, tmp_path):
    path = tmp_path / "03_pendulum.ipynb"
    shutil.copy(repo_notebooks[1] / "03_pendulum.ipynb", path)
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.source.startswith("# Exercise: Eq. (11)"):
            cell.source = cell.source.replace("# Exercise: Eq. (11)\n", "").replace(
                "raise NotImplementedError()", GOOD_11)
    nbformat.write(nb, path)
    assert [r.label for r in grade(path, timeout=60).results] == ["12"]
    rep = grade(path, timeout=60, source=NOTEBOOKS)
    assert [r.label for r in rep.results] == ["11", "12"]
    assert rep["11"].passed and rep["11"].points == 4 and rep.total == 4, rep.table()


def test_syntax_errors_wrong_names_loops_crashes_and_recursion_zero_only_their_equation(tmp_path):
    sub = submission(tmp_path / "sub.ipynb", {
        "11": GOOD_11,
        "3": "return eta_A * dt * (delta * n)[..., None] * dA_dw)",       # unbalanced parenthesis
        "dC": "# Exercise: Eq. (dC)\ndef my_update(chi):\n    return chi",   # wrong name
        "4": "while True:\n    pass",                                      # an endless call
        "s": "import os\nos._exit(3)",                                     # kills the interpreter
        "E": "import faulthandler\nfaulthandler._sigsegv()",              # a segfault
        "1": "import ctypes\nreturn ctypes.string_at(0)",                  # a ctypes segfault
        "J": "return loop_jacobian(gp, C, D)",                             # endless recursion
        "12": "# Exercise: Eq. (12)\nwhile True:\n    pass",               # endless top level
    })
    t0 = time.monotonic()
    rep = grade(sub, timeout=2)
    assert time.monotonic() - t0 < 40, rep.table()
    assert rep["11"].passed and rep["11"].points == 3, rep.table()
    assert rep["3"].message.startswith("syntax error at line 5 of the Eq. (3) exercise cell")
    assert rep["dC"].message == "controller_update is not defined"
    assert "timed out after 2 s (an infinite loop?)" in rep["4"].message
    assert "not run: an earlier case of this equation timed out" in rep["4"].message
    assert "crashed (exit code 3)" in rep["s"].message
    assert "crashed (killed by SIGSEGV" in rep["E"].message
    assert "ctypes cannot be imported while grading" in rep["1"].message
    assert "raised RecursionError" in rep["J"].message and "calls itself" in rep["J"].message
    assert "the Eq. (12) exercise cell: timed out after 2 s" in rep["12"].message
    assert rep.total == 3 and rep.max_total == 27


def test_an_unreadable_notebook_is_reported(tmp_path):
    broken = tmp_path / "broken.ipynb"
    broken.write_text('{"cells": [{"source": "# Exercise: Eq. (3)\\n", ')
    rep = grade(broken, timeout=30)
    assert rep.error.startswith("could not read the notebook")
    assert [r.label for r in rep.results] == ["3"] and rep.total == 0


def test_a_module_submission_is_graded_by_function_name(tmp_path):
    mod = tmp_path / "solutions.py"
    wrong_dc = ("\ndef controller_update(chi, nu, eta, g, gp, x, D, eps_C=0.1):\n"
                "    return eps_C * np.einsum('...i,...j->...ji', chi, "
                "np.einsum('...ij,...j->...i', D, nu))\n")
    src = STUDENT_SOLUTIONS.replace("def controller_update", "def _unused_controller_update")
    src = src.replace("def td_error_euler", "def _renamed_td_error_euler")
    mod.write_text(src + wrong_dc + "\nimport threading, time\n"
                   "threading.Thread(target=time.sleep, args=(600,)).start()\n"
                   "from hkrl_edu.actor_critic import critic_update\n")
    t0 = time.monotonic()
    rep = grade(mod, timeout=30)
    assert time.monotonic() - t0 < 20  # the thread it left running is not waited for
    assert [r.label for r in rep.results] == LABELS
    assert rep["11"].message.startswith("td_error_euler is not defined\n(note: the module raised "
                                        "ImportError: hkrl_edu.actor_critic cannot be imported")
    assert not rep["dC"] and "transposed?" in rep["dC"].message
    # the import of the reference failed: its own critic_update is graded, with a note
    assert rep["12"].passed
    passed = {r.label for r in rep.results if r.passed}
    assert passed == set(LABELS) - {"11", "dC"}, rep.table()
    bad = tmp_path / "bad.py"
    bad.write_text("import numpy as np\n\ndef s(x)\n    return x\n")
    rep = grade(bad, timeout=30)
    assert rep.total == 0 and len(rep.results) == len(LABELS)
    assert all(r.message.startswith("syntax error at line 3 of the module") for r in rep.results)


def test_grade_validates_its_arguments(tmp_path):
    with pytest.raises(ValueError, match="existing .ipynb or .py"):
        grade(tmp_path / "nope.ipynb")
    (tmp_path / "x.txt").write_text("")
    with pytest.raises(ValueError, match=".ipynb notebook or a .py module"):
        grade(tmp_path / "x.txt")
    (tmp_path / "y.py").write_text("")
    with pytest.raises(ValueError, match="timeout"):
        grade(tmp_path / "y.py", timeout=0)
    with pytest.raises(ValueError, match="source must be"):
        grade(tmp_path / "y.py", source=tmp_path / "missing")


def test_cli_grade_one_submission_prints_a_table_and_writes_csv_and_json(tmp_path, capsys):
    sub = submission(tmp_path / "sub.ipynb", {"11": GOOD_11, "3": "raise NotImplementedError()"})
    args = ["assignment", "grade", str(sub), "--timeout", "30", "--points", "11=6"]
    assert cli_main(args + ["--report", str(tmp_path / "r.csv")]) == 0
    out = capsys.readouterr()
    assert "6/9 points" in out.out and "not implemented yet" in out.out
    assert "without --source the reference notebooks' hidden tests do not run" in out.err
    rows = list(csv.DictReader((tmp_path / "r.csv").open()))
    assert [(r["label"], r["points"], r["max_points"], r["passed"]) for r in rows] == [
        ("11", "6", "6", "1"), ("3", "0", "3", "0")]
    assert cli_main(args + ["--report", str(tmp_path / "r.json")]) == 0
    data = json.loads((tmp_path / "r.json").read_text())
    assert data["total"] == 6 and data["max_total"] == 9
    assert [f["family"] for f in data["results"][0]["families"]] == [
        "one sample", "batch", "edge cases"]
    assert cli_main(args + ["--report", str(tmp_path / "r.txt")]) == 2
    assert "--report must end in .csv or .json" in capsys.readouterr().err
