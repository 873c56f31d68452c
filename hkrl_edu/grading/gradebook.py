"""A class at once: grade many submissions, write a gradebook and a messages file; the CLI.

``hkrl-edu assignment grade submissions/*.ipynb --source notebooks/ --secret-file SECRET
--gradebook grades.csv`` writes ``grades.csv`` with one row per student and one column per
equation (its points, the check's families and the hidden tests together), then ``total``,
``max_total``, ``isolation`` (``bubblewrap`` or ``python guards only``) and ``flags`` (a copy of the
reference, code that reaches for the package); and ``grades_messages.csv`` (or ``--messages
FILE``) with one line per equation that lost points, per flag and per exercise outside the
assignment: ``student,submission,label,points,max_points,message``, the message on one line.

Only this process writes them, once every submission is graded, each through a temporary file and
a rename; a submission on which the grader itself fails scores 0 with the reason, and the class
run goes on.  The assignment's equations are the reference notebooks' (``--source``); without
them, the equations that at least half the students answer, so that an extra exercise cell in one
submission changes nobody's maximum.
"""

from __future__ import annotations

import csv
import io
import os
import sys
from pathlib import Path

from hkrl_edu.equations import PAPER_ORDER
from hkrl_edu.grading import policy
from hkrl_edu.grading.grade import GradeReport, atomic_write, check_arguments, grade_safely
from hkrl_edu.grading.notebooks import make_assignment

MESSAGE_COLUMNS = ("student", "submission", "label", "points", "max_points", "message")


def student_names(paths, mode: str = "auto") -> list[str]:
    """The student of each submission: its file name without suffix (``stem``) or its folder's
    name (``folder``).  ``auto``: ``stem`` when every submission sits in one folder
    (``submissions/alice.ipynb``), else ``folder`` (``submissions/alice/01_continuous_rl.ipynb``;
    in nbgrader's ``submitted/alice/ps/01.ipynb`` the folder above the shared ``ps``)."""
    paths = [Path(p) for p in paths]
    if mode not in ("auto", "stem", "folder"):
        raise ValueError(f"student naming must be auto, stem or folder, got {mode!r}")
    if mode == "auto":
        mode = "stem" if len({p.resolve().parent for p in paths}) == 1 else "folder"
    if mode == "stem":
        return [p.stem for p in paths]
    parents = [p.resolve().parent for p in paths]
    # nbgrader's submitted/<student>/<assignment>/: the assignment's folder names nobody
    while len({q for q in parents}) > 1 and len({q.name for q in parents}) == 1:
        parents = [q.parent for q in parents]
    return [q.name for q in parents]


def assignment_labels(named: list[tuple[str, GradeReport]]) -> list[str]:
    """The equations that count, in paper order: with the reference notebooks, those every report
    was graded on; without, those that at least half the students answer (a label one student
    adds changes nobody's maximum)."""
    rank = {lab: i for i, lab in enumerate(PAPER_ORDER)}
    students: dict[str, set[str]] = {}
    for student, rep in named:
        got = students.setdefault(student, set())
        got.update(r.label for r in rep.results if r.label in rank and r.max_points > 0)
    if any(rep.source is not None for _, rep in named):
        labels = set().union(*students.values()) if students else set()
    else:
        counts: dict[str, int] = {}
        for got in students.values():
            for lab in got:
                counts[lab] = counts.get(lab, 0) + 1
        labels = {lab for lab, c in counts.items() if 2 * c >= len(students)}
    return sorted(labels, key=rank.__getitem__)


def gradebook_rows(named: list[tuple[str, GradeReport]]) -> tuple[list[str], list[dict]]:
    """``(labels, rows)``: the assignment's labels (:func:`assignment_labels`), and per student
    ``{"student", label: points, "total", "max_total", "isolation", "flags"}``; a student's
    several notebooks make one row."""
    labels = assignment_labels(named)
    maxima: dict[str, float] = {}
    by_student: dict[str, dict] = {}
    for student, rep in named:
        row = by_student.setdefault(student, {"points": {}, "iso": set(), "flags": []})
        row["iso"].add(rep.isolation_name)
        row["flags"] += list(rep.flags)
        for r in rep.results:
            if r.label not in labels:
                continue
            maxima[r.label] = max(maxima.get(r.label, 0.0), r.max_points)
            row["points"][r.label] = max(row["points"].get(r.label, 0.0), r.points)
    rows = []
    for student, got in by_student.items():
        row = {"student": student, **{lab: got["points"].get(lab, 0.0) for lab in labels}}
        row["total"] = sum(row[lab] for lab in labels)
        row["max_total"] = sum(maxima.get(lab, 0.0) for lab in labels)
        row["isolation"] = " + ".join(sorted(got["iso"]))
        row["flags"] = " | ".join(dict.fromkeys(got["flags"]))
        rows.append(row)
    return labels, rows


def gradebook_text(named: list[tuple[str, GradeReport]]) -> str:
    labels, rows = gradebook_rows(named)
    buf = io.StringIO()
    wr = csv.writer(buf, lineterminator="\n")
    wr.writerow(["student", *(f"eq_{lab}" for lab in labels), "total", "max_total", "isolation",
                 "flags"])
    for row in rows:
        wr.writerow([row["student"], *(f"{row[lab]:g}" for lab in labels), f"{row['total']:g}",
                     f"{row['max_total']:g}", row["isolation"], row["flags"]])
    return buf.getvalue()


def write_gradebook(path, named: list[tuple[str, GradeReport]]) -> Path:
    """One row per student, one column ``eq_LABEL`` per equation (points), ``total``,
    ``max_total``, ``isolation``, ``flags``; written atomically."""
    return atomic_write(path, gradebook_text(named))


