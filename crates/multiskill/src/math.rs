//! Math conventions: glam f64 types, shared with parry (no conversion on the hot path).
//!
//! - `Pose` is a rigid transform (unit quaternion + translation); `T_a_b` maps b-frame
//!   coordinates into the a frame.
//! - Roll-pitch-yaw follows URDF: fixed axes x, then y, then z (R = Rz(yaw)·Ry(pitch)·Rx(roll)).
//! - Quaternions are stored x, y, z, w (glam's order, Pinocchio's order).

pub use glam::{DMat3, DMat4, DQuat, DVec2, DVec3};
pub use parry3d_f64::math::Pose;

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
