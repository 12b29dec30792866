//! Closed-form IK for limbs with a spherical base joint (three axes meeting at the shoulder
//! or hip centre S), one elbow/knee hinge, and a spherical or two-axis distal joint meeting
//! at the wrist/ankle centre W.
//!
//! Chain bodies are numbered by joint: body k is moved by joint k; `B` is the base body.
//! The elbow is joint 3 in every kind (arm7, leg7, leg6, arm5).
//!
//! What a target fixes ([`Setup`]), the per-ψ screen ([`ScreenForms`]) and the exact test at a
//! ψ, on [`Spherical7`] (whose fixed geometry `chain` precomputes); `leg6` whole. Which ψ to
//! test is `orbit`'s.

use super::chain::{elbow_terms, finish_with_accept, Best, LimbChain, Spherical7, SCREEN_SLACK};
use super::subproblems::two_axis;
use super::{IkFailure, IkResult, IkSolution, IkTarget};
use crate::math::{axis_rotation, DMat3, DQuat, DVec3, Pose};
use crate::model::{Humanoid, IkKind};

impl Spherical7 {
    /// [`elbow_terms`] for a point on body 3 (the wrist centre's are precomputed).
    #[inline]
    fn elbow_terms(&self, p_3: DVec3) -> (f64, f64, f64) {
        if p_3 == self.w_3 {
            return self.wrist_terms;
        }
        elbow_terms(self.elbow_axis, self.s_j3, p_3)
    }

    /// Elbow angles putting point `p_3` (on body 3) at distance `d` from S: up to two, or the
    /// signed distance by which `d` is out of range.
    #[inline]
    fn elbow_angles(&self, p_3: DVec3, d: f64) -> Result<([f64; 2], usize), f64> {
        let (c, k, theta0) = self.elbow_terms(p_3);
        if k < 1e-12 {
            return Err(d - c.sqrt()); // no elbow: fixed length
        }
        let cosv = (c - d * d) / k;
        if cosv < -1.0 - 1e-12 {
            return Err(d - (c + k).sqrt());
        }
        if cosv > 1.0 + 1e-12 {
            return Err(d - (c - k).max(0.0).sqrt());
        }
        let acos = cosv.clamp(-1.0, 1.0).acos();
        if acos < 1e-12 {
            Ok(([theta0, theta0], 1))
        } else {
            Ok(([theta0 - acos, theta0 + acos], 2))
        }
    }

    /// (sin, cos) of half of each of [`Spherical7::elbow_angles`]' angles (same order, same
    /// `p_3` and `d`, in range), from the cosine the law of cosines gives: θ = θ₀ ∓ φ with
    /// cos φ known, so the halves need two square roots, not the arc cosine's result (which
    /// the elbow's value still takes, off this chain).
    #[inline]
    fn elbow_half_angles(&self, p_3: DVec3, d: f64, n: usize) -> [(f64, f64); 2] {
        let (c, k, theta0) = self.elbow_terms(p_3);
        let (s0, c0) = if p_3 == self.w_3 { self.wrist_half0 } else { (0.5 * theta0).sin_cos() };
        if n < 2 {
            return [(s0, c0); 2];
        }
        let cosv = ((c - d * d) / k).clamp(-1.0, 1.0);
        let (ch, sh) = ((0.5 * (1.0 + cosv)).sqrt(), (0.5 * (1.0 - cosv)).sqrt());
        [(s0 * ch - c0 * sh, c0 * ch + s0 * sh), (s0 * ch + c0 * sh, c0 * ch - s0 * sh)]
    }

    /// The elbow's rotation `k3 = O3·R(axis, θ)` (body 3 in body 2).
    #[inline]
    pub(super) fn elbow_rotation(&self, theta: f64) -> DQuat {
        self.o3.rotation * axis_rotation(self.elbow_axis, theta)
    }

    /// The unit shoulder–wrist direction and the rotation `R_B_2` with orbit angle 0, for the
    /// elbow rotation `k3` ([`Spherical7::elbow_rotation`]) and the point `p_3` (on body 3)
    /// sent to `p_target` (in B).
    #[inline]
    pub(super) fn orbit_frame(&self, k3: DQuat, p_3: DVec3, p_target: DVec3) -> (DVec3, DQuat) {
        let p_2 = k3 * p_3 + self.o3.translation;
        self.orbit_frame_of((p_2 - self.s_2).normalize(), (p_target - self.s_b).normalize())
    }

    /// [`Spherical7::orbit_frame`] from the unit shoulder–point directions in body 2 (`u`) and
    /// in B (`v`).
    #[inline]
    fn orbit_frame_of(&self, u: DVec3, v: DVec3) -> (DVec3, DQuat) {
        let dot = u.dot(v);
        if dot < -1.0 + 1e-6 {
            return self.orbit_frame_antiparallel(u, v);
        }
        // The arc rotation from u to v as the unnormalised (u × v, 1 + u·v), which turns a
        // vector and scales it by its squared norm: only directions are measured from it, and
        // one normalisation at the end serves both quaternions (fewer chained square roots).
        let (xa, wa) = (u.cross(v), 1.0 + dot);
        let e0 = self.o3.translation - self.s_2;
        // Where the elbow is under the arc (scaled), measured about v from the reference.
        let e = e0 * (wa * wa - xa.length_squared()) + xa * (2.0 * xa.dot(e0)) + xa.cross(e0) * (2.0 * wa);
        let e_perp = e - v * v.dot(e);
        let reference = self.reference_perp(v);
        // R_B_2(ψ) = R(v, sign·(ψ − ψ_align))·arc, ψ_align = sign·θ for the turn θ about v
        // from the reference to e_perp; at ψ = 0 it is R(v, −θ)·arc. Its half-angle
        // quaternion straight from (cos θ, sin θ)·r, without the angle.
        let (x, y) = (reference.dot(e_perp), v.dot(reference.cross(e_perp)));
        let r = (x * x + y * y).sqrt();
        // (r + x, y) and (y, r − x) are both along (cos θ/2, sin θ/2) (the second up to sign);
        // each is well-conditioned on its side of x = 0.
        let (c, s) = if x >= 0.0 { (r + x, y) } else { (y, r - x) };
        let arc = DQuat::from_xyzw(xa.x, xa.y, xa.z, wa);
        let nn = (c * c + s * s) * (wa * wa + xa.length_squared());
        if nn.is_nan() || nn <= 0.0 {
            return (v, arc.normalize());
        }
        let back = DQuat::from_xyzw(-v.x * s, -v.y * s, -v.z * s, c);
        (v, (back * arc) * (1.0 / nn.sqrt()))
    }

