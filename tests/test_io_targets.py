"""Where results are written: never over a device, FIFO or directory; modes and links kept.

``os.replace`` renames over whatever is at the path: ``design -o /dev/null`` used to replace
the device node with a regular file (as root; found by the red-team run, which did that to
this machine's /dev/null and /dev/full). These tests use nodes made in a temporary
directory only, never the real /dev entries.
"""

from __future__ import annotations

import json
import os
import socket
import stat
from collections.abc import Callable
from pathlib import Path

import pytest
from contract_support import run_in_process

from vimcert.io import atomic_write_text, staged_directory


def _fifo(path: Path) -> None:
    os.mkfifo(path)


def _device(path: Path) -> None:
    if os.geteuid() != 0:
        pytest.skip("making a device node needs root")
    os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # a null device, in tmp


def _socket(path: Path) -> None:
    server = socket.socket(socket.AF_UNIX)
    server.bind(str(path))
    server.close()


def _directory(path: Path) -> None:
    path.mkdir()


SPECIAL: list[tuple[str, Callable[[Path], None], Callable[[int], bool]]] = [
    ("fifo", _fifo, stat.S_ISFIFO),
    ("device", _device, stat.S_ISCHR),
    ("socket", _socket, stat.S_ISSOCK),
    ("directory", _directory, stat.S_ISDIR),
]


@pytest.mark.parametrize(("kind", "make", "still"), SPECIAL, ids=[s[0] for s in SPECIAL])
def test_a_special_file_is_never_replaced(
    tmp_path: Path, kind: str, make: Callable[[Path], None], still: Callable[[int], bool]
) -> None:
    target = tmp_path / "gains.yaml"
    make(target)
    with pytest.raises(OSError, match="not a regular file"):
        atomic_write_text(target, "K0: [1]\n")
    assert still(os.lstat(target).st_mode), f"the {kind} was replaced"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gains.yaml"]  # no temporary left
    # the same in a staged set of files (simulate --out)
    with pytest.raises(OSError), staged_directory(tmp_path) as stage:
        (stage / "gains.yaml").write_text("x")
    assert still(os.lstat(target).st_mode)


def test_design_output_to_a_fifo_is_refused_before_the_design(tmp_path: Path) -> None:
    fifo = tmp_path / "g.yaml"
    os.mkfifo(fifo)
    outcome = run_in_process(["design", "-o", str(fifo), "--json"])
    assert outcome.code == 2 and "FIFO" in outcome.stderr, outcome.stderr
    assert json.loads(outcome.stdout)["error"]["message"].startswith(f"--output {fifo}")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    for bad, needle in (("", "empty path"), (str(tmp_path / "no" / "g.yaml"), "does not exist")):
        outcome = run_in_process(["design", "-o", bad, "--json"])
        assert outcome.code == 2 and needle in outcome.stderr, outcome.stderr


def test_modes_and_links_are_kept(tmp_path: Path) -> None:
    fresh = atomic_write_text(tmp_path / "new.yaml", "a: 1\n")
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(os.stat(fresh).st_mode) == 0o666 & ~mask  # not mkstemp's 0600
    old = tmp_path / "old.yaml"
    old.write_text("a: 0\n")
    old.chmod(0o640)
    atomic_write_text(old, "a: 2\n")
    assert stat.S_IMODE(os.stat(old).st_mode) == 0o640 and old.read_text() == "a: 2\n"
    link = tmp_path / "link.yaml"
    link.symlink_to(old)
    atomic_write_text(link, "a: 3\n")
    assert link.is_symlink() and old.read_text() == "a: 3\n"
