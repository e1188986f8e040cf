"""Rounds computed ahead (bounds/bnb/lookahead.py): the same rounds, numbers and JSON as serial.

The look-ahead runs on an in-process executor that asks for it (its threads step forks of
the searches, the chunks evaluated in those threads), so the tests are fast and need no
cluster; a Dask run of the same schedule is in test_bounds_dask.py. Beside the real one,
a look-ahead that commits a round computed for another box limit (the last round, cut
by the budget) must be caught.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.random_trees import random_revolute_tree
from vimcert.bounds.bnb import lookahead
from vimcert.bounds.bnb.executor import SerialExecutor
from vimcert.bounds.bnb.maximise import Maximiser
from vimcert.bounds.workspace import schedule
from vimcert.bounds.workspace.driver import workspace_bounds
from vimcert.dynamics import build_dynamics
from vimcert.robot import Workspace


class _Parallel(SerialExecutor):
    """Serial evaluation that asks for look-ahead and accepts its keywords."""

    workers = 2
    lookahead = True

    def __init__(self) -> None:
        self.priorities: list[int] = []

    def run(
        self,
        task: Any,
        chunks: Sequence[Any],
        cost_us: float = 0.0,
        *,
        priority: int = 0,
        remote: bool = False,
        cancel: Any = None,
    ) -> Any:
        self.priorities.append(priority)
        return super().run(task, chunks, cost_us)


class _Recorded(lookahead.Lookahead):
    last: _Recorded | None = None

    def __init__(self, deadline: float) -> None:
        super().__init__(deadline)
        _Recorded.last = self


class _Stale(_Recorded):
    """Wrong on purpose: takes the round computed ahead whatever limit it was given."""

    def take(self, search: Maximiser, limit: int) -> str:
        ahead = self._ahead.get(id(search))
        return super().take(search, limit if ahead is None else ahead.limit)


def _doc(executor: Any, max_boxes: int) -> str:
    robot = random_revolute_tree(7, 3)
    dyn = build_dynamics(robot)
    ws = Workspace.from_robot(robot, q_min=[-2.0, -1.0, -3.0], q_max=[1.0, 2.5, 3.0], vmax=1.0)
    wb = workspace_bounds(dyn, ws, 1e-3, max_boxes=max_boxes, budget_s=1e6, executor=executor)
    out = wb.to_dict()
    out.pop("time_s")
    for s in (out["c_H"], out["zeta"], out["H_eig"]["min"], out["H_eig"]["max"]):
        s.pop("time_s")
    return json.dumps(out, sort_keys=True)


@pytest.fixture(scope="module")
def serial_doc() -> str:
    return _doc(None, 3000)


def test_rounds_computed_ahead_give_the_serial_json(
    serial_doc: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(schedule, "Lookahead", _Recorded)
    ex = _Parallel()
    assert _doc(ex, 3000) == serial_doc
    rec = _Recorded.last
    assert rec is not None and rec.taken_ahead > 0  # the look-ahead did run
    assert set(ex.priorities) == {lookahead.AHEAD_PRIORITY, lookahead.NEEDED_PRIORITY}
    assert json.loads(serial_doc)["boxes"] <= 3000


def _f(x: Any) -> Any:
    return np.sin(3 * x[:, 0]) + x[:, 1]


def _search() -> Maximiser:
    def bound(lo: Any, hi: Any) -> tuple[Any, Any]:  # Lipschitz bound of _f over a box
        w = hi - lo
        return _f(lo + 0.5 * w) + 1.5 * w[:, 0] + 0.5 * w[:, 1], w * np.array([3.0, 1.0])

    ex = _Parallel()
    return Maximiser(
        bound, _f, -np.ones(2), np.ones(2), samples=16, tol=1e-9, batch=64, executor=ex
    )


@settings(max_examples=8, deadline=None)
@given(st.lists(st.integers(2, 200), min_size=1, max_size=3))
def test_a_committed_fork_is_the_search_stepped_in_place(steps: list[int]) -> None:
    direct, forked = _search(), _search()
    for n in steps:
        direct.step(direct.boxes + n)
        twin = lookahead.fork(forked)
        before = (forked.boxes, forked.st.a_ub.copy())
        twin.step(forked.boxes + n)
        assert forked.boxes == before[0] and np.array_equal(forked.st.a_ub, before[1])
        lookahead.commit(forked, twin)
    a, b = direct.result(), forked.result()
    assert (a.lower, a.upper, a.boxes, a.active) == (b.lower, b.upper, b.boxes, b.active)
    assert np.array_equal(direct.st.a_lo, forked.st.a_lo)


@pytest.mark.parametrize("kind", [lookahead.Lookahead, _Stale])
def test_a_round_computed_for_another_limit_is_run_again(kind: type) -> None:
    direct, searched = _search(), _search()
    direct.step(200)
    with kind(1e18) as ahead:
        ahead.launch(searched, 500)  # a full round ahead; the budget then cuts it to 200
        stopped = ahead.take(searched, 200)
    same = (searched.boxes, searched.result().upper) == (direct.boxes, direct.result().upper)
    if kind is _Stale:  # the wrong variant commits the 500-box round: caught
        assert not same and searched.boxes > 200
    else:
        assert same and stopped == direct.stopped and ahead.run_when_chosen == 1
