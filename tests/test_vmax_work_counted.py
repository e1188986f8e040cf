"""The vmax bisection and verify's checks are decided by work (boxes, probes), never by time.

The oracle is the same computation with the wall clock tampered with: a clock that jumps
forward a long way at every reading (so any decision taken from elapsed time or from a share
of what is left of the guard changes) must give the same certified and refuted numbers as
long as the guard itself does not fire; and a guard that fires must say so (``guard_hit``, a
note) instead of returning a machine-dependent number as if it were decided.
"""

from __future__ import annotations

import itertools
import time
from pathlib import Path
from typing import Any

import pytest

from vimcert.design import verify_gains
from vimcert.design.context import condition_for, load_context
from vimcert.design.gainsfile import load_gains
from vimcert.design.verify import GUARD_NOTE
from vimcert.design.vmax import largest_vmax

EXAMPLE = Path(__file__).parents[1] / "examples" / "park-choi-2link.yaml"


@pytest.fixture(scope="module")
def setup() -> tuple[Any, Any, Any]:
    gf = load_gains(EXAMPLE)
    ctx = load_context(gf.robot, gf.urdf, vmax=gf.workspace.get("vmax"))
    cond = condition_for("paper-eq34", ctx, tol=1e-3, budget_s=60.0, k_lo=gf.gains.k_lo)
    return gf, ctx, cond


GUARD_S = 1e9


class _Clock:
    """``time.perf_counter``/``monotonic`` replaced: each reading is ``step_s`` later."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch, step_s: float) -> None:
        self.ticks = itertools.count()
        self.step_s = step_s
        self.readings = 0
        real = time.perf_counter

        def fake() -> float:
            self.readings = next(self.ticks) + 1
            return real() + self.step_s * self.readings

        monkeypatch.setattr(time, "perf_counter", fake)
        monkeypatch.setattr(time, "monotonic", fake)


def _twice(monkeypatch: pytest.MonkeyPatch, run: Any) -> tuple[Any, Any]:
    """``run()`` on the real clock, then on one that eats 90 % of the guard by the end.

    The first run counts the clock readings N; in the second every reading jumps
    0.9 GUARD_S / N, so any decision taken on elapsed time or on a share of what is left of
    the guard (a half, a quarter, a per-condition share) goes the other way, while the guard
    itself does not fire.
    """
    clock = _Clock(monkeypatch, 0.0)
    quiet = run()
    clock.step_s = 0.9 * GUARD_S / max(clock.readings, 1)
    clock.ticks = itertools.count()
    return quiet, run()


def _numbers(vr: Any) -> tuple[float, float, str, int]:
    return (vr.certified_vmax, vr.refuted_vmax, vr.refuted_by, vr.steps)


def test_vmax_range_does_not_depend_on_the_clock(
    setup: tuple[Any, Any, Any], monkeypatch: pytest.MonkeyPatch
) -> None:
    gf, ctx, cond = setup
    args = (cond, gf.gains, ctx.dyn, ctx.ws)
    quiet, slowed = _twice(monkeypatch, lambda: largest_vmax(*args, budget_s=GUARD_S, max_probes=6))
    assert quiet.certified_vmax > 0 and not quiet.guard_hit
    assert not slowed.guard_hit
    assert _numbers(slowed) == _numbers(quiet)


def test_a_guard_that_fires_is_reported_not_hidden(setup: tuple[Any, Any, Any]) -> None:
    gf, ctx, cond = setup
    quiet = largest_vmax(cond, gf.gains, ctx.dyn, ctx.ws, budget_s=GUARD_S, max_probes=6)
    stopped = largest_vmax(cond, gf.gains, ctx.dyn, ctx.ws, budget_s=1e-9, max_probes=6)
    assert stopped.guard_hit
    # the range it returns is still sound (only probes that finished are used)
    assert stopped.certified_vmax <= quiet.certified_vmax


def test_verify_numbers_do_not_depend_on_the_clock(monkeypatch: pytest.MonkeyPatch) -> None:
    kwargs: dict[str, Any] = {"conditions": ["paper-eq34", "paper-eq37"], "vmax_probes": 4}
    quiet, slowed = _twice(
        monkeypatch, lambda: verify_gains(EXAMPLE, budget_s=GUARD_S, **kwargs).to_dict()
    )

    def decided(doc: dict[str, Any]) -> list[Any]:
        return [
            (
                c["condition"],
                c["ok"],
                c["margin_lower"],
                {k: v for k, v in c["vmax_range"].items() if k != "elapsed_s"},
                c["notes"],
            )
            for c in doc["checks"]
        ]

    assert decided(slowed) == decided(quiet)
    assert all(GUARD_NOTE not in c["notes"] for c in quiet["checks"])


def test_verify_says_when_the_guard_fired() -> None:
    res = verify_gains(EXAMPLE, conditions=["paper-eq34"], budget_s=1e-9, vmax_probes=2)
    check = res.checks[0]
    assert not check.ok
    assert GUARD_NOTE in check.notes
