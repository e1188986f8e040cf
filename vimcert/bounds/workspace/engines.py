"""Which enclosure bounds a workspace quantity: the engines and their choice per robot.

:func:`dH_enclosure` (the stack ``dH/dq_0 .. dH/dq_{n-1}``, for c_H and zeta) and
:func:`H_enclosure` (``+-H``, for its extreme eigenvalues) pick, by :data:`ENGINES`,
between H's certified trigonometric polynomial
(:class:`~vimcert.bounds.trig.enclosure.TrigStackEnclosure`, combined with the graph's
Taylor forms in :class:`~vimcert.bounds.trig.enclosure.HybridStackEnclosure`) and interval
and affine replay of the CRBA graph (:class:`~vimcert.bounds.sx.symmetric.SymStackEnclosure`).

Examples
--------
>>> from vimcert.dynamics import build_dynamics
>>> from vimcert.robot import load_robot
>>> enc = dH_enclosure(build_dynamics(load_robot("planar2")))
>>> enc.m, enc.k, bool(enc.quadratises)
(2, 2, True)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.congruence.bound import CongruenceBound
from vimcert.bounds.congruence.enclosure import CongruenceEnclosure
from vimcert.bounds.sx.stack import StackEnclosure
from vimcert.bounds.sx.symmetric import SymStackEnclosure
from vimcert.bounds.trig.enclosure import HybridStackEnclosure, TrigStackEnclosure
from vimcert.bounds.trig.symmetry import Fold, no_fold
from vimcert.dynamics import Dynamics
from vimcert.errors import WorkspaceError

__all__ = [
    "AUTO_ENGINE",
    "ENGINES",
    "EngineTuning",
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
#: only) and ``"auto"`` (trig when H qualifies and its polynomial is small enough,
#: :data:`AUTO_ENGINE`, else graph).
ENGINES = ("auto", "trig", "graph")


@dataclass(frozen=True)
class EngineTuning:
    """When ``engine="auto"`` takes H's trigonometric polynomial and the congruence bound.

    Each limit was chosen by comparing, at equal work, the microseconds per box and the
    certified gaps of the trig and the graph engine (and of min eig H with and without the
    congruence bound) on the UR5, the Panda, the xArm7, the Kinova, the Z1 and random 7- and
    8-joint trees with dense coefficients; the figures, and the commands that re-measure them
    (``vimcert bounds --robot erd:panda --engine trig --max-boxes 100000 --json``, and
    ``--engine graph``), are in ``docs/bounds-tuning.md``. The choice changes how tight a
    certified side is at a given budget, never whether it holds.

    Attributes
    ----------
    trig_cost
        The trig engine is used up to this cost per box
        (:attr:`~vimcert.bounds.trig.enclosure.TrigStackEnclosure.cost`: the shared
        monomial products plus the nonzero coefficients of the values and Jacobians);
        beyond it the graph engine is faster per box by more than the trig one is tighter.
    trig_grid
        The polynomial is not even fitted when the grids of its groups of outputs
        (:func:`~vimcert.bounds.trig.poly.fit_trig_poly`) have more points than this in all.
    congruence_monomials
        ``lambda_min`` uses the congruence bound only while H's polynomial has at most this
        many monomials (the 6-DoF arms have 71 to 387; the Panda's 2295 cost a hundred
        times more per box and certified less).
    congruence_signs
        Signs of H whose ``lambda_min`` uses the congruence bound (+1: min eig H).
    """

    trig_cost: int
    trig_grid: int
    congruence_monomials: int
    congruence_signs: tuple[float, ...]


#: The tuning in use (see :class:`EngineTuning` for what was measured).
AUTO_ENGINE = EngineTuning(
    trig_cost=2_000_000,
    trig_grid=100_000,
    congruence_monomials=1000,
    congruence_signs=(1.0,),
)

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
    grid = AUTO_ENGINE.trig_grid if engine == "auto" else _TRIG_GRID_MAX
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
    if engine == "auto" and trig.cost > AUTO_ENGINE.trig_cost:
        return graph
    return HybridStackEnclosure(trig, graph)


def H_enclosure(
    dyn: Dynamics, sign: float = 1.0, engine: str = "auto", congruence: bool | None = None
) -> StackEnclosure:
    """The enclosure of ``sign * H`` (``sign`` = +-1) that ``engine`` selects.

    With the trig engine, ``lambda_min`` bounds come from the congruence primitive
    (:class:`~vimcert.bounds.congruence.enclosure.CongruenceEnclosure`) when ``congruence``
    is true; None chooses by :data:`AUTO_ENGINE` (its ``congruence_signs`` and
    ``congruence_monomials``).
    """
    graph = SymStackEnclosure([sign * dyn.H_expr], dyn.q)
    poly = trig_fit(dyn, engine)
    if poly is None:
        return graph
    trig = TrigStackEnclosure.of_matrix(dyn.H_expr, dyn.q, sign=sign, poly=poly)
    assert trig is not None
    if engine == "auto" and trig.cost > AUTO_ENGINE.trig_cost:
        return graph
    hybrid = HybridStackEnclosure(trig, graph)
    if congruence is None:
        congruence = (
            sign in AUTO_ENGINE.congruence_signs and poly.size <= AUTO_ENGINE.congruence_monomials
        )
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
    :meth:`~vimcert.bounds.trig.enclosure.TrigStackEnclosure.fold_box`); a bound over the
    folded box holds over ``[lo, hi]`` once ``Fold.slack`` is added.
    """
    fold = getattr(enc, "fold_box", None)
    out: Fold = fold(lo, hi) if fold is not None else no_fold(lo, hi)
    return out
