//! Scenes: the floor, named obstacles, where the humanoid stands and the reaching task.
//!
//! Read from TOML (format documented in `docs/scene-format.md`). Every field is checked on
//! load and an error names the file, the dotted field (`obstacle[2].size`) and the problem.
//! Obstacles are stored ready for queries: a parry shape, its pose and world bounding volumes,
//! so that validity never recomputes anything per configuration.

use std::collections::HashSet;
use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::{Error, Result};
use crate::math::{quat_from_rpy, DQuat, DVec2, DVec3, Pose, MAX_ANGLE_RAD, MAX_LENGTH_M};
use crate::model::{Humanoid, BUILTIN_MODELS};
pub use crate::obstacle::{Geometry, Obstacle};

/// Default hand-target tolerance, metres.
pub const DEFAULT_TOLERANCE: f64 = 0.005;

/// Default hand-orientation tolerance, radians (1°). The reach's IK puts the hand exactly on
/// the goal pose (to round-off), so the tolerance only has to say what counts as "turned to
/// it"; 1° is below what a hand's grasp notices.
pub const DEFAULT_ANGULAR_TOLERANCE: f64 = std::f64::consts::PI / 180.0;

/// Which humanoid a scene asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelRef {
    /// One of [`BUILTIN_MODELS`].
    Builtin(String),
    /// Any other name (e.g. `"romeo"`): resolved by the Python layer to an installed package.
    Named(String),
    /// A URDF and its limb map, paths already resolved against the scene file's folder.
    Files { urdf: PathBuf, limbs: PathBuf },
}

impl ModelRef {
    /// Loads the model. `Named` models cannot be resolved by the core and give
    /// `Error::InvalidArgument`.
    pub fn load(&self) -> Result<Humanoid> {
        match self {
            ModelRef::Builtin(n) => Humanoid::builtin(n),
            ModelRef::Files { urdf, limbs } => Humanoid::from_files(urdf, limbs),
            ModelRef::Named(n) => Err(Error::InvalidArgument(format!(
                "model \"{n}\" is not built in ({}); load it from its URDF and limb map, or through the Python package",
                BUILTIN_MODELS.join(", ")
            ))),
        }
    }
}

/// Where and how the humanoid stands at the start.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// The model to load.
    pub model: ModelRef,
    /// Standing position on the floor (x, y), metres.
    pub position: DVec2,
    /// Heading about the vertical, radians.
    pub yaw: f64,
}

impl Placement {
    /// The model's standing configuration placed here.
    pub fn standing(&self, h: &Humanoid) -> Vec<f64> {
        h.standing_at(self.position.x, self.position.y, self.yaw)
    }
}

/// Which hand a task may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Hand {
    Left,
    Right,
    Either,
}

impl Hand {
    /// The keyword used in scene files: `left`, `right`, `either`.
    pub fn as_str(self) -> &'static str {
        match self {
            Hand::Left => "left",
            Hand::Right => "right",
            Hand::Either => "either",
        }
    }
    /// The hand named by a keyword ([`Hand::as_str`]'s inverse).
    pub fn parse(s: &str) -> Option<Hand> {
        match s {
            "left" => Some(Hand::Left),
            "right" => Some(Hand::Right),
            "either" => Some(Hand::Either),
            _ => None,
        }
    }
}

impl std::fmt::Display for Hand {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A reaching task: a hand, a target and a tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// The hand to reach with.
    pub hand: Hand,
    /// Target position of the palm centre, world frame, metres.
    pub target: DVec3,
    /// Optional target orientation of the hand frame, world frame.
    pub orientation: Option<DQuat>,
    /// Accepted position error, metres (> 0).
    pub tolerance: f64,
    /// Accepted orientation error, radians (> 0; used when `orientation` is given).
    pub angular_tolerance: f64,
}

impl Task {
    /// A task with the default tolerances and no orientation.
    pub fn new(hand: Hand, target: DVec3) -> Task {
        Task { hand, target, orientation: None, tolerance: DEFAULT_TOLERANCE, angular_tolerance: DEFAULT_ANGULAR_TOLERANCE }
    }

