"""The README's numbers come from its commands: each block marked ``<!-- check -->`` is run.

A marked block is a ``console`` block of ``$ vimcert ...`` lines, each followed by what the
README shows it printing (often an excerpt, or ``| tail -N``). The test runs every command
in process, from a scratch directory where ``examples/`` is the repository's, and checks
what can be checked on any machine:

* the exit code, when the line's comment states one (``# exit code 1``, ``exit 0``);
* every number the README shows is printed by the command, as often as the README shows
  it; wall-clock figures (``0.42 s``) are left out, they differ by machine and load.

``<!-- check slow -->`` marks a block that takes minutes; it runs with ``pytest -m slow``.
"""

from __future__ import annotations

import re
import shlex
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import pytest
from conftest import ROOT, run_inproc

README = ROOT / "README.md"
MARK = re.compile(r"^<!-- check( slow)? -->$")
#: A number as the tables print it (1e-06, 0.603553, 32000, 81.8, -16).
NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")
#: Wall-clock figures and rich's elapsed times: not reproducible, not compared.
WALL = re.compile(r"-?\d+(?:\.\d+)? s\b(?!/)")


@dataclass(frozen=True)
class Command:
    """One ``$ ...`` line of a checked block and what the README shows after it."""

    line: int
    text: str
    env: dict[str, str]
    argv: list[str]
    exit_code: int | None
    shown: list[str]


@dataclass(frozen=True)
class Block:
    """A checked block: its commands run in order in one scratch directory."""

    line: int
    commands: list[Command]
    slow: bool


def _command(line: int, text: str, shown: list[str]) -> Command:
    comment = text.split("  #", 1)[1] if "  #" in text else ""
    code = re.search(r"exit(?: code)? (\d)", comment)
    words = shlex.split(text.split("  #", 1)[0].split("|", 1)[0])
    env = {}
    while words and re.fullmatch(r"[A-Z_]+=\S*", words[0]):
        key, value = words.pop(0).split("=", 1)
        env[key] = value
    assert words and words[0] == "vimcert", f"README.md:{line}: not a vimcert command: {text}"
    return Command(line, text, env, words[1:], int(code[1]) if code else None, shown)


def checked_blocks(path: Path = README) -> list[Block]:
    """Every marked block, in order."""
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks: list[Block] = []
    for i, line in enumerate(lines):
        mark = MARK.match(line.strip())
        if not mark:
            continue
        assert lines[i + 1].startswith("```console"), f"README.md:{i + 1}: mark a console block"
        commands: list[Command] = []
        j, current, shown = i + 2, None, []
        while not lines[j].startswith("```"):
            text = lines[j]
            if text.startswith("$ "):
                if current is not None:
                    commands.append(_command(*current, shown))
                current, shown = (j + 1, text[2:]), []
                while text.endswith("\\"):  # a continued command line
                    j += 1
                    text = lines[j]
                    current = (current[0], current[1].rstrip("\\") + " " + text.strip())
            else:
                shown.append(text)
            j += 1
        if current is not None:
            commands.append(_command(*current, shown))
        blocks.append(Block(i + 1, commands, bool(mark[1])))
    return blocks


def numbers(lines: list[str]) -> Counter[str]:
    """The numbers in ``lines``, wall-clock figures left out."""
    found: Counter[str] = Counter()
    for line in lines:
        found.update(NUMBER.findall(WALL.sub(" ", line)))
    return found


def _cases() -> list[object]:
    return [
        pytest.param(block, id=f"line{block.line}", marks=[pytest.mark.slow] if block.slow else [])
        for block in checked_blocks()
    ]


def test_the_readme_has_checked_blocks() -> None:
    blocks = checked_blocks()
    assert len(blocks) >= 3 and all(block.commands for block in blocks)
    assert any(b.slow for b in blocks) and any(not b.slow for b in blocks)


def test_numbers_are_compared_and_wall_times_are_not() -> None:
    shown = ["total 0.42 s, |qdot_i| <= [2, 2] rad/s, margin 34.146 (need 0), 1e-06"]
    assert numbers(shown) == Counter({"2": 2, "34.146": 1, "0": 1, "1e-06": 1})
    # the false variant: a changed figure is missing from what the command printed
    assert numbers(["margin 34.147"]) - numbers(shown) == Counter({"34.147": 1})


def _share_the_audit(monkeypatch: pytest.MonkeyPatch) -> None:
    """``derive park-choi-2020`` prints the audit the other tests compute once per process
    (:func:`report_support.engine_audit`, the same kernel call), not a second one."""
    from report_support import engine_audit

    import vimcert.proof

    real, shared = vimcert.proof.audit, engine_audit()  # computed before the patch

    def audit(derivation: str, step: str | None = None, **kwargs: object) -> object:
        if derivation == "park-choi-2020" and step is None:
            return shared
        return real(derivation, step=step, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(vimcert.proof, "audit", audit)


@pytest.mark.parametrize("block", _cases())
def test_a_readme_block_prints_what_the_readme_shows(
    block: Block,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    tmp_path: Path,
) -> None:
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    monkeypatch.chdir(tmp_path)
    _share_the_audit(monkeypatch)
    for command in block.commands:
        with monkeypatch.context() as env:
            for key, value in command.env.items():
                env.setenv(key, value)
            res = run_inproc(capsys, *command.argv)
        where = f"README.md:{command.line}: {command.text}"
        if command.exit_code is not None:
            assert res.code == command.exit_code, (where, res.code, res.stderr[-2000:])
        else:
            assert res.code in (0, 1), (where, res.code, res.stderr[-2000:])
        printed = (res.stdout + "\n" + res.stderr).splitlines()
        missing = numbers(command.shown) - numbers(printed)
        assert not missing, (
            f"{where}: the README shows numbers the command does not print: {missing}"
        )
