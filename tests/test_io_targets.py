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


def test_a_set_of_files_follows_links_and_keeps_modes(tmp_path: Path) -> None:
    from types import SimpleNamespace

    from vimcert.report.build import write_report

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    real_html = elsewhere / "kept.html"
    real_html.write_text("old")
    (out / "park-choi-2020.html").symlink_to(real_html)
    secret = out / "park-choi-2020.json"
    secret.write_text("{}")
    secret.chmod(0o600)
    built = SimpleNamespace(name="park-choi-2020", html="<p>new</p>", pdf=b"%PDF", json={"a": 1})
    write_report(built, out)  # type: ignore[arg-type]
    link = out / "park-choi-2020.html"
    assert link.is_symlink() and real_html.read_text() == "<p>new</p>"
    assert stat.S_IMODE(os.stat(secret).st_mode) == 0o600 and json.loads(secret.read_text())
    # a link that is not followed (the old rename) would have left the target "old": the false
    # variant, through a plain rename of a staged file over the link
    other = out / "other.html"
    other.symlink_to(real_html)
    (out / "staged").write_text("x")
    os.replace(out / "staged", other)
    assert not other.is_symlink() and real_html.read_text() == "<p>new</p>"
    # simulate --out's staged set: the same rules
    (out / "summary.json").symlink_to(elsewhere / "summary.json")
    with staged_directory(out) as stage:
        (stage / "summary.json").write_text("{}")
        (stage / "park-choi-2020.json").write_text("[]")
    assert (out / "summary.json").is_symlink() and (elsewhere / "summary.json").read_text() == "{}"
    assert stat.S_IMODE(os.stat(secret).st_mode) == 0o600 and secret.read_text() == "[]"


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["report", "--quick", "--out", ""], "empty path"),
        (["report", "--quick", "--out", " "], "empty path"),
        (["simulate", "--scenario", "park-choi-fig3", "--out", ""], "empty path"),
        (["design", "-o", "/proc/vimcert-x.yaml"], "cannot write in /proc"),
        (["simulate", "--scenario", "park-choi-fig3", "--out", "/proc/vimcert-x"], "/proc"),
        (["report", "--quick", "--out", "/proc/vimcert-x"], "/proc"),
    ],
)
def test_unusable_output_paths_are_bad_input_before_any_work(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, argv: list[str], needle: str
) -> None:
    monkeypatch.chdir(tmp_path)  # an empty --out must not mean "here"
    outcome = run_in_process([*argv, "--json"])
    assert outcome.code == 2 and needle in outcome.stderr, (outcome.code, outcome.stderr)
    assert json.loads(outcome.stdout)["error"]["message"]
    assert list(tmp_path.iterdir()) == []
    assert outcome.seconds < 10, "refused only after the work"


def test_a_read_only_directory_is_refused_before_the_design(tmp_path: Path) -> None:
    locked = tmp_path / "ro"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as root: a 0500 directory is still writable")
        outcome = run_in_process(["design", "-o", str(locked / "g.yaml"), "--json"])
        assert outcome.code == 2 and "cannot write in" in outcome.stderr, outcome.stderr
        assert outcome.seconds < 10
    finally:
        locked.chmod(0o700)
