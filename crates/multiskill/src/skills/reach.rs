//! The reaching skill (paper §2.1): the hand moves on a straight line to its target, the
//! orientation by slerp, the orbit angle linearly, IK at every sample, and time through a
//! minimum-jerk (bell-shaped) velocity profile. Explorative: the planner re-instantiates it
//! at intermediate states to grow RRTs in its parameter space.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::{minimum_jerk, seed_blend, solve_sample, Context, MotionBase, Goal, Motion, Param, ParamDecl, ParamSpace, Skill, SkillFailure, SkillKind, State};
use crate::ik::subproblems::wrap_angle;
use crate::ik::{IkTarget, OrbitChoice};
use crate::math::{DQuat, DVec3, Pose};
use crate::model::{IkKind, LimbName};
use crate::validity::Mode;

/// Tunable speeds and margins of the reaching skill, relative to the arm's length A
/// (shoulder centre to palm, straight: `LimbChain::length`, read from the model), so that a
/// body of another size gets the same reaches at its size.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachSettings {
    /// Mean hand speed, × A per s (0.5 m/s for a 0.60 m human arm; the minimum-jerk peak is
    /// 1.875 times it), so that a body of another size takes as long for the same reach at
    /// its size.
    pub hand_speed: f64,
    /// Shortest reach duration, s (durations do not depend on the size, so neither does it).
    pub min_duration: f64,
    /// Targets up to this much beyond the arm's full extension count as in range, × A (the
    /// tolerance of the goal lets a palm short of the target by that much meet it).
    pub range_margin: f64,
    /// Weight of hand rotation in the motion length, × A per rad: a turn of the hand counts
    /// like the travel of a point that far out on it.
    pub rotation_weight: f64,
    /// Weight of the orbit angle in the landmark metric of the reaching search, × A per rad:
    /// a landmark's orbit angle counts for less than its palm position (a full turn of the
    /// elbow about the shoulder–wrist axis weighs as much as half an arm's length of palm
    /// travel), so that nearest neighbours are chosen mostly by where the hand is. × A, as
    /// the planner's `rrt_step` that steers with this metric is.
    pub psi_weight: f64,
}

super::named_settings!(ReachSettings, reals: [hand_speed, min_duration, range_margin, rotation_weight, psi_weight], counts: []);

impl Default for ReachSettings {
    fn default() -> Self {
        // psi_weight: 0.05 m per rad for the built-in human's 0.6035 m arm, where it was set.
        ReachSettings { hand_speed: 0.83, min_duration: 0.3, range_margin: 0.033, rotation_weight: 1.0 / 6.0, psi_weight: 0.05 / 0.6035 }
    }
}

/// Reach with one arm. Parameters, world frame: `[x, y, z, psi]` (a palm position; the wrist
/// keeps its angles) or `[x, y, z, rx, ry, rz, psi]` (a palm pose, the rotation as a
/// rotation vector). `psi` = the final orbit angle, or NaN to choose the feasible one nearest
/// the current (a 5-DOF arm takes positions only). The orbit angle goes linearly from the
/// start's to the final one; with `psi` given, a sample where that angle breaks a joint limit
/// fails the motion (no search for another ψ per sample); with NaN, such a sample takes the
/// feasible ψ nearest to it.
pub struct Reach {
    pub arm: LimbName,
    pub settings: ReachSettings,
    name: String,
    space: ParamSpace,
}

impl Reach {
    pub fn new(arm: LimbName, settings: ReachSettings) -> Reach {
        assert!(!arm.is_leg(), "Reach takes an arm");
        let pi = std::f64::consts::PI;
        let big = 1e3;
        let d = |name, unit, lower, upper| ParamDecl { name, unit, lower, upper };
        let space = ParamSpace {
            params: vec![
                d("x", "m", -big, big),
                d("y", "m", -big, big),
                d("z", "m", -big, big),
                d("rx", "rad", -pi, pi),
                d("ry", "rad", -pi, pi),
                d("rz", "rad", -pi, pi),
                d("psi", "rad (NaN: automatic)", -pi, pi),
            ],
        };
        let name = format!("reach_{}", if arm == LimbName::LeftArm { "left" } else { "right" });
        Reach { arm, settings, name, space }
    }

