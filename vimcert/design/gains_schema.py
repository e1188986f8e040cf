"""The keys a gains file's nested blocks may hold: a misspelt key is refused, never dropped.

A gains file's top-level keys are checked in :mod:`vimcert.design.gainsfile`; the blocks a
design writes (``requirement``, ``wrench``, ``design``, ``work``, ``region``, ``iss``) are
checked here against the keys their writers produce, derived from the writers' own
dataclasses, so a new field is accepted the moment it is written. The ``requirement``,
``wrench``, ``design`` and ``work`` blocks are read by ``vimcert verify`` as requests: a key
such as ``d_mx`` silently dropped would weaken what verify judges, so it is an error.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from vimcert.errors import GainsError

__all__ = ["block_keys", "check_blocks"]


def _fields(cls: Any) -> set[str]:
    return {f.name for f in dataclasses.fields(cls)}


def block_keys() -> dict[str, set[str]]:
    """Allowed keys of each nested block, from the dataclasses that write them."""
    from vimcert.conditions import IssGain, WeightedRegion
    from vimcert.design.budget import Budget
    from vimcert.design.requirement import Requirement
    from vimcert.design.spec import DesignSpec
    from vimcert.design.wrench import WrenchBound

    work = set(Budget(1.0).summary()) | {"check_boxes"}
    return {
        "requirement": _fields(Requirement) | {"units"},
        "wrench": _fields(WrenchBound) | {"covers", "units", "covered"},
        "design": _fields(DesignSpec),
        "work": work,
        "region": _fields(WeightedRegion) | {"units"},
        "iss": _fields(IssGain) | {"units", "gamma_position", "gamma_speed"},
    }


def check_blocks(data: dict[str, Any]) -> None:
    """Refuse an unknown key in any nested block of a gains document (one line, named).

    Raises
    ------
    GainsError
        A block that is not a mapping, or a key its writer never writes.

    Examples
    --------
    >>> check_blocks({"requirement": {"d_max": 5.0}})
    >>> check_blocks({"requirement": {"d_mx": 5.0}})
    Traceback (most recent call last):
    ...
    vimcert.errors.GainsError: requirement: unknown key 'd_mx'; known keys: d_max, decay_min, gamma_max, units, x0_max
    """
    allowed = block_keys()
    for block, keys in allowed.items():
        value = data.get(block)
        if value is None:
            continue
        if not isinstance(value, dict):
            raise GainsError(f"{block}: {value!r} is not a mapping")
        unknown = sorted(str(k) for k in set(value) - keys)
        if unknown:
            raise GainsError(
                f"{block}: unknown key {unknown[0]!r}; known keys: {', '.join(sorted(keys))}"
            )
    design = data.get("design")
    if isinstance(design, dict) and isinstance(design.get("requirement"), dict):
        check_blocks({"requirement": design["requirement"]})
