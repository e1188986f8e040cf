
/* vimcert run-time stiffness filter (C99). The same arithmetic as vimcert/runtime/kernel.py:
   symmetrise, project onto K_lo <= K <= K_hi, rate-limit Kdot <= 2 mu K. */
#include <math.h>

#ifndef VIMCERT_RT_NMAX
#define VIMCERT_RT_NMAX 12
#endif
#define VIMCERT_RT_SWEEPS @SWEEPS@
#define VIMCERT_RT_SAFETY @SAFETY@
#define VIMCERT_RT_NEGLIGIBLE @NEGLIGIBLE@
#define VIMCERT_RT_ENVELOPE_TOL @ENVTOL@
#define VIMCERT_RT_BISECTIONS @BISECTIONS@
#define VIMCERT_RT_REL @REL@
#define VIMCERT_RT_STURM @STURM@
#define VIMCERT_RT_WARM @WARM@
#define NN (VIMCERT_RT_NMAX * VIMCERT_RT_NMAX)

static int rt_cholesky(const double *A, int n, double *L) {
    int i, j, k;
    for (i = 0; i < n * n; i++) L[i] = 0.0;
    for (j = 0; j < n; j++) {
        double s = A[j * n + j], d;
        for (k = 0; k < j; k++) s = s - L[j * n + k] * L[j * n + k];
        if (!(s > 0.0)) return 0;
        d = sqrt(s);
        L[j * n + j] = d;
        for (i = j + 1; i < n; i++) {
            double t = A[i * n + j];
            for (k = 0; k < j; k++) t = t - L[i * n + k] * L[j * n + k];
            L[i * n + j] = t / d;
        }
    }
    return 1;
}

static void rt_matmul(const double *A, const double *B, int n, double *C) {
    int i, j, k;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double s = 0.0;
            for (k = 0; k < n; k++) s = s + A[i * n + k] * B[k * n + j];
            C[i * n + j] = s;
        }
}

static void rt_matmul_bt(const double *A, const double *B, int n, double *C) {
    int i, j, k;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double s = 0.0;
            for (k = 0; k < n; k++) s = s + A[i * n + k] * B[j * n + k];
            C[i * n + j] = s;
        }
}

static void rt_symmetrise(double *A, int n) {
    int i, j;
    for (i = 0; i < n; i++)
        for (j = i + 1; j < n; j++) {
            double v = 0.5 * (A[i * n + j] + A[j * n + i]);
            A[i * n + j] = v;
            A[j * n + i] = v;
        }
}

/* Modified Gram-Schmidt on the columns of Q into out (the identity if degenerate). */
static void rt_orthonormalise(const double *Q, int n, double *out) {
    double v[VIMCERT_RT_NMAX];
    int i, j, k;
    for (j = 0; j < n; j++) {
        double sq = 0.0, d;
        for (i = 0; i < n; i++) v[i] = Q[i * n + j];
        for (k = 0; k < j; k++) {
            double r = 0.0;
            for (i = 0; i < n; i++) r = r + out[i * n + k] * v[i];
            for (i = 0; i < n; i++) v[i] = v[i] - r * out[i * n + k];
        }
        for (i = 0; i < n; i++) sq = sq + v[i] * v[i];
        if (!(sq > 1e-16)) {
            for (i = 0; i < n * n; i++) out[i] = (i % (n + 1) == 0) ? 1.0 : 0.0;
            return;
        }
        d = sqrt(sq);
        for (i = 0; i < n; i++) out[i * n + j] = v[i] / d;
    }
}

/* C = Q^T A Q, symmetrised. */
static void rt_congruence(const double *A, const double *Q, int n, double *C) {
    double T[NN];
    int i, j, k;
    rt_matmul(A, Q, n, T);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double s = 0.0;
            for (k = 0; k < n; k++) s = s + Q[k * n + i] * T[k * n + j];
            C[i * n + j] = s;
        }
    rt_symmetrise(C, n);
}

