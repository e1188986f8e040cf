"""Resolve the ``--derivation`` option to a report name, before any expensive work.

Shipped derivations are found by the proof kernel's own lookup
(:func:`vimcert.proof.loader.resolve`: the checkout's ``derivations/``, package data, or a
wheel's ``<prefix>/share/vimcert/derivations``), so the report works from an installed
wheel outside the checkout.
"""

from __future__ import annotations

import re
from pathlib import Path

from vimcert.errors import DerivationError, ReportInputError
from vimcert.proof.loader import resolve, shipped_names

__all__ = ["resolve_derivation", "shipped_derivations"]


def shipped_derivations() -> list[str]:
    """Names of the shipped derivations (``park_choi_2020.py`` -> ``park-choi-2020``)."""
    return shipped_names()


def resolve_derivation(derivation: str) -> tuple[str, Path]:
    """The report's base name and the derivation file, or :class:`~vimcert.errors.ReportInputError` (exit 2).

    Parameters
    ----------
    derivation
        A shipped name (``park-choi-2020``) or a path to a ``.py`` derivation module.

    Returns
    -------
    tuple[str, Path]
        File-safe name and the module's path.

    Examples
    --------
    >>> resolve_derivation("park-choi-2020")[0]
    'park-choi-2020'
    """
    looks_like_path = derivation.endswith(".py") or "/" in derivation or "\\" in derivation
    if looks_like_path:
        path = Path(derivation)
        if not path.is_file():
            raise ReportInputError(f"derivation {derivation}: no such file")
        name = re.sub(r"[^A-Za-z0-9.-]+", "-", path.stem.replace("_", "-")).strip("-")
        return name or "derivation", path.resolve()
    try:
        return derivation, resolve(derivation).resolve()
    except DerivationError as exc:
        known = shipped_derivations()
        raise ReportInputError(
            f"unknown derivation {derivation!r}; shipped derivations: {', '.join(known) or 'none'} "
            "(or pass a path to a .py derivation)"
        ) from exc
