//! The humanoid model: a kinematic tree with a floating root, joint limits, masses, collision
//! shapes and the limb map.
//!
//! Built from a URDF and a limb map. Fixed joints are merged at load time, so the tree has one
//! *body* per moving joint plus the root body; every URDF link survives as a *frame* (a body
//! plus a fixed placement), and so do the four end-effector frames `left_hand`, `right_hand`,
//! `left_foot`, `right_foot`.
//!
//! Configuration layout (`q`, length `nq = 7 + joints.len()`):
//! `[x, y, z, qx, qy, qz, qw, joint_0, joint_1, ...]` — the root position in the world, the
//! root orientation as a unit quaternion (x, y, z, w: Pinocchio's free-flyer order), then one
//! value per moving joint in `joints` order (radians or metres).

mod builtin;
mod geometry;
pub mod limbs;
pub mod urdf;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

pub(crate) use builtin::builtin_files;
pub use builtin::BUILTIN_MODELS;
pub use geometry::{read_mesh_points, LinkShape, ShapeKind};
use limbs::LimbMapFile;
use urdf::{UrdfJointType, UrdfRobot};

use crate::error::{Error, Result};
use crate::math::{pose_from_xyz_rpy, DMat3, DQuat, DVec2, DVec3, Pose};

/// Index of the first joint value in `q`.
pub const ROOT_NQ: usize = 7;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LimbName {
    LeftArm,
    RightArm,
    LeftLeg,
    RightLeg,
}

impl LimbName {
    pub const ALL: [LimbName; 4] = [LimbName::LeftArm, LimbName::RightArm, LimbName::LeftLeg, LimbName::RightLeg];
    pub fn as_str(self) -> &'static str {
        match self {
            LimbName::LeftArm => "left_arm",
            LimbName::RightArm => "right_arm",
            LimbName::LeftLeg => "left_leg",
            LimbName::RightLeg => "right_leg",
        }
    }
    /// The canonical end-effector frame name.
    pub fn end_frame_name(self) -> &'static str {
        match self {
            LimbName::LeftArm => "left_hand",
            LimbName::RightArm => "right_hand",
            LimbName::LeftLeg => "left_foot",
            LimbName::RightLeg => "right_foot",
        }
    }
    pub fn parse(s: &str) -> Option<LimbName> {
        LimbName::ALL.into_iter().find(|l| l.as_str() == s)
    }
    pub fn is_leg(self) -> bool {
        matches!(self, LimbName::LeftLeg | LimbName::RightLeg)
    }
}

/// Which IK solves a limb (see the `ik` module).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IkKind {
    Arm7,
    Leg7,
    Leg6,
    Arm5,
    Numeric,
}

impl IkKind {
    pub fn parse(s: &str) -> Option<IkKind> {
        Some(match s {
            "arm7" => IkKind::Arm7,
            "leg7" => IkKind::Leg7,
            "leg6" => IkKind::Leg6,
            "arm5" => IkKind::Arm5,
            "numeric" => IkKind::Numeric,
            _ => return None,
        })
    }
    pub fn as_str(self) -> &'static str {
        match self {
            IkKind::Arm7 => "arm7",
            IkKind::Leg7 => "leg7",
            IkKind::Leg6 => "leg6",
            IkKind::Arm5 => "arm5",
            IkKind::Numeric => "numeric",
        }
    }
    fn dof(self) -> Option<usize> {
        match self {
            IkKind::Arm7 | IkKind::Leg7 => Some(7),
            IkKind::Leg6 => Some(6),
            IkKind::Arm5 => Some(5),
            IkKind::Numeric => None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Prismatic,
}

/// A moving joint. Joint `j` moves body `j + 1`.
#[derive(Debug, Clone)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// The body this joint hangs from (0 = root).
    pub parent_body: usize,
    /// `T_parentbody_joint` at q = 0.
    pub origin: Pose,
    /// Unit axis, in the joint (= child body) frame.
    pub axis: DVec3,
    pub lower: f64,
    pub upper: f64,
}

/// A rigid body of the merged tree: its mass and centre of mass (merged over fixed links).
#[derive(Debug, Clone)]
pub struct Body {
    /// The URDF link that the body's frame is (the moving joint's child, or the root link).
    pub name: String,
    pub parent: Option<usize>,
    pub mass: f64,
    /// Centre of mass in the body frame (zero if massless).
    pub com: DVec3,
    /// Rotational inertia about `com`, in the body frame's axes (kg m²), merged over the
    /// body's fixed links by the parallel-axis theorem (as Pinocchio merges them).
    pub inertia: DMat3,
}

