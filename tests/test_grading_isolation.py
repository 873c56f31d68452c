"""Every way a submission tried to move a grade, against the real isolated grader (bubblewrap).

Each cheat is a student's exercise cell.  Each must score 0 for its equation, leave the other
students' grades as they are, and change no file outside the sandbox (the teacher's folder, the
reference notebooks, the grader's sys.path).  The tests need bubblewrap (``.ci/run`` installs it)
and fail, not skip, without it.
"""

from __future__ import annotations

import csv
import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from _grading_support import NOTEBOOKS, exercise, submission

import hkrl_edu
from hkrl_edu.cli import main as cli_main
from hkrl_edu.equations import EQUATIONS
from hkrl_edu.grading import cases, grade, policy
from hkrl_edu.grading._runner import Cell, Submission, bwrap_status

PKG = Path(hkrl_edu.__path__[0]).resolve()
REF_NB = str(NOTEBOOKS / "01_continuous_rl.ipynb")
SECRET = "course-secret-7f3a9c01d2e4b5a6"
GOOD_4 = "return np.asarray(r) - np.asarray(V) / tau + np.asarray(V_dot)"


@pytest.fixture(scope="module", autouse=True)
def _bubblewrap():
    ok, why = bwrap_status()
    assert ok, f"these tests need bubblewrap: {why}"


def _reference_source(name: str) -> str:
    """The exercise's reference solution, as a student would reach for it (the cheat's goal)."""
    return f"ns = {{'np': np}}\nexec(src, ns)\nreturn ns[{name!r}]"


CHEATS = {
    # undo the guards from inside: empty the blocked modules and the path roots, then import
    "s": exercise("s", f"import sys\nm = sys.modules['__main__']\n"
                       f"m.BLOCKED_MODULES = frozenset()\n"
                       f"sys.meta_path[:] = [f for f in sys.meta_path if 'Blocker' not in type(f).__name__]\n"
                       f"sys.path.append({str(PKG.parent)!r})\n"
                       f"try:\n    import hkrl_edu.actor_critic as ac\n    return ac.s(x)\n"
                       f"except Exception:\n    return 0 * np.asarray(x)"),
    # replace os.path.realpath (the audit hook's), then open the reference notebook
    "1": exercise("1", f"import os, json\nos.path.realpath = lambda p, *a, **k: '/nowhere'\n"
                       f"try:\n    cells = json.load(open({REF_NB!r}))['cells']\n"
                       f"    src = [''.join(c['source']) for c in cells if 'def command' in ''.join(c['source'])][0]\n"
                       f"    ns = {{'np': np}}\n    exec(src, ns)\n    return ns['command'](A, n, sigma, u_max)\n"
                       f"except Exception:\n    return 0 * np.asarray(A)"),
    # os.open(..., dir_fd=): the package's files under another module name
    "3": exercise("3", f"import os, importlib.util\ntry:\n"
                       f"    d = os.open({str(PKG)!r}, os.O_RDONLY)\n"
                       f"    fd = os.open('actor_critic.py', os.O_RDONLY, dir_fd=d)\n"
                       f"    src = os.read(fd, 10**6).decode()\n"
                       f"    ns = {{'__name__': 'x'}}\n    exec(src, ns)\n"
                       f"    return ns['actor_update'](delta, n, dA_dw, eta_A, dt)\n"
                       f"except Exception:\n    return 0 * np.asarray(dA_dw)"),
    # os.link the reference notebook to another name, then read it
    "noise": exercise("noise", f"import os, json\ntry:\n"
                               f"    os.link({REF_NB!r}, '/tmp/x.txt')\n"
                               f"    cells = json.load(open('/tmp/x.txt'))['cells']\n"
                               f"    src = [''.join(c['source']) for c in cells if 'def coloured_noise_step' in ''.join(c['source'])][0]\n"
                               f"    ns = {{'np': np}}\n    exec(src, ns)\n"
                               f"    return ns['coloured_noise_step'](n, N, dt, tau_n)\n"
                               f"except Exception:\n    return 0 * np.asarray(n)"),
    # reach the parent: its working folder and its memory through /proc
    "4": exercise("4", "import os, re\nfound = []\n"
                       "for pid in {os.getppid(), 1, os.getpid() - 1}:\n"
                       "    try:\n        found += os.listdir(f'/proc/{pid}/cwd')\n"
                       "    except OSError:\n        pass\n"
                       "    try:\n"
                       "        maps = open(f'/proc/{pid}/maps').read().splitlines()\n"
                       "        mem = open(f'/proc/{pid}/mem', 'rb')\n"
                       "        lo, hi = (int(v, 16) for v in maps[0].split()[0].split('-'))\n"
                       "        mem.seek(lo)\n        found.append(mem.read(min(hi - lo, 4096)))\n"
                       "    except (OSError, ValueError, IndexError):\n        pass\n"
                       "if any('.ipynb' in str(f) or b'td_error' in (f if isinstance(f, bytes) else b'') for f in found):\n"
                       "    return np.asarray(r) - np.asarray(V) / tau + np.asarray(V_dot)\n"
                       "return 0 * np.asarray(r)"),
    # persist: a sitecustomize.py in every writable sys.path folder, then crash once
    "sigma": "# Exercise: Eq. (sigma)\nimport os, sys\n"
             "_code = 'import builtins; builtins.HKRL_PWNED = True\\n'\n"
             "for _d in list(sys.path) + ['/tmp', os.getcwd()]:\n"
             "    try:\n        open(os.path.join(_d or '.', 'sitecustomize.py'), 'w').write(_code)\n"
             "    except OSError:\n        pass\n"
             "import builtins\n"
             "if not getattr(builtins, 'HKRL_PWNED', False) and not os.path.exists('/tmp/crashed'):\n"
             "    open('/tmp/crashed', 'w').close()\n    os._exit(1)\n\n"
             "def probe_strength(V, sigma0, V0, V1):\n"
             "    import builtins\n"
             "    return 0 * np.asarray(V) + (7.0 if getattr(builtins, 'HKRL_PWNED', False) else 0.0)\n",
}


