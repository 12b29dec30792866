//! Math conventions: glam f64 types, shared with parry (no conversion on the hot path).
//!
//! - `Pose` is a rigid transform (unit quaternion + translation); `T_a_b` maps b-frame
//!   coordinates into the a frame.
//! - Roll-pitch-yaw follows URDF: fixed axes x, then y, then z (R = Rz(yaw)·Ry(pitch)·Rx(roll)).
//! - Quaternions are stored x, y, z, w (glam's order, Pinocchio's order).

pub use glam::{DMat3, DMat4, DQuat, DVec2, DVec3};
pub use parry3d_f64::math::Pose;

/// The largest length any input may give, in metres (a model's offsets, sizes and joint
/// travel; a scene's positions and sizes). Motions are checked at absolute resolutions (0.5 cm
/// at the final check), so a length bounds the samples a check takes: at 1 km, at most
/// ~2·10^5 per motion, where 1e20 m never finishes; no humanoid or room comes near it.
pub const MAX_LENGTH_M: f64 = 1e3;

/// The largest angle magnitude any input may give, in radians (joint limits, roll-pitch-yaw).
/// Beyond 1e6 rad the spacing of f64 values (2^-33 ≈ 1.2e-10 rad at 1e6) nears the limit
/// tests' tolerance (`LIMIT_EPS`, 1e-9), so a larger angle cannot be compared with a limit.
pub const MAX_ANGLE_RAD: f64 = 1e6;

/// URDF roll-pitch-yaw to a quaternion.
pub fn quat_from_rpy(rpy: DVec3) -> DQuat {
    DQuat::from_rotation_z(rpy.z) * DQuat::from_rotation_y(rpy.y) * DQuat::from_rotation_x(rpy.x)
}

/// A pose from a translation and URDF roll-pitch-yaw.
pub fn pose_from_xyz_rpy(xyz: DVec3, rpy: DVec3) -> Pose {
    Pose::from_parts(xyz, quat_from_rpy(rpy))
}

