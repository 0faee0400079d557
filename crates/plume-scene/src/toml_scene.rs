//! TOML scene files: parse, check, and turn into a [`Scene`].
//!
//! Checks run in the order a reader would fix them, and the first failure is reported
//! with its line: TOML syntax; NaN or infinite numbers (TOML allows `nan` and `inf`);
//! the shape of the document (unknown keys, missing fields, wrong types — serde with
//! `deny_unknown_fields`); the `[world]` table; things only the file format knows about
//! (the reserved parent name `world`, duplicate names, axes, springs, shapes); and last
//! plume-core's own [`ArticulationSpec::validate`], whose `link.field` answer is mapped
//! back to the key in the file.

use crate::error::{Reporter, SceneError};
use crate::inertia::triangle_note;
use crate::locate::{key, Doc, Seg};
use crate::shape::{Shape, ShapeKind};
use crate::{integrator_names, Scene, SceneFormat};
use glam::{DMat3, DVec3};
use plume_core::{
    ArticulationSpec, Body, BuildError, Joint, JointLimit, JointSpring, LinkSpec, MimicSpec,
    Placement,
};
use serde::Deserialize;
use std::collections::HashSet;
use toml::de::DeTable;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    world: RawWorld,
    #[serde(default)]
    link: Vec<RawLink>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWorld {
    gravity: [f64; 3],
    dt: f64,
    duration: f64,
    integrator: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLink {
    name: String,
    parent: String,
    mass: f64,
    com: [f64; 3],
    inertia: [f64; 6],
    joint: RawJoint,
    shape: Option<RawShape>,
    external: Option<RawExternal>,
}

/// `[link.external]`: a force and torque held in the world frame, the force acting at
/// `point` in the link frame (default: the centre of mass).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExternal {
    #[serde(default)]
    force: [f64; 3],
    #[serde(default)]
    torque: [f64; 3],
    point: Option<[f64; 3]>,
}

#[derive(Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum RawKind {
    Revolute,
    Prismatic,
    Fixed,
    Spherical,
    Free,
}

/// A joint coordinate list: one number (1-dof joints, or a damping for every dof)
/// or an array.
#[derive(Clone, Deserialize)]
#[serde(untagged)]
enum RawCoords {
    One(f64),
    Many(Vec<f64>),
}

