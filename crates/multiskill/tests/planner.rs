//! The planner's contract: same seed same plan, stop conditions honoured, infeasibility as a
//! status, every returned motion valid at the final resolution.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

use multiskill::math::DVec3;
use multiskill::planner::{MultiSkill, PlanResult, Planner, PlannerSettings, Problem, Status, StopCondition};
use multiskill::scene::{Hand, Scene, Task};
use multiskill::skills::{validate_motion, Context, Goal, Skill, State};
use multiskill::validity::Checker;

/// Algorithm 1 on a scene task with a given skill set.
fn plan(ctx: &Context, skills: &[Arc<dyn Skill>], start: &State, task: &Task, settings: &PlannerSettings, stop: &StopCondition) -> PlanResult {
    let problem = Problem::from_task(ctx.clone(), start.clone(), task).with_skills(skills.to_vec());
    MultiSkill::new(settings.clone()).solve(&problem, stop)
}

fn default_skills(task: &Task, start: &State) -> Vec<Arc<dyn Skill>> {
    multiskill::skills::default_set(&Goal::from_task(task), start)
}


fn setup(scene: &str) -> (Context, State, Task) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(scene);
    let scene = Arc::new(Scene::load(&path).unwrap());
    let placement = scene.humanoid.clone().unwrap();
    let h = Arc::new(placement.model.load().unwrap());
    let q = placement.standing(&h);
    let mode = Checker::new(&h, &scene).mode(&q).unwrap();
    let task = scene.task.clone().unwrap();
    (Context::new(h, scene).unwrap(), State { q, t: 0.0, mode }, task)
}

#[test]
fn the_same_seed_gives_the_same_plan_and_it_is_valid() {
    let (ctx, start, task) = setup("table_reach.toml");
    let skills = default_skills(&task, &start);
    for seed in 0..3 {
        let s = PlannerSettings { seed, ..Default::default() };
        let a = plan(&ctx, &skills, &start, &task, &s, &StopCondition::none());
        let b = plan(&ctx, &skills, &start, &task, &s, &StopCondition::none());
        assert_eq!(a.status, Status::Solved, "seed {seed}");
        let names = |r: &multiskill::planner::PlanResult| r.skills.iter().map(|s| (s.skill().to_string(), s.motion.param().clone())).collect::<Vec<_>>();
        assert_eq!(names(&a), names(&b), "seed {seed}: different plans");
        assert_eq!(a.trajectory(30.0), b.trajectory(30.0));
        // Independent re-check at a finer resolution than the planner's own.
        let mut checker = Checker::new(&ctx.humanoid, &ctx.scene);
        let fine = multiskill::skills::Resolution { max_travel: 0.003, max_joint: 0.3f64.to_radians() };
        for s in &a.skills {
            validate_motion(s.motion.as_ref(), &mut checker, &fine).unwrap_or_else(|f| panic!("seed {seed}: {} {f}", s.skill()));
        }
        // The hand ends on the target.
        let mut q = start.q.clone();
        a.config_at(a.duration(), &mut q);
        let h = &ctx.humanoid;
        let hand = h.frame_pose(&h.fk(&q), h.frame("right_hand").unwrap()).translation;
        assert!((hand - task.target).length() <= task.tolerance, "seed {seed}: hand {} m from the target", (hand - task.target).length());
    }
}

#[test]
fn stop_conditions_end_the_search_with_their_status() {
    let (ctx, start, mut task) = setup("table_reach.toml");
    task.target = DVec3::new(30.0, 0.0, 1.0); // far away: a 30 m walk, then the reach
    task.hand = Hand::Right;
    let skills = default_skills(&task, &start);
    let t = Instant::now();
    let s = PlannerSettings { time_limit: 0.2, ..Default::default() };
    let r = plan(&ctx, &skills, &start, &task, &s, &StopCondition::none());
    let took = t.elapsed().as_secs_f64();
    assert!(matches!(r.status, Status::TimedOut | Status::TargetNeverInRange | Status::Exhausted), "{:?}", r.status);
    assert!(took < 0.2 + 0.05, "took {took} s for a 0.2 s limit");
    // The walk is one expansion and the reach at least another: one is not enough.
    let s = PlannerSettings { max_expansions: 1, ..Default::default() };
    let r = plan(&ctx, &skills, &start, &task, &s, &StopCondition::none());
    assert_eq!(r.status, Status::ExpansionLimit);
    assert!(r.stats.expansions <= 1);
    let flag = Arc::new(AtomicBool::new(true));
    let r = plan(&ctx, &skills, &start, &task, &PlannerSettings::default(), &StopCondition::none().with_cancel(flag));
    assert_eq!(r.status, Status::Cancelled);
}

