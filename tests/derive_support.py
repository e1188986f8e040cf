"""Run ``vimcert derive`` on a derivation file as a user would, and read a theorem's verdict."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

__all__ = ["ROOT", "derive_isolated", "derive_json", "derive_unisolated", "verdict_of"]

ROOT = Path(__file__).resolve().parents[1]


def derive_json(path: Path) -> dict:
    """The ``--json`` document of ``vimcert derive PATH`` (the module runs in its child)."""
    return json.loads(derive_isolated(path).stdout)


def verdict_of(doc: dict, theorem: str) -> str:
    """The verdict of theorem ``theorem`` in a derive document."""
    return next(str(t["verdict"]) for t in doc["theorems"] if t["id"] == theorem)


#: ``vimcert derive PATH --json`` as it ran before derivations were isolated: the module is
#: executed in the checking process and the kernel judges its live objects. Used only to
#: show that a hostile module does fool that route (so its isolated test can fail).
_UNISOLATED = """
import sys
from pathlib import Path
import vimcert.proof.loader as loader
import vimcert.proof.verdicts as verdicts
from vimcert.proof.child import execute
from vimcert.proof.loader import Loaded, resolve

def start(name):
    return resolve(name), None

def load(name, started=None):
    path = resolve(name)
    return Loaded(execute(path, name), str(path), {})

loader.start, loader.load = start, load  # derive_cmd imports them when it runs
verdicts.encode_derivation = lambda d: {}
verdicts.statement = lambda doc, sid: {}
from vimcert.cli import main
main(sys.argv[1:])
"""


def derive_unisolated(path: Path) -> subprocess.CompletedProcess[str]:
    """``vimcert derive PATH --json`` with the module run in the checking process."""
    return subprocess.run(
        [sys.executable, "-c", _UNISOLATED, "derive", str(path), "--json"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
    )


def derive_isolated(path: Path) -> subprocess.CompletedProcess[str]:
    """``vimcert derive PATH --json`` as shipped, the command in this process.

    The module runs in its child process, as it does from the installed command, so this
    process runs only the checking side: a second interpreter would add nothing but its
    start-up (the unisolated route above needs one, the module running where it checks).
    """
    from conftest import run_main

    args = ["derive", str(path), "--json"]
    r = run_main(*args)
    return subprocess.CompletedProcess(args, r.code, r.stdout, r.stderr)
