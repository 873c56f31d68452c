r"""Course assignments: check a student's equation, make student notebooks, grade submissions.

Three pieces, all driven by the equation registry (:data:`hkrl_edu.equations.EQUATIONS`):

:func:`check`
    ``check("3", actor_update)`` runs a student's function against the registered reference on
    seeded random inputs of valid shapes (single samples, batches, m > 1 for the homeokinetic
    equations), on known values and on edge cases, and returns a :class:`CheckResult` that prints
    well in a notebook (first differing element, and a hint such as "check the sign of ..." or
    "transposed?").  ``assert check(...)`` and ``check(...).raise_for_failure()`` work under pytest.

:func:`make_assignment`
    Turns the reference notebooks into student notebooks: every solution region (between
    ``### BEGIN SOLUTION`` and ``### END SOLUTION``) becomes ``raise NotImplementedError()`` at the
    same indentation, hidden-test regions (``### BEGIN HIDDEN TESTS`` ... ``### END HIDDEN TESTS``)
    are removed and outputs are cleared.  These are nbgrader's and otter-grader's markers.

:func:`grade`
    Grades a submitted notebook (its ``# Exercise: Eq. (LABEL)`` cells) or ``.py`` module (every
    function named like a registered one) in a subprocess with a time limit, so that an infinite
    loop, a syntax error or a crash never stops the grader.

The notebook convention: one code cell per equation section whose first line is
``# Exercise: Eq. (LABEL)`` and which defines the function ``EQUATIONS[LABEL].func.__name__``
with the registered signature, its body between ``    ### BEGIN SOLUTION`` and
``    ### END SOLUTION``; the next cell calls ``check("LABEL", NAME)``.  Points are 1 per equation
unless :data:`POINTS` says otherwise.  ``docs/teaching.md`` is the instructor's guide.
"""

from __future__ import annotations

import copy
import csv
import hashlib
import html
import inspect
import io
import json
import linecache
import os
import re
import subprocess
import sys
import tempfile
import time
import traceback
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from hkrl_edu.equations import EQUATIONS, PAPER_ORDER, load_all

__all__ = [
    "GRADE_SEED",
    "POINTS",
    "CheckResult",
    "GradeReport",
    "assert_check",
    "check",
    "cli_grade",
    "cli_make",
    "exercise_cells",
    "grade",
    "make_assignment",
    "parse_points",
    "student_source",
]

#: Points per equation label.  Every registered equation is worth 1 point unless listed here with
#: another weight; instructors edit this dict (or assign to it before grading), e.g.
#: ``POINTS["dC"] = 3``.  A weight of 0 makes an equation ungraded practice.
POINTS: dict[str, float] = {label: 1.0 for label in PAPER_ORDER}

#: Seed of the random cases :func:`grade` uses: not the default ``seed=0`` of :func:`check`, so a
#: submission is graded on inputs the student has not seen.
GRADE_SEED = 2011

#: Random draws per input template in :func:`check` (and 5 in :func:`grade`).
N_CASES = 3

RTOL = 1e-7
ATOL = 1e-10

#: Environment variable: ``1`` makes :func:`check` raise ``AssertionError`` on failure (nbgrader).
RAISE_ENV = "HKRL_EDU_CHECK_RAISE"
#: Environment variable: point weights for :func:`grade`, ``"dC=3,dC0=2"`` or a JSON file's path.
POINTS_ENV = "HKRL_EDU_POINTS"
#: Environment variable for ``hkrl-edu assignment grade``: the reference notebooks' folder (or one
#: notebook), whose hidden tests then run (the ``source`` of :func:`grade`).
SOURCE_ENV = "HKRL_EDU_SOURCE"

SOLUTION_BEGIN = "### BEGIN SOLUTION"
SOLUTION_END = "### END SOLUTION"
HIDDEN_BEGIN = "### BEGIN HIDDEN TESTS"
HIDDEN_END = "### END HIDDEN TESTS"

_EXERCISE_RE = re.compile(r"^\s*#\s*Exercise:\s*Eq\.\s*\(\s*([^)\s]+)\s*\)")


def _points(label: str) -> float:
    return float(POINTS.get(label, 1.0))


# ================================================================================================
# check: one student function against the registered reference


@dataclass
class CheckResult:
    """The outcome of checking one student function against one registered equation.

    ``bool(result)`` is ``result.passed``, so ``assert check("3", f)`` works under pytest;
    :meth:`raise_for_failure` raises an ``AssertionError`` carrying the message.  In a notebook it
    renders as a coloured box (``_repr_html_``), elsewhere as one or two lines of text.

    Attributes
    ----------
    label : str
        The equation label, e.g. ``"3"``.
    name : str
        The function's expected name, e.g. ``"actor_update"``.
    passed : bool
        Whether every case agreed with the reference.
    points, max_points : float
        Points earned (``max_points`` if passed, else 0) and available (:data:`POINTS`).
    message : str
        What went wrong (the case, the first differing element with index, expected and got, or the
        exception raised, and a hint), or a summary of the cases run.
    n_cases : int
        Number of cases run (up to and including the first failure).
    """

    label: str
    name: str
    passed: bool
    points: float
    max_points: float
    message: str
    n_cases: int = 0

    def __bool__(self) -> bool:
        return bool(self.passed)

    def raise_for_failure(self) -> CheckResult:
        """Raise ``AssertionError(message)`` unless passed; return ``self`` otherwise."""
        if not self.passed:
            raise AssertionError(str(self))
        return self

    @property
    def status(self) -> str:
        return "passed" if self.passed else "FAILED"

    def __str__(self) -> str:
        head = (
            f"Eq. ({self.label}) {self.name}: {self.status} "
            f"({_fmt_points(self.points)}/{_fmt_points(self.max_points)} points)"
        )
        return f"{head}\n{self.message}" if self.message else head

    def _repr_markdown_(self) -> str:
        mark = "✅" if self.passed else "❌"
        eq = EQUATIONS.get(self.label)
        latex = f"\n\n$${eq.latex}$$" if (eq is not None and not self.passed) else ""
        return (
            f"{mark} **Eq. ({self.label})** `{self.name}`: **{self.status}** "
            f"({_fmt_points(self.points)}/{_fmt_points(self.max_points)} points)\n\n"
            f"```text\n{self.message}\n```{latex}\n"
        )

    def _repr_html_(self) -> str:
        colour, bg, mark = (
            ("#1a7f37", "#e6f4ea", "&#10004;")
            if self.passed
            else ("#b42318", "#fdecea", "&#10008;")
        )
        return (
            f'<div style="border-left: 4px solid {colour}; background: {bg}; padding: 6px 10px; '
            f'margin: 4px 0; font-family: sans-serif">'
            f'<span style="color: {colour}; font-weight: bold">'
            f"{mark} Eq. ({html.escape(self.label)})"
            f" <code>{html.escape(self.name)}</code>: {self.status}</span> "
            f"({_fmt_points(self.points)}/{_fmt_points(self.max_points)} points)"
            f'<pre style="white-space: pre-wrap; margin: 4px 0 0 0; background: none">'
            f"{html.escape(self.message)}</pre></div>"
        )


def _fmt_points(p: float) -> str:
    return f"{p:g}"


@dataclass
class _Case:
    """One set of inputs: a short description, positional and keyword arguments."""

    desc: str
    args: tuple
    kwargs: dict = field(default_factory=dict)


# -- input generators ----------------------------------------------------------------------------

_TEMPLATES: dict[str, list[Callable[[np.random.Generator], _Case]]] = {}
_EDGES: dict[str, Callable[[], list[_Case]]] = {}


def _template(*labels):
    def reg(fn):
        for lab in labels:
            _TEMPLATES.setdefault(lab, []).append(fn)
        return fn

    return reg


def _edges(label):
    def reg(fn):
        _EDGES[label] = fn
        return fn

    return reg


def _randn(rng, *shape, scale=1.0):
    return scale * rng.standard_normal(shape)


def _orth(rng, batch, k):
    """Random orthogonal matrices of shape batch + (k, k)."""
    q, r = np.linalg.qr(rng.standard_normal(tuple(batch) + (k, k)))
    return q * np.sign(np.diagonal(r, axis1=-2, axis2=-1))[..., None, :]


def _wellcond(rng, batch, rows, cols):
    """Matrices batch + (rows, cols) with singular values in [0.6, 1.8] (condition number <= 3)."""
    k = min(rows, cols)
    sv = rng.uniform(0.6, 1.8, tuple(batch) + (k,))
    U = _orth(rng, batch, rows)[..., :, :k]
    V = _orth(rng, batch, cols)[..., :k, :]
    return U @ (sv[..., :, None] * V)


def _basis(rng, *shape):
    """Normalised NGnet-like basis: positive, summing to 1 over the last axis."""
    a = np.exp(rng.standard_normal(shape))
    return a / a.sum(axis=-1, keepdims=True)


# Eq. (1): command(A, n, sigma, u_max=1.0)
@_template("1")
def _c1_single(rng):
    return _Case("one sample", (float(_randn(rng)), float(_randn(rng)), float(rng.uniform(0, 1))))


@_template("1")
def _c1_batch(rng):
    return _Case(
        "batch of 6, u_max = 5",
        (_randn(rng, 6), _randn(rng, 6), rng.uniform(0, 1, 6)),
        {"u_max": 5.0},
    )


@_template("1")
def _c1_axes(rng):
    return _Case(
        "batch (4, 3) with shared sigma (4, 1), u_max = 2.5",
        (_randn(rng, 4, 3), _randn(rng, 4, 3), rng.uniform(0, 1, (4, 1)), 2.5),
    )


@_edges("1")
def _e1():
    return [
        _Case("A = n = 0 gives u = 0", (0.0, 0.0, 0.5)),
        _Case("sigma = 0: no probe", (np.array([0.3, -1.2]), np.array([5.0, -5.0]), 0.0, 5.0)),
        _Case("a large A saturates at u_max", (np.array([1e6, -1e6]), np.zeros(2), 0.5, 5.0)),
    ]


# Eq. (2): ngnet(w, b)
@_template("2")
def _c2_single(rng):
    return _Case("one NGnet, K = 9", (_randn(rng, 9), _basis(rng, 9)))


@_template("2")
def _c2_batch(rng):
    return _Case("batch of 5, K = 9", (_randn(rng, 5, 9), _basis(rng, 5, 9)))


@_template("2")
def _c2_axes(rng):
    return _Case(
        "batch of 2 x 3 NGnets (axes), K = 4", (_randn(rng, 2, 3, 4), _basis(rng, 2, 3, 4))
    )


@_template("2")
def _c2_shared(rng):
    return _Case(
        "shared weights (K,) against a batch of bases (5, K)", (_randn(rng, 7), _basis(rng, 5, 7))
    )


@_edges("2")
def _e2():
    return [
        _Case(
            "constant weights w_i = 2.5: A = 2.5 (the basis sums to 1)",
            (np.full(6, 2.5), np.full(6, 1 / 6)),
        )
    ]