/// A named frame: a body plus a fixed placement `T_body_frame`.
#[derive(Debug, Clone)]
pub struct Frame {
    pub name: String,
    pub body: usize,
    pub placement: Pose,
}

/// Three consecutive revolute joints with intersecting axes, limited together by swing–twist.
#[derive(Debug, Clone)]
pub struct BallLimit {
    /// Shared with the violations that name it, so that reporting one allocates nothing.
    pub name: std::sync::Arc<str>,
    /// Joint indices (into `Humanoid::joints`), proximal first.
    pub joints: [usize; 3],
    /// Rotation of the distal body relative to the first joint's parent body at q = 0
    /// (`R_parent_distal(0)`); the ball's rotation is `R_parent_distal(q)·rest⁻¹`.
    pub rest: DQuat,
    /// Unit twist axis (bone direction at q = 0), in the first joint's parent body frame.
    pub twist_axis: DVec3,
    /// Unit swing reference axes, perpendicular to `twist_axis`, same frame.
    pub swing_x: DVec3,
    pub swing_y: DVec3,
    /// Elliptic cone half-axes, radians: [+x, −x, +y, −y].
    pub swing: [f64; 4],
    /// Twist range, radians.
    pub twist: [f64; 2],
    /// tan(twist/2) of the range ends, and cos(smallest swing half-axis / 2): the limit test's
    /// fast path (no trigonometry for postures well inside).
    pub twist_tan_half: [f64; 2],
    pub swing_inner_cos_half: f64,
}

#[derive(Debug, Clone)]
pub struct Limb {
    pub name: LimbName,
    /// Joint indices, base to tip.
    pub joints: Vec<usize>,
    pub ik: IkKind,
    /// Frame index of the base (the parent link of the first joint).
    pub base_frame: usize,
    /// Frame index of the end effector (`left_hand`, ...).
    pub end_frame: usize,
    pub balls: Vec<BallLimit>,
    /// Feet only: the sole rectangle [length along x, width along y], centred on the end frame.
    pub sole_size: Option<DVec2>,
}

impl Limb {
    /// A leg's sole rectangle [length, width]. The loader refuses a leg without one, so for a
    /// leg this is `sole_size` itself; an arm has none (zero).
    pub fn sole(&self) -> DVec2 {
        debug_assert!(!self.name.is_leg() || self.sole_size.is_some(), "a leg always has a sole (loader)");
        self.sole_size.unwrap_or(DVec2::ZERO)
    }
}

/// Why a link pair is left out of self-collision checks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkipReason {
    /// The bodies are adjacent in the tree of bodies that carry geometry (they meet at a joint).
    Adjacent,
    /// Declared in the limb map's `collision.allow`.
    Allowed,
}

impl SkipReason {
    pub fn as_str(self) -> &'static str {
        match self {
            SkipReason::Adjacent => "adjacent",
            SkipReason::Allowed => "allowed",
        }
    }
}

/// A link pair never checked for self-collision.
#[derive(Debug, Clone, PartialEq)]
pub struct SkippedPair {
    /// Frame indices of the two URDF links, `link_a < link_b`.
    pub link_a: usize,
    pub link_b: usize,
    pub reason: SkipReason,
    /// Whether the pair overlaps at the standing configuration (what a check would refuse).
    pub overlapping: bool,
}

/// Where a model came from, so that a plan file can name it.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelSource {
    Builtin(String),
    Files { urdf: PathBuf, limbs: PathBuf },
}

/// A humanoid ready for kinematics and validity. Immutable after loading (`crate::load`:
/// [`Humanoid::builtin`], [`Humanoid::from_files`], [`Humanoid::build`]).
#[derive(Debug, Clone)]
pub struct Humanoid {
    /// Short name (the limb map's `model`, else the URDF's robot name).
    pub name: String,
    /// One line about the model (the limb map's `description`), possibly empty.
    pub description: String,
    pub source: ModelSource,
    pub joints: Vec<Joint>,
    pub bodies: Vec<Body>,
    pub frames: Vec<Frame>,
    frame_index: HashMap<String, usize>,
    joint_index: HashMap<String, usize>,
    /// In `LimbName::ALL` order.
    pub limbs: [Limb; 4],
    pub total_mass: f64,
    /// Collision shapes, grouped by body.
    pub shapes: Vec<LinkShape>,
    /// Link-name pairs from the limb map: never / always checked for self-collision.
    pub collision_allow: Vec<(usize, usize)>,
    pub collision_check: Vec<(usize, usize)>,
    /// The default standing configuration (feet flat on z = 0, root above their midpoint).
    pub standing: Vec<f64>,
    /// Shape index pairs (`a < b`) checked for self-collision, built once by
    /// [`crate::collision::self_collision_pairs`].
    pub self_collision_pairs: Vec<(usize, usize)>,
    /// Link pairs (frame indices, `a < b`) on different bodies that are never checked, and
    /// why: what an SRDF's `disable_collisions` would list.
    pub skipped_self_pairs: Vec<SkippedPair>,
    /// Moving joints between a `collision.merge` link and the link it merges into: the hull
    /// holds them at their standing values.
    pub merged_joints: Vec<usize>,
    /// The joints' data FK needs, packed contiguously (derived from `joints`).
    pub(crate) kin: Vec<KinJoint>,
}

