"""Shared CLI plumbing: --json output, exit codes, option validation, progress bars.

Every command returns its result through :func:`emit`, which enforces the CLI contract
(``docs/cli-contract.md``): with ``--json`` exactly one JSON document on stdout; otherwise a
human table; exit 0 when everything checked holds, 1 when a check failed.

Every numeric option is declared with :func:`number` and a named range of
:mod:`vimcert.inputs.numeric`, so one rule (finite, the same bounds for the same kind of
quantity) holds for every command, and a bad value is a one-line usage error (exit 2)
before any work starts.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Callable, Iterator
from typing import Any, TextIO

import click
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from vimcert.errors import InputError, WorkspaceError
from vimcert.inputs.numeric import BUDGET_S, REAL, TOLERANCE, Range, parse_number, parse_real
from vimcert.io import dumps_json
from vimcert.progress import ProgressFn

__all__ = [
    "GUARD_S",
    "RangedNumber",
    "budget_option",
    "chain_options",
    "emit",
    "json_option",
    "number",
    "parse_vector",
    "progress_bar",
    "quiet_stdout",
    "ranged_option",
    "result_stream",
    "robot_options",
    "tol_option",
]

#: Where results go while a command runs (see :func:`quiet_stdout`); a stack for nesting.
_RESULTS: list[TextIO] = []


def result_stream() -> TextIO:
    """The stream for vimcert's own output: the real stdout, also inside :func:`quiet_stdout`."""
    return _RESULTS[-1] if _RESULTS else sys.stdout


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """Discard what libraries print through ``sys.stdout`` while a command runs.

    SCS, for one, prints its status through Python's ``sys.stdout`` (``Failure:interrupted``
    on Ctrl-C); vimcert's results go to :func:`result_stream` instead, so a ``--json``
    document cannot be corrupted by anything a library prints.
    """
    _RESULTS.append(sys.stdout)
    sink = open(os.devnull, "w", encoding="utf-8")  # noqa: SIM115  (closed below)
    sys.stdout = sink
    try:
        yield
    finally:
        sys.stdout = _RESULTS.pop()
        sink.close()


json_option = click.option(
    "--json", "as_json", is_flag=True, help="Write exactly one JSON document to stdout."
)


class RangedNumber(click.ParamType):
    """A click type accepting a finite number (or integer) inside a :class:`Range`.

    Examples
    --------
    >>> from vimcert.inputs.numeric import TOLERANCE
    >>> RangedNumber(TOLERANCE).convert("0.5", None, None)
    0.5
    >>> RangedNumber(TOLERANCE).convert("1e9", None, None)
    Traceback (most recent call last):
    ...
    click.exceptions.BadParameter: '1e9' is not a number in [1e-12, 1)
    """

    def __init__(self, rng: Range) -> None:
        self.rng = rng
        self.name = "integer" if rng.integer else "number"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        text = value if isinstance(value, str) else repr(value)
        try:
            x = parse_number(text, "", self.rng)
        except InputError as exc:
            self.fail(exc.message.split(": ", 1)[-1], param, ctx)
        return int(x) if self.rng.integer else float(x)


def number(rng: Range) -> RangedNumber:
    """The click type of a numeric option in ``rng`` (see :class:`RangedNumber`)."""
    return RangedNumber(rng)


#: Default of every command's ``--budget``, the outer wall-clock guard in seconds. Each
#: command's result is fixed by its work budgets (boxes, solves); the guard is only a safety
#: net against a run that would not end, so it is set far beyond what any documented example
#: takes (the README's 6/7-DoF ``bounds`` examples run in minutes on a loaded 2-core
#: machine): by default no result depends on the machine's speed.
GUARD_S = 3600.0


