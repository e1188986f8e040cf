"""Red team: design parameters no other test names, each must end in a verdict, not exit 3.

Found: ``vimcert design --samples 1`` (planar2, iss-weighted, no requirement, so the
trade-off table is built) crashed with ``AttributeError: 'NoneType' object has no attribute
'D'`` (exit 3): a trade-off row whose SDP returned no gains without raising. That row is
now "not feasible". Four samples beside it give the same kind of answer.
"""

from __future__ import annotations

import json

import pytest
from conftest import run_cli


@pytest.mark.parametrize(
    "samples", [["--samples", "1"], pytest.param(["--samples", "4"], marks=pytest.mark.slow)]
)
def test_design_with_one_sample_is_a_verdict_not_a_crash(samples: list[str]) -> None:
    res = run_cli("design", *samples, "--budget", "60", "--json")
    assert res.code in (0, 1), res.stderr
    doc = json.loads(res.stdout)  # exactly one JSON document
    assert "Traceback" not in res.stderr and "internal error" not in res.stderr
    assert isinstance(doc, dict)
