//! `multiskill._native.Scene`: a loaded scene (floor, obstacles, placement, task).
//!
//! Subclassable: `multiskill.Scene` adds, in Python, `load_humanoid` (which may need to find
//! a robot in an installed package) and wraps obstacles and the task in small dataclasses.

use std::path::PathBuf;
use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyType};
use rayon::prelude::*;

use multiskill::scene::{Geometry, ModelRef, Scene};
use multiskill::validity::{Checker, Options};

use crate::arrays::{config, configs, pose4, rot3, shaped, vec1, vector};
use crate::errors::{guard, invalid_argument, IntoPyResult};
use crate::humanoid::PyHumanoid;
use crate::parallel::{parse_threads, MIN_ROWS_PER_TASK};
use crate::validity::{options_dict, parse_mode, parse_options, BatchCheck, CheckResult};

/// A scene: the floor (z = 0), named obstacles, where the humanoid stands, and the task.
#[pyclass(name = "Scene", module = "multiskill._native", subclass, frozen)]
pub struct PyScene {
    pub inner: Arc<Scene>,
}

/// A path argument (str or os.PathLike), or an error naming `field`.
fn path_arg(py: Python<'_>, v: &Bound<'_, PyAny>, field: &str) -> PyResult<PathBuf> {
    v.extract::<PathBuf>().map_err(|_| invalid_argument(py, format!("{field}: expected a path (str or os.PathLike), got {}", type_name(v))))
}

/// A text argument (str, valid Unicode), or an error naming `field`.
fn text_arg(py: Python<'_>, v: &Bound<'_, PyAny>, field: &str) -> PyResult<String> {
    let Ok(s) = v.cast::<pyo3::types::PyString>() else {
        return Err(invalid_argument(py, format!("{field}: expected a str, got {}", type_name(v))));
    };
    // A lone surrogate ("\ud800") is a str that is no Unicode text: say where it is.
    s.extract::<String>().map_err(|_| {
        let at = s.to_string_lossy().char_indices().find(|(_, c)| *c == '\u{fffd}').map_or(0, |(i, _)| i);
        invalid_argument(py, format!("{field}: not valid Unicode (a lone surrogate near character {at})"))
    })
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
}

fn path_str(p: &std::path::Path) -> String {
    p.display().to_string()
}

#[pymethods]
impl PyScene {
    /// A scene from a TOML file (``path=``), from TOML text (``text=``; ``name_path``, as
    /// `Scene.parse`'s ``path``, names it in messages and anchors relative file references),
    /// or empty (no arguments). ``path`` and ``text`` together are refused: which one the
    /// scene came from would be a guess (issue #19).
    #[new]
    #[pyo3(signature = (*, path=None, text=None, name_path=None))]
    fn py_new(py: Python<'_>, path: Option<&Bound<'_, PyAny>>, text: Option<&Bound<'_, PyAny>>, name_path: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let path = path.filter(|p| !p.is_none()).map(|p| path_arg(py, p, "path")).transpose()?;
        let text = text.filter(|t| !t.is_none()).map(|t| text_arg(py, t, "text")).transpose()?;
        let name_path = name_path.filter(|p| !p.is_none()).map(|p| path_arg(py, p, "name_path")).transpose()?;
        guard(py, || {
            let scene = match (path, text) {
                (Some(_), Some(_)) => {
                    return Err(invalid_argument(py, "path, text: give one: path= reads the file, text= parses the text (Scene.parse(text, path=...) names it)".to_string()))
                }
                (None, None) if name_path.is_some() => return Err(invalid_argument(py, "name_path: names scene text: give text= too".to_string())),
                (None, None) => Scene::empty(),
                (Some(p), None) => py.detach(|| Scene::load(&p)).py_err(py)?,
                (None, Some(t)) => {
                    let p = name_path.unwrap_or_else(|| PathBuf::from("<string>"));
                    py.detach(|| Scene::parse(&t, &p)).py_err(py)?
                }
            };
            Ok(PyScene { inner: Arc::new(scene) })
        })
    }

