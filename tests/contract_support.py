"""The CLI contract as a checkable property, and hypothesis strategies of hostile inputs.

Used two ways by ``test_cli_contract.py``:

* as a script (``python tests/contract_support.py N SEED OUT``) in one child process under a
  2 GB address-space limit, which runs N generated cases through :func:`vimcert.cli.main`
  in-process (captured streams, SystemExit caught, a per-case alarm) and writes a JSON
  summary; process start-up is paid once for all N cases;
* imported, for the same strategies in a few real ``python -m vimcert`` subprocesses.

A case is a command line plus the files it reads, made by mutating a valid gains file, a
valid scenario or a valid flag: types, shapes, magnitudes, encodings, truncation, alias
bombs, oversized files and FIFOs.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import signal
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

#: Wall-clock bound of one case (every case is given --budget 2 where the command has one).
CASE_TIMEOUT_S = 30.0
#: Address-space limit of the child processes.
MEMORY_LIMIT_BYTES = 2 << 30

GAINS = yaml.safe_load((EXAMPLES / "park-choi-2link.yaml").read_text())
SCENARIO = {
    **yaml.safe_load((EXAMPLES / "scenario-park-choi-fig3.yaml").read_text()),
    "t_end": 0.02,
}

# --- values a hostile or careless user puts where a number, list or matrix belongs --------

_WEIRD_SCALARS: list[Any] = [
    None,
    True,
    "abc",
    "180",
    "",
    0,
    -1,
    -5,
    1e-300,
    1e308,
    -1e308,
    float("inf"),
    float("-inf"),
    float("nan"),
    10**400,
    2**64,
    0.5,
    3,
    1e9,
    {"a": 1},
    [],
    [[]],
]
weird_scalar = st.sampled_from(_WEIRD_SCALARS) | st.floats(allow_nan=True, allow_infinity=True)


def _matrix_of(n: int, m: int, value: Any) -> list[list[Any]]:
    return [[value if i == j else 0.0 for j in range(m)] for i in range(n)]


weird_matrix = st.one_of(
    weird_scalar,
    st.builds(_matrix_of, st.integers(0, 4), st.integers(0, 4), weird_scalar),
    st.builds(_matrix_of, st.just(2), st.just(2), st.sampled_from([1e-300, 1e308, 1e12, -3.0])),
    st.just([[1.0, 0.5], [0.0, 1.0]]),  # not symmetric
    st.just([1.0, [1.0]]),  # ragged
    st.builds(lambda k: [[1.0] * k] * k, st.sampled_from([3, 65, 300])),  # wrong size, big
    st.lists(weird_scalar, max_size=4),
)


def _set_path(doc: Any, path: list[Any], value: Any) -> Any:
    if not path:
        return value
    head, rest = path[0], path[1:]
    if isinstance(doc, dict) and head in doc:
        return {**doc, head: _set_path(doc[head], rest, value)}
    if isinstance(doc, list) and isinstance(head, int) and 0 <= head < len(doc):
        return [*doc[:head], _set_path(doc[head], rest, value), *doc[head + 1 :]]
    return doc


def _paths(doc: Any, prefix: list[Any] | None = None) -> list[list[Any]]:
    prefix = prefix or []
    out = [prefix]
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += _paths(v, [*prefix, k])
    elif isinstance(doc, list):
        for i, v in enumerate(doc[:6]):
            out += _paths(v, [*prefix, i])
    return out


@st.composite
def mutated_document(draw: st.DrawFn, base: dict[str, Any]) -> Any:
    """A deep mutation of ``base``: set a value anywhere, drop or add keys."""
    doc: Any = base
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["set", "matrix", "drop", "add"]))
        paths = _paths(doc)
        if kind == "set":
            doc = _set_path(doc, draw(st.sampled_from(paths)), draw(weird_scalar))
        elif kind == "matrix":
            key = draw(st.sampled_from(["K0", "D", "q0", "alpha", "t_end", "dt", "targets"]))
            if isinstance(doc, dict):
                doc = {**doc, key: draw(weird_matrix)}
        elif kind == "drop" and isinstance(doc, dict) and doc:
            key = draw(st.sampled_from(sorted(doc)))
            doc = {k: v for k, v in doc.items() if k != key}
        elif kind == "add" and isinstance(doc, dict):
            doc = {**doc, draw(st.sampled_from(["bogus", "K_lo", "K_hi", "eps", "margin"])): 1.0}
    return doc


def _dump(doc: Any) -> str:
    try:
        return yaml.safe_dump(doc, sort_keys=False)
    except yaml.YAMLError:
        return json.dumps(doc, default=str)


_BOMB = "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n" + "".join(
    f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
    for p, c in zip("abcdefgh", "bcdefghi")
)


@st.composite
def file_bytes(draw: st.DrawFn, base: dict[str, Any]) -> bytes | str:
    """The bytes of an input file, or ``"<fifo>"``/``"<dir>"`` for a special file."""
    kind = draw(
        st.sampled_from(
            ["mutated"] * 6
            + ["physical"] * 2
            + ["truncated", "latin1", "random", "bomb", "huge", "deep", "fifo", "dir", "bom"]
        )
    )
    if kind == "physical":  # valid but arbitrary gains: certified (0) or not (1)
        gain = st.sampled_from([1e-3, 0.05, 1.0, 20.0, 180.0, 1e4])
        doc = {**base, "K0": [draw(gain), draw(gain)], "D": [draw(gain), draw(gain)]}
        return _dump(doc).encode()
    text = _dump(draw(mutated_document(base)) if kind == "mutated" else base)
    if kind == "truncated":
        return text.encode()[: draw(st.integers(0, len(text)))]
    if kind == "latin1":
        return ("# caf\xe9 gains\n" + text).encode("latin-1")
    if kind == "random":
        return draw(st.binary(min_size=1, max_size=200))
    if kind == "bomb":
        return (text + _BOMB).encode()
    if kind == "huge":
        return text.encode() + b"# " + b"x" * (1 << 20) + b"\n"
    if kind == "deep":
        return (text + "deep: " + "[" * 5000 + "]" * 5000 + "\n").encode()
    if kind == "bom":
        return b"\xef\xbb\xbf" + text.encode()
    if kind in ("fifo", "dir"):
        return f"<{kind}>"
    return text.encode()


# --- flags -------------------------------------------------------------------------------

_FLAG_VALUES = [
    "0",
    "-1",
    "-5",
    "1",
    "3",
    "0.5",
    "1e9",
    "1e-300",
    "5e-324",
    "1e-9",
    "0.999999",
    "1.0000001",
    "1e400",
    "inf",
    "-inf",
    "nan",
    "abc",
    "",
    "1e3",
    "100000000000000000000",
    "0x10",
    "1,2",
]


def _real(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def _int(text: str) -> int | None:
    try:
        return int(text, 10)
    except ValueError:
        return None


def _in(x: float | None, lo: float, hi: float, lo_open: bool, hi_open: bool) -> bool:
    if x is None or not math.isfinite(x):
        return False
    return (x > lo if lo_open else x >= lo) and (x < hi if hi_open else x <= hi)


def _zero_or(x: float | None, tiny: float, hi: float) -> bool:
    return x == 0 or _in(x, tiny, hi, False, False)


#: The documented rule of every numeric flag (docs/cli-contract.md), written out again here
#: independently of vimcert.inputs: command -> option -> accepts(text).
FLAG_RULES: dict[str, dict[str, Any]] = {
    "design": {
        "--samples": lambda t: _in(_int(t), 1, 1e5, False, False),
        "--seed": lambda t: _in(_int(t), 0, 2**32 - 1, False, False),
        "--max-iterations": lambda t: _in(_int(t), 1, 1000, False, False),
        "--tol": lambda t: _in(_real(t), 1e-12, 1, False, True),
        "--budget": lambda t: _in(_real(t), 1e-3, 1e6, False, False),
        "--kdot-max": lambda t: _zero_or(_real(t), 1e-9, 1e6),
        "--damping-min": lambda t: _zero_or(_real(t), 1e-9, 1e8),
        "--d-max": lambda t: _in(_real(t), 1e-9, 1e8, False, False),
        "--margin": lambda t: _zero_or(_real(t), 1e-9, 1e8),
        "--alpha": lambda t: _in(_real(t), 1e-6, 1 - 1e-6, False, False),
        "--eps": lambda t: _in(_real(t), 1e-9, 1e6, False, False),
        "--weight": lambda t: _in(_real(t), 1e-9, 1e6, False, False),
    },
    "verify": {
        "--tol": lambda t: _in(_real(t), 1e-12, 1, False, True),
        "--budget": lambda t: _in(_real(t), 1e-3, 1e6, False, False),
    },
    "bounds": {
        "--tol": lambda t: _in(_real(t), 1e-12, 1, False, True),
        "--budget": lambda t: _in(_real(t), 1e-3, 1e6, False, False),
    },
    "simulate": {
        "--dt": lambda t: _in(_real(t), 1e-9, 1e6, False, False),
        "--t-end": lambda t: _in(_real(t), 1e-9, 1e6, False, False),
    },
    "refute": {
        "--alpha": lambda t: _in(_real(t), 1e-6, 1 - 1e-6, False, False),
        "--damping": lambda t: _in(_real(t), 1e-9, 1e8, False, False),
        "--target-growth": lambda t: _in(_real(t), 1.000001, 1e12, False, False),
    },
}

#: Arguments after which a command fails fast (exit 2) once its flags are parsed.
_FAIL_FAST = {
    "design": ["--robot", "no-such-robot"],
    "verify": ["missing-gains.yaml"],
    "bounds": ["--robot", "no-such-robot"],
    "simulate": ["--scenario", "no-such-scenario"],
    "refute": ["no-such/theorem"],
}


@dataclass
class Case:
    """One generated command line and the files it needs."""

    argv: list[str]
    files: dict[str, bytes | str] = field(default_factory=dict)
    #: For flag cases: what the single stderr line must, or must not, contain.
    expect_in_error: str | None = None
    expect_not_in_error: str | None = None
    expect_code: int | None = None


@st.composite
def flag_case(draw: st.DrawFn) -> Case:
    command = draw(st.sampled_from(sorted(FLAG_RULES)))
    option = draw(st.sampled_from(sorted(FLAG_RULES[command])))
    value = draw(st.sampled_from(_FLAG_VALUES) | st.floats().map(repr))
    tail = _FAIL_FAST[command]
    valid = FLAG_RULES[command][option](value)
    as_json = draw(st.booleans())
    argv = [command, f"{option}={value}", *tail] + (["--json"] if as_json else [])
    # an invalid value is a usage error naming its option; a valid one is accepted, and the
    # command then fails on its bad robot/file/scenario/theorem instead
    if valid:
        return Case(argv, {}, expect_not_in_error="Invalid value", expect_code=2)
    return Case(argv, {}, expect_in_error=f"Invalid value for '{option}'", expect_code=2)


@st.composite
def gains_case(draw: st.DrawFn) -> Case:
    data = draw(file_bytes(GAINS))
    argv = ["verify", "gains.yaml", "--no-bisect", "--budget", "2"]
    if draw(st.booleans()):
        argv.append("--json")
    return Case(argv, {"gains.yaml": data})


@st.composite
def scenario_case(draw: st.DrawFn) -> Case:
    data = draw(file_bytes(SCENARIO))
    backend = draw(st.sampled_from(["pinocchio", "casadi", "auto"]))
    argv = ["simulate", "--scenario", "scenario.yaml", "--backend", backend]
    if draw(st.booleans()):
        argv.append("--json")
    return Case(argv, {"scenario.yaml": data})


any_case = st.one_of(flag_case(), flag_case(), gains_case(), gains_case(), scenario_case())


# --- running a case and checking the contract ------------------------------------------------


@dataclass(frozen=True)
class Outcome:
    """What one run of the CLI did."""

    code: int
    stdout: str
    stderr: str
    seconds: float


def materialise(case: Case, where: Path) -> None:
    """Create the case's files (FIFOs and directories for the special markers)."""
    for name, data in case.files.items():
        path = where / name
        if data == "<fifo>":
            os.mkfifo(path)
        elif data == "<dir>":
            path.mkdir()
        else:
            assert isinstance(data, bytes)
            path.write_bytes(data)


