"""The grader's side of the sandbox: start it, send it cells and calls, survive whatever it does.

:class:`Sandbox` is one student process (:mod:`hkrl_edu.grading._sandbox`) reached through two
pipes; every reply has a deadline and is checked for size and shape before it is parsed, and a
process that overruns the deadline, dies or answers nonsense is killed.  :class:`Submission` holds
a submission's cells and keeps a sandbox alive for them: after a timeout or a crash it starts a
fresh one and re-runs the cells (except a cell whose own top-level code hung or crashed), so that
the rest of the grading goes on.

Isolation (``isolation=``):

``"bwrap"``
    The student's process runs under bubblewrap: new user, pid, network, IPC, UTS and cgroup
    namespaces (``/proc`` shows no parent), uid and gid 65534, ``--die-with-parent``, a new
    session, an environment holding only what numpy needs, and a read-only view of the file system
    that holds the Python runtime's standard library, numpy and the sandbox script only (every
    ``site-packages`` and ``dist-packages`` of the runtime is hidden, the grader's environment,
    ``hkrl_edu``, the notebooks and the teacher's folders are not there); a private tmpfs ``/tmp``
    is its only writable place; a seccomp filter refuses new processes (:func:`seccomp_program`).
    The script then sets rlimits on CPU time, address space, file size and processes before any
    submitted code runs.  :func:`bwrap_status` says whether
    bubblewrap can start here.
``"guards"``
    A plain child process with the Python-level guards of :mod:`~hkrl_edu.grading._sandbox` only
    (and the same rlimits): a student who undoes the guards from inside can reach the machine.
    The grader uses it only when asked explicitly (``--python-guards-only``), and says so in the
    gradebook and the report.
``"auto"``
    ``"bwrap"`` when it can start, else ``"guards"``: a student's own :func:`check` in a notebook,
    where nothing is at stake.

The grader never reads a file the student's process could write: outputs come back on the pipe as
arrays, and comparisons happen in the grader's process (:mod:`hkrl_edu.grading.check`).  Nothing
of the grader's (expected values, the course secret, the reference notebooks) is sent to it.
"""

from __future__ import annotations

import functools
import glob
import itertools
import json
import os
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hkrl_edu.grading import _sandbox
from hkrl_edu.grading._seccomp import seccomp_program

PACKAGE_DIR = Path(__file__).resolve().parent.parent
SANDBOX_SCRIPT = Path(_sandbox.__file__).resolve()
#: Seconds a new sandbox may take to start (python + numpy) before its first request.
STARTUP_ALLOWANCE = 60.0

ISOLATIONS = ("bwrap", "guards", "auto")
#: How each isolation is named in reports and gradebooks.
ISOLATION_NAMES = {"bwrap": "bubblewrap", "guards": "python guards only"}
#: Resource limits of the student's process (``_sandbox._set_limits``): CPU seconds, bytes of
#: address space, bytes per file written, processes of its user.
LIMITS = {"cpu": 900, "address_space": 4 * 2**30, "file_size": 64 * 2**20, "processes": 64,
          "core": 0}
#: Size of the private ``/tmp`` under bubblewrap (bytes).
TMP_SIZE = 64 * 2**20
#: Where the sandbox script and numpy are inside the bubblewrap view.
BOX_DIR = "/opt/hkrl-sandbox"
INSTALL_HINT = (
    "install bubblewrap (Debian/Ubuntu: sudo apt-get install bubblewrap; Fedora: sudo dnf install "
    "bubblewrap; Arch: sudo pacman -S bubblewrap). It needs Linux with unprivileged user "
    "namespaces: on macOS or Windows, or in a container without them, grade in a Linux virtual "
    "machine. To grade with Python-level guards only (a student can undo them), pass "
    "--python-guards-only (grade(..., isolation='guards')): the gradebook and the report say so.")


class IsolationUnavailable(ValueError):
    """Bubblewrap is missing or cannot start here; the message says how to install it."""


