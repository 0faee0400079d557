//! URDF import: `scenes/arm.urdf` against the same robot written by hand as TOML
//! (`tests/fixtures/arm_twin.toml`, its welded inertia computed in Python), and every
//! unsupported feature refused with the joint's line.

use plume_core::Placement;
use plume_scene::{Scene, SceneError};
use std::path::Path;

fn load(rel: &str) -> Scene {
    Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).unwrap_or_else(|e| panic!("{e}"))
}

// Round-off between two computations of the same welded inertia (a few products and
// sums of O(0.01) numbers in a different order): far below 1e-15 in absolute terms.
const WELD_TOL: f64 = 1e-15;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn the_urdf_arm_is_its_toml_twin() {
    let urdf = load("../../scenes/arm.urdf");
    let twin = load("tests/fixtures/arm_twin.toml");
    assert_eq!(urdf.gravity, twin.gravity);
    assert_eq!(urdf.dt, twin.dt);
    assert_eq!(urdf.spec.links.len(), twin.spec.links.len());
    for (u, t) in urdf.spec.links.iter().zip(&twin.spec.links) {
        assert_eq!(u.name, t.name);
        assert_eq!(u.parent, t.parent, "{}", u.name);
        assert_eq!(u.joint.kind, t.joint.kind, "{}", u.name);
        assert_eq!(u.joint.axis, t.joint.axis, "{}", u.name);
        assert_eq!(
            u.joint.origin.rotation, t.joint.origin.rotation,
            "{}",
            u.name
        );
        assert!(
            (u.joint.origin.translation - t.joint.origin.translation)
                .abs()
                .max_element()
                <= WELD_TOL,
            "{}",
            u.name
        );
        assert_eq!(u.body.mass, t.body.mass, "{}", u.name);
        assert!(
            (u.body.com - t.body.com).abs().max_element() <= WELD_TOL,
            "{}",
            u.name
        );
        let (ui, ti) = (
            u.body.inertia.to_cols_array(),
            t.body.inertia.to_cols_array(),
        );
        assert!(
            ui.iter().zip(ti).all(|(a, b)| close(*a, b, WELD_TOL)),
            "{}: {ui:?} vs {ti:?}",
            u.name
        );
        assert_eq!(u.damping, t.damping, "{}", u.name);
        assert_eq!(u.limit, t.limit, "{}", u.name);
        assert_eq!(u.effort, t.effort, "{}", u.name);
    }

    let (mut a, ia) = urdf.build().unwrap();
    let (mut b, ib) = twin.build().unwrap();
    for _ in 0..240 {
        a.step(urdf.dt).unwrap();
        b.step(twin.dt).unwrap();
    }
    // 1e-15 differences in the inputs, carried through one second of a swinging arm,
    // stay many orders of magnitude below this.
    for (x, y) in a.q(ia).iter().zip(b.q(ib)) {
        assert!(close(*x, y, 1e-10), "{:?} vs {:?}", a.q(ia), b.q(ib));
    }
}

#[test]
fn welded_links_stay_visible_and_unsimulated_features_are_noted() {
    let urdf = load("../../scenes/arm.urdf");
    assert_eq!(
        urdf.joint_names,
        ["base_yaw", "shoulder", "elbow", "finger_slide"]
    );
    let frames: Vec<(&str, Option<&str>, f64)> = urdf
        .fixed_frames
        .iter()
        .map(|f| {
            (
                f.name.as_str(),
                f.parent.as_deref(),
                f.placement.translation.z,
            )
        })
        .collect();
    assert_eq!(
        frames,
        [
            ("hand", Some("forearm"), 0.3),
            ("tool0", Some("forearm"), 0.4)
        ]
    );
    let notes = urdf.notes.join("\n");
    assert!(notes.contains("base_link"), "{notes}");
    assert!(
        notes.contains("velocity limits, and effort limits of floating and spherical joints, are not simulated (base_yaw, shoulder, finger_slide)"),
        "{notes}"
    );
    assert!(
        notes.contains("friction is not simulated (elbow)"),
        "{notes}"
    );
}

const TWO_LINKS: &str = r#"<robot name="r">
  <link name="base"/>
  <link name="arm">
    <inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <axis xyz="0 0 1"/>
  </joint>
</robot>
"#;

