//! The walk's dynamic gait (issue 16): a footstep plan walked as a person walks, the weight
//! carried from sole to sole without stopping, instead of a statically balanced weight shift
//! and step per footstep.
//!
//! The zero-moment point (ZMP) follows a reference that stays at the support sole's centre
//! while the other foot swings and moves on to the next sole while both feet are down. The
//! centre of mass follows from the cart-table model (Kajita et al., ICRA 2003):
//! p = c − (z_c / g) c̈, written at the nodes of a grid of spacing `DT` as
//! −a c_{k−1} + (1 + 2a) c_k − a c_{k+1} = p_k, a = z_c / (g DT²), with both ends given: one
//! tridiagonal, diagonally dominant solve per horizontal axis (the Thomas algorithm). The
//! reference starts with the ZMP held where the centre of mass stands (`LEAD_TC` time
//! constants) and ends held at the final stance's mid-point (`SETTLE_TC`): the solution's
//! departure from the reference decays as e^{−t/T_c} towards both ends, so the body starts
//! and stops nearly at rest.
//!
//! The body at a time: the root upright at the walking height, turned halfway between the
//! soles' headings (and over a swing from one such heading to the next), placed so that the
//! whole-body centre of mass is on the solved one; the
//! legs by their IK to the soles (the swing foot on the step skill's swing: risen in place,
//! moved, set down in place); the arms and the trunk as they start. The root's offset from
//! the centre of mass is fitted at nodes `FIT_NODES_PER_SWING` to a swing (an iteration on
//! the exact centre of mass, each step the error over how far the centre of mass followed the
//! root: a secant) and interpolated between: a motion's evaluation solves the legs only.
//! The 7-DoF legs keep their standing orbit angle (knee swivel) where the joint limits allow
//! it, and where not, swing away from it on a smooth envelope of the change needed
//! (`swivel_envelope`).
//!
//! What validity checks against the support polygon is the motion's ZMP
//! ([`Motion::balance_point`]), not the centre of mass: in single support the centre of mass
//! is between the feet, and the body is balanced by its acceleration. The swing leg's
//! momentum, which the cart-table model leaves out, is corrected by a dynamics filter on the
//! bodies' masses and their own angular momentum, its passes relaxed (`relaxation`) until
//! the fitted body's ZMP is within `FILTER_TOLERANCE` of the balance margin of the reference. MuJoCo's inverse
//! dynamics at the plan's own timing (docs/walking.md) puts the ZMP at least 1 cm inside the
//! soles throughout every shipped human walk.

use super::step::{swing_pose, Swing};
use super::{write_root, Context, Motion, MotionBase, OrbitPreference, Param, SkillFailure, State};
use crate::footsteps::{wrap, Foot, Footstep};
use crate::ik::{IkTarget, OrbitChoice};
use crate::math::{DQuat, DVec2, DVec3, Pose};
use crate::model::LimbName;
use crate::validity::{Contact, Mode};

/// Gravity, m/s² (the cart-table model's).
const GRAVITY: f64 = 9.81;

/// The ZMP grid's spacing, s (largest: a span is a whole number of nodes).
const DT: f64 = 0.01;

/// The whole-body centre of mass is fitted at nodes spaced so that a swing holds at least
/// this many (the root's offset from it, and the ZMP error the dynamics filter corrects, are
/// interpolated between). The filter's second differences and the root's interpolation
/// follow the swing leg's acceleration only on a grid this fine: with 12 per swing (every
/// 40 ms for the human) MuJoCo's inverse dynamics put the ZMP up to 1 cm outside the soles
/// in most walks, with 24 (20 ms) it stayed 11 mm inside in all but the turn round (where the
/// knee's swivel was the rest: `swivel_envelope`). Finer than the ZMP grid (`DT`) it cannot be.
const FIT_NODES_PER_SWING: f64 = 24.0;

/// The fit's iterations at most, and the centre-of-mass error at which it stops, m: twice it
/// over the fit spacing squared is the noise in the filter's accelerations (2e-6 m at 20 ms:
/// 0.01 m/s², a millimetre of the human's ZMP).
const FIT_ITERATIONS: usize = 12;
const FIT_TOLERANCE: f64 = 2e-6;

/// The dynamics filter's passes at most: each moves the reference by the fitted body's ZMP
/// error (accumulated, relaxed: `relaxation`) and fits again, until that error is below
/// `FILTER_TOLERANCE` of the balance margin at every node (the human's corridor walk takes
/// three).
const FILTER_PASSES: usize = 6;

/// The fitted body's ZMP error at which the filter stops, as a fraction of the balance margin
/// (`validity::Options::balance_margin`: 2 mm of its 1 cm): the ZMP validity checks is the
/// fitted body's own whatever it is; this is how near the reference (the soles' centres) it
/// is brought.
const FILTER_TOLERANCE: f64 = 0.2;

/// How long a leg's orbit angle takes to swing away from the standing one where that one is
/// infeasible (and back), in the cart-table time constant (0.15 s for the human): a knee
/// snapped onto its limit for a few tens of milliseconds put MuJoCo's ZMP 15 cm outside the
/// soles in a turn.
const SWIVEL_RAMP_TC: f64 = 0.5;

