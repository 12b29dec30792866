//! The floor as the footstep planner sees it: a grid of cells free or blocked for the body
//! (the obstacles' footprint at body height grown by the body's radius), the exact test of a
//! sole against the obstacles at foot height, and distance fields over the free cells
//! (Dijkstra from seed points, 16-connected).

use std::cell::{Cell, RefCell};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

use parry3d_f64::query;
use parry3d_f64::shape::{Cuboid, Cylinder};

use super::{BodyFootprint, Footstep};
use crate::math::{round_i64, DQuat, DVec2, DVec3, Pose};
use crate::scene::Scene;

/// The 16-connected neighbourhood: the 8 neighbours and the 8 knight's moves. Its paths are
/// within 2.7 % of the straight line in every direction (8-connected: 8.2 %).
const NEIGHBOURS: [(i32, i32); 16] = [
    (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1),
    (2, 1), (2, -1), (-2, 1), (-2, -1), (1, 2), (1, -2), (-1, 2), (-1, -2),
];

/// The largest relative excess of a 16-connected grid path over the straight line.
pub const GRID_METRIC_ERROR: f64 = 0.027;

/// Which cells a [`FloorMap`] blocks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Blocking {
    /// Where the body, its axis at the cell's centre, meets an obstacle: the footstep
    /// planner's test of where a body stands.
    AtCentre,
    /// Only where the body meets an obstacle wherever in the cell its axis stands: a passage
    /// the body fits through stays open however the cells fall on it (and one up to 1.4
    /// cells narrower than the body may too), so that the grid closes no way the body can
    /// take (a heuristic's map: `GoalDistance`).
    Everywhere,
}

/// The floor grid.
#[derive(Debug, Clone)]
pub struct FloorMap {
    /// World (x, y) of cell (0, 0)'s centre.
    pub origin: DVec2,
    /// Cell edge, m.
    pub cell: f64,
    pub nx: usize,
    pub ny: usize,
    /// Per cell: the obstacle that blocks the body there (index into the scene's obstacles),
    /// or `None`.
    blocked: Vec<Option<u32>>,
    /// Obstacles low enough to meet a sole or the swing foot, with their parry shapes.
    foot_obstacles: Vec<usize>,
    body: BodyFootprint,
}

impl FloorMap {
    /// The grid over `[lo, hi]` (world x, y) with cells of `cell` metres, blocked where a
    /// vertical cylinder of the body's radius, from its foot clearance to its top, meets an
    /// obstacle ([`Blocking::AtCentre`]).
    pub fn new(scene: &Scene, body: &BodyFootprint, lo: DVec2, hi: DVec2, cell: f64) -> FloorMap {
        FloorMap::with_blocking(scene, body, lo, hi, cell, Blocking::AtCentre)
    }

