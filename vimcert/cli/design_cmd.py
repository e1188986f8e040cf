"""`vimcert design` (synthesise certified gains) and `vimcert verify` (re-check a gains file)."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import click

from vimcert.cli._common import (
    budget_option,
    chain_options,
    emit,
    json_option,
    parse_vector,
    progress_bar,
    ranged_option,
    robot_options,
    tol_option,
)
from vimcert.cli._names import DESIGNABLE_CONDITIONS, OBJECTIVES, STRUCTURES
from vimcert.errors import InfeasibleDesign, InputError
from vimcert.inputs.numeric import (
    ALPHA,
    BOXES,
    DAMPING,
    DAMPING_FLOOR,
    DISTURBANCE,
    EPS,
    ERROR_RADIUS,
    ISS_GAIN,
    ITERATIONS,
    JOINT_POSITION,
    JOINT_SPEED,
    MARGIN,
    RATE,
    SAMPLES,
    SEED,
    SOLVES,
    STIFFNESS,
    WEIGHT,
    Range,
)

if TYPE_CHECKING:  # the engines load when a design runs, not for --help
    from vimcert.design import DesignSpec
    from vimcert.design.synthesis import DesignResult

__all__ = ["design"]


def _check_output(output: str) -> None:
    """Refuse an ``--output`` that no file can be written to, before any work."""
    from vimcert.io import check_writable_target

    check_writable_target(output, "--output")  # also a read-only mount, /proc


#: ``vimcert design``'s numeric options: (flags, range, default, help); one line each.
_DESIGN_NUMBERS: tuple[tuple[tuple[str, ...], Range, float | None, str], ...] = (
    (("--weight",), WEIGHT, 1.0, "Weight w of D in the objective."),
    (("--damping-min", "d_min"), DAMPING_FLOOR, 0.0, "Damping floor: D >= d I [N m s/rad]."),
    (("--damping-max", "damping_max"), DAMPING, None, "Damping cap [N m s/rad]."),
    (
        ("--d-max", "disturbance"),
        DISTURBANCE,
        None,
        "Requirement: certify joint-torque disturbances ||d||_inf = sup_t |d(t)|_2 < this [N m] "
        "(Euclidean over the joints) (iss-weighted).",
    ),
    (("--x0-max",), ERROR_RADIUS, None, "Requirement: initial error |x(0)| [rad, rad/s]."),
    (("--gamma-max",), ISS_GAIN, None, "Requirement: largest ISS gain."),
    (("--decay-min",), EPS, None, "Requirement: smallest decay rate [1/s]."),
    (
        ("--max-boxes",),
        BOXES,
        4_000_000,
        "Work budget: boxes bounded by all certified checks together.",
    ),
    (
        ("--check-boxes",),
        BOXES,
        None,
        "Work budget of each certified check, in boxes (verify gives its checks the same) "
        "[default: 64000 / the velocity vertices over the joints H depends on: 32000 for "
        "planar2, 2000 for ur5].",
    ),
    (("--max-solves",), SOLVES, 400, "Work budget: SDP solves."),
    (
        ("--kdot-max", "mu"),
        RATE,
        0.0,
        "Stiffness growth rate mu: Kdot <= 2 mu K (caps alpha <= 1/(1+2mu)).",
    ),
    (("--alpha",), ALPHA, None, "Fix alpha (paper conditions); default: grid search."),
    (("--eps",), EPS, None, "Fix eps (iss); default: line search."),
    (("--margin",), MARGIN, 0.01, "iss margin c: P >= cI, Q >= cI."),
    (("--max-iterations",), ITERATIONS, 12, "Counterexample-guided iterations."),
    (("--samples",), SAMPLES, None, "Initial sampled configurations."),
    (("--seed",), SEED, 0, "Sampling seed."),
)


def _design_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """Every option of ``vimcert design`` but the robot, the chain and ``--json``.

    Long on purpose: the option declarations, one per flag, in the order --help shows them.
    """
    number_of = {
        flags[0]: ranged_option(*flags, rng=rng, default=d, help=text)
        for flags, rng, d, text in _DESIGN_NUMBERS
    }
    choice_of = {
        flag: click.option(
            flag, type=click.Choice(values), default=default, show_default=True, help=text
        )
        for flag, values, default, text in (
            ("--condition", list(DESIGNABLE_CONDITIONS), "iss-weighted", "Condition to certify."),
            ("--structure", list(STRUCTURES), "diagonal", "Gain matrix structure."),
            ("--objective", list(OBJECTIVES), "trace", "What 'minimal' means."),
        )
    }
    stiffness = [
        click.option(
            "--k-min",
            default="1.0",
            show_default=True,
            help="Stiffness floor (paper) / envelope lower end (iss): scalar or list.",
        ),
        click.option(
            "--k-max",
            default=None,
            help="Stiffness cap (paper) / envelope upper end (iss): scalar or list.",
        ),
    ]
    wrench = [
        click.option(
            "--wrench-max",
            default=None,
            metavar="F,TAU",
            help="Requirement: a wrench at --frame with |f| <= F [N], |m| <= TAU [N m], mapped "
            "to a certified joint-torque bound (added to --d-max) (iss-weighted).",
        ),
        click.option(
            "--frame",
            default=None,
            metavar="NAME",
            help="Frame the --wrench-max wrench acts at (its origin, world axes); default the "
            "end effector.",
        ),
    ]
    output = [
        click.option(
            "-o",
            "--output",
            default=None,
            help="Write the gains file here (YAML; JSON if it ends in .json).",
        ),
        click.option(
            "--simulate",
            is_flag=True,
            help="Cross-check a certified design by worst-case simulation (see verify --simulate).",
        ),
    ]
    guard = budget_option(
        "Wall-clock guard of the whole design [s] (the budget proper counts work)."
    )
    n = number_of
    options: list[Callable[[Callable[..., Any]], Callable[..., Any]]] = [
        *choice_of.values(),
        n["--weight"],
        *stiffness,
        n["--damping-min"],
        n["--damping-max"],
        n["--d-max"],
        *wrench,
        *(n[f] for f in ("--x0-max", "--gamma-max", "--decay-min", "--max-boxes")),
        n["--check-boxes"],
        *(n[f] for f in ("--max-solves", "--kdot-max", "--alpha", "--eps", "--margin")),
        tol_option,
        guard,
        *(n[f] for f in ("--max-iterations", "--samples", "--seed")),
        *output,
    ]
    for option in reversed(options):
        func = option(func)
    return func


@click.command()
@robot_options
@chain_options
@_design_options
@json_option
def design(
    robot_name: str | None,
    urdf_path: str | None,
    q_min: str | None,
    q_max: str | None,
    vmax: str | None,
    lock: tuple[str, ...],
    joints: str | None,
    condition: str,
    structure: str,
    objective: str,
    weight: float,
    k_min: str,
    k_max: str | None,
    d_min: float,
    damping_max: float | None,
    disturbance: float | None,
    wrench_max: str | None,
    frame: str | None,
    x0_max: float | None,
    gamma_max: float | None,
    decay_min: float | None,
    max_boxes: int,
    check_boxes: int | None,
    max_solves: int,
    mu: float,
    alpha: float | None,
    eps: float | None,
    margin: float,
    tol: float,
    budget_s: float,
    max_iterations: int,
    samples: int | None,
    seed: int,
    output: str | None,
    as_json: bool,
    simulate: bool = False,
) -> None:
    """Synthesise minimal gains that a condition certifies over the workspace.

    Long on purpose: a command whose signature is its options (one parameter per flag).

    Exits 0 when the design is certified, 1 when it is not (or is infeasible).
    """
    if output is not None:  # before the design: a run that cannot be saved is wasted
        _check_output(output)
    from vimcert.design import DesignSpec, design_gains
    from vimcert.design.budget import BudgetSpent
    from vimcert.design.requirement import Requirement

    wrench = _wrench_request(wrench_max, frame, condition)
    k_lo = parse_vector(k_min, "--k-min", positive=True, rng=STIFFNESS)
    k_hi = parse_vector(k_max, "--k-max", positive=True, rng=STIFFNESS)
    if k_lo is None:  # --k-min has a default; None only from a programmatic call
        raise InputError("--k-min: give the stiffness floor")
    spec = DesignSpec(
        condition=condition,
        structure=structure,
        objective=objective,
        weight=weight,
        k_min=tuple(k_lo),
        k_max=None if k_hi is None else tuple(k_hi),
        d_min=d_min,
        d_max=damping_max,
        mu=mu,
        alpha=alpha,
        eps=eps,
        margin=margin,
        tol=tol,
        budget_s=budget_s,
        max_iterations=max_iterations,
        samples=samples,
        seed=seed,
        requirement=Requirement(
            d_max=disturbance, x0_max=x0_max, gamma_max=gamma_max, decay_min=decay_min
        ),
        max_boxes=max_boxes,
        max_solves=max_solves,
        check_boxes=check_boxes,
    )
    from vimcert.robot import JointSelection  # imports Pinocchio: only when designing

    ctx, spec, bound = _load(
        spec,
        robot_name,
        urdf_path,
        q_min,
        q_max,
        vmax,
        JointSelection.parse(lock, joints),
        wrench,
    )
    try:
        with progress_bar(not as_json) as progress:
            res = design_gains(spec, context=ctx, progress=progress)
    except (InfeasibleDesign, BudgetSpent) as exc:
        tradeoff = getattr(exc, "tradeoff", None)
        if not as_json and not tradeoff:
            raise  # one line on stderr (binding constraint or spent budget; what to do), exit 1
        message = " ".join(exc.message.split())
        spent = isinstance(exc, BudgetSpent)
        doc = {
            "status": "budget" if spent else "infeasible",
            "certified": False,
            "condition": spec.condition,
            "binding": exc.binding,
            "suggestion": exc.suggestion,
            "requirement": spec.requirement.to_dict(),
            **({"wrench": bound.to_dict()} if bound is not None else {}),
            # The same error document every command gives with --json, inside the richer one.
            "error": {"kind": "budget" if spent else "infeasible_design", "message": message},
        }
        if tradeoff:
            doc["tradeoff"] = tradeoff
        from vimcert.cli.design_view import tradeoff_human

        click.echo(f"vimcert: error: {message}", err=True)
        emit(doc, False, as_json, tradeoff_human(tradeoff or []))
        return
    if bound is not None:
        res = replace(res, wrench=bound)
    _finish(res, output, urdf_path, robot_name, as_json, simulate)


def _load(
    spec: DesignSpec,
    robot_name: str | None,
    urdf_path: str | None,
    q_min: str | None,
    q_max: str | None,
    vmax: str | None,
    select: Any,
    wrench: tuple[float, float, str | None] | None,
) -> tuple[Any, DesignSpec, Any]:
    """The design's context and spec, with a wrench bound mapped into the requirement."""
    from vimcert.design.context import load_context

    ctx = load_context(
        robot_name,
        urdf_path,
        q_min=parse_vector(q_min, "--q-min", rng=JOINT_POSITION),
        q_max=parse_vector(q_max, "--q-max", rng=JOINT_POSITION),
        vmax=parse_vector(vmax, "--vmax", positive=True, rng=JOINT_SPEED),
        select=None if select.empty else select,
    )
    if wrench is None:
        return ctx, spec, None
    from vimcert.design.wrench import wrench_torque_bound

    force, moment, frame = wrench
    bound = wrench_torque_bound(
        ctx.robot,
        ctx.ws.q_min,
        ctx.ws.q_max,
        frame or ctx.robot.ee_frame,
        force,
        moment,
        tol=spec.tol,
        budget_s=spec.budget_s,
    )
    # a joint-torque bound given with --d-max adds to the wrench's (triangle inequality)
    d_max = bound.torque_max + (spec.requirement.d_max or 0.0)
    return ctx, replace(spec, requirement=replace(spec.requirement, d_max=d_max)), bound


