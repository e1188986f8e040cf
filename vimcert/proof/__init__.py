"""The proof kernel: exact, step-by-step audits of Lyapunov derivations.

A derivation is a Python module that declares objects, assumptions and chains of steps
with :class:`Derivation`; :func:`audit` runs it in a child process, rebuilds it from the
plain document it prints, decides every step (verified / refuted with an exact
counterexample / inconclusive) and every theorem (proven / not proven).

Names are imported on first use, so a module of this package (the child launcher) can be
imported without SymPy.

Examples
--------
>>> from vimcert.proof import audit
>>> result = audit("corrected-iss")
>>> result.ok
True
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from vimcert.proof.api import audit
    from vimcert.proof.declarations import Derivation, Theorem
    from vimcert.proof.facts import Definite, Square, SumOfSquares, certificate, pd, psd, square
    from vimcert.proof.kernel.symbols import n
    from vimcert.proof.kernel.verdict import Verdict
    from vimcert.proof.loader import load_derivation, shipped_names
    from vimcert.proof.results import (
        AuditResult,
        Counterexample,
        StepResult,
        TheoremResult,
        Witness,
    )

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

_HOME = {
    "audit": "api",
    "Derivation": "declarations",
    "Theorem": "declarations",
    "n": "kernel.symbols",
    "Definite": "facts",
    "Square": "facts",
    "SumOfSquares": "facts",
    "certificate": "facts",
    "pd": "facts",
    "psd": "facts",
    "square": "facts",
    "Verdict": "kernel.verdict",
    "load_derivation": "loader",
    "shipped_names": "loader",
    "AuditResult": "results",
    "Counterexample": "results",
    "StepResult": "results",
    "TheoremResult": "results",
    "Witness": "results",
}


def __getattr__(name: str) -> Any:
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module 'vimcert.proof' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"vimcert.proof.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
