//! A limb as an IK chain: its joints' fixed geometry and, for the analytic kinds, the
//! spherical-joint geometry the closed forms read ([`Spherical7`]: centres, axes, reach, the
//! screen's and the orbit equations' target-independent parts), precomputed once; [`Best`],
//! the candidate every solver keeps. The lowest IK layer: `spherical` (per-target closed
//! forms), `orbit` (ψ choice) and `numeric` build on it; the dispatch by kind is `ik`'s own.

use super::subproblems::{angle_in_range, rotation_angle_to, ThreeAxis};
use super::{IkFailure, IkResult, IkSolution, IkTarget};
use crate::error::{Error, Result};
use crate::limits::{check_ball, LimitViolation, LIMIT_EPS};
use crate::math::{DQuat, DVec3, Pose};
use crate::model::{Humanoid, IkKind, LimbName, ROOT_NQ};

/// The fixed geometry of one limb chain, in the frame of its base body `B` (the body the
/// first joint hangs from).
#[derive(Debug, Clone)]
pub struct LimbChain {
    pub limb: LimbName,
    pub kind: IkKind,
    /// Model joint indices, base to tip.
    pub joints: Vec<usize>,
    /// `T_prev_joint` for each joint (the first relative to `B`).
    pub origins: Vec<Pose>,
    pub axes: Vec<DVec3>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    /// `T_B_baseframe`: where the limb's base frame (the IK target's frame) sits on `B`.
    pub t_b_base: Pose,
    /// `T_last_end`: the end-effector frame on the last body.
    pub t_last_end: Pose,
    pub(super) spherical: Option<Spherical7>,
    /// [`LimbChain::centre_and_reach`], fixed by the geometry: made once (the reaching
    /// search's metric and steps ask for the arm's length per tree node).
    centre_reach: (DVec3, f64),
}

/// Closest point to a set of lines (point, unit direction), and the largest distance from it
/// to any of them.
pub(super) fn lines_meet(lines: &[(DVec3, DVec3)]) -> (DVec3, f64) {
    let mut m = glam::DMat3::ZERO;
    let mut rhs = DVec3::ZERO;
    for &(p, d) in lines {
        let proj = glam::DMat3::IDENTITY - glam::DMat3::from_cols(d * d.x, d * d.y, d * d.z);
        m += proj;
        rhs += proj * p;
    }
    let x = m.inverse() * rhs;
    let worst = lines.iter().map(|&(p, d)| (x - p - d * d.dot(x - p)).length()).fold(0.0, f64::max);
    (x, worst)
}

impl LimbChain {
    pub fn new(h: &Humanoid, limb: LimbName) -> Result<LimbChain> {
        let l = h.limb(limb);
        let joints = l.joints.clone();
        let origins: Vec<Pose> = joints.iter().map(|&j| h.joints[j].origin).collect();
        let axes: Vec<DVec3> = joints.iter().map(|&j| h.joints[j].axis).collect();
        let lower: Vec<f64> = joints.iter().map(|&j| h.joints[j].lower).collect();
        let upper: Vec<f64> = joints.iter().map(|&j| h.joints[j].upper).collect();
        let t_b_base = h.frames[l.base_frame].placement;
        let t_last_end = h.frames[l.end_frame].placement;
        let mut chain = LimbChain { limb, kind: l.ik, joints, origins, axes, lower, upper, t_b_base, t_last_end, spherical: None, centre_reach: (DVec3::ZERO, 0.0) };
        chain.spherical = match l.ik {
            IkKind::Arm7 | IkKind::Leg7 | IkKind::Leg6 | IkKind::Arm5 => Some(Spherical7::new(h, &chain).map_err(|m| Error::Model {
                model: h.name.clone(),
                message: format!("limbs.{}: ik \"{}\": {m}; use ik = \"numeric\" for this limb", limb.as_str(), l.ik.as_str()),
            })?),
            IkKind::Numeric => None,
        };
        chain.centre_reach = chain.spherical_summary().unwrap_or_else(|| {
            let segments: f64 = chain.origins.iter().skip(1).map(|o| o.translation.length()).sum();
            (chain.origins.first().map_or(DVec3::ZERO, |o| o.translation), segments + chain.t_last_end.translation.length())
        });
        Ok(chain)
    }

