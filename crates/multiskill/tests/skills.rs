//! Skills: one contract suite run over every skill, and the paper's observable claims
//! (Fig. 5 straight reach with a bell-shaped speed, Fig. 6 balance mode switches, §2.2 steps
//! that land exactly while the support foot holds, §2.3 legs opening when the root goes down).

use std::sync::Arc;

use multiskill::math::DVec3;
use multiskill::model::{LimbName, ROOT_NQ};
use multiskill::scene::Scene;
use multiskill::skills::{
    validate_motion, Balance, BalanceSettings, Context, Goal, Param, Reach, ReachSettings, Resolution, Skill, SkillFailure, State, Step,
    StepSettings,
};
use multiskill::validity::{Checker, Mode};
use multiskill::Humanoid;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn ctx(model: &str) -> Context {
    Context::new(Arc::new(Humanoid::builtin(model).unwrap()), Arc::new(Scene::empty())).unwrap()
}

fn state(ctx: &Context, q: Vec<f64>) -> State {
    let mode = Checker::new(&ctx.humanoid, &ctx.scene).mode(&q).unwrap();
    State { q, t: 0.0, mode }
}

fn frame_pos(h: &Humanoid, q: &[f64], frame: &str) -> DVec3 {
    h.frame_pose(&h.fk(q), h.frame(frame).unwrap()).translation
}

/// The balance parameter that puts the pelvis over one foot.
fn over_foot(ctx: &Context, q: &[f64], leg: LimbName) -> Param {
    let h = &*ctx.humanoid;
    let poses = h.fk(q);
    let foot = h.frame_pose(&poses, h.limb(leg).end_frame).translation;
    let root = poses[0].translation;
    let d = foot - root;
    // Lower the pelvis a little: over a foot the legs lean, and straight legs would be short.
    let leg = ctx.ik.chain(leg).spherical_summary().unwrap().1;
    Param::new(&[-0.05 * leg, d.x, d.y * 1.05, 0.0, 0.0, 0.0])
}

/// A state standing on the right foot with the left free (`fsff`), reached by balance.
fn on_right_foot(ctx: &Context) -> State {
    let s0 = state(ctx, ctx.humanoid.standing.clone());
    let m = Balance::new(BalanceSettings::default()).instantiate(ctx, &s0, &over_foot(ctx, &s0.q, LimbName::RightLeg)).unwrap();
    let mut q = vec![0.0; ctx.humanoid.nq()];
    m.eval(1.0, &mut q).unwrap();
    let st = state(ctx, q);
    assert_eq!(st.mode.to_string(), "fsff");
    st
}

fn skills() -> Vec<Box<dyn Skill>> {
    vec![
        Box::new(Reach::new(LimbName::RightArm, ReachSettings::default())),
        Box::new(Reach::new(LimbName::LeftArm, ReachSettings::default())),
        Box::new(Step::new(None, StepSettings::default())),
        Box::new(Balance::new(BalanceSettings::default())),
    ]
}

