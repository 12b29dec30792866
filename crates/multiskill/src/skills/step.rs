//! The stepping skill (paper §2.2): the free foot moves to a new placement on the floor on a
//! straight line with a bell-shaped vertical lift, its yaw by slerp, leg IK at every sample;
//! the rest of the body holds, and the body stays balanced on the support foot. Applicable
//! only in single support (a foot is free: the balance skill frees it) with the trunk upright
//! (`StepSettings::max_lean`). The foot rises before it moves along the floor and comes down
//! in place (no slide), heel first where the leg needs it (`Swing`, issue 16).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::{minimum_jerk, mode_of, solve_sample, Context, Goal, Motion, MotionBase, OrbitPreference, Param, ParamDecl, ParamSpace, RepeatRule, Skill, SkillFailure, SkillKind, State};
use crate::ik::{IkTarget, OrbitChoice};
use crate::math::{rectangles_overlap, DQuat, DVec2, DVec3, Pose};
use crate::model::{IkKind, LimbName};
use crate::validity::{Contact, Mode};

/// The step region and speeds, relative to the leg length L (hip centre to sole, straight:
/// `LimbChain::length`, read from the model) and to the soles, so that a body of another
/// size gets the same steps at its size.
#[derive(Debug, Clone, PartialEq)]
pub struct StepSettings {
    /// Forward / backward reach of the free foot's centre from the support foot's, × L.
    pub forward: f64,
    pub backward: f64,
    /// Largest lateral distance between the sole centres, × L (the smallest is the sole
    /// width plus `gap`).
    pub max_width: f64,
    /// Smallest gap kept between the two soles, × the soles' mean width.
    pub gap: f64,
    /// Largest turn of the foot relative to the support foot, rad.
    pub max_turn: f64,
    /// Peak height of the foot's arc, × L.
    pub lift: f64,
    /// Mean foot speed, × L per s (0.6 m/s for a 0.97 m human leg), so that a body of another
    /// size takes as long for the same step at its size; shortest step, s (durations do not
    /// depend on the size, so neither does it).
    pub foot_speed: f64,
    pub min_duration: f64,
    /// Largest trunk lean (rad, from the standing trunk's vertical) a step starts from: a
    /// person steps upright (the trunk pitches a few degrees in gait), and a body bent over
    /// its support foot steps with its weight far from its hips. A body bent further
    /// straightens first (the balance skill). The step holds the trunk, so this bounds the
    /// lean throughout the step.
    pub max_lean: f64,
}

super::named_settings!(StepSettings, reals: [forward, backward, max_width, gap, max_turn, lift, foot_speed, min_duration, max_lean], counts: []);

impl Default for StepSettings {
    fn default() -> Self {
        StepSettings {
            forward: 0.45,
            backward: 0.25,
            max_width: 0.5,
            gap: 0.2,
            max_turn: 30f64.to_radians(),
            lift: 0.08,
            foot_speed: 0.62,
            min_duration: 0.4,
            max_lean: 15f64.to_radians(),
        }
    }
}

/// Step with one foot (or whichever is free). Parameters `[dx, dy, dyaw]`: the free foot's
/// new sole centre in the support sole's frame — `dx` forward, `dy` sideways away from the
/// support foot (metres, > 0), `dyaw` the turn relative to the support foot (rad).
pub struct Step {
    pub foot: Option<LimbName>,
    pub settings: StepSettings,
    name: String,
    space: ParamSpace,
}

impl Step {
    pub fn new(foot: Option<LimbName>, settings: StepSettings) -> Step {
        if let Some(f) = foot {
            assert!(f.is_leg(), "Step takes a leg");
        }
        // No size here: the region check (× the model's leg length) bounds the placement.
        let big = 1e3;
        let d = |name, unit, lower, upper| ParamDecl { name, unit, lower, upper };
        let space = ParamSpace {
            params: vec![d("dx", "m", -big, big), d("dy", "m", 0.0, big), d("dyaw", "rad", -std::f64::consts::PI, std::f64::consts::PI)],
        };
        let name = match foot {
            Some(LimbName::LeftLeg) => "step_left".to_string(),
            Some(_) => "step_right".to_string(),
            None => "step".to_string(),
        };
        Step { foot, settings, name, space }
    }

