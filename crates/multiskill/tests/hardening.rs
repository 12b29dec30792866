//! Issue #19 (hardening): inputs that hung, crashed or panicked, each refused with an error
//! naming its field or handled; and the time limit covering the whole plan, post-pass and
//! certification included.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

use multiskill::ik::{BodyIk, IkTarget, OrbitChoice};
use multiskill::model::{limbs, urdf, LimbName};
use multiskill::planner::{MultiSkill, Planner, PlannerSettings, Problem, Status, StopCondition};
use multiskill::scene::Scene;
use multiskill::skills::{Context, Resolution, State};
use multiskill::validity::{Checker, Constraint};
use multiskill::Humanoid;

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../python/multiskill/models")
}

fn hoap3_texts() -> (String, String) {
    (std::fs::read_to_string(models().join("hoap3.urdf")).unwrap(), std::fs::read_to_string(models().join("hoap3.limbs.toml")).unwrap())
}

/// Builds a model from texts; the error's text when it is refused.
fn build(urdf_text: &str, limbs_text: &str) -> Result<Humanoid, String> {
    let (u, l) = (Path::new("test.urdf"), Path::new("test.limbs.toml"));
    let robot = urdf::parse_urdf(urdf_text, u).map_err(|e| e.to_string())?;
    let map = limbs::parse_limb_map(limbs_text, l).map_err(|e| e.to_string())?;
    Humanoid::build(&robot, &map, u, l).map_err(|e| e.to_string())
}

/// The first revolute joint's `upper="..."` replaced.
fn with_first_upper(urdf_text: &str, value: &str) -> String {
    let at = urdf_text.find("upper=\"").expect("a limit") + "upper=\"".len();
    let end = at + urdf_text[at..].find('"').unwrap();
    format!("{}{value}{}", &urdf_text[..at], &urdf_text[end..])
}

#[test]
fn joint_limits_beyond_the_angle_range_are_refused_by_name() {
    // upper="1e308" made the IK's search over turns loop forever (x + 2π == x).
    let (u, l) = hoap3_texts();
    for v in ["1e308", "1e7", "-1e300"] {
        let e = build(&with_first_upper(&u, v), &l).expect_err(v);
        assert!(e.contains(".limit.upper") || e.contains(".limit"), "{v}: {e}");
        assert!(e.contains("test.urdf"), "{v}: {e}");
    }
}

#[test]
fn ik_on_joint_ranges_wider_than_a_turn_returns_within_them() {
    // Every hinge of a leg given ±1e5 rad (legal, many turns): the closed-form choice of
    // turn answers at once, nearest the seed, where a loop over the turns took 30,000 steps
    // per hinge per candidate (and forever at 1e308).
    let (u, l) = hoap3_texts();
    let mut wide = u.clone();
    let joints = ["r_hip_yaw", "r_hip_roll", "r_hip_pitch", "r_knee", "r_ankle_pitch", "r_ankle_roll"];
    for j in joints {
        let at = wide.find(&format!("<joint name=\"{j}\"")).unwrap_or_else(|| panic!("hoap3 has no joint {j}: update the test"));
        for (attr, v) in [("lower=\"", "-1e5"), ("upper=\"", "1e5")] {
            let a = at + wide[at..].find(attr).unwrap() + attr.len();
            let e = a + wide[a..].find('"').unwrap();
            wide.replace_range(a..e, v);
        }
    }
    let h = build(&wide, &l).unwrap();
    let ik = BodyIk::new(&h).unwrap();
    let q0 = h.standing.clone();
    let foot = h.limb_target(&h.fk(&q0), LimbName::RightLeg);
    let mut solved = 0;
    for k in 0..20 {
        let mut target = foot;
        target.translation.x += 0.002 * k as f64;
        target.translation.z += 0.001 * k as f64;
        let mut q = q0.clone();
        if ik.solve(&h, LimbName::RightLeg, &IkTarget::Pose(target), OrbitChoice::Intervals { preferred: 0.0 }, &mut q).is_ok() {
            solved += 1;
            let far = q.iter().zip(&q0).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(far < std::f64::consts::PI, "target {k}: an answer {far} rad from the seed");
        }
    }
    assert!(solved >= 15, "{solved} of 20 solved");
}

