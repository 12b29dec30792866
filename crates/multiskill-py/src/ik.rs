//! IK entry points (`multiskill.Humanoid.ik`, `.ik_batch`, `.limb_target`,
//! `.orbit_intervals` are thin Python wrappers over these functions).

use std::sync::Arc;

use pyo3::prelude::*;
use numpy::PyUntypedArrayMethods;
use pyo3::types::PyDict;
use rayon::prelude::*;

use multiskill::ik::{feasible_orbit_intervals, BodyIk, IkFailure, IkSolution, IkTarget, OrbitChoice};
use multiskill::limits::LimitViolation;
use multiskill::math::{pose_from_rows, DVec3};
use multiskill::model::ROOT_NQ;
use multiskill::LimbName;

use crate::arrays::{config, pose4, shaped, vec1};
use crate::errors::{guard, invalid_argument, to_py};
use crate::humanoid::{parse_limb, PyHumanoid};
use crate::parallel::{parse_threads, MIN_ROWS_PER_TASK};

impl PyHumanoid {
    pub fn body_ik(&self, py: Python<'_>) -> PyResult<Arc<BodyIk>> {
        let r = self.ik.get_or_init(|| BodyIk::new(&self.inner).map(Arc::new).map_err(|e| e.to_string()));
        r.clone().map_err(|m| to_py(py, multiskill::Error::Model { model: self.inner.name.clone(), message: m }))
    }
}

/// The result of one IK solve.
#[pyclass(name = "IkResult", module = "multiskill._native", frozen, get_all)]
pub struct PyIkResult {
    /// True when a solution within all limits was found.
    pub ok: bool,
    /// The limb's joint values, in ``Humanoid.limb_joints(limb)`` order (the seed's when not ok).
    pub q: Py<PyAny>,
    /// The whole configuration: the seed with the limb's joints replaced.
    pub q_full: Py<PyAny>,
    /// The orbit angle used (7-DOF and 5-DOF limbs), radians.
    pub psi: Option<f64>,
    /// Why not, in words (None when ok).
    pub reason: Option<String>,
    /// Why not, as a code: "out_of_reach", "joint_limit", "no_feasible_orbit",
    /// "did_not_converge", "unsupported" (None when ok).
    pub kind: Option<String>,
    /// Details of the failure: e.g. ``{"by": 0.12}`` for out of reach (m), the joint and
    /// its range for a limit.
    pub details: Py<PyAny>,
    /// For ``aim=True``: how far the reached point is from the requested one (m).
    pub shortfall: f64,
    /// Numerical solver: iterations used.
    pub iterations: usize,
}

#[pymethods]
impl PyIkResult {
    fn __bool__(&self) -> bool {
        self.ok
    }
    fn __repr__(&self) -> String {
        match &self.reason {
            None => match self.psi {
                Some(p) => format!("IkResult(ok=True, psi={p})"),
                None => "IkResult(ok=True)".to_string(),
            },
            Some(r) => format!("IkResult(ok=False, reason={r:?})"),
        }
    }
}

fn failure_kind(f: &IkFailure) -> &'static str {
    match f {
        IkFailure::OutOfReach { .. } => "out_of_reach",
        IkFailure::Limit(_) => "joint_limit",
        IkFailure::NoFeasibleOrbit => "no_feasible_orbit",
        IkFailure::DidNotConverge { .. } => "did_not_converge",
        IkFailure::Unsupported(_) => "unsupported",
    }
}

fn failure_text(h: &multiskill::Humanoid, f: &IkFailure) -> String {
    f.describe(h)
}

