"""The compiled interval kernel: trig-polynomial enclosures over batches of boxes in C.

:class:`~vimcert.bounds.trig.enclosure.TrigStackEnclosure` spends most of a box in NumPy
temporaries (interval products, outward rounding, trig ranges of the basis). The same
computation as a C loop over boxes (:mod:`vimcert.bounds.trig.kernel_src`) is compiled
once with gcc (:func:`vimcert.cbuild.build_library`, cached on disk under
``$VIMCERT_CACHE_DIR/bounds``) and called through ctypes with the polynomial's tables.
The congruence bound (:mod:`vimcert.bounds.congruence.bound`) uses three more of its functions:
monomial ranges, the natural enclosure of its transformed blocks (:func:`natural`) and
interval Cholesky (:func:`cholesky_ok`). One library serves every polynomial.

What makes it rigorous
----------------------
The arithmetic is that of :mod:`vimcert.bounds.interval.arith`, operation by operation: round to
nearest (the process's mode is never changed), every endpoint moved outwards by
``rup``/``rdown``, libm ``cos``/``sin`` widened by ``2^-46`` with the same phase test. The
flags :data:`FLAGS` forbid fused multiply-adds and fast-math, so each ``+ - * /`` is one
correctly rounded IEEE operation. The only difference from the NumPy path is the order of
the float sums over monomials (sequential over the nonzero coefficients, BLAS in NumPy),
and the a-priori bounds added for them (``gamma_(2S+4) sum |a|`` here, ``gamma`` of the
transform and :func:`~vimcert.bounds.interval.linalg.inflate` in the congruence bound) hold for any
order; :func:`order_slack` bounds how far the two results can differ.
Monomial ranges are the same bits as NumPy's when libm's ``cos``/``sin`` agree with
NumPy's (they do on glibc; the tests check it).

Examples
--------
>>> import numpy as np
>>> from vimcert.bounds.trig.poly import TrigPoly
>>> p = TrigPoly(1, np.array([0]), np.array([1]), np.array([[0], [1]]),
...              np.array([[2.0], [1.0]]), np.array([0.0]))  # 2 + cos q
>>> lo, hi = kernel_for(p).enclose(np.array([[0.0]]), np.array([[1.0]]))
>>> bool(lo[0, 0] <= 2 + np.cos(1.0) and hi[0, 0] >= 3.0)
True
"""

from __future__ import annotations

import ctypes
import os
from functools import cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.interval.arith import gamma
from vimcert.bounds.interval.linalg import inflate_factor
from vimcert.bounds.trig.kernel_src import ABI, SOURCE
from vimcert.cbuild import build_library, find_compiler
from vimcert.errors import SolverError

__all__ = [
    "FLAGS",
    "PolyKernel",
    "available",
    "cholesky_ok",
    "dot_axis1",
    "kernel_for",
    "kernel_name",
    "library",
    "natural",
    "order_slack",
    "set_compiled",
    "trig",
]

Arr = NDArray[np.float64]
IntArr = NDArray[np.int64]

#: Compiler flags: optimised for this CPU (the cache key holds its identity), no contraction
#: into fused multiply-adds, no fast-math, so every ``+ - * /`` is one correctly rounded IEEE
#: operation in round-to-nearest. ``-O3 -march=native`` is the fastest of the flags tried,
#: all giving the same bits (``docs/bounds-tuning.md``).
FLAGS = ("-O3", "-march=native", "-ffp-contract=off", "-fno-fast-math")

_D = ctypes.POINTER(ctypes.c_double)
_I = ctypes.POINTER(ctypes.c_int64)
_N = ctypes.c_int64


class _Poly(ctypes.Structure):
    _fields_ = [
        ("d", _N),
        ("S", _N),
        ("E", _N),
        ("bmax", _N),
        ("dims", _I),
        ("degree", _I),
        ("active", _I),
        ("index", _I),
        ("pos_ptr", _I),
        ("pos_row", _I),
        ("pos_val", _D),
        ("neg_ptr", _I),
        ("neg_row", _I),
        ("neg_val", _D),
        ("slack", _D),
        ("n_nodes", _N),
        ("node_parent", _I),
        ("node_axis", _I),
        ("node_basis", _I),
        ("mono_node", _I),
    ]


