"""Gains files: the YAML a design writes and ``vimcert verify`` reads, with strict validation.

Schema (keys other than these are rejected; matrices are lists of rows)::

    robot: planar2            # a built-in name, or
    urdf: arm.urdf            # a URDF path (relative to the gains file)
    workspace:                # optional; the robot's defaults otherwise
      q_min: [-3.14, -3.14]
      q_max: [3.14, 3.14]
      vmax: [2.0, 2.0]
    condition: paper-eq37     # or a list; verify checks these unless told otherwise
    alpha: 0.75               # 0 < alpha < 1 (paper conditions)
    eps: 0.4                  # > 0 (iss)
    mu: 0.0                   # Kdot <= 2 mu K
    margin: 0.01              # iss margin c; iss-weighted: the rate kappa [1/s]
    theta: 30.0               # iss-weighted: disturbance damping theta [N m s/rad]
    q_d: [0, 0]               # set point for the iss region guarantees (default: box centre)
    K0: [[180, 0], [0, 120]]
    D: [[20, 0], [0, 20]]
    K_lo: ...                 # optional stiffness envelope (K_lo <= K0 <= K_hi)
    K_hi: ...
    selection:                # only for a reduced chain (--lock/--joints); see design/chain.py
      robot: ur5
      source: builtin:ur5
      joints: [joint1, joint2, joint3, joint4, joint5]
      locked: {joint6: 0.5}

A design adds the report keys ``status``, ``certified``, ``iterations``, ``margins``,
``solvers``, ``iss``, ``alpha_table``, ``notes``, ``work``, ``units`` and
``vimcert_version``; they are kept but never trusted by verify (``work.check_boxes`` and
``design.tol`` are read only as a request for how much work verify's checks do).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from vimcert.conditions import CONDITION_NAMES, Gains
from vimcert.conditions.linalg import exact_pd
from vimcert.design.chain import ChainRecord
from vimcert.errors import GainsError
from vimcert.inputs import gain_matrix, load_document, number_vector
from vimcert.inputs.numeric import (
    ALPHA,
    EPS,
    JOINT_POSITION,
    JOINT_SPEED,
    MARGIN,
    RATE,
    REAL,
    check_number,
)
from vimcert.io import atomic_write_text, dumps_json, to_jsonable

__all__ = ["GainsFile", "gains_from_dict", "load_gains", "save_gains"]

_INPUT_KEYS = {
    "robot",
    "urdf",
    "workspace",
    "condition",
    "alpha",
    "eps",
    "mu",
    "margin",
    "q_d",
    "K0",
    "D",
    "K_lo",
    "K_hi",
    "theta",
    "selection",
}
_REPORT_KEYS = {
    "status",
    "certified",
    "iterations",
    "margins",
    "solvers",
    "iss",
    "alpha_table",
    "eps_table",
    "notes",
    "vimcert_version",
    "objective",
    "structure",
    "design",
    "region",
    "assumptions",
    "tradeoff",
    "requirement",
    "wrench",
    "findings",
    "degenerate",
    "work",
    "history",
    "wall_s",
    "units",
}


@dataclass(frozen=True)
class GainsFile:
    """A validated gains file.

    Attributes
    ----------
    robot, urdf
        The robot: a built-in name or a URDF path (exactly one is set).
    workspace
        ``{"q_min", "q_max", "vmax"}`` overrides (any may be missing).
    conditions
        The conditions the file claims.
    gains
        The gains.
    q_d
        Set point for the iss region guarantees, or None (box centre).
    report
        The design's report keys, as read.
    selection
        The reduced chain the gains are for (``--lock``/``--joints``), or None for the
        whole robot.
    """

    robot: str | None
    urdf: str | None
    workspace: dict[str, Any]
    conditions: tuple[str, ...]
    gains: Gains
    q_d: list[float] | None = None
    report: dict[str, Any] = field(default_factory=dict)
    selection: ChainRecord | None = None

    def to_dict(self) -> dict[str, Any]:
        """The file's content (input keys first, then the report)."""
        out: dict[str, Any] = {}
        if self.robot is not None:
            out["robot"] = self.robot
        if self.urdf is not None:
            out["urdf"] = self.urdf
        if self.workspace:
            out["workspace"] = self.workspace
        out["condition"] = (
            self.conditions[0] if len(self.conditions) == 1 else list(self.conditions)
        )
        out.update(self.gains.to_dict())
        if self.q_d is not None:
            out["q_d"] = self.q_d
        if self.selection is not None:
            out["selection"] = self.selection.to_dict()
        out.update(self.report)
        return to_jsonable(out)


