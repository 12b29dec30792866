//! Probes the walk skill on scene files (a development aid): per seed, the sampled goal
//! stance, the footstep plan, and the walk motion's instantiation and validation.
//! cargo run --release -p multiskill --example walk_probe -- SCENE.toml... [seeds=N]
use std::sync::Arc;

use multiskill::scene::Scene;
use multiskill::skills::{validate_motion, Context, Goal, Resolution, Skill, State, Walk, WalkSettings, StepSettings};
use multiskill::validity::Checker;
use rand::SeedableRng;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seeds: u64 = args.iter().find_map(|a| a.strip_prefix("seeds=")).and_then(|s| s.parse().ok()).unwrap_or(5);
    for path in args.iter().filter(|a| !a.contains('=')) {
        let scene = Arc::new(Scene::load(std::path::Path::new(path)).unwrap_or_else(|e| panic!("{e}")));
        let placement = scene.humanoid.as_ref().expect("a [humanoid] table");
        let h = Arc::new(placement.model.load().unwrap());
        let q = placement.standing(&h);
        let ctx = Context::new(h.clone(), scene.clone()).unwrap();
        let mode = Checker::new(&h, &scene).mode(&q).unwrap();
        let goal = Goal::from_task(scene.task.as_ref().expect("a [task]"));
        let budget: usize = args.iter().find_map(|a| a.strip_prefix("budget=")).and_then(|s| s.parse().ok()).unwrap_or(WalkSettings::default().max_expansions);
        let state = State { q: q.clone(), t: 0.0, mode };
        println!("== {path}");
        for seed in 0..seeds {
            // A walk per seed: its give-up count is per floor.
            let max_drop: f64 = args.iter().find_map(|a| a.strip_prefix("drop=")).and_then(|s| s.parse().ok()).unwrap_or(WalkSettings::default().max_drop);
            let walk = Walk::new(WalkSettings { max_expansions: budget, max_drop, ..Default::default() }, StepSettings::default());
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let t0 = std::time::Instant::now();
            let p = walk.sample(&ctx, &state, &goal, &mut rng);
            let fs = walk.footsteps(&ctx, &state, p.as_slice());
            let steps = fs.as_ref().map(|f| (f.steps.len(), f.expansions, f.epsilon)).map_err(|e| e.to_string());
            let m = walk.instantiate(&ctx, &state, &p);
            let t1 = t0.elapsed().as_secs_f64() * 1e3;
            match m {
                Err(e) => println!("seed {seed}: stance {:?} steps {:?}: instantiate failed: {e:?} ({t1:.1} ms)", p.as_slice(), steps),
                Ok(m) => {
                    let mut checker = Checker::new(&h, &scene);
                    let r = validate_motion(m.as_ref(), &mut checker, &Resolution::default());
                    let t2 = t0.elapsed().as_secs_f64() * 1e3;
                    println!("seed {seed}: stance {:?} steps {:?} duration {:.1}s: {:?} ({t1:.1} ms, {t2:.1} ms)", p.as_slice(), steps, m.duration(), r.map(|c| c.samples));
                }
            }
        }
    }
}
