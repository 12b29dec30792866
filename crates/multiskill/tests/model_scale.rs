//! No constant tuned to one body: the skills read their lengths from the model. A robot with
//! numeric legs gets a leg length from its geometry (not a human's), and a half-size copy of
//! the human gets the human's regions, margins and motions at half size, in the same time.

mod common;

use std::sync::Arc;

use multiskill::math::DVec3;
use multiskill::model::{LimbName, ROOT_NQ};
use multiskill::scene::Scene;
use multiskill::skills::{Balance, BalanceSettings, Context, Param, Reach, ReachSettings, Skill, SkillFailure, State, Step, StepSettings};
use multiskill::validity::Checker;
use multiskill::Humanoid;

fn state(ctx: &Context, q: Vec<f64>) -> State {
    let mode = Checker::new(&ctx.humanoid, &ctx.scene).mode(&q).unwrap();
    State { q, t: 0.0, mode }
}

/// Every number in `text` scaled by `s`.
fn scale_numbers(text: &str, s: f64) -> String {
    text.split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty())
        .map(|t| format!("{}", t.parse::<f64>().unwrap_or_else(|_| panic!("{t:?}")) * s))
        .collect::<Vec<_>>()
        .join(" ")
}

/// `text` with the value after each `key` (up to `end`) scaled, where `key` starts a match.
fn scale_after(text: &str, key: &str, end: char, s: f64, sep: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(i) = rest.find(key) {
        out.push_str(&rest[..i + key.len()]);
        rest = &rest[i + key.len()..];
        let j = rest.find(end).unwrap();
        out.push_str(&scale_numbers(&rest[..j], s).replace(' ', sep));
        rest = &rest[j..];
    }
    out.push_str(rest);
    out
}

