//! Attractors of a solved reach (paper §4.2): the points where its hand path turns, found by
//! line-tracking segmentation, then validated: where the skill's straight motion between two
//! consecutive attractors is not valid, the path's middle point between them is added, until
//! every one is (or the two are neighbouring samples of the path, which was valid).

use std::sync::Arc;

use super::linefit::segment_by_lines;
use crate::math::DVec3;
use crate::skills::{validate_motion, Context, Motion, Param, Resolution, Skill, State};
use crate::validity::{Checker, Mode};

/// A manipulation skill's path sampled densely: configurations, the effector's positions
/// (the palm, world frame) and the skill's landmarks of the configurations.
#[derive(Debug, Clone)]
pub struct HandPath {
    pub q: Vec<Vec<f64>>,
    pub points: Vec<DVec3>,
    pub landmarks: Vec<Param>,
    /// The mode the motions were made in, and the time they start at.
    pub mode: Mode,
    pub t: f64,
}

impl HandPath {
    /// The path of `motions` (one after another) sampled every `spacing` metres of their
    /// length or closer; `None` if a motion fails to evaluate or the skill has no effector.
    pub fn of_motions(ctx: &Context, skill: &dyn Skill, motions: &[Arc<dyn Motion>], spacing: f64) -> Option<HandPath> {
        let frame = skill.effector_frame(ctx)?;
        let first = motions.first()?;
        let mut path = HandPath { q: Vec::new(), points: Vec::new(), landmarks: Vec::new(), mode: first.start_mode(), t: 0.0 };
        let mut q = first.start().to_vec();
        path.push(ctx, skill, frame, &q);
        for m in motions {
            let n = ((m.length() / spacing.max(1e-6)).ceil() as usize).clamp(1, 10_000);
            for k in 1..=n {
                m.eval(k as f64 / n as f64, &mut q).ok()?;
                path.push(ctx, skill, frame, &q);
            }
        }
        Some(path)
    }

    /// A path through the given configurations (each one sample).
    pub fn of_configs(ctx: &Context, skill: &dyn Skill, configs: &[Vec<f64>], mode: Mode) -> Option<HandPath> {
        let frame = skill.effector_frame(ctx)?;
        let mut path = HandPath { q: Vec::new(), points: Vec::new(), landmarks: Vec::new(), mode, t: 0.0 };
        for q in configs {
            path.push(ctx, skill, frame, q);
        }
        Some(path)
    }

    fn push(&mut self, ctx: &Context, skill: &dyn Skill, frame: usize, q: &[f64]) {
        self.points.push(ctx.humanoid.frame_pose_of(q, frame).translation);
        self.landmarks.push(skill.landmark_of(ctx, q, None));
        self.q.push(q.to_vec());
    }

    pub fn len(&self) -> usize {
        self.q.len()
    }

    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }
}

/// The attractors of `path`: the indices of its samples where the hand path stops being
/// straight within `tolerance` (m), its two ends included.
pub fn extract(path: &HandPath, tolerance: f64) -> Vec<usize> {
    segment_by_lines(&path.points, tolerance)
}

/// Whether the skill's motion from `from` (a configuration) to `to` (a landmark), in `mode`,
/// is valid at `resolution`.
pub fn segment_valid(ctx: &Context, skill: &dyn Skill, checker: &mut Checker, resolution: &Resolution, from: &[f64], mode: Mode, to: &Param) -> bool {
    let state = State { q: from.to_vec(), t: 0.0, mode };
    skill.instantiate(ctx, &state, to).is_ok_and(|m| validate_motion(m.as_ref(), checker, resolution).is_ok())
}

/// Validation (§4.2): every pair of consecutive attractors whose straight motion (the
/// skill's, from the first's configuration to the second's landmark) is not valid gets the
/// path's middle sample between them inserted, recursively; the result is sorted, with the
/// ends kept. Each pair is checked once.
pub fn validate(ctx: &Context, skill: &dyn Skill, checker: &mut Checker, resolution: &Resolution, path: &HandPath, attractors: Vec<usize>) -> Vec<usize> {
    let mut out = Vec::with_capacity(attractors.len());
    let Some(&first) = attractors.first() else { return out };
    out.push(first);
    for pair in attractors.windows(2) {
        // Depth-first over the pair's halves, so that `out` stays sorted.
        let mut stack = vec![(pair[0], pair[1])];
        while let Some((a, b)) = stack.pop() {
            if b - a <= 1 || segment_valid(ctx, skill, checker, resolution, &path.q[a], path.mode, &path.landmarks[b]) {
                out.push(b);
            } else {
                let m = (a + b) / 2;
                stack.push((m, b));
                stack.push((a, m));
            }
        }
    }
    out
}
