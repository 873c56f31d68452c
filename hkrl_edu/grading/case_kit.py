"""What the case modules share: the families, :class:`Case`, the registry their decorators fill,
and the random draws they use.

:mod:`hkrl_edu.grading.cases_rl` and :mod:`hkrl_edu.grading.cases_hk` each fill a
:class:`Registry` of their own; :mod:`hkrl_edu.grading.cases` puts the two together and draws the
cases from them.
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

@dataclass
class Case:
    """One set of inputs: a short description, positional and keyword arguments, its family, and
    the function it calls (``fn``; ``None`` is the equation's registered function)."""

    desc: str
    args: tuple
    kwargs: dict = field(default_factory=dict)
    family: str = ONE
    fn: str | None = None


class Registry:
    """The case templates and edge cases of some equations, filled by the decorators
    :meth:`template` and :meth:`edges` in the module that writes them."""

    def __init__(self):
        #: ``label -> [(family, template)]``; a template draws one :class:`Case` from a generator.
        self.templates: dict[str, list[tuple[str, Callable[[np.random.Generator], Case]]]] = {}
        #: ``label -> [edge-case function]``; each gives a list of cases from a generator.
        self.edges: dict[str, list[Callable]] = {}

    def template(self, *labels, family: str):
        def reg(fn):
            for lab in labels:
                self.templates.setdefault(lab, []).append((family, fn))
            return fn

        return reg

    def edge_cases(self, label):
        def reg(fn):
            self.edges.setdefault(label, []).append(fn)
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
