//! Per-solve cost and success rate of the limb IK, for `bench/ik.py`.
//!
//! Usage: cargo bench -p multiskill --bench ik -- [--quick] [--n N] [--seed S] [--passes P]
//!          [--site-packages DIR] [--targets-out FILE]
//!
//! Targets are made by FK of random valid limb configurations (uniform in the hinge ranges,
//! accepted by the ball limits; the rest of the body standing), from a fixed seed. Every
//! solve starts from the standing pose. Prints one JSON object per case (one line each):
//! median ns per solve over the targets (each target timed over a few repetitions, the
//! fastest of P passes over all targets), success
//! rate (an answer counts when FK of it is within 1e-9 m / 1e-9 rad of the target and within
//! every limit), and for the numerical solver the iterations used.
//!
//! With `--targets-out`, writes the targets of the cases the peer (placo) also solves: for
//! each, the URDF, the limb's joint names, its end LINK (the URDF link the end frame sits
//! on) and per target that link's world pose with the body standing, so a solver that knows
//! nothing of our limb maps can be given the same problems.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

use multiskill::ik::{BodyIk, IkTarget, OrbitChoice};
use multiskill::limits::{check_ball, check_limits};
use multiskill::math::{pose_to_rows, rotation_angle_between, Pose};
use multiskill::model::limbs::read_limb_map;
use multiskill::model::{IkKind, ROOT_NQ};
use multiskill::{Humanoid, LimbName};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

/// FK∘IK agreement an answer must reach to count as a success.
const TOL: f64 = 1e-9;

struct Args {
    n: usize,
    passes: usize,
    seed: u64,
    site_packages: Option<PathBuf>,
    targets_out: Option<PathBuf>,
}

fn parse_args() -> Args {
    let mut a = Args { n: 5000, passes: 1, seed: 1, site_packages: None, targets_out: None };
    let mut it = std::env::args().skip(1).filter(|a| a != "--bench");
    let mut quick = false;
    let mut n = None;
    while let Some(arg) = it.next() {
        let mut val = |name: &str| it.next().unwrap_or_else(|| die(&format!("{name} needs a value")));
        match arg.as_str() {
            "--quick" => quick = true,
            "--n" => n = Some(val("--n").parse().unwrap_or_else(|_| die("--n: not a number"))),
            "--seed" => a.seed = val("--seed").parse().unwrap_or_else(|_| die("--seed: not a number")),
            "--passes" => a.passes = val("--passes").parse::<usize>().unwrap_or_else(|_| die("--passes: not a number")).max(1),
            "--site-packages" => a.site_packages = Some(PathBuf::from(val("--site-packages"))),
            "--targets-out" => a.targets_out = Some(PathBuf::from(val("--targets-out"))),
            other => die(&format!("unknown argument {other}")),
        }
    }
    a.n = n.unwrap_or(if quick { 500 } else { 5000 });
    a
}

fn die(msg: &str) -> ! {
    eprintln!("error: {msg}");
    std::process::exit(2)
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A random configuration of one limb, uniform within its hinge ranges (clamped to ±π) and
/// accepted by its ball limits; the rest of the body at the standing pose.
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

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[((v.len() - 1) as f64 * p).round() as usize]
}

/// A loaded model and where it came from (for the peer).
struct Model {
    h: Humanoid,
    ik: BodyIk,
    urdf: PathBuf,
    limbs: PathBuf,
}

fn load(urdf: PathBuf, limbs: PathBuf) -> Model {
    let h = Humanoid::from_files(&urdf, &limbs).unwrap_or_else(|e| die(&e.to_string()));
    let ik = BodyIk::new(&h).unwrap_or_else(|e| die(&e.to_string()));
    Model { h, ik, urdf, limbs }
}

/// One target: the generating configuration, the target in the limb's base frame, and its
/// orbit angle (7-DOF limbs).
struct Target {
    q_true: Vec<f64>,
    pose: Pose,
    psi_true: Option<f64>,
}

fn make_targets(m: &Model, limb: LimbName, n: usize, seed: u64) -> Vec<Target> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let q_true = random_limb_config(&m.h, limb, &mut rng);
            let pose = m.h.limb_target(&m.h.fk(&q_true), limb);
            let psi_true = m.ik.orbit_angle(limb, &q_true);
            Target { q_true, pose, psi_true }
        })
        .collect()
}

