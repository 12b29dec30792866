//! URDF reading: the XML into plain records, every attribute checked and named on error.
//!
//! Only what the planner needs is read: links (inertial, collision), joints (type, parent,
//! child, origin, axis, limits). Visual elements are ignored here (the viewer reads them).
//! Mimic joints are read as independent joints, as Pinocchio does by default.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::math::{pose_from_xyz_rpy, DMat3, DVec3, Pose, MAX_ANGLE_RAD, MAX_LENGTH_M};

#[derive(Debug, Clone)]
pub struct UrdfRobot {
    pub name: String,
    pub links: Vec<UrdfLink>,
    pub joints: Vec<UrdfJoint>,
}

#[derive(Debug, Clone)]
pub struct UrdfLink {
    pub name: String,
    pub inertial: Option<UrdfInertial>,
    pub collisions: Vec<UrdfCollision>,
}

#[derive(Debug, Clone, Copy)]
pub struct UrdfInertial {
    /// `T_link_com`: the inertial frame in the link frame.
    pub origin: Pose,
    pub mass: f64,
    /// The rotational inertia about the centre of mass, in the inertial frame's axes (kg m²;
    /// zero when the link gives no `<inertia>`). Physics exports need it; the planner does not.
    pub inertia: DMat3,
}

#[derive(Debug, Clone)]
pub struct UrdfCollision {
    pub origin: Pose,
    pub geometry: UrdfGeometry,
}

#[derive(Debug, Clone)]
pub enum UrdfGeometry {
    Box { size: DVec3 },
    Sphere { radius: f64 },
    /// Along the z axis of its origin frame, centred.
    Cylinder { radius: f64, length: f64 },
    /// Along the z axis of its origin frame, centred; `length` excludes the caps.
    Capsule { radius: f64, length: f64 },
    Mesh { filename: String, scale: DVec3 },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UrdfJointType {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
}

#[derive(Debug, Clone)]
pub struct UrdfJoint {
    pub name: String,
    pub kind: UrdfJointType,
    pub parent: String,
    pub child: String,
    /// `T_parent_joint` at q = 0.
    pub origin: Pose,
    /// Unit axis in the joint frame.
    pub axis: DVec3,
    pub lower: f64,
    pub upper: f64,
}

/// Reads and parses a URDF file.
pub fn read_urdf(path: &Path) -> Result<UrdfRobot> {
    let text = crate::error::read_text(path)?;
    parse_urdf(&text, path)
}

/// Parses URDF text; `path` is used in error messages only.
pub fn parse_urdf(text: &str, path: &Path) -> Result<UrdfRobot> {
    let doc = roxmltree::Document::parse(text)
        .map_err(|e| Error::parse(path, "xml", e.to_string()))?;
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(Error::parse(path, "robot", format!("root element is <{}>, expected <robot>", robot.tag_name().name())));
    }
    let name = robot.attribute("name").unwrap_or("robot").to_string();
    let mut links = Vec::new();
    let mut joints = Vec::new();
    for node in robot.children().filter(|n| n.is_element()) {
        match node.tag_name().name() {
            "link" => links.push(parse_link(node, path)?),
            "joint" => joints.push(parse_joint(node, path)?),
            _ => {}
        }
    }
    if links.is_empty() {
        return Err(Error::parse(path, "robot", "no <link> elements"));
    }
    let mut seen = std::collections::HashSet::new();
    for l in &links {
        if !seen.insert(l.name.as_str()) {
            return Err(Error::parse(path, format!("link[{}]", l.name), "duplicate link name"));
        }
    }
    seen.clear();
    for j in &joints {
        if !seen.insert(j.name.as_str()) {
            return Err(Error::parse(path, format!("joint[{}]", j.name), "duplicate joint name"));
        }
    }
    Ok(UrdfRobot { name, links, joints })
}

fn required_attr<'a>(node: roxmltree::Node<'a, '_>, attr: &str, field: &str, path: &Path) -> Result<&'a str> {
    node.attribute(attr)
        .ok_or_else(|| Error::parse(path, field, format!("<{}> has no `{}` attribute", node.tag_name().name(), attr)))
}

