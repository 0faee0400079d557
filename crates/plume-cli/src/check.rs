//! `plume check`: validate a scene and show what plume made of it — the articulation
//! tree, the dof count, and which components the links carry (plume stores an optional
//! component, and runs its code, only where a scene uses it).

use crate::{LoadArgs, EXIT_BAD_INPUT};
use plume_core::components::{
    Body, ChainSlot, EffortLimit, JointAcceleration, JointArmature, JointDamping, JointForce,
    JointLimit, JointPosition, JointSpring, JointVelocity, LinkName, Member, Mimic,
    MultiJointState, ParentLink,
};
use plume_core::ecs::Component;
use plume_core::{ArticulationId, Joint, JointKind, LinkSpec, World};
use plume_scene::Scene;
use std::path::Path;

pub fn check(path: &Path, load: &LoadArgs) -> u8 {
    let scene = match load.load(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    let (mut world, id) = match scene.build() {
        Ok(w) => w,
        Err(e) => {
            eprintln!("error: {}: {e}", scene.file);
            return EXIT_BAD_INPUT;
        }
    };
    print!("{}", report(&scene, &mut world, id));
    0
}

/// The whole `check` report.
fn report(scene: &Scene, world: &mut World, id: ArticulationId) -> String {
    let g = scene.gravity;
    let mut out = format!("{}: valid {} scene\n", scene.file, scene.format.name());
    out += &format!(
        "world: gravity [{}, {}, {}] m/s², dt {} s, duration {} s, integrator {}\n",
        g.x,
        g.y,
        g.z,
        scene.dt,
        scene.duration,
        scene.integrator.name()
    );
    let links = scene.links();
    out += &format!(
        "articulation: {} links, {} dof\n",
        links.len(),
        world.dof(id)
    );
    out += "world\n";
    tree(&mut out, scene, None, "");
    for f in &scene.fixed_frames {
        let parent = f.parent.as_deref().unwrap_or("world");
        out += &format!("welded frame: {} on {parent} (a fixed joint: its mass and inertia, if any, are lumped into {parent})\n", f.name);
    }
    out += "components:\n";
    out += &components(world, id);
    for note in &scene.notes {
        out += &format!("note: {note}\n");
    }
    out
}

/// The links below `parent` (`None`: the world), one line each, indented as a tree.
fn tree(out: &mut String, scene: &Scene, parent: Option<&str>, indent: &str) {
    let links = scene.links();
    let children: Vec<(usize, &LinkSpec)> = links
        .iter()
        .enumerate()
        .filter(|(_, l)| l.parent.as_deref() == parent)
        .collect();
    for (n, (i, l)) in children.iter().enumerate() {
        let last = n + 1 == children.len();
        let label = if scene.joint_names[*i] == l.name {
            String::new()
        } else {
            format!(" (joint \"{}\")", scene.joint_names[*i])
        };
        *out += &format!(
            "{indent}{} {}{label}: {}\n",
            if last { "└─" } else { "├─" },
            l.name,
            describe(l)
        );
        let deeper = format!("{indent}{}", if last { "   " } else { "│  " });
        tree(out, scene, Some(&l.name), &deeper);
    }
}

/// A coordinate list as the scene wrote it: one number, or `[a, b, …]`.
fn coords(v: &[f64], default: &str) -> String {
    match v {
        [] => default.to_owned(),
        [x] => x.to_string(),
        v => format!(
            "[{}]",
            v.iter().map(f64::to_string).collect::<Vec<_>>().join(", ")
        ),
    }
}

fn describe(l: &LinkSpec) -> String {
    let Joint { kind, axis, .. } = l.joint;
    let mut s = match kind {
        JointKind::Fixed => "fixed".to_owned(),
        JointKind::Spherical | JointKind::Free => format!(
            "{}, q = {}, qd = {}",
            kind.name(),
            coords(&l.q, "identity"),
            coords(&l.qd, "0")
        ),
        k => format!(
            "{} about [{}, {}, {}], q = {}, qd = {}",
            k.name(),
            axis.x,
            axis.y,
            axis.z,
            coords(&l.q, "0"),
            coords(&l.qd, "0")
        ),
    };
    s += &format!(", mass {} kg", l.body.mass);
    if let Some(t) = &l.tau {
        s += &format!(", tau {}", coords(t, "0"));
    }
    if let Some(c) = &l.damping {
        s += &format!(", damping {}", coords(c, "0"));
    }
    if let Some(e) = &l.external {
        s += &format!(
            ", external force {} N, torque {} N·m at {} m",
            e.force, e.torque, e.point
        );
    }
    if let Some(sp) = l.spring {
        s += &format!(", spring {} about {}", sp.stiffness, sp.rest);
    }
    if let Some(a) = l.armature {
        s += &format!(", armature {a}");
    }
    if let Some(lim) = l.limit {
        s += &format!(", limits [{}, {}]", lim.lower, lim.upper);
        if let Some(k) = lim.stiffness {
            s += &format!(" (stop stiffness {k})");
        }
        if let Some(b) = lim.damping {
            s += &format!(" (stop damping {b})");
        }
    }
    if let Some(e) = l.effort {
        s += &format!(", effort ≤ {e}");
    }
    if let Some(m) = &l.mimic {
        s += &format!(
            ", mimics {} (q = {}·q_{} + {}; no dof)",
            m.joint, m.multiplier, m.joint, m.offset
        );
    }
    s
}

/// One line per component type: on how many of the articulation's links it is stored.
fn components(world: &mut World, id: ArticulationId) -> String {
    let rows = [
        ("LinkName", holders::<LinkName>(world, id)),
        ("Body", holders::<Body>(world, id)),
        ("Joint", holders::<Joint>(world, id)),
        ("ParentLink", holders::<ParentLink>(world, id)),
        ("Member", holders::<Member>(world, id)),
        ("ChainSlot", holders::<ChainSlot>(world, id)),
        ("JointPosition", holders::<JointPosition>(world, id)),
        ("JointVelocity", holders::<JointVelocity>(world, id)),
        ("JointAcceleration", holders::<JointAcceleration>(world, id)),
        ("MultiJointState", holders::<MultiJointState>(world, id)),
        ("JointForce", holders::<JointForce>(world, id)),
        ("JointDamping", holders::<JointDamping>(world, id)),
        ("JointSpring", holders::<JointSpring>(world, id)),
        ("JointArmature", holders::<JointArmature>(world, id)),
        ("JointLimit", holders::<JointLimit>(world, id)),
        ("EffortLimit", holders::<EffortLimit>(world, id)),
        ("Mimic", holders::<Mimic>(world, id)),
    ];
    let all = world.links(id).len();
    let mut out = String::new();
    for (name, on) in rows {
        let which = match on.len() {
            0 => "none".to_owned(),
            n if n == all => "every link".to_owned(),
            _ => on.join(", "),
        };
        out += &format!("  {name:<18} {:>3}  {which}\n", on.len());
    }
    out
}

/// The names of the articulation's links that carry a `T`.
fn holders<T: Component>(world: &mut World, id: ArticulationId) -> Vec<String> {
    let links = world.links(id).to_vec();
    let reg = world.registry();
    links
        .iter()
        .filter(|&&e| reg.has::<T>(e))
        .map(|&e| {
            reg.get::<LinkName>(e)
                .map_or(String::new(), |n| n.0.clone())
        })
        .collect()
}