/// Runs every contract check on one skill in one state.
fn contract(ctx: &Context, skill: &dyn Skill, st: &State, goal: &Goal) {
    let name = skill.name();
    assert!(skill.applicable(ctx, st), "{name} should apply in mode {}", st.mode);
    // Determinism: the same seed gives the same samples.
    let draw = |seed| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..20).map(|_| skill.sample(ctx, st, goal, &mut rng)).collect::<Vec<_>>()
    };
    assert_eq!(draw(9), draw(9), "{name}: sampling is not deterministic");
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut made = 0;
    let mut n_valid_checked = 0;
    let nq = ctx.humanoid.nq();
    let (mut q, mut q2) = (vec![0.0; nq], vec![0.0; nq]);
    for _ in 0..200 {
        let p = skill.sample(ctx, st, goal, &mut rng);
        let Ok(m) = skill.instantiate(ctx, st, &p) else { continue };
        made += 1;
        // eval(0) is the start, exactly.
        m.eval(0.0, &mut q).unwrap();
        assert_eq!(q, st.q, "{name}: eval(0) differs from the start");
        assert_eq!(m.start(), &st.q[..]);
        assert!(m.duration() > 0.0 && m.length() >= 0.0);
        // Valid motions (validation bounds the change between samples) are continuous at any
        // finer sampling too; invalid ones may jump (e.g. through a shoulder singularity).
        let mut checker = Checker::new(&ctx.humanoid, &ctx.scene);
        let valid = validate_motion(m.as_ref(), &mut checker, &Resolution::default()).is_ok();
        // Determinism of evaluation, and continuity: bounded change per Δs.
        let ds = 1e-3;
        let mut prev = q.clone();
        let mut ok = true;
        for k in 1..=1000 {
            let s = k as f64 * ds;
            if m.eval(s, &mut q).is_err() {
                ok = false;
                break;
            }
            m.eval(s, &mut q2).unwrap();
            assert_eq!(q, q2, "{name}: eval({s}) is not deterministic");
            let jump = q.iter().zip(&prev).skip(ROOT_NQ).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            let root_jump = (0..3).map(|i| (q[i] - prev[i]).abs()).fold(0.0, f64::max);
            if valid {
                assert!(jump < 0.1 && root_jump < 0.01, "{name}: jump of {jump} rad / {root_jump} m at s = {s}");
                n_valid_checked += 1;
            }
            prev.copy_from_slice(&q);
        }
        let _ = ok;
    }
    assert!(made >= 10, "{name}: only {made} of 200 sampled parameters gave a motion");
    assert!(n_valid_checked > 0, "{name}: no sampled motion was valid");
    // Parameters out of range are refused with a reason.
    let bad = Param::new(&vec![1e9; skill.param_space().params.len()]);
    match skill.instantiate(ctx, st, &bad) {
        Err(SkillFailure::BadParam(m)) => assert!(!m.is_empty()),
        Err(other) => panic!("{name}: out-of-range parameter gave {other}"),
        Ok(_) => panic!("{name}: out-of-range parameter accepted"),
    }
}

#[test]
fn every_skill_passes_the_contract() {
    for model in ["human", "hoap3"] {
        let ctx = ctx(model);
        let standing = state(&ctx, ctx.humanoid.standing.clone());
        let single = on_right_foot(&ctx);
        let goal = Goal::position(frame_pos(&ctx.humanoid, &standing.q, "right_hand") + DVec3::new(0.4, 0.0, 0.3), Some(LimbName::RightArm));
        for skill in skills() {
            let st = if skill.applicable(&ctx, &standing) { &standing } else { &single };
            contract(&ctx, skill.as_ref(), st, &goal);
        }
    }
}

#[test]
fn applicability_is_honoured() {
    let ctx = ctx("human");
    let standing = state(&ctx, ctx.humanoid.standing.clone());
    let step = Step::new(None, StepSettings::default());
    assert!(!step.applicable(&ctx, &standing), "no free foot when standing on both");
    match step.instantiate(&ctx, &standing, &Param::new(&[0.1, 0.25, 0.0])) {
        Err(SkillFailure::NotApplicable(m)) => assert!(m.contains("ssff"), "{m}"),
        other => panic!("{:?}", other.err()),
    }
    let single = on_right_foot(&ctx);
    assert!(step.applicable(&ctx, &single));
    assert!(!Step::new(Some(LimbName::RightLeg), StepSettings::default()).applicable(&ctx, &single), "the right foot supports");
    // Reach refuses a target out of the arm's range.
    let reach = Reach::new(LimbName::RightArm, ReachSettings::default());
    let far = Reach::position_param(DVec3::new(3.0, 0.0, 1.0), None);
    assert!(matches!(reach.instantiate(&ctx, &standing, &far), Err(SkillFailure::NotApplicable(_))));
}

