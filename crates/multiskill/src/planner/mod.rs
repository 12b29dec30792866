//! Planning (paper §3; DESIGN §7): the narrow waist between a problem and the planners.
//!
//! A [`Problem`] is the context (model, IK, scene), the skill set, the start, the [`Goal`],
//! a landmark sampler and constraints; a [`Planner`] is one `solve(problem, stop)` that
//! returns a [`PlanResult`]. Everything that plugs in does so here, in the way OMPL is built
//! (state space, validity checker, sampler; a planner is one solve):
//!
//! - skills: any [`Skill`] set (the planner names none; per-skill rules are the skill's own);
//! - sampling: a [`LandmarkSampler`] draws the reaching search's landmarks (uniform in the
//!   skill's parameter space by default; attractor-guided and constraint-respecting ones next);
//! - validity: [`Constraint`]s added to the built-in checks, for the whole plan (the problem's)
//!   or for the manipulation motions (the goal's);
//! - planners: [`MultiSkill`] is Algorithm 1; another planner implements [`Planner`] and
//!   passes the same contract tests (`tests/planner_contract.rs`).

mod multi_skill;
mod sampler;
mod settings;
mod stop;

use std::sync::Arc;
use std::time::Duration;

pub use multi_skill::{shoulder_distance, ConcurrentMotion, GrowEnv, LazyStats, MultiSkill, ManipulationTrees};
pub use sampler::{Draw, LandmarkSampler, LandmarkStream, TreeSide, UniformSampler, UniformStream};
pub use settings::{setting, unknown as unknown_setting, SettingDecl, SettingKind, SettingValue, MIN_RESOLUTION_DEG, MIN_RESOLUTION_M, SETTINGS};
pub use stop::StopCondition;

use crate::math::DVec3;
use crate::model::LimbName;
use crate::scene::Task;
use crate::skills::{default_set, validate_motion, Context, Goal, Motion, MotionFailure, Param, Resolution, Skill, State};
use crate::validity::{Checker, Constraint, Reason};

/// A planning problem: what to plan with (context, skills, sampler), from where, to what.
#[derive(Clone)]
pub struct Problem {
    pub ctx: Context,
    /// The skill base the planner coordinates, in the order it tries them.
    pub skills: Vec<Arc<dyn Skill>>,
    pub start: State,
    pub goal: Goal,
    /// Where the reaching search draws its landmarks.
    pub sampler: Arc<dyn LandmarkSampler>,
    /// Constraints every configuration of the plan must respect.
    pub constraints: Vec<Arc<dyn Constraint>>,
    /// A chain of mobility motions to try first (a remembered task's, from a task memory:
    /// stance reuse). Empty: none. A planner may ignore it; one that uses it must still
    /// return only valid plans.
    pub mobility_hint: Vec<HintMotion>,
}

/// One motion of a mobility hint: the skill's name, its parameter, and the motion's memo
/// ([`crate::skills::Motion::memo`]: what its making searched for, e.g. a walk's footsteps;
/// empty when none), so that it is made again without that search.
#[derive(Debug, Clone, PartialEq)]
pub struct HintMotion {
    pub skill: String,
    pub param: Param,
    pub memo: Vec<f64>,
}

impl Problem {
    /// A problem with the default skill set for the goal's hand(s) and uniform sampling.
    pub fn new(ctx: Context, start: State, goal: Goal) -> Problem {
        let skills = default_set(&goal, &start);
        Problem { ctx, skills, start, goal, sampler: Arc::new(UniformSampler), constraints: Vec::new(), mobility_hint: Vec::new() }
    }

    /// The problem with the default skill set again, its walk in the dynamic gait or not
    /// ([`PlannerSettings::dynamic_gait`]), with the dynamic gait's long steps or not
    /// ([`PlannerSettings::long_steps`]).
    pub fn with_gait(mut self, dynamic: bool, long_steps: bool) -> Problem {
        let walk = crate::skills::WalkSettings { dynamic_gait: usize::from(dynamic), long_steps: usize::from(long_steps), ..Default::default() };
        self.skills = crate::skills::default_set_with(&self.goal, &self.start, walk);
        self
    }

    /// The length the planner's sizes are relative to: the longer arm's
    /// (`LimbChain::length`: shoulder centre to palm, straight), read from the model.
    pub fn arm_length(&self) -> f64 {
        [LimbName::LeftArm, LimbName::RightArm].iter().map(|&l| self.ctx.ik.chain(l).length()).fold(0.0, f64::max)
    }

