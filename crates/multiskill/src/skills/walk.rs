//! The walking skill (issue 16, docs/walking.md): from double support, a footstep plan to a
//! goal stance (`crate::footsteps`), walked in the dynamic gait (`GaitMotion`: the weight
//! carried from sole to sole, balanced by its zero-moment point), its straight runs in the
//! longer steps that gait makes (`Walk::lengthened`). Where the gait cannot be made, the
//! plan is walked statically, as the step and balance skills' own motions: per footstep a
//! weight shift (the centre of mass over the support sole, the trunk upright and turned
//! halfway to the next sole) and a step of the free foot, each statically balanced. At the
//! end a shift back to both feet, upright at the standing height.
//!
//! Parameter `[x, y, yaw]`: the goal stance (the soles' mid-point on the floor and the
//! heading). Sampling puts it where the reach is feasible: the nearest free floor (the
//! obstacles grown by the body's radius) from which the target is within the arm's reach of
//! its shoulder, facing the target.

use std::sync::{Arc, Mutex};

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::arms_in::{arms_motion, ArmsIn};
use super::gait::{GaitMotion, GaitSpec, GaitTiming};
use super::step::{Swing, LIFTS};
use super::{mode_of, solves_throughout, Balance, BalanceSettings, Context, Goal, Motion, MotionBase, Param, ParamDecl, ParamSpace, RepeatRule, Skill, SkillFailure, SkillKind, State, Step, StepSettings};
use crate::footsteps::{stance_of, wrap, BodyFootprint, DistanceField, Ending, FloorMap, Foot, Footstep, FootstepPlan, FootstepPlanner, Lattice, NoPlan, StanceGoal, StanceMap, ARA_EPSILONS};
use crate::math::{DQuat, DVec2, DVec3, Pose};
use crate::model::{Humanoid, LimbName};
use crate::validity::{Contact, Mode};

/// The walk's settings, relative to the model where they are sizes.
#[derive(Debug, Clone, PartialEq)]
pub struct WalkSettings {
    /// The goal stance puts the target this fraction of the arm's reach from its shoulder.
    pub reach_fraction: f64,
    /// The footstep search's budget (lattice states expanded).
    pub max_expansions: usize,
    /// Once the footstep search has a first plan, it improves it for at most this many times
    /// as many expansions again ([`Ending::improve_for`]). Not longer: the better plans take
    /// more of the longest steps, which the walking lattice checked only in a straight gait,
    /// and after a turn the legs cannot make some of them; each such footstep costs the walk
    /// a repair, a search of the whole budget. With 10, human_across_room's plans took 3-6x
    /// as long as with 1 (4 seeds, before the walk preferred the standing orbits), for plans
    /// 4 steps shorter.
    pub improve_for: f64,
    /// The floor map's margin around the start, the target and the obstacles, × the leg length.
    pub map_margin: f64,
    /// Floor cells per sole width (the map's and the lattice's resolution).
    pub cells_per_sole: f64,
    /// The walking height's largest lowering below standing, × the leg length (the lattice
    /// keeps the steps the free leg reaches from the root over the support sole there).
    pub max_drop: f64,
    /// 1: the footsteps are walked in the dynamic gait (`GaitMotion`: the weight carried
    /// from sole to sole, balanced by the zero-moment point), and statically (a weight shift
    /// and a step per footstep) only where that cannot be made; 0: statically always.
    pub dynamic_gait: usize,
    /// The dynamic gait's single support, double support between steps, and first and last
    /// transfer (from and to rest), × the cart-table time constant √(z_c / g) (`GaitTiming`).
    pub gait_single: f64,
    pub gait_double: f64,
    pub gait_transfer: f64,
    /// 1 (with the dynamic gait): the footstep plan's straight runs are walked in as few
    /// steps as the dynamic gait makes (`Walk::lengthened`), longer than the lattice's,
    /// which the static gait must walk (the human's 0.19 m); 0: the plan's steps as they are.
    /// On by default since session 21, when MuJoCo's inverse dynamics kept the ZMP of the
    /// human's 0.32 m steps 1 cm inside the soles (session 20's gait had it up to 7 cm
    /// outside: docs/walking.md). The first walk with it in a process finds the longest steps
    /// (`long_step_table`, once per model: about 0.15 s for the human).
    pub long_steps: usize,
}

super::named_settings!(WalkSettings, reals: [reach_fraction, improve_for, map_margin, cells_per_sole, max_drop, gait_single, gait_double, gait_transfer], counts: [max_expansions, dynamic_gait, long_steps]);

impl Default for WalkSettings {
    fn default() -> Self {
        let gait = GaitTiming::default();
        WalkSettings {
            reach_fraction: 0.8,
            max_expansions: 20000,
            improve_for: 1.0,
            map_margin: 1.0,
            cells_per_sole: 3.0,
            max_drop: 0.1,
            dynamic_gait: 1,
            gait_single: gait.single,
            gait_double: gait.double,
            gait_transfer: gait.first,
            long_steps: 1,
        }
    }
}

/// The floor of one scene as the walk sees it, made once per scene and model.
struct Floor {
    key: (usize, usize),
    map: Arc<FloorMap>,
    lattice: Arc<Lattice>,
    stances: Arc<StanceMap>,
    /// The field rooted at the last start stance asked about (its cell), for sampling.
    start_field: Option<((usize, usize), Arc<DistanceField>)>,
    /// The walking height's lowering below standing, m.
    drop: f64,
    /// Walks that failed on this floor, in halves: a footstep search that found no plan
    /// counts two, a plan whose footsteps could not be made one (another goal stance may
    /// do). After `GIVE_UP_AFTER` whole failures the walk is not tried again here (each
    /// spent a search).
    half_failures: usize,
    /// The stances (the map cell of the mid-point, the heading in the lattice's yaw bins)
    /// from which a walk went only part of the way: from there the planner walks on from
    /// where that walk ended, and another goal stance's search from the same stance would
    /// spend its budget the same way.
    toward_from: Vec<(usize, usize, i64)>,
    /// The points the map was made around (the arms-in map is made around the same).
    points: Vec<DVec2>,
    /// The floor as the body with its arms in sees it (`ArmsIn`): made the first time a goal
    /// stance is wanted that the standing body cannot walk to; `Some(None)` when the model
    /// has no arms-in posture that narrows it.
    arms_in: Option<Option<ArmsInFloor>>,
}

/// The floor for the body with its arms in: its posture, the map of its narrower cylinder,
/// the stances it can take there, and the field from the last start asked about.
struct ArmsInFloor {
    arms: Arc<ArmsIn>,
    map: Arc<FloorMap>,
    stances: Arc<StanceMap>,
    start_field: Option<((usize, usize), Arc<DistanceField>)>,
}

/// A floor as one posture sees it: the map, its stances, the field from the start.
struct FloorView {
    map: Arc<FloorMap>,
    stances: Arc<StanceMap>,
    field: Arc<DistanceField>,
}

/// Failed footstep searches on one floor after which the walk gives up there (each spends
/// the whole budget; the step and balance skills remain).
const GIVE_UP_AFTER: usize = 2;

/// The dynamic gait's walking heights tried about the static gait's, in steps of this × the
/// leg length (lower first: with the centre of mass carried ahead of the support sole, the
/// legs reach farther than over it).
const GAIT_LOWERING: f64 = 0.02;

/// The dynamic gait's walking heights, tried in this order, × `GAIT_LOWERING` × the leg
/// length about the static gait's.
const GAIT_HEIGHTS: [f64; 7] = [0.0, -0.5, -1.0, -2.0, -3.0, 1.0, 2.0];

/// How many of `GAIT_HEIGHTS` (first, with the ZMP at the soles' centres) the long steps are
/// tried at, in the walk and in `Walk::long_step_table`: a long step the gait makes lower.
const LONG_STEP_HEIGHTS: usize = 2;

/// The least a dynamic gait's swing foot rises in place before it moves along the floor, m:
/// `plan.quality()`'s floor band (a foot that moves lower slides, issue 16).
const SWING_CLEARANCE: f64 = 0.005;

/// Footsteps a walk may re-plan round (each a search from where it got to, without the
/// steps that could not be made; a step back over the footstep before counts as one more)
/// before it ends or fails.
const MAX_REPAIRS: usize = 4;

/// A footstep plan on from a state, without the steps given: a walk's repair.
type Replan<'a> = dyn Fn(&State, &[(Footstep, Footstep)]) -> Option<Vec<Footstep>> + 'a;

/// Values that depend on the model, the step skill's settings and a key of reals alone (a
/// lattice's actions), remembered for the process: per model while it lives, a few models
/// at most.
struct ModelMemo<T> {
    entries: Mutex<Vec<MemoEntry<T>>>,
}

/// A remembered value: the model (while it lives), the step settings and the key it is for.
type MemoEntry<T> = (std::sync::Weak<Humanoid>, StepSettings, Vec<f64>, T);

impl<T: Clone> ModelMemo<T> {
    const fn new() -> Self {
        ModelMemo { entries: Mutex::new(Vec::new()) }
    }

    /// The value remembered for `h`, `step` and `key`, or `make`'s (remembered when `Some`).
    /// `make` runs without the lock: two threads may both make it, and both get the same.
    fn get_or_make(&self, h: &Arc<Humanoid>, step: &StepSettings, key: &[f64], make: impl FnOnce() -> Option<T>) -> Option<T> {
        let same = |e: &MemoEntry<T>| e.0.upgrade().is_some_and(|m| Arc::ptr_eq(&m, h)) && e.1 == *step && e.2 == key;
        if let Some(e) = self.entries.lock().unwrap_or_else(|e| e.into_inner()).iter().find(|e| same(e)) {
            return Some(e.3.clone());
        }
        let value = make()?;
        let mut guard = self.entries.lock().unwrap_or_else(|e| e.into_inner());
        // Models dropped since are forgotten.
        guard.retain(|e| e.0.strong_count() > 0);
        if guard.len() >= 8 {
            guard.remove(0);
        }
        guard.push((Arc::downgrade(h), step.clone(), key.to_vec(), value.clone()));
        Some(value)
    }
}

/// Walk to a goal stance.
pub struct Walk {
    pub settings: WalkSettings,
    step: Step,
    /// The weight shifts: the balance skill, allowed to rise as far as it may go down (a
    /// walk ends back at the standing height).
    balance: Balance,
    space: ParamSpace,
    floor: Mutex<Option<Floor>>,
    /// Footstep searches run (`footstep_searches`).
    searches: std::sync::atomic::AtomicUsize,
    /// Whether the model (by address) walks at all (`Walk::walks`).
    model_walks: Mutex<Option<(usize, bool)>>,
    /// The goal the walk is for, and the root position of the task's start, when it was
    /// made for a task ([`Walk::for_task`]): it then applies only when that goal needs a
    /// walk from the start, and in the states that still need one.
    task: Option<(Goal, DVec2)>,
}

