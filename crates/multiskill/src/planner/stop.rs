//! Stop conditions that combine: a deadline, an expansion budget, a cancel flag (set from
//! another thread, e.g. Ctrl-C in Python).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::Status;
use crate::skills::Interrupt;

#[derive(Debug, Clone, Default)]
pub struct StopCondition {
    /// The clock and the cancel flag: what skills see of it too (`Context::interrupt`).
    interrupt: Interrupt,
    max_expansions: Option<usize>,
}

impl StopCondition {
    /// Never stops by itself.
    pub fn none() -> StopCondition {
        StopCondition::default()
    }
    /// Also stop `seconds` from now (the earlier deadline wins).
    pub fn with_time_limit(mut self, seconds: f64) -> StopCondition {
        // A limit too far to represent (1e308 s) is no limit.
        if let Some(d) = Duration::try_from_secs_f64(seconds).ok().and_then(|s| Instant::now().checked_add(s)) {
            self.interrupt.deadline = Some(self.interrupt.deadline.map_or(d, |e| e.min(d)));
        }
        self
    }
    /// Also stop after `n` expansions.
    pub fn with_max_expansions(mut self, n: usize) -> StopCondition {
        self.max_expansions = Some(self.max_expansions.map_or(n, |e| e.min(n)));
        self
    }
    /// Also stop when `flag` becomes true.
    pub fn with_cancel(mut self, flag: Arc<AtomicBool>) -> StopCondition {
        self.interrupt.cancel = Some(flag);
        self
    }
    /// Whether the clock or the cancel flag says stop (the expansion budget aside): what
    /// long checks inside one expansion ask between samples.
    #[inline]
    pub fn interrupted(&self) -> bool {
        self.interrupt.interrupted()
    }
    /// The clock and the cancel flag of this condition, for skills (the expansion budget is
    /// the planner's own).
    pub fn interrupt(&self) -> Interrupt {
        self.interrupt.clone()
    }
    /// This condition with its deadline `grace` later (the cancel flag and the budget as
    /// they are).
    pub fn with_grace(&self, grace: Duration) -> StopCondition {
        let deadline = self.interrupt.deadline;
        let interrupt = Interrupt { deadline: deadline.and_then(|d| d.checked_add(grace)).or(deadline), cancel: self.interrupt.cancel.clone() };
        StopCondition { interrupt, ..self.clone() }
    }
    /// Why to stop now, if so.
    #[inline]
    pub fn check(&self, expansions: usize) -> Option<Status> {
        if self.interrupt.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed)) {
            return Some(Status::Cancelled);
        }
        if self.interrupt.deadline.is_some_and(|d| Instant::now() >= d) {
            return Some(Status::TimedOut);
        }
        if self.max_expansions.is_some_and(|m| expansions >= m) {
            return Some(Status::ExpansionLimit);
        }
        None
    }
}