/// The ZMP held where the centre of mass stands before the first transfer, and at the final
/// mid-point after the last, in time constants: the solution's velocity at the ends is about
/// e^{−LEAD_TC} and e^{−SETTLE_TC} of its speed in the walk.
const LEAD_TC: f64 = 2.0;
const SETTLE_TC: f64 = 3.0;

/// The gait's timing, in the cart-table model's time constant T_c = √(z_c / g) (0.31 s for the
/// human, 0.17 s for hoap3): a body of another size walks at its own pace (a pendulum's, as
/// Froude scaling has it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaitTiming {
    /// Single support (the swing), × T_c.
    pub single: f64,
    /// Double support between two steps (the ZMP carried to the next sole), × T_c.
    pub double: f64,
    /// The first transfer (from between the feet to the first support sole) and the last
    /// (to the final stance's mid-point), × T_c: from and to rest.
    pub first: f64,
}

impl Default for GaitTiming {
    /// The human's: a step (single and double support) of 0.65 s (a slow walk: 0.5-0.6 s is
    /// usual), the swing 0.5 s.
    fn default() -> Self {
        GaitTiming { single: 1.6, double: 0.5, first: 1.0 }
    }
}

/// One span of the walk: both feet down, or one swinging.
#[derive(Debug, Clone, Copy)]
enum Phase {
    /// Both feet down; the ZMP carried from `from` to `to`.
    Double { from: DVec2, to: DVec2 },
    /// `swing` moves from `f0` to `f1` (flat on the floor at both ends) as `profile` has it;
    /// the ZMP at `zmp`, on the other sole.
    Single { swing: Foot, f0: Pose, f1: Pose, profile: Swing, zmp: DVec2 },
}

#[derive(Debug, Clone, Copy)]
struct Span {
    t0: f64,
    t1: f64,
    /// The soles' poses at the span's start.
    feet: [Pose; 2],
    phase: Phase,
}

/// The yaw of a sole's pose.
fn yaw_of(p: &Pose) -> f64 {
    let fwd = p.rotation * DVec3::X;
    fwd.y.atan2(fwd.x)
}

fn flat(f: &Footstep) -> Pose {
    Pose::from_parts(DVec3::new(f.x, f.y, 0.0), DQuat::from_rotation_z(f.yaw))
}

/// The dynamic gait along footsteps: one motion from double support to double support at
/// the final stance.
pub struct GaitMotion {
    base: MotionBase,
    spans: Vec<Span>,
    /// The root's position on the floor at each grid node.
    roots: Vec<DVec2>,
    /// The reference ZMP at each grid node.
    zmp: Vec<DVec2>,
    /// The root's height, and its tilt (the standing root's, heading removed).
    z: f64,
    tilt: DQuat,
    /// Each leg's base frame in the root's frame (the joints between stay as they start).
    base_in_root: [Pose; 2],
    /// The 7-DoF legs' preferred orbit angles (the standing posture's).
    psi: [Option<f64>; 2],
    /// The swing's lift (m) and each sole's toe tip in its frame.
    lift: f64,
    toe: [DVec3; 2],
    frames: [usize; 4],
    /// The legs' joint indices in q, and their values at each fit node (`fit_nodes`): the
    /// IK's seed at a time is interpolated from them, so that every evaluation takes the
    /// branch the fit took.
    leg_joints: Vec<usize>,
    seeds: Vec<f64>,
    fit_nodes: Vec<usize>,
    /// The legs' orbit angles at each fit node (the IK's preference between them).
    fit_psi: Vec<[f64; 2]>,
}

/// The body fitted to a centre-of-mass path at the fit nodes (`GaitMotion::fit`).
struct Fitted {
    /// The root's offset from the centre of mass, per node.
    offsets: Vec<DVec2>,
    /// Each body's centre of mass (world) and orientation, `h.bodies` per node.
    bodies: Vec<(DVec3, DQuat)>,
    /// The legs' joints (`leg_joints`), per node.
    seeds: Vec<f64>,
    /// The last node's configuration.
    end: Vec<f64>,
    /// The legs' orbit angles per node: `fit_psi`'s where the legs can take them, else the
    /// nearest they can.
    psi: Vec<[f64; 2]>,
}

/// What a gait is made from: the model's timing and swing.
pub struct GaitSpec<'a> {
    pub timing: GaitTiming,
    /// The swing's peak lift, m.
    pub lift: f64,
    /// The swings tried for a step whose legs cannot make the first, in order.
    pub swings: &'a [Swing],
    /// Where on a support sole the ZMP is held: its centre (0) or this fraction of its half
    /// width towards the other sole.
    pub inward: f64,
}

