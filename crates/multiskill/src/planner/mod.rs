//! The multi-skill planner (paper §3, Algorithm 1; DESIGN §7).
//!
//! A tree `T` of states and a priority queue `Q` ordered by
//! `f = d_c + w_g·d_g + w_e·n` (cost-to-come as summed motion lengths; `d_g` the distance
//! from the target to the shoulders' mid-point; `n` the RRT nodes already spent from that
//! state). Popping a state expands every applicable skill: a mobility skill by `k2` sampled
//! motions, each valid one a child; a manipulation skill, when the target is in range, by a
//! bidirectional RRT in its parameter space (one tree at the state, one at the goal posture,
//! every extension a motion the skill itself produces) for `k1` extensions. On failure the
//! trees stay with the state, which goes back into `Q` with its `n`; popping it again resumes
//! the same trees. The planner sees skills only through [`Skill`] and [`Motion`].

mod concurrent;
mod rrt;
mod stop;

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

pub use concurrent::ConcurrentMotion;
pub use rrt::ReachTrees;
pub use stop::StopCondition;

use crate::math::DVec3;
use crate::model::LimbName;
use crate::scene::{Hand, Task};
use crate::skills::{validate_motion, validate_motion_skipping, Context, Goal, Motion, Param, Reach, ReachSettings, Resolution, Skill, SkillKind, State};
use crate::validity::{Checker, Reason};

/// Planner settings, with their defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerSettings {
    /// RRT extensions per manipulation expansion (the paper's k1).
    pub k1: usize,
    /// Sampled motions per mobility skill and expansion (the paper's k2).
    pub k2: usize,
    /// Rounds of one more expansion for every live state when Q runs dry (0: end there).
    pub refills: usize,
    /// Most draws per mobility skill and expansion, × k2: beyond k2 draws only while fewer
    /// than k2 / 2 motions were produced (the skill refused the parameters).
    pub sample_attempts: usize,
    /// Weight of the distance to go (m per m) and of the manipulation effort (m per RRT node).
    pub w_g: f64,
    pub w_e: f64,
    /// Cost of each mobility skill instance on top of its length (m): without it a chain of
    /// tiny balance motions is as cheap as one.
    pub w_skill: f64,
    /// Seed of every random choice: the same seed gives the same plan.
    pub seed: u64,
    /// Wall-clock limit, seconds.
    pub time_limit: f64,
    /// Largest number of expansions (states popped from Q).
    pub max_expansions: usize,
    /// Largest palm travel of one RRT extension, m.
    pub rrt_step: f64,
    /// Probability that an RRT extension aims at the other tree's newest node.
    pub connect_bias: f64,
    /// Motion validation resolution during the search, and for the final re-check that
    /// certifies the plan.
    pub resolution: Resolution,
    pub final_resolution: Resolution,
    /// Motion validation resolution of the reaching search (RRT edges, shortcut screening);
    /// coarser than `resolution`: every reach motion returned is checked at
    /// `final_resolution`, and one that fails there lets the search go on.
    pub reach_resolution: Resolution,
    /// Shortcut the reach part of the plan (validated).
    pub shortcut: bool,
    /// Most mobility skills in one plan (bounds the tree depth), 0 = no bound.
    pub max_mobility: usize,
    /// Use the mobility skills at all (false: the reaching search alone, from the start).
    pub mobility: bool,
    /// Most motions of one mobility skill in a row (0 = no bound, for every skill); a skill
    /// that says a repeat is redundant is not applied again from the mode its last motion
    /// started in (a foot does not step again before the other has stepped). Two balance motions in
    /// a row can go further than one (its region is relative to the current root); three
    /// were seldom needed and tripled the plateaus of the multi-step scenes.
    pub max_repeat: usize,
    /// Merge consecutive motions of one mobility skill in the returned plan when one motion
    /// of the skill does the same (validated at the final resolution).
    pub merge_mobility: bool,
    /// Beyond the paper: start the reach while the last mobility motion runs, from this
    /// phase of it (e.g. 0.5), when the composite is valid. `None`: in sequence.
    pub concurrent: Option<f64>,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        PlannerSettings {
            k1: 60,
            k2: 4,
            sample_attempts: 4,
            refills: 8,
            w_g: 8.0,
            w_e: 0.01,
            w_skill: 0.2,
            seed: 0,
            time_limit: 10.0,
            max_expansions: 100_000,
            rrt_step: 0.15,
            connect_bias: 0.3,
            // The search checks motions at 3 cm / 3°, a filter; every plan it returns is
            // certified at 5 mm / 0.5°, and a refused one only costs more search (none was
            // refused over 60 runs of three scenes at 4 cm / 4°). At the skills' 1 cm / 1°
            // the multi-step scenes took two to three times as long, with the same success.
            resolution: Resolution { max_travel: 0.03, max_joint: 3f64.to_radians() },
            final_resolution: Resolution { max_travel: 0.005, max_joint: 0.5f64.to_radians() },
            reach_resolution: Resolution { max_travel: 0.02, max_joint: 2f64.to_radians() },
            shortcut: true,
            max_mobility: 12,
            mobility: true,
            max_repeat: 2,
            merge_mobility: true,
            concurrent: None,
        }
    }
}

