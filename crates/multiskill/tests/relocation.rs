//! Relocations (paper §4.3.4, Fig. 17): the carry skill keeps its constraint on every sample,
//! the held object collides, segments files map onto new tasks as constrained attractors,
//! and the shipped Fig. 17 scene is solved with the cup upright where the unconstrained
//! carry tilts it.

mod common;

use std::sync::Arc;

use multiskill::learning::relocation::{holding_posture, max_turn};
use multiskill::learning::{pieces, plan_relocation, read_segments, Piece};
use multiskill::math::{rotation_angle_between, DQuat, DVec3, Pose};
use multiskill::planner::{PlannerSettings, Status, StopCondition};
use multiskill::scene::{ConstraintSpec, Hand, Relocation, Scene, Task};
use multiskill::skills::{Carry, Context, HandConstraint, HeldObject, ReachSettings, Skill, State};
use multiskill::validity::{Checker, Constraint};
use multiskill::{Humanoid, LimbName};
use rand::SeedableRng;

fn fig17() -> (Context, State, Relocation, Task) {
    let scene = Scene::load(common::repo_root().join("examples/fig17_cup.toml")).expect("scene");
    let h = Arc::new(Humanoid::builtin("human").unwrap());
    let q = scene.humanoid.as_ref().unwrap().standing(&h);
    let mode = Checker::new(&h, &scene).mode(&q).unwrap();
    let reloc = scene.relocation.clone().expect("a relocation");
    let task = scene.task.clone().unwrap();
    let ctx = Context::new(h, Arc::new(scene)).unwrap();
    (ctx, State { q, t: 0.0, mode }, reloc, task)
}

fn plan(ctx: &Context, start: &State, reloc: &Relocation, p: &[Piece], task: &Task, seed: u64) -> multiskill::planner::PlanResult {
    let settings = PlannerSettings { seed, time_limit: 10.0, ..Default::default() };
    plan_relocation(ctx, start, reloc, p, task, &settings, &[], &StopCondition::none())
}

/// The shipped demonstration's segments (examples/fig17_cup.segments.json).
fn fig17_segments() -> Vec<multiskill::learning::DemoSegment> {
    read_segments(&std::fs::read_to_string(common::repo_root().join("examples/fig17_cup.segments.json")).unwrap()).expect("segments")
}

/// Fig. 17's bar: the carry that follows the demonstration solved in ≥ 99 of 100 seeds, the
/// palm (and so the cup) never turning more than 1°; the same task without the constraint
/// tilts the cup.
#[test]
fn fig17_cup_stays_upright_where_the_free_carry_tilts_it() {
    let (ctx, start, reloc, task) = fig17();
    assert_eq!(reloc.hand, Hand::Right);
    assert!(matches!(reloc.constraint, ConstraintSpec::Demonstration(_)));
    let segs = fig17_segments();
    let held = pieces(&reloc.constraint, Some(&segs), &reloc.from, reloc.to, reloc.to_orientation, &task).unwrap();
    // The demonstration's hold, translation pieces and hold come to one carry, the
    // orientation held, ending on the target.
    assert_eq!(held.len(), 1);
    assert_eq!(held[0].constraint.as_ref().map(|c| c.kind()), Some("orientation"));
    assert!((held[0].end.translation - reloc.to).length() < 1e-9);
    let free = pieces(&ConstraintSpec::Free, None, &reloc.from, reloc.to, reloc.to_orientation, &task).unwrap();
    let (mut solved, mut free_solved, mut free_tilted) = (0, 0, 0);
    for seed in 0..100 {
        let r = plan(&ctx, &start, &reloc, &held, &task, seed);
        if r.status == Status::Solved {
            solved += 1;
            let turn = max_turn(&ctx, &r, LimbName::RightArm, 200.0);
            assert!(turn <= 1f64.to_radians(), "seed {seed}: the cup turned {:.3}°", turn.to_degrees());
            assert!(r.skills.iter().all(|s| s.skill() == "carry_right"), "seed {seed}: only the carry moves");
        }
        if seed < 30 {
            let f = plan(&ctx, &start, &reloc, &free, &task, seed);
            if f.status == Status::Solved {
                free_solved += 1;
                free_tilted += usize::from(max_turn(&ctx, &f, LimbName::RightArm, 200.0) > 10f64.to_radians());
            }
        }
    }
    assert!(solved >= 99, "{solved} of 100 seeds solved");
    assert!(free_solved >= 28 && free_tilted >= free_solved / 2, "free: {free_solved} of 30 solved, {free_tilted} tilted > 10°");
}

