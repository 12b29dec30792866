//! Validity results as Python objects: `CheckResult` (one configuration) and `BatchCheck`
//! (many), plus the conversion of checker options and modes.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use multiskill::limits::LimitViolation;
use multiskill::validity::{Mode, Options, Reason};

use crate::errors::invalid_argument;

/// Parses a mode string (``"ssff"``...).
pub fn parse_mode(py: Python<'_>, mode: Option<&str>) -> PyResult<Option<Mode>> {
    // The core's message already names the argument: `mode "xyz": expected four letters...`.
    mode.map(|m| m.parse::<Mode>().map_err(|e| invalid_argument(py, e.to_string()))).transpose()
}

/// Checker options from a dict of option names to values (unknown names are an error).
pub fn parse_options(py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Options> {
    let mut o = Options::default();
    let Some(d) = options else { return Ok(o) };
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| invalid_argument(py, "options: keys must be strings"))?;
        let flag = |v: &Bound<'_, PyAny>| -> PyResult<bool> {
            v.extract::<bool>().map_err(|_| invalid_argument(py, format!("options[{key:?}]: expected a bool")))
        };
        let num = |v: &Bound<'_, PyAny>| -> PyResult<f64> {
            let x: f64 = v.extract().map_err(|_| invalid_argument(py, format!("options[{key:?}]: expected a number")))?;
            if !(x >= 0.0 && x.is_finite()) {
                return Err(invalid_argument(py, format!("options[{key:?}]: must be a finite number >= 0, got {x}")));
            }
            Ok(x)
        };
        match key.as_str() {
            "joint_limits" => o.joint_limits = flag(&v)?,
            "self_collision" => o.self_collision = flag(&v)?,
            "obstacles" => o.obstacles = flag(&v)?,
            "floor" => o.floor = flag(&v)?,
            "support" => o.support = flag(&v)?,
            "balance" => o.balance = flag(&v)?,
            "balance_margin" => o.balance_margin = num(&v)?,
            "floor_tolerance" => o.floor_tolerance = num(&v)?,
            "tilt_tolerance" => o.tilt_tolerance = num(&v)?,
            "clearance" => o.clearance = num(&v)?,
            "quaternion_tolerance" => o.quaternion_tolerance = num(&v)?,
            _ => {
                return Err(invalid_argument(
                    py,
                    format!(
                        "options: unknown option {key:?} (known: {})",
                        OPTION_NAMES.join(", ")
                    ),
                ))
            }
        }
    }
    Ok(o)
}

pub const OPTION_NAMES: [&str; 11] = [
    "joint_limits",
    "self_collision",
    "obstacles",
    "floor",
    "support",
    "balance",
    "balance_margin",
    "floor_tolerance",
    "tilt_tolerance",
    "clearance",
    "quaternion_tolerance",
];

/// The default options as a dict (``Scene.default_options()``).
pub fn options_dict<'py>(py: Python<'py>, o: &Options) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("joint_limits", o.joint_limits)?;
    d.set_item("self_collision", o.self_collision)?;
    d.set_item("obstacles", o.obstacles)?;
    d.set_item("floor", o.floor)?;
    d.set_item("support", o.support)?;
    d.set_item("balance", o.balance)?;
    d.set_item("balance_margin", o.balance_margin)?;
    d.set_item("floor_tolerance", o.floor_tolerance)?;
    d.set_item("tilt_tolerance", o.tilt_tolerance)?;
    d.set_item("clearance", o.clearance)?;
    d.set_item("quaternion_tolerance", o.quaternion_tolerance)?;
    Ok(d)
}

/// A reason's details as a dict (the fields of the core's `Reason` variant, SI units).
fn details<'py>(py: Python<'py>, r: &Reason) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match r {
        Reason::WrongLength { expected, got } => {
            d.set_item("expected", expected)?;
            d.set_item("got", got)?;
        }
        Reason::NotFinite { index } => d.set_item("index", index)?,
        Reason::RootNotUnit { norm } => d.set_item("norm", norm)?,
        Reason::JointLimit { name, prismatic, violation } => {
            d.set_item("name", name)?;
            d.set_item("prismatic", prismatic)?;
            match violation {
                LimitViolation::Hinge { joint, value, lower, upper } => {
                    d.set_item("limit", "hinge")?;
                    d.set_item("q_index", multiskill::model::ROOT_NQ + joint)?;
                    d.set_item("value", value)?;
                    d.set_item("lower", lower)?;
                    d.set_item("upper", upper)?;
                }
                LimitViolation::Swing { swing_x, swing_y, excess, .. } => {
                    d.set_item("limit", "swing")?;
                    d.set_item("swing_x", swing_x)?;
                    d.set_item("swing_y", swing_y)?;
                    d.set_item("excess", excess)?;
                }
                LimitViolation::Twist { twist, lower, upper, .. } => {
                    d.set_item("limit", "twist")?;
                    d.set_item("value", twist)?;
                    d.set_item("lower", lower)?;
                    d.set_item("upper", upper)?;
                }
                LimitViolation::NotFinite { index } => {
                    d.set_item("limit", "not_finite")?;
                    d.set_item("index", index)?;
                }
            }
        }
        Reason::NoSupport => {}
        Reason::FootNotOnFloor { foot, height, tilt } => {
            d.set_item("foot", foot.end_frame_name())?;
            d.set_item("height", height)?;
            d.set_item("tilt", tilt)?;
        }
        Reason::Unbalanced { com, signed_distance, margin, zmp } => {
            d.set_item("com", (com.x, com.y))?;
            d.set_item("point", if *zmp { "zmp" } else { "com" })?;
            d.set_item("signed_distance", signed_distance)?;
            d.set_item("margin", margin)?;
        }
        Reason::FloorCollision { link, depth } => {
            d.set_item("link", link)?;
            d.set_item("depth", depth)?;
        }
        Reason::SelfCollision { link_a, link_b } => {
            d.set_item("link_a", link_a)?;
            d.set_item("link_b", link_b)?;
        }
        Reason::ObstacleCollision { link, obstacle } => {
            d.set_item("link", link)?;
            d.set_item("obstacle", obstacle)?;
        }
        Reason::Constraint { name, why } => {
            d.set_item("constraint", name)?;
            d.set_item("why", why)?;
        }
    }
    Ok(d)
}