/// How a plan ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    Solved,
    TimedOut,
    ExpansionLimit,
    Cancelled,
    /// The start configuration is not valid (why).
    InfeasibleStart(Reason),
    /// The search ran out of states without the target ever coming in range.
    TargetNeverInRange,
    /// The search ran out of states (the target was in range from some, but no reach was found).
    Exhausted,
}

impl Status {
    pub fn code(&self) -> &'static str {
        match self {
            Status::Solved => "solved",
            Status::TimedOut => "timed_out",
            Status::ExpansionLimit => "expansion_limit",
            Status::Cancelled => "cancelled",
            Status::InfeasibleStart(_) => "infeasible_start",
            Status::TargetNeverInRange => "target_never_in_range",
            Status::Exhausted => "exhausted",
        }
    }
}

/// Counters of one search.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlanStats {
    pub expansions: usize,
    pub rrt_nodes: usize,
    pub motions_tried: usize,
    pub motions_valid: usize,
    pub collision_checks: u64,
    pub mobility_expansions: usize,
    pub manipulation_expansions: usize,
    /// Mobility skills: sampling, instantiating and checking motions, and each child's full
    /// validation when it is expanded.
    pub time_mobility: Duration,
    /// The reaching skill: goal postures and the RRTs.
    pub time_manipulation: Duration,
    /// Shortcutting, merging and the final re-check of a solution.
    pub time_post: Duration,
    pub time_total: Duration,
    /// Number of states in the tree T.
    pub tree_states: usize,
    /// Solutions the final re-check refused (a sample between the search's checks failed).
    pub recheck_failures: usize,
}

/// One skill instance of a plan.
#[derive(Clone)]
pub struct PlannedSkill {
    pub motion: Arc<dyn Motion>,
    pub start_time: f64,
}

impl PlannedSkill {
    pub fn skill(&self) -> &str {
        self.motion.skill()
    }
    pub fn duration(&self) -> f64 {
        self.motion.duration()
    }
}

/// The planner's answer: how it ended, the skill sequence (when solved), statistics, and
/// for viewers the RRT trees of the final manipulation search.
#[derive(Clone)]
pub struct PlanResult {
    pub status: Status,
    pub skills: Vec<PlannedSkill>,
    pub stats: PlanStats,
    pub settings: PlannerSettings,
    /// Palm positions of the start and goal RRT trees of the solving search, as
    /// (child, parent) segments, for display (Fig. 8d).
    pub rrt_edges: Vec<(DVec3, DVec3)>,
    pub start: Vec<f64>,
}

impl PlanResult {
    pub fn duration(&self) -> f64 {
        self.skills.last().map_or(0.0, |s| s.start_time + s.duration())
    }