/// What FK needs of a joint, packed (the `Joint` records carry names and limits too); the
/// FK step itself is `kinematics`'.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KinJoint {
    pub(crate) origin_rot: DQuat,
    pub(crate) origin_trans: DVec3,
    pub(crate) axis: DVec3,
    pub(crate) parent: u32,
    /// 0, 1, 2: revolute about x, y, z (one sine-cosine, a sparse product); 3: other axis;
    /// 4: prismatic.
    pub(crate) code: u8,
}

impl KinJoint {
    pub(crate) fn new(j: &Joint) -> KinJoint {
        let a = j.axis;
        let code = match j.kind {
            JointKind::Prismatic => 4,
            JointKind::Revolute if a == DVec3::X => 0,
            JointKind::Revolute if a == DVec3::Y => 1,
            JointKind::Revolute if a == DVec3::Z => 2,
            JointKind::Revolute => 3,
        };
        KinJoint { origin_rot: j.origin.rotation, origin_trans: j.origin.translation, axis: a, parent: j.parent_body as u32, code }
    }
}

/// What [`Humanoid::assemble`] resolved that the shapes are built from: the links left out
/// of collision and the `collision.merge` groups.
pub(crate) struct Assembly {
    ignore: Vec<usize>,
    merges: Vec<geometry::Merge>,
}

