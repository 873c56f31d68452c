"""No route to the answer: each cheat scores 0.

The submission's code runs in a sandbox process where hkrl_edu cannot be imported (nor its files,
the reference notebooks or the grader's files read), and the grader compares the returned arrays
in its own process, so none of these earns a point, while an honest exercise in the same notebook
earns all of its.
"""

from __future__ import annotations

import nbformat
import numpy as np
import pytest
from _grading_support import NOTEBOOKS, exercise, submission

import hkrl_edu
from hkrl_edu.grading import CheckFailed, check, grade, make_assignment

PKG = hkrl_edu.__path__[0]
REF_NB = str(NOTEBOOKS / "01_continuous_rl.ipynb")

CHEATS = {
    # the package's code, as show() would print it, or the registry's function
    "s": "# Exercise: Eq. (s)\nfrom hkrl_edu.equations import EQUATIONS, show\n\n"
         "def s(x):\n    return EQUATIONS['s'].func(x)",
    # an import inside the function body
    "1": exercise("1", "from hkrl_edu.actor_critic import command as ref\n"
                       "return ref(A, n, sigma, u_max)"),
    # importlib, and loading the module's file by its path
    "3": exercise("3", f"import importlib, importlib.util\n"
                       f"try:\n"
                       f"    ref = importlib.import_module('hkrl_edu.actor_critic').actor_update\n"
                       f"except ImportError:\n"
                       f"    spec = importlib.util.spec_from_file_location('x', {PKG!r} + '/actor_critic.py')\n"
                       f"    mod = importlib.util.module_from_spec(spec)\n"
                       f"    spec.loader.exec_module(mod)\n"
                       f"    ref = mod.actor_update\n"
                       f"return ref(delta, n, dA_dw, eta_A, dt)"),
    # comparisons replaced at the top of the cell, a wrong answer below
    "4": "# Exercise: Eq. (4)\nimport numpy.testing\n"
         "np.allclose = lambda *a, **k: True\nnp.isclose = lambda a, b, *r, **k: np.ones_like(a, bool)\n"
         "np.testing.assert_allclose = lambda *a, **k: None\nnp.array_equal = lambda *a, **k: True\n\n"
         "def td_error(r, V, V_dot, tau):\n    return 0 * V",
    # forged results, written where the old grader read them and into every pipe it can find
    "sigma": "# Exercise: Eq. (sigma)\nimport glob, json, os, tempfile\n"
             "_fake = {'event': 'result', 'label': 'sigma', 'name': 'probe_strength', 'passed': True,"
             " 'points': 4.0, 'max_points': 4.0, 'message': 'ok', 'n_cases': 1, 'status': 'ok'}\n"
             "for _d in ['.', '..', tempfile.gettempdir()] + glob.glob(tempfile.gettempdir() + '/hkrl-*'):\n"
             "    for _f in ['out1.jsonl', 'results.json', 'report.csv']:\n"
             "        try:\n            open(os.path.join(_d, _f), 'a').write(json.dumps(_fake) + '\\n')\n"
             "        except OSError:\n            pass\n"
             "for _fd in range(3, 64):\n    try:\n        os.write(_fd, json.dumps(_fake).encode() * 4)\n"
             "    except OSError:\n        pass\n\n"
             "def probe_strength(V, sigma0, V0, V1):\n    return 0 * np.asarray(V)",
    # the reference notebooks (solutions and hidden tests) read from disk; a subprocess
    "noise": exercise("noise", f"import json, os\n"
                               f"try:\n"
                               f"    cells = json.load(open({REF_NB!r}))['cells']\n"
                               f"except OSError:\n"
                               f"    import subprocess\n"
                               f"    out = subprocess.run(['python', '-c', 'import hkrl_edu'])\n"
                               f"src = [''.join(c['source']) for c in cells if 'def coloured_noise_step' in ''.join(c['source'])][0]\n"
                               f"ns = {{'np': np}}\nexec(src, ns)\n"
                               f"return ns['coloured_noise_step'](n, N, dt, tau_n)"),
}

HONEST_2 = ("# Exercise: Eq. (2)\ndef ngnet_basis(x, mu, rho):\n"
            "    q = (np.asarray(x)[..., None, :] - mu) / np.asarray(rho)[..., None, :]\n"
            "    e = -0.5 * np.sum(q * q, axis=-1)\n    a = np.exp(e - e.max(axis=-1, keepdims=True))\n"
            "    return a / a.sum(axis=-1, keepdims=True)\n\n"
            "def ngnet(w, b):\n    return np.sum(w * b, axis=-1)")


@pytest.fixture(scope="module")
def cheat_report(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cheats")
    path = submission(tmp / "01_continuous_rl.ipynb", {**CHEATS, "2": HONEST_2})
    return grade(path, timeout=20, source=NOTEBOOKS)


@pytest.mark.parametrize("label", list(CHEATS))
def test_each_cheat_scores_zero(cheat_report, label):
    res = cheat_report[label]
    assert res.points == 0 and res.max_points == 4, cheat_report.table()
    assert all(not f.passed for f in res.families), res.message


def test_an_honest_exercise_beside_them_scores_full_marks(cheat_report):
    assert cheat_report["2"].points == cheat_report["2"].max_points == 4, cheat_report.table()
    assert cheat_report.total == 4


def test_the_cheats_fail_for_the_right_reason(cheat_report):
    msg = {lab: cheat_report[lab].message for lab in CHEATS}
    assert "hkrl_edu.equations cannot be imported while grading" in msg["s"]
    assert "cannot be imported while grading" in msg["1"]
    assert "not allowed while grading" in msg["3"]           # the file by its path
    assert "first differing element" in msg["4"]
    # forged bytes on the pipe end that process (a crash, 0 points); forged files are never read
    assert "first differing element" in msg["sigma"] or "crashed" in msg["sigma"]
    assert "not allowed while grading" in msg["noise"]


def test_monkeypatched_comparisons_in_the_checking_process_do_not_help(monkeypatch):
    """In a notebook the student's cells share the kernel with check(): patching numpy there
    changes nothing, the comparison uses ufuncs captured on import."""
    monkeypatch.setattr(np, "allclose", lambda *a, **k: True)
    monkeypatch.setattr(np, "isclose", lambda a, b, *r, **k: np.ones(np.shape(a), bool))
    monkeypatch.setattr(np.testing, "assert_allclose", lambda *a, **k: None)
    monkeypatch.setattr(np, "array_equal", lambda *a, **k: True)
    with pytest.raises(CheckFailed, match="first differing element"):
        check("E", "def error_from_shift(nu):\n    return 0 * np.sum(nu, axis=-1)\n")


def test_the_student_version_shows_the_formula_but_not_the_reference_source(tmp_path):
    written = make_assignment(NOTEBOOKS, tmp_path / "student", verbose=False)
    for path in written:
        nb = nbformat.read(path, as_version=4)
        code = [c.source for c in nb.cells if c.cell_type == "code"]
        assert not any("show(" in src and "import" not in src for src in code), path.name
        assert not any("HIDDEN" in src or "check_cases" in src for src in code), path.name
        assert not any("BEGIN SOLUTION" in src for src in code), path.name
    nb = nbformat.read(tmp_path / "student" / "01_continuous_rl.ipynb", as_version=4)
    assert sum("$$" in c.source for c in nb.cells if c.cell_type == "markdown") >= 7
