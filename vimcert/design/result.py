"""A design's result: the gains, their certificate, how they were found, and the gains file.

:class:`DesignResult` is what :func:`vimcert.design.design_gains` returns;
:meth:`DesignResult.gains_document` is the content of the gains file
(:mod:`vimcert.design.gainsfile` writes and validates it) and
:meth:`DesignResult.from_outcome` the one assembly every design path ends with, where the
premise of every certificate (``H(q) > 0``, :func:`vimcert.dynamics.positivity.mass_matrix_positivity`)
is proved or the result is not certified.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from vimcert import __version__
from vimcert.conditions import Certificate, Gains, IssGain, WeightedRegion, condition_class
from vimcert.design.cegis import CegisOutcome
from vimcert.design.chain import ChainRecord
from vimcert.design.context import Context
from vimcert.design.iss_region import iss_region_dict
from vimcert.design.spec import DesignSpec
from vimcert.dynamics.positivity import mass_matrix_positivity
from vimcert.errors import CheckFailed
from vimcert.io import to_jsonable

__all__ = ["ASSUMPTIONS", "UNITS", "DesignResult", "search_table"]

#: Units of the numbers a design or verify document states (its ``units`` map); a
#: certified margin is an eigenvalue of the condition's matrices over the whole workspace
#: (the joint box ``q_min..q_max`` and the speed box ``|qdot_i| <= vmax_i``).
UNITS = {
    "q, q_min, q_max, q_d": "rad",
    "qd, vmax, v_max": "rad/s",
    "K0, K_lo, K_hi": "N m/rad",
    "D, theta": "N m s/rad",
    "eps, mu": "1/s",
    "margin": "iss: as P and Q (mixed N m/rad, kg m^2, 1/s); iss-weighted: kappa, 1/s",
    "margin_lower, required, worst_margin": "eigenvalue of the condition's matrices, "
    "smallest over the joint box and the speed box (the workspace)",
    "d_max": "N m (joint torque, ||d||_inf = sup_t |d(t)|_2)",
    "x0_max": "rad, rad/s (|x(0)|, x = (e, e'))",
    "gamma": "(rad, rad/s) per N m",
    "decay_rate": "1/s",
    "prismatic joints": "m, m/s, N/m, N s/m and N in place of rad, rad/s, N m/rad, "
    "N m s/rad and N m",
}


#: What every certified region assumes (stated in the table, the JSON and the gains file).
ASSUMPTIONS = [
    "set point q_d = box centre (qdot_d = 0) inside the joint box; the state stays in the box "
    "(proven for the certified region)",
    "joint speeds |qdot_i| <= vmax_i (proven for the certified region)",
    "K(t) symmetric with K_lo <= K(t) <= K_hi and Kdot <= 2 mu K (the controller must keep it)",
    "disturbance d(t) a joint torque [N m] with ||d||_inf = sup_t |d(t)|_2 (Euclidean norm over "
    "the joints, not the largest joint) below the certified bound",
    "rigid-body model H(q) of the URDF, controller Eq. (6): H e'' + D e' + K(t) e = d",
]


@dataclass(frozen=True)
class DesignResult:
    """A design: the gains, their certificate and how they were found.

    Attributes
    ----------
    robot
        The robot's name.
    workspace
        The workspace (joint box and speed bounds).
    spec
        The request.
    gains
        The designed gains.
    certificate
        The final certified workspace check.
    certified
        True only when that check is rigorous and holds.
    status
        ``"certified"`` or why not.
    iterations
        Counterexample-guided iterations.
    parameter
        The chosen alpha (paper) or eps (iss).
    table
        The search: ``{"alpha" or "eps", "objective", "status"}`` rows, sorted.
    solvers
        Final SDP with Clarabel and SCS, side by side.
    eq12
        The Eq. (12) certificate (paper conditions), or None.
    iss
        The ISS gain and region guarantees (``iss``), or None.
    objective
        The certified design's objective value.
    notes
        Messages for the user.
    history
        Per-iteration record of the loop.
    wall_s
        Total wall time.
    region
        ``iss-weighted``: the certified region, gain and decay rate, with units.
    tradeoff
        ``iss-weighted`` without a requirement: damping against certified ``|d|`` and gain.
    work
        The work counted (boxes, solves) and whether the clock guard fired.
    findings
        Computed facts about the condition worth stating (e.g. the paper's conditions
        certify an undamped arm).
    chain
        The reduced chain (``--lock``/``--joints``) the gains are for, or None for the
        whole robot; written to the gains file as ``selection``.
    wrench
        The wrench bound at a frame the requirement's ``|d|`` came from
        (:class:`vimcert.design.wrench.WrenchBound`), or None.
    """

    robot: str
    workspace: dict[str, Any]
    spec: DesignSpec
    gains: Gains
    certificate: Certificate
    certified: bool
    status: str
    iterations: int
    parameter: float
    table: list[dict[str, Any]]
    solvers: dict[str, Any]
    eq12: Certificate | None
    iss: IssGain | None
    objective: float
    notes: list[str] = field(default_factory=list)
    history: list[dict[str, Any]] = field(default_factory=list)
    wall_s: float = 0.0
    region: WeightedRegion | None = None
    tradeoff: list[dict[str, Any]] = field(default_factory=list)
    work: dict[str, Any] = field(default_factory=dict)
    findings: list[str] = field(default_factory=list)
    chain: ChainRecord | None = None
    wrench: Any = None
    mass_matrix: dict[str, Any] = field(default_factory=dict)

    @property
    def degenerate(self) -> dict[str, Any] | None:
        """Why the certified decay is too slow to sell (:mod:`vimcert.design.degenerate`)."""
        from vimcert.design.degenerate import degenerate_reason

        if not self.certified:
            return None
        decay = self.region.decay_rate if self.region is not None else None
        if decay is None and self.iss is not None:
            decay = self.iss.decay_rate
        return degenerate_reason(decay, self.gains.eps)

    def gains_document(
        self, *, robot_key: str = "robot", robot_value: str | None = None
    ) -> dict[str, Any]:
        """The gains file content (see :mod:`vimcert.design.gainsfile`)."""
        doc: dict[str, Any] = {robot_key: robot_value or self.robot}
        doc["workspace"] = {k: self.workspace[k] for k in ("q_min", "q_max", "v_max")}
        doc["workspace"]["vmax"] = doc["workspace"].pop("v_max")
        doc["condition"] = self.spec.condition
        doc.update(self.gains.to_dict())
        if self.chain is not None:
            doc["selection"] = self.chain.to_dict()
        margins = {self.spec.condition: self.certificate.to_dict()}
        if self.eq12 is not None:
            margins["paper-eq12"] = self.eq12.to_dict()
        key = f"{condition_class(self.spec.condition).parameter}_table"
        doc.update(
            {
                "status": self.status,
                "certified": self.certified,
                "iterations": self.iterations,
                "objective": self.objective,
                "structure": self.spec.structure,
                "design": {k: v for k, v in self.spec.to_dict().items() if k != "condition"},
                "margins": margins,
                "solvers": self.solvers,
                key: self.table,
                "notes": self.notes,
                "vimcert_version": __version__,
            }
        )
        if self.iss is not None:
            doc["iss"] = iss_region_dict(self.iss)
        if self.region is not None:
            doc["region"] = self.region.to_dict()
            doc["assumptions"] = ASSUMPTIONS
        if self.tradeoff:
            doc["tradeoff"] = self.tradeoff
        if self.spec.requirement.given:
            doc["requirement"] = self.spec.requirement.to_dict()
        if self.wrench is not None:
            doc["wrench"] = self.wrench.to_dict()
        if self.findings:
            doc["findings"] = self.findings
        doc["degenerate"] = self.degenerate
        doc["work"] = self.work
        doc["units"] = UNITS
        return to_jsonable(doc)

    @classmethod
    def from_outcome(
        cls,
        ctx: Context,
        spec: DesignSpec,
        outcome: CegisOutcome,
        *,
        status: str,
        parameter: float,
        table: list[dict[str, Any]],
        solvers: dict[str, Any],
        notes: list[str],
        eq12: Certificate | None = None,
        iss: IssGain | None = None,
        **extra: Any,
    ) -> DesignResult:
        """The result of a finished design loop: the one assembly every design path uses.

        ``outcome`` must hold gains and their certificate (the callers raise
        :class:`~vimcert.errors.InfeasibleDesign` before otherwise); ``extra`` sets the
        optional fields (``region``, ``tradeoff``, ``findings``, ``wall_s``, ``work``).
        """
        gains, cert = outcome.solution.gains, outcome.certificate
        if gains is None or cert is None:  # a caller's bug, not an input error
            raise CheckFailed("internal: a design result without certified gains")
        # every certificate's V needs H(q) > 0: without a proof of it nothing is certified
        positivity = mass_matrix_positivity(ctx.robot)
        if status == "certified" and not positivity.proved:
            status = "not certified: " + positivity.statement
        return cls(
            robot=ctx.robot.name,
            workspace=ctx.ws.to_dict(),
            spec=spec,
            gains=gains,
            certificate=cert,
            certified=status == "certified",
            status=status,
            iterations=outcome.iterations,
            parameter=parameter,
            table=table,
            solvers=solvers,
            eq12=eq12,
            iss=iss,
            objective=outcome.solution.objective,
            notes=notes,
            history=outcome.history,
            chain=_chain(ctx),
            mass_matrix=positivity.to_dict(),
            **extra,
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form: the gains document plus the loop's history and wall time."""
        return {
            **self.gains_document(),
            "mass_matrix": self.mass_matrix,
            "history": to_jsonable(self.history),
            "wall_s": self.wall_s,
        }


