"""Certified workspace bounds of a robot: c_H, zeta and the extreme eigenvalues of H.

Each quantity is a :class:`~vimcert.bounds.sandwich.Sandwich` over the workspace's joint
box: a value attained at a reported configuration (Halton samples, branch-and-bound box
centres and L-BFGS-B ascent) and a certified bound from branch and bound
(:mod:`vimcert.bounds.bnb`) on centred interval enclosures of CasADi SX
(:mod:`vimcert.bounds.centred`) with rigorous float linear algebra
(:mod:`vimcert.bounds.linalg`). See those modules for exactly what makes the bounds
rigorous; the single assumption beyond IEEE 754 is that libm's sin/cos/exp are accurate to
16 ulp.

Examples
--------
>>> from vimcert.dynamics import build_dynamics
>>> from vimcert.robot import Workspace, load_robot
>>> robot = load_robot("planar2")
>>> wb = workspace_bounds(build_dynamics(robot), Workspace.from_robot(robot), budget_s=20)
>>> wb.c_H.lower <= 0.25 * (1 + 2**0.5) <= wb.c_H.upper
True
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.bnb import BnBResult, maximise
from vimcert.bounds.congruence import CongruenceBound, CongruenceEnclosure
from vimcert.bounds.executor import BoxExecutor
from vimcert.bounds.lambda_min import certified_lambda_min
from vimcert.bounds.quantities import c_h_bound, c_h_value, zeta_bound, zeta_point, zeta_value
from vimcert.bounds.sandwich import Sandwich
from vimcert.bounds.stack import StackEnclosure
from vimcert.bounds.symmetric import SymStackEnclosure
from vimcert.bounds.trig_enclosure import HybridStackEnclosure, TrigStackEnclosure
from vimcert.dynamics import Dynamics
from vimcert.errors import WorkspaceError
from vimcert.progress import ProgressFn, report_progress
from vimcert.robot import Workspace

__all__ = [
    "ENGINES",
    "H_enclosure",
    "WorkspaceBounds",
    "bound_H_eigs",
    "bound_c_H",
    "bound_zeta",
    "dH_enclosure",
    "workspace_bounds",
]

#: Enclosure engines: ``"trig"`` (trigonometric polynomial of H with a certified residual,
#: affine arithmetic on the CRBA graph for narrow-box Taylor forms; refused when H is not
#: provably a trig polynomial), ``"graph"`` (interval and affine replay of the CRBA graph
#: only) and ``"auto"`` (trig when H qualifies and its polynomial is small enough, else
#: graph).
ENGINES = ("auto", "trig", "graph")

#: ``"auto"`` uses the trig engine up to this many multiply-adds per box
#: (:attr:`TrigStackEnclosure.cost`). Measured (load 5-9 on 2 cores): the UR5's dH stack
#: (cost 2.1e5) encloses 512 boxes in 0.7 s, the Panda's (1.5e7) in 40 s where the graph
#: engine takes under a second; on the Panda's H (cost 1.3e6) the graph engine bounded
#: 135167 boxes in 120 s (max eig H <= 9.39) against the trig engine's 8191 (<= 9.66). In
#: NumPy the trig form pays only for small polynomials (6-DoF arms here).
AUTO_TRIG_COST = 1_000_000

#: ``"auto"`` does not even fit the polynomial when its tensor grid has more points than
#: this (7-DoF arms: 5^6 = 15625; their polynomials then exceed :data:`AUTO_TRIG_COST`
#: anyway, and the fit took 10 s on the Panda and 37-60 s on the xArm7).
AUTO_TRIG_GRID = 5000

#: Signs of H whose ``lambda_min`` uses the congruence bound by default (+1: min eig H).
CONGRUENCE_SIGNS = (1.0,)

Arr = NDArray[np.float64]

_SAMPLED = "Halton samples + box centres + L-BFGS-B ascent"
_BNB = (
    "branch and bound with outward rounding: mean-value interval enclosures (of H's "
    "certified trigonometric polynomial where H is one) on wide boxes, affine-arithmetic "
    "Taylor forms + second-order eigenvalue bounds on narrow ones,"
)
METHODS = {
    "c_H": f"lower: {_SAMPLED}; upper: {_BNB} of dH/dq_i, rigorous spectral norms",
    "zeta": (
        f"lower: {_SAMPLED}, inner sup over qdot by alternating eigen-ascent; upper: {_BNB} "
        "of dH/dq_i, ||Hdot||/||qdot|| <= min(||[dH/dq_1 ... dH/dq_n]||_2, "
        "sqrt(lambda_max(Gram_F)))"
    ),
    "H_eig_min": (
        "lower: branch and bound with outward rounding; per box, where H is a certified "
        "trigonometric polynomial, the congruence bound (coefficients of X H X^T with X from "
        "the box centre's eigenvectors, Taylor form of order 4 with the vertices of its "
        "linear part, interval Cholesky of X (H - tI) X^T, Sylvester's law of inertia), else "
        f"{_BNB} of H, Weyl + Ostrowski-verified eigenvalues or interval Cholesky of H - tI; "
        f"upper: {_SAMPLED}"
    ),
    "H_eig_max": (
        f"upper: {_BNB} of H, Weyl + Ostrowski-verified eigenvalues or interval Cholesky "
        f"of tI - H; lower: {_SAMPLED}"
    ),
}


@dataclass(frozen=True)
class WorkspaceBounds:
    """Certified sandwiches of the workspace quantities.

    Attributes
    ----------
    robot
        Robot name.
    dof
        Number of joints.
    q_min, q_max
        The joint box.
    c_H
        ``sup_q sum_i ||dH/dq_i||_2``.
    zeta
        ``sup ||Hdot(q, qdot)||_2 / ||qdot||_2``.
    H_eig_min
        ``min_q lambda_min(H(q))`` (certified side: ``lower``).
    H_eig_max
        ``max_q lambda_max(H(q))`` (certified side: ``upper``).
    tol
        Relative gap asked for.
    time_s
        Wall time.
    """

    robot: str
    dof: int
    q_min: Arr
    q_max: Arr
    c_H: Sandwich
    zeta: Sandwich
    H_eig_min: Sandwich
    H_eig_max: Sandwich
    tol: float
    time_s: float

    @property
    def sandwiches(self) -> dict[str, Sandwich]:
        """The four sandwiches by name."""
        return {
            "c_H": self.c_H,
            "zeta": self.zeta,
            "H_eig_min": self.H_eig_min,
            "H_eig_max": self.H_eig_max,
        }

    @property
    def all_certified(self) -> bool:
        """Every bound rigorous over the whole box and within ``tol``."""
        return all(s.certified and s.converged for s in self.sandwiches.values())

    def to_dict(self) -> dict[str, Any]:
        """The ``vimcert bounds --json`` document."""
        return {
            "robot": self.robot,
            "dof": self.dof,
            "workspace": {"q_min": self.q_min.tolist(), "q_max": self.q_max.tolist()},
            "tol": self.tol,
            "certified": self.all_certified,
            "c_H": self.c_H.to_dict(),
            "zeta": self.zeta.to_dict(),
            "H_eig": {"min": self.H_eig_min.to_dict(), "max": self.H_eig_max.to_dict()},
            "time_s": self.time_s,
        }


def _box(dyn: Dynamics, ws: Workspace) -> tuple[Arr, Arr]:
    lo = np.asarray(ws.q_min, dtype=np.float64)
    hi = np.asarray(ws.q_max, dtype=np.float64)
    if lo.size != dyn.n:
        raise WorkspaceError(f"workspace has {lo.size} joints but the robot has {dyn.n}")
    return lo, hi


def _check_engine(engine: str) -> None:
    if engine not in ENGINES:
        raise WorkspaceError(f"engine must be one of {', '.join(ENGINES)}, not {engine!r}")


_FITS: dict[tuple[int, int], tuple[Dynamics, Any]] = {}
_TRIG_GRID_MAX = 200_000


def _trig_or_none(dyn: Dynamics, engine: str) -> Any:
    _check_engine(engine)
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
    poly = _trig_or_none(dyn, engine)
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
    None chooses by :data:`CONGRUENCE_SIGNS` (measured: see there).
    """
    graph = SymStackEnclosure([sign * dyn.H_expr], dyn.q)
    poly = _trig_or_none(dyn, engine)
    if poly is None:
        return graph
    trig = TrigStackEnclosure.of_matrix(dyn.H_expr, dyn.q, sign=sign, poly=poly)
    assert trig is not None
    if engine == "auto" and trig.cost > AUTO_TRIG_COST:
        return graph
    hybrid = HybridStackEnclosure(trig, graph)
    if congruence is None:
        congruence = sign in CONGRUENCE_SIGNS
    if not congruence:
        return hybrid
    return CongruenceEnclosure(hybrid, CongruenceBound(trig.poly, 1, dyn.n))


