//! Learning (paper §4.1–4.2): attractors, their validation, records, similarity, and
//! attractor-guided planning through the sampling seam.

use std::sync::Arc;

use multiskill::learning::{self, distance, local_obstacles, record_of, AttractorSampler, GuideSettings, HandPath, RecordSettings, SimilarityWeights, TaskKey, TaskRecord};
use multiskill::math::{DQuat, DVec3, Pose};
use multiskill::obstacle::Obstacle;
use multiskill::planner::{MultiSkill, PlanResult, Planner, PlannerSettings, Problem, Status, StopCondition};
use multiskill::scene::Scene;
use multiskill::skills::{Context, Param, State};
use multiskill::validity::Checker;

fn problem_in(scene: Scene) -> Problem {
    let scene = Arc::new(scene);
    let placement = scene.humanoid.clone().unwrap();
    let h = Arc::new(placement.model.load().unwrap());
    let q = placement.standing(&h);
    let mode = Checker::new(&h, &scene).mode(&q).unwrap();
    let task = scene.task.clone().unwrap();
    Problem::from_task(Context::new(h, scene).unwrap(), State { q, t: 0.0, mode }, &task)
}

fn scene(name: &str) -> Scene {
    Scene::load(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(name)).unwrap()
}

/// The scene moved rigidly on the floor by `by` (obstacles, humanoid, target).
fn moved(mut s: Scene, by: &Pose) -> Scene {
    s.obstacles = s.obstacles.iter().map(|o| Obstacle::new(o.name.clone(), o.geometry.clone(), *by * o.pose).unwrap()).collect();
    if let Some(p) = s.humanoid.as_mut() {
        let at = *by * Pose::from_parts(DVec3::new(p.position.x, p.position.y, 0.0), DQuat::from_rotation_z(p.yaw));
        let x = at.rotation * DVec3::X;
        (p.position.x, p.position.y, p.yaw) = (at.translation.x, at.translation.y, x.y.atan2(x.x));
    }
    if let Some(t) = s.task.as_mut() {
        t.target = by.transform_point(t.target);
        t.orientation = t.orientation.map(|o| by.rotation * o);
    }
    s
}

fn reach_only(seed: u64) -> PlannerSettings {
    PlannerSettings { mobility: false, seed, ..Default::default() }
}

fn solve(p: &Problem, settings: PlannerSettings) -> PlanResult {
    MultiSkill::new(settings).solve(p, &StopCondition::none())
}

fn line(from: DVec3, to: DVec3, n: usize) -> Vec<DVec3> {
    (0..n).map(|k| from.lerp(to, k as f64 / (n - 1) as f64)).collect()
}

#[test]
fn the_attractors_of_a_straight_path_are_its_ends() {
    let points = line(DVec3::new(0.1, -0.2, 1.0), DVec3::new(0.6, 0.1, 1.3), 40);
    assert_eq!(learning::segment_by_lines(&points, 0.01), vec![0, 39]);
}

#[test]
fn the_attractors_of_an_l_shaped_path_include_the_corner() {
    let corner = DVec3::new(0.5, 0.0, 1.0);
    let mut points = line(DVec3::new(0.1, 0.0, 1.0), corner, 30);
    points.extend(line(corner, DVec3::new(0.5, 0.4, 1.0), 30).into_iter().skip(1));
    let tol = 0.01;
    let a = learning::segment_by_lines(&points, tol);
    assert_eq!((a[0], *a.last().unwrap()), (0, points.len() - 1));
    assert_eq!(a.len(), 3, "{a:?}: the ends and the corner");
    // The corner's attractor is the last point the first leg's fit held for: within a sample
    // spacing or two past it (the fit tilts towards the new leg as it takes points of it).
    let spacing = 0.4 / 29.0;
    assert!((points[a[1]] - corner).length() <= 2.0 * spacing, "{} m from the corner", (points[a[1]] - corner).length());
}