impl Humanoid {
    /// The model's records from parsed parts, every field checked: the merged tree, masses,
    /// limbs and their ball limits, the collision lists. What loading needs kinematics and
    /// collision for is left to it (`crate::load`: the standing pose, the shapes placed as
    /// they stand, the self-collision pairs); `standing`, `shapes` and the pair lists are
    /// empty here.
    pub(crate) fn assemble(robot: &UrdfRobot, map: &LimbMapFile, urdf_path: &Path, limbs_path: &Path) -> Result<(Humanoid, Assembly)> {
        let model_err = |m: String| Error::Model { model: robot.name.clone(), message: m };
        let lerr = |field: String, m: String| Error::parse(limbs_path, field, m);

        // --- the tree: find the root, merge fixed joints, order bodies depth-first.
        let link_idx: HashMap<&str, usize> = robot.links.iter().enumerate().map(|(i, l)| (l.name.as_str(), i)).collect();
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
        let mut has_parent = vec![false; robot.links.len()];
        for (ji, j) in robot.joints.iter().enumerate() {
            let p = *link_idx.get(j.parent.as_str()).ok_or_else(|| {
                Error::parse(urdf_path, format!("joint[{}].parent", j.name), format!("unknown link \"{}\"", j.parent))
            })?;
            let c = *link_idx.get(j.child.as_str()).ok_or_else(|| {
                Error::parse(urdf_path, format!("joint[{}].child", j.name), format!("unknown link \"{}\"", j.child))
            })?;
            if has_parent[c] {
                return Err(Error::parse(urdf_path, format!("joint[{}].child", j.name), format!("link \"{}\" has two parent joints", j.child)));
            }
            has_parent[c] = true;
            children[p].push(ji);
        }
        let roots: Vec<usize> = (0..robot.links.len()).filter(|&i| !has_parent[i]).collect();
        if roots.len() != 1 {
            let names: Vec<&str> = roots.iter().map(|&i| robot.links[i].name.as_str()).collect();
            return Err(model_err(format!("the URDF must be one tree with one root link; root links: {names:?}")));
        }
        let root_link = roots[0];
        if let Some(r) = &map.root {
            if *r != robot.links[root_link].name {
                return Err(lerr("root".into(), format!("is \"{r}\" but the URDF's root link is \"{}\"", robot.links[root_link].name)));
            }
        }

        // Depth-first over links, children in URDF order (as Pinocchio): bodies are created in
        // that order, so parents precede children and joint j moves body j + 1.
        let mut tree = TreeBuilder {
            robot,
            link_idx: &link_idx,
            children: &children,
            joints: Vec::new(),
            bodies: vec![Body { name: robot.links[root_link].name.clone(), parent: None, mass: 0.0, com: DVec3::ZERO, inertia: DMat3::ZERO }],
            frames: Vec::new(),
            link_place: vec![None; robot.links.len()],
        };
        tree.visit(root_link);
        let TreeBuilder { joints, bodies, frames, link_place, .. } = tree;
        // Frames are indexed like URDF links (frame i = link i), which geometry relies on.
        let mut frames_by_link: Vec<Option<Frame>> = vec![None; robot.links.len()];
        for (li, f) in frames {
            frames_by_link[li] = Some(f);
        }
        if let Some(li) = frames_by_link.iter().position(Option::is_none) {
            return Err(model_err(format!("link \"{}\" is not connected to the root link (the joints form a cycle)", robot.links[li].name)));
        }
        let frames: Vec<Frame> = frames_by_link.into_iter().flatten().collect();

        // --- masses: merge each link's inertial into its body.
        let bodies = merge_masses(robot, bodies, &link_place);
        let total_mass: f64 = bodies.iter().map(|b| b.mass).sum();
        if !(total_mass > 0.0) {
            return Err(model_err("total mass is zero: the URDF needs <inertial> masses for balance".into()));
        }

        let mut frame_index: HashMap<String, usize> = frames.iter().enumerate().map(|(i, f)| (f.name.clone(), i)).collect();
        let joint_index: HashMap<String, usize> = joints.iter().enumerate().map(|(i, j)| (j.name.clone(), i)).collect();

        // --- limbs.
        let entries = [&map.limbs.left_arm, &map.limbs.right_arm, &map.limbs.left_leg, &map.limbs.right_leg];
        let mut limbs_out: Vec<Limb> = Vec::with_capacity(4);
        let mut frames = frames;
        for (name, e) in LimbName::ALL.into_iter().zip(entries) {
            let f = format!("limbs.{}", name.as_str());
            let ik = IkKind::parse(&e.ik)
                .ok_or_else(|| lerr(format!("{f}.ik"), format!("unknown IK kind \"{}\" (arm7, leg7, leg6, arm5, numeric)", e.ik)))?;
            if e.joints.is_empty() {
                return Err(lerr(format!("{f}.joints"), "is empty".into()));
            }
            if let Some(n) = ik.dof() {
                if e.joints.len() != n {
                    return Err(lerr(format!("{f}.joints"), format!("ik \"{}\" needs {n} joints, got {}", e.ik, e.joints.len())));
                }
            }
            let mut jidx = Vec::new();
            for (k, jn) in e.joints.iter().enumerate() {
                let j = *joint_index.get(jn).ok_or_else(|| lerr(format!("{f}.joints[{k}]"), format!("no moving joint \"{jn}\" in the URDF")))?;
                if jidx.contains(&j) {
                    return Err(lerr(format!("{f}.joints[{k}]"), format!("joint \"{jn}\" listed twice")));
                }
                jidx.push(j);
            }
            // The joints must form a chain: each joint's parent body is the previous joint's body
            // (or a fixed descendant of it — merged, so the same body).
            for w in 1..jidx.len() {
                if joints[jidx[w]].parent_body != jidx[w - 1] + 1 {
                    return Err(lerr(format!("{f}.joints[{w}]"), format!("\"{}\" is not the child of \"{}\": the joints must form a chain", e.joints[w], e.joints[w - 1])));
                }
            }
            if matches!(ik, IkKind::Arm7 | IkKind::Leg7 | IkKind::Leg6 | IkKind::Arm5)
                && jidx.iter().any(|&j| joints[j].kind != JointKind::Revolute)
            {
                return Err(lerr(format!("{f}.ik"), "analytic IK kinds need revolute joints only".into()));
            }
            let base_frame = *frame_index.get(&e.base).ok_or_else(|| lerr(format!("{f}.base"), format!("no link \"{}\" in the URDF", e.base)))?;
            if frames[base_frame].body != joints[jidx[0]].parent_body {
                return Err(lerr(format!("{f}.base"), format!("\"{}\" is not the parent link of the first joint \"{}\"", e.base, e.joints[0])));
            }
            let end_link = *frame_index.get(&e.end).ok_or_else(|| lerr(format!("{f}.end"), format!("no link \"{}\" in the URDF", e.end)))?;
            if frames[end_link].body != *jidx.last().unwrap() + 1 {
                return Err(lerr(format!("{f}.end"), format!("\"{}\" is not moved rigidly by the last joint \"{}\"", e.end, e.joints.last().unwrap())));
            }
            let offset = pose_from_xyz_rpy(
                DVec3::from_array(e.end_offset_xyz.unwrap_or([0.0; 3])),
                DVec3::from_array(e.end_offset_rpy.unwrap_or([0.0; 3])),
            );
            if !offset.is_finite() {
                return Err(lerr(format!("{f}.end_offset_xyz"), "must be finite".into()));
            }
            let end_frame = frames.len();
            let canonical = name.end_frame_name();
            if frame_index.contains_key(canonical) {
                return Err(model_err(format!("the URDF already has a link named \"{canonical}\", which is reserved for the end-effector frame")));
            }
            frames.push(Frame { name: canonical.to_string(), body: frames[end_link].body, placement: frames[end_link].placement * offset });
            frame_index.insert(canonical.to_string(), end_frame);

            let sole_size = match (name.is_leg(), e.sole_size) {
                (true, Some(s)) if s[0] > 0.0 && s[1] > 0.0 && s[0].is_finite() && s[1].is_finite() => Some(DVec2::from_array(s)),
                (true, Some(_)) => return Err(lerr(format!("{f}.sole_size"), "both sizes must be > 0".into())),
                (true, None) => return Err(lerr(format!("{f}.sole_size"), "a leg needs its sole rectangle".into())),
                (false, Some(_)) => return Err(lerr(format!("{f}.sole_size"), "only legs have a sole".into())),
                (false, None) => None,
            };

            let mut balls = Vec::new();
            for (bi, b) in e.ball.iter().enumerate() {
                let bf = format!("{f}.ball[{bi}]");
                let mut bj = [0usize; 3];
                for k in 0..3 {
                    bj[k] = *joint_index.get(&b.joints[k]).filter(|j| jidx.contains(j)).ok_or_else(|| {
                        lerr(format!("{bf}.joints[{k}]"), format!("\"{}\" is not a joint of this limb", b.joints[k]))
                    })?;
                    if joints[bj[k]].kind != JointKind::Revolute {
                        return Err(lerr(format!("{bf}.joints[{k}]"), "ball joints are made of revolute joints".into()));
                    }
                }
                if joints[bj[1]].parent_body != bj[0] + 1 || joints[bj[2]].parent_body != bj[1] + 1 {
                    return Err(lerr(format!("{bf}.joints"), "the three joints must be consecutive in the chain".into()));
                }
                let t = DVec3::from_array(b.twist_axis);
                let x = DVec3::from_array(b.swing_x_axis);
                if !(t.length() > 1e-9) || !t.is_finite() {
                    return Err(lerr(format!("{bf}.twist_axis"), "must be a non-zero vector".into()));
                }
                let t = t.normalize();
                if !(x.length() > 1e-9) || !x.is_finite() || x.normalize().dot(t).abs() > 1e-6 {
                    return Err(lerr(format!("{bf}.swing_x_axis"), "must be a non-zero vector perpendicular to twist_axis".into()));
                }
                let x = x.normalize();
                if b.swing_deg.iter().any(|&a| !(a > 0.0 && a <= 180.0)) {
                    return Err(lerr(format!("{bf}.swing_deg"), "each half-axis must be in (0, 180] degrees".into()));
                }
                if !(b.twist_deg[0] <= b.twist_deg[1]) || b.twist_deg.iter().any(|a| !(a.abs() <= 180.0)) {
                    return Err(lerr(format!("{bf}.twist_deg"), "must be [low, high] with -180 <= low <= high <= 180".into()));
                }
                // Rest rotation of the distal body relative to the first joint's parent body.
                let rest = joints[bj[0]].origin.rotation * joints[bj[1]].origin.rotation * joints[bj[2]].origin.rotation;
                balls.push(BallLimit {
                    name: b.name.as_str().into(),
                    joints: bj,
                    rest,
                    twist_axis: t,
                    swing_x: x,
                    swing_y: t.cross(x),
                    swing: b.swing_deg.map(f64::to_radians),
                    twist: b.twist_deg.map(f64::to_radians),
                    twist_tan_half: b.twist_deg.map(|d| (0.5 * d.to_radians()).tan()),
                    swing_inner_cos_half: (0.5 * b.swing_deg.iter().cloned().fold(f64::INFINITY, f64::min).to_radians()).cos(),
                });
            }
            limbs_out.push(Limb { name, joints: jidx, ik, base_frame, end_frame, balls, sole_size });
        }
        let limbs: [Limb; 4] = limbs_out.try_into().expect("four limbs");
        for a in 0..4 {
            for b in a + 1..4 {
                if limbs[a].joints.iter().any(|j| limbs[b].joints.contains(j)) {
                    return Err(lerr(format!("limbs.{}.joints", limbs[b].name.as_str()), format!("shares joints with limbs.{}", limbs[a].name.as_str())));
                }
            }
        }

        // --- collision geometry.
        let link_frame = |name: &str, field: String| -> Result<usize> {
            frame_index.get(name).copied().filter(|&i| i < robot.links.len()).ok_or_else(|| lerr(field, format!("no link \"{name}\" in the URDF")))
        };
        let mut ignore = Vec::new();
        for (k, n) in map.collision.ignore.iter().enumerate() {
            ignore.push(link_frame(n, format!("collision.ignore[{k}]"))?);
        }
        let pairs = |list: &Vec<[String; 2]>, key: &str| -> Result<Vec<(usize, usize)>> {
            let mut out = Vec::new();
            for (k, [a, b]) in list.iter().enumerate() {
                let ia = link_frame(a, format!("collision.{key}[{k}][0]"))?;
                let ib = link_frame(b, format!("collision.{key}[{k}][1]"))?;
                out.push((ia.min(ib), ia.max(ib)));
            }
            Ok(out)
        };
        let collision_allow = pairs(&map.collision.allow, "allow")?;
        let collision_check = pairs(&map.collision.check, "check")?;
        let (merges, merged_joints) = resolve_merges(robot, map, &link_frame, &ignore, &joint_index, &limbs, limbs_path)?;

        let kin = joints.iter().map(KinJoint::new).collect();
        let h = Humanoid {
            name: map.model.clone().unwrap_or_else(|| robot.name.clone()),
            description: map.description.clone().unwrap_or_default(),
            source: ModelSource::Files { urdf: urdf_path.to_path_buf(), limbs: limbs_path.to_path_buf() },
            joints,
            bodies,
            frames,
            frame_index,
            joint_index,
            limbs,
            total_mass,
            shapes: Vec::new(),
            collision_allow,
            collision_check,
            standing: Vec::new(),
            self_collision_pairs: Vec::new(),
            skipped_self_pairs: Vec::new(),
            merged_joints,
            kin,
        };
        Ok((h, Assembly { ignore, merges }))
    }