    /// The problem of a scene task (its hand, target, orientation and tolerances).
    pub fn from_task(ctx: Context, start: State, task: &Task) -> Problem {
        Problem::new(ctx, start, Goal::from_task(task))
    }

    pub fn with_skills(mut self, skills: Vec<Arc<dyn Skill>>) -> Problem {
        self.skills = skills;
        self
    }

    pub fn with_sampler(mut self, sampler: Arc<dyn LandmarkSampler>) -> Problem {
        self.sampler = sampler;
        self
    }

    pub fn with_mobility_hint(mut self, hint: Vec<HintMotion>) -> Problem {
        self.mobility_hint = hint;
        self
    }

    pub fn with_constraint(mut self, c: Arc<dyn Constraint>) -> Problem {
        self.constraints.push(c);
        self
    }

    /// The validity checker of the whole plan: the built-in checks and the problem's constraints.
    pub fn checker(&self) -> Checker<'_> {
        Checker::new(&self.ctx.humanoid, &self.ctx.scene).with_constraints(self.constraints.iter().cloned())
    }

    /// The checker of the manipulation motions: the goal's constraints too.
    pub fn manipulation_checker(&self) -> Checker<'_> {
        self.checker().with_constraints(self.goal.constraints.iter().cloned())
    }
}

/// A planner: one search from a problem's start to its goal, until it succeeds or `stop`
/// (or its own limits) end it. The same problem and settings give the same result.
pub trait Planner: Send + Sync {
    fn name(&self) -> &str;
    fn solve(&self, problem: &Problem, stop: &StopCondition) -> PlanResult;
}

/// Planner settings, with their defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerSettings {
    /// RRT extensions per manipulation expansion (the paper's k1).
    pub k1: usize,
    /// Sampled motions per mobility skill and expansion (the paper's k2).
    pub k2: usize,
    /// Rounds of one more expansion for every live state when Q runs dry (0: end there).
    pub refills: usize,
    /// Manipulation expansions a state's reach trees get per refill round: then it waits
    /// for Q to run dry of other states, and a refill (not counted in `refills`) gives it as
    /// many again, with every live state's mobility sampled afresh. Without it a
    /// search whose mobility has nothing more to offer grows one state's trees until the time
    /// limit (human_obstacles seed 16: 11,655 RRT nodes in 585 expansions, 3 s, never
    /// connecting), where a refill's fresh mobility samples find the plan (in 0.4 s).
    pub reach_rounds: usize,
    /// Most draws per mobility skill and expansion, × k2: beyond k2 draws only while fewer
    /// than k2 / 2 motions were produced (the skill refused the parameters).
    pub sample_attempts: usize,
    /// Weight of the distance to go (m per m) and of the manipulation effort (× the arm
    /// length A per RRT node, [`Problem::arm_length`]).
    pub w_g: f64,
    pub w_e: f64,
    /// Cost of each mobility skill instance on top of its length (× A): without it a chain of
    /// tiny balance motions is as cheap as one.
    pub w_skill: f64,
    /// Seed of every random choice: the same seed gives the same plan.
    pub seed: u64,
    /// Wall-clock limit, seconds.
    pub time_limit: f64,
    /// Largest number of expansions (states popped from Q).
    pub max_expansions: usize,
    /// Largest palm travel of one RRT extension, × A.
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
    /// The default skill set's walk walks in the dynamic gait (`WalkSettings::dynamic_gait`);
    /// false: statically, a weight shift and a step per footstep (what an open-loop replay
    /// in physics can execute). Read where the problem's default skills are made
    /// ([`Problem::with_gait`]).
    pub dynamic_gait: bool,
    /// The default skill set's walk, in the dynamic gait, walks the footstep plan's straight
    /// runs in the longer steps that gait makes (`WalkSettings::long_steps`, on by
    /// default); false: the plan's steps as they are. Read where `dynamic_gait` is.
    pub long_steps: bool,
    /// Most mobility skills in one plan (bounds the tree depth), 0 = no bound.
    pub max_mobility: usize,
    /// Use the mobility skills at all (false: the reaching search alone, from the start).
    pub mobility: bool,
    /// Merge consecutive motions of one mobility skill in the returned plan when one motion
    /// of the skill does the same (validated at the final resolution).
    pub merge_mobility: bool,
    /// Beyond the paper: start the reach while the last mobility motion runs, from this
    /// phase of it (e.g. 0.5), when the composite is valid. `None`: in sequence.
    pub concurrent: Option<f64>,
}