fn failure_details<'py>(py: Python<'py>, h: &multiskill::Humanoid, f: &IkFailure) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match f {
        IkFailure::OutOfReach { by } => d.set_item("by", *by)?,
        IkFailure::Limit(LimitViolation::Hinge { joint, value, lower, upper }) => {
            d.set_item("joint", &h.joints[*joint].name)?;
            d.set_item("value", *value)?;
            d.set_item("lower", *lower)?;
            d.set_item("upper", *upper)?;
        }
        IkFailure::Limit(LimitViolation::Swing { ball, excess, .. }) => {
            d.set_item("ball", &**ball)?;
            d.set_item("excess", *excess)?;
        }
        IkFailure::Limit(LimitViolation::Twist { ball, twist, lower, upper }) => {
            d.set_item("ball", &**ball)?;
            d.set_item("twist", *twist)?;
            d.set_item("lower", *lower)?;
            d.set_item("upper", *upper)?;
        }
        IkFailure::Limit(LimitViolation::NotFinite { index }) => d.set_item("index", *index)?,
        IkFailure::DidNotConverge { iterations, error } => {
            d.set_item("iterations", *iterations)?;
            d.set_item("error", *error)?;
        }
        IkFailure::NoFeasibleOrbit | IkFailure::Unsupported(_) => {}
    }
    Ok(d)
}

/// A target from a (4, 4) pose or a (3,) position (float arrays; the Python wrapper passes
/// `numpy.asarray(target, float)`).
fn read_target(obj: &Bound<'_, PyAny>, arg: &str, aim: bool) -> PyResult<IkTarget> {
    let py = obj.py();
    let a: numpy::PyReadonlyArrayDyn<'_, f64> =
        obj.extract().map_err(|_| invalid_argument(py, format!("{arg}: expected a float array: a (4, 4) pose or a (3,) position")))?;
    let shape = a.shape().to_vec();
    let v: Vec<f64> = a.as_array().iter().copied().collect();
    target_from_values(py, &v, &shape, arg, aim)
}

fn target_from_values(py: Python<'_>, v: &[f64], shape: &[usize], arg: &str, aim: bool) -> PyResult<IkTarget> {
    if !(shape == [4, 4] || shape == [3]) {
        return Err(invalid_argument(py, format!("{arg}: expected a (4, 4) pose or a (3,) position, got shape {}", crate::arrays::shape_str(shape))));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(invalid_argument(py, format!("{arg}: values must be finite")));
    }
    if v.len() == 3 {
        let p = DVec3::new(v[0], v[1], v[2]);
        return Ok(if aim { IkTarget::Aim(p) } else { IkTarget::Position(p) });
    }
    if aim {
        return Err(invalid_argument(py, format!("{arg}: aim=True takes a (3,) position")));
    }
    let rows = [[v[0], v[1], v[2], v[3]], [v[4], v[5], v[6], v[7]], [v[8], v[9], v[10], v[11]], [v[12], v[13], v[14], v[15]]];
    let pose = pose_from_rows(&rows)
        .ok_or_else(|| invalid_argument(py, format!("{arg}: not a rigid transform (rotation block not orthonormal, or last row not [0, 0, 0, 1])")))?;
    Ok(IkTarget::Pose(pose))
}

fn read_orbit(py: Python<'_>, psi: Option<f64>, strategy: &str, preferred: f64, step: f64) -> PyResult<OrbitChoice> {
    if let Some(p) = psi {
        if !p.is_finite() {
            return Err(invalid_argument(py, "psi: must be finite"));
        }
        return Ok(OrbitChoice::Fixed(p));
    }
    if !preferred.is_finite() {
        return Err(invalid_argument(py, "preferred_psi: must be finite"));
    }
    match strategy {
        "intervals" => Ok(OrbitChoice::Intervals { preferred }),
        "search" => {
            if !(step > 0.0 && step.is_finite()) {
                return Err(invalid_argument(py, "step: must be > 0"));
            }
            Ok(OrbitChoice::Search { preferred, step })
        }
        other => Err(invalid_argument(py, format!("strategy: \"{other}\" (expected \"intervals\" or \"search\")"))),
    }
}

fn seed_config(py: Python<'_>, h: &multiskill::Humanoid, seed_q: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<f64>> {
    match seed_q {
        Some(s) => config(s, "seed_q", h.nq(), true),
        None => {
            let _ = py;
            Ok(h.standing.clone())
        }
    }
}

