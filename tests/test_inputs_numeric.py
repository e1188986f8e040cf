"""Numbers and gain matrices: one rule per kind of quantity, checked against written-out rules."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vimcert.errors import InputError, ScenarioError, WorkspaceError
from vimcert.inputs import check_number, gain_matrix, number_vector, parse_number
from vimcert.inputs.numeric import (
    BUDGET_S,
    GAIN_EIGENVALUE,
    JOINT_POSITION,
    REAL,
    SEED,
    TOLERANCE,
    Range,
)

ranges = st.builds(
    lambda a, b, lo_open, hi_open, integer: Range(
        min(a, b), max(a, b), lo_open, hi_open, integer=integer
    ),
    st.integers(-1000, 1000),
    st.integers(-1000, 1000),
    st.booleans(),
    st.booleans(),
    st.booleans(),
)


def _accepts(rng: Range, x: Any) -> bool:
    """The rule, written out again: a finite real (integral when asked) between the ends."""
    if isinstance(x, bool) or not isinstance(x, int | float):
        return False
    if isinstance(x, int) and abs(x) > 10**18:
        return False
    if not math.isfinite(float(x)):
        return False
    if rng.integer and float(x) != int(x):
        return False
    lo_ok = x > rng.lo if rng.lo_open else x >= rng.lo
    hi_ok = x < rng.hi if rng.hi_open else x <= rng.hi
    return lo_ok and hi_ok


values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**20), 10**20),
    st.sampled_from([10**400, -(10**400), True, None, "1", [], {}]),
    st.integers(-1001, 1001),
)


@settings(deadline=None)  # timing is not the property; the machine may be loaded
@given(ranges, values)
def test_check_number_accepts_exactly_the_rule(rng: Range, x: Any) -> None:
    if _accepts(rng, x):
        assert check_number(x, "v", rng) == float(x)
    else:
        with pytest.raises(InputError, match=r"^v: "):
            check_number(x, "v", rng)


def _python_reading(text: str, integer: bool) -> Any:
    """Python's reading of ``text`` as a flag's number, minus what vimcert does not take:
    underscores (``1_000``), non-ASCII digits, and literals that underflow to 0."""
    s = text.strip()
    if "_" in s or not s.isascii():
        return None
    try:
        value: Any = int(s, 10) if integer else float(s)
    except ValueError:
        return None
    mantissa = s.lower().split("e")[0]
    if value == 0 and any(c in "123456789" for c in mantissa):
        return None
    return value


_SPELLINGS = st.text(alphabet="0123456789+-.eE_ x\u0661\u00a0", max_size=8)


@settings(deadline=None)  # timing is not the property; the machine may be loaded
@given(
    ranges,
    st.one_of(
        st.floats().map(repr),
        st.integers(-2000, 2000).map(str),
        st.text(max_size=6),
        _SPELLINGS,
        st.sampled_from(["1_0", "\u0661", "1e-400", " 1 ", "+inf", "-0", "1.", ".5", "0x10"]),
    ),
)
def test_parse_number_agrees_with_check_number(rng: Range, text: str) -> None:
    parsed = _python_reading(text, rng.integer)
    ok = parsed is not None and _accepts(rng, parsed)
    if ok:
        assert parse_number(text, "--x", rng) == parsed
    else:
        with pytest.raises(InputError, match=r"^--x: "):
            parse_number(text, "--x", rng)


@pytest.mark.parametrize(
    ("rng", "good", "bad"),
    [
        (TOLERANCE, ["0.999", "1e-9", "0.5"], ["0", "-1", "nan", "inf", "1e9", "1", "1.0000001"]),
        (BUDGET_S, ["5", "1e6", "0.001"], ["0", "-1", "nan", "inf", "1e7"]),
        (SEED, ["0", "4294967295"], ["-1", "4294967296", "1.5", "1e3"]),
    ],
)
def test_documented_ranges(rng: Range, good: list[str], bad: list[str]) -> None:
    for text in good:
        parse_number(text, "--x", rng)
    for text in bad:
        with pytest.raises(InputError):
            parse_number(text, "--x", rng)


@settings(deadline=None)
@given(
    st.lists(st.one_of(_SPELLINGS, st.floats().map(repr), st.just("")), min_size=1, max_size=4),
    st.sampled_from([",", ", ", " ,"]),
)
def test_comma_lists_take_each_entry_as_one_number(entries: list[str], sep: str) -> None:
    from vimcert.cli._common import parse_vector

    text = sep.join(entries)
    pieces = text.split(",")  # the oracle: split on commas, each piece one number
    readings = [_python_reading(piece, False) if piece.strip() else None for piece in pieces]
    ok = bool(text.strip()) and all(r is not None and _accepts(JOINT_POSITION, r) for r in readings)
    if ok:
        assert parse_vector(text, "--q-min", rng=JOINT_POSITION) == readings
    else:
        with pytest.raises(WorkspaceError, match=r"^--q-min: ") as info:
            parse_vector(text, "--q-min", rng=JOINT_POSITION)
        assert "\n" not in info.value.message


@pytest.mark.parametrize("text", ["1 2", "1,,2", "1,", ",1", "\u0661", "1_0", "1e-400", "0x1"])
def test_comma_list_spellings_that_python_would_take_are_refused(text: str) -> None:
    from vimcert.cli._common import parse_vector

    with pytest.raises(WorkspaceError, match=r"^--vmax: "):
        parse_vector(text, "--vmax", positive=True)


def test_vectors_check_length_and_entries() -> None:
    assert number_vector(0.5, "vmax", 3, scalar_ok=True) == [0.5, 0.5, 0.5]
    with pytest.raises(ScenarioError, match="3 values, but the robot has 2 joints"):
        number_vector([1, 2, 3], "q0", 2, error=ScenarioError)
    with pytest.raises(InputError, match="limit of 64 joints"):
        number_vector([0.0] * 65, "q_min")
    with pytest.raises(InputError, match=r"q_min\[1\]: 'abc' is a string"):
        number_vector([0.0, "abc"], "q_min", 2)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ([[1.0, 2.0], [0.0, 1.0]], "not symmetric"),
        ([[1.0, 0.0], [0.0, -1.0]], "not positive definite"),
        ([[1.0, 0.0], [0.0]], "row 1 has 1 entries"),
        ([1.0, [1.0]], "mixes rows and numbers"),
        ([[1e-300, 0.0], [0.0, 1e-300]], "outside the physical range"),
        ([[1e9, 0.0], [0.0, 1.0]], "outside the physical range"),
        ([[1e308, 0.0], [0.0, 1.0]], "is not a number in"),
        ([[float("nan"), 0.0], [0.0, 1.0]], "not finite"),
        ([["1", 0.0], [0.0, 1.0]], "a string"),
        ([[1.0] * 65] * 65, "limit of 64 joints"),
        ({"a": 1}, "not a matrix"),
        ([], "K0: empty"),
    ],
)
def test_bad_gain_matrices_are_named(value: Any, message: str) -> None:
    with pytest.raises(InputError, match=message):
        gain_matrix(value, "K0")


@settings(deadline=None)  # timing is not the property; the machine may be loaded
@given(
    st.lists(
        st.floats(min_value=-1e4, max_value=1e4, allow_nan=False), min_size=1, max_size=16
    ).filter(lambda v: math.isqrt(len(v)) ** 2 == len(v))
)
def test_gain_matrix_accepts_exactly_the_physical_spd_matrices(entries: list[float]) -> None:
    n = math.isqrt(len(entries))
    A = np.array(entries).reshape(n, n)
    M = A @ A.T + 1e-3 * np.eye(n)  # SPD by construction; eigenvalues may still be too large
    eig = np.linalg.eigvalsh(M)
    physical = eig[0] >= GAIN_EIGENVALUE.lo and eig[-1] <= GAIN_EIGENVALUE.hi
    rows = M.tolist()
    if physical and np.abs(M).max() <= REAL.hi:
        assert np.allclose(gain_matrix(rows, "K0", n), M, rtol=0, atol=1e-12 * np.abs(M).max())
    else:
        with pytest.raises(InputError):
            gain_matrix(rows, "K0", n)