#[test]
fn reach_moves_the_hand_on_a_straight_line_with_a_bell_shaped_speed() {
    for model in ["human", "hoap3"] {
        let ctx = ctx(model);
        let h = &*ctx.humanoid;
        let st = state(&ctx, h.standing.clone());
        let p0 = frame_pos(h, &st.q, "right_hand");
        let scale = if model == "human" { 1.0 } else { 0.35 };
        let target = p0 + DVec3::new(0.3, -0.05, 0.35) * scale;
        let m = Reach::new(LimbName::RightArm, ReachSettings::default()).instantiate(&ctx, &st, &Reach::position_param(target, None)).unwrap();
        let n = 400;
        let mut q = vec![0.0; h.nq()];
        let mut pts = Vec::new();
        for k in 0..=n {
            m.eval(k as f64 / n as f64, &mut q).unwrap();
            pts.push(frame_pos(h, &q, "right_hand"));
        }
        let (a, b) = (pts[0], pts[n]);
        assert!((b - target).length() < 1e-9, "{model}: the hand ends {} m from the target", (b - target).length());
        let dir = (b - a).normalize();
        let dev = pts.iter().map(|p| ((*p - a) - dir * dir.dot(*p - a)).length()).fold(0.0, f64::max);
        assert!(dev <= 1e-3, "{model}: hand path deviates {dev} m from a straight line");
        // Speed along the path: zero at both ends, one peak.
        let speed: Vec<f64> = pts.windows(2).map(|w| (w[1] - w[0]).length() * n as f64).collect();
        let peak = speed.iter().cloned().fold(0.0, f64::max);
        assert!(speed[0] < 0.01 * peak && speed[n - 1] < 0.01 * peak, "{model}: speed at the ends");
        let imax = speed.iter().position(|&v| v == peak).unwrap();
        assert!(speed[..imax].windows(2).all(|w| w[1] >= w[0] - 1e-9) && speed[imax..].windows(2).all(|w| w[1] <= w[0] + 1e-9), "{model}: speed not single-peaked");
        assert!((imax as f64 / n as f64 - 0.5).abs() < 0.02, "{model}: peak not in the middle");
        // The motion is valid in the empty scene.
        let mut checker = Checker::new(h, &ctx.scene);
        validate_motion(m.as_ref(), &mut checker, &Resolution::default()).unwrap_or_else(|f| panic!("{model}: {f}"));
    }
}

#[test]
fn step_lands_exactly_and_the_support_foot_holds() {
    for model in ["human", "hoap3"] {
        let ctx = ctx(model);
        let h = &*ctx.humanoid;
        let st = on_right_foot(&ctx);
        let support0 = h.frame_pose(&h.fk(&st.q), h.frame("right_foot").unwrap());
        let sole = h.limb(LimbName::LeftLeg).sole_size.unwrap();
        let (dx, dy, dyaw) = (0.25 * sole.x, sole.y + 0.03, 0.05);
        let m = Step::new(None, StepSettings::default()).instantiate(&ctx, &st, &Param::new(&[dx, dy, dyaw])).unwrap();
        let mut q = vec![0.0; h.nq()];
        let mut worst: f64 = 0.0;
        let mut peak_lift: f64 = 0.0;
        for k in 0..=200 {
            m.eval(k as f64 / 200.0, &mut q).unwrap();
            let poses = h.fk(&q);
            let sp = h.frame_pose(&poses, h.frame("right_foot").unwrap());
            worst = worst.max((sp.translation - support0.translation).length());
            worst = worst.max(multiskill::math::rotation_angle_between(sp.rotation, support0.rotation) * 0.1);
            peak_lift = peak_lift.max(h.frame_pose(&poses, h.frame("left_foot").unwrap()).translation.z);
        }
        assert!(worst <= 1e-4, "{model}: the support foot moved {worst} m");
        assert!(peak_lift > 0.01, "{model}: the foot did not lift ({peak_lift} m)");
        // Landed exactly on the placement: in the support sole's frame, (dx, dy, dyaw).
        let landed = support0.inverse() * h.frame_pose(&h.fk(&q), h.frame("left_foot").unwrap());
        assert!((landed.translation - DVec3::new(dx, dy, 0.0)).length() < 1e-9, "{model}: landed at {:?}", landed.translation);
        let fwd = landed.rotation * DVec3::X;
        assert!((fwd.y.atan2(fwd.x) - dyaw).abs() < 1e-9);
        let mut checker = Checker::new(h, &ctx.scene);
        validate_motion(m.as_ref(), &mut checker, &Resolution::default()).unwrap_or_else(|f| panic!("{model}: {f}"));
    }
}