fn make_result(py: Python<'_>, h: &multiskill::Humanoid, limb: LimbName, r: Result<IkSolution, IkFailure>, q: Vec<f64>) -> PyResult<PyIkResult> {
    let limb_q: Vec<f64> = h.limb(limb).joints.iter().map(|&j| q[ROOT_NQ + j]).collect();
    let (ok, psi, reason, kind, details, shortfall, iterations) = match &r {
        Ok(s) => (true, s.psi, None, None, PyDict::new(py), s.shortfall, s.iterations),
        Err(f) => (false, None, Some(failure_text(h, f)), Some(failure_kind(f).to_string()), failure_details(py, h, f)?, 0.0, 0),
    };
    Ok(PyIkResult {
        ok,
        q: vec1(py, limb_q).into_any().unbind(),
        q_full: vec1(py, q).into_any().unbind(),
        psi,
        reason,
        kind,
        details: details.into_any().unbind(),
        shortfall,
        iterations,
    })
}

/// Solves one limb for a target in the limb's base frame (see ``limb_target``).
#[pyfunction]
#[pyo3(signature = (h, limb, target, psi=None, seed_q=None, aim=false, strategy="intervals", preferred_psi=0.0, step=0.05))]
#[allow(clippy::too_many_arguments)]
pub fn _ik_solve(
    py: Python<'_>,
    h: &PyHumanoid,
    limb: &str,
    target: &Bound<'_, PyAny>,
    psi: Option<f64>,
    seed_q: Option<&Bound<'_, PyAny>>,
    aim: bool,
    strategy: &str,
    preferred_psi: f64,
    step: f64,
) -> PyResult<PyIkResult> {
    guard(py, || {
        let limb = parse_limb(py, limb)?;
        let t = read_target(target, "target", aim)?;
        let orbit = read_orbit(py, psi, strategy, preferred_psi, step)?;
        let mut q = seed_config(py, &h.inner, seed_q)?;
        let ik = h.body_ik(py)?;
        let r = ik.solve(&h.inner, limb, &t, orbit, &mut q);
        make_result(py, &h.inner, limb, r, q)
    })
}