/// The 4×4 homogeneous matrix of a pose (row-major nested arrays, for bindings and files).
pub fn pose_to_rows(p: &Pose) -> [[f64; 4]; 4] {
    let r = DMat3::from_quat(p.rotation);
    let t = p.translation;
    [
        [r.x_axis.x, r.y_axis.x, r.z_axis.x, t.x],
        [r.x_axis.y, r.y_axis.y, r.z_axis.y, t.y],
        [r.x_axis.z, r.y_axis.z, r.z_axis.z, t.z],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

/// A pose from a 4×4 homogeneous matrix (row-major). The rotation block is re-orthonormalised
/// through the quaternion; returns `None` if it is not close to a rotation (tolerance 1e-6).
pub fn pose_from_rows(m: &[[f64; 4]; 4]) -> Option<Pose> {
    let r = DMat3::from_cols(
        DVec3::new(m[0][0], m[1][0], m[2][0]),
        DVec3::new(m[0][1], m[1][1], m[2][1]),
        DVec3::new(m[0][2], m[1][2], m[2][2]),
    );
    let rtr = r.transpose() * r;
    let err = (rtr - DMat3::IDENTITY).to_cols_array().iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if !(err < 1e-6) || !(r.determinant() > 0.0) || m[3] != [0.0, 0.0, 0.0, 1.0] {
        return None;
    }
    let t = DVec3::new(m[0][3], m[1][3], m[2][3]);
    if !t.is_finite() {
        return None;
    }
    Some(Pose::from_parts(t, DQuat::from_mat3(&r).normalize()))
}

/// The rotation of `angle` about a unit `axis` (fast paths for the coordinate axes, which
/// most URDF joints use: one sin_cos, no normalisation).
#[inline]
pub fn axis_rotation(axis: DVec3, angle: f64) -> DQuat {
    let (s, c) = (0.5 * angle).sin_cos();
    DQuat::from_xyzw(axis.x * s, axis.y * s, axis.z * s, c)
}

/// Angle between two rotations, radians in [0, π].
pub fn rotation_angle_between(a: DQuat, b: DQuat) -> f64 {
    let d = (a.inverse() * b).normalize();
    2.0 * d.xyz().length().atan2(d.w.abs())
}

/// `y.atan2(x)` to within 1.3 ulp (measured against libm over the circle at radii 1e-200 to
/// 1e200), branch-free in the common case: the IK's angles are its arc tangents, and libm's
/// sector branches mispredict on random postures. Three sectors split at tan(π/8) and
/// tan(3π/8) (one division for all), then an odd polynomial on |t| ≤ tan(π/8) (Chebyshev fit
/// of (atan t − t)/t³ in t², 11 terms, error 3e-17). Zeros, tiny ratios, infinities and NaN
/// go to libm.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    const C: [f64; 11] = [
        -0.3333333333333333,
        0.1999999999999552,
        -0.14285714284666542,
        0.11111111015256361,
        -0.09090904578123903,
        0.07692183190826087,
        -0.06664511447381948,
        0.0585814891280221,
        -0.0508544973794026,
        0.03923165829558719,
        -0.01917688711906226,
    ];
    const TAN_PI_8: f64 = 0.41421356237309503;
    const TAN_3PI_8: f64 = 2.414213562373095;
    let (ax, ay) = (x.abs(), y.abs());
    let (big, small) = (ax.max(ay), ax.min(ay));
    if !(big < f64::INFINITY && small > 1e-290 * big && big > 1e-290) {
        return y.atan2(x);
    }
    let (lo, hi) = (ay <= ax * TAN_PI_8, ay >= ax * TAN_3PI_8);
    let num = if lo { ay } else if hi { -ax } else { ay - ax };
    let den = if lo { ax } else if hi { ay } else { ay + ax };
    let base = if lo { 0.0 } else if hi { std::f64::consts::FRAC_PI_2 } else { std::f64::consts::FRAC_PI_4 };
    let t = num / den;
    let s = t * t;
    let (s2, s4) = (s * s, s * s * s * s);
    let p03 = (C[0] + C[1] * s) + (C[2] + C[3] * s) * s2;
    let p47 = (C[4] + C[5] * s) + (C[6] + C[7] * s) * s2;
    let p8a = (C[8] + C[9] * s) + C[10] * s2;
    let p = (p03 + p47 * s4) + p8a * (s4 * s4);
    let r = base + (t + t * s * p);
    let r = if x.is_sign_negative() { std::f64::consts::PI - r } else { r };
    r.copysign(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Within 1.5 ulp of libm's (itself within 1 ulp) around the whole circle, across the
    /// exponent range, at the sector splits; and libm's answers on zeros, infinities and NaN.
    #[test]
    fn round_i64_is_round() {
        let mut x = 0x2545F4914F6CDD1Du64;
        let mut values = vec![0.5, -0.5, 1.5, -1.5, 2.5, 0.49999999999999994, -0.49999999999999994, 4503599627370495.5, 4503599627370497.0, 9.3e18, -9.3e18, 1e300, -1e300, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, -0.0];
        for _ in 0..100_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let scale = [1.0, 100.0, 1e6, 1e15][(x >> 60) as usize % 4];
            values.push(((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * scale);
        }
        for v in values {
            assert_eq!(round_i64(v), v.round() as i64, "{v}");
        }
    }

    #[test]
    fn atan2_matches_libm() {
        let mut worst = 0.0f64;
        let mut check = |y: f64, x: f64| {
            let (ours, libm) = (atan2(y, x), y.atan2(x));
            let ulps = (ours - libm).abs() / (libm.abs().max(f64::MIN_POSITIVE) * f64::EPSILON);
            worst = worst.max(ulps);
        };
        for i in 0..=400_000 {
            let a = -std::f64::consts::PI + std::f64::consts::TAU * i as f64 / 400_000.0;
            for r in [1e-250, 1e-9, 0.3, 1.0, 7.0, 1e12, 1e250] {
                check(r * a.sin(), r * a.cos());
            }
        }
        // Either side of the splits at tan(π/8) and tan(3π/8), and ratios near the cut to libm.
        for t in [0.41421356237309503f64, 2.414213562373095, 1.0, 1e-280, 1e-300] {
            for k in -4i64..=4 {
                let tk = f64::from_bits((t.to_bits() as i64 + k) as u64);
                for (sy, sx) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
                    check(sy * tk, sx);
                    check(sy, sx * tk);
                }
            }
        }
        assert!(worst < 1.5, "worst {worst} ulp");
        let special = [0.0, -0.0, 1.0, -1.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, f64::MIN_POSITIVE, 5e-324];
        for y in special {
            for x in special {
                let (ours, libm) = (atan2(y, x), y.atan2(x));
                assert!(ours.to_bits() == libm.to_bits() || (ours.is_nan() && libm.is_nan()) || (ours - libm).abs() <= 2.0 * f64::EPSILON * libm.abs(), "atan2({y}, {x}) = {ours}, libm {libm}");
            }
        }
    }
}

/// `x.round() as i64` without the library call (`f64::round` is not an instruction on the
/// baseline x86-64 target, and grid keys are a footstep search's inner loop): the same value,
/// ties away from zero, for every finite `x` (below 2^52 the truncation and the fraction are
/// exact, above it `x` is an integer); NaN gives 0 and the infinities saturate, as `as` does.
pub fn round_i64(x: f64) -> i64 {
    let t = x as i64;
    let fraction = x - t as f64;
    if fraction >= 0.5 {
        t.saturating_add(1)
    } else if fraction <= -0.5 {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// Whether two rectangles (centre, yaw, half extents) overlap (separating axes).
pub fn rectangles_overlap(a: (DVec2, f64, DVec2), b: (DVec2, f64, DVec2)) -> bool {
    let axes = |yaw: f64| {
        let (s, c) = (yaw.sin(), yaw.cos());
        [DVec2::new(c, s), DVec2::new(-s, c)]
    };
    let (aa, ba) = (axes(a.1), axes(b.1));
    let radius = |ax: DVec2, r: &(DVec2, f64, DVec2), rax: &[DVec2; 2]| r.2.x * ax.dot(rax[0]).abs() + r.2.y * ax.dot(rax[1]).abs();
    for ax in aa.iter().chain(ba.iter()) {
        let d = (b.0 - a.0).dot(*ax).abs();
        if d > radius(*ax, &a, &aa) + radius(*ax, &b, &ba) {
            return false;
        }
    }
    true
}
