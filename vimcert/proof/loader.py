"""Loading derivations: shipped names (``park-choi-2020``), a user's ``.py`` file, or a saved
derivation document (``.json``).

A derivation module is ordinary Python that builds exactly one
:class:`~vimcert.proof.declarations.Derivation` at module level. It never runs in this
process: :func:`start` runs it in a child process (:mod:`vimcert.proof.isolation`) whose
only output is the derivation's document, and :func:`load` rebuilds the derivation from
that document (:mod:`vimcert.proof.decode`). A saved document is decoded the same way.
Loading errors (syntax errors, unknown names, ill-formed steps, a module that exits,
crashes or prints something that is not a document) become a one-line
:class:`~vimcert.errors.DerivationError`; whatever the module prints goes to stderr, so
``--json`` output stays one document. Importing this module does not import SymPy.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from vimcert.errors import DerivationError
from vimcert.proof.isolation import Child, collect, spawn

if TYPE_CHECKING:
    from vimcert.proof.declarations import Derivation

__all__ = [
    "Loaded",
    "derivation_dirs",
    "from_object",
    "load",
    "load_derivation",
    "resolve",
    "shipped_names",
    "start",
]


def derivation_dirs() -> list[Path]:
    """Folders searched for shipped derivations, in order.

    ``$VIMCERT_DERIVATIONS``, then the repository's ``derivations/`` next to the package
    (an editable or source install), then ``vimcert/data/derivations`` (package data), then
    ``<sys.prefix>/share/vimcert/derivations`` (where a wheel installs them), then
    ``./derivations``.
    """
    here = Path(__file__).resolve().parent.parent
    dirs = []
    if os.environ.get("VIMCERT_DERIVATIONS"):
        dirs.append(Path(os.environ["VIMCERT_DERIVATIONS"]))
    dirs += [
        here.parent / "derivations",
        here / "data" / "derivations",
        Path(sys.prefix) / "share" / "vimcert" / "derivations",  # a wheel install's data-files
        Path.cwd() / "derivations",
    ]
    return [d for d in dirs if d.is_dir()]


def shipped_names() -> list[str]:
    """Names of the shipped derivations (file ``park_choi_2020.py`` -> ``park-choi-2020``)."""
    names: set[str] = set()
    for d in derivation_dirs():
        names |= {p.stem.replace("_", "-") for p in d.glob("*.py") if not p.name.startswith("_")}
    return sorted(names)


def resolve(name_or_path: str) -> Path:
    """The file of a shipped name or a path; :class:`DerivationError` when there is none."""
    p = Path(name_or_path)
    if p.suffix in (".py", ".json") or os.sep in name_or_path:
        if not p.is_file():
            raise DerivationError(name_or_path, "no such file")
        return p
    stem = name_or_path.replace("-", "_")
    for d in derivation_dirs():
        if (d / f"{stem}.py").is_file():
            return d / f"{stem}.py"
    raise DerivationError(
        name_or_path,
        f"unknown derivation; shipped: {', '.join(shipped_names()) or 'none'} (or pass PATH.py)",
    )


@dataclass(frozen=True)
class Loaded:
    """A derivation rebuilt from its document.

    Attributes
    ----------
    derivation
        The decoded :class:`Derivation` (fresh objects; no user code made them).
    source
        The file it came from (or the derivation's name for an object built in-process).
    document
        Its document, re-encoded from the decoded derivation (what ``--save-derivation``
        writes and what evidence hashes refer to).
    """

    derivation: Derivation
    source: str
    document: dict[str, Any]


def start(name_or_path: str) -> tuple[Path, Child | None]:
    """Resolve ``name_or_path`` and, for a module, start the child that loads it."""
    path = resolve(name_or_path)
    return path, None if path.suffix == ".json" else spawn(path, str(name_or_path))


def load(name_or_path: str, started: tuple[Path, Child | None] | None = None) -> Loaded:
    """Load a derivation (module via its child, or a saved document); see the module doc.

    Examples
    --------
    >>> loaded = load("corrected-iss")
    >>> loaded.derivation.name, loaded.document["format"]
    ('corrected-iss', 'vimcert-derivation')
    """
    from vimcert.proof.decode import MAX_BYTES, parse_document

    label = str(name_or_path)
    path, child = started if started is not None else start(label)
    if child is not None:
        document = collect(child)
    else:
        try:
            with path.open("rb") as handle:
                data = handle.read(MAX_BYTES + 1)
        except OSError as exc:
            raise DerivationError(label, f"cannot read: {exc}") from exc
        document = parse_document(data, label)
    return _decoded(document, label, str(path))


def from_object(derivation: Derivation) -> Loaded:
    """An in-process :class:`Derivation` through the same document route (encode, decode),
    so the kernel sees only decoded objects."""
    from vimcert.proof.document import encode_derivation
    from vimcert.proof.revalidate import revalidate

    revalidate(derivation)  # plain classes, declarations unchanged: errors in its own words
    return _decoded(encode_derivation(derivation), derivation.name, derivation.name)


def _decoded(document: Any, label: str, source: str) -> Loaded:
    from vimcert.proof.decode import decode_document
    from vimcert.proof.document import encode_derivation

    derivation = decode_document(document, label)
    if not any(s.relation for t in derivation.theorems for s in t.steps):
        raise DerivationError(label, "declares no steps")
    return Loaded(derivation, source, encode_derivation(derivation))


def load_derivation(name_or_path: str) -> tuple[Derivation, Path]:
    """The decoded :class:`Derivation` of a module or document, and its file.

    Examples
    --------
    >>> d, path = load_derivation("corrected-iss")
    >>> d.name
    'corrected-iss'
    """
    loaded = load(name_or_path)
    return loaded.derivation, Path(loaded.source)
