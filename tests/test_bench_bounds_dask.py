"""bench/bounds_dask: the fastest run of each configuration is compared; a differing JSON fails.

``timed_bounds`` is replaced by a script of runs (wall, CPU, document), so the test checks the
figure's arithmetic and its JSON check without starting any process. The false variant is a
2-worker document that differs in one number: the figure must miss its target although the
speed-up is met.
"""

from __future__ import annotations

from typing import Any

import pytest

from vimcert.bench import bounds_dask


def _script(monkeypatch: pytest.MonkeyPatch, runs: dict[Any, list[tuple[float, Any]]]) -> None:
    def fake(boxes: int, workers: int | None) -> tuple[float, float, Any]:
        wall, doc = runs[workers].pop(0)
        return wall, 2.0 * wall, doc

    monkeypatch.setattr(bounds_dask, "timed_bounds", fake)


def test_best_runs_compared_and_times_ignored(monkeypatch: pytest.MonkeyPatch) -> None:
    doc = {"upper": 1.5, "time_s": 3.0}
    _script(
        monkeypatch,
        {
            None: [(16.0, doc), (15.0, {**doc, "time_s": 9.0})],
            2: [(12.0, doc), (9.0, {**doc, "time_s": 1.0})],
        },
    )
    (fig,) = bounds_dask.dask_figures(100, repeat=2, workers=(2,))
    assert fig.value == pytest.approx(15.0 / 9.0)
    assert fig.meets_target  # 1.67x, identical but for time_s


def test_a_differing_document_misses_the_target(monkeypatch: pytest.MonkeyPatch) -> None:
    doc = {"upper": 1.5, "time_s": 3.0}
    _script(monkeypatch, {None: [(16.0, doc)], 2: [(8.0, {**doc, "upper": 1.5000001})]})
    (fig,) = bounds_dask.dask_figures(100, repeat=1, workers=(2,))
    assert fig.value == pytest.approx(2.0)
    assert not fig.meets_target