#[test]
fn the_step_foot_rises_before_it_moves_and_comes_down_in_place() {
    // Placements over the whole step region (a grid of forward, sideways and turn): every
    // step the skill makes keeps its sole's centre from travelling along the floor while it is
    // lower than a tenth of the lift (the least it rises before it moves); a toe pitch about
    // the toe tip moves it by a fraction of a millimetre there.
    for model in ["human", "hoap3"] {
        let ctx = ctx(model);
        let h = &*ctx.humanoid;
        let st = on_right_foot(&ctx);
        let step = Step::new(None, StepSettings::default());
        let region = step.region(&ctx);
        let lift = step.settings.lift * ctx.ik.chain(LimbName::LeftLeg).length();
        let foot = h.frame("left_foot").unwrap();
        let (mut tried, mut made) = (0, 0);
        let mut q = vec![0.0; h.nq()];
        for i in 0..5 {
            for j in 0..3 {
                for dyaw in [-0.2, 0.0, 0.2] {
                    let dx = -0.8 * region.backward + (0.8 * region.backward + 0.9 * region.forward) * i as f64 / 4.0;
                    let dy = region.min_width + (region.max_width - region.min_width) * (0.1 + 0.4 * j as f64);
                    tried += 1;
                    let Ok(m) = step.instantiate(&ctx, &st, &Param::new(&[dx, dy, dyaw])) else { continue };
                    // A step whose leg IK fails between the skill's own samples fails the
                    // planner's validation: not a step made.
                    if (0..=400).any(|k| m.eval(k as f64 / 400.0, &mut q).is_err()) {
                        continue;
                    }
                    made += 1;
                    let mut low_travel: f64 = 0.0;
                    let mut prev: Option<DVec3> = None;
                    for k in 0..=400 {
                        m.eval(k as f64 / 400.0, &mut q).unwrap();
                        let p = h.frame_pose(&h.fk(&q), foot).translation;
                        if let Some(a) = prev {
                            if a.z < 0.1 * lift && p.z < 0.1 * lift {
                                low_travel += (p - a).truncate().length();
                            }
                        }
                        prev = Some(p);
                    }
                    assert!(low_travel <= 0.01 * lift, "{model}: step {dx:.3} {dy:.3} {dyaw}: {low_travel} m along the floor below a tenth of the lift");
                }
            }
        }
        // Not every placement is within the leg's reach from this stance (on one foot, the
        // pelvis a little lowered: the human makes 19 of the 45, hoap3 10): enough that the
        // statement above is not empty.
        assert!(5 * made >= tried, "{model}: {made} of {tried} placements made a step");
    }
}

#[test]
fn a_weight_shift_onto_one_foot_straightens_a_bent_trunk() {
    // From a trunk bent forward by 0.4 rad, the balance samples that free a foot (to step:
    // a step starts only upright, `StepSettings::max_lean`) bring the trunk back towards
    // upright, as far as one motion's range turns it (`min_pitch`). Before the weight shift
    // straightened the trunk, it bent it further (0 of them straightened it).
    for model in ["human", "hoap3"] {
        let ctx = ctx(model);
        let h = &*ctx.humanoid;
        let bal = Balance::new(BalanceSettings::default());
        let standing = state(&ctx, h.standing.clone());
        let bend = bal.instantiate(&ctx, &standing, &Param::new(&[-0.02 * ctx.ik.chain(LimbName::LeftLeg).length(), 0.0, 0.0, 0.0, 0.4, 0.0])).unwrap();
        let mut q = vec![0.0; h.nq()];
        bend.eval(1.0, &mut q).unwrap();
        let bent = state(&ctx, q.clone());
        let lean0 = multiskill::skills::trunk_lean(h, &bent.q);
        assert!(lean0 > 0.35, "{model}: bent by {lean0} rad");
        // A goal far ahead, out of any balance motion's reach: no aimed samples.
        let goal = Goal::position(frame_pos(h, &bent.q, "right_hand") + DVec3::new(5.0, 0.0, 0.0), Some(LimbName::RightArm));
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mut freeing, mut straighter) = (0, 0);
        for _ in 0..300 {
            let Ok(m) = bal.instantiate(&ctx, &bent, &bal.sample(&ctx, &bent, &goal, &mut rng)) else { continue };
            if m.end_mode().supporting_feet() == [true, true] {
                continue;
            }
            freeing += 1;
            m.eval(1.0, &mut q).unwrap();
            straighter += (multiskill::skills::trunk_lean(h, &q) < lean0 - 0.1) as usize;
        }
        assert!(freeing >= 30, "{model}: {freeing} of 300 samples free a foot");
        assert!(2 * straighter >= freeing, "{model}: {straighter} of {freeing} weight shifts onto one foot straighten the trunk");
    }
}

