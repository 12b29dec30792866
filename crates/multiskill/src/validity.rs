//! Validity of configurations: the paper's C_free (§2, DESIGN §6), and contact modes.
//!
//! A configuration is valid when its values are well formed, joint limits hold, supporting
//! feet are flat on the floor, the centre of mass projects inside the support polygon
//! shrunk by a margin, and the body collides with neither itself (over the model's pair
//! list), the floor, nor the scene's obstacles. The answer is `Ok` or the *first* failing
//! [`Reason`], a value that names what failed.
//!
//! A [`Checker`] owns reusable buffers: checking allocates nothing unless it fails (building
//! the `Reason` may).

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

use crate::collision::{first_floor_collision, first_obstacle_collision, Workspace};
use crate::error::{Error, Result};
use crate::limits::{check_limits, LimitViolation, NamedHinge};
use crate::math::{DVec2, DVec3, Pose};
use crate::model::{Humanoid, JointKind, LimbName};
use crate::scene::Scene;

/// The state of one end effector in a mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Contact {
    /// `s`: supports the body.
    Support,
    /// `f`: free to move.
    Free,
    /// `m`: manipulating (holding) something.
    Manipulating,
}

impl Contact {
    /// The mode-string letter: `s`, `f` or `m`.
    pub fn as_char(self) -> char {
        match self {
            Contact::Support => 's',
            Contact::Free => 'f',
            Contact::Manipulating => 'm',
        }
    }
    /// The state a mode-string letter stands for.
    pub fn from_char(c: char) -> Option<Contact> {
        match c {
            's' => Some(Contact::Support),
            'f' => Some(Contact::Free),
            'm' => Some(Contact::Manipulating),
            _ => None,
        }
    }
}

/// A humanoid mode (paper §2): the contact state of [left foot, right foot, left hand,
/// right hand], written as four letters, e.g. `"ssff"` (standing) or `"fsff"` (on the right
/// foot, left foot free).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Mode(pub [Contact; 4]);

impl Mode {
    /// `ssff`: standing on both feet, hands free.
    pub const STANDING: Mode = Mode([Contact::Support, Contact::Support, Contact::Free, Contact::Free]);

    /// Position of a limb's letter in the mode string.
    pub fn slot(limb: LimbName) -> usize {
        match limb {
            LimbName::LeftLeg => 0,
            LimbName::RightLeg => 1,
            LimbName::LeftArm => 2,
            LimbName::RightArm => 3,
        }
    }

    /// The contact state of a limb's end effector.
    pub fn get(self, limb: LimbName) -> Contact {
        self.0[Mode::slot(limb)]
    }

    /// This mode with `limb` set to `c`.
    pub fn with(mut self, limb: LimbName, c: Contact) -> Mode {
        self.0[Mode::slot(limb)] = c;
        self
    }

    /// Whether the [left, right] feet are in support.
    pub fn supporting_feet(self) -> [bool; 2] {
        [self.0[0] == Contact::Support, self.0[1] == Contact::Support]
    }
}

impl Default for Mode {
    fn default() -> Self {
        Mode::STANDING
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for c in self.0 {
            write!(f, "{}", c.as_char())?;
        }
        Ok(())
    }
}

impl FromStr for Mode {
    type Err = Error;
    fn from_str(s: &str) -> Result<Mode> {
        let bad = || {
            Error::InvalidArgument(format!(
                "mode \"{s}\": expected four letters [left foot, right foot, left hand, right hand], each s (support), f (free) or m (manipulating), e.g. \"ssff\""
            ))
        };
        let chars: Vec<char> = s.chars().collect();
        if chars.len() != 4 {
            return Err(bad());
        }
        let mut m = [Contact::Free; 4];
        for (k, c) in chars.into_iter().enumerate() {
            m[k] = Contact::from_char(c).ok_or_else(bad)?;
        }
        Ok(Mode(m))
    }
}

