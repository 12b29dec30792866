//! The footstep planner on the built-in human: lattice, collisions, reasons, determinism and
//! ARA* against A* (ε = 1).

use std::sync::Arc;

use multiskill::footsteps::*;
use multiskill::math::{DQuat, DVec2, DVec3, Pose};
use multiskill::obstacle::{Geometry, Obstacle};
use multiskill::scene::Scene;
use multiskill::skills::{Context, Step, StepSettings};

struct Setup {
    scene: Scene,
    map: FloorMap,
    lattice: Lattice,
    stances: StanceMap,
}

fn human_ctx(scene: Scene) -> Context {
    Context::new(Arc::new(multiskill::Humanoid::builtin("human").unwrap()), Arc::new(scene)).unwrap()
}

/// The human's region and footprint on `scene` (as the walk skill makes them).
fn setup(scene: Scene, lo: DVec2, hi: DVec2) -> Setup {
    let ctx = human_ctx(scene.clone());
    let step = Step::new(None, StepSettings::default());
    let region = step.region(&ctx);
    let l = ctx.ik.chain(multiskill::LimbName::LeftLeg).length();
    let body = BodyFootprint::of(&ctx.humanoid, step.settings.lift * l + region.gap, region.gap);
    let cell = 2.0 * region.sole_half[0].y / 3.0;
    let map = FloorMap::new(&scene, &body, lo, hi, cell);
    let lattice = Lattice::new(region, map.cell);
    let stances = StanceMap::new_until(&map, &lattice, &|| false).unwrap();
    Setup { scene, map, lattice, stances }
}

/// A pillar of 0.3 m radius 1.5 m ahead on the way to a goal 3 m ahead.
fn pillar_setup() -> Setup {
    let pillar = Obstacle::new("pillar", Geometry::Cylinder { radius: 0.3, length: 2.0 }, Pose::from_parts(DVec3::new(1.5, 0.0, 1.0), DQuat::IDENTITY)).unwrap();
    setup(scene_with(vec![pillar]), DVec2::new(-1.0, -2.0), DVec2::new(4.0, 2.0))
}

fn boxed(name: &str, size: [f64; 3], at: [f64; 3]) -> Obstacle {
    Obstacle::new(name, Geometry::Box { size: DVec3::from_array(size) }, Pose::from_parts(DVec3::from_array(at), DQuat::IDENTITY)).unwrap()
}

fn scene_with(obstacles: Vec<Obstacle>) -> Scene {
    let mut s = Scene::empty();
    for o in obstacles {
        s.add_obstacle(o).unwrap();
    }
    s
}

fn stance(x: f64, y: f64, yaw: f64, half_width: f64) -> (Footstep, Footstep) {
    let (s, c) = yaw.sin_cos();
    let l = Footstep { foot: Foot::Left, x: x - s * half_width, y: y + c * half_width, yaw };
    let r = Footstep { foot: Foot::Right, x: x + s * half_width, y: y - c * half_width, yaw };
    (l, r)
}

fn goal(x: f64, y: f64, yaw: f64, lat: &Lattice) -> StanceGoal {
    StanceGoal { mid: DVec2::new(x, y), yaw, position_tolerance: lat.region.forward / 6.0 + lat.cell, yaw_tolerance: 0.5 * lat.region.max_turn }
}

/// Every consecutive pair of a plan is inside the region, no sole meets an obstacle, and the
/// plan ends in the goal stance.
fn assert_valid(s: &Setup, start: (Footstep, Footstep), plan: &FootstepPlan, g: &StanceGoal) {
    let p = FootstepPlanner { scene: &s.scene, map: &s.map, lattice: &s.lattice, stances: &s.stances, banned: &[] };
    let mut feet = [start.0, start.1];
    for f in &plan.steps {
        let support = feet[f.foot.other().index()];
        let v = support.relative(f);
        assert!(s.lattice.region.contains(f.foot, v), "step {v:?} outside the region");
        assert!(s.map.sole_blocker(&s.scene, f).is_none(), "sole on an obstacle: {f:?}");
        feet[f.foot.index()] = *f;
        assert!(s.map.body_free(stance_of(&feet[0], &feet[1]).0), "body in an obstacle at {f:?}");
    }
    assert!(p.is_goal(&feet[0], &feet[1], g), "plan does not end at the goal: {feet:?}");
}

