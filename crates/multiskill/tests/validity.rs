//! Validity (DESIGN §6) on the built-in models: known valid and invalid configurations, each
//! failing for the reason it should, and the closed-form capsule distance against parry.

use std::path::{Path, PathBuf};

use multiskill::collision::{self, point_segment_distance_squared, segment_distance_squared, Workspace};
use multiskill::limits::LimitViolation;
use multiskill::math::{DQuat, DVec3, Pose};
use multiskill::scene::Scene;
use multiskill::validity::{convex_hull, polygon_signed_distance, Checker, Contact, Mode, Options, Reason};
use multiskill::{Humanoid, LimbName};
use parry3d_f64::query;
use parry3d_f64::shape::SharedShape;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn human() -> Humanoid {
    Humanoid::builtin("human").unwrap()
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

fn set(h: &Humanoid, q: &mut [f64], joint: &str, v: f64) {
    q[Humanoid::q_index(h.joint(joint).unwrap_or_else(|| panic!("no joint {joint}")))] = v;
}

fn get(h: &Humanoid, q: &[f64], joint: &str) -> f64 {
    q[Humanoid::q_index(h.joint(joint).unwrap())]
}

fn frame_pos(h: &Humanoid, q: &[f64], frame: &str) -> DVec3 {
    let poses = h.fk(q);
    h.frame_pose(&poses, h.frame(frame).unwrap()).translation
}

fn set_root(q: &mut [f64], p: &Pose) {
    q[0..3].copy_from_slice(&p.translation.to_array());
    q[3..7].copy_from_slice(&p.rotation.to_array());
}

/// Moves the root so that the soles' mid-point is back where it is in `reference`.
fn pin_feet(h: &Humanoid, q: &mut [f64], reference: &[f64]) {
    let mid = |q: &[f64]| 0.5 * (frame_pos(h, q, "left_foot") + frame_pos(h, q, "right_foot"));
    let shift = mid(reference) - mid(q);
    for k in 0..3 {
        q[k] += shift[k];
    }
}

/// The human leaning forward by `theta` about the ankles, feet flat (an inverted pendulum):
/// the root pitches, the ankles dorsiflex by the same angle.
fn lean_forward(h: &Humanoid, theta: f64) -> Vec<f64> {
    let mut q = h.standing.clone();
    let root = Humanoid::root_pose(&q);
    set_root(&mut q, &Pose::from_parts(root.translation, DQuat::from_rotation_y(theta) * root.rotation));
    for j in ["l_ankle_flex", "r_ankle_flex"] {
        let v = get(h, &q, j);
        set(h, &mut q, j, v + theta);
    }
    pin_feet(h, &mut q, &h.standing);
    q
}

/// The human's pelvis shifted sideways with the legs as a parallelogram (pelvis level, feet
/// flat): `alpha > 0` moves the pelvis toward −y, over the right foot.
fn shift_sideways(h: &Humanoid, alpha: f64) -> Vec<f64> {
    let mut q = h.standing.clone();
    for (j, s) in [("l_hip_abd", 1.0), ("l_ankle_inv", 1.0), ("r_hip_abd", -1.0), ("r_ankle_inv", -1.0)] {
        let v = get(h, &q, j);
        set(h, &mut q, j, v + s * alpha);
    }
    pin_feet(h, &mut q, &h.standing);
    q
}

/// The human with both arms raised forward, horizontal.
fn arms_forward(h: &Humanoid) -> Vec<f64> {
    let mut q = h.standing.clone();
    set(h, &mut q, "l_shoulder_flex", std::f64::consts::FRAC_PI_2);
    set(h, &mut q, "r_shoulder_flex", std::f64::consts::FRAC_PI_2);
    q
}

#[test]
fn standing_is_valid_double_support() {
    for name in ["human", "hoap3"] {
        let h = Humanoid::builtin(name).unwrap();
        let scene = Scene::empty();
        let mut c = Checker::new(&h, &scene);
        assert_eq!(c.check(&h.standing), Ok(()), "{name}");
        assert_eq!(c.mode(&h.standing).unwrap(), Mode::STANDING, "{name}");
        assert_eq!(c.check_in_mode(&h.standing, Mode::STANDING), Ok(()), "{name}");
        assert_eq!(c.check_and_mode(&h.standing), Ok(Mode::STANDING), "{name}");
        // Placed elsewhere and turned: still valid.
        let q = h.standing_at(1.0, -2.0, 2.0);
        assert_eq!(c.check(&q), Ok(()), "{name}");
        assert!(!h.self_collision_pairs.is_empty(), "{name}");
        // The standing pose touches nothing of the pair list (touching pairs were dropped).
        let mut ws = Workspace::new(&h);
        ws.update(&h, &h.standing);
        assert_eq!(collision::first_self_collision(&h, &ws), None, "{name}");
    }
}

#[test]
fn mode_strings() {
    for s in ["ssff", "fsff", "sfff", "ssmf", "ssfm", "ffff"] {
        let m: Mode = s.parse().unwrap();
        assert_eq!(m.to_string(), s);
    }
    let m: Mode = "fsmf".parse().unwrap();
    assert_eq!(m.get(LimbName::LeftLeg), Contact::Free);
    assert_eq!(m.get(LimbName::RightLeg), Contact::Support);
    assert_eq!(m.get(LimbName::LeftArm), Contact::Manipulating);
    assert_eq!(m.get(LimbName::RightArm), Contact::Free);
    assert_eq!(Mode::STANDING.with(LimbName::LeftLeg, Contact::Free).to_string(), "fsff");
    for bad in ["ssf", "ssfff", "sxff", ""] {
        let e = bad.parse::<Mode>().unwrap_err();
        assert!(e.to_string().contains("four letters"), "{e}");
    }
}

#[test]
fn self_collision_pair_list() {
    let h = human();
    let link = |i: usize| h.frames[h.shapes[i].link].name.as_str();
    let has = |a: &str, b: &str| h.self_collision_pairs.iter().any(|&(i, j)| (link(i), link(j)) == (a, b) || (link(j), link(i)) == (a, b));
    for &(i, j) in &h.self_collision_pairs {
        assert!(i < j);
        assert_ne!(h.shapes[i].body, h.shapes[j].body, "no pair within one rigid body");
    }
    // Adjacent bodies (across the elbow; across the wrist's massless frames).
    assert!(!has("r_upper_arm", "r_forearm"));
    assert!(!has("l_forearm", "l_hand"));
    assert!(!has("l_thigh", "l_shank"));
    // Listed in `collision.allow`.
    assert!(!has("pelvis", "chest"));
    assert!(!has("pelvis", "l_thigh"));
    // Listed in `collision.check`: kept although the shoulder makes them adjacent.
    assert!(has("chest", "r_upper_arm"));
    assert!(has("chest", "l_upper_arm"));
    // Ordinary pairs.
    assert!(has("r_hand", "l_hand"));
    assert!(has("r_forearm", "chest"));
    assert!(has("l_hand", "l_thigh"));
}

#[test]
fn arm_into_the_torso_collides_and_names_the_pair() {
    let h = human();
    let scene = Scene::empty();
    let mut c = Checker::new(&h, &scene);
    let mut q = h.standing.clone();
    // Right arm adducted through the trunk.
    set(&h, &mut q, "r_shoulder_abd", -0.6);
    match c.check(&q) {
        Err(Reason::SelfCollision { link_a, link_b }) => {
            let pair = [link_a.as_str(), link_b.as_str()];
            assert!(pair.iter().any(|l| l.starts_with("r_")), "{pair:?}");
            assert!(pair.iter().any(|l| ["chest", "pelvis"].contains(l)), "{pair:?}");
            let msg = c.check(&q).unwrap_err().to_string();
            assert!(msg.contains("self-collision") && msg.contains(&link_a) && msg.contains(&link_b), "{msg}");
        }
        r => panic!("expected a self-collision, got {r:?}"),
    }
    // Forearm folded onto the belly: elbow bent 115°, upper arm turned inward by 70°.
    let mut q = h.standing.clone();
    set(&h, &mut q, "r_shoulder_abd", 0.2);
    set(&h, &mut q, "r_elbow", 2.0);
    set(&h, &mut q, "r_shoulder_rot", 1.2);
    match c.check(&q) {
        Err(Reason::SelfCollision { link_a, link_b }) => {
            let pair = [link_a.as_str(), link_b.as_str()];
            assert!(pair.contains(&"r_forearm"), "{pair:?}");
            assert!(pair.contains(&"chest") || pair.contains(&"pelvis"), "{pair:?}");
        }
        r => panic!("expected a self-collision, got {r:?}"),
    }
    // The same arm moved away from the body is fine.
    let mut q = h.standing.clone();
    set(&h, &mut q, "r_shoulder_abd", 0.6);
    assert_eq!(c.check(&q), Ok(()));
    // The check can be switched off.
    let mut q = h.standing.clone();
    set(&h, &mut q, "r_shoulder_abd", -0.6);
    c.options.self_collision = false;
    assert_eq!(c.check(&q), Ok(()));
}

#[test]
fn hinge_limit_names_the_joint_and_the_excess() {
    let h = human();
    let scene = Scene::empty();
    let mut c = Checker::new(&h, &scene);
    let mut q = h.standing.clone();
    set(&h, &mut q, "l_elbow", 2.8);
    let r = c.check(&q).unwrap_err();
    match &r {
        Reason::JointLimit { name, violation: LimitViolation::Hinge { value, upper, .. }, .. } => {
            assert_eq!(name, "l_elbow");
            assert_eq!(*value, 2.8);
            assert!((upper - 2.5307).abs() < 1e-3);
        }
        r => panic!("{r:?}"),
    }
    let msg = r.to_string();
    let by = (2.8f64 - 2.5307).to_degrees();
    assert!(msg.contains("l_elbow") && msg.contains(&format!("by {by:.2}°")), "{msg}");
    assert_eq!(r.kind(), "joint_limit");
    // Below the lower limit.
    let mut q = h.standing.clone();
    set(&h, &mut q, "r_knee", -0.2);
    assert!(matches!(c.check(&q), Err(Reason::JointLimit { ref name, .. }) if name == "r_knee"));
}

#[test]
fn swing_and_twist_limits_name_the_ball() {
    let h = human();
    let scene = Scene::empty();
    let mut c = Checker::new(&h, &scene);
    // Shoulder extension (arm backwards) of 75°: inside the hinge range (±180°), outside the
    // 60° extension half-axis of the swing cone.
    let mut q = h.standing.clone();
    set(&h, &mut q, "l_shoulder_flex", -75f64.to_radians());
    match c.check(&q) {
        Err(r @ Reason::JointLimit { violation: LimitViolation::Swing { .. }, .. }) => {
            let Reason::JointLimit { name, violation: LimitViolation::Swing { excess, .. }, .. } = &r else { unreachable!() };
            assert_eq!(name, "left_shoulder");
            assert!(*excess > 0.0);
            assert!(r.to_string().contains("left_shoulder") && r.to_string().contains("cone"), "{r}");
        }
        r => panic!("{r:?}"),
    }
    // 55° extension is inside the cone.
    set(&h, &mut q, "l_shoulder_flex", -55f64.to_radians());
    assert_eq!(c.check(&q), Ok(()));

    // Twist of the upper arm beyond its range: internal rotation 80° > 70°.
    let mut q = h.standing.clone();
    set(&h, &mut q, "l_shoulder_rot", 80f64.to_radians());
    match c.check(&q) {
        Err(r @ Reason::JointLimit { violation: LimitViolation::Twist { .. }, .. }) => {
            let Reason::JointLimit { name, violation: LimitViolation::Twist { twist, upper, .. }, .. } = &r else { unreachable!() };
            assert_eq!(name, "left_shoulder");
            // About 80° − 70° (the standing abduction couples a little swing into the twist).
            assert!(((twist - upper).to_degrees() - 10.0).abs() < 1.0, "{twist} {upper}");
            let msg = r.to_string();
            assert!(msg.contains("twist") && msg.contains(&format!("by {:.2}°", (twist - upper).to_degrees())), "{msg}");
        }
        r => panic!("{r:?}"),
    }
    set(&h, &mut q, "l_shoulder_rot", 60f64.to_radians());
    assert_eq!(c.check(&q), Ok(()));
}

#[test]
fn malformed_configurations() {
    let h = human();
    let scene = Scene::empty();
    let mut c = Checker::new(&h, &scene);
    assert_eq!(c.check(&h.standing[1..]), Err(Reason::WrongLength { expected: h.nq(), got: h.nq() - 1 }));
    let mut q = h.standing.clone();
    q[12] = f64::NAN;
    assert_eq!(c.check(&q), Err(Reason::NotFinite { index: 12 }));
    let mut q = h.standing.clone();
    q[6] = 0.9;
    assert!(matches!(c.check(&q), Err(Reason::RootNotUnit { .. })));
    assert!(c.mode(&q).is_err());
}

#[test]
fn leaning_forward_loses_balance_by_the_right_distance() {
    let h = human();
    let scene = Scene::empty();
    let mut c = Checker::new(&h, &scene);
    // A small lean keeps the COM over the feet.
    let q = lean_forward(&h, 0.05);
    assert_eq!(c.check(&q), Ok(()));
    assert_eq!(c.mode(&q).unwrap(), Mode::STANDING);

    let q = lean_forward(&h, 0.22);
    // The feet are still flat on the floor: only balance fails.
    let poses = h.fk(&q);
    for f in ["left_foot", "right_foot"] {
        let p = h.frame_pose(&poses, h.frame(f).unwrap());
        assert!(p.translation.z.abs() < 1e-9 && (p.rotation * DVec3::Z).z > 1.0 - 1e-9, "{f}");
    }
    let com = h.com(&poses);
    let sole_front = frame_pos(&h, &q, "left_foot").x + 0.5 * h.limb(LimbName::LeftLeg).sole_size.unwrap().x;
    assert!(com.x > sole_front, "the COM ({}) must be past the toes ({sole_front})", com.x);
    match c.check(&q) {
        Err(r @ Reason::Unbalanced { .. }) => {
            let Reason::Unbalanced { signed_distance, margin, com: p, .. } = r else { unreachable!() };
            assert!((signed_distance - (sole_front - com.x)).abs() < 1e-9, "{signed_distance} vs {}", sole_front - com.x);
            assert!((p.x - com.x).abs() < 1e-12);
            assert_eq!(margin, Options::default().balance_margin);
            let msg = r.to_string();
            assert!(msg.contains(&format!("{:.1} cm outside", (com.x - sole_front) * 100.0)), "{msg}");
        }
        r => panic!("{r:?}"),
    }
    // Balance can be switched off.
    c.options.balance = false;
    assert_eq!(c.check(&q), Ok(()));
}

#[test]
fn balance_margin_is_applied() {
    let h = human();
    let scene = Scene::empty();
    // Find a lean that puts the COM 5 mm inside the toes: valid at margin 0, invalid at 1 cm.
    let front = |q: &[f64]| frame_pos(&h, q, "left_foot").x + 0.5 * h.limb(LimbName::LeftLeg).sole_size.unwrap().x;
    let inside = |q: &[f64]| front(q) - h.com(&h.fk(q)).x;
    let (mut lo, mut hi) = (0.0, 0.22);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if inside(&lean_forward(&h, mid)) > 0.005 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let q = lean_forward(&h, lo);
    assert!((inside(&q) - 0.005).abs() < 1e-6);
    let mut c = Checker::with_options(&h, &scene, Options { balance_margin: 0.0, ..Options::default() });
    assert_eq!(c.check(&q), Ok(()));
    c.options.balance_margin = 0.01;
    match c.check(&q) {
        Err(r @ Reason::Unbalanced { .. }) => {
            assert!(r.to_string().contains("only 0.5 cm inside"), "{r}");
        }
        r => panic!("{r:?}"),
    }
    let (poly, sd) = c.support_polygon(&q, None).unwrap();
    assert_eq!(poly.len(), 4, "two parallel soles side by side: a rectangle");
    assert!((sd - 0.005).abs() < 1e-6);
}

#[test]
fn shifting_over_one_foot_frees_the_other() {
    let h = human();
    let scene = Scene::empty();
    let mut c = Checker::new(&h, &scene);
    // Sweep the sideways shift: the mode goes ssff → fsff (over the right foot) and
    // ssff → sfff (over the left foot).
    let mut seen_right = None;
    let mut seen_left = None;
    for k in 1..40 {
        let a = 0.005 * k as f64;
        if seen_right.is_none() && c.mode(&shift_sideways(&h, a)).unwrap().to_string() == "fsff" {
            seen_right = Some(a);
        }
        if seen_left.is_none() && c.mode(&shift_sideways(&h, -a)).unwrap().to_string() == "sfff" {
            seen_left = Some(a);
        }
    }
    let a = seen_right.expect("the pelvis over the right foot frees the left foot") + 0.02;
    let q = shift_sideways(&h, a);
    assert_eq!(c.mode(&q).unwrap().to_string(), "fsff");
    assert_eq!(c.check(&q), Ok(()));
    assert_eq!(c.check_in_mode(&q, "fsff".parse().unwrap()), Ok(()), "balanced on the right foot alone");
    assert!(matches!(c.check_in_mode(&q, "sfff".parse().unwrap()), Err(Reason::Unbalanced { .. })));
    let com = c.com(&q).unwrap();
    assert!(com.y < 0.0);

    let a = seen_left.expect("the pelvis over the left foot frees the right foot") + 0.02;
    let q = shift_sideways(&h, -a);
    assert_eq!(c.mode(&q).unwrap().to_string(), "sfff");
    assert_eq!(c.check_in_mode(&q, "sfff".parse().unwrap()), Ok(()));

    // Standing (COM between the feet): either foot alone is not enough.
    for m in ["sfff", "fsff"] {
        match c.check_in_mode(&h.standing, m.parse().unwrap()) {
            Err(Reason::Unbalanced { signed_distance, .. }) => assert!(signed_distance < 0.0),
            r => panic!("{m}: {r:?}"),
        }
    }
}

#[test]
fn feet_off_the_floor() {
    let h = human();
    let scene = Scene::empty();
    let mut c = Checker::new(&h, &scene);
    // Floating 3 cm up.
    let mut q = h.standing.clone();
    q[2] += 0.03;
    assert_eq!(c.check(&q), Err(Reason::NoSupport));
    assert_eq!(c.mode(&q).unwrap().to_string(), "ffff");
    match c.check_in_mode(&q, Mode::STANDING) {
        Err(r @ Reason::FootNotOnFloor { .. }) => {
            let Reason::FootNotOnFloor { foot, height, .. } = r else { unreachable!() };
            assert_eq!(foot, LimbName::LeftLeg);
            assert!((height - 0.03).abs() < 1e-9);
            assert!(r.to_string().contains("left foot") && r.to_string().contains("30.0 mm"), "{r}");
        }
        r => panic!("{r:?}"),
    }
    // Within the 1 mm tolerance: on the floor.
    let mut q = h.standing.clone();
    q[2] += 0.0008;
    assert_eq!(c.check(&q), Ok(()));
    // One foot tilted by 3° (ankle inversion): no longer flat, so not in support.
    let mut q = h.standing.clone();
    let v = get(&h, &q, "l_ankle_flex");
    set(&h, &mut q, "l_ankle_flex", v - 3f64.to_radians());
    assert_eq!(c.mode(&q).unwrap().0[0], Contact::Free);
    assert!(matches!(c.check_in_mode(&q, Mode::STANDING), Err(Reason::FootNotOnFloor { foot: LimbName::LeftLeg, .. })));
}

#[test]
fn body_through_the_floor() {
    let h = human();
    let mut q = h.standing.clone();
    q[2] -= 0.05;
    let scene = Scene::empty();
    let opts = Options { support: false, balance: false, ..Options::default() };
    let mut c = Checker::with_options(&h, &scene, opts.clone());
    match c.check(&q) {
        Err(Reason::FloorCollision { link, depth }) => {
            assert!(link == "left_foot" || link == "right_foot", "{link}");
            assert!((depth - 0.05).abs() < 0.005, "{depth}");
        }
        r => panic!("{r:?}"),
    }
    // No floor in the scene: nothing to hit.
    let mut no_floor = Scene::empty();
    no_floor.floor = false;
    let mut c = Checker::with_options(&h, &no_floor, opts);
    assert_eq!(c.check(&q), Ok(()));

    // Supporting feet are exempt from the floor test, free ones are not: soles 2 mm down
    // (beyond the 1 mm tolerance, so not "on the floor" either).
    let mut q = h.standing.clone();
    q[2] -= 0.002;
    let mut c = Checker::with_options(&h, &scene, Options { support: false, balance: false, ..Options::default() });
    assert_eq!(c.check_in_mode(&q, Mode::STANDING), Ok(()));
    match c.check_in_mode(&q, "ffff".parse().unwrap()) {
        Err(Reason::FloorCollision { link, depth }) => {
            assert_eq!(link, "left_foot");
            assert!((depth - 0.002).abs() < 1e-9);
        }
        r => panic!("{r:?}"),
    }
}

/// Minimum distance from the body to an obstacle (parry, all shapes).
fn body_gap(h: &Humanoid, q: &[f64], o: &multiskill::scene::Obstacle) -> (f64, String) {
    let mut ws = Workspace::new(h);
    ws.update(h, q);
    let mut best = (f64::INFINITY, String::new());
    for (i, s) in h.shapes.iter().enumerate() {
        let d = query::distance(&ws.shape_poses[i], &*s.shape, &o.shape_pose, &*o.shape).unwrap().distance;
        if d < best.0 {
            best = (d, h.frames[s.link].name.clone());
        }
    }
    best
}

fn obstacle_scene(shape: &str, at: DVec3) -> Scene {
    let text = format!(
        "[[obstacle]]\nname = \"thing\"\n{shape}\nposition = [{}, {}, {}]\nrpy_deg = [10, 20, 30]\n",
        at.x, at.y, at.z
    );
    Scene::parse(&text, data("scene.toml")).unwrap()
}

#[test]
fn hand_inside_each_obstacle_shape_collides_and_5_cm_away_does_not() {
    let h = human();
    let q = arms_forward(&h);
    // A point among the fingers (7 cm past the palm centre along the hand), away from the wrist.
    let poses = h.fk(&q);
    let palm = h.frame_pose(&poses, h.frame("right_hand").unwrap()).transform_point(DVec3::new(0.0, 0.0, -0.07));
    let shapes = [
        ("box", "shape = \"box\"\nsize = [0.06, 0.06, 0.06]"),
        ("sphere", "shape = \"sphere\"\nradius = 0.03"),
        ("capsule", "shape = \"capsule\"\nradius = 0.02\nlength = 0.04"),
        ("cylinder", "shape = \"cylinder\"\nradius = 0.025\nlength = 0.05"),
        ("mesh", "shape = \"mesh\"\nfile = \"cube.stl\"\nscale = 0.3"),
        ("mesh vertices", "shape = \"mesh\"\nvertices = [[0.03,0,0],[-0.03,0,0],[0,0.03,0],[0,-0.03,0],[0,0,0.03],[0,0,-0.03]]"),
    ];
    for (kind, text) in shapes {
        // Inside: centred on the palm.
        let scene = obstacle_scene(text, palm);
        let mut c = Checker::new(&h, &scene);
        match c.check(&q) {
            Err(Reason::ObstacleCollision { link, obstacle }) => {
                assert_eq!(obstacle, "thing", "{kind}");
                assert_eq!(link, "r_hand", "{kind}");
            }
            r => panic!("{kind}: expected a collision, got {r:?}"),
        }
        // 5 cm beyond the fingertips (along the arm, +x): move until the gap is 5 cm.
        let mut s = 0.1;
        for _ in 0..30 {
            let scene = obstacle_scene(text, palm + DVec3::X * s);
            let (gap, _) = body_gap(&h, &q, &scene.obstacles[0]);
            s += 0.05 - gap;
        }
        let scene = obstacle_scene(text, palm + DVec3::X * s);
        let (gap, nearest) = body_gap(&h, &q, &scene.obstacles[0]);
        assert!((gap - 0.05).abs() < 1e-6, "{kind}: gap {gap}");
        assert_eq!(nearest, "r_hand", "{kind}");
        let mut c = Checker::new(&h, &scene);
        assert_eq!(c.check(&q), Ok(()), "{kind}");
        // ...but not with 6 cm of clearance.
        c.options.clearance = 0.06;
        assert!(matches!(c.check(&q), Err(Reason::ObstacleCollision { .. })), "{kind}");
        c.options.clearance = 0.04;
        assert_eq!(c.check(&q), Ok(()), "{kind}");
    }
}

#[test]
fn obstacle_check_can_be_switched_off_and_names_the_obstacle() {
    let h = human();
    let q = h.standing.clone();
    let text = "[[obstacle]]\nname = \"wall\"\nshape = \"box\"\nsize = [0.1, 3, 3]\nposition = [0, 0, 1]\n";
    let scene = Scene::parse(text, data("scene.toml")).unwrap();
    let mut c = Checker::new(&h, &scene);
    let r = c.check(&q).unwrap_err();
    assert!(matches!(&r, Reason::ObstacleCollision { obstacle, .. } if obstacle == "wall"));
    assert!(r.to_string().contains("obstacle \"wall\""), "{r}");
    c.options.obstacles = false;
    assert_eq!(c.check(&q), Ok(()));
}

#[test]
fn batch_checks() {
    let h = human();
    let scene = Scene::empty();
    let mut c = Checker::new(&h, &scene);
    let mut bad = h.standing.clone();
    set(&h, &mut bad, "l_elbow", 2.8);
    let mut qs = h.standing.clone();
    qs.extend_from_slice(&bad);
    qs.extend_from_slice(&lean_forward(&h, 0.22));
    let r = c.check_batch(&qs, None).unwrap();
    assert_eq!(r.len(), 3);
    assert_eq!(r[0], Ok(()));
    assert!(matches!(r[1], Err(Reason::JointLimit { .. })));
    assert!(matches!(r[2], Err(Reason::Unbalanced { .. })));
    let mut out = [false; 3];
    c.valid_batch(&qs, Some(Mode::STANDING), &mut out).unwrap();
    assert_eq!(out, [true, false, false]);
    assert!(c.check_batch(&qs[1..], None).is_err());
    assert!(c.valid_batch(&qs, None, &mut [false; 2]).is_err());
    assert_eq!(c.checks(), 6);
}

#[test]
fn valid_path_is_repeatable_and_cheap() {
    // The valid path allocates nothing (see `Checker`; checked with valgrind by running this
    // test with MULTISKILL_CHECKS=1000 and =3000 and comparing the allocation counts). Here:
    // many checks in a row, with obstacles close enough to the hands for the narrow phase
    // (parry GJK for a box and a convex hull, closed form for a ball) to run every time.
    use multiskill::scene::{Geometry, Obstacle};
    let h = human();
    let q = h.standing.clone();
    let (lh, rh) = (frame_pos(&h, &q, "left_hand"), frame_pos(&h, &q, "right_hand"));
    let mut scene = Scene::empty();
    let near = |p: DVec3, side: f64| Pose::from_translation(p + DVec3::new(0.0, side * 0.095, 0.0));
    scene.add_obstacle(Obstacle::new("box", Geometry::Box { size: DVec3::splat(0.1) }, near(rh, -1.0)).unwrap()).unwrap();
    let hull = Geometry::ConvexHull { file: None, scale: DVec3::ONE, points: vec![DVec3::new(0.0, 0.0, 0.05), DVec3::new(0.05, 0.0, -0.05), DVec3::new(-0.05, 0.05, -0.05), DVec3::new(-0.05, -0.05, -0.05)] };
    scene.add_obstacle(Obstacle::new("hull", hull, near(lh, 1.0)).unwrap()).unwrap();
    scene.add_obstacle(Obstacle::new("ball", Geometry::Sphere { radius: 0.05 }, Pose::from_translation(lh + DVec3::new(0.12, 0.0, 0.0))).unwrap()).unwrap();
    let mut c = Checker::new(&h, &scene);
    assert_eq!(c.check(&q), Ok(()), "the obstacles are near, not touching");
    let n: usize = std::env::var("MULTISKILL_CHECKS").ok().and_then(|s| s.parse().ok()).unwrap_or(2000);
    let before = c.workspace().body_poses.as_ptr();
    for _ in 0..n {
        assert!(c.check(&q).is_ok());
    }
    assert_eq!(c.workspace().body_poses.as_ptr(), before);
    assert_eq!(c.checks(), n as u64 + 1);
}

// --- closed-form distances ------------------------------------------------------------------

fn random_point(rng: &mut ChaCha8Rng) -> DVec3 {
    DVec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))
}