@dataclass
class Outcome:
    """What one request gave.

    ``status``: ``ok`` (``value`` holds the decoded result), ``raised`` (``exc_type``, ``bases``,
    ``message``, ``where``), ``syntax`` (``line``, ``message``), ``missing`` (no such function),
    ``timeout`` or ``crashed`` (``message`` has the exit code and the end of stderr).
    """

    status: str
    value: object = None
    exc_type: str = ""
    bases: tuple = ()
    message: str = ""
    where: str = ""
    line: int = 0

    def is_a(self, name: str) -> bool:
        return self.status == "raised" and name in (self.exc_type, *self.bases)


class SandboxDied(Exception):
    """The sandbox timed out or crashed; the :class:`Outcome` says which."""

    def __init__(self, outcome: Outcome):
        super().__init__(outcome.message)
        self.outcome = outcome


def _env() -> dict:
    """The student's whole environment: nothing of the grader's (no secret, no paths)."""
    return {"PATH": "/usr/bin:/bin", "LANG": "C.UTF-8", "OPENBLAS_NUM_THREADS": "1",
            "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg",
            "PYTHONHASHSEED": "0", "PYTHONDONTWRITEBYTECODE": "1"}


def _interpreter() -> str:
    """The base interpreter (not a virtual environment's, whose site-packages hold the grader)."""
    return os.path.realpath(getattr(sys, "_base_executable", None) or sys.executable)


def _numpy_dirs() -> list[Path]:
    """numpy's package folder and, if there, the folder of its bundled libraries."""
    pkg = Path(np.__file__).resolve().parent
    libs = pkg.parent / "numpy.libs"
    return [pkg] + ([libs] if libs.is_dir() else [])


def _within(path: Path, root: Path) -> bool:
    try:
        path.relative_to(root)
        return True
    except ValueError:
        return False


def bwrap_command(blocked=(), seccomp_fd: int | None = None) -> list[str]:
    """The bubblewrap command line that starts a student's process (before the script's own
    arguments): the runtime read-only, every site-packages hidden, numpy and the script alone in
    ``BOX_DIR``, a private ``/tmp``, new namespaces, uid 65534."""
    bwrap = shutil.which("bwrap")
    if bwrap is None:
        raise IsolationUnavailable(f"bubblewrap (bwrap) is not installed: {INSTALL_HINT}")
    exe = Path(_interpreter())
    prefix = Path(os.path.realpath(sys.base_prefix))
    cmd = [bwrap, "--unshare-all", "--unshare-user", "--uid", "65534", "--gid", "65534",
           "--die-with-parent", "--new-session", "--hostname", "sandbox"]
    if seccomp_fd is not None:
        cmd += ["--seccomp", str(seccomp_fd)]
    roots: list[Path] = []
    for top in ("/usr", "/lib", "/lib64", "/lib32", "/bin", "/sbin"):
        if os.path.islink(top):
            cmd += ["--symlink", os.readlink(top), top]
        elif os.path.isdir(top):
            cmd += ["--ro-bind", top, top]
            roots.append(Path(top))
    for extra in (prefix, exe.parent):
        if not any(_within(extra, r) for r in roots):
            cmd += ["--ro-bind", str(extra), str(extra)]
            roots.append(extra)
    hide = set()
    for r in roots:
        for pat in ("lib/python3*/site-packages", "lib/python3*/dist-packages",
                    "local/lib/python3*/site-packages", "local/lib/python3*/dist-packages",
                    "lib64/python3*/site-packages", "python3*/site-packages",
                    "python3*/dist-packages", "python3/dist-packages",
                    "envs/*/lib/python3*/site-packages", "envs/*/lib/site-packages",
                    "lib/site-packages", "Lib/site-packages"):
            hide.update(Path(p) for p in glob.glob(str(r / pat)))
    for p in (PACKAGE_DIR, Path(sys.prefix), *map(Path, blocked)):
        p = Path(os.path.realpath(p))
        if any(_within(p, r) for r in roots):
            hide.add(p)
    for p in sorted(hide):
        if p.is_dir():
            cmd += ["--tmpfs", str(p)]
        elif p.exists():
            cmd += ["--ro-bind", "/dev/null", str(p)]
    for d in _numpy_dirs():
        cmd += ["--ro-bind", str(d), f"{BOX_DIR}/site/{d.name}"]
    cmd += ["--ro-bind", str(SANDBOX_SCRIPT), f"{BOX_DIR}/_sandbox.py",
            "--proc", "/proc", "--dev", "/dev", "--size", str(TMP_SIZE), "--tmpfs", "/tmp",
            "--remount-ro", "/", "--chdir", "/tmp", "--", str(exe), "-I", "-S", "-B", f"{BOX_DIR}/_sandbox.py"]
    return cmd


