//! Arms in (issue 16, docs/walking.md): the posture a body takes to pass where its arms,
//! as it stands, do not fit — the hands brought in front of the belly, the elbows in — and
//! the motion into it and back out. Part of the walk: a walk whose way is closed to the
//! standing body's cylinder but open to this posture's brings the arms in first, walks with
//! them in (the step and balance motions keep the arms' joints as they are), and lets them
//! out again at the end where they fit.
//!
//! The posture is the model's own, found once per model: of the hand points in front of
//! the trunk (a grid in the standing stance's frame, scaled by the arm's length and the
//! shoulders' and hips' places) and the elbow orbits the arm IK takes there, the valid one
//! (limits, self-collision, balance) whose arm stays nearest the vertical through the feet;
//! both arms together must be valid too. No model or scene is named.

use std::sync::{Arc, Mutex, Weak};

use super::{minimum_jerk, seed_blend, Context, Motion, MotionBase, Param, SkillFailure, State};
use crate::footsteps::BodyFootprint;
use crate::ik::{BodyIk, IkTarget, OrbitChoice};
use crate::math::{DVec2, DVec3};
use crate::model::{Humanoid, LimbName, ROOT_NQ};
use crate::validity::Mode;

/// The postures made in this process, per model (models dropped since are forgotten).
type Entry = (Weak<Humanoid>, Option<Arc<ArmsIn>>);
static ARMS_IN: std::sync::OnceLock<Mutex<Vec<Entry>>> = std::sync::OnceLock::new();

/// A model's arms-in posture: the standing configuration with both arms brought in.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmsIn {
    /// The standing configuration with the arms in (root and legs as standing).
    pub q: Vec<f64>,
    /// The radius of the vertical cylinder that holds the body so (as
    /// [`BodyFootprint::radius`] of the standing body), m.
    pub radius: f64,
    /// The standing body's, for comparison, m.
    pub standing_radius: f64,
}

/// The arms-in posture only counts when it narrows the body's cylinder by at least this
/// fraction of its standing radius: less is not worth the motion (a passage that narrow
/// is one the grid's cells already decide).
const LEAST_GAIN: f64 = 0.05;

/// Hand points tried, in the standing stance's frame: ahead of the shoulder by these
/// fractions of the arm's length ...
const AHEAD: [f64; 7] = [0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5];
/// ... this fraction of the way from the mid-plane out to the shoulder ...
const ACROSS: [f64; 6] = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0];
/// ... and this fraction of the way up from the hips to the shoulder (above the thighs,
/// which a step swings forward).
const UP: [f64; 5] = [0.2, 0.3, 0.4, 0.5, 0.6];
/// Elbow orbits tried at each point: this many, evenly over the circle.
const ORBITS: usize = 24;
/// Candidates per arm kept for the pairing of both arms.
const KEPT: usize = 12;

