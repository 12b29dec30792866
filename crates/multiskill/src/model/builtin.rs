//! The built-in models, compiled into the library so that a Rust user needs no files.
//! The same files ship inside the Python package (`multiskill/models/`).

const HUMAN_URDF: &str = include_str!("../../../../python/multiskill/models/human.urdf");
const HUMAN_LIMBS: &str = include_str!("../../../../python/multiskill/models/human.limbs.toml");
const HOAP3_URDF: &str = include_str!("../../../../python/multiskill/models/hoap3.urdf");
const HOAP3_LIMBS: &str = include_str!("../../../../python/multiskill/models/hoap3.limbs.toml");

/// Names accepted by [`Humanoid::builtin`](super::Humanoid::builtin).
pub const BUILTIN_MODELS: [&str; 2] = ["human", "hoap3"];

/// The URDF and limb-map texts of built-in model `name` (loaded by `crate::load`).
pub(crate) fn builtin_files(name: &str) -> Option<(&'static str, &'static str)> {
    match name {
        "human" => Some((HUMAN_URDF, HUMAN_LIMBS)),
        "hoap3" => Some((HOAP3_URDF, HOAP3_LIMBS)),
        _ => None,
    }
}
