//! Dense 6×6 spatial algebra, written from the definitions (Featherstone ch. 2),
//! independent of the block formulas in [`crate::spatial`].

use crate::spatial::Transform;
use glam::{DMat3, DVec3};

/// A spatial vector `[angular; linear]`.
pub type Vec6 = [f64; 6];
/// A 6×6 matrix, row-major: `m[row][col]`.
pub type Mat6 = [[f64; 6]; 6];

fn get3(m: &DMat3, r: usize, c: usize) -> f64 {
    m.col(c)[r]
}

fn blocks(tl: DMat3, tr: DMat3, bl: DMat3, br: DMat3) -> Mat6 {
    let mut out = [[0.0; 6]; 6];
    for r in 0..3 {
        for c in 0..3 {
            out[r][c] = get3(&tl, r, c);
            out[r][c + 3] = get3(&tr, r, c);
            out[r + 3][c] = get3(&bl, r, c);
            out[r + 3][c + 3] = get3(&br, r, c);
        }
    }
    out
}

fn skew(v: DVec3) -> DMat3 {
    DMat3::from_cols_array(&[0.0, v.z, -v.y, -v.z, 0.0, v.x, v.y, -v.x, 0.0])
}

/// The motion transform `X = [[E, 0], [−E·[r]×, E]]`.
pub fn motion_transform(x: &Transform) -> Mat6 {
    let (e, r) = (DMat3::from(x.e), DVec3::from(x.r));
    blocks(e, DMat3::ZERO, -(e * skew(r)), e)
}

/// The motion cross-product operator `v×` (so `crm(v)·m = v ×m m`).
pub fn crm(v: &Vec6) -> Mat6 {
    let w = DVec3::new(v[0], v[1], v[2]);
    let u = DVec3::new(v[3], v[4], v[5]);
    blocks(skew(w), DMat3::ZERO, skew(u), skew(w))
}

/// The force cross-product operator `v×* = −(v×)ᵀ`.
pub fn crf(v: &Vec6) -> Mat6 {
    let m = crm(v);
    let mut out = [[0.0; 6]; 6];
    for r in 0..6 {
        for c in 0..6 {
            out[r][c] = -m[c][r];
        }
    }
    out
}

/// The spatial inertia about the frame origin of a body with mass `m`, com `c` and
/// rotational inertia `ic` about the com: `[[I_c + m [c]×[c]×ᵀ, m [c]×], [m [c]×ᵀ, m 1]]`.
pub fn rigid_inertia(m: f64, c: DVec3, ic: DMat3) -> Mat6 {
    let cx = skew(c);
    blocks(
        ic + cx * cx.transpose() * m,
        cx * m,
        cx.transpose() * m,
        DMat3::IDENTITY * m,
    )
}

/// `a·x`.
pub fn mul_vec(a: &Mat6, x: &Vec6) -> Vec6 {
    std::array::from_fn(|r| (0..6).map(|c| a[r][c] * x[c]).sum())
}

/// `aᵀ·x`.
pub fn mul_t_vec(a: &Mat6, x: &Vec6) -> Vec6 {
    std::array::from_fn(|c| (0..6).map(|r| a[r][c] * x[r]).sum())
}

/// `a·b`.
pub fn mul(a: &Mat6, b: &Mat6) -> Mat6 {
    std::array::from_fn(|r| std::array::from_fn(|c| (0..6).map(|k| a[r][k] * b[k][c]).sum()))
}

/// `aᵀ·b·a` (congruence).
pub fn congruence(a: &Mat6, b: &Mat6) -> Mat6 {
    let ba = mul(b, a);
    std::array::from_fn(|r| std::array::from_fn(|c| (0..6).map(|k| a[k][r] * ba[k][c]).sum()))
}

/// `x + y`.
pub fn add(x: &Vec6, y: &Vec6) -> Vec6 {
    std::array::from_fn(|i| x[i] + y[i])
}

/// `x·s`.
pub fn scale(x: &Vec6, s: f64) -> Vec6 {
    x.map(|v| v * s)
}

/// `x·y`.
pub fn dot(x: &Vec6, y: &Vec6) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

/// A spatial vector from its angular and linear parts.
pub fn vec6(ang: DVec3, lin: DVec3) -> Vec6 {
    [ang.x, ang.y, ang.z, lin.x, lin.y, lin.z]
}