    /// Builds the collision shapes of an assembled model, merged links placed as at
    /// `standing_poses` (the body poses of the standing configuration).
    pub(crate) fn place_shapes(
        &mut self,
        robot: &UrdfRobot,
        map: &LimbMapFile,
        parts: &Assembly,
        standing_poses: &[Pose],
        urdf_path: &Path,
        limbs_path: &Path,
    ) -> Result<()> {
        self.shapes = geometry::build_shapes(
            robot,
            &map.collision.capsule,
            &parts.ignore,
            &parts.merges,
            &self.frames,
            &self.frame_index,
            standing_poses,
            urdf_path,
            limbs_path,
        )?;
        Ok(())
    }

    /// Length of a configuration vector.
    pub fn nq(&self) -> usize {
        ROOT_NQ + self.joints.len()
    }

    /// Degrees of freedom: 6 for the floating root plus one per joint.
    pub fn dof(&self) -> usize {
        6 + self.joints.len()
    }

    pub fn frame(&self, name: &str) -> Option<usize> {
        self.frame_index.get(name).copied()
    }

    pub fn joint(&self, name: &str) -> Option<usize> {
        self.joint_index.get(name).copied()
    }

    pub fn limb(&self, name: LimbName) -> &Limb {
        &self.limbs[name as usize]
    }