#[test]
fn an_invalid_start_is_a_status() {
    let (ctx, mut start, task) = setup("table_reach.toml");
    start.q[2] += 0.3; // floating: no foot on the floor
    let r = plan(&ctx, &default_skills(&task, &start), &start, &task, &PlannerSettings::default(), &StopCondition::none());
    assert!(matches!(r.status, Status::InfeasibleStart(_)), "{:?}", r.status);
    assert!(r.skills.is_empty());
}

#[test]
fn without_mobility_an_out_of_range_target_is_never_in_range() {
    let (ctx, start, task) = setup("table_reach.toml");
    let s = PlannerSettings { mobility: false, ..Default::default() };
    let r = plan(&ctx, &default_skills(&task, &start), &start, &task, &s, &StopCondition::none());
    assert_eq!(r.status, Status::TargetNeverInRange, "the table target is beyond the arm from the start");
}

#[test]
fn concurrent_reach_shortens_the_plan_and_stays_valid() {
    let (ctx, start, task) = setup("table_reach.toml");
    let skills = default_skills(&task, &start);
    let mut shorter = 0;
    for seed in 0..3 {
        let seq = plan(&ctx, &skills, &start, &task, &PlannerSettings { seed, ..Default::default() }, &StopCondition::none());
        let con = plan(&ctx, &skills, &start, &task, &PlannerSettings { seed, concurrent: Some(0.5), ..Default::default() }, &StopCondition::none());
        assert_eq!(con.status, Status::Solved);
        let mut checker = Checker::new(&ctx.humanoid, &ctx.scene);
        for s in &con.skills {
            validate_motion(s.motion.as_ref(), &mut checker, &con.settings.final_resolution).unwrap();
        }
        if con.skills.iter().any(|s| s.skill().contains('+')) {
            assert!(con.duration() < seq.duration(), "seed {seed}: {} vs {}", con.duration(), seq.duration());
            shorter += 1;
        }
    }
    assert!(shorter > 0, "no plan overlapped its reach with the last mobility motion");
}

#[test]
fn the_lazy_reach_search_returns_only_validated_motions() {
    // complex_reach: the straight reach hits the board, so the trees grow and many of their
    // lazily added edges turn out invalid when a path through them is tried. Whatever was
    // cut off, each returned path is a chain of valid reach motions from the start posture
    // to the goal posture, and fewer motions were validated than nodes were added.
    use multiskill::planner::{GrowEnv, PlanStats, ManipulationTrees, UniformSampler};
    use multiskill::skills::Reach;
    use rand::SeedableRng;
    let (ctx, start, task) = setup("complex_reach.toml");
    let skill = Reach::new(multiskill::LimbName::RightArm, Default::default());
    let settings = PlannerSettings::default();
    let goal_param = Reach::position_param(task.target, None);
    let mut goal_q = start.q.clone();
    skill.instantiate(&ctx, &start, &goal_param).unwrap().eval(1.0, &mut goal_q).unwrap();
    let (mut cut, mut solved) = (0, 0);
    for seed in 0..6 {
        let mut checker = Checker::new(&ctx.humanoid, &ctx.scene);
        let goal = Goal::from_task(&task);
        let mut trees = ManipulationTrees::new(&ctx, &skill, &start, goal_q.clone(), &goal, &UniformSampler, settings.rrt_step);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut stats = PlanStats::default();
        let stop = StopCondition::none();
        let path = (0..20).find_map(|expansions| {
            let mut env = GrowEnv { checker: &mut checker, settings: &settings, rng: &mut rng, stop: &stop, expansions, stats: &mut stats };
            trees.grow(&ctx, &skill, &mut env)
        });
        let Some(path) = path else { continue };
        solved += 1;
        let lazy = trees.lazy_stats();
        cut += lazy.edges_invalid;
        assert!(path.len() >= 2, "seed {seed}: the direct reach is not valid here");
        let mut fresh = Checker::new(&ctx.humanoid, &ctx.scene);
        let mut q = start.q.clone();
        for (k, m) in path.iter().enumerate() {
            assert_eq!(m.start(), &q[..], "seed {seed}: motion {k} does not start where the previous ends");
            validate_motion(m.as_ref(), &mut fresh, &settings.reach_resolution).unwrap_or_else(|f| panic!("seed {seed}: motion {k}: {f}"));
            m.eval(1.0, &mut q).unwrap();
        }
        let h = &ctx.humanoid;
        let hand = h.frame_pose(&h.fk(&q), h.limb(multiskill::LimbName::RightArm).end_frame).translation;
        assert!((hand - task.target).length() <= task.tolerance, "seed {seed}: the path ends {} m from the target", (hand - task.target).length());
        // Lazy: start-tree edges are validated once at most, and only on candidate paths.
        assert!(lazy.edges_validated < lazy.nodes_added, "seed {seed}: {lazy:?}: not lazy");
        assert!(lazy.forward_motions + lazy.edges_validated >= lazy.connections, "seed {seed}: {lazy:?}");
    }
    assert!(solved >= 5, "{solved}/6 seeds solved");
    assert!(cut > 0, "no edge was ever found invalid: the test does not exercise the cut-off");
}

