//! URDF import: a robot description becomes a [`Scene`] with the same dynamics.
//!
//! plume simulates one body per moving joint, so **fixed joints are welded away**: a
//! link hung from its parent by a fixed joint adds its mass, com and inertia to the
//! nearest ancestor that moves (the parallel-axis theorem), and the joints below it are
//! re-based onto that ancestor. This keeps the dof order and the dynamics of the robot
//! while leaving plume nothing to do for frames that cannot move, and it accepts the
//! massless frames (`tool0`, sensor mounts) URDF files are full of, which plume-core
//! would refuse as bodies of mass 0. Welded links are kept as [`FixedFrame`]s so that a
//! viewer still sees every URDF frame.
//!
//! `floating` joints import as plume's `free` joints and `spherical` ones as ball
//! joints; with `floating_base` the root link itself hangs from the world on a free
//! joint (as Pinocchio's `buildModelFromUrdf(path, JointModelFreeFlyer())` does), so
//! its inertial is simulated. What plume cannot represent is refused, not dropped:
//! `planar` joints. A `<mimic joint multiplier offset>` joint follows its leader
//! exactly ([`plume_core::Mimic`]: it is no degree of freedom, and its `<limit effort>`
//! has no τ to clamp). A revolute or prismatic joint's `<limit lower upper>`
//! is simulated as a stop ([`plume_core::JointLimit`], the default stop), and a 1-dof
//! joint's `<limit effort>` clamps its τ ([`plume_core::EffortLimit`]; `effort="0"`,
//! also what a missing attribute reads as, is no limit). What it reads but does not
//! simulate (velocity limits, friction, the root link's own inertia) is listed in
//! [`Scene::notes`], and
//! so is an inertia no real body has but whose dynamics are defined (principal moments
//! that break the triangle inequality): simulated as given, as Pinocchio does.
//! Visuals, collisions, materials and the `<gazebo>`, `<transmission>` and `<sensor>`
//! extensions are never read (see [`lenient`]), so they cannot make a file
//! unreadable. `continuous` is a revolute joint.
//!
//! The import runs in three steps: `index` checks every joint against the links,
//! `walk` goes down the tree from the root building plume links and welding fixed
//! ones, and plume-core's validation has the last word, its errors placed on the
//! offending `<link>` or `<joint>` element.

use crate::error::{Reporter, SceneError};
use crate::inertia::{express_in, triangle_note, weld};
use crate::lenient;
use crate::shape::Shape;
use crate::toml_scene::placement;
use crate::{FixedFrame, Scene, SceneFormat};
use glam::{DMat3, DVec3};
use plume_core::{
    ArticulationSpec, Body, BuildError, Integrator, Joint, JointLimit, LinkSpec, MimicSpec,
    Placement,
};
use std::collections::HashMap;
use urdf_rs::{JointType, Robot};

/// URDF has no world settings; these are used unless the caller overrides them.
pub const URDF_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];
/// Time step for URDF scenes, s.
pub const URDF_DT: f64 = 1.0 / 240.0;
/// Run length for URDF scenes, s.
pub const URDF_DURATION: f64 = 10.0;

pub(crate) fn parse(file: &str, text: &str, floating_base: bool) -> Result<Scene, SceneError> {
    let raw = Reporter { file, text };
    let readable = lenient::without_unused_elements(text)
        .map_err(|(at, e)| raw.at(at, "robot", format!("not well-formed XML: {e}")))?;
    // Same offsets and lines as `text`, without the elements and comments plume skips.
    let src = Source {
        report: Reporter {
            file,
            text: &readable,
        },
        text: &readable,
    };
    let robot = urdf_rs::read_from_string(&readable)
        .map_err(|e| src.err(0, "robot", format!("not a readable URDF: {e}")))?;
    let index = index(&robot, &src)?;
    let imported = walk(&robot, &index, &src, floating_base)?;
    imported.spec.validate().map_err(|e| match e {
        BuildError::Field {
            link,
            field,
            reason,
        } => {
            let joint_field = field.starts_with("joint")
                || field.starts_with("mimic")
                || ["q", "qd", "damping"].contains(&field);
            let at = match index.parent_joint.get(link.as_str()) {
                Some(&k) if joint_field => src.joint(&robot.joints[k].name),
                _ => src.link(&link),
            };
            src.err(at, format!("link \"{link}\".{field}"), reason)
        }
        BuildError::Empty => src.err(0, "robot", "no moving joint"),
        e @ BuildError::TooLarge { .. } => src.err(0, "robot", e.to_string()),
    })?;

    let Import {
        spec,
        joint_names,
        fixed_frames,
        notes,
    } = imported;
    let shapes = spec
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| Shape::joint_to_com(&l.body, Shape::palette(i)))
        .collect();
    Ok(Scene {
        file: file.to_owned(),
        source: text.to_owned(),
        format: SceneFormat::Urdf,
        gravity: DVec3::from(URDF_GRAVITY),
        dt: URDF_DT,
        duration: URDF_DURATION,
        integrator: Integrator::default(),
        spec,
        joint_names,
        shapes,
        fixed_frames,
        notes,
    })
}

