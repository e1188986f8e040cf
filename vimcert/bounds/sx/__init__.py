"""Enclosures of any CasADi SX expression over boxes, from its instruction list.

:mod:`~vimcert.bounds.sx.program` replays an SX function's instructions on interval arrays
(it does not trust CasADi's own interval support), :mod:`~vimcert.bounds.sx.affine` on
first-order affine forms with their rounding, and :mod:`~vimcert.bounds.sx.centred` combines
the replay with CasADi's exact Jacobian into mean-value enclosures and Taylor forms with a
rigorous remainder. :mod:`~vimcert.bounds.sx.symmetric` applies these to stacks of symmetric
matrices ``A_1(q), ..., A_m(q)``, and :mod:`~vimcert.bounds.sx.stack` states the interface every
enclosure of such a stack offers (the trigonometric and congruence ones too).
"""

__all__ = ["affine", "centred", "program", "stack", "symmetric"]
