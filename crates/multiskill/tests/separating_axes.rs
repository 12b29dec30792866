//! The self-collision test that keeps a separating direction per hull pair
//! (`collision::shapes_intersect_cached`) gives the answer of the plain test on every pair,
//! along motions (where the kept direction is reused) and across jumps (where it is stale).

mod common;

use multiskill::collision::{shapes_intersect, shapes_intersect_cached, Workspace};
use multiskill::Humanoid;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One step of a random walk through the joint ranges: every joint moved by up to 1 % of its
/// range (a motion's next sample), or 30 % (`jump`: a stale kept direction).
fn step_joints(h: &Humanoid, q: &mut [f64], rng: &mut ChaCha8Rng, jump: bool) {
    for (j, joint) in h.joints.iter().enumerate() {
        let (lo, hi) = (joint.lower.max(-3.2), joint.upper.min(3.2));
        let dv = if jump { rng.random_range(-0.3..0.3) } else { rng.random_range(-0.01..0.01) } * (hi - lo);
        q[7 + j] = (q[7 + j] + dv).clamp(lo, hi);
    }
}

/// Random walks through the joint ranges (small steps, as a motion's samples, with a jump
/// now and then); every pair tested both ways at every configuration. Returns how many pair
/// tests the kept direction answered, and how many pairs collided.
fn agree_along_walks(h: &Humanoid, seed: u64) -> (usize, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut ws = Workspace::new(h);
    let (mut reused, mut hits) = (0, 0);
    let mut q = h.standing.clone();
    for step in 0..3000 {
        let jump = step % 300 == 0;
        step_joints(h, &mut q, &mut rng, jump);
        ws.update(h, &q);
        for &(a, b) in &h.self_collision_pairs {
            let had_axis = ws.separating.get(a * h.shapes.len() + b).is_some_and(|d| *d != multiskill::math::DVec3::ZERO);
            let plain = shapes_intersect(h, &ws, a, b);
            let gjk_before = ws.separating.clone();
            let cached = shapes_intersect_cached(h, &mut ws, a, b);
            assert_eq!(plain, cached, "{}: pair {a}-{b} at step {step}", h.name);
            // Answered by the kept direction: it was there and is unchanged.
            if had_axis && ws.separating == gjk_before && !cached {
                reused += 1;
            }
            hits += usize::from(plain);
        }
    }
    (reused, hits)
}

#[test]
fn kept_separating_directions_give_the_plain_answer() {
    let mut models = vec![Humanoid::builtin("human").unwrap()];
    models.extend(common::robot("romeo"));
    for h in &models {
        for seed in 0..3 {
            let (reused, hits) = agree_along_walks(h, seed);
            if h.name == "romeo" {
                // Hull pairs: the directions are used, and colliding pairs were among the tests.
                assert!(reused > 1000 && hits > 0, "{}: reused {reused}, hits {hits}", h.name);
            }
        }
    }
}

/// Obstacles of every kind, turned, round the standing body at limb height, some within the
/// limbs' reach (so that walks through the joint ranges touch them) and some just beyond.
fn obstacles_round_the_body() -> Vec<multiskill::obstacle::Obstacle> {
    use multiskill::math::{DQuat, DVec3, Pose};
    use multiskill::obstacle::{Geometry, Obstacle};
    let turned = |x: f64, y: f64, z: f64, yaw: f64| Pose::from_parts(DVec3::new(x, y, z), DQuat::from_rotation_z(yaw) * DQuat::from_rotation_x(0.3));
    let hull: Vec<DVec3> = (0..12).map(|k| {
        let a = k as f64 * 0.52;
        DVec3::new(0.12 * a.cos(), 0.1 * a.sin(), if k % 2 == 0 { 0.15 } else { -0.15 })
    }).collect();
    vec![
        Obstacle::new("wall", Geometry::Box { size: DVec3::new(0.1, 1.2, 1.5) }, turned(0.45, 0.0, 0.9, 0.5)).unwrap(),
        Obstacle::new("table", Geometry::Box { size: DVec3::new(0.6, 0.4, 0.05) }, turned(0.3, -0.5, 0.8, -0.4)).unwrap(),
        Obstacle::new("post", Geometry::Cylinder { radius: 0.06, length: 1.4 }, turned(-0.1, 0.55, 0.7, 0.2)).unwrap(),
        Obstacle::new("rail", Geometry::Capsule { radius: 0.04, length: 0.8 }, turned(-0.4, -0.2, 1.1, 1.3)).unwrap(),
        Obstacle::new("ball", Geometry::Sphere { radius: 0.1 }, turned(0.2, 0.35, 1.2, 0.0)).unwrap(),
        Obstacle::new("rock", Geometry::ConvexHull { file: None, scale: DVec3::ONE, points: hull }, turned(-0.3, 0.4, 0.3, 0.7)).unwrap(),
    ]
}

