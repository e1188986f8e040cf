"""The largest speed bound a condition certifies, by bisection on the certified check.

Every condition here is monotone in the speed bound: its matrices are ``M0 - s N(q, u)`` for
velocities ``s u`` with ``u`` a vertex of the unit box, and ``M0`` does not depend on ``s``;
if ``M0 - s N >= t I`` then ``M0 - s' N >= t I`` for ``0 <= s' <= s`` (the set of good ``s``
is an interval containing 0 whenever ``M0 >= t I``). So bisection over a uniform bound
``|qdot_i| <= v`` is sound: ``lo`` is always certified, ``hi`` always refuted at a sampled
state (re-evaluated with numpy) or uncertifiable within the budget.

Every decision of the bisection is work-counted: how many certified probes it makes
(``max_probes``), how many boxes each may bound (``probe_boxes``), and whether a probe's
verdict is "certified", "counterexample" or "not certified within its boxes". The wall clock
(``budget_s``) is only an outer guard: when it fires the bisection stops where it is, the
probe it interrupted is discarded (its verdict would depend on the machine's speed), and the
range says so (``guard_hit``).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from vimcert.conditions import Gains, StateBatch, active_joints, velocity_vertices
from vimcert.conditions.enclosure import capped_allowance
from vimcert.design.budget import Budget
from vimcert.io import to_jsonable

__all__ = [
    "VMAX_PROBES",
    "VmaxRange",
    "largest_vmax",
    "sampled_states",
    "violated_at",
    "with_vmax",
]

#: Default work budget of a bisection: certified probes.
VMAX_PROBES = 12


@dataclass(frozen=True)
class VmaxRange:
    """Result of :func:`largest_vmax`.

    Attributes
    ----------
    condition
        The condition.
    certified_vmax
        Largest uniform speed bound certified (0 when none; inf when every bound is).
    refuted_vmax
        Smallest bound found to fail (a sampled counterexample, or the budget), or inf.
    refuted_by
        ``"counterexample"`` (a state violates it), ``"budget"`` (not certified within the
        probe's box allowance) or ``"exact"``.
    steps
        Certified checks made.
    elapsed_s
        Wall time (informative only: no number above depends on it unless ``guard_hit``).
    guard_hit
        Whether the wall-clock guard stopped the bisection (the range is then valid but
        machine dependent; raise ``budget_s``).
    """

    condition: str
    certified_vmax: float
    refuted_vmax: float
    refuted_by: str
    steps: int
    elapsed_s: float
    guard_hit: bool = False

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        return to_jsonable(self.__dict__)


def with_vmax(ws: Any, v: float) -> Any:
    """A copy of the workspace with the uniform speed bound ``|qdot_i| <= v``."""
    return dataclasses.replace(ws, v_max=np.full(ws.n, float(v)))


def sampled_states(
    dyn: Any, ws: Any, count: int, *, seed: int = 0, max_vertices: int = 64
) -> StateBatch:
    """``count`` random configurations (plus the box centre) at velocity-box vertices."""
    rng = np.random.default_rng(seed)
    q = np.vstack(
        [0.5 * (ws.q_min + ws.q_max), rng.uniform(ws.q_min, ws.q_max, size=(count, ws.n))]
    )
    verts = velocity_vertices(ws.v_max, active_joints(dyn))
    if len(verts) > max_vertices:
        verts = verts[rng.choice(len(verts), size=max_vertices, replace=False)]
    Q = np.repeat(q, len(verts), axis=0)
    QD = np.tile(verts, (len(q), 1))
    return StateBatch.from_dynamics(dyn, Q, QD, with_dH=True)


def _refuted(
    condition: Any, gains: Gains, dyn: Any, ws: Any, required: float, samples: int
) -> bool:
    batch = sampled_states(dyn, ws, samples)
    return bool(np.min(condition.margin(batch, gains)) < required)


def violated_at(
    condition: Any, gains: Gains, dyn: Any, state: dict[str, Any] | None, required: float
) -> bool:
    """Whether the check's worst state violates the condition (re-evaluated with numpy)."""
    if state is None:
        return False
    q = np.atleast_2d(np.asarray(state["q"], dtype=float))
    qd = np.atleast_2d(np.asarray(state["qd"], dtype=float))
    batch = StateBatch.from_dynamics(dyn, q, qd, with_dH=True)
    return bool(np.min(condition.margin(batch, gains)) < required)


def largest_vmax(
    condition: Any,
    gains: Gains,
    dyn: Any,
    ws: Any,
    *,
    tol: float = 1e-3,
    budget_s: float = 60.0,
    rel_precision: float = 0.02,
    samples: int = 32,
    v_cap: float = 1e4,
    max_probes: int = VMAX_PROBES,
    probe_boxes: int = 2_000,
    known: str | None = None,
    max_boxes: int | None = None,
) -> VmaxRange:
    """Bisect on the certified check for the largest uniform speed bound.

    Parameters
    ----------
    condition
        A condition object (with ``certify`` and ``margin``).
    gains
        The gains.
    dyn, ws
        Dynamics and workspace (its joint box is kept; the speed bound varies).
    tol, budget_s
        Enclosure tolerance and the total budget of the bisection.
    rel_precision
        Stop when ``(hi - lo) / hi`` is below this.
    samples
        Sampled configurations used to find a refuting upper end.
    v_cap
        Give up growing the bracket above this speed (the range is then ``>= v_cap``).
    max_probes
        Work budget: at most this many certified checks. The bisection stops on this count,
        not on time, so the same inputs give the same range on any machine; ``budget_s`` is
        the outer wall-clock guard (each check may use what is left of it; when it fires
        the interrupted probe is discarded and ``guard_hit`` is set).
    probe_boxes
        Work budget of each certified check, in boxes (a check that needs more is "not
        certified", the same on every machine).
    known
        The verdict already obtained at the workspace's own (uniform) speed bound by the
        caller's check (``"certified"``, ``"counterexample"`` or ``"budget"``), reused
        instead of probed again: a floor or a ceiling of the bracket.
    max_boxes
        Work budget of the whole bisection in boxes (None: ``max_probes * probe_boxes``):
        each probe may bound ``min(probe_boxes, what is left)``, and the bisection stops
        when none is left. Cheap probes (a counterexample at the first box) cost little,
        so the probes go where the work is needed.

    Returns
    -------
    VmaxRange
    """
    start = time.perf_counter()
    required = condition.required_margin(gains)
    boxes = max_probes * probe_boxes if max_boxes is None else int(max_boxes)
    prober = _Prober(
        condition,
        gains,
        dyn,
        ws,
        tol,
        required,
        samples,
        Budget(budget_s),
        max_probes,
        probe_boxes,
        boxes,
    )

    def result(lo: float, hi: float, by: str) -> VmaxRange:
        return VmaxRange(
            condition.name,
            lo,
            hi,
            by,
            prober.steps,
            time.perf_counter() - start,
            prober.guard_hit,
        )

    crossing = _sampled_crossing(condition, gains, dyn, ws, required, samples, v_cap)
    if crossing is None:
        ok = prober.probe(v_cap) == "certified"
        return result(v_cap if ok else 0.0, float("inf"), "budget")
    s_lo, hi = crossing
    lo = 0.0
    refuted_by = "counterexample"
    v0 = float(np.max(ws.v_max))
    uniform = bool(np.all(ws.v_max == v0))
    if known is not None and uniform and v0 < hi:
        if known == "certified":
            lo = v0
        else:
            hi, refuted_by = v0, known
    lo, hi, refuted_by = _first_certified_below(prober, s_lo, lo, hi, refuted_by)
    return result(*_bisect(prober, lo, hi, refuted_by, rel_precision))


class _Prober:
    """The certified checks of one bisection, counted: probes, boxes, and the clock guard."""

    def __init__(
        self,
        condition: Any,
        gains: Gains,
        dyn: Any,
        ws: Any,
        tol: float,
        required: float,
        samples: int,
        guard: Budget,
        max_probes: int,
        probe_boxes: int,
        boxes_left: int,
    ) -> None:
        self.condition, self.gains, self.dyn, self.ws = condition, gains, dyn, ws
        self.tol, self.required, self.samples = tol, required, samples
        self.guard, self.max_probes, self.probe_boxes = guard, max_probes, probe_boxes
        self.boxes_left = boxes_left
        self.steps = 0
        self.guard_hit = False

    def probe(self, v: float) -> str | None:
        """``"certified"``, ``"counterexample"``, ``"budget"``, or None when the guard fired."""
        if self.steps >= self.max_probes or self.guard_hit or self.boxes_left <= 0:
            return None
        if self.guard.guard_hit:
            self.guard_hit = True
            return None
        self.steps += 1
        condition, gains, dyn = self.condition, self.gains, self.dyn
        # The probe's work is its box allowance; the clock is handed down only as the guard.
        with capped_allowance(min(self.probe_boxes, self.boxes_left)) as counter:
            cert = condition.certify(
                gains, dyn, with_vmax(self.ws, v), tol=self.tol, budget_s=self.guard.share()
            )
        self.boxes_left -= max(counter.used, 1)
        if self.guard.guard_hit:
            # interrupted by the clock: its verdict is machine dependent, so it is not used
            self.guard_hit = True
            return None
        if cert.certified:
            return "certified"
        if violated_at(condition, gains, dyn, cert.worst_state, self.required):
            return "counterexample"
        if _refuted(condition, gains, dyn, with_vmax(self.ws, v), self.required, self.samples):
            return "counterexample"
        return "budget"


def _sampled_crossing(
    condition: Any,
    gains: Gains,
    dyn: Any,
    ws: Any,
    required: float,
    samples: int,
    v_cap: float,
) -> tuple[float, float] | None:
    """The sampled bracket ``(s_lo, s_hi)`` of the speed where the margin first fails.

    ``s_hi`` is refuted by a sampled state (found by doubling the workspace's bound, then 30
    bisections, all cheap numpy); None when no speed up to ``v_cap`` is refuted.
    """
    hi = float(np.max(ws.v_max))
    while not _refuted(condition, gains, dyn, with_vmax(ws, hi), required, samples):
        hi *= 2.0
        if hi > v_cap:
            return None
    s_lo, s_hi = 0.0, hi
    for _ in range(30):
        mid = 0.5 * (s_lo + s_hi)
        if _refuted(condition, gains, dyn, with_vmax(ws, mid), required, samples):
            s_hi = mid
        else:
            s_lo = mid
    return s_lo, s_hi


def _first_certified_below(
    prober: _Prober, s_lo: float, lo: float, hi: float, refuted_by: str
) -> tuple[float, float, str]:
    """Certified probes stepping down from the sampled crossing until one certifies.

    A good lower end usually costs one or two certified checks this way.
    """
    for frac in (0.97, 0.9, 0.75, 0.5, 0.25, 0.1, 0.01):
        v = frac * s_lo
        if v >= hi:
            continue  # already refuted there
        if v <= lo:
            break  # already certified there
        verdict = prober.probe(v)
        if verdict is None:
            break
        if verdict == "certified":
            lo = v
            break
        hi, refuted_by = v, verdict
    return lo, hi, refuted_by


def _bisect(
    prober: _Prober, lo: float, hi: float, refuted_by: str, rel_precision: float
) -> tuple[float, float, str]:
    """Certified bisection of ``[lo, hi]`` to ``rel_precision`` (or until the work runs out)."""
    while lo > 0 and (hi - lo) / hi > rel_precision:
        mid = 0.5 * (lo + hi)
        verdict = prober.probe(mid)
        if verdict is None:
            break
        if verdict == "certified":
            lo = mid
        else:
            hi, refuted_by = mid, verdict
    return lo, hi, refuted_by
