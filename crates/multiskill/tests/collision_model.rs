//! The limb map's collision declarations (issue 13, item 10): `collision.merge` (links whose
//! geometry joins their parent's in one hull; Romeo's fingers were left out of every check)
//! and the pairs overlapping at the standing pose (skipped silently before; now declared in
//! `collision.allow` / `collision.check`, or a loader error naming them).
//!
//! The model is the boxbot of `tests/data` (boxes, cylinders, an STL cube hand) with a
//! two-link finger added under its left hand.

use std::path::{Path, PathBuf};

use multiskill::math::{DVec3, Pose};
use multiskill::model::{limbs, urdf, SkipReason};
use multiskill::scene::Scene;
use multiskill::validity::{Checker, Reason};
use multiskill::{Error, Humanoid};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("data").join(name)
}

/// Boxbot with a finger under the left hand: a box link on a bent revolute joint, and a
/// cylinder link on a second one.
const FINGER: &str = r#"
  <joint name="l_finger_base" type="revolute">
    <parent link="l_hand"/><child link="l_finger1"/>
    <origin xyz="0.02 0 -0.03"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="l_finger1">
    <collision><origin xyz="0 0 -0.02"/><geometry><box size="0.02 0.02 0.04"/></geometry></collision>
  </link>
  <joint name="l_finger_tip" type="revolute">
    <parent link="l_finger1"/><child link="l_finger2"/>
    <origin xyz="0 0 -0.04"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="l_finger2">
    <collision><origin xyz="0 0 -0.015"/><geometry><cylinder radius="0.01" length="0.03"/></geometry></collision>
  </link>
</robot>"#;

fn fingered_urdf() -> String {
    std::fs::read_to_string(data("boxbot.urdf")).unwrap().replace("</robot>", FINGER)
}

/// Builds boxbot (with the finger) from its limb map plus `extra` TOML appended; the URDF
/// path is the real one, so that the hand's mesh resolves.
fn build(extra: &str) -> multiskill::Result<Humanoid> {
    let upath = data("boxbot.urdf");
    let lpath = data("boxbot.limbs.toml");
    let robot = urdf::parse_urdf(&fingered_urdf(), &upath)?;
    let text = std::fs::read_to_string(&lpath).unwrap() + extra;
    let map = limbs::parse_limb_map(&text, &lpath)?;
    Humanoid::build(&robot, &map, &upath, &lpath)
}

const MERGE: &str = r#"
[standing]
joints = { l_finger_base = 0.5, l_finger_tip = 0.7 }

[[collision.merge]]
into = "l_hand"
links = ["l_finger1", "l_finger2"]
"#;

fn parse_error(r: multiskill::Result<Humanoid>) -> (String, String) {
    match r {
        Err(Error::Parse { path, field, message }) => {
            assert_eq!(path, data("boxbot.limbs.toml"));
            (field, message)
        }
        Err(e) => panic!("not a parse error: {e}"),
        Ok(_) => panic!("loaded"),
    }
}

