//! Relocations under learned or given constraints (paper §4.3.4, Fig. 17; DESIGN §9): the
//! hand holds an object at `from` and carries it to `to`. A demonstration's segments
//! (docs/imitation.md) become *constrained attractors*: each segment's end, mapped onto the
//! new task, is a sub-goal that carries the segment's constraint, and the carry between two
//! of them is a reaching search in the [`Carry`] skill's parameter space, so every sample
//! respects the segment's constraint (fixed orientation, the line, the plane, the axis).
//! A constraint given directly (`constraint = "orientation"`) is a one-segment relocation.

use std::sync::Arc;

use serde::Deserialize;

use crate::math::{rotation_angle_between, DQuat, DVec3, Pose, MAX_LENGTH_M};
use crate::model::LimbName;
use crate::planner::{in_sequence, MultiSkill, PlanResult, PlanStats, Planner, PlannerSettings, Problem, Status, StopCondition};
use crate::scene::{ConstraintSpec, Hand, Relocation, Task};
use crate::skills::{Carry, Context, Goal, HandConstraint, HandConstraintCheck, HeldObject, Motion, Reach, ReachSettings, Skill, State};
use crate::validity::{Checker, Constraint};

/// A demonstrated segment's constraint type (the segmentation's six types, and `free`: a
/// rotation and a translation at once with no fixed axis, which constrains nothing).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SegmentKind {
    Free,
    Stationary,
    Rotation,
    Translation,
    RotationAxis,
    TranslationLine,
    TranslationPlane,
}

impl SegmentKind {
    pub fn parse(s: &str) -> Option<SegmentKind> {
        Some(match s {
            "free" => SegmentKind::Free,
            "stationary" => SegmentKind::Stationary,
            "rotation" => SegmentKind::Rotation,
            "translation" => SegmentKind::Translation,
            "rotation_axis" => SegmentKind::RotationAxis,
            "translation_line" => SegmentKind::TranslationLine,
            "translation_plane" => SegmentKind::TranslationPlane,
            _ => return None,
        })
    }
}

/// One segment of a demonstration, as the segments file gives it (demonstration frame).
#[derive(Debug, Clone, PartialEq)]
pub struct DemoSegment {
    pub kind: SegmentKind,
    pub t0: f64,
    pub t1: f64,
    pub start: Pose,
    pub end: Pose,
    /// The fitted axis (point, direction) of a patterned rotation.
    pub axis: Option<(DVec3, DVec3)>,
    /// The fitted plane's normal of a patterned translation in a plane.
    pub normal: Option<DVec3>,
}

#[derive(Deserialize)]
struct SegmentsFile {
    format: String,
    version: u32,
    segments: Vec<SegmentRaw>,
}

#[derive(Deserialize)]
struct SegmentRaw {
    t0: f64,
    t1: f64,
    #[serde(rename = "type")]
    kind: String,
    start: PoseRaw,
    end: PoseRaw,
    #[serde(default)]
    geometry: serde_json::Value,
}

#[derive(Deserialize)]
struct PoseRaw {
    position: [f64; 3],
    quaternion_wxyz: [f64; 4],
}

/// The format name and version of segments files this reads.
pub const SEGMENTS_FORMAT: &str = "multiskill.segments";
pub const SEGMENTS_VERSION: u32 = 1;