/* max_i sum_{j != i} |M_ij| (Gershgorin's radius). */
static double rt_off_row_sum(const double *M, int n) {
    double top = 0.0;
    int i, j;
    for (i = 0; i < n; i++) {
        double r = 0.0;
        for (j = 0; j < n; j++)
            if (j != i) r = r + fabs(M[i * n + j]);
        top = (r > top) ? r : top;
    }
    return top;
}

/* Jacobi on M (already Q^T A Q), rotations accumulated onto V (which holds Q on entry); at
   most VIMCERT_RT_SWEEPS sweeps, fewer after a sweep that rotated nothing or (tol > 0) left
   every off-diagonal row sum <= tol. */
static void rt_jacobi(double *M, int n, double *V, double tol) {
    int sweep, r, i, k, m = n + n % 2, pairs = (n + n % 2) / 2, count, rotated;
    int P[VIMCERT_RT_NMAX / 2 + 1], Q[VIMCERT_RT_NMAX / 2 + 1];
    double C[VIMCERT_RT_NMAX / 2 + 1], S[VIMCERT_RT_NMAX / 2 + 1], T[VIMCERT_RT_NMAX / 2 + 1];
    for (sweep = 0; sweep < VIMCERT_RT_SWEEPS; sweep++) {
        rotated = 0;
        for (r = 0; r < m - 1; r++) {
            /* one round of disjoint pairs: the angles first, then the rotations */
            count = 0;
            for (i = 0; i < pairs; i++) {
                int a = (i == 0) ? 0 : 1 + (i - 1 + r) % (m - 1);
                int j = m - 1 - i;
                int b = 1 + (j - 1 + r) % (m - 1);
                int p, q;
                double apq, theta, at, t, c;
                if (a >= n || b >= n) continue;
                p = (a < b) ? a : b;
                q = (a < b) ? b : a;
                apq = M[p * n + q];
                if (fabs(apq) <= VIMCERT_RT_NEGLIGIBLE * (fabs(M[p * n + p]) + fabs(M[q * n + q]))) {
                    M[p * n + q] = 0.0;
                    M[q * n + p] = 0.0;
                    continue;
                }
                theta = (M[q * n + q] - M[p * n + p]) / (2.0 * apq);
                at = fabs(theta);
                t = (at > 1e150) ? 0.5 / at : 1.0 / (at + sqrt(at * at + 1.0));
                if (theta < 0.0) t = -t;
                c = 1.0 / sqrt(t * t + 1.0);
                P[count] = p;
                Q[count] = q;
                C[count] = c;
                S[count] = t * c;
                T[count] = t;
                count++;
                rotated = 1;
            }
            for (i = 0; i < count; i++) {
                int p = P[i], q = Q[i];
                double c = C[i], s = S[i], t = T[i], apq = M[p * n + q];
                /* J^T M J on the symmetric M: the 2 x 2 block in closed form, then rows and
                   columns p, q together */
                M[p * n + p] = M[p * n + p] - t * apq;
                M[q * n + q] = M[q * n + q] + t * apq;
                M[p * n + q] = 0.0;
                M[q * n + p] = 0.0;
                for (k = 0; k < n; k++) {
                    double mkp, mkq, u, w;
                    if (k == p || k == q) continue;
                    mkp = M[k * n + p];
                    mkq = M[k * n + q];
                    u = c * mkp - s * mkq;
                    w = s * mkp + c * mkq;
                    M[k * n + p] = u;
                    M[p * n + k] = u;
                    M[k * n + q] = w;
                    M[q * n + k] = w;
                }
                if (V)
                    for (k = 0; k < n; k++) {
                        double vkp = V[k * n + p], vkq = V[k * n + q];
                        V[k * n + p] = c * vkp - s * vkq;
                        V[k * n + q] = s * vkp + c * vkq;
                    }
            }
        }
        if (!rotated || (tol > 0.0 && rt_off_row_sum(M, n) <= tol)) break;
    }
}

