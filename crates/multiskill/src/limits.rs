//! Joint limits exactly as validity checks them: hinge ranges per joint, and swing–twist for
//! the ball joints of the limb map (swing inside an elliptic cone, twist inside a range).
//! IK uses the same functions, so an IK answer never violates a limit validity would reject.

use std::sync::Arc;

use crate::math::{DQuat, DVec3};
use crate::model::{BallLimit, Humanoid, JointKind, ROOT_NQ};

/// Slack on hinge limits, radians (or metres): values read back from files or produced by
/// IK at exactly the limit must not be rejected by round-off.
pub const LIMIT_EPS: f64 = 1e-9;

/// Why a configuration breaks a limit.
#[derive(Debug, Clone, PartialEq)]
pub enum LimitViolation {
    /// Joint `joint` is at `value`, outside `[lower, upper]`.
    Hinge { joint: usize, value: f64, lower: f64, upper: f64 },
    /// The ball's swing is outside its elliptic cone; `excess` = ellipse value − 1 (> 0).
    Swing { ball: Arc<str>, swing_x: f64, swing_y: f64, excess: f64 },
    /// The ball's twist is outside its range.
    Twist { ball: Arc<str>, twist: f64, lower: f64, upper: f64 },
    /// A joint value is NaN or infinite.
    NotFinite { index: usize },
}

impl LimitViolation {
    /// The sentence users read, naming the joint (a hinge's violation holds only its index):
    /// validity's wording, angles in degrees, prismatic joints in metres.
    pub fn describe(&self, h: &Humanoid) -> String {
        match self {
            LimitViolation::Hinge { joint, value, lower, upper } => {
                let jt = &h.joints[*joint];
                NamedHinge { name: &jt.name, prismatic: jt.kind == JointKind::Prismatic, value: *value, lower: *lower, upper: *upper }.to_string()
            }
            other => other.to_string(),
        }
    }
}

/// A hinge violation with its joint's name, in the words users read (validity's
/// `Reason::JointLimit` and [`LimitViolation::describe`] both): degrees, or metres for a
/// prismatic joint, and by how much.
pub(crate) struct NamedHinge<'a> {
    pub name: &'a str,
    pub prismatic: bool,
    pub value: f64,
    pub lower: f64,
    pub upper: f64,
}

impl std::fmt::Display for NamedHinge<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let NamedHinge { name, prismatic, value, lower, upper } = *self;
        let by = if value < lower { lower - value } else { value - upper };
        if prismatic {
            write!(f, "joint \"{name}\" is at {value:.4} m, outside [{lower:.4}, {upper:.4}] m by {by:.4} m")
        } else {
            let d = f64::to_degrees;
            write!(f, "joint \"{name}\" is at {:.2}°, outside [{:.2}°, {:.2}°] by {:.2}°", d(value), d(lower), d(upper), d(by))
        }
    }
}

/// Without the model at hand a hinge is named by its index (`describe` names it).
impl std::fmt::Display for LimitViolation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let d = f64::to_degrees;
        match self {
            LimitViolation::Hinge { joint, value, lower, upper } => {
                write!(f, "joint {joint} is at {value:.4}, outside [{lower:.4}, {upper:.4}]")
            }
            LimitViolation::Swing { ball, swing_x, swing_y, excess } => {
                // The cone's boundary in the swing's own direction: the ellipse value scales
                // as the square of the swing angle along a ray.
                let angle = swing_x.hypot(*swing_y);
                let limit = angle / (1.0 + excess).sqrt();
                write!(f, "ball joint \"{ball}\": swing {:.2}° is beyond its cone ({:.2}° in that direction)", d(angle), d(limit))
            }
            LimitViolation::Twist { ball, twist, lower, upper } => {
                let by = if twist < lower { lower - twist } else { twist - upper };
                write!(f, "ball joint \"{ball}\": twist {:.2}° is outside [{:.2}°, {:.2}°] by {:.2}°", d(*twist), d(*lower), d(*upper), d(by))
            }
            LimitViolation::NotFinite { index } => write!(f, "configuration value q[{index}] is not finite"),
        }
    }
}

