//! The bidirectional RRT in the reaching skill's parameter space (paper §3: "every expansion
//! toward a sampled landmark implies a re-instantiation and application of the skill").
//! Landmarks are (palm position, orbit angle); one tree grows from the current posture, one
//! from the goal posture; every edge is a reach motion made by the skill and validated.

use std::sync::Arc;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::{PlanStats, PlannerSettings, StopCondition};
use crate::ik::subproblems::wrap_angle;
use crate::math::DVec3;
use crate::skills::{validate_motion, Context, Goal, Motion, Param, Reach, Skill, State};
use crate::validity::{Checker, Mode};

/// Metres per radian of orbit angle in the landmark metric.
const PSI_WEIGHT: f64 = 0.05;

struct RNode {
    pos: DVec3,
    psi: f64,
    q: Vec<f64>,
    parent: Option<usize>,
    /// Start tree: the motion from the parent to this node.
    motion: Option<Arc<dyn Motion>>,
    /// Start tree: the motion from the parent has been validated (lazily, when a path
    /// through it was a candidate). Roots and goal-tree nodes: true.
    edge_valid: bool,
    /// Cut off: an edge on its way to the root was found invalid.
    dead: bool,
}

impl RNode {
    fn new(pos: DVec3, psi: f64, q: Vec<f64>, parent: Option<usize>, motion: Option<Arc<dyn Motion>>) -> RNode {
        let edge_valid = motion.is_none();
        RNode { pos, psi, q, parent, motion, edge_valid, dead: false }
    }
}

/// Counters of the lazy validation of one pair of trees.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LazyStats {
    /// Nodes added with only their end posture checked.
    pub nodes_added: usize,
    /// Start-tree edges (whole motions) validated when a path through them was a candidate;
    /// each at most once.
    pub edges_validated: usize,
    /// Forward motions through the goal tree made and validated at connections.
    pub forward_motions: usize,
    /// Edges found invalid, of either kind (their subtree was cut off).
    pub edges_invalid: usize,
    /// Candidate paths (tree connections) tried.
    pub connections: usize,
}

/// The two trees of one manipulation search, kept with their state between expansions.
///
/// Validation is lazy: a new node's end posture is checked when it is added, and the motions
/// of a path are validated only when the trees connect through it. The start tree's motions
/// are validated once (then marked); the path's remaining motions run forward from the start
/// side through the goal tree's landmarks, and are made and validated at the connection (the
/// goal tree's own motions, grown backwards from the goal, are never part of a path, so they
/// are never validated as motions). An invalid edge cuts off the subtree below it.
pub struct ReachTrees {
    start: Vec<RNode>,
    goal: Vec<RNode>,
    mode: Mode,
    t: f64,
    iterations: usize,
    last_iterations: usize,
    lazy: LazyStats,
}

fn dist(a: (DVec3, f64), b: (DVec3, f64)) -> f64 {
    (a.0 - b.0).length() + PSI_WEIGHT * wrap_angle(a.1 - b.1).abs()
}

/// Marks node `i` and its descendants dead (children come after their parents).
fn cut_off(tree: &mut [RNode], i: usize) {
    tree[i].dead = true;
    for k in i + 1..tree.len() {
        if let Some(p) = tree[k].parent {
            if tree[p].dead {
                tree[k].dead = true;
            }
        }
    }
}

impl ReachTrees {
    pub fn new(ctx: &Context, skill: &dyn Skill, state: &State, goal_q: Vec<f64>, _goal_param: Param) -> ReachTrees {
        let h = &*ctx.humanoid;
        let arm = reach_arm(skill);
        let frame = h.limb(arm).end_frame;
        let palm = |q: &[f64]| h.frame_pose_of(q, frame).translation;
        let psi = |q: &[f64]| ctx.ik.orbit_angle_for(arm, q, true).unwrap_or(0.0);
        let root = RNode::new(palm(&state.q), psi(&state.q), state.q.clone(), None, None);
        let groot = RNode::new(palm(&goal_q), psi(&goal_q), goal_q, None, None);
        ReachTrees { start: vec![root], goal: vec![groot], mode: state.mode, t: state.t, iterations: 0, last_iterations: 0, lazy: LazyStats::default() }
    }