impl GaitMotion {
    /// The gait from `state` (both feet down, upright at the walking height, at rest) along
    /// `steps`. `Err` when a leg cannot reach its sole at some time with any swing tried
    /// (the walk then steps statically).
    pub fn new(ctx: &Context, state: &State, steps: &[Footstep], spec: &GaitSpec, param: Param) -> Result<GaitMotion, SkillFailure> {
        let h = &*ctx.humanoid;
        if steps.is_empty() || spec.swings.is_empty() {
            return Err(SkillFailure::NotApplicable("a gait needs footsteps and a swing".into()));
        }
        let poses = h.fk(&state.q);
        let legs = [LimbName::LeftLeg, LimbName::RightLeg];
        let mut feet = legs.map(|l| h.frame_pose(&poses, h.limb(l).end_frame));
        let root = crate::model::Humanoid::root_pose(&state.q);
        let base_in_root = legs.map(|l| root.inverse() * h.frame_pose(&poses, h.limb(l).base_frame));
        let com = h.com(&poses);
        let zc = com.z - feet[0].translation.z.min(feet[1].translation.z);
        if zc.is_nan() || zc <= 0.0 {
            return Err(SkillFailure::NotApplicable("the centre of mass is not above the soles".into()));
        }
        let tc = (zc / GRAVITY).sqrt();
        let t = &spec.timing;
        let fwd = root.rotation * DVec3::X;
        let tilt = DQuat::from_rotation_z(-fwd.y.atan2(fwd.x)) * root.rotation;

        // The spans: lead, first transfer, then per footstep its swing and a transfer.
        let mut spans = Vec::with_capacity(2 * steps.len() + 3);
        let mut at = 0.0;
        let mut push = |spans: &mut Vec<Span>, len: f64, feet: [Pose; 2], phase: Phase| {
            // Whole grid nodes, so that a span starts and ends on a node.
            let len = (len / DT).round().max(1.0) * DT;
            spans.push(Span { t0: at, t1: at + len, feet, phase });
            at += len;
        };
        let c0 = com.truncate();
        // The ZMP's point on a support sole: its centre, moved `spec.inward` of its half width
        // towards the other sole (less sway for a wide stance, less margin to the sole's edge).
        let half_width = legs.map(|l| 0.5 * h.limb(l).sole().y);
        let point = |feet: &[Pose; 2], k: usize| {
            let c = feet[k].translation.truncate();
            let side = (feet[k].rotation * DVec3::Y).truncate();
            let toward = (feet[1 - k].translation.truncate() - c).dot(side).signum();
            c + side * toward * spec.inward * half_width[k]
        };
        push(&mut spans, LEAD_TC * tc, feet, Phase::Double { from: c0, to: c0 });
        push(&mut spans, t.first * tc, feet, Phase::Double { from: c0, to: point(&feet, steps[0].foot.other().index()) });
        for (i, f) in steps.iter().enumerate() {
            let (k, s) = (f.foot.index(), f.foot.other().index());
            let f1 = flat(f);
            let support = point(&feet, s);
            push(&mut spans, t.single * tc, feet, Phase::Single { swing: f.foot, f0: feet[k], f1, profile: spec.swings[0], zmp: support });
            feet[k] = f1;
            match steps.get(i + 1) {
                Some(next) => {
                    let to = point(&feet, next.foot.other().index());
                    push(&mut spans, t.double * tc, feet, Phase::Double { from: support, to });
                }
                None => {
                    let centre = |p: &Pose| p.translation.truncate();
                    let mid = 0.5 * (centre(&feet[0]) + centre(&feet[1]));
                    push(&mut spans, t.first * tc, feet, Phase::Double { from: support, to: mid });
                    push(&mut spans, SETTLE_TC * tc, feet, Phase::Double { from: mid, to: mid });
                }
            }
        }
        let duration = at;
        let n = (duration / DT).round() as usize;
        let dt = duration / n as f64;

        // The reference ZMP at the nodes, and the centre of mass it asks for.
        let mut zmp = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let tk = k as f64 * dt;
            zmp.push(zmp_of(&spans[span_at(&spans, tk)], tk));
        }
        let mut c = cart_table(&zmp, c0, zmp[n], zc / (GRAVITY * dt * dt));

        let psi = legs.map(|l| OrbitPreference::Standing.of(ctx, l, ctx.ik.orbit_angle(l, &state.q)));
        let toe = legs.map(|l| DVec3::new(0.5 * h.limb(l).sole().x, 0.0, 0.0));
        let frames = [LimbName::LeftLeg, LimbName::RightLeg, LimbName::LeftArm, LimbName::RightArm].map(|l| h.limb(l).end_frame);
        let mut m = GaitMotion {
            base: MotionBase::from_state(ctx, "walk".into(), param, state, state.q.clone(), state.mode, duration, 0.0),
            spans,
            roots: Vec::new(),
            zmp,
            z: root.translation.z,
            tilt,
            base_in_root,
            psi,
            lift: spec.lift,
            toe,
            frames,
            leg_joints: legs.iter().flat_map(|&l| h.limb(l).joints.iter().map(|&j| crate::model::ROOT_NQ + j)).collect(),
            seeds: Vec::new(),
            fit_nodes: Vec::new(),
            fit_psi: Vec::new(),
        };

