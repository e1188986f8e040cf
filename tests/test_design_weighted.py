"""Design to a requirement (iss-weighted): certifies, 10x is infeasible, same numbers under load."""

from __future__ import annotations

import multiprocessing as mp
import time

import numpy as np
import pytest

from vimcert.conditions import Gains, StateBatch
from vimcert.design import DesignSpec, design_gains
from vimcert.design.context import load_context
from vimcert.design.requirement import Requirement
from vimcert.errors import InfeasibleDesign

REQ = Requirement(d_max=5.0, x0_max=0.2)


def _spec(req: Requirement) -> DesignSpec:
    return DesignSpec("iss-weighted", k_min=(30.0,), objective="damping-only", requirement=req)


@pytest.fixture(scope="module")
def ctx() -> object:
    return load_context("planar2", vmax=16.0)


@pytest.fixture(scope="module")
def design(ctx: object) -> object:
    return design_gains(_spec(REQ), context=ctx)  # type: ignore[arg-type]


def test_requirement_certified_and_inside_region(ctx: object, design: object) -> None:
    res = design
    assert res.certified, res.status  # type: ignore[attr-defined]
    r = res.region  # type: ignore[attr-defined]
    assert r is not None and r.d_max >= 5.0 and r.x0_max >= 0.2
    assert r.gamma > 0 and r.decay_rate > 0
    doc = res.gains_document()  # type: ignore[attr-defined]
    assert doc["region"]["units"]["d_max"] == "N m" and doc["assumptions"]


def test_design_holds_at_random_states_by_hand(ctx: object, design: object) -> None:
    g: Gains = design.gains  # type: ignore[attr-defined]
    ws = ctx.ws  # type: ignore[attr-defined]
    rng = np.random.default_rng(3)
    q = rng.uniform(ws.q_min, ws.q_max, size=(4000, 2))
    qd = np.sign(rng.uniform(-1, 1, size=(4000, 2))) * ws.v_max
    H = ctx.dyn.H_batch(q)  # type: ignore[attr-defined]
    Hd = ctx.dyn.Hdot_batch(q, qd)  # type: ignore[attr-defined]
    from tests.test_conditions_weighted import _by_hand

    assert _by_hand(g, np.asarray(H), np.asarray(Hd)) >= -1e-9
    # and the weaker damping fails somewhere (the design is not trivially loose)
    weak = Gains(K0=g.K0, D=0.5 * g.D, eps=g.eps, mu=g.mu, margin=g.margin, theta=g.theta)
    assert _by_hand(weak, np.asarray(H), np.asarray(Hd)) < 0
    _ = StateBatch


def test_ten_times_the_requirement_is_infeasible_with_binding_constraint(ctx: object) -> None:
    with pytest.raises(InfeasibleDesign) as info:
        design_gains(_spec(REQ.scaled(10.0)), context=ctx)  # type: ignore[arg-type]
    assert "binds" in info.value.binding
    assert "best certifiable" in info.value.binding or "best achievable" in info.value.suggestion


def _busy(stop: float) -> None:
    while time.time() < stop:
        pass


@pytest.mark.slow
def test_same_numbers_under_load(ctx: object, design: object) -> None:
    proc = mp.Process(target=_busy, args=(time.time() + 60,))
    proc.start()
    try:
        again = design_gains(_spec(REQ), context=ctx)  # type: ignore[arg-type]
    finally:
        proc.terminate()
        proc.join()
    a, b = design.gains, again.gains  # type: ignore[attr-defined]
    assert np.array_equal(a.D, b.D) and a.eps == b.eps and a.theta == b.theta
    assert design.region.to_dict() == again.region.to_dict()  # type: ignore[attr-defined]
    assert design.work["boxes_used"] == again.work["boxes_used"]  # type: ignore[attr-defined]


def test_paper_condition_reports_no_damping_finding(ctx: object) -> None:
    # the finding is computed from the designed D, not typed in: with a damping floor the
    # same condition certifies real damping and the number in the finding follows it
    res = design_gains(DesignSpec("paper-eq37", k_min=(180.0, 120.0)), robot="planar2")
    assert res.certified and res.findings
    assert float(np.max(np.diag(res.gains.D))) < 1e-3
    assert "do not require damping" in res.findings[0]
    floored = design_gains(
        DesignSpec("paper-eq37", k_min=(180.0, 120.0), d_min=2.0), robot="planar2"
    )
    assert "lambda_max(D) = 2" in floored.findings[0]