/// What validity checks and how strictly. Every check can be switched off.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Hinge ranges and ball-joint swing–twist limits.
    pub joint_limits: bool,
    /// Body against body, over the model's pair list.
    pub self_collision: bool,
    /// Body against the scene's obstacles.
    pub obstacles: bool,
    /// Body against the floor (also needs the scene's floor enabled).
    pub floor: bool,
    /// Supporting feet must be on the floor.
    pub support: bool,
    /// Static balance: the COM projection inside the support polygon, with a margin.
    pub balance: bool,
    /// Required distance of the COM projection inside the support polygon, metres. Also used
    /// by [`Checker::mode`]: a foot is free only when the COM is this far inside the other sole.
    pub balance_margin: f64,
    /// A sole is on the floor when its height is within this of z = 0, metres; a body shape
    /// collides with the floor when it reaches below z = −floor_tolerance.
    pub floor_tolerance: f64,
    /// A sole is on the floor when its normal is within this of vertical, radians.
    pub tilt_tolerance: f64,
    /// Minimum distance kept from obstacles, metres (0: touching is allowed).
    pub clearance: f64,
    /// Accepted deviation of the root quaternion's norm from 1.
    pub quaternion_tolerance: f64,
}

impl Default for Options {
    /// Margin 1 cm (a tenth of the human's sole width, an eighth of HOAP-3's), floor
    /// tolerance 1 mm, tilt 1°, no clearance.
    fn default() -> Self {
        Options {
            joint_limits: true,
            self_collision: true,
            obstacles: true,
            floor: true,
            support: true,
            balance: true,
            balance_margin: 0.01,
            floor_tolerance: 0.001,
            tilt_tolerance: 1f64.to_radians(),
            clearance: 0.0,
            quaternion_tolerance: 1e-6,
        }
    }
}

/// Which foot.
fn foot_name(i: usize) -> &'static str {
    if i == 0 {
        "left foot"
    } else {
        "right foot"
    }
}

/// Why a configuration is not valid: the first failed check, naming what failed.
#[derive(Debug, Clone, PartialEq)]
pub enum Reason {
    /// `q` has the wrong length.
    WrongLength { expected: usize, got: usize },
    /// `q[index]` is NaN or infinite.
    NotFinite { index: usize },
    /// The root quaternion `q[3..7]` is not unit.
    RootNotUnit { norm: f64 },
    /// A joint or ball-joint limit is broken. `name` is the joint's or the ball's name.
    JointLimit { name: String, prismatic: bool, violation: LimitViolation },
    /// No foot is in support (both feet off the floor, or a mode with no `s` foot).
    NoSupport,
    /// A foot that should support is not flat on the floor (height, m; tilt, radians).
    FootNotOnFloor { foot: LimbName, height: f64, tilt: f64 },
    /// Balance fails: the COM ground projection `com` lies at `signed_distance` from the
    /// support polygon's boundary (positive inside), less than `margin`. `zmp`: the point
    /// tested is a dynamically balanced motion's zero-moment point (`Checker::set_balance_point`),
    /// which `com` then holds.
    Unbalanced { com: DVec2, signed_distance: f64, margin: f64, zmp: bool },
    /// A body link (or a free foot's sole, named `left_foot`/`right_foot`) reaches `depth`
    /// metres below the floor.
    FloorCollision { link: String, depth: f64 },
    /// Two body links collide.
    SelfCollision { link_a: String, link_b: String },
    /// A body link collides with a scene obstacle.
    ObstacleCollision { link: String, obstacle: String },
    /// A user constraint ([`Constraint`]) refused the configuration: its name and why.
    Constraint { name: String, why: String },
}

impl Reason {
    /// The reason for a limit violation of `h`, with the joint's (or ball's) name.
    pub fn from_limit(h: &Humanoid, v: LimitViolation) -> Reason {
        let (name, prismatic) = match &v {
            LimitViolation::Hinge { joint, .. } => (h.joints[*joint].name.clone(), h.joints[*joint].kind == JointKind::Prismatic),
            LimitViolation::Swing { ball, .. } | LimitViolation::Twist { ball, .. } => (ball.to_string(), false),
            LimitViolation::NotFinite { index } => return Reason::NotFinite { index: *index },
        };
        Reason::JointLimit { name, prismatic, violation: v }
    }

    /// A short stable keyword for programs (JSON, statistics): `joint_limit`, `unbalanced`...
    pub fn kind(&self) -> &'static str {
        match self {
            Reason::WrongLength { .. } => "wrong_length",
            Reason::NotFinite { .. } => "not_finite",
            Reason::RootNotUnit { .. } => "root_not_unit",
            Reason::JointLimit { .. } => "joint_limit",
            Reason::NoSupport => "no_support",
            Reason::FootNotOnFloor { .. } => "foot_not_on_floor",
            Reason::Unbalanced { .. } => "unbalanced",
            Reason::FloorCollision { .. } => "floor_collision",
            Reason::SelfCollision { .. } => "self_collision",
            Reason::ObstacleCollision { .. } => "obstacle_collision",
            Reason::Constraint { .. } => "constraint",
        }
    }
}

