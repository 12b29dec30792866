//! Skills (paper §2, DESIGN §5): controllers with their own parameter spaces that turn a
//! parameter into a whole-body motion on s ∈ [0, 1].
//!
//! The planner sees skills only through [`Skill`] and [`Motion`]: adding a skill (a walk, a
//! two-hand reach, a kneel) adds a file here and touches nothing else.

mod arms_in;
mod balance;
mod carry;
mod gait;
mod reach;
mod step;
pub mod validate;
mod walk;

pub use arms_in::{arms_motion, ArmsIn, ArmsMotion};
pub use balance::{Balance, BalanceSettings};
pub use gait::{GaitMotion, GaitTiming};
pub use carry::{Carry, CarryMotion, HandConstraint, HandConstraintCheck, HeldObject};
pub use reach::{Reach, ReachSettings};
pub use step::{Step, StepSettings, Swing};
pub use walk::{Walk, WalkMotion, WalkSettings};
pub use validate::{check_sample, validate_motion, validate_motion_skipping, validate_motion_until, MotionCheck, MotionFailure, Resolution};

use std::sync::Arc;

use rand_chacha::ChaCha8Rng;
use smallvec::SmallVec;

use crate::ik::{BodyIk, IkFailure};
use crate::math::{DQuat, DVec3, Pose};
use crate::model::{Humanoid, LimbName};
use crate::scene::Scene;
use crate::validity::{Constraint, Mode};

/// Mobility skills move the body (discrete expansion in the planner); manipulation skills
/// move a hand to the goal (the planner grows RRTs in their parameter space).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkillKind {
    Mobility,
    Manipulation,
}

/// A state of the planning problem: configuration, time and mode (paper §2: x = (q, t)).
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    pub q: Vec<f64>,
    pub t: f64,
    pub mode: Mode,
}

/// What a skill works with: the model, its IK, the scene. Shared (motions keep the model
/// and IK they were made with, for evaluation at any s).
#[derive(Clone)]
pub struct Context {
    pub humanoid: Arc<Humanoid>,
    pub ik: Arc<BodyIk>,
    pub scene: Arc<Scene>,
    /// When a skill whose instantiation takes long (a walk's footstep search) must give up:
    /// the planner's time limit and cancel flag, set by the planner for its search.
    pub interrupt: Interrupt,
}

impl Context {
    /// A context for a model and scene (builds the model's IK).
    pub fn new(humanoid: Arc<Humanoid>, scene: Arc<Scene>) -> crate::Result<Context> {
        let ik = Arc::new(BodyIk::new(&humanoid)?);
        Ok(Context { humanoid, ik, scene, interrupt: Interrupt::default() })
    }

    /// This context, interrupted by `interrupt`.
    pub fn with_interrupt(&self, interrupt: Interrupt) -> Context {
        Context { interrupt, ..self.clone() }
    }
}

/// A deadline and a cancel flag (either optional): what long skill work asks between its
/// steps. The default never interrupts.
#[derive(Debug, Clone, Default)]
pub struct Interrupt {
    pub deadline: Option<std::time::Instant>,
    pub cancel: Option<Arc<std::sync::atomic::AtomicBool>>,
}

impl Interrupt {
    #[inline]
    pub fn interrupted(&self) -> bool {
        self.cancel.as_ref().is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed)) || self.deadline.is_some_and(|d| std::time::Instant::now() >= d)
    }
}

/// What a task asks of a hand: the palm centre on `target` within `tolerance`, the hand
/// frame turned to `orientation` (when given) within `angular_tolerance`, with `hand` (or
/// either), every manipulation motion respecting `constraints`. Skills sample towards it;
/// the planner certifies a plan against it.
#[derive(Clone)]
pub struct Goal {
    /// World-frame target of the palm centre.
    pub target: DVec3,
    /// World-frame orientation of the hand frame, if the task gives one.
    pub orientation: Option<DQuat>,
    /// Accepted position error, m.
    pub tolerance: f64,
    /// Accepted orientation error, rad.
    pub angular_tolerance: f64,
    /// Which hand; `None` = either.
    pub hand: Option<LimbName>,
    /// Constraints that every configuration of the manipulation motions must respect (the
    /// validity seam, [`Constraint`]); the planner adds them to its reaching search's checks.
    pub constraints: Vec<Arc<dyn Constraint>>,
}