        // The root's offset from the centre of mass, fitted at every `every`-th node (and the
        // last). The cart-table model leaves out the swing leg's angular momentum; the ZMP of
        // the fitted body is then computed, the reference moved by its error and the fit made
        // again (Kajita's dynamics filter) until the error is within `tolerance`.
        // Validity is given the ZMP of the body finally fitted.
        let every = ((t.single * tc / FIT_NODES_PER_SWING) / dt).floor().max(1.0) as usize;
        let mut fit_nodes: Vec<usize> = (0..=n).step_by(every).collect();
        if *fit_nodes.last().expect("node 0") != n {
            fit_nodes.push(n);
        }
        let start_offset = root.translation.truncate() - c0;
        // The legs' orbit angles: the standing ones where they are feasible; the first fit
        // finds where they are not, and the later fits take a smooth envelope of the change
        // needed there (`swivel_envelope`), so that the knees swing out and back in time
        // rather than snapping to a limit and off it (a spike of the ZMP).
        let standing = m.psi.map(|p| p.unwrap_or(0.0));
        m.fit_psi = vec![standing; fit_nodes.len()];
        let ramp = ((SWIVEL_RAMP_TC * tc) / (every as f64 * dt)).round().max(1.0) as usize;
        let mut needed = vec![[0.0f64; 2]; fit_nodes.len()];
        // Nodes whose preferred angles the legs could not take need that much change at least;
        // true when some did.
        let more_needed = |needed: &mut [[f64; 2]], preferred: &[[f64; 2]], solved: &[[f64; 2]]| {
            let mut more = false;
            for ((need, pref), solved) in needed.iter_mut().zip(preferred).zip(solved) {
                for i in 0..2 {
                    let (d, p) = (wrap(solved[i] - standing[i]), wrap(pref[i] - standing[i]));
                    if (d - p).abs() > 1e-9 && d.abs() > need[i].abs() {
                        need[i] = d;
                        more = true;
                    }
                }
            }
            more
        };
        let mut fitted = m.fit(state, &fit_nodes, &c, start_offset, &[], spec.swings)?;
        if more_needed(&mut needed, &m.fit_psi, &fitted.psi) {
            m.fit_psi = swivel_envelope(&needed, standing, ramp);
            fitted = m.fit(state, &fit_nodes, &c, start_offset, &[], spec.swings)?;
        }
        let tolerance = FILTER_TOLERANCE * crate::validity::Options::default().balance_margin;
        let mut filtered = m.zmp.clone();
        let (mut omega, mut last_error) = (1.0, Vec::new());
        let mut pass = 0;
        let error = loop {
            let error = zmp_error(h, &fit_nodes, &fitted.bodies, &m.zmp, dt);
            if pass == FILTER_PASSES || error.iter().all(|e| e.length() < tolerance) {
                break error;
            }
            if !last_error.is_empty() {
                omega = relaxation(&error, &last_error, omega);
            }
            for (f, e) in filtered.iter_mut().zip(&error) {
                *f -= omega * *e;
            }
            if more_needed(&mut needed, &m.fit_psi, &fitted.psi) {
                m.fit_psi = swivel_envelope(&needed, standing, ramp);
            }
            c = cart_table(&filtered, c0, filtered[n], zc / (GRAVITY * dt * dt));
            // Each node's fit starts from the last pass's root offset there.
            let warm = std::mem::take(&mut fitted.offsets);
            fitted = m.fit(state, &fit_nodes, &c, start_offset, &warm, spec.swings)?;
            last_error = error;
            pass += 1;
        };
        // An evaluation between two fit nodes prefers the angles the legs took there.
        let Fitted { offsets, seeds, end: last, psi, .. } = fitted;
        m.fit_psi = psi;
        for (p, e) in m.zmp.iter_mut().zip(&error) {
            *p += *e;
        }
        // The root at every node: the centre of mass plus the offset, interpolated between the
        // fit nodes by Catmull-Rom (velocities continuous: the physics check differentiates
        // the motion twice).
        let mut roots = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let j = fit_nodes.partition_point(|&f| f <= k).saturating_sub(1).min(fit_nodes.len() - 2);
            let (a, b) = (fit_nodes[j], fit_nodes[j + 1]);
            let u = (k - a) as f64 / (b - a) as f64;
            let before = offsets[j.saturating_sub(1)];
            let after = offsets[(j + 2).min(offsets.len() - 1)];
            roots.push(c[k] + catmull_rom(before, offsets[j], offsets[j + 1], after, u));
        }
        m.roots = roots;
        m.seeds = seeds;
        m.fit_nodes = fit_nodes;
        m.base.end = last;
        Ok(m)
    }

    /// The body fitted to the centre of mass `c` at the fit nodes ([`Fitted`]), each node's
    /// root offset iterated from `warm`'s (a last pass's) or else the node before's
    /// (`start_offset` for the first). A node whose legs cannot be solved moves its swing span
    /// to the next swing in `swings` and the fit goes back to that span's start; `Err` when
    /// none is left (or the failing span is not a swing).
    fn fit(&mut self, state: &State, nodes: &[usize], c: &[DVec2], start_offset: DVec2, warm: &[DVec2], swings: &[Swing]) -> Result<Fitted, SkillFailure> {
        let dt = self.base.duration / (self.zmp.len() - 1) as f64;
        let h = self.base.humanoid.clone();
        let nb = h.bodies.len();
        let mut offsets = vec![DVec2::ZERO; nodes.len()];
        let mut masses = vec![(DVec3::ZERO, DQuat::IDENTITY); nodes.len() * nb];
        let nl = self.leg_joints.len();
        let mut seeds = vec![0.0; nodes.len() * nl];
        // The orbit angles solved per node (`fit_psi`'s preferred): an evaluation between two
        // nodes prefers theirs, interpolated, so that ψ varies smoothly (where the preferred ψ
        // is infeasible the nearest feasible one, taken afresh per evaluation, had kinks:
        // spikes of acceleration, and of the ZMP, in a walk backwards).
        let mut psis = self.fit_psi.clone();
        let mut node_psi = psis[0];
        let mut q = state.q.clone();
        let mut body = vec![Pose::IDENTITY; nb];
        let mut tried = vec![0usize; self.spans.len()];
        let mut offset = start_offset;
        // How far the centre of mass moves with the root (see below).
        let mut follow = 1.0f64;
        let mut j = 0;
        while j < nodes.len() {
            let k = nodes[j];
            let tk = k as f64 * dt;
            let si = span_at(&self.spans, tk);
            let mut root_xy = c[k] + warm.get(j).copied().unwrap_or(offset);
            let mut solved = Ok(());
            let mut last: Option<(DVec2, DVec2)> = None;
            for _ in 0..FIT_ITERATIONS {
                solved = self.pose_at(si, tk, root_xy, self.fit_psi[j], &mut q).map(|psi| node_psi = psi);
                if solved.is_err() {
                    break;
                }
                h.fk_into(&q, &mut body);
                let com = h.com(&body).truncate();
                let err = c[k] - com;
                if err.length() < FIT_TOLERANCE {
                    break;
                }
                // The centre of mass follows the root by a factor below one (the feet stay
                // put, the legs move partly): the step is the error over that factor, measured
                // between iterations (a secant; the first and the next node's reuse it).
                if let Some((r0, c0)) = last {
                    let dr = root_xy - r0;
                    if dr.length_squared() > 1e-18 {
                        follow = ((com - c0).dot(dr) / dr.length_squared()).clamp(0.3, 1.5);
                    }
                }
                last = Some((root_xy, com));
                root_xy += err / follow;
            }
            if let Err((leg, e)) = solved {
                // Another swing where the swing leg failed (the feet do not move in the other
                // spans, and another swing does not move the support leg).
                if !matches!(self.spans[si].phase, Phase::Single { swing, .. } if swing.index() == leg) {
                    return Err(e);
                }
                tried[si] += 1;
                let Some(&next) = swings.get(tried[si]) else {
                    return Err(e);
                };
                if let Phase::Single { profile, .. } = &mut self.spans[si].phase {
                    *profile = next;
                }
                let start = self.spans[si].t0;
                j = nodes.iter().position(|&k| k as f64 * dt >= start - 1e-9).unwrap_or(0);
                offset = if j > 0 { offsets[j - 1] } else { start_offset };
                q.copy_from_slice(&state.q);
                continue;
            }
            offset = root_xy - c[k];
            offsets[j] = offset;
            for (b, out) in masses[j * nb..(j + 1) * nb].iter_mut().enumerate() {
                *out = (body[b].transform_point(h.bodies[b].com), body[b].rotation);
            }
            for (i, &k) in self.leg_joints.iter().enumerate() {
                seeds[j * nl + i] = q[k];
            }
            psis[j] = node_psi;
            j += 1;
        }
        Ok(Fitted { offsets, bodies: masses, seeds, end: q, psi: psis })
    }

    /// The soles' poses at time `t` of span `si`, and the root's heading: halfway between the
    /// soles' while both are down, and turned from the one to the next over the whole swing
    /// (minimum jerk), not with the swing foot (which turns in the middle of its swing: the
    /// trunk and arms turned so fast moved the ZMP out of the soles by up to 12 cm in a turn).
    fn feet_at(&self, si: usize, t: f64) -> ([Pose; 2], f64) {
        let sp = &self.spans[si];
        let mut feet = sp.feet;
        let halfway = |a: &Pose, b: &Pose| {
            let (a, b) = (yaw_of(a), yaw_of(b));
            wrap(a + 0.5 * wrap(b - a))
        };
        if let Phase::Single { swing, f0, f1, profile, .. } = sp.phase {
            let u = ((t - sp.t0) / (sp.t1 - sp.t0)).clamp(0.0, 1.0);
            feet[swing.index()] = swing_pose(&f0, &f1, self.lift, profile, self.toe[swing.index()], u);
            let support = &sp.feet[swing.other().index()];
            let (h0, h1) = (halfway(support, &f0), halfway(support, &f1));
            return (feet, wrap(h0 + wrap(h1 - h0) * super::minimum_jerk(u)));
        }
        (feet, halfway(&feet[0], &feet[1]))
    }

    /// Writes the configuration at time `t` of span `si` with the root at `root_xy` into `q`
    /// (which holds the start, or a configuration near this one: the IK's seed).
    /// `Err`: the leg (0 left, 1 right) whose IK has no solution, and why.
    /// `psi`: the legs' preferred orbit angles (7-DoF legs), tried first; returns those solved.
    fn pose_at(&self, si: usize, t: f64, root_xy: DVec2, psi: [f64; 2], q: &mut [f64]) -> Result<[f64; 2], (usize, SkillFailure)> {
        let (feet, heading) = self.feet_at(si, t);
        let root = Pose::from_parts(root_xy.extend(self.z), (DQuat::from_rotation_z(heading) * self.tilt).normalize());
        write_root(q, &root);
        let h = &*self.base.humanoid;
        let s = t / self.base.duration;
        let mut solved = psi;
        for (i, leg) in [LimbName::LeftLeg, LimbName::RightLeg].into_iter().enumerate() {
            let base = root * self.base_in_root[i];
            let target = IkTarget::Pose(base.inverse() * feet[i]);
            let sol = match self.base.ik.solve(h, leg, &target, OrbitChoice::Fixed(psi[i]), q) {
                Ok(sol) => sol,
                Err(_) => self.base.ik.solve(h, leg, &target, OrbitChoice::Intervals { preferred: psi[i] }, q).map_err(|failure| (i, SkillFailure::Ik { s, failure }))?,
            };
            solved[i] = sol.psi.unwrap_or(psi[i]);
        }
        Ok(solved)
    }

    /// The span at phase `s` and its time.
    fn at(&self, s: f64) -> (usize, f64) {
        let t = s.clamp(0.0, 1.0) * self.base.duration;
        (span_at(&self.spans, t), t)
    }

    /// The reference ZMP at phase `s` (interpolated between the grid's nodes).
    pub fn zmp(&self, s: f64) -> DVec2 {
        let (k, u) = self.node(s);
        self.zmp[k].lerp(self.zmp[k + 1], u)
    }

    fn node(&self, s: f64) -> (usize, f64) {
        let x = s.clamp(0.0, 1.0) * (self.roots.len() - 1) as f64;
        let k = (x.floor() as usize).min(self.roots.len() - 2);
        (k, x - k as f64)
    }
}

