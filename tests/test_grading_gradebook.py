"""A class at once: the gradebook (one row per student, one column per equation) and the
messages file (one line each)."""

from __future__ import annotations

import csv

import pytest
from _grading_support import NOTEBOOKS, submission

from hkrl_edu.cli import main as cli_main
from hkrl_edu.grading.gradebook import MESSAGE_COLUMNS, student_names

GOOD_11 = "return r + ((1 - dt / tau) * V - V_prev) / dt"
GOOD_12 = ("d = np.asarray(delta)\n"
           "return eta_C * dt * d.reshape(d.shape + (1,) * (np.ndim(dV_dw_prev) - d.ndim)) * dV_dw_prev")
ONE_SAMPLE_12 = "return eta_C * dt * delta * np.asarray(dV_dw_prev)"


@pytest.fixture(scope="module")
def class_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("class")
    submission(d / "submissions" / "alice.ipynb", {"11": GOOD_11, "12": GOOD_12})
    submission(d / "submissions" / "bob.ipynb", {"11": "return r - V / dt", "12": ONE_SAMPLE_12})
    submission(d / "submissions" / "carol.ipynb", {"11": "raise NotImplementedError()",
                                                   "12": "raise NotImplementedError()"})
    return d


def test_grade_a_class_into_a_gradebook_and_a_messages_file(class_dir, capsys):
    subs = sorted(str(p) for p in (class_dir / "submissions").glob("*.ipynb"))
    book = class_dir / "grades.csv"
    assert cli_main(["assignment", "grade", *subs, "--source", str(NOTEBOOKS), "--gradebook",
                     str(book), "--timeout", "30"]) == 0
    out = capsys.readouterr().out
    assert "alice: 8/8 points" in out and f"wrote {book}" in out
    rows = list(csv.DictReader(book.open()))
    assert list(rows[0]) == ["student", "eq_11", "eq_12", "total", "max_total", "isolation", "flags"]
    assert {r["isolation"] for r in rows} == {"bubblewrap"}
    got = {r["student"]: (r["eq_11"], r["eq_12"], r["total"], r["max_total"]) for r in rows}
    # bob's Eq. (12) handles one sample and the edge cases, not a batch: partial credit
    assert got == {"alice": ("4", "4", "8", "8"), "bob": ("0", "2", "2", "8"),
                   "carol": ("0", "0", "0", "8")}
    lines = (class_dir / "grades_messages.csv").read_text().splitlines()
    assert lines[0] == ",".join(MESSAGE_COLUMNS)
    msgs = list(csv.DictReader(lines))
    assert len(msgs) == len(lines) - 1 == 4  # one line each: no message spans two
    assert {(m["student"], m["label"]) for m in msgs} == {
        ("bob", "11"), ("bob", "12"), ("carol", "11"), ("carol", "12")}
    carol = [m for m in msgs if m["student"] == "carol"][0]
    assert carol["message"] == "not implemented yet" and carol["points"] == "0"
    bob12 = [m for m in msgs if m["student"] == "bob" and m["label"] == "12"][0]
    assert bob12["message"].startswith("one sample: passed") and " | batch: FAILED: " in bob12["message"]


def test_student_names_from_file_or_folder(tmp_path):
    assert student_names([tmp_path / "a.ipynb", tmp_path / "b.ipynb"]) == ["a", "b"]
    paths = [tmp_path / "alice" / "01.ipynb", tmp_path / "bob" / "01.ipynb"]
    assert student_names(paths) == ["alice", "bob"]
    assert student_names(paths, "stem") == ["01", "01"]
    # nbgrader's layout: submitted/<student>/<assignment>/, the assignment names nobody
    nbg = [tmp_path / "submitted" / s / "ps" / "03.ipynb" for s in ("alice", "bob")]
    assert student_names(nbg) == ["alice", "bob"]
    with pytest.raises(ValueError, match="auto, stem or folder"):
        student_names(paths, "name")


