"""Which enclosure bounds a workspace quantity: the engines and their choice per robot.

:func:`dH_enclosure` (the stack ``dH/dq_0 .. dH/dq_{n-1}``, for c_H and zeta) and
:func:`H_enclosure` (``+-H``, for its extreme eigenvalues) pick, by :data:`ENGINES`,
between H's certified trigonometric polynomial
(:class:`~vimcert.bounds.trig_enclosure.TrigStackEnclosure`, combined with the graph's
Taylor forms in :class:`~vimcert.bounds.trig_enclosure.HybridStackEnclosure`) and interval
and affine replay of the CRBA graph (:class:`~vimcert.bounds.symmetric.SymStackEnclosure`).

Examples
--------
>>> from vimcert.dynamics import build_dynamics
>>> from vimcert.robot import load_robot
>>> enc = dH_enclosure(build_dynamics(load_robot("planar2")))
>>> enc.m, enc.k, bool(enc.quadratises)
(2, 2, True)
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.congruence import CongruenceBound, CongruenceEnclosure
from vimcert.bounds.stack import StackEnclosure
from vimcert.bounds.symmetric import SymStackEnclosure
from vimcert.bounds.trig_enclosure import HybridStackEnclosure, TrigStackEnclosure
from vimcert.bounds.trig_symmetry import Fold, no_fold
from vimcert.dynamics import Dynamics
from vimcert.errors import WorkspaceError

__all__ = [
    "AUTO_CONGRUENCE_MONOMIALS",
    "AUTO_TRIG_COST",
    "AUTO_TRIG_GRID",
    "CONGRUENCE_SIGNS",
    "ENGINES",
    "H_enclosure",
    "check_engine",
    "dH_enclosure",
    "folded_box",
    "reduced_box",
    "trig_fit",
]

#: Enclosure engines: ``"trig"`` (trigonometric polynomial of H with a certified residual,
#: affine arithmetic on the CRBA graph for narrow-box Taylor forms; refused when H is not
#: provably a trig polynomial), ``"graph"`` (interval and affine replay of the CRBA graph
#: only) and ``"auto"`` (trig when H qualifies and its polynomial is small enough, else
#: graph).
ENGINES = ("auto", "trig", "graph")

#: ``"auto"`` uses the trig engine up to this cost per box (:attr:`TrigStackEnclosure.cost`:
#: the shared monomial products plus the nonzero coefficients of the values and Jacobians).
#: Measured with the compiled kernel (dH stacks, 2048 boxes of half-width 0.25, load 4-5):
#: trig against graph 35 against 299 us/box on the UR5 (cost 2.3e3), 318 against 600 on
#: the Panda (8.6e4), 333 against 466 on the xArm7 (2.5e5), 2171 against 1131 on a random
#: 7-joint tree with dense coefficients (cost 1.2e6) and 19681 against 2667 on an 8-joint
#: one (8.2e6; beyond :data:`AUTO_TRIG_GRID` anyway); with the centre summing the values
#: only (load 2): 17 against 155, 132 against 313, 256 against 408, 778 against 742 us/box
#: on the UR5, Panda, xArm7 and that 7-joint tree. The trig enclosures are tighter
#: (median widths 1.0 against 2.5 on that 7-joint tree, 1.3 against 5.1 on the 8-joint one),
#: and on the 7-joint tree (joint box +-2.5) c_H's certified upper bound after 16383 boxes
#: was 821 in 56 s against 46605 in 71 s (graph), max eig H 155 in 22 s against 5452 in 17 s.
#: ``vimcert bounds --max-boxes 100000`` (load 5-7, same run) on the Panda: c_H gap 60.2 %
#: against 82.7 %, zeta 58.1 % against 80.7 %, max eig H 44.9 % against 62.7 %, in 81 s
#: against 110 s; on the xArm7 57.8 / 56.3 / 41.5 % against 78.0 / 77.2 / 59.0 % (127 s
#: against 171 s). (Before the polynomial was stored sparsely the cost counted every
#: monomial times every output: 1.5e7 on the Panda, and auto stopped at 4e6.)
AUTO_TRIG_COST = 2_000_000

#: ``"auto"`` does not even fit the polynomial when the grids of its groups of outputs
#: (:func:`~vimcert.bounds.trig_poly.fit_trig_poly`) have more points than this in all.
#: Measured (quiet, load 4): the Panda's and the xArm7's 28 entries of H need 47188 points
#: and fit in 0.39 and 0.51 s (on one 5^6 grid for all entries, before: 5.4 and 8.8 s); the
#: 6-DoF arms need 4815 (UR5) to 9219 (Kinova) points and fit in under 0.2 s.
AUTO_TRIG_GRID = 100_000

#: ``"auto"`` bounds ``lambda_min`` with the congruence bound only while H's polynomial has
#: at most this many monomials. Measured on the Panda (2295 monomials, load 5): 2047 boxes
#: of min eig H took 57.9 s with it and 0.5 s without, and certified a lower bound of -68.5
#: with it against -6.8 without (the graph engine: -13.7 in 0.7 s); the 6-DoF arms have 71
#: (UR5) to 387 (Z1) monomials.
AUTO_CONGRUENCE_MONOMIALS = 1000

#: Signs of H whose ``lambda_min`` uses the congruence bound by default (+1: min eig H).
CONGRUENCE_SIGNS = (1.0,)

Arr = NDArray[np.float64]

_FITS: dict[tuple[int, int], tuple[Dynamics, Any]] = {}
_TRIG_GRID_MAX = 200_000


def check_engine(engine: str) -> None:
    """Refuse an engine not in :data:`ENGINES` (one line naming the choices)."""
    if engine not in ENGINES:
        raise WorkspaceError(f"engine must be one of {', '.join(ENGINES)}, not {engine!r}")


def trig_fit(dyn: Dynamics, engine: str) -> Any:
    """H's certified trig polynomial for ``engine`` (None: graph, or H is not one).

    The last fit is kept (it is the robot being bounded); ``"trig"`` refuses a robot whose
    H is not a trig polynomial with a grid of at most 200000 points.
    """
    check_engine(engine)
    if engine == "graph":
        return None
    grid = AUTO_TRIG_GRID if engine == "auto" else _TRIG_GRID_MAX
    key = (id(dyn), grid)
    cached = _FITS.get(key)
    if cached is not None and cached[0] is dyn:
        poly = cached[1]
    else:
        poly = TrigStackEnclosure.fit_upper(dyn.H_expr, dyn.q, max_monomials=grid)
        _FITS.clear()  # keep one: the fit of the robot being bounded
        _FITS[key] = (dyn, poly)
    if poly is None and engine == "trig":
        raise WorkspaceError(
            "engine 'trig' needs H(q) to be a trigonometric polynomial in every coordinate "
            f"(not so for prismatic joints) with at most {grid} grid points"
        )
    return poly


def dH_enclosure(dyn: Dynamics, engine: str = "auto") -> StackEnclosure:
    """The enclosure of the stack ``dH/dq_0 .. dH/dq_{n-1}`` that ``engine`` selects."""
    graph = SymStackEnclosure(dyn.dH_expr, dyn.q)
    poly = trig_fit(dyn, engine)
    if poly is None:
        return graph
    trig = TrigStackEnclosure.of_derivatives(dyn.H_expr, dyn.q, poly=poly)
    assert trig is not None
    if engine == "auto" and trig.cost > AUTO_TRIG_COST:
        return graph
    return HybridStackEnclosure(trig, graph)


def H_enclosure(
    dyn: Dynamics, sign: float = 1.0, engine: str = "auto", congruence: bool | None = None
) -> StackEnclosure:
    """The enclosure of ``sign * H`` (``sign`` = +-1) that ``engine`` selects.

    With the trig engine, ``lambda_min`` bounds come from the congruence primitive
    (:class:`~vimcert.bounds.congruence.CongruenceEnclosure`) when ``congruence`` is true;
    None chooses by :data:`CONGRUENCE_SIGNS` and :data:`AUTO_CONGRUENCE_MONOMIALS` (measured:
    see there).
    """
    graph = SymStackEnclosure([sign * dyn.H_expr], dyn.q)
    poly = trig_fit(dyn, engine)
    if poly is None:
        return graph
    trig = TrigStackEnclosure.of_matrix(dyn.H_expr, dyn.q, sign=sign, poly=poly)
    assert trig is not None
    if engine == "auto" and trig.cost > AUTO_TRIG_COST:
        return graph
    hybrid = HybridStackEnclosure(trig, graph)
    if congruence is None:
        congruence = sign in CONGRUENCE_SIGNS and poly.size <= AUTO_CONGRUENCE_MONOMIALS
    if not congruence:
        return hybrid
    return CongruenceEnclosure(hybrid, CongruenceBound(trig.poly, 1, dyn.n))


def reduced_box(enc: StackEnclosure, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
    """Cut periodic coordinates to one period when the enclosure proves them periodic."""
    reduce = getattr(enc, "reduce_box", None)
    return reduce(lo, hi) if reduce is not None else (lo, hi)


def folded_box(enc: StackEnclosure, lo: Arr, hi: Arr) -> Fold:
    """The box folded by the enclosure's proven symmetries (identity when it has none).

    Only for quantities invariant under ``H -> S H S`` (see
    :meth:`~vimcert.bounds.trig_enclosure.TrigStackEnclosure.fold_box`); a bound over the
    folded box holds over ``[lo, hi]`` once ``Fold.slack`` is added.
    """
    fold = getattr(enc, "fold_box", None)
    out: Fold = fold(lo, hi) if fold is not None else no_fold(lo, hi)
    return out
