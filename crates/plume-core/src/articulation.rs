//! Describing an articulation: a tree of links hanging from the fixed world.
//!
//! An [`ArticulationSpec`] lists links parent-before-child; each [`LinkSpec`] names its
//! parent (or none for a root), its body, its inboard joint, the initial state and the
//! optional joint components. [`crate::World::add_articulation`] validates the whole
//! spec before anything is stored, so a bad spec leaves the world untouched.

use crate::components::{Body, JointSpring};
use crate::error::BuildError;
use crate::joint::{Joint, JointKind};
use glam::{DMat3, DVec3};
use std::collections::HashSet;

/// One link of an articulation, with its inboard joint.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkSpec {
    /// Unique name within the articulation.
    pub name: String,
    /// Name of the parent link (listed earlier), or `None` for a root on the world.
    pub parent: Option<String>,
    /// The rigid body.
    pub body: Body,
    /// The inboard joint.
    pub joint: Joint,
    /// Initial joint position (must be 0 for a fixed joint).
    pub q: f64,
    /// Initial joint velocity (must be 0 for a fixed joint).
    pub qd: f64,
    /// Applied joint force; `None` stores no force component.
    pub tau: Option<f64>,
    /// Viscous damping; `None` stores no damping component.
    pub damping: Option<f64>,
    /// Joint spring; `None` stores no spring component.
    pub spring: Option<JointSpring>,
    /// Armature; `None` stores no armature component.
    pub armature: Option<f64>,
}

impl LinkSpec {
    /// A root link (hanging from the world) at rest at `q = 0`.
    #[must_use]
    pub fn new(name: impl Into<String>, body: Body, joint: Joint) -> Self {
        Self {
            name: name.into(),
            parent: None,
            body,
            joint,
            q: 0.0,
            qd: 0.0,
            tau: None,
            damping: None,
            spring: None,
            armature: None,
        }
    }

    /// Hang this link from the link called `parent`.
    #[must_use]
    pub fn parent(mut self, parent: impl Into<String>) -> Self {
        self.parent = Some(parent.into());
        self
    }

    /// Set the initial joint position.
    #[must_use]
    pub fn q(mut self, q: f64) -> Self {
        self.q = q;
        self
    }

    /// Set the initial joint velocity.
    #[must_use]
    pub fn qd(mut self, qd: f64) -> Self {
        self.qd = qd;
        self
    }

    /// Apply a constant joint force τ.
    #[must_use]
    pub fn tau(mut self, tau: f64) -> Self {
        self.tau = Some(tau);
        self
    }

    /// Add viscous joint damping `c`.
    #[must_use]
    pub fn damping(mut self, c: f64) -> Self {
        self.damping = Some(c);
        self
    }

    /// Add a joint spring of `stiffness` about `rest`.
    #[must_use]
    pub fn spring(mut self, stiffness: f64, rest: f64) -> Self {
        self.spring = Some(JointSpring { stiffness, rest });
        self
    }

    /// Add armature (rotor inertia).
    #[must_use]
    pub fn armature(mut self, armature: f64) -> Self {
        self.armature = Some(armature);
        self
    }
}

/// An articulation: links listed parent-before-child.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ArticulationSpec {
    /// The links, each after its parent.
    pub links: Vec<LinkSpec>,
}

impl ArticulationSpec {
    /// An empty articulation.
    pub fn new() -> Self {
        Self::default()
    }

    /// Append a link.
    #[must_use]
    pub fn link(mut self, link: LinkSpec) -> Self {
        self.links.push(link);
        self
    }

