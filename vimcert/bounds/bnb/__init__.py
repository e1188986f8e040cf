"""Branch and bound for the maximum of a function over a box, and where its boxes run.

The box is covered by sub-boxes at all times; each carries a certified upper bound (an
enclosure over the whole sub-box), and the sampled lower side is a value attained at a
reported point (:mod:`vimcert.bounds.search`). :mod:`~vimcert.bounds.bnb.maximise` splits the
box with the largest bound along its highest-scoring variable and retires boxes that cannot
hold the maximum, so the certified side is the maximum of the bounds of the boxes still
covering it; :mod:`~vimcert.bounds.bnb.state` holds those boxes between generations.
:mod:`~vimcert.bounds.bnb.executor` evaluates each generation in this process or on a Dask
cluster (with :mod:`~vimcert.bounds.bnb.worker_setup` as the workers' preload, and
:mod:`~vimcert.bounds.bnb.dispatch`'s actors and queue carrying the chunks), with the same
results either way; :mod:`~vimcert.bounds.bnb.lookahead` keeps the next round of every
quantity in flight on a cluster (taken only when the serial schedule would run it, so the
numbers do not change), :mod:`~vimcert.bounds.bnb.dask_cluster` holds the cluster's settings
and :mod:`~vimcert.bounds.bnb.blas_threads` keeps each process's BLAS to one thread;
:mod:`~vimcert.bounds.bnb.heap` keeps glibc's heap between chunks (no page faults per temporary).
"""

__all__ = [
    "blas_threads",
    "dask_cluster",
    "dispatch",
    "executor",
    "heap",
    "lookahead",
    "maximise",
    "state",
    "worker_setup",
]
