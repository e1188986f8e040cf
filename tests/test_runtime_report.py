"""The report section on the run-time filter, built alone on short horizons."""

from __future__ import annotations

import pytest

from vimcert.report.cache import ReportCache
from vimcert.report.context import PROFILES, BuildContext
from vimcert.report.model import Plot
from vimcert.runtime import compare


def test_section_has_a_table_and_a_plot_per_task(monkeypatch: pytest.MonkeyPatch) -> None:
    from vimcert.report.sections.runtime_filter import build_runtime_filter

    monkeypatch.setattr(compare, "HORIZONS", {"fig3": (0.3, 0.3), "ur5": (0.02, 0.02)})
    ctx = BuildContext("park-choi-2020", "park-choi-2020", PROFILES["quick"], ReportCache(None))
    section = build_runtime_filter(ctx)
    kinds = [type(b).__name__ for b in section.blocks]
    assert kinds.count("Table") == 2 and kinds.count("Plot") == 2
    assert section.facts["available"] and section.facts["quick"]
    for task in ("fig3", "ur5"):
        facts = section.facts["tasks"][task]
        assert facts["safe_holds_every_period"] is True
        assert facts["certified"] is None  # the quick profile does not run the proof
    assert all("<svg" in b.svg for b in section.blocks if isinstance(b, Plot))
