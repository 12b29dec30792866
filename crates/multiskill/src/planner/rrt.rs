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
}

/// The two trees of one manipulation search, kept with their state between expansions.
pub struct ReachTrees {
    start: Vec<RNode>,
    goal: Vec<RNode>,
    mode: Mode,
    t: f64,
    arm_frame: usize,
    iterations: usize,
    last_iterations: usize,
}

fn dist(a: (DVec3, f64), b: (DVec3, f64)) -> f64 {
    (a.0 - b.0).length() + PSI_WEIGHT * wrap_angle(a.1 - b.1).abs()
}

impl ReachTrees {
    pub fn new(ctx: &Context, skill: &dyn Skill, state: &State, goal_q: Vec<f64>, _goal_param: Param) -> ReachTrees {
        let h = &*ctx.humanoid;
        let arm = reach_arm(skill);
        let frame = h.limb(arm).end_frame;
        let palm = |q: &[f64]| h.frame_pose(&h.fk(q), frame).translation;
        let psi = |q: &[f64]| ctx.ik.orbit_angle_for(arm, q, true).unwrap_or(0.0);
        let root = RNode { pos: palm(&state.q), psi: psi(&state.q), q: state.q.clone(), parent: None, motion: None };
        let groot = RNode { pos: palm(&goal_q), psi: psi(&goal_q), q: goal_q, parent: None, motion: None };
        ReachTrees { start: vec![root], goal: vec![groot], mode: state.mode, t: state.t, arm_frame: frame, iterations: 0, last_iterations: 0 }
    }

    pub fn nodes(&self) -> usize {
        self.start.len() + self.goal.len()
    }

    /// Extensions tried in the last call to `grow`.
    pub fn iterations_last(&self) -> usize {
        self.last_iterations
    }

    /// Palm segments (child, parent) of both trees.
    pub fn edges(&self) -> Vec<(DVec3, DVec3)> {
        let mut e = Vec::new();
        for tree in [&self.start, &self.goal] {
            for n in tree {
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

    /// A validated reach motion from configuration `q` to landmark (pos, psi).
    fn motion(
        &self,
        ctx: &Context,
        skill: &dyn Skill,
        checker: &mut Checker,
        settings: &PlannerSettings,
        stats: &mut PlanStats,
        q: &[f64],
        target: (DVec3, f64),
    ) -> Option<(Arc<dyn Motion>, Vec<f64>)> {
        stats.motions_tried += 1;
        let m = skill.instantiate(ctx, &self.state(q), &Reach::position_param(target.0, Some(target.1))).ok()?;
        validate_motion(m.as_ref(), checker, &settings.resolution).ok()?;
        stats.motions_valid += 1;
        let mut end = vec![0.0; q.len()];
        m.eval(1.0, &mut end).ok()?;
        Some((Arc::from(m), end))
    }

    fn nearest(tree: &[RNode], to: (DVec3, f64)) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (i, n) in tree.iter().enumerate() {
            let d = dist((n.pos, n.psi), to);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// Grows the trees by `settings.k1` extensions; on a connection, the reach motions from
    /// the start posture to the goal posture.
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
            if let Some((m, _)) = self.motion(ctx, skill, checker, settings, stats, &self.start[0].q.clone(), g) {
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
                let n = other.last().unwrap();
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
            let Some((m, q_new)) = self.motion(ctx, skill, checker, settings, stats, &q_near, target) else { continue };
            let node = RNode { pos: target.0, psi: target.1, q: q_new, parent: Some(near), motion: grow_start.then_some(m) };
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
    /// then forward motions from `s` through `g` and its ancestors to the goal root.
    #[allow(clippy::too_many_arguments)]
    fn connect(
        &self,
        ctx: &Context,
        skill: &dyn Skill,
        checker: &mut Checker,
        settings: &PlannerSettings,
        stats: &mut PlanStats,
        s: usize,
        g: usize,
    ) -> Option<Vec<Arc<dyn Motion>>> {
        let mut path = Vec::new();
        let mut n = Some(s);
        while let Some(i) = n {
            if let Some(m) = &self.start[i].motion {
                path.push(m.clone());
            }
            n = self.start[i].parent;
        }
        path.reverse();
        let mut q = self.start[s].q.clone();
        let mut n = Some(g);
        while let Some(i) = n {
            let node = &self.goal[i];
            let (m, end) = self.motion(ctx, skill, checker, settings, stats, &q, (node.pos, node.psi))?;
            path.push(m);
            q = end;
            n = node.parent;
        }
        let _ = self.arm_frame;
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

/// Greedy shortcutting of a reach path: from each waypoint, the farthest later waypoint that
/// one valid reach motion gets to replaces the motions between.
pub fn shortcut(ctx: &Context, skill: &dyn Skill, checker: &mut Checker, settings: &PlannerSettings, path: Vec<Arc<dyn Motion>>) -> Vec<Arc<dyn Motion>> {
    if path.len() < 2 {
        return path;
    }
    let mode = path[0].start_mode();
    let mut out: Vec<Arc<dyn Motion>> = Vec::new();
    let mut q = path[0].start().to_vec();
    let mut i = 0;
    while i < path.len() {
        let mut advanced = false;
        for j in (i + 1..path.len()).rev() {
            let p = *path[j].param();
            let st = State { q: q.clone(), t: 0.0, mode };
            let Ok(m) = skill.instantiate(ctx, &st, &p) else { continue };
            if validate_motion(m.as_ref(), checker, &settings.resolution).is_ok() {
                let mut end = vec![0.0; q.len()];
                if m.eval(1.0, &mut end).is_ok() {
                    out.push(Arc::from(m));
                    q = end;
                    i = j + 1;
                    advanced = true;
                    break;
                }
            }
        }
        if !advanced {
            // Keep the original motion, re-made from where we are.
            let p = *path[i].param();
            let st = State { q: q.clone(), t: 0.0, mode };
            match skill.instantiate(ctx, &st, &p) {
                Ok(m) if validate_motion(m.as_ref(), checker, &settings.resolution).is_ok() => {
                    let mut end = vec![0.0; q.len()];
                    let _ = m.eval(1.0, &mut end);
                    out.push(Arc::from(m));
                    q = end;
                }
                _ => return path, // cannot re-make it: keep the path as found
            }
            i += 1;
        }
    }
    out
}
