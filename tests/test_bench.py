"""`vimcert bench`'s registry: unknown areas are bad input, absent areas are left out."""

from __future__ import annotations

import importlib
import sys
import types

import pytest
from conftest import assert_one_line_error, run_inproc

import vimcert.bench as bench
from vimcert.bench import Figure, run_figures
from vimcert.errors import InputError


def test_every_area_module_has_figures() -> None:
    for area in bench.AREAS:
        module = importlib.import_module(f"vimcert.bench.{area}")
        assert callable(module.figures), area


def test_unknown_area_is_an_input_error() -> None:
    with pytest.raises(InputError, match="unknown bench area 'speed'"):
        run_figures(["proof", "speed"])


def test_absent_area_module_is_left_out(monkeypatch: pytest.MonkeyPatch) -> None:
    fake = types.ModuleType("vimcert.bench.fake")
    fake.figures = lambda quick: [Figure("fake", 1.0, "s", peer="peer", peer_value=2.0)]  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "vimcert.bench.fake", fake)
    monkeypatch.setattr(bench, "AREAS", (*bench.AREAS, "fake", "absent"))
    seen: list[str] = []
    figs = run_figures(["fake", "absent"], progress=lambda d, t, what: seen.append(what))
    assert [f.name for f in figs] == ["fake"] and figs[0].ratio == 0.5
    assert seen == ["bench fake", "bench absent", "bench done"]


def test_a_missing_dependency_of_an_area_is_not_hidden(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(name: str) -> types.ModuleType:
        raise ModuleNotFoundError("No module named 'pinocchio'", name="pinocchio")

    monkeypatch.setattr(bench.importlib, "import_module", broken)
    with pytest.raises(ModuleNotFoundError, match="pinocchio"):
        run_figures(["dynamics"])


def test_cli_rejects_an_unknown_area_in_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    result = run_inproc(capsys, "bench", "--area", "speed")
    assert_one_line_error(result, 2, "unknown bench area")