    /// The configuration at time t (clamped to the plan).
    pub fn config_at(&self, t: f64, q: &mut [f64]) {
        if self.skills.is_empty() {
            q.copy_from_slice(&self.start);
            return;
        }
        for s in &self.skills {
            if t <= s.start_time + s.duration() {
                let phase = ((t - s.start_time) / s.duration()).clamp(0.0, 1.0);
                if s.motion.eval(phase, q).is_ok() {
                    return;
                }
            }
        }
        let last = self.skills.last().unwrap();
        let _ = last.motion.eval(1.0, q);
    }

    /// The trajectory sampled at `fps` (both ends included): times and configurations.
    pub fn trajectory(&self, fps: f64) -> (Vec<f64>, Vec<Vec<f64>>) {
        let total = self.duration();
        let n = ((total * fps).ceil() as usize).max(1);
        let mut times = Vec::with_capacity(n + 1);
        let mut qs = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let t = (k as f64 / fps).min(total);
            let mut q = self.start.clone();
            self.config_at(t, &mut q);
            times.push(t);
            qs.push(q);
        }
        (times, qs)
    }
}

struct Node {
    state: State,
    parent: Option<usize>,
    motion: Option<Arc<dyn Motion>>,
    cost: f64,
    depth_mobility: usize,
    /// Manipulation searches attached to this state, one per manipulation skill.
    trees: Vec<Option<ReachTrees>>,
    spent: usize,
    /// Whether the motion from the parent has been validated. Mobility children are checked
    /// at their end and middle when generated and in full only when popped (lazy validation: most
    /// are never popped); the plan only ever contains validated motions.
    validated: bool,
    /// Its motion failed the final re-check: the state and its subtree are out of the search.
    dead: bool,
    /// Times this state went back into Q because its mobility samples failed: none was
    /// valid at its end, or a child's motion failed validation.
    barren: usize,
}

#[derive(PartialEq)]
struct Entry {
    f: f64,
    node: usize,
}
impl Eq for Entry {}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min-heap on f; ties by node index (older first), for determinism.
        o.f.partial_cmp(&self.f).unwrap_or(Ordering::Equal).then_with(|| o.node.cmp(&self.node))
    }
}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// How many more times a state is expanded because its mobility samples failed.
const BARREN_RETRIES: usize = 4;

/// The default skill base: reach with the task's hand(s), balance, step.
pub fn default_skills(task: &Task) -> Vec<Box<dyn Skill>> {
    let mut skills: Vec<Box<dyn Skill>> = Vec::new();
    match task.hand {
        Hand::Left => skills.push(Box::new(Reach::new(LimbName::LeftArm, ReachSettings::default()))),
        Hand::Right => skills.push(Box::new(Reach::new(LimbName::RightArm, ReachSettings::default()))),
        Hand::Either => {
            skills.push(Box::new(Reach::new(LimbName::RightArm, ReachSettings::default())));
            skills.push(Box::new(Reach::new(LimbName::LeftArm, ReachSettings::default())));
        }
    }
    skills.push(Box::new(crate::skills::Balance::new(Default::default())));
    skills.push(Box::new(crate::skills::Step::new(None, Default::default())));
    skills
}

/// The phases of a mobility motion checked when its child state is made: the end (the
/// child's configuration; first) and the middle. Its full validation on expansion skips them.
const CHECKED_WHEN_MADE: [f64; 2] = [1.0, 0.5];

