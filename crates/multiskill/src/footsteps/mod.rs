//! Footstep planning (issue 16, docs/walking.md): a sequence of sole placements from the
//! current stance to a goal stance, each placement a step the step skill can take.
//!
//! The search is ARA* over a footstep lattice (after ROS `humanoid_navigation`'s
//! footstep_planner): a state is the foot just placed (snapped to the floor grid and to yaw
//! bins), its successors the other foot's placements from a fixed action set in the support
//! foot's frame, derived from the step skill's region (forward, side and back steps, turns on
//! the spot). The heuristic is a goal-rooted 2-D Dijkstra distance over the floor grid with
//! the obstacles grown by the body's radius ([`map::DistanceField`]), divided by the most a
//! stance can advance in one step. Every placement is checked foot against foot (the region's
//! sole-overlap test) and foot against the obstacles at foot height (exact, parry); the
//! body's axis against the grown obstacles between consecutive stances.
//!
//! Why this and not IHMC's body path first, then steps along it: a body path leaves the
//! steps to be fitted afterwards, and where it runs close to an obstacle or turns sharply
//! (a doorway, a table's corner) the fitted steps leave the step region or touch the
//! obstacle, and the path has to be repaired; the lattice search only ever produces steps
//! inside the region, and its bound ε on the step count is what the benchmark checks. The
//! same Dijkstra field that guides it is the multi-skill planner's distance to the goal.

pub mod map;

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use std::hash::{BuildHasherDefault, Hasher};

use crate::math::{rectangles_overlap, round_i64, DVec2, DVec3, Pose};
use crate::model::{Humanoid, LimbName};
use crate::scene::Scene;
pub use map::{Blocking, DistanceField, FloorMap, GoalDistance, StanceMap, GRID_METRIC_ERROR};

/// Which foot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Foot {
    Left,
    Right,
}

impl Foot {
    pub fn index(self) -> usize {
        match self {
            Foot::Left => 0,
            Foot::Right => 1,
        }
    }
    pub fn other(self) -> Foot {
        match self {
            Foot::Left => Foot::Right,
            Foot::Right => Foot::Left,
        }
    }
    pub fn leg(self) -> LimbName {
        match self {
            Foot::Left => LimbName::LeftLeg,
            Foot::Right => LimbName::RightLeg,
        }
    }
    /// +1 for the left foot (to the support foot's left), −1 for the right.
    fn side(self) -> f64 {
        match self {
            Foot::Left => 1.0,
            Foot::Right => -1.0,
        }
    }
}

/// A sole on the floor: its centre (x, y) and heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footstep {
    pub foot: Foot,
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

impl Footstep {
    pub fn position(&self) -> DVec2 {
        DVec2::new(self.x, self.y)
    }
    /// The placement of `free` at `v = [dx, dy, dyaw]` in this sole's frame (`dy` away from
    /// it, the step skill's parameter convention).
    pub fn place(&self, free: Foot, v: [f64; 3]) -> Footstep {
        self.place_in(self.frame(), free, v)
    }
    /// The sine and cosine of the heading: the sole's frame, computed once for the many
    /// placements a search expansion makes from it.
    fn frame(&self) -> (f64, f64) {
        self.yaw.sin_cos()
    }
    /// [`Footstep::place`] in the frame `(sin, cos)` of this sole's heading.
    fn place_in(&self, (s, c): (f64, f64), free: Foot, v: [f64; 3]) -> Footstep {
        let (dx, dy) = (v[0], free.side() * v[1]);
        Footstep { foot: free, x: self.x + c * dx - s * dy, y: self.y + s * dx + c * dy, yaw: wrap(self.yaw + v[2]) }
    }
    /// `other` in this sole's frame, as the step skill's `[dx, dy, dyaw]`.
    pub fn relative(&self, other: &Footstep) -> [f64; 3] {
        self.relative_in(self.frame(), other)
    }
    /// [`Footstep::relative`] in the frame `(sin, cos)` of this sole's heading.
    fn relative_in(&self, (s, c): (f64, f64), other: &Footstep) -> [f64; 3] {
        let d = other.position() - self.position();
        [c * d.x + s * d.y, other.foot.side() * (-s * d.x + c * d.y), wrap(other.yaw - self.yaw)]
    }
    /// The sole's pose on the floor.
    pub fn pose(&self) -> Pose {
        Pose::from_parts(DVec3::new(self.x, self.y, 0.0), crate::math::DQuat::from_rotation_z(self.yaw))
    }
}

/// An angle in (−π, π].
pub fn wrap(a: f64) -> f64 {
    // Most headings are already in [0, π], where the remainder below is `a` itself.
    if (0.0..=std::f64::consts::PI).contains(&a) {
        return a;
    }
    let t = std::f64::consts::TAU;
    let r = a.rem_euclid(t);
    if r > std::f64::consts::PI {
        r - t
    } else {
        r
    }
}

