//! Describing an articulation: a tree of links hanging from the fixed world (through
//! any joint, a free one included).
//!
//! An [`ArticulationSpec`] lists links parent-before-child; each [`LinkSpec`] names its
//! parent (or none for a root), its body, its inboard joint, the initial state and the
//! optional joint components. [`crate::World::add_articulation`] validates the whole
//! spec before anything is stored, so a bad spec leaves the world untouched.

use crate::components::{Body, ExternalForce, JointLimit, JointSpring};
use crate::error::BuildError;
use crate::joint::{lie, Joint, JointKind};
use crate::spatial::RigidInertia;
use glam::{DMat3, DVec3};
use std::collections::HashSet;

/// Joint coordinates as a builder takes them: one number for a 1-dof joint, an
/// array or slice for a multi-dof one.
pub trait IntoCoords {
    /// The coordinates as a vector.
    fn into_coords(self) -> Vec<f64>;
}

impl IntoCoords for f64 {
    fn into_coords(self) -> Vec<f64> {
        vec![self]
    }
}

impl<const N: usize> IntoCoords for [f64; N] {
    fn into_coords(self) -> Vec<f64> {
        self.to_vec()
    }
}

impl IntoCoords for &[f64] {
    fn into_coords(self) -> Vec<f64> {
        self.to_vec()
    }
}

impl IntoCoords for Vec<f64> {
    fn into_coords(self) -> Vec<f64> {
        self
    }
}

/// One link of an articulation, with its inboard joint.
///
/// Coordinates follow [`crate::joint`]: `q` has the joint's [`JointKind::nq`]
/// entries, `qd`, `tau` and `damping` its [`JointKind::nv`].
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
    /// Initial configuration (nq entries); empty for the neutral one (zeros, identity
    /// quaternion). A quaternion must have unit norm to 1e-6; it is normalised.
    pub q: Vec<f64>,
    /// Initial velocity (nv entries); empty for rest.
    pub qd: Vec<f64>,
    /// Applied joint force (nv entries); `None` stores no force component.
    pub tau: Option<Vec<f64>>,
    /// Viscous damping (nv entries, or one for every dof); `None` stores no damping
    /// component.
    pub damping: Option<Vec<f64>>,
    /// Joint spring (1-dof joints); `None` stores no spring component.
    pub spring: Option<JointSpring>,
    /// Armature (1-dof joints); `None` stores no armature component.
    pub armature: Option<f64>,
    /// Range of motion with its stop (1-dof joints); `None` stores no limit component.
    pub limit: Option<JointLimit>,
    /// Largest |τ| the joint applies (1-dof joints; see [`crate::EffortLimit`]); `None`
    /// stores no effort component.
    pub effort: Option<f64>,
    /// External force held on the link; `None` stores no component.
    pub external: Option<ExternalForce>,
    /// The joint this one follows (1-dof joints; see [`crate::components::Mimic`]);
    /// `None`: the joint is a degree of freedom of its own.
    pub mimic: Option<MimicSpec>,
}

/// What a mimic joint follows: `q = multiplier·q_leader + offset`, the leader named by
/// its link (see [`crate::components::Mimic`]).
#[derive(Clone, Debug, PartialEq)]
pub struct MimicSpec {
    /// The leader's link name, in the same articulation (listed before or after).
    pub joint: String,
    /// Finite.
    pub multiplier: f64,
    /// Finite (rad or m).
    pub offset: f64,
}

impl LinkSpec {
    /// A root link (hanging from the world) at rest in its neutral configuration.
    #[must_use]
    pub fn new(name: impl Into<String>, body: Body, joint: Joint) -> Self {
        Self {
            name: name.into(),
            parent: None,
            body,
            joint,
            q: Vec::new(),
            qd: Vec::new(),
            tau: None,
            damping: None,
            spring: None,
            armature: None,
            limit: None,
            effort: None,
            external: None,
            mimic: None,
        }
    }

