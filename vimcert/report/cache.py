"""A result cache for the report's expensive sections, that is never stale.

An entry's key is a SHA-256 over: the section's own inputs (options, derivation,
profile), the vimcert version, the versions of the numerical libraries, and the content
of every source file of the stages the section depends on (and of this report package).
Change any of them and the key changes, so an old entry is simply never looked up.
Entries are pickles written atomically. Each entry stores its full key beside the value and
is used only when that key matches the one looked up, so an entry copied or renamed under
another key is a miss; an unreadable or foreign entry is a miss too, never fatal.

The cache lives in ``$VIMCERT_CACHE_DIR`` when set, else ``$XDG_CACHE_HOME/vimcert/report``
(default ``~/.cache/vimcert/report``), never next to the report, so an unwritable output
directory cannot leave anything behind.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import json
import os
import pickle
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar, cast

import vimcert
from vimcert.bounds.trig.kernel import kernel_name
from vimcert.io import atomic_write_bytes

__all__ = ["ReportCache", "default_cache_dir", "source_digest"]

T = TypeVar("T")

_PACKAGE_ROOT = Path(vimcert.__file__).resolve().parent
_LIBRARIES = ("numpy", "scipy", "sympy", "casadi", "cvxpy", "clarabel", "pin", "matplotlib")


def default_cache_dir() -> Path:
    """``$VIMCERT_CACHE_DIR``, else ``$XDG_CACHE_HOME/vimcert/report``."""
    explicit = os.environ.get("VIMCERT_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "vimcert" / "report"


def source_digest(paths: Iterable[str | Path]) -> str:
    """SHA-256 over the contents of files and of every ``.py``/data file under directories.

    Parameters
    ----------
    paths
        Files or directories, absolute or relative to the vimcert package
        (``"simulate"`` means ``vimcert/simulate/``). Missing ones contribute their name,
        so a stage appearing later changes the digest.
    """
    digest = hashlib.sha256()
    for raw in sorted(str(p) for p in paths):
        path = Path(raw)
        if not path.is_absolute():
            path = _PACKAGE_ROOT / path
        files = (
            sorted(p for p in path.rglob("*") if p.is_file() and p.suffix != ".pyc")
            if path.is_dir()
            else [path]
        )
        digest.update(raw.encode())
        for file in files:
            if "__pycache__" in file.parts:
                continue
            digest.update(str(file.relative_to(path.parent)).encode())
            digest.update(file.read_bytes() if file.exists() else b"<missing>")
    return digest.hexdigest()


@functools.lru_cache(maxsize=1)
def _library_versions() -> dict[str, str]:
    out = {}
    for name in _LIBRARIES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "absent"
    return out


@dataclass
class ReportCache:
    """Pickled section results keyed by their inputs; disabled when ``directory`` is None.

    Attributes
    ----------
    directory
        Where entries live, or None for no caching (``--no-cache``).
    hits, misses
        Counters, for the ``--json`` timings.

    Examples
    --------
    >>> import tempfile
    >>> cache = ReportCache(Path(tempfile.mkdtemp()))
    >>> cache.get_or_compute("demo", {"x": 1}, [], lambda: 41 + 1)
    42
    >>> cache.get_or_compute("demo", {"x": 1}, [], lambda: 0), cache.hits
    (42, 1)
    >>> entry = next(cache.directory.glob("demo-*.pickle"))
    >>> _ = entry.rename(entry.with_name("demo-" + "0" * 32 + ".pickle"))  # under another key
    >>> cache.get_or_compute("demo", {"x": 1}, [], lambda: 7), cache.misses
    (7, 2)
    """

    directory: Path | None
    hits: int = 0
    misses: int = 0
    #: Values computed by this build's worker processes, by full key (see :mod:`.jobs`).
    memory: dict[str, Any] = field(default_factory=dict)
    #: Source digests as first computed by this cache: one build keys every entry by the
    #: sources as they were when it started (the code it runs), even if a file changes.
    digests: dict[tuple[str, ...], str] = field(default_factory=dict)

    def key(self, name: str, inputs: dict[str, Any], depends_on: Iterable[str | Path]) -> str:
        """The entry key of ``name`` for these inputs and dependency sources."""
        material = {
            "name": name,
            "inputs": inputs,
            "vimcert": vimcert.__version__,
            "libraries": _library_versions(),
            # the bounds' kernel (compiled or NumPy) may move enclosures by a few ulps
            "bounds_kernel": kernel_name(),
            "sources": self._sources([*depends_on, "report"]),
        }
        return hashlib.sha256(
            json.dumps(material, sort_keys=True, default=str).encode()
        ).hexdigest()

    def _sources(self, paths: list[str | Path]) -> str:
        names = tuple(sorted(str(p) for p in paths))
        if names not in self.digests:  # once per build: hashing the sources is not free
            self.digests[names] = source_digest(names)
        return self.digests[names]

    @staticmethod
    def _read(path: Path, key: str) -> tuple[bool, Any]:
        """``(True, value)`` when ``path`` holds an entry stored under exactly ``key``."""
        if not path.is_file():
            return False, None
        try:
            with path.open("rb") as handle:
                entry = pickle.load(handle)
        except Exception:  # a truncated or foreign entry is just a miss
            return False, None
        if not isinstance(entry, dict) or entry.get("key") != key or "value" not in entry:
            return False, None  # stored under another key (copied, renamed) or an old format
        return True, entry["value"]

    def get_or_compute(
        self,
        name: str,
        inputs: dict[str, Any],
        depends_on: Iterable[str | Path],
        compute: Callable[[], T],
    ) -> T:
        """The cached value for this key, or ``compute()`` (then stored).

        Parameters
        ----------
        name
            What is cached (a section id); part of the key and the file name.
        inputs
            JSON-serialisable inputs of the computation.
        depends_on
            Source paths whose content the result depends on (see :func:`source_digest`).
        compute
            Produces the value on a miss; it must be picklable.
        """
        if self.memory:
            key = self.key(name, inputs, depends_on)
            if key in self.memory:
                return cast(T, self.memory[key])
        if self.directory is None:
            self.misses += 1
            return compute()
        found, cached = self.lookup(name, inputs, depends_on)
        if found:
            self.hits += 1
            return cast(T, cached)
        key = self.key(name, inputs, depends_on)
        self.misses += 1
        value = compute()
        self.store(name, inputs, depends_on, value, key)
        return value

    def lookup(
        self, name: str, inputs: dict[str, Any], depends_on: Iterable[str | Path]
    ) -> tuple[bool, Any]:
        """``(True, value)`` when the entry is in memory or on disk (counters untouched)."""
        key = self.key(name, inputs, depends_on)
        if key in self.memory:
            return True, self.memory[key]
        if self.directory is None:
            return False, None
        return self._read(self.directory / f"{name}-{key[:32]}.pickle", key)

    def store(
        self,
        name: str,
        inputs: dict[str, Any],
        depends_on: Iterable[str | Path],
        value: Any,
        key: str | None = None,
    ) -> None:
        """Write an entry (nothing when the cache is disabled; a failed write is ignored).

        ``key``: the entry's key when it was computed (default: computed now).
        """
        if self.directory is None:
            return
        key = key or self.key(name, inputs, depends_on)
        path = self.directory / f"{name}-{key[:32]}.pickle"
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            entry = {"key": key, "value": value}
            atomic_write_bytes(path, pickle.dumps(entry, protocol=pickle.HIGHEST_PROTOCOL))
        except (OSError, pickle.PicklingError, TypeError, AttributeError):
            pass  # caching is an optimisation; an unwritable cache must not fail the report