impl Walk {
    pub fn new(settings: WalkSettings, step: StepSettings) -> Walk {
        let bs = BalanceSettings::default();
        let balance = Balance::new(BalanceSettings { up: bs.down, max_repeat: 0, ..bs }).with_standing_orbits();
        let pi = std::f64::consts::PI;
        let big = 1e6;
        let d = |name, unit, lower, upper| ParamDecl { name, unit, lower, upper };
        let space = ParamSpace { params: vec![d("x", "m", -big, big), d("y", "m", -big, big), d("yaw", "rad", -pi, pi)] };
        Walk { settings, step: Step::new(None, step), balance, space, floor: Mutex::new(None), searches: Default::default(), model_walks: Mutex::new(None), task: None }
    }

    /// A walk for one task, from `start` to `goal`: applicable only if the goal needs a walk
    /// from the start (see `needed`), and then only from a stance that still needs one, so
    /// that elsewhere the planner does not even try it. A task that starts within short
    /// repositioning of its target is the step and balance skills' throughout: the states
    /// that stepped away from the target on the way are theirs to bring back, and a walk
    /// tried from them costs a footstep search each.
    pub fn for_task(settings: WalkSettings, step: StepSettings, goal: &Goal, start: &State) -> Walk {
        Walk { task: Some((goal.clone(), DVec2::new(start.q[0], start.q[1]))), ..Walk::new(settings, step) }
    }

    fn leg_length(ctx: &Context) -> f64 {
        ctx.ik.chain(LimbName::LeftLeg).length().min(ctx.ik.chain(LimbName::RightLeg).length())
    }

    /// The floor map, lattice and stance map of the context's scene and model (made on first
    /// use). `None` when the context's interrupt stopped their making (nothing is kept).
    fn floor(&self, ctx: &Context, points: &[DVec2]) -> Option<(Arc<FloorMap>, Arc<Lattice>, Arc<StanceMap>)> {
        let key = (Arc::as_ptr(&ctx.scene) as usize, Arc::as_ptr(&ctx.humanoid) as usize);
        let mut guard = self.floor.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(f) = guard.as_ref().filter(|f| f.key == key) {
            return Some((f.map.clone(), f.lattice.clone(), f.stances.clone()));
        }
        let h = &*ctx.humanoid;
        let l = Walk::leg_length(ctx);
        let region = self.step.region(ctx);
        let cell = self.cell(&region);
        // The swing foot rises to the step's lift; the sole keeps the step's gap from an obstacle.
        let body = BodyFootprint::of(h, self.step.settings.lift * l + region.gap, region.gap);
        let map = Arc::new(FloorMap::around(&ctx.scene, &body, points, self.settings.map_margin * l, cell));
        // Steps placed on a grid fine enough for the lateral range; states on a grid of the
        // floor's cell.
        let (lattice, drop) = self.walking_lattice_cached(ctx, Lattice::on_floor(region, map.cell))?;
        // A body whose walkable forward steps are shorter than two of the map's cells cannot
        // advance on the lattice at its own resolution (a snapped step moves it a cell or
        // none: the search only runs out of its budget): it does not walk, it steps.
        let half_failures = if Walk::advances(&lattice, map.cell) { 0 } else { 2 * GIVE_UP_AFTER };
        let stances = Arc::new(StanceMap::new_until(&map, &lattice, &|| ctx.interrupt.interrupted())?);
        let lattice = Arc::new(lattice);
        *guard = Some(Floor { key, map: map.clone(), lattice: lattice.clone(), stances: stances.clone(), start_field: None, drop, half_failures, toward_from: Vec::new(), points: points.to_vec(), arms_in: None });
        Some((map, lattice, stances))
    }

    /// The floor map's cell, m: a sole's width over `cells_per_sole`.
    fn cell(&self, region: &crate::footsteps::StepRegion) -> f64 {
        let sole_width = region.sole_half[0].y.min(region.sole_half[1].y) * 2.0;
        sole_width / self.settings.cells_per_sole.max(1.0)
    }

    /// The walking height's lowering for this model, without a floor map (a walk made from
    /// its memo needs no map): the walking lattice's, remembered per model for the process.
    /// `None` when the context's interrupt stopped its making.
    fn gait_drop(&self, ctx: &Context) -> Option<f64> {
        let region = self.step.region(ctx);
        let cell = self.cell(&region);
        self.walking_lattice_cached(ctx, Lattice::on_floor(region, cell)).map(|(_, drop)| drop)
    }

