"""Dask's CLI contract: a silent server, a missing extra, Ctrl-C, a busy 8787, two machines.

Each failure must be one line on stderr with exit 2 (``--json``: one document on stdout);
a scheduler that accepts and never answers must fail within the handshake timeout, not
hang; SIGINT while the workers start or while they compute must end them. The
multi-machine form (``dask scheduler`` and ``dask worker`` started on their own, then
``--scheduler``) must give the serial numbers.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import psutil
import pytest
from conftest import assert_one_line_error, run_cli, run_inproc

from vimcert.bounds.bnb import executor as ex
from vimcert.errors import InputError, SolverError

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def silent_server() -> Iterator[str]:
    """A TCP server on loopback that accepts every connection and never sends a byte."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)
    held: list[socket.socket] = []
    stop = threading.Event()

    def serve() -> None:
        srv.settimeout(0.1)
        while not stop.is_set():
            try:
                conn, _ = srv.accept()
            except OSError:
                continue
            held.append(conn)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{srv.getsockname()[1]}"
    finally:
        stop.set()
        thread.join(2.0)
        for conn in held:
            conn.close()
        srv.close()


def test_handshake_with_a_silent_server_times_out(silent_server: str) -> None:
    t0 = time.perf_counter()
    with pytest.raises(SolverError, match=r"did not answer Dask's handshake within 0\.5 s"):
        ex.handshake(silent_server, timeout_s=0.5)
    assert time.perf_counter() - t0 < 3.0
    # the TCP check alone passes: the server does accept (the case the handshake is for)
    ex.check_scheduler(silent_server)


def test_cli_scheduler_that_never_answers_is_one_line(
    silent_server: str, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(ex, "CONNECT_TIMEOUT_S", 1.0)
    t0 = time.perf_counter()
    res = run_inproc(capsys, "bounds", "--robot", "planar2", "--scheduler", silent_server, "--json")
    assert time.perf_counter() - t0 < 10.0
    assert_one_line_error(res, 2, "handshake within 1 s")
    assert json.loads(res.stdout)["error"]["kind"] == "solver"


def test_missing_dask_names_the_extra(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails
    with pytest.raises(InputError, match=r"vimcert\[dask\]"):
        ex.require_dask()
    res = run_inproc(capsys, "bounds", "--robot", "planar2", "--workers", "2")
    assert_one_line_error(res, 2, "pip install 'vimcert[dask]'")


def _bounds_process(*extra: str) -> subprocess.Popen[str]:
    env = dict(os.environ)
    env.pop("VIMCERT_DEBUG", None)
    return subprocess.Popen(
        [sys.executable, "-m", "vimcert", "bounds", "--robot", "ur5", *extra, "--json"],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, as a terminal's job
    )


def _is_worker(kid: psutil.Process, client: psutil.Process) -> bool:
    """A worker process of ``client``: spawned (``spawn_main``) or forked (its command line)."""
    with contextlib.suppress(psutil.Error):
        line = kid.cmdline()
        return "spawn_main" in " ".join(line) or line == client.cmdline()
    return False


def _interrupt_when(proc: subprocess.Popen[str], workers: int, after_s: float) -> list[int]:
    """SIGINT once ``workers`` worker processes run (plus ``after_s``); their pids."""
    me = psutil.Process(proc.pid)
    deadline = time.monotonic() + 120.0
    kids: list[psutil.Process] = []
    while time.monotonic() < deadline and proc.poll() is None:
        kids = me.children(recursive=True)
        if sum(_is_worker(k, me) for k in kids) >= workers:
            break
        time.sleep(0.05)
    time.sleep(after_s)
    kids = me.children(recursive=True)
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C does: the whole process group
    return [k.pid for k in kids]


def _check_interrupted(proc: subprocess.Popen[str], pids: list[int]) -> None:
    out, err = proc.communicate(timeout=60)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert proc.returncode == 2, (proc.returncode, err)
    assert len(lines) == 1 and "interrupted" in lines[0], err
    assert json.loads(out)["error"]["kind"] == "interrupted"
    t0 = time.monotonic()
    while time.monotonic() - t0 < 10 and any(psutil.pid_exists(p) for p in pids):
        time.sleep(0.1)
    alive = [p for p in pids if psutil.pid_exists(p) and psutil.Process(p).status() != "zombie"]
    assert not alive, alive


def test_sigint_while_workers_start_is_one_line_and_ends_them() -> None:
    proc = _bounds_process("--max-boxes", "60000", "--workers", "2")
    pids = _interrupt_when(proc, 1, 0.0)
    assert pids, "no worker process was started"
    _check_interrupted(proc, pids)


@pytest.mark.slow
def test_sigint_while_workers_compute_is_one_line_and_ends_them() -> None:
    proc = _bounds_process("--max-boxes", "60000", "--workers", "2")
    pids = _interrupt_when(proc, 2, 8.0)
    _check_interrupted(proc, pids)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _dask(command: str) -> list[str]:
    """``dask COMMAND`` of this interpreter's environment."""
    return [sys.executable, "-m", "dask", command]


@pytest.mark.slow
def test_separately_started_scheduler_and_worker_give_the_serial_numbers() -> None:
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "MALLOC_MMAP_THRESHOLD_": "33554432"}
    sched = subprocess.Popen(
        [
            *_dask("scheduler"),
            "--host",
            "127.0.0.1",
            "--port",
            str(port),
            "--dashboard-address",
            ":0",
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    workers = [
        subprocess.Popen(
            [*_dask("worker"), address, "--nthreads", "1", "--dashboard-address", ":0"],
            env=env,
            cwd=ROOT,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        for _ in range(2)
    ]
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                if ex.handshake(address, 2.0).get("workers"):
                    break
            except SolverError:
                pass
            time.sleep(0.5)
        args = ("bounds", "--robot", "ur5", "--max-boxes", "6000", "--json")
        remote = run_cli(*args, "--scheduler", address)
        assert remote.code in (0, 1), remote.stderr
        assert not remote.stderr.strip(), remote.stderr
        serial = run_cli(*args).json()
        got = remote.json()
        for key in ("c_H", "zeta"):
            assert got[key]["upper"] == serial[key]["upper"]
            assert got[key]["lower"] == serial[key]["lower"]
        assert got["H_eig"]["min"]["lower"] == serial["H_eig"]["min"]["lower"]
        assert got["boxes"] == serial["boxes"]
    finally:
        for p in [*workers, sched]:
            p.terminate()
        for p in [*workers, sched]:
            p.wait(30)


def test_busy_dashboard_port_keeps_stderr_clean() -> None:
    with socket.socket() as busy:
        busy.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            busy.bind(("127.0.0.1", 8787))
            busy.listen(1)
        except OSError:
            pass  # already taken by something else: the case under test anyway
        res = run_cli(
            "bounds", "--robot", "planar2", "--max-boxes", "50", "--workers", "1", "--json"
        )
    assert res.code == 0, res.stderr
    assert not res.stderr.strip(), res.stderr
    json.loads(res.stdout)


def test_scheduler_without_workers_is_one_error_not_a_hang() -> None:
    import distributed

    with distributed.LocalCluster(
        n_workers=0, processes=False, dashboard_address=":0", protocol="tcp", host="127.0.0.1"
    ) as cluster:
        t0 = time.perf_counter()
        with pytest.raises(SolverError, match="has no workers"):
            ex.DaskExecutor(address=cluster.scheduler_address)
        assert time.perf_counter() - t0 < 10.0
