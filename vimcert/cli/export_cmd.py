"""`vimcert export`: a gains file as a controller's configuration (ROS 2, JSON, C header)."""

from __future__ import annotations

import click
from rich.console import Console

from vimcert.cli._common import emit, json_option
from vimcert.errors import InputError

__all__ = ["export"]


@click.command()
@click.argument("gains", type=click.Path(dir_okay=False))
@click.option(
    "--format",
    "fmt",
    required=True,
    type=click.Choice(["ros2-control", "json", "c"]),
    help="ros2-control (parameter YAML), json (docs/export.md) or c (a header of constants).",
)
@click.option("-o", "--output", required=True, help="The file to write (atomically).")
@json_option
def export(gains: str, fmt: str, output: str, as_json: bool) -> None:
    """Write GAINS's gains and the certificate's assumptions for a controller.

    The file carries the joint and speed box, the stiffness envelope, the rate bound, the
    disturbance bound the design recorded, the units and the SHA-256 of GAINS.
    """
    from vimcert.io import atomic_write_text, check_writable_target
    from vimcert.runtime.assumptions import read_assumptions
    from vimcert.runtime.export import SCHEMA, SCHEMA_VERSION, render

    check_writable_target(output, "--output")  # before reading GAINS: one line, exit 2
    a = read_assumptions(gains)
    text = render(a, fmt)
    try:
        atomic_write_text(output, text)
    except OSError as exc:
        raise InputError(f"cannot write {output}: {exc.strerror or exc}") from exc
    payload = {
        "format": fmt,
        "output": output,
        "schema": SCHEMA,
        "version": SCHEMA_VERSION,
        "robot": a.robot,
        "joints": a.n,
        "conditions": list(a.conditions),
        "sha256": a.sha256,
        "bytes": len(text.encode("utf-8")),
    }

    def human(console: Console) -> None:
        console.print(
            f"{fmt} export of {gains} ({a.robot}, {a.n} joints, sha256 {a.sha256[:12]}...) "
            f"written to {output}"
        )

    emit(payload, True, as_json, human)