    /// Footstep searches this walk has run (each a `Walk::instantiate` that got as far as
    /// one): what a walk made from its memo skips.
    pub fn footstep_searches(&self) -> usize {
        self.searches.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// The lattice's actions this body can walk: for each action and either foot, the step
    /// of a straight gait (the free foot from the mirror of the action, behind, to the action,
    /// ahead) with the root over the support sole at the walking height, every phase of it
    /// solved by the leg's IK within its limits. Of the walking heights from standing down to
    /// `max_drop`, the least lowered that keeps the most actions; its lowering (m) comes with
    /// it. (The step region bounds where a sole may go relative to the other; with the weight
    /// all on one foot the hip is over that foot, and a long or wide step is beyond the other
    /// leg's reach or its ankle's limits from there.)
    /// `None` when the context's interrupt stopped it.
    fn walking_lattice(&self, ctx: &Context, mut lattice: Lattice) -> Option<(Lattice, f64)> {
        let l = Walk::leg_length(ctx);
        // The legs against each other (a narrow step swings the thigh into the other one);
        // balance and the scene are the walk's own checks, where it is.
        let empty = crate::scene::Scene::empty();
        let options = crate::validity::Options { balance: false, obstacles: false, ..Default::default() };
        let mut checker = crate::validity::Checker::with_options(&ctx.humanoid, &empty, options);
        let mut best: (usize, f64, Vec<[f64; 3]>) = (0, 0.0, Vec::new());
        for k in 0..=4 {
            let drop = self.settings.max_drop * l * k as f64 / 4.0;
            let mut kept: Vec<[f64; 3]> = Vec::new();
            for v in &lattice.actions {
                if ctx.interrupt.interrupted() {
                    return None;
                }
                if [Foot::Left, Foot::Right].iter().all(|&free| self.gait_step_solves(ctx, &mut checker, free, *v, drop)) {
                    kept.push(*v);
                }
            }
            if kept.len() > best.0 {
                best = (kept.len(), drop, kept);
            }
        }
        lattice.actions = best.2;
        Some((lattice, best.1))
    }

    /// [`Walk::walking_lattice`], remembered per model and settings for the process: it
    /// depends on neither the scene nor the task, and costs tens of milliseconds (every
    /// action's gait step solved and checked at five heights).
    fn walking_lattice_cached(&self, ctx: &Context, lattice: Lattice) -> Option<(Lattice, f64)> {
        static MEMO: ModelMemo<(Vec<[f64; 3]>, f64)> = ModelMemo::new();
        let key = [self.settings.max_drop, self.settings.cells_per_sole, lattice.cell];
        let (actions, drop) = MEMO.get_or_make(&ctx.humanoid, &self.step.settings, &key, || self.walking_lattice(ctx, lattice.clone()).map(|(l, d)| (l.actions, d)))?;
        Some((Lattice { actions, ..lattice }, drop))
    }

    /// The dynamic gait's longest straight step (m) per lateral distance between the soles'
    /// centres (m, increasing): for each of the walking lattice's but the widest (widened by
    /// the grid's snap), its longest forward step, then longer ones up to the step region's
    /// reach in sixths of the rest, while the dynamic gait walks them (`Walk::gait_walks`,
    /// from the body lowered to the walking height or a little lower). Remembered per model
    /// and settings for the process (each try is a gait made and checked: milliseconds).
    /// `None` when the context's interrupt stopped it.
    fn long_step_table(&self, ctx: &Context) -> Option<Vec<(f64, f64)>> {
        static MEMO: ModelMemo<Vec<(f64, f64)>> = ModelMemo::new();
        let region = self.step.region(ctx);
        let cell = self.cell(&region);
        let full = Lattice::on_floor(region.clone(), cell);
        let (walking, drop) = self.walking_lattice_cached(ctx, full.clone())?;
        let s = &self.settings;
        let key = [s.max_drop, s.cells_per_sole, cell, s.gait_single, s.gait_double, s.gait_transfer];
        MEMO.get_or_make(&ctx.humanoid, &self.step.settings, &key, || {
            let h = &*ctx.humanoid;
            // The legs against each other and the gait's balance point; the scene is the
            // walk's own check, where it is.
            let bare = Context { scene: Arc::new(crate::scene::Scene::empty()), ..ctx.clone() };
            let options = crate::validity::Options { obstacles: false, ..Default::default() };
            let mut checker = crate::validity::Checker::with_options(h, &bare.scene, options);
            let standing = State { q: h.standing.clone(), t: 0.0, mode: Mode::STANDING };
            let com = h.com(&h.fk(&h.standing)).truncate();
            let [lf, rf] = Walk::feet(ctx, &h.standing);
            let l = Walk::leg_length(ctx);
            let lowered: Vec<State> = GAIT_HEIGHTS[..LONG_STEP_HEIGHTS]
                .iter()
                .filter_map(|k| self.shift(&bare, &standing, com, stance_of(&lf, &rf).1, (h.standing[2] - drop + GAIT_LOWERING * l * k).min(h.standing[2])).ok())
                .map(|m| State { q: m.base().end.clone(), t: 0.0, mode: m.end_mode() })
                .filter(|st| st.mode == Mode::STANDING)
                .collect();
            // The walking lattice's lateral distances but the lattice's widest (stepping
            // aside, not walking).
            let widest = full.actions.iter().map(|v| v[1]).fold(0.0, f64::max);
            let mut widths: Vec<f64> = walking.actions.iter().map(|v| v[1]).filter(|&w| w < widest).collect();
            widths.sort_by(f64::total_cmp);
            widths.dedup();
            // A plan's placements are snapped to the grid, up to half a cell's diagonal from
            // the lattice's actions (`Lattice::new`): each width is tried that much wider.
            let snap = full.snap_reach();
            let mut table = Vec::new();
            for w0 in widths {
                let w = w0 + snap;
                let mut longest = walking.actions.iter().filter(|v| v[1] == w0 && v[2] == 0.0).map(|v| v[0]).fold(0.0, f64::max);
                let more = (region.forward - longest) / 6.0;
                for _ in 0..6 {
                    if ctx.interrupt.interrupted() {
                        return None;
                    }
                    let dx = longest + more;
                    if more <= 0.0 || !lowered.iter().any(|st| self.gait_walks(&bare, &mut checker, st, [dx, w, 0.0])) {
                        break;
                    }
                    longest = dx;
                }
                table.push((w, longest));
            }
            Some(table)
        })
    }

    /// Whether the dynamic gait walks action `v` from `lowered` (the body at rest at the
    /// walking height, both feet down): four footsteps of it, the left foot first (the first
    /// from the feet side by side, the rest from the action's mirror behind to it ahead, the
    /// stride `gait_step_solves` tests the static gait's step over), the ZMP at the soles'
    /// centres, checked by `checker` at the search's resolution: a screen (the walk checks
    /// what it makes at its own, and walks the plan's own steps where that fails).
    fn gait_walks(&self, ctx: &Context, checker: &mut crate::validity::Checker, lowered: &State, v: [f64; 3]) -> bool {
        let mut feet = Walk::feet(ctx, &lowered.q);
        let mut free = Foot::Left;
        let steps: Vec<Footstep> = (0..4)
            .map(|_| {
                let f = feet[free.other().index()].place(free, v);
                feet[free.index()] = f;
                free = free.other();
                f
            })
            .collect();
        let (timing, lift, swings) = self.gait_spec(ctx);
        let spec = GaitSpec { timing, lift, swings: &swings, inward: 0.0 };
        // The search's resolution: a screen (the walk is checked at its own).
        let res = super::Resolution { max_travel: 0.03, max_joint: 3f64.to_radians() };
        GaitMotion::new(ctx, lowered, &steps, &spec, Param::new(&[])).is_ok_and(|g| super::validate_motion(&g, checker, &res).is_ok())
    }

    /// The dynamic gait's timing, peak lift (m) and swings, in the order tried: risen in place
    /// as little as clears the floor band (`SWING_CLEARANCE`; then the rest, least first):
    /// the human's whole lift risen a tenth (8 mm), hoap3's a quarter (5 mm). The foot then
    /// moves along the floor over most of the swing, and the swing leg's momentum, which the
    /// body's balance answers for, grows with the square of its speed. (The human's half lift
    /// risen a quarter first had the foot move over less of the swing, and the multi-body
    /// ZMP went up to 11 cm outside the soles in MuJoCo's inverse dynamics, against 2.8 cm.)
    fn gait_spec(&self, ctx: &Context) -> (GaitTiming, f64, Vec<Swing>) {
        let s = &self.settings;
        let lift = self.step.settings.lift * Walk::leg_length(ctx);
        let risen = |w: &Swing| w.rise * w.height * lift;
        let mut swings: Vec<Swing> = Swing::tried().collect();
        swings.sort_by(|a, b| (risen(a) < SWING_CLEARANCE).cmp(&(risen(b) < SWING_CLEARANCE)).then(risen(a).total_cmp(&risen(b))));
        (GaitTiming { single: s.gait_single, double: s.gait_double, first: s.gait_transfer }, lift, swings)
    }

    /// Whether the straight-gait step of `free` by action `v` solves at every phase (see
    /// `walking_lattice`), the root `drop` below standing, and passes `checker`.
    fn gait_step_solves(&self, ctx: &Context, checker: &mut crate::validity::Checker, free: Foot, v: [f64; 3], drop: f64) -> bool {
        let h = &*ctx.humanoid;
        let support = Footstep { foot: free.other(), x: 0.0, y: 0.0, yaw: 0.0 };
        let behind = support.place(free, [-v[0], v[1], -v[2]]);
        let stand = Humanoid::root_pose(&h.standing);
        let mut q = h.standing.clone();
        let mut root = DVec3::new(0.0, 0.0, stand.translation.z - drop);
        let rot = stand.rotation;
        for _ in 0..3 {
            super::write_root(&mut q, &Pose::from_parts(root, rot));
            for f in [support, behind] {
                let limb = h.limb(f.foot.leg());
                let t_w_base = h.frame_pose_of(&q, limb.base_frame);
                let orbit = crate::ik::OrbitChoice::Intervals { preferred: ctx.ik.orbit_angle(f.foot.leg(), &h.standing).unwrap_or(0.0) };
                if ctx.ik.solve(h, f.foot.leg(), &crate::ik::IkTarget::Pose(t_w_base.inverse() * f.pose()), orbit, &mut q).is_err() {
                    return false;
                }
            }
            let com = h.com(&h.fk(&q)).truncate();
            root += (Walk::weight_point(ctx, &support, 2.0 * crate::validity::Options::default().balance_margin) - com).extend(0.0);
        }
        let mut mode = Mode::STANDING;
        mode.0[free.index()] = Contact::Free;
        let state = State { q, t: 0.0, mode };
        Swing::tried().any(|swing| {
            self.step
                .instantiate_swing(ctx, &state, &Param::new(&v), swing)
                .and_then(|m| solves_throughout(m.as_ref()).map(|_| m))
                .is_ok_and(|m| super::validate_motion(m.as_ref(), checker, &super::Resolution::default()).is_ok())
        })
    }

    /// Whether a lattice's longest forward step covers two cells of `cell` metres (see `floor`).
    fn advances(lattice: &Lattice, cell: f64) -> bool {
        lattice.actions.iter().map(|a| a[0]).fold(0.0, f64::max) >= 2.0 * cell
    }

    /// Whether the context's model walks at all: its walking lattice's longest forward step
    /// covers two floor cells (see `floor`). Known from the model alone (its walking lattice
    /// is remembered per model and process), so that a model that cannot walk (hoap3, see
    /// docs/walking.md) costs no floor map per plan: 0.5 ms of hoap3_box's 2.7.
    fn walks(&self, ctx: &Context) -> bool {
        let model = Arc::as_ptr(&ctx.humanoid) as usize;
        let mut known = self.model_walks.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((m, walks)) = *known {
            if m == model {
                return walks;
            }
        }
        let region = self.step.region(ctx);
        let cell = self.cell(&region);
        // Not known when the interrupt stopped the walking lattice's making: not kept.
        let Some((lattice, _)) = self.walking_lattice_cached(ctx, Lattice::on_floor(region, cell)) else {
            return false;
        };
        let walks = Walk::advances(&lattice, cell);
        *known = Some((model, walks));
        walks
    }

    /// Whether footstep searches on this context's floor failed often enough to stop trying.
    fn given_up(&self, ctx: &Context) -> bool {
        let key = (Arc::as_ptr(&ctx.scene) as usize, Arc::as_ptr(&ctx.humanoid) as usize);
        self.floor.lock().unwrap_or_else(|e| e.into_inner()).as_ref().is_some_and(|f| f.key == key && f.half_failures >= 2 * GIVE_UP_AFTER)
    }

    /// The key of `q`'s stance on this context's floor (see `Floor::toward_from`), if the
    /// floor is made and the stance on it.
    fn stance_key(f: &Floor, ctx: &Context, q: &[f64]) -> Option<(usize, usize, i64)> {
        let [l, r] = Walk::feet(ctx, q);
        let (mid, yaw) = stance_of(&l, &r);
        let (i, j) = f.map.cell_of(mid)?;
        Some((i, j, crate::math::round_i64(yaw / f.lattice.yaw_bin)))
    }

    /// Whether a walk from `q`'s stance went only part of the way (see `Floor::toward_from`).
    fn walked_toward_from(&self, ctx: &Context, q: &[f64]) -> bool {
        let key = (Arc::as_ptr(&ctx.scene) as usize, Arc::as_ptr(&ctx.humanoid) as usize);
        let guard = self.floor.lock().unwrap_or_else(|e| e.into_inner());
        guard.as_ref().filter(|f| f.key == key).is_some_and(|f| Walk::stance_key(f, ctx, q).is_some_and(|k| f.toward_from.contains(&k)))
    }

    fn note_toward_from(&self, ctx: &Context, q: &[f64]) {
        if let Some(f) = self.floor.lock().unwrap_or_else(|e| e.into_inner()).as_mut() {
            if let Some(k) = Walk::stance_key(f, ctx, q) {
                f.toward_from.push(k);
            }
        }
    }

    fn note_failure(&self, halves: usize) {
        if let Some(f) = self.floor.lock().unwrap_or_else(|e| e.into_inner()).as_mut() {
            f.half_failures += halves;
        }
    }

    /// The walking height's lowering for this context (made with the floor).
    fn walking_drop(&self) -> f64 {
        self.floor.lock().unwrap_or_else(|e| e.into_inner()).as_ref().map_or(0.0, |f| f.drop)
    }

    /// The field of the free floor connected to `from` (cached for the last start), on the
    /// standing floor or, `arms_in`, on the arms-in floor.
    fn start_field_of(&self, ctx: &Context, arms_in: bool, map: &FloorMap, stances: &StanceMap, from: DVec2) -> Option<Arc<DistanceField>> {
        let cell = map.cell_of(from)?;
        let mut guard = self.floor.lock().unwrap_or_else(|e| e.into_inner());
        let f = guard.as_mut()?;
        let slot = if arms_in { &mut f.arms_in.as_mut()?.as_mut()?.start_field } else { &mut f.start_field };
        if let Some((c, field)) = slot {
            if *c == cell {
                return Some(field.clone());
            }
        }
        // Over the cells a walk's stances can pass: a stance beyond a passage no stance fits
        // through is not offered.
        let field = Arc::new(DistanceField::over_until(map, stances.mask(map, from, from), &[(from, 0.0)], &|| ctx.interrupt.interrupted())?);
        *slot = Some((cell, field.clone()));
        Some(field)
    }

    /// The arms-in posture and the floor as the body with its arms in sees it (made on first
    /// use, around the standing floor's points, which must be made): `None` when the model
    /// has no arms-in posture that narrows it, or the interrupt stopped the making.
    fn arms_in_floor(&self, ctx: &Context) -> Option<(Arc<ArmsIn>, Arc<FloorMap>, Arc<StanceMap>)> {
        let key = (Arc::as_ptr(&ctx.scene) as usize, Arc::as_ptr(&ctx.humanoid) as usize);
        let mut guard = self.floor.lock().unwrap_or_else(|e| e.into_inner());
        let f = guard.as_mut().filter(|f| f.key == key)?;
        if let Some(made) = &f.arms_in {
            return made.as_ref().map(|a| (a.arms.clone(), a.map.clone(), a.stances.clone()));
        }
        let Some(arms) = ArmsIn::cached(&ctx.humanoid, &ctx.ik) else {
            f.arms_in = Some(None);
            return None;
        };
        let l = Walk::leg_length(ctx);
        let region = self.step.region(ctx);
        let body = BodyFootprint::at(&ctx.humanoid, &arms.q, self.step.settings.lift * l + region.gap, region.gap);
        let map = Arc::new(FloorMap::around(&ctx.scene, &body, &f.points, self.settings.map_margin * l, self.cell(&region)));
        let stances = Arc::new(StanceMap::new_until(&map, &f.lattice, &|| ctx.interrupt.interrupted())?);
        f.arms_in = Some(Some(ArmsInFloor { arms: arms.clone(), map: map.clone(), stances: stances.clone(), start_field: None }));
        Some((arms, map, stances))
    }

    /// The floor from `from` as the standing body (`arms_in` false) or the body with its arms
    /// in sees it: its map, stances and field.
    fn view(&self, ctx: &Context, arms_in: bool, from: DVec2, to: DVec2) -> Option<FloorView> {
        let (map, _, stances) = self.floor(ctx, &[from, to])?;
        let (map, stances) = if arms_in {
            let (_, m, s) = self.arms_in_floor(ctx)?;
            (m, s)
        } else {
            (map, stances)
        };
        let field = self.start_field_of(ctx, arms_in, &map, &stances, from)?;
        Some(FloorView { map, stances, field })
    }

    /// The arms-in posture a walk from `state` to the stance `p` takes: where the standing
    /// body's floor does not take it there (the stance not connected to the start, or no
    /// room for both soles) and the arms-in floor does, or where the standing body's way goes
    /// round (longer than the straight line by more than two of the longest steps) and the
    /// arms-in floor's way is more than two of the longest steps shorter: a person squeezes
    /// through a gap rather than walk round the room (the arms' motions in and out cost
    /// about as long as one of the human's steps). `None`: the arms stay as they are.
    fn arms_in_for(&self, ctx: &Context, state: &State, p: &[f64]) -> Option<Arc<ArmsIn>> {
        let [l, r] = Walk::feet(ctx, &state.q);
        let (mid, _) = stance_of(&l, &r);
        let goal = DVec2::new(p[0], p[1]);
        let reaches = |v: &FloorView| v.field.connected(goal) && v.stances.feet_free_at(&v.map, goal, p[2]) == 2;
        let standing = self.view(ctx, false, mid, goal)?;
        let two_steps = Walk::two_steps(ctx, &self.step.settings);
        let shorter_than = if reaches(&standing) {
            let walked = standing.field.at(goal);
            // Straight there (give or take two steps): no way in could be shorter, and the
            // arms-in floor is not made.
            if walked <= (goal - mid).length() + two_steps {
                return None;
            }
            walked - two_steps
        } else {
            f64::INFINITY
        };
        let inside = self.view(ctx, true, mid, goal)?;
        (reaches(&inside) && inside.field.at(goal) < shorter_than).then(|| self.arms_in_floor(ctx).map(|(a, _, _)| a)).flatten()
    }

    /// Two of the step region's longest steps, m: how much nearer (or shorter) a way must be
    /// for the walk to take the arms in for it.
    fn two_steps(ctx: &Context, step: &StepSettings) -> f64 {
        2.0 * step.forward * Walk::leg_length(ctx)
    }

    /// Where a weight shift puts the centre of mass over the support sole: on its inner side
    /// (towards the free foot), `edge` inside its edge — a person shifts no further than
    /// needed, and the hip then stays within the free leg's reach.
    fn weight_point(ctx: &Context, support: &Footstep, edge: f64) -> DVec2 {
        let half = 0.5 * ctx.humanoid.limb(support.foot.leg()).sole();
        let inward = (half.y - edge).max(0.0);
        // The free foot is on the support's left when the support is the right foot.
        let side = if support.foot == Foot::Right { 1.0 } else { -1.0 };
        support.position() + DVec2::from_angle(support.yaw).rotate(DVec2::new(0.0, side * inward))
    }

    /// The soles of `q` as footsteps.
    fn feet(ctx: &Context, q: &[f64]) -> [Footstep; 2] {
        let h = &*ctx.humanoid;
        let poses = h.fk(q);
        [Foot::Left, Foot::Right].map(|foot| {
            let p = h.frame_pose(&poses, h.limb(foot.leg()).end_frame);
            let fwd = p.rotation * DVec3::X;
            Footstep { foot, x: p.translation.x, y: p.translation.y, yaw: fwd.y.atan2(fwd.x) }
        })
    }

    /// The arm that will reach (the goal's, or the one nearer the target) and its shoulder's
    /// offset from the soles' mid-point in the stance frame, and its reach.
    fn arm_offset(ctx: &Context, goal: &Goal) -> (DVec3, f64) {
        let h = &*ctx.humanoid;
        let q = &h.standing;
        let poses = h.fk(q);
        let [l, r] = Walk::feet(ctx, q);
        let (mid, yaw) = stance_of(&l, &r);
        let frame = Pose::from_parts(mid.extend(0.0), DQuat::from_rotation_z(yaw));
        let arms = match goal.hand {
            Some(a) => vec![a],
            None => vec![LimbName::RightArm, LimbName::LeftArm],
        };
        // Either hand: the right one (the choice only offsets the stance sideways).
        let arm = arms[0];
        let (c, reach) = ctx.ik.chain(arm).centre_in_world(&h.frame_pose(&poses, h.limb(arm).base_frame));
        (frame.inverse_transform_point(c), reach)
    }

    /// Whether reaching `goal` from `q` needs a walk: the target farther (horizontally, from
    /// the root, which stands for the body's place: no kinematics, the planner asks this of
    /// every state it expands) than the arm's reach plus two of the longest steps. Nearer
    /// targets are the step and balance skills' (short repositioning, guided round an
    /// obstacle by the planner's geodesic distance to the goal): a walk tried there costs a
    /// footstep search per sample and brings nothing they cannot.
    fn needed(&self, ctx: &Context, q: &[f64], goal: &Goal) -> bool {
        let reach = ctx.ik.chain(goal.hand.unwrap_or(LimbName::RightArm)).length();
        let forward = self.step.settings.forward * Walk::leg_length(ctx);
        (goal.target.truncate() - DVec2::new(q[0], q[1])).length() > reach + 2.0 * forward
    }

    /// The goal stance: a free floor cell connected to the start whose shoulder (facing the
    /// target) is nearest the wanted distance from it, drawn among the nearly as good, where
    /// a stance facing the target has room for both soles.
    fn goal_stance(&self, ctx: &Context, state: &State, goal: &Goal, rng: &mut ChaCha8Rng) -> Option<[f64; 3]> {
        let [l, r] = Walk::feet(ctx, &state.q);
        let (mid, _) = stance_of(&l, &r);
        let target = goal.target.truncate();
        self.floor(ctx, &[mid, target])?;
        if self.given_up(ctx) {
            return None;
        }
        let standing = self.view(ctx, false, mid, target)?;
        let (shoulder, reach) = Walk::arm_offset(ctx, goal);
        let dz = goal.target.z - shoulder.z;
        let want_r = self.settings.reach_fraction * reach;
        // Horizontal distance from the shoulder to the target wanted: as near the sphere of
        // `want_r` as the height allows, never under the shoulder itself.
        let want = (want_r * want_r - dz * dz).max(0.0).sqrt().max(0.25 * reach);
        // The shoulder's distance from the target, for a stance at `c` facing it.
        let shoulder_gap = |c: DVec2| {
            let to = target - c;
            (target - (c + DVec2::from_angle(to.y.atan2(to.x)).rotate(shoulder.truncate()))).length()
        };
        let score = |c: DVec2| (shoulder_gap(c) - want).abs();
        // Where a stance facing the target stands with both soles on cells free for the body.
        let stands = |v: &FloorView, c: DVec2| {
            let to = target - c;
            v.stances.feet_free_at(&v.map, c, to.y.atan2(to.x)) == 2
        };
        let best_of = |v: &FloorView| {
            let (mut best, mut best_c) = (f64::INFINITY, mid);
            for (c, _) in v.field.free_cells() {
                let s = score(c);
                if s < best && stands(v, c) {
                    (best, best_c) = (s, c);
                }
            }
            (best, best_c)
        };
        // A walk brings the target within reach. Where no stance the floor lets the body stand
        // in has the shoulder within the arm's length of it horizontally (a target over a
        // wide table, between obstacles the body's cylinder does not pass), the last of the
        // way is the step and balance skills' (their feet go where the cylinder does not
        // stand, the trunk leans), and a walk pays only as `needed` says with that stance for
        // the reach: it brings the body more than two of the longest steps nearer. (Heights
        // are theirs too: a low target is reached bending, from where the walk ends.)
        // Whether any stance is within reach, and how near the nearest stands.
        let out_of_reach = |c: DVec2| shoulder_gap(c) > reach;
        let within_of = |v: &FloorView| {
            let (mut within, mut nearest) = (false, f64::INFINITY);
            for (c, _) in v.field.free_cells() {
                let (d, reachable) = ((target - c).length(), !out_of_reach(c));
                if (reachable || d < nearest) && stands(v, c) {
                    if reachable {
                        within = true;
                        break;
                    }
                    nearest = d;
                }
            }
            (within, nearest)
        };
        let two_steps = Walk::two_steps(ctx, &self.step.settings);
        let (mut best, best_c) = best_of(&standing);
        let mut view = standing;
        let mut arms_in = false;
        // (The best-scored stance is checked first; only when it is out of reach are the others
        // scanned.)
        if !best.is_finite() || out_of_reach(best_c) {
            let (within, nearest) = if best.is_finite() { within_of(&view) } else { (false, f64::INFINITY) };
            if !within {
                // Where the standing body has no stance within reach, the body with its arms
                // in may have one, beyond a passage its arms do not fit through as they hang:
                // where that is more than two of the longest steps nearer the target than
                // the standing body gets (not the few centimetres nearer a table's edge its
                // narrower cylinder stands, which the step skill covers as well).
                let nearest_of = |v: &FloorView| v.field.free_cells().filter(|&(c, _)| stands(v, c)).map(|(c, _)| (target - c).length()).fold(f64::INFINITY, f64::min);
                let inside = self.view(ctx, true, mid, target).filter(|v| within_of(v).0 && nearest_of(v) + two_steps < nearest);
                match inside {
                    Some(v) => {
                        best = best_of(&v).0;
                        view = v;
                        arms_in = true;
                    }
                    None => {
                        if !best.is_finite() || (target - mid).length() <= nearest + two_steps {
                            return None;
                        }
                    }
                }
            }
        }
        // Of the nearly as good, those about as near to walk to as the nearest (within a leg's
        // length): the far side of a table reaches the target as well as the near one, but
        // is the way round it.
        let near_of = |v: &FloorView, best: f64| {
            let near: Vec<(DVec2, f64)> = v.field.free_cells().filter(|&(c, _)| score(c) <= best + 2.0 * v.map.cell && stands(v, c)).collect();
            let nearest = near.iter().map(|&(_, d)| d).fold(f64::INFINITY, f64::min);
            (near, nearest)
        };
        let (mut near, mut nearest) = near_of(&view, best);
        // Where the standing body's way there goes round (longer than the straight line by
        // more than two of the longest steps), the arms-in floor may have one through a gap
        // more than two of the longest steps shorter (see `arms_in_for`).
        let straight = near.iter().map(|&(c, _)| (c - mid).length()).fold(f64::INFINITY, f64::min);
        if !arms_in && nearest > straight + two_steps {
            if let Some(v) = self.view(ctx, true, mid, target) {
                let (b, c) = best_of(&v);
                if b.is_finite() && !out_of_reach(c) {
                    let (n, d) = near_of(&v, b);
                    if d + two_steps < nearest {
                        (near, nearest) = (n, d);
                    }
                }
            }
        }
        let near: Vec<DVec2> = near.into_iter().filter(|&(_, d)| d <= nearest + Walk::leg_length(ctx)).map(|(c, _)| c).collect();
        let c = near[rng.random_range(0..near.len())];
        let to = target - c;
        Some([c.x, c.y, to.y.atan2(to.x)])
    }

    /// The walk's footstep plan from `state` to the stance `p`: ARA* under the walk's budget,
    /// its first plan improved for a while (`WalkSettings::improve_for`), or, when the budget
    /// runs out before one, the way toward it as far as the search got (its `epsilon` NaN).
    /// On the floor the walk would take (the arms-in floor where `Walk::arms_in_for` says).
    pub fn footsteps(&self, ctx: &Context, state: &State, p: &[f64]) -> Result<FootstepPlan, NoPlan> {
        let ending = Ending { toward: true, improve_for: Some(self.settings.improve_for) };
        let inside = self.arms_in_for(ctx, state, p).is_some();
        self.footstep_search(ctx, state, p, &ARA_EPSILONS, self.settings.max_expansions, ending, &[], inside)
    }

    /// The footstep plan from `state` to the stance `p` with an ε schedule and budget
    /// (`&[1.0]`: the reference A*), improved while the budget lasts; only a plan that
    /// reaches the goal. On the floor `footsteps` searches.
    pub fn footsteps_with(&self, ctx: &Context, state: &State, p: &[f64], epsilons: &[f64], max_expansions: usize) -> Result<FootstepPlan, NoPlan> {
        let inside = self.arms_in_for(ctx, state, p).is_some();
        self.footstep_search(ctx, state, p, epsilons, max_expansions, Ending::default(), &[], inside)
    }

    /// A footstep search that ends as `ending` says and does not take the steps `banned`
    /// (`(support, placement)`).
    #[allow(clippy::too_many_arguments)]
    fn footstep_search(&self, ctx: &Context, state: &State, p: &[f64], epsilons: &[f64], max_expansions: usize, ending: Ending, banned: &[(Footstep, Footstep)], arms_in: bool) -> Result<FootstepPlan, NoPlan> {
        let [l, r] = Walk::feet(ctx, &state.q);
        let (mid, _) = stance_of(&l, &r);
        let goal_mid = DVec2::new(p[0], p[1]);
        let (map, lattice, stances) = self.floor(ctx, &[mid, goal_mid]).ok_or(NoPlan::Interrupted)?;
        let (map, stances) = match arms_in {
            true => self.arms_in_floor(ctx).map(|(_, m, s)| (m, s)).ok_or(NoPlan::Interrupted)?,
            false => (map, stances),
        };
        let planner = FootstepPlanner { scene: &ctx.scene, map: &map, lattice: &lattice, stances: &stances, banned };
        let goal = StanceGoal {
            mid: goal_mid,
            yaw: p[2],
            // Within the spacing of the lattice's forward steps, and half its largest turn:
            // the balance and step skills take it from there.
            position_tolerance: lattice.region.forward / 6.0 + map.cell,
            yaw_tolerance: 0.5 * lattice.region.max_turn,
        };
        let interrupted = || ctx.interrupt.interrupted();
        planner.plan_anytime_until(l, r, &goal, epsilons, max_expansions, ending, &interrupted)
    }

    /// The footsteps `steps` (a plan from `state`, on the floor the walk takes: the arms-in
    /// one if `arms_in`) with each straight run walked in fewer, longer steps, as the dynamic
    /// gait makes them (`long_step_table`). A run: consecutive steps of alternate feet, each
    /// forward from its support, keeping the heading both soles have, at one lateral
    /// distance (to within the grid's snap: a run whose steps alternate wide and narrow walks
    /// aslant of its heading, and longer steps would side-step the more). Its first step is
    /// kept (it brings its foot onto the run's line); the rest are made again (`respaced`)
    /// in the fewest steps of the same parity (the run ends on the same foot) that are each
    /// within the table and a free step (`FootstepPlanner::step_free`).
    ///
    /// Why not a lattice of the longer steps: its footstep search's heuristic (the floor left
    /// over the longest stride) is the weaker for them, and where the walk turns it expanded
    /// three to five times as many states (human_behind: 12,000-17,000 against 3,400), and
    /// its plans' turning and wide long steps the gait could not always make. `None` when no
    /// run is made shorter.
    fn lengthened(&self, ctx: &Context, state: &State, steps: &[Footstep], arms_in: bool) -> Option<Vec<Footstep>> {
        let table = self.long_step_table(ctx)?;
        let start = Walk::feet(ctx, &state.q);
        let (mid, _) = stance_of(&start[0], &start[1]);
        let (map, lattice, stances) = self.floor(ctx, &[mid])?;
        let (map, stances) = match arms_in {
            true => self.arms_in_floor(ctx).map(|(_, m, s)| (m, s))?,
            false => (map, stances),
        };
        let planner = FootstepPlanner { scene: &ctx.scene, map: &map, lattice: &lattice, stances: &stances, banned: &[] };
        let longest_at = |w: f64| table.iter().find(|(tw, _)| *tw >= w - 1e-9).map(|&(_, d)| d);
        // The soles before each step.
        let mut before: Vec<[Footstep; 2]> = Vec::with_capacity(steps.len());
        let mut feet = start;
        for f in steps {
            before.push(feet);
            feet[f.foot.index()] = *f;
        }
        // The lateral distance of step `i` from its support (a run keeps it, see above).
        let lateral = |i: usize| before[i][steps[i].foot.other().index()].relative(&steps[i])[1];
        let snap = lattice.snap_reach();
        let straight = |i: usize| {
            let (f, [was, support]) = (&steps[i], [before[i][steps[i].foot.index()], before[i][steps[i].foot.other().index()]]);
            let v = support.relative(f);
            v[0] > 0.0 && v[2].abs() < 1e-9 && wrap(was.yaw - support.yaw).abs() < 1e-9
        };
        let mut out: Vec<Footstep> = Vec::with_capacity(steps.len());
        let mut i = 0;
        while i < steps.len() {
            if !straight(i) {
                out.push(steps[i]);
                i += 1;
                continue;
            }
            let mut j = i;
            while j + 1 < steps.len() && straight(j + 1) && steps[j + 1].foot != steps[j].foot && (lateral(j + 1) - lateral(j)).abs() <= 2.0 * snap {
                j += 1;
            }
            // The run's first step as it is: it brings its foot from where it stood onto the
            // run's line; the rest respaced.
            out.push(steps[i]);
            if j > i {
                let run = &steps[i + 1..=j];
                out.extend(Walk::respaced(run, &before[i + 1], &planner, &longest_at).unwrap_or_else(|| run.to_vec()));
            }
            i = j + 1;
        }
        (out.len() < steps.len()).then_some(out)
    }

    /// A straight run `run` (see `lengthened`) from the soles `from` in the fewest steps of
    /// its parity, each within `longest_at` (the longest forward step at a lateral distance)
    /// and free; `None` when no fewer do. Along the heading, the placements but the last are
    /// spaced evenly from the first support to the other foot's end (each step as long as
    /// the next), the last is the run's own; each placement is on its foot's line, from
    /// where it starts the run to where it ends it.
    fn respaced(run: &[Footstep], from: &[Footstep; 2], planner: &FootstepPlanner, longest_at: &dyn Fn(f64) -> Option<f64>) -> Option<Vec<Footstep>> {
        let n = run.len();
        let first = run[0].foot;
        let last = run[n - 1];
        let end = |foot: Foot| run.iter().rev().find(|f| f.foot == foot).copied().unwrap_or(from[foot.index()]);
        let heading = DVec2::from_angle(last.yaw);
        let along = |p: DVec2| p.dot(heading);
        // The place of `foot` on its line where it is `x` along the heading.
        let on_line = |foot: Foot, x: f64| {
            let (a, b) = (from[foot.index()].position(), end(foot).position());
            let span = along(b) - along(a);
            let t = if span.abs() > 1e-9 { ((x - along(a)) / span).clamp(0.0, 1.0) } else { 1.0 };
            a.lerp(b, t)
        };
        let s0 = along(from[first.other().index()].position());
        let before_last = along(end(last.foot.other()).position());
        let mut fewer = if n.is_multiple_of(2) { 2 } else { 3 };
        while fewer < n {
            let mut feet = *from;
            let mut out = Vec::with_capacity(fewer);
            let mut ok = true;
            for k in 1..=fewer {
                let foot = if k % 2 == 1 { first } else { first.other() };
                let p = if k == fewer { last.position() } else { on_line(foot, s0 + (before_last - s0) * k as f64 / (fewer - 1) as f64) };
                let next = Footstep { foot, x: p.x, y: p.y, yaw: last.yaw };
                let support = feet[foot.other().index()];
                let v = support.relative(&next);
                ok = longest_at(v[1]).is_some_and(|d| v[0] <= d + 1e-9) && planner.step_free(&support, &feet[foot.index()], &next);
                if !ok {
                    break;
                }
                feet[foot.index()] = next;
                out.push(next);
            }
            if ok {
                return Some(out);
            }
            fewer += 2;
        }
        None
    }

    /// Whether a walk can start from `st`: its first weight shift brings the trunk upright
    /// (the standing root's tilt at the current heading), and one balance motion straightens
    /// it only as far as the balance's region allows. A state the planner's balance bent for
    /// a reach is not (its walks failed at their first shift, each after a footstep search).
    fn starts_upright(&self, ctx: &Context, st: &State) -> bool {
        let r0 = Humanoid::root_pose(&st.q);
        let fwd = r0.rotation * DVec3::X;
        let mut q1 = st.q.clone();
        super::write_root(&mut q1, &Pose::from_parts(r0.translation, Walk::upright_root(ctx, fwd.y.atan2(fwd.x))));
        self.balance.param_between(ctx, st, &q1).is_some_and(|p| self.balance.in_region(ctx, &p))
    }

    /// The root's rotation upright and turned to `heading`: the standing root's own tilt
    /// kept, only its heading changed (what a weight shift of the walk ends in).
    fn upright_root(ctx: &Context, heading: f64) -> DQuat {
        let stand = Humanoid::root_pose(&ctx.humanoid.standing);
        let fwd = stand.rotation * DVec3::X;
        let stand_tilt = DQuat::from_rotation_z(-fwd.y.atan2(fwd.x)) * stand.rotation;
        (DQuat::from_rotation_z(heading) * stand_tilt).normalize()
    }

    /// A balance motion from `st` that puts the centre of mass over `over` (floor point),
    /// the root upright, turned to `heading` and at height `z`: the root's shift refined
    /// from the exact centre of mass of the result (three corrections).
    fn shift(&self, ctx: &Context, st: &State, over: DVec2, heading: f64, z: f64) -> Result<Box<dyn Motion>, SkillFailure> {
        let h = &*ctx.humanoid;
        let r0 = Humanoid::root_pose(&st.q);
        let rot = Walk::upright_root(ctx, heading);
        let com0 = h.com(&h.fk(&st.q)).truncate();
        let mut root = DVec3::new(r0.translation.x, r0.translation.y, z) + (over - com0).extend(0.0);
        let mut q1 = st.q.clone();
        let mut last = None;
        for _ in 0..6 {
            super::write_root(&mut q1, &Pose::from_parts(root, rot));
            let p = self.balance.param_between(ctx, st, &q1).expect("balance gives the parameter between two roots");
            let m = self.balance.instantiate(ctx, st, &p)?;
            let com = h.com(&h.fk(&m.base().end)).truncate();
            let err = over - com;
            last = Some(m);
            if err.length() < 1e-3 {
                break;
            }
            root += err.extend(0.0);
        }
        last.ok_or_else(|| SkillFailure::NotApplicable("no weight shift".into()))
    }

    /// The motions of a footstep plan from `state`: per footstep a weight shift onto the
    /// support sole and the step, then the shift back to both feet at the standing height.
    /// A footstep that cannot be made is re-planned round (`replan`, up to `MAX_REPAIRS`);
    /// when that fails too after half of the footsteps or more were made, the walk ends there
    /// (a partial walk: both feet down where it got to); the planner walks on from there with
    /// another footstep plan.
    /// `long`: the plan's footsteps lengthened (`lengthened`), walked first in the dynamic
    /// gait. `drop`: the walking height's lowering below standing, m. `replan`: a footstep plan on
    /// from a state without the steps given (`(support, placement)`), for a footstep that
    /// cannot be made (`None`: a remembered walk, whose footsteps are made as they are or not
    /// at all). Returns the motions and the footsteps made.
    /// `arms_in`: the posture the arms take before the first footstep (kept while walking);
    /// a walk whose arms were in (so, or from the start) lets them out at the end where they
    /// fit.
    #[allow(clippy::too_many_arguments)]
    fn motions(&self, ctx: &Context, state: &State, plan: &FootstepPlan, long: Option<&[Footstep]>, drop: f64, replan: Option<&Replan>, arms_in: Option<&ArmsIn>) -> Result<(Vec<Box<dyn Motion>>, Vec<Footstep>), SkillFailure> {
        let h = &*ctx.humanoid;
        let l = Walk::leg_length(ctx);
        let stand_z = h.standing[2];
        let mut st = state.clone();
        let mut out: Vec<Box<dyn Motion>> = Vec::new();
        let mut made = 0;
        let z = stand_z - drop;
        // Each part is checked as the planner will check the walk (balance and collisions of
        // the body alone: the planner's own constraints come on top), so that one part that
        // fails is made again another way, not the whole walk thrown away.
        let mut checker = crate::validity::Checker::new(h, &ctx.scene);
        let res = super::Resolution::default();
        let mut valid = |m: &dyn Motion| {
            super::validate_motion(m, &mut checker, &res).map(|_| ()).map_err(|e| SkillFailure::NotApplicable(format!("a part of the walk fails its check: {e:?}")))
        };
        let margin = crate::validity::Options::default().balance_margin;
        // The arms in first, where they are not yet; out at the end if they were in.
        let let_out = arms_in.is_some() || ArmsIn::known(&ctx.humanoid).is_some_and(|a| a.holds(h, &st.q));
        if let Some(a) = arms_in.filter(|a| !a.holds(h, &st.q)) {
            let m = arms_motion(ctx, &st, &a.q, "arms in")?;
            valid(m.as_ref()).map_err(|e| SkillFailure::NotApplicable(format!("bringing the arms in: {e}")))?;
            st = State { q: m.base().end.clone(), t: st.t + m.duration(), mode: m.end_mode() };
            out.push(m);
        }
        // The dynamic gait first: lowered to the walking height where the body stands, the
        // footsteps walked, and up again (below); the long steps (`lengthened`) first, at
        // the walk's first two heights, then the plan's; statically where it cannot be made.
        if self.settings.dynamic_gait != 0 {
            let tries = long.map(|l| (l, LONG_STEP_HEIGHTS)).into_iter().chain([(plan.steps.as_slice(), usize::MAX)]);
            for (steps, heights) in tries {
                if let Ok(parts) = self.dynamic_walk(ctx, &st, steps, z, heights, &mut valid) {
                    let end = parts.last().expect("the gait's parts").base();
                    st = State { q: end.end.clone(), t: st.t + parts.iter().map(|m| m.duration()).sum::<f64>(), mode: end.end_mode };
                    out.extend(parts);
                    self.stand_up(ctx, &st, z, let_out, &mut valid, &mut out)?;
                    return Ok((out, steps.to_vec()));
                }
            }
        }
        // The parts before the footsteps' (two per footstep).
        let lead = out.len();
        let mut steps = plan.steps.clone();
        let mut banned: Vec<(Footstep, Footstep)> = Vec::new();
        // Per footstep made: the state before it and its support (to step back over it).
        let mut made_from: Vec<(State, Footstep)> = Vec::new();
        let mut failed_at = None;
        let mut i = 0;
        while i < steps.len() {
            let f = &steps[i];
            if ctx.interrupt.interrupted() {
                return Err(SkillFailure::NotApplicable("the walk was stopped (time limit or cancel)".into()));
            }
            let feet = Walk::feet(ctx, &st.q);
            let support = feet[f.foot.other().index()];
            let v = support.relative(f);
            let mut done = None;
            let mut err = None;
            // The walking height first, then a little higher or lower; the weight on the
            // support sole's inner side, then nearer its middle (the swing leg's own mass
            // moves the centre of mass while it swings); the trunk turned halfway between the
            // support sole and where the free one goes, then (a turning step whose landing
            // the legs cannot reach so) all the way, or not at all; all that with each of the
            // step's lifts in turn (`LIFTS`: the whole lift, then lower ones), the foot risen
            // in place before it moves in every one.
            let tries = LIFTS.into_iter().flat_map(|lift| [0.5, 1.0, 0.0].into_iter().flat_map(move |turn| [0.0, 0.02, -0.02, 0.04, -0.04].map(move |k| (lift, turn, k))));
            'tries: for ((height, rise), turn, k) in tries {
                if turn != 0.5 && v[2] == 0.0 {
                    continue; // a straight step: the same heading
                }
                let heading = wrap(support.yaw + turn * v[2]);
                if ctx.interrupt.interrupted() {
                    return Err(SkillFailure::NotApplicable("the walk was stopped (time limit or cancel)".into()));
                }
                let zi = (z + k * l).min(stand_z);
                for edge in [2.0 * margin, 3.5 * margin] {
                    let shift = match self.shift(ctx, &st, Walk::weight_point(ctx, &support, edge), heading, zi).and_then(|m| valid(m.as_ref()).map(|_| m)) {
                        Ok(m) => m,
                        Err(e) => {
                            err = Some(e);
                            continue;
                        }
                    };
                    let mid = State { q: shift.base().end.clone(), t: st.t + shift.duration(), mode: shift.end_mode() };
                    if mid.mode.get(f.foot.leg()) != Contact::Free {
                        err = Some(SkillFailure::NotApplicable(format!("the weight shift left both feet loaded (mode {})", mid.mode)));
                        continue;
                    }
                    // Flat, then the heel lifting first by more and more (see Step's toe pitch).
                    for swing in Swing::tried().filter(|w| (w.height, w.rise) == (height, rise)) {
                        let step = self
                            .step
                            .instantiate_swing(ctx, &mid, &Param::new(&v), swing)
                            .and_then(|m| solves_throughout(m.as_ref()).map(|_| m))
                            .and_then(|m| valid(m.as_ref()).map(|_| m));
                        match step {
                            Ok(step) => {
                                done = Some((shift, step));
                                break 'tries;
                            }
                            Err(e) => err = Some(e),
                        }
                    }
                }
            }
            let Some((shift, step)) = done else {
                // Another way on from here without this step (the footstep search knows the
                // legs only step by step, in a straight gait), a few times per walk. When the
                // way found fails at the same footstep again, the sole it stands on is the
                // dead end: the walk steps back over the footstep that put it there (its
                // motions dropped) and plans again from before it, without that one either.
                if let Some(replan) = replan.filter(|_| banned.len() < MAX_REPAIRS) {
                    banned.push((support, *f));
                    if failed_at == Some(i) {
                        if let Some((before, its_support)) = made_from.pop() {
                            i -= 1;
                            banned.push((its_support, steps[i]));
                            out.truncate(lead + 2 * i);
                            made = i;
                            st = before;
                        }
                    }
                    failed_at = Some(i);
                    if let Some(on) = replan(&st, &banned) {
                        steps.truncate(i);
                        steps.extend(on);
                        continue;
                    }
                }
                // Half the way or more: walked on from there; less is not worth its cost.
                if i >= 2 && 2 * i >= steps.len() {
                    break;
                }
                let why = err.map_or_else(|| "no way found".to_string(), |e| e.to_string());
                return Err(SkillFailure::NotApplicable(format!("footstep {} of {}: {why}", i + 1, steps.len())));
            };
            made = i + 1;
            made_from.push((st.clone(), support));
            st = State { q: step.base().end.clone(), t: st.t + shift.duration() + step.duration(), mode: step.end_mode() };
            out.push(shift);
            out.push(step);
            i += 1;
        }
        steps.truncate(made);
        self.stand_up(ctx, &st, z, let_out, &mut valid, &mut out)?;
        Ok((out, steps))
    }

