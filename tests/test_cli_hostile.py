"""Hostile flag values and addresses through the CLI, in-process: exit 2 and one line, or an answer.

Each class of input that once broke the contract (a traceback, exit 3, a hang, or a value
silently read as another number) has a case here; the numeric flags are fuzzed with
hypothesis: whatever the string, the command either reads the number Python would read
(minus underscores, non-ASCII digits and underflow) or exits 2 with one line naming the
flag, and with ``--json`` prints exactly one document.
"""

from __future__ import annotations

import json
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from contract_support import Outcome, run_in_process
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from test_inputs_numeric import _SPELLINGS, _python_reading

from vimcert.inputs.numeric import TOLERANCE

# a point-sized question: answered (exit 0 or 1) in a fraction of a second
QUICK_BOUNDS = ["bounds", "--robot", "planar2", "--max-boxes", "2", "--json"]


def _refused(outcome: Outcome, *needles: str) -> str:
    lines = [ln for ln in outcome.stderr.splitlines() if ln.strip()]
    assert outcome.code == 2, (outcome.code, outcome.stderr)
    assert len(lines) == 1 and lines[0].startswith("vimcert: error: "), outcome.stderr
    assert "Traceback" not in outcome.stderr + outcome.stdout
    doc = json.loads(outcome.stdout)
    assert doc["error"]["message"] == lines[0].removeprefix("vimcert: error: ")
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def _answered(outcome: Outcome) -> dict[str, object]:
    assert outcome.code in (0, 1), outcome.stderr
    assert outcome.stderr.strip() == "", outcome.stderr
    doc: dict[str, object] = json.loads(outcome.stdout)
    return doc


@settings(max_examples=25, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(
    flag=st.sampled_from(["--tol", "--q-min"]),
    text=st.one_of(
        _SPELLINGS,
        st.floats().map(repr),
        st.floats(1e-12, 0.5).map(lambda x: f" {x:g}"),  # admissible for both flags
        st.sampled_from(["1_0", "\u0661", "1e-400", " 0.5 ", "+inf", "-0", "0x1", "0.5,"]),
    ),
)
def test_numeric_flags_read_the_number_or_refuse_it_in_one_line(flag: str, text: str) -> None:
    argv = [*QUICK_BOUNDS, "--q-max=0.5", f"{flag}={text}"]
    if flag == "--tol":
        argv.append("--q-min=0.4")
    outcome = run_in_process(argv)
    value = _python_reading(text, False) if "," not in text else None
    rng_ok = value is not None and (
        TOLERANCE.contains(value) if flag == "--tol" else -1000 <= value <= 0.5
    )
    event("answered" if rng_ok else "refused")
    if rng_ok:
        _answered(outcome)
    else:
        _refused(outcome, flag.lstrip("-").split("-")[0])


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--q-min", "1 2"], "--q-min"),  # once read as 12
        (["--q-max", "1,,2"], "entry 2 of '1,,2' is empty"),
        (["--vmax", "1,"], "entry 2 of '1,' is empty"),
        (["--vmax", "\u0661"], "--vmax"),  # once read as 1
        (["--q-min", "1_0"], "'1_0' is not a number"),  # once read as 10
        (["--q-min", "1e-400"], "underflows to 0"),
        (["--lock", "joint1=1_0"], "--lock joint1"),
        (
            ["--lock", "joint1=1e9"],
            "is not a number in [-1000, 1000]",
        ),  # a continuous joint took it
        (["--joints", "joint1,"], "an empty name"),
    ],
)
def test_list_and_selection_flags_refuse_what_python_would_misread(
    argv: list[str], needle: str
) -> None:
    _refused(run_in_process([*QUICK_BOUNDS, *argv]), needle)


@pytest.mark.parametrize(
    ("address", "needle"),
    [
        ("tcp://127.0.0.1:99999", "is not a scheduler address"),
        ("inproc://x", "is not a scheduler address"),
        ("", "is not a scheduler address"),
        ("http://127.0.0.1:8786", "is not a scheduler address"),
    ],
)
def test_malformed_scheduler_addresses_are_refused_at_once(address: str, needle: str) -> None:
    # the message is check_scheduler's, which runs before the robot loads and before Dask
    _refused(run_in_process([*QUICK_BOUNDS, "--scheduler", address]), needle)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_a_closed_port_is_refused_without_dasks_retries() -> None:
    # "cannot reach" is the single TCP attempt's message; Dask's own client retried for 20 s
    # and then said "Timed out trying to connect"
    address = f"tcp://127.0.0.1:{_free_port()}"
    _refused(
        run_in_process([*QUICK_BOUNDS, "--scheduler", address]),
        "cannot reach a scheduler",
        "Connection refused",
    )