    /// The shoulder (hip) centre in the base body frame and an upper bound of the distance from
    /// it to the end-effector frame's origin over all postures (analytic limbs only).
    pub fn spherical_summary(&self) -> Option<(DVec3, f64)> {
        self.spherical.as_ref().map(|s| {
            let wrist_to_end = (self.t_last_end.translation - s.w_last).length();
            (s.s_b, s.reach.1 + wrist_to_end)
        })
    }

    /// The limb's centre in the base body frame and an upper bound of the distance from it to
    /// the end-effector frame's origin over all postures, for every limb: an analytic limb's
    /// [`LimbChain::spherical_summary`]; otherwise the first joint's origin and the sum of the
    /// chain's fixed segments (joint origin to joint origin, the last to the end frame), which
    /// no posture exceeds (each joint turns about an axis through its origin).
    pub fn centre_and_reach(&self) -> (DVec3, f64) {
        self.centre_reach
    }

    /// The limb's length: the reach bound of [`LimbChain::centre_and_reach`] (shoulder or hip
    /// centre to palm or sole, straight). Skills scale their regions, margins and speeds by it.
    pub fn length(&self) -> f64 {
        self.centre_and_reach().1
    }

    /// [`LimbChain::centre_and_reach`] with the centre in the world, given the world pose of
    /// the limb's base frame.
    pub fn centre_in_world(&self, t_w_base: &Pose) -> (DVec3, f64) {
        let (c_b, reach) = self.centre_and_reach();
        ((*t_w_base * self.t_b_base.inverse()).transform_point(c_b), reach)
    }

    /// The shoulder (hip) centre in the world, given the world pose of the limb's base frame,
    /// and the reach of [`LimbChain::spherical_summary`] (analytic limbs only).
    pub fn shoulder_in_world(&self, t_w_base: &Pose) -> Option<(DVec3, f64)> {
        // The centre is in the base body frame; the base frame sits on that body.
        self.spherical_summary().map(|(s_b, reach)| ((*t_w_base * self.t_b_base.inverse()).transform_point(s_b), reach))
    }

    /// For an end-effector target in the limb's base frame (analytic limbs only): the shoulder
    /// (hip) centre and the wrist (ankle) centre that the target implies, both in the base frame,
    /// and the range of their distance that the elbow (knee) allows. Lets a caller see, before
    /// any IK, how far a target is out of reach and in which direction.
    pub fn centres_for(&self, target: &Pose) -> Option<(DVec3, DVec3, (f64, f64))> {
        let s = self.spherical.as_ref()?;
        let base_inv = self.t_b_base.inverse();
        let shoulder = base_inv.transform_point(s.s_b);
        let wrist = (*target * self.t_last_end.inverse()).transform_point(s.w_last);
        Some((shoulder, wrist, s.reach))
    }

    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// `T_B_k` for every joint frame k after rotation (i.e. the pose of chain body k), given the
    /// limb's joint values.
    pub fn body_poses(&self, vals: &[f64], out: &mut [Pose]) {
        let mut t = Pose::IDENTITY;
        for k in 0..self.joints.len() {
            t = t * self.origins[k] * Pose::from_rotation(crate::math::axis_rotation(self.axes[k], vals[k]));
            out[k] = t;
        }
    }

    /// `T_B_end` for the limb's joint values (at most 16 joints).
    pub fn end_pose_in_body(&self, vals: &[f64]) -> Pose {
        let mut t = Pose::IDENTITY;
        for k in 0..self.joints.len() {
            t = t * self.origins[k] * Pose::from_rotation(crate::math::axis_rotation(self.axes[k], vals[k]));
        }
        t * self.t_last_end
    }

    /// The limb's joint values read from a full configuration.
    pub fn read(&self, q: &[f64], out: &mut [f64]) {
        for (o, &j) in out.iter_mut().zip(&self.joints) {
            *o = q[ROOT_NQ + j];
        }
    }