    /// Checks every field: `Err((field, message))`, the field named as in scene files.
    pub fn validate(&self) -> std::result::Result<(), (&'static str, String)> {
        if !self.target.is_finite() {
            return Err(("target", format!("must be finite, got {:?}", self.target.to_array())));
        }
        if self.orientation.is_some_and(|o| !o.is_finite() || (o.length() - 1.0).abs() > 1e-6) {
            return Err(("orientation", "must be a finite unit quaternion".into()));
        }
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return Err(("tolerance", format!("must be a finite number > 0 (metres), got {}", self.tolerance)));
        }
        if !(self.angular_tolerance > 0.0 && self.angular_tolerance.is_finite()) {
            return Err(("angular_tolerance_deg", format!("must be a finite number > 0 (degrees), got {}", self.angular_tolerance.to_degrees())));
        }
        Ok(())
    }
}

/// What a caller gives of a task, each part optional; [`TaskSpec::resolve`] fills in the
/// rest from a scene's `[task]` and the defaults. The one place tasks are resolved (the
/// bindings and the CLI call it).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TaskSpec {
    pub hand: Option<Hand>,
    pub target: Option<DVec3>,
    pub orientation: Option<DQuat>,
    pub tolerance: Option<f64>,
    pub angular_tolerance: Option<f64>,
}

impl TaskSpec {
    /// The task: with a target, a new task (its hand the one given, else the scene task's,
    /// else either; no orientation unless given; default tolerances unless given); without,
    /// the scene's task with what is given replacing its parts. `Err((field, message))`.
    pub fn resolve(&self, scene_task: Option<&Task>) -> std::result::Result<Task, (&'static str, String)> {
        let mut task = match (self.target, scene_task) {
            (Some(target), st) => Task::new(self.hand.or(st.map(|t| t.hand)).unwrap_or(Hand::Either), target),
            (None, Some(t)) => t.clone(),
            (None, None) => return Err(("target", "the scene has no [task]; give a target [x, y, z]".into())),
        };
        if let Some(h) = self.hand {
            task.hand = h;
        }
        if self.orientation.is_some() {
            task.orientation = self.orientation;
        }
        if let Some(t) = self.tolerance {
            task.tolerance = t;
        }
        if let Some(t) = self.angular_tolerance {
            task.angular_tolerance = t;
        }
        task.validate()?;
        Ok(task)
    }
}

/// The constraint a relocation's hand keeps while it carries the object (docs/scene-format.md,
/// `[task] constraint`).
#[derive(Debug, Clone, PartialEq)]
pub enum ConstraintSpec {
    /// None: the object may turn any way (the baseline of a constrained relocation).
    Free,
    /// The hand's orientation held at the start's (translation only: a cup of water).
    Orientation,
    /// The palm on the line from `from` to `to`, the orientation held.
    Line,
    /// The palm in the plane through `from` with this normal (world), the orientation held.
    Plane { normal: DVec3 },
    /// The palm held at `from` while the hand turns (rotation only).
    Position,
    /// The hand turned about the line through `point` along `direction` (world).
    Axis { point: DVec3, direction: DVec3 },
    /// The segments of a demonstration (a segments file, docs/imitation.md), in sequence.
    Demonstration(PathBuf),
}

impl ConstraintSpec {
    /// The keyword of scene files.
    pub fn kind(&self) -> &'static str {
        match self {
            ConstraintSpec::Free => "none",
            ConstraintSpec::Orientation => "orientation",
            ConstraintSpec::Line => "line",
            ConstraintSpec::Plane { .. } => "plane",
            ConstraintSpec::Position => "position",
            ConstraintSpec::Axis { .. } => "axis",
            ConstraintSpec::Demonstration(_) => "demonstration",
        }
    }
}

/// A relocation task (paper §4.3, Fig. 17): the hand holds an object at `from` and carries
/// it to `to`, keeping `constraint`. The scene's [`Task`] of a relocation is the reach to `to`
/// (its target, orientation and tolerances).
#[derive(Debug, Clone)]
pub struct Relocation {
    /// The holding hand (left or right).
    pub hand: Hand,
    /// The palm's world pose holding the object at the start.
    pub from: Pose,
    /// The palm's target; its orientation if given (else the constraint's, or `from`'s).
    pub to: DVec3,
    pub to_orientation: Option<DQuat>,
    /// The held object: its geometry, its pose the grip in the palm frame. None: nothing
    /// collides but the hand.
    pub object: Option<Obstacle>,
    pub constraint: ConstraintSpec,
}