    /// A position parameter.
    pub fn position_param(p: DVec3, psi: Option<f64>) -> Param {
        Param::new(&[p.x, p.y, p.z, psi.unwrap_or(f64::NAN)])
    }

    /// A pose parameter.
    pub fn pose_param(p: &Pose, psi: Option<f64>) -> Param {
        let r = p.rotation.to_scaled_axis();
        Param::new(&[p.translation.x, p.translation.y, p.translation.z, r.x, r.y, r.z, psi.unwrap_or(f64::NAN)])
    }

    fn check_param(&self, p: &Param) -> Result<(), SkillFailure> {
        let decl = &self.space.params;
        let idx: &[usize] = match p.len() {
            4 => &[0, 1, 2, 6],
            7 => &[0, 1, 2, 3, 4, 5, 6],
            n => return Err(SkillFailure::BadParam(format!("reach takes 4 values (x, y, z, psi) or 7 (x, y, z, rx, ry, rz, psi), got {n}"))),
        };
        for (k, &i) in idx.iter().enumerate() {
            let v = p[k];
            let d = &decl[i];
            if d.name == "psi" && v.is_nan() {
                continue;
            }
            if !v.is_finite() || v < d.lower || v > d.upper {
                return Err(SkillFailure::BadParam(format!("{} = {v} is outside [{}, {}] {}", d.name, d.lower, d.upper, d.unit)));
            }
        }
        Ok(())
    }

    /// Shoulder centre (world), arm reach (m) and the arm's base frame (world) in
    /// configuration q (the base frame's path alone: this runs per RRT extension). A
    /// non-analytic arm: its first joint's origin and the chain's length
    /// (`LimbChain::centre_and_reach`), a bound no posture exceeds.
    pub(crate) fn shoulder(&self, ctx: &Context, q: &[f64]) -> (DVec3, f64, Pose) {
        let h = &*ctx.humanoid;
        let t_w_base = h.frame_pose_of(q, h.limb(self.arm).base_frame);
        let (shoulder, reach) = ctx.ik.chain(self.arm).centre_in_world(&t_w_base);
        (shoulder, reach, t_w_base)
    }
}

impl Skill for Reach {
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

    /// The goal's palm pose (its position alone when the goal gives no orientation), the
    /// orbit angle chosen by the IK: nearest the current one that is feasible.
    fn goal_param(&self, _ctx: &Context, _state: &State, goal: &Goal) -> Option<Param> {
        if !goal.allows(self.arm) {
            return None;
        }
        self.target_param(goal.target, goal.orientation, None).ok()
    }

    /// `[x, y, z, psi]` for a palm position, `[x, y, z, rx, ry, rz, psi]` for a palm pose (NaN
    /// psi: automatic).
    fn target_param(&self, target: DVec3, orientation: Option<DQuat>, psi: Option<f64>) -> Result<Param, SkillFailure> {
        if !target.is_finite() || orientation.is_some_and(|o| !o.is_finite()) || psi.is_some_and(|v| !v.is_finite()) {
            return Err(SkillFailure::BadParam("the target, its orientation and psi must be finite".into()));
        }
        Ok(match orientation {
            Some(o) => Reach::pose_param(&Pose::from_parts(target, o), psi),
            None => Reach::position_param(target, psi),
        })
    }

    /// The palm position and orbit angle of `q`; for the goal tree's root with an oriented
    /// goal, the palm pose too, so that the motion into that root turns the hand to it.
    fn landmark_of(&self, ctx: &Context, q: &[f64], goal: Option<&Goal>) -> Param {
        let h = &*ctx.humanoid;
        let palm = h.frame_pose_of(q, h.limb(self.arm).end_frame);
        let oriented = goal.is_some_and(|g| g.orientation.is_some()) && ctx.ik.chain(self.arm).kind != IkKind::Arm5;
        let psi = ctx.ik.orbit_angle_for(self.arm, q, !oriented).unwrap_or(0.0);
        if oriented {
            Reach::pose_param(&palm, Some(psi))
        } else {
            Reach::position_param(palm.translation, Some(psi))
        }
    }