#[test]
fn merged_links_become_one_hull_on_the_parent_that_contains_their_geometry() {
    let h = build(MERGE).unwrap();
    let link = |n: &str| h.frame(n).unwrap();
    let (hand, f1, f2) = (link("l_hand"), link("l_finger1"), link("l_finger2"));
    assert!(h.shapes.iter().all(|s| s.link != f1 && s.link != f2), "the merged links have no shapes of their own");
    let hulls: Vec<usize> = (0..h.shapes.len()).filter(|&i| h.shapes[i].link == hand).collect();
    assert_eq!(hulls.len(), 1);
    let hull = &h.shapes[hulls[0]];
    assert_eq!(hull.body, h.frames[hand].body, "attached to the hand's body");
    assert!(hull.origin.contains("hull of l_hand and 2 merged links"), "{}", hull.origin);
    let mut frozen: Vec<&str> = h.merged_joints.iter().map(|&j| h.joints[j].name.as_str()).collect();
    frozen.sort();
    assert_eq!(frozen, ["l_finger_base", "l_finger_tip"]);

    // Every point of the geometry, placed independently by FK at the standing pose, lies in
    // the hull: the hand mesh's vertices (cube.stl scaled by 0.5), the finger box's corners,
    // points all round the cylinder's rims.
    let poses = h.fk(&h.standing);
    let t_hull = poses[hull.body] * hull.placement;
    let frame = |f: usize| h.frame_pose(&poses, f);
    let inside = |p: DVec3, what: &str| {
        let d = hull.shape.distance_to_point(&t_hull, p, true);
        assert!(d <= 1e-9, "{what}: {p:?} is {d} m outside the hull");
    };
    let corners = |half: DVec3| (0..8).map(move |k| DVec3::new(if k & 1 == 0 { -half.x } else { half.x }, if k & 2 == 0 { -half.y } else { half.y }, if k & 4 == 0 { -half.z } else { half.z }));
    for p in multiskill::model::read_mesh_points(&data("cube.stl")).unwrap() {
        inside(frame(hand).transform_point(p * 0.5), "hand mesh");
    }
    let box_pose = frame(f1) * Pose::from_translation(DVec3::new(0.0, 0.0, -0.02));
    for c in corners(DVec3::new(0.01, 0.01, 0.02)) {
        inside(box_pose.transform_point(c), "finger box");
    }
    let cyl_pose = frame(f2) * Pose::from_translation(DVec3::new(0.0, 0.0, -0.015));
    for k in 0..360 {
        let a = (k as f64).to_radians();
        for z in [-0.015, 0.015] {
            inside(cyl_pose.transform_point(DVec3::new(0.01 * a.cos(), 0.01 * a.sin(), z)), "finger cylinder");
        }
    }
    // The finger really is bent (else the test would not tell "as they stand" from q = 0).
    let straight = frame(hand).transform_point(DVec3::new(0.02, 0.0, -0.09));
    assert!(frame(f2).translation.distance(straight) > 0.01);

    // The scene sees the finger: a small ball at the finger tip hits the hand's hull; the
    // same ball 2 cm further out touches nothing.
    let tip = cyl_pose.transform_point(DVec3::new(0.0, 0.0, -0.015));
    let out = (tip - frame(hand).transform_point(DVec3::ZERO)).normalize();
    let ball = |p: DVec3| {
        Scene::parse(&format!("[[obstacle]]\nname = \"probe\"\nshape = \"sphere\"\nradius = 0.005\nposition = [{}, {}, {}]\n", p.x, p.y, p.z), "probe.toml").unwrap()
    };
    let s = ball(tip + 0.004 * out);
    let mut c = Checker::new(&h, &s);
    assert_eq!(c.check(&h.standing), Err(Reason::ObstacleCollision { link: "l_hand".into(), obstacle: "probe".into() }));
    let s = ball(tip + 0.02 * out);
    assert_eq!(Checker::new(&h, &s).check(&h.standing), Ok(()));
}