    /// [`Spherical7::orbit_frame`] when u and v are (nearly) opposite: the arc normalised first.
    #[cold]
    fn orbit_frame_antiparallel(&self, u: DVec3, v: DVec3) -> (DVec3, DQuat) {
        let r_align = DQuat::from_rotation_arc(u, v);
        let e = r_align * (self.o3.translation - self.s_2);
        let e_perp = e - v * v.dot(e);
        let reference = self.reference_perp(v);
        let (x, y) = (reference.dot(e_perp), v.dot(reference.cross(e_perp)));
        let r = (x * x + y * y).sqrt();
        let (c, s) = if x >= 0.0 { (r + x, y) } else { (y, r - x) };
        let n = (c * c + s * s).sqrt();
        let back = if n > 0.0 { DQuat::from_xyzw(-v.x * s / n, -v.y * s / n, -v.z * s / n, c / n) } else { DQuat::IDENTITY };
        (v, back * r_align)
    }

    #[inline]
    fn reference_perp(&self, v: DVec3) -> DVec3 {
        let r = self.orbit_ref - v * v.dot(self.orbit_ref);
        if r.length_squared() > 1e-12 {
            r
        } else {
            self.orbit_ref2 - v * v.dot(self.orbit_ref2)
        }
    }

    /// The orbit angle of a chain configuration: the ψ with which the IK reproduces it. For a
    /// bent limb this is the elbow's angle about the shoulder–wrist line; for a straight one
    /// (where the elbow is on the line) it is the upper arm's turn about that line, so that
    /// motions starting straight continue smoothly. `position_only`: measured about the
    /// shoulder–end-point line with the wrist as it is (the line position targets use).
    pub(super) fn orbit_angle_of(&self, chain: &LimbChain, vals: &[f64], position_only: bool) -> f64 {
        let mut poses = [Pose::IDENTITY; 16];
        chain.body_poses(vals, &mut poses[..chain.dof()]);
        let p_3 = if position_only {
            let mut t3_end = Pose::IDENTITY;
            for k in 4..chain.dof() {
                t3_end = t3_end * chain.origins[k] * Pose::from_rotation(axis_rotation(chain.axes[k], vals[k]));
            }
            (t3_end * chain.t_last_end).translation
        } else {
            self.w_3
        };
        let p_target = poses[3].transform_point(p_3);
        let (v, r0) = self.orbit_frame(self.elbow_rotation(vals[3]), p_3, p_target);
        let r_b2 = poses[2].rotation;
        let d = (r_b2 * r0.inverse()).normalize();
        let d = if d.w < 0.0 { -d } else { d };
        self.orbit_sign * 2.0 * d.xyz().dot(v).atan2(d.w)
    }

    /// What a target fixes before ψ is chosen (the screen's forms, for evaluating many ψ, are
    /// apart: [`Spherical7::screens`]). Inlined: returned by value it was copied twice.
    #[inline]
    pub(super) fn setup(&self, chain: &LimbChain, target: &IkTarget, seed: &[f64]) -> Result<Setup, IkFailure> {
        let (t, aim) = match *target {
            // The wrist centre and the last body's rotation straight from the target, without
            // the target's pose in B (two rotations of a point instead of four).
            IkTarget::Pose(p) => (IkTarget::Pose(p), false),
            _ => chain.target_in_body(target),
        };
        let (p_3, p_target, r_last, position_only) = match t {
            IkTarget::Pose(p) => {
                let r_b_last = chain.t_b_base.rotation * p.rotation * self.r_end_last;
                (self.w_3, chain.t_b_base.transform_point(p.transform_point(self.w_end)), Some(r_b_last), false)
            }
            IkTarget::Position(p) | IkTarget::Aim(p) => {
                // The wrist keeps its seed angles: the end point is then rigid on body 3.
                let mut t3_end = Pose::IDENTITY;
                for k in 4..chain.dof() {
                    t3_end = t3_end * chain.origins[k] * Pose::from_rotation(axis_rotation(chain.axes[k], seed[k]));
                }
                let t3_end = t3_end * chain.t_last_end;
                (t3_end.translation, p, None, true)
            }
        };
        let mut p_target = p_target;
        let mut d = (p_target - self.s_b).length();
        let mut shortfall = 0.0;
        let elbows = match self.elbow_angles(p_3, d) {
            Ok(e) => e,
            Err(by) if aim => {
                // Closest reachable point on the line from S towards the target.
                let (c, k, _) = self.elbow_terms(p_3);
                let dd = if by > 0.0 { (c + k).sqrt() * (1.0 - 1e-12) } else { (c - k).max(0.0).sqrt() * (1.0 + 1e-12) + 1e-12 };
                let dir = (p_target - self.s_b).try_normalize().unwrap_or(self.orbit_ref);
                let new_target = self.s_b + dir * dd;
                shortfall = (new_target - p_target).length();
                p_target = new_target;
                d = dd;
                self.elbow_angles(p_3, dd).map_err(|by| IkFailure::OutOfReach { by })?
            }
            Err(by) => return Err(IkFailure::OutOfReach { by }),
        };
        let mut setup = Setup { p_3, p_target, r_last, position_only, elbows, shortfall, frames: [ElbowFrame::NONE; 2] };
        let halves = self.elbow_half_angles(p_3, d, elbows.1);
        for ((f, &theta), (sh, ch)) in setup.frames.iter_mut().zip(elbows.0.iter().take(elbows.1)).zip(halves) {
            // A branch whose elbow angle is outside its range has no solution: no frame.
            let elbow = super::subproblems::angle_in_range(theta, chain.lower[3], chain.upper[3], seed[3], crate::limits::LIMIT_EPS);
            if elbow.is_some() {
                let a = self.elbow_axis * sh;
                let k3 = self.o3.rotation * DQuat::from_xyzw(a.x, a.y, a.z, ch);
                *f = self.elbow_frame_at(k3, elbow, p_3, p_target, 1.0 / d);
            }
        }
        Ok(setup)
    }

    /// The ψ-independent part of the elbow branch at `theta` (`elbow`: that angle mapped into
    /// its range).
    ///
    /// `inv_d` is 1 / |p_target − S|: the elbow angle puts `p_3` at that distance from S, so
    /// both directions are that difference scaled by it (no square roots of their own).
    fn elbow_frame(&self, theta: f64, elbow: Option<f64>, p_3: DVec3, p_target: DVec3, inv_d: f64) -> ElbowFrame {
        self.elbow_frame_at(self.elbow_rotation(theta), elbow, p_3, p_target, inv_d)
    }