    /// Palm distance plus `psi_weight` × A × the orbit angles' difference (the rotation part
    /// of a pose landmark is left out: landmarks are compared by where the hand is).
    fn param_distance(&self, ctx: &Context, a: &Param, b: &Param) -> f64 {
        let (pa, sa) = position_and_psi(a);
        let (pb, sb) = position_and_psi(b);
        (pa - pb).length() + self.settings.psi_weight * ctx.ik.chain(self.arm).length() * wrap_angle(sa - sb).abs()
    }

    /// At most `step` of palm travel from `from` towards `to`, the orbit angle in proportion:
    /// a position landmark (the wrist keeps its angles).
    fn steer(&self, _ctx: &Context, from: &Param, to: &Param, step: f64) -> Param {
        let (pf, sf) = position_and_psi(from);
        let (pt, st) = position_and_psi(to);
        let d = (pt - pf).length();
        let frac = if d > step { step / d } else { 1.0 };
        Reach::position_param(pf.lerp(pt, frac), Some(wrap_angle(sf + frac * wrap_angle(st - sf))))
    }

    fn effector_frame(&self, ctx: &Context) -> Option<usize> {
        Some(ctx.humanoid.limb(self.arm).end_frame)
    }

    /// The palm position (and the rotation of a pose landmark) moved by `by`; the orbit angle
    /// is the arm's own, the same wherever the body stands.
    fn relocate(&self, p: &Param, by: &Pose) -> Option<Param> {
        let v = p.as_slice();
        let position = by.transform_point(DVec3::new(v[0], v[1], v[2]));
        let psi = v[v.len() - 1];
        match v.len() {
            4 => Some(Reach::position_param(position, Some(psi))),
            7 => {
                let rotation = by.rotation * DQuat::from_scaled_axis(DVec3::new(v[3], v[4], v[5]));
                Some(Reach::pose_param(&Pose::from_parts(position, rotation), Some(psi)))
            }
            _ => None,
        }
    }

    /// The palm position perturbed by `sigma` along each axis, the orbit angle by `sigma`
    /// over the metric's weight of a radian (`psi_weight` × A), a pose landmark's rotation kept.
    fn perturb(&self, ctx: &Context, p: &Param, sigma: f64, rng: &mut ChaCha8Rng) -> Param {
        let per_radian = self.settings.psi_weight * ctx.ik.chain(self.arm).length();
        let mut out = p.clone();
        let n = out.len();
        for v in out.iter_mut().take(3) {
            *v += sigma * super::standard_normal(rng);
        }
        if out[n - 1].is_finite() {
            out[n - 1] = wrap_angle(out[n - 1] + sigma / per_radian * super::standard_normal(rng));
        }
        out
    }

    /// With the weight on both feet (issue 16): a person reaches standing on both feet, and
    /// a plan whose reach starts with the weight over one sole ends on one foot. A state whose
    /// weight is over one sole is first brought over both by the balance skill.
    fn applicable(&self, _ctx: &Context, state: &State) -> bool {
        state.mode.supporting_feet() == [true, true]
    }

    /// Samples a landmark for RRT growth: a palm position uniform in the ball of the arm's
    /// reach around the shoulder, and a uniform orbit angle.
    fn sample(&self, ctx: &Context, state: &State, _goal: &Goal, rng: &mut ChaCha8Rng) -> Param {
        let (shoulder, reach, _) = self.shoulder(ctx, &state.q);
        let p = loop {
            let v = DVec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            if v.length_squared() <= 1.0 {
                break shoulder + v * reach;
            }
        };
        let psi = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        Reach::position_param(p, Some(psi))
    }

