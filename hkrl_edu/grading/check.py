"""``check``: one student function against the registered reference, with partial credit.

``check("3", actor_update)`` finds the code of ``actor_update`` (its notebook cell, or the
definitions of its ``.py`` file), runs it in a sandbox process where ``hkrl_edu`` cannot be
imported (:mod:`hkrl_edu.grading._runner`), calls it there on the seeded cases of
:mod:`hkrl_edu.grading.cases`, and compares the returned arrays with the reference here
(:mod:`hkrl_edu.grading.compare`).  The points (:data:`~hkrl_edu.grading.policy.POINTS`) are split
equally over the case families; a family scores when all its cases agree.

``check`` returns a :class:`CheckResult` when it earns points and raises :class:`CheckFailed` (an
``AssertionError``) when it earns none: a wrong, unimplemented or missing function fails the cell,
with nothing to set.  Under nbgrader the result's plain-text form is the points earned, which
nbgrader reads as the cell's partial credit.  ``check_cases`` does the same on cases given
explicitly: it is what the reference notebooks' hidden tests call.
"""

from __future__ import annotations

import ast
import atexit
import copy
import html
import linecache
import os
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from hkrl_edu.equations import EQUATIONS
from hkrl_edu.grading import _sandbox, cases, policy
from hkrl_edu.grading._runner import Cell, Outcome, Submission
from hkrl_edu.grading.compare import outcome_message

__all__ = ["CheckFailed", "CheckResult", "FamilyResult", "check", "check_cases"]


@dataclass
class FamilyResult:
    """One case family of a check: whether all its cases agreed, its points, what went wrong."""

    family: str
    passed: bool
    points: float
    max_points: float
    message: str
    n_cases: int = 0
    kind: str = "ok"


@dataclass
class CheckResult:
    """The outcome of checking one equation: points per family, and one message.

    ``bool(result)`` is ``result.passed`` (every family passed).  In a notebook it shows as a
    coloured box; its plain-text form (what nbgrader reads) is the points earned.
    """

    label: str
    name: str
    passed: bool
    points: float
    max_points: float
    message: str
    n_cases: int = 0
    families: list = field(default_factory=list)

    def __post_init__(self):
        self.families = [f if isinstance(f, FamilyResult) else FamilyResult(**f)
                         for f in self.families]

    def __bool__(self) -> bool:
        return bool(self.passed)

    @property
    def status(self) -> str:
        if self.passed:
            return "passed"
        return "partial" if self.points > 0 else "FAILED"

    def raise_for_failure(self) -> CheckResult:
        """Raise :class:`CheckFailed` unless every family passed; return ``self`` otherwise."""
        if not self.passed:
            raise CheckFailed(self)
        return self

    def __str__(self) -> str:
        head = (f"Eq. ({self.label}) {self.name}: {self.status} "
                f"({_pts(self.points)}/{_pts(self.max_points)} points)")
        return f"{head}\n{self.message}" if self.message else head

    def one_line(self) -> str:
        """The message on one line (newlines become `` | ``), for reports."""
        return " | ".join(ln for ln in self.message.splitlines() if ln.strip())

    def _repr_pretty_(self, p, cycle) -> None:  # IPython's text/plain: nbgrader's partial credit
        p.text(repr(float(self.points)))

    def _repr_html_(self) -> str:
        colour, bg, mark = {
            "passed": ("#1a7f37", "#e6f4ea", "&#10004;"),
            "partial": ("#9a6700", "#fff8c5", "&#9679;"),
        }.get(self.status, ("#b42318", "#fdecea", "&#10008;"))
        return (
            f'<div style="border-left: 4px solid {colour}; background: {bg}; padding: 6px 10px; '
            f'margin: 4px 0; font-family: sans-serif"><span style="color: {colour}; '
            f'font-weight: bold">{mark} Eq. ({html.escape(self.label)}) '
            f"<code>{html.escape(self.name)}</code>: {self.status}</span> "
            f"({_pts(self.points)}/{_pts(self.max_points)} points)"
            f'<pre style="white-space: pre-wrap; margin: 4px 0 0 0; background: none">'
            f"{html.escape(self.message)}</pre></div>"
        )

    def to_dict(self) -> dict:
        return asdict(self)