#[test]
fn limb_map_lengths_beyond_the_length_range_are_refused_by_name() {
    // An end offset of -1e20 m hung the leg IK; a sole of 1e308 m panicked in planning.
    let (u, l) = hoap3_texts();
    let offset = l.replacen("end_offset_xyz = [0.0, 0.0, -0.035]", "end_offset_xyz = [-1e20, 0, -0.035]", 1);
    assert_ne!(offset, l);
    let e = build(&u, &offset).unwrap_err();
    assert!(e.contains("end_offset_xyz") && e.contains("test.limbs.toml"), "{e}");
    let sole = l.replacen("sole_size = [0.130, 0.075]", "sole_size = [1e308, 1e308]", 1);
    assert_ne!(sole, l);
    let e = build(&u, &sole).unwrap_err();
    assert!(e.contains("sole_size"), "{e}");
}

#[test]
fn urdf_lengths_and_masses_beyond_their_range_are_refused_by_name() {
    let (u, l) = hoap3_texts();
    // The first origin's x replaced by 1e20 (its three numbers kept).
    let at = u.find("<origin xyz=\"").unwrap() + "<origin xyz=\"".len();
    let end = at + u[at..].find(' ').unwrap();
    let mut far = u.clone();
    far.replace_range(at..end, "1e20");
    let e = build(&far, &l).unwrap_err();
    assert!(e.contains(".origin.xyz"), "{e}");
    let heavy = {
        let at = u.find("<mass value=\"").unwrap() + "<mass value=\"".len();
        let end = at + u[at..].find('"').unwrap();
        let mut s = u.clone();
        s.replace_range(at..end, "1e300");
        s
    };
    let e = build(&heavy, &l).unwrap_err();
    assert!(e.contains(".mass"), "{e}");
}

#[test]
fn a_chain_of_twenty_thousand_links_loads_without_overflowing_the_stack() {
    // The tree was built by a recursion per link: ~17,500 links overflowed the stack
    // (SIGSEGV in Python). A chain of fixed links hangs off the body link here.
    let (u, l) = hoap3_texts();
    let n = 20_000;
    let mut chain = String::with_capacity(n * 200);
    let mut parent = "pelvis".to_string();
    assert!(u.contains("name=\"pelvis\""), "hoap3's root link renamed: update the test");
    for i in 0..n {
        let child = format!("extra_{i}");
        chain.push_str(&format!(
            "<link name=\"{child}\"/><joint name=\"extra_j{i}\" type=\"fixed\"><parent link=\"{parent}\"/><child link=\"{child}\"/></joint>\n"
        ));
        parent = child;
    }
    let long = u.replacen("</robot>", &format!("{chain}</robot>"), 1);
    // Run on a thread with the default 2 MiB test stack: the old recursion overflowed it.
    let h = std::thread::spawn(move || build(&long, &l).map(|h| h.frames.len())).join().expect("no stack overflow");
    assert!(h.unwrap() > n);
}

/// `table_reach.toml` with `n` small spheres far from the robot (a scene of many obstacles:
/// every check tests them all).
fn crowded_table_reach(n: usize) -> (Context, State, multiskill::scene::Task) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/table_reach.toml");
    let mut text = std::fs::read_to_string(&path).unwrap();
    for i in 0..n {
        text.push_str(&format!(
            "\n[[obstacle]]\nname = \"s{i}\"\nshape = \"sphere\"\nradius = 0.01\nposition = [{}, {}, 0.5]\n",
            20.0 + (i % 100) as f64 * 0.1,
            20.0 + (i / 100) as f64 * 0.1
        ));
    }
    let scene = Arc::new(Scene::parse(&text, &path).unwrap());
    let placement = scene.humanoid.clone().unwrap();
    let h = Arc::new(placement.model.load().unwrap());
    let q = placement.standing(&h);
    let mode = Checker::new(&h, &scene).mode(&q).unwrap();
    let task = scene.task.clone().unwrap();
    (Context::new(h, scene).unwrap(), State { q, t: 0.0, mode }, task)
}

