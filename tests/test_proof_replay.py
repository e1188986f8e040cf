"""An independent checker replays the evidence record of every verified step.

The checker (:mod:`vimcert.proof.replay`, run by ``vimcert replay``) reads only the
``vimcert derive --json`` document and the saved derivation document, and uses plain
SymPy: no kernel module. For each verified step it re-derives the form from the step's
sides *as the derivation document states them*, re-applies the recorded substitutions and
changes of variables, counts the summation indices with its own walk, evaluates with
SymPy's explicit matrices at the recorded dimension, and for a certificate replays each
term's sign argument and PSD reason. Every record carries the hashes of the document and
of its step's statement, so a record moved to another step is rejected.
"""

from __future__ import annotations

import copy
import functools
import json
from pathlib import Path
from typing import Any

import pytest
from conftest import run_inproc, run_main

from vimcert.proof.replay import replay, replay_identity, replay_sign
from vimcert.proof.srepr import ReprError, parse


@functools.cache
def _audit(name: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """The derive document of a shipped derivation and its saved derivation document."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        saved = Path(tmp) / "d.json"
        r = run_main("derive", name, "--json", "--save-derivation", str(saved))
        assert r.code in (0, 1), r.stderr
        return r.json(), json.loads(saved.read_text())


@functools.cache
def _replayed(name: str) -> tuple[int, dict[str, Any]]:
    """``vimcert replay --json`` of :func:`_audit`'s two documents: its exit code and its
    JSON (one run per derivation, shared by the API and the command tests)."""
    import tempfile

    doc, derivation = _audit(name)
    with tempfile.TemporaryDirectory() as tmp:
        recs, der = Path(tmp) / "records.json", Path(tmp) / "derivation.json"
        recs.write_text(json.dumps(doc))
        der.write_text(json.dumps(derivation))
        r = run_main("replay", str(recs), str(der), "--json")
        return r.code, r.json()


@pytest.mark.parametrize("name", ["park-choi-2020", "corrected-iss"])
def test_every_verified_step_replays(name: str) -> None:
    doc, _ = _audit(name)
    code, out = _replayed(name)
    results = out["steps"]
    assert [r["step"] for r in results] == [s["id"] for s in doc["steps"]]
    assert all(r["outcome"] != "rejected" for r in results), [r for r in results if r["reason"]]
    assert code == 0 and out["ok"] and out["rejected"] == 0
    replayed = [r for r in results if r["outcome"] == "replayed"]
    assert len(replayed) == sum(s["verdict"] == "verified" for s in doc["steps"]) > 3
    assert out["replayed"] == len(replayed)


def test_the_checker_rejects_a_tampered_record() -> None:
    """The checker can fail: a record with a too small dimension or a changed sign."""
    from vimcert.proof.replay import ReplayError

    doc, derivation = _audit("park-choi-2020")
    steps = {s["id"]: s for s in doc["steps"]}
    decl = {"objects": {o["name"]: o for o in derivation["objects"]}, "norms": {"|x2|^2": "x2"}}
    rec = dict(steps["eq28"]["record"], dimension=1)
    with pytest.raises(ReplayError):
        replay_identity(rec, decl)
    term = steps["eq34"]["record"]["terms"][0]
    with pytest.raises(ReplayError):  # (1 - alpha)/2 claimed for alpha in a range without it
        replay_sign(
            parse(term["c"]),
            "pos",
            term["sign_argument"],
            {"alpha": {"lo": "0", "hi": "2", "lo_closed": False, "hi_closed": False}},
        )
    bad = copy.deepcopy(doc)
    next(s for s in bad["steps"] if s["id"] == "eq28")["record"]["dimension"] = 1
    out = {r.step: r for r in replay(_only(bad, "eq27", "eq28"), derivation)}
    assert out["eq28"].outcome == "rejected" and out["eq27"].outcome == "replayed"


def _only(doc: dict[str, Any], *ids: str) -> dict[str, Any]:
    """``doc`` with only the step records ``ids``: :func:`replay` judges each record on its
    own, so a test about some records replays those (the full document replays in
    :func:`test_every_verified_step_replays` and the replay command's first run)."""
    return {**doc, "steps": [s for s in doc["steps"] if s["id"] in ids]}


def _moved(doc: dict[str, Any], rehash: bool, derivation: dict[str, Any]) -> dict[str, Any]:
    """eq18 (refuted) given eq17's sides, record and "verified"; with ``rehash`` the
    forger also writes eq18's own statement hash into the record."""
    from vimcert.proof.document import sha256, statement

    out = copy.deepcopy(doc)
    steps = {s["id"]: s for s in out["steps"]}
    src, dst = steps["eq17"], steps["eq18"]
    for key in ("lhs", "rhs", "record", "verdict", "chain", "evidence"):
        dst[key] = copy.deepcopy(src[key])
    if rehash:
        dst["record"]["statement_sha256"] = sha256(statement(derivation, "eq18"))
    return out


#: The forger who also rewrites the statement hash (the harder case) runs by default; the
#: plain move is caught by ``test_the_replay_command`` too, and runs here as the slow twin.
@pytest.mark.parametrize("rehash", [True])
def test_a_record_moved_to_another_step_is_rejected(rehash: bool) -> None:
    doc, derivation = _audit("park-choi-2020")
    moved = _only(_moved(doc, rehash, derivation), "eq17", "eq18")
    out = {r.step: r for r in replay(moved, derivation)}
    assert out["eq18"].outcome == "rejected", out["eq18"]
    assert out["eq17"].outcome == "replayed"  # the record in its own place still replays
    why = "another statement" if not rehash else "not about this step's sides"
    assert why in out["eq18"].reason


@pytest.mark.slow
def test_a_record_moved_without_its_hash_is_rejected() -> None:
    test_a_record_moved_to_another_step_is_rejected(rehash=False)


def test_the_replay_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    doc, derivation = _audit("park-choi-2020")
    code, out = _replayed("park-choi-2020")  # the whole document, as the command's true case
    assert code == 0
    assert out["rejected"] == 0 and out["replayed"] > 10
    recs, der = tmp_path / "records.json", tmp_path / "derivation.json"
    der.write_text(json.dumps(derivation))
    recs.write_text(json.dumps(_only(_moved(doc, False, derivation), "eq17", "eq18")))
    r = run_inproc(capsys, "replay", str(recs), str(der), "--json")
    assert r.code == 1 and r.json()["rejected"] == 1 and r.json()["replayed"] == 1
    recs.write_text(json.dumps(_moved(doc, False, derivation)))
    # another derivation's document: every record is rejected
    other = copy.deepcopy(derivation)
    other["title"] = "edited"
    der.write_text(json.dumps(other))
    r = run_inproc(capsys, "replay", str(recs), str(der), "--json")
    assert r.code == 1 and r.json()["rejected"] == len(doc["steps"])
    der.write_text("{}")
    r = run_inproc(capsys, "replay", str(recs), str(der), "--json")
    assert r.code == 2 and "\n" not in r.json()["error"]["message"]


@pytest.mark.parametrize(
    "text",
    [
        "__import__('os').system('false')",
        "Symbol('a').__class__",
        "MatAdd(*[Symbol('a')])",
        "(lambda: 1)()",
        "Symbol('a', evaluate=eval)",
    ],
)
def test_the_record_parser_never_evaluates_code(text: str) -> None:
    with pytest.raises(ReprError):
        parse(text)