/// Kinds of segment pairs, the cases that break naive formulas among them.
#[derive(Debug, Clone, Copy, PartialEq)]
enum PairKind {
    General,
    Parallel,
    Collinear,
    NearlyParallel,
    PointSegment,
    PointPoint,
    Crossing,
}

fn segment_pairs(n: usize) -> Vec<(PairKind, [DVec3; 4])> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let (p1, q1) = (random_point(&mut rng), random_point(&mut rng));
        let p2 = random_point(&mut rng);
        let d = q1 - p1;
        let pair = match k % 8 {
            // Parallel, shifted (overlapping or not), same or opposite direction.
            1 => (PairKind::Parallel, [p1, q1, p2, p2 + d * rng.random_range(-1.5..1.5)]),
            // Collinear, overlapping or disjoint.
            2 => {
                let a = p1 + d * rng.random_range(-1.0..2.0);
                (PairKind::Collinear, [p1, q1, a, a + d * rng.random_range(-1.0..1.0)])
            }
            // Nearly parallel (directions 1e-7 apart).
            3 => {
                let e = random_point(&mut rng) * 1e-7;
                (PairKind::NearlyParallel, [p1, q1, p2, p2 + d + e])
            }
            // A point and a segment, or two points.
            4 => (PairKind::PointSegment, [p1, q1, p2, p2]),
            5 => (PairKind::PointPoint, [p1, p1, p2, p2]),
            // Crossing (touching) segments.
            6 => {
                let c = p1 + d * rng.random_range(0.0..1.0);
                let e = random_point(&mut rng);
                (PairKind::Crossing, [p1, q1, c - e * 0.3, c + e * 0.7])
            }
            _ => (PairKind::General, [p1, q1, p2, random_point(&mut rng)]),
        };
        out.push(pair);
    }
    out
}