fn refused(text: &str, marker: &str, path: &str, reason: &str) {
    let err = Scene::from_urdf_str("robot.urdf", text).expect_err(marker);
    let line = 1 + text[..text.find(marker).expect(marker)]
        .matches('\n')
        .count();
    let SceneError::Invalid {
        line: got_line,
        path: got_path,
        reason: got_reason,
        ..
    } = &err
    else {
        panic!("{err}")
    };
    assert_eq!(got_path, path, "{err}");
    assert_eq!(*got_line, line, "{err}");
    assert!(got_reason.contains(reason), "{err}");
}

#[test]
fn a_plain_urdf_imports() {
    let s = Scene::from_urdf_str("robot.urdf", TWO_LINKS).unwrap();
    assert_eq!(s.spec.links.len(), 1);
    assert_eq!(s.spec.links[0].joint.origin, Placement::IDENTITY);
    assert!(s.notes.is_empty(), "{:?}", s.notes);
}

#[test]
fn floating_and_spherical_joints_import_and_a_floating_base_frees_the_root() {
    use plume_core::JointKind;
    for (kind, want) in [
        ("floating", JointKind::Free),
        ("spherical", JointKind::Spherical),
    ] {
        let text = TWO_LINKS.replace("type=\"revolute\"", &format!("type=\"{kind}\""));
        let s = Scene::from_urdf_str("robot.urdf", &text).unwrap();
        assert_eq!(s.spec.links[0].joint.kind, want, "{kind}");
    }
    // The root link on a free joint, its inertial simulated, the arm below it.
    let heavy_base = TWO_LINKS.replace(
        "<link name=\"base\"/>",
        "<link name=\"base\"><inertial><mass value=\"3\"/><inertia ixx=\"0.1\" iyy=\"0.1\" izz=\"0.1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>",
    );
    let s = Scene::from_urdf_str_floating("robot.urdf", &heavy_base).unwrap();
    let kinds: Vec<_> = s.spec.links.iter().map(|l| l.joint.kind).collect();
    assert_eq!(kinds, [JointKind::Free, JointKind::Revolute]);
    assert_eq!(s.spec.links[0].body.mass, 3.0);
    assert_eq!(s.spec.links[1].parent.as_deref(), Some("base"));
    assert!(
        s.notes.iter().all(|n| !n.contains("root link")),
        "{:?}",
        s.notes
    );
    let (world, id) = s.build().unwrap();
    assert_eq!((world.nq(id), world.nv(id)), (8, 7));
}

#[test]
fn a_joint_range_is_simulated_and_a_reversed_one_refused() {
    let limited = TWO_LINKS.replace(
        "<axis xyz=\"0 0 1\"/>",
        "<axis xyz=\"0 0 1\"/><limit lower=\"-0.5\" upper=\"1.5\" effort=\"3\" velocity=\"2\"/>",
    );
    let scene = Scene::from_urdf_str("robot.urdf", &limited).unwrap();
    assert_eq!(
        scene.spec.links[0].limit,
        Some(plume_core::JointLimit::new(-0.5, 1.5))
    );
    assert!(scene
        .notes
        .iter()
        .any(|n| n
            .contains("effort limits of floating and spherical joints, are not simulated (j1)")));
    assert_eq!(scene.spec.links[0].effort, Some(3.0));
    // A continuous joint has no range, whatever its <limit> says.
    let continuous = limited.replace("type=\"revolute\"", "type=\"continuous\"");
    let scene = Scene::from_urdf_str("robot.urdf", &continuous).unwrap();
    assert_eq!(scene.spec.links[0].limit, None);
    // ... but its effort limit holds; effort="0" (what a missing attribute reads as) is none.
    assert_eq!(scene.spec.links[0].effort, Some(3.0));
    let zero = limited.replace("effort=\"3\"", "effort=\"0\"");
    let scene = Scene::from_urdf_str("robot.urdf", &zero).unwrap();
    assert_eq!(scene.spec.links[0].effort, None);
    refused(
        &limited.replace("effort=\"3\"", "effort=\"-3\""),
        "<joint",
        "joint \"j1\".limit.effort",
        "must be ≥ 0 (got -3)",
    );
    let reversed = limited.replace(
        "lower=\"-0.5\" upper=\"1.5\"",
        "lower=\"1.5\" upper=\"-0.5\"",
    );
    refused(
        &reversed,
        "<joint",
        "joint \"j1\".limit",
        "lower (1.5) must be ≤ upper (-0.5)",
    );
}