# Eq. (3): actor_update(delta, n, dA_dw, eta_A, dt)
@_template("3")
def _c3_single(rng):
    return _Case(
        "one sample, K = 8", (float(_randn(rng)), float(_randn(rng)), _basis(rng, 8), 5.0, 0.02)
    )


@_template("3")
def _c3_batch(rng):
    return _Case(
        "batch of 6, K = 8", (_randn(rng, 6), _randn(rng, 6), _basis(rng, 6, 8), 1.5, 0.05)
    )


@_template("3")
def _c3_axes(rng):
    return _Case(
        "batch of 4 with 3 actor outputs, delta (4, 1), K = 5",
        (_randn(rng, 4, 1), _randn(rng, 4, 3), _basis(rng, 4, 3, 5), 5.0, 0.02),
    )


@_edges("3")
def _e3():
    return [
        _Case("delta = 0: no update", (0.0, 1.0, np.full(4, 0.25), 5.0, 0.02)),
        _Case(
            "delta = n = 1, eta_A = 5, dt = 0.02: dw = 0.1 b",
            (1.0, 1.0, np.full(4, 0.25), 5.0, 0.02),
        ),
    ]


# Eq. (4): td_error(r, V, V_dot, tau)
@_template("4")
def _c4_single(rng):
    return _Case(
        "one sample, tau = 0.5", (float(_randn(rng)), float(_randn(rng)), float(_randn(rng)), 0.5)
    )


@_template("4")
def _c4_batch(rng):
    return _Case("batch of 7, tau = 2", (_randn(rng, 7), _randn(rng, 7), _randn(rng, 7), 2.0))


@_template("4")
def _c4_broadcast(rng):
    return _Case(
        "r (3, 1) against V, V_dot (3, 4), tau = 1",
        (_randn(rng, 3, 1), _randn(rng, 3, 4), _randn(rng, 3, 4), 1.0),
    )


@_edges("4")
def _e4():
    return [
        _Case("V = V_dot = 0: delta = r", (np.array([1.0, -2.0]), np.zeros(2), np.zeros(2), 1.0)),
        _Case("r = V_dot = 0, V = 1, tau = 0.5: delta = -2", (0.0, 1.0, 0.0, 0.5)),
    ]


# Eq. (s): s(x)
@_template("s")
def _cs_single(rng):
    return _Case("one value", (float(_randn(rng, scale=2.0)),))


@_template("s")
def _cs_batch(rng):
    return _Case("array (3, 5)", (_randn(rng, 3, 5, scale=3.0),))


@_edges("s")
def _es():
    return [
        _Case("s(0) = 0", (0.0,)),
        _Case("s(2/pi) = 1/2", (np.array([2 / np.pi, -2 / np.pi]),)),
        _Case("s(+-1e8) -> +-1", (np.array([1e8, -1e8]),)),
    ]


# Eq. (sigma): probe_strength(V, sigma0, V0, V1)
@_template("sigma")
def _csig_single(rng):
    return _Case("one value inside [V0, V1]", (float(rng.uniform(-1, 1)), 0.5, -1.0, 1.0))


@_template("sigma")
def _csig_batch(rng):
    return _Case(
        "batch of 9 spanning below V0 to above V1, V0 = -0.5, V1 = 2",
        (rng.uniform(-2, 3.5, 9), 0.8, -0.5, 2.0),
    )


@_edges("sigma")
def _esig():
    return [
        _Case("V = V0 gives sigma0, V = V1 gives 0", (np.array([-1.0, 1.0]), 0.5, -1.0, 1.0)),
        _Case(
            "below V0 stays sigma0, above V1 stays 0 (clipped)",
            (np.array([-5.0, -1.5, 1.5, 5.0]), 0.5, -1.0, 1.0),
        ),
        _Case("halfway: sigma0 / 2", (0.0, 0.5, -1.0, 1.0)),
    ]


# Eq. (noise): coloured_noise_step(n, N, dt, tau_n=0.1)
@_template("noise")
def _cn_single(rng):
    return _Case(
        "one value, dt = 0.02, tau_n = 0.1", (float(_randn(rng)), float(_randn(rng)), 0.02, 0.1)
    )


@_template("noise")
def _cn_batch(rng):
    return _Case("batch of 8, dt = 0.05, default tau_n", (_randn(rng, 8), _randn(rng, 8), 0.05))


@_template("noise")
def _cn_axes(rng):
    return _Case(
        "batch (3, 12), dt = 0.01, tau_n = 0.3",
        (_randn(rng, 3, 12), _randn(rng, 3, 12), 0.01),
        {"tau_n": 0.3},
    )


@_edges("noise")
def _en():
    return [
        _Case(
            "N = 0: pure decay n exp(-dt/tau_n)", (np.array([1.0, -2.0]), np.zeros(2), 0.02, 0.1)
        ),
        _Case("n = 0: the innovation sqrt(1 - a^2) N", (0.0, 1.0, 0.02, 0.1)),
    ]


# Eq. (5): motor_command(A, K, sigma)
@_template("5")
def _c5_single(rng):
    return _Case("one sample, m = 3", (_randn(rng, 3), rng.uniform(-1, 1, 3), 0.5))


@_template("5")
def _c5_batch(rng):
    return _Case(
        "batch of 4, m = 2, sigma (4, 1)",
        (_randn(rng, 4, 2), rng.uniform(-1, 1, (4, 2)), rng.uniform(0, 1, (4, 1))),
    )


@_edges("5")
def _e5():
    return [
        _Case("sigma = 0: u = s(A)", (np.array([0.0, 1.0, -3.0]), np.ones(3), 0.0)),
        _Case("A = 0: u = s(sigma K)", (np.zeros(2), np.array([1.0, -1.0]), 0.5)),
    ]


# Eq. (6): probe(x, C, C0)
@_template("6")
def _c6_single(rng):
    return _Case("one sample, n = 4, m = 3", (_randn(rng, 4), _randn(rng, 3, 4), _randn(rng, 3)))


@_template("6")
def _c6_pendulum(rng):
    return _Case("one sample, n = 2, m = 1", (_randn(rng, 2), _randn(rng, 1, 2), _randn(rng, 1)))


@_template("6")
def _c6_batch(rng):
    return _Case(
        "batch of 5, n = 4, m = 3", (_randn(rng, 5, 4), _randn(rng, 5, 3, 4), _randn(rng, 5, 3))
    )


@_template("6")
def _c6_shared(rng):
    return _Case(
        "batch of 5 sensor vectors, shared C (3, 4) and C0 (3,)",
        (_randn(rng, 5, 4), _randn(rng, 3, 4), _randn(rng, 3)),
    )


@_edges("6")
def _e6():
    return [
        _Case("C = 0: K = tanh(C0)", (np.ones(4), np.zeros((3, 4)), np.array([0.5, -1.0, 0.0]))),
        _Case("C = I, C0 = 0: K = tanh(x)", (np.array([0.3, -0.7]), np.eye(2), np.zeros(2))),
    ]


# Eq. (7): model_prediction(u, D, D0)
@_template("7")
def _c7_single(rng):
    return _Case(
        "one sample, n = 4, m = 3", (rng.uniform(-1, 1, 3), _randn(rng, 4, 3), _randn(rng, 4))
    )


@_template("7")
def _c7_batch(rng):
    return _Case(
        "batch of 5, n = 4, m = 3",
        (rng.uniform(-1, 1, (5, 3)), _randn(rng, 5, 4, 3), _randn(rng, 5, 4)),
    )


@_template("7")
def _c7_pendulum(rng):
    return _Case(
        "batch of 3, n = 2, m = 1",
        (rng.uniform(-1, 1, (3, 1)), _randn(rng, 3, 2, 1), _randn(rng, 3, 2)),
    )


@_edges("7")
def _e7():
    return [_Case("u = 0: x_hat = D0", (np.zeros(3), np.ones((4, 3)), np.arange(4.0)))]


# Eq. (dD): model_update(xi, u, eps_D=0.1, eps_D0=None)
@_template("dD")
def _cdD_single(rng):
    return _Case("one sample, n = 4, m = 3, default rates", (_randn(rng, 4), rng.uniform(-1, 1, 3)))


@_template("dD")
def _cdD_batch(rng):
    return _Case(
        "batch of 5, n = 4, m = 3, eps_D = 0.05",
        (_randn(rng, 5, 4), rng.uniform(-1, 1, (5, 3)), 0.05),
    )


@_template("dD")
def _cdD_rates(rng):
    return _Case(
        "one sample, n = 2, m = 1, eps_D = 0.3, eps_D0 = 0.01",
        (_randn(rng, 2), rng.uniform(-1, 1, 1)),
        {"eps_D": 0.3, "eps_D0": 0.01},
    )


@_edges("dD")
def _edD():
    return [
        _Case("xi = 0: no change", (np.zeros(4), np.ones(3))),
        _Case("eps_D0 = None means 0.2 eps_D", (np.ones(2), np.ones(2), 0.5, None)),
    ]


# Eq. (8): motor_error_residual(u, eta, xi, D, D0)
@_template("8")
def _c8_single(rng):
    return _Case(
        "one sample, n = 4, m = 3",
        (
            rng.uniform(-1, 1, 3),
            _randn(rng, 3, scale=0.1),
            _randn(rng, 4, scale=0.1),
            _randn(rng, 4, 3),
            _randn(rng, 4),
        ),
    )


@_template("8")
def _c8_batch(rng):
    return _Case(
        "batch of 5, n = 4, m = 3",
        (
            rng.uniform(-1, 1, (5, 3)),
            _randn(rng, 5, 3, scale=0.1),
            _randn(rng, 5, 4, scale=0.1),
            _randn(rng, 5, 4, 3),
            _randn(rng, 5, 4),
        ),
    )


@_edges("8")
def _e8():
    D = np.array([[1.0, 0.5], [0.0, 2.0], [0.3, -1.0]])
    eta = np.array([0.1, -0.2])
    return [
        _Case(
            "xi = D eta: Eq. (8) holds, residual 0",
            (np.array([0.2, 0.4]), eta, D @ eta, D, np.ones(3)),
        )
    ]


# Eq. (9): motor_error(xi, D, lambda_D=1e-6)
@_template("9")
def _c9_single(rng):
    return _Case("one sample, n = 4, m = 3", (_randn(rng, 4), _wellcond(rng, (), 4, 3)))


@_template("9")
def _c9_pendulum(rng):
    return _Case("one sample, n = 2, m = 1", (_randn(rng, 2), _wellcond(rng, (), 2, 1)))


@_template("9")
def _c9_batch(rng):
    return _Case(
        "batch of 5, n = 4, m = 3, lambda_D = 0.5",
        (_randn(rng, 5, 4), _wellcond(rng, (5,), 4, 3), 0.5),
    )


