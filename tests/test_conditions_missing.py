"""A condition given gains without a value it needs raises MissingValue, never AssertionError."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from vimcert.conditions import Gains
from vimcert.conditions.base import MissingValue
from vimcert.conditions.iss import iss_constant_rounding
from vimcert.conditions.paper_eq34 import eq34_constant_rounding
from vimcert.conditions.registry import REGISTRY
from vimcert.design.context import Context, load_context
from vimcert.design.synthesis import design_samples
from vimcert.errors import InputError

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def ctx() -> Context:
    return load_context("planar2")


def _bare(name: str) -> Gains:
    """Gains without any condition's constants (alpha, eps, theta)."""
    return Gains(K0=10 * np.eye(2), D=np.eye(2))


@pytest.mark.parametrize("name", [n for n, c in REGISTRY.items() if c.parameter])
def test_margin_without_its_constant(name: str, ctx: Context) -> None:
    cls = REGISTRY[name]
    samples = design_samples(ctx, 8, 0)
    # iss-weighted's preparation certifies bounds (slow); its margin does not use them
    condition = cls() if cls.requirement_driven else cls.prepare(ctx, tol=1e-2, budget_s=5)
    with pytest.raises(MissingValue) as err:
        condition.margin(samples, _bare(name))
    assert isinstance(err.value, InputError) and err.value.exit_code == 2
    assert err.value.message.startswith(f"{name} needs ")


def test_module_functions_without_constants() -> None:
    for fn in (iss_constant_rounding, eq34_constant_rounding):
        with pytest.raises(MissingValue, match="needs gains"):
            fn(_bare(""))


def test_no_assert_checks_gains_or_variables_in_conditions() -> None:
    """Caller input (gains, design variables, states) is checked by exceptions, not asserts."""
    offending = []
    for path in (ROOT / "vimcert" / "conditions").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Assert):
                text = ast.unparse(node.test)
                if any(word in text for word in ("gains.", "variables.", "state.")):
                    offending.append(f"{path.name}:{node.lineno}: {text}")
    assert not offending, offending
