//! The built-in models, compiled into the library so that a Rust user needs no files.
//! The same files ship inside the Python package (`multiskill/models/`).

use std::path::Path;

use super::{limbs, urdf, Humanoid, ModelSource};
use crate::error::{Error, Result};

const HUMAN_URDF: &str = include_str!("../../../../python/multiskill/models/human.urdf");
const HUMAN_LIMBS: &str = include_str!("../../../../python/multiskill/models/human.limbs.toml");
const HOAP3_URDF: &str = include_str!("../../../../python/multiskill/models/hoap3.urdf");
const HOAP3_LIMBS: &str = include_str!("../../../../python/multiskill/models/hoap3.limbs.toml");

/// Names accepted by [`Humanoid::builtin`].
pub const BUILTIN_MODELS: [&str; 2] = ["human", "hoap3"];

impl Humanoid {
    /// A built-in model: `"human"` (a 1.75 m virtual human) or `"hoap3"` (a 0.6 m robot with
    /// HOAP-3 proportions).
    pub fn builtin(name: &str) -> Result<Humanoid> {
        let (u, l) = match name {
            "human" => (HUMAN_URDF, HUMAN_LIMBS),
            "hoap3" => (HOAP3_URDF, HOAP3_LIMBS),
            _ => {
                return Err(Error::InvalidArgument(format!(
                    "unknown built-in model \"{name}\" (built-in models: {})",
                    BUILTIN_MODELS.join(", ")
                )))
            }
        };
        let urdf_path = format!("builtin:{name}.urdf");
        let limbs_path = format!("builtin:{name}.limbs.toml");
        let robot = urdf::parse_urdf(u, Path::new(&urdf_path))?;
        let map = limbs::parse_limb_map(l, Path::new(&limbs_path))?;
        let mut h = Humanoid::build(&robot, &map, Path::new(&urdf_path), Path::new(&limbs_path))?;
        h.source = ModelSource::Builtin(name.to_string());
        Ok(h)
    }
}