    /// Hang this link from the link called `parent`.
    #[must_use]
    pub fn parent(mut self, parent: impl Into<String>) -> Self {
        self.parent = Some(parent.into());
        self
    }

    /// Set the initial configuration: a number for a 1-dof joint, `[qx, qy, qz, qw]`
    /// for a spherical one, `[x, y, z, qx, qy, qz, qw]` for a free one.
    #[must_use]
    pub fn q(mut self, q: impl IntoCoords) -> Self {
        self.q = q.into_coords();
        self
    }

    /// Set the initial velocity (nv entries).
    #[must_use]
    pub fn qd(mut self, qd: impl IntoCoords) -> Self {
        self.qd = qd.into_coords();
        self
    }

    /// Apply a constant joint force τ (nv entries).
    #[must_use]
    pub fn tau(mut self, tau: impl IntoCoords) -> Self {
        self.tau = Some(tau.into_coords());
        self
    }

    /// Add viscous joint damping: one coefficient for every dof, or one per dof.
    #[must_use]
    pub fn damping(mut self, c: impl IntoCoords) -> Self {
        self.damping = Some(c.into_coords());
        self
    }

    /// Add a joint spring of `stiffness` about `rest` (1-dof joints).
    #[must_use]
    pub fn spring(mut self, stiffness: f64, rest: f64) -> Self {
        self.spring = Some(JointSpring { stiffness, rest });
        self
    }

    /// Add armature (rotor inertia; 1-dof joints).
    #[must_use]
    pub fn armature(mut self, armature: f64) -> Self {
        self.armature = Some(armature);
        self
    }

    /// Limit the joint to `lower ≤ q ≤ upper` with the default stop (1-dof joints;
    /// see [`JointLimit`]; [`JointLimit::with_stop`] for another stop).
    #[must_use]
    pub fn limit(mut self, limit: JointLimit) -> Self {
        self.limit = Some(limit);
        self
    }

    /// Clamp the applied τ to `−effort ≤ τ ≤ effort` (1-dof joints; `effort > 0`, `+∞`
    /// for none; see [`crate::EffortLimit`]).
    #[must_use]
    pub fn effort(mut self, effort: f64) -> Self {
        self.effort = Some(effort);
        self
    }

    /// Make the joint follow the joint of link `leader` as
    /// `q = multiplier·q_leader + offset` (1-dof joints of the same unit; see
    /// [`crate::components::Mimic`]). A follower takes no `q`, `qd`, `tau` or `effort`
    /// of its own.
    #[must_use]
    pub fn mimic(mut self, leader: impl Into<String>, multiplier: f64, offset: f64) -> Self {
        self.mimic = Some(MimicSpec {
            joint: leader.into(),
            multiplier,
            offset,
        });
        self
    }

    /// Hold a force and torque (world frame) on the link, the force acting at
    /// `point` in the link frame (`None`: the centre of mass).
    #[must_use]
    pub fn external(mut self, force: DVec3, torque: DVec3, point: Option<DVec3>) -> Self {
        let point = point.unwrap_or(self.body.com);
        self.external = Some(ExternalForce {
            force,
            torque,
            point,
        });
        self
    }
}

/// A link that passed validation: everything in the form the world stores.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CheckedLink {
    pub parent: Option<usize>,
    /// The joint with its axis normalised.
    pub joint: Joint,
    /// nq entries, quaternions normalised.
    pub q: Vec<f64>,
    /// nv entries.
    pub qd: Vec<f64>,
    /// nv entries, if any.
    pub tau: Option<Vec<f64>>,
    /// nv entries, if any.
    pub damping: Option<Vec<f64>>,
    /// The index of the link whose joint this one mimics, if it does.
    pub mimic: Option<usize>,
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

    /// Check every link, as [`crate::World::add_articulation`] does, without adding
    /// it anywhere.
    pub fn validate(&self) -> Result<(), BuildError> {
        self.check().map(|_| ())
    }

    /// Check every link. On success returns each link in the form the world stores.
    pub(crate) fn check(&self) -> Result<Vec<CheckedLink>, BuildError> {
        if self.links.is_empty() {
            return Err(BuildError::Empty);
        }
        let mut seen = HashSet::new();
        let mut out: Vec<CheckedLink> = Vec::with_capacity(self.links.len());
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
            let checked = validate_coords(l, joint).map_err(|(f, r)| err(f, r))?;
            out.push(CheckedLink { parent, ..checked });
        }
        check_subtree_masses(&self.links, &out)?;
        check_leaf_inertias(&self.links, &out)?;
        for (i, l) in self.links.iter().enumerate() {
            if let Some(m) = &l.mimic {
                let leader = check_mimic(&self.links, i, m)
                    .map_err(|(f, r)| BuildError::field(&l.name, f, r))?;
                out[i].mimic = Some(leader);
            }
        }
        Ok(out)
    }
}

