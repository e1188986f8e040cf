"""`vimcert replay`: re-check the evidence of a derive run against the derivation it judged."""

from __future__ import annotations

import click
from rich.console import Console
from rich.table import Table

from vimcert.cli._common import emit, json_option

__all__ = ["replay"]

_STYLE = {"replayed": "green", "bound": "cyan", "rejected": "bold red"}


@click.command()
@click.argument("records", metavar="RECORDS.json")
@click.argument("derivation", metavar="DERIVATION.json")
@json_option
def replay(records: str, derivation: str, as_json: bool) -> None:
    """Re-check the evidence records of a derive run against its saved derivation.

    RECORDS.json is the output of `vimcert derive X --json`, DERIVATION.json that of `vimcert
    derive X --save-derivation DERIVATION.json`; an independent plain-SymPy checker replays
    each record.

    Every record must be bound to its step's statement in DERIVATION.json (hashes of the
    document and of the step), and every verified step's record must replay. Exits 0 when
    all do, 1 when a record is rejected, 2 on an unreadable or malformed file.
    """
    from vimcert.errors import DerivationError
    from vimcert.proof.decode import MAX_BYTES, decode_document, parse_document
    from vimcert.proof.replay import replay as replay_records

    def read(path: str) -> object:
        try:
            with open(path, "rb") as handle:
                data = handle.read(MAX_BYTES + 1)
        except OSError as exc:
            raise DerivationError(path, f"cannot read: {exc.strerror or exc}") from exc
        return parse_document(data, path)

    recs, doc = read(records), read(derivation)
    decode_document(doc, derivation)  # well-formed, as the checking process would accept it
    if type(recs) is not dict or type(recs.get("steps")) is not list:
        raise DerivationError(records, "not a `vimcert derive --json` document (no steps)")
    if not all(type(s) is dict for s in recs["steps"]):
        raise DerivationError(records, "a step record is not an object")
    assert isinstance(doc, dict)
    results = replay_records(recs, doc)
    ok = bool(results) and all(r.outcome != "rejected" for r in results)
    replayed = sum(r.outcome == "replayed" for r in results)
    rejected = sum(r.outcome == "rejected" for r in results)
    payload = {
        "records": records,
        "derivation": derivation,
        "ok": ok,
        "steps": [r.to_dict() for r in results],
        "replayed": replayed,
        "rejected": rejected,
    }

    def human(console: Console) -> None:
        table = Table(title=f"vimcert replay {records} against {derivation}")
        for col in ("step", "verdict", "record", "why"):
            table.add_column(col, overflow="fold")
        for r in results:
            table.add_row(r.step, r.verdict, f"[{_STYLE[r.outcome]}]{r.outcome}[/]", r.reason)
        console.print(table)
        console.print(
            f"{replayed} replayed, {rejected} rejected, "
            f"{len(results) - replayed - rejected} bound (not verified)"
        )

    emit(payload, ok, as_json, human)