fn parse_floats(s: &str, n: usize, field: &str, path: &Path) -> Result<Vec<f64>> {
    let vals: std::result::Result<Vec<f64>, _> = s.split_whitespace().map(str::parse::<f64>).collect();
    match vals {
        Ok(v) if v.len() == n && v.iter().all(|x| x.is_finite()) => Ok(v),
        Ok(v) if v.len() != n => Err(Error::parse(path, field, format!("expected {n} numbers, got {} (\"{s}\")", v.len()))),
        _ => Err(Error::parse(path, field, format!("expected {n} finite numbers, got \"{s}\""))),
    }
}

fn parse_vec3_attr(node: roxmltree::Node, attr: &str, default: DVec3, field: &str, path: &Path) -> Result<DVec3> {
    match node.attribute(attr) {
        None => Ok(default),
        Some(s) => {
            let v = parse_floats(s, 3, &format!("{field}.{attr}"), path)?;
            Ok(DVec3::new(v[0], v[1], v[2]))
        }
    }
}

/// `v` when every component is within ±`max`, else an error naming the field and the range.
fn within(v: DVec3, max: f64, unit: &str, field: &str, path: &Path) -> Result<DVec3> {
    if v.abs().max_element() <= max {
        Ok(v)
    } else {
        Err(Error::parse(path, field, format!("{} is out of range: each component must be within ±{max:e} {unit}", fmt_vec(v))))
    }
}

fn fmt_vec(v: DVec3) -> String {
    format!("[{}, {}, {}]", v.x, v.y, v.z)
}

fn parse_scalar_attr(node: roxmltree::Node, attr: &str, field: &str, path: &Path) -> Result<f64> {
    let s = required_attr(node, attr, field, path)?;
    let v = parse_floats(s, 1, &format!("{field}.{attr}"), path)?;
    Ok(v[0])
}

fn parse_origin(parent: roxmltree::Node, field: &str, path: &Path) -> Result<Pose> {
    match child(parent, "origin") {
        None => Ok(Pose::IDENTITY),
        Some(o) => {
            let f = format!("{field}.origin");
            let xyz = within(parse_vec3_attr(o, "xyz", DVec3::ZERO, &f, path)?, MAX_LENGTH_M, "m", &format!("{f}.xyz"), path)?;
            let rpy = within(parse_vec3_attr(o, "rpy", DVec3::ZERO, &f, path)?, MAX_ANGLE_RAD, "rad", &format!("{f}.rpy"), path)?;
            Ok(pose_from_xyz_rpy(xyz, rpy))
        }
    }
}

fn child<'a, 'b>(node: roxmltree::Node<'a, 'b>, tag: &str) -> Option<roxmltree::Node<'a, 'b>> {
    node.children().find(|n| n.is_element() && n.tag_name().name() == tag)
}

