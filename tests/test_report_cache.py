"""The section cache: hits on equal inputs, never stale when inputs or sources change."""

from __future__ import annotations

from pathlib import Path

from vimcert.report.cache import ReportCache, source_digest


def test_hit_miss_and_input_change(tmp_path: Path) -> None:
    cache = ReportCache(tmp_path / "c")
    calls: list[int] = []

    def compute() -> int:
        calls.append(1)
        return len(calls)

    assert cache.get_or_compute("s", {"a": 1}, [], compute) == 1
    assert cache.get_or_compute("s", {"a": 1}, [], compute) == 1
    assert (cache.hits, cache.misses) == (1, 1)
    assert cache.get_or_compute("s", {"a": 2}, [], compute) == 2


def test_changed_dependency_source_is_a_miss(tmp_path: Path) -> None:
    dep = tmp_path / "stage"
    dep.mkdir()
    (dep / "engine.py").write_text("X = 1\n")
    cache = ReportCache(tmp_path / "c")
    first = cache.get_or_compute("s", {}, [dep], lambda: "old")
    (dep / "engine.py").write_text("X = 2\n")
    # one build keys its entries by the sources it started with (the code it runs) ...
    assert cache.get_or_compute("s", {}, [dep], lambda: "new") == "old"
    # ... the next build (a new cache) sees the edited source: a miss
    second = ReportCache(tmp_path / "c").get_or_compute("s", {}, [dep], lambda: "new")
    assert (first, second) == ("old", "new")
    assert source_digest([dep]) != ""


def test_disabled_cache_always_computes(tmp_path: Path) -> None:
    cache = ReportCache(None)
    values = iter([1, 2])
    assert cache.get_or_compute("s", {}, [], lambda: next(values)) == 1
    assert cache.get_or_compute("s", {}, [], lambda: next(values)) == 2


def test_corrupt_entry_is_recomputed(tmp_path: Path) -> None:
    cache = ReportCache(tmp_path)
    cache.get_or_compute("s", {}, [], lambda: 1)
    for entry in tmp_path.glob("s-*.pickle"):
        entry.write_bytes(b"not a pickle")
    assert cache.get_or_compute("s", {}, [], lambda: 7) == 7
