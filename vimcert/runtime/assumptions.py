"""What a certificate assumes, read from a gains file: the numbers a controller must keep.

One place builds them, for the run-time monitor and for every export format:

* the joint box ``q_min <= q <= q_max`` [rad] and the speed box ``|qdot_i| <= vmax_i``
  [rad/s] (the file's workspace, else the robot's defaults, validated by
  :class:`vimcert.robot.Workspace`);
* the stiffness envelope ``K_lo <= K <= K_hi`` [N m/rad], ``K`` symmetric, and the rate
  ``Kdot <= 2 mu K`` [1/s];
* for ``iss``: the set point ``q_d`` and the radius ``R`` of the ball ``|x| <= R``,
  ``x = (q - q_d, qdot)``, inside both boxes (``docs/certificate.md`` section 5), computed
  here from the boxes; the disturbance bound ``d_max`` [N m], the initial-error radius
  ``x0_max`` and the gain ``gamma`` as the file's design recorded them (for ``iss``, and
  for ``iss-weighted`` from its ``region``). Those three are
  report keys a gains file carries but does not prove (``vimcert verify`` re-proves them);
  they are checked here to be finite and positive and marked ``recorded``.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vimcert.design.gainsfile import GainsFile, load_gains
from vimcert.errors import GainsError
from vimcert.io import to_jsonable

__all__ = ["ASSUMPTION_UNITS", "Assumptions", "assumptions_of", "read_assumptions"]

#: Units of every assumption (prismatic joints: m, m/s, N/m, N s/m, N in place of these).
ASSUMPTION_UNITS = {
    "q_min, q_max, q_d": "rad",
    "vmax": "rad/s",
    "K0, K_lo, K_hi": "N m/rad",
    "D": "N m s/rad",
    "mu, eps": "1/s",
    "iss_radius, x0_max": "rad, rad/s (|x|, x = (q - q_d, qdot))",
    "d_max": "N m (|d|, joint torque)",
    "gamma": "(rad, rad/s) per N m",
}


@dataclass(frozen=True)
class Assumptions:
    """The certificate's assumptions (module docstring).

    Attributes
    ----------
    robot
        The robot's name.
    joint_names
        The joints, in the order of every vector and matrix.
    conditions
        The conditions the file claims.
    q_min, q_max, vmax
        The joint and speed box.
    K0, K_lo, K_hi, D
        Initial stiffness, envelope and damping.
    mu, eps, alpha, margin
        The rate bound and the condition's constants (None when not used).
    q_d, iss_radius
        Set point and the radius of the region ball (``iss`` only, else None).
    recorded
        ``d_max``, ``x0_max``, ``gamma`` as recorded by the design (unproved here), or {}.
    sha256
        SHA-256 of the gains file's bytes.
    source
        The gains file's name (characters other than letters, digits and ``._+-`` replaced
        by ``_``: it is written into comments of the exports).
    """

    robot: str
    joint_names: tuple[str, ...]
    conditions: tuple[str, ...]
    q_min: np.ndarray
    q_max: np.ndarray
    vmax: np.ndarray
    K0: np.ndarray
    K_lo: np.ndarray
    K_hi: np.ndarray
    D: np.ndarray
    mu: float
    eps: float | None
    alpha: float | None
    margin: float
    q_d: np.ndarray | None
    iss_radius: float | None
    recorded: dict[str, float]
    sha256: str
    source: str

    @property
    def n(self) -> int:
        """Joints."""
        return int(self.K0.shape[0])

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form, with units."""
        return to_jsonable(
            {
                "robot": self.robot,
                "joint_names": list(self.joint_names),
                "conditions": list(self.conditions),
                "joint_box": {"q_min": self.q_min, "q_max": self.q_max},
                "speed_box": {"vmax": self.vmax},
                "stiffness": {
                    "K0": self.K0,
                    "K_lo": self.K_lo,
                    "K_hi": self.K_hi,
                    "symmetric": True,
                },
                "rate": {"mu": self.mu, "bound": "Kdot <= 2 mu K (Loewner order)"},
                "damping": {"D": self.D},
                "constants": {"eps": self.eps, "alpha": self.alpha, "margin": self.margin},
                "iss_region": None
                if self.iss_radius is None
                else {
                    "q_d": self.q_d,
                    "radius": self.iss_radius,
                    "recorded_by_design": dict(self.recorded),
                },
                "units": dict(ASSUMPTION_UNITS),
                "source": {"file": self.source, "sha256": self.sha256},
            }
        )