/// The ZMP of the bodies (`masses`: each one's centre of mass and rotation, per fit node),
/// less the reference `zmp`, at every grid node (interpolated between the fit nodes; zero at
/// the ends, where the body is at rest): p_x = (Σ mᵢ((z̈ᵢ + g) xᵢ − ẍᵢ zᵢ) − Σ L̇ᵢ,y) / Σ
/// mᵢ(z̈ᵢ + g), p_y likewise with + L̇ᵢ,x, by differences over the fit nodes. Lᵢ = Iᵢ ωᵢ is
/// the body's own angular momentum about its centre of mass (its inertia in world axes, its
/// angular velocity from the rotation between nodes): the swing leg's links turn fast
/// through a long step. Left out (point masses), the human's 0.32 m steps had MuJoCo's
/// inverse-dynamics ZMP up to 9.6 cm outside the soles; with it, up to 7.4 cm.
fn zmp_error(h: &crate::model::Humanoid, nodes: &[usize], masses: &[(DVec3, DQuat)], zmp: &[DVec2], dt: f64) -> Vec<DVec2> {
    let nb = h.bodies.len();
    let mut at_nodes = vec![DVec2::ZERO; nodes.len()];
    for j in 1..nodes.len().saturating_sub(1) {
        let (h1, h2) = ((nodes[j] - nodes[j - 1]) as f64 * dt, (nodes[j + 1] - nodes[j]) as f64 * dt);
        let (mut num, mut den) = (DVec2::ZERO, 0.0);
        for b in 0..nb {
            let m = h.bodies[b].mass;
            if m <= 0.0 {
                continue;
            }
            let ((x0, r0), (x1, r1), (x2, r2)) = (masses[(j - 1) * nb + b], masses[j * nb + b], masses[(j + 1) * nb + b]);
            let acc = 2.0 * (h1 * x2 - (h1 + h2) * x1 + h2 * x0) / (h1 * h2 * (h1 + h2));
            num += m * ((acc.z + GRAVITY) * x1.truncate() - acc.truncate() * x1.z);
            den += m * (acc.z + GRAVITY);
            // The angular momentum half a step before and after the node, its rate between.
            let inertia = h.bodies[b].inertia;
            let world = |r: DQuat| {
                let m = crate::math::DMat3::from_quat(r);
                m * inertia * m.transpose()
            };
            let (i0, i1, i2) = (world(r0), world(r1), world(r2));
            // The rotation from one node to the next, the short way round.
            let turn = |a: DQuat, b: DQuat| {
                let q = b * a.inverse();
                if q.w < 0.0 { -q } else { q }.to_scaled_axis()
            };
            let before = 0.5 * (i0 + i1) * (turn(r0, r1) / h1);
            let after = 0.5 * (i1 + i2) * (turn(r1, r2) / h2);
            let rate = (after - before) / (0.5 * (h1 + h2));
            num += DVec2::new(-rate.y, rate.x);
        }
        at_nodes[j] = num / den - zmp[nodes[j]];
    }
    let mut out = Vec::with_capacity(zmp.len());
    for k in 0..zmp.len() {
        let j = nodes.partition_point(|&f| f <= k).saturating_sub(1).min(nodes.len() - 2);
        let u = (k - nodes[j]) as f64 / (nodes[j + 1] - nodes[j]) as f64;
        out.push(at_nodes[j].lerp(at_nodes[j + 1], u));
    }
    out
}