    /// Index in `q` of joint `j`.
    #[inline]
    pub fn q_index(j: usize) -> usize {
        ROOT_NQ + j
    }

    /// Lower and upper bounds over `q` (the root's position is unbounded, its quaternion in
    /// [−1, 1]).
    pub fn q_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let mut lo = vec![f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY, -1.0, -1.0, -1.0, -1.0];
        let mut hi = vec![f64::INFINITY, f64::INFINITY, f64::INFINITY, 1.0, 1.0, 1.0, 1.0];
        lo.extend(self.joints.iter().map(|j| j.lower));
        hi.extend(self.joints.iter().map(|j| j.upper));
        (lo, hi)
    }

    /// A configuration with the root at `T_world_root` and joint values `joint_q`.
    pub fn config(&self, t_world_root: &Pose, joint_q: &[f64]) -> Vec<f64> {
        let mut q = Vec::with_capacity(self.nq());
        q.extend_from_slice(&t_world_root.translation.to_array());
        q.extend_from_slice(&t_world_root.rotation.to_array());
        q.extend_from_slice(joint_q);
        q
    }

    /// The root pose encoded in `q` (quaternion normalised).
    #[inline]
    pub fn root_pose(q: &[f64]) -> Pose {
        Pose::from_parts(DVec3::new(q[0], q[1], q[2]), DQuat::from_xyzw(q[3], q[4], q[5], q[6]).normalize())
    }

    /// The standing configuration placed at `(x, y)` on the floor, turned by `yaw` radians.
    pub fn standing_at(&self, x: f64, y: f64, yaw: f64) -> Vec<f64> {
        let mut q = self.standing.clone();
        let root = Self::root_pose(&q);
        let turn = Pose::from_parts(DVec3::new(x, y, 0.0), DQuat::from_rotation_z(yaw));
        let placed = turn * root;
        q[0..3].copy_from_slice(&placed.translation.to_array());
        q[3..7].copy_from_slice(&placed.rotation.to_array());
        q
    }
}