impl std::fmt::Debug for Goal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Goal")
            .field("target", &self.target)
            .field("orientation", &self.orientation)
            .field("tolerance", &self.tolerance)
            .field("angular_tolerance", &self.angular_tolerance)
            .field("hand", &self.hand)
            .field("constraints", &self.constraints.iter().map(|c| c.name().to_string()).collect::<Vec<_>>())
            .finish()
    }
}

/// How far a hand pose is from a goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalError {
    /// Palm centre to target, m.
    pub distance: f64,
    /// Hand frame to the goal's orientation, rad (0 when the goal has none).
    pub angle: f64,
}

impl Goal {
    /// A position goal with the scene's default tolerances.
    pub fn position(target: DVec3, hand: Option<LimbName>) -> Goal {
        Goal {
            target,
            orientation: None,
            tolerance: crate::scene::DEFAULT_TOLERANCE,
            angular_tolerance: crate::scene::DEFAULT_ANGULAR_TOLERANCE,
            hand,
            constraints: Vec::new(),
        }
    }

    /// The goal of a scene task.
    pub fn from_task(task: &crate::scene::Task) -> Goal {
        let hand = match task.hand {
            crate::scene::Hand::Left => Some(LimbName::LeftArm),
            crate::scene::Hand::Right => Some(LimbName::RightArm),
            crate::scene::Hand::Either => None,
        };
        Goal { orientation: task.orientation, tolerance: task.tolerance, angular_tolerance: task.angular_tolerance, ..Goal::position(task.target, hand) }
    }

    /// Whether `arm` may serve this goal.
    pub fn allows(&self, arm: LimbName) -> bool {
        self.hand.is_none_or(|h| h == arm)
    }

    /// How far a world-frame hand pose is from the goal.
    pub fn error(&self, hand: &Pose) -> GoalError {
        let angle = self.orientation.map_or(0.0, |o| crate::math::rotation_angle_between(o, hand.rotation));
        GoalError { distance: (hand.translation - self.target).length(), angle }
    }

    /// Whether a hand pose meets the goal: `Err` with the error when it does not.
    pub fn met_by(&self, hand: &Pose) -> Result<(), GoalError> {
        let e = self.error(hand);
        if e.distance <= self.tolerance && e.angle <= self.angular_tolerance {
            Ok(())
        } else {
            Err(e)
        }
    }
}

/// A skill's parameter: any number of reals, inline up to eight (a reach, a step, a balance
/// motion) and on the heap beyond (a footstep path, a constrained segment); each skill
/// documents its layout in its [`ParamSpace`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Param(SmallVec<[f64; 8]>);

impl Param {
    pub fn new(v: &[f64]) -> Param {
        Param(SmallVec::from_slice(v))
    }
    pub fn as_slice(&self) -> &[f64] {
        &self.0
    }
}

impl std::ops::Deref for Param {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.0
    }
}

impl std::ops::DerefMut for Param {
    fn deref_mut(&mut self) -> &mut [f64] {
        &mut self.0
    }
}

/// One declared parameter: its name, unit and range (declared once; CLI, viewer and
/// benchmarks read the same declaration).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamDecl {
    pub name: &'static str,
    pub unit: &'static str,
    pub lower: f64,
    pub upper: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ParamSpace {
    pub params: Vec<ParamDecl>,
}

impl ParamSpace {
    /// `Ok` if `p` has the declared length and every value is finite and in range.
    pub fn check(&self, p: &Param) -> Result<(), SkillFailure> {
        if p.len() != self.params.len() {
            return Err(SkillFailure::BadParam(format!("expected {} parameters ({}), got {}", self.params.len(), self.names(), p.len())));
        }
        for (d, &v) in self.params.iter().zip(p.as_slice()) {
            if !v.is_finite() || v < d.lower || v > d.upper {
                return Err(SkillFailure::BadParam(format!("{} = {v} is outside [{}, {}] {}", d.name, d.lower, d.upper, d.unit)));
            }
        }
        Ok(())
    }
    pub fn names(&self) -> String {
        self.params.iter().map(|d| d.name).collect::<Vec<_>>().join(", ")
    }
}

