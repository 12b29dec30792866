//! The balance skill (paper §2.3): the root moves to a new pose (lower, shifted, turned,
//! bent forward) while leg IK keeps both feet where they are; the support mode follows the
//! centre of mass along the motion (a foot is free when the COM is over the other sole
//! alone: Fig. 6, `ssff` → `fsff`). With 7-DOF legs and the feet turned out, the knee orbit
//! opens the legs when the root goes down and the ankles reach their limits (the orbit angle
//! nearest the previous one that the limits allow moves outward).

use std::sync::{Arc, Mutex, Weak};

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::{interpolate_pose, minimum_jerk, mode_of, solve_sample, write_root, Context, Goal, Motion, MotionBase, OrbitPreference, Param, ParamDecl, ParamSpace, RepeatRule, Skill, SkillFailure, SkillKind, State};
use crate::ik::{IkTarget, OrbitChoice};
use crate::math::{DQuat, DVec2, DVec3, Pose};
use crate::model::{Humanoid, IkKind, LimbName};
use crate::validity::{convex_hull, polygon_signed_distance, Contact, Mode};

/// The root's range of motion relative to the leg length L (hip centre to sole, straight:
/// `LimbChain::length`, read from the model), and speeds, so that a body of another size
/// gets the same motions at its size.
#[derive(Debug, Clone, PartialEq)]
pub struct BalanceSettings {
    /// How far the root may go down / up, × L.
    pub down: f64,
    pub up: f64,
    /// Horizontal shift, × L.
    pub shift: f64,
    /// Largest turn (yaw), forward bend (pitch) and backward bend, side lean (roll), rad.
    pub max_yaw: f64,
    pub max_pitch: f64,
    pub min_pitch: f64,
    pub max_roll: f64,
    /// Mean root speed, × L per s (0.3 m/s for a 0.97 m human leg), so that a body of
    /// another size takes as long for the same motion at its size; angular speed, rad/s;
    /// shortest motion, s (durations do not depend on the size, so neither do these).
    pub root_speed: f64,
    pub turn_speed: f64,
    pub min_duration: f64,
    /// Weight of root rotation in the motion length, × L per rad: a turn counts like the
    /// travel of a point that far from the root (the shoulders, about).
    pub rotation_weight: f64,
    /// Margin by which sampling keeps the predicted centre of mass inside the support
    /// polygon, × the narrower sole's width: wider than validity's, for the prediction's
    /// error, and a fraction of the sole so that the polygon of a small body still holds it.
    pub com_margin: f64,
    /// Most balance motions in a row in one plan (0: no bound). Two reach further than one
    /// (the region is relative to the current root); three were seldom needed and widened
    /// the search for nothing.
    pub max_repeat: usize,
}

super::named_settings!(BalanceSettings, reals: [down, up, shift, max_yaw, max_pitch, min_pitch, max_roll, root_speed, turn_speed, min_duration, rotation_weight, com_margin], counts: [max_repeat]);

impl Default for BalanceSettings {
    fn default() -> Self {
        BalanceSettings {
            down: 0.4,
            up: 0.05,
            shift: 0.5,
            max_yaw: 30f64.to_radians(),
            max_pitch: 70f64.to_radians(),
            min_pitch: -15f64.to_radians(),
            max_roll: 15f64.to_radians(),
            root_speed: 0.31,
            turn_speed: 1.0,
            min_duration: 0.4,
            rotation_weight: 0.31,
            com_margin: 0.3,
            max_repeat: 2,
        }
    }
}

/// Balance: move the root, keep the feet. Parameters `[dz, dx, dy, yaw, pitch, roll]`: the
/// root's displacement (m) in its heading frame (x forward, y left, z up) and its rotation
/// (rad) relative to its current orientation: yaw about z, pitch about y (positive bends
/// forward), roll about x.
pub struct Balance {
    pub settings: BalanceSettings,
    space: ParamSpace,
    /// The model's arm-against-leg collision pairs and a workspace to test them in, made on
    /// first use (see [`Balance::clear_arms`]).
    arm_legs: Mutex<Option<ArmLegPairs>>,
    /// The legs' preferred orbit ([`Balance::with_standing_orbits`]).
    orbits: OrbitPreference,
}

impl Balance {
    /// This balance skill with the legs' IK preferring the standing posture's orbits (the
    /// walk's weight shifts, [`OrbitPreference::Standing`]).
    pub(crate) fn with_standing_orbits(mut self) -> Balance {
        self.orbits = OrbitPreference::Standing;
        self
    }

    pub fn new(settings: BalanceSettings) -> Balance {
        let pi = std::f64::consts::PI;
        // No size here: the region check (× the model's leg length) bounds the displacements.
        let big = 1e3;
        let d = |name, unit, lower, upper| ParamDecl { name, unit, lower, upper };
        let space = ParamSpace {
            params: vec![
                d("dz", "m", -big, big),
                d("dx", "m", -big, big),
                d("dy", "m", -big, big),
                d("yaw", "rad", -pi, pi),
                d("pitch", "rad", -pi / 2.0, pi / 2.0),
                d("roll", "rad", -pi / 2.0, pi / 2.0),
            ],
        };
        Balance { settings, space, arm_legs: Mutex::new(None), orbits: OrbitPreference::Current }
    }

