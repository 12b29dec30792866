//! Feasible orbit-angle intervals for 7-DOF limbs (after Tolani, Goswami & Badler 2000).
//!
//! For a fixed target the elbow angle is fixed, and the shoulder rotation is
//! `R_B_2(ψ) = R(v, ±ψ)·R₀`: every entry of it, and of the wrist rotation left over, is
//! `A·cos ψ + B·sin ψ + C`. When consecutive joint axes of the shoulder (wrist) are
//! perpendicular — true of every model here — each hinge angle reaching one of its limits is
//! one such equation, solved in closed form (at most two roots); each twist limit is the same
//! kind of equation in ψ/2. Between consecutive roots nothing changes, so one test per segment
//! classifies it exactly. The elliptic swing cone is the one limit whose boundary is not of
//! this form (the swing angle is an arc-cosine): its crossings are bracketed on a grid of
//! `SWING_SAMPLES` and refined by bisection to 1e-13 rad. Non-perpendicular axes fall back to
//! the same bracketing for their hinges.
//!
//! The nearest feasible ψ alone (`OrbitChoice::Intervals`) needs few of these boundaries:
//! [`march_nearest`] walks out from the preferred ψ, jumping past each broken limit to the
//! next root of its own equation; the whole set is computed only where it cannot follow one.
//!
//! The ψ choices themselves are here too: `Spherical7::solve7` by [`OrbitChoice`] (a fixed ψ,
//! the paper's search, the nearest feasible), and `Spherical7::solve5`'s closed-form ψ with
//! the search as its fallback. Each ψ is evaluated by `spherical`'s closed forms.

use glam::DMat3;

use super::chain::{finish_with_accept, perpendicular_axes, Best, HingeEquations, LimbChain, Spherical7};
use super::spherical::{Broken, ElbowFrame, ScreenForms, Screens, Setup, Why};
use super::subproblems::wrap_angle;
use super::{IkFailure, IkResult, IkTarget, OrbitChoice};
use crate::limits::{atan2_approx, swing_ellipse_value, swing_twist};
use crate::math::{DQuat, DVec3, Pose};
use crate::model::{Humanoid, IkKind, LimbName};

/// A closed interval of orbit angles, radians, `lo ≤ hi`, within [−π, π].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitInterval {
    pub lo: f64,
    pub hi: f64,
}

pub(crate) const MAX_INTERVALS: usize = 32;
const MAX_ROOTS: usize = 160;
const SWING_SAMPLES: usize = 48;
/// Largest depth below zero of a sampled local maximum of the swing margin that is searched
/// for a hidden feasible peak.
const HIDDEN_PEAK: f64 = 0.25;
const PI: f64 = std::f64::consts::PI;

/// `N(ψ) = n0 + cos ψ·nc + sin ψ·ns`, a rotation matrix linear in (cos ψ, sin ψ).
struct LinearRotation {
    n0: DMat3,
    nc: DMat3,
    ns: DMat3,
}

impl LinearRotation {
    /// `P·R(v, s·ψ)·Q`.
    fn new(p: DMat3, v: DVec3, s: f64, q: DMat3) -> Self {
        let vvt = DMat3::from_cols(v * v.x, v * v.y, v * v.z);
        let skew = DMat3::from_cols(DVec3::new(0.0, v.z, -v.y), DVec3::new(-v.z, 0.0, v.x), DVec3::new(v.y, -v.x, 0.0));
        LinearRotation { n0: p * vvt * q, nc: p * (DMat3::IDENTITY - vvt) * q, ns: p * (skew * s) * q }
    }
    /// Roots ψ of `uᵀ·N(ψ)·w = r`.
    fn roots(&self, u: DVec3, w: DVec3, r: f64, out: &mut Roots) {
        let a = u.dot(self.nc * w);
        let b = u.dot(self.ns * w);
        let c = u.dot(self.n0 * w) - r;
        trig_roots(a, b, c, 1.0, out);
    }
}

/// Roots x of `a·cos(x) + b·sin(x) + c = 0`, pushed as ψ = x·scale (wrapped).
fn trig_roots(a: f64, b: f64, c: f64, scale: f64, out: &mut Roots) {
    let rr = (a * a + b * b).sqrt();
    if rr < 1e-14 || c.abs() > rr {
        return;
    }
    let base = crate::math::atan2(b, a);
    let d = (-c / rr).clamp(-1.0, 1.0).acos();
    out.push(wrap_angle((base + d) * scale));
    out.push(wrap_angle((base - d) * scale));
}

/// The roots ψ = u·scale of `a·cos u + b·sin u + c = 0` (up to whole turns); ∞: none.
#[inline]
fn trig_root_pair(a: f64, b: f64, c: f64, scale: f64) -> [f64; 2] {
    let rr = (a * a + b * b).sqrt();
    if rr < 1e-14 || c.abs() > rr {
        return [f64::INFINITY; 2];
    }
    let base = crate::math::atan2(b, a);
    let d = (-c / rr).clamp(-1.0, 1.0).acos();
    [(base + d) * scale, (base - d) * scale]
}

/// How far from ψ = x, going in direction `dir` (±1), the nearer of `roots` (mod 2π) lies,
/// in [0, 2π); ∞: none.
#[inline]
fn root_ahead(roots: [f64; 2], x: f64, dir: f64) -> f64 {
    if roots[0].is_infinite() {
        return f64::INFINITY;
    }
    // Into [0, 2π) by whole turns (a few at most; rem_euclid is a library call).
    let ahead = |r: f64| {
        let mut d = dir * (r - x);
        while d < 0.0 {
            d += 2.0 * PI;
        }
        while d >= 2.0 * PI {
            d -= 2.0 * PI;
        }
        d
    };
    ahead(roots[0]).min(ahead(roots[1]))
}

struct Roots {
    v: [f64; MAX_ROOTS],
    n: usize,
}

impl Roots {
    fn push(&mut self, x: f64) {
        if self.n < MAX_ROOTS {
            self.v[self.n] = x;
            self.n += 1;
        }
    }
}

/// Pushes the roots of the group's hinge-limit equations.
fn hinge_roots(e: &HingeEquations, n: &LinearRotation, out: &mut Roots) {
    for &(u, w, r) in &e.eqs[..e.n] {
        n.roots(u, w, r, out);
    }
}

/// Twist-limit roots of a ball whose rotation is `L ⊗ q(v, s·ψ) ⊗ R` (quaternions).
fn twist_roots(l: DQuat, v: DVec3, s: f64, r: DQuat, twist_axis: DVec3, limits: [f64; 2], out: &mut Roots) {
    // q(φ) = cos(φ/2)·(L⊗R) + sin(φ/2)·(L⊗(v,0)⊗R): linear in the half angle.
    let qc = l * r;
    let qs = l * DQuat::from_xyzw(v.x, v.y, v.z, 0.0) * r;
    for lim in limits {
        // twist = lim ⇔ (t·vec) cos(lim/2) − w sin(lim/2) = 0
        let (sl, cl) = (0.5 * lim).sin_cos();
        let a = twist_axis.dot(qc.xyz()) * cl - qc.w * sl;
        let b = twist_axis.dot(qs.xyz()) * cl - qs.w * sl;
        // a cos x + b sin x = 0, x = φ/2 = s·ψ/2  ⇒ ψ = 2x/s
        if a.abs() + b.abs() < 1e-14 {
            continue;
        }
        let x = (-a).atan2(b);
        out.push(wrap_angle(2.0 * x * s));
    }
}

/// A ball's `rel·t` as `p + cos ψ·q + sin ψ·s`, with the cosines of its cone's inscribed and
/// circumscribed circles.
#[derive(Clone, Copy)]
struct SwingForm {
    p: DVec3,
    q: DVec3,
    s: DVec3,
    ball: usize,
    cos_in: f64,
    cos_out: f64,
}

impl SwingForm {
    const NONE: SwingForm = SwingForm { p: DVec3::ZERO, q: DVec3::ZERO, s: DVec3::ZERO, ball: 0, cos_in: 0.0, cos_out: 0.0 };
}