/// The built-in human's arm length (`LimbChain::length`, m): the model the planner's sizes
/// were first set on in metres, now × the arm length.
pub const HUMAN_ARM: f64 = 0.6035;

impl PlannerSettings {
    /// These settings with the sizes relative to the arm length (`rrt_step`, `w_skill`,
    /// `w_e`) in metres for arm length `arm` (m): what the search works with.
    pub fn in_metres(&self, arm: f64) -> PlannerSettings {
        PlannerSettings { rrt_step: self.rrt_step * arm, w_skill: self.w_skill * arm, w_e: self.w_e * arm, ..self.clone() }
    }
}

impl Default for PlannerSettings {
    fn default() -> Self {
        PlannerSettings {
            k1: 60,
            k2: 4,
            sample_attempts: 4,
            refills: 8,
            // Well above any shipped scene's need (no plan of them changes at 100, seeds 0-29
            // of the heavier ones): a bound on effort wasted on one state, not a tuning.
            reach_rounds: 100,
            w_g: 8.0,
            // The sizes in the search's costs and steps, × the arm length: the values they had in
            // metres for the built-in human, so that its plans are unchanged, and at another
            // body's size the same in proportion (a step a quarter of the arm, a skill
            // instance a third of it).
            w_e: 0.01 / HUMAN_ARM,
            w_skill: 0.2 / HUMAN_ARM,
            seed: 0,
            time_limit: 10.0,
            max_expansions: 100_000,
            rrt_step: 0.15 / HUMAN_ARM,
            connect_bias: 0.3,
            // The search checks motions at 3 cm / 3°, a filter: what it misses is a collision
            // shallower than the travel between two samples, and every plan it returns is
            // certified at 5 mm / 0.5°, where a refused one only costs more search
            // (`recheck_failures` counts them). The final resolution is the plan's accuracy
            // (the deepest collision that can go unseen, in metres), a property asked of the
            // plan in the world's units, not of the body's size; a finer one costs time in
            // proportion.
            resolution: Resolution { max_travel: 0.03, max_joint: 3f64.to_radians() },
            final_resolution: Resolution { max_travel: 0.005, max_joint: 0.5f64.to_radians() },
            reach_resolution: Resolution { max_travel: 0.02, max_joint: 2f64.to_radians() },
            shortcut: true,
            dynamic_gait: true,
            long_steps: true,
            max_mobility: 12,
            mobility: true,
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
    /// The target position came in range, but no posture there turned the hand to the goal's
    /// orientation (beyond the arm's wrist, or an arm that cannot choose it). Also the answer
    /// when time or expansions run out with the goal's position, never its orientation, in range.
    OrientationOutOfReach,
    /// The search ran out of states (the target was in range from some, but no reach was found).
    Exhausted,
    /// A relocation: the hand cannot hold the object where it starts (why).
    HoldOutOfReach(String),
    /// A relocation: the target pose is off the constraint the carry must keep (why).
    TargetBreaksConstraint(String),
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
            Status::OrientationOutOfReach => "orientation_out_of_reach",
            Status::Exhausted => "exhausted",
            Status::HoldOutOfReach(_) => "hold_out_of_reach",
            Status::TargetBreaksConstraint(_) => "target_breaks_constraint",
        }
    }

    /// Why, for the statuses that say (an infeasible start, a relocation's hold or target).
    pub fn reason(&self) -> Option<String> {
        match self {
            Status::InfeasibleStart(r) => Some(r.to_string()),
            Status::HoldOutOfReach(w) | Status::TargetBreaksConstraint(w) => Some(w.clone()),
            _ => None,
        }
    }