/// The stance of two soles: the mid-point and the mean heading.
pub fn stance_of(a: &Footstep, b: &Footstep) -> (DVec2, f64) {
    let mid = 0.5 * (a.position() + b.position());
    (mid, wrap(a.yaw + 0.5 * wrap(b.yaw - a.yaw)))
}

/// The step skill's region, in metres and radians (what `Step` checks: its settings × the
/// model's leg length and soles).
#[derive(Debug, Clone, PartialEq)]
pub struct StepRegion {
    pub forward: f64,
    pub backward: f64,
    /// Sole-centre lateral distance: the narrowest (sole widths plus the gap) and the widest.
    pub min_width: f64,
    pub max_width: f64,
    pub max_turn: f64,
    /// Smallest gap between the soles, m.
    pub gap: f64,
    /// Half extents of the left and right soles.
    pub sole_half: [DVec2; 2],
}

impl StepRegion {
    /// Whether `free` may be placed at `v` in the support sole's frame: the ranges, and no
    /// overlap of the soles each grown by half the gap (the step skill's test).
    pub fn contains(&self, free: Foot, v: [f64; 3]) -> bool {
        if !(v[0] <= self.forward && v[0] >= -self.backward && v[1] >= self.min_width && v[1] <= self.max_width && v[2].abs() <= self.max_turn) {
            return false;
        }
        let support = free.other();
        let a = (DVec2::ZERO, 0.0, self.sole_half[support.index()] + DVec2::splat(0.5 * self.gap));
        let b = (DVec2::new(v[0], free.side() * v[1]), v[2], self.sole_half[free.index()] + DVec2::splat(0.5 * self.gap));
        !rectangles_overlap(a, b)
    }
}

/// What the planner needs of the body: the soles, the radius of the vertical cylinder that
/// holds the standing body (about its feet's mid-point), its height, and the height below
/// which an obstacle meets a foot.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyFootprint {
    pub sole_half: [DVec2; 2],
    pub radius: f64,
    pub height: f64,
    /// The swing foot's highest point (the step's lift) plus the sole's margin: obstacles
    /// lower than this are the feet's; the body's cylinder starts here.
    pub foot_clearance: f64,
    /// Kept between a sole and an obstacle, m.
    pub sole_margin: f64,
}

/// Below this height, × the leg length, an obstacle is the feet's to step around (the
/// swing foot's lift is 0.08 of it); above, the body's too. For the planner's distance to the
/// goal, which knows no step skill.
pub const FOOT_BAND: f64 = 0.1;

impl BodyFootprint {
    /// The footprint of a model standing: its collision shapes' world boxes at the standing
    /// pose give the radius (the farthest box corner from the vertical through the feet's
    /// mid-point) and the height; `foot_clearance` and `sole_margin` come from the step skill.
    pub fn of(h: &Humanoid, foot_clearance: f64, sole_margin: f64) -> BodyFootprint {
        BodyFootprint::at(h, &h.standing, foot_clearance, sole_margin)
    }

    /// The footprint of the model in configuration `q` (its feet flat on the floor: the
    /// standing one, or it with the arms in, `skills::ArmsIn`), as [`BodyFootprint::of`].
    pub fn at(h: &Humanoid, q: &[f64], foot_clearance: f64, sole_margin: f64) -> BodyFootprint {
        let poses = h.fk(q);
        let height = h.shapes.iter().map(|s| s.shape.compute_aabb(&(poses[s.body] * s.placement)).maxs.z).fold(0.0, f64::max);
        let radius = BodyFootprint::radius_of(h, &poses, |_| true);
        let sole_half = [LimbName::LeftLeg, LimbName::RightLeg].map(|l| 0.5 * h.limb(l).sole());
        BodyFootprint { sole_half, radius, height, foot_clearance, sole_margin }
    }

    /// The radius of the vertical cylinder about the feet's mid-point that holds the world
    /// boxes of the collision shapes of the bodies `of_body` accepts, in configuration `q`.
    pub fn radius_at(h: &Humanoid, q: &[f64], of_body: impl Fn(usize) -> bool) -> f64 {
        BodyFootprint::radius_of(h, &h.fk(q), of_body)
    }

    /// [`BodyFootprint::radius_at`] of the bodies' world poses `poses` (`Humanoid::fk`).
    fn radius_of(h: &Humanoid, poses: &[Pose], of_body: impl Fn(usize) -> bool) -> f64 {
        let feet = [LimbName::LeftLeg, LimbName::RightLeg].map(|l| h.frame_pose(poses, h.limb(l).end_frame).translation);
        let axis = 0.5 * (feet[0] + feet[1]).truncate();
        let mut radius = 0.0f64;
        for s in h.shapes.iter().filter(|s| of_body(s.body)) {
            let aabb = s.shape.compute_aabb(&(poses[s.body] * s.placement));
            for (x, y) in [(aabb.mins.x, aabb.mins.y), (aabb.mins.x, aabb.maxs.y), (aabb.maxs.x, aabb.mins.y), (aabb.maxs.x, aabb.maxs.y)] {
                radius = radius.max((DVec2::new(x, y) - axis).length());
            }
        }
        radius
    }
}

