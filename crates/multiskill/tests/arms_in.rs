//! The arms-in posture (issue 16, skills/arms_in.rs) on the built-in models: narrower than
//! standing, valid, only the arms moved, and the motion into it valid throughout.

use std::sync::Arc;

use multiskill::footsteps::BodyFootprint;
use multiskill::model::{LimbName, ROOT_NQ};
use multiskill::scene::Scene;
use multiskill::skills::{arms_motion, validate_motion, ArmsIn, Context, Resolution, State};
use multiskill::validity::{Checker, Mode};

#[test]
fn the_arms_in_narrow_the_body_and_move_nothing_else() {
    for name in ["human", "hoap3"] {
        let h = Arc::new(multiskill::Humanoid::builtin(name).unwrap());
        let ctx = Context::new(h.clone(), Arc::new(Scene::empty())).unwrap();
        let a = ArmsIn::of(&h, &ctx.ik).unwrap_or_else(|| panic!("{name}: no arms-in posture"));
        // The standing radius is the footprint's, and the posture's its own footprint's.
        assert_eq!(a.standing_radius, BodyFootprint::of(&h, 0.0, 0.0).radius, "{name}");
        assert_eq!(a.radius, BodyFootprint::at(&h, &a.q, 0.0, 0.0).radius, "{name}");
        // At least 5 % narrower (the least gain that counts), and what is left is more than
        // the trunk's and legs' own cylinder (the arms are still there).
        assert!(a.radius <= 0.95 * a.standing_radius, "{name}: {} against {}", a.radius, a.standing_radius);
        let arm_bodies: Vec<usize> = [LimbName::LeftArm, LimbName::RightArm].iter().flat_map(|&l| h.limb(l).joints.iter().map(|&j| j + 1)).collect();
        let core = BodyFootprint::radius_at(&h, &h.standing, |b| !arm_bodies.contains(&b) && !h.bodies[b].parent.is_some_and(|p| arm_bodies.contains(&p)));
        assert!(a.radius > core, "{name}: {} within the trunk's {core}", a.radius);
        // Valid standing (limits, self-collision, balance), in double support.
        let mut checker = Checker::new(&h, &ctx.scene);
        assert_eq!(checker.check_and_mode(&a.q), Ok(Mode::STANDING), "{name}");
        // Only the arms' joints differ from standing, and both arms moved.
        let arm_q: Vec<usize> = [LimbName::LeftArm, LimbName::RightArm].iter().flat_map(|&l| h.limb(l).joints.iter().map(|&j| ROOT_NQ + j)).collect();
        for (i, (x, y)) in a.q.iter().zip(&h.standing).enumerate() {
            if !arm_q.contains(&i) {
                assert_eq!(x, y, "{name}: coordinate {i} moved");
            }
        }
        for arm in [LimbName::LeftArm, LimbName::RightArm] {
            assert!(h.limb(arm).joints.iter().any(|&j| (a.q[ROOT_NQ + j] - h.standing[ROOT_NQ + j]).abs() > 0.05), "{name}: {arm:?} did not move");
        }
        assert!(a.holds(&h, &a.q) && !a.holds(&h, &h.standing));
        // The same posture each time (and from the cache).
        assert_eq!(ArmsIn::of(&h, &ctx.ik).as_ref(), Some(&a));
        assert_eq!(ArmsIn::cached(&h, &ctx.ik).as_deref(), Some(&a));
        assert_eq!(ArmsIn::known(&h).as_deref(), Some(&a));
        // The motion in, and back out: from and to where it says, valid throughout.
        let st = State { q: h.standing.clone(), t: 0.0, mode: Mode::STANDING };
        let m = arms_motion(&ctx, &st, &a.q, "arms in").unwrap();
        assert_eq!(m.base().start, h.standing);
        assert_eq!(m.base().end, a.q);
        assert!(m.duration() > 0.0 && m.base().length > 0.0);
        let mut q = h.standing.clone();
        m.eval(0.5, &mut q).unwrap();
        assert!(!a.holds(&h, &q) && q != h.standing, "{name}: halfway is between");
        validate_motion(m.as_ref(), &mut checker, &Resolution::default()).unwrap_or_else(|e| panic!("{name}: {e:?}"));
        let back = State { q: a.q.clone(), t: 0.0, mode: Mode::STANDING };
        let m = arms_motion(&ctx, &back, &h.standing, "arms out").unwrap();
        assert_eq!(m.base().end, h.standing);
        validate_motion(m.as_ref(), &mut checker, &Resolution::default()).unwrap_or_else(|e| panic!("{name}: {e:?}"));
    }
}
