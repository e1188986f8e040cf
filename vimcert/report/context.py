"""What every section builder receives: the options, the budget profile, the cache, and
the facts earlier sections computed.

Sections import the engines they use directly: a missing engine is a broken install, not
a degraded report.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vimcert.progress import ProgressFn
from vimcert.report.cache import ReportCache
from vimcert.report.spec import ReportSpec

__all__ = ["PROFILES", "BuildContext", "Profile"]


@dataclass(frozen=True)
class Profile:
    """Computation budget of one report build, recorded in the report.

    Attributes
    ----------
    name
        ``"full"`` (the committed audit) or ``"quick"`` (tests, smoke runs).
    sim_horizon_scale
        Fraction of each paper scenario's horizon that is simulated.
    sim_dt
        Simulation step for the paper scenarios (None: the scenario's own).
    refute_horizon_s
        Horizon of the Theorem 2 counterexample.
    bounds_budget_s
        Wall-clock guard [s] of every certified computation (bounds, designs, verify): only
        a guard, never what decides a number; the work budgets below decide them.
    design_robots
        Robots of the gain-design section.
    design_skip
        ``"robot:condition"`` designs not run under this profile (too slow for a report
        build); the section says so.
    work_boxes
        Work budget in boxes per robot: the gain designs' ``--max-boxes`` (and the certified
        workspace bounds'), so a design stops at the same place on any machine.
    vmax_boxes
        Work budget of each vmax bisection per robot, in boxes over all its probes
        (``--vmax-boxes``; not set: the default of 2000 per probe).
    """

    name: str
    sim_horizon_scale: float
    sim_dt: float | None
    refute_horizon_s: float
    bounds_budget_s: float
    design_robots: tuple[str, ...] = ("planar2", "ur5")
    design_skip: tuple[str, ...] = ()
    work_boxes: tuple[tuple[str, int], ...] = ()
    vmax_boxes: tuple[tuple[str, int], ...] = ()

    def boxes_for(self, robot: str) -> int:
        """The box budget of ``robot``'s designs (the design default when not set)."""
        from vimcert.design.budget import DEFAULT_BOXES

        return dict(self.work_boxes).get(robot, DEFAULT_BOXES)

    def vmax_boxes_for(self, robot: str) -> int | None:
        """The box budget of ``robot``'s vmax bisections (None: the default)."""
        return dict(self.vmax_boxes).get(robot)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe view."""
        return {
            "name": self.name,
            "sim_horizon_scale": self.sim_horizon_scale,
            "sim_dt": self.sim_dt,
            "refute_horizon_s": self.refute_horizon_s,
            "bounds_budget_s": self.bounds_budget_s,
            "design_robots": list(self.design_robots),
            "design_skip": list(self.design_skip),
            "work_boxes": dict(self.work_boxes),
            "vmax_boxes": dict(self.vmax_boxes),
        }


PROFILES: dict[str, Profile] = {
    # The certified iss design of the 6-DoF arm takes over ten minutes on two cores (its own
    # figure in `vimcert bench --area design`), so the report leaves it to that command.
    # The 6-DoF arm's work is capped (a box encloses 64 velocity vertices there, 4 on the
    # 2-link arm): its designs stop after 1000 boxes and each vmax bisection after 4000,
    # the same on every machine; the 900 s guard is far above what that work takes.
    "full": Profile(
        "full",
        1.0,
        None,
        400.0,
        900.0,
        ("planar2", "ur5"),
        ("ur5:iss",),
        work_boxes=(("ur5", 1000),),
        vmax_boxes=(("ur5", 4000),),
    ),
    "quick": Profile("quick", 0.05, 1e-3, 100.0, 900.0, ("planar2",)),
}


@dataclass
class BuildContext:
    """Shared state of one report build.

    Attributes
    ----------
    derivation
        The derivation's name or path as the user gave it.
    derivation_name
        Its file-safe name (the report's base name).
    profile
        Computation budget.
    cache
        The section cache.
    progress
        Progress callback for long sections.
    facts
        Facts per section id, filled in as sections are built (the summary reads them).
    derivation_path
        The derivation's file.
    spec
        What the derivation declared for its report (:mod:`vimcert.report.spec`).
    """

    derivation: str
    derivation_name: str
    profile: Profile
    cache: ReportCache
    progress: ProgressFn | None = None
    facts: dict[str, dict[str, Any]] = field(default_factory=dict)
    derivation_path: Path | None = None
    spec: ReportSpec = field(default_factory=lambda: ReportSpec(""))
