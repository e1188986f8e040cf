"""The nested (Horner) enclosure of H's trigonometric polynomial against Pinocchio.

Random URDFs (:func:`tests.random_urdf.random_urdf`, revolute and continuous joints) through
vimcert's loader; H's polynomial and its dH/dq stack are enclosed over random boxes by
:class:`~vimcert.bounds.trig.nested.NestedForm`, and Pinocchio's H and dH/dq (RNEA and its
analytic derivatives, :func:`tests.random_urdf.mass_matrix_and_derivatives`) at points of
each box must lie inside, up to the float noise of Pinocchio's evaluation. The false
variant cuts the nested enclosure to half its width and the same samples fall outside.
The nested form must also lie inside the monomial sum's enclosure (subdistributivity),
and the compiled loop and the NumPy levels must agree to rounding.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.random_urdf import mass_matrix_and_derivatives, random_urdf
from tests.workspace_oracles import float_noise
from vimcert.bounds.trig import nested
from vimcert.bounds.trig.enclosure import TrigStackEnclosure
from vimcert.bounds.trig.nested import NestedForm
from vimcert.bounds.trig.stacking import stack_polys
from vimcert.dynamics import build_dynamics
from vimcert.errors import InputError
from vimcert.robot import load_urdf

KINDS = ("revolute", "continuous")


def _case(tmp: Path, seed: int, n: int, half: float, boxes: int = 3):
    """(nested form of the stack [H, dH/dq_0..], boxes lo, hi, sampled stack values, noise)."""
    gen = random_urdf(seed, n, kinds=KINDS)
    path = tmp / f"n{seed}_{n}.urdf"
    path.write_text(gen.text)
    try:
        robot = load_urdf(path)
    except InputError:
        return None  # refused as non-physical: not an enclosure to check
    dyn = build_dynamics(robot)
    poly = TrigStackEnclosure.fit_upper(dyn.H_expr, dyn.q)
    assert poly is not None  # revolute joints only: H is a trigonometric polynomial
    stack = stack_polys([poly] + [poly.derivative(j) for j in range(dyn.n)])
    model = pin.buildModelFromXML(gen.text)
    rng = np.random.default_rng(seed)
    centre = rng.uniform(-np.pi, np.pi, (boxes, dyn.n))
    lo, hi = centre - half, centre + half
    iu = np.triu_indices(dyn.n)
    vals, noise = [], []
    for b in range(boxes):
        pts = np.vstack([lo[b] + (hi[b] - lo[b]) * rng.uniform(size=(12, dyn.n)), lo[b], hi[b]])
        rows = []
        for x in pts:
            h, dh = mass_matrix_and_derivatives(model, robot.joint_names, x)
            rows.append(np.concatenate([h[iu]] + [dh[i][iu] for i in range(dyn.n)]))
        v = np.array(rows)
        vals.append(v)
        noise.append(float_noise(float(np.abs(v).max()), dyn.n))
    return NestedForm.of(stack), lo, hi, vals, np.array(noise)


def _outside(lo_e: np.ndarray, hi_e: np.ndarray, vals: list, noise: np.ndarray) -> int:
    return sum(
        int(np.sum((v < lo_e[b] - noise[b]) | (v > hi_e[b] + noise[b]))) for b, v in enumerate(vals)
    )


@settings(
    max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 3), half=st.floats(0.01, 1.6))
def test_nested_enclosure_holds_pinocchio_on_random_urdfs(
    tmp_path: Path, seed: int, n: int, half: float
) -> None:
    case = _case(tmp_path, seed, n, half)
    if case is None:
        return
    form, lo, hi, vals, noise = case
    nlo, nhi = form.enclose(lo, hi)
    assert _outside(nlo, nhi, vals, noise) == 0
    mlo, mhi = form.poly.enclose(lo, hi)  # the monomial sum: the nested form is inside
    tol = 1e-12 * (1.0 + np.abs(mhi) + np.abs(mlo))
    assert np.all(nlo >= mlo - tol) and np.all(nhi <= mhi + tol)


def test_a_halved_nested_enclosure_is_caught(tmp_path: Path) -> None:
    """The false variant: the same samples fall outside once the enclosure is cut to half."""
    beaten = 0
    for seed in range(4):
        case = _case(tmp_path, seed, 3, 0.8)
        if case is None:
            continue
        form, lo, hi, vals, noise = case
        nlo, nhi = form.enclose(lo, hi)
        assert _outside(nlo, nhi, vals, noise) == 0
        mid, rad = nlo + 0.5 * (nhi - nlo), 0.25 * (nhi - nlo)
        beaten += _outside(mid - rad, mid + rad, vals, noise)
    assert beaten > 0


def test_compiled_and_numpy_nested_forms_agree(tmp_path: Path, monkeypatch) -> None:
    """Both paths are rigorous and differ only in how the sums are rounded."""
    case = _case(tmp_path, 7, 3, 0.5)
    assert case is not None
    form, lo, hi, _, _ = case
    got = form.enclose(lo, hi)
    monkeypatch.setattr(nested, "_library", lambda: None)
    ref = form.enclose(lo, hi)
    scale = 1.0 + np.abs(ref[0]) + np.abs(ref[1])
    assert np.max(np.abs(got[0] - ref[0]) / scale) < 1e-12
    assert np.max(np.abs(got[1] - ref[1]) / scale) < 1e-12