/// Reads a segments file's text: every field checked, an error naming it (`segments[2].end`).
pub fn read_segments(text: &str) -> Result<Vec<DemoSegment>, String> {
    let raw: SegmentsFile = serde_json::from_str(text).map_err(|e| format!("not a segments file: {e}"))?;
    if raw.format != SEGMENTS_FORMAT {
        return Err(format!("format: is \"{}\", expected \"{SEGMENTS_FORMAT}\"", raw.format));
    }
    if raw.version != SEGMENTS_VERSION {
        return Err(format!("version: is {}, this reads version {SEGMENTS_VERSION}", raw.version));
    }
    let pose = |p: &PoseRaw, field: String| -> Result<Pose, String> {
        let t = DVec3::from_array(p.position);
        let [w, x, y, z] = p.quaternion_wxyz;
        let q = DQuat::from_xyzw(x, y, z, w);
        if !t.is_finite() || !q.is_finite() || (q.length() - 1.0).abs() > 1e-3 {
            return Err(format!("{field}: needs a finite position and a unit quaternion (w, x, y, z)"));
        }
        if t.abs().max_element() > MAX_LENGTH_M {
            return Err(format!("{field}.position: a coordinate beyond {MAX_LENGTH_M:e} m"));
        }
        Ok(Pose::from_parts(t, q.normalize()))
    };
    let vec3 = |v: &serde_json::Value, field: String| -> Result<DVec3, String> {
        let a: Option<Vec<f64>> = v.as_array().map(|a| a.iter().filter_map(|x| x.as_f64()).collect());
        match a {
            Some(a) if a.len() == 3 && a.iter().all(|x| x.is_finite()) => Ok(DVec3::new(a[0], a[1], a[2])),
            _ => Err(format!("{field}: must be three finite numbers")),
        }
    };
    let mut out = Vec::with_capacity(raw.segments.len());
    for (i, s) in raw.segments.iter().enumerate() {
        let f = |x: &str| format!("segments[{i}].{x}");
        let kind = SegmentKind::parse(&s.kind).ok_or_else(|| format!("{}: unknown type \"{}\"", f("type"), s.kind))?;
        if !(s.t0.is_finite() && s.t1.is_finite() && s.t1 >= s.t0) {
            return Err(format!("{}: needs finite t0 <= t1", f("t1")));
        }
        let g = &s.geometry;
        let axis = match kind {
            SegmentKind::RotationAxis => {
                let a = &g["axis"];
                let d = vec3(&a["direction"], f("geometry.axis.direction"))?;
                if d.length() < 1e-9 {
                    return Err(format!("{}: must not be zero", f("geometry.axis.direction")));
                }
                let point = vec3(&a["point"], f("geometry.axis.point"))?;
                if point.abs().max_element() > MAX_LENGTH_M {
                    return Err(format!("{}: a coordinate beyond {MAX_LENGTH_M:e} m", f("geometry.axis.point")));
                }
                Some((point, d.normalize()))
            }
            _ => None,
        };
        let normal = match kind {
            SegmentKind::TranslationPlane => {
                let n = vec3(&g["plane"]["normal"], f("geometry.plane.normal"))?;
                if n.length() < 1e-9 {
                    return Err(format!("{}: must not be zero", f("geometry.plane.normal")));
                }
                Some(n.normalize())
            }
            _ => None,
        };
        out.push(DemoSegment { kind, t0: s.t0, t1: s.t1, start: pose(&s.start, f("start"))?, end: pose(&s.end, f("end"))?, axis, normal });
    }
    if out.iter().all(|s| s.kind == SegmentKind::Stationary) {
        return Err("segments: none that moves (all stationary, or none at all)".into());
    }
    Ok(out)
}

/// One carry of a relocation: the constraint it keeps (None: free) and the palm pose it
/// ends at, orientation included (a constrained attractor; the last is the task's target).
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    pub constraint: Option<HandConstraint>,
    pub end: Pose,
}

/// Why a relocation cannot respect its constraint: the target is off it.
fn off(what: &str, d: f64, a: f64) -> String {
    format!("the target is {:.1} mm and {:.2}° off the {what} constraint", d * 1e3, a.to_degrees())
}

/// The carries of a relocation from `from` to (`to`, `to_orientation`), for a constraint
/// given directly or a demonstration's `segments`, within the task's tolerances. `Err`: the
/// target breaks the constraint (a sentence).
pub fn pieces(spec: &ConstraintSpec, segments: Option<&[DemoSegment]>, from: &Pose, to: DVec3, to_orientation: Option<DQuat>, task: &Task) -> Result<Vec<Piece>, String> {
    let held = to_orientation.unwrap_or(from.rotation);
    let last = |c: HandConstraint| -> Result<Vec<Piece>, String> {
        // The target projected on the manifold; it must meet the task.
        let end = project(&c, &Pose::from_parts(to, held));
        let (d, a) = ((end.translation - to).length(), to_orientation.map_or(0.0, |o| rotation_angle_between(o, end.rotation)));
        if d > task.tolerance || a > task.angular_tolerance {
            return Err(off(c.kind(), d, a));
        }
        Ok(vec![Piece { constraint: Some(c), end }])
    };
    match spec {
        ConstraintSpec::Free => Ok(vec![Piece { constraint: None, end: Pose::from_parts(to, held) }]),
        ConstraintSpec::Orientation => last(HandConstraint::orientation(from.rotation)),
        ConstraintSpec::Line => {
            if (to - from.translation).length() < task.tolerance {
                return last(HandConstraint::orientation(from.rotation));
            }
            last(HandConstraint::line(from.rotation, from.translation, to - from.translation)?)
        }
        ConstraintSpec::Plane { normal } => last(HandConstraint::plane(from.rotation, from.translation, *normal)?),
        ConstraintSpec::Position => {
            if to_orientation.is_none() {
                return Err("a rotation-only relocation (constraint = \"position\") needs the target's orientation, to.orientation_rpy_deg".into());
            }
            last(HandConstraint::position(from.translation, from.rotation))
        }
        ConstraintSpec::Axis { point, direction } => last(HandConstraint::axis(*from, *point, *direction)?),
        ConstraintSpec::Demonstration(_) => {
            let segs = segments.ok_or("the demonstration's segments were not read")?;
            demonstrated(segs, from, to, to_orientation, task)
        }
    }
}

