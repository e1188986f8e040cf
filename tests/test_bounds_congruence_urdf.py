"""The congruence bound of ``lambda_min(H)`` on random URDF robots against Pinocchio.

The robots come from :func:`tests.random_urdf.random_urdf` (revolute and continuous joints
with unnormalised axes, fixed joints, trees, inertias from 1e-3 to 1e2: badly conditioned
mass matrices) and go through vimcert's URDF loader; the oracle is Pinocchio's RNEA
(:func:`tests.random_urdf.mass_matrix_and_derivatives`), not vimcert's CasADi port. A
certified lower bound above a sampled ``lambda_min`` beyond the float noise is a soundness
bug. The false variant (the transformed enclosure shrunk about its midpoint) is beaten on
the same robots, so the comparison bites.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.random_urdf import mass_matrix_and_derivatives, random_urdf
from tests.workspace_oracles import float_noise
from vimcert.bounds.congruence.bound import CongruenceBound
from vimcert.bounds.congruence.shift import Transformed, largest_passing
from vimcert.bounds.trig.enclosure import TrigStackEnclosure
from vimcert.dynamics import build_dynamics
from vimcert.errors import InputError
from vimcert.robot import load_urdf

KINDS = ("revolute", "continuous")


def _case(
    tmp: Path, seed: int, n: int, half: float
) -> tuple[CongruenceBound, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """The bound, boxes ``lo``, ``hi`` and per box the sampled minimum and its float noise."""
    gen = random_urdf(seed, n, kinds=KINDS)
    path = tmp / f"c{seed}_{n}.urdf"
    path.write_text(gen.text)
    try:
        robot = load_urdf(path)
    except InputError:
        return None  # refused as non-physical: not a bound to check
    dyn = build_dynamics(robot)
    poly = TrigStackEnclosure.fit_upper(dyn.H_expr, dyn.q)
    assert poly is not None  # revolute joints only: H is a trigonometric polynomial
    model = pin.buildModelFromXML(gen.text)
    names = robot.joint_names
    rng = np.random.default_rng(seed)
    centre = rng.uniform(-np.pi, np.pi, (4, dyn.n))
    lo, hi = centre - half, centre + half
    lam, noise = [], []
    for b in range(lo.shape[0]):
        pts = np.vstack([lo[b] + (hi[b] - lo[b]) * rng.uniform(size=(16, dyn.n)), centre[b]])
        mats = [mass_matrix_and_derivatives(model, names, x)[0] for x in pts]
        eig = np.linalg.eigvalsh(np.stack(mats))
        lam.append(eig[:, 0].min())
        noise.append(float_noise(float(np.abs(eig).max()), dyn.n))
    return CongruenceBound(poly, 1, dyn.n), lo, hi, np.array(lam), np.array(noise)


@settings(
    max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 3), half=st.floats(0.01, 0.4))
def test_congruence_lower_bound_below_pinocchio_on_random_urdfs(
    tmp_path: Path, seed: int, n: int, half: float
) -> None:
    case = _case(tmp_path, seed, n, half)
    if case is None:
        return
    cb, lo, hi, lam, noise = case
    low = cb.lambda_min_lower(lo, hi)[0][:, 0]
    assert np.all(low <= lam + noise), (low, lam)


def _shrunk(tr: Transformed, keep: float) -> Transformed:
    """``tr`` with ``G``'s hull and vertex sets shrunk to ``keep`` of their widths (unsound)."""

    def cut(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        mid, rad = lo + 0.5 * (hi - lo), 0.5 * keep * (hi - lo)
        return mid - rad, mid + rad

    g_lo, g_hi = cut(tr.g_lo, tr.g_hi)
    v_lo, v_hi = cut(tr.v_lo, tr.v_hi)
    return replace(tr, g_lo=g_lo, g_hi=g_hi, v_lo=v_lo, v_hi=v_hi)


def test_a_shrunk_transformed_enclosure_is_caught(tmp_path: Path) -> None:
    """The false variant: the same comparison fails once the enclosure is cut to 2 %."""
    beaten = 0
    for seed in range(6):
        case = _case(tmp_path, seed, 3, 0.4)
        if case is None:
            continue
        cb, lo, hi, lam, noise = case
        assert np.all(cb.lambda_min_lower(lo, hi)[0][:, 0] <= lam + noise)
        wrong = largest_passing(_shrunk(cb.enclose_transformed(lo, hi), 0.02), cb.steps)
        beaten += int(np.sum(wrong[:, 0] > lam + noise))
    assert beaten > 0
