"""Files vimcert reads back from its own caches: never trusted beyond what they prove."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT

from vimcert import cbuild
from vimcert.report.cache import ReportCache


def test_entry_copied_under_another_key_is_a_miss(tmp_path: Path) -> None:
    cache = ReportCache(tmp_path)
    assert cache.get_or_compute("sec", {"x": 1}, [], lambda: "one") == "one"
    assert cache.get_or_compute("sec", {"x": 2}, [], lambda: "two") == "two"
    one, two = sorted(tmp_path.glob("sec-*.pickle"), key=lambda p: p.stat().st_mtime_ns)
    two.write_bytes(one.read_bytes())  # the entry of x=1 now sits under the key of x=2
    fresh = ReportCache(tmp_path)
    assert fresh.get_or_compute("sec", {"x": 2}, [], lambda: "recomputed") == "recomputed"
    assert (fresh.hits, fresh.misses) == (0, 1)
    assert fresh.get_or_compute("sec", {"x": 2}, [], lambda: "again") == "recomputed"
    assert fresh.hits == 1


@pytest.mark.parametrize(
    "content",
    [
        b"",
        b"\x80\x04garbage",
        pickle.dumps("a bare value, the old format"),
        pickle.dumps({"key": 1}),
    ],
)
def test_corrupt_or_foreign_entries_are_misses_not_fatal(tmp_path: Path, content: bytes) -> None:
    cache = ReportCache(tmp_path)
    cache.get_or_compute("sec", {}, [], lambda: 1)
    (entry,) = tmp_path.glob("sec-*.pickle")
    entry.write_bytes(content)
    assert ReportCache(tmp_path).get_or_compute("sec", {}, [], lambda: 2) == 2


_LOOP = """
import casadi as ca, numpy as np, sys
from vimcert.simulate import native
x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
step = ca.Function("f", [x, u, p], [x + 0.1 * ca.vertcat(x[1], u[0] - p[0] * x[0])])
values = ca.Function("g", [x, u, p], [ca.sumsqr(x)])
loop = native.compile_loop(step, values, ("-O1",))
print(loop.chain(np.zeros(2), np.ones((5, 1)), np.array([2.0]))[-1].tolist())
"""


def _run_loop(cache: Path) -> list[float]:
    env = {**os.environ, "VIMCERT_CACHE_DIR": str(cache), "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, "-c", _LOOP], capture_output=True, text=True, env=env, check=False
    )
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])
    return [float(v) for v in proc.stdout.strip().strip("[]").split(",")]


def test_truncated_compiled_library_is_rebuilt_not_loaded(tmp_path: Path) -> None:
    expected = _run_loop(tmp_path)  # compiles and caches the library
    (library,) = (tmp_path / "simulate").glob("sim-*.so")
    assert len((tmp_path / "simulate" / (library.name + ".sha256")).read_text()) == 64
    size = library.stat().st_size
    library.write_bytes(library.read_bytes()[: size // 3])  # a copy cut short, say
    assert cbuild.load_verified(library) is None  # loading it would SIGBUS on first use
    assert _run_loop(tmp_path) == expected  # the next run rebuilds instead of crashing
    assert library.stat().st_size == size


def test_library_without_digest_is_not_loaded(tmp_path: Path) -> None:
    library = tmp_path / "sim-x.so"
    library.write_bytes(b"\x7fELF")
    assert cbuild.load_verified(library) is None
