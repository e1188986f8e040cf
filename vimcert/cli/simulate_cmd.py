"""`vimcert simulate`: run a closed-loop scenario on the full rigid-body dynamics.

Exit 0 when the run completed and its checks held on every sample (Theorem 2's hypotheses
(12) and (13) for the paper's policies; the envelope, rate and Q >= 0 for the safe policy;
and, with ``--check-convergence``, every summary figure changed by < 1 % at dt/2); exit 1
otherwise; exit 2 on a bad scenario.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click
from rich.console import Console
from rich.table import Table

from vimcert.cli._common import (
    chain_options,
    emit,
    json_option,
    number,
    out_dir_type,
    progress_bar,
)
from vimcert.errors import ScenarioError
from vimcert.inputs.numeric import DURATION_S

__all__ = ["POLICIES", "simulate"]

#: Mirrors vimcert.simulate.policies.POLICY_NAMES (a test keeps them equal); spelled out here
#: so that loading the CLI does not import Pinocchio for every command.
POLICIES = ("constant", "paper26", "symmetrised", "safe")


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


@click.command()
@click.option(
    "--scenario",
    "scenario",
    required=True,
    help="park-choi-fig3, park-choi-fig3-safe, park-choi-fig5 (`vimcert list scenarios`), "
    "or the path of a scenario YAML.",
)
@click.option(
    "--dt", type=number(DURATION_S), default=None, help="Step (s); overrides the scenario's."
)
@click.option(
    "--t-end",
    "t_end",
    type=number(DURATION_S),
    default=None,
    help="Horizon (s); overrides the scenario's.",
)
@click.option(
    "--policy",
    type=click.Choice(POLICIES),
    default=None,
    help="Stiffness policy; overrides the scenario's.",
)
@click.option(
    "--backend",
    type=click.Choice(["auto", "casadi", "pinocchio"]),
    default="auto",
    help="Compiled CasADi loop or the Python loop over Pinocchio (auto: CasADi if supported).",
)
@chain_options
@click.option(
    "--check-convergence", is_flag=True, help="Rerun at dt/2 and report every figure's change."
)
@click.option(
    "--out",
    "out_dir",
    type=out_dir_type(),
    default=None,
    help="Write the full log (log.npz), summary.json and the plots (SVG and PNG) in this "
    "directory (created if missing).",
)
@json_option
def simulate(
    scenario: str,
    dt: float | None,
    t_end: float | None,
    policy: str | None,
    backend: str,
    lock: tuple[str, ...],
    joints: str | None,
    check_convergence: bool,
    out_dir: Path | None,
    as_json: bool,
) -> None:
    """Simulate a scenario and check the stability conditions along the run.

    Long on purpose: a command whose signature is its options (one parameter per flag).
    """
    from vimcert.io import atomic_write_text, dumps_json, staged_directory
    from vimcert.simulate import run_scenario

    if dt is not None and not dt > 0:
        raise ScenarioError(f"--dt must be > 0, got {dt}")
    if out_dir is not None:  # before the run: a result that cannot be saved is wasted
        from vimcert.io import check_writable_dir

        check_writable_dir(out_dir, "--out")
    from vimcert.robot import JointSelection  # imports Pinocchio: only when simulating

    selection = JointSelection.parse(lock, joints)
    with progress_bar(not as_json) as progress:
        result = run_scenario(
            scenario,
            dt=dt,
            policy=policy,
            t_end=t_end,
            check_convergence=check_convergence,
            backend=backend,
            progress=progress,
            select=None if selection.empty else selection,
        )
    payload = result.to_dict()
    if out_dir is not None:
        from vimcert.simulate.plots import write_plots

        try:  # all files or none: staged, then moved into place together
            with staged_directory(out_dir) as stage:
                names = [result.log.save_npz(stage / "log.npz").name]
                names += [p.name for p in write_plots(result, stage)]
                atomic_write_text(stage / "summary.json", dumps_json(payload))
        except OSError as exc:
            where = exc.filename or out_dir
            raise ScenarioError(
                f"--out {out_dir}: cannot write {where} ({exc.strerror or exc})"
            ) from exc
        payload["files"] = [str(out_dir / name) for name in [*names, "summary.json"]]

    def human(console: Console) -> None:
        s = payload
        table = Table(title=f"vimcert simulate {s['scenario']} ({s['robot']}, {s['backend']})")
        table.add_column("figure")
        table.add_column("value")
        rows = [
            ("policy", s["policy"]["kind"]),
            ("t_end / dt / steps", f"{s['t_end']:.6g} s / {s['dt']:.3g} s / {s['steps']}"),
            ("max |e| / final |e|", f"{s['max_norm_e']:.6g} / {s['final_norm_e']:.6g} rad"),
            ("max Vdot", s["max_Vdot"]),
            ("share of samples with Vdot > 0", s["frac_Vdot_positive"]),
            (
                "(12) max lambda_max / share violated",
                f"{s['cond12']['max']:.6g} / {s['cond12']['frac_violated']:.4g}",
            ),
            ("(13) min margin", s["cond13"]["min_margin"]),
            ("(34) min margin", s["cond34"]["min_margin"]),
            (
                "K min eig / max asymmetry",
                f"{s['K']['min_eig']:.6g} / {s['K']['max_asymmetry']:.6g}",
            ),
            (f"corrected Q min eig (eps = {s['iss_eps']:.4g})", s["iss_Q_min_eig"]),
            ("wall / realtime factor", f"{s['wall_s']:.3g} s / {s['realtime_factor']:.3g}x"),
            (
                "integration loop alone",
                f"{s['wall_integrate_s']:.3g} s / {s['realtime_factor_integrate']:.3g}x",
            ),
        ]
        for name, ok in s["checks"].items():
            rows.append((f"check {name}", "holds" if ok else "FAILS"))
        if "convergence" in s:
            conv = s["convergence"]
            rows.append(
                (
                    "convergence at dt/2",
                    "ok" if conv["ok"] else f"changed > 1 %: {', '.join(conv['unconverged'])}",
                )
            )
        for name, value in rows:
            table.add_row(name, _fmt(value))
        console.print(table)
        for path in s.get("files", []):
            console.print(f"wrote {path}")

    emit(payload, result.holds, as_json, human)