/// The swing part of [`swing_twist`] alone (as a rotation vector), written out: with
/// `r = (w, x)`, `w ≥ 0`, `p = x·t`, `n = √(w² + p²)`, the swing quaternion is
/// `(n, (w·(x − p·t) − p·(x × t)) / n)`; one arc tangent instead of two.
#[inline]
fn swing_of(r: DQuat, twist_axis: DVec3) -> DVec3 {
    let r = if r.w < 0.0 { -r } else { r };
    let x = r.xyz();
    let p = x.dot(twist_axis);
    let n = (p * p + r.w * r.w).sqrt();
    if n < 1e-150 {
        return swing_twist(r, twist_axis).0;
    }
    let s = ((x - twist_axis * p) * r.w - x.cross(twist_axis) * p) / n;
    let sl = s.length();
    if sl > 1e-300 {
        s * (2.0 * crate::math::atan2(sl, n) / sl)
    } else {
        DVec3::ZERO
    }
}

/// `psi.sin_cos()`, from a table at the sampling grid's points (the same values).
#[inline]
fn grid_sin_cos(psi: f64) -> (f64, f64) {
    static GRID: std::sync::OnceLock<[(f64, f64, f64); SWING_SAMPLES + 1]> = std::sync::OnceLock::new();
    let grid = GRID.get_or_init(|| {
        let mut t = [(0.0, 0.0, 0.0); SWING_SAMPLES + 1];
        for (i, e) in t.iter_mut().enumerate() {
            let x = -PI + 2.0 * PI * i as f64 / SWING_SAMPLES as f64;
            let (sx, cx) = x.sin_cos();
            *e = (x, sx, cx);
        }
        t
    });
    let i = ((psi + PI) * (SWING_SAMPLES as f64 / (2.0 * PI))).round();
    if (0.0..=SWING_SAMPLES as f64).contains(&i) {
        let (x, sx, cx) = grid[i as usize];
        if x == psi {
            return (sx, cx);
        }
    }
    psi.sin_cos()
}

/// The crossing in [lo, hi] (g(lo) = glo and g(hi) of opposite signs): regula falsi with
/// the Illinois modification (superlinear; the bracket is kept, so the sign of g at each
/// end is as before), ending when the bracket is narrower than 1e-13 rad; bisection steps
/// when the false-position point stalls.
fn crossing(g: &mut dyn FnMut(f64) -> f64, lo: f64, hi: f64, glo: f64) -> f64 {
    let ghi = g(hi);
    crossing_from(g, lo, hi, glo, ghi)
}

/// [`crossing`] with g(hi) known.
fn crossing_from(g: &mut dyn FnMut(f64) -> f64, mut lo: f64, mut hi: f64, glo: f64, ghi: f64) -> f64 {
    let pos = glo > 0.0;
    let mut flo = glo;
    let mut fhi = ghi;
    if !flo.is_finite() || !fhi.is_finite() || (fhi > 0.0) == pos {
        fhi = f64::NAN; // no usable values: plain bisection
    }
    let mut side = 0i32;
    let mut iters = 0;
    let mut slow = 0;
    while hi - lo > 1e-13 {
        iters += 1;
        let w = hi - lo;
        let mut mid = if fhi.is_nan() || iters > 60 { 0.5 * (lo + hi) } else { (lo * fhi - hi * flo) / (fhi - flo) };
        if !(mid > lo && mid < hi) {
            mid = 0.5 * (lo + hi);
        }
        let gm = g(mid);
        if gm == 0.0 {
            return mid;
        }
        if (gm > 0.0) == pos {
            lo = mid;
            flo = gm;
            if side == -1 {
                fhi *= 0.5;
            }
            side = -1;
        } else {
            hi = mid;
            fhi = gm;
            if side == 1 {
                flo *= 0.5;
            }
            side = 1;
        }
        if !flo.is_finite() || !fhi.is_finite() {
            fhi = f64::NAN;
        }
        // Two false-position steps in a row that did not halve the bracket: bisect once.
        slow = if hi - lo > 0.5 * w { slow + 1 } else { 0 };
        if slow >= 2 && !fhi.is_nan() {
            slow = 0;
            let m2 = 0.5 * (lo + hi);
            let g2 = g(m2);
            if g2 == 0.0 {
                return m2;
            }
            if (g2 > 0.0) == pos {
                lo = m2;
                flo = g2;
            } else {
                hi = m2;
                fhi = g2;
            }
            side = 0;
        }
    }
    0.5 * (lo + hi)
}

/// The maximum of `g` on [a, b] by golden section, stopping as soon as a positive value is
/// seen (a hidden island found) or the bracket is below 1e-9: (where, value). With `window`,
/// also once the smoothness [`HIDDEN_PEAK`] assumes (a peak at most that far above any value
/// within `window` of it, so at most HIDDEN_PEAK·(w/window)² above a value w away) leaves
/// the peak below zero.
fn golden_max(g: &mut dyn FnMut(f64) -> f64, mut a: f64, mut b: f64, window: Option<f64>) -> (f64, f64) {
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - phi * (b - a), a + phi * (b - a));
    let (mut gc, mut gd) = (g(c), g(d));
    for _ in 0..40 {
        if gc > 0.0 || gd > 0.0 || b - a < 1e-9 {
            break;
        }
        if let Some(wd) = window {
            if gc.max(gd) + HIDDEN_PEAK * ((b - a) / wd).powi(2) < 0.0 {
                break;
            }
        }
        if gc > gd {
            b = d;
            d = c;
            gd = gc;
            c = b - phi * (b - a);
            gc = g(c);
        } else {
            a = c;
            c = d;
            gc = gd;
            d = a + phi * (b - a);
            gd = g(d);
        }
    }
    if gc > gd {
        (c, gc)
    } else {
        (d, gd)
    }
}

/// Roots of `g` over [−π, π]: sign changes between samples, bisected; and islands narrower
/// than the sample step, found by maximising `g` (golden section) around every sampled local
/// maximum that is still negative, then bisected on both sides. `g` is 2π-periodic: the
/// samples at −π and π are one point, whose neighbours are on both sides of the seam.
fn sampled_roots(g: &mut dyn FnMut(f64) -> f64, samples: usize, out: &mut Roots) {
    let x = |i: usize| -PI + 2.0 * PI * i as f64 / samples as f64;
    let mut vals = [0.0f64; 256];
    let samples = samples.min(255);
    for (i, v) in vals.iter_mut().enumerate().take(samples + 1) {
        *v = g(x(i));
    }
    for i in 0..samples {
        let (g0, g1) = (vals[i], vals[i + 1]);
        if g0.is_finite() && g1.is_finite() && (g0 > 0.0) != (g1 > 0.0) {
            out.push(crossing(g, x(i), x(i + 1), g0));
        }
    }
    // Hidden islands: a negative local maximum of the samples may hide a positive peak.
    for i in 1..=samples {
        // At the seam (i = samples, ψ = π) the right neighbour is sample 1, one step past π.
        let gr = if i == samples { vals[1] } else { vals[i + 1] };
        let (gl, gm) = (vals[i - 1], vals[i]);
        // Only a maximum close below zero can hide a positive peak between samples a step apart
        // (the margin is smooth, its curvature bounded by a few units per rad²).
        if !(gm <= 0.0 && gm > -HIDDEN_PEAK && gm >= gl && gm >= gr && gm.is_finite()) {
            continue;
        }
        let (peak, gp) = golden_max(g, x(i - 1), x(i) + 2.0 * PI / samples as f64, None);
        if gp > 0.0 {
            out.push(wrap_angle(crossing(g, x(i - 1), peak, gl)));
            out.push(wrap_angle(crossing(g, peak, x(i) + 2.0 * PI / samples as f64, gp)));
        }
    }
}