impl fmt::Display for Reason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Reason::WrongLength { expected, got } => write!(f, "configuration has {got} values, expected {expected}"),
            Reason::NotFinite { index } => write!(f, "configuration value q[{index}] is not finite"),
            Reason::RootNotUnit { norm } => write!(f, "root quaternion q[3:7] has norm {norm:.9}, not 1"),
            Reason::JointLimit { name, prismatic, violation } => match violation {
                LimitViolation::Hinge { value, lower, upper, .. } => {
                    write!(f, "{}", NamedHinge { name, prismatic: *prismatic, value: *value, lower: *lower, upper: *upper })
                }
                // Balls carry their names: one wording for validity and IK.
                other => write!(f, "{other}"),
            },
            Reason::NoSupport => write!(f, "no foot supports the body"),
            Reason::FootNotOnFloor { foot, height, tilt } => write!(
                f,
                "the {} should support but is not flat on the floor (sole height {:.1} mm, tilt {:.2}°)",
                foot_name(usize::from(*foot == LimbName::RightLeg)),
                height * 1000.0,
                tilt.to_degrees()
            ),
            Reason::Unbalanced { com, signed_distance, margin, zmp } => {
                let what = if *zmp { "zero-moment point" } else { "centre of mass projection" };
                if *signed_distance < 0.0 {
                    write!(f, "unbalanced: the {what} ({:.3}, {:.3}) is {:.1} cm outside the support polygon (margin {:.1} cm)", com.x, com.y, -signed_distance * 100.0, margin * 100.0)
                } else {
                    write!(
                        f,
                        "unbalanced: the {what} ({:.3}, {:.3}) is only {:.1} cm inside the support polygon, less than the {:.1} cm margin",
                        com.x,
                        com.y,
                        signed_distance * 100.0,
                        margin * 100.0
                    )
                }
            }
            Reason::FloorCollision { link, depth } => write!(f, "link \"{link}\" is {:.1} mm below the floor", depth * 1000.0),
            Reason::SelfCollision { link_a, link_b } => write!(f, "self-collision between links \"{link_a}\" and \"{link_b}\""),
            Reason::ObstacleCollision { link, obstacle } => write!(f, "link \"{link}\" collides with obstacle \"{obstacle}\""),
            Reason::Constraint { name, why } => write!(f, "constraint \"{name}\": {why}"),
        }
    }
}

impl std::error::Error for Reason {}

/// A foot's data, resolved once.
#[derive(Debug, Clone, Copy)]
struct Foot {
    frame: usize,
    half: DVec2,
}

/// Where the feet are for one configuration.
#[derive(Debug, Clone, Copy)]
struct FootState {
    pose: Pose,
    on_floor: bool,
}

/// A user constraint on configurations, checked after every built-in test has passed (so
/// it sees only configurations that are otherwise valid). This is the validity seam: task
/// constraints (keep a cup upright, stay out of a zone) and constraints learned from
/// demonstrations plug in here, from Rust as trait objects and from Python as callables.
/// `Err` says why the configuration is refused, in words a user can read.
pub trait Constraint: Send + Sync {
    /// A short name for reasons and statistics.
    fn name(&self) -> &str;
    fn check(&self, h: &Humanoid, q: &[f64]) -> std::result::Result<(), String>;
    /// [`Constraint::check`] with the checker's kinematics of `q` at hand (every body's and
    /// shape's world pose, in `ws`), for constraints on where things are (a held object, a
    /// hand's orientation) that would otherwise redo the forward kinematics. The checker
    /// calls this one; the default forwards to `check`.
    fn check_posed(&self, h: &Humanoid, q: &[f64], _ws: &Workspace) -> std::result::Result<(), String> {
        self.check(h, q)
    }
}