/// Reference distance by brute force: min over s of the (exact) point–segment distance,
/// convex in s, found by ternary search.
fn reference_distance([p1, q1, p2, q2]: [DVec3; 4]) -> f64 {
    let f = |s: f64| point_segment_distance_squared(p1 + (q1 - p1) * s, p2, q2);
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let (m1, m2) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
        if f(m1) < f(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    f(0.5 * (lo + hi)).min(f(0.0)).min(f(1.0)).sqrt()
}

#[test]
fn segment_distance_matches_parry() {
    let (mut worst, mut worst_ref, mut worst_parry_nearly) = (0.0f64, 0.0f64, 0.0f64);
    let pairs = segment_pairs(20_000);
    for &(kind, seg) in &pairs {
        let [p1, q1, p2, q2] = seg;
        let ours = segment_distance_squared(p1, q1, p2, q2).sqrt();
        let (s1, s2) = (SharedShape::segment(p1, q1), SharedShape::segment(p2, q2));
        let parry = query::distance(&Pose::IDENTITY, &*s1, &Pose::IDENTITY, &*s2).unwrap().distance;
        let reference = reference_distance(seg);
        let err_ref = (ours - reference).abs();
        worst_ref = worst_ref.max(err_ref);
        assert!(err_ref <= 1e-9, "{kind:?} {seg:?}: ours {ours}, reference {reference}");
        if kind == PairKind::NearlyParallel {
            // parry's own closest-point code rounds nearly parallel segments to parallel
            // ones (errors up to ~1e-7 seen here); the reference decides.
            worst_parry_nearly = worst_parry_nearly.max((parry - reference).abs());
            assert!(err_ref <= (parry - reference).abs() + 1e-12, "{kind:?} {seg:?}");
        } else {
            let err = (ours - parry).abs();
            worst = worst.max(err);
            assert!(err <= 1e-9, "{kind:?} {seg:?}: ours {ours}, parry {parry}");
        }
        // Symmetric in the order of the segments and of their end points.
        let back = segment_distance_squared(q2, p2, q1, p1).sqrt();
        assert!((back - ours).abs() <= 1e-9, "{kind:?} {seg:?}");
    }
    for kind in [PairKind::General, PairKind::Parallel, PairKind::Collinear, PairKind::PointSegment, PairKind::PointPoint, PairKind::Crossing] {
        assert!(pairs.iter().filter(|p| p.0 == kind).count() >= 2000);
    }
    eprintln!(
        "segment pairs: worst |ours − parry| {worst:e}, |ours − reference| {worst_ref:e}; parry on nearly parallel pairs: {worst_parry_nearly:e}"
    );
}

#[test]
fn capsule_distance_matches_parry() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut worst_gjk, mut worst_seg) = (0.0f64, 0.0f64);
    for (kind, seg) in segment_pairs(5_000) {
        let [p1, q1, p2, q2] = seg;
        let (ra, rb) = (rng.random_range(0.01..0.2), rng.random_range(0.01..0.2));
        let ours = collision::capsule_distance(p1, q1, ra, p2, q2, rb);
        // Exact: the segment distance minus the radii.
        let reference = reference_distance(seg) - ra - rb;
        assert!((ours - reference).abs() <= 1e-9, "{kind:?}");
        let (a, b) = (SharedShape::capsule(p1, q1, ra), SharedShape::capsule(p2, q2, rb));
        if kind != PairKind::NearlyParallel {
            let (s1, s2) = (SharedShape::segment(p1, q1), SharedShape::segment(p2, q2));
            let seg_parry = query::distance(&Pose::IDENTITY, &*s1, &Pose::IDENTITY, &*s2).unwrap().distance - ra - rb;
            worst_seg = worst_seg.max((ours - seg_parry).abs());
            assert!((ours - seg_parry).abs() <= 1e-9, "{kind:?}");
        }
        // parry's capsule–capsule distance goes through GJK: accurate to about 1e-5 only.
        let gjk = query::distance(&Pose::IDENTITY, &*a, &Pose::IDENTITY, &*b).unwrap().distance;
        worst_gjk = worst_gjk.max((ours.max(0.0) - gjk).abs());
        assert!((ours.max(0.0) - gjk).abs() <= 1e-4, "{kind:?}: ours {ours}, parry GJK {gjk}");
        if ours.abs() > 1e-4 {
            let hit = query::intersection_test(&Pose::IDENTITY, &*a, &Pose::IDENTITY, &*b).unwrap().intersecting;
            assert_eq!(hit, ours <= 0.0, "{kind:?}: intersection disagrees at distance {ours}");
        }
    }
    eprintln!("capsule pairs: worst |ours − parry segment distance − radii| {worst_seg:e}; |ours − parry GJK| {worst_gjk:e}");
}