/// The factor the dynamics filter's next correction is scaled by, from its last two errors
/// (`last` the one corrected by `omega`, `error` what was left): the body's ZMP follows the
/// reference with a gain g that is not one (the swing leg's error overshoots: a first
/// correction of 0.4 m left 0.2 m of the other sign in the human's corridor walk), measured
/// as g = (1 − ⟨error, last⟩ / ⟨last, last⟩) / omega, and the next correction divided by it
/// (kept within 0.3–3). The same walk went from 0.4 m to 1.4 mm in three passes, where
/// corrections unscaled left 27 mm.
fn relaxation(error: &[DVec2], last: &[DVec2], omega: f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (a, b) in error.iter().zip(last) {
        num += a.dot(*b);
        den += b.dot(*b);
    }
    if den <= 0.0 {
        return 1.0;
    }
    let gain = (1.0 - num / den) / omega;
    if gain > 0.0 {
        (1.0 / gain).clamp(0.3, 3.0)
    } else {
        1.0
    }
}

/// The legs' orbit angles at the fit nodes: `standing` changed by a smooth envelope of the
/// changes `needed` (per node and leg, signed), at least as large as each, rising and falling
/// over about `ramp` nodes either side. Per sign, the needed magnitudes are dilated by `ramp`
/// nodes (a running maximum) and then averaged with triangular weights of the same reach:
/// every value inside a node's window is at least its own need, so the average is too.
fn swivel_envelope(needed: &[[f64; 2]], standing: [f64; 2], ramp: usize) -> Vec<[f64; 2]> {
    let n = needed.len();
    let window = |j: usize| j.saturating_sub(ramp)..(j + ramp + 1).min(n);
    let mut out = vec![standing; n];
    let mut dilated = vec![0.0; n];
    for i in 0..2 {
        for sign in [1.0, -1.0] {
            for (j, d) in dilated.iter_mut().enumerate() {
                *d = window(j).map(|k| (sign * needed[k][i]).max(0.0)).fold(0.0, f64::max);
            }
            if dilated.iter().all(|&d| d == 0.0) {
                continue;
            }
            for (j, o) in out.iter_mut().enumerate() {
                let (mut sum, mut weights) = (0.0, 0.0);
                for k in window(j) {
                    let w = (ramp + 1 - k.abs_diff(j)) as f64;
                    sum += w * dilated[k];
                    weights += w;
                }
                o[i] += sign * sum / weights;
            }
        }
    }
    out
}

