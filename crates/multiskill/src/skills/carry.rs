//! Carrying under a hand constraint (paper §4.3, DESIGN §9): a reach whose hand keeps a
//! constraint while it moves, such as its orientation held (a cup of water), the palm on a
//! line or in a plane, the palm held while the hand turns, or a turn about a fixed axis (a
//! handle). Its parameter is a point of the constraint's manifold (the manifold's
//! coordinates and the orbit angle), and its motions interpolate those coordinates. Every
//! landmark the reaching search draws, every steered landmark and every sample of every
//! motion therefore respects the constraint by construction: the planner's RRT needs no
//! projection step. [`HandConstraintCheck`] checks it again on the configurations
//! (certification), and [`HeldObject`] makes the carried object collide.

use std::sync::Arc;

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use smallvec::SmallVec;

use super::{minimum_jerk, seed_blend, solve_sample, Context, Goal, Motion, MotionBase, Param, ParamDecl, ParamSpace, Reach, ReachSettings, Skill, SkillFailure, SkillKind, State};
use crate::collision::Workspace;
use crate::ik::subproblems::wrap_angle;
use crate::ik::{IkTarget, OrbitChoice};
use crate::math::{rotation_angle_between, DQuat, DVec3, Pose};
use crate::model::{Humanoid, IkKind, LimbName};
use crate::obstacle::Obstacle;
use crate::scene::Scene;
use crate::validity::{Constraint, Mode};

/// A constraint on the hand's (palm frame's) world pose while it carries something, with the
/// coordinates of the poses that respect it.
#[derive(Debug, Clone, PartialEq)]
pub enum HandConstraint {
    /// Translation only: the orientation held at `rotation`; coordinates (x, y, z).
    Orientation { rotation: DQuat },
    /// Patterned translation along a line (and the orientation held); coordinate u:
    /// `point + u · direction`.
    Line { rotation: DQuat, point: DVec3, direction: DVec3 },
    /// Patterned translation in a plane (and the orientation held); coordinates (a, b) on
    /// the plane's axes `u`, `v` (made from the normal).
    Plane { rotation: DQuat, point: DVec3, normal: DVec3, u: DVec3, v: DVec3 },
    /// Rotation only: the palm held at `position`; coordinates the rotation vector r of the
    /// hand's rotation exp(r) · `reference` (world frame).
    Position { position: DVec3, reference: DQuat },
    /// Patterned rotation about a fixed axis (the line through `point` along `direction`):
    /// the pose `reference` turned by θ about it; coordinate θ (rad).
    Axis { reference: Pose, point: DVec3, direction: DVec3 },
}

/// Unit vector or why not.
fn unit(v: DVec3, what: &str) -> Result<DVec3, String> {
    let n = v.length();
    if !(n.is_finite() && n > 1e-9) {
        return Err(format!("{what} must be a finite nonzero vector, got {:?}", v.to_array()));
    }
    Ok(v / n)
}

/// The rotation's twist about `axis` (unit), radians in (−π, π] (swing–twist decomposition).
fn twist_about(q: DQuat, axis: DVec3) -> f64 {
    let q = if q.w < 0.0 { -q } else { q };
    wrap_angle(2.0 * DVec3::new(q.x, q.y, q.z).dot(axis).atan2(q.w))
}

impl HandConstraint {
    pub fn orientation(rotation: DQuat) -> HandConstraint {
        HandConstraint::Orientation { rotation: rotation.normalize() }
    }
    pub fn line(rotation: DQuat, point: DVec3, direction: DVec3) -> Result<HandConstraint, String> {
        Ok(HandConstraint::Line { rotation: rotation.normalize(), point, direction: unit(direction, "the line's direction")? })
    }
    pub fn plane(rotation: DQuat, point: DVec3, normal: DVec3) -> Result<HandConstraint, String> {
        let normal = unit(normal, "the plane's normal")?;
        let u = normal.any_orthonormal_vector();
        let v = normal.cross(u);
        Ok(HandConstraint::Plane { rotation: rotation.normalize(), point, normal, u, v })
    }
    pub fn position(position: DVec3, reference: DQuat) -> HandConstraint {
        HandConstraint::Position { position, reference: reference.normalize() }
    }
    pub fn axis(reference: Pose, point: DVec3, direction: DVec3) -> Result<HandConstraint, String> {
        Ok(HandConstraint::Axis { reference, point, direction: unit(direction, "the axis' direction")? })
    }

