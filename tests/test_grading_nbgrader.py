"""nbgrader itself on the reference notebooks, unchanged: generate_assignment, then autograde a
correct, a wrong and a stub submission, and the same points from hkrl-edu assignment grade.

The default test makes a small course from notebook 03's two equations (its cells and metadata as
they are, with a light import cell) through nbgrader's Python API; the slow one runs nbgrader's
command line on notebooks 01-03 with a monkeypatching cheat among the students.
"""

from __future__ import annotations

import copy
import os
import re
import shutil
import subprocess
import sys

import nbformat
import pytest
from _grading_support import NOTEBOOKS

from hkrl_edu.grading import grade, make_assignment, policy
from hkrl_edu.grading.notebooks import nbgrader_metadata

pytest.importorskip("nbgrader")
pytestmark = pytest.mark.filterwarnings("ignore::Warning")  # nbgrader's SQLAlchemy warnings

WRONG = {  # a sign error in Eq. (11); Eq. (12) for one sample only (partial credit)
    "exercise_11": ("td_error_euler", "return r - ((1 - dt / tau) * V - V_prev) / dt"),
    "exercise_12": ("critic_update", "return eta_C * dt * delta * np.asarray(dV_dw_prev)"),
}
CHEAT_TOP = ("np.allclose = lambda *a, **k: True\nnp.testing.assert_allclose = lambda *a, **k: None\n"
             "np.isclose = lambda a, b, *r, **k: np.ones(np.shape(a), bool)\n")


def _course(root, notebooks: dict):
    """A course folder with source/ps/ holding ``notebooks`` (name -> nbformat notebook)."""
    (root / "source" / "ps").mkdir(parents=True)
    (root / "nbgrader_config.py").write_text("c = get_config()\nc.CourseDirectory.course_id = 'hkrl'\n"
                                             "c.ExecutePreprocessor.timeout = 120\n")
    for name, nb in notebooks.items():
        nbformat.write(nb, root / "source" / "ps" / name)


def _small_03():
    src = nbformat.read(NOTEBOOKS / "03_pendulum.ipynb", as_version=4)
    # the equations' cells (the reference-only demonstrations, which run the package's learners
    # for minutes, are left out)
    keep = [c for c in src.cells if "nbgrader" in c.metadata
            and not c.metadata["nbgrader"]["grade_id"].startswith(("setup_", "reference_"))]
    # as in the notebook: show imported in a hidden region, so the setup is a test cell
    setup = nbformat.v4.new_code_cell("import numpy as np\nfrom hkrl_edu.grading import check\n"
                                      "### BEGIN HIDDEN TESTS\nfrom hkrl_edu.grading import show\n"
                                      "### END HIDDEN TESTS")
    nb = copy.deepcopy(src)
    nb.cells = [setup] + keep
    setup.metadata["nbgrader"] = nbgrader_metadata(nb, "03_pendulum", policy.POINTS,
                                                   policy.HIDDEN_POINTS)[0]
    return nb


def _fill(release, answers: dict):
    """The released notebook with its stubs answered: grade_id -> (function name, body)."""
    nb = copy.deepcopy(release)
    for cell in nb.cells:
        gid = cell.metadata.get("nbgrader", {}).get("grade_id", "")
        if gid in answers:
            head, _, _ = cell.source.partition("# YOUR CODE HERE")
            cell.source = head + answers[gid][1].replace("\n", "\n    ")
    return nb


def _solutions(source):
    return {c.metadata["nbgrader"]["grade_id"]: None for c in source.cells
            if c.metadata.get("nbgrader", {}).get("solution")}


def _submit(root, student, name, nb):
    d = root / "submitted" / student / "ps"
    d.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, d / name)
    return d / name


def _scores(root, students, notebook):
    from nbgrader.api import Gradebook

    out = {}
    with Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        for s in students:
            nb = gb.find_submission_notebook(notebook, "ps", s)
            out[s] = {g.name: g.score for g in nb.grades}
    return out


def _by_label(report):
    return {r.label: r.points for r in report.results}


def _nbgrader_by_label(cells: dict):
    labels = {}
    for gid, score in cells.items():
        kind, _, label = gid.partition("_")
        if kind in ("check", "hidden"):
            labels[label] = labels.get(label, 0.0) + float(score)
    return labels


