//! Task records (paper §4.1): what the memory keeps of a solved reaching task, relative to
//! the body, so that a task remembered in one place helps the same task elsewhere.
//!
//! Frames. The *body frame* of a configuration is its root's ground projection: the root's
//! (x, y) on the floor, turned by its heading (the root's x axis projected on the floor), z up.
//! A record's target and obstacles are in the body frame at the plan's start (what a query
//! knows); its reach (postures, parameters, hand path, attractors) is in the body frame at the
//! reach's start, and `stance` is that frame in the first (where the mobility skills took
//! the body). Without mobility the two frames are one.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::attractors::{extract, validate, HandPath};
use crate::math::{DQuat, DVec3, Pose};
use crate::model::{Humanoid, LimbName};
use crate::planner::{PlanResult, Problem, Status};
use crate::scene::Scene;
use crate::skills::{Motion, Skill, SkillKind};

/// The record format's name and version (the memory file refuses other versions).
pub const RECORD_FORMAT: &str = "multiskill-task";
pub const RECORD_VERSION: u32 = 1;

/// How records are made, relative to the model where a length is needed.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordSettings {
    /// Obstacles within this distance of the hand at the start and of the target are the
    /// task's local obstacles, × the arm's length (0.5: 30 cm for a human arm, the reach of
    /// the forearm and hand, which is what a nearby obstacle constrains).
    pub obstacle_radius: f64,
    /// Line-fit tolerance of the attractor extraction, × the arm's length (0.05: 3 cm for a
    /// human; attractors only guide the sampling, so a coarse fit costs little, and
    /// validation adds points where a straight cut would collide).
    pub line_tolerance: f64,
}

impl Default for RecordSettings {
    fn default() -> Self {
        RecordSettings { obstacle_radius: 0.5, line_tolerance: 0.05 }
    }
}

/// The model a record was made with: its name and a hash of its kinematics.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModelKey {
    pub name: String,
    pub hash: String,
}

/// The search's counters when the task was solved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordStats {
    pub rrt_nodes: u64,
    pub collision_checks: u64,
    pub reach_checks: u64,
    pub time_s: f64,
}

/// The plan's mobility part: its skill sequence, where the body stood when it reached (the
/// reach's body frame in the start's, `[x, y, yaw]`), and the mobility motions that took it
/// there (each skill's parameter, relocated into the start's body frame).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mobility {
    pub skills: Vec<String>,
    pub stance: [f64; 3],
    pub steps: Vec<MobilityStep>,
}

/// One remembered mobility motion: its skill, its parameter and its memo (what its making
/// searched for, `Motion::memo`: a walk's footsteps; empty when none), both in the start's
/// body frame. A record without `memo` reads as one with none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MobilityStep {
    pub skill: String,
    pub param: Vec<f64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub memo: Vec<f64>,
}

/// One solved reaching task (docs/task-memory.md lists the fields and their frames).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskRecord {
    pub format: String,
    pub version: u32,
    pub model: ModelKey,
    pub hand: String,
    pub skill: String,
    pub scene: Option<String>,
    pub seed: Option<u64>,
    /// The target, in the start's body frame.
    pub target: [f64; 3],
    /// The hand's goal orientation (w, x, y, z), in the start's body frame, if the task gave one.
    pub orientation: Option<[f64; 4]>,
    /// The reach's first and last configurations, the root in the reach's body frame.
    pub start_q: Vec<f64>,
    pub goal_q: Vec<f64>,
    /// Indices into q of the hand's arm joints.
    pub arm: Vec<usize>,
    /// The reach skill's landmarks of `start_q` and `goal_q`, in the reach's body frame.
    pub start_param: Vec<f64>,
    pub goal_param: Vec<f64>,
    /// Obstacles near the hand at the start and near the target, as oriented boxes in the
    /// start's body frame: centre (3), half extents (3), rotation w, x, y, z (4).
    pub obstacles_start: Vec<[f64; 10]>,
    pub obstacles_goal: Vec<[f64; 10]>,
    /// The radius those were picked within, m.
    pub radius: f64,
    /// The palm's path, in the reach's body frame.
    pub path: Vec<[f64; 3]>,
    /// The attractors: reach landmarks on the path, in the reach's body frame.
    pub attractors: Vec<Vec<f64>>,
    pub stats: RecordStats,
    pub mobility: Mobility,
}

