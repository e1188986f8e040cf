"""What each command's exit code means: one table, printed by ``--help`` and the contract page.

The rule behind every row: **0** means the command's question was answered "yes" (every
step verified, every bound certified, the counterexample found and re-checked, the report
written), **1** means it was answered "no" (a check the command ran failed), and 2, 3 and 4
mean there is no answer: bad input or an interrupt, a vimcert bug, a stdout that cannot be
written. ``docs/cli-contract.md`` shows :func:`markdown_table` (a test keeps them equal) and
each ``vimcert CMD --help`` ends with :func:`epilog`.

Examples
--------
>>> EXIT_CODES["refute"][0]
'refuted: a counterexample was found and re-checked (hypotheses hold, growth holds at dt/2)'
>>> sorted(EXIT_CODES["bench"])
[0, 1, 2, 3, 4]
"""

from __future__ import annotations

__all__ = ["COMMON", "EXIT_CODES", "epilog", "markdown_table"]

#: The codes that mean "no answer", the same for every command.
COMMON: dict[int, str] = {
    2: "bad input (a file, a flag, a name; one line on stderr) or interrupted (SIGINT)",
    3: "an internal error: a vimcert bug (rerun with VIMCERT_DEBUG=1 for the traceback)",
    4: "stdout could not be written (a full disk, a closed pipe): the environment's fault",
}

#: command -> {code: meaning}; the codes 2, 3 and 4 come from :data:`COMMON`.
EXIT_CODES: dict[str, dict[int, str]] = {
    "derive": {
        0: "every step is verified by the proof kernel and every theorem proven",
        1: "a step is not verified, or a theorem not proven (no steps, or assumptions not shown "
        "consistent)",
    },
    "replay": {
        0: "every verified step's record replays, bound to its step's statement",
        1: "a record is rejected (it does not replay, or it belongs to another statement)",
    },
    "bounds": {
        0: "every quantity's bound is certified",
        1: "a bound is not certified within the budget",
    },
    "design": {
        0: "the designed gains are certified (and, with --simulate, no scenario broke them)",
        1: "not certified: infeasible, stopped by a budget, or a --simulate scenario failed",
    },
    "verify": {
        0: "every certificate in the gains file holds (and its requirement is met)",
        1: "a certificate fails, or with --simulate a scenario exceeds its bound or diverges",
    },
    "simulate": {
        0: "the run completed and every check held on every sample",
        1: "a check failed along the run (park-choi-fig3: rule (26) breaks condition (12))",
    },
    "refute": {
        0: "refuted: a counterexample was found and re-checked (hypotheses hold, growth "
        "holds at dt/2)",
        1: "not refuted within the search (never a proof that the theorem holds)",
    },
    "report": {
        0: "the whole report was written (its verdicts are findings inside it)",
        1: "the report was written, but a section could not be built (the reason is printed)",
    },
    "bench": {
        0: "every figure was measured (a missed target is reported, not a failure)",
        1: "a measurement failed (no finite value), or with --strict a target was missed",
    },
    "export": {
        0: "the export was written",
    },
    "list": {
        0: "the names were listed",
    },
}

for _rows in EXIT_CODES.values():
    _rows.update(COMMON)


def epilog(command: str) -> str:
    r"""The exit-code block that ends ``vimcert COMMAND --help`` (``\b``: click keeps the lines).

    Examples
    --------
    >>> epilog("list").splitlines()[:3]
    ['\x08', 'Exit codes:', '  0  the names were listed']
    """
    rows = [f"  {code}  {meaning}" for code, meaning in sorted(EXIT_CODES[command].items())]
    return "\n".join(["\b", "Exit codes:", *rows])


def markdown_table() -> str:
    """Every command's codes as one Markdown table (the block in ``docs/cli-contract.md``)."""
    lines = ["| command | code | meaning |", "|---------|------|---------|"]
    for command, rows in EXIT_CODES.items():
        for code, meaning in sorted(rows.items()):
            if code in COMMON:
                continue
            lines.append(f"| `{command}` | {code} | {meaning} |")
    lines.append("| every command | 2 | " + COMMON[2] + " |")
    lines.append("| every command | 3 | " + COMMON[3] + " |")
    lines.append("| every command | 4 | " + COMMON[4] + " |")
    return "\n".join(lines)