    /// (free leg, support leg) in this state, if the skill applies.
    fn legs(&self, mode: Mode) -> Option<(LimbName, LimbName)> {
        let l = mode.get(LimbName::LeftLeg);
        let r = mode.get(LimbName::RightLeg);
        let free = match (l, r) {
            (Contact::Free, Contact::Support) => LimbName::LeftLeg,
            (Contact::Support, Contact::Free) => LimbName::RightLeg,
            _ => return None,
        };
        if self.foot.is_some_and(|f| f != free) {
            return None;
        }
        let support = if free == LimbName::LeftLeg { LimbName::RightLeg } else { LimbName::LeftLeg };
        Some((free, support))
    }

    /// L: the leg's length (hip centre to sole, straight), read from the model.
    fn leg_length(ctx: &Context, leg: LimbName) -> f64 {
        ctx.ik.chain(leg).length()
    }

    /// The narrowest lateral distance of the sole centres: half of each sole's width and the
    /// gap, in metres.
    fn min_width(&self, ctx: &Context, free: LimbName, support: LimbName) -> f64 {
        let h = &*ctx.humanoid;
        0.5 * (h.limb(free).sole().y + h.limb(support).sole().y) + self.gap(ctx, free, support)
    }

    /// `StepSettings::gap` in metres.
    fn gap(&self, ctx: &Context, free: LimbName, support: LimbName) -> f64 {
        let h = &*ctx.humanoid;
        self.settings.gap * 0.5 * (h.limb(free).sole().y + h.limb(support).sole().y)
    }

    /// The support sole flattened onto the floor (its yaw only), and the free foot's new
    /// placement for parameter `v`.
    fn placement(ctx: &Context, q: &[f64], free: LimbName, support: LimbName, v: &[f64]) -> (Pose, Pose) {
        let h = &*ctx.humanoid;
        let poses = h.fk(q);
        let sp = h.frame_pose(&poses, h.limb(support).end_frame);
        let fwd = sp.rotation * DVec3::X;
        let yaw = fwd.y.atan2(fwd.x);
        let flat = Pose::from_parts(DVec3::new(sp.translation.x, sp.translation.y, 0.0), DQuat::from_rotation_z(yaw));
        let side = if free == LimbName::LeftLeg { 1.0 } else { -1.0 };
        let target = flat * Pose::from_parts(DVec3::new(v[0], side * v[1], 0.0), DQuat::from_rotation_z(v[2]));
        (flat, target)
    }

    /// The step region in metres for this model (the settings × the shorter leg's length,
    /// the soles): what the footstep planner's lattice is drawn from.
    pub fn region(&self, ctx: &Context) -> crate::footsteps::StepRegion {
        let h = &*ctx.humanoid;
        let s = &self.settings;
        let (left, right) = (LimbName::LeftLeg, LimbName::RightLeg);
        let l = Step::leg_length(ctx, left).min(Step::leg_length(ctx, right));
        crate::footsteps::StepRegion {
            forward: s.forward * l,
            backward: s.backward * l,
            min_width: self.min_width(ctx, left, right),
            max_width: s.max_width * l,
            max_turn: s.max_turn,
            gap: self.gap(ctx, left, right),
            sole_half: [0.5 * h.limb(left).sole(), 0.5 * h.limb(right).sole()],
        }
    }

    /// The model-scaled region check.
    fn check_region(&self, ctx: &Context, free: LimbName, support: LimbName, v: &[f64]) -> Result<(), SkillFailure> {
        let h = &*ctx.humanoid;
        let s = &self.settings;
        let l = Step::leg_length(ctx, free);
        let sole_f = h.limb(free).sole();
        let sole_s = h.limb(support).sole();
        let gap = self.gap(ctx, free, support);
        let min_width = self.min_width(ctx, free, support);
        let bad = |m: String| Err(SkillFailure::BadParam(m));
        if v[0] > s.forward * l || v[0] < -s.backward * l {
            return bad(format!("dx = {:.3} m is outside the step region [{:.3}, {:.3}] m", v[0], -s.backward * l, s.forward * l));
        }
        if v[1] > s.max_width * l || v[1] < min_width {
            return bad(format!("dy = {:.3} m is outside the step region [{:.3}, {:.3}] m", v[1], min_width, s.max_width * l));
        }
        if v[2].abs() > s.max_turn {
            return bad(format!("dyaw = {:.3} rad turns more than {:.3} rad", v[2], s.max_turn));
        }
        // No overlap of the soles (each grown by half the gap): separating axes of two
        // rectangles in the plane.
        let a = (DVec2::ZERO, 0.0f64, 0.5 * sole_s + DVec2::splat(0.5 * gap));
        let side = if free == LimbName::LeftLeg { 1.0 } else { -1.0 };
        let b = (DVec2::new(v[0], side * v[1]), v[2], 0.5 * sole_f + DVec2::splat(0.5 * gap));
        if rectangles_overlap(a, b) {
            return bad("the soles would overlap".to_string());
        }
        Ok(())
    }
}