/// The footstep lattice: the region, the action set drawn from it, and the state grid.
/// (A skill may keep a subset of the actions: the walk keeps those its legs reach with the
/// weight on one foot.)
#[derive(Debug, Clone, PartialEq)]
pub struct Lattice {
    pub region: StepRegion,
    /// Placements of the free foot in the support foot's frame, `[dx, dy, dyaw]`, each inside
    /// the region after snapping to the grid.
    pub actions: Vec<[f64; 3]>,
    /// Placement grid: position cell (m) and yaw bin (rad).
    pub cell: f64,
    pub yaw_bin: f64,
    /// State grid, m (a multiple of `cell`): placements in one of its cells, with the same
    /// yaw bin and foot, are one search state. The first way to reach it stands unless a
    /// cheaper one comes, which stands as a new node (the older one keeps its successors:
    /// they were placed from it). `cell` itself for a lattice placed on the floor's grid.
    /// Coarser, the search prunes as a hybrid A* does (a placement elsewhere in a reached
    /// cell, not cheaper, is dropped with the successors only it had), so its ε bounds the
    /// plan among the state grid's, not among every placement's: what hoap3's lattice (cells
    /// a quarter of its floor's) trades for a search the size of the floor's grid.
    pub state_cell: f64,
}

impl Lattice {
    /// The lattice of a step region on a floor grid of `cell` metres. Actions: forward steps
    /// at a quarter, a half, three quarters and all of the forward reach, none, back steps at
    /// half and all of the backward reach; lateral distances at the narrowest, the middle and the widest;
    /// turns of none and ± half the largest, and on the spot (no forward or side travel) ±
    /// the largest. The region is shrunk by one cell's diagonal and one yaw bin for the
    /// actions, so that each stays inside it once its result is snapped to the grid.
    pub fn new(region: StepRegion, cell: f64) -> Lattice {
        // Four yaw bins per half turn: the turns are multiples of a bin.
        let yaw_bin = region.max_turn / 4.0;
        let m = cell * std::f64::consts::SQRT_2;
        let (fwd, back) = ((region.forward - m).max(0.0), (region.backward - m).max(0.0));
        let (w0, w1) = (region.min_width + m, (region.max_width - m).max(region.min_width + m));
        let turn = region.max_turn - yaw_bin;
        let xs = [fwd, 0.75 * fwd, 0.5 * fwd, 0.25 * fwd, 0.0, -0.5 * back, -back];
        let ys = [w0, 0.5 * (w0 + w1), w1];
        let mut actions = Vec::new();
        for &x in &xs {
            for &y in &ys {
                for t in [0.0, 0.5 * turn, -0.5 * turn] {
                    actions.push([x, y, t]);
                }
            }
        }
        // Turns on the spot: the largest, at each lateral distance (at the narrowest the
        // turned toe may meet the other sole; the region's test keeps those that do not).
        for &y in &ys {
            for t in [turn, -turn] {
                actions.push([0.0, y, t]);
            }
        }
        actions.retain(|&v| region.contains(Foot::Left, v) && region.contains(Foot::Right, v));
        Lattice { region, actions, cell, yaw_bin, state_cell: cell }
    }

    /// This lattice with its search states on a grid of `state_cell` metres (see the field).
    pub fn with_state_cell(mut self, state_cell: f64) -> Lattice {
        self.state_cell = state_cell.max(self.cell);
        self
    }

    /// The lattice of a step region on a floor of `floor_cell` metres: its placements on the
    /// grid `cell_for` gives, its states on the floor's cell.
    pub fn on_floor(region: StepRegion, floor_cell: f64) -> Lattice {
        let cell = Lattice::cell_for(&region, floor_cell);
        Lattice::new(region, cell).with_state_cell(floor_cell)
    }

    /// The lattice's grid for a floor of `floor_cell` metres: that cell, divided by the
    /// smallest whole number that leaves room across the region's lateral range for the
    /// snap margins (a cell's diagonal at each end, see `new`) and two cells more, so that
    /// the lattice has a narrow, a middle and a wide step. A small body with large soles
    /// (hoap3: a grid a third of a 7.5 cm sole, a 3.7 cm range) otherwise keeps one width
    /// only, the widest, which its ankles cannot walk; the human's grid is the floor's.
    pub fn cell_for(region: &StepRegion, floor_cell: f64) -> f64 {
        let range = region.max_width - region.min_width;
        let across = 2.0 + 2.0 * std::f64::consts::SQRT_2;
        let n = (across * floor_cell / range.max(1e-9)).ceil().clamp(1.0, 8.0);
        floor_cell / n
    }