@_template("9")
def _c9_square(rng):
    return _Case(
        "batch of 3, n = m = 2, lambda_D = 0",
        (_randn(rng, 3, 2), _wellcond(rng, (3,), 2, 2)),
        {"lambda_D": 0.0},
    )


@_edges("9")
def _e9():
    D = np.array([[1.0, 0.0], [0.0, 2.0], [0.0, 0.0]])
    return [_Case("xi = D e with lambda_D = 0: eta = e", (D @ np.array([0.5, -0.25]), D, 0.0))]


# Eq. (J): loop_jacobian(gp, C, D)
@_template("J")
def _cJ_single(rng):
    return _Case(
        "one sample, n = 4, m = 3", (rng.uniform(0.2, 1, 3), _randn(rng, 3, 4), _randn(rng, 4, 3))
    )


@_template("J")
def _cJ_batch(rng):
    return _Case(
        "batch of 5, n = 4, m = 3",
        (rng.uniform(0.2, 1, (5, 3)), _randn(rng, 5, 3, 4), _randn(rng, 5, 4, 3)),
    )


@_template("J")
def _cJ_pendulum(rng):
    return _Case(
        "batch of 3, n = 2, m = 1",
        (rng.uniform(0.2, 1, (3, 1)), _randn(rng, 3, 1, 2), _randn(rng, 3, 2, 1)),
    )


@_edges("J")
def _eJ():
    return [
        _Case(
            "g' = 1: J = C D",
            (
                np.ones(2),
                np.array([[1.0, 2.0, 0.0], [0.0, 1.0, -1.0]]),
                np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]),
            ),
        )
    ]


# Eq. (nu): shift(eta, J) and Eq. (10): error_from_eta(eta, J) take the same inputs
@_template("nu", "10")
def _cnu_single(rng):
    return _Case("one sample, m = 3", (_randn(rng, 3), _wellcond(rng, (), 3, 3)))


@_template("nu", "10")
def _cnu_batch(rng):
    return _Case("batch of 5, m = 3", (_randn(rng, 5, 3), _wellcond(rng, (5,), 3, 3)))


@_template("nu", "10")
def _cnu_pendulum(rng):
    return _Case("batch of 4, m = 1", (_randn(rng, 4, 1), _wellcond(rng, (4,), 1, 1)))


@_edges("nu")
def _enu():
    return [_Case("J = 2 I: nu = eta / 2", (np.array([1.0, -3.0]), 2.0 * np.eye(2)))]


# Eq. (10): error_from_eta(eta, J); its random cases are those of Eq. (nu) above
@_edges("10")
def _e10():
    return [
        _Case("J = I: E = |eta|^2", (np.array([1.0, 2.0]), np.eye(2))),
        _Case("eta = 0: E = 0", (np.zeros(3), np.diag([1.0, 2.0, 3.0]))),
    ]


# Eq. (E): error_from_shift(nu)
@_template("E")
def _cE_single(rng):
    return _Case("one sample, m = 3", (_randn(rng, 3),))


@_template("E")
def _cE_batch(rng):
    return _Case("batch (2, 5), m = 3", (_randn(rng, 2, 5, 3),))


@_edges("E")
def _eE():
    return [
        _Case("nu = (3, 4): E = 25", (np.array([3.0, 4.0]),)),
        _Case("nu = 0: E = 0", (np.zeros(1),)),
    ]


def _hk_inputs(rng, batch, n, m):
    """chi, nu, eta, g, gp, x, D for the controller updates (random, valid ranges)."""
    b = tuple(batch)
    return (
        _randn(rng, *b, m),
        _randn(rng, *b, m),
        _randn(rng, *b, m, scale=0.3),
        rng.uniform(-0.9, 0.9, b + (m,)),
        rng.uniform(0.2, 1.0, b + (m,)),
        rng.uniform(-1, 1, b + (n,)),
        _randn(rng, *b, n, m),
    )


# Eq. (dC): controller_update(chi, nu, eta, g, gp, x, D, eps_C=0.1)
@_template("dC")
def _cdC_single(rng):
    return _Case("one sample, n = 4, m = 3, default eps_C", _hk_inputs(rng, (), 4, 3))


@_template("dC")
def _cdC_batch(rng):
    return _Case("batch of 5, n = 4, m = 3, eps_C = 0.01", _hk_inputs(rng, (5,), 4, 3) + (0.01,))


@_template("dC")
def _cdC_square(rng):
    return _Case("one sample, n = m = 3, eps_C = 0.2", _hk_inputs(rng, (), 3, 3), {"eps_C": 0.2})


@_template("dC")
def _cdC_pendulum(rng):
    return _Case("batch of 3, n = 2, m = 1", _hk_inputs(rng, (3,), 2, 1))


@_edges("dC")
def _edC():
    return [
        _Case(
            "eta = 0 and nu = 0: no change",
            (
                np.ones(3),
                np.zeros(3),
                np.zeros(3),
                np.full(3, 0.5),
                np.full(3, 0.5),
                np.ones(4),
                np.ones((4, 3)),
            ),
        )
    ]


# Eq. (dC0): bias_update(chi, eta, g, gp, eps_C=0.1)
@_template("dC0")
def _cdC0_single(rng):
    chi, _, eta, g, gp, _, _ = _hk_inputs(rng, (), 4, 3)
    return _Case("one sample, m = 3, default eps_C", (chi, eta, g, gp))


@_template("dC0")
def _cdC0_batch(rng):
    chi, _, eta, g, gp, _, _ = _hk_inputs(rng, (5,), 4, 2)
    return _Case("batch of 5, m = 2, eps_C = 0.01", (chi, eta, g, gp, 0.01))


@_edges("dC0")
def _edC0():
    return [
        _Case("g = 0 (z = 0): no change", (np.ones(2), np.ones(2), np.zeros(2), np.ones(2))),
        _Case(
            "chi = eta = g = gp = 1, eps_C = 0.1: dC0 = -0.2",
            (np.ones(1), np.ones(1), np.ones(1), np.ones(1), 0.1),
        ),
    ]


# Eq. (11): td_error_euler(r, V, V_prev, dt, tau)
@_template("11")
def _c11_single(rng):
    return _Case(
        "one sample, dt = 0.02, tau = 1",
        (float(_randn(rng)), float(_randn(rng)), float(_randn(rng)), 0.02, 1.0),
    )


@_template("11")
def _c11_batch(rng):
    return _Case(
        "batch of 7, dt = 0.1, tau = 0.5",
        (_randn(rng, 7), _randn(rng, 7), _randn(rng, 7), 0.1, 0.5),
    )


@_edges("11")
def _e11():
    return [
        _Case(
            "V = V_prev = 0: delta = r",
            (np.array([1.0, -2.0]), np.zeros(2), np.zeros(2), 0.02, 1.0),
        ),
        _Case(
            "r = 0, V = V_prev = 1, dt = 0.02, tau = 1: delta = -1/tau = -1",
            (0.0, 1.0, 1.0, 0.02, 1.0),
        ),
    ]


# Eq. (12): critic_update(delta, dV_dw_prev, eta_C, dt)
@_template("12")
def _c12_single(rng):
    return _Case("one sample, K = 8", (float(_randn(rng)), _basis(rng, 8), 1.0, 0.02))


@_template("12")
def _c12_batch(rng):
    return _Case("batch of 6, K = 8", (_randn(rng, 6), _basis(rng, 6, 8), 2.0, 0.05))


@_template("12")
def _c12_axes(rng):
    return _Case(
        "batch of 4, dV_dw_prev (4, 3, 5): several NGnets per learner",
        (_randn(rng, 4), _basis(rng, 4, 3, 5), 1.0, 0.02),
    )


@_edges("12")
def _e12():
    return [_Case("delta = 0: no update", (0.0, np.full(4, 0.25), 1.0, 0.02))]


# -- known mistakes: (hint, wrong implementation with the reference's signature) ------------------


def _s(x):
    return (2.0 / np.pi) * np.arctan(0.5 * np.pi * np.asarray(x, dtype=float))


def _mv(A, v):
    return (A @ v[..., None])[..., 0]


def _T(A):
    return np.swapaxes(A, -1, -2)


def _solve(A, b):
    return np.linalg.solve(A, b[..., None])[..., 0]