    /// [`FloorMap::new`] with the blocking rule `blocking`.
    pub fn with_blocking(scene: &Scene, body: &BodyFootprint, lo: DVec2, hi: DVec2, cell: f64, blocking: Blocking) -> FloorMap {
        // Bounded: a scene kilometres wide still gets a grid a planner can hold.
        const MAX_CELLS_PER_SIDE: usize = 2000;
        let cell = cell.max((hi - lo).max_element() / MAX_CELLS_PER_SIDE as f64);
        let nx = (((hi.x - lo.x) / cell).ceil() as usize).max(1) + 1;
        let ny = (((hi.y - lo.y) / cell).ceil() as usize).max(1) + 1;
        let mut blocked = vec![None; nx * ny];
        let band_lo = body.foot_clearance;
        let band_hi = body.height;
        let half = 0.5 * (band_hi - band_lo).max(1e-3);
        // Blocked wherever the axis stands in the cell: the body at any point of the cell
        // holds the body shrunk by the half diagonal at its centre.
        let radius = match blocking {
            Blocking::AtCentre => body.radius,
            Blocking::Everywhere => (body.radius - std::f64::consts::FRAC_1_SQRT_2 * cell).max(1e-6),
        };
        let cylinder = Cylinder::new(half, radius);
        // parry's cylinder axis is its local y: turned onto the world z.
        let up = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
        for (k, o) in scene.obstacles.iter().enumerate() {
            if o.aabb.mins.z > band_hi || o.aabb.maxs.z < band_lo {
                continue;
            }
            let (x0, y0) = (o.aabb.mins.x - body.radius, o.aabb.mins.y - body.radius);
            let (x1, y1) = (o.aabb.maxs.x + body.radius, o.aabb.maxs.y + body.radius);
            let i0 = (((x0 - lo.x) / cell).floor().max(0.0) as usize).min(nx - 1);
            let i1 = (((x1 - lo.x) / cell).ceil().max(0.0) as usize).min(nx - 1);
            let j0 = (((y0 - lo.y) / cell).floor().max(0.0) as usize).min(ny - 1);
            let j1 = (((y1 - lo.y) / cell).ceil().max(0.0) as usize).min(ny - 1);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    if blocked[j * nx + i].is_some() {
                        continue;
                    }
                    let c = lo + DVec2::new(i as f64, j as f64) * cell;
                    let pose = Pose::from_parts(DVec3::new(c.x, c.y, band_lo + half), up);
                    if query::intersection_test(&pose, &cylinder, &o.shape_pose, &*o.shape).map_or(true, |r| r.intersecting) {
                        blocked[j * nx + i] = Some(k as u32);
                    }
                }
            }
        }
        let foot_obstacles = (0..scene.obstacles.len()).filter(|&k| scene.obstacles[k].aabb.mins.z <= body.foot_clearance).collect();
        FloorMap { origin: lo, cell, nx, ny, blocked, foot_obstacles, body: body.clone() }
    }

    /// The map around a start and a target: their bounding box, every obstacle's, and a
    /// margin of `margin` metres on each side.
    pub fn around(scene: &Scene, body: &BodyFootprint, points: &[DVec2], margin: f64, cell: f64) -> FloorMap {
        FloorMap::around_with(scene, body, points, margin, cell, Blocking::AtCentre)
    }

    /// [`FloorMap::around`] with the blocking rule `blocking`.
    pub fn around_with(scene: &Scene, body: &BodyFootprint, points: &[DVec2], margin: f64, cell: f64, blocking: Blocking) -> FloorMap {
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for p in points {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        for o in &scene.obstacles {
            // Obstacles far from the walk (a room's far walls) still bound it.
            lo = lo.min(DVec2::new(o.aabb.mins.x, o.aabb.mins.y));
            hi = hi.max(DVec2::new(o.aabb.maxs.x, o.aabb.maxs.y));
        }
        FloorMap::with_blocking(scene, body, lo - DVec2::splat(margin), hi + DVec2::splat(margin), cell, blocking)
    }

    pub fn body(&self) -> &BodyFootprint {
        &self.body
    }

    /// The cell of a world point, if on the grid.
    pub fn cell_of(&self, p: DVec2) -> Option<(usize, usize)> {
        let f = (p - self.origin) / self.cell;
        let (i, j) = (round_i64(f.x), round_i64(f.y));
        (!f.is_nan() && i >= 0 && j >= 0 && (i as usize) < self.nx && (j as usize) < self.ny).then_some((i as usize, j as usize))
    }

    pub fn centre(&self, i: usize, j: usize) -> DVec2 {
        self.origin + DVec2::new(i as f64, j as f64) * self.cell
    }

    /// The obstacle blocking the body at `p` (off the grid: blocked by the map's edge, `Some(None)`).
    pub fn body_blocker(&self, p: DVec2) -> Option<Option<usize>> {
        match self.cell_of(p) {
            None => Some(None),
            Some((i, j)) => self.blocked[j * self.nx + i].map(|k| Some(k as usize)),
        }
    }

    /// Whether the body may stand with its axis at `p`.
    pub fn body_free(&self, p: DVec2) -> bool {
        self.body_blocker(p).is_none()
    }

    /// Whether the body's axis may move straight from `a` to `b` (the cells along it, at
    /// half-cell spacing).
    pub fn body_sweep_free(&self, a: DVec2, b: DVec2) -> bool {
        let n = ((b - a).length() / (0.5 * self.cell)).ceil() as usize;
        (0..=n).all(|k| self.body_free(a.lerp(b, k as f64 / n.max(1) as f64)))
    }

    /// The obstacle a sole placed at `f` (grown by the footprint's margin, from the floor to
    /// the foot clearance) meets, if any.
    pub fn sole_blocker(&self, scene: &Scene, f: &Footstep) -> Option<usize> {
        let half = self.body.sole_half[f.foot.index()] + DVec2::splat(self.body.sole_margin);
        let h = 0.5 * self.body.foot_clearance;
        let sole = Cuboid::new(DVec3::new(half.x, half.y, h));
        let r = half.length();
        // The sole's pose only for an obstacle whose box is near (most placements have none).
        let mut pose = None;
        self.foot_obstacles.iter().copied().find(|&k| {
            let o = &scene.obstacles[k];
            let outside = o.aabb.mins.x > f.x + r || o.aabb.maxs.x < f.x - r || o.aabb.mins.y > f.y + r || o.aabb.maxs.y < f.y - r;
            if outside {
                return false;
            }
            let pose = pose.get_or_insert_with(|| Pose::from_parts(DVec3::new(f.x, f.y, h), DQuat::from_rotation_z(f.yaw)));
            query::intersection_test(pose, &sole, &o.shape_pose, &*o.shape).map_or(true, |r| r.intersecting)
        })
    }

    fn index(&self, i: usize, j: usize) -> usize {
        j * self.nx + i
    }
}

