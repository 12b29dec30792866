//! Least-squares fits of 3-D points to a line and to a plane (total least squares: the
//! principal axes of the points' scatter), and the line-tracking segmentation of a path
//! (paper §4.2). The attractors of a remembered path are cut with it. (The imitation package,
//! python/multiskill/imitation, fits demonstrations' lines and planes in numpy, offline.)

use crate::math::{DMat3, DVec3};

/// A fitted line: a point on it (the points' centroid) and its unit direction, with the
/// largest and the root-mean-square distance of the fitted points from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    pub point: DVec3,
    pub direction: DVec3,
    pub max_distance: f64,
    pub rms_distance: f64,
}

/// A fitted plane: a point on it (the centroid), its unit normal, and the points' largest
/// and root-mean-square distance from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneFit {
    pub point: DVec3,
    pub normal: DVec3,
    pub max_distance: f64,
    pub rms_distance: f64,
}

/// Centroid and scatter matrix Σ (p − c)(p − c)ᵀ of the points.
fn scatter(points: &[DVec3]) -> (DVec3, DMat3) {
    let n = points.len().max(1) as f64;
    let c = points.iter().copied().sum::<DVec3>() / n;
    let mut m = [[0.0; 3]; 3];
    for p in points {
        let d = (*p - c).to_array();
        for (i, row) in m.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v += d[i] * d[j];
            }
        }
    }
    (c, DMat3::from_cols_array_2d(&m))
}

/// Eigenvalues (ascending) and unit eigenvectors of a symmetric 3×3 matrix, by cyclic Jacobi
/// rotations (converges quadratically; a few sweeps reach machine precision).
pub fn symmetric_eigen(m: DMat3) -> ([f64; 3], [DVec3; 3]) {
    let mut a = m.to_cols_array_2d();
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..50 {
        let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        let diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
        if off <= 1e-30 * diag.max(1e-300) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A ← Jᵀ A J, V ← V J, J the rotation in the (p, q) plane.
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for row in v.iter_mut() {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let vec = |j: usize| DVec3::new(v[0][j], v[1][j], v[2][j]).normalize_or_zero();
    let mut order = [0, 1, 2];
    order.sort_by(|&i, &j| a[i][i].total_cmp(&a[j][j]));
    (order.map(|i| a[i][i]), order.map(vec))
}

/// The total-least-squares line through `points` (at least one). Coincident points give
/// the x axis as the direction, with zero distances.
pub fn fit_line(points: &[DVec3]) -> LineFit {
    let (c, m) = scatter(points);
    let (_, vecs) = symmetric_eigen(m);
    let dir = if vecs[2] == DVec3::ZERO { DVec3::X } else { vecs[2] };
    let (max, sum) = points.iter().fold((0.0f64, 0.0), |(mx, s), p| {
        let d = (*p - c).reject_from_normalized(dir).length();
        (mx.max(d), s + d * d)
    });
    LineFit { point: c, direction: dir, max_distance: max, rms_distance: (sum / points.len().max(1) as f64).sqrt() }
}

/// The total-least-squares plane through `points` (at least one): its normal is the
/// scatter's least axis.
pub fn fit_plane(points: &[DVec3]) -> PlaneFit {
    let (c, m) = scatter(points);
    let (_, vecs) = symmetric_eigen(m);
    let normal = if vecs[0] == DVec3::ZERO { DVec3::Z } else { vecs[0] };
    let (max, sum) = points.iter().fold((0.0f64, 0.0), |(mx, s), p| {
        let d = (*p - c).dot(normal).abs();
        (mx.max(d), s + d * d)
    });
    PlaneFit { point: c, normal, max_distance: max, rms_distance: (sum / points.len().max(1) as f64).sqrt() }
}

/// Line-tracking segmentation (paper §4.2): the indices of the points where a path `points`
/// stops being straight, the first and last point included.
///
/// A window starts at a break point and grows one point at a time while the line fitted to
/// it keeps every point within `tolerance`. When a point breaks the fit, the window's last
/// point that held (the one before it) becomes a break point, and the next window starts
/// there: every stretch between two consecutive break points lies within `tolerance` of a
/// line. The paper makes the breaking point itself the attractor; the one before keeps that
/// guarantee and is as near the corner, one sample earlier.
pub fn segment_by_lines(points: &[DVec3], tolerance: f64) -> Vec<usize> {
    let n = points.len();
    if n <= 2 {
        return (0..n).collect();
    }
    let mut breaks = vec![0];
    let mut start = 0;
    let mut end = start + 2;
    while end < n {
        if fit_line(&points[start..=end]).max_distance > tolerance {
            start = end - 1;
            breaks.push(start);
        }
        end += 1;
    }
    breaks.push(n - 1);
    breaks
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigen_of_a_rotated_diagonal_matrix() {
        let r = DMat3::from_quat(crate::math::DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1));
        let m = r * DMat3::from_diagonal(DVec3::new(1.0, 4.0, 9.0)) * r.transpose();
        let (vals, vecs) = symmetric_eigen(m);
        for (k, want) in [1.0, 4.0, 9.0].iter().enumerate() {
            assert!((vals[k] - want).abs() < 1e-12, "{vals:?}");
            assert!((m * vecs[k] - vecs[k] * vals[k]).length() < 1e-12);
        }
    }

    #[test]
    fn a_line_and_a_plane_fit_their_points_exactly() {
        let dir = DVec3::new(1.0, 2.0, -0.5).normalize();
        let line: Vec<DVec3> = (0..10).map(|k| DVec3::new(0.1, 0.2, 0.3) + dir * k as f64 * 0.07).collect();
        let f = fit_line(&line);
        assert!(f.max_distance < 1e-12 && f.direction.dot(dir).abs() > 1.0 - 1e-12);
        let plane: Vec<DVec3> = (0..25).map(|k| DVec3::new((k % 5) as f64, (k / 5) as f64, 0.0)).map(|p| DVec3::new(p.x, p.y, 0.5 * p.x - p.y)).collect();
        let normal = DVec3::new(0.5, -1.0, -1.0).normalize();
        let f = fit_plane(&plane);
        assert!(f.max_distance < 1e-9 && f.normal.dot(normal).abs() > 1.0 - 1e-12, "{f:?}");
    }
}
