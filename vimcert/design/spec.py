"""What the user asks a design for: condition, structure, objective, floors, caps, budgets."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vimcert.conditions import condition_class, names
from vimcert.design.budget import DEFAULT_BOXES, DEFAULT_SOLVES
from vimcert.design.requirement import Requirement
from vimcert.errors import InputError
from vimcert.io import to_jsonable

__all__ = ["OBJECTIVES", "STRUCTURES", "DesignSpec"]

STRUCTURES = ("diagonal", "full")
#: Joint stiffnesses accepted by a design [N m/rad]: outside this the SDP data are nonsense.
K_PHYSICAL = (1e-6, 1e9)
OBJECTIVES = ("trace", "lambda-max", "damping-only")


@dataclass(frozen=True)
class DesignSpec:
    """A design request.

    Attributes
    ----------
    condition
        ``paper-eq37``, ``paper-eq34`` or ``iss``.
    structure
        ``diagonal`` (default) or ``full`` (symmetric) design variables.
    objective
        ``trace`` (``tr K + weight tr D``), ``lambda-max``
        (``lambda_max K + weight lambda_max D``) or ``damping-only`` (``tr D``, K at its floor).
    weight
        The weight ``w`` of D in the objective.
    k_min, k_max
        Paper conditions: floor and cap of the designed ``K0`` (``k_min I <= K0 <= k_max I``).
        ``iss``: the given stiffness envelope ``[k_min, k_max]`` (per joint; ``k_max``
        defaults to ``k_min``, constant stiffness).
    d_min, d_max
        Floor and cap of D.
    mu
        Stiffness growth rate bound ``Kdot <= 2 mu K``; through (12) it caps
        ``alpha <= 1/(1 + 2 mu)``.
    alpha
        Fixed alpha (paper conditions); None: grid search.
    eps
        Fixed eps (``iss``); None: line search.
    margin
        The ``iss`` margin ``c``.
    tol
        Absolute tolerance of the certified enclosures.
    budget_s
        Wall-time budget of the certification (all iterations together).
    max_iterations
        Cap on counterexample-guided iterations.
    samples
        Number of sampled configurations to start from (None: ``8 n + 1``).
    seed
        Seed of the sampling.
    requirement
        What the certified region must contain (``iss-weighted``).
    max_boxes, max_solves
        The work budget: boxes bounded by all certified checks, SDP solves.
    check_boxes
        The work budget of each certified check [boxes] (``vimcert verify`` gives its checks
        the same); None: :func:`vimcert.design.check.default_check_boxes` of the robot.
    """

    condition: str
    structure: str = "diagonal"
    objective: str = "trace"
    weight: float = 1.0
    k_min: tuple[float, ...] = (1.0,)
    k_max: tuple[float, ...] | None = None
    d_min: float = 0.0
    d_max: float | None = None
    mu: float = 0.0
    alpha: float | None = None
    eps: float | None = None
    margin: float = 0.01
    tol: float = 1e-3
    budget_s: float = 60.0
    max_iterations: int = 12
    samples: int | None = None
    seed: int = 0
    requirement: Requirement = field(default_factory=Requirement)
    max_boxes: int = DEFAULT_BOXES
    max_solves: int = DEFAULT_SOLVES
    check_boxes: int | None = None

    def __post_init__(self) -> None:
        if not condition_class(self.condition).designable:
            raise InputError(
                f"condition {self.condition!r} cannot be designed for; use "
                f"{', '.join(names(designable=True))} "
                "(paper-eq12 only caps alpha, through --kdot-max)"
            )
        if self.requirement.given and not condition_class(self.condition).has_region:
            raise InputError(
                f"{self.condition} states no region: a requirement (--d-max, --x0-max, ...) "
                "needs iss-weighted"
            )
        if self.structure not in STRUCTURES:
            raise InputError(f"structure {self.structure!r}; choose {' or '.join(STRUCTURES)}")
        if self.objective not in OBJECTIVES:
            raise InputError(f"objective {self.objective!r}; choose one of {', '.join(OBJECTIVES)}")
        checks = [
            (self.weight > 0, f"weight {self.weight:g} must be > 0"),
            (min(self.k_min) > 0, "k-min must be > 0 (stiffness is positive definite)"),
            (
                min(self.k_min) >= K_PHYSICAL[0] and max(self.k_max or self.k_min) <= K_PHYSICAL[1],
                f"k-min/k-max outside [{K_PHYSICAL[0]:g}, {K_PHYSICAL[1]:g}] N m/rad: not a "
                "physical joint stiffness (the SDP would be numerically meaningless)",
            ),
            (self.d_min >= 0, f"d-min {self.d_min:g} must be >= 0"),
            (self.mu >= 0, f"kdot-max {self.mu:g} must be >= 0"),
            (
                self.margin > 0 or not condition_class(self.condition).positive_margin,
                f"margin {self.margin:g} must be > 0",
            ),
            (self.tol > 0, "tol must be > 0"),
            (self.budget_s > 0, "budget must be > 0"),
            (self.max_iterations >= 1, "max-iterations must be >= 1"),
            (self.max_boxes >= 1, "max-boxes must be >= 1"),
            (self.max_solves >= 1, "max-solves must be >= 1"),
            (self.check_boxes is None or self.check_boxes >= 1, "check-boxes must be >= 1"),
            (self.alpha is None or 0 < self.alpha < 1, f"alpha {self.alpha} must be in (0, 1)"),
            (self.eps is None or self.eps > 0, f"eps {self.eps} must be > 0"),
        ]
        for ok, message in checks:
            if not ok:
                raise InputError(message)
        if self.k_max is not None and any(
            h < lo
            for h, lo in zip(
                self._vec(self.k_max, len(self.k_max)), self._vec(self.k_min, len(self.k_max))
            )
        ):
            raise InputError("--k-max must be >= --k-min for every joint")
        if self.d_max is not None and self.d_max < self.d_min:
            raise InputError(
                f"--damping-max {self.d_max:g} must be >= --damping-min {self.d_min:g}"
            )

    @staticmethod
    def _vec(values: tuple[float, ...], n: int) -> np.ndarray:
        if len(values) == 1:
            return np.full(n, float(values[0]))
        if len(values) != n:
            raise InputError(f"{len(values)} values given for {n} joints")
        return np.array(values, dtype=float)

    def k_lo(self, n: int) -> np.ndarray:
        """``diag(k_min)`` for ``n`` joints."""
        return np.diag(self._vec(self.k_min, n))

    def k_hi(self, n: int) -> np.ndarray | None:
        """``diag(k_max)``, or None."""
        return None if self.k_max is None else np.diag(self._vec(self.k_max, n))

    def to_dict(self) -> dict[str, object]:
        """JSON-safe form."""
        out = dict(self.__dict__)
        out["requirement"] = self.requirement.to_dict()
        return to_jsonable(out)
