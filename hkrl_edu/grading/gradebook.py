"""A class at once: grade many submissions, write a gradebook and a messages file; the CLI.

``hkrl-edu assignment grade submissions/*.ipynb --source notebooks/ --gradebook grades.csv``
writes ``grades.csv`` with one row per student and one column per equation (its points, the
check's families and the hidden tests together), then ``total`` and ``max_total``; and
``grades_messages.csv`` (or ``--messages FILE``) with one line per equation that lost points:
``student,submission,label,points,max_points,message``, the message on one line.
"""

from __future__ import annotations

import csv
import os
import sys
from pathlib import Path

from hkrl_edu.equations import PAPER_ORDER
from hkrl_edu.grading import policy
from hkrl_edu.grading.grade import GradeReport, grade
from hkrl_edu.grading.notebooks import make_assignment

MESSAGE_COLUMNS = ("student", "submission", "label", "points", "max_points", "message")


def student_names(paths, mode: str = "auto") -> list[str]:
    """The student of each submission: its file name without suffix (``stem``) or its folder's
    name (``folder``).  ``auto``: ``stem`` when every submission sits in one folder
    (``submissions/alice.ipynb``), else ``folder`` (``submissions/alice/01_continuous_rl.ipynb``)."""
    paths = [Path(p) for p in paths]
    if mode not in ("auto", "stem", "folder"):
        raise ValueError(f"student naming must be auto, stem or folder, got {mode!r}")
    if mode == "auto":
        mode = "stem" if len({p.resolve().parent for p in paths}) == 1 else "folder"
    return [p.stem if mode == "stem" else p.resolve().parent.name for p in paths]


def gradebook_rows(named: list[tuple[str, GradeReport]]) -> tuple[list[str], list[dict]]:
    """``(labels, rows)``: the graded labels in paper order, and per student ``{"student",
    label: points, "total", "max_total"}``; a student's several notebooks make one row."""
    rank = {lab: i for i, lab in enumerate(PAPER_ORDER)}
    maxima: dict[str, float] = {}
    by_student: dict[str, dict[str, float]] = {}
    for student, rep in named:
        got = by_student.setdefault(student, {})
        for r in rep.results:
            if r.label not in rank:
                continue
            maxima[r.label] = max(maxima.get(r.label, 0.0), r.max_points)
            got[r.label] = max(got.get(r.label, 0.0), r.points)
    labels = sorted(maxima, key=rank.__getitem__)
    rows = []
    for student, got in by_student.items():
        row = {"student": student, **{lab: got.get(lab, 0.0) for lab in labels}}
        row["total"] = sum(row[lab] for lab in labels)
        row["max_total"] = sum(maxima[lab] for lab in labels)
        rows.append(row)
    return labels, rows


def write_gradebook(path, named: list[tuple[str, GradeReport]]) -> Path:
    """One row per student, one column ``eq_LABEL`` per equation (points), ``total``,
    ``max_total``."""
    labels, rows = gradebook_rows(named)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", encoding="utf-8", newline="") as fh:
        wr = csv.writer(fh, lineterminator="\n")
        wr.writerow(["student", *(f"eq_{lab}" for lab in labels), "total", "max_total"])
        for row in rows:
            wr.writerow([row["student"], *(f"{row[lab]:g}" for lab in labels),
                         f"{row['total']:g}", f"{row['max_total']:g}"])
    return path


def write_messages(path, named: list[tuple[str, GradeReport]]) -> Path:
    """One line per equation that lost points (:data:`MESSAGE_COLUMNS`), and per unreadable
    submission."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", encoding="utf-8", newline="") as fh:
        wr = csv.writer(fh, lineterminator="\n")
        wr.writerow(MESSAGE_COLUMNS)
        for student, rep in named:
            if rep.error:
                wr.writerow([student, rep.submission, "", "0", f"{rep.max_total:g}",
                             " | ".join(rep.error.splitlines())])
            for r in rep.results:
                if r.points < r.max_points or not r.passed:
                    wr.writerow([student, rep.submission, r.label, f"{r.points:g}",
                                 f"{r.max_points:g}", r.one_line()])
    return path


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
    """``hkrl-edu assignment grade SUBMISSION... [--source DIR] [--gradebook FILE.csv]
    [--messages FILE.csv] [--report FILE.csv|.json] [--timeout S] [--points P] [--seed N]``.

    Exit code 0 whenever grading finished, whatever the scores.
    """
    subs = [Path(p) for p in args.submission]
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
    names = student_names(subs, getattr(args, "student", None) or "auto")
    named = []
    for student, path in zip(names, subs, strict=True):
        rep = grade(path, timeout=args.timeout, source=source, points=args.points,
                    seed=getattr(args, "seed", None))
        named.append((student, rep))
        if len(subs) > 1:
            _print(f"{student}: {rep.total:g}/{rep.max_total:g} points ({path})")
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
