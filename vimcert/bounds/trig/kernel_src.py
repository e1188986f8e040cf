"""The C source of the compiled interval kernel (:mod:`vimcert.bounds.trig.kernel`).

One generic library serves every polynomial: the polynomial's tables (basis index,
coefficients split by sign, slack) are passed in a struct, so one compilation (cached on
disk) serves every robot, stack and sign. Each C function mirrors a NumPy function
operation by operation, in the same order (noted at each function), with the same
outward rounding:

- ``rup``/``rdown`` are :func:`vimcert.bounds.interval.arith.rup`/``rdown`` (round to nearest,
  then ``x (1 +- 2^-52)`` and the smallest normal; NaN propagates like ``numpy.maximum``);
- ``itrig`` is ``interval._trig`` (libm ``cos``/``sin`` at the endpoints, widened by
  ``2^-46`` absolute, the same phase test and slack);
- ``poly_mono`` is :meth:`TrigPoly.monomials` (the products of monomials with a common
  prefix of index rows computed once, each the same operation on the same operands as
  NumPy's); ``poly_sum`` is ``TrigPoly._sum`` except
  for the order of the float sums (sequential over the nonzero coefficients instead of
  BLAS), which the a-priori bound ``gamma_(2S+4) sum |a|`` covers in any order;
- ``vk_stack_enclose`` is :meth:`TrigStackEnclosure.enclose` (natural enclosure intersected
  with the mean-value form);
- ``vk_natural`` is the natural enclosure of the congruence bound's transformed derivative
  blocks (``natural`` in ``CongruenceBound._enclose_chunk``), again with the sums over
  monomials in sequence (covered by the bound's a-priori ``gamma`` terms in any order);
- ``vk_dot_axis1`` is ``trig_taylor.sum_axis1`` of ``interval.mul`` products (the products
  in NumPy's order, their sum sequential; ``sum_axis1``'s ``gamma`` bound holds in any order);
- ``vk_cholesky_ok`` is :func:`vimcert.bounds.interval.cholesky.interval_cholesky_ok` (the same
  decision: it stops at the first pivot that fails, where NumPy carries on with a dummy).

It must be compiled without contraction into fused multiply-adds and without fast-math
(:data:`vimcert.bounds.trig.kernel.FLAGS`), so that every ``+ - * /`` is one correctly
rounded IEEE operation in the default rounding mode, as NumPy's are.
"""

from __future__ import annotations

__all__ = ["ABI", "SOURCE"]

#: Version of the C interface (the struct layout and signatures); bump on any change.
ABI = 5

