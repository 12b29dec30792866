//! The search tree T and the priority queue Q of Algorithm 1.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::sync::Arc;

use super::rrt::ManipulationTrees;
use crate::footsteps::{BodyFootprint, GoalDistance};
use crate::math::DVec3;
use crate::model::LimbName;
use crate::skills::{Context, Motion, State};

/// A state of T: how it was reached, and the manipulation searches attached to it.
pub(super) struct Node {
    pub state: State,
    pub parent: Option<usize>,
    pub motion: Option<Arc<dyn Motion>>,
    /// The skill (index into the problem's skills) whose motion led here.
    pub skill: Option<usize>,
    /// Cost-to-come: summed motion lengths and per-skill costs.
    pub cost: f64,
    pub depth_mobility: usize,
    /// Manipulation searches attached to this state, by skill index (kept between expansions).
    pub trees: Vec<Option<ManipulationTrees>>,
    /// RRT extensions spent from this state (the paper's n in w_e·n).
    pub spent: usize,
    /// Manipulation expansions of this state (its trees grown), bounded per refill round
    /// (`PlannerSettings::reach_rounds`).
    pub reach_expansions: usize,
    /// Whether the motion from the parent has been validated. Mobility children are checked
    /// at their end and middle when generated and in full only before something is built on
    /// them: a child of theirs expanded, a reach grown from them (lazy validation: most are
    /// leaves, never checked in full); the plan only ever contains validated motions.
    pub validated: bool,
    /// Whether the state has been popped and expanded (a refill puts such states back).
    pub expanded: bool,
    /// Its motion failed its full check or the final re-check: the state and its subtree are
    /// out of the search.
    pub dead: bool,
    /// Times this state went back into Q because its mobility samples failed: none was
    /// valid at its end, or a child's motion failed validation.
    pub barren: usize,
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

/// T and Q.
pub(super) struct Tree {
    pub nodes: Vec<Node>,
    queue: BinaryHeap<Entry>,
    n_skills: usize,
}

impl Tree {
    /// T with the start state alone, in Q with priority `f0`.
    pub fn new(start: State, n_skills: usize, f0: f64) -> Tree {
        let mut t = Tree { nodes: Vec::new(), queue: BinaryHeap::new(), n_skills };
        t.nodes.push(t.node(start, None, None, None, 0.0, 0, true));
        t.push(0, f0);
        t
    }

    #[allow(clippy::too_many_arguments)]
    fn node(&self, state: State, parent: Option<usize>, motion: Option<Arc<dyn Motion>>, skill: Option<usize>, cost: f64, depth_mobility: usize, validated: bool) -> Node {
        let trees = (0..self.n_skills).map(|_| None).collect();
        Node { state, parent, motion, skill, cost, depth_mobility, trees, spent: 0, reach_expansions: 0, validated, expanded: false, dead: false, barren: 0 }
    }

    /// Adds a child of `parent` reached by `motion` of skill `skill` (not validated yet) and
    /// queues it with priority `f`.
    pub fn add_child(&mut self, parent: usize, state: State, motion: Arc<dyn Motion>, skill: usize, cost: f64, f: f64) {
        let depth = self.nodes[parent].depth_mobility + 1;
        let n = self.node(state, Some(parent), Some(motion), Some(skill), cost, depth, false);
        self.nodes.push(n);
        self.push(self.nodes.len() - 1, f);
    }

    pub fn push(&mut self, node: usize, f: f64) {
        self.queue.push(Entry { f, node });
    }

    pub fn pop(&mut self) -> Option<usize> {
        self.queue.pop().map(|e| e.node)
    }

    pub fn queue_is_empty(&self) -> bool {
        self.queue.is_empty()
    }

    pub fn in_dead_subtree(&self, mut x: usize) -> bool {
        loop {
            if self.nodes[x].dead {
                return true;
            }
            match self.nodes[x].parent {
                Some(p) => x = p,
                None => return false,
            }
        }
    }

    /// The states from the root to `x`, root first.
    pub fn path_to(&self, x: usize) -> Vec<usize> {
        let mut path = Vec::new();
        let mut n = Some(x);
        while let Some(i) = n {
            path.push(i);
            n = self.nodes[i].parent;
        }
        path.reverse();
        path
    }

    /// The states on the way back from `x` (x first) that were reached by a motion.
    pub fn ancestors_by_motion(&self, x: usize) -> impl Iterator<Item = &Node> + '_ {
        let mut n = Some(x);
        std::iter::from_fn(move || {
            let node = &self.nodes[n?];
            node.motion.as_ref()?;
            n = node.parent;
            Some(node)
        })
    }
}

/// Distance from the target to the shoulders' mid-point (the paper's d_g).
pub fn shoulder_distance(ctx: &Context, q: &[f64], target: DVec3) -> f64 {
    (target - shoulder_mid(ctx, q)).length()
}

fn shoulder_mid(ctx: &Context, q: &[f64]) -> DVec3 {
    let h = &*ctx.humanoid;
    // The arm base frames are on the chest; the shoulder centres (a numeric arm's first
    // joint, `LimbChain::centre_and_reach`) are offset from them, on the same body.
    let centre = |arm: LimbName| h.body_pose_of(q, h.frames[h.limb(arm).base_frame].body).transform_point(ctx.ik.chain(arm).centre_and_reach().0);
    0.5 * (centre(LimbName::LeftArm) + centre(LimbName::RightArm))
}

/// d_g with the floor's geodesic distance for its horizontal part (`GoalDistance`): the
/// way round an obstacle, not through it; the paper's d_g where nothing is in the way, or
/// without a floor field.
pub fn goal_distance(ctx: &Context, floor: Option<&GoalDistance>, q: &[f64], target: DVec3) -> f64 {
    let d = target - shoulder_mid(ctx, q);
    match floor {
        None => d.length(),
        Some(f) => {
            let mid = target.truncate() - d.truncate();
            f.horizontal(mid).hypot(d.z)
        }
    }
}

/// The floor field of a problem's goal, for `goal_distance`: the body's footprint standing,
/// the longer arm's reach; `None` when no obstacle stands in the straight way.
/// It gives up (the straight d_g) when `interrupted` says so: a far goal's field is
/// millions of cells, and the planner's time limit covers it.
pub fn floor_field(ctx: &Context, start: &[f64], target: DVec3, interrupted: Box<dyn Fn() -> bool + Send + Sync>) -> Option<GoalDistance> {
    let h = &*ctx.humanoid;
    let leg = ctx.ik.chain(LimbName::LeftLeg).length().min(ctx.ik.chain(LimbName::RightLeg).length());
    let reach = ctx.ik.chain(LimbName::LeftArm).length().max(ctx.ik.chain(LimbName::RightArm).length());
    let body = BodyFootprint::of(h, crate::footsteps::FOOT_BAND * leg, 0.0);
    GoalDistance::new_until(&ctx.scene, &body, reach, DVec3::from_slice(&start[0..3]).truncate(), target, interrupted)
}
