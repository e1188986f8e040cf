"""The prefix trie of a trigonometric polynomial's monomials: products shared, not repeated.

A monomial of :class:`~vimcert.bounds.trig.poly.TrigPoly` is the product, in axis order,
of one basis function per active axis (an axis some monomial does not hold at index 0),
starting from 1. Monomials whose index rows agree on the first ``k`` active axes share
the first ``k`` products, so the products are computed once per distinct prefix: one node
per prefix, level by level, each node the product of its parent (one axis shorter; the
constant 1 at the first level) and one basis function. Every monomial's range (or value)
is then the same sequence of the same operations on the same operands as the axis-by-axis
loop, bit for bit, with fewer operations: the dH/dq stack of the Panda has 10837
monomials on 6 axes, 65022 products one by one and 14188 nodes.

Examples
--------
>>> import numpy as np
>>> t = prefix_trie(np.array([[1, 0], [1, 2], [0, 2]]))
>>> t.n_nodes, t.parent.tolist(), t.basis.tolist(), t.mono_node.tolist()
(5, [-1, -1, 0, 1, 1], [0, 1, 2, 0, 2], [3, 4, 2])
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Trie", "prefix_trie"]

IntArr = NDArray[np.int64]


@dataclass(frozen=True)
class Trie:
    """Nodes level by level (parents first) and each monomial's last node.

    Attributes
    ----------
    parent
        ``(n_nodes,)`` the node one axis shorter, ``-1`` at the first level.
    axis
        ``(n_nodes,)`` the axis (column of the index) of the node's last factor.
    basis
        ``(n_nodes,)`` that factor's basis index.
    mono_node
        ``(S,)`` each monomial's node at the last level, ``-1`` when no axis is active
        (every monomial is then the constant 1).
    levels
        ``(L + 1,)`` start of each level's nodes and the end.
    """

    parent: IntArr
    axis: IntArr
    basis: IntArr
    mono_node: IntArr
    levels: IntArr

    @property
    def n_nodes(self) -> int:
        """Number of products (nodes)."""
        return int(self.parent.size)


def prefix_trie(index: IntArr) -> Trie:
    """The trie of ``index`` ``(S, d)`` over its active axes, in axis order."""
    index = np.asarray(index, dtype=np.int64)
    n_mono = index.shape[0]
    ids = np.full(n_mono, -1, dtype=np.int64)
    parent: list[IntArr] = []
    axis_of: list[IntArr] = []
    basis: list[IntArr] = []
    levels = [0]
    for axis in np.nonzero(np.any(index != 0, axis=0))[0]:
        key = np.stack([ids, index[:, axis]], axis=1)
        uniq, inv = np.unique(key, axis=0, return_inverse=True)
        parent.append(uniq[:, 0])
        axis_of.append(np.full(uniq.shape[0], axis, dtype=np.int64))
        basis.append(uniq[:, 1])
        ids = np.asarray(inv, dtype=np.int64).reshape(-1) + levels[-1]
        levels.append(levels[-1] + uniq.shape[0])

    def cat(parts: list[IntArr]) -> IntArr:
        return np.ascontiguousarray(np.concatenate(parts) if parts else np.zeros(0), np.int64)

    return Trie(cat(parent), cat(axis_of), cat(basis), ids, np.array(levels, dtype=np.int64))
