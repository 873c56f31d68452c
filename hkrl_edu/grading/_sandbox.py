"""The student's side of grading: run submitted code where the package cannot be reached.

The grader starts this file as a script, ``python -I -S _sandbox.py FD_IN FD_OUT CONFIG_JSON``,
normally under bubblewrap (:mod:`hkrl_edu.grading._runner`): then the process sees a read-only
file system holding the Python runtime, numpy and this file only, a private ``/tmp``, no network
and no other process.  It imports the standard library and numpy only, never ``hkrl_edu``.  Before
any submitted code runs it sets its resource limits (CPU time, address space, file size,
processes) and installs Python-level guards (an import blocker and an audit hook): a second line of
defence under bubblewrap, and the only one when the grader was asked for Python guards only.  It
then answers requests on a pipe: ``exec`` (run one cell's code in the shared namespace) and
``call`` (call a function the cells defined on the inputs sent, and send its outputs back as
arrays).  Nothing is compared here, and no expected value is ever sent here: the grader compares
the returned arrays with the reference in its own process.

The same file holds the frame codec the grader uses (:func:`send_frame`, :func:`recv_frame`,
:func:`encode`, :func:`decode`), so that both sides agree on one format: a 12-byte length prefix,
a JSON header and an ``.npz`` body (``allow_pickle=False``: no object arrays cross the pipe).
A reply is checked against :data:`REPLY_LIMITS` (bytes, nesting depth, nodes, arrays, elements)
before it is parsed (:func:`unpack_reply`), so that a forged reply cannot crash the grader.
"""

from __future__ import annotations

import builtins
import io
import json
import linecache
import os
import re
import struct
import sys
import traceback
import zipfile

if __name__ == "__main__":  # numpy's private folder first on the path, before numpy is imported
    sys.path[:0] = [p for p in json.loads(sys.argv[3]).get("path", []) if p]

import numpy as np  # noqa: E402

#: Largest frame accepted (bytes) and largest array sent back (elements).
MAX_FRAME = 256 * 2**20
MAX_ELEMENTS = 10**7
#: What the grader accepts in one reply, checked before anything is parsed: header bytes, body
#: bytes, JSON nesting depth, JSON containers, arrays and array elements (all arrays together).
REPLY_LIMITS = {"header": 2**20, "body": 128 * 2**20, "depth": 12, "nodes": 20_000,
                "arrays": 1_000, "elements": MAX_ELEMENTS}
#: Nesting depth and items of a decoded value (a reply's value is at most 4 deep, 64 wide).
DECODE_DEPTH, DECODE_ITEMS = 8, 100_000
_PREFIX = struct.Struct("<IQ")

#: Modules the submission may not import (their top-level name).
BLOCKED_MODULES = frozenset({"hkrl_edu", "_posixsubprocess", "ctypes", "_ctypes"})
#: Audit events refused outright: processes, signals, foreign functions.
BLOCKED_EVENTS = frozenset(
    {
        "subprocess.Popen", "os.system", "os.exec", "os.posix_spawn", "os.spawn", "os.fork",
        "os.forkpty", "os.kill", "os.killpg", "signal.pthread_kill", "os.startfile",
        "sys.remote_exec",
    }
)
_PATH_EVENTS = frozenset({"open", "os.listdir", "os.scandir", "glob.glob", "os.chdir"})


# -- the codec (both sides) -----------------------------------------------------------------------


class Opaque:
    """A returned value that is not numbers (a string, a dict, an object): only its type crosses."""

    def __init__(self, typename: str):
        self.typename = typename

    def __repr__(self) -> str:
        return f"<{self.typename}>"


def encode(value, arrays: dict, depth: int = 0) -> dict:
    """A JSON-able description of ``value``; arrays go into ``arrays`` under generated keys."""
    if value is None:
        return {"t": "none"}
    if isinstance(value, bool):
        return {"t": "bool", "v": value}
    if isinstance(value, int):
        return {"t": "int", "v": value} if abs(value) < 2**53 else {"t": "float", "v": float(value)}
    if isinstance(value, float):
        return {"t": "float", "v": value}
    if isinstance(value, (np.ndarray, np.generic)):
        arr = np.asarray(value)
        if arr.dtype.hasobject:
            try:
                arr = arr.astype(float)
            except (TypeError, ValueError):
                return {"t": "object", "type": "ndarray of objects"}
        if arr.dtype.kind not in "biufc":
            return {"t": "object", "type": f"ndarray of {arr.dtype}"}
        if arr.size > MAX_ELEMENTS:
            return {"t": "object", "type": f"ndarray of {arr.size} elements (too large)"}
        key = f"a{len(arrays)}"
        arrays[key] = np.array(arr, order="C")  # keeps 0-d arrays 0-d
        return {"t": "scalar" if isinstance(value, np.generic) else "array", "k": key}
    if isinstance(value, (tuple, list)) and depth < 4 and len(value) <= 64:
        kind = "tuple" if isinstance(value, tuple) else "list"
        return {"t": kind, "items": [encode(v, arrays, depth + 1) for v in value]}
    if isinstance(value, dict) and depth < 4 and all(isinstance(k, str) for k in value):
        return {"t": "dict", "items": [[k, encode(v, arrays, depth + 1)] for k, v in value.items()]}
    return {"t": "object", "type": type(value).__name__}