    /// The name of the constraint's kind, as segment types and scene files spell it.
    pub fn kind(&self) -> &'static str {
        match self {
            HandConstraint::Orientation { .. } => "orientation",
            HandConstraint::Line { .. } => "line",
            HandConstraint::Plane { .. } => "plane",
            HandConstraint::Position { .. } => "position",
            HandConstraint::Axis { .. } => "axis",
        }
    }

    /// How many coordinates the manifold has.
    pub fn dims(&self) -> usize {
        match self {
            HandConstraint::Orientation { .. } | HandConstraint::Position { .. } => 3,
            HandConstraint::Line { .. } | HandConstraint::Axis { .. } => 1,
            HandConstraint::Plane { .. } => 2,
        }
    }

    /// Whether the constraint fixes the hand's orientation (a 5-DOF arm cannot keep one).
    pub fn fixes_orientation(&self) -> bool {
        !matches!(self, HandConstraint::Position { .. })
    }

    /// The world pose at coordinates `c` (`dims()` values).
    pub fn pose(&self, c: &[f64]) -> Pose {
        match self {
            HandConstraint::Orientation { rotation } => Pose::from_parts(DVec3::new(c[0], c[1], c[2]), *rotation),
            HandConstraint::Line { rotation, point, direction } => Pose::from_parts(*point + *direction * c[0], *rotation),
            HandConstraint::Plane { rotation, point, u, v, .. } => Pose::from_parts(*point + *u * c[0] + *v * c[1], *rotation),
            HandConstraint::Position { position, reference } => Pose::from_parts(*position, DQuat::from_scaled_axis(DVec3::new(c[0], c[1], c[2])) * *reference),
            HandConstraint::Axis { reference, point, direction } => {
                let r = DQuat::from_axis_angle(*direction, c[0]);
                Pose::from_parts(*point + r * (reference.translation - *point), r * reference.rotation)
            }
        }
    }

    /// The coordinates of the manifold's pose nearest `pose` (its projection), into `out`.
    pub fn coords(&self, pose: &Pose, out: &mut [f64]) {
        let t = pose.translation;
        match self {
            HandConstraint::Orientation { .. } => out[..3].copy_from_slice(&t.to_array()),
            HandConstraint::Line { point, direction, .. } => out[0] = (t - *point).dot(*direction),
            HandConstraint::Plane { point, u, v, .. } => {
                out[0] = (t - *point).dot(*u);
                out[1] = (t - *point).dot(*v);
            }
            HandConstraint::Position { reference, .. } => {
                let mut r = pose.rotation * reference.inverse();
                if r.w < 0.0 {
                    r = -r;
                }
                out[..3].copy_from_slice(&r.to_scaled_axis().to_array());
            }
            HandConstraint::Axis { reference, direction, .. } => out[0] = twist_about(pose.rotation * reference.rotation.inverse(), *direction),
        }
    }

    /// How far `pose` is from the manifold: the palm's distance (m) and the hand's rotation
    /// (rad) to its projection.
    pub fn violation(&self, pose: &Pose) -> (f64, f64) {
        let mut c = [0.0; 3];
        self.coords(pose, &mut c);
        let p = self.pose(&c[..self.dims()]);
        ((p.translation - pose.translation).length(), rotation_angle_between(p.rotation, pose.rotation))
    }

    /// Metres per unit of each coordinate for the landmark metric: 1 for positions, `turn`
    /// (metres per radian) for rotations.
    fn scale(&self, turn: f64) -> f64 {
        match self {
            HandConstraint::Position { .. } => turn,
            HandConstraint::Axis { reference, point, direction } => {
                // A turn about the axis moves the palm by its lever arm, and turns the hand.
                let lever = (reference.translation - *point).reject_from(*direction).length();
                lever + turn
            }
            _ => 1.0,
        }
    }
}