    /// The walk's end, from `st` (both feet down at the walking height `z`): the centre of
    /// mass between the soles, upright, as high as the legs reach up to standing; then, if
    /// `let_out`, the arms out as they stand where they fit here (else they stay in: the
    /// reach brings its arm out, and the next walk may take them through). Into `out`.
    fn stand_up(&self, ctx: &Context, st: &State, z: f64, let_out: bool, valid: &mut dyn FnMut(&dyn Motion) -> Result<(), SkillFailure>, out: &mut Vec<Box<dyn Motion>>) -> Result<(), SkillFailure> {
        let h = &*ctx.humanoid;
        let stand_z = h.standing[2];
        let [lf, rf] = Walk::feet(ctx, &st.q);
        let (mid, yaw) = stance_of(&lf, &rf);
        let mut back = Err(SkillFailure::NotApplicable("no final shift".into()));
        for k in 0..=10 {
            let zk = stand_z - (stand_z - z).max(0.0) * k as f64 / 10.0;
            back = self.shift(ctx, st, mid, yaw, zk).and_then(|m| valid(m.as_ref()).map(|_| m));
            if back.is_ok() {
                break;
            }
        }
        out.push(back.map_err(|e| SkillFailure::NotApplicable(format!("the shift back to both feet: {e}")))?);
        if let_out {
            let last = out.last().expect("the shift back");
            let st = State { q: last.base().end.clone(), t: 0.0, mode: last.end_mode() };
            if let Ok(m) = arms_motion(ctx, &st, &h.standing, "arms out") {
                if valid(m.as_ref()).is_ok() {
                    out.push(m);
                }
            }
        }
        Ok(())
    }