#[test]
fn point_segment_distance() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..2000 {
        let (p, a, b) = (random_point(&mut rng), random_point(&mut rng), random_point(&mut rng));
        let ours = point_segment_distance_squared(p, a, b).sqrt();
        let theirs = segment_distance_squared(p, p, a, b).sqrt();
        assert!((ours - theirs).abs() < 1e-12);
    }
}

#[test]
fn support_polygon_geometry() {
    // A unit square given as 8 points with duplicates and an inner point.
    let mut pts = [
        multiskill::math::DVec2::new(0.0, 0.0),
        multiskill::math::DVec2::new(1.0, 0.0),
        multiskill::math::DVec2::new(1.0, 1.0),
        multiskill::math::DVec2::new(0.0, 1.0),
        multiskill::math::DVec2::new(0.5, 0.5),
        multiskill::math::DVec2::new(1.0, 0.0),
        multiskill::math::DVec2::new(0.5, 0.0),
        multiskill::math::DVec2::new(0.2, 0.7),
    ];
    let mut hull = [multiskill::math::DVec2::ZERO; 16];
    let n = convex_hull(&mut pts, &mut hull);
    assert_eq!(n, 4);
    let poly = &hull[..n];
    let sd = |x: f64, y: f64| polygon_signed_distance(poly, multiskill::math::DVec2::new(x, y));
    assert!((sd(0.5, 0.5) - 0.5).abs() < 1e-12);
    assert!((sd(0.9, 0.5) - 0.1).abs() < 1e-12);
    assert!((sd(1.5, 0.5) + 0.5).abs() < 1e-12);
    assert!((sd(2.0, 2.0) + 2f64.sqrt()).abs() < 1e-12);
    assert!(polygon_signed_distance(&[], multiskill::math::DVec2::ZERO).is_infinite());
}

