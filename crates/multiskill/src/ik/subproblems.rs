//! Geometric subproblems of closed-form IK (Paden–Kahan), for arbitrary unit axes through a
//! common point, and the three-axis rotation decomposition built from them.

use crate::math::{DMat3, DQuat, DVec3};

/// Subproblem 1: the angle θ such that rotating `p` about unit `w` by θ brings it as close as
/// possible to `q` (exact when both have the same component along `w` and the same length).
#[inline]
pub fn rotation_angle_to(w: DVec3, p: DVec3, q: DVec3) -> f64 {
    let pp = p - w * w.dot(p);
    let qp = q - w * w.dot(q);
    crate::math::atan2(w.dot(pp.cross(qp)), pp.dot(qp))
}

/// Subproblem 2: angles (α, β) with `R(a, α)·R(b, β)·p = q`, for unit axes `a`, `b` (not
/// parallel). Up to two solutions; none if `q` is not reachable. `|p| = |q|` is assumed.
#[inline]
pub fn two_axis(a: DVec3, b: DVec3, p: DVec3, q: DVec3) -> ([(f64, f64); 2], usize) {
    // z = R(b, β)·p = R(a, −α)·q lies on both circles: a·z = a·q, b·z = b·p, |z| = |p|.
    let ab = a.dot(b);
    let den = ab * ab - 1.0;
    let (aq, bp) = (a.dot(q), b.dot(p));
    let x1 = (ab * bp - aq) / den;
    let x2 = (ab * aq - bp) / den;
    let axb = a.cross(b);
    let n2 = axb.length_squared();
    let rem = p.length_squared() - x1 * x1 - x2 * x2 - 2.0 * x1 * x2 * ab;
    // Round-off: a target exactly on the boundary can come out slightly negative.
    let scale = p.length_squared().max(1e-300);
    if rem < -1e-10 * scale {
        return ([(0.0, 0.0); 2], 0);
    }
    let x3 = (rem.max(0.0) / n2).sqrt();
    let mut out = [(0.0, 0.0); 2];
    for (k, sign) in [1.0, -1.0].into_iter().enumerate() {
        let z = a * x1 + b * x2 + axb * (sign * x3);
        let beta = rotation_angle_to(b, p, z);
        let alpha = rotation_angle_to(a, z, q);
        out[k] = (alpha, beta);
    }
    (out, if x3 == 0.0 { 1 } else { 2 })
}

/// A chain of three revolute joints whose axes meet at one point, reduced to
/// `R = R(a, α)·R(b, β)·R(c, γ)·K` with constant axes (all in the chain's base frame) and a
/// constant rotation `K`. Built from the joints' origin rotations `O₁, O₂, O₃` and local
/// axes: `O₁R(a₁,α)O₂R(a₂,β)O₃R(a₃,γ) = O₁·R(a, α)R(b, β)R(c, γ)·(O₂O₃)` with
/// `a = a₁`, `b = O₂a₂`, `c = O₂O₃a₃`; `O₁` is kept apart.
#[derive(Debug, Clone, Copy)]
pub struct ThreeAxis {
    pub pre: DQuat,
    pub a: DVec3,
    pub b: DVec3,
    pub c: DVec3,
    pub post: DQuat,
    /// For a ⊥ b ⊥ c (both pairs): `s` with the second Euler branch's β = s − β.
    pub second_branch_beta: Option<f64>,
    /// For a ⊥ b ⊥ c: the angle of c from a towards a × b (β's offset).
    sigma: f64,
    /// `pre·{a, a×b, −b}` and `post⁻¹·{c, c×b, b}`: the five values straight from `r`.
    pu: [DVec3; 3],
    pw: [DVec3; 3],
}