/// Carry with one arm under a [`HandConstraint`]. Parameter: the manifold's coordinates and
/// ψ (the final orbit angle; NaN: the feasible one nearest the current), world frame. The
/// hand goes from its start coordinates to the parameter's linearly (minimum-jerk in time),
/// IK at every sample, the orbit angle linearly. The start posture must respect the
/// constraint (its projection is where the motion starts).
pub struct Carry {
    reach: Reach,
    constraint: Arc<HandConstraint>,
    name: String,
    space: ParamSpace,
}

impl Carry {
    pub fn new(arm: LimbName, settings: ReachSettings, constraint: HandConstraint) -> Carry {
        let reach = Reach::new(arm, settings);
        let big = 1e3;
        let pi = std::f64::consts::PI;
        let d = |name, unit, lower, upper| ParamDecl { name, unit, lower, upper };
        let mut params = match &constraint {
            HandConstraint::Orientation { .. } => vec![d("x", "m", -big, big), d("y", "m", -big, big), d("z", "m", -big, big)],
            HandConstraint::Line { .. } => vec![d("u", "m along the line", -big, big)],
            HandConstraint::Plane { .. } => vec![d("a", "m on the plane", -big, big), d("b", "m on the plane", -big, big)],
            HandConstraint::Position { .. } => vec![d("rx", "rad", -pi, pi), d("ry", "rad", -pi, pi), d("rz", "rad", -pi, pi)],
            HandConstraint::Axis { .. } => vec![d("theta", "rad about the axis", -big, big)],
        };
        params.push(d("psi", "rad (NaN: automatic)", -pi, pi));
        let name = format!("carry_{}", if arm == LimbName::LeftArm { "left" } else { "right" });
        Carry { reach, constraint: Arc::new(constraint), name, space: ParamSpace { params } }
    }

    pub fn arm(&self) -> LimbName {
        self.reach.arm
    }

    pub fn constraint(&self) -> &HandConstraint {
        &self.constraint
    }

    /// Metres per radian of hand rotation in the landmark metric: the reach's rotation weight
    /// × the arm length.
    fn turn(&self, ctx: &Context) -> f64 {
        self.reach.settings.rotation_weight * ctx.ik.chain(self.reach.arm).length()
    }

    fn psi_per_radian(&self, ctx: &Context) -> f64 {
        self.reach.settings.psi_weight * ctx.ik.chain(self.reach.arm).length()
    }

    /// The parameter of a world pose: its projection's coordinates and `psi`.
    pub fn param_of_pose(&self, pose: &Pose, psi: f64) -> Param {
        let n = self.constraint.dims();
        let mut v: SmallVec<[f64; 8]> = SmallVec::from_elem(0.0, n + 1);
        self.constraint.coords(pose, &mut v[..n]);
        v[n] = psi;
        Param::new(&v)
    }

    /// The declared ranges (`ParamSpace::check`), the orbit angle also NaN (automatic).
    fn check_param(&self, p: &Param) -> Result<(), SkillFailure> {
        let mut q = p.clone(); // inline: no allocation
        if let Some(psi) = q.last_mut().filter(|v| v.is_nan()) {
            *psi = 0.0;
        }
        self.space.check(&q).map_err(|e| match e {
            SkillFailure::BadParam(m) => SkillFailure::BadParam(format!("{}: {m}", self.name)),
            other => other,
        })
    }
}

impl Skill for Carry {
    fn name(&self) -> &str {
        &self.name
    }
    fn kind(&self) -> SkillKind {
        SkillKind::Manipulation
    }
    fn explorative(&self) -> bool {
        true
    }
    fn param_space(&self) -> &ParamSpace {
        &self.space
    }

    /// The goal's pose projected on the manifold, when the projection meets the goal (a
    /// goal off the manifold cannot be carried to). A goal without an orientation takes the
    /// manifold's at its position.
    fn goal_param(&self, _ctx: &Context, _state: &State, goal: &Goal) -> Option<Param> {
        if !goal.allows(self.reach.arm) {
            return None;
        }
        self.target_param(goal.target, goal.orientation, None).ok().filter(|p| {
            let n = self.constraint.dims();
            goal.met_by(&self.constraint.pose(&p[..n])).is_ok() || goal.orientation.is_none() && (self.constraint.pose(&p[..n]).translation - goal.target).length() <= goal.tolerance
        })
    }