def test_cli_choices_come_from_the_registry() -> None:
    from vimcert.cli.design_cmd import design
    from vimcert.conditions import names

    choice = next(p for p in design.params if p.name == "condition")
    assert tuple(choice.type.choices) == names(designable=True)  # type: ignore[attr-defined]


def test_enclosure_slack_named_when_the_check_binds(ctx: object, design: object) -> None:
    """A check of one box cannot prove what the samples support: the check binds, not |d|.

    The same requirement certifies with the default check (the ``design`` fixture), so the
    requirement is not what binds; the diagnosis names the check and a box inside the joint
    box, and the requirement diagnosis (with a lower |d| advised) must not appear.
    """
    assert design.certified  # type: ignore[attr-defined]
    spec = DesignSpec(
        "iss-weighted",
        k_min=(30.0,),
        objective="damping-only",
        requirement=REQ,
        check_boxes=1,
    )
    with pytest.raises(InfeasibleDesign) as info:
        design_gains(spec, context=ctx)  # type: ignore[arg-type]
    text = str(info.value)
    assert "the certified check's enclosure slack binds" in info.value.binding
    assert "disturbance requirement binds" not in text
    assert "|d| <= 5 N m" in info.value.binding and "raise --check-boxes (now 1)" in text
    box = text.split("binding box (the branch and bound's worst at the end): ")[1].split(" rad")[0]
    ws = ctx.ws  # type: ignore[attr-defined]
    for part, lo, hi in zip(box.split(" x "), ws.q_min, ws.q_max, strict=True):
        a, b = (float(v) for v in part.strip("[]").split(", "))
        assert lo - 1e-3 <= a < b <= hi + 1e-3


def _outcome(actions: list[str], gains: object, certified: bool) -> object:
    from vimcert.conditions import Certificate
    from vimcert.design.cegis import CegisOutcome
    from vimcert.design.sdp import SDPSolution

    cert = Certificate("iss-weighted", certified, certified, -0.1 if not certified else 0.0, 0.0)
    history = [
        {"iteration": i + 1, "slack": 0.01 * 4**i, "action": a} for i, a in enumerate(actions)
    ]
    sol = SDPSolution((0.5, 0.1), None, gains)  # type: ignore[arg-type]
    return CegisOutcome(sol, cert, len(actions) + 1, None, 0.04, history, None)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("actions", "gains", "certified", "expected"),
    [
        (["raised slack"], None, False, True),
        (["added counterexample", "raised slack"], None, False, True),
        (["raised slack", "added counterexample"], None, False, False),  # samples may bind
        (["raised slack"], object(), False, False),  # gains left: not infeasible
        ([], None, False, False),
    ],
)
def test_slack_ran_out_only_after_a_slack_raise(
    actions: list[str], gains: object, certified: bool, expected: bool
) -> None:
    from vimcert.design.slack_binds import slack_ran_out

    assert slack_ran_out(_outcome(actions, gains, certified)) is expected  # type: ignore[arg-type]


def test_unproved_inertia_bound_says_how_far_and_where(
    ctx: object, monkeypatch: pytest.MonkeyPatch
) -> None:
    """One box per try cannot prove sigma over planar2's +-pi box (19 boxes do, by default):
    the diagnosis states the last try's certified bound and its binding box inside the box."""
    import vimcert.conditions.iss_weighted as iw

    monkeypatch.setattr(iw, "PREP_BOXES", 1)
    monkeypatch.setattr(iw, "PREP_ROUNDS", 1)
    with pytest.raises(InfeasibleDesign) as info:
        design_gains(_spec(REQ), context=ctx)  # type: ignore[arg-type]
    text = info.value.binding
    assert "the certified inertia bounds bind" in text and "rounds, fixed caps" in text
    lower = float(text.split("lambda_min(S_v H S_v) - ")[1].split(" >= ")[1].split(" ")[0])
    assert lower < 0.0  # not proved: the bound reached is below what is needed
    box = text.split("; binding box ")[1].split(" rad")[0]
    ws = ctx.ws  # type: ignore[attr-defined]
    for part, lo, hi in zip(box.split(" x "), ws.q_min, ws.q_max, strict=True):
        a, b = (float(v) for v in part.strip("[]").split(", "))
        assert lo - 1e-3 <= a < b <= hi + 1e-3
