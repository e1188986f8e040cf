"""The audit entry point: a derivation (name, file, saved document or object) judged as data.

Examples
--------
>>> from vimcert.proof import audit
>>> audit("corrected-iss").ok
True
"""

from __future__ import annotations

from pathlib import Path

from vimcert.progress import ProgressFn
from vimcert.proof.declarations import Derivation
from vimcert.proof.loader import Loaded, from_object, load
from vimcert.proof.results import AuditResult
from vimcert.proof.verdicts import audit_derivation

__all__ = ["audit", "audit_loaded"]


def audit(
    derivation: str | Path | Derivation,
    *,
    step: str | None = None,
    progress: ProgressFn | None = None,
) -> AuditResult:
    """Audit a derivation: a shipped name, a ``.py`` file, a saved ``.json`` document, or a
    :class:`Derivation`.

    A module runs in a child process and only its document comes back
    (:mod:`vimcert.proof.loader`); an object is encoded and decoded the same way, so the
    kernel judges fresh objects rebuilt from plain data in every case.

    Parameters
    ----------
    derivation
        ``"park-choi-2020"``, ``"corrected-iss"``, ``"my_proof.py"``, ``"saved.json"`` or a
        built object.
    step
        Only this step (and the premises its chain status depends on).
    progress
        Progress callback.

    Returns
    -------
    AuditResult
        Step and theorem verdicts.

    Examples
    --------
    >>> r = audit("park-choi-2020", step="eq18")
    >>> r.step("eq18").verdict
    'refuted'
    """
    if isinstance(derivation, Derivation):
        loaded = from_object(derivation)
    else:
        loaded = load(str(derivation))
    return audit_loaded(loaded, step=step, progress=progress)


def audit_loaded(
    loaded: Loaded, *, step: str | None = None, progress: ProgressFn | None = None
) -> AuditResult:
    """Audit a derivation already loaded (:func:`vimcert.proof.loader.load`)."""
    return audit_derivation(
        loaded.derivation, loaded.source, step, progress, document=loaded.document
    )