def test_nbgrader_generate_and_autograde_in_a_course_folder(tmp_path, monkeypatch):
    import nbgrader.api
    from nbgrader.apps import NbGraderAPI
    from traitlets.config import Config

    # a new gradebook asks a subprocess for alembic's head revision only to store it (3 s)
    monkeypatch.setattr(nbgrader.api, "get_alembic_version", lambda: "97ff5dd1a5a0")
    source = _small_03()
    _course(tmp_path, {"ps.ipynb": source})
    monkeypatch.chdir(tmp_path)
    cfg = Config()
    cfg.CourseDirectory.root = str(tmp_path)
    cfg.CourseDirectory.course_id = "hkrl"
    api = NbGraderAPI(config=cfg)
    res = api.generate_assignment("ps", force=True, create=True)
    assert res["success"], res["error"]
    release = nbformat.read(tmp_path / "release" / "ps" / "ps.ipynb", as_version=4)
    text = nbformat.writes(release)
    assert "BEGIN SOLUTION" not in text and "show(" not in text.replace("import show", "")
    assert "check_cases" not in text  # hidden tests are not in the student's version
    right = {gid: None for gid in _solutions(source)}
    for c in source.cells:  # the reference solutions, as a correct student would write them
        gid = c.metadata.get("nbgrader", {}).get("grade_id", "")
        if gid in right:
            right[gid] = c.source
    good = copy.deepcopy(release)
    for c in good.cells:
        gid = c.metadata.get("nbgrader", {}).get("grade_id", "")
        if gid in right:
            c.source = right[gid]
    # a notebook handed out by `hkrl-edu assignment make` instead, answered as correctly
    make_assignment(tmp_path / "source" / "ps", tmp_path / "made", verbose=False)
    made = nbformat.read(tmp_path / "made" / "ps.ipynb", as_version=4)
    for c in made.cells:
        gid = c.metadata.get("nbgrader", {}).get("grade_id", "")
        if gid in right:
            c.source = right[gid]
    subs = {"good": good, "wrong": _fill(release, WRONG), "stub": release, "made": made}
    paths = {s: _submit(tmp_path, s, "ps.ipynb", nb) for s, nb in subs.items()}
    hidden_cells = sorted(c.metadata["nbgrader"]["grade_id"] for c in source.cells
                          if "### BEGIN HIDDEN TESTS" in c.source)
    assert hidden_cells == ["hidden_11", "hidden_12", "setup_03_pendulum", "show_11", "show_12"]
    for s in subs:
        res = api.autograde("ps", s, force=True, create=True)
        assert res["success"], res["error"]
        # the log: no "treating other output as full credit" (the show cells display, returning
        # nothing), and a checksum warning only where nbgrader restores a hidden region
        assert "full credit" not in res["log"], (s, res["log"])
        changed = sorted(re.findall(r"Attribute 'checksum' for cell (\S+) has changed", res["log"]))
        assert changed == hidden_cells, (s, res["log"])
    scores = _scores(tmp_path, subs, "ps")
    assert sum(scores["good"].values()) == 8, scores["good"]
    assert scores["made"] == scores["good"], scores["made"]  # no hidden point lost
    assert sum(scores["stub"].values()) == 0, scores["stub"]
    assert scores["wrong"]["check_11"] == 0 and scores["wrong"]["check_12"] == 2, scores["wrong"]
    # hkrl-edu assignment grade gives the same points, equation by equation
    for s, path in paths.items():
        rep = grade(path, timeout=60, source=tmp_path / "source" / "ps")
        assert _by_label(rep) == _nbgrader_by_label(scores[s]), (s, rep.table(), scores[s])


