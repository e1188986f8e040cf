"""Atomic file output and JSON-safe conversion, shared by every stage that writes files.

Single files are written with :func:`atomic_write_bytes`; a set of files that belong together
goes through :func:`staged_directory`, so a failure part-way leaves no partial set behind.
"""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import json
import math
import os
import shutil
import stat
import sys
import tempfile
from collections.abc import Iterator, Mapping
from fractions import Fraction
from pathlib import Path
from typing import Any

from vimcert.errors import InputError

__all__ = [
    "atomic_write_bytes",
    "atomic_write_files",
    "atomic_write_text",
    "check_writable_dir",
    "check_writable_target",
    "dumps_json",
    "file_kind",
    "removed_on_failure",
    "staged_directory",
    "to_jsonable",
    "writable_target",
]


def file_kind(mode: int) -> str | None:
    """What a non-regular file is (``"a directory"``, ``"a FIFO (named pipe)"``, ``"a
    device"``, ``"a socket"``), from its ``st_mode``; None for a regular file.

    Examples
    --------
    >>> import os
    >>> file_kind(os.stat("/dev/null").st_mode), file_kind(os.stat(__file__).st_mode)
    ('a device', None)
    """
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def writable_target(path: str | os.PathLike[str]) -> Path:
    """The file a write to ``path`` replaces: symlinks followed, special files refused.

    ``os.replace`` renames over whatever is there, so writing a result "to" ``/dev/null``
    or a FIFO would replace the device node or pipe with a regular file (as root, even
    ``/dev/full``). A symlink is followed, so the link stays and its target is replaced.

    Raises
    ------
    OSError
        ``path`` exists and is a directory, FIFO, socket or device; or the path is empty.

    Examples
    --------
    >>> try:
    ...     writable_target("/dev/null")
    ... except OSError as exc:
    ...     print(exc.strerror)
    is a device, not a regular file; refusing to replace it
    """
    if not str(path):
        raise FileNotFoundError(errno.ENOENT, "an empty path", str(path))
    target = Path(os.path.realpath(path))
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        return target
    kind = file_kind(mode)
    if kind is not None:
        raise OSError(
            errno.EISDIR if kind == "a directory" else errno.EINVAL,
            f"is {kind}, not a regular file; refusing to replace it",
            str(path),
        )
    return target


def _new_file_mode() -> int:
    """The mode a new file gets from the umask (``open``'s default, not ``mkstemp``'s 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write_files(files: Mapping[str | os.PathLike[str], bytes]) -> list[Path]:
    """Write a set of files so that either every one is replaced or none is.

    Each file's bytes go to a temporary file beside the file the write replaces (a symlink
    is followed: the link stays and its target gets the new contents); only when every
    temporary file is written are they renamed over their targets. A replaced file keeps
    its mode, a new file gets the umask's default.

    Parameters
    ----------
    files
        Destination -> contents. Each destination's directory must exist; none is a
        directory, FIFO, socket or device (:func:`writable_target`).

    Returns
    -------
    list[Path]
        The destinations, as given.

    Raises
    ------
    OSError
        When a file cannot be written; nothing was replaced.

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> _ = atomic_write_files({os.path.join(d, "a.txt"): b"A", os.path.join(d, "b.txt"): b"B"})
    >>> sorted(os.listdir(d)), open(os.path.join(d, "b.txt")).read()
    (['a.txt', 'b.txt'], 'B')
    """
    targets = [(Path(path), writable_target(path), data) for path, data in files.items()]
    staged: list[tuple[str, Path]] = []
    try:
        for _, target, data in targets:
            try:
                mode = stat.S_IMODE(os.stat(target).st_mode)
            except FileNotFoundError:
                mode = _new_file_mode()
            fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
            staged.append((tmp, target))
            with os.fdopen(fd, "wb") as handle:
                handle.write(data)
                os.fchmod(handle.fileno(), mode)
        for tmp, target in staged:
            os.replace(tmp, target)
    finally:
        for tmp, _ in staged:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return [path for path, _, _ in targets]


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` so that readers see either the old file or the new one.

    The bytes go to a temporary file in the same directory, which is then renamed over
    the target; a failure leaves no partial file behind. The file gets the mode of the
    file it replaces, or the umask's default for a new file (not ``mkstemp``'s 0600).

    Parameters
    ----------
    path
        Destination file. Its directory must exist; it is not a directory, FIFO, socket
        or device (:func:`writable_target`); a symlink is followed.
    data
        The file's contents.

    Returns
    -------
    Path
        The destination path.
    """
    atomic_write_files({path: data})
    return Path(path)


def _probe(directory: Path, option: str, path: object) -> None:
    """Create and remove a file in ``directory``: the only test of writability that holds
    for read-only mounts, ``/proc`` and ACLs alike."""
    try:
        fd, probe = tempfile.mkstemp(dir=directory, prefix=".vimcert-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(
            f"{option} {path}: cannot write in {directory} ({exc.strerror or exc})"
        ) from exc