/// Plans from `start` to put a hand on `task.target` (Algorithm 1 until a stop condition).
pub fn plan(ctx: &Context, skills: &[Box<dyn Skill>], start: &State, task: &Task, settings: &PlannerSettings, stop: &StopCondition) -> PlanResult {
    let t0 = Instant::now();
    let mut stats = PlanStats::default();
    let mut checker = Checker::new(&ctx.humanoid, &ctx.scene);
    let finish = |status, skills, mut stats: PlanStats, rrt_edges, checks: u64| {
        stats.time_total = t0.elapsed();
        stats.collision_checks = checks;
        PlanResult { status, skills, stats, settings: settings.clone(), rrt_edges, start: start.q.clone() }
    };
    if let Err(r) = checker.check_in_mode(&start.q, start.mode) {
        return finish(Status::InfeasibleStart(r), Vec::new(), stats, Vec::new(), checker.checks());
    }
    let stop = stop.clone().with_time_limit(settings.time_limit).with_max_expansions(settings.max_expansions);
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let goal = Goal { target: task.target, hand: None };
    let n_manip = skills.iter().filter(|s| s.kind() == SkillKind::Manipulation).count();
    let mut nodes: Vec<Node> = vec![Node {
        state: start.clone(),
        parent: None,
        motion: None,
        cost: 0.0,
        depth_mobility: 0,
        trees: (0..n_manip).map(|_| None).collect(),
        spent: 0,
        validated: true,
        dead: false,
        barren: 0,
    }];
    let mut queue = BinaryHeap::new();
    let f0 = settings.w_g * shoulder_distance(ctx, &start.q, task.target);
    queue.push(Entry { f: f0, node: 0 });
    let mut ever_in_range = false;
    let mut status = Status::Exhausted;
    // The priority of a state going back into Q: the paper's f, plus w_skill per time it
    // went back for want of samples (`retries`), so that such states wait their turn.
    let priority = |n: &Node, retries: usize| {
        n.cost + settings.w_g * shoulder_distance(ctx, &n.state.q, task.target) + settings.w_e * n.spent as f64 + settings.w_skill * retries as f64
    };
    let mut refills = 0;
    'search: loop {
        // Q ran dry (every state expanded, its children all refused or failed): each live
        // state gets one more expansion, with fresh samples, a bounded number of rounds;
        // otherwise a few unlucky draws end a search that more samples would finish.
        if queue.is_empty() && refills < settings.refills {
            refills += 1;
            for (i, n) in nodes.iter().enumerate() {
                if n.validated && !in_dead_subtree(&nodes, i) {
                    queue.push(Entry { f: priority(n, n.barren + refills), node: i });
                }
            }
        }
        let Some(Entry { node: x, .. }) = queue.pop() else { break };
        if let Some(s) = stop.check(stats.expansions) {
            status = s;
            break;
        }
        if in_dead_subtree(&nodes, x) {
            continue;
        }
        stats.expansions += 1;
        if !nodes[x].validated {
            let m = nodes[x].motion.clone().expect("a child has a motion");
            // A mobility motion's (lazy) validation is mobility time.
            let t = Instant::now();
            let valid = validate_motion_skipping(m.as_ref(), &mut checker, &settings.resolution, &CHECKED_WHEN_MADE).is_ok();
            stats.time_mobility += t.elapsed();
            if !valid {
                // Dropped: its motion is not valid. Its parent may sample again (as when all
                // its samples fail), so that the search does not run dry on bad draws.
                let parent = nodes[x].parent.expect("a child has a parent");
                if nodes[parent].barren < BARREN_RETRIES {
                    nodes[parent].barren += 1;
                    queue.push(Entry { f: priority(&nodes[parent], nodes[parent].barren), node: parent });
                }
                continue;
            }
            stats.motions_valid += 1;
            nodes[x].validated = true;
        }
        let state = nodes[x].state.clone();
        let mut manip_k = 0;
        let mut requeue = false;
        let mut children = 0;
        let mut mobility_tried = false;
        for skill in skills {
            if !skill.applicable(ctx, &state) {
                if skill.kind() == SkillKind::Manipulation {
                    manip_k += 1;
                }
                continue;
            }
            match skill.kind() {
                SkillKind::Manipulation => {
                    let k = manip_k;
                    manip_k += 1;
                    let t = Instant::now();
                    stats.manipulation_expansions += 1;
                    if nodes[x].trees[k].is_none() {
                        // x_g ← σ(p_g, 1): the goal posture from this state, if in range.
                        let goal_param = Reach::position_param(task.target, None);
                        stats.motions_tried += 1;
                        match skill.instantiate(ctx, &state, &goal_param) {
                            Ok(m) => {
                                ever_in_range = true;
                                let mut goal_q = vec![0.0; state.q.len()];
                                if m.eval(1.0, &mut goal_q).is_err() || checker.check_in_mode(&goal_q, state.mode).is_err() {
                                    stats.time_manipulation += t.elapsed();
                                    continue;
                                }
                                nodes[x].trees[k] = Some(ReachTrees::new(ctx, skill.as_ref(), &state, goal_q, goal_param));
                            }
                            Err(_) => {
                                stats.time_manipulation += t.elapsed();
                                continue;
                            }
                        }
                    }
                    let trees = nodes[x].trees[k].as_mut().unwrap();
                    let before = trees.nodes();
                    let found = trees.grow(ctx, skill.as_ref(), &mut checker, settings, &mut rng, &stop, stats.expansions, &mut stats);
                    let added = trees.nodes() - before;
                    stats.rrt_nodes += added;
                    nodes[x].spent += trees.iterations_last();
                    stats.time_manipulation += t.elapsed();
                    if let Some(path) = found {
                        // The solution: the mobility skills to x, then the reach motions.
                        let mut chain = Vec::new();
                        let mut chain_nodes = Vec::new();
                        let mut n = Some(x);
                        while let Some(i) = n {
                            if let Some(m) = &nodes[i].motion {
                                chain.push(m.clone());
                                chain_nodes.push(Some(i));
                            }
                            n = nodes[i].parent;
                        }
                        chain.reverse();
                        chain_nodes.reverse();
                        // Motions already validated at the final resolution (merged ones, then
                        // the reach motions `finish` returns): the re-check skips them.
                        let mut fine: Vec<*const ()> = Vec::new();
                        let tp = Instant::now();
                        if settings.merge_mobility {
                            merge_repeats(ctx, skills, &mut checker, settings, &mut chain, &mut chain_nodes);
                            fine.extend(chain_nodes.iter().zip(&chain).filter(|(n, _)| n.is_none()).map(|(_, m)| Arc::as_ptr(m) as *const ()));
                        }
                        let edges = nodes[x].trees[k].as_ref().unwrap().edges();
                        // Shortcut, and validated at the final resolution (None: it fails there).
                        let Some(reach) = rrt::finish(ctx, skill.as_ref(), &mut checker, settings, path) else {
                            stats.time_post += tp.elapsed();
                            requeue = true;
                            continue;
                        };
                        fine.extend(reach.iter().map(|m| Arc::as_ptr(m) as *const ()));
                        let mut reach = reach.into_iter();
                        match (settings.concurrent, chain.pop(), reach.next()) {
                            (Some(from), Some(last), Some(first_reach)) => {
                                let joined = ConcurrentMotion::new(last.clone(), first_reach.clone(), from)
                                    .filter(|c| c.saving() > 0.0 && validate_motion(c, &mut checker, &settings.resolution).is_ok());
                                match joined {
                                    Some(c) => {
                                        chain.push(Arc::new(c));
                                        chain_nodes.pop(); // its motion is now part of a composite
                                    }
                                    None => chain.extend([last, first_reach]),
                                }
                            }
                            (_, last, first_reach) => chain.extend(last.into_iter().chain(first_reach)),
                        }
                        chain.extend(reach);
                        // Independent re-check at the final resolution (of what `finish` has not checked).
                        let failed = chain.iter().position(|m| {
                            !fine.contains(&(Arc::as_ptr(m) as *const ())) && validate_motion(m.as_ref(), &mut checker, &settings.final_resolution).is_err()
                        });
                        stats.time_post += tp.elapsed();
                        if let Some(i) = failed {
                            stats.recheck_failures += 1;
                            // Rare: a sample between the search's checks fails. Keep searching;
                            // a mobility motion that fails takes its state and subtree out
                            // (else the same chain would be found again and again).
                            // (A merged motion has no state, but it passed this very check.)
                            if let Some(&Some(bad)) = chain_nodes.get(i) {
                                nodes[bad].dead = true;
                                continue 'search;
                            }
                            requeue = true;
                            continue;
                        }
                        let mut t_acc = 0.0;
                        let planned = chain
                            .into_iter()
                            .map(|m| {
                                let p = PlannedSkill { start_time: t_acc, motion: m };
                                t_acc += p.duration();
                                p
                            })
                            .collect();
                        stats.tree_states = nodes.len();
                        return finish(Status::Solved, planned, stats, edges, checker.checks());
                    }
                    requeue = true;
                    if stop.check(stats.expansions).is_some() {
                        continue 'search;
                    }
                }
                SkillKind::Mobility => {
                    if !settings.mobility {
                        continue;
                    }
                    if settings.max_mobility > 0 && nodes[x].depth_mobility >= settings.max_mobility {
                        continue;
                    }
                    // Chains of one mobility skill widen the search more than they help:
                    // at most `max_repeat` in a row (0: no bound), and a skill that says a
                    // repeat is redundant not again from the mode its last motion started in.
                    if settings.max_repeat == 0 {
                        // no bound
                    } else if skill.repeat_is_redundant() {
                        // Its last motion in the chain, whatever came after, started from
                        // this support mode: the same limb would act again from the same
                        // support (a foot stepping twice while the other stands).
                        let mut n = x;
                        while let (Some(m), Some(p)) = (&nodes[n].motion, nodes[n].parent) {
                            if m.skill() == skill.name() {
                                break;
                            }
                            n = p;
                        }
                        if nodes[n].motion.as_ref().is_some_and(|m| m.skill() == skill.name() && m.start_mode() == state.mode) {
                            continue;
                        }
                    } else {
                        let mut run = 0;
                        let mut n = x;
                        while let (Some(m), Some(p)) = (&nodes[n].motion, nodes[n].parent) {
                            if m.skill() != skill.name() {
                                break;
                            }
                            run += 1;
                            n = p;
                        }
                        if run >= settings.max_repeat {
                            continue;
                        }
                    }
                    let t = Instant::now();
                    stats.mobility_expansions += 1;
                    mobility_tried = true;
                    // k2 draws; where the skill refuses most of them (its IK finds no posture
                    // within limits: up to all of the balance samples after some steps), more
                    // draws, until half of k2 motions are produced or `sample_attempts`× k2
                    // draws are spent. Drawing more everywhere widened the search for nothing.
                    let mut produced = 0;
                    let mut q_mid = vec![0.0; state.q.len()];
                    for draw in 0..settings.k2 * settings.sample_attempts.max(1) {
                        if (draw >= settings.k2 && 2 * produced >= settings.k2) || stop.check(stats.expansions).is_some() {
                            break;
                        }
                        let p: Param = skill.sample(ctx, &state, &goal, &mut rng);
                        stats.motions_tried += 1;
                        let Ok(m) = skill.instantiate(ctx, &state, &p) else { continue };
                        produced += 1;
                        let mut q1 = vec![0.0; state.q.len()];
                        // The end and the middle, before the child goes into Q (its full
                        // check waits for its expansion, which skips these): steps that end
                        // valid mostly fail mid-swing (the leg's IK, or the COM near the
                        // sole's edge with the foot up), and such children, each dropped only
                        // when expanded, had made the tail of the search (over 100 seeds,
                        // book_shelf's most expansions 8,746 -> 3,804, hoap3_marker's
                        // 7,841 -> 1,461).
                        if m.eval(CHECKED_WHEN_MADE[0], &mut q1).is_err() || checker.check_in_mode_opt(&q1, m.check_mode(CHECKED_WHEN_MADE[0])).is_err() {
                            continue;
                        }
                        if m.eval(CHECKED_WHEN_MADE[1], &mut q_mid).is_err() || checker.check_in_mode_opt(&q_mid, m.check_mode(CHECKED_WHEN_MADE[1])).is_err() {
                            continue;
                        }
                        let cost = nodes[x].cost + m.length() + settings.w_skill;
                        let child = State { q: q1, t: state.t + m.duration(), mode: m.end_mode() };
                        let f = cost + settings.w_g * shoulder_distance(ctx, &child.q, task.target);
                        nodes.push(Node {
                            state: child,
                            parent: Some(x),
                            motion: Some(Arc::from(m)),
                            cost,
                            depth_mobility: nodes[x].depth_mobility + 1,
                            trees: (0..n_manip).map(|_| None).collect(),
                            spent: 0,
                            validated: false,
                            dead: false,
                            barren: 0,
                        });
                        children += 1;
                        queue.push(Entry { f, node: nodes.len() - 1 });
                    }
                    stats.time_mobility += t.elapsed();
                }
            }
        }
        // A state whose k2 samples per mobility skill all failed goes back too, a few times
        // and each time costlier: otherwise an unlucky draw at the root ends the search as
        // if the target could never come in range.
        if children == 0 && mobility_tried && !requeue && nodes[x].barren < BARREN_RETRIES {
            nodes[x].barren += 1;
            requeue = true;
        }
        if requeue {
            queue.push(Entry { f: priority(&nodes[x], nodes[x].barren), node: x });
        }
    }
    if queue.is_empty() && status == Status::Exhausted && !ever_in_range {
        status = Status::TargetNeverInRange;
    }
    stats.tree_states = nodes.len();
    finish(status, Vec::new(), stats, Vec::new(), checker.checks())
}