/// Distances over the free cells to the nearest seed (plus that seed's own cost), by Dijkstra
/// on the 16-connected grid; blocked cells hold the value of the free cells around them plus
/// the straight distance (so that a body standing against an obstacle still has a value).
#[derive(Debug, Clone)]
pub struct DistanceField {
    origin: DVec2,
    cell: f64,
    nx: usize,
    ny: usize,
    value: Vec<f64>,
    /// Whether the cell is free for the body (its value is a path over free cells).
    free: Vec<bool>,
}

#[derive(Debug, Clone, PartialEq)]
struct Open(f64, usize);
impl Eq for Open {}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.partial_cmp(&self.0).unwrap_or(Ordering::Equal).then_with(|| o.1.cmp(&self.1))
    }
}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// A [`DistanceField`]'s Dijkstra in progress: the field so far and its open cells. One
/// search serves both kinds of cell: a free cell passes its value on to free neighbours
/// (cutting no blocked corner) and to blocked ones, a blocked cell to blocked ones only; so
/// free cells get their distance over free cells, and blocked cells the least of a free
/// cell's plus the way in. A cell's value is final once no open cell is lower, so the search
/// can stop early and resume where a value is asked for (`GoalDistance`).
#[derive(Debug, Clone)]
struct Frontier {
    field: DistanceField,
    open: BinaryHeap<Open>,
    /// The 16 moves' lengths, m.
    step: [f64; 16],
    settled: usize,
}

impl Frontier {
    fn new(map: &FloorMap, free: Vec<bool>, seeds: &[(DVec2, f64)]) -> Frontier {
        let n = map.nx * map.ny;
        assert_eq!(free.len(), n, "one flag per map cell");
        let mut value = vec![f64::INFINITY; n];
        let mut open = BinaryHeap::new();
        for &(p, c) in seeds {
            if let Some((i, j)) = map.cell_of(p) {
                let k = map.index(i, j);
                let v = c + (map.centre(i, j) - p).length();
                if free[k] && v < value[k] {
                    value[k] = v;
                    open.push(Open(v, k));
                }
            }
        }
        let step = NEIGHBOURS.map(|(di, dj)| map.cell * ((di * di + dj * dj) as f64).sqrt());
        let field = DistanceField { origin: map.origin, cell: map.cell, nx: map.nx, ny: map.ny, value, free };
        Frontier { field, open, step, settled: 0 }
    }