    fn target_param(&self, target: DVec3, orientation: Option<DQuat>, psi: Option<f64>) -> Result<Param, SkillFailure> {
        if !target.is_finite() || orientation.is_some_and(|o| !o.is_finite()) || psi.is_some_and(|v| !v.is_finite()) {
            return Err(SkillFailure::BadParam("the target, its orientation and psi must be finite".into()));
        }
        let rotation = orientation.unwrap_or(match &*self.constraint {
            HandConstraint::Orientation { rotation } | HandConstraint::Line { rotation, .. } | HandConstraint::Plane { rotation, .. } => *rotation,
            HandConstraint::Position { reference, .. } => *reference,
            HandConstraint::Axis { reference, .. } => reference.rotation,
        });
        Ok(self.param_of_pose(&Pose::from_parts(target, rotation), psi.unwrap_or(f64::NAN)))
    }

    fn landmark_of(&self, ctx: &Context, q: &[f64], _goal: Option<&Goal>) -> Param {
        let h = &*ctx.humanoid;
        let palm = h.frame_pose_of(q, h.limb(self.reach.arm).end_frame);
        let psi = ctx.ik.orbit_angle_for(self.reach.arm, q, false).unwrap_or(0.0);
        self.param_of_pose(&palm, psi)
    }

    /// The coordinates' distance in metres (rotations × the metric's metres per radian) plus
    /// the orbit angles' difference, weighted as the reach weighs it.
    fn param_distance(&self, ctx: &Context, a: &Param, b: &Param) -> f64 {
        let n = self.constraint.dims();
        let scale = self.constraint.scale(self.turn(ctx));
        let d2: f64 = a[..n].iter().zip(&b[..n]).map(|(x, y)| (x - y) * (x - y)).sum();
        let psi = |p: &Param| if p[n].is_finite() { p[n] } else { 0.0 };
        scale * d2.sqrt() + self.psi_per_radian(ctx) * wrap_angle(psi(a) - psi(b)).abs()
    }

    fn steer(&self, ctx: &Context, from: &Param, to: &Param, step: f64) -> Param {
        let n = self.constraint.dims();
        let d = self.param_distance(ctx, from, to);
        let frac = if d > step { step / d } else { 1.0 };
        let mut out = from.clone();
        for i in 0..n {
            out[i] = from[i] + frac * (to[i] - from[i]);
        }
        // An automatic orbit angle stays automatic (the IK takes the feasible one nearest).
        out[n] = if to[n].is_nan() || from[n].is_nan() { f64::NAN } else { wrap_angle(from[n] + frac * wrap_angle(to[n] - from[n])) };
        out
    }

    fn effector_frame(&self, ctx: &Context) -> Option<usize> {
        Some(ctx.humanoid.limb(self.reach.arm).end_frame)
    }

    fn perturb(&self, ctx: &Context, p: &Param, sigma: f64, rng: &mut ChaCha8Rng) -> Param {
        let n = self.constraint.dims();
        let scale = self.constraint.scale(self.turn(ctx));
        let mut out = p.clone();
        for v in out.iter_mut().take(n) {
            *v += sigma / scale * super::standard_normal(rng);
        }
        if out[n].is_finite() {
            out[n] = wrap_angle(out[n] + sigma / self.psi_per_radian(ctx) * super::standard_normal(rng));
        }
        out
    }

    fn applicable(&self, ctx: &Context, state: &State) -> bool {
        self.reach.applicable(ctx, state) && !(self.constraint.fixes_orientation() && ctx.ik.chain(self.reach.arm).kind == IkKind::Arm5)
    }

