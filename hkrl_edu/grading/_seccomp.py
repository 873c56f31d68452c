"""The seccomp filter of the grading sandbox: a student's process may start threads, not processes.

A classic-BPF program for bubblewrap's ``--seccomp FD``, built by hand (no libseccomp): it allows
every system call except ``fork``, ``vfork`` and ``clone`` without ``CLONE_THREAD`` (refused with
EPERM) and ``clone3`` (ENOSYS, so that a thread library falls back to ``clone``).
"""

from __future__ import annotations

#: ``machine -> (AUDIT_ARCH, clone, clone3, [fork-like syscalls], reject x32 numbers)``.
_SYSCALLS = {"x86_64": (0xC000003E, 56, 435, [57, 58], True),
             "aarch64": (0xC00000B7, 220, 435, [], False)}


def seccomp_program(machine: str | None = None) -> bytes | None:
    """A classic-BPF seccomp filter that refuses new processes (``fork``, ``vfork``, ``clone``
    without ``CLONE_THREAD``; ``clone3`` answers ENOSYS, so that threads fall back to ``clone``)
    and allows everything else: the process limit holds even where ``RLIMIT_NPROC`` does not
    (a grader running as root).  ``None`` on a machine it does not know."""
    import platform
    import struct

    spec = _SYSCALLS.get(machine or platform.machine())
    if spec is None:
        return None
    arch, clone, clone3, forks, x32 = spec
    ld, jeq, jge, and_, ret = 0x20, 0x15, 0x35, 0x54, 0x06
    allow, eperm, enosys = 0x7FFF0000, 0x00050000 | 1, 0x00050000 | 38
    body: list[tuple] = []  # (code, jt, jf, k), jumps to labels resolved below
    body.append((ld, 0, 0, 4))
    body.append((jeq, 0, "ALLOW", arch))
    body.append((ld, 0, 0, 0))
    if x32:
        body.append((jge, "DENY", 0, 0x40000000))
    for nr in forks:
        body.append((jeq, "DENY", 0, nr))
    body.append((jeq, "NOSYS", 0, clone3))
    body.append((jeq, 0, "ALLOW", clone))
    body.append((ld, 0, 0, 16))  # args[0], its low 32 bits (little-endian)
    body.append((and_, 0, 0, 0x00010000))  # CLONE_THREAD
    body.append((jeq, "ALLOW", "DENY", 0x00010000))
    labels = {"ALLOW": len(body), "DENY": len(body) + 1, "NOSYS": len(body) + 2}
    body += [(ret, 0, 0, allow), (ret, 0, 0, eperm), (ret, 0, 0, enosys)]
    out = b""
    for pc, (code, jt, jf, k) in enumerate(body):
        jt = labels[jt] - pc - 1 if isinstance(jt, str) else jt
        jf = labels[jf] - pc - 1 if isinstance(jf, str) else jf
        out += struct.pack("<HBBI", code, jt, jf, k)
    return out