    /// Whether cell `k`'s value is final: no open cell is lower.
    fn is_final(&self, k: usize) -> bool {
        self.open.peek().is_none_or(|top| self.field.value[k] <= top.0)
    }

    /// Settles cells until cell `k`'s value is final (`None`: all of them); false when
    /// `interrupted` said so (asked every 4096 cells settled).
    fn settle(&mut self, k: Option<usize>, interrupted: &dyn Fn() -> bool) -> bool {
        while k.is_none_or(|k| !self.is_final(k)) {
            let Some(Open(v, c)) = self.open.pop() else { break };
            if v > self.field.value[c] {
                continue;
            }
            self.settled += 1;
            if self.settled.is_multiple_of(4096) && interrupted() {
                return false;
            }
            self.relax(v, c);
        }
        true
    }

    /// Passes cell `c`'s final value `v` on to its neighbours.
    fn relax(&mut self, v: f64, c: usize) {
        let f = &mut self.field;
        let (nx, ny) = (f.nx as i32, f.ny as i32);
        let (i, j) = ((c % f.nx) as i32, (c / f.nx) as i32);
        let from_free = f.free[c];
        let at = |x: i32, y: i32| y as usize * f.nx + x as usize;
        for (m, &(di, dj)) in NEIGHBOURS.iter().enumerate() {
            let (a, b) = (i + di, j + dj);
            if a < 0 || b < 0 || a >= nx || b >= ny {
                continue;
            }
            let kk = at(a, b);
            if f.free[kk] {
                if !from_free {
                    continue;
                }
                // Over free cells, a diagonal or a knight's move also needs the two cells it
                // passes free, so that it cuts no blocked corner.
                if di.abs() + dj.abs() > 1 {
                    let (si, sj) = (di.signum(), dj.signum());
                    let (side_a, side_b) = if di.abs() == 1 && dj.abs() == 1 {
                        (at(i + si, j), at(i, j + sj))
                    } else if di.abs() == 2 {
                        (at(i + si, j), at(i + si, j + sj))
                    } else {
                        (at(i, j + sj), at(i + si, j + sj))
                    };
                    if !f.free[side_a] || !f.free[side_b] {
                        continue;
                    }
                }
            }
            let nv = v + self.step[m];
            if nv < f.value[kk] {
                f.value[kk] = nv;
                self.open.push(Open(nv, kk));
            }
        }
    }
}

impl DistanceField {
    /// The field of `seeds` (world point, initial cost): each seed's free cell starts at its
    /// cost plus the distance from the cell's centre to the point.
    pub fn new(map: &FloorMap, seeds: &[(DVec2, f64)]) -> DistanceField {
        DistanceField::new_until(map, seeds, &|| false).expect("never interrupted")
    }

    /// [`DistanceField::new`] that asks `interrupted` every 4096 cells settled and gives up
    /// (`None`) when it says so: on a floor tens of metres long the field takes tens of
    /// milliseconds, and a planner's time limit covers it.
    pub fn new_until(map: &FloorMap, seeds: &[(DVec2, f64)], interrupted: &dyn Fn() -> bool) -> Option<DistanceField> {
        let free: Vec<bool> = map.blocked.iter().map(Option::is_none).collect();
        DistanceField::over_until(map, free, seeds, interrupted)
    }

    /// [`DistanceField::new_until`] over the cells `free` says (one per map cell, row by
    /// row) instead of the map's own free cells.
    pub fn over_until(map: &FloorMap, free: Vec<bool>, seeds: &[(DVec2, f64)], interrupted: &dyn Fn() -> bool) -> Option<DistanceField> {
        let mut frontier = Frontier::new(map, free, seeds);
        frontier.settle(None, interrupted).then_some(frontier.field)
    }

