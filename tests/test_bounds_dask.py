"""Work budgets and Dask: same box budget, same numbers (runs, executors, worker counts)."""

from __future__ import annotations

import json
from functools import partial

import numpy as np
from conftest import run_cli

from tests.random_trees import random_revolute_tree
from vimcert.bounds.bnb.executor import DaskExecutor
from vimcert.bounds.bnb.maximise import maximise
from vimcert.bounds.workspace.c_h_zeta import c_h_bound, c_h_value
from vimcert.bounds.workspace.driver import workspace_bounds
from vimcert.bounds.workspace.engines import dH_enclosure
from vimcert.dynamics import build_dynamics
from vimcert.robot import Workspace, load_robot


def _ur5_problem() -> tuple[object, object, np.ndarray, np.ndarray]:
    robot = load_robot("ur5")
    dyn = build_dynamics(robot)
    ws = Workspace.from_robot(robot, vmax=1.0)
    enc = dH_enclosure(dyn)
    lo, hi = enc.reduce_box(np.asarray(ws.q_min), np.asarray(ws.q_max))  # type: ignore[attr-defined]
    return partial(c_h_bound, enc), partial(c_h_value, enc), lo, hi


def _same(a: object, b: object) -> None:
    for key in ("lower", "upper", "boxes", "active", "stopped", "decided"):
        assert getattr(a, key) == getattr(b, key), key
    assert np.array_equal(a.argmax, b.argmax)  # type: ignore[attr-defined]


def test_box_budget_is_exact_and_repeatable() -> None:
    bound, value, lo, hi = _ur5_problem()
    a = maximise(bound, value, lo, hi, max_boxes=1500, budget_s=1e6, batch=300)  # type: ignore[arg-type]
    b = maximise(bound, value, lo, hi, max_boxes=1500, budget_s=1e6, batch=300)  # type: ignore[arg-type]
    _same(a, b)
    assert a.stopped == "boxes" and 1200 < a.boxes <= 1500
    assert a.lower <= a.upper


def test_dask_two_workers_equals_serial() -> None:
    bound, value, lo, hi = _ur5_problem()
    kw = {"max_boxes": 3000, "budget_s": 1e6, "batch": 700}  # 1400 children: 3 chunks
    serial = maximise(bound, value, lo, hi, **kw)  # type: ignore[arg-type]
    with DaskExecutor(workers=2, processes=False) as ex:
        assert ex.workers == 2
        dask = maximise(bound, value, lo, hi, executor=ex, **kw)  # type: ignore[arg-type]
    _same(serial, dask)


def test_workspace_bounds_box_budget_with_dask() -> None:
    # a random 3-DoF tree on a box: rounds of more than one chunk (planar2 converges in
    # one box per quantity, which would never reach the workers)
    robot = random_revolute_tree(7, 3)
    dyn = build_dynamics(robot)
    ws = Workspace.from_robot(robot, q_min=[-2.0, -1.0, -3.0], q_max=[1.0, 2.5, 3.0], vmax=1.0)

    def doc(executor: object = None) -> dict[str, object]:
        wb = workspace_bounds(dyn, ws, 1e-3, max_boxes=6000, budget_s=1e6, executor=executor)  # type: ignore[arg-type]
        out = wb.to_dict()
        out.pop("time_s")
        for s in (out["c_H"], out["zeta"], out["H_eig"]["min"], out["H_eig"]["max"]):  # type: ignore[index]
            s.pop("time_s")
        return out

    serial = doc()
    assert serial["boxes"] <= 6000 and serial["stopped"] == "boxes"
    with DaskExecutor(workers=2, processes=False) as ex:
        assert json.dumps(doc(ex), sort_keys=True) == json.dumps(serial, sort_keys=True)


def test_cli_workers_match_serial() -> None:
    args = ("bounds", "--robot", "planar2", "--max-boxes", "4000", "--budget", "600", "--json")
    serial = run_cli(*args).json()
    dask = run_cli(*args, "--workers", "2").json()
    for key in ("c_H", "zeta"):
        assert serial[key]["upper"] == dask[key]["upper"]
        assert serial[key]["lower"] == dask[key]["lower"]


def test_cli_rejects_bad_work_options() -> None:
    for extra, needle in (
        (("--max-boxes", "0"), "--max-boxes"),
        (("--workers", "0"), "--workers"),
        (("--workers", "2", "--scheduler", "tcp://x:1"), "not both"),
    ):
        res = run_cli("bounds", "--robot", "planar2", *extra)
        assert res.code == 2 and needle in res.stderr