    /// [`Spherical7::elbow_frame`] for the elbow rotation `k3`.
    #[inline]
    fn elbow_frame_at(&self, k3: DQuat, elbow: Option<f64>, p_3: DVec3, p_target: DVec3, inv_d: f64) -> ElbowFrame {
        let p_2 = k3 * p_3 + self.o3.translation;
        let (v, r0) = self.orbit_frame_of((p_2 - self.s_2) * inv_d, (p_target - self.s_b) * inv_d);
        ElbowFrame { v, r0, k3, r0k3_inv: (r0 * k3).inverse(), elbow }
    }

    /// The screen's forms of the setup's elbow branches (`None`: a branch without solution),
    /// for evaluating many ψ: they cost about a quarter of one exact evaluation.
    #[inline]
    pub(super) fn screens(&self, chain: &LimbChain, setup: &Setup) -> Screens {
        let mut out = [None, None];
        for (o, f) in out.iter_mut().zip(&setup.frames[..setup.elbows.1]) {
            if f.elbow.is_some() {
                // Filled in place (a returned ScreenForms was copied twice).
                self.screen_forms(chain, f.v, f.r0, f.r0k3_inv, setup.r_last, o.insert(ScreenForms::NEVER));
            }
        }
        out
    }

    /// Per elbow branch, whether the screen rejects ψ there (or the branch has no solution).
    #[inline]
    pub(super) fn screened(&self, screens: &Screens, half: (f64, f64)) -> [bool; 2] {
        let (skip, _) = self.screened_radius(screens, half);
        skip
    }

    /// [`Spherical7::screened`], and when both branches are rejected the radius in ψ within
    /// which they stay so (0 otherwise).
    #[inline]
    pub(super) fn screened_radius(&self, screens: &Screens, half: (f64, f64)) -> ([bool; 2], f64) {
        let (sh, ch) = (self.orbit_sign * half.0, half.1);
        let r = screens.each_ref().map(|f| f.as_ref().map_or(f64::INFINITY, |f| self.reject_radius(f, ch, sh)));
        ([r[0] > 0.0, r[1] > 0.0], if r[0] > 0.0 && r[1] > 0.0 { r[0].min(r[1]) } else { 0.0 })
    }

    /// The screen's forms for one elbow branch (orbit axis `v`, shoulder rotation `r0` at
    /// ψ = 0, `(r0·k3)⁻¹`), `φ = sign·ψ`.
    fn screen_forms(&self, chain: &LimbChain, v: DVec3, r0: DQuat, r0k3_inv: DQuat, r_last: Option<DQuat>, f: &mut ScreenForms) {
        // Each group's rotation as R(v_g, s·φ)·M_g: the shoulder's R(v, φ)·r0; the wrist's
        // (r0·k3)⁻¹·R(v, −φ)·R_last = R(v₁, −φ)·(r0·k3)⁻¹·R_last, v₁ = (r0·k3)⁻¹·v. So every
        // value is u·R(v_g, s·φ)·(M_g·w) for vectors u, w fixed per limb, and with
        // u·R(v, s·φ)·w = (u·v)(v·w) + cos φ·(u·w − (u·v)(v·w)) + sin φ·s·u·(v × w) a form.
        let wrist = r_last.filter(|_| matches!(chain.kind, IkKind::Arm7 | IkKind::Leg7));
        let frames = [Some((v, r0, 1.0)), wrist.map(|r_last| (r0k3_inv * v, r0k3_inv * r_last, -1.0))];
        f.groups[1][0] = [self.mid_range[1].0.max(-1.0).min(self.mid_range[1].1), 0.0, 0.0];
        for (g, frame) in frames.into_iter().enumerate() {
            let Some((vg, m, s)) = frame else { continue };
            let mm = DMat3::from_quat(m);
            let form = |u: DVec3, w: DVec3, vw: f64, vxw: DVec3| {
                let k0 = u.dot(vg) * vw;
                [k0, u.dot(w) - k0, s * u.dot(vxw)]
            };
            let (us, ws) = &self.group_vectors[g];
            let ws = ws.map(|w| mm * w);
            let (vw, vxw) = (ws.map(|w| vg.dot(w)), ws.map(|w| vg.cross(w)));
            // [mid, α x, α y, γ x, γ y] as pairs of (u, w) indices.
            for (out, (i, j)) in f.groups[g].iter_mut().zip([(0, 0), (1, 0), (2, 0), (0, 1), (0, 2)]) {
                *out = form(us[i], ws[j], vw[j], vxw[j]);
            }
            for (i, b) in self.balls.iter().enumerate().take(self.n_balls) {
                if b.group != Some(4 * g) {
                    continue;
                }
                // The ball's rotation (cos(φ/2), s·sin(φ/2)·v_g) ⊗ q: w and p = t·xyz linear
                // in the half angle.
                let (t, q) = (b.twist_axis, m * b.rest_inv);
                let x = q.xyz();
                f.twist[i] = [q.w, -s * vg.dot(x), t.dot(x), s * (q.w * t.dot(vg) + t.dot(vg.cross(x)))];
                // cos(swing) = t·rel·t.
                let w = mm * b.rest_inv_axis;
                f.swing[i] = form(t, w, vg.dot(w), vg.cross(w));
            }
        }
    }