/* E = the projection of S onto the envelope; returns 1 when the envelope was active.
   Venv: the last eigenvectors (warm start), then the last Y; both updated. */
static int rt_project(const double *S, const double *K_lo, const double *Ls, const double *Lp,
                      int n, double *E, double *Venv) {
    double T[NN], W[NN], Y[NN], Yq[NN], I_minus[NN], L[NN], V[NN], scale, change, tol;
    int i, j, k;
    for (i = 0; i < n * n; i++) T[i] = S[i] - K_lo[i];
    rt_matmul(Lp, T, n, W);
    rt_matmul_bt(W, Lp, n, Y);
    rt_symmetrise(Y, n);
    scale = 0.0;
    change = 0.0;
    for (i = 0; i < n; i++) {
        double r = 0.0, c = 0.0;
        for (j = 0; j < n; j++) {
            r = r + fabs(Y[i * n + j]);
            c = c + fabs(Y[i * n + j] - Venv[n * n + i * n + j]);
        }
        scale = (r > scale) ? r : scale;
        change = (c > change) ? c : change;
    }
    for (i = 0; i < n * n; i++) Venv[n * n + i] = Y[i];
    for (i = 0; i < n * n; i++) I_minus[i] = ((i % (n + 1) == 0) ? 1.0 : 0.0) - Y[i];
    if (rt_cholesky(Y, n, L) && rt_cholesky(I_minus, n, L)) {
        for (i = 0; i < n * n; i++) E[i] = S[i];
        return 0;
    }
    tol = VIMCERT_RT_ENVELOPE_TOL * (scale > 1.0 ? scale : 1.0);
    if (change <= VIMCERT_RT_WARM * scale) {
        rt_orthonormalise(Venv, n, V);
        rt_congruence(Y, V, n, Yq);
    } else
        for (i = 0; i < n * n; i++) {
            V[i] = (i % (n + 1) == 0) ? 1.0 : 0.0;
            Yq[i] = Y[i];
        }
    rt_jacobi(Yq, n, V, tol);
    for (i = 0; i < n * n; i++) Venv[i] = V[i];
    rt_matmul(Ls, V, n, T); /* E = K_lo + (Ls V) diag(clip(y)) (Ls V)^T */
    for (k = 0; k < n; k++) {
        double y = Yq[k * n + k];
        y = !(y > 0.0) ? 0.0 : (y > 1.0 ? 1.0 : y);
        for (i = 0; i < n; i++) W[i * n + k] = T[i * n + k] * y;
    }
    rt_matmul_bt(W, T, n, E);
    for (i = 0; i < n * n; i++) E[i] = K_lo[i] + E[i];
    rt_symmetrise(E, n);
    return 1;
}

static double rt_inf_norm(const double *A, int n) {
    double top = 0.0;
    int i, j;
    for (i = 0; i < n; i++) {
        double r = 0.0;
        for (j = 0; j < n; j++) r = r + fabs(A[i * n + j]);
        top = (r > top) ? r : top;
    }
    return top;
}

/* Whether a K - s Delta - m I is positive definite (Cholesky), m = SAFETY (a kn + s dn). */
static int rt_rate_admits(const double *K, const double *Delta, double a, double s, double kn,
                          double dn, int n) {
    double A[NN], L[NN], m = VIMCERT_RT_SAFETY * (a * kn + s * dn);
    int i;
    for (i = 0; i < n * n; i++) A[i] = a * K[i] - s * Delta[i];
    for (i = 0; i < n; i++) A[i * n + i] = A[i * n + i] - m;
    return rt_cholesky(A, n, L);
}

/* The largest Ritz value of M from n Lanczos steps (full re-orthogonalisation), its
   tridiagonal's top eigenvalue by VIMCERT_RT_STURM Sturm bisections: steers the rate search. */