#[test]
fn balance_keeps_the_feet_and_switches_support_modes() {
    for model in ["human", "hoap3"] {
        let ctx = ctx(model);
        let h = &*ctx.humanoid;
        let bal = Balance::new(BalanceSettings::default());
        let standing = state(&ctx, h.standing.clone());
        assert_eq!(standing.mode, Mode::STANDING);
        // ssff → fsff (Fig. 6 top): over the right foot.
        let m = bal.instantiate(&ctx, &standing, &over_foot(&ctx, &standing.q, LimbName::RightLeg)).unwrap();
        assert_eq!((m.start_mode().to_string(), m.end_mode().to_string()), ("ssff".into(), "fsff".into()), "{model}");
        let feet0 = [frame_pos(h, &standing.q, "left_foot"), frame_pos(h, &standing.q, "right_foot")];
        let mut q = vec![0.0; h.nq()];
        let mut worst: f64 = 0.0;
        for k in 0..=100 {
            m.eval(k as f64 / 100.0, &mut q).unwrap();
            worst = worst.max((frame_pos(h, &q, "left_foot") - feet0[0]).length()).max((frame_pos(h, &q, "right_foot") - feet0[1]).length());
        }
        assert!(worst <= 1e-4, "{model}: a foot moved {worst} m");
        let mut checker = Checker::new(h, &ctx.scene);
        validate_motion(m.as_ref(), &mut checker, &Resolution::default()).unwrap_or_else(|f| panic!("{model}: {f}"));
        // sfff → fsff (Fig. 6 bottom): from over the left foot to over the right.
        let on_left = bal.instantiate(&ctx, &standing, &over_foot(&ctx, &standing.q, LimbName::LeftLeg)).unwrap();
        on_left.eval(1.0, &mut q).unwrap();
        let left = state(&ctx, q.clone());
        assert_eq!(left.mode.to_string(), "sfff", "{model}");
        let m2 = bal.instantiate(&ctx, &left, &over_foot(&ctx, &left.q, LimbName::RightLeg)).unwrap();
        assert_eq!(m2.end_mode().to_string(), "fsff", "{model}");
        validate_motion(m2.as_ref(), &mut checker, &Resolution::default()).unwrap_or_else(|f| panic!("{model}: {f}"));
    }
}

#[test]
fn balance_samples_bring_a_shoulder_within_reach_of_a_target_just_beyond_it() {
    // A target low in front, beyond the standing right arm's reach (by a fifth of it): a bend
    // brings it well within reach, and the sampler aims half of its samples at that (the
    // rest shift the weight, or lean towards it by random amounts). Measured with seed 7:
    // 104 (human) and 120 (hoap3) motions end with the shoulder within 90 % of the reach;
    // without the aimed samples, 37 for the human.
    for model in ["human", "hoap3"] {
        let ctx = ctx(model);
        let h = &*ctx.humanoid;
        let st = state(&ctx, h.standing.clone());
        let reach = Reach::new(LimbName::RightArm, ReachSettings::default());
        let chain = ctx.ik.chain(LimbName::RightArm);
        let shoulder_and_reach = |q: &[f64]| chain.shoulder_in_world(&h.frame_pose_of(q, h.limb(LimbName::RightArm).base_frame)).unwrap();
        let arm = shoulder_and_reach(&st.q).1;
        let shoulder = |q: &[f64]| shoulder_and_reach(q).0;
        let s0 = shoulder(&st.q);
        let dir = DVec3::new(1.0, 0.0, -1.0).normalize();
        let goal = Goal::position(s0 + dir * (1.2 * arm), Some(LimbName::RightArm));
        assert!(!reach.instantiate(&ctx, &st, &Reach::position_param(goal.target, None)).is_ok(), "{model}: in reach already");
        let bal = Balance::new(BalanceSettings::default());
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut produced, mut within) = (0, 0);
        let mut q = vec![0.0; h.nq()];
        for _ in 0..300 {
            let Ok(m) = bal.instantiate(&ctx, &st, &bal.sample(&ctx, &st, &goal, &mut rng)) else { continue };
            produced += 1;
            m.eval(1.0, &mut q).unwrap();
            if (shoulder(&q) - goal.target).length() <= 0.9 * arm {
                within += 1;
            }
        }
        assert!(produced >= 200, "{model}: {produced} of 300 samples produced a motion");
        assert!(within >= 70, "{model}: {within} of {produced} motions bring the shoulder within 90 % of the reach");
    }
}