/// The ψ choice of the 7-DOF solve (by [`OrbitChoice`]) and of the 5-DOF arm's (in closed
/// form, the paper's search when that finds nothing).
impl Spherical7 {
    /// The 7-DOF solve.
    pub fn solve7(
        &self,
        chain: &LimbChain,
        h: &Humanoid,
        target: &IkTarget,
        orbit: OrbitChoice,
        q: &mut [f64],
        accept: &mut dyn FnMut(&[f64]) -> bool,
    ) -> IkResult {
        let mut seed = [0.0; 7];
        chain.read(q, &mut seed);
        let setup = self.setup(chain, target, &seed)?;
        match orbit {
            OrbitChoice::Fixed(psi) => self.solve_at(chain, h, &setup, psi, &seed, q, accept, None, [false; 2], None),
            OrbitChoice::Search { preferred, step } => {
                let mut first_failure = None;
                let mut wrist_first = false;
                // The search stops at the first feasible ψ: its answer is in q. A ψ the screen
                // rejects on every elbow branch needs no exact test. Its forms cost a quarter of
                // an exact test that fails, and a search is for when the caller does not know
                // a feasible ψ (else Fixed), so they are made before the first try.
                let mut found = None;
                let screens = self.screens(chain, &setup);
                // A ψ the screen rejects comes with a radius of ψ rejected too: the schedule
                // skips the tries within it (the same answer, fewer tests).
                search_orbit_skipping(preferred, step, &mut |psi, half| {
                    let (skip, radius) = self.screened_radius(&screens, half);
                    if skip == [true; 2] {
                        first_failure.get_or_insert(IkFailure::NoFeasibleOrbit);
                        return Some(radius);
                    }
                    match self.solve_at(chain, h, &setup, psi, &seed, q, accept, Some(&mut wrist_first), skip, Some((&screens, half))) {
                        Ok(sol) => {
                            found = Some(sol);
                            None
                        }
                        Err(f) => {
                            first_failure.get_or_insert(f);
                            Some(0.0)
                        }
                    }
                });
                found.ok_or(match first_failure {
                    Some(IkFailure::Limit(_)) | None => IkFailure::NoFeasibleOrbit,
                    Some(f) => f,
                })
            }
            OrbitChoice::Intervals { preferred } => {
                // The preferred ψ itself first: when it is feasible nothing else is needed
                // (if the acceptance test vetoes it, the nearest feasible ψ is this one again).
                // Screened first: most infeasible ones are rejected without the exact test (the
                // march needs the forms anyway, and its first step the screen's reason).
                let p = wrap_angle(preferred);
                let screens = self.screens(chain, &setup);
                let hp = (0.5 * p).sin_cos();
                let (skip, reasons) = self.screen_verdicts(&screens, hp);
                let mut why = [Why::Untested; 2];
                if skip != [true; 2] {
                    if let Ok(vals) = self.best_at(chain, h, &setup, p, &seed, q, None, skip, Some((&screens, hp)), Some(&mut why)) {
                        return self.commit(chain, &setup, p, &vals, &seed, q, accept);
                    }
                }
                let pb = Problem { s7: self, chain, h, setup: &setup, screens: &screens, seed: &seed };
                if march_applies(self, &setup) {
                    match march_nearest(&pb, q, preferred, (why, skip, reasons, hp)) {
                        Ok(None) => return Err(IkFailure::NoFeasibleOrbit),
                        Ok(Some((psi, vals))) => return self.commit(chain, &setup, psi, &vals, &seed, q, accept),
                        Err(_) => {}
                    }
                }
                match nearest_feasible(&pb, q, preferred, true) {
                    None => Err(IkFailure::NoFeasibleOrbit),
                    Some(psi) => self.solve_at(chain, h, &setup, psi, &seed, q, accept, None, [false; 2], Some((&screens, (0.5 * psi).sin_cos()))),
                }
            }
        }
    }

    /// 5-DOF arm: the position exactly (shoulder 3 + elbow, orbit angle ψ), and of the
    /// orientation what five joints allow (the paper's "constrained target orientation",
    /// §2.1). With a full pose target, ψ is chosen in closed form to point the forearm-twist
    /// axis along the target's (it sweeps a cone about the shoulder–wrist line:
    /// `f(ψ)·f_t = A cos ψ + B sin ψ + C`), then the twist matches the rest of the orientation.
    /// A reachable pose is met exactly; otherwise the nearest orientation is returned.
    pub fn solve5(
        &self,
        chain: &LimbChain,
        h: &Humanoid,
        target: &IkTarget,
        orbit: OrbitChoice,
        q: &mut [f64],
        accept: &mut dyn FnMut(&[f64]) -> bool,
    ) -> IkResult {
        let mut seed = [0.0; 7];
        chain.read(q, &mut seed[..5]);
        let (pos_target, rot_target) = match *target {
            IkTarget::Pose(p) => (IkTarget::Position(p.translation), Some(chain.t_b_base.rotation * p.rotation)),
            other => (other, None),
        };
        let setup = self.setup(chain, &pos_target, &seed)?;
        let preferred = match orbit {
            OrbitChoice::Fixed(p) => p,
            OrbitChoice::Search { preferred, .. } | OrbitChoice::Intervals { preferred } => preferred,
        };
        // Orbit angles to try, best first.
        let mut psis = [0.0f64; 4];
        let mut n_psi = 0;
        if let (Some(r_t), false) = (rot_target, matches!(orbit, OrbitChoice::Fixed(_))) {
            let a4 = chain.axes[4];
            let f_t = r_t * (chain.t_last_end.rotation.inverse() * a4);
            let (elbows, ne) = setup.elbows;
            for &theta in elbows.iter().take(ne) {
                let k3 = self.elbow_rotation(theta);
                let (v, r0) = self.orbit_frame(k3, setup.p_3, setup.p_target);
                let f0 = r0 * k3 * chain.origins[4].rotation * a4;
                let f0p = f0 - v * v.dot(f0);
                let a = f0p.dot(f_t);
                let b = self.orbit_sign * v.cross(f0).dot(f_t);
                psis[n_psi] = b.atan2(a);
                n_psi += 1;
            }
        }
        psis[n_psi] = preferred;
        n_psi += 1;
        let mut best = Best::<7>::new();
        let mut best_rot_err = f64::INFINITY;
        let mut best_psi = preferred;
        let frames = self.complete_frames(&setup);
        for &psi in &psis[..n_psi] {
            self.candidates_at(chain, &setup, &frames, psi, &seed, &mut |vals| {
                let mut v = *vals;
                let mut rot_err = 0.0;
                if let Some(r_t) = rot_target {
                    // The twist about the forearm axis that best matches the target orientation.
                    let mut poses = [Pose::IDENTITY; 5];
                    let mut v0 = v;
                    v0[4] = 0.0;
                    chain.body_poses(&v0[..5], &mut poses);
                    let r_end0 = (poses[4] * chain.t_last_end).rotation;
                    let axis_b = poses[4].rotation * chain.axes[4];
                    let d = r_t * r_end0.inverse();
                    let d = if d.w < 0.0 { -d } else { d };
                    v[4] = 2.0 * d.xyz().dot(axis_b).atan2(d.w);
                    rot_err = crate::math::rotation_angle_between(DQuat::from_axis_angle(axis_b, v[4]) * r_end0, r_t);
                }
                if let Err(e) = chain.fit_hinges(&mut v[..5], &seed[..5]) {
                    best.fail(IkFailure::Limit(e));
                    return;
                }
                if let Err(e) = chain.check_balls(h, &v[..5], q) {
                    best.fail(IkFailure::Limit(e));
                    return;
                }
                // Orientation first (to 1e-9 rad), then nearness to the seed.
                let cost: f64 = v[..5].iter().zip(&seed[..5]).map(|(a, b)| (a - b) * (a - b)).sum();
                let better = !best.found
                    || rot_err < best_rot_err - 1e-9
                    || (rot_err <= best_rot_err + 1e-9 && cost < best.cost);
                if better {
                    best.vals = v;
                    best.cost = cost;
                    best.found = true;
                    best_rot_err = rot_err;
                    best_psi = psi;
                }
            });
        }
        if !best.found {
            if let OrbitChoice::Search { preferred, step } = orbit {
                // Position only, searching ψ as the paper does.
                return self.solve7(chain, h, &pos_target, OrbitChoice::Search { preferred, step }, q, accept);
            }
        }
        finish_with_accept(best, chain, q, &seed, Some(best_psi), setup.shortfall, accept)
    }
}

