"""Compile C sources into a shared library with gcc, cached on disk, and load it with ctypes.

Used by the compiled closed loop (:mod:`vimcert.simulate.native`) and the compiled interval
kernel (:mod:`vimcert.bounds.trig.kernel`). A library is named by the SHA-256 of its
sources, the compiler flags and the CPU identity (``-march=native`` code is only valid on
that CPU), so a stale entry can never be loaded for other sources; it is loaded only when
its bytes match the digest stored beside it (:func:`load_verified`).

Examples
--------
>>> lib = build_library({"one.c": "int vimcert_one(void) { return 1; }"}, area="doctest",
...                     prefix="one", context="a doctest")
>>> lib.vimcert_one()
1
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
from collections.abc import Mapping
from pathlib import Path

from vimcert.errors import SolverError
from vimcert.io import atomic_write_bytes, atomic_write_text

__all__ = ["build_library", "cache_dir", "cpu_identity", "find_compiler", "load_verified"]


def find_compiler() -> str | None:
    """The C compiler on ``PATH`` (``gcc``, else ``cc``), or None."""
    return shutil.which("gcc") or shutil.which("cc")


def cache_dir(area: str) -> Path | None:
    """``$VIMCERT_CACHE_DIR/<area>`` (default ``~/.cache/vimcert/<area>``), created.

    None when no writable directory can be had (libraries are then compiled per process).
    """
    root = os.environ.get("VIMCERT_CACHE_DIR") or str(Path.home() / ".cache" / "vimcert")
    path = Path(root) / area
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return path if os.access(path, os.W_OK) else None


def cpu_identity() -> str:
    """The CPU model and feature flags (``-march=native`` code is only valid on them)."""
    text = ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith(("model name", "flags", "Features")):
                    text += line
                if line.strip() == "":
                    break  # the first processor describes them all
    except OSError:
        pass
    return text + platform.machine() + platform.processor()


def _digest_path(library: Path) -> Path:
    """The file beside a cached library that holds the SHA-256 of its bytes."""
    return library.with_name(library.name + ".sha256")


def load_verified(library: Path) -> ctypes.CDLL | None:
    """Load a cached library only if its bytes hash to the digest stored beside it.

    A truncated or altered ``.so`` would be mapped by the dynamic loader and crash the
    process with SIGBUS on first use; checked here, it is simply rebuilt. None when the
    library is missing, has no digest, does not match, or cannot be loaded.
    """
    try:
        expected = _digest_path(library).read_text(encoding="ascii").strip()
        data = library.read_bytes()
    except (OSError, UnicodeDecodeError):
        return None
    if hashlib.sha256(data).hexdigest() != expected:
        return None
    try:
        return ctypes.CDLL(str(library))
    except OSError:
        return None


def build_library(
    sources: Mapping[str, str | bytes],
    *,
    area: str,
    prefix: str,
    context: str,
    flags: tuple[str, ...] = ("-O2",),
) -> ctypes.CDLL:
    """Compile ``sources`` (file name -> text; ``.c`` files are compiled, others included).

    Parameters
    ----------
    sources
        The files of the library, written to a temporary directory.
    area
        Cache subdirectory (:func:`cache_dir`).
    prefix
        Start of the cached file's name.
    context
        What is being compiled, for error messages.
    flags
        Compiler flags (part of the cache key).

    Raises
    ------
    SolverError
        No C compiler, or compilation failed.
    """
    cc = find_compiler()
    if cc is None:
        raise SolverError("gcc", "no C compiler on PATH", context)
    material = hashlib.sha256()
    for name in sorted(sources):
        text = sources[name]
        material.update(name.encode() + b"\0")
        material.update(text.encode() if isinstance(text, str) else text)
    material.update(" ".join(flags).encode() + cpu_identity().encode())
    digest = material.hexdigest()[:24]
    where = cache_dir(area)
    cached = where / f"{prefix}-{digest}.so" if where is not None else None
    lib = load_verified(cached) if cached is not None else None
    if lib is not None:
        return lib
    with tempfile.TemporaryDirectory(prefix=f"vimcert-{prefix}-") as tmp:
        for name, text in sources.items():
            data = text.encode() if isinstance(text, str) else text
            Path(tmp, name).write_bytes(data)
        lib_path = Path(tmp, f"lib{prefix}.so")
        c_files = sorted(name for name in sources if name.endswith(".c"))
        cmd = [cc, *flags, "-shared", "-fPIC", "-o", str(lib_path), *c_files, "-lm"]
        proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            first = (proc.stderr.strip().splitlines() or ["unknown error"])[0]
            raise SolverError("gcc", first, context)
        if cached is not None:
            try:
                data = lib_path.read_bytes()
                atomic_write_bytes(cached, data)
                atomic_write_text(_digest_path(cached), hashlib.sha256(data).hexdigest())
            except OSError:
                cached = None
        # Loaded before the directory goes: a mapped library survives its file's removal.
        return ctypes.CDLL(str(cached if cached is not None else lib_path))