    /// The per-ψ screen of one elbow branch, without trigonometry (`(ch, sh)`: cosine and sine
    /// of φ/2, or both negated: every test is invariant to that): the outer joints (an angle
    /// neither branch can put in range), the middle joints (a value no Euler branch can), each
    /// ball's cone beyond its largest half-axis and its twist. True: some limit is surely
    /// broken; false: the exact test must decide.
    ///
    /// As a radius: 0 when not rejected, else how far in ψ the test that rejects keeps
    /// rejecting at least (its distance to its threshold over a bound of its rate: a form's
    /// amplitude √(f₁² + f₂²)).
    #[inline]
    fn reject_radius(&self, f: &ScreenForms, ch: f64, sh: f64) -> f64 {
        let (cp, sp) = (ch * ch - sh * sh, 2.0 * sh * ch);
        let at = |f: &[f64; 3]| f[0] + f[1] * cp + f[2] * sp;
        let amp = |f: &[f64; 3]| (f[1] * f[1] + f[2] * f[2]).sqrt();
        // The outer joints first, the wrist's last joint first: on FK-made targets of the
        // human arm they reject 44 % of the ψ the search screens (and were tested last).
        // Any test that rejects gives a valid radius.
        for (g, forms) in f.groups.iter().enumerate().rev() {
            for (j, range) in self.outer_ranges[g].iter().enumerate().rev() {
                if let Some(r) = range {
                    let (fx, fy) = (&forms[1 + 2 * j], &forms[2 + 2 * j]);
                    let m = r.exclusion(at(fx), at(fy));
                    if m > 0.0 {
                        // m is |y'|·cos h − |x'|·sin h of the direction turned to the range's
                        // middle: its rate is at most |(x, y)'| (Cauchy–Schwarz), at most the
                        // forms' amplitudes combined.
                        return m / (fx[1] * fx[1] + fx[2] * fx[2] + fy[1] * fy[1] + fy[2] * fy[2]).sqrt();
                    }
                }
            }
        }
        for (g, forms) in f.groups.iter().enumerate() {
            let val = at(&forms[0]);
            let (lo, hi) = self.mid_range[g];
            let depth = (lo - SCREEN_SLACK - val).max(val - hi - SCREEN_SLACK);
            if depth > 0.0 {
                return depth / amp(&forms[0]);
            }
        }
        for ((b, swing), twist) in self.balls.iter().zip(&f.swing).zip(&f.twist).take(self.n_balls) {
            let depth = b.cos_out - SCREEN_SLACK - at(swing);
            if depth > 0.0 {
                return depth / amp(swing);
            }
            // With the rotation's w ≥ 0, twist = 2·atan2(p, w): in range iff
            // w·tan(lo/2) ≤ p ≤ w·tan(hi/2). In the half angle, w and p − w·T are forms whose
            // signs hold the rejection: radius twice the nearer one's.
            let (w, p) = (twist[0] * ch + twist[1] * sh, twist[2] * ch + twist[3] * sh);
            let (wn, pn) = if w < 0.0 { (-w, -p) } else { (w, p) };
            for (k, &t) in b.twist_tan.iter().enumerate() {
                if (k == 0 && pn < wn * t) || (k == 1 && pn > wn * t) {
                    let hw = (twist[0] * twist[0] + twist[1] * twist[1]).sqrt();
                    let (h0, h1) = (twist[2] - t * twist[0], twist[3] - t * twist[1]);
                    return 2.0 * (w.abs() / hw).min((p - t * w).abs() / (h0 * h0 + h1 * h1).sqrt());
                }
            }
        }
        0.0
    }

    /// Per elbow branch, whether the screen rejects ψ there (or the branch has no solution),
    /// and the limit it finds broken: [`Spherical7::screened`] with its reasons, one screen.
    #[inline]
    pub(super) fn screen_verdicts(&self, screens: &Screens, half: (f64, f64)) -> ([bool; 2], [Option<Broken>; 2]) {
        let (mut skip, mut reasons) = ([true; 2], [None; 2]);
        for ((k, r), f) in skip.iter_mut().zip(&mut reasons).zip(screens) {
            if let Some(f) = f {
                *r = self.screen_reason(f, half);
                *k = r.is_some();
            }
        }
        (skip, reasons)
    }

    /// Which limit [`Spherical7::reject_radius`] finds broken at ψ on this branch (the first test that
    /// rejects, as the exact limit it implies broken); `None`: not rejected.
    /// `half`: the sine and cosine of ψ/2.
    pub(super) fn screen_reason(&self, f: &ScreenForms, half: (f64, f64)) -> Option<Broken> {
        let (sh, ch) = (self.orbit_sign * half.0, half.1);
        let (cp, sp) = (ch * ch - sh * sh, 2.0 * sh * ch);
        let at = |f: &[f64; 3]| f[0] + f[1] * cp + f[2] * sp;
        // In reject_radius' order: the outer joints first.
        for (g, forms) in f.groups.iter().enumerate().rev() {
            for (j, range) in self.outer_ranges[g].iter().enumerate().rev() {
                if let Some(r) = range {
                    if r.excludes(at(&forms[1 + 2 * j]), at(&forms[2 + 2 * j])) {
                        return Some(Broken::Hinges { group: g, joints: [j == 0, false, j == 1] });
                    }
                }
            }
        }
        for (g, forms) in f.groups.iter().enumerate() {
            let val = at(&forms[0]);
            let (lo, hi) = self.mid_range[g];
            if val < lo - SCREEN_SLACK || val > hi + SCREEN_SLACK {
                return Some(Broken::Hinges { group: g, joints: [false, true, false] });
            }
        }
        for (i, ((b, swing), tw)) in self.balls.iter().zip(&f.swing).zip(&f.twist).take(self.n_balls).enumerate() {
            if at(swing) < b.cos_out - SCREEN_SLACK {
                return Some(Broken::Circle(i));
            }
            let (w, p) = (tw[0] * ch + tw[1] * sh, tw[2] * ch + tw[3] * sh);
            let (w, p) = if w < 0.0 { (-w, -p) } else { (w, p) };
            if p < w * b.twist_tan[0] || p > w * b.twist_tan[1] {
                return Some(Broken::Twist(i));
            }
        }
        None
    }

