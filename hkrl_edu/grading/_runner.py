"""The grader's side of the sandbox: start it, send it cells and calls, survive whatever it does.

:class:`Sandbox` is one student process (:mod:`hkrl_edu.grading._sandbox`) reached through two
pipes; every reply has a deadline, and a process that overruns it, dies or answers nonsense is
killed.  :class:`Submission` holds a submission's cells and keeps a sandbox alive for them: after a
timeout or a crash it starts a fresh one and re-runs the cells (except a cell whose own top-level
code hung or crashed), so that the rest of the grading goes on.

The grader never reads a file the student's process could write: outputs come back on the pipe as
arrays, and comparisons happen in the grader's process (:mod:`hkrl_edu.grading.check`).
"""

from __future__ import annotations

import itertools
import json
import os
import select
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from hkrl_edu.grading import _sandbox

PACKAGE_DIR = Path(__file__).resolve().parent.parent
SANDBOX_SCRIPT = Path(_sandbox.__file__).resolve()
#: Seconds a new sandbox may take to start (python + numpy) before its first request.
STARTUP_ALLOWANCE = 60.0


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
    env = dict(os.environ)
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env[var] = "1"
    env["MPLBACKEND"] = "Agg"
    env.pop("PYTHONSTARTUP", None)
    return env


class Sandbox:
    """One student process.  ``blocked``: folders (and files) the submission may not read."""

    def __init__(self, blocked=(), workdir=None):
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

    def _start(self) -> None:
        to_child_r, to_child_w = os.pipe()
        from_child_r, from_child_w = os.pipe()
        cwd = Path(tempfile.mkdtemp(prefix="cwd-", dir=self.workdir))
        self._stderr = tempfile.TemporaryFile(dir=self.workdir)
        config = json.dumps({"blocked": self.blocked})
        self.proc = subprocess.Popen(
            [sys.executable, str(SANDBOX_SCRIPT), str(to_child_r), str(from_child_w), config],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=self._stderr,
            pass_fds=(to_child_r, from_child_w), cwd=str(cwd), env=_env(),
            start_new_session=True,
        )
        os.close(to_child_r)
        os.close(from_child_w)
        self._w, self._r = to_child_w, from_child_r
        try:  # python and numpy start, the guards go up: then the limits are the items' own
            reply, _ = self._read_frame(time.monotonic() + STARTUP_ALLOWANCE)
            if reply.get("status") != "ready":
                raise ValueError(f"an unexpected first reply {reply!r}")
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
        except (EOFError, OSError, ValueError) as exc:
            code = self.kill()
            raise SandboxDied(Outcome("crashed", message=self._crash_message(code, exc))) from None
        return reply, out

    def exec_cell(self, code: str, filename: str, timeout: float) -> Outcome:
        reply, _ = self.request({"op": "exec", "code": code, "filename": filename}, None, timeout)
        return _outcome(reply, {})

    def call(self, name: str, args: tuple, kwargs: dict, timeout: float) -> Outcome:
        arrays: dict = {}
        header = {"op": "call", "name": name, "args": _sandbox.encode(tuple(args), arrays),
                  "kwargs": _sandbox.encode(dict(kwargs), arrays)}
        reply, out = self.request(header, arrays, timeout)
        return _outcome(reply, out)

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
        n_head, n_body = _sandbox._PREFIX.unpack(self._read_exact(_sandbox._PREFIX.size, deadline))
        if n_head + n_body > _sandbox.MAX_FRAME:
            raise ValueError(f"a reply of {n_head + n_body} bytes is too large")
        head = self._read_exact(n_head, deadline)
        return _sandbox.unpack_body(head, self._read_exact(n_body, deadline))

    # -- ending ----------------------------------------------------------------------------------

    def _crash_message(self, code, exc) -> str:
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

    def kill(self):
        """Kill the process (and its group); return its exit code."""
        if self.proc is None:
            return None
        proc, self.proc = self.proc, None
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


def _outcome(reply: dict, arrays: dict) -> Outcome:
    status = str(reply.get("status", "crashed"))
    if status == "ok":
        value = _sandbox.decode(reply["value"], arrays) if "value" in reply else None
        return Outcome("ok", value=value)
    if status == "raised":
        return Outcome("raised", exc_type=str(reply.get("type", "Exception")),
                       bases=tuple(map(str, reply.get("bases", ()))),
                       message=str(reply.get("message", "")), where=str(reply.get("where", "")))
    if status == "syntax":
        return Outcome("syntax", line=int(reply.get("line") or 0),
                       message=str(reply.get("message", "")))
    if status == "missing":
        return Outcome("missing", exc_type=str(reply.get("type", "missing")))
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

    def __init__(self, cells, *, timeout: float, blocked=()):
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
            box = Sandbox(self.blocked, workdir=self._tmp.name)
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