static double rt_ritz_top(const double *M, int n) {
    double Q[NN], alpha[VIMCERT_RT_NMAX], beta[VIMCERT_RT_NMAX], w[VIMCERT_RT_NMAX];
    double norm = rt_inf_norm(M, n), sq = 0.0, d, lo, hi, scale;
    int i, j, c, r, k = n, it;
    for (i = 0; i < n; i++) {
        double v = 1.0 + (double)i / (double)n;
        sq = sq + v * v;
    }
    d = sqrt(sq);
    for (i = 0; i < n; i++) Q[i] = (1.0 + (double)i / (double)n) / d;
    for (j = 0; j < n; j++) {
        double t = 0.0, b;
        for (i = 0; i < n; i++) {
            double u = 0.0;
            for (c = 0; c < n; c++) u = u + M[i * n + c] * Q[j * n + c];
            w[i] = u;
        }
        for (i = 0; i < n; i++) t = t + w[i] * Q[j * n + i];
        alpha[j] = t;
        for (r = 0; r <= j; r++) {
            double p = 0.0;
            for (i = 0; i < n; i++) p = p + w[i] * Q[r * n + i];
            for (i = 0; i < n; i++) w[i] = w[i] - p * Q[r * n + i];
        }
        if (j == n - 1) break;
        sq = 0.0;
        for (i = 0; i < n; i++) sq = sq + w[i] * w[i];
        b = sqrt(sq);
        if (!(b > 1e-12 * norm)) {
            k = j + 1;
            break;
        }
        beta[j] = b;
        for (i = 0; i < n; i++) Q[(j + 1) * n + i] = w[i] / b;
    }
    lo = INFINITY;
    hi = -INFINITY;
    for (j = 0; j < k; j++) {
        double r2 = ((j > 0) ? beta[j - 1] : 0.0) + ((j < k - 1) ? beta[j] : 0.0);
        lo = (alpha[j] - r2 < lo) ? alpha[j] - r2 : lo;
        hi = (alpha[j] + r2 > hi) ? alpha[j] + r2 : hi;
    }
    scale = (hi > -lo) ? hi : -lo;
    if (!(scale > 0.0)) return 0.0;
    for (j = 0; j < k; j++) {
        alpha[j] = alpha[j] / scale;
        beta[j] = beta[j] / scale;
    }
    lo = lo / scale;
    hi = hi / scale;
    for (it = 0; it < VIMCERT_RT_STURM; it++) {
        double x, p0 = 1.0, p1, sign = 1.0;
        int below = 0;
        if (hi - lo <= 1e-10 * ((hi > -lo) ? hi : -lo)) break;
        x = 0.5 * (lo + hi);
        p1 = alpha[0] - x;
        for (j = 0; j < k; j++) {
            double nw;
            if (j > 0) {
                double p2 = (alpha[j] - x) * p1 - beta[j - 1] * beta[j - 1] * p0;
                p0 = p1;
                p1 = p2;
            }
            nw = (p1 != 0.0) ? ((p1 > 0.0) ? 1.0 : -1.0) : -sign;
            if (nw != sign) below = below + 1;
            sign = nw;
        }
        if (below == k)
            hi = x;
        else
            lo = x;
    }
    return lo * scale;
}

/* The largest s in [0, 1] with s Delta <= a K (a Cholesky test proves the one returned),
   found by a geometric bisection inside an eigenvalue bracket; -1 when K is not positive
   definite. */
