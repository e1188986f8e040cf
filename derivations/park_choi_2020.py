"""Park & Choi 2020, "Input-to-State Stability of Variable Impedance Control for Robotic
Manipulator", Section 3: the Lyapunov argument of Theorem 2 (Eqs. 14-22), Theorem 3 with
the update rule (Eqs. 26-32) and the Case 1 selection guideline (Eqs. 33-37).

Equations are written as the paper prints them; typos are recorded in step notes. The
kernel decides every step; nothing here states a verdict.
"""

import sympy as sp

from vimcert.proof import Derivation, certificate, n, pd, psd, square

P = Derivation(
    "park-choi-2020",
    "Park & Choi 2020: ISS of variable impedance control (Eqs. 14-37)",
)

# -- objects (Section 3: x1 = e, x2 = e') ------------------------------------------------
alpha = P.scalar("alpha", gt=0, lt=1)
x2 = P.vector("x2", derivative="x2dot")
x1 = P.vector("x1", derivative="x2")
d = P.vector("d")
u, v = P.vectors("u v")  # probe vectors for matrix (a)symmetry questions
H = P.matrix("H", pd=True, derivative="Hdot")
K = P.matrix("K", pd=True, derivative="Kdot")
D = P.matrix("D", pd=True, constant=True)
A = P.matrix("A", pd=True)  # the A of (20), read as A = A^T > 0
x2dot, Hdot, Kdot = P["x2dot"], P["Hdot"], P["Kdot"]

V = x2.T * H * x2 / 2 + alpha / 2 * x1.T * K * x1  # (14)
A_ = (1 - alpha) / 2 * K + D - Hdot / 2  # the A defined under (20)

# -- Theorem 2 -------------------------------------------------------------------------
T2 = P.theorem("theorem-2", "Theorem 2: conditions (12) and (13) make the VIM (10) ISS")
T2.dynamics(H * x2dot, -(D * x2 + K * x1 - d))  # (10), second line times H
T2.assume(
    psd((1 - alpha) / alpha * K - Kdot, "(12)"),
    pd(A_, "(13), in the matrix form (20) uses: A > 0"),
)
T2.conclude("the VIM (10) is ISS, via (23)")
T2.start(
    "eq14", T2.ddt(V), label=r"\dot{V}", note="time derivative of V in (14) by the product rule"
)
T2.step(
    "eq15",
    "=",
    x2.T * Hdot * x2 / 2 + x2.T * H * x2dot + alpha / 2 * x1.T * Kdot * x1 + alpha * x1.T * K * x2,
    note="x1' is written x2 (x1' = x2 in (10))",
)
T2.step(
    "eq16",
    "=",
    x2.T * Hdot * x2 / 2
    + x2.T * (-D * x2 - K * x1 + d)
    + alpha / 2 * x1.T * Kdot * x1
    + alpha * x1.T * K * x2,
    note="the VIM (10) substituted for H x2'",
)
T2.step(
    "eq17",
    "=",
    alpha / 2 * x1.T * Kdot * x1
    + (alpha - 1) * x2.T * K * x1
    + x2.T * (Hdot / 2 - D) * x2
    + x2.T * d,
    note="uses K = K^T",
)
T2.step(
    "eq18",
    "<=",
    alpha / 2 * x1.T * Kdot * x1
    + (alpha - 1) / 2 * x1.T * K * x1
    + (alpha - 1) / 2 * x2.T * K * x2
    + x2.T * (Hdot / 2 - D) * x2
    + x2.T * d,
    hint=certificate(
        square((alpha - 1) / 2, x1 - x2, K),
        note="the paper's hint: x2^T K x1 <= 1/2 x1^T K x1 + 1/2 x2^T K x2, applied to the term (alpha-1) x2^T K x1",
    ),
    note="the paper's justification is encoded as its certificate; the kernel checks its sign",
)
T2.step(
    "eq19",
    "=",
    x1.T * (alpha / 2 * Kdot + (alpha - 1) / 2 * K) * x1
    - x2.T * ((1 - alpha) / 2 * K + D - Hdot / 2) * x2
    + x2.T * d,
    note="a rearrangement of (18)",
)
T2.start("eq20a", -x2.T * A * x2 + x2.T * d, note='the paper prints "x2 d"; read as x2^T d')
T2.step(
    "eq20b",
    "=",
    -x2.T * A * x2 / 2 - (x2.T * A * x2 / 2 - x2.T * d + d.T * A.I * d / 2) + d.T * A.I * d / 2,
    note="(20), first line",
)
T2.step(
    "eq20c",
    "=",
    -x2.T * A * x2 / 2 - (x2 - A.I * d).T * A * (x2 - A.I * d) / 2 + d.T * A.I * d / 2,
    note="(20), second line; needs A = A^T",
)
T2.step(
    "eq20",
    "<=",
    -x2.T * A * x2 / 2 + d.T * A.I * d / 2,
    hint=certificate(square(sp.Rational(1, 2), x2 - A.I * d, A)),
    note="(20), third line; needs A > 0",
)
T2.step(
    "eq21",
    "<=",
    -x1.T * ((1 - alpha) / 2 * K - alpha / 2 * Kdot) * x1 - x2.T * A_ * x2 / 2 + d.T * A_.I * d / 2,
    ref="eq19",
    uses=("eq20",),
    hint=certificate(
        square(sp.Rational(1, 2), x2 - A_.I * d, A_),
        note="(20) with A = (1-alpha)/2 K + D - Hdot/2",
    ),
    note="(19) with (20) applied to its last two terms",
)
T2.step(
    "eq22",
    "<=",
    d.T * A_.I * d / 2,
    hint=certificate(
        square(
            1,
            x1,
            (1 - alpha) / 2 * K - alpha / 2 * Kdot,
            psd_by=[(alpha / 2, (1 - alpha) / alpha * K - Kdot)],
        ),
        square(sp.Rational(1, 2), x2, A_),
    ),
    note="under (22) (first line: (12) times alpha/2; second: (13) as A > 0) the first two terms of (21) are <= 0",
)