@pytest.fixture
def garbage_server() -> Iterator[str]:
    """A TCP server that answers every connection with bytes no Dask scheduler sends."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    server.settimeout(0.2)
    stop = threading.Event()

    def serve() -> None:
        while not stop.is_set():
            try:
                conn, _ = server.accept()
            except OSError:
                continue
            with conn:
                conn.sendall(b"\xff" * 64 + b"HTTP/1.0 200 OK\r\n\r\n" * 8)
                time.sleep(0.3)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    stop.set()
    thread.join(timeout=5)
    server.close()


def test_a_server_that_is_not_a_scheduler_is_one_line_not_exit_3(garbage_server: str) -> None:
    # once a MemoryError (a garbage frame length of 3 EiB): exit 3, "a vimcert bug"
    outcome = run_in_process([*QUICK_BOUNDS, "--scheduler", garbage_server])
    _refused(outcome, "did not answer as a Dask scheduler")


def test_a_server_that_accepts_and_never_answers_is_refused_not_waited_for(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``--scheduler`` at a port that accepts and stays silent: one line, not a hang."""
    import contract_support

    from vimcert.bounds.bnb import executor

    # the handshake's timeout, shortened from its 10 s (read at call time): the case
    # timeout, far above it, catches a hang
    monkeypatch.setattr(executor, "CONNECT_TIMEOUT_S", 2.0)
    monkeypatch.setattr(contract_support, "CASE_TIMEOUT_S", 40.0)
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)  # the kernel accepts; nobody ever reads or writes
    try:
        outcome = run_in_process(
            [*QUICK_BOUNDS, "--scheduler", f"tcp://127.0.0.1:{server.getsockname()[1]}"]
        )
    finally:
        server.close()
    assert outcome.code != -1, "hung until the case timeout"
    _refused(outcome, "scheduler")
    assert outcome.seconds < 30, outcome.seconds


def test_a_bare_base_exception_from_a_derivation_is_one_line(tmp_path: Path) -> None:
    path = tmp_path / "d.py"
    path.write_text("raise BaseException('from user code')\n")
    outcome = run_in_process(["derive", str(path), "--json"])
    lines = [ln for ln in outcome.stderr.splitlines() if ln.strip()]
    assert outcome.code in (2, 3) and len(lines) == 1, outcome.stderr
    assert "Traceback" not in outcome.stderr and "error" in json.loads(outcome.stdout)


EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "park-choi-2link.yaml"


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        # once ignored: the vectors are by position, so another order is another controller
        ("workspace_names: [joint2, joint1]", "are not the joints of planar2-tips"),
        ("workspace_names: [a]", "workspace.joint_names"),
        ("q_d: [100, 0]", "q_d [100.0, 0.0] is outside the joint box"),  # once exit 0
    ],
)
def test_gains_file_fields_that_were_silently_accepted(
    tmp_path: Path, extra: str, needle: str
) -> None:
    text = EXAMPLE.read_text()
    if extra.startswith("workspace_names"):
        names = extra.split(": ", 1)[1]
        text = text.replace("  vmax: [2.0, 2.0]\n", f"  vmax: [2.0, 2.0]\n  joint_names: {names}\n")
    else:
        text += extra + "\n"
    path = tmp_path / "g.yaml"
    path.write_text(text)
    _refused(run_in_process(["verify", str(path), "--no-bisect", "--json"]), needle)
    # the file with the robot's own names and a set point inside the box is answered
    good = EXAMPLE.read_text().replace(
        "  vmax: [2.0, 2.0]\n", "  vmax: [2.0, 2.0]\n  joint_names: [joint1, joint2]\n"
    )
    path.write_text(good + "q_d: [0.5, -0.5]\n")
    _answered(run_in_process(["verify", str(path), "--no-bisect", "--json"]))


def test_an_error_quoting_a_huge_value_is_one_bounded_line(tmp_path: Path) -> None:
    from vimcert.cli import MAX_ERROR_CHARS

    path = tmp_path / "g.yaml"
    path.write_text(EXAMPLE.read_text().replace("robot: planar2", "robot: " + "a" * 500_000))
    line = _refused(run_in_process(["verify", str(path), "--json"]), "unknown robot")
    assert len(line) <= len("vimcert: error: ") + MAX_ERROR_CHARS


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["verify", "a\x00b.yaml", "--json"], "argument 2 contains a NUL byte"),  # was exit 3
        (["design", "-o", "a\x00b", "--json"], "argument 3 contains a NUL byte"),  # was exit 3
        (["bounds", "--workers", "65", "--json"], "is not an integer in [1, 64]"),  # was 1024
        (["verify", "g.yaml", "--vmax-probes", "1_0", "--json"], "'1_0' is not an integer"),
    ],
)
def test_arguments_no_command_can_use(argv: list[str], needle: str) -> None:
    _refused(run_in_process(argv), needle)
