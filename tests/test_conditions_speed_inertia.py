"""The certified inertia bounds of the speed bounds (:mod:`vimcert.conditions.speed_inertia`).

Oracle: planar2's inertia in closed form (1 kg at the tips of two 0.5 m links:
``H11 = 0.75 + 0.5 cos q2``, ``H12 = 0.25 + 0.25 cos q2``, ``H22 = 0.25`` kg m^2), on a grid
over the whole joint box. The certified bounds hold at every grid point; the false variant,
the inertia at the set point claimed as an upper bound (it is not one: ``H(0) - H(q)`` is
indefinite), is refused by the same check.
"""

from __future__ import annotations

import numpy as np
import pytest

from vimcert.conditions.enclosure import capped_allowance, certify_family
from vimcert.conditions.speed_inertia import certify_speed_inertia, matrix_member
from vimcert.conditions.weighted_region import dyadic_scale
from vimcert.design.context import load_context


def _h(q2: np.ndarray) -> np.ndarray:
    c = np.cos(q2)
    out = np.empty((len(c), 2, 2))
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 1] = 0.75 + 0.5 * c, 0.25 + 0.25 * c, 0.25
    out[:, 1, 0] = out[:, 0, 1]
    return out


@pytest.fixture(scope="module")
def planar() -> tuple:
    ctx = load_context("planar2", None)
    ws, dyn = ctx.ws, ctx.dyn

    def check(members: list) -> bool:
        with capped_allowance(2000):
            res = certify_family(members, ws.q_min, ws.q_max, 0.0, tol=1e-3, budget_s=120, dyn=dyn)
        return bool(res.certified)

    rng = np.random.default_rng(0)
    q = rng.uniform(ws.q_min, ws.q_max, size=(256, 2))
    samples = np.asarray(dyn.H_batch(q), dtype=float)
    scale = dyadic_scale(np.diag(samples[0]))
    # the oracle is planar2's inertia: the samples the bounds start from are its values
    assert np.allclose(samples, _h(q[:, 1]), atol=1e-12)
    return ctx, check, samples, scale


def test_the_certified_bounds_hold_over_the_box(planar: tuple) -> None:
    ctx, check, samples, scale = planar
    res = certify_speed_inertia(ctx.dyn, samples, scale, check)
    assert res.h_upper is not None and res.hinv is not None
    grid = _h(np.linspace(-np.pi, np.pi, 4001))
    assert min(np.linalg.eigvalsh(res.h_upper - h)[0] for h in grid) >= 0.0
    hinv = np.einsum("mii->mi", np.linalg.inv(grid))
    assert np.all(hinv <= res.hinv)
    # and they are sharp: within 10 % of the closed form's extremes (4 and 20 1/(kg m^2))
    assert np.all(res.hinv <= 1.1 * hinv.max(axis=0))


def test_the_set_point_inertia_is_not_an_upper_bound(planar: tuple) -> None:
    ctx, check, _, scale = planar
    h0 = _h(np.zeros(1))[0]
    grid = _h(np.linspace(-np.pi, np.pi, 721))
    assert min(np.linalg.eigvalsh(h0 - h)[0] for h in grid) < 0.0  # the oracle says no
    assert not check([matrix_member(ctx.dyn, scale, h0, -1.0, "S (H(0) - H) S")])