    /// Moves out of the way each arm whose shapes meet a leg's at the end of a balance
    /// motion (`q1`, root `r1`): its hand goes sideways, away from the body, by steps of
    /// `ARM_CLEARANCE_STEP` × the arm's length (at most four), until the pairs are free.
    /// Crouching and bending bring the thighs up to hands that hang beside them (a robot's
    /// fist against its thigh); a person moves the arm aside. Returns which arms moved; an
    /// arm that no step clears is left as it was (validation then rejects the motion).
    fn clear_arms(&self, ctx: &Context, r1: &Pose, q1: &mut [f64]) -> [bool; 2] {
        let h = &ctx.humanoid;
        let mut guard = self.arm_legs.lock().unwrap_or_else(|e| e.into_inner());
        if !guard.as_ref().is_some_and(|c| c.model.upgrade().is_some_and(|m| Arc::ptr_eq(&m, h))) {
            *guard = Some(ArmLegPairs::new(h));
        }
        let c = guard.as_mut().expect("made above");
        let mut moved = [false; 2];
        if c.pairs.iter().all(|p| p.is_empty()) {
            return moved;
        }
        c.ws.update(h, q1);
        let lateral = r1.rotation * DVec3::Y;
        for (k, arm) in [LimbName::LeftArm, LimbName::RightArm].into_iter().enumerate() {
            if !c.meets(h, k) {
                continue;
            }
            let limb = h.limb(arm);
            let joints: Vec<usize> = limb.joints.iter().map(|&j| crate::model::ROOT_NQ + j).collect();
            let saved: Vec<f64> = joints.iter().map(|&i| q1[i]).collect();
            let hand = c.ws.body_poses[h.frames[limb.end_frame].body] * h.frames[limb.end_frame].placement;
            let t_w_base = c.ws.body_poses[h.frames[limb.base_frame].body] * h.frames[limb.base_frame].placement;
            let side = if k == 0 { 1.0 } else { -1.0 };
            let step = ARM_CLEARANCE_STEP * ctx.ik.chain(arm).length();
            for n in 1..=4 {
                let target = t_w_base.inverse().transform_point(hand.translation + lateral * (side * step * n as f64));
                let orbit = OrbitChoice::Intervals { preferred: ctx.ik.orbit_angle(arm, q1).unwrap_or(0.0) };
                if ctx.ik.solve(h, arm, &IkTarget::Position(target), orbit, q1).is_ok() {
                    c.ws.update(h, q1);
                    if !c.meets(h, k) {
                        moved[k] = true;
                        break;
                    }
                }
                for (&i, &v) in joints.iter().zip(&saved) {
                    q1[i] = v;
                }
            }
            if !moved[k] {
                c.ws.update(h, q1);
            }
        }
        moved
    }

    /// L: the shorter leg's length (hip centre to sole, straight), read from the model.
    fn leg_length(ctx: &Context) -> f64 {
        ctx.ik.chain(LimbName::LeftLeg).length().min(ctx.ik.chain(LimbName::RightLeg).length())
    }

    /// Whether `p` is inside this balance's region (its ranges, at this model's size).
    pub fn in_region(&self, ctx: &Context, p: &Param) -> bool {
        self.check_region(ctx, p.as_slice()).is_ok()
    }

    fn check_region(&self, ctx: &Context, v: &[f64]) -> Result<(), SkillFailure> {
        let s = &self.settings;
        let l = Balance::leg_length(ctx);
        let out = |name: &str, val: f64, lo: f64, hi: f64| {
            Err(SkillFailure::BadParam(format!("{name} = {val:.3} is outside the balance range [{lo:.3}, {hi:.3}]")))
        };
        if v[0] < -s.down * l || v[0] > s.up * l {
            return out("dz", v[0], -s.down * l, s.up * l);
        }
        for (k, name) in [(1, "dx"), (2, "dy")] {
            if v[k].abs() > s.shift * l {
                return out(name, v[k], -s.shift * l, s.shift * l);
            }
        }
        if v[3].abs() > s.max_yaw {
            return out("yaw", v[3], -s.max_yaw, s.max_yaw);
        }
        if v[4] < s.min_pitch || v[4] > s.max_pitch {
            return out("pitch", v[4], s.min_pitch, s.max_pitch);
        }
        if v[5].abs() > s.max_roll {
            return out("roll", v[5], -s.max_roll, s.max_roll);
        }
        Ok(())
    }

    /// The new root pose for parameter `v` from root pose `r0`.
    pub fn target_root(r0: &Pose, v: &[f64]) -> Pose {
        let fwd = r0.rotation * DVec3::X;
        let heading = DQuat::from_rotation_z(fwd.y.atan2(fwd.x));
        let shift = heading * DVec3::new(v[1], v[2], v[0]);
        // Rotations in the root frame: yaw, then pitch, then roll.
        let rot = r0.rotation * DQuat::from_rotation_z(v[3]) * DQuat::from_rotation_y(v[4]) * DQuat::from_rotation_x(v[5]);
        Pose::from_parts(r0.translation + shift, rot.normalize())
    }