// --- a model with URDF primitive and mesh shapes (parry paths) -------------------------------

#[test]
fn urdf_primitive_shapes_model() {
    use multiskill::model::ShapeKind;
    let scene = Scene::load(data("boxbot_scene.toml")).unwrap();
    let placement = scene.humanoid.as_ref().unwrap();
    let h = placement.model.load().unwrap();
    assert!(h.shapes.iter().all(|s| matches!(s.kind, ShapeKind::Convex)));
    let name = |i: usize| h.frames[h.shapes[i].link].name.as_str();
    // The thighs touch the pelvis box at the hips and are its children: never checked;
    // the hand meshes ride on the arm bodies, adjacent to the pelvis.
    let pairs: Vec<(&str, &str)> = h.self_collision_pairs.iter().map(|&(i, j)| (name(i), name(j))).collect();
    for other in ["l_thigh", "r_thigh", "l_arm", "l_hand", "r_arm", "r_hand"] {
        assert!(!pairs.contains(&("pelvis", other)), "{other}: {pairs:?}");
    }
    assert!(pairs.contains(&("pelvis", "l_foot")), "{pairs:?}");
    assert!(pairs.contains(&("l_thigh", "l_hand")) || pairs.contains(&("l_hand", "l_thigh")), "{pairs:?}");

    let q = placement.standing(&h);
    let mut c = Checker::new(&h, &scene);
    assert_eq!(c.check(&q), Ok(()));
    assert_eq!(c.mode(&q).unwrap(), Mode::STANDING);

    // The left arm swung inward by 4°: its hand (a 10 cm mesh cube) hits the left thigh
    // cylinder, the arm itself not yet.
    let mut bent = q.clone();
    set(&h, &mut bent, "l_shoulder", -0.07);
    match c.check(&bent) {
        Err(Reason::SelfCollision { link_a, link_b }) => {
            let mut pair = [link_a, link_b];
            pair.sort();
            assert_eq!(pair, ["l_hand".to_string(), "l_thigh".to_string()]);
        }
        r => panic!("{r:?}"),
    }
    // Outward: free.
    set(&h, &mut bent, "l_shoulder", 0.6);
    assert_eq!(c.check(&bent), Ok(()));

    // Lowered by 5 cm with the feet counted as support (exempt): the thigh cylinders' flat
    // ends reach 1 cm below the floor (the foot boxes are 4 cm tall).
    let mut low = q.clone();
    low[2] -= 0.05;
    c.options.support = false;
    c.options.balance = false;
    match c.check_in_mode(&low, Mode::STANDING) {
        Err(Reason::FloorCollision { link, depth }) => {
            assert!(link == "l_thigh" || link == "r_thigh", "{link}");
            assert!((depth - 0.01).abs() < 1e-9, "{depth}");
        }
        r => panic!("{r:?}"),
    }
    c.options = Options::default();

    // An obstacle at the right hand sphere.
    let hand = frame_pos(&h, &q, "right_hand");
    let mut near = scene.clone();
    let ball = multiskill::scene::Obstacle::new("ball", multiskill::scene::Geometry::Sphere { radius: 0.02 }, Pose::from_translation(hand + DVec3::new(0.0, 0.0, -0.04))).unwrap();
    near.add_obstacle(ball).unwrap();
    let mut c = Checker::new(&h, &near);
    assert_eq!(c.check(&q), Err(Reason::ObstacleCollision { link: "r_hand".into(), obstacle: "ball".into() }));
    let mut far = scene.clone();
    let ball = multiskill::scene::Obstacle::new("ball", multiskill::scene::Geometry::Sphere { radius: 0.02 }, Pose::from_translation(hand + DVec3::new(0.0, 0.0, -0.06))).unwrap();
    far.add_obstacle(ball).unwrap();
    let mut c = Checker::new(&h, &far);
    assert_eq!(c.check(&q), Ok(()));
}