def _reduced(enc: StackEnclosure, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
    """Cut periodic coordinates to one period when the enclosure proves them periodic."""
    reduce = getattr(enc, "reduce_box", None)
    return reduce(lo, hi) if reduce is not None else (lo, hi)


def _kernel(enc: Any) -> str:
    """What computed the enclosures: ``"c"`` (:mod:`vimcert.bounds.trig_kernel`) or ``"numpy"``."""
    return str(getattr(enc, "kernel", "numpy"))


def _max_sandwich(res: BnBResult, name: str, detail: dict[str, Any] | None = None) -> Sandwich:
    return Sandwich(
        lower=res.lower,
        upper=res.upper,
        argmax=res.argmax,
        certified=bool(np.isfinite(res.upper)),
        method=METHODS[name],
        gap=res.gap,
        boxes=res.boxes,
        time_s=res.time_s,
        converged=res.converged,
        sense="max",
        detail={"stopped": res.stopped, **(detail or {})},
    )


@dataclass(frozen=True)
class _Bound:
    """``fn(enc, lo, hi)`` as a picklable callable (shipped to Dask workers)."""

    fn: Callable[..., Any]
    enc: StackEnclosure

    def __call__(self, *args: Arr) -> Any:
        return self.fn(self.enc, *args)


def _maximise_dH(
    dyn: Dynamics,
    ws: Workspace,
    bound: Callable[[StackEnclosure, Arr, Arr], tuple[Arr, Arr]],
    value: Callable[[StackEnclosure, Arr], Arr],
    label: str,
    tol: float,
    budget_s: float,
    progress: ProgressFn | None,
    enclosure: StackEnclosure | None,
    max_boxes: int | None = None,
    executor: BoxExecutor | None = None,
    engine: str = "auto",
) -> tuple[BnBResult, StackEnclosure]:
    """Branch and bound of a quantity of ``dH/dq`` over the joint box, and the enclosure used."""
    lo, hi = _box(dyn, ws)
    enc = enclosure or dH_enclosure(dyn, engine)
    lo, hi = _reduced(enc, lo, hi)
    res = maximise(
        _Bound(bound, enc),
        _Bound(value, enc),
        lo,
        hi,
        tol=tol,
        budget_s=budget_s,
        progress=progress,
        label=label,
        max_boxes=max_boxes,
        executor=executor,
    )
    return res, enc


def bound_c_H(
    dyn: Dynamics,
    ws: Workspace,
    *,
    tol: float = 0.01,
    budget_s: float = 60.0,
    progress: ProgressFn | None = None,
    enclosure: StackEnclosure | None = None,
    max_boxes: int | None = None,
    executor: BoxExecutor | None = None,
    engine: str = "auto",
) -> Sandwich:
    """Sandwich ``c_H = sup_q sum_i ||dH/dq_i(q)||_2`` over the workspace box.

    Parameters
    ----------
    dyn
        The robot's dynamics.
    ws
        The workspace (only the joint box is used).
    tol
        Relative gap to reach.
    budget_s
        Wall-clock guard in seconds.
    progress
        Progress callback.
    enclosure
        A prebuilt enclosure of the ``dH/dq_i`` (shared with :func:`bound_zeta`), e.g.
        :func:`dH_enclosure`.
    max_boxes
        Work budget in boxes (None: only the wall-clock guard).
    executor
        Where boxes are evaluated (:mod:`vimcert.bounds.executor`; serial by default).
    engine
        One of :data:`ENGINES` (when no enclosure is given).
    """
    res, enc = _maximise_dH(
        dyn,
        ws,
        c_h_bound,
        c_h_value,
        "c_H",
        tol,
        budget_s,
        progress,
        enclosure,
        max_boxes,
        executor,
        engine,
    )
    return _max_sandwich(res, "c_H", {"kernel": _kernel(enc)})


def bound_zeta(
    dyn: Dynamics,
    ws: Workspace,
    *,
    tol: float = 0.01,
    budget_s: float = 60.0,
    progress: ProgressFn | None = None,
    enclosure: StackEnclosure | None = None,
    max_boxes: int | None = None,
    executor: BoxExecutor | None = None,
    engine: str = "auto",
) -> Sandwich:
    """Sandwich ``zeta = sup ||Hdot(q, qdot)||_2 / ||qdot||_2`` over the workspace box.

    Parameters are those of :func:`bound_c_H`. The maximising unit ``qdot`` direction is
    reported in ``detail["qd_direction"]``.
    """
    res, enc = _maximise_dH(
        dyn,
        ws,
        zeta_bound,
        zeta_value,
        "zeta",
        tol,
        budget_s,
        progress,
        enclosure,
        max_boxes,
        executor,
        engine,
    )
    _, u = zeta_point(enc.points(res.argmax[None, :]))
    return _max_sandwich(res, "zeta", {"qd_direction": u[0].tolist(), "kernel": _kernel(enc)})


def bound_H_eig(
    dyn: Dynamics,
    ws: Workspace,
    *,
    which: str = "min",
    tol: float = 0.01,
    budget_s: float = 15.0,
    progress: ProgressFn | None = None,
    max_boxes: int | None = None,
    executor: BoxExecutor | None = None,
    engine: str = "auto",
    enclosure: StackEnclosure | None = None,
) -> Sandwich:
    """Sandwich of ``min_q lambda_min(H(q))`` (``which="min"``) or ``max_q lambda_max(H(q))``.

    ``lambda_max(H) = -lambda_min(-H)``, so both come from
    :func:`~vimcert.bounds.lambda_min.certified_lambda_min`. Other parameters are those of
    :func:`bound_c_H`; ``enclosure`` encloses ``+H`` for ``"min"`` and ``-H`` for ``"max"``.
    """
    if which not in ("min", "max"):
        raise WorkspaceError(f"which must be 'min' or 'max', not {which!r}")
    lo, hi = _box(dyn, ws)
    sign = 1.0 if which == "min" else -1.0
    name = f"H_eig_{which}"
    fn = ca.Function(name, [dyn.q], [sign * dyn.H_expr])
    enclosure = enclosure or H_enclosure(dyn, sign, engine)
    r = certified_lambda_min(
        fn,
        lo,
        hi,
        tol=tol,
        budget_s=budget_s,
        progress=progress,
        label=f"{which} eig H",
        max_boxes=max_boxes,
        executor=executor,
        enclosure=enclosure,
    )
    lower, upper = (r.lower, r.sampled_min) if sign > 0 else (-r.sampled_min, -r.lower)
    return Sandwich(
        lower=lower,
        upper=upper,
        argmax=r.argmin,
        certified=r.certified,
        method=METHODS[name],
        gap=r.gap,
        boxes=r.boxes,
        time_s=r.time_s,
        converged=r.converged,
        sense="min" if sign > 0 else "max",
        detail={"stopped": _stopped(r), "kernel": _kernel(enclosure)},
    )


def _stopped(r: Any) -> str:
    return str(getattr(r, "stopped", "converged" if r.converged else "budget"))


def bound_H_eigs(
    dyn: Dynamics,
    ws: Workspace,
    *,
    tol: float = 0.01,
    budget_s: float = 30.0,
    progress: ProgressFn | None = None,
) -> tuple[Sandwich, Sandwich]:
    """Both :func:`bound_H_eig` sandwiches, half the budget each."""
    return (
        bound_H_eig(dyn, ws, which="min", tol=tol, budget_s=budget_s / 2, progress=progress),
        bound_H_eig(dyn, ws, which="max", tol=tol, budget_s=budget_s / 2, progress=progress),
    )


class _Staged:
    """Maps one stage's progress into its share of the whole run."""

    def __init__(self, progress: ProgressFn | None, start: float, share: float) -> None:
        self.progress, self.start, self.share = progress, start, share

    def __call__(self, done: float, total: float, description: str) -> None:
        frac = done / total if total else 0.0
        report_progress(self.progress, self.start + self.share * frac, 1.0, description)


def workspace_bounds(
    dyn: Dynamics,
    ws: Workspace,
    tol: float = 0.01,
    budget_s: float = 60.0,
    progress: ProgressFn | None = None,
    *,
    max_boxes: int | None = None,
    executor: BoxExecutor | None = None,
    engine: str = "auto",
) -> WorkspaceBounds:
    """Certified sandwiches of c_H, zeta and the extreme eigenvalues of H over a joint box.

    Parameters
    ----------
    dyn
        The robot's dynamics (:func:`vimcert.dynamics.build_dynamics`).
    ws
        The workspace; its joint box is bounded.
    tol
        Relative gap ``(upper - lower) / upper`` to reach for each quantity.
    budget_s
        Wall-clock guard in seconds, shared like the boxes.
    progress
        Progress callback.
    max_boxes
        Work budget in boxes, shared: H eigenvalues 10 % each, c_H 40 %, zeta 40 %; boxes
        a quantity does not use pass to the next, and what is left at the end reruns the
        quantities that did not converge. With a box budget the result is the same on
        every machine (unless the wall-clock guard fires, which each sandwich reports in
        ``detail["stopped"]``). None: the wall-clock budget alone is shared that way.
    executor
        Where boxes are evaluated (:class:`~vimcert.bounds.executor.DaskExecutor` for a
        cluster); the results do not depend on it.
    engine
        One of :data:`ENGINES`.

    Returns
    -------
    WorkspaceBounds

    Examples
    --------
    >>> from vimcert.dynamics import build_dynamics
    >>> from vimcert.robot import Workspace, load_robot
    >>> robot = load_robot("planar2-rods")
    >>> wb = workspace_bounds(build_dynamics(robot), Workspace.from_robot(robot), budget_s=20)
    >>> wb.all_certified, round(wb.zeta.upper, 2)
    (True, 0.3)
    """
    t0 = time.perf_counter()
    lo, hi = _box(dyn, ws)
    enc = dH_enclosure(dyn, engine)
    h_min = H_enclosure(dyn, 1.0, engine)
    h_max = H_enclosure(dyn, -1.0, engine)
    Run = Callable[[float, int | None, ProgressFn], Sandwich]
    common: dict[str, Any] = {"tol": tol, "executor": executor}
    stages: dict[str, tuple[float, Run]] = {
        "H_eig_min": (
            0.1,
            lambda b, n, p: bound_H_eig(
                dyn,
                ws,
                which="min",
                budget_s=b,
                max_boxes=n,
                progress=p,
                enclosure=h_min,
                **common,
            ),
        ),
        "H_eig_max": (
            0.1,
            lambda b, n, p: bound_H_eig(
                dyn,
                ws,
                which="max",
                budget_s=b,
                max_boxes=n,
                progress=p,
                enclosure=h_max,
                **common,
            ),
        ),
        "c_H": (
            0.4,
            lambda b, n, p: bound_c_H(
                dyn, ws, budget_s=b, max_boxes=n, progress=p, enclosure=enc, **common
            ),
        ),
        "zeta": (
            0.4,
            lambda b, n, p: bound_zeta(
                dyn, ws, budget_s=b, max_boxes=n, progress=p, enclosure=enc, **common
            ),
        ),
    }
    out: dict[str, Sandwich] = {}
    names = list(stages)
    used = 0

    def left_boxes() -> int | None:
        return None if max_boxes is None else max(int(max_boxes) - used, 0)

    start = 0.0
    for k, name in enumerate(names):
        share, run = stages[name]
        left = max(budget_s - (time.perf_counter() - t0), 0.0)
        weight = share / sum(stages[m][0] for m in names[k:])
        boxes_left = left_boxes()
        n_boxes = None if boxes_left is None else int(boxes_left * weight)
        out[name] = run(left * weight, n_boxes, _Staged(progress, start, share))
        used += out[name].boxes
        start += share
    # Budget a quick quantity left over goes to the ones that did not converge: rerun them
    # with it (a rerun that ends worse is discarded).
    for name in [m for m in names if not out[m].converged]:
        left = budget_s - (time.perf_counter() - t0)
        boxes_left = left_boxes()
        if left < 1.0 or (boxes_left is not None and boxes_left < 4096):
            break
        pending = [m for m in names if not out[m].converged]
        share_boxes = None if boxes_left is None else boxes_left // len(pending)
        again = stages[name][1](left / len(pending), share_boxes, _Staged(progress, 0.99, 0.0))
        used += again.boxes
        if again.gap < out[name].gap:
            out[name] = again
    report_progress(progress, 1.0, 1.0, "bounds done")
    return WorkspaceBounds(
        robot=dyn.robot.name,
        dof=dyn.n,
        q_min=lo.copy(),
        q_max=hi.copy(),
        c_H=out["c_H"],
        zeta=out["zeta"],
        H_eig_min=out["H_eig_min"],
        H_eig_max=out["H_eig_max"],
        tol=tol,
        time_s=time.perf_counter() - t0,
    )