_MISTAKES: dict[str, list[tuple[str, Callable]]] = {
    "1": [
        (
            "multiply by u_max: u = u_max s(A + sigma n)",
            lambda A, n, sigma, u_max=1.0: _s(A + sigma * n),
        ),
        (
            "the probe n is scaled by sigma: u = u_max s(A + sigma n)",
            lambda A, n, sigma, u_max=1.0: u_max * _s(A + n),
        ),
        (
            "s is (2/pi) arctan(pi x / 2), not tanh",
            lambda A, n, sigma, u_max=1.0: u_max * np.tanh(A + sigma * n),
        ),
    ],
    "2": [],
    "3": [
        (
            "the rule is applied as an Euler step: multiply by dt",
            lambda delta, n, dA_dw, eta_A, dt: eta_A * (delta * n)[..., None] * dA_dw,
        ),
        (
            "the update correlates delta with the probe n: multiply by n",
            lambda delta, n, dA_dw, eta_A, dt: (
                eta_A * dt * (delta * np.ones_like(n))[..., None] * dA_dw
            ),
        ),
    ],
    "4": [
        (
            "the value term is -V / tau (divide by tau)",
            lambda r, V, V_dot, tau: r - V * tau + V_dot,
        ),
        (
            "check the sign of V / tau: delta = r - V / tau + dV/dt",
            lambda r, V, V_dot, tau: r + V / tau + V_dot,
        ),
        (
            "check the sign of dV/dt: delta = r - V / tau + dV/dt",
            lambda r, V, V_dot, tau: r - V / tau - V_dot,
        ),
    ],
    "s": [
        ("s is (2/pi) arctan(pi x / 2), not tanh", lambda x: np.tanh(x)),
        ("the argument of arctan is pi x / 2", lambda x: (2.0 / np.pi) * np.arctan(x)),
        ("the factor in front is 2/pi", lambda x: np.arctan(0.5 * np.pi * x)),
    ],
    "sigma": [
        (
            "clip the ratio (V1 - V)/(V1 - V0) to [0, 1] (min and max)",
            lambda V, sigma0, V0, V1: sigma0 * (V1 - V) / (V1 - V0),
        ),
        (
            "the ratio is (V1 - V)/(V1 - V0): sigma is largest at low value",
            lambda V, sigma0, V0, V1: sigma0 * np.clip((V - V0) / (V1 - V0), 0, 1),
        ),
    ],
    "noise": [
        (
            "a = exp(-dt / tau_n) (the exact discretisation), not 1 - dt/tau_n",
            lambda n, N, dt, tau_n=0.1: (
                (1 - dt / tau_n) * n + np.sqrt(1 - (1 - dt / tau_n) ** 2) * N
            ),
        ),
        (
            "the noise gain is sqrt(1 - a^2), not 1 - a^2",
            lambda n, N, dt, tau_n=0.1: np.exp(-dt / tau_n) * n + (1 - np.exp(-2 * dt / tau_n)) * N,
        ),
        (
            "the noise gain is sqrt(1 - a^2), not sqrt(dt / tau_n) (Euler's, variance != 1)",
            lambda n, N, dt, tau_n=0.1: np.exp(-dt / tau_n) * n + np.sqrt(dt / tau_n) * N,
        ),
        (
            "a = exp(-dt / tau_n): check the ratio, not exp(-tau_n / dt)",
            lambda n, N, dt, tau_n=0.1: (
                np.exp(-tau_n / dt) * n + np.sqrt(1 - np.exp(-2 * tau_n / dt)) * N
            ),
        ),
    ],
    "5": [
        ("s is (2/pi) arctan(pi x / 2), not tanh", lambda A, K, sigma: np.tanh(A + sigma * K)),
        ("the probe K is scaled by sigma", lambda A, K, sigma: _s(A + K)),
    ],
    "6": [
        ("add the bias: K = g(C x + C0)", lambda x, C, C0: np.tanh(_mv(C, x))),
        ("g is tanh here (not the output function s)", lambda x, C, C0: _s(_mv(C, x) + C0)),
    ],
    "7": [("add the bias: x_hat = D u + D0", lambda u, D, D0: _mv(D, u))],
    "dD": [
        (
            "when eps_D0 is None it is 0.2 * eps_D",
            lambda xi, u, eps_D=0.1, eps_D0=None: (
                -eps_D * xi[..., :, None] * u[..., None, :],
                -(eps_D if eps_D0 is None else eps_D0) * xi,
            ),
        ),
    ],
    "8": [
        (
            "check the sign of xi: the residual is M(u + eta) - M(u) - xi",
            lambda u, eta, xi, D, D0: _mv(D, eta) + xi,
        )
    ],
    "9": [
        (
            "use the regularised inverse (D^T D + lambda_D I)^{-1} D^T xi, with lambda_D",
            lambda xi, D, lambda_D=1e-6: _solve(_T(D) @ D, _mv(_T(D), xi)),
        ),
        (
            "eta = (D^T D + lambda_D I)^{-1} D^T xi: do not forget the inverse",
            lambda xi, D, lambda_D=1e-6: _mv(_T(D), xi),
        ),
    ],
    "J": [
        (
            "G' = diag(g') multiplies from the left: it scales the rows of C D, not its columns",
            lambda gp, C, D: (C @ D) * gp[..., None, :],
        ),
        ("multiply by G' = diag(g'(z))", lambda gp, C, D: C @ D),
    ],
    "nu": [
        (
            "nu = J^{-1} eta: solve with J, not with J^T (transposed?)",
            lambda eta, J: _solve(_T(J), eta),
        ),
        (
            "nu = J^{-1} eta: solve J nu = eta instead of multiplying by J",
            lambda eta, J: _mv(J, eta),
        ),
    ],
    "10": [
        (
            "E = eta^T (J J^T)^{-1} eta: J J^T, not J^T J",
            lambda eta, J: np.sum(eta * _solve(_T(J) @ J, eta), -1),
        ),
        (
            "E = eta^T (J J^T)^{-1} eta: invert J J^T",
            lambda eta, J: np.sum(eta * _mv(J @ _T(J), eta), -1),
        ),
    ],
    "E": [
        (
            "E = nu^T nu is the squared norm (no square root)",
            lambda nu: np.sqrt(np.sum(nu * nu, -1)),
        ),
        ("E = nu^T nu sums over the last axis only (one E per sample)", lambda nu: np.sum(nu * nu)),
    ],
    "dC": [
        (
            "divide by g': the term is chi o g o (g')^{-1} o eta",
            lambda chi, nu, eta, g, gp, x, D, eps_C=0.1: (
                eps_C
                * (
                    chi[..., :, None] * _mv(D, nu)[..., None, :]
                    - 2 * (chi * g * eta * gp)[..., :, None] * x[..., None, :]
                )
            ),
        ),
        (
            "the second term carries a factor 2: -2 (chi o g o g'^{-1} o eta) x^T",
            lambda chi, nu, eta, g, gp, x, D, eps_C=0.1: (
                eps_C
                * (
                    chi[..., :, None] * _mv(D, nu)[..., None, :]
                    - (chi * g * eta / gp)[..., :, None] * x[..., None, :]
                )
            ),
        ),
        (
            "check the sign of the second term: chi (D nu)^T MINUS 2 (chi o g o g'^{-1} o eta) x^T",
            lambda chi, nu, eta, g, gp, x, D, eps_C=0.1: (
                eps_C
                * (
                    chi[..., :, None] * _mv(D, nu)[..., None, :]
                    + 2 * (chi * g * eta / gp)[..., :, None] * x[..., None, :]
                )
            ),
        ),
    ],
    "dC0": [
        (
            "divide by g': the term is chi o g o (g')^{-1} o eta",
            lambda chi, eta, g, gp, eps_C=0.1: -2 * eps_C * chi * g * eta * gp,
        ),
    ],
    "11": [
        (
            "divide the bracket by dt: delta = r + [(1 - dt/tau) V(t) - V(t - dt)] / dt",
            lambda r, V, V_prev, dt, tau: r + ((1 - dt / tau) * V - V_prev),
        ),
        (
            "multiply V(t) by (1 - dt/tau): delta = r + [(1 - dt/tau) V(t) - V(t - dt)] / dt",
            lambda r, V, V_prev, dt, tau: r + (V - V_prev) / dt,
        ),
        (
            "V(t) and V(t - dt) are swapped: the bracket is (1 - dt/tau) V(t) - V(t - dt)",
            lambda r, V, V_prev, dt, tau: r + ((1 - dt / tau) * V_prev - V) / dt,
        ),
    ],
    "12": [
        (
            "the rule is applied as an Euler step: multiply by dt",
            lambda delta, g, eta_C, dt: (
                eta_C
                * np.reshape(delta, np.shape(delta) + (1,) * (np.ndim(g) - np.ndim(delta)))
                * g
            ),
        ),
    ],
}

_SIGN_HINTS = {
    "3": "check the sign of Delta w^A: it is +eta^A delta n dA/dw (times dt)",
    "12": "check the sign: Delta w = +eta^C delta dV/dw (times dt)",
    "dD": "check the sign of the delta rule: Delta D = -eps_D xi u^T with xi = x_hat - x",
    "dC": "check the sign: Delta C = eps_C [chi (D nu)^T - 2 (chi o g o g'^{-1} o eta) x^T]",
    "dC0": "check the sign: Delta C0 = -2 eps_C (chi o g o g'^{-1} o eta)",
    "8": "check the order: the residual is M(u + eta) - M(u) - xi",
    "9": "check the sign: eta = D^+ xi",
    "11": "check the signs in r + [(1 - dt/tau) V(t) - V(t - dt)] / dt",
    "4": "check the signs in r - V / tau + dV/dt",
}

_RETURN_NAMES = {"dD": ("dD", "dD0")}

_BROADCAST_HINT = (
    "write the function for one sample and let it broadcast over leading batch axes: "
    "index from the end (axis=-1, [..., None], [..., :, None]), use @ on stacks of "
    "matrices with v[..., None], or np.einsum with '...'"
)


def _ref(label):
    load_all()
    if label not in EQUATIONS:
        raise ValueError(f"label must be one of {list(EQUATIONS)}, got {label!r}")
    return EQUATIONS[label].func


def _cases(label: str, seed: int, n_cases: int) -> list[_Case]:
    rng = np.random.default_rng([seed, sum(ord(c) * 31**i for i, c in enumerate(label))])
    out = []
    for tpl in _TEMPLATES.get(label, []):
        for _ in range(n_cases):
            out.append(tpl(rng))
    out.extend(_EDGES[label]() if label in _EDGES else [])
    return out


def _describe_inputs(ref, case: _Case) -> str:
    try:
        bound = inspect.signature(ref).bind(*case.args, **case.kwargs)
        items = bound.arguments.items()
    except TypeError:
        items = [(f"arg{i}", a) for i, a in enumerate(case.args)] + list(case.kwargs.items())
    parts = []
    for k, v in items:
        if isinstance(v, np.ndarray) and v.ndim > 0:
            parts.append(f"{k} shape {v.shape}")
        elif isinstance(v, (float, np.floating)):
            parts.append(f"{k}={float(v):.6g}")
        else:
            parts.append(f"{k}={v!r}")
    return ", ".join(parts)


def _fmt(v) -> str:
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    try:
        return f"{float(v):.10g}"
    except (TypeError, ValueError):
        return repr(v)


def _student_frame(tb) -> str:
    """' (line N: code)' of the innermost traceback frame in the student's code, or ''."""
    frames = traceback.extract_tb(tb)
    here = os.path.abspath(__file__)
    npdir = os.path.dirname(np.__file__)
    for fr in reversed(frames):
        fn = os.path.abspath(fr.filename) if not fr.filename.startswith("<") else fr.filename
        if fn == here or fn.startswith(npdir):
            continue
        line = (fr.line or "").strip()
        where = f"line {fr.lineno}" + (f" in {fr.name}()" if fr.name != "<module>" else "")
        return f" at {where}" + (f": {line}" if line else "")
    return ""


def _exception_hint(exc: BaseException, label: str, name: str, ref) -> str:
    text = str(exc)
    sig = f"{name}{inspect.signature(ref)}"
    if isinstance(exc, TypeError) and ("argument" in text or "positional" in text):
        return f"the signature must be {sig}"
    if isinstance(exc, (TypeError, AttributeError)) and any(
        w in text for w in ("not subscriptable", "has no attribute", "unsupported operand")
    ):
        return (
            "a one-sample input may be a plain Python float or a 0-d array: convert with "
            "np.asarray(...) before indexing it or asking for .shape / .ndim"
        )
    if isinstance(exc, NameError):
        return (
            "exercise functions may use numpy (np) only: define any helper inside the function "
            "or in the same cell"
        )
    if isinstance(exc, np.linalg.LinAlgError):
        return (
            "solve linear systems with np.linalg.solve(A, b[..., None])[..., 0] so that stacks of "
            "matrices work"
        )
    if isinstance(exc, (ValueError, IndexError)) and any(
        w in text for w in ("broadcast", "shape", "dimension", "mismatch", "index", "axis", "size")
    ):
        return _BROADCAST_HINT
    return f"the signature is {sig}; see the docstring for the shapes"


def _as_array(v):
    try:
        a = np.asarray(v)
    except Exception:  # noqa: BLE001 - anything unconvertible is reported below
        return None
    if a.dtype == object:
        try:
            a = a.astype(float)
        except (TypeError, ValueError):
            return None
    return a


def _close(got, exp, rtol, atol) -> bool:
    try:
        g = np.asarray(got, dtype=float)
        e = np.asarray(exp, dtype=float)
        return g.shape == e.shape and bool(np.allclose(g, e, rtol=rtol, atol=atol))
    except (TypeError, ValueError):
        return False