impl Skill for Step {
    /// The parameters are relative to the body (the support foot, the root's heading
    /// frame): the same wherever the body stands.
    fn relocate(&self, p: &Param, _by: &Pose) -> Option<Param> {
        Some(p.clone())
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn kind(&self) -> SkillKind {
        SkillKind::Mobility
    }
    fn explorative(&self) -> bool {
        false
    }
    fn param_space(&self) -> &ParamSpace {
        &self.space
    }
    /// A foot free, the trunk upright (`StepSettings::max_lean`).
    fn applicable(&self, ctx: &Context, state: &State) -> bool {
        self.legs(state.mode).is_some() && super::trunk_lean(&ctx.humanoid, &state.q) <= self.settings.max_lean
    }

    /// The region is relative to the support foot, which a step does not move, and the free
    /// foot stays free: a second step of it is one step from where the first began.
    fn repeat_rule(&self) -> RepeatRule {
        RepeatRule::NotAgainFromSameMode
    }

    /// Half the samples uniform in the region; half towards the goal: the free foot placed
    /// on the support foot's side of the line to the target, as far as the region allows.
    fn sample(&self, ctx: &Context, state: &State, goal: &Goal, rng: &mut ChaCha8Rng) -> Param {
        let Some((free, support)) = self.legs(state.mode) else {
            return Param::new(&[0.0, 0.0, 0.0]);
        };
        let s = &self.settings;
        let l = Step::leg_length(ctx, free);
        let min_width = self.min_width(ctx, free, support);
        let (flat, _) = Step::placement(ctx, &state.q, free, support, &[0.0, 0.0, 0.0]);
        let local = flat.inverse_transform_point(goal.target);
        let side = if free == LimbName::LeftLeg { 1.0 } else { -1.0 };
        for _ in 0..32 {
            let (dx, dy, dyaw) = if rng.random_bool(0.5) {
                (
                    rng.random_range(-s.backward * l..=s.forward * l),
                    rng.random_range(min_width..=s.max_width * l),
                    rng.random_range(-s.max_turn..=s.max_turn),
                )
            } else {
                let dir = DVec2::new(local.x, local.y).normalize_or_zero();
                let reach = rng.random_range(0.3..=1.0) * s.forward * l;
                let heading = (local.y).atan2(local.x.max(1e-9)).clamp(-s.max_turn, s.max_turn);
                (
                    (dir.x * reach).clamp(-s.backward * l, s.forward * l),
                    (side * dir.y * reach).clamp(min_width, s.max_width * l).max(min_width + rng.random_range(0.0..0.05) * l),
                    heading * rng.random_range(0.0..=1.0),
                )
            };
            let v = [dx, dy, dyaw];
            if self.check_region(ctx, free, support, &v).is_ok() {
                return Param::new(&v);
            }
        }
        Param::new(&[0.0, min_width + 0.1 * l, 0.0])
    }

    /// The foot lifted before it moves (no slide at lift-off or touch-down), flat, or where
    /// the leg cannot lift it flat (a foot behind the body, a lowered hip), heel first with
    /// more and more toe pitch: the first swing whose IK solves throughout.
    fn instantiate(&self, ctx: &Context, state: &State, p: &Param) -> Result<Box<dyn Motion>, SkillFailure> {
        // The parameter, the mode and the landing are the same whatever the swing: once.
        let first = self.step_motion(ctx, state, p, Swing::FLAT, OrbitPreference::Current)?;
        let mut failure = None;
        for swing in Swing::tried() {
            let m = StepMotion { swing, ..first.clone() };
            match super::solves_throughout(&m) {
                Ok(()) => return Ok(Box::new(m)),
                Err(e) => failure = Some(e),
            }
        }
        Err(failure.expect("at least one swing tried"))
    }
}

/// How the swing foot travels: its toe pitch, and whether it rises before it moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Swing {
    /// Peak toe-down pitch about the toe tip while in the air, rad: the heel leaves the floor
    /// first and the foot follows the shank, as a person's does, so that a swing under a
    /// lowered hip does not need more ankle dorsiflexion than the leg has (0: flat).
    pub toe_pitch: f64,
    /// The fraction of its lift the foot rises before it moves along the floor, and comes
    /// down in place at the end: no sliding at lift-off or touch-down (0: it moves as it
    /// rises).
    pub rise: f64,
    /// The lift's height, as a fraction of the step's (`StepSettings::lift`): lower for a
    /// leg that cannot raise its foot in place so high (a turn on the spot under a hip
    /// shifted over the other foot).
    pub height: f64,
}