    /// Check every link. On success returns, per link, the index of its parent and its
    /// joint with the axis normalised.
    pub fn validate(&self) -> Result<Vec<(Option<usize>, Joint)>, BuildError> {
        if self.links.is_empty() {
            return Err(BuildError::Empty);
        }
        let mut seen = HashSet::new();
        let mut out = Vec::with_capacity(self.links.len());
        for (i, l) in self.links.iter().enumerate() {
            let err = |field, reason: String| BuildError::field(&l.name, field, reason);
            if l.name.is_empty() {
                return Err(err("name", "empty".into()));
            }
            if !seen.insert(l.name.as_str()) {
                return Err(err("name", "duplicate link name".into()));
            }
            let parent = match &l.parent {
                None => None,
                Some(p) => match self.links[..i].iter().position(|o| &o.name == p) {
                    Some(pi) => Some(pi),
                    None => {
                        return Err(err(
                            "parent",
                            format!("no link \"{p}\" is defined before it"),
                        ))
                    }
                },
            };
            validate_body(&l.body).map_err(|(f, r)| err(f, r))?;
            let joint = validate_joint(&l.joint).map_err(|(f, r)| err(f, r))?;
            check_finite("q", l.q).map_err(|(f, r)| err(f, r))?;
            check_finite("qd", l.qd).map_err(|(f, r)| err(f, r))?;
            if joint.kind == JointKind::Fixed {
                let has_state = l.q != 0.0 || l.qd != 0.0;
                let has_parts = l.tau.is_some()
                    || l.damping.is_some()
                    || l.spring.is_some()
                    || l.armature.is_some();
                if has_state || has_parts {
                    return Err(err(
                        "joint.type",
                        "a fixed joint has no q, qd, tau, damping, spring or armature".into(),
                    ));
                }
            }
            if let Some(t) = l.tau {
                check_finite("tau", t).map_err(|(f, r)| err(f, r))?;
            }
            if let Some(c) = l.damping {
                check_non_negative("damping", c).map_err(|(f, r)| err(f, r))?;
            }
            if let Some(s) = l.spring {
                check_non_negative("stiffness", s.stiffness).map_err(|(f, r)| err(f, r))?;
                check_finite("rest", s.rest).map_err(|(f, r)| err(f, r))?;
            }
            if let Some(a) = l.armature {
                check_non_negative("armature", a).map_err(|(f, r)| err(f, r))?;
            }
            out.push((parent, joint));
        }
        Ok(out)
    }
}

type FieldError = (&'static str, String);

fn check_finite(field: &'static str, v: f64) -> Result<(), FieldError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err((field, format!("not finite ({v})")))
    }
}

fn check_non_negative(field: &'static str, v: f64) -> Result<(), FieldError> {
    check_finite(field, v)?;
    if v < 0.0 {
        return Err((field, format!("must be ≥ 0 (got {v})")));
    }
    Ok(())
}

fn check_vec(field: &'static str, v: DVec3) -> Result<(), FieldError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err((field, format!("not finite ({v})")))
    }
}

/// Mass > 0; com finite; inertia symmetric, positive definite and obeying the triangle
/// inequality on its principal moments (a real body's `I₁ + I₂ ≥ I₃`).
pub(crate) fn validate_body(b: &Body) -> Result<(), FieldError> {
    if !b.mass.is_finite() || b.mass <= 0.0 {
        return Err(("mass", format!("must be finite and > 0 (got {})", b.mass)));
    }
    check_vec("com", b.com)?;
    let m = b.inertia;
    let cols = [m.x_axis, m.y_axis, m.z_axis];
    if !cols.iter().all(|c| c.is_finite()) {
        return Err(("inertia", "not finite".into()));
    }
    let scale = cols
        .iter()
        .map(|c| c.abs().max_element())
        .fold(0.0, f64::max);
    // Symmetry to 1e-12 of the largest entry: round-off from rotating a symmetric
    // matrix in f64 stays far below this; a transposition typo does not.
    let asym = (m - m.transpose())
        .to_cols_array()
        .iter()
        .fold(0.0f64, |a, x| a.max(x.abs()));
    if asym > 1e-12 * scale {
        return Err(("inertia", format!("not symmetric (|I − Iᵀ| = {asym:e})")));
    }
    let [l1, l2, l3] = sym3_eigenvalues(&m);
    if l1 <= 0.0 {
        return Err((
            "inertia",
            format!("not positive definite (eigenvalue {l1})"),
        ));
    }
    // Principal moments obey λ₁ + λ₂ ≥ λ₃ (sorted ascending); allow 1e-9 relative slack
    // so that a thin rod or flat plate (equality) passes after round-off.
    if l1 + l2 < l3 * (1.0 - 1e-9) {
        return Err((
            "inertia",
            format!("violates the triangle inequality (principal moments {l1}, {l2}, {l3})"),
        ));
    }
    Ok(())
}