    /// How far a placement snapped to the placement grid can be from where its action put
    /// it: half a cell's diagonal (`new` shrinks the region by twice this).
    pub fn snap_reach(&self) -> f64 {
        0.5 * std::f64::consts::SQRT_2 * self.cell
    }

    /// The search state of a placement (on the state grid).
    fn key(&self, f: &Footstep) -> (i64, i64, i64, Foot) {
        (round_i64(f.x / self.state_cell), round_i64(f.y / self.state_cell), round_i64(wrap(f.yaw) / self.yaw_bin), f.foot)
    }

    /// A placement's cell on the placement grid (its yaw bin, its foot).
    fn placement_key(&self, f: &Footstep) -> (i64, i64, i64, Foot) {
        (round_i64(f.x / self.cell), round_i64(f.y / self.cell), round_i64(wrap(f.yaw) / self.yaw_bin), f.foot)
    }

    /// A placement snapped to the placement grid.
    fn snap(&self, f: Footstep) -> Footstep {
        let (i, j, k, _) = self.placement_key(&f);
        Footstep { foot: f.foot, x: i as f64 * self.cell, y: j as f64 * self.cell, yaw: wrap(k as f64 * self.yaw_bin) }
    }

    /// The farthest a stance's mid-point moves in one step (the heuristic's divisor). The
    /// moving foot goes from `a'` (where it was, seen from the support: the mirror of an
    /// action `a`) to an action `b`, and the mid-point by half of that:
    /// ½·|(b.x + a.x, b.y − a.y)|, largest over the pairs of actions.
    fn stride(&self) -> f64 {
        let mut best = 0.0f64;
        for a in &self.actions {
            for b in &self.actions {
                best = best.max(0.5 * ((b[0] + a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt());
            }
        }
        best
    }
}

/// Where the walk should end: the stance's mid-point and heading, within tolerances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StanceGoal {
    pub mid: DVec2,
    pub yaw: f64,
    pub position_tolerance: f64,
    pub yaw_tolerance: f64,
}

/// Why no footstep plan exists.
#[derive(Debug, Clone, PartialEq)]
pub enum NoPlan {
    /// The goal stance is inside an obstacle's footprint grown by the body's radius (or off
    /// the map: `None`).
    GoalBlocked { obstacle: Option<String> },
    /// The start stance itself is there.
    StartBlocked { obstacle: Option<String> },
    /// No stance fits at the goal: at every mid-point and heading within its tolerances
    /// both soles stand where that obstacle (grown by the body's radius; `None`: the map's
    /// edge) blocks the body, and a step's support sole must not.
    NoRoomAtGoal { obstacle: Option<String> },
    /// No sequence of free steps leads out from the start: obstacles at foot height all round.
    BoxedIn,
    /// The free floor around the start does not connect to the goal.
    Unreachable,
    /// The search ran out of its budget (expansions) before a plan.
    Budget { expansions: usize },
    /// The caller's time limit or cancel flag stopped the search.
    Interrupted,
}

impl std::fmt::Display for NoPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = |o: &Option<String>| o.as_ref().map_or("the map's edge".to_string(), |n| format!("obstacle \"{n}\""));
        match self {
            NoPlan::GoalBlocked { obstacle } => write!(f, "the goal stance is on or inside {} (grown by the body's radius)", name(obstacle)),
            NoPlan::StartBlocked { obstacle } => write!(f, "the start stance is inside {} (grown by the body's radius)", name(obstacle)),
            NoPlan::NoRoomAtGoal { obstacle } => write!(f, "no stance fits at the goal: its soles would stand in {} (grown by the body's radius)", name(obstacle)),
            NoPlan::BoxedIn => write!(f, "boxed in: no sequence of free steps leads away from the start"),
            NoPlan::Unreachable => write!(f, "unreachable: no free floor connects the start to the goal"),
            NoPlan::Budget { expansions } => write!(f, "no footstep plan within {expansions} expansions"),
            NoPlan::Interrupted => write!(f, "the footstep search was stopped (time limit or cancel)"),
        }
    }
}

/// A footstep plan: the placements after the start stance, in order, and what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct FootstepPlan {
    pub steps: Vec<Footstep>,
    /// The suboptimality bound the plan was proven under (1: optimal on the lattice; NaN for
    /// a plan toward the goal that does not reach it, [`Ending::toward`]).
    pub epsilon: f64,
    pub expansions: usize,
}

