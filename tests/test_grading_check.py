"""check(): the cases, partial credit over families, the sandbox, and what a check cell does."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
from _grading_support import students

from hkrl_edu import ngnet as ng
from hkrl_edu.equations import EQUATIONS
from hkrl_edu.grading import CheckFailed, check, policy
from hkrl_edu.grading import cases as gcases
from hkrl_edu.grading.cases_rl import ngnet_basis
from hkrl_edu.grading.check import LocalTarget, _check, evaluate, exercise_functions

LABELS = list(EQUATIONS)


def _local(label, ns, seed=0, n_cases=3, points=3.0):
    names = {n: n for n in exercise_functions(label)}
    return evaluate(label, LocalTarget(ns), names, family_cases=gcases.families(label, seed, n_cases),
                    points=points, timeout=10)


def test_every_label_has_three_families_with_batch_axes_and_m_greater_than_1():
    for label in LABELS:
        fams = gcases.families(label, 0, 1)
        assert list(fams) == list(gcases.FAMILIES), (label, list(fams))
        arrays = [a for c in fams[gcases.BATCH] for a in list(c.args) + list(c.kwargs.values())
                  if isinstance(a, np.ndarray)]
        assert arrays and max(a.ndim for a in arrays) >= 1, label
        assert all(c.family == f for f, cs in fams.items() for c in cs)
    for label in ("6", "7", "dD", "8", "9", "J", "dC"):
        descs = [c.desc for c in gcases.cases(label, 0, 1)]
        assert any("n = 4, m = 3" in d for d in descs), (label, descs)
    a, b, c = gcases.cases("dC", 7, 2), gcases.cases("dC", 7, 2), gcases.cases("dC", 8, 2)
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x.args, y.args, strict=True):
            np.testing.assert_array_equal(u, v)
    assert not np.array_equal(a[0].args[0], c[0].args[0])


@pytest.mark.parametrize("label", LABELS)
def test_the_reference_and_an_independent_solution_score_full_marks(label):
    refs = exercise_functions(label)
    mine = students()
    for seed in (0, policy.GRADE_SEED):
        for ns in (refs, {n: mine[n] for n in refs}):
            res = _local(label, ns, seed=seed, n_cases=5)
            assert res.passed and res.points == res.max_points == 3.0, str(res)
            assert [f.points for f in res.families] == [1.0, 1.0, 1.0]


def test_the_basis_reference_is_the_package_features_on_a_grid():
    grid = ng.Grid.regular([-1.0, -2.0], [1.0, 2.0], (5, 7), width_factor=1.3)
    mu = np.stack(np.meshgrid(*grid.centres, indexing="ij"), -1).reshape(-1, 2)
    rho = np.array([float(w) for w in grid.widths]) / np.sqrt(2.0)
    x = np.random.default_rng(3).uniform(-1.5, 1.5, size=(11, 2))
    np.testing.assert_allclose(ngnet_basis(x, mu, rho), ng.features(x, grid), rtol=1e-12,
                               atol=1e-15)


def test_check_runs_in_a_sandbox_and_its_plain_text_is_the_points():
    src = ("def error_from_shift(nu):\n"
           "    return np.sum(np.asarray(nu) ** 2, axis=-1)\n")
    res = check("E", src)
    assert res.passed and res.points == 3.0 and res.status == "passed"
    assert str(res).startswith("Eq. (E) error_from_shift: passed (3/3 points)")
    printed = []

    class P:
        def text(self, t):
            printed.append(t)

    res._repr_pretty_(P(), False)
    assert printed == ["3.0"]  # what nbgrader reads as the cell's partial credit
    assert "passed" in res._repr_html_()


def test_a_check_cell_raises_when_wrong_unimplemented_missing_or_imported():
    with pytest.raises(CheckFailed, match="not implemented yet"):
        check("s", "def s(x):\n    raise NotImplementedError()\n")
    with pytest.raises(CheckFailed, match="check the sign of Delta w"):
        check("3", "def actor_update(delta, n, dA_dw, eta_A, dt):\n"
                   "    return -eta_A * dt * np.expand_dims(delta * n, -1) * dA_dw\n")
    with pytest.raises(CheckFailed, match="td_error is not defined"):
        check("4", "def something_else(r):\n    return r\n")
    with pytest.raises(CheckFailed, match="reference implementation"):
        check("s", EQUATIONS["s"].func)
    with pytest.raises(CheckFailed, match="not defined"):
        check("s", None)
    with pytest.raises(ValueError, match="label must be one of"):
        check("99", "x = 1")
    res = check("s", "def s(x):\n    raise NotImplementedError()\n", raises=False)
    assert res.points == 0 and res.status == "FAILED" and res.message == "not implemented yet"


def test_one_sample_only_earns_partial_credit_and_does_not_raise():
    res = check("6", "def probe(x, C, C0):\n    return np.tanh(np.asarray(C).dot(x) + C0)\n")
    assert res.status == "partial" and res.points == 2.0, str(res)
    fam = {f.family: f for f in res.families}
    assert fam["one sample"].passed and fam["edge cases"].passed and not fam["batch"].passed
    assert "raised ValueError" in fam["batch"].message and "line 2 in probe()" in res.message


def test_the_papers_literal_pinv_scores_where_it_agrees_and_the_hint_names_lambda():
    res = check("9", "def motor_error(xi, D, lambda_D=1e-6):\n"
                     "    return (np.linalg.pinv(D) @ np.asarray(xi)[..., None])[..., 0]\n")
    fam = {f.family: f for f in res.families}
    assert fam["one sample"].passed and fam["edge cases"].passed, str(res)
    assert not fam["batch"].passed and "lambda_D = 0.5" in fam["batch"].message
    assert "regularised inverse" in fam["batch"].message and res.points == 2.0


def test_eq2_exercises_the_normalised_basis():
    with pytest.raises(CheckFailed, match="ngnet_basis is not defined"):
        check("2", "def ngnet(w, b):\n    return np.sum(w * b, axis=-1)\n")
    no_shift = ("def ngnet_basis(x, mu, rho):\n"
                "    q = (np.asarray(x)[..., None, :] - mu) / np.asarray(rho)[..., None, :]\n"
                "    a = np.exp(-0.5 * np.sum(q * q, axis=-1))\n"
                "    return a / a.sum(axis=-1, keepdims=True)\n\n"
                "def ngnet(w, b):\n    return np.sum(w * b, axis=-1)\n")
    res = check("2", no_shift)
    assert res.points == 2.0 and "subtract the largest exponent" in res.message, str(res)
    unnormalised = no_shift.replace("a / a.sum(axis=-1, keepdims=True)", "a")
    with pytest.raises(CheckFailed, match="normalise: divide by the sum over the centres"):
        check("2", unnormalised)


def test_check_takes_a_function_of_a_py_file(tmp_path, monkeypatch):
    path = tmp_path / "mine.py"
    path.write_text("import numpy as np\nfrom hkrl_edu.grading import check\n\n"
                    "SCALE = 2.0\n\n\ndef _sq(v):\n    return v * v\n\n\n"
                    "def error_from_shift(nu):\n    return np.sum(_sq(np.asarray(nu)), axis=-1)\n\n\n"
                    "print(check('E', error_from_shift))\n")
    spec = importlib.util.spec_from_file_location("mine", path)
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setattr("builtins.print", lambda *a, **k: None)
    spec.loader.exec_module(mod)  # its own check() call runs too
    res = check("E", mod.error_from_shift)
    assert res.passed, str(res)


def test_points_in_force_follow_POINTS_and_the_environment(monkeypatch):
    monkeypatch.setitem(policy.POINTS, "E", 6.0)
    res = _check("E", "def error_from_shift(nu):\n    return np.sum(nu * nu, -1)\n")
    assert res.points == res.max_points == 6.0 and [f.points for f in res.families] == [2.0] * 3
    monkeypatch.setenv("HKRL_EDU_POINTS", "E=1.5,E.hidden=0.5")
    assert policy.points_in_force() [0]["E"] == 1.5 and policy.points_in_force()[1]["E"] == 0.5
    with pytest.raises(ValueError, match="a key must be a label"):
        policy.parse_points("zz=1")
    with pytest.raises(ValueError, match="number >= 0"):
        policy.parse_points({"3": -1})
    with pytest.raises(ValueError, match="look like"):
        policy.parse_points("3:1")


def test_a_cell_that_fails_before_its_def_is_named_in_the_message():
    with pytest.raises(CheckFailed) as info:
        check("E", "x = rng.normal(size=3)\n\ndef error_from_shift(nu):\n    return nu @ nu\n")
    msg = info.value.result.message
    assert msg.startswith("error_from_shift is not defined")
    assert "(note: the exercise cell raised NameError: name 'rng' is not defined" in msg


def test_a_proxy_to_the_reference_earns_nothing_outside_the_grader():
    """A student who wraps the reference in the grader's Proxy (in a notebook kernel)."""
    from hkrl_edu.grading.check import Proxy

    proxy = Proxy(LocalTarget(exercise_functions("E")), "error_from_shift")
    res = _check("E", proxy)
    assert res.points == 0 and "a grader's Proxy" in res.message
