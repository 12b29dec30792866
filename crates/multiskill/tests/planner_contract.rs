//! The contract every planner and skill set meets (the narrow waist of `planner`): the same
//! seed gives the same plan; a solved plan is valid at the final resolution, continuous, and
//! ends on the goal (position and orientation); an invalid start and a cancel are statuses.
//!
//! Run on Algorithm 1 with the default skills, on Algorithm 1 with a skill written here (a
//! joint-space reach that the planner has never heard of), and on a planner written here.
//! Nothing under `planner/` or `skills/` knows about either.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use multiskill::ik::{IkTarget, OrbitChoice};
use multiskill::math::{DVec3, Pose};
use multiskill::model::{LimbName, ROOT_NQ};
use multiskill::planner::{in_sequence, Draw, LandmarkSampler, LandmarkStream, MultiSkill, PlanResult, PlanStats, Planner, PlannerSettings, Problem, Status, StopCondition, TreeSide, UniformSampler};
use multiskill::scene::Scene;
use multiskill::skills::{
    default_set, validate_motion, Context, Goal, Motion, MotionBase, Param, ParamDecl, ParamSpace, Skill, SkillFailure, SkillKind, State,
};
use multiskill::validity::{Checker, Constraint, Mode};
use multiskill::Humanoid;

fn setup(scene: &str) -> Problem {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(scene);
    let scene = Arc::new(Scene::load(&path).unwrap());
    let placement = scene.humanoid.clone().unwrap();
    let h = Arc::new(placement.model.load().unwrap());
    let q = placement.standing(&h);
    let mode = Checker::new(&h, &scene).mode(&q).unwrap();
    let task = scene.task.clone().unwrap();
    Problem::from_task(Context::new(h, scene).unwrap(), State { q, t: 0.0, mode }, &task)
}

/// A problem whose goal the right hand reaches from where it stands: its standing palm
/// position moved forward and up.
fn in_reach(scene: &str) -> Problem {
    let mut p = setup(scene);
    let h = &p.ctx.humanoid;
    let palm = h.frame_pose_of(&p.start.q, h.limb(LimbName::RightArm).end_frame).translation;
    let arm = p.ctx.ik.chain(LimbName::RightArm).length();
    p.goal = Goal::position(palm + DVec3::new(0.5, 0.0, 0.6) * arm, Some(LimbName::RightArm));
    p.skills = default_set(&p.goal, &p.start);
    p
}

/// The skills and parameters of a plan (bit for bit: a NaN parameter equals itself).
fn motions(r: &PlanResult) -> Vec<(String, Vec<u64>)> {
    r.skills.iter().map(|s| (s.skill().to_string(), s.motion.param().iter().map(|v| v.to_bits()).collect())).collect()
}

/// The contract, for `planner` on `problem` (expected to be solvable).
fn contract(planner: &dyn Planner, problem: &Problem) {
    let a = planner.solve(problem, &StopCondition::none());
    let b = planner.solve(problem, &StopCondition::none());
    assert_eq!(a.status, Status::Solved, "{}: {:?}", planner.name(), a.stats);
    assert_eq!(motions(&a), motions(&b), "{}: the same problem gave two plans", planner.name());
    assert_eq!(a.trajectory(30.0), b.trajectory(30.0));
    // Valid at the final resolution, with a fresh checker that has the problem's constraints.
    let mut checker = problem.checker().with_constraints(problem.goal.constraints.iter().cloned());
    let mut q = problem.start.q.clone();
    for s in &a.skills {
        let gap = s.motion.start().iter().zip(&q).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(gap <= 1e-9, "{}: {} starts {gap} away from where the plan is", planner.name(), s.skill());
        validate_motion(s.motion.as_ref(), &mut checker, &a.settings.final_resolution).unwrap_or_else(|f| panic!("{}: {} {f}", planner.name(), s.skill()));
        s.motion.eval(1.0, &mut q).unwrap();
    }
    // On the goal, with one of the hands it allows.
    let h = &problem.ctx.humanoid;
    let met = [LimbName::RightArm, LimbName::LeftArm]
        .into_iter()
        .filter(|&arm| problem.goal.allows(arm))
        .any(|arm| problem.goal.met_by(&h.frame_pose_of(&q, h.limb(arm).end_frame)).is_ok());
    assert!(met, "{}: the plan does not end on the goal", planner.name());
    // An invalid start, a cancelled search: statuses, no motion.
    let mut floating = problem.clone();
    floating.start.q[2] += 0.3;
    let r = planner.solve(&floating, &StopCondition::none());
    assert!(matches!(r.status, Status::InfeasibleStart(_)), "{}: {:?}", planner.name(), r.status);
    assert!(r.skills.is_empty());
    let r = planner.solve(problem, &StopCondition::none().with_cancel(Arc::new(AtomicBool::new(true))));
    assert_eq!(r.status, Status::Cancelled, "{}", planner.name());
    assert!(r.skills.is_empty());
}

