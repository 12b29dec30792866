//! Retrieval: the current task's key, the ranking of remembered tasks against it, and
//! their re-scoring by the attractor segments the current scene blocks (as Lightning's
//! repair picks among its nearest). The memory file's pre-filter (model, hand, a coarse cell
//! of the target) runs first, in the Python package (docs/task-memory.md).

use std::sync::Arc;

use super::guided::{AttractorSampler, GuideSettings};
use super::record::{body_frame, local_obstacles, model_hash, RecordSettings, TaskRecord};
use super::similarity::TaskKey;
use super::attractors::segment_valid;
use crate::math::Pose;
use crate::model::{Humanoid, LimbName};
use crate::planner::{HintMotion, Problem};
use crate::skills::{write_root, Param, Resolution, Skill, SkillKind};

/// What a query for `problem`'s task with one manipulation skill compares: the key, and
/// what the pre-filter needs (model hash, hand, the target in the start's body frame).
#[derive(Clone)]
pub struct Query {
    pub skill: Arc<dyn Skill>,
    pub hand: LimbName,
    pub model_hash: String,
    pub key: TaskKey,
}

impl std::fmt::Debug for Query {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Query").field("skill", &self.skill.name()).field("hand", &self.hand).field("model_hash", &self.model_hash).field("key", &self.key).finish()
    }
}

/// The queries of `problem`: one per manipulation skill of the problem that serves its goal
/// (a task for either hand: both).
pub fn queries(problem: &Problem, settings: &RecordSettings) -> Vec<Query> {
    let ctx = &problem.ctx;
    let h = &*ctx.humanoid;
    let frame = body_frame(&problem.start.q);
    let to_start = frame.inverse();
    let hash = model_hash(h);
    let mut out = Vec::new();
    for skill in problem.skills.iter().filter(|s| s.kind() == SkillKind::Manipulation) {
        let Some(effector) = skill.effector_frame(ctx) else { continue };
        let Some(hand) = [LimbName::LeftArm, LimbName::RightArm].into_iter().find(|&a| h.limb(a).end_frame == effector) else { continue };
        if !problem.goal.allows(hand) {
            continue;
        }
        let Some(start_param) = skill.relocate(&skill.landmark_of(ctx, &problem.start.q, None), &to_start) else { continue };
        let radius = settings.obstacle_radius * ctx.ik.chain(hand).length();
        let palm = h.frame_pose_of(&problem.start.q, effector).translation;
        let key = TaskKey {
            start_param,
            target: to_start.transform_point(problem.goal.target),
            orientation: problem.goal.orientation.map(|o| to_start.rotation * o),
            obstacles_start: local_obstacles(&ctx.scene, &frame, palm, radius),
            obstacles_goal: local_obstacles(&ctx.scene, &frame, problem.goal.target, radius),
            radius,
        };
        out.push(Query { skill: skill.clone(), hand, model_hash: hash.clone(), key });
    }
    out
}

/// A record's key, for ranking against a query.
pub fn key_of(record: &TaskRecord) -> TaskKey {
    let o = record.orientation.map(|[w, x, y, z]| crate::math::DQuat::from_xyzw(x, y, z, w));
    TaskKey {
        start_param: Param::new(&record.start_param),
        target: crate::math::DVec3::from_array(record.target),
        orientation: o,
        obstacles_start: record.obstacles_start.clone(),
        obstacles_goal: record.obstacles_goal.clone(),
        radius: record.radius,
    }
}

/// Where a record's reach would start here: its remembered start posture, placed at the
/// current start's body frame moved by the record's stance.
fn placed_frame(problem: &Problem, record: &TaskRecord) -> Pose {
    body_frame(&problem.start.q) * record.stance()
}

/// How many of a record's attractor segments the current scene blocks, of how many: the
/// skill's motions from the remembered reach's start posture (placed here) through the
/// attractors, each from where the last ended (or, when one fails, from the posture before
/// it), validated at `resolution` (the search's). `None` when the record does not fit the
/// problem (another skill, model or size).
pub fn blocked_segments(problem: &Problem, record: &TaskRecord, resolution: &Resolution) -> Option<(usize, usize)> {
    let ctx = &problem.ctx;
    let skill = problem.skills.iter().find(|s| s.name() == record.skill)?;
    if record.start_q.len() != problem.start.q.len() {
        return None;
    }
    let frame = placed_frame(problem, record);
    let mut q = record.start_q.clone();
    let root = frame * Humanoid::root_pose(&q);
    write_root(&mut q, &root);
    let mut checker = problem.manipulation_checker();
    let mode = checker.mode(&q).ok()?;
    let (mut blocked, mut total) = (0, 0);
    for a in record.attractors.iter().skip(1) {
        let target = skill.relocate(&Param::new(a), &frame)?;
        total += 1;
        if segment_valid(ctx, skill.as_ref(), &mut checker, resolution, &q, mode, &target) {
            let state = crate::skills::State { q: q.clone(), t: 0.0, mode };
            if let Ok(m) = skill.instantiate(ctx, &state, &target) {
                let _ = m.eval(1.0, &mut q);
            }
        } else {
            blocked += 1;
        }
    }
    Some((blocked, total))
}

/// The sampler that guides `problem`'s reaching search with a record's attractors.
pub fn sampler_of(record: &TaskRecord, settings: GuideSettings) -> AttractorSampler {
    AttractorSampler::new(record.skill.clone(), record.attractors.iter().map(|a| Param::new(a)).collect(), settings)
}

/// A record's palm path and its attractors' palm positions placed in the world for a start
/// configuration `start_q` (the body frame there, moved by the record's stance): what a
/// viewer draws of the remembered task that guided a plan (Fig. 14).
pub fn placed_path(record: &TaskRecord, start_q: &[f64]) -> (Vec<crate::math::DVec3>, Vec<crate::math::DVec3>) {
    let frame = body_frame(start_q) * record.stance();
    let at = |p: &[f64]| frame.transform_point(crate::math::DVec3::new(p[0], p[1], p[2]));
    (record.path.iter().map(|p| at(p)).collect(), record.attractors.iter().filter(|a| a.len() >= 3).map(|a| at(a)).collect())
}

/// A record's mobility motions placed at `problem`'s start (stance reuse): the problem's
/// mobility hint. Empty when a remembered skill is not among the problem's or cannot be
/// relocated.
/// A memo that cannot be relocated is dropped (the motion is then made afresh).
pub fn hint_of(problem: &Problem, record: &TaskRecord) -> Vec<HintMotion> {
    let frame = body_frame(&problem.start.q);
    record
        .mobility
        .steps
        .iter()
        .map(|st| {
            let s = problem.skills.iter().find(|s| s.name() == st.skill && s.kind() == SkillKind::Mobility)?;
            let memo = if st.memo.is_empty() { Vec::new() } else { s.relocate_memo(&st.memo, &frame).unwrap_or_default() };
            Some(HintMotion { skill: st.skill.clone(), param: s.relocate(&Param::new(&st.param), &frame)?, memo })
        })
        .collect::<Option<Vec<_>>>()
        .unwrap_or_default()
}
