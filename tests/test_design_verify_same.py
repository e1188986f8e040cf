"""design -> save -> verify gives the design's verdict and numbers again; a tampered file does not.

Both commands end in the same certified check (:func:`vimcert.design.check.certified_check`)
on the same number of boxes, so the saved gains verify with the same certified margins, worst
state and work, on planar2 and on a generated 3-DoF URDF, for a certified design and for one
its box budget stopped. The file's own claims (``certified``, ``margins``, ``work``) are never
evidence: weakened gains are refused whatever the file says, and the Pinocchio oracle
(``P`` and ``Q`` of docs/certificate.md from ``H`` and ``dH/dq`` by RNEA, at sampled states)
confirms that what verify refuses is violated and that what it certifies is not beaten.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import run_inproc
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.random_urdf import mass_matrix_and_derivatives, random_urdf
from vimcert.robot import load_robot

#: A 3-DoF generated URDF (continuous joints) whose iss design certifies in a few seconds.
SEED_3DOF = 7

PLANAR_ISS = (
    "--robot",
    "planar2",
    "--condition",
    "iss",
    "--k-min",
    "180,120",
    "--objective",
    "damping-only",
    "--margin",
    "0.01",
)


def _design(capsys: pytest.CaptureFixture[str], out: Path, *args: str) -> tuple[int, Any]:
    res = run_inproc(capsys, "design", *args, "-o", str(out), "--json")
    return res.code, json.loads(res.stdout)


def _verify(capsys: pytest.CaptureFixture[str], path: Path, *args: str) -> tuple[int, Any]:
    res = run_inproc(capsys, "verify", str(path), "--no-bisect", "--json", *args)
    return res.code, json.loads(res.stdout)


def _same(design_margin: dict[str, Any], check: dict[str, Any]) -> None:
    """Every number of the design's certificate again in verify's (but the wall time)."""
    for key in ("holds", "certified", "margin_lower", "required", "worst_state", "worst_margin"):
        assert check[key] == design_margin[key], key
    assert check["method"] == design_margin["method"]
    strip = lambda d: {k: v for k, v in d.items() if k != "elapsed_s"}  # noqa: E731
    assert strip(check["detail"]) == strip(design_margin["detail"])


def _assert_reproduced(d_code: int, design: dict[str, Any], v_code: int, ver: dict[str, Any]):
    assert ver["ok"] is design["certified"]
    assert v_code == d_code
    by_name = {c["condition"]: c for c in ver["checks"]}
    assert set(by_name) == set(design["margins"])  # the companions too (paper-eq12)
    for name, margin in design["margins"].items():
        _same(margin, by_name[name])
    assert ver["check"]["boxes"] == design["work"]["check_boxes"]
    # the region, ISS gain and decay rate with their units: the same numbers
    stated = design.get("iss") or design.get("region")
    assert by_name[design["condition"]].get("region") == (stated if design["certified"] else None)


def test_planar2_iss_design_verifies_with_the_same_numbers(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "g.yaml"
    d_code, design = _design(capsys, out, *PLANAR_ISS)
    assert d_code == 0 and design["certified"]
    v_code, ver = _verify(capsys, out)
    _assert_reproduced(d_code, design, v_code, ver)
    assert ver["check"]["boxes_from"] == "file"
    # the flags give the same work: the default allowance and tol, stated explicitly
    v_code2, ver2 = _verify(
        capsys, out, "--check-boxes", str(design["work"]["check_boxes"]), "--tol", "1e-3"
    )
    assert ver2["check"]["boxes_from"] == "caller"
    _assert_reproduced(d_code, design, v_code2, ver2)


def test_planar2_paper_design_verifies_with_its_companion(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "g.yaml"
    d_code, design = _design(
        capsys, out, "--robot", "planar2", "--condition", "paper-eq34", "--alpha", "0.5"
    )
    assert d_code == 0 and set(design["margins"]) == {"paper-eq34", "paper-eq12"}
    v_code, ver = _verify(capsys, out)
    _assert_reproduced(d_code, design, v_code, ver)


@pytest.fixture(scope="module")
def planar_weighted(planar2_weighted_design: tuple[Path, int, Any]) -> tuple[Path, int, Any]:
    """The planar2 iss-weighted design of issue 11 (|d| <= 5 N m, |x(0)| <= 0.2), saved."""
    return planar2_weighted_design


def test_planar2_weighted_design_verifies_with_the_same_region(
    planar_weighted: tuple[Path, int, Any], capsys: pytest.CaptureFixture[str]
) -> None:
    out, d_code, design = planar_weighted
    assert d_code == 0 and design["certified"] and design["region"]["d_max"] >= 5.0
    v_code, ver = _verify(capsys, out)
    _assert_reproduced(d_code, design, v_code, ver)


def test_a_design_its_boxes_stopped_verifies_not_certified_alike(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # 600 boxes: the first check (on what is left, at most 600) fails, no second one fits
    out = tmp_path / "g.yaml"
    d_code, design = _design(capsys, out, *PLANAR_ISS, "--max-boxes", "600")
    assert d_code == 1 and design["status"] == "budget"
    assert design["work"]["check_boxes"] <= 600
    v_code, ver = _verify(capsys, out)
    _assert_reproduced(d_code, design, v_code, ver)
    # and rightly not certified: the first gains of the loop are violated (the oracle)
    assert _planar_oracle(yaml.safe_load(out.read_text())) < 0.01


def _urdf_3dof(tmp_path: Path) -> Path:
    path = tmp_path / "rand3.urdf"
    path.write_text(random_urdf(SEED_3DOF, 3).text)
    return path


def test_generated_3dof_paper_design_verifies_with_the_same_numbers(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    urdf = _urdf_3dof(tmp_path)
    out = tmp_path / "g.yaml"
    d_code, design = _design(
        capsys,
        out,
        "--urdf",
        str(urdf),
        "--vmax",
        "1",
        "--condition",
        "paper-eq34",
        "--alpha",
        "0.5",
        "--k-min",
        "50",
    )
    assert d_code == 0 and design["certified"] and len(design["K0"]) == 3
    v_code, ver = _verify(capsys, out)
    _assert_reproduced(d_code, design, v_code, ver)


@pytest.mark.slow  # about 11 s at load 5 on 2 cores (4000 boxes of a 3-DoF family)
def test_generated_3dof_iss_design_verifies_with_the_same_numbers(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    urdf = _urdf_3dof(tmp_path)
    out = tmp_path / "g.yaml"
    d_code, design = _design(
        capsys,
        out,
        "--urdf",
        str(urdf),
        "--vmax",
        "1",
        "--condition",
        "iss",
        "--k-min",
        "50",
        "--objective",
        "damping-only",
        "--check-boxes",
        "2000",
    )
    assert d_code == 0 and design["certified"] and design["work"]["check_boxes"] == 2000
    assert len(design["K0"]) == 3
    v_code, ver = _verify(capsys, out)
    _assert_reproduced(d_code, design, v_code, ver)
    model = pin.buildModelFromUrdf(str(urdf))
    names = tuple(model.names[j] for j in range(1, model.njoints))
    low = _oracle_min(model, names, yaml.safe_load(out.read_text()), np.random.default_rng(1))
    assert low >= ver["checks"][0]["margin_lower"] - 1e-9  # the certified side is not beaten


@pytest.mark.slow  # a few designs of generated arms, up to a minute each
@settings(
    max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    seed=st.integers(0, 400),
    condition=st.sampled_from(["iss", "paper-eq34", "iss-weighted"]),
    check_boxes=st.sampled_from([None, 500, 4000]),
)
def test_generated_designs_verify_with_the_same_numbers(
    tmp_path_factory: pytest.TempPathFactory,
    capsys: pytest.CaptureFixture[str],
    seed: int,
    condition: str,
    check_boxes: int | None,
) -> None:
    from hypothesis import assume

    folder = tmp_path_factory.mktemp("gen")
    urdf = folder / "arm.urdf"
    urdf.write_text(random_urdf(seed, 3).text)
    args = ["--urdf", str(urdf), "--vmax", "1", "--condition", condition, "--k-min", "50"]
    args += {"iss": ["--margin", "0.001"], "paper-eq34": ["--alpha", "0.5"]}.get(condition, [])
    args += ["--d-max", "0.1"] if condition == "iss-weighted" else []
    args += [] if check_boxes is None else ["--check-boxes", str(check_boxes)]
    out = folder / "g.yaml"
    res = run_inproc(capsys, "design", *args, "--budget", "120", "-o", str(out), "--json")
    assume(res.code in (0, 1) and out.exists())  # an infeasible request writes no gains
    design = json.loads(res.stdout)
    # verify restates a region, it does not judge the file's requirement (design does)
    assume("requirement" not in design["status"])
    v_code, ver = _verify(capsys, out)
    _assert_reproduced(res.code, design, v_code, ver)


# --- the independent oracle and the tampered files ------------------------------------


def _oracle_min(model: pin.Model, names: tuple[str, ...], doc: dict[str, Any], rng: Any) -> float:
    """Smallest sampled ``min(lambda_min P, lambda_min Q)`` over the file's region (Pinocchio).

    Constant stiffness (``mu = 0``, no envelope): ``P = [[K + eps D, eps H], [eps H, H]]``,
    ``Q = [[eps K, -eps/2 Hdot], [-eps/2 Hdot, D - eps H - Hdot/2]]`` (docs/certificate.md).
    """
    K, D, eps = np.array(doc["K0"]), np.array(doc["D"]), float(doc["eps"])
    ws = doc["workspace"]
    lo, hi, vmax = (np.asarray(ws[k], dtype=float) for k in ("q_min", "q_max", "vmax"))
    n = K.shape[0]
    best = np.inf
    for i in range(400):
        q = rng.uniform(lo, hi)
        # speeds at the box's vertices (where the affine Q is extreme) and inside it
        qd = vmax * (rng.choice([-1.0, 1.0], size=n) if i % 2 else rng.uniform(-1, 1, size=n))
        h, dh = mass_matrix_and_derivatives(model, names, q)
        hdot = np.einsum("i,ijk->jk", qd, dh)
        P = np.block([[K + eps * D, eps * h], [eps * h, h]])
        Q = np.block([[eps * K, -eps / 2 * hdot], [-eps / 2 * hdot, D - eps * h - hdot / 2]])
        low = min(np.linalg.eigvalsh(0.5 * (M + M.T))[0] for M in (P, Q))
        best = min(best, float(low))
    return best


@pytest.fixture(scope="module")
def planar_design(
    tmp_path_factory: pytest.TempPathFactory, planar2_iss_design: Any
) -> tuple[Path, dict[str, Any]]:
    """A certified planar2 iss design, saved (the API: a module fixture has no capsys)."""
    from vimcert.design import save_gains

    res = planar2_iss_design  # PLANAR_ISS through the API, designed once for the session
    path = tmp_path_factory.mktemp("design") / "g.yaml"
    save_gains(path, res.gains_document())
    return path, res.gains_document()


def _planar_oracle(doc: dict[str, Any], seed: int = 0) -> float:
    robot = load_robot("planar2")
    return _oracle_min(robot.model, robot.joint_names, doc, np.random.default_rng(seed))


def _tampered(path: Path, doc: dict[str, Any], d_scale: float) -> Path:
    """Weaker damping with every claim of the design kept (and a bigger one added)."""
    bad = json.loads(json.dumps(doc))
    bad["D"] = (d_scale * np.asarray(doc["D"])).tolist()
    bad["margins"]["iss"]["margin_lower"] = 1e3
    bad["certified"], bad["status"] = True, "certified"
    out = path.with_name(f"tampered-{d_scale:.6f}.yaml")
    out.write_text(yaml.safe_dump(bad))
    return out


def test_weakened_gains_are_refused_whatever_the_file_claims(
    planar_design: tuple[Path, dict[str, Any]], capsys: pytest.CaptureFixture[str]
) -> None:
    path, doc = planar_design
    bad = _tampered(path, doc, 0.1)
    assert _planar_oracle(yaml.safe_load(bad.read_text())) < 0.01  # truly violated
    code, ver = _verify(capsys, bad)
    assert code == 1 and ver["ok"] is False and ver["checks"][0]["certified"] is False
    # the true variant: the untampered file verifies, and its certified margin holds
    code, ver = _verify(capsys, path)
    assert code == 0 and ver["ok"]
    assert _planar_oracle(doc) >= ver["checks"][0]["margin_lower"] - 1e-9


def _agrees_with_the_oracle(
    planar_design: tuple[Path, dict[str, Any]],
    capsys: pytest.CaptureFixture[str],
    d_scale: float,
    seed: int,
) -> None:
    """verify on damping scaled by ``d_scale`` against the sampled Pinocchio oracle."""
    path, doc = planar_design
    bad = _tampered(path, doc, d_scale)
    sampled = _planar_oracle(yaml.safe_load(bad.read_text()), seed)
    code, ver = _verify(capsys, bad)
    check = ver["checks"][0]
    if check["certified"]:  # sound: no sampled state beats the certified side
        assert code == 0 and sampled >= check["margin_lower"] - 1e-9
    if sampled < 0.01:  # a sampled violation is never certified
        assert code == 1 and not check["certified"]


_SCALES = {"d_scale": st.floats(0.02, 1.5), "seed": st.integers(0, 100)}
_FIXTURES = [HealthCheck.function_scoped_fixture]


@settings(max_examples=4, deadline=None, suppress_health_check=_FIXTURES)
@given(**_SCALES)
def test_verify_agrees_with_the_oracle_on_rescaled_damping(
    planar_design: tuple[Path, dict[str, Any]],
    capsys: pytest.CaptureFixture[str],
    d_scale: float,
    seed: int,
) -> None:
    # the fixed true and false variants are test_weakened_gains_are_refused_whatever_...
    _agrees_with_the_oracle(planar_design, capsys, d_scale, seed)


@pytest.mark.slow  # the same property on more scales
@settings(max_examples=16, deadline=None, suppress_health_check=_FIXTURES)
@given(**_SCALES)
def test_verify_agrees_with_the_oracle_on_many_rescaled_dampings(
    planar_design: tuple[Path, dict[str, Any]],
    capsys: pytest.CaptureFixture[str],
    d_scale: float,
    seed: int,
) -> None:
    _agrees_with_the_oracle(planar_design, capsys, d_scale, seed)


@pytest.mark.parametrize(
    ("value", "message"),
    [("many", "is a string"), (0, "work.check_boxes"), (1.5, "work.check_boxes")],
)
def test_a_malformed_work_request_is_an_input_error(
    planar_design: tuple[Path, dict[str, Any]],
    capsys: pytest.CaptureFixture[str],
    value: Any,
    message: str,
) -> None:
    path, doc = planar_design
    bad = json.loads(json.dumps(doc))
    bad["work"]["check_boxes"] = value
    out = path.with_name("bad-work.yaml")
    out.write_text(yaml.safe_dump(bad))
    res = run_inproc(capsys, "verify", str(out), "--no-bisect")
    assert res.code == 2
    assert message in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_a_larger_work_request_changes_no_decided_verdict(
    planar_design: tuple[Path, dict[str, Any]], capsys: pytest.CaptureFixture[str]
) -> None:
    # the request only says how much work to do: a decided check ends where it ended
    path, doc = planar_design
    big = json.loads(json.dumps(doc))
    big["work"]["check_boxes"] = 10**6
    out = path.with_name("big-work.yaml")
    out.write_text(yaml.safe_dump(big))
    _, ver_big = _verify(capsys, out)
    _, ver = _verify(capsys, path)
    a, b = ver_big["checks"][0], ver["checks"][0]
    assert ver_big["check"]["boxes"] == 10**6 and a["certified"] and b["certified"]
    assert a["margin_lower"] == b["margin_lower"] and a["worst_state"] == b["worst_state"]


# --- what the engineer reads: every number with its unit and what it covers ------------


def test_design_and_verify_print_units_and_the_region_checked(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "g.yaml"
    design = " ".join(run_inproc(capsys, "design", *PLANAR_ISS, "-o", str(out)).stdout.split())
    ver = " ".join(run_inproc(capsys, "verify", str(out), "--no-bisect").stdout.split())
    doc = yaml.safe_load(out.read_text())
    for label in ("K0 [N m/rad]", "D [N m s/rad]", "eps [1/s]", "mu [1/s]", "decay rate [1/s]"):
        assert label in design, label
    # rich read "[rad, rad/s]" as a style tag and dropped it; both commands show it now
    assert "|x(0)| bound [rad, rad/s]" in design and "[rad, rad/s], gamma" in ver
    assert "ISS gain gamma [(rad, rad/s)/(N m)]" in design and "||d||_inf <" in ver
    # the region the certified margin covers: the file's joint box and speed box
    ws = doc["workspace"]
    box = f"[{ws['q_min'][0]:.4g}, {ws['q_max'][0]:.4g}]"
    for text in (design, ver):
        assert f"q in {box} x" in text and "rad, |qdot_i| <= [2, 2] rad/s" in text
    assert "q=[" in design and "] rad, qd=[" in design  # the worst state's units
    # the same numbers in both: the region's disturbance bound and gain
    region = doc["iss"]
    assert f"||d||_inf < {region['d_max']:.4g}" in design
    assert f"||d||_inf < {region['d_max']:.4g} N m" in ver


def test_the_documents_carry_their_units(
    planar_design: tuple[Path, dict[str, Any]], capsys: pytest.CaptureFixture[str]
) -> None:
    path, doc = planar_design
    assert (
        doc["units"]["D, theta"] == "N m s/rad"
        and "workspace" in doc["units"]["margin_lower, required, worst_margin"]
    )
    assert doc["iss"]["units"]["d_max"] == "N m" and doc["iss"]["units"]["decay_rate"] == "1/s"
    _, ver = _verify(capsys, path)
    assert ver["units"] == doc["units"]
    assert ver["checks"][0]["region"]["units"]["gamma"] == "(rad, rad/s) per N m"


def test_verify_judges_the_files_requirement_as_design_does(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], planar_weighted: tuple[Path, int, Any]
) -> None:
    out, d_code, design = planar_weighted  # the file requires |d| <= 5 N m and |x(0)| <= 0.2
    assert d_code == 0 and design["region"]["d_max"] >= 5.0
    v_code, ver = _verify(capsys, out)
    assert v_code == 0 and ver["ok"] and "requirement_missed" not in ver["checks"][0]
    # a requirement above the certified region (the file asks more than it got) fails
    doc = yaml.safe_load(out.read_text())
    doc["requirement"]["d_max"] = 2.0 * design["region"]["d_max"]
    bad = tmp_path / "more.yaml"
    bad.write_text(yaml.safe_dump(doc))
    v_code, ver = _verify(capsys, bad)
    check = ver["checks"][0]
    assert v_code == 1 and not ver["ok"] and check["certified"]  # the certificate still holds
    assert check["requirement_missed"] and "|d| bound" in check["requirement_missed"][0]
    text = run_inproc(capsys, "verify", str(bad), "--no-bisect").stdout
    assert "the file's requirement is missed" in " ".join(text.split())
    doc["requirement"]["d_max"] = "lots"
    bad.write_text(yaml.safe_dump(doc))
    res = run_inproc(capsys, "verify", str(bad), "--no-bisect")
    assert res.code == 2 and "requirement.d_max" in res.stderr


def test_a_check_too_small_to_prove_the_margin_is_named_not_the_margin(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # 10 boxes cannot prove what 1471 do: the slack is raised until the SDP is infeasible,
    # which is the check's work binding, not the margin (the default design certifies it)
    res = run_inproc(capsys, "design", *PLANAR_ISS, "--check-boxes", "10")
    assert res.code == 1 and len(res.stderr.strip().splitlines()) == 1
    assert "the certified check binds: on at most 10 boxes" in res.stderr
    assert "raise --check-boxes" in res.stderr and "--margin <=" not in res.stderr
    assert run_inproc(capsys, "design", *PLANAR_ISS, "--check-boxes", "2000").code == 0
