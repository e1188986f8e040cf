"""Run a derivation module in a child process and read back its document (plain data).

The checking process never executes a derivation module. :func:`spawn` starts a fresh
interpreter (``python -I -B``: no environment variables, no user site, no current
directory on the path, no bytecode written) with no inherited descriptors but its pipes,
its own session, a minimal environment and resource limits (CPU seconds, address space,
file size); :func:`collect` reads at most :data:`~vimcert.proof.decode.MAX_BYTES` of its
output under a wall-clock timeout and returns the JSON value it printed. A child that
exits nonzero, dies, prints garbage or times out is one :class:`DerivationError` line;
what the document *says* is decoded and checked by the caller
(:mod:`vimcert.proof.decode`). Importing this module does not import SymPy, so a caller
can start the child before its own heavy imports.

A child's output is kept in memory for the life of this process (never on disk): loading
the same module again replays the bytes the child printed (its document and its stderr)
instead of starting another interpreter. The key is the SHA-256 of the module's bytes, its
resolved path (the child's working directory), the label, the interpreter and the vimcert
version; only a child that exited 0 with a document is kept, and only when the file still
hashes the same after the child ran. Reuse is sound because what is kept is the untrusted
output itself, and the caller decodes and judges it again on every load: a module that
would print something else on a second run (it reads the clock, a random source or a file
beside it) gets a verdict on one of its own documents, exactly as if that run had come
first. Nothing the child did can reach this process either way; :func:`forget` empties the
memo.

On Linux the children are forked by a fork server (:mod:`vimcert.proof.forkserver`), one per
checking process, started with the same flags, environment and session as a child and
holding only what every child imports (SymPy): each child then costs a fork instead of an
interpreter start and those imports. The child's session, descriptors, folder and limits
are the same; a request the server never answered (it was killed) starts a fresh
interpreter instead, as everywhere else.
"""

from __future__ import annotations

import atexit
import contextlib
import hashlib
import json
import os
import selectors
import signal
import socket
import subprocess
import sys
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vimcert import __version__
from vimcert.errors import DerivationError

__all__ = ["LIMITS", "Child", "apply_limits", "collect", "forget", "spawn"]

#: CPU seconds, address space (bytes), largest file the child may write (bytes), and the
#: wall-clock timeout (seconds): outer guards, far above what a derivation needs.
LIMITS = {"cpu": 120, "memory": 4 << 30, "file": 1 << 20, "wall": 180.0}

_MAX_OUT = 16 * 1024 * 1024
_MAX_ERR = 64 * 1024
_ROOT = str(Path(__file__).resolve().parents[2])
#: How many children's outputs (document and stderr bytes) are kept, least recent dropped.
MEMO_SIZE = 32
_MEMO: OrderedDict[tuple[str, ...], tuple[bytes, bytes]] = OrderedDict()
_BOOT = (
    "import sys; sys.path.insert(0, sys.argv[1]); "
    "from vimcert.proof.child import main; main(sys.argv[2], sys.argv[3])"
)
#: The fork server's boot line: :func:`vimcert.proof.forkserver.serve` returns only in a
#: child, which then runs the same ``main`` as :data:`_BOOT`.
_SERVE = (
    "import sys; sys.path.insert(0, sys.argv[1]); "
    "from vimcert.proof.forkserver import serve; job = serve(int(sys.argv[2])); "
    "from vimcert.proof.child import main; main(*job)"
)
#: The process that imported this module: only it starts a fork server (a forked copy may
#: end by ``os._exit``, without waiting for a server of its own).
_HOME = os.getpid()
#: This process's fork server: (owning pid, its process, this end of its socket).
_SERVER: list[tuple[int, subprocess.Popen[bytes], socket.socket]] = []


def apply_limits() -> None:
    """Set :data:`LIMITS` on this process (a child, between fork and exec or the module)."""
    import resource

    for what, value in (
        (resource.RLIMIT_CPU, LIMITS["cpu"]),
        (resource.RLIMIT_AS, LIMITS["memory"]),
        (resource.RLIMIT_FSIZE, LIMITS["file"]),
        (resource.RLIMIT_CORE, 0),
    ):
        _, hard = resource.getrlimit(what)
        cap = int(value) if hard == resource.RLIM_INFINITY else min(int(value), hard)
        resource.setrlimit(what, (cap, cap))


def _env() -> dict[str, str]:
    """The children's whole environment."""
    return {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "LC_ALL": "C.UTF-8"}