/// Why a skill produced no motion.
#[derive(Debug, Clone, PartialEq)]
pub enum SkillFailure {
    /// The skill does not apply in this state (e.g. a step with no free foot).
    NotApplicable(String),
    /// A parameter is out of its declared range.
    BadParam(String),
    /// The final (or an intermediate) posture has no IK solution.
    Ik { s: f64, failure: IkFailure },
}

impl std::fmt::Display for SkillFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SkillFailure::NotApplicable(m) => write!(f, "not applicable: {m}"),
            SkillFailure::BadParam(m) => write!(f, "bad parameter: {m}"),
            SkillFailure::Ik { s, failure } => write!(f, "no IK solution at s = {s:.3}: {failure}"),
        }
    }
}

impl SkillFailure {
    /// The sentence users read: `Display` with joints named (see `IkFailure::describe`).
    pub fn describe(&self, h: &crate::model::Humanoid) -> String {
        match self {
            SkillFailure::Ik { s, failure } => format!("no IK solution at s = {s:.3}: {}", failure.describe(h)),
            other => other.to_string(),
        }
    }
}

/// What every motion has: its skill's name and parameter, its end postures and modes, its
/// duration and length, and the model and IK it was made with (shared, so that it can be
/// evaluated at any s later).
#[derive(Clone)]
pub struct MotionBase {
    pub skill: String,
    pub param: Param,
    pub start: Vec<f64>,
    pub end: Vec<f64>,
    pub start_mode: Mode,
    pub end_mode: Mode,
    pub duration: f64,
    pub length: f64,
    pub humanoid: Arc<Humanoid>,
    pub ik: Arc<BodyIk>,
}

impl MotionBase {
    /// The base of a skill's motion from `state` to `end`, with the context's model and IK.
    #[allow(clippy::too_many_arguments)]
    pub fn from_state(ctx: &Context, skill: String, param: Param, state: &State, end: Vec<f64>, end_mode: Mode, duration: f64, length: f64) -> MotionBase {
        MotionBase {
            skill,
            param,
            start: state.q.clone(),
            end,
            start_mode: state.mode,
            end_mode,
            duration,
            length,
            humanoid: ctx.humanoid.clone(),
            ik: ctx.ik.clone(),
        }
    }
}

/// A motion produced by a skill: σˣ(p, ·) of the paper, defined on s ∈ [0, 1] with
/// `eval(0)` = the start configuration and `eval(1)` = the end one.
pub trait Motion: Send + Sync {
    fn base(&self) -> &MotionBase;
    /// The configuration at 0 < s < 1, written into `q`, which holds the start. No allocation.
    fn eval_inside(&self, s: f64, q: &mut [f64]) -> Result<(), SkillFailure>;
    /// The points whose travel bounds the validation resolution (e.g. the moving hand),
    /// written into `out`; returns how many (at most 4).
    fn tracked_frames(&self, out: &mut [usize; 4]) -> usize;
    /// The mode under which validity checks the configuration at `s` (`None`: from the
    /// configuration itself, as the balance skill does).
    fn check_mode(&self, s: f64) -> Option<Mode>;
    /// The one limb whose joints are all that the motion changes (a reach), if there is one:
    /// validation then re-tests only what those joints move. `None`: anything may change.
    fn moving_limb(&self) -> Option<LimbName> {
        None
    }
    /// What the motion's making searched for, flat (a walk's footsteps), so that the skill
    /// can make the same motion again without the search ([`Skill::instantiate_memo`]; a task
    /// memory keeps it). Empty: nothing was searched for, the parameter says it all.
    fn memo(&self) -> Vec<f64> {
        Vec::new()
    }
    /// The floor point that must lie inside the support polygon at `s`, where it is not the
    /// centre of mass's projection: a dynamically balanced motion's zero-moment point (the
    /// walk's gait). `None`: static balance, the centre of mass.
    fn balance_point(&self, _s: f64) -> Option<crate::math::DVec2> {
        None
    }

