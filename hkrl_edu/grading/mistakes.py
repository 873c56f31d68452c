"""Known mistakes and the hints that name them.

A hint comes, in this order, from a known mistake that reproduces the student's numbers exactly
(:data:`MISTAKES`: a wrong implementation with the reference's signature and the hint it earns),
from the pattern of the difference (a flipped sign, :data:`SIGN_HINTS`; a transpose; a constant
factor such as 2 or dt; nan or inf), or, for an exception, from its type and message.  Adding a
mistake is one entry in :data:`MISTAKES`; its test is that the entry's function fails the check
with its own hint (``tests/test_grading_hints.py``).

All of this runs in the grader's process, on the inputs of the failing case.
"""

from __future__ import annotations

import copy
import inspect
from collections.abc import Callable

import numpy as np


def _s(x):
    return (2.0 / np.pi) * np.arctan(0.5 * np.pi * np.asarray(x, dtype=float))


def _mv(A, v):
    return (A @ v[..., None])[..., 0]


def _T(A):
    return np.swapaxes(A, -1, -2)


def _softmax(z):
    a = np.exp(z - z.max(axis=-1, keepdims=True))
    return a / a.sum(axis=-1, keepdims=True)


def _solve(A, b):
    return np.linalg.solve(A, b[..., None])[..., 0]


PROBE_MATMUL = ("C x is C @ x (C has shape (m, n)); x @ C is C^T x: for a batch, "
                "(C @ x[..., None])[..., 0]")