#[test]
fn validation_inserts_middle_points_until_every_segment_is_free() {
    // complex_reach: the straight reach from the start hits the board, so a path must go
    // round it; with its two ends alone as attractors, validation must add points.
    let p = problem_in(scene("complex_reach.toml"));
    let mut checked = 0;
    for seed in 0..6 {
        let r = solve(&p, reach_only(seed));
        if r.status != Status::Solved {
            continue;
        }
        let skill = p.skills.iter().find(|s| s.name() == r.skills.last().unwrap().skill()).unwrap().clone();
        let motions: Vec<_> = r.skills.iter().map(|s| s.motion.clone()).collect();
        let path = HandPath::of_motions(&p.ctx, skill.as_ref(), &motions, 0.01).unwrap();
        let n = path.len();
        let mut checker = p.manipulation_checker();
        let res = r.settings.reach_resolution;
        let ends_free = learning::segment_valid(&p.ctx, skill.as_ref(), &mut checker, &res, &path.q[0], path.mode, &path.landmarks[n - 1]);
        assert!(!ends_free, "seed {seed}: the straight reach is free: not the case this test is for");
        let v = learning::validate(&p.ctx, skill.as_ref(), &mut checker, &res, &path, vec![0, n - 1]);
        assert!(v.len() > 2, "seed {seed}: nothing inserted: {v:?}");
        assert!(v.windows(2).all(|w| w[0] < w[1]) && v[0] == 0 && *v.last().unwrap() == n - 1, "{v:?}");
        for w in v.windows(2) {
            let free = learning::segment_valid(&p.ctx, skill.as_ref(), &mut checker, &res, &path.q[w[0]], path.mode, &path.landmarks[w[1]]);
            assert!(free || w[1] - w[0] == 1, "seed {seed}: segment {w:?} of {v:?} collides");
        }
        checked += 1;
    }
    assert!(checked >= 4, "only {checked} of 6 seeds solved complex_reach");
}

fn guided(p: &Problem, record: &TaskRecord) -> Problem {
    let attractors = record.attractors.iter().map(|a| Param::new(a)).collect();
    p.clone().with_sampler(Arc::new(AttractorSampler::new(record.skill.clone(), attractors, GuideSettings::default())))
}

#[test]
fn a_solved_task_replanned_with_its_own_attractors_draws_no_uniform_sample() {
    let p = problem_in(scene("complex_reach.toml"));
    let mut guided_solved = 0;
    for seed in 0..8 {
        let r = solve(&p, reach_only(seed));
        let Some(rec) = record_of(&p, &r, &RecordSettings::default(), None, Some(seed)) else { continue };
        assert!(rec.attractors.len() >= 2);
        // Another seed: the guidance, not the same random stream, must find the path.
        let g = solve(&guided(&p, &rec), reach_only(seed + 100));
        assert_eq!(g.status, Status::Solved, "seed {seed}");
        assert_eq!(g.stats.landmarks_uniform, 0, "seed {seed}: {} uniform draws", g.stats.landmarks_uniform);
        assert!(g.stats.landmarks_guided > 0 || g.stats.rrt_nodes == 0);
        guided_solved += 1;
    }
    assert!(guided_solved >= 6, "{guided_solved} of 8");
}

#[test]
fn a_record_made_here_guides_the_same_task_elsewhere_in_the_room() {
    let here = problem_in(scene("complex_reach.toml"));
    let by = Pose::from_parts(DVec3::new(1.7, -2.3, 0.0), DQuat::from_rotation_z(2.1));
    let there = problem_in(moved(scene("complex_reach.toml"), &by));
    let mut n = 0;
    let (mut scratch, mut with) = (Vec::new(), Vec::new());
    for seed in 0..8 {
        let Some(rec) = record_of(&here, &solve(&here, reach_only(seed)), &RecordSettings::default(), None, None) else { continue };
        let g = solve(&guided(&there, &rec), reach_only(seed + 100));
        assert_eq!(g.status, Status::Solved, "seed {seed}");
        assert_eq!(g.stats.landmarks_uniform, 0, "seed {seed}");
        with.push(g.stats.reach_checks);
        scratch.push(solve(&there, reach_only(seed + 100)).stats.reach_checks);
        n += 1;
    }
    assert!(n >= 6);
    with.sort();
    scratch.sort();
    let (w, s) = (with[n / 2], scratch[n / 2]);
    assert!(w * 3 <= s, "guided median {w} reach checks, scratch {s}: not a saving");
}