    /// The four cells around `p` that `at` interpolates between (`None` off the grid).
    fn cells_around(&self, p: DVec2) -> Option<[usize; 4]> {
        let f = (p - self.origin) / self.cell;
        if !(f.x >= 0.0 && f.y >= 0.0) || f.x > (self.nx - 1) as f64 || f.y > (self.ny - 1) as f64 {
            return None;
        }
        let (i, j) = ((f.x.floor() as usize).min(self.nx.saturating_sub(2)), (f.y.floor() as usize).min(self.ny.saturating_sub(2)));
        let (i1, j1) = ((i + 1).min(self.nx - 1), (j + 1).min(self.ny - 1));
        Some([j * self.nx + i, j * self.nx + i1, j1 * self.nx + i, j1 * self.nx + i1])
    }

    /// The field at a world point: bilinear between the four cells around it where all are
    /// finite, else the nearest cell's value; infinite off the grid or where no seed is
    /// connected.
    pub fn at(&self, p: DVec2) -> f64 {
        let Some(cells) = self.cells_around(p) else { return f64::INFINITY };
        if self.nx < 2 || self.ny < 2 {
            return self.value[0];
        }
        let f = (p - self.origin) / self.cell;
        let (i, j) = (cells[0] % self.nx, cells[0] / self.nx);
        let (tx, ty) = (f.x - i as f64, f.y - j as f64);
        let v = |a: usize, b: usize| self.value[b * self.nx + a];
        let corners = cells.map(|k| self.value[k]);
        if corners.iter().all(|c| c.is_finite()) {
            let lower = corners[0] + (corners[1] - corners[0]) * tx;
            let upper = corners[2] + (corners[3] - corners[2]) * tx;
            lower + (upper - lower) * ty
        } else {
            let (a, b) = ((f.x.round() as usize).min(self.nx - 1), (f.y.round() as usize).min(self.ny - 1));
            v(a, b)
        }
    }

    /// Whether the cell at `p` is free for the body and reached from a seed over free cells.
    pub fn connected(&self, p: DVec2) -> bool {
        self.nearest_cell(p).is_some_and(|k| self.free[k] && self.value[k].is_finite())
    }

    /// The cell whose centre is nearest `p`, if on the grid.
    fn nearest_cell(&self, p: DVec2) -> Option<usize> {
        let f = (p - self.origin) / self.cell;
        let (i, j) = (f.x.round(), f.y.round());
        (i >= 0.0 && j >= 0.0 && (i as usize) < self.nx && (j as usize) < self.ny).then(|| j as usize * self.nx + i as usize)
    }

    /// The free, connected cell centres, with their values.
    pub fn free_cells(&self) -> impl Iterator<Item = (DVec2, f64)> + '_ {
        (0..self.nx * self.ny).filter(|&k| self.free[k] && self.value[k].is_finite()).map(|k| {
            (self.origin + DVec2::new((k % self.nx) as f64, (k / self.nx) as f64) * self.cell, self.value[k])
        })
    }
}

/// Where the stances of a footstep plan can be on a floor map, for a lattice (made once per
/// floor): a footstep search's field runs over these cells only. Every stance a plan passes
/// through, but the first and the last, has both soles' centres on cells free for the body
/// (each sole is the support of a step, which the body stands over while the other swings:
/// `FootstepPlanner::successors`), and a step moves the stance's mid-point at most a stride:
/// so every mid-point on the way is within half a stride of such a stance, or of the first or
/// the last. A passage the body's axis fits through but no stance does (narrower than the
/// feet's spacing, longer than a stride) is closed to the field: a search that would spend
/// its whole budget behind it is answered at once.
#[derive(Debug, Clone)]
pub struct StanceMap {
    /// Per cell: free for the body and within half a stride (over free cells) of a cell where
    /// a stance stands.
    on_the_way: Vec<bool>,
    /// Half the lattice's stride, m.
    half_stride: f64,
    /// The soles' centre spacings tried: the narrowest, the middle and the widest.
    widths: [f64; 3],
}

impl StanceMap {
    /// The directions tried for a stance's feet about a cell: over a half turn (the feet are
    /// symmetric about their mid-point), 5.6° apart, so that at a wide stance (half a metre)
    /// the arc between two is under a human's cell (3 cm).
    const DIRECTIONS: usize = 32;

