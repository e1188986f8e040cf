"""The budget of a design or verify call: WORK (boxes bounded, SDPs solved), plus a clock guard.

A :class:`Budget` counts work: boxes bounded by the certified checks (a
:class:`vimcert.conditions.enclosure.BoxCounter` that every branch and bound inside
:meth:`Budget.work` draws from) and SDP solves (:meth:`Budget.charge_solve`). Every decision a
design takes (stop the search, stop the loop, give a check its share) is made on these
counts, so the same inputs give the same certified numbers on any machine, loaded or not.

The wall clock is only an outer guard (``budget_s``): when it fires, the call stops and says
so (``guard_hit``); the numbers are then machine dependent, and the status says ``budget``.
A call whose budget ran out before the certificate was proved reports ``certified: false``.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator

from vimcert.conditions.enclosure import BoxCounter, box_allowance
from vimcert.errors import CheckFailed

__all__ = ["DEFAULT_BOXES", "DEFAULT_SOLVES", "Budget", "BudgetSpent"]

#: Default work budget of one call: boxes bounded by all certified checks together.
DEFAULT_BOXES = 4_000_000
#: Default work budget of one call: SDP solves.
DEFAULT_SOLVES = 400

#: Smallest wall-clock share handed to a certified check (the guard never reaches 0).
_MIN_SHARE_S = 1e-3


class BudgetSpent(CheckFailed):
    """The design stopped because its work budget ran out, not because anything binds (exit 1).

    Parameters
    ----------
    what
        The step the budget stopped (``"the kappa, eps search"``...).
    budget
        The exhausted budget (its :meth:`Budget.exhausted` names the counter and its flag).

    Examples
    --------
    >>> b = Budget(10.0, solves=1); b.charge_solve()
    >>> BudgetSpent("the search", b).message
    'budget: the work budget ran out in the search: --max-solves 1 (1 SDP solves used); raise --max-solves'
    """

    def __init__(self, what: str, budget: Budget) -> None:
        self.flag, used = budget.exhausted()
        self.what = what
        self.binding = f"the work budget ran out in {what}: {used}"
        self.suggestion = f"raise {self.flag}"
        super().__init__(f"budget: {self.binding}; {self.suggestion}")


class Budget:
    """Work counters (boxes, solves) and a wall-clock guard ``budget_s`` from construction.

    Parameters
    ----------
    budget_s
        The wall-clock guard [s].
    boxes
        Boxes the certified checks may bound together (None: unlimited).
    solves
        SDP solves allowed (None: unlimited).

    Examples
    --------
    >>> b = Budget(10.0, boxes=1000, solves=3)
    >>> b.charge_solve(); b.solves_left, b.spent
    (2, False)
    >>> b.affords(1000), b.affords(1001), b.allowance(5000)
    (True, False, 1000)
    >>> sub = b.sub(0.5); sub.boxes.left
    500
    >>> 0.0 < b.share(0.5) <= 5.0
    True
    """

    def __init__(
        self,
        budget_s: float,
        *,
        boxes: int | None = None,
        solves: int | None = None,
        _start: float | None = None,
    ) -> None:
        self.total_s = float(budget_s)
        self._start = time.perf_counter() if _start is None else _start
        self.boxes = None if boxes is None else BoxCounter(boxes)
        self.solves_total = solves
        self.solves_used = 0
        self._parent: Budget | None = None

    def elapsed(self) -> float:
        """Seconds since the budget started."""
        return time.perf_counter() - self._start

    def left(self) -> float:
        """Seconds left before the guard fires (negative once it has)."""
        return self.total_s - self.elapsed()

    @property
    def guard_hit(self) -> bool:
        """Whether the wall-clock guard has fired."""
        return self.left() <= 0.0

    @property
    def solves_left(self) -> int | None:
        """SDP solves left, or None when unlimited."""
        if self.solves_total is None:
            return None
        return max(self.solves_total - self.solves_used, 0)

    @property
    def work_spent(self) -> bool:
        """Whether a work counter (boxes or solves) is exhausted."""
        boxes_out = self.boxes is not None and self.boxes.spent
        return boxes_out or self.solves_left == 0

    @property
    def spent(self) -> bool:
        """Work exhausted or the guard fired: no new step starts."""
        return self.work_spent or self.guard_hit

    def exhausted(self) -> tuple[str, str]:
        """The counter that ran out: ``(its flag, what was used)``, solves before boxes."""
        if self.solves_left == 0:
            return (
                "--max-solves",
                f"--max-solves {self.solves_total} ({self.solves_used} SDP solves used)",
            )
        if self.boxes is not None and self.boxes.spent:
            root = self.boxes
            while root.parent is not None:  # a sub-budget's boxes count against the call's
                root = root.parent
            return "--max-boxes", f"--max-boxes {root.total} ({root.used} boxes used)"
        return "--budget", f"the wall-clock guard --budget {self.total_s:g} s fired"

    def affords(self, boxes: int) -> bool:
        """Whether a step of ``boxes`` boxes may start: not spent, and that many boxes left."""
        return not self.spent and (self.boxes is None or self.boxes.left >= boxes)

    def allowance(self, boxes: int) -> int:
        """``boxes``, or what is left of the box budget when less (never below 1)."""
        return max(boxes if self.boxes is None else min(boxes, self.boxes.left), 1)

    def charge_solve(self, count: int = 1) -> None:
        """Record ``count`` SDP solves (here and in the parent budget)."""
        self.solves_used += int(count)
        if self._parent is not None:
            self._parent.charge_solve(count)

    def share(self, fraction: float = 1.0) -> float:
        """A wall-clock guard for the next step: ``fraction`` of what is left (token minimum)."""
        return max(fraction * self.left(), _MIN_SHARE_S)

    def sub(self, fraction: float = 1.0) -> Budget:
        """A budget for one step: ``fraction`` of the boxes left, the same clock guard.

        Work done under the child is charged to this budget as well.
        """
        child = Budget(self.total_s, solves=self.solves_left, _start=self._start)
        if self.boxes is not None:
            child.boxes = BoxCounter(max(int(fraction * self.boxes.left), 1), parent=self.boxes)
        child._parent = self
        return child

    @contextlib.contextmanager
    def work(self) -> Iterator[Budget]:
        """Certified checks inside this block draw their boxes from this budget."""
        with box_allowance(self.boxes):
            yield self

    def summary(self) -> dict[str, object]:
        """What was used, for the JSON report (work counts are machine independent)."""
        return {
            "boxes_used": None if self.boxes is None else self.boxes.used,
            "boxes_total": None if self.boxes is None else self.boxes.total,
            "solves_used": self.solves_used,
            "solves_total": self.solves_total,
            "guard_s": self.total_s,
            "guard_hit": self.guard_hit,
        }
