//! The multi-skill planner (paper §3, Algorithm 1; DESIGN §7), one [`Planner`].
//!
//! A tree `T` of states and a priority queue `Q` ordered by
//! `f = d_c + w_g·d_g + w_e·n` (cost-to-come as summed motion lengths; `d_g` the distance
//! from the target to the shoulders' mid-point, its horizontal part around the obstacles on
//! the floor (`tree::goal_distance`); `n` the RRT nodes already spent from that
//! state). Popping a state expands every applicable skill: a mobility skill by `k2` sampled
//! motions, each valid at its end and middle a child (`mobility.rs`); a manipulation skill,
//! when the goal is in range, by a bidirectional RRT in its parameter space (one tree at the
//! state, one at the goal posture, every extension a motion the skill itself produces) for
//! `k1` extensions (`manipulation.rs`, `rrt.rs`). The mobility motions that reached a state
//! are checked in full only before something is built on it (a child of it expanded, a reach
//! grown from it): most states are leaves, never checked in full. On failure the trees stay
//! with the state, which goes back into `Q` with its `n`; popping it again resumes the same
//! trees. A connection is shortcut, merged and joined (`post.rs`) and certified
//! (`certify.rs`) before it is returned.
//!
//! The planner names no skill: it sees skills only through [`crate::skills::Skill`] and
//! [`crate::skills::Motion`], their kinds and their declared rules.

mod certify;
mod concurrent;
mod manipulation;
mod mobility;
mod post;
mod rrt;
mod tree;

use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

pub use concurrent::ConcurrentMotion;
pub use rrt::{GrowEnv, LazyStats, ManipulationTrees};
pub use tree::{goal_distance, shoulder_distance};

use super::{PlanResult, PlanStats, Planner, PlannerSettings, Problem, Status, StopCondition};
use crate::skills::SkillKind;
use crate::validity::Checker;
use tree::Tree;

/// How many more times a state is expanded because its mobility samples failed.
const BARREN_RETRIES: usize = 4;

/// Algorithm 1 with its settings.
#[derive(Debug, Clone, Default)]
pub struct MultiSkill {
    pub settings: PlannerSettings,
}

impl MultiSkill {
    pub fn new(settings: PlannerSettings) -> MultiSkill {
        MultiSkill { settings }
    }
}

impl Planner for MultiSkill {
    fn name(&self) -> &str {
        "multi_skill"
    }

    fn solve(&self, problem: &Problem, stop: &StopCondition) -> PlanResult {
        let t0 = Instant::now();
        // The search's sizes in metres, from the model's arm (the result keeps them relative).
        let settings = self.settings.in_metres(problem.arm_length());
        // The skills see the stop condition's clock and cancel flag through the context.
        let interrupt = stop.clone().with_time_limit(settings.time_limit).interrupt();
        let interrupted = Problem { ctx: problem.ctx.with_interrupt(interrupt), ..problem.clone() };
        let problem = &interrupted;
        let mut search = Search::new(problem, &settings, stop);
        let (status, (skills, rrt_edges)) = match search.checker.check_in_mode(&problem.start.q, problem.start.mode) {
            Err(r) => (Status::InfeasibleStart(r), Solution::default()),
            Ok(()) => {
                if self.settings.mobility {
                    search.replay_hint();
                }
                search.run()
            }
        };
        let checks = search.checks();
        let mut stats = search.stats;
        stats.time_total = t0.elapsed();
        stats.collision_checks = checks;
        stats.tree_states = search.tree.nodes.len();
        PlanResult { status, skills, stats, settings: self.settings.clone(), rrt_edges, start: problem.start.q.clone() }
    }
}

/// What a popped state's expansion by one skill came to.
enum Expansion {
    /// A solution, certified.
    Solved(Solution),
    /// Nothing new; the state may go back into Q (its RRTs can grow further).
    Requeue,
    /// Nothing; the state stays out of Q unless another skill asks.
    Nothing,
    /// The state is out of the search (its motion failed the final re-check).
    Dead,
}

/// A plan's skills, and the RRT edges of the search that found it (for display).
type Solution = (Vec<crate::planner::PlannedSkill>, Vec<(crate::math::DVec3, crate::math::DVec3)>);

/// One run of Algorithm 1 on a problem.
struct Search<'p> {
    problem: &'p Problem,
    settings: &'p PlannerSettings,
    stop: StopCondition,
    /// Validity of the whole plan, and of the manipulation motions when the goal adds
    /// constraints (else `checker` serves both: one checker keeps its caches warm).
    checker: Checker<'p>,
    goal_checker: Option<Checker<'p>>,
    rng: ChaCha8Rng,
    tree: Tree,
    stats: PlanStats,
    /// Some state had the goal in range (a goal posture was found).
    ever_in_range: bool,
    /// Some state had the goal's position in range, but no posture met its orientation.
    orientation_missed: bool,
    /// The floor's distance field to the target (d_g's horizontal part), if any obstacle
    /// stands at the body's height.
    floor: Option<crate::footsteps::GoalDistance>,
    /// Refill rounds done: counted ones (`PlannerSettings::refills`), and those for states
    /// that waited with their reach share spent (`reach_rounds`), not counted.
    refill_round: usize,
    reach_round: usize,
    /// Some state's reach share ran out since the last refill: it waits for one.
    reach_waiting: bool,
}

