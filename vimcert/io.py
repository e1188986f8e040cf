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
import tempfile
from collections.abc import Iterator, Mapping
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "atomic_write_bytes",
    "atomic_write_text",
    "dumps_json",
    "file_kind",
    "probe_writable",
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


def probe_writable(path: str | os.PathLike[str]) -> Path:
    """Check, before any work, that a later atomic write to ``path`` can succeed.

    The target is :func:`writable_target`'s; its directory must exist and take a new file
    (a temporary one is created there and removed), which refuses ``/proc/x``, a
    read-only mount and a directory without write permission alike.

    Raises
    ------
    OSError
        What :func:`writable_target` refuses, a missing directory, or one that cannot
        take a new file.

    Examples
    --------
    >>> try:
    ...     probe_writable("/proc/x.yaml")
    ... except OSError as exc:
    ...     print(exc.strerror)
    the directory /proc cannot take a new file
    """
    target = writable_target(path)
    if not target.parent.is_dir():
        raise FileNotFoundError(errno.ENOENT, "the directory does not exist", str(target.parent))
    try:
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=".vimcert-probe-")
    except OSError as exc:
        raise OSError(
            exc.errno, f"the directory {target.parent} cannot take a new file", str(path)
        ) from exc
    os.close(fd)
    os.unlink(tmp)
    return target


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
    target = writable_target(path)
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        mask = os.umask(0)
        os.umask(mask)
        mode = 0o666 & ~mask
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            os.fchmod(handle.fileno(), mode)
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return Path(path)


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
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, np.bool_ | bool):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating | float):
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
            for name in names:
                os.replace(stage / name, target / name)
        finally:
            shutil.rmtree(stage, ignore_errors=True)