/// A moving joint must carry some mass, or its `D` is singular: a link whose subtree
/// (itself and every descendant) is massless is refused, naming its joint.
fn check_subtree_masses(links: &[LinkSpec], checked: &[CheckedLink]) -> Result<(), BuildError> {
    let mut mass: Vec<f64> = links.iter().map(|l| l.body.mass).collect();
    for i in (0..links.len()).rev() {
        if let Some(p) = checked[i].parent {
            mass[p] += mass[i];
        }
    }
    for (i, l) in links.iter().enumerate() {
        if checked[i].joint.kind != JointKind::Fixed && mass[i] == 0.0 {
            return Err(BuildError::field(
                &l.name,
                "mass",
                "the joint moves only massless links (its articulated inertia D would be \
                 singular): give the link or a descendant a mass",
            ));
        }
    }
    Ok(())
}

/// A link without children has `D` = its own inertia seen through its joint (plus
/// armature), the same for the whole run. Where that is zero to round-off — a point
/// mass on a revolute axis, a thin rod along it, a free body without rotational
/// inertia — `q̈` would be NaN or round-off-sized noise, so the link is refused here,
/// naming it. (A link with children gets inertia from them; its `D` is checked where
/// it is inverted.)
fn check_leaf_inertias(links: &[LinkSpec], checked: &[CheckedLink]) -> Result<(), BuildError> {
    let mut has_children = vec![false; links.len()];
    for c in checked {
        if let Some(p) = c.parent {
            has_children[p] = true;
        }
    }
    for (i, l) in links.iter().enumerate() {
        let (b, joint) = (&l.body, &checked[i].joint);
        if has_children[i] || b.mass == 0.0 {
            continue; // massless leaves are check_subtree_masses's
        }
        // The rotational inertia about the joint's origin.
        let about_origin = RigidInertia::from_com(b.mass, b.com, b.inertia)
            .i_o
            .to_mat();
        let armature = l.armature.unwrap_or(0.0);
        let (seen, what) = match joint.kind {
            JointKind::Fixed => continue,
            JointKind::Prismatic => (b.mass + armature, "its mass"),
            JointKind::Revolute => (
                joint.axis.dot(about_origin * joint.axis) + armature,
                "its inertia about the axis",
            ),
            JointKind::Spherical => (
                sym3_eigenvalues(&about_origin)[0],
                "its smallest moment about the ball's centre",
            ),
            JointKind::Free => (
                sym3_eigenvalues(&b.inertia)[0],
                "its smallest principal moment",
            ),
        };
        if seen <= b.round_off() {
            return Err(BuildError::field(
                &l.name,
                "inertia",
                format!(
                    "the joint sees no inertia in this link without children ({what} is \
                     {seen:e}): q̈ would be undefined; give it an inertia the joint can turn"
                ),
            ));
        }
    }
    Ok(())
}

/// A per-dof list of `nv` entries, or one entry broadcast to every dof (`broadcast`).
fn dof_list(
    field: &'static str,
    v: &[f64],
    nv: usize,
    broadcast: bool,
) -> Result<Vec<f64>, FieldError> {
    let v = if broadcast && v.len() == 1 {
        vec![v[0]; nv]
    } else {
        v.to_vec()
    };
    if v.len() != nv {
        return Err((field, format!("needs {nv} entries (got {})", v.len())));
    }
    for &x in &v {
        check_finite(field, x)?;
    }
    Ok(v)
}

