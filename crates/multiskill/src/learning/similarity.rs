//! Task similarity (paper §4.1): dist(T, T′) = h1·d(c_init, c′_init) + h1·d(c_goal, c′_goal)
//! + h2·Σ_{o′} min_o d(o, o′), every term in metres.
//!
//! - d(c_init, c′_init): the reach skill's landmark distance between the hands' start
//!   landmarks (palm position, and the orbit angle weighted as the RRT weighs it), both in
//!   their body frames: the postures compared where the search sees them.
//! - d(c_goal, c′_goal): the targets' distance in the start's body frame, plus, when both
//!   tasks give a hand orientation, the angle between them × `rotation_length` (when only one
//!   does, a right angle's worth): a task here has a target, not a goal posture, until it is
//!   planned.
//! - The obstacle term compares the oriented boxes near the hand's start and near the target
//!   (`TaskRecord::obstacles_start`, `obstacles_goal`). Beyond the paper it is symmetric, the
//!   sum over the stored task's obstacles of the nearest current one and over the current
//!   task's of the nearest stored one: the paper's one-sided sum does not see an obstacle
//!   added on the old path, the case where a remembered path is most wrong. Each nearest
//!   distance is capped at the neighbourhood's radius, which an obstacle with no counterpart
//!   counts: far, unrelated obstacles are outside the radius and play no part.

use crate::math::{DQuat, DVec3};
use crate::skills::{Context, Param, Skill};

/// The weights h1 (postures, per metre) and h2 (obstacles, per metre), and the length a
/// radian of hand orientation counts as.
#[derive(Debug, Clone, PartialEq)]
pub struct SimilarityWeights {
    pub h1: f64,
    pub h2: f64,
    pub rotation_length: f64,
}

impl Default for SimilarityWeights {
    /// Equal weights: a metre of hand is a metre of obstacle. A radian of orientation counts
    /// as 10 cm, the size of a hand: a turn of it moves the fingertips that much.
    fn default() -> Self {
        SimilarityWeights { h1: 1.0, h2: 1.0, rotation_length: 0.1 }
    }
}

/// What similarity compares of a task.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskKey {
    /// The reach skill's landmark of the hand at the start, body frame.
    pub start_param: Param,
    /// Start's body frame.
    pub target: DVec3,
    pub orientation: Option<DQuat>,
    /// Oriented boxes (centre, half extents, rotation w, x, y, z), start's body frame.
    pub obstacles_start: Vec<[f64; 10]>,
    pub obstacles_goal: Vec<[f64; 10]>,
    /// The neighbourhood radius the obstacles were picked within, m.
    pub radius: f64,
}

/// The terms of a distance, weighted, and their sum.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Distance {
    pub total: f64,
    pub start: f64,
    pub goal: f64,
    pub obstacles: f64,
}

/// Distance between two oriented boxes: their centres' distance, plus their half extents'
/// difference, plus their rotations' angle × the larger half extent (how far a corner moves).
/// A box is symmetric under half-turns about its axes, which this does not factor out: two
/// such boxes count as apart by the turn, an overestimate that only makes a task look less
/// similar.
pub fn box_distance(a: &[f64; 10], b: &[f64; 10]) -> f64 {
    let c = (DVec3::new(a[0], a[1], a[2]) - DVec3::new(b[0], b[1], b[2])).length();
    let (ha, hb) = (DVec3::new(a[3], a[4], a[5]), DVec3::new(b[3], b[4], b[5]));
    let size = (ha - hb).length();
    let ra = DQuat::from_xyzw(a[7], a[8], a[9], a[6]).normalize();
    let rb = DQuat::from_xyzw(b[7], b[8], b[9], b[6]).normalize();
    let angle = crate::math::rotation_angle_between(ra, rb);
    c + size + angle * ha.max_element().max(hb.max_element())
}

/// The symmetric, capped nearest-obstacle sum between two sets of oriented boxes.
pub fn obstacle_term(current: &[[f64; 10]], stored: &[[f64; 10]], cap: f64) -> f64 {
    let nearest = |o: &[f64; 10], set: &[[f64; 10]]| set.iter().map(|p| box_distance(o, p)).fold(cap, f64::min);
    stored.iter().map(|o| nearest(o, current)).sum::<f64>() + current.iter().map(|o| nearest(o, stored)).sum::<f64>()
}

/// dist(current, stored) with `skill`'s landmark metric (in `ctx`'s model).
pub fn distance(ctx: &Context, skill: &dyn Skill, current: &TaskKey, stored: &TaskKey, w: &SimilarityWeights) -> Distance {
    let start = w.h1 * skill.param_distance(ctx, &current.start_param, &stored.start_param);
    let turn = match (current.orientation, stored.orientation) {
        (Some(a), Some(b)) => crate::math::rotation_angle_between(a, b),
        (None, None) => 0.0,
        _ => std::f64::consts::FRAC_PI_2,
    };
    let goal = w.h1 * ((current.target - stored.target).length() + w.rotation_length * turn);
    let cap = current.radius.max(stored.radius);
    let obstacles = w.h2 * (obstacle_term(&current.obstacles_start, &stored.obstacles_start, cap) + obstacle_term(&current.obstacles_goal, &stored.obstacles_goal, cap));
    Distance { total: start + goal + obstacles, start, goal, obstacles }
}
