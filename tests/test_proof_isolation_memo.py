"""The in-process memo of derivation children (:mod:`vimcert.proof.isolation`).

Loading the same module twice in one process starts one child, yet each load decodes and
judges the document again; a changed file, another path, or a child that failed starts a
child again. The module here counts its own runs by appending to a file beside it.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from vimcert.errors import DerivationError
from vimcert.proof import audit
from vimcert.proof.isolation import forget
from vimcert.proof.loader import load

_BODY = (
    "from pathlib import Path\n"
    "with open(Path(__file__).with_name('runs'), 'a') as f:\n"
    "    f.write('run\\n')\n"
    "import sys\nprint('a note from the module', file=sys.stderr)\n"
    "from vimcert.proof import Derivation\n"
    'P = Derivation("memo")\nx = P.vector("x")\nT = P.theorem("t")\n'
    'T.start("a", x.T * x)\nT.step("b", "=", {rhs})\n'
)


def _module(folder: Path, rhs: str = "x.T * x") -> Path:
    folder.mkdir(exist_ok=True)
    path = folder / "memo_case.py"
    path.write_text(_BODY.format(rhs=rhs))
    return path


def _runs(path: Path) -> int:
    runs = path.with_name("runs")
    return len(runs.read_text().splitlines()) if runs.exists() else 0


def test_the_same_module_twice_starts_one_child_and_is_judged_twice(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    forget()
    path = _module(tmp_path / "a")
    first, second = load(str(path)), load(str(path))
    assert _runs(path) == 1
    assert first.derivation is not second.derivation  # decoded afresh each time
    assert first.document == second.document
    assert capsys.readouterr().err.count("a note from the module") == 2  # stderr replayed
    assert audit(path).ok
    assert _runs(path) == 1
    # the false variant: new bytes at the same path run again and are judged on their own
    path.write_text(_BODY.format(rhs="2 * x.T * x"))
    assert not audit(path).ok
    assert _runs(path) == 2
    forget()
    assert not audit(path).ok
    assert _runs(path) == 3


def test_another_path_with_the_same_bytes_starts_its_own_child(tmp_path: Path) -> None:
    forget()
    one, two = _module(tmp_path / "one"), _module(tmp_path / "two")
    assert audit(one).ok and audit(two).ok
    assert (_runs(one), _runs(two)) == (1, 1)


def test_a_child_that_failed_is_not_kept(tmp_path: Path) -> None:
    forget()
    path = _module(tmp_path / "bad", rhs="undefined_name")
    for _ in range(2):
        with pytest.raises(DerivationError, match="undefined_name"):
            load(str(path))
    assert _runs(path) == 2