    /// The footsteps walked in the dynamic gait from `st` (both feet down): a weight shift
    /// that lowers the body to the walking height `z` where its centre of mass is, upright
    /// and facing the stance's heading, then the gait (`GaitMotion`); each checked by `valid`.
    /// At most `tries` of the heights and ZMP placements below are tried.
    #[allow(clippy::too_many_arguments)]
    fn dynamic_walk(&self, ctx: &Context, st: &State, steps: &[Footstep], z: f64, tries: usize, valid: &mut dyn FnMut(&dyn Motion) -> Result<(), SkillFailure>) -> Result<Vec<Box<dyn Motion>>, SkillFailure> {
        let h = &*ctx.humanoid;
        let l = Walk::leg_length(ctx);
        let [lf, rf] = Walk::feet(ctx, &st.q);
        let (_, yaw) = stance_of(&lf, &rf);
        let com = h.com(&h.fk(&st.q)).truncate();
        let (timing, lift, swings) = self.gait_spec(ctx);
        // The lowering: where the centre of mass is, or (legs that cannot bend so there) with
        // the weight moved halfway or all the way over the first support sole, as the static
        // gait's first shift does. Made once per height, for both ZMP placements below.
        let stand_z = h.standing[2];
        let support = [lf, rf][steps[0].foot.other().index()];
        let over_support = Walk::weight_point(ctx, &support, 2.0 * crate::validity::Options::default().balance_margin);
        let heights = GAIT_HEIGHTS;
        let mut lowered: Vec<Option<Result<Box<dyn Motion>, SkillFailure>>> = heights.iter().map(|_| None).collect();
        let mut failure = SkillFailure::NotApplicable("no walking height".into());
        // The ZMP at the soles' centres (the most margin for what the model leaves out), then
        // halfway to their inner edges (less sway: a wide stance's hips over the soles less
        // far); each at the walking height, lower, then higher (a stance whose legs cannot
        // bend so far where it starts).
        for (inward, i) in [0.0, 0.5].into_iter().flat_map(|w| (0..heights.len()).map(move |i| (w, i))).take(tries) {
            if ctx.interrupt.interrupted() {
                return Err(SkillFailure::NotApplicable("the walk was stopped (time limit or cancel)".into()));
            }
            let lower = lowered[i].get_or_insert_with(|| {
                let zk = (z + GAIT_LOWERING * l * heights[i]).min(stand_z);
                let mut lower = Err(SkillFailure::NotApplicable("no lowering".into()));
                for over in [com, 0.5 * (com + over_support), over_support] {
                    lower = self.shift(ctx, st, over, yaw, zk).and_then(|m| valid(m.as_ref()).map(|_| m));
                    if lower.is_ok() {
                        break;
                    }
                }
                lower.map_err(|e| SkillFailure::NotApplicable(format!("lowering to the walking height: {e}")))
            });
            let from = match lower {
                Ok(m) => State { q: m.base().end.clone(), t: st.t + m.duration(), mode: m.end_mode() },
                Err(e) => {
                    failure = e.clone();
                    continue;
                }
            };
            if from.mode != Mode::STANDING {
                failure = SkillFailure::NotApplicable(format!("the gait starts from double support (mode {})", from.mode));
                continue;
            }
            let spec = GaitSpec { timing, lift, swings: &swings, inward };
            match GaitMotion::new(ctx, &from, steps, &spec, Param::new(&[])).and_then(|g| valid(&g).map(|_| g)) {
                Ok(gait) => return Ok(vec![lowered[i].take().expect("made above").expect("valid above"), Box::new(gait)]),
                Err(e) => failure = e,
            }
        }
        Err(failure)
    }
}

