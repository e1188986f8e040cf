"""The ``vimcert`` command line: the only module that knows about files, flags and exit codes.

Each command lives in its own module of this package and is registered on :data:`app`.
:func:`main` enforces the contract of ``docs/cli-contract.md``:

* exit 0 when the command's question is answered yes, 1 when a check it ran failed (what
  each means per command: :mod:`vimcert.cli.exit_codes`, printed by every ``--help``), 2 on
  bad input (and on an interrupt), 3 for a vimcert bug, 4 when the environment's stdout
  cannot be written (a full device, a closed pipe);
* every error is one line on stderr, ``vimcert: error: ...``; with ``--json`` the same error
  is also one JSON document on stdout, ``{"error": {"kind": ..., "message": ...}}``;
* what numerical libraries print while a command runs never reaches stdout: through Python
  (SCS's status line) it goes to /dev/null (:func:`~vimcert.cli._common.quiet_stdout`),
  from C the file descriptor itself points at /dev/null, and vimcert's own output goes to a
  duplicate of the real stdout.

Set ``VIMCERT_DEBUG=1`` to see tracebacks (and warnings).
"""

from __future__ import annotations

import contextlib
import errno
import functools
import importlib
import importlib.abc
import importlib.machinery
import io
import os
import re
import sys
import warnings
from collections.abc import Iterator
from typing import Any

import click

from vimcert import __version__
from vimcert.errors import SolverError, VimcertError

__all__ = ["EXIT_IO", "MAX_ERROR_CHARS", "app", "main"]

#: Exit code when stdout itself cannot be written (ENOSPC, EPIPE, EIO...): the environment's
#: fault, neither a failed check (1) nor a bug (3).
EXIT_IO = 4

#: errno values that mean "the output channel is broken", not "vimcert is broken".
_IO_ERRNOS = {errno.EPIPE, errno.ENOSPC, errno.EIO, errno.EDQUOT, errno.EFBIG}


class _Interrupted(Exception):
    """SIGINT reached a command (raised instead of click's Abort, which prints a blank line)."""


class _OutputFault(Exception):
    """Writing to stdout failed; carries the OSError."""

    def __init__(self, exc: OSError) -> None:
        super().__init__(exc.strerror or str(exc))
        self.errno = exc.errno


class _LazyGroup(click.Group):
    """A click group that imports a command's module only when that command runs."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        from vimcert.cli.commands import COMMANDS

        return list(COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        from vimcert.cli.commands import COMMANDS

        if cmd_name not in COMMANDS:
            return None
        module_name, attribute = COMMANDS[cmd_name]
        try:  # Ctrl-C while the heavy libraries import
            command: click.Command = getattr(importlib.import_module(module_name), attribute)
        except KeyboardInterrupt:
            raise _Interrupted() from None
        _quiet_callback(command)
        _exit_code_epilog(cmd_name, command)
        return command

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """The command list of ``vimcert --help``, whole summaries, no command imported."""
        from vimcert.cli.commands import COMMANDS, SUMMARIES

        rows = []
        for name in COMMANDS:
            summary = SUMMARIES.get(name)
            if summary is None:  # a command without a stored summary: its own short help
                command = self.get_command(ctx, name)
                summary = command.get_short_help_str(limit=200) if command else ""
            rows.append((name, summary))
        with formatter.section("Commands"):
            formatter.write_dl(rows)

    def invoke(self, ctx: click.Context) -> Any:
        # click turns KeyboardInterrupt into Abort after echoing a blank line, and an EPIPE
        # into a silent exit 1; both are decided here instead
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt:
            raise _Interrupted() from None
        except OSError as exc:
            if isinstance(exc, BrokenPipeError) or (exc.errno in _IO_ERRNOS and _is_stdout(exc)):
                raise _OutputFault(exc) from None
            raise


def _quiet_callback(command: click.Command) -> None:
    """Run the command's body under :func:`~vimcert.cli._common.quiet_stdout` (once)."""
    body = command.callback
    if body is None or getattr(body, "_vimcert_quiet", False):
        return
    from vimcert.cli._common import quiet_stdout

    @functools.wraps(body)
    def quiet(*args: Any, **kwargs: Any) -> Any:
        with quiet_stdout():
            return body(*args, **kwargs)

    quiet._vimcert_quiet = True  # type: ignore[attr-defined]
    command.callback = quiet


def _exit_code_epilog(name: str, command: click.Command) -> None:
    """End ``vimcert NAME --help`` with the command's exit codes (:mod:`.exit_codes`)."""
    from vimcert.cli.exit_codes import EXIT_CODES, epilog

    if name in EXIT_CODES and not (command.epilog or "").startswith("\b\nExit codes:"):
        command.epilog = epilog(name)


