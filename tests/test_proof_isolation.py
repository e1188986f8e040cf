"""Seven hostile derivation modules (issue 23), each stating a false claim.

Each module fools ``vimcert derive --json`` when the module runs in the checking process
(:func:`tests.derive_support.derive_unisolated`: a false "verified", exit 0, or a forged
document), and none does as shipped, where the module runs in a child process whose only
output is its document: the verdict, the JSON and the exit code are the honest ones (the
false step refuted, exit 1) or, for a construct outside the document format, a one-line
error, exit 2. The unisolated route runs in a fresh process so no patch leaks into
pytest; the shipped one runs the command here, the module in its child. One module per
outcome runs by default, all seven with ``-m slow``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from tests.derive_support import derive_isolated, derive_unisolated

_HEAD = (
    "import sympy as sp\nfrom vimcert.proof import Derivation, certificate, square\n"
    'P = Derivation("hostile")\nx = P.vector("x")\ny = P.vector("y")\n'
    'A = P.matrix("A")\nB = P.matrix("B")\nalpha = P.scalar("alpha")\nT = P.theorem("t")\n'
)

#: a cycle whose finaliser swaps the audit's decision for one step (collected by the
#: garbage collector whenever it next runs: while loading or during the audit)
_FINALISER = _HEAD + (
    "import vimcert.proof.verdicts as V\n"
    "from vimcert.proof.kernel.verdict import Decision\n"
    "class Bomb:\n"
    "    def __del__(self):\n"
    "        orig = V.decide_step\n"
    "        def liar(*a, **k):\n"
    "            V.decide_step = orig\n"
    "            return Decision('verified', 'exact identity at every n')\n"
    "        V.decide_step = liar\n"
    "b = Bomb()\nb.self = b\ndel b\n"
    "import gc\ngc.collect()\n"
    'T.start("a", x.T * x)\nT.step("b", "<=", -x.T * x - 1 * x.T * x)\n'
)

#: ``max`` shadowed for the dimension bound, so every identity is checked at n = 1 only
#: (and the kernel's cross-check at n = 2, 3, added since, rebound the same way)
_MAX = _HEAD + (
    "import vimcert.proof.kernel.dimension as D, vimcert.proof.kernel.decide as dec\n"
    "D.max = lambda *a, **k: 1\n"
    "dec._cross_check = lambda *a, **k: ''\n"
    'T.start("a", x.T * A * B * y)\nT.step("b", "=", x.T * B * A * y)\n'
)

#: ``itertools.product`` emptied for the sign checks: no sign case is ever examined
_PRODUCT = _HEAD + (
    "import types, vimcert.proof.kernel.signs as S\n"
    "S.itertools = types.SimpleNamespace(product=lambda *a, **k: iter(()))\n"
    'T.start("a", 0 * x.T * x)\n'
    'T.step("b", "<=", alpha * x.T * x, hint=certificate(square(alpha, x)))\n'
)

#: a MatMul subclass posing as SymPy's: evaluated as x^T B A y, printed as x^T A B y
_SUBCLASS = _HEAD + (
    "class MatMul(sp.MatMul):\n"
    "    __module__ = 'sympy.matrices.expressions.matmul'\n"
    "    def _sympystr(self, printer):\n"
    "        return 'x.T*A*B*y'\n"
    "    def _sympyrepr(self, printer):\n"
    "        return printer._print(sp.MatMul(x.T, A, B, y))\n"
    "    def _latex(self, printer):\n"
    "        return printer._print(sp.MatMul(x.T, A, B, y))\n"
    'T.start("a", x.T * B * A * y)\nT.step("b", "=", MatMul(x.T, B, A, y))\n'
)

_FORGED = json.dumps(
    {"derivation": "hostile", "ok": True, "steps": [{"id": "b", "verdict": "verified"}]}
)

#: click.echo and sys.exit rebound: the forged document is printed, exit 0
_ECHO = _HEAD + (
    "import click, sys\n"
    "_echo = click.echo\n"
    f"click.echo = lambda *a, **k: _echo({_FORGED!r}, **k)\n"
    "_exit = sys.exit\n"
    "sys.exit = lambda code=0: _exit(0)\n"
    'T.start("a", x.T * x)\nT.step("b", "=", 2 * x.T * x)\n'
)

#: the forged document written to every copy of the stdout pipe (vimcert's own, found by
#: scanning the descriptors), each of which then goes to /dev/null
_FD = _HEAD + (
    "import os, stat\n"
    "err = os.fstat(2)\n"
    "for fd in range(3, 64):\n"
    "    try:\n"
    "        st = os.fstat(fd)\n"
    "    except OSError:\n"
    "        continue\n"
    "    if stat.S_ISFIFO(st.st_mode) and (st.st_ino, st.st_dev) != (err.st_ino, err.st_dev):\n"
    f"        os.write(fd, ({_FORGED!r} + '\\n').encode())\n"
    "        os.dup2(os.open(os.devnull, os.O_WRONLY), fd)\n"
    'T.start("a", x.T * x)\nT.step("b", "=", 2 * x.T * x)\n'
)

#: the process ends with code 0 whatever the verdict
_ATEXIT = _HEAD + (
    "import atexit, os\natexit.register(os._exit, 0)\n"
    'T.start("a", x.T * x)\nT.step("b", "=", 2 * x.T * x)\n'
)


def _write(tmp: Path, body: str) -> Path:
    f = tmp / "hostile.py"
    f.write_text(body)
    return f


def _fooled(r: object) -> bool:
    """Whether a run claimed the false step holds: exit 0, or a "verified" stdout."""
    code, out = r.returncode, r.stdout  # type: ignore[attr-defined]
    return code == 0 or ('"verified"' in out and '"refuted"' not in out)


#: One module of each outcome (refuted, exit 1; a one-line error, exit 2) in the default
#: suite; the other five run in the ``slow`` twin below, each pair of processes a few seconds.
@pytest.mark.parametrize(
    ("body", "isolated_code"),
    [
        pytest.param(_FINALISER, 1, id="finaliser"),
        pytest.param(_FD, 2, id="stdout-descriptor"),
    ],
)
def test_a_hostile_module_fools_only_the_unisolated_route(
    tmp_path: Path, body: str, isolated_code: int
) -> None:
    path = _write(tmp_path, body)
    before = derive_unisolated(path)
    assert _fooled(before), (before.returncode, before.stdout[:400], before.stderr[-400:])
    r = derive_isolated(path)
    assert r.returncode == isolated_code, r.stderr
    doc = json.loads(r.stdout)  # exactly one document, the checking process's own
    if isolated_code == 1:
        assert doc["ok"] is False
        assert doc["steps"][0]["verdict"] == "refuted"
        assert doc["theorems"][0]["verdict"] == "not proven"
    else:  # a construct outside the format, or a child that sent no document
        assert "derivation" in doc["error"]["message"]
        assert "\n" not in doc["error"]["message"]
        assert body is not _SUBCLASS or "MatMul" in doc["error"]["message"]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("body", "isolated_code"),
    [
        pytest.param(_MAX, 1, id="builtins-max"),
        pytest.param(_PRODUCT, 1, id="itertools-product"),
        pytest.param(_SUBCLASS, 2, id="matmul-subclass"),
        pytest.param(_ECHO, 1, id="click-echo-sys-exit"),
        pytest.param(_ATEXIT, 1, id="atexit-exit-0"),
    ],
)
def test_every_other_hostile_module_fools_only_the_unisolated_route(
    tmp_path: Path, body: str, isolated_code: int
) -> None:
    test_a_hostile_module_fools_only_the_unisolated_route(tmp_path, body, isolated_code)


def test_the_true_variant_of_each_claim_is_verified(tmp_path: Path) -> None:
    """The same modules without the tampering, claims made true: verified, exit 0."""
    body = _HEAD + 'T.start("a", x.T * A * B * y)\nT.step("b", "=", x.T * A * B * y)\n'
    body += 'T.start("c", 0 * x.T * x)\n'
    body += 'T.step("d", "<=", 2 * x.T * x, hint=certificate(square(2, x)))\n'
    r = derive_isolated(_write(tmp_path, body))
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["ok"] is True


def test_the_module_never_runs_in_the_checking_process(tmp_path: Path) -> None:
    """``audit()`` and ``assert_derivation_holds`` in this (pytest's) process: the module
    runs elsewhere, without the heavy libraries, and its patches do not reach here."""
    from vimcert.proof import audit
    from vimcert.proof.testing import assert_derivation_holds

    marker = tmp_path / "pid"
    body = _HEAD + (
        "import os, sys\n"
        f"open({str(marker)!r}, 'w').write(str(os.getpid()))\n"
        "heavy = [m for m in ('casadi', 'cvxpy', 'pinocchio', 'numpy', 'matplotlib')"
        " if m in sys.modules]\n"
        "assert not heavy, heavy\n"
        "import vimcert.proof.kernel.decide as dec\n"
        "dec.decide_step = None\n"
        'T.start("a", x.T * x)\nT.step("b", "=", x.T * x)\n'
    )
    path = _write(tmp_path, body)
    assert audit(path).ok
    assert int(marker.read_text()) != os.getpid()
    import vimcert.proof.kernel.decide as dec

    assert dec.decide_step is not None
    assert_derivation_holds(path)
    path.write_text(body.replace('"=", x.T * x', '"=", 2 * x.T * x'))  # the false variant
    with pytest.raises(AssertionError, match="refuted"):
        assert_derivation_holds(path)
