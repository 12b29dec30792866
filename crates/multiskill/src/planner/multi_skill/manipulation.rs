//! Manipulation expansion: the goal posture from a state (x_g ← σ(p_g, 1)), the
//! bidirectional RRT between them, and a found path turned into a certified plan.

use std::sync::Arc;
use std::time::Instant;

use super::certify::NotCertified;
use super::post::{join_concurrent, merge_repeats, shortcut_manipulation, ManipulationPart};
use super::rrt::{GrowEnv, ManipulationTrees};
use super::{Expansion, Search};
use crate::planner::in_sequence;
use crate::skills::{Goal, Motion, State};

impl Search<'_> {
    /// Expands `x` by manipulation skill `k`: its trees (made on first use, when the goal is
    /// in range from `state`) grow by k1 extensions.
    pub(super) fn expand_manipulation(&mut self, x: usize, k: usize, state: &State) -> Expansion {
        let mut t = Instant::now();
        let checks = self.checks();
        self.stats.manipulation_expansions += 1;
        if self.tree.nodes[x].trees[k].is_none() {
            let trees = self.goal_trees(k, state);
            self.stats.reach_checks += self.checks() - checks;
            self.stats.time_manipulation += t.elapsed();
            let Some(trees) = trees else { return Expansion::Nothing };
            // The chain that reached `x` is checked in full before a reach grows from it
            // (mobility time and checks).
            if !self.validate_chain(x) {
                return Expansion::Dead;
            }
            t = Instant::now();
            self.tree.nodes[x].trees[k] = Some(trees);
        }
        // Its share of this refill round spent: it waits for Q to run dry of other states.
        if self.tree.nodes[x].reach_expansions >= self.settings.reach_rounds.saturating_mul(self.refill_round + self.reach_round + 1) {
            self.reach_waiting = true;
            self.stats.time_manipulation += t.elapsed();
            return Expansion::Nothing;
        }
        self.tree.nodes[x].reach_expansions += 1;
        let checks = self.checks();
        let (problem, settings) = (self.problem, self.settings);
        let skill = problem.skills[k].as_ref();
        let trees = self.tree.nodes[x].trees[k].as_mut().expect("made above");
        let before = trees.nodes();
        let mut env = GrowEnv {
            checker: self.goal_checker.as_mut().unwrap_or(&mut self.checker),
            settings,
            rng: &mut self.rng,
            stop: &self.stop,
            expansions: self.stats.expansions,
            stats: &mut self.stats,
        };
        let found = trees.grow(&problem.ctx, skill, &mut env);
        self.stats.rrt_nodes += trees.nodes() - before;
        self.tree.nodes[x].spent += trees.iterations_last();
        self.stats.reach_checks += self.checks() - checks;
        self.stats.time_manipulation += t.elapsed();
        match found {
            Some(path) => self.solution(x, k, path),
            None => Expansion::Requeue,
        }
    }

    /// The trees of skill `k` from `state`, when the goal is in range there and its posture
    /// valid. Notes whether the goal was ever in range, or its position alone.
    fn goal_trees(&mut self, k: usize, state: &State) -> Option<ManipulationTrees> {
        let (ctx, skill, goal) = (&self.problem.ctx, self.problem.skills[k].as_ref(), &self.problem.goal);
        let p = skill.goal_param(ctx, state, goal)?;
        self.stats.motions_tried += 1;
        let Ok(m) = skill.instantiate(ctx, state, &p) else {
            if goal.orientation.is_some() && !self.orientation_missed {
                // Out of range, or only the orientation is? The position alone tells.
                let position = Goal { orientation: None, ..goal.clone() };
                self.orientation_missed = skill.goal_param(ctx, state, &position).is_some_and(|p| skill.instantiate(ctx, state, &p).is_ok());
            }
            return None;
        };
        let mut goal_q = vec![0.0; state.q.len()];
        m.eval(1.0, &mut goal_q).ok()?;
        // The skill's posture must meet the goal: an arm that cannot choose its hand's
        // orientation reaches the position with whatever orientation its wrist gives.
        if let Some(frame) = skill.effector_frame(ctx) {
            if let Err(e) = goal.met_by(&ctx.humanoid.frame_pose_of(&goal_q, frame)) {
                self.orientation_missed |= e.distance <= goal.tolerance;
                return None;
            }
        }
        self.ever_in_range = true;
        self.manipulation_checker().check_in_mode(&goal_q, state.mode).ok()?;
        // The feet's support that the motion declares at its end is the goal posture's own:
        // a reach that keeps the weight on both feet but ends with it over one sole alone
        // would end the plan on one foot.
        if let Some(declared) = m.check_mode(1.0) {
            if self.manipulation_checker().mode(&goal_q).ok()?.supporting_feet() != declared.supporting_feet() {
                return None;
            }
        }
        Some(ManipulationTrees::new(ctx, skill, state, goal_q, goal, self.problem.sampler.as_ref(), self.settings.rrt_step))
    }

    /// The plan through `x` and the reach `path` of skill `k`: the mobility motions to `x`
    /// (merged), the reach (shortcut, maybe joined to the last mobility motion), certified.
    fn solution(&mut self, x: usize, k: usize, path: Vec<Arc<dyn Motion>>) -> Expansion {
        let (problem, settings) = (self.problem, self.settings);
        let (ctx, skill) = (&problem.ctx, problem.skills[k].as_ref());
        let tp = Instant::now();
        let states: Vec<usize> = self.tree.path_to(x).into_iter().filter(|&i| self.tree.nodes[i].motion.is_some()).collect();
        let mut chain: Vec<Arc<dyn Motion>> = states.iter().map(|&i| self.tree.nodes[i].motion.clone().expect("filtered")).collect();
        let mut chain_nodes: Vec<Option<usize>> = states.iter().map(|&i| Some(i)).collect();
        let mut chain_skills: Vec<usize> = states.iter().map(|&i| self.tree.nodes[i].skill.expect("a motion has its skill")).collect();
        // Motions already validated at the final resolution (merged ones, then the reach
        // motions the shortcut returns): the certification skips them.
        let mut fine: Vec<*const ()> = Vec::new();
        if settings.merge_mobility {
            merge_repeats(ctx, &problem.skills, &mut self.checker, settings, &self.stop, &mut chain, &mut chain_nodes, &mut chain_skills);
            fine.extend(chain_nodes.iter().zip(&chain).filter(|(n, _)| n.is_none()).map(|(_, m)| Arc::as_ptr(m) as *const ()));
        }
        let stop = self.stop.clone();
        let Some(ManipulationPart { motions: mut reach, checked_fine }) = shortcut_manipulation(ctx, skill, self.manipulation_checker(), settings, &stop, path) else {
            self.stats.time_post += tp.elapsed();
            return Expansion::Requeue;
        };
        if checked_fine {
            fine.extend(reach.iter().map(|m| Arc::as_ptr(m) as *const ()));
        }
        let joined = settings.concurrent.is_some_and(|from| join_concurrent(self.manipulation_checker(), settings, &stop, from, &mut chain, &mut reach));
        if joined {
            chain_nodes.pop(); // its motion is now part of a composite
        }
        let reach_from = chain.len() - usize::from(joined);
        chain.extend(reach);
        let certified = self.certify(&chain, reach_from, &fine, k);
        self.stats.time_post += tp.elapsed();
        match certified {
            Ok(()) => {
                let edges = self.tree.nodes[x].trees[k].as_ref().expect("grown").edges(ctx, skill);
                Expansion::Solved((in_sequence(chain), edges))
            }
            // Out of time (or cancelled) before the plan was certified: no plan (an
            // uncertified one is never returned); the search ends at the next pop.
            Err(NotCertified::Interrupted) => Expansion::Requeue,
            Err(NotCertified::Fails(i)) => {
                self.stats.recheck_failures += 1;
                // Rare: a sample between the search's checks fails. Keep searching; a
                // mobility motion that fails takes its state and subtree out (else the same
                // chain would be found again and again). A merged motion has no state, but it
                // passed this very check; a composite or a reach motion: the state goes on.
                match chain_nodes.get(i) {
                    Some(&Some(bad)) => {
                        self.tree.nodes[bad].dead = true;
                        Expansion::Dead
                    }
                    _ => Expansion::Requeue,
                }
            }
        }
    }
}