/// Checks configurations of one humanoid in one scene (and any user constraints). Holds
/// reusable buffers; `check` allocates nothing on the valid path.
#[derive(Clone)]
pub struct Checker<'a> {
    h: &'a Humanoid,
    scene: &'a Scene,
    /// The options in force (may be changed between calls).
    pub options: Options,
    ws: Workspace,
    feet: [Foot; 2],
    /// For each body shape: Some(0 | 1) if it belongs to the left / right foot (the foot
    /// body or anything it carries), exempt from the floor test while that foot supports.
    shape_foot: Vec<Option<u8>>,
    checks: u64,
    /// Per limb slot: what moves with that limb (built on first use).
    moving: [Option<Moving>; 4],
    /// The configuration whose kinematics `ws` holds (NaN: none yet).
    ws_q: Vec<f64>,
    /// The feet of `ws_q`, and the support polygon of the last balance test (for which
    /// supporting feet), reused while a one-limb check leaves the feet where they are.
    feet_cache: Option<[FootState; 2]>,
    hull_cache: Option<([bool; 2], [DVec2; 16], usize)>,
    /// The point balance tests instead of the COM's projection (`set_balance_point`).
    balance_point: Option<DVec2>,
    /// User constraints, tested last (none: the built-in tests alone, no extra cost).
    constraints: Vec<Arc<dyn Constraint>>,
}

/// What a limb's joints move: the shapes on the bodies below its first joint, and the
/// self-collision pairs with at least one of them.
#[derive(Debug, Clone)]
struct Moving {
    limb: LimbName,
    shapes: Vec<bool>,
    pairs: Vec<(usize, usize)>,
    /// The moving bodies and shapes, ascending.
    body_list: Vec<usize>,
    shape_list: Vec<usize>,
    /// Per configuration coordinate: not one of the limb's joints.
    fixed_q: Vec<bool>,
    /// Whether a foot is among the moving bodies.
    moves_feet: bool,
}

/// Per body, whether `limb`'s joints move it (the limb's bodies and all they carry).
pub(crate) fn bodies_moved_by(h: &Humanoid, limb: LimbName) -> Vec<bool> {
    let joints = &h.limb(limb).joints;
    // Joint j moves body j + 1; bodies come after their parents.
    let mut bodies = vec![false; h.bodies.len()];
    for b in 0..h.bodies.len() {
        let by_joint = b > 0 && joints.contains(&(b - 1));
        bodies[b] = by_joint || h.bodies[b].parent.is_some_and(|p| bodies[p]);
    }
    bodies
}

impl Moving {
    fn new(h: &Humanoid, limb: LimbName) -> Moving {
        let joints = &h.limb(limb).joints;
        let bodies = bodies_moved_by(h, limb);
        let shapes: Vec<bool> = h.shapes.iter().map(|s| bodies[s.body]).collect();
        let pairs = h.self_collision_pairs.iter().copied().filter(|&(i, j)| shapes[i] || shapes[j]).collect();
        let body_list = (0..bodies.len()).filter(|&b| bodies[b]).collect();
        let shape_list = (0..shapes.len()).filter(|&i| shapes[i]).collect();
        let mut fixed_q = vec![true; h.nq()];
        for &j in joints {
            fixed_q[crate::model::ROOT_NQ + j] = false;
        }
        let moves_feet = [LimbName::LeftLeg, LimbName::RightLeg].iter().any(|&l| bodies[h.frames[h.limb(l).end_frame].body]);
        Moving { limb, shapes, pairs, body_list, shape_list, fixed_q, moves_feet }
    }
}