/// One target's problem as every ψ evaluation of it reads it: the limb, its model, the
/// target's setup and screen forms, and the seed (`q`, the evaluations' scratch, stays apart).
#[derive(Clone, Copy)]
pub(crate) struct Problem<'a> {
    pub s7: &'a Spherical7,
    pub chain: &'a LimbChain,
    pub h: &'a Humanoid,
    pub setup: &'a Setup,
    pub screens: &'a Screens,
    pub seed: &'a [f64],
}

/// Every ψ where some limit may change between satisfied and broken, sorted: the closed-form
/// roots and the bracketed swing-cone crossings. Between two consecutive ones feasibility is
/// constant.
fn boundaries(pb: &Problem, q: &mut [f64]) -> Roots {
    let Problem { s7, chain, h, setup, .. } = *pb;
    let mut roots = Roots { v: [0.0; MAX_ROOTS], n: 0 };
    let balls = &h.limb(chain.limb).balls;
    let sh_perp = perpendicular_axes(&s7.shoulder);
    let wr_perp = perpendicular_axes(&s7.wrist);
    let (elbows, ne) = setup.elbows;
    let sign = s7.orbit_sign;
    let mut need_sampling = false;
    for (ei, _) in elbows.iter().enumerate().take(ne) {
        let fr = &setup.frames[ei];
        if fr.elbow.is_none() {
            continue; // no solution on this branch
        }
        let (v, r0, k3) = (fr.v, fr.r0, fr.k3);
        let sh = &s7.shoulder;
        // Shoulder: N(ψ) = pre⁻¹·R(v, sψ)·r0·post⁻¹.
        let n_sh = LinearRotation::new(DMat3::from_quat(sh.pre.inverse()), v, sign, DMat3::from_quat(r0 * sh.post.inverse()));
        if sh_perp {
            hinge_roots(&s7.hinge_eqs[0], &n_sh, &mut roots);
        } else {
            need_sampling = true;
        }
        if let (Some(r_last), IkKind::Arm7 | IkKind::Leg7) = (setup.r_last, chain.kind) {
            let wr = &s7.wrist;
            // Wrist: pre⁻¹·K3⁻¹·r0⁻¹·R(v, −sψ)·R_last·post⁻¹.
            let n_wr = LinearRotation::new(
                DMat3::from_quat(wr.pre.inverse() * k3.inverse() * r0.inverse()),
                v,
                -sign,
                DMat3::from_quat(r_last * wr.post.inverse()),
            );
            if wr_perp {
                hinge_roots(&s7.hinge_eqs[1], &n_wr, &mut roots);
            } else {
                need_sampling = true;
            }
        }
        // Ball limits: the twist limits in closed form; the swing cones by bracketing. A
        // ball's rotation is the whole group's, the same for every Euler branch, so its swing
        // depends on ψ alone (for this elbow branch) and is cheap to sample.
        let wrist_rot = setup.r_last.filter(|_| matches!(chain.kind, IkKind::Arm7 | IkKind::Leg7));
        let mut swing_balls = false;
        for ball in balls {
            match chain.joints.iter().position(|&j| j == ball.joints[0]) {
                Some(0) => {
                    twist_roots(DQuat::IDENTITY, v, sign, r0 * ball.rest.inverse(), ball.twist_axis, ball.twist, &mut roots);
                    swing_balls = true;
                }
                Some(4) => {
                    if let Some(r_last) = wrist_rot {
                        twist_roots(k3.inverse() * r0.inverse(), v, -sign, r_last * ball.rest.inverse(), ball.twist_axis, ball.twist, &mut roots);
                        swing_balls = true;
                    } // else: the wrist is held at the seed, a constant the midpoint tests see
                }
                _ => need_sampling = true,
            }
        }
        if swing_balls {
            // A ball's swing is the turn taking its twist axis t to m = rel·t about t × m, by
            // the angle θ between them; and m(ψ) = P + cos ψ·Q + sin ψ·S (a vector turning
            // about a fixed axis), so each sample costs one sine–cosine and, per ball, one arc
            // tangent. Inside the cone's inscribed circle (θ below the smallest half-axis) the
            // margin is surely positive, outside its circumscribed one surely negative: where
            // every ball is sure, ±1 stands in for the value (its sign is exact).
            let mut forms = [SwingForm::NONE; 4];
            let mut nb = 0usize;
            let mut exact_only = false;
            for (bi, ball) in balls.iter().enumerate() {
                let t = ball.twist_axis;
                // rel·t = R(ax, s·ψ)·w.
                let (ax, w, s) = match chain.joints.iter().position(|&j| j == ball.joints[0]) {
                    Some(0) => (v, r0 * (ball.rest.inverse() * t), sign),
                    Some(4) => match wrist_rot {
                        Some(r_last) => {
                            let m_inv = (r0 * k3).inverse();
                            (m_inv * v, m_inv * (r_last * (ball.rest.inverse() * t)), -sign)
                        }
                        None => continue,
                    },
                    _ => continue,
                };
                if nb == forms.len() {
                    exact_only = true;
                    break;
                }
                let p = ax * ax.dot(w);
                let a_min = ball.swing.iter().cloned().fold(f64::INFINITY, f64::min);
                let a_max = ball.widest_swing();
                forms[nb] = SwingForm {
                    p,
                    q: w - p,
                    s: ax.cross(w) * s,
                    ball: bi,
                    cos_in: if a_min > 0.0 { a_min.min(PI).cos() } else { f64::INFINITY },
                    cos_out: if a_max < PI { a_max.cos() } else { f64::NEG_INFINITY },
                };
                nb += 1;
            }
            let approx_ok = balls.iter().all(|b| b.swing.iter().all(|&x| x >= 0.05));
            let mut g = |psi: f64| -> f64 {
                if !exact_only {
                    let (sp, cp) = grid_sin_cos(psi);
                    let mut ms = [DVec3::ZERO; 4];
                    let mut all_in = true;
                    for (f, m) in forms[..nb].iter().zip(ms.iter_mut()) {
                        *m = f.p + f.q * cp + f.s * sp;
                        let ct = balls[f.ball].twist_axis.dot(*m);
                        if ct < f.cos_out - 1e-12 {
                            return -1.0;
                        }
                        all_in &= ct > f.cos_in + 1e-12;
                    }
                    if all_in {
                        return 1.0;
                    }
                    // First with an arc tangent good to 1.2e-5 rad: with every half-axis at
                    // least 0.05 rad the margin is then off by under 1e-3 wherever it is within
                    // 1 of zero (2·δ·θ/ρ²); the exact value only where that leaves the sign, or
                    // the side of the hidden-peak threshold, in doubt.
                    let margin = |approx: bool| {
                        let mut worst = f64::INFINITY;
                        for (f, m) in forms[..nb].iter().zip(&ms) {
                            let ball = &balls[f.ball];
                            let n = ball.twist_axis.cross(*m);
                            let sl = n.length();
                            let ct = ball.twist_axis.dot(*m);
                            let theta = if approx { atan2_approx(sl, ct) } else { sl.atan2(ct) };
                            let swing = if sl > 1e-300 { n * (theta / sl) } else { DVec3::ZERO };
                            worst = worst.min(1.0 - swing_ellipse_value(ball, swing).0);
                        }
                        worst
                    };
                    let m = margin(true);
                    if approx_ok && m.abs() > 1e-3 && (m + HIDDEN_PEAK).abs() > 1e-3 && m.is_finite() {
                        return m;
                    }
                    return margin(false);
                }
                let r_b2 = DQuat::from_axis_angle(v, sign * psi) * r0;
                let mut m = f64::INFINITY;
                for ball in balls {
                    let rel = match chain.joints.iter().position(|&j| j == ball.joints[0]) {
                        Some(0) => r_b2 * ball.rest.inverse(),
                        Some(4) => match wrist_rot {
                            Some(r_last) => (r_b2 * k3).inverse() * r_last * ball.rest.inverse(),
                            None => continue,
                        },
                        _ => continue,
                    };
                    m = m.min(1.0 - swing_ellipse_value(ball, swing_of(rel, ball.twist_axis)).0);
                }
                m
            };
            sampled_roots(&mut g, SWING_SAMPLES, &mut roots);
        }
    }
    // Limits without a closed form here (non-perpendicular axes, balls elsewhere in the
    // chain): bracket the margin of the best candidate.
    if need_sampling {
        let frames = s7.complete_frames(setup);
        let mut margin = |psi: f64| -> f64 { feasibility_margin(pb, &frames, psi, q) };
        sampled_roots(&mut margin, SWING_SAMPLES, &mut roots);
    }
    let rs = &mut roots.v[..roots.n];
    rs.sort_by(|a, b| a.partial_cmp(b).unwrap());
    roots
}