    /// The valid solution at orbit angle ψ nearest the seed, or why there is none. The
    /// shoulder (hip) and wrist (ankle) groups are independent once ψ and the elbow are
    /// fixed: their rotations, and so their ball limits, are the same for every Euler branch;
    /// so each group's branch is chosen on its own, and ball limits are checked once per
    /// elbow branch from the rotations at hand (no trigonometry).
    ///
    /// `wrist_first`: `None` tests the shoulder group first; `Some(flag)` tests first the group
    /// that rejected the last elbow branch (a search's neighbouring ψ tend to fail alike) and
    /// updates the flag. Only which failure is reported first depends on the order.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn best_at(
        &self,
        chain: &LimbChain,
        h: &Humanoid,
        setup: &Setup,
        psi: f64,
        seed: &[f64],
        q: &mut [f64],
        mut wrist_first: Option<&mut bool>,
        skip: [bool; 2],
        screens: Option<(&Screens, (f64, f64))>,
        mut why: Option<&mut [Why; 2]>,
    ) -> Result<[f64; 7], IkFailure> {
        if let Some((scr, half)) = screens.filter(|_| self.forms_decide && setup.r_last.is_some()) {
            return self.best_from_forms(chain, h, setup, scr, half, seed, skip, why).ok_or(IkFailure::NoFeasibleOrbit);
        }
        let n = chain.dof();
        let mut note = |ei: usize, w: Why| {
            if let Some(why) = why.as_deref_mut() {
                why[ei] = w;
            }
        };
        let balls = &h.limb(chain.limb).balls;
        let (elbows, ne) = setup.elbows;
        let mut best: Option<([f64; 7], f64)> = None;
        let mut failure: Option<IkFailure> = None;
        let fail = |f: IkFailure, failure: &mut Option<IkFailure>| {
            if failure.is_none() {
                *failure = Some(f);
            }
        };
        let dist = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>();
        // (sin, cos) of φ/2, φ = sign·ψ: the caller's with the forms (the same ψ, or up to a
        // common sign, which changes no rotation).
        let half = match screens {
            Some((_, (s, c))) => (self.orbit_sign * s, c),
            None => (0.5 * self.orbit_sign * psi).sin_cos(),
        };
        let screens = screens.map(|(s, _)| s);
        'elbow: for (ei, &theta) in elbows.iter().enumerate().take(ne) {
            let fr = &setup.frames[ei];
            if skip[ei] && fr.elbow.is_some() {
                fail(IkFailure::NoFeasibleOrbit, &mut failure);
                continue; // the screen found a limit broken
            }
            let mut vals = [0.0; 7];
            // The elbow hinge (mapped into its range once per target).
            match fr.elbow {
                Some(e) => vals[3] = e,
                None => {
                    if failure.is_none() {
                        vals[3] = theta;
                        failure = chain.fit_hinges_range(&mut vals, seed, 3..4).err().map(IkFailure::Limit);
                    }
                    continue;
                }
            }
            // Only the turn about v depends on ψ.
            let (sh, ch) = half;
            let turn = DQuat::from_xyzw(fr.v.x * sh, fr.v.y * sh, fr.v.z * sh, ch);
            let r_b2 = || turn * fr.r0;
            let r_3last = setup.r_last.map(|r_last| move || fr.r0k3_inv * (turn.conjugate() * r_last));
            // With the screen's forms at hand (a search, the intervals), the values the
            // decompositions and ball tests need are forms evaluated at ψ: no rotation is built
            // unless a test is too close to call.
            let forms = screens.and_then(|s| s[ei].as_ref());
            let (cp, sp) = (ch * ch - sh * sh, 2.0 * sh * ch);
            let at = |f: &[f64; 3]| f[0] + f[1] * cp + f[2] * sp;
            // Ball limits of the two groups, from their rotations.
            let mut other_balls = false;
            for (bi, ball) in balls.iter().enumerate() {
                let shoulder_ball = match chain.joints.iter().position(|&j| j == ball.joints[0]) {
                    Some(0) => true,
                    Some(4) if r_3last.is_some() => false,
                    _ => {
                        other_balls = true;
                        continue;
                    }
                };
                if forms.filter(|_| self.n_balls == balls.len()).is_some_and(|f| ball_surely_within(ball, &f.twist[bi], ch, sh)) {
                    continue;
                }
                let rel = if shoulder_ball { r_b2() } else { r_3last.unwrap()() } * ball.rest.inverse();
                if let Err(e) = crate::limits::check_ball_rotation(ball, rel) {
                    note(ei, Why::Ball(bi, matches!(e, crate::limits::LimitViolation::Twist { .. })));
                    fail(IkFailure::Limit(e), &mut failure);
                    continue 'elbow;
                }
            }
            // Which of a group's joints (offset `off`) a violation names; singular groups
            // (one Euler branch) are noted as such.
            let broken = |e: &crate::limits::LimitViolation, off: usize, mask: &mut [bool; 3]| {
                if let crate::limits::LimitViolation::Hinge { joint, .. } = e {
                    if let Some(k) = chain.joints[off..off + 3].iter().position(|j| j == joint) {
                        mask[k] = true;
                    }
                }
            };
            // The wrist group (full pose targets): its in-range branch nearest the seed.
            let wrist_sols = |r: &dyn Fn() -> DQuat| match (forms, self.wrist.second_branch_beta) {
                (Some(f), Some(s)) => self.wrist.solve_perpendicular(f.groups[1].each_ref().map(at), s, || self.wrist.pre.inverse() * r() * self.wrist.post.inverse(), seed[4]),
                _ => self.wrist.solve(r(), seed[4]),
            };
            let wrist_group = |(wr, nw): ([[f64; 3]; 2], usize), failure: &mut Option<IkFailure>, mask: &mut [bool; 3]| -> Option<([f64; 3], f64)> {
                let mut wrist: Option<([f64; 3], f64)> = None;
                let mut c = [0.0; 7];
                for w in wr.iter().take(nw) {
                    c[4..7].copy_from_slice(w);
                    match chain.fit_hinges_range(&mut c, seed, 4..7) {
                        Ok(()) => {
                            let d = dist(&c[4..7], &seed[4..7]);
                            if wrist.is_none_or(|(_, bd)| d < bd) {
                                wrist = Some(([c[4], c[5], c[6]], d));
                            }
                        }
                        Err(e) => {
                            broken(&e, 4, mask);
                            fail(IkFailure::Limit(e), failure)
                        }
                    }
                }
                if nw != 2 {
                    *mask = [true; 3];
                }
                wrist
            };
            let group_why = |g: usize, mask: [bool; 3]| if mask == [true; 3] { Why::Unsure } else { Why::Hinges(g, mask) };
            let mut wrist_done: Option<([f64; 3], f64)> = None;
            if let (Some(true), Some(r)) = (wrist_first.as_deref(), &r_3last) {
                let mut mask = [false; 3];
                match wrist_group(wrist_sols(r), &mut failure, &mut mask) {
                    Some(w) => wrist_done = Some(w),
                    None => {
                        note(ei, group_why(1, mask));
                        continue;
                    }
                }
            }
            // Shoulder branch: the in-range one nearest the seed.
            let (sh, ns) = match (forms, self.shoulder.second_branch_beta) {
                (Some(f), Some(s)) => self.shoulder.solve_perpendicular(f.groups[0].each_ref().map(at), s, || self.shoulder.pre.inverse() * r_b2() * self.shoulder.post.inverse(), seed[0]),
                _ => self.shoulder.solve(r_b2(), seed[0]),
            };
            let mut shoulder: Option<([f64; 3], f64)> = None;
            let mut mask = [false; 3];
            for s in sh.iter().take(ns) {
                let mut c = vals;
                c[..3].copy_from_slice(s);
                match chain.fit_hinges_range(&mut c, seed, 0..3) {
                    Ok(()) => {
                        let d = dist(&c[..3], &seed[..3]);
                        if shoulder.is_none_or(|(_, bd)| d < bd) {
                            shoulder = Some(([c[0], c[1], c[2]], d));
                        }
                    }
                    Err(e) => {
                        broken(&e, 0, &mut mask);
                        fail(IkFailure::Limit(e), &mut failure)
                    }
                }
            }
            let Some((sh_best, d_sh)) = shoulder else {
                note(ei, group_why(0, if ns == 2 { mask } else { [true; 3] }));
                if let Some(f) = wrist_first.as_deref_mut() {
                    *f = false;
                }
                continue;
            };
            vals[..3].copy_from_slice(&sh_best);
            // Wrist branch (or the seed's wrist for position targets).
            let d_wr = match &r_3last {
                None => {
                    vals[4..n].copy_from_slice(&seed[4..n]);
                    0.0
                }
                Some(r) => {
                    let mut mask = [false; 3];
                    let found = match wrist_done {
                        Some(w) => Some(w),
                        None => wrist_group(wrist_sols(r), &mut failure, &mut mask),
                    };
                    let Some((w, d)) = found else {
                        note(ei, group_why(1, mask));
                        if let Some(f) = wrist_first.as_deref_mut() {
                            *f = true;
                        }
                        continue;
                    };
                    vals[4..7].copy_from_slice(&w);
                    d
                }
            };
            if other_balls || (r_3last.is_none() && balls.iter().any(|b| chain.joints.iter().position(|&j| j == b.joints[0]) == Some(4))) {
                if let Err(e) = chain.check_balls(h, &vals[..n], q) {
                    note(ei, Why::Unsure);
                    for (k, &j) in chain.joints.iter().enumerate() {
                        q[crate::model::ROOT_NQ + j] = seed[k];
                    }
                    fail(IkFailure::Limit(e), &mut failure);
                    continue;
                }
                for (k, &j) in chain.joints.iter().enumerate() {
                    q[crate::model::ROOT_NQ + j] = seed[k];
                }
            }
            note(ei, Why::Feasible);
            let cost = d_sh + d_wr + (vals[3] - seed[3]).powi(2);
            if best.is_none_or(|(_, c)| cost < c) {
                best = Some((vals, cost));
            }
        }
        match best {
            Some((v, _)) => Ok(v),
            None => Err(failure.unwrap_or(IkFailure::NoFeasibleOrbit)),
        }
    }

    /// [`Spherical7::best_at`] where the screen's forms give every value it needs
    /// ([`Spherical7::forms_decide`] and a full-pose target): the same answer and the same
    /// `why`, without its failure bookkeeping (a search maps every limit failure to "no
    /// feasible orbit" anyway) or any rotation built, unless a ball is too close to call.
    /// `None`: no elbow branch is feasible at ψ.
    #[allow(clippy::too_many_arguments)]
    fn best_from_forms(&self, chain: &LimbChain, h: &Humanoid, setup: &Setup, screens: &Screens, half: (f64, f64), seed: &[f64], skip: [bool; 2], mut why: Option<&mut [Why; 2]>) -> Option<[f64; 7]> {
        let balls = &h.limb(chain.limb).balls;
        let r_last = setup.r_last?;
        let (sh, ch) = (self.orbit_sign * half.0, half.1);
        let (cp, sp) = (ch * ch - sh * sh, 2.0 * sh * ch);
        let at = |x: &[f64; 3]| x[0] + x[1] * cp + x[2] * sp;
        let mut best: Option<([f64; 7], f64)> = None;
        'elbow: for ei in 0..setup.elbows.1 {
            let fr = &setup.frames[ei];
            let (Some(e), Some(f)) = (fr.elbow, screens[ei].as_ref()) else { continue };
            if skip[ei] {
                continue;
            }
            let mut note = |w: Why| {
                if let Some(why) = why.as_deref_mut() {
                    why[ei] = w;
                }
            };
            let turn = DQuat::from_xyzw(fr.v.x * sh, fr.v.y * sh, fr.v.z * sh, ch);
            let r_b2 = || turn * fr.r0;
            let r_3last = || fr.r0k3_inv * (turn.conjugate() * r_last);
            for (i, ball) in balls.iter().enumerate() {
                // The exact test on the rotation only where the forms' cannot tell.
                if ball_surely_within(ball, &f.twist[i], ch, sh) {
                    continue;
                }
                let rel = if self.balls[i].group == Some(0) { r_b2() } else { r_3last() } * ball.rest.inverse();
                if let Err(e) = crate::limits::check_ball_rotation(ball, rel) {
                    note(Why::Ball(i, matches!(e, crate::limits::LimitViolation::Twist { .. })));
                    continue 'elbow;
                }
            }
            let mut vals = [0.0; 7];
            vals[3] = e;
            let mut cost = (e - seed[3]) * (e - seed[3]);
            for g in 0..2 {
                let t = if g == 0 { &self.shoulder } else { &self.wrist };
                let Some(second) = t.second_branch_beta else { return None };
                let rot = || t.pre.inverse() * if g == 0 { r_b2() } else { r_3last() } * t.post.inverse();
                let (sols, n) = t.solve_perpendicular(f.groups[g].each_ref().map(at), second, rot, seed[4 * g]);
                // The group's in-range branch nearest the seed; else which joints broke.
                let off = 4 * g;
                let mut group: Option<([f64; 3], f64)> = None;
                let mut mask = [false; 3];
                'branch: for sol in &sols[..n] {
                    let mut c = [0.0; 3];
                    for k in 0..3 {
                        let j = off + k;
                        match super::subproblems::angle_in_range(sol[k], chain.lower[j], chain.upper[j], seed[j], crate::limits::LIMIT_EPS) {
                            Some(v) => c[k] = v,
                            None => {
                                mask[k] = true;
                                continue 'branch;
                            }
                        }
                    }
                    let d = (c[0] - seed[off]).powi(2) + (c[1] - seed[off + 1]).powi(2) + (c[2] - seed[off + 2]).powi(2);
                    if group.is_none_or(|(_, bd)| d < bd) {
                        group = Some((c, d));
                    }
                }
                let Some((c, d)) = group else {
                    note(if n != 2 || mask == [true; 3] { Why::Unsure } else { Why::Hinges(g, mask) });
                    continue 'elbow;
                };
                vals[off..off + 3].copy_from_slice(&c);
                cost += d;
            }
            note(Why::Feasible);
            if best.is_none_or(|(_, c)| cost < c) {
                best = Some((vals, cost));
            }
        }
        best.map(|(v, _)| v)
    }

    /// The valid solution at orbit angle ψ nearest the seed, written to q.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn solve_at(
        &self,
        chain: &LimbChain,
        h: &Humanoid,
        setup: &Setup,
        psi: f64,
        seed: &[f64],
        q: &mut [f64],
        accept: &mut dyn FnMut(&[f64]) -> bool,
        wrist_first: Option<&mut bool>,
        skip: [bool; 2],
        screens: Option<(&Screens, (f64, f64))>,
    ) -> IkResult {
        match self.best_at(chain, h, setup, psi, seed, q, wrist_first, skip, screens, None) {
            Ok(vals) => self.commit(chain, setup, psi, &vals, seed, q, accept),
            Err(f) => Err(f),
        }
    }

    /// Writes a valid solution at ψ into q, unless `accept` vetoes it (then q keeps the seed).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn commit(&self, chain: &LimbChain, setup: &Setup, psi: f64, vals: &[f64; 7], seed: &[f64], q: &mut [f64], accept: &mut dyn FnMut(&[f64]) -> bool) -> IkResult {
        for (k, &j) in chain.joints.iter().enumerate() {
            q[crate::model::ROOT_NQ + j] = vals[k];
        }
        if !accept(q) {
            for (k, &j) in chain.joints.iter().enumerate() {
                q[crate::model::ROOT_NQ + j] = seed[k];
            }
            return Err(IkFailure::Unsupported("rejected by the acceptance test"));
        }
        Ok(IkSolution { psi: Some(psi), shortfall: setup.shortfall, iterations: 0 })
    }

    /// The setup's elbow frames, with those it leaves out (an elbow outside its range)
    /// computed: for [`Spherical7::candidates_at`], which offers every raw candidate.
    pub(super) fn complete_frames(&self, setup: &Setup) -> [ElbowFrame; 2] {
        let mut frames = setup.frames;
        let (elbows, ne) = setup.elbows;
        let inv_d = 1.0 / (setup.p_target - self.s_b).length();
        for (f, &theta) in frames.iter_mut().zip(&elbows[..ne]) {
            if f.elbow.is_none() {
                *f = self.elbow_frame(theta, None, setup.p_3, setup.p_target, inv_d);
            }
        }
        frames
    }

    /// Calls `f` with each raw candidate (angles not yet mapped into ranges) at orbit angle ψ,
    /// on every elbow branch (`frames` from [`Spherical7::complete_frames`]).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn candidates_at(&self, chain: &LimbChain, setup: &Setup, frames: &[ElbowFrame; 2], psi: f64, seed: &[f64], f: &mut dyn FnMut(&[f64; 7])) {
        let (elbows, ne) = setup.elbows;
        for (fr, &theta) in frames.iter().zip(elbows.iter()).take(ne) {
            let turn = axis_rotation(fr.v, self.orbit_sign * psi);
            let r_b2 = turn * fr.r0;
            let (sh, ns) = self.shoulder.solve(r_b2, seed[0]);
            for s in sh.iter().take(ns) {
                let mut vals = [0.0; 7];
                vals[..3].copy_from_slice(s);
                vals[3] = theta;
                match setup.r_last {
                    None => {
                        vals[4..chain.dof()].copy_from_slice(&seed[4..chain.dof()]);
                        f(&vals);
                    }
                    Some(r_last) => {
                        let r_3last = fr.r0k3_inv * (turn.conjugate() * r_last);
                        let (wr, nw) = self.wrist.solve(r_3last, seed[4]);
                        for w in wr.iter().take(nw) {
                            vals[4..7].copy_from_slice(w);
                            f(&vals);
                        }
                    }
                }
            }
        }
    }

    /// 6-DOF leg: hip 3, knee, ankle 2. The hip position in the foot's frame fixes knee and
    /// ankle (law of cosines, then two axes); the hip rotation is what is left.
    pub fn solve6(&self, chain: &LimbChain, h: &Humanoid, target: &IkTarget, q: &mut [f64], accept: &mut dyn FnMut(&[f64]) -> bool) -> IkResult {
        let mut seed = [0.0; 7];
        chain.read(q, &mut seed[..6]);
        let (t, _) = chain.target_in_body(target);
        let p = match t {
            IkTarget::Pose(p) => p,
            _ => return Err(IkFailure::Unsupported("a 6-DOF leg takes a full sole pose")),
        };
        let t_b_last = p * chain.t_last_end.inverse();
        let d = (t_b_last.transform_point(self.w_last) - self.s_b).length();
        let (elbows, ne) = self.elbow_angles(self.w_3, d).map_err(|by| IkFailure::OutOfReach { by })?;
        // In the last body's frame, S must be at s_last = T_B_last⁻¹·S. Walking back from the
        // last body: s_last = R(a5,−q5)·O5⁻¹·R(a4,−q4)·O4⁻¹·(s in body 3 coordinates).
        let s_last = t_b_last.inverse().transform_point(self.s_b);
        let (o4, o5) = (chain.origins[4], chain.origins[5]);
        let (a4, a5) = (chain.axes[4], chain.axes[5]);
        let mut best = Best::<7>::new();
        for &theta in elbows.iter().take(ne) {
            // S in body 3: the elbow rotation applied to S's position in the elbow joint frame.
            let s_3 = axis_rotation(self.elbow_axis, theta).inverse() * self.s_j3;
            // Ankle centre W is on both ankle axes: work about it. In J4 coordinates, the
            // rotation R(a4,q4)·O5·R(a5,q5) maps s_last − w_last onto O4⁻¹(s_3 − w_3).
            let lhs = o4.inverse().transform_point(s_3) - o4.inverse().transform_point(self.w_3);
            let rhs = s_last - self.w_last;
            // R(a4,q4)·O5r·R(a5,q5)·rhs = lhs  ⇔  R(a4,q4)·R(O5r·a5,q5)·(O5r·rhs) = lhs
            let b5 = o5.rotation * a5;
            let (sols, ns) = two_axis(a4, b5, o5.rotation * rhs, lhs);
            for &(q4, q5) in sols.iter().take(ns) {
                // Hip: R_B_2 = R_B_last·(R_2_last)⁻¹, R_2_last = O3·R(a3,θ)·O4·R(a4,q4)·O5·R(a5,q5)
                let r_2last = self.elbow_rotation(theta) * o4.rotation * axis_rotation(a4, q4) * o5.rotation * axis_rotation(a5, q5);
                let r_b2 = t_b_last.rotation * r_2last.inverse();
                let (hip, nh) = self.shoulder.solve(r_b2, seed[0]);
                for hsol in hip.iter().take(nh) {
                    let mut vals = [hsol[0], hsol[1], hsol[2], theta, q4, q5, 0.0];
                    if let Err(e) = chain.fit_hinges(&mut vals[..6], &seed[..6]) {
                        best.fail(IkFailure::Limit(e));
                        continue;
                    }
                    if let Err(e) = chain.check_balls(h, &vals[..6], q) {
                        best.fail(IkFailure::Limit(e));
                        continue;
                    }
                    best.offer(&vals, &seed);
                }
            }
        }
        finish_with_accept(best, chain, q, &seed, None, 0.0, accept)
    }
}

