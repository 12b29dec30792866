//! The sampling seam of the reaching search: where its RRT landmarks come from.
//!
//! Uniform in the skill's parameter space is the paper's §3; attractor-guided sampling
//! (§4.2, from a task memory) and constraint-respecting sampling (§4.3) implement the same
//! trait and plug into [`super::Problem::with_sampler`].

use rand_chacha::ChaCha8Rng;

use crate::skills::{Context, Goal, Param, Skill, State};

/// Draws a landmark for an RRT extension of a manipulation skill.
///
/// `state` is the state the search is attached to (the RRT's root), `goal` the problem's
/// goal. Samplers are shared between searches (and threads): any randomness comes from
/// `rng`, so the same seed gives the same plan.
pub trait LandmarkSampler: Send + Sync {
    fn sample(&self, ctx: &Context, skill: &dyn Skill, state: &State, goal: &Goal, rng: &mut ChaCha8Rng) -> Param;
}

/// The skill's own sampling, uniform over the region it can reach from the state (a reach:
/// a palm position in the ball of the arm's reach and a uniform orbit angle).
#[derive(Debug, Clone, Copy, Default)]
pub struct UniformSampler;

impl LandmarkSampler for UniformSampler {
    fn sample(&self, ctx: &Context, skill: &dyn Skill, state: &State, goal: &Goal, rng: &mut ChaCha8Rng) -> Param {
        skill.sample(ctx, state, goal, rng)
    }
}