/// How a search ends short of its budget or of a proven plan ([`FootstepPlanner::plan_anytime_until`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Ending {
    /// When the budget runs out before any plan: the way to the stance the search got
    /// nearest the goal (by the heuristic: the least floor left over the stride), if that is
    /// at least two steps' worth nearer than the start, instead of [`NoPlan::Budget`]. Its
    /// `epsilon` is NaN: it does not reach the goal. A walk goes as far as the way was found
    /// and leaves the rest to the shorter skills (or another walk from there), where a goal
    /// deep in a narrow pocket (a stance that fits only side-on, reached only by side steps)
    /// defeats the field's heuristic.
    pub toward: bool,
    /// Once a first plan is found, the ε schedule improves it for at most this many times as
    /// many expansions as the first plan took, then the best plan found is returned (with the
    /// ε of the last round completed). The first plans come early (human_across_room's after
    /// about 200 expansions); proving one within ε = 1 takes ten times as many and more.
    pub improve_for: Option<f64>,
}

/// What a search that ran out of its budget got nearest to the goal: the node of the least
/// heuristic (the fewest steps' worth of floor left to walk), if any made progress.
struct Nearest {
    node: usize,
    h: f64,
    g: f64,
}

/// A footstep planner on one scene: the map, the lattice, where their stances can stand,
/// and the scene for the sole tests.
pub struct FootstepPlanner<'s> {
    pub scene: &'s Scene,
    pub map: &'s FloorMap,
    pub lattice: &'s Lattice,
    /// Of `map` for `lattice` ([`StanceMap::new_until`]).
    pub stances: &'s StanceMap,
    /// Steps not to take: `(support, placement)`, compared on the lattice's grid (a walk
    /// re-planning round a footstep its legs could not make).
    pub banned: &'s [(Footstep, Footstep)],
}

struct Node {
    step: Footstep,
    /// The other foot (the support of the next step).
    partner: Footstep,
    parent: Option<usize>,
    g: f64,
    h: f64,
    /// The ARA* round in which the node was last expanded (`usize::MAX`: never).
    closed_in: usize,
}

#[derive(PartialEq)]
struct Open {
    f: f64,
    g: f64,
    node: usize,
}
impl Eq for Open {}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min on f; ties: deeper first (larger g), then older: deterministic.
        o.f.partial_cmp(&self.f).unwrap_or(Ordering::Equal).then_with(|| self.g.partial_cmp(&o.g).unwrap_or(Ordering::Equal)).then_with(|| o.node.cmp(&self.node))
    }
}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// A multiply-rotate hasher (rustc's FxHash scheme) for the search's grid keys, small
/// integers made by the search itself: the default SipHash, built to resist keys chosen by
/// an attacker, costs more than the lookup it serves.
#[derive(Default)]
struct GridHasher(u64);

