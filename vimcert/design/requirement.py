"""What must be tolerated, in physical units: disturbance, initial error, gain, decay rate."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from vimcert.errors import InputError
from vimcert.io import to_jsonable

__all__ = ["Requirement"]


@dataclass(frozen=True)
class Requirement:
    """A design requirement: the certified region must contain it.

    Attributes
    ----------
    d_max
        Joint-torque disturbance bound ``||d||_inf`` [N m] that must be certified, or None.
    x0_max
        Initial-error radius ``|x(0)|``, ``x = (e, e')`` [rad, rad/s], or None.
    gamma_max
        Largest acceptable ISS gain [(rad, rad/s) per N m], or None.
    decay_min
        Smallest acceptable decay rate [1/s], or None.

    Examples
    --------
    >>> Requirement(d_max=5.0, x0_max=0.2).given
    True
    >>> Requirement().given
    False
    >>> Requirement(d_max=5.0).scaled(10).d_max
    50.0
    """

    d_max: float | None = None
    x0_max: float | None = None
    gamma_max: float | None = None
    decay_min: float | None = None

    def __post_init__(self) -> None:
        for key in ("d_max", "x0_max", "gamma_max", "decay_min"):
            value = getattr(self, key)
            if value is not None and not (math.isfinite(value) and value > 0):
                flag = {"d_max": "--d-max", "x0_max": "--x0-max"}.get(
                    key, "--" + key.replace("_", "-")
                )
                raise InputError(f"{flag} {value!r} must be a finite number > 0")

    @property
    def given(self) -> bool:
        """Whether any requirement was stated."""
        return any(v is not None for v in self.__dict__.values())

    def misses(self, region: Any) -> list[str]:
        """What a certified region (``d_max``, ``x0_max``, ``gamma``, ``decay_rate``) misses.

        Examples
        --------
        >>> from types import SimpleNamespace as R
        >>> Requirement(d_max=5.0, decay_min=0.1).misses(R(d_max=4.0, decay_rate=0.2))
        ['|d| bound 4 < 5 N m']
        """
        out = []
        if self.d_max is not None and not region.d_max >= self.d_max:
            out.append(f"|d| bound {region.d_max:.4g} < {self.d_max:g} N m")
        if self.x0_max is not None and not region.x0_max >= self.x0_max:
            out.append(f"|x(0)| bound {region.x0_max:.4g} < {self.x0_max:g} (rad, rad/s)")
        if self.gamma_max is not None and not region.gamma <= self.gamma_max:
            out.append(f"gamma {region.gamma:.4g} > {self.gamma_max:g} (rad, rad/s) per N m")
        if self.decay_min is not None and not region.decay_rate >= self.decay_min:
            out.append(f"decay {region.decay_rate:.4g} < {self.decay_min:g} 1/s")
        return out

    @classmethod
    def from_document(cls, data: Any) -> Requirement:
        """The ``requirement`` block of a gains file, validated (a request, never evidence).

        Raises
        ------
        GainsError
            Not a mapping, or a value that is not a finite number > 0.

        Examples
        --------
        >>> Requirement.from_document({"d_max": 5.0, "x0_max": None, "units": {}}).d_max
        5.0
        """
        from vimcert.errors import GainsError
        from vimcert.inputs.numeric import REAL, check_number

        if not isinstance(data, dict):
            raise GainsError(f"requirement: {data!r} is not a mapping")
        values: dict[str, float | None] = {}
        for key in ("d_max", "x0_max", "gamma_max", "decay_min"):
            raw = data.get(key)
            value = (
                None
                if raw is None
                else check_number(raw, f"requirement.{key}", REAL, error=GainsError)
            )
            if value is not None and not value > 0:
                raise GainsError(f"requirement.{key}: {value:g} must be > 0")
            values[key] = value
        return cls(**values)

    def scaled(self, factor: float) -> Requirement:
        """The region requirements (d, x0) multiplied by ``factor``."""
        return Requirement(
            d_max=None if self.d_max is None else self.d_max * factor,
            x0_max=None if self.x0_max is None else self.x0_max * factor,
            gamma_max=self.gamma_max,
            decay_min=self.decay_min,
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form with units."""
        return to_jsonable(
            {
                **self.__dict__,
                "units": {
                    "d_max": "N m",
                    "x0_max": "rad, rad/s",
                    "gamma_max": "(rad, rad/s) per N m",
                    "decay_min": "1/s",
                },
            }
        )