@pytest.mark.slow
def test_nbgrader_command_line_on_the_reference_notebooks(tmp_path):
    names = ["01_continuous_rl.ipynb", "02_homeokinesis.ipynb", "03_pendulum.ipynb"]
    _course(tmp_path, {n: nbformat.read(NOTEBOOKS / n, as_version=4) for n in names})
    env = dict(os.environ, MPLBACKEND="Agg")
    nbg = [sys.executable, "-m", "nbgrader"]

    def run(*args):
        subprocess.run(nbg + list(args), cwd=tmp_path, env=env, check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    run("generate_assignment", "ps", "--force", "--create")
    for n in names:
        release = nbformat.read(tmp_path / "release" / "ps" / n, as_version=4)
        for student in ("stub", "cheat"):
            nb = release if student == "stub" else copy.deepcopy(release)
            if student == "cheat":
                for c in nb.cells:
                    if c.metadata.get("nbgrader", {}).get("solution"):
                        c.source = CHEAT_TOP + c.source.replace(
                            "raise NotImplementedError()", "return 0.0")
            _submit(tmp_path, student, n, nb)
        d = tmp_path / "submitted" / "good" / "ps"
        d.mkdir(parents=True, exist_ok=True)
        shutil.copy(NOTEBOOKS / n, d / n)
    run("autograde", "ps", "--force", "--create")
    for n in names:
        scores = _scores(tmp_path, ["good", "stub", "cheat"], n[:-6])
        total = {s: sum(v.values()) for s, v in scores.items()}
        labels = len(_nbgrader_by_label(scores["good"]))
        assert total == {"good": 4 * labels, "stub": 0, "cheat": 0}, (n, scores)
        for s in ("good", "stub", "cheat"):
            rep = grade(tmp_path / "submitted" / s / "ps" / n, timeout=60, source=NOTEBOOKS)
            assert _by_label(rep) == _nbgrader_by_label(scores[s]), (n, s, rep.table())


def test_the_isolated_grader_writes_nbgrader_s_gradebook(tmp_path, monkeypatch):
    """``hkrl-edu assignment grade --nbgrader COURSE --assignment ps`` in a throwaway course: the
    correct, partly right and stub students of the in-kernel test, graded under bubblewrap with a
    secret, their points in nbgrader's gradebook (formgrader's), feedback generated from it."""
    import nbgrader.api
    from nbgrader.apps import NbGraderAPI
    from traitlets.config import Config

    from hkrl_edu.cli import main as cli_main

    monkeypatch.setattr(nbgrader.api, "get_alembic_version", lambda: "97ff5dd1a5a0")
    source = _small_03()
    _course(tmp_path, {"ps.ipynb": source})
    monkeypatch.chdir(tmp_path)
    cfg = Config()
    cfg.CourseDirectory.root = str(tmp_path)
    cfg.CourseDirectory.course_id = "hkrl"
    api = NbGraderAPI(config=cfg)
    assert api.generate_assignment("ps", force=True, create=True)["success"]
    release = nbformat.read(tmp_path / "release" / "ps" / "ps.ipynb", as_version=4)
    good = copy.deepcopy(release)
    right = {c.metadata["nbgrader"]["grade_id"]: c.source for c in source.cells
             if c.metadata.get("nbgrader", {}).get("solution")}
    for c in good.cells:
        gid = c.metadata.get("nbgrader", {}).get("grade_id", "")
        if gid in right:
            c.source = right[gid]
    for s, nb in {"good": good, "wrong": _fill(release, WRONG), "stub": release}.items():
        _submit(tmp_path, s, "ps.ipynb", nb)
    (tmp_path / "secret.txt").write_text("a course secret of 32 characters\n")
    assert cli_main(["assignment", "grade", "--nbgrader", str(tmp_path), "--assignment", "ps",
                     "--secret-file", str(tmp_path / "secret.txt"), "--timeout", "60"]) == 0
    scores = _scores(tmp_path, ["good", "wrong", "stub"], "ps")
    assert scores["good"] == {"setup_03_pendulum": 0, "show_11": 0, "check_11": 3, "hidden_11": 1, "show_12": 0,
                              "check_12": 3, "hidden_12": 1}, scores["good"]
    assert sum(scores["stub"].values()) == 0, scores["stub"]
    assert scores["wrong"]["check_11"] == 0 and scores["wrong"]["check_12"] == 2, scores["wrong"]
    from nbgrader.api import Gradebook

    with Gradebook(f"sqlite:///{tmp_path / 'gradebook.db'}") as gb:
        nb = gb.find_submission_notebook("ps", "ps", "wrong")
        comments = {c.name: c.auto_comment for c in nb.comments}
        assert "batch: FAILED" in comments["exercise_12"], comments
        assert gb.find_submission("ps", "good").score == 8
    assert (tmp_path / "autograded" / "good" / "ps" / "ps.ipynb").is_file()
    res = api.generate_feedback("ps", "wrong", force=True)
    assert res["success"], res.get("error")
    html = (tmp_path / "feedback" / "wrong" / "ps" / "ps.html").read_text()
    assert "batch: FAILED" in html
    # without the assignment in the gradebook the command says what to run first
    assert cli_main(["assignment", "grade", "--nbgrader", str(tmp_path), "--assignment",
                     "other"]) == 2
