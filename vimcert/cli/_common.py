"""Shared CLI plumbing: --json output, exit codes, option validation, progress bars.

Every command returns its result through :func:`emit`, which enforces the CLI contract
(``docs/cli-contract.md``): with ``--json`` exactly one JSON document on stdout; otherwise a
human table; exit 0 or 1 as :mod:`vimcert.cli.exit_codes` says for the command.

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
from pathlib import Path
from typing import Any, TextIO

import click
from rich.console import Console

from vimcert.errors import InputError, WorkspaceError
from vimcert.inputs.numeric import BUDGET_S, REAL, TOLERANCE, Range, parse_number, parse_real
from vimcert.io import dumps_json
from vimcert.progress import ProgressFn

__all__ = [
    "GUARD_S",
    "PIPE_WIDTH",
    "STAGE_LOG_AFTER_S",
    "STAGE_PREFIX",
    "STAGE_REPEAT_S",
    "RangedNumber",
    "budget_option",
    "chain_options",
    "emit",
    "json_option",
    "number",
    "out_dir_type",
    "parse_vector",
    "progress_bar",
    "quiet_stdout",
    "ranged_option",
    "result_stream",
    "robot_options",
    "table_console",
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


class OutDir(click.ParamType):
    """An output directory: a non-empty path (``--out ''`` would mean the current directory).

    Examples
    --------
    >>> OutDir().convert("runs/a", None, None)
    PosixPath('runs/a')
    >>> OutDir().convert(" ", None, None)
    Traceback (most recent call last):
    ...
    click.exceptions.BadParameter: an empty path names no directory
    """

    name = "directory"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        if isinstance(value, Path):
            return value
        if not str(value).strip():
            self.fail("an empty path names no directory", param, ctx)
        return Path(value)


def out_dir_type() -> OutDir:
    """The click type of an ``--out DIR`` option (see :class:`OutDir`)."""
    return OutDir()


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


#: Width of the tables when stdout is not a terminal and ``COLUMNS`` is unset: a piped or
#: logged table keeps one line per row instead of wrapping at rich's default of 80.
PIPE_WIDTH = 200


def table_console(stream: TextIO) -> Console:
    """The console a command's table is printed on: the terminal's width, else ``COLUMNS``,
    else :data:`PIPE_WIDTH`.

    Examples
    --------
    >>> import io, os
    >>> table_console(io.StringIO()).width == int(os.environ.get("COLUMNS") or PIPE_WIDTH)
    True
    """
    width = None
    with contextlib.suppress(AttributeError, ValueError, OSError):
        if not stream.isatty():
            width = PIPE_WIDTH
    columns = os.environ.get("COLUMNS", "")
    if width is not None and columns.strip().isdigit() and int(columns) > 0:
        width = int(columns)
    return Console(file=stream, soft_wrap=False, width=width)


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
        human(table_console(stream))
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
            "--robot",
            "robot_name",
            default=None,
            help="Built-in robot (default planar2) or erd:NAME, a fixed-base robot of "
            "example-robot-data (erd:panda); `vimcert list robots` lists them.",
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


#: A command quiet for this long logs its stages when no bar can be shown (CI logs); shorter
#: runs print nothing, so a quick command's stderr stays empty or one error line.
STAGE_LOG_AFTER_S = 2.0

#: Every stage line starts so; the contract's one error line starts ``vimcert: error:``.
STAGE_PREFIX = "vimcert: progress: "


#: How often the watcher looks at the latest stage [s].
STAGE_TICK_S = 0.25

#: A stage still running after this long is logged again, so a CI log shows the run lives.
STAGE_REPEAT_S = 30.0


class _StageLog:
    """One line per stage on ``stream``, from a watcher thread.

    The engines report a stage when it starts (``design iteration 3``), which may be long
    before the delay has passed or long before the next report; so the callback only
    records the latest stage, and a thread writes it once it is older than
    :data:`STAGE_LOG_AFTER_S` since the start: each new stage once (at most one line a
    second), the same stage again every :data:`STAGE_REPEAT_S`.
    """

    def __init__(self, stream: TextIO, tick_s: float | None = None) -> None:
        import threading
        import time

        self._clock = time.monotonic
        self._stream = stream
        self._start = self._clock()
        self._latest: tuple[str, float, float] | None = None
        self._shown: str | None = None
        self._shown_at = -1.0e9
        self._tick_s = STAGE_TICK_S if tick_s is None else tick_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._watch, name="vimcert-stages", daemon=True)

    def __call__(self, done: float, total: float, description: str) -> None:
        self._latest = (description, float(done), float(total))

    def _watch(self) -> None:
        while not self._stop.wait(self._tick_s):
            self.flush()

    def flush(self) -> None:
        """Write the latest stage if it is due (see the class docstring)."""
        latest, now = self._latest, self._clock()
        if latest is None or now - self._start < STAGE_LOG_AFTER_S:
            return
        description, done, total = latest
        if description == self._shown:
            if now - self._shown_at < STAGE_REPEAT_S:
                return
        elif now - self._shown_at < 1.0:
            return
        self._shown, self._shown_at = description, now
        share = f", {100 * done / total:.0f}%" if total else ""
        with contextlib.suppress(OSError, ValueError):
            self._stream.write(f"{STAGE_PREFIX}{description} ({now - self._start:.0f} s{share})\n")
            self._stream.flush()

    def __enter__(self) -> _StageLog:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


@contextlib.contextmanager
def progress_bar(enabled: bool) -> Iterator[ProgressFn | None]:
    """Yield a progress callback: a rich bar on a terminal, else stage lines on stderr.

    ``enabled`` is False under ``--json`` (stdout carries the document, so no bar); then,
    as without a terminal, each stage of a long run is one line on stderr
    (:class:`_StageLog`), so CI logs show progress; ``VIMCERT_PROGRESS=0`` turns the
    lines off.
    """
    stream = result_stream()
    if not enabled or not stream.isatty():
        if os.environ.get("VIMCERT_PROGRESS", "").strip() == "0":
            yield None
            return
        with _StageLog(sys.stderr) as log:
            yield log
        return
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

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
        help="Keep only these joints free (the model the command uses); the others are locked "
        "(--lock value, else 0).",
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