class CaseTimeout(BaseException):
    """A case ran past :data:`CASE_TIMEOUT_S` (a BaseException: no handler may swallow it)."""


def _alarm(signum: int, frame: Any) -> None:
    raise CaseTimeout()


def run_in_process(argv: list[str]) -> Outcome:
    """Run :func:`vimcert.cli.main` with captured streams; SystemExit gives the code."""
    from vimcert.cli import main

    out, err = io.StringIO(), io.StringIO()
    started = time.perf_counter()
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, CASE_TIMEOUT_S)
    code = 0
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            main(list(argv))
    except SystemExit as stop:
        code = stop.code if isinstance(stop.code, int) else (0 if stop.code is None else 1)
    except CaseTimeout:
        code = -1
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    return Outcome(code, out.getvalue(), err.getvalue(), time.perf_counter() - started)


def check_contract(case: Case, outcome: Outcome, before: set[str], after: set[str]) -> None:
    """Assert the CLI contract on one outcome (raises AssertionError with the evidence)."""
    files = {
        k: (v[:3000] + b"..." if isinstance(v, bytes) and len(v) > 3000 else v)
        for k, v in case.files.items()
    }
    evidence = (
        f"argv={case.argv} files={files} code={outcome.code} stderr={outcome.stderr[-600:]!r}"
    )
    assert outcome.code != -1, f"ran past {CASE_TIMEOUT_S} s: {evidence}"
    assert outcome.code in (0, 1, 2), evidence
    assert "Traceback" not in outcome.stderr and "Traceback" not in outcome.stdout, evidence
    lines = [line for line in outcome.stderr.splitlines() if line.strip()]
    if outcome.code == 2:
        assert len(lines) == 1, evidence
        assert lines[0].startswith("vimcert: error: "), evidence
    if "--json" in case.argv:
        try:
            doc = json.loads(outcome.stdout)
        except ValueError as exc:
            raise AssertionError(f"stdout is not one JSON document ({exc}): {evidence}") from None
        if outcome.code == 2:
            assert set(doc) == {"error"} and set(doc["error"]) == {"kind", "message"}, evidence
    elif outcome.code == 2:
        assert outcome.stdout == "", evidence
    if case.expect_code is not None:
        assert outcome.code == case.expect_code, evidence
    if case.expect_in_error is not None:
        assert lines and case.expect_in_error.lower() in lines[0].lower(), evidence
    if case.expect_not_in_error is not None and lines:
        assert case.expect_not_in_error.lower() not in lines[0].lower(), evidence
    assert after == before, f"stray files {sorted(after ^ before)}: {evidence}"


