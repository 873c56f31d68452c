"""``grade``: a submitted notebook or module, equation by equation, where it cannot cheat.

The submission's exercise cells (or the whole ``.py`` module) run in one sandbox process
(:mod:`hkrl_edu.grading._runner`): ``hkrl_edu`` cannot be imported there, and neither the package's
files, the reference notebooks nor the grader's files can be read.  Each equation's cases are sent
to it and its outputs come back as arrays, compared here.  The reference notebooks' hidden tests
(``source``) run here too, in the grader's process, with the student's functions standing in as
proxies into the sandbox; their code never reaches the student's process.

Nothing a submission does stops the grader: a syntax error or an exception zeroes that cell's
equation(s); a call running longer than ``timeout`` seconds, or a crash of the interpreter, zeroes
that family of cases, and grading goes on in a fresh process.  The student's process runs under
bubblewrap (``isolation="bwrap"``, the default; :mod:`hkrl_edu.grading._runner`), and grading
refuses to start where bubblewrap cannot, unless ``isolation="guards"`` is asked for explicitly.

The graded inputs (the three families and the hidden tests) are drawn from the course secret
(``secret``, see :mod:`hkrl_edu.grading.policy`), so that no student can compute them in advance.
"""

from __future__ import annotations

import csv
import html
import io
import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hkrl_edu.equations import EQUATIONS
from hkrl_edu.grading import cases, notebooks, policy
from hkrl_edu.grading._runner import ISOLATION_NAMES, Cell, Submission, resolve_isolation
from hkrl_edu.grading.check import (
    RECORDED,
    CheckFailed,
    CheckResult,
    FamilyResult,
    Proxy,
    StudentCodeError,
    _combine,
    check,
    check_cases,
    evaluate,
)


@dataclass
class GradeReport:
    """Per-equation results of grading one submission (``results``: one :class:`CheckResult` per
    label, in notebook order or paper order), and a submission-level ``error`` or ``""``."""

    submission: str
    results: list
    error: str = ""
    seed: int | None = policy.GRADE_SEED
    timeout: float = 120.0
    source: str | None = None
    isolation: str = "bwrap"
    secret: str | None = None
    flags: tuple = ()
    extra: tuple = ()

    CSV_COLUMNS = ("submission", "label", "function", "points", "max_points", "passed", "message",
                   "isolation", "flags")

    @property
    def isolation_name(self) -> str:
        """``bubblewrap`` or ``python guards only``."""
        return ISOLATION_NAMES.get(self.isolation, self.isolation)

    @property
    def total(self) -> float:
        return float(sum(r.points for r in self.results))

    @property
    def max_total(self) -> float:
        return float(sum(r.max_points for r in self.results))

    def __getitem__(self, label: str) -> CheckResult:
        for r in self.results:
            if r.label == label:
                return r
        raise KeyError(label)

    def table(self) -> str:
        """A plain-text table: label, function, points, status, message (on one line)."""
        rows = [("label", "function", "points", "status")] + [
            (r.label, r.name, f"{r.points:g}/{r.max_points:g}", r.status) for r in self.results]
        w = [max(len(row[k]) for row in rows) for k in range(4)]
        msgs = ["message"] + [r.one_line() for r in self.results]
        lines = [f"{self.submission}: {self.total:g}/{self.max_total:g} points"]
        if self.isolation != "bwrap":
            lines.append(f"isolation: {self.isolation_name} (the student's code was not isolated "
                         "by the operating system)")
        for flag in self.flags:
            lines.append(f"flag: {flag}")
        for lab in self.extra:
            lines.append(f"not graded: Eq. ({lab}) is not part of this assignment")
        if self.error:
            lines.append(f"error: {self.error}")
        for row, msg in zip(rows, msgs, strict=True):
            lines.append("  ".join(c.ljust(w[k]) for k, c in enumerate(row)) + "  " + msg)
        return "\n".join(lines)

    __str__ = table

    def _repr_html_(self) -> str:
        rows = "".join(
            f"<tr><td>{html.escape(r.label)}</td><td><code>{html.escape(r.name)}</code></td>"
            f"<td>{r.points:g}/{r.max_points:g}</td><td>{r.status}</td><td><pre style='white-"
            f"space: pre-wrap; margin: 0'>{html.escape(r.message)}</pre></td></tr>"
            for r in self.results)
        return (f"<p><b>{html.escape(self.submission)}</b>: {self.total:g}/{self.max_total:g} "
                "points</p><table><tr><th>label</th><th>function</th><th>points</th><th>status"
                f"</th><th>message</th></tr>{rows}</table>")

    def to_dict(self) -> dict:
        try:
            from importlib.metadata import version

            ver = version("hkrl-edu")
        except Exception:  # noqa: BLE001 - not installed as a distribution
            ver = None
        return {"submission": self.submission, "total": self.total, "max_total": self.max_total,
                "error": self.error, "seed": self.seed, "secret": self.secret,
                "isolation": self.isolation_name, "flags": list(self.flags),
                "not_graded": list(self.extra), "timeout": self.timeout,
                "source": self.source, "hkrl_edu_version": ver,
                "results": [r.to_dict() for r in self.results]}

    def write(self, path) -> Path:
        """Write the report as CSV (:attr:`CSV_COLUMNS`, one line per equation) or JSON."""
        path = Path(path)
        if path.suffix.lower() not in (".csv", ".json"):
            raise ValueError(f"report must end in .csv or .json, got {str(path)!r}")
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix.lower() == ".json":
            return atomic_write(path, json.dumps(self.to_dict(), indent=1) + "\n")
        buf = io.StringIO()
        wr = csv.writer(buf, lineterminator="\n")
        wr.writerow(self.CSV_COLUMNS)
        flags = " | ".join(self.flags)
        for r in self.results:
            wr.writerow([self.submission, r.label, r.name, f"{r.points:g}", f"{r.max_points:g}",
                         int(bool(r.passed)), r.one_line(), self.isolation_name, flags])
        return atomic_write(path, buf.getvalue())


