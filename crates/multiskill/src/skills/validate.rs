//! Motion validation (DESIGN §6): a motion is valid when its samples are, at a resolution
//! bounded in end-effector travel and in joint change. The step adapts: each one is sized
//! from the last one's rate of change to just within the bounds, and one that goes over a
//! bound is retried shorter, so the bounds hold between every pair of consecutive samples.
//! Allocation happens once per call (two configurations), none per sample.

use super::{Motion, SkillFailure};
use crate::math::Pose;
use crate::model::ROOT_NQ;
use crate::validity::{Checker, Reason};

/// The sampling resolution of motion checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolution {
    /// Largest travel of a tracked end effector (or the root) between samples, metres.
    pub max_travel: f64,
    /// Largest change of any joint between samples, radians.
    pub max_joint: f64,
}

impl Default for Resolution {
    /// 1 cm and 1° (DESIGN §6).
    fn default() -> Self {
        Resolution { max_travel: 0.01, max_joint: 1f64.to_radians() }
    }
}

/// Why a motion is not valid, and where.
#[derive(Debug, Clone, PartialEq)]
pub enum MotionFailure {
    /// The configuration at `s` is not valid.
    Invalid { s: f64, reason: Reason },
    /// The skill could not produce the configuration at `s` (IK failed).
    Skill { s: f64, failure: SkillFailure },
    /// Between `s` and a step of 1e-6 later, joint `joint` jumps by `jump` radians: the
    /// motion is not continuous there (an IK branch switch).
    Discontinuous { s: f64, joint: usize, jump: f64 },
    /// The check was stopped at `s` (a time limit, a cancel): the motion is neither valid nor
    /// invalid.
    Interrupted { s: f64 },
}

impl MotionFailure {
    pub fn s(&self) -> f64 {
        match self {
            MotionFailure::Invalid { s, .. }
            | MotionFailure::Skill { s, .. }
            | MotionFailure::Discontinuous { s, .. }
            | MotionFailure::Interrupted { s } => *s,
        }
    }
}

impl MotionFailure {
    /// The sentence users read: `Display` with joints named.
    pub fn describe(&self, h: &crate::model::Humanoid) -> String {
        match self {
            MotionFailure::Skill { failure: failure @ SkillFailure::Ik { .. }, .. } => failure.describe(h),
            MotionFailure::Skill { s, failure } => format!("at s = {s:.4}: {}", failure.describe(h)),
            MotionFailure::Discontinuous { s, joint, jump } => format!(
                "discontinuous at s = {s:.4}: joint \"{}\" jumps by {:.2}° (an IK branch switch)",
                h.joints[*joint].name,
                jump.to_degrees()
            ),
            other => other.to_string(),
        }
    }
}

impl std::fmt::Display for MotionFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MotionFailure::Invalid { s, reason } => write!(f, "invalid at s = {s:.4}: {reason}"),
            // An IK failure says where already.
            MotionFailure::Skill { failure: failure @ SkillFailure::Ik { .. }, .. } => write!(f, "{failure}"),
            MotionFailure::Skill { s, failure } => write!(f, "at s = {s:.4}: {failure}"),
            MotionFailure::Discontinuous { s, joint, jump } => {
                write!(f, "discontinuous at s = {s:.4}: joint {joint} jumps by {jump:.3} rad")
            }
            MotionFailure::Interrupted { s } => write!(f, "check interrupted at s = {s:.4} (time limit or cancel)"),
        }
    }
}

/// The outcome of a valid check: how many samples were checked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionCheck {
    pub samples: usize,
}

const MIN_STEP: f64 = 1e-6;
/// The fraction of the bounds a step aims at (the rate of change varies along a motion).
const STEP_AIM: f64 = 0.9;
/// Bisection screening: levels (1 sample, then 2, then 4), at most one screening sample per
/// this many resolution steps of the first estimate.
const SCREEN_LEVELS: u32 = 3;
const SCREEN_SPACING: f64 = 8.0;

/// Validity of `q`, `motion`'s configuration at phase `s`: in the motion's check mode, and
/// with its balance point (the checker's own balance test again after).
pub fn check_sample(checker: &mut Checker, motion: &dyn Motion, q: &[f64], s: f64) -> Result<(), crate::validity::Reason> {
    check_sample_with(checker, motion, s, |c| c.check_in_mode_opt(q, motion.check_mode(s)))
}