impl Skill for Walk {
    fn name(&self) -> &str {
        "walk"
    }
    /// The goal stance is a place on the floor: moved by the horizontal part of `by` (its
    /// yaw and its translation on the floor).
    fn relocate(&self, p: &Param, by: &Pose) -> Option<Param> {
        let fwd = by.rotation * DVec3::X;
        let turn = fwd.y.atan2(fwd.x);
        let at = DVec2::from_angle(turn).rotate(DVec2::new(p[0], p[1])) + by.translation.truncate();
        Some(Param::new(&[at.x, at.y, wrap(p[2] + turn)]))
    }
    fn kind(&self) -> SkillKind {
        SkillKind::Mobility
    }
    fn explorative(&self) -> bool {
        false
    }
    /// One walk per expansion: each is a footstep search and tens of steps solved and
    /// checked, and its goal stances are alike (each a stance the reach is feasible from,
    /// drawn among the nearly best): four of them from one state made three walks to
    /// neighbouring stances where one served.
    fn motions_per_expansion(&self, _k2: usize) -> usize {
        1
    }

    /// A walk that ended short of its goal stance (a footstep it could not make) is walked
    /// on by another from where it got to: a few in a row.
    fn repeat_rule(&self) -> RepeatRule {
        RepeatRule::AtMost(3)
    }
    fn param_space(&self) -> &ParamSpace {
        &self.space
    }
    /// From double support; for a walk made for a task, only when its goal needs a walk
    /// from the task's start and from this state, and the floor has not been given up on.
    fn applicable(&self, ctx: &Context, state: &State) -> bool {
        if state.mode != Mode::STANDING {
            return false;
        }
        let Some((goal, start)) = &self.task else {
            return true;
        };
        self.needed(ctx, start.to_array().as_slice(), goal) && self.needed(ctx, &state.q, goal) && self.walks(ctx) && !self.given_up(ctx) && !self.walked_toward_from(ctx, &state.q) && self.starts_upright(ctx, state)
    }

