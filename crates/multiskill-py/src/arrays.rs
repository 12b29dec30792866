//! numpy in and out, with the shape checks that keep bad input from reaching the core.
//!
//! Every array argument is read into an owned `Vec<f64>` (row-major): the copy is small next
//! to the work done on it, it accepts lists and non-contiguous or integer arrays alike, and it
//! lets batch work run with the GIL released without aliasing memory Python could mutate.

use numpy::ndarray::IxDyn;
use numpy::{AllowTypeChange, PyArray1, PyArrayDescrMethods, PyArrayLike, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

use multiskill::math::{pose_to_rows, Pose};

use crate::errors::invalid_argument;

type ArrayLikeDyn<'py> = PyArrayLike<'py, f64, IxDyn, AllowTypeChange>;

/// A shape as numpy prints it: `(3,)`, `(4, 4)`.
pub fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        s => format!("({})", s.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

/// Reads `obj` as a float array; returns (shape, row-major data).
pub fn read(obj: &Bound<'_, PyAny>, arg: &str, expected: &str) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let py = obj.py();
    // numpy would cast them (complex dropping its imaginary part, bool to 0/1): refused.
    if let Some(kind) = non_real_kind(obj) {
        return Err(invalid_argument(py, format!("{arg}: expected an array of real numbers of shape {expected}, got {kind} values")));
    }
    let arr: ArrayLikeDyn<'_> = obj.extract().map_err(|e| {
        invalid_argument(py, format!("{arg}: expected an array of floats of shape {expected}, got an object of type {} ({e})", type_name(obj)))
    })?;
    let shape = arr.shape().to_vec();
    let data: Vec<f64> = arr.as_array().iter().copied().collect();
    Ok((shape, data))
}

/// "bool" or "complex" when `obj` (an array, or a list or tuple, one level deep) holds such
/// values; numbers are what every array argument means.
fn non_real_kind(obj: &Bound<'_, PyAny>) -> Option<&'static str> {
    let of_kind = |k: u8| match k {
        b'b' => Some("bool"),
        b'c' => Some("complex"),
        b'O' | b'U' | b'S' => Some("non-numeric"),
        _ => None,
    };
    if let Ok(a) = obj.cast::<numpy::PyUntypedArray>() {
        return of_kind(a.dtype().kind());
    }
    let items: Vec<Bound<'_, PyAny>> = if let Ok(l) = obj.cast::<pyo3::types::PyList>() {
        l.iter().collect()
    } else if let Ok(t) = obj.cast::<pyo3::types::PyTuple>() {
        t.iter().collect()
    } else {
        return None;
    };
    items.iter().find_map(|v| {
        if v.is_instance_of::<pyo3::types::PyBool>() {
            Some("bool")
        } else if v.is_instance_of::<pyo3::types::PyComplex>() {
            Some("complex")
        } else {
            None
        }
    })
}

/// The most samples (or values) a count argument may ask for: 10^6 (an (n, nq) array of a
/// 50-joint model is then 0.4 GB); a count of 10^12 never returned.
pub const MAX_COUNT: usize = 1_000_000;

/// A count argument: a whole number in `[min, MAX_COUNT]` (not a bool), or an error naming
/// `arg`.
pub fn count(obj: &Bound<'_, PyAny>, arg: &str, min: usize) -> PyResult<usize> {
    let py = obj.py();
    let bad = || invalid_argument(py, format!("{arg}: expected a whole number in [{min}, {MAX_COUNT}], got {}", obj.repr().map(|r| r.to_string()).unwrap_or_default()));
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(bad());
    }
    let n: i128 = obj.extract().map_err(|_| bad())?;
    if n < min as i128 || n > MAX_COUNT as i128 {
        return Err(bad());
    }
    Ok(n as usize)
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
}

/// A configuration vector of length `nq`. With `kinematic` (FK, COM, Jacobians: functions
/// that return numbers, not a verdict) the values must be finite and the root quaternion
/// non-zero; otherwise (validity) such values reach the checker, which says why they are
/// invalid.
pub fn config(obj: &Bound<'_, PyAny>, arg: &str, nq: usize, kinematic: bool) -> PyResult<Vec<f64>> {
    let py = obj.py();
    let expected = format!("({nq},)");
    let (shape, q) = read(obj, arg, &expected)?;
    if shape != [nq] {
        return Err(invalid_argument(py, format!("{arg}: expected shape {expected} (nq = 7 + joints), got shape {}", shape_str(&shape))));
    }
    if kinematic {
        check_row(py, &q, arg, None)?;
    }
    Ok(q)
}