    /// The stance map of `map` for `lattice` (its feet's spacings and its stride); `None` when
    /// `interrupted` stopped it.
    pub fn new_until(map: &FloorMap, lattice: &super::Lattice, interrupted: &dyn Fn() -> bool) -> Option<StanceMap> {
        let region = &lattice.region;
        let widths = [region.min_width, 0.5 * (region.min_width + region.max_width), region.max_width];
        let directions: Vec<DVec2> = (0..Self::DIRECTIONS).map(|k| DVec2::from_angle(std::f64::consts::PI * k as f64 / Self::DIRECTIONS as f64)).collect();
        let mut stances = Vec::new();
        for j in 0..map.ny {
            // A row at a time: a floor of 2,000 x 2,000 cells takes tens of milliseconds.
            if interrupted() {
                return None;
            }
            for i in 0..map.nx {
                let c = map.centre(i, j);
                // Across a direction `d`: the soles side by side for a heading normal to it.
                if map.body_free(c) && directions.iter().any(|&d| Self::feet_free(map, c, d, &widths) == 2) {
                    stances.push((c, 0.0));
                }
            }
        }
        let half_stride = 0.5 * lattice.stride();
        let field = DistanceField::new_until(map, &stances, interrupted)?;
        // The grid's paths are longer than the straight sweep by up to its metric error, and
        // a point is a cell's centre to within a cell.
        let within = half_stride * (1.0 + GRID_METRIC_ERROR) + map.cell;
        let on_the_way = field.free.iter().zip(&field.value).map(|(&free, &v)| free && v <= within).collect();
        Some(StanceMap { on_the_way, half_stride, widths })
    }

    /// The most soles' centres free for the body, of two placed across `across` (a unit
    /// vector) about `mid` at one of `widths`.
    fn feet_free(map: &FloorMap, mid: DVec2, across: DVec2, widths: &[f64; 3]) -> usize {
        let mut most = 0;
        for &w in widths {
            let o = 0.5 * w * across;
            most = most.max(map.body_free(mid + o) as usize + map.body_free(mid - o) as usize);
            if most == 2 {
                break;
            }
        }
        most
    }

    /// How many of a stance's soles can stand on cells free for the body (0, 1 or 2, at
    /// the best of the lattice's spacings) when its mid-point is at `mid` and it faces `yaw`.
    pub fn feet_free_at(&self, map: &FloorMap, mid: DVec2, yaw: f64) -> usize {
        Self::feet_free(map, mid, DVec2::from_angle(yaw + std::f64::consts::FRAC_PI_2), &self.widths)
    }

    /// The cells a search's mid-points may pass from `start` to `goal`: those on the way,
    /// and the cells free for the body within half a stride of either (the first and the
    /// last stance need not have both soles on free cells).
    pub fn mask(&self, map: &FloorMap, start: DVec2, goal: DVec2) -> Vec<bool> {
        let mut mask = self.on_the_way.clone();
        let r = self.half_stride + map.cell;
        for p in [start, goal] {
            let lo = ((p - DVec2::splat(r) - map.origin) / map.cell).floor();
            let hi = ((p + DVec2::splat(r) - map.origin) / map.cell).ceil();
            let (i0, j0) = (lo.x.max(0.0) as usize, lo.y.max(0.0) as usize);
            let (i1, j1) = ((hi.x.max(0.0) as usize).min(map.nx - 1), (hi.y.max(0.0) as usize).min(map.ny - 1));
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let k = map.index(i, j);
                    if map.blocked[k].is_none() && (map.centre(i, j) - p).length() <= r {
                        mask[k] = true;
                    }
                }
            }
        }
        mask
    }
}

