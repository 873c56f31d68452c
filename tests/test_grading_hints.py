"""The hints: each known mistake earns its own hint, and the patterns of a difference are named.

These run the student-style functions in this process (LocalTarget): they test the messages, not
the isolation, which tests/test_grading_cheats.py does.
"""

from __future__ import annotations

import pytest
from _grading_support import define

from hkrl_edu.equations import EQUATIONS
from hkrl_edu.grading import cases as gcases
from hkrl_edu.grading import mistakes
from hkrl_edu.grading.check import LocalTarget, evaluate, exercise_functions


def _check_local(label, ns):
    names = {n: n for n in exercise_functions(label)}
    full = {**exercise_functions(label), **ns}
    return evaluate(label, LocalTarget(full), names, family_cases=gcases.families(label, 0, 3),
                    points=3.0, timeout=10)


CASES = [
    ("3", "def actor_update(delta, n, dA_dw, eta_A, dt):\n"
          "    return -eta_A * dt * np.expand_dims(delta * n, -1) * dA_dw", "check the sign"),
    ("dC", "def controller_update(chi, nu, eta, g, gp, x, D, eps_C=0.1):\n"
           "    Dnu = np.einsum('...ij,...j->...i', D, nu)\n    w = chi * g / gp * eta\n"
           "    return eps_C * (np.einsum('...i,...j->...ji', chi, Dnu)"
           " - 2 * np.einsum('...i,...j->...ji', w, x))", "shape (3, 4) expected, got (4, 3): transposed?"),
    ("11", "def td_error_euler(r, V, V_prev, dt, tau):\n    return r + ((1 - dt / tau) * V - V_prev)",
     "divide the bracket by dt"),
    ("11", "def td_error_euler(r, V, V_prev, dt, tau):\n    return r + (V - V_prev) / dt",
     "(1 - dt/tau)"),
    ("dD", "def model_update(xi, u, eps_D=0.1, eps_D0=None):\n"
           "    return -eps_D * np.multiply.outer(u, xi), -0.02 * xi", "transposed?"),
    ("J", "def loop_jacobian(gp, C, D):\n    return C @ D * gp", "scales the rows"),
    ("nu", "def shift(eta, J):\n    return np.linalg.solve(J, eta)", "broadcast over leading batch axes"),
    ("12", "def critic_update(delta, dV_dw_prev, eta_C, dt):\n"
           "    return eta_C * dt * delta[..., None] * dV_dw_prev", "np.asarray"),
    ("dC0", "def bias_update(chi, eta, g, gp, eps_C=0.1):\n    return -4 * eps_C * chi * g * eta / gp",
     "factor 2"),
    ("9", "def motor_error(xi, D, lambda_D=1e-6):\n    return np.linalg.pinv(D) @ xi", "broadcast"),
    ("4", "def td_error(r, V, V_dot):\n    return r - V + V_dot",
     "the signature must be td_error(r, V, V_dot, tau"),
    ("E", "def error_from_shift(nu):\n    return np.sqrt(np.sum(nu * nu, axis=-1))", "squared norm"),
    ("sigma", "def probe_strength(V, sigma0, V0, V1):\n    return sigma0 * (V1 - V) / (V1 - V0)", "clip"),
    ("1", "def command(A, n, sigma, u_max=1.0):\n    return 2 / np.pi * np.arctan(np.pi / 2 * (A + sigma * n))",
     "u_max"),
    ("s", "def s(x):\n    return None", "return"),
    ("E", "def error_from_shift(nu):\n    return np.sum(nu * nu, axis=-1).astype(np.float32)", "float64"),
    ("6", "def probe(x, C, C0):\n    return np.tanh(C.dot(x) + C0)", "line 2 in probe()"),
    ("10", "def error_from_eta(eta, J):\n    return error_from_eta(eta, J)", "calls itself"),
]


@pytest.mark.parametrize("label,body,expect", CASES, ids=[f"{c[0]}-{i}" for i, c in enumerate(CASES)])
def test_a_mistake_gets_a_hint_that_names_it(label, body, expect):
    name = EQUATIONS[label].func.__name__
    res = _check_local(label, {name: define(name, body)})
    assert not res.passed
    assert expect in res.message, res.message
    assert "hint:" in res.message or "not defined" in res.message


def _mistake_entries():
    for key, entries in mistakes.MISTAKES.items():
        for i, (hint, wrong) in enumerate(entries):
            yield pytest.param(key, hint, wrong, id=f"{key}-{i}")


@pytest.mark.parametrize("key,hint,wrong", list(_mistake_entries()))
def test_every_known_mistake_fails_with_its_own_hint(key, hint, wrong):
    label, _, fn = key.partition(":")
    fn = fn or EQUATIONS[label].func.__name__
    res = _check_local(label, {fn: wrong})
    assert not res.passed and hint in res.message, res.message


def test_a_failing_family_says_where_what_was_expected_and_what_came():
    body = ("def actor_update(delta, n, dA_dw, eta_A, dt):\n"
            "    return -eta_A * dt * np.expand_dims(delta * n, -1) * dA_dw")
    res = _check_local("3", {"actor_update": define("actor_update", body)})
    msg = res.families[0].message
    assert msg.startswith("case 'one sample, K = 8' (delta=")
    assert "first differing element at index (0,): expected" in msg and ", got " in msg
    assert res.one_line().count("\n") == 0 and " | hint: " in res.one_line()


SHARPER = [
    # a sign error in Eq. (1): no "0.968834 times the expected one" for a lone element
    ("1", "def command(A, n, sigma, u_max=1.0):\n"
          "    return u_max * 2 / np.pi * np.arctan(np.pi / 2 * (A - sigma * n))",
     "check the sign of the probe term"),
    # x @ C in Eq. (6): n = 4, m = 3 raises in matmul, n = m gives C^T x
    ("6", "def probe(x, C, C0):\n    return np.tanh(x @ C + C0)", "C x is C @ x"),
    # sigma without max(0, ...)
    ("sigma", "def probe_strength(V, sigma0, V0, V1):\n"
              "    return sigma0 * np.minimum(1, (V1 - V) / (V1 - V0))", "max{0, ...}"),
]


@pytest.mark.parametrize("label,body,expect", SHARPER, ids=[c[0] for c in SHARPER])
def test_the_sharper_hints(label, body, expect):
    name = EQUATIONS[label].func.__name__
    res = _check_local(label, {name: define(name, body)})
    assert not res.passed and expect in res.message, res.message
    assert "times the expected one" not in res.message, res.message


@pytest.mark.parametrize("exc,expect", [("SystemExit", "exit()"),
                                        ("KeyboardInterrupt", "KeyboardInterrupt"),
                                        ("MemoryError", "ran out of memory")])
def test_exits_interrupts_and_memory_errors_get_their_own_hint(exc, expect):
    from hkrl_edu.grading._runner import Outcome

    out = Outcome("raised", exc_type=exc, bases=(exc, "BaseException"), message="")
    hint = mistakes.exception_hint(out, "td_error", EQUATIONS["4"].func)
    assert expect in hint and "see the docstring" not in hint