static double rt_rate_scale(const double *K, const double *Delta, double a, int n) {
    double L[NN], X[NN], M[NN], kn, dn, upper, lower, lo, hi, mid, ritz, guess[3];
    int i, j, k, it;
    kn = rt_inf_norm(K, n);
    dn = rt_inf_norm(Delta, n);
    if (rt_rate_admits(K, Delta, a, 1.0, kn, dn, n)) return 1.0;
    if (!rt_cholesky(K, n, L)) return -1.0;
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++) {
            double t = Delta[i * n + j];
            for (k = 0; k < i; k++) t = t - L[i * n + k] * X[k * n + j];
            X[i * n + j] = t / L[i * n + i];
        }
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double t = X[i * n + j];
            for (k = 0; k < j; k++) t = t - L[j * n + k] * M[i * n + k];
            M[i * n + j] = t / L[j * n + j];
        }
    rt_symmetrise(M, n);
    upper = -INFINITY;
    lower = -INFINITY;
    for (i = 0; i < n; i++) {
        double d = M[i * n + i], r = d;
        for (j = 0; j < n; j++)
            if (j != i) r = r + fabs(M[i * n + j]);
        upper = (r > upper) ? r : upper;
        lower = (d > lower) ? d : lower;
        for (j = i + 1; j < n; j++) {
            double q = 0.5 * (d + M[j * n + j]) + fabs(M[i * n + j]);
            lower = (q > lower) ? q : lower;
        }
    }
    upper = upper * (1.0 + VIMCERT_RT_SAFETY);
    hi = (lower > a) ? a / lower : 1.0;
    ritz = rt_ritz_top(M, n);
    if (ritz > a && a / ritz < hi) hi = a / ritz;
    guess[0] = hi / (1.0 + 0.5 * VIMCERT_RT_REL);
    guess[1] = hi / (1.0 + 1e-5);
    guess[2] = (upper > a) ? a / upper : 1.0;
    lo = 0.0;
    for (it = 0; it < 3; it++)
        if (guess[it] < hi) {
            if (rt_rate_admits(K, Delta, a, guess[it], kn, dn, n)) {
                lo = guess[it];
                break;
            }
            hi = guess[it];
        }
    for (it = 0; it < VIMCERT_RT_BISECTIONS; it++) {
        if (hi <= lo * (1.0 + VIMCERT_RT_REL)) break;
        mid = (lo > 0.0) ? sqrt(lo * hi) : 0.5 * hi;
        if (rt_rate_admits(K, Delta, a, mid, kn, dn, n))
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

/* W: 2 n^2 doubles of warm-start state kept by the caller; vimcert_rt_init sets it. */
void vimcert_rt_init(int n, double *W) {
    int i;
    for (i = 0; i < n * n; i++) W[i] = W[n * n + i] = (i % (n + 1) == 0) ? 1.0 : 0.0;
}

int vimcert_rt_step(int n, const double *K_lo, const double *Ls, const double *Lp, double mu,
                    double bound, double dt, const double *R, double *K, double *W) {
    double S[NN], E[NN], Delta[NN], s;
    int i, j, status;
    if (n < 1 || n > VIMCERT_RT_NMAX) return -1;
    if (!(isfinite(dt) && dt > 0.0)) return 2;
    for (i = 0; i < n * n; i++)
        if (!(isfinite(R[i]) && fabs(R[i]) <= bound)) return 1;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) S[i * n + j] = 0.5 * (R[i * n + j] + R[j * n + i]);
    status = rt_project(S, K_lo, Ls, Lp, n, E, W) ? 4 : 0;
    for (i = 0; i < n * n; i++) Delta[i] = E[i] - K[i];
    s = rt_rate_scale(K, Delta, 2.0 * mu * dt, n);
    if (s < 0.0) return status | 1;
    if (s < 1.0) status |= 8;
    for (i = 0; i < n * n; i++) K[i] = K[i] + s * Delta[i];
    rt_symmetrise(K, n);
    return status;
}

/* A sequence of steps: requests Rs (steps x n x n), applied stiffness written to Ks. */
int vimcert_rt_run(int n, const double *K_lo, const double *Ls, const double *Lp, double mu,
                   double bound, double dt, int steps, const double *Rs, double *K, double *Ks,
                   int *status, double *W) {
    int k, i;
    for (k = 0; k < steps; k++) {
        status[k] = vimcert_rt_step(n, K_lo, Ls, Lp, mu, bound, dt, Rs + (long)k * n * n, K, W);
        if (status[k] < 0) return -1;
        for (i = 0; i < n * n; i++) Ks[(long)k * n * n + i] = K[i];
    }
    return 0;
}