    pub fn nodes(&self) -> usize {
        self.start.len() + self.goal.len()
    }

    /// Extensions tried in the last call to `grow`.
    pub fn iterations_last(&self) -> usize {
        self.last_iterations
    }

    /// The lazy validation's counters so far.
    pub fn lazy_stats(&self) -> LazyStats {
        self.lazy
    }

    /// Palm segments (child, parent) of both trees (cut-off subtrees left out).
    pub fn edges(&self) -> Vec<(DVec3, DVec3)> {
        let mut e = Vec::new();
        for tree in [&self.start, &self.goal] {
            for n in tree.iter().filter(|n| !n.dead) {
                if let Some(p) = n.parent {
                    e.push((n.pos, tree[p].pos));
                }
            }
        }
        e
    }

    fn state(&self, q: &[f64]) -> State {
        State { q: q.to_vec(), t: self.t, mode: self.mode }
    }

    /// A reach motion from configuration `q` to landmark (pos, psi) whose end posture is
    /// valid, and that end posture; `full`: the whole motion validated.
    #[allow(clippy::too_many_arguments)]
    fn motion(
        &self,
        ctx: &Context,
        skill: &dyn Skill,
        checker: &mut Checker,
        settings: &PlannerSettings,
        stats: &mut PlanStats,
        q: &[f64],
        target: (DVec3, f64),
        full: bool,
    ) -> Option<(Arc<dyn Motion>, Vec<f64>)> {
        stats.motions_tried += 1;
        let m = skill.instantiate(ctx, &self.state(q), &Reach::position_param(target.0, Some(target.1))).ok()?;
        let mut end = vec![0.0; q.len()];
        m.eval(1.0, &mut end).ok()?;
        if full {
            validate_motion(m.as_ref(), checker, &settings.reach_resolution).ok()?;
            stats.motions_valid += 1;
        } else {
            checker.check_in_mode_opt(&end, m.check_mode(1.0)).ok()?;
        }
        Some((Arc::from(m), end))
    }