#[test]
fn lowering_and_bending_keep_the_feet_and_choose_the_knee_orbit_within_limits() {
    // From the standing pose (feet parallel) the feasible knee orbit stays centred on ψ = 0
    // as the root goes down: the legs open only when the feet turn out (next test). What must
    // hold here: lowering and bending motions keep the feet and stay within limits.
    let ctx = ctx("human");
    let h = &*ctx.humanoid;
    let standing = state(&ctx, h.standing.clone());
    let bal = Balance::new(BalanceSettings::default());
    let feet0 = [frame_pos(h, &standing.q, "left_foot"), frame_pos(h, &standing.q, "right_foot")];
    let mut deepest = 0.0;
    for dz in [-0.02, -0.05, -0.08, -0.11, -0.14, -0.17, -0.2] {
        let Ok(m) = bal.instantiate(&ctx, &standing, &Param::new(&[dz, 0.0, 0.0, 0.0, 0.25, 0.0])) else { continue };
        let mut checker = Checker::new(h, &ctx.scene);
        validate_motion(m.as_ref(), &mut checker, &Resolution::default()).unwrap_or_else(|f| panic!("dz {dz}: {f}"));
        let mut q = vec![0.0; h.nq()];
        m.eval(1.0, &mut q).unwrap();
        let moved = (frame_pos(h, &q, "left_foot") - feet0[0]).length().max((frame_pos(h, &q, "right_foot") - feet0[1]).length());
        assert!(moved < 1e-9, "dz {dz}: feet moved {moved} m");
        assert!(multiskill::limits::check_limits(h, &q).is_ok());
        deepest = dz;
    }
    assert!(deepest <= -0.11, "the human cannot lower its pelvis 11 cm with a forward bend (deepest {deepest})");
}

/// The standing human with both feet turned out by `deg` about their soles (as people
/// stand), by leg IK; the pelvis as before.
fn toe_out(ctx: &Context, deg: f64) -> Vec<f64> {
    use multiskill::ik::{IkTarget, OrbitChoice};
    let h = &*ctx.humanoid;
    let mut q = h.standing.clone();
    for (leg, side) in [(LimbName::LeftLeg, 1.0), (LimbName::RightLeg, -1.0)] {
        let target = h.limb_target(&h.fk(&q), leg) * multiskill::math::Pose::from_rotation(multiskill::math::DQuat::from_rotation_z(side * deg.to_radians()));
        ctx.ik.solve(h, leg, &IkTarget::Pose(target), OrbitChoice::Intervals { preferred: 0.0 }, &mut q).unwrap();
    }
    q
}

#[test]
fn lowering_the_root_opens_the_legs_when_the_feet_turn_out() {
    // §2.3: "the automatic opening of the legs (for avoiding ankle joint limits) when the root
    // joint is lowered". With the feet turned out, the knee flexes best over the toes: as the
    // pelvis goes down the ankle cone forbids the knee straight ahead (ψ = 0), and the orbit
    // angle nearest the previous one that the limits allow moves outward (ψ > 0 is outward on
    // both sides). With parallel feet the feasible set stays centred on ψ = 0: no opening.
    use multiskill::ik::{IkTarget, OrbitChoice};
    let ctx = ctx("human");
    let h = &*ctx.humanoid;
    let bal = Balance::new(BalanceSettings::default());
    let legs = [LimbName::LeftLeg, LimbName::RightLeg];
    for (deg, opens) in [(20.0, true), (0.0, false)] {
        let start = state(&ctx, toe_out(&ctx, deg));
        let feet0 = [frame_pos(h, &start.q, "left_foot"), frame_pos(h, &start.q, "right_foot")];
        let mut last = [0.0f64; 2];
        for dz in [-0.04, -0.08, -0.12, -0.15] {
            // Straight down, the hips a little back (the knees go forward).
            let m = bal.instantiate(&ctx, &start, &Param::new(&[dz, -0.05, 0.0, 0.0, 0.0, 0.0])).unwrap_or_else(|f| panic!("{deg}° dz {dz}: {f}"));
            let mut checker = Checker::new(h, &ctx.scene);
            validate_motion(m.as_ref(), &mut checker, &Resolution::default()).unwrap_or_else(|f| panic!("{deg}° dz {dz}: {f}"));
            let mut q = vec![0.0; h.nq()];
            m.eval(1.0, &mut q).unwrap();
            let moved = (frame_pos(h, &q, "left_foot") - feet0[0]).length().max((frame_pos(h, &q, "right_foot") - feet0[1]).length());
            assert!(moved < 1e-9, "{deg}° dz {dz}: feet moved {moved} m");
            for (k, &leg) in legs.iter().enumerate() {
                let psi = ctx.ik.orbit_angle(leg, &q).unwrap();
                assert!(psi >= last[k] - 1e-6, "{deg}° dz {dz} {leg:?}: ψ went back from {} to {psi}", last[k]);
                last[k] = psi;
                if !opens {
                    assert!(psi.abs() < 1e-6, "{deg}° dz {dz} {leg:?}: ψ = {psi} with parallel feet");
                }
            }
        }
        if opens {
            for (k, &leg) in legs.iter().enumerate() {
                assert!(last[k] > 0.15, "{deg}°: the {leg:?} knee opened only to ψ = {}", last[k]);
            }
            // The knees (the shank bodies' origins) end well apart, more than at the start.
            let knees = |q: &[f64]| {
                let p = h.fk(q);
                let b = |name| p[h.bodies.iter().position(|b| b.name == name).unwrap()].translation;
                (b("l_shank") - b("r_shank")).truncate().length()
            };
            // And it is the ankle's limit that forbids the knee straight ahead down there.
            let m = bal.instantiate(&ctx, &start, &Param::new(&[-0.15, -0.05, 0.0, 0.0, 0.0, 0.0])).unwrap();
            let mut q = vec![0.0; h.nq()];
            m.eval(1.0, &mut q).unwrap();
            assert!(knees(&q) > knees(&start.q) + 0.05, "knees {} m apart, {} at the start", knees(&q), knees(&start.q));
            for leg in legs {
                let target = h.limb_target(&h.fk(&q), leg);
                let mut q2 = q.clone();
                assert!(ctx.ik.solve(h, leg, &IkTarget::Pose(target), OrbitChoice::Fixed(0.0), &mut q2).is_err(), "{leg:?}: ψ = 0 is feasible");
            }
        }
    }
}