# -- Case 1 of Section 3.3: d = 0, constant K ---------------------------------------------
C1 = P.theorem("case-1", "Case 1 (d = 0, constant K): (34) gives Vdot < 0", constant=[K])
C1.dynamics(H * x2dot, -(D * x2 + K * x1))
C1.assume(pd((1 - alpha) / 2 * K + D - Hdot / 2, "(34)"))
C1.start("case1-vdot", C1.ddt(V), label=r"\dot{V}", note="V of (14) with Kdot = 0 and d = 0")
C1.step(
    "case1-exact",
    "=",
    -(1 - alpha) * x2.T * K * x1 - x2.T * (D - Hdot / 2) * x2,
    note="the exact derivative (not printed in the paper)",
)
C1.step(
    "eq33",
    "<=",
    -x1.T * ((1 - alpha) / 2 * K) * x1 - x2.T * ((1 - alpha) / 2 * K + D - Hdot / 2) * x2,
    ref="case1-vdot",
    note="the paper: (19) with d = 0 and Kdot = 0",
)
C1.step(
    "eq34",
    "<=",
    sp.ZeroMatrix(1, 1),
    hint=certificate(
        square((1 - alpha) / 2, x1, K),
        square(1, x2, (1 - alpha) / 2 * K + D - Hdot / 2),
    ),
    note="(34) makes the right side of (33) nonpositive",
)

# -- (35)-(37): the norm conditions imply the matrix condition (34), non-strictly ---------
S_ = (1 - alpha) / 2 * K + D
h = P.scalar("h", ge=0)  # a number between ||S||_l and ||Hdot/2||
b = P.scalar("b", ge=0)  # the right side of (36)
C2 = P.theorem("case-1-conditions", "(35) and (36)-(37) imply (34) in its non-strict form")
C2.assume(
    psd(S_ - h * sp.Identity(n), "(35), left: ||(1-alpha)/2 K + D||_l >= h"),
    psd(h * sp.Identity(n) - Hdot / 2, "(35), right: h >= ||Hdot/2||"),
    psd(b * sp.Identity(n) - Hdot, "(36): lambda_M(Hdot) <= b, b = sup sum ||dH/dq_i|| ||qdot||"),
    psd(S_ - b / 2 * sp.Identity(n), "(37): ||(1-alpha)/2 K + D||_l >= b/2"),
)
C2.start("eq35a", sp.ZeroMatrix(1, 1))
C2.step(
    "eq35",
    "<=",
    x2.T * (S_ - Hdot / 2) * x2,
    hint=certificate(
        square(
            1,
            x2,
            S_ - Hdot / 2,
            psd_by=[(1, S_ - h * sp.Identity(n)), (1, h * sp.Identity(n) - Hdot / 2)],
        )
    ),
    note="(35) gives (34) only with >=; the strict (34) needs a strict (35)",
)
C2.start("eq37a", sp.ZeroMatrix(1, 1))
C2.step(
    "eq37",
    "<=",
    x2.T * (S_ - Hdot / 2) * x2,
    hint=certificate(
        square(
            1,
            x2,
            S_ - Hdot / 2,
            psd_by=[
                (1, S_ - b / 2 * sp.Identity(n)),
                (sp.Rational(1, 2), b * sp.Identity(n) - Hdot),
            ],
        )
    ),
    note="(36) is a property of H(q), taken here as the assumption lambda_M(Hdot) <= b",
)

