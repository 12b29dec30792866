//! Collision geometry of the body, built once at load.
//!
//! Capsules (from the limb map) are the default for the built-in models: their pairwise
//! distance is closed form. URDF primitives become parry shapes; URDF meshes (STL, COLLADA,
//! OBJ, read by `mesh-loader`: pure Rust, reads all three formats URDFs use, applies COLLADA
//! units and node transforms) become their convex hull, computed here once, so the hot path
//! only ever sees convex shapes.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use parry3d_f64::shape::SharedShape;

use super::limbs::CapsuleEntry;
use super::urdf::{resolve_mesh_path, UrdfGeometry, UrdfRobot};
use super::Frame;
use crate::error::{Error, Result};
use crate::math::{DQuat, DVec3, Pose};

#[derive(Clone)]
pub enum ShapeKind {
    /// Segment end points in the body frame, and the radius.
    Capsule { a: DVec3, b: DVec3, radius: f64 },
    /// Any other convex shape (box, sphere, cylinder, convex hull), placed by `T_body_shape`.
    Convex,
}

impl std::fmt::Debug for ShapeKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ShapeKind::Capsule { a, b, radius } => write!(f, "Capsule({a:?}, {b:?}, r={radius})"),
            ShapeKind::Convex => write!(f, "Convex"),
        }
    }
}

/// One collision shape of the body.
#[derive(Clone)]
pub struct LinkShape {
    /// Frame index of the URDF link it belongs to (frames `0..links` are the URDF links).
    pub link: usize,
    pub body: usize,
    /// `T_body_shape`: identity for capsules (their end points are already in the body frame).
    pub placement: Pose,
    pub kind: ShapeKind,
    /// The parry shape (capsules too, for queries against the scene).
    pub shape: SharedShape,
    /// A bounding sphere in the body frame, for culling far pairs.
    pub bound_center: DVec3,
    pub bound_radius: f64,
    /// The shape's box in its own frame (centre, half extents): a tighter second cull,
    /// as an oriented box, before the exact test on convex hulls.
    pub box_center: DVec3,
    pub box_half: DVec3,
    /// Where the geometry came from, for messages: "capsule", "box", a mesh path...
    pub origin: String,
}

impl std::fmt::Debug for LinkShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LinkShape")
            .field("link", &self.link)
            .field("body", &self.body)
            .field("kind", &self.kind)
            .field("origin", &self.origin)
            .finish()
    }
}

fn bounding_sphere(shape: &SharedShape, placement: &Pose) -> (DVec3, f64) {
    let s = shape.compute_local_bounding_sphere();
    (placement.transform_point(s.center()), s.radius())
}

fn local_box(shape: &SharedShape) -> (DVec3, DVec3) {
    let b = shape.compute_local_aabb();
    (0.5 * (b.mins + b.maxs), 0.5 * (b.maxs - b.mins))
}

/// A `[[collision.merge]]` entry, resolved: frame indices of the `into` link and of the
/// links whose geometry joins it.
pub(super) struct Merge {
    pub into: usize,
    pub links: Vec<usize>,
}

/// Reads each mesh file once.
struct MeshCache<'a> {
    urdf_path: &'a Path,
    points: HashMap<PathBuf, Vec<DVec3>>,
}

impl MeshCache<'_> {
    fn get(&mut self, filename: &str, field: &str) -> Result<(PathBuf, &[DVec3])> {
        let file = resolve_mesh_path(filename, self.urdf_path).ok_or_else(|| {
            Error::parse(self.urdf_path, format!("{field}.geometry.mesh.filename"), format!("cannot find mesh \"{filename}\""))
        })?;
        if !self.points.contains_key(&file) {
            let pts = read_mesh_points(&file)?;
            self.points.insert(file.clone(), pts);
        }
        let pts = &self.points[&file];
        Ok((file, pts))
    }
}

/// Sides of the prism that stands in for a cylinder in a merged hull.
const CYLINDER_SIDES: usize = 16;

