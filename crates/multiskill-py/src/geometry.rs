//! `Humanoid.collision_shapes()`, `Humanoid.self_collision_pairs()` and
//! `Humanoid.skipped_self_pairs`: the body's collision
//! model as plain Python data (for the benchmark against coal, and for viewers), and
//! `_build_profile()`, which says whether the extension was built with debug assertions.
//!
//! A second `#[pymethods]` block on `PyHumanoid` (PyO3's `multiple-pymethods` feature), so
//! that the geometry surface lives in its own file.

use pyo3::prelude::*;
use numpy::PyArrayMethods;
use pyo3::types::PyDict;

use multiskill::math::{DVec3, Pose};
use multiskill::model::{LinkShape, ShapeKind};

use crate::arrays::{pose4, shaped, vec1};
use crate::humanoid::PyHumanoid;

fn v3<'py>(py: Python<'py>, v: DVec3) -> Bound<'py, numpy::PyArray1<f64>> {
    vec1(py, v.to_array().to_vec())
}

/// `(n, 3)` vertices and `(m, 3)` triangle indices (counter-clockwise seen from outside).
fn mesh<'py>(py: Python<'py>, d: &Bound<'py, PyDict>, points: &[DVec3], triangles: &[[u32; 3]]) -> PyResult<()> {
    let flat: Vec<f64> = points.iter().flat_map(|p| p.to_array()).collect();
    d.set_item("vertices", shaped(py, flat, &[points.len(), 3])?)?;
    let idx: Vec<i64> = triangles.iter().flat_map(|t| t.map(i64::from)).collect();
    let tri = numpy::PyArray1::from_vec(py, idx).reshape(vec![triangles.len(), 3])?;
    d.set_item("triangles", tri)?;
    Ok(())
}

/// The parameters of a convex shape in its own frame (parry's conventions: cylinders and
/// capsules along y), and its vertices and triangles where the shape is a polyhedron.
fn convex_entries<'py>(py: Python<'py>, d: &Bound<'py, PyDict>, s: &LinkShape) -> PyResult<()> {
    let shape = &*s.shape;
    let prim = PyDict::new(py);
    if let Some(hull) = shape.as_convex_polyhedron() {
        let (pts, tris) = hull.to_trimesh();
        mesh(py, d, &pts, &tris)?;
        d.set_item("primitive", py.None())?;
        return Ok(());
    }
    if let Some(c) = shape.as_cuboid() {
        prim.set_item("type", "box")?;
        prim.set_item("half_extents", v3(py, c.half_extents))?;
        let (pts, tris) = c.to_trimesh();
        mesh(py, d, &pts, &tris)?;
    } else if let Some(b) = shape.as_ball() {
        prim.set_item("type", "sphere")?;
        prim.set_item("radius", b.radius)?;
    } else if let Some(c) = shape.as_cylinder() {
        prim.set_item("type", "cylinder")?;
        prim.set_item("radius", c.radius)?;
        prim.set_item("length", 2.0 * c.half_height)?;
        prim.set_item("axis", "y")?;
    } else if let Some(c) = shape.as_capsule() {
        prim.set_item("type", "capsule")?;
        prim.set_item("a", v3(py, c.segment.a))?;
        prim.set_item("b", v3(py, c.segment.b))?;
        prim.set_item("radius", c.radius)?;
    } else {
        // The model loader builds only the shapes above; say so rather than guess.
        prim.set_item("type", "unknown")?;
    }
    if !d.contains("vertices")? {
        d.set_item("vertices", py.None())?;
        d.set_item("triangles", py.None())?;
    }
    d.set_item("primitive", prim)?;
    Ok(())
}

