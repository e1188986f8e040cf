"""The report's sections, one builder module each.

`SECTION_BUILDERS` lists sections 2-7 in order; each builder takes the
:class:`~vimcert.report.context.BuildContext` and returns a
:class:`~vimcert.report.model.Section` (with ``facts`` for the summary and the sidecar).
The summary (section 1) and reproducibility (section 8) are built after them, from
their facts.
"""

from __future__ import annotations

from collections.abc import Callable

from vimcert.report.context import BuildContext
from vimcert.report.model import Section
from vimcert.report.sections.conclusions import build_conclusions
from vimcert.report.sections.corrected import build_corrected
from vimcert.report.sections.design import build_design
from vimcert.report.sections.engineer import build_engineer
from vimcert.report.sections.runtime_filter import build_runtime_filter
from vimcert.report.sections.simulation import build_simulation
from vimcert.report.sections.steps import build_steps
from vimcert.report.sections.summary import build_summary
from vimcert.report.sections.theorem2 import build_theorem2

__all__ = ["SECTION_BUILDERS", "SECTION_IDS", "build_summary"]

SECTION_BUILDERS: tuple[tuple[str, str, Callable[[BuildContext], Section]], ...] = (
    ("steps", "The steps", build_steps),
    ("theorem2", "Theorem 2 refuted", build_theorem2),
    ("corrected", "The corrected certificate", build_corrected),
    ("design", "Gain design", build_design),
    ("simulation", "Simulation", build_simulation),
    ("engineer", "Certified gains an engineer can use", build_engineer),
    ("runtime_filter", "The certificate at run time", build_runtime_filter),
    ("conclusions", "Claims against evidence", build_conclusions),
)

#: Every section id of a report, in reading order.
SECTION_IDS: tuple[str, ...] = (
    "summary",
    *(s[0] for s in SECTION_BUILDERS),
    "reproducibility",
)