/// The `Skill` methods a test's wrapper skill hands to its `inner` skill unchanged (all but
/// `instantiate`, which the wrapper changes).
macro_rules! delegate_to_inner {
    () => {
        fn name(&self) -> &str {
            self.inner.name()
        }
        fn kind(&self) -> multiskill::skills::SkillKind {
            self.inner.kind()
        }
        fn explorative(&self) -> bool {
            self.inner.explorative()
        }
        fn repeat_rule(&self) -> multiskill::skills::RepeatRule {
            self.inner.repeat_rule()
        }
        fn param_space(&self) -> &multiskill::skills::ParamSpace {
            self.inner.param_space()
        }
        fn applicable(&self, ctx: &Context, state: &State) -> bool {
            self.inner.applicable(ctx, state)
        }
        fn sample(&self, ctx: &Context, state: &State, goal: &multiskill::skills::Goal, rng: &mut rand_chacha::ChaCha8Rng) -> multiskill::skills::Param {
            self.inner.sample(ctx, state, goal, rng)
        }
    };
}

/// Balance that refuses its first `refuse` instantiations: a state whose mobility samples are
/// all refused, as the root of some seeds once was.
struct Refusing {
    inner: multiskill::skills::Balance,
    refuse: usize,
    calls: Arc<std::sync::atomic::AtomicUsize>,
}

impl multiskill::skills::Skill for Refusing {
    delegate_to_inner!();
    fn instantiate(&self, ctx: &Context, state: &State, p: &multiskill::skills::Param) -> Result<Box<dyn multiskill::skills::Motion>, multiskill::skills::SkillFailure> {
        if self.calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed) < self.refuse {
            return Err(multiskill::skills::SkillFailure::NotApplicable("refused by the test".into()));
        }
        self.inner.instantiate(ctx, state, p)
    }
}

fn with_refusing_balance(task: &Task, start: &State, refuse: usize) -> Vec<Arc<dyn Skill>> {
    with_refusing_balance_counted(task, start, refuse, Default::default())
}

fn with_refusing_balance_counted(task: &Task, start: &State, refuse: usize, calls: Arc<std::sync::atomic::AtomicUsize>) -> Vec<Arc<dyn Skill>> {
    default_skills(task, start)
        .into_iter()
        .map(|s| -> Arc<dyn Skill> {
            if s.name() == "balance" {
                Arc::new(Refusing { inner: multiskill::skills::Balance::new(Default::default()), refuse, calls: calls.clone() })
            } else {
                s
            }
        })
        .collect()
}

#[test]
fn a_state_whose_samples_are_all_refused_is_expanded_again() {
    // book_shelf needs mobility; at the root only balance applies (both feet support).
    let (ctx, start, task) = setup("book_shelf.toml");
    // No refills: only the re-expansion of a barren state is at work.
    let s = PlannerSettings { seed: 1, k2: 4, sample_attempts: 1, refills: 0, ..Default::default() };
    // Every draw of the root's first expansion (k2 = 4) and of its next is refused.
    let r = plan(&ctx, &with_refusing_balance(&task, &start, 8), &start, &task, &s, &StopCondition::none());
    assert_eq!(r.status, Status::Solved, "{:?}", r.stats);
    assert!(r.stats.expansions >= 3, "the root was expanded {} times", r.stats.expansions);
    // Refused more often than the retries allow: a status, not a hang (1 + 4 retries).
    let r = plan(&ctx, &with_refusing_balance(&task, &start, 1_000_000), &start, &task, &s, &StopCondition::none());
    assert_eq!(r.status, Status::TargetNeverInRange);
    assert_eq!(r.stats.expansions, 5);
    // Refills: when Q runs dry every live state is expanded once more, 8 rounds by default.
    let s = PlannerSettings { seed: 1, k2: 4, sample_attempts: 1, ..Default::default() };
    let r = plan(&ctx, &with_refusing_balance(&task, &start, 1_000_000), &start, &task, &s, &StopCondition::none());
    assert_eq!(r.status, Status::TargetNeverInRange);
    assert_eq!(r.stats.expansions, 5 + s.refills);
    // Refused for longer than the retries, then no more: the refills carry the search on.
    let r = plan(&ctx, &with_refusing_balance(&task, &start, 4 * 7), &start, &task, &s, &StopCondition::none());
    assert_eq!(r.status, Status::Solved, "{:?}", r.stats);
}

