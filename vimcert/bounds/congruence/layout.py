"""Which Taylor blocks the congruence bound evaluates at the box centre and over the box.

A Taylor form of order ``K`` about the centre ``c`` of a box needs the derivatives of
order below ``K`` at ``c`` and those of order ``K`` over the box (the remainder); the
mean-value form and the natural enclosure need the value and the first derivatives over
the box. :func:`taylor_layout` numbers the multi-indices ``alpha`` (positions in the
relevant variables, sorted, repeated by power) and says which are evaluated where, and
which of the centre terms the vertex sets treat as multi-affine
(:class:`~vimcert.bounds.congruence.vertices.Cross`).

Examples
--------
>>> lay = taylor_layout([0, 1], 3, cross=True)
>>> [lay.alphas[b] for b in lay.cross]  # order 2 at the centre: d0^2, d0 d1, d1^2
[(0, 0), (0, 1), (1, 1)]
>>> [lay.alphas[b] for b in lay.high_box]  # order 3 over the box
[(0, 0, 0), (0, 0, 1), (0, 1, 1), (1, 1, 1)]
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["TaylorLayout", "taylor_layout"]

Ints = NDArray[np.int64]


@dataclass(frozen=True)
class TaylorLayout:
    """The numbering of a congruence bound's derivative blocks.

    Attributes
    ----------
    alphas
        Every multi-index up to the order, by increasing order.
    blocks
        The same as polynomial axes (what :func:`~vimcert.bounds.trig.taylor.derivative_blocks`
        differentiates along).
    box_blocks, centre_blocks
        Blocks enclosed over the box (orders 0, 1 and ``K``) and at the centre (below ``K``).
    box_pos, centre_pos
        Block number -> position in ``box_blocks`` / ``centre_blocks`` (-1: not there).
    first
        The first derivatives, in variable order.
    high_box, high_centre
        Orders ``>= 2``: over the box (order ``K``) and at the centre, except ``cross``.
    cross
        Centre terms the vertex sets put at their corners: no power above 3 (``d_v``,
        ``d_v^2 = s_v`` and ``d_v^3 = d_v s_v`` are multi-affine in ``(d, s)``).
    """

    alphas: list[tuple[int, ...]]
    blocks: list[tuple[int, ...]]
    box_blocks: Ints
    centre_blocks: Ints
    box_pos: Ints
    centre_pos: Ints
    first: Ints
    high_box: Ints
    high_centre: Ints
    cross: Ints


def _ints(values: list[int]) -> Ints:
    return np.array(values, dtype=np.int64)


def taylor_layout(axes: list[int], order: int, cross: bool) -> TaylorLayout:
    """The :class:`TaylorLayout` for variables on polynomial ``axes`` and Taylor ``order``."""
    alphas = [
        alpha
        for r in range(order + 1)
        for alpha in itertools.combinations_with_replacement(range(len(axes)), r)
    ]
    rank = [len(alpha) for alpha in alphas]
    box = _ints([b for b, r in enumerate(rank) if r <= 1 or r == order])
    centre = _ints([b for b, r in enumerate(rank) if r < order] if order > 1 else [0])
    box_pos = np.full(len(alphas), -1, dtype=np.int64)
    box_pos[box] = np.arange(box.size)
    centre_pos = np.full(len(alphas), -1, dtype=np.int64)
    centre_pos[centre] = np.arange(centre.size)
    high_centre = [b for b, r in enumerate(rank) if 2 <= r < order]
    affine = [b for b in high_centre if max(map(alphas[b].count, alphas[b])) <= 3] if cross else []
    return TaylorLayout(
        alphas=alphas,
        blocks=[tuple(axes[a] for a in alpha) for alpha in alphas],
        box_blocks=box,
        centre_blocks=centre,
        box_pos=box_pos,
        centre_pos=centre_pos,
        first=_ints([b for b, r in enumerate(rank) if r == 1]),
        high_box=_ints([b for b, r in enumerate(rank) if r >= 2 and r == order]),
        high_centre=_ints([b for b in high_centre if b not in affine]),
        cross=_ints(affine),
    )