/// The link's state and joint components, checked against its joint kind.
fn validate_coords(l: &LinkSpec, joint: Joint) -> Result<CheckedLink, FieldError> {
    let kind = joint.kind;
    let (nq, nv) = (kind.nq(), kind.nv());
    let name = kind.name();
    if kind == JointKind::Fixed
        && !(l.q.iter().all(|&x| x == 0.0) && l.qd.iter().all(|&x| x == 0.0))
    {
        return Err((
            "joint.type",
            "a fixed joint has no q, qd, tau, damping, spring, armature, limit or effort".into(),
        ));
    }
    if kind == JointKind::Fixed {
        let has_parts = l.tau.is_some()
            || l.damping.is_some()
            || l.spring.is_some()
            || l.armature.is_some()
            || l.limit.is_some()
            || l.effort.is_some();
        if has_parts {
            return Err((
                "joint.type",
                "a fixed joint has no q, qd, tau, damping, spring, armature, limit or effort"
                    .into(),
            ));
        }
        return Ok(CheckedLink {
            parent: None,
            joint,
            q: Vec::new(),
            qd: Vec::new(),
            tau: None,
            damping: None,
            mimic: None,
        });
    }
    let mut q = if l.q.is_empty() {
        kind.neutral()
    } else {
        dof_list("q", &l.q, nq, false)?
    };
    if kind.is_multi() {
        lie::normalize_input(&mut q[nq - 4..]).map_err(|norm| {
            (
                "q",
                format!("the quaternion [qx, qy, qz, qw] has norm {norm}, not 1 (to 1e-6)"),
            )
        })?;
        if l.spring.is_some() {
            return Err((
                "spring",
                format!("a {name} joint takes no spring (not supported yet)"),
            ));
        }
        if l.armature.is_some() {
            return Err((
                "armature",
                format!("a {name} joint takes no armature (not supported yet)"),
            ));
        }
        if l.limit.is_some() {
            return Err((
                "limit",
                format!("a {name} joint takes no limit (not supported yet)"),
            ));
        }
        if l.effort.is_some() {
            return Err((
                "effort",
                format!("a {name} joint takes no effort limit (not supported yet)"),
            ));
        }
    }
    let qd = if l.qd.is_empty() {
        vec![0.0; nv]
    } else {
        dof_list("qd", &l.qd, nv, false)?
    };
    let tau = l
        .tau
        .as_deref()
        .map(|t| dof_list("tau", t, nv, false))
        .transpose()?;
    let damping = l
        .damping
        .as_deref()
        .map(|c| {
            let c = dof_list("damping", c, nv, true)?;
            c.iter()
                .try_for_each(|&x| check_non_negative("damping", x))?;
            Ok::<_, FieldError>(c)
        })
        .transpose()?;
    if let Some(s) = l.spring {
        check_non_negative("stiffness", s.stiffness)?;
        check_finite("rest", s.rest)?;
    }
    if let Some(a) = l.armature {
        check_non_negative("armature", a)?;
    }
    if let Some(limit) = l.limit {
        check_limit(limit)?;
    }
    if let Some(effort) = l.effort {
        check_effort(effort)?;
    }
    if let Some(e) = l.external {
        check_vec("external.force", e.force)?;
        check_vec("external.torque", e.torque)?;
        check_vec("external.point", e.point)?;
    }
    Ok(CheckedLink {
        parent: None,
        joint,
        q,
        qd,
        tau,
        damping,
        mimic: None,
    })
}

