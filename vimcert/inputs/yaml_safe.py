"""Safe YAML with a budget: nodes, aliases and depth are counted while the document is composed.

PyYAML's ``safe_load`` shares an anchored node between its aliases, so a few hundred bytes
of nested anchors compose instantly and only explode later, when a consumer walks the
result (``np.array`` of a "billion laughs" list takes all memory). :class:`BoundedLoader`
therefore counts every node *as if aliases were expanded* while composing, and stops as soon
as the count passes the budget, before any Python object is constructed.

It also reads numbers as YAML 1.2 does (``1e-3`` a float; ``1:30``, ``010`` and ``1_000`` not
the integers 90, 8 and 1000 of YAML 1.1) and refuses duplicate keys, which PyYAML would
silently let the last win.
"""

from __future__ import annotations

import re
from typing import Any, cast

import yaml
from yaml.events import AliasEvent
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from vimcert.errors import InputError
from vimcert.inputs.limits import (
    MAX_YAML_ALIASES,
    MAX_YAML_DEPTH,
    MAX_YAML_INT_CHARS,
    MAX_YAML_NODES,
)

__all__ = ["BoundedLoader", "YamlBudget", "load_yaml"]

_INT_TAG = "tag:yaml.org,2002:int"
_FLOAT_TAG = "tag:yaml.org,2002:float"


class YamlBudget(yaml.YAMLError):
    """A document over the node, alias or depth budget, or with a duplicate key."""


class BoundedLoader(yaml.SafeLoader):
    """A :class:`yaml.SafeLoader` that enforces a node/alias/depth budget while composing.

    Attributes
    ----------
    max_nodes, max_aliases, max_depth
        The budget (class defaults from :mod:`vimcert.inputs.limits`).
    """

    max_nodes = MAX_YAML_NODES
    max_aliases = MAX_YAML_ALIASES
    max_depth = MAX_YAML_DEPTH

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self._sizes: dict[int, int] = {}
        self._aliases = 0
        self._depth = 0

    def _where(self) -> str:
        mark = self.peek_event().start_mark
        return f"line {mark.line + 1}"

    def compose_node(self, parent: Node | None, index: Any) -> Node:
        if self.check_event(AliasEvent):
            self._aliases += 1
            if self._aliases > self.max_aliases:
                raise YamlBudget(f"more than {self.max_aliases} aliases ({self._where()})")
            anchor = self.peek_event().anchor
            target = self.anchors.get(anchor) if anchor is not None else None
            if target is not None and id(target) not in self._sizes:
                raise YamlBudget(f"alias *{anchor} refers to itself ({self._where()})")
            return cast(Node, super().compose_node(parent, index))
        self._depth += 1
        if self._depth > self.max_depth:
            raise YamlBudget(f"nested deeper than {self.max_depth} levels ({self._where()})")
        where = self._where()
        node = cast(Node, super().compose_node(parent, index))
        self._depth -= 1
        size = 1
        if (
            isinstance(node, ScalarNode)
            and node.tag == "tag:yaml.org,2002:int"
            and len(node.value) > MAX_YAML_INT_CHARS
        ):
            raise YamlBudget(
                f"an integer of {len(node.value)} characters (at most {MAX_YAML_INT_CHARS}; {where})"
            )
        if isinstance(node, SequenceNode):
            size += sum(self._sizes[id(child)] for child in node.value)
        elif isinstance(node, MappingNode):
            seen: set[str] = set()
            for key, value in node.value:
                size += self._sizes[id(key)] + self._sizes[id(value)]
                if isinstance(key, ScalarNode) and key.tag != "tag:yaml.org,2002:merge":
                    if key.value in seen:
                        raise YamlBudget(f"duplicate key {key.value!r} ({where})")
                    seen.add(key.value)
        if size > self.max_nodes:
            raise YamlBudget(
                f"more than {self.max_nodes} nodes once aliases are expanded ({where})"
            )
        self._sizes[id(node)] = size
        return node


# Numbers as YAML 1.2's core schema reads them. PyYAML's YAML 1.1 rules also read
# ``1:30`` as the integer 90 (base 60: ``t_end: 1:00`` would be 60 s), ``010`` as 8
# (octal), ``1_000`` as 1000 and ``1e-3`` as a string; under these rules the first three
# are strings, which every number check refuses by name, and ``1e-3`` is a float.
_INT_12 = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT_12 = re.compile(
    r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
)
BoundedLoader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag not in (_INT_TAG, _FLOAT_TAG)]
    for first, resolvers in BoundedLoader.yaml_implicit_resolvers.items()
}
BoundedLoader.add_implicit_resolver(_INT_TAG, _INT_12, list("-+0123456789"))
BoundedLoader.add_implicit_resolver(_FLOAT_TAG, _FLOAT_12, list("-+0123456789."))


def _construct_int_12(loader: yaml.SafeLoader, node: ScalarNode) -> int:
    """An integer in YAML 1.2's spelling: decimal (a leading 0 is not octal), 0o, 0x."""
    value = str(loader.construct_scalar(node))
    if value.startswith("0o"):
        return int(value[2:], 8)
    if value.startswith("0x"):
        return int(value[2:], 16)
    return int(value, 10)


BoundedLoader.add_constructor(_INT_TAG, _construct_int_12)


def load_yaml(text: str, where: str, *, error: type[InputError] = InputError) -> Any:
    """Parse one YAML (or JSON) document within the budget of :class:`BoundedLoader`.

    Parameters
    ----------
    text
        The document.
    where
        What it is, for the message (``"gains file g.yaml"``).
    error
        The :class:`~vimcert.errors.InputError` subclass to raise.

    Examples
    --------
    >>> load_yaml("dt: 1e-3\\nK0: [1, 2]", "s")
    {'dt': 0.001, 'K0': [1, 2]}
    >>> bomb = "a: &a [1, 1]\\n" + "".join(
    ...     f"{c}: &{c} [*{p}, *{p}]\\n" for p, c in zip("abcdefghijklmnopqrstuvwxy", "bcdefghijklmnopqrstuvwxyz"))
    >>> load_yaml(bomb, "g.yaml")
    Traceback (most recent call last):
    ...
    vimcert.errors.InputError: g.yaml: not accepted as YAML: more than 100000 nodes once aliases are expanded (line 16)
    >>> load_yaml("when: 2001-13-45", "s.yaml")
    Traceback (most recent call last):
    ...
    vimcert.errors.InputError: s.yaml: not accepted as YAML: a value cannot be read (month must be in 1..12)
    """
    loader = None
    try:
        loader = BoundedLoader(text)  # the reader already refuses control characters here
        return loader.get_single_data()
    except YamlBudget as exc:
        raise error(f"{where}: not accepted as YAML: {exc}") from exc
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise error(
            f"{where}: not valid YAML{at} ({' '.join(str(problem).split())[:120]})"
        ) from exc
    except RecursionError as exc:
        raise error(f"{where}: not accepted as YAML: nested too deeply") from exc
    except (ValueError, OverflowError, TypeError, AttributeError) as exc:
        # a scalar its tag cannot construct: a date like 2001-13-45, an explicit
        # "!!float abc", a "!!timestamp x" (PyYAML's constructor fails on its own regex)
        reason = " ".join(str(exc).split())[:120]
        raise error(f"{where}: not accepted as YAML: a value cannot be read ({reason})") from exc
    finally:
        if loader is not None:
            loader.dispose()