impl ArmsIn {
    /// The model's arms-in posture (see the module), `None` when no valid posture narrows
    /// its cylinder by [`LEAST_GAIN`] (arms that already hang within the trunk's).
    pub fn of(h: &Humanoid, ik: &BodyIk) -> Option<ArmsIn> {
        let stand = &h.standing;
        let poses = h.fk(stand);
        let feet = [LimbName::LeftLeg, LimbName::RightLeg].map(|l| h.frame_pose(&poses, h.limb(l).end_frame).translation);
        let axis = 0.5 * (feet[0] + feet[1]).truncate();
        // The stance's frame: its heading the root's.
        let forward = (Humanoid::root_pose(stand).rotation * DVec3::X).truncate().normalize_or(DVec2::X);
        let left = forward.perp();
        let hip_z = 0.5 * [LimbName::LeftLeg, LimbName::RightLeg].iter().map(|&l| h.frame_pose(&poses, h.limb(l).base_frame).translation.z).sum::<f64>();
        let standing_radius = BodyFootprint::radius_at(h, stand, |_| true);
        // Each posture alone (limits, self-collision, balance), in no scene.
        let empty = crate::scene::Scene::empty();
        let mut checker = crate::validity::Checker::new(h, &empty);
        let mut per_arm: Vec<Vec<(f64, Vec<f64>)>> = Vec::new();
        for arm in [LimbName::LeftArm, LimbName::RightArm] {
            let chain = ik.chain(arm);
            let limb = h.limb(arm);
            let t_w_base = h.frame_pose(&poses, limb.base_frame);
            let (shoulder, reach) = chain.centre_in_world(&t_w_base);
            let moved = crate::validity::bodies_moved_by(h, arm);
            let out = (shoulder.truncate() - axis).dot(left);
            let mut found: Vec<(f64, Vec<f64>)> = Vec::new();
            for &a in &AHEAD {
                for &c in &ACROSS {
                    for &u in &UP {
                        let flat = axis + forward * ((shoulder.truncate() - axis).dot(forward) + a * reach) + left * (c * out);
                        let p = flat.extend(hip_z + u * (shoulder.z - hip_z));
                        let target = IkTarget::Position(t_w_base.inverse().transform_point(p));
                        for k in 0..ORBITS {
                            let psi = -std::f64::consts::PI + 2.0 * std::f64::consts::PI * k as f64 / ORBITS as f64;
                            let mut q = stand.clone();
                            if ik.solve(h, arm, &target, OrbitChoice::Fixed(psi), &mut q).is_err() {
                                continue;
                            }
                            let r = BodyFootprint::radius_at(h, &q, |b| moved[b]);
                            // Of postures as narrow (within a millimetre), the nearest the standing one.
                            let travel: f64 = limb.joints.iter().map(|&j| (q[ROOT_NQ + j] - stand[ROOT_NQ + j]).abs()).sum();
                            found.push((r + 1e-4 * travel, q));
                        }
                    }
                }
            }
            // The narrowest first; checked (limits, self-collision, balance) only until
            // enough are valid.
            found.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut kept = Vec::with_capacity(KEPT);
            for c in found {
                if kept.len() == KEPT {
                    break;
                }
                if checker.check(&c.1).is_ok() {
                    kept.push(c);
                }
            }
            per_arm.push(kept);
        }
        // Both arms in together: the narrowest valid pair.
        let mut best: Option<(f64, Vec<f64>)> = None;
        for (_, l) in &per_arm[0] {
            for (_, r) in &per_arm[1] {
                let mut q = l.clone();
                copy_arm(h, LimbName::RightArm, r, &mut q);
                if checker.check(&q).is_err() {
                    continue;
                }
                let radius = BodyFootprint::radius_at(h, &q, |_| true);
                if best.as_ref().is_none_or(|b| radius < b.0 - 1e-6) {
                    best = Some((radius, q));
                }
            }
        }
        let (radius, q) = best?;
        (radius <= (1.0 - LEAST_GAIN) * standing_radius).then_some(ArmsIn { q, radius, standing_radius })
    }

    /// [`ArmsIn::of`], remembered per model for the process (a few hundred IK solutions and
    /// checks; the model is immutable).
    pub fn cached(h: &Arc<Humanoid>, ik: &BodyIk) -> Option<Arc<ArmsIn>> {
        let cache = ARMS_IN.get_or_init(|| Mutex::new(Vec::new()));
        if let Some(e) = cache.lock().unwrap_or_else(|e| e.into_inner()).iter().find(|e| e.0.upgrade().is_some_and(|m| Arc::ptr_eq(&m, h))) {
            return e.1.clone();
        }
        let found = ArmsIn::of(h, ik).map(Arc::new);
        let mut guard = cache.lock().unwrap_or_else(|e| e.into_inner());
        guard.retain(|e| e.0.strong_count() > 0);
        if guard.len() >= 8 {
            guard.remove(0);
        }
        guard.push((Arc::downgrade(h), found.clone()));
        found
    }