    /// The configuration at phase `s`, written into `q` (length nq). No allocation.
    fn eval(&self, s: f64, q: &mut [f64]) -> Result<(), SkillFailure> {
        let b = self.base();
        if s >= 1.0 {
            q.copy_from_slice(&b.end);
            return Ok(());
        }
        q.copy_from_slice(&b.start);
        if s <= 0.0 {
            return Ok(());
        }
        self.eval_inside(s, q)
    }
    /// The skill's name.
    fn skill(&self) -> &str {
        &self.base().skill
    }
    /// The parameter it was made from.
    fn param(&self) -> &Param {
        &self.base().param
    }
    /// The start configuration.
    fn start(&self) -> &[f64] {
        &self.base().start
    }
    /// Duration in seconds.
    fn duration(&self) -> f64 {
        self.base().duration
    }
    /// Length: the edge cost in the planner (distance travelled by what the skill moves).
    fn length(&self) -> f64 {
        self.base().length
    }
    /// Mode at the start and the end (mobility skills recompute support from the COM).
    fn start_mode(&self) -> Mode {
        self.base().start_mode
    }
    fn end_mode(&self) -> Mode {
        self.base().end_mode
    }
}

/// IK for one sample of a motion: the orbit angle `psi` the motion prescribes, or where that
/// breaks a limit, the feasible one nearest to it (validation catches any jump it causes).
pub(crate) fn solve_sample(base: &MotionBase, limb: LimbName, target: &crate::ik::IkTarget, psi: f64, s: f64, q: &mut [f64]) -> Result<(), SkillFailure> {
    use crate::ik::OrbitChoice;
    let h = &*base.humanoid;
    if base.ik.solve(h, limb, target, OrbitChoice::Fixed(psi), q).is_ok() {
        return Ok(());
    }
    base.ik
        .solve(h, limb, target, OrbitChoice::Intervals { preferred: psi }, q)
        .map(|_| ())
        .map_err(|failure| SkillFailure::Ik { s, failure })
}

/// A skill's settings by name, for the bindings (`ms.skills.Balance(max_repeat=3)`): each
/// field's name and value, every value a number (a count is a whole number).
pub trait NamedSettings {
    /// The field names, in declaration order.
    fn names(&self) -> &'static [&'static str];
    fn get(&self, name: &str) -> Option<f64>;
    /// Whether a field is a count (a whole number), not a real.
    fn is_count(&self, name: &str) -> bool;
    /// Sets a field: `Err` names it when the name is unknown or the value out of its kind
    /// (finite; a count whole and ≥ 0).
    fn set(&mut self, name: &str, value: f64) -> Result<(), String>;
}

/// `NamedSettings` for a settings struct of real fields and count fields.
macro_rules! named_settings {
    ($t:ty, reals: [$($r:ident),*], counts: [$($c:ident),*]) => {
        impl $crate::skills::NamedSettings for $t {
            fn names(&self) -> &'static [&'static str] {
                &[$(stringify!($r),)* $(stringify!($c),)*]
            }
            fn get(&self, name: &str) -> Option<f64> {
                match name {
                    $(stringify!($r) => Some(self.$r),)*
                    $(stringify!($c) => Some(self.$c as f64),)*
                    _ => None,
                }
            }
            fn is_count(&self, name: &str) -> bool {
                [$(stringify!($c)),*].contains(&name)
            }
            fn set(&mut self, name: &str, value: f64) -> Result<(), String> {
                match name {
                    $(stringify!($r) => {
                        if !value.is_finite() {
                            return Err(format!("{name}: expected a finite number, got {value}"));
                        }
                        self.$r = value;
                    })*
                    $(stringify!($c) => {
                        if !(value >= 0.0 && value.fract() == 0.0 && value < 1e15) {
                            return Err(format!("{name}: expected a whole number >= 0, got {value}"));
                        }
                        self.$c = value as usize;
                    })*
                    _ => return Err(format!("{name}: unknown setting ({})", self.names().join(", "))),
                }
                Ok(())
            }
        }
    };
}
pub(crate) use named_settings;