def _recorded(report: dict[str, Any], conditions: tuple[str, ...]) -> dict[str, float]:
    """``d_max``, ``x0_max``, ``gamma`` from the design's ``iss`` (``iss``) or ``region``
    (``iss-weighted``) report key, checked to be finite and positive."""
    where = "iss" if "iss" in conditions else "region" if "iss-weighted" in conditions else None
    block = report.get(where) if where is not None else None
    out: dict[str, float] = {}
    if not isinstance(block, dict):
        return out
    for key in ("d_max", "x0_max", "gamma"):
        value = block.get(key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            continue
        if not (math.isfinite(float(value)) and float(value) > 0.0):
            raise GainsError(f"{where}.{key}: {value!r} is not a finite positive number")
        out[key] = float(value)
    return out


def read_assumptions(path: str | os.PathLike[str]) -> Assumptions:
    """Load a gains file (validated, never executed) and collect its assumptions.

    Raises
    ------
    GainsError, InputError
        A one-line description of what is wrong with the file or its robot.

    Examples
    --------
    >>> from pathlib import Path
    >>> a = read_assumptions(Path(__file__).parents[2] / "examples" / "park-choi-2link.yaml")
    >>> a.robot, a.vmax.tolist(), a.mu, len(a.sha256)
    ('planar2-tips', [2.0, 2.0], 0.0, 64)
    """
    p = Path(path)
    gf = load_gains(p)
    try:
        digest = hashlib.sha256(p.read_bytes()).hexdigest()
    except OSError as exc:  # load_gains read it a moment ago
        raise GainsError(f"{p}: cannot be read ({exc.strerror})") from exc
    # the name goes into comments of generated YAML and C: only characters that cannot end
    # or escape a comment
    safe = re.sub(r"[^A-Za-z0-9._+-]", "_", p.name)
    return assumptions_of(gf, digest, safe)


def assumptions_of(gf: GainsFile, sha256: str, source: str) -> Assumptions:
    """The assumptions of a loaded gains file (see :func:`read_assumptions`)."""
    from vimcert.robot import Workspace, load_robot

    record = gf.selection
    robot = load_robot(gf.robot, gf.urdf, select=None if record is None else record.selection())
    if record is not None:
        record.check(robot)
    ws = Workspace.from_robot(
        robot,
        q_min=gf.workspace.get("q_min"),
        q_max=gf.workspace.get("q_max"),
        vmax=gf.workspace.get("vmax"),
    )
    g = gf.gains
    q_min, q_max, vmax = (np.asarray(v, dtype=float) for v in (ws.q_min, ws.q_max, ws.v_max))
    q_d = radius = None
    if "iss" in gf.conditions:
        q_d = np.asarray(gf.q_d, dtype=float) if gf.q_d is not None else 0.5 * (q_min + q_max)
        if np.any(q_d < q_min) or np.any(q_d > q_max):
            raise GainsError(f"q_d {q_d.tolist()} is outside the joint box")
        radius = float(min(vmax.min(), (q_max - q_d).min(), (q_d - q_min).min()))
    return Assumptions(
        robot=robot.name,
        joint_names=tuple(robot.joint_names),
        conditions=gf.conditions,
        q_min=q_min,
        q_max=q_max,
        vmax=vmax,
        K0=g.K0,
        K_lo=np.asarray(g.k_lo, dtype=float),
        K_hi=np.asarray(g.k_hi, dtype=float),
        D=g.D,
        mu=float(g.mu),
        eps=g.eps,
        alpha=g.alpha,
        margin=float(g.margin),
        q_d=q_d,
        iss_radius=radius,
        recorded=_recorded(gf.report, gf.conditions),
        sha256=sha256,
        source=source,
    )