#[test]
fn target_param_makes_the_parameter_that_reaches_a_target() {
    // Callers holding a target (the bindings, a task memory) get parameters from the skill,
    // never from its layout: the reach's parameter from a position or a pose reaches it.
    let ctx = ctx("human");
    let h = &*ctx.humanoid;
    let st = state(&ctx, h.standing.clone());
    let reach = Reach::new(LimbName::RightArm, ReachSettings::default());
    let target = frame_pos(h, &st.q, "right_hand") + DVec3::new(0.25, -0.05, 0.3);
    let palm = h.frame("right_hand").unwrap();
    let mut q = vec![0.0; h.nq()];
    let p = reach.target_param(target, None, None).unwrap();
    reach.instantiate(&ctx, &st, &p).unwrap().eval(1.0, &mut q).unwrap();
    assert!((h.frame_pose_of(&q, palm).translation - target).length() < 1e-6);
    // A pose: the hand's standing orientation at the target.
    let rot = h.frame_pose_of(&st.q, palm).rotation;
    let p = reach.target_param(target, Some(rot), Some(0.3)).unwrap();
    assert_eq!(p.len(), 7);
    if let Ok(m) = reach.instantiate(&ctx, &st, &p) {
        m.eval(1.0, &mut q).unwrap();
        let end = h.frame_pose_of(&q, palm);
        assert!((end.translation - target).length() < 1e-6 && end.rotation.angle_between(rot) < 1e-6);
    }
    assert!(matches!(reach.target_param(DVec3::new(f64::NAN, 0.0, 1.0), None, None), Err(SkillFailure::BadParam(_))));
    // Skills without an effector target say so, by name.
    for skill in [&Balance::new(BalanceSettings::default()) as &dyn Skill, &Step::new(None, StepSettings::default())] {
        match skill.target_param(target, None, None) {
            Err(SkillFailure::BadParam(m)) => assert!(m.contains(skill.name()), "{m}"),
            other => panic!("{:?}", other.map(|p| p.to_vec())),
        }
    }
    // The bindings convert types only: no parameter layout in their code.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../multiskill-py/src");
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        for word in ["position_param", "pose_param"] {
            assert!(!text.contains(word), "{}: builds a reach parameter from its layout ({word})", path.display());
        }
    }
}

