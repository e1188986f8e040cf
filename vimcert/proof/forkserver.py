"""The fork server of derivation children: one interpreter that has imported what every
child imports (SymPy and the declaring classes) forks a child per derivation module.

Started by :mod:`vimcert.proof.isolation` as ``python -I -B`` with the children's minimal
environment, its own session and no descriptors but its socket. It never runs a
derivation module: it reads one request at a time (the module's path and label, with the
child's stdout and stderr pipes and a status socket passed as descriptors) and forks a
*waiter*, which forks the child and reports on the status socket the child's pid, then its
exit code. The child starts its own session, keeps only descriptors 0 (``/dev/null``), 1
and 2 (the pipes), moves to the module's folder, takes the resource limits
(:func:`vimcert.proof.isolation.apply_limits`) and returns from :func:`serve`, so the
boot line runs :func:`vimcert.proof.child.main` in it and the interpreter then ends as a
fresh one would (threads joined, ``atexit`` run). So a child is what a fresh interpreter
would be after the same imports, without paying for them again: a module's patches reach
only its own child, never the server, another child, or the checking process.

The server ends when the checking process closes its end of the socket (or exits).
"""

from __future__ import annotations

import importlib
import json
import os
import socket
import time
from pathlib import Path

__all__ = ["PRELOAD", "serve"]

#: What the server imports once (what :func:`vimcert.proof.child.main` imports).
PRELOAD = (
    "vimcert.proof.child",
    "vimcert.proof.declarations",
    "vimcert.proof.document",
    "vimcert.proof.revalidate",
)

_MAX_REQUEST = 1 << 16
#: How long the server waits for running children once the checking process has gone [s].
_LAST_WAIT_S = 5.0


def serve(fd: int) -> tuple[str, str]:
    """Fork a child per request read from socket ``fd``; return only in a child.

    Returns
    -------
    tuple of str
        The module's path and label, for :func:`vimcert.proof.child.main` in the child.
    """
    for name in PRELOAD:
        importlib.import_module(name)
    sock = socket.socket(fileno=fd)
    while True:
        try:
            data, fds, _, _ = socket.recv_fds(sock, _MAX_REQUEST, 3)
        except OSError:
            data, fds = b"", []
        if not data:
            _reap(_LAST_WAIT_S)  # the checking process closed its end
            os._exit(0)
        if len(fds) != 3:
            for passed in fds:
                os.close(passed)
            continue
        if os.fork() == 0:
            sock.close()
            return _waiter(data, fds)
        for passed in fds:
            os.close(passed)
        _reap(0.0)


def _reap(patience: float) -> None:
    """Wait for the waiters that have ended, and for up to ``patience`` seconds for the rest.

    Reaped, not ignored, so the children's CPU time is counted in this process's children
    and, once the checking process waits for this one, in its own (what ``time`` reports).
    """
    end = time.monotonic() + patience
    while True:
        try:
            pid, _ = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            return
        if pid == 0:
            if time.monotonic() >= end:
                return
            time.sleep(0.01)


def _waiter(data: bytes, fds: list[int]) -> tuple[str, str]:
    """Fork the child, report its pid and exit code on the status socket; return in the child."""
    out, err, status = fds
    try:
        path, label = (str(v) for v in json.loads(data))
        pid = os.fork()
        if pid == 0:
            return _child(path, label, out, err)
        os.close(out)
        os.close(err)
        os.write(status, f"{pid}\n".encode())
        _, how = os.waitpid(pid, 0)
        os.write(status, f"{os.waitstatus_to_exitcode(how)}\n".encode())
    except BaseException:  # the status socket's end tells the checking process
        pass
    os._exit(0)


def _child(path: str, label: str, out: int, err: int) -> tuple[str, str]:
    """Make this process the child's: session, descriptors, folder, limits."""
    from vimcert.proof.isolation import apply_limits

    os.setsid()
    null = os.open(os.devnull, os.O_RDONLY)
    os.dup2(null, 0)
    os.dup2(out, 1)
    os.dup2(err, 2)
    os.closerange(3, os.sysconf("SC_OPEN_MAX") if hasattr(os, "sysconf") else 65536)
    os.chdir(Path(path).parent)
    apply_limits()
    return path, label