/// Swing–twist decomposition of a rotation about a unit `twist_axis`: `r = swing · twist`,
/// returning (swing rotation vector, twist angle in (−π, π]).
#[inline]
pub fn swing_twist(r: DQuat, twist_axis: DVec3) -> (DVec3, f64) {
    let r = if r.w < 0.0 { -r } else { r };
    let proj = r.xyz().dot(twist_axis);
    let twist_angle = 2.0 * crate::math::atan2(proj, r.w);
    let twist = if proj.abs() < 1e-300 && r.w.abs() < 1e-300 {
        DQuat::IDENTITY // swing of exactly π: twist undefined, take none
    } else {
        let n = (proj * proj + r.w * r.w).sqrt();
        DQuat::from_xyzw(twist_axis.x * proj / n, twist_axis.y * proj / n, twist_axis.z * proj / n, r.w / n)
    };
    let swing = r * twist.inverse();
    let swing = if swing.w < 0.0 { -swing } else { swing };
    let s = swing.xyz();
    let sl = s.length();
    let angle = 2.0 * crate::math::atan2(sl, swing.w);
    let vec = if sl > 1e-300 { s * (angle / sl) } else { DVec3::ZERO };
    let twist_angle = if twist_angle > std::f64::consts::PI { twist_angle - 2.0 * std::f64::consts::PI } else { twist_angle };
    (vec, twist_angle)
}

/// The ball's rotation `R_parent_distal(q)·rest⁻¹` from the three joint values.
#[inline]
pub fn ball_rotation(h: &Humanoid, ball: &BallLimit, q: &[f64]) -> DQuat {
    let mut r = DQuat::IDENTITY;
    for &j in &ball.joints {
        let joint = &h.joints[j];
        r = r * joint.origin.rotation * crate::math::axis_rotation(joint.axis, q[ROOT_NQ + j]);
    }
    r * ball.rest.inverse()
}

impl BallLimit {
    /// The widest of the swing cone's half-axes: the half-angle of the circle around the cone.
    #[inline]
    pub fn widest_swing(&self) -> f64 {
        self.swing.iter().cloned().fold(0.0, f64::max)
    }
}

/// Elliptic-cone value of a swing vector: ≤ 1 inside.
#[inline]
pub fn swing_ellipse_value(ball: &BallLimit, swing: DVec3) -> (f64, f64, f64) {
    let sx = swing.dot(ball.swing_x);
    let sy = swing.dot(ball.swing_y);
    let ax = if sx >= 0.0 { ball.swing[0] } else { ball.swing[1] };
    let ay = if sy >= 0.0 { ball.swing[2] } else { ball.swing[3] };
    ((sx / ax).powi(2) + (sy / ay).powi(2), sx, sy)
}

/// Checks one ball's swing–twist limit.
#[inline]
pub fn check_ball(h: &Humanoid, ball: &BallLimit, q: &[f64]) -> Result<(), LimitViolation> {
    check_ball_rotation(ball, ball_rotation(h, ball, q))
}

