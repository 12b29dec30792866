//! Mobility expansion: k2 sampled motions of a mobility skill from a state, each a child of
//! it when valid at its end and middle; a motion's full validation waits until something is
//! built on its state (a child expanded, a reach grown).

use std::sync::Arc;
use std::time::Instant;

use super::{Search, BARREN_RETRIES};
use crate::skills::{check_sample, validate_motion_until, MotionFailure, RepeatRule, SkillKind, State};

/// The phases of a mobility motion checked when its child state is made: the end (the
/// child's configuration; first) and the middle. Its full validation on expansion skips them.
const CHECKED_WHEN_MADE: [f64; 2] = [1.0, 0.5];

impl Search<'_> {
    /// The lazy validation of the chain of mobility motions that reached `x` (at the search
    /// resolution), root first, each motion once: before anything is built on `x` (a child
    /// of it expanded, a reach grown from it), so that no search is spent below a state its
    /// chain cannot reach. A motion that fails takes its state and subtree out, and its
    /// parent may sample again (as when all its samples fail), so that the search does not
    /// run dry on bad draws. Motions are checked at their end and middle when made, so few
    /// fail here; most states are leaves of the search, and their motions are never checked
    /// in full (as the reaching search's edges, `rrt.rs`).
    pub(super) fn validate_chain(&mut self, x: usize) -> bool {
        let t = Instant::now();
        // The states up to the first validated one (all above it are), checked root first.
        let mut chain = Vec::new();
        let mut n = Some(x);
        while let Some(i) = n.filter(|&i| !self.tree.nodes[i].validated) {
            chain.push(i);
            n = self.tree.nodes[i].parent;
        }
        let valid = chain.into_iter().rev().all(|i| self.validate_motion_of(i));
        self.stats.time_mobility += t.elapsed();
        valid
    }

    /// The full check of the motion that reached `x` (see [`Search::validate_chain`]).
    fn validate_motion_of(&mut self, x: usize) -> bool {
        let m = self.tree.nodes[x].motion.clone().expect("a child has a motion");
        let stop = &self.stop;
        let checked = validate_motion_until(m.as_ref(), &mut self.checker, &self.settings.resolution, &CHECKED_WHEN_MADE, &|| stop.interrupted());
        if let Err(MotionFailure::Interrupted { .. }) = checked {
            return false; // out of time: the search ends at the next pop, nothing is learnt
        }
        if checked.is_err() {
            self.tree.nodes[x].dead = true;
            let parent = self.tree.nodes[x].parent.expect("a child has a parent");
            if self.tree.nodes[parent].barren < BARREN_RETRIES {
                self.tree.nodes[parent].barren += 1;
                let f = self.priority(parent, self.tree.nodes[parent].barren);
                self.tree.push(parent, f);
            }
            return false;
        }
        self.stats.motions_valid += 1;
        self.tree.nodes[x].validated = true;
        true
    }

    /// Whether skill `k`'s repeat rule lets it follow the chain that reached `x` (in mode
    /// `state.mode`).
    fn repeat_allowed(&self, x: usize, k: usize, state: &State) -> bool {
        match self.problem.skills[k].repeat_rule() {
            RepeatRule::Unbounded => true,
            RepeatRule::AtMost(n) => self.tree.ancestors_by_motion(x).take_while(|a| a.skill == Some(k)).count() < n,
            RepeatRule::NotAgainFromSameMode => {
                // Its last motion in the chain, whatever came after, started from this mode:
                // the same limb would act again from the same support.
                let last = self.tree.ancestors_by_motion(x).find(|a| a.skill == Some(k));
                !last.is_some_and(|a| a.motion.as_ref().is_some_and(|m| m.start_mode() == state.mode))
            }
        }
    }

    /// The problem's mobility hint (a remembered chain of mobility motions) replayed from the
    /// start: each motion (made from its memo when it has one, the skill's search skipped;
    /// afresh when that is refused) that is valid at its end and middle becomes a child, as a
    /// sampled one would, and the chain goes on from it; the first that is not ends the
    /// replay. The chain's last state is queued ahead of everything (its reach is tried
    /// first); should it fail, the state goes back with its ordinary priority and the search
    /// goes on. Its motions are checked in full before a reach grows and certified as any.
    pub(super) fn replay_hint(&mut self) {
        let t = Instant::now();
        let ctx = &self.problem.ctx;
        let mut x = 0;
        let mut q_mid = vec![0.0; self.problem.start.q.len()];
        for hint in &self.problem.mobility_hint {
            let Some(k) = self.problem.skills.iter().position(|sk| sk.name() == hint.skill && sk.kind() == SkillKind::Mobility) else { break };
            let state = self.tree.nodes[x].state.clone();
            self.stats.motions_tried += 1;
            let skill = &self.problem.skills[k];
            let remade = if hint.memo.is_empty() { None } else { skill.instantiate_memo(ctx, &state, &hint.param, &hint.memo).ok() };
            if remade.is_some() {
                self.stats.hint_memos += 1;
            }
            let Some(m) = remade.or_else(|| skill.instantiate(ctx, &state, &hint.param).ok()) else { break };
            if !self.add_checked_child(x, k, &state, m, &mut q_mid) {
                break;
            }
            x = self.tree.nodes.len() - 1;
            self.stats.hint_motions += 1;
        }
        if x != 0 {
            // Ahead of every priority (they are ≥ 0).
            self.tree.push(x, -1.0);
        }
        self.stats.time_mobility += t.elapsed();
    }

    /// Makes `m` (of skill `k`, from `x`'s `state`) a child of `x` when it is valid at its
    /// end and middle (its full check waits for its expansion, which skips these): motions
    /// that end valid mostly fail midway (a step mid-swing: the leg's IK, or the COM near the
    /// sole's edge with the foot up), and such children, each dropped only when expanded,
    /// made the long tails of the multi-step searches. `q_mid`: scratch space.
    fn add_checked_child(&mut self, x: usize, k: usize, state: &State, m: Box<dyn crate::skills::Motion>, q_mid: &mut [f64]) -> bool {
        let s = self.settings;
        let mut q1 = vec![0.0; state.q.len()];
        let [end, mid] = CHECKED_WHEN_MADE;
        if m.eval(end, &mut q1).is_err() || check_sample(&mut self.checker, m.as_ref(), &q1, end).is_err() {
            return false;
        }
        if m.eval(mid, q_mid).is_err() || check_sample(&mut self.checker, m.as_ref(), q_mid, mid).is_err() {
            return false;
        }
        let cost = self.tree.nodes[x].cost + m.length() + s.w_skill;
        let child = State { q: q1, t: state.t + m.duration(), mode: m.end_mode() };
        let f = cost + s.w_g * super::goal_distance(&self.problem.ctx, self.floor.as_ref(), &child.q, self.problem.goal.target);
        self.tree.add_child(x, child, Arc::from(m), k, cost, f);
        true
    }

    /// Expands `x` by mobility skill `k`: `None` when the skill is not tried here (mobility
    /// off, depth or repeat bounds), else the number of children made.
    pub(super) fn expand_mobility(&mut self, x: usize, k: usize, state: &State) -> Option<usize> {
        let s = self.settings;
        if !s.mobility || (s.max_mobility > 0 && self.tree.nodes[x].depth_mobility >= s.max_mobility) || !self.repeat_allowed(x, k, state) {
            return None;
        }
        let t = Instant::now();
        self.stats.mobility_expansions += 1;
        let (ctx, skill) = (&self.problem.ctx, self.problem.skills[k].as_ref());
        // k2 draws; where the skill refuses most of them (its IK finds no posture within
        // limits: up to all of the balance samples after some steps), more draws, until half
        // of k2 motions are produced or `sample_attempts` × k2 draws are spent. Drawing more
        // everywhere widened the search for nothing.
        let (mut produced, mut children) = (0, 0);
        let mut q_mid = vec![0.0; state.q.len()];
        let k2 = skill.motions_per_expansion(s.k2).max(1);
        for draw in 0..k2.saturating_mul(s.sample_attempts.max(1)) {
            if (draw >= k2 && 2 * produced >= k2) || self.stop.check(self.stats.expansions).is_some() {
                break;
            }
            let p = skill.sample(ctx, state, &self.problem.goal, &mut self.rng);
            self.stats.motions_tried += 1;
            let Ok(m) = skill.instantiate(ctx, state, &p) else { continue };
            produced += 1;
            if self.add_checked_child(x, k, state, m, &mut q_mid) {
                children += 1;
            }
        }
        self.stats.time_mobility += t.elapsed();
        Some(children)
    }
}