    /// Moves the sampled root height `v[0]` the least so that both legs reach their fixed
    /// feet with the knees a little bent; false when no height does. Without it most samples
    /// that shift the pelvis of a standing body are beyond the reach of its straight legs
    /// (68 % for `human`): each hip centre must stay within the straight leg's distance of its
    /// ankle centre, which for a vertical root move is an interval of heights per leg. (The
    /// fully bent knee's bound is left to the IK: the region's depth keeps clear of it.)
    fn fit_height(ctx: &Context, r0: &Pose, feet: &[Pose; 2], v: &mut [f64; 6]) -> bool {
        const STRETCH: f64 = 0.99; // at most 99 % of the full hip–ankle distance
        let h = &*ctx.humanoid;
        let r1 = Balance::target_root(r0, v);
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for (k, leg) in [LimbName::LeftLeg, LimbName::RightLeg].into_iter().enumerate() {
            let base = &h.frames[h.limb(leg).base_frame];
            if base.body != 0 {
                return true; // the hip is not on the root body: leave the height to the IK
            }
            let t_w_base = r1 * base.placement;
            let Some((hip, ankle, (_, far))) = ctx.ik.chain(leg).centres_for(&(t_w_base.inverse() * feet[k])) else { return true };
            // |d + u t| ≤ STRETCH·far for a root move t along the world vertical.
            let d = hip - ankle;
            let u = t_w_base.rotation.inverse() * DVec3::Z;
            let b = d.dot(u);
            let disc = b * b - d.length_squared() + (STRETCH * far).powi(2);
            if disc < 0.0 {
                return false;
            }
            lo = lo.max(-b - disc.sqrt());
            hi = hi.min(-b + disc.sqrt());
        }
        if lo > hi {
            return false;
        }
        v[0] += 0.0f64.clamp(lo, hi);
        true
    }

    /// The arm to aim at the target (the task's hand, or the one whose shoulder is nearer)
    /// when a balance motion could bring its shoulder within reach: its shoulder centre is
    /// at most the arm's reach plus the most a balance motion moves it away (the root's
    /// shift, plus the shoulder's distance from the root for the bend). None as well when a
    /// shoulder has the target within `AIM_WITHIN` of its reach already: there, an aimed
    /// sample is a state much like this one (a reach that fails here fails there too), and
    /// on Romeo's table such near-copies took most of the search (300 ms mean over 60
    /// seeds, against 90 ms without them).
    fn aim_arm(&self, ctx: &Context, poses: &[Pose], r0: Pose, goal: &Goal) -> Option<AimArm> {
        let h = &*ctx.humanoid;
        let arms = match goal.hand {
            Some(hand) => [Some(hand), None],
            None => [Some(LimbName::LeftArm), Some(LimbName::RightArm)],
        };
        let mut best: Option<AimArm> = None;
        for arm in arms.into_iter().flatten() {
            let Some((shoulder, reach)) = ctx.ik.chain(arm).shoulder_in_world(&h.frame_pose(poses, h.limb(arm).base_frame)) else { continue };
            let gain = self.settings.shift * Balance::leg_length(ctx) + (shoulder - r0.translation).length();
            let d = (goal.target - shoulder).length();
            if d <= AIM_WITHIN * reach {
                // Within reach already: a bend would only make a state like this one.
                return None;
            }
            if d <= reach + gain && best.as_ref().is_none_or(|b| d < (goal.target - b.shoulder).length()) {
                best = Some(AimArm { shoulder, reach });
            }
        }
        best
    }

    /// A root motion that puts the aimed shoulder a sampled distance inside the arm's reach
    /// from the target, where one exists on a small grid: turned towards the target, bent
    /// forward by one of nine pitches, shifted towards it by none, half or all of the range;
    /// each with the hips moved back as far as the centre of mass needs and the height fitted
    /// to the legs. Of the candidates that bring the target within `AIM_WITHIN` of the reach,
    /// the one whose shoulder lands nearest that distance, when the legs can hold the feet
    /// under it (`NotHeld` otherwise: a small robot's hips and ankles stop many deep bends,
    /// and a sample its legs refuse was a draw lost); `OutOfRange` when there is none (then
    /// bending towards a target that is still far only leads the search away from stepping).
    /// (Random bends and shifts rarely bring the shoulder within reach of a target just
    /// beyond it, which is where a search for a reach spends its time.)
    ///
    /// The grid is screened first with the root moves alone (no centre-of-mass fit, which
    /// mostly takes the hips and so the shoulder back, by less than a tenth of the reach):
    /// most calls come from states where no bend gets close, and the screen answers those for
    /// the cost of nine rotations.
    #[allow(clippy::too_many_arguments)]
    fn aim_shoulder(
        &self,
        ctx: &Context,
        aim: &AimArm,
        r0: &Pose,
        heading: DQuat,
        support: &StartSupport,
        feet: Option<&[Pose; 2]>,
        target: DVec3,
        rng: &mut ChaCha8Rng,
        legs_hold: &mut dyn FnMut(&[f64; 6]) -> bool,
    ) -> Aimed {
        const PITCHES: usize = 9;
        const SHIFTS: [f64; 3] = [0.0, 0.5, 1.0];
        let s = &self.settings;
        let l = Balance::leg_length(ctx);
        let want = rng.random_range(0.6..=0.9) * aim.reach;
        let to = heading.inverse() * (target - aim.shoulder);
        let horiz = (to.x * to.x + to.y * to.y).sqrt();
        let dir = if horiz > 1e-9 { (to.x / horiz, to.y / horiz) } else { (0.0, 0.0) };
        let yaw = to.y.atan2(to.x.max(1e-9)).clamp(-s.max_yaw, s.max_yaw) * rng.random_range(0.0..=1.0);
        let dz = -rng.random_range(0.0..=1.0) * s.down * l * (-to.z / l).clamp(0.0, 1.0);
        let p0 = s.min_pitch.max(0.0);
        let candidate = |k: usize, shift: f64| {
            let amount = shift * s.shift * l;
            [dz, dir.0 * amount, dir.1 * amount, yaw, p0 + (s.max_pitch - p0) * k as f64 / (PITCHES - 1) as f64, 0.0]
        };
        // The screen: the shoulder relative to the root, turned as target_root turns it.
        let rel = r0.inverse().transform_point(aim.shoulder);
        let turn = r0.rotation * DQuat::from_rotation_z(yaw);
        let near = (0..PITCHES).any(|k| {
            let rotated = turn * (DQuat::from_rotation_y(candidate(k, 0.0)[4]) * rel);
            SHIFTS.iter().any(|&shift| {
                let v = candidate(k, shift);
                (target - (r0.translation + heading * DVec3::new(v[1], v[2], v[0]) + rotated)).length() <= 1.1 * aim.reach
            })
        });
        if !near {
            return Aimed::OutOfRange;
        }
        // The upper body turns with the root (the spine holds).
        let landing = |v: &[f64; 6]| (target - (Balance::target_root(r0, v) * r0.inverse()).transform_point(aim.shoulder)).length();
        let mut best: Option<(f64, [f64; 6])> = None;
        for k in 0..PITCHES {
            for shift in SHIFTS {
                let mut v = candidate(k, shift);
                if !support.com_over_support(r0, heading, None, &mut v) {
                    continue;
                }
                // The height fit moves the shoulder by centimetres: far candidates skip it.
                if landing(&v) > 1.1 * aim.reach {
                    continue;
                }
                if feet.is_some_and(|feet| !Balance::fit_height(ctx, r0, feet, &mut v)) || self.check_region(ctx, &v).is_err() {
                    continue;
                }
                let d = landing(&v);
                let err = (d - want).abs();
                if d <= AIM_WITHIN * aim.reach && best.is_none_or(|(e, _)| err < e) {
                    best = Some((err, v));
                }
            }
        }
        // The legs must hold the feet under it: a deep bend can be beyond the hips' or the
        // ankles' range (a small robot's are narrow), and only their IK tells.
        match best {
            None => Aimed::OutOfRange,
            Some((_, v)) if legs_hold(&v) => Aimed::At(v),
            Some(_) => Aimed::NotHeld,
        }
    }