def _compare(label, ref, case, got, exp, rtol, atol) -> str | None:
    """None if ``got`` agrees with ``exp``; otherwise a message with a hint."""
    where = f"case '{case.desc}' ({_describe_inputs(ref, case)})"
    if isinstance(exp, tuple):
        names = _RETURN_NAMES.get(label, tuple(f"output {i}" for i in range(len(exp))))
        if not isinstance(got, (tuple, list)) or len(got) != len(exp):
            kind = (
                f"a {type(got).__name__} of length {len(got)}"
                if isinstance(got, (tuple, list))
                else type(got).__name__
            )
            return (
                f"{where}: expected a tuple ({', '.join(names)}) of {len(exp)} arrays, got {kind}\n"
                f"hint: return {', '.join(names)}"
            )
        for i, (g, e) in enumerate(zip(got, exp, strict=True)):
            msg = _compare_one(label, ref, case, g, e, rtol, atol, f"{where}, {names[i]}", i)
            if msg:
                return msg
        return None
    return _compare_one(label, ref, case, got, exp, rtol, atol, where, None)


def _compare_one(label, ref, case, got, exp, rtol, atol, where, part) -> str | None:
    if got is None:
        return f"{where}: the function returned None\nhint: did you forget `return`?"
    g = _as_array(got)
    e = np.asarray(exp, dtype=float)
    if g is None or not (np.issubdtype(g.dtype, np.number) or g.dtype == bool):
        return f"{where}: expected a numeric array, got {type(got).__name__}"
    if g.shape != e.shape:
        msg = f"{where}: shape {e.shape} expected, got {g.shape}"
        if (
            g.ndim >= 2 and g.shape[:-2] == e.shape[:-2] and g.shape[-2:] == e.shape[-2:][::-1]
        ) or (g.ndim >= 1 and e.ndim >= 1 and g.shape == e.shape[::-1]):
            msg += (
                ": transposed?\nhint: check the order of the factors in outer products and matrix "
                "products (x y^T is x[..., :, None] * y[..., None, :]); the docstring gives the "
                "shape"
            )
        elif g.size == 1 and e.size > 1:
            msg += f"\nhint: one value per sample is expected; {_BROADCAST_HINT}"
        else:
            msg += f"\nhint: {_BROADCAST_HINT}"
        return msg
    if np.issubdtype(g.dtype, np.floating) and g.dtype.itemsize < 8:
        return (
            f"{where}: the result has dtype {g.dtype}, float64 expected\n"
            "hint: compute in float64 (numpy's default); do not convert to a lower precision"
        )
    g = g.astype(float)
    try:
        np.testing.assert_allclose(g, e, rtol=rtol, atol=atol)
        return None
    except AssertionError:
        pass
    bad = ~np.isclose(g, e, rtol=rtol, atol=atol)
    idx = tuple(int(i) for i in np.argwhere(bad)[0]) if g.ndim else ()
    ge, ee = (g[idx], e[idx]) if g.ndim else (g[()], e[()])
    n_bad = int(bad.sum())
    msg = (
        f"{where}: first differing element at index {idx}: expected {_fmt(ee)}, got {_fmt(ge)}"
        f" ({n_bad} of {bad.size} elements differ; rtol={rtol:g}, atol={atol:g})"
    )
    return msg + "\nhint: " + _value_hint(label, ref, case, g, e, part)


def _value_hint(label, ref, case, g, e, part) -> str:
    # a known mistake reproduces the student's numbers exactly
    for hint, wrong in _MISTAKES.get(label, []):
        try:
            with np.errstate(all="ignore"):
                w = wrong(*copy.deepcopy(case.args), **copy.deepcopy(case.kwargs))
            if part is not None:
                w = w[part]
            if _close(g, w, 1e-7, 1e-10) and not _close(e, w, 1e-7, 1e-10):
                return hint
        except Exception:  # noqa: BLE001 - a mistake model that does not apply to these shapes
            continue
    if not np.all(np.isfinite(g)):
        return "the result contains nan or inf: a division by zero, or an overflow?"
    nz = np.abs(e) > 1e-12
    if np.any(nz) and _close(g, -e, 1e-7, 1e-10):
        return _SIGN_HINTS.get(label, "the sign is flipped: check the sign of each term")
    if (
        e.ndim >= 2
        and e.shape[-1] == e.shape[-2]
        and _close(g, np.swapaxes(e, -1, -2), 1e-7, 1e-10)
    ):
        return "the result is the transpose of the expected one: transposed?"
    if np.any(nz) and np.all(np.abs(g[~nz]) <= 1e-10):
        ratio = g[nz] / e[nz]
        k = ratio[0]
        if np.allclose(ratio, k, rtol=1e-7) and k != 0:
            names = list(inspect.signature(ref).parameters)
            params = {**dict(zip(names, case.args, strict=False)), **case.kwargs}
            which = [
                n
                for n, v in params.items()
                if isinstance(v, float)
                and v not in (0.0, 1.0)
                and (np.isclose(k, v) or np.isclose(k, 1 / v))
            ]
            extra = f" (= {which[0]} or 1/{which[0]}: a missing or extra factor?)" if which else ""
            if np.isclose(k, 2) or np.isclose(k, 0.5):
                extra = " (a factor 2?)"
            return f"your result is {k:.6g} times the expected one{extra}"
    eq = EQUATIONS.get(label)
    return f"compare each term with the formula {eq.latex if eq else ''}".rstrip()


def check(
    label: str,
    func: Callable,
    *,
    seed: int = 0,
    n_cases: int = N_CASES,
    rtol: float = RTOL,
    atol: float = ATOL,
) -> CheckResult:
    """Check a student's implementation of equation ``label`` against the registered reference.

    The function is called on seeded random inputs of every documented shape (one sample, a batch,
    several NGnets or motors; n = 4 sensors and m = 3 motors for the homeokinetic equations, so that
    a transposed matrix changes the shape), then on known values and edge cases, and each result is
    compared with ``EQUATIONS[label].func`` by ``numpy.testing.assert_allclose``.  It stops at the
    first disagreement.

    Parameters
    ----------
    label : str
        A registered equation label, e.g. ``"3"`` or ``"dC"``.
    func : callable
        The student's function, with the reference's signature.
    seed : int
        Seed of the random inputs (:func:`grade` uses :data:`GRADE_SEED`).
    n_cases : int, >= 1
        Random draws per input template.
    rtol, atol : float
        Tolerances of ``assert_allclose``.

    Returns
    -------
    CheckResult
        Truthy when passed.  A function that raises ``NotImplementedError`` scores 0 with the
        message "not implemented yet".

    Raises
    ------
    AssertionError
        Only when the environment variable ``HKRL_EDU_CHECK_RAISE`` is ``1`` and the check failed:
        nbgrader's autograder scores a test cell by whether it raises, so set it for
        ``nbgrader autograde`` (``docs/teaching.md``).
    """
    res = _check(label, func, seed=seed, n_cases=n_cases, rtol=rtol, atol=atol)
    if not res.passed and os.environ.get(RAISE_ENV, "").strip().lower() in ("1", "true", "yes"):
        raise AssertionError(str(res))
    return res


def _check(
    label: str,
    func: Callable,
    *,
    seed: int = 0,
    n_cases: int = N_CASES,
    rtol: float = RTOL,
    atol: float = ATOL,
) -> CheckResult:
    """:func:`check` without the optional raise: the grader's version."""
    ref = _ref(label)
    name = ref.__name__
    pts = _points(label)
    if int(n_cases) < 1:
        raise ValueError(f"n_cases must be an integer >= 1, got {n_cases!r}")

    def fail(msg, n):
        return CheckResult(label, name, False, 0.0, pts, msg, n)

    if func is None:
        return fail(f"{name} is not defined", 0)
    if not callable(func):
        return fail(f"{name} must be a function, got {type(func).__name__}", 0)
    cases = _cases(label, int(seed), int(n_cases))
    for i, case in enumerate(cases, 1):
        with np.errstate(all="ignore"):
            expected = ref(*copy.deepcopy(case.args), **copy.deepcopy(case.kwargs))
        try:
            with np.errstate(all="ignore"):
                got = func(*copy.deepcopy(case.args), **copy.deepcopy(case.kwargs))
        except NotImplementedError:
            return fail("not implemented yet", i)
        except Exception as exc:  # noqa: BLE001 - whatever a student raises is reported, never re-raised
            where = _student_frame(exc.__traceback__)
            return fail(
                f"case '{case.desc}' ({_describe_inputs(ref, case)}): raised "
                f"{type(exc).__name__}: {exc}{where}\n"
                f"hint: {_exception_hint(exc, label, name, ref)}",
                i,
            )
        msg = _compare(label, ref, case, got, expected, rtol, atol)
        if msg is not None:
            return fail(msg, i)
    return CheckResult(
        label,
        name,
        True,
        pts,
        pts,
        f"all {len(cases)} cases agree with the reference {EQUATIONS[label].name}",
        len(cases),
    )


def assert_check(label: str, func: Callable, **kwargs) -> CheckResult:
    """``check(label, func, **kwargs).raise_for_failure()``: AssertionError on failure (pytest)."""
    return _check(label, func, **kwargs).raise_for_failure()


# ================================================================================================
# make: student notebooks from the reference notebooks


def _marker(line: str, marker: str) -> bool:
    return line.strip().startswith(marker)


def student_source(source: str, *, markdown: bool = False, where: str = "cell") -> str:
    """The student version of one cell's source.

    Each solution region, the marker lines included, becomes ``raise NotImplementedError()`` at the
    indentation of its ``### BEGIN SOLUTION`` line (``YOUR ANSWER HERE`` in a markdown cell); each
    hidden-tests region, markers included, is removed.  Text without markers is returned unchanged.

    Raises
    ------
    ValueError
        On a region that is not closed, or an END marker without BEGIN, naming ``where``.
    """
    lines = source.splitlines(keepends=True)
    out: list[str] = []
    state = None  # None, "solution" or "hidden"
    for no, line in enumerate(lines, 1):
        if state is None:
            if _marker(line, SOLUTION_BEGIN):
                indent = line[: len(line) - len(line.lstrip())]
                out.append(
                    indent
                    + ("YOUR ANSWER HERE" if markdown else "raise NotImplementedError()")
                    + "\n"
                )
                state = "solution"
            elif _marker(line, HIDDEN_BEGIN):
                state = "hidden"
            elif _marker(line, SOLUTION_END) or _marker(line, HIDDEN_END):
                raise ValueError(
                    f"{where}: line {no}: {line.strip()!r} without a matching BEGIN marker"
                )
            else:
                out.append(line)
        elif state == "solution":
            if _marker(line, SOLUTION_END):
                state = None
            elif _marker(line, SOLUTION_BEGIN) or _marker(line, HIDDEN_BEGIN):
                raise ValueError(f"{where}: line {no}: {line.strip()!r} inside a solution region")
        else:  # hidden
            if _marker(line, HIDDEN_END):
                state = None
            elif _marker(line, HIDDEN_BEGIN) or _marker(line, SOLUTION_BEGIN):
                raise ValueError(
                    f"{where}: line {no}: {line.strip()!r} inside a hidden-tests region"
                )
    if state is not None:
        marker = SOLUTION_END if state == "solution" else HIDDEN_END
        raise ValueError(f"{where}: a {state} region is not closed by {marker!r}")
    text = "".join(out)
    if source and not source.endswith("\n") and text.endswith("\n"):
        text = text[:-1]
    return text