/// Computes the feasible orbit intervals for a prepared target; returns how many were
/// written to `out` (sorted, disjoint).
pub(crate) fn intervals_for(pb: &Problem, q: &mut [f64], out: &mut [OrbitInterval; MAX_INTERVALS]) -> usize {
    let roots = boundaries(pb, q);
    let rs = &roots.v[..roots.n];
    // Classify each segment between consecutive boundaries by its midpoint.
    let mut n_out = 0usize;
    let mut prev = -PI;
    let mut open: Option<f64> = None;
    let mut wrist_first = false;
    let mut segment = |lo: f64, hi: f64, n_out: &mut usize, open: &mut Option<f64>, q: &mut [f64]| {
        if hi - lo < 1e-12 {
            return;
        }
        let mid = 0.5 * (lo + hi);
        let feasible = feasible_at(pb, mid, q, &mut wrist_first);
        match (feasible, *open) {
            (true, None) => *open = Some(lo),
            (false, Some(start)) => {
                if *n_out < MAX_INTERVALS {
                    out[*n_out] = OrbitInterval { lo: start, hi: lo };
                    *n_out += 1;
                }
                *open = None;
            }
            _ => {}
        }
    };
    for i in 0..rs.len() {
        let r = rs[i];
        segment(prev, r, &mut n_out, &mut open, q);
        prev = prev.max(r);
    }
    segment(prev, PI, &mut n_out, &mut open, q);
    if let Some(start) = open {
        if n_out < MAX_INTERVALS {
            out[n_out] = OrbitInterval { lo: start, hi: PI };
            n_out += 1;
        }
    }
    // Joined across ±π: the circle's two end intervals are one.
    n_out
}

/// The feasible ψ nearest `preferred` without computing the whole feasible set: `preferred`
/// itself if it is feasible (one evaluation); otherwise the segments between boundaries are
/// tested nearest first, and the first feasible one gives its boundary point nearest
/// `preferred` (moved inside by 1e-9 rad). `None`: no ψ is feasible.
pub(crate) fn nearest_feasible(pb: &Problem, q: &mut [f64], preferred: f64, preferred_infeasible: bool) -> Option<f64> {
    let p = wrap_angle(preferred);
    let mut wrist_first = false;
    if !preferred_infeasible && feasible_at(pb, p, q, &mut wrist_first) {
        return Some(p);
    }
    let roots = boundaries(pb, q);
    let rs = &roots.v[..roots.n];
    // Segments of the circle [−π, π] cut at the boundaries.
    let mut segs = [(0.0f64, 0.0f64); MAX_ROOTS + 1];
    let mut n = 0;
    let mut prev = -PI;
    for &r in rs.iter().chain(std::iter::once(&PI)) {
        if r - prev > 1e-12 {
            segs[n] = (prev, r);
            n += 1;
        }
        prev = prev.max(r);
    }
    let dist = |x: f64| wrap_angle(x - p).abs();
    let seg_dist = |(lo, hi): (f64, f64)| if p >= lo && p <= hi { 0.0 } else { dist(lo).min(dist(hi)) };
    let segs = &mut segs[..n];
    segs.sort_by(|a, b| seg_dist(*a).partial_cmp(&seg_dist(*b)).unwrap());
    for &(lo, hi) in segs.iter() {
        if feasible_at(pb, 0.5 * (lo + hi), q, &mut wrist_first) {
            let inset = (1e-9f64).min(0.25 * (hi - lo));
            let (a, b) = (lo + inset, hi - inset);
            return Some(if dist(a) <= dist(b) { a } else { b });
        }
    }
    None
}

/// Steps of the march after which it gives up (the full boundaries decide).
const MARCH_STEPS: usize = 64;

/// Whether [`march_nearest`] can certify every limit of this limb and target: a full pose,
/// and the screen's forms deciding every limit (`Spherical7::forms_decide`: perpendicular
/// shoulder and wrist axes, ball limits at those groups only).
pub(crate) fn march_applies(s7: &Spherical7, setup: &Setup) -> bool {
    s7.forms_decide && setup.r_last.is_some()
}

/// The feasible ψ nearest `preferred` (infeasible, `why_p` saying why on each elbow branch
/// the screen did not reject, `skip_p` which it did and `reasons_p` why, `half_p` the sine
/// and cosine of its half),
/// by marching out from it on both sides, the nearer side first: at an infeasible ψ, a limit
/// that one branch breaks stays broken until the next root of its equation (hinge equations,
/// twists, the swing cone's circumscribed circle: closed form; inside that circle the swing
/// margin is followed as the boundaries sample it), so the march jumps there; the first
/// feasible ψ reached (1e-9 past a root, as the intervals' inset) is the nearest. A few roots
/// instead of the whole circle's boundaries. `Err`: a limit it cannot follow (a singular
/// group): the caller decides by the boundaries. `Ok(None)`: no ψ is feasible.
pub(crate) fn march_nearest(
    pb: &Problem,
    q: &mut [f64],
    preferred: f64,
    (why_p, skip_p, reasons_p, half_p): ([Why; 2], [bool; 2], [Option<Broken>; 2], (f64, f64)),
) -> Result<Option<(f64, [f64; 7])>, &'static str> {
    let Problem { s7, chain, h, setup, screens, seed } = *pb;
    let p = wrap_angle(preferred);
    // Distance marched on the + and − sides.
    let mut t = [0.0f64; 2];
    let mut at_p = [true; 2];
    // The first step from p finds the same limits broken as the other side's first will, and
    // their roots give both directions' spans: the other's, kept.
    let mut other_from_p: Option<f64> = None;
    for _ in 0..MARCH_STEPS {
        let side = (t[1] < t[0]) as usize;
        if t[0] + t[1] >= 2.0 * PI {
            return Ok(None);
        }
        let dir = if side == 0 { 1.0 } else { -1.0 };
        let x = wrap_angle(p + dir * t[side]);
        let from_p = at_p[side];
        if from_p {
            if let Some(span) = other_from_p.take() {
                at_p[side] = false;
                t[side] += span + 1e-9;
                continue;
            }
        }
        // The screen's verdict per branch, with the limit it finds broken.
        let (why, skip, reasons, hx) = if std::mem::take(&mut at_p[side]) {
            (why_p, skip_p, reasons_p, half_p)
        } else {
            let hx = (0.5 * x).sin_cos();
            let (skip, reasons) = s7.screen_verdicts(screens, hx);
            let mut why = [Why::Untested; 2];
            if skip != [true; 2] {
                if let Ok(vals) = s7.best_at(chain, h, setup, x, seed, q, None, skip, Some((screens, hx)), Some(&mut why)) {
                    return Ok(Some((x, vals)));
                }
            }
            (why, skip, reasons, hx)
        };
        // Spans in direction dir and, where closed form, the opposite one.
        let (mut span, mut back) = (f64::INFINITY, f64::INFINITY);
        for (ei, f) in screens.iter().enumerate() {
            let Some(f) = f else { continue };
            let broken = if skip[ei] {
                match reasons[ei] {
                    Some(r) => r,
                    None => s7.screen_reason(f, hx).ok_or("screen")?,
                }
            } else {
                match why[ei] {
                    Why::Ball(i, true) => Broken::Twist(i),
                    Why::Ball(i, false) => {
                        span = span.min(swing_span(pb, f, ei, i, x, dir));
                        back = f64::NAN;
                        continue;
                    }
                    Why::Hinges(group, joints) => Broken::Hinges { group, joints },
                    _ => return Err("unsure"),
                }
            };
            let [ahead, behind] = span_of(pb, f, ei, broken, x, dir);
            span = span.min(ahead);
            back = back.min(behind);
        }
        if span.is_nan() || span <= 0.0 {
            return Err("no span");
        }
        if from_p && at_p[1 - side] && back > 0.0 {
            other_from_p = Some(back);
        }
        t[side] += span + 1e-9;
    }
    Err("steps")
}