impl ThreeAxis {
    pub fn new(origins: [DQuat; 3], axes: [DVec3; 3]) -> ThreeAxis {
        let o23 = origins[1] * origins[2];
        let (a, b, c) = (axes[0], origins[1] * axes[1], o23 * axes[2]);
        // R(a, π)·R(c, π) = (−a·c, a × c) as a quaternion, a turn about ±b when both are ⊥ b.
        let second_branch_beta = if a.dot(b).abs() < 1e-12 && b.dot(c).abs() < 1e-12 {
            Some(2.0 * b.dot(a.cross(c)).atan2(-a.dot(c)))
        } else {
            None
        };
        let (axb, cxb) = (a.cross(b), c.cross(b));
        let sigma = axb.dot(c).atan2(a.dot(c));
        let (pu, pw) = ([a, axb, -b].map(|u| origins[0] * u), [c, cxb, b].map(|w| o23.inverse() * w));
        ThreeAxis { pre: origins[0], a, b, c, post: o23, second_branch_beta, sigma, pu, pw }
    }

    /// The rotation for angles `(α, β, γ)`.
    pub fn rotation(&self, angles: [f64; 3]) -> DQuat {
        self.pre
            * DQuat::from_axis_angle(self.a, angles[0])
            * DQuat::from_axis_angle(self.b, angles[1])
            * DQuat::from_axis_angle(self.c, angles[2])
            * self.post
    }

    /// For a ⊥ b ⊥ c: vectors `(u₁, u₂, u₃)` and `(w₁, w₂, w₃)` such that, with
    /// `N = pre⁻¹·r·post⁻¹` and `f(i, j) = uᵢ·N·wⱼ`, the first angle α is atan2(f(3, 1), f(2, 1))
    /// and the last angle γ is atan2(f(1, 3), f(1, 2)), each modulo π (one per Euler branch).
    /// Subproblem 2 for `R(a, α)·R(b, β)·c = q = N·c` puts R(b, β)·c along ±(a × b) off the
    /// a-axis, so α turns a × b to q's part ⊥ a: atan2(−b·q, (a×b)·q); γ likewise from
    /// `Nᵀ·a = R(c, −γ)·R(b, −β)·a`.
    pub fn outer_angle_terms(&self) -> ([DVec3; 3], [DVec3; 3]) {
        let (a, b, c) = (self.a, self.b, self.c);
        ([a, a.cross(b), -b], [c, c.cross(b), b])
    }

    /// All (up to two) angle triples producing rotation `r`. When the first and last axes line
    /// up (a singular "gimbal" pose), α is taken from `alpha_hint` and one solution returned.
    pub fn solve(&self, r: DQuat, alpha_hint: f64) -> ([[f64; 3]; 2], usize) {
        if let Some(s) = self.second_branch_beta {
            // u·N·w = (pre·u)·r·(post⁻¹·w): pre and post folded into the vectors.
            let rm = DMat3::from_quat(r);
            let (rw, rtu) = (rm * self.pw[0], rm.transpose() * self.pu[0]);
            let (u, w) = (&self.pu, &self.pw);
            let f = [u[0].dot(rw), u[1].dot(rw), u[2].dot(rw), rtu.dot(w[1]), rtu.dot(w[2])];
            return self.solve_perpendicular(f, s, || self.pre.inverse() * r * self.post.inverse(), alpha_hint);
        }
        let n = self.pre.inverse() * r * self.post.inverse();
        let nm = DMat3::from_quat(n);
        let q = nm * self.c;
        let (a, b, c) = (self.a, self.b, self.c);
        let mut out = [[0.0; 3]; 2];
        // Subproblem 2 for R(a, α)·R(b, β)·c = q (as `two_axis`), keeping the intersection
        // points z = R(b, β)·c and cos β, sin β for γ.
        let ab = a.dot(b);
        let den = ab * ab - 1.0;
        let (aq, bp) = (a.dot(q), b.dot(c));
        let x1 = (ab * bp - aq) / den;
        let x2 = (ab * aq - bp) / den;
        let axb = a.cross(b);
        let n2 = axb.length_squared();
        let rem = c.length_squared() - x1 * x1 - x2 * x2 - 2.0 * x1 * x2 * ab;
        let scale = c.length_squared().max(1e-300);
        if rem < -1e-10 * scale {
            return (out, 0);
        }
        let x3 = (rem.max(0.0) / n2).sqrt();
        let count = if x3 == 0.0 { 1 } else { 2 };
        // β: the turn about b from c to z (subproblem 1, with its cosine and sine kept).
        let cp = c - b * b.dot(c);
        let z0 = a * x1 + b * x2;
        let z_of = |sign: f64| z0 + axb * (sign * x3);
        let beta_of = |z: DVec3| {
            let zp = z - b * b.dot(z);
            let (y, x) = (b.dot(cp.cross(zp)), cp.dot(zp));
            let rr = (x * x + y * y).sqrt();
            (crate::math::atan2(y, x), x / rr, y / rr)
        };
        // Singular: c is carried onto a by R(b, β), so α and γ turn about the same line.
        let z1 = z_of(1.0);
        if z1.cross(a).length() < 1e-9 {
            let beta = beta_of(z1).0;
            out[0] = self.gamma_slow(n, alpha_hint, beta);
            return (out, 1);
        }
        let nta = nm.transpose() * a;
        let bxa = b.cross(a);
        for (k, sign) in [1.0, -1.0].into_iter().enumerate().take(count) {
            let z = if k == 0 { z1 } else { z_of(sign) };
            let (beta, cb, sb) = beta_of(z);
            let alpha = rotation_angle_to(a, z, q);
            // Nᵀa = R(c, −γ)·R(b, −β)·a: γ by subproblem 1 about c, unless R(b, −β)·a is
            // nearly along c (close to the singular pose), where another vector is better.
            let u = a * cb - bxa * sb + b * (ab * (1.0 - cb));
            out[k] = if u.cross(c).length_squared() > 1e-2 {
                [alpha, beta, -rotation_angle_to(c, u, nta)]
            } else {
                self.gamma_slow(n, alpha, beta)
            };
        }
        (out, count)
    }

