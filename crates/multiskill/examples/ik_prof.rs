//! Profiling loop for the 7-DOF arm IK (perf record): `ik_prof [search|intervals|fixed] [n]`.

use multiskill::ik::{BodyIk, IkTarget, OrbitChoice};
use multiskill::model::ROOT_NQ;
use multiskill::{Humanoid, LimbName};
use rand::{Rng, SeedableRng};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map(String::as_str).unwrap_or("fixed");
    let reps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(200);
    let h = Humanoid::builtin("human").unwrap();
    let ik = BodyIk::new(&h).unwrap();
    let limb = LimbName::RightArm;
    let l = h.limb(limb);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let targets: Vec<(IkTarget, f64)> = (0..1000)
        .map(|_| loop {
            let mut q = h.standing.clone();
            for &j in &l.joints {
                let jt = &h.joints[j];
                q[ROOT_NQ + j] = rng.random_range(jt.lower.max(-std::f64::consts::PI)..=jt.upper.min(std::f64::consts::PI));
            }
            if l.balls.iter().all(|b| multiskill::limits::check_ball(&h, b, &q).is_ok()) {
                break (IkTarget::Pose(h.limb_target(&h.fk(&q), limb)), ik.orbit_angle(limb, &q).unwrap());
            }
        })
        .collect();
    let mut q = h.standing.clone();
    let mut ok = 0;
    let t0 = std::time::Instant::now();
    for _ in 0..reps {
        for (t, psi) in &targets {
            q.copy_from_slice(&h.standing);
            let orbit = match mode {
                "search" => OrbitChoice::Search { preferred: 0.0, step: 0.05 },
                "intervals" => OrbitChoice::Intervals { preferred: 0.0 },
                _ => OrbitChoice::Fixed(*psi),
            };
            ok += ik.solve(&h, limb, std::hint::black_box(t), orbit, &mut q).is_ok() as usize;
        }
    }
    let n = reps * targets.len();
    println!("{mode}: {ok}/{n} ok, mean {:.1} ns", t0.elapsed().as_nanos() as f64 / n as f64);
}