// --- a skill the planner has never heard of ----------------------------------------------

/// Reach in joint space: the parameter is the right arm's joint values (as many as the arm
/// has), the motion their linear interpolation. Its goal parameter comes from the IK.
struct JointReach {
    space: ParamSpace,
    joints: Vec<usize>,
}

impl JointReach {
    fn new(h: &Humanoid) -> JointReach {
        let joints = h.limb(LimbName::RightArm).joints.clone();
        let params = joints.iter().map(|&j| ParamDecl { name: "joint", unit: "rad", lower: h.joints[j].lower, upper: h.joints[j].upper }).collect();
        JointReach { space: ParamSpace { params }, joints }
    }
}

struct JointMotion {
    base: MotionBase,
    joints: Vec<usize>,
    end_frame: usize,
}

impl Motion for JointMotion {
    fn base(&self) -> &MotionBase {
        &self.base
    }
    fn eval_inside(&self, s: f64, q: &mut [f64]) -> Result<(), SkillFailure> {
        let b = &self.base;
        for &j in &self.joints {
            let i = ROOT_NQ + j;
            q[i] = b.start[i] + (b.end[i] - b.start[i]) * s;
        }
        Ok(())
    }
    fn tracked_frames(&self, out: &mut [usize; 4]) -> usize {
        out[0] = self.end_frame;
        1
    }
    fn check_mode(&self, _s: f64) -> Option<Mode> {
        Some(self.base.start_mode)
    }
    fn moving_limb(&self) -> Option<LimbName> {
        Some(LimbName::RightArm)
    }
}

impl Skill for JointReach {
    fn name(&self) -> &str {
        "joint_reach"
    }
    fn kind(&self) -> SkillKind {
        SkillKind::Manipulation
    }
    fn explorative(&self) -> bool {
        true
    }
    fn param_space(&self) -> &ParamSpace {
        &self.space
    }
    fn applicable(&self, _ctx: &Context, state: &State) -> bool {
        state.mode.supporting_feet().iter().any(|&s| s)
    }
    fn sample(&self, _ctx: &Context, _state: &State, _goal: &Goal, rng: &mut ChaCha8Rng) -> Param {
        let v: Vec<f64> = self.space.params.iter().map(|d| rng.random_range(d.lower..=d.upper)).collect();
        Param::new(&v)
    }
    fn instantiate(&self, ctx: &Context, state: &State, p: &Param) -> Result<Box<dyn Motion>, SkillFailure> {
        self.space.check(p)?;
        let mut end = state.q.clone();
        for (&j, &v) in self.joints.iter().zip(p.iter()) {
            end[ROOT_NQ + j] = v;
        }
        let length = state.q.iter().zip(&end).map(|(a, b)| (a - b).abs()).sum::<f64>();
        let base = MotionBase::from_state(ctx, "joint_reach".into(), p.clone(), state, end, state.mode, 0.3 + length, length);
        Ok(Box::new(JointMotion { base, joints: self.joints.clone(), end_frame: ctx.humanoid.limb(LimbName::RightArm).end_frame }))
    }
    fn goal_param(&self, ctx: &Context, state: &State, goal: &Goal) -> Option<Param> {
        if !goal.allows(LimbName::RightArm) {
            return None;
        }
        let h = &*ctx.humanoid;
        let base = h.frame_pose_of(&state.q, h.limb(LimbName::RightArm).base_frame);
        let target = match goal.orientation {
            Some(o) => IkTarget::Pose(base.inverse() * Pose::from_parts(goal.target, o)),
            None => IkTarget::Position(base.inverse_transform_point(goal.target)),
        };
        let mut q = state.q.clone();
        ctx.ik.solve(h, LimbName::RightArm, &target, OrbitChoice::Intervals { preferred: 0.0 }, &mut q).ok()?;
        Some(self.landmark_of(ctx, &q, Some(goal)))
    }
    fn landmark_of(&self, _ctx: &Context, q: &[f64], _goal: Option<&Goal>) -> Param {
        let v: Vec<f64> = self.joints.iter().map(|&j| q[ROOT_NQ + j]).collect();
        Param::new(&v)
    }
    fn effector_frame(&self, ctx: &Context) -> Option<usize> {
        Some(ctx.humanoid.limb(LimbName::RightArm).end_frame)
    }
}

