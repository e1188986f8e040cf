r"""The scale-invariant ISS certificate: ``P >= c_P W``, ``Q >= kappa W + theta G^T G``.

Same closed loop ``H e'' + D e' + K(t) e = d``, ``V = 1/2 x^T P x`` and exact
``Vdot = -x^T Q x + (G x)^T d`` (``G = [eps I, I]``, ``G x = e' + eps e``) as
:mod:`vimcert.conditions.iss`. The plain margin ``P >= c I`` compares kinetic energy
``e'^T H e'`` with ``c |e'|^2``, which fails when ``lambda_min(H)`` is small (a wrist: about
1e-4 kg m^2 on the UR5). Measuring the state in its own energy norm
``|x|_W^2 = e^T K_lo e + e'^T H(q) e'``, ``W = diag(K_lo, H)``, makes the margins
independent of the robot's scale, each with a physical unit:

* ``P - c_P W >= 0``, ``c_P = 1/2`` (fixed, dimensionless);
* ``Q_w - kappa W - theta G^T G >= 0``: ``kappa`` [1/s] is a decay rate (``gains.margin``),
  ``theta`` [N m s/rad] the damping left over to absorb the disturbance (``gains.theta``);
  ``Q_w`` is Q at the envelope's worst case (:func:`vimcert.conditions.iss.worst_top_block`;
  the reduction holds unchanged since the extra terms do not depend on ``(K, Kdot)``).

Both are checked as ``S M S >= 0`` with ``S = diag(s_e, s_v)`` powers of two near
``diag(K_lo)^{-1/2}`` and ``diag(H(box centre))^{-1/2}`` (an exact congruence: same
inertia), so every block the enclosure sees is of order one.

Region and gain (the kernel verifies steps 1-2 in ``derivations/corrected_iss.py``,
theorem ``weighted-iss``)
--------------------------------------------------------------------------------------
Certified up front, independent of the gains (:meth:`WeightedIss.prepare`):
``sigma <= lambda_min(S_v H S_v)``, ``h_max >= lambda_max H`` and the effective inertias
``t_i <= 1 / (H^-1)_ii`` over the joint box.

1. ``Vdot <= -kappa |x|_W^2 - theta |G x|^2 + (G x)^T d <= -kappa |x|_W^2 + |d|^2 / (4 theta)``
   (complete the square in ``G x``);
2. ``c_P/2 |x|_W^2 <= V <= beta/2 |x|_W^2`` with ``beta = max(a + eps b, 1 + eps)``,
   ``a = lambda_max(K_lo^{-1/2} (K_hi + eps D) K_lo^{-1/2})``, ``b = h_max / lambda_min(K_lo)``
   (from ``2 e^T H e' <= e^T H e + e'^T H e'`` and ``K <= K_hi``);
3. facets: ``|e_i| = b_i`` forces ``|x|_W^2 >= b_i^2 / (K_lo^{-1})_ii`` and ``|e'_i| = vmax_i``
   forces ``|x|_W^2 >= vmax_i^2 max(t_i, sigma / s_v,i^2)`` (``H >= t_i e_i e_i^T``, the
   certified effective inertia, theorem ``weighted-facet``; ``H >= sigma S_v^-2``); every
   joint has facets, also one ``H`` does not depend on (its position and speed enter
   neither P nor Q, but the region promises the whole joint box and speed box);
   ``r_W^2`` is the smallest, and ``{V <= rho}``, ``rho = c_P r_W^2 / 2``, lies in the region;
4. on ``V = rho``: ``|x|_W^2 >= 2 rho / beta``, so ``Vdot < 0`` whenever
   ``|d| < d_max = 2 r_W sqrt(kappa theta c_P / beta)``; and ``V(0) <= rho`` whenever
   ``|x(0)| <= x0_max = r_W sqrt(c_P / p2)``, ``p2 >= lambda_max P``;
5. ``Vdot <= -(2 kappa / beta) V + |d|^2 / (4 theta)`` gives
   ``|x(t)| <= sqrt(p2 / (c_P w)) e^{-lambda t} |x(0)| + gamma ||d||_inf`` with
   ``lambda = kappa / beta`` [1/s], ``w = min(lambda_min K_lo, sigma min_i s_v,i^-2)``,
   ``gamma = sqrt(beta / (4 kappa theta c_P w))``.

Units: ``x = (e, e')`` in (rad, rad/s), ``d`` in N m, ``gamma`` in (rad, rad/s) per N m.
Physical reading (one joint, small eps): ``kappa ~ D/(2H)``, ``theta ~ D/2`` and
``r_W ~ vmax sqrt(H)`` give ``d_max ~ D vmax sqrt(c_P / beta)``: damping, not stiffness,
buys the disturbance bound, as the terminal speed ``d/D <= vmax`` says.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import cvxpy as cp
import numpy as np

from vimcert.conditions.affine_family import AffineForm, affine_form
from vimcert.conditions.base import (
    Certificate,
    DesignVariables,
    Gains,
    MissingValue,
    StateBatch,
    active_joints,
    velocity_vertices,
)
from vimcert.conditions.blocks import CASADI, CVXPY, FRACTION, NUMPY, weighted_iss_matrices
from vimcert.conditions.enclosure import (
    FamilyMember,
    capped_allowance,
    certify_family,
    member_function,
)
from vimcert.conditions.inertia_search import InertiaBound, InertiaProver
from vimcert.conditions.iss import worst_top_block
from vimcert.conditions.linalg import lambda_min
from vimcert.conditions.paper_eq34 import family_certificate, hdot_at
from vimcert.conditions.rounding import constant_error_bound, exact
from vimcert.conditions.speed_inertia import SpeedInertia, certify_speed_inertia
from vimcert.conditions.weighted_region import (
    C_P,
    WeightedRegion,
    dyadic_scale,
    weighted_region,
)
from vimcert.errors import GainsError

__all__ = [
    "PREP_BOXES",
    "PREP_ENGINE",
    "PREP_GRAPH_ROUNDS",
    "PREP_ROUNDS",
    "WeightedIss",
    "prep_caps",
]

#: Fractions of the sampled lambda_min(S_v H S_v) tried as the certified sigma (it only
#: enters the Euclidean conversion w and the fallback speed facets, so an easy one).
_SIGMA_TRIES = (0.5, 0.25)
#: Fractions of the sampled effective inertias tried as the certified t_i (they set the
#: region's speed facets; on the UR5 home box 0.9 fails after 30000 boxes, 0.5 needs 399).
_T_TRIES = (0.8, 0.6, 0.4)
#: Boxes one preparation try may bound in the first round.
PREP_BOXES = 6_000
#: Rounds of the preparation: when no try of a bound is proved, its most lenient try is run
#: again with four times the boxes (6000, 24000, 96000, 384000): an easy box costs what it
#: did, and a wide one (the UR5 about its home pose +-0.5 rad needs 15417 boxes for sigma
#: and 23985 for the effective inertias) is not refused for a cap that only suits small
#: boxes. The fourth round is the first with ``PREP_ENGINE``, which proves sigma over
#: ur5_robot.urdf's +-pi box in 101591 boxes.
PREP_ROUNDS = 4
#: How the rounds after the first ``PREP_GRAPH_ROUNDS`` prove each bound: ``"workspace"``,
#: the engine of ``vimcert bounds`` (:mod:`vimcert.conditions.inertia_search`: H's trig
#: polynomial, its congruence bound, periodic reduction and symmetry folds), or ``"trig"``
#: / ``"graph"``, the affine family path on that basis. The late rounds are for wide boxes:
#: on ur5_robot.urdf over +-pi, lambda_min(S_v H S_v) >= 0.0265 is proved by the workspace
#: engine in 101591 boxes (121 s CPU), where the affine path reached -1.58 after 96000 on
#: the trig basis and -3.84 after 6000 on the graph, whose split scores leave four joints
#: pi wide.
PREP_ENGINE = "workspace"
#: Rounds bounded on the CRBA graph's enclosure first (a bound proved there is what every
#: design about a pose has used; the UR5 home box proves all three by the third round).
PREP_GRAPH_ROUNDS = 3

#: Boxes one workspace check may bound (a check that cannot prove its margin within this
#: much work fails, and the design loop raises its slack: work, not time, decides).
CHECK_BOXES = 20_000

#: Relative safety factor on float-computed scalar bounds (a few ulps would do).
_UP = 1.0 + 1e-9


def prep_caps() -> list[int]:
    """The box cap of each preparation round: ``PREP_BOXES`` times 1, 4, 16, ...

    Examples
    --------
    >>> prep_caps()
    [6000, 24000, 96000, 384000]
    """
    return [PREP_BOXES * 4**k for k in range(PREP_ROUNDS)]


class WeightedIss:
    """The weighted certificate: LMIs in (D, theta) for fixed (eps, kappa), and its check.

    Parameters
    ----------
    scale_e, scale_v
        The power-of-two congruence ``S`` (None: ones; :meth:`prepare` sets it).
    sigma, h_max
        Certified ``lambda_min(S_v H S_v)`` and ``lambda_max H`` over the box (None until
        prepared; only the region and gain need them, not the check).
    prep_certified
        Whether ``sigma`` and ``h_max`` are rigorous.
    t_eff
        Certified effective inertias ``H >= t_i e_i e_i^T`` [kg m^2] (0 where not proven),
        or None: the region's speed facets (:func:`.weighted_region.facet_radius`).
    active
        Joints ``H`` depends on (the velocity vertices of the check; every joint has facets).
    speed_inertia
        The sharper inertia bounds of the per-joint speed bounds (:mod:`.speed_inertia`).
    prep_report
        Per bound (``sigma``, ``h_max``, ``t_eff``), its last try: the ``target``, the
        certified ``lower`` bound of the family's lambda_min reached, the ``boxes`` bounded
        and the branch and bound's ``worst_box`` (how far a bound not proved got, and where).

    Examples
    --------
    >>> import numpy as np
    >>> from vimcert.conditions.base import Gains, StateBatch
    >>> g = Gains(K0=np.eye(1), D=4 * np.eye(1), eps=0.5, margin=0.1, theta=0.5)
    >>> s = StateBatch(q=np.zeros((1, 1)), qd=np.zeros((1, 1)), H=np.eye(1)[None], Hdot=np.zeros((1, 1, 1)))
    >>> bool(WeightedIss().margin(s, g)[0] >= 0.0)
    True
    """

    name = "iss-weighted"
    summary = "scale-invariant: P >= c_P W, Q >= kappa W + theta G^T G, W = diag(K_lo, H)"
    needs_samples = True
    parameter = "eps"
    designs_stiffness = False
    designable = True
    margin_name = "kappa"
    margin_unit = "1/s"
    has_region = True
    requirement_driven = True  # designed by vimcert.design.weighted, to a Requirement
    needs_gains: tuple[str, ...] = ("theta",)
    region_block: str | None = "region"
    positive_margin = False
    bisects_vmax = True
    companions: tuple[str, ...] = ()
    finding: str | None = None

    def __init__(
        self,
        scale_e: np.ndarray | None = None,
        scale_v: np.ndarray | None = None,
        sigma: float | None = None,
        h_max: float | None = None,
        prep_certified: bool = False,
        t_eff: np.ndarray | None = None,
        active: np.ndarray | None = None,
        speed_inertia: SpeedInertia | None = None,
        prep_report: dict[str, dict[str, Any]] | None = None,
    ) -> None:
        self.scale_e = None if scale_e is None else np.asarray(scale_e, dtype=float)
        self.scale_v = None if scale_v is None else np.asarray(scale_v, dtype=float)
        self.sigma = sigma
        self.h_max = h_max
        self.prep_certified = prep_certified
        self.t_eff = None if t_eff is None else np.asarray(t_eff, dtype=float)
        self.active = None if active is None else np.asarray(active, dtype=bool)
        self.speed_inertia = speed_inertia
        self.prep_report = prep_report or {}

    @classmethod
    def prepare(
        cls, ctx: Any, *, k_lo: np.ndarray | None, tol: float, budget_s: float
    ) -> WeightedIss:
        """Scale from ``K_lo`` and ``H(box centre)``; certify ``sigma`` and ``h_max``.

        Both bounds are decided, not optimised: the sampled extreme (random configurations,
        numpy) is backed off (sigma to 0.5, 0.25 of it; h_max up 10 %, then
        doubled) and proven with a threshold, each try capped at ``PREP_BOXES`` boxes (work,
        not time), in up to ``PREP_ROUNDS`` rounds of four times the boxes (:func:`prep_caps`)
        for the bounds no try proved. A decided threshold stops the branch and bound early, which is what
        makes 6-DoF arms affordable.
        """
        n = ctx.ws.n
        k_lo = np.eye(n) if k_lo is None else np.asarray(k_lo, dtype=float)
        ws, dyn = ctx.ws, ctx.dyn
        centre = 0.5 * (ws.q_min + ws.q_max)
        H0 = np.asarray(dyn.H_batch(centre[None]), dtype=float)[0]
        scale_e, scale_v = dyadic_scale(np.diag(k_lo)), dyadic_scale(np.diag(H0))
        rng = np.random.default_rng(0)
        q = np.vstack([centre, rng.uniform(ws.q_min, ws.q_max, size=(512, n))])
        Hs = np.asarray(dyn.H_batch(q), dtype=float)
        Hs = 0.5 * (Hs + np.swapaxes(Hs, 1, 2))
        s_min = float(np.min(np.linalg.eigvalsh(Hs * np.outer(scale_v, scale_v))[:, 0]))
        h_top = float(np.max(np.linalg.eigvalsh(Hs)[:, -1]))
        t_min = np.min(1.0 / np.einsum("nii->ni", np.linalg.inv(Hs)), axis=0)
        active = np.asarray(active_joints(dyn), dtype=bool)

        prover = InertiaProver(dyn, ws, tol=tol, budget_s=budget_s)
        check = prover.check
        sigma: float | None = None
        h_max: float | None = None
        t_eff = np.zeros(n)
        joints = [i for i in range(n) if t_min[i] > 0]  # every joint has a speed facet
        t_done = not joints
        for k, cap in enumerate(prep_caps()):
            # a later round runs only the most lenient try of each bound: the work a box
            # whose enclosure never converges costs stays a few times the first round's
            later = slice(-1, None) if k else slice(None)
            prover.engine = "graph" if k < PREP_GRAPH_ROUNDS else PREP_ENGINE
            if sigma is None:
                for fraction in list(_SIGMA_TRIES)[later]:
                    target = fraction * s_min
                    if target > 0 and check([(scale_v, target, None, 1.0)], cap, "sigma", target):
                        sigma = target
                        break
            if h_max is None:
                for target_hi in (1.1 * h_top * 2.0**j for j in range(5)[later]):
                    if check([(np.ones(n), target_hi, None, -1.0)], cap, "h_max", target_hi):
                        h_max = target_hi
                        break
            if not t_done:
                for fraction in list(_T_TRIES)[later]:
                    tries = {i: fraction * float(t_min[i]) for i in joints}
                    specs: list[InertiaBound] = [(scale_v, t, i, 1.0) for i, t in tries.items()]
                    if check(specs, cap, "t_eff", fraction):
                        for i, t in tries.items():
                            t_eff[i] = t
                        t_done = True
                        break
            if sigma is not None and h_max is not None and t_done:
                break
        # the speed bounds' sharper inertia bounds: one try each, a third of a round's cap,
        # and only where the region's bounds took one round (a box whose enclosure needed
        # more would spend the cap on bounds that are not proved)
        speed = (
            certify_speed_inertia(
                dyn, Hs, scale_v, lambda members: prover.check_members(members, PREP_BOXES // 3)
            )
            if k == 0 and sigma is not None and h_max is not None
            else None
        )
        return cls(
            scale_e,
            scale_v,
            sigma=sigma,
            h_max=h_max if h_max is not None else None,
            prep_certified=sigma is not None and h_max is not None,
            t_eff=t_eff,
            active=active,
            speed_inertia=speed,
            prep_report=prover.reports,
        )

    def region(self, gains: Gains, ws: Any, q_d: np.ndarray | None = None) -> WeightedRegion:
        """The certified region, gain and decay rate (:func:`weighted_region`)."""
        return weighted_region(gains, self, ws, q_d)

    def required_margin(self, gains: Gains) -> float:
        """The eigenvalue threshold of the scaled matrices: 0 (the margins are inside)."""
        return 0.0

    def _scales(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        one = np.ones(n)
        return (
            one if self.scale_e is None else self.scale_e,
            one if self.scale_v is None else self.scale_v,
        )

    def constraints(self, samples: StateBatch, variables: DesignVariables) -> list[cp.Constraint]:
        """``S(P - c_P W)S >= m I`` and ``S(Q_w - kappa W - theta G^T G)S >= m I`` per sample.

        ``m`` is the design slack. With ``variables.beta`` also the cap
        ``K_hi + eps D <= (beta - eps b) K_lo`` (so ``P <= beta W`` holds by construction),
        with ``variables.p_cap`` the cap ``K_hi + eps D <= p_cap I`` (so ``p2`` is known).
        """
        if variables.eps is None or variables.theta is None:
            missing = "variables.eps" if variables.eps is None else "variables.theta"
            raise MissingValue(self.name, missing)
        eps, m = variables.eps, variables.margin
        n = samples.q.shape[1]
        se, sv = self._scales(n)
        K_lo = variables.K_lo
        top = (eps - variables.mu) * K_lo
        eye = np.eye(2 * n)
        out: list[cp.Constraint] = []
        seen_q: set[bytes] = set()
        for q, H, Hdot in zip(samples.q, samples.H, samples.Hdot):
            MP, MQ = weighted_iss_matrices(
                top,
                K_lo,
                variables.D,
                H,
                Hdot,
                eps,
                C_P,
                variables.rate,
                variables.theta,
                se,
                sv,
                CVXPY,
                eps_sq=variables.eps_sq,
            )
            key = q.tobytes()
            if key not in seen_q:
                seen_q.add(key)
                out.append(0.5 * (MP + MP.T) - m * eye >> 0)
            out.append(0.5 * (MQ + MQ.T) - m * eye >> 0)
        K_hi = variables.K_hi if variables.K_hi is not None else K_lo
        if variables.beta is not None and self.h_max is not None:
            b = self.h_max / float(np.linalg.eigvalsh(np.asarray(K_lo.value))[0]) * _UP
            out.append(K_hi + eps * variables.D << (variables.beta - eps * b) * K_lo / _UP)
        if variables.p_cap is not None:
            out.append(K_hi + eps * variables.D << variables.p_cap * np.eye(n))
        return out

    def _build(self, gains: Gains, H: Any, Hdot: Any, backend: Any, exact_: bool = False) -> Any:
        if gains.eps is None or gains.theta is None:
            missing = "gains.eps" if gains.eps is None else "gains.theta"
            raise MissingValue(self.name, missing)
        se, sv = self._scales(gains.n)
        if exact_:
            K_lo, K_hi, D = exact(gains.k_lo), exact(gains.k_hi), exact(gains.D)
            eps, mu = exact(gains.eps), exact(gains.mu)
            top = worst_top_block(K_lo, K_hi, eps, mu)
            return weighted_iss_matrices(
                top,
                K_lo,
                D,
                H,
                Hdot,
                eps,
                exact(C_P),
                exact(gains.margin),
                exact(gains.theta),
                exact(se),
                exact(sv),
                backend,
            )
        top = worst_top_block(gains.k_lo, gains.k_hi, gains.eps, gains.mu)
        K_lo_: Any = gains.k_lo
        D_: Any = gains.D
        if backend is CASADI:
            top, K_lo_, D_ = ca.DM(top), ca.DM(K_lo_), ca.DM(D_)
        return weighted_iss_matrices(
            top, K_lo_, D_, H, Hdot, gains.eps, C_P, gains.margin, gains.theta, se, sv, backend
        )

    def matrices(self, state: StateBatch, gains: Gains) -> tuple[np.ndarray, np.ndarray]:
        """The two scaled matrices at each state, ``(N, 2n, 2n)``."""
        return self._build(gains, state.H, state.Hdot, NUMPY)  # type: ignore[no-any-return]

    def margin(self, state: StateBatch, gains: Gains) -> np.ndarray:
        """``min(lambda_min)`` of both scaled matrices at each state (>= 0: holds)."""
        MP, MQ = self.matrices(state, gains)
        return np.minimum(np.atleast_1d(lambda_min(MP)), np.atleast_1d(lambda_min(MQ)))

    def _rounding(self, gains: Gains) -> tuple[float, float]:
        """Proven bounds of the constant parts' rounding (float fold vs rationals)."""
        n = gains.n
        zero = np.zeros((n, n))

        def build(which: int) -> Any:
            def evaluate(ex: bool) -> Any:
                if ex:
                    z = exact(zero)
                    return self._build(gains, z, z, FRACTION, exact_=True)[which]
                return self._build(gains, zero, zero, NUMPY)[which]

            return evaluate

        return constant_error_bound(build(0)), constant_error_bound(build(1))

    def affine_forms(self, gains: Gains) -> tuple[AffineForm, AffineForm]:
        """The exact affine forms in ``(H, Hdot)`` of the two scaled matrices (rationals)."""
        n = gains.n
        return (
            affine_form(lambda H, Hd: self._build(gains, H, Hd, FRACTION, exact_=True)[0], n),
            affine_form(lambda H, Hd: self._build(gains, H, Hd, FRACTION, exact_=True)[1], n),
        )

    def members(self, gains: Gains, dyn: Any, ws: Any) -> list[FamilyMember]:
        """The family to certify: the scaled P once, the scaled Q at each velocity vertex."""
        n = gains.n
        r_P, r_Q = self._rounding(gains)
        form_P, form_Q = self.affine_forms(gains)
        zero = np.zeros(n)
        P, _ = self._build(gains, dyn.H_expr, ca.SX.zeros(n, n), CASADI)
        out = [
            FamilyMember(
                member_function("wiss_P", dyn.q, P), zero, "S(P - c_P W)S", r_P, affine=form_P
            )
        ]
        for j, v in enumerate(velocity_vertices(ws.v_max, active_joints(dyn))):
            _, Q = self._build(gains, dyn.H_expr, hdot_at(dyn, v), CASADI)
            out.append(
                FamilyMember(
                    member_function(f"wiss_Q{j}", dyn.q, Q),
                    v,
                    f"S(Q - kappa W - theta G^T G)S at qd={v.tolist()}",
                    r_Q,
                    affine=form_Q,
                )
            )
        return out

    def certify(
        self, gains: Gains, dyn: Any, ws: Any, *, tol: float = 1e-3, budget_s: float = 60.0
    ) -> Certificate:
        """Certify both scaled matrices ``>= 0`` over the joint box and velocity vertices."""
        if gains.eps is None or gains.margin <= 0 or gains.theta is None or gains.theta < 0:
            raise GainsError("iss-weighted needs eps > 0, a rate kappa = margin > 0 and theta >= 0")
        with capped_allowance(CHECK_BOXES):
            result = certify_family(
                self.members(gains, dyn, ws),
                ws.q_min,
                ws.q_max,
                0.0,
                tol=tol,
                budget_s=budget_s,
                dyn=dyn,
            )
        return family_certificate(
            self.name,
            result,
            0.0,
            eps=gains.eps,
            mu=gains.mu,
            c_p=C_P,
            kappa=gains.margin,
            theta=gains.theta,
            boxes=result.boxes,
            # where the enclosure's slack is largest: what a failed check names as binding
            worst_box=None
            if result.worst_box is None
            else {"q_min": result.worst_box[0].tolist(), "q_max": result.worst_box[1].tolist()},
        )