/// The Catmull-Rom spline through `p1` (u = 0) and `p2` (u = 1), its tangents from `p0` and `p3`.
fn catmull_rom(p0: DVec2, p1: DVec2, p2: DVec2, p3: DVec2, u: f64) -> DVec2 {
    let (u2, u3) = (u * u, u * u * u);
    0.5 * (2.0 * p1 + (p2 - p0) * u + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * u2 + (3.0 * p1 - p0 - 3.0 * p2 + p3) * u3)
}

/// The span holding time `t` (the last for t at or past the end).
fn span_at(spans: &[Span], t: f64) -> usize {
    spans.partition_point(|sp| sp.t1 <= t).min(spans.len() - 1)
}

/// The reference ZMP of a span at time `t`.
fn zmp_of(sp: &Span, t: f64) -> DVec2 {
    match sp.phase {
        Phase::Double { from, to } => from.lerp(to, ((t - sp.t0) / (sp.t1 - sp.t0)).clamp(0.0, 1.0)),
        Phase::Single { zmp, .. } => zmp,
    }
}

/// The cart-table model's centre of mass for the ZMP `p` at the grid's nodes, with the ends
/// `c0` and `cn`: −a c_{k−1} + (1 + 2a) c_k − a c_{k+1} = p_k at the interior nodes (a =
/// z_c / (g Δt²)), by the Thomas algorithm (the system is diagonally dominant: stable without
/// pivoting).
fn cart_table(p: &[DVec2], c0: DVec2, cn: DVec2, a: f64) -> Vec<DVec2> {
    let n = p.len() - 1;
    let mut c = vec![DVec2::ZERO; n + 1];
    c[0] = c0;
    c[n] = cn;
    if n < 2 {
        return c;
    }
    let m = n - 1;
    let diag = 1.0 + 2.0 * a;
    let mut cp = vec![0.0; m];
    let mut dp = vec![DVec2::ZERO; m];
    for i in 0..m {
        let k = i + 1;
        let mut d = p[k];
        if k == 1 {
            d += a * c0;
        }
        if k == n - 1 {
            d += a * cn;
        }
        let (prev_c, prev_d) = if i > 0 { (cp[i - 1], dp[i - 1]) } else { (0.0, DVec2::ZERO) };
        let denom = diag + a * prev_c;
        cp[i] = -a / denom;
        dp[i] = (d + a * prev_d) / denom;
    }
    c[m] = dp[m - 1];
    for i in (0..m - 1).rev() {
        c[i + 1] = dp[i] - cp[i] * c[i + 2];
    }
    c
}