def _read_notebook(path: Path):
    """nbformat v4 notebook; cells without an id get a deterministic one (nbformat would pick a
    random one, which would make the output differ from run to run)."""
    import nbformat

    raw = json.loads(Path(path).read_text(encoding="utf-8"))
    had_id = [isinstance(c, dict) and "id" in c for c in raw.get("cells", [])]
    nb = nbformat.reads(json.dumps(raw), as_version=4)
    for i, cell in enumerate(nb.cells):
        if i >= len(had_id) or not had_id[i]:
            digest = hashlib.sha1(
                f"{Path(path).name}:{i}:{cell.get('source', '')}".encode()
            ).hexdigest()
            cell["id"] = digest[:12]
    if nb.get("nbformat_minor", 0) < 5:
        nb["nbformat_minor"] = 5
    return nb


def exercise_cells(nb) -> list[tuple[int, str, str]]:
    """``(cell index, label, source)`` of each code cell whose first non-blank line is
    ``# Exercise: Eq. (LABEL)``."""
    out = []
    for i, cell in enumerate(nb["cells"]):
        if cell.get("cell_type") != "code":
            continue
        src = cell.get("source", "")
        src = "".join(src) if isinstance(src, list) else src
        first = next((ln for ln in src.splitlines() if ln.strip()), "")
        m = _EXERCISE_RE.match(first)
        if m:
            out.append((i, m.group(1), src))
    return out


def _student_notebook(nb, where: str):
    counts = {"solutions": 0, "hidden": 0, "exercises": len(exercise_cells(nb))}
    for i, cell in enumerate(nb.cells):
        src = cell.get("source", "")
        src = "".join(src) if isinstance(src, list) else src
        counts["solutions"] += sum(1 for ln in src.splitlines() if _marker(ln, SOLUTION_BEGIN))
        counts["hidden"] += sum(1 for ln in src.splitlines() if _marker(ln, HIDDEN_BEGIN))
        cell["source"] = student_source(
            src, markdown=cell.get("cell_type") == "markdown", where=f"{where}, cell {i}"
        )
        if cell.get("cell_type") == "code":
            cell["outputs"] = []
            cell["execution_count"] = None
            cell.get("metadata", {}).pop("execution", None)
    return nb, counts


def _is_within(child: Path, parent: Path) -> bool:
    try:
        child.relative_to(parent)
        return True
    except ValueError:
        return False