/// A limit that an elbow branch breaks at some ψ.
#[derive(Debug, Clone, Copy)]
pub(super) enum Broken {
    /// No Euler branch of the group (0 shoulder, 1 wrist) has its joints in range; `joints`:
    /// those out of range on some branch.
    Hinges { group: usize, joints: [bool; 3] },
    /// The twist of the limb's ball `i`.
    Twist(usize),
    /// The swing of ball `i`, beyond its cone's circumscribed circle.
    Circle(usize),
}

/// What [`Spherical7::best_at`] found on one elbow branch at a ψ (for the orbit march).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Why {
    /// Not tested (skipped, or no solution on the branch at any ψ).
    Untested,
    Feasible,
    /// Ball `i` broken: its twist (true) or its swing.
    Ball(usize, bool),
    /// No Euler branch of the group (0 shoulder, 1 wrist) in range; the joints out of range
    /// on some branch.
    Hinges(usize, [bool; 3]),
    /// Broken in a way the march cannot follow (a singular group, a ball elsewhere).
    Unsure,
}

/// What a 7-DOF target fixes before ψ is chosen.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Setup {
    /// The point on body 3 that must reach `p_target`: the wrist centre, or for position-only
    /// targets the end point with the wrist at its seed angles.
    pub p_3: DVec3,
    pub p_target: DVec3,
    /// Target rotation of the last body in B (full pose targets).
    pub r_last: Option<DQuat>,
    #[allow(dead_code)]
    pub position_only: bool,
    pub elbows: ([f64; 2], usize),
    pub shortfall: f64,
    /// Per elbow branch, what does not depend on ψ (computed once per target).
    pub frames: [ElbowFrame; 2],
}