    fn nearest(tree: &[RNode], to: (DVec3, f64)) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (i, n) in tree.iter().enumerate() {
            if n.dead {
                continue;
            }
            let d = dist((n.pos, n.psi), to);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// Grows the trees by `settings.k1` extensions; on a connection, the reach motions from
    /// the start posture to the goal posture, every one validated at the search resolution
    /// (`settings.reach_resolution`).
    #[allow(clippy::too_many_arguments)]
    pub fn grow(
        &mut self,
        ctx: &Context,
        skill: &dyn Skill,
        checker: &mut Checker,
        settings: &PlannerSettings,
        rng: &mut ChaCha8Rng,
        stop: &StopCondition,
        expansions: usize,
        stats: &mut PlanStats,
    ) -> Option<Vec<Arc<dyn Motion>>> {
        self.last_iterations = 0;
        // A direct reach first, the first time: most easy tasks need nothing else.
        if self.iterations == 0 {
            self.iterations += 1;
            self.last_iterations += 1;
            let g = (self.goal[0].pos, self.goal[0].psi);
            if let Some((m, _)) = self.motion(ctx, skill, checker, settings, stats, &self.start[0].q.clone(), g, true) {
                return Some(vec![m]);
            }
        }
        let root_state = self.state(&self.start[0].q);
        let goal = Goal { target: self.goal[0].pos, hand: None };
        for _ in 0..settings.k1 {
            if stop.check(expansions).is_some() {
                return None;
            }
            self.iterations += 1;
            self.last_iterations += 1;
            let grow_start = self.iterations % 2 == 0;
            // Landmark: the other tree's newest node (connect bias), or a sample of the skill.
            let landmark = if rng.random_bool(settings.connect_bias) {
                let other = if grow_start { &self.goal } else { &self.start };
                let n = other.iter().rev().find(|n| !n.dead).expect("a root is never cut off");
                (n.pos, n.psi)
            } else {
                let p = skill.sample(ctx, &root_state, &goal, rng);
                (DVec3::new(p.values[0], p.values[1], p.values[2]), p.values[3])
            };
            let tree = if grow_start { &self.start } else { &self.goal };
            let near = Self::nearest(tree, landmark);
            let from = (tree[near].pos, tree[near].psi);
            let d = (landmark.0 - from.0).length();
            let frac = if d > settings.rrt_step { settings.rrt_step / d } else { 1.0 };
            let target = (from.0.lerp(landmark.0, frac), wrap_angle(from.1 + frac * wrap_angle(landmark.1 - from.1)));
            let q_near = tree[near].q.clone();
            let Some((m, q_new)) = self.motion(ctx, skill, checker, settings, stats, &q_near, target, false) else { continue };
            self.lazy.nodes_added += 1;
            let node = RNode::new(target.0, target.1, q_new, Some(near), grow_start.then_some(m));
            let new_idx;
            if grow_start {
                self.start.push(node);
                new_idx = self.start.len() - 1;
            } else {
                self.goal.push(node);
                new_idx = self.goal.len() - 1;
            }
            // Connect: a motion from the start-tree side to the goal-tree side.
            let (s_idx, g_idx) = if grow_start {
                let n = &self.start[new_idx];
                (new_idx, Self::nearest(&self.goal, (n.pos, n.psi)))
            } else {
                let n = &self.goal[new_idx];
                (Self::nearest(&self.start, (n.pos, n.psi)), new_idx)
            };
            let (sn, gn) = (&self.start[s_idx], &self.goal[g_idx]);
            if dist((sn.pos, sn.psi), (gn.pos, gn.psi)) > 2.0 * settings.rrt_step {
                continue;
            }
            if let Some(path) = self.connect(ctx, skill, checker, settings, stats, s_idx, g_idx) {
                return Some(path);
            }
        }
        None
    }

    /// The path through start node `s` and goal node `g`: the start tree's motions to `s`,
    /// then forward motions from `s` through `g` and its ancestors to the goal root. Every
    /// motion is validated here (the start tree's once); an invalid one cuts off its subtree.
    #[allow(clippy::too_many_arguments)]
    fn connect(
        &mut self,
        ctx: &Context,
        skill: &dyn Skill,
        checker: &mut Checker,
        settings: &PlannerSettings,
        stats: &mut PlanStats,
        s: usize,
        g: usize,
    ) -> Option<Vec<Arc<dyn Motion>>> {
        self.lazy.connections += 1;
        let mut chain = Vec::new();
        let mut n = Some(s);
        while let Some(i) = n {
            if self.start[i].motion.is_some() {
                chain.push(i);
            }
            n = self.start[i].parent;
        }
        chain.reverse();
        // The start tree's edges, from the root: the first invalid one cuts its subtree off.
        let mut path = Vec::with_capacity(chain.len() + 4);
        for &i in &chain {
            let m = self.start[i].motion.clone().expect("a start-tree edge has its motion");
            if !self.start[i].edge_valid {
                self.lazy.edges_validated += 1;
                if validate_motion(m.as_ref(), checker, &settings.reach_resolution).is_err() {
                    self.lazy.edges_invalid += 1;
                    cut_off(&mut self.start, i);
                    return None;
                }
                stats.motions_valid += 1;
                self.start[i].edge_valid = true;
            }
            path.push(m);
        }
        // Forward through the goal tree: the motion into `g` is the connection itself; one
        // from a goal node into its parent that fails cuts that node's subtree off.
        let mut q = self.start[s].q.clone();
        let mut prev: Option<usize> = None;
        let mut n = Some(g);
        while let Some(i) = n {
            let target = (self.goal[i].pos, self.goal[i].psi);
            self.lazy.forward_motions += 1;
            let Some((m, end)) = self.motion(ctx, skill, checker, settings, stats, &q, target, true) else {
                if let Some(c) = prev {
                    self.lazy.edges_invalid += 1;
                    cut_off(&mut self.goal, c);
                }
                return None;
            };
            path.push(m);
            q = end;
            prev = Some(i);
            n = self.goal[i].parent;
        }
        Some(path)
    }
}

/// The arm a reach skill moves (its name says it).
fn reach_arm(skill: &dyn Skill) -> crate::model::LimbName {
    if skill.name().contains("left") {
        crate::model::LimbName::LeftArm
    } else {
        crate::model::LimbName::RightArm
    }
}

/// The reach part of a plan, ready to return: shortcut (when `settings.shortcut`) and every
/// motion validated at the final resolution (`settings.final_resolution`), or `None` when a
/// motion of the path fails that check (the search then goes on).
///
/// Greedy shortcutting: from each waypoint, the farthest later waypoint that one valid reach
/// motion gets to replaces the motions between. A candidate is screened at the search
/// resolution (`settings.reach_resolution`) before its final check (most fail, and fail sooner there); a motion of the
/// path that is kept unchanged is not re-made. Each returned motion is checked at the final
/// resolution exactly once. `path` is one from [`ReachTrees::grow`]: when it has more than
/// one motion, grow has found the direct reach from its start to its end not valid, so that
/// shortcut (the same motion, made the same way) is not tried again.
pub fn finish(ctx: &Context, skill: &dyn Skill, checker: &mut Checker, settings: &PlannerSettings, path: Vec<Arc<dyn Motion>>) -> Option<Vec<Arc<dyn Motion>>> {
    let fine = |m: &dyn Motion, checker: &mut Checker| validate_motion(m, checker, &settings.final_resolution).is_ok();
    if !settings.shortcut || path.len() < 2 {
        return path.iter().all(|m| fine(m.as_ref(), checker)).then_some(path);
    }
    let mode = path[0].start_mode();
    let mut out: Vec<Arc<dyn Motion>> = Vec::new();
    let mut q = path[0].start().to_vec();
    let mut end = vec![0.0; q.len()];
    let mut i = 0;
    while i < path.len() {
        let mut advanced = false;
        for j in (i + 1..path.len()).rev() {
            if i == 0 && j == path.len() - 1 {
                continue; // the direct reach: known not valid
            }
            let st = State { q: q.clone(), t: 0.0, mode };
            let Ok(m) = skill.instantiate(ctx, &st, path[j].param()) else { continue };
            if m.eval(1.0, &mut end).is_ok() && validate_motion(m.as_ref(), checker, &settings.reach_resolution).is_ok() && fine(m.as_ref(), checker) {
                out.push(Arc::from(m));
                std::mem::swap(&mut q, &mut end);
                i = j + 1;
                advanced = true;
                break;
            }
        }
        if !advanced {
            // Keep the path's motion: itself when it starts where we are, else re-made.
            let m: Arc<dyn Motion> = if path[i].start() == q.as_slice() {
                path[i].clone()
            } else {
                let st = State { q: q.clone(), t: 0.0, mode };
                let m = skill.instantiate(ctx, &st, path[i].param()).ok()?;
                if validate_motion(m.as_ref(), checker, &settings.reach_resolution).is_err() {
                    return None;
                }
                Arc::from(m)
            };
            if !fine(m.as_ref(), checker) {
                return None;
            }
            m.eval(1.0, &mut end).ok()?;
            std::mem::swap(&mut q, &mut end);
            out.push(m);
            i += 1;
        }
    }
    Some(out)
}