def make_assignment(source_dir, out_dir, *, verbose: bool = True) -> list[Path]:
    """Write a student version of every ``.ipynb`` in ``source_dir`` to ``out_dir``.

    Solution regions become ``raise NotImplementedError()`` stubs (the ``def`` line and docstring
    stay, so the signature is the reference's), hidden-test regions are removed, outputs and
    execution counts are cleared.  The result is deterministic: running it twice gives
    byte-identical files, and running it on student notebooks changes nothing.

    Parameters
    ----------
    source_dir : path
        Folder of reference notebooks (a single ``.ipynb`` file is accepted too).
    out_dir : path
        Output folder, created if needed; it must not be ``source_dir`` or inside it.
    verbose : bool
        Print one line per notebook written.

    Returns
    -------
    list of Path
        The notebooks written.

    Raises
    ------
    ValueError
        If the source does not exist or holds no notebook, if ``out_dir`` is the source folder or
        inside it, or if a notebook's markers are unbalanced.
    """
    import nbformat

    src = Path(source_dir)
    if not src.exists():
        raise ValueError(
            f"source must be a folder of .ipynb notebooks, got {str(src)!r} (not found)"
        )
    files = [src] if src.is_file() else sorted(p for p in src.glob("*.ipynb") if p.is_file())
    src_dir = (src.parent if src.is_file() else src).resolve()
    if src.is_file() and src.suffix != ".ipynb":
        raise ValueError(f"source must be a folder of .ipynb notebooks, got {str(src)!r}")
    if not files:
        raise ValueError(
            f"source must be a folder of .ipynb notebooks, got {str(src)!r} (no notebooks)"
        )
    out = Path(out_dir)
    if _is_within(out.resolve(), src_dir):
        raise ValueError(
            f"--out must not be the source folder or inside it (it would overwrite the "
            f"solutions), got out={str(out)!r}, source={str(src)!r}"
        )
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for path in files:
        nb, counts = _student_notebook(_read_notebook(path), where=path.name)
        target = out / path.name
        text = nbformat.writes(nb)
        if not text.endswith("\n"):
            text += "\n"
        with open(target, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        written.append(target)
        if verbose:
            print(
                f"wrote {target}  ({counts['exercises']} exercises, {counts['solutions']} solution "
                f"regions stubbed, {counts['hidden']} hidden-test regions removed)"
            )
            _warn_convention(nb, path.name)
    return written


def _warn_convention(nb, name: str) -> None:
    """Print a warning for exercise cells that do not follow the convention."""
    load_all()
    for i, label, src in exercise_cells(nb):
        if label not in EQUATIONS:
            print(f"  warning: {name}, cell {i}: Eq. ({label}) is not a registered label")
            continue
        fname = EQUATIONS[label].func.__name__
        if not re.search(rf"^def {re.escape(fname)}\(", src, re.MULTILINE):
            print(
                f"  warning: {name}, cell {i}: the Eq. ({label}) exercise does not define {fname}()"
            )


def cli_make(args) -> int:
    """``hkrl-edu assignment make SOURCE --out OUT``."""
    written = make_assignment(args.source, args.out)
    print(f"{len(written)} student notebook(s) in {args.out}")
    return 0


# ================================================================================================
# grade: a submission, in a subprocess with a time limit


@dataclass
class GradeReport:
    """Per-equation results of grading one submission.

    Attributes
    ----------
    submission : str
        The graded file.
    results : list of CheckResult
        One per graded label (notebook order, or paper order for a module).
    error : str
        A submission-level problem (unreadable notebook), else ``""``.
    """

    submission: str
    results: list[CheckResult]
    error: str = ""
    seed: int = GRADE_SEED
    timeout: float = 120.0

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
        """A plain-text table: label, function, points, passed, message."""
        rows = [("label", "function", "points", "passed", "message")]
        for r in self.results:
            rows.append(
                (
                    r.label,
                    r.name,
                    f"{_fmt_points(r.points)}/{_fmt_points(r.max_points)}",
                    "yes" if r.passed else "no",
                    " | ".join(r.message.splitlines()),
                )
            )
        w = [max(len(row[k]) for row in rows) for k in range(4)]
        lines = [
            f"{self.submission}: {_fmt_points(self.total)}/{_fmt_points(self.max_total)} points"
        ]
        if self.error:
            lines.append(f"error: {self.error}")
        for row in rows:
            lines.append("  ".join(c.ljust(w[k]) for k, c in enumerate(row[:4])) + "  " + row[4])
        return "\n".join(lines)

    __str__ = table

    def _repr_html_(self) -> str:
        head = (
            f"<p><b>{html.escape(self.submission)}</b>: {_fmt_points(self.total)}/"
            f"{_fmt_points(self.max_total)} points</p>"
        )
        rows = "".join(
            f"<tr><td>{html.escape(r.label)}</td><td><code>{html.escape(r.name)}</code></td>"
            f"<td>{_fmt_points(r.points)}/{_fmt_points(r.max_points)}</td>"
            f"<td>{'&#10004;' if r.passed else '&#10008;'}</td>"
            f"<td><pre style='white-space: pre-wrap; margin: 0'>{html.escape(r.message)}</pre>"
            "</td></tr>"
            for r in self.results
        )
        return (
            head + "<table><tr><th>label</th><th>function</th><th>points</th><th>passed</th>"
            f"<th>message</th></tr>{rows}</table>"
        )

    def to_dict(self) -> dict:
        try:
            from importlib.metadata import version

            ver = version("hkrl-edu")
        except Exception:  # noqa: BLE001 - not installed as a distribution
            ver = None
        return {
            "submission": self.submission,
            "total": self.total,
            "max_total": self.max_total,
            "error": self.error,
            "seed": self.seed,
            "timeout": self.timeout,
            "hkrl_edu_version": ver,
            "results": [asdict(r) for r in self.results],
        }

    CSV_COLUMNS = ("submission", "label", "function", "points", "max_points", "passed", "message")

    def write(self, path) -> Path:
        """Write the report as CSV (columns :attr:`CSV_COLUMNS`) or JSON, by the file's suffix."""
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix not in (".csv", ".json"):
            raise ValueError(f"report must end in .csv or .json, got {str(path)!r}")
        path.parent.mkdir(parents=True, exist_ok=True)
        if suffix == ".json":
            path.write_text(json.dumps(self.to_dict(), indent=1) + "\n", encoding="utf-8")
        else:
            buf = io.StringIO()
            wr = csv.writer(buf, lineterminator="\n")
            wr.writerow(self.CSV_COLUMNS)
            for r in self.results:
                wr.writerow(
                    [
                        self.submission,
                        r.label,
                        r.name,
                        _fmt_points(r.points),
                        _fmt_points(r.max_points),
                        int(bool(r.passed)),
                        r.message,
                    ]
                )
            path.write_text(buf.getvalue(), encoding="utf-8")
        return path


def _hidden_tests_by_label(source) -> tuple[dict[str, dict], dict[str, str]]:
    """Hidden tests of a reference notebook (or folder of them).

    Returns ``({label: {"code": ..., "setup": notebook name}}, {notebook name: setup code})``.
    The hidden regions of the cells from one exercise cell to the next belong to the first one's
    label.  The setup is the notebook's import cells before its first exercise: the code cells whose
    top-level statements are only imports, definitions and assignments (so a hidden test may use
    ``rng`` or a module alias defined there); it runs once, in its own namespace, and the
    submission's names are laid over it.
    """
    src = Path(source)
    if not src.exists():
        raise ValueError(
            f"source must be a reference notebook or a folder of them, got {str(src)!r}"
        )
    files = [src] if src.is_file() else sorted(src.glob("*.ipynb"))
    tests: dict[str, dict] = {}
    setups: dict[str, str] = {}
    for path in files:
        nb = _read_notebook(path)
        label = None
        setup: list[str] = []
        for cell in nb.cells:
            text = cell.get("source", "")
            if cell.get("cell_type") != "code":
                continue
            first = next((ln for ln in text.splitlines() if ln.strip()), "")
            m = _EXERCISE_RE.match(first)
            if m:
                label = m.group(1)
            if label is None:
                if _is_setup_cell(text):
                    setup.append(_prepare_code(text))
                continue
            inside, buf = False, []
            for ln in text.splitlines():
                if _marker(ln, HIDDEN_BEGIN):
                    inside = True
                elif _marker(ln, HIDDEN_END):
                    inside = False
                elif inside:
                    buf.append(ln)
            if buf:
                entry = tests.setdefault(label, {"code": "", "setup": path.name})
                entry["code"] += _dedent_block(buf) + "\n"
        setups[path.name] = "\n".join(setup)
    return tests, setups


def _expected_labels(source, submission: Path) -> list[str] | None:
    """Exercise labels of the reference notebook matching ``submission`` (same file name)."""
    src = Path(source)
    ref = src if src.is_file() else src / submission.name
    if not ref.is_file():
        return None
    return list(dict.fromkeys(lab for _, lab, _ in exercise_cells(_read_notebook(ref))))


def _is_setup_cell(code: str) -> bool:
    import ast

    try:
        tree = ast.parse(_prepare_code(code))
    except SyntaxError:
        return False
    ok = (
        ast.Import,
        ast.ImportFrom,
        ast.FunctionDef,
        ast.ClassDef,
        ast.Assign,
        ast.AnnAssign,
        ast.Pass,
    )
    return bool(tree.body) and all(
        isinstance(st, ok) or (isinstance(st, ast.Expr) and isinstance(st.value, ast.Constant))
        for st in tree.body
    )


def parse_points(points) -> dict[str, float]:
    """Point weights from a dict, a ``"dC=3,dC0=2"`` string, or the path of a JSON file
    ``{"dC": 3, ...}``.

    Raises
    ------
    ValueError
        On an unknown label, a weight that is not a number >= 0, or an unreadable file.
    """
    load_all()
    if isinstance(points, dict):
        items = list(points.items())
    else:
        text = str(points).strip()
        if text.endswith(".json") or Path(text).is_file():
            try:
                data = json.loads(Path(text).read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise ValueError(
                    f"points must be a readable JSON file of label -> weight, got {text!r}: {exc}"
                ) from exc
            if not isinstance(data, dict):
                raise ValueError(f"points file {text!r} must hold a JSON object label -> weight")
            items = list(data.items())
        else:
            items = []
            for part in filter(None, (p.strip() for p in text.split(","))):
                if "=" not in part:
                    raise ValueError(f"points must look like 'dC=3,dC0=2', got {text!r}")
                k, v = part.split("=", 1)
                items.append((k.strip(), v.strip()))
    out = {}
    for k, v in items:
        if k not in EQUATIONS:
            raise ValueError(f"points: label must be one of {list(EQUATIONS)}, got {k!r}")
        try:
            w = float(v)
        except (TypeError, ValueError):
            w = float("nan")
        if not np.isfinite(w) or w < 0:
            raise ValueError(f"points: the weight of {k!r} must be a number >= 0, got {v!r}")
        out[str(k)] = w
    return out


def _dedent_block(lines: list[str]) -> str:
    import textwrap

    return textwrap.dedent("\n".join(lines))


def _prepare_code(code: str) -> str:
    """Comment out IPython magics and shell escapes (``%...``, ``!...``), keeping line numbers."""
    out = []
    for ln in code.splitlines():
        s = ln.lstrip()
        if s.startswith(("%", "!")):
            out.append(ln[: len(ln) - len(s)] + "pass  # " + s)
        else:
            out.append(ln)
    return "\n".join(out) + "\n"


def _spec_for(submission: Path, expected: list[str] | None = None) -> tuple[dict, str]:
    """(spec, error): the cells to execute and labels to check.

    ``expected``: the labels the assignment asks for (from the reference notebook); one whose
    marker line a student deleted is found by its ``def NAME(`` line, or reported "not defined".
    """
    load_all()
    if submission.suffix == ".py":
        try:
            code = submission.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            return {"cells": [], "labels": list(EQUATIONS)}, f"could not read the module: {exc}"
        return {
            "cells": [
                {
                    "id": "module",
                    "filename": str(submission.resolve()),
                    "code": code,
                    "labels": list(EQUATIONS),
                    "what": "the module",
                }
            ],
            "labels": list(EQUATIONS),
        }, ""
    try:
        nb = _read_notebook(submission)
    except Exception as exc:  # noqa: BLE001 - any unreadable notebook is reported, never a crash
        try:
            raw = submission.read_text(encoding="utf-8", errors="replace")
        except OSError:
            raw = ""
        labels = list(dict.fromkeys(re.findall(r"#\s*Exercise:\s*Eq\.\s*\(\s*([^)\s]+)\s*\)", raw)))
        return (
            {"cells": [], "labels": expected or labels or list(EQUATIONS)},
            f"could not read the notebook: {type(exc).__name__}: {exc}",
        )
    cells, labels = [], []
    for i, label, src in exercise_cells(nb):
        cells.append(
            {
                "id": f"cell{i}",
                "filename": f"<Eq. ({label}) exercise cell>",
                "code": _prepare_code(src),
                "labels": [label],
                "what": f"the Eq. ({label}) exercise cell",
            }
        )
        if label not in labels:
            labels.append(label)
    used = {i for i, _, _ in exercise_cells(nb)}
    for label in expected or []:
        if label in labels or label not in EQUATIONS:
            continue
        labels.append(label)
        name = EQUATIONS[label].func.__name__
        found = [
            i
            for i, c in enumerate(nb.cells)
            if c.get("cell_type") == "code"
            and i not in used
            and re.search(rf"^def {re.escape(name)}\(", c.get("source", ""), re.MULTILINE)
        ]
        if found:
            i = found[-1]
            cells.append(
                {
                    "id": f"cell{i}",
                    "filename": f"<Eq. ({label}) exercise cell>",
                    "code": _prepare_code(nb.cells[i].source),
                    "labels": [label],
                    "what": f"cell {i} (the Eq. ({label}) exercise, its first line changed)",
                }
            )
    if expected:
        rank = {lab: k for k, lab in enumerate(expected)}
        labels.sort(key=lambda lab: rank.get(lab, len(rank)))
    return {"cells": cells, "labels": labels}, ""


def _runner_main(spec_path: str, out_path: str) -> None:
    """Executed in the grading subprocess: run the cells, check each label, stream JSON lines."""
    spec = json.loads(Path(spec_path).read_text(encoding="utf-8"))
    out = open(out_path, "a", encoding="utf-8")  # noqa: SIM115 - closed at the end; os._exit follows

    def emit(**kw):
        out.write(json.dumps(kw) + "\n")
        out.flush()

    import numpy  # noqa: F401 - the exercises' only dependency

    load_all()
    POINTS.update(spec.get("points", {}))
    ns: dict = {"__name__": "__submission__", "__builtins__": __builtins__}
    exec("import numpy as np", ns)
    ns["check"] = check
    sys.path.insert(0, spec.get("sys_path", "."))
    for cell in spec["cells"]:
        emit(event="start", item=f"exec:{cell['id']}")
        code, fname = cell["code"], cell["filename"]
        linecache.cache[fname] = (len(code), None, code.splitlines(keepends=True), fname)
        try:
            compiled = compile(code, fname, "exec")
        except SyntaxError as exc:
            emit(
                event="exec",
                cell=cell["id"],
                kind="syntax",
                error=f"syntax error at line {exc.lineno} of {cell['what']}: {exc.msg}",
            )
            continue
        try:
            exec(compiled, ns)
        except BaseException as exc:  # noqa: BLE001 - SystemExit, anything a student raises
            where = _student_frame(exc.__traceback__)
            emit(
                event="exec",
                cell=cell["id"],
                kind="runtime",
                error=f"{cell['what']} raised {type(exc).__name__}: {exc}{where}",
            )
            continue
        emit(event="exec", cell=cell["id"], kind="ok", error="")
    hidden = spec.get("hidden", {})
    setup_ns: dict = {}
    for label in spec["labels"]:
        emit(event="start", item=f"check:{label}")
        name = EQUATIONS[label].func.__name__
        func = ns.get(name)
        ref = EQUATIONS[label].func
        if func is not None and (
            func is ref
            or getattr(func, "__wrapped__", None) is ref
            or str(getattr(func, "__module__", "")).startswith("hkrl_edu")
        ):
            res = CheckResult(
                label,
                name,
                False,
                0.0,
                _points(label),
                f"{name} is the package's reference implementation (imported), not "
                f"yours: define it in your code",
                0,
            )
        elif func is None:
            res = CheckResult(label, name, False, 0.0, _points(label), f"{name} is not defined", 0)
        else:
            try:
                res = _check(label, func, seed=spec["seed"], n_cases=spec["n_cases"])
            except BaseException as exc:  # noqa: BLE001 - e.g. SystemExit from the student's code
                res = CheckResult(
                    label,
                    name,
                    False,
                    0.0,
                    _points(label),
                    f"the check stopped: {type(exc).__name__}: {exc}",
                    0,
                )
            if res.passed and label in hidden:
                try:
                    hns = _setup_namespace(hidden[label]["setup"], spec.get("setups", {}), setup_ns)
                    hns.update({k: v for k, v in ns.items() if not k.startswith("__")})
                    exec(
                        compile(hidden[label]["code"], f"<hidden tests Eq. ({label})>", "exec"), hns
                    )
                except NotImplementedError:
                    res = CheckResult(
                        label, name, False, 0.0, res.max_points, "not implemented yet", res.n_cases
                    )
                except BaseException as exc:  # noqa: BLE001
                    res = CheckResult(
                        label,
                        name,
                        False,
                        0.0,
                        res.max_points,
                        f"a hidden test failed: {type(exc).__name__}: {exc}".rstrip(": "),
                        res.n_cases,
                    )
        emit(event="result", **asdict(res))
    emit(event="done")
    out.close()


def _setup_namespace(key: str, setups: dict, cache: dict) -> dict:
    """The namespace of a reference notebook's setup cells (executed once; errors re-raised)."""
    if key not in cache:
        ns: dict = {"__name__": "__hidden_setup__"}
        try:
            exec(compile(setups.get(key, ""), f"<setup cells of {key}>", "exec"), ns)
        except BaseException as exc:  # noqa: BLE001
            ns = {"__error__": exc}
        cache[key] = ns
    if "__error__" in cache[key]:
        exc = cache[key]["__error__"]
        raise RuntimeError(f"the setup cells of {key} raised {type(exc).__name__}: {exc}")
    return dict(cache[key])


def _tail(path: Path, n: int = 400) -> str:
    try:
        text = path.read_text(encoding="utf-8", errors="replace").strip()
    except OSError:
        return ""
    return text[-n:].replace("\n", " | ")


def _execute(spec: dict, timeout: float, workdir: Path) -> tuple[dict, dict, dict]:
    """Run the spec in subprocesses with a watchdog.

    Returns (results by label, error message by cell id, cells by label).

    Every item (a cell's top-level code, one equation's check) may take at most ``timeout``
    seconds; an item over time, or one during which the process dies, is marked and the remaining
    items run in a fresh process without it.
    """
    results: dict[str, dict] = {}
    cell_err: dict[str, tuple[str, str]] = {}  # cell id -> (kind, message)
    skip_cells: set[str] = set()
    label_cells = {lab: [c for c in spec["cells"] if lab in c["labels"]] for lab in spec["labels"]}
    env = dict(os.environ)
    pkg_parent = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = pkg_parent + (
        os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else ""
    )
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(var, "1")
    env.setdefault("MPLBACKEND", "Agg")
    attempt = 0
    while True:
        todo = [lab for lab in spec["labels"] if lab not in results]
        if not todo:
            break
        attempt += 1
        run = dict(spec, cells=[c for c in spec["cells"] if c["id"] not in skip_cells], labels=todo)
        spec_path = workdir / f"spec{attempt}.json"
        out_path = workdir / f"out{attempt}.jsonl"
        err_path = workdir / f"err{attempt}.txt"
        spec_path.write_text(json.dumps(run), encoding="utf-8")
        out_path.write_text("", encoding="utf-8")
        cmd = [
            sys.executable,
            "-c",
            # os._exit: no wait for threads or atexit handlers a submission may have left
            (
                "import os, sys; from hkrl_edu.grading import _runner_main; "
                "_runner_main(sys.argv[1], sys.argv[2]); os._exit(0)"
            ),
            str(spec_path),
            str(out_path),
        ]
        with open(err_path, "w", encoding="utf-8") as err:
            proc = subprocess.Popen(
                cmd,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=err,
                cwd=str(workdir),
                env=env,
                start_new_session=True,
            )
        current, started, pos, buf, done = "startup", time.monotonic(), 0, "", False
        timed_out = False
        while True:
            finished = proc.poll() is not None
            with open(out_path, encoding="utf-8") as fh:
                fh.seek(pos)
                chunk = fh.read()
                pos = fh.tell()
            buf += chunk
            *lines, buf = buf.split("\n")
            for line in lines:
                try:
                    ev = json.loads(line)
                except ValueError:  # not ours
                    continue
                if ev["event"] == "start":
                    current, started = ev["item"], time.monotonic()
                elif ev["event"] == "exec":
                    if ev["kind"] != "ok":
                        cell_err[ev["cell"]] = (ev["kind"], ev["error"])
                    current = "between"
                elif ev["event"] == "result":
                    ev.pop("event")
                    results[ev["label"]] = ev
                    current = "between"
                elif ev["event"] == "done":
                    done = True
            if finished or done:
                if not finished:
                    _kill(proc)
                break
            # the grader's own start-up (imports) gets a generous allowance of its own
            limit = timeout if current != "startup" else max(timeout, 60.0)
            if time.monotonic() - started > limit:
                _kill(proc)
                timed_out = True
                break
            try:
                proc.wait(timeout=0.05)
            except subprocess.TimeoutExpired:
                pass
        if done:
            continue
        # the process stopped early: blame the item in progress
        reason = (
            f"timed out after {timeout:g} s (an infinite loop?)"
            if timed_out
            else f"the grading process crashed (exit code {proc.returncode}) while running it"
            + (f": {_tail(err_path)}" if _tail(err_path) else "")
        )
        if current.startswith("exec:"):
            cid = current[5:]
            skip_cells.add(cid)
            cell = next(c for c in spec["cells"] if c["id"] == cid)
            for lab in cell["labels"]:
                if lab not in results:
                    results[lab] = _result_dict(
                        lab, f"{cell['what']}: {reason}", spec.get("points")
                    )
        elif current.startswith("check:"):
            lab = current[6:]
            results[lab] = _result_dict(lab, reason, spec.get("points"))
        else:  # start-up or between items: nothing to blame, do not loop forever
            for lab in todo:
                if lab not in results:
                    results[lab] = _result_dict(
                        lab,
                        f"the grader could not run the submission: {reason}",
                        spec.get("points"),
                    )
    return results, {cid: msg for cid, (kind, msg) in cell_err.items()}, label_cells


def _result_dict(label, message, weights=None) -> dict:
    name = EQUATIONS[label].func.__name__ if label in EQUATIONS else "?"
    pts = float((weights or POINTS).get(label, 1.0)) if label in EQUATIONS else 0.0
    return asdict(CheckResult(label, name, False, 0.0, pts, message, 0))


def _kill(proc) -> None:
    try:
        os.killpg(proc.pid, 9)
    except (ProcessLookupError, PermissionError, OSError):
        try:
            proc.kill()
        except OSError:
            pass
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        pass


def grade(
    submission,
    timeout: float = 120.0,
    *,
    seed: int = GRADE_SEED,
    n_cases: int = 5,
    source=None,
    points=None,
) -> GradeReport:
    """Grade a submitted notebook or module, equation by equation, in a subprocess.

    A notebook: the code cells whose first line is ``# Exercise: Eq. (LABEL)`` are executed (after
    ``import numpy as np``, in order, sharing one namespace), then ``check(LABEL, NAME)`` runs for
    each.  A ``.py`` module: it is executed, and every registered equation is graded by the
    function of the same name; missing ones score 0 as "not defined".

    Nothing the submission does stops the grader: a syntax error or exception zeroes the cell's
    equation(s) with the message; an item (a cell's top-level code, or one equation's check) running
    longer than ``timeout`` seconds, or a crash of the interpreter, zeroes that item's equation(s),
    and grading goes on in a fresh process.

    Parameters
    ----------
    submission : path
        A ``.ipynb`` notebook or a ``.py`` module.
    timeout : float, > 0
        Seconds allowed per item.
    seed, n_cases :
        The random cases (:func:`check`); by default not those a student sees with ``check``.
    source : path, optional
        The reference notebook, or the folder of them (matched by file name).  Its hidden tests
        (between ``### BEGIN HIDDEN TESTS`` and ``### END HIDDEN TESTS``, in the cells from an
        equation's exercise cell to the next) run after that equation's check passes, with the
        submission's names laid over the namespace of the reference's import cells; and its
        exercise labels are the ones expected, so an exercise whose marker line the student deleted
        is still found (by its ``def`` line) or reported "not defined".
    points : dict, str or path, optional
        Weights laid over :data:`POINTS` for this run (see :func:`parse_points`); by default the
        environment variable ``HKRL_EDU_POINTS`` if set.

    Returns
    -------
    GradeReport

    Raises
    ------
    ValueError
        If ``submission`` does not exist or is neither ``.ipynb`` nor ``.py``, or ``timeout <= 0``.
    """
    if points is None and os.environ.get(POINTS_ENV):
        points = os.environ[POINTS_ENV]
    sub = Path(submission)
    if not sub.is_file():
        raise ValueError(f"submission must be an existing .ipynb or .py file, got {str(sub)!r}")
    if sub.suffix not in (".ipynb", ".py"):
        raise ValueError(f"submission must be a .ipynb notebook or a .py module, got {str(sub)!r}")
    timeout = float(timeout)
    if not np.isfinite(timeout) or timeout <= 0:
        raise ValueError(f"timeout must be a number of seconds > 0, got {timeout!r}")
    load_all()
    expected = None
    if source is not None:
        try:
            expected = _expected_labels(source, sub) if sub.suffix == ".ipynb" else None
            hidden, setups = _hidden_tests_by_label(source)
        except (OSError, ValueError) as exc:  # json errors are ValueErrors
            raise ValueError(
                f"source must be a readable reference notebook or folder of them, got "
                f"{str(source)!r}: {exc}"
            ) from exc
    spec, error = _spec_for(sub, expected)
    unknown = [lab for lab in spec["labels"] if lab not in EQUATIONS]
    spec["labels"] = [lab for lab in spec["labels"] if lab in EQUATIONS]
    weights = dict(POINTS)
    weights.update(parse_points(points) if points is not None else {})
    spec.update(
        seed=int(seed),
        n_cases=int(n_cases),
        sys_path=str(sub.resolve().parent),
        points=weights,
        hidden=hidden if source is not None else {},
        setups=setups if source is not None else {},
    )
    results: dict[str, dict] = {}
    cell_err: dict[str, str] = {}
    label_cells: dict = {}
    if error:
        results = {lab: _result_dict(lab, error, weights) for lab in spec["labels"]}
    elif spec["labels"]:
        with tempfile.TemporaryDirectory(prefix="hkrl-grade-") as tmp:
            results, cell_err, label_cells = _execute(spec, timeout, Path(tmp))
    rows = []
    for lab in spec["labels"]:
        res = CheckResult(**results[lab])
        # a cell that did not compile (or raised before defining the function) explains
        # "not defined"
        errs = [cell_err[c["id"]] for c in label_cells.get(lab, []) if c["id"] in cell_err]
        if (
            errs
            and not res.passed
            and (res.message.endswith("is not defined") or errs[-1].startswith("syntax error"))
        ):
            res = CheckResult(lab, res.name, False, 0.0, res.max_points, errs[-1], 0)
        elif errs and not res.passed:
            res.message += f"\n(note: {errs[-1]})"
        rows.append(res)
    for lab in unknown:
        rows.append(
            CheckResult(
                lab,
                "?",
                False,
                0.0,
                0.0,
                f"Eq. ({lab}) is not a registered equation label; known: {', '.join(EQUATIONS)}",
                0,
            )
        )
    if not rows and not error:
        error = (
            "no exercise cells found (a code cell whose first line is '# Exercise: Eq. (LABEL)')"
        )
    return GradeReport(str(submission), rows, error, int(seed), timeout)


def cli_grade(args) -> int:
    """``hkrl-edu assignment grade SUBMISSION [--report FILE.csv|.json] [--timeout S]``.

    Prints the table and writes the report; exit code 0 whenever grading finished, whatever the
    score.  Optional attributes, used when the parser defines them: ``args.source`` (a reference
    notebook or folder: its hidden tests and expected exercises) and ``args.points`` (weights, as
    :func:`parse_points` reads them).  Without them, the environment variables ``HKRL_EDU_SOURCE``
    and ``HKRL_EDU_POINTS`` serve.
    """
    report_path = getattr(args, "report", None)
    if report_path is not None and Path(report_path).suffix.lower() not in (".csv", ".json"):
        raise ValueError(f"--report must end in .csv or .json, got {str(report_path)!r}")
    source = getattr(args, "source", None) or os.environ.get(SOURCE_ENV) or None
    rep = grade(
        args.submission,
        timeout=getattr(args, "timeout", 120.0),
        source=source,
        points=getattr(args, "points", None),
    )
    if report_path is not None:  # before printing: a closed pipe (| head) must not lose it
        rep.write(report_path)
    try:
        print(rep.table())
        if report_path is not None:
            print(f"wrote {report_path}")
        sys.stdout.flush()
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return 0