    /// A goal stance where the reach is feasible (see `goal_stance`), when the target needs
    /// a walk: farther than the arm's reach plus two of the longest steps (short
    /// repositioning is the step and balance skills'). Otherwise, or when the floor gives no
    /// stance, the current stance (whose instantiation refuses at once: already there).
    fn sample(&self, ctx: &Context, state: &State, goal: &Goal, rng: &mut ChaCha8Rng) -> Param {
        let [l, r] = Walk::feet(ctx, &state.q);
        let (mid, yaw) = stance_of(&l, &r);
        let here = Param::new(&[mid.x, mid.y, yaw]);
        if !self.needed(ctx, &state.q, goal) || !self.walks(ctx) || self.given_up(ctx) || ctx.interrupt.interrupted() {
            return here;
        }
        match self.goal_stance(ctx, state, goal, rng) {
            Some(p) => Param::new(&p),
            None => here,
        }
    }

    fn instantiate(&self, ctx: &Context, state: &State, p: &Param) -> Result<Box<dyn Motion>, SkillFailure> {
        self.space.check(p)?;
        if state.mode != Mode::STANDING {
            return Err(SkillFailure::NotApplicable(format!("a walk starts from double support (mode {})", state.mode)));
        }
        let [l, r] = Walk::feet(ctx, &state.q);
        let (mid, yaw) = stance_of(&l, &r);
        if (DVec2::new(p[0], p[1]) - mid).length() < 1e-9 && wrap(p[2] - yaw).abs() < 1e-9 {
            return Err(SkillFailure::NotApplicable("already at the goal stance".into()));
        }
        if self.given_up(ctx) {
            return Err(SkillFailure::NotApplicable(format!("the walks tried on this floor failed ({GIVE_UP_AFTER} footstep searches without a plan, or twice as many plans whose footsteps could not be made)")));
        }
        if ctx.interrupt.interrupted() {
            return Err(SkillFailure::NotApplicable("the walk was stopped (time limit or cancel)".into()));
        }
        if self.walked_toward_from(ctx, &state.q) {
            return Err(SkillFailure::NotApplicable("a walk from this stance went only part of the way: the plan walks on from where it ended".into()));
        }
        if !self.starts_upright(ctx, state) {
            return Err(SkillFailure::NotApplicable("the trunk is bent further than one weight shift straightens it: a walk starts upright".into()));
        }
        self.searches.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        // The arms in where `arms_in_for` says (no way, or a much shorter one, for the standing body).
        let arms_in = self.arms_in_for(ctx, state, p);
        let inside = arms_in.is_some();
        let ending = Ending { toward: true, improve_for: Some(self.settings.improve_for) };
        let plan = self.footstep_search(ctx, state, p, &ARA_EPSILONS, self.settings.max_expansions, ending, &[], inside).map_err(|e| {
            if e != NoPlan::Interrupted {
                self.note_failure(2);
            }
            SkillFailure::NotApplicable(format!("no footstep plan: {e}"))
        })?;
        if plan.steps.is_empty() {
            return Err(SkillFailure::NotApplicable("already at the goal stance".into()));
        }
        // A plan whose footsteps cannot be made spent a search too, and so did one that
        // goes only part of the way (the budget ran out first): half a failure each.
        let toward = plan.epsilon.is_nan();
        // A repair is improved while the budget lasts: the first plans take the steps the
        // leg IK checked only in a straight gait most readily (the widest, at turns), the
        // better ones fewer of them.
        let replan = |from: &State, banned: &[(Footstep, Footstep)]| {
            let ending = Ending { toward: true, improve_for: None };
            self.footstep_search(ctx, from, p.as_slice(), &ARA_EPSILONS, self.settings.max_expansions, ending, banned, inside).ok().filter(|plan| !plan.steps.is_empty()).map(|plan| plan.steps)
        };
        let long = (self.settings.dynamic_gait != 0 && self.settings.long_steps != 0).then(|| self.lengthened(ctx, state, &plan.steps, inside)).flatten();
        let walk = self.walk_motion(ctx, state, p, plan, long.as_deref(), self.walking_drop(), Some(&replan), arms_in);
        if walk.is_err() || toward {
            self.note_failure(1);
        }
        if toward && walk.is_ok() {
            self.note_toward_from(ctx, &state.q);
        }
        walk
    }