    /// Maps raw angles into the joints' ranges (the 2π representative nearest the seed) and
    /// checks the hinge limits; writes the mapped values into `vals`.
    pub(super) fn fit_hinges(&self, vals: &mut [f64], seed: &[f64]) -> Result<(), LimitViolation> {
        for k in 0..vals.len() {
            match angle_in_range(vals[k], self.lower[k], self.upper[k], seed[k], LIMIT_EPS) {
                Some(v) => vals[k] = v,
                None => {
                    return Err(LimitViolation::Hinge { joint: self.joints[k], value: vals[k], lower: self.lower[k], upper: self.upper[k] })
                }
            }
        }
        Ok(())
    }

    /// [`LimbChain::fit_hinges`] for the joints `range` of the chain only.
    #[inline]
    pub(super) fn fit_hinges_range(&self, vals: &mut [f64], seed: &[f64], range: std::ops::Range<usize>) -> Result<(), LimitViolation> {
        for k in range {
            match angle_in_range(vals[k], self.lower[k], self.upper[k], seed[k], LIMIT_EPS) {
                Some(v) => vals[k] = v,
                None => {
                    return Err(LimitViolation::Hinge { joint: self.joints[k], value: vals[k], lower: self.lower[k], upper: self.upper[k] })
                }
            }
        }
        Ok(())
    }

    /// Checks the limb's ball limits with `vals` written into `q`.
    pub(super) fn check_balls(&self, h: &Humanoid, vals: &[f64], q: &mut [f64]) -> Result<(), LimitViolation> {
        let balls = &h.limb(self.limb).balls;
        if balls.is_empty() {
            return Ok(());
        }
        for (v, &j) in vals.iter().zip(&self.joints) {
            q[ROOT_NQ + j] = *v;
        }
        for b in balls {
            check_ball(h, b, q)?;
        }
        Ok(())
    }

    /// The target expressed in `B` (the base body), and the seed values.
    pub(super) fn target_in_body(&self, target: &IkTarget) -> (IkTarget, bool) {
        match *target {
            IkTarget::Pose(p) => (IkTarget::Pose(self.t_b_base * p), false),
            IkTarget::Position(p) => (IkTarget::Position(self.t_b_base.transform_point(p)), false),
            IkTarget::Aim(p) => (IkTarget::Aim(self.t_b_base.transform_point(p)), true),
        }
    }
}

/// Keeps the best candidate seen: the first valid one nearest the seed, or failing that the
/// first failure, for the report.
pub(super) struct Best<const N: usize> {
    pub vals: [f64; N],
    pub cost: f64,
    pub found: bool,
    pub failure: Option<IkFailure>,
}

impl<const N: usize> Best<N> {
    pub fn new() -> Self {
        Best { vals: [0.0; N], cost: f64::INFINITY, found: false, failure: None }
    }
    pub fn offer(&mut self, vals: &[f64; N], seed: &[f64]) {
        let cost: f64 = vals.iter().zip(seed).map(|(a, b)| (a - b) * (a - b)).sum();
        if cost < self.cost {
            self.cost = cost;
            self.vals = *vals;
            self.found = true;
        }
    }
    pub fn fail(&mut self, f: IkFailure) {
        if self.failure.is_none() {
            self.failure = Some(f);
        }
    }
    pub fn finish(self, chain: &LimbChain, q: &mut [f64], psi: Option<f64>, shortfall: f64) -> IkResult {
        if self.found {
            for (k, &j) in chain.joints.iter().enumerate() {
                q[ROOT_NQ + j] = self.vals[k];
            }
            Ok(IkSolution { psi, shortfall, iterations: 0 })
        } else {
            Err(self.failure.unwrap_or(IkFailure::NoFeasibleOrbit))
        }
    }
}

pub(super) fn finish_with_accept<const N: usize>(
    best: Best<N>,
    chain: &LimbChain,
    q: &mut [f64],
    seed: &[f64],
    psi: Option<f64>,
    shortfall: f64,
    accept: &mut dyn FnMut(&[f64]) -> bool,
) -> IkResult {
    if best.found {
        for (k, &j) in chain.joints.iter().enumerate() {
            q[ROOT_NQ + j] = best.vals[k];
        }
        if !accept(q) {
            for (k, &j) in chain.joints.iter().enumerate() {
                q[ROOT_NQ + j] = seed[k];
            }
            return Err(IkFailure::Unsupported("rejected by the acceptance test"));
        }
    }
    best.finish(chain, q, psi, shortfall)
}

