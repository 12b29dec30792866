//! Numerical IK for limbs without a closed form (e.g. Talos's offset shoulder, Unitree G1):
//! Levenberg–Marquardt damped least squares on the limb chain, joint values clamped into
//! their ranges every step, seeded from the current pose, with bounded iterations and a few
//! deterministic restarts. No allocation: fixed-size arrays (limbs of at most `MAX_DOF`).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::chain::LimbChain;
use super::{IkFailure, IkResult, IkSolution, IkTarget};
use crate::math::{DVec3, Pose};
use crate::model::{Humanoid, ROOT_NQ};

pub const MAX_DOF: usize = 12;
const MAX_ITERATIONS: usize = 100;
/// Restarts after the seeded attempt, from points drawn uniformly in the joint ranges by a
/// fixed-seed generator (the same target always gets the same answer).
const RESTARTS: usize = 12;
/// Largest change of one joint per iteration, radians.
const MAX_STEP: f64 = 0.4;
/// Converged when the position error is below this (m) and the rotation error too (rad).
pub const TOLERANCE: f64 = 1e-10;

fn error(chain: &LimbChain, vals: &[f64], target: &IkTarget, poses: &mut [Pose]) -> ([f64; 6], usize, f64) {
    chain.body_poses(vals, poses);
    let end = poses[chain.dof() - 1] * chain.t_last_end;
    let mut e = [0.0; 6];
    match target {
        IkTarget::Pose(t) => {
            let dp = t.translation - end.translation;
            let dr = (t.rotation * end.rotation.inverse()).normalize();
            let dr = if dr.w < 0.0 { -dr } else { dr };
            // Rotation vector by atan2: acos(w) loses all precision for small angles.
            let v = dr.xyz();
            let sv = v.length();
            let w = if sv > 1e-300 { v * (2.0 * sv.atan2(dr.w) / sv) } else { DVec3::ZERO };
            e = [dp.x, dp.y, dp.z, w.x, w.y, w.z];
            let n = (dp.length_squared() + w.length_squared()).sqrt();
            (e, 6, n)
        }
        IkTarget::Position(p) | IkTarget::Aim(p) => {
            let dp = *p - end.translation;
            e[..3].copy_from_slice(&dp.to_array());
            (e, 3, dp.length())
        }
    }
}

/// Solves `m·x = b` for a symmetric positive definite `m` (m×m, m ≤ 6) by Cholesky.
fn solve_spd(m: &mut [[f64; 6]; 6], b: &mut [f64; 6], n: usize) -> bool {
    for j in 0..n {
        let mut d = m[j][j];
        for k in 0..j {
            d -= m[j][k] * m[j][k];
        }
        if !(d > 0.0) {
            return false;
        }
        let d = d.sqrt();
        m[j][j] = d;
        for i in j + 1..n {
            let mut s = m[i][j];
            for k in 0..j {
                s -= m[i][k] * m[j][k];
            }
            m[i][j] = s / d;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= m[i][k] * b[k];
        }
        b[i] = s / m[i][i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= m[k][i] * b[k];
        }
        b[i] = s / m[i][i];
    }
    true
}