/// The body–obstacle test that keeps a separating direction per (shape, obstacle)
/// (`collision::shape_hits_obstacle_cached`, used by `first_obstacle_collision`) gives the
/// plain test's answer for every shape and obstacle, along motions and across jumps (the
/// root moving too); the kept directions answer most separated pairs, and pairs collide.
#[test]
fn kept_obstacle_directions_give_the_plain_answer() {
    use multiskill::collision::{shape_hits_obstacle, shape_hits_obstacle_cached};
    let obstacles = obstacles_round_the_body();
    let mut models = vec![Humanoid::builtin("human").unwrap(), Humanoid::builtin("hoap3").unwrap()];
    models.extend(common::robot("romeo"));
    for h in &models {
        // The obstacles scaled to the model (hoap3 is a third of the human's height).
        let scale = h.standing[2] / Humanoid::builtin("human").unwrap().standing[2];
        let obstacles: Vec<_> = obstacles.iter().map(|o| {
            let mut pose = o.pose;
            pose.translation *= scale;
            let g = match &o.geometry {
                multiskill::obstacle::Geometry::Box { size } => multiskill::obstacle::Geometry::Box { size: *size * scale },
                multiskill::obstacle::Geometry::Sphere { radius } => multiskill::obstacle::Geometry::Sphere { radius: radius * scale },
                multiskill::obstacle::Geometry::Capsule { radius, length } => multiskill::obstacle::Geometry::Capsule { radius: radius * scale, length: length * scale },
                multiskill::obstacle::Geometry::Cylinder { radius, length } => multiskill::obstacle::Geometry::Cylinder { radius: radius * scale, length: length * scale },
                multiskill::obstacle::Geometry::ConvexHull { points, .. } => multiskill::obstacle::Geometry::ConvexHull { file: None, scale: multiskill::math::DVec3::ONE, points: points.iter().map(|p| *p * scale).collect() },
            };
            multiskill::obstacle::Obstacle::new(o.name.clone(), g, pose).unwrap()
        }).collect();
        let n = obstacles.len();
        for seed in 0..3 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut ws = Workspace::new(h);
            ws.obstacle_separating = vec![multiskill::math::DVec3::ZERO; h.shapes.len() * n];
            let (mut reused, mut hits, mut apart) = (0, 0, 0);
            let mut q = h.standing.clone();
            for step in 0..2000 {
                let jump = step % 250 == 0;
                step_joints(h, &mut q, &mut rng, jump);
                for c in 0..2 {
                    q[c] += rng.random_range(-0.004..0.004) * scale;
                }
                ws.update(h, &q);
                for i in 0..h.shapes.len() {
                    for (k, o) in obstacles.iter().enumerate() {
                        let plain = shape_hits_obstacle(h, &ws, i, o, 0.0);
                        let before = ws.obstacle_separating[i * n + k];
                        let cached = shape_hits_obstacle_cached(h, &mut ws, i, k, o, n);
                        assert_eq!(plain, cached, "{}: shape {i} against {} at step {step}, seed {seed}", h.name, o.name);
                        if before != multiskill::math::DVec3::ZERO && ws.obstacle_separating[i * n + k] == before && !cached {
                            reused += 1;
                        }
                        hits += usize::from(plain);
                        apart += usize::from(!plain);
                    }
                }
            }
            // Reused: a pair's kept direction answered it (GJK not run). Most tests are culled
            // by the bounding sphere before either (about 250,000 per run); measured: 58,000–90,000
            // reused, 2,000–12,000 hits.
            assert!(reused > 10_000 && hits > 1_000 && apart > hits, "{} seed {seed}: reused {reused}, hits {hits}, apart {apart}", h.name);
        }
    }
}
