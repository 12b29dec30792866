//! `multiskill._native.Humanoid`: a loaded model and its kinematics.
//!
//! Subclassable: `multiskill.Humanoid` adds, in Python, the loaders that look files up in
//! installed packages (`robot`, `from_urdf` with a known limb-map name).

use std::path::PathBuf;
use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyType};

use multiskill::model::{ModelSource, BUILTIN_MODELS, ROOT_NQ};
use multiskill::scene::Scene;
use multiskill::validity::Checker;
use multiskill::{Humanoid, LimbName};

use crate::arrays::{config, configs, pose4, push_pose, shaped, vec1};
use crate::errors::{guard, invalid_argument, IntoPyResult};

/// A humanoid model: kinematic tree, limits, masses, collision shapes and limb map.
///
/// Configurations ``q`` have length ``nq = 7 + joints``:
/// ``[x, y, z, qx, qy, qz, qw, joint_0, ...]`` (root position, root unit quaternion in
/// x, y, z, w order, then the joints in ``joint_names`` order).
#[pyclass(name = "Humanoid", module = "multiskill._native", subclass, frozen)]
pub struct PyHumanoid {
    pub inner: Arc<Humanoid>,
    /// The limbs' IK data, built on first use (`crate::ik`).
    pub ik: std::sync::OnceLock<Result<Arc<multiskill::ik::BodyIk>, String>>,
}

pub fn parse_limb(py: Python<'_>, limb: &str) -> PyResult<LimbName> {
    LimbName::parse(limb).ok_or_else(|| {
        invalid_argument(py, format!("limb: unknown limb \"{limb}\" (expected one of: left_arm, right_arm, left_leg, right_leg)"))
    })
}

impl PyHumanoid {
    fn frame_index(&self, py: Python<'_>, arg: &str, name: &str) -> PyResult<usize> {
        self.inner.frame(name).ok_or_else(|| {
            let ends: Vec<&str> = LimbName::ALL.iter().map(|l| l.end_frame_name()).collect();
            invalid_argument(
                py,
                format!(
                    "{arg}: model \"{}\" has no frame \"{name}\" (end-effector frames: {}; see Humanoid.frame_names for all {})",
                    self.inner.name,
                    ends.join(", "),
                    self.inner.frames.len()
                ),
            )
        })
    }
}

#[pymethods]
impl PyHumanoid {
    /// Loads a model: either ``builtin="human"`` / ``"hoap3"``, or ``urdf=`` and ``limbs=``
    /// file paths. Prefer the named constructors ``Humanoid.builtin`` / ``Humanoid.from_urdf``.
    #[new]
    #[pyo3(signature = (*, builtin=None, urdf=None, limbs=None))]
    fn py_new(py: Python<'_>, builtin: Option<String>, urdf: Option<PathBuf>, limbs: Option<PathBuf>) -> PyResult<Self> {
        guard(py, || {
            let h = match (builtin, urdf, limbs) {
                (Some(name), None, None) => py.detach(|| Humanoid::builtin(&name)),
                (None, Some(u), Some(l)) => py.detach(|| Humanoid::from_files(&u, &l)),
                (None, Some(_), None) => return Err(invalid_argument(py, "limbs: a URDF needs a limb map (limbs=path to a .limbs.toml file)")),
                (None, None, Some(_)) => return Err(invalid_argument(py, "urdf: a limb map needs its URDF (urdf=path)")),
                (None, None, None) => return Err(invalid_argument(py, "Humanoid(): give builtin=NAME, or urdf=PATH and limbs=PATH")),
                (Some(_), _, _) => return Err(invalid_argument(py, "Humanoid(): builtin= excludes urdf= and limbs=")),
            }
            .py_err(py)?;
            Ok(PyHumanoid { inner: Arc::new(h), ik: std::sync::OnceLock::new() })
        })
    }

