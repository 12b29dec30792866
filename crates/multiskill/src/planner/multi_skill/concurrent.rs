//! Beyond the paper (§3.2 names it as the extension): start the reach while the last
//! mobility motion still runs. The two move different joints (a reach moves one arm relative
//! to the chest; balance and step move the root and the legs), so the overlap is their
//! composition in joint space: the mobility motion's configuration with the reach's arm
//! joints written in. The composite is validated like any motion before it replaces the two.

use std::sync::Arc;

use crate::skills::{Motion, MotionBase, SkillFailure};
use crate::validity::Mode;

/// Largest configuration the composite evaluates on the stack.
const MAX_NQ: usize = 160;

/// `first` from t = 0; `second` from t = `lead`, its moving joints overriding `first`'s.
pub struct ConcurrentMotion {
    base: MotionBase,
    first: Arc<dyn Motion>,
    second: Arc<dyn Motion>,
    lead: f64,
    /// Indices into q that `second` moves.
    moved: Vec<usize>,
}

impl ConcurrentMotion {
    /// The composite of `first` and `second`, with `second` starting when `first` is at
    /// phase `overlap_from` ∈ (0, 1). `None` if they move common joints or q is too long.
    pub fn new(first: Arc<dyn Motion>, second: Arc<dyn Motion>, overlap_from: f64) -> Option<ConcurrentMotion> {
        let (fb, sb) = (first.base(), second.base());
        if fb.start.len() > MAX_NQ || !(0.0..1.0).contains(&overlap_from) {
            return None;
        }
        let moved_by = |b: &MotionBase| -> Vec<usize> { (0..b.start.len()).filter(|&i| b.start[i] != b.end[i]).collect() };
        let moved = moved_by(sb);
        let first_moved = moved_by(fb);
        if moved.iter().any(|i| first_moved.contains(i) || *i < crate::model::ROOT_NQ) {
            return None;
        }
        let lead = fb.duration * overlap_from;
        let duration = fb.duration.max(lead + sb.duration);
        let base = MotionBase {
            skill: format!("{}+{}", fb.skill, sb.skill),
            param: sb.param.clone(),
            start: fb.start.clone(),
            end: sb.end.clone(),
            start_mode: fb.start_mode,
            end_mode: sb.end_mode,
            duration,
            length: fb.length + sb.length,
            humanoid: fb.humanoid.clone(),
            ik: fb.ik.clone(),
        };
        Some(ConcurrentMotion { base, first, second, lead, moved })
    }

    /// How much shorter the composite is than the two in sequence, s.
    pub fn saving(&self) -> f64 {
        self.first.duration() + self.second.duration() - self.base.duration
    }
}

impl Motion for ConcurrentMotion {
    fn base(&self) -> &MotionBase {
        &self.base
    }
    fn eval_inside(&self, s: f64, q: &mut [f64]) -> Result<(), SkillFailure> {
        let t = s * self.base.duration;
        self.first.eval((t / self.first.duration()).min(1.0), q)?;
        if t > self.lead {
            let mut buf = [0.0f64; MAX_NQ];
            let b = &mut buf[..q.len()];
            self.second.eval(((t - self.lead) / self.second.duration()).min(1.0), b)?;
            for &i in &self.moved {
                q[i] = b[i];
            }
        }
        Ok(())
    }
    fn tracked_frames(&self, out: &mut [usize; 4]) -> usize {
        let mut a = [0usize; 4];
        let mut b = [0usize; 4];
        let na = self.first.tracked_frames(&mut a);
        let nb = self.second.tracked_frames(&mut b);
        let mut n = 0;
        for &f in a[..na].iter().chain(b[..nb].iter()) {
            if n < 4 && !out[..n].contains(&f) {
                out[n] = f;
                n += 1;
            }
        }
        n
    }
    /// While the mobility motion runs, support follows it (from the configuration); after,
    /// the reach's mode.
    fn check_mode(&self, s: f64) -> Option<Mode> {
        let t = s * self.base.duration;
        if t < self.first.duration() {
            self.first.check_mode((t / self.first.duration()).min(1.0)).or(None)
        } else {
            self.second.check_mode(((t - self.lead) / self.second.duration()).min(1.0))
        }
    }
}