/// The plan never passes the cup through the cube: its motions, re-checked at a fine
/// resolution with the held object, are valid; and a configuration with the cup in the cube
/// is refused, naming both.
#[test]
fn the_held_object_collides() {
    let (ctx, start, reloc, task) = fig17();
    let hold = holding_posture(&ctx, &start, LimbName::RightArm, &reloc.from).unwrap();
    let object = reloc.object.clone().expect("a cup");
    let held: Arc<dyn Constraint> = Arc::new(HeldObject::new(&ctx.humanoid, ctx.scene.clone(), LimbName::RightArm, object, &hold.q));
    let mut checker = Checker::new(&ctx.humanoid, &ctx.scene).with_constraints([held.clone()]);
    assert!(checker.check_in_mode(&hold.q, hold.mode).is_ok());
    // The palm where the cup sits inside the cube: 7 cm to the right of the cube's centre.
    let cube = ctx.scene.obstacle("cube").unwrap().pose.translation;
    let inside = holding_posture(&ctx, &start, LimbName::RightArm, &Pose::from_parts(cube - DVec3::new(0.0, 0.07, 0.0) + DVec3::Z * 0.05, reloc.from.rotation)).unwrap();
    let why = held.check(&ctx.humanoid, &inside.q).unwrap_err();
    assert!(why.contains("cup") && why.contains("cube"), "{why}");
    assert!(checker.check_in_mode(&inside.q, inside.mode).is_err());
    let p = pieces(&reloc.constraint, Some(&fig17_segments()), &reloc.from, reloc.to, reloc.to_orientation, &task).unwrap();
    let r = plan(&ctx, &start, &reloc, &p, &task, 3);
    assert_eq!(r.status, Status::Solved);
    let fine = multiskill::skills::Resolution { max_travel: 0.002, max_joint: 0.2f64.to_radians() };
    r.recheck(&mut checker, &fine).expect("valid with the cup, finely");
}

/// Every sample of every carry motion keeps its constraint, for each kind, from random
/// parameters: the manifold's coordinates are what the motion interpolates.
#[test]
fn carry_motions_keep_every_kind_of_constraint() {
    let (ctx, start, reloc, _task) = fig17();
    let hold = holding_posture(&ctx, &start, LimbName::RightArm, &reloc.from).unwrap();
    let f = reloc.from;
    let kinds = [
        HandConstraint::orientation(f.rotation),
        HandConstraint::line(f.rotation, f.translation, DVec3::new(0.2, 1.0, 0.3)).unwrap(),
        HandConstraint::plane(f.rotation, f.translation, DVec3::new(0.1, 0.2, 1.0)).unwrap(),
        HandConstraint::position(f.translation, f.rotation),
        HandConstraint::axis(f, f.translation + DVec3::new(0.0, 0.05, 0.0), DVec3::new(1.0, 0.0, 0.0)).unwrap(),
    ];
    let goal = multiskill::skills::Goal::position(reloc.to, Some(LimbName::RightArm));
    for c in kinds {
        let skill = Carry::new(LimbName::RightArm, ReachSettings::default(), c.clone());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (mut made, mut worst) = (0, (0.0f64, 0.0f64));
        let root = skill.landmark_of(&ctx, &hold.q, None);
        for _ in 0..200 {
            let p = skill.steer(&ctx, &root, &skill.sample(&ctx, &hold, &goal, &mut rng), 0.15);
            let Ok(m) = skill.instantiate(&ctx, &hold, &p) else { continue };
            let mut q = hold.q.clone();
            for k in 0..=20 {
                if m.eval(k as f64 / 20.0, &mut q).is_err() {
                    break;
                }
                let palm = ctx.humanoid.frame_pose_of(&q, ctx.humanoid.limb(LimbName::RightArm).end_frame);
                let (d, a) = c.violation(&palm);
                worst = (worst.0.max(d), worst.1.max(a));
            }
            made += 1;
        }
        assert!(made >= 20, "{}: only {made} of 200 carries instantiated", c.kind());
        assert!(worst.0 < 1e-6 && worst.1 < 1e-6, "{}: a sample is {:.2e} m, {:.2e} rad off", c.kind(), worst.0, worst.1);
    }
}

