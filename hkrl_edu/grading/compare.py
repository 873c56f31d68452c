"""Compare a student's output with the reference's, in the grader's process, and say what differs.

The comparison uses numpy's ufuncs captured when this module is imported, never ``np.allclose`` or
``np.testing``: in a notebook the student's cells run in the same kernel as ``check`` and may have
replaced those.  An element agrees when ``|got - expected| <= atol + rtol |expected|`` (nan agrees
with nan, inf with the same inf), and shapes must match exactly.
"""

from __future__ import annotations

import inspect

import numpy as np

from hkrl_edu.grading import mistakes
from hkrl_edu.grading._sandbox import Opaque

# captured at import: a student's `np.allclose = ...` cannot reach these
_asarray, _abs, _isnan, _isfinite = np.asarray, np.absolute, np.isnan, np.isfinite
_argwhere, _errstate, _issubdtype = np.argwhere, np.errstate, np.issubdtype
_floating, _number = np.floating, np.number

#: Names of the outputs of the equations that return a tuple.
RETURN_NAMES = {"dD": ("dD", "dD0")}


def typename(v) -> str:
    return v.typename if isinstance(v, Opaque) else type(v).__name__


def describe_inputs(ref, case) -> str:
    """``"x shape (4,), C shape (3, 4), eps_C=0.1"``: the case's inputs, briefly."""
    try:
        items = inspect.signature(ref).bind(*case.args, **case.kwargs).arguments.items()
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
    try:
        return f"{float(v):.10g}"
    except (TypeError, ValueError):
        return repr(v)


def agree(g: np.ndarray, e: np.ndarray, rtol: float, atol: float) -> np.ndarray:
    """Element-wise agreement (same shapes), with the captured ufuncs."""
    with _errstate(all="ignore"):
        close = _abs(g - e) <= atol + rtol * _abs(e)
        return close | (_isnan(g) & _isnan(e)) | (g == e)


def compare(label, key, ref, case, got, exp, rtol, atol) -> str | None:
    """None if ``got`` agrees with ``exp``; otherwise what differs, and a hint."""
    where = f"case '{case.desc}' ({describe_inputs(ref, case)})"
    if isinstance(exp, tuple):
        names = RETURN_NAMES.get(label, tuple(f"output {i}" for i in range(len(exp))))
        if not isinstance(got, (tuple, list)) or len(got) != len(exp):
            kind = (f"a {type(got).__name__} of length {len(got)}"
                    if isinstance(got, (tuple, list)) else typename(got))
            return (f"{where}: expected a tuple ({', '.join(names)}) of {len(exp)} arrays, got "
                    f"{kind}\nhint: return {', '.join(names)}")
        for i, (g, e) in enumerate(zip(got, exp, strict=True)):
            msg = _compare_one(label, key, ref, case, g, e, rtol, atol, f"{where}, {names[i]}", i)
            if msg:
                return msg
        return None
    return _compare_one(label, key, ref, case, got, exp, rtol, atol, where, None)


def _as_array(v):
    if isinstance(v, Opaque):
        return None
    try:
        a = _asarray(v)
    except Exception:  # noqa: BLE001 - anything unconvertible is reported by the caller
        return None
    if a.dtype == object:
        try:
            a = a.astype(float)
        except (TypeError, ValueError):
            return None
    return a


def _shape_message(where, g, e) -> str:
    msg = f"{where}: shape {e.shape} expected, got {g.shape}"
    if (g.ndim >= 2 and g.shape[:-2] == e.shape[:-2] and g.shape[-2:] == e.shape[-2:][::-1]) or (
        g.ndim >= 1 and e.ndim >= 1 and g.shape == e.shape[::-1]
    ):
        return msg + (": transposed?\nhint: check the order of the factors in outer products and "
                      "matrix products (x y^T is x[..., :, None] * y[..., None, :]); the docstring "
                      "gives the shape")
    if g.size == 1 and e.size > 1:
        return msg + f"\nhint: one value per sample is expected; {mistakes.BROADCAST_HINT}"
    return msg + f"\nhint: {mistakes.BROADCAST_HINT}"


def _compare_one(label, key, ref, case, got, exp, rtol, atol, where, part) -> str | None:
    if got is None:
        return f"{where}: the function returned None\nhint: did you forget `return`?"
    g = _as_array(got)
    e = _asarray(exp, dtype=float)
    if g is None or not (_issubdtype(g.dtype, _number) or g.dtype == bool):
        return f"{where}: expected a numeric array, got {typename(got)}"
    if g.shape != e.shape:
        known = mistakes.known_mistake(key, case, g, e, part)
        return _shape_message(where, g, e) if known is None else (
            f"{where}: shape {e.shape} expected, got {g.shape}\nhint: {known}")
    if _issubdtype(g.dtype, _floating) and g.dtype.itemsize < 8:
        return (f"{where}: the result has dtype {g.dtype}, float64 expected\n"
                "hint: compute in float64 (numpy's default); do not convert to a lower precision")
    if _issubdtype(g.dtype, np.complexfloating):
        return f"{where}: the result is complex ({g.dtype}), real float64 expected"
    g = g.astype(float)
    ok = agree(g, e, rtol, atol)
    if bool(ok.all()):
        return None
    bad = ~ok
    idx = tuple(int(i) for i in _argwhere(bad)[0]) if g.ndim else ()
    ge, ee = (g[idx], e[idx]) if g.ndim else (g[()], e[()])
    msg = (f"{where}: first differing element at index {idx}: expected {_fmt(ee)}, got {_fmt(ge)}"
           f" ({int(bad.sum())} of {bad.size} elements differ; rtol={rtol:g}, atol={atol:g})")
    hint = mistakes.value_hint(label, key, ref, case, g, e, part)
    return msg + "\nhint: " + (hint or f"compare each term with the formula of Eq. ({label})")


def outcome_message(label, key, fn, ref, case, outcome, expected, rtol, atol):
    """``(kind, message)`` of one case: kind ``ok`` (message None), ``wrong``, ``raised``,
    ``stub`` (NotImplementedError), ``missing``, ``timeout`` or ``crashed``.  ``key`` selects the
    known mistakes (``label``, or ``"label:function"`` for an extra exercise function), ``fn`` is
    the function's name in the submission."""
    where = f"case '{case.desc}' ({describe_inputs(ref, case)})"
    st = outcome.status
    if st == "missing":
        kind = outcome.exc_type
        text = f"{fn} is not defined" if kind == "missing" else (
            f"{fn} must be a function, got {kind}")
        return "missing", text
    if st == "raised" and outcome.is_a("NotImplementedError"):
        return "stub", "not implemented yet"
    if st == "raised":
        return "raised", (f"{where}: raised {outcome.exc_type}: {outcome.message}{outcome.where}\n"
                          f"hint: {mistakes.exception_hint(outcome, fn, ref)}")
    if st in ("timeout", "crashed"):
        return st, f"{outcome.message}, in {where}"
    msg = compare(label, key, ref, case, outcome.value, expected, rtol, atol)
    return ("ok", None) if msg is None else ("wrong", msg)