impl Swing {
    /// Flat, moving while it rises at the full lift. No step is made with it (every swing
    /// `tried` rises in place first): `Step::instantiate` makes the landing with it once,
    /// then tries the swings on that landing.
    pub const FLAT: Swing = Swing { toe_pitch: 0.0, rise: 0.0, height: 1.0 };

    /// The swings a step tries, in order: per entry of `LIFTS` (how high, how much of it in
    /// place), flat and then heel first by more and more toe pitch.
    pub(crate) fn tried() -> impl Iterator<Item = Swing> {
        LIFTS.into_iter().flat_map(|(height, rise)| TOE_PITCHES_DEG.map(move |d| Swing { toe_pitch: d.to_radians(), rise, height }))
    }

    /// The lift's phase σ at which the foot has risen `rise` of its height:
    /// 16σ²(1−σ)² = rise on the way up.
    fn rise_phase(&self) -> f64 {
        0.5 * (1.0 - (1.0 - self.rise.clamp(0.0, 1.0).sqrt()).sqrt())
    }
}

/// The lifts tried, in order, as (height × the step's lift, the fraction of it risen in place
/// before the foot moves): the whole lift, a quarter of it in place, then (a leg that cannot
/// lift its foot so far in place under a hip shifted over the other foot) a tenth, which
/// still keeps it clear of the floor by most of a centimetre for the human (its lift is
/// 8 cm); then lower lifts, a half and a quarter as high, risen in place an eighth of the
/// whole lift (a turn on the spot under a lowered hip).
pub(crate) const LIFTS: [(f64, f64); 4] = [(1.0, 0.25), (1.0, 0.1), (0.5, 0.25), (0.25, 0.5)];

/// The swing foot's peak toe-down pitches tried per step, degrees, flat first: a person's foot
/// leaves the floor heel first and pitches up to about 30-40° toes down early in the swing.
const TOE_PITCHES_DEG: [f64; 4] = [0.0, 15.0, 30.0, 45.0];

impl Step {
    /// [`Skill::instantiate`] with another swing (the walk's steps), the landing's leg IK
    /// preferring the standing posture's orbit ([`OrbitPreference::Standing`]).
    pub fn instantiate_swing(&self, ctx: &Context, state: &State, p: &Param, swing: Swing) -> Result<Box<dyn Motion>, SkillFailure> {
        Ok(Box::new(self.step_motion(ctx, state, p, swing, OrbitPreference::Standing)?))
    }

    fn step_motion(&self, ctx: &Context, state: &State, p: &Param, swing: Swing, prefer: OrbitPreference) -> Result<StepMotion, SkillFailure> {
        self.space.check(p)?;
        let Some((free, support)) = self.legs(state.mode) else {
            return Err(SkillFailure::NotApplicable(format!("mode {} has no free foot to step with", state.mode)));
        };
        let v = p.as_slice();
        self.check_region(ctx, free, support, v)?;
        let h = &*ctx.humanoid;
        let poses = h.fk(&state.q);
        let f0 = h.frame_pose(&poses, h.limb(free).end_frame);
        let (_, f1) = Step::placement(ctx, &state.q, free, support, v);
        let t_w_base = h.frame_pose(&poses, h.limb(free).base_frame);
        let l = Step::leg_length(ctx, free);
        let chain = ctx.ik.chain(free);
        let psi0 = ctx.ik.orbit_angle(free, &state.q);
        let mut q1 = state.q.clone();
        let orbit = OrbitChoice::Intervals { preferred: prefer.of(ctx, free, psi0).unwrap_or(0.0) };
        let sol = ctx
            .ik
            .solve(h, free, &IkTarget::Pose(t_w_base.inverse() * f1), orbit, &mut q1)
            .map_err(|failure| SkillFailure::Ik { s: 1.0, failure })?;
        let travel = (f1.translation - f0.translation).length();
        let lift = self.settings.lift * l;
        let length = travel + 2.0 * lift;
        let duration = (length / (self.settings.foot_speed * l)).max(self.settings.min_duration);
        let end_mode = mode_of(ctx, &q1).unwrap_or(state.mode);
        let leg7 = matches!(chain.kind, IkKind::Leg7 | IkKind::Arm7);
        Ok(StepMotion {
            base: MotionBase::from_state(ctx, self.name.clone(), p.clone(), state, q1, end_mode, duration, length),
            free,
            t_w_base,
            f0,
            f1,
            lift,
            psi0: if leg7 { psi0 } else { None },
            dpsi: match (psi0, sol.psi) {
                (Some(a), Some(b)) if leg7 => crate::ik::subproblems::wrap_angle(b - a),
                _ => 0.0,
            },
            end_frame: h.limb(free).end_frame,
            swing,
            toe: DVec3::new(0.5 * h.limb(free).sole().x, 0.0, 0.0),
        })
    }
}

