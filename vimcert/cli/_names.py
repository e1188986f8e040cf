"""Names the CLI's options offer, spelled out so that loading a command imports no engine.

Each mirrors its engine's registry (``tests/test_cli_help.py`` keeps them equal): building
``vimcert design --help`` must not import cvxpy to learn the condition names.
"""

from __future__ import annotations

__all__ = ["CONDITION_NAMES", "DESIGNABLE_CONDITIONS", "OBJECTIVES", "STRUCTURES", "VMAX_PROBES"]

#: vimcert.conditions.CONDITION_NAMES: every registered condition, in registration order.
CONDITION_NAMES: tuple[str, ...] = ("paper-eq37", "paper-eq34", "paper-eq12", "iss", "iss-weighted")
#: vimcert.conditions.names(designable=True): the conditions ``design`` can synthesise for.
DESIGNABLE_CONDITIONS: tuple[str, ...] = ("paper-eq37", "paper-eq34", "iss", "iss-weighted")
#: vimcert.design.STRUCTURES: gain matrix structures.
STRUCTURES: tuple[str, ...] = ("diagonal", "full")
#: vimcert.design.OBJECTIVES: what "minimal" means.
OBJECTIVES: tuple[str, ...] = ("trace", "lambda-max", "damping-only")
#: vimcert.design.vmax.VMAX_PROBES: certified probes of each vmax bisection.
VMAX_PROBES = 12
