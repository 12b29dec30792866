//! Inverse kinematics for the four limbs (DESIGN §4, the paper's ref. [32]).
//!
//! - `arm7` / `leg7`: closed form. Three intersecting axes at the shoulder (hip), one elbow
//!   (knee), three intersecting axes at the wrist (ankle). The elbow angle follows from the
//!   shoulder–wrist distance (law of cosines, generalised to an elbow axis that misses the
//!   shoulder–wrist line); the elbow then lies on the orbit circle about that line, at the
//!   orbit (swivel) angle ψ; shoulder and wrist angles come from the two rotations left.
//! - `leg6`: closed form, no orbit choice; `arm5`: position plus the orientation the five
//!   joints allow (the forearm twist chosen to match the target's orientation best).
//! - `numeric`: damped least squares within joint limits, for limbs that are not
//!   anthropomorphic.
//!
//! Every answer is checked against the same limits validity uses (`crate::limits`).

mod chain;
mod numeric;
mod orbit;
mod spherical;
pub mod subproblems;

pub use chain::LimbChain;
pub use orbit::{feasible_orbit_intervals, search_orbit, search_orbit_skipping, OrbitInterval};

use crate::limits::LimitViolation;
use crate::math::{DVec3, Pose};
use crate::model::{Humanoid, IkKind, LimbName};

/// What the IK is asked to reach, in the limb's base frame (see `Humanoid::limb_target`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IkTarget {
    /// Position and orientation of the end-effector frame.
    Pose(Pose),
    /// Position only; the wrist keeps its current (seed) angles.
    Position(DVec3),
    /// Position only, and if it is out of reach, the closest reachable point on the line from
    /// the shoulder (hip) towards it; the result reports how far it fell short.
    Aim(DVec3),
}

/// How the orbit angle ψ is chosen for 7-DOF limbs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OrbitChoice {
    /// Exactly this ψ (radians).
    Fixed(f64),
    /// The paper's search: start at `preferred`, then alternate sides at offsets growing by
    /// `step` (+step, −step, +2·step, ... up to ±π); the first ψ within limits (and accepted
    /// by the callback, if any) wins. [`search_orbit`] is the schedule, and says why the
    /// increment is constant.
    Search { preferred: f64, step: f64 },
    /// The feasible-ψ intervals of all limits, intersected; the feasible ψ nearest
    /// `preferred`. An empty intersection is an exact "no solution within limits".
    Intervals { preferred: f64 },
}

/// Why the IK gave no answer.
#[derive(Debug, Clone, PartialEq)]
pub enum IkFailure {
    /// The target is `by` metres beyond the limb's reach (negative: too close to the base).
    OutOfReach { by: f64 },
    /// Every candidate breaks a limit; the one reported is the closest candidate's.
    Limit(LimitViolation),
    /// No orbit angle satisfies all limits (exact for `Intervals`; for `Search`, none of the
    /// angles tried).
    NoFeasibleOrbit,
    /// The numerical solver stopped after `iterations` with `error` left (m + rad).
    DidNotConverge { iterations: usize, error: f64 },
    /// The limb's IK kind cannot take this target (e.g. a full pose for a 5-DOF arm that
    /// cannot reach that orientation: `error` radians away).
    Unsupported(&'static str),
}

impl std::fmt::Display for IkFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            IkFailure::OutOfReach { by } if *by >= 0.0 => write!(f, "out of reach by {by:.4} m"),
            IkFailure::OutOfReach { by } => write!(f, "too close to the limb's base by {:.4} m", -by),
            IkFailure::Limit(v) => write!(f, "the nearest candidate breaks a limit: {v}"),
            IkFailure::NoFeasibleOrbit => write!(f, "no orbit angle satisfies the joint limits"),
            IkFailure::DidNotConverge { iterations, error } => {
                write!(f, "did not converge in {iterations} iterations (error {error:.2e})")
            }
            IkFailure::Unsupported(m) => write!(f, "unsupported: {m}"),
        }
    }
}

impl IkFailure {
    /// The sentence users read: as `Display`, with a hinge named (its violation holds only
    /// the joint's index).
    pub fn describe(&self, h: &Humanoid) -> String {
        match self {
            IkFailure::Limit(v) => format!("the nearest candidate breaks a limit: {}", v.describe(h)),
            other => other.to_string(),
        }
    }
}