/// A target off the constraint is a status with the reason, not a plan that breaks it.
#[test]
fn a_target_off_the_constraint_is_refused() {
    let (_ctx, _start, reloc, task) = fig17();
    let up = DVec3::Z;
    let err = pieces(&ConstraintSpec::Plane { normal: up }, None, &reloc.from, reloc.to + up * 0.1, None, &task).unwrap_err();
    assert!(err.contains("plane"), "{err}");
    let err = pieces(&ConstraintSpec::Position, None, &reloc.from, reloc.to, Some(reloc.from.rotation), &task).unwrap_err();
    assert!(err.contains("position"), "{err}");
    let turned = DQuat::from_rotation_z(0.3) * reloc.from.rotation;
    let err = pieces(&ConstraintSpec::Orientation, None, &reloc.from, reloc.to, Some(turned), &task).unwrap_err();
    assert!(err.contains("orientation"), "{err}");
}

fn pose_json(p: &Pose) -> String {
    let q = p.rotation;
    format!("{{\"position\": [{}, {}, {}], \"quaternion_wxyz\": [{}, {}, {}, {}]}}", p.translation.x, p.translation.y, p.translation.z, q.w, q.x, q.y, q.z)
}

fn segments_file(segs: &[(&str, Pose, Pose, &str)]) -> String {
    let body: Vec<String> = segs
        .iter()
        .enumerate()
        .map(|(i, (kind, a, b, geometry))| format!("{{\"t0\": {}, \"t1\": {}, \"type\": \"{kind}\", \"start\": {}, \"end\": {}, \"geometry\": {geometry}}}", i, i + 1, pose_json(a), pose_json(b)))
        .collect();
    format!("{{\"format\": \"multiskill.segments\", \"version\": 1, \"rate_hz\": 60.0, \"segments\": [{}]}}", body.join(", "))
}

/// A pour (lift, turn about an axis, set down) demonstrated elsewhere maps onto a new task:
/// one piece per moving segment with the segment's constraint, chained end to start, the
/// last ending at the target; the turn is the demonstration's.
#[test]
fn a_demonstrated_pour_maps_onto_a_new_task() {
    let d0 = Pose::from_parts(DVec3::new(1.0, 2.0, 0.8), DQuat::IDENTITY);
    let d1 = Pose::from_parts(DVec3::new(1.2, 2.0, 1.0), DQuat::IDENTITY);
    let turn = DQuat::from_rotation_x(1.2);
    let d2 = Pose::from_parts(d1.translation, turn);
    let d3 = Pose::from_parts(DVec3::new(1.4, 2.0, 0.8), turn);
    let axis = format!("{{\"axis\": {{\"point\": [{}, {}, {}], \"direction\": [1, 0, 0], \"angle_rad\": 1.2}}}}", d1.translation.x, d1.translation.y, d1.translation.z);
    let text = segments_file(&[
        ("stationary", d0, d0, "{}"),
        ("translation", d0, d1, "{}"),
        ("rotation_axis", d1, d2, &axis),
        ("translation", d2, d3, "{}"),
    ]);
    let segs = read_segments(&text).expect("a segments file");
    assert_eq!(segs.len(), 4);
    let (_ctx, _start, reloc, task) = fig17();
    let p = pieces(&ConstraintSpec::Demonstration("pour.json".into()), Some(&segs), &reloc.from, reloc.to, None, &task).unwrap();
    let kinds: Vec<&str> = p.iter().map(|x| x.constraint.as_ref().unwrap().kind()).collect();
    assert_eq!(kinds, ["orientation", "axis", "orientation"]);
    assert!((p[2].end.translation - reloc.to).length() < 1e-9, "the last piece ends at the target");
    // The turn of the middle piece is the demonstration's 1.2 rad, and the held pieces hold it.
    let turned = rotation_angle_between(p[0].end.rotation, p[1].end.rotation);
    assert!((turned - 1.2).abs() < 1e-6, "turned {turned}");
    assert!(rotation_angle_between(p[1].end.rotation, p[2].end.rotation) < 1e-9);
    assert!(rotation_angle_between(p[0].end.rotation, reloc.from.rotation) < 1e-9);
}

