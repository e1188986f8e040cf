"""Loading derivation modules: shipped names (``park-choi-2020``) or a user's ``.py`` file.

A derivation module is ordinary Python that builds exactly one
:class:`~vimcert.proof.declarations.Derivation` at module level. Loading errors (syntax errors,
unknown names, ill-formed steps, contradictory assumptions, a module that calls
``sys.exit``, one that leaves a thread, a signal handler or a trace hook behind) become a
one-line :class:`~vimcert.errors.DerivationError`; whatever the
module prints while loading goes to stderr, so ``--json`` output stays one document.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import sys
from pathlib import Path

from vimcert.errors import DerivationError, VimcertError
from vimcert.proof.background import hooks, started
from vimcert.proof.declarations import Derivation

__all__ = ["derivation_dirs", "load_derivation", "resolve", "shipped_names"]


def derivation_dirs() -> list[Path]:
    """Folders searched for shipped derivations, in order.

    ``$VIMCERT_DERIVATIONS``, then the repository's ``derivations/`` next to the package
    (an editable or source install), then ``vimcert/data/derivations`` (package data), then
    ``<sys.prefix>/share/vimcert/derivations`` (where a wheel installs them), then
    ``./derivations``.
    """
    here = Path(__file__).resolve().parent.parent
    dirs = []
    if os.environ.get("VIMCERT_DERIVATIONS"):
        dirs.append(Path(os.environ["VIMCERT_DERIVATIONS"]))
    dirs += [
        here.parent / "derivations",
        here / "data" / "derivations",
        Path(sys.prefix) / "share" / "vimcert" / "derivations",  # a wheel install's data-files
        Path.cwd() / "derivations",
    ]
    return [d for d in dirs if d.is_dir()]


def shipped_names() -> list[str]:
    """Names of the shipped derivations (file ``park_choi_2020.py`` -> ``park-choi-2020``)."""
    names: set[str] = set()
    for d in derivation_dirs():
        names |= {p.stem.replace("_", "-") for p in d.glob("*.py") if not p.name.startswith("_")}
    return sorted(names)


def resolve(name_or_path: str) -> Path:
    """The file of a shipped name or a path; :class:`DerivationError` when there is none."""
    p = Path(name_or_path)
    if p.suffix == ".py" or os.sep in name_or_path:
        if not p.is_file():
            raise DerivationError(name_or_path, "no such file")
        return p
    stem = name_or_path.replace("-", "_")
    for d in derivation_dirs():
        if (d / f"{stem}.py").is_file():
            return d / f"{stem}.py"
    raise DerivationError(
        name_or_path,
        f"unknown derivation; shipped: {', '.join(shipped_names()) or 'none'} (or pass PATH.py)",
    )


def load_derivation(name_or_path: str) -> tuple[Derivation, Path]:
    """Execute a derivation module and return its :class:`Derivation` and file.

    Examples
    --------
    >>> d, path = load_derivation("corrected-iss")
    >>> d.name
    'corrected-iss'
    """
    path = resolve(name_or_path)
    label = str(name_or_path)
    try:
        source = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise DerivationError(label, f"cannot read: {exc}") from exc
    module_name = f"_vimcert_derivation_{abs(hash(str(path.resolve())))}"
    spec = importlib.util.spec_from_file_location(module_name, path)
    if spec is None or spec.loader is None:
        raise DerivationError(label, "cannot be imported as a Python module")
    module = importlib.util.module_from_spec(spec)
    try:
        code = compile(source, str(path), "exec")
    except SyntaxError as exc:
        raise DerivationError(label, f"syntax error at line {exc.lineno}: {exc.msg}") from exc
    sys.modules[module_name] = module
    running = hooks()
    try:
        # a module that prints must not corrupt `derive --json`: its output goes to stderr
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
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # a user's module can raise anything; report it in one line
        # not only Exception: a module raising GeneratorExit escaped every handler (a
        # traceback and a non-JSON stdout under --json), a bare BaseException was exit 3
        raise DerivationError(label, f"error while loading: {type(exc).__name__}: {exc}") from exc
    finally:
        sys.modules.pop(module_name, None)
    left = started(running)
    if left is not None:  # it could act between the integrity checks (vimcert.proof.background)
        raise DerivationError(label, f"left {left} behind; a derivation may only declare")
    found = [v for v in module.__dict__.values() if isinstance(v, Derivation)]
    if len(found) != 1:
        raise DerivationError(
            label, f"must define exactly one Derivation at module level, found {len(found)}"
        )
    derivation = found[0]
    if not any(s.relation for t in derivation.theorems for s in t.steps):
        raise DerivationError(label, "declares no steps")
    return derivation, path
