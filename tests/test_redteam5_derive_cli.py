"""Red team, session 5: what a derivation module does beyond raising an Exception.

``vimcert derive --json`` must print exactly one JSON document and exit 2 for a module
that fails, 0 or 1 by the verdicts otherwise. Found on the base commit: a module raising
``GeneratorExit`` escaped every handler (a traceback, exit 1, nothing on stdout), a bare
``BaseException`` was "internal error" (exit 3), and a line printed by an ``atexit``
handler or a thread after the command ended came out on stdout after the document.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.derive_support import ROOT

_HEAD = (
    "import sympy as sp\nfrom vimcert.proof import Derivation\n"
    'P = Derivation("rt5")\nx = P.vector("x")\nT = P.theorem("t")\n'
    'T.start("a", x.T * x)\nT.step("b", "=", {rhs})\n'
)


def _derive(tmp: Path, tail: str, rhs: str = "x.T * x") -> subprocess.CompletedProcess[str]:
    f = tmp / "d.py"
    f.write_text(_HEAD.format(rhs=rhs) + tail + "\n")
    return subprocess.run(
        [sys.executable, "-m", "vimcert", "derive", str(f), "--json"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )


@pytest.mark.parametrize(
    "tail",
    ["raise GeneratorExit", 'raise BaseException("x")', "raise ValueError('v')"],
)
def test_a_module_raising_anything_is_exit_2_one_document(tmp_path: Path, tail: str) -> None:
    r = _derive(tmp_path, tail)
    assert r.returncode == 2, r.stderr
    doc = json.loads(r.stdout)
    assert "error while loading" in doc["error"]["message"]
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize(
    "tail",
    [
        'import atexit\natexit.register(lambda: print("bye"))',
        # long after the command's body (a few ms after loading): the print then comes after
        # the document; a thread printing while the document is being written is a race
        # no redirect excludes
        "import threading, time\n"
        'threading.Thread(target=lambda: (time.sleep(1.0), print("late"))).start()',
        'print("during")',
    ],
)
@pytest.mark.parametrize(("rhs", "code"), [("x.T * x", 0), ("2 * x.T * x", 1)])
def test_late_prints_leave_one_document(tmp_path: Path, tail: str, rhs: str, code: int) -> None:
    r = _derive(tmp_path, tail, rhs)
    assert r.returncode == code, r.stderr
    doc = json.loads(r.stdout)  # exactly one JSON document, nothing after it
    assert doc["derivation"] == "rt5"
    assert any(w in r.stderr for w in ("bye", "late", "during"))  # the print is kept
