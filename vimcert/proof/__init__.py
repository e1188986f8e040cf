"""The proof kernel: exact, step-by-step audits of Lyapunov derivations.

A derivation is a Python module that declares objects, assumptions and chains of steps
with :class:`Derivation`; :func:`audit` decides every step (verified / refuted with an
exact counterexample / inconclusive) and every theorem (proven / not proven).

Examples
--------
>>> from vimcert.proof import audit
>>> result = audit("corrected-iss")
>>> result.ok
True
"""

from __future__ import annotations

import gc
from pathlib import Path

from vimcert.errors import DerivationError
from vimcert.progress import ProgressFn
from vimcert.proof.declarations import Derivation, Theorem, n
from vimcert.proof.facts import Definite, Square, SumOfSquares, certificate, pd, psd, square
from vimcert.proof.integrity import changed, snapshot
from vimcert.proof.kernel.verdict import Verdict
from vimcert.proof.loader import load_derivation, shipped_names
from vimcert.proof.results import (
    AuditResult,
    Counterexample,
    StepResult,
    TheoremResult,
    Witness,
)
from vimcert.proof.verdicts import audit_derivation

__all__ = [
    "AuditResult",
    "Counterexample",
    "Definite",
    "Derivation",
    "Square",
    "StepResult",
    "SumOfSquares",
    "Theorem",
    "TheoremResult",
    "Verdict",
    "Witness",
    "audit",
    "certificate",
    "load_derivation",
    "n",
    "pd",
    "psd",
    "shipped_names",
    "square",
]


def audit(
    derivation: str | Path | Derivation,
    *,
    step: str | None = None,
    progress: ProgressFn | None = None,
) -> AuditResult:
    """Audit a derivation: a shipped name, a path to a ``.py`` file, or a :class:`Derivation`.

    Parameters
    ----------
    derivation
        ``"park-choi-2020"``, ``"corrected-iss"``, ``"my_proof.py"`` or a built object.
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
        return audit_derivation(derivation, derivation.name, step, progress)
    # bound here, before the derivation runs: rebinding the module's names cannot reach them
    check, code, before = changed, changed.__code__, snapshot()
    label = str(derivation)

    def untouched(when: str) -> None:
        what = check(before) if check.__code__ is code else "vimcert.proof.integrity.changed"
        if what is not None:
            raise DerivationError(
                label, f"{what} was changed during {when}; a derivation may only declare"
            )

    obj, path = load_derivation(label)
    # finalisers of the module's garbage run now, where the check below sees what they did,
    # not at some collection in the middle of the audit
    gc.collect()
    untouched("loading")
    result = audit_derivation(obj, str(path), step, progress)
    untouched("the audit")
    return result
