"""Certified workspace bounds of a robot: c_H, zeta and the extreme eigenvalues of H.

Each quantity is a :class:`~vimcert.bounds.workspace.sandwich.Sandwich` of a sampled value
and a certified bound over the workspace's joint box, from a resumable branch and bound
(:mod:`~vimcert.bounds.workspace.quantity`) on per-box bounds
(:mod:`~vimcert.bounds.workspace.c_h_zeta` for c_H and zeta, :mod:`vimcert.bounds.lambda_min`
for the eigenvalues of H). :mod:`~vimcert.bounds.workspace.engines` chooses the enclosure per
robot and :mod:`~vimcert.bounds.workspace.model_order` the model order per box width;
:mod:`~vimcert.bounds.workspace.schedule` shares one budget of boxes between the four
searches in rounds, weighted by the static costs of :mod:`~vimcert.bounds.workspace.cost_model`;
:mod:`~vimcert.bounds.workspace.driver` runs them and
:mod:`~vimcert.bounds.workspace.result` is what ``vimcert bounds`` reports.
"""

__all__ = [
    "c_h_zeta",
    "cost_model",
    "driver",
    "engines",
    "model_order",
    "quantity",
    "result",
    "sandwich",
    "schedule",
]
