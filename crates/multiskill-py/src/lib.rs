//! Python bindings for the multiskill core: type and error conversion only, no algorithm.
//!
//! The extension module is `multiskill._native`; the public Python surface is the
//! `multiskill` package, which re-exports (and for `Humanoid`, `Scene`, extends) these types.

mod arrays;
mod errors;
mod geometry;
mod humanoid;
mod ik;
mod interrupt;
mod learning;
mod parallel;
mod planner;
mod scene;
mod skills;
mod validity;

use pyo3::prelude::*;

#[pymodule]
mod _native {
    use pyo3::prelude::*;

    #[pymodule_export]
    use crate::errors::_panic_for_tests;
    #[pymodule_export]
    use crate::geometry::_build_profile;
    #[pymodule_export]
    use crate::humanoid::PyHumanoid;
    #[pymodule_export]
    use crate::ik::{PyIkResult, _ik_batch, _ik_solve, _limb_target, _orbit_angle, _orbit_intervals};
    #[pymodule_export]
    use crate::learning::{PyTaskQuery, _check_record, _check_segments, _placed_path, _segment_by_lines, _task_queries};
    #[pymodule_export]
    use crate::planner::{parse_setting, planner_settings, PyPlanResult, _plan};
    #[pymodule_export]
    use crate::scene::PyScene;
    #[pymodule_export]
    use crate::skills::{PyMotion, PySkill};
    #[pymodule_export]
    use crate::validity::{BatchCheck, CheckResult};

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        // Scenes and ms.Task default to the same tolerances (metres, degrees).
        m.add("DEFAULT_TOLERANCE", multiskill::scene::DEFAULT_TOLERANCE)?;
        m.add("DEFAULT_ANGULAR_TOLERANCE_DEG", multiskill::scene::DEFAULT_ANGULAR_TOLERANCE.to_degrees())?;
        m.add("STATUS_CODES", multiskill::planner::Status::CODES.to_vec())?;
        m.add("MAX_FPS", multiskill::planner::MAX_FPS)?;
        m.add("MAX_TRAJECTORY_SAMPLES", multiskill::planner::MAX_TRAJECTORY_SAMPLES)?;
        m.add("PLANNERS", crate::planner::PLANNERS.to_vec())?;
        Ok(())
    }
}