@functools.lru_cache(maxsize=1)
def bwrap_status() -> tuple[bool, str]:
    """``(True, "")`` if bubblewrap starts the sandbox's Python with numpy here, else ``(False,
    why)``, the why ending in how to install it (checked once per process)."""
    try:
        cmd = bwrap_command()
    except IsolationUnavailable as exc:
        return False, str(exc)
    cmd = cmd[: cmd.index("-B") + 1] + ["-c", "import sys; sys.path.insert(0, "
                                          f"'{BOX_DIR}/site'); import numpy"]
    try:
        proc = subprocess.run(cmd, env=_env(), stdin=subprocess.DEVNULL, capture_output=True,
                              timeout=STARTUP_ALLOWANCE)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return False, f"bubblewrap (bwrap) cannot start ({exc}): {INSTALL_HINT}"
    if proc.returncode != 0:
        err = proc.stderr.decode("utf-8", "replace").strip().splitlines()
        return False, (f"bubblewrap (bwrap) cannot start here ({err[-1] if err else proc.returncode}"
                       f"): {INSTALL_HINT}")
    return True, ""


def resolve_isolation(isolation: str) -> str:
    """``"bwrap"`` or ``"guards"`` for ``isolation`` (one of :data:`ISOLATIONS`).

    Raises
    ------
    IsolationUnavailable
        For ``"bwrap"`` when bubblewrap is missing or cannot start (with how to install it).
    ValueError
        For an unknown value.
    """
    if isolation not in ISOLATIONS:
        raise ValueError(f"isolation must be one of {ISOLATIONS}, got {isolation!r}")
    if isolation == "guards":
        return "guards"
    ok, why = bwrap_status()
    if ok:
        return "bwrap"
    if isolation == "auto":
        return "guards"
    raise IsolationUnavailable(why)


