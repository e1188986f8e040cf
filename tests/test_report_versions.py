"""The reproducibility table lists exactly libraries a computed number can depend on.

A library belongs in ``LIBRARIES`` (``vimcert/report/sections/repro.py``) when vimcert imports it
(anywhere under ``vimcert/``, also inside a function) or hands a problem to it by name (a
cvxpy solver). A library vimcert never calls does not, even when installed beside it: python-flint
(SymPy's fast ground types, and the tests' arb-ball oracle) changes no number.
"""

from __future__ import annotations

import ast
import functools
import importlib.metadata

from conftest import ROOT


@functools.lru_cache(maxsize=1)
def _sources() -> tuple[set[str], set[str]]:
    """The top-level modules vimcert imports, and its upper-case string constants (a cvxpy
    solver is named so: ``"CLARABEL"``, ``"SCS"``)."""
    imported: set[str] = set()
    names: set[str] = set()
    for path in (ROOT / "vimcert").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                imported.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                imported.add(node.module.split(".")[0])
            elif (
                isinstance(node, ast.Constant)
                and isinstance(node.value, str)
                and node.value.isupper()
            ):
                names.add(node.value)
    return imported, names


@functools.cache
def _modules_of(distribution: str) -> set[str]:
    """The top-level modules a distribution installs (also under a ``site-packages`` of its
    own, as the cmeel packages such as ``pin`` do)."""
    out: set[str] = set()
    for file in importlib.metadata.distribution(distribution).files or ():
        parts = file.parts
        if "site-packages" in parts:
            parts = parts[parts.index("site-packages") + 1 :]
        if parts and not parts[0].endswith((".dist-info", ".pth")):
            out.add(parts[0].split(".")[0])
    return out


def _listed() -> tuple[str, ...]:
    """``LIBRARIES`` as written in repro.py (read, not imported: the report package is heavy)."""
    tree = ast.parse((ROOT / "vimcert/report/sections/repro.py").read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and ast.unparse(node.targets[0]) == "LIBRARIES":
            return tuple(ast.literal_eval(node.value))
    raise AssertionError("no LIBRARIES in vimcert/report/sections/repro.py")


def _used(distribution: str) -> bool:
    imported, names = _sources()
    return bool(_modules_of(distribution) & imported) or distribution.upper() in names


def test_every_listed_library_is_one_vimcert_computes_with() -> None:
    unused = [name for name in _listed() if not _used(name)]
    assert not unused, f"listed but never imported or called by vimcert: {unused}"


def test_a_library_only_the_tests_import_would_be_caught() -> None:
    # the false variant: python-flint is installed (a dependency, for SymPy) but vimcert never calls it
    assert importlib.metadata.version("python-flint")
    assert not _used("python-flint")
    assert _used("sympy") and _used("clarabel") and _used("pin")