def search_table(tried: list[Any], chosen: Any, name: str) -> list[dict[str, Any]]:
    """The parameter search as rows: one per distinct point and slack, the chosen one marked.

    A point solved twice at the same slack (a re-search) is one row; the same point at
    another slack is another row, with its slack. ``chosen`` is the solution the
    certification loop started from (its row has ``"chosen": True``).

    Examples
    --------
    >>> from types import SimpleNamespace as S
    >>> st = S(objective=1.0, status="optimal")
    >>> a, b = S(parameter=0.5, slack=0.1, stats=st), S(parameter=0.5, slack=0.1, stats=st)
    >>> [r["chosen"] for r in search_table([a, b], b, "alpha")]
    [True]
    """
    rows: dict[tuple[Any, ...], dict[str, Any]] = {}
    for s in tried:
        point = tuple(s.parameter) if isinstance(s.parameter, tuple) else (s.parameter,)
        key = (*point, float(s.slack))
        row: dict[str, Any] = {name: point[0]}
        if len(point) > 1:
            row.update(kappa=point[1], beta_factor=point[2] if len(point) > 2 else None)
        row.update(
            slack=float(s.slack),
            objective=s.stats.objective,
            status=s.stats.status,
            chosen=bool(rows.get(key, {}).get("chosen")) or s is chosen,
        )
        rows[key] = rows.get(key) or row
        rows[key]["chosen"] = row["chosen"]
    return list(rows.values())


def _chain(ctx: Context) -> ChainRecord | None:
    """The gains file's record of a reduced chain; None when no joint is locked."""
    return ChainRecord.from_robot(ctx.robot) if ctx.robot.locked else None
