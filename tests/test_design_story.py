"""One consistent story per design: what design prints, what verify judges, how they stop.

Each finding of the design/verify contract has a true and a false variant side by side:
the objective printed is the chosen one's; every requirement of a gains file is judged;
misspelt keys, an empty frame and an unwritable output are refused before any work; a
spent budget is named as such, never as a requirement that binds.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from conftest import assert_one_line_error, run_inproc

README_DESIGN = (
    "design",
    "--robot",
    "planar2",
    "--k-min",
    "30",
    "--vmax",
    "16",
    "--d-max",
    "5",
    "--x0-max",
    "0.2",
    "--objective",
    "damping-only",
)


@pytest.fixture(scope="module")
def readme_design(planar2_weighted_design: tuple[Path, int, Any]) -> tuple[dict, Path]:
    """The README's planar2 design, saved (README_DESIGN, designed once for the session)."""
    out, code, _ = planar2_weighted_design
    assert code == 0
    return yaml.safe_load(out.read_text()), out


def _edited(doc: dict, tmp_path: Path, name: str, **changes: object) -> Path:
    """A copy of a gains document with top-level blocks replaced."""
    path = tmp_path / name
    path.write_text(yaml.safe_dump({**doc, **changes}, sort_keys=False))
    return path


def test_objective_printed_is_the_chosen_one(readme_design: tuple[dict, Path]) -> None:
    doc, _ = readme_design
    clarabel = doc["solvers"]["clarabel"]["objective"]
    assert math.isclose(doc["objective"], clarabel, rel_tol=1e-5), (doc["objective"], clarabel)
    assert doc["degenerate"] is None and doc["region"]["decay_rate"] >= 0.1  # a 4.7 s decay
    chosen = [row for row in doc["eps_table"] if row["chosen"]]
    assert len(chosen) == 1
    assert math.isclose(chosen[0]["objective"], doc["objective"], rel_tol=1e-6)
    keys = [(r["eps"], r["kappa"], r["beta_factor"], r["slack"]) for r in doc["eps_table"]]
    assert len(keys) == len(set(keys)), "a point and slack is listed twice"


def test_search_table_merges_repeats_and_marks_one() -> None:
    from types import SimpleNamespace as S

    from vimcert.design.result import search_table

    ok = S(objective=2.0, status="optimal")
    a = S(parameter=(1.0, 0.5, 1.1), slack=0.1, stats=ok)
    b = S(parameter=(1.0, 0.5, 1.1), slack=0.1, stats=ok)  # the same point again
    c = S(parameter=(1.0, 0.5, 1.1), slack=0.4, stats=ok)  # the same point, another slack
    rows = search_table([a, b, c], c, "eps")
    assert len(rows) == 2 and [r["chosen"] for r in rows] == [False, True]
    assert [r["chosen"] for r in search_table([a, b, c], a, "eps")] == [True, False]