#[test]
fn records_round_trip_exactly_and_relocate_with_the_body() {
    let here = problem_in(scene("complex_reach.toml"));
    let by = Pose::from_parts(DVec3::new(-0.8, 3.1, 0.0), DQuat::from_rotation_z(-1.3));
    let there = problem_in(moved(scene("complex_reach.toml"), &by));
    let settings = RecordSettings::default();
    let a = record_of(&here, &solve(&here, reach_only(1)), &settings, Some("complex_reach".into()), Some(1)).unwrap();
    let text = a.to_json();
    assert_eq!(TaskRecord::from_json(&text).unwrap(), a);
    // The same plan, moved: the record's body-frame values agree (to rounding).
    let b = record_of(&there, &solve(&there, reach_only(1)), &settings, None, None).unwrap();
    let close = |x: &[f64], y: &[f64]| x.len() == y.len() && x.iter().zip(y).all(|(u, v)| (u - v).abs() < 1e-6);
    assert!(close(&a.target, &b.target), "{:?} {:?}", a.target, b.target);
    assert_eq!(a.obstacles_goal.len(), b.obstacles_goal.len());
    for (x, y) in a.obstacles_goal.iter().zip(&b.obstacles_goal) {
        assert!(close(&x[..6], &y[..6]), "{x:?} {y:?}");
    }
    assert!(close(&a.start_param, &b.start_param));
    assert!(TaskRecord::from_json(&text.replace("\"version\":1", "\"version\":7")).unwrap_err().contains("version"));
}

fn key(p: &Problem, radius: f64) -> TaskKey {
    let h = &p.ctx.humanoid;
    let frame = learning::body_frame(&p.start.q);
    let skill = &p.skills[0];
    let palm = h.frame_pose_of(&p.start.q, skill.effector_frame(&p.ctx).unwrap()).translation;
    TaskKey {
        start_param: skill.relocate(&skill.landmark_of(&p.ctx, &p.start.q, None), &frame.inverse()).unwrap(),
        target: frame.inverse().transform_point(p.goal.target),
        orientation: None,
        obstacles_start: local_obstacles(&p.ctx.scene, &frame, palm, radius),
        obstacles_goal: local_obstacles(&p.ctx.scene, &frame, p.goal.target, radius),
        radius,
    }
}

#[test]
fn similarity_rises_with_a_moved_obstacle_and_ignores_a_far_one() {
    let base = scene("complex_reach.toml");
    let p0 = problem_in(base.clone());
    let radius = 0.3;
    let k0 = key(&p0, radius);
    assert!(!k0.obstacles_goal.is_empty(), "complex_reach has obstacles near its target");
    let skill = p0.skills[0].as_ref();
    let w = SimilarityWeights::default();
    assert_eq!(distance(&p0.ctx, skill, &k0, &k0, &w).total, 0.0);
    // Each obstacle near the target moved by 5 cm, then 10 cm: the distance rises with it.
    let near: Vec<String> = base.obstacles.iter().filter(|o| (p0.goal.target.clamp(o.aabb.mins, o.aabb.maxs) - p0.goal.target).length() <= radius).map(|o| o.name.clone()).collect();
    let shift = |d: f64| {
        let mut s = base.clone();
        s.obstacles = s.obstacles.iter().map(|o| if near.contains(&o.name) { Obstacle::new(o.name.clone(), o.geometry.clone(), Pose::from_translation(DVec3::new(0.0, d, 0.0)) * o.pose).unwrap() } else { o.clone() }).collect();
        distance(&p0.ctx, skill, &key(&problem_in(s), radius), &k0, &w)
    };
    let (d5, d10) = (shift(0.05), shift(0.10));
    assert!(d5.obstacles > 0.0 && d10.obstacles > d5.obstacles, "{d5:?} {d10:?}");
    assert_eq!((d5.start, d5.goal), (0.0, 0.0));
    // A far box (3 m away) changes nothing.
    let mut far = base.clone();
    let at = Pose::from_translation(p0.goal.target + DVec3::new(3.0, 0.0, 0.0));
    far.add_obstacle(Obstacle::new("far", multiskill::obstacle::Geometry::Box { size: DVec3::splat(0.2) }, at).unwrap()).unwrap();
    assert_eq!(distance(&p0.ctx, skill, &key(&problem_in(far), radius), &k0, &w).total, 0.0);
    // A box added near the target raises it: the symmetric term sees an added obstacle.
    let mut added = base.clone();
    let at = Pose::from_translation(p0.goal.target + DVec3::new(0.0, 0.0, 0.15));
    added.add_obstacle(Obstacle::new("added", multiskill::obstacle::Geometry::Box { size: DVec3::splat(0.05) }, at).unwrap()).unwrap();
    assert!(distance(&p0.ctx, skill, &key(&problem_in(added), radius), &k0, &w).obstacles > 0.0);
}