    /// [`ThreeAxis::solve`] for a ⊥ b ⊥ c from the five values `f = [a·Nc, (a×b)·Nc, −b·Nc,
    /// a·N(c×b), a·Nb]` (those of [`ThreeAxis::outer_angle_terms`]). R(a, −α) sends Nc into the
    /// plane ⊥ b, onto `(a·Nc)·a + ρ·(a×b)` with ρ the length of Nc's part ⊥ a, so each angle
    /// is one arc tangent of values at hand (no rotation built): α = atan2(−b·Nc, (a×b)·Nc),
    /// β = σ − atan2(ρ, a·Nc), and γ likewise from Nᵀa (its sign fixed by ρ > 0).
    #[inline]
    pub(crate) fn solve_perpendicular(&self, f: [f64; 5], s: f64, n: impl FnOnce() -> DQuat, alpha_hint: f64) -> ([[f64; 3]; 2], usize) {
        let mut out = [[0.0; 3]; 2];
        let rho = (f[1] * f[1] + f[2] * f[2]).sqrt();
        let beta = wrap_angle(self.sigma - crate::math::atan2(rho, f[0]));
        if rho < 1e-9 {
            // Singular: c is carried onto ±a, α and γ turn about one line.
            out[0] = self.gamma_slow(n(), alpha_hint, beta);
            return (out, 1);
        }
        let alpha = crate::math::atan2(f[2], f[1]);
        // Near the singular pose γ is taken from the rotation left, as α fixes it.
        out[0] = if rho * rho > 1e-2 { [alpha, beta, crate::math::atan2(-f[4], -f[3])] } else { self.gamma_slow(n(), alpha, beta) };
        let pi = std::f64::consts::PI;
        let [a0, b0, g0] = out[0];
        out[1] = [wrap_angle(a0 + pi), wrap_angle(s - b0), wrap_angle(g0 + pi)];
        (out, 2)
    }

    /// (α, β, γ) with γ from the rotation left after R(a, α)·R(b, β).
    #[inline]
    fn gamma_slow(&self, n: DQuat, alpha: f64, beta: f64) -> [f64; 3] {
        let rab = DQuat::from_axis_angle(self.a, alpha) * DQuat::from_axis_angle(self.b, beta);
        let rc = rab.inverse() * n;
        // γ: turn of a vector perpendicular to c.
        let perp = self.c.any_orthonormal_vector();
        [alpha, beta, rotation_angle_to(self.c, perp, rc * perp)]
    }
}