/// `collision.merge` resolved against the URDF: each merged link must hang below its `into`
/// link through joints of no limb (a limb's joints move; the hull would not follow them).
/// Returns the merges and the moving joints they freeze.
fn resolve_merges(
    robot: &UrdfRobot,
    map: &LimbMapFile,
    link_frame: &dyn Fn(&str, String) -> Result<usize>,
    ignore: &[usize],
    joint_index: &HashMap<String, usize>,
    limbs: &[Limb; 4],
    limbs_path: &Path,
) -> Result<(Vec<geometry::Merge>, Vec<usize>)> {
    let lerr = |field: String, m: String| Error::parse(limbs_path, field, m);
    // URDF link -> (parent link, URDF joint index).
    let mut parent_of: Vec<Option<(usize, usize)>> = vec![None; robot.links.len()];
    for (ji, j) in robot.joints.iter().enumerate() {
        if let (Some(p), Some(c)) = (robot.links.iter().position(|l| l.name == j.parent), robot.links.iter().position(|l| l.name == j.child)) {
            parent_of[c] = Some((p, ji));
        }
    }
    let mut merges: Vec<geometry::Merge> = Vec::new();
    let mut frozen = Vec::new();
    let mut seen: Vec<usize> = Vec::new();
    for (k, m) in map.collision.merge.iter().enumerate() {
        let f = format!("collision.merge[{k}]");
        let into = link_frame(&m.into, format!("{f}.into"))?;
        if ignore.contains(&into) {
            return Err(lerr(format!("{f}.into"), format!("\"{}\" is also in collision.ignore", m.into)));
        }
        if m.links.is_empty() {
            return Err(lerr(format!("{f}.links"), "is empty".into()));
        }
        let mut links = Vec::new();
        for (i, name) in m.links.iter().enumerate() {
            let lf = format!("{f}.links[{i}]");
            let li = link_frame(name, lf.clone())?;
            if ignore.contains(&li) {
                return Err(lerr(lf, format!("\"{name}\" is also in collision.ignore")));
            }
            if li == into || seen.contains(&li) || links.contains(&li) || merges.iter().any(|g| g.into == li) {
                return Err(lerr(lf, format!("\"{name}\" is merged twice (or is an `into` link)")));
            }
            // The URDF joints from `into` down to the link.
            let mut path = Vec::new();
            let mut cur = li;
            while cur != into {
                let Some((p, ji)) = parent_of[cur] else {
                    return Err(lerr(lf, format!("\"{name}\" does not hang below \"{}\"", m.into)));
                };
                path.push(ji);
                cur = p;
            }
            for ji in path {
                let jname = &robot.joints[ji].name;
                let Some(&mj) = joint_index.get(jname) else { continue }; // fixed: merged already
                if let Some(l) = limbs.iter().find(|l| l.joints.contains(&mj)) {
                    return Err(lerr(lf, format!("joint \"{jname}\" above \"{name}\" belongs to limbs.{}: a hull cannot follow it", l.name.as_str())));
                }
                if !frozen.contains(&mj) {
                    frozen.push(mj);
                }
            }
            links.push(li);
        }
        seen.extend(&links);
        merges.push(geometry::Merge { into, links });
    }
    if let Some((k, _)) = merges.iter().enumerate().find(|(_, g)| seen.contains(&g.into)) {
        return Err(lerr(format!("collision.merge[{k}].into"), format!("\"{}\" is itself merged into another link", map.collision.merge[k].into)));
    }
    frozen.sort_unstable();
    Ok((merges, frozen))
}

