"""The bench's certified peer (Codac/IBEX, Gershgorin + bisection) against sampled H.

Its bounds must hold at every sampled configuration of a random tree (the eigenvalues
from Pinocchio's CRBA, an oracle independent of both vimcert and Codac), on both sides,
and running it must leave this process's rounding mode at round-to-nearest.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.random_trees import crba, random_revolute_tree
from vimcert.bench import bounds_codac
from vimcert.bounds.interval.arith import require_nearest_rounding
from vimcert.dynamics import build_dynamics

pytestmark = pytest.mark.skipif(not bounds_codac.available(), reason="codac not installed")


def test_codac_peer_encloses_sampled_eigenvalues_of_a_random_tree() -> None:
    robot = random_revolute_tree(11, 3)
    dyn = build_dynamics(robot)
    lo, hi = np.full(3, -1.5), np.full(3, 1.0)
    up, n_up = bounds_codac.codac_eig_bound(dyn.H_expr, dyn.q, lo, hi, 0.5, "max")
    down, n_down = bounds_codac.codac_eig_bound(dyn.H_expr, dyn.q, lo, hi, 0.5, "min")
    require_nearest_rounding()  # IBEX's rounding-mode switches stayed in the child
    pts = np.random.default_rng(5).uniform(lo, hi, size=(300, 3))
    eig = np.array([np.linalg.eigvalsh(crba(robot, x)) for x in pts])
    assert up >= eig[:, -1].max() - 1e-9 and down <= eig[:, 0].min() + 1e-9
    assert n_up > 1 and n_down > 1
    # false variant: a bound shaved below the sampled maximum is caught by the same check
    assert not 0.5 * eig[:, -1].max() >= eig[:, -1].max() - 1e-9