#[test]
fn a_one_limb_check_agrees_with_the_full_check() {
    // The shelf of examples/complex_reach.toml in front of the standing human: random right
    // arm postures (joint values within their ranges) collide with it, with the body, break
    // ball limits, or are valid; the restricted check must say the same as the full one, and
    // leave the same kinematics in the workspace (it updates only the arm's subtree).
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/complex_reach.toml");
    let scene = Scene::load(&path).unwrap();
    let h = scene.humanoid.as_ref().unwrap().model.load().unwrap();
    let q0 = scene.humanoid.as_ref().unwrap().standing(&h);
    let mode: Mode = "ssff".parse().unwrap();
    let mut full = Checker::new(&h, &scene);
    let mut restricted = Checker::new(&h, &scene);
    restricted.check_in_mode(&q0, mode).expect("the standing pose is valid");
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut valid, mut invalid) = (0, 0);
    for k in 0..600 {
        let mut q = q0.clone();
        for &j in &h.limb(LimbName::RightArm).joints {
            let joint = &h.joints[j];
            q[Humanoid::q_index(j)] = rng.random_range(joint.lower..=joint.upper);
        }
        if k % 50 == 0 {
            // Now and then a full check of another posture in between (the workspace then
            // holds it, and the next restricted check starts from there).
            restricted.check_in_mode(&q0, mode).unwrap();
        } else if k % 50 == 25 {
            // Or a check of the body 0.3 m aside (other feet, another support polygon), then
            // the kinematics of the start posture by another call: nothing of the aside
            // posture may be reused.
            let mut aside = q0.clone();
            aside[0] += 0.3;
            let _ = restricted.check_in_mode(&aside, mode);
            restricted.mode(&q0).unwrap();
        }
        let a = full.check_in_mode(&q, mode);
        let b = restricted.check_moving_limb(&q, Some(mode), LimbName::RightArm);
        assert_eq!(a.is_ok(), b.is_ok(), "sample {k}: full {a:?}, restricted {b:?}");
        if a.is_ok() {
            valid += 1;
        } else {
            invalid += 1;
        }
        if b.is_ok() {
            // (A limit failure returns before the kinematics; then the workspace is older.)
            let fk = h.fk(&q);
            for (x, y) in restricted.workspace().body_poses.iter().zip(&fk) {
                assert!(x.translation.distance(y.translation) < 1e-12 && x.rotation.dot(y.rotation).abs() > 1.0 - 1e-12, "sample {k}: stale body pose");
            }
        }
    }
    assert!(valid > 20 && invalid > 20, "{valid} valid, {invalid} invalid: the test needs both");
}

