"""Design benchmarks: designs to a requirement (planar2, UR5), and Clarabel against SCS.

* ``iss-weighted design planar2``: the whole design to ``|d| <= 5 N m``, ``|x(0)| <= 0.2``
  (vmax 16 rad/s, K = 30 N m/rad). Target: certified in <= 15 s.
* ``iss-weighted design ur5``: the UR5 on its home pose +-0.15 rad (:data:`UR5_BOX`), K = 100
  N m/rad, per-joint speed bounds :data:`UR5_VMAX` (the URDF's pi rad/s on the wrist's last
  joint, lower on the heavy joints so that every speed facet of the region gives about the
  same energy; a higher bound there would cost damping without enlarging the region), to
  ``|d| <= 0.05 N m``, ``|x(0)| <= 1e-3``. Target: certified in <= 120 s. The budget counts
  work; the wall time is what this machine took (state its load).
* ``paper task planar2``: the paper's Fig. 3 load, a 50 N tip force at ``tool0`` mapped
  through the certified Jacobian bound over the whole joint box (:data:`PAPER_FORCE` at :data:`PAPER_FRAME`), with
  the paper's stiffness K = diag(180, 120) N m/rad: certified or not, per-joint ultimate
  bounds, gamma, decay, work, CPU and wall time, and the falsification's worst ratio of a
  joint's peak to its certified bound (from rest; target: every joint's position and speed
  bound within 5x of its peak, so the loosest ratio >= 0.2; the tightest is stated beside it).
* ``ur5 tool wrench`` (not in ``--quick``): the UR5 as shipped (``erd:ur5``) about its home
  pose +-:data:`UR5_TASK_BOX` rad, 20 N and 2 N m at ``tool0`` through the certified Jacobian
  bound, K = 200 N m/rad, checks of :data:`UR5_TASK_CHECK_BOXES` boxes, the same columns as
  the paper task (:func:`task_figure`); then the same task over the full box (+-pi on every
  joint, which covers the URDF's +-2 pi by periodicity).
* ``design SDP: Clarabel vs SCS``: the final SDP of each design solved by both, solve time
  ratio with both objective values side by side (target: the objectives agree to 1e-3).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from vimcert.bench import Figure
from vimcert.design import DesignSpec, design_gains
from vimcert.design.requirement import Requirement
from vimcert.design.synthesis import DesignResult

__all__ = ["figures", "paper_task_figure", "task_figure", "ur5_task_figure"]


def _solver_figure(label: str, res: DesignResult) -> Figure | None:
    c, s = res.solvers["clarabel"], res.solvers["scs"]
    if c is None or s is None:  # skipped: the design's budget was spent
        return None
    c_obj, s_obj = c["objective"], s["objective"]
    agree = None
    if c_obj is not None and s_obj is not None:
        agree = abs(c_obj - s_obj) <= 1e-3 * (1.0 + abs(c_obj))
    return Figure(
        name=f"design SDP ({label}): Clarabel vs SCS solve time",
        value=float(c["solve_time_s"] or c["wall_s"]),
        unit="s",
        peer="SCS",
        peer_value=float(s["solve_time_s"] or s["wall_s"]),
        target="objectives agree to 1e-3 (relative)",
        meets_target=agree,
        detail=(
            f"objective Clarabel {c_obj} vs SCS {s_obj}; iterations {c['iterations']} vs {s['iterations']}; "
            f"{res.solvers['sdp_constraints']} constraints on {res.solvers['samples']} sampled states"
        ),
    )


#: The UR5 home pose [rad]; the benchmark box is +-:data:`UR5_BOX` around it (it avoids the
#: wrist singularity q5 = 0, where lambda_min(H) -> 1.3e-4 kg m^2 and no enclosure proves H > 0).
UR5_HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
#: Half-width of the UR5 benchmark box [rad].
UR5_BOX = 0.15
#: Per-joint speed bounds of the UR5 benchmark [rad/s]: the speed facet of joint i holds
#: t_i vmax_i^2 of energy (t_i its effective inertia, about 0.96, 0.21, 8.4e-3, 3.0e-3,
#: 1.2e-4 kg m^2 for joints 2-6 on this box), so these give every facet about 1e-3 J with
#: the wrist's last joint at the URDF's pi rad/s. Joint 1 does not change H: no facet.
UR5_VMAX = np.array([np.pi, 0.04, 0.08, 0.4, 0.6, np.pi])


def _weighted_figure(name: str, res: DesignResult, target: str, limit: float | None) -> Figure:
    r = res.region
    region = (
        "no region"
        if r is None
        else f"|d| < {r.d_max:.4g} N m, |x(0)| <= {r.x0_max:.4g}, gamma {r.gamma:.4g}, "
        f"decay {r.decay_rate:.4g} 1/s"
    )
    ok = res.certified and (limit is None or res.wall_s <= limit)
    return Figure(
        name=name,
        value=res.wall_s,
        unit="s",
        target=target,
        meets_target=ok,
        detail=(
            f"status {res.status}; D = diag{tuple(round(float(d), 4) for d in np.diag(res.gains.D))}; "
            f"{region}; work {res.work.get('boxes_used')} boxes, {res.work.get('solves_used')} solves"
        ),
    )


#: The paper's task on planar2: stiffness [N m/rad], the tip force [N] at the frame.
PAPER_K = (180.0, 120.0)
PAPER_FORCE = 50.0
PAPER_FRAME = "tool0"
#: The speed box [rad/s] the region needs for that load: the speed facet of the light second
#: link sets the region (at 55 rad/s the sampled SDP supports 48.9 N m of the 55.9 needed).
PAPER_VMAX = 80.0


def paper_task_figure() -> Figure:
    """The planar2 paper-task design (module docstring), falsified."""
    from vimcert.design.context import load_context

    ctx = load_context("planar2", None, vmax=np.full(2, PAPER_VMAX))
    return task_figure("paper task planar2", ctx, PAPER_K, PAPER_FORCE, 0.0, PAPER_FRAME)


#: The UR5 tool-wrench task: about the home pose +-:data:`UR5_TASK_BOX` rad, 20 N and
#: 2 N m at tool0, K = 200 N m/rad on every joint.
UR5_TASK_BOX = 0.5
UR5_TASK_WRENCH = (20.0, 2.0)
UR5_TASK_K = (200.0,)
#: Its speed box [rad/s]: each speed facet holds about the 17.5 J the load needs
#: (vmax_i = sqrt(E / t_i), t_i the certified effective inertia; at 3 rad/s on every joint
#: the wrist's last facet holds 0.059 J and the sampled SDP carries 1.38 N m of 23.73; at
#: (10, 6, 12, 17, 16, 52) it carries 23.63 with joint 3's facet binding).
UR5_TASK_VMAX = np.array([11.0, 7.0, 13.0, 18.0, 17.0, 55.0])


#: Each certified check of the UR5 task, in boxes (``--check-boxes``): four times the default
#: 2000 (64000 over its 32 velocity vertices), so the check's enclosure needs less design slack.
UR5_TASK_CHECK_BOXES = 8000


def ur5_task_figure(vmax: float | np.ndarray = 3.0, full: bool = False) -> Figure:
    """The UR5 (``erd:ur5``, as shipped) designed for a tool wrench about its home pose.

    ``full``: over +-pi on every joint instead, which covers the URDF's +-2 pi box (+-pi on
    joint 3): every member of the check depends on q only through H(q) and dH/dq, which are
    2 pi-periodic in each revolute angle; the region's position facets then promise the
    smaller +-pi box.
    """
    from vimcert.design.context import load_context

    lo, hi = UR5_HOME - UR5_TASK_BOX, UR5_HOME + UR5_TASK_BOX
    label = f"ur5 tool wrench, home +-{UR5_TASK_BOX:g} rad"
    if full:
        lo, hi, label = np.full(6, -np.pi), np.full(6, np.pi), "ur5 tool wrench, full box +-pi"
    ctx = load_context("erd:ur5", None, q_min=lo, q_max=hi, vmax=vmax)
    force, moment = UR5_TASK_WRENCH
    return task_figure(
        label, ctx, UR5_TASK_K, force, moment, "tool0", check_boxes=UR5_TASK_CHECK_BOXES
    )


def task_figure(
    label: str,
    ctx: Any,
    k_min: tuple[float, ...],
    force: float,
    moment: float,
    frame: str,
    check_boxes: int | None = None,
) -> Figure:
    """A design for a wrench at ``frame`` over ``ctx``'s box, falsified from rest.

    The wrench reaches the joints through the certified Jacobian bound over the whole box;
    the figure states certified yes/no, gains, region, per-joint ultimate bounds, gamma,
    decay, boxes, solves, CPU and wall time and the falsification's ratios of each joint's
    peak to its certified bound.
    """
    from vimcert.crosscheck import falsify_gains
    from vimcert.design.gainsfile import gains_from_dict
    from vimcert.design.wrench import wrench_torque_bound
    from vimcert.errors import CheckFailed

    wall, cpu = time.perf_counter(), time.process_time()
    bound = wrench_torque_bound(
        ctx.robot, ctx.ws.q_min, ctx.ws.q_max, frame, force, moment, tol=1e-3, budget_s=120.0
    )
    spec = DesignSpec(
        "iss-weighted",
        k_min=k_min,
        objective="damping-only",
        requirement=Requirement(d_max=bound.torque_max),
        budget_s=3600.0,  # an outer guard only: the work budget decides
        check_boxes=check_boxes,
    )
    name = (
        f"{label}: {force:g} N, {moment:g} N m at {frame} (|J^T w| <= "
        f"{bound.torque_max:.4g} N m), K = diag{k_min}, vmax {ctx.ws.v_max.round(3).tolist()} rad/s"
    )
    try:
        res = design_gains(spec, context=ctx)
    except CheckFailed as exc:
        return Figure(
            name=name,
            value=time.perf_counter() - wall,
            unit="s",
            target="certified; joint peaks within 5x",
            meets_target=False,
            detail=(
                f"not certified: {exc.message}; CPU {time.process_time() - cpu:.1f} s, "
                f"wall {time.perf_counter() - wall:.1f} s"
            ),
        )
    r = res.region
    worst, loosest, joints = None, None, "no region"
    if r is not None and res.certified:
        jb = r.joint_bounds(bound.torque_max)
        if jb is not None:
            joints = (
                f"|e| <= {[round(v, 3) for v in jb['position_rad']]} rad, |e'| <= "
                f"{[round(v, 3) for v in jb['speed_rad_s']]} rad/s at {bound.torque_max:.4g} N m"
            )
        falsified = falsify_gains(gains_from_dict(res.gains_document()), context=ctx)
        if falsified.joints is not None:
            worst = float(falsified.joints["worst_ratio"])
            both = falsified.joints["ratio_position"] + falsified.joints["ratio_speed"]
            loosest = float(min(both))
    cpu_s, wall_s = time.process_time() - cpu, time.perf_counter() - wall
    region = (
        ""
        if r is None
        else f"region |d| < {r.d_max:.4g} N m, |x(0)| <= {r.x0_max:.4g}, set by "
        f"{r.binding_facet}; gamma {r.gamma:.4g}, decay {r.decay_rate:.4g} 1/s; "
    )
    return Figure(
        name=name,
        value=wall_s,
        unit="s",
        target="certified; every joint bound within 5x of its peak (loosest ratio >= 0.2)",
        meets_target=bool(res.certified and loosest is not None and loosest >= 0.2),
        detail=(
            f"certified {'yes' if res.certified else 'no'} ({res.status}); D = diag"
            f"{tuple(round(float(d), 3) for d in np.diag(res.gains.D))} N m s/rad; {joints}; "
            + region
            + f"work {res.work.get('boxes_used')} boxes, {res.work.get('solves_used')} solves; "
            f"CPU {cpu_s:.1f} s, wall {wall_s:.1f} s; falsification peak / bound per joint: "
            f"worst {'-' if worst is None else f'{worst:.3g}'}, loosest "
            f"{'-' if loosest is None else f'{loosest:.3g}'} (sampled, from rest)"
        ),
    )


def figures(quick: bool) -> list[Figure]:
    """Run the design benchmarks (see the module docstring)."""
    out: list[Figure] = [paper_task_figure()]
    if not quick:
        out.append(ur5_task_figure(UR5_TASK_VMAX))
        out.append(ur5_task_figure(UR5_TASK_VMAX, full=True))
    planar_req = design_gains(
        DesignSpec(
            "iss-weighted",
            k_min=(30.0,),
            objective="damping-only",
            requirement=Requirement(d_max=5.0, x0_max=0.2),
        ),
        robot="planar2",
        vmax=16.0,
    )
    out.append(
        _weighted_figure(
            "iss-weighted design planar2, |d| <= 5 N m, |x(0)| <= 0.2 (certified)",
            planar_req,
            "certified in <= 15 s",
            15.0,
        )
    )
    planar = design_gains(
        DesignSpec("iss", k_min=(180.0, 120.0), objective="damping-only", margin=0.01, budget_s=30),
        robot="planar2",
    )
    out.append(
        Figure(
            name="iss design planar2 (certified)",
            value=planar.wall_s,
            unit="s",
            target="certified",
            meets_target=planar.certified,
            detail=f"iterations {planar.iterations}, eps {planar.parameter:.4g}, D = diag{tuple(round(float(d), 4) for d in planar.gains.D.diagonal())}",
        )
    )
    ur5 = design_gains(
        DesignSpec(
            "iss-weighted",
            k_min=(100.0,),
            objective="damping-only",
            requirement=Requirement(d_max=0.05, x0_max=1e-3),
            budget_s=600.0,  # an outer guard only; the target is checked on the wall time
        ),
        robot="ur5",
        q_min=UR5_HOME - UR5_BOX,
        q_max=UR5_HOME + UR5_BOX,
        vmax=UR5_VMAX,
    )
    out.append(
        _weighted_figure(
            f"iss-weighted design ur5 (home +-{UR5_BOX:g} rad, per-joint vmax), "
            "|d| <= 0.05 N m, |x(0)| <= 1e-3",
            ur5,
            "certified in <= 120 s",
            120.0,
        )
    )
    for label, res in (
        ("planar2 iss-weighted", planar_req),
        ("planar2 iss", planar),
        ("ur5 iss-weighted", ur5),
    ):
        fig = _solver_figure(label, res)
        if fig is not None:
            out.append(fig)
    return out