#[test]
fn the_time_limit_covers_search_post_pass_and_certification() {
    // With 20,000 extra obstacles a check takes milliseconds: a limit of 0.05 s returned
    // after 0.36 s, and one of 1 s after 7 s (the post-pass unbounded). The bound is
    // the limit + 50 ms; the margin here is wider for a loaded machine (bench/ measures).
    let (ctx, start, task) = crowded_table_reach(20_000);
    let problem = Problem::from_task(ctx.clone(), start, &task);
    let mut checker = Checker::new(&ctx.humanoid, &ctx.scene);
    for (seed, limit) in [(0, 0.05), (1, 0.05), (1, 1.0), (2, 1.0)] {
        let t = Instant::now();
        let r = MultiSkill::new(PlannerSettings { seed, time_limit: limit, ..Default::default() }).solve(&problem, &StopCondition::none());
        let took = t.elapsed().as_secs_f64();
        assert!(took < limit + 0.3, "seed {seed}: {took:.3} s for a {limit} s limit ({:?})", r.status);
        match r.status {
            Status::Solved => r.recheck(&mut checker, &r.settings.final_resolution).expect("a returned plan is certified"),
            Status::TimedOut => assert!(r.skills.is_empty()),
            s => panic!("seed {seed}: {s:?}"),
        }
    }
}

/// Sets a cancel flag at its `at`-th call (counting every check of the plan).
struct CancelAt {
    at: usize,
    calls: AtomicUsize,
    flag: Arc<AtomicBool>,
}

impl Constraint for CancelAt {
    fn name(&self) -> &str {
        "cancel at"
    }
    fn check(&self, _: &Humanoid, _: &[f64]) -> Result<(), String> {
        if self.calls.fetch_add(1, Ordering::Relaxed) + 1 >= self.at {
            self.flag.store(true, Ordering::Relaxed);
        }
        Ok(())
    }
}

#[test]
fn a_plan_cut_short_in_its_post_pass_is_certified_or_not_returned() {
    // Cancelled at each of many points near the end of a solved search (where the post-pass
    // and the certification run): the result is a plan that passes the final re-check, or no
    // plan with the status saying why; never an uncertified plan.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/table_reach.toml");
    let scene = Arc::new(Scene::load(&path).unwrap());
    let placement = scene.humanoid.clone().unwrap();
    let h = Arc::new(placement.model.load().unwrap());
    let q = placement.standing(&h);
    let mode = Checker::new(&h, &scene).mode(&q).unwrap();
    let task = scene.task.clone().unwrap();
    let ctx = Context::new(h.clone(), scene.clone()).unwrap();
    let start = State { q, t: 0.0, mode };
    let mut checker = Checker::new(&h, &scene);
    let (mut solved, mut cancelled) = (0, 0);
    for seed in 0..3 {
        let settings = PlannerSettings { seed, ..Default::default() };
        let counter = Arc::new(CancelAt { at: usize::MAX, calls: AtomicUsize::new(0), flag: Arc::new(AtomicBool::new(false)) });
        let problem = Problem::from_task(ctx.clone(), start.clone(), &task).with_constraint(counter.clone());
        let full = MultiSkill::new(settings.clone()).solve(&problem, &StopCondition::none());
        assert_eq!(full.status, Status::Solved, "seed {seed}");
        let total = counter.calls.load(Ordering::Relaxed);
        for back in [1, 2, 5, 10, 20, 50, 100, 200, 400, 800] {
            let flag = Arc::new(AtomicBool::new(false));
            let c = Arc::new(CancelAt { at: total.saturating_sub(back).max(1), calls: AtomicUsize::new(0), flag: flag.clone() });
            let problem = Problem::from_task(ctx.clone(), start.clone(), &task).with_constraint(c);
            let r = MultiSkill::new(settings.clone()).solve(&problem, &StopCondition::none().with_cancel(flag));
            match r.status {
                Status::Solved => {
                    solved += 1;
                    r.recheck(&mut checker, &Resolution { ..r.settings.final_resolution }).expect("a returned plan is certified");
                }
                Status::Cancelled => {
                    cancelled += 1;
                    assert!(r.skills.is_empty(), "seed {seed}: a cancelled search returned motions");
                }
                s => panic!("seed {seed}, {back} checks before the end: {s:?}"),
            }
        }
    }
    assert!(cancelled > 0, "no cancel landed before the end ({solved} solved)");
}

/// `table_reach.toml`'s text with `old` replaced by `new`, parsed: the error's text.
fn table_reach_with(old: &str, new: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/table_reach.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(old), "{old}");
    match Scene::parse(&text.replacen(old, new, 1), &path) {
        Ok(_) => String::new(),
        Err(e) => e.to_string(),
    }
}

