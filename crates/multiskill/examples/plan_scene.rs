//! Plans a scene file from the command line (a development aid):
//! cargo run --release -p multiskill --example plan_scene -- SCENE.toml [SEEDS] [k1=N] [k2=N] [w_g=X] [w_skill=X] [mobility=0]
use std::sync::Arc;

use multiskill::planner::{MultiSkill, Planner, PlannerSettings, Problem, StopCondition};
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
    let mut times = Vec::new();
    let mut expansions = Vec::new();
    let mut checks = Vec::new();
    for seed in 0..seeds {
        let mut settings = PlannerSettings { seed, ..Default::default() };
        for kv in args.iter().skip(3) {
            match kv.split_once('=') {
                Some(("k1", v)) => settings.k1 = v.parse().expect("k1=N"),
                Some(("k2", v)) => settings.k2 = v.parse().expect("k2=N"),
                Some(("w_g", v)) => settings.w_g = v.parse().expect("w_g=X"),
                Some(("w_skill", v)) => settings.w_skill = v.parse().expect("w_skill=X"),
                Some(("mobility", v)) => settings.mobility = v != "0",
                _ => panic!("unknown setting {kv} (k1=N, k2=N, w_g=X, w_skill=X, mobility=0|1)"),
            }
        }
        let problem = Problem::from_task(ctx.clone(), State { q: q.clone(), t: 0.0, mode }, &task);
                let r = MultiSkill::new(settings.clone()).solve(&problem, &StopCondition::none());
        let names: Vec<&str> = r.skills.iter().map(|s| s.skill()).collect();
        let st = &r.stats;
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        println!(
            "seed {seed}: {} {:.1} ms {:?} | {} expansions ({} mobility, {} manipulation), {} RRT nodes, {} states, {} re-check failures; mobility {:.1} ms, manipulation {:.1} ms, post {:.1} ms",
            r.status.code(),
            ms(st.time_total),
            names,
            st.expansions,
            st.mobility_expansions,
            st.manipulation_expansions,
            st.rrt_nodes,
            st.tree_states,
            st.recheck_failures,
            ms(st.time_mobility),
            ms(st.time_manipulation),
            ms(st.time_post)
        );
        times.push(r.stats.time_total.as_secs_f64() * 1e3);
        expansions.push(r.stats.expansions);
        checks.push(r.stats.collision_checks);
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    expansions.sort();
    checks.sort();
    // Counts do not depend on the machine's load: compare search changes by them.
    println!("median {:.1} ms, {} expansions, {} collision checks", times[times.len() / 2], expansions[expansions.len() / 2], checks[checks.len() / 2]);
}