    /// A built-in model, compiled into the library: ``"human"`` or ``"hoap3"``.
    #[classmethod]
    fn builtin<'py>(cls: &Bound<'py, PyType>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let kw = PyDict::new(cls.py());
        kw.set_item("builtin", name)?;
        cls.call((), Some(&kw))
    }

    /// A model from a URDF file and a limb-map file (both paths).
    #[classmethod]
    fn from_files<'py>(cls: &Bound<'py, PyType>, urdf: PathBuf, limbs: PathBuf) -> PyResult<Bound<'py, PyAny>> {
        let kw = PyDict::new(cls.py());
        kw.set_item("urdf", urdf)?;
        kw.set_item("limbs", limbs)?;
        cls.call((), Some(&kw))
    }

    /// Names accepted by ``Humanoid.builtin``.
    #[classattr]
    fn builtin_models() -> Vec<&'static str> {
        BUILTIN_MODELS.to_vec()
    }

    /// The model's name (from the limb map, else the URDF's robot name).
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// Where the model came from: ``"builtin:human"`` or ``"urdf:<path>"``.
    #[getter]
    fn source(&self) -> String {
        match &self.inner.source {
            ModelSource::Builtin(n) => format!("builtin:{n}"),
            ModelSource::Files { urdf, .. } => format!("urdf:{}", urdf.display()),
        }
    }

    /// The URDF path, or None for a built-in model.
    #[getter]
    fn urdf_path(&self) -> Option<String> {
        match &self.inner.source {
            ModelSource::Builtin(_) => None,
            ModelSource::Files { urdf, .. } => Some(urdf.display().to_string()),
        }
    }

    /// The limb-map path, or None for a built-in model.
    #[getter]
    fn limbs_path(&self) -> Option<String> {
        match &self.inner.source {
            ModelSource::Builtin(_) => None,
            ModelSource::Files { limbs, .. } => Some(limbs.display().to_string()),
        }
    }

    /// Degrees of freedom: 6 (floating root) + joints.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    /// Length of a configuration vector: 7 + joints.
    #[getter]
    fn nq(&self) -> usize {
        self.inner.nq()
    }

    /// Moving joints, in configuration order (joint ``i`` is ``q[7 + i]``).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Every frame: the URDF links, then ``left_hand``, ``right_hand``, ``left_foot``, ``right_foot``.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.inner.frames.iter().map(|f| f.name.clone()).collect()
    }

    /// The four limbs: ``left_arm``, ``right_arm``, ``left_leg``, ``right_leg``.
    #[getter]
    fn limb_names(&self) -> Vec<&'static str> {
        LimbName::ALL.iter().map(|l| l.as_str()).collect()
    }

    /// Total mass, kg.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.inner.total_mass
    }

    /// The default standing configuration: feet flat on z = 0, root above their midpoint.
    fn standing<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        vec1(py, self.inner.standing.clone())
    }

    /// The standing configuration placed at ``(x, y)`` on the floor, turned by ``yaw`` radians.
    #[pyo3(signature = (x, y, yaw=0.0))]
    fn standing_at<'py>(&self, py: Python<'py>, x: f64, y: f64, yaw: f64) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        if !(x.is_finite() && y.is_finite() && yaw.is_finite()) {
            return Err(invalid_argument(py, format!("standing_at: x, y, yaw must be finite, got ({x}, {y}, {yaw})")));
        }
        guard(py, || Ok(vec1(py, self.inner.standing_at(x, y, yaw))))
    }

    /// World poses of every frame: ``{frame name: (4, 4) array}``.
    fn fk<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let h = &*self.inner;
        let q = config(q, "q", h.nq(), true)?;
        guard(py, || {
            let poses = h.fk(&q);
            let out = PyDict::new(py);
            for (i, f) in h.frames.iter().enumerate() {
                out.set_item(&f.name, pose4(py, &h.frame_pose(&poses, i))?)?;
            }
            Ok(out)
        })
    }

    /// World pose of one frame, a (4, 4) array.
    fn frame_pose<'py>(&self, py: Python<'py>, name: &str, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let h = &*self.inner;
        let f = self.frame_index(py, "name", name)?;
        let q = config(q, "q", h.nq(), true)?;
        guard(py, || pose4(py, &h.frame_pose(&h.fk(&q), f)))
    }

    /// World poses of ``frames`` (default: all, in ``frame_names`` order) for each row of
    /// ``Q`` (n, nq): an (n, k, 4, 4) array.
    #[pyo3(signature = (Q, frames=None))]
    #[allow(non_snake_case)]
    fn fk_batch<'py>(&self, py: Python<'py>, Q: &Bound<'py, PyAny>, frames: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
        // A str is a sequence too: "right_hand" would be ten one-letter names.
        let frames: Option<Vec<String>> = match frames.filter(|f| !f.is_none()) {
            None => None,
            Some(f) if f.is_instance_of::<pyo3::types::PyString>() => {
                return Err(invalid_argument(py, "frames: expected a list of frame names (e.g. [\"right_hand\"]), got a str"))
            }
            Some(f) => Some(f.extract().map_err(|_| invalid_argument(py, "frames: expected a list of frame names"))?),
        };
        let h = self.inner.clone();
        let idx: Vec<usize> = match frames {
            None => (0..h.frames.len()).collect(),
            Some(names) => names.iter().enumerate().map(|(k, n)| self.frame_index(py, &format!("frames[{k}]"), n)).collect::<PyResult<_>>()?,
        };
        let (n, data) = configs(Q, "Q", h.nq(), true)?;
        let k = idx.len();
        guard(py, || {
            let out = py.detach(|| {
                let mut poses = Vec::new();
                h.frame_poses_batch(&data, &idx, &mut poses);
                let mut out = Vec::with_capacity(n * k * 16);
                for p in &poses {
                    push_pose(&mut out, p);
                }
                out
            });
            shaped(py, out, &[n, k, 4, 4])
        })
    }

    /// Whole-body centre of mass in the world, (3,).
    fn com<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let h = &*self.inner;
        let q = config(q, "q", h.nq(), true)?;
        guard(py, || Ok(vec1(py, h.com(&h.fk(&q)).to_array().to_vec())))
    }

    /// Centre of mass for each row of ``Q`` (n, nq): an (n, 3) array.
    #[allow(non_snake_case)]
    fn com_batch<'py>(&self, py: Python<'py>, Q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let h = self.inner.clone();
        let (n, data) = configs(Q, "Q", h.nq(), true)?;
        guard(py, || {
            let out = py.detach(|| {
                let mut coms = Vec::with_capacity(n);
                h.com_batch(&data, &mut coms);
                coms.iter().flat_map(|c| c.to_array()).collect::<Vec<f64>>()
            });
            shaped(py, out, &[n, 3])
        })
    }

    /// The configuration's mode, ``"ssff"``-style ([left foot, right foot, left hand, right
    /// hand], each ``s`` support / ``f`` free): a foot supports when its sole is flat on the
    /// floor (z = 0); with both down, one is free when the centre of mass projects inside the
    /// other sole alone (paper Fig. 6). Hands are always ``f`` here.
    fn mode(&self, py: Python<'_>, q: &Bound<'_, PyAny>) -> PyResult<String> {
        let h = &*self.inner;
        let q = config(q, "q", h.nq(), true)?;
        guard(py, || {
            let scene = Scene::empty();
            let mut checker = Checker::new(h, &scene);
            checker.mode(&q).map(|m| m.to_string()).map_err(|r| invalid_argument(py, format!("q: {r}")))
        })
    }

    /// ``(lower, upper)`` bounds over ``q``, each (nq,): the root position is unbounded
    /// (±inf), its quaternion in [-1, 1], joints within their URDF ranges. Ball joints are
    /// limited further by swing-twist cones (checked by ``Scene.check``).
    fn joint_limits<'py>(&self, py: Python<'py>) -> (Bound<'py, numpy::PyArray1<f64>>, Bound<'py, numpy::PyArray1<f64>>) {
        let (lo, hi) = self.inner.q_bounds();
        (vec1(py, lo), vec1(py, hi))
    }

    /// The merged tree's rigid bodies, root first, in depth-first order (body ``i`` > 0 is
    /// moved by joint ``i - 1``, i.e. ``q[7 + i - 1]``): one dict each with ``name`` (the URDF
    /// link that is the body's frame), ``parent`` (body index or None), ``mass`` (kg, merged
    /// over fixed links), ``com`` (3,) in the body frame, ``inertia`` (3, 3) about the COM in
    /// the body frame's axes (kg m², parallel-axis merged), ``frames`` {frame name: (4, 4)
    /// T_body_frame} of the frames the body carries (its merged links, the end-effector
    /// frames), and ``joint``: None for the root,
    /// else ``name``, ``kind`` ("revolute" | "prismatic"), ``origin`` (4, 4) T_parent_body_joint
    /// at q = 0, ``axis`` (3,) in the body frame, ``lower``, ``upper``.
    fn bodies<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let h = &*self.inner;
        let mut out = Vec::with_capacity(h.bodies.len());
        for (i, b) in h.bodies.iter().enumerate() {
            let d = PyDict::new(py);
            d.set_item("name", &b.name)?;
            d.set_item("parent", b.parent)?;
            d.set_item("mass", b.mass)?;
            d.set_item("com", vec1(py, b.com.to_array().to_vec()))?;
            let m = b.inertia;
            let rows: Vec<f64> = (0..3).flat_map(|r| (0..3).map(move |c| m.col(c)[r])).collect();
            d.set_item("inertia", shaped(py, rows, &[3, 3])?)?;
            let frames = PyDict::new(py);
            for f in h.frames.iter().filter(|f| f.body == i) {
                frames.set_item(&f.name, pose4(py, &f.placement)?)?;
            }
            d.set_item("frames", frames)?;
            if i == 0 {
                d.set_item("joint", py.None())?;
            } else {
                let j = &h.joints[i - 1];
                let jd = PyDict::new(py);
                jd.set_item("name", &j.name)?;
                jd.set_item("kind", match j.kind {
                    multiskill::model::JointKind::Revolute => "revolute",
                    multiskill::model::JointKind::Prismatic => "prismatic",
                })?;
                jd.set_item("origin", pose4(py, &j.origin)?)?;
                jd.set_item("axis", vec1(py, j.axis.to_array().to_vec()))?;
                jd.set_item("lower", j.lower)?;
                jd.set_item("upper", j.upper)?;
                d.set_item("joint", jd)?;
            }
            out.push(d);
        }
        Ok(out)
    }

    /// Indices into ``q`` of the limb's joints, base to tip.
    fn limb_joints(&self, py: Python<'_>, limb: &str) -> PyResult<Vec<usize>> {
        let l = parse_limb(py, limb)?;
        Ok(self.inner.limb(l).joints.iter().map(|&j| ROOT_NQ + j).collect())
    }

    /// The limb's description: joint names, q indices, IK kind, base and end frames, sole size.
    fn limb_info<'py>(&self, py: Python<'py>, limb: &str) -> PyResult<Bound<'py, PyDict>> {
        let h = &*self.inner;
        let l = h.limb(parse_limb(py, limb)?);
        let d = PyDict::new(py);
        d.set_item("name", l.name.as_str())?;
        d.set_item("joints", l.joints.iter().map(|&j| h.joints[j].name.clone()).collect::<Vec<_>>())?;
        d.set_item("q_indices", l.joints.iter().map(|&j| ROOT_NQ + j).collect::<Vec<_>>())?;
        d.set_item("ik", l.ik.as_str())?;
        d.set_item("base_frame", &h.frames[l.base_frame].name)?;
        d.set_item("end_frame", &h.frames[l.end_frame].name)?;
        d.set_item("balls", l.balls.iter().map(|b| b.name.to_string()).collect::<Vec<_>>())?;
        d.set_item("sole_size", l.sole_size.map(|s| (s.x, s.y)))?;
        Ok(d)
    }

    /// Geometric Jacobian of the limb's end-effector frame with respect to the limb's joints,
    /// world-aligned, about the frame's origin (Pinocchio's LOCAL_WORLD_ALIGNED): a (6, n)
    /// array, rows ``[vx, vy, vz, wx, wy, wz]``, column ``k`` for ``limb_joints(limb)[k]``.
    fn limb_jacobian<'py>(&self, py: Python<'py>, limb: &str, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let h = &*self.inner;
        let l = parse_limb(py, limb)?;
        let q = config(q, "q", h.nq(), true)?;
        guard(py, || {
            let n = h.limb(l).joints.len();
            let mut cols = vec![[0.0f64; 6]; n];
            h.limb_jacobian_into(&h.fk(&q), l, &mut cols);
            let mut rows = Vec::with_capacity(6 * n);
            for r in 0..6 {
                rows.extend(cols.iter().map(|c| c[r]));
            }
            shaped(py, rows, &[6, n])
        })
    }

    fn __repr__(&self) -> String {
        format!("<Humanoid {:?} dof={} nq={} source={}>", self.inner.name, self.inner.dof(), self.inner.nq(), self.source())
    }
}