    /// The legs' joints in `q1` (`q`, the start, with the root at `r1`) that keep the feet
    /// at `feet`, each from the start's orbit angle: the end posture's legs, with each seven-
    /// joint leg's orbit angle at the start and at the end (`None` for other legs).
    #[allow(clippy::type_complexity)]
    fn solve_legs(ctx: &Context, q: &[f64], feet: &[Pose; 2], r1: &Pose, prefer: OrbitPreference, q1: &mut [f64]) -> Result<([Option<f64>; 2], [Option<f64>; 2]), SkillFailure> {
        let h = &*ctx.humanoid;
        let (mut psi0, mut psi1) = ([None; 2], [None; 2]);
        q1.copy_from_slice(q);
        write_root(q1, r1);
        for (k, leg) in [LimbName::LeftLeg, LimbName::RightLeg].into_iter().enumerate() {
            let seven = matches!(ctx.ik.chain(leg).kind, IkKind::Leg7);
            psi0[k] = if seven { ctx.ik.orbit_angle(leg, q) } else { None };
            let target = leg_target(h, q1, leg, &feet[k]);
            let orbit = OrbitChoice::Intervals { preferred: if seven { prefer.of(ctx, leg, psi0[k]) } else { None }.unwrap_or(0.0) };
            let sol = ctx.ik.solve(h, leg, &IkTarget::Pose(target), orbit, q1).map_err(|failure| SkillFailure::Ik { s: 1.0, failure })?;
            psi1[k] = if seven { sol.psi } else { None };
        }
        Ok((psi0, psi1))
    }

    fn feet_on_floor(ctx: &Context, q: &[f64]) -> Result<[Pose; 2], SkillFailure> {
        Balance::feet_on_floor_in(&ctx.humanoid, &ctx.humanoid.fk(q))
    }

    /// The sole poses from body poses, if both are flat on the floor.
    fn feet_on_floor_in(h: &Humanoid, poses: &[Pose]) -> Result<[Pose; 2], SkillFailure> {
        let mut out = [Pose::IDENTITY; 2];
        for (k, leg) in [LimbName::LeftLeg, LimbName::RightLeg].into_iter().enumerate() {
            let f = h.frame_pose(poses, h.limb(leg).end_frame);
            // Validity's contact tolerances: a numerical allowance, not a size.
            let o = crate::validity::Options::default();
            if f.translation.z.abs() > o.floor_tolerance || (f.rotation * DVec3::Z).z < 1f64.to_radians().cos() {
                return Err(SkillFailure::NotApplicable(format!("the {} foot is not flat on the floor", if k == 0 { "left" } else { "right" })));
            }
            out[k] = f;
        }
        Ok(out)
    }
}

impl Skill for Balance {
    /// The parameters are relative to the body (the support foot, the root's heading
    /// frame): the same wherever the body stands.
    fn relocate(&self, p: &Param, _by: &Pose) -> Option<Param> {
        Some(p.clone())
    }
    fn name(&self) -> &str {
        "balance"
    }
    fn kind(&self) -> SkillKind {
        SkillKind::Mobility
    }
    fn explorative(&self) -> bool {
        false
    }
    fn repeat_rule(&self) -> RepeatRule {
        match self.settings.max_repeat {
            0 => RepeatRule::Unbounded,
            n => RepeatRule::AtMost(n),
        }
    }
    fn param_space(&self) -> &ParamSpace {
        &self.space
    }
    fn applicable(&self, ctx: &Context, state: &State) -> bool {
        Balance::feet_on_floor(ctx, &state.q).is_ok()
    }