class _Forked:
    """A child forked by the fork server, with the part of ``Popen``'s interface
    :func:`collect` uses; its pid and exit code arrive on its status socket."""

    def __init__(self, status: socket.socket, stdout: int, stderr: int) -> None:
        self.status = status
        self.stdout = open(stdout, "rb", buffering=0)  # noqa: SIM115 (closed by collect)
        self.stderr = open(stderr, "rb", buffering=0)  # noqa: SIM115
        self.pid: int | None = None
        self.returncode: int | None = None
        self._lines: list[int] = []
        self._buf = b""
        self._closed = False

    def _read(self, timeout: float | None) -> None:
        """Read what the status socket has within ``timeout`` (None: until it ends)."""
        if self._closed:
            return
        self.status.settimeout(timeout)
        try:
            chunk = self.status.recv(256)
        except (TimeoutError, BlockingIOError):
            return
        except OSError:
            chunk = b""
        if not chunk:
            self._closed = True
            self.status.close()
        self._buf += chunk
        *done, self._buf = self._buf.split(b"\n")
        self._lines += [int(line) for line in done if line.strip().lstrip(b"-").isdigit()]
        if self.pid is None and self._lines:
            self.pid = self._lines[0]
        if self.returncode is None and len(self._lines) > 1:
            self.returncode = self._lines[1]
        elif self._closed and self.returncode is None and self.pid is not None:
            self.returncode = -signal.SIGKILL  # its waiter ended without a code

    def started(self, deadline: float) -> bool:
        """Wait (until ``deadline``) for the child's pid; False when the server never forked it."""
        while self.pid is None and not self._closed and time.monotonic() < deadline:
            self._read(min(1.0, max(0.01, deadline - time.monotonic())))
        return self.pid is not None

    def poll(self) -> int | None:
        self._read(0)
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        end = None if timeout is None else time.monotonic() + timeout
        while self.returncode is None and not self._closed:
            left = None if end is None else end - time.monotonic()
            if left is not None and left <= 0:
                raise subprocess.TimeoutExpired("derivation child", timeout or 0.0)
            self._read(left)
        return self.returncode if self.returncode is not None else -signal.SIGKILL

    def close(self) -> None:
        """Drop the status socket and the pipes (a child that never started)."""
        self.stdout.close()
        self.stderr.close()
        if not self._closed:
            self._closed = True
            self.status.close()


def _server() -> socket.socket | None:
    """This process's fork server's socket, started on first use (None: not on this system)."""
    if sys.platform != "linux" or not hasattr(socket, "send_fds"):
        return None
    if _SERVER:
        owner, proc, sock = _SERVER[0]
        if owner != os.getpid():
            # A forked copy of the owner (a report worker) sends to the same server: a
            # request is one message and is answered on its own socket. It starts none.
            return sock
        if proc.poll() is None:
            return sock
        sock.close()  # it ended (it was killed): a new one
        _SERVER.clear()
    if os.getpid() != _HOME:
        return None  # a forked copy without a server: fresh interpreters, as they exit early
    mine, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    try:
        proc = subprocess.Popen(
            [sys.executable, "-I", "-B", "-c", _SERVE, _ROOT, str(theirs.fileno())],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            pass_fds=(theirs.fileno(),),
            start_new_session=True,
            env=_env(),
            cwd=_ROOT,
        )
    except OSError:
        mine.close()
        return None
    finally:
        theirs.close()
    _SERVER.append((os.getpid(), proc, mine))
    if len(_SERVER) == 1 and not _STOP_REGISTERED:
        _STOP_REGISTERED.append(True)
        atexit.register(_stop_server)
    return mine


_STOP_REGISTERED: list[bool] = []


def _stop_server() -> None:
    """At exit: close the server's socket and wait for it (so its CPU time is counted here)."""
    if _SERVER and _SERVER[0][0] == os.getpid():
        _, proc, sock = _SERVER.pop()
        sock.close()
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=10.0)


def _fork(path: Path, label: str) -> _Forked | None:
    """Ask the fork server for a child loading ``path`` (None: no server here)."""
    sock = _server()
    if sock is None:
        return None
    out_r, out_w = os.pipe()
    err_r, err_w = os.pipe()
    status, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
    request = json.dumps([str(path.resolve()), label]).encode("utf-8")
    try:
        socket.send_fds(sock, [request], [out_w, err_w, theirs.fileno()])
    except OSError:
        for fd in (out_r, err_r):
            os.close(fd)
        status.close()
        return None
    finally:
        os.close(out_w)
        os.close(err_w)
        theirs.close()
    return _Forked(status, out_r, err_r)


@dataclass
class Child:
    """A running derivation child (or one replayed from the memo) and what it is loading.

    ``proc`` is None when ``replay`` holds the stdout and stderr bytes of an earlier child
    of the same module; ``key`` is the memo key the file had when the child started.
    """

    label: str
    path: Path
    proc: subprocess.Popen[bytes] | _Forked | None
    started: float = field(default_factory=time.monotonic)
    key: tuple[str, ...] | None = None
    replay: tuple[bytes, bytes] | None = None


def _memo_key(path: Path, label: str) -> tuple[str, ...] | None:
    """What a child's output depends on that this process can see (module docstring)."""
    try:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None  # the child reports the unreadable file itself
    return (digest, str(path.resolve()), label, sys.executable, __version__)