#[test]
fn refused_draws_are_drawn_again_up_to_the_attempts() {
    let (ctx, start, task) = setup("book_shelf.toml");
    // k2 = 4, 3 attempts: the root may draw 12; the first 6 are refused, so it draws on until
    // half of k2 is produced (2 more), and no re-expansion is needed.
    let s = PlannerSettings { seed: 1, k2: 4, sample_attempts: 3, max_expansions: 2, ..Default::default() };
    let calls = Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let r = plan(&ctx, &with_refusing_balance_counted(&task, &start, 6, calls.clone()), &start, &task, &s, &StopCondition::none());
    assert!(r.stats.tree_states > 1, "no child after the refused draws: {:?}", r.stats);
    // The second expansion stops at its first draw (the expansion limit): 8 draws in all.
    assert_eq!(calls.load(std::sync::atomic::Ordering::Relaxed), 8, "{:?}", r.stats);
    // With one attempt, the same refusals leave the root barren: it is expanded again.
    let s = PlannerSettings { seed: 1, k2: 4, sample_attempts: 1, max_expansions: 3, ..Default::default() };
    let calls = Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let r = plan(&ctx, &with_refusing_balance_counted(&task, &start, 6, calls.clone()), &start, &task, &s, &StopCondition::none());
    assert_eq!(r.stats.tree_states, 1 + 2, "{:?}", r.stats); // draws 7 and 8 of the second expansion
}

#[test]
fn the_feet_alternate_and_balance_runs_at_most_twice() {
    for scene in ["human_marker.toml", "hoap3_marker.toml", "human_obstacles.toml", "table_reach.toml"] {
        let (ctx, start, task) = setup(scene);
        let skills = default_skills(&task, &start);
        let mut solved = 0;
        for seed in 0..20 {
            let r = plan(&ctx, &skills, &start, &task, &PlannerSettings { seed, ..Default::default() }, &StopCondition::none());
            if r.status != Status::Solved {
                continue;
            }
            solved += 1;
            let names: Vec<&str> = r.skills.iter().map(|s| s.skill()).collect();
            for w in names.windows(3) {
                assert!(!(w[0] == "balance" && w[1] == "balance" && w[2] == "balance"), "{scene} seed {seed}: {names:?}");
            }
            // The feet alternate: a step never starts from the mode the previous step started
            // from (the same foot free), whatever balance motions came between.
            let starts: Vec<_> = r.skills.iter().filter(|s| s.skill() == "step").map(|s| s.motion.start_mode()).collect();
            for w in starts.windows(2) {
                assert_ne!(w[0], w[1], "{scene} seed {seed}: the same foot steps twice: {names:?}");
            }
        }
        // Statements over many seeds: at most one of 20 may end at the expansion limit (the
        // reach now starts only with the weight on both feet; human_obstacles seed 16 does).
        assert!(solved >= 19, "{scene}: {solved} of 20 solved");
    }
}

#[test]
fn merged_balance_motions_shorten_the_plan_and_keep_it_continuous_and_valid() {
    let (ctx, start, task) = setup("table_reach.toml");
    let skills = default_skills(&task, &start);
    let fine = multiskill::skills::Resolution { max_travel: 0.003, max_joint: 0.3f64.to_radians() };
    let mut fewer = 0;
    for seed in 0..5 {
        let merged = plan(&ctx, &skills, &start, &task, &PlannerSettings { seed, ..Default::default() }, &StopCondition::none());
        let plain = plan(&ctx, &skills, &start, &task, &PlannerSettings { seed, merge_mobility: false, ..Default::default() }, &StopCondition::none());
        assert_eq!(merged.status, Status::Solved, "seed {seed}");
        assert_eq!(plain.status, Status::Solved, "seed {seed}");
        // The same search: merging only rewrites the solution it found.
        assert_eq!(merged.stats.expansions, plain.stats.expansions, "seed {seed}");
        assert!(merged.skills.len() <= plain.skills.len(), "seed {seed}");
        fewer += usize::from(merged.skills.len() < plain.skills.len());
        // Each motion starts where the previous one ended (a merged motion ends within 1e-9
        // of the pair it replaces: a re-made IK solution, equal up to rounding), and is valid.
        let mut checker = Checker::new(&ctx.humanoid, &ctx.scene);
        let mut end = start.q.clone();
        for s in &merged.skills {
            let gap = s.motion.start().iter().zip(&end).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(gap <= 1e-9, "seed {seed}: {} starts {gap} away from where the plan is", s.skill());
            validate_motion(s.motion.as_ref(), &mut checker, &fine).unwrap_or_else(|f| panic!("seed {seed}: {} {f}", s.skill()));
            s.motion.eval(1.0, &mut end).unwrap();
        }
    }
    assert!(fewer > 0, "no plan had two balance motions to merge");
}

