"""`vimcert list`: every name a command accepts, so none has to be found in the source.

``vimcert list robots`` (``--robot``: the built-in robots and the ``erd:NAME`` robots of
example-robot-data), ``scenarios`` (``simulate --scenario``), ``derivations`` (``derive``,
``report --derivation``) and ``conditions`` (``design --condition``, ``verify
--condition``). Each list is read from the registry the command itself uses.
"""

from __future__ import annotations

from typing import Any

import click
from rich.console import Console
from rich.table import Table

from vimcert.cli._common import emit, json_option

__all__ = ["KINDS", "list_names", "names_of"]

#: What ``vimcert list`` can list, and which option takes the names.
KINDS: dict[str, str] = {
    "robots": "--robot NAME (bounds, design, refute); erd:NAME needs example-robot-data",
    "scenarios": "simulate --scenario NAME (or the path of a scenario YAML)",
    "derivations": "derive NAME, report --derivation NAME (or PATH.py)",
    "conditions": "design --condition NAME, verify --condition NAME",
}


def _robots() -> list[dict[str, Any]]:
    from vimcert.errors import InputError
    from vimcert.robot import builtin_robots
    from vimcert.robot.erd import FIXED_BASE, erd_robots_dir

    rows: list[dict[str, Any]] = [
        {"name": name, "source": "built-in", "available": True} for name in builtin_robots()
    ]
    try:
        erd_robots_dir()
        available, note = True, ""
    except InputError as exc:
        available, note = False, exc.message
    for name in sorted(FIXED_BASE):
        row: dict[str, Any] = {"name": f"erd:{name}", "source": "example-robot-data"}
        row["available"] = available
        if note:
            row["note"] = note
        rows.append(row)
    return rows


def _scenarios() -> list[dict[str, Any]]:
    from vimcert.simulate.named_scenarios import NAMED_SCENARIOS

    return [
        {"name": name, "robot": spec.get("robot", ""), "policy": _policy(spec)}
        for name, spec in NAMED_SCENARIOS.items()
    ]


def _policy(spec: dict[str, Any]) -> str:
    policy = spec.get("policy", "")
    return str(policy.get("kind", "")) if isinstance(policy, dict) else str(policy)


def _derivations() -> list[dict[str, Any]]:
    from vimcert.proof.loader import shipped_names

    return [{"name": name} for name in shipped_names()]


def _conditions() -> list[dict[str, Any]]:
    from vimcert.conditions import REGISTRY

    return [
        {"name": name, "designable": bool(getattr(cls, "designable", True))}
        for name, cls in REGISTRY.items()
    ]


def names_of(kind: str) -> list[dict[str, Any]]:
    """The rows of ``vimcert list KIND`` (each has at least a ``name``).

    Examples
    --------
    >>> [row["name"] for row in names_of("derivations")]
    ['corrected-iss', 'park-choi-2020']
    """
    return {
        "robots": _robots,
        "scenarios": _scenarios,
        "derivations": _derivations,
        "conditions": _conditions,
    }[kind]()


@click.command("list")
@click.argument("kind", type=click.Choice(list(KINDS)))
@json_option
def list_names(kind: str, as_json: bool) -> None:
    """List every name a command accepts: robots, scenarios, derivations, conditions.

    KIND is one of robots (--robot, including erd:NAME), scenarios (simulate --scenario),
    derivations (derive, report --derivation) or conditions (design/verify --condition).
    """
    rows = names_of(kind)
    payload = {"kind": kind, "used_by": KINDS[kind], "names": rows}

    def human(console: Console) -> None:
        table = Table(title=f"vimcert list {kind}")
        columns = list(dict.fromkeys(key for row in rows for key in row))
        for column in columns:
            table.add_column(column, overflow="fold")
        for row in rows:
            table.add_row(*(_cell(row.get(column, "")) for column in columns))
        console.print(table)
        console.print(f"used by: {KINDS[kind]}")

    emit(payload, True, as_json, human)


def _cell(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    return str(value)