/// How often a mobility skill may follow itself in one plan; each skill declares its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RepeatRule {
    /// No bound.
    Unbounded,
    /// At most this many motions of the skill in a row. Two balance motions in a row reach
    /// further than one (its region is relative to the current root); longer chains widen
    /// the search more than they help.
    AtMost(usize),
    /// Not again from the support mode its last motion in the chain started from, whatever
    /// came after: the skill's region is anchored to something its motion does not move, so
    /// a second motion from that mode reaches nothing the first could not (a step's region
    /// is relative to the support foot: stepping the same foot again, before the other has
    /// stepped, is the first step placed elsewhere). The feet alternate.
    NotAgainFromSameMode,
}

/// A skill: a controller with its own parameter space (paper §2).
///
/// Every skill samples, instantiates and declares its parameters. A manipulation skill also
/// gives the planner the geometry of its parameter space (its RRTs grow there): the
/// parameter that reaches a goal, the parameter of the current posture, a distance, a step
/// towards a landmark, and the frame it moves to the goal.
pub trait Skill: Send + Sync {
    fn name(&self) -> &str;
    fn kind(&self) -> SkillKind;
    /// Explorative skills may be re-instantiated at intermediate states (RRT expansion).
    fn explorative(&self) -> bool;
    /// How often the planner may apply this skill in a row ([`RepeatRule`]).
    fn repeat_rule(&self) -> RepeatRule {
        RepeatRule::Unbounded
    }
    /// How many of this skill's motions a mobility expansion makes (the planner draws until
    /// as many are made or its draws run out): the planner's k2, unless each motion costs a
    /// search of its own and its samples differ little (the walk: one).
    fn motions_per_expansion(&self, k2: usize) -> usize {
        k2
    }
    /// The parameter of this skill's motion from `from` to configuration `to`, when the
    /// skill can say (balance: the root's relative pose). The planner uses it to merge two
    /// consecutive motions of the skill into one. `None`: no merging.
    fn param_between(&self, _ctx: &Context, _from: &State, _to: &[f64]) -> Option<Param> {
        None
    }
    fn param_space(&self) -> &ParamSpace;
    /// Whether the skill can take control in `state`.
    fn applicable(&self, ctx: &Context, state: &State) -> bool;
    /// A parameter for a motion from `state`, sampled with `rng` (and biased towards the goal
    /// where the skill knows how). For an explorative skill: a landmark of its RRTs, uniform
    /// over the region it can reach from `state`.
    fn sample(&self, ctx: &Context, state: &State, goal: &Goal, rng: &mut ChaCha8Rng) -> Param;
    /// The motion from `state` for parameter `p`, or why not.
    fn instantiate(&self, ctx: &Context, state: &State, p: &Param) -> Result<Box<dyn Motion>, SkillFailure>;

    // --- manipulation skills: the geometry of the parameter space ---------------------------