/// Link `i`'s mimic `m`: its leader's index, after checking that both joints are 1-dof
/// joints of one unit, that the follower has no state or force of its own, that the
/// numbers are finite, and that following leaders from `i` ends at a joint that is no
/// follower.
fn check_mimic(links: &[LinkSpec], i: usize, m: &MimicSpec) -> Result<usize, FieldError> {
    let l = &links[i];
    let unit = |kind: JointKind| match kind {
        JointKind::Revolute => Some("revolute"),
        JointKind::Prismatic => Some("prismatic"),
        _ => None,
    };
    let Some(own) = unit(l.joint.kind) else {
        return Err((
            "mimic",
            format!(
                "only a revolute or prismatic joint can mimic another (this one is {})",
                l.joint.kind.name()
            ),
        ));
    };
    for (field, given) in [
        ("q", !l.q.is_empty()),
        ("qd", !l.qd.is_empty()),
        ("tau", l.tau.is_some()),
        ("effort", l.effort.is_some()),
    ] {
        if given {
            return Err((
                field,
                format!(
                    "a mimic joint has no {field} of its own: it follows \"{}\"",
                    m.joint
                ),
            ));
        }
    }
    check_finite("mimic.multiplier", m.multiplier)?;
    check_finite("mimic.offset", m.offset)?;
    let find = |name: &str| links.iter().position(|o| o.name == name);
    let Some(leader) = find(&m.joint) else {
        return Err((
            "mimic.joint",
            format!("no link \"{}\" in this articulation", m.joint),
        ));
    };
    match unit(links[leader].joint.kind) {
        Some(u) if u == own => {}
        other => {
            return Err((
                "mimic.joint",
                format!(
                    "\"{}\" is a {} joint; a {own} joint can only mimic a {own} one",
                    m.joint,
                    other.unwrap_or(links[leader].joint.kind.name())
                ),
            ))
        }
    }
    let mut path = vec![l.name.as_str()];
    let mut seen = vec![i];
    let mut at = leader;
    loop {
        path.push(links[at].name.as_str());
        if at == i {
            return Err((
                "mimic.joint",
                format!("mimic joints form a cycle: {}", path.join(" → ")),
            ));
        }
        if seen.contains(&at) {
            break; // a cycle further on, reported at its own links
        }
        seen.push(at);
        let Some(next) = links[at].mimic.as_ref().and_then(|n| find(&n.joint)) else {
            break; // a leader of its own (an unknown leader is reported at its link)
        };
        at = next;
    }
    Ok(leader)
}