/// The ψ-independent part of one elbow branch: the orbit axis `v`, the shoulder rotation at
/// ψ = 0 (`r0`), the elbow's rotation `k3 = O3·R(axis, θ)` and `(r0·k3)⁻¹`; the elbow angle
/// mapped into its range (nearest the seed), `None` when outside it (then the branch has no
/// solution and the setup leaves the rest unset, [`ElbowFrame::NONE`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ElbowFrame {
    pub v: DVec3,
    pub r0: DQuat,
    pub k3: DQuat,
    pub r0k3_inv: DQuat,
    pub elbow: Option<f64>,
}

impl ElbowFrame {
    const NONE: ElbowFrame = ElbowFrame { v: DVec3::ZERO, r0: DQuat::IDENTITY, k3: DQuat::IDENTITY, r0k3_inv: DQuat::IDENTITY, elbow: None };
}

/// Values the screen tests, each as `f0 + f1·cos φ + f2·sin φ` (φ = sign·ψ) or, for the
/// twists, linear in (cos φ/2, sin φ/2). What the target does not fix (the wrist of a
/// position target) is left as values that never reject.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ScreenForms {
    /// Per group (shoulder, wrist): the middle joint's `a·N·c`, then the (x, y) whose
    /// direction is the first joint's angle modulo π, then the last joint's.
    pub groups: [[[f64; 3]; 5]; 2],
    /// Per ball: the cosine of its swing, `t·rel·t`.
    pub swing: [[f64; 3]; 4],
    /// Per ball: its rotation's w and twist-axis component p as `[w_c, w_s, p_c, p_s]`.
    pub twist: [[f64; 4]; 4],
}