/// A solution: joint values are written into the caller's configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// The orbit angle used (7-DOF limbs), radians.
    pub psi: Option<f64>,
    /// For `Aim` targets: how far the reached point is from the requested one (m).
    pub shortfall: f64,
    /// Numerical solver only: iterations used.
    pub iterations: usize,
}

pub type IkResult = Result<IkSolution, IkFailure>;

/// IK for every limb of one model, precomputed once.
#[derive(Debug, Clone)]
pub struct BodyIk {
    pub chains: [LimbChain; 4],
}

impl BodyIk {
    pub fn new(h: &Humanoid) -> crate::Result<BodyIk> {
        let chains = LimbName::ALL.map(|l| LimbChain::new(h, l));
        let [a, b, c, d] = chains;
        Ok(BodyIk { chains: [a?, b?, c?, d?] })
    }

    pub fn chain(&self, limb: LimbName) -> &LimbChain {
        &self.chains[limb as usize]
    }

    /// The orbit angle ψ of the limb in configuration `q` (7- and 5-DOF analytic limbs): pass
    /// it as the preferred ψ of the next solve to keep an interpolated motion continuous.
    pub fn orbit_angle(&self, limb: LimbName, q: &[f64]) -> Option<f64> {
        self.orbit_angle_for(limb, q, false)
    }

    /// [`BodyIk::orbit_angle`] about the line that position-only targets use (shoulder to end
    /// point, wrist as it is in `q`) when `position_only`.
    pub fn orbit_angle_for(&self, limb: LimbName, q: &[f64], position_only: bool) -> Option<f64> {
        let chain = self.chain(limb);
        let s = chain.spherical.as_ref()?;
        if !matches!(chain.kind, crate::model::IkKind::Arm7 | crate::model::IkKind::Leg7 | crate::model::IkKind::Arm5) {
            return None;
        }
        let mut vals = [0.0; 16];
        chain.read(q, &mut vals[..chain.dof()]);
        let position_only = position_only || chain.kind == crate::model::IkKind::Arm5;
        Some(s.orbit_angle_of(chain, &vals[..chain.dof()], position_only))
    }

    /// Solves `limb` for each target from the same seed configuration: per target, the limb's
    /// joint values (appended to `joints`, the limb's count each; the seed's where the solve
    /// failed) and the outcome.
    pub fn solve_batch(&self, h: &Humanoid, limb: LimbName, targets: &[IkTarget], orbit: OrbitChoice, seed: &[f64], joints: &mut Vec<f64>) -> Vec<IkResult> {
        let mut q = seed.to_vec();
        let limb_joints = &h.limb(limb).joints;
        targets
            .iter()
            .map(|t| {
                q.copy_from_slice(seed);
                let r = self.solve(h, limb, t, orbit, &mut q);
                joints.extend(limb_joints.iter().map(|&j| q[crate::model::ROOT_NQ + j]));
                r
            })
            .collect()
    }

    /// Solves `limb` for `target`, writing the limb's joints into `q` (whose current values
    /// are the seed: branches nearest to them are preferred). The rest of `q` is untouched.
    pub fn solve(&self, h: &Humanoid, limb: LimbName, target: &IkTarget, orbit: OrbitChoice, q: &mut [f64]) -> IkResult {
        self.chain(limb).solve(h, target, orbit, q, &mut |_: &[f64]| true)
    }
}

impl LimbChain {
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
            _ => numeric::solve(self, h, target, q, accept),
        }
    }

}

/// A test case for the closed forms: a configuration of `limb` with each of its joints drawn
/// by `draw` (the rest of the body standing), and the full-pose target its FK gives.
#[cfg(test)]
pub(crate) fn fk_pose_case(h: &Humanoid, limb: LimbName, mut draw: impl FnMut(&crate::model::Joint) -> f64) -> (Vec<f64>, IkTarget) {
    let mut q = h.standing.clone();
    for &j in &h.limb(limb).joints {
        q[crate::model::ROOT_NQ + j] = draw(&h.joints[j]);
    }
    let target = IkTarget::Pose(h.limb_target(&h.fk(&q), limb));
    (q, target)
}
