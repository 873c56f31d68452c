"""nbgrader's gradebook, fed by the isolated grader.

``hkrl-edu assignment grade --nbgrader COURSE_DIR --assignment NAME [--secret-file FILE]`` grades
every ``COURSE_DIR/submitted/<student>/NAME/*.ipynb`` against ``COURSE_DIR/source/NAME/`` (the
reference notebooks, with their hidden tests) with :func:`hkrl_edu.grading.grade` (bubblewrap,
the course secret), and writes the points into nbgrader's gradebook through its Python API
(``nbgrader.api.Gradebook``): each equation's check into its ``check_LABEL`` cell, its hidden
tests into ``hidden_LABEL``, and the messages as the exercise cells' automatic comments.  It also
writes ``autograded/<student>/NAME/`` (the submitted notebook, the check cells showing what the
grader found), so that formgrader shows the submissions and ``nbgrader generate_feedback`` works.

The student's code never runs in nbgrader's kernel here, which is why nbgrader's own
``autograde`` is for practice only (``docs/teaching.md``): there the student's cells share the
kernel with the checks and can rewrite them.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from hkrl_edu.grading.grade import GradeReport, check_arguments, grade_safely
from hkrl_edu.grading.notebooks import read_notebook, write_notebook


def _scores(report: GradeReport) -> dict[str, tuple[float, str]]:
    """``{grade_id: (points, message)}`` of nbgrader's grade cells for one report."""
    out = {}
    for r in report.results:
        check = [f for f in r.families if f.family != "hidden tests"]
        hidden = [f for f in r.families if f.family == "hidden tests"]
        out[f"check_{r.label}"] = (float(sum(f.points for f in check)), r.message)
        if hidden:
            out[f"hidden_{r.label}"] = (float(sum(f.points for f in hidden)), hidden[0].message)
        out[f"show_{r.label}"] = (0.0, "")
    return out


def submissions(course: Path, assignment: str) -> list[tuple[str, Path]]:
    """``[(student, notebook)]`` of ``course/submitted/<student>/<assignment>/*.ipynb``, the
    student named by the folder (nbgrader's layout)."""
    out = []
    for d in sorted((course / "submitted").glob(f"*/{assignment}")):
        if d.is_dir():
            out += [(d.parent.name, p) for p in sorted(d.glob("*.ipynb"))]
    return out


def _autograded(course: Path, assignment: str, student: str, path: Path, source: Path,
                scores: dict) -> None:
    """The submitted notebook with the source's locked cells restored and each check cell's
    output the grader's message, in ``autograded/`` (what formgrader and feedback read)."""
    nb = read_notebook(path)
    src = {c.get("metadata", {}).get("nbgrader", {}).get("grade_id"): c
           for c in read_notebook(source).cells}
    for cell in nb.cells:
        gid = cell.get("metadata", {}).get("nbgrader", {}).get("grade_id")
        if gid in src and src[gid].get("metadata", {}).get("nbgrader", {}).get("locked"):
            cell["source"] = src[gid]["source"]
        if cell.get("cell_type") == "code":
            cell["outputs"] = []
            if gid in scores and scores[gid][1]:
                cell["outputs"] = [{"output_type": "stream", "name": "stdout",
                                    "text": scores[gid][1] + "\n"}]
    out = course / "autograded" / student / assignment
    out.mkdir(parents=True, exist_ok=True)
    write_notebook(nb, out / path.name)
    stamp = path.parent / "timestamp.txt"
    if stamp.is_file():
        shutil.copy(stamp, out / "timestamp.txt")


def grade_course(course, assignment: str, *, timeout: float = 120.0, secret=None,
                 isolation: str = "bwrap", points=None, db_url: str | None = None,
                 verbose: bool = True) -> dict[str, list[GradeReport]]:
    """Grade an nbgrader course's submissions of ``assignment`` and write nbgrader's gradebook.

    Returns ``{student: [report per notebook]}``.

    Raises
    ------
    ValueError
        If the course has no ``source/<assignment>/``, nbgrader is not installed, or the
        assignment is not in the gradebook (run ``nbgrader generate_assignment NAME --create``
        first: it records the assignment's cells there).
    """
    course = Path(course)
    source = course / "source" / assignment
    if not source.is_dir() or not any(source.glob("*.ipynb")):
        raise ValueError(f"--nbgrader must be an nbgrader course folder with source/{assignment}/"
                         f"*.ipynb, got {str(course)!r}")
    try:
        from nbgrader.api import Gradebook, MissingEntry
    except ImportError:
        raise ValueError("--nbgrader needs nbgrader (pip install nbgrader)") from None
    subs = submissions(course, assignment)
    check_arguments([p for _, p in subs], timeout=timeout, source=source, points=points)
    url = db_url or f"sqlite:///{(course / 'gradebook.db').resolve()}"
    with Gradebook(url) as gb:
        try:
            gb.find_assignment(assignment)
        except MissingEntry:
            raise ValueError(f"assignment {assignment!r} is not in the gradebook {url}: run "
                             f"'nbgrader generate_assignment {assignment} --create' first") from None
    reports: dict[str, list[GradeReport]] = {}
    for student, path in subs:  # every submission graded first, the gradebook written after
        ref = source / path.name
        rep = grade_safely(path, timeout=timeout, source=ref if ref.is_file() else source,
                           secret=secret, isolation=isolation, points=points)
        reports.setdefault(student, []).append(rep)
    with Gradebook(url) as gb:
        for student, reps in reports.items():
            gb.update_or_create_student(student)
            sub = gb.update_or_create_submission(assignment, student)
            for rep in reps:
                name = Path(rep.submission).stem
                try:
                    snb = gb.find_submission_notebook(name, assignment, student)
                except MissingEntry:
                    continue  # a notebook that is not part of the assignment
                scores = _scores(rep)
                for g in snb.grades:
                    pts, _ = scores.get(g.name, (0.0, ""))
                    g.auto_score = min(float(pts), float(g.max_score))
                    g.needs_manual_grade = False
                for c in snb.comments:
                    label = c.name.partition("_")[2].partition("_")[0]
                    msgs = [r.one_line() for r in rep.results if r.label == label]
                    flags = [f for f in rep.flags if f.startswith(f"Eq. ({label})")]
                    c.auto_comment = " | ".join(msgs + flags) or None
                _autograded(course, assignment, student, Path(rep.submission),
                            source / f"{name}.ipynb", scores)
            gb.db.commit()
            if verbose:
                total = sum(r.total for r in reps)
                print(f"{student}: {total:g}/{sub.max_score:g} points")
    return reports


def cli_nbgrader(args, isolation: str, secret) -> int:
    """The ``--nbgrader COURSE_DIR --assignment NAME`` route of ``hkrl-edu assignment grade``."""
    if not getattr(args, "assignment", None):
        raise ValueError("--nbgrader needs --assignment NAME (the folder under source/)")
    if args.submission:
        raise ValueError("--nbgrader reads submitted/<student>/<assignment>/: give no "
                         "submission files with it")
    if secret is None:
        print("note: without --secret-file the graded cases come from a public seed, which a "
              "student can reproduce (docs/teaching.md, hidden tests)", file=sys.stderr)
    reports = grade_course(args.nbgrader, args.assignment, timeout=args.timeout, secret=secret,
                           isolation=isolation, points=args.points)
    print(f"wrote the scores of {len(reports)} student(s) into nbgrader's gradebook")
    return 0


__all__ = ["cli_nbgrader", "grade_course", "submissions"]