// --- a planner written here --------------------------------------------------------------

/// The simplest planner that meets the contract: the goal motion of each manipulation skill
/// from the start, in one piece, certified at the final resolution.
struct DirectReach {
    settings: PlannerSettings,
}

impl Planner for DirectReach {
    fn name(&self) -> &str {
        "direct_reach"
    }
    fn solve(&self, problem: &Problem, stop: &StopCondition) -> PlanResult {
        let mut stats = PlanStats::default();
        let mut checker = problem.checker().with_constraints(problem.goal.constraints.iter().cloned());
        let unsolved = |status, stats| PlanResult::unsolved(status, stats, self.settings.clone(), &problem.start.q);
        if let Err(r) = checker.check_in_mode(&problem.start.q, problem.start.mode) {
            return unsolved(Status::InfeasibleStart(r), stats);
        }
        let stop = stop.clone().with_time_limit(self.settings.time_limit);
        let ctx = &problem.ctx;
        for skill in problem.skills.iter().filter(|s| s.kind() == SkillKind::Manipulation) {
            if let Some(s) = stop.check(stats.expansions) {
                return unsolved(s, stats);
            }
            stats.expansions += 1;
            let Some(p) = skill.goal_param(ctx, &problem.start, &problem.goal) else { continue };
            let Ok(m) = skill.instantiate(ctx, &problem.start, &p) else { continue };
            if validate_motion(m.as_ref(), &mut checker, &self.settings.final_resolution).is_ok() {
                let mut r = unsolved(Status::Solved, stats);
                r.skills = in_sequence([Arc::<dyn Motion>::from(m)]);
                return r;
            }
        }
        unsolved(Status::Exhausted, stats)
    }
}

#[test]
fn algorithm_1_meets_the_contract_with_the_default_skills() {
    contract(&MultiSkill::default(), &setup("table_reach.toml"));
    contract(&MultiSkill::default(), &setup("palm_down_reach.toml"));
}

#[test]
fn a_skill_written_here_is_planned_with() {
    for scene in ["table_reach.toml", "hoap3_marker.toml"] {
        let mut problem = in_reach(scene);
        let mut skills: Vec<Arc<dyn Skill>> = vec![Arc::new(JointReach::new(&problem.ctx.humanoid))];
        skills.extend(default_set(&problem.goal, &problem.start).into_iter().filter(|s| s.kind() == SkillKind::Mobility));
        problem.skills = skills;
        let planner = MultiSkill::default();
        contract(&planner, &problem);
        let r = planner.solve(&problem, &StopCondition::none());
        assert_eq!(r.skills.last().unwrap().skill(), "joint_reach", "{scene}");
    }
}

#[test]
fn a_planner_written_here_meets_the_same_contract() {
    for scene in ["table_reach.toml", "hoap3_marker.toml"] {
        contract(&DirectReach { settings: PlannerSettings::default() }, &in_reach(scene));
    }
}

/// A sampler whose streams count their draws (shared) and hand them to the uniform stream.
struct Counting(Arc<AtomicUsize>);

struct CountingStream(Arc<AtomicUsize>, Box<dyn LandmarkStream>);

impl LandmarkSampler for Counting {
    fn stream(&self, ctx: &Context, skill: &dyn Skill, start: &State, goal: &Goal, step: f64) -> Box<dyn LandmarkStream> {
        Box::new(CountingStream(self.0.clone(), UniformSampler.stream(ctx, skill, start, goal, step)))
    }
}

impl LandmarkStream for CountingStream {
    fn draw(&mut self, ctx: &Context, skill: &dyn Skill, side: TreeSide, rng: &mut ChaCha8Rng) -> Draw {
        self.0.fetch_add(1, Ordering::Relaxed);
        self.1.draw(ctx, skill, side, rng)
    }
}

#[test]
fn the_reaching_search_draws_its_landmarks_from_the_problem_sampler() {
    // complex_reach: the straight reach hits the board, so the RRTs must grow.
    let sampler = Arc::new(Counting(Arc::new(AtomicUsize::new(0))));
    let problem = setup("complex_reach.toml").with_sampler(sampler.clone());
    let uniform = setup("complex_reach.toml");
    let settings = PlannerSettings { mobility: false, k1: 500, ..Default::default() };
    let r = MultiSkill::new(settings.clone()).solve(&problem, &StopCondition::none());
    assert_eq!(r.status, Status::Solved);
    let draws = sampler.0.load(Ordering::Relaxed);
    assert!(draws > 0, "the sampler was never asked");
    assert_eq!(draws, r.stats.landmarks_uniform, "every draw is counted, as uniform");
    assert_eq!(r.stats.landmarks_guided, 0);
    assert!(r.stats.reach_checks > 0 && r.stats.reach_checks <= r.stats.collision_checks);
    // The same draws as the skill's own sampling: the same plan.
    let u = MultiSkill::new(settings).solve(&uniform, &StopCondition::none());
    assert_eq!(motions(&r), motions(&u));
}

