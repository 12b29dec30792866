//! multiskill: whole-body humanoid motion planning by skill coordination, after Kallmann &
//! Jiang, "A Motion Planning Framework for Skill Coordination and Learning" (2010).
//!
//! Layers, each using only those before it (see ARCHITECTURE.md; `tests/layering.rs`
//! checks the module graph has no cycle): [`math`], [`error`] → [`model`] → [`kinematics`] →
//! [`limits`] → [`ik`] → [`obstacle`] → [`collision`] → [`load`] → [`scene`] → [`validity`] →
//! [`footsteps`] → [`skills`] → [`planner`].

pub mod collision;
pub mod ik;
pub mod error;
pub mod footsteps;
pub mod kinematics;
pub mod learning;
pub mod limits;
pub mod load;
pub mod planner;
pub mod math;
pub mod model;
pub mod obstacle;
pub mod scene;
pub mod skills;
pub mod validity;

pub use error::{Error, Result};
pub use model::{Humanoid, LimbName};
