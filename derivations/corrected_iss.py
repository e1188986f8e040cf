"""The corrected ISS certificate for variable impedance control (docs/certificate.md).

Closed loop (controller Eq. 6 on the rigid-body model): H e'' + D e' + K(t) e = d.
Lyapunov function with a cross term (Kronander-Billard style, with H(q), Hdot and d):

    V = 1/2 e'^T H e' + 1/2 e^T (K + eps D) e + eps e^T H e' = 1/2 x^T P x,   x = (e, e'),
    P = [[K + eps D, eps H], [eps H, H]],

    Vdot = -x^T Q x + (e' + eps e)^T d,
    Q = [[eps K - 1/2 Kdot, -eps/2 Hdot], [-eps/2 Hdot, D - eps H - 1/2 Hdot]],

and under P >= c I, Q >= c I:

    c/2 |x|^2 <= V,   Vdot <= -(c/2) |x|^2 + (1 + eps^2) / (2 c) |d|^2.
"""

import sympy as sp

from vimcert.proof import Derivation, certificate, n, psd, square

P = Derivation("corrected-iss", "Corrected ISS certificate for variable impedance control")

eps = P.scalar("eps", gt=0)
c = P.scalar("c", gt=0)
edot = P.vector("edot", derivative="eddot")
e = P.vector("e", derivative="edot")
d = P.vector("d")
H = P.matrix("H", pd=True, derivative="Hdot")
K = P.matrix("K", pd=True, derivative="Kdot")
D = P.matrix("D", pd=True, constant=True)
eddot, Hdot, Kdot = P["eddot"], P["Hdot"], P["Kdot"]

x = sp.BlockMatrix([[e], [edot]])
Pm = sp.BlockMatrix([[K + eps * D, eps * H], [eps * H, H]])
Q = sp.BlockMatrix(
    [[eps * K - Kdot / 2, -eps / 2 * Hdot], [-eps / 2 * Hdot, D - eps * H - Hdot / 2]]
)
I2 = sp.Identity(2 * n)

V = edot.T * H * edot / 2 + e.T * (K + eps * D) * e / 2 + eps * e.T * H * edot
s = edot + eps * e

T = P.theorem(
    "corrected-iss", "V = 1/2 x^T P x is an ISS Lyapunov function when P >= cI and Q >= cI"
)
T.dynamics(H * eddot, d - D * edot - K * e)
T.assume(psd(Pm - c * I2, "P >= c I"), psd(Q - c * I2, "Q >= c I"))
T.conclude("ISS with gain: c/2 |x|^2 <= V and Vdot <= -(c/2)|x|^2 + (1+eps^2)/(2c) |d|^2")

T.start("V", V, label="V")
T.step("V-quadratic", "=", x.T * Pm * x / 2, note="V = 1/2 x^T P x")
T.start("V-lower-a", c / 2 * x.T * x)
T.step(
    "V-lower",
    "<=",
    x.T * Pm * x / 2,
    hint=certificate(square(sp.Rational(1, 2), x, Pm - c * I2)),
    note="P >= cI bounds V from below",
)
T.start("Vdot", T.ddt(V), label=r"\dot{V}", note="product rule; the closed loop gives H e''")
T.step("Vdot-exact", "=", -x.T * Q * x + s.T * d, note="exact: Vdot = -x^T Q x + (e' + eps e)^T d")
T.step(
    "iss-bound",
    "<=",
    -(c / 2) * x.T * x + (1 + eps**2) / (2 * c) * d.T * d,
    hint=certificate(
        square(1, x, Q - c * I2),
        square(c / (2 * (1 + eps**2)), e - eps * edot),
        square(c / (2 * (1 + eps**2)), s - (1 + eps**2) / c * d),
        note="Q >= cI, then (1+eps^2)|x|^2 = |e' + eps e|^2 + |e - eps e'|^2 and a completed square in d",
    ),
    note="completion of squares",
)