class CheckFailed(AssertionError):
    """Raised by :func:`check` when no points were earned; ``.result`` is the :class:`CheckResult`."""

    def __init__(self, result: CheckResult):
        super().__init__(str(result))
        self.result = result


def _pts(p: float) -> str:
    return f"{p:g}"


# -- targets: where the student's function runs ---------------------------------------------------


class LocalTarget:
    """Call functions of a namespace in this process (trusted code only: the tests' own
    reference-style solutions).  Outputs make the same round trip through the codec as the
    sandbox's, so that dtypes and non-array results look the same."""

    def __init__(self, namespace: dict):
        self.namespace = namespace

    def call(self, name, args, kwargs, timeout=None) -> Outcome:
        func = self.namespace.get(name)
        if not callable(func):
            return Outcome("missing", exc_type="missing" if func is None else type(func).__name__)
        try:
            with np.errstate(all="ignore"):
                value = func(*copy.deepcopy(args), **copy.deepcopy(kwargs))
        except Exception as exc:  # noqa: BLE001
            d = _sandbox._describe_exception(exc)
            return Outcome("raised", exc_type=d["type"], bases=tuple(d["bases"]),
                           message=d["message"], where=d["where"])
        arrays: dict = {}
        return Outcome("ok", value=_sandbox.decode(_sandbox.encode(value, arrays), arrays))


class StudentCodeError(Exception):
    """The student's function raised, hung or crashed when a hidden test called it."""


class Proxy:
    """A student's function as the grader's hidden tests see it: calling it runs the function in
    the submission's sandbox and returns its outputs (arrays)."""

    def __init__(self, target, name: str):
        self.target, self.name, self.__name__ = target, name, name

    def __call__(self, *args, **kwargs):
        out = self.target.call(self.name, args, kwargs)
        if out.status == "ok":
            return out.value
        if out.status == "missing":
            raise StudentCodeError(f"{self.name} is not defined")
        if out.status == "raised":
            raise StudentCodeError(f"{self.name} raised {out.exc_type}: {out.message}{out.where}")
        raise StudentCodeError(out.message)


# -- finding the code of a function ---------------------------------------------------------------


def _file_units(text: str) -> list[str]:
    """The definitions of a ``.py`` file, one unit per statement (so that one failing statement
    does not hide the next), each padded with blank lines to keep its line numbers: functions,
    classes, assignments and imports other than of ``hkrl_edu``."""
    tree = ast.parse(text)
    lines = text.splitlines()
    keep = (ast.FunctionDef, ast.ClassDef, ast.Assign, ast.AnnAssign)
    units = []
    for st in tree.body:
        ok = isinstance(st, keep)
        if isinstance(st, (ast.Import, ast.ImportFrom)):
            mods = [a.name for a in st.names] if isinstance(st, ast.Import) else [st.module or ""]
            ok = not any(m.partition(".")[0] == "hkrl_edu" for m in mods) and not getattr(
                st, "level", 0)
        if ok:
            first = min([st.lineno] + [d.lineno for d in getattr(st, "decorator_list", [])])
            units.append("\n" * (first - 1) + "\n".join(lines[first - 1:st.end_lineno]) + "\n")
    return units


