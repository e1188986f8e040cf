"""An audited paper, as a derivation declares it: its bibliographic record and its numbered
equations as it prints them.

A derivation declares the paper with ``P.declare_report(paper={...})``; the equations are
transcribed in the LaTeX subset of :mod:`vimcert.report.tex` (display only: no verdict comes
from here). Each entry names the kernel steps that check it and says how the kernel's form
relates to the printed one; where that relation is an identity, a report-side check of
:mod:`vimcert.report.equivalences` has the kernel verify it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from vimcert.errors import ReportInputError

__all__ = ["Paper", "PaperEquation", "equations_from_spec", "paper_from_spec"]


@dataclass(frozen=True)
class Paper:
    """Bibliographic record of the audited paper."""

    authors: str
    title: str
    venue: str
    year: int
    doi: str

    @property
    def citation(self) -> str:
        """One-line citation."""
        venue = f", {self.venue}" if self.venue else ""
        doi = f" doi:{self.doi}" if self.doi else ""
        return f'{self.authors}, "{self.title}"{venue}, {self.year}.{doi}'


Row = tuple[str, str, str]


@dataclass(frozen=True)
class PaperEquation:
    """One numbered equation of the paper.

    Attributes
    ----------
    number
        The paper's equation number (``"18"``).
    rows
        The printed equation, one ``(left, relation, right)`` LaTeX triple per line.
    theorem
        The kernel theorem whose steps check it ("" when none does).
    steps
        Kernel step ids (or premise ids) that check it, in order.
    reading
        How the kernel's form relates to the printed one.
    check
        Id of a report-side kernel check of that relation (``vimcert.report.equivalences``).
    role
        What the equation is when it is not a claim the kernel checks: ``definition``,
        ``hypothesis``, ``assumption``, ``model property``, ``data``, ``conclusion``,
        ``arithmetic`` ("" for a claim checked by its steps).
    arithmetic
        For an arithmetic claim: ``(tex, expression, value)`` triples, each checked exactly.
    """

    number: str
    rows: tuple[Row, ...]
    theorem: str = ""
    steps: tuple[str, ...] = ()
    reading: str = ""
    check: str = ""
    role: str = ""
    arithmetic: tuple[tuple[str, str, str], ...] = ()


def paper_from_spec(entry: Mapping[str, Any]) -> Paper:
    """The :class:`Paper` of a derivation's ``paper`` report entry (see :mod:`vimcert.report.spec`).

    Raises
    ------
    ReportInputError
        When a field is missing or of the wrong type (exit 2).
    """
    try:
        return Paper(
            authors=str(entry["authors"]),
            title=str(entry["title"]),
            venue=str(entry.get("venue", "")),
            year=int(entry["year"]),
            doi=str(entry.get("doi", "")),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise ReportInputError(
            f"report entry 'paper': needs authors, title and year ({exc})"
        ) from exc


def equations_from_spec(entry: Mapping[str, Any]) -> tuple[PaperEquation, ...]:
    """The printed equations of a ``paper`` report entry, in the paper's order.

    Raises
    ------
    ReportInputError
        When an equation has no number or a row is not ``[left, relation, right]``.
    """
    out: list[PaperEquation] = []
    for i, raw in enumerate(entry.get("equations", []) or []):
        try:
            rows = tuple((str(a), str(b), str(c)) for a, b, c in raw["rows"])
            out.append(
                PaperEquation(
                    number=str(raw["number"]),
                    rows=rows,
                    theorem=str(raw.get("theorem", "")),
                    steps=tuple(str(s) for s in raw.get("steps", ())),
                    reading=str(raw.get("reading", "")),
                    check=str(raw.get("check", "")),
                    role=str(raw.get("role", "")),
                    arithmetic=tuple(
                        (str(t), str(e), str(v)) for t, e, v in raw.get("arithmetic", ())
                    ),
                )
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ReportInputError(
                f"report entry 'paper': equation {i + 1} needs a number and rows of "
                f"[left, relation, right] ({exc})"
            ) from exc
    return tuple(out)