#[derive(Clone, Copy)]
enum Strategy {
    /// `Search`, `Intervals` or `Fixed`, the same for every target.
    Orbit(OrbitChoice),
    /// `Fixed(ψ of the generating configuration)`: the closed form alone, on a ψ known to be
    /// feasible.
    FixedTrue,
}

impl Strategy {
    fn label(self) -> String {
        match self {
            Strategy::Orbit(OrbitChoice::Search { preferred, step }) => format!("search(psi0={preferred}, step={step})"),
            Strategy::Orbit(OrbitChoice::Intervals { preferred }) => format!("intervals(psi0={preferred})"),
            Strategy::Orbit(OrbitChoice::Fixed(psi)) => format!("fixed(psi={psi})"),
            Strategy::FixedTrue => "fixed(psi=true psi)".into(),
        }
    }
    fn choice(self, t: &Target) -> OrbitChoice {
        match self {
            Strategy::Orbit(c) => c,
            Strategy::FixedTrue => OrbitChoice::Fixed(t.psi_true.unwrap_or(0.0)),
        }
    }
}

/// Times and checks one strategy on one limb's targets; returns the case's JSON record, the
/// per-target success flags and the per-target times (ns).
fn run_case(m: &Model, limb: LimbName, targets: &[Target], strategy: Strategy, case: &str, passes: usize) -> (Value, Vec<bool>, Vec<f64>) {
    let h = &m.h;
    let chain = m.ik.chain(limb);
    let joints: Vec<usize> = h.limb(limb).joints.iter().map(|&j| ROOT_NQ + j).collect();
    let kind = chain.kind;
    // Repetitions per target: enough that the timer's own cost (~25 ns) is amortised.
    let reps = if kind == IkKind::Numeric { 2 } else { 16 };
    let mut q = h.standing.clone();
    let solve = |q: &mut Vec<f64>, t: &Target| {
        for &i in &joints {
            q[i] = h.standing[i]; // every solve starts from the standing pose
        }
        m.ik.solve(h, limb, black_box(&IkTarget::Pose(t.pose)), strategy.choice(t), q)
    };
    for t in targets.iter().take(200) {
        let _ = black_box(solve(&mut q, t)); // warm up
    }
    // Pass after pass over all targets, each target's time the fastest of its passes (as the
    // peer's): a burst of load on a shared machine then spoils one pass of a few targets.
    let mut ns = vec![f64::INFINITY; targets.len()];
    for _ in 0..passes {
        for (t, best) in targets.iter().zip(&mut ns) {
            let start = Instant::now();
            for _ in 0..reps {
                let _ = black_box(solve(&mut q, t));
            }
            *best = best.min(start.elapsed().as_nanos() as f64 / reps as f64);
        }
    }
    // Verification, untimed.
    let mut ok = Vec::with_capacity(targets.len());
    let mut ns_ok = Vec::new();
    let mut iterations = Vec::new();
    let mut tries = Vec::new();
    let mut worst = (0.0f64, 0.0f64);
    let mut failures: std::collections::BTreeMap<String, usize> = Default::default();
    for (i, t) in targets.iter().enumerate() {
        if let (Strategy::Orbit(OrbitChoice::Search { preferred, step }), IkKind::Arm7 | IkKind::Leg7) = (strategy, kind) {
            tries.push(search_tries(m, limb, t, preferred, step));
        }
        let res = solve(&mut q, t);
        let good = match res {
            Ok(sol) => {
                let reached = h.limb_target(&h.fk(&q), limb);
                let ep = (reached.translation - t.pose.translation).length();
                let er = rotation_angle_between(reached.rotation, t.pose.rotation);
                worst = (worst.0.max(ep), worst.1.max(er));
                let within = ep <= TOL && er <= TOL && check_limits(h, &q).is_ok();
                if within {
                    iterations.push(sol.iterations as f64);
                } else {
                    *failures.entry("inexact or outside limits".into()).or_default() += 1;
                }
                within
            }
            Err(e) => {
                let key = format!("{e}");
                let key = key.split(|c: char| c == '{' || c == '(' || c.is_ascii_digit()).next().unwrap_or("").trim().to_string();
                *failures.entry(key).or_default() += 1;
                false
            }
        };
        if good {
            ns_ok.push(ns[i]);
        }
        ok.push(good);
    }
    let n_ok = ok.iter().filter(|&&b| b).count();
    let mut rec = json!({
        "case": case,
        "model": h.name,
        "limb": limb.as_str(),
        "ik": kind.as_str(),
        "dof": chain.dof(),
        "strategy": if kind == IkKind::Numeric { "numeric (LM, 12 restarts)".to_string() } else { strategy.label() },
        "targets": targets.len(),
        "reps_per_target": reps,
        "passes": passes,
        "success": n_ok,
        "success_rate": n_ok as f64 / targets.len() as f64,
        "median_ns": median(&mut ns.clone()),
        "p90_ns": percentile(&mut ns.clone(), 0.9),
        "mean_ns": ns.iter().sum::<f64>() / ns.len() as f64,
        "median_ns_success": median(&mut ns_ok.clone()),
        "worst_error_m": worst.0,
        "worst_error_rad": worst.1,
        "failures": failures,
        "tolerance": TOL,
        "source_dir": env!("CARGO_MANIFEST_DIR"),
    });
    if !tries.is_empty() {
        // How many ψ the search evaluated.
        rec["median_orbit_tries"] = json!(median(&mut tries.clone()));
        rec["mean_orbit_tries"] = json!(tries.iter().sum::<f64>() / tries.len() as f64);
    }
    if kind == IkKind::Numeric {
        rec["median_iterations"] = json!(median(&mut iterations.clone()));
        rec["mean_iterations"] = json!(iterations.iter().sum::<f64>() / iterations.len().max(1) as f64);
        rec["max_iterations"] = json!(iterations.iter().cloned().fold(0.0, f64::max));
    }
    (rec, ok, ns)
}