struct TreeBuilder<'a> {
    robot: &'a UrdfRobot,
    link_idx: &'a HashMap<&'a str, usize>,
    children: &'a [Vec<usize>],
    joints: Vec<Joint>,
    bodies: Vec<Body>,
    frames: Vec<(usize, Frame)>,
    link_place: Vec<Option<(usize, Pose)>>,
}

impl TreeBuilder<'_> {
    /// Depth-first from `root`, children in URDF order, with an explicit stack: a recursion
    /// per link overflowed the thread's stack on a URDF chain of ~17,500 links (issue #19).
    fn visit(&mut self, root: usize) {
        // (link, parent body, T_parent-body_joint-or-link, the moving joint that leads here)
        let mut stack: Vec<(usize, usize, Pose, Option<usize>)> = vec![(root, 0, Pose::IDENTITY, None)];
        while let Some((link, parent_body, t_parent_link, joint)) = stack.pop() {
            let (body, t_body_link) = match joint {
                None => (parent_body, t_parent_link),
                Some(ji) => {
                    let j = &self.robot.joints[ji];
                    let (kind, lower, upper) = match j.kind {
                        UrdfJointType::Revolute => (JointKind::Revolute, j.lower, j.upper),
                        UrdfJointType::Continuous => (JointKind::Revolute, -std::f64::consts::PI, std::f64::consts::PI),
                        UrdfJointType::Prismatic => (JointKind::Prismatic, j.lower, j.upper),
                        UrdfJointType::Fixed => unreachable!("fixed joints are pushed without a joint"),
                    };
                    let nb = self.bodies.len();
                    self.bodies.push(Body { name: j.child.clone(), parent: Some(parent_body), mass: 0.0, com: DVec3::ZERO, inertia: DMat3::ZERO });
                    self.joints.push(Joint { name: j.name.clone(), kind, parent_body, origin: t_parent_link, axis: j.axis, lower, upper });
                    (nb, Pose::IDENTITY)
                }
            };
            self.link_place[link] = Some((body, t_body_link));
            self.frames.push((link, Frame { name: self.robot.links[link].name.clone(), body, placement: t_body_link }));
            // Reversed, so that the first child is popped (and its subtree built) first.
            for &ji in self.children[link].iter().rev() {
                let j = &self.robot.joints[ji];
                let c = self.link_idx[j.child.as_str()];
                let moving = (j.kind != UrdfJointType::Fixed).then_some(ji);
                stack.push((c, body, t_body_link * j.origin, moving));
            }
        }
    }
}

fn merge_masses(robot: &UrdfRobot, mut bodies: Vec<Body>, link_place: &[Option<(usize, Pose)>]) -> Vec<Body> {
    for b in bodies.iter_mut() {
        b.mass = 0.0;
        b.com = DVec3::ZERO;
        b.inertia = DMat3::ZERO;
    }
    let placed = || {
        robot.links.iter().enumerate().filter_map(|(li, link)| match (link.inertial, link_place[li]) {
            (Some(inertial), Some((b, t))) if inertial.mass > 0.0 => Some((inertial, b, t)),
            _ => None,
        })
    };
    for (inertial, b, t) in placed() {
        let c = t.transform_point(inertial.origin.translation);
        let body = &mut bodies[b];
        let m = body.mass + inertial.mass;
        body.com = (body.com * body.mass + c * inertial.mass) / m;
        body.mass = m;
    }
    // Inertias once the body's COM is known: each link's rotated into the body's axes
    // (R I Rᵀ), moved to the body's COM by the parallel-axis term m (|d|² E − d dᵀ).
    for (inertial, b, t) in placed() {
        let body = &mut bodies[b];
        let r = DMat3::from_quat(t.rotation * inertial.origin.rotation);
        let d = t.transform_point(inertial.origin.translation) - body.com;
        let shift = (DMat3::IDENTITY * d.length_squared() - outer(d, d)) * inertial.mass;
        body.inertia += r * inertial.inertia * r.transpose() + shift;
    }
    bodies
}

fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}