impl ScreenForms {
    const NEVER: ScreenForms = ScreenForms { groups: [[[0.0; 3]; 5]; 2], swing: [[1.0, 0.0, 0.0]; 4], twist: [[0.0; 4]; 4] };
}

/// check_ball_rotation's own sufficient test (twist in range, swing inside the cone's
/// inscribed circle) on a ball's twist form at the half angle (`ch`, `sh`: cos and sin of
/// φ/2), with a margin far above the forms' round-off. False: the exact test decides.
#[inline]
fn ball_surely_within(ball: &crate::model::BallLimit, tw: &[f64; 4], ch: f64, sh: f64) -> bool {
    const M: f64 = 1e-12;
    let (w, p) = (tw[0] * ch + tw[1] * sh, tw[2] * ch + tw[3] * sh);
    let (w, p) = if w < 0.0 { (-w, -p) } else { (w, p) };
    let ci = ball.swing_inner_cos_half;
    w * w + p * p >= ci * ci + M && w * ball.twist_tan_half[0] + M <= p && p <= w * ball.twist_tan_half[1] - M
}

/// The screen's forms per elbow branch of a setup (`None`: no solution on that branch).
pub(crate) type Screens = [Option<ScreenForms>; 2];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::LimbName;
    use rand::{Rng, SeedableRng};

    /// The screen rejects no ψ that the exact test accepts (and rejects most of those it
    /// rejects): on FK-made targets of both human arms and legs, over a grid of ψ.
    #[test]
    fn screen_never_rejects_a_feasible_orbit_angle() {
        let h = Humanoid::builtin("human").unwrap();
        let ik = crate::ik::BodyIk::new(&h).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (mut feasible, mut infeasible, mut screened) = (0, 0, 0);
        for limb in LimbName::ALL {
            let chain = ik.chain(limb);
            let s7 = chain.spherical.as_ref().unwrap();
            for _ in 0..300 {
                let (_, target) = crate::ik::fk_pose_case(&h, limb, |jt| rng.random_range(jt.lower..=jt.upper));
                let mut seed = [0.0; 7];
                chain.read(&h.standing, &mut seed);
                let mut q = h.standing.clone();
                let setup = s7.setup(chain, &target, &seed).unwrap();
                let screens = s7.screens(chain, &setup);
                for i in 0..200 {
                    let psi = -std::f64::consts::PI + i as f64 * 0.0314;
                    let exact = s7.best_at(chain, &h, &setup, psi, &seed, &mut q, None, [false; 2], None, None);
                    let ok = exact.is_ok();
                    // From the screen's forms: the same answer.
                    let formed = s7.best_at(chain, &h, &setup, psi, &seed, &mut q, None, [false; 2], Some((&screens, (0.5 * psi).sin_cos())), None);
                    match (&exact, &formed) {
                        (Ok(a), Ok(b)) => assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9), "{limb:?}: ψ = {psi}: {a:?} vs {b:?}"),
                        (Err(_), Err(_)) => {}
                        _ => panic!("{limb:?}: ψ = {psi}: {exact:?} vs {formed:?} from the forms"),
                    }
                    let (skip, radius) = s7.screened_radius(&screens, (0.5 * psi).sin_cos());
                    let passed = skip != [true; 2];
                    assert!(passed || !ok, "{limb:?}: the screen rejected the feasible ψ = {psi}");
                    // Nothing within the radius it gives is feasible either.
                    for f in [-0.999, -0.5, 0.5, 0.999] {
                        let x = psi + f * radius.min(std::f64::consts::PI);
                        assert!(passed || s7.best_at(chain, &h, &setup, x, &seed, &mut q, None, [false; 2], None, None).is_err(), "{limb:?}: ψ = {x} within {radius} of the rejected {psi} is feasible");
                    }
                    if ok {
                        feasible += 1;
                    } else {
                        infeasible += 1;
                        screened += !passed as usize;
                    }
                }
            }
        }
        assert!(feasible > 10_000 && screened * 2 > infeasible, "{feasible} feasible, {screened} of {infeasible} screened");
    }
}
