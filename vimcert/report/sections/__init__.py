"""The report's sections, one builder module each, and the registry that orders them.

`SECTION_BUILDERS` lists the sections between the summary and the reproducibility section,
in reading order; each entry is ``(id, title, builder)`` and each builder takes the
:class:`~vimcert.report.context.BuildContext` and returns a
:class:`~vimcert.report.model.Section` (with ``facts`` for the summary and the sidecar).
`NEEDS` names the report entries (``Derivation.declare_report``, :mod:`vimcert.report.spec`)
a section needs; a derivation that does not declare them gets a report without that section.
A section not in `NEEDS` is in every report. The summary (first) and reproducibility (last)
are built after the others, from their facts.

Adding a section is one line in `SECTION_BUILDERS` (and one in `NEEDS` when it needs a
declared entry, one in `JOBS` when it has expensive parts to run in parallel); see
``docs/recipes/add-report-section.md``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from vimcert.report.context import BuildContext
from vimcert.report.jobs import Job
from vimcert.report.model import Section
from vimcert.report.sections.conclusions import build_conclusions
from vimcert.report.sections.corrected import build_corrected, corrected_jobs
from vimcert.report.sections.design import build_design, design_jobs
from vimcert.report.sections.engineer import build_engineer, engineer_jobs
from vimcert.report.sections.runtime_filter import build_runtime_filter, runtime_filter_jobs
from vimcert.report.sections.simulation import build_simulation, simulation_jobs
from vimcert.report.sections.steps import build_steps, steps_jobs
from vimcert.report.sections.summary import build_summary
from vimcert.report.sections.theorem2 import build_theorem2, theorem2_jobs

__all__ = [
    "JOBS",
    "NEEDS",
    "SECTION_BUILDERS",
    "SECTION_IDS",
    "applicable",
    "build_summary",
    "section_jobs",
]

Builder = Callable[[BuildContext], Section]

SECTION_BUILDERS: tuple[tuple[str, str, Builder], ...] = (
    ("steps", "The steps", build_steps),
    ("theorem2", "A theorem refuted", build_theorem2),
    ("corrected", "The corrected certificate", build_corrected),
    ("design", "Gain design", build_design),
    ("simulation", "Simulation", build_simulation),
    ("engineer", "Certified gains an engineer can use", build_engineer),
    ("runtime_filter", "The certificate at run time", build_runtime_filter),
    ("conclusions", "Claims against evidence", build_conclusions),
)

#: Section id -> the report entries it needs (all of them must be declared).
NEEDS: dict[str, tuple[str, ...]] = {
    "theorem2": ("refute",),
    "corrected": ("corrected",),
    "design": ("design",),
    "simulation": ("scenarios",),
    "engineer": ("engineer",),
    "runtime_filter": ("runtime",),
    "conclusions": ("claims",),
}

#: Section id -> its expensive computations as jobs (:mod:`vimcert.report.jobs`), computed
#: in parallel before the sections are built; a section without an entry computes in turn.
JOBS: dict[str, Callable[[BuildContext], list[Job]]] = {
    "steps": steps_jobs,
    "theorem2": theorem2_jobs,
    "corrected": corrected_jobs,
    "design": design_jobs,
    "simulation": simulation_jobs,
    "engineer": engineer_jobs,
    "runtime_filter": runtime_filter_jobs,
}


def applicable(declared: set[str] | frozenset[str]) -> tuple[tuple[str, str, Builder], ...]:
    """The entries of `SECTION_BUILDERS` whose `NEEDS` are all in ``declared``."""
    return tuple(e for e in SECTION_BUILDERS if set(NEEDS.get(e[0], ())) <= set(declared))


def section_jobs(ctx: BuildContext, section_ids: list[str]) -> list[Job]:
    """The jobs of the given sections, in reading order (no progress bar inside a job)."""
    quiet = dataclasses.replace(ctx, progress=None)
    return [job for sid in section_ids if sid in JOBS for job in JOBS[sid](quiet)]


#: Every section id a report can have, in reading order (a report has a subset).
SECTION_IDS: tuple[str, ...] = (
    "summary",
    *(s[0] for s in SECTION_BUILDERS),
    "reproducibility",
)