/// `check` run with `motion`'s balance point at `s` set on the checker, and cleared after.
fn check_sample_with(checker: &mut Checker, motion: &dyn Motion, s: f64, check: impl FnOnce(&mut Checker) -> Result<(), crate::validity::Reason>) -> Result<(), crate::validity::Reason> {
    checker.set_balance_point(motion.balance_point(s));
    let r = check(checker);
    checker.set_balance_point(None);
    r
}

/// Checks `motion` at the resolution `res`; the first failure, or the number of samples.
pub fn validate_motion(motion: &dyn Motion, checker: &mut Checker, res: &Resolution) -> Result<MotionCheck, MotionFailure> {
    validate_motion_skipping(motion, checker, res, &[])
}

/// [`validate_motion`], where the samples at the phases in `checked` (1 and the screening
/// phases 1/2, 1/4, 3/4, ...) are known valid, checked by the caller with this checker's
/// settings in the motion's check mode: they are not checked again. The start is always
/// checked; other phases in `checked` are ignored (the march's samples are not on a grid).
/// A skipped end still counts in [`MotionCheck::samples`].
pub fn validate_motion_skipping(motion: &dyn Motion, checker: &mut Checker, res: &Resolution, checked: &[f64]) -> Result<MotionCheck, MotionFailure> {
    validate_motion_until(motion, checker, res, checked, &|| false)
}

