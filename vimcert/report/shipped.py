"""Where the report finds the shipped example files a derivation names, in a checkout and in
a wheel.

A checkout (or editable install) has them in ``examples/`` next to the package; a wheel
installs them as data files under ``<prefix>/share/vimcert/examples`` (``pyproject.toml``),
or a vendored copy can sit in the package as ``vimcert/data/examples`` (found through
:mod:`importlib.resources`). The first folder that has the file is used.
"""

from __future__ import annotations

import importlib.resources
import sys
from pathlib import Path

from vimcert.errors import ReportError, ReportInputError

__all__ = ["example_path", "examples_dir"]


def _candidates() -> list[Path]:
    package = Path(str(importlib.resources.files("vimcert")))
    return [
        package.parent / "examples",
        package / "data" / "examples",
        Path(sys.prefix) / "share" / "vimcert" / "examples",
    ]


def examples_dir(name: str) -> Path:
    """The first candidate folder that has the shipped file ``name``.

    Raises
    ------
    ReportInputError
        ``name`` is a path, not a file name (a malformed declaration, exit 2).
    ReportError
        No candidate folder has it: a broken install, or a declared name that is not shipped;
        a section that needs the file shows as not available (exit 1), never exit 2.
    """
    if Path(name).name != name:
        raise ReportInputError(f"example file {name!r}: give a shipped file name, not a path")
    for folder in _candidates():
        if (folder / name).is_file():
            return folder
    looked = ", ".join(str(c) for c in _candidates())
    raise ReportError(f"the shipped example file {name} is missing (looked in {looked})")


def example_path(name: str) -> Path:
    """The shipped example file ``name`` (``park-choi-2link.yaml``...)."""
    return examples_dir(name) / name