    /// The inverse of `target_root`: the root's displacement in the start's heading frame
    /// and its rotation relative to the start as yaw, pitch, roll.
    fn param_between(&self, _ctx: &Context, from: &State, to: &[f64]) -> Option<Param> {
        let r0 = Humanoid::root_pose(&from.q);
        let r1 = Humanoid::root_pose(to);
        let fwd = r0.rotation * DVec3::X;
        let heading = DQuat::from_rotation_z(fwd.y.atan2(fwd.x));
        let d = heading.inverse() * (r1.translation - r0.translation);
        let (yaw, pitch, roll) = (r0.rotation.inverse() * r1.rotation).to_euler(glam::EulerRot::ZYX);
        Some(Param::new(&[d.z, d.x, d.y, yaw, pitch, roll]))
    }

    /// A third of the samples put the centre of mass over one foot (to free the other for a
    /// step); half, when a bend or a shift can bring the target within an arm's reach, aim
    /// the shoulder at it (`aim_shoulder`: a half, because an aimed sample is the likeliest to
    /// put the target in reach, yet the other kinds are what frees a foot or gets the body
    /// moving when aiming cannot); the rest (all of them, when none can) move
    /// the shoulders towards the target: shift and turn towards it, lower and bend forward
    /// when it is low or far, with the hips going back as far as the centre of mass needs to
    /// stay over the feet. The root height is then fitted to the legs.
    fn sample(&self, ctx: &Context, state: &State, goal: &Goal, rng: &mut ChaCha8Rng) -> Param {
        let s = &self.settings;
        let l = Balance::leg_length(ctx);
        let h = &*ctx.humanoid;
        let poses = h.fk(&state.q);
        let r0 = poses[0];
        let fwd = r0.rotation * DVec3::X;
        let heading = DQuat::from_rotation_z(fwd.y.atan2(fwd.x));
        // What the fitting needs of the start, once for all the tries.
        let feet = Balance::feet_on_floor_in(h, &poses).ok();
        let root = Humanoid::root_pose(&state.q);
        let support = StartSupport::new(h, &poses, s.com_margin);
        let mut aim = self.aim_arm(ctx, &poses, r0, goal);
        // Whether the legs' IK holds the feet for a sample, as `instantiate` solves them: an
        // aimed sample they cannot hold is drawn again here rather than refused there.
        let mut q1 = state.q.clone();
        let mut legs_hold = |v: &[f64; 6]| feet.as_ref().is_none_or(|f| Balance::solve_legs(ctx, &state.q, f, &Balance::target_root(&root, v), self.orbits, &mut q1).is_ok());
        for _ in 0..32 {
            // Where the centre of mass should go, if anywhere in particular.
            let mut com_goal = None;
            let branch: f64 = rng.random();
            if let (Some(a), true) = (&aim, (1.0 / 3.0..5.0 / 6.0).contains(&branch)) {
                match self.aim_shoulder(ctx, a, &r0, heading, &support, feet.as_ref(), goal.target, rng, &mut legs_hold) {
                    Aimed::At(v) => return Param::new(&v),
                    Aimed::OutOfRange => aim = None, // out of a balance motion's range from here
                    // Not with this turn and height; another draw may be.
                    Aimed::NotHeld => continue,
                }
            }
            let v = if branch < 1.0 / 3.0 {
                // Over one foot, to free the other for a step. Walking alternates: standing on
                // one foot (the other just stepped), shift onto the other; on both, either.
                let leg = match (state.mode.get(LimbName::LeftLeg), state.mode.get(LimbName::RightLeg)) {
                    (Contact::Free, Contact::Support) => LimbName::LeftLeg,
                    (Contact::Support, Contact::Free) => LimbName::RightLeg,
                    _ if rng.random_bool(0.5) => LimbName::LeftLeg,
                    _ => LimbName::RightLeg,
                };
                let sole = h.frame_pose(&poses, h.limb(leg).end_frame);
                let half = 0.5 * h.limb(leg).sole();
                let local = DVec3::new(rng.random_range(-0.3..=0.3) * half.x, rng.random_range(-0.3..=0.3) * half.y, 0.0);
                com_goal = Some(sole.transform_point(local).truncate());
                // Upright, give or take a slight forward bend (the step that follows holds the
                // trunk: a person steps upright), as far as the region turns it back.
                let (yaw, pitch, roll) = upright_turn(h, &poses);
                [
                    rng.random_range(-0.1..=0.0) * l,
                    0.0,
                    0.0,
                    yaw.clamp(-s.max_yaw, s.max_yaw),
                    (pitch + rng.random_range(0.0..=0.15)).clamp(s.min_pitch, s.max_pitch),
                    roll.clamp(-s.max_roll, s.max_roll),
                ]
            } else {
                let shoulders = 0.5
                    * (h.frame_pose(&poses, h.limb(LimbName::LeftArm).base_frame).translation
                        + h.frame_pose(&poses, h.limb(LimbName::RightArm).base_frame).translation);
                let to = heading.inverse() * (goal.target - shoulders);
                let horiz = (to.x * to.x + to.y * to.y).sqrt();
                let dir = if horiz > 1e-9 { (to.x / horiz, to.y / horiz) } else { (0.0, 0.0) };
                let amount = rng.random_range(0.0..=1.0) * s.shift * l;
                let low = (-to.z / l).clamp(0.0, 1.0);
                let far = (horiz / l).clamp(0.0, 1.0);
                [
                    -rng.random_range(0.0..=1.0) * s.down * l * low,
                    dir.0 * amount,
                    dir.1 * amount,
                    to.y.atan2(to.x.max(1e-9)).clamp(-s.max_yaw, s.max_yaw) * rng.random_range(0.0..=1.0),
                    rng.random_range(0.0..=1.0) * s.max_pitch * (0.5 * low + 0.5 * far),
                    rng.random_range(-0.3..=0.3) * s.max_roll,
                ]
            };
            let mut v = v;
            if !support.com_over_support(&r0, heading, com_goal, &mut v) {
                continue;
            }
            let fitted = feet.as_ref().is_none_or(|feet| Balance::fit_height(ctx, &root, feet, &mut v));
            if fitted && self.check_region(ctx, &v).is_ok() {
                return Param::new(&v);
            }
        }
        Param::new(&[0.0; 6])
    }