/// The number of ψ the search evaluates on target `t`: its schedule replayed with one
/// fixed-ψ solve (from the standing pose, as the timed solves) per ψ it asks about.
fn search_tries(m: &Model, limb: LimbName, t: &Target, preferred: f64, step: f64) -> f64 {
    let mut q = m.h.standing.clone();
    let mut n = 0;
    multiskill::ik::search_orbit(preferred, step, &mut |psi, _| {
        n += 1;
        q.copy_from_slice(&m.h.standing);
        m.ik.solve(&m.h, limb, &IkTarget::Pose(t.pose), OrbitChoice::Fixed(psi), &mut q).is_ok()
    });
    n as f64
}

/// The peer's view of one case: the model, the limb and, per target, the world pose of the
/// limb's end link.
fn peer_case(m: &Model, limb: LimbName, targets: &[Target], ours: &serde_json::Map<String, Value>, case: &str) -> Value {
    let h = &m.h;
    let map = read_limb_map(&m.limbs).unwrap_or_else(|e| die(&e.to_string()));
    let entry = match limb {
        LimbName::LeftArm => &map.limbs.left_arm,
        LimbName::RightArm => &map.limbs.right_arm,
        LimbName::LeftLeg => &map.limbs.left_leg,
        LimbName::RightLeg => &map.limbs.right_leg,
    };
    let link = h.frame(&entry.end).unwrap_or_else(|| die(&format!("no frame {}", entry.end)));
    let l = h.limb(limb);
    let standing_joints: serde_json::Map<String, Value> =
        h.joints.iter().enumerate().map(|(j, jt)| (jt.name.clone(), json!(h.standing[ROOT_NQ + j]))).collect();
    let poses: Vec<Value> = targets
        .iter()
        .map(|t| {
            let fk = h.fk(&t.q_true);
            json!(pose_to_rows(&h.frame_pose(&fk, link)))
        })
        .collect();
    let q_true: Vec<Vec<f64>> = targets.iter().map(|t| l.joints.iter().map(|&j| t.q_true[ROOT_NQ + j]).collect()).collect();
    let t_link_end = h.frames[link].placement.inv_mul(&h.frames[l.end_frame].placement);
    json!({
        "case": case,
        "model": h.name,
        "urdf": m.urdf.canonicalize().unwrap_or(m.urdf.clone()).display().to_string(),
        "limbs": m.limbs.canonicalize().unwrap_or(m.limbs.clone()).display().to_string(),
        "limb": limb.as_str(),
        "joints": l.joints.iter().map(|&j| h.joints[j].name.clone()).collect::<Vec<_>>(),
        "end_link": entry.end,
        "T_link_end": pose_to_rows(&t_link_end),
        "root_xyz_quat_xyzw": &h.standing[..ROOT_NQ],
        "standing_joints": standing_joints,
        "T_world_link": poses,
        "q_true": q_true,
        "ours": ours,
    })
}