impl GridHasher {
    fn add(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

impl Hasher for GridHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.add(b as u64);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.add(x);
    }
    fn write_i64(&mut self, x: i64) {
        self.add(x as u64);
    }
    fn write_usize(&mut self, x: usize) {
        self.add(x as u64);
    }
    fn write_isize(&mut self, x: isize) {
        self.add(x as u64);
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

/// The ε schedule of ARA*: a first plan at 1.5, improved down to 1 while the budget lasts.
pub const ARA_EPSILONS: [f64; 3] = [1.5, 1.2, 1.0];

/// A step's cost: one, plus a hundredth per forward reach travelled, so that of plans with
/// as many steps the shorter wins.
fn step_cost(lattice: &Lattice, from: &Footstep, to: &Footstep) -> f64 {
    1.0 + 0.01 * (to.position() - from.position()).length() / lattice.region.forward.max(1e-9)
}

impl FootstepPlanner<'_> {
    /// The obstacle name of a blocking cell.
    fn blocker_name(&self, p: DVec2) -> Option<Option<String>> {
        self.map.body_blocker(p).map(|b| b.map(|k| self.scene.obstacles[k].name.clone()))
    }

    /// ARA* from the stance `(left, right)` to `goal` under `max_expansions`, with the ε
    /// schedule `epsilons` (decreasing, ending at 1 for an optimal plan when the budget
    /// allows; `[1.0]` is plain A*). The best plan found, with the ε it is proven under.
    pub fn plan(&self, left: Footstep, right: Footstep, goal: &StanceGoal, epsilons: &[f64], max_expansions: usize) -> Result<FootstepPlan, NoPlan> {
        self.plan_until(left, right, goal, epsilons, max_expansions, &|| false)
    }

    /// [`FootstepPlanner::plan`] that asks `interrupted` every 64 expansions and gives up
    /// with [`NoPlan::Interrupted`] when it says so.
    pub fn plan_until(&self, left: Footstep, right: Footstep, goal: &StanceGoal, epsilons: &[f64], max_expansions: usize, interrupted: &dyn Fn() -> bool) -> Result<FootstepPlan, NoPlan> {
        self.search(left, right, goal, epsilons, max_expansions, interrupted, Ending::default())
    }

    /// [`FootstepPlanner::plan_until`] that ends as `ending` says: with the way toward the
    /// goal when the budget runs out before any plan, and with the best plan found once the
    /// first plan has been improved for a while. For the walk skill.
    #[allow(clippy::too_many_arguments)]
    pub fn plan_anytime_until(&self, left: Footstep, right: Footstep, goal: &StanceGoal, epsilons: &[f64], max_expansions: usize, ending: Ending, interrupted: &dyn Fn() -> bool) -> Result<FootstepPlan, NoPlan> {
        self.search(left, right, goal, epsilons, max_expansions, interrupted, ending)
    }

    #[allow(clippy::too_many_arguments)]
    fn search(&self, left: Footstep, right: Footstep, goal: &StanceGoal, epsilons: &[f64], max_expansions: usize, interrupted: &dyn Fn() -> bool, ending: Ending) -> Result<FootstepPlan, NoPlan> {
        if let Some(o) = self.blocker_name(goal.mid) {
            return Err(NoPlan::GoalBlocked { obstacle: o });
        }
        let (start_mid, _) = stance_of(&left, &right);
        if let Some(o) = self.blocker_name(start_mid) {
            return Err(NoPlan::StartBlocked { obstacle: o });
        }
        if self.is_goal(&left, &right, goal) {
            return Ok(FootstepPlan { steps: Vec::new(), epsilon: 1.0, expansions: 0 });
        }
        if let Some(obstacle) = self.no_room_at(goal) {
            return Err(NoPlan::NoRoomAtGoal { obstacle });
        }
        // The heuristic's field, rooted at the goal stance's mid-point, over the cells the
        // stances' mid-points can pass.
        let free = self.stances.mask(self.map, start_mid, goal.mid);
        let field = DistanceField::over_until(self.map, free, &[(goal.mid, 0.0)], interrupted).ok_or(NoPlan::Interrupted)?;
        if field.at(start_mid).is_infinite() {
            // No free floor connects them: boxed in when not even a first step is free.
            let first_step = [(left, right), (right, left)].iter().any(|(support, moving)| self.successors(support, moving).next().is_some());
            return Err(if first_step { NoPlan::Unreachable } else { NoPlan::BoxedIn });
        }
        let stride = self.lattice.stride().max(1e-9);
        let heuristic = |a: &Footstep, b: &Footstep| {
            let (mid, yaw) = stance_of(a, b);
            let d = (field.at(mid) - goal.position_tolerance).max(0.0) / (1.0 + GRID_METRIC_ERROR);
            let turn = (wrap(yaw - goal.yaw).abs() - goal.yaw_tolerance).max(0.0);
            (d / stride).max(turn / self.lattice.region.max_turn)
        };
        let mut nodes: Vec<Node> = Vec::new();
        let mut index: HashMap<(i64, i64, i64, Foot), usize, BuildHasherDefault<GridHasher>> = HashMap::default();
        let mut open = BinaryHeap::new();
        // Either foot may step first: two roots, each "just placed" with the other to move.
        for (placed, partner) in [(left, right), (right, left)] {
            let h = heuristic(&placed, &partner);
            nodes.push(Node { step: placed, partner, parent: None, g: 0.0, h, closed_in: usize::MAX });
            open.push(Open { f: epsilons[0] * h, g: 0.0, node: nodes.len() - 1 });
        }
        let mut best_goal: Option<usize> = None;
        // The ε of the last round that ran to its end with a plan: the best plan found since
        // is no worse, so it holds for that one too.
        let mut proven: Option<f64> = None;
        // Nearest the goal so far, among the nodes expanded; a start root's h to beat by two.
        let h_start = nodes[0].h.min(nodes[1].h);
        let mut nearest: Option<Nearest> = None;
        // Expansions when the first plan was found.
        let mut first_at: Option<usize> = None;
        let mut expansions = 0;
        let mut incons: Vec<usize> = Vec::new();
        'rounds: for (round, &eps) in epsilons.iter().enumerate() {
            if round > 0 {
                // The next round: everything open or inconsistent, keyed with the new ε.
                let mut keep: Vec<usize> = open.drain().map(|e| e.node).chain(incons.drain(..)).collect();
                keep.sort_unstable();
                keep.dedup();
                for k in keep {
                    open.push(Open { f: nodes[k].g + eps * nodes[k].h, g: nodes[k].g, node: k });
                }
            }
            while let Some(top) = open.peek() {
                let goal_g = best_goal.map_or(f64::INFINITY, |k| nodes[k].g);
                if goal_g <= top.f {
                    break;
                }
                let Open { f, node: x, .. } = open.pop().expect("peeked");
                let n = &nodes[x];
                if n.closed_in == round || f > n.g + eps * n.h + 1e-12 {
                    continue; // stale entry
                }
                if expansions >= max_expansions || first_at.zip(ending.improve_for).is_some_and(|(e1, k)| expansions as f64 >= e1 as f64 * (1.0 + k)) {
                    break 'rounds;
                }
                if expansions % 64 == 0 && interrupted() {
                    return Err(NoPlan::Interrupted);
                }
                expansions += 1;
                nodes[x].closed_in = round;
                // Only a stance a walk can go on from (its last sole on a cell free for the
                // body: the next search's steps from that sole need it), so that a walk toward
                // the goal ends where another can start.
                if ending.toward && nodes[x].h <= h_start - 2.0 && nearest.as_ref().is_none_or(|n| (nodes[x].h, nodes[x].g) < (n.h, n.g)) && self.map.body_free(nodes[x].step.position()) {
                    nearest = Some(Nearest { node: x, h: nodes[x].h, g: nodes[x].g });
                }
                let (support, moving) = (nodes[x].step, nodes[x].partner);
                let g = nodes[x].g;
                // The closing step: the moving foot placed exactly where it makes the goal
                // stance with the support (off the lattice, as a hybrid A*'s analytic
                // expansion), when that is a free step. A goal stance is a pair of soles: kept
                // as a node of its own, whose parent no later improvement moves.
                if let Some(close) = self.closing_step(&support, &moving, goal) {
                    let ng = g + step_cost(self.lattice, &moving, &close);
                    if best_goal.is_none_or(|b| ng < nodes[b].g) {
                        nodes.push(Node { step: close, partner: support, parent: Some(x), g: ng, h: 0.0, closed_in: usize::MAX });
                        best_goal = Some(nodes.len() - 1);
                        first_at.get_or_insert(expansions);
                    }
                }
                for next in self.successors(&support, &moving) {
                    let ng = g + step_cost(self.lattice, &moving, &next);
                    let h = heuristic(&next, &support);
                    if self.is_goal(&next, &support, goal) {
                        if best_goal.is_none_or(|b| ng < nodes[b].g) {
                            nodes.push(Node { step: next, partner: support, parent: Some(x), g: ng, h: 0.0, closed_in: usize::MAX });
                            best_goal = Some(nodes.len() - 1);
                            first_at.get_or_insert(expansions);
                        }
                        continue;
                    }
                    if !h.is_finite() {
                        continue;
                    }
                    let key = self.lattice.key(&next);
                    let k = match index.get(&key) {
                        Some(&k) if nodes[k].step != next => {
                            // The same state placed elsewhere in its cell: a new node.
                            if ng >= nodes[k].g {
                                continue;
                            }
                            nodes.push(Node { step: next, partner: support, parent: Some(x), g: ng, h, closed_in: usize::MAX });
                            index.insert(key, nodes.len() - 1);
                            nodes.len() - 1
                        }
                        Some(&k) => {
                            if ng >= nodes[k].g {
                                continue;
                            }
                            nodes[k].g = ng;
                            nodes[k].parent = Some(x);
                            nodes[k].partner = support;
                            nodes[k].h = h;
                            k
                        }
                        None => {
                            nodes.push(Node { step: next, partner: support, parent: Some(x), g: ng, h, closed_in: usize::MAX });
                            index.insert(key, nodes.len() - 1);
                            nodes.len() - 1
                        }
                    };
                    if nodes[k].closed_in == round {
                        incons.push(k);
                    } else {
                        open.push(Open { f: ng + eps * nodes[k].h, g: ng, node: k });
                    }
                }
            }
            if best_goal.is_some() {
                // Proven within ε of the optimum when the round ran to its end.
                proven = Some(eps);
            }
        }
        let Some(b) = best_goal else {
            // The search ran out of states before its budget: every sequence of free steps
            // from the start stays enclosed (the body's floor connects, the feet's does not).
            if expansions < max_expansions {
                return Err(NoPlan::BoxedIn);
            }
            return match nearest {
                Some(n) => Ok(FootstepPlan { steps: Self::steps_to(&nodes, n.node), epsilon: f64::NAN, expansions }),
                None => Err(NoPlan::Budget { expansions }),
            };
        };
        Ok(FootstepPlan { steps: Self::steps_to(&nodes, b), epsilon: proven.unwrap_or(f64::INFINITY), expansions })
    }