/// Axes must meet within this distance for the closed form to be exact.
const MEET_TOL: f64 = 1e-7;

/// The fixed geometry of an analytic limb (arm7, leg7, leg6, arm5), precomputed once: the
/// shoulder and wrist centres, the elbow, the three-axis groups, the orbit's reference, and
/// the target-independent parts of the per-ψ screen and of the orbit equations. Its solves
/// are `spherical`'s (per target, per ψ) and `orbit`'s (the ψ choice).
#[derive(Debug, Clone)]
pub(crate) struct Spherical7 {
    /// Shoulder centre in B, and in body 2.
    pub s_b: DVec3,
    pub s_2: DVec3,
    /// Wrist centre in body 3 and in the last body (arm7/leg7/leg6; for arm5: the end point).
    pub w_3: DVec3,
    pub w_last: DVec3,
    /// The wrist centre in the end-effector frame, and the last body's rotation in it
    /// (`T_last_end⁻¹`'s): a full-pose target gives both straight.
    pub w_end: DVec3,
    pub r_end_last: DQuat,
    /// Elbow axis (unit, in the elbow joint frame) and `T_2_J3` (the elbow joint frame on body 2).
    pub elbow_axis: DVec3,
    pub o3: Pose,
    /// S in the elbow joint frame (constant: S is fixed in body 2).
    pub s_j3: DVec3,
    pub shoulder: ThreeAxis,
    /// arm7/leg7: the wrist as three axes; leg6: two axes (`wrist.c` unused).
    pub wrist: ThreeAxis,
    /// Reference direction for ψ = 0, in B: "down" for arms, "forward" for legs; a second one
    /// for when the shoulder–wrist line is parallel to the first.
    pub orbit_ref: DVec3,
    pub orbit_ref2: DVec3,
    /// +1 or −1 so that positive ψ moves the elbow/knee outward on both sides.
    pub orbit_sign: f64,
    /// Distance |S − W| range over the elbow's motion.
    pub reach: (f64, f64),
    /// [`Spherical7::elbow_terms`] of the wrist centre (the point full-pose targets place),
    /// and (sin, cos) of half its θ₀.
    pub wrist_terms: (f64, f64, f64),
    pub wrist_half0: (f64, f64),
    /// Range of `a·R(b, β)·c` over the middle joint's range `β ∈ [lo, hi]`, for the shoulder
    /// and the wrist groups: a ψ whose value lies outside cannot put that joint in range on
    /// either Euler branch (a test without trigonometry).
    pub mid_range: [(f64, f64); 2],
    /// The hinge-limit equations of the shoulder and wrist groups, for the orbit intervals.
    pub hinge_eqs: [HingeEquations; 2],
    /// The outer joints' ranges (first, last) of the shoulder and wrist groups as line tests,
    /// where the group's axes are perpendicular and the range narrower than π.
    pub outer_ranges: [[Option<LineRange>; 2]; 2],
    /// Per group, the vectors its screen forms pair up: `pre·{a, a×b, −b}` and
    /// `post⁻¹·{c, c×b, b}` (see [`ThreeAxis::outer_angle_terms`]).
    pub group_vectors: [([DVec3; 3], [DVec3; 3]); 2],
    /// Per ball limit of the limb (at most 4, else `n_balls = 0`), what the screen needs.
    pub balls: [BallScreen; 4],
    pub n_balls: usize,
    /// Whether, for full-pose targets, the screen's forms give everything an exact test needs
    /// (a 7-DOF limb, both groups' axes perpendicular, every ball on a group): then
    /// [`Spherical7::best_at`] takes [`Spherical7::best_from_forms`].
    pub forms_decide: bool,
}

/// The per-ψ screen rejects only what breaks a limit by more than this (radians, or in a
/// cosine or tangent): far beyond the limits' slack and round-off, so it never rejects what
/// the exact test would accept.
pub(super) const SCREEN_SLACK: f64 = 1e-7;

/// A hinge range narrower than π, as a test on a direction (x, y) whose angle is the joint's
/// modulo π (the two Euler branches of perpendicular axes differ by π in both outer angles):
/// the range's middle and half-width (widened by [`SCREEN_SLACK`]) as cosine and sine.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LineRange {
    mid: (f64, f64),
    half: (f64, f64),
}