impl<'a> Checker<'a> {
    /// A checker with default options.
    pub fn new(h: &'a Humanoid, scene: &'a Scene) -> Checker<'a> {
        Checker::with_options(h, scene, Options::default())
    }

    /// A checker with the given options.
    pub fn with_options(h: &'a Humanoid, scene: &'a Scene, options: Options) -> Checker<'a> {
        let foot = |limb: LimbName| {
            let l = h.limb(limb);
            // Legs always have a sole (the model loader requires it).
            Foot { frame: l.end_frame, half: 0.5 * l.sole_size.unwrap_or(DVec2::ZERO) }
        };
        let feet = [foot(LimbName::LeftLeg), foot(LimbName::RightLeg)];
        let foot_bodies = [h.frames[feet[0].frame].body, h.frames[feet[1].frame].body];
        let carried_by = |mut b: usize, root: usize| loop {
            if b == root {
                return true;
            }
            match h.bodies[b].parent {
                Some(p) => b = p,
                None => return false,
            }
        };
        let shape_foot = h
            .shapes
            .iter()
            .map(|s| (0..2u8).find(|&k| carried_by(s.body, foot_bodies[k as usize])))
            .collect();
        Checker { h, scene, options, ws: Workspace::new(h), feet, shape_foot, checks: 0, moving: [None, None, None, None], ws_q: vec![f64::NAN; h.nq()], feet_cache: None, hull_cache: None, balance_point: None, constraints: Vec::new() }
    }

    /// Adds user constraints, tested after the built-in tests (in the order given).
    pub fn with_constraints(mut self, constraints: impl IntoIterator<Item = Arc<dyn Constraint>>) -> Checker<'a> {
        self.constraints.extend(constraints);
        self
    }

    /// The user constraints in force.
    pub fn constraints(&self) -> &[Arc<dyn Constraint>] {
        &self.constraints
    }

    /// The floor point the next checks' balance test takes instead of the centre of mass's
    /// projection (a dynamically balanced motion's zero-moment point, `Motion::balance_point`;
    /// `None`: the centre of mass, static balance). Motion validation sets it per sample.
    pub fn set_balance_point(&mut self, p: Option<DVec2>) {
        self.balance_point = p;
    }

    /// The model checked.
    pub fn humanoid(&self) -> &'a Humanoid {
        self.h
    }

    /// The scene checked against.
    pub fn scene(&self) -> &'a Scene {
        self.scene
    }

    /// Number of configurations checked so far.
    pub fn checks(&self) -> u64 {
        self.checks
    }

    /// The poses computed by the last call (body and shape world poses).
    pub fn workspace(&self) -> &Workspace {
        &self.ws
    }

    /// Validity with the support feet taken from the configuration itself (the feet that are
    /// flat on the floor).
    pub fn check(&mut self, q: &[f64]) -> std::result::Result<(), Reason> {
        self.run(q, None).map(|_| ())
    }

    /// Validity under `mode`: its `s` feet must be on the floor and balance is over them
    /// alone; its `f` feet must be clear of the floor. Hand letters are not checked.
    pub fn check_in_mode(&mut self, q: &[f64], mode: Mode) -> std::result::Result<(), Reason> {
        self.run(q, Some(mode)).map(|_| ())
    }

    /// [`Checker::check_in_mode`] when `mode` is given, else [`Checker::check`].
    pub fn check_in_mode_opt(&mut self, q: &[f64], mode: Option<Mode>) -> std::result::Result<(), Reason> {
        self.run(q, mode).map(|_| ())
    }

    /// [`Checker::check_in_mode_opt`] of a configuration that differs from one already found
    /// valid (under the same mode) only in `limb`'s joints: the limits, collisions and floor
    /// contacts that those joints cannot change are not tested again (support and balance
    /// are). The caller answers for the premise; motion validation checks it per sample.
    pub fn check_moving_limb(&mut self, q: &[f64], mode: Option<Mode>, limb: LimbName) -> std::result::Result<(), Reason> {
        let slot = Mode::slot(limb);
        if self.moving[slot].is_none() {
            self.moving[slot] = Some(Moving::new(self.h, limb));
        }
        self.run_restricted(q, mode, Some(slot)).map(|_| ())
    }

    /// [`Checker::check`] and, when valid, the configuration's mode, for one kinematics pass.
    pub fn check_and_mode(&mut self, q: &[f64]) -> std::result::Result<Mode, Reason> {
        self.run(q, None)
    }

    /// The mode of a configuration (hands always `f`): a foot supports when its sole is flat
    /// on the floor (height within `floor_tolerance`, tilt within `tilt_tolerance`); when both
    /// do and the COM projection lies inside one sole (shrunk by `balance_margin`) and not in
    /// the other, the other foot is free (paper Fig. 6: `ssff` → `fsff`). `Err` only for a
    /// malformed `q`.
    pub fn mode(&mut self, q: &[f64]) -> std::result::Result<Mode, Reason> {
        self.well_formed(q)?;
        self.update_ws(q, None);
        let feet = self.foot_states();
        let com = self.h.com(&self.ws.body_poses);
        Ok(self.classify(&feet, com))
    }

    /// Whole-body centre of mass of `q` (world frame).
    pub fn com(&mut self, q: &[f64]) -> std::result::Result<DVec3, Reason> {
        self.well_formed(q)?;
        self.update_ws(q, None);
        Ok(self.h.com(&self.ws.body_poses))
    }

    /// The support polygon of `q` under `mode` (or the feet on the floor if `None`), counter-
    /// clockwise on the floor plane, and the signed distance of the COM projection to it
    /// (positive inside). An empty polygon and −∞ when no foot supports. For viewers; allocates.
    pub fn support_polygon(&mut self, q: &[f64], mode: Option<Mode>) -> std::result::Result<(Vec<DVec2>, f64), Reason> {
        self.well_formed(q)?;
        self.update_ws(q, None);
        let feet = self.foot_states();
        let support = match mode {
            Some(m) => m.supporting_feet(),
            None => [feet[0].on_floor, feet[1].on_floor],
        };
        let com = self.h.com(&self.ws.body_poses);
        let mut pts = [DVec2::ZERO; 8];
        let n = self.support_corners(&feet, support, &mut pts);
        if n == 0 {
            return Ok((Vec::new(), f64::NEG_INFINITY));
        }
        let mut hull = [DVec2::ZERO; 16];
        let m = convex_hull(&mut pts[..n], &mut hull);
        let sd = polygon_signed_distance(&hull[..m], com.truncate());
        Ok((hull[..m].to_vec(), sd))
    }

    /// Checks `n` configurations stored one after another in `qs` (length `n·nq`).
    /// `Err` if the length is not a multiple of `nq`.
    pub fn check_batch(&mut self, qs: &[f64], mode: Option<Mode>) -> Result<Vec<std::result::Result<(), Reason>>> {
        let nq = self.h.nq();
        if qs.len() % nq != 0 {
            return Err(Error::InvalidArgument(format!("batch of {} values is not a whole number of configurations of {nq} values", qs.len())));
        }
        Ok(qs.chunks_exact(nq).map(|q| self.run(q, mode).map(|_| ())).collect())
    }

    /// Like [`Checker::check_batch`], writing only valid/invalid into `out` (length `n`);
    /// allocates nothing for valid configurations.
    pub fn valid_batch(&mut self, qs: &[f64], mode: Option<Mode>, out: &mut [bool]) -> Result<()> {
        let nq = self.h.nq();
        if qs.len() % nq != 0 || qs.len() / nq != out.len() {
            return Err(Error::InvalidArgument(format!(
                "batch of {} values for {} results: expected {} values ({nq} per configuration)",
                qs.len(),
                out.len(),
                out.len() * nq
            )));
        }
        for (q, o) in qs.chunks_exact(nq).zip(out.iter_mut()) {
            *o = self.run(q, mode).is_ok();
        }
        Ok(())
    }

    // --- internals -----------------------------------------------------------------------

    fn well_formed(&self, q: &[f64]) -> std::result::Result<(), Reason> {
        let nq = self.h.nq();
        if q.len() != nq {
            return Err(Reason::WrongLength { expected: nq, got: q.len() });
        }
        if let Some(index) = q.iter().position(|v| !v.is_finite()) {
            return Err(Reason::NotFinite { index });
        }
        let norm = (q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]).sqrt();
        if (norm - 1.0).abs() > self.options.quaternion_tolerance {
            return Err(Reason::RootNotUnit { norm });
        }
        Ok(())
    }

    fn foot_states(&self) -> [FootState; 2] {
        let cos_tilt = self.options.tilt_tolerance.cos();
        self.feet.map(|f| {
            let pose = self.h.frame_pose(&self.ws.body_poses, f.frame);
            let up = (pose.rotation * DVec3::Z).z;
            let on_floor = pose.translation.z.abs() <= self.options.floor_tolerance && up >= cos_tilt;
            FootState { pose, on_floor }
        })
    }

    /// Whether the COM ground projection lies inside foot `k`'s sole shrunk by `shrink`.
    fn com_over_sole(&self, foot: &FootState, k: usize, com: DVec3, shrink: f64) -> bool {
        // Project onto the sole plane vertically: the sole is near horizontal when on the floor.
        let p = DVec3::new(com.x, com.y, foot.pose.translation.z);
        let local = foot.pose.inverse_transform_point(p);
        let half = self.feet[k].half - DVec2::splat(shrink);
        local.x.abs() <= half.x && local.y.abs() <= half.y
    }

    fn classify(&self, feet: &[FootState; 2], com: DVec3) -> Mode {
        let f = |on: bool| if on { Contact::Support } else { Contact::Free };
        let mut m = Mode([f(feet[0].on_floor), f(feet[1].on_floor), Contact::Free, Contact::Free]);
        if feet[0].on_floor && feet[1].on_floor {
            let margin = self.options.balance_margin;
            let over = [
                self.com_over_sole(&feet[0], 0, com, margin) && !self.com_over_sole(&feet[1], 1, com, 0.0),
                self.com_over_sole(&feet[1], 1, com, margin) && !self.com_over_sole(&feet[0], 0, com, 0.0),
            ];
            if over[0] {
                m.0[1] = Contact::Free;
            } else if over[1] {
                m.0[0] = Contact::Free;
            }
        }
        m
    }

    /// Sole corners (floor plane) of the supporting feet into `out`; returns their count.
    fn support_corners(&self, feet: &[FootState; 2], support: [bool; 2], out: &mut [DVec2; 8]) -> usize {
        let mut n = 0;
        for k in 0..2 {
            if !support[k] {
                continue;
            }
            let h = self.feet[k].half;
            for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)] {
                out[n] = feet[k].pose.transform_point(DVec3::new(sx * h.x, sy * h.y, 0.0)).truncate();
                n += 1;
            }
        }
        n
    }

    fn run(&mut self, q: &[f64], mode: Option<Mode>) -> std::result::Result<Mode, Reason> {
        self.run_restricted(q, mode, None)
    }

    /// `run`, with the tests that only `moving`'s limb can fail when it is given.
    fn run_restricted(&mut self, q: &[f64], mode: Option<Mode>, moving_slot: Option<usize>) -> std::result::Result<Mode, Reason> {
        self.checks += 1;
        self.well_formed(q)?;
        let h = self.h;
        let o = &self.options;
        if o.joint_limits {
            match moving_slot.and_then(|k| self.moving[k].as_ref()) {
                None => check_limits(h, q),
                Some(m) => crate::limits::check_limb_limits(h, q, m.limb),
            }
            .map_err(|v| self.limit_reason(v))?;
        }
        let incremental = self.update_ws(q, moving_slot);
        let moving = moving_slot.map(|k| self.moving[k].as_ref().expect("built by check_moving_limb"));
        // Feet and support polygon as before when only a limb that carries no foot moved.
        let feet_kept = incremental && moving.is_some_and(|m| !m.moves_feet);
        let feet = match self.feet_cache {
            Some(f) if feet_kept => f,
            _ => {
                let f = self.foot_states();
                self.feet_cache = Some(f);
                f
            }
        };
        let com = h.com(&self.ws.body_poses);
        let o = &self.options;

        let support = match mode {
            Some(m) => {
                let s = m.supporting_feet();
                if o.support {
                    for k in 0..2 {
                        if s[k] && !feet[k].on_floor {
                            let tilt = (feet[k].pose.rotation * DVec3::Z).z.clamp(-1.0, 1.0).acos();
                            let foot = if k == 0 { LimbName::LeftLeg } else { LimbName::RightLeg };
                            return Err(Reason::FootNotOnFloor { foot, height: feet[k].pose.translation.z, tilt });
                        }
                    }
                }
                s
            }
            None => [feet[0].on_floor, feet[1].on_floor],
        };
        if (o.support || o.balance) && !support[0] && !support[1] {
            return Err(Reason::NoSupport);
        }

        if o.balance {
            let (hull, m) = match self.hull_cache {
                Some((s, hull, m)) if feet_kept && s == support => (hull, m),
                _ => {
                    let mut pts = [DVec2::ZERO; 8];
                    let n = self.support_corners(&feet, support, &mut pts);
                    let mut hull = [DVec2::ZERO; 16];
                    let m = convex_hull(&mut pts[..n], &mut hull);
                    self.hull_cache = Some((support, hull, m));
                    (hull, m)
                }
            };
            let o = &self.options;
            let p = self.balance_point.unwrap_or(com.truncate());
            let sd = polygon_signed_distance(&hull[..m], p);
            if !(sd >= o.balance_margin) {
                return Err(Reason::Unbalanced { com: p, signed_distance: sd, margin: o.balance_margin, zmp: self.balance_point.is_some() });
            }
        }

        if o.floor && self.scene.floor {
            let tol = o.floor_tolerance;
            // A free foot's sole must not go through the floor (its shapes may not reach the sole).
            for k in 0..2 {
                if support[k] {
                    continue;
                }
                let half = self.feet[k].half;
                for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)] {
                    let z = feet[k].pose.transform_point(DVec3::new(sx * half.x, sy * half.y, 0.0)).z;
                    if z < -tol {
                        let link = h.frames[self.feet[k].frame].name.clone();
                        return Err(Reason::FloorCollision { link, depth: -z });
                    }
                }
            }
            let shape_foot = &self.shape_foot;
            if let Some((i, depth)) = first_floor_collision(h, &self.ws, tol, |i| {
                shape_foot[i].is_some_and(|k| support[k as usize]) || moving.is_some_and(|m| !m.shapes[i])
            })
            {
                return Err(Reason::FloorCollision { link: self.link_name(i), depth });
            }
        }

        if o.self_collision {
            let pairs = moving.map_or(&h.self_collision_pairs[..], |m| &m.pairs[..]);
            let ws = &mut self.ws;
            if let Some((i, j)) = pairs.iter().copied().find(|&(i, j)| crate::collision::shapes_intersect_cached(h, ws, i, j)) {
                return Err(Reason::SelfCollision { link_a: self.link_name(i), link_b: self.link_name(j) });
            }
        }

        if o.obstacles {
            if let Some((i, k)) = first_obstacle_collision(h, &mut self.ws, &self.scene.obstacles, o.clearance, |i| moving.is_some_and(|m| !m.shapes[i])) {
                return Err(Reason::ObstacleCollision { link: self.link_name(i), obstacle: self.scene.obstacles[k].name.clone() });
            }
        }

        for c in &self.constraints {
            c.check_posed(h, q, &self.ws).map_err(|why| Reason::Constraint { name: c.name().to_string(), why })?;
        }

        Ok(self.classify(&feet, com))
    }

    /// The kinematics of `q` into the workspace: only what a limb moves when `q` differs from
    /// the workspace's configuration in that limb's joints alone.
    /// Whether the update was such a partial one.
    fn update_ws(&mut self, q: &[f64], moving_slot: Option<usize>) -> bool {
        let m = moving_slot.and_then(|k| self.moving[k].as_ref());
        let partial = match m {
            Some(m) if (0..q.len()).all(|k| !m.fixed_q[k] || q[k] == self.ws_q[k]) => {
                self.ws.update_subset(self.h, q, &m.body_list, &m.shape_list);
                true
            }
            _ => {
                self.ws.update(self.h, q);
                self.feet_cache = None;
                self.hull_cache = None;
                false
            }
        };
        self.ws_q.copy_from_slice(q);
        partial
    }

    fn link_name(&self, shape: usize) -> String {
        self.h.frames[self.h.shapes[shape].link].name.clone()
    }

    fn limit_reason(&self, v: LimitViolation) -> Reason {
        Reason::from_limit(self.h, v)
    }
}