# -- Theorem 3: the update rule (26) ---------------------------------------------------
nu = P.norm_sq(x2)  # ||e'||^2 >= eps^2 > 0 in the case the rule is active
T3 = P.theorem(
    "theorem-3", "Theorem 3: the update rule (26) makes the loop asymptotically stable or ISS"
)
T3.dynamics(Kdot, 2 / (alpha * nu) * x2 * d.T + Hdot / alpha)  # (26), case ||e'|| >= eps
T3.conclude("asymptotic stability for ||e'|| >= eps, via (32)")
T3.start("eq27a", x2.T * d)
T3.step("eq27b", "=", d.T * x2)
T3.step("eq27c", "=", x2.T * x2 * d.T * x2 / nu)
T3.step("eq27", "=", x2.T * (x2 * d.T / nu) * x2)
T3.step(
    "eq28",
    "=",
    -x1.T * ((1 - alpha) / 2 * K - alpha / 2 * Kdot) * x1
    - x2.T * ((1 - alpha) / 2 * K + D - Hdot / 2 - x2 * d.T / nu) * x2,
    ref="eq19",
    uses=("eq27",),
    note="the right side of (19) with (27); (28) inherits the error of (18)",
)
A1 = (1 - alpha) / 2 * K - alpha / 2 * Kdot  # (29)
A2 = (1 - alpha) / 2 * K + D - Hdot / 2 - x2 * d.T / nu  # (29)
T3.start("eq29a", sp.ZeroMatrix(1, 1))
T3.step(
    "eq29",
    "<=",
    x1.T * A1 * x1,
    note="(29) claims A1 > 0; asked here: does the rule guarantee it?",
)
T3.start("eq31a", u.T * (alpha / 2 * Kdot) * v)
T3.step(
    "eq31", "=", u.T * (x2 * d.T / nu + Hdot / 2) * v, note="(31) is the rule (26) times alpha/2"
)
T3.start("eq31-sym-a", u.T * Kdot * v, note="K(t) stays symmetric only if Kdot = Kdot^T")
T3.step(
    "eq31-sym", "=", u.T * Kdot.T * v, note="is the rule's Kdot symmetric? (15)-(17) assume K = K^T"
)
T3.step(
    "eq32",
    "=",
    -x1.T * A1 * x1 - x2.T * (A1 + D) * x2,
    ref="eq28",
    note="(28) with the rule (31) and the choice A2 = A1 + D of (30)",
)

