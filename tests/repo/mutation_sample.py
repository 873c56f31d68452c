"""A sampled mutation run of the learners' methods: how many small faults their own tests catch.

    python tests/repo/mutation_sample.py                 # 30 mutants, seed 0, of HEAD
    python tests/repo/mutation_sample.py --list          # the mutants only, nothing run

Copies the repository's committed tree (``git archive HEAD``) to a private folder, so that work in
progress in the checkout neither changes the score nor is touched. It collects every mutation site
in the methods of the three learner classes (:data:`TARGETS`) -- a sign flip (``-x`` as ``x``, ``x``
as ``-x`` for a returned or assigned name), an operator swap (``+ -``, ``* /``, ``< >``, ``<= >=``,
``== !=``, ``and or``), a numeric constant times 10, an index ``t`` as ``t - 1``, a statement
deleted (``pass``) -- draws :data:`N` of them with ``random.Random(seed)``, and for each one writes
the mutated module into the copy, runs the learners' unit tests there (:data:`TESTS`, stopping at
the first failure) and records killed (a test failed) or survived. Prints one line per mutant and
the score; docs/architecture.md ("Test quality") keeps the last score and the survivors.
"""

from __future__ import annotations

import argparse
import ast
import os
import random
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: module -> the learner classes whose methods are mutated
TARGETS = {"hkrl_edu/actor_critic.py": ("ActorCritic",),
           "hkrl_edu/hk_controller.py": ("HomeokineticController",),
           "hkrl_edu/agents.py": ("Learner",)}
#: the learners' own tests (docs/architecture.md, "Where a test goes")
TESTS = ("tests/unit/test_agents.py", "tests/unit/test_hk_controller.py",
         "tests/unit/test_actor_critic.py", "tests/unit/test_safeguards.py",
         "tests/unit/test_homeokinesis.py", "tests/unit/test_learner_contracts.py")
N = 30

_SWAPS = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult,
          ast.Lt: ast.Gt, ast.Gt: ast.Lt, ast.LtE: ast.GtE, ast.GtE: ast.LtE, ast.Eq: ast.NotEq,
          ast.NotEq: ast.Eq, ast.And: ast.Or, ast.Or: ast.And}


def _methods(tree: ast.Module, classes) -> list:
    return [f for c in tree.body if isinstance(c, ast.ClassDef) and c.name in classes
            for f in c.body if isinstance(f, ast.FunctionDef)]


def _docstring(node) -> bool:
    return (isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
            and isinstance(node.value.value, str))


def sites(path: str, source: str) -> list[tuple]:
    """Every mutation of ``source`` (the module at ``path``): ``(path, kind, node, replacement
    text, method)``, in source order."""
    out = []
    for fn in _methods(ast.parse(source), TARGETS[path]):
        for node in ast.walk(fn):
            where = (path, fn.name)
            if isinstance(node, ast.BinOp | ast.BoolOp | ast.Compare):
                ops = node.ops if isinstance(node, ast.Compare) else [node.op]
                for i, op in enumerate(ops):
                    if type(op) in _SWAPS:
                        new = _copy(node)
                        if isinstance(new, ast.Compare):
                            new.ops[i] = _SWAPS[type(op)]()
                        else:
                            new.op = _SWAPS[type(op)]()
                        out.append((where, f"{type(op).__name__} -> {_SWAPS[type(op)].__name__}",
                                    node, ast.unparse(new)))
            elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
                out.append((where, "sign flip (-x as x)", node, ast.unparse(node.operand)))
            elif isinstance(node, ast.Return) and isinstance(node.value, ast.Name):
                out.append((where, "sign flip (x as -x)", node.value, f"-{node.value.id}"))
            elif (isinstance(node, ast.Constant) and type(node.value) in (int, float)
                  and node.value not in (0, 1)):
                out.append((where, "constant x10", node, repr(node.value * 10)))
            elif isinstance(node, ast.Subscript) and isinstance(node.slice, ast.Name):
                out.append((where, "index t as t - 1", node.slice, f"{node.slice.id} - 1"))
            if (isinstance(node, ast.Assign | ast.AugAssign | ast.Expr) and node is not fn
                    and not _docstring(node)):
                out.append((where, "statement deleted", node, "pass"))
    return out


def _copy(node):
    return ast.parse(ast.unparse(node), mode="eval").body


def apply(source: str, node, text: str) -> str:
    """``source`` with ``node``'s text replaced by ``text`` (a deleted statement spanning several
    lines becomes one ``pass``)."""
    lines = source.splitlines(keepends=True)
    start = sum(len(line) for line in lines[:node.lineno - 1]) + node.col_offset
    end = sum(len(line) for line in lines[:node.end_lineno - 1]) + node.end_col_offset
    if isinstance(node, _Span):
        text = "" if text == "pass" else text  # a named deletion removes its whole line
    elif text != "pass" and not isinstance(node, ast.Name | ast.Constant):
        text = f"({text})"
    return source[:start] + text + source[end:]


def sample(seed: int = 0, n: int = N, root: Path = ROOT) -> list[tuple]:
    """``n`` mutation sites drawn without replacement, the same for the same seed and sources:
    each draw picks a kind of mutation (uniformly among the kinds with sites left), then a site
    of that kind, so that the many deletable statements do not crowd out the other kinds."""
    by_kind: dict = {}
    for path in TARGETS:
        for site in sites(path, (root / path).read_text(encoding="utf-8")):
            kind = site[1].split(" -> ")[0] if " -> " in site[1] else site[1]
            by_kind.setdefault("operator swap" if " -> " in site[1] else kind, []).append(site)
    rng, out = random.Random(seed), []
    while len(out) < n and any(by_kind.values()):
        kind = rng.choice(sorted(k for k, v in by_kind.items() if v))
        out.append(by_kind[kind].pop(rng.randrange(len(by_kind[kind]))))
    return out


