"""Run ``vimcert derive`` on a derivation file as a user would, and read a theorem's verdict."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

__all__ = ["ROOT", "derive_json", "verdict_of"]

ROOT = Path(__file__).resolve().parents[1]


def derive_json(path: Path) -> dict:
    """The ``--json`` document of ``vimcert derive PATH`` in a fresh process."""
    out = subprocess.run(
        [sys.executable, "-m", "vimcert", "derive", str(path), "--json"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
    )
    return json.loads(out.stdout)


def verdict_of(doc: dict, theorem: str) -> str:
    """The verdict of theorem ``theorem`` in a derive document."""
    return next(str(t["verdict"]) for t in doc["theorems"] if t["id"] == theorem)
