"""The fork server of derivation children (:mod:`vimcert.proof.forkserver`).

A child it forks is isolated as a fresh interpreter would be (its own session, only its
pipes, the module's folder, the minimal environment, the limits), one child's patches do
not reach the next, and a server that is killed is replaced, with a request it never
answered run in a fresh interpreter: the verdicts stay the honest ones throughout.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import sys
from pathlib import Path

import pytest

from vimcert.proof import audit, isolation
from vimcert.proof.isolation import LIMITS, forget, spawn
from vimcert.proof.loader import load

pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="the fork server is Linux only")

_CLAIM = (
    "from vimcert.proof import Derivation\n"
    'P = Derivation("forked")\nx = P.vector("x")\nT = P.theorem("t")\n'
    'T.start("a", x.T * x)\nT.step("b", "=", {rhs})\n'
)

#: What the module sees of its own process, written beside it.
_PROBE = (
    "import json, os, resource, sys\n"
    "from pathlib import Path\n"
    "def is_open(fd):\n"
    "    try:\n"
    "        os.fstat(fd)\n"
    "    except OSError:\n"
    "        return False\n"
    "    return True\n"
    "fds = [fd for fd in range(1024) if is_open(fd)]\n"
    "facts = {'pid': os.getpid(), 'sid': os.getsid(0), 'cwd': os.getcwd(), 'fds': fds,\n"
    "         'env': sorted(os.environ), 'cpu': resource.getrlimit(resource.RLIMIT_CPU)[0],\n"
    "         'isolated': sys.flags.isolated, 'numpy': 'numpy' in sys.modules,\n"
    "         'mark': hasattr(sys, '_vimcert_mark')}\n"
    "sys._vimcert_mark = True\n"
    "Path(__file__).with_name(Path(__file__).stem + '.json').write_text(json.dumps(facts))\n"
)


def _module(folder: Path, name: str, rhs: str, probe: bool = False) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.py"
    path.write_text((_PROBE if probe else "") + _CLAIM.format(rhs=rhs))
    return path


def _facts(path: Path) -> dict[str, object]:
    facts: dict[str, object] = json.loads(path.with_suffix(".json").read_text())
    return facts


def _server_pid() -> int:
    assert isolation._SERVER, "no fork server started"
    return isolation._SERVER[0][1].pid


def test_a_forked_child_is_isolated_like_a_fresh_interpreter(tmp_path: Path) -> None:
    forget()
    first = _module(tmp_path / "one", "first", "x.T * x", probe=True)
    second = _module(tmp_path / "two", "second", "2 * x.T * x", probe=True)
    assert audit(first).ok  # the true claim verified
    assert not audit(second).ok  # the false one refuted
    server = _server_pid()
    for path in (first, second):
        facts = _facts(path)
        assert facts["pid"] not in (os.getpid(), server)
        assert facts["sid"] == facts["pid"]  # its own session
        assert facts["cwd"] == str(path.parent.resolve())
        assert facts["fds"] == [0, 1, 2, 3]  # stdin, the two pipes, the document's copy
        assert facts["env"] == ["LC_ALL", "PATH"]
        assert facts["cpu"] == LIMITS["cpu"]
        assert facts["isolated"] == 1
        assert facts["numpy"] is False
        assert facts["mark"] is False  # the first module's patch did not reach the second
    assert not hasattr(sys, "_vimcert_mark")
    assert resource.getrlimit(resource.RLIMIT_CPU)[0] != LIMITS["cpu"]  # not set here


def test_a_killed_server_is_replaced_and_the_verdicts_stay_honest(tmp_path: Path) -> None:
    forget()
    assert audit(_module(tmp_path / "a", "warm", "x.T * x")).ok  # a server is running
    os.kill(_server_pid(), signal.SIGKILL)
    isolation._SERVER[0][1].wait()
    # a request sent to the dead server: a fresh interpreter loads the module instead
    dead = isolation._SERVER[0][1]
    good = _module(tmp_path / "b", "good", "x.T * x")
    bad = _module(tmp_path / "c", "bad", "3 * x.T * x")
    assert audit(good).ok
    assert not audit(bad).ok
    assert isolation._SERVER[0][1] is not dead  # and a new server took over
    # a request queued, then the server killed before it forks: the same verdicts
    forget()
    isolation._SERVER[0][1].send_signal(signal.SIGSTOP)
    child = spawn(bad, "bad")
    isolation._SERVER[0][1].kill()
    isolation._SERVER[0][1].wait()
    assert load(str(bad), (bad, child)).derivation.name == "forked"
    assert not audit(bad).ok
    assert audit(good).ok


def test_a_forked_copy_sends_to_the_same_server_and_starts_none(tmp_path: Path) -> None:
    forget()
    assert audit(_module(tmp_path / "a", "warm", "x.T * x")).ok
    server = _server_pid()
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # a report worker, say: the same server, and honest verdicts
        try:
            good = audit(_module(tmp_path / "b", "good", "x.T * x")).ok
            bad = audit(_module(tmp_path / "c", "bad", "3 * x.T * x")).ok
            mine = isolation._SERVER[0][1].pid
            os.write(write, json.dumps([good, bad, mine]).encode())
        finally:
            os._exit(0)
    os.close(write)
    with os.fdopen(read) as answer:
        good, bad, used = json.loads(answer.read())
    os.waitpid(pid, 0)
    assert (good, bad, used) == (True, False, server)
