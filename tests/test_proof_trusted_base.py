"""docs/trusted-base.md lists exactly the modules the checking process runs, with true
line counts: recomputed here from the files and from their imports."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "trusted-base.md"
_ROW = re.compile(r"^\| `(vimcert/[^`]+\.py)` \| (?:(\d+) \|)?")


def _tables() -> tuple[dict[str, int], set[str], int]:
    trusted: dict[str, int] = {}
    other: set[str] = set()
    total = -1
    section = ""
    for line in PAGE.read_text(encoding="utf-8").splitlines():
        if line.startswith("## "):
            section = line
        m = _ROW.match(line)
        if m and "Trusted" in section:
            trusted[m.group(1)] = int(m.group(2))
        elif m:
            other.add(m.group(1))
        t = re.match(r"^\| \*\*total\*\* \| \*\*(\d+)\*\* \|", line)
        if t:
            total = int(t.group(1))
    return trusted, other, total


def _lines(path: str) -> int:
    return len((ROOT / path).read_text(encoding="utf-8").splitlines())


def _imports(path: str) -> set[str]:
    """Files of the ``vimcert.proof`` modules a module imports (any depth of the file),
    with their packages' ``__init__``."""
    out: set[str] = set()
    for node in ast.walk(ast.parse((ROOT / path).read_text(encoding="utf-8"))):
        names = []
        if isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        for name in names:
            if not name.startswith("vimcert.proof"):
                continue
            parts = name.split(".")
            for k in range(2, len(parts) + 1):
                base = "/".join(parts[:k])
                if (ROOT / f"{base}.py").is_file():
                    out.add(f"{base}.py")
                if (ROOT / base / "__init__.py").is_file():
                    out.add(f"{base}/__init__.py")
    return out


def test_the_line_counts_are_true() -> None:
    trusted, _, total = _tables()
    actual = {p: _lines(p) for p in trusted}
    assert trusted == actual, "update docs/trusted-base.md: " + ", ".join(
        f"{p} {n}" for p, n in actual.items() if trusted[p] != n
    )
    assert total == sum(actual.values())


def test_the_list_is_what_the_checking_process_imports() -> None:
    trusted, other, _ = _tables()
    # what the checking process runs: the command, the audit, the decoder (not the child,
    # not the replay checker, which run elsewhere or for another command)
    todo = ["vimcert/cli/derive_cmd.py", "vimcert/proof/api.py", "vimcert/proof/decode.py"]
    seen: set[str] = set()
    while todo:
        p = todo.pop()
        if p in seen or p in ("vimcert/proof/child.py",):
            continue
        seen.add(p)
        todo.extend(_imports(p))
    # __init__ imports every name lazily, on first use: count what the audit path uses
    seen -= {"vimcert/proof/testing.py"}
    assert seen <= set(trusted) | other, sorted(seen - set(trusted) - other)
    assert set(trusted) <= seen | {"vimcert/cli/derive_cmd.py"}, sorted(set(trusted) - seen)