def decode(desc: dict, arrays, _depth: int = 0, _count: list | None = None):
    """The value :func:`encode` described (an :class:`Opaque` for anything not numbers).

    Raises ``ValueError`` on anything :func:`encode` does not write: an unknown tag, a missing
    array, more than :data:`DECODE_DEPTH` levels or :data:`DECODE_ITEMS` items."""
    count = [0] if _count is None else _count
    count[0] += 1
    if _depth > DECODE_DEPTH or count[0] > DECODE_ITEMS:
        raise ValueError("a reply's value is nested too deeply or has too many items")
    if not isinstance(desc, dict):
        raise ValueError(f"a reply's value must be described by an object, got {type(desc).__name__}")
    t = desc.get("t")
    if t == "none":
        return None
    if t in ("bool", "int", "float"):
        v = desc.get("v")
        ok = isinstance(v, bool) if t == "bool" else (
            isinstance(v, (int, float)) and not isinstance(v, bool))
        if not ok:
            raise ValueError(f"a {t} value of type {type(v).__name__}")
        return {"bool": bool, "int": int, "float": float}[t](v)
    if t in ("array", "scalar"):
        key = desc.get("k")
        if not isinstance(key, str) or key not in arrays:
            raise ValueError(f"a reply names an array it does not hold ({key!r})")
        arr = arrays[key]
        return arr[()] if t == "scalar" else arr
    if t in ("tuple", "list", "dict"):
        items = desc.get("items")
        if not isinstance(items, list):
            raise ValueError(f"a {t} without items")
        if t == "dict":
            out = {}
            for pair in items:
                if not (isinstance(pair, list) and len(pair) == 2 and isinstance(pair[0], str)):
                    raise ValueError("a dict item must be [key, value]")
                out[pair[0]] = decode(pair[1], arrays, _depth + 1, count)
            return out
        vals = [decode(d, arrays, _depth + 1, count) for d in items]
        return tuple(vals) if t == "tuple" else vals
    if t == "object":
        return Opaque(str(desc.get("type", "object"))[:200])
    raise ValueError(f"a reply's value has an unknown tag {str(t)[:40]!r}")


def pack_frame(header: dict, arrays: dict | None = None) -> bytes:
    body = b""
    if arrays:
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        body = buf.getvalue()
    head = json.dumps(header).encode("utf-8")
    return _PREFIX.pack(len(head), len(body)) + head + body


