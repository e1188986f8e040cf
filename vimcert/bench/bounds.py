"""Bounds: certified sandwiches on real arms over their full joint boxes, and Dask speed-up.

Per robot (the built-in ``planar2`` and ``ur5``; in full mode also the example-robot-data
arms UR5, Panda, xArm7 and Z1 when that package is installed and the URDF loads) and per
quantity (c_H, zeta, min and max eig H), tolerance 1 % (2 % for min eig H):

- vimcert: the branch and bound of :mod:`vimcert.bounds.workspace.driver` with the default
  engine; the figure's value is the certified side, the detail has DoF, lower, upper, gap,
  wall time, boxes and boxes per second;
- peer: sampling plus local search (uniform random points, L-BFGS-B from the best) for
  the same wall time; its best value is the peer value. It certifies nothing: it can
  only say how far vimcert's certified side is from what was attained.
- certified peer (min and max eig H): Codac, IBEX's interval arithmetic, on H's entries
  rebuilt from the same CasADi graph, Gershgorin per box and best-first bisection for
  the same wall time (:mod:`vimcert.bench.bounds_codac`); value = Codac's certified
  bound, peer = vimcert's, both gaps against the best attained value of either side.
  Codac cannot express c_H or zeta (no spectral norm of an interval matrix). Without
  Codac installed (``pip install 'vimcert[bench]'``) the row says so.

Targets (issue: convergent certificates): 6 DoF within the tolerance in <= 600 s, 7 DoF in
<= 3600 s, serial, min eig H certified positive. Every budget is work, so the certified
numbers are the same on any machine (only the times vary): full mode gives each quantity
the boxes :data:`FULL_BOXES` names for its number of joints (wall-clock only as an outer
guard at the target time); quick mode runs only the UR5 with 3000 boxes per quantity.

Narrow-box bounds: on 512 (full: 4096) random UR5 boxes of half-width 0.02-0.12 rad,
boxes per second of the second-order trig model bound of c_H and zeta against the
graph's first-order Taylor form it replaced on narrow boxes, and the median ratio of the
two bounds.

Congruence vs interval hull (per box): on 256 random boxes of half-width 0.15 rad in the
UR5's joint box, the share certified ``lambda_min(H) >= 0.98`` times the sampled minimum by
the congruence primitive (:mod:`vimcert.bounds.congruence.bound`) against the interval bound on
the same trig enclosure (Weyl, interval Cholesky, second-order Taylor); times per box in
the detail.

Compiled interval kernel (:mod:`vimcert.bounds.trig.kernel`) against the NumPy path: c_H,
zeta and min eig H of the UR5 over its full joint box with the same box budget (3000,
full: 20000), each run once per kernel in this process; value = boxes per second with the
kernel, peer = with NumPy, and the detail compares the certified bounds (the two differ
only by the order of float sums, so the relative difference must stay below 1e-9).

Dask speed-up: ``vimcert bounds --robot ur5`` with a box budget (quick 6000, full 60000),
serially and with ``--workers 1`` and ``--workers 2``, each its own process
(:mod:`vimcert.bench.bounds_dask`); value = serial wall time over the Dask run's, the JSON
documents checked identical.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

from vimcert.bench import Figure, bounds_codac, bounds_dask
from vimcert.bounds.bnb.maximise import relative_gap
from vimcert.bounds.congruence.enclosure import CongruenceEnclosure
from vimcert.bounds.lambda_min import stack_lambda_min_lower
from vimcert.bounds.search import local_ascent
from vimcert.bounds.sx.stack import StackEnclosure
from vimcert.bounds.trig.kernel import available, set_compiled
from vimcert.bounds.workspace.c_h_zeta import (
    c_h_bound_quadratic,
    c_h_bound_second,
    c_h_value,
    zeta_bound_quadratic,
    zeta_bound_second,
    zeta_value,
)
from vimcert.bounds.workspace.engines import H_enclosure, dH_enclosure
from vimcert.bounds.workspace.quantity import bound_c_H, bound_H_eig, bound_zeta
from vimcert.bounds.workspace.sandwich import Sandwich
from vimcert.dynamics import Dynamics, build_dynamics
from vimcert.robot import Workspace, load_robot

__all__ = ["FULL_BOXES", "FULL_GUARD_S", "figures", "peer_search"]

Arr = np.ndarray
_ERD = {
    "ur5_robot.urdf": "ur_description/urdf/ur5_robot.urdf",
    "panda.urdf": "panda_description/urdf/panda.urdf",
    "xarm7.urdf": "xarm_description/urdf/xarm7.urdf",
    "z1.urdf": "z1_description/urdf/z1.urdf",
}
#: Full mode's work budget per quantity, by the robot's number of joints (boxes).
FULL_BOXES = {6: 250_000, 7: 1_000_000}
#: Full mode's outer wall-clock guard (the target time), by the number of joints (s).
FULL_GUARD_S = {6: 600.0, 7: 3600.0}
_UNITS = {"c_H": "kg m^2/rad", "zeta": "kg m^2/rad", "H_eig_min": "kg m^2", "H_eig_max": "kg m^2"}


def peer_search(value: Callable[[Arr], Arr], lo: Arr, hi: Arr, seconds: float) -> float:
    """Best value of ``value`` found by random sampling plus L-BFGS-B in ``seconds`` (sampled)."""
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    best, best_x = -np.inf, lo + 0.5 * (hi - lo)
    while time.perf_counter() - t0 < seconds:
        pts = lo + (hi - lo) * rng.uniform(size=(2048, lo.size))
        vals = np.where(np.isfinite(v := value(pts)), v, -np.inf)
        j = int(np.argmax(vals))
        if vals[j] > best:
            best, best_x = float(vals[j]), pts[j]
            cand = local_ascent(value, best_x, lo, hi)
            best, best_x = max((best, best_x), (cand.value, cand.x), key=lambda t: t[0])
    return best


def _erd_path(rel: str) -> Path | None:
    import site

    for base in site.getsitepackages():
        p = Path(base) / "cmeel.prefix/share/example-robot-data/robots" / rel
        if p.is_file():
            return p
    return None


def _quantities(
    dyn: Dynamics, ws: Workspace, budget: float, boxes: int | None
) -> list[tuple[str, float, Callable[[], Sandwich], Callable[[Arr], Arr], float]]:
    """(name, tol, run, peer value function in max form, sign of the certified side)."""
    enc = dH_enclosure(dyn)
    h_min: StackEnclosure = H_enclosure(dyn, 1.0)
    h_max: StackEnclosure = H_enclosure(dyn, -1.0)

    def eig(x: Arr, which: int) -> Arr:
        return np.linalg.eigvalsh(dyn.H_batch(x))[:, which]

    return [
        ("c_H", 0.01, lambda: bound_c_H(dyn, ws, budget_s=budget, max_boxes=boxes, enclosure=enc),
         lambda x: c_h_value(enc, x), 1.0),
        ("zeta", 0.01, lambda: bound_zeta(dyn, ws, budget_s=budget, max_boxes=boxes, enclosure=enc),
         lambda x: zeta_value(enc, x), 1.0),
        ("H_eig_min", 0.02,
         lambda: bound_H_eig(dyn, ws, which="min", tol=0.02, budget_s=budget, max_boxes=boxes, enclosure=h_min),
         lambda x: -eig(x, 0), -1.0),
        ("H_eig_max", 0.01,
         lambda: bound_H_eig(dyn, ws, which="max", budget_s=budget, max_boxes=boxes, enclosure=h_max),
         lambda x: eig(x, -1), 1.0),
    ]  # fmt: skip


def _robot_figures(
    label: str, load: Callable[[], object], budget: float, boxes: int | None
) -> list[Figure]:
    """The four quantities of one robot: ``boxes`` per quantity and the wall guard
    ``budget`` (s), or with ``boxes`` None the named :data:`FULL_BOXES` and guard."""
    try:
        robot = load()
    except Exception as exc:  # a URDF the loader refuses: say why, measure nothing
        return [Figure(name=f"bounds, {label}", value=float("nan"), unit="",
                       detail=f"not loaded: {exc}")]  # fmt: skip
    dyn = build_dynamics(robot)  # type: ignore[arg-type]
    ws = Workspace.from_robot(robot, vmax=1.0)  # type: ignore[arg-type]
    limit = FULL_GUARD_S[6] if dyn.n <= 6 else FULL_GUARD_S[7]
    if boxes is None:  # full mode: the named work budget, the guard at the target time
        boxes = FULL_BOXES[6] if dyn.n <= 6 else FULL_BOXES[7]
        budget = limit
    out = []
    for name, tol, run, peer_value, sign in _quantities(dyn, ws, budget, boxes):
        s = run()
        peer = sign * peer_search(peer_value, np.asarray(ws.q_min), np.asarray(ws.q_max), s.time_s)
        ok = bool(s.converged and s.time_s <= limit and s.gap <= tol)
        if name == "H_eig_min":
            ok = ok and s.lower > 0.0
        if name in ("H_eig_min", "H_eig_max"):
            out.append(_codac_figure(name, label, dyn, ws, s, peer))
        out.append(
            Figure(
                name=f"{name}, {label} ({dyn.n} DoF), full joint box",
                value=s.certified_value,
                unit=_UNITS[name],
                peer="sampling + local search, same wall time (uncertified)",
                peer_value=peer,
                target=f"gap <= {tol:.0%} in <= {limit:g} s"
                + (", > 0" if name == "H_eig_min" else ""),
                meets_target=ok,
                detail=(
                    f"lower {s.lower:.6g}, upper {s.upper:.6g}, gap {s.gap:.2%}, "
                    f"{s.time_s:.1f} s, {s.boxes} boxes ({s.boxes / max(s.time_s, 1e-9):.0f}/s), "
                    f"stopped: {s.detail.get('stopped', '?')}"
                ),
            )
        )
    return out


def _codac_figure(
    name: str, label: str, dyn: Dynamics, ws: Workspace, s: Sandwich, sampled: float
) -> Figure:
    """Codac's certified bound of ``name`` for vimcert's wall time, beside vimcert's."""
    title = f"{name}, {label} ({dyn.n} DoF): Codac/IBEX certified peer, same wall time"
    peer = "vimcert, same box and wall time (certified)"
    if not bounds_codac.available():
        return Figure(name=title, value=float("nan"), unit=_UNITS[name], peer=peer,
                      peer_value=s.certified_value,
                      detail="Codac not installed (pip install 'vimcert[bench]'): not run")  # fmt: skip
    sense = "min" if name == "H_eig_min" else "max"
    lo, hi = np.asarray(ws.q_min), np.asarray(ws.q_max)
    try:
        value, boxes = bounds_codac.codac_eig_bound(dyn.H_expr, dyn.q, lo, hi, s.time_s, sense)
    except Exception as exc:  # a graph Codac cannot express: say which, compare nothing
        return Figure(name=title, value=float("nan"), unit=_UNITS[name], peer=peer,
                      peer_value=s.certified_value, detail=f"Codac could not run: {exc}")  # fmt: skip
    if sense == "max":
        best = max(s.lower, sampled)
        gap_codac, gap_vimcert = relative_gap(best, value), relative_gap(best, s.upper)
    else:
        best = min(s.upper, sampled)
        gap_codac, gap_vimcert = relative_gap(value, best), relative_gap(s.lower, best)
    return Figure(
        name=title,
        value=value,
        unit=_UNITS[name],
        peer=peer,
        peer_value=s.certified_value,
        detail=(
            f"Codac gap {gap_codac:.2%} ({boxes} boxes, Gershgorin on interval H), vimcert gap "
            f"{gap_vimcert:.2%} ({s.boxes} boxes), against the best attained {best:.6g}, "
            f"{s.time_s:.1f} s each"
        ),
    )