/// The nearest pose to `pose` on the manifold of `c` (its coordinates' pose).
fn project(c: &HandConstraint, pose: &Pose) -> Pose {
    let mut x = [0.0; 3];
    c.coords(pose, &mut x);
    c.pose(&x[..c.dims()])
}

/// The demonstration's moving segments as the carries they ask for. A run of translation
/// segments with no hold between them (a translation, a line piece, a plane piece, ...) is
/// one translation: the segmentation cuts any smooth carry into the straight or flat pieces
/// its fits find, but a pattern the person meant (painting a line) is one they start and end
/// at rest, or next to a turn; a pattern inside a continuous carry is incidental, and keeping
/// it would forbid every way around an obstacle the demonstration never saw (Fig. 17). The
/// translation-only constraint (the orientation held) is what such a run shares.
fn deliberate(segs: &[DemoSegment]) -> Vec<DemoSegment> {
    let translating = |k: SegmentKind| matches!(k, SegmentKind::Translation | SegmentKind::TranslationLine | SegmentKind::TranslationPlane);
    let mut out: Vec<DemoSegment> = Vec::new();
    let mut in_run = false;
    for s in segs {
        if s.kind == SegmentKind::Stationary {
            in_run = false;
            continue;
        }
        match out.last_mut() {
            Some(last) if in_run && translating(last.kind) && translating(s.kind) => {
                *last = DemoSegment { kind: SegmentKind::Translation, t1: s.t1, end: s.end, axis: None, normal: None, ..last.clone() };
            }
            _ => out.push(s.clone()),
        }
        in_run = true;
    }
    out
}

