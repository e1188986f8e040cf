"""Section 7, Reproducibility: versions, seeds, the budget profile, and per-section commands."""

from __future__ import annotations

import importlib.metadata
import platform
from collections.abc import Sequence

import vimcert
from vimcert.report.context import BuildContext
from vimcert.report.model import Code, Paragraph, Section, Table, paragraph

__all__ = ["LIBRARIES", "build_repro", "plain_value", "versions"]

#: Libraries whose versions can change a computed number, in the order shown: the ones vimcert
#: imports or hands a problem to (``tests/test_report_versions.py`` keeps the list so).
#: python-flint is not one: it is installed for speed (SymPy's exact arithmetic runs on it)
#: and changes no result (``vimcert derive`` gives the same
#: verdicts and evidence with SymPy's pure-Python ground types).
LIBRARIES = (
    "sympy",
    "numpy",
    "scipy",
    "casadi",
    "pin",
    "cvxpy",
    "clarabel",
    "scs",
    "matplotlib",
    "typst",
)


def versions() -> dict[str, str]:
    """vimcert, Python and every library in :data:`LIBRARIES` with its installed version."""
    out = {"vimcert": vimcert.__version__, "python": platform.python_version()}
    for name in LIBRARIES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def plain_value(value: object) -> str:
    """A setting in words: lists and maps without Python brackets, None as "not set"."""
    if value is None:
        return "not set (the engine's default)"
    if isinstance(value, dict):
        return ", ".join(f"{k}: {plain_value(v)}" for k, v in value.items()) or "none"
    if isinstance(value, list | tuple):
        return ", ".join(plain_value(v) for v in value) or "none"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return str(value)


def build_repro(ctx: BuildContext, sections: Sequence[Section], report_command: str) -> Section:
    """The reproducibility section for the already built ``sections``.

    Parameters
    ----------
    ctx
        The build context (profile, facts with the seeds each engine used).
    sections
        Sections 1-6, whose regeneration commands are listed.
    report_command
        The command that regenerates the whole report.
    """
    found = versions()
    version_table = Table(
        ("package", "version"), tuple((k, v) for k, v in found.items()), caption="Versions"
    )
    seeds = []
    for section_id, facts in ctx.facts.items():
        for key, value in sorted(facts.get("seeds", {}).items()):
            seeds.append((section_id, key, str(value)))
    seed_blocks: tuple[Paragraph | Table, ...] = (
        (Table(("section", "what", "seed"), tuple(seeds), caption="Random seeds"),)
        if seeds
        else (paragraph("No engine in this build reported a random seed."),)
    )
    profile = ctx.profile.to_dict()
    profile_table = Table(
        ("setting", "value"),
        tuple((k.replace("_", " "), plain_value(v)) for k, v in profile.items()),
        caption="Computation profile of this build",
    )
    commands = Table(
        ("section", "command"),
        (
            *(
                (s.title, Code(s.command) if s.command.startswith("vimcert ") else s.command or "-")
                for s in sections
            ),
            ("Whole report", Code(report_command)),
        ),
        caption="Commands that regenerate each section's evidence",
    )
    blocks = (
        paragraph(
            "Every number in this report was computed by the command shown with each section. "
            "The report is deterministic: the same inputs and versions give the same bytes. ",
            "One caveat: the certified checks of the Gain design section (the vmax bisection ",
            "and the counterexample-guided designs) still run under a wall-clock budget, so a ",
            "much slower machine can stop one earlier (shown as not decided, never as a ",
            "failure); each table and row prints the exact command that regenerates it.",
        ),
        paragraph("Profile: ", Code(ctx.profile.name), "."),
        profile_table,
        version_table,
        *seed_blocks,
        commands,
    )
    facts = {"versions": found, "profile": profile}
    ctx.facts["reproducibility"] = facts
    return Section(
        "reproducibility", "Reproducibility", blocks, command=report_command, facts=facts
    )