def check_writable_target(path: str | os.PathLike[str], option: str) -> Path:
    """Refuse, before any work, a file path that a result cannot be written to.

    Checked: the path is not empty, is not a directory, FIFO, socket or device (a symlink
    is followed), its directory exists and a file can be created there. Nothing is left
    behind.

    Parameters
    ----------
    path
        Where the command will write its file.
    option
        The option's name, for the message (``--output``).

    Returns
    -------
    Path
        The file the write will replace (symlinks resolved).

    Raises
    ------
    InputError
        One line naming the option, the path and what is wrong (exit 2).

    Examples
    --------
    >>> try:
    ...     check_writable_target("", "--output")
    ... except InputError as exc:
    ...     print(exc.message)
    --output: empty path
    >>> try:
    ...     check_writable_target("/proc/x.yaml", "--output")
    ... except InputError as exc:
    ...     print(exc.message.split(" (")[0])
    --output /proc/x.yaml: cannot write in /proc
    """
    if not str(path).strip():
        raise InputError(f"{option}: empty path")
    try:
        target = writable_target(path)
    except OSError as exc:
        raise InputError(f"{option} {path}: {exc.strerror or exc}") from exc
    if not target.parent.is_dir():
        raise InputError(f"{option} {path}: the directory {target.parent} does not exist")
    _probe(target.parent, option, path)
    return target


def check_writable_dir(path: str | os.PathLike[str], option: str) -> Path:
    """Refuse, before any work, an output directory that files cannot be written into.

    The directory need not exist (the command creates it); its nearest existing ancestor
    must be a directory a file can be created in. Nothing is created.

    Raises
    ------
    InputError
        One line naming the option, the path and what is wrong (exit 2).

    Examples
    --------
    >>> try:
    ...     check_writable_dir("  ", "--out")
    ... except InputError as exc:
    ...     print(exc.message)
    --out: empty path
    """
    if not str(path).strip():
        raise InputError(f"{option}: empty path")
    target = Path(os.path.realpath(path))
    existing = next(p for p in [target, *target.parents] if p.exists())
    kind = file_kind(os.stat(existing).st_mode)
    if kind != "a directory":
        what = "" if existing == target else f"{existing} "
        raise InputError(f"{option} {path}: {what}is {kind or 'a file'}, not a directory")
    _probe(existing, option, path)
    return target


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write UTF-8 ``text`` atomically; see :func:`atomic_write_bytes`."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def to_jsonable(value: Any) -> Any:
    """Convert dataclasses, numpy arrays and scalars, fractions and paths to JSON types.

    Non-finite floats become the strings ``"inf"``, ``"-inf"`` and ``"nan"`` so the
    output stays strict JSON.
    """
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        if hasattr(value, "to_dict"):
            return to_jsonable(value.to_dict())
        return {f.name: to_jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_jsonable(v) for v in value]
    # numpy only when loaded: a value cannot be a numpy object before (and ``--help`` need
    # not import it)
    np = sys.modules.get("numpy")
    if np is not None and isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, bool) or (np is not None and isinstance(value, np.bool_)):
        return bool(value)
    if np is not None and isinstance(value, np.integer):
        return int(value)
    if isinstance(value, float) or (np is not None and isinstance(value, np.floating)):
        f = float(value)
        if math.isfinite(f):
            return f
        return "nan" if math.isnan(f) else ("inf" if f > 0 else "-inf")
    if isinstance(value, Fraction):
        return str(value)
    if isinstance(value, Path):
        return str(value)
    return value


def dumps_json(value: Any, *, indent: int | None = 2) -> str:
    """Serialise ``value`` (after :func:`to_jsonable`) as strict JSON text."""
    return json.dumps(to_jsonable(value), indent=indent, allow_nan=False, sort_keys=False)


@contextlib.contextmanager
def removed_on_failure(directory: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield ``directory``; if the block fails, remove the directories it had to create.

    Only directories that did not exist before and are empty afterwards are removed, so a
    failed command leaves the file system as it found it.
    """
    target = Path(directory).absolute()
    missing = [p for p in [target, *target.parents] if not p.exists()]
    try:
        yield target
    except BaseException:
        for path in missing:  # deepest first
            with contextlib.suppress(OSError):
                path.rmdir()
        raise


@contextlib.contextmanager
def staged_directory(directory: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a hidden staging directory; move its files into ``directory`` only on success.

    Every output is written into the stage first. When the block succeeds and no target is
    in the way (a directory where a file goes), the files are renamed into place; otherwise
    nothing is moved, and directories created for the purpose are removed again.
    """
    with removed_on_failure(directory) as target:
        target.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(dir=target, prefix=".staging-"))
        try:
            yield stage
            names = sorted(p.name for p in stage.iterdir())
            for name in names:
                if (target / name).is_dir() and not (target / name).is_symlink():
                    raise IsADirectoryError(
                        errno.EISDIR, "a directory is in the way", str(target / name)
                    )
                if (target / name).exists() and not (target / name).is_symlink():
                    writable_target(target / name)  # not over a FIFO or a device
            # through atomic_write_files: a symlink in the way is followed (its target gets
            # the file) and a replaced file keeps its mode
            atomic_write_files({target / name: (stage / name).read_bytes() for name in names})
        finally:
            shutil.rmtree(stage, ignore_errors=True)
