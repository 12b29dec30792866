//! Cost of each skill's instantiate and instantiate + validate, for `bench/skills.py`.
//!
//! Usage: cargo bench -p multiskill --bench skills -- MODEL
//! Prints one JSON object per skill: medians in µs over sampled parameters (the skill's own
//! sampler, fixed seed), and the fractions that produced a motion and that were valid.

use std::sync::Arc;
use std::time::Instant;

use multiskill::math::DVec3;
use multiskill::model::LimbName;
use multiskill::scene::Scene;
use multiskill::skills::{validate_motion, Balance, BalanceSettings, Context, Goal, Motion, Param, Reach, ReachSettings, Resolution, Skill, State, Step, StepSettings};
use multiskill::validity::Checker;
use multiskill::Humanoid;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn state(ctx: &Context, q: Vec<f64>) -> State {
    let mode = Checker::new(&ctx.humanoid, &ctx.scene).mode(&q).unwrap();
    State { q, t: 0.0, mode }
}

fn main() {
    let model = std::env::args().skip(1).find(|a| a != "--bench").unwrap_or_else(|| "human".into());
    let h = Arc::new(Humanoid::builtin(&model).expect("a built-in model"));
    let ctx = Context::new(h.clone(), Arc::new(Scene::empty())).unwrap();
    let standing = state(&ctx, h.standing.clone());
    // On the right foot (left free), for the step skill.
    let poses = h.fk(&standing.q);
    let d = h.frame_pose(&poses, h.limb(LimbName::RightLeg).end_frame).translation - poses[0].translation;
    let leg = ctx.ik.chain(LimbName::RightLeg).spherical_summary().unwrap().1;
    let shift = Balance::new(BalanceSettings::default())
        .instantiate(&ctx, &standing, &Param::new(&[-0.05 * leg, d.x, d.y * 1.05, 0.0, 0.0, 0.0]))
        .unwrap();
    let mut q1 = vec![0.0; h.nq()];
    shift.eval(1.0, &mut q1).unwrap();
    let single = state(&ctx, q1);
    let hand = h.frame_pose(&poses, h.frame("right_hand").unwrap()).translation;
    let goal = Goal::position(hand + DVec3::new(0.5, 0.0, 0.3) * leg / 0.86, Some(LimbName::RightArm));
    let cases: Vec<(Box<dyn Skill>, &State)> = vec![
        (Box::new(Reach::new(LimbName::RightArm, ReachSettings::default())), &standing),
        (Box::new(Balance::new(BalanceSettings::default())), &standing),
        (Box::new(Step::new(None, StepSettings::default())), &single),
    ];
    let res = Resolution::default();
    for (skill, st) in cases {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let params: Vec<Param> = (0..300).map(|_| skill.sample(&ctx, st, &goal, &mut rng)).collect();
        let (mut inst, mut both, mut samples) = (Vec::new(), Vec::new(), Vec::new());
        let (mut produced, mut valid) = (0usize, 0usize);
        let mut checker = Checker::new(&h, &ctx.scene);
        for round in 0..3 {
            for p in &params {
                let t = Instant::now();
                let m = skill.instantiate(&ctx, st, p);
                let t_inst = t.elapsed().as_secs_f64() * 1e6;
                let Ok(m) = m else { continue };
                let v = validate_motion(m.as_ref() as &dyn Motion, &mut checker, &res);
                let t_both = t.elapsed().as_secs_f64() * 1e6;
                if round == 2 {
                    inst.push(t_inst);
                    both.push(t_both);
                    produced += 1;
                    if let Ok(c) = v {
                        valid += 1;
                        samples.push(c.samples as f64);
                    }
                }
            }
        }
        let out = serde_json::json!({
            "model": model,
            "skill": skill.name(),
            "start_mode": st.mode.to_string(),
            "params": params.len(),
            "produced_fraction": produced as f64 / params.len() as f64,
            "valid_fraction": valid as f64 / params.len() as f64,
            "instantiate_us": median(inst),
            "instantiate_validate_us": median(both),
            "samples_checked": median(samples),
        });
        println!("{out}");
    }
}