    /// Each footstep moved as the goal stance is (`relocate`).
    fn relocate_memo(&self, memo: &[f64], by: &Pose) -> Option<Vec<f64>> {
        let (arms_in, steps) = footsteps_of_memo(memo)?;
        let mut out = Vec::with_capacity(memo.len());
        if arms_in {
            out.extend(ARMS_IN_MARK);
        }
        for f in steps {
            let at = self.relocate(&Param::new(&[f.x, f.y, f.yaw]), by)?;
            out.extend([if f.foot == Foot::Left { 0.0 } else { 1.0 }, at[0], at[1], at[2]]);
        }
        Some(out)
    }

    /// The walk along remembered footsteps (`memo`): no footstep search. Each footstep's step
    /// and weight shift are made and checked as a searched walk's are (the step skill's
    /// region from where the feet are, balance, collisions with this scene); a footstep that
    /// cannot be made here refuses the memo, and the caller searches afresh.
    fn instantiate_memo(&self, ctx: &Context, state: &State, p: &Param, memo: &[f64]) -> Result<Box<dyn Motion>, SkillFailure> {
        self.space.check(p)?;
        if state.mode != Mode::STANDING {
            return Err(SkillFailure::NotApplicable(format!("a walk starts from double support (mode {})", state.mode)));
        }
        let (arms_in, steps) = footsteps_of_memo(memo).ok_or_else(|| SkillFailure::BadParam("walk memo: expected [foot, x, y, yaw] per footstep (after [2, 0, 0, 0] for a walk with the arms in)".into()))?;
        let arms_in = match arms_in {
            true => Some(ArmsIn::cached(&ctx.humanoid, &ctx.ik).ok_or_else(|| SkillFailure::NotApplicable("walk memo: the arms in, but this model has no arms-in posture".into()))?),
            false => None,
        };
        if steps.is_empty() {
            return Err(SkillFailure::BadParam("walk memo: no footsteps".into()));
        }
        let drop = self.gait_drop(ctx).ok_or_else(|| SkillFailure::NotApplicable("the walk was stopped (time limit or cancel)".into()))?;
        let n = steps.len();
        let plan = FootstepPlan { steps, epsilon: f64::NAN, expansions: 0 };
        let m = self.walk_motion(ctx, state, p, plan, None, drop, None, arms_in)?;
        if m.memo().len() != memo.len() {
            // A remembered footstep could not be made here (the walk ended short of it).
            return Err(SkillFailure::NotApplicable(format!("walk memo: only some of its {n} footsteps can be made here")));
        }
        Ok(m)
    }
}

/// The group a walk memo starts with when the walk brought the arms in.
const ARMS_IN_MARK: [f64; 4] = [2.0, 0.0, 0.0, 0.0];

/// A walk memo's arms (whether it starts with [`ARMS_IN_MARK`]) and footsteps (`None` unless
/// groups of four with a foot index 0 or 1).
fn footsteps_of_memo(memo: &[f64]) -> Option<(bool, Vec<Footstep>)> {
    if memo.len() % 4 != 0 {
        return None;
    }
    let arms_in = memo.len() >= 4 && memo[..4] == ARMS_IN_MARK;
    let memo = if arms_in { &memo[4..] } else { memo };
    let steps: Option<Vec<Footstep>> = memo.chunks(4)
        .map(|c| {
            let foot = match c[0] {
                f if f == 0.0 => Foot::Left,
                f if f == 1.0 => Foot::Right,
                _ => return None,
            };
            c.iter().all(|v| v.is_finite()).then_some(Footstep { foot, x: c[1], y: c[2], yaw: c[3] })
        })
        .collect();
    Some((arms_in, steps?))
}

impl Walk {
    /// The walk of a footstep plan from `state` (its motions, `long` tried first as in
    /// `motions`; `p` its goal stance).
    #[allow(clippy::too_many_arguments)]
    fn walk_motion(&self, ctx: &Context, state: &State, p: &Param, plan: FootstepPlan, long: Option<&[Footstep]>, drop: f64, replan: Option<&Replan>, arms_in: Option<Arc<ArmsIn>>) -> Result<Box<dyn Motion>, SkillFailure> {
        let (parts, footsteps) = self.motions(ctx, state, &plan, long, drop, replan, arms_in.as_deref())?;
        let arms_in = arms_in.is_some_and(|a| !a.holds(&ctx.humanoid, &state.q));
        let end = parts.last().expect("a walk has parts").base().end.clone();
        let duration: f64 = parts.iter().map(|m| m.duration()).sum();
        // The planner's edge cost: how far the body went, the path of the stance's mid-point
        // (half of each step's sole travel), as the goal distance it is weighed against
        // measures; not the gait's own motions (the lifts and the weight shifted from sole to
        // sole each step), which for a body of short steps cost several times the way walked
        // and left its walks behind every lean near the start. (A step of the step skill costs
        // its sole's whole travel and lifts: the same footsteps cost less walked, and the
        // search prefers a walk where one applies, as it should: the walk applies only where
        // the target needs one.)
        let mut at = Walk::feet(ctx, &state.q);
        let length = footsteps.iter().map(|f| {
            let d = (f.position() - at[f.foot.index()].position()).length();
            at[f.foot.index()] = *f;
            0.5 * d
        }).sum();
        let end_mode = mode_of(ctx, &end).unwrap_or(state.mode);
        let mut bounds = Vec::with_capacity(parts.len() + 1);
        let mut t = 0.0;
        bounds.push(0.0);
        for m in &parts {
            t += m.duration();
            bounds.push(t / duration);
        }
        let h = &*ctx.humanoid;
        let frames = [LimbName::LeftLeg, LimbName::RightLeg, LimbName::LeftArm, LimbName::RightArm].map(|l| h.limb(l).end_frame);
        Ok(Box::new(WalkMotion {
            base: MotionBase::from_state(ctx, "walk".into(), p.clone(), state, end, end_mode, duration, length),
            parts,
            bounds,
            frames,
            footsteps,
            arms_in,
        }))
    }
}

/// A walk: its weight shifts and steps one after another, each on its share of s by duration.
pub struct WalkMotion {
    base: MotionBase,
    parts: Vec<Box<dyn Motion>>,
    /// Phase at which each part starts (and 1 at the end).
    bounds: Vec<f64>,
    frames: [usize; 4],
    pub footsteps: Vec<Footstep>,
    /// Whether the walk brought the arms in before its first footstep.
    pub arms_in: bool,
}

impl WalkMotion {
    /// The part at phase s and the phase within it.
    fn part(&self, s: f64) -> (usize, f64) {
        let k = self.bounds.partition_point(|&b| b <= s).saturating_sub(1).min(self.parts.len() - 1);
        let (a, b) = (self.bounds[k], self.bounds[k + 1]);
        (k, if b > a { ((s - a) / (b - a)).clamp(0.0, 1.0) } else { 1.0 })
    }
}

impl Motion for WalkMotion {
    fn base(&self) -> &MotionBase {
        &self.base
    }
    fn eval_inside(&self, s: f64, q: &mut [f64]) -> Result<(), SkillFailure> {
        let (k, u) = self.part(s);
        self.parts[k].eval(u, q)
    }
    fn tracked_frames(&self, out: &mut [usize; 4]) -> usize {
        *out = self.frames;
        4
    }
    /// The footsteps made, `[foot (0 left, 1 right), x, y, yaw]` each.
    fn memo(&self) -> Vec<f64> {
        let mark = if self.arms_in { &ARMS_IN_MARK[..] } else { &[] };
        mark.iter().copied().chain(self.footsteps.iter().flat_map(|f| [if f.foot == Foot::Left { 0.0 } else { 1.0 }, f.x, f.y, f.yaw])).collect()
    }
    fn check_mode(&self, s: f64) -> Option<Mode> {
        if s >= 1.0 {
            return None;
        }
        let (k, u) = self.part(s);
        self.parts[k].check_mode(u)
    }
    fn balance_point(&self, s: f64) -> Option<DVec2> {
        if s >= 1.0 {
            return None;
        }
        let (k, u) = self.part(s);
        self.parts[k].balance_point(u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The human's footstep plan on an open floor, 12 of the step region's forward reaches
    /// straight ahead, is one run of the lattice's steps; lengthened, it has fewer steps,
    /// alternate feet, each within the dynamic gait's longest step at its lateral distance
    /// and inside the step region, some longer than the lattice's, and the same final stance.
    /// (hoap3's plan to the same place turns from side to side: its lattice's turning steps
    /// advance as far as its straight ones, and no run is straight.)
    #[test]
    fn a_straight_run_is_walked_in_fewer_longer_steps() {
        for model in ["human"] {
            let h = Arc::new(Humanoid::builtin(model).unwrap());
            let ctx = Context::new(h.clone(), Arc::new(crate::scene::Scene::empty())).unwrap();
            let walk = Walk::new(WalkSettings::default(), StepSettings::default());
            let state = State { q: h.standing.clone(), t: 0.0, mode: Mode::STANDING };
            let [l, r] = Walk::feet(&ctx, &state.q);
            let (mid, yaw) = stance_of(&l, &r);
            let ahead = 12.0 * walk.step.region(&ctx).forward;
            let plan = walk.footsteps(&ctx, &state, &[mid.x + ahead * yaw.cos(), mid.y + ahead * yaw.sin(), yaw]).unwrap();
            let long = walk.lengthened(&ctx, &state, &plan.steps, false).expect("a straight plan is lengthened");
            assert!(long.len() < plan.steps.len(), "{model}: {} steps, lengthened {}", plan.steps.len(), long.len());
            let table = walk.long_step_table(&ctx).unwrap();
            let region = walk.step.region(&ctx);
            let longest_static = walk.walking_lattice_cached(&ctx, Lattice::on_floor(region.clone(), walk.cell(&region))).unwrap().0.actions.iter().map(|v| v[0]).fold(0.0, f64::max);
            let mut feet = [l, r];
            let mut longest = 0.0f64;
            for (i, f) in long.iter().enumerate() {
                if i > 0 {
                    assert_ne!(f.foot, long[i - 1].foot, "{model}: step {i} by the same foot");
                }
                let v = feet[f.foot.other().index()].relative(f);
                assert!(region.contains(f.foot, v), "{model}: step {i} {v:?} outside the region");
                let allowed = table.iter().find(|(w, _)| *w >= v[1] - 1e-9).map(|&(_, d)| d).unwrap_or(longest_static);
                assert!(v[0] <= allowed.max(longest_static) + 1e-9, "{model}: step {i} {v:?}, at most {allowed}");
                longest = longest.max(v[0]);
                feet[f.foot.index()] = *f;
            }
            assert!(longest > longest_static + 1e-9, "{model}: the longest step {longest} is the lattice's {longest_static}");
            let n = plan.steps.len();
            assert_eq!(&long[long.len() - 2..], &plan.steps[n - 2..], "{model}: the final stance moved");
        }
    }
}