/// Checks one ball's swing–twist limit for its rotation `rel` (`R_parent_distal·rest⁻¹`),
/// when the caller has it already (IK does: it is the rotation it decomposes).
#[inline]
pub fn check_ball_rotation(ball: &BallLimit, rel: DQuat) -> Result<(), LimitViolation> {
    // Fast path, exact: with rel = swing·twist (w ≥ 0), the twist angle is 2·atan2(p, w) for
    // p = vec·axis, so it is in range iff w·tan(lo/2) ≤ p ≤ w·tan(hi/2); and cos(swing/2) =
    // √(w² + p²), so the swing is inside the cone whenever that is at least the cosine of the
    // smallest half-axis' half. Only postures near a limit pay for the angles.
    let r = if rel.w < 0.0 { -rel } else { rel };
    let p = r.xyz().dot(ball.twist_axis);
    let cos_half_swing = (r.w * r.w + p * p).sqrt() / r.length();
    if cos_half_swing >= ball.swing_inner_cos_half && r.w * ball.twist_tan_half[0] <= p && p <= r.w * ball.twist_tan_half[1] {
        return Ok(());
    }
    // Second sufficient test, for swings beyond the inscribed circle (common at shoulders and
    // hips): the twist as above, and the swing's angle bounded from above by an approximate
    // arc tangent plus its error bound, inside the cone. Spares the two arc tangents.
    if r.w * ball.twist_tan_half[0] <= p && p <= r.w * ball.twist_tan_half[1] {
        let rn = r * (1.0 / r.length());
        let x = rn.xyz();
        let (pn, n) = (p / r.length(), (rn.w * rn.w + (p / r.length()).powi(2)).sqrt());
        if n > 1e-6 {
            // The swing's vector part (see swing_twist), its length and an angle bound.
            let s = ((x - ball.twist_axis * pn) * rn.w - x.cross(ball.twist_axis) * pn) * (1.0 / n);
            let sl = s.length();
            let angle = 2.0 * (atan2_approx(sl, n) + 1.3e-5);
            let (sx, sy) = (s.dot(ball.swing_x), s.dot(ball.swing_y));
            let ax = if sx >= 0.0 { ball.swing[0] } else { ball.swing[1] };
            let ay = if sy >= 0.0 { ball.swing[2] } else { ball.swing[3] };
            if sl > 0.0 && angle * angle * ((sx / ax).powi(2) + (sy / ay).powi(2)) <= sl * sl * (1.0 - 1e-12) {
                return Ok(());
            }
        }
    }
    let (swing, twist) = swing_twist(rel, ball.twist_axis);
    let (v, sx, sy) = swing_ellipse_value(ball, swing);
    if v > 1.0 + LIMIT_EPS {
        return Err(LimitViolation::Swing { ball: ball.name.clone(), swing_x: sx, swing_y: sy, excess: v - 1.0 });
    }
    if twist < ball.twist[0] - LIMIT_EPS || twist > ball.twist[1] + LIMIT_EPS {
        return Err(LimitViolation::Twist { ball: ball.name.clone(), twist, lower: ball.twist[0], upper: ball.twist[1] });
    }
    Ok(())
}

/// `atan2(y, x)` for `y ≥ 0` (in [0, π]) within 1.2e-5 rad (Abramowitz & Stegun 4.4.49).
#[inline]
pub(crate) fn atan2_approx(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let (z, swap) = if ay <= ax { (ay / ax.max(1e-300), false) } else { (ax / ay, true) };
    let z2 = z * z;
    let t = z * (0.9998660 + z2 * (-0.3302995 + z2 * (0.1801410 + z2 * (-0.0851330 + z2 * 0.0208351))));
    let t = if swap { 0.5 * std::f64::consts::PI - t } else { t };
    if x < 0.0 {
        std::f64::consts::PI - t
    } else {
        t
    }
}

/// Checks every hinge range and every ball limit; the first violation, or `Ok`.
pub fn check_limits(h: &Humanoid, q: &[f64]) -> Result<(), LimitViolation> {
    if let Some(index) = q.iter().position(|v| !v.is_finite()) {
        return Err(LimitViolation::NotFinite { index });
    }
    for (j, joint) in h.joints.iter().enumerate() {
        let v = q[ROOT_NQ + j];
        if v < joint.lower - LIMIT_EPS || v > joint.upper + LIMIT_EPS {
            return Err(LimitViolation::Hinge { joint: j, value: v, lower: joint.lower, upper: joint.upper });
        }
    }
    for limb in &h.limbs {
        for ball in &limb.balls {
            check_ball(h, ball, q)?;
        }
    }
    Ok(())
}