/// How far in direction `dir` from ψ the limit `broken` (broken at ψ on branch `ei`) stays
/// broken, and how far in the opposite direction: the nearest roots of its equations either
/// way, all closed form.
fn span_of(pb: &Problem, forms: &ScreenForms, ei: usize, broken: Broken, psi: f64, dir: f64) -> [f64; 2] {
    let Problem { s7, chain, h, .. } = *pb;
    let both = |[a, b]: [f64; 2], r: [f64; 2]| [a.min(root_ahead(r, psi, dir)), b.min(root_ahead(r, psi, -dir))];
    // The screen's forms are f₀ + f₁·cos ψ + f₂·(sign·sin ψ) (the twists' in ψ/2).
    let sign = s7.orbit_sign;
    match broken {
        Broken::Hinges { group, joints } => {
            // Each equation uᵀ·N(ψ)·w = r as a combination of the group's forms. Only the
            // broken joints' equations: away from the singular pose (a root of the outer
            // joints' equations) each Euler branch's angles move continuously, and the middle
            // joint's two values do as a pair through it.
            let e = &s7.hinge_eqs[group];
            let fg = &forms.groups[group];
            let mut span = [f64::INFINITY; 2];
            for ((&(_, _, rr), &k), coefs) in e.eqs[..e.n].iter().zip(&e.joint).zip(&e.form_coefs) {
                if joints[k] {
                    let mut f = [0.0; 3];
                    for (c, form) in coefs.iter().zip(fg) {
                        for (fi, x) in f.iter_mut().zip(form) {
                            *fi += c * x;
                        }
                    }
                    span = both(span, trig_root_pair(f[1], sign * f[2], f[0] - rr, 1.0));
                }
            }
            span
        }
        Broken::Twist(i) => {
            // w and p − w·tan(L/2) (L a twist limit) are forms in ψ/2; where w changes sign
            // the twist passes ±π: a change of the limit broken.
            let ball = &h.limb(chain.limb).balls[i];
            let tw = &forms.twist[i];
            let mut span = both([f64::INFINITY; 2], trig_root_pair(tw[0], sign * tw[1], 0.0, 2.0));
            for t in ball.twist_tan_half {
                span = both(span, trig_root_pair(tw[2] - t * tw[0], sign * (tw[3] - t * tw[1]), 0.0, 2.0));
            }
            span
        }
        Broken::Circle(i) => {
            let (pp, qq, ss, ball) = swing_terms(pb, ei, i);
            let t = ball.twist_axis;
            let a_max = ball.widest_swing();
            both([f64::INFINITY; 2], trig_root_pair(t.dot(qq), t.dot(ss), t.dot(pp) - a_max.cos(), 1.0))
        }
    }
}

/// Ball `i`'s `rel·t = R(ax, s·ψ)·w` on branch `ei` as `P + cos ψ·Q + sin ψ·S`.
fn swing_terms<'a>(pb: &Problem<'a>, ei: usize, i: usize) -> (DVec3, DVec3, DVec3, &'a crate::model::BallLimit) {
    let Problem { s7, chain, h, setup, .. } = *pb;
    let fr = &setup.frames[ei];
    let ball = &h.limb(chain.limb).balls[i];
    let t = ball.twist_axis;
    let (ax, w, s) = if s7.balls[i].group == Some(0) {
        (fr.v, fr.r0 * (ball.rest.inverse() * t), s7.orbit_sign)
    } else {
        let r_last = setup.r_last.unwrap_or(DQuat::IDENTITY);
        (fr.r0k3_inv * fr.v, fr.r0k3_inv * (r_last * (ball.rest.inverse() * t)), -s7.orbit_sign)
    };
    let pp = ax * ax.dot(w);
    (pp, w - pp, ax.cross(w) * s, ball)
}

/// How far in direction `dir` ball `i`'s swing, broken at ψ on branch `ei`, stays broken:
/// beyond the cone's circumscribed circle until the circle (closed form); inside it, the
/// margin followed as the boundaries sample it.
fn swing_span(pb: &Problem, forms: &ScreenForms, ei: usize, i: usize, psi: f64, dir: f64) -> f64 {
    let (pp, qq, ss, ball) = swing_terms(pb, ei, i);
    let t = ball.twist_axis;
    let a_max = ball.widest_swing();
    let (sp, cp) = psi.sin_cos();
    if a_max < PI && t.dot(pp + qq * cp + ss * sp) < a_max.cos() {
        return span_of(pb, forms, ei, Broken::Circle(i), psi, dir)[0];
    }
    // First with the arc tangent good to 1.2e-5 rad, exact where that leaves the sign or the
    // hidden-peak threshold in doubt (as the boundaries' sampling does).
    let approx_ok = ball.swing.iter().all(|&x| x >= 0.05);
    let mut margin = |tau: f64| {
        let (sp, cp) = (psi + dir * tau).sin_cos();
        let m = pp + qq * cp + ss * sp;
        let n = t.cross(m);
        let sl = n.length();
        let ct = t.dot(m);
        let value = |theta: f64| {
            let swing = if sl > 1e-300 { n * (theta / sl) } else { DVec3::ZERO };
            1.0 - swing_ellipse_value(ball, swing).0
        };
        if approx_ok {
            let v = value(atan2_approx(sl, ct));
            if v.abs() > 1e-3 && (v + HIDDEN_PEAK).abs() > 1e-3 && v.is_finite() {
                return v;
            }
        }
        value(sl.atan2(ct))
    };
    margin_span(&mut margin)
}

/// How far ahead `g` (negative at 0) first turns positive, as [`sampled_roots`] would see it:
/// samples a 48th of a turn apart, each sampled local maximum close below zero searched for a
/// hidden peak, the crossing refined by false position. ∞: negative over the whole turn.
fn margin_span(g: &mut dyn FnMut(f64) -> f64) -> f64 {
    let step = 2.0 * PI / SWING_SAMPLES as f64;
    let (mut prev, mut cur) = (g(-step), (0.0, g(0.0)));
    for k in 1..=SWING_SAMPLES {
        let tau = k as f64 * step;
        let gk = g(tau);
        if gk > 0.0 {
            return crossing_from(g, cur.0, tau, cur.1, gk);
        }
        if cur.1 >= prev && cur.1 >= gk && cur.1 > -HIDDEN_PEAK && cur.1.is_finite() {
            let left = (cur.0 - step).max(0.0);
            let (peak, gp) = golden_max(g, left, tau, Some(2.0 * step));
            if gp > 0.0 {
                let gl = if left == cur.0 { cur.1 } else { g(left) };
                return crossing_from(g, left, peak, gl, gp);
            }
        }
        prev = cur.1;
        cur = (tau, gk);
    }
    f64::INFINITY
}