class _Span:
    """A replacement given by its text (:data:`NAMED`), with the position :func:`apply` needs."""

    def __init__(self, source: str, old: str):
        start = source.index(old)
        assert source.count(old) == 1, old
        self.lineno = source.count("\n", 0, start) + 1
        self.col_offset = start - (source.rfind("\n", 0, start) + 1)
        end = start + len(old)
        self.end_lineno = source.count("\n", 0, end) + 1
        self.end_col_offset = end - (source.rfind("\n", 0, end) + 1)


#: Mutants named by the review of the learners' tests: (module, method, what, old text, new text).
NAMED = (
    ("hkrl_edu/hk_controller.py", "begin_trial", "z_prev2 reset deleted (timing paper)",
     "            self.z_prev2 = np.where(r, self.z_prev, self.z_prev2)\n", ""),
    ("hkrl_edu/hk_controller.py", "begin_trial", "z_prev reset deleted",
     "        self.z_prev = np.where(r, z, self.z_prev)\n", ""),
    ("hkrl_edu/hk_controller.py", "_divergence_message", "~(cond < 1e15) as ~(cond > 1e15)",
     "bad = ~(cond < 1e15)", "bad = ~(cond > 1e15)"),
)


def named(root: Path = ROOT) -> list[tuple]:
    """:data:`NAMED` as mutants of the sources under ``root``; the two begin_trial deletions
    together are one mutant, as the review named them."""
    out = []
    for path, method, what, old, new in NAMED:
        source = (root / path).read_text(encoding="utf-8")
        out.append(((path, method), what, _Span(source, old), new or "pass"))
    return out


def committed_copy(dest: Path) -> Path:
    """The repository's HEAD tree unpacked into ``dest`` (no work in progress, no .git)."""
    archive = dest / "head.tar"
    subprocess.run(["git", "-C", str(ROOT), "archive", "-o", str(archive), "HEAD"], check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(dest / "tree", filter="data")
    return dest / "tree"


def run(tree: Path, mutants, timeout: float = 900) -> list[bool]:
    """For each mutant, whether the learners' tests kill it (in ``tree``, restored after)."""
    env = {**os.environ, "PYTHONPATH": str(tree), "MPLBACKEND": "Agg"}
    killed = []
    for (path, method), kind, node, text in mutants:
        target = tree / path
        original = target.read_text(encoding="utf-8")
        target.write_text(apply(original, node, text), encoding="utf-8")
        try:
            res = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p",
                                  "no:cacheprovider", *TESTS], cwd=tree, env=env,
                                 capture_output=True, text=True, timeout=timeout)
            dead = res.returncode != 0
        except subprocess.TimeoutExpired:
            dead = True  # a mutant that hangs the tests is caught by their time limit
        finally:
            target.write_text(original, encoding="utf-8")
        killed.append(dead)
        print(f"{'killed  ' if dead else 'SURVIVED'} {path}:{node.lineno} {method}: {kind}: "
              f"{ast.get_source_segment(original, node).splitlines()[0][:60]!r} -> {text[:60]!r}",
              flush=True)
    return killed


def _run_text(tree: Path, path: str, what: str, mutated: str) -> list[bool]:
    """One mutant given as the whole mutated text of ``path``."""
    target = tree / path
    original = target.read_text(encoding="utf-8")
    target.write_text(mutated, encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": str(tree), "MPLBACKEND": "Agg"}
    try:
        res = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
                              *TESTS], cwd=tree, env=env, capture_output=True, text=True,
                             timeout=900)
        dead = res.returncode != 0
    finally:
        target.write_text(original, encoding="utf-8")
    print(f"{'killed  ' if dead else 'SURVIVED'} {path} {what}", flush=True)
    return [dead]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("-n", type=int, default=N, help=f"mutants (default {N})")
    ap.add_argument("--list", action="store_true", help="list the mutants, run nothing")
    ap.add_argument("--only", type=int, nargs="*", default=None, metavar="I",
                    help="run only these mutants of the sample (0-based, as --list numbers them)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="hkrl_mutants_") as tmp:
        tree = committed_copy(Path(tmp))
        mutants = sample(args.seed, args.n, tree)
        if args.list:
            for i, ((path, method), kind, node, text) in enumerate(mutants):
                print(f"{i:2d} {path}:{node.lineno} {method}: {kind} -> {text[:60]!r}")
            return 0
        if args.only is not None:
            mutants = [mutants[i] for i in args.only]
        check = subprocess.run([sys.executable, "-c", "import hkrl_edu; print(hkrl_edu.__file__)"],
                               cwd=tree, env={**os.environ, "PYTHONPATH": str(tree)},
                               capture_output=True, text=True, check=True).stdout.strip()
        assert Path(check).is_relative_to(tree), f"the tests would import {check}, not the copy"
        killed = run(tree, mutants)
        print("the named mutants:")
        both = named(tree)
        # the two begin_trial deletions as one mutant: both lines gone at once
        path, source = both[0][0][0], (tree / both[0][0][0]).read_text(encoding="utf-8")
        pair = source.replace(NAMED[0][3], "").replace(NAMED[1][3], "")
        named_killed = _run_text(tree, path, "begin_trial: z_prev and z_prev2 resets deleted",
                                 pair) + run(tree, both[2:])
    print(f"killed {sum(killed)} of {len(killed)} (seed {args.seed}); named mutants killed "
          f"{sum(named_killed)} of {len(named_killed)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
