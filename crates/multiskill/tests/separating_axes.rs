//! The self-collision test that keeps a separating direction per hull pair
//! (`collision::shapes_intersect_cached`) gives the answer of the plain test on every pair,
//! along motions (where the kept direction is reused) and across jumps (where it is stale).

mod common;

use multiskill::collision::{shapes_intersect, shapes_intersect_cached, Workspace};
use multiskill::Humanoid;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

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
        for (j, joint) in h.joints.iter().enumerate() {
            let (lo, hi) = (joint.lower.max(-3.2), joint.upper.min(3.2));
            let dv = if jump { rng.random_range(-0.3..0.3) } else { rng.random_range(-0.01..0.01) } * (hi - lo);
            q[7 + j] = (q[7 + j] + dv).clamp(lo, hi);
        }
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