def forget() -> None:
    """Drop every kept child output, so the next load of each module starts a child."""
    _MEMO.clear()


def spawn(path: Path, label: str) -> Child:
    """Start the child that loads the derivation module at ``path`` (or replay its output)."""
    key = _memo_key(path, label)
    if key is not None and key in _MEMO:
        _MEMO.move_to_end(key)
        return Child(label, path, None, key=key, replay=_MEMO[key])
    return Child(label, path, _fork(path, label) or _interpreter(path, label), key=key)


def _interpreter(path: Path, label: str) -> subprocess.Popen[bytes]:
    """The child as a fresh interpreter."""
    return subprocess.Popen(
        [sys.executable, "-I", "-B", "-c", _BOOT, _ROOT, str(path.resolve()), label],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        close_fds=True,
        start_new_session=True,
        preexec_fn=apply_limits,
        env=_env(),
        cwd=str(path.resolve().parent),
    )


def _kill(proc: subprocess.Popen[bytes] | _Forked) -> None:
    if proc.pid is not None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signal.SIGKILL)
        if isinstance(proc, _Forked) and proc.poll() is None:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(proc.pid, signal.SIGKILL)  # forked, not yet in its own session
    proc.wait()


def collect(child: Child) -> Any:
    """The JSON value the child printed; its stderr is relayed to this process's stderr.

    Raises
    ------
    DerivationError
        When the child times out, exits nonzero or by a signal, prints more than the limit
        or something that is not one JSON value, or reports an error loading the module.
    """
    if child.replay is not None:
        return _document(child.label, *child.replay)
    proc, label = child.proc, child.label
    if isinstance(proc, _Forked) and not proc.started(child.started + LIMITS["wall"]):
        proc.close()  # the server ended before it forked this child
        proc = child.proc = _interpreter(child.path, label)
    assert proc is not None and proc.stdout is not None and proc.stderr is not None
    out, err = bytearray(), bytearray()
    sel = selectors.DefaultSelector()
    sel.register(proc.stdout, selectors.EVENT_READ, out)
    sel.register(proc.stderr, selectors.EVENT_READ, err)
    deadline = child.started + LIMITS["wall"]
    problem: str | None = None
    code: int | None = None
    try:
        while sel.get_map():
            left = deadline - time.monotonic()
            if left <= 0:
                problem = f"its process did not finish within {LIMITS['wall']:.0f} s"
                break
            for key, _ in sel.select(timeout=min(left, 1.0)):
                chunk = os.read(key.fd, 65536)
                if not chunk:
                    sel.unregister(key.fileobj)
                    continue
                buf = key.data
                if buf is err:
                    err += chunk[: max(0, _MAX_ERR - len(err))]
                else:
                    out += chunk
                    if len(out) > _MAX_OUT:
                        problem = f"its process printed more than {_MAX_OUT} bytes"
                        break
            if problem:
                break
            if proc.poll() is not None and not sel.select(timeout=0):
                break  # exited; a grandchild holding the pipes open is not waited for
        if problem is None:
            code = proc.wait(timeout=max(0.1, deadline - time.monotonic()))
    except subprocess.TimeoutExpired:
        problem = f"its process did not finish within {LIMITS['wall']:.0f} s"
    finally:
        sel.close()
        _kill(proc)  # the whole session: nothing the module started outlives the load
        proc.stdout.close()
        proc.stderr.close()
    if problem or code != 0:
        _relay(bytes(err))
    if problem:
        raise DerivationError(label, problem)
    if code is None or code != 0:
        how = f"was killed by signal {-code}" if code and code < 0 else f"exited with code {code}"
        raise DerivationError(label, f"its loading process {how}; a derivation may only declare")
    value = _document(label, bytes(out), bytes(err))
    if child.key is not None and _memo_key(child.path, label) == child.key:
        _MEMO[child.key] = (bytes(out), bytes(err))  # only a document, and an unchanged file
        while len(_MEMO) > MEMO_SIZE:
            _MEMO.popitem(last=False)
    return value


def _relay(err: bytes) -> None:
    """Copy what the child wrote on stderr to this process's stderr."""
    if err:
        sys.stderr.write(err.decode("utf-8", "replace"))
        sys.stderr.flush()


def _document(label: str, out: bytes, err: bytes) -> Any:
    """The JSON value in ``out``, a successful child's stdout (its ``err`` relayed first).

    Raises
    ------
    DerivationError
        When ``out`` is empty, is not one JSON value, or is the child's error record.
    """
    from vimcert.proof.decode import parse_document

    _relay(err)
    if not out.strip():
        raise DerivationError(label, "its loading process sent no document")
    value = parse_document(out, label)
    if type(value) is dict and set(value) == {"error"} and type(value["error"]) is str:
        raise DerivationError(label, " ".join(value["error"].split())[:500])
    return value