/// A step: the free foot from `f0` to `f1` (world) on a straight line plus a vertical arc.
#[derive(Clone)]
pub struct StepMotion {
    base: MotionBase,
    free: LimbName,
    t_w_base: Pose,
    f0: Pose,
    f1: Pose,
    lift: f64,
    psi0: Option<f64>,
    dpsi: f64,
    end_frame: usize,
    swing: Swing,
    /// The toe tip in the sole frame.
    toe: DVec3,
}

impl StepMotion {
    /// The foot's world pose at phase s.
    pub fn foot_pose(&self, s: f64) -> Pose {
        swing_pose(&self.f0, &self.f1, self.lift, self.swing, self.toe, s)
    }
}

/// A swing foot's world pose at phase `s` of its swing from `f0` to `f1` (the step's, and the
/// walk's dynamic gait's): it rises `swing.rise` of its lift in place, moves along the floor
/// on a minimum-jerk profile under a bell-shaped lift of `swing.height × lift`, and comes down
/// in place; with a toe pitch, the heel leaves first. `toe`: the toe tip in the sole frame.
pub(crate) fn swing_pose(f0: &Pose, f1: &Pose, lift: f64, swing: Swing, toe: DVec3, s: f64) -> Pose {
    let sigma = minimum_jerk(s);
    // Along the floor: with the whole lift, or only above the height it rises first.
    let start = swing.rise_phase();
    let along = if start > 0.0 { minimum_jerk((sigma - start) / (1.0 - 2.0 * start)) } else { sigma };
    let mut p = f0.translation.lerp(f1.translation, along);
    // Bell-shaped lift: 16σ²(1−σ)², zero with zero slope at both ends, 1 at σ = ½.
    p.z += swing.height * lift * 16.0 * sigma * sigma * (1.0 - sigma) * (1.0 - sigma);
    let flat = Pose::from_parts(p, f0.rotation.slerp(f1.rotation, along));
    if swing.toe_pitch == 0.0 {
        return flat;
    }
    // Toes down about the toe tip, most a third of the way (27/4·σ(1−σ)², peak 1 at
    // σ = ⅓): the heel rises first, and the foot lands flat (a double root at σ = 1).
    let w = 6.75 * sigma * (1.0 - sigma) * (1.0 - sigma);
    let about_toe = Pose::from_parts(toe, DQuat::IDENTITY) * Pose::from_parts(DVec3::ZERO, DQuat::from_rotation_y(swing.toe_pitch * w)) * Pose::from_parts(-toe, DQuat::IDENTITY);
    flat * about_toe
}

impl Motion for StepMotion {
    fn base(&self) -> &MotionBase {
        &self.base
    }
    fn eval_inside(&self, s: f64, q: &mut [f64]) -> Result<(), SkillFailure> {
        let target = IkTarget::Pose(self.t_w_base.inverse() * self.foot_pose(s));
        let sigma = minimum_jerk(s);
        super::seed_blend(&self.base.humanoid, self.free, &self.base.start, &self.base.end, sigma, q);
        let psi = self.psi0.map_or(0.0, |p0| p0 + self.dpsi * sigma);
        solve_sample(&self.base, self.free, &target, psi, s, q)
    }
    fn tracked_frames(&self, out: &mut [usize; 4]) -> usize {
        out[0] = self.end_frame;
        1
    }
    /// In the air the body stands on the support foot alone; at landing, the feet say.
    fn check_mode(&self, s: f64) -> Option<Mode> {
        if s >= 1.0 {
            None
        } else {
            Some(self.base.start_mode)
        }
    }
}
