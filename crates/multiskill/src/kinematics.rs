//! Forward kinematics, centre of mass and limb Jacobians.
//!
//! One pass over the joints in tree order (parents precede children). The `*_into` forms
//! write into caller-owned buffers and allocate nothing: they are the ones the planner's
//! inner loop uses.

use crate::math::{DQuat, DVec3, Pose};
use crate::model::{Humanoid, JointKind, KinJoint, LimbName, ROOT_NQ};

impl KinJoint {
    /// The pose of this joint's child body at joint value `v`, given its parent's: the one
    /// expression every FK form uses, so that they agree bitwise.
    #[inline(always)]
    fn child_pose(&self, parent: Pose, v: f64) -> Pose {
        if self.code == 4 {
            // Prismatic: slide along the axis in the joint frame.
            let rot = parent.rotation * self.origin_rot;
            Pose::from_parts(parent.translation + parent.rotation * self.origin_trans + rot * (self.axis * v), rot)
        } else {
            let rot = rotate_about(parent.rotation * self.origin_rot, self.code, self.axis, v);
            Pose::from_parts(parent.translation + parent.rotation * self.origin_trans, rot)
        }
    }
}

/// `r · (axis rotation by v)` for a coordinate axis: the product with a quaternion that has
/// two non-zero components.
#[inline(always)]
fn rotate_about(r: DQuat, code: u8, axis: DVec3, v: f64) -> DQuat {
    let (s, c) = (0.5 * v).sin_cos();
    let (x, y, z, w) = (r.x, r.y, r.z, r.w);
    match code {
        0 => DQuat::from_xyzw(w * s + x * c, y * c + z * s, z * c - y * s, w * c - x * s),
        1 => DQuat::from_xyzw(x * c - z * s, w * s + y * c, z * c + x * s, w * c - y * s),
        2 => DQuat::from_xyzw(x * c + y * s, y * c - x * s, w * s + z * c, w * c - z * s),
        _ => r * DQuat::from_xyzw(axis.x * s, axis.y * s, axis.z * s, c),
    }
}

impl Humanoid {
    /// World poses of every body (`T_world_body`), written into `out` (length = bodies).
    #[inline]
    pub fn fk_into(&self, q: &[f64], out: &mut [Pose]) {
        debug_assert_eq!(q.len(), self.nq());
        debug_assert_eq!(out.len(), self.bodies.len());
        out[0] = Self::root_pose(q);
        let vals = &q[ROOT_NQ..ROOT_NQ + self.kin.len()];
        for (j, (k, &v)) in self.kin.iter().zip(vals).enumerate() {
            out[j + 1] = k.child_pose(out[k.parent as usize], v);
        }
    }

    /// [`Humanoid::fk_into`] for the listed bodies only (ascending, none the root); the
    /// others in `out` are read as they are (each listed body's parent must be right).
    #[inline]
    pub fn fk_bodies_into(&self, q: &[f64], out: &mut [Pose], bodies: &[usize]) {
        for &b in bodies {
            let k = &self.kin[b - 1];
            out[b] = k.child_pose(out[k.parent as usize], q[ROOT_NQ + b - 1]);
        }
    }

    /// World pose of body `body` from `q`, computing only the bodies on its path from the
    /// root (a shoulder is 4 bodies of the human's 35), the same operations as
    /// [`Humanoid::fk_into`]: for skills that need one or two frames per motion. No
    /// allocation for trees up to 64 bodies deep.
    pub fn body_pose_of(&self, q: &[f64], body: usize) -> Pose {
        debug_assert_eq!(q.len(), self.nq());
        let mut path = [0usize; 64];
        let mut n = 0;
        let mut b = body;
        while b != 0 {
            if n == path.len() {
                return self.fk(q)[body];
            }
            path[n] = b;
            n += 1;
            b = self.kin[b - 1].parent as usize;
        }
        let mut pose = Self::root_pose(q);
        for &b in path[..n].iter().rev() {
            pose = self.kin[b - 1].child_pose(pose, q[ROOT_NQ + b - 1]);
        }
        pose
    }

