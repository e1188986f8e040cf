"""The input layer: every file and value a user gives passes through here first.

* :mod:`.files`: regular files only (no FIFO, device or directory), a size cap, strict UTF-8;
* :mod:`.yaml_safe`: safe YAML with a node/alias/depth budget enforced while composing;
* :mod:`.numeric`: real numbers only, finite, inside a named :class:`Range`;
* :mod:`.matrices`: vectors and symmetric positive-definite gain matrices, shape-checked
  against the robot's degrees of freedom before an array is built;
* :mod:`.limits`: the ceilings, in one place (documented in ``docs/cli-contract.md``).

Every function raises an :class:`~vimcert.errors.InputError` (or the subclass it is given)
with one line naming what is wrong.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

from vimcert.errors import InputError
from vimcert.inputs.limits import (
    MAX_DOF,
    MAX_INPUT_BYTES,
    MAX_LOG_BYTES,
    MAX_YAML_ALIASES,
    MAX_YAML_DEPTH,
    MAX_YAML_NODES,
)
from vimcert.inputs.numeric import Range, check_number, parse_number

if TYPE_CHECKING:
    from vimcert.inputs.files import decode_utf8, read_input_bytes, read_input_text
    from vimcert.inputs.matrices import gain_matrix, number_vector
    from vimcert.inputs.yaml_safe import BoundedLoader, load_yaml

#: Names imported on first use: every CLI option imports :mod:`.numeric`, and ``--help``
#: should not pay for numpy (matrices) and PyYAML (yaml_safe) to print text.
_LAZY = {
    "decode_utf8": "files",
    "read_input_bytes": "files",
    "read_input_text": "files",
    "gain_matrix": "matrices",
    "number_vector": "matrices",
    "BoundedLoader": "yaml_safe",
    "load_yaml": "yaml_safe",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"vimcert.inputs.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'vimcert.inputs' has no attribute {name!r}")


__all__ = [
    "MAX_DOF",
    "MAX_INPUT_BYTES",
    "MAX_LOG_BYTES",
    "MAX_YAML_ALIASES",
    "MAX_YAML_DEPTH",
    "MAX_YAML_NODES",
    "BoundedLoader",
    "Range",
    "check_number",
    "decode_utf8",
    "gain_matrix",
    "load_document",
    "load_yaml",
    "number_vector",
    "parse_number",
    "read_input_bytes",
    "read_input_text",
]


def load_document(
    path: str | os.PathLike[str], what: str, *, error: type[InputError] = InputError
) -> object:
    """Read a YAML/JSON file through every check of this package and parse it.

    Examples
    --------
    >>> from pathlib import Path
    >>> doc = load_document(Path(__file__).parents[2] / "examples" / "park-choi-2link.yaml", "gains file")
    >>> doc["robot"], doc["alpha"]
    ('planar2', 0.75)
    """
    from vimcert.inputs.files import read_input_text
    from vimcert.inputs.yaml_safe import load_yaml

    text = read_input_text(path, what, error=error)
    return load_yaml(text, f"{what} {path}", error=error)