/// Points, in the link frame, whose convex hull contains a URDF collision element (for
/// merged hulls). Boxes and meshes are exact; a cylinder becomes the prism circumscribing
/// it. Spheres and capsules have no finite point set that is tight: refused.
fn element_points(col: &super::urdf::UrdfCollision, field: &str, meshes: &mut MeshCache, limbs_path: &Path, merge_field: &str) -> Result<Vec<DVec3>> {
    let local: Vec<DVec3> = match &col.geometry {
        UrdfGeometry::Box { size } => {
            let h = *size * 0.5;
            (0..8).map(|k| DVec3::new(if k & 1 == 0 { -h.x } else { h.x }, if k & 2 == 0 { -h.y } else { h.y }, if k & 4 == 0 { -h.z } else { h.z })).collect()
        }
        UrdfGeometry::Cylinder { radius, length } => {
            // Vertices at r / cos(π/n): the polygon's edges touch the circle, so it contains it.
            let r = radius / (std::f64::consts::PI / CYLINDER_SIDES as f64).cos();
            (0..2 * CYLINDER_SIDES)
                .map(|k| {
                    let a = std::f64::consts::TAU * (k % CYLINDER_SIDES) as f64 / CYLINDER_SIDES as f64;
                    let z = if k < CYLINDER_SIDES { -0.5 * length } else { 0.5 * length };
                    DVec3::new(r * a.cos(), r * a.sin(), z)
                })
                .collect()
        }
        UrdfGeometry::Mesh { filename, scale } => meshes.get(filename, field)?.1.iter().map(|p| *p * *scale).collect(),
        UrdfGeometry::Sphere { .. } | UrdfGeometry::Capsule { .. } => {
            return Err(Error::parse(
                limbs_path,
                merge_field.to_string(),
                format!("{field} is a sphere or capsule: only meshes, boxes and cylinders can be merged into a hull"),
            ))
        }
    };
    Ok(local.into_iter().map(|p| col.origin.transform_point(p)).collect())
}

fn convex_shape(link: usize, body: usize, placement: Pose, shape: SharedShape, origin: String) -> LinkShape {
    let (bound_center, bound_radius) = bounding_sphere(&shape, &placement);
    let (box_center, box_half) = local_box(&shape);
    LinkShape { link, body, placement, kind: ShapeKind::Convex, shape, bound_center, bound_radius, box_center, box_half, origin }
}