/// The demonstration mapped onto the new task: a turn about the vertical that aligns the
/// demonstration's overall horizontal direction with the task's, a uniform scale of its
/// length, and the rest of the gap to the target spread over the segments by their share of
/// the demonstrated travel (so the last segment ends at the target). Rotations are the
/// demonstration's, relative to its start, turned likewise. Each moving segment becomes one
/// piece whose constraint is the segment's, re-fitted on the mapped ends.
fn demonstrated(segs: &[DemoSegment], from: &Pose, to: DVec3, to_orientation: Option<DQuat>, task: &Task) -> Result<Vec<Piece>, String> {
    let moving = deliberate(segs);
    let (d0, dn) = (moving[0].start, moving[moving.len() - 1].end);
    let (dv, tv) = (dn.translation - d0.translation, to - from.translation);
    let horizontal = |v: DVec3| DVec3::new(v.x, v.y, 0.0);
    let turn = if horizontal(dv).length() > 1e-3 && horizontal(tv).length() > 1e-3 {
        let (a, b) = (horizontal(dv).normalize(), horizontal(tv).normalize());
        a.cross(b).z.atan2(a.dot(b))
    } else {
        0.0
    };
    let rz = DQuat::from_rotation_z(turn);
    let scale = if dv.length() > 1e-3 && tv.length() > 1e-3 { tv.length() / dv.length() } else { 1.0 };
    let travel: Vec<f64> = moving.iter().map(|s| (s.end.translation - s.start.translation).length()).collect();
    let total: f64 = travel.iter().sum::<f64>().max(1e-12);
    let gap = to - (from.translation + rz * (dv * scale));
    let map_point = |p: DVec3, share: f64| from.translation + rz * ((p - d0.translation) * scale) + gap * share;
    let map_rotation = |r: DQuat| rz * (r * d0.rotation.inverse()) * rz.inverse() * from.rotation;

    let mut out = Vec::with_capacity(moving.len());
    let mut start = *from;
    let mut share = 0.0;
    for (k, s) in moving.iter().enumerate() {
        share += travel[k] / total;
        let is_last = k + 1 == moving.len();
        let end_point = if is_last { to } else { map_point(s.end.translation, share) };
        let c = match s.kind {
            SegmentKind::Free => None,
            SegmentKind::Translation => Some(HandConstraint::orientation(start.rotation)),
            SegmentKind::TranslationLine => Some(if (end_point - start.translation).length() < task.tolerance {
                HandConstraint::orientation(start.rotation)
            } else {
                HandConstraint::line(start.rotation, start.translation, end_point - start.translation)?
            }),
            SegmentKind::TranslationPlane => Some(HandConstraint::plane(start.rotation, start.translation, rz * s.normal.expect("read with its plane"))?),
            SegmentKind::Rotation => Some(HandConstraint::position(start.translation, start.rotation)),
            SegmentKind::RotationAxis => {
                // The axis as the demonstration had it from the hand, in the world frame
                // turned as the mapping turns (rotations and their axes alike; the lever arm
                // is not scaled: it is the object's own).
                let (p, d) = s.axis.expect("read with its axis");
                Some(HandConstraint::axis(start, start.translation + rz * (p - s.start.translation), rz * d)?)
            }
            SegmentKind::Stationary => unreachable!("filtered"),
        };
        let rotation = match s.kind {
            SegmentKind::Rotation | SegmentKind::RotationAxis | SegmentKind::Free => {
                if is_last {
                    to_orientation.unwrap_or(map_rotation(s.end.rotation))
                } else {
                    map_rotation(s.end.rotation)
                }
            }
            _ => start.rotation,
        };
        let want = Pose::from_parts(if matches!(s.kind, SegmentKind::Rotation) { start.translation } else { end_point }, rotation);
        let end = match &c {
            Some(c) => project(c, &want),
            None => want,
        };
        if is_last {
            let (d, a) = ((end.translation - to).length(), to_orientation.map_or(0.0, |o| rotation_angle_between(o, end.rotation)));
            if d > task.tolerance || a > task.angular_tolerance {
                let kind = c.as_ref().map_or("free", |c| c.kind());
                return Err(off(&format!("demonstration's last ({kind})"), d, a));
            }
        }
        out.push(Piece { constraint: c, end });
        start = end;
    }
    Ok(out)
}

/// Plans a relocation: the holding posture at `from` (the start standing, the arm's IK),
/// then each piece's carry in turn, from where the last ended, by Algorithm 1 with the carry
/// skill alone (the body holds: a balance motion would turn the hand with the trunk). The
/// held object collides throughout; every configuration keeps its piece's constraint;
/// `extra` constraints hold throughout. One time limit covers all pieces.
#[allow(clippy::too_many_arguments)]
pub fn plan_relocation(ctx: &Context, standing: &State, reloc: &Relocation, pieces: &[Piece], task: &Task, settings: &PlannerSettings, extra: &[Arc<dyn Constraint>], stop: &StopCondition) -> PlanResult {
    let t0 = std::time::Instant::now();
    let stop = stop.clone().with_time_limit(settings.time_limit);
    let arm = if reloc.hand == Hand::Left { LimbName::LeftArm } else { LimbName::RightArm };
    let mut stats = PlanStats::default();
    let unsolved = |status: Status, stats: PlanStats, q: &[f64]| PlanResult::unsolved(status, stats, settings.clone(), q);
    let hold = match holding_posture(ctx, standing, arm, &reloc.from) {
        Ok(h) => h,
        Err(why) => return unsolved(Status::HoldOutOfReach(why), stats, &standing.q),
    };
    let mut checks: Vec<Arc<dyn Constraint>> = extra.to_vec();
    if let Some(o) = &reloc.object {
        checks.push(Arc::new(HeldObject::new(&ctx.humanoid, ctx.scene.clone(), arm, o.clone(), &hold.q)));
    }
    {
        let mut checker = Checker::new(&ctx.humanoid, &ctx.scene).with_constraints(checks.iter().cloned());
        if let Err(r) = checker.check_in_mode(&hold.q, hold.mode) {
            return unsolved(Status::InfeasibleStart(r), stats, &hold.q);
        }
    }
    let mut motions: Vec<Arc<dyn Motion>> = Vec::new();
    let mut edges = Vec::new();
    let mut state = hold.clone();
    for (k, piece) in pieces.iter().enumerate() {
        let goal = Goal {
            target: piece.end.translation,
            orientation: Some(piece.end.rotation),
            tolerance: task.tolerance,
            angular_tolerance: task.angular_tolerance,
            hand: Some(arm),
            constraints: piece
                .constraint
                .iter()
                .map(|c| Arc::new(HandConstraintCheck::new(&ctx.humanoid, arm, c.clone(), task.tolerance, task.angular_tolerance)) as Arc<dyn Constraint>)
                .collect(),
        };
        let skill: Arc<dyn Skill> = match &piece.constraint {
            Some(c) => Arc::new(Carry::new(arm, ReachSettings::default(), c.clone())),
            None => Arc::new(Reach::new(arm, ReachSettings::default())),
        };
        let mut problem = Problem::new(ctx.clone(), state.clone(), goal).with_skills(vec![skill]);
        problem.constraints = checks.clone();
        let piece_settings = PlannerSettings { mobility: false, seed: settings.seed.wrapping_add(k as u64), time_limit: f64::INFINITY, ..settings.clone() };
        let r = MultiSkill::new(piece_settings).solve(&problem, &stop);
        add_stats(&mut stats, &r.stats);
        if r.status != Status::Solved {
            stats.time_total = t0.elapsed();
            return unsolved(r.status, stats, &hold.q);
        }
        let end = r.skills.last().expect("a solved plan has motions").motion.base().end.clone();
        motions.extend(r.skills.into_iter().map(|s| s.motion));
        edges = r.rrt_edges;
        state = State { q: end, t: 0.0, mode: state.mode };
    }
    stats.time_total = t0.elapsed();
    PlanResult { status: Status::Solved, skills: in_sequence(motions), stats, settings: settings.clone(), rrt_edges: edges, start: hold.q }
}