def source_units(func) -> list[tuple[str, str]]:
    """``[(code, filename)]`` to run in the sandbox for ``func``: its whole notebook cell, or the
    definitions of its ``.py`` file.  Raises ``ValueError`` if the code cannot be found."""
    name = getattr(func, "__name__", type(func).__name__)
    code = getattr(func, "__code__", None)
    if code is None:
        raise ValueError(f"{name} must be a function defined with def in a notebook cell or a "
                         f".py file")
    filename = code.co_filename
    if os.path.isfile(filename):
        text = Path(filename).read_text(encoding="utf-8")
        return [(unit, filename) for unit in _file_units(text)]
    lines = linecache.getlines(filename)
    if lines:
        return [("".join(lines), filename)]
    raise ValueError(f"the code of {name} cannot be found (defined with exec?): define it with "
                     "def in a notebook cell or a .py file")


_LIVE: dict = {}
#: The results of the checks run so far (the grader counts a hidden test's cases with it).
RECORDED: list = []


def _submission_for(units, timeout: float) -> Submission:
    """A sandbox for these ``(code, filename)`` units, kept for the next call with the same code
    (check, then the hidden tests of the same cell)."""
    key = tuple(units)
    if _LIVE.get("key") != key or _LIVE["sub"].timeout != timeout:
        _close_live()
        cells = [Cell(f"cell{i}", code, filename, [], "the exercise cell")
                 for i, (code, filename) in enumerate(units)]
        _LIVE.update(key=key, sub=Submission(cells, timeout=timeout, blocked=_blocked(),
                                             isolation="auto"))
    return _LIVE["sub"]


def _close_live() -> None:
    sub = _LIVE.pop("sub", None)
    _LIVE.pop("key", None)
    if sub is not None:
        sub.close()


atexit.register(_close_live)


def _blocked() -> list[str]:
    src = os.environ.get(policy.SOURCE_ENV)
    return [src] if src else []


def _reference_of(func) -> bool:
    mod = str(getattr(func, "__module__", "") or "")
    return mod == "hkrl_edu" or mod.startswith("hkrl_edu.")


# -- evaluation -----------------------------------------------------------------------------------


def exercise_functions(label: str) -> dict[str, Callable]:
    """``name -> reference`` of the functions an exercise defines (extras first, then the
    registered one)."""
    if label not in EQUATIONS:
        raise ValueError(f"label must be one of {list(EQUATIONS)}, got {label!r}")
    return {**cases.extra_functions(label), EQUATIONS[label].func.__name__: EQUATIONS[label].func}


def run_family(label, target, names, family, family_cases, points, timeout) -> FamilyResult:
    """Run one family's cases until the first disagreement."""
    refs = exercise_functions(label)
    registered = EQUATIONS[label].func.__name__
    rtol, atol = cases.tolerance(label)
    for i, case in enumerate(family_cases, 1):
        canonical = case.fn or registered
        ref = refs[canonical]
        with np.errstate(all="ignore"):
            expected = ref(*copy.deepcopy(case.args), **copy.deepcopy(case.kwargs))
        fn = names.get(canonical, canonical)
        out = target.call(fn, case.args, case.kwargs, timeout)
        key = label if canonical == registered else f"{label}:{canonical}"
        kind, msg = outcome_message(label, key, fn, ref, case, out, expected, rtol, atol)
        if kind != "ok":
            return FamilyResult(family, False, 0.0, points, msg, i, kind)
    n = len(family_cases)
    return FamilyResult(family, True, points, points, f"{n} case{'s' * (n != 1)} agree", n)


def evaluate(label, target, names, *, family_cases, points, timeout) -> CheckResult:
    """Run every family of ``family_cases`` (``{family: [Case]}``) on ``target``."""
    share = float(points) / max(len(family_cases), 1)
    results: list[FamilyResult] = []
    for family, fam_cases in family_cases.items():
        if results and results[-1].kind in ("timeout", "missing"):
            prev = results[-1]
            msg = prev.message if prev.kind == "missing" else (
                "not run: an earlier case of this equation timed out")
            results.append(FamilyResult(family, False, 0.0, share, msg, 0, prev.kind))
            continue
        results.append(run_family(label, target, names, family, fam_cases, share, timeout))
    return _combine(label, names.get(EQUATIONS[label].func.__name__, "?"), results)