def _is_stdout(exc: OSError) -> bool:
    """Whether an OSError came from writing stdout (no file name), not from a named file."""
    return exc.filename is None


@click.group(cls=_LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="vimcert")
def app() -> None:
    """Certify the stability of variable impedance controllers.

    Exit codes: 0 when the command's question is answered yes, 1 when a check it ran
    failed, 2 on bad input or an interrupt, 3 for a vimcert bug, 4 when stdout cannot be
    written; what 0 and 1 mean for each command ends its --help. `vimcert list` shows every
    robot, scenario, derivation and condition name.
    """


def _kind(exc: BaseException) -> str:
    """A stable snake_case name for an error class: ``GainsError`` -> ``gains``."""
    name = type(exc).__name__.removesuffix("Error")
    return re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", name).lower() or "error"


@contextlib.contextmanager
def _native_stdout_silenced() -> Iterator[None]:
    """Point fd 1 at /dev/null and give ``sys.stdout`` a duplicate of the real stdout.

    Only when ``sys.stdout`` is the process's fd 1 (not under a test's captured streams).
    """
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        fd = -1
    if fd != 1:
        yield
        return
    original = sys.stdout
    original.flush()
    _flush_c_stdio()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.close(devnull)
    sys.stdout = io.TextIOWrapper(
        io.FileIO(saved, "w", closefd=False),
        encoding=original.encoding,
        errors=original.errors,
        write_through=True,
    )
    try:
        yield
    finally:
        with contextlib.suppress(OSError, ValueError):
            sys.stdout.flush()
        _flush_c_stdio()  # C's buffered printf output goes to /dev/null, not out at exit
        sys.stdout = original
        os.dup2(saved, 1)
        os.close(saved)


def _flush_c_stdio() -> None:
    """``fflush(NULL)``: write out every C stdio buffer now, wherever fd 1 points."""
    with contextlib.suppress(OSError, AttributeError):
        import ctypes

        ctypes.CDLL(None).fflush(None)


def _interruptible_scs() -> None:
    """Make an SCS solve stopped by SIGINT raise KeyboardInterrupt.

    SCS installs its own SIGINT handler while it solves and reports the interrupt only as a
    status (-5), which cvxpy turns into a generic solver failure; the user pressed Ctrl-C,
    so vimcert should say "interrupted", not blame the solvers.
    """
    scs = sys.modules.get("scs")
    solver = getattr(scs, "SCS", None)
    if solver is None or getattr(solver.solve, "_vimcert_interruptible", False):
        return
    solve = solver.solve

    def interruptible(self: Any, *args: Any, **kwargs: Any) -> Any:
        result = solve(self, *args, **kwargs)
        info = result.get("info", {}) if isinstance(result, dict) else {}
        if info.get("status_val") == -5:
            raise KeyboardInterrupt
        return result

    interruptible._vimcert_interruptible = True  # type: ignore[attr-defined]
    solver.solve = interruptible


class _ScsWatcher(importlib.abc.MetaPathFinder):
    """Applies :func:`_interruptible_scs` right after ``scs`` is imported (by cvxpy, lazily)."""

    def find_spec(self, name: str, path: Any, target: Any = None) -> Any:
        if name != "scs":
            return None
        spec = importlib.machinery.PathFinder.find_spec(name, path)
        loader = getattr(spec, "loader", None)
        if spec is None or loader is None or not hasattr(loader, "exec_module"):
            return None
        exec_module = loader.exec_module

        def exec_then_wrap(module: Any) -> None:
            exec_module(module)
            _interruptible_scs()

        loader.exec_module = exec_then_wrap
        return spec


#: Longest error line: a message quoting a hostile value (a 500 kB robot name from a
#: gains file) is cut here, after the part that names what is wrong.
MAX_ERROR_CHARS = 2000


def _say(message: str, code: int, kind: str, as_json: bool) -> int:
    """Print the one stderr line (and the JSON error document); return the exit code."""
    line = " ".join(message.split())
    if len(line) > MAX_ERROR_CHARS:
        line = line[: MAX_ERROR_CHARS - 30] + f" ... ({len(line)} characters)"
    if as_json and code != EXIT_IO:
        from vimcert.io import dumps_json

        with contextlib.suppress(OSError, ValueError):
            click.echo(dumps_json({"error": {"kind": kind, "message": line}}))
    with contextlib.suppress(OSError, ValueError):
        click.echo(f"vimcert: error: {line}", err=True)
    return code


