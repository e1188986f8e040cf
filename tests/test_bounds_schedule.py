"""The work-driven scheduler of the workspace bounds: its policy, determinism and budget.

The policy is checked on stub searches whose gaps follow a known rule (each round goes to
the largest gap over tolerance, ties to the first, finished searches get nothing). On a
random 3-DoF revolute tree the real scheduler must spend at most its box budget, give
identical numbers twice and on a 2-worker Dask cluster, and keep every certified side on
the right side of values sampled with Pinocchio (an oracle that never saw vimcert's
enclosures).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest
from conftest import assert_one_line_error, run_inproc

from tests.random_trees import crba, dH_pinocchio, random_revolute_tree
from vimcert.bounds.bnb.executor import DaskExecutor
from vimcert.bounds.workspace.quantity import Quantity, c_h_quantity, h_eig_quantity, zeta_quantity
from vimcert.bounds.workspace.schedule import ROUND_BOXES, round_size, schedule
from vimcert.dynamics import build_dynamics
from vimcert.robot import Workspace


@dataclass
class _Stub:
    """A search whose gap shrinks by ``rate`` per round; finished below ``floor``."""

    gap: float
    rate: float
    floor: float = 0.0
    boxes: int = 1
    stopped: str = "boxes"
    steps: list[int] = field(default_factory=list)

    @property
    def finished(self) -> bool:
        return self.gap <= self.floor

    def step(self, limit: int | None, deadline: float | None, report: Any = None) -> str:
        assert limit is not None
        self.steps.append(limit - self.boxes)
        self.boxes = limit
        self.gap *= self.rate
        return "boxes"


def _stubs(
    gaps: list[float], rates: list[float], floors: list[float], costs: list[float] | None = None
) -> list[Quantity]:
    costs = costs or [1.0] * len(gaps)
    return [
        Quantity(f"q{i}", _Stub(g, r, f), 0.01, lambda res: res, c)  # type: ignore[arg-type]
        for i, (g, r, f, c) in enumerate(zip(gaps, rates, floors, costs))
    ]


def test_work_is_shared_by_the_static_cost_per_box() -> None:
    # equal gaps that never shrink: the shares follow the cost alone; q1's boxes cost 10
    # times q0's, so q0 gets about 10 times the boxes (equal work), not an equal count
    qs = _stubs([0.5, 0.5], [1.0, 1.0], [0.0, 0.0], costs=[1.0, 10.0])
    schedule(qs, max_boxes=2 + 110 * 100, budget_s=1e6, round_boxes=100)
    b0, b1 = qs[0].search.boxes, qs[1].search.boxes
    assert 9.0 <= b0 / b1 <= 11.0
    # false variant: without the costs the same run splits the boxes evenly
    even = _stubs([0.5, 0.5], [1.0, 1.0], [0.0, 0.0])
    schedule(even, max_boxes=2 + 110 * 100, budget_s=1e6, round_boxes=100)
    assert abs(even[0].search.boxes - even[1].search.boxes) <= 100


def test_every_quantity_gets_rounds_at_a_small_budget() -> None:
    # four stubs with the UR5's one-box gaps (min eig H vacuous, never shrinking): with
    # the default round size every one is branched at 1500 boxes
    qs = _stubs([1.0, 0.27, 0.56, 0.51], [1.0, 0.9, 0.9, 0.9], [0.0] * 4, [753, 49, 65, 137])
    run = schedule(qs, max_boxes=1500, budget_s=1e6)
    assert set(run.rounds) == {"q0", "q1", "q2", "q3"}
    assert all(q.search.boxes > 1 for q in qs) and run.boxes <= 1500
    # false variant: rounds of ROUND_BOXES give the whole budget to the first round
    old = _stubs([1.0, 0.27, 0.56, 0.51], [1.0, 0.9, 0.9, 0.9], [0.0] * 4, [753, 49, 65, 137])
    schedule(old, max_boxes=1500, budget_s=1e6, round_boxes=ROUND_BOXES)
    assert sum(q.search.boxes > 1 for q in old) == 1
    assert round_size(1500, 4) < 1500 // 4


def test_rounds_go_to_the_largest_gap_per_box_ties_to_the_first() -> None:
    qs = _stubs([0.04, 0.08, 0.02, 0.08], [0.5, 0.5, 0.5, 0.5], [0.0, 0.0, 0.0, 0.0])
    run = schedule(qs, max_boxes=4 + 7 * 100, budget_s=1e6, round_boxes=100)
    # gap/tol per box, every search at 1 box: 4, 8, 2, 8 -> q1 (tie with q3: the first);
    # q1 now 4/101 -> q3 -> q0 -> q2 (2/1); then 4/101 (q1, q3), 2/101 (q0), 1/101 (q2)
    # -> q1 -> 2/201 -> q3 -> q0 (2/101)
    assert run.rounds == ("q1", "q3", "q0", "q2", "q1", "q3", "q0")
    assert run.boxes == 704 and run.stopped == "boxes"
    # false variants: the largest gap alone (no "per box") gives round 4 to q1, not to q2
    # whose gap is the smallest; the smallest gap first would have started with q2
    assert run.rounds[3] == "q2" and run.rounds[0] != "q2"


def test_finished_searches_hand_on_their_budget_and_the_last_round_is_cut() -> None:
    qs = _stubs([1.0, 0.4], [0.5, 0.99], [0.3, 0.0])  # q0 finishes after two rounds
    run = schedule(qs, max_boxes=2 + 1050, budget_s=1e6, round_boxes=100)
    # 100/1 > 40/1 -> q0 (0.5 over 101 boxes) -> q1 (40/1) -> q0 (0.495 > 0.392), finished
    assert run.rounds[:3] == ("q0", "q1", "q0") and set(run.rounds[3:]) == {"q1"}
    assert run.boxes == 1052
    assert qs[1].search.steps[-1] == 50  # what was left, not a full round
    assert qs[0].search.stopped == "boxes" and qs[1].search.stopped == "boxes"


def test_time_only_budget_stops_with_time() -> None:
    qs = _stubs([1.0], [0.999], [0.0])
    run = schedule(qs, budget_s=0.05, round_boxes=10)
    assert run.stopped == "time" and qs[0].search.stopped == "time"
    assert len(run.rounds) > 1


def _tree() -> tuple[Any, Any, Workspace]:
    robot = random_revolute_tree(7, 3)
    ws = Workspace.from_robot(robot, q_min=[-2.0, -1.0, -3.0], q_max=[1.0, 2.5, 3.0], vmax=1.0)
    return robot, build_dynamics(robot), ws


def _quantities(dyn: Any, ws: Workspace, executor: Any = None) -> list[Quantity]:
    kw = {"tol": 1e-3, "executor": executor}
    return [
        h_eig_quantity(dyn, ws, "min", **kw),
        h_eig_quantity(dyn, ws, "max", **kw),
        c_h_quantity(dyn, ws, **kw),
        zeta_quantity(dyn, ws, **kw),
    ]


def _numbers(qs: list[Quantity]) -> str:
    out = {}
    for q in qs:
        d = dict(q.sandwich().to_dict())
        d.pop("time_s")
        out[q.name] = d
    return json.dumps(out, sort_keys=True)


MAX_BOXES = 2000


@pytest.fixture(scope="module")
def tree_run() -> tuple[Any, Workspace, list[Quantity], Any]:
    """One scheduled run on the tree (shared: building the searches costs seconds)."""
    robot, dyn, ws = _tree()
    qs = _quantities(dyn, ws)
    return robot, ws, qs, schedule(qs, max_boxes=MAX_BOXES, budget_s=1e6, round_boxes=256)


def test_same_box_budget_same_numbers_twice(tree_run: Any) -> None:
    robot, ws, first, run = tree_run
    second = _quantities(build_dynamics(robot), ws)
    again = schedule(second, max_boxes=MAX_BOXES, budget_s=1e6, round_boxes=256)
    assert run == again and _numbers(first) == _numbers(second)
    assert len(set(run.rounds)) >= 2  # the budget was shared, not spent on one quantity


@pytest.mark.slow
def test_two_dask_workers_equal_serial() -> None:
    # rounds of 2048 boxes: generations of up to 2048 children, 4 chunks on the workers
    _, dyn, ws = _tree()
    kw = {"max_boxes": 9000, "budget_s": 1e6, "round_boxes": 2048}
    serial = _quantities(dyn, ws)
    run = schedule(serial, **kw)  # type: ignore[arg-type]
    with DaskExecutor(workers=2, processes=False) as ex:
        on_dask = _quantities(dyn, ws, ex)
        assert schedule(on_dask, **kw) == run  # type: ignore[arg-type]
    assert _numbers(on_dask) == _numbers(serial)
    assert len(set(run.rounds)) >= 2


def test_budget_accounting_and_certified_sides_against_pinocchio(tree_run: Any) -> None:
    robot, ws, qs, run = tree_run
    s = {q.name: q.sandwich() for q in qs}
    assert run.boxes == sum(v.boxes for v in s.values()) <= MAX_BOXES
    assert run.stopped == "boxes"
    assert all(v.detail["stopped"] == ("converged" if v.converged else "boxes") for v in s.values())
    assert not all(v.converged for v in s.values())
    rng = np.random.default_rng(3)
    pts = rng.uniform(ws.q_min, ws.q_max, size=(200, 3))
    eig = np.array([np.linalg.eigvalsh(crba(robot, x)) for x in pts])
    dh = np.array([dH_pinocchio(robot, x) for x in pts])
    c_h = np.sum(np.max(np.abs(np.linalg.eigvalsh(dh)), axis=-1), axis=-1)
    u = rng.normal(size=(200, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    zeta = np.max(np.abs(np.linalg.eigvalsh(np.einsum("pi,piab->pab", u, dh))), axis=-1)
    slack = 1e-9
    assert s["H_eig_min"].lower <= np.min(eig[:, 0]) + slack
    assert s["H_eig_max"].upper >= np.max(eig[:, -1]) - slack
    assert s["c_H"].upper >= np.max(c_h) - slack
    assert s["zeta"].upper >= np.max(zeta) - slack
    # the sampled sides are attained: Pinocchio at the reported points agrees
    at = s["H_eig_min"].argmax
    assert s["H_eig_min"].upper == pytest.approx(np.linalg.eigvalsh(crba(robot, at))[0], rel=1e-9)


@pytest.mark.parametrize("value", ["third", "", "FIRST"])
def test_cli_order_bad_value_exits_2_with_one_line(
    value: str, capsys: pytest.CaptureFixture[str]
) -> None:
    res = run_inproc(capsys, "bounds", "--robot", "planar2", f"--order={value}", "--json")
    assert_one_line_error(res, 2, "--order")
    assert json.loads(res.stdout)["error"]["kind"] == "usage"
