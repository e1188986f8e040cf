"""A derivation must not change the code that judges it.

A derivation module is executed Python, so it could rebind a kernel function or a SymPy
method (``decide_step = ...``, ``sympy.MatMul.doit = ...``) and so make a false step
"verified". :func:`snapshot` records, for every loaded module of ``vimcert``, ``sympy``,
``mpmath`` and ``fractions``, the identity of each module attribute and of each attribute of
the classes those modules define (functions, classes, descriptors, objects; not plain data
such as counters and caches, which change in normal use); :func:`changed` names what differs later (after loading,
after the audit). This is a tripwire, not a sandbox: a derivation runs with the user's
rights, like any script (docs/verdicts.md).

Examples
--------
>>> before = snapshot()
>>> changed(before) is None
True
"""

from __future__ import annotations

import sys
import types

__all__ = ["changed", "snapshot"]

_WATCHED = ("vimcert", "sympy", "mpmath", "fractions", "numbers", "operator", "functools")

Snapshot = dict[tuple[str, str, str], int]


def _watched(name: str) -> bool:
    return any(name == w or name.startswith(w + ".") for w in _WATCHED)


#: Plain data (counters, caches, flags) changes in normal use; code and objects are watched.
_DATA = (int, float, str, bytes, bool, dict, list, set, tuple, type(None))


def snapshot() -> Snapshot:
    """Identities of the watched modules' attributes and of their classes' attributes."""
    out: Snapshot = {}
    for name, mod in list(sys.modules.items()):
        if mod is None or not _watched(name):
            continue
        for attr, value in list(vars(mod).items()):
            if isinstance(value, _DATA):
                continue
            _record(out, (name, "", attr), value)
            if isinstance(value, type) and getattr(value, "__module__", None) == name:
                for key, member in list(vars(value).items()):
                    if not isinstance(member, _DATA) and not key.startswith("_abc_"):
                        _record(out, (name, attr, key), member)
    return out


def _record(out: Snapshot, key: tuple[str, str, str], value: object) -> None:
    out[key] = id(value)
    code = getattr(value, "__code__", None)  # f.__code__ = ... keeps f's identity
    if isinstance(code, types.CodeType):
        out[(key[0], key[1], key[2] + ".__code__")] = id(code)


def changed(before: Snapshot) -> str | None:
    """The first watched attribute rebound since ``before`` (new modules and new module-level
    names are allowed: imports and caches), or None."""
    now = snapshot()
    for key, ident in before.items():
        if key in now and now[key] != ident:
            mod, cls, attr = key
            return f"{mod}.{cls + '.' if cls else ''}{attr}"
        if key not in now and key[1]:
            mod, cls, attr = key
            return f"{mod}.{cls}.{attr} (deleted)"
    return None