impl TaskRecord {
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a record is plain data")
    }

    /// A record from JSON, checked: the format, the version, and that the arrays agree.
    pub fn from_json(text: &str) -> Result<TaskRecord, String> {
        let r: TaskRecord = serde_json::from_str(text).map_err(|e| format!("not a task record: {e}"))?;
        if r.format != RECORD_FORMAT {
            return Err(format!("format: expected \"{RECORD_FORMAT}\", got \"{}\"", r.format));
        }
        if r.version != RECORD_VERSION {
            return Err(format!("version: this build reads version {RECORD_VERSION}, got {}", r.version));
        }
        if r.start_q.len() != r.goal_q.len() {
            return Err(format!("goal_q: {} values, start_q has {}", r.goal_q.len(), r.start_q.len()));
        }
        if let Some(&i) = r.arm.iter().find(|&&i| i >= r.start_q.len()) {
            return Err(format!("arm: index {i} is beyond the {} values of start_q", r.start_q.len()));
        }
        Ok(r)
    }

    /// The reach's body frame in the start's (from `mobility.stance`).
    pub fn stance(&self) -> Pose {
        let [x, y, yaw] = self.mobility.stance;
        Pose::from_parts(DVec3::new(x, y, 0.0), DQuat::from_rotation_z(yaw))
    }

    /// The hand this record is for.
    pub fn arm_name(&self) -> Option<LimbName> {
        match self.hand.as_str() {
            "left" => Some(LimbName::LeftArm),
            "right" => Some(LimbName::RightArm),
            _ => None,
        }
    }
}

/// The body frame of configuration `q`: the root's ground projection, turned by its heading.
pub fn body_frame(q: &[f64]) -> Pose {
    let root = Humanoid::root_pose(q);
    let x = root.rotation * DVec3::X;
    let yaw = x.y.atan2(x.x);
    Pose::from_parts(DVec3::new(root.translation.x, root.translation.y, 0.0), DQuat::from_rotation_z(yaw))
}

/// `[x, y, yaw]` of a frame turned about z only.
fn planar(p: &Pose) -> [f64; 3] {
    let x = p.rotation * DVec3::X;
    [p.translation.x, p.translation.y, x.y.atan2(x.x)]
}

/// The scene's obstacles within `radius` of `point` (world; the exact distance to the shape),
/// as oriented boxes in `frame` (`T_world_frame`): centre, half extents, rotation (w, x, y, z).
pub fn local_obstacles(scene: &Scene, frame: &Pose, point: DVec3, radius: f64) -> Vec<[f64; 10]> {
    let inv = frame.inverse();
    scene
        .obstacles
        .iter()
        .filter(|o| (point.clamp(o.aabb.mins, o.aabb.maxs) - point).length() <= radius && o.shape.distance_to_point(&o.shape_pose, point, true) <= radius)
        .map(|o| {
            let local = o.shape.compute_local_aabb();
            let centre = inv.transform_point(o.shape_pose.transform_point(local.center()));
            let half = local.half_extents();
            let rot = inv.rotation * o.shape_pose.rotation;
            [centre.x, centre.y, centre.z, half.x, half.y, half.z, rot.w, rot.x, rot.y, rot.z]
        })
        .collect()
}

/// A hash of the model's kinematics (joints, limits, frames, limbs), hex: two models with the
/// same hash move alike, so their records are interchangeable. FNV-1a over the values' bits.
pub fn model_hash(h: &Humanoid) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            hash ^= u64::from(*b);
            hash = hash.wrapping_mul(0x0100_0000_01b3);
        }
    };
    let pose = |p: &Pose| [p.translation.x, p.translation.y, p.translation.z, p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w];
    for j in &h.joints {
        eat(j.name.as_bytes());
        eat(&(j.parent_body as u64).to_le_bytes());
        for v in pose(&j.origin).into_iter().chain(j.axis.to_array()).chain([j.lower, j.upper]) {
            eat(&v.to_bits().to_le_bytes());
        }
    }
    for f in &h.frames {
        eat(f.name.as_bytes());
        eat(&(f.body as u64).to_le_bytes());
        for v in pose(&f.placement) {
            eat(&v.to_bits().to_le_bytes());
        }
    }
    for l in &h.limbs {
        for &j in &l.joints {
            eat(&(j as u64).to_le_bytes());
        }
        eat(&(l.end_frame as u64).to_le_bytes());
    }
    format!("{hash:016x}")
}

/// The trailing manipulation motions of a solved plan (its reach), and the skill that made them.
fn reach_of<'a>(problem: &'a Problem, result: &PlanResult) -> Option<(&'a Arc<dyn Skill>, Vec<Arc<dyn Motion>>)> {
    let last = result.skills.last()?;
    let skill = problem.skills.iter().find(|s| s.kind() == SkillKind::Manipulation && s.name() == last.skill())?;
    let mut motions: Vec<Arc<dyn Motion>> = result.skills.iter().rev().take_while(|p| p.skill() == skill.name()).map(|p| p.motion.clone()).collect();
    motions.reverse();
    Some((skill, motions))
}