#[test]
fn an_oriented_task_ends_with_the_hand_turned_within_tolerance() {
    let (ctx, start, task) = setup("palm_down_reach.toml");
    let o = task.orientation.expect("the scene gives an orientation");
    let skills = default_skills(&task, &start);
    let h = &ctx.humanoid;
    let frame = h.limb(multiskill::LimbName::RightArm).end_frame;
    let mut solved = 0;
    for seed in 0..10 {
        let r = plan(&ctx, &skills, &start, &task, &PlannerSettings { seed, ..Default::default() }, &StopCondition::none());
        if r.status != Status::Solved {
            continue;
        }
        solved += 1;
        let mut q = start.q.clone();
        r.config_at(r.duration(), &mut q);
        let hand = h.frame_pose_of(&q, frame);
        let angle = multiskill::math::rotation_angle_between(o, hand.rotation);
        assert!(angle <= task.angular_tolerance, "seed {seed}: the hand ends {:.2}° from the orientation", angle.to_degrees());
        assert!((hand.translation - task.target).length() <= task.tolerance, "seed {seed}");
    }
    assert!(solved >= 9, "{solved} of 10 seeds solved");
    // Without the orientation the hand ends anyhow: the orientation is what turned it.
    let free = Task { orientation: None, ..task.clone() };
    let r = plan(&ctx, &default_skills(&free, &start), &start, &free, &PlannerSettings::default(), &StopCondition::none());
    let mut q = start.q.clone();
    r.config_at(r.duration(), &mut q);
    assert!(multiskill::math::rotation_angle_between(o, h.frame_pose_of(&q, frame).rotation) > 10f64.to_radians());
}

#[test]
fn an_orientation_out_of_the_arms_reach_is_a_status() {
    // HOAP-3's 5-DOF arm cannot choose its hand's orientation: the position is in range
    // (the scene's task is solved without one), the orientation never.
    let (ctx, start, mut task) = setup("hoap3_marker.toml");
    let s = PlannerSettings { max_expansions: 300, ..Default::default() };
    let r = plan(&ctx, &default_skills(&task, &start), &start, &task, &s, &StopCondition::none());
    assert_eq!(r.status, Status::Solved);
    task.orientation = Some(multiskill::math::DQuat::from_rotation_x(1.0));
    let r = plan(&ctx, &default_skills(&task, &start), &start, &task, &s, &StopCondition::none());
    assert_eq!(r.status, Status::OrientationOutOfReach, "{:?}", r.stats);
    assert!(r.skills.is_empty());
    // The human arm, turned so that the fingers point back at the body from in front of it.
    let (ctx, start, mut task) = setup("table_reach.toml");
    task.orientation = Some(multiskill::math::DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2));
    let r = plan(&ctx, &default_skills(&task, &start), &start, &task, &PlannerSettings { max_expansions: 200, ..Default::default() }, &StopCondition::none());
    assert!(matches!(r.status, Status::OrientationOutOfReach | Status::Solved), "{:?}", r.status);
    if r.status == Status::Solved {
        let mut q = start.q.clone();
        r.config_at(r.duration(), &mut q);
        let hand = ctx.humanoid.frame_pose_of(&q, ctx.humanoid.limb(multiskill::LimbName::RightArm).end_frame);
        assert!(multiskill::math::rotation_angle_between(task.orientation.unwrap(), hand.rotation) <= task.angular_tolerance);
    }
}

#[test]
fn a_state_whose_reach_share_is_spent_waits_for_a_refill_and_then_grows_on() {
    // complex_reach without mobility, one RRT extension per manipulation expansion: the
    // start state alone, whose trees take a hundred growths or more to connect. With a share
    // of 5 growths per round the state waits after every 5 (a pop that grows nothing), Q runs
    // dry, and a refill (not counted in `refills`) lets it grow on: the same growths in the
    // same order, so the same trees and plan, and only the waiting pops more.
    let (ctx, start, task) = setup("complex_reach.toml");
    let skills = default_skills(&task, &start);
    for seed in 0..4 {
        let free = PlannerSettings { seed, mobility: false, k1: 1, refills: 0, ..Default::default() };
        let shared = PlannerSettings { reach_rounds: 5, ..free.clone() };
        let (a, b) = (plan(&ctx, &skills, &start, &task, &free, &StopCondition::none()), plan(&ctx, &skills, &start, &task, &shared, &StopCondition::none()));
        assert_eq!((a.status, b.status), (Status::Solved, Status::Solved), "seed {seed}");
        assert_eq!(a.stats.rrt_nodes, b.stats.rrt_nodes, "seed {seed}: the same growths");
        assert!(b.stats.expansions > a.stats.expansions + a.stats.expansions / 10, "seed {seed}: {} pops with the share against {} without", b.stats.expansions, a.stats.expansions);
    }
}