    /// World pose of frame `frame` from `q` ([`Humanoid::body_pose_of`] its body).
    pub fn frame_pose_of(&self, q: &[f64], frame: usize) -> Pose {
        let f = &self.frames[frame];
        self.body_pose_of(q, f.body) * f.placement
    }

    /// World poses of every body.
    pub fn fk(&self, q: &[f64]) -> Vec<Pose> {
        let mut out = vec![Pose::IDENTITY; self.bodies.len()];
        self.fk_into(q, &mut out);
        out
    }

    /// World pose of frame `frame` given the body poses from `fk_into`.
    #[inline]
    pub fn frame_pose(&self, body_poses: &[Pose], frame: usize) -> Pose {
        let f = &self.frames[frame];
        body_poses[f.body] * f.placement
    }

    /// World poses of `frames` for each configuration of `qs` (`n · nq` values, one after
    /// another), appended to `out` configuration by configuration. One FK buffer for all.
    pub fn frame_poses_batch(&self, qs: &[f64], frames: &[usize], out: &mut Vec<Pose>) {
        let mut poses = vec![Pose::IDENTITY; self.bodies.len()];
        out.reserve(qs.len() / self.nq().max(1) * frames.len());
        for q in qs.chunks_exact(self.nq()) {
            self.fk_into(q, &mut poses);
            out.extend(frames.iter().map(|&f| self.frame_pose(&poses, f)));
        }
    }

    /// The centre of mass of each configuration of `qs` (`n · nq` values), appended to `out`.
    pub fn com_batch(&self, qs: &[f64], out: &mut Vec<DVec3>) {
        let mut poses = vec![Pose::IDENTITY; self.bodies.len()];
        for q in qs.chunks_exact(self.nq()) {
            self.fk_into(q, &mut poses);
            out.push(self.com(&poses));
        }
    }


    /// Whole-body centre of mass in the world, given the body poses.
    #[inline]
    pub fn com(&self, body_poses: &[Pose]) -> DVec3 {
        let mut acc = DVec3::ZERO;
        for (b, body) in self.bodies.iter().enumerate() {
            if body.mass > 0.0 {
                acc += body.mass * body_poses[b].transform_point(body.com);
            }
        }
        acc / self.total_mass
    }

    /// The pose of the limb's end-effector frame in its base frame (`T_base_end`): what the
    /// limb's IK takes as its target.
    pub fn limb_target(&self, body_poses: &[Pose], limb: LimbName) -> Pose {
        let l = self.limb(limb);
        self.frame_pose(body_poses, l.base_frame).inv_mul(&self.frame_pose(body_poses, l.end_frame))
    }

    /// Geometric Jacobian of the limb's end-effector frame with respect to the limb's joints,
    /// in the world frame, about the frame's origin (Pinocchio's LOCAL_WORLD_ALIGNED).
    /// Column `k` is `[v; ω]` for joint `limb.joints[k]`; `out.len()` must equal the limb's DOF.
    pub fn limb_jacobian_into(&self, body_poses: &[Pose], limb: LimbName, out: &mut [[f64; 6]]) {
        let l = self.limb(limb);
        debug_assert_eq!(out.len(), l.joints.len());
        let p_end = self.frame_pose(body_poses, l.end_frame).translation;
        for (col, &j) in out.iter_mut().zip(&l.joints) {
            let t = body_poses[j + 1];
            let axis: DVec3 = t.rotation * self.joints[j].axis;
            let (v, w) = match self.joints[j].kind {
                JointKind::Revolute => (axis.cross(p_end - t.translation), axis),
                JointKind::Prismatic => (axis, DVec3::ZERO),
            };
            *col = [v.x, v.y, v.z, w.x, w.y, w.z];
        }
    }
}