@cache
def _load() -> ctypes.CDLL | None:
    """The compiled library, or None when no compiler is there or compilation fails."""
    if find_compiler() is None:
        return None
    try:
        lib = build_library(
            {"vimcert_trig.c": f"#define ABI_VERSION {ABI}\n{SOURCE}"},
            area="bounds",
            prefix="trig",
            context="compiling the interval kernel",
            flags=FLAGS,
        )
    except SolverError:
        return None
    pp = ctypes.POINTER(_Poly)
    lib.vk_abi.restype = ctypes.c_int
    lib.vk_trig.argtypes = [_N, _D, _D, ctypes.c_int, _D, _D]
    lib.vk_trig.restype = None
    lib.vk_monomials.argtypes = [pp, _N, _N, _D, _D, _D, _D]
    lib.vk_enclose.argtypes = [pp, _N, _N, _D, _D, _D, _D]
    lib.vk_stack_enclose.argtypes = [pp, _N, _N, _I, _N, _N, _D, _D, _D, _D, _D]
    lib.vk_natural.argtypes = [_N, _N, _N, _N, _N, _I, _N, _I, _D, _D, _D, _D, _D, _D,
                               ctypes.c_double, _D, _D]  # fmt: skip
    lib.vk_dot_axis1.argtypes = [_N, _N, _N, _D, _D, _D, _D, ctypes.c_double, _D, _D]
    lib.vk_dot_axis1.restype = None
    lib.vk_cholesky_ok.argtypes = [_N, _N, _D, _D, ctypes.POINTER(ctypes.c_uint8)]
    if lib.vk_abi() != ABI:
        return None
    return lib


@cache
def _compiler_on(path: str) -> bool:
    """Whether a C compiler is on this ``PATH`` (cached: ``shutil.which`` stats every entry)."""
    return find_compiler() is not None


def library() -> ctypes.CDLL | None:
    """The compiled kernel library (built or loaded on first use), or None without gcc."""
    if not _compiler_on(os.environ.get("PATH", "")):  # per PATH: a test may hide the compiler
        return None
    return _load()


def available() -> bool:
    """Whether the compiled kernel can be used in this process."""
    return library() is not None


def kernel_name() -> str:
    """``"c"`` when the compiled kernel is available, else ``"numpy"`` (for cache keys)."""
    return "c" if available() else "numpy"


def set_compiled(enc: Any, compiled: bool) -> None:
    """Select the kernel of an enclosure and of the enclosures it is made of (bench, tests).

    Every object reachable through ``trig``, ``base`` and ``bound`` that has a ``compiled``
    flag gets it (a kernel is built on first use when switched on).
    """
    if hasattr(enc, "compiled"):
        enc.compiled = bool(compiled)
    for part in ("trig", "base", "bound"):
        if hasattr(enc, part):
            set_compiled(getattr(enc, part), compiled)


def _require() -> ctypes.CDLL:
    """The library, or the error that says why there is none."""
    lib = library()
    if lib is None:
        raise SolverError("gcc", "no C compiler on PATH (or it failed)", "the interval kernel")
    return lib


def _check(status: int, what: str) -> None:
    """Raise if a kernel function reported a failed allocation."""
    if status != 0:
        raise SolverError("vimcert", "the interval kernel could not allocate memory", what)


def _f64(a: Arr) -> Arr:
    return np.ascontiguousarray(a, dtype=np.float64)


def _ptr(a: NDArray[Any]) -> Any:
    return a.ctypes.data_as(_D if a.dtype == np.float64 else _I)


def _csr(coef: Arr, mask: NDArray[np.bool_]) -> tuple[IntArr, IntArr, Arr]:
    """Rows and values of ``coef[mask]`` grouped by output (column), rows ascending."""
    cols, rows = np.nonzero(mask.T)
    ptr = np.zeros(coef.shape[1] + 1, dtype=np.int64)
    np.cumsum(np.bincount(cols, minlength=coef.shape[1]), out=ptr[1:])
    return ptr, rows.astype(np.int64), _f64(coef[rows, cols])