    /// Every status code, for documentation and bindings.
    pub const CODES: [&'static str; 10] = [
        "solved",
        "timed_out",
        "expansion_limit",
        "cancelled",
        "infeasible_start",
        "target_never_in_range",
        "orientation_out_of_reach",
        "exhausted",
        "hold_out_of_reach",
        "target_breaks_constraint",
    ];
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
    /// Collision-checked configurations of the reaching searches (goal postures, RRT
    /// extensions, connections), the cost the task memory saves; part of `collision_checks`.
    pub reach_checks: u64,
    /// Landmarks the reaching searches drew from the problem's sampler, guided (an attractor)
    /// or uniform; the connect-bias landmarks (the other tree's newest node) are neither.
    pub landmarks_guided: usize,
    pub landmarks_uniform: usize,
    /// Motions of the problem's mobility hint that were valid and joined the tree.
    pub hint_motions: usize,
    /// Of the hint's motions tried, those made again from their memo (a walk from its
    /// remembered footsteps: no footstep search).
    pub hint_memos: usize,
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

/// The highest trajectory rate, frames per second: ten times a 1 kHz control loop.
pub const MAX_FPS: f64 = 1e4;
/// The most samples a trajectory may have: 10^6 samples of a 50-joint model are 0.4 GB.
pub const MAX_TRAJECTORY_SAMPLES: f64 = 1e6;

/// `fps` for a trajectory of `duration` seconds: in (0, MAX_FPS] and at most
/// MAX_TRAJECTORY_SAMPLES samples; else why not (a sentence naming fps).
pub fn check_fps(duration: f64, fps: f64) -> std::result::Result<(), String> {
    if !(fps > 0.0 && fps <= MAX_FPS) {
        return Err(format!("fps: must be a number in (0, {MAX_FPS}], got {fps}"));
    }
    let samples = (duration * fps).ceil() + 1.0;
    if !(samples <= MAX_TRAJECTORY_SAMPLES) {
        return Err(format!("fps: {fps} frames per second over {duration:.3} s are {samples:.0} samples, more than {MAX_TRAJECTORY_SAMPLES:.0}"));
    }
    Ok(())
}

/// The skill sequence of a list of motions, each starting when the one before ends.
pub fn in_sequence(motions: impl IntoIterator<Item = Arc<dyn Motion>>) -> Vec<PlannedSkill> {
    let mut t = 0.0;
    motions
        .into_iter()
        .map(|motion| {
            let p = PlannedSkill { start_time: t, motion };
            t += p.duration();
            p
        })
        .collect()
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

/// The first motion of a plan that a re-check refused: its index, skill and why.
#[derive(Debug, Clone, PartialEq)]
pub struct RecheckFailure {
    pub index: usize,
    pub skill: String,
    pub why: MotionFailure,
}

impl std::fmt::Display for RecheckFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "skill {} ({}): {}", self.index, self.skill, self.why)
    }
}

impl PlanResult {
    /// An unsolved result: no motion, the start kept.
    pub fn unsolved(status: Status, stats: PlanStats, settings: PlannerSettings, start: &[f64]) -> PlanResult {
        PlanResult { status, skills: Vec::new(), stats, settings, rrt_edges: Vec::new(), start: start.to_vec() }
    }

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

    /// The point balance is checked at, at time t, where it is not the centre of mass's
    /// projection ([`Motion::balance_point`]: a dynamic walk's zero-moment point); `None`
    /// elsewhere.
    pub fn balance_point_at(&self, t: f64) -> Option<crate::math::DVec2> {
        let s = self.skills.iter().find(|s| t <= s.start_time + s.duration())?;
        s.motion.balance_point(((t - s.start_time) / s.duration()).clamp(0.0, 1.0))
    }

    /// [`PlanResult::balance_point_at`] at the times of [`PlanResult::trajectory`] at `fps`.
    pub fn balance_points(&self, fps: f64) -> Vec<Option<crate::math::DVec2>> {
        let total = self.duration();
        let n = ((total * fps).ceil() as usize).max(1);
        (0..=n).map(|k| self.balance_point_at((k as f64 / fps).min(total))).collect()
    }

    /// The trajectory sampled at `fps` (both ends included): times and configurations.
    /// Whether [`PlanResult::trajectory`] may sample at `fps`: a finite rate in
    /// (0, [`MAX_FPS`]] giving at most [`MAX_TRAJECTORY_SAMPLES`] samples; else the sentence
    /// saying why (fps = 1e12 asked for a 32 TB allocation and aborted the process).
    pub fn check_fps(&self, fps: f64) -> std::result::Result<(), String> {
        check_fps(self.duration(), fps)
    }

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

    /// Re-checks every motion of the plan with `checker` at `resolution`: the first failure.
    pub fn recheck(&self, checker: &mut Checker, resolution: &Resolution) -> Result<(), RecheckFailure> {
        for (index, s) in self.skills.iter().enumerate() {
            validate_motion(s.motion.as_ref(), checker, resolution).map_err(|why| RecheckFailure { index, skill: s.skill().to_string(), why })?;
        }
        Ok(())
    }
}