/// The body's collision shapes. `standing` holds the body poses at the standing
/// configuration, which places merged links relative to the link they merge into.
#[allow(clippy::too_many_arguments)]
pub(super) fn build_shapes(
    robot: &UrdfRobot,
    capsules: &[CapsuleEntry],
    ignore: &[usize],
    merges: &[Merge],
    frames: &[Frame],
    frame_index: &HashMap<String, usize>,
    standing: &[Pose],
    urdf_path: &Path,
    limbs_path: &Path,
) -> Result<Vec<LinkShape>> {
    let mut shapes = Vec::new();
    let mut capsule_links = Vec::new();
    for (k, c) in capsules.iter().enumerate() {
        let field = format!("collision.capsule[{k}]");
        let link = frame_index
            .get(&c.link)
            .copied()
            .filter(|&i| i < robot.links.len())
            .ok_or_else(|| Error::parse(limbs_path, format!("{field}.link"), format!("no link \"{}\" in the URDF", c.link)))?;
        if merges.iter().any(|m| m.into == link || m.links.contains(&link)) {
            return Err(Error::parse(limbs_path, format!("{field}.link"), format!("\"{}\" is in collision.merge: a capsule cannot join a hull", c.link)));
        }
        if !(c.radius > 0.0) || !c.radius.is_finite() {
            return Err(Error::parse(limbs_path, format!("{field}.radius"), format!("must be > 0, got {}", c.radius)));
        }
        let (from, to) = (DVec3::from_array(c.from), DVec3::from_array(c.to));
        if !from.is_finite() || !to.is_finite() {
            return Err(Error::parse(limbs_path, format!("{field}.from"), "end points must be finite"));
        }
        let f = &frames[link];
        let (a, b) = (f.placement.transform_point(from), f.placement.transform_point(to));
        let shape = SharedShape::capsule(a, b, c.radius);
        let (bound_center, bound_radius) = (0.5 * (a + b), 0.5 * (b - a).length() + c.radius);
        let (box_center, box_half) = local_box(&shape);
        shapes.push(LinkShape {
            link,
            body: f.body,
            placement: Pose::IDENTITY,
            kind: ShapeKind::Capsule { a, b, radius: c.radius },
            shape,
            bound_center,
            bound_radius,
            box_center,
            box_half,
            origin: "capsule".into(),
        });
        capsule_links.push(link);
    }

    let mut meshes = MeshCache { urdf_path, points: HashMap::new() };
    let in_merge = |li: usize| merges.iter().any(|m| m.into == li || m.links.contains(&li));
    for (li, link) in robot.links.iter().enumerate() {
        if capsule_links.contains(&li) || ignore.contains(&li) || in_merge(li) {
            continue;
        }
        let f = &frames[li];
        debug_assert_eq!(f.name, link.name);
        for (k, col) in link.collisions.iter().enumerate() {
            let field = format!("link[{}].collision[{k}]", link.name);
            let placement = f.placement * col.origin;
            let (shape, origin) = match &col.geometry {
                UrdfGeometry::Box { size } => (SharedShape::cuboid(size.x * 0.5, size.y * 0.5, size.z * 0.5), "box".to_string()),
                UrdfGeometry::Sphere { radius } => (SharedShape::ball(*radius), "sphere".into()),
                // parry's cylinder and capsule are along y; URDF's along z.
                UrdfGeometry::Cylinder { radius, length } => (SharedShape::cylinder(length * 0.5, *radius), "cylinder".into()),
                UrdfGeometry::Capsule { radius, length } => (SharedShape::capsule_y(length * 0.5, *radius), "capsule".into()),
                UrdfGeometry::Mesh { filename, scale } => {
                    let (file, pts) = meshes.get(filename, &field)?;
                    let pts: Vec<DVec3> = pts.iter().map(|p| *p * *scale).collect();
                    let hull = SharedShape::convex_hull(&pts).ok_or_else(|| {
                        Error::parse(urdf_path, format!("{field}.geometry.mesh"), format!("{}: no convex hull (degenerate or empty mesh)", file.display()))
                    })?;
                    (hull, file.display().to_string())
                }
            };
            let placement = match &col.geometry {
                UrdfGeometry::Cylinder { .. } | UrdfGeometry::Capsule { .. } => {
                    placement * Pose::from_rotation(DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2))
                }
                _ => placement,
            };
            shapes.push(convex_shape(li, f.body, placement, shape, origin));
        }
    }

    // Merged hulls: every element of the `into` link and of its merged links, placed in the
    // `into` link's frame as at the standing configuration, then one hull in that frame.
    let frame_pose = |li: usize| standing[frames[li].body] * frames[li].placement;
    for (k, m) in merges.iter().enumerate() {
        let merge_field = format!("collision.merge[{k}]");
        let t_into_world = frame_pose(m.into).inverse();
        let mut pts = Vec::new();
        for &li in std::iter::once(&m.into).chain(&m.links) {
            let t_into_link = t_into_world * frame_pose(li);
            for (c, col) in robot.links[li].collisions.iter().enumerate() {
                let field = format!("link[{}].collision[{c}]", robot.links[li].name);
                pts.extend(element_points(col, &field, &mut meshes, limbs_path, &merge_field)?.into_iter().map(|p| t_into_link.transform_point(p)));
            }
        }
        let into_name = &robot.links[m.into].name;
        let hull = SharedShape::convex_hull(&pts).ok_or_else(|| {
            Error::parse(limbs_path, merge_field.clone(), format!("no convex hull of \"{into_name}\" and its merged links (no collision geometry, or all of it flat)"))
        })?;
        let origin = format!("hull of {into_name} and {} merged links", m.links.len());
        shapes.push(convex_shape(m.into, frames[m.into].body, frames[m.into].placement, hull, origin));
    }
    shapes.sort_by_key(|s| (s.body, s.link));
    Ok(shapes)
}

/// All vertex positions of a mesh file (STL, DAE, OBJ), in the file's units converted to
/// metres where the format says so (COLLADA `<unit>`).
pub fn read_mesh_points(file: &Path) -> Result<Vec<DVec3>> {
    let scene = mesh_loader::Loader::default().load(file).map_err(|e| Error::io(file, e))?;
    let pts: Vec<DVec3> = scene
        .meshes
        .iter()
        .flat_map(|m| m.vertices.iter().map(|v| DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)))
        .collect();
    if pts.is_empty() {
        return Err(Error::parse(file, "mesh", "has no vertices"));
    }
    Ok(pts)
}
