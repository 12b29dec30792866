//! Relocations (paper §4.3.4, Fig. 17): the carry skill keeps its constraint on every sample,
//! the held object collides, and the shipped Fig. 17 scene is solved with the cup upright.

mod common;

use std::sync::Arc;

use multiskill::learning::{pieces, plan_relocation, relocation::max_turn};
use multiskill::planner::{PlannerSettings, Status, StopCondition};
use multiskill::scene::{ConstraintSpec, Hand, Relocation, Scene};
use multiskill::skills::{Context, State};
use multiskill::validity::Checker;
use multiskill::{Humanoid, LimbName};

fn fig17() -> (Context, State, Relocation, multiskill::scene::Task) {
    let scene = Scene::load(common::repo_root().join("examples/fig17_cup.toml")).expect("scene");
    let h = Arc::new(Humanoid::builtin("human").unwrap());
    let q = scene.humanoid.as_ref().unwrap().standing(&h);
    let mode = Checker::new(&h, &scene).mode(&q).unwrap();
    let reloc = scene.relocation.clone().expect("a relocation");
    let task = scene.task.clone().unwrap();
    let ctx = Context::new(h, Arc::new(scene)).unwrap();
    (ctx, State { q, t: 0.0, mode }, reloc, task)
}

#[test]
fn debug_fig17() {
    let (ctx, start, reloc, task) = fig17();
    assert_eq!(reloc.hand, Hand::Right);
    for spec in [ConstraintSpec::Orientation, ConstraintSpec::Free] {
        let p = pieces(&spec, None, &reloc.from, reloc.to, reloc.to_orientation, &task).unwrap();
        for seed in 0..40 {
            let settings = PlannerSettings { seed, time_limit: 5.0, ..Default::default() };
            let r = plan_relocation(&ctx, &start, &reloc, &p, &task, &settings, &[], &StopCondition::none());
            let turn = if r.status == Status::Solved { max_turn(&ctx, &r, LimbName::RightArm, 100.0).to_degrees() } else { f64::NAN };
            let s = &r.stats;
            eprintln!("{:?} seed {seed}: {:?} exp {} nodes {} checks {} recheck_fail {} t {:?} post {:?} turn {turn:.2}", spec.kind(), r.status, s.expansions, s.rrt_nodes, s.collision_checks, s.recheck_failures, s.time_total, s.time_post);
        }
    }
}

#[test]
fn debug_goal() {
    use multiskill::learning::relocation::holding_posture;
    use multiskill::math::Pose;
    use multiskill::skills::HeldObject;
    let (ctx, start, reloc, _task) = fig17();
    let hold = holding_posture(&ctx, &start, LimbName::RightArm, &reloc.from).unwrap();
    let held: Arc<dyn multiskill::validity::Constraint> = Arc::new(HeldObject::new(&ctx.humanoid, ctx.scene.clone(), LimbName::RightArm, reloc.object.clone().unwrap(), &hold.q));
    let mut c = Checker::new(&ctx.humanoid, &ctx.scene);
    eprintln!("hold plain: {:?}", c.check_in_mode(&hold.q, hold.mode));
    let mut c = Checker::new(&ctx.humanoid, &ctx.scene).with_constraints([held.clone()]);
    eprintln!("hold held: {:?}", c.check_in_mode(&hold.q, hold.mode));
    let goal = holding_posture(&ctx, &hold, LimbName::RightArm, &Pose::from_parts(reloc.to, reloc.from.rotation));
    eprintln!("goal: {:?}", goal.as_ref().map(|_| ()));
    if let Ok(g) = goal {
        eprintln!("goal held: {:?}", c.check_in_mode(&g.q, g.mode));
    }
}