def listing(where: Path) -> set[str]:
    """Every path under ``where`` (relative), hidden ones included."""
    return {str(p.relative_to(where)) for p in where.rglob("*")}


def limit_memory() -> None:
    """``preexec_fn`` of the children: cap the address space at :data:`MEMORY_LIMIT_BYTES`."""
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT_BYTES, MEMORY_LIMIT_BYTES))


def run_batch(examples: int, seed: int, out: Path) -> None:
    """Run ``examples`` generated cases in this process; write ``{"cases": n, ...}`` to ``out``."""
    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import seed as fixed_seed

    counts: dict[str, int] = {"cases": 0, "flag": 0, "verify": 0, "simulate": 0}
    slowest = [0.0]
    scratch = Path(tempfile.mkdtemp(prefix="vimcert-contract-"))

    @settings(
        max_examples=examples,
        deadline=None,
        database=None,
        phases=[Phase.generate, Phase.shrink],
        suppress_health_check=list(HealthCheck),
    )
    @given(case=any_case)
    def property_holds(case: Case) -> None:
        where = Path(tempfile.mkdtemp(dir=scratch))
        materialise(case, where)
        before = listing(where)
        cwd = os.getcwd()
        os.chdir(where)
        try:
            outcome = run_in_process(case.argv)
        finally:
            os.chdir(cwd)
        counts["cases"] += 1
        counts["flag" if case.expect_code is not None else case.argv[0]] += 1
        counts[f"exit_{outcome.code}"] = counts.get(f"exit_{outcome.code}", 0) + 1
        slowest[0] = max(slowest[0], outcome.seconds)
        check_contract(case, outcome, before, listing(where))

    failure = None
    try:
        fixed_seed(seed)(property_holds)()  # the same N cases every time for a given seed
    except AssertionError as exc:
        failure = str(exc)
    out.write_text(
        json.dumps({**counts, "slowest_s": slowest[0], "failure": failure}), encoding="utf-8"
    )


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    run_batch(int(sys.argv[1]), int(sys.argv[2]), Path(sys.argv[3]))
