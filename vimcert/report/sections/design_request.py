"""A design the report asks for: one set of settings, read two ways (API call and command).

The engineer section designs through the Python API (:func:`vimcert.design.design_gains`) and
prints, beside each result, the ``vimcert design`` command that computes the same design.
Both are read from one :class:`DesignRequest`, so the call and the printed command cannot
drift apart; ``tests/test_report_engineer.py`` runs each printed command through the CLI's
own option parser and compares the specs it builds with :meth:`DesignRequest.spec`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

from vimcert.errors import ReportInputError

__all__ = ["FLAGS", "DesignRequest"]

#: Every setting a request may give, with the ``vimcert design`` option that takes it.
FLAGS: dict[str, str] = {
    "condition": "--condition",
    "k_min": "--k-min",
    "k_max": "--k-max",
    "mu": "--kdot-max",
    "vmax": "--vmax",
    "disturbance": "--d-max",
    "x0_max": "--x0-max",
    "alpha": "--alpha",
    "objective": "--objective",
    "budget_s": "--budget",
    "wrench_max": "--wrench-max",
}
_WORDS = ("condition", "objective")
_VECTORS = ("k_min", "k_max", "vmax")


def _number(value: Any) -> float:
    try:
        return float(value)
    except (TypeError, ValueError) as exc:
        raise ReportInputError(f"design setting {value!r} is not a number") from exc


def _text(value: Any) -> str:
    """A setting as the command line takes it: floats in their shortest exact form."""
    if isinstance(value, str):
        return value
    if isinstance(value, list | tuple):
        return ",".join(_text(v) for v in value)
    text = repr(_number(value))
    return text.removesuffix(".0")


@dataclass(frozen=True)
class DesignRequest:
    """A ``vimcert design`` run on a built-in robot, as ordered settings.

    Attributes
    ----------
    robot
        The built-in robot's name.
    settings
        ``(name, value)`` pairs, names from :data:`FLAGS`, in the order the command shows
        them; ``budget_s`` is required (the CLI's default guard is not the API's).
    """

    robot: str
    settings: tuple[tuple[str, Any], ...]

    @classmethod
    def of(cls, robot: str, *parts: Mapping[str, Any]) -> DesignRequest:
        """The request of ``robot`` with the settings of ``parts``, in order.

        Raises
        ------
        ReportInputError
            A setting :data:`FLAGS` does not name, or no ``budget_s``.
        """
        settings: dict[str, Any] = {}
        for part in parts:
            settings.update(part)
        unknown = sorted(set(settings) - set(FLAGS))
        if unknown:
            raise ReportInputError(
                f"design setting {', '.join(unknown)} unknown (known: {', '.join(FLAGS)})"
            )
        if "budget_s" not in settings:
            raise ReportInputError("a design request needs budget_s (seconds)")
        return cls(robot, tuple(settings.items()))

    def vmax(self) -> list[float] | None:
        """The joint speed limits [rad/s] the workspace is built with (None: the robot's)."""
        value = dict(self.settings).get("vmax")
        return None if value is None else [_number(v) for v in _vector(value)]

    def spec(self) -> Any:
        """The :class:`vimcert.design.DesignSpec` the printed command builds.

        A ``wrench_max`` (force [N], moment [N m] at the robot's end-effector frame) is
        mapped into the disturbance requirement through the certified Jacobian bound over
        the joint box, added to any ``disturbance``, as ``vimcert design --wrench-max`` does.
        """
        from vimcert.design import DesignSpec
        from vimcert.design.requirement import Requirement

        given = dict(self.settings)
        given.pop("vmax", None)
        given.pop("wrench_max", None)
        requirement = Requirement(
            d_max=_optional(given.pop("disturbance", None)),
            x0_max=_optional(given.pop("x0_max", None)),
        )
        condition = str(given.pop("condition", "iss-weighted"))
        options: dict[str, Any] = {}
        for key, value in given.items():
            if key in _WORDS:
                options[key] = str(value)
            elif key in _VECTORS:
                options[key] = tuple(_number(v) for v in _vector(value))
            else:
                options[key] = _number(value)
        spec = DesignSpec(condition, requirement=requirement, **options)
        bound = self.wrench_bound(spec)
        if bound is None:
            return spec
        d_max = bound.torque_max + (requirement.d_max or 0.0)
        return replace(spec, requirement=replace(requirement, d_max=d_max))

    def wrench_bound(self, spec: Any) -> Any:
        """The wrench's certified joint-torque bound (:func:`vimcert.design.wrench.wrench_torque_bound`)
        over the robot's joint box, with ``spec``'s tolerance and budget; None without one."""
        value = dict(self.settings).get("wrench_max")
        if value is None:
            return None
        from vimcert.design.context import load_context
        from vimcert.design.wrench import wrench_torque_bound

        force, moment = (_number(v) for v in _vector(value))
        ctx = load_context(self.robot, None, vmax=self.vmax())
        robot = ctx.robot
        return wrench_torque_bound(
            robot,
            ctx.ws.q_min,
            ctx.ws.q_max,
            robot.ee_frame,
            force,
            moment,
            tol=spec.tol,
            budget_s=spec.budget_s,
        )

    def command(self, name: str) -> str:
        """``vimcert design --robot R ... -o NAME.yaml``: the command that runs this request."""
        options = " ".join(f"{FLAGS[k]} {_text(v)}" for k, v in self.settings)
        return f"vimcert design --robot {self.robot} {options} -o {name}.yaml"

    def to_dict(self) -> dict[str, Any]:
        """The request as plain data (a report cache key)."""
        return {"robot": self.robot, "settings": [[k, v] for k, v in self.settings]}


def _vector(value: Any) -> list[Any]:
    return list(value) if isinstance(value, list | tuple) else [value]


def _optional(value: Any) -> float | None:
    return None if value is None else _number(value)
