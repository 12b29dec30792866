//! Attractor-guided planning (paper §4.2, Fig. 14): the reaching search's landmarks drawn
//! around a remembered path's attractors instead of uniformly.
//!
//! Each tree follows the attractors, the start tree in the path's order and the goal tree in
//! reverse. A landmark is a normal draw around the tree's current attractor whose scale σ
//! starts at 0 (the attractor itself). While the tree's new nodes come nearer the attractor,
//! σ stays; when an extension fails or brings nothing nearer, σ grows (first to `sigma0`,
//! then by `growth`). A node on the attractor moves the tree on to the next one, with σ back
//! to 0 (one within `reached` first draws the attractor once more, to land on it); σ beyond
//! `sigma_max` gives the attractor up (something blocks it) and moves on too. Past the last attractor, or after `budget` guided draws, the tree draws
//! uniformly: the search is then plain Algorithm 1, so a memory that misleads costs at most
//! the budget.

use rand_chacha::ChaCha8Rng;

use crate::math::Pose;
use crate::planner::{Draw, LandmarkSampler, LandmarkStream, TreeSide, UniformStream};
use crate::skills::{Context, Goal, Param, Skill, State};

use super::record::body_frame;

/// The guidance's scales, × the search's steering step (the RRT's largest extension), and
/// its budget.
#[derive(Debug, Clone, PartialEq)]
pub struct GuideSettings {
    /// σ after the first stall at an attractor.
    pub sigma0: f64,
    /// σ's growth per further stall.
    pub growth: f64,
    /// The largest σ before the attractor is given up (4 steps: wider, and the draws are as
    /// good as uniform ones over the arm's workspace).
    pub sigma_max: f64,
    /// A node this near the attractor has nearly reached it (half a step). The tree then
    /// draws the attractor once more: an extension from there lands on it (a steer ends on
    /// a landmark within a step), and only the segments between the attractors themselves
    /// were validated when the path was remembered; a tree that moves on from beside an
    /// attractor cuts the corner, through what the remembered path went round (a hand in a
    /// window frame). When it cannot land there, the near node is taken as reached.
    pub reached: f64,
    /// Guided draws per tree before it draws uniformly.
    pub budget: usize,
}

impl Default for GuideSettings {
    fn default() -> Self {
        GuideSettings { sigma0: 0.25, growth: 2.0, sigma_max: 4.0, reached: 0.5, budget: 200 }
    }
}

/// Guides one skill's reaching searches with a remembered path's attractors, given in the
/// body frame of the reach they came from (`learning::TaskRecord::attractors`): each search
/// places them at the body frame of its own start.
#[derive(Debug, Clone)]
pub struct AttractorSampler {
    skill: String,
    attractors: Vec<Param>,
    settings: GuideSettings,
}

impl AttractorSampler {
    /// Attractors (landmarks of `skill`, body frame) to guide `skill`'s searches with.
    pub fn new(skill: impl Into<String>, attractors: Vec<Param>, settings: GuideSettings) -> AttractorSampler {
        AttractorSampler { skill: skill.into(), attractors, settings }
    }

    pub fn attractors(&self) -> &[Param] {
        &self.attractors
    }
}

impl LandmarkSampler for AttractorSampler {
    fn stream(&self, _ctx: &Context, skill: &dyn Skill, start: &State, goal: &Goal, step: f64) -> Box<dyn LandmarkStream> {
        let uniform = UniformStream::new(start.clone(), goal.clone());
        let frame: Pose = body_frame(&start.q);
        let placed: Option<Vec<Param>> = if skill.name() == self.skill { self.attractors.iter().map(|a| skill.relocate(a, &frame)).collect() } else { None };
        let placed = placed.unwrap_or_default();
        // The start tree's root is at the path's start and the goal tree's at its end: each
        // follows the attractors after its own root.
        let n = placed.len();
        let forward: Vec<Param> = placed.iter().skip(1).cloned().collect();
        let backward: Vec<Param> = placed.iter().take(n.saturating_sub(1)).rev().cloned().collect();
        Box::new(GuidedStream {
            uniform,
            sides: [Follow::new(forward), Follow::new(backward)],
            settings: self.settings.clone(),
            step,
        })
    }
}

/// One tree's progress along its attractors.
#[derive(Debug, Clone)]
struct Follow {
    attractors: Vec<Param>,
    current: usize,
    sigma: f64,
    /// The nearest a node came to the current attractor.
    best: f64,
    draws: usize,
    /// The last draw was guided (so its outcome is the guidance's to judge).
    last_guided: bool,
    /// A node came within `reached` of the current attractor, not on it: one more draw of
    /// the attractor itself to land on it.
    near: bool,
}

impl Follow {
    fn new(attractors: Vec<Param>) -> Follow {
        Follow { attractors, current: 0, sigma: 0.0, best: f64::INFINITY, draws: 0, last_guided: false, near: false }
    }

    fn next_attractor(&mut self) {
        self.current += 1;
        self.sigma = 0.0;
        self.best = f64::INFINITY;
        self.near = false;
    }
}

/// Within this many steps a grown node is on its attractor (the steer landed on it; float
/// error only).
const ON_ATTRACTOR: f64 = 1e-9;

/// [`AttractorSampler`]'s stream for one search.
struct GuidedStream {
    uniform: UniformStream,
    sides: [Follow; 2],
    settings: GuideSettings,
    step: f64,
}

fn index(side: TreeSide) -> usize {
    match side {
        TreeSide::Start => 0,
        TreeSide::Goal => 1,
    }
}

impl LandmarkStream for GuidedStream {
    fn draw(&mut self, ctx: &Context, skill: &dyn Skill, side: TreeSide, rng: &mut ChaCha8Rng) -> Draw {
        let f = &mut self.sides[index(side)];
        let guided = f.current < f.attractors.len() && f.draws < self.settings.budget;
        f.last_guided = guided;
        if !guided {
            return Draw { landmark: self.uniform.uniform(ctx, skill, rng), guided: false };
        }
        f.draws += 1;
        let a = &f.attractors[f.current];
        let landmark = if f.sigma == 0.0 { a.clone() } else { skill.perturb(ctx, a, f.sigma * self.step, rng) };
        Draw { landmark, guided: true }
    }

    fn outcome(&mut self, ctx: &Context, skill: &dyn Skill, side: TreeSide, grown: Option<&Param>) {
        let s = &self.settings;
        let f = &mut self.sides[index(side)];
        if !f.last_guided {
            return;
        }
        let d = grown.map(|g| skill.param_distance(ctx, g, &f.attractors[f.current]));
        match d {
            Some(d) if d <= ON_ATTRACTOR * self.step => f.next_attractor(),
            // Beside it after the one more draw (it could not land there): taken as reached.
            _ if f.near => f.next_attractor(),
            Some(d) if d <= s.reached * self.step => {
                // Beside it: the attractor itself once more (σ = 0), from here.
                f.near = true;
                f.sigma = 0.0;
                f.best = d;
            }
            Some(d) if d < f.best - 1e-3 * self.step => f.best = d,
            _ => {
                f.sigma = if f.sigma == 0.0 { s.sigma0 } else { f.sigma * s.growth };
                if f.sigma > s.sigma_max {
                    f.next_attractor();
                }
            }
        }
    }
}
