//! The batch entry points (what the bindings' array calls run) agree with one call per item.

use multiskill::ik::{BodyIk, IkTarget, OrbitChoice};
use multiskill::model::LimbName;
use multiskill::skills::{sample_motion, sample_params, Balance, Context, Goal, Skill, State};
use multiskill::Humanoid;
use rand::SeedableRng;

fn human() -> Humanoid {
    Humanoid::builtin("human").unwrap()
}

/// Configurations near standing: every joint moved a little.
fn configs(h: &Humanoid, n: usize) -> Vec<f64> {
    let mut qs = Vec::new();
    for k in 0..n {
        let mut q = h.standing.clone();
        for (i, v) in q.iter_mut().enumerate().skip(7) {
            *v += 0.05 * ((k * 31 + i * 7) % 11) as f64 / 11.0;
        }
        qs.extend(q);
    }
    qs
}

#[test]
fn frame_poses_and_coms_in_batch_are_those_of_one_configuration_at_a_time() {
    let h = human();
    let qs = configs(&h, 5);
    let frames = [h.frame("right_hand").unwrap(), h.frame("left_foot").unwrap()];
    let (mut poses, mut coms) = (Vec::new(), Vec::new());
    h.frame_poses_batch(&qs, &frames, &mut poses);
    h.com_batch(&qs, &mut coms);
    assert_eq!(poses.len(), 10);
    for (k, q) in qs.chunks_exact(h.nq()).enumerate() {
        let fk = h.fk(q);
        for (j, &f) in frames.iter().enumerate() {
            assert_eq!(poses[2 * k + j], h.frame_pose(&fk, f));
        }
        assert_eq!(coms[k], h.com(&fk));
    }
}

#[test]
fn ik_in_batch_is_one_solve_per_target_from_the_same_seed() {
    let h = human();
    let ik = BodyIk::new(&h).unwrap();
    let qs = configs(&h, 4);
    let targets: Vec<IkTarget> = qs.chunks_exact(h.nq()).map(|q| IkTarget::Pose(h.limb_target(&h.fk(q), LimbName::RightArm))).collect();
    let orbit = OrbitChoice::Intervals { preferred: 0.0 };
    let mut joints = Vec::new();
    let results = ik.solve_batch(&h, LimbName::RightArm, &targets, orbit, &h.standing, &mut joints);
    let n = h.limb(LimbName::RightArm).joints.len();
    assert_eq!(joints.len(), 4 * n);
    for (k, t) in targets.iter().enumerate() {
        let mut q = h.standing.clone();
        let one = ik.solve(&h, LimbName::RightArm, t, orbit, &mut q);
        assert_eq!(one.is_ok(), results[k].is_ok());
        let mine: Vec<f64> = h.limb(LimbName::RightArm).joints.iter().map(|&j| q[7 + j]).collect();
        assert_eq!(&joints[k * n..(k + 1) * n], &mine[..]);
    }
}

#[test]
fn sampled_parameters_and_motion_samples_are_the_single_calls() {
    let h = std::sync::Arc::new(human());
    let scene = std::sync::Arc::new(multiskill::scene::Scene::parse("name = \"empty\"", "inline.toml").unwrap());
    let ctx = Context::new(h.clone(), scene).unwrap();
    let start = State { q: h.standing.clone(), t: 0.0, mode: "ssff".parse().unwrap() };
    let goal = Goal::position(multiskill::math::DVec3::new(0.6, -0.2, 1.0), None);
    let skill = Balance::new(Default::default());
    let mut a = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut b = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let batch = sample_params(&skill, &ctx, &start, &goal, 6, &mut a);
    let single: Vec<_> = (0..6).map(|_| skill.sample(&ctx, &start, &goal, &mut b)).collect();
    assert_eq!(batch, single);
    let m = batch.iter().find_map(|p| skill.instantiate(&ctx, &start, p).ok()).expect("a balance motion");
    let qs = sample_motion(m.as_ref(), 5).unwrap();
    let mut q = vec![0.0; h.nq()];
    for (k, row) in qs.chunks_exact(h.nq()).enumerate() {
        m.eval(k as f64 / 4.0, &mut q).unwrap();
        assert_eq!(row, &q[..]);
    }
}
