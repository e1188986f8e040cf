"""bounds/bnb/heap: with the heap kept, temporaries stop faulting in fresh pages.

The oracle is the kernel's count of minor page faults (``getrusage``) in a fresh process
that allocates and touches 15 MB of 256-512 kB arrays at once (a chunk's temporaries) and
frees them, 50 times: without :func:`keep_heap` (the false variant, glibc's defaults) the
freed heap top is given back and every round faults it in again; with it the same pages
are reused.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from vimcert.bounds.bnb.heap import keep_heap

_PROBE = """
import resource, sys
import numpy as np
ROUNDS = 50
from vimcert.bounds.bnb.heap import keep_heap
if sys.argv[1] == "keep":
    assert keep_heap()
np.ones(10).sum()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(ROUNDS):
    arrays = [np.ones(n) for n in [65536, 32768] * 20]
    del arrays
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def _faults(mode: str) -> int:
    out = subprocess.run(
        [sys.executable, "-c", _PROBE, mode], capture_output=True, text=True, check=True
    )
    return int(out.stdout.strip())


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_kept_heap_reuses_pages_and_the_default_does_not() -> None:
    kept, default = _faults("keep"), _faults("default")
    one_round = 15 * 2**20 // 4096  # pages touched by one round
    assert kept < 2 * one_round  # faulted in once
    assert default > 25 * one_round  # faulted in again, round after round


def test_keep_heap_is_idempotent() -> None:
    assert keep_heap() == keep_heap()
