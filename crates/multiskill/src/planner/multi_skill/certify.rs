//! Certification of a solution: an independent re-check of every motion at the final
//! resolution, and of the hand's final pose against the goal.

use std::sync::Arc;

use super::Search;
use crate::skills::{validate_motion_until, Motion, MotionFailure};

/// Why a plan was not certified.
pub(super) enum NotCertified {
    /// Motion `i` of the chain fails (the last one for a goal missed).
    Fails(usize),
    /// The stop condition (with its grace, [`CERTIFY_GRACE`]) ended the check first.
    Interrupted,
}

/// How long past the time limit a found plan's certification may run: a plan found just
/// before the limit is not lost for want of its re-check, and the whole plan still ends
/// within the limit plus this (the bound issue #19 sets). A cancel stops it at once.
pub(super) const CERTIFY_GRACE: std::time::Duration = std::time::Duration::from_millis(50);

impl Search<'_> {
    /// `Ok` when every motion of `chain` is valid at the final resolution (those in `fine`
    /// were checked there already) and the effector of skill `k` ends on the goal; else the
    /// index of the first motion that fails (the last one for a goal missed). Motions from
    /// `reach_from` on are manipulation motions, checked with the goal's constraints too.
    pub(super) fn certify(&mut self, chain: &[Arc<dyn Motion>], reach_from: usize, fine: &[*const ()], k: usize) -> Result<(), NotCertified> {
        let res = self.settings.final_resolution;
        let stop = self.stop.with_grace(CERTIFY_GRACE);
        for (i, m) in chain.iter().enumerate() {
            if fine.contains(&(Arc::as_ptr(m) as *const ())) {
                continue;
            }
            let checker = if i >= reach_from { self.manipulation_checker() } else { &mut self.checker };
            match validate_motion_until(m.as_ref(), checker, &res, &[], &|| stop.interrupted()) {
                Ok(_) => {}
                Err(MotionFailure::Interrupted { .. }) => return Err(NotCertified::Interrupted),
                Err(_) => return Err(NotCertified::Fails(i)),
            }
        }
        let (ctx, skill) = (&self.problem.ctx, self.problem.skills[k].as_ref());
        let last = chain.len() - 1;
        if let Some(frame) = skill.effector_frame(ctx) {
            let mut q = vec![0.0; self.problem.start.q.len()];
            chain[last].eval(1.0, &mut q).map_err(|_| NotCertified::Fails(last))?;
            self.problem.goal.met_by(&ctx.humanoid.frame_pose_of(&q, frame)).map_err(|_| NotCertified::Fails(last))?;
        }
        Ok(())
    }
}
