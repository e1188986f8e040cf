"""The vimcert exception hierarchy.

Every error vimcert raises on purpose is a :class:`VimcertError`. Its message is a
single line that says what was wrong and, where possible, what to do about it. The
CLI turns any ``VimcertError`` into that line on stderr and the class's ``exit_code``, set
by cause: 2 for :class:`InputError` (the user gave something vimcert cannot use), 1 for
:class:`CheckFailed` (a computed negative answer), 3 for :class:`ReportError` (the report
failed for a reason of its own, like a bug; its input errors are
:class:`ReportInputError`, exit 2). :class:`SolverError` exits 2: it says which backend or
tool of the environment gave no answer (no C compiler, an address that is no Dask
scheduler, a solver stopping), and a change of input or environment is what changes it.

Backend failures (CasADi, cvxpy, Clarabel, SCS, Pinocchio, typst) are always caught
at the boundary and re-raised as one of these, so no backend exception leaks to a
user. Re-raise with ``raise SomeVimcertError(...) from exc``: the user still sees one line,
and ``VIMCERT_DEBUG=1`` shows the backend's exception as the cause.

Examples
--------
>>> from vimcert.errors import CheckFailed, RobotNotFound, SolverError, VimcertError
>>> err = RobotNotFound("planar3", ["ur5", "planar2"])
>>> err.message
"unknown robot 'planar3'; built-in robots are: planar2, ur5 (or erd:NAME for example-robot-data's robots, or --urdf PATH; `vimcert list robots` lists them)"
>>> err.exit_code, CheckFailed("eq18 is refuted").exit_code
(2, 1)
>>> SolverError("SCS", "infeasible_inaccurate", "solving the design SDP").message
'solver SCS failed while solving the design SDP: infeasible_inaccurate'
>>> VimcertError("a message\\n   over two lines").message  # always one line
'a message over two lines'
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = [
    "CheckFailed",
    "DerivationError",
    "FloatingBaseError",
    "FrameNotFound",
    "GainsError",
    "InfeasibleDesign",
    "InputError",
    "JointNotFound",
    "JointNotSupported",
    "ModelTooLarge",
    "NonPhysicalModel",
    "ReportError",
    "ReportInputError",
    "RobotNotFound",
    "ScenarioError",
    "SolverError",
    "URDFError",
    "VimcertError",
    "WorkspaceError",
]


def _one_line(text: str) -> str:
    """Collapse whitespace so a message is always exactly one line."""
    return " ".join(str(text).split())


class VimcertError(Exception):
    """Base class of every error vimcert raises on purpose.

    Attributes
    ----------
    exit_code
        The CLI exit code for this error: 2 unless a subclass says otherwise (each class
        below states its code and why).
    """

    exit_code: int = 2

    def __init__(self, message: str) -> None:
        super().__init__(_one_line(message))

    @property
    def message(self) -> str:
        """The one-line message."""
        return str(self.args[0]) if self.args else ""


class InputError(VimcertError):
    """The user gave vimcert something it cannot use (exit code 2)."""


class RobotNotFound(InputError):
    """An unknown built-in robot name.

    Parameters
    ----------
    name
        The name the user gave.
    available
        The names vimcert knows.
    """

    def __init__(self, name: str, available: Iterable[str]) -> None:
        self.name = name
        self.available = sorted(available)
        super().__init__(
            f"unknown robot {name!r}; built-in robots are: {', '.join(self.available)} "
            "(or erd:NAME for example-robot-data's robots, or --urdf PATH; `vimcert list "
            "robots` lists them)"
        )


class URDFError(InputError):
    """A URDF file is missing, unreadable or malformed.

    Parameters
    ----------
    path
        The file.
    reason
        What is wrong with it.
    """

    def __init__(self, path: str, reason: str) -> None:
        self.path = path
        self.reason = reason
        super().__init__(f"URDF {path}: {reason}")


class FloatingBaseError(InputError):
    """The model has a floating (free-flyer) base, which vimcert does not support."""

    def __init__(self, source: str) -> None:
        self.source = source
        super().__init__(
            f"{source}: floating-base robots are not supported; fix the base to the world "
            "(vimcert analyses fixed-base manipulators)"
        )


class JointNotSupported(InputError):
    """A joint type vimcert's CasADi dynamics does not implement.

    Parameters
    ----------
    joint
        The joint's name.
    kind
        Pinocchio's short name of the joint type.
    supported
        The joint kinds vimcert handles.
    """

    def __init__(self, joint: str, kind: str, supported: Iterable[str]) -> None:
        self.joint = joint
        self.kind = kind
        super().__init__(
            f"joint {joint!r} has unsupported type {kind}; supported: {', '.join(supported)}"
        )


class WorkspaceError(InputError):
    """A joint box or velocity bound is invalid (NaN, inf, empty, non-positive...)."""


class GainsError(InputError):
    """A gains file is malformed: bad shape, non-symmetric, indefinite, alpha out of range..."""


class DerivationError(InputError):
    """A derivation module cannot be loaded or is ill-formed.

    Parameters
    ----------
    source
        The derivation's name or path.
    reason
        What is wrong with it.
    """

    def __init__(self, source: str, reason: str) -> None:
        self.source = source
        self.reason = reason
        super().__init__(f"derivation {source}: {reason}")


class ScenarioError(InputError):
    """A simulation scenario is malformed (unknown key, negative dt, unreachable target...)."""


class ReportError(VimcertError):
    """The report could not be built for a reason of its own (exit code 3).

    For example typst failing to typeset the document, or a shipped example file missing
    from the installation: nothing the user gave is wrong, so it is not exit 2. A user's bad
    input is :class:`ReportInputError`.
    """

    exit_code = 3


class ReportInputError(ReportError, InputError):
    """The report was asked for something it cannot use (exit code 2).

    An unknown derivation or profile, an ``--out`` directory that cannot be written, or a
    derivation's report declaration that is malformed (the declaration is user input).
    """

    exit_code = 2


class SolverError(VimcertError):
    """A numerical backend failed; wraps the backend's own exception or status.

    Parameters
    ----------
    solver
        The backend's name (``"CLARABEL"``, ``"SCS"``, ``"casadi"``...).
    status
        The backend's status string or exception text.
    context
        What vimcert was doing when it failed.

    Notes
    -----
    Exit code 2, as for input: the backend or the environment gave no answer (a solver
    stopping on the problem, no C compiler on ``PATH``, an address that is not a Dask
    scheduler); another tolerance, budget or environment is what changes it. vimcert's own
    failures are not wrapped in it and exit 3.
    """

    exit_code = 2

    def __init__(self, solver: str, status: str, context: str = "") -> None:
        self.solver = solver
        self.status = status
        where = f" while {context}" if context else ""
        super().__init__(f"solver {solver} failed{where}: {status}")


class CheckFailed(VimcertError):
    """A computed negative answer: a certificate fails, a step is refuted (exit code 1).

    Also a check the report runs on its shipped inputs (a design that does not certify):
    the report shows that section as not available and exits 1 naming it.
    """

    exit_code = 1


class InfeasibleDesign(CheckFailed):
    """No gains satisfy the requested condition under the user's floors.

    Parameters
    ----------
    binding
        Which constraint binds.
    suggestion
        A computed change that would make the request feasible.
    """

    def __init__(self, binding: str, suggestion: str) -> None:
        self.binding = binding
        self.suggestion = suggestion
        super().__init__(f"infeasible: {binding}; {suggestion}")


class JointNotFound(InputError):
    """A joint name (``--lock``, ``--joints``) the robot does not have.

    Parameters
    ----------
    name
        The name the user gave.
    joints
        The robot's joint names.
    """

    def __init__(self, name: str, joints: Iterable[str]) -> None:
        self.name = name
        self.joints = list(joints)
        super().__init__(f"no joint named {name!r}; the joints are: {', '.join(self.joints)}")


class NonPhysicalModel(InputError):
    """A robot model no physical robot has: negative mass, indefinite inertia, zero axis...

    Parameters
    ----------
    source
        Where the model came from.
    element
        The offending element (``"link 'arm'"``, ``"joint 'j2'"``).
    reason
        What is wrong with it.
    """

    def __init__(self, source: str, element: str, reason: str) -> None:
        self.source = source
        self.element = element
        self.reason = reason
        super().__init__(f"{source}: {element}: {reason}")


class ModelTooLarge(InputError):
    """A robot whose symbolic dynamics would cost more than vimcert builds.

    Parameters
    ----------
    source
        Where the model came from.
    reason
        Which limit it exceeds, and what to do.
    """

    def __init__(self, source: str, reason: str) -> None:
        self.source = source
        self.reason = reason
        super().__init__(f"{source}: {reason}")


class FrameNotFound(InputError):
    """A frame name (``--frame``) the robot model does not have.

    Parameters
    ----------
    name
        The name the user gave.
    frames
        The model's frame names (the list is shortened in the message when long).
    """

    def __init__(self, name: str, frames: Iterable[str]) -> None:
        self.name = name
        self.frames = [f for f in frames if f != "universe"]
        shown = self.frames if len(self.frames) <= 40 else [*self.frames[:40], "..."]
        super().__init__(f"no frame named {name!r}; the frames are: {', '.join(shown)}")