/// Wraps an angle into (−π, π].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let (pi, t) = (std::f64::consts::PI, std::f64::consts::TAU);
    // Below 4π in magnitude, at most two turns off: subtracting them is exact (Sterbenz), as
    // the remainder is, and far cheaper.
    let mut x = if a.abs() < 2.0 * t { a } else { a % t };
    for _ in 0..2 {
        if x > pi {
            x -= t;
        } else if x <= -pi {
            x += t;
        }
    }
    x
}

/// The representative of angle `a` (mod 2π) inside `[lo, hi]`, or the nearest one to `near`
/// when several fit (joint ranges wider than 2π); `None` if no representative fits.
#[inline]
pub fn angle_in_range(a: f64, lo: f64, hi: f64, near: f64, eps: f64) -> Option<f64> {
    let t = std::f64::consts::TAU;
    // Smallest representative ≥ lo − eps (a itself when less than half a turn above: ceil
    // is a library call on the baseline target, and that is the common case).
    let below = lo - eps - a;
    let base = if below <= 0.0 && below > -0.5 * t { a } else { a + (below / t).ceil() * t };
    if !(base <= hi + eps) {
        return None; // above the range, or NaN
    }
    if base + t > hi + eps {
        return Some(base.clamp(lo, hi)); // one representative: the common case, no calls
    }
    // A range wider than 2π: the turn nearest `near`, in closed form (a loop over the turns
    // would run for as many turns as the range holds: forever for a limit of 1e308).
    let turns = ((hi + eps - base) / t).floor();
    let best = base + ((near - base) / t).round().clamp(0.0, turns) * t;
    Some(best.clamp(lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn rand_unit(rng: &mut ChaCha8Rng) -> DVec3 {
        loop {
            let v = DVec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            if v.length() > 0.1 && v.length() < 1.0 {
                return v.normalize();
            }
        }
    }

    /// Every solution reproduces the rotation of `ang`, and `ang` is one of them.
    fn assert_round_trip(t: &ThreeAxis, ang: [f64; 3]) {
        let r = t.rotation(ang);
        let (sols, n) = t.solve(r, ang[0]);
        assert!(n >= 1);
        let mut found = false;
        for s in &sols[..n] {
            let err = crate::math::rotation_angle_between(t.rotation(*s), r);
            assert!(err < 1e-9, "err {err}");
            found |= s.iter().zip(&ang).all(|(a, b)| wrap_angle(a - b).abs() < 1e-7);
        }
        assert!(found, "the original angles are one of the solutions");
    }

    #[test]
    fn three_axis_round_trip_random_axes() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..5000 {
            let origins = [0; 3].map(|_| DQuat::from_axis_angle(rand_unit(&mut rng), rng.random_range(-3.0..3.0)));
            let axes = [0; 3].map(|_| rand_unit(&mut rng));
            let t = ThreeAxis::new(origins, axes);
            let ang = [0; 3].map(|_| rng.random_range(-3.1..3.1));
            assert_round_trip(&t, ang);
        }
    }

    /// Perpendicular consecutive axes (every model's shoulders and wrists): the second branch
    /// is derived from the first; both reproduce the rotation.
    #[test]
    fn three_axis_round_trip_perpendicular_axes() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let frames = [DVec3::X, DVec3::Y, DVec3::Z];
        let mut derived = 0;
        for i in 0..5000 {
            let origins = [0; 3].map(|_| DQuat::from_axis_angle(rand_unit(&mut rng), rng.random_range(-3.0..3.0)));
            // Local axes chosen so that b = O₂a₂ ⊥ a and c = O₂O₃a₃ ⊥ b (a ∥ c every third case).
            let a = frames[i % 3];
            let b = frames[(i + 1) % 3];
            let c = if i % 3 == 0 { a } else { frames[(i + 2) % 3] };
            let origins = [origins[0], DQuat::IDENTITY, DQuat::IDENTITY];
            let t = ThreeAxis::new(origins, [a, b, c]);
            derived += t.second_branch_beta.is_some() as usize;
            let ang = [0; 3].map(|_| rng.random_range(-3.1..3.1));
            assert_round_trip(&t, ang);
        }
        assert_eq!(derived, 5000);
    }

    /// The outer angles of every solution, modulo π, from `outer_angle_terms`.
    #[test]
    fn outer_angle_terms_give_the_outer_angles() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let frames = [DVec3::X, DVec3::Y, DVec3::Z];
        for i in 0..3000 {
            let o = [0; 3].map(|_| DQuat::from_axis_angle(rand_unit(&mut rng), rng.random_range(-3.0..3.0)));
            let (a, b) = (frames[i % 3], frames[(i + 1) % 3]);
            let c = if i % 3 == 0 { a } else { frames[(i + 2) % 3] };
            // Perpendicular local axes, then a turn of the middle and last frames about the
            // axes that keeps them perpendicular.
            let t = ThreeAxis::new([o[0], DQuat::from_axis_angle(a, rng.random_range(-3.0..3.0)), DQuat::from_axis_angle(b, rng.random_range(-3.0..3.0))], [a, b, c]);
            assert!(t.second_branch_beta.is_some());
            let ang = [0; 3].map(|_| rng.random_range(-3.1..3.1));
            let n = t.pre.inverse() * t.rotation(ang) * t.post.inverse();
            let (u, w) = t.outer_angle_terms();
            let f = |i: usize, j: usize| u[i].dot(n * w[j]);
            let mod_pi = |x: f64| {
                let d = wrap_angle(x).rem_euclid(std::f64::consts::PI);
                d.min(std::f64::consts::PI - d)
            };
            assert!(mod_pi(f(2, 0).atan2(f(1, 0)) - ang[0]) < 1e-9, "α");
            assert!(mod_pi(f(0, 2).atan2(f(0, 1)) - ang[2]) < 1e-9, "γ");
        }
    }

    /// The same values as the plain remainder formula (up to the sign of a zero).
    #[test]
    fn wrap_angle_matches_the_remainder() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let (pi, t) = (std::f64::consts::PI, std::f64::consts::TAU);
        let reference = |a: f64| {
            let x = a % t;
            if x > pi {
                x - t
            } else if x <= -pi {
                x + t
            } else {
                x
            }
        };
        let edges = [pi, -pi, t, -t, 3.0 * pi, -3.0 * pi, 2.0 * t, -2.0 * t, 0.0];
        for a in edges.into_iter().chain((0..200_000).map(|_| rng.random_range(-30.0..30.0))) {
            for x in [a, a.next_up(), a.next_down()] {
                assert_eq!(wrap_angle(x), reference(x), "{x}");
            }
        }
    }

    #[test]
    fn angle_in_range_picks_representative() {
        let pi = std::f64::consts::PI;
        assert_eq!(angle_in_range(0.5, -1.0, 1.0, 0.0, 0.0), Some(0.5));
        assert!((angle_in_range(0.5 + 2.0 * pi, -1.0, 1.0, 0.0, 0.0).unwrap() - 0.5).abs() < 1e-12);
        assert_eq!(angle_in_range(2.0, -1.0, 1.0, 0.0, 0.0), None);
        let wide = angle_in_range(0.1, -7.0, 7.0, 6.0, 0.0).unwrap();
        assert!((wide - (0.1 + 2.0 * pi)).abs() < 1e-12);
        assert!((angle_in_range(0.1, -7.0, 7.0, -6.0, 0.0).unwrap() - (0.1 - 2.0 * pi)).abs() < 1e-12);
        assert!((angle_in_range(0.1, -7.0, 7.0, 100.0, 0.0).unwrap() - (0.1 + 2.0 * pi)).abs() < 1e-12);
    }

    /// Issue #19: a limit of 1e308 made the search over turns run forever (x + 2π == x).
    #[test]
    fn angle_in_range_returns_for_huge_ranges() {
        let a = angle_in_range(0.5, -1.0, 1e308, 3.0, 1e-9).unwrap();
        assert!((a - 0.5).abs() < 1e-12, "{a}");
        let far = angle_in_range(0.5, -1.0, 1e308, 1e6, 1e-9).unwrap();
        assert!((far - 1e6).abs() <= std::f64::consts::PI, "{far}");
    }
}
