//! Loading a humanoid: the model's records (`model`), then what needs kinematics and
//! collision: the standing pose (its soles flat and level, checked by FK), the collision
//! shapes (merged links placed as they stand) and the self-collision pairs (a pair
//! overlapping at the standing pose that the limb map does not declare is a load error).
//! Between `collision` and `scene` in the layers: a scene names the model it loads.

use std::path::Path;

use crate::collision::self_collision_pairs;
use crate::error::{Error, Result};
use crate::math::{DVec3, Pose};
use crate::model::limbs::{self, LimbMapFile};
use crate::model::urdf::{self, UrdfRobot};
use crate::model::{builtin_files, Humanoid, LimbName, ModelSource, BUILTIN_MODELS};

impl Humanoid {
    /// Loads a model from a URDF file and a limb-map file.
    pub fn from_files(urdf_path: &Path, limbs_path: &Path) -> Result<Humanoid> {
        let robot = urdf::read_urdf(urdf_path)?;
        let map = limbs::read_limb_map(limbs_path)?;
        let mut h = Humanoid::build(&robot, &map, urdf_path, limbs_path)?;
        h.source = ModelSource::Files { urdf: urdf_path.to_path_buf(), limbs: limbs_path.to_path_buf() };
        Ok(h)
    }

    /// A built-in model: `"human"` (a 1.75 m virtual human) or `"hoap3"` (a 0.6 m robot with
    /// HOAP-3 proportions).
    pub fn builtin(name: &str) -> Result<Humanoid> {
        let Some((u, l)) = builtin_files(name) else {
            return Err(Error::InvalidArgument(format!("unknown built-in model \"{name}\" (built-in models: {})", BUILTIN_MODELS.join(", "))));
        };
        let urdf_path = format!("builtin:{name}.urdf");
        let limbs_path = format!("builtin:{name}.limbs.toml");
        let robot = urdf::parse_urdf(u, Path::new(&urdf_path))?;
        let map = limbs::parse_limb_map(l, Path::new(&limbs_path))?;
        let mut h = Humanoid::build(&robot, &map, Path::new(&urdf_path), Path::new(&limbs_path))?;
        h.source = ModelSource::Builtin(name.to_string());
        Ok(h)
    }

    /// Builds a model from parsed parts. Mesh paths resolve against `urdf_path`.
    pub fn build(robot: &UrdfRobot, map: &LimbMapFile, urdf_path: &Path, limbs_path: &Path) -> Result<Humanoid> {
        let (mut h, parts) = Humanoid::assemble(robot, map, urdf_path, limbs_path)?;
        h.standing = h.build_standing(map, limbs_path)?;
        // The geometry after the standing pose: merged links are placed as they stand.
        let standing_poses = h.fk(&h.standing);
        h.place_shapes(robot, map, &parts, &standing_poses, urdf_path, limbs_path)?;
        let list = self_collision_pairs(&h);
        if !list.undeclared_overlaps.is_empty() {
            let names: Vec<String> =
                list.undeclared_overlaps.iter().map(|&(a, b)| format!("[\"{}\", \"{}\"]", h.frames[a].name, h.frames[b].name)).collect();
            return Err(Error::parse(
                limbs_path,
                "collision.allow".to_string(),
                format!(
                    "{} link pair(s) overlap at the standing configuration and are not declared: {}. Add them to \
                     collision.allow if the overlap is by design (never checked), or to collision.check to check them anyway \
                     (the standing pose is then in collision)",
                    names.len(),
                    names.join(", ")
                ),
            ));
        }
        h.self_collision_pairs = list.pairs;
        h.skipped_self_pairs = list.skipped;
        Ok(h)
    }

    /// The standing configuration: the limb map's joint values (checked against the joints'
    /// limits), the soles flat and level by FK, the root above their midpoint.
    fn build_standing(&self, map: &LimbMapFile, limbs_path: &Path) -> Result<Vec<f64>> {
        let mut joint_q: Vec<f64> = self.joints.iter().map(|j| 0.0f64.clamp(j.lower, j.upper)).collect();
        for (name, &v) in &map.standing.joints {
            let j = self.joint(name).ok_or_else(|| Error::parse(limbs_path, format!("standing.joints.{name}"), "no such moving joint"))?;
            let jt = &self.joints[j];
            if !(v >= jt.lower && v <= jt.upper) {
                return Err(Error::parse(limbs_path, format!("standing.joints.{name}"), format!("{v:?} is outside the joint's limits [{:?}, {:?}]", jt.lower, jt.upper)));
            }
            joint_q[j] = v;
        }
        let q0 = self.config(&Pose::IDENTITY, &joint_q);
        let poses = self.fk(&q0);
        let left = self.frame_pose(&poses, self.limb(LimbName::LeftLeg).end_frame);
        let right = self.frame_pose(&poses, self.limb(LimbName::RightLeg).end_frame);
        for (foot, p) in [("left", &left), ("right", &right)] {
            let tilt = (p.rotation * DVec3::Z).angle_between(DVec3::Z);
            if tilt > 1e-3 {
                return Err(Error::Model {
                    model: self.name.clone(),
                    message: format!("standing pose: the {foot} sole is tilted by {:.3} deg; the feet must be flat", tilt.to_degrees()),
                });
            }
        }
        if (left.translation.z - right.translation.z).abs() > 1e-3 {
            return Err(Error::Model { model: self.name.clone(), message: "standing pose: the soles are at different heights".into() });
        }
        let mid = 0.5 * (left.translation + right.translation);
        let root = Pose::from_translation(-mid);
        Ok(self.config(&root, &joint_q))
    }
}