    /// The parameter whose motion from `state` meets `goal` (x_g = σ(p_g, 1)), or `None` when
    /// this skill does not serve the goal (another hand's).
    fn goal_param(&self, _ctx: &Context, _state: &State, _goal: &Goal) -> Option<Param> {
        None
    }
    /// The parameter that brings the skill's effector to a world-frame `target` (a position,
    /// or a pose with `orientation`), with `psi` the skill's redundancy (an arm's final orbit
    /// angle; `None`: the skill chooses). Callers that hold a target rather than a parameter
    /// (the bindings, a task memory) build parameters here, never from the layout.
    /// Default: the skill takes no effector target.
    fn target_param(&self, _target: DVec3, _orientation: Option<DQuat>, _psi: Option<f64>) -> Result<Param, SkillFailure> {
        Err(SkillFailure::BadParam(format!("{} takes no effector target (its parameters: {})", self.name(), self.param_space().names())))
    }
    /// The landmark of a posture: the parameter of a motion that would end in `q` (an RRT
    /// root). `goal`: the root of the goal tree, whose landmark carries what the goal asks
    /// beyond the parameter's metric (a hand orientation).
    fn landmark_of(&self, _ctx: &Context, _q: &[f64], _goal: Option<&Goal>) -> Param {
        Param::default()
    }
    /// Distance between two landmarks, in the units of [`Skill::steer`]'s step (metres for a
    /// reach; `ctx` gives the model's sizes a metric may be relative to).
    fn param_distance(&self, _ctx: &Context, a: &Param, b: &Param) -> f64 {
        a.iter().zip(b.iter()).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
    }
    /// The landmark at most `step` from `from` towards `to` (an RRT extension's target).
    fn steer(&self, ctx: &Context, from: &Param, to: &Param, step: f64) -> Param {
        let d = self.param_distance(ctx, from, to);
        let t = if d > step { step / d } else { 1.0 };
        Param(from.iter().zip(to.iter()).map(|(a, b)| a + t * (b - a)).collect())
    }
    /// The frame this skill brings to the goal (the palm), for certification and display.
    fn effector_frame(&self, _ctx: &Context) -> Option<usize> {
        None
    }
    /// The landmark `p` moved rigidly by `by` (a parameter in the world frame seen from
    /// another place: the task memory keeps landmarks in the body's frame), or `None` when
    /// the skill's parameters cannot be moved so (the memory then does not guide it).
    fn relocate(&self, _p: &Param, _by: &Pose) -> Option<Param> {
        None
    }
    /// A motion's memo ([`Motion::memo`]) moved rigidly by `by`, as [`Skill::relocate`] moves
    /// its parameter; `None` when it cannot be moved so. Default: none can.
    fn relocate_memo(&self, _memo: &[f64], _by: &Pose) -> Option<Vec<f64>> {
        None
    }
    /// The motion of parameter `p` made again from its `memo` (what an earlier making
    /// searched for), skipping that search; it is checked as any motion the skill makes,
    /// and refused (so that the caller instantiates afresh) when it does not hold here.
    /// Default: the memo is not used.
    fn instantiate_memo(&self, ctx: &Context, state: &State, p: &Param, _memo: &[f64]) -> Result<Box<dyn Motion>, SkillFailure> {
        self.instantiate(ctx, state, p)
    }
    /// A landmark drawn from a normal distribution of scale `sigma` (in the units of
    /// [`Skill::param_distance`]) around `p`: attractor-guided sampling. The default perturbs
    /// every value alike.
    fn perturb(&self, _ctx: &Context, p: &Param, sigma: f64, rng: &mut ChaCha8Rng) -> Param {
        Param(p.iter().map(|v| v + sigma * standard_normal(rng)).collect())
    }
}

/// A draw of the standard normal distribution (Box–Muller; one of the pair is kept, so a
/// draw always takes two uniforms from the stream).
pub fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    use rand::Rng;
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]: ln is finite
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// `n` parameters of `skill` drawn from `state` towards `goal` with one seeded stream (the
/// same seed, the same draws).
pub fn sample_params(skill: &dyn Skill, ctx: &Context, state: &State, goal: &Goal, n: usize, rng: &mut ChaCha8Rng) -> Vec<Param> {
    (0..n).map(|_| skill.sample(ctx, state, goal, rng)).collect()
}

/// `n ≥ 2` configurations of `motion`, uniform in s with both ends, one after another
/// (`n · nq` values); the first failure with its s otherwise.
pub fn sample_motion(motion: &dyn Motion, n: usize) -> Result<Vec<f64>, (f64, SkillFailure)> {
    let nq = motion.start().len();
    let mut out = vec![0.0; n * nq];
    for k in 0..n {
        let s = k as f64 / (n.max(2) - 1) as f64;
        motion.eval(s, &mut out[k * nq..(k + 1) * nq]).map_err(|f| (s, f))?;
    }
    Ok(out)
}

/// The default skill base (paper Fig. 3): a reach for each hand the goal allows, balance and
/// step, each with its default settings, and the walk for targets beyond a few steps
/// (docs/walking.md).
pub fn default_set(goal: &Goal, start: &State) -> Vec<Arc<dyn Skill>> {
    default_set_with(goal, start, WalkSettings::default())
}

/// [`default_set`] with the walk's settings given.
pub fn default_set_with(goal: &Goal, start: &State, walk: WalkSettings) -> Vec<Arc<dyn Skill>> {
    let mut skills: Vec<Arc<dyn Skill>> = Vec::new();
    for arm in [LimbName::RightArm, LimbName::LeftArm] {
        if goal.allows(arm) {
            skills.push(Arc::new(Reach::new(arm, ReachSettings::default())));
        }
    }
    skills.push(Arc::new(Balance::new(BalanceSettings::default())));
    skills.push(Arc::new(Step::new(None, StepSettings::default())));
    skills.push(Arc::new(Walk::for_task(walk, StepSettings::default(), goal, start)));
    skills
}