/// A scene: floor, obstacles, optional humanoid placement and task.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Free text from the file's `name`.
    pub name: Option<String>,
    /// The file it was read from, if any.
    pub path: Option<PathBuf>,
    /// Whether the floor (the half-space z ≤ 0) is an obstacle. The feet stand on z = 0
    /// either way.
    pub floor: bool,
    /// Who stands where, if the scene says.
    pub humanoid: Option<Placement>,
    /// Obstacles in file order (unique names).
    pub obstacles: Vec<Obstacle>,
    /// The reaching task, if the scene has one.
    pub task: Option<Task>,
    /// The relocation, when the task is one (`[task] kind = "relocate"`); `task` is then its
    /// reach to the target pose.
    pub relocation: Option<Relocation>,
}

impl Default for Scene {
    fn default() -> Self {
        Scene::empty()
    }
}

impl Scene {
    /// A floor and nothing else.
    pub fn empty() -> Scene {
        Scene { name: None, path: None, floor: true, humanoid: None, obstacles: Vec::new(), task: None, relocation: None }
    }

    /// Reads a scene file.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene> {
        let path = path.as_ref();
        let text = crate::error::read_text(path)?;
        Scene::parse(&text, path)
    }

    /// Parses scene text. `path` names the file in errors, and relative file references
    /// (meshes, URDFs) resolve against its folder.
    pub fn parse(text: &str, path: impl AsRef<Path>) -> Result<Scene> {
        let path = path.as_ref();
        let raw: SceneFile = toml::from_str(text).map_err(|e| toml_error(text, path, &e))?;
        let dir = path.parent().unwrap_or(Path::new(""));
        let perr = |field: String, msg: String| Error::parse(path, field, msg);

        let humanoid = match raw.humanoid {
            None => None,
            Some(h) => {
                let model = parse_model_ref(&h.model, dir).map_err(|(f, m)| perr(format!("humanoid.model{f}"), m))?;
                let position = DVec2::from_array(h.position.unwrap_or([0.0; 2]));
                if !position.is_finite() {
                    return Err(perr("humanoid.position".into(), "must be finite".into()));
                }
                if position.abs().max_element() > MAX_LENGTH_M {
                    return Err(perr("humanoid.position".into(), format!("must be within {MAX_LENGTH_M:e} m of the origin, got {:?}", position.to_array())));
                }
                let yaw_deg = h.yaw_deg.unwrap_or(0.0);
                if !(yaw_deg.is_finite() && yaw_deg.abs() <= max_angle_deg()) {
                    return Err(perr("humanoid.yaw_deg".into(), format!("must be a finite angle of at most {:.3e} degrees, got {yaw_deg:e}", max_angle_deg())));
                }
                Some(Placement { model, position, yaw: yaw_deg.to_radians() })
            }
        };

        let mut obstacles = Vec::with_capacity(raw.obstacle.len());
        let mut names = HashSet::new();
        for (i, o) in raw.obstacle.into_iter().enumerate() {
            let f = format!("obstacle[{i}]");
            let name = o.name.clone().unwrap_or_else(|| f.clone());
            if name.is_empty() {
                return Err(perr(format!("{f}.name"), "must not be empty".into()));
            }
            if !names.insert(name.clone()) {
                return Err(perr(format!("{f}.name"), format!("duplicate obstacle name \"{name}\"")));
            }
            let geometry = obstacle_geometry(&o, dir).map_err(|(sub, m)| perr(format!("{f}.{sub}"), m))?;
            let xyz = position3(o.position, format!("{f}.position")).map_err(|(f, m)| perr(f, m))?;
            let rotation = rpy_quat(o.rpy_deg.unwrap_or([0.0; 3]), format!("{f}.rpy_deg")).map_err(|(f, m)| perr(f, m))?;
            let pose = Pose::from_parts(xyz, rotation);
            let obstacle = Obstacle::build(name, geometry, pose).map_err(|(sub, m)| {
                // A mesh's hull problem is the file's when the points came from one.
                let sub = if sub == "vertices" && o.file.is_some() { "file" } else { sub };
                perr(format!("{f}.{sub}"), m)
            })?;
            obstacles.push(obstacle);
        }

        let mut relocation = None;
        let task = match raw.task {
            None => None,
            Some(t) => {
                let hand = Hand::parse(&t.hand)
                    .ok_or_else(|| perr("task.hand".into(), format!("is \"{}\", expected \"left\", \"right\" or \"either\"", t.hand)))?;
                let relocate = match t.kind.as_deref() {
                    None | Some("reach") => false,
                    Some("relocate") => true,
                    Some(other) => return Err(perr("task.kind".into(), format!("is \"{other}\", expected \"reach\" or \"relocate\""))),
                };
                if !relocate {
                    for (key, given) in [("from", t.from.is_some()), ("to", t.to.is_some()), ("object", t.object.is_some()), ("constraint", t.constraint.is_some())] {
                        if given {
                            return Err(perr(format!("task.{key}"), "belongs to a relocation (kind = \"relocate\")".into()));
                        }
                    }
                }
                if relocate {
                    let r = parse_relocation(&t, hand, dir).map_err(|(f, m)| perr(format!("task.{f}"), m))?;
                    relocation = Some(r);
                }
                let target = match (relocate, t.target) {
                    (false, Some(x)) => DVec3::from_array(x),
                    (false, None) => return Err(perr("task.target".into(), "missing (a reaching task needs a target [x, y, z])".into())),
                    (true, None) => relocation.as_ref().map(|r| r.to).expect("parsed above"),
                    (true, Some(_)) => return Err(perr("task.target".into(), "a relocation gives `to` instead".into())),
                };
                let target = position3(target.to_array(), "task.target".into()).map_err(|(f, m)| perr(f, m))?;
                let orientation = match t.orientation_rpy_deg {
                    None if relocate => relocation.as_ref().and_then(|r| r.to_orientation),
                    None => None,
                    Some(r) => Some(rpy_quat(r, "task.orientation_rpy_deg".into()).map_err(|(f, m)| perr(f, m))?),
                };
                let tolerance = t.tolerance.unwrap_or(DEFAULT_TOLERANCE);
                if !(tolerance > 0.0 && tolerance <= MAX_LENGTH_M) {
                    return Err(perr("task.tolerance".into(), format!("must be a finite number > 0 and at most {MAX_LENGTH_M:e} (metres), got {tolerance}")));
                }
                let angular_tolerance = t.angular_tolerance_deg.map_or(DEFAULT_ANGULAR_TOLERANCE, f64::to_radians);
                if !(angular_tolerance > 0.0 && angular_tolerance.is_finite()) {
                    return Err(perr("task.angular_tolerance_deg".into(), format!("must be a finite number > 0 (degrees), got {}", angular_tolerance.to_degrees())));
                }
                if relocate && t.orientation_rpy_deg.is_some() {
                    return Err(perr("task.orientation_rpy_deg".into(), "a relocation gives `to.orientation_rpy_deg` instead".into()));
                }
                Some(Task { hand, target, orientation, tolerance, angular_tolerance })
            }
        };

        Ok(Scene {
            name: raw.name,
            path: Some(path.to_path_buf()),
            floor: raw.floor.map(|f| f.enabled).unwrap_or(true),
            humanoid,
            obstacles,
            task,
            relocation,
        })
    }

    /// The obstacle named `name`.
    pub fn obstacle(&self, name: &str) -> Option<&Obstacle> {
        self.obstacles.iter().find(|o| o.name == name)
    }

    /// Adds an obstacle; a name already in use is `Error::InvalidArgument`.
    pub fn add_obstacle(&mut self, o: Obstacle) -> Result<()> {
        if self.obstacle(&o.name).is_some() {
            return Err(Error::InvalidArgument(format!("duplicate obstacle name \"{}\"", o.name)));
        }
        self.obstacles.push(o);
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------
// The file as read (serde), before checking.

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    floor: Option<FloorRaw>,
    #[serde(default)]
    humanoid: Option<HumanoidRaw>,
    #[serde(default)]
    obstacle: Vec<ObstacleRaw>,
    #[serde(default)]
    task: Option<TaskRaw>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FloorRaw {
    #[serde(default = "yes")]
    enabled: bool,
}

fn yes() -> bool {
    true
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HumanoidRaw {
    // A name or a table: interpreted by hand for a clearer message than an untagged enum's.
    model: toml::Value,
    #[serde(default)]
    position: Option<[f64; 2]>,
    #[serde(default)]
    yaw_deg: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObstacleRaw {
    #[serde(default)]
    name: Option<String>,
    shape: String,
    position: [f64; 3],
    #[serde(default)]
    rpy_deg: Option<[f64; 3]>,
    #[serde(default)]
    size: Option<[f64; 3]>,
    #[serde(default)]
    radius: Option<f64>,
    #[serde(default)]
    length: Option<f64>,
    #[serde(default)]
    file: Option<String>,
    #[serde(default)]
    vertices: Option<Vec<[f64; 3]>>,
    // A number or three numbers.
    #[serde(default)]
    scale: Option<toml::Value>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskRaw {
    #[serde(default)]
    kind: Option<String>,
    hand: String,
    #[serde(default)]
    target: Option<[f64; 3]>,
    #[serde(default)]
    from: Option<PoseRaw>,
    #[serde(default)]
    to: Option<PoseRaw>,
    #[serde(default)]
    object: Option<ObstacleRaw>,
    // A keyword or a table with `type`.
    #[serde(default)]
    constraint: Option<toml::Value>,
    #[serde(default)]
    orientation_rpy_deg: Option<[f64; 3]>,
    #[serde(default)]
    tolerance: Option<f64>,
    #[serde(default)]
    angular_tolerance_deg: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PoseRaw {
    position: [f64; 3],
    #[serde(default)]
    orientation_rpy_deg: Option<[f64; 3]>,
}

/// A finite vector or `Err((field, message))`.
fn finite3(v: [f64; 3], field: String) -> std::result::Result<DVec3, (String, String)> {
    let v = DVec3::from_array(v);
    if v.is_finite() {
        Ok(v)
    } else {
        Err((field, "must be finite".into()))
    }
}

/// A position: finite, each coordinate within `MAX_LENGTH_M` of the origin (issue #19: a
/// scene's numbers have ranges as a model's do).
fn position3(v: [f64; 3], field: String) -> std::result::Result<DVec3, (String, String)> {
    let p = finite3(v, field.clone())?;
    if p.abs().max_element() > MAX_LENGTH_M {
        return Err((field, format!("must be within {MAX_LENGTH_M:e} m of the origin, got {v:?}")));
    }
    Ok(p)
}

/// `MAX_ANGLE_RAD` in degrees, the range of every angle a scene gives.
fn max_angle_deg() -> f64 {
    MAX_ANGLE_RAD.to_degrees()
}

/// Roll-pitch-yaw in degrees, each within the angle range (a larger one, 1e308, was turned
/// into an infinite radian and reported as the pose's position, issue #19).
fn rpy_quat(r: [f64; 3], field: String) -> std::result::Result<DQuat, (String, String)> {
    let rpy = finite3(r, field.clone())?;
    if rpy.abs().max_element() > max_angle_deg() {
        return Err((field, format!("each angle must be at most {:.3e} degrees, got {r:?}", max_angle_deg())));
    }
    Ok(quat_from_rpy(rpy * std::f64::consts::PI / 180.0))
}

/// The relocation of a `[task]` with `kind = "relocate"`: `Err((field under task, message))`.
fn parse_relocation(t: &TaskRaw, hand: Hand, dir: &Path) -> std::result::Result<Relocation, (String, String)> {
    if hand == Hand::Either {
        return Err(("hand".into(), "a relocation is held in one hand: \"left\" or \"right\"".into()));
    }
    let from = t.from.as_ref().ok_or_else(|| ("from".to_string(), "missing: the palm's pose holding the object, { position = [x, y, z], orientation_rpy_deg = [r, p, y] }".to_string()))?;
    let from_rpy = from.orientation_rpy_deg.ok_or_else(|| ("from.orientation_rpy_deg".to_string(), "missing: the hand's orientation holding the object".to_string()))?;
    let from = Pose::from_parts(position3(from.position, "from.position".into())?, rpy_quat(from_rpy, "from.orientation_rpy_deg".into())?);
    let to = t.to.as_ref().ok_or_else(|| ("to".to_string(), "missing: the palm's target, { position = [x, y, z] } (orientation_rpy_deg optional)".to_string()))?;
    let to_orientation = to.orientation_rpy_deg.map(|r| rpy_quat(r, "to.orientation_rpy_deg".into())).transpose()?;
    let to = position3(to.position, "to.position".into())?;
    let object = match &t.object {
        None => None,
        Some(o) => {
            let geometry = obstacle_geometry(o, dir).map_err(|(sub, m)| (format!("object.{sub}"), m))?;
            let grip = Pose::from_parts(position3(o.position, "object.position".into())?, rpy_quat(o.rpy_deg.unwrap_or([0.0; 3]), "object.rpy_deg".into())?);
            let name = o.name.clone().unwrap_or_else(|| "object".into());
            Some(Obstacle::build(name, geometry, grip).map_err(|(sub, m)| (format!("object.{sub}"), m))?)
        }
    };
    let constraint = match &t.constraint {
        None => ConstraintSpec::Orientation,
        Some(toml::Value::String(k)) => match k.as_str() {
            "none" => ConstraintSpec::Free,
            "orientation" => ConstraintSpec::Orientation,
            "line" => ConstraintSpec::Line,
            "position" => ConstraintSpec::Position,
            "plane" | "axis" => return Err(("constraint".into(), format!("\"{k}\" needs its geometry: a table, e.g. {{ type = \"{k}\", {} }}", if k == "plane" { "normal = [0, 0, 1]" } else { "point = [x, y, z], direction = [0, 0, 1]" }))),
            other => return Err(("constraint".into(), format!("is \"{other}\", expected none, orientation, line, plane, position, axis or a table {{ demonstration = \"file\" }}"))),
        },
        Some(toml::Value::Table(tab)) => {
            let vec3 = |key: &str| -> std::result::Result<DVec3, (String, String)> {
                let field = format!("constraint.{key}");
                let v = tab.get(key).ok_or_else(|| (field.clone(), "missing".to_string()))?;
                let a = v.as_array().filter(|a| a.len() == 3).ok_or_else(|| (field.clone(), "must be three numbers".to_string()))?;
                let mut out = [0.0; 3];
                for (o, x) in out.iter_mut().zip(a) {
                    *o = x.as_float().or_else(|| x.as_integer().map(|i| i as f64)).ok_or_else(|| (field.clone(), "must be three numbers".to_string()))?;
                }
                finite3(out, field.clone())
            };
            let allowed: &[&str] = match (tab.get("type").and_then(|v| v.as_str()), tab.get("demonstration")) {
                (None, Some(_)) => &["demonstration"],
                (Some("plane"), None) => &["type", "normal"],
                (Some("axis"), None) => &["type", "point", "direction"],
                (Some(k), None) => return Err(("constraint.type".into(), format!("is \"{k}\", expected \"plane\" or \"axis\" in a table (the others are keywords)"))),
                (None, None) => return Err(("constraint".into(), "a table needs `type` (plane, axis) or `demonstration` (a segments file)".into())),
                (Some(_), Some(_)) => return Err(("constraint.demonstration".into(), "not allowed with `type`".into())),
            };
            if let Some(k) = tab.keys().find(|k| !allowed.contains(&k.as_str())) {
                return Err((format!("constraint.{k}"), format!("unknown key (expected {})", allowed.join(", "))));
            }
            match allowed[0] {
                "demonstration" => {
                    let file = tab["demonstration"].as_str().filter(|f| !f.is_empty()).ok_or_else(|| ("constraint.demonstration".to_string(), "must be a file name".to_string()))?;
                    ConstraintSpec::Demonstration(dir.join(file))
                }
                _ if allowed.len() == 2 => ConstraintSpec::Plane { normal: nonzero(vec3("normal")?, "constraint.normal")? },
                _ => ConstraintSpec::Axis { point: position3(vec3("point")?.to_array(), "constraint.point".into())?, direction: nonzero(vec3("direction")?, "constraint.direction")? },
            }
        }
        Some(_) => return Err(("constraint".into(), "must be a keyword or a table".into())),
    };
    Ok(Relocation { hand, from, to, to_orientation, object, constraint })
}

fn nonzero(v: DVec3, field: &str) -> std::result::Result<DVec3, (String, String)> {
    if v.length() > 1e-9 {
        Ok(v.normalize())
    } else {
        Err((field.into(), "must not be zero".into()))
    }
}

/// `Err((sub-field suffix, message))`, the suffix starting with `.` or empty.
fn parse_model_ref(v: &toml::Value, dir: &Path) -> std::result::Result<ModelRef, (String, String)> {
    match v {
        toml::Value::String(s) if s.is_empty() => Err((String::new(), "must not be empty".into())),
        toml::Value::String(s) if BUILTIN_MODELS.contains(&s.as_str()) => Ok(ModelRef::Builtin(s.clone())),
        toml::Value::String(s) => Ok(ModelRef::Named(s.clone())),
        toml::Value::Table(t) => {
            for k in t.keys() {
                if k != "urdf" && k != "limbs" {
                    return Err((format!(".{k}"), "unknown key (expected `urdf` and `limbs`)".into()));
                }
            }
            let file = |key: &str| -> std::result::Result<PathBuf, (String, String)> {
                match t.get(key) {
                    None => Err((String::new(), format!("missing `{key}` (a model table needs both `urdf` and `limbs` paths)"))),
                    Some(toml::Value::String(s)) => {
                        let p = dir.join(s);
                        if p.is_file() {
                            Ok(p)
                        } else {
                            Err((format!(".{key}"), format!("no such file: {}", p.display())))
                        }
                    }
                    Some(other) => Err((format!(".{key}"), format!("must be a path (string), got a {}", other.type_str()))),
                }
            };
            Ok(ModelRef::Files { urdf: file("urdf")?, limbs: file("limbs")? })
        }
        other => Err((
            String::new(),
            format!("must be a model name (\"human\", \"hoap3\", ...) or {{ urdf = \"...\", limbs = \"...\" }}, got a {}", other.type_str()),
        )),
    }
}

/// The geometry an obstacle entry describes; checks that exactly the shape's fields are
/// present. `Err((sub-field, message))`.
fn obstacle_geometry(o: &ObstacleRaw, dir: &Path) -> std::result::Result<Geometry, (&'static str, String)> {
    let present: [(&'static str, bool); 6] = [
        ("size", o.size.is_some()),
        ("radius", o.radius.is_some()),
        ("length", o.length.is_some()),
        ("file", o.file.is_some()),
        ("vertices", o.vertices.is_some()),
        ("scale", o.scale.is_some()),
    ];
    let (required, optional): (&[&'static str], &[&'static str]) = match o.shape.as_str() {
        "box" => (&["size"], &[]),
        "sphere" => (&["radius"], &[]),
        "capsule" | "cylinder" => (&["radius", "length"], &[]),
        "mesh" => (&[], &["file", "vertices", "scale"]),
        other => {
            return Err(("shape", format!("unknown shape \"{other}\" (box, sphere, capsule, cylinder, mesh)")));
        }
    };
    for (key, is) in present {
        if is && !required.contains(&key) && !optional.contains(&key) {
            return Err((key, format!("not allowed for shape \"{}\"", o.shape)));
        }
        if !is && required.contains(&key) {
            return Err((key, format!("required for shape \"{}\"", o.shape)));
        }
    }
    let (radius, length) = (o.radius.unwrap_or(0.0), o.length.unwrap_or(0.0));
    // Sizes within the length range (their sign and finiteness Obstacle::build checks).
    let too_long = |v: f64| v.is_finite() && v.abs() > MAX_LENGTH_M;
    for (key, v) in [("radius", radius), ("length", length)] {
        if too_long(v) {
            return Err((key, format!("must be at most {MAX_LENGTH_M:e} m, got {v}")));
        }
    }
    if o.size.is_some_and(|s| s.iter().any(|&v| too_long(v))) {
        return Err(("size", format!("each extent must be at most {MAX_LENGTH_M:e} m, got {:?}", o.size.unwrap_or_default())));
    }
    Ok(match o.shape.as_str() {
        "box" => Geometry::Box { size: DVec3::from_array(o.size.unwrap_or_default()) },
        "sphere" => Geometry::Sphere { radius },
        "capsule" => Geometry::Capsule { radius, length },
        "cylinder" => Geometry::Cylinder { radius, length },
        _ => {
            let scale = match &o.scale {
                None => DVec3::ONE,
                Some(v) => parse_scale(v).ok_or(("scale", "must be a number or three numbers, each finite and > 0".into()))?,
            };
            let (file, points) = match (&o.file, &o.vertices) {
                (Some(_), Some(_)) => return Err(("vertices", "give either `file` or `vertices`, not both".into())),
                (None, None) => return Err(("file", "a mesh needs `file` (STL, OBJ or DAE) or `vertices`".into())),
                (None, Some(v)) => (None, v.iter().map(|p| DVec3::from_array(*p)).collect::<Vec<_>>()),
                (Some(f), None) => {
                    let p = dir.join(f);
                    if !p.is_file() {
                        return Err(("file", format!("no such file: {}", p.display())));
                    }
                    let pts = crate::model::read_mesh_points(&p).map_err(|e| ("file", e.to_string()))?;
                    (Some(p), pts)
                }
            };
            // Every vertex within the length range before the hull is made: at 1e300 the
            // hull's arithmetic overflows and called the points "all in a plane" (issue #19).
            // The scale is to blame when the unscaled points were in range.
            let in_range = |p: &DVec3| p.abs().max_element() <= MAX_LENGTH_M; // false for NaN
            if let Some(bad) = points.iter().find(|p| !in_range(p)) {
                let key = if file.is_some() { "file" } else { "vertices" };
                return Err((key, format!("a vertex is at {:?}: each coordinate must be finite and at most {MAX_LENGTH_M:e} m", bad.to_array())));
            }
            let points: Vec<DVec3> = points.into_iter().map(|p| p * scale).collect();
            if let Some(bad) = points.iter().find(|p| !in_range(p)) {
                return Err(("scale", format!("{:?} puts a vertex at {:?}, beyond {MAX_LENGTH_M:e} m of the mesh's origin", scale.to_array(), bad.to_array())));
            }
            Geometry::ConvexHull { file, scale, points }
        }
    })
}

fn parse_scale(v: &toml::Value) -> Option<DVec3> {
    let num = |v: &toml::Value| match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    let s = match v {
        toml::Value::Array(a) if a.len() == 3 => DVec3::new(num(&a[0])?, num(&a[1])?, num(&a[2])?),
        v => DVec3::splat(num(v)?),
    };
    (s.min_element() > 0.0 && s.is_finite()).then_some(s)
}

// ---------------------------------------------------------------------------------------
// TOML errors with a dotted field path.

/// A TOML/serde error as a `Parse` error whose field is the dotted path of the offending key
/// or value (`obstacle[2].size`), found from the error's span; the message ends with the
/// line. Falls back to [`crate::model::limbs::toml_error`]'s form when no path is found.
pub(crate) fn toml_error(text: &str, path: &Path, e: &toml::de::Error) -> Error {
    let Some(span) = e.span() else {
        return crate::model::limbs::toml_error(text, path, e);
    };
    let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
    match toml::de::DeTable::parse(text) {
        Ok(doc) => {
            let mut best: Option<(usize, String)> = None;
            let mut cur = String::new();
            find_span_path_table(doc.get_ref(), &span, &mut cur, &mut best);
            match best {
                Some((_, field)) if !field.is_empty() => Error::parse(path, field, format!("{} (line {line})", e.message().trim())),
                _ => crate::model::limbs::toml_error(text, path, e),
            }
        }
        Err(_) => crate::model::limbs::toml_error(text, path, e),
    }
}

/// Whether `s` is at most as long as the best match so far (later, deeper matches win ties).
fn shorter(s: &Range<usize>, best: &Option<(usize, String)>) -> bool {
    match best {
        None => true,
        Some((l, _)) => s.len() <= *l,
    }
}

fn contains(outer: &Range<usize>, inner: &Range<usize>) -> bool {
    outer.start <= inner.start && inner.end <= outer.end && outer.start < outer.end
}

// Table spans cover only their header, so every node is visited; the smallest span that
// contains the error's is the most specific field.
fn find_span_path_table(t: &toml::de::DeTable, span: &Range<usize>, cur: &mut String, best: &mut Option<(usize, String)>) {
    for (k, v) in t.iter() {
        let len = cur.len();
        if !cur.is_empty() {
            cur.push('.');
        }
        cur.push_str(k.get_ref());
        for s in [k.span(), v.span()] {
            if contains(&s, span) && shorter(&s, best) {
                *best = Some((s.len(), cur.clone()));
            }
        }
        find_span_path_value(v.get_ref(), span, cur, best);
        cur.truncate(len);
    }
}

fn find_span_path_value(v: &toml::de::DeValue, span: &Range<usize>, cur: &mut String, best: &mut Option<(usize, String)>) {
    match v {
        toml::de::DeValue::Table(t) => find_span_path_table(t, span, cur, best),
        toml::de::DeValue::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                let len = cur.len();
                cur.push_str(&format!("[{i}]"));
                let s = item.span();
                if contains(&s, span) && shorter(&s, best) {
                    *best = Some((s.len(), cur.clone()));
                }
                find_span_path_value(item.get_ref(), span, cur, best);
                cur.truncate(len);
            }
        }
        _ => {}
    }
}