fn parse_link(node: roxmltree::Node, path: &Path) -> Result<UrdfLink> {
    let name = required_attr(node, "name", "link", path)?.to_string();
    let field = format!("link[{name}]");
    let inertial = match child(node, "inertial") {
        None => None,
        Some(i) => {
            let f = format!("{field}.inertial");
            let origin = parse_origin(i, &f, path)?;
            let mass_node = child(i, "mass").ok_or_else(|| Error::parse(path, &f, "<inertial> has no <mass>"))?;
            let mass = parse_scalar_attr(mass_node, "value", &format!("{f}.mass"), path)?;
            if mass < 0.0 {
                return Err(Error::parse(path, format!("{f}.mass"), format!("mass {mass} is negative")));
            }
            // Any real body is far lighter; the bound keeps the COM sums finite.
            if mass > MAX_MASS_KG {
                return Err(Error::parse(path, format!("{f}.mass"), format!("mass {mass} is out of range (at most {MAX_MASS_KG:e} kg)")));
            }
            let inertia = match child(i, "inertia") {
                None => DMat3::ZERO,
                Some(n) => parse_inertia(n, &format!("{f}.inertia"), path)?,
            };
            Some(UrdfInertial { origin, mass, inertia })
        }
    };
    let mut collisions = Vec::new();
    for (k, c) in node.children().filter(|n| n.is_element() && n.tag_name().name() == "collision").enumerate() {
        let f = format!("{field}.collision[{k}]");
        let origin = parse_origin(c, &f, path)?;
        let g = child(c, "geometry").ok_or_else(|| Error::parse(path, &f, "<collision> has no <geometry>"))?;
        let shape = g.children().find(|n| n.is_element()).ok_or_else(|| Error::parse(path, format!("{f}.geometry"), "empty <geometry>"))?;
        let gf = format!("{f}.geometry.{}", shape.tag_name().name());
        let positive = |v: f64, what: &str| -> Result<f64> {
            if v > 0.0 && v <= MAX_LENGTH_M {
                Ok(v)
            } else {
                Err(Error::parse(path, format!("{gf}.{what}"), format!("must be > 0 and at most {MAX_LENGTH_M:e} m, got {v}")))
            }
        };
        let geometry = match shape.tag_name().name() {
            "box" => {
                let s = parse_vec3_attr(shape, "size", DVec3::NAN, &gf, path)?;
                if !s.is_finite() {
                    return Err(Error::parse(path, &gf, "<box> has no `size` attribute"));
                }
                if s.min_element() <= 0.0 || s.max_element() > MAX_LENGTH_M {
                    return Err(Error::parse(path, format!("{gf}.size"), format!("all sizes must be > 0 and at most {MAX_LENGTH_M:e} m")));
                }
                UrdfGeometry::Box { size: s }
            }
            "sphere" => UrdfGeometry::Sphere { radius: positive(parse_scalar_attr(shape, "radius", &gf, path)?, "radius")? },
            "cylinder" => UrdfGeometry::Cylinder {
                radius: positive(parse_scalar_attr(shape, "radius", &gf, path)?, "radius")?,
                length: positive(parse_scalar_attr(shape, "length", &gf, path)?, "length")?,
            },
            "capsule" => UrdfGeometry::Capsule {
                radius: positive(parse_scalar_attr(shape, "radius", &gf, path)?, "radius")?,
                length: positive(parse_scalar_attr(shape, "length", &gf, path)?, "length")?,
            },
            "mesh" => UrdfGeometry::Mesh {
                filename: required_attr(shape, "filename", &gf, path)?.to_string(),
                scale: mesh_scale(parse_vec3_attr(shape, "scale", DVec3::ONE, &gf, path)?, &format!("{gf}.scale"), path)?,
            },
            other => return Err(Error::parse(path, &gf, format!("unknown geometry <{other}>"))),
        };
        collisions.push(UrdfCollision { origin, geometry });
    }
    Ok(UrdfLink { name, inertial, collisions })
}

/// `<inertia ixx ixy ixz iyy iyz izz>` as a symmetric matrix (absent attributes are 0), each
/// entry within `MAX_MASS_KG` × `MAX_LENGTH_M`² so that the merged sums stay finite.
fn parse_inertia(node: roxmltree::Node, field: &str, path: &Path) -> Result<DMat3> {
    let max = MAX_MASS_KG * MAX_LENGTH_M * MAX_LENGTH_M;
    let mut v = [0.0f64; 6];
    for (k, attr) in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"].iter().enumerate() {
        if node.attribute(*attr).is_some() {
            let x = parse_scalar_attr(node, attr, field, path)?;
            if x.abs() > max {
                return Err(Error::parse(path, format!("{field}.{attr}"), format!("{x} is out of range (at most {max:e} kg m²)")));
            }
            v[k] = x;
        }
    }
    let [xx, xy, xz, yy, yz, zz] = v;
    Ok(DMat3::from_cols(DVec3::new(xx, xy, xz), DVec3::new(xy, yy, yz), DVec3::new(xz, yz, zz)))
}

/// The heaviest link mass accepted, in kg.
pub const MAX_MASS_KG: f64 = 1e6;

/// A mesh's scale: each factor non-zero and at most 1e6 in magnitude (1e6 turns micrometre
/// units into metres; a larger one only makes a mesh beyond `MAX_LENGTH_M`).
fn mesh_scale(s: DVec3, field: &str, path: &Path) -> Result<DVec3> {
    if s.abs().min_element() > 0.0 && s.abs().max_element() <= 1e6 {
        Ok(s)
    } else {
        Err(Error::parse(path, field, format!("{} is out of range: each factor must be non-zero and within ±1e6", fmt_vec(s))))
    }
}