    /// The placements from the roots to node `b`, in order.
    fn steps_to(nodes: &[Node], b: usize) -> Vec<Footstep> {
        let mut steps = Vec::new();
        let mut k = Some(b);
        while let Some(i) = k {
            if nodes[i].parent.is_some() {
                steps.push(nodes[i].step);
            }
            k = nodes[i].parent;
        }
        steps.reverse();
        steps
    }

    /// When no stance within the goal's tolerances has a sole on a cell free for the body
    /// (the closing step's support needs one): the obstacle blocking the goal's own soles.
    /// Mid-points on the cells within the position tolerance, headings at the goal's and at
    /// both ends of its tolerance.
    fn no_room_at(&self, goal: &StanceGoal) -> Option<Option<String>> {
        let (map, r) = (self.map, goal.position_tolerance);
        let yaws = [goal.yaw, goal.yaw - goal.yaw_tolerance, goal.yaw + goal.yaw_tolerance];
        let n = (r / map.cell).floor() as i64;
        for dj in -n..=n {
            for di in -n..=n {
                let mid = goal.mid + DVec2::new(di as f64, dj as f64) * map.cell;
                if (mid - goal.mid).length() <= r && map.body_free(mid) && yaws.iter().any(|&y| self.stances.feet_free_at(map, mid, y) > 0) {
                    return None;
                }
            }
        }
        let across = DVec2::from_angle(goal.yaw + std::f64::consts::FRAC_PI_2) * 0.5 * self.lattice.region.min_width;
        Some(self.blocker_name(goal.mid + across).or_else(|| self.blocker_name(goal.mid - across)).flatten())
    }

