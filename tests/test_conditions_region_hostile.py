"""Red team: the iss-weighted region keeps every joint in its box, also one H ignores.

Found by the red team: a 2-joint URDF (tests.random_urdf seed 5: two continuous joints,
the first a base joint, which H never depends on) designed with a narrow box on joint 1
(``|q_1| <= 0.01``) was certified with ``x0_max = 0.05`` because joint 1 had no facets:
an initial error inside the certified ball started outside the box, and the independent
Pinocchio simulation (:mod:`tests.pinocchio_closed_loop`) left it by 0.04 rad. Every joint now has
its facets. The true variant simulates from the certified ball's edge (inside the box
throughout); the false variant starts joint 1 just outside its box and is caught.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import run_cli

from tests.pinocchio_closed_loop import Run, simulate
from tests.random_urdf import random_urdf

pytestmark = pytest.mark.slow


def _design(tmp: Path) -> tuple[dict, pin.Model]:
    text = random_urdf(5, 2).text
    urdf = tmp / "r5.urdf"
    urdf.write_text(text)
    out = tmp / "g.yaml"
    args = ["design", "--urdf", str(urdf), "--vmax", "0.05,1", "--q-min", "-0.01,-3.14"]
    args += ["--q-max", "0.01,3.14", "--d-max", "0.0005", "-o", str(out), "--json"]
    res = run_cli(*args)
    assert res.code == 0, res.stderr
    assert json.loads(res.stdout)["certified"] is True
    return yaml.safe_load(out.read_text()), pin.buildModelFromXML(text)


def _run(g: dict, model: pin.Model, x0: np.ndarray, pump: bool) -> Run:
    r = g["region"]
    ws = g["workspace"]
    box = (np.array(ws["q_min"]), np.array(ws["q_max"]), np.array(ws["vmax"]))
    d = 0.999 * r["d_max"]

    def dist(t: float, e: np.ndarray, v: np.ndarray) -> np.ndarray:
        if not pump:
            return np.zeros(2)
        return d * v / max(float(np.linalg.norm(v)), 1e-12)  # pushes along the motion

    return simulate(
        model, np.array(g["K0"]), np.array(g["D"]), np.array(r["q_d"]), x0, dist, r, box,
        np.ones(2, dtype=bool), t_end=10.0, dt=0.005,
    )  # fmt: skip


def test_certified_region_keeps_the_base_joint_in_its_narrow_box(tmp_path: Path) -> None:
    g, model = _design(tmp_path)
    x0m = 0.999 * g["region"]["x0_max"]
    assert x0m < 0.01  # the certified ball fits in joint 1's box half width
    for x0, pump in (([x0m, 0, 0, 0], False), ([0, 0, x0m, 0], False), ([0, 0, x0m, 0], True)):
        run = _run(g, model, np.array(x0, dtype=float), pump)
        assert run.box_excess < 0 and run.speed_excess < 0 and run.bound_ratio <= 1, (x0, run)
    # false variant: the same check catches joint 1 started just outside its box
    run = _run(g, model, np.array([0.011, 0, 0, 0]), False)
    assert run.box_excess > 0