# -- The paper as it prints its equations (display only; verdicts come from the steps) ----
P.declare_report(
    paper={
        "authors": "Junho Park and Youngjin Choi",
        "title": "Input-to-State Stability of Variable Impedance Control for Robotic Manipulator",
        "venue": "Applied Sciences 10(4), 1271 (MDPI)",
        "year": 2020,
        "doi": "10.3390/app10041271",
        "equations": [
            {
                "number": "10",
                "rows": [
                    [r"\dot{x}_1", "=", "x_2"],
                    [r"\dot{x}_2", "=", r"-H^{-1}(q) \left[ D x_2 + K(t) x_1 - d \right]"],
                ],
                "theorem": "theorem-2",
                "role": "definition",
                "reading": "Declared as the dynamics of the closed loop: the second line multiplied by H, H x2' = -(D x2 + K x1 - d); the first line is used as x1' = x2.",
            },
            {
                "number": "12",
                "rows": [
                    [r"\dot{K}(t) - \frac{(1-\alpha)}{\alpha} K(t)", r"\leq", "0"],
                ],
                "theorem": "theorem-2",
                "role": "hypothesis",
                "reading": "Assumed by Theorem 2 in the kernel as (1 - alpha)/alpha K - Kdot >= 0 (the same matrix inequality with the sides exchanged).",
                "check": "eq12-sides",
            },
            {
                "number": "13",
                "rows": [
                    [
                        r"\left\| \frac{(1-\alpha)}{2} K(t) + D \right\|_l",
                        r"\geq",
                        r"\left\| \frac{1}{2} \dot{H}(q) \right\|",
                    ],
                ],
                "theorem": "theorem-2",
                "role": "hypothesis",
                "reading": "Assumed in the matrix form the proof uses in (20): A = (1 - alpha)/2 K + D - Hdot/2 > 0. Reading ||.||_l as the smallest eigenvalue and ||.|| as the induced 2-norm, (13) gives A >= 0 (the kernel checks this implication as eq35, below); (20) needs A > 0, i.e. a strict (13).",
            },
            {
                "number": "14",
                "rows": [
                    [
                        "V(x, K)",
                        "=",
                        r"\frac{1}{2} x_2^T H(q) x_2 + \frac{\alpha}{2} x_1^T K(t) x_1",
                    ],
                ],
                "theorem": "theorem-2",
                "steps": ["eq14"],
                "role": "definition",
                "reading": "The kernel differentiates this V by the product rule (premise eq14: the time derivative of (14), with x1' = x2 and H, K time-varying).",
            },
            {
                "number": "15",
                "rows": [
                    [
                        r"\dot{V}",
                        "=",
                        r"\frac{1}{2} x_2^T \dot{H}(q) x_2 + x_2^T H(q) \dot{x}_2 + \frac{\alpha}{2} x_1^T \dot{K}(t) x_1 + \alpha x_1^T K(t) \dot{x}_1",
                    ],
                ],
                "theorem": "theorem-2",
                "steps": ["eq15"],
                "reading": "The kernel writes x1' as x2 (x1' = x2 in (10)).",
            },
            {
                "number": "16",
                "rows": [
                    [
                        r"\dot{V}",
                        "=",
                        r"\frac{1}{2} x_2^T \dot{H}(q) x_2 + x_2^T \left[ -D x_2 - K(t) x_1 + d \right] + \frac{\alpha}{2} x_1^T \dot{K}(t) x_1 + \alpha x_1^T K(t) x_2",
                    ],
                ],
                "theorem": "theorem-2",
                "steps": ["eq16"],
            },
            {
                "number": "17",
                "rows": [
                    [
                        r"\dot{V}",
                        "=",
                        r"\frac{\alpha}{2} x_1^T \dot{K}(t) x_1 + (\alpha - 1) x_2^T K(t) x_1 + x_2^T \left[ \frac{1}{2} \dot{H}(q) - D \right] x_2 + x_2^T d",
                    ],
                ],
                "theorem": "theorem-2",
                "steps": ["eq17"],
            },
            {
                "number": "18",
                "rows": [
                    [
                        r"\dot{V}",
                        r"\leq",
                        r"\frac{\alpha}{2} x_1^T \dot{K}(t) x_1 + \frac{(\alpha - 1)}{2} x_1^T K(t) x_1 + \frac{(\alpha - 1)}{2} x_2^T K(t) x_2",
                    ],
                    ["", "", r"+ x_2^T \left[ \frac{1}{2} \dot{H}(q) - D \right] x_2 + x_2^T d"],
                ],
                "theorem": "theorem-2",
                "steps": ["eq18"],
                "reading": "The paper applies x2^T K x1 <= 1/2 x1^T K x1 + 1/2 x2^T K x2 to the term (alpha - 1) x2^T K x1, whose coefficient alpha - 1 is negative for 0 < alpha < 1. The key identity below, decided by the kernel, gives the sign of the right side of (18) minus that of (17).",
                "check": "key-identity",
            },
            {
                "number": "19",
                "rows": [
                    [
                        r"\dot{V}",
                        r"\leq",
                        r"x_1^T \left[ \frac{\alpha}{2} \dot{K}(t) + \frac{(\alpha - 1)}{2} K(t) \right] x_1",
                    ],
                    [
                        "",
                        "",
                        r"- x_2^T \left[ \frac{(1-\alpha)}{2} K(t) + D - \frac{1}{2} \dot{H}(q) \right] x_2 + x_2^T d",
                    ],
                ],
                "theorem": "theorem-2",
                "steps": ["eq19"],
                "reading": "A rearrangement of the right side of (18); its chain status follows (18).",
            },
            {
                "number": "20",
                "rows": [
                    [
                        "-x_2^T A x_2 + x_2 d",
                        "=",
                        r"-\frac{1}{2} x_2^T A x_2 - \left( \frac{1}{2} x_2^T A x_2 - x_2^T d + \frac{1}{2} d^T A^{-1} d \right) + \frac{1}{2} d^T A^{-1} d",
                    ],
                    [
                        "",
                        "=",
                        r"-\frac{1}{2} x_2^T A x_2 - \frac{1}{2} (x_2 - A^{-1} d)^T A (x_2 - A^{-1} d) + \frac{1}{2} d^T A^{-1} d",
                    ],
                    ["", r"\leq", r"-\frac{1}{2} x_2^T A x_2 + \frac{1}{2} d^T A^{-1} d"],
                ],
                "theorem": "theorem-2",
                "steps": ["eq20a", "eq20b", "eq20c", "eq20"],
                "reading": "The kernel reads the printed x2 d as x2^T d (premise eq20a) and A as symmetric positive definite. SymPy cancels the +-1/2 d^T A^-1 d of the first line when it builds eq20b, so the kernel's two sides of eq20b print alike; the identity checked is the paper's first line.",
            },
            {
                "number": "21",
                "rows": [
                    [
                        r"\dot{V}",
                        r"\leq",
                        r"-x_1^T \left[ \frac{(1-\alpha)}{2} K(t) - \frac{\alpha}{2} \dot{K}(t) \right] x_1",
                    ],
                    [
                        "",
                        "",
                        r"- \frac{1}{2} x_2^T \left[ \frac{(1-\alpha)}{2} K(t) + D - \frac{1}{2} \dot{H}(q) \right] x_2",
                    ],
                    [
                        "",
                        "",
                        r"+ \frac{1}{2} d^T \left[ \frac{(1-\alpha)}{2} K(t) + D - \frac{1}{2} \dot{H}(q) \right]^{-1} d",
                    ],
                ],
                "theorem": "theorem-2",
                "steps": ["eq21"],
                "reading": "(19) with (20) applied to its last two terms; its chain status follows (19).",
            },
            {
                "number": "22",
                "rows": [
                    [r"\frac{(1-\alpha)}{2} K(t)", r"\geq", r"\frac{\alpha}{2} \dot{K}(t)"],
                    [
                        r"\left\| \frac{(1-\alpha)}{2} K(t) + D \right\|_l",
                        r"\geq",
                        r"\left\| \frac{1}{2} \dot{H}(q) \right\|",
                    ],
                ],
                "theorem": "theorem-2",
                "steps": ["eq22"],
                "reading": "The kernel's eq22 drops the first two terms of (21) under (22): its certificate uses the first line as alpha/2 times (12) (an identity, checked below) and the second as (13) in its matrix form A > 0.",
                "check": "eq22-line1",
            },
            {
                "number": "23",
                "rows": [
                    [r"\dot{V}", r"\leq", r"-\gamma_1(\|x\|) + \gamma_2(\|d\|)"],
                ],
                "role": "conclusion",
                "reading": "Not a kernel step: the conclusion of Theorem 2. Section 3 refutes it directly with a system that meets (12) and (13) and diverges with d = 0.",
            },
            {
                "number": "24",
                "rows": [
                    [r"\dot{H}(q)", "=", r"C^T(q, \dot{q}) + C(q, \dot{q})"],
                ],
                "role": "model property",
                "reading": "Not a kernel step (a property of the rigid-body model). vimcert's dynamics builds Hdot and C from the URDF; the Gain design and Simulation sections use them.",
                "check": "hdot-sampled",
            },
            {
                "number": "25",
                "rows": [
                    [r"\dot{H}(q) - 2C(q, \dot{q})", "=", r"-(\dot{H}(q) - 2C(q, \dot{q}))^T"],
                    ["", "=", r"-\dot{H}(q) + 2C(q, \dot{q})^T"],
                ],
                "role": "model property",
                "reading": "Not a kernel step: with (24) it is the skew symmetry of Hdot - 2C; checked on the same samples as (24).",
                "check": "hdot-sampled",
            },
            {
                "number": "26",
                "rows": [
                    [
                        r"\dot{K}(t)",
                        "=",
                        r"\begin{cases} \frac{2}{\alpha \left\| \dot{e} \right\|^2} \dot{e} d^T + \frac{1}{\alpha} \dot{H}(q) & \quad \text{if } \left\| \dot{e} \right\| \geq \epsilon \\ 0 & \quad \text{otherwise} \end{cases}",
                    ],
                ],
                "theorem": "theorem-3",
                "role": "definition",
                "reading": "Declared as the dynamics of Theorem 3's active case (||e'|| >= eps, e' = x2). Whether the rule's Kdot is symmetric, so that K(t) stays in the symmetric matrices that (15)-(17) assume, is asked by eq31-sym below.",
            },
            {
                "number": "27",
                "rows": [
                    [
                        "x_2^T d",
                        "=",
                        r"d^T x_2 = \frac{x_2^T x_2 d^T x_2}{\|x_2\|^2} = x_2^T \left[ \frac{x_2 d^T}{\|x_2\|^2} \right] x_2",
                    ],
                ],
                "theorem": "theorem-3",
                "steps": ["eq27a", "eq27b", "eq27c", "eq27"],
                "reading": "Checked link by link: eq27a = eq27b, = eq27c (the middle form), = eq27.",
            },
            {
                "number": "28",
                "rows": [
                    [
                        r"\dot{V}",
                        r"\leq",
                        r"-x_1^T \left[ \frac{(1-\alpha)}{2} K(t) - \frac{\alpha}{2} \dot{K}(t) \right] x_1",
                    ],
                    [
                        "",
                        "",
                        r"- x_2^T \left[ \frac{(1-\alpha)}{2} K(t) + D - \frac{1}{2} \dot{H}(q) - \frac{x_2 d^T}{\|x_2\|^2} \right] x_2",
                    ],
                ],
                "theorem": "theorem-3",
                "steps": ["eq28"],
                "reading": "The right side of (19) rewritten with (27); its chain status follows (19).",
            },
            {
                "number": "29",
                "rows": [
                    [r"\frac{(1-\alpha)}{2} K(t) - \frac{\alpha}{2} \dot{K}(t)", "=", "A_1 > 0"],
                    [
                        r"\frac{(1-\alpha)}{2} K(t) + D - \frac{1}{2} \dot{H}(q) - \frac{x_2 d^T}{\|x_2\|^2}",
                        "=",
                        "A_2 > 0",
                    ],
                ],
                "theorem": "theorem-3",
                "steps": ["eq29a", "eq29"],
                "reading": "The kernel asks whether the rule (26) makes A1 > 0 (x1^T A1 x1 >= 0 for all x1, premise eq29a = 0); the paper defines A1 by (29) but never shows the rule keeps it positive definite.",
            },
            {
                "number": "30",
                "rows": [
                    [
                        r"\frac{\alpha}{2} \dot{K}(t)",
                        "=",
                        r"\frac{x_2 d^T}{\|x_2\|^2} + \frac{1}{2} \dot{H}(q) + A_2 - A_1 - D",
                    ],
                ],
                "theorem": "theorem-3",
                "reading": "The second line of (29) minus the first: an identity, checked below.",
                "check": "eq30",
            },
            {
                "number": "31",
                "rows": [
                    [
                        r"\frac{\alpha}{2} \dot{K}(t)",
                        "=",
                        r"\frac{x_2 d^T}{\|x_2\|^2} + \frac{1}{2} \dot{H}(q)",
                    ],
                ],
                "theorem": "theorem-3",
                "steps": ["eq31a", "eq31", "eq31-sym-a", "eq31-sym"],
                "reading": "(31) is the rule (26) times alpha/2 (eq31, checked in the bilinear form u^T . v). eq31-sym asks whether that Kdot equals its transpose, as K = K^T needs; the term x2 d^T is an outer product of two different vectors.",
            },
            {
                "number": "32",
                "rows": [
                    [r"\dot{V}", r"\leq", "-x_1^T A_1 x_1 - x_2^T A_2 x_2"],
                ],
                "theorem": "theorem-3",
                "steps": ["eq32"],
                "reading": "(28) with the rule and the choice A2 = A1 + D of (30); its chain status follows (28), eq29 and eq31-sym.",
            },
            {
                "number": "33",
                "rows": [
                    [
                        r"\dot{V}",
                        r"\leq",
                        r"-x_1^T \left[ \frac{(1-\alpha)}{2} K \right] x_1 - x_2^T \left[ \frac{(1-\alpha)}{2} K + D - \frac{1}{2} \dot{H}(q) \right] x_2",
                    ],
                ],
                "theorem": "case-1",
                "steps": ["case1-vdot", "case1-exact", "eq33"],
                "reading": "Case 1 (d = 0, constant K). The kernel first derives the exact Vdot (case1-exact, not printed in the paper), then checks (33) against it; (33) drops the cross term -(1 - alpha) x2^T K x1 the same way (18) does.",
            },
            {
                "number": "34",
                "rows": [
                    [r"\frac{(1-\alpha)}{2} K + D", ">", r"\frac{1}{2} \dot{H}(q)"],
                ],
                "theorem": "case-1",
                "steps": ["eq34"],
                "reading": "Assumed by Case 1 in the kernel as (1 - alpha)/2 K + D - Hdot/2 > 0; eq34 checks that it makes the right side of (33) nonpositive; its chain status follows (33).",
            },
            {
                "number": "35",
                "rows": [
                    [
                        r"\left\| \frac{(1-\alpha)}{2} K + D \right\|_l",
                        r"\geq",
                        r"\left\| \frac{1}{2} \dot{H}(q) \right\|",
                    ],
                ],
                "theorem": "case-1-conditions",
                "steps": ["eq35a", "eq35"],
                "reading": "Read through a number h between the two sides: (1 - alpha)/2 K + D >= h I and h I >= Hdot/2. The kernel checks that (35) so read gives (34) in its non-strict form (x2^T [(1 - alpha)/2 K + D - Hdot/2] x2 >= 0 = premise eq35a); the strict (34) needs a strict (35).",
            },
            {
                "number": "36",
                "rows": [
                    [
                        r"\lambda_M(\dot{H}(q))",
                        r"\leq",
                        r"\sup_{q \in \mathbb{R}^n} \left\{ \sum_{i=1}^n \left\| \frac{\partial H(q)}{\partial q_i} \right\| \right\} \left\| \dot{q} \right\|",
                    ],
                ],
                "theorem": "case-1-conditions",
                "role": "assumption",
                "reading": "Assumed (a property of H(q)) as b I - Hdot >= 0, with b the right side of (36).",
            },
            {
                "number": "37",
                "rows": [
                    [
                        r"\left\| \frac{(1-\alpha)}{2} K + D \right\|_l",
                        r"\geq",
                        r"\sup_{q \in \mathbb{R}^n} \frac{1}{2} \left\{ \sum_{i=1}^n \left\| \frac{\partial H(q)}{\partial q_i} \right\| \right\} \left\| \dot{q} \right\|",
                    ],
                ],
                "theorem": "case-1-conditions",
                "steps": ["eq37a", "eq37"],
                "reading": "Read as (1 - alpha)/2 K + D >= b/2 I. With (36) the kernel checks the non-strict (34) (premise eq37a = 0). The Gain design section certifies (37) over a whole workspace.",
            },
            {
                "number": "38",
                "rows": [
                    [
                        r"\left\| 0.125 K(t) + D \right\|_l",
                        r"\geq",
                        r"0.5 \left\| \dot{q} \right\|",
                    ],
                ],
                "role": "arithmetic",
                "reading": "(13) with alpha = 0.75 and ||Hdot|| <= zeta ||qdot||, zeta = 1: (1 - alpha)/2 = 0.125 and zeta/2 = 0.5.",
                "arithmetic": [
                    [r"\frac{1 - 0.75}{2} = 0.125", "(1 - 0.75)/2", "0.125"],
                    [r"\frac{\zeta}{2} = 0.5 \ (\zeta = 1)", "1/2", "0.5"],
                ],
            },
            {
                "number": "39",
                "rows": [
                    [
                        "K(0)",
                        "=",
                        r"\begin{bmatrix} 180 & 0 \\ 0 & 120 \end{bmatrix} \quad \text{and} \quad D = \begin{bmatrix} 20 & 0 \\ 0 & 20 \end{bmatrix}",
                    ],
                ],
                "role": "data",
                "reading": "The 2-link gains of Section 4 (N m/rad and N m s/rad), shipped as examples/park-choi-2link.yaml and checked in the Gain design section.",
            },
        ],
    },
)