    /// A landmark uniform over the part of the manifold within the arm's reach of the
    /// shoulder (positions), or over the turns (rotations), and a uniform orbit angle.
    fn sample(&self, ctx: &Context, state: &State, _goal: &Goal, rng: &mut ChaCha8Rng) -> Param {
        let (shoulder, reach, _) = self.reach.shoulder(ctx, &state.q);
        let pi = std::f64::consts::PI;
        let n = self.constraint.dims();
        let mut v: SmallVec<[f64; 8]> = SmallVec::from_elem(0.0, n + 1);
        let ball = |rng: &mut ChaCha8Rng| loop {
            let p = DVec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            if p.length_squared() <= 1.0 {
                break p;
            }
        };
        match &*self.constraint {
            HandConstraint::Orientation { .. } => v[..3].copy_from_slice(&(shoulder + ball(rng) * reach).to_array()),
            HandConstraint::Line { point, direction, .. } => {
                // The chord of the reach ball on the line (around the nearest point if none).
                let c = (shoulder - *point).dot(*direction);
                let off2 = (*point + *direction * c - shoulder).length_squared();
                let half = (reach * reach - off2).max(0.0).sqrt().max(0.1 * reach);
                v[0] = c + rng.random_range(-half..half);
            }
            HandConstraint::Plane { point, normal, u, v: w, .. } => {
                // The disc where the plane cuts the reach ball.
                let foot = shoulder - *normal * (shoulder - *point).dot(*normal);
                let r = (reach * reach - (shoulder - foot).length_squared()).max(0.0).sqrt().max(0.1 * reach);
                let (a0, b0) = ((foot - *point).dot(*u), (foot - *point).dot(*w));
                let (a, b) = loop {
                    let (a, b): (f64, f64) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                    if a * a + b * b <= 1.0 {
                        break (a, b);
                    }
                };
                v[0] = a0 + a * r;
                v[1] = b0 + b * r;
            }
            HandConstraint::Position { .. } => v[..3].copy_from_slice(&(ball(rng) * pi).to_array()),
            HandConstraint::Axis { .. } => v[0] = rng.random_range(-pi..pi),
        }
        // The orbit angle automatic: a held orientation leaves the elbow a narrow band of
        // feasible angles, which a uniform draw would mostly miss.
        v[n] = f64::NAN;
        Param::new(&v)
    }

    fn instantiate(&self, ctx: &Context, state: &State, p: &Param) -> Result<Box<dyn Motion>, SkillFailure> {
        self.check_param(p)?;
        if !self.applicable(ctx, state) {
            return Err(SkillFailure::NotApplicable(format!("mode {} has no supporting foot, or the arm cannot hold an orientation", state.mode)));
        }
        let h = &*ctx.humanoid;
        let arm = self.reach.arm;
        let n = self.constraint.dims();
        let (shoulder, reach, t_w_base) = self.reach.shoulder(ctx, &state.q);
        let end_frame = h.limb(arm).end_frame;
        let start = h.frame_pose_of(&state.q, end_frame);
        let mut c0 = [0.0; 3];
        self.constraint.coords(&start, &mut c0);
        let mut c1 = [0.0; 3];
        c1[..n].copy_from_slice(&p[..n]);
        let goal_w = self.constraint.pose(&c1[..n]);
        if (goal_w.translation - shoulder).length() > reach * (1.0 + self.reach.settings.range_margin) {
            return Err(SkillFailure::NotApplicable(format!(
                "the target is {:.3} m from the shoulder, beyond the arm's reach of {:.3} m",
                (goal_w.translation - shoulder).length(),
                reach
            )));
        }
        let psi = p[n];
        let psi0 = ctx.ik.orbit_angle_for(arm, &state.q, false).unwrap_or(0.0);
        let orbit = if psi.is_nan() { OrbitChoice::Intervals { preferred: psi0 } } else { OrbitChoice::Fixed(psi) };
        let mut q1 = state.q.clone();
        let target_b = IkTarget::Pose(t_w_base.inverse() * goal_w);
        let sol = ctx.ik.solve(h, arm, &target_b, orbit, &mut q1).map_err(|failure| SkillFailure::Ik { s: 1.0, failure })?;
        let psi1 = sol.psi.unwrap_or(psi0);
        let end = h.frame_pose_of(&q1, end_frame);
        let dist = (end.translation - start.translation).length();
        let angle = rotation_angle_between(start.rotation, end.rotation);
        let length = dist + self.reach.settings.rotation_weight * reach * angle;
        let duration = (length / (self.reach.settings.hand_speed * reach)).max(self.reach.settings.min_duration);
        Ok(Box::new(CarryMotion {
            base: MotionBase::from_state(ctx, self.name.clone(), p.clone(), state, q1, state.mode, duration, length),
            arm,
            constraint: self.constraint.clone(),
            base_inverse: t_w_base.inverse(),
            c0,
            c1,
            psi0,
            dpsi: wrap_angle(psi1 - psi0),
            fixed_psi: !psi.is_nan(),
            end_frame,
        }))
    }
}