impl LineRange {
    pub(super) fn new(lo: f64, hi: f64) -> Option<LineRange> {
        let half = 0.5 * (hi - lo) + SCREEN_SLACK;
        if !(lo.is_finite() && hi.is_finite()) || half >= std::f64::consts::FRAC_PI_2 {
            return None; // θ or θ + π is always in range
        }
        let (sm, cm) = (0.5 * (lo + hi)).sin_cos();
        let (sh, ch) = half.sin_cos();
        Some(LineRange { mid: (cm, sm), half: (ch, sh) })
    }

    /// Whether neither atan2(y, x) nor it + π is in the (widened) range. A direction too
    /// short to have an angle (a singular pose) is never excluded.
    #[inline]
    pub(super) fn excludes(&self, x: f64, y: f64) -> bool {
        self.exclusion(x, y) > 0.0
    }

    /// Positive where [`LineRange::excludes`]: |yr|·cos h − |xr|·sin h − 1e-9 in the frame of
    /// the range's middle.
    #[inline]
    pub(super) fn exclusion(&self, x: f64, y: f64) -> f64 {
        let xr = x * self.mid.0 + y * self.mid.1;
        let yr = y * self.mid.0 - x * self.mid.1;
        yr.abs() * self.half.0 - xr.abs() * self.half.1 - 1e-9
    }
}

/// What the per-ψ screen needs of one ball limit.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BallScreen {
    /// The group whose rotation the ball limits: 0 shoulder, 4 wrist, else none.
    pub group: Option<usize>,
    pub twist_axis: DVec3,
    /// rest⁻¹, and rest⁻¹·t.
    pub rest_inv: DQuat,
    pub rest_inv_axis: DVec3,
    /// The cosine of the cone's largest half-axis.
    pub cos_out: f64,
    /// tan of half the twist range's ends, widened by [`SCREEN_SLACK`] (±∞: never rejects).
    pub twist_tan: [f64; 2],
}

impl BallScreen {
    pub(super) const NONE: BallScreen =
        BallScreen { group: None, twist_axis: DVec3::Z, rest_inv: DQuat::IDENTITY, rest_inv_axis: DVec3::Z, cos_out: f64::NEG_INFINITY, twist_tan: [f64::NEG_INFINITY, f64::INFINITY] };

    fn new(ball: &crate::model::BallLimit, group: Option<usize>) -> BallScreen {
        let pi = std::f64::consts::PI;
        let a_max = ball.widest_swing();
        let (lo, hi) = (ball.twist[0] - SCREEN_SLACK, ball.twist[1] + SCREEN_SLACK);
        BallScreen {
            group,
            twist_axis: ball.twist_axis,
            rest_inv: ball.rest.inverse(),
            rest_inv_axis: ball.rest.inverse() * ball.twist_axis,
            cos_out: if a_max < pi { a_max.cos() } else { f64::NEG_INFINITY },
            twist_tan: [if lo > -pi { (0.5 * lo).tan() } else { f64::NEG_INFINITY }, if hi < pi { (0.5 * hi).tan() } else { f64::INFINITY }],
        }
    }
}

/// Range of `a·R(b, β)·c = k0 + k1·cos β + k2·sin β` over `β ∈ [lo, hi]`.
fn middle_joint_range(t: &ThreeAxis, lo: f64, hi: f64) -> (f64, f64) {
    let (a, b, c) = (t.a, t.b, t.c);
    let k0 = a.dot(b) * b.dot(c);
    let (k1, k2) = (a.dot(c) - k0, a.dot(b.cross(c)));
    let r = (k1 * k1 + k2 * k2).sqrt();
    if !(lo.is_finite() && hi.is_finite()) || hi - lo >= std::f64::consts::TAU {
        return (k0 - r, k0 + r);
    }
    let f = |x: f64| k0 + k1 * x.cos() + k2 * x.sin();
    let (mut mn, mut mx) = (f(lo).min(f(hi)), f(lo).max(f(hi)));
    // Critical points: β* = atan2(k2, k1) + m·π.
    let base = k2.atan2(k1);
    let pi = std::f64::consts::PI;
    let mut x = base + ((lo - base) / pi).ceil() * pi;
    while x <= hi {
        mn = mn.min(f(x));
        mx = mx.max(f(x));
        x += pi;
    }
    (mn, mx)
}