def _kernel_figures(boxes: int) -> list[Figure]:
    """Boxes per second of the compiled kernel and of the NumPy path, same budget, same run."""
    robot = load_robot("ur5")
    dyn = build_dynamics(robot)
    ws = Workspace.from_robot(robot, vmax=1.0)
    if not available():
        return [Figure(name="compiled interval kernel, UR5", value=float("nan"), unit="boxes/s",
                       detail="not measured: no C compiler on PATH")]  # fmt: skip
    runs: dict[str, Callable[[StackEnclosure], Sandwich]] = {
        "c_H": lambda e: bound_c_H(dyn, ws, max_boxes=boxes, budget_s=1e6, enclosure=e),
        "zeta": lambda e: bound_zeta(dyn, ws, max_boxes=boxes, budget_s=1e6, enclosure=e),
        "H_eig_min": lambda e: bound_H_eig(
            dyn, ws, which="min", tol=0.02, max_boxes=boxes, budget_s=1e6, enclosure=e
        ),
    }
    out = []
    for name, run in runs.items():
        rate, side = {}, {}
        for compiled in (False, True):
            enc = H_enclosure(dyn, 1.0) if name == "H_eig_min" else dH_enclosure(dyn)
            set_compiled(enc, compiled)
            t0 = time.perf_counter()
            s = run(enc)
            rate[compiled] = s.boxes / (time.perf_counter() - t0)
            side[compiled] = s.certified_value
        rel = abs(side[True] - side[False]) / max(abs(side[False]), 1e-300)
        out.append(
            Figure(
                name=f"{name}, UR5, compiled interval kernel, {boxes} boxes",
                value=rate[True],
                unit="boxes/s",
                peer="NumPy path, same boxes, same run",
                peer_value=rate[False],
                target="faster than NumPy, certified side within 1e-9 relative",
                meets_target=bool(rate[True] > rate[False] and rel <= 1e-9),
                detail=(
                    f"certified side: kernel {side[True]:.10g}, NumPy {side[False]:.10g} "
                    f"(relative difference {rel:.2e}); speed-up {rate[True] / rate[False]:.2f}x"
                ),
            )
        )
    return out