#[test]
fn scene_numbers_beyond_their_range_are_refused_naming_the_field() {
    // rpy_deg = 1e308 became an infinite radian and was reported as the pose's position.
    for (old, new, field) in [
        ("rpy_deg = [0.0, 0.0, 0.0]", "rpy_deg = [1e308, 0, 0]", "obstacle[0].rpy_deg"),
        ("rpy_deg = [0.0, 0.0, 0.0]", "rpy_deg = [0, 1e20, 0]", "obstacle[0].rpy_deg"),
        ("position = [0.85, 0.0, 0.73]", "position = [1e308, 0.0, 0.73]", "obstacle[0].position"),
        ("position = [0.85, 0.0, 0.73]", "position = [0.85, 2e3, 0.73]", "obstacle[0].position"),
        ("size = [0.8, 1.2, 0.04]", "size = [0.8, 1e300, 0.04]", "obstacle[0].size"),
        ("radius = 0.025", "radius = 1e5", "obstacle[1].radius"),
        ("yaw_deg = 0.0 ", "yaw_deg = 1e308 ", "humanoid.yaw_deg"),
        ("position = [0.0, 0.0]", "position = [1e308, 0.0]", "humanoid.position"),
    ] {
        let e = table_reach_with(old, new);
        assert!(e.contains(&format!("table_reach.toml: {field}: ")), "{new}: {e}");
    }
    // Within the range, still a scene.
    assert_eq!(table_reach_with("rpy_deg = [0.0, 0.0, 0.0]", "rpy_deg = [720, -400, 1e6]"), "");
}

#[test]
fn a_mesh_scaled_beyond_the_length_range_names_the_scale() {
    // scale = 1e300 overflowed the hull's arithmetic: "the points lie in a plane".
    let cube: String = (0..8).map(|i| format!("[{}, {}, {}], ", i & 1, (i >> 1) & 1, (i >> 2) & 1)).collect();
    let mesh = |scale: &str| format!("[[obstacle]]\nname = \"m\"\nshape = \"mesh\"\nvertices = [{cube}]\nscale = {scale}\nposition = [3, 3, 0.5]\n");
    for scale in ["1e300", "[1e300, 1, 1]", "1e10", "2000"] {
        let e = Scene::parse(&mesh(scale), Path::new("m.toml")).map(|_| ()).unwrap_err().to_string();
        assert!(e.starts_with("m.toml: obstacle[0].scale: "), "{scale}: {e}");
    }
    assert!(Scene::parse(&mesh("100"), Path::new("m.toml")).is_ok());
    let far = "[[obstacle]]\nname = \"m\"\nshape = \"mesh\"\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1e9]]\nposition = [3, 3, 0.5]\n";
    let e = Scene::parse(far, Path::new("m.toml")).map(|_| ()).unwrap_err().to_string();
    assert!(e.starts_with("m.toml: obstacle[0].vertices: "), "{e}");
}

#[test]
fn files_that_are_not_utf8_name_the_line_and_byte() {
    let dir = std::env::temp_dir().join(format!("ms-utf8-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (urdf_text, limbs_text) = hoap3_texts();
    let scene_text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/table_reach.toml")).unwrap();
    // A 0xFF byte after the third line break of each file.
    let broken = |text: &str| {
        let at = text.match_indices('\n').nth(2).unwrap().0 + 1;
        [&text.as_bytes()[..at], b"\xff", &text.as_bytes()[at..]].concat()
    };
    let (u, l, s) = (dir.join("h.urdf"), dir.join("h.limbs.toml"), dir.join("s.toml"));
    std::fs::write(&u, broken(&urdf_text)).unwrap();
    std::fs::write(&l, broken(&limbs_text)).unwrap();
    std::fs::write(&s, broken(&scene_text)).unwrap();
    let good_limbs = models().join("hoap3.limbs.toml");
    let errors = [
        (&u, Humanoid::from_files(&u, &good_limbs).map(|_| ()).unwrap_err().to_string(), &urdf_text),
        (&l, Humanoid::from_files(&models().join("hoap3.urdf"), &l).map(|_| ()).unwrap_err().to_string(), &limbs_text),
        (&s, Scene::load(&s).map(|_| ()).unwrap_err().to_string(), &scene_text),
    ];
    for (path, e, text) in errors {
        let byte = text.match_indices('\n').nth(2).unwrap().0 + 1;
        assert_eq!(e, format!("{}: line 4: not UTF-8 text (byte {byte}: 0xff)", path.display()));
    }
    std::fs::remove_dir_all(&dir).ok();
}