/// The multi-skill planner's distance to the goal over the floor (its d_g's horizontal part):
/// the geodesic distance from a point to the target around the obstacles grown by the body's
/// radius (a [`DistanceField`] on a grid of half the body's radius, [`Blocking::Everywhere`],
/// rooted at the free cells within the body's radius plus the arm's reach of the target, each
/// at its straight distance to it), where that is longer than the straight line by more than
/// the grid's own error; the straight line elsewhere. So a state behind a pillar is as far as
/// the way round it, and where nothing is in the way d_g is the paper's.
///
/// The field is made as far as it is asked for: its Dijkstra stops once the cells around a
/// point asked for are final and resumes from there for a farther one. A search that stays
/// near the way from its start to the target (most do) settles only the cells closer to the
/// target than it, not the whole map; the values are those of the whole field.
pub struct GoalDistance {
    frontier: RefCell<Frontier>,
    target: DVec2,
    /// What the grid may add to a straight distance: its metric error and two cells.
    slack: f64,
    /// Asked every 4096 cells settled; once it says so, the distance is the straight one.
    interrupted: Box<dyn Fn() -> bool + Send + Sync>,
    gave_up: Cell<bool>,
}

impl std::fmt::Debug for GoalDistance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let frontier = self.frontier.borrow();
        f.debug_struct("GoalDistance")
            .field("target", &self.target)
            .field("cells", &(frontier.field.nx, frontier.field.ny))
            .field("settled", &frontier.settled)
            .field("gave_up", &self.gave_up.get())
            .finish()
    }
}

impl GoalDistance {
    /// The field for `target` on `scene`, or `None` when no obstacle at the body's height,
    /// grown by its radius, stands on the straight way from `start` to the point an arm's
    /// reach short of the target (a box test; then the distance is the straight one, and no
    /// grid is made: most reaching tasks pay nothing for it).
    pub fn new(scene: &Scene, body: &BodyFootprint, reach: f64, start: DVec2, target: DVec3) -> Option<GoalDistance> {
        GoalDistance::new_until(scene, body, reach, start, target, Box::new(|| false))
    }

    /// [`GoalDistance::new`] that gives up (the straight distance from then on) when
    /// `interrupted` says so while the field is made (a far goal's field is millions of
    /// cells).
    pub fn new_until(scene: &Scene, body: &BodyFootprint, reach: f64, start: DVec2, target: DVec3, interrupted: Box<dyn Fn() -> bool + Send + Sync>) -> Option<GoalDistance> {
        let t = target.truncate();
        let d = (t - start).length();
        if d <= reach {
            return None;
        }
        let end = start + (t - start) * ((d - reach) / d);
        let in_the_way = scene.obstacles.iter().any(|o| {
            let lo = DVec2::new(o.aabb.mins.x, o.aabb.mins.y) - DVec2::splat(body.radius);
            let hi = DVec2::new(o.aabb.maxs.x, o.aabb.maxs.y) + DVec2::splat(body.radius);
            o.aabb.mins.z <= body.height && o.aabb.maxs.z >= body.foot_clearance && segment_meets_box(start, end, lo, hi)
        });
        if !in_the_way {
            return None;
        }
        let margin = 2.0 * (body.radius + reach);
        let cell = 0.5 * body.radius;
        let map = FloorMap::around_with(scene, body, &[start, t], margin, cell, Blocking::Everywhere);
        let r = body.radius + reach;
        let n = (r / map.cell).ceil() as i64;
        let mut seeds = Vec::new();
        if let Some((ci, cj)) = map.cell_of(t) {
            for dj in -n..=n {
                for di in -n..=n {
                    let (i, j) = (ci as i64 + di, cj as i64 + dj);
                    if i < 0 || j < 0 || i as usize >= map.nx || j as usize >= map.ny {
                        continue;
                    }
                    let c = map.centre(i as usize, j as usize);
                    if (c - t).length() <= r && map.body_free(c) {
                        seeds.push((c, (c - t).length()));
                    }
                }
            }
        }
        let free = map.blocked.iter().map(Option::is_none).collect();
        let frontier = RefCell::new(Frontier::new(&map, free, &seeds));
        Some(GoalDistance { frontier, target: t, slack: 2.0 * map.cell, interrupted, gave_up: Cell::new(false) })
    }