def _model_figures(n_boxes: int) -> list[Figure]:
    """Narrow-box bounds of c_H and zeta on the UR5: the second-order trig model against
    the graph's first-order Taylor form (the bound it replaced), on the same boxes."""
    dyn = build_dynamics(load_robot("ur5"))
    enc = dH_enclosure(dyn)
    rng = np.random.default_rng(0)
    centre = rng.uniform(-np.pi, np.pi, (n_boxes, dyn.n))
    half = rng.uniform(0.02, 0.12, (n_boxes, dyn.n))
    lo, hi = centre - half, centre + half
    out = []
    for name, quad, graph in (
        ("c_H", c_h_bound_quadratic, c_h_bound_second),
        ("zeta", zeta_bound_quadratic, zeta_bound_second),
    ):
        rates, bounds = [], []
        for fn in (quad, graph):
            t0 = time.perf_counter()
            b = fn(enc, lo, hi)[0]
            rates.append(n_boxes / (time.perf_counter() - t0))
            bounds.append(b)
        ratio = float(np.median(bounds[0] / bounds[1]))
        out.append(
            Figure(
                name=f"{name} bound, UR5, {n_boxes} boxes of half-width 0.02-0.12 rad",
                value=rates[0],
                unit="boxes/s",
                peer="graph Taylor form (first order, affine arithmetic)",
                peer_value=rates[1],
                target="tighter than the peer",
                meets_target=bool(ratio < 1.0),
                detail=f"median bound ratio second-order model / peer {ratio:.4f}",
            )
        )
    return out