def _combine(label: str, name: str, fams: list[FamilyResult]) -> CheckResult:
    points = float(sum(f.points for f in fams))
    max_points = float(sum(f.max_points for f in fams))
    n = sum(f.n_cases for f in fams)
    passed = all(f.passed for f in fams)
    failed_msgs = list(dict.fromkeys(f.message for f in fams if not f.passed))
    if passed:
        counts = ", ".join(f"{f.family} {f.n_cases}" for f in fams)
        message = f"all {n} cases agree with the reference ({counts})"
    elif not any(f.passed for f in fams) and len(failed_msgs) == 1:
        message = failed_msgs[0]
    else:
        message = "\n".join(f"{f.family}: passed ({f.n_cases} case{'s' * (f.n_cases != 1)})"
                            if f.passed
                            else f"{f.family}: FAILED: {f.message}" for f in fams)
    return CheckResult(label, name, passed, points, max_points, message, n, fams)


def _zero(label: str, name: str, points: float, message: str) -> CheckResult:
    fam = FamilyResult("all", False, 0.0, float(points), message, 0, "missing")
    return CheckResult(label, name, False, 0.0, float(points), message, 0, [fam])


def _resolve(label: str, func, timeout: float):
    """``(target, names, early CheckResult or None)`` for a function, a Proxy or source text."""
    registered = EQUATIONS[label].func.__name__
    extras = {n: n for n in cases.extra_functions(label)}
    if isinstance(func, Proxy):  # the grader's hidden tests, calling into a submission's sandbox
        if not (cases._HIDDEN_SEED and isinstance(func.target, Submission)):
            return None, {}, (f"{func.name} is a grader's Proxy, not a function of yours: define "
                              f"{registered} with def in your code")
        return func.target, {**extras, registered: func.name}, None
    if isinstance(func, str):
        sub = _submission_for([(func, f"<Eq. ({label}) exercise>")], timeout)
        return sub, {**extras, registered: registered}, None
    if func is None:
        return None, {}, f"{registered} is not defined"
    if not callable(func):
        return None, {}, f"{registered} must be a function, got {type(func).__name__}"
    if _reference_of(func):
        return None, {}, (f"{func.__name__} is the package's reference implementation (imported),"
                          " not yours: define it in your code")
    try:
        units = source_units(func)
    except (ValueError, SyntaxError, OSError) as exc:
        return None, {}, str(exc)
    for name in extras:  # e.g. Eq. (2)'s ngnet_basis, from its own cell of the same notebook
        other = getattr(func, "__globals__", {}).get(name)
        if callable(other) and not _reference_of(other):
            try:
                more = source_units(other)
            except (ValueError, SyntaxError, OSError):
                continue
            units = [u for u in more if u not in units] + units
    return _submission_for(units, timeout), {**extras, registered: func.__name__}, None


def _check(label, func, *, seed=None, n_cases=None, points=None, timeout=None,
           family_cases=None) -> CheckResult:
    """:func:`check` without raising."""
    if label not in EQUATIONS:
        raise ValueError(f"label must be one of {list(EQUATIONS)}, got {label!r}")
    grading = policy.autograding()
    seed = (policy.grading_seed() if grading else 0) if seed is None else int(seed)
    n_cases = (cases.N_CASES_GRADE if grading else cases.N_CASES) if n_cases is None else n_cases
    if timeout is None:  # a proxy's sandbox has the grader's limit
        timeout = getattr(getattr(func, "target", None), "timeout", policy.CHECK_TIMEOUT)
    timeout = float(timeout)
    if points is None:
        points = policy.points_in_force()[0][label]
    if family_cases is None:
        family_cases = cases.families(label, seed, n_cases)
    target, names, early = _resolve(label, func, timeout)
    if early is not None:
        return _zero(label, EQUATIONS[label].func.__name__, points, early)
    with warnings.catch_warnings():  # a warning on stderr would cost the cell its nbgrader points
        warnings.simplefilter("ignore")
        res = evaluate(label, target, names, family_cases=family_cases, points=points,
                       timeout=timeout)
    errors = [] if isinstance(func, Proxy) else list(getattr(target, "exec_errors", {}).values())
    if errors and not res.passed:  # e.g. a cell that stopped before defining the function
        res.message += f"\n(note: {errors[-1]})"
    del RECORDED[:-100]
    RECORDED.append(res)
    return res


