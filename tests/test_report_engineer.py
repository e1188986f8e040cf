"""Section 'Certified gains an engineer can use': designed to a requirement, simulation-checked."""

from __future__ import annotations

import re
import shlex
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import run_inproc
from report_support import declared_spec, quick_build

from vimcert.errors import CheckFailed, InputError, ReportInputError
from vimcert.report.cache import ReportCache
from vimcert.report.context import PROFILES, BuildContext
from vimcert.report.sections import engineer, engineer_falsify
from vimcert.report.sections.design_request import DesignRequest


def _ctx() -> BuildContext:
    return BuildContext(
        "park-choi-2020",
        "park-choi-2020",
        PROFILES["full"],
        ReportCache(None),
        spec=declared_spec(),
    )


class _Stop(Exception):
    """Ends a design run once the CLI has built what it would design."""


@pytest.mark.parametrize("name", ["constant", "variable", "paper-eq37", "paper-task"])
def test_the_printed_command_builds_the_spec_the_section_designs(
    name: str,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    tmp_path: Path,
) -> None:
    # The section calls the design API; the command it prints must make the CLI build the
    # same DesignSpec and workspace (read by the CLI's own option parser, not by a copy).
    import vimcert.design

    request = engineer.requests(_ctx())[name]
    seen: dict[str, Any] = {}

    def capture(spec: object, *, context: object, progress: object = None) -> object:
        seen.update(spec=spec, v_max=np.asarray(context.ws.v_max))  # type: ignore[attr-defined]
        raise _Stop

    monkeypatch.setattr(vimcert.design, "design_gains", capture)
    monkeypatch.chdir(tmp_path)
    run_inproc(capsys, *shlex.split(request.command(name))[1:], "--json")
    assert seen["spec"] == request.spec()
    vmax = request.vmax()
    assert vmax is not None
    assert np.array_equal(seen["v_max"], np.broadcast_to(np.asarray(vmax), np.shape(seen["v_max"])))


def test_a_changed_setting_gives_another_spec() -> None:
    # the false variant of the test above: the comparison sees a setting that differs
    request = engineer.requests(_ctx())["constant"]
    other = DesignRequest.of(request.robot, dict(request.settings), {"disturbance": 4.0})
    assert other.spec() != request.spec()
    assert "--d-max 4 " in other.command("x")


def test_a_setting_the_command_cannot_take_is_bad_input() -> None:
    with pytest.raises(ReportInputError, match="dmax"):
        DesignRequest.of("planar2", {"dmax": 5.0, "budget_s": 900.0})
    with pytest.raises(ReportInputError, match="budget_s"):
        DesignRequest.of("planar2", {"k_min": 5.0})