fn parse_joint(node: roxmltree::Node, path: &Path) -> Result<UrdfJoint> {
    let name = required_attr(node, "name", "joint", path)?.to_string();
    let field = format!("joint[{name}]");
    let kind = match required_attr(node, "type", &field, path)? {
        "revolute" => UrdfJointType::Revolute,
        "continuous" => UrdfJointType::Continuous,
        "prismatic" => UrdfJointType::Prismatic,
        "fixed" => UrdfJointType::Fixed,
        other => {
            return Err(Error::parse(path, format!("{field}.type"), format!("unsupported joint type \"{other}\" (revolute, continuous, prismatic, fixed)")))
        }
    };
    let link_of = |tag: &str| -> Result<String> {
        let n = child(node, tag).ok_or_else(|| Error::parse(path, &field, format!("<joint> has no <{tag}>")))?;
        Ok(required_attr(n, "link", &format!("{field}.{tag}"), path)?.to_string())
    };
    let parent = link_of("parent")?;
    let child_link = link_of("child")?;
    let origin = parse_origin(node, &field, path)?;
    let axis = match child(node, "axis") {
        None => DVec3::X, // URDF default
        Some(a) => parse_vec3_attr(a, "xyz", DVec3::X, &format!("{field}.axis"), path)?,
    };
    let (mut lower, mut upper) = (f64::NEG_INFINITY, f64::INFINITY);
    if kind != UrdfJointType::Fixed {
        if axis.length() < 1e-9 {
            return Err(Error::parse(path, format!("{field}.axis"), "axis has zero length"));
        }
        if matches!(kind, UrdfJointType::Revolute | UrdfJointType::Prismatic) {
            let lim = child(node, "limit")
                .ok_or_else(|| Error::parse(path, &field, "a revolute or prismatic joint needs <limit lower upper>"))?;
            let f = format!("{field}.limit");
            lower = lim.attribute("lower").map(|s| parse_floats(s, 1, &format!("{f}.lower"), path)).transpose()?.map_or(0.0, |v| v[0]);
            upper = lim.attribute("upper").map(|s| parse_floats(s, 1, &format!("{f}.upper"), path)).transpose()?.map_or(0.0, |v| v[0]);
            if lower > upper {
                return Err(Error::parse(path, f, format!("lower {lower} > upper {upper}")));
            }
            let (max, unit) = if kind == UrdfJointType::Revolute { (MAX_ANGLE_RAD, "rad") } else { (MAX_LENGTH_M, "m") };
            for (name, v) in [("lower", lower), ("upper", upper)] {
                if v.abs() > max {
                    return Err(Error::parse(path, format!("{f}.{name}"), format!("{v} is out of range (within ±{max:e} {unit})")));
                }
            }
        }
    }
    Ok(UrdfJoint { name, kind, parent, child: child_link, origin, axis: axis.normalize_or(DVec3::X), lower, upper })
}

/// Resolves a URDF mesh reference (`package://pkg/rest`, `file://...`, or a path relative to
/// the URDF's folder) to a file. `package://` is looked up in the URDF's ancestor folders:
/// an ancestor named `pkg`, or an ancestor holding `pkg/` or `share/pkg/`.
pub fn resolve_mesh_path(filename: &str, urdf_path: &Path) -> Option<PathBuf> {
    let urdf_dir = urdf_path.parent().unwrap_or(Path::new("."));
    if let Some(rest) = filename.strip_prefix("package://") {
        let (pkg, rel) = rest.split_once('/')?;
        for anc in urdf_dir.ancestors() {
            let candidates = [
                (anc.file_name().map(|n| n == pkg).unwrap_or(false)).then(|| anc.join(rel)),
                Some(anc.join(pkg).join(rel)),
                Some(anc.join("share").join(pkg).join(rel)),
            ];
            for c in candidates.into_iter().flatten() {
                if c.is_file() {
                    return Some(c);
                }
            }
        }
        None
    } else if let Some(rest) = filename.strip_prefix("file://") {
        let p = PathBuf::from(rest);
        p.is_file().then_some(p)
    } else {
        let p = Path::new(filename);
        let p = if p.is_absolute() { p.to_path_buf() } else { urdf_dir.join(p) };
        p.is_file().then_some(p)
    }
}