/// The text, for placing errors on elements.
struct Source<'a> {
    report: Reporter<'a>,
    text: &'a str,
}

impl Source<'_> {
    fn err(&self, at: usize, path: impl Into<String>, reason: impl Into<String>) -> SceneError {
        self.report.at(at, path, reason)
    }

    fn link(&self, name: &str) -> usize {
        element_offset(self.text, "link", name)
    }

    fn joint(&self, name: &str) -> usize {
        element_offset(self.text, "joint", name)
    }
}

/// Links by name, the joint above each link, and the root.
struct Index<'r> {
    links: HashMap<&'r str, usize>,
    parent_joint: HashMap<&'r str, usize>,
    root: &'r str,
}

/// Check every joint against the links and find the root: the one link without a
/// parent joint.
fn index<'r>(robot: &'r Robot, src: &Source<'_>) -> Result<Index<'r>, SceneError> {
    let mut links = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if links.insert(l.name.as_str(), i).is_some() {
            return Err(src.err(
                src.link(&l.name),
                format!("link \"{}\"", l.name),
                "duplicate link name",
            ));
        }
    }
    let mut parent_joint = HashMap::new();
    for (k, j) in robot.joints.iter().enumerate() {
        let err = |field: &str, reason: String| {
            src.err(
                src.joint(&j.name),
                format!("joint \"{}\".{field}", j.name),
                reason,
            )
        };
        let unsupported = match j.joint_type {
            JointType::Planar => Some("planar"),
            JointType::Floating
            | JointType::Spherical
            | JointType::Revolute
            | JointType::Continuous
            | JointType::Prismatic
            | JointType::Fixed => None,
        };
        if let Some(kind) = unsupported {
            let known = "plume has revolute, continuous, prismatic, fixed, spherical and floating";
            return Err(err(
                "type",
                format!("{kind} joints are not supported ({known})"),
            ));
        }
        for (role, name) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !links.contains_key(name.as_str()) {
                return Err(err(role, format!("no link \"{name}\"")));
            }
        }
        if parent_joint.insert(j.child.link.as_str(), k).is_some() {
            return Err(err(
                "child",
                format!("link \"{}\" already has a parent joint", j.child.link),
            ));
        }
        if !j
            .origin
            .xyz
            .iter()
            .chain(j.origin.rpy.iter())
            .all(|x| x.is_finite())
        {
            return Err(err("origin", "not finite".into()));
        }
        if !j.axis.xyz.iter().all(|x| x.is_finite()) {
            return Err(err("axis", "not finite".into()));
        }
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|n| !parent_joint.contains_key(n))
        .collect();
    let root = match roots.as_slice() {
        [root] => *root,
        [] => return Err(src.err(0, "robot", "no root link (every link has a parent joint)")),
        _ => {
            return Err(src.err(
                0,
                "robot",
                format!("more than one root link: {}", roots.join(", ")),
            ))
        }
    };
    Ok(Index {
        links,
        parent_joint,
        root,
    })
}

/// What the walk down the tree produces (see [`Scene`] for each field).
struct Import {
    spec: ArticulationSpec,
    joint_names: Vec<String>,
    fixed_frames: Vec<FixedFrame>,
    notes: Vec<String>,
}

/// Where a URDF link's frame lives: on which plume link (`None`: the fixed world) and
/// where in that link's frame.
#[derive(Clone, Copy)]
struct Mount {
    owner: Option<usize>,
    pose: Placement,
}