/// [`validate_motion_skipping`] that asks `interrupted` before each sample and gives up with
/// [`MotionFailure::Interrupted`] when it says so: a motion's check can take seconds in a
/// scene of many obstacles, and the planner's time limit covers it (issue #19).
pub fn validate_motion_until(
    motion: &dyn Motion,
    checker: &mut Checker,
    res: &Resolution,
    checked: &[f64],
    interrupted: &dyn Fn() -> bool,
) -> Result<MotionCheck, MotionFailure> {
    let known = |s: f64| checked.contains(&s);
    let h = checker.humanoid();
    let nq = h.nq();
    let mut frames = [0usize; 4];
    let nf = motion.tracked_frames(&mut frames);
    let mut q_prev = motion.start().to_vec();
    let mut q = vec![0.0; nq];
    let mut poses = vec![Pose::IDENTITY; h.bodies.len()];
    let mut p_prev = [crate::math::DVec3::ZERO; 5];
    let mut p = [crate::math::DVec3::ZERO; 5];
    let track = |q: &[f64], out: &mut [crate::math::DVec3; 5], poses: &mut [Pose]| {
        h.fk_into(q, poses);
        positions(h, poses, &frames[..nf], out);
    };
    track(&q_prev, &mut p_prev, &mut poses);
    check_sample(checker, motion, &q_prev, 0.0).map_err(|reason| MotionFailure::Invalid { s: 0.0, reason })?;
    let mut samples = 1usize;
    // A motion that moves one limb only: once the start is valid, a sample that differs from
    // it only in that limb's joints (verified here) needs only what they move re-tested.
    let limb = motion.moving_limb().filter(|_| motion.check_mode(0.0).is_some());
    let mut fixed = vec![true; if limb.is_some() { nq } else { 0 }];
    if let Some(l) = limb {
        for &j in &h.limb(l).joints {
            fixed[ROOT_NQ + j] = false;
        }
    }
    let start = motion.start();
    let check = |checker: &mut Checker, q: &[f64], s: f64| match limb {
        Some(l) if motion.check_mode(s) == motion.check_mode(0.0) && (0..nq).all(|k| !fixed[k] || q[k] == start[k]) => {
            check_sample_with(checker, motion, s, |c| c.check_moving_limb(q, motion.check_mode(s), l))
        }
        _ => check_sample(checker, motion, q, s),
    };

    // First step from the end points' difference; refined where the motion is faster.
    motion.eval(1.0, &mut q).map_err(|failure| MotionFailure::Skill { s: 1.0, failure })?;
    // The end first: a motion that ends invalid (the common failure of sampled motions) is
    // rejected after one check instead of a march.
    if !known(1.0) {
        check(checker, &q, 1.0).map_err(|reason| MotionFailure::Invalid { s: 1.0, reason })?;
    }
    track(&q, &mut p, &mut poses);
    let (travel, joint, _) = change(&q_prev, &q, &p_prev, &p, nf);
    let n0 = (travel / res.max_travel).max(joint / res.max_joint).ceil().max(1.0);
    // Screen: a few samples spread over the motion in bisection order (1/2, 1/4, 3/4, ...),
    // so that a motion that collides somewhere is rejected after a few checks instead of a
    // march up to the collision; the march below then checks at the full resolution.
    let levels = ((n0 / SCREEN_SPACING).log2().floor().max(0.0) as u32).min(SCREEN_LEVELS);
    for l in 1..=levels {
        let den = (1u32 << l) as f64;
        for k in 0..1u32 << (l - 1) {
            let s = (2 * k + 1) as f64 / den;
            if known(s) {
                continue;
            }
            if interrupted() {
                return Err(MotionFailure::Interrupted { s });
            }
            motion.eval(s, &mut q).map_err(|failure| MotionFailure::Skill { s, failure })?;
            check(checker, &q, s).map_err(|reason| MotionFailure::Invalid { s, reason })?;
        }
    }
    let mut ds = 1.0 / n0;
    let mut s_prev = 0.0f64;
    while s_prev < 1.0 {
        let s = (s_prev + ds).min(1.0);
        if interrupted() {
            return Err(MotionFailure::Interrupted { s: s_prev });
        }
        motion.eval(s, &mut q).map_err(|failure| MotionFailure::Skill { s, failure })?;
        let (joint, which) = joint_change(&q_prev, &q);
        // A step over a bound is retried shorter: scaled to where the bound would just hold
        // if the motion were uniform over the step, at most half, at least a tenth.
        let refine = |ds: &mut f64, over: f64| -> bool {
            if s - s_prev <= MIN_STEP {
                return false;
            }
            *ds = (s - s_prev) * (STEP_AIM / over).clamp(0.1, 0.5);
            true
        };
        let joint_ratio = joint / res.max_joint;
        if joint > res.max_joint * (1.0 + 1e-9) {
            if refine(&mut ds, joint_ratio) {
                continue;
            }
            return Err(MotionFailure::Discontinuous { s: s_prev, joint: which, jump: joint });
        }
        // Check first (it computes the kinematics the travel bound needs); the end was
        // checked already.
        let checked = if s >= 1.0 { Ok(()) } else { check(checker, &q, s) };
        match &checked {
            Ok(()) if s < 1.0 => positions(h, &checker.workspace().body_poses, &frames[..nf], &mut p),
            _ => track(&q, &mut p, &mut poses),
        }
        let travel = (0..=nf).map(|k| p_prev[k].distance(p[k])).fold(0.0, f64::max);
        let travel_ratio = travel / res.max_travel;
        if travel > res.max_travel * (1.0 + 1e-9) {
            if refine(&mut ds, travel_ratio) {
                continue;
            }
            if checked.is_ok() {
                return Err(MotionFailure::Discontinuous { s: s_prev, joint: which, jump: joint });
            }
        }
        checked.map_err(|reason| MotionFailure::Invalid { s, reason })?;
        samples += 1;
        let s_prev_old = s_prev;
        s_prev = s;
        std::mem::swap(&mut q_prev, &mut q);
        p_prev = p;
        // The next step from this one's rate of change (at most twice as long, and no
        // longer than the first estimate): close to the bounds without going over them.
        let used = s - s_prev_old;
        let ratio = joint_ratio.max(travel_ratio);
        ds = (used * if ratio > 0.0 { (STEP_AIM / ratio).min(2.0) } else { 2.0 }).min(1.0 / n0);
    }
    Ok(MotionCheck { samples })
}

/// Tracked frame positions and the root position from body poses.
#[inline]
fn positions(h: &crate::model::Humanoid, poses: &[Pose], frames: &[usize], out: &mut [crate::math::DVec3; 5]) {
    for (k, &f) in frames.iter().enumerate() {
        out[k] = h.frame_pose(poses, f).translation;
    }
    out[frames.len()] = poses[0].translation;
}

/// Largest joint change and its joint index.
#[inline]
fn joint_change(a: &[f64], b: &[f64]) -> (f64, usize) {
    let mut joint = 0.0f64;
    let mut which = 0;
    for k in ROOT_NQ..a.len() {
        let d = (a[k] - b[k]).abs();
        if d > joint {
            joint = d;
            which = k - ROOT_NQ;
        }
    }
    (joint, which)
}

/// Largest tracked-point travel, largest joint change, and the joint index of the latter.
fn change(a: &[f64], b: &[f64], pa: &[crate::math::DVec3; 5], pb: &[crate::math::DVec3; 5], nf: usize) -> (f64, f64, usize) {
    let travel = (0..=nf).map(|k| pa[k].distance(pb[k])).fold(0.0, f64::max);
    let (joint, which) = joint_change(a, b);
    (travel, joint, which)
}
