"""Bad URDFs are refused with one line and exit 2 through `vimcert bounds --urdf`.

Each generated case mutates one element of a good ROS-style URDF (tests/data/arm2_ros.urdf,
which carries <transmission>, <gazebo> and <ros2_control> blocks): a non-physical variant
must give exit 2 and one line naming the element, and a physical variant of the same
element, drawn side by side, must load and be answered (exit 0 or 1). The CLI runs
in-process (``vimcert.cli.main``), so each case costs milliseconds.
"""

from __future__ import annotations

import io
import json
import re
import xml.etree.ElementTree as ET
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vimcert.cli import main
from vimcert.errors import NonPhysicalModel, URDFError
from vimcert.robot import load_robot
from vimcert.robot.physical import MAX_URDF_MAGNITUDE
from vimcert.robot.urdf_xml import MAX_URDF_BYTES, MAX_URDF_DEPTH, MAX_URDF_PARTS

DATA = Path(__file__).parent / "data"
GOOD = (DATA / "arm2_ros.urdf").read_text()
SETTINGS = settings(
    max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
# A small box and budget: valid variants are answered in well under a second.
BOUNDS = ("--q-min=-0.1", "--q-max=0.1", "--budget", "5", "--json")


def _cli(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code: Any = 0
    with redirect_stdout(out), redirect_stderr(err):
        try:
            main(list(args))
        except SystemExit as stop:
            code = stop.code
    return int(code or 0), out.getvalue(), err.getvalue()


def _bounds(tmp_path: Path, text: str) -> tuple[int, str, str]:
    path = tmp_path / "case.urdf"
    path.write_text(text)
    return _cli("bounds", "--urdf", str(path), *BOUNDS)


def _refused(result: tuple[int, str, str], *needles: str) -> None:
    code, out, err = result
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2, (code, err)
    assert len(lines) == 1 and "Traceback" not in err, err
    # --json: stdout is exactly one error document carrying the same message.
    assert json.loads(out)["error"]["message"] == lines[0].removeprefix("vimcert: error: ")
    for needle in needles:
        assert needle in lines[0], lines[0]


def _answered(result: tuple[int, str, str]) -> None:
    code, _, err = result
    assert code in (0, 1), err


def _mutate(path: str, attr: str, value: str, text: str = GOOD) -> str:
    """Set ``attr`` of the element at ElementTree ``path`` (from <robot>) to ``value``."""
    root = ET.fromstring(text)
    el = root.find(path)
    assert el is not None, path
    el.set(attr, value)
    return ET.tostring(root, encoding="unicode")


def _remove(path: str, child: str) -> str:
    root = ET.fromstring(GOOD)
    el = root.find(path)
    assert el is not None
    target = el.find(child)
    assert target is not None
    el.remove(target)
    return ET.tostring(root, encoding="unicode")


# Not numbers as vimcert spells them (inputs.numeric.parse_real): Python's float() takes
# "1_0" and an Arabic-Indic one, and "1e-400" silently becomes 0.
_NOT_FINITE = st.sampled_from(
    ["nan", "NaN", "inf", "-inf", "abc", "1e400", "", "1,5", "0x2", "1_0", "\u0661", "1e-400"]
)


def test_the_good_urdf_loads_and_its_extensions_are_ignored(tmp_path: Path) -> None:
    robot = load_robot(urdf=DATA / "arm2_ros.urdf")
    assert robot.joint_names == ("shoulder", "elbow")
    assert "ignored <gazebo>, <ros2_control>, <transmission>" in robot.description
    _answered(_bounds(tmp_path, GOOD))


@SETTINGS
@given(
    bad=st.one_of(st.floats(max_value=-1e-12, allow_nan=False), _NOT_FINITE),
    good=st.floats(0.01, 100),
)
def test_mass(tmp_path: Path, bad: float | str, good: float) -> None:
    text = f"{bad!r}" if isinstance(bad, float) else bad
    _refused(
        _bounds(tmp_path, _mutate("link[@name='fore']/inertial/mass", "value", text)), "'fore'"
    )
    _answered(_bounds(tmp_path, _mutate("link[@name='fore']/inertial/mass", "value", repr(good))))


def test_zero_mass_on_a_moved_link_and_on_a_frame(tmp_path: Path) -> None:
    zero = _mutate("link[@name='fore']/inertial/inertia", "ixx", "0")
    for key in ("iyy", "izz"):
        zero = _mutate("link[@name='fore']/inertial/inertia", key, "0", zero)
    zero = _mutate("link[@name='fore']/inertial/mass", "value", "0", zero)
    _refused(_bounds(tmp_path, zero), "link 'fore'", "mass 0")
    # The same zero inertial on the fixed tool frame is a frame, and fine.
    root = ET.fromstring(GOOD)
    tool = root.find("link[@name='tool0']")
    assert tool is not None
    ET.SubElement(tool, "inertial").extend(
        [
            ET.Element("mass", value="0"),
            ET.Element("inertia", {k: "0" for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}),
        ]
    )
    _answered(_bounds(tmp_path, ET.tostring(root, encoding="unicode")))


def test_missing_inertial_on_a_moved_link(tmp_path: Path) -> None:
    _refused(
        _bounds(tmp_path, _remove("link[@name='upper']", "inertial")),
        "link 'upper'",
        "no <inertial>",
    )


@st.composite
def _principal(draw: Any, valid: bool) -> tuple[float, float, float]:
    a = draw(st.floats(1e-4, 1.0))
    b = draw(st.floats(1e-4, 1.0))
    if valid:
        c = draw(st.floats(abs(a - b), a + b))
    else:
        c = draw(st.floats((a + b) * 1.01, (a + b) * 10))
    order = draw(st.permutations([a, b, c]))
    return order[0], order[1], order[2]


def _inertia_text(moments: tuple[float, float, float], seed: int) -> str:
    rot = pin.exp3(np.random.default_rng(seed).normal(size=3))
    tensor = rot @ np.diag(moments) @ rot.T
    text = GOOD
    keys = {
        "ixx": (0, 0),
        "iyy": (1, 1),
        "izz": (2, 2),
        "ixy": (0, 1),
        "ixz": (0, 2),
        "iyz": (1, 2),
    }
    for key, (i, j) in keys.items():
        text = _mutate("link[@name='upper']/inertial/inertia", key, repr(float(tensor[i, j])), text)
    return text


@SETTINGS
@given(bad=_principal(valid=False), good=_principal(valid=True), seed=st.integers(0, 1000))
def test_inertia_triangle_inequality(
    tmp_path: Path, bad: tuple[float, float, float], good: tuple[float, float, float], seed: int
) -> None:
    _refused(_bounds(tmp_path, _inertia_text(bad, seed)), "link 'upper'", "triangle inequality")
    _answered(_bounds(tmp_path, _inertia_text(good, seed)))


def test_negative_principal_moment_is_refused(tmp_path: Path) -> None:
    _refused(_bounds(tmp_path, _inertia_text((-0.01, 0.02, 0.02), 3)), "link 'upper'", "triangle")


@settings(
    max_examples=5, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    axis=st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: max(map(abs, v)) > 0.1)
)
def test_joint_axis(tmp_path: Path, axis: list[float]) -> None:
    _refused(
        _bounds(tmp_path, _mutate("joint[@name='elbow']/axis", "xyz", "0 0 0")),
        "joint 'elbow'",
        "zero",
    )
    _answered(
        _bounds(tmp_path, _mutate("joint[@name='elbow']/axis", "xyz", " ".join(map(repr, axis))))
    )


@SETTINGS
@given(
    where=st.sampled_from(
        [
            ("joint[@name='elbow']/origin", "xyz", 3, "joint 'elbow'"),
            ("joint[@name='shoulder']/origin", "rpy", 3, "joint 'shoulder'"),
            ("link[@name='fore']/inertial/origin", "xyz", 3, "link 'fore'"),
            ("joint[@name='elbow']/limit", "lower", 1, "joint 'elbow'"),
            ("joint[@name='elbow']/limit", "upper", 1, "joint 'elbow'"),
            ("joint[@name='shoulder']/limit", "velocity", 1, "joint 'shoulder'"),
        ]
    ),
    bad=_NOT_FINITE,
    slot=st.integers(0, 2),
    good=st.floats(0.05, 0.3),
)
def test_non_finite_numbers(
    tmp_path: Path, where: tuple[str, str, int, str], bad: str, slot: int, good: float
) -> None:
    path, attr, count, element = where
    values = ["0.1"] * count
    values[min(slot, count - 1)] = bad
    _refused(_bounds(tmp_path, _mutate(path, attr, " ".join(values))), element)
    sign = "-" if attr == "lower" else ""
    values[min(slot, count - 1)] = sign + repr(good)
    _answered(_bounds(tmp_path, _mutate(path, attr, " ".join(values))))


def test_limits_in_the_wrong_order(tmp_path: Path) -> None:
    text = _mutate("joint[@name='elbow']/limit", "lower", "1.0")
    _refused(
        _bounds(tmp_path, _mutate("joint[@name='elbow']/limit", "upper", "-1.0", text)),
        "lower 1 > upper -1",
    )


@SETTINGS
@given(cut=st.integers(1, len(GOOD) - len("</robot>\n") - 1))
def test_truncated_xml(tmp_path: Path, cut: int) -> None:
    _refused(_bounds(tmp_path, GOOD[:cut]), "URDF")


def test_huge_file_is_refused_without_parsing(tmp_path: Path) -> None:
    padding = "<!--" + "x" * (MAX_URDF_BYTES) + "-->"
    _refused(_bounds(tmp_path, GOOD.replace("<robot", padding + "<robot", 1)), "larger than 16 MiB")


@pytest.mark.parametrize(
    "doctype",
    [
        '<!DOCTYPE robot [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;">]>',
        '<!DOCTYPE robot SYSTEM "file:///etc/passwd">',
        "<!DOCTYPE robot>",
    ],
)
def test_doctype_and_entities_are_refused(tmp_path: Path, doctype: str) -> None:
    text = GOOD.replace("<robot", doctype + "<robot", 1)
    _refused(_bounds(tmp_path, text), "DOCTYPE")


def test_singular_mass_matrix(tmp_path: Path) -> None:
    """A joint that moves only a massless frame: every element is physical, H is not."""
    root = ET.fromstring(GOOD)
    ET.SubElement(root, "link", name="spinner")
    joint = ET.SubElement(root, "joint", name="spin", type="continuous")
    ET.SubElement(joint, "parent", link="tool0")
    ET.SubElement(joint, "child", link="spinner")
    text = ET.tostring(root, encoding="unicode")
    # Rule 1 refuses the massless moved link first...
    _refused(_bounds(tmp_path, text), "link 'spinner'", "no <inertial>")
    # ...and a point mass on the joint's own axis passes every element check but gives a
    # singular H, which the numerical check refuses.
    spinner = root.find("link[@name='spinner']")
    assert spinner is not None
    inertial = ET.SubElement(spinner, "inertial")
    ET.SubElement(inertial, "mass", value="0.5")
    ET.SubElement(inertial, "inertia", {k: "0" for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")})
    _refused(_bounds(tmp_path, ET.tostring(root, encoding="unicode")), "joint 'spin'", "singular")


def test_mass_matrix_singular_only_on_a_set_no_uniform_draw_hits(tmp_path: Path) -> None:
    """Both links point masses, the first on the shoulder axis: H = m J^T J is singular
    exactly where the arm is stretched (elbow = 0), which is not the box centre here."""
    zero = {k: "0" for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    text = GOOD
    for link in ("upper", "fore"):
        for key, value in zero.items():
            text = _mutate(f"link[@name='{link}']/inertial/inertia", key, value, text)
    text = _mutate("link[@name='upper']/inertial/origin", "xyz", "0 0 0", text)
    limit = "joint[@name='elbow']/limit"
    text = _mutate(limit, "lower", "-0.5", text)
    _refused(_bounds(tmp_path, _mutate(limit, "upper", "1.5", text)), "joint", "singular", ", 0]")
    # the same arm on an elbow range without the stretched pose loads and is answered...
    text = _mutate(limit, "upper", "1.5", _mutate(limit, "lower", "0.5", text))
    path = tmp_path / "tip-mass.urdf"
    path.write_text(text)
    _answered(_cli("bounds", "--urdf", str(path), "--q-min=0.6", "--q-max=1.4", "--json"))
    # ...unless the box asked for reaches it again
    _refused(
        _cli("design", "--urdf", str(path), "--q-min=0,-0.3", "--q-max=1,1", "--json"),
        "singular",
        ", 0]",
    )


def test_pinocchio_would_have_accepted_these() -> None:
    """The refusals are vimcert's own: Pinocchio keeps a negative mass and a zero axis."""
    bad = _mutate("link[@name='fore']/inertial/mass", "value", "-1")
    model = pin.buildModelFromXML(bad)
    assert min(model.inertias[j].mass for j in range(1, model.njoints)) < 0
    with pytest.raises(NonPhysicalModel, match="negative"):
        from vimcert.robot.physical import check_physical

        check_physical(ET.fromstring(bad), "x")


def test_errors_are_single_lines_through_the_api(tmp_path: Path) -> None:
    path = tmp_path / "t.urdf"
    path.write_text(GOOD[: len(GOOD) // 2])
    with pytest.raises(URDFError) as info:
        load_robot(urdf=path)
    assert "\n" not in info.value.message and re.search(r"line \d+", info.value.message)


@pytest.mark.parametrize("key", ["ixx", "ixy", "iyz"])
def test_inertia_needs_all_six_entries(tmp_path: Path, key: str) -> None:
    root = ET.fromstring(GOOD)
    inertia = root.find("link[@name='fore']/inertial/inertia")
    assert inertia is not None
    del inertia.attrib[key]
    _refused(_bounds(tmp_path, ET.tostring(root, encoding="unicode")), "link 'fore'", key)


def test_inertial_without_mass_or_inertia(tmp_path: Path) -> None:
    _refused(_bounds(tmp_path, _remove("link[@name='fore']/inertial", "mass")), "no <mass")
    _refused(_bounds(tmp_path, _remove("link[@name='fore']/inertial", "inertia")), "no <inertia>")


@pytest.mark.parametrize(
    ("path", "attr", "value"),
    [
        ("joint[@name='elbow']/origin", "xyz", "1e300 0 0"),
        ("joint[@name='elbow']/origin", "rpy", "0 -1e13 0"),
        ("link[@name='fore']/inertial/mass", "value", "1e308"),
        ("link[@name='fore']/inertial/inertia", "ixx", "1e300"),
    ],
)
def test_magnitudes_beyond_the_file_limit(tmp_path: Path, path: str, attr: str, value: str) -> None:
    _refused(_bounds(tmp_path, _mutate(path, attr, value)), f"beyond +-{MAX_URDF_MAGNITUDE:g}")
    # a joint limit of 1e16 is how URDFs write "none" (example-robot-data's iris does)
    text = _mutate("joint[@name='elbow']/limit", "upper", "1e16")
    _answered(_bounds(tmp_path, _mutate("joint[@name='elbow']/limit", "lower", "-1e16", text)))


def test_deep_nesting_is_refused_before_the_recursive_serialiser(tmp_path: Path) -> None:
    def nested(depth: int) -> str:
        return GOOD.replace(
            '<link name="base"/>',
            '<link name="base">' + "<a>" * depth + "</a>" * depth + "</link>",
            1,
        )

    _refused(_bounds(tmp_path, nested(200_000)), f"deeper than {MAX_URDF_DEPTH} levels")
    _answered(_bounds(tmp_path, nested(MAX_URDF_DEPTH - 2)))  # robot, link, then the <a>s


@pytest.mark.parametrize("tag", ["link", "joint"])
def test_too_many_links_or_joints_are_refused_before_pinocchio(tmp_path: Path, tag: str) -> None:
    def frames(count: int) -> str:
        links = "".join(f'<link name="f{i}"/>' for i in range(count))
        joints = "".join(
            f'<joint name="fj{i}" type="fixed"><parent link="tool0"/><child link="f{i}"/></joint>'
            for i in range(count)
        )
        # the counted kind comes first in the file, so its limit is the one reached
        extra = links + joints if tag == "link" else joints + links
        return GOOD.replace('<link name="tool0"/>', '<link name="tool0"/>' + extra, 1)

    # GOOD's 4 links precede the extra elements, its 3 joints follow them
    over = MAX_URDF_PARTS + 1 - (4 if tag == "link" else 0)
    _refused(_bounds(tmp_path, frames(over)), f"more than {MAX_URDF_PARTS} <{tag}> elements")
    _answered(_bounds(tmp_path, frames(50)))