def budget_option(help_text: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """The ``--budget`` option (seconds, default :data:`GUARD_S`, in :data:`BUDGET_S`)."""
    return click.option(
        "--budget",
        "budget_s",
        type=number(BUDGET_S),
        default=GUARD_S,
        show_default=True,
        help=help_text,
    )


def emit(
    payload: dict[str, Any],
    ok: bool,
    as_json: bool,
    human: Callable[[Console], None],
) -> None:
    """Print a command's result and exit with the contract's code.

    Parameters
    ----------
    payload
        The JSON document (``--json``).
    ok
        Whether everything the command checked holds (exit 0) or not (exit 1).
    as_json
        Whether ``--json`` was given.
    human
        Renders the human-readable table on a rich console.
    """
    stream = result_stream()
    if as_json:
        click.echo(dumps_json(payload), file=stream)
    else:
        human(Console(file=stream, soft_wrap=False))
    stream.flush()  # a full device or a closed pipe fails here, inside the command
    sys.exit(0 if ok else 1)


def parse_vector(
    text: str | None, name: str, *, positive: bool = False, rng: Range = REAL
) -> list[float] | None:
    """Parse ``"1.0"`` or ``"-1, 0.5, 2"`` into floats, each a number of :func:`parse_real`.

    Blanks around an entry are allowed; an empty entry (``"1,,2"``, a trailing comma) or
    blanks inside one (``"1 2"``, which would otherwise read as 12) are refused, and so are
    NaN, inf and values off ``rng``.

    Parameters
    ----------
    text
        The option's value, or None when the option was not given.
    name
        The option's name, for the error message.
    positive
        Require every value to be > 0.
    rng
        The admissible range of each value.

    Examples
    --------
    >>> parse_vector("1, 2.5", "--k-min")
    [1.0, 2.5]
    >>> parse_vector("1,1e400", "--k-min")
    Traceback (most recent call last):
    ...
    vimcert.errors.WorkspaceError: --k-min: '1e400' is not finite
    >>> parse_vector("1,", "--vmax")
    Traceback (most recent call last):
    ...
    vimcert.errors.WorkspaceError: --vmax: entry 2 of '1,' is empty
    """
    if text is None:
        return None
    if not text.strip():
        raise WorkspaceError(f"{name}: empty value")
    parts = text.split(",")
    values = []
    for k, part in enumerate(parts, start=1):
        if not part.strip():
            raise WorkspaceError(f"{name}: entry {k} of {text!r} is empty")
        v = parse_real(part, name, error=WorkspaceError)
        if positive and v <= 0:
            raise WorkspaceError(f"{name}: {v} must be > 0")
        if not rng.contains(v):
            raise WorkspaceError(f"{name}: {part.strip()} is not {rng.describe()}")
        values.append(v)
    return values


def robot_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """Add ``--robot``, ``--urdf``, ``--q-min``, ``--q-max`` and ``--vmax`` to a command."""
    options = [
        click.option(
            "--robot", "robot_name", default=None, help="Built-in robot name (default planar2)."
        ),
        click.option("--urdf", "urdf_path", default=None, help="Path of a fixed-base URDF."),
        click.option(
            "--q-min", default=None, help="Lower joint limits: a scalar or a comma list (rad or m)."
        ),
        click.option(
            "--q-max", default=None, help="Upper joint limits: a scalar or a comma list (rad or m)."
        ),
        click.option(
            "--vmax", default=None, help="Joint speed bound |qdot_i| <= vmax: scalar or comma list."
        ),
    ]
    for option in reversed(options):
        func = option(func)
    return func


@contextlib.contextmanager
def progress_bar(enabled: bool) -> Iterator[ProgressFn | None]:
    """Yield a rich progress callback when ``enabled`` and stdout is a terminal, else None."""
    stream = result_stream()
    if not enabled or not stream.isatty():
        yield None
        return
    bar = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.percentage:>3.0f}%"),
        TimeElapsedColumn(),
        console=Console(file=stream),
        transient=True,
    )
    task = bar.add_task("working", total=1.0)

    def update(done: float, total: float, description: str) -> None:
        bar.update(task, completed=done, total=total, description=description)

    with bar:
        yield update


def chain_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """Add ``--lock NAME=VALUE`` (repeatable) and ``--joints NAME,...`` to a command.

    The command receives ``lock`` (a tuple of strings) and ``joints`` (a string or None);
    :meth:`vimcert.robot.JointSelection.parse` turns them into the selection.
    """
    func = click.option(
        "--joints",
        default=None,
        metavar="NAME,...",
        help="Certify only these joints; the others are locked (--lock value, else 0).",
    )(func)
    return click.option(
        "--lock",
        multiple=True,
        metavar="NAME=VALUE",
        help="Lock a joint at VALUE (rad or m), e.g. a gripper; repeatable. Locking a "
        "mimic joint's leader locks the mimic joint too.",
    )(func)


def ranged_option(
    *decls: str, rng: Range, default: float | None = None, help: str
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """A numeric option in ``rng`` (:func:`number`), its default shown when it has one."""
    return click.option(
        *decls, type=number(rng), default=default, show_default=default is not None, help=help
    )


#: ``--tol``: the relative tolerance of the certified enclosures (design, verify).
tol_option = ranged_option(
    "--tol", rng=TOLERANCE, default=1e-3, help="Relative tolerance of the certified enclosures."
)
