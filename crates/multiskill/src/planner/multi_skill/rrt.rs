//! The bidirectional RRT in a manipulation skill's parameter space (paper §3: "every
//! expansion toward a sampled landmark implies a re-instantiation and application of the
//! skill"). Landmarks are the skill's parameters (a reach's: palm position and orbit angle);
//! the skill gives their metric and steering, the problem's sampler draws them. One tree
//! grows from the current posture, one from the goal posture; every edge is a motion made by
//! the skill and validated.

use std::sync::Arc;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::math::DVec3;
use crate::planner::{LandmarkSampler, LandmarkStream, PlanStats, PlannerSettings, StopCondition, TreeSide};
use crate::skills::{validate_motion_until, Context, Goal, Motion, MotionFailure, Param, Skill, State};
use crate::validity::{Checker, Mode};

struct RNode {
    landmark: Param,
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
    fn new(landmark: Param, q: Vec<f64>, parent: Option<usize>, motion: Option<Arc<dyn Motion>>) -> RNode {
        let edge_valid = motion.is_none();
        RNode { landmark, q, parent, motion, edge_valid, dead: false }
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

/// What one growth of the trees works with, besides the skill: the checker of manipulation
/// motions, the settings, the search's random stream, its stop condition (and expansions so
/// far), and its counters.
pub struct GrowEnv<'a, 'c> {
    pub checker: &'a mut Checker<'c>,
    pub settings: &'a PlannerSettings,
    pub rng: &'a mut ChaCha8Rng,
    pub stop: &'a StopCondition,
    pub expansions: usize,
    pub stats: &'a mut PlanStats,
}

/// The two trees of one manipulation search, kept with their state between expansions.
///
/// Validation is lazy: a new node's end posture is checked when it is added, and the motions
/// of a path are validated only when the trees connect through it. The start tree's motions
/// are validated once (then marked); the path's remaining motions run forward from the start
/// side through the goal tree's landmarks, and are made and validated at the connection (the
/// goal tree's own motions, grown backwards from the goal, are never part of a path, so they
/// are never validated as motions). An invalid edge cuts off the subtree below it.
pub struct ManipulationTrees {
    start: Vec<RNode>,
    goal: Vec<RNode>,
    mode: Mode,
    t: f64,
    iterations: usize,
    last_iterations: usize,
    lazy: LazyStats,
    /// This search's landmarks, from the problem's sampler.
    landmarks: Box<dyn LandmarkStream>,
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

impl ManipulationTrees {
    /// The trees of a search from `state` to the goal posture `goal_q` (which meets `goal`),
    /// drawing their landmarks from `sampler`, steering `step` at most.
    pub fn new(ctx: &Context, skill: &dyn Skill, state: &State, goal_q: Vec<f64>, goal: &Goal, sampler: &dyn LandmarkSampler, step: f64) -> ManipulationTrees {
        let root = RNode::new(skill.landmark_of(ctx, &state.q, None), state.q.clone(), None, None);
        let groot = RNode::new(skill.landmark_of(ctx, &goal_q, Some(goal)), goal_q, None, None);
        let landmarks = sampler.stream(ctx, skill, state, goal, step);
        ManipulationTrees { start: vec![root], goal: vec![groot], mode: state.mode, t: state.t, iterations: 0, last_iterations: 0, lazy: LazyStats::default(), landmarks }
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

    /// Segments (child, parent) of both trees (cut-off subtrees left out), drawn between
    /// the positions of the skill's effector frame (the palm) in the nodes' postures.
    pub fn edges(&self, ctx: &Context, skill: &dyn Skill) -> Vec<(DVec3, DVec3)> {
        let Some(frame) = skill.effector_frame(ctx) else { return Vec::new() };
        let at = |n: &RNode| ctx.humanoid.frame_pose_of(&n.q, frame).translation;
        let mut e = Vec::new();
        for tree in [&self.start, &self.goal] {
            for n in tree.iter().filter(|n| !n.dead) {
                if let Some(p) = n.parent {
                    e.push((at(n), at(&tree[p])));
                }
            }
        }
        e
    }

    fn state(&self, q: &[f64]) -> State {
        State { q: q.to_vec(), t: self.t, mode: self.mode }
    }

    /// A motion of the skill from configuration `q` to a landmark, whose end posture is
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
        target: &Param,
        full: bool,
        stop: &StopCondition,
    ) -> Option<(Arc<dyn Motion>, Vec<f64>)> {
        stats.motions_tried += 1;
        let m = skill.instantiate(ctx, &self.state(q), target).ok()?;
        let mut end = vec![0.0; q.len()];
        m.eval(1.0, &mut end).ok()?;
        if full {
            validate_motion_until(m.as_ref(), checker, &settings.reach_resolution, &[], &|| stop.interrupted()).ok()?;
            stats.motions_valid += 1;
        } else {
            crate::skills::check_sample(checker, m.as_ref(), &end, 1.0).ok()?;
        }
        Some((Arc::from(m), end))
    }

    fn nearest(ctx: &Context, skill: &dyn Skill, tree: &[RNode], to: &Param) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (i, n) in tree.iter().enumerate() {
            if n.dead {
                continue;
            }
            let d = skill.param_distance(ctx, &n.landmark, to);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// Grows the trees by `settings.k1` extensions; on a connection, the reach motions from
    /// the start posture to the goal posture, every one validated at the search resolution
    /// (`settings.reach_resolution`).
    pub fn grow(&mut self, ctx: &Context, skill: &dyn Skill, env: &mut GrowEnv<'_, '_>) -> Option<Vec<Arc<dyn Motion>>> {
        let settings = env.settings;
        self.last_iterations = 0;
        // A direct reach first, the first time: most easy tasks need nothing else.
        if self.iterations == 0 {
            self.iterations += 1;
            self.last_iterations += 1;
            let g = self.goal[0].landmark.clone();
            if let Some((m, _)) = self.motion(ctx, skill, env.checker, settings, env.stats, &self.start[0].q.clone(), &g, true, env.stop) {
                return Some(vec![m]);
            }
        }
        for _ in 0..settings.k1 {
            if env.stop.check(env.expansions).is_some() {
                return None;
            }
            self.iterations += 1;
            self.last_iterations += 1;
            let grow_start = self.iterations % 2 == 0;
            let side = if grow_start { TreeSide::Start } else { TreeSide::Goal };
            // Landmark: the other tree's newest node (connect bias), or the sampler's.
            let drawn = !env.rng.random_bool(settings.connect_bias);
            let landmark = if drawn {
                let d = self.landmarks.draw(ctx, skill, side, env.rng);
                if d.guided {
                    env.stats.landmarks_guided += 1;
                } else {
                    env.stats.landmarks_uniform += 1;
                }
                d.landmark
            } else {
                let other = if grow_start { &self.goal } else { &self.start };
                other.iter().rev().find(|n| !n.dead).expect("a root is never cut off").landmark.clone()
            };
            let tree = if grow_start { &self.start } else { &self.goal };
            let near = Self::nearest(ctx, skill, tree, &landmark);
            let target = skill.steer(ctx, &tree[near].landmark, &landmark, settings.rrt_step);
            let q_near = tree[near].q.clone();
            let grown = self.motion(ctx, skill, env.checker, settings, env.stats, &q_near, &target, false, env.stop);
            if drawn {
                self.landmarks.outcome(ctx, skill, side, grown.as_ref().map(|_| &target));
            }
            let Some((m, q_new)) = grown else { continue };
            self.lazy.nodes_added += 1;
            let node = RNode::new(target, q_new, Some(near), grow_start.then_some(m));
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
                (new_idx, Self::nearest(ctx, skill, &self.goal, &self.start[new_idx].landmark))
            } else {
                (Self::nearest(ctx, skill, &self.start, &self.goal[new_idx].landmark), new_idx)
            };
            if skill.param_distance(ctx, &self.start[s_idx].landmark, &self.goal[g_idx].landmark) > 2.0 * settings.rrt_step {
                continue;
            }
            if let Some(path) = self.connect(ctx, skill, env.checker, settings, env.stats, s_idx, g_idx, env.stop) {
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
        stop: &StopCondition,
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
                if let Err(f) = validate_motion_until(m.as_ref(), checker, &settings.reach_resolution, &[], &|| stop.interrupted()) {
                    if matches!(f, MotionFailure::Interrupted { .. }) {
                        return None; // out of time: the edge is neither valid nor cut
                    }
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
            let target = self.goal[i].landmark.clone();
            self.lazy.forward_motions += 1;
            let Some((m, end)) = self.motion(ctx, skill, checker, settings, stats, &q, &target, true, stop) else {
                if stop.interrupted() {
                    return None; // the check may have been cut short: cut nothing off
                }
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

