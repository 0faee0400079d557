//! Principal moments and axes of an inertia matrix, computed here rather than by rapier.
//!
//! Why: rapier's `MassProperties::with_inertia_matrix` diagonalises with glamx's
//! closed-form eigensolver, which returns an arbitrary axis when a squared cross product
//! of its columns falls below an *absolute* 1e-20. Small bodies (inertia entries
//! ≲ 1e-5 kg·m²) trip it, and the body silently gets a wrong inertia: up to 30 % off on
//! the project's random fixtures. Cyclic Jacobi rotations have no scale in them and land
//! at round-off.

use glam::{DMat3, DVec3};

/// `(moments, axes)` with `m = axes · diag(moments) · axesᵀ`, `axes` a proper rotation
/// (columns are the principal axes). `m` must be symmetric.
pub(crate) fn principal_axes(m: DMat3) -> (DVec3, DMat3) {
    let mut a = m;
    let mut v = DMat3::IDENTITY;
    let off = |a: &DMat3| a.y_axis.x.powi(2) + a.z_axis.x.powi(2) + a.z_axis.y.powi(2);
    let diag = |a: &DMat3| a.x_axis.x.powi(2) + a.y_axis.y.powi(2) + a.z_axis.z.powi(2);
    // Jacobi converges quadratically: a handful of sweeps reach round-off.
    for _ in 0..32 {
        // Off-diagonal mass below 1e-32 of the diagonal's: entries at 1e-16 relative.
        if off(&a) <= 1e-32 * diag(&a) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            let apq = a.col(q)[p];
            if apq == 0.0 {
                continue;
            }
            // The rotation in the (p, q) plane that zeroes a_pq (Numerical Recipes §11.1).
            let theta = (a.col(q)[q] - a.col(p)[p]) / (2.0 * apq);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            let mut j = DMat3::IDENTITY;
            j.col_mut(p)[p] = c;
            j.col_mut(q)[q] = c;
            j.col_mut(q)[p] = s;
            j.col_mut(p)[q] = -s;
            a = j.transpose() * a * j;
            v *= j;
        }
    }
    if v.determinant() < 0.0 {
        v.z_axis = -v.z_axis;
    }
    (DVec3::new(a.x_axis.x, a.y_axis.y, a.z_axis.z), v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reconstructs_small_and_large_inertias() {
        let r = DMat3::from_rotation_z(0.3)
            * DMat3::from_rotation_x(1.1)
            * DMat3::from_rotation_y(-0.4);
        for scale in [1e-9, 1e-5, 1.0, 1e4] {
            let m = r * DMat3::from_diagonal(DVec3::new(3.0, 1.0, 2.5) * scale) * r.transpose();
            let (d, axes) = principal_axes(m);
            let back = axes * DMat3::from_diagonal(d) * axes.transpose();
            let err = (back - m)
                .to_cols_array()
                .iter()
                .fold(0.0f64, |e, x| e.max(x.abs()));
            // Round-off of a few rotations on entries of size 3·scale.
            assert!(err <= 1e-14 * scale, "scale {scale}: {err:e}");
            assert!((axes.determinant() - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn diagonal_and_isotropic_inertias_pass_through() {
        let (d, axes) = principal_axes(DMat3::from_diagonal(DVec3::splat(1.0 / 6.0)));
        assert_eq!(d, DVec3::splat(1.0 / 6.0));
        assert_eq!(axes, DMat3::IDENTITY);
    }
}
