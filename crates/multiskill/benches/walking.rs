//! The Rust half of bench/walking.py: the walk's footstep planning on the walking scenes
//! (examples/walking/) and on random pillar layouts, ARA* (the walk's schedule and budget)
//! against A* with ε = 1 on the same lattice. One JSON object per line on stdout.
//!
//! cargo bench -p multiskill --bench walking -- [--seeds N] [--layouts N] [--plan-layouts SECONDS] SCENE.toml...
//!
//! `--plan-layouts S` also plans each layout's whole task (the multi-skill planner, default
//! skills, a time limit of S seconds): `whole_status`, `whole_ms`, `whole_walks`.

use std::sync::Arc;
use std::time::Instant;

use multiskill::footsteps::NoPlan;
use multiskill::math::{DQuat, DVec3, Pose};
use multiskill::obstacle::{Geometry, Obstacle};
use multiskill::planner::{MultiSkill, Planner, PlannerSettings, Problem, StopCondition};
use multiskill::scene::Scene;
use multiskill::skills::{Context, Goal, Skill, State, StepSettings, Walk, WalkSettings};
use multiskill::validity::Mode;
use multiskill::Humanoid;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The reference A*'s budget: large enough to prove its plans on these walks.
const REFERENCE_BUDGET: usize = 400_000;

fn status(r: &Result<multiskill::footsteps::FootstepPlan, NoPlan>) -> String {
    match r {
        Ok(_) => "solved".into(),
        Err(NoPlan::GoalBlocked { .. }) => "goal_blocked".into(),
        Err(NoPlan::StartBlocked { .. }) => "start_blocked".into(),
        Err(NoPlan::NoRoomAtGoal { .. }) => "no_room_at_goal".into(),
        Err(NoPlan::BoxedIn) => "boxed_in".into(),
        Err(NoPlan::Unreachable) => "unreachable".into(),
        Err(NoPlan::Budget { .. }) => "budget".into(),
        Err(NoPlan::Interrupted) => "interrupted".into(),
    }
}

/// One walk: the goal stance the walk samples for `seed`, ARA*, the reference, determinism.
fn walk_case(scene_name: &str, ctx: &Context, state: &State, goal: &Goal, seed: u64, layout: Option<usize>) -> String {
    let walk = Walk::new(WalkSettings::default(), StepSettings::default());
    let t = Instant::now();
    // The floor map and lattice are made on the walk's first use (once per scene): timed apart.
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let p = walk.sample(ctx, state, goal, &mut rng);
    let setup_ms = t.elapsed().as_secs_f64() * 1e3;
    let t = Instant::now();
    // The walk's own search; a plan only part of the way (the budget ran out first: its ε
    // is NaN) is counted as `toward`, not solved.
    let ara = walk.footsteps(ctx, state, &p);
    let plan_ms = t.elapsed().as_secs_f64() * 1e3;
    let again = walk.footsteps(ctx, state, &p);
    let mut rng2 = ChaCha8Rng::seed_from_u64(seed);
    let steps_of = |r: &Result<multiskill::footsteps::FootstepPlan, NoPlan>| r.as_ref().map(|a| a.steps.clone()).map_err(|e| e.clone());
    let same = walk.sample(ctx, state, goal, &mut rng2) == p && steps_of(&again) == steps_of(&ara);
    let ara = ara.and_then(|a| if a.epsilon.is_nan() { Err(NoPlan::Budget { expansions: a.expansions }) } else { Ok(a) });
    let t = Instant::now();
    let reference = walk.footsteps_with(ctx, state, &p, &[1.0], REFERENCE_BUDGET);
    let ref_ms = t.elapsed().as_secs_f64() * 1e3;
    let start = multiskill::math::DVec2::new(state.q[0], state.q[1]);
    let dist = (multiskill::math::DVec2::new(p[0], p[1]) - start).length();
    let steps = ara.as_ref().map_or(-1, |a| a.steps.len() as i64);
    let ref_steps = match &reference {
        Ok(r) if r.epsilon == 1.0 => r.steps.len() as i64,
        _ => -1,
    };
    format!(
        "{{\"scene\": \"{scene_name}\", \"layout\": {}, \"seed\": {seed}, \"distance_m\": {dist:.3}, \"status\": \"{}\", \"reason\": \"{}\", \"steps\": {steps}, \"epsilon\": {}, \"expansions\": {}, \"plan_ms\": {plan_ms:.3}, \"setup_ms\": {setup_ms:.3}, \"reference_status\": \"{}\", \"reference_steps\": {ref_steps}, \"reference_ms\": {ref_ms:.3}, \"deterministic\": {same}}}",
        layout.map_or("null".to_string(), |l| l.to_string()),
        status(&ara),
        ara.as_ref().err().map_or(String::new(), |e| e.to_string().replace('"', "'")),
        ara.as_ref().map_or("null".to_string(), |a| if a.epsilon.is_finite() { a.epsilon.to_string() } else { "null".into() }),
        ara.as_ref().map_or(0, |a| a.expansions),
        status(&reference),
    )
}