/// A carry motion: the manifold coordinates from `c0` to `c1`, the orbit angle from `psi0`
/// by `dpsi`, IK for the pose at every sample (the body holds: the arm's base frame is fixed).
pub struct CarryMotion {
    base: MotionBase,
    arm: LimbName,
    constraint: Arc<HandConstraint>,
    /// `T_base_world` of the arm's base frame, which the carry does not move.
    base_inverse: Pose,
    c0: [f64; 3],
    c1: [f64; 3],
    psi0: f64,
    dpsi: f64,
    fixed_psi: bool,
    end_frame: usize,
}

impl Motion for CarryMotion {
    fn base(&self) -> &MotionBase {
        &self.base
    }
    fn eval_inside(&self, s: f64, q: &mut [f64]) -> Result<(), SkillFailure> {
        let sigma = minimum_jerk(s);
        let n = self.constraint.dims();
        let mut c = [0.0; 3];
        for i in 0..n {
            c[i] = self.c0[i] + sigma * (self.c1[i] - self.c0[i]);
        }
        let target = IkTarget::Pose(self.base_inverse * self.constraint.pose(&c[..n]));
        seed_blend(&self.base.humanoid, self.arm, &self.base.start, &self.base.end, sigma, q);
        let psi = self.psi0 + self.dpsi * sigma;
        if self.fixed_psi {
            let b = &self.base;
            return b.ik.solve(&b.humanoid, self.arm, &target, OrbitChoice::Fixed(psi), q).map(|_| ()).map_err(|failure| SkillFailure::Ik { s, failure });
        }
        solve_sample(&self.base, self.arm, &target, psi, s, q)
    }
    fn tracked_frames(&self, out: &mut [usize; 4]) -> usize {
        out[0] = self.end_frame;
        1
    }
    fn check_mode(&self, _s: f64) -> Option<Mode> {
        Some(self.base.start_mode)
    }
    fn moving_limb(&self) -> Option<LimbName> {
        Some(self.arm)
    }
}

/// The hand constraint as a validity constraint: the palm within `tolerance` (m) and
/// `angular_tolerance` (rad) of the manifold. The carry keeps it by construction; this is
/// what certifies it on the plan's samples, and what refuses the moves of other skills that
/// would break it.
pub struct HandConstraintCheck {
    pub constraint: HandConstraint,
    pub frame: usize,
    pub tolerance: f64,
    pub angular_tolerance: f64,
    name: String,
}

impl HandConstraintCheck {
    pub fn new(h: &Humanoid, arm: LimbName, constraint: HandConstraint, tolerance: f64, angular_tolerance: f64) -> HandConstraintCheck {
        let name = format!("hand keeps its {} constraint", constraint.kind());
        HandConstraintCheck { constraint, frame: h.limb(arm).end_frame, tolerance, angular_tolerance, name }
    }
}

impl Constraint for HandConstraintCheck {
    fn name(&self) -> &str {
        &self.name
    }
    fn check(&self, h: &Humanoid, q: &[f64]) -> Result<(), String> {
        self.judge(&h.frame_pose_of(q, self.frame))
    }
    fn check_posed(&self, h: &Humanoid, _q: &[f64], ws: &Workspace) -> Result<(), String> {
        self.judge(&h.frame_pose(&ws.body_poses, self.frame))
    }
}