#[test]
fn a_remembered_whole_body_task_replays_its_stance_elsewhere_in_the_room() {
    // book_shelf: the human must step and bend before it reaches. Learned here, planned
    // there (the scene moved rigidly): the remembered mobility motions are replayed and the
    // search reaches from the first state it pops.
    let here = problem_in(scene("book_shelf.toml"));
    let by = Pose::from_parts(DVec3::new(2.2, 1.1, 0.0), DQuat::from_rotation_z(0.8));
    let there = problem_in(moved(scene("book_shelf.toml"), &by));
    let (mut replayed, mut tried) = (0, 0);
    for seed in 0..6 {
        let r = solve(&here, PlannerSettings { seed, ..Default::default() });
        let Some(rec) = record_of(&here, &r, &RecordSettings::default(), None, None) else { continue };
        if rec.mobility.steps.is_empty() {
            continue;
        }
        tried += 1;
        let hint = learning::hint_of(&there, &rec);
        assert_eq!(hint.len(), rec.mobility.steps.len(), "seed {seed}: every step relocates");
        let g = solve(&guided(&there, &rec).with_mobility_hint(hint), PlannerSettings { seed: seed + 100, ..Default::default() });
        assert_eq!(g.status, Status::Solved, "seed {seed}");
        if g.stats.hint_motions == rec.mobility.steps.len() && g.stats.expansions == 1 {
            replayed += 1;
        }
    }
    assert!(tried >= 4 && replayed * 6 >= tried * 5, "{replayed} of {tried} replayed in one expansion");
}

/// The problem of a walking scene with its own walk skill (so that its footstep searches can
/// be counted): the default set, the walk made here.
fn walking_problem(scene: Scene) -> (Problem, Arc<multiskill::skills::Walk>) {
    use multiskill::skills::{StepSettings, Walk, WalkSettings};
    let p = problem_in(scene);
    let walk = Arc::new(Walk::for_task(WalkSettings::default(), StepSettings::default(), &p.goal, &p.start));
    let skills = p.skills.iter().map(|s| if s.name() == "walk" { walk.clone() as Arc<dyn multiskill::skills::Skill> } else { s.clone() }).collect();
    (p.with_skills(skills), walk)
}

#[test]
fn a_remembered_walk_moved_with_its_scene_replays_without_a_footstep_search() {
    // Every human walking scene, learned once, then planned moved and turned elsewhere with the
    // record's hint: the walk is made again from its remembered footsteps (no footstep search),
    // the plan certified like any, in one expansion.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/walking");
    let mut names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).filter(|n| n.starts_with("human_") && n.ends_with(".toml")).collect();
    names.sort();
    let by = Pose::from_parts(DVec3::new(1.7, -2.3, 0.0), DQuat::from_rotation_z(2.1));
    let (mut walked, mut replayed) = (0, 0);
    for name in &names {
        let (here, _) = walking_problem(scene(&format!("walking/{name}")));
        let r = solve(&here, PlannerSettings { seed: 0, time_limit: 20.0, ..Default::default() });
        let Some(rec) = record_of(&here, &r, &RecordSettings::default(), None, None) else { continue };
        let Some(walk_step) = rec.mobility.steps.iter().find(|s| s.skill == "walk") else { continue };
        walked += 1;
        assert!(!walk_step.memo.is_empty() && walk_step.memo.len() % 4 == 0, "{name}: the walk's footsteps are remembered");
        let (there, walk) = walking_problem(moved(scene(&format!("walking/{name}")), &by));
        let hint = learning::hint_of(&there, &rec);
        assert_eq!(hint.len(), rec.mobility.steps.len(), "{name}: every step relocates");
        let g = solve(&guided(&there, &rec).with_mobility_hint(hint), PlannerSettings { seed: 7, time_limit: 20.0, ..Default::default() });
        assert_eq!(g.status, Status::Solved, "{name}");
        // Every remembered walk made from its memo (a plan may walk twice: on from where a
        // walk toward the goal ended).
        let walks = rec.mobility.steps.iter().filter(|s| !s.memo.is_empty()).count();
        if walk.footstep_searches() == 0 && g.stats.hint_memos == walks && g.stats.hint_motions == rec.mobility.steps.len() && g.stats.expansions == 1 {
            replayed += 1;
        }
    }
    assert!(walked >= 6, "{walked} of {} walking scenes learned a walk", names.len());
    assert!(replayed * 8 >= walked * 7, "{replayed} of {walked} remembered walks replayed with no footstep search, in one expansion");
}

