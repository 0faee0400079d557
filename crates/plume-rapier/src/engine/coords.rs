//! A ball or free joint's coordinates in plume and in rapier, and the maps between them.
//!
//! Both joints are built with rapier's `frame1` = plume's joint frame J and
//! `frame2` = identity (see the mapping doc on `RapierWorld`), so:
//! - **Configuration: the same numbers.** rapier's joint rotation R (child frame in
//!   `frame1`) is plume's quaternion, and a free joint's three linear coordinates are
//!   plume's `x, y, z` (the child origin in J).
//! - **Velocity: the same vectors in another frame.** rapier's generalized velocity of
//!   such a joint is `[ṗ; ω]` in `frame1`'s axes — `ṗ` the rate of the linear
//!   coordinates (the child origin's velocity relative to the parent), ω the child's
//!   angular velocity relative to the parent — and rapier advances R by `exp(h·ω)·R`.
//!   plume's q̇ holds the same two vectors in the child frame: `v = Rᵀ·ṗ`,
//!   `ω_c = Rᵀ·ω`.
//! - **Acceleration.** Differentiating `ṗ = R·v` and `ω = R·ω_c` with `Ṙ = R·[ω_c]×`:
//!   `p̈ = R·(v̇ + ω_c × v)` and `ω̇ = R·ω̇_c` (`ω_c × ω_c = 0`). So plume's q̈ is
//!   `ω̇_c = Rᵀ·ω̇` and `v̇ = Rᵀ·p̈ − ω_c × v`, with R and the velocity of the state the
//!   acceleration was computed at.
//!
//! Everything here is in f64; the callers convert rapier's scalars.

use glam::{DQuat, DVec3};
use plume_core::JointKind;

fn v3(v: &[f64], at: usize) -> DVec3 {
    DVec3::new(v[at], v[at + 1], v[at + 2])
}

fn put(out: &mut [f64; 6], at: usize, v: DVec3) {
    out[at..at + 3].copy_from_slice(&v.to_array());
}

/// plume's velocity (the first `kind.nv()` entries) from rapier's generalized velocity
/// `v` of the joint, at joint rotation `r`.
pub(super) fn rapier_to_plume_velocity(kind: JointKind, r: DQuat, v: &[f64]) -> [f64; 6] {
    rotate_velocity(kind, r.conjugate(), v)
}

/// rapier's generalized velocity of the joint from plume's `v`, at joint rotation `r`.
pub(super) fn plume_to_rapier_velocity(kind: JointKind, r: DQuat, v: &[f64]) -> [f64; 6] {
    rotate_velocity(kind, r, v)
}

/// A ball or free joint's velocity vectors (ω; ṗ and ω) rotated by `r`; a 1-dof
/// joint's unchanged.
fn rotate_velocity(kind: JointKind, r: DQuat, v: &[f64]) -> [f64; 6] {
    let mut out = [0.0; 6];
    match kind {
        JointKind::Spherical => put(&mut out, 0, r * v3(v, 0)),
        JointKind::Free => {
            put(&mut out, 0, r * v3(v, 0));
            put(&mut out, 3, r * v3(v, 3));
        }
        _ => out[..kind.nv()].copy_from_slice(&v[..kind.nv()]),
    }
    out
}

/// plume's q̈ of the joint from rapier's generalized acceleration `a`, given the joint
/// rotation `r` and rapier's generalized velocity `v` of the state it was computed at.
pub(super) fn rapier_to_plume_qdd(kind: JointKind, r: DQuat, v: &[f64], a: &[f64]) -> [f64; 6] {
    let mut out = rapier_to_plume_velocity(kind, r, a);
    if kind == JointKind::Free {
        let plume_v = rapier_to_plume_velocity(kind, r, v);
        let (lin, ang) = (v3(&plume_v, 0), v3(&plume_v, 3));
        let vdot = v3(&out, 0) - ang.cross(lin);
        put(&mut out, 0, vdot);
    }
    out
}

/// The rotation vector θ (axis · angle) with `exp(θ) = q` including its sign: the angle
/// is taken in [0, 2π], so a quaternion with `w < 0` comes back as itself rather than
/// as −q. `q` must be unit. This is what rapier's `from_scaled_axis` inverts.
pub(super) fn rotation_vector(q: DQuat) -> DVec3 {
    let xyz = DVec3::new(q.x, q.y, q.z);
    let s = xyz.length();
    if s == 0.0 {
        // ±identity: a full turn about any axis gives w = −1.
        return if q.w >= 0.0 {
            DVec3::ZERO
        } else {
            DVec3::new(2.0 * std::f64::consts::PI, 0.0, 0.0)
        };
    }
    xyz * (2.0 * s.atan2(q.w) / s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
    }

    #[test]
    fn the_rotation_vector_round_trips_with_its_sign() {
        for q in [
            DQuat::from_xyzw(0.1, -0.3, 0.5, 0.8).normalize(),
            DQuat::from_xyzw(0.1, -0.3, 0.5, -0.8).normalize(),
            DQuat::from_xyzw(1.0, 0.0, 0.0, 0.0),
            DQuat::from_xyzw(1e-9, 0.0, 0.0, 1.0).normalize(),
            DQuat::IDENTITY,
            -DQuat::IDENTITY,
        ] {
            let back = DQuat::from_scaled_axis(rotation_vector(q));
            // A few ulp: sin/cos of the half angle and one division.
            assert!(
                close(&back.to_array(), &q.to_array(), 4e-16),
                "{q:?} -> {back:?}"
            );
        }
    }

    #[test]
    fn velocities_round_trip_and_the_free_linear_rate_has_its_transport_term() {
        let r = DQuat::from_scaled_axis(DVec3::new(0.4, -1.1, 0.7));
        let v = [0.3, -0.2, 0.9, 1.5, -0.7, 0.25];
        for kind in [JointKind::Spherical, JointKind::Free] {
            let n = kind.nv();
            let back =
                rapier_to_plume_velocity(kind, r, &plume_to_rapier_velocity(kind, r, &v[..n]));
            assert!(close(&back[..n], &v[..n], 1e-15), "{kind:?}");
        }
        // A free body turning at constant body rates (v, ω in the child frame): its
        // origin's rate ṗ = R·v changes as R turns, p̈ = R·(ω × v); plume's q̈ is 0.
        let rv = plume_to_rapier_velocity(JointKind::Free, r, &v);
        let (lin, ang) = (DVec3::new(v[0], v[1], v[2]), DVec3::new(v[3], v[4], v[5]));
        let mut a = [0.0; 6];
        a[..3].copy_from_slice(&(r * ang.cross(lin)).to_array());
        let qdd = rapier_to_plume_qdd(JointKind::Free, r, &rv, &a);
        assert!(close(&qdd, &[0.0; 6], 1e-15), "{qdd:?}");
    }
}
