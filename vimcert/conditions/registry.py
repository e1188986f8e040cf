"""The one registry of stability conditions: name -> class, with capability attributes.

Everything that offers a choice of condition (CLI choices, design, verify, vmax, diagnosis,
report) reads this registry and the classes' capability attributes
(:class:`vimcert.conditions.base.Condition`) instead of switching on names. Adding a
condition is one module plus one :func:`register` line (docs/recipes/add-condition.md).

Examples
--------
>>> from vimcert.conditions.registry import condition_class, names
>>> names(designable=True)
('paper-eq37', 'paper-eq34', 'iss', 'iss-weighted')
>>> condition_class("iss-weighted").parameter
'eps'
"""

from __future__ import annotations

from typing import Any

from vimcert.errors import InputError

__all__ = [
    "REGISTRY",
    "condition_class",
    "get_condition",
    "missing_gains",
    "names",
    "register",
]

#: Registered condition classes, in registration order (the order of CLI choices).
REGISTRY: dict[str, Any] = {}


def register(cls: Any) -> Any:
    """Add a condition class under its ``name`` (usable as a decorator)."""
    if cls.name in REGISTRY and REGISTRY[cls.name] is not cls:
        raise ValueError(f"condition {cls.name!r} is registered twice")
    REGISTRY[cls.name] = cls
    return cls


def names(**capabilities: Any) -> tuple[str, ...]:
    """Registered names whose capability attributes equal the given values."""
    return tuple(
        name
        for name, cls in REGISTRY.items()
        if all(getattr(cls, key) == value for key, value in capabilities.items())
    )


def condition_class(name: str) -> Any:
    """The class registered under ``name``; unknown names are an :class:`InputError`."""
    try:
        return REGISTRY[name]
    except KeyError as exc:
        raise InputError(
            f"unknown condition {name!r}; conditions are: {', '.join(REGISTRY)}"
        ) from exc


def get_condition(name: str, **options: Any) -> Any:
    """A fresh condition object by name (``options`` go to its constructor)."""
    return condition_class(name)(**options)


def missing_gains(name: str, gains: Any) -> list[str]:
    """The :class:`~vimcert.conditions.base.Gains` fields ``name`` needs that ``gains`` lacks.

    Examples
    --------
    >>> import numpy as np
    >>> from vimcert.conditions import Gains
    >>> missing_gains("paper-eq37", Gains(K0=np.eye(2), D=np.eye(2)))
    ['alpha']
    >>> missing_gains("iss", Gains(K0=np.eye(2), D=np.eye(2)))
    []
    """
    return [f for f in condition_class(name).needs_gains if getattr(gains, f) is None]