/// [`check_limits`] for one limb's joints and ball limits only (the others are not read,
/// except that every value must be finite).
pub fn check_limb_limits(h: &Humanoid, q: &[f64], limb: crate::model::LimbName) -> Result<(), LimitViolation> {
    if let Some(index) = q.iter().position(|v| !v.is_finite()) {
        return Err(LimitViolation::NotFinite { index });
    }
    let l = h.limb(limb);
    for &j in &l.joints {
        let (v, joint) = (q[ROOT_NQ + j], &h.joints[j]);
        if v < joint.lower - LIMIT_EPS || v > joint.upper + LIMIT_EPS {
            return Err(LimitViolation::Hinge { joint: j, value: v, lower: joint.lower, upper: joint.upper });
        }
    }
    for ball in &l.balls {
        check_ball(h, ball, q)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Users read these: names and values with units, never the enum's Debug form (which
    /// `IkFailure`'s Display once printed: `Swing { ball: .., swing_x: .. }`).
    #[test]
    fn violations_read_as_sentences() {
        let h = Humanoid::builtin("hoap3").unwrap();
        let swing = LimitViolation::Swing { ball: "right_shoulder".into(), swing_x: 0.6, swing_y: 0.8, excess: 0.21 };
        assert_eq!(swing.to_string(), "ball joint \"right_shoulder\": swing 57.30° is beyond its cone (52.09° in that direction)");
        let hinge = LimitViolation::Hinge { joint: 3, value: 2.0, lower: -1.0, upper: 1.0 };
        let named = hinge.describe(&h);
        assert!(named.starts_with(&format!("joint \"{}\" is at 114.59°", h.joints[3].name)) && named.ends_with("by 57.30°"), "{named}");
        let ik = crate::ik::IkFailure::Limit(swing.clone());
        for text in [ik.to_string(), ik.describe(&h), hinge.to_string()] {
            assert!(!text.contains('{') && !text.contains("..") && !text.contains("Swing") && !text.contains("Hinge"), "{text}");
        }
    }

    /// The fast path never accepts what the angle computation rejects.
    #[test]
    fn fast_path_agrees_with_the_angles() {
        let h = Humanoid::builtin("human").unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let mut checked = 0;
        for limb in &h.limbs {
            for ball in &limb.balls {
                for _ in 0..20_000 {
                    let axis = DVec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                    let Some(axis) = axis.try_normalize() else { continue };
                    let r = DQuat::from_axis_angle(axis, rng.random_range(-3.1..3.1));
                    let (swing, twist) = swing_twist(r, ball.twist_axis);
                    let (v, _, _) = swing_ellipse_value(ball, swing);
                    let full = v <= 1.0 + LIMIT_EPS && twist >= ball.twist[0] - LIMIT_EPS && twist <= ball.twist[1] + LIMIT_EPS;
                    assert_eq!(check_ball_rotation(ball, r).is_ok(), full, "{} at {r:?}", ball.name);
                    checked += 1;
                }
            }
        }
        assert!(checked > 100_000);
    }

    /// Near the cone's edge (ellipse values within 1e-5 of 1, twists in range) the sufficient
    /// tests accept nothing the angles reject either.
    #[test]
    fn fast_paths_agree_at_the_cone_edge() {
        let h = Humanoid::builtin("human").unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (mut inside, mut outside) = (0, 0);
        for limb in &h.limbs {
            for ball in &limb.balls {
                for _ in 0..20_000 {
                    let phi: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
                    let dir = ball.swing_x * phi.cos() + ball.swing_y * phi.sin();
                    let (sx, sy) = (phi.cos(), phi.sin());
                    let ax = if sx >= 0.0 { ball.swing[0] } else { ball.swing[1] };
                    let ay = if sy >= 0.0 { ball.swing[2] } else { ball.swing[3] };
                    let edge = 1.0 / ((sx / ax).powi(2) + (sy / ay).powi(2)).sqrt();
                    let angle = edge * (1.0 + rng.random_range(-1e-5..1e-5));
                    if angle >= 3.1 {
                        continue;
                    }
                    let twist = rng.random_range(ball.twist[0]..=ball.twist[1]);
                    let r = DQuat::from_scaled_axis(dir * angle) * DQuat::from_axis_angle(ball.twist_axis, twist);
                    let (swing, tw) = swing_twist(r, ball.twist_axis);
                    let (v, _, _) = swing_ellipse_value(ball, swing);
                    let full = v <= 1.0 + LIMIT_EPS && tw >= ball.twist[0] - LIMIT_EPS && tw <= ball.twist[1] + LIMIT_EPS;
                    assert_eq!(check_ball_rotation(ball, r).is_ok(), full, "{} at {r:?}", ball.name);
                    if full {
                        inside += 1;
                    } else {
                        outside += 1;
                    }
                }
            }
        }
        assert!(inside > 10_000 && outside > 10_000, "{inside} / {outside}");
    }
}