#[test]
fn lattice_has_forward_side_back_steps_and_turns_on_the_spot_all_in_the_region() {
    let s = setup(Scene::empty(), DVec2::splat(-1.0), DVec2::splat(1.0));
    let a = &s.lattice.actions;
    assert!(a.iter().any(|v| v[0] > 0.5 * s.lattice.region.forward), "forward");
    assert!(a.iter().any(|v| v[0] < 0.0), "back");
    assert!(a.iter().any(|v| v[1] > 0.5 * (s.lattice.region.min_width + s.lattice.region.max_width)), "side");
    assert!(a.iter().any(|v| v[0] == 0.0 && v[2].abs() > 0.5 * s.lattice.region.max_turn), "turn on the spot");
    for v in a {
        assert!(s.lattice.region.contains(Foot::Left, *v) && s.lattice.region.contains(Foot::Right, *v));
    }
    // From the model: the forward step is the step skill's × the leg length.
    let ctx = human_ctx(Scene::empty());
    let l = ctx.ik.chain(multiskill::LimbName::LeftLeg).length().min(ctx.ik.chain(multiskill::LimbName::RightLeg).length());
    assert!((s.lattice.region.forward - StepSettings::default().forward * l).abs() < 1e-12);
}

#[test]
fn a_free_walk_reaches_the_goal_with_valid_steps_in_about_the_fewest() {
    let s = setup(Scene::empty(), DVec2::new(-1.0, -2.0), DVec2::new(5.0, 2.0));
    let p = FootstepPlanner { scene: &s.scene, map: &s.map, lattice: &s.lattice, stances: &s.stances, banned: &[] };
    let start = stance(0.0, 0.0, 0.0, 0.1);
    let g = goal(2.5, 0.0, 0.0, &s.lattice);
    let plan = p.plan(start.0, start.1, &g, &ARA_EPSILONS, 4000).unwrap();
    assert_valid(&s, start, &plan, &g);
    // A 2.5 m walk needs at least 2.5 / forward stance advances (each step moves the
    // mid-point by at most the forward reach).
    let fewest = (2.5 - g.position_tolerance) / s.lattice.region.forward;
    assert!((plan.steps.len() as f64) >= fewest, "{} steps", plan.steps.len());
    let reference = p.plan(start.0, start.1, &g, &[1.0], 200_000).unwrap();
    assert_eq!(reference.epsilon, 1.0);
    assert!(plan.steps.len() as f64 <= plan.epsilon * reference.steps.len() as f64, "{} vs A* {}", plan.steps.len(), reference.steps.len());
}

#[test]
fn turning_around_on_the_spot_and_backwards() {
    let s = setup(Scene::empty(), DVec2::splat(-2.0), DVec2::splat(2.0));
    let p = FootstepPlanner { scene: &s.scene, map: &s.map, lattice: &s.lattice, stances: &s.stances, banned: &[] };
    let start = stance(0.0, 0.0, 0.0, 0.1);
    let g = goal(0.0, 0.0, std::f64::consts::PI, &s.lattice);
    let plan = p.plan(start.0, start.1, &g, &ARA_EPSILONS, 50_000).unwrap();
    assert_valid(&s, start, &plan, &g);
    assert!(!plan.steps.is_empty());
}

#[test]
fn a_pillar_is_walked_around_not_through() {
    let s = pillar_setup();
    let p = FootstepPlanner { scene: &s.scene, map: &s.map, lattice: &s.lattice, stances: &s.stances, banned: &[] };
    let (start, g) = (stance(0.0, 0.0, 0.0, 0.1), goal(3.0, 0.0, 0.0, &s.lattice));
    let plan = p.plan(start.0, start.1, &g, &ARA_EPSILONS, 50_000).unwrap();
    assert_valid(&s, start, &plan, &g);
    // Some sole passes beside the pillar, at least its radius plus a sole width off the line.
    assert!(plan.steps.iter().any(|f| f.y.abs() > 0.3 && (f.x - 1.5).abs() < 0.4), "{:?}", plan.steps);
}