#[test]
fn bad_merges_are_named() {
    let merge = |into: &str, links: &str| format!("\n[[collision.merge]]\ninto = \"{into}\"\nlinks = {links}\n");
    let (field, msg) = parse_error(build(&merge("l_hand", r#"["l_fingerX"]"#)));
    assert_eq!(field, "collision.merge[0].links[0]");
    assert!(msg.contains("no link \"l_fingerX\""), "{msg}");
    let (field, msg) = parse_error(build(&merge("nowhere", r#"["l_finger1"]"#)));
    assert_eq!(field, "collision.merge[0].into");
    assert!(msg.contains("no link \"nowhere\""), "{msg}");
    // The arm hangs from the pelvis by a limb joint: a hull on the pelvis cannot follow it.
    let (field, msg) = parse_error(build(&merge("pelvis", r#"["l_arm"]"#)));
    assert_eq!(field, "collision.merge[0].links[0]");
    assert!(msg.contains("joint \"l_shoulder\"") && msg.contains("limbs.left_arm"), "{msg}");
    // Not below it.
    let (field, msg) = parse_error(build(&merge("l_finger1", r#"["l_hand"]"#)));
    assert_eq!(field, "collision.merge[0].links[0]");
    assert!(msg.contains("does not hang below \"l_finger1\""), "{msg}");
    // The right hand is a sphere (fixed to the right arm): no finite hull contains it tightly.
    let (field, msg) = parse_error(build(&merge("r_arm", r#"["r_hand"]"#)));
    assert_eq!(field, "collision.merge[0]");
    assert!(msg.contains("link[r_hand].collision[0] is a sphere or capsule"), "{msg}");
    let (field, _) = parse_error(build(&format!("{}{}", merge("l_hand", r#"["l_finger1"]"#), merge("l_finger1", r#"["l_finger2"]"#))));
    assert_eq!(field, "collision.merge[1].into");
    let (field, _) = parse_error(build(&merge("l_hand", "[]")));
    assert_eq!(field, "collision.merge[0].links");
}

/// The left arm swung inward by 4° at the standing pose: its hand cube overlaps the left
/// thigh (bodies not adjacent), the arm itself does not.
const HAND_ON_THIGH: &str = "\n[standing]\njoints = { l_shoulder = -0.07 }\n";

#[test]
fn an_undeclared_pair_overlapping_at_standing_is_a_loader_error_naming_it() {
    let (field, msg) = parse_error(build(HAND_ON_THIGH));
    assert_eq!(field, "collision.allow");
    assert!(msg.starts_with("1 link pair(s) overlap at the standing configuration and are not declared: [\"l_thigh\", \"l_hand\"]"), "{msg}");
    assert!(msg.contains("collision.check"), "{msg}");
}

#[test]
fn a_declared_overlapping_pair_is_skipped_and_reported() {
    let h = build(&format!("{HAND_ON_THIGH}\n[collision]\nallow = [[\"l_hand\", \"l_thigh\"]]\n")).unwrap();
    let (hand, thigh) = (h.frame("l_hand").unwrap(), h.frame("l_thigh").unwrap());
    let s = h.skipped_self_pairs.iter().find(|s| (s.link_a, s.link_b) == (thigh.min(hand), thigh.max(hand))).expect("reported");
    assert_eq!((s.reason, s.overlapping), (SkipReason::Allowed, true));
    assert!(h.self_collision_pairs.iter().all(|&(i, j)| {
        let mut l = [h.shapes[i].link, h.shapes[j].link];
        l.sort();
        l != [thigh.min(hand), thigh.max(hand)]
    }));
    let scene = Scene::empty();
    assert_eq!(Checker::new(&h, &scene).check(&h.standing), Ok(()));
    // Adjacent pairs are reported too (the thigh hangs from the pelvis), each pair once.
    let pelvis = h.frame("pelvis").unwrap();
    let adj: Vec<_> = h.skipped_self_pairs.iter().filter(|s| (s.link_a, s.link_b) == (pelvis.min(thigh), pelvis.max(thigh))).collect();
    assert_eq!(adj.len(), 1);
    assert_eq!(adj[0].reason, SkipReason::Adjacent);
    for s in &h.skipped_self_pairs {
        assert!(s.link_a < s.link_b);
        assert_ne!(h.frames[s.link_a].body, h.frames[s.link_b].body, "pairs on one rigid body are no pairs");
    }

    // Declared in `check` instead: checked, so the standing pose is in collision.
    let h = build(&format!("{HAND_ON_THIGH}\n[collision]\ncheck = [[\"l_hand\", \"l_thigh\"]]\n")).unwrap();
    assert!(!h.skipped_self_pairs.iter().any(|s| (s.link_a, s.link_b) == (thigh.min(hand), thigh.max(hand))));
    match Checker::new(&h, &scene).check(&h.standing) {
        Err(Reason::SelfCollision { link_a, link_b }) => {
            let mut p = [link_a, link_b];
            p.sort();
            assert_eq!(p, ["l_hand".to_string(), "l_thigh".to_string()]);
        }
        r => panic!("{r:?}"),
    }
}

#[test]
fn shipped_builtin_models_declare_every_pair_they_skip() {
    for name in ["human", "hoap3"] {
        let h = Humanoid::builtin(name).unwrap();
        assert!(!h.skipped_self_pairs.is_empty(), "{name}");
        // Every overlapping pair at the standing pose is adjacent or declared.
        for s in h.skipped_self_pairs.iter().filter(|s| s.overlapping) {
            let p = (s.link_a, s.link_b);
            assert!(s.reason == SkipReason::Adjacent || h.collision_allow.contains(&p), "{name}: {p:?}");
        }
    }
}