class Sandbox:
    """One student process.  ``blocked``: folders (and files) the submission may not read;
    ``isolation``: ``"bwrap"`` or ``"guards"`` (see the module's docstring)."""

    def __init__(self, blocked=(), workdir=None, isolation: str = "bwrap"):
        if isolation not in ("bwrap", "guards"):
            raise ValueError(f"isolation must be 'bwrap' or 'guards', got {isolation!r}")
        self.isolation = isolation
        self._own_tmp = None
        if workdir is None:
            self._own_tmp = tempfile.TemporaryDirectory(prefix="hkrl-sandbox-")
            workdir = self._own_tmp.name
        self.workdir = Path(workdir)
        self.blocked = [str(PACKAGE_DIR), *map(str, blocked)]
        self._ids = itertools.count(1)
        self.proc = None
        self._startup_error = ""
        self._start()

    def _command(self, fd_in: int, fd_out: int) -> tuple[list[str], str]:
        """``(argv, cwd)`` of the student's process."""
        if self.isolation == "bwrap":
            config = {"blocked": self.blocked, "path": [f"{BOX_DIR}/site"], "limits": LIMITS}
            return bwrap_command(self.blocked, self._seccomp_fd) + [
                str(fd_in), str(fd_out), json.dumps(config)], str(self.workdir)
        # python guards only: numpy alone on the path, through links in a private folder
        site = Path(tempfile.mkdtemp(prefix="site-", dir=self.workdir))
        for d in _numpy_dirs():
            (site / d.name).symlink_to(d, target_is_directory=True)
        cwd = Path(tempfile.mkdtemp(prefix="cwd-", dir=self.workdir))
        config = {"blocked": self.blocked, "path": [str(site)], "limits": LIMITS}
        return [_interpreter(), "-I", "-S", "-B", str(SANDBOX_SCRIPT), str(fd_in), str(fd_out),
                json.dumps(config)], str(cwd)

    def _start(self) -> None:
        to_child_r, to_child_w = os.pipe()
        from_child_r, from_child_w = os.pipe()
        self._stderr = tempfile.TemporaryFile(dir=self.workdir)
        self._w, self._r = to_child_w, from_child_r
        self._seccomp_fd = None
        program = seccomp_program() if self.isolation == "bwrap" else None
        if program is not None:  # bubblewrap reads the filter from a file descriptor
            with tempfile.TemporaryFile(dir=self.workdir) as fh:
                fh.write(program)
                fh.flush()
                self._seccomp_fd = os.open(f"/proc/self/fd/{fh.fileno()}", os.O_RDONLY)
        fds = (to_child_r, from_child_w) + (() if self._seccomp_fd is None else (self._seccomp_fd,))
        try:
            argv, cwd = self._command(to_child_r, from_child_w)
            self.proc = subprocess.Popen(
                argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=self._stderr,
                pass_fds=fds, cwd=cwd, env=_env(), start_new_session=True,
            )
        except (OSError, ValueError) as exc:
            self.proc = None
            for fd in (to_child_r, from_child_w, to_child_w, from_child_r):
                os.close(fd)
            self._startup_error = f"the sandbox could not be started: {exc}"
            return
        finally:
            if self._seccomp_fd is not None:
                os.close(self._seccomp_fd)
            if self.proc is not None:
                os.close(to_child_r)
                os.close(from_child_w)
        try:  # python and numpy start, the guards go up: then the limits are the items' own
            reply, _ = self._read_frame(time.monotonic() + STARTUP_ALLOWANCE)
            if reply.get("status") != "ready":
                raise ValueError(f"an unexpected first reply {str(reply)[:200]}")
        except (TimeoutError, EOFError, OSError, ValueError) as exc:
            code = self.kill()
            self._startup_error = self._crash_message(code, exc)

    # -- requests --------------------------------------------------------------------------------

    def request(self, header: dict, arrays: dict | None, timeout: float) -> tuple[dict, dict]:
        """Send one request and wait for its reply; :class:`SandboxDied` on timeout or crash."""
        if self.proc is None:
            msg = self._startup_error or "the sandbox is closed"
            raise SandboxDied(Outcome("crashed", message=f"the grader could not start: {msg}"
                                      if self._startup_error else msg))
        rid = next(self._ids)
        deadline = time.monotonic() + timeout
        try:
            frame = _sandbox.pack_frame(dict(header, id=rid), arrays)
            self._write(frame, deadline)
            while True:
                reply, out = self._read_frame(deadline)
                if reply.get("id") == rid:
                    break  # frames a submission wrote itself carry other ids: ignored
        except TimeoutError:
            self.kill()
            raise SandboxDied(Outcome("timeout", message=f"timed out after {timeout:g} s "
                                                          "(an infinite loop?)")) from None
        except EOFError as exc:  # the process ended: let it finish to learn its exit code
            code = self.kill(grace=2.0)
            raise SandboxDied(Outcome("crashed", message=self._crash_message(code, exc))) from None
        except (OSError, ValueError, RecursionError, MemoryError) as exc:
            code = self.kill()
            raise SandboxDied(Outcome("crashed", message=self._crash_message(code, exc))) from None
        return reply, out

    def exec_cell(self, code: str, filename: str, timeout: float) -> Outcome:
        reply, _ = self.request({"op": "exec", "code": code, "filename": filename}, None, timeout)
        return self._checked(reply, {})

    def _checked(self, reply: dict, arrays: dict) -> Outcome:
        """The reply as an :class:`Outcome`; a malformed one kills the process (a crash)."""
        try:
            return _outcome(reply, arrays)
        except (ValueError, TypeError, KeyError, RecursionError, MemoryError) as exc:
            code = self.kill()
            raise SandboxDied(Outcome("crashed", message=self._crash_message(
                code, f"a malformed reply: {str(exc)[:200]}"))) from None

    def call(self, name: str, args: tuple, kwargs: dict, timeout: float) -> Outcome:
        arrays: dict = {}
        header = {"op": "call", "name": name, "args": _sandbox.encode(tuple(args), arrays),
                  "kwargs": _sandbox.encode(dict(kwargs), arrays)}
        reply, out = self.request(header, arrays, timeout)
        return self._checked(reply, out)

    # -- pipes -----------------------------------------------------------------------------------

    def _write(self, data: bytes, deadline: float) -> None:
        view = memoryview(data)
        while view:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError
            _, ready, _ = select.select([], [self._w], [], min(left, 0.5))
            if ready:
                view = view[os.write(self._w, view[: 1 << 16]):]
            elif self.proc.poll() is not None:
                raise EOFError("the sandbox exited")

    def _read_exact(self, n: int, deadline: float) -> bytes:
        chunks, left = [], n
        while left:
            wait = deadline - time.monotonic()
            if wait <= 0:
                raise TimeoutError
            ready, _, _ = select.select([self._r], [], [], min(wait, 0.5))
            if not ready:
                continue
            chunk = os.read(self._r, min(left, 1 << 20))
            if not chunk:
                raise EOFError("the sandbox exited")
            chunks.append(chunk)
            left -= len(chunk)
        return b"".join(chunks)

    def _read_frame(self, deadline: float) -> tuple[dict, dict]:
        """One reply, its size checked before it is read and its shape before it is parsed."""
        n_head, n_body = _sandbox._PREFIX.unpack(self._read_exact(_sandbox._PREFIX.size, deadline))
        lim = _sandbox.REPLY_LIMITS
        if n_head > lim["header"] or n_body > lim["body"]:
            raise ValueError(f"a reply of {n_head} + {n_body} bytes is too large (at most "
                             f"{lim['header']} + {lim['body']})")
        head = self._read_exact(n_head, deadline)
        return _sandbox.unpack_reply(head, self._read_exact(n_body, deadline))

    # -- ending ----------------------------------------------------------------------------------

    def _crash_message(self, code, exc) -> str:
        if self.isolation == "bwrap" and code is not None and 128 < code < 128 + 65:
            code = 128 - code  # bubblewrap's init passes a signal on as 128 + its number
        if code is None or code == 0:
            msg = f"the grading process stopped answering ({exc})"
        elif code < 0:
            try:
                name = signal.Signals(-code).name
            except ValueError:
                name = f"signal {-code}"
            msg = f"the grading process crashed (killed by {name}, exit code {code})"
        else:
            msg = f"the grading process crashed (exit code {code})"
        tail = self._stderr_tail()
        return msg + (f": {tail}" if tail else "")

    def _stderr_tail(self, n: int = 300) -> str:
        try:
            self._stderr.seek(0, os.SEEK_END)
            size = self._stderr.tell()
            self._stderr.seek(max(0, size - n))
            text = self._stderr.read().decode("utf-8", errors="replace").strip()
        except (OSError, ValueError):
            return ""
        return " | ".join(ln for ln in text.splitlines() if ln.strip())[-n:]

    def kill(self, grace: float = 0.0):
        """Kill the process (and its group), after waiting up to ``grace`` seconds for it to end
        by itself; return its exit code."""
        if self.proc is None:
            return None
        proc, self.proc = self.proc, None
        if grace > 0 and proc.poll() is None:
            try:
                proc.wait(timeout=grace)
            except subprocess.TimeoutExpired:
                pass
        if proc.poll() is None:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except OSError:
                proc.kill()
        try:
            code = proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            code = None
        for fd in (self._w, self._r):
            try:
                os.close(fd)
            except OSError:
                pass
        return code

    def close(self) -> None:
        self.kill()
        try:
            self._stderr.close()
        except OSError:
            pass
        if self._own_tmp is not None:
            self._own_tmp.cleanup()
            self._own_tmp = None

    def __del__(self):  # noqa: D105 - best effort; close() is the way
        try:
            self.kill()
        except Exception:  # noqa: BLE001
            pass


