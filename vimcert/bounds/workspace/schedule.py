"""Work-driven scheduling of several branch and bounds: rounds of boxes to the worst gap.

The searches advance in rounds of boxes. Each round goes to the unfinished
:class:`~vimcert.bounds.workspace.quantity.Quantity` with the largest gap relative to its tolerance
per unit of work it has used (:attr:`~vimcert.bounds.workspace.quantity.Quantity.priority`: the boxes
it has bounded times its static cost per box, :mod:`vimcert.bounds.workspace.cost_model`), ties to
the first in the order given. In the long run the *work* is shared in proportion to gap
over tolerance: the quantity furthest from its tolerance gets the most, and a quantity
with expensive boxes (min eig H's congruence bound) does not take the time of the cheap
ones: with the largest gap over tolerance alone (no "per box"), the whole budget goes to
min eig H, whose gap stays near 100 % until its lower bound turns positive
(``docs/bounds-tuning.md`` has the figures).

A round is :data:`ROUND_BOXES` boxes, or with a box budget a :data:`ROUNDS_PER_QUANTITY`-th
of each quantity's even share of it (at least :data:`MIN_ROUND_BOXES`): so every quantity
gets branch and bound at any budget (with fixed rounds a small budget went to one quantity).

The choice reads the bound state and the static costs only, never a clock, so with a box
budget the same inputs give the same numbers on any machine and with any executor; with
only a wall-clock budget the same policy runs until the time is up. A quantity that
converges stops taking rounds, so its share goes to the ones that need it.

On a cluster (an executor with ``lookahead``, :class:`~vimcert.bounds.bnb.executor.DaskExecutor`
with two workers or more) the next round of every unfinished quantity is computed ahead
while the chosen one runs (:mod:`vimcert.bounds.bnb.lookahead`); the choices are the same,
made from the committed states, and each round is taken only when chosen and with the
limit chosen, so the rounds and every number are those of the serial schedule.

Examples
--------
>>> from vimcert.bounds.workspace.quantity import c_h_quantity, zeta_quantity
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

from vimcert.bounds.bnb.lookahead import Lookahead, parallel
from vimcert.bounds.workspace.quantity import Quantity
from vimcert.progress import ProgressFn, report_progress

__all__ = [
    "MIN_ROUND_BOXES",
    "ROUNDS_PER_QUANTITY",
    "ROUND_BOXES",
    "ScheduleRun",
    "round_size",
    "schedule",
]

#: Largest round: two generations of the default batch (2048 boxes bisected, 4096
#: children each), small enough that a converging quantity hands on its budget soon.
ROUND_BOXES = 8192

#: With a box budget, each quantity's even share of it is cut into at least this many
#: rounds, so the shares can follow the gaps even on small budgets.
ROUNDS_PER_QUANTITY = 8

#: Smallest round (32 bisections).
MIN_ROUND_BOXES = 64


def round_size(max_boxes: int | None, quantities: int, largest: int = ROUND_BOXES) -> int:
    """Boxes per round for a budget of ``max_boxes`` over ``quantities`` searches.

    Examples
    --------
    >>> round_size(None, 4), round_size(1500, 4), round_size(60000, 4), round_size(10**7, 4)
    (8192, 64, 1875, 8192)
    """
    if max_boxes is None:
        return largest
    share = max_boxes // max(ROUNDS_PER_QUANTITY * quantities, 1)
    return int(min(largest, max(MIN_ROUND_BOXES, share)))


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
    round_boxes: int | None = None,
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
        Boxes per round (default: :func:`round_size`).

    Returns
    -------
    ScheduleRun
    """
    start = time.perf_counter() if t0 is None else t0
    deadline = start + max(float(budget_s), 1e-9)
    used = sum(q.search.boxes for q in quantities)
    rounds: list[str] = []
    if round_boxes is None:
        round_boxes = round_size(max_boxes, len(quantities))

    def report(description: str) -> None:
        done = (time.perf_counter() - start) / max(float(budget_s), 1e-9)
        if max_boxes is not None:
            done = max(done, used / max(max_boxes, 1))
        report_progress(progress, min(done, 0.99), 1.0, description)

    def limit_of(q: Quantity) -> int:
        limit = q.search.boxes + round_boxes
        return limit if max_boxes is None else min(limit, q.search.boxes + max_boxes - used)

    ahead = Lookahead(deadline) if parallel(quantities) else None
    try:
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
            before, limit = chosen.search.boxes, limit_of(chosen)
            rounds.append(chosen.name)
            if ahead is None:
                chosen.search.step(limit, deadline, report)
            else:
                # the others' next rounds run while this one does; each is taken only
                # when (and if) this same loop chooses it, with the same limit
                # (unless the budget left after this round is less than a round: then a
                # later round is cut short, so one computed now would never be taken)
                left = None if max_boxes is None else max_boxes - used - (limit - before)
                for q in pending:
                    if q is not chosen and (left is None or left >= round_boxes):
                        ahead.launch(q.search, limit_of(q))
                ahead.take(chosen.search, limit)
                search = chosen.search
                report(f"{search.label}: gap {search.gap:.2%}, {search.st.a_ub.size} boxes")
            used += chosen.search.boxes - before
    finally:
        if ahead is not None:
            ahead.close()
    for q in quantities:
        if not q.search.finished:
            q.search.stopped = stopped  # why this one did not finish: the shared budget
    return ScheduleRun(boxes=used, rounds=tuple(rounds), stopped=stopped)
