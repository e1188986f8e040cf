"""The BLAS thread count of this process and of a local cluster's forked workers.

A worker of a local cluster is one single-threaded process per core; BLAS threads of its
own would only take CPU from the others. The count is read back through the library, so a
setter that does nothing fails here.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from vimcert.bounds.bnb.blas_threads import blas_libraries, set_blas_threads

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux") or not blas_libraries(), reason="OpenBLAS on Linux"
)


def _count() -> int:
    return max(int(getattr(lib, getter)()) for lib, _, getter in blas_libraries())


def test_set_blas_threads_is_read_back_and_restored() -> None:
    before = _count()
    try:
        assert set_blas_threads(1) == before
        assert _count() == 1
        np.dot(np.ones((64, 64)), np.ones((64, 64)))  # still computes with one thread
        assert set_blas_threads(2) == 1
        assert _count() == min(2, before)  # OpenBLAS caps the count at its pool's size
    finally:
        set_blas_threads(before)
    assert _count() == before


def test_local_cluster_workers_and_client_run_one_blas_thread() -> None:
    pytest.importorskip("dask.distributed")
    from vimcert.bounds.bnb.executor import DaskExecutor

    before = _count()
    with DaskExecutor(workers=1) as ex:
        assert _count() == 1  # the client coordinates while the workers take the cores
        client: object = ex._client
        counts = client.run(_count)  # type: ignore[attr-defined]
        assert list(counts.values()) == [1]
    assert _count() == before  # restored when the cluster closes