/// Terms of |S − R(a, θ)p|² = C − K·cos(θ₀ − θ) for a point p on body 3 (S at `s_j3` in the
/// elbow joint frame, elbow axis `a`): (C, K, θ₀).
pub(super) fn elbow_terms(a: DVec3, s_j3: DVec3, p_3: DVec3) -> (f64, f64, f64) {
    let s_par = a.dot(s_j3);
    let s_perp = s_j3 - a * s_par;
    let w_par = a.dot(p_3);
    let w_perp = p_3 - a * w_par;
    let c = (s_par - w_par).powi(2) + s_perp.length_squared() + w_perp.length_squared();
    let k = 2.0 * s_perp.length() * w_perp.length();
    let theta0 = rotation_angle_to(a, w_perp, s_perp);
    (c, k, theta0)
}

fn joint_lines(chain: &LimbChain, range: std::ops::Range<usize>) -> Vec<(DVec3, DVec3)> {
    // Lines of the joint axes at the zero pose, in B.
    let n = chain.dof();
    let zeros = vec![0.0; n];
    let mut poses = vec![Pose::IDENTITY; n];
    chain.body_poses(&zeros, &mut poses);
    range.map(|k| (poses[k].translation, poses[k].rotation * chain.axes[k])).collect()
}

impl Spherical7 {
    pub fn new(h: &Humanoid, chain: &LimbChain) -> Result<Spherical7, String> {
        let n = chain.dof();
        let zeros = vec![0.0; n];
        let mut z = vec![Pose::IDENTITY; n];
        chain.body_poses(&zeros, &mut z);
        let (s_b, miss) = lines_meet(&joint_lines(chain, 0..3));
        if miss > MEET_TOL {
            return Err(format!("the first three axes miss a common point by {:.3} mm", miss * 1e3));
        }
        let distal = match chain.kind {
            IkKind::Arm7 | IkKind::Leg7 => 4..7,
            IkKind::Leg6 => 4..6,
            IkKind::Arm5 => 4..5,
            IkKind::Numeric => unreachable!(),
        };
        let w_b = if chain.kind == IkKind::Arm5 {
            // Forearm twist passes through the end point's line; use the end point itself.
            let end = z[n - 1] * chain.t_last_end;
            end.translation
        } else {
            let (w, miss) = lines_meet(&joint_lines(chain, distal.clone()));
            if miss > MEET_TOL {
                return Err(format!("the wrist/ankle axes miss a common point by {:.3} mm", miss * 1e3));
            }
            w
        };
        let last = z[n - 1];
        let s_2 = z[2].inverse().transform_point(s_b);
        let w_3 = z[3].inverse().transform_point(w_b);
        let w_last = last.inverse().transform_point(w_b);
        let o3 = chain.origins[3];
        let s_j3 = o3.inverse().transform_point(s_2);
        let elbow_axis = chain.axes[3];

        let shoulder = ThreeAxis::new(
            [chain.origins[0].rotation, chain.origins[1].rotation, chain.origins[2].rotation],
            [chain.axes[0], chain.axes[1], chain.axes[2]],
        );
        let wrist = match chain.kind {
            IkKind::Arm7 | IkKind::Leg7 => ThreeAxis::new(
                [chain.origins[4].rotation, chain.origins[5].rotation, chain.origins[6].rotation],
                [chain.axes[4], chain.axes[5], chain.axes[6]],
            ),
            IkKind::Leg6 => ThreeAxis::new(
                [chain.origins[4].rotation, chain.origins[5].rotation, DQuat::IDENTITY],
                [chain.axes[4], chain.axes[5], DVec3::Z],
            ),
            _ => ThreeAxis::new([chain.origins[4].rotation, DQuat::IDENTITY, DQuat::IDENTITY], [chain.axes[4], DVec3::X, DVec3::Y]),
        };

        // World "down" and "forward" expressed in B at the zero configuration.
        let zero_q = h.config(&Pose::IDENTITY, &vec![0.0; h.joints.len()]);
        let poses = h.fk(&zero_q);
        let base_body = h.frames[h.limb(chain.limb).base_frame].body;
        let r_wb = poses[base_body].rotation;
        let down = r_wb.inverse() * -DVec3::Z;
        let forward = r_wb.inverse() * DVec3::X;
        let (orbit_ref, orbit_ref2) = if chain.limb.is_leg() { (forward, -down) } else { (down, -forward) };
        let orbit_sign = match chain.limb {
            LimbName::RightArm | LimbName::LeftLeg => -1.0,
            LimbName::LeftArm | LimbName::RightLeg => 1.0,
        };

        let mut s = Spherical7 {
            s_b,
            s_2,
            w_3,
            w_last,
            w_end: chain.t_last_end.inverse().transform_point(w_last),
            r_end_last: chain.t_last_end.rotation.inverse(),
            elbow_axis,
            o3,
            s_j3,
            shoulder,
            wrist,
            orbit_ref,
            orbit_ref2,
            orbit_sign,
            reach: (0.0, 0.0),
            wrist_terms: (0.0, 0.0, 0.0),
            wrist_half0: (0.0, 1.0),
            mid_range: [(0.0, 0.0); 2],
            outer_ranges: [[None; 2]; 2],
            group_vectors: [shoulder, wrist].map(|t| {
                let (u, w) = t.outer_angle_terms();
                (u.map(|u| t.pre * u), w.map(|w| t.post.inverse() * w))
            }),
            balls: [BallScreen::NONE; 4],
            n_balls: 0,
            forms_decide: false,
            hinge_eqs: [
                HingeEquations::new(&shoulder, [(chain.lower[0], chain.upper[0]), (chain.lower[1], chain.upper[1]), (chain.lower[2], chain.upper[2])]),
                if matches!(chain.kind, IkKind::Arm7 | IkKind::Leg7) {
                    HingeEquations::new(&wrist, [(chain.lower[4], chain.upper[4]), (chain.lower[5], chain.upper[5]), (chain.lower[6], chain.upper[6])])
                } else {
                    HingeEquations::new(&wrist, [(f64::INFINITY, f64::INFINITY); 3])
                },
            ],
        };
        let balls = &h.limb(chain.limb).balls;
        if balls.len() <= 4 {
            s.n_balls = balls.len();
            for (i, b) in balls.iter().enumerate() {
                s.balls[i] = BallScreen::new(b, chain.joints.iter().position(|&j| j == b.joints[0]).filter(|&k| k == 0 || k == 4));
            }
        }
        let seven = matches!(chain.kind, IkKind::Arm7 | IkKind::Leg7);
        for (g, t) in [(0, &s.shoulder), (1, &s.wrist)] {
            if t.second_branch_beta.is_some() && (g == 0 || seven) {
                let k = 4 * g;
                s.outer_ranges[g] = [LineRange::new(chain.lower[k], chain.upper[k]), LineRange::new(chain.lower[k + 2], chain.upper[k + 2])];
            }
        }
        s.mid_range = [
            middle_joint_range(&s.shoulder, chain.lower[1], chain.upper[1]),
            if matches!(chain.kind, IkKind::Arm7 | IkKind::Leg7) {
                middle_joint_range(&s.wrist, chain.lower[5], chain.upper[5])
            } else {
                (f64::NEG_INFINITY, f64::INFINITY)
            },
        ];
        s.forms_decide = seven
            && s.shoulder.second_branch_beta.is_some()
            && s.wrist.second_branch_beta.is_some()
            && s.n_balls == balls.len()
            && s.balls[..s.n_balls].iter().all(|b| matches!(b.group, Some(0 | 4)));
        s.wrist_terms = elbow_terms(s.elbow_axis, s.s_j3, s.w_3);
        s.wrist_half0 = (0.5 * s.wrist_terms.2).sin_cos();
        let (c, k, _) = s.wrist_terms;
        s.reach = ((c - k).max(0.0).sqrt(), (c + k).sqrt());
        Ok(s)
    }
}

