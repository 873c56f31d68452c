"""The inputs a student's function is checked on: seeded random cases in three families, per equation.

Every case belongs to one family, and the points of an equation's check are split equally over its
families:

``one sample``
    the inputs of a single sample (vectors, one matrix), including the pendulum's n = 2, m = 1;
``batch``
    leading batch axes, several NGnets or motors per learner, parameters shared across a batch
    (the package is batch-first: a function written for one sample must broadcast);
``edge cases``
    known values and limits (s(0) = 0, clipping beyond V0 and V1, delta = 0 gives no update, ...).

The homeokinetic equations use n = 4 sensors and m = 3 motors, so that a transposed (m, n) matrix
has the wrong shape, as well as n = m, where the values reveal a transpose.

:data:`TOLERANCES` is the documented agreement each equation needs.  The templates themselves are in
:mod:`hkrl_edu.grading.cases_rl` (Section 2 and 4 of the paper) and
:mod:`hkrl_edu.grading.cases_hk` (Section 3).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

ONE = "one sample"
BATCH = "batch"
EDGE = "edge cases"
HIDDEN = "hidden tests"
#: The families of a check, in the order they run and are reported.
FAMILIES = (ONE, BATCH, EDGE)

#: Random draws per template in a student's :func:`~hkrl_edu.grading.check`, and when grading.
N_CASES = 3
N_CASES_GRADE = 5

RTOL, ATOL = 1e-7, 1e-10
#: ``label -> (rtol, atol)``: an element agrees when ``|got - expected| <= atol + rtol |expected|``.
#: Every equation needs 1e-7 / 1e-10 (any correct float64 formula is far closer) except Eq. (9):
#: there the paper's literal pseudo-inverse ``pinv(D) @ xi`` differs from the regularised inverse
#: with the default ``lambda_D = 1e-6`` by up to ``lambda_D / sigma_min(D)^2`` (about 3e-6 on the
#: well-conditioned cases), so 1e-5 accepts it where ``lambda_D`` is negligible, and the cases with
#: ``lambda_D = 0.5`` make the difference the point of the hint.
TOLERANCES: dict[str, tuple[float, float]] = {"9": (1e-5, 1e-5)}


def tolerance(label: str) -> tuple[float, float]:
    """``(rtol, atol)`` of ``label`` (:data:`TOLERANCES`)."""
    return TOLERANCES.get(label, (RTOL, ATOL))


@dataclass
class Case:
    """One set of inputs: a short description, positional and keyword arguments, its family, and
    the function it calls (``fn``; ``None`` is the equation's registered function)."""

    desc: str
    args: tuple
    kwargs: dict = field(default_factory=dict)
    family: str = ONE
    fn: str | None = None


_TEMPLATES: dict[str, list[tuple[str, Callable[[np.random.Generator], Case]]]] = {}
_EDGES: dict[str, list[Callable[[], list[Case]]]] = {}


def _template(*labels, family: str):
    def reg(fn):
        for lab in labels:
            _TEMPLATES.setdefault(lab, []).append((family, fn))
        return fn

    return reg


def _edges(label):
    def reg(fn):
        _EDGES.setdefault(label, []).append(fn)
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


def _label_seed(label: str) -> int:
    return sum(ord(c) * 31**i for i, c in enumerate(label))


def cases(label: str, seed: int = 0, n_cases: int = N_CASES) -> list[Case]:
    """The cases of ``label``: ``n_cases`` draws of each random template, then the edge cases, in
    the order of :data:`FAMILIES`.  The same ``(label, seed, n_cases)`` gives the same inputs.

    The edge cases keep their property (``s(0) = 0``, clipping beyond V0 and V1, ...) but draw
    their other values from the seed too, so that a graded edge case is no more predictable than
    a random one."""
    if int(n_cases) < 1:
        raise ValueError(f"n_cases must be an integer >= 1, got {n_cases!r}")
    if int(seed) < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    rng = np.random.default_rng([int(seed), _label_seed(label)])
    drawn: list[Case] = []
    for family, tpl in _TEMPLATES.get(label, []):
        for _ in range(int(n_cases)):
            case = tpl(rng)
            case.family = family
            drawn.append(case)
    edge_rng = np.random.default_rng([int(seed), _label_seed(label), 1])
    for edges in _EDGES.get(label, []):
        for case in edges(edge_rng):
            case.family = EDGE
            drawn.append(case)
    rank = {f: i for i, f in enumerate(FAMILIES)}
    return sorted(drawn, key=lambda c: rank.get(c.family, len(rank)))


def families(label: str, seed: int = 0, n_cases: int = N_CASES) -> dict[str, list[Case]]:
    """:func:`cases` grouped by family (in the order of :data:`FAMILIES`; empty ones left out)."""
    out: dict[str, list[Case]] = {}
    for case in cases(label, seed, n_cases):
        out.setdefault(case.family, []).append(case)
    return out


#: The seed ``hidden_rng`` draws from while the grader runs a submission's hidden tests (set by
#: :func:`hkrl_edu.grading.grade.grade`, in the grader's process only).
_HIDDEN_SEED: list = []


def hidden_rng(label: str) -> np.random.Generator:
    """The random generator of a hidden-tests cell of equation ``label``.

    While ``hkrl-edu assignment grade`` runs the hidden tests it is drawn from the course secret
    (or the grading seed), in the grader's process; anywhere else (a reference notebook run as
    practice, nbgrader's own autograde) from the public
    :data:`~hkrl_edu.grading.policy.PRACTICE_SEED`, so that those tests are visible practice.
    """
    from hkrl_edu.grading import policy

    seed = _HIDDEN_SEED[-1] if _HIDDEN_SEED else policy.PRACTICE_SEED
    return np.random.default_rng([int(seed), _label_seed(str(label)), 2])


def extra_functions(label: str) -> dict[str, Callable]:
    """Exercise functions of ``label`` besides the registered one: ``name -> reference``.

    Eq. (2)'s exercise has two: the normalised Gaussian basis ``ngnet_basis(x, mu, rho)`` and the
    weighted sum ``ngnet(w, b)`` (the registered function).
    """
    from hkrl_edu.grading.cases_rl import EXTRA_FUNCTIONS

    return dict(EXTRA_FUNCTIONS.get(label, {}))


from hkrl_edu.grading import cases_hk, cases_rl  # noqa: E402,F401 - they register the templates