#[test]
fn soles_are_tested_against_low_obstacles_at_foot_height_and_the_body_against_tall_ones() {
    let s = setup(scene_with(vec![boxed("brick", [0.2, 0.2, 0.05], [1.0, 0.0, 0.025]), boxed("wall", [0.2, 2.0, 2.0], [3.0, 0.0, 1.0])]), DVec2::splat(-1.0), DVec2::splat(4.0));
    let on_brick = Footstep { foot: Foot::Left, x: 1.0, y: 0.0, yaw: 0.0 };
    assert_eq!(s.map.sole_blocker(&s.scene, &on_brick), Some(0));
    let beside = Footstep { foot: Foot::Left, x: 1.0, y: 0.35, yaw: 0.0 };
    assert_eq!(s.map.sole_blocker(&s.scene, &beside), None);
    // The brick is below the body's band; the wall blocks the body a radius away from it.
    assert!(s.map.body_free(DVec2::new(1.0, 0.0)));
    let r = s.map.body().radius;
    assert!(!s.map.body_free(DVec2::new(3.0 - 0.1 - 0.9 * r, 0.0)));
    assert!(s.map.body_free(DVec2::new(3.0 - 0.1 - r - 2.0 * s.map.cell, 0.0)));
}

#[test]
fn no_plan_says_why() {
    // The goal inside a table's grown footprint.
    let s = setup(scene_with(vec![boxed("table", [1.0, 1.0, 0.75], [2.0, 0.0, 0.375])]), DVec2::splat(-2.0), DVec2::splat(4.0));
    let p = FootstepPlanner { scene: &s.scene, map: &s.map, lattice: &s.lattice, stances: &s.stances, banned: &[] };
    let start = stance(0.0, 0.0, 0.0, 0.1);
    let e = p.plan(start.0, start.1, &goal(2.0, 0.0, 0.0, &s.lattice), &ARA_EPSILONS, 50_000).unwrap_err();
    assert_eq!(e, NoPlan::GoalBlocked { obstacle: Some("table".into()) });
    assert!(e.to_string().contains("table"));
    // Walls all round the goal, well away from it: unreachable.
    let walls = vec![
        boxed("n", [2.4, 0.2, 2.0], [3.0, 1.1, 1.0]),
        boxed("s", [2.4, 0.2, 2.0], [3.0, -1.1, 1.0]),
        boxed("e", [0.2, 2.4, 2.0], [4.1, 0.0, 1.0]),
        boxed("w", [0.2, 2.4, 2.0], [1.9, 0.0, 1.0]),
    ];
    let s = setup(scene_with(walls), DVec2::splat(-2.0), DVec2::new(6.0, 3.0));
    let p = FootstepPlanner { scene: &s.scene, map: &s.map, lattice: &s.lattice, stances: &s.stances, banned: &[] };
    let e = p.plan(start.0, start.1, &goal(3.0, 0.0, 0.0, &s.lattice), &ARA_EPSILONS, 100_000).unwrap_err();
    assert_eq!(e, NoPlan::Unreachable);
    // Boxed in: the body stands free, but every sole placement meets a low rim.
    let rim = vec![
        boxed("n", [1.0, 0.3, 0.05], [0.0, 0.33, 0.025]),
        boxed("s", [1.0, 0.3, 0.05], [0.0, -0.33, 0.025]),
        boxed("e", [0.3, 1.0, 0.05], [0.3, 0.0, 0.025]),
        boxed("w", [0.3, 1.0, 0.05], [-0.3, 0.0, 0.025]),
    ];
    let s = setup(scene_with(rim), DVec2::splat(-2.0), DVec2::splat(3.0));
    let p = FootstepPlanner { scene: &s.scene, map: &s.map, lattice: &s.lattice, stances: &s.stances, banned: &[] };
    let e = p.plan(start.0, start.1, &goal(2.0, 0.0, 0.0, &s.lattice), &ARA_EPSILONS, 100_000).unwrap_err();
    assert_eq!(e, NoPlan::BoxedIn);
}