# --- Weighted (scale-invariant) certificate: vimcert.conditions.iss_weighted -------------
# W = diag(K_lo, H) measures x in its own energy norm, G = [eps I, I] (G x = e' + eps e).
# Under P >= c_P W and Q >= kappa W + theta G^T G:
#     c_P/2 x^T W x <= V,   Vdot <= -kappa x^T W x + |d|^2 / (4 theta).

kappa = P.scalar("kappa", gt=0)
theta = P.scalar("theta", gt=0)
c_P = P.scalar("c_P", gt=0)
K_lo = P.matrix("K_lo", pd=True, constant=True)
Z = sp.ZeroMatrix(n, n)
In = sp.Identity(n)
W = sp.BlockMatrix([[K_lo, Z], [Z, H]])
GtG = sp.BlockMatrix([[eps**2 * In, eps * In], [eps * In, In]])

TW = P.theorem(
    "weighted-iss",
    "V is an ISS Lyapunov function in the energy norm x^T W x, W = diag(K_lo, H), "
    "when P >= c_P W and Q >= kappa W + theta G^T G",
)
TW.dynamics(H * eddot, d - D * edot - K * e)
TW.assume(
    psd(Pm - c_P * W, "P >= c_P W"),
    psd(Q - kappa * W - theta * GtG, "Q >= kappa W + theta G^T G"),
)
TW.conclude("c_P/2 x^T W x <= V and Vdot <= -kappa x^T W x + |d|^2/(4 theta)")
TW.start("WV-lower-a", c_P / 2 * x.T * W * x)
TW.step(
    "WV-lower",
    "<=",
    x.T * Pm * x / 2,
    hint=certificate(square(sp.Rational(1, 2), x, Pm - c_P * W)),
    note="P >= c_P W bounds V from below in the energy norm",
)
TW.start("WVdot", TW.ddt(V), label=r"\dot{V}", note="product rule; the closed loop gives H e''")
TW.step("WVdot-exact", "=", -x.T * Q * x + s.T * d, note="exact, as in corrected-iss")
TW.step(
    "weighted-iss-bound",
    "<=",
    -kappa * x.T * W * x + d.T * d / (4 * theta),
    hint=certificate(
        square(1, x, Q - kappa * W - theta * GtG),
        square(theta, s - d / (2 * theta)),
        note="x^T G^T G x = |e' + eps e|^2; complete the square in d",
    ),
    note="completion of squares: no lambda_min(H) anywhere",
)

# --- The region's speed facets (vimcert.conditions.weighted_region.facet_radius) ---------
# With u = e_i, a certified H >= t u u^T (t <= 1/(H^-1)_ii, the effective inertia of joint i)
# gives e'^T H e' >= t e'_i^2: on the facet |e'_i| = vmax_i the energy norm is at least
# t vmax_i^2, which is what sets the region's radius r_W^2.

t_eff = P.scalar("t", gt=0)
u = P.vector("u")
TF = P.theorem(
    "weighted-facet",
    "the effective inertia bounds the kinetic energy on a speed facet: "
    "H >= t u u^T gives e'^T H e' >= t (u^T e')^2",
)
TF.assume(psd(H - t_eff * u * u.T, "H >= t u u^T"))
TF.conclude("t (u^T e')^2 <= e'^T H e' (u = e_i: |e'_i| = vmax_i forces x^T W x >= t vmax_i^2)")
TF.start("facet-a", t_eff * edot.T * u * u.T * edot)
TF.step(
    "facet",
    "<=",
    edot.T * H * edot,
    hint=certificate(square(1, edot, H - t_eff * u * u.T)),
    note="e'^T (H - t u u^T) e' >= 0",
)

# -- What this derivation's report contains beyond its theorems (vimcert/report/spec.py) ---
P.declare_report(
    corrected={"robot": "planar2", "gains": "park-choi-2link.yaml"},
)