def _text(value, n: int = 2000) -> str:
    return str(value)[:n]


def _outcome(reply: dict, arrays: dict) -> Outcome:
    """An :class:`Outcome` from a reply; ``ValueError`` on a reply :mod:`_sandbox` does not send."""
    status = _text(reply.get("status", "crashed"), 40)
    if status == "ok":
        value = _sandbox.decode(reply["value"], arrays) if "value" in reply else None
        return Outcome("ok", value=value)
    if status == "raised":
        bases = reply.get("bases", ())
        if not isinstance(bases, list) or len(bases) > 100:
            raise ValueError("a reply's exception bases must be a short list")
        return Outcome("raised", exc_type=_text(reply.get("type", "Exception"), 200),
                       bases=tuple(_text(b, 200) for b in bases),
                       message=_text(reply.get("message", "")), where=_text(reply.get("where", "")))
    if status == "syntax":
        line = reply.get("line") or 0
        return Outcome("syntax", line=int(line) if isinstance(line, int) else 0,
                       message=_text(reply.get("message", "")))
    if status == "missing":
        return Outcome("missing", exc_type=_text(reply.get("type", "missing"), 200))
    return Outcome("crashed", message=f"an unexpected reply ({status!r})")


@dataclass
class Cell:
    """One unit of submitted code: ``id``, its source, a file name for tracebacks, the labels it
    answers and how to name it in messages (``what``)."""

    id: str
    code: str
    filename: str
    labels: list = field(default_factory=list)
    what: str = "the cell"