#[test]
fn a_goal_with_no_room_for_a_stance_is_refused_before_the_search() {
    // Two walls with a slot between them that the body's axis just fits along (a cell wide
    // for it) but no stance facing along the slot does: its soles, side by side, would stand
    // where the walls block the body, and a step's support sole must not. Before the goal
    // was checked the search spent its whole budget on it (the walk's goal stance on
    // human_obstacles, between a cabinet and a box).
    let probe = setup(Scene::empty(), DVec2::splat(-1.0), DVec2::splat(1.0));
    let r = probe.map.body().radius;
    let half_gap = r + 0.5 * probe.map.cell;
    let walls = vec![boxed("wall_left", [1.2, 1.0, 1.5], [2.0, half_gap + 0.5, 0.75]), boxed("wall_right", [1.2, 1.0, 1.5], [2.0, -half_gap - 0.5, 0.75])];
    let s = setup(scene_with(walls), DVec2::new(-1.0, -3.0), DVec2::new(4.0, 3.0));
    let p = FootstepPlanner { scene: &s.scene, map: &s.map, lattice: &s.lattice, stances: &s.stances, banned: &[] };
    let start = stance(0.0, 0.0, 0.0, 0.1);
    let g = goal(2.0, 0.0, 0.0, &s.lattice);
    assert!(s.map.body_free(g.mid), "the slot is free for the body's axis");
    let e = p.plan(start.0, start.1, &g, &ARA_EPSILONS, 100_000).unwrap_err();
    assert!(matches!(&e, NoPlan::NoRoomAtGoal { obstacle: Some(o) } if o.starts_with("wall_")), "{e:?}");
    assert!(e.to_string().contains("wall_"), "{e}");
    // Facing across the slot, the soles stand along it: that goal is searched, and reached.
    let across = goal(2.0, 0.0, std::f64::consts::FRAC_PI_2, &s.lattice);
    match p.plan(start.0, start.1, &across, &ARA_EPSILONS, 100_000) {
        Ok(plan) => assert_valid(&s, start, &plan, &across),
        Err(e) => assert!(!matches!(e, NoPlan::NoRoomAtGoal { .. } | NoPlan::GoalBlocked { .. }), "{e:?}"),
    }
}

#[test]
fn the_same_problem_gives_the_same_footsteps() {
    let pillar = Obstacle::new("pillar", Geometry::Cylinder { radius: 0.25, length: 2.0 }, Pose::from_parts(DVec3::new(1.2, 0.2, 1.0), DQuat::IDENTITY)).unwrap();
    let s = setup(scene_with(vec![pillar]), DVec2::new(-1.0, -2.0), DVec2::new(4.0, 2.0));
    let p = FootstepPlanner { scene: &s.scene, map: &s.map, lattice: &s.lattice, stances: &s.stances, banned: &[] };
    let start = stance(0.0, 0.0, 0.3, 0.1);
    let g = goal(2.5, 0.5, -0.5, &s.lattice);
    let a = p.plan(start.0, start.1, &g, &ARA_EPSILONS, 50_000).unwrap();
    let b = p.plan(start.0, start.1, &g, &ARA_EPSILONS, 50_000).unwrap();
    assert_eq!(a, b);
}

#[test]
fn ara_is_within_its_bound_of_a_star_over_random_pillars() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (mut compared, mut within) = (0, 0);
    for _ in 0..10 {
        let obstacles: Vec<Obstacle> = (0..3)
            .map(|i| {
                let at = DVec3::new(rng.random_range(0.6..1.8), rng.random_range(-0.8..0.8), 1.0);
                Obstacle::new(format!("p{i}"), Geometry::Cylinder { radius: rng.random_range(0.1..0.25), length: 2.0 }, Pose::from_parts(at, DQuat::IDENTITY)).unwrap()
            })
            .collect();
        let s = setup(scene_with(obstacles), DVec2::new(-1.0, -2.0), DVec2::new(3.5, 2.0));
        let p = FootstepPlanner { scene: &s.scene, map: &s.map, lattice: &s.lattice, stances: &s.stances, banned: &[] };
        let start = stance(0.0, 0.0, 0.0, 0.1);
        let g = goal(2.4, 0.0, 0.0, &s.lattice);
        let (Ok(a), Ok(r)) = (p.plan(start.0, start.1, &g, &ARA_EPSILONS, 4000), p.plan(start.0, start.1, &g, &[1.0], 100_000)) else {
            continue; // no path, or the reference out of budget
        };
        assert_valid(&s, start, &a, &g);
        if r.epsilon != 1.0 {
            continue; // the reference ran out of its budget before proving its plan
        }
        compared += 1;
        // The proven bound, and the benchmark's 1.15.
        assert!(a.steps.len() as f64 <= a.epsilon * r.steps.len() as f64 + 1e-9, "{} steps at ε {} vs A* {}", a.steps.len(), a.epsilon, r.steps.len());
        if a.steps.len() as f64 <= 1.15 * r.steps.len() as f64 {
            within += 1;
        }
    }
    assert!(compared >= 6, "only {compared} layouts had a plan");
    // Under its budget ARA* mostly ends within 1.15× (bench/walking.py measures the ratio).
    assert!(within * 4 >= compared * 3, "{within} of {compared} within 1.15× of A*");
}