    /// The model's posture if [`ArmsIn::cached`] made it in this process (nothing is made
    /// here: a configuration whose arms are in came from a posture made so).
    pub fn known(h: &Arc<Humanoid>) -> Option<Arc<ArmsIn>> {
        let cache = ARMS_IN.get()?;
        let guard = cache.lock().unwrap_or_else(|e| e.into_inner());
        guard.iter().find(|e| e.0.upgrade().is_some_and(|m| Arc::ptr_eq(&m, h))).and_then(|e| e.1.clone())
    }

    /// Whether the arms of `q` are this posture's (every arm joint within 1e-9 rad).
    pub fn holds(&self, h: &Humanoid, q: &[f64]) -> bool {
        [LimbName::LeftArm, LimbName::RightArm].iter().all(|&a| h.limb(a).joints.iter().all(|&j| (q[ROOT_NQ + j] - self.q[ROOT_NQ + j]).abs() < 1e-9))
    }
}

/// `arm`'s joints from `from` into `to`.
fn copy_arm(h: &Humanoid, arm: LimbName, from: &[f64], to: &mut [f64]) {
    for &j in &h.limb(arm).joints {
        to[ROOT_NQ + j] = from[ROOT_NQ + j];
    }
}

/// Both arms from where they are in `state` to `arms` (a configuration whose arm joints are
/// wanted; the rest of the body stays as in `state`), on a minimum-jerk profile at the reach
/// skill's hand speed. The body stands still: the mode is the state's.
pub fn arms_motion(ctx: &Context, state: &State, arms: &[f64], label: &str) -> Result<Box<dyn Motion>, SkillFailure> {
    let h = &*ctx.humanoid;
    let mut end = state.q.clone();
    for arm in [LimbName::LeftArm, LimbName::RightArm] {
        copy_arm(h, arm, arms, &mut end);
    }
    // The hands' travel along the blend (eight chords), the longer of the two.
    let hands = [LimbName::LeftArm, LimbName::RightArm].map(|a| h.limb(a).end_frame);
    let mut q = state.q.clone();
    let mut last: [DVec3; 2] = hands.map(|f| h.frame_pose_of(&state.q, f).translation);
    let mut travel = [0.0f64; 2];
    for k in 1..=8 {
        let t = minimum_jerk(k as f64 / 8.0);
        for arm in [LimbName::LeftArm, LimbName::RightArm] {
            seed_blend(h, arm, &state.q, &end, t, &mut q);
        }
        for (i, &f) in hands.iter().enumerate() {
            let p = h.frame_pose_of(&q, f).translation;
            travel[i] += (p - last[i]).length();
            last[i] = p;
        }
    }
    let length = travel[0].max(travel[1]);
    let settings = super::ReachSettings::default();
    let reach = ctx.ik.chain(LimbName::LeftArm).length().min(ctx.ik.chain(LimbName::RightArm).length());
    let duration = (length / (settings.hand_speed * reach)).max(settings.min_duration);
    let base = MotionBase::from_state(ctx, label.into(), Param::new(&[]), state, end, state.mode, duration, length);
    Ok(Box::new(ArmsMotion { base, hands }))
}

/// Both arms' joints blended from start to end; nothing else moves.
pub struct ArmsMotion {
    base: MotionBase,
    hands: [usize; 2],
}

impl Motion for ArmsMotion {
    fn base(&self) -> &MotionBase {
        &self.base
    }
    fn eval_inside(&self, s: f64, q: &mut [f64]) -> Result<(), SkillFailure> {
        let t = minimum_jerk(s);
        for arm in [LimbName::LeftArm, LimbName::RightArm] {
            seed_blend(&self.base.humanoid, arm, &self.base.start, &self.base.end, t, q);
        }
        Ok(())
    }
    fn tracked_frames(&self, out: &mut [usize; 4]) -> usize {
        out[0] = self.hands[0];
        out[1] = self.hands[1];
        2
    }
    fn check_mode(&self, _s: f64) -> Option<Mode> {
        Some(self.base.start_mode)
    }
}
