"""`vimcert bounds`: certified workspace bounds (c_H, zeta, extreme eigenvalues of H)."""

from __future__ import annotations

import contextlib
from typing import TYPE_CHECKING

import click
from rich.console import Console
from rich.table import Table

from vimcert.cli._common import (
    budget_option,
    chain_options,
    emit,
    json_option,
    number,
    parse_vector,
    progress_bar,
    robot_options,
)
from vimcert.errors import InputError
from vimcert.inputs.numeric import BOXES, JOINT_POSITION, JOINT_SPEED, TOLERANCE, WORKERS

if TYPE_CHECKING:
    from vimcert.bounds.workspace.sandwich import Sandwich

__all__ = ["DEFAULT_BOXES", "bounds", "bounds_units", "guard_line"]

#: Default work budget of ``vimcert bounds`` in boxes over the four quantities: the result
#: depends on it and the inputs only. Tens of seconds to a few minutes serially on the
#: 6/7-DoF arms (the wall-clock guard, ``--budget``, is far beyond that).
DEFAULT_BOXES = 60000

_LABELS = {
    "c_H": "c_H",
    "zeta": "zeta",
    "H_eig_min": "min eig H",
    "H_eig_max": "max eig H",
}
_LEGEND = (
    "c_H = sup sum_i ||dH/dq_i||_2, zeta = sup ||Hdot||_2 / ||qdot||_2 over the joint box. "
    "Certified side: upper for c_H, zeta and max eig H; lower for min eig H. "
    "The other side is attained at 'at q' (sampled)."
)


def bounds_units(kinds: tuple[str, ...]) -> dict[str, str]:
    """The SI unit of each quantity and of "at q", for a robot with these joint kinds.

    H's entry ``(i, j)`` is in kg m^2 between two angles, kg m between an angle and a
    displacement, kg between two displacements; a norm over mixed entries has no single
    unit, so the map says so rather than printing a wrong one.

    Examples
    --------
    >>> bounds_units(("revolute", "continuous"))["c_H"]
    'kg m^2/rad'
    >>> bounds_units(("revolute", "prismatic"))["H_eig_min"]
    'SI, mixed (kg m^2, kg m, kg by joint pair)'
    """
    if all(k != "prismatic" for k in kinds):
        eig, per, at = "kg m^2", "kg m^2/rad", "rad"
    elif all(k == "prismatic" for k in kinds):
        eig, per, at = "kg", "kg/m", "m"
    else:
        eig = per = "SI, mixed (kg m^2, kg m, kg by joint pair)"
        at = "rad or m, by joint"
    return {"c_H": per, "zeta": per, "H_eig_min": eig, "H_eig_max": eig, "at_q": at}


def guard_line(budget_s: float, max_boxes: int) -> str:
    """The one line saying the wall-clock guard ended the run before its work budget.

    Examples
    --------
    >>> guard_line(2.0, 60000)
    'wall-clock guard hit: --budget 2 s ended the run before --max-boxes 60000 was spent; the numbers depend on this machine (raise --budget)'
    """
    return (
        f"wall-clock guard hit: --budget {budget_s:g} s ended the run before --max-boxes "
        f"{max_boxes} was spent; the numbers depend on this machine (raise --budget)"
    )


def _status(s: Sandwich) -> str:
    if not s.certified:
        return "NOT certified"
    if s.converged:
        return "certified"
    stopped = s.detail.get("stopped")
    return "certified, gap > tol" + (
        f" ({stopped} budget spent)" if stopped in ("boxes", "time") else ""
    )