def test_several_notebooks_of_one_student_make_one_row(tmp_path, capsys):
    for who in ("alice", "bob"):
        submission(tmp_path / who / "03_pendulum.ipynb", {"11": GOOD_11, "12": GOOD_12})
        submission(tmp_path / who / "01_continuous_rl.ipynb", {"E": "return np.sum(nu * nu, -1)"})
    subs = sorted(str(p) for p in tmp_path.glob("*/*.ipynb"))
    assert cli_main(["assignment", "grade", *subs, "--gradebook", str(tmp_path / "g.csv"),
                     "--messages", str(tmp_path / "m.csv")]) == 0
    assert "hidden tests do not run" in capsys.readouterr().err
    rows = list(csv.DictReader((tmp_path / "g.csv").open()))
    assert [r["student"] for r in rows] == ["alice", "bob"]
    assert list(rows[0]) == ["student", "eq_E", "eq_11", "eq_12", "total", "max_total", "isolation",
                            "flags"]
    assert rows[0]["total"] == rows[0]["max_total"] == "9"
    assert (tmp_path / "m.csv").read_text().splitlines() == [",".join(MESSAGE_COLUMNS)]
    assert cli_main(["assignment", "grade", *subs, "--report", str(tmp_path / "r.csv")]) == 2


def test_an_exercise_outside_the_assignment_changes_nobody_s_maximum(tmp_path, capsys):
    src = tmp_path / "ref"
    src.mkdir()
    (src / "03_pendulum.ipynb").write_bytes((NOTEBOOKS / "03_pendulum.ipynb").read_bytes())
    subs = tmp_path / "subs"
    submission(subs / "alice.ipynb", {"11": GOOD_11, "12": GOOD_12})
    submission(subs / "mallory.ipynb", {"11": GOOD_11, "12": GOOD_12,
                                        "E": "return np.sum(nu * nu, -1)"})
    paths = sorted(str(p) for p in subs.glob("*.ipynb"))
    book = tmp_path / "g.csv"
    assert cli_main(["assignment", "grade", *paths, "--source", str(src), "--gradebook",
                     str(book)]) == 0
    rows = {r["student"]: r for r in csv.DictReader(book.open())}
    assert list(rows["alice"])[:5] == ["student", "eq_11", "eq_12", "total", "max_total"]
    assert {r["max_total"] for r in rows.values()} == {"8"}
    msgs = (tmp_path / "g_messages.csv").read_text()
    assert f"mallory,{paths[1]},E,0,0,not graded: Eq. (E) is not part of the assignment" in msgs
    # without the reference notebooks: the equations at least half the class answers
    submission(subs / "carol.ipynb", {"11": GOOD_11, "12": GOOD_12})
    paths = sorted(str(p) for p in subs.glob("*.ipynb"))
    assert cli_main(["assignment", "grade", *paths, "--gradebook", str(book)]) == 0
    rows = list(csv.DictReader(book.open()))
    assert len(rows) == 3 and "eq_E" not in rows[0] and {r["max_total"] for r in rows} == {"6"}
    assert "not counted: Eq. (E) is not part of the assignment" in (
        tmp_path / "g_messages.csv").read_text()


def test_a_submission_that_breaks_the_grader_scores_zero_and_the_run_goes_on(
        class_dir, tmp_path, monkeypatch, capsys):
    import importlib

    grade_mod = importlib.import_module("hkrl_edu.grading.grade")
    real = grade_mod.grade

    def flaky(path, **kwargs):
        if "bob" in str(path):
            raise RecursionError("maximum recursion depth exceeded")
        return real(path, **kwargs)

    monkeypatch.setattr(grade_mod, "grade", flaky)
    subs = sorted(str(p) for p in (class_dir / "submissions").glob("*.ipynb"))
    book = tmp_path / "g.csv"
    assert cli_main(["assignment", "grade", *subs, "--gradebook", str(book)]) == 0
    rows = {r["student"]: r for r in csv.DictReader(book.open())}
    assert rows["alice"]["total"] == "6" and rows["bob"]["total"] == "0", rows
    assert rows["bob"]["max_total"] == rows["alice"]["max_total"] == "6"
    msgs = (tmp_path / "g_messages.csv").read_text()
    assert "the grader failed on this submission (RecursionError" in msgs
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.csv", "g_messages.csv"]  # no temp