class Submission:
    """A submission's cells, run in a sandbox that is restarted after a timeout or a crash.

    ``exec_errors`` maps a cell id to the message of its top-level failure (a syntax error, an
    exception, a timeout or a crash); a cell that hung or crashed is left out of later restarts.
    """

    def __init__(self, cells, *, timeout: float, blocked=(), isolation: str = "bwrap"):
        self.isolation = resolve_isolation(isolation)
        self.cells = list(cells)
        self.timeout = float(timeout)
        self.blocked = list(blocked)
        self.exec_errors: dict[str, str] = {}
        self.exec_kind: dict[str, str] = {}
        self._skip: set[str] = set()
        self._tmp = tempfile.TemporaryDirectory(prefix="hkrl-grade-")
        self.blocked.append(self._tmp.name)
        self._box: Sandbox | None = None

    def _sandbox(self) -> Sandbox:
        if self._box is not None and self._box.proc is not None:
            return self._box
        while True:
            box = Sandbox(self.blocked, workdir=self._tmp.name, isolation=self.isolation)
            try:
                for cell in self.cells:
                    if cell.id not in self._skip:
                        self._run_cell(box, cell)
                self._box = box
                return box
            except SandboxDied as died:
                self._skip.add(self._current)
                self._record(self._current, died.outcome.status, died.outcome.message)
                box.close()

    def _run_cell(self, box: Sandbox, cell: Cell) -> None:
        self._current = cell.id
        out = box.exec_cell(cell.code, cell.filename, self.timeout)
        if out.status == "syntax":
            self._record(cell.id, "syntax",
                         f"syntax error at line {out.line} of {cell.what}: {out.message}")
        elif out.status == "raised":
            self._record(cell.id, "runtime",
                         f"{cell.what} raised {out.exc_type}: {out.message}{out.where}")

    def _record(self, cid: str, kind: str, message: str) -> None:
        if cid not in self.exec_errors:
            cell = next(c for c in self.cells if c.id == cid)
            if kind in ("timeout", "crashed"):
                message = f"{cell.what}: {message}"
            self.exec_errors[cid], self.exec_kind[cid] = message, kind

    def call(self, name: str, args: tuple, kwargs: dict, timeout: float | None = None) -> Outcome:
        """Call ``name`` on the inputs; a timeout or crash is an :class:`Outcome`, not an error."""
        box = self._sandbox()
        try:
            return box.call(name, args, kwargs, self.timeout if timeout is None else timeout)
        except SandboxDied as died:
            box.close()
            self._box = None
            return died.outcome

    def errors_for(self, label: str) -> list[str]:
        """Top-level errors of the cells that answer ``label``."""
        self._sandbox()
        return [self.exec_errors[c.id] for c in self.cells
                if label in c.labels and c.id in self.exec_errors]

    def close(self) -> None:
        if self._box is not None:
            self._box.close()
            self._box = None
        self._tmp.cleanup()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