/// The right palm must stay below a height: a user constraint.
struct PalmBelow {
    z: f64,
    frame: usize,
    calls: AtomicUsize,
}

impl Constraint for PalmBelow {
    fn name(&self) -> &str {
        "palm below"
    }
    fn check(&self, h: &Humanoid, q: &[f64]) -> Result<(), String> {
        self.calls.fetch_add(1, Ordering::Relaxed);
        let z = h.frame_pose_of(q, self.frame).translation.z;
        if z <= self.z {
            Ok(())
        } else {
            Err(format!("the palm is at {z:.3} m, above {:.3} m", self.z))
        }
    }
}

#[test]
fn user_constraints_hold_at_every_sample_of_the_plan() {
    let base = setup("table_reach.toml");
    let h = base.ctx.humanoid.clone();
    let frame = h.limb(LimbName::RightArm).end_frame;
    // The target is 0.90 m high; a ceiling 2 cm above it bends the paths the reach may take.
    let ceiling = base.goal.target.z + 0.02;
    let (mut solved, mut higher_without) = (0, 0);
    for seed in 0..8 {
        let c = Arc::new(PalmBelow { z: ceiling, frame, calls: AtomicUsize::new(0) });
        let settings = PlannerSettings { seed, ..Default::default() };
        // As a problem constraint, and as a goal constraint (the manipulation motions only).
        for as_goal in [false, true] {
            let mut problem = base.clone();
            if as_goal {
                problem.goal.constraints.push(c.clone());
            } else {
                problem.constraints.push(c.clone());
            }
            let r = MultiSkill::new(settings.clone()).solve(&problem, &StopCondition::none());
            if r.status != Status::Solved {
                continue;
            }
            solved += 1;
            let (_, qs) = r.trajectory(200.0);
            let top = qs.iter().map(|q| h.frame_pose_of(q, frame).translation.z).fold(f64::MIN, f64::max);
            assert!(top <= ceiling + 1e-9, "seed {seed}: the palm went to {top:.3} m");
        }
        assert!(c.calls.load(Ordering::Relaxed) > 0);
        let free = MultiSkill::new(settings).solve(&base, &StopCondition::none());
        let (_, qs) = free.trajectory(200.0);
        higher_without += usize::from(qs.iter().any(|q| h.frame_pose_of(q, frame).translation.z > ceiling));
    }
    assert!(solved >= 12, "{solved} of 16 constrained plans solved");
    assert!(higher_without > 0, "no unconstrained plan went above the ceiling: the test shows nothing");
    // A constraint the start breaks: the start is infeasible, and the reason names it.
    let mut problem = base.clone();
    problem.constraints.push(Arc::new(PalmBelow { z: 0.0, frame, calls: AtomicUsize::new(0) }));
    let r = MultiSkill::default().solve(&problem, &StopCondition::none());
    match r.status {
        Status::InfeasibleStart(reason) => assert!(reason.to_string().contains("palm below"), "{reason}"),
        s => panic!("{s:?}"),
    }
}

#[test]
fn the_planner_names_no_skill() {
    // The planner sees skills only through their trait: no skill type, name or parameter
    // layout appears in its code (comments aside).
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/planner");
    let mut files = vec![dir.clone()];
    let mut checked = 0;
    while let Some(p) = files.pop() {
        if p.is_dir() {
            files.extend(std::fs::read_dir(&p).unwrap().map(|e| e.unwrap().path()));
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap();
            for word in ["Reach", "Balance", "Step", "\"reach_left\"", "\"reach_right\"", "\"balance\"", "\"step\"", "position_param", "pose_param", ".values["] {
                let named = code.match_indices(word).any(|(i, _)| {
                    // A whole word: not part of a longer identifier (`Stepping`, `OutOfReach`).
                    let ident = |c: char| c.is_alphanumeric() || c == '_';
                    let next = code[i + word.len()..].chars().next();
                    let prev = code[..i].chars().next_back();
                    word.starts_with(['"', '.']) || !(next.is_some_and(ident) || prev.is_some_and(ident))
                });
                assert!(!named, "{}:{}: the planner names a skill: {line}", p.display(), n + 1);
            }
        }
        checked += 1;
    }
    assert!(checked >= 10, "{checked} files");
}
