"""Work-driven scheduling of several branch and bounds: rounds of boxes to the worst gap.

The searches advance in rounds of :data:`ROUND_BOXES` boxes. Each round goes to the
unfinished :class:`~vimcert.bounds.quantity.Quantity` with the largest gap relative to
its tolerance per box it has used (:attr:`~vimcert.bounds.quantity.Quantity.priority`),
ties to the first in the order given. So every quantity has its first round early, and
in the long run the boxes are shared in proportion to gap over tolerance: the quantity
furthest from its tolerance gets the most, none is starved. Measured: with the largest
gap over tolerance alone (no "per box"), a 60 s budget on the UR5 at load 5 went entirely
to min eig H (its gap stays near 100 % until its lower bound turns positive; c_H was left
at its one-box 56 %), and 600 s on the Panda gave min eig H 516097 boxes, still vacuous,
and the others one box each (c_H gap 96 %).

The choice reads the bound state only, never a clock, so with a box budget the same
inputs give the same numbers on any machine and with any executor; with only a
wall-clock budget the same policy runs until the time is up. A quantity that converges
stops taking rounds, so its share goes to the ones that need it.

Examples
--------
>>> from vimcert.bounds.quantity import c_h_quantity, zeta_quantity
>>> from vimcert.dynamics import build_dynamics
>>> from vimcert.robot import Workspace, load_robot
>>> robot = load_robot("planar2")
>>> dyn, ws = build_dynamics(robot), Workspace.from_robot(robot)
>>> qs = [c_h_quantity(dyn, ws), zeta_quantity(dyn, ws)]
>>> run = schedule(qs, max_boxes=2000, budget_s=60.0)
>>> run.boxes <= 2000, [q.sandwich().converged for q in qs]
(True, [True, True])
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

from vimcert.bounds.quantity import Quantity
from vimcert.progress import ProgressFn, report_progress

__all__ = ["ROUND_BOXES", "ScheduleRun", "schedule"]

#: Boxes per round: two generations of the default batch (2048 boxes bisected, 4096
#: children each), small enough that a converging quantity hands on its budget soon.
ROUND_BOXES = 8192


@dataclass(frozen=True)
class ScheduleRun:
    """What :func:`schedule` did.

    Attributes
    ----------
    boxes
        Boxes bounded by all the searches (the initial box of each included).
    rounds
        The name of the quantity each round went to, in order.
    stopped
        ``"converged"`` (every search finished), ``"boxes"`` or ``"time"``.
    """

    boxes: int
    rounds: tuple[str, ...]
    stopped: str


def schedule(
    quantities: Sequence[Quantity],
    *,
    max_boxes: int | None = None,
    budget_s: float = 60.0,
    progress: ProgressFn | None = None,
    t0: float | None = None,
    round_boxes: int = ROUND_BOXES,
) -> ScheduleRun:
    """Advance the searches of ``quantities`` round by round until done or out of budget.

    Parameters
    ----------
    quantities
        The quantities, in tie-breaking order; their searches are advanced in place.
    max_boxes
        Work budget over all of them, the boxes their searches have already bounded
        included (None: only the wall-clock guard).
    budget_s
        Wall-clock guard in seconds from ``t0`` (perf_counter; default: now). When it
        fires, every unfinished search reports ``stopped == "time"``.
    progress
        Progress callback.
    round_boxes
        Boxes per round.

    Returns
    -------
    ScheduleRun
    """
    start = time.perf_counter() if t0 is None else t0
    deadline = start + max(float(budget_s), 1e-9)
    used = sum(q.search.boxes for q in quantities)
    rounds: list[str] = []

    def report(description: str) -> None:
        done = (time.perf_counter() - start) / max(float(budget_s), 1e-9)
        if max_boxes is not None:
            done = max(done, used / max(max_boxes, 1))
        report_progress(progress, min(done, 0.99), 1.0, description)

    while True:
        pending = [q for q in quantities if not q.search.finished]
        if not pending:
            stopped = "converged"
            break
        if max_boxes is not None and max_boxes - used < 2:  # a split bounds two boxes
            stopped = "boxes"
            break
        if time.perf_counter() >= deadline:
            stopped = "time"
            break
        chosen = max(pending, key=lambda q: q.priority)  # the first of equals: fixed order
        before = chosen.search.boxes
        limit = before + round_boxes
        if max_boxes is not None:
            limit = min(limit, before + max_boxes - used)
        rounds.append(chosen.name)
        chosen.search.step(limit, deadline, report)
        used += chosen.search.boxes - before
    for q in quantities:
        if not q.search.finished:
            q.search.stopped = stopped  # why this one did not finish: the shared budget
    return ScheduleRun(boxes=used, rounds=tuple(rounds), stopped=stopped)