impl RawCoords {
    fn to_vec(&self) -> Vec<f64> {
        match self {
            RawCoords::One(x) => vec![*x],
            RawCoords::Many(v) => v.clone(),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoint {
    #[serde(rename = "type")]
    kind: RawKind,
    axis: Option<[f64; 3]>,
    #[serde(default)]
    xyz: [f64; 3],
    #[serde(default)]
    rpy: [f64; 3],
    q: Option<RawCoords>,
    qd: Option<RawCoords>,
    tau: Option<RawCoords>,
    damping: Option<RawCoords>,
    stiffness: Option<f64>,
    rest: Option<f64>,
    armature: Option<f64>,
    lower: Option<f64>,
    upper: Option<f64>,
    limit_stiffness: Option<f64>,
    limit_damping: Option<f64>,
    effort: Option<f64>,
    mimic: Option<RawMimic>,
}

/// `mimic = { joint = "finger0", multiplier = 1.0, offset = 0.0 }`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMimic {
    joint: String,
    #[serde(default = "one")]
    multiplier: f64,
    #[serde(default)]
    offset: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawShape {
    #[serde(rename = "box")]
    cuboid: Option<[f64; 3]>,
    capsule: Option<RawCapsule>,
    xyz: Option<[f64; 3]>,
    rpy: Option<[f64; 3]>,
    color: Option<[f64; 4]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCapsule {
    radius: f64,
    length: f64,
}

/// The world frame's name, which no link may take.
const WORLD: &str = "world";

/// Parse and check a TOML scene; `file` names it in errors.
pub(crate) fn parse(file: &str, text: &str) -> Result<Scene, SceneError> {
    let report = Reporter { file, text };
    let root = DeTable::parse(text).map_err(|e| {
        let at = e.span().map_or(0, |s| s.start);
        report.at(at, "(syntax)", first_line(e.message()))
    })?;
    let doc = Doc::new(root);
    let ctx = Ctx { report, doc: &doc };

    if let Some((path, span, value)) = doc.non_finite().into_iter().next() {
        return Err(report.at(
            span.start,
            doc.display(&path),
            format!("not finite ({value})"),
        ));
    }
    let raw =
        RawScene::deserialize(toml::de::Deserializer::from(doc.root().clone())).map_err(|e| {
            let at = e.span().map_or(0, |s| s.start);
            report.at(at, doc.display(&doc.path_at(at)), first_line(e.message()))
        })?;

    let w = &raw.world;
    let world_err = |field: &str, reason: String| ctx.err(&[key("world"), key(field)], reason);
    if w.dt <= 0.0 {
        return Err(world_err("dt", format!("must be > 0 (got {})", w.dt)));
    }
    if w.duration <= 0.0 {
        return Err(world_err(
            "duration",
            format!("must be > 0 (got {})", w.duration),
        ));
    }
    let integrator = match &w.integrator {
        None => plume_core::Integrator::default(),
        Some(name) => plume_core::Integrator::from_name(name).ok_or_else(|| {
            world_err(
                "integrator",
                format!(
                    "unknown integrator \"{name}\" (known: {})",
                    integrator_names()
                ),
            )
        })?,
    };
    if raw.link.is_empty() {
        return Err(ctx.err(&[key("link")], "a scene needs at least one [[link]]".into()));
    }

    let mut names = HashSet::new();
    let mut spec = ArticulationSpec::new();
    let mut shapes = Vec::with_capacity(raw.link.len());
    for (i, l) in raw.link.iter().enumerate() {
        let at = |rest: &[&str]| {
            let mut p = vec![key("link"), Seg::Index(i)];
            p.extend(rest.iter().map(|k| key(k)));
            p
        };
        if l.name == WORLD {
            return Err(ctx.err(
                &at(&["name"]),
                "\"world\" names the fixed base; pick another".into(),
            ));
        }
        if !names.insert(l.name.as_str()) {
            return Err(ctx.err(&at(&["name"]), "duplicate link name".into()));
        }
        let (spec_link, shape) =
            link_spec(l, i).map_err(|(field, reason)| ctx.err(&at(&field), reason))?;
        spec = spec.link(spec_link);
        shapes.push(shape);
    }
    spec.validate().map_err(|e| ctx.core_err(&raw, e))?;
    let notes = spec
        .links
        .iter()
        .enumerate()
        .filter_map(|(i, l)| {
            let moments = l.body.triangle_violation()?;
            let at = [key("link"), Seg::Index(i), key("inertia")];
            Some(ctx.err(&at, triangle_note(moments)).into_note())
        })
        .collect();

    Ok(Scene {
        file: file.to_owned(),
        source: text.to_owned(),
        format: SceneFormat::Toml,
        gravity: DVec3::from(w.gravity),
        dt: w.dt,
        duration: w.duration,
        integrator,
        joint_names: raw.link.iter().map(|l| l.name.clone()).collect(),
        spec,
        shapes,
        fixed_frames: Vec::new(),
        notes,
    })
}

struct Ctx<'a> {
    report: Reporter<'a>,
    doc: &'a Doc<'a>,
}

impl Ctx<'_> {
    fn err(&self, path: &[Seg], reason: String) -> SceneError {
        let span = self.doc.span_or_parent(path);
        self.report.at(span.start, self.doc.display(path), reason)
    }

    /// Map plume-core's `link "x".field` back to the key in the file.
    fn core_err(&self, raw: &RawScene, e: BuildError) -> SceneError {
        match e {
            BuildError::Field {
                link,
                field,
                reason,
            } => {
                let i = raw.link.iter().position(|l| l.name == link).unwrap_or(0);
                let mut path = vec![key("link"), Seg::Index(i)];
                path.extend(toml_path(field, &raw.link[i]));
                self.err(&path, reason)
            }
            BuildError::Empty => {
                self.err(&[key("link")], "a scene needs at least one [[link]]".into())
            }
            e @ BuildError::TooLarge { .. } => self.err(&[key("link")], e.to_string()),
        }
    }
}

/// Where in a `[[link]]` table plume-core's field lives.
fn toml_path(field: &str, l: &RawLink) -> Vec<Seg> {
    match field {
        "q" | "qd" | "tau" | "damping" | "stiffness" | "rest" | "armature" | "lower" | "upper"
        | "limit_stiffness" | "limit_damping" | "effort" => vec![key("joint"), key(field)],
        "spring" => vec![key("joint"), key("stiffness")],
        f if f.starts_with("mimic") => std::iter::once("joint")
            .chain(f.split('.'))
            .map(key)
            .collect(),
        "limit" => {
            let k = if l.joint.lower.is_some() {
                "lower"
            } else {
                "upper"
            };
            vec![key("joint"), key(k)]
        }
        "external.force" | "external.torque" | "external.point" => {
            field.split('.').map(key).collect()
        }
        "joint.origin" => {
            let k = if l.joint.rpy != [0.0; 3] {
                "rpy"
            } else {
                "xyz"
            };
            vec![key("joint"), key(k)]
        }
        other => other.split('.').map(key).collect(),
    }
}

type FieldErr = (Vec<&'static str>, String);

/// One `[[link]]` as plume-core's [`LinkSpec`], and its display shape.
fn link_spec(l: &RawLink, index: usize) -> Result<(LinkSpec, Shape), FieldErr> {
    let j = &l.joint;
    let joint = match (j.kind, j.axis) {
        (RawKind::Fixed, None) => Joint::fixed(),
        (RawKind::Fixed, Some(_)) => {
            return Err((vec!["joint", "axis"], "a fixed joint has no axis".into()))
        }
        (RawKind::Spherical, None) => Joint::spherical(),
        (RawKind::Free, None) => Joint::free(),
        (RawKind::Spherical | RawKind::Free, Some(_)) => {
            return Err((
                vec!["joint", "axis"],
                "a spherical or free joint has no axis".into(),
            ))
        }
        (_, None) => return Err((vec!["joint"], "missing field `axis`".into())),
        (RawKind::Revolute, Some(a)) => Joint::revolute(DVec3::from(a)),
        (RawKind::Prismatic, Some(a)) => Joint::prismatic(DVec3::from(a)),
    };
    let joint = Joint {
        origin: placement(j.xyz, j.rpy),
        ..joint
    };
    let body = Body::from_entries(l.mass, DVec3::from(l.com), l.inertia);
    let mut link = LinkSpec::new(&l.name, body, joint);
    link.q = j.q.as_ref().map_or(Vec::new(), RawCoords::to_vec);
    link.qd = j.qd.as_ref().map_or(Vec::new(), RawCoords::to_vec);
    if l.parent != WORLD {
        link = link.parent(&l.parent);
    }
    link.tau = j.tau.as_ref().map(RawCoords::to_vec);
    link.damping = j.damping.as_ref().map(RawCoords::to_vec);
    if let Some(e) = &l.external {
        link = link.external(e.force.into(), e.torque.into(), e.point.map(DVec3::from));
    }
    link.armature = j.armature;
    link.effort = j.effort;
    link.mimic = j.mimic.as_ref().map(|m| MimicSpec {
        joint: m.joint.clone(),
        multiplier: m.multiplier,
        offset: m.offset,
    });
    link.spring = match (j.stiffness, j.rest) {
        (Some(stiffness), rest) => Some(JointSpring {
            stiffness,
            rest: rest.unwrap_or(0.0),
        }),
        (None, Some(_)) => return Err((vec!["joint", "rest"], "rest without stiffness".into())),
        (None, None) => None,
    };
    link.limit = match (j.lower, j.upper) {
        (None, None) => {
            if let Some(k) = [
                ("limit_stiffness", j.limit_stiffness),
                ("limit_damping", j.limit_damping),
            ]
            .iter()
            .find_map(|(k, v)| v.map(|_| *k))
            {
                return Err((vec!["joint", k], format!("{k} without lower or upper")));
            }
            None
        }
        (lower, upper) => Some(
            JointLimit::new(
                lower.unwrap_or(f64::NEG_INFINITY),
                upper.unwrap_or(f64::INFINITY),
            )
            .with_stop(j.limit_stiffness, j.limit_damping),
        ),
    };
    let shape = match &l.shape {
        None => Shape::joint_to_com(&body, Shape::palette(index)),
        Some(s) => shape(s, &body, index)?,
    };
    Ok((link, shape))
}

/// URDF `<origin xyz rpy>` as a placement; exactly the identity rotation when rpy = 0.
pub(crate) fn placement(xyz: [f64; 3], rpy: [f64; 3]) -> Placement {
    if rpy == [0.0; 3] {
        Placement {
            rotation: DMat3::IDENTITY,
            translation: DVec3::from(xyz),
        }
    } else {
        Placement::from_xyz_rpy(DVec3::from(xyz), DVec3::from(rpy))
    }
}

fn shape(s: &RawShape, body: &Body, index: usize) -> Result<Shape, FieldErr> {
    let kind = match (&s.cuboid, &s.capsule) {
        (Some(size), None) => {
            if size.iter().any(|&x| x <= 0.0) {
                return Err((
                    vec!["shape", "box"],
                    format!("every edge must be > 0 (got {size:?})"),
                ));
            }
            ShapeKind::Box {
                size: DVec3::from(*size),
            }
        }
        (None, Some(c)) => {
            if c.radius <= 0.0 {
                return Err((
                    vec!["shape", "capsule"],
                    format!("radius must be > 0 (got {})", c.radius),
                ));
            }
            if c.length < 0.0 {
                return Err((
                    vec!["shape", "capsule"],
                    format!("length must be ≥ 0 (got {})", c.length),
                ));
            }
            ShapeKind::Capsule {
                radius: c.radius,
                length: c.length,
            }
        }
        (Some(_), Some(_)) => {
            return Err((
                vec!["shape"],
                "give either `box` or `capsule`, not both".into(),
            ))
        }
        (None, None) => {
            return Err((
                vec!["shape"],
                "needs `box = [x, y, z]` or `capsule = { radius, length }`".into(),
            ))
        }
    };
    let color = s.color.unwrap_or(Shape::palette(index));
    if color.iter().any(|c| !(0.0..=1.0).contains(c)) {
        return Err((
            vec!["shape", "color"],
            format!("each of r, g, b, a must be in [0, 1] (got {color:?})"),
        ));
    }
    let xyz = s.xyz.unwrap_or(body.com.to_array());
    let pose = placement(xyz, s.rpy.unwrap_or([0.0; 3]));
    Ok(Shape { kind, pose, color })
}

/// toml's messages can run over several lines; keep the first.
fn first_line(message: &str) -> String {
    message.lines().next().unwrap_or(message).trim().to_owned()
}