    fn instantiate(&self, ctx: &Context, state: &State, p: &Param) -> Result<Box<dyn Motion>, SkillFailure> {
        self.space.check(p)?;
        let v = p.as_slice();
        self.check_region(ctx, v)?;
        let feet = Balance::feet_on_floor(ctx, &state.q)?;
        let h = &*ctx.humanoid;
        let r0 = Humanoid::root_pose(&state.q);
        let r1 = Balance::target_root(&r0, v);
        let mut q1 = state.q.clone();
        let (psi0, psi1) = Balance::solve_legs(ctx, &state.q, &feet, &r1, self.orbits, &mut q1)?;
        let arms_moved = self.clear_arms(ctx, &r1, &mut q1);
        let travel = (r1.translation - r0.translation).length();
        let angle = crate::math::rotation_angle_between(r0.rotation, r1.rotation);
        let l = Balance::leg_length(ctx);
        let length = travel + self.settings.rotation_weight * l * angle;
        let duration = (travel / (self.settings.root_speed * l) + angle / self.settings.turn_speed).max(self.settings.min_duration);
        let end_mode = mode_of(ctx, &q1).unwrap_or(state.mode);
        let hands = [h.limb(LimbName::LeftArm).end_frame, h.limb(LimbName::RightArm).end_frame];
        Ok(Box::new(BalanceMotion {
            base: MotionBase::from_state(ctx, "balance".to_string(), p.clone(), state, q1, end_mode, duration, length),
            r0,
            r1,
            feet,
            psi0,
            dpsi: [0, 1].map(|k| match (psi0[k], psi1[k]) {
                (Some(a), Some(b)) => crate::ik::subproblems::wrap_angle(b - a),
                _ => 0.0,
            }),
            hands,
            arms_moved,
        }))
    }
}

/// How far an arm's hand moves aside per step when it meets a leg (× the arm's length): a
/// twentieth, so that the first step clears a graze and four clear a thigh's width.
const ARM_CLEARANCE_STEP: f64 = 0.05;

/// Per model: the self-collision pairs that join an arm's shapes (left, right) to a leg's,
/// and a workspace to place the shapes in.
struct ArmLegPairs {
    model: Weak<Humanoid>,
    pairs: [Vec<(usize, usize)>; 2],
    ws: crate::collision::Workspace,
}

impl ArmLegPairs {
    fn new(h: &Arc<Humanoid>) -> ArmLegPairs {
        let moved_by = |limb: LimbName| {
            let bodies = crate::validity::bodies_moved_by(h, limb);
            h.shapes.iter().map(|s| bodies[s.body]).collect::<Vec<bool>>()
        };
        let legs: Vec<bool> = moved_by(LimbName::LeftLeg).iter().zip(moved_by(LimbName::RightLeg)).map(|(a, b)| *a || b).collect();
        let pairs = [LimbName::LeftArm, LimbName::RightArm].map(|arm| {
            let on_arm = moved_by(arm);
            h.self_collision_pairs.iter().copied().filter(|&(i, j)| (on_arm[i] && legs[j]) || (on_arm[j] && legs[i])).collect()
        });
        ArmLegPairs { model: Arc::downgrade(h), pairs, ws: crate::collision::Workspace::new(h) }
    }

    /// Whether arm `k`'s shapes meet a leg's in the workspace's placement.
    fn meets(&self, h: &Humanoid, k: usize) -> bool {
        self.pairs[k].iter().any(|&(i, j)| crate::collision::shapes_intersect(h, &self.ws, i, j))
    }
}

/// The root's turn (yaw, pitch, roll as the balance parameters take them) that brings the
/// trunk (the arms' base body) upright: its standing vertical axis back to the vertical.
fn upright_turn(h: &Humanoid, poses: &[Pose]) -> (f64, f64, f64) {
    let up = super::trunk_up(h, |frame| h.frame_pose(poses, frame));
    let r0 = poses[0].rotation;
    // In the world: the shortest turn of `up` onto the vertical; in the root's frame for the
    // parameters (relative to the current orientation).
    let turn = r0.inverse() * DQuat::from_rotation_arc(up.normalize(), DVec3::Z) * r0;
    turn.to_euler(glam::EulerRot::ZYX)
}

/// How far inside an arm's reach (× the reach) an aimed shoulder must bring the target; a
/// shoulder that has it there already is not aimed (`Balance::aim_arm`).
const AIM_WITHIN: f64 = 0.95;