/// The planner's distance to the goal (`GoalDistance`, as `floor_field` makes it for the
/// human): a wall across the way with a gap the body fits through by a tenth of a cell, at
/// eight offsets of the gap against the grid. Through the gap it is the straight distance
/// (within the grid's error) at every offset, however the cells fall (the map blocks a cell only where the body meets the
/// wall wherever in it the body stands); with the gap closed it is the way round the wall.
#[test]
fn the_distance_to_the_goal_passes_a_gap_the_body_fits_and_goes_round_a_closed_wall() {
    let ctx = human_ctx(Scene::empty());
    let h = &ctx.humanoid;
    let leg = ctx.ik.chain(multiskill::LimbName::LeftLeg).length();
    let reach = ctx.ik.chain(multiskill::LimbName::LeftArm).length();
    let body = BodyFootprint::of(h, FOOT_BAND * leg, 0.0);
    let cell = 0.5 * body.radius; // GoalDistance's grid
    let wall_x = 1.0;
    // The way crosses the wall at the gap's centre, aslant (a way along the gap's axis would
    // meet no grown obstacle box, and need no field).
    let (across, beyond) = (0.3, wall_x + 0.5 + reach + body.radius);
    for k in 0..8 {
        let centre = k as f64 / 8.0 * cell;
        let gap = 2.0 * body.radius + 0.1 * cell;
        let half = 0.5 * gap;
        let wall = |name: &str, y0: f64, y1: f64| boxed(name, [0.2, y1 - y0, 2.0], [wall_x, 0.5 * (y0 + y1), 1.0]);
        let scene = scene_with(vec![wall("left", centre + half, centre + half + 3.0), wall("right", centre - half - 3.0, centre - half)]);
        let start = DVec2::new(0.0, centre + across);
        let target = DVec3::new(beyond, centre + across - across * beyond / wall_x, 1.0);
        let d = GoalDistance::new(&scene, &body, reach, start, target).expect("the wall stands in the way");
        let straight = (target.truncate() - start).length();
        assert_eq!(d.horizontal(start), straight, "gap at {centre:.3}: the gap counts as closed");
        let closed = scene_with(vec![wall("wall", centre - 3.0, centre + 3.0)]);
        let d = GoalDistance::new(&closed, &body, reach, start, target).expect("the wall stands in the way");
        assert!(d.horizontal(start) > straight + 1.0, "closed at {centre:.3}: {} m, straight {straight} m", d.horizontal(start));
    }
}