# -- What this derivation's report contains beyond its theorems (vimcert/report/spec.py) ---
P.declare_report(
    findings=[
        {
            "kind": "step",
            "step": "eq18",
            "text": "Eq. (18), the step Theorem 2's proof rests on, is {verdict}",
            "check": "key-identity",
            "because": "The right side of (18) minus that of (17) is (alpha - 1)/2 (x1 - x2)^T K "
            "(x1 - x2), which is <= 0 (kernel: proven): the paper's bound is the wrong way round.",
        },
        {
            "kind": "step",
            "step": "eq33",
            "text": "Case 1's bound (33), on which the guideline (34)-(37) rests, is {verdict}",
            "when_refuted": "it drops the cross term the way (18) does",
        },
        {"kind": "refute"},
        {
            "kind": "theorem",
            "theorem": "theorem-3",
            "notes": {
                "eq29": "That the update rule (26) makes A1 of (29) positive definite is "
                "{verdict} (eq29).",
            },
            "scenario": "park-choi-fig3",
        },
        {"kind": "corrected"},
    ],
    refute={
        "target": "park-choi-2020/theorem-2",
        "title": "Theorem 2 refuted",
        "alpha": 0.75,
        "damping": 0.01,
        "hand": {"amplitude": 0.1357, "w": 1.0},
    },
    corrected={"derivation": "corrected-iss", "robot": "planar2", "gains": "park-choi-2link.yaml"},
    design={"gains": {"planar2": "park-choi-2link.yaml", "ur5": "park-choi-6dof.yaml"}},
    scenarios=[
        {
            "name": "park-choi-fig3",
            "figure": 3,
            "caption": "the paper's Fig. 3 regenerated, panels (a)-(h) as in the paper, then the "
            "margin of (12) and the asymmetry of K. Panel (b) is the exact Vdot (the paper's "
            "Fig. 3b plots the bound (21)); shaded where Vdot > 0.",
        },
        {
            "name": "park-choi-fig5",
            "figure": 5,
            "caption": "the paper's Fig. 5 regenerated, panels (a)-(g) as in the paper ((e) joint "
            "torques, (f) velocity error, (g) position error), then the margin of (12) and the "
            "asymmetry of K. Panel (b) is the exact Vdot (the paper's Fig. 5b plots the bound "
            "(21)).",
        },
    ],
    runtime=True,
    engineer={
        "robot": "planar2",
        "fig3": True,
        # the settings of `vimcert design` (by the names of report.sections.design_request)
        "paper_design": {
            "condition": "paper-eq37",
            "vmax": [2.0, 2.0],
            "k_min": [180.0, 120.0],
            "alpha": 0.75,
            "objective": "trace",
            "budget_s": 900.0,
        },
    },
    claims={
        "fig3": "park-choi-fig3",
        "fig5": "park-choi-fig5",
        "design_robot": "planar2",
        "ids": {
            "bound_step": "eq18",
            "rule_theorem": "theorem-3",
            "guideline_theorem": "case-1",
            "guideline_conditions": "case-1-conditions",
            "guideline_step": "eq33",
        },
        "rule_errors": {
            "eq29": "the rule is not shown to give A1 > 0",
            "eq31-sym": "its Kdot is not shown to be symmetric",
        },
    },
    robot="planar2",
    symmetry_step="eq31-sym",
    witness_checks=[
        {
            "step": "eq29",
            "label": "hypothesis (12) of Theorem 2",
            "matrix": "(1 - alpha)/alpha*K - Kdot",
            "rule": {"Kdot": "2/(alpha*nsq(x2))*x2*d.T + 1/alpha*Hdot"},
            "then": "So the update rule (26) itself breaks (12) at this state, and A1 of (29) "
            "is not positive definite there: Theorem 3's claim fails under its own rule (the "
            "theorem is false as stated, not merely circular).",
        },
    ],
)
