"""The derivation document: a faithful round trip, and a strict decoder.

The kernel judges what :mod:`vimcert.proof.decode` rebuilds, so the rebuilt derivation
must be the module's own (every expression equal and printed alike: the report typesets
them) and anything outside the format must be refused in one line, exit 2.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest
import sympy as sp
from conftest import run_inproc
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.test_kernel_fuzz import _build
from vimcert.errors import DerivationError
from vimcert.proof.child import execute
from vimcert.proof.declarations import Derivation
from vimcert.proof.decode import decode_document, parse_document
from vimcert.proof.decode_values import MAX_DEPTH
from vimcert.proof.document import encode_derivation
from vimcert.proof.loader import load, resolve


def _exprs(d: Derivation) -> list[Any]:
    out: list[Any] = []
    for t in d.theorems:
        out += [a.expr for a in t.assumptions]
        out += [e for pair in t.dynamics_eqs for e in pair]
        for s in t.steps:
            out.append(s.expr)
            for term in s.hint.terms if s.hint else ():
                out += [term.coeff, term.w, term.M, *(x for p in term.psd_by for x in p)]
    return out


def _same(a: Derivation, b: Derivation) -> None:
    ea, eb = _exprs(a), _exprs(b)
    assert len(ea) == len(eb)
    for x, y in zip(ea, eb, strict=True):
        assert x == y and sp.srepr(x) == sp.srepr(y), (x, y)
    assert a.tex == b.tex and a.report_spec == b.report_spec
    assert list(a.objects) == list(b.objects) and list(a.scalars.items()) == list(b.scalars.items())
    assert [(i.symmetric, i.definite, i.derivative) for i in a.objects.values()] == [
        (i.symmetric, i.definite, i.derivative) for i in b.objects.values()
    ]
    assert [(s.id, s.relation, s.ref, s.uses, s.note, s.label) for _, s in _steps(a)] == [
        (s.id, s.relation, s.ref, s.uses, s.note, s.label) for _, s in _steps(b)
    ]


def _steps(d: Derivation) -> list[Any]:
    return [(t, s) for t in d.theorems for s in t.steps]


@pytest.mark.parametrize("name", ["park-choi-2020", "corrected-iss"])
def test_a_shipped_derivation_round_trips_through_its_child(name: str) -> None:
    here = execute(resolve(name), name)  # the module run in this process, for comparison
    loaded = load(name)
    assert isinstance(here, Derivation)
    _same(here, loaded.derivation)
    assert loaded.document == encode_derivation(here)
    assert encode_derivation(decode_document(loaded.document, name)) == loaded.document


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_generated_derivations_round_trip(data: Any) -> None:
    P, relation, lhs, rhs, hint = data.draw(st.composite(lambda draw: _build(draw))())
    T = P.theorem("t")
    T.start("lhs", lhs)
    T.step("rhs", relation, rhs, hint=hint)
    doc = json.loads(json.dumps(encode_derivation(P)))
    _same(P, decode_document(doc, "fuzz"))


def _doc() -> dict[str, Any]:
    P = Derivation("demo")
    x = P.vector("x")
    a = P.scalar("a", gt=0)
    T = P.theorem("t")
    T.start("s0", x.T * x)
    T.step("s1", "<=", (1 + a) * x.T * x)
    return encode_derivation(P)


def _set(doc: dict[str, Any], path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    out = copy.deepcopy(doc)
    node = out
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return out


_STEP = ("theorems", 0, "steps", 1)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ((("version",), 2), "unsupported document version 2"),
        ((("format",), "other"), "not a vimcert derivation document"),
        (((*_STEP, "expr"), ["Eval", "__import__('os')"]), "unknown expression node 'Eval'"),
        (((*_STEP, "expr"), ["MatrixSymbol", "z"]), "unknown object 'z'"),
        (((*_STEP, "expr"), ["Symbol", "b"]), "unknown scalar 'b'"),
        (((*_STEP, "expr"), ["Rational", "0.1"]), "is not an exact number"),
        (((*_STEP, "relation"), ">="), "unknown relation '>='"),
        (((*_STEP, "ref"), "nowhere"), "unknown step 'nowhere'"),
        (((*_STEP, "extra"), 1), "unknown key 'extra'"),
        ((("objects", 0, "definite"), "indefinite"), "declaration of x was changed"),
        ((("objects", 0, "name"), "__class__"), "invalid name"),
        (
            ((*_STEP, "expr"), ["MatAdd", ["MatrixSymbol", "x"], ["Rational", "1"]]),
            "ill-formed MatAdd",
        ),
    ],
)
def test_the_decoder_refuses_what_is_outside_the_format(
    change: tuple[tuple[Any, ...], Any], message: str
) -> None:
    with pytest.raises(DerivationError, match=message.replace("(", r"\(")):
        decode_document(_set(_doc(), *change), "demo")


def test_the_decoder_refuses_deep_and_large_documents() -> None:
    deep: Any = ["MatrixSymbol", "x"]
    for _ in range(MAX_DEPTH + 5):
        deep = ["Transpose", deep]
    with pytest.raises(DerivationError, match="nested deeper"):
        decode_document(_set(_doc(), (*_STEP, "expr"), deep), "demo")
    with pytest.raises(DerivationError, match="nested too deeply"):
        parse_document(b"[" * 100_000 + b"]" * 100_000, "demo")
    with pytest.raises(DerivationError, match="larger than"):
        parse_document(b" " * (16 * 1024 * 1024 + 1), "demo")
    assert decode_document(_doc(), "demo").name == "demo"  # the unchanged document is fine


def _save(tmp: Path, doc: Any, raw: bytes | None = None) -> str:
    f = tmp / "saved.json"
    f.write_bytes(raw if raw is not None else json.dumps(doc).encode())
    return str(f)


def test_a_saved_document_is_checked_like_its_module(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    saved = tmp_path / "ci.json"
    r = run_inproc(capsys, "derive", "corrected-iss", "--json", "--save-derivation", str(saved))
    assert r.code == 0, r.stderr
    first = r.json()
    again = run_inproc(capsys, "derive", str(saved), "--json")
    assert again.code == 0, again.stderr
    second = again.json()
    assert first["derivation_sha256"] == second["derivation_sha256"]
    assert [s["verdict"] for s in first["steps"]] == [s["verdict"] for s in second["steps"]]
    # a false variant: the saved claim changed by hand is judged as written
    doc = json.loads(saved.read_text())
    step = doc["theorems"][0]["steps"][3]
    assert step["id"] == "V-lower"
    step["expr"] = ["MatMul", ["Rational", "-1"], step["expr"]]  # an exact counterexample
    step["hint"] = None
    r = run_inproc(capsys, "derive", _save(tmp_path, doc), "--json")
    assert r.code == 1
    assert next(s for s in r.json()["steps"] if s["id"] == "V-lower")["verdict"] == "refuted"


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        (b"not json", "not a derivation document"),
        (b'{"format": "vimcert-derivation", "version": 1}', "missing key"),
        (b"[]", "not a vimcert derivation document"),
    ],
)
def test_a_bad_saved_document_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], raw: bytes, message: str
) -> None:
    r = run_inproc(capsys, "derive", _save(tmp_path, None, raw), "--json")
    assert r.code == 2
    text = r.json()["error"]["message"]
    assert message in text and "\n" not in text


@pytest.mark.parametrize(
    ("tail", "message"),
    [
        ("import os\nos._exit(3)", "exited with code 3"),
        ("import os, signal\nos.kill(os.getpid(), signal.SIGKILL)", "killed by signal 9"),
        ("import os\nos.write(3, b'garbage')\nos._exit(0)", "not a derivation document"),
        ("import os\nos.close(3)", "exited with code 1"),
        ("import os\nos.close(3)\nos._exit(0)", "sent no document"),
    ],
)
def test_a_child_that_misbehaves_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], tail: str, message: str
) -> None:
    body = (
        "from vimcert.proof import Derivation\nP = Derivation('c')\nx = P.vector('x')\n"
        "T = P.theorem('t')\nT.start('a', x.T * x)\nT.step('b', '=', 2 * x.T * x)\n" + tail
    )
    f = tmp_path / "child.py"
    f.write_text(body)
    r = run_inproc(capsys, "derive", str(f), "--json")
    assert r.code == 2, r.stdout
    text = r.json()["error"]["message"]
    assert message in text and "\n" not in text


@pytest.mark.parametrize("target", ["/dev/null", "{tmp}/no/dir.json", "{tmp}"])
def test_a_bad_save_target_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], target: str
) -> None:
    path = target.format(tmp=tmp_path)
    r = run_inproc(capsys, "derive", "corrected-iss", "--json", "--save-derivation", path)
    assert r.code == 2, r.stderr
    assert r.json()["error"]["message"].startswith("--save-derivation")
    good = tmp_path / "ok.json"  # the true variant writes the document
    assert run_inproc(capsys, "derive", "corrected-iss", "--save-derivation", str(good)).code == 0
    assert json.loads(good.read_text())["format"] == "vimcert-derivation"
