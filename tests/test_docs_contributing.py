"""CONTRIBUTING.md's checkable claims about the code stay true: import cycles, asserts, slow tests.

Each claim is recomputed from the sources (an ``ast`` reading, no import), so the guide fails
the suite as soon as the code drifts from it, instead of quietly going stale.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

from conftest import ROOT

GUIDE = (ROOT / "CONTRIBUTING.md").read_text(encoding="utf-8")
FLAT = " ".join(GUIDE.split())  # for sentences a line break may cut


def _modules() -> dict[str, Path]:
    mods: dict[str, Path] = {}
    for path in (ROOT / "vimcert").rglob("*.py"):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = path
    return mods


def _imports(name: str, path: Path, mods: dict[str, Path]) -> set[str]:
    """The vimcert modules ``name`` imports at module level (``TYPE_CHECKING`` blocks included).

    ``from package import submodule`` inside that package counts as importing the submodule
    only: the package's ``__init__`` runs first either way, and Python resolves it.
    """
    found: set[str] = set()

    def visit(statements: list[ast.stmt]) -> None:
        for node in statements:
            if isinstance(node, ast.If):
                visit(node.body)
                visit(node.orelse)
            elif isinstance(node, ast.Import):
                found.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    package = (
                        name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
                    )
                    package = package[: len(package) - node.level + 1]
                    base = ".".join([*package, *([base] if base else [])])
                found.add(base)
                found.update(f"{base}.{alias.name}" for alias in node.names)

    visit(ast.parse(path.read_text(encoding="utf-8")).body)
    own_packages = {m for m in found if m in mods and name.startswith(m + ".")}
    return {m for m in found if m in mods and m != name and m not in own_packages}


def import_cycles() -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan), names sorted."""
    mods = _modules()
    graph = {m: _imports(m, p, mods) for m, p in mods.items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def connect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            connect(v)
    return sorted(cycles)


def _listed_cycles() -> list[list[str]]:
    section = GUIDE.split("### Import cycles", 1)[1].split("\n### ", 1)[0]
    items = re.split(r"\n- ", "\n" + section)[1:]  # a bullet and its continuation lines
    listed = [re.findall(r"`([a-z_/]+)\.py`", item) for item in items]
    return sorted(sorted("vimcert." + p.replace("/", ".") for p in paths) for paths in listed)


def test_the_import_cycles_are_the_listed_ones() -> None:
    assert import_cycles() == _listed_cycles()


def test_a_made_up_cycle_is_found(tmp_path: Path) -> None:
    # the false variant: two modules importing each other form one component
    (tmp_path / "a.py").write_text("from vimcert.x.b import f\n")
    (tmp_path / "b.py").write_text("from vimcert.x.a import g\n")
    mods = {"vimcert.x.a": tmp_path / "a.py", "vimcert.x.b": tmp_path / "b.py"}
    assert _imports("vimcert.x.a", mods["vimcert.x.a"], mods) == {"vimcert.x.b"}
    assert _imports("vimcert.x.b", mods["vimcert.x.b"], mods) == {"vimcert.x.a"}


def test_the_count_of_asserts_left_in_the_package_is_current() -> None:
    count = sum(
        isinstance(node, ast.Assert)
        for path in (ROOT / "vimcert").rglob("*.py")
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
    )
    stated = re.search(r"The (\d+) left in `vimcert/`", FLAT)
    assert stated is not None and int(stated.group(1)) == count


def test_the_count_of_slow_tests_is_current() -> None:
    count = sum(
        any(ast.unparse(d) == "pytest.mark.slow" for d in node.decorator_list)
        for path in (ROOT / "tests").glob("test_*.py")
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
        if isinstance(node, ast.FunctionDef)
    )
    stated = re.search(r"(\d+) test functions carry `@pytest.mark.slow`", FLAT)
    assert stated is not None and int(stated.group(1)) == count


def test_the_modules_over_500_lines_are_the_listed_ones() -> None:
    long = {
        str(path.relative_to(ROOT / "vimcert"))
        for path in (ROOT / "vimcert").rglob("*.py")
        if len(path.read_text(encoding="utf-8").splitlines()) > 500
    }
    section = GUIDE.split("### Modules over 500 lines", 1)[1].split("\n### ", 1)[0]
    named = set(re.findall(r"`([a-z_/]+\.py)`", section))
    assert long == {name for name in named if not name.startswith("tests/")}


#: How a docstring says why a function stays whole.
REASONS = ("Long on purpose", "Kept whole", "what stays here")


def _code_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines from the first statement after the docstring to the end: a long docstring (its
    parameters and examples) is not what makes a function hard to read."""
    body = node.body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        body = body[1:]
    return (node.end_lineno or node.lineno) - body[0].lineno + 1 if body else 0


def long_functions_without_a_reason(source: str, limit: int = 80) -> list[str]:
    """Names of the functions of ``source`` with over ``limit`` lines of code whose docstring
    gives no reason."""
    return [
        node.name
        for node in ast.walk(ast.parse(source))
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
        and _code_lines(node) > limit
        and not any(r in (ast.get_docstring(node) or "") for r in REASONS)
    ]


def test_long_functions_say_why_they_stay_whole() -> None:
    assert "every function with over 80 lines of code says in its docstring why" in FLAT
    missing = [
        f"{path.relative_to(ROOT)}:{name}"
        for path in sorted((ROOT / "vimcert").rglob("*.py"))
        for name in long_functions_without_a_reason(path.read_text(encoding="utf-8"))
    ]
    assert not missing, missing


def test_a_long_function_without_a_reason_is_found() -> None:
    # the false variant: 81 lines of code and a docstring that says nothing about its length
    body = "".join(f"    x{i} = {i}\n" for i in range(81))
    source = f'def f():\n    """Does f."""\n{body}'
    assert long_functions_without_a_reason(source) == ["f"]
    # a long docstring alone does not make a function long
    doc = "".join(f"    line {i}\n" for i in range(90))
    assert (
        long_functions_without_a_reason(f'def g():\n    """Does g.\n{doc}    """\n    return 1\n')
        == []
    )
    reasoned = source.replace('"""Does f."""', '"""Does f. Long on purpose: a table."""')
    assert long_functions_without_a_reason(reasoned) == []