/// What aiming a shoulder at the target gave (`Balance::aim_shoulder`).
enum Aimed {
    /// A sample's parameters (`[dz, dx, dy, yaw, pitch, roll]`).
    At([f64; 6]),
    /// No candidate brings the target within reach: no balance motion does from here.
    OutOfRange,
    /// Some do, but the legs cannot hold the feet under the best of them.
    NotHeld,
}

/// The arm a balance sample aims at the target: its shoulder centre now, and its reach.
struct AimArm {
    shoulder: DVec3,
    reach: f64,
}

/// What balance sampling needs of the start posture: the mass above the hips and the legs'
/// mass, each with its centre, and the support polygon of both soles.
struct StartSupport {
    upper: DVec3,
    m_upper: f64,
    lower: DVec3,
    m_lower: f64,
    hull: [DVec2; 16],
    n: usize,
    /// `BalanceSettings::com_margin` in metres.
    margin: f64,
    /// Each sole on the floor: its centre, its forward axis, its half extents.
    soles: [(DVec2, DVec2, DVec2); 2],
}

impl StartSupport {
    fn new(h: &Humanoid, poses: &[Pose], com_margin: f64) -> StartSupport {
        let legs = [LimbName::LeftLeg, LimbName::RightLeg];
        let in_leg = |b: usize| legs.iter().any(|&leg| h.limb(leg).joints.iter().any(|&j| j + 1 == b));
        let (mut upper, mut m_upper, mut lower, mut m_lower) = (DVec3::ZERO, 0.0, DVec3::ZERO, 0.0);
        for (b, body) in h.bodies.iter().enumerate() {
            if body.mass <= 0.0 {
                continue;
            }
            let c = body.mass * poses[b].transform_point(body.com);
            if in_leg(b) {
                lower += c;
                m_lower += body.mass;
            } else {
                upper += c;
                m_upper += body.mass;
            }
        }
        let mut pts = [DVec2::ZERO; 8];
        let mut soles = [(DVec2::ZERO, DVec2::X, DVec2::ZERO); 2];
        for (k, &leg) in legs.iter().enumerate() {
            let sole = h.frame_pose(poses, h.limb(leg).end_frame);
            let half = 0.5 * h.limb(leg).sole();
            soles[k] = (sole.translation.truncate(), (sole.rotation * DVec3::X).truncate().normalize_or(DVec2::X), half);
            for (i, (sx, sy)) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)].into_iter().enumerate() {
                pts[4 * k + i] = sole.transform_point(DVec3::new(sx * half.x, sy * half.y, 0.0)).truncate();
            }
        }
        let mut hull = [DVec2::ZERO; 16];
        let n = convex_hull(&mut pts, &mut hull);
        let margin = com_margin * legs.map(|leg| h.limb(leg).sole().y).into_iter().fold(f64::INFINITY, f64::min);
        StartSupport { upper, m_upper, lower, m_lower, hull, n, margin, soles }
    }

    /// Moves the sampled root shift `v[1..3]` (heading frame) so that the centre of mass
    /// lands at `goal` (on the floor), or, without one, over both feet: inside the polygon of
    /// both soles, and over neither sole alone (validity's mode would free the other foot,
    /// and a reach is made with the weight on both), by the least move towards the polygon's
    /// middle. False when the polygon is too small to hold it with the margin. The prediction: the bodies above the hips move with the root, the legs (whose
    /// ends stay) by half of its travel; validity has the exact centre of mass, this only
    /// spares most samples a certain failure.
    fn com_over_support(&self, r0: &Pose, heading: DQuat, goal: Option<DVec2>, v: &mut [f64; 6]) -> bool {
        let (m_upper, m_lower) = (self.m_upper, self.m_lower);
        let total = m_upper + m_lower;
        if total <= 0.0 {
            return true;
        }
        let r1 = Balance::target_root(r0, v);
        let moved = r1 * r0.inverse();
        let upper1 = if m_upper > 0.0 { moved.transform_point(self.upper / m_upper) } else { DVec3::ZERO };
        let lower1 = if m_lower > 0.0 { self.lower / m_lower + 0.5 * (r1.translation - r0.translation) } else { DVec3::ZERO };
        let com = ((m_upper * upper1 + m_lower * lower1) / total).truncate();
        // How far the centre of mass moves per metre of root shift.
        let gain = (m_upper + 0.5 * m_lower) / total;
        let target = match goal {
            Some(g) => g,
            None => {
                let poly = &self.hull[..self.n];
                // The least move towards the polygon's centre that brings it inside.
                let centre = poly.iter().copied().sum::<DVec2>() / self.n as f64;
                let inside = if polygon_signed_distance(poly, com) >= self.margin {
                    com
                } else {
                    match entry_towards(poly, com, centre, self.margin) {
                        Some(t) => com.lerp(centre, t),
                        None => return false,
                    }
                };
                // Then off the sole it is over alone, on towards the centre.
                let out = self.soles.iter().find_map(|&sole| exit_sole(sole, inside, centre)).map_or(inside, |t| inside.lerp(centre, t));
                if out == com {
                    return true;
                }
                out
            }
        };
        let d = heading.inverse() * ((target - com) / gain).extend(0.0);
        v[1] += d.x;
        v[2] += d.y;
        true
    }
}