/// Beyond the paper, a post-pass: two consecutive motions of one mobility skill become one
/// when the skill can give the parameter between their ends, the merged motion ends exactly
/// where the second did (same configuration and mode) and it is valid at the final
/// resolution. The greedy search often bends first and shifts the weight next; one motion
/// does both. A merged motion is not tied to a tree state (`chain_nodes` gets `None`).
fn merge_repeats(
    ctx: &Context,
    skills: &[Box<dyn Skill>],
    checker: &mut Checker,
    settings: &PlannerSettings,
    chain: &mut Vec<Arc<dyn Motion>>,
    chain_nodes: &mut Vec<Option<usize>>,
) {
    let mut i = 0;
    while i + 1 < chain.len() {
        let (a, b) = (&chain[i], &chain[i + 1]);
        let merged = (a.skill() == b.skill())
            .then(|| skills.iter().find(|s| s.name() == a.skill() && s.kind() == SkillKind::Mobility))
            .flatten()
            .and_then(|skill| {
                let from = State { q: a.start().to_vec(), t: 0.0, mode: a.start_mode() };
                let mut end_b = vec![0.0; from.q.len()];
                b.eval(1.0, &mut end_b).ok()?;
                let p = skill.param_between(ctx, &from, &end_b)?;
                let m = skill.instantiate(ctx, &from, &p).ok()?;
                let mut end = vec![0.0; end_b.len()];
                m.eval(1.0, &mut end).ok()?;
                let same = m.end_mode() == b.end_mode() && end.iter().zip(&end_b).all(|(x, y)| (x - y).abs() <= 1e-9);
                (same && validate_motion(m.as_ref(), checker, &settings.final_resolution).is_ok()).then(|| Arc::<dyn Motion>::from(m))
            });
        match merged {
            Some(m) => {
                chain[i] = m;
                chain.remove(i + 1);
                chain_nodes[i] = None;
                chain_nodes.remove(i + 1);
            }
            None => i += 1,
        }
    }
}

fn in_dead_subtree(nodes: &[Node], mut x: usize) -> bool {
    loop {
        if nodes[x].dead {
            return true;
        }
        match nodes[x].parent {
            Some(p) => x = p,
            None => return false,
        }
    }
}

/// Distance from the target to the shoulders' mid-point (the paper's d_g).
pub fn shoulder_distance(ctx: &Context, q: &[f64], target: DVec3) -> f64 {
    let h = &*ctx.humanoid;
    // The arm base frames are on the chest; the shoulder centres are offset from them.
    let on_base_body = |arm: LimbName, p: DVec3| h.body_pose_of(q, h.frames[h.limb(arm).base_frame].body).transform_point(p);
    let mid = match (ctx.ik.chain(LimbName::LeftArm).spherical_summary(), ctx.ik.chain(LimbName::RightArm).spherical_summary()) {
        (Some((sl, _)), Some((sr, _))) => 0.5 * (on_base_body(LimbName::LeftArm, sl) + on_base_body(LimbName::RightArm, sr)),
        _ => 0.5 * (h.frame_pose_of(q, h.limb(LimbName::LeftArm).base_frame).translation + h.frame_pose_of(q, h.limb(LimbName::RightArm).base_frame).translation),
    };
    (target - mid).length()
}