/// The whole task on a layout: the multi-skill planner with its default skills (the walk
/// among them) under a time limit, seed 0. JSON fields to append to the layout's line.
fn whole_plan(ctx: &Context, state: &State, goal: &Goal, seconds: f64) -> String {
    let problem = Problem::new(ctx.clone(), state.clone(), goal.clone());
    let t = Instant::now();
    let result = MultiSkill::new(PlannerSettings::default()).solve(&problem, &StopCondition::none().with_time_limit(seconds));
    let walks = result.skills.iter().filter(|s| s.skill() == "walk").count();
    format!("\"whole_status\": \"{}\", \"whole_ms\": {:.1}, \"whole_walks\": {walks}", result.status.code(), t.elapsed().as_secs_f64() * 1e3)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    let (mut seeds, mut layouts, mut plan_seconds, mut scenes) = (10u64, 100usize, 0.0f64, Vec::new());
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--seeds" => seeds = it.next().and_then(|v| v.parse().ok()).expect("--seeds N"),
            "--layouts" => layouts = it.next().and_then(|v| v.parse().ok()).expect("--layouts N"),
            "--plan-layouts" => plan_seconds = it.next().and_then(|v| v.parse().ok()).expect("--plan-layouts SECONDS"),
            path => scenes.push(path.to_string()),
        }
    }
    for path in &scenes {
        let scene = Scene::load(path).expect("a walking scene");
        let placement = scene.humanoid.clone().expect("the scene places a humanoid");
        let h = Arc::new(placement.model.load().expect("a built-in model"));
        let q = placement.standing(&h);
        let goal = Goal::from_task(scene.task.as_ref().expect("a task"));
        let name = std::path::Path::new(path).file_stem().unwrap().to_string_lossy().to_string();
        let ctx = Context::new(h, Arc::new(scene)).unwrap();
        let state = State { q, t: 0.0, mode: Mode::STANDING };
        for seed in 0..seeds {
            println!("{}", walk_case(&name, &ctx, &state, &goal, seed, None));
        }
    }
    // Random layouts: the human at the origin, a stand 4 m ahead, 3 to 9 pillars between.
    let h = Arc::new(Humanoid::builtin("human").unwrap());
    for k in 0..layouts {
        let mut rng = ChaCha8Rng::seed_from_u64(1000 + k as u64);
        let mut scene = Scene::empty();
        let stand = Obstacle::new("stand", Geometry::Box { size: DVec3::new(0.4, 0.4, 0.9) }, Pose::from_parts(DVec3::new(4.2, 0.0, 0.45), DQuat::IDENTITY)).unwrap();
        scene.add_obstacle(stand).unwrap();
        let n = rng.random_range(3..=9);
        for i in 0..n {
            let at = DVec3::new(rng.random_range(0.8..3.4), rng.random_range(-1.5..1.5), 1.25);
            let r = rng.random_range(0.1..0.4);
            scene.add_obstacle(Obstacle::new(format!("pillar{i}"), Geometry::Cylinder { radius: r, length: 2.5 }, Pose::from_parts(at, DQuat::IDENTITY)).unwrap()).unwrap();
        }
        let goal = Goal::position(DVec3::new(4.05, 0.0, 1.0), None);
        let q = h.standing.clone();
        let ctx = Context::new(h.clone(), Arc::new(scene)).unwrap();
        let state = State { q, t: 0.0, mode: Mode::STANDING };
        let case = walk_case("random_pillars", &ctx, &state, &goal, 0, Some(k));
        if plan_seconds > 0.0 {
            println!("{}, {}}}", case.trim_end_matches('}'), whole_plan(&ctx, &state, &goal, plan_seconds));
        } else {
            println!("{case}");
        }
    }
}