def check(label: str, func, *, seed: int | None = None, n_cases: int | None = None,
          timeout: float | None = None, raises: bool = True) -> CheckResult:
    """Check a student's implementation of equation ``label`` against the registered reference.

    Parameters
    ----------
    label : str
        A registered equation label, e.g. ``"3"`` or ``"dC"``.
    func : function, or str
        The student's function (defined with ``def`` in a notebook cell or a ``.py`` file), or
        the source code of an exercise cell.  Its cell (or file) runs in a sandbox process in
        which ``hkrl_edu`` cannot be imported; only numpy is there.
    seed, n_cases :
        The random cases: by default seed 0 and 3 draws per template, or under ``nbgrader
        autograde`` the grading seed and 5 draws (what ``hkrl-edu assignment grade`` uses).
    timeout : float
        Seconds per call of the function (default 20).
    raises : bool
        Raise :class:`CheckFailed` when no points are earned (the default: a check cell then
        fails for a wrong, unimplemented or missing function).

    Returns
    -------
    CheckResult
        The points of each family (one sample, batch, edge cases) and the first disagreement of
        each failing family, with a hint.
    """
    __tracebackhide__ = True  # IPython and pytest show the message, not check's own frames
    res = _check(label, func, seed=seed, n_cases=n_cases, timeout=timeout)
    if raises and res.points <= 0:
        raise CheckFailed(res)
    return res


def check_cases(label: str, func, tests, *, points: float | None = None,
                timeout: float | None = None, raises: bool = True) -> CheckResult:
    """Check ``func`` on cases given explicitly: the reference notebooks' hidden tests.

    ``tests`` is a list of ``(description, args)`` or ``(description, args, kwargs)``, where
    ``args`` is a tuple of inputs of the registered function (or a ``Case``).  The results are
    compared with the reference at the equation's tolerance; on a failure the message names the
    test, what was expected and what came.  Worth :data:`~hkrl_edu.grading.policy.HIDDEN_POINTS`
    ``[label]`` unless ``points`` is given.
    """
    __tracebackhide__ = True
    if label not in EQUATIONS:
        raise ValueError(f"label must be one of {list(EQUATIONS)}, got {label!r}")
    built = []
    for t in tests:
        if isinstance(t, cases.Case):
            built.append(t)
            continue
        desc, args, *rest = t
        args = args if isinstance(args, tuple) else (args,)
        built.append(cases.Case(f"hidden test: {desc}", args, dict(rest[0]) if rest else {},
                                cases.HIDDEN))
    if points is None:
        points = policy.points_in_force()[1][label]
    res = _check(label, func, points=points, timeout=timeout,
                 family_cases={cases.HIDDEN: built})
    if raises and res.points <= 0:
        raise CheckFailed(res)
    return res


def show(label: str) -> None:
    """Display equation ``label`` as :func:`hkrl_edu.equations.show` renders it (the formula and
    the package's code), and return nothing.

    The reference notebooks' show cells call this one: a show cell is an nbgrader test cell worth
    0 points, and nbgrader reads a test cell's value as its points, warning "treating other output
    as full credit" for anything else; a displayed output carries no value.
    """
    from hkrl_edu.equations import show as equation

    eq = equation(label)
    try:
        from IPython import get_ipython
        from IPython.display import display
    except ImportError:  # pragma: no cover - IPython comes with every notebook
        get_ipython = None
    if get_ipython is not None and get_ipython() is not None:
        display(eq)
    else:
        print(eq)