#[test]
fn a_walk_is_tried_only_for_a_target_that_needs_one_from_the_start() {
    use multiskill::skills::{StepSettings, Walk, WalkSettings};
    // human_obstacles' target is within the arm's reach plus two steps of the start: before
    // the start counted, the states that had stepped away from it needed a walk and tried
    // one (seeds 1 and 2: two footstep searches of 20,000 expansions each, most of their
    // time). A target across the room needs one from the start.
    for (scene, needs) in [("human_obstacles.toml", false), ("walking/human_across_room.toml", true)] {
        let (ctx, start, task) = setup(scene);
        let walk = Arc::new(Walk::for_task(WalkSettings::default(), StepSettings::default(), &Goal::from_task(&task), &start));
        let skills: Vec<Arc<dyn Skill>> = default_skills(&task, &start).into_iter().map(|s| if s.name() == "walk" { walk.clone() as Arc<dyn Skill> } else { s }).collect();
        for seed in 0..4 {
            let r = plan(&ctx, &skills, &start, &task, &PlannerSettings { seed, ..Default::default() }, &StopCondition::none());
            assert_eq!(r.status, Status::Solved, "{scene} seed {seed}");
        }
        if needs {
            assert!(walk.footstep_searches() >= 1, "{scene}: no walk tried");
        } else {
            assert_eq!(walk.footstep_searches(), 0, "{scene}: a walk was tried");
        }
    }
}

/// A walk whose footstep search ran out of its budget goes toward the goal, and is then not
/// tried again from the stance it started from (another goal stance's search from there
/// would spend its budget the same way: before, four did, and spent the walk's give-up on
/// the floor before the planner walked on from where the first ended). From its end it is.
#[test]
fn a_walk_that_went_part_of_the_way_is_not_tried_again_from_its_start() {
    use multiskill::skills::{StepSettings, Walk, WalkSettings};
    use rand::SeedableRng;
    let (ctx, start, task) = setup("walking/human_across_room.toml");
    let goal = Goal::from_task(&task);
    // A budget too small for the way across the room.
    let walk = Walk::for_task(WalkSettings { max_expansions: 100, ..Default::default() }, StepSettings::default(), &goal, &start);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    assert!(walk.applicable(&ctx, &start));
    let p = walk.sample(&ctx, &start, &goal, &mut rng);
    assert!(walk.footsteps(&ctx, &start, &p).expect("a way toward the goal").epsilon.is_nan(), "the search reached the goal: the budget is not too small");
    let m = walk.instantiate(&ctx, &start, &p).expect("the walk toward the goal is made");
    let end = State { q: m.base().end.clone(), t: 0.0, mode: m.base().end_mode };
    let searches = walk.footstep_searches();
    assert!(!walk.applicable(&ctx, &start), "the walk is tried again from its start");
    let again = walk.sample(&ctx, &start, &goal, &mut rng);
    assert!(walk.instantiate(&ctx, &start, &again).is_err(), "a second walk from the start was made");
    assert_eq!(walk.footstep_searches(), searches, "a second walk from the start searched");
    assert!(walk.applicable(&ctx, &end), "the walk is not tried from where the first ended");
}

/// A walk starts upright: from a state whose trunk is bent forward further than one weight
/// shift straightens it (the balance's region: 15° back), as the planner's balance bends it
/// for a reach, it is not tried (before, such walks failed at their first shift, each after
/// a footstep search; straightening further there would lean the trunk beyond 15° while
/// stepping). A bend within that is walked from.
#[test]
fn a_walk_starts_from_an_upright_trunk() {
    use multiskill::skills::{BalanceSettings, StepSettings, Walk, WalkSettings};
    use rand::SeedableRng;
    let (ctx, start, task) = setup("walking/human_across_room.toml");
    let goal = Goal::from_task(&task);
    let walk = Walk::for_task(WalkSettings::default(), StepSettings::default(), &goal, &start);
    let straightens = -BalanceSettings::default().min_pitch;
    // The trunk bent forward: the root (the pelvis, which the whole upper body turns with)
    // pitched about its own lateral axis, as the balance's positive pitch bends it.
    let bent = |pitch: f64| {
        let mut q = start.q.clone();
        let root = multiskill::Humanoid::root_pose(&q);
        q[3..7].copy_from_slice(&(root.rotation * multiskill::math::DQuat::from_rotation_y(pitch)).to_array());
        State { q, ..start.clone() }
    };
    assert!(walk.applicable(&ctx, &start));
    assert!(walk.applicable(&ctx, &bent(0.8 * straightens)), "a walk is not tried from a bend one shift straightens");
    let far = bent(1.5 * straightens);
    assert!(!walk.applicable(&ctx, &far), "a walk is tried from a bend of {:.2} rad", 1.5 * straightens);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let p = walk.sample(&ctx, &start, &goal, &mut rng);
    assert!(walk.instantiate(&ctx, &far, &p).is_err());
    assert_eq!(walk.footstep_searches(), 0, "the bent state's walk searched");
}