pub(super) fn perpendicular_axes(t: &ThreeAxis) -> bool {
    t.a.dot(t.b).abs() < 1e-9 && t.b.dot(t.c).abs() < 1e-9
}

/// The equations "joint k of this three-axis group is at angle L", one per finite limit L,
/// as `uᵀ·N·w = r` (target-independent: computed once per limb).
#[derive(Debug, Clone, Copy)]
pub(crate) struct HingeEquations {
    pub(super) eqs: [(DVec3, DVec3, f64); 6],
    /// For perpendicular axes, each equation's `uᵀ·N·w` as a combination of the screen's
    /// group forms `[mid, α x, α y, γ x, γ y]` (see `Spherical7::screen_forms`): u and w lie
    /// in the spans of the vectors those forms pair up. Zero otherwise.
    pub(super) form_coefs: [[f64; 5]; 6],
    /// The group's joint (0, 1, 2) each equation is about.
    pub(super) joint: [usize; 6],
    pub(super) n: usize,
}

impl HingeEquations {
    pub(crate) fn new(t: &ThreeAxis, limits: [(f64, f64); 3]) -> Self {
        let (a, b, c) = (t.a, t.b, t.c);
        let (k1, k2) = (a.dot(c), a.dot(b.cross(c)));
        let mut e = HingeEquations { eqs: [(DVec3::ZERO, DVec3::ZERO, 0.0); 6], form_coefs: [[0.0; 5]; 6], joint: [0; 6], n: 0 };
        let (us, ws) = t.outer_angle_terms();
        let perpendicular = perpendicular_axes(t);
        for (k, (lo, hi)) in limits.into_iter().enumerate() {
            for l in [lo, hi] {
                if !l.is_finite() || l.abs() > 4.0 * std::f64::consts::PI {
                    continue;
                }
                e.eqs[e.n] = match k {
                    // α = L  ⇔  (N c)·(a × R(a, L)(a × b)) = 0
                    0 => (a.cross(DQuat::from_axis_angle(a, l) * a.cross(b)), c, 0.0),
                    // β = L  ⇔  a·N c = (a·c) cos L + a·(b × c) sin L
                    1 => (a, c, k1 * l.cos() + k2 * l.sin()),
                    // γ = L  ⇔  aᵀ N (c × R(c, −L)(c × b)) = 0
                    _ => (a, c.cross(DQuat::from_axis_angle(c, -l) * c.cross(b)), 0.0),
                };
                if perpendicular {
                    // The forms' (u, w) index pairs; both sets of vectors are orthonormal.
                    let (u, w, _) = e.eqs[e.n];
                    for (c, (i, j)) in e.form_coefs[e.n].iter_mut().zip([(0, 0), (1, 0), (2, 0), (0, 1), (0, 2)]) {
                        *c = u.dot(us[i]) * w.dot(ws[j]);
                    }
                }
                e.joint[e.n] = k;
                e.n += 1;
            }
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ik::subproblems::wrap_angle;
    use rand::{Rng, SeedableRng};

    /// `LineRange` excludes a direction only when neither of its angles (θ, θ + π) is within
    /// the range, and excludes every direction farther out than twice its slack.
    #[test]
    fn line_range_excludes_exactly_the_directions_outside() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(6);
        let pi = std::f64::consts::PI;
        let (mut excluded, mut kept) = (0, 0);
        for _ in 0..200_000 {
            let lo = rng.random_range(-4.0..3.0);
            let hi = lo + rng.random_range(0.0..1.2 * pi);
            let theta: f64 = rng.random_range(-pi..pi);
            let r = rng.random_range(1e-3..2.0);
            let Some(range) = LineRange::new(lo, hi) else {
                assert!(hi - lo + 2.0 * SCREEN_SLACK >= pi);
                continue;
            };
            let within = |eps: f64| [theta, theta + pi].iter().any(|&t| angle_in_range(wrap_angle(t), lo, hi, 0.0, eps).is_some());
            if range.excludes(r * theta.cos(), r * theta.sin()) {
                excluded += 1;
                assert!(!within(SCREEN_SLACK * 0.5), "excluded θ = {theta} from [{lo}, {hi}]");
            } else {
                kept += 1;
                assert!(within(2.0 * SCREEN_SLACK + 1e-8 / r), "kept θ = {theta} outside [{lo}, {hi}]");
            }
        }
        assert!(excluded > 10_000 && kept > 10_000, "{excluded} / {kept}");
    }
}
