"""The quasi-static check: can the support feet hold the body at every sample of a plan?

At each sample, MuJoCo's inverse dynamics (contacts off) gives the generalized force the
motion needs; its floating-base part (6 rows: a force and a torque on the root) is what the
floor must supply through the support soles, since no actuator acts on the root. The soles'
contact forces are then found by a small non-negative least-squares problem: one force per
sole corner, each a non-negative sum of the edges of a linearized friction cone (8 edges,
coefficient ``FLOOR_FRICTION``), fitted to the base wrench.

Why NNLS and not MuJoCo's inverse dynamics with its contacts: MuJoCo's contact forces are
soft and depend on penetration and contact velocities that a kinematic plan does not have
(its inverse with contacts answers "what forces at this penetration", not "are there
forces that could"). The NNLS answers the second question exactly: the residual is zero
exactly when unilateral forces inside the cones at the soles balance the body; what is
left is the wrench no floor can give, reported as a fraction of body weight. A tiny ridge
term (``RIDGE``) picks the least-force distribution among the many that balance, which the
centre of pressure and friction use reported here are then read from.

Statically (zero velocity and acceleration) the residual is the balance check's question
in forces. Dynamically (the plan's own velocities and accelerations) the needed wrench is
``g(q) + s² D(q, v, a)`` for the plan played ``s`` times faster (velocities scale by ``s``,
accelerations and Coriolis terms by ``s²``), so the largest speed factor that still passes is
found per sample by bisection on ``s`` with one inverse-dynamics call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .mjcf import FLOOR_FRICTION, GRAVITY

__all__ = ["nnls_gram", "ContactProblem", "StaticResult", "RESIDUAL_LIMIT", "CONE_EDGES"]

#: A sample passes when the unbalanced base force is at most this fraction of body weight,
#: and the unbalanced torque at most this fraction of weight × leg length: numerically zero
#: (the ridge term leaves ~1e-6). Any real residual is a centre of pressure beyond a sole's
#: edge, where the body starts to tip: 1e-4 of a leg length is 0.1 mm for the human.
RESIDUAL_LIMIT = 1e-4
#: Edges of each linearized friction cone (an inscribed octagonal pyramid: cos(π/8) = 92 %
#: of the circular cone's friction).
CONE_EDGES = 8
#: The ridge term, relative to the Gram matrix's mean diagonal: it picks the least-force
#: distribution among the many that balance (no tangential force where none is needed, the
#: load shared by the corners), at the cost of a residual of about this fraction of the
#: wrench (1e-6 of body weight, far below RESIDUAL_LIMIT).
RIDGE = 1e-6
#: A support foot's centre of pressure and friction are reported when it carries at least
#: this share of the body's weight (a foot being unloaded has its few newtons anywhere).
COP_LOAD = 0.05


def nnls_gram(G: np.ndarray, c: np.ndarray, passive: Optional[np.ndarray] = None, max_iter: Optional[int] = None) -> np.ndarray:
    """min ½ xᵀ G x − cᵀ x subject to x ≥ 0, G positive definite: Lawson and Hanson's
    active-set method (1974) on the normal equations (G = AᵀA + ridge, c = Aᵀb), which keeps
    every inner solve n × n with n the number of cone edges. ``passive``: a starting guess of
    the positive set (the previous solve's), refined from there."""
    n = len(c)
    x = np.zeros(n)
    P = np.zeros(n, dtype=bool) if passive is None else passive.copy()
    if P.any():  # warm start: the guessed set's solution, clipped to x ≥ 0
        z = np.zeros(n)
        z[P] = np.linalg.solve(G[np.ix_(P, P)], c[P])
        P &= z > 0
        if P.any():
            x[P] = np.linalg.solve(G[np.ix_(P, P)], c[P])
            if np.any(x[P] <= 0):
                x[:] = 0.0
                P[:] = False
    tol = 1e-12 * max(1.0, float(np.abs(c).max()))
    it, limit = 0, max_iter or 3 * n
    w = c - G @ x
    while it < limit:
        cand = np.where(P, -np.inf, w)
        j = int(np.argmax(cand))
        if cand[j] <= tol:
            break
        P[j] = True
        while True:
            it += 1
            z = np.zeros(n)
            z[P] = np.linalg.solve(G[np.ix_(P, P)], c[P])
            if np.all(z[P] > 0) or it >= limit:
                x = np.maximum(z, 0.0)
                break
            bad = P & (z <= 0)
            alpha = np.min(x[bad] / (x[bad] - z[bad]))
            x = x + alpha * (z - x)
            P &= x > 1e-15
            x[~P] = 0.0
        w = c - G @ x
    return x


def _cone_edges(mu: float, k: int = CONE_EDGES) -> np.ndarray:
    """(k, 3) edges n + μ (cos θ t₁ + sin θ t₂) of the floor's friction pyramid (normal +z);
    unnormalized, so that a force's normal part is the sum of its edge weights."""
    th = 2 * np.pi * np.arange(k) / k
    return np.stack([mu * np.cos(th), mu * np.sin(th), np.ones(k)], axis=1)


@dataclass
class StaticResult:
    """One sample's contact solution."""

    #: Unbalanced base force / (m g) and torque / (m g ℓ).
    residual_force: float
    residual_torque: float
    #: 1 − (tangential / normal) / μ of the least-force distribution, worst support foot: 1
    #: is no friction used, 0 at the cone's edge. None without support.
    friction_margin: Optional[float]
    #: Per support foot frame: centre of pressure in the sole frame (2,) and its margin, the
    #: least distance to the sole's edge over the half size (1 at the centre, 0 at the edge).
    cop: Dict[str, Tuple[np.ndarray, float]]
    #: Per support foot frame: the sole's total contact force, world frame (3,).
    forces: Dict[str, np.ndarray]

    def passes(self) -> bool:
        return self.residual_force <= RESIDUAL_LIMIT and self.residual_torque <= RESIDUAL_LIMIT


class ContactProblem:
    """The base-wrench balance of one model at one configuration: the contact Jacobians of the
    support soles' corners, reused for any wrench (static, dynamic, any speed factor)."""

    def __init__(self, sim, q_mj: np.ndarray, support: Sequence[str], mu: float = FLOOR_FRICTION):
        import mujoco

        self.sim = sim
        m, d = sim.model, sim.data_id
        d.qpos[:] = q_mj
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        self.mu = mu
        self.weight = sim.mass * GRAVITY
        self.length = sim.leg_length
        edges = _cone_edges(mu)
        cols, self.slots = [], []  # slots: (foot, corner world point)
        self.sole_frames: Dict[str, Tuple[np.ndarray, np.ndarray]] = {}
        jacp = np.zeros((3, m.nv))
        for foot in support:
            gid, half = sim.sole_geom[foot]
            R = d.geom_xmat[gid].reshape(3, 3)
            c = d.geom_xpos[gid]
            thick = m.geom_size[gid, 2]
            bottom = c - R[:, 2] * thick  # the sole's centre on its bottom face
            self.sole_frames[foot] = (bottom, R)
            body = m.geom_bodyid[gid]
            for sx, sy in ((1, 1), (1, -1), (-1, -1), (-1, 1)):
                p = bottom + R[:, 0] * sx * half[0] + R[:, 1] * sy * half[1]
                mujoco.mj_jac(m, d, jacp, None, p, body)
                J = jacp[:, :6].T.copy()  # (6, 3): a world force at p as base rows
                for e in edges:
                    cols.append(J @ e)
                    self.slots.append((foot, p, e))
        self.A = np.array(cols).T if cols else np.zeros((6, 0))
        # Rows in units of weight: forces / (m g), torques / (m g ℓ).
        self.row_scale = np.r_[np.full(3, 1.0 / self.weight), np.full(3, 1.0 / (self.weight * self.length))]
        self.As = self.A * self.row_scale[:, None]
        n = self.As.shape[1]
        gram = self.As.T @ self.As
        self.G = gram + RIDGE * (np.trace(gram) / n if n else 0.0) * np.eye(n)
        self.edges = np.array([e for _, _, e in self.slots]).reshape(-1, 3)
        self.points = np.array([p for _, p, _ in self.slots]).reshape(-1, 3)
        self.foot_of = [f for f, _, _ in self.slots]
        self._passive: Optional[np.ndarray] = None

    def solve(self, base_wrench: np.ndarray) -> StaticResult:
        """Contact forces for the generalized base force ``base_wrench`` (MuJoCo's free-joint
        rows: world force, then torque in the root's frame)."""
        b = base_wrench * self.row_scale
        n = self.As.shape[1]
        if n == 0:
            lam = np.zeros(0)
            r = -b
        else:
            lam = nnls_gram(self.G, self.As.T @ b, self._passive)
            self._passive = lam > 0
            r = self.As @ lam - b
        # Torque rows are in the root's frame; the norm does not care.
        res_f = float(np.linalg.norm(r[:3]))
        res_t = float(np.linalg.norm(r[3:]))
        f_all = self.edges * lam[:, None]
        forces: Dict[str, np.ndarray] = {}
        margin = None
        cop: Dict[str, Tuple[np.ndarray, float]] = {}
        for foot, (centre, R) in self.sole_frames.items():
            sel = np.array([f == foot for f in self.foot_of])
            F = f_all[sel].sum(axis=0)
            forces[foot] = F
            _, half = self.sim.sole_geom[foot]
            if F[2] > COP_LOAD * self.weight:  # a foot that carries a share of the weight
                used = math.hypot(F[0], F[1]) / F[2] / self.mu
                margin = 1.0 - used if margin is None else min(margin, 1.0 - used)
                p = (f_all[sel, 2:3] * self.points[sel]).sum(axis=0) / F[2]
                local = (R.T @ (p - centre))[:2]
                cop[foot] = (local, float(np.min(1.0 - np.abs(local) / half)))
        return StaticResult(res_f, res_t, margin, cop, forces)


#: The range of speed factors searched for where the dynamic check breaks (a plan 64 times
#: slower than planned is quasi-static for any humanoid; 64 times faster is no plan).
SPEED_RANGE = (1.0 / 64.0, 64.0)
#: Bisection steps on log2(speed): 12 octaves / 2^9, a factor within 1.6 %.
SPEED_STEPS = 9


@dataclass
class QuasiStaticReport:
    """The check over a plan's samples (per-sample arrays of length T)."""

    times: np.ndarray
    support: List[str]
    #: Static (zero velocity and acceleration): unbalanced base force / (m g), torque / (m g ℓ).
    residual_force: np.ndarray
    residual_torque: np.ndarray
    #: With the plan's own velocities and accelerations.
    dynamic_residual_force: np.ndarray
    dynamic_residual_torque: np.ndarray
    #: Static and dynamic friction margin (1: no friction used, 0: at the cone; NaN: no support).
    friction_margin: np.ndarray
    dynamic_friction_margin: np.ndarray
    #: The least, over the loaded support soles, of the centre of pressure's margin in its
    #: sole (1 centre, 0 edge), statically and with the plan's velocities (the ZMP's). On one
    #: foot the centre of pressure is determined; on two feet the split of the load between
    #: the soles is not, and the margins are those of the least-force distribution that the
    #: friction margin is read from (one split that holds the body). NaN: no support.
    cop_margin: np.ndarray
    dynamic_cop_margin: np.ndarray
    #: Per sample, the largest factor by which the plan could be sped up and still pass there
    #: (below 1: it has to be slowed down); 0 where even the static check fails, unless the
    #: plan's own accelerations balance it there (a dynamic walk: then at least 1).
    max_speedup: np.ndarray

    @property
    def passes_static(self) -> bool:
        return bool(np.all((self.residual_force <= RESIDUAL_LIMIT) & (self.residual_torque <= RESIDUAL_LIMIT)))

    @property
    def passes_dynamic(self) -> bool:
        return bool(np.all((self.dynamic_residual_force <= RESIDUAL_LIMIT) & (self.dynamic_residual_torque <= RESIDUAL_LIMIT)))

    @property
    def speed_limit(self) -> float:
        """The plan's largest speed factor that passes at every sample (the speed at which
        quasi-static breaks, relative to the plan's own timing)."""
        return float(np.min(self.max_speedup)) if len(self.max_speedup) else float("inf")

    def summary(self) -> Dict[str, float]:
        fin = lambda a: float(np.nanmin(a)) if np.any(np.isfinite(a)) else float("nan")  # noqa: E731
        return {
            "passes_static": self.passes_static,
            "passes_dynamic": self.passes_dynamic,
            "worst_residual_force": float(np.max(self.residual_force)),
            "worst_residual_torque": float(np.max(self.residual_torque)),
            "worst_dynamic_residual_force": float(np.max(self.dynamic_residual_force)),
            "worst_dynamic_residual_torque": float(np.max(self.dynamic_residual_torque)),
            "friction_margin": fin(self.friction_margin),
            "dynamic_friction_margin": fin(self.dynamic_friction_margin),
            "cop_margin": fin(self.cop_margin),
            "dynamic_cop_margin": fin(self.dynamic_cop_margin),
            "speed_limit": self.speed_limit,
        }


#: A sole can carry load when it is this close to the floor (m) and this flat (rad): the
#: validity check's floor and tilt tolerances.
CONTACT_HEIGHT = 1e-3
CONTACT_TILT = math.radians(1.0)


def _support_feet(h, q, feet: Sequence[Tuple[int, str]]) -> List[str]:
    """The soles flat on the floor: each can carry load, whichever the plan's mode leans on (a
    dynamic walk's centre of mass is over one sole while both are down)."""
    out = []
    for _, frame in feet:
        T = h.frame_pose(frame, q)
        if abs(T[2, 3]) <= CONTACT_HEIGHT and T[2, 2] >= math.cos(CONTACT_TILT):
            out.append(frame)
    return out


def _bisect(passes, a: float, b: float, steps: int) -> float:
    """``steps`` halvings of [a, b], where ``passes(a)`` holds and ``passes(b)`` does not:
    the last point found to pass."""
    for _ in range(steps):
        mid = 0.5 * (a + b)
        if passes(mid):
            a = mid
        else:
            b = mid
    return a


def check(sim, traj, slowdown: float = 1.0) -> QuasiStaticReport:
    """The quasi-static check at every sample of ``traj`` (a :class:`Trajectory`) played
    ``slowdown`` times slower, statically and with its velocities and accelerations (÷
    slowdown and ÷ slowdown²: the dynamic wrench scales exactly so, which keeps the samples'
    finite differences those of the plan's own clock); the support feet are the core's (the
    mode of each sample). Times and speed factors are those of the slowed plan."""
    h = sim.h
    feet = [(0, h.limb_info("left_leg")["end_frame"]), (1, h.limb_info("right_leg")["end_frame"])]
    Q, V, A = traj.Q, traj.v, traj.a
    T = len(Q)
    out = {k: np.full(T, np.nan) for k in ("rf", "rt", "drf", "drt", "fm", "dfm", "cop", "dcop", "speed")}
    support: List[str] = []
    lo, hi = (math.log2(x) for x in SPEED_RANGE)
    for i in range(T):
        q = Q[i]
        feet_i = _support_feet(h, q, feet)
        support.append("+".join(feet_i) or "none")
        from ._sim import q_to_mujoco

        problem = ContactProblem(sim, q_to_mujoco(q), feet_i, sim.mjcf.friction)
        g = sim.base_wrench(q)
        dyn = (sim.base_wrench(q, V[i], A[i]) - g) / (slowdown * slowdown)
        st = problem.solve(g)
        dy = problem.solve(g + dyn)

        def passes_at(log2_s: float, problem=problem, g=g, dyn=dyn) -> bool:
            # Played 2**log2_s times faster: the wrench to balance is g + s² D.
            return problem.solve(g + 2.0 ** (2 * log2_s) * dyn).passes()

        out["rf"][i], out["rt"][i] = st.residual_force, st.residual_torque
        out["drf"][i], out["drt"][i] = dy.residual_force, dy.residual_torque
        out["fm"][i] = np.nan if st.friction_margin is None else st.friction_margin
        out["dfm"][i] = np.nan if dy.friction_margin is None else dy.friction_margin
        # On two feet: of the least-force split (the load's split is not determined).
        out["cop"][i] = min((m for _, m in st.cop.values()), default=np.nan)
        out["dcop"][i] = min((m for _, m in dy.cop.values()), default=np.nan)
        if not st.passes():
            # Not balanced at rest: 0, unless the plan's own accelerations balance it (a
            # dynamic walk); then the fastest it may be played (slower is not safer there).
            out["speed"][i] = 2.0 ** _bisect(passes_at, 0.0, hi, SPEED_STEPS) if dy.passes() else 0.0
        elif np.linalg.norm(dyn) <= 1e-12 * sim.mass * GRAVITY:
            out["speed"][i] = SPEED_RANGE[1]  # at rest: any speed
        else:
            # Bisection on log2(s): the wrench to balance is g + s² D.
            a, b = (0.0, hi) if dy.passes() else (lo, 0.0)
            if b == hi and passes_at(hi):
                a = b
            elif a == lo and not passes_at(lo):
                b = a
            out["speed"][i] = 2.0 ** _bisect(passes_at, a, b, SPEED_STEPS if a != b else 0)
    return QuasiStaticReport(
        times=np.asarray(traj.times, dtype=float) * slowdown,
        support=support,
        residual_force=out["rf"],
        residual_torque=out["rt"],
        dynamic_residual_force=out["drf"],
        dynamic_residual_torque=out["drt"],
        friction_margin=out["fm"],
        dynamic_friction_margin=out["dfm"],
        cop_margin=out["cop"],
        dynamic_cop_margin=out["dcop"],
        max_speedup=out["speed"],
    )