def _matrix(data: dict[str, Any], key: str, n: int | None) -> np.ndarray:
    # shape, entries, symmetry and the physical eigenvalue range (vimcert.inputs), then the
    # rigorous positive-definiteness check the certificates rely on
    m = gain_matrix(data[key], key, n, error=GainsError)
    if not exact_pd(m):
        raise GainsError(
            f"{key}: not positive definite (smallest eigenvalue {np.linalg.eigvalsh(m)[0]:.6g})"
        )
    return m


def _scalar(data: dict[str, Any], key: str, default: float | None) -> float | None:
    if data.get(key) is None:
        return default
    return check_number(data[key], key, REAL, error=GainsError)


def gains_from_dict(data: Any, *, n: int | None = None, base: Path | None = None) -> GainsFile:
    """Validate a parsed gains document.

    Parameters
    ----------
    data
        The parsed YAML/JSON.
    n
        The robot's joint count, when already known (checked against every matrix).
    base
        Directory that relative URDF paths are taken from.

    Raises
    ------
    GainsError
        A one-line description of the first problem found.
    """
    if not isinstance(data, dict):
        raise GainsError("a gains file must be a mapping of keys (robot, K0, D, ...)")
    unknown = sorted(str(k) for k in set(data) - _INPUT_KEYS - _REPORT_KEYS)
    if unknown:
        raise GainsError(
            f"unknown key {unknown[0]!r}; known keys: {', '.join(sorted(_INPUT_KEYS))}"
        )
    from vimcert.design.gains_schema import check_blocks

    check_blocks(data)  # a misspelt requirement key would weaken what verify judges
    robot, urdf = _robot_source(data, base)
    for key in ("K0", "D"):
        if key not in data:
            raise GainsError(f"missing '{key}'")
    selection = None
    if data.get("selection") is not None:
        selection = ChainRecord.from_dict(data["selection"])
        n = len(selection.joints)  # the reduced chain: one row per free joint
    K0, D, K_lo, K_hi = _gain_matrices(data, n)
    n = K0.shape[0]
    alpha, eps, mu, margin = _gain_scalars(data)
    conditions = _condition_names(data)
    ws = _workspace(data, n)
    q_d = data.get("q_d")
    if q_d is not None:
        q_d = number_vector(q_d, "q_d", n, JOINT_POSITION, error=GainsError)
    report = {k: data[k] for k in data if k in _REPORT_KEYS}
    theta = _scalar(data, "theta", None)
    if theta is not None and theta < 0.0:
        raise GainsError(f"theta: {theta:g} must be >= 0 (iss-weighted disturbance damping)")
    gains = Gains(
        K0=K0, D=D, alpha=alpha, eps=eps, mu=mu, margin=margin, K_lo=K_lo, K_hi=K_hi, theta=theta
    )
    return GainsFile(
        robot=robot,
        urdf=urdf,
        workspace=ws,
        conditions=conditions,
        gains=gains,
        q_d=q_d,
        report=report,
        selection=selection,
    )


def _robot_source(data: dict[str, Any], base: Path | None) -> tuple[str | None, str | None]:
    """The ``robot`` name or the ``urdf`` path (relative ones taken from ``base``)."""
    robot, urdf = data.get("robot"), data.get("urdf")
    if robot is None and urdf is None:
        raise GainsError("missing 'robot' (a built-in name) or 'urdf' (a path)")
    if robot is not None and urdf is not None:
        raise GainsError("give either 'robot' or 'urdf', not both")
    if robot is not None and not isinstance(robot, str):
        raise GainsError(f"robot: {robot!r} is not a name")
    if urdf is not None:
        if not isinstance(urdf, str):
            raise GainsError(f"urdf: {urdf!r} is not a path")
        if base is not None and not os.path.isabs(urdf):
            urdf = str(base / urdf)
    return robot, urdf


