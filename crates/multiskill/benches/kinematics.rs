//! Per-call cost of the core's kinematics and validity, for `bench/kinematics.py`.
//!
//! Usage: cargo bench -p multiskill --bench kinematics -- MODEL [SCENE.toml]
//!   MODEL: a built-in name, or URDF_PATH:LIMBS_PATH
//! Prints one JSON object: median nanoseconds per call of each operation, over repeated
//! batches, on random configurations within the joint limits near the standing pose.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use multiskill::math::Pose;
use multiskill::scene::Scene;
use multiskill::validity::Checker;
use multiskill::{Humanoid, LimbName};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

/// Median over `reps` batches of the mean time per call, in ns.
fn time_per_call(reps: usize, batch: usize, mut f: impl FnMut(usize)) -> f64 {
    for i in 0..batch {
        f(i); // warm up
    }
    let mut per = Vec::with_capacity(reps);
    for _ in 0..reps {
        let t = Instant::now();
        for i in 0..batch {
            f(i);
        }
        per.push(t.elapsed().as_nanos() as f64 / batch as f64);
    }
    median(per)
}

/// Random configurations: the standing pose with every joint outside the legs moved by up
/// to `spread` of its range (clamped). The legs keep the feet planted, so these are the
/// postures a planner asks about (most are valid), not knots that fail the first test.
pub fn sample_configs(h: &Humanoid, n: usize, spread: f64, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let legs: Vec<usize> = [LimbName::LeftLeg, LimbName::RightLeg].iter().flat_map(|&l| h.limb(l).joints.clone()).collect();
    (0..n)
        .map(|_| {
            let mut q = h.standing.clone();
            for (j, joint) in h.joints.iter().enumerate() {
                if legs.contains(&j) {
                    continue;
                }
                let (lo, hi) = (joint.lower.max(-3.2), joint.upper.min(3.2));
                let v = q[7 + j] + rng.random_range(-1.0..1.0) * spread * (hi - lo);
                q[7 + j] = v.clamp(lo, hi);
            }
            q
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    let model = args.first().map(String::as_str).unwrap_or("human");
    let h = match model.split_once(':') {
        Some((u, l)) => Humanoid::from_files(Path::new(u), Path::new(l)),
        None => Humanoid::builtin(model),
    }
    .unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let configs = sample_configs(&h, 1024, 0.1, 1);
    let mut poses = vec![Pose::IDENTITY; h.bodies.len()];
    let (reps, batch) = (31, 4096);
    let fk_ns = time_per_call(reps, batch, |i| {
        h.fk_into(black_box(&configs[i & 1023]), &mut poses);
        black_box(&poses);
    });
    let fk_com_ns = time_per_call(reps, batch, |i| {
        h.fk_into(black_box(&configs[i & 1023]), &mut poses);
        black_box(h.com(&poses));
    });
    let nframes = h.frames.len();
    let fk_frames_ns = time_per_call(reps, batch, |i| {
        h.fk_into(black_box(&configs[i & 1023]), &mut poses);
        for f in 0..nframes {
            black_box(h.frame_pose(&poses, f));
        }
    });
    let mut out = serde_json::json!({
        "model": h.name,
        "bodies": h.bodies.len(),
        "joints": h.joints.len(),
        "frames": nframes,
        "shapes": h.shapes.len(),
        "fk_ns": fk_ns,
        "fk_all_frames_ns": fk_frames_ns,
        "fk_com_ns": fk_com_ns,
    });
    validity_bench(&h, args.get(1).map(Path::new), &configs, &mut out, reps, batch);
    println!("{out}");
}

/// Full validity (limits, support, balance, floor, self, scene) per call, on configurations
/// near the standing pose placed where the scene puts the humanoid; and the fraction valid.
fn validity_bench(h: &Humanoid, scene: Option<&Path>, configs: &[Vec<f64>], out: &mut serde_json::Value, reps: usize, batch: usize) {
    let scene = match scene {
        Some(p) => Scene::load(p).unwrap_or_else(|e| {
            eprintln!("error: {e}");
            std::process::exit(2)
        }),
        None => Scene::empty(),
    };
    let (x, y, yaw) = scene.humanoid.as_ref().map_or((0.0, 0.0, 0.0), |p| (p.position.x, p.position.y, p.yaw));
    // The same joint values, with the root placed as the scene's standing placement.
    let placed: Vec<Vec<f64>> = configs
        .iter()
        .map(|c| {
            let mut q = h.standing_at(x, y, yaw);
            q[7..].copy_from_slice(&c[7..]);
            q
        })
        .collect();
    let mut checker = Checker::new(h, &scene);
    let n_valid = placed.iter().filter(|q| checker.check(q).is_ok()).count();
    let standing = h.standing_at(x, y, yaw);
    if let Err(r) = checker.check(&standing) {
        eprintln!("note: the standing configuration is invalid here: {r}");
    }
    if let Some(Err(r)) = placed.iter().map(|q| checker.check(q)).find(|r| r.is_err()) {
        eprintln!("note: first invalid sample: {r}");
    }
    let valid_ns = time_per_call(reps, batch, |i| {
        black_box(checker.check(black_box(&placed[i & 1023])).is_ok());
    });
    let standing_ns = time_per_call(reps, batch, |_| {
        black_box(checker.check(black_box(&standing)).is_ok());
    });
    out["scene"] = serde_json::json!(scene.path.as_ref().map(|p| p.display().to_string()));
    out["obstacles"] = serde_json::json!(scene.obstacles.len());
    out["self_pairs"] = serde_json::json!(h.self_collision_pairs.len());
    out["validity_ns"] = serde_json::json!(valid_ns);
    out["validity_standing_ns"] = serde_json::json!(standing_ns);
    out["validity_valid_fraction"] = serde_json::json!(n_valid as f64 / placed.len() as f64);
}