/// An expansion makes one walk (`Skill::motions_per_expansion`), where it makes k2 motions
/// of the other mobility skills: each walk is a footstep search and tens of steps, and its
/// goal stances are alike. A walk across the room, two expansions: at most a footstep search
/// each (with k2 = 4 walks, the root's expansion alone made four).
#[test]
fn an_expansion_makes_one_walk() {
    use multiskill::skills::{StepSettings, Walk, WalkSettings};
    let (ctx, start, task) = setup("walking/human_across_room.toml");
    let walk = Arc::new(Walk::for_task(WalkSettings::default(), StepSettings::default(), &Goal::from_task(&task), &start));
    assert_eq!(walk.motions_per_expansion(4), 1);
    let skills: Vec<Arc<dyn Skill>> = default_skills(&task, &start).into_iter().map(|s| if s.name() == "walk" { walk.clone() as Arc<dyn Skill> } else { s }).collect();
    let r = plan(&ctx, &skills, &start, &task, &PlannerSettings { seed: 0, ..Default::default() }, &StopCondition::none().with_max_expansions(2));
    assert!(r.stats.expansions <= 2, "{} expansions", r.stats.expansions);
    assert!((1..=2).contains(&walk.footstep_searches()), "{} walks searched for in two expansions", walk.footstep_searches());
}

/// A mobility skill that makes another's motions, but breaks every other motion that moves
/// the root by 10 cm or more (so that the search's 3 cm check has samples inside it) for
/// 0 < s < ½, away from the two phases a child is checked at when made (its end and its
/// middle): the body jumps a metre up there. Counts the motions made, those broken, those
/// checked in full (evaluated at a phase other than ½, 1), and the motions made from a state
/// below a broken one (the start of a motion whose start was the end of a broken one).
struct BrokenInside {
    inner: Arc<dyn Skill>,
    counts: Arc<BrokenCounts>,
}

#[derive(Default)]
struct BrokenCounts {
    made: std::sync::atomic::AtomicUsize,
    broken: std::sync::atomic::AtomicUsize,
    checked_in_full: std::sync::atomic::AtomicUsize,
    built_on_broken: std::sync::atomic::AtomicUsize,
    /// Per motion made, by its end configuration (bits): its start's, and whether it is broken.
    made_from: std::sync::Mutex<std::collections::HashMap<Vec<u64>, (Vec<u64>, bool)>>,
}

fn bits(q: &[f64]) -> Vec<u64> {
    q.iter().map(|v| v.to_bits()).collect()
}

struct BrokenMotion {
    inner: Box<dyn multiskill::skills::Motion>,
    broken: bool,
    checked: AtomicBool,
    counts: Arc<BrokenCounts>,
}

impl multiskill::skills::Motion for BrokenMotion {
    fn base(&self) -> &multiskill::skills::MotionBase {
        self.inner.base()
    }
    fn eval_inside(&self, s: f64, q: &mut [f64]) -> Result<(), multiskill::skills::SkillFailure> {
        use std::sync::atomic::Ordering::Relaxed;
        if s != 0.5 && !self.checked.swap(true, Relaxed) {
            self.counts.checked_in_full.fetch_add(1, Relaxed);
        }
        self.inner.eval_inside(s, q)?;
        if self.broken && s < 0.5 {
            q[2] += 1.0;
        }
        Ok(())
    }
    fn tracked_frames(&self, out: &mut [usize; 4]) -> usize {
        self.inner.tracked_frames(out)
    }
    fn check_mode(&self, s: f64) -> Option<multiskill::validity::Mode> {
        self.inner.check_mode(s)
    }
    fn moving_limb(&self) -> Option<multiskill::LimbName> {
        self.inner.moving_limb()
    }
}

impl multiskill::skills::Skill for BrokenInside {
    delegate_to_inner!();
    fn instantiate(&self, ctx: &Context, state: &State, p: &multiskill::skills::Param) -> Result<Box<dyn multiskill::skills::Motion>, multiskill::skills::SkillFailure> {
        use std::sync::atomic::Ordering::Relaxed;
        let inner = self.inner.instantiate(ctx, state, p)?;
        let c = &self.counts;
        let n = c.made.fetch_add(1, Relaxed);
        let b = inner.base();
        let root_travel = (DVec3::from_slice(&b.end[0..3]) - DVec3::from_slice(&b.start[0..3])).length();
        let broken = root_travel >= 0.1 && n.is_multiple_of(2);
        if broken {
            c.broken.fetch_add(1, Relaxed);
        }
        let mut made_from = c.made_from.lock().unwrap();
        // This state's motion, and the one before it: a broken one two back means that the
        // state this one starts from was expanded on a broken motion's state.
        let before = made_from.get(&bits(&state.q)).and_then(|(start, _)| made_from.get(start));
        if before.is_some_and(|&(_, was_broken)| was_broken) {
            c.built_on_broken.fetch_add(1, Relaxed);
        }
        made_from.insert(bits(&b.end), (bits(&b.start), broken));
        Ok(Box::new(BrokenMotion { inner, broken, checked: AtomicBool::new(false), counts: c.clone() }))
    }
}