/// The standing posture with the arm's palm at `from` (its IK): where a relocation starts.
pub fn holding_posture(ctx: &Context, standing: &State, arm: LimbName, from: &Pose) -> Result<State, String> {
    let reach = Reach::new(arm, ReachSettings::default());
    let p = reach.target_param(from.translation, Some(from.rotation), None).map_err(|e| e.to_string())?;
    let m = reach.instantiate(ctx, standing, &p).map_err(|e| e.describe(&ctx.humanoid))?;
    let mut q = standing.q.clone();
    m.eval(1.0, &mut q).map_err(|e| e.describe(&ctx.humanoid))?;
    let palm = ctx.humanoid.frame_pose_of(&q, ctx.humanoid.limb(arm).end_frame);
    let (d, a) = ((palm.translation - from.translation).length(), rotation_angle_between(palm.rotation, from.rotation));
    if d > 1e-4 || a > 1e-3 {
        return Err(format!("the arm reaches {:.1} mm and {:.2}° short of the holding pose", d * 1e3, a.to_degrees()));
    }
    Ok(State { q, t: 0.0, mode: standing.mode })
}

fn add_stats(total: &mut PlanStats, s: &PlanStats) {
    total.expansions += s.expansions;
    total.rrt_nodes += s.rrt_nodes;
    total.motions_tried += s.motions_tried;
    total.motions_valid += s.motions_valid;
    total.collision_checks += s.collision_checks;
    total.mobility_expansions += s.mobility_expansions;
    total.manipulation_expansions += s.manipulation_expansions;
    total.reach_checks += s.reach_checks;
    total.landmarks_guided += s.landmarks_guided;
    total.landmarks_uniform += s.landmarks_uniform;
    total.hint_motions += s.hint_motions;
    total.hint_memos += s.hint_memos;
    total.time_mobility += s.time_mobility;
    total.time_manipulation += s.time_manipulation;
    total.time_post += s.time_post;
    total.tree_states += s.tree_states;
    total.recheck_failures += s.recheck_failures;
}

/// The largest turn of the palm away from its start orientation over a plan's trajectory
/// sampled at `fps` (rad): the object's tilt in a relocation that holds its orientation.
pub fn max_turn(ctx: &Context, result: &PlanResult, arm: LimbName, fps: f64) -> f64 {
    let h = &*ctx.humanoid;
    let frame = h.limb(arm).end_frame;
    let r0 = h.frame_pose_of(&result.start, frame).rotation;
    let (_, qs) = result.trajectory(fps);
    qs.iter().map(|q| rotation_angle_between(r0, h.frame_pose_of(q, frame).rotation)).fold(0.0, f64::max)
}
