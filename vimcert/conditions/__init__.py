"""Stability conditions as objects: LMIs on samples, numpy margins, workspace certificates.

=============  ==========================================================================
``paper-eq37`` ``lambda_min((1-alpha)/2 K + D) >= 1/2 c_H vbar`` (certified ``c_H``)
``paper-eq34`` ``(1-alpha)/2 K + D - 1/2 Hdot(q, qdot) >= 0`` (matrix form)
``paper-eq12`` ``Kdot <= (1-alpha)/alpha K`` under ``Kdot <= 2 mu K``
``iss``        the corrected certificate ``P >= c I``, ``Q >= c I`` (docs/certificate.md)
``iss-weighted`` the scale-invariant certificate ``P >= c_P W``, ``Q >= c_Q W``,
               ``W = diag(K_lo, H)`` (:mod:`vimcert.conditions.iss_weighted`)
=============  ==========================================================================

The names live in one registry (:mod:`vimcert.conditions.registry`) with capability
attributes; nothing else switches on them.

Examples
--------
>>> from vimcert.conditions import CONDITION_NAMES, get_condition
>>> CONDITION_NAMES
('paper-eq37', 'paper-eq34', 'paper-eq12', 'iss', 'iss-weighted')
>>> get_condition("iss").name
'iss'
"""

from __future__ import annotations

from vimcert.conditions.base import (
    Certificate,
    Condition,
    DesignVariables,
    Gains,
    StateBatch,
    active_joints,
    velocity_vertices,
)
from vimcert.conditions.iss import IssCertificate, IssGain, iss_gain, region_radius
from vimcert.conditions.iss_weighted import WeightedIss
from vimcert.conditions.paper_eq12 import PaperEq12, alpha_cap
from vimcert.conditions.paper_eq34 import PaperEq34
from vimcert.conditions.paper_eq37 import PaperEq37
from vimcert.conditions.registry import REGISTRY, condition_class, get_condition, names, register
from vimcert.conditions.weighted_region import WeightedRegion, weighted_region

__all__ = [
    "CONDITION_NAMES",
    "REGISTRY",
    "Certificate",
    "Condition",
    "DesignVariables",
    "Gains",
    "IssCertificate",
    "IssGain",
    "PaperEq12",
    "PaperEq34",
    "PaperEq37",
    "StateBatch",
    "WeightedIss",
    "WeightedRegion",
    "active_joints",
    "alpha_cap",
    "condition_class",
    "get_condition",
    "iss_gain",
    "names",
    "region_radius",
    "register",
    "velocity_vertices",
    "weighted_region",
]

for _cls in (PaperEq37, PaperEq34, PaperEq12, IssCertificate, WeightedIss):
    register(_cls)

#: Every registered condition name (kept for callers that list them).
CONDITION_NAMES: tuple[str, ...] = tuple(REGISTRY)