type FieldError = (&'static str, String);

/// A range `lower ≤ upper` (no NaN; an infinite end is no end) and a stop of finite,
/// non-negative stiffness and damping.
pub(crate) fn check_limit(l: JointLimit) -> Result<(), FieldError> {
    for (field, v) in [("lower", l.lower), ("upper", l.upper)] {
        if v.is_nan() {
            return Err((field, "not a number".into()));
        }
    }
    if l.lower == f64::INFINITY || l.upper == f64::NEG_INFINITY || l.lower > l.upper {
        return Err((
            "lower",
            format!("lower ({}) must be ≤ upper ({})", l.lower, l.upper),
        ));
    }
    if let Some(k) = l.stiffness {
        check_non_negative("limit_stiffness", k)?;
    }
    if let Some(b) = l.damping {
        check_non_negative("limit_damping", b)?;
    }
    Ok(())
}

/// An effort limit `> 0` (`+∞`: none). Zero is refused: a joint that applies no
/// force is one without `tau`.
pub(crate) fn check_effort(effort: f64) -> Result<(), FieldError> {
    if effort.is_nan() || effort <= 0.0 {
        return Err(("effort", format!("must be > 0 (got {effort})")));
    }
    Ok(())
}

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

/// Mass > 0; com finite; inertia symmetric and positive semi-definite (a point mass has
/// none; whether the joints' articulated inertias stay positive definite is checked
/// when the dynamics run). Or a massless link: mass 0 and inertia exactly 0 (a frame
/// that only joins joints). Principal moments that break the triangle inequality
/// (see [`Body::triangle_violation`]) are the scene's to report: the dynamics are
/// defined for them. Round-off is [`Body::round_off`].
pub(crate) fn validate_body(b: &Body) -> Result<(), FieldError> {
    if !b.mass.is_finite() || b.mass < 0.0 {
        return Err(("mass", format!("must be finite and ≥ 0 (got {})", b.mass)));
    }
    check_vec("com", b.com)?;
    let m = b.inertia;
    let cols = [m.x_axis, m.y_axis, m.z_axis];
    if !cols.iter().all(|c| c.is_finite()) {
        return Err(("inertia", "not finite".into()));
    }
    if b.mass == 0.0 {
        if m != DMat3::ZERO {
            return Err((
                "mass",
                "is 0 but the inertia is not: a massless link has zero inertia too".into(),
            ));
        }
        return Ok(());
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
    if let Some([l1, _, _]) = b.negative_moment() {
        return Err((
            "inertia",
            format!("not positive semi-definite (eigenvalue {l1})"),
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
    if matches!(j.kind, JointKind::Revolute | JointKind::Prismatic) {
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
    fn a_leaf_whose_joint_sees_no_inertia_is_refused() {
        let leaf = |com: DVec3, joint: Joint| {
            ArticulationSpec::new()
                .link(LinkSpec::new(
                    "a",
                    Body::new(1.0, DVec3::X, DMat3::ZERO),
                    Joint::revolute(DVec3::Z),
                ))
                .link(LinkSpec::new("tip", Body::new(1.0, com, DMat3::ZERO), joint).parent("a"))
                .validate()
        };
        // A point mass off the axis swings (D = m·r²); on the axis, nothing turns it.
        assert!(leaf(DVec3::X, Joint::revolute(DVec3::Z)).is_ok());
        assert!(leaf(DVec3::X, Joint::prismatic(DVec3::Z)).is_ok());
        for (com, joint) in [
            (DVec3::Z, Joint::revolute(DVec3::Z)),
            // A ball or a free joint cannot turn a point mass about the line through it.
            (DVec3::X, Joint::spherical()),
            (DVec3::X, Joint::free()),
        ] {
            let Err(BuildError::Field {
                link,
                field,
                reason,
            }) = leaf(com, joint)
            else {
                panic!("{com} {joint:?}: accepted");
            };
            assert_eq!((link.as_str(), field), ("tip", "inertia"));
            assert!(reason.contains("sees no inertia"), "{reason}");
        }
        // Armature is inertia the joint sees.
        let spec = ArticulationSpec::new().link(
            LinkSpec::new(
                "a",
                Body::new(1.0, DVec3::ZERO, DMat3::ZERO),
                Joint::revolute(DVec3::Z),
            )
            .armature(0.1),
        );
        assert!(spec.validate().is_ok());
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
        assert!(e.1.contains("positive semi-definite"), "{e:?}");
        // Defined dynamics, even if no real body has them: accepted (scenes note them).
        let triangle = Body::from_entries(1.0, DVec3::ZERO, [1.0, 1.0, 3.0, 0.0, 0.0, 0.0]);
        assert!(validate_body(&triangle).is_ok());
        assert_eq!(triangle.triangle_violation(), Some([1.0, 1.0, 3.0]));
        assert_eq!(good.triangle_violation(), None);
        let point = Body::new(1.0, DVec3::X, DMat3::ZERO);
        assert!(validate_body(&point).is_ok());
        let dusty = Body::from_entries(
            0.5,
            DVec3::new(0.0, 0.0, 0.03),
            [-5.4e-20, -5.4e-20, 0.0, 0.0, 0.0, 0.0],
        );
        assert!(
            validate_body(&dusty).is_ok(),
            "round-off around a point mass"
        );
        assert_eq!(
            dusty.triangle_violation(),
            None,
            "round-off is no violation"
        );
        let at_origin = Body {
            com: DVec3::ZERO,
            ..dusty
        };
        assert!(
            validate_body(&at_origin).is_err(),
            "nothing to measure round-off against"
        );
        assert_eq!(point.triangle_violation(), None);
        let mut asym = good;
        asym.inertia.y_axis.x = 0.5;
        assert!(validate_body(&asym).unwrap_err().1.contains("symmetric"));
    }
}