def test_verify_judges_a_raised_wrench(
    readme_design: tuple[dict, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc, _ = readme_design
    base = {"frame": "tool0", "force_max": 1.0, "moment_max": 0.0}
    small = _edited(doc, tmp_path, "small.yaml", wrench=base)
    big = _edited(doc, tmp_path, "big.yaml", wrench={**base, "force_max": 1000.0})
    res = run_inproc(capsys, "verify", str(small), "--no-bisect", "--json")
    assert res.code == 0, res.stdout
    assert json.loads(res.stdout)["wrench"]["covered"] is True
    res = run_inproc(capsys, "verify", str(big), "--no-bisect", "--json")
    out = json.loads(res.stdout)
    assert res.code == 1 and out["ok"] is False and out["wrench"]["covered"] is False


def test_verify_judges_the_requirement_of_every_condition(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "iss.yaml"
    args = ("design", "--robot", "planar2", "--condition", "iss", "--k-min", "180,120")
    args += ("--objective", "damping-only", "--eps", "0.002", "--budget", "30")
    res = run_inproc(capsys, *args, "-o", str(out), "--json")
    assert res.code == 0, res.stderr
    doc = yaml.safe_load(out.read_text())
    region = doc["iss"]
    # certified, and flagged: the plain iss certificate's decay c / (2 p2) is hours long
    assert doc["certified"] is True and doc["degenerate"]["decay_rate"] == region["decay_rate"]
    assert doc["degenerate"]["time_constant_s"] > 10.0
    # per joint: the Euclidean bound for each (the plain certificate bounds |x| only)
    assert region["gamma_position"] == region["gamma_speed"] == [region["gamma"]] * 2
    met = _edited(doc, tmp_path, "met.yaml", requirement={"d_max": 0.5 * region["d_max"]})
    missed = _edited(doc, tmp_path, "missed.yaml", requirement={"d_max": 2.0 * region["d_max"]})
    assert run_inproc(capsys, "verify", str(met), "--no-bisect").code == 0
    res = run_inproc(capsys, "verify", str(missed), "--no-bisect", "--json")
    check = json.loads(res.stdout)["checks"][0]
    assert res.code == 1 and check["requirement_missed"], check


def test_design_judges_an_iss_requirement(capsys: pytest.CaptureFixture[str]) -> None:
    args = ("design", "--robot", "planar2", "--condition", "iss", "--k-min", "180,120")
    args += ("--objective", "damping-only", "--eps", "0.002", "--budget", "30", "--json")
    res = run_inproc(capsys, *args, "--d-max", "1e8", "--gamma-max", "1e-6", "--decay-min", "1e5")
    doc = json.loads(res.stdout)
    assert res.code == 1 and doc["certified"] is False
    assert doc["status"].startswith("not certified: requirement missed"), doc["status"]


def test_requirement_a_condition_cannot_judge_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    res = run_inproc(capsys, "design", "--condition", "paper-eq37", "--d-max", "3")
    assert_one_line_error(res, 2, "paper-eq37")


@pytest.mark.parametrize(
    ("block", "content", "key"),
    [
        ("requirement", {"d_mx": 5.0}, "d_mx"),
        ("wrench", {"frame": "tool0", "force_max": 1.0, "moment_max": 0.0, "forse": 2}, "forse"),
        ("work", {"check_boxes": 100, "chek_boxes": 5}, "chek_boxes"),
        ("design", {"tol": 1e-3, "tool": 1}, "tool"),
        ("region", {"d_max": 1.0, "dmax": 2.0}, "dmax"),
    ],
)
def test_unknown_nested_key_exits_2_naming_it(
    readme_design: tuple[dict, Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    block: str,
    content: dict,
    key: str,
) -> None:
    doc, _ = readme_design
    bad = _edited(doc, tmp_path, "bad.yaml", **{block: content})
    assert_one_line_error(run_inproc(capsys, "verify", str(bad), "--no-bisect"), 2, repr(key))


def test_known_nested_keys_load(readme_design: tuple[dict, Path]) -> None:
    from vimcert.design import gains_from_dict

    doc, _ = readme_design
    assert gains_from_dict(doc).report["requirement"]["d_max"] == 5.0


def test_empty_frame_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    res = run_inproc(capsys, "design", "--wrench-max", "4,0", "--frame", " ")
    assert_one_line_error(res, 2, "--frame")


@pytest.mark.parametrize("flag", ["--max-solves", "--max-boxes"])
def test_spent_budget_is_named_not_a_requirement(
    flag: str, capsys: pytest.CaptureFixture[str]
) -> None:
    res = run_inproc(capsys, *README_DESIGN, flag, "1")
    assert_one_line_error(res, 1, flag)
    assert "requirement" not in res.stderr and "binds" not in res.stderr
    res = run_inproc(capsys, *README_DESIGN, flag, "1", "--json")
    doc = json.loads(res.stdout)
    assert res.code == 1 and doc["status"] == "budget" and doc["error"]["kind"] == "budget"


@pytest.mark.parametrize("target", ["/proc/x.yaml", "/nonexistent-dir/x.yaml", ""])
def test_unwritable_output_refused_before_work(
    target: str, capsys: pytest.CaptureFixture[str]
) -> None:
    # before any work: a budget of one solve would otherwise end in exit 1, not 2
    res = run_inproc(capsys, *README_DESIGN, "--max-solves", "1", "-o", target)
    assert_one_line_error(res, 2, "--output")


def test_writable_output_probe_leaves_nothing(tmp_path: Path) -> None:
    from vimcert.io import check_writable_target

    check_writable_target(tmp_path / "g.yaml", "--output")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow  # a trade-off of four certified designs: about 10 s
def test_bare_design_prints_the_tradeoff(capsys: pytest.CaptureFixture[str]) -> None:
    res = run_inproc(capsys, "design", "--k-min", "30", "--vmax", "16", "--json")
    doc = json.loads(res.stdout)
    rows = doc["tradeoff"]
    assert res.code == (0 if doc["certified"] else 1)
    assert rows and any(r.get("certified") for r in rows), rows
    # the design kept is the cheapest certified row, and its requirement is that row's
    kept = next(r for r in rows if r.get("certified"))
    assert doc["requirement"]["d_max"] == kept["d_req"]
    assert doc["region"]["d_max"] >= kept["d_req"]
    assert all(r["d_req"] > 0 for r in rows)


def test_degenerate_floor_has_both_sides() -> None:
    from vimcert.design.degenerate import DECAY_FLOOR, degenerate_reason

    assert degenerate_reason(DECAY_FLOOR) is None
    slow = degenerate_reason(0.999 * DECAY_FLOOR)
    assert slow is not None and slow["time_constant_s"] > 10.0
    assert degenerate_reason(float("nan")) is None and degenerate_reason(None) is None


def test_joint_gains_against_the_ellipsoid() -> None:
    """Per-joint bounds from the energy ball: never below a sampled point, tight for positions."""
    from vimcert.conditions.weighted_region import joint_gains

    rng = np.random.default_rng(3)
    for _ in range(20):
        n = int(rng.integers(1, 4))
        a = rng.normal(size=(n, n))
        k = a @ a.T + 0.5 * np.eye(n)
        h = np.diag(rng.uniform(0.2, 3.0, n))  # an inertia whose (H^-1)_ii is known exactly
        g_w = float(rng.uniform(0.1, 5.0))
        pos, vel = joint_gains(k, g_w, np.ones(n), float(np.min(np.diag(h))), np.diag(h))
        # points on the boundary e^T K e + v^T H v = g_w^2: |y_i| never exceeds the bound
        y = rng.normal(size=(4000, 2 * n))
        w = np.block([[k, np.zeros((n, n))], [np.zeros((n, n)), h]])
        y *= g_w / np.sqrt(np.einsum("mi,ij,mj->m", y, w, y))[:, None]
        assert np.all(np.abs(y[:, :n]) <= np.asarray(pos) * (1 + 1e-9))
        assert np.all(np.abs(y[:, n:]) <= np.asarray(vel) * (1 + 1e-9))
        # the maximiser K^-1 e_i / sqrt((K^-1)_ii) reaches the position bound: tight
        kinv = np.linalg.inv(k)
        best = g_w * kinv[:, 0] / np.sqrt(kinv[0, 0])
        assert np.isclose(abs(best[0]), pos[0], rtol=1e-6)
        # a false variant: halving the gain is caught by that maximiser
        assert abs(best[0]) > 0.5 * pos[0] * (1 + 1e-6)


def test_region_states_joint_bounds(readme_design: tuple[dict, Path]) -> None:
    doc, _ = readme_design
    region = doc["region"]
    gp, gs = region["gamma_position"], region["gamma_speed"]
    assert len(gp) == len(gs) == 2 and min(gp + gs) > 0
    # each joint's bound is at most the Euclidean gain's (|x_i| <= |x| <= gamma d), and the
    # position one at most what the energy ball gives K_lo = 30 I: g_w / sqrt(30)
    assert max(gp + gs) <= region["gamma"] * (1 + 1e-6)
    g_w = math.sqrt(region["beta"] / (4 * region["kappa"] * region["theta"] * region["c_p"]))
    assert max(gp) <= g_w / math.sqrt(30.0) * (1 + 1e-6)


def test_sublevel_gains_contain_the_sublevel_set() -> None:
    """|x_i| over {x^T P(K, H) x <= c}, for K >= K_lo and H <= h_max I: never above the bound."""
    from vimcert.conditions import Gains
    from vimcert.conditions.weighted_region import sublevel_gains

    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(30):
        n = int(rng.integers(1, 4))
        a = rng.normal(size=(n, n))
        k_lo = a @ a.T + np.eye(n)
        d = np.diag(rng.uniform(0.5, 5.0, n))
        eps = float(rng.uniform(0.01, 0.6))
        b = rng.normal(size=(n, n))
        h = b @ b.T + 0.3 * np.eye(n)
        h_max = float(np.linalg.eigvalsh(h)[-1])
        g = Gains(K0=k_lo, D=d, eps=eps, margin=0.1, theta=1.0)
        found = sublevel_gains(g, h_max, 1.0, np.diag(np.linalg.inv(h)))
        if found is None:
            continue
        checked += 1
        pos, vel = np.asarray(found[0]), np.asarray(found[1])
        k = k_lo + np.diag(rng.uniform(0.0, 3.0, n))  # a stiffness inside the envelope
        p = np.block([[k + eps * d, eps * h], [eps * h, h]])
        x = rng.normal(size=(3000, 2 * n))
        x /= np.sqrt(np.einsum("mi,ij,mj->m", x, p, x))[:, None]  # on x^T P x = 1
        assert np.all(np.abs(x[:, :n]) <= pos * (1 + 1e-9))
        assert np.all(np.abs(x[:, n:]) <= vel * (1 + 1e-9))
        # the exact maximiser of e_1 over {x^T P x <= 1} sits inside the bound, and for
        # K = K_lo, H = h_max I the bound is reached: halving it would be caught
        pinv = np.linalg.inv(p)
        assert math.sqrt(pinv[0, 0]) <= pos[0] * (1 + 1e-9)
    assert checked >= 10
    h = np.eye(1)
    g = Gains(K0=np.eye(1), D=np.eye(1), eps=0.5, margin=0.1, theta=1.0)
    pos, _vel = sublevel_gains(g, 1.0, 1.0, np.ones(1))  # type: ignore[misc]
    p = np.block([[np.eye(1) * 1.5, 0.5 * h], [0.5 * h, h]])
    assert math.isclose(math.sqrt(np.linalg.inv(p)[0, 0]), pos[0], rel_tol=1e-6)


def test_infeasible_reason_names_the_facet() -> None:
    from types import SimpleNamespace as S

    from vimcert.design.weighted_design import _reason

    speed = S(binding_facet="speed of joint 2 (vmax)", r_w2=36.0)
    text = _reason(speed, 55.92, 26.88)
    assert "speed of joint 2" in text and "36 J" in text and "2.08x that vmax" in text
    box = S(binding_facet="position of joint 1 (box edge)", r_w2=36.0)
    assert "vmax would" not in _reason(box, 55.92, 26.88)


@pytest.mark.slow  # the sampled bisection of the best load: about 20 s
def test_paper_task_infeasible_names_load_gains_and_reason(
    capsys: pytest.CaptureFixture[str],
) -> None:
    args = ("design", "--robot", "planar2", "--k-min", "180,120", "--wrench-max", "50,0")
    res = run_inproc(capsys, *args, "--vmax", "30", "--objective", "damping-only")
    assert_one_line_error(res, 1, "best achievable")
    line = res.stderr
    assert "D = diag(" in line and "physical reason" in line and "speed of joint 2" in line