def unpack_body(head: bytes, body: bytes) -> tuple[dict, dict]:
    """A frame's header and arrays (trusted frames: the grader's requests)."""
    header = json.loads(head.decode("utf-8"))
    if not isinstance(header, dict):
        raise ValueError("a frame's header must be a JSON object")
    arrays = {}
    if body:
        with np.load(io.BytesIO(body), allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    return header, arrays


_JSON_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"')


def check_json_bounds(head: bytes, depth: int, nodes: int) -> None:
    """``ValueError`` unless the JSON text nests at most ``depth`` levels and holds at most
    ``nodes`` arrays and objects: a scan of its brackets outside strings, before any parsing
    (``json.loads`` recurses, and 100 000 nested lists would raise RecursionError)."""
    bare = _JSON_STRING.sub(b'""', head)
    opens = bare.count(b"[") + bare.count(b"{")
    if opens > nodes:
        raise ValueError(f"a reply with {opens} JSON containers (at most {nodes})")
    level = top = 0
    for ch in re.findall(rb"[\[\]{}]", bare):
        level += 1 if ch in (b"[", b"{") else -1
        top = max(top, level)
        if top > depth:
            raise ValueError(f"a reply nested more than {depth} levels deep")


def unpack_reply(head: bytes, body: bytes, limits: dict | None = None) -> tuple[dict, dict]:
    """A reply from the student's process, checked against ``limits`` (:data:`REPLY_LIMITS`)
    before it is parsed: ``ValueError`` on anything too large, too deep or malformed."""
    lim = {**REPLY_LIMITS, **(limits or {})}
    if len(head) > lim["header"] or len(body) > lim["body"]:
        raise ValueError(f"a reply of {len(head)} + {len(body)} bytes is too large")
    check_json_bounds(head, lim["depth"], lim["nodes"])
    try:
        header = json.loads(head.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ValueError(f"a reply that is not JSON ({type(exc).__name__})") from None
    if not isinstance(header, dict):
        raise ValueError("a reply's header must be a JSON object")
    arrays: dict = {}
    if body:
        try:
            zf = zipfile.ZipFile(io.BytesIO(body))
            infos = zf.infolist()
        except (zipfile.BadZipFile, OSError, ValueError, EOFError) as exc:
            raise ValueError(f"a reply whose arrays are not an .npz ({exc})") from None
        if len(infos) > lim["arrays"]:
            raise ValueError(f"a reply with {len(infos)} arrays (at most {lim['arrays']})")
        if any(i.compress_type != zipfile.ZIP_STORED for i in infos) or sum(
                i.file_size for i in infos) > lim["body"]:
            raise ValueError("a reply whose arrays are compressed or too large")
        n = 0
        try:
            with np.load(io.BytesIO(body), allow_pickle=False) as npz:
                for k in npz.files:
                    a = npz[k]
                    n += a.size
                    if a.dtype.kind not in "biufc" or n > lim["elements"]:
                        raise ValueError("a reply with arrays of objects or too many elements")
                    arrays[k] = a
        except ValueError:
            raise
        except Exception as exc:  # noqa: BLE001 - any malformed member
            raise ValueError(f"a reply with a malformed array ({type(exc).__name__})") from None
    return header, arrays


def send_frame(fd: int, header: dict, arrays: dict | None = None) -> None:
    view = memoryview(pack_frame(header, arrays))
    while view:
        view = view[os.write(fd, view):]


def _read_exact(fd: int, n: int) -> bytes:
    chunks, left = [], n
    while left:
        chunk = os.read(fd, min(left, 1 << 20))
        if not chunk:
            raise EOFError("the pipe closed")
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)


def recv_frame(fd: int) -> tuple[dict, dict]:
    """One frame from a blocking pipe (the sandbox's side)."""
    n_head, n_body = _PREFIX.unpack(_read_exact(fd, _PREFIX.size))
    if n_head + n_body > MAX_FRAME:
        raise ValueError("frame too large")
    return unpack_body(_read_exact(fd, n_head), _read_exact(fd, n_body))


# -- the guards -----------------------------------------------------------------------------------


class _ImportBlocker:
    """A meta-path finder that refuses the blocked modules (first on ``sys.meta_path``)."""

    @staticmethod
    def find_spec(name, path=None, target=None):
        if name.partition(".")[0] in BLOCKED_MODULES:
            raise ImportError(_import_message(name), name=name)
        return None


def _import_message(name: str) -> str:
    if name.partition(".")[0] == "hkrl_edu":
        return (f"{name} cannot be imported while grading: write the function yourself, with "
                "numpy only")
    return f"{name} cannot be imported while grading (exercise functions use numpy only)"


def _install_guards(blocked_roots: list[str]) -> None:
    roots = tuple(os.path.join(os.path.realpath(r), "") for r in blocked_roots if r)
    me = str(os.getpid())

    def forbidden(path) -> bool:
        if isinstance(path, int) or path is None:
            return False
        try:
            p = os.path.realpath(os.fsdecode(path))
        except (TypeError, ValueError):
            return True
        if p.endswith(".ipynb") or any(os.path.join(p, "").startswith(r) for r in roots):
            return True
        parts = p.split(os.sep)
        return len(parts) > 2 and parts[1] == "proc" and parts[2].isdigit() and parts[2] != me

    def hook(event, args):
        if event in BLOCKED_EVENTS or event.startswith("ctypes."):
            raise PermissionError(f"{event} is not allowed while grading")
        if event == "import" and str(args[0]).partition(".")[0] in BLOCKED_MODULES:
            raise ImportError(_import_message(str(args[0])))
        if event in _PATH_EVENTS and args and forbidden(args[0]):
            raise PermissionError(f"{event} of {args[0]!r} is not allowed while grading")

    import subprocess  # numpy.testing and others import it; its process launcher is refused

    def _refuse(*args, **kwargs):
        raise PermissionError("starting a process is not allowed while grading")

    subprocess._fork_exec = _refuse
    for name in list(sys.modules):
        if name.partition(".")[0] in BLOCKED_MODULES:
            del sys.modules[name]
    sys.meta_path.insert(0, _ImportBlocker())
    sys.addaudithook(hook)


# -- the requests ---------------------------------------------------------------------------------


def _student_frame(tb) -> str:
    """' at line N in f(): code' of the innermost traceback frame in the submitted code, or ''."""
    here, npdir = os.path.abspath(__file__), os.path.dirname(np.__file__)
    for fr in reversed(traceback.extract_tb(tb)):
        fn = fr.filename if fr.filename.startswith("<") else os.path.abspath(fr.filename)
        if fn == here or fn.startswith(npdir) or fn.startswith("<frozen"):
            continue
        where = f"line {fr.lineno}" + (f" in {fr.name}()" if fr.name != "<module>" else "")
        line = (fr.line or "").strip()
        return f" at {where}" + (f": {line}" if line else "")
    return ""


def _describe_exception(exc: BaseException) -> dict:
    try:
        text = str(exc)
    except Exception:  # noqa: BLE001 - a student's exception whose __str__ fails
        text = "?"
    return {
        "status": "raised",
        "type": type(exc).__name__,
        "bases": [c.__name__ for c in type(exc).__mro__],
        "message": text[:2000],
        "where": _student_frame(exc.__traceback__),
    }


def _exec(ns: dict, header: dict) -> dict:
    code, filename = header["code"], header["filename"]
    linecache.cache[filename] = (len(code), None, code.splitlines(keepends=True), filename)
    try:
        compiled = compile(code, filename, "exec")
    except SyntaxError as exc:
        return {"status": "syntax", "line": exc.lineno, "message": str(exc.msg)}
    try:
        exec(compiled, ns)
    except BaseException as exc:  # noqa: BLE001 - SystemExit and anything a submission raises
        return _describe_exception(exc)
    return {"status": "ok"}


def _call(ns: dict, header: dict, arrays: dict) -> tuple[dict, dict]:
    func = ns.get(header["name"])
    if not callable(func):
        kind = "missing" if func is None else type(func).__name__
        return {"status": "missing", "type": kind}, {}
    args = decode(header["args"], arrays)
    kwargs = decode(header["kwargs"], arrays)
    try:
        with np.errstate(all="ignore"):
            value = func(*args, **kwargs)
    except BaseException as exc:  # noqa: BLE001
        return _describe_exception(exc), {}
    out: dict = {}
    desc = encode(value, out)
    return {"status": "ok", "value": desc}, out


def _set_limits(limits: dict) -> None:
    """Resource limits of this process and any it starts (soft = hard: they cannot be raised)."""
    import resource

    names = {"cpu": "RLIMIT_CPU", "address_space": "RLIMIT_AS", "file_size": "RLIMIT_FSIZE",
             "processes": "RLIMIT_NPROC", "core": "RLIMIT_CORE"}
    for key, value in limits.items():
        rlim = getattr(resource, names.get(key, ""), None)
        if rlim is None or value is None:
            continue
        try:
            resource.setrlimit(rlim, (int(value), int(value)))
        except (ValueError, OSError):
            pass  # e.g. a limit below what is in use already: the others still apply


def main(argv: list[str]) -> None:
    fd_in, fd_out = int(argv[1]), int(argv[2])
    config = json.loads(argv[3])
    _set_limits(config.get("limits", {}))
    here = os.path.dirname(os.path.realpath(__file__))
    sys.path[:] = [p for p in sys.path if p and os.path.realpath(p) != here]
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)  # what a submission prints goes nowhere
    sys.setrecursionlimit(config.get("recursion_limit", 3000))
    _install_guards(config.get("blocked", []))
    ns: dict = {"__name__": "__submission__", "__builtins__": builtins}
    exec("import numpy as np", ns)
    send_frame(fd_out, {"status": "ready", "id": 0})
    while True:
        try:
            header, arrays = recv_frame(fd_in)
        except (EOFError, OSError, ValueError):
            os._exit(0)
        op = header.get("op")
        if op == "exec":
            reply, out = _exec(ns, header), {}
        elif op == "call":
            reply, out = _call(ns, header, arrays)
        else:
            os._exit(0)
        reply["id"] = header.get("id")
        try:
            send_frame(fd_out, reply, out)
        except (TypeError, ValueError, MemoryError) as exc:  # e.g. an output json cannot hold
            send_frame(fd_out, {"status": "raised", "type": type(exc).__name__, "bases": [],
                                "message": f"the output could not be sent: {exc}", "where": "",
                                "id": header.get("id")})


if __name__ == "__main__":
    main(sys.argv)
    os._exit(0)