def write_messages(path, named: list[tuple[str, GradeReport]]) -> Path:
    """One line per equation that lost points (:data:`MESSAGE_COLUMNS`), per flag, per exercise
    outside the assignment and per unreadable submission; written atomically."""
    labels = set(assignment_labels(named))
    buf = io.StringIO()
    wr = csv.writer(buf, lineterminator="\n")
    wr.writerow(MESSAGE_COLUMNS)
    for student, rep in named:
        if rep.error:
            wr.writerow([student, rep.submission, "", "0", f"{rep.max_total:g}",
                         " | ".join(rep.error.splitlines())])
        for flag in rep.flags:
            wr.writerow([student, rep.submission, "", "", "", f"flag: {flag}"])
        for r in rep.results:
            if r.label not in labels:
                wr.writerow([student, rep.submission, r.label, "0", "0",
                             f"not counted: Eq. ({r.label}) is not part of the assignment"])
            elif r.points < r.max_points or not r.passed:
                wr.writerow([student, rep.submission, r.label, f"{r.points:g}",
                             f"{r.max_points:g}", r.one_line()])
        for lab in rep.extra:
            wr.writerow([student, rep.submission, lab, "0", "0",
                         f"not graded: Eq. ({lab}) is not part of the assignment"])
    return atomic_write(path, buf.getvalue())


def messages_path(gradebook) -> Path:
    p = Path(gradebook)
    return p.with_name(f"{p.stem}_messages{p.suffix or '.csv'}")


# -- the CLI handlers -----------------------------------------------------------------------------


def cli_make(args) -> int:
    """``hkrl-edu assignment make SOURCE --out OUT``."""
    written = make_assignment(args.source, args.out)
    print(f"{len(written)} student notebook(s) in {args.out}")
    return 0


def _print(text: str) -> None:
    try:
        print(text)
        sys.stdout.flush()
    except BrokenPipeError:  # | head closed the pipe: the files are written already
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


def cli_grade(args) -> int:
    """``hkrl-edu assignment grade SUBMISSION... [--source DIR] [--secret-file FILE | --secret S]
    [--gradebook FILE.csv] [--messages FILE.csv] [--report FILE.csv|.json] [--timeout S]
    [--points P] [--seed N] [--python-guards-only]``, or ``--nbgrader COURSE_DIR --assignment
    NAME`` (:mod:`hkrl_edu.grading.nbgrader_route`).

    Exit code 0 whenever grading finished, whatever the scores; 2 on a usage error or where
    bubblewrap cannot start (without ``--python-guards-only``).
    """
    from hkrl_edu.grading._runner import resolve_isolation

    isolation = "guards" if getattr(args, "python_guards_only", False) else "bwrap"
    resolve_isolation(isolation)  # refuse before anything is graded
    if isolation == "guards":
        print("warning: --python-guards-only: the students' code runs without operating-system "
              "isolation (a student can undo Python-level guards); the gradebook and the report "
              "say so", file=sys.stderr)
    secret = policy.read_secret(getattr(args, "secret", None), getattr(args, "secret_file", None))
    if getattr(args, "nbgrader", None) is not None:
        from hkrl_edu.grading.nbgrader_route import cli_nbgrader

        return cli_nbgrader(args, isolation, secret)
    subs = [Path(p) for p in args.submission]
    if not subs:
        raise ValueError("give the submissions to grade, or --nbgrader COURSE_DIR --assignment "
                         "NAME")
    report = getattr(args, "report", None)
    gradebook = getattr(args, "gradebook", None)
    if report is not None and Path(report).suffix.lower() not in (".csv", ".json"):
        raise ValueError(f"--report must end in .csv or .json, got {str(report)!r}")
    if report is not None and len(subs) > 1:
        raise ValueError("--report takes one submission; for several use --gradebook FILE.csv")
    if gradebook is not None and Path(gradebook).suffix.lower() != ".csv":
        raise ValueError(f"--gradebook must end in .csv, got {str(gradebook)!r}")
    source = getattr(args, "source", None) or os.environ.get(policy.SOURCE_ENV) or None
    if source is None:
        print("note: without --source the reference notebooks' hidden tests do not run (nbgrader "
              "runs them): the totals leave out their points", file=sys.stderr)
    if secret is None:
        print("note: without --secret-file the graded cases come from a public seed, which a "
              "student can reproduce (docs/teaching.md, hidden tests)", file=sys.stderr)
    check_arguments(subs, timeout=args.timeout, source=source, points=args.points)
    names = student_names(subs, getattr(args, "student", None) or "auto")
    named = grade_class(subs, names, timeout=args.timeout, source=source, points=args.points,
                        seed=getattr(args, "seed", None), secret=secret, isolation=isolation,
                        progress=len(subs) > 1)
    if report is not None:
        named[0][1].write(report)
    msgs = getattr(args, "messages", None) or (messages_path(gradebook) if gradebook else None)
    if gradebook is not None:
        write_gradebook(gradebook, named)
    if msgs is not None:
        write_messages(msgs, named)
    if len(subs) == 1:
        _print(named[0][1].table())
    for path in filter(None, (report, gradebook, msgs)):
        _print(f"wrote {path}")
    return 0


def grade_class(subs, names, *, progress: bool = False, **kwargs) -> list[tuple[str, GradeReport]]:
    """``[(student, report)]`` for each submission, in order; one that breaks the grader scores 0
    with the reason, and the others are graded all the same."""
    from hkrl_edu.equations import EQUATIONS

    named = []
    for student, path in zip(names, subs, strict=True):
        rep = grade_safely(path, labels=list(EQUATIONS) if path.suffix == ".py" else (),
                           **kwargs)
        named.append((student, rep))
        if progress:
            _print(f"{student}: {rep.total:g}/{rep.max_total:g} points ({path})")
    return named
