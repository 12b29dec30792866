//! A limb as an IK chain: its joints' fixed geometry, precomputed once, and the dispatch to
//! the solver of its kind.

use super::spherical::Spherical7;
use super::subproblems::angle_in_range;
use super::{IkFailure, IkResult, IkSolution, IkTarget, OrbitChoice};
use crate::error::{Error, Result};
use crate::limits::{check_ball, LimitViolation, LIMIT_EPS};
use crate::math::{DVec3, Pose};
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
        let mut chain = LimbChain { limb, kind: l.ik, joints, origins, axes, lower, upper, t_b_base, t_last_end, spherical: None };
        chain.spherical = match l.ik {
            IkKind::Arm7 | IkKind::Leg7 | IkKind::Leg6 | IkKind::Arm5 => Some(Spherical7::new(h, &chain).map_err(|m| Error::Model {
                model: h.name.clone(),
                message: format!("limbs.{}: ik \"{}\": {m}; use ik = \"numeric\" for this limb", limb.as_str(), l.ik.as_str()),
            })?),
            IkKind::Numeric => None,
        };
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
        self.spherical_summary().unwrap_or_else(|| {
            let segments: f64 = self.origins.iter().skip(1).map(|o| o.translation.length()).sum();
            (self.origins.first().map_or(DVec3::ZERO, |o| o.translation), segments + self.t_last_end.translation.length())
        })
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

    /// Solves for `target` (in the limb's base frame), writing the limb's joints into `q`,
    /// whose current limb values are the seed. `accept` may veto a candidate (e.g. a collision
    /// test); it sees the full configuration with the candidate written in.
    pub fn solve(
        &self,
        h: &Humanoid,
        target: &IkTarget,
        orbit: OrbitChoice,
        q: &mut [f64],
        accept: &mut dyn FnMut(&[f64]) -> bool,
    ) -> IkResult {
        match (&self.spherical, self.kind) {
            (Some(s), IkKind::Arm7 | IkKind::Leg7) => s.solve7(self, h, target, orbit, q, accept),
            (Some(s), IkKind::Leg6) => s.solve6(self, h, target, q, accept),
            (Some(s), IkKind::Arm5) => s.solve5(self, h, target, orbit, q, accept),
            _ => super::numeric::solve(self, h, target, q, accept),
        }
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
