"""Section 'Certified gains an engineer can use': designed to a requirement, simulation-checked."""

from __future__ import annotations

import re
from typing import Any

import pytest
from report_support import quick_build

from vimcert.report.sections import engineer
from vimcert.report.sections.engineer import COMMON, DESIGNS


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
    args = " ".join(("--robot", "planar2", *DESIGNS[0][2], *COMMON))
    assert f"vimcert design {args} -o constant.yaml" in html
    assert "vimcert verify constant.yaml --simulate" in html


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

    monkeypatch.setattr(engineer, "figure_svg", capture)
    row = {"family": "K_lo constant", "scenarios": 3, "ratio_W": 0.5, "ratio_euclidean": 0.02}
    engineer._family_svg("t", [row])
    assert seen and all(x and y for x, y in seen)
    assert "[-]" in seen[0][0]