/// Minimum-jerk time law (Flash & Hogan): 10s³ − 15s⁴ + 6s⁵, a bell-shaped velocity profile
/// that is zero at both ends.
#[inline]
pub fn minimum_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
}

/// Root-pose interpolation: position linearly, orientation by slerp.
#[inline]
pub(crate) fn interpolate_pose(a: &Pose, b: &Pose, t: f64) -> Pose {
    Pose::from_parts(a.translation.lerp(b.translation, t), a.rotation.slerp(b.rotation, t))
}

/// Writes a root pose into q.
#[inline]
pub(crate) fn write_root(q: &mut [f64], p: &Pose) {
    q[0..3].copy_from_slice(&p.translation.to_array());
    q[3..7].copy_from_slice(&p.rotation.normalize().to_array());
}

/// The mode of a configuration in the context's scene (support from the feet and the COM).
pub(crate) fn mode_of(ctx: &Context, q: &[f64]) -> Option<Mode> {
    crate::validity::Checker::new(&ctx.humanoid, &ctx.scene).mode(q).ok()
}

/// Writes into `q` the limb's joints blended between two postures (a seed for IK: the
/// closed-form branch nearest to it is the one a motion between them is on).
#[inline]
pub(crate) fn seed_blend(h: &Humanoid, limb: LimbName, a: &[f64], b: &[f64], t: f64, q: &mut [f64]) {
    for &j in &h.limb(limb).joints {
        let i = crate::model::ROOT_NQ + j;
        q[i] = a[i] + (b[i] - a[i]) * t;
    }
}

/// Samples a motion's phases at the search's validation spacing (a twentieth): `Err` at the
/// first one whose IK fails (a step mid-swing beyond the leg's limits).
/// Which orbit angle (a 7-DoF leg's swivel about its hip-ankle axis) a leg's IK prefers
/// among those its joint limits allow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) enum OrbitPreference {
    /// The one it has now: motions continue from where the leg is.
    #[default]
    Current,
    /// The standing posture's: a walk's steps and weight shifts. Step after step from the
    /// current one, the orbit drifts with the turns (the knee turned in); after a turn a
    /// swing then found no orbit within the limits mid-way, where the foot passes the support
    /// leg, or the thighs met (docs/walking.md).
    Standing,
}

impl OrbitPreference {
    /// The preferred orbit angle of `leg`, given the one it has now (`None`: not a 7-DoF leg).
    pub(crate) fn of(self, ctx: &Context, leg: LimbName, current: Option<f64>) -> Option<f64> {
        match self {
            OrbitPreference::Current => current,
            OrbitPreference::Standing => ctx.ik.orbit_angle(leg, &ctx.humanoid.standing).or(current),
        }
    }
}

pub(crate) fn solves_throughout(m: &dyn Motion) -> Result<(), SkillFailure> {
    let mut q = m.start().to_vec();
    for k in 1..20 {
        m.eval(k as f64 / 20.0, &mut q)?;
    }
    Ok(())
}

/// The trunk's lean (rad): how far the axis of the trunk (the arms' base body) that is
/// vertical in the standing posture is turned from the vertical in `q` (what `plan.quality()`
/// measures, relative to the model's own standing trunk).
pub fn trunk_lean(h: &Humanoid, q: &[f64]) -> f64 {
    trunk_up(h, |frame| h.frame_pose_of(q, frame)).z.clamp(-1.0, 1.0).acos()
}

/// The trunk's (the arms' base body's) axis that is vertical in the standing posture, in the
/// world, given the world pose of a frame of the model (`frame_pose`).
pub(crate) fn trunk_up(h: &Humanoid, frame_pose: impl FnOnce(usize) -> Pose) -> DVec3 {
    let frame = h.limb(LimbName::LeftArm).base_frame;
    let up_in_trunk = h.frame_pose_of(&h.standing, frame).rotation.inverse() * DVec3::Z;
    frame_pose(frame).rotation * up_in_trunk
}