#[test]
fn mobility_motions_are_checked_in_full_only_before_something_is_built_on_them() {
    // human_obstacles needs two steps, and a balance motion before and after each.
    let (ctx, start, task) = setup("human_obstacles.toml");
    let mut solved = 0;
    for seed in 0..4 {
        let counts = Arc::new(BrokenCounts::default());
        let skills: Vec<Arc<dyn Skill>> = default_skills(&task, &start)
            .into_iter()
            .map(|s| -> Arc<dyn Skill> {
                if s.kind() == multiskill::skills::SkillKind::Mobility {
                    Arc::new(BrokenInside { inner: s, counts: counts.clone() })
                } else {
                    s
                }
            })
            .collect();
        let r = plan(&ctx, &skills, &start, &task, &PlannerSettings { seed, ..Default::default() }, &StopCondition::none());
        let load = |c: &std::sync::atomic::AtomicUsize| c.load(std::sync::atomic::Ordering::Relaxed);
        let (made, broken, checked_in_full, built_on_broken) = (load(&counts.made), load(&counts.broken), load(&counts.checked_in_full), load(&counts.built_on_broken));
        if r.status != Status::Solved {
            continue;
        }
        solved += 1;
        assert!(broken > 0, "seed {seed}: no motion was broken: the test does not exercise the check");
        // A broken motion's state may be expanded (its children made), but no state below it:
        // the motion is checked in full first, and taken out with its subtree.
        assert_eq!(built_on_broken, 0, "seed {seed}: motions made below a broken motion");
        // Every broken motion that came in the way of a reach was caught by the search's own
        // check, before the reach grew: none reached the final re-check, nor the plan.
        assert_eq!(r.stats.recheck_failures, 0, "seed {seed}: {:?}", r.stats);
        let mut checker = Checker::new(&ctx.humanoid, &ctx.scene);
        r.recheck(&mut checker, &PlannerSettings::default().final_resolution).unwrap_or_else(|f| panic!("seed {seed}: {f:?}"));
        // Lazy: most motions made are never checked in full (their states are never built on;
        // a fifth to a quarter are, on these seeds), where an eager search checks them all.
        assert!(3 * checked_in_full < made, "seed {seed}: {checked_in_full} of {made} motions checked in full");
    }
    assert!(solved >= 3, "{solved}/4 seeds solved");
}

/// A walk's edge cost (`Motion::length`) is how far the body went: the path of its stance's
/// mid-point, half of each step's sole travel, as the goal distance it is weighed against
/// measures. Not the gait's own motions (the lifts, the weight shifted from sole to sole
/// each step): those cost a body of short steps (hoap3) several times the way walked, and its
/// walks were left behind every lean near the start (hoap3_pillar, 0 of 3 seeds; 10 of 10
/// with this cost). On the human across the room and on hoap3's pillar.
#[test]
fn a_walk_costs_the_way_the_body_went() {
    use multiskill::skills::{StepSettings, Walk, WalkSettings};
    use multiskill::LimbName;
    use rand::SeedableRng;
    for scene in ["walking/human_across_room.toml", "walking/hoap3_pillar.toml"] {
        let (ctx, start, task) = setup(scene);
        let goal = Goal::from_task(&task);
        let walk = Walk::for_task(WalkSettings::default(), StepSettings::default(), &goal, &start);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let m = (0..4).find_map(|_| walk.instantiate(&ctx, &start, &walk.sample(&ctx, &start, &goal, &mut rng)).ok()).unwrap_or_else(|| panic!("{scene}: no walk"));
        let h = &*ctx.humanoid;
        let poses = h.fk(&start.q);
        let mut at = [LimbName::LeftLeg, LimbName::RightLeg].map(|l| h.frame_pose(&poses, h.limb(l).end_frame).translation.truncate());
        let memo = m.memo();
        let mut way = 0.0;
        for f in memo.chunks(4) {
            let (k, p) = (f[0] as usize, multiskill::math::DVec2::new(f[1], f[2]));
            way += 0.5 * (p - at[k]).length();
            at[k] = p;
        }
        assert!((m.length() - way).abs() < 1e-9, "{scene}: length {} against the stance's way {way}", m.length());
        // The stance went at least the straight way from its start to its end.
        let mid = |q: &[f64]| {
            let p = h.fk(q);
            let f = [LimbName::LeftLeg, LimbName::RightLeg].map(|l| h.frame_pose(&p, h.limb(l).end_frame).translation.truncate());
            0.5 * (f[0] + f[1])
        };
        assert!(m.length() >= (mid(&m.base().end) - mid(&start.q)).length() - 1e-9, "{scene}");
    }
}
