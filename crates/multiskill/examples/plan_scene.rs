//! Plans a scene file from the command line (a development aid):
//! cargo run --release -p multiskill --example plan_scene -- SCENE.toml [SEEDS]
use std::sync::Arc;

use multiskill::planner::{default_skills, plan, PlannerSettings, StopCondition};
use multiskill::scene::Scene;
use multiskill::skills::{Context, State};
use multiskill::validity::Checker;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene = Arc::new(Scene::load(std::path::Path::new(&args[1])).unwrap_or_else(|e| panic!("{e}")));
    let seeds: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10);
    let placement = scene.humanoid.as_ref().expect("a [humanoid] table");
    let h = Arc::new(placement.model.load().unwrap());
    let q = placement.standing(&h);
    let ctx = Context::new(h.clone(), scene.clone()).unwrap();
    let mode = Checker::new(&h, &scene).mode(&q).unwrap();
    let task = scene.task.clone().expect("a [task]");
    let skills = default_skills(&task);
    let mut times = Vec::new();
    for seed in 0..seeds {
        let settings = PlannerSettings { seed, ..Default::default() };
        let r = plan(&ctx, &skills, &State { q: q.clone(), t: 0.0, mode }, &task, &settings, &StopCondition::none());
        let names: Vec<&str> = r.skills.iter().map(|s| s.skill()).collect();
        println!("seed {seed}: {} {:.1} ms {:?}", r.status.code(), r.stats.time_total.as_secs_f64() * 1e3, names);
        times.push(r.stats.time_total.as_secs_f64() * 1e3);
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!("median {:.1} ms", times[times.len() / 2]);
}
