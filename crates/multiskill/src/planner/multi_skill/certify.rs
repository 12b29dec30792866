//! Certification of a solution: an independent re-check of every motion at the final
//! resolution, and of the hand's final pose against the goal.

use std::sync::Arc;

use super::Search;
use crate::skills::{validate_motion, Motion};

impl Search<'_> {
    /// `Ok` when every motion of `chain` is valid at the final resolution (those in `fine`
    /// were checked there already) and the effector of skill `k` ends on the goal; else the
    /// index of the first motion that fails (the last one for a goal missed). Motions from
    /// `reach_from` on are manipulation motions, checked with the goal's constraints too.
    pub(super) fn certify(&mut self, chain: &[Arc<dyn Motion>], reach_from: usize, fine: &[*const ()], k: usize) -> Result<(), usize> {
        let res = &self.settings.final_resolution;
        for (i, m) in chain.iter().enumerate() {
            if fine.contains(&(Arc::as_ptr(m) as *const ())) {
                continue;
            }
            let checker = if i >= reach_from { self.manipulation_checker() } else { &mut self.checker };
            if validate_motion(m.as_ref(), checker, res).is_err() {
                return Err(i);
            }
        }
        let (ctx, skill) = (&self.problem.ctx, self.problem.skills[k].as_ref());
        let last = chain.len() - 1;
        if let Some(frame) = skill.effector_frame(ctx) {
            let mut q = vec![0.0; self.problem.start.q.len()];
            chain[last].eval(1.0, &mut q).map_err(|_| last)?;
            self.problem.goal.met_by(&ctx.humanoid.frame_pose_of(&q, frame)).map_err(|_| last)?;
        }
        Ok(())
    }
}