/// The built-in human with every length × `s` (joint and inertial origins, shapes, the limb
/// map's end offsets, soles and capsules), written beside the test's target directory.
fn scaled_human(s: f64) -> Humanoid {
    let root = common::repo_root().join("python/multiskill/models");
    let urdf = std::fs::read_to_string(root.join("human.urdf")).unwrap();
    let limbs = std::fs::read_to_string(root.join("human.limbs.toml")).unwrap();
    // URDF: origin xyz (not axis xyz), sphere and cylinder sizes.
    let mut u = String::new();
    for (k, part) in urdf.split("<origin").enumerate() {
        if k > 0 {
            u.push_str("<origin");
            u.push_str(&scale_after(part, "xyz=\"", '"', s, " "));
        } else {
            u.push_str(part);
        }
    }
    let u = scale_after(&scale_after(&u, "radius=\"", '"', s, " "), "length=\"", '"', s, " ");
    // Limb map: end offsets, soles, capsules (comments hold no `key = [`).
    let mut l = limbs;
    for key in ["end_offset_xyz = [", "sole_size = [", "from = [", "to = ["] {
        l = scale_after(&l, key, ']', s, ", ");
    }
    l = scale_after(&l, "radius = ", ' ', s, ", ");
    let dir = std::env::temp_dir().join(format!("multiskill_scaled_human_{}_{s}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("human.urdf"), u).unwrap();
    std::fs::write(dir.join("human.limbs.toml"), l).unwrap();
    Humanoid::from_files(&dir.join("human.urdf"), &dir.join("human.limbs.toml")).unwrap()
}

fn ctx_of(h: Humanoid) -> Context {
    Context::new(Arc::new(h), Arc::new(Scene::empty())).unwrap()
}

fn close(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{what}: {a} vs {b}");
}

fn bad_param(r: Result<Box<dyn multiskill::skills::Motion>, SkillFailure>) -> bool {
    matches!(r, Err(SkillFailure::BadParam(_)))
}

#[test]
fn a_numeric_leg_gets_its_length_from_its_geometry() {
    // G1's legs have no closed-form IK: the leg length is the chain's, not a human's 0.8 m.
    let Some(h) = common::robot("g1") else { return };
    let ctx = ctx_of(h);
    let h = &*ctx.humanoid;
    let chain = ctx.ik.chain(LimbName::LeftLeg);
    assert!(chain.spherical_summary().is_none());
    // Straight legs (every joint at zero): hip joint to sole by FK.
    let mut q = h.standing.clone();
    q[ROOT_NQ..].iter_mut().for_each(|v| *v = 0.0);
    let poses = h.fk(&q);
    let l = h.limb(LimbName::LeftLeg);
    let hip = poses[h.joints[l.joints[0]].parent_body].transform_point(h.joints[l.joints[0]].origin.translation);
    let sole = h.frame_pose(&poses, l.end_frame).translation;
    let fk = (sole - hip).length();
    let length = chain.length();
    // A bound (the chain's segments, not all in line), near the straight leg's length.
    assert!(length >= fk - 1e-9 && length <= 1.1 * fk, "leg length {length} vs FK hip to sole {fk}");
    // The balance region follows it: a root drop just beyond `down` × L is refused, one
    // just inside is not refused for its range.
    let st = state(&ctx, h.standing.clone());
    let balance = Balance::new(BalanceSettings::default());
    let down = BalanceSettings::default().down;
    assert!(bad_param(balance.instantiate(&ctx, &st, &Param::new(&[-1.01 * down * length, 0.0, 0.0, 0.0, 0.0, 0.0]))));
    assert!(!bad_param(balance.instantiate(&ctx, &st, &Param::new(&[-0.99 * down * length, 0.0, 0.0, 0.0, 0.0, 0.0]))));
}

#[test]
fn a_numeric_arm_samples_within_its_own_reach() {
    // Talos's arms are numeric: reach samples lie within the chain's length of the shoulder,
    // not in a 1 m ball.
    let Some(h) = common::robot("talos") else { return };
    let ctx = ctx_of(h);
    let h = &*ctx.humanoid;
    let st = state(&ctx, h.standing.clone());
    let reach = Reach::new(LimbName::LeftArm, ReachSettings::default());
    let chain = ctx.ik.chain(LimbName::LeftArm);
    let t_w_base = h.frame_pose(&h.fk(&st.q), h.limb(LimbName::LeftArm).base_frame);
    let (shoulder, length) = chain.centre_in_world(&t_w_base);
    assert!(length < 1.0, "{length}");
    let goal = multiskill::skills::Goal::position(DVec3::new(0.5, 0.0, 1.0), None);
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(3);
    let far = (0..200)
        .map(|_| reach.sample(&ctx, &st, &goal, &mut rng))
        .map(|p| (DVec3::new(p[0], p[1], p[2]) - shoulder).length())
        .fold(0.0, f64::max);
    assert!(far <= length + 1e-9 && far > 0.8 * length, "{far} vs {length}");
}

#[test]
fn a_half_size_human_gets_the_humans_skills_at_half_size() {
    let s = 0.5;
    let full = ctx_of(Humanoid::builtin("human").unwrap());
    let half = ctx_of(scaled_human(s));
    for limb in [LimbName::LeftArm, LimbName::LeftLeg] {
        close(half.ik.chain(limb).length(), s * full.ik.chain(limb).length(), "limb length");
    }
    let st_full = state(&full, full.humanoid.standing.clone());
    let st_half = state(&half, half.humanoid.standing.clone());
    close(st_half.q[2], s * st_full.q[2], "standing root height");

    // Reach: the same reach at half size, with the range margin at half size; as long in time.
    let reach = Reach::new(LimbName::LeftArm, ReachSettings::default());
    let palm = |c: &Context, q: &[f64]| c.humanoid.frame_pose_of(q, c.humanoid.limb(LimbName::LeftArm).end_frame).translation;
    let p_full = palm(&full, &st_full.q) + DVec3::new(0.15, 0.05, 0.1);
    let p_half = palm(&half, &st_half.q) + s * DVec3::new(0.15, 0.05, 0.1);
    let m_full = reach.instantiate(&full, &st_full, &Reach::position_param(p_full, None)).unwrap();
    let m_half = reach.instantiate(&half, &st_half, &Reach::position_param(p_half, None)).unwrap();
    close(m_half.length(), s * m_full.length(), "reach length");
    close(m_half.duration(), m_full.duration(), "reach duration");
    // A target just beyond the arm's reach and margin is out of range at either size.
    let margin = ReachSettings::default().range_margin;
    for (c, st) in [(&full, &st_full), (&half, &st_half)] {
        let t_w_base = c.humanoid.frame_pose_of(&st.q, c.humanoid.limb(LimbName::LeftArm).base_frame);
        let (shoulder, r) = c.ik.chain(LimbName::LeftArm).centre_in_world(&t_w_base);
        let beyond = shoulder + DVec3::new(0.0, 1.0, 0.0) * r * (1.0 + 1.01 * margin);
        assert!(matches!(reach.instantiate(c, st, &Reach::position_param(beyond, None)), Err(SkillFailure::NotApplicable(_))));
    }

    // Balance: a bend and a drop at half size, half as long, as long in time.
    let balance = Balance::new(BalanceSettings::default());
    let v = [-0.05, 0.02, 0.0, 0.1, 0.3, 0.0];
    let m_full = balance.instantiate(&full, &st_full, &Param::new(&v)).unwrap();
    let m_half = balance.instantiate(&half, &st_half, &Param::new(&[s * v[0], s * v[1], s * v[2], v[3], v[4], v[5]])).unwrap();
    close(m_half.length(), s * m_full.length(), "balance length");
    close(m_half.duration(), m_full.duration(), "balance duration");

    // Step: the narrowest step (sole widths and gap) at half size; a step half as long, as
    // long in time.
    let step = Step::new(None, StepSettings::default());
    let on_right = |c: &Context, st: &State| {
        // The pelvis over the right foot, a little lower (over a foot the legs lean).
        let poses = c.humanoid.fk(&st.q);
        let d = c.humanoid.frame_pose(&poses, c.humanoid.limb(LimbName::RightLeg).end_frame).translation - poses[0].translation;
        let p = Param::new(&[-0.05 * c.ik.chain(LimbName::RightLeg).length(), d.x, d.y * 1.05, 0.0, 0.0, 0.0]);
        let m = balance.instantiate(c, st, &p).unwrap();
        let mut q = st.q.clone();
        m.eval(1.0, &mut q).unwrap();
        let st = state(c, q);
        assert_eq!(st.mode.to_string(), "fsff");
        st
    };
    let (r_full, r_half) = (on_right(&full, &st_full), on_right(&half, &st_half));
    let sole = full.humanoid.limb(LimbName::LeftLeg).sole();
    let narrowest = sole.y * (1.0 + StepSettings::default().gap);
    for (c, st, k) in [(&full, &r_full, 1.0), (&half, &r_half, s)] {
        assert!(bad_param(step.instantiate(c, st, &Param::new(&[0.1 * k, 0.99 * narrowest * k, 0.0]))), "too narrow at {k}");
        assert!(!bad_param(step.instantiate(c, st, &Param::new(&[0.1 * k, 1.01 * narrowest * k, 0.0]))), "wide enough at {k}");
    }
    let m_full = step.instantiate(&full, &r_full, &Param::new(&[0.2, 0.2, 0.1])).unwrap();
    let m_half = step.instantiate(&half, &r_half, &Param::new(&[s * 0.2, s * 0.2, 0.1])).unwrap();
    close(m_half.length(), s * m_full.length(), "step length");
    close(m_half.duration(), m_full.duration(), "step duration");
}