fn validate_joint(j: &Joint) -> Result<Joint, FieldError> {
    let o = &j.origin;
    let rot_ok = [o.rotation.x_axis, o.rotation.y_axis, o.rotation.z_axis]
        .iter()
        .all(|c| c.is_finite());
    if !rot_ok || !o.translation.is_finite() {
        return Err(("joint.origin", "not finite".into()));
    }
    // A rotation: RᵀR = 1 to 1e-9 (looser than round-off from composing rpy rotations).
    let ortho = (o.rotation.transpose() * o.rotation - DMat3::IDENTITY)
        .to_cols_array()
        .iter()
        .fold(0.0f64, |a, x| a.max(x.abs()));
    if ortho > 1e-9 || o.rotation.determinant() < 0.0 {
        return Err(("joint.origin", "rotation is not orthonormal".into()));
    }
    let mut out = *j;
    if j.kind != JointKind::Fixed {
        check_vec("joint.axis", j.axis)?;
        let n = j.axis.length();
        if n < 1e-12 {
            return Err(("joint.axis", "zero axis".into()));
        }
        out.axis = j.axis / n;
    }
    Ok(out)
}

/// Eigenvalues of a symmetric 3×3 matrix, ascending (closed form, Smith 1961).
pub(crate) fn sym3_eigenvalues(m: &DMat3) -> [f64; 3] {
    let (a11, a22, a33) = (m.x_axis.x, m.y_axis.y, m.z_axis.z);
    let (a12, a13, a23) = (m.y_axis.x, m.z_axis.x, m.z_axis.y);
    let p1 = a12 * a12 + a13 * a13 + a23 * a23;
    if p1 == 0.0 {
        let mut e = [a11, a22, a33];
        e.sort_by(f64::total_cmp);
        return e;
    }
    let q = (a11 + a22 + a33) / 3.0;
    let p2 = (a11 - q).powi(2) + (a22 - q).powi(2) + (a33 - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let b = (*m - DMat3::from_diagonal(DVec3::splat(q))) * (1.0 / p);
    let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let e_max = q + 2.0 * p * phi.cos();
    let e_min = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
    let e_mid = 3.0 * q - e_max - e_min;
    [e_min, e_mid, e_max]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_of_a_rotated_diagonal_matrix() {
        let r = DMat3::from_rotation_z(0.3) * DMat3::from_rotation_x(1.1);
        let m = r * DMat3::from_diagonal(DVec3::new(3.0, 1.0, 2.0)) * r.transpose();
        let e = sym3_eigenvalues(&m);
        // Round-off of the closed form on O(1) entries: a few ulp times the condition.
        for (got, want) in e.iter().zip([1.0, 2.0, 3.0]) {
            assert!((got - want).abs() < 1e-13, "{e:?}");
        }
    }

    #[test]
    fn body_errors_name_the_field() {
        let good = Body::from_entries(1.0, DVec3::ZERO, [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
        assert!(validate_body(&good).is_ok());
        let neg_mass = Body { mass: -1.0, ..good };
        assert_eq!(validate_body(&neg_mass).unwrap_err().0, "mass");
        let nan_com = Body {
            com: DVec3::new(f64::NAN, 0.0, 0.0),
            ..good
        };
        assert_eq!(validate_body(&nan_com).unwrap_err().0, "com");
        let not_pd = Body::from_entries(1.0, DVec3::ZERO, [1.0, 1.0, 1.0, 2.0, 0.0, 0.0]);
        let e = validate_body(&not_pd).unwrap_err();
        assert!(e.1.contains("positive definite"), "{e:?}");
        let triangle = Body::from_entries(1.0, DVec3::ZERO, [1.0, 1.0, 3.0, 0.0, 0.0, 0.0]);
        assert!(validate_body(&triangle).unwrap_err().1.contains("triangle"));
        let mut asym = good;
        asym.inertia.y_axis.x = 0.5;
        assert!(validate_body(&asym).unwrap_err().1.contains("symmetric"));
    }
}
