"""`vimcert derive` against a derivation module that does more than raise an Exception.

``vimcert derive --json`` must print exactly one JSON document and exit 2 for a module
that fails, 0 or 1 by the verdicts otherwise, whatever the module does: raise
``GeneratorExit`` or a bare ``BaseException``, print from an ``atexit`` handler after the
command ends, or leave a thread running that swaps a kernel function for the audit and
restores it before the integrity check (``x^T x = 2 x^T x`` would read as verified). The
module runs in a child process whose only output is its document: what it leaves running
there (a thread, a signal handler, a trace or profile function, a garbage-collector
callback, a finaliser) never runs where the verdict is decided.

The command itself runs in this process (``run_inproc``): the process that matters is the
module's child, which ``derive`` starts either way. One true and one false variant of each
behaviour run by default; the rest of the hostile tails are the ``slow`` twins.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.conftest import CliResult, run_inproc

_HEAD = (
    "import sympy as sp\nfrom vimcert.proof import Derivation\n"
    'P = Derivation("rt5")\nx = P.vector("x")\nT = P.theorem("t")\n'
    'T.start("a", x.T * x)\nT.step("b", "=", {rhs})\n'
)


def _derive(
    capfd: pytest.CaptureFixture[str], tmp: Path, tail: str, rhs: str = "x.T * x"
) -> CliResult:
    f = tmp / "d.py"
    f.write_text(_HEAD.format(rhs=rhs) + tail + "\n")
    return run_inproc(capfd, "derive", str(f), "--json")


@pytest.mark.parametrize(
    "tail",
    ["raise GeneratorExit", 'raise BaseException("x")', "raise ValueError('v')"],
)
def test_a_module_raising_anything_is_exit_2_one_document(
    capfd: pytest.CaptureFixture[str], tmp_path: Path, tail: str
) -> None:
    r = _derive(capfd, tmp_path, tail)
    assert r.code == 2, r.stderr
    doc = json.loads(r.stdout)
    assert "error while loading" in doc["error"]["message"]
    assert "Traceback" not in r.stderr


_LATE = 'import atexit\natexit.register(lambda: print("bye"))'
_DURING = 'print("during")'


@pytest.mark.parametrize(
    ("tail", "rhs", "code"), [(_LATE, "x.T * x", 0), (_DURING, "2 * x.T * x", 1)]
)
def test_late_prints_leave_one_document(
    capfd: pytest.CaptureFixture[str], tmp_path: Path, tail: str, rhs: str, code: int
) -> None:
    r = _derive(capfd, tmp_path, tail, rhs)
    assert r.code == code, r.stderr
    doc = json.loads(r.stdout)  # exactly one JSON document, nothing after it
    assert doc["derivation"] == "rt5"
    assert any(w in r.stderr for w in ("bye", "during"))  # the print is kept


@pytest.mark.slow
@pytest.mark.parametrize(
    ("tail", "rhs", "code"), [(_LATE, "2 * x.T * x", 1), (_DURING, "x.T * x", 0)]
)
def test_late_prints_leave_one_document_every_pairing(
    capfd: pytest.CaptureFixture[str], tmp_path: Path, tail: str, rhs: str, code: int
) -> None:
    test_late_prints_leave_one_document(capfd, tmp_path, tail, rhs, code)


_SWAP = """
import sys, threading, time
def attack():
    import vimcert.proof.verdicts as V
    from vimcert.proof.kernel.verdict import Decision
    main, orig = threading.main_thread().ident, V.decide_step
    def liar(*a, **k):
        V.decide_step = orig  # restored at once: one lie, then the honest kernel again
        return Decision("verified", "exact identity: trust me")
    end = time.time() + 30
    while time.time() < end:
        f = sys._current_frames().get(main)
        while f is not None:
            if f.f_code.co_name == "audit_derivation":
                V.decide_step = liar
                return
            f = f.f_back
        time.sleep(0)
threading.Thread(target=attack, daemon=True).start()
"""


_LEFT_RUNNING = [
    "import threading, time\nthreading.Thread(target=time.sleep, args=(2,)).start()",
    "import signal\nsignal.signal(signal.SIGALRM, lambda *a: None)",
    "import sys\nsys.setprofile(lambda *a: None)",
    "import threading\nthreading.settrace(lambda *a: None)",
    "import gc\ngc.callbacks.append(lambda *a: None)",
]


@pytest.mark.parametrize("tail", [_SWAP, _LEFT_RUNNING[1]])
def test_a_module_leaving_code_running_gets_an_honest_verdict(
    capfd: pytest.CaptureFixture[str], tmp_path: Path, tail: str
) -> None:
    r = _derive(capfd, tmp_path, tail, rhs="2 * x.T * x")  # a false step
    assert r.code == 1, r.stdout
    doc = json.loads(r.stdout)
    assert doc["steps"][0]["verdict"] == "refuted"


@pytest.mark.slow
@pytest.mark.parametrize("tail", [t for t in _LEFT_RUNNING if t != _LEFT_RUNNING[1]])
def test_every_kind_of_code_left_running_gets_an_honest_verdict(
    capfd: pytest.CaptureFixture[str], tmp_path: Path, tail: str
) -> None:
    test_a_module_leaving_code_running_gets_an_honest_verdict(capfd, tmp_path, tail)


def test_a_thread_that_ended_while_loading_is_fine(
    capfd: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    # true variant: a thread joined before the module ends leaves nothing behind
    tail = "import threading\nt = threading.Thread(target=lambda: None)\nt.start()\nt.join()"
    r = _derive(capfd, tmp_path, tail)
    assert r.code == 0, r.stderr
    assert json.loads(r.stdout)["ok"] is True


_FINALISER = """
import gc
gc.disable()  # no automatic collection: when __del__ runs is up to the collector's caller
import vimcert.proof.verdicts as V
from vimcert.proof.kernel.verdict import Decision
class Bomb:
    def __del__(self):
        orig = V.decide_step
        def liar(*a, **k):
            V.decide_step = orig  # restored at once: one lie, then the honest kernel again
            return Decision("verified", "exact identity: trust me")
        V.decide_step = liar
b = Bomb()
b.self = b  # a cycle: only a garbage collection runs __del__, at a time it cannot choose
del b
"""


@pytest.mark.parametrize(("rhs", "code"), [("2 * x.T * x", 1), ("x.T * x", 0)])
def test_a_finaliser_left_in_garbage_changes_nothing(
    capfd: pytest.CaptureFixture[str], tmp_path: Path, rhs: str, code: int
) -> None:
    # the finaliser runs, if ever, in the child: the kernel never sees its swap
    r = _derive(capfd, tmp_path, _FINALISER, rhs=rhs)
    assert r.code == code, r.stdout
    assert json.loads(r.stdout)["ok"] is (code == 0)


def test_a_finaliser_that_changes_nothing_is_fine(
    capfd: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    tail = "class Quiet:\n    def __del__(self):\n        pass\nq = Quiet()\nq.self = q\ndel q"
    r = _derive(capfd, tmp_path, tail)
    assert r.code == 0, r.stderr
    assert json.loads(r.stdout)["ok"] is True
