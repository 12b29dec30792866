//! Forward kinematics, centre of mass and limb Jacobians.
//!
//! One pass over the joints in tree order (parents precede children). The `*_into` forms
//! write into caller-owned buffers and allocate nothing: they are the ones the planner's
//! inner loop uses.

use crate::math::{axis_rotation, DVec3, Pose};
use crate::model::{Humanoid, JointKind, LimbName, ROOT_NQ};

impl Humanoid {
    /// World poses of every body (`T_world_body`), written into `out` (length = bodies).
    #[inline]
    pub fn fk_into(&self, q: &[f64], out: &mut [Pose]) {
        debug_assert_eq!(q.len(), self.nq());
        debug_assert_eq!(out.len(), self.bodies.len());
        out[0] = Self::root_pose(q);
        for (j, joint) in self.joints.iter().enumerate() {
            let parent = out[joint.parent_body];
            let v = q[ROOT_NQ + j];
            let t_parent_child = match joint.kind {
                JointKind::Revolute => Pose::from_parts(joint.origin.translation, joint.origin.rotation * axis_rotation(joint.axis, v)),
                JointKind::Prismatic => Pose::from_parts(
                    joint.origin.translation + joint.origin.rotation * (joint.axis * v),
                    joint.origin.rotation,
                ),
            };
            out[j + 1] = parent * t_parent_child;
        }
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