#[test]
fn balance_does_not_aim_a_shoulder_that_has_the_target_in_reach_and_aims_only_where_the_legs_hold() {
    // Beyond reach (1.2 reaches, low in front): the aimed samples are ones the legs can hold,
    // so the skill refuses almost none of the samples (before: 77 of 300 for the human, 38
    // for hoap3, whose hips stop deep bends). Within reach already (half a reach): no sample
    // is aimed, and aiming there made near-copies of the start, the least bend that lands
    // the shoulder nearest an aimed distance (before: 57 of 300 for the human). hoap3 makes
    // such copies whatever the aim (about 64): its small soles hold the centre of mass back,
    // undoing most of a random lean, so it is not counted there.
    for model in ["human", "hoap3"] {
        let ctx = ctx(model);
        let h = &*ctx.humanoid;
        let st = state(&ctx, h.standing.clone());
        let chain = ctx.ik.chain(LimbName::RightArm);
        let shoulder_and_reach = |q: &[f64]| chain.shoulder_in_world(&h.frame_pose_of(q, h.limb(LimbName::RightArm).base_frame)).unwrap();
        let (s0, arm) = shoulder_and_reach(&st.q);
        let dir = DVec3::new(1.0, 0.0, -1.0).normalize();
        let bal = Balance::new(BalanceSettings::default());
        let count = |at: f64| {
            let goal = Goal::position(s0 + dir * (at * arm), Some(LimbName::RightArm));
            let mut rng = ChaCha8Rng::seed_from_u64(11);
            let (mut refused, mut copies) = (0, 0);
            let mut q = vec![0.0; h.nq()];
            for _ in 0..300 {
                let Ok(m) = bal.instantiate(&ctx, &st, &bal.sample(&ctx, &st, &goal, &mut rng)) else {
                    refused += 1;
                    continue;
                };
                m.eval(1.0, &mut q).unwrap();
                if m.end_mode().to_string() == "ssff" && (shoulder_and_reach(&q).0 - s0).length() < 0.05 * arm {
                    copies += 1;
                }
            }
            (refused, copies)
        };
        let (refused, _) = count(1.2);
        assert!(refused <= 5, "{model}: {refused} of 300 samples refused");
        if model == "human" {
            let (_, copies) = count(0.5);
            assert!(copies <= 25, "{model}: {copies} of 300 samples end where they started, on both feet");
        }
    }
}

/// The walk's steps land with the leg's orbit (the knee's swivel about the hip-ankle axis)
/// back at the standing posture's, where a walk's steps one after another otherwise let it
/// drift with the turns (the planner's own step keeps the orbit the leg has: a motion from
/// where it is). A swing leg turned 0.25 rad off its standing orbit: the walk's step
/// (`instantiate_swing`) lands at the standing orbit, the planner's near the drifted one.
#[test]
fn the_walks_steps_land_at_the_standing_orbit_and_the_planners_keep_the_legs_own() {
    let ctx = ctx("human");
    let h = &*ctx.humanoid;
    let st = on_right_foot(&ctx);
    let leg = LimbName::LeftLeg;
    let standing = ctx.ik.orbit_angle(leg, &h.standing).expect("the human's leg has an orbit");
    // The same foot pose, the knee turned by 0.25 rad.
    let mut q = st.q.clone();
    let limb = h.limb(leg);
    let poses = h.fk(&q);
    let target = h.frame_pose(&poses, limb.base_frame).inverse() * h.frame_pose(&poses, limb.end_frame);
    ctx.ik.solve(h, leg, &multiskill::ik::IkTarget::Pose(target), multiskill::ik::OrbitChoice::Fixed(standing + 0.25), &mut q).unwrap();
    let drifted = state(&ctx, q);
    assert!((ctx.ik.orbit_angle(leg, &drifted.q).unwrap() - standing - 0.25).abs() < 1e-6);
    let sole = h.limb(leg).sole_size.unwrap();
    let v = Param::new(&[0.25 * sole.x, sole.y + 0.03, 0.0]);
    let step = Step::new(None, StepSettings::default());
    let swing = multiskill::skills::Swing { toe_pitch: 0.0, rise: 0.25, height: 1.0 };
    let walks = step.instantiate_swing(&ctx, &drifted, &v, swing).unwrap();
    let plans = step.instantiate(&ctx, &drifted, &v).unwrap();
    let end = |m: &dyn multiskill::skills::Motion| ctx.ik.orbit_angle(leg, &m.base().end).unwrap();
    assert!((end(walks.as_ref()) - standing).abs() < 0.05, "walk's step landed at orbit {} (standing {standing})", end(walks.as_ref()));
    assert!((end(plans.as_ref()) - standing).abs() > 0.15, "planner's step landed at orbit {} (standing {standing})", end(plans.as_ref()));
}
