"""The committed audit in reports/ must not go stale: its verdicts equal the engines' now."""

from __future__ import annotations

import json

import pytest
from conftest import ROOT
from report_support import engine_audit

SIDECAR = ROOT / "reports" / "park-choi-2020.json"


@pytest.fixture(scope="module")
def committed() -> dict:
    assert SIDECAR.is_file(), "reports/park-choi-2020.json is missing: run `vimcert report`"
    return json.loads(SIDECAR.read_text())


def test_committed_step_and_theorem_verdicts_are_current(committed: dict) -> None:
    engine = engine_audit()
    assert committed["verdicts"] == {s.id: s.verdict for s in engine.steps}
    steps = committed["facts"]["steps"]
    assert steps["theorem_verdicts"] == {t.id: t.verdict for t in engine.theorems}
    for step in engine.steps:
        entry = next(s for s in steps["steps"] if s["id"] == step.id)
        assert entry["chain"] == step.chain, step.id


def test_committed_theorem2_refutation_is_current(committed: dict) -> None:
    from report_support import declared_spec

    from vimcert.refute import refute_theorem

    declared = declared_spec().section("refute")
    engine = refute_theorem(
        declared["target"], alpha=declared["alpha"], damping=declared["damping"]
    )
    facts = committed["facts"]["theorem2"]
    assert facts["verdict"] == engine.verdict
    assert facts["growth_factor"] == pytest.approx(engine.growth_factor, rel=1e-9)


def test_committed_report_is_the_full_profile_with_both_formats(committed: dict) -> None:
    assert committed["profile"]["name"] == "full"
    assert (ROOT / "reports" / "park-choi-2020.html").is_file()
    assert (ROOT / "reports" / "park-choi-2020.pdf").read_bytes()[:5] == b"%PDF-"