/// Build the plume links parent-before-child, walking down from the root with each
/// link's children in file order; weld fixed children into their moving ancestor.
fn walk(
    robot: &Robot,
    index: &Index<'_>,
    src: &Source<'_>,
    floating_base: bool,
) -> Result<Import, SceneError> {
    let mut out = Import {
        spec: ArticulationSpec::new(),
        joint_names: Vec::new(),
        fixed_frames: Vec::new(),
        notes: Vec::new(),
    };
    let root = index.root;
    let root_owner = if floating_base {
        // The root moves freely in the world: a plume link of its own.
        let body = link_body(&robot.links[index.links[root]].inertial);
        note_inertia(&mut out.notes, src, root, &body);
        out.spec = out.spec.link(LinkSpec::new(root, body, Joint::free()));
        out.joint_names.push(root.to_owned());
        Some(0)
    } else {
        if robot.links[index.links[root]].inertial.mass.value > 0.0 {
            out.notes.push(format!(
                "root link \"{root}\" is fixed to the world: its inertial is not simulated"
            ));
        }
        None
    };
    let (mut frictional, mut unbounded) = (Vec::new(), Vec::new());
    // (plume link, its URDF joint) of each `<mimic>` joint, resolved once every joint
    // is a link: a leader may come later in the walk.
    let mut mimics: Vec<(usize, &urdf_rs::Joint)> = Vec::new();
    let mut mounts: HashMap<&str, Mount> = HashMap::new();
    mounts.insert(
        root,
        Mount {
            owner: root_owner,
            pose: Placement::IDENTITY,
        },
    );
    let mut stack = vec![root];
    while let Some(parent) = stack.pop() {
        let children: Vec<&urdf_rs::Joint> = robot
            .joints
            .iter()
            .filter(|j| j.parent.link == parent)
            .collect();
        stack.extend(children.iter().rev().map(|j| j.child.link.as_str()));
        for j in children {
            let child = j.child.link.as_str();
            let up = mounts[parent];
            let frame = compose(&up.pose, &placement(j.origin.xyz.0, j.origin.rpy.0));
            let body = link_body(&robot.links[index.links[child]].inertial);
            if !(body.mass.is_finite() && body.com.is_finite() && body.inertia.is_finite()) {
                return Err(src.err(
                    src.link(child),
                    format!("link \"{child}\".inertial"),
                    "not finite",
                ));
            }
            let welded_to_world = j.joint_type == JointType::Fixed && up.owner.is_none();
            if !welded_to_world {
                note_inertia(&mut out.notes, src, child, &body);
            }
            let axis = DVec3::from(j.axis.xyz.0);
            let joint = match j.joint_type {
                JointType::Prismatic => Joint::prismatic(axis),
                JointType::Fixed => {
                    let spec = &mut out.spec;
                    match up.owner {
                        Some(k) => spec.links[k].body = weld(&spec.links[k].body, &express_in(&body, &frame)),
                        None if body.mass > 0.0 => out
                            .notes
                            .push(format!("link \"{child}\" is welded to the world: its inertial is not simulated")),
                        None => {}
                    }
                    mounts.insert(
                        child,
                        Mount {
                            owner: up.owner,
                            pose: frame,
                        },
                    );
                    let parent = up.owner.map(|k| spec.links[k].name.clone());
                    out.fixed_frames.push(FixedFrame {
                        name: child.to_owned(),
                        parent,
                        placement: frame,
                    });
                    continue;
                }
                JointType::Floating => Joint::free(),
                JointType::Spherical => Joint::spherical(),
                _ => Joint::revolute(axis),
            };
            let mut link = LinkSpec::new(
                child,
                body,
                Joint {
                    origin: frame,
                    ..joint
                },
            );
            if let Some(k) = up.owner {
                link = link.parent(out.spec.links[k].name.clone());
            }
            if let Some(d) = &j.dynamics {
                if d.damping != 0.0 {
                    link = link.damping(d.damping);
                }
                if d.friction != 0.0 {
                    frictional.push(j.name.clone());
                }
            }
            // `<limit lower upper>` of a revolute or prismatic joint (a continuous joint
            // has none; both 0, the reader's default, is no range).
            let (lower, upper) = (j.limit.lower, j.limit.upper);
            let ranged = matches!(j.joint_type, JointType::Revolute | JointType::Prismatic);
            if ranged && (lower != 0.0 || upper != 0.0) {
                if lower > upper {
                    return Err(src.err(
                        src.joint(&j.name),
                        format!("joint \"{}\".limit", j.name),
                        format!("lower ({lower}) must be ≤ upper ({upper})"),
                    ));
                }
                link = link.limit(JointLimit::new(lower, upper));
            }
            // `<limit effort>` clamps a 1-dof joint's τ; 0, the reader's default, is none.
            let one_dof = ranged || matches!(j.joint_type, JointType::Continuous);
            if one_dof && j.limit.effort != 0.0 {
                if j.limit.effort.is_nan() || j.limit.effort < 0.0 {
                    return Err(src.err(
                        src.joint(&j.name),
                        format!("joint \"{}\".limit.effort", j.name),
                        format!("must be ≥ 0 (got {})", j.limit.effort),
                    ));
                }
                link = link.effort(j.limit.effort);
            }
            if j.limit.velocity > 0.0 || (!one_dof && j.limit.effort != 0.0) {
                unbounded.push(j.name.clone());
            }
            if j.mimic.is_some() {
                mimics.push((out.spec.links.len(), j));
            }
            mounts.insert(
                child,
                Mount {
                    owner: Some(out.spec.links.len()),
                    pose: Placement::IDENTITY,
                },
            );
            out.spec.links.push(link);
            out.joint_names.push(j.name.clone());
        }
    }
    if let Some(lost) = robot
        .links
        .iter()
        .find(|l| !mounts.contains_key(l.name.as_str()))
    {
        let name = &lost.name;
        return Err(src.err(
            src.link(name),
            format!("link \"{name}\""),
            "not connected to the root link",
        ));
    }
    if out.spec.links.is_empty() {
        return Err(src.err(
            0,
            "robot",
            "no revolute, continuous or prismatic joint: nothing moves",
        ));
    }
    for (k, j) in mimics {
        let m = j.mimic.as_ref().expect("only mimic joints are listed");
        let err = |field: &str, reason: String| {
            src.err(
                src.joint(&j.name),
                format!("joint \"{}\".mimic.{field}", j.name),
                reason,
            )
        };
        // The leader's plume link: the child link of the URDF joint it names.
        let leader = match out.joint_names.iter().position(|n| *n == m.joint) {
            Some(at) => out.spec.links[at].name.clone(),
            None if robot.joints.iter().any(|o| o.name == m.joint) => {
                let reason = format!(
                    "\"{}\" is a fixed joint (welded away): nothing to follow",
                    m.joint
                );
                return Err(err("joint", reason));
            }
            None => return Err(err("joint", format!("no joint \"{}\"", m.joint))),
        };
        let link = &mut out.spec.links[k];
        // A follower applies no τ of its own, so its effort limit has nothing to clamp.
        link.effort = None;
        link.mimic = Some(MimicSpec {
            joint: leader,
            multiplier: m.multiplier.unwrap_or(1.0),
            offset: m.offset.unwrap_or(0.0),
        });
    }
    if !unbounded.is_empty() {
        out.notes.push(format!(
            "velocity limits, and effort limits of floating and spherical joints, are not simulated ({})",
            unbounded.join(", ")
        ));
    }
    if !frictional.is_empty() {
        out.notes.push(format!(
            "joint friction is not simulated ({})",
            frictional.join(", ")
        ));
    }
    Ok(out)
}