MISTAKES: dict[str, list[tuple[str, Callable]]] = {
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
        (
            "check the sign of the probe term: u = u_max s(A + sigma n), with a plus",
            lambda A, n, sigma, u_max=1.0: u_max * _s(np.asarray(A) - np.asarray(sigma) * n),
        ),
        (
            "check the sign of A: u = u_max s(A + sigma n)",
            lambda A, n, sigma, u_max=1.0: u_max * _s(-np.asarray(A) + np.asarray(sigma) * n),
        ),
    ],
    "2": [
        (
            "A is the weighted sum over the last axis (one A per sample): sum(w * b, axis=-1)",
            lambda w, b: np.sum(w * b),
        ),
    ],
    "2:ngnet_basis": [
        (
            "normalise: divide by the sum over the centres, N(x) = 1 / sum_j exp(...)",
            lambda x, mu, rho: np.exp(-0.5 * np.sum(((x[..., None, :] - mu) / rho[..., None, :]) ** 2, -1)),
        ),
        (
            "the exponent is -||x - mu_i||^2 / (2 rho^2): check the factor 1/2",
            lambda x, mu, rho: _softmax(-np.sum(((x[..., None, :] - mu) / rho[..., None, :]) ** 2, -1)),
        ),
        (
            "the exponent divides by rho^2 (the width squared), not by rho",
            lambda x, mu, rho: _softmax(-0.5 * np.sum((x[..., None, :] - mu) ** 2 / rho[..., None, :], -1)),
        ),
    ],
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
            "sigma must not go below 0 above V1: clip with max{0, ...} as well as min{1, ...}",
            lambda V, sigma0, V0, V1: sigma0 * np.minimum(1.0, (V1 - np.asarray(V)) / (V1 - V0)),
        ),
        (
            "sigma must not exceed sigma0 below V0: clip with min{1, ...} as well as max{0, ...}",
            lambda V, sigma0, V0, V1: sigma0 * np.maximum(0.0, (V1 - np.asarray(V)) / (V1 - V0)),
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
        (
            PROBE_MATMUL,
            lambda x, C, C0: np.tanh((np.asarray(x)[..., None, :] @ C)[..., 0, :] + C0),
        ),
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

SIGN_HINTS = {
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


#: Hints for a matmul with mismatched shapes, by function name.
MATMUL_HINTS = {"probe": PROBE_MATMUL}

#: Hints when nothing more specific fits: where the usual mistakes of an equation are.
TERM_HINTS = {
    "1": "check each part of u = u_max s(A + sigma n): the sign of sigma n, the factor u_max, and "
         "s(x) = (2/pi) arctan(pi x / 2)",
    "5": "check each part of u = s(A + sigma K): the sign of sigma K and s(x) = (2/pi) arctan(pi x "
         "/ 2)",
    "sigma": "sigma = sigma0 min{1, max{0, (V1 - V)/(V1 - V0)}}: check the ratio and both clips",
    "6": "K = g(C x + C0) with g = tanh: C x is C @ x (C has shape (m, n))",
}

#: Extra hints when the result holds nan or inf, by label (default: a division by zero?).
NAN_HINTS = {
    "2": "far from every centre each exp(...) underflows to 0 and N(x) = 1 / 0: subtract the "
         "largest exponent before exp (it cancels in the ratio b_i = a_i / sum_j a_j)",
}

BROADCAST_HINT = (
    "write the function for one sample and let it broadcast over leading batch axes: "
    "index from the end (axis=-1, [..., None], [..., :, None]), use @ on stacks of "
    "matrices with v[..., None], or np.einsum with '...'"
)


def _close(got, exp, rtol=1e-7, atol=1e-10) -> bool:
    try:
        g = np.asarray(got, dtype=float)
        e = np.asarray(exp, dtype=float)
        return g.shape == e.shape and bool(np.allclose(g, e, rtol=rtol, atol=atol))
    except (TypeError, ValueError):
        return False


def known_mistake(key: str, case, got, exp, part) -> str | None:
    """The hint of the first mistake in ``MISTAKES[key]`` that reproduces ``got`` exactly."""
    for hint, wrong in MISTAKES.get(key, []):
        try:
            with np.errstate(all="ignore"):
                w = wrong(*copy.deepcopy(case.args), **copy.deepcopy(case.kwargs))
            if part is not None:
                w = w[part]
            if _close(got, w) and not _close(exp, w):
                return hint
        except Exception:  # noqa: BLE001 - a mistake model that does not apply to these shapes
            continue
    return None


def value_hint(label: str, key: str, ref, case, g, e, part) -> str:
    """Why ``g`` differs from ``e`` (both float arrays of the same shape)."""
    hint = known_mistake(key, case, g, e, part)
    if hint:
        return hint
    if not np.all(np.isfinite(g)):
        return NAN_HINTS.get(label, "the result contains nan or inf: a division by zero, or an "
                                    "overflow?")
    nz = np.abs(e) > 1e-12
    if np.any(nz) and _close(g, -e):
        return SIGN_HINTS.get(label, "the sign is flipped: check the sign of each term")
    if e.ndim >= 2 and e.shape[-1] == e.shape[-2] and _close(g, np.swapaxes(e, -1, -2)):
        return "the result is the transpose of the expected one: transposed?"
    if np.any(nz) and np.all(np.abs(g[~nz]) <= 1e-10):
        ratio = g[nz] / e[nz]
        k = ratio[0]
        named = _factor_name(k, ref, case)
        # one element is always "k times" the expected one: say so only when it means something
        if np.allclose(ratio, k, rtol=1e-7) and k != 0 and (ratio.size > 1 or named):
            return f"your result is {k:.6g} times the expected one{named}"
    if label in TERM_HINTS:
        return TERM_HINTS[label]
    return ""


def _factor_name(k: float, ref, case) -> str:
    if np.isclose(k, 2) or np.isclose(k, 0.5):
        return " (a factor 2?)"
    names = list(inspect.signature(ref).parameters)
    params = {**dict(zip(names, case.args, strict=False)), **case.kwargs}
    which = [n for n, v in params.items() if isinstance(v, float) and v not in (0.0, 1.0)
             and (np.isclose(k, v) or np.isclose(k, 1 / v))]
    return f" (= {which[0]} or 1/{which[0]}: a missing or extra factor?)" if which else ""


def exception_hint(outcome, name: str, ref) -> str:
    """A hint for an exception the student's code raised (an ``Outcome`` of status raised)."""
    text, sig = outcome.message, f"{name}{inspect.signature(ref)}"
    if outcome.is_a("TypeError") and ("argument" in text or "positional" in text):
        return f"the signature must be {sig}"
    if (outcome.is_a("TypeError") or outcome.is_a("AttributeError")) and any(
        w in text for w in ("not subscriptable", "has no attribute", "unsupported operand")
    ):
        return ("a one-sample input may be a plain Python float or a 0-d array: convert with "
                "np.asarray(...) before indexing it or asking for .shape / .ndim")
    if outcome.is_a("NameError"):
        return ("exercise functions may use numpy (np) only: define any helper inside the function "
                "or in the same cell")
    if outcome.is_a("ImportError") or outcome.is_a("PermissionError"):
        return "write the function yourself, with numpy only: the package is not reachable here"
    if (outcome.is_a("ValueError") or outcome.is_a("TypeError")) and "matmul" in text:
        return MATMUL_HINTS.get(getattr(ref, "__name__", ""), (
            "a matrix-vector product M v is M @ v with M of shape (rows, columns), and it "
            "broadcast over a batch as (M @ v[..., None])[..., 0]: check the order of the factors "
            "against the shapes in the docstring"))
    if outcome.is_a("LinAlgError"):
        return ("solve linear systems with np.linalg.solve(A, b[..., None])[..., 0] so that stacks "
                "of matrices work")
    if (outcome.is_a("ValueError") or outcome.is_a("IndexError")) and any(
        w in text for w in ("broadcast", "shape", "dimension", "mismatch", "index", "axis", "size")
    ):
        return BROADCAST_HINT
    if outcome.is_a("RecursionError"):
        return "the function calls itself without end: no recursion is needed"
    if outcome.is_a("SystemExit"):
        return ("the code called exit() or sys.exit(): a function returns its result; remove the "
                "exit")
    if outcome.is_a("KeyboardInterrupt"):
        return ("the code raised KeyboardInterrupt (or was interrupted): return the result; do not "
                "raise it or wait for input")
    if outcome.is_a("MemoryError"):
        return ("the function ran out of memory: some intermediate array is far larger than the "
                "inputs (an outer product or broadcast where an element-wise one was meant?); "
                "print the shapes of the intermediate results")
    return f"the signature is {sig}; see the docstring for the shapes"
