//! IK property tests: targets made by FK of random valid limb configurations are solved with
//! FK∘IK error ≤ 1e-9 m / 1e-9 rad, every answer within the limits validity checks, on the
//! built-in models and on real robots (Romeo, JVRC-1) loaded from their PyPI packages.

mod common;

use multiskill::ik::{feasible_orbit_intervals, BodyIk, IkFailure, IkTarget, OrbitChoice};
use multiskill::limits::{check_ball, check_limits};
use multiskill::math::{rotation_angle_between, Pose};
use multiskill::model::{IkKind, LimbName, ROOT_NQ};
use multiskill::Humanoid;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const TOL: f64 = 1e-9;

fn cases() -> usize {
    std::env::var("MULTISKILL_IK_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(if cfg!(debug_assertions) { 400 } else { 10_000 })
}

/// A random configuration of one limb, uniform within its hinge ranges and accepted by its
/// ball limits; the rest of the body at the standing pose.
fn random_limb_config(h: &Humanoid, limb: LimbName, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let l = h.limb(limb);
    loop {
        let mut q = h.standing.clone();
        for &j in &l.joints {
            let jt = &h.joints[j];
            let (lo, hi) = (jt.lower.max(-std::f64::consts::PI), jt.upper.min(std::f64::consts::PI));
            q[ROOT_NQ + j] = rng.random_range(lo..=hi);
        }
        if l.balls.iter().all(|b| check_ball(h, b, &q).is_ok()) {
            return q;
        }
    }
}

fn target_of(h: &Humanoid, q: &[f64], limb: LimbName) -> Pose {
    h.limb_target(&h.fk(q), limb)
}

fn pose_error(a: &Pose, b: &Pose) -> (f64, f64) {
    ((a.translation - b.translation).length(), rotation_angle_between(a.rotation, b.rotation))
}

#[derive(Default, Debug)]
struct Tally {
    cases: usize,
    solved: usize,
    search_solved: usize,
    both_feasible_disagree: usize,
    worst_p: f64,
    worst_r: f64,
}

/// Full-pose round trips for one limb; returns the tally (asserting the hard properties).
fn round_trips(h: &Humanoid, ik: &BodyIk, limb: LimbName, n: usize, seed: u64) -> Tally {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let chain = ik.chain(limb);
    let mut t = Tally::default();
    for _ in 0..n {
        let q_true = random_limb_config(h, limb, &mut rng);
        let target = target_of(h, &q_true, limb);
        // Seed: another random configuration, so the solver cannot lean on the answer.
        let seed_q = random_limb_config(h, limb, &mut rng);
        t.cases += 1;
        let mut q = seed_q.clone();
        let res = match chain.kind {
            IkKind::Arm7 | IkKind::Leg7 => ik.solve(h, limb, &IkTarget::Pose(target), OrbitChoice::Intervals { preferred: 0.0 }, &mut q),
            _ => ik.solve(h, limb, &IkTarget::Pose(target), OrbitChoice::Search { preferred: 0.0, step: 0.05 }, &mut q),
        };
        let res_psi = res.as_ref().ok().and_then(|s| s.psi);
        if let Ok(_sol) = res {
            let (ep, er) = pose_error(&target_of(h, &q, limb), &target);
            t.worst_p = t.worst_p.max(ep);
            t.worst_r = t.worst_r.max(er);
            if ep <= TOL && er <= TOL {
                t.solved += 1;
            }
            assert!(check_limits(h, &q).is_ok(), "{limb:?}: IK answer breaks a limit: {:?}", check_limits(h, &q));
        }
        if matches!(chain.kind, IkKind::Arm7 | IkKind::Leg7) {
            let mut qi = seed_q.clone();
            let intervals = feasible_orbit_intervals(ik, h, limb, &IkTarget::Pose(target), &mut qi).expect("reachable");
            let mut qs = seed_q.clone();
            match ik.solve(h, limb, &IkTarget::Pose(target), OrbitChoice::Search { preferred: 0.0, step: 0.05 }, &mut qs) {
                Ok(sol) => {
                    t.search_solved += 1;
                    let psi = sol.psi.unwrap();
                    let inside = intervals.iter().any(|iv| psi >= iv.lo - 1e-9 && psi <= iv.hi + 1e-9);
                    assert!(inside, "{limb:?}: the search found ψ = {psi} outside the intervals {intervals:?}");
                    // The interval strategy finds a ψ too, and none farther from the preferred 0.
                    let pi = res_psi.unwrap_or_else(|| panic!("{limb:?}: the search found ψ = {psi}, the intervals none"));
                    assert!(pi.abs() <= psi.abs() + 1e-9, "{limb:?}: intervals' ψ = {pi} farther than the search's {psi}");
                    assert!(check_limits(h, &qs).is_ok());
                    let (ep, er) = pose_error(&target_of(h, &qs, limb), &target);
                    assert!(ep <= TOL && er <= TOL, "search answer off by {ep} m, {er} rad");
                }
                Err(_) => {
                    if !intervals.is_empty() {
                        t.both_feasible_disagree += 1;
                    }
                }
            }
        }
    }
    t
}

fn check_model(h: &Humanoid, seed: u64) {
    let ik = BodyIk::new(h).unwrap();
    let n = cases();
    for limb in LimbName::ALL {
        let kind = ik.chain(limb).kind;
        if kind == IkKind::Numeric {
            continue;
        }
        let t = round_trips(h, &ik, limb, n, seed + limb as u64);
        println!("{} {:?} {:?}: {t:?}", h.name, limb, kind);
        let rate = t.solved as f64 / t.cases as f64;
        assert!(rate >= 0.999, "{} {limb:?}: solved {}/{} within 1e-9 (worst {:.2e} m, {:.2e} rad)", h.name, t.solved, t.cases, t.worst_p, t.worst_r);
        if matches!(kind, IkKind::Arm7 | IkKind::Leg7) {
            // The search only tries a lattice of ψ; where the feasible set is narrower than its
            // step it can miss. It must agree on almost every case.
            let agree = 1.0 - t.both_feasible_disagree as f64 / t.cases as f64;
            assert!(agree >= 0.99, "{} {limb:?}: search and intervals disagree in {} of {}", h.name, t.both_feasible_disagree, t.cases);
        }
    }
}

#[test]
fn human_round_trips() {
    check_model(&Humanoid::builtin("human").unwrap(), 100);
}

#[test]
fn hoap3_round_trips() {
    check_model(&Humanoid::builtin("hoap3").unwrap(), 200);
}

#[test]
fn romeo_round_trips() {
    if let Some(h) = common::robot("romeo") {
        check_model(&h, 300);
    }
}

#[test]
fn jvrc1_round_trips() {
    if let Some(h) = common::robot("jvrc1") {
        check_model(&h, 400);
    }
}

#[test]
fn targets_beyond_reach_are_out_of_reach() {
    for name in ["human", "hoap3"] {
        let h = Humanoid::builtin(name).unwrap();
        let ik = BodyIk::new(&h).unwrap();
        for limb in LimbName::ALL {
            let mut q = h.standing.clone();
            let t0 = target_of(&h, &q, limb);
            // Twice as far from the base as the standing end effector, and then some.
            let far = Pose::from_parts(t0.translation * 3.0 + t0.translation.normalize() * 0.5, t0.rotation);
            let r = ik.solve(&h, limb, &IkTarget::Pose(far), OrbitChoice::Search { preferred: 0.0, step: 0.05 }, &mut q);
            match r {
                Err(IkFailure::OutOfReach { by }) => assert!(by > 0.0, "{name} {limb:?}: by = {by}"),
                other => panic!("{name} {limb:?}: expected out of reach, got {other:?}"),
            }
            assert_eq!(q, h.standing, "a failed solve leaves q as it was");
        }
    }
}

#[test]
fn aim_reaches_the_closest_point() {
    let h = Humanoid::builtin("human").unwrap();
    let ik = BodyIk::new(&h).unwrap();
    let mut q = h.standing.clone();
    let t0 = target_of(&h, &q, LimbName::RightArm);
    let far = t0.translation * 4.0;
    let sol = ik.solve(&h, LimbName::RightArm, &IkTarget::Aim(far), OrbitChoice::Search { preferred: 0.0, step: 0.05 }, &mut q).unwrap();
    assert!(sol.shortfall > 0.1, "shortfall {}", sol.shortfall);
    let reached = target_of(&h, &q, LimbName::RightArm).translation;
    assert!(((reached - far).length() - sol.shortfall).abs() < 1e-6);
}

#[test]
fn position_targets_keep_the_wrist() {
    let h = Humanoid::builtin("human").unwrap();
    let ik = BodyIk::new(&h).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut ok = 0;
    let n = 300;
    for _ in 0..n {
        let q_true = random_limb_config(&h, LimbName::LeftArm, &mut rng);
        let p = target_of(&h, &q_true, LimbName::LeftArm).translation;
        let mut q = h.standing.clone();
        if ik.solve(&h, LimbName::LeftArm, &IkTarget::Position(p), OrbitChoice::Intervals { preferred: 0.0 }, &mut q).is_ok() {
            let e = (target_of(&h, &q, LimbName::LeftArm).translation - p).length();
            assert!(e <= TOL, "position error {e}");
            let l = h.limb(LimbName::LeftArm);
            for &j in &l.joints[4..] {
                assert_eq!(q[ROOT_NQ + j], h.standing[ROOT_NQ + j], "wrist joint moved");
            }
            ok += 1;
        }
    }
    assert!(ok as f64 >= 0.9 * n as f64, "only {ok}/{n} position targets solved with the standing wrist");
}

#[test]
fn positive_orbit_moves_the_elbow_outward() {
    let h = Humanoid::builtin("human").unwrap();
    let ik = BodyIk::new(&h).unwrap();
    for (limb, outward_y) in [(LimbName::RightArm, -1.0), (LimbName::LeftArm, 1.0)] {
        // A target in front at chest height.
        let q0 = h.standing.clone();
        let poses0 = h.fk(&q0);
        let base = h.frame_pose(&poses0, h.limb(limb).base_frame);
        let hand = h.frame_pose(&poses0, h.limb(limb).end_frame);
        // Forward and up from the hanging hand: the elbow is bent, the orbit well defined.
        let p_world = hand.translation + multiskill::math::DVec3::new(0.2, 0.0, 0.25);
        let p = base.inverse().transform_point(p_world);
        let elbow_y = |psi: f64| {
            let mut q = q0.clone();
            ik.solve(&h, limb, &IkTarget::Position(p), OrbitChoice::Fixed(psi), &mut q).unwrap();
            let poses = h.fk(&q);
            let elbow_body = h.limb(limb).joints[3] + 1;
            poses[elbow_body].translation.y
        };
        assert!((elbow_y(0.4) - elbow_y(0.0)) * outward_y > 0.0, "{limb:?}: +ψ moves the elbow inward");
    }
}