@click.command()
@robot_options
@chain_options
@click.option(
    "--tol", type=number(TOLERANCE), default=0.01, show_default=True, help="Relative gap to reach."
)
@budget_option(
    "Wall-clock guard in seconds for all four quantities, only a safety net: when it "
    "fires before --max-boxes is spent the output says so, the JSON has guard_hit: true "
    "and the numbers depend on the machine."
)
@click.option(
    "--max-boxes",
    type=number(BOXES),
    default=DEFAULT_BOXES,
    show_default=True,
    help="Work budget: boxes bounded over all four quantities. The same inputs and box "
    "budget give the same numbers on any machine and any number of workers.",
)
@click.option(
    "--workers",
    type=number(WORKERS),
    default=None,
    help="Evaluate boxes on a Dask LocalCluster with this many worker processes.",
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="Evaluate boxes on the Dask cluster whose scheduler is at ADDRESS (tcp://host:8786).",
)
@click.option(
    "--engine",
    type=click.Choice(["auto", "trig", "graph"]),
    default="auto",
    show_default=True,
    help="Enclosures: trig (H as a certified trigonometric polynomial), graph (interval "
    "replay of the CRBA graph) or auto (trig when H qualifies).",
)
@click.option(
    "--order",
    type=click.Choice(["auto", "first", "second"]),
    default="auto",
    show_default=True,
    help="Per-box models of c_H and zeta: first (first-order Taylor forms), second "
    "(second-order models of H's trigonometric polynomial, tighter per box, slower; "
    "first where H is not one) or auto (the measured best per quantity).",
)
@json_option
def bounds(
    robot_name: str | None,
    urdf_path: str | None,
    q_min: str | None,
    q_max: str | None,
    vmax: str | None,
    lock: tuple[str, ...],
    joints: str | None,
    tol: float,
    budget_s: float,
    max_boxes: int,
    workers: int | None,
    scheduler: str | None,
    engine: str,
    order: str,
    as_json: bool,
) -> None:
    """Certified sandwiches of c_H, zeta and the eigenvalues of H over the joint box.

    Long on purpose: a command whose signature is its options (one parameter per flag).

    Each quantity gets a sampled side (attained at a reported configuration) and a
    certified side (branch and bound on rigorous interval enclosures). Exits 0 when every
    bound is certified within --tol, 1 when the budget ran out first.
    """
    if workers is not None and scheduler is not None:
        raise InputError("give --workers or --scheduler, not both")
    if scheduler is not None:  # before the robot and its dynamics are built: fail fast
        from vimcert.bounds.bnb.executor import check_scheduler

        check_scheduler(scheduler)
    # Deferred so that `vimcert --help` and bad flags stay fast.
    from vimcert.bounds.workspace.driver import workspace_bounds
    from vimcert.dynamics import build_dynamics
    from vimcert.robot import JointSelection, Workspace, load_robot

    robot = load_robot(robot_name, urdf_path, select=JointSelection.parse(lock, joints))
    speed = parse_vector(vmax, "--vmax", positive=True, rng=JOINT_SPEED)
    import numpy as np  # here: --help need not load numpy

    if speed is None and not np.all(np.isfinite(robot.v_max)):
        speed = [1.0]  # the bounds do not depend on the speed box; only validate it
    ws = Workspace.from_robot(
        robot,
        q_min=parse_vector(q_min, "--q-min", rng=JOINT_POSITION),
        q_max=parse_vector(q_max, "--q-max", rng=JOINT_POSITION),
        vmax=speed,
    )
    with contextlib.ExitStack() as stack:
        executor = None
        if workers is not None or scheduler is not None:
            from vimcert.bounds.bnb.executor import DaskExecutor

            # before the model is built: the workers start while this process builds it
            executor = stack.enter_context(DaskExecutor(workers=workers, address=scheduler))
        dyn = build_dynamics(robot)
        progress = stack.enter_context(progress_bar(not as_json))
        wb = workspace_bounds(
            dyn,
            ws,
            tol=tol,
            budget_s=budget_s,
            progress=progress,
            max_boxes=max_boxes,
            executor=executor,
            engine=engine,
            order=order,
        )
    units = bounds_units(robot.joint_kinds)
    payload = {**wb.to_dict(), "units": units}
    if robot.locked:
        payload["locked"] = dict(robot.locked)  # the bounds hold with these joints fixed

    def human(console: Console) -> None:
        table = Table(title=f"vimcert bounds: {wb.robot} ({wb.dof} DoF), tol {tol:g}")
        for col in ("quantity", "lower", "upper", "gap", "status", "boxes", "at q"):
            table.add_column(col, overflow="fold")
        for name, s in wb.sandwiches.items():
            table.add_row(
                _LABELS[name],
                f"{s.lower:.6g}",
                f"{s.upper:.6g}",
                f"{s.gap:.2%}",
                _status(s),
                str(s.boxes),
                "[" + ", ".join(f"{v:.3f}" for v in s.argmax) + "]",
            )
        console.print(table)
        console.print(
            "workspace: q_min = ["
            + ", ".join(f"{v:.4g}" for v in wb.q_min)
            + "], q_max = ["
            + ", ".join(f"{v:.4g}" for v in wb.q_max)
            + f"]; total {wb.time_s:.2f} s"
        )
        if robot.locked:
            console.print(
                "locked: " + ", ".join(f"{name} = {value:.6g}" for name, value in robot.locked)
            )
        console.print(
            f"units: c_H and zeta {units['c_H']}, eig H {units['H_eig_min']}, q {units['at_q']}"
        )
        console.print(_LEGEND)
        if wb.guard_hit:
            console.print(guard_line(budget_s, max_boxes), soft_wrap=True)

    emit(payload, wb.all_certified, as_json, human)
