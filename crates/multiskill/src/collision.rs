//! Collision queries between the body, itself, the scene's obstacles and the floor.
//!
//! Capsule pairs (the built-in models' bodies) use the closed-form segment–segment
//! distance: exact and about twenty times faster than parry's generic GJK. Everything else
//! goes through parry. A bounding-sphere test culls far pairs first.
//!
//! A [`Workspace`] holds the world poses of every body and shape for one configuration; it
//! is filled once per check and allocates nothing after construction but its two tables of
//! separating directions (hull pairs; body shapes against obstacles), each sized once, on
//! first use. Pairs GJK decides keep the direction it separated them by, so that the next
//! check of a motion answers them with two support points while it still separates.

use parry3d_f64::query;
use parry3d_f64::shape::SupportMap;

use crate::math::{DVec3, Pose};
use crate::model::{Humanoid, ShapeKind, SkipReason, SkippedPair};
use crate::obstacle::Obstacle;

/// Below this squared length a segment is treated as a point.
const DEGENERATE2: f64 = 1e-24;

/// Below this value of sin²(angle) two segments are treated as parallel.
const PARALLEL_SIN2: f64 = 1e-20;

/// Parameters `(s, t)` in `[0, 1]²` of the closest points `p1 + s·(q1 − p1)` and
/// `p2 + t·(q2 − p2)` between two segments. Exact for parallel and degenerate (point)
/// segments; the clamping follows Ericson, *Real-Time Collision Detection*, §5.1.9.
#[inline]
pub fn closest_segment_params(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> (f64, f64) {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.length_squared();
    let e = d2.length_squared();
    let f = d2.dot(r);
    if a <= DEGENERATE2 && e <= DEGENERATE2 {
        return (0.0, 0.0);
    }
    if a <= DEGENERATE2 {
        return (0.0, (f / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(r);
    if e <= DEGENERATE2 {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let b = d1.dot(d2);
    // The lines' closest point from cross products rather than Ericson's (b·f − c·e) /
    // (a·e − b²): relative error ~ε/sin θ instead of ~ε/sin²θ, which keeps nearly parallel
    // segments exact to ~1e-15. Parallel: any s is a line optimum; s = 0 and the clamping
    // below find the segments' one.
    let n = d1.cross(d2);
    let nn = n.length_squared();
    let mut s = if nn > PARALLEL_SIN2 * a * e { ((-r).cross(d2).dot(n) / nn).clamp(0.0, 1.0) } else { 0.0 };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s, t)
}

/// Squared distance between segments `[p1, q1]` and `[p2, q2]`.
#[inline]
pub fn segment_distance_squared(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> f64 {
    let (s, t) = closest_segment_params(p1, q1, p2, q2);
    let c1 = p1 + (q1 - p1) * s;
    let c2 = p2 + (q2 - p2) * t;
    (c1 - c2).length_squared()
}

/// Squared distance from point `p` to segment `[a, b]`.
#[inline]
pub fn point_segment_distance_squared(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let d = b - a;
    let l2 = d.length_squared();
    let t = if l2 <= DEGENERATE2 { 0.0 } else { ((p - a).dot(d) / l2).clamp(0.0, 1.0) };
    (a + d * t - p).length_squared()
}

/// Signed distance between two capsules (negative when they overlap: minus the overlap of
/// their radii along the closest-point line).
#[inline]
pub fn capsule_distance(a0: DVec3, a1: DVec3, ra: f64, b0: DVec3, b1: DVec3, rb: f64) -> f64 {
    segment_distance_squared(a0, a1, b0, b1).sqrt() - ra - rb
}

/// World poses of all bodies and shapes for one configuration.
#[derive(Debug, Clone)]
pub struct Workspace {
    /// `T_world_body`, one per body.
    pub body_poses: Vec<Pose>,
    /// `T_world_shape`, one per `Humanoid::shapes` entry (what parry queries take).
    pub shape_poses: Vec<Pose>,
    /// World end points of capsule shapes (unused for other shapes).
    pub segments: Vec<[DVec3; 2]>,
    /// World centres of the shapes' bounding spheres (radii are `LinkShape::bound_radius`).
    pub bound_centers: Vec<DVec3>,
    /// Per shape pair `(i, j)`, `i < j` (at `i · n + j`): a world direction that separated
    /// the two convex shapes when last tested (from `i` towards `j`), or zero. Checks along
    /// a motion see nearly the same poses, so one that still separates them answers the
    /// pair with two support points instead of a GJK run (see [`shapes_intersect_cached`]).
    /// Empty until the first hull pair is tested.
    pub separating: Vec<DVec3>,
    /// The same for body shapes against obstacles, per (shape `i`, obstacle `k`) at
    /// `i · obstacles + k`: a world direction from the shape towards the obstacle that
    /// separated them when last tested, or zero (see [`shape_hits_obstacle_cached`]). A
    /// direction is only a hint checked anew at every use, so one left from another obstacle
    /// list is still sound. Sized on first use for the obstacle list it is given.
    pub obstacle_separating: Vec<DVec3>,
}

impl Workspace {
    /// Buffers sized for `h`.
    pub fn new(h: &Humanoid) -> Workspace {
        let n = h.shapes.len();
        Workspace {
            body_poses: vec![Pose::IDENTITY; h.bodies.len()],
            shape_poses: vec![Pose::IDENTITY; n],
            segments: vec![[DVec3::ZERO; 2]; n],
            bound_centers: vec![DVec3::ZERO; n],
            separating: Vec::new(),
            obstacle_separating: Vec::new(),
        }
    }

    /// Forward kinematics of `q` and the world placement of every shape. No allocation.
    #[inline]
    pub fn update(&mut self, h: &Humanoid, q: &[f64]) {
        h.fk_into(q, &mut self.body_poses);
        self.update_shapes(h);
    }

    /// Places every shape from `body_poses` (already filled by the caller).
    #[inline]
    pub fn update_shapes(&mut self, h: &Humanoid) {
        for i in 0..h.shapes.len() {
            self.place_shape(h, i);
        }
    }

    /// [`Workspace::update`] for a `q` that differs from the one in the workspace only in
    /// the joints moving `bodies` (ascending), which carry `shapes`.
    #[inline]
    pub fn update_subset(&mut self, h: &Humanoid, q: &[f64], bodies: &[usize], shapes: &[usize]) {
        h.fk_bodies_into(q, &mut self.body_poses, bodies);
        for &i in shapes {
            self.place_shape(h, i);
        }
    }

    #[inline]
    fn place_shape(&mut self, h: &Humanoid, i: usize) {
        {
            let s = &h.shapes[i];
            let t = self.body_poses[s.body];
            self.shape_poses[i] = t * s.placement;
            self.bound_centers[i] = t.transform_point(s.bound_center);
            if let ShapeKind::Capsule { a, b, .. } = s.kind {
                self.segments[i] = [t.transform_point(a), t.transform_point(b)];
            }
        }
    }
}

/// Whether body shapes `i` and `j` overlap (touching counts), given placed shapes.
#[inline]
pub fn shapes_intersect(h: &Humanoid, ws: &Workspace, i: usize, j: usize) -> bool {
    let (si, sj) = (&h.shapes[i], &h.shapes[j]);
    let rr = si.bound_radius + sj.bound_radius;
    if ws.bound_centers[i].distance_squared(ws.bound_centers[j]) > rr * rr {
        return false;
    }
    match (&si.kind, &sj.kind) {
        (ShapeKind::Capsule { radius: ra, .. }, ShapeKind::Capsule { radius: rb, .. }) => {
            let ([a0, a1], [b0, b1]) = (ws.segments[i], ws.segments[j]);
            let r = ra + rb;
            segment_distance_squared(a0, a1, b0, b1) <= r * r
        }
        _ => {
            // Oriented boxes first: a hull's vertex scan per support point makes the exact
            // test microseconds; the box test is tens of nanoseconds and culls most pairs that
            // pass the spheres (Romeo: 15 of 166 pairs reach here).
            if !boxes_overlap(&ws.shape_poses[i], si.box_center, si.box_half, &ws.shape_poses[j], sj.box_center, sj.box_half) {
                return false;
            }
            query::intersection_test(&ws.shape_poses[i], &*si.shape, &ws.shape_poses[j], &*sj.shape)
                .map(|r| r.intersecting)
                .unwrap_or(false)
        }
    }
}

/// Gap a cached axis must show before it answers "apart" (m): far above round-off, far below
/// any gap GJK could call touching, so the answer is the one GJK would give.
const AXIS_GAP: f64 = 1e-6;

/// How far apart convex shapes `i` and `j` are along world direction `d` (unit, from `i`
/// towards `j`): the gap between `i`'s support in `d` and `j`'s in `−d` (negative: their
/// projections overlap, the axis separates nothing).
#[inline]
fn gap_along(h: &Humanoid, ws: &Workspace, i: usize, j: usize, d: DVec3) -> f64 {
    let (si, sj) = (&h.shapes[i], &h.shapes[j]);
    let (Some(mi), Some(mj)) = (si.shape.as_support_map(), sj.shape.as_support_map()) else { return f64::NEG_INFINITY };
    support_gap((&ws.shape_poses[i], mi), (&ws.shape_poses[j], mj), d)
}

/// The gap along world direction `d` (unit, from `a` towards `b`) between two placed support
/// maps: `b`'s support in `−d` less `a`'s in `d` (negative: their projections overlap).
#[inline]
fn support_gap((pa, ma): (&Pose, &dyn SupportMap), (pb, mb): (&Pose, &dyn SupportMap), d: DVec3) -> f64 {
    let a = pa.transform_point(ma.local_support_point(pa.rotation.inverse() * d));
    let b = pb.transform_point(mb.local_support_point(pb.rotation.inverse() * -d));
    d.dot(b) - d.dot(a)
}

/// [`shapes_intersect`], answering convex pairs from the separating direction the last test
/// of the pair found (`ws.separating`) when it still separates them by more than
/// [`AXIS_GAP`]: a sufficient test, so the answer is always GJK's. Otherwise GJK runs as in
/// `shapes_intersect` (same start, same answer) and its separating direction is kept.
///
/// Why: Romeo's forearm and hand hulls (497 and 300 vertices) lie within a millimetre of each
/// other through most wrist postures; their GJK test took about half of every self-collision
/// check (16 µs), while consecutive checks of a motion move them by far less than the
/// direction's slack.
#[inline]
pub fn shapes_intersect_cached(h: &Humanoid, ws: &mut Workspace, i: usize, j: usize) -> bool {
    let (si, sj) = (&h.shapes[i], &h.shapes[j]);
    let rr = si.bound_radius + sj.bound_radius;
    if ws.bound_centers[i].distance_squared(ws.bound_centers[j]) > rr * rr {
        return false;
    }
    // Only hulls pay for GJK's vertex scans; other pairs keep their own tests (capsule
    // pairs, most of a human's, decided by the kind alone: no downcast on the hot path).
    let convex = |k: &ShapeKind| matches!(k, ShapeKind::Convex);
    if !(convex(&si.kind) || convex(&sj.kind)) || (si.shape.as_convex_polyhedron().is_none() && sj.shape.as_convex_polyhedron().is_none()) {
        return shapes_intersect(h, ws, i, j);
    }
    if !boxes_overlap(&ws.shape_poses[i], si.box_center, si.box_half, &ws.shape_poses[j], sj.box_center, sj.box_half) {
        return false;
    }
    let n = h.shapes.len();
    if ws.separating.is_empty() {
        // Made on a checker's first hull pair (once): checkers made for one question (a
        // mode, a start) never pay for it.
        ws.separating = vec![DVec3::ZERO; n * n];
    }
    let (a, b) = (i.min(j), i.max(j));
    let slot = a * n + b;
    let d = ws.separating[slot];
    if d != DVec3::ZERO && gap_along(h, ws, a, b, d) > AXIS_GAP {
        return false;
    }
    let (Some(ma), Some(mb)) = (h.shapes[a].shape.as_support_map(), h.shapes[b].shape.as_support_map()) else {
        return shapes_intersect(h, ws, i, j);
    };
    let (pa, pb) = (ws.shape_poses[a], ws.shape_poses[b]);
    let pos12 = pa.inv_mul(&pb);
    let (hit, dir_local) = query::details::intersection_test_support_map_support_map_with_params(&pos12, ma, mb, &mut query::gjk::VoronoiSimplex::new(), None);
    // GJK's direction, in `a`'s frame, kept from `a` towards `b` (see `kept_direction`).
    ws.separating[slot] = if hit { DVec3::ZERO } else { kept_direction(pa.rotation * dir_local, |d| gap_along(h, ws, a, b, d)) };
    hit
}

/// Of a direction GJK found separating two shapes (world; its sign GJK's own convention),
/// the sign whose `gap` (the second shape's support along it less the first's) is over
/// [`AXIS_GAP`], or zero when neither is (keep nothing).
#[inline]
fn kept_direction(d: DVec3, gap: impl Fn(DVec3) -> f64) -> DVec3 {
    let d = d.normalize_or_zero();
    if d == DVec3::ZERO {
        DVec3::ZERO
    } else if gap(d) > AXIS_GAP {
        d
    } else if gap(-d) > AXIS_GAP {
        -d
    } else {
        DVec3::ZERO
    }
}

/// Whether two oriented boxes (a pose, the centre and half extents in its frame) overlap:
/// the separating-axis test over the 15 axes.
#[inline]
pub fn boxes_overlap(pa: &Pose, ca: DVec3, ha: DVec3, pb: &Pose, cb: DVec3, hb: DVec3) -> bool {
    let ra = glam::DMat3::from_quat(pa.rotation);
    let rb = glam::DMat3::from_quat(pb.rotation);
    let a = [ra.x_axis, ra.y_axis, ra.z_axis];
    let b = [rb.x_axis, rb.y_axis, rb.z_axis];
    let t = pb.transform_point(cb) - pa.transform_point(ca);
    let (ha, hb) = (ha.to_array(), hb.to_array());
    let proj = |axis: DVec3| -> bool {
        let l2 = axis.length_squared();
        if l2 < 1e-18 {
            return false; // parallel edges: covered by the face axes
        }
        let r_a: f64 = (0..3).map(|k| ha[k] * a[k].dot(axis).abs()).sum();
        let r_b: f64 = (0..3).map(|k| hb[k] * b[k].dot(axis).abs()).sum();
        // A small slack keeps touching boxes (within round-off) overlapping.
        t.dot(axis).abs() > r_a + r_b + 1e-9 * l2.sqrt()
    };
    for k in 0..3 {
        if proj(a[k]) || proj(b[k]) {
            return false;
        }
    }
    for i in 0..3 {
        for j in 0..3 {
            if proj(a[i].cross(b[j])) {
                return false;
            }
        }
    }
    true
}

/// Distance between body shapes `i` and `j`: signed for capsule pairs, parry's (0 when
/// overlapping) otherwise.
pub fn shape_distance(h: &Humanoid, ws: &Workspace, i: usize, j: usize) -> f64 {
    let (si, sj) = (&h.shapes[i], &h.shapes[j]);
    match (&si.kind, &sj.kind) {
        (ShapeKind::Capsule { radius: ra, .. }, ShapeKind::Capsule { radius: rb, .. }) => {
            let ([a0, a1], [b0, b1]) = (ws.segments[i], ws.segments[j]);
            capsule_distance(a0, a1, *ra, b0, b1, *rb)
        }
        _ => query::distance(&ws.shape_poses[i], &*si.shape, &ws.shape_poses[j], &*sj.shape)
            .map(|d| d.distance)
            .unwrap_or(f64::INFINITY),
    }
}

/// A model's self-collision pair list and what was left out of it.
#[derive(Debug, Clone, Default)]
pub struct PairList {
    /// Shape index pairs to check, `a < b`.
    pub pairs: Vec<(usize, usize)>,
    /// Link pairs on different bodies never checked, with the rule that skipped them.
    pub skipped: Vec<SkippedPair>,
    /// Link pairs (frame indices, `a < b`) that overlap at the standing configuration and
    /// that the limb map declares neither in `collision.allow` nor in `collision.check`:
    /// the loader refuses them (skipping would hide real collisions, checking would make
    /// the standing pose invalid, and the limb map cannot say which is meant).
    pub undeclared_overlaps: Vec<(usize, usize)>,
}

/// The self-collision pair list of a model (pairs of indices into `h.shapes`, `a < b`),
/// as an SRDF would hold it. All pairs of shapes on different bodies, except:
/// - pairs on adjacent bodies: a body and its nearest ancestor that carries geometry (a
///   ball joint's intermediate bodies have none, so the upper arm is adjacent to the chest);
/// - pairs of links listed in the limb map's `collision.allow`.
///
/// Pairs of links listed in `collision.check` are put back whatever the rules say (unless
/// both shapes are on the same rigid body, where nothing can change). Any other pair that
/// overlaps at the standing configuration is reported in `undeclared_overlaps` (and left
/// in `pairs`).
pub fn self_collision_pairs(h: &Humanoid) -> PairList {
    let n = h.shapes.len();
    let has_geometry: Vec<bool> = (0..h.bodies.len()).map(|b| h.shapes.iter().any(|s| s.body == b)).collect();
    let geometric_parent = |b: usize| -> Option<usize> {
        let mut p = h.bodies[b].parent;
        while let Some(pb) = p {
            if has_geometry[pb] {
                return Some(pb);
            }
            p = h.bodies[pb].parent;
        }
        None
    };
    let adjacent = |a: usize, b: usize| geometric_parent(a) == Some(b) || geometric_parent(b) == Some(a);
    let link_pair = |i: usize, j: usize| {
        let (a, b) = (h.shapes[i].link, h.shapes[j].link);
        (a.min(b), a.max(b))
    };

    let mut ws = Workspace::new(h);
    let standing_ok = h.standing.len() == h.nq();
    if standing_ok {
        ws.update(h, &h.standing);
    }
    let mut out = PairList::default();
    for i in 0..n {
        for j in i + 1..n {
            let (si, sj) = (&h.shapes[i], &h.shapes[j]);
            if si.body == sj.body {
                continue;
            }
            let lp = link_pair(i, j);
            let overlapping = standing_ok && shapes_intersect(h, &ws, i, j);
            let forced = h.collision_check.contains(&lp);
            let skip = if adjacent(si.body, sj.body) {
                Some(SkipReason::Adjacent)
            } else if h.collision_allow.contains(&lp) {
                Some(SkipReason::Allowed)
            } else {
                None
            };
            match skip {
                Some(reason) if !forced => match out.skipped.iter_mut().find(|s| (s.link_a, s.link_b) == lp) {
                    Some(s) => s.overlapping |= overlapping,
                    None => out.skipped.push(SkippedPair { link_a: lp.0, link_b: lp.1, reason, overlapping }),
                },
                _ => {
                    if overlapping && !forced && !out.undeclared_overlaps.contains(&lp) {
                        out.undeclared_overlaps.push(lp);
                    }
                    out.pairs.push((i, j));
                }
            }
        }
    }
    out
}

/// The first colliding pair of the model's self-collision list, given placed shapes.
#[inline]
pub fn first_self_collision(h: &Humanoid, ws: &Workspace) -> Option<(usize, usize)> {
    h.self_collision_pairs.iter().copied().find(|&(i, j)| shapes_intersect(h, ws, i, j))
}

/// Whether shape `i`'s bounding sphere, grown by `clearance`, clears obstacle `o`'s world box
/// (tighter than sphere–sphere for slabs and tables): the cull before any exact test.
#[inline]
fn bound_clear_of(h: &Humanoid, ws: &Workspace, i: usize, o: &Obstacle, clearance: f64) -> bool {
    let c = ws.bound_centers[i];
    let r = h.shapes[i].bound_radius + clearance;
    c.clamp(o.aabb.mins, o.aabb.maxs).distance_squared(c) > r * r
}

/// Whether body shape `i` comes closer than `clearance` (≥ 0) to obstacle `o`.
#[inline]
pub fn shape_hits_obstacle(h: &Humanoid, ws: &Workspace, i: usize, o: &Obstacle, clearance: f64) -> bool {
    let s = &h.shapes[i];
    if bound_clear_of(h, ws, i, o, clearance) {
        return false;
    }
    // A ball obstacle and a capsule: closed form.
    if let (ShapeKind::Capsule { radius, .. }, Some(ball)) = (&s.kind, o.shape.as_ball()) {
        let [a, b] = ws.segments[i];
        let rr = radius + ball.radius + clearance;
        return point_segment_distance_squared(o.shape_pose.translation, a, b) <= rr * rr;
    }
    if clearance > 0.0 {
        query::distance(&ws.shape_poses[i], &*s.shape, &o.shape_pose, &*o.shape)
            .map(|d| d.distance <= clearance)
            .unwrap_or(false)
    } else {
        query::intersection_test(&ws.shape_poses[i], &*s.shape, &o.shape_pose, &*o.shape)
            .map(|r| r.intersecting)
            .unwrap_or(false)
    }
}

/// [`shape_hits_obstacle`] (no clearance), answering from the direction that separated shape
/// `i` from obstacle `k` the last time GJK ran on them (`ws.obstacle_separating`), when it
/// still separates them by more than [`AXIS_GAP`]: a sufficient test, so the answer is
/// always GJK's. Otherwise the test runs as in `shape_hits_obstacle` (the same culls, the
/// same GJK start, the same answer) and GJK's separating direction is kept.
///
/// Why: a motion's checks at 5 mm see the same limb beside the same wall or table edge tens
/// of times in a row; the GJK runs for the pairs the bounding sphere does not cull (a limb
/// within its own length of a box; near a turned box, whose world box is larger, more)
/// were a third of a remembered walk's certification.
#[inline]
pub fn shape_hits_obstacle_cached(h: &Humanoid, ws: &mut Workspace, i: usize, k: usize, o: &Obstacle, n_obstacles: usize) -> bool {
    let s = &h.shapes[i];
    if bound_clear_of(h, ws, i, o, 0.0) {
        return false;
    }
    // Only the pairs parry's dispatcher gives GJK (not balls, not two boxes: their own
    // tests); the others as before.
    let gjk_pair = o.shape.as_ball().is_none() && s.shape.as_ball().is_none() && !(o.shape.as_cuboid().is_some() && s.shape.as_cuboid().is_some());
    let (true, Some(ms), Some(mo)) = (gjk_pair, s.shape.as_support_map(), o.shape.as_support_map()) else {
        return shape_hits_obstacle(h, ws, i, o, 0.0);
    };
    let slot = i * n_obstacles + k;
    let (ps, po) = (ws.shape_poses[i], o.shape_pose);
    let gap = |d: DVec3| support_gap((&ps, ms), (&po, mo), d);
    let d = ws.obstacle_separating[slot];
    if d != DVec3::ZERO && gap(d) > AXIS_GAP {
        return false;
    }
    // As the dispatcher calls it for two support maps (parry's `intersection_test`).
    let pos12 = ps.inv_mul(&po);
    let (hit, dir_local) = query::details::intersection_test_support_map_support_map_with_params(&pos12, ms, mo, &mut query::gjk::VoronoiSimplex::new(), None);
    ws.obstacle_separating[slot] = if hit { DVec3::ZERO } else { kept_direction(ps.rotation * dir_local, gap) };
    hit
}

/// The first (shape, obstacle index) in collision, skipping shapes for which `skip` is true.
/// Without clearance, pairs GJK decides keep their separating directions in `ws`
/// ([`shape_hits_obstacle_cached`]).
#[inline]
pub fn first_obstacle_collision(
    h: &Humanoid,
    ws: &mut Workspace,
    obstacles: &[Obstacle],
    clearance: f64,
    mut skip: impl FnMut(usize) -> bool,
) -> Option<(usize, usize)> {
    if obstacles.is_empty() {
        return None;
    }
    let n = obstacles.len();
    if clearance == 0.0 && ws.obstacle_separating.len() != h.shapes.len() * n {
        // Once per checker (and obstacle count): no allocation per check.
        ws.obstacle_separating = vec![DVec3::ZERO; h.shapes.len() * n];
    }
    for i in 0..h.shapes.len() {
        if skip(i) {
            continue;
        }
        for (k, o) in obstacles.iter().enumerate() {
            let hit = if clearance == 0.0 { shape_hits_obstacle_cached(h, ws, i, k, o, n) } else { shape_hits_obstacle(h, ws, i, o, clearance) };
            if hit {
                return Some((i, k));
            }
        }
    }
    None
}

/// Height of the lowest point of body shape `i` (negative: below the floor).
#[inline]
pub fn lowest_point_z(h: &Humanoid, ws: &Workspace, i: usize) -> f64 {
    let s = &h.shapes[i];
    match &s.kind {
        ShapeKind::Capsule { radius, .. } => {
            let [a, b] = ws.segments[i];
            a.z.min(b.z) - radius
        }
        ShapeKind::Convex => match s.shape.as_support_map() {
            Some(sm) => sm.support_point(&ws.shape_poses[i], -DVec3::Z).z,
            None => s.shape.compute_aabb(&ws.shape_poses[i]).mins.z,
        },
    }
}

/// The first body shape whose lowest point is below `z = −tolerance`, with that depth
/// (> 0), skipping shapes for which `skip` is true.
#[inline]
pub fn first_floor_collision(h: &Humanoid, ws: &Workspace, tolerance: f64, mut skip: impl FnMut(usize) -> bool) -> Option<(usize, f64)> {
    for i in 0..h.shapes.len() {
        // Bounding sphere well above the floor: nothing to compute.
        if ws.bound_centers[i].z - h.shapes[i].bound_radius > 0.0 || skip(i) {
            continue;
        }
        let z = lowest_point_z(h, ws, i);
        if z < -tolerance {
            return Some((i, -z));
        }
    }
    None
}
