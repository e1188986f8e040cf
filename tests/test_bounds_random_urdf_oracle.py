"""Certified workspace bounds against a sampled Pinocchio oracle on random URDFs.

The robots come from :func:`tests.random_urdf.random_urdf` (revolute, continuous and
prismatic joints, unnormalised axes, fixed joints, trees, tiny to large inertias, one-sided
limits) and go through vimcert's own URDF loader. The oracle is Pinocchio's RNEA and its
analytic derivatives (:mod:`tests.workspace_oracles`), sampled and polished by L-BFGS-B: a
certified side beaten by a sampled value beyond the float noise of that evaluation is a
soundness bug. The false variant shows the comparison bites: a certified side shrunk by
a few per cent is beaten on the same robots.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.random_urdf import random_urdf
from tests.workspace_oracles import Oracle, float_noise
from vimcert.bounds.workspace.driver import workspace_bounds
from vimcert.dynamics import build_dynamics
from vimcert.errors import InputError
from vimcert.robot import Workspace, load_urdf

#: (oracle key, WorkspaceBounds attribute, sense): the certified side is the upper one of
#: a maximum and the lower one of a minimum.
QUANTITIES = (
    ("c_H", "c_H", "max"),
    ("zeta", "zeta", "max"),
    ("lmin", "H_eig_min", "min"),
    ("lmax", "H_eig_max", "max"),
)


def _bounds(tmp: Path, seed: int, n: int, max_boxes: int) -> tuple[Any, pin.Model] | None:
    gen = random_urdf(seed, n)
    path = tmp / f"r{seed}_{n}.urdf"
    path.write_text(gen.text)
    try:
        robot = load_urdf(path)
    except InputError:
        return None  # refused as non-physical (e.g. H singular): not a bound to check
    wb = workspace_bounds(
        build_dynamics(robot),
        Workspace.from_robot(robot, vmax=1.0),
        budget_s=600,
        max_boxes=max_boxes,
    )
    return wb, pin.buildModelFromXML(gen.text)


def _violations(
    wb: Any, model: pin.Model, seed: int, shrink: float = 0.0, samples: int = 12
) -> list[str]:
    """Certified sides beaten by the oracle (each certified side moved inwards by ``shrink``)."""
    orc = Oracle(model, seed)
    out = []
    for key, attr, sense in QUANTITIES:
        s = getattr(wb, attr)
        val, arg = orc.extreme(wb.q_min, wb.q_max, key, sense, samples=samples)
        at = orc.at(arg)
        noise = float_noise(max(at["hscale"], at["dhscale"], abs(val)), model.nv)
        if not s.certified:
            continue
        if sense == "max":
            bound = s.upper * (1.0 - shrink)
            if val > bound + noise:
                out.append(f"{key}: certified upper {s.upper!r} < sampled {val!r} at {arg}")
        else:
            bound = s.lower * (1.0 + shrink) if s.lower > 0 else s.lower + shrink * abs(val)
            if val < bound - noise:
                out.append(f"{key}: certified lower {s.lower!r} > sampled {val!r} at {arg}")
    return out


def _check(tmp: Path, seed: int, n: int, max_boxes: int, samples: int) -> None:
    got = _bounds(tmp, seed, n, max_boxes)
    if got is None:
        return
    wb, model = got
    assert _violations(wb, model, seed, samples=samples) == []


@settings(
    max_examples=4, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(seed=st.integers(0, 10**6), n=st.integers(1, 3))
def test_certified_bounds_hold_on_random_urdfs(tmp_path: Path, seed: int, n: int) -> None:
    _check(tmp_path, seed, n, max_boxes=60, samples=8)


def test_a_shrunk_certified_side_is_beaten_false_variant(tmp_path: Path) -> None:
    """The oracle bites: move every certified side 20 % inwards and the samples beat it."""
    got = _bounds(tmp_path, 5, 2, max_boxes=3000)
    assert got is not None
    wb, model = got
    assert wb.all_certified  # every gap within tol = 1 %, far below the 20 % moved
    found = _violations(wb, model, 5, shrink=0.2, samples=64)
    assert len(found) == len(QUANTITIES), found


def test_constant_mass_matrix_bounds_are_tiny_not_zero_and_hold(tmp_path: Path) -> None:
    """Seed 211 (prismatic, prismatic, continuous about the COM): H is constant, so
    c_H = zeta = 0 exactly; Pinocchio's dH/dq is rounding noise (~1e-18 of ||H|| ~ 20), which
    the oracle's noise bound must absorb rather than report."""
    got = _bounds(tmp_path, 211, 3, max_boxes=100)
    assert got is not None
    wb, model = got
    assert wb.c_H.certified and 0.0 <= wb.c_H.upper < 1e-200
    assert _violations(wb, model, 211, samples=8) == []


@pytest.mark.slow
@settings(
    max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(seed=st.integers(0, 10**6), n=st.integers(1, 8))
def test_certified_bounds_hold_on_random_urdfs_slow(tmp_path: Path, seed: int, n: int) -> None:
    _check(tmp_path, seed, n, max_boxes=800, samples=32)