/// A search that runs out of its budget before a plan, told to go toward the goal, returns
/// the way to the stance it got nearest (valid steps, NaN ε, ending nearer the goal than the
/// start); told nothing, it says `Budget`.
#[test]
fn out_of_budget_the_walk_search_goes_toward_the_goal_and_the_plain_one_says_budget() {
    let s = pillar_setup();
    let p = FootstepPlanner { scene: &s.scene, map: &s.map, lattice: &s.lattice, stances: &s.stances, banned: &[] };
    let (start, g) = (stance(0.0, 0.0, 0.0, 0.1), goal(3.0, 0.0, 0.0, &s.lattice));
    let whole = p.plan(start.0, start.1, &g, &ARA_EPSILONS, 50_000).unwrap();
    let budget = whole.expansions.min(40) / 2;
    assert!(matches!(p.plan(start.0, start.1, &g, &ARA_EPSILONS, budget), Err(NoPlan::Budget { .. })));
    let toward = Ending { toward: true, improve_for: None };
    let part = p.plan_anytime_until(start.0, start.1, &g, &ARA_EPSILONS, budget, toward, &|| false).unwrap();
    assert!(part.epsilon.is_nan(), "a plan toward the goal claims ε = {}", part.epsilon);
    assert!(!part.steps.is_empty() && part.steps.len() < whole.steps.len());
    let mut feet = [start.0, start.1];
    for f in &part.steps {
        let v = feet[f.foot.other().index()].relative(f);
        assert!(s.lattice.region.contains(f.foot, v) && s.map.sole_blocker(&s.scene, f).is_none(), "bad step {f:?}");
        feet[f.foot.index()] = *f;
    }
    let (end, _) = stance_of(&feet[0], &feet[1]);
    assert!((end - g.mid).length() < (DVec2::ZERO - g.mid).length() - 2.0 * s.lattice.region.forward, "ended at {end:?}");
}

/// Improving the first plan for as many expansions again as it took ends the search far
/// short of proving it optimal, with a plan no worse than the first.
#[test]
fn the_walk_search_improves_its_first_plan_only_for_a_while() {
    let s = pillar_setup();
    let p = FootstepPlanner { scene: &s.scene, map: &s.map, lattice: &s.lattice, stances: &s.stances, banned: &[] };
    let (start, g) = (stance(0.0, 0.0, 0.0, 0.1), goal(3.0, 0.0, 0.0, &s.lattice));
    let whole = p.plan(start.0, start.1, &g, &ARA_EPSILONS, 50_000).unwrap();
    let first = p.plan_anytime_until(start.0, start.1, &g, &ARA_EPSILONS, 50_000, Ending { toward: false, improve_for: Some(0.0) }, &|| false).unwrap();
    let a_while = p.plan_anytime_until(start.0, start.1, &g, &ARA_EPSILONS, 50_000, Ending { toward: false, improve_for: Some(1.0) }, &|| false).unwrap();
    assert_valid(&s, start, &first, &g);
    assert_valid(&s, start, &a_while, &g);
    assert!(a_while.expansions <= 2 * first.expansions + 1, "{} expansions after a first plan at {}", a_while.expansions, first.expansions);
    assert!(4 * a_while.expansions < whole.expansions, "{} against {} for the whole schedule", a_while.expansions, whole.expansions);
    assert!(a_while.steps.len() <= first.steps.len());
}

/// A banned step (support, placement) is not taken, and the plan round it is still valid.
#[test]
fn banned_steps_are_not_taken() {
    let s = setup(Scene::empty(), DVec2::new(-1.0, -2.0), DVec2::new(5.0, 2.0));
    let start = stance(0.0, 0.0, 0.0, 0.1);
    let g = goal(2.0, 0.0, 0.0, &s.lattice);
    let free = FootstepPlanner { scene: &s.scene, map: &s.map, lattice: &s.lattice, stances: &s.stances, banned: &[] };
    let plan = free.plan(start.0, start.1, &g, &ARA_EPSILONS, 50_000).unwrap();
    // Ban the plan's third step from the sole it was taken from.
    let mut feet = [start.0, start.1];
    for f in &plan.steps[..2] {
        feet[f.foot.index()] = *f;
    }
    let third = plan.steps[2];
    let banned = [(feet[third.foot.other().index()], third)];
    let p = FootstepPlanner { scene: &s.scene, map: &s.map, lattice: &s.lattice, stances: &s.stances, banned: &banned };
    let again = p.plan(start.0, start.1, &g, &ARA_EPSILONS, 50_000).unwrap();
    assert_valid(&s, start, &again, &g);
    let mut feet = [start.0, start.1];
    for f in &again.steps {
        let support = feet[f.foot.other().index()];
        assert!(!(support == banned[0].0 && *f == banned[0].1), "took the banned step {f:?}");
        feet[f.foot.index()] = *f;
    }
    assert_ne!(again.steps, plan.steps);
}