#[test]
fn a_walk_memo_that_does_not_fit_here_is_refused() {
    // The remembered footsteps moved a metre off the body: the first step is out of the step
    // region from where the feet are, so the memo is refused (the planner then walks afresh).
    use multiskill::skills::Skill;
    let (here, _) = walking_problem(scene("walking/human_pillar.toml"));
    let r = solve(&here, PlannerSettings { seed: 0, time_limit: 20.0, ..Default::default() });
    let rec = record_of(&here, &r, &RecordSettings::default(), None, None).expect("human_pillar is solved and remembered");
    let st = rec.mobility.steps.iter().find(|s| s.skill == "walk").expect("a walk");
    let (_, walk) = walking_problem(scene("walking/human_pillar.toml"));
    let off = Pose::from_parts(DVec3::new(1.0, 0.0, 0.0), DQuat::IDENTITY);
    let ctx = &here.ctx;
    let frame = learning::body_frame(&here.start.q);
    let p = walk.relocate(&Param::new(&st.param), &frame).unwrap();
    let memo = walk.relocate_memo(&st.memo, &frame).unwrap();
    assert!(walk.instantiate_memo(ctx, &here.start, &p, &memo).is_ok(), "the memo fits where it was made");
    let moved_memo = walk.relocate_memo(&memo, &off).unwrap();
    assert!(walk.instantiate_memo(ctx, &here.start, &p, &moved_memo).is_err());
    assert!(walk.instantiate_memo(ctx, &here.start, &p, &[0.5, 1.0, 2.0, 0.0]).is_err(), "a foot index neither 0 nor 1");
    assert_eq!(walk.footstep_searches(), 0);
}

#[test]
fn a_tree_beside_an_attractor_draws_it_once_more_to_land_on_it() {
    // Three attractors a step apart. A node grown half a step short of the second is beside
    // it: the next draw is the attractor itself (σ 0), not the third. Landing on it moves on;
    // failing to (no node grown) takes the near node as reached and moves on too.
    use multiskill::planner::{LandmarkSampler, TreeSide};
    use rand::SeedableRng;
    let p = problem_in(scene("complex_reach.toml"));
    let ctx = &p.ctx;
    let skill = p.skills.iter().find(|s| s.name() == "reach_right").unwrap().clone();
    let frame = learning::body_frame(&p.start.q);
    let step = 0.15;
    let body = |x: f64| Param::new(&[0.3 + x, -0.2, 1.1, 0.5]);
    let sampler = AttractorSampler::new("reach_right", vec![body(0.0), body(step), body(2.0 * step)], GuideSettings::default());
    let placed = |x: f64| skill.relocate(&body(x), &frame).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    for land in [true, false] {
        let mut s = sampler.stream(ctx, skill.as_ref(), &p.start, &p.goal, step);
        let side = TreeSide::Start;
        let d = s.draw(ctx, skill.as_ref(), side, &mut rng);
        assert!(d.guided && skill.param_distance(ctx, &d.landmark, &placed(step)) < 1e-12, "the first draw is the second attractor itself");
        let beside = placed(0.6 * step);
        assert!(skill.param_distance(ctx, &beside, &placed(step)) <= 0.5 * step);
        s.outcome(ctx, skill.as_ref(), side, Some(&beside));
        let again = s.draw(ctx, skill.as_ref(), side, &mut rng);
        assert!(skill.param_distance(ctx, &again.landmark, &placed(step)) < 1e-12, "beside it: the same attractor once more");
        let landed = placed(step);
        s.outcome(ctx, skill.as_ref(), side, if land { Some(&landed) } else { None });
        let next = s.draw(ctx, skill.as_ref(), side, &mut rng);
        assert!(skill.param_distance(ctx, &next.landmark, &placed(2.0 * step)) < 1e-12, "then the third (landed: {land})");
    }
}