#[test]
fn one_body_pose_equals_the_full_forward_pass() {
    // body_pose_of walks only the path from the root; the skills rely on it giving exactly
    // what fk gives (the same operations), so that plans do not change with it.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for name in ["human", "hoap3"] {
        let h = Humanoid::builtin(name).unwrap();
        let (lo, hi) = h.q_bounds();
        for _ in 0..20 {
            let mut q = h.standing.clone();
            q[0] = rng.random_range(-1.0..1.0);
            q[1] = rng.random_range(-1.0..1.0);
            let r = DQuat::from_rotation_z(rng.random_range(-3.0..3.0)) * DQuat::from_rotation_x(rng.random_range(-0.5..0.5));
            q[3..7].copy_from_slice(&[r.x, r.y, r.z, r.w]);
            for k in 7..q.len() {
                q[k] = rng.random_range(lo[k]..=hi[k]);
            }
            let poses = h.fk(&q);
            for (b, p) in poses.iter().enumerate() {
                assert_eq!(h.body_pose_of(&q, b), *p, "{name}: body {b}");
            }
            for f in 0..h.frames.len() {
                assert_eq!(h.frame_pose_of(&q, f), h.frame_pose(&poses, f), "{name}: frame {}", h.frames[f].name);
            }
        }
    }
}