#[pymethods]
impl PyHumanoid {
    /// The body's collision shapes, one dict per shape, in the order that
    /// ``self_collision_pairs()`` indexes:
    ///
    /// - ``index``; ``link``: the URDF link the shape belongs to; ``body_frame``: the URDF link
    ///   whose frame the shape's coordinates are in (the moving body that carries ``link``:
    ///   ``fk(q)[body_frame]`` places it); ``origin``: where it came from ("capsule", "box",
    ///   a mesh path...);
    /// - ``kind``: ``"capsule"`` (limb-map capsules: ``a``, ``b`` segment end points (3,) in
    ///   the body frame, ``radius``) or ``"convex"`` (URDF geometry: ``vertices`` (n, 3) and
    ///   ``triangles`` (m, 3) in the shape frame for convex hulls and boxes, None for round
    ///   primitives; ``primitive``: None for hulls, else ``{"type": "box", "half_extents"}``,
    ///   ``{"type": "sphere", "radius"}``, ``{"type": "cylinder", "radius", "length",
    ///   "axis": "y"}`` or ``{"type": "capsule", "a", "b", "radius"}``);
    /// - ``placement``: (4, 4) ``T_body_shape`` (identity for capsules);
    /// - ``bound_center`` (3,, body frame) and ``bound_radius``: the bounding sphere used to
    ///   cull far pairs.
    fn collision_shapes<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let h = &*self.inner;
        let mut out = Vec::with_capacity(h.shapes.len());
        for (i, s) in h.shapes.iter().enumerate() {
            let d = PyDict::new(py);
            d.set_item("index", i)?;
            d.set_item("link", &h.frames[s.link].name)?;
            d.set_item("body_frame", &h.bodies[s.body].name)?;
            d.set_item("origin", &s.origin)?;
            match &s.kind {
                ShapeKind::Capsule { a, b, radius } => {
                    d.set_item("kind", "capsule")?;
                    d.set_item("a", v3(py, *a))?;
                    d.set_item("b", v3(py, *b))?;
                    d.set_item("radius", *radius)?;
                    d.set_item("placement", pose4(py, &Pose::IDENTITY)?)?;
                }
                ShapeKind::Convex => {
                    d.set_item("kind", "convex")?;
                    d.set_item("placement", pose4(py, &s.placement)?)?;
                    convex_entries(py, &d, s)?;
                }
            }
            d.set_item("bound_center", v3(py, s.bound_center))?;
            d.set_item("bound_radius", s.bound_radius)?;
            out.push(d);
        }
        Ok(out)
    }

    /// The self-collision pair list: ``(i, j)`` indices into ``collision_shapes()``, ``i < j``,
    /// as validity checks them (adjacent bodies and the limb map's ``allow`` pairs left out:
    /// ``skipped_self_pairs``).
    fn self_collision_pairs(&self) -> Vec<(usize, usize)> {
        self.inner.self_collision_pairs.clone()
    }

    /// The link pairs never checked for self-collision (what an SRDF's
    /// ``disable_collisions`` lists), one dict each: ``links`` (two URDF link names),
    /// ``reason`` (``"adjacent"``: the bodies meet at a joint; ``"allowed"``: declared in the
    /// limb map's ``collision.allow``) and ``overlapping`` (whether the pair overlaps at the
    /// standing pose). Pairs on one rigid body are not listed.
    #[getter]
    fn skipped_self_pairs<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let h = &*self.inner;
        h.skipped_self_pairs
            .iter()
            .map(|s| {
                let d = PyDict::new(py);
                d.set_item("links", (&h.frames[s.link_a].name, &h.frames[s.link_b].name))?;
                d.set_item("reason", s.reason.as_str())?;
                d.set_item("overlapping", s.overlapping)?;
                Ok(d)
            })
            .collect()
    }
}

/// ``"debug"`` or ``"release"``: whether the extension was built with debug assertions
/// (``maturin develop`` without ``--release``). Benchmarks refuse to time a debug build.
#[pyfunction]
pub fn _build_profile() -> &'static str {
    if cfg!(debug_assertions) {
        "debug"
    } else {
        "release"
    }
}