impl Motion for GaitMotion {
    fn base(&self) -> &MotionBase {
        &self.base
    }
    fn eval_inside(&self, s: f64, q: &mut [f64]) -> Result<(), SkillFailure> {
        let (si, t) = self.at(s);
        let (k, u) = self.node(s);
        // The seed: the fit's leg joints, interpolated between its nodes.
        let nodes = &self.fit_nodes;
        let j = nodes.partition_point(|&f| f <= k).saturating_sub(1).min(nodes.len() - 2);
        let w = ((k as f64 + u) - nodes[j] as f64) / (nodes[j + 1] - nodes[j]) as f64;
        let nl = self.leg_joints.len();
        for (i, &qi) in self.leg_joints.iter().enumerate() {
            q[qi] = self.seeds[j * nl + i] + w * (self.seeds[(j + 1) * nl + i] - self.seeds[j * nl + i]);
        }
        // The orbit angles between the nodes on a Catmull-Rom spline (their rate continuous),
        // each node's angle unwrapped next to the first's.
        let p = &self.fit_psi;
        let near = |k: usize| DVec2::new(p[j][0] + wrap(p[k][0] - p[j][0]), p[j][1] + wrap(p[k][1] - p[j][1]));
        let spline = catmull_rom(near(j.saturating_sub(1)), near(j), near(j + 1), near((j + 2).min(p.len() - 1)), w);
        let psi = [spline.x, spline.y];
        self.pose_at(si, t, self.roots[k].lerp(self.roots[k + 1], u), psi, q).map(|_| ()).map_err(|(_, e)| e)
    }
    fn tracked_frames(&self, out: &mut [usize; 4]) -> usize {
        *out = self.frames;
        4
    }
    /// Both feet down, or the swing foot free.
    fn check_mode(&self, s: f64) -> Option<Mode> {
        if s >= 1.0 {
            return None;
        }
        let (si, _) = self.at(s);
        Some(match self.spans[si].phase {
            Phase::Double { .. } => self.base.start_mode,
            Phase::Single { swing, .. } => self.base.start_mode.with(swing.leg(), Contact::Free),
        })
    }
    /// The reference ZMP: what the centre of mass was solved to balance.
    fn balance_point(&self, s: f64) -> Option<DVec2> {
        (s < 1.0).then(|| self.zmp(s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cart-table solve's ZMP, recomputed from its centre of mass by the same finite
    /// differences, is the reference at every interior node; and a constant reference gives a
    /// body at rest there.
    #[test]
    fn the_cart_table_solve_balances_its_reference() {
        let a = 0.9 / (GRAVITY * DT * DT);
        let p: Vec<DVec2> = (0..=300).map(|k| DVec2::new(if (100..200).contains(&k) { 0.1 } else { 0.0 }, 0.02 * (k as f64 * 0.05).sin())).collect();
        let c = cart_table(&p, p[0], p[300], a);
        for k in 1..300 {
            let zmp = c[k] - a * (c[k + 1] - 2.0 * c[k] + c[k - 1]);
            assert!((zmp - p[k]).length() < 1e-9, "node {k}: {zmp} against {}", p[k]);
        }
        let still = cart_table(&vec![DVec2::new(0.3, -0.2); 50], DVec2::new(0.3, -0.2), DVec2::new(0.3, -0.2), a);
        assert!(still.iter().all(|c| (*c - DVec2::new(0.3, -0.2)).length() < 1e-12));
    }

    /// The swivel envelope holds every node's need (with its sign, per leg), is the standing
    /// angle more than `ramp` nodes from any need, and changes from node to node by at most
    /// the largest need over the ramp (no snap), where the needs themselves jump.
    #[test]
    fn the_swivel_envelope_covers_each_need_smoothly() {
        let standing = [0.1, -0.2];
        let mut needed = vec![[0.0; 2]; 60];
        for (j, n) in needed.iter_mut().enumerate().take(30).skip(20) {
            n[0] = -0.09 + 0.002 * j as f64;
        }
        needed[45][1] = 0.05;
        let ramp = 4;
        let env = swivel_envelope(&needed, standing, ramp);
        for (j, (e, n)) in env.iter().zip(&needed).enumerate() {
            for i in 0..2 {
                let d = e[i] - standing[i];
                assert!(n[i] == 0.0 || d * n[i].signum() >= n[i].abs() - 1e-12, "node {j} leg {i}: {d} against {}", n[i]);
                let near = (j.saturating_sub(ramp)..(j + ramp + 1).min(60)).any(|k| needed[k][i] != 0.0);
                let reach = (j.saturating_sub(2 * ramp)..(j + 2 * ramp + 1).min(60)).any(|k| needed[k][i] != 0.0);
                assert!(reach || d == 0.0, "node {j} leg {i}: {d} far from any need");
                assert!(near || d.abs() < 0.09, "node {j} leg {i}");
            }
        }
        for w in env.windows(2) {
            for i in 0..2 {
                assert!((w[1][i] - w[0][i]).abs() <= 0.09 / (ramp as f64 + 1.0) + 1e-12, "{:?}", w);
            }
        }
    }

    /// A filter whose ZMP follows its reference with gain g: the relaxation measured from two
    /// errors is 1/g, and the next correction leaves nothing.
    #[test]
    fn the_relaxation_is_the_inverse_of_the_measured_gain() {
        for g in [0.5, 0.8, 1.5] {
            let e0: Vec<DVec2> = (0..20).map(|k| DVec2::new((k as f64).sin(), 0.3 * (k as f64).cos())).collect();
            // Corrected by omega = 1, what is left is (1 - g) of it.
            let e1: Vec<DVec2> = e0.iter().map(|e| (1.0 - g) * *e).collect();
            let omega = relaxation(&e1, &e0, 1.0);
            assert!((omega - 1.0 / g).abs() < 1e-12, "{g}: {omega}");
            assert!(e1.iter().all(|e| ((1.0 - g * omega) * *e).length() < 1e-12));
        }
        assert_eq!(relaxation(&[DVec2::ZERO], &[DVec2::ZERO], 1.0), 1.0);
    }
}
