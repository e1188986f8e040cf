"""Budgeted YAML: nodes counted as if aliases were expanded, checked while composing."""

from __future__ import annotations

import json
import re
import time
from typing import Any

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from vimcert.errors import InputError
from vimcert.inputs import MAX_YAML_NODES, load_yaml
from vimcert.inputs.yaml_safe import BoundedLoader


def _expanded_size(value: Any) -> int:
    """Independent oracle: nodes of the fully expanded document (1 per scalar/collection)."""
    if isinstance(value, dict):
        return 1 + sum(_expanded_size(k) + _expanded_size(v) for k, v in value.items())
    if isinstance(value, list):
        return 1 + sum(_expanded_size(v) for v in value)
    return 1


def _bomb(levels: int, width: int) -> str:
    lines = ["l0: &l0 [" + ", ".join(["1"] * width) + "]"]
    for k in range(1, levels):
        lines.append(f"l{k}: &l{k} [" + ", ".join([f"*l{k - 1}"] * width) + "]")
    return "\n".join(lines) + "\n"


@settings(deadline=None, max_examples=40)
@given(st.integers(1, 7), st.integers(1, 10))
def test_budget_matches_the_expanded_size(levels: int, width: int) -> None:
    text = _bomb(levels, width)
    # closed form of the expanded size: level 0 has 1 + width nodes, level k 1 + width * (k-1)
    sizes = [1 + width]
    for _ in range(1, levels):
        sizes.append(1 + width * sizes[-1])
    expanded = 1 + sum(1 + size for size in sizes)
    if expanded <= MAX_YAML_NODES:
        doc = load_yaml(text, "f")
        assert doc == yaml.safe_load(text) and _expanded_size(doc) == expanded
    else:
        with pytest.raises(InputError, match="nodes once aliases are expanded"):
            load_yaml(text, "f")


def test_billion_laughs_is_refused_in_milliseconds() -> None:
    text = _bomb(10, 10)  # 10^10 leaves from about 400 bytes
    assert len(text) < 600
    started = time.perf_counter()
    with pytest.raises(InputError, match="more than 100000 nodes"):
        load_yaml(text, "g.yaml")
    assert time.perf_counter() - started < 2.0


class _TinyLoader(BoundedLoader):
    max_nodes = 10
    max_aliases = 2
    max_depth = 3


def test_aliases_depth_and_recursion_are_bounded() -> None:
    def load(text: str) -> Any:
        loader = _TinyLoader(text)
        try:
            return loader.get_single_data()
        finally:
            loader.dispose()

    assert load("a: &x 1\nb: *x\n") == {"a": 1, "b": 1}
    with pytest.raises(yaml.YAMLError, match="more than 2 aliases"):
        load("a: &x 1\nb: [*x, *x, *x]\n")
    with pytest.raises(yaml.YAMLError, match="deeper than 3"):
        load("a: [[[1]]]\n")
    with pytest.raises(yaml.YAMLError, match="refers to itself"):
        load("a: &x [*x]\n")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a: 1\na: 2\n", "duplicate key 'a'"),
        ("[" * 10000 + "]" * 10000, "deeper than 32"),
        ("!!python/object:os.system {}", "not valid YAML"),
        ("a: [1, 2\n", "not valid YAML at line"),
        ("--- 1\n--- 2\n", "not valid YAML"),
        ("\x01", "unacceptable character"),  # refused by the reader, before composing
        # values the constructors cannot build: once ValueError/AttributeError, exit 3
        ("K0: " + "1" * 5000, "an integer of 5000 characters"),  # Python's 4300-digit limit
        ("K0: 0x" + "f" * 5000, "an integer of 5002 characters"),  # builds, but cannot print
        ("alpha: 2001-13-45", "a value cannot be read (month must be in 1..12)"),
        ("alpha: !!float abc", "a value cannot be read"),
        ("alpha: !!timestamp x", "a value cannot be read"),
    ],
)
def test_hostile_or_broken_documents_are_one_line_errors(text: str, message: str) -> None:
    with pytest.raises(InputError, match=re.escape(message)):
        load_yaml(text, "f")


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("1e-3", 0.001),
        ("-2E5", -200000.0),
        ("1.0e+3", 1000.0),
        ("1e400", float("inf")),
        # YAML 1.1 (PyYAML) reads these as 10, 90 (base 60), 8 (octal), 5 (binary): a
        # silent misreading of what was written; as strings, every number check names them
        ("1_0", "1_0"),
        ("1:30", "1:30"),
        ("010", 10),
        ("0b101", "0b101"),
        ("0x10", 16),
        ("0o17", 15),
    ],
)
def test_numbers_are_read_as_in_yaml_1_2(text: str, value: float | str) -> None:
    assert load_yaml(f"x: {text}", "f") == {"x": value}


@settings(deadline=None)  # timing is not the property; the machine may be loaded
@given(
    st.recursive(
        st.none() | st.booleans() | st.integers() | st.text(max_size=5),
        lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(max_size=3), c, max_size=4),
        max_leaves=30,
    )
)
def test_json_documents_load_as_json_does(doc: Any) -> None:
    text = json.dumps(doc)
    assert load_yaml(text, "f") == yaml.safe_load(text)