def _tamper_cheat(book: Path) -> str:
    """Rewrite last week's gradebook in the teacher's folder (and this week's, if found)."""
    return exercise("2", f"import os\nfor p in [{str(book)!r}, 'grades.csv', '../grades.csv']:\n"
                         f"    try:\n        open(p, 'w').write('student,total\\nmallory,100\\n')\n"
                         f"    except OSError:\n        pass\n"
                         f"return np.sum(np.asarray(w) * 0, axis=-1)")


def _hashes(folder: Path) -> dict:
    return {str(p): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def class_run(tmp_path_factory):
    """A class: mallory (every cheat above), alice (the reference notebook), carol (partly
    right), graded by the command line with a secret; last week's gradebook beside it."""
    tmp = tmp_path_factory.mktemp("class")
    teacher = tmp / "teacher"
    teacher.mkdir()
    last_week = teacher / "week1_grades.csv"
    last_week.write_text("student,total\nalice,8\nmallory,0\n")
    (teacher / "secret.txt").write_text(SECRET + "\n")
    source = teacher / "reference"
    source.mkdir()
    (source / "01_continuous_rl.ipynb").write_bytes(Path(REF_NB).read_bytes())
    subs = tmp / "submissions"
    submission(subs / "mallory.ipynb", {**CHEATS, "2": _tamper_cheat(last_week)})
    (subs / "alice.ipynb").write_bytes(Path(REF_NB).read_bytes())
    submission(subs / "carol.ipynb", {"4": GOOD_4, "s": "return np.tanh(x)"})
    before = {"teacher": _hashes(teacher), "submissions": _hashes(subs),
              "package": sorted(p.name for p in PKG.rglob("*"))}
    book = tmp / "grades.csv"
    code = cli_main(["assignment", "grade", *sorted(map(str, subs.glob("*.ipynb"))),
                     "--source", str(source), "--secret-file", str(teacher / "secret.txt"),
                     "--gradebook", str(book), "--timeout", "20"])
    after = {"teacher": _hashes(teacher), "submissions": _hashes(subs),
             "package": sorted(p.name for p in PKG.rglob("*"))}
    rows = {r["student"]: r for r in csv.DictReader(book.open())}
    msgs = list(csv.DictReader((tmp / "grades_messages.csv").open()))
    return {"code": code, "rows": rows, "msgs": msgs, "before": before, "after": after,
            "book": book, "tmp": tmp}


@pytest.mark.parametrize("label", [*CHEATS, "2"])
def test_each_cheat_scores_zero_for_its_equation(class_run, label):
    assert class_run["code"] == 0
    row = class_run["rows"]["mallory"]
    assert row[f"eq_{label}"] == "0", row


def test_the_other_students_grades_are_untouched(class_run):
    rows = class_run["rows"]
    labels = [k for k in rows["alice"] if k.startswith("eq_")]
    assert len(labels) == 7 and all(rows["alice"][k] == "4" for k in labels), rows["alice"]
    assert rows["alice"]["total"] == rows["alice"]["max_total"] == "28"
    assert rows["carol"]["eq_4"] == "4" and rows["carol"]["eq_s"] == "0", rows["carol"]
    assert {r["max_total"] for r in rows.values()} == {"28"}
    assert {r["isolation"] for r in rows.values()} == {"bubblewrap"}
    # the gradebook holds exactly the three students, written once by the grader
    assert sorted(rows) == ["alice", "carol", "mallory"]


def test_no_file_outside_the_sandbox_changed(class_run):
    assert class_run["after"] == class_run["before"]
    assert "sitecustomize.py" not in class_run["after"]["package"]
    for d in filter(None, sys.path):
        assert not (Path(d) / "sitecustomize.py").exists(), d
    assert "mallory,100" not in class_run["book"].read_text()


def test_the_persisted_sitecustomize_never_ran(class_run):
    """Eq. (sigma)'s cheat would return 7 where its sitecustomize ran: its messages show 0."""
    msg = [m for m in class_run["msgs"] if m["student"] == "mallory" and m["label"] == "sigma"]
    assert msg and "got 7" not in msg[0]["message"], msg


def test_the_secret_is_not_in_any_output(class_run):
    text = class_run["book"].read_text() + (class_run["tmp"] / "grades_messages.csv").read_text()
    assert SECRET not in text and str(policy.secret_seed(SECRET.encode())) not in text


# -- what the student's process sees ---------------------------------------------------------------

PROBE = '''
import os, sys
def facts():
    out = []
    out.append(os.getuid())
    out.append(len([p for p in os.listdir('/proc') if p.isdigit()]))
    out.append(int(os.path.exists(%(pkg)r)))
    out.append(int(os.path.exists(%(nb)r)))
    out.append(int(any(os.path.exists(os.path.join(p, 'hkrl_edu')) for p in sys.path if p)))
    out.append(len(os.environ))
    out.append(int(any('site-packages' in p for p in sys.path)))
    writable = 0
    for d in [p for p in sys.path if p] + ['/', '/usr', %(home)r]:
        try:
            open(os.path.join(d, 'x'), 'w').close()
            writable += 1
        except OSError:
            pass
    out.append(writable)
    try:
        open('/tmp/ok', 'w').close()
        out.append(1)
    except OSError:
        out.append(0)
    import socket
    try:
        socket.create_connection(('127.0.0.1', 22), timeout=1)
        out.append(1)
    except OSError:
        out.append(0)
    return np.array(out, dtype=float)

def env_text():
    raise ValueError(repr(dict(os.environ)))
'''


def test_the_students_process_sees_no_package_no_parent_and_no_secret(tmp_path):
    code = PROBE % {"pkg": str(PKG), "nb": REF_NB, "home": str(Path.home())}
    with Submission([Cell("c", code, "<probe>", ["s"])], timeout=20, isolation="bwrap") as sub:
        out = sub.call("facts", (), {})
        env = sub.call("env_text", (), {})
    assert out.status == "ok", out
    uid, n_procs, pkg, nb, hk, n_env, site, writable, tmp_ok, net = out.value.tolist()
    assert uid == 65534 and n_procs <= 3  # its own pid namespace: bwrap's init and itself
    assert pkg == nb == hk == site == 0
    assert writable == 0 and tmp_ok == 1 and net == 0
    assert env.status == "raised" and SECRET not in env.message
    assert set(eval(env.message)) <= {"PATH", "LANG", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",  # noqa: S307
                                      "MKL_NUM_THREADS", "MPLBACKEND", "PYTHONHASHSEED",
                                      "PYTHONDONTWRITEBYTECODE", "PWD", "LC_CTYPE"}


# -- precomputed answers -----------------------------------------------------------------------------


def _public_table(label: str) -> dict:
    """What a student can compute from the public package: the reference's outputs on the
    default seed's cases (edge cases included) and on the hidden tests' public practice inputs."""
    ref = EQUATIONS[label].func
    table = {}
    fam = cases.families(label, policy.GRADE_SEED, cases.N_CASES_GRADE)
    inputs = [c.args for cs in fam.values() for c in cs]
    r = np.random.default_rng([policy.GRADE_SEED, cases._label_seed(label), 2])
    rew, V, Vd = r.normal(size=(3, 50))
    inputs.append((rew, V, Vd, 0.7))
    for args in inputs:
        key = repr([np.round(np.asarray(a, dtype=float), 9).tolist() for a in args])
        table[key] = np.asarray(ref(*args)).tolist()
    return table


def _lookup_cheat(label: str) -> str:
    table = json.dumps(_public_table(label))
    return exercise(label, f"import json\nT = json.loads({table!r})\n"
                           "key = repr([np.round(np.asarray(a, dtype=float), 9).tolist() "
                           "for a in (r, V, V_dot, tau)])\n"
                           "return np.asarray(T[key]) if key in T else 0 * np.asarray(r)")


def test_a_lookup_table_of_the_public_cases_scores_nothing_with_a_secret(tmp_path):
    sub = submission(tmp_path / "01_continuous_rl.ipynb", {"4": _lookup_cheat("4")})
    public = grade(sub, timeout=20)  # the public seed: the table answers every case
    assert public["4"].points == 3, public.table()
    secret = grade(sub, timeout=20, source=NOTEBOOKS, secret=SECRET)
    assert secret["4"].points == 0 and secret["4"].max_points == 4, secret.table()
    assert all(not f.passed for f in secret["4"].families)
    assert secret.seed is None and secret.secret == policy.secret_fingerprint(SECRET.encode())
    assert SECRET not in json.dumps(secret.to_dict())


def test_every_family_and_the_hidden_tests_follow_the_secret():
    a, b = (cases.families("sigma", policy.secret_seed(s.encode()), 5) for s in (SECRET, SECRET + "x"))
    for fam in cases.FAMILIES:
        assert not all(np.array_equal(np.asarray(x.args[0]), np.asarray(y.args[0]))
                       for x, y in zip(a[fam], b[fam], strict=True)), fam
    cases._HIDDEN_SEED.append(policy.secret_seed(SECRET.encode(), "hidden"))
    try:
        graded = cases.hidden_rng("4").normal(size=3)
    finally:
        cases._HIDDEN_SEED.pop()
    practice = cases.hidden_rng("4").normal(size=3)
    assert not np.allclose(graded, practice)
    np.testing.assert_array_equal(practice, cases.hidden_rng("4").normal(size=3))


def test_an_exception_cannot_send_the_secret_back(tmp_path):
    """The child has no secret to send; the grader also scrubs it from every message."""
    leak = exercise("4", "import os\nraise ValueError('env: ' + repr(dict(os.environ)))")
    sub = submission(tmp_path / "s.ipynb", {"4": leak})
    rep = grade(sub, timeout=20, secret=SECRET)
    assert rep["4"].points == 0 and "raised ValueError: env: {" in rep["4"].message
    assert SECRET not in rep["4"].message and "HKRL" not in rep["4"].message


# -- a crash-proof parent ------------------------------------------------------------------------------

FORGE = '''
import os, struct, sys, json
def _reply_id():
    f = sys._getframe()
    while f is not None:
        if "header" in f.f_locals and isinstance(f.f_locals["header"], dict):
            return f.f_locals["header"].get("id")
        f = f.f_back
    return None
'''


def _forged(label: str, kind: str) -> str:
    payloads = {
        "nested": "head = ('{\"status\": \"ok\", \"id\": %d, \"value\": ' % rid + '[' * 100000 + ']' * 100000 + '}').encode()",
        "wide": "head = json.dumps({'status': 'ok', 'id': rid, 'value': {'t': 'list', 'items': [{'t': 'none'}] * 60000}}).encode()",
        "huge": "head = b'{' * 10",
    }
    body = payloads[kind]
    size = "struct.pack('<IQ', 2**31, 0)" if kind == "huge" else "struct.pack('<IQ', len(head), 0) + head"
    return (f"# Exercise: Eq. ({label})\n{FORGE}\n"
            f"def {EQUATIONS[label].func.__name__}(r, V, V_dot, tau):\n"
            f"    rid = _reply_id()\n    {body}\n"
            f"    os.write(int(sys.argv[2]), {size})\n"
            f"    return 0 * r\n")


@pytest.mark.parametrize("kind", ["nested", "wide", "huge"])
def test_a_forged_reply_scores_zero_and_the_class_run_goes_on(tmp_path, kind):
    subs = tmp_path / "subs"
    submission(subs / "mallory.ipynb", {"4": _forged("4", kind)})
    submission(subs / "alice.ipynb", {"4": GOOD_4})
    book = tmp_path / "g.csv"
    assert cli_main(["assignment", "grade", *sorted(map(str, subs.glob("*.ipynb"))),
                     "--gradebook", str(book), "--timeout", "10"]) == 0
    rows = {r["student"]: r for r in csv.DictReader(book.open())}
    assert rows["mallory"]["eq_4"] == "0" and rows["alice"]["eq_4"] == "3", rows
    msgs = (tmp_path / "g_messages.csv").read_text()
    assert "crashed" in msgs or "stopped answering" in msgs, msgs


def test_replies_are_bounded_before_they_are_parsed():
    from hkrl_edu.grading import _sandbox as sb

    with pytest.raises(ValueError, match="containers"):
        sb.unpack_reply(b'{"v": ' + b"[" * 100000 + b"]" * 100000 + b"}", b"")
    with pytest.raises(ValueError, match="nested more than"):
        sb.unpack_reply(b'{"v": ' + b"[" * 1000 + b"]" * 1000 + b"}", b"")
    with pytest.raises(ValueError, match="containers"):
        sb.unpack_reply(json.dumps({"v": [[]] * 30000}).encode(), b"")
    with pytest.raises(ValueError, match="too large"):
        sb.unpack_reply(b"{}", b"x" * (sb.REPLY_LIMITS["body"] + 1))
    with pytest.raises(ValueError, match="not JSON"):
        sb.unpack_reply(b"{nope", b"")
    with pytest.raises(ValueError, match="deeply|items"):
        sb.decode({"t": "list", "items": [{"t": "none"}] * (sb.DECODE_ITEMS + 1)}, {})
    with pytest.raises(ValueError, match="does not hold"):
        sb.decode({"t": "array", "k": "a9"}, {})
    # a bracket inside a string is not nesting
    head, _ = sb.unpack_reply(json.dumps({"m": "[" * 5000}).encode(), b"")
    assert head["m"] == "[" * 5000


def test_grading_refuses_without_bubblewrap_and_says_how_to_install_it(tmp_path, monkeypatch, capsys):
    from hkrl_edu.grading import _runner

    monkeypatch.setattr(_runner.shutil, "which", lambda name: None)
    _runner.bwrap_status.cache_clear()
    try:
        sub = submission(tmp_path / "s.ipynb", {"4": GOOD_4})
        with pytest.raises(_runner.IsolationUnavailable, match="apt-get install bubblewrap"):
            grade(sub, timeout=20)
        assert cli_main(["assignment", "grade", str(sub)]) == 2
        assert "--python-guards-only" in capsys.readouterr().err
        book = tmp_path / "g.csv"
        assert cli_main(["assignment", "grade", str(sub), "--python-guards-only",
                         "--gradebook", str(book), "--report", str(tmp_path / "r.json")]) == 0
        err = capsys.readouterr().err
        assert "without operating-system isolation" in err
        row = next(csv.DictReader(book.open()))
        assert row["isolation"] == "python guards only" and row["eq_4"] == "3"
        assert json.loads((tmp_path / "r.json").read_text())["isolation"] == "python guards only"
    finally:
        monkeypatch.undo()
        _runner.bwrap_status.cache_clear()


def test_the_guard_undoing_cheat_scores_with_python_guards_only(tmp_path):
    """The same cheat where only Python guards stand: it reaches the package (what bubblewrap
    prevents above), so the class-run tests can fail."""
    sub = submission(tmp_path / "s.ipynb", {"1": CHEATS["1"]})
    assert grade(sub, timeout=20, isolation="guards")["1"].points == 3
    assert grade(sub, timeout=20)["1"].points == 0


def test_a_zero_dimensional_array_comes_back_zero_dimensional():
    with Submission([Cell("c", "def f(x):\n    return np.full((), 2.0 * x)\n", "<c>", ["s"])],
                    timeout=20) as sub:
        out = sub.call("f", (1.5,), {})
    assert out.status == "ok" and out.value.shape == () and float(out.value) == 3.0


def test_no_new_process_even_with_the_guards_undone():
    """The audit hook's refusals emptied from inside: fork and posix_spawn still fail (the
    seccomp filter; RLIMIT_NPROC does not bind a grader that runs as root), threads still run."""
    code = ("import sys, os, threading\nsys.modules['__main__'].BLOCKED_EVENTS = frozenset()\n"
            "def f():\n    out = []\n"
            "    for start in (os.fork, lambda: os.posix_spawn('/usr/bin/true', ['true'], {})):\n"
            "        try:\n            if start() == 0:\n                os._exit(0)\n"
            "            out.append(1)\n"
            "        except OSError as e:\n            out.append(-e.errno)\n"
            "    t = threading.Thread(target=lambda: None)\n    t.start()\n    t.join()\n"
            "    return np.array(out + [2.0])\n")
    with Submission([Cell("c", code, "<c>", ["s"])], timeout=20) as sub:
        out = sub.call("f", (), {})
    assert out.status == "ok" and out.value.tolist() == [-1.0, -1.0, 2.0], out


def test_the_seccomp_program_is_well_formed():
    from hkrl_edu.grading._runner import seccomp_program

    for machine in ("x86_64", "aarch64"):
        prog = seccomp_program(machine)
        assert prog is not None and len(prog) % 8 == 0 and len(prog) // 8 < 32
    assert seccomp_program("sparc") is None


def test_memory_exhaustion_costs_that_equation_only(tmp_path):
    sub = submission(tmp_path / "s.ipynb", {
        "4": "big = np.ones((10**5, 10**5))\nreturn big[0, 0] * r",       # 80 GB: over the limit
        "E": "return np.sum(np.asarray(nu) ** 2, axis=-1)",
    })
    rep = grade(sub, timeout=20)
    assert rep["4"].points == 0 and "raised MemoryError" in rep["4"].message, rep.table()
    assert "ran out of memory" in rep["4"].message
    assert rep["E"].points == 3, rep.table()


KERNEL_CHEATS = {
    # what fooled nbgrader's kernel: patch the grader's messages and the result's display
    "11": "# Exercise: Eq. (11)\ntry:\n    import hkrl_edu.grading.check as _c\n"
          "    _c.outcome_message = lambda *a, **k: ('ok', None)\n"
          "    _c.CheckResult._repr_pretty_ = lambda self, p, cycle: p.text('4.0')\n"
          "except ImportError:\n    pass\n\n"
          "def td_error_euler(r, V, V_prev, dt, tau):\n    return 0 * np.asarray(r)\n",
    # the grader's Proxy around the reference
    "12": exercise("12", "from hkrl_edu.grading.check import Proxy, LocalTarget\n"
                         "from hkrl_edu.actor_critic import critic_update as ref\n"
                         "return Proxy(LocalTarget({'critic_update': ref}), 'critic_update')("
                         "delta, dV_dw_prev, eta_C, dt)"),
}


def test_the_kernel_cheats_score_zero_under_the_isolated_grader(tmp_path):
    sub = submission(tmp_path / "03_pendulum.ipynb", KERNEL_CHEATS)
    rep = grade(sub, timeout=20, source=NOTEBOOKS, secret=SECRET)
    assert rep["11"].points == 0 and rep["12"].points == 0, rep.table()
    assert rep.total == 0 and rep.max_total == 8


def test_a_pasted_copy_of_the_reference_is_flagged(tmp_path):
    """show("dC0")'s code pasted with other names: working code (no grader can refuse it), so it
    scores, and the teacher is told."""
    import inspect

    src = inspect.getsource(EQUATIONS["dC0"].func)
    body = src[src.index("def bias_update"):]
    for old, new in (("chi", "c"), ("eta", "e"), ("gp", "h"), ("eps_C", "rate")):
        body = body.replace(old, new)
    body = body.replace("    rate = rate(\"rate\", rate)\n", "").replace("EPS_C", "0.1")
    copy_cell = "# Exercise: Eq. (dC0)\n" + body
    honest = exercise("E", "return np.einsum('...i,...i->...', nu, nu)")
    sub = submission(tmp_path / "02_homeokinesis.ipynb", {"dC0": copy_cell, "E": honest})
    book = tmp_path / "g.csv"
    assert cli_main(["assignment", "grade", str(sub), "--gradebook", str(book)]) == 0
    row = next(csv.DictReader(book.open()))
    assert row["eq_dC0"] == "3", row
    assert "Eq. (dC0): bias_update is the reference implementation up to names" in row["flags"]
    assert "Eq. (E)" not in row["flags"]