SOURCE = r"""
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <float.h>

typedef struct {
    int64_t d;             /* axes (variables the polynomial depends on) */
    int64_t S;             /* monomials */
    int64_t E;             /* outputs */
    int64_t bmax;          /* largest basis size 2 m + 1 over the axes */
    const int64_t* dims;   /* (d,) variable of each axis */
    const int64_t* degree; /* (d,) degree m of each axis */
    const int64_t* active; /* (d,) 0 when every monomial has index 0 on the axis */
    const int64_t* index;  /* (S, d) basis index: 0 is 1, 2j-1 cos(j q), 2j sin(j q) */
    const int64_t* pos_ptr;  /* (E+1,) CSR by output of the positive coefficients */
    const int64_t* pos_row;
    const double* pos_val;
    const int64_t* neg_ptr;  /* (E+1,) CSR by output of the negative coefficients */
    const int64_t* neg_row;
    const double* neg_val;
    const double* slack;   /* (E,) rounding of the sums plus the certified residual */
    int64_t n_nodes;       /* prefix products: the trie of the index rows over active axes */
    const int64_t* node_parent; /* (n_nodes,) the prefix one axis shorter, -1 at the root */
    const int64_t* node_axis;   /* (n_nodes,) the axis of the node's last factor */
    const int64_t* node_basis;  /* (n_nodes,) that factor's basis index */
    const int64_t* mono_node;   /* (S,) each monomial's full product, -1: the constant 1 */
} vk_poly;

static const double UP = 1.0 + 0x1p-52;
static const double DOWN = 1.0 - 0x1p-52;
static const double TINY = 0x1p-1022;
static const double PI = 3.141592653589793;
static const double SLACK = 1e-9;
static const double TRIG_MAX_ARG = 1e6;
static const double TRIG_MARGIN = 0x1p-46;

/* numpy.maximum / numpy.minimum (NaN propagates) and numpy.fmax / numpy.fmin (NaN skipped) */
static inline double np_max(double a, double b) { return (a >= b || a != a) ? a : b; }
static inline double np_min(double a, double b) { return (a <= b || a != a) ? a : b; }
static inline double np_fmax(double a, double b) { return (a >= b || b != b) ? a : b; }
static inline double np_fmin(double a, double b) { return (a <= b || b != b) ? a : b; }

static inline double rup(double x) {
    return np_max(np_max(x * UP, x * DOWN) + TINY, -DBL_MAX);
}
static inline double rdown(double x) {
    return np_min(np_min(x * UP, x * DOWN) - TINY, DBL_MAX);
}

/* interval.mul */
static inline void imul(double al, double ah, double bl, double bh, double* lo, double* hi) {
    double p1 = al * bl, p2 = al * bh, p3 = ah * bl, p4 = ah * bh;
    *lo = rdown(np_fmin(np_fmin(p1, p2), np_fmin(p3, p4)));
    *hi = rup(np_fmax(np_fmax(p1, p2), np_fmax(p3, p4)));
}

/* interval._hits */
static inline int hits(double lo, double hi, double phase) {
    double k = ceil((lo - phase) / (2.0 * PI) - SLACK);
    return k * (2.0 * PI) + phase <= hi + SLACK * (1.0 + fabs(hi));
}

/* interval._trig: which 0 is cos (top 0, bottom pi), 1 is sin (top pi/2, bottom -pi/2) */
static inline void itrig(double al, double ah, int which, double* lo, double* hi) {
    double fa = which ? sin(al) : cos(al);
    double fb = which ? sin(ah) : cos(ah);
    double top = which ? 0.5 * PI : 0.0, bottom = which ? -0.5 * PI : PI;
    double l = np_min(fa, fb) - TRIG_MARGIN, h = np_max(fa, fb) + TRIG_MARGIN;
    int wide = !((ah - al) < 2.0 * PI) || !(fabs(al) < TRIG_MAX_ARG) || !(fabs(ah) < TRIG_MAX_ARG);
    *hi = (wide || hits(al, ah, top)) ? 1.0 : np_min(h, 1.0);
    *lo = (wide || hits(al, ah, bottom)) ? -1.0 : np_max(l, -1.0);
}

/* Boxes are processed in blocks of BLOCK (lanes), laid out [item][lane], so the lanes'
   independent chains of operations interleave; each lane's operations and their order are
   those of one box alone. A short last block repeats its last box in the spare lanes. */
#define BLOCK 8

typedef struct {
    double* blo; double* bhi; /* (d, bmax, BLOCK) basis ranges */
    double* mlo; double* mhi; /* (S, BLOCK) monomial ranges */
    double* xlo; double* xhi; /* (n, BLOCK) the block's boxes */
    double* nlo; double* nhi; /* (n_nodes, BLOCK) prefix products */
} scratch;

static int scratch_new(const vk_poly* p, int64_t n, scratch* w) {
    size_t nb = (size_t)(p->d * p->bmax + 1) * BLOCK, ns = (size_t)(p->S + 1) * BLOCK;
    size_t nx = (size_t)(n + 1) * BLOCK, nn = (size_t)(p->n_nodes + 1) * BLOCK;
    w->blo = malloc(nb * sizeof(double)); w->bhi = malloc(nb * sizeof(double));
    w->mlo = malloc(ns * sizeof(double)); w->mhi = malloc(ns * sizeof(double));
    w->xlo = malloc(nx * sizeof(double)); w->xhi = malloc(nx * sizeof(double));
    w->nlo = malloc(nn * sizeof(double)); w->nhi = malloc(nn * sizeof(double));
    return (w->blo && w->bhi && w->mlo && w->mhi && w->xlo && w->xhi && w->nlo && w->nhi)
        ? 0 : -1;
}

static void scratch_free(scratch* w) {
    free(w->blo); free(w->bhi); free(w->mlo); free(w->mhi); free(w->xlo); free(w->xhi);
    free(w->nlo); free(w->nhi);
}

/* Boxes i0 .. i0 + BLOCK - 1 of (N, n) lo/hi into w->xlo/xhi (n, BLOCK). */
static void load_block(const double* lo, const double* hi, int64_t i0, int64_t N, int64_t n,
                       scratch* w) {
    for (int b = 0; b < BLOCK; ++b) {
        int64_t i = i0 + b < N ? i0 + b : N - 1;
        for (int64_t j = 0; j < n; ++j) {
            w->xlo[j * BLOCK + b] = lo[i * n + j];
            w->xhi[j * BLOCK + b] = hi[i * n + j];
        }
    }
}

/* TrigPoly._basis then TrigPoly.monomials, for the block's boxes xlo/xhi (n, BLOCK) */
static void poly_mono(const vk_poly* p, const double* xlo, const double* xhi, scratch* w) {
    for (int64_t ax = 0; ax < p->d; ++ax) {
        const double* a = xlo + p->dims[ax] * BLOCK;
        const double* b = xhi + p->dims[ax] * BLOCK;
        double* cl = w->blo + ax * p->bmax * BLOCK;
        double* ch = w->bhi + ax * p->bmax * BLOCK;
        for (int l = 0; l < BLOCK; ++l) { cl[l] = 1.0; ch[l] = 1.0; }
        for (int64_t j = 1; j <= p->degree[ax]; ++j) {
            double* ccl = cl + (2 * j - 1) * BLOCK; double* cch = ch + (2 * j - 1) * BLOCK;
            double* scl = cl + 2 * j * BLOCK; double* sch = ch + 2 * j * BLOCK;
            for (int l = 0; l < BLOCK; ++l) {
                double ja = a[l], jb = b[l];
                if (j > 1) { ja = rdown((double)j * a[l]); jb = rup((double)j * b[l]); }
                itrig(ja, jb, 0, ccl + l, cch + l);
                itrig(ja, jb, 1, scl + l, sch + l);
            }
        }
    }
    /* Each monomial is 1 times its factors on the active axes in axis order, as in NumPy;
       monomials sharing a prefix of index rows share its products (the trie's nodes come
       parents first), so every product is the same operation on the same operands. */
    double ones[BLOCK];
    for (int l = 0; l < BLOCK; ++l) ones[l] = 1.0;
    for (int64_t u = 0; u < p->n_nodes; ++u) {
        int64_t at = (p->node_axis[u] * p->bmax + p->node_basis[u]) * BLOCK;
        const double* fl = w->blo + at; const double* fh = w->bhi + at;
        int64_t par = p->node_parent[u];
        const double* pl = par < 0 ? ones : w->nlo + par * BLOCK;
        const double* ph = par < 0 ? ones : w->nhi + par * BLOCK;
        double* ml = w->nlo + u * BLOCK; double* mh = w->nhi + u * BLOCK;
        for (int l = 0; l < BLOCK; ++l) imul(pl[l], ph[l], fl[l], fh[l], ml + l, mh + l);
    }
    for (int64_t s = 0; s < p->S; ++s) {
        int64_t u = p->mono_node[s];
        const double* sl = u < 0 ? ones : w->nlo + u * BLOCK;
        const double* sh = u < 0 ? ones : w->nhi + u * BLOCK;
        double* ml = w->mlo + s * BLOCK; double* mh = w->mhi + s * BLOCK;
        for (int l = 0; l < BLOCK; ++l) { ml[l] = sl[l]; mh[l] = sh[l]; }
    }
}

/* TrigPoly._sum for the block and its first lim outputs: low = mlo.pos + mhi.neg,
   high = mhi.pos + mlo.neg; out (BLOCK, E) */
static void poly_sum_first(const vk_poly* p, const scratch* w, int64_t lim, double* out_lo,
                           double* out_hi) {
    for (int64_t e = 0; e < lim; ++e) {
        double lp[BLOCK], hp[BLOCK], ln[BLOCK], hn[BLOCK];
        for (int l = 0; l < BLOCK; ++l) { lp[l] = 0.0; hp[l] = 0.0; ln[l] = 0.0; hn[l] = 0.0; }
        for (int64_t k = p->pos_ptr[e]; k < p->pos_ptr[e + 1]; ++k) {
            const double* ml = w->mlo + p->pos_row[k] * BLOCK;
            const double* mh = w->mhi + p->pos_row[k] * BLOCK;
            double a = p->pos_val[k];
            for (int l = 0; l < BLOCK; ++l) { lp[l] += ml[l] * a; hp[l] += mh[l] * a; }
        }
        for (int64_t k = p->neg_ptr[e]; k < p->neg_ptr[e + 1]; ++k) {
            const double* ml = w->mlo + p->neg_row[k] * BLOCK;
            const double* mh = w->mhi + p->neg_row[k] * BLOCK;
            double a = p->neg_val[k];
            for (int l = 0; l < BLOCK; ++l) { ln[l] += mh[l] * a; hn[l] += ml[l] * a; }
        }
        for (int l = 0; l < BLOCK; ++l) {
            out_lo[l * p->E + e] = rdown((lp[l] + ln[l]) - p->slack[e]);
            out_hi[l * p->E + e] = rup((hp[l] + hn[l]) + p->slack[e]);
        }
    }
}

/* poly_sum_first for every output */
static void poly_sum(const vk_poly* p, const scratch* w, double* out_lo, double* out_hi) {
    poly_sum_first(p, w, p->E, out_lo, out_hi);
}

static int64_t lanes(int64_t i0, int64_t N) { return N - i0 < BLOCK ? N - i0 : BLOCK; }

int vk_abi(void) { return ABI_VERSION; }

/* interval.cos / interval.sin, entrywise (for the tests of the primitive) */
void vk_trig(int64_t N, const double* lo, const double* hi, int which, double* out_lo,
             double* out_hi) {
    for (int64_t i = 0; i < N; ++i) itrig(lo[i], hi[i], which, out_lo + i, out_hi + i);
}

/* TrigPoly.monomials over N boxes (n variables): (N, S) */
int vk_monomials(const vk_poly* p, int64_t N, int64_t n, const double* lo, const double* hi,
                 double* mlo, double* mhi) {
    scratch w;
    if (scratch_new(p, n, &w) != 0) { scratch_free(&w); return -1; }
    for (int64_t i0 = 0; i0 < N; i0 += BLOCK) {
        load_block(lo, hi, i0, N, n, &w);
        poly_mono(p, w.xlo, w.xhi, &w);
        for (int64_t l = 0; l < lanes(i0, N); ++l)
            for (int64_t s = 0; s < p->S; ++s) {
                mlo[(i0 + l) * p->S + s] = w.mlo[s * BLOCK + l];
                mhi[(i0 + l) * p->S + s] = w.mhi[s * BLOCK + l];
            }
    }
    scratch_free(&w);
    return 0;
}

/* TrigPoly.enclose over N boxes: (N, E) */
int vk_enclose(const vk_poly* p, int64_t N, int64_t n, const double* lo, const double* hi,
               double* out_lo, double* out_hi) {
    scratch w;
    int status = scratch_new(p, n, &w);
    double* tl = malloc((size_t)(p->E + 1) * BLOCK * sizeof(double));
    double* th = malloc((size_t)(p->E + 1) * BLOCK * sizeof(double));
    if (status != 0 || !tl || !th) status = -1;
    for (int64_t i0 = 0; i0 < N && status == 0; i0 += BLOCK) {
        load_block(lo, hi, i0, N, n, &w);
        poly_mono(p, w.xlo, w.xhi, &w);
        poly_sum(p, &w, tl, th);
        for (int64_t q = 0; q < lanes(i0, N) * p->E; ++q) {
            out_lo[i0 * p->E + q] = tl[q];
            out_hi[i0 * p->E + q] = th[q];
        }
    }
    scratch_free(&w); free(tl); free(th);
    return status;
}

/* TrigStackEnclosure.enclose over N boxes. p stacks the values (outputs 0..e-1) and the
   derivatives along vars[0..nv-1] (outputs (a+1) e .. (a+2) e - 1); the result is the
   natural enclosure intersected with the mean-value form, (N, e), and the split scores
   (N, n). */
int vk_stack_enclose(const vk_poly* p, int64_t e, int64_t nv, const int64_t* vars,
                     int64_t N, int64_t n, const double* lo, const double* hi,
                     double* flo, double* fhi, double* score) {
    scratch w;
    int status = scratch_new(p, n, &w);
    size_t big = (size_t)(p->E + 1) * BLOCK;
    double* c = malloc((size_t)(n + 1) * BLOCK * sizeof(double)); /* (n, BLOCK) centres */
    double* dl = malloc((size_t)(n + 1) * sizeof(double));
    double* dh = malloc((size_t)(n + 1) * sizeof(double));
    double* jl = calloc((size_t)(n * e + 1), sizeof(double)); /* (e, n): zero off vars */
    double* jh = calloc((size_t)(n * e + 1), sizeof(double));
    double* al = malloc(big * sizeof(double)); /* (BLOCK, E) at the centres */
    double* ah = malloc(big * sizeof(double));
    double* bl = malloc(big * sizeof(double)); /* (BLOCK, E) over the boxes */
    double* bh = malloc(big * sizeof(double));
    if (status != 0 || !c || !dl || !dh || !jl || !jh || !al || !ah || !bl || !bh) status = -1;
    for (int64_t i0 = 0; i0 < N && status == 0; i0 += BLOCK) {
        load_block(lo, hi, i0, N, n, &w);
        for (int64_t q = 0; q < n * BLOCK; ++q)  /* np.clip(lo + 0.5 (hi - lo), lo, hi) */
            c[q] = np_min(np_max(w.xlo[q] + 0.5 * (w.xhi[q] - w.xlo[q]), w.xlo[q]), w.xhi[q]);
        poly_mono(p, c, c, &w);
        poly_sum_first(p, &w, e, al, ah);  /* at the centre only the values are used */
        poly_mono(p, w.xlo, w.xhi, &w);
        poly_sum(p, &w, bl, bh);
        for (int64_t l = 0; l < lanes(i0, N); ++l) {
            int64_t i = i0 + l;
            const double* x0 = lo + i * n;
            const double* x1 = hi + i * n;
            const double *cl = al + l * p->E, *ch = ah + l * p->E;
            const double *nl = bl + l * p->E, *nh = bh + l * p->E;
            for (int64_t j = 0; j < n; ++j) {
                dl[j] = rdown(x0[j] - c[j * BLOCK + l]);
                dh[j] = rup(x1[j] - c[j * BLOCK + l]);
            }
            for (int64_t a = 0; a < nv; ++a)
                for (int64_t q = 0; q < e; ++q) {
                    jl[q * n + vars[a]] = nl[(a + 1) * e + q];
                    jh[q * n + vars[a]] = nh[(a + 1) * e + q];
                }
            double* sc = score + i * n;
            for (int64_t j = 0; j < n; ++j) sc[j] = 0.0;
            for (int64_t q = 0; q < e; ++q) {
                /* iv.mul of the Jacobian and the offsets, iv.sum_last over the variables */
                double sl, sh, pl, ph;
                imul(jl[q * n], jh[q * n], dl[0], dh[0], &sl, &sh);
                for (int64_t j = 1; j < n; ++j) {
                    imul(jl[q * n + j], jh[q * n + j], dl[j], dh[j], &pl, &ph);
                    sl = rdown(sl + pl);
                    sh = rup(sh + ph);
                }
                double mvl = rdown(cl[q] + sl), mvh = rup(ch[q] + sh);
                flo[i * e + q] = np_max(mvl, nl[q]);
                fhi[i * e + q] = np_min(mvh, nh[q]);
                for (int64_t j = 0; j < n; ++j) {  /* _score: sum over outputs of |J| */
                    double m = np_max(fabs(jl[q * n + j]), fabs(jh[q * n + j]));
                    sc[j] += isfinite(m) ? m : DBL_MAX;
                }
            }
            for (int64_t j = 0; j < n; ++j) sc[j] = sc[j] * (x1[j] - x0[j]);
        }
    }
    scratch_free(&w);
    free(c); free(dl); free(dh); free(jl); free(jh); free(al); free(ah); free(bl); free(bh);
    return status;
}

/* interval.sq, interval.sub, interval.sqrt, interval.div */
static inline void isq(double al, double ah, double* lo, double* hi) {
    double l2 = al * al, h2 = ah * ah;
    double l = al > 0.0 ? l2 : (ah < 0.0 ? h2 : 0.0);
    *lo = np_max(rdown(l), 0.0);
    *hi = rup(np_max(l2, h2));
}

static inline void isub(double al, double ah, double bl, double bh, double* lo, double* hi) {
    *lo = rdown(al - bh);
    *hi = rup(ah - bl);
}

static inline void isqrt(double al, double ah, double* lo, double* hi) {
    *lo = np_max(rdown(sqrt(np_max(al, 0.0))), 0.0);
    *hi = rup(sqrt(ah));
}

static inline void idiv(double al, double ah, double bl, double bh, double* lo, double* hi) {
    double p1 = al / bl, p2 = al / bh, p3 = ah / bl, p4 = ah / bh;
    int straddles = (bl <= 0.0) && (bh >= 0.0);
    *lo = straddles ? -INFINITY : rdown(np_fmin(np_fmin(p1, p2), np_fmin(p3, p4)));
    *hi = straddles ? INFINITY : rup(np_fmax(np_fmax(p1, p2), np_fmax(p3, p4)));
}

/* cholesky.interval_cholesky_ok over N symmetric interval matrices (k, k), lower triangle */
int vk_cholesky_ok(int64_t N, int64_t k, const double* lo, const double* hi, uint8_t* ok) {
    double* ll = malloc((size_t)(k * k + 1) * sizeof(double));
    double* lh = malloc((size_t)(k * k + 1) * sizeof(double));
    if (!ll || !lh) { free(ll); free(lh); return -1; }
    for (int64_t m = 0; m < N; ++m) {
        const double* a0 = lo + m * k * k;
        const double* a1 = hi + m * k * k;
        int good = 1;
        for (int64_t q = 0; q < k * k && good; ++q) good = isfinite(a0[q]) && isfinite(a1[q]);
        for (int64_t j = 0; j < k && good; ++j) {
            double dl = a0[j * k + j], dh = a1[j * k + j], sl, sh;
            for (int64_t p = 0; p < j; ++p) {
                isq(ll[j * k + p], lh[j * k + p], &sl, &sh);
                isub(dl, dh, sl, sh, &dl, &dh);
            }
            if (!(dl > 0.0)) { good = 0; break; }
            double rl, rh;
            isqrt(dl, dh, &rl, &rh);
            ll[j * k + j] = rl; lh[j * k + j] = rh;
            good = isfinite(rl) && isfinite(rh);
            for (int64_t i = j + 1; i < k && good; ++i) {
                double al = a0[i * k + j], ah = a1[i * k + j], pl, ph;
                for (int64_t p = 0; p < j; ++p) {
                    imul(ll[i * k + p], lh[i * k + p], ll[j * k + p], lh[j * k + p], &pl, &ph);
                    isub(al, ah, pl, ph, &al, &ah);
                }
                idiv(al, ah, rl, rh, ll + i * k + j, lh + i * k + j);
                good = isfinite(ll[i * k + j]) && isfinite(lh[i * k + j]);
            }
        }
        ok[m] = (uint8_t)good;
    }
    free(ll); free(lh);
    return 0;
}

/* CongruenceBound._enclose_chunk's natural(): per box i and block b = sel[q],
   mid = sum_s (mc[map[b, s]] w[b, s]) coef[i, s, :], rad = sum_s (mr[map[b, s]] |w[b, s]|)
   absd[i, s, :] inflated (factor infl, then + 1e-300, rounded up), plus slack[i, b, :];
   out (N, nsel, E) = [rdown(mid - rad), rup(mid + rad)]. */
int vk_natural(int64_t N, int64_t S, int64_t s0, int64_t E, int64_t nsel, const int64_t* sel,
               int64_t nb, const int64_t* map, const double* w, const double* mlo,
               const double* mhi, const double* coef, const double* absd, const double* slack,
               double infl, double* out_lo, double* out_hi) {
    double* mc = malloc((size_t)(S + 1) * sizeof(double));
    double* mr = malloc((size_t)(S + 1) * sizeof(double));
    double* mid = malloc((size_t)(E + 1) * sizeof(double));
    double* rad = malloc((size_t)(E + 1) * sizeof(double));
    if (!mc || !mr || !mid || !rad) { free(mc); free(mr); free(mid); free(rad); return -1; }
    for (int64_t i = 0; i < N; ++i) {
        const double* ml = mlo + i * S;
        const double* mh = mhi + i * S;
        for (int64_t s = 0; s < S; ++s) {
            mc[s] = ml[s] + 0.5 * (mh[s] - ml[s]);
            mr[s] = np_max(rup(mh[s] - mc[s]), rup(mc[s] - ml[s]));
        }
        const double* cf = coef + i * s0 * E;
        const double* ad = absd + i * s0 * E;
        for (int64_t q = 0; q < nsel; ++q) {
            int64_t b = sel[q];
            for (int64_t e = 0; e < E; ++e) { mid[e] = 0.0; rad[e] = 0.0; }
            for (int64_t s = 0; s < s0; ++s) {
                double wb = w[b * s0 + s];
                if (wb == 0.0) continue;  /* an exact zero term */
                double wc = mc[map[b * s0 + s]] * wb, wr = mr[map[b * s0 + s]] * fabs(wb);
                const double* c = cf + s * E;
                const double* a = ad + s * E;
                for (int64_t e = 0; e < E; ++e) { mid[e] += wc * c[e]; rad[e] += wr * a[e]; }
            }
            const double* sl = slack + (i * nb + b) * E;
            double* lo = out_lo + (i * nsel + q) * E;
            double* hi = out_hi + (i * nsel + q) * E;
            for (int64_t e = 0; e < E; ++e) {
                double r = rup(rup(rad[e] * infl + 1e-300) + sl[e]);
                lo[e] = rdown(mid[e] - r);
                hi[e] = rup(mid[e] + r);
            }
        }
    }
    free(mc); free(mr); free(mid); free(rad);
    return 0;
}

/* trig_taylor.sum_axis1(*interval.mul(A, q)) for A (N, B, F), q (N, B): (N, F); g is
   sum_axis1's gamma_(B+2) (times its safety 1.01) */
void vk_dot_axis1(int64_t N, int64_t B, int64_t F, const double* alo, const double* ahi,
                  const double* qlo, const double* qhi, double g, double* out_lo,
                  double* out_hi) {
    for (int64_t i = 0; i < N; ++i)
        for (int64_t f = 0; f < F; ++f) {
            double sl = 0.0, sh = 0.0, el = 0.0, eh = 0.0, pl, ph;
            for (int64_t b = 0; b < B; ++b) {
                int64_t at = (i * B + b) * F + f;
                imul(alo[at], ahi[at], qlo[i * B + b], qhi[i * B + b], &pl, &ph);
                sl += pl; sh += ph; el += fabs(pl); eh += fabs(ph);
            }
            out_lo[i * F + f] = rdown(sl - rup(g * el * 1.01));
            out_hi[i * F + f] = rup(sh + rup(g * eh * 1.01));
        }
}
"""
