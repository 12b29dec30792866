//! Obstacles: a described geometry (box, sphere, capsule, cylinder, convex hull) placed in
//! the world, with its parry shape, the shape's pose and world bounding volumes built once,
//! so that collision queries never recompute anything per configuration. Scenes hold them
//! (`scene::Scene::obstacles`); collision tests the body against them.

use std::path::PathBuf;

use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::shape::SharedShape;

use crate::error::{Error, Result};
use crate::math::{DQuat, DVec3, Pose};

/// An obstacle's geometry, as described (the parry shape is built from it).
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// Full extents along the local x, y, z axes.
    Box { size: DVec3 },
    /// Centred on the obstacle's origin.
    Sphere { radius: f64 },
    /// Along the local z axis; `length` is the straight part (caps excluded).
    Capsule { radius: f64, length: f64 },
    /// Along the local z axis, centred.
    Cylinder { radius: f64, length: f64 },
    /// The convex hull of `points` (local frame, already scaled). `file` is where they came
    /// from, if anywhere; after loading, `points` are the hull's vertices only.
    ConvexHull { file: Option<PathBuf>, scale: DVec3, points: Vec<DVec3> },
}

impl Geometry {
    /// The shape keyword used in scene files.
    pub fn kind(&self) -> &'static str {
        match self {
            Geometry::Box { .. } => "box",
            Geometry::Sphere { .. } => "sphere",
            Geometry::Capsule { .. } => "capsule",
            Geometry::Cylinder { .. } => "cylinder",
            Geometry::ConvexHull { .. } => "mesh",
        }
    }

    /// The parry shape and `T_obstacle_shape` (parry's cylinder is along y, ours along z).
    /// On failure: the offending sub-field and the problem.
    fn build(&self) -> std::result::Result<(SharedShape, Pose), (&'static str, String)> {
        let pos = |v: f64, what: &'static str| -> std::result::Result<f64, (&'static str, String)> {
            if v > 0.0 && v.is_finite() {
                Ok(v)
            } else {
                Err((what, format!("must be a finite number > 0, got {v}")))
            }
        };
        Ok(match self {
            Geometry::Box { size } => {
                if !(size.min_element() > 0.0) || !size.is_finite() {
                    return Err(("size", format!("all three extents must be finite and > 0, got {:?}", size.to_array())));
                }
                (SharedShape::cuboid(0.5 * size.x, 0.5 * size.y, 0.5 * size.z), Pose::IDENTITY)
            }
            Geometry::Sphere { radius } => (SharedShape::ball(pos(*radius, "radius")?), Pose::IDENTITY),
            Geometry::Capsule { radius, length } => {
                let (r, l) = (pos(*radius, "radius")?, pos(*length, "length")?);
                (SharedShape::capsule_z(0.5 * l, r), Pose::IDENTITY)
            }
            Geometry::Cylinder { radius, length } => {
                let (r, l) = (pos(*radius, "radius")?, pos(*length, "length")?);
                (SharedShape::cylinder(0.5 * l, r), Pose::from_rotation(DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2)))
            }
            Geometry::ConvexHull { scale, points, .. } => {
                if !(scale.min_element() > 0.0) || !scale.is_finite() {
                    return Err(("scale", format!("must be finite and > 0, got {:?}", scale.to_array())));
                }
                if points.iter().any(|p| !p.is_finite()) {
                    return Err(("vertices", "all vertices must be finite".into()));
                }
                let hull = SharedShape::convex_hull(points)
                    .ok_or(("vertices", format!("the {} points have no 3-D convex hull (fewer than 4, or all in a plane)", points.len())))?;
                // A flat hull is a valid parry shape but cannot be an obstacle with volume.
                let aabb = hull.compute_local_aabb();
                if !(aabb.extents().min_element() > 1e-9) {
                    return Err(("vertices", "the points lie in a plane: the convex hull has no volume".into()));
                }
                (hull, Pose::IDENTITY)
            }
        })
    }
}

/// An obstacle, ready for queries.
#[derive(Clone)]
pub struct Obstacle {
    /// Unique within its scene; reasons name obstacles by it.
    pub name: String,
    /// The geometry as described.
    pub geometry: Geometry,
    /// `T_world_obstacle` (capsule and cylinder axes are its local z).
    pub pose: Pose,
    /// The parry shape queries use.
    pub shape: SharedShape,
    /// The parry shape's world pose (`pose` composed with the shape's own axis convention).
    pub shape_pose: Pose,
    /// World axis-aligned bounding box.
    pub aabb: Aabb,
    /// World bounding sphere.
    pub bound_center: DVec3,
    pub bound_radius: f64,
}

impl std::fmt::Debug for Obstacle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Obstacle")
            .field("name", &self.name)
            .field("geometry", &self.geometry)
            .field("pose", &self.pose)
            .finish()
    }
}

impl Obstacle {
    /// Builds an obstacle; an invalid geometry or pose is `Error::InvalidArgument`.
    pub fn new(name: impl Into<String>, geometry: Geometry, pose: Pose) -> Result<Obstacle> {
        let name = name.into();
        Obstacle::build(name.clone(), geometry, pose).map_err(|(f, m)| Error::InvalidArgument(format!("obstacle \"{name}\": {f}: {m}")))
    }

    pub(crate) fn build(name: String, mut geometry: Geometry, pose: Pose) -> std::result::Result<Obstacle, (&'static str, String)> {
        if !pose.is_finite() {
            return Err(("position", "the pose must be finite".into()));
        }
        let pose = Pose::from_parts(pose.translation, pose.rotation.normalize());
        let (shape, local) = geometry.build()?;
        if let (Geometry::ConvexHull { points, .. }, Some(poly)) = (&mut geometry, shape.as_convex_polyhedron()) {
            *points = poly.points().to_vec();
        }
        let shape_pose = pose * local;
        let aabb = shape.compute_aabb(&shape_pose);
        let sphere = shape.compute_bounding_sphere(&shape_pose);
        Ok(Obstacle { name, geometry, pose, shape, shape_pose, aabb, bound_center: sphere.center(), bound_radius: sphere.radius() })
    }

    /// A triangle mesh of the obstacle in the world frame (for viewers and exports); curved
    /// shapes are tessellated with `subdivisions` segments around (≥ 3).
    pub fn to_trimesh(&self, subdivisions: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let n = subdivisions.max(3);
        let s = &self.shape;
        let (pts, idx) = if let Some(b) = s.as_cuboid() {
            b.to_trimesh()
        } else if let Some(b) = s.as_ball() {
            b.to_trimesh(n, n.div_ceil(2).max(2))
        } else if let Some(c) = s.as_capsule() {
            c.to_trimesh(n, n.div_ceil(2).max(2))
        } else if let Some(c) = s.as_cylinder() {
            c.to_trimesh(n)
        } else if let Some(c) = s.as_convex_polyhedron() {
            c.to_trimesh()
        } else {
            (Vec::new(), Vec::new())
        };
        (pts.into_iter().map(|p| self.shape_pose.transform_point(p)).collect(), idx)
    }
}
