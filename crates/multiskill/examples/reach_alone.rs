//! The reaching search alone on the benchmark's arm problems (bench/planner.py's OMPL
//! comparison), seeds 0..N: medians of time, search time, post time and collision checks.
//! A development aid: cargo run --release -p multiskill --example reach_alone -- [SEEDS] [REPEAT]
//! Environment: RES=f scales the reach search resolution by f; DETAIL=1 prints, for seed 0,
//! each planned motion's samples at the final and search resolutions and its joint travel;
//! PROF=1 times validation at the final resolution (µs per sample) on seed 0's plan, and
//! with the checks switched on one by one (what each costs).
use std::sync::Arc;

use multiskill::planner::{MultiSkill, Planner, PlannerSettings, Problem, StopCondition};
use multiskill::scene::Scene;
use multiskill::skills::{Context, State};
use multiskill::validity::Checker;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seeds: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(20);
    let repeat: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let complex = Scene::load(root.join("complex_reach.toml")).unwrap();
    let text = std::fs::read_to_string(root.join("book_shelf.toml")).unwrap();
    let moved = text.replace("position = [0.0, 0.0]\nyaw_deg = 0.0", "position = [0.30, 0.0]\nyaw_deg = 0.0");
    assert_ne!(moved, text);
    let book = Scene::parse(&moved, root.join("book_shelf.toml")).unwrap();
    for (name, scene) in [("complex_reach", complex), ("book_shelf_close", book)] {
        let scene = Arc::new(scene);
        let placement = scene.humanoid.as_ref().unwrap();
        let h = Arc::new(placement.model.load().unwrap());
        let q = placement.standing(&h);
        let ctx = Context::new(h.clone(), scene.clone()).unwrap();
        let mode = Checker::new(&h, &scene).mode(&q).unwrap();
        let task = scene.task.clone().unwrap();
        let (mut t, mut ts, mut tp, mut c, mut nodes, mut motions, mut nsk, mut cert) = (vec![], vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
        let mut solved = 0;
        for _ in 0..repeat {
            for seed in 0..seeds {
                let mut settings = PlannerSettings { seed, mobility: false, ..Default::default() };
                if let Ok(r) = std::env::var("RES") {
                    let f: f64 = r.parse().unwrap();
                    settings.reach_resolution.max_travel *= f;
                    settings.reach_resolution.max_joint *= f;
                }
                let problem = Problem::from_task(ctx.clone(), State { q: q.clone(), t: 0.0, mode }, &task);
                let r = MultiSkill::new(settings.clone()).solve(&problem, &StopCondition::none());
                solved += (r.status.code() == "solved") as usize;
                t.push(r.stats.time_total.as_secs_f64() * 1e3);
                ts.push(r.stats.time_manipulation.as_secs_f64() * 1e3);
                tp.push(r.stats.time_post.as_secs_f64() * 1e3);
                c.push(r.stats.collision_checks as f64);
                nodes.push(r.stats.rrt_nodes as f64);
                motions.push(r.stats.motions_tried as f64);
                nsk.push(r.skills.len() as f64);
                // The returned path's samples at the final resolution (its certification's cost).
                let mut ch = Checker::new(&h, &scene);
                cert.push(r.skills.iter().map(|s| multiskill::skills::validate_motion(s.motion.as_ref(), &mut ch, &settings.final_resolution).expect("a returned motion passes the final check").samples).sum::<usize>() as f64);
                if std::env::var("PROF").is_ok() && seed == 0 {
                    let mut ch = Checker::new(&h, &scene);
                    let t = std::time::Instant::now();
                    let mut n = 0;
                    for _ in 0..300 {
                        for s in &r.skills {
                            n += multiskill::skills::validate_motion(s.motion.as_ref(), &mut ch, &settings.final_resolution).unwrap().samples;
                        }
                    }
                    println!("  fine validation: {:.2} µs per sample", t.elapsed().as_secs_f64() * 1e6 / n as f64);
                    // The same samples with the checks switched on one by one: what each costs.
                    let none = multiskill::validity::Options { joint_limits: false, self_collision: false, obstacles: false, floor: false, support: false, balance: false, ..Default::default() };
                    let steps: [(&str, fn(&mut multiskill::validity::Options)); 6] = [
                        ("IK, FK, bookkeeping", |_| {}),
                        ("+ limits", |o| o.joint_limits = true),
                        ("+ support, balance", |o| { o.support = true; o.balance = true }),
                        ("+ floor", |o| o.floor = true),
                        ("+ self-collision", |o| o.self_collision = true),
                        ("+ obstacles", |o| o.obstacles = true),
                    ];
                    let mut o = none;
                    let mut line = String::from("  split (µs per sample):");
                    for (label, f) in steps {
                        f(&mut o);
                        let mut ch = Checker::with_options(&h, &scene, o.clone());
                        let t = std::time::Instant::now();
                        let mut n = 0;
                        for _ in 0..300 {
                            for s in &r.skills {
                                n += multiskill::skills::validate_motion(s.motion.as_ref(), &mut ch, &settings.final_resolution).unwrap().samples;
                            }
                        }
                        line += &format!(" {label} {:.2};", t.elapsed().as_secs_f64() * 1e6 / n as f64);
                    }
                    println!("{line}");
                }
                if std::env::var("DETAIL").is_ok() && seed == 0 {
                    let mut ch = Checker::new(&h, &scene);
                    for s in &r.skills {
                        let t = std::time::Instant::now();
                        let fine = multiskill::skills::validate_motion(s.motion.as_ref(), &mut ch, &settings.final_resolution);
                        let dt = t.elapsed().as_secs_f64() * 1e3;
                        let coarse = multiskill::skills::validate_motion(s.motion.as_ref(), &mut ch, &settings.resolution);
                        let nq = h.nq();
                        let (mut a, mut b) = (vec![0.0; nq], vec![0.0; nq]);
                        let mut tv = vec![0.0f64; nq];
                        s.motion.eval(0.0, &mut a).unwrap();
                        for k in 1..=2000 {
                            s.motion.eval(k as f64 / 2000.0, &mut b).unwrap();
                            for i in 7..nq { tv[i] += (b[i] - a[i] as f64).abs(); }
                            std::mem::swap(&mut a, &mut b);
                        }
                        let big: Vec<String> = (7..nq).filter(|&i| tv[i] > 0.05).map(|i| format!("j{}:{:.0}°", i - 7, tv[i].to_degrees())).collect();
                        println!("    joint travel {}", big.join(" "));
                        println!("  {}: fine {:?} {:.2} ms, coarse {:?}, length {:.3}", s.skill(), fine.map(|c| c.samples), dt, coarse.map(|c| c.samples), s.motion.length());
                    }
                }
            }
        }
        println!(
            "{name:>17}: solved {solved}/{} total {:.2} ms (search {:.2}, post {:.2}) checks {:.0} nodes {:.0} motions {:.0} skills {:.0} final samples {:.0}",
            seeds as usize * repeat, median(t), median(ts), median(tp), median(c), median(nodes), median(motions), median(nsk), median(cert)
        );
    }
}
