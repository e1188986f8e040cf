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
"""

from __future__ import annotations

import contextlib
import os
import selectors
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vimcert.errors import DerivationError

__all__ = ["LIMITS", "Child", "collect", "spawn"]

#: CPU seconds, address space (bytes), largest file the child may write (bytes), and the
#: wall-clock timeout (seconds): outer guards, far above what a derivation needs.
LIMITS = {"cpu": 120, "memory": 4 << 30, "file": 1 << 20, "wall": 180.0}

_MAX_OUT = 16 * 1024 * 1024
_MAX_ERR = 64 * 1024
_ROOT = str(Path(__file__).resolve().parents[2])
_BOOT = (
    "import sys; sys.path.insert(0, sys.argv[1]); "
    "from vimcert.proof.child import main; main(sys.argv[2], sys.argv[3])"
)


def _limits() -> None:  # runs in the child between fork and exec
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


@dataclass
class Child:
    """A running derivation child and what it is loading."""

    label: str
    path: Path
    proc: subprocess.Popen[bytes]
    started: float = field(default_factory=time.monotonic)


def spawn(path: Path, label: str) -> Child:
    """Start the child that loads the derivation module at ``path``."""
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "LC_ALL": "C.UTF-8"}
    proc = subprocess.Popen(
        [sys.executable, "-I", "-B", "-c", _BOOT, _ROOT, str(path.resolve()), label],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        close_fds=True,
        start_new_session=True,
        preexec_fn=_limits,
        env=env,
        cwd=str(path.resolve().parent),
    )
    return Child(label, path, proc)


def _kill(proc: subprocess.Popen[bytes]) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


def collect(child: Child) -> Any:
    """The JSON value the child printed; its stderr is relayed to this process's stderr.

    Raises
    ------
    DerivationError
        When the child times out, exits nonzero or by a signal, prints more than the limit
        or something that is not one JSON value, or reports an error loading the module.
    """
    from vimcert.proof.decode import parse_document

    proc, label = child.proc, child.label
    assert proc.stdout is not None and proc.stderr is not None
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
    if err:
        sys.stderr.write(err.decode("utf-8", "replace"))
        sys.stderr.flush()
    if problem:
        raise DerivationError(label, problem)
    if code is None or code != 0:
        how = f"was killed by signal {-code}" if code and code < 0 else f"exited with code {code}"
        raise DerivationError(label, f"its loading process {how}; a derivation may only declare")
    if not out.strip():
        raise DerivationError(label, "its loading process sent no document")
    value = parse_document(bytes(out), label)
    if type(value) is dict and set(value) == {"error"} and type(value["error"]) is str:
        raise DerivationError(label, " ".join(value["error"].split())[:500])
    return value