#[test]
fn unsupported_joints_are_refused_not_dropped() {
    let planar = TWO_LINKS.replace("type=\"revolute\"", "type=\"planar\"");
    refused(
        &planar,
        "<joint",
        "joint \"j1\".type",
        "planar joints are not supported",
    );
}

/// A revolute wrist with two prismatic fingers, the second a mimic of the first, and a
/// welded tool frame.
const GRIPPER: &str = r#"<robot name="g">
  <link name="base"/>
  <link name="palm">
    <inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="tool"/>
  <link name="left">
    <inertial><mass value="0.1"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="right">
    <inertial><mass value="0.1"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="base"/><child link="palm"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="palm"/><child link="tool"/>
  </joint>
  <joint name="right_slide" type="prismatic">
    <parent link="palm"/><child link="right"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
    <mimic joint="left_slide" multiplier="-1" offset="0.01"/>
  </joint>
  <joint name="left_slide" type="prismatic">
    <parent link="palm"/><child link="left"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
</robot>
"#;

#[test]
fn mimic_joints_import_as_followers_of_their_leaders() {
    let s = Scene::from_urdf_str("gripper.urdf", GRIPPER).unwrap();
    let right = s.spec.links.iter().find(|l| l.name == "right").unwrap();
    let mimic = right.mimic.as_ref().expect("a follower");
    // The leader, listed after it in the file, is named by its plume link.
    assert_eq!(
        (mimic.joint.as_str(), mimic.multiplier, mimic.offset),
        ("left", -1.0, 0.01)
    );
    assert_eq!(
        right.effort, None,
        "a follower's effort limit has no τ to clamp"
    );
    assert!(
        right.limit.is_some(),
        "its range is kept: its stop acts through the leader"
    );
    let defaults = GRIPPER.replace(r#" multiplier="-1" offset="0.01""#, "");
    let s = Scene::from_urdf_str("gripper.urdf", &defaults).unwrap();
    let right = s.spec.links.iter().find(|l| l.name == "right").unwrap();
    let m = right.mimic.as_ref().unwrap();
    assert_eq!((m.multiplier, m.offset), (1.0, 0.0));
    let (world, id) = s.build().unwrap();
    assert_eq!(world.dof_names(id), ["palm", "left"]);
}

#[test]
fn bad_mimic_joints_are_refused_with_their_line() {
    let unknown = GRIPPER.replace(r#"joint="left_slide""#, r#"joint="thumb""#);
    refused(
        &unknown,
        r#"<joint name="right_slide""#,
        "joint \"right_slide\".mimic.joint",
        "no joint \"thumb\"",
    );
    let welded = GRIPPER.replace(r#"joint="left_slide""#, r#"joint="tool_joint""#);
    refused(
        &welded,
        r#"<joint name="right_slide""#,
        "joint \"right_slide\".mimic.joint",
        "\"tool_joint\" is a fixed joint (welded away)",
    );
    // plume-core's checks, placed on the follower's <joint>.
    let units = GRIPPER.replace(r#"joint="left_slide""#, r#"joint="wrist""#);
    refused(
        &units,
        r#"<joint name="right_slide""#,
        "link \"right\".mimic.joint",
        "a prismatic joint can only mimic a prismatic one",
    );
    let cycle = GRIPPER.replace(
        r#"<limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
</robot>"#,
        r#"<limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
    <mimic joint="right_slide"/>
  </joint>
</robot>"#,
    );
    refused(
        &cycle,
        r#"<joint name="right_slide""#,
        "link \"right\".mimic.joint",
        "mimic joints form a cycle: right → left → right",
    );
}

#[test]
fn structural_errors_name_the_element() {
    let massless = TWO_LINKS.replace("<mass value=\"1\"/>", "<mass value=\"0\"/>");
    refused(
        &massless,
        "<link name=\"arm\"",
        "link \"arm\".mass",
        "massless",
    );
    let stray = TWO_LINKS.replace("<child link=\"arm\"/>", "<child link=\"hand\"/>");
    refused(&stray, "<joint", "joint \"j1\".child", "no link \"hand\"");
    let zero_axis = TWO_LINKS.replace("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>");
    refused(&zero_axis, "<joint", "link \"arm\".joint.axis", "zero axis");
    let two_roots = TWO_LINKS.replace(
        "<link name=\"base\"/>",
        "<link name=\"base\"/><link name=\"other\"/>",
    );
    refused(
        &two_roots,
        "<robot",
        "robot",
        "more than one root link: base, other",
    );
    refused(
        "<robot name=\"r\"><link name=\"a\"></robot>",
        "<robot",
        "robot",
        "not well-formed XML",
    );
    // Well-formed XML that is not URDF: still refused, by the URDF reader.
    refused(
        "<robot><joint/></robot>",
        "<robot",
        "robot",
        "not a readable URDF",
    );
}

#[test]
fn what_plume_never_reads_cannot_make_a_file_unreadable() {
    // A `<texture />` without a filename (as iCub's files have), a vendor's gazebo and
    // transmission blocks, a sensor: none is read, so none can refuse the robot, and the
    // dynamics are those of the bare file.
    let decorated = TWO_LINKS
        .replace(
            "<link name=\"arm\">",
            "<material name=\"skin\"><texture /></material>\n  <link name=\"arm\">\n    \
             <visual><geometry><box size=\"1 1 1\"/></geometry><material name=\"skin\"><texture/></material></visual>\n    \
             <collision><geometry><mesh/></geometry></collision>",
        )
        .replace(
            "</robot>",
            "  <gazebo reference=\"arm\"><mu1>0.2</mu1></gazebo>\n  \
             <transmission name=\"t\"><type>x</type></transmission>\n  <sensor name=\"s\" type=\"camera\"/>\n</robot>",
        );
    let plain = Scene::from_urdf_str("robot.urdf", TWO_LINKS).unwrap();
    let read = Scene::from_urdf_str("robot.urdf", &decorated).unwrap();
    assert_eq!(read.spec.links, plain.spec.links);
    assert!(read.notes.is_empty(), "{:?}", read.notes);
    // Errors are placed on the robot's own element, not on a same-named one inside a
    // skipped element or a comment that comes first.
    let shadowed = decorated
        .replace(
            "<link name=\"base\"/>",
            "<!-- <joint name=\"j1\"> --><transmission><joint name=\"j1\"/></transmission>\n  <link name=\"base\"/>",
        )
        .replace("<child link=\"arm\"/>", "<child link=\"hand\"/>");
    refused(
        &shadowed,
        "<joint name=\"j1\" type",
        "joint \"j1\".child",
        "no link \"hand\"",
    );
}

#[test]
fn a_welded_massless_link_keeps_its_rotational_inertia() {
    // A zero-mass link with a rotational inertia (a rotor whose mass is booked
    // elsewhere) welded onto the arm adds that inertia, as Pinocchio welds it.
    let rotor = TWO_LINKS.replace(
        "</robot>",
        r#"  <link name="rotor">
    <inertial><origin xyz="0.5 0 0"/><mass value="0"/><inertia ixx="0.02" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="weld" type="fixed"><parent link="arm"/><child link="rotor"/></joint>
</robot>"#,
    );
    let s = Scene::from_urdf_str("robot.urdf", &rotor).unwrap();
    let body = &s.spec.links[0].body;
    assert_eq!((body.mass, body.com), (1.0, glam::DVec3::ZERO));
    assert_eq!(body.inertia.x_axis.x, 0.1 + 0.02);
    assert_eq!((body.inertia.y_axis.y, body.inertia.z_axis.z), (0.1, 0.1));
}

#[test]
fn an_inertia_no_real_body_has_is_simulated_with_a_note() {
    let flat = TWO_LINKS.replace("izz=\"0.1\"", "izz=\"0.3\"");
    let s = Scene::from_urdf_str("robot.urdf", &flat).unwrap();
    assert_eq!(s.spec.links[0].body.inertia.z_axis.z, 0.3);
    let line = 1 + flat[..flat.find("<link name=\"arm\"").unwrap()]
        .matches('\n')
        .count();
    assert_eq!(s.notes.len(), 1, "{:?}", s.notes);
    let want = format!("line {line}: link \"arm\".inertial: principal moments 1.0000e-1, 1.0000e-1, 3.0000e-1 break the triangle inequality");
    assert!(s.notes[0].starts_with(&want), "{}", s.notes[0]);
}