fn main() {
    let args = parse_args();
    let root = repo_root();
    let models_dir = root.join("python/multiskill/models");
    let robot = |name: &str, rel: &str| -> Option<Model> {
        let sp = args.site_packages.as_ref()?;
        let urdf = sp.join(rel);
        if !urdf.is_file() {
            eprintln!("note: {name} not found at {} (skipped)", urdf.display());
            return None;
        }
        Some(load(urdf, models_dir.join(format!("{name}.limbs.toml"))))
    };
    let human = load(models_dir.join("human.urdf"), models_dir.join("human.limbs.toml"));
    let hoap3 = load(models_dir.join("hoap3.urdf"), models_dir.join("hoap3.limbs.toml"));
    let romeo = robot("romeo", "cmeel.prefix/share/example-robot-data/robots/romeo_description/urdf/romeo.urdf");
    let talos = robot("talos", "cmeel.prefix/share/example-robot-data/robots/talos_data/robots/talos_reduced.urdf");

    let search = Strategy::Orbit(OrbitChoice::Search { preferred: 0.0, step: 0.05 });
    let intervals = Strategy::Orbit(OrbitChoice::Intervals { preferred: 0.0 });
    let fixed0 = Strategy::Orbit(OrbitChoice::Fixed(0.0));
    let n = args.n;
    let mut peer = Vec::new();
    let emit = |rec: Value| println!("{rec}");

    // Analytic 7-DOF arms: every ψ strategy; the peer solves the same targets.
    let mut arms7: Vec<(&Model, &str)> = vec![(&human, "human")];
    if let Some(r) = romeo.as_ref() {
        arms7.push((r, "romeo"));
    }
    for (m, name) in arms7 {
        let targets = make_targets(m, LimbName::RightArm, n, args.seed);
        let mut ours = serde_json::Map::new();
        for (s, tag) in [(search, "search"), (intervals, "intervals"), (fixed0, "fixed0"), (Strategy::FixedTrue, "fixed_true")] {
            let case = format!("{name}.right_arm.arm7.{tag}");
            let (rec, ok, ns) = run_case(m, LimbName::RightArm, &targets, s, &case, args.passes);
            ours.insert(case, json!({ "success": ok, "ns": ns }));
            emit(rec);
        }
        peer.push(peer_case(m, LimbName::RightArm, &targets, &ours, &format!("{name}.right_arm.arm7")));
    }
    // The other closed forms.
    let mut others: Vec<(&Model, &str, LimbName, Strategy)> = vec![
        (&human, "human", LimbName::RightLeg, search),
        (&human, "human", LimbName::RightLeg, intervals),
        (&hoap3, "hoap3", LimbName::RightLeg, search),
        (&hoap3, "hoap3", LimbName::RightArm, search),
    ];
    if let Some(r) = romeo.as_ref() {
        others.push((r, "romeo", LimbName::RightLeg, search));
    }
    for (m, name, limb, s) in others {
        let targets = make_targets(m, limb, n, args.seed);
        let kind = m.ik.chain(limb).kind.as_str();
        let tag = match (kind, s) {
            ("leg7", Strategy::Orbit(OrbitChoice::Intervals { .. })) => ".intervals",
            ("leg7", _) => ".search",
            _ => "",
        };
        let (rec, _, _) = run_case(m, limb, &targets, s, &format!("{name}.{}.{kind}{tag}", limb.as_str()), args.passes);
        emit(rec);
    }
    // Numerical fallback.
    if let Some(t) = talos.as_ref() {
        let targets = make_targets(t, LimbName::RightArm, (n / 5).max(100), args.seed);
        let case = "talos.right_arm.numeric";
        let (rec, ok, ns) = run_case(t, LimbName::RightArm, &targets, search, case, args.passes);
        emit(rec);
        let ours = serde_json::Map::from_iter([(case.to_string(), json!({ "success": ok, "ns": ns }))]);
        peer.push(peer_case(t, LimbName::RightArm, &targets, &ours, case));
    }
    if let Some(path) = &args.targets_out {
        let text = serde_json::to_string(&json!({ "format": "multiskill.ik-targets/1", "seed": args.seed, "cases": peer })).unwrap();
        std::fs::write(path, text).unwrap_or_else(|e| die(&format!("{}: {e}", path.display())));
    }
}
