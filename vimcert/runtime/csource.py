"""The filter in C99: a fixed source shipped with the package, and its ctypes binding.

:data:`FILTER_C` is :mod:`vimcert.runtime.kernel` written in C99, operation for operation
(the text is ``vimcert/runtime/filter_template.c``, with the kernel's constants filled in):
the same loops, in the same order, on doubles, with stack arrays of at most
``VIMCERT_RT_NMAX`` (12) joints, no allocation, no library call but ``sqrt`` and ``fabs``,
and loop counts bounded by ``n``, ``VIMCERT_RT_SWEEPS``, ``VIMCERT_RT_BISECTIONS`` and
``VIMCERT_RT_STURM``, so one call's time is bounded. It
must be compiled without contraction into fused multiply-adds (``-ffp-contract=off``; no
``-ffast-math``) to agree with the Python kernel to the last bit.

The entry point::

    void vimcert_rt_init(int n, double *W);
    int vimcert_rt_step(int n, const double *K_lo, const double *Ls, const double *Lp,
                        double mu, double bound, double dt, const double *R, double *K,
                        double *W);

``K`` (row-major, in: the previous applied stiffness, out: the new one), ``R`` the request,
``W`` the filter's warm-start state (``2 n^2`` doubles the caller keeps, set once by
``vimcert_rt_init``: the envelope's last eigenvectors, then the last Y);
``K_lo``, ``Ls``, ``Lp`` the envelope and its factor (:func:`vimcert.runtime.filter.envelope_factor`;
``vimcert export --format c`` writes them as constants). Returns the status bits of
:mod:`vimcert.runtime.kernel` (1 held: request, 2 held: dt, 4 envelope, 8 rate), or -1 for
``n`` outside ``1..VIMCERT_RT_NMAX``. ``vimcert_rt_run`` applies it to a sequence of
requests in one call (the tests and the benchmark: no per-step ctypes overhead).
"""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Any

import numpy as np

from vimcert.runtime import dense, kernel

__all__ = ["FILTER_C", "FLAGS", "CFilter", "load_filter_library"]

#: Compiler flags: no FMA contraction, so the C agrees bit for bit with the Python kernel.
FLAGS = ("-O3", "-march=native", "-std=c99", "-ffp-contract=off")

#: The C template: vimcert/runtime/filter_template.c, with the kernel's constants filled in.
_TEMPLATE = Path(__file__).with_name("filter_template.c").read_text(encoding="utf-8")

FILTER_C = (
    _TEMPLATE.replace("@SWEEPS@", str(dense.SWEEPS))
    .replace("@SAFETY@", repr(kernel.RATE_SAFETY))
    .replace("@NEGLIGIBLE@", repr(dense.NEGLIGIBLE))
    .replace("@ENVTOL@", repr(kernel.ENVELOPE_TOL))
    .replace("@BISECTIONS@", str(kernel.RATE_BISECTIONS))
    .replace("@REL@", repr(kernel.RATE_REL))
    .replace("@STURM@", str(kernel.STURM_STEPS))
    .replace("@WARM@", repr(kernel.WARM_CHANGE))
)

_LIB: dict[str, Any] = {}


def load_filter_library() -> Any:
    """Compile (or load from the cache) :data:`FILTER_C`; a ctypes library.

    Raises
    ------
    SolverError
        No C compiler, or compilation failed.
    """
    if "lib" not in _LIB:
        from vimcert.cbuild import build_library

        lib = build_library(
            {"vimcert_rt_filter.c": FILTER_C},
            area="runtime",
            prefix="rtfilter",
            context="compiling the run-time stiffness filter",
            flags=FLAGS,
        )
        dp = ctypes.POINTER(ctypes.c_double)
        lib.vimcert_rt_step.argtypes = [
            ctypes.c_int,
            dp,
            dp,
            dp,
            ctypes.c_double,
            ctypes.c_double,
            ctypes.c_double,
            dp,
            dp,
            dp,
        ]
        lib.vimcert_rt_step.restype = ctypes.c_int
        ip = ctypes.POINTER(ctypes.c_int)
        lib.vimcert_rt_run.argtypes = [
            *lib.vimcert_rt_step.argtypes[:7],
            ctypes.c_int,
            dp,
            dp,
            dp,
            ip,
            dp,
        ]
        lib.vimcert_rt_run.restype = ctypes.c_int
        _LIB["lib"] = lib
    return _LIB["lib"]


class CFilter:
    """The compiled filter with the same interface as :class:`~vimcert.runtime.SafeStiffness`.

    Parameters
    ----------
    reference
        A Python filter: its envelope, factor, rate and current K are copied.
    """

    def __init__(self, reference: Any) -> None:
        from vimcert.runtime.filter import status_names

        self._names = status_names
        self._lib = load_filter_library()
        self.n = int(reference.n)
        Ls, Lp = reference.factors
        self._K_lo = np.ascontiguousarray(reference.K_lo, dtype=float)
        self._Ls = np.ascontiguousarray(Ls, dtype=float)
        self._Lp = np.ascontiguousarray(Lp, dtype=float)
        self.mu = float(reference.mu)
        self.bound = float(reference.bound)
        self._K = np.ascontiguousarray(reference.K, dtype=float).copy()
        self._W = np.array(reference.warm_state, dtype=float)
        self._R = np.zeros((self.n, self.n))
        dp = ctypes.POINTER(ctypes.c_double)
        self._ptr = [a.ctypes.data_as(dp) for a in (self._K_lo, self._Ls, self._Lp)]
        self._Rp = self._R.ctypes.data_as(dp)
        self._Kp = self._K.ctypes.data_as(dp)
        self._Wp = self._W.ctypes.data_as(dp)
        self.last_status: list[str] = []

    @property
    def K(self) -> np.ndarray:
        """The stiffness applied last."""
        return self._K.copy()

    def step(self, K_requested: np.ndarray, dt: float) -> np.ndarray:
        """One step (see :meth:`SafeStiffness.step`)."""
        self._R[...] = np.asarray(K_requested, dtype=float)
        bits = self._lib.vimcert_rt_step(
            self.n, *self._ptr, self.mu, self.bound, float(dt), self._Rp, self._Kp, self._Wp
        )
        if bits < 0:
            raise ValueError(f"the C filter supports 1..12 joints, not {self.n}")
        self.last_status = self._names(bits)
        return self._K.copy()

    def run(self, requests: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Filter a whole sequence ``(steps, n, n)`` in one C call.

        Returns
        -------
        K, status
            The applied stiffness after each step ``(steps, n, n)`` and the status bits.
        """
        Rs = np.ascontiguousarray(requests, dtype=float)
        steps = int(Rs.shape[0])
        Ks = np.empty_like(Rs)
        status = np.zeros(steps, dtype=np.intc)
        dp = ctypes.POINTER(ctypes.c_double)
        code = self._lib.vimcert_rt_run(
            self.n,
            *self._ptr,
            self.mu,
            self.bound,
            float(dt),
            steps,
            Rs.ctypes.data_as(dp),
            self._Kp,
            Ks.ctypes.data_as(dp),
            status.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
            self._Wp,
        )
        if code < 0:
            raise ValueError(f"the C filter supports 1..12 joints, not {self.n}")
        return Ks, status