def _congruence_figure(n_box: int = 256, half: float = 0.15) -> Figure:
    robot = load_robot("ur5")
    dyn = build_dynamics(robot)
    ws = Workspace.from_robot(robot, vmax=1.0)
    enc = H_enclosure(dyn, 1.0)
    assert isinstance(enc, CongruenceEnclosure)
    lo0, hi0 = enc.reduce_box(np.asarray(ws.q_min), np.asarray(ws.q_max))
    rng = np.random.default_rng(0)
    pts = lo0 + (hi0 - lo0) * rng.uniform(size=(20000, lo0.size))
    target = 0.98 * float(np.min(np.linalg.eigvalsh(enc.points(pts)[:, 0])[:, 0]))
    centre = lo0 + (hi0 - lo0) * rng.uniform(size=(n_box, lo0.size))
    lo, hi = np.maximum(centre - half, lo0), np.minimum(centre + half, hi0)
    t0 = time.perf_counter()
    cong, _ = enc.bound.lambda_min_lower(lo, hi)
    t1 = time.perf_counter()
    hull, _ = stack_lambda_min_lower(enc.base, lo, hi)
    t2 = time.perf_counter()
    share_c, share_h = float(np.mean(cong[:, 0] >= target)), float(np.mean(hull[:, 0] >= target))
    return Figure(
        name=f"min eig H per box, UR5, {n_box} boxes of half-width {half} rad",
        value=share_c,
        unit="share certified",
        peer="interval hull of the same trig enclosure (Weyl, Cholesky, Taylor)",
        peer_value=share_h,
        target=">= 0.98 x sampled min on more boxes than the hull",
        meets_target=share_c > share_h,
        detail=(
            f"congruence {1e3 * (t1 - t0) / n_box:.2f} ms/box, hull "
            f"{1e3 * (t2 - t1) / n_box:.2f} ms/box; threshold {target:.6g} kg m^2"
        ),
    )


def figures(quick: bool) -> list[Figure]:
    """The bounds figures (quick: UR5 only, 3000 boxes per quantity, small Dask run)."""
    if quick:
        out = _robot_figures("ur5 (built-in)", partial(load_robot, "ur5"), 120.0, 3000)
    else:
        out = _robot_figures("ur5 (built-in)", partial(load_robot, "ur5"), 0.0, None)
        for label, rel in _ERD.items():
            path = _erd_path(rel)
            if path is None:
                continue
            out += _robot_figures(label, partial(load_robot, None, str(path)), 0.0, None)
    out += _kernel_figures(3000 if quick else 20000)
    out += _model_figures(512 if quick else 4096)
    out.append(_congruence_figure())
    out += bounds_dask.dask_figures(6000 if quick else 60000)
    return out
