"""The child process that runs a derivation module and prints its document.

Started by :mod:`vimcert.proof.isolation` in a fresh interpreter (or forked, after the
same imports, by :mod:`vimcert.proof.forkserver`); its only job is to
import the module and write the derivation's document (:mod:`vimcert.proof.document`), or
an error record, as one JSON value to the descriptor it was handed. Whatever the module
does here (rebinding kernel functions, builtins, ``sys.exit``, finalisers, threads, hooks)
affects only this process, whose only output is data the checking process decodes.

:func:`execute` is also the in-process loader the tests use to show what a hostile module
does *without* the child (``tests/test_proof_isolation.py``).
"""

from __future__ import annotations

import contextlib
import importlib.util
import json
import os
import sys
from pathlib import Path

from vimcert.errors import DerivationError, VimcertError

__all__ = ["execute", "main"]


def execute(path: Path, label: str) -> object:
    """Run the derivation module at ``path`` in this process; its one ``Derivation``.

    Raises
    ------
    DerivationError
        For a module that cannot be read or compiled, raises anything, exits, or does not
        define exactly one Derivation with at least one step.
    """
    from vimcert.proof.declarations import Derivation

    try:
        source = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise DerivationError(label, f"cannot read: {exc}") from exc
    module_name = "_vimcert_derivation"
    spec = importlib.util.spec_from_file_location(module_name, path)
    if spec is None or spec.loader is None:
        raise DerivationError(label, "cannot be imported as a Python module")
    module = importlib.util.module_from_spec(spec)
    try:
        code = compile(source, str(path), "exec")
    except SyntaxError as exc:
        raise DerivationError(label, f"syntax error at line {exc.lineno}: {exc.msg}") from exc
    sys.modules[module_name] = module
    try:
        with contextlib.redirect_stdout(sys.stderr):
            exec(code, module.__dict__)
    except SystemExit as exc:
        raise DerivationError(
            label, f"called sys.exit({exc.code!r}) while loading; a derivation must not exit"
        ) from exc
    except NameError as exc:
        raise DerivationError(label, f"unknown symbol {getattr(exc, 'name', None) or exc}") from exc
    except DerivationError as exc:
        raise DerivationError(label, exc.reason) from exc
    except VimcertError as exc:
        raise DerivationError(label, exc.message) from exc
    except BaseException as exc:  # a user's module can raise anything; report it in one line
        raise DerivationError(label, f"error while loading: {type(exc).__name__}: {exc}") from exc
    finally:
        sys.modules.pop(module_name, None)
    found = [v for v in list(module.__dict__.values()) if type(v) is Derivation]
    if len(found) != 1:
        raise DerivationError(
            label, f"must define exactly one Derivation at module level, found {len(found)}"
        )
    return found[0]


def _write(fd: int, value: object) -> None:
    data = json.dumps(value, allow_nan=False, separators=(",", ":")).encode("utf-8")
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]
    os.close(fd)


def main(path: str, label: str) -> None:
    """Write the document of the module at ``path`` (or ``{"error": ...}``) to stdout.

    The module's own output (``print``, writes to descriptor 1) goes to stderr: descriptor
    1 is moved away before the module runs, so only this function writes the document.
    """
    out = os.dup(1)
    os.dup2(2, 1)
    try:
        from vimcert.proof.declarations import Derivation
        from vimcert.proof.document import encode_derivation
        from vimcert.proof.revalidate import revalidate

        derivation = execute(Path(path), label)
        assert type(derivation) is Derivation
        revalidate(derivation)  # only for the message: the checking process decides
        value: object = encode_derivation(derivation)
    except DerivationError as exc:
        value = {"error": exc.reason}
    except BaseException as exc:  # the child reports anything; the parent decides
        value = {"error": f"error while loading: {type(exc).__name__}: {exc}"}
    try:
        _write(out, value)
    except (TypeError, ValueError) as exc:  # a note or report entry that is not JSON
        _write(out, {"error": f"cannot serialise the derivation: {exc}"})
    with contextlib.suppress(Exception):
        sys.stdout.flush()