/// A batch of configurations, shape (n, nq). Returns (n, row-major data). `kinematic` as
/// for [`config`], per row.
pub fn configs(obj: &Bound<'_, PyAny>, arg: &str, nq: usize, kinematic: bool) -> PyResult<(usize, Vec<f64>)> {
    let py = obj.py();
    let expected = format!("(n, {nq})");
    let (shape, data) = read(obj, arg, &expected)?;
    if shape.len() != 2 || shape[1] != nq {
        return Err(invalid_argument(py, format!("{arg}: expected shape {expected} (one configuration per row), got shape {}", shape_str(&shape))));
    }
    if kinematic && nq > 0 {
        for (i, row) in data.chunks_exact(nq).enumerate() {
            check_row(py, row, arg, Some(i))?;
        }
    }
    Ok((shape[0], data))
}

fn check_row(py: Python<'_>, q: &[f64], arg: &str, row: Option<usize>) -> PyResult<()> {
    let at = |what: String| match row {
        Some(i) => format!("{arg}[{i}]: {what}"),
        None => format!("{arg}: {what}"),
    };
    if let Some(i) = q.iter().position(|v| !v.is_finite()) {
        return Err(invalid_argument(py, at(format!("value {i} is {} (values must be finite)", q[i]))));
    }
    let n2: f64 = q[3..7].iter().map(|v| v * v).sum();
    if n2 <= 1e-12 {
        return Err(invalid_argument(py, at("the root quaternion q[3:7] = (qx, qy, qz, qw) is zero".into())));
    }
    // The validity checks' tolerance (`Options::quaternion_tolerance`): mode, support and
    // plan refuse a quaternion of norm 2, so FK, COM and Jacobians do too.
    let tol = multiskill::validity::Options::default().quaternion_tolerance;
    if (n2.sqrt() - 1.0).abs() > tol {
        return Err(invalid_argument(py, at(format!("the root quaternion q[3:7] has norm {:.9}, not 1", n2.sqrt()))));
    }
    Ok(())
}

/// A 1-D float array from a Vec.
pub fn vec1<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, v)
}

/// An array of the given shape from row-major data (the length must match the shape).
pub fn shaped<'py>(py: Python<'py>, data: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    let flat = PyArray1::from_vec(py, data);
    Ok(flat.reshape(shape.to_vec())?.into_any())
}

/// Appends the 16 row-major entries of a pose's homogeneous matrix.
pub fn push_pose(out: &mut Vec<f64>, p: &Pose) {
    for row in pose_to_rows(p) {
        out.extend_from_slice(&row);
    }
}

/// A pose as a (4, 4) array.
pub fn pose4<'py>(py: Python<'py>, p: &Pose) -> PyResult<Bound<'py, PyAny>> {
    let mut v = Vec::with_capacity(16);
    push_pose(&mut v, p);
    shaped(py, v, &[4, 4])
}

/// A rotation as a (3, 3) matrix.
pub fn rot3<'py>(py: Python<'py>, r: multiskill::math::DQuat) -> PyResult<Bound<'py, PyAny>> {
    let rows = pose_to_rows(&Pose::from_rotation(r));
    let v: Vec<f64> = rows[..3].iter().flat_map(|row| row[..3].iter().copied()).collect();
    shaped(py, v, &[3, 3])
}

/// An (n, `width`) array as n rows (an empty list or a (0,) array: no rows).
pub fn rows<const W: usize>(obj: &Bound<'_, PyAny>, arg: &str) -> PyResult<Vec<[f64; W]>> {
    let (shape, data) = read(obj, arg, &format!("(n, {W})"))?;
    match shape.as_slice() {
        [0] => Ok(Vec::new()),
        [_, w] if *w == W => Ok(data.chunks_exact(W).map(|c| c.try_into().expect("chunks of W")).collect()),
        s => Err(invalid_argument(obj.py(), format!("{arg}: expected shape (n, {W}), got {}", shape_str(s)))),
    }
}

/// A 1-D array of floats of any length.
pub fn vector(obj: &Bound<'_, PyAny>, arg: &str) -> PyResult<Vec<f64>> {
    let (shape, data) = read(obj, arg, "(n,)")?;
    if shape.len() != 1 {
        return Err(invalid_argument(obj.py(), format!("{arg}: expected shape (n,), got {}", shape_str(&shape))));
    }
    Ok(data)
}