/// Whether some candidate at ψ satisfies all limits (q's limb joints are left as they were).
fn feasible_at(pb: &Problem, psi: f64, q: &mut [f64], wrist_first: &mut bool) -> bool {
    let Problem { s7, chain, h, setup, screens, seed } = *pb;
    let half = (0.5 * psi).sin_cos();
    let skip = s7.screened(screens, half);
    skip != [true; 2] && s7.best_at(chain, h, setup, psi, seed, q, Some(wrist_first), skip, Some((screens, half)), None).is_ok()
}

/// Largest over hinge-feasible candidates of the smallest swing-cone slack at ψ (> 0: feasible).
fn feasibility_margin(pb: &Problem, frames: &[ElbowFrame; 2], psi: f64, q: &mut [f64]) -> f64 {
    let Problem { s7, chain, h, setup, seed, .. } = *pb;
    let balls = &h.limb(chain.limb).balls;
    let mut best = -1.0f64;
    s7.candidates_at(chain, setup, frames, psi, seed, &mut |vals| {
        let mut v = *vals;
        if chain.fit_hinges(&mut v[..chain.dof()], seed).is_err() {
            return;
        }
        for (k, &j) in chain.joints.iter().enumerate() {
            q[crate::model::ROOT_NQ + j] = v[k];
        }
        let mut m = 1.0f64;
        for ball in balls {
            let (swing, _) = swing_twist(crate::limits::ball_rotation(h, ball, q), ball.twist_axis);
            m = m.min(1.0 - swing_ellipse_value(ball, swing).0);
        }
        best = best.max(m);
    });
    for (k, &j) in chain.joints.iter().enumerate() {
        q[crate::model::ROOT_NQ + j] = seed[k];
    }
    best
}

/// The feasible orbit intervals of a 7-DOF limb for `target`, with `q`'s limb joints as the
/// seed (they choose the wrist for position-only targets). Empty: no ψ satisfies the limits.
/// Errors: the target is out of reach, or the limb is not a 7-DOF analytic one.
pub fn feasible_orbit_intervals(
    ik: &super::BodyIk,
    h: &Humanoid,
    limb: LimbName,
    target: &IkTarget,
    q: &mut [f64],
) -> Result<Vec<OrbitInterval>, super::IkFailure> {
    let chain = ik.chain(limb);
    let s7 = match (&chain.spherical, chain.kind) {
        (Some(s), IkKind::Arm7 | IkKind::Leg7) => s,
        _ => return Err(super::IkFailure::Unsupported("orbit intervals exist for 7-DOF analytic limbs only")),
    };
    let mut seed = [0.0; 7];
    chain.read(q, &mut seed);
    let setup = s7.setup(chain, target, &seed)?;
    let screens = s7.screens(chain, &setup);
    let mut buf = [OrbitInterval { lo: 0.0, hi: 0.0 }; MAX_INTERVALS];
    let n = intervals_for(&Problem { s7, chain, h, setup: &setup, screens: &screens, seed: &seed }, q, &mut buf);
    Ok(buf[..n].to_vec())
}

/// The paper's orbit-angle search (DESIGN §4, [`super::OrbitChoice::Search`]): `preferred`
/// first, then alternating sides at offsets growing by `step` (+step, −step, +2·step,
/// −2·step, ... up to ±π); the first ψ for which `feasible(ψ, half)` holds is returned, `None`
/// if none does. ψ is wrapped; `half` is (sin, cos) of half the unwrapped angle, by recurrence
/// (no trigonometry per try; within ~1e-14, and equal to the wrapped ψ's up to a common sign).
///
/// Why a constant increment and not a step that itself grows: the increment is the search's
/// resolution, and feasible sets are often narrow (a few hundredths of a radian to a few
/// tenths, e.g. between a twist limit and a hinge limit), so wider gaps between tries step over
/// them. Measured on the benchmark's 5000 FK-made human-arm targets (bench/ik.py, step 0.05,
/// ψ₀ = 0): this schedule finds a feasible ψ for 99.9 %; rings of widths 1, 2, 3, ... × step
/// (offsets ±1, ±3, ±6, ...), each bisected back to within `step` once its outer edge is
/// feasible, for 97.0 % (widths capped at 2·step: 99.7 %), below the 99.9 %, for a
/// median of 10–11 tries instead of 16. Each try the limits reject is cheap (the per-ψ screen
/// rejects ~95 % of them without trigonometry), so the extra tries cost less than the misses.
/// The answer is the first feasible lattice point nearest `preferred`, within `step` of the
/// feasible set's edge: the planner passes the previous sample's ψ as `preferred`, so reach
/// motions stay continuous.
pub fn search_orbit(preferred: f64, step: f64, feasible: &mut dyn FnMut(f64, (f64, f64)) -> bool) -> Option<f64> {
    search_orbit_skipping(preferred, step, &mut |psi, half| if feasible(psi, half) { None } else { Some(0.0) })
}

