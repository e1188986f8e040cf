"""Run a CasADi Function in a C loop: generate C, compile with gcc, call through ctypes.

``Function.mapaccum`` costs a few microseconds of bookkeeping per iteration, more than the
RK4 step of a two-link arm itself; a plain C ``for`` loop over the generated step removes it.
"""

from __future__ import annotations

import ctypes
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from vimcert.cbuild import build_library
from vimcert.errors import SolverError

__all__ = ["NativeLoop", "compile_loop"]

_DRIVER = r"""
#include <stdlib.h>
#include "vimcert_gen.h"

static int run(int (*fn)(const casadi_real**, casadi_real**, casadi_int*, casadi_real*, int),
               int (*work)(casadi_int*, casadi_int*, casadi_int*, casadi_int*),
               long long N, long long nx, long long nu, long long ny, int chain,
               const double* x0, const double* X, const double* U, const double* prm,
               double* Y) {
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    const casadi_real** arg = calloc(sz_arg > 3 ? sz_arg : 3, sizeof(casadi_real*));
    casadi_real** res = calloc(sz_res > 1 ? sz_res : 1, sizeof(casadi_real*));
    casadi_int* iw = malloc((sz_iw > 0 ? sz_iw : 1) * sizeof(casadi_int));
    casadi_real* w = malloc((sz_w > 0 ? sz_w : 1) * sizeof(casadi_real));
    int status = 0;
    arg[2] = prm;
    for (long long k = 0; k < N && status == 0; ++k) {
        /* chain: Y holds the states, row k+1 = f(row k); else Y row k = f(X row k). */
        arg[0] = chain ? (k == 0 ? x0 : Y + (k - 1) * ny) : X + k * nx;
        arg[1] = U + k * nu;
        res[0] = Y + k * ny;
        status = fn(arg, res, iw, w, 0);
    }
    free(arg); free(res); free(iw); free(w);
    return status;
}

int vimcert_chain(long long N, long long nx, long long nu, const double* x0,
                  const double* U, const double* prm, double* Y) {
    return run(vimcert_step, vimcert_step_work, N, nx, nu, nx, 1, x0, 0, U, prm, Y);
}

int vimcert_values(long long N, long long nx, long long nu, long long ny, const double* X,
                   const double* U, const double* prm, double* Y) {
    return run(vimcert_values_fn, vimcert_values_fn_work, N, nx, nu, ny, 0, 0, X, U, prm, Y);
}
"""


class NativeLoop:
    """A compiled ``step`` (x, u, prm) -> x' and ``values`` (x, u, prm) -> y, looped in C."""

    def __init__(self, lib: ctypes.CDLL, nx: int, nu: int, ny: int) -> None:
        self._lib = lib
        self.nx, self.nu, self.ny = nx, nu, ny
        p = ctypes.POINTER(ctypes.c_double)
        ll = ctypes.c_longlong
        lib.vimcert_chain.argtypes = [ll, ll, ll, p, p, p, p]
        lib.vimcert_values.argtypes = [ll, ll, ll, ll, p, p, p, p]

    @staticmethod
    def _ptr(a: np.ndarray) -> ctypes._Pointer:  # type: ignore[type-arg]
        return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

    def chain(self, x0: np.ndarray, U: np.ndarray, prm: np.ndarray) -> np.ndarray:
        """States ``(N, nx)`` after each of the ``N`` steps (row k+1 from row k, U row k)."""
        x0 = np.ascontiguousarray(x0, dtype=float)
        U = np.ascontiguousarray(U, dtype=float)
        prm = np.ascontiguousarray(prm, dtype=float)
        Y = np.empty((U.shape[0], self.nx))
        status = self._lib.vimcert_chain(
            U.shape[0], self.nx, self.nu, self._ptr(x0), self._ptr(U), self._ptr(prm), self._ptr(Y)
        )
        if status != 0:
            raise SolverError("casadi", f"generated step returned {status}", "integrating")
        return Y

    def values(self, X: np.ndarray, U: np.ndarray, prm: np.ndarray) -> np.ndarray:
        """``values`` at every row of ``X`` (with the matching row of ``U``): ``(N, ny)``."""
        X = np.ascontiguousarray(X, dtype=float)
        U = np.ascontiguousarray(U, dtype=float)
        prm = np.ascontiguousarray(prm, dtype=float)
        Y = np.empty((X.shape[0], self.ny))
        status = self._lib.vimcert_values(
            X.shape[0],
            self.nx,
            self.nu,
            self.ny,
            self._ptr(X),
            self._ptr(U),
            self._ptr(prm),
            self._ptr(Y),
        )
        if status != 0:
            raise SolverError("casadi", f"generated values returned {status}", "logging")
        return Y


def _renamed(fn: ca.Function, name: str) -> ca.Function:
    args = fn.sx_in()
    return ca.Function(name, args, fn.call(args))


def compile_loop(
    step: ca.Function, values: ca.Function, flags: tuple[str, ...] = ("-O2",)
) -> NativeLoop:
    """Generate C for ``step`` and ``values`` and compile them with a C loop driver.

    The generated functions are renamed ``vimcert_step`` and ``vimcert_values_fn``: a bare
    ``step`` would be resolved to glibc's obsolete ``step(3)`` by the dynamic linker.
    Compiled libraries are cached on disk by source hash (:func:`vimcert.cbuild.build_library`).

    Raises
    ------
    SolverError
        No C compiler, or compilation failed.
    """
    with tempfile.TemporaryDirectory(prefix="vimcert-sim-") as tmp:
        gen = ca.CodeGenerator("vimcert_gen.c", {"with_header": True})
        gen.add(_renamed(step, "vimcert_step"))
        gen.add(_renamed(values, "vimcert_values_fn"))
        gen.generate(tmp + "/")
        sources: dict[str, str | bytes] = {
            "vimcert_gen.c": Path(tmp, "vimcert_gen.c").read_bytes(),
            "vimcert_gen.h": Path(tmp, "vimcert_gen.h").read_bytes(),
            "driver.c": _DRIVER,
        }
    lib = build_library(
        sources, area="simulate", prefix="sim", context="compiling the closed loop", flags=flags
    )
    nx = int(step.numel_in(0))
    return NativeLoop(lib, nx, int(step.numel_in(1)), int(values.numel_out(0)))