/// Note a simulated link's own inertial (before any welding) when no real body has
/// it: principal moments that break the triangle inequality (simulated as given, as
/// Pinocchio does), or a negative one (plume-core refuses the welded total that is
/// simulated when that total has one too).
fn note_inertia(notes: &mut Vec<String>, src: &Source<'_>, link: &str, body: &Body) {
    let reason = if let Some([l1, l2, l3]) = body.negative_moment() {
        format!("principal moments {l1:.4e}, {l2:.4e}, {l3:.4e} include a negative one, which no real body has (simulated as part of a welded total that has none)")
    } else if let Some(moments) = body.triangle_violation() {
        triangle_note(moments)
    } else {
        return;
    };
    let at = src.link(link);
    let note = src.err(at, format!("link \"{link}\".inertial"), reason);
    notes.push(note.into_note());
}

/// A URDF `<inertial>` in its link's frame: the com at the inertial origin, the
/// inertia (given in the inertial frame) turned into link axes.
fn link_body(inertial: &urdf_rs::Inertial) -> Body {
    let i = &inertial.inertia;
    let entries = [i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz];
    let local = Body::from_entries(inertial.mass.value, DVec3::ZERO, entries);
    let frame = placement(inertial.origin.xyz.0, inertial.origin.rpy.0);
    if frame.rotation == DMat3::IDENTITY {
        Body {
            com: frame.translation,
            ..local
        }
    } else {
        express_in(&local, &frame)
    }
}

/// `outer · inner`: the pose of a frame placed by `inner` inside a frame placed by
/// `outer`. Exact when `outer` is the identity (the common case), so that a URDF
/// robot without fixed joints reproduces its TOML twin bit for bit.
fn compose(outer: &Placement, inner: &Placement) -> Placement {
    if *outer == Placement::IDENTITY {
        return *inner;
    }
    Placement {
        rotation: outer.rotation * inner.rotation,
        translation: outer.translation + outer.rotation * inner.translation,
    }
}

/// Byte offset of the `<tag name="…">` element, or 0 when it cannot be found.
fn element_offset(text: &str, tag: &str, name: &str) -> usize {
    let open = format!("<{tag}");
    let quoted = [format!("name=\"{name}\""), format!("name='{name}'")];
    let mut from = 0;
    while let Some(found) = text[from..].find(&open) {
        let start = from + found;
        let rest = &text[start + open.len()..];
        let head = &rest[..rest.find('>').unwrap_or(rest.len())];
        let is_tag = rest.starts_with(char::is_whitespace);
        if is_tag && quoted.iter().any(|q| head.contains(q.as_str())) {
            return start;
        }
        from = start + open.len();
    }
    0
}