impl<'p> Search<'p> {
    fn new(problem: &'p Problem, settings: &'p PlannerSettings, stop: &StopCondition) -> Search<'p> {
        let stop = stop.clone().with_time_limit(settings.time_limit).with_max_expansions(settings.max_expansions);
        let interrupt = stop.interrupt();
        let floor = tree::floor_field(&problem.ctx, &problem.start.q, problem.goal.target, Box::new(move || interrupt.interrupted()));
        let f0 = settings.w_g * goal_distance(&problem.ctx, floor.as_ref(), &problem.start.q, problem.goal.target);
        Search {
            problem,
            settings,
            stop,
            checker: problem.checker(),
            goal_checker: (!problem.goal.constraints.is_empty()).then(|| problem.manipulation_checker()),
            rng: ChaCha8Rng::seed_from_u64(settings.seed),
            tree: Tree::new(problem.start.clone(), problem.skills.len(), f0),
            stats: PlanStats::default(),
            ever_in_range: false,
            orientation_missed: false,
            floor,
            refill_round: 0,
            reach_round: 0,
            reach_waiting: false,
        }
    }

    /// The checker of manipulation motions.
    fn manipulation_checker(&mut self) -> &mut Checker<'p> {
        self.goal_checker.as_mut().unwrap_or(&mut self.checker)
    }

    /// Collision-checked configurations so far, by both checkers.
    fn checks(&self) -> u64 {
        self.checker.checks() + self.goal_checker.as_ref().map_or(0, Checker::checks)
    }

    /// Pops and expands states until a solution, a stop condition, or Q runs dry for good.
    /// The solution is empty unless the status is `Solved`.
    fn run(&mut self) -> (Status, Solution) {
        loop {
            // Q ran dry (every state expanded, its children all refused or failed): each live
            // state gets one more expansion, with fresh samples, a bounded number of rounds;
            // otherwise a few unlucky draws end a search that more samples would finish.
            // A state that waited with its reach share spent gets a round too, not counted:
            // with the mobility search's fresh samples beside it (or alone, without mobility).
            if self.tree.queue_is_empty() && (self.reach_waiting || self.refill_round < self.settings.refills) {
                if self.reach_waiting {
                    self.reach_round += 1;
                } else {
                    self.refill_round += 1;
                }
                self.reach_waiting = false;
                self.refill(self.refill_round + self.reach_round);
            }
            let Some(x) = self.tree.pop() else { break };
            if let Some(s) = self.stop.check(self.stats.expansions) {
                // Out of time or expansions: when the goal's position came in range but never
                // its orientation, that is the more useful answer.
                let s = match s {
                    Status::TimedOut | Status::ExpansionLimit if self.orientation_missed && !self.ever_in_range => Status::OrientationOutOfReach,
                    s => s,
                };
                return (s, Solution::default());
            }
            if self.tree.in_dead_subtree(x) {
                continue;
            }
            // The motions that reached x's parent are checked in full before anything is built
            // on them (before x is expanded): an invalid one takes its subtree out.
            if let Some(parent) = self.tree.nodes[x].parent {
                if !self.validate_chain(parent) {
                    continue;
                }
            }
            self.stats.expansions += 1;
            self.tree.nodes[x].expanded = true;
            if let Some(solution) = self.expand(x) {
                return (Status::Solved, solution);
            }
        }
        let status = if self.ever_in_range {
            Status::Exhausted
        } else if self.orientation_missed {
            Status::OrientationOutOfReach
        } else {
            Status::TargetNeverInRange
        };
        (status, Solution::default())
    }

    /// Every live, expanded state back into Q, `round` retries costlier.
    fn refill(&mut self, round: usize) {
        for i in 0..self.tree.nodes.len() {
            let n = &self.tree.nodes[i];
            if n.expanded && !self.tree.in_dead_subtree(i) {
                let f = self.priority(i, n.barren + round);
                self.tree.push(i, f);
            }
        }
    }

    /// Expands state `x` by every applicable skill; a solution if one is found.
    fn expand(&mut self, x: usize) -> Option<Solution> {
        let problem = self.problem;
        let state = self.tree.nodes[x].state.clone();
        let (mut requeue, mut children, mut mobility_tried) = (false, 0, false);
        for (k, skill) in problem.skills.iter().enumerate() {
            if !skill.applicable(&problem.ctx, &state) {
                continue;
            }
            match skill.kind() {
                SkillKind::Manipulation => match self.expand_manipulation(x, k, &state) {
                    Expansion::Solved(s) => return Some(s),
                    Expansion::Requeue => requeue = true,
                    Expansion::Nothing => {}
                    Expansion::Dead => return None,
                },
                SkillKind::Mobility => {
                    if let Some(n) = self.expand_mobility(x, k, &state) {
                        mobility_tried = true;
                        children += n;
                    }
                }
            }
        }
        // A state whose k2 samples per mobility skill all failed goes back too, a few times
        // and each time costlier: otherwise an unlucky draw at the root ends the search as
        // if the target could never come in range.
        let node = &mut self.tree.nodes[x];
        if children == 0 && mobility_tried && !requeue && node.barren < BARREN_RETRIES {
            node.barren += 1;
            requeue = true;
        }
        if requeue {
            let f = self.priority(x, self.tree.nodes[x].barren);
            self.tree.push(x, f);
        }
        None
    }

    /// The priority of a state going back into Q: the paper's f, plus w_skill per time it
    /// went back for want of samples (`retries`), so that such states wait their turn.
    fn priority(&self, x: usize, retries: usize) -> f64 {
        let n = &self.tree.nodes[x];
        let s = self.settings;
        n.cost + s.w_g * goal_distance(&self.problem.ctx, self.floor.as_ref(), &n.state.q, self.problem.goal.target) + s.w_e * n.spent as f64 + s.w_skill * retries as f64
    }
}