/// Convex hull (Andrew's monotone chain) of `pts` into `out`, counter-clockwise, no
/// repeated first point, collinear points dropped; returns the vertex count. Sorts `pts`
/// in place. `out` needs `2·pts.len()` slots.
pub fn convex_hull(pts: &mut [DVec2], out: &mut [DVec2]) -> usize {
    let n = pts.len();
    if n < 3 {
        out[..n].copy_from_slice(pts);
        return n;
    }
    pts.sort_unstable_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut k = 0;
    for &p in pts.iter() {
        while k >= 2 && cross(out[k - 2], out[k - 1], p) <= 0.0 {
            k -= 1;
        }
        out[k] = p;
        k += 1;
    }
    let lower = k + 1;
    for &p in pts.iter().rev().skip(1) {
        while k >= lower && cross(out[k - 2], out[k - 1], p) <= 0.0 {
            k -= 1;
        }
        out[k] = p;
        k += 1;
    }
    k - 1
}

/// Signed distance from `p` to the boundary of the convex counter-clockwise polygon `poly`:
/// positive inside, negative outside; −∞ for an empty polygon.
pub fn polygon_signed_distance(poly: &[DVec2], p: DVec2) -> f64 {
    let n = poly.len();
    if n == 0 {
        return f64::NEG_INFINITY;
    }
    if n == 1 {
        return -(p - poly[0]).length();
    }
    let mut inside = n >= 3;
    let mut min_inside = f64::INFINITY;
    let mut min_edge = f64::INFINITY;
    for k in 0..n {
        let a = poly[k];
        let b = poly[(k + 1) % n];
        let e = b - a;
        let l = e.length();
        let c = e.perp_dot(p - a);
        if c < 0.0 {
            inside = false;
        }
        if l > 0.0 {
            min_inside = min_inside.min(c / l);
        }
        let t = if l > 0.0 { ((p - a).dot(e) / (l * l)).clamp(0.0, 1.0) } else { 0.0 };
        min_edge = min_edge.min((a + e * t - p).length());
    }
    if inside {
        min_inside
    } else {
        -min_edge
    }
}