/// The record of a solved plan of `problem`, or `None` when the plan is not solved or does
/// not end with a manipulation skill's motions that can be relocated (no memory for it).
/// `scene` and `seed` are kept for the user; they play no part in retrieval.
pub fn record_of(problem: &Problem, result: &PlanResult, settings: &RecordSettings, scene: Option<String>, seed: Option<u64>) -> Option<TaskRecord> {
    if result.status != Status::Solved {
        return None;
    }
    let ctx = &problem.ctx;
    let h = &*ctx.humanoid;
    let (skill, motions) = reach_of(problem, result)?;
    let frame = skill.effector_frame(ctx)?;
    let arm = [LimbName::LeftArm, LimbName::RightArm].into_iter().find(|&a| h.limb(a).end_frame == frame)?;
    let arm_length = ctx.ik.chain(arm).length();
    let first = motions.first()?;
    let start_q = first.start().to_vec();
    let mut goal_q = start_q.clone();
    motions.last()?.eval(1.0, &mut goal_q).ok()?;

    let start_frame = body_frame(&result.start);
    let reach_frame = body_frame(&start_q);
    let to_reach = reach_frame.inverse();
    let to_start = start_frame.inverse();
    let relocate = |p: &crate::skills::Param| skill.relocate(p, &to_reach).map(|p| p.to_vec());
    let in_reach_frame = |q: &[f64]| {
        let mut q = q.to_vec();
        let root = to_reach * Humanoid::root_pose(&q);
        crate::skills::write_root(&mut q, &root);
        q
    };

    let path = HandPath::of_motions(ctx, skill.as_ref(), &motions, settings.line_tolerance * arm_length / 2.0)?;
    let mut checker = problem.manipulation_checker();
    let picked = extract(&path, settings.line_tolerance * arm_length);
    let picked = validate(ctx, skill.as_ref(), &mut checker, &result.settings.reach_resolution, &path, picked);
    let attractors = picked.iter().map(|&i| relocate(&path.landmarks[i])).collect::<Option<Vec<_>>>()?;

    let radius = settings.obstacle_radius * arm_length;
    let palm0 = h.frame_pose_of(&start_q, h.limb(arm).end_frame).translation;
    let target = to_start.transform_point(problem.goal.target).to_array();
    let orientation = problem.goal.orientation.map(|o| {
        let r = to_start.rotation * o;
        [r.w, r.x, r.y, r.z]
    });
    let skills = result.skills.iter().map(|s| s.skill().to_string()).collect();
    // The motions before the reach, if every one is a skill of the problem that can be
    // relocated (else no steps: the memory then guides the reach alone).
    let before = &result.skills[..result.skills.len() - motions.len()];
    let steps = before
        .iter()
        .map(|p| {
            let s = problem.skills.iter().find(|s| s.name() == p.skill() && s.kind() == SkillKind::Mobility)?;
            let memo = p.motion.memo();
            // A memo that cannot be moved is left out: the motion is then made afresh.
            let memo = if memo.is_empty() { memo } else { s.relocate_memo(&memo, &to_start).unwrap_or_default() };
            Some(MobilityStep { skill: s.name().into(), param: s.relocate(p.motion.param(), &to_start)?.to_vec(), memo })
        })
        .collect::<Option<Vec<_>>>()
        .unwrap_or_default();
    Some(TaskRecord {
        format: RECORD_FORMAT.into(),
        version: RECORD_VERSION,
        model: ModelKey { name: h.name.clone(), hash: model_hash(h) },
        hand: if arm == LimbName::LeftArm { "left" } else { "right" }.into(),
        skill: skill.name().into(),
        scene,
        seed,
        target,
        orientation,
        start_param: relocate(&skill.landmark_of(ctx, &start_q, None))?,
        goal_param: relocate(&skill.landmark_of(ctx, &goal_q, None))?,
        start_q: in_reach_frame(&start_q),
        goal_q: in_reach_frame(&goal_q),
        arm: h.limb(arm).joints.iter().map(|j| crate::model::ROOT_NQ + j).collect(),
        obstacles_start: local_obstacles(&ctx.scene, &start_frame, palm0, radius),
        obstacles_goal: local_obstacles(&ctx.scene, &start_frame, problem.goal.target, radius),
        radius,
        path: path.points.iter().map(|p| to_reach.transform_point(*p).to_array()).collect(),
        attractors,
        stats: RecordStats {
            rrt_nodes: result.stats.rrt_nodes as u64,
            collision_checks: result.stats.collision_checks,
            reach_checks: result.stats.reach_checks,
            time_s: result.stats.time_total.as_secs_f64(),
        },
        mobility: Mobility { skills, stance: planar(&(to_start * reach_frame)), steps },
    })
}
