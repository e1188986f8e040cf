"""bounds/ stays arranged by concept: no re-export modules, every subpackage documented.

Read from the sources (``ast``, no import): a module's ``__all__`` names only what the module
defines, and a package's ``__all__`` is exactly its submodules, with a docstring saying what
the subpackage encloses. The false variants are a made-up re-export and a package whose
``__all__`` misses a submodule, which the same checks must catch.
"""

from __future__ import annotations

import ast
from pathlib import Path

from conftest import ROOT

BOUNDS = ROOT / "vimcert" / "bounds"


def _all_and_defined(path: Path) -> tuple[list[str], set[str], str | None]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: list[str] = []
    defined: set[str] = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            defined.add(node.name)
        elif isinstance(node, ast.Assign):
            for target in node.targets:
                if isinstance(target, ast.Name):
                    defined.add(target.id)
                    if target.id == "__all__" and isinstance(node.value, ast.List):
                        names = [ast.literal_eval(e) for e in node.value.elts]
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            defined.add(node.target.id)
    return names, defined, ast.get_docstring(tree)


def re_exports(path: Path) -> list[str]:
    """Names in a module's ``__all__`` that it does not define (imports it passes on)."""
    names, defined, _ = _all_and_defined(path)
    return [n for n in names if n not in defined]


def package_problems(package: Path) -> list[str]:
    """What is wrong with a package's ``__init__``: no docstring, ``__all__`` != submodules."""
    names, _, doc = _all_and_defined(package / "__init__.py")
    subs = sorted(
        p.stem if p.is_file() else p.name
        for p in package.iterdir()
        if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").is_file()
    )
    problems = [] if doc and len(doc.split()) >= 20 else [f"{package.name}: no docstring"]
    if sorted(names) != subs:
        problems.append(f"{package.name}: __all__ {sorted(names)} is not {subs}")
    return problems


def test_no_module_in_bounds_re_exports_a_name() -> None:
    found = {
        str(p.relative_to(BOUNDS)): re_exports(p)
        for p in BOUNDS.rglob("*.py")
        if p.name != "__init__.py" and re_exports(p)
    }
    assert found == {}


def test_every_bounds_package_is_documented_and_lists_its_submodules() -> None:
    packages = [BOUNDS, *(p.parent for p in BOUNDS.glob("*/__init__.py"))]
    assert len(packages) >= 8
    assert [problem for pkg in packages for problem in package_problems(pkg)] == []


def test_the_checks_catch_a_re_export_and_a_missing_submodule(tmp_path: Path) -> None:
    # false variants: the same checks on a made-up module and package
    (tmp_path / "mod.py").write_text('from x import y\n\n__all__ = ["f", "y"]\n\ndef f(): ...\n')
    assert re_exports(tmp_path / "mod.py") == ["y"]
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text('"""Too short."""\n\n__all__ = ["a"]\n')
    (pkg / "a.py").write_text("")
    (pkg / "b.py").write_text("")
    assert len(package_problems(pkg)) == 2