/// Translation pieces with no hold between them are one carry (the orientation held); a
/// pattern the demonstration starts and ends at rest is kept.
#[test]
fn incidental_patterns_merge_and_deliberate_ones_stay() {
    let (_ctx, _start, reloc, task) = fig17();
    let p = |x: f64, y: f64, z: f64| Pose::from_parts(DVec3::new(x, y, z), DQuat::IDENTITY);
    let (a, b, c, d) = (p(0.0, 0.0, 0.0), p(0.0, 0.1, 0.0), p(0.0, 0.2, 0.1), p(0.0, 0.4, 0.1));
    let line = "{\"line\": {\"point\": [0, 0, 0], \"direction\": [0, 1, 0]}}";
    let plane = "{\"plane\": {\"point\": [0, 0, 0], \"normal\": [1, 0, 0]}}";
    let spec = ConstraintSpec::Demonstration("x".into());
    let run = read_segments(&segments_file(&[("stationary", a, a, "{}"), ("translation_line", a, b, line), ("translation_plane", b, c, plane), ("translation_line", c, d, line), ("stationary", d, d, "{}")])).unwrap();
    let pieces_run = pieces(&spec, Some(&run), &reloc.from, reloc.to, None, &task).unwrap();
    assert_eq!(pieces_run.iter().map(|x| x.constraint.as_ref().unwrap().kind()).collect::<Vec<_>>(), ["orientation"]);
    let held = read_segments(&segments_file(&[("stationary", a, a, "{}"), ("translation_line", a, d, line), ("stationary", d, d, "{}"), ("translation_plane", d, c, plane)])).unwrap();
    let pieces_held = pieces(&spec, Some(&held), &reloc.from, reloc.to, None, &task).unwrap();
    assert_eq!(pieces_held.iter().map(|x| x.constraint.as_ref().unwrap().kind()).collect::<Vec<_>>(), ["line", "plane"]);
    // `free` constrains nothing: the reach skill carries that piece.
    let free = read_segments(&segments_file(&[("free", a, d, "{}")])).unwrap();
    assert!(pieces(&spec, Some(&free), &reloc.from, reloc.to, None, &task).unwrap()[0].constraint.is_none());
}

#[test]
fn segments_files_are_checked_field_by_field() {
    let a = Pose::IDENTITY;
    let b = Pose::from_parts(DVec3::X, DQuat::IDENTITY);
    for (text, field) in [
        ("{", "not a segments file"),
        (&segments_file(&[("translation", a, b, "{}")]).replace("multiskill.segments", "other"), "format"),
        (&segments_file(&[("wiggle", a, b, "{}")]), "segments[0].type"),
        (&segments_file(&[("translation_plane", a, b, "{}")]), "segments[0].geometry.plane.normal"),
        (&segments_file(&[("rotation_axis", a, b, "{\"axis\": {\"point\": [0,0,0], \"direction\": [0,0,0]}}")]), "segments[0].geometry.axis.direction"),
        (&segments_file(&[("stationary", a, a, "{}")]), "none that moves"),
        (&segments_file(&[("translation", a, b, "{}")]).replace("\"quaternion_wxyz\": [1, 0, 0, 0]", "\"quaternion_wxyz\": [2, 0, 0, 0]"), "segments[0].start"),
        // Beyond the lengths every loader takes (1e3 m): found by the segments fuzz target.
        (&segments_file(&[("translation", a, Pose::from_parts(DVec3::new(1.5e308, 0.0, 0.0), DQuat::IDENTITY), "{}")]), "segments[0].end.position"),
        (&segments_file(&[("rotation_axis", a, a, "{\"axis\": {\"point\": [0, 2e3, 0], \"direction\": [1, 0, 0]}}")]), "segments[0].geometry.axis.point"),
    ] {
        let err = read_segments(text).unwrap_err();
        assert!(err.contains(field), "{field}: {err}");
    }
}

#[test]
fn relocation_scenes_name_their_bad_fields() {
    let base = std::fs::read_to_string(common::repo_root().join("examples/fig17_cup.toml")).unwrap();
    let cases = [
        (base.replace("kind = \"relocate\"", "kind = \"juggle\""), "task.kind"),
        (base.replace("hand = \"right\"", "hand = \"either\""), "task.hand"),
        (base.replace("from = {", "#from = {"), "task.from"),
        (base.replace("to = { position = [0.35, 0.0, 1.02] }", ""), "task.to"),
        (base.replace("constraint = { demonstration = \"fig17_cup.segments.json\" }", "constraint = \"plane\""), "task.constraint"),
        (base.replace("constraint = { demonstration = \"fig17_cup.segments.json\" }", "constraint = { type = \"plane\" }"), "task.constraint.normal"),
        (base.replace("constraint = { demonstration = \"fig17_cup.segments.json\" }", "constraint = { type = \"axis\", point = [0, 0, 1], direction = [0, 0, 0] }"), "task.constraint.direction"),
        (base.replace("shape = \"cylinder\"", "shape = \"teapot\""), "task.object.shape"),
        (base.replace("kind = \"relocate\"", "kind = \"relocate\"\ntarget = [0, 0, 1]"), "task.target"),
        (base.replace("kind = \"relocate\"", "kind = \"reach\""), "task.from"),
    ];
    for (text, field) in cases {
        let err = Scene::parse(&text, "fig17.toml").unwrap_err().to_string();
        assert!(err.contains(field), "{field}: {err}");
    }
}
