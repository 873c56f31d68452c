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
:mod:`hkrl_edu.grading.cases_hk` (Section 3), each in a registry of its own
(:class:`~hkrl_edu.grading.case_kit.Registry`); this module puts the two together.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hkrl_edu.grading import cases_hk, cases_rl
from hkrl_edu.grading.case_kit import BATCH, EDGE, FAMILIES, HIDDEN, ONE, Case

__all__ = ["BATCH", "EDGE", "FAMILIES", "HIDDEN", "N_CASES", "N_CASES_GRADE", "ONE", "TOLERANCES",
           "Case", "cases", "extra_functions", "families", "hidden_rng", "tolerance"]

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


#: ``label -> [(family, template)]`` and ``label -> [edge-case function]`` of every equation: the
#: registries of :mod:`~hkrl_edu.grading.cases_rl` and :mod:`~hkrl_edu.grading.cases_hk`.
TEMPLATES: dict[str, list[tuple[str, Callable]]] = {
    **cases_rl.REGISTRY.templates, **cases_hk.REGISTRY.templates}
EDGES: dict[str, list[Callable]] = {**cases_rl.REGISTRY.edges, **cases_hk.REGISTRY.edges}
assert not set(cases_rl.REGISTRY.templates) & set(cases_hk.REGISTRY.templates)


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
    for family, tpl in TEMPLATES.get(label, []):
        for _ in range(int(n_cases)):
            case = tpl(rng)
            case.family = family
            drawn.append(case)
    edge_rng = np.random.default_rng([int(seed), _label_seed(label), 1])
    for edges in EDGES.get(label, []):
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
    return dict(cases_rl.EXTRA_FUNCTIONS.get(label, {}))
