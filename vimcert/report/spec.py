"""What a derivation's report contains beyond its own theorems: ``Derivation.declare_report``.

A derivation declares it with plain data (``P.declare_report(paper={...}, robot="planar2")``);
the report reads only the keys in :data:`KEYS`, each documented there and in
``docs/recipes/report-spec.md``. A section that needs a key the derivation did not declare is
left out of the report (see ``NEEDS`` in :mod:`vimcert.report.sections`); nothing in the report
is special to one paper: the title, the citation, the printed equations, the refutation
target, the robots, gain files and scenarios all come from here.

The declaration is read through the public loader (:func:`vimcert.proof.load_derivation`) and
cached by the derivation file's content, so an edited declaration is read again.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vimcert.errors import ReportInputError

__all__ = ["KEYS", "ReportSpec", "load_spec", "spec_from_derivation"]

#: Every key the report reads, with what it means.
KEYS: dict[str, str] = {
    "paper": "the audited paper: authors, title, venue, year, doi, and 'equations', a list of "
    "{number, rows: [[left, relation, right], ...] (LaTeX), theorem, steps, role, reading, check}",
    "findings": "the summary's findings in order: {kind: 'step'|'refute'|'theorem'|'corrected', "
    "step/theorem, text (with {verdict}), because, check, notes}",
    "refute": "a theorem whose statement is refuted by simulation: {target: "
    "'<derivation>/<theorem>', title, alpha, damping, hand: {amplitude, w}}",
    "corrected": "a certificate's physical requirements: {derivation (default: this one), "
    "robot, gains (a shipped example file)}",
    "design": "gain design and verification: {gains: {robot: example file}}",
    "scenarios": "simulations: [{name, figure}] (figure: the paper's figure redrawn, or absent)",
    "engineer": "designs to a requirement: {robot, paper_design: {setting: value} (the "
    "settings of report.sections.design_request.FLAGS), fig3: bool}",
    "claims": "claims against evidence: {fig3, fig5 (scenario names), design_robot, ids: "
    "{bound_step, rule_theorem, guideline_theorem, guideline_conditions, guideline_step}, "
    "rule_errors: {step: words}}",
    "runtime": "the run-time stiffness filter against an energy tank on the paper's Fig. 3 task "
    "and a UR5 task (vimcert.runtime.compare_filters): true to include it",
    "robot": "the robot of sampled model checks (e.g. Hdot = C + C^T)",
    "symmetry_step": "the step asking whether a rule's Kdot is symmetric",
    "witness_checks": "matrices evaluated exactly at a refuted step's counterexample: "
    "[{step, label, matrix, rule: {name: expression}, then}]",
}


@dataclass(frozen=True)
class ReportSpec:
    """A derivation's name, title and report declaration.

    Attributes
    ----------
    name
        The derivation's name (``Derivation(name, ...)``).
    title
        Its title ("" when none).
    entries
        The declared keys (a subset of :data:`KEYS`).
    premises
        Per theorem id: ``{"assumptions": [(label, SymPy matrix, strict)], "dynamics":
        [(lhs, rhs)], "conclusion": text}`` as the derivation declares them, for display.
    ranges
        Each scalar's declared range in words (``0 < alpha < 1``).
    names
        Display names of the derivation's symbols (``{"Hdot": "\\dot{H}"}``).
    """

    name: str
    title: str = ""
    entries: Mapping[str, Any] = field(default_factory=dict)
    premises: Mapping[str, Any] = field(default_factory=dict)
    ranges: tuple[str, ...] = ()
    names: Mapping[str, str] = field(default_factory=dict)

    def has(self, key: str) -> bool:
        """Whether ``key`` was declared."""
        return key in self.entries

    def get(self, key: str, default: Any = None) -> Any:
        """The value of ``key`` (``default`` when not declared)."""
        return self.entries.get(key, default)

    def section(self, key: str) -> dict[str, Any]:
        """A declared mapping (``{}`` when not declared)."""
        value = self.entries.get(key) or {}
        return dict(value) if isinstance(value, Mapping) else {}


def _check(name: str, entries: Mapping[str, Any]) -> None:
    unknown = sorted(set(entries) - set(KEYS))
    if unknown:
        raise ReportInputError(
            f"derivation {name}: unknown report entr{'y' if len(unknown) == 1 else 'ies'} "
            f"{', '.join(unknown)} (known: {', '.join(KEYS)})"
        )
    mappings = ("paper", "refute", "corrected", "design", "engineer", "claims")
    for key in mappings:
        if key in entries and not isinstance(entries[key], Mapping):
            raise ReportInputError(f"derivation {name}: report entry {key!r} must be a mapping")
    for key in ("findings", "scenarios", "witness_checks"):
        if key in entries and not isinstance(entries[key], list | tuple):
            raise ReportInputError(f"derivation {name}: report entry {key!r} must be a list")
    refute = entries.get("refute")
    if isinstance(refute, Mapping) and "/" not in str(refute.get("target", "")):
        raise ReportInputError(
            f"derivation {name}: report entry 'refute' needs target '<derivation>/<theorem>'"
        )


def spec_from_derivation(derivation: Any) -> ReportSpec:
    """The :class:`ReportSpec` of a loaded :class:`~vimcert.proof.Derivation`.

    Raises
    ------
    ReportInputError
        On a key the report does not read or a value of the wrong shape (exit 2).
    """
    entries = dict(getattr(derivation, "report_spec", {}) or {})
    _check(derivation.name, entries)
    return ReportSpec(derivation.name, str(derivation.title or ""), entries)


def _load(path: Path) -> dict[str, Any]:
    from vimcert.proof import load_derivation

    derivation, _ = load_derivation(str(path))
    spec = spec_from_derivation(derivation)
    premises = {
        t.id: {
            "assumptions": [(a.label, a.expr, bool(a.strict)) for a in t.assumptions],
            "dynamics": [(lhs, rhs) for lhs, rhs in t.dynamics_eqs],
            "conclusion": str(t.conclusion or ""),
        }
        for t in derivation.theorems
    }
    ranges = tuple(r.text(str(sym)) for sym, r in derivation.scalars.items())
    return {
        "name": spec.name,
        "title": spec.title,
        "entries": dict(spec.entries),
        "premises": premises,
        "ranges": ranges,
        "names": dict(derivation.tex),
    }


def load_spec(path: Path, cache: Any = None) -> ReportSpec:
    """The report declaration of the derivation file ``path`` (cached by its content).

    Parameters
    ----------
    path
        The derivation module.
    cache
        A :class:`~vimcert.report.cache.ReportCache` (None: not cached).
    """
    target = Path(path).resolve()
    if cache is None:
        data = _load(target)
    else:
        data = cache.get_or_compute(
            "report-spec", {"derivation": target.name}, ["proof", target], lambda: _load(target)
        )
    spec = ReportSpec(
        data["name"],
        data["title"],
        data["entries"],
        data.get("premises", {}),
        tuple(data.get("ranges", ())),
        data.get("names", {}),
    )
    _check(spec.name, spec.entries)
    return spec