/// Solves many targets ((n, 4, 4) poses or (n, 3) positions) from one seed, in Rust with
/// the GIL released, on all cores (``threads=None``; ``k``: k threads; ``1``: this thread).
/// Each target is solved from the seed alone, so the answers are the same whatever the
/// thread count. Returns (ok (n,), limb values (n, k), reasons).
#[pyfunction]
#[pyo3(signature = (h, limb, targets, seed_q=None, aim=false, strategy="intervals", preferred_psi=0.0, step=0.05, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn _ik_batch<'py>(
    py: Python<'py>,
    h: &PyHumanoid,
    limb: &str,
    targets: &Bound<'py, PyAny>,
    seed_q: Option<&Bound<'py, PyAny>>,
    aim: bool,
    strategy: &str,
    preferred_psi: f64,
    step: f64,
    threads: Option<i64>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Vec<Option<String>>)> {
    guard(py, || {
        let limb_name = parse_limb(py, limb)?;
        let threads = parse_threads(py, threads)?;
        let arr: numpy::PyReadonlyArrayDyn<'py, f64> =
            targets.extract().map_err(|_| invalid_argument(py, "targets: expected a float array of shape (n, 4, 4) or (n, 3)"))?;
        let shape = arr.shape().to_vec();
        let data: Vec<f64> = arr.as_array().iter().copied().collect();
        let per = match shape.as_slice() {
            [_, 4, 4] => 16,
            [_, 3] => 3,
            _ => return Err(invalid_argument(py, format!("targets: expected shape (n, 4, 4) or (n, 3), got {}", crate::arrays::shape_str(&shape)))),
        };
        let n = shape[0];
        let row_shape: &[usize] = if per == 16 { &[4, 4] } else { &[3] };
        let mut parsed = Vec::with_capacity(n);
        for i in 0..n {
            parsed.push(target_from_values(py, &data[i * per..(i + 1) * per], row_shape, &format!("targets[{i}]"), aim)?);
        }
        let orbit = read_orbit(py, None, strategy, preferred_psi, step)?;
        let seed = seed_config(py, &h.inner, seed_q)?;
        let ik = h.body_ik(py)?;
        let hm = h.inner.clone();
        let k = hm.limb(limb_name).joints.len();
        // In slices that Ctrl-C can end between (interrupt.rs), each on the threads asked for.
        let (mut results, mut vals) = (Vec::with_capacity(n), Vec::with_capacity(n * k));
        crate::interrupt::in_slices(py, n, |rows| {
            let slice = &parsed[rows];
            let (r, v) = threads.run(
                || {
                    let mut vals = Vec::with_capacity(slice.len() * k);
                    let results = ik.solve_batch(&hm, limb_name, slice, orbit, &seed, &mut vals);
                    (results, vals)
                },
                || {
                    // Pieces of the slice, each solved by the core's own batch loop (one
                    // configuration buffer per piece), then joined in order.
                    let piece = MIN_ROWS_PER_TASK.max(slice.len() / (8 * rayon::current_num_threads()).max(1));
                    let parts: Vec<_> = slice
                        .par_chunks(piece.max(1))
                        .map(|chunk| {
                            let mut vals = Vec::with_capacity(chunk.len() * k);
                            let results = ik.solve_batch(&hm, limb_name, chunk, orbit, &seed, &mut vals);
                            (results, vals)
                        })
                        .collect();
                    let mut results = Vec::with_capacity(slice.len());
                    let mut vals = Vec::with_capacity(slice.len() * k);
                    for (r, v) in parts {
                        results.extend(r);
                        vals.extend(v);
                    }
                    (results, vals)
                },
            )?;
            results.extend(r);
            vals.extend(v);
            Ok(())
        })?;
        let oks: Vec<bool> = results.iter().map(|r| r.is_ok()).collect();
        let reasons: Vec<Option<String>> = results.into_iter().map(|r| r.err().map(|f| failure_text(&hm, &f))).collect();
        let ok_arr = numpy::PyArray1::from_vec(py, oks).into_any();
        Ok((ok_arr, shaped(py, vals, &[n, k])?, reasons))
    })
}

/// The pose (4, 4) of the limb's end-effector frame in its base frame for configuration q.
#[pyfunction]
pub fn _limb_target<'py>(py: Python<'py>, h: &PyHumanoid, limb: &str, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(py, || {
        let limb = parse_limb(py, limb)?;
        let q = config(q, "q", h.inner.nq(), true)?;
        let poses = h.inner.fk(&q);
        pose4(py, &h.inner.limb_target(&poses, limb))
    })
}

/// The feasible orbit-angle intervals [(lo, hi), ...] of a 7-DOF limb for a target.
#[pyfunction]
#[pyo3(signature = (h, limb, target, seed_q=None))]
pub fn _orbit_intervals(py: Python<'_>, h: &PyHumanoid, limb: &str, target: &Bound<'_, PyAny>, seed_q: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<(f64, f64)>> {
    guard(py, || {
        let limb_name = parse_limb(py, limb)?;
        let t = read_target(target, "target", false)?;
        let mut q = seed_config(py, &h.inner, seed_q)?;
        let ik = h.body_ik(py)?;
        match feasible_orbit_intervals(&ik, &h.inner, limb_name, &t, &mut q) {
            Ok(iv) => Ok(iv.iter().map(|i| (i.lo, i.hi)).collect()),
            Err(f @ IkFailure::Unsupported(_)) => Err(invalid_argument(py, format!("limb: {}", failure_text(&h.inner, &f)))),
            Err(f) => Err(invalid_argument(py, format!("target: {}", failure_text(&h.inner, &f)))),
        }
    })
}

/// The orbit angle of a limb in configuration q (None for limbs without one).
#[pyfunction]
pub fn _orbit_angle(py: Python<'_>, h: &PyHumanoid, limb: &str, q: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    guard(py, || {
        let limb = parse_limb(py, limb)?;
        let q = config(q, "q", h.inner.nq(), true)?;
        Ok(h.body_ik(py)?.orbit_angle(limb, &q))
    })
}