    /// The horizontal distance from `p` to the target (see the type).
    pub fn horizontal(&self, p: DVec2) -> f64 {
        let straight = (self.target - p).length();
        if self.gave_up.get() {
            return straight;
        }
        let mut frontier = self.frontier.borrow_mut();
        // Only from free floor: a body already against an obstacle (its axis inside the grown
        // footprint, as at a table it reaches across) takes no detour.
        let field = &frontier.field;
        let Some(nearest) = field.nearest_cell(p).filter(|&k| field.free[k]) else { return straight };
        // The cells `connected` and `at` read, made final first.
        let around = field.cells_around(p);
        for k in std::iter::once(nearest).chain(around.into_iter().flatten()) {
            if !frontier.settle(Some(k), &*self.interrupted) {
                self.gave_up.set(true);
                return straight;
            }
        }
        let field = &frontier.field;
        if !field.value[nearest].is_finite() {
            return straight;
        }
        let around = field.at(p);
        if around > (1.0 + GRID_METRIC_ERROR) * straight + self.slack {
            around
        } else {
            straight
        }
    }
}

/// Whether the segment `a`–`b` meets the axis-aligned box `[lo, hi]` (slabs).
pub fn segment_meets_box(a: DVec2, b: DVec2, lo: DVec2, hi: DVec2) -> bool {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..2 {
        if d[k].abs() < 1e-12 {
            if a[k] < lo[k] || a[k] > hi[k] {
                return false;
            }
            continue;
        }
        let (mut u, mut v) = ((lo[k] - a[k]) / d[k], (hi[k] - a[k]) / d[k]);
        if u > v {
            std::mem::swap(&mut u, &mut v);
        }
        t0 = t0.max(u);
        t1 = t1.min(v);
        if t0 > t1 {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obstacle::{Geometry, Obstacle};

    fn scene() -> Scene {
        let mut s = Scene::empty();
        let at = |x: f64, y: f64, z: f64| Pose::from_parts(DVec3::new(x, y, z), DQuat::IDENTITY);
        s.add_obstacle(Obstacle::new("pillar", Geometry::Cylinder { radius: 0.3, length: 2.0 }, at(1.5, 0.2, 1.0)).unwrap()).unwrap();
        s.add_obstacle(Obstacle::new("wall", Geometry::Box { size: DVec3::new(0.2, 2.0, 2.0) }, at(2.5, -1.5, 1.0)).unwrap()).unwrap();
        s
    }

    /// The field made as far as it is asked for gives the values of the whole field, bit for
    /// bit, whatever the order of the questions; a question near the target settles only part
    /// of the map.
    #[test]
    fn the_lazy_field_is_the_whole_field() {
        let body = BodyFootprint { sole_half: [DVec2::new(0.12, 0.05); 2], radius: 0.3, height: 1.8, foot_clearance: 0.1, sole_margin: 0.0 };
        let (start, target) = (DVec2::new(0.0, 0.0), DVec3::new(4.0, 0.5, 1.0));
        let make = || GoalDistance::new(&scene(), &body, 0.6, start, target).expect("the pillar stands in the way");
        let (near_first, far_first, whole) = (make(), make(), make());
        assert!(whole.frontier.borrow_mut().settle(None, &|| false));
        let all = whole.frontier.borrow().settled;
        let points: Vec<DVec2> = (0..40).flat_map(|i| (0..20).map(move |j| DVec2::new(-1.0 + 0.17 * i as f64, -2.5 + 0.29 * j as f64))).collect();
        near_first.horizontal(DVec2::new(3.5, 0.5));
        assert!(near_first.frontier.borrow().settled < all / 4, "a question at the target settled {} of {all} cells", near_first.frontier.borrow().settled);
        for (k, p) in points.iter().enumerate() {
            // The other field is asked the same points in the reverse order.
            far_first.horizontal(points[points.len() - 1 - k]);
            assert_eq!(near_first.horizontal(*p).to_bits(), whole.horizontal(*p).to_bits(), "at {p}");
        }
        for p in points.iter().rev() {
            assert_eq!(far_first.horizontal(*p).to_bits(), whole.horizontal(*p).to_bits(), "at {p}");
        }
        // Some point is behind the pillar: the field is in use.
        assert!(points.iter().any(|p| whole.horizontal(*p) > (target.truncate() - *p).length() + 0.1));
    }
}