def _wrench_request(
    wrench_max: str | None, frame: str | None, condition: str
) -> tuple[float, float, str | None] | None:
    """``--wrench-max``/``--frame`` checked before any work: ``(F, TAU, frame)`` or None."""
    if frame is not None and not frame.strip():
        raise InputError("--frame: empty frame name (give a frame of the robot, e.g. tool0)")
    if wrench_max is None:
        if frame is not None:
            raise InputError("--frame: give --wrench-max F,TAU too (the wrench that acts there)")
        return None
    from vimcert.conditions import condition_class

    if not condition_class(condition).requirement_driven:
        raise InputError(
            f"--wrench-max: {condition} is not designed to a requirement; use iss-weighted"
        )
    from vimcert.design.wrench import parse_wrench

    force, moment = parse_wrench(wrench_max)
    return force, moment, frame


def _finish(
    res: DesignResult,
    output: str | None,
    urdf_path: str | None,
    robot_name: str | None,
    as_json: bool,
    simulate: bool,
) -> None:
    from vimcert.cli.design_view import design_human
    from vimcert.design import save_gains

    if urdf_path and output and not os.path.isabs(urdf_path):
        # a gains file reads a relative URDF path from its own folder, not from the cwd
        urdf_path = os.path.relpath(
            os.path.abspath(urdf_path), os.path.dirname(os.path.abspath(output))
        )
    doc = res.gains_document(
        robot_key="urdf" if urdf_path else "robot", robot_value=urdf_path or robot_name or res.robot
    )
    if output:
        try:
            save_gains(output, doc, as_json=output.endswith(".json"))
        except OSError as exc:
            raise InputError(f"cannot write {output}: {exc.strerror or exc}") from exc
    payload, ok, human = (
        {**doc, "mass_matrix": res.mass_matrix, "history": res.history, "wall_s": res.wall_s},
        res.certified,
        design_human(res, output),
    )
    if simulate and res.certified:
        from vimcert.crosscheck.summary import with_simulation
        from vimcert.design.gainsfile import gains_from_dict

        payload, ok, human = with_simulation(gains_from_dict(doc), payload, ok, human)
    emit(payload, ok, as_json, human)