class PolyKernel:
    """A :class:`~vimcert.bounds.trig.poly.TrigPoly`'s tables, ready for the C kernel.

    Parameters
    ----------
    poly
        The polynomial (its residual ``eps`` joins the slack of every output).
    lib
        The compiled library (:func:`library`).
    """

    def __init__(self, poly: Any, lib: ctypes.CDLL) -> None:
        self.poly, self._lib = poly, lib
        self.n, self.size, self.n_out = int(poly.n), int(poly.size), int(poly.n_out)
        d = int(poly.dims.size)
        coef = np.asarray(poly.coef, dtype=np.float64)
        # Same slack as TrigPoly._sum (the rounding of the sums, any order, and the residual).
        err = iv.rup(gamma(2 * poly.size + 4, 1.01) * np.sum(np.abs(coef), axis=0) * 1.01)
        self._keep: dict[str, NDArray[Any]] = {
            "dims": np.ascontiguousarray(poly.dims, dtype=np.int64),
            "degree": np.ascontiguousarray(poly.degree, dtype=np.int64),
            "active": np.ascontiguousarray(np.any(poly.index != 0, axis=0), dtype=np.int64),
            "index": np.ascontiguousarray(poly.index, dtype=np.int64),
            "slack": _f64(iv.rup(err + poly.eps)),
        }
        trie = poly.trie
        self._keep |= {
            "node_parent": trie.parent,
            "node_axis": trie.axis,
            "node_basis": trie.basis,
            "mono_node": trie.mono_node,
        }
        for sign, mask in (("pos", coef > 0.0), ("neg", coef < 0.0)):
            ptr, row, val = _csr(coef, mask)
            self._keep |= {f"{sign}_ptr": ptr, f"{sign}_row": row, f"{sign}_val": val}
        bmax = int(2 * np.max(poly.degree) + 1) if d else 1
        k = self._keep
        self._struct = _Poly(d, self.size, self.n_out, bmax, *(_ptr(k[name]) for name in (
            "dims", "degree", "active", "index", "pos_ptr", "pos_row", "pos_val",
            "neg_ptr", "neg_row", "neg_val", "slack")),
            trie.n_nodes, *(_ptr(k[name]) for name in (
            "node_parent", "node_axis", "node_basis", "mono_node")))  # fmt: skip
        self._ref = ctypes.byref(self._struct)

    def _boxes(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr, int]:
        lo, hi = _f64(np.atleast_2d(lo)), _f64(np.atleast_2d(hi))
        if lo.shape != hi.shape or lo.shape[1] != self.n:
            raise SolverError("vimcert", f"boxes must be (N, {self.n}), not {lo.shape}", "")
        return lo, hi, lo.shape[0]

    def monomials(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
        """:meth:`TrigPoly.monomials`: interval ranges ``(N, S)`` of every monomial."""
        lo, hi, n_box = self._boxes(lo, hi)
        mlo, mhi = np.empty((n_box, self.size)), np.empty((n_box, self.size))
        status = self._lib.vk_monomials(
            self._ref, n_box, self.n, _ptr(lo), _ptr(hi), _ptr(mlo), _ptr(mhi)
        )
        _check(status, "enclosing monomials")
        return mlo, mhi

    def enclose(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
        """:meth:`TrigPoly.enclose`: rigorous enclosures ``(N, E)`` of ``f`` over each box."""
        lo, hi, n_box = self._boxes(lo, hi)
        out_lo, out_hi = np.empty((n_box, self.n_out)), np.empty((n_box, self.n_out))
        status = self._lib.vk_enclose(
            self._ref, n_box, self.n, _ptr(lo), _ptr(hi), _ptr(out_lo), _ptr(out_hi)
        )
        _check(status, "enclosing a trig polynomial")
        return out_lo, out_hi

    def stack_enclose(self, e: int, variables: list[int], lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr]:
        """:meth:`TrigStackEnclosure.enclose` before reshaping: ``(N, e)`` twice, ``(N, n)``.

        The polynomial must stack the ``e`` values and their derivatives along
        ``variables``, in that order.
        """
        if self.n_out != e * (len(variables) + 1):
            raise SolverError("vimcert", "the stack does not match its variables", "")
        lo, hi, n_box = self._boxes(lo, hi)
        flo, fhi = np.empty((n_box, e)), np.empty((n_box, e))
        score = np.empty((n_box, self.n))
        var = np.asarray(variables, dtype=np.int64)
        status = self._lib.vk_stack_enclose(
            self._ref, e, var.size, _ptr(var), n_box, self.n, _ptr(lo), _ptr(hi),
            _ptr(flo), _ptr(fhi), _ptr(score),
        )  # fmt: skip
        _check(status, "enclosing a matrix stack")
        return flo, fhi, score


def order_slack(stack: Any, e: int, variables: list[int], lo: Arr, hi: Arr) -> Arr:
    """How far ``(N, e)`` the kernel's stack enclosure may lie outside NumPy's (the same boxes).

    The two differ only in the order of the float sums over monomials; each sum is within
    ``g = gamma_(2S+4) sum |a|`` of the exact one (per output ``a`` of ``stack``) and each
    later operation within a relative ``2^-52`` of its result, so the value outputs differ
    by at most ``2 g`` plus rounding, and the mean-value form adds the derivative outputs'
    ``2 g`` times the half-widths. Bound used: ``(4 gamma + 2^-46) (A_0 + sum_v A_v h_v)``
    plus the smallest normal, with ``A`` the coefficient magnitudes.
    """
    lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
    mags = np.sum(np.abs(stack.coef), axis=0)
    half = np.maximum(hi - lo, 0.0)[:, variables]  # (N, p), at least the half-widths
    scale = mags[:e] + half @ mags[e:].reshape(len(variables), e)
    return (4.0 * gamma(2 * stack.size + 4, 1.01) + 2.0**-46) * scale + 2.0**-1000


def kernel_for(poly: Any) -> PolyKernel:
    """The compiled kernel of ``poly``.

    Raises
    ------
    SolverError
        No compiler, or compilation failed (:func:`available` says so beforehand).
    """
    lib = _require()
    return PolyKernel(poly, lib)


def cholesky_ok(lo: Arr, hi: Arr) -> NDArray[np.bool_]:
    """:func:`~vimcert.bounds.interval.cholesky.interval_cholesky_ok` in C: ``(N,)`` from ``(N, k, k)``.

    The same decision as NumPy's, matrix by matrix (tested on generated matrices).
    """
    lib = _require()
    lo, hi = _f64(lo), _f64(hi)
    if lo.shape != hi.shape or lo.ndim != 3 or lo.shape[1] != lo.shape[2]:
        raise SolverError("vimcert", f"matrices must be (N, k, k), not {lo.shape}", "")
    ok = np.zeros(lo.shape[0], dtype=np.uint8)
    status = lib.vk_cholesky_ok(
        lo.shape[0],
        lo.shape[1],
        _ptr(lo),
        _ptr(hi),
        ok.ctypes.data_as(ctypes.POINTER(ctypes.c_uint8)),
    )
    _check(status, "Cholesky")
    return ok.astype(bool)


def natural(
    mono: tuple[Arr, Arr],
    blocks: tuple[IntArr, Arr],
    sel: IntArr,
    coef: Arr,
    slack: Arr,
    roundings: int,
) -> tuple[Arr, Arr]:
    """The congruence bound's natural enclosure of derivative blocks ``sel``, ``(N, len(sel), E)``.

    ``mono`` are the monomial ranges ``(N, S)``, ``blocks`` the map and weights ``(B, s0)``
    of the derivative blocks, ``coef`` the transformed coefficients ``(N, s0, E)``,
    ``slack`` ``(N, B, E)`` and ``roundings`` the count the radius sums are inflated for
    (:func:`vimcert.bounds.interval.linalg.inflate`).
    """
    lib = _require()
    mlo, mhi = _f64(mono[0]), _f64(mono[1])
    bmap = np.ascontiguousarray(blocks[0], dtype=np.int64)
    w = _f64(blocks[1])
    sel = np.ascontiguousarray(sel, dtype=np.int64)
    coef, slack = _f64(coef), _f64(slack)
    absd = np.abs(coef)
    n_box, n_mono = mlo.shape
    s0, n_out = coef.shape[1], coef.shape[2]
    out_lo = np.empty((n_box, sel.size, n_out))
    out_hi = np.empty((n_box, sel.size, n_out))
    infl = inflate_factor(roundings)
    status = lib.vk_natural(
        n_box, n_mono, s0, n_out, sel.size, _ptr(sel), bmap.shape[0], _ptr(bmap), _ptr(w),
        _ptr(mlo), _ptr(mhi), _ptr(coef), _ptr(absd), _ptr(slack), infl,
        _ptr(out_lo), _ptr(out_hi),
    )  # fmt: skip
    _check(status, "natural")
    return out_lo, out_hi


def dot_axis1(a: tuple[Arr, Arr], q: tuple[Arr, Arr], g: float) -> tuple[Arr, Arr]:
    """``sum_b [a]_(n, b, ...) [q]_(n, b)`` enclosed, ``(N, ...)``; ``g`` the sum's gamma.

    :func:`vimcert.bounds.trig.taylor.dot_axis1` in C (it chooses).
    """
    lib = _require()
    alo, ahi = _f64(a[0]), _f64(a[1])
    n_box, n_terms = alo.shape[0], alo.shape[1]
    rest = alo.shape[2:]
    qlo = _f64(np.broadcast_to(q[0], (n_box, n_terms)))
    qhi = _f64(np.broadcast_to(q[1], (n_box, n_terms)))
    width = int(np.prod(rest)) if rest else 1
    out_lo, out_hi = np.empty((n_box, *rest)), np.empty((n_box, *rest))
    lib.vk_dot_axis1(
        n_box, n_terms, width, _ptr(alo), _ptr(ahi), _ptr(qlo), _ptr(qhi), g,
        _ptr(out_lo), _ptr(out_hi),
    )  # fmt: skip
    return out_lo, out_hi


def trig(lo: Arr, hi: Arr, which: str) -> tuple[Arr, Arr]:
    """The C kernel's ``cos`` (``which="cos"``) or ``sin`` of intervals, entrywise (tests)."""
    lib = _require()
    lo, hi = _f64(lo).ravel(), _f64(hi).ravel()
    out_lo, out_hi = np.empty_like(lo), np.empty_like(hi)
    lib.vk_trig(lo.size, _ptr(lo), _ptr(hi), 1 if which == "sin" else 0, _ptr(out_lo), _ptr(out_hi))
    return out_lo, out_hi
