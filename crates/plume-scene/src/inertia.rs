//! Rigid-body mass properties moved between frames and lumped together — what URDF
//! import needs to weld a fixed child onto its parent.

use glam::{DMat3, DVec3};
use plume_core::{Body, Placement};

/// `body` (given in frame C) expressed in frame A, where `c_in_a` places C in A:
/// the com moves, and the inertia about the com turns, `I_A = R·I_C·Rᵀ`.
pub(crate) fn express_in(body: &Body, c_in_a: &Placement) -> Body {
    let r = c_in_a.rotation;
    Body {
        mass: body.mass,
        com: c_in_a.translation + r * body.com,
        inertia: r * body.inertia * r.transpose(),
    }
}

/// Two bodies in the same frame, welded into one: masses add, the com is the
/// mass-weighted mean, and each inertia is carried from its own com to the common one
/// by the parallel-axis theorem, `I_c = I + m·(|d|²·1 − d·dᵀ)` with `d` the offset.
/// A massless body adds only its rotational inertia, which is the same about every
/// point (as Pinocchio welds it); a URDF link without `<inertial>` adds nothing.
pub(crate) fn weld(a: &Body, b: &Body) -> Body {
    if a.mass == 0.0 || b.mass == 0.0 {
        let massive = if b.mass == 0.0 { a } else { b };
        return Body {
            inertia: a.inertia + b.inertia,
            ..*massive
        };
    }
    let mass = a.mass + b.mass;
    let com = (a.com * a.mass + b.com * b.mass) / mass;
    let shift = |m: f64, d: DVec3| {
        (DMat3::from_diagonal(DVec3::splat(d.length_squared())) - outer(d, d)) * m
    };
    let inertia = a.inertia + shift(a.mass, a.com - com) + b.inertia + shift(b.mass, b.com - com);
    Body { mass, com, inertia }
}

/// What a scene notes about an inertia whose principal moments `[I₁, I₂, I₃]`
/// (ascending) break the triangle inequality ([`Body::triangle_violation`]).
pub(crate) fn triangle_note([l1, l2, l3]: [f64; 3]) -> String {
    format!(
        "principal moments {l1:.4e}, {l2:.4e}, {l3:.4e} break the triangle inequality \
         I₁ + I₂ ≥ I₃ that every real body keeps; simulated as given"
    )
}

fn outer(u: DVec3, v: DVec3) -> DMat3 {
    DMat3::from_cols(u * v.x, u * v.y, u * v.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_point_masses_make_a_dumbbell() {
        let point = |x: f64| Body {
            mass: 1.0,
            com: DVec3::new(x, 0.0, 0.0),
            inertia: DMat3::ZERO,
        };
        let w = weld(&point(-1.0), &point(1.0));
        assert_eq!(w.mass, 2.0);
        assert_eq!(w.com, DVec3::ZERO);
        // I = Σ m·d² about the axes across the bar, nothing along it.
        assert_eq!(w.inertia, DMat3::from_diagonal(DVec3::new(0.0, 2.0, 2.0)));
    }

    #[test]
    fn a_massless_frame_adds_nothing() {
        let b = Body::from_entries(
            2.0,
            DVec3::new(0.1, 0.2, 0.3),
            [1.0, 2.0, 2.5, 0.1, 0.0, 0.0],
        );
        let frame = Body {
            mass: 0.0,
            com: DVec3::ZERO,
            inertia: DMat3::ZERO,
        };
        assert_eq!(weld(&b, &frame), b);
        assert_eq!(weld(&frame, &b), b);
    }

    #[test]
    fn a_massless_flywheel_keeps_its_rotational_inertia() {
        // Zero mass with a rotational inertia J: no com to move, and J is the same
        // about every point, so it adds as it is, wherever it sits.
        let b = Body::from_entries(
            2.0,
            DVec3::new(0.1, 0.0, 0.0),
            [1.0, 2.0, 2.5, 0.0, 0.0, 0.0],
        );
        let wheel = Body::from_entries(
            0.0,
            DVec3::new(5.0, 5.0, 5.0),
            [0.5, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        let want = Body::from_entries(2.0, b.com, [1.5, 2.0, 2.5, 0.0, 0.0, 0.0]);
        assert_eq!(weld(&b, &wheel), want);
        assert_eq!(weld(&wheel, &b), want);
    }

    #[test]
    fn turning_a_body_turns_its_inertia() {
        let b = Body::from_entries(1.0, DVec3::X, [1.0, 2.0, 3.0, 0.0, 0.0, 0.0]);
        let quarter = Placement::from_xyz_rpy(
            DVec3::ZERO,
            DVec3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2),
        );
        let t = express_in(&b, &quarter);
        // A quarter turn about z swaps the x and y moments and carries the com to +y.
        assert!((t.com - DVec3::Y).length() < 1e-15);
        let d = t.inertia;
        assert!(
            (d.x_axis.x - 2.0).abs() < 1e-15 && (d.y_axis.y - 1.0).abs() < 1e-15,
            "{d}"
        );
    }
}