def test_a_design_that_does_not_certify_is_a_failed_check_not_bad_input(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    import vimcert.design

    class Uncertified:
        certified = False
        status = "budget"

        def gains_document(self, **_: object) -> dict[str, object]:
            return {"certified": False}

    monkeypatch.setattr(vimcert.design, "design_gains", lambda *a, **k: Uncertified())
    request = engineer.requests(_ctx())["constant"]
    with pytest.raises(CheckFailed, match="did not certify") as failure:
        engineer._design(request, tmp_path / "constant.yaml", "constant")
    # the section shows as not available (exit 1), never as the user's error (exit 2)
    assert not isinstance(failure.value, InputError)


def test_the_constant_stiffness_design_is_certified_with_its_region_and_checked() -> None:
    built = quick_build()
    section = built.report.section("engineer")
    facts = section.facts
    assert facts["available"]
    design = facts["designs"]["constant"]
    assert design["certified"]
    region = design["region"]
    # the requirement the command asks for is met by what the certificate covers
    assert region["d_max"] >= 5.0 and region["x0_max"] >= 0.2
    assert region["gamma"] > 0 and region["decay_rate"] > 0
    assert design["falsification"] == "inside the certified bound"
    html = built.html[built.html.index('<section id="engineer">') :]
    html = html[: html.index("</section>")]
    # every number with its unit, and the exact command that regenerates the row
    for unit in ("N m/rad", "N m s/rad", "1/s", "(rad, rad/s) per N m"):
        assert unit in html
    command = engineer.requests(_ctx())["constant"].command("constant")
    assert command.startswith("vimcert design --robot planar2 --k-min 30 --vmax 16 --d-max 5 ")
    assert command in html
    assert "vimcert verify constant.yaml --simulate" in html
    # each joint's ultimate bound, and beside it the largest peak the falsification found
    assert "ultimate |e&#x27;_i| per joint" in html or "ultimate |e'_i| per joint" in html
    assert "worst found (sampled)" in html and "bound / worst" in html


def test_falsification_plots_are_in_the_section() -> None:
    html = quick_build().html
    section = html[html.index('<section id="engineer">') :]
    svgs = re.findall(r"<svg.*?</svg>", section[: section.index("</section>")], re.S)
    # the per-family plot and the worst-scenario traces of the constant-stiffness design
    assert len(svgs) >= 2


def test_the_family_plot_has_labelled_axes_with_units(monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[tuple[str, str]] = []

    def capture(fig: Any) -> str:
        seen.extend((a.get_xlabel(), a.get_ylabel()) for a in fig.axes)
        return "<svg/>"

    monkeypatch.setattr(engineer_falsify, "figure_svg", capture)
    row = {"family": "K_lo constant", "scenarios": 3, "ratio_W": 0.5, "ratio_euclidean": 0.02}
    engineer_falsify.family_svg("t", [row])
    assert seen and all(x and y for x, y in seen)
    assert "[-]" in seen[0][0]


def test_the_joint_table_states_bound_peak_and_their_ratio() -> None:
    joints = {
        "scenarios": 4,
        "d_sup_Nm": 10.0,
        "bound_position_rad": [0.5, 0.2],
        "bound_speed_rad_s": [3.0, 8.0],
        "ratio_position": [0.5, 0.25],
        "ratio_speed": [0.2, 0.1],
    }
    (table,) = engineer_falsify.joint_blocks("d", joints)
    rows = {row[0]: row[1:] for row in table.rows}
    # bound, peak = ratio * bound, bound / peak = 1 / ratio: joint 2's speed 8 against 0.8
    assert rows["joint 2 speed [rad/s]"] == ("8", "0.8", "10")
    assert rows["joint 1 position [rad]"] == ("0.5", "0.25", "2")
    assert engineer_falsify.joint_blocks("d", None) == []


def test_the_region_table_states_the_joint_bounds_and_the_wrench() -> None:
    region = {
        "d_max": 10.0,
        "x0_max": 0.5,
        "gamma": 2.0,
        "decay_rate": 0.2,
        "overshoot": 9.0,
        "gamma_position": [0.01, 0.02],
        "gamma_speed": [0.1, 0.3],
    }
    wrench = {"frame": "tool0", "force_max": 50.0, "moment_max": 0.0, "torque_max": 55.92}
    doc = {"region": region, "eps": 0.75, "mu": 0.0, "wrench": {**wrench, "jv_norm": 1.118}}
    rows = {row[0]: row[1:] for row in engineer._region_rows(doc)}
    # gamma_i times the certified |d|, each joint separately
    assert rows["ultimate |e_i| per joint"][0] == "0.1, 0.2"
    assert rows["ultimate |e'_i| per joint"][0] == "1, 3"
    assert "|J^T w| <= 55.92" in rows["wrench at tool0"][0]
    # an older file without per-joint bounds or wrench: no such rows
    bare = {
        "region": {k: region[k] for k in ("d_max", "x0_max", "gamma", "decay_rate", "overshoot")},
        "eps": 0.75,
    }
    assert not any("per joint" in r[0] or "wrench" in r[0] for r in engineer._region_rows(bare))


@pytest.mark.slow  # a full design of the paper task (about 30 s)
def test_the_paper_task_is_designed_with_its_wrench_and_joint_bounds(tmp_path: Path) -> None:
    request = engineer.requests(_ctx())["paper-task"]
    doc = engineer._design(request, tmp_path / "paper-task.yaml", "paper-task")
    assert doc["certified"] and doc["wrench"]["torque_max"] == pytest.approx(55.92, abs=0.01)
    assert doc["region"]["d_max"] >= doc["wrench"]["torque_max"]
    rows = {row[0]: row[1:] for row in engineer._region_rows(doc)}
    assert "ultimate |e'_i| per joint" in rows and "wrench at tool0" in rows