/// [`search_orbit`] where a try may also say how far around it nothing is feasible:
/// `tried(ψ, half)` is `None` to accept ψ, `Some(r)` when every ψ within r of it is
/// infeasible; the tries on that side within r are then not made (the answer is the same).
pub fn search_orbit_skipping(preferred: f64, step: f64, tried: &mut dyn FnMut(f64, (f64, f64)) -> Option<f64>) -> Option<f64> {
    let step = step.abs().max(1e-3);
    let rings = (PI / step + 1e-9).floor() as usize;
    let half = (0.5 * preferred).sin_cos();
    let (sd, cd) = (0.5 * step).sin_cos();
    // Tries within r of one at ring m: rings up to m + ⌊r/step⌋ (a hair less, for round-off).
    // (No division per try: it sat on the chain from one try's verdict to the next.)
    let per_step = (1.0 - 1e-9) / step;
    let reach = |m: usize, r: f64| m + (r * per_step).min(rings as f64) as usize;
    // (sin, cos) of the half angles on the + and − sides, each turned by ±step/2 per ring.
    let (mut plus, mut minus) = (half, half);
    let mut clear = match tried(wrap_angle(preferred), half) {
        None => return Some(wrap_angle(preferred)),
        Some(r) => [reach(0, r); 2],
    };
    for m in 1..=rings {
        plus = (plus.0 * cd + plus.1 * sd, plus.1 * cd - plus.0 * sd);
        minus = (minus.0 * cd - minus.1 * sd, minus.1 * cd + minus.0 * sd);
        for (side, (off, h)) in [(m as f64 * step, plus), (-(m as f64) * step, minus)].into_iter().enumerate() {
            if m <= clear[side] {
                continue;
            }
            let psi = wrap_angle(preferred + off);
            match tried(psi, h) {
                None => return Some(psi),
                Some(r) => clear[side] = reach(m, r),
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn atan2_approx_is_within_its_bound() {
        let mut worst = 0.0f64;
        for i in 0..=200_000 {
            let a = PI * i as f64 / 200_000.0;
            for r in [1e-3, 1.0, 7.0] {
                let (y, x) = (r * a.sin(), r * a.cos());
                worst = worst.max((atan2_approx(y.abs(), x) - y.abs().atan2(x)).abs());
            }
        }
        assert!(worst < 1.2e-5, "worst {worst}");
    }

    /// The search's schedule: the preferred ψ, then +step, −step, +2·step, ... up to ±π, each
    /// once; the first feasible one is returned, after exactly the tries before it.
    #[test]
    fn search_orbit_tries_offsets_in_order() {
        let step = 0.05;
        let mut tried = Vec::new();
        assert_eq!(search_orbit(0.3, step, &mut |psi, half| {
            tried.push(psi);
            // The half angle's sine and cosine, up to a common sign.
            let (s, c) = (0.5 * psi).sin_cos();
            assert!((half.0 * c - half.1 * s).abs() < 1e-13 && (half.0 * s + half.1 * c).abs() > 1.0 - 1e-13, "ψ = {psi}");
            false
        }), None);
        // Offsets 0, ±1, ..., ±62 steps (62·0.05 = 3.1 ≤ π < 63·0.05).
        assert_eq!(tried.len(), 1 + 2 * 62);
        for (k, &psi) in tried.iter().enumerate() {
            let off = k.div_ceil(2) as f64 * step * if k % 2 == 1 { 1.0 } else { -1.0 };
            assert!((wrap_angle(psi - 0.3 - off)).abs() < 1e-12 && psi.abs() <= PI, "try {k}: ψ = {psi}");
        }
        // A feasible interval at +[0.31, 0.4]: +7 steps, the 14th try; at −[0.31, 0.4]: −7
        // steps, the 15th.
        for (side, tries) in [(1.0, 14), (-1.0, 15)] {
            let mut n = 0;
            let found = search_orbit(0.0, step, &mut |psi, _| {
                n += 1;
                (0.31..=0.4).contains(&(side * psi))
            });
            assert!((found.unwrap() - side * 0.35).abs() < 1e-12);
            assert_eq!(n, tries);
        }
        // Across the seam: from ψ₀ = 3.1, +2 steps is −π + 0.0584.
        let found = search_orbit(3.1, step, &mut |psi, _| (-3.1..-3.0).contains(&psi)).unwrap();
        assert!((found - wrap_angle(3.2)).abs() < 1e-12);
    }

    /// The march finds the feasible ψ nearest the preferred one that the full boundaries find
    /// (rarely a nearer one they miss; none only when they find none), on FK-made targets of
    /// every 7-DOF human limb, with preferred ψ that break a limit; it gives up on few.
    #[test]
    fn march_agrees_with_the_boundaries() {
        let h = Humanoid::builtin("human").unwrap();
        let ik = crate::ik::BodyIk::new(&h).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (mut marched, mut gave_up, mut none, mut nearer) = (0, 0, 0, 0);
        let mut reasons = std::collections::BTreeMap::new();
        for limb in LimbName::ALL {
            let chain = ik.chain(limb);
            let s7 = chain.spherical.as_ref().unwrap();
            let l = h.limb(limb);
            for _ in 0..3000 {
                let (q, target) = crate::ik::fk_pose_case(&h, limb, |jt| rng.random_range(jt.lower.max(-PI)..=jt.upper.min(PI)));
                if l.balls.iter().any(|b| crate::limits::check_ball(&h, b, &q).is_err()) {
                    continue;
                }
                let mut seed = [0.0; 7];
                chain.read(&h.standing, &mut seed);
                let mut q = h.standing.clone();
                let setup = s7.setup(chain, &target, &seed).unwrap();
                let screens = s7.screens(chain, &setup);
                let preferred = rng.random_range(-PI..PI);
                let mut why = [Why::Untested; 2];
                if s7.best_at(chain, &h, &setup, preferred, &seed, &mut q, None, [false; 2], None, Some(&mut why)).is_ok() {
                    continue;
                }
                assert!(march_applies(s7, &setup));
                let pb = Problem { s7, chain, h: &h, setup: &setup, screens: &screens, seed: &seed };
                let full = nearest_feasible(&pb, &mut q, preferred, true);
                match march_nearest(&pb, &mut q, preferred, (why, [false; 2], [None; 2], (0.5 * preferred).sin_cos())) {
                    Err(why) => {
                        gave_up += 1;
                        *reasons.entry(why).or_insert(0) += 1;
                    }
                    Ok(m) => {
                        marched += 1;
                        none += m.is_none() as usize;
                        let d = |x: f64| wrap_angle(x - preferred).abs();
                        // Never farther (what it returns the exact test accepted); nearer only
                        // where the boundaries' sampling missed a piece.
                        match (m, full) {
                            (None, None) => {}
                            (Some((a, _)), Some(b)) => {
                                assert!(d(a) <= d(b) + 1e-8, "{limb:?}: march {a} vs boundaries {b} from {preferred}");
                                nearer += (d(a) < d(b) - 1e-8) as usize;
                            }
                            (Some(_), None) => nearer += 1,
                            (None, f) => panic!("{limb:?}: march found none, the boundaries {f:?} from {preferred}"),
                        }
                    }
                }
                assert_eq!(q, h.standing);
            }
        }
        println!("marched {marched} ({nearer} nearer than the boundaries), gave up {gave_up} {reasons:?}, none {none}");
        assert!(nearer * 100 < marched);
        assert!(gave_up * 5 < marched, "marched {marched}, gave up {gave_up}");
    }

    /// Each hinge-limit equation written with the screen's forms has the value uᵀ·N(ψ)·w
    /// of the group's rotation at ψ, on every 7-DOF human limb.
    #[test]
    fn hinge_equations_from_the_forms() {
        let h = Humanoid::builtin("human").unwrap();
        let ik = crate::ik::BodyIk::new(&h).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut checked = 0;
        for limb in LimbName::ALL {
            let chain = ik.chain(limb);
            let s7 = chain.spherical.as_ref().unwrap();
            for _ in 0..200 {
                let (_, target) = crate::ik::fk_pose_case(&h, limb, |_| rng.random_range(-1.0..1.0));
                let mut seed = [0.0; 7];
                chain.read(&h.standing, &mut seed);
                let Ok(setup) = s7.setup(chain, &target, &seed) else { continue };
                let screens = s7.screens(chain, &setup);
                let r_last = setup.r_last.unwrap();
                for (fr, forms) in setup.frames.iter().zip(&screens) {
                    let Some(forms) = forms else { continue };
                    let psi: f64 = rng.random_range(-PI..PI);
                    let (sh, ch) = (0.5 * s7.orbit_sign * psi).sin_cos();
                    let turn = DQuat::from_xyzw(fr.v.x * sh, fr.v.y * sh, fr.v.z * sh, ch);
                    for (g, t) in [(0, &s7.shoulder), (1, &s7.wrist)] {
                        let r = if g == 0 { turn * fr.r0 } else { fr.r0k3_inv * (turn.conjugate() * r_last) };
                        let n = t.pre.inverse() * r * t.post.inverse();
                        let e = &s7.hinge_eqs[g];
                        for (&(u, w, _), coefs) in e.eqs[..e.n].iter().zip(&e.form_coefs) {
                            let exact = u.dot(n * w);
                            let (cp, sp) = (psi.cos(), s7.orbit_sign * psi.sin());
                            let from_forms: f64 = coefs.iter().zip(&forms.groups[g]).map(|(c, f)| c * (f[0] + f[1] * cp + f[2] * sp)).sum();
                            assert!((exact - from_forms).abs() < 1e-12, "{limb:?} group {g}: {exact} vs {from_forms}");
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert!(checked > 4000, "{checked}");
    }

    /// A positive island narrower than the sample step, just past π: found across the seam.
    #[test]
    fn sampled_roots_find_an_island_across_the_seam() {
        let d0 = 0.065;
        let mut g = |psi: f64| 0.001 - (wrap_angle(psi - PI) - d0).powi(2);
        let mut roots = Roots { v: [0.0; MAX_ROOTS], n: 0 };
        sampled_roots(&mut g, SWING_SAMPLES, &mut roots);
        let mut found = roots.v[..roots.n].to_vec();
        found.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let half = 0.001f64.sqrt();
        let expected = [-PI + d0 - half, -PI + d0 + half];
        assert_eq!(found.len(), 2, "{found:?}");
        for (f, e) in found.iter().zip(expected) {
            assert!((f - e).abs() < 1e-10, "{found:?} vs {expected:?}");
        }
    }

    #[test]
    fn swing_of_matches_swing_twist() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for _ in 0..20_000 {
            let axis = DVec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            let t = DVec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            let (Some(axis), Some(t)) = (axis.try_normalize(), t.try_normalize()) else { continue };
            let r = DQuat::from_axis_angle(axis, rng.random_range(-3.1..3.1));
            let a = swing_of(r, t);
            let b = swing_twist(r, t).0;
            assert!((a - b).length() < 1e-12, "{a:?} vs {b:?}");
        }
    }
}
