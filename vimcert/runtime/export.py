"""Certified gains as a controller's configuration: ROS 2 parameters, JSON, a C header.

Every format carries the same content (:mod:`vimcert.runtime.assumptions`): the gains
(``K0``, ``D``), the envelope, the rate bound, the joint and speed box, for ``iss`` the
region and the disturbance bound the design recorded, the units, and the SHA-256 of the
gains file, so a controller can refuse a configuration that does not match the certified
file. ``docs/export.md`` documents the schema (version :data:`SCHEMA_VERSION`).
Matrices are row-major: nested lists in JSON, flat arrays in ROS 2 parameters (which have
no nested arrays) and in C.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import yaml

from vimcert.io import dumps_json, to_jsonable
from vimcert.runtime.assumptions import ASSUMPTION_UNITS, Assumptions
from vimcert.runtime.filter import REQUEST_BOUND_FACTOR, envelope_factor

__all__ = ["FORMATS", "SCHEMA", "SCHEMA_VERSION", "export_document", "render"]

#: The formats ``vimcert export --format`` writes.
FORMATS = ("ros2-control", "json", "c")
#: Name and version of the JSON schema (``docs/export.md``); the version changes with it.
SCHEMA = "vimcert-controller-export"
SCHEMA_VERSION = 1


def export_document(a: Assumptions) -> dict[str, Any]:
    """The JSON export (schema :data:`SCHEMA`, version :data:`SCHEMA_VERSION`)."""
    Ls, Lp = envelope_factor(a.K_lo, a.K_hi)
    return to_jsonable(
        {
            "schema": SCHEMA,
            "version": SCHEMA_VERSION,
            "robot": a.robot,
            "joint_names": list(a.joint_names),
            "conditions": list(a.conditions),
            "gains": {"K0": a.K0, "D": a.D},
            "assumptions": {
                "joint_box": {"q_min": a.q_min, "q_max": a.q_max},
                "speed_box": {"vmax": a.vmax},
                "stiffness_envelope": {"K_lo": a.K_lo, "K_hi": a.K_hi, "symmetric": True},
                "stiffness_rate": {"mu": a.mu, "meaning": "Kdot <= 2 mu K (Loewner order)"},
                "constants": {"eps": a.eps, "alpha": a.alpha, "margin": a.margin},
                "iss_region": None
                if a.iss_radius is None
                else {
                    "q_d": a.q_d,
                    "radius": a.iss_radius,
                    "meaning": "|x| <= radius, x = (q - q_d, qdot), lies in both boxes",
                },
                "disturbance": {
                    "d_max": a.recorded.get("d_max"),
                    "x0_max": a.recorded.get("x0_max"),
                    "gamma": a.recorded.get("gamma"),
                    "provenance": "recorded by the design in the gains file; vimcert verify "
                    "re-proves it"
                    if a.recorded
                    else "not recorded (no iss design in the file)",
                },
            },
            "filter": {
                "envelope_factor_L": Ls,
                "envelope_factor_pinv": Lp,
                "request_bound": REQUEST_BOUND_FACTOR * float(np.abs(a.K_hi).max()),
                "meaning": "K_hi - K_lo = L L^T; vimcert.runtime.csource's vimcert_rt_step",
            },
            "units": dict(ASSUMPTION_UNITS),
            "source": {"gains_file": a.source, "sha256": a.sha256},
        }
    )


def _flat(m: np.ndarray) -> list[float]:
    return [float(v) for v in np.asarray(m, dtype=float).ravel()]


def _ros2(a: Assumptions) -> str:
    doc = export_document(a)
    asm = doc["assumptions"]
    params: dict[str, Any] = {
        "joints": list(a.joint_names),
        "stiffness": _flat(a.K0),
        "damping": _flat(a.D),
        "stiffness_min": _flat(a.K_lo),
        "stiffness_max": _flat(a.K_hi),
        "stiffness_rate_mu": float(a.mu),
        "joint_position_min": _flat(a.q_min),
        "joint_position_max": _flat(a.q_max),
        "joint_velocity_max": _flat(a.vmax),
        "vimcert": {
            "schema": SCHEMA,
            "version": SCHEMA_VERSION,
            "source_sha256": a.sha256,
            "source_file": a.source,
            "conditions": list(a.conditions),
            "matrix_layout": "row-major, n x n",
        },
    }
    if a.iss_radius is not None:
        params["vimcert"]["iss_setpoint"] = _flat(np.asarray(a.q_d))
        params["vimcert"]["iss_radius"] = float(a.iss_radius)
    for key in ("d_max", "x0_max", "gamma"):
        value = asm["disturbance"][key]
        if value is not None:
            params["vimcert"][f"recorded_{key}"] = float(value)
    header = [
        f"# vimcert export (schema {SCHEMA} v{SCHEMA_VERSION}) of {a.source}",
        f"# sha256 of the gains file: {a.sha256}",
        "# A joint impedance controller's parameters: tau = ... - D qdot - K(t) (q - q_d).",
        "# Keep K(t) symmetric, stiffness_min <= K <= stiffness_max (Loewner order) and",
        "# Kdot <= 2 stiffness_rate_mu K (vimcert.runtime.SafeStiffness does, every cycle);",
        "# the certificate covers joint_position_min..max and |qdot| <= joint_velocity_max.",
        "# Units: " + "; ".join(f"{k}: {v}" for k, v in ASSUMPTION_UNITS.items()),
    ]
    body = yaml.safe_dump(
        {"vimcert_impedance_controller": {"ros__parameters": params}},
        sort_keys=False,
        default_flow_style=None,
        width=100,
    )
    return "\n".join(header) + "\n" + body


def _c_double(v: float) -> str:
    if not math.isfinite(v):  # the validated inputs are finite; never emit an invalid literal
        raise ValueError(f"non-finite constant {v!r}")
    return repr(float(v))


def _c_array(name: str, values: list[float], comment: str) -> str:
    body = ", ".join(_c_double(v) for v in values)
    return f"/* {comment} */\nstatic const double {name}[{len(values)}] = {{{body}}};\n"


def _c(a: Assumptions) -> str:
    Ls, Lp = envelope_factor(a.K_lo, a.K_hi)
    guard = "VIMCERT_GAINS_H"
    parts = [
        f"/* vimcert export (schema {SCHEMA} v{SCHEMA_VERSION}) of {a.source}.\n"
        f"   sha256 of the gains file: {a.sha256}\n"
        "   Matrices are row-major n x n. Feed them to vimcert_rt_step (the filter source is\n"
        "   vimcert.runtime.csource.FILTER_C) every control cycle. */\n",
        f"#ifndef {guard}\n#define {guard}\n\n",
        f'#define VIMCERT_GAINS_SHA256 "{a.sha256}"\n',
        f"#define VIMCERT_N {a.n}\n",
        f"#define VIMCERT_MU {_c_double(a.mu)} /* 1/s: Kdot <= 2 mu K */\n",
        f"#define VIMCERT_REQUEST_BOUND "
        f"{_c_double(REQUEST_BOUND_FACTOR * float(np.abs(a.K_hi).max()))} /* N m/rad */\n",
    ]
    if a.iss_radius is not None:
        parts.append(f"#define VIMCERT_ISS_RADIUS {_c_double(a.iss_radius)} /* rad, rad/s */\n")
    for key, unit in (("d_max", "N m, recorded"), ("x0_max", "rad, rad/s, recorded")):
        if key in a.recorded:
            parts.append(
                f"#define VIMCERT_{key.upper()} {_c_double(a.recorded[key])} /* {unit} */\n"
            )
    parts.append("\n")
    parts.append(_c_array("vimcert_K0", _flat(a.K0), "initial stiffness, N m/rad"))
    parts.append(_c_array("vimcert_D", _flat(a.D), "damping, N m s/rad"))
    parts.append(_c_array("vimcert_K_lo", _flat(a.K_lo), "stiffness envelope, lower, N m/rad"))
    parts.append(_c_array("vimcert_K_hi", _flat(a.K_hi), "stiffness envelope, upper, N m/rad"))
    parts.append(_c_array("vimcert_Ls", _flat(Ls), "K_hi - K_lo = Ls Ls^T, sqrt(N m/rad)"))
    parts.append(_c_array("vimcert_Lp", _flat(Lp), "pseudo-inverse of Ls"))
    parts.append(_c_array("vimcert_q_min", _flat(a.q_min), "joint box, lower, rad"))
    parts.append(_c_array("vimcert_q_max", _flat(a.q_max), "joint box, upper, rad"))
    parts.append(_c_array("vimcert_vmax", _flat(a.vmax), "speed box |qdot_i| <= vmax_i, rad/s"))
    if a.q_d is not None:
        parts.append(_c_array("vimcert_q_d", _flat(a.q_d), "iss set point, rad"))
    parts.append(f"\n#endif /* {guard} */\n")
    return "".join(parts)


def render(a: Assumptions, fmt: str) -> str:
    """The text of the export in format ``fmt`` (one of :data:`FORMATS`).

    Examples
    --------
    >>> from pathlib import Path
    >>> from vimcert.runtime.assumptions import read_assumptions
    >>> a = read_assumptions(Path(__file__).parents[2] / "examples" / "park-choi-2link.yaml")
    >>> "static const double vimcert_K_hi[4]" in render(a, "c")
    True
    """
    if fmt == "json":
        return dumps_json(export_document(a)) + "\n"
    if fmt == "ros2-control":
        return _ros2(a)
    if fmt == "c":
        return _c(a)
    raise ValueError(f"unknown format {fmt!r}")
