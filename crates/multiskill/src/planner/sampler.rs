//! The sampling seam of the reaching search: where its RRT landmarks come from.
//!
//! Uniform in the skill's parameter space is the paper's §3; attractor-guided sampling
//! (§4.2, from a task memory: `learning::AttractorSampler`) and constraint-respecting
//! sampling (§4.3) implement the same trait and plug into [`super::Problem::with_sampler`].
//!
//! A sampler is shared (between searches and threads); each reaching search asks it for a
//! [`LandmarkStream`] of its own, which keeps that search's sampling state (which attractor
//! it is on, how wide it samples) while the search's trees live, and hears what came of each
//! landmark.

use rand_chacha::ChaCha8Rng;

use crate::skills::{Context, Goal, Param, Skill, State};

/// Which of a reaching search's two trees a landmark is for: the one rooted at the current
/// posture, or the one rooted at the goal posture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TreeSide {
    Start,
    Goal,
}

/// A landmark, and whether it was guided (drawn from knowledge of the task, such as an
/// attractor) or uniform: the planner counts both.
#[derive(Debug, Clone, PartialEq)]
pub struct Draw {
    pub landmark: Param,
    pub guided: bool,
}

/// Makes the landmark streams of reaching searches.
pub trait LandmarkSampler: Send + Sync {
    /// The stream of one reaching search of `skill` from `start` (the start tree's root)
    /// towards `goal`, whose extensions steer at most `step` (in the units of the skill's
    /// `param_distance`) towards a landmark. Any randomness comes from the `rng` the stream
    /// is given per draw, so the same seed gives the same plan.
    fn stream(&self, ctx: &Context, skill: &dyn Skill, start: &State, goal: &Goal, step: f64) -> Box<dyn LandmarkStream>;
}

/// The landmarks of one reaching search.
pub trait LandmarkStream: Send {
    /// The next landmark for the tree on `side`.
    fn draw(&mut self, ctx: &Context, skill: &dyn Skill, side: TreeSide, rng: &mut ChaCha8Rng) -> Draw;
    /// What came of the last landmark drawn for `side`: the landmark of the node the tree
    /// grew towards it (steered, so at most a step from its nearest node), or `None` when the
    /// extension failed. Uniform streams ignore it; guided ones move on or widen from it.
    fn outcome(&mut self, _ctx: &Context, _skill: &dyn Skill, _side: TreeSide, _grown: Option<&Param>) {}
}

/// The skill's own sampling, uniform over the region it can reach from the search's start (a
/// reach: a palm position in the ball of the arm's reach and a uniform orbit angle), for
/// both trees.
#[derive(Debug, Clone, Copy, Default)]
pub struct UniformSampler;

impl LandmarkSampler for UniformSampler {
    fn stream(&self, _ctx: &Context, _skill: &dyn Skill, start: &State, goal: &Goal, _step: f64) -> Box<dyn LandmarkStream> {
        Box::new(UniformStream { start: start.clone(), goal: goal.clone() })
    }
}

/// [`UniformSampler`]'s stream: the skill's samples from the search's start.
pub struct UniformStream {
    start: State,
    goal: Goal,
}

impl UniformStream {
    pub fn new(start: State, goal: Goal) -> UniformStream {
        UniformStream { start, goal }
    }

    /// A uniform landmark (guided streams fall back to it).
    pub fn uniform(&self, ctx: &Context, skill: &dyn Skill, rng: &mut ChaCha8Rng) -> Param {
        skill.sample(ctx, &self.start, &self.goal, rng)
    }
}

impl LandmarkStream for UniformStream {
    fn draw(&mut self, ctx: &Context, skill: &dyn Skill, _side: TreeSide, rng: &mut ChaCha8Rng) -> Draw {
        Draw { landmark: self.uniform(ctx, skill, rng), guided: false }
    }
}