/// A search toward the goal (out of budget) ends on a stance a walk can go on from: its last
/// sole on a cell free for the body, so that the next search from there has successors (a
/// stance whose last sole was placed in an obstacle's grown footprint had none from that
/// sole: hoap3's next walks from such an end were `BoxedIn`, and the plan spent its time
/// round it). Random layouts of tall boxes, budgets from a few expansions to a few hundred.
#[test]
fn a_walk_toward_the_goal_ends_where_another_can_start() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut toward = 0;
    for layout in 0..12 {
        let obstacles: Vec<Obstacle> = (0..5)
            .map(|i| boxed(&format!("b{i}"), [rng.random_range(0.15..0.5), rng.random_range(0.15..0.5), 2.0], [rng.random_range(0.6..3.0), rng.random_range(-1.0..1.0), 1.0]))
            .collect();
        let s = setup(scene_with(obstacles), DVec2::new(-1.0, -2.5), DVec2::new(4.5, 2.5));
        let p = FootstepPlanner { scene: &s.scene, map: &s.map, lattice: &s.lattice, stances: &s.stances, banned: &[] };
        let start = stance(0.0, 0.0, 0.0, 0.1);
        if !s.map.body_free(DVec2::ZERO) {
            continue;
        }
        let g = goal(3.6, rng.random_range(-0.8..0.8), 0.0, &s.lattice);
        for budget in [8, 16, 32, 64, 128, 256] {
            let ending = Ending { toward: true, improve_for: None };
            let Ok(part) = p.plan_anytime_until(start.0, start.1, &g, &ARA_EPSILONS, budget, ending, &|| false) else { continue };
            if !part.epsilon.is_nan() {
                continue; // a whole plan
            }
            toward += 1;
            let last = *part.steps.last().expect("a plan toward the goal has steps");
            assert!(s.map.body_free(last.position()), "layout {layout}, budget {budget}: the last sole {last:?} is in an obstacle's grown footprint");
            let mut feet = [start.0, start.1];
            for f in &part.steps {
                feet[f.foot.index()] = *f;
            }
            let next = p.plan_anytime_until(feet[0], feet[1], &g, &ARA_EPSILONS, 4_000, ending, &|| false);
            assert!(!matches!(next, Err(NoPlan::BoxedIn)), "layout {layout}, budget {budget}: boxed in where the walk ended");
        }
    }
    assert!(toward >= 20, "only {toward} searches ended toward the goal");
}

/// The lattice's grid for a small body with large soles: hoap3's floor cell (a third of its
/// 7.5 cm sole) is wider than its step region's lateral range leaves room for (its snap
/// margins at both ends), so every action collapsed onto the widest step, which its ankles
/// cannot walk. `Lattice::cell_for` divides the cell until the range holds a narrow, a middle
/// and a wide step; the human's grid stays the floor's. Search states stay on a grid of the
/// floor's cell (`with_state_cell`): a state cell holds one node unless a cheaper way into it
/// comes, so the finer placements do not multiply the states.
#[test]
fn a_small_body_with_large_soles_gets_a_lattice_fine_enough_for_its_step_widths() {
    let widths = |lattice: &Lattice| {
        let mut w: Vec<i64> = lattice.actions.iter().map(|a| (a[1] / lattice.cell).round() as i64).collect();
        w.sort_unstable();
        w.dedup();
        w.len()
    };
    for (model, divided) in [("human", false), ("hoap3", true)] {
        let ctx = Context::new(Arc::new(multiskill::Humanoid::builtin(model).unwrap()), Arc::new(Scene::empty())).unwrap();
        let region = Step::new(None, StepSettings::default()).region(&ctx);
        let floor_cell = 2.0 * region.sole_half[0].y / 3.0;
        let cell = Lattice::cell_for(&region, floor_cell);
        assert_eq!(cell < floor_cell, divided, "{model}: cell {cell} of the floor's {floor_cell}");
        let floor_grid = Lattice::new(region.clone(), floor_cell);
        let fine = Lattice::on_floor(region, floor_cell);
        assert!(widths(&fine) >= 3, "{model}: {} step widths", widths(&fine));
        if divided {
            assert_eq!(widths(&floor_grid), 1, "{model}: the floor's grid kept {} widths", widths(&floor_grid));
        }
        assert_eq!(fine.state_cell, floor_cell);
    }
}
