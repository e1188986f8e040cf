"""Reading a user's input file: regular files only, bounded size, strict UTF-8.

A FIFO or a character device would block or never end, a directory is not a document, and
an oversized file is refused from its size before any byte is read into memory.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from vimcert.errors import InputError
from vimcert.inputs.limits import MAX_INPUT_BYTES
from vimcert.io import file_kind

__all__ = ["decode_utf8", "read_input_bytes", "read_input_text"]


def read_input_bytes(
    path: str | os.PathLike[str],
    what: str,
    *,
    max_bytes: int = MAX_INPUT_BYTES,
    error: type[InputError] = InputError,
) -> bytes:
    """The bytes of a regular file no larger than ``max_bytes``.

    Parameters
    ----------
    path
        The file.
    what
        What the file is, for the message (``"gains file"``).
    max_bytes
        The size limit.
    error
        The :class:`~vimcert.errors.InputError` subclass to raise.

    Raises
    ------
    InputError
        Missing, unreadable, not a regular file, or too large (one line).

    Examples
    --------
    >>> read_input_bytes("/dev/null", "gains file")
    Traceback (most recent call last):
    ...
    vimcert.errors.InputError: gains file /dev/null: is a device, not a regular file
    """
    p = Path(path)
    try:
        info = os.stat(p)
    except OSError as exc:
        raise error(f"{what} {p}: {exc.strerror or exc}") from exc
    if not stat.S_ISREG(info.st_mode):
        raise error(f"{what} {p}: is {file_kind(info.st_mode)}, not a regular file")
    if info.st_size > max_bytes:
        raise error(f"{what} {p}: {info.st_size} bytes is over the limit of {max_bytes} bytes")
    try:
        # O_NONBLOCK: if the path was swapped for a FIFO after the stat, open does not hang
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as handle:
            if not stat.S_ISREG(os.fstat(handle.fileno()).st_mode):
                raise error(f"{what} {p}: is not a regular file")
            data = handle.read(max_bytes + 1)
    except OSError as exc:
        raise error(f"{what} {p}: {exc.strerror or exc}") from exc
    if len(data) > max_bytes:
        raise error(f"{what} {p}: over the limit of {max_bytes} bytes")
    return data


def decode_utf8(data: bytes, where: str, *, error: type[InputError] = InputError) -> str:
    """Decode UTF-8 strictly (a leading BOM is dropped), naming the first bad byte.

    Examples
    --------
    >>> decode_utf8(b"K0: 1", "f")
    'K0: 1'
    >>> decode_utf8(b"# caf\\xe9", "f")
    Traceback (most recent call last):
    ...
    vimcert.errors.InputError: f: not UTF-8 text (byte 0xe9 at offset 5); save the file as UTF-8
    """
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        bad = data[exc.start]
        raise error(
            f"{where}: not UTF-8 text (byte 0x{bad:02x} at offset {exc.start}); "
            "save the file as UTF-8"
        ) from exc
    if "\x00" in text:
        raise error(f"{where}: contains a NUL byte (offset {text.index(chr(0))}); not a text file")
    return text.removeprefix("\ufeff")


def read_input_text(
    path: str | os.PathLike[str],
    what: str,
    *,
    max_bytes: int = MAX_INPUT_BYTES,
    error: type[InputError] = InputError,
) -> str:
    """:func:`read_input_bytes` then :func:`decode_utf8`."""
    data = read_input_bytes(path, what, max_bytes=max_bytes, error=error)
    return decode_utf8(data, f"{what} {Path(path)}", error=error)