/// The validity of one configuration. True in a boolean context when valid.
///
/// ``valid``; ``reason`` (a sentence) and ``kind`` (a short code: ``joint_limit``,
/// ``self_collision``, ``obstacle_collision``, ``floor_collision``, ``unbalanced``,
/// ``foot_not_on_floor``, ``no_support``, ``not_finite``, ``root_not_unit``) when invalid,
/// else None; ``details`` (a dict of the failure's numbers and names); ``mode`` (the
/// configuration's ``"ssff"``-style mode) when valid.
#[pyclass(name = "CheckResult", module = "multiskill._native", frozen)]
pub struct CheckResult {
    pub result: Result<Mode, Reason>,
}

#[pymethods]
impl CheckResult {
    #[getter]
    fn valid(&self) -> bool {
        self.result.is_ok()
    }

    #[getter]
    fn reason(&self) -> Option<String> {
        self.result.as_ref().err().map(|r| r.to_string())
    }

    #[getter]
    fn kind(&self) -> Option<&'static str> {
        self.result.as_ref().err().map(|r| r.kind())
    }

    #[getter]
    fn details<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        match &self.result {
            Ok(_) => Ok(PyDict::new(py)),
            Err(r) => details(py, r),
        }
    }

    #[getter]
    fn mode(&self) -> Option<String> {
        self.result.as_ref().ok().map(|m| m.to_string())
    }

    /// The result as a plain dict (``valid``, ``reason``, ``kind``, ``details``, ``mode``),
    /// for JSON.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("valid", self.valid())?;
        d.set_item("reason", self.reason())?;
        d.set_item("kind", self.kind())?;
        d.set_item("details", self.details(py)?)?;
        d.set_item("mode", self.mode())?;
        Ok(d)
    }

    fn __bool__(&self) -> bool {
        self.valid()
    }

    fn __repr__(&self) -> String {
        match &self.result {
            Ok(m) => format!("<CheckResult valid mode={m}>"),
            Err(r) => format!("<CheckResult invalid {}: {r}>", r.kind()),
        }
    }
}

/// The validity of a batch of configurations (``Scene.check_batch``).
///
/// ``valid`` is an (n,) bool array, ``reasons`` / ``kinds`` lists of str or None (None where
/// valid), ``modes`` a list of mode strings (None where invalid); ``batch[i]`` is row i's
/// full ``CheckResult``.
#[pyclass(name = "BatchCheck", module = "multiskill._native", frozen, sequence)]
pub struct BatchCheck {
    pub results: Vec<Result<Mode, Reason>>,
}

#[pymethods]
impl BatchCheck {
    #[getter]
    fn valid<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<bool>> {
        numpy::PyArray1::from_vec(py, self.results.iter().map(|r| r.is_ok()).collect())
    }

    #[getter]
    fn reasons(&self) -> Vec<Option<String>> {
        self.results.iter().map(|r| r.as_ref().err().map(|e| e.to_string())).collect()
    }

    #[getter]
    fn kinds(&self) -> Vec<Option<&'static str>> {
        self.results.iter().map(|r| r.as_ref().err().map(|e| e.kind())).collect()
    }

    #[getter]
    fn modes(&self) -> Vec<Option<String>> {
        self.results.iter().map(|r| r.as_ref().ok().map(|m| m.to_string())).collect()
    }

    /// Number of valid configurations.
    #[getter]
    fn n_valid(&self) -> usize {
        self.results.iter().filter(|r| r.is_ok()).count()
    }

    fn __len__(&self) -> usize {
        self.results.len()
    }

    fn __getitem__(&self, i: isize) -> PyResult<CheckResult> {
        let n = self.results.len() as isize;
        let k = if i < 0 { i + n } else { i };
        if k < 0 || k >= n {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!("BatchCheck index {i} out of range for {n} results")));
        }
        Ok(CheckResult { result: self.results[k as usize].clone() })
    }

    /// A batch has no single truth value: use ``.valid.all()`` or ``.valid.any()``.
    fn __bool__(&self) -> PyResult<bool> {
        Err(pyo3::exceptions::PyTypeError::new_err(
            "the truth value of a BatchCheck is ambiguous: use batch.valid.all() or batch.valid.any()",
        ))
    }

    fn __repr__(&self) -> String {
        format!("<BatchCheck {} of {} valid>", self.n_valid(), self.results.len())
    }
}