def _silence_broken_stdout() -> None:
    """After EPIPE, point stdout at /dev/null so the interpreter's final flush is quiet."""
    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
        os.close(devnull)
    sys.stdout = open(os.devnull, "w")  # noqa: SIM115  (lives until the process exits)


def _run(args: list[str], as_json: bool, debug: bool) -> int:
    try:
        try:
            app.main(args=args, prog_name="vimcert", standalone_mode=False)
        finally:
            sys.stdout.flush()  # surface a write error here, not at interpreter exit
    except SystemExit as stop:
        code = stop.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    except (_Interrupted, click.exceptions.Abort, KeyboardInterrupt):
        return _say("interrupted", 2, "interrupted", as_json)
    except click.exceptions.Exit as stop:
        return stop.exit_code
    except click.ClickException as exc:
        if type(exc).__name__ == "NoArgsIsHelpError":  # bare `vimcert`: the help, as --help
            click.echo(exc.format_message())
            return 0
        return _say(exc.format_message(), 2, "usage", as_json)
    except (_OutputFault, BrokenPipeError) as exc:
        _silence_broken_stdout()
        return _say(
            f"cannot write to stdout: {exc} (an I/O error of the environment)",
            EXIT_IO,
            "io",
            as_json,
        )
    except VimcertError as exc:
        if debug:
            raise
        if isinstance(exc, SolverError) and "interrupt" in exc.message.lower():
            return _say("interrupted", 2, "interrupted", as_json)
        return _say(exc.message, exc.exit_code, _kind(exc), as_json)
    except OSError as exc:
        if debug:
            raise
        if exc.errno in _IO_ERRNOS and _is_stdout(exc):
            _silence_broken_stdout()
            return _say(
                f"cannot write to stdout: {exc.strerror or exc} (an I/O error of the environment)",
                EXIT_IO,
                "io",
                as_json,
            )
        return _bug(exc, as_json)
    except Exception as exc:  # an internal bug: say so in one line, distinct exit code
        if debug:
            raise
        return _bug(exc, as_json)
    except BaseException as exc:  # e.g. a bare BaseException from a derivation module
        if debug or isinstance(exc, GeneratorExit):
            raise
        return _bug(exc, as_json)
    return 0


def _bug(exc: BaseException, as_json: bool) -> int:
    return _say(
        f"internal error (a vimcert bug; rerun with VIMCERT_DEBUG=1): {type(exc).__name__}: {exc}",
        3,
        "internal",
        as_json,
    )


def main(argv: list[str] | None = None) -> None:
    """Run the CLI and exit with the contract's code; never a traceback for a user's mistake.

    Examples
    --------
    >>> try:
    ...     main(["verify", "--tol", "nan", "missing.yaml", "--json"])
    ... except SystemExit as stop:
    ...     print("exit", stop.code)
    {
      "error": {
        "kind": "usage",
        "message": "Invalid value for '--tol': 'nan' is not finite"
      }
    }
    exit 2
    """
    args = list(sys.argv[1:] if argv is None else argv)
    options = args[: args.index("--")] if "--" in args else args
    as_json = "--json" in options
    debug = bool(os.environ.get("VIMCERT_DEBUG"))
    bad = next((i for i, arg in enumerate(args) if "\x00" in arg), None)
    if bad is not None:  # no path or number holds one; os calls raise ValueError on it
        sys.exit(_say(f"argument {bad + 1} contains a NUL byte", 2, "usage", as_json))
    watcher = _ScsWatcher()
    sys.meta_path.insert(0, watcher)
    _interruptible_scs()
    try:
        with _native_stdout_silenced(), warnings.catch_warnings():
            if not debug:
                # numpy's overflow/invalid-value warnings would add lines to the one-line
                # error contract; the values that cause them are refused as input
                warnings.simplefilter("ignore", RuntimeWarning)
                # Dask's dashboard moving off a taken port is no news for the user
                warnings.filterwarnings("ignore", message=r"Port \d+ is already in use")
            code = _run(args, as_json, debug)
    finally:
        with contextlib.suppress(ValueError):
            sys.meta_path.remove(watcher)
    if as_json:
        _stdout_closed_after_document()
    sys.exit(code)


def _stdout_closed_after_document() -> None:
    """Send whatever is printed after the one JSON document to stderr.

    Code that runs after the command (an ``atexit`` handler or a thread a derivation
    started, a library's exit hook) printed to stdout after the document, so stdout was
    no longer one JSON document. Only when ``sys.stdout`` is the process's fd 1 (not under
    a test's captured streams).
    """
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        return
    if fd != 1:
        return
    with contextlib.suppress(OSError, ValueError):
        sys.stdout.flush()
        _flush_c_stdio()
        os.dup2(2, 1)
    sys.stdout = sys.stderr
