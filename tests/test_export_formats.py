"""`vimcert export`: the three formats carry the certificate's assumptions and the file's hash."""

from __future__ import annotations

import hashlib
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import assert_one_line_error, run_inproc

from vimcert.design import load_gains

GAINS = """\
robot: planar2
workspace: {q_min: [-1.0, -2.0], q_max: [1.5, 2.0], vmax: [3.0, 4.0]}
condition: iss
eps: 0.5
mu: 0.5
margin: 0.01
K0: [[180, 0], [0, 120]]
D: [[2, 0], [0, 1]]
K_lo: [[150, 10], [10, 100]]
K_hi: [[240, 0], [0, 200]]
iss: {gamma: 8000.0, d_max: 0.0002, x0_max: 0.02}
"""


@pytest.fixture()
def gains(tmp_path: Path) -> Path:
    p = tmp_path / "g.yaml"
    p.write_text(GAINS)
    return p


def _export(capsys, gains: Path, fmt: str, out: Path) -> dict:
    res = run_inproc(capsys, "export", str(gains), "--format", fmt, "-o", str(out), "--json")
    assert res.code == 0, res.stderr
    return json.loads(res.stdout)


def test_json_export_carries_every_assumption(capsys, gains: Path, tmp_path: Path) -> None:
    out = tmp_path / "g.json"
    summary = _export(capsys, gains, "json", out)
    doc = json.loads(out.read_text())
    digest = hashlib.sha256(gains.read_bytes()).hexdigest()
    assert summary["sha256"] == doc["source"]["sha256"] == digest
    assert (doc["schema"], doc["version"]) == ("vimcert-controller-export", 1)
    g = load_gains(gains).gains
    a = doc["assumptions"]
    assert np.array_equal(a["stiffness_envelope"]["K_lo"], g.K_lo)
    assert np.array_equal(a["stiffness_envelope"]["K_hi"], g.K_hi)
    assert a["stiffness_rate"]["mu"] == 0.5
    assert a["joint_box"] == {"q_min": [-1.0, -2.0], "q_max": [1.5, 2.0]}
    assert a["speed_box"] == {"vmax": [3.0, 4.0]}
    assert a["disturbance"]["d_max"] == 0.0002
    # the radius of the iss ball, from the boxes around the box centre (0.25, 0)
    assert a["iss_region"]["radius"] == pytest.approx(min(3.0, 1.25, 2.0))
    L = np.array(doc["filter"]["envelope_factor_L"])
    assert np.allclose(L @ L.T, g.K_hi - g.K_lo, atol=1e-12)
    assert set(doc["units"]) >= {"vmax", "K0, K_lo, K_hi", "d_max"}


def test_ros2_export_is_flat_parameters(capsys, gains: Path, tmp_path: Path) -> None:
    out = tmp_path / "g.ros2.yaml"
    _export(capsys, gains, "ros2-control", out)
    text = out.read_text()
    digest = hashlib.sha256(gains.read_bytes()).hexdigest()
    assert digest in text.splitlines()[1]
    params = yaml.safe_load(text)["vimcert_impedance_controller"]["ros__parameters"]
    assert params["joints"] == ["joint1", "joint2"]
    assert params["stiffness_min"] == [150.0, 10.0, 10.0, 100.0]
    assert params["stiffness_rate_mu"] == 0.5
    assert params["joint_velocity_max"] == [3.0, 4.0]
    assert params["vimcert"]["source_sha256"] == digest
    assert params["vimcert"]["recorded_d_max"] == 0.0002
    flat = [v for k, v in params.items() if k != "vimcert" and k != "joints"]
    assert all(isinstance(v, float) or all(isinstance(x, float) for x in v) for v in flat)


@pytest.mark.gcc
@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_c_header_compiles_and_holds_the_constants(capsys, gains: Path, tmp_path: Path) -> None:
    out = tmp_path / "vimcert_gains.h"
    _export(capsys, gains, "c", out)
    main = tmp_path / "main.c"
    main.write_text(
        '#include <stdio.h>\n#include "vimcert_gains.h"\n'
        'int main(void) { printf("%d %.17g %.17g %s\\n", VIMCERT_N, VIMCERT_MU, vimcert_K_lo[1],'
        " VIMCERT_GAINS_SHA256); return 0; }\n"
    )
    exe = tmp_path / "main"
    subprocess.run(
        [
            "gcc",
            "-std=c99",
            "-Wall",
            "-Werror",
            "-Wno-unused-const-variable",
            "-o",
            str(exe),
            str(main),
        ],
        check=True,
        cwd=tmp_path,
    )
    n, mu, k01, sha = subprocess.run(
        [str(exe)], capture_output=True, text=True, check=True
    ).stdout.split()
    assert (int(n), float(mu), float(k01)) == (2, 0.5, 10.0)
    assert sha == hashlib.sha256(gains.read_bytes()).hexdigest()


def test_a_hostile_file_name_cannot_escape_a_comment(capsys, tmp_path: Path) -> None:
    p = tmp_path / "x*) int evil;\n#define A.yaml"  # a newline would end a comment line
    p.write_text(GAINS)
    out = tmp_path / "h.h"
    _export(capsys, p, "c", out)
    text = out.read_text()
    assert "\n#define A" not in text and "int evil;" not in text
    assert re.search(r"of x___int_evil___define_A\.yaml", text)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("robot: planar2\nK0: [[1, 2], [3, 4]]\nD: [[1, 0], [0, 1]]\n", "K0"),
        ("robot: planar2\nK0: !!python/object/apply:os.system ['true']\nD: [[1]]\n", ""),
        ("[1, 2, 3]\n", "mapping"),
        (GAINS.replace("d_max: 0.0002", "d_max: .nan"), "iss.d_max"),
    ],
)
def test_bad_input_is_one_line_and_writes_nothing(
    capsys, tmp_path: Path, content: str, message: str
) -> None:
    p = tmp_path / "bad.yaml"
    p.write_text(content)
    out = tmp_path / "out.json"
    res = run_inproc(capsys, "export", str(p), "--format", "json", "-o", str(out))
    assert_one_line_error(res, 2)
    assert message in res.stderr
    assert not out.exists()


def test_bad_output_and_format_are_input_errors(capsys, gains: Path, tmp_path: Path) -> None:
    res = run_inproc(
        capsys, "export", str(gains), "--format", "c", "-o", str(tmp_path / "no" / "x.h")
    )
    assert_one_line_error(res, 2)
    res = run_inproc(capsys, "export", str(gains), "--format", "xml", "-o", str(tmp_path / "x"))
    assert_one_line_error(res, 2)
    res = run_inproc(
        capsys, "export", str(gains), "--format", "json", "-o", str(tmp_path), "--json"
    )
    assert_one_line_error(res, 2)


def test_iss_weighted_region_is_carried(capsys, tmp_path: Path) -> None:
    p = tmp_path / "w.yaml"
    p.write_text(
        GAINS.replace("condition: iss", "condition: iss-weighted\ntheta: 1.0").replace(
            "iss: {gamma: 8000.0, d_max: 0.0002, x0_max: 0.02}",
            "region: {gamma: 1.5, d_max: 2.0, x0_max: 0.2}",
        )
    )
    out = tmp_path / "w.json"
    _export(capsys, p, "json", out)
    doc = json.loads(out.read_text())
    assert doc["assumptions"]["disturbance"]["d_max"] == 2.0
    assert doc["assumptions"]["iss_region"] is None  # the weighted region is not a ball