pub fn solve(chain: &LimbChain, h: &Humanoid, target: &IkTarget, q: &mut [f64], accept: &mut dyn FnMut(&[f64]) -> bool) -> IkResult {
    let n = chain.dof();
    if n > MAX_DOF {
        return Err(IkFailure::Unsupported("numeric IK takes limbs of at most 12 joints"));
    }
    let (t, _) = chain.target_in_body(target);
    let mut seed = [0.0; MAX_DOF];
    chain.read(q, &mut seed[..n]);
    let mut poses = [Pose::IDENTITY; MAX_DOF];
    let mut total_iterations = 0;
    let mut best_err = f64::INFINITY;
    let mut last_limit = None;
    let mut rng = ChaCha8Rng::seed_from_u64(0x6d73_6b6c);
    for restart in 0..=RESTARTS {
        let mut vals = [0.0; MAX_DOF];
        for k in 0..n {
            let (lo, hi) = (chain.lower[k].max(-std::f64::consts::PI), chain.upper[k].min(std::f64::consts::PI));
            vals[k] = if restart == 0 { seed[k] } else { rng.random_range(lo..=hi) }.clamp(chain.lower[k], chain.upper[k]);
        }
        let mut lambda = 1e-3;
        let (mut e, m, mut err) = error(chain, &vals[..n], &t, &mut poses[..n]);
        for _ in 0..MAX_ITERATIONS {
            total_iterations += 1;
            if err < TOLERANCE {
                break;
            }
            // Jacobian in B about the end point.
            let p_end = (poses[n - 1] * chain.t_last_end).translation;
            let mut jac = [[0.0; 6]; MAX_DOF];
            for k in 0..n {
                let axis: DVec3 = poses[k].rotation * chain.axes[k];
                let v = axis.cross(p_end - poses[k].translation);
                jac[k] = [v.x, v.y, v.z, axis.x, axis.y, axis.z];
            }
            // (J Jᵀ + λ I) y = e ;  Δ = Jᵀ y. Joints resting on a limit that the step would push
            // further out are frozen (their column dropped) and the step solved again, so the
            // other joints do the work instead of stalling against the clamp.
            let mut frozen = [false; MAX_DOF];
            let mut delta = [0.0; MAX_DOF];
            let mut solved = false;
            for _pass in 0..2 {
                let mut a = [[0.0; 6]; 6];
                for r in 0..m {
                    for c in 0..m {
                        a[r][c] = (0..n).filter(|&k| !frozen[k]).map(|k| jac[k][r] * jac[k][c]).sum::<f64>();
                    }
                    a[r][r] += lambda;
                }
                let mut y = e;
                if !solve_spd(&mut a, &mut y, m) {
                    break;
                }
                solved = true;
                let mut refreeze = false;
                for k in 0..n {
                    delta[k] = if frozen[k] { 0.0 } else { (0..m).map(|r| jac[k][r] * y[r]).sum() };
                    let at_lo = vals[k] <= chain.lower[k] + 1e-12 && delta[k] < 0.0;
                    let at_hi = vals[k] >= chain.upper[k] - 1e-12 && delta[k] > 0.0;
                    if !frozen[k] && (at_lo || at_hi) {
                        frozen[k] = true;
                        refreeze = true;
                    }
                }
                if !refreeze {
                    break;
                }
            }
            if !solved {
                lambda *= 10.0;
                continue;
            }
            // Steps are capped (a linearisation is only trusted so far), then clamped into range.
            let biggest = delta[..n].iter().fold(0.0f64, |b, d| b.max(d.abs()));
            let scale = if biggest > MAX_STEP { MAX_STEP / biggest } else { 1.0 };
            let mut trial = vals;
            for k in 0..n {
                trial[k] = (vals[k] + scale * delta[k]).clamp(chain.lower[k], chain.upper[k]);
            }
            let (e2, _, err2) = error(chain, &trial[..n], &t, &mut poses[..n]);
            if err2 < err {
                vals = trial;
                e = e2;
                err = err2;
                lambda = (lambda * 0.3).max(1e-12);
            } else {
                lambda = (lambda * 8.0).min(1e6);
                // restore poses for the current values
                let _ = error(chain, &vals[..n], &t, &mut poses[..n]);
            }
        }
        best_err = best_err.min(err);
        if err < TOLERANCE * 10.0 {
            match chain.check_balls(h, &vals[..n], q) {
                Ok(()) => {
                    for k in 0..n {
                        q[ROOT_NQ + chain.joints[k]] = vals[k];
                    }
                    if accept(q) {
                        return Ok(IkSolution { psi: None, shortfall: 0.0, iterations: total_iterations });
                    }
                }
                Err(v) => last_limit = Some(v),
            }
            for k in 0..n {
                q[ROOT_NQ + chain.joints[k]] = seed[k];
            }
        }
    }
    match last_limit {
        Some(v) => Err(IkFailure::Limit(v)),
        None => Err(IkFailure::DidNotConverge { iterations: total_iterations, error: best_err }),
    }
}