    fn instantiate(&self, ctx: &Context, state: &State, p: &Param) -> Result<Box<dyn Motion>, SkillFailure> {
        self.check_param(p)?;
        if !self.applicable(ctx, state) {
            return Err(SkillFailure::NotApplicable(format!("mode {} has no supporting foot", state.mode)));
        }
        let h = &*ctx.humanoid;
        let chain = ctx.ik.chain(self.arm);
        let position_only = p.len() == 4 || chain.kind == IkKind::Arm5;
        let (shoulder, reach, t_w_base) = self.shoulder(ctx, &state.q);
        let v = p.as_slice();
        let target_w = DVec3::new(v[0], v[1], v[2]);
        if (target_w - shoulder).length() > reach * (1.0 + self.settings.range_margin) {
            return Err(SkillFailure::NotApplicable(format!(
                "the target is {:.3} m from the shoulder, beyond the arm's reach of {:.3} m",
                (target_w - shoulder).length(),
                reach
            )));
        }
        let psi = v[p.len() - 1];
        // The arm's joints do not move its base frame (the loader requires the base frame's
        // body to be the first limb joint's parent, model/mod.rs): T_base_end from the end
        // frame's pose alone, before and after the IK.
        let end_frame = h.limb(self.arm).end_frame;
        let t0 = t_w_base.inv_mul(&h.frame_pose_of(&state.q, end_frame));
        let psi0 = ctx.ik.orbit_angle_for(self.arm, &state.q, position_only).unwrap_or(0.0);
        let target_b = if p.len() == 7 {
            let rot_w = DQuat::from_scaled_axis(DVec3::new(v[3], v[4], v[5]));
            IkTarget::Pose(t_w_base.inverse() * Pose::from_parts(target_w, rot_w))
        } else {
            IkTarget::Position(t_w_base.inverse_transform_point(target_w))
        };
        let target_b = match (target_b, chain.kind) {
            (IkTarget::Pose(t), IkKind::Arm5) => IkTarget::Position(t.translation),
            (t, _) => t,
        };
        let orbit = if psi.is_nan() { OrbitChoice::Intervals { preferred: psi0 } } else { OrbitChoice::Fixed(psi) };
        let mut q1 = state.q.clone();
        let sol = ctx.ik.solve(h, self.arm, &target_b, orbit, &mut q1).map_err(|failure| SkillFailure::Ik { s: 1.0, failure })?;
        let psi1 = sol.psi.unwrap_or(psi0);
        let t1 = t_w_base.inv_mul(&h.frame_pose_of(&q1, end_frame));
        debug_assert_eq!(t1, h.limb_target(&h.fk(&q1), self.arm));
        let dist = (t1.translation - t0.translation).length();
        let angle = crate::math::rotation_angle_between(t0.rotation, t1.rotation);
        let length = dist + self.settings.rotation_weight * reach * angle;
        let duration = (length / (self.settings.hand_speed * reach)).max(self.settings.min_duration);
        Ok(Box::new(ReachMotion {
            base: MotionBase::from_state(ctx, self.name.clone(), p.clone(), state, q1, state.mode, duration, length),
            arm: self.arm,
            t0,
            t1,
            psi0,
            dpsi: crate::ik::subproblems::wrap_angle(psi1 - psi0),
            position_only,
            fixed_psi: !psi.is_nan(),
            end_frame,
        }))
    }
}

/// The palm position and orbit angle of a reach parameter (4 or 7 values; NaN ψ as 0).
fn position_and_psi(p: &Param) -> (DVec3, f64) {
    let psi = p.last().copied().filter(|v| v.is_finite()).unwrap_or(0.0);
    (DVec3::new(p[0], p[1], p[2]), psi)
}

/// A reach motion: the hand from its start pose `t0` to `t1` (base frame) on a straight line.
pub struct ReachMotion {
    base: MotionBase,
    arm: LimbName,
    t0: Pose,
    t1: Pose,
    psi0: f64,
    dpsi: f64,
    position_only: bool,
    /// The parameter gave ψ: every sample takes the interpolated ψ itself, and a sample
    /// where it breaks a limit fails (no ψ search per sample). Automatic ψ (NaN): the
    /// feasible ψ nearest the interpolated one.
    fixed_psi: bool,
    end_frame: usize,
}

impl Motion for ReachMotion {
    fn base(&self) -> &MotionBase {
        &self.base
    }
    fn eval_inside(&self, s: f64, q: &mut [f64]) -> Result<(), SkillFailure> {
        let sigma = minimum_jerk(s);
        let p = self.t0.translation.lerp(self.t1.translation, sigma);
        let target = if self.position_only {
            IkTarget::Position(p)
        } else {
            IkTarget::Pose(Pose::from_parts(p, self.t0.rotation.slerp(self.t1.rotation, sigma)))
        };
        // Seed the branch choice with the joint-space blend of the end postures, so that each
        // sample picks the branch the motion is on.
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