/// Where the segment `from → to` leaves a sole (centre, forward axis, half extents) that
/// `from` is on, as a fraction of it (at most 1); None when `from` is not on it.
fn exit_sole((centre, axis, half): (DVec2, DVec2, DVec2), from: DVec2, to: DVec2) -> Option<f64> {
    let local = |p: DVec2| DVec2::new(axis.dot(p - centre), axis.perp().dot(p - centre));
    let (a, b) = (local(from), local(to) - local(from));
    if a.x.abs() > half.x || a.y.abs() > half.y {
        return None;
    }
    // The first of the two slabs the segment leaves.
    let leave = |a: f64, b: f64, h: f64| if b.abs() < 1e-12 { f64::INFINITY } else { (b.signum() * h - a) / b };
    Some(leave(a.x, b.x, half.x).min(leave(a.y, b.y, half.y)).min(1.0))
}

/// The least `t ∈ [0, 1]` for which `from + t·(to − from)` is inside the convex polygon
/// (counter-clockwise) by at least `margin`, or None when `to` itself is not. Inside by the
/// margin means on the inner side of every edge by it, and each edge's signed distance is
/// linear along the segment: so each edge that `from` violates bounds t from below.
fn entry_towards(poly: &[DVec2], from: DVec2, to: DVec2, margin: f64) -> Option<f64> {
    let n = poly.len();
    if n < 3 {
        return None;
    }
    let mut t: f64 = 0.0;
    for k in 0..n {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        let e = b - a;
        let l = e.length();
        if l == 0.0 {
            continue;
        }
        let (d0, d1) = (e.perp_dot(from - a) / l, e.perp_dot(to - a) / l);
        if d1 < margin {
            return None;
        }
        if d0 < margin {
            t = t.max((margin - d0) / (d1 - d0));
        }
    }
    Some(t.min(1.0))
}

/// The leg's IK target (sole pose in the leg's base frame) with the root as in `q`.
fn leg_target(h: &Humanoid, q: &[f64], leg: LimbName, foot_world: &Pose) -> Pose {
    let root = Humanoid::root_pose(q);
    let base = &h.frames[h.limb(leg).base_frame];
    // The legs' base frames are on the root body in every humanoid here (the pelvis);
    // otherwise the chain between the root and the hip is taken from FK.
    let t_w_base = if base.body == 0 { root * base.placement } else { h.frame_pose_of(q, h.limb(leg).base_frame) };
    t_w_base.inverse() * *foot_world
}

/// A balance motion: the root from `r0` to `r1`, the feet fixed at `feet`.
pub struct BalanceMotion {
    base: MotionBase,
    r0: Pose,
    r1: Pose,
    feet: [Pose; 2],
    psi0: [Option<f64>; 2],
    dpsi: [f64; 2],
    hands: [usize; 2],
    /// The arms [`Balance::clear_arms`] moved aside: their joints go from start to end.
    arms_moved: [bool; 2],
}

impl Motion for BalanceMotion {
    fn base(&self) -> &MotionBase {
        &self.base
    }
    fn eval_inside(&self, s: f64, q: &mut [f64]) -> Result<(), SkillFailure> {
        let sigma = minimum_jerk(s);
        write_root(q, &interpolate_pose(&self.r0, &self.r1, sigma));
        let h = &*self.base.humanoid;
        for (k, arm) in [LimbName::LeftArm, LimbName::RightArm].into_iter().enumerate() {
            if self.arms_moved[k] {
                super::seed_blend(h, arm, &self.base.start, &self.base.end, sigma, q);
            }
        }
        for (k, leg) in [LimbName::LeftLeg, LimbName::RightLeg].into_iter().enumerate() {
            super::seed_blend(h, leg, &self.base.start, &self.base.end, sigma, q);
            let target = IkTarget::Pose(leg_target(h, q, leg, &self.feet[k]));
            let psi = self.psi0[k].map_or(0.0, |p0| p0 + self.dpsi[k] * sigma);
            solve_sample(&self.base, leg, &target, psi, s, q)?;
        }
        Ok(())
    }
    fn tracked_frames(&self, out: &mut [usize; 4]) -> usize {
        out[0] = self.hands[0];
        out[1] = self.hands[1];
        2
    }
    /// Support follows the centre of mass: validity takes it from the configuration.
    fn check_mode(&self, _s: f64) -> Option<Mode> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::entry_towards;
    use crate::math::DVec2;

    #[test]
    fn entry_towards_is_where_the_segment_gets_inside_by_the_margin() {
        // The unit square, counter-clockwise; from (−1, 0.5) towards the centre (0.5, 0.5):
        // inside by 0.1 from x = 0.1, i.e. t = 1.1 / 1.5.
        let sq = [DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(1.0, 1.0), DVec2::new(0.0, 1.0)];
        let t = entry_towards(&sq, DVec2::new(-1.0, 0.5), DVec2::new(0.5, 0.5), 0.1).unwrap();
        assert!((t - 1.1 / 1.5).abs() < 1e-12, "{t}");
        // Already inside: no move. A corner start: the later of the two edges.
        assert_eq!(entry_towards(&sq, DVec2::new(0.4, 0.6), DVec2::new(0.5, 0.5), 0.1), Some(0.0));
        let t = entry_towards(&sq, DVec2::new(-1.0, -2.0), DVec2::new(0.5, 0.5), 0.1).unwrap();
        assert!((t - 2.1 / 2.5).abs() < 1e-12, "{t}");
        // The goal itself too close to an edge: none.
        assert_eq!(entry_towards(&sq, DVec2::new(-1.0, 0.5), DVec2::new(0.95, 0.5), 0.1), None);
    }
}