    /// Reads a scene file (TOML, format in docs/scene-format.md).
    #[classmethod]
    fn load<'py>(cls: &Bound<'py, PyType>, path: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let path = path_arg(cls.py(), path, "path")?;
        let kw = PyDict::new(cls.py());
        kw.set_item("path", path)?;
        cls.call((), Some(&kw))
    }

    /// Parses scene text; ``path`` names it in messages and anchors relative file references.
    #[classmethod]
    #[pyo3(signature = (text, path=None))]
    fn parse<'py>(cls: &Bound<'py, PyType>, text: &Bound<'py, PyAny>, path: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
        let text = text_arg(cls.py(), text, "text")?;
        let path = path.filter(|p| !p.is_none()).map(|p| path_arg(cls.py(), p, "path")).transpose()?;
        let kw = PyDict::new(cls.py());
        kw.set_item("text", text)?;
        kw.set_item("name_path", path)?;
        cls.call((), Some(&kw))
    }

    /// A floor and nothing else.
    #[classmethod]
    fn empty<'py>(cls: &Bound<'py, PyType>) -> PyResult<Bound<'py, PyAny>> {
        cls.call0()
    }

    /// The scene's name, if the file gives one.
    #[getter]
    fn name(&self) -> Option<String> {
        self.inner.name.clone()
    }

    /// The file the scene was read from, if any.
    #[getter]
    fn path(&self) -> Option<String> {
        self.inner.path.as_deref().map(path_str)
    }

    /// Whether the floor (z ≤ 0) is an obstacle.
    #[getter]
    fn floor(&self) -> bool {
        self.inner.floor
    }

    /// The humanoid the scene names and where it stands, or None:
    /// ``{"model": {"builtin": "human"} | {"name": "romeo"} | {"urdf": path, "limbs": path},
    /// "position": (x, y), "yaw": radians}``.
    #[getter]
    fn placement<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(p) = &self.inner.humanoid else { return Ok(None) };
        let model = PyDict::new(py);
        match &p.model {
            ModelRef::Builtin(n) => model.set_item("builtin", n)?,
            ModelRef::Named(n) => model.set_item("name", n)?,
            ModelRef::Files { urdf, limbs } => {
                model.set_item("urdf", path_str(urdf))?;
                model.set_item("limbs", path_str(limbs))?;
            }
        }
        let d = PyDict::new(py);
        d.set_item("model", model)?;
        d.set_item("position", (p.position.x, p.position.y))?;
        d.set_item("yaw", p.yaw)?;
        Ok(Some(d))
    }

    /// Obstacles as dicts: ``name``, ``shape`` (box, sphere, capsule, cylinder, mesh),
    /// ``pose`` (4, 4) world pose, and the shape's parameters (``size`` full extents;
    /// ``radius``; ``length``; for meshes ``vertices`` (m, 3), ``file``, ``scale``).
    #[getter]
    fn obstacle_dicts<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let mut out = Vec::with_capacity(self.inner.obstacles.len());
        for o in &self.inner.obstacles {
            let d = obstacle_dict(py, o)?;
            out.push(d);
        }
        Ok(out)
    }

    /// The task as a dict (``hand``, ``target`` (3,), ``orientation`` (3, 3) rotation or None,
    /// ``tolerance`` metres), or None.
    #[getter]
    fn task_dict<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(t) = &self.inner.task else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item("hand", t.hand.as_str())?;
        d.set_item("target", vec1(py, t.target.to_array().to_vec()))?;
        let orientation = match t.orientation {
            None => None,
            Some(r) => Some(rot3(py, r)?),
        };
        d.set_item("orientation", orientation)?;
        d.set_item("tolerance", t.tolerance)?;
        Ok(Some(d))
    }

    /// The relocation task (`[task] kind = "relocate"`) as a dict: hand, from (4×4 palm
    /// pose), to (position), to_orientation (3×3 or None), constraint (its keyword; the
    /// demonstration's file as `demonstration`), object (an obstacle dict whose pose is the
    /// grip in the palm frame, or None). None for a reaching task.
    #[getter]
    fn relocation_dict<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(r) = &self.inner.relocation else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item("hand", r.hand.as_str())?;
        d.set_item("from", pose4(py, &r.from)?)?;
        d.set_item("to", vec1(py, r.to.to_array().to_vec()))?;
        d.set_item("to_orientation", r.to_orientation.map(|o| rot3(py, o)).transpose()?)?;
        d.set_item("constraint", r.constraint.kind())?;
        if let multiskill::scene::ConstraintSpec::Demonstration(f) = &r.constraint {
            d.set_item("demonstration", path_str(f))?;
        }
        match &r.object {
            None => d.set_item("object", py.None())?,
            Some(o) => {
                let od = obstacle_dict(py, o)?;
                d.set_item("object", od)?;
            }
        }
        Ok(Some(d))
    }

    /// The humanoid's standing configuration at the scene's placement (the model's own
    /// standing configuration at the origin if the scene places no humanoid).
    fn start<'py>(&self, py: Python<'py>, humanoid: &Bound<'py, PyHumanoid>) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let h = &humanoid.get().inner;
        guard(py, || {
            let q = match &self.inner.humanoid {
                Some(p) => p.standing(h),
                None => h.standing.clone(),
            };
            Ok(vec1(py, q))
        })
    }

    /// The validity of configuration ``q`` of ``humanoid`` in this scene. With ``mode``
    /// (``"ssff"``, ``"sfff"``...), its ``s`` feet must support and balance is over them
    /// alone; otherwise the feet flat on the floor support. ``options`` overrides checker
    /// options by name (see ``Scene.default_options()``). ``balance_point`` (x, y): the floor
    /// point balance tests instead of the centre of mass's projection (a dynamic walk's
    /// zero-moment point, as a plan file stores it).
    #[pyo3(signature = (humanoid, q, *, mode=None, options=None, balance_point=None))]
    fn check<'py>(
        &self,
        py: Python<'py>,
        humanoid: &Bound<'py, PyHumanoid>,
        q: &Bound<'py, PyAny>,
        mode: Option<&str>,
        options: Option<&Bound<'py, PyDict>>,
        balance_point: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<CheckResult> {
        let h = &*humanoid.get().inner;
        let q = config(q, "q", h.nq(), false)?;
        let mode = parse_mode(py, mode)?;
        let options = parse_options(py, options)?;
        let balance_point = match balance_point {
            Some(p) => match vector(p, "balance_point")?[..] {
                [x, y] if x.is_finite() && y.is_finite() => Some(multiskill::math::DVec2::new(x, y)),
                _ => return Err(invalid_argument(py, "balance_point: expected two finite numbers (x, y), m")),
            },
            None => None,
        };
        guard(py, || {
            let mut checker = Checker::with_options(h, &self.inner, options);
            checker.set_balance_point(balance_point);
            let result = match mode {
                Some(m) => checker.check_in_mode(&q, m).map(|_| m),
                None => checker.check_and_mode(&q),
            };
            Ok(CheckResult { result })
        })
    }

    /// The validity of each row of ``Q`` (n, nq), computed in one call with the GIL
    /// released, on all cores (``threads=None``; ``threads=k``: k threads, ``1``: this thread
    /// alone). The results are the same whatever the thread count. Same ``mode`` and
    /// ``options`` as ``check``.
    #[pyo3(signature = (humanoid, Q, *, mode=None, options=None, threads=None))]
    #[allow(non_snake_case)]
    fn check_batch<'py>(
        &self,
        py: Python<'py>,
        humanoid: &Bound<'py, PyHumanoid>,
        Q: &Bound<'py, PyAny>,
        mode: Option<&str>,
        options: Option<&Bound<'py, PyDict>>,
        threads: Option<i64>,
    ) -> PyResult<BatchCheck> {
        let h = humanoid.get().inner.clone();
        let (_, data) = configs(Q, "Q", h.nq(), false)?;
        let mode = parse_mode(py, mode)?;
        let options = parse_options(py, options)?;
        let threads = parse_threads(py, threads)?;
        let scene = self.inner.clone();
        guard(py, || {
            let nq = h.nq();
            let check = |checker: &mut Checker<'_>, q: &[f64]| match mode {
                Some(m) => checker.check_in_mode(q, m).map(|_| m),
                None => checker.check_and_mode(q),
            };
            // In slices that Ctrl-C can end between (interrupt.rs), each on the threads asked for.
            let mut results = Vec::with_capacity(data.len() / nq);
            crate::interrupt::in_slices(py, data.len() / nq, |rows| {
                let rows = &data[rows.start * nq..rows.end * nq];
                let part: Vec<_> = threads.run(
                    || {
                        let mut checker = Checker::with_options(&h, &scene, options.clone());
                        rows.chunks_exact(nq).map(|q| check(&mut checker, q)).collect()
                    },
                    || {
                        rows.par_chunks_exact(nq)
                            .with_min_len(MIN_ROWS_PER_TASK)
                            .map_init(|| Checker::with_options(&h, &scene, options.clone()), |checker, q| check(checker, q))
                            .collect()
                    },
                )?;
                results.extend(part);
                Ok(())
            })?;
            Ok(BatchCheck { results })
        })
    }

    /// The support polygon of ``q`` (counter-clockwise (m, 2) floor-plane vertices of the
    /// convex hull of the supporting soles: those of ``mode``, else the feet flat on the
    /// floor) and the signed distance of the COM projection to its boundary (positive
    /// inside; -inf when no foot supports).
    #[pyo3(signature = (humanoid, q, *, mode=None))]
    fn support_polygon<'py>(
        &self,
        py: Python<'py>,
        humanoid: &Bound<'py, PyHumanoid>,
        q: &Bound<'py, PyAny>,
        mode: Option<&str>,
    ) -> PyResult<(Bound<'py, PyAny>, f64)> {
        let h = &*humanoid.get().inner;
        let q = config(q, "q", h.nq(), true)?;
        let mode = parse_mode(py, mode)?;
        guard(py, || {
            let mut checker = Checker::new(h, &self.inner);
            let (poly, sd) = checker.support_polygon(&q, mode).map_err(|r| invalid_argument(py, format!("q: {r}")))?;
            let flat: Vec<f64> = poly.iter().flat_map(|p| [p.x, p.y]).collect();
            Ok((shaped(py, flat, &[poly.len(), 2])?, sd))
        })
    }

    /// The checker's default options, by name (what ``options=`` overrides).
    #[staticmethod]
    fn default_options(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        options_dict(py, &Options::default())
    }

    fn __repr__(&self) -> String {
        format!(
            "<Scene {} obstacles={} task={}>",
            self.inner.name.as_deref().map_or_else(|| "(unnamed)".to_string(), |n| format!("{n:?}")),
            self.inner.obstacles.len(),
            if self.inner.task.is_some() { "yes" } else { "no" }
        )
    }
}

/// An obstacle as a dict: ``name``, ``shape``, ``pose`` (4, 4), and its shape's parameters
/// (``size``; ``radius``; ``length``; for meshes ``vertices`` (m, 3), ``file``, ``scale``).
fn obstacle_dict<'py>(py: Python<'py>, o: &multiskill::scene::Obstacle) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", &o.name)?;
    d.set_item("shape", o.geometry.kind())?;
    d.set_item("pose", pose4(py, &o.pose)?)?;
    match &o.geometry {
        Geometry::Box { size } => d.set_item("size", vec1(py, size.to_array().to_vec()))?,
        Geometry::Sphere { radius } => d.set_item("radius", radius)?,
        Geometry::Capsule { radius, length } | Geometry::Cylinder { radius, length } => {
            d.set_item("radius", radius)?;
            d.set_item("length", length)?;
        }
        Geometry::ConvexHull { file, scale, points } => {
            d.set_item("file", file.as_deref().map(path_str))?;
            d.set_item("scale", vec1(py, scale.to_array().to_vec()))?;
            let flat: Vec<f64> = points.iter().flat_map(|p| p.to_array()).collect();
            d.set_item("vertices", shaped(py, flat, &[points.len(), 3])?)?;
        }
    }
    Ok(d)
}