impl HandConstraintCheck {
    fn judge(&self, pose: &Pose) -> Result<(), String> {
        let (d, a) = self.constraint.violation(pose);
        if d <= self.tolerance && a <= self.angular_tolerance {
            Ok(())
        } else {
            Err(format!("the palm is {:.1} mm and {:.2}° off the {} constraint", d * 1e3, a.to_degrees(), self.constraint.kind()))
        }
    }
}

/// An object held rigidly in a hand: its shape (an obstacle's geometry, placed at `grip`
/// in the palm frame) collides with the scene's obstacles, the floor and the body. The body
/// shapes it touches in the holding posture (the hand holding it, the fingers) are exempt,
/// as an SRDF's adjacent pairs are.
pub struct HeldObject {
    name: String,
    /// The object in the palm frame (its `pose` is the grip): shape, shape pose, bounds.
    object: Obstacle,
    frame: usize,
    scene: Arc<Scene>,
    /// Per body shape: exempt from the test against the object.
    exempt: Vec<bool>,
}

impl HeldObject {
    /// The object `object` (its pose is the grip in the palm frame of `arm`), exempting the
    /// body shapes that touch it in configuration `holding` and those on the palm's body.
    pub fn new(h: &Humanoid, scene: Arc<Scene>, arm: LimbName, object: Obstacle, holding: &[f64]) -> HeldObject {
        let frame = h.limb(arm).end_frame;
        let mut ws = Workspace::new(h);
        ws.update(h, holding);
        let hand_body = h.frames[frame].body;
        let world = h.frame_pose(&ws.body_poses, frame) * object.shape_pose;
        let exempt = (0..h.shapes.len())
            .map(|i| {
                h.shapes[i].body == hand_body
                    || parry3d_f64::query::intersection_test(&ws.shape_poses[i], &*h.shapes[i].shape, &world, &*object.shape).map(|r| r.intersecting).unwrap_or(true)
            })
            .collect();
        HeldObject { name: format!("held {}", object.name), object, frame, scene, exempt }
    }

    /// The object's world shape pose when the palm is at `palm`.
    pub fn world_pose(&self, palm: &Pose) -> Pose {
        *palm * self.object.shape_pose
    }

    /// The object's description (its geometry and grip).
    pub fn object(&self) -> &Obstacle {
        &self.object
    }

    fn judge(&self, h: &Humanoid, ws: &Workspace) -> Result<(), String> {
        use parry3d_f64::query::intersection_test;
        let palm = h.frame_pose(&ws.body_poses, self.frame);
        let pose = self.world_pose(&palm);
        let shape = &*self.object.shape;
        let hits = |p: &Pose, s: &dyn parry3d_f64::shape::Shape| intersection_test(&pose, shape, p, s).map(|r| r.intersecting).unwrap_or(true);
        if self.scene.floor && shape.compute_aabb(&pose).mins.z < 0.0 {
            return Err(format!("{} goes through the floor", self.object.name));
        }
        // The object's bounding sphere (its centre is kept in the palm frame).
        let centre = palm.transform_point(self.object.bound_center);
        let r = self.object.bound_radius;
        for o in &self.scene.obstacles {
            let clamped = centre.clamp(o.aabb.mins, o.aabb.maxs);
            if clamped.distance_squared(centre) <= r * r && hits(&o.shape_pose, &*o.shape) {
                return Err(format!("{} hits obstacle \"{}\"", self.object.name, o.name));
            }
        }
        for (i, s) in h.shapes.iter().enumerate() {
            if !self.exempt[i] && (ws.bound_centers[i] - centre).length() <= r + s.bound_radius && hits(&ws.shape_poses[i], &*s.shape) {
                return Err(format!("{} hits the body ({})", self.object.name, h.frames[s.link].name));
            }
        }
        Ok(())
    }
}

impl Constraint for HeldObject {
    fn name(&self) -> &str {
        &self.name
    }
    fn check(&self, h: &Humanoid, q: &[f64]) -> Result<(), String> {
        let mut ws = Workspace::new(h);
        ws.update(h, q);
        self.judge(h, &ws)
    }
    fn check_posed(&self, h: &Humanoid, _q: &[f64], ws: &Workspace) -> Result<(), String> {
        self.judge(h, ws)
    }
}