    /// The placements of `moving` from `support` on the lattice that are free: inside the
    /// region once snapped, the sole clear of the obstacles at foot height, the body's axis
    /// clear of their grown footprint on the way from the stance before to the one after.
    fn successors<'a>(&'a self, support: &'a Footstep, moving: &'a Footstep) -> impl Iterator<Item = Footstep> + 'a {
        let (mid0, _) = stance_of(support, moving);
        let frame = support.frame();
        // While the foot swings the body stands over the support sole; after, between.
        let actions: &[[f64; 3]] = if self.map.body_free(support.position()) { &self.lattice.actions } else { &[] };
        actions.iter().filter_map(move |v| {
            let next = self.lattice.snap(support.place_in(frame, moving.foot, *v));
            if !self.lattice.region.contains(moving.foot, support.relative_in(frame, &next)) || self.map.sole_blocker(self.scene, &next).is_some() || self.is_banned(support, &next) {
                return None;
            }
            let (mid1, _) = stance_of(support, &next);
            self.map.body_sweep_free(mid0, mid1).then_some(next)
        })
    }

    /// Whether placing `moving` at `next` from `support` is a free step: inside the region,
    /// the sole clear of the obstacles at foot height, the body's axis clear of their grown
    /// footprint from the stance before to the one after (the checks of `successors`, for a
    /// placement off the lattice: a walk's steps made longer along a straight run).
    pub fn step_free(&self, support: &Footstep, moving: &Footstep, next: &Footstep) -> bool {
        self.lattice.region.contains(next.foot, support.relative(next))
            && self.map.sole_blocker(self.scene, next).is_none()
            && self.map.body_free(support.position())
            && self.map.body_sweep_free(stance_of(support, moving).0, stance_of(support, next).0)
    }

    /// The placement of `moving` that makes, with `support`, the goal stance exactly (its
    /// mid-point and heading), if it is a free step to stand in (see `is_goal`).
    fn closing_step(&self, support: &Footstep, moving: &Footstep, goal: &StanceGoal) -> Option<Footstep> {
        let p = 2.0 * goal.mid - support.position();
        let close = Footstep { foot: moving.foot, x: p.x, y: p.y, yaw: wrap(support.yaw + 2.0 * wrap(goal.yaw - support.yaw)) };
        if !self.is_goal(support, &close, goal) || !self.lattice.region.contains(moving.foot, support.relative(&close)) || self.map.sole_blocker(self.scene, &close).is_some() || self.is_banned(support, &close) {
            return None;
        }
        // As every step: the body stands over the support while the foot swings.
        (self.map.body_free(support.position()) && self.map.body_sweep_free(stance_of(support, moving).0, goal.mid)).then_some(close)
    }

    /// Whether placing `next` from `support` is a banned step (both on the placement grid: a
    /// state cell holds several placements, the narrow, middle and wide steps among them, and
    /// a step that could not be made bans only itself).
    fn is_banned(&self, support: &Footstep, next: &Footstep) -> bool {
        let at = |f: &Footstep| self.lattice.placement_key(f);
        self.banned.iter().any(|(s, n)| at(s) == at(support) && at(n) == at(next))
    }

    /// Whether two soles make the goal stance: the mid-point and heading within the
    /// tolerances, and the feet side by side (neither ahead of the other by more than half a
    /// sole, turned to each other by at most half the largest turn): a stance to stand in.
    pub fn is_goal(&self, a: &Footstep, b: &Footstep, goal: &StanceGoal) -> bool {
        let (mid, yaw) = stance_of(a, b);
        if !((mid - goal.mid).length() <= goal.position_tolerance && wrap(yaw - goal.yaw).abs() <= goal.yaw_tolerance && wrap(b.yaw - a.yaw).abs() <= 0.5 * self.lattice.region.max_turn) {
            return false;
        }
        // Side by side in the stance's own frame (the same whichever sole is asked first).
        let ahead = DVec2::from_angle(-yaw).rotate(b.position() - a.position()).x;
        let half_sole = self.lattice.region.sole_half[a.foot.index()].x.min(self.lattice.region.sole_half[b.foot.index()].x);
        ahead.abs() <= half_sole
    }
}