def _gain_matrices(
    data: dict[str, Any], n: int | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """``K0``, ``D`` and the stiffness envelope ``K_lo``/``K_hi``, with ``K0`` inside it."""
    K0 = _matrix(data, "K0", n)
    n = K0.shape[0]
    D = _matrix(data, "D", n)
    K_lo = _matrix(data, "K_lo", n) if data.get("K_lo") is not None else None
    K_hi = _matrix(data, "K_hi", n) if data.get("K_hi") is not None else None
    if K_lo is not None and not exact_pd(K0 - K_lo + 1e-12 * np.abs(K0).max() * np.eye(n)):
        raise GainsError("K0 is not inside the envelope: K0 - K_lo is not positive semidefinite")
    if K_hi is not None and not exact_pd(K_hi - K0 + 1e-12 * np.abs(K0).max() * np.eye(n)):
        raise GainsError("K0 is not inside the envelope: K_hi - K0 is not positive semidefinite")
    return K0, D, K_lo, K_hi


def _gain_scalars(data: dict[str, Any]) -> tuple[float | None, float | None, float, float]:
    """``alpha``, ``eps``, ``mu`` and ``margin``, each inside its command-line option's range."""
    alpha = _scalar(data, "alpha", None)
    if alpha is not None and not 0.0 < alpha < 1.0:
        raise GainsError(f"alpha: {alpha:g} is outside (0, 1)")
    eps = _scalar(data, "eps", None)
    if eps is not None and eps <= 0.0:
        raise GainsError(f"eps: {eps:g} must be > 0")
    mu = _scalar(data, "mu", None) or 0.0
    if mu < 0.0:
        raise GainsError(f"mu: {mu:g} must be >= 0 (Kdot <= 2 mu K)")
    margin = _scalar(data, "margin", None) or 0.0
    if margin < 0.0:
        raise GainsError(f"margin: {margin:g} must be >= 0")
    # the same ranges as the command-line options (no denormal margins, no alpha of 1e-300)
    for key, value, rng in (("alpha", alpha, ALPHA), ("eps", eps, EPS), ("mu", mu, RATE)):
        if value is not None:
            check_number(value, key, rng, error=GainsError)
    check_number(margin, "margin", MARGIN, error=GainsError)
    return alpha, eps, mu, margin


def _condition_names(data: dict[str, Any]) -> tuple[str, ...]:
    """The ``condition`` key: one known name or a list of them."""
    cond = data.get("condition", [])
    if not isinstance(cond, str | list) or not all(isinstance(c, str) for c in cond or []):
        raise GainsError(f"condition: {cond!r} is not a condition name or a list of names")
    conditions = tuple([cond] if isinstance(cond, str) else list(cond or []))
    for c in conditions:
        if c not in CONDITION_NAMES:
            raise GainsError(
                f"condition: unknown {c!r}; conditions are: {', '.join(CONDITION_NAMES)}"
            )
    return conditions


def _workspace(data: dict[str, Any], n: int | None) -> dict[str, Any]:
    """The ``workspace`` block: joint box, speed bound and joint names, each of length ``n``."""
    ws = data.get("workspace") or {}
    if not isinstance(ws, dict) or set(ws) - {"q_min", "q_max", "vmax", "v_max", "joint_names"}:
        raise GainsError("workspace: give a mapping with q_min, q_max, vmax")
    if "v_max" in ws and "vmax" not in ws:
        ws = {**ws, "vmax": ws["v_max"]}
    names = ws.get("joint_names")
    if names is not None and (
        not isinstance(names, list)
        or not all(isinstance(name, str) for name in names)
        or (n is not None and len(names) != n)
    ):
        raise GainsError(f"workspace.joint_names: {names!r} is not a list of {n or 'the'} names")
    ws = {
        k: number_vector(ws[k], f"workspace.{k}", n, rng, scalar_ok=True, error=GainsError)
        for k, rng in (("q_min", JOINT_POSITION), ("q_max", JOINT_POSITION), ("vmax", JOINT_SPEED))
        if k in ws
    }
    if names is not None:  # compared with the robot's joints when it is loaded
        ws["joint_names"] = list(names)
    return ws


def load_gains(path: str | os.PathLike[str], *, n: int | None = None) -> GainsFile:
    """Read and validate a gains file (YAML or JSON).

    Examples
    --------
    >>> from pathlib import Path
    >>> f = load_gains(Path(__file__).parents[2] / "examples" / "park-choi-2link.yaml")
    >>> f.robot, f.gains.alpha
    ('planar2', 0.75)
    """
    p = Path(path)
    data = load_document(p, "gains file", error=GainsError)  # size, type, UTF-8, YAML budget
    if n is None:  # check the matrices against the robot's joints before any exact algebra
        n = _builtin_dof(data)
    return gains_from_dict(data, n=n, base=p.parent)


def _builtin_dof(data: Any) -> int | None:
    """The joint count of the built-in robot a gains document names, else None (cheap)."""
    if not isinstance(data, dict) or data.get("urdf") is not None:
        return None
    if data.get("selection") is not None:  # a reduced chain: K0 has one row per free joint
        return None
    name = data.get("robot")
    from vimcert.robot.builtins import BUILTINS, make_builtin

    if not isinstance(name, str) or (name not in BUILTINS and name != "planar2"):
        return None
    return int(make_builtin(name).n)


def save_gains(
    path: str | os.PathLike[str], content: dict[str, Any], *, as_json: bool = False
) -> Path:
    """Write a gains document atomically, as YAML (default) or JSON."""
    doc = to_jsonable(content)
    text = (
        dumps_json(doc) + "\n"
        if as_json
        else yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=100)
    )
    return atomic_write_text(path, text)