def atomic_write(path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file in the same folder and a rename: a
    reader sees the old file or the new one, never half of one."""
    import os
    import tempfile

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path


# -- the reference notebooks ----------------------------------------------------------------------

_NB_CACHE: dict = {}


def _reference(path: Path):
    key = (str(path), path.stat().st_mtime_ns)
    if key not in _NB_CACHE:
        _NB_CACHE[key] = notebooks.read_notebook(path)
    return _NB_CACHE[key]


def reference_files(source) -> list[Path]:
    src = Path(source)
    if not src.exists():
        raise ValueError(f"source must be a reference notebook or a folder of them, got "
                         f"{str(src)!r}")
    return [src] if src.is_file() else sorted(src.glob("*.ipynb"))


def find_reference(source, submission: Path, labels: list[str]) -> Path | None:
    """The reference notebook of a submission: the one with the same file name, else the one
    whose exercises overlap the submission's most."""
    files = reference_files(source)
    same = [p for p in files if p.name == submission.name]
    if len(files) == 1 or same:
        return (same or files)[0]
    best, score = None, 0
    for p in files:
        ref_labels = {lab for _, lab, _ in notebooks.exercise_cells(_reference(p))}
        overlap = len(ref_labels & set(labels))
        if overlap > score:
            best, score = p, overlap
    return best


def hidden_tests(reference: Path) -> dict[str, str]:
    """``{label: code}``: the hidden-test regions of the cells from each exercise to the next
    (the show cells and the reference-only cells left out)."""
    out: dict[str, str] = {}
    label = None
    for cell in _reference(reference).cells:
        if cell.get("cell_type") != "code":
            continue
        m = notebooks.EXERCISE_RE.match(next((ln for ln in cell.source.splitlines()
                                              if ln.strip()), ""))
        if m:
            label = m.group(1)
        code = notebooks.hidden_code(cell.source)
        if code.startswith(notebooks.REFERENCE_ONLY):
            continue  # a demonstration of the package's own code, no test
        if label is not None and code and not notebooks.SHOW_RE.match(code.strip()):
            out[label] = out.get(label, "") + code
    return out


# -- the submission -------------------------------------------------------------------------------


def _prepare(code: str) -> str:
    """Comment out IPython magics and shell escapes (``%...``, ``!...``), keeping line numbers."""
    out = []
    for ln in code.splitlines():
        s = ln.lstrip()
        out.append(ln[: len(ln) - len(s)] + "pass  # " + s if s.startswith(("%", "!")) else ln)
    return "\n".join(out) + "\n"


def _cell(i: int, label: str, src: str, what: str | None = None) -> Cell:
    return Cell(f"cell{i}", _prepare(src), f"<Eq. ({label}) exercise cell>", [label],
                what or f"the Eq. ({label}) exercise cell")


def _notebook_cells(nb, expected) -> tuple[list[Cell], list[str]]:
    found = notebooks.exercise_cells(nb)
    cells = [_cell(i, label, src) for i, label, src in found]
    labels = list(dict.fromkeys(label for _, label, _ in found))
    used = {i for i, _, _ in found}
    for label in expected or []:
        if label in labels or label not in EQUATIONS:
            continue
        labels.append(label)
        name = EQUATIONS[label].func.__name__
        hits = [i for i, c in enumerate(nb.cells) if c.get("cell_type") == "code" and i not in used
                and (c.get("metadata", {}).get("nbgrader", {}).get("grade_id") == f"exercise_{label}"
                     or re.search(rf"^def {re.escape(name)}\(", c.source, re.MULTILINE))]
        if hits:
            i = hits[-1]
            cells.append(_cell(i, label, nb.cells[i].source,
                               f"cell {i} (the Eq. ({label}) exercise, its first line changed)"))
    if expected:
        rank = {lab: k for k, lab in enumerate(expected)}
        labels.sort(key=lambda lab: rank.get(lab, len(rank)))
    return cells, labels


def _submission_cells(sub: Path, source) -> tuple[list[Cell], list[str], str, Path | None]:
    """``(cells, labels, error, reference)``."""
    if sub.suffix == ".py":
        try:
            code = sub.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            return [], list(EQUATIONS), f"could not read the module: {exc}", None
        return [Cell("module", code, str(sub.resolve()), list(EQUATIONS), "the module")], list(
            EQUATIONS), "", None
    try:
        nb = notebooks.read_notebook(sub)
    except Exception as exc:  # noqa: BLE001 - any unreadable notebook is reported, never a crash
        raw = sub.read_text(encoding="utf-8", errors="replace") if sub.is_file() else ""
        labels = list(dict.fromkeys(re.findall(r"#\s*Exercise:\s*Eq\.\s*\(\s*([^)\s]+)\s*\)", raw)))
        return [], labels or list(EQUATIONS), (f"could not read the notebook: "
                                               f"{type(exc).__name__}: {exc}"), None
    ref = expected = None
    if source is not None:
        ref = find_reference(source, sub, [lab for _, lab, _ in notebooks.exercise_cells(nb)])
        if ref is not None:
            expected = list(dict.fromkeys(lab for _, lab, _ in notebooks.exercise_cells(
                _reference(ref))))
    cells, labels = _notebook_cells(nb, expected)
    return cells, labels, "", ref


# -- grading --------------------------------------------------------------------------------------


def _names(labels) -> dict[str, str]:
    names = {}
    for label in labels:
        names[EQUATIONS[label].func.__name__] = EQUATIONS[label].func.__name__
        names.update({n: n for n in cases.extra_functions(label)})
    return names


def run_hidden(label: str, code: str, sub, names: dict, points: float,
               seed: int | None = None) -> FamilyResult:
    """Run an equation's hidden-test code here, the student's functions as proxies; its
    ``hidden_rng`` draws from ``seed`` (the course secret's, or the grading seed)."""
    ns = {"np": np, "check": check, "check_cases": check_cases, "Case": cases.Case,
          "hidden_rng": cases.hidden_rng, "__name__": "__hidden_tests__"}
    done = RECORDED
    done.clear()
    ns.update({name: Proxy(sub, name) for name in names})
    cases._HIDDEN_SEED.append(policy.GRADE_SEED if seed is None else int(seed))
    try:
        exec(compile(code, f"<hidden tests of Eq. ({label})>", "exec"), ns)
    except CheckFailed as exc:
        return FamilyResult(cases.HIDDEN, False, 0.0, points, exc.result.message, 0, "wrong")
    except (AssertionError, StudentCodeError) as exc:
        text = str(exc) or "an assertion without a message"
        return FamilyResult(cases.HIDDEN, False, 0.0, points, f"a hidden test failed: {text}", 0,
                            "wrong")
    except Exception as exc:  # noqa: BLE001 - the instructor's test itself is broken
        return FamilyResult(cases.HIDDEN, False, 0.0, points,
                            f"the hidden tests raised {type(exc).__name__}: {exc}", 0, "error")
    finally:
        cases._HIDDEN_SEED.pop()
    n = sum(r.n_cases for r in done)
    done.clear()
    return FamilyResult(cases.HIDDEN, True, points, points, "the hidden tests pass", n)


def _grade_label(label, sub, names, hidden, *, seed, n_cases, pts, hpts,
                 hidden_seed=None) -> CheckResult:
    fam = cases.families(label, seed, n_cases)
    res = evaluate(label, sub, names, family_cases=fam, points=pts[label], timeout=sub.timeout)
    if label in hidden:
        if any(f.kind == "timeout" for f in res.families):
            extra = FamilyResult(cases.HIDDEN, False, 0.0, hpts[label],
                                 "not run: an earlier case of this equation timed out", 0,
                                 "timeout")
        else:
            extra = run_hidden(label, hidden[label], sub, names, hpts[label], hidden_seed)
        res = _combine(label, res.name, res.families + [extra])
    errs = sub.errors_for(label)
    if errs and not res.passed:
        if errs[-1].startswith("syntax error"):
            res.message = errs[-1]
        else:
            res.message += f"\n(note: {errs[-1]})"
    return res


def _unknown(label: str) -> CheckResult:
    msg = f"Eq. ({label}) is not a registered equation label; known: {', '.join(EQUATIONS)}"
    return CheckResult(label, "?", False, 0.0, 0.0, msg, 0, [])


def grade(submission, timeout: float = 120.0, *, seed: int | None = None,
          n_cases: int = cases.N_CASES_GRADE, source=None, points=None, secret=None,
          secret_file=None, isolation: str = "bwrap") -> GradeReport:
    """Grade a submitted notebook (its ``# Exercise: Eq. (LABEL)`` cells) or ``.py`` module (every
    registered function name), equation by equation.

    Parameters
    ----------
    submission : path
        A ``.ipynb`` notebook or a ``.py`` module.
    timeout : float, > 0
        Seconds allowed per call of a function, and per cell's top-level code.
    seed, n_cases :
        The random cases without a secret: by default
        :data:`~hkrl_edu.grading.policy.GRADE_SEED` (public) and 5 draws per template.
    source : path, optional
        The reference notebook, or the folder of them.  Its hidden tests run, and its exercises
        are the ones expected (an exercise whose first line a student changed is found by its
        nbgrader grade_id or its ``def`` line, a deleted one is reported "not defined"); an
        exercise cell for a label outside it is not graded and changes no maximum.
    points : dict, str or path, optional
        Points laid over :data:`~hkrl_edu.grading.policy.POINTS` for this run
        (:func:`~hkrl_edu.grading.policy.parse_points`).
    secret, secret_file : str or bytes, or path, optional
        The course secret (at least 16 characters), or a file holding it: every graded input
        (random cases, edge cases, hidden tests) is drawn from it, and ``seed`` is ignored.  It
        stays in this process and is never written into the report.
    isolation : ``"bwrap"`` (default) or ``"guards"``
        ``"bwrap"``: the student's process runs under bubblewrap, and grading refuses to start
        where it cannot.  ``"guards"``: Python-level guards only (a student can undo them); the
        report says so.

    Raises
    ------
    ValueError
        If ``submission`` does not exist or is neither ``.ipynb`` nor ``.py``, ``timeout <= 0``,
        or the secret is too short or unreadable.
    IsolationUnavailable
        (a ``ValueError``) for ``isolation="bwrap"`` where bubblewrap is missing or cannot start.
    """
    sub_path = Path(submission)
    if not sub_path.is_file():
        raise ValueError(f"submission must be an existing .ipynb or .py file, got {str(sub_path)!r}")
    if sub_path.suffix not in (".ipynb", ".py"):
        raise ValueError(f"submission must be a .ipynb notebook or a .py module, got "
                         f"{str(sub_path)!r}")
    timeout = float(timeout)
    if not np.isfinite(timeout) or timeout <= 0:
        raise ValueError(f"timeout must be a number of seconds > 0, got {timeout!r}")
    if isolation not in ("bwrap", "guards"):
        raise ValueError(f"isolation must be 'bwrap' or 'guards', got {isolation!r}")
    key = policy.read_secret(secret, secret_file)
    if key is not None:
        seed, hidden_seed = policy.secret_seed(key, "cases"), policy.secret_seed(key, "hidden")
    else:
        seed = policy.grading_seed() if seed is None else int(seed)
        hidden_seed = seed
    pts, hpts = policy.points_in_force(points)
    if source is not None:
        reference_files(source)
    isolation = resolve_isolation(isolation)
    cells, labels, error, ref = _submission_cells(sub_path, source)
    hidden = hidden_tests(ref) if ref is not None else {}
    expected = _expected_labels(ref) if ref is not None else None
    extra = tuple(lab for lab in labels if expected is not None and lab not in expected)
    labels = [lab for lab in labels if lab not in extra]
    known = [lab for lab in labels if lab in EQUATIONS]
    rows: dict[str, CheckResult] = {}
    if error:
        for lab in known:
            rows[lab] = _combine(lab, EQUATIONS[lab].func.__name__, [FamilyResult(
                "all", False, 0.0, pts[lab] + (hpts[lab] if lab in hidden else 0.0), error, 0,
                "missing")])
    elif known:
        blocked = [Path(source).resolve()] if source is not None else []
        with Submission(cells, timeout=timeout, blocked=blocked, isolation=isolation) as sub:
            names = _names(known)
            for lab in known:
                rows[lab] = _grade_label(lab, sub, names, hidden, seed=seed, n_cases=n_cases,
                                         pts=pts, hpts=hpts, hidden_seed=hidden_seed)
    results = [rows[lab] if lab in rows else _unknown(lab) for lab in labels]
    if not results and not error:
        error = "no exercise cells found (a code cell whose first line is '# Exercise: Eq. (LABEL)')"
    from hkrl_edu.grading import similarity

    ref_code: dict[str, str] = {}
    if ref is not None:
        for _, lab, src in notebooks.exercise_cells(_reference(ref)):
            ref_code[lab] = ref_code.get(lab, "") + "\n" + src
    flags = tuple(similarity.flags(cells, known, ref_code))
    report = GradeReport(str(submission), results, error, None if key is not None else seed,
                         timeout, str(source) if source is not None else None, isolation,
                         policy.secret_fingerprint(key), flags, extra)
    if key is not None:
        _scrub(report, key, (seed, hidden_seed))
    return report


def check_arguments(submissions, *, timeout: float = 120.0, source=None, points=None) -> None:
    """``ValueError`` on what would fail every submission alike (before a class is graded)."""
    for sub in map(Path, submissions):
        if not sub.is_file() or sub.suffix not in (".ipynb", ".py"):
            raise ValueError(f"submission must be an existing .ipynb notebook or .py module, got "
                             f"{str(sub)!r}")
    timeout = float(timeout)
    if not np.isfinite(timeout) or timeout <= 0:
        raise ValueError(f"timeout must be a number of seconds > 0, got {timeout!r}")
    if source is not None:
        reference_files(source)
    policy.points_in_force(points)


def _expected_labels(ref: Path) -> list[str]:
    return list(dict.fromkeys(lab for _, lab, _ in notebooks.exercise_cells(_reference(ref))))


def _scrub(report: GradeReport, key: bytes, seeds) -> None:
    """Replace any trace of the secret (its text, the seeds drawn from it) in the messages."""
    words = [key.decode("utf-8", "replace"), *(str(s) for s in seeds)]

    def clean(text: str) -> str:
        for w in words:
            if w and w in text:
                text = text.replace(w, "<secret>")
        return text

    report.error = clean(report.error)
    for r in report.results:
        r.message = clean(r.message)
        for f in r.families:
            f.message = clean(f.message)


def grade_safely(submission, labels=(), points=None, **kwargs) -> GradeReport:
    """:func:`grade`, except that a failure of the grader itself on this one submission gives a
    report of 0 points with the reason (the class run goes on).  ``labels``: the equations the
    submission was expected to answer (for the maximum of that report).  Only a missing
    bubblewrap still raises (it would fail every student alike); validate the other arguments
    first (:func:`check_arguments`)."""
    from hkrl_edu.grading._runner import IsolationUnavailable

    try:
        return grade(submission, points=points, **kwargs)
    except IsolationUnavailable:
        raise
    except Exception as exc:  # noqa: BLE001 - anything else is this submission's alone
        pts, hpts = policy.points_in_force(points)
        msg = f"the grader failed on this submission ({type(exc).__name__}: {str(exc)[:300]})"
        hid = kwargs.get("source") is not None
        rows = [_combine(lab, EQUATIONS[lab].func.__name__, [FamilyResult(
            "all", False, 0.0, pts[lab] + (hpts[lab] if hid else 0.0), msg, 0, "crashed")])
            for lab in labels if lab in EQUATIONS]
        return GradeReport(str(submission), rows, msg, kwargs.get("seed"),
                           float(kwargs.get("timeout", 120.0)),
                           str(kwargs["source"]) if hid else None,
                           kwargs.get("isolation", "bwrap"))
