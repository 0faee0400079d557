//! Every kind of bad scene is refused before anything runs, and the error names the
//! file, the line and the field path. Each case edits one line of a good scene (the
//! thesis double pendulum) and expects the error on the edited line.

use plume_scene::{Scene, SceneError};

const GOOD: &str = include_str!("../../../scenes/double_pendulum_45.toml");

/// Apply `edit` (first occurrence of `from` → `to`), load, and check the error's path,
/// its line (the line where `marker` sits in the edited text) and its reason.
fn refused(from: &str, to: &str, marker: &str, path: &str, reason: &str) {
    assert!(GOOD.contains(from), "the base scene has `{from}`");
    let text = GOOD.replacen(from, to, 1);
    let err = Scene::from_toml_str("double.toml", &text).expect_err(to);
    let line = 1 + text[..text.find(marker).expect(marker)]
        .matches('\n')
        .count();
    let SceneError::Invalid {
        file,
        line: got_line,
        path: got_path,
        reason: got_reason,
    } = &err
    else {
        panic!("{err}")
    };
    assert_eq!(file, "double.toml");
    assert_eq!(got_path, path, "{err}");
    assert_eq!(*got_line, line, "{err}");
    assert!(got_reason.contains(reason), "{err}");
    assert_eq!(
        err.to_string(),
        format!("double.toml:{line}: {path}: {got_reason}")
    );
}

const MASS: &str = "mass = 1.0\n";
const UPPER_INERTIA: &str =
    "inertia = [0.16666666666666666, 0.16666666666666666, 0.16666666666666666, 0.0, 0.0, 0.0]";

#[test]
fn an_unknown_key_is_named() {
    refused(
        MASS,
        "mass = 1.0\nmasss = 2.0\n",
        "masss",
        "link \"upper\".masss",
        "unknown field `masss`",
    );
    refused(
        "q = 0.7853981633974483",
        "q = 0.78\nspeed = 1.0",
        "speed",
        "link \"upper\".joint.speed",
        "unknown field",
    );
    refused(
        "dt = 0.01",
        "dtt = 1.0\ndt = 0.01",
        "dtt",
        "world.dtt",
        "unknown field `dtt`",
    );
    refused(
        "[world]",
        "[wrld]\n[world]",
        "[wrld]",
        "wrld",
        "unknown field `wrld`",
    );
    refused(
        "box = ",
        "sphere = 1.0\nbox = ",
        "sphere",
        "link \"upper\".shape.sphere",
        "unknown field",
    );
}

#[test]
fn a_parent_must_be_defined_above() {
    refused(
        "parent = \"upper\"",
        "parent = \"nope\"",
        "parent = \"nope\"",
        "link \"lower\".parent",
        "no link \"nope\"",
    );
}

#[test]
fn names_are_unique_and_world_is_reserved() {
    refused(
        "name = \"lower\"",
        "name = \"upper\"",
        "name = \"upper\"\nparent = \"upper\"",
        "link \"upper\".name",
        "duplicate",
    );
    refused(
        "name = \"upper\"",
        "name = \"world\"",
        "name = \"world\"",
        "link \"world\".name",
        "fixed base",
    );
}

#[test]
fn numbers_must_be_finite() {
    refused(
        "com = [0.0, -0.7071067811865476",
        "com = [0.0, nan",
        "nan",
        "link \"upper\".com[1]",
        "not finite (nan)",
    );
    refused(
        "gravity = [0.0, -9.81, 0.0]",
        "gravity = [0.0, -inf, 0.0]",
        "-inf",
        "world.gravity[1]",
        "not finite",
    );
    refused(
        "q = 0.7853981633974483",
        "q = inf",
        "q = inf",
        "link \"upper\".joint.q",
        "not finite",
    );
}

#[test]
fn mass_must_be_positive_unless_the_link_is_massless() {
    // Mass 0 is a massless frame, which must have zero inertia too.
    refused(
        MASS,
        "mass = 0.0\n",
        "mass = 0.0",
        "link \"upper\".mass",
        "massless",
    );
    refused(
        MASS,
        "mass = -1.0\n",
        "mass = -1.0",
        "link \"upper\".mass",
        "≥ 0",
    );
}

#[test]
fn inertia_must_be_positive_semi_definite() {
    let not_pd = "inertia = [0.1, 0.1, 0.1, 0.3, 0.0, 0.0]";
    refused(
        UPPER_INERTIA,
        not_pd,
        not_pd,
        "link \"upper\".inertia",
        "not positive semi-definite (eigenvalue -0.19",
    );
    let short = "inertia = [0.1, 0.1, 0.1]";
    refused(
        UPPER_INERTIA,
        short,
        short,
        "link \"upper\".inertia",
        "invalid length 3",
    );
}

#[test]
fn an_axis_must_not_be_zero_or_missing() {
    let axis = "axis = [0.0, 0.0, 1.0]";
    refused(
        axis,
        "axis = [0.0, 0.0, 0.0]",
        "axis = [0.0, 0.0, 0.0]",
        "link \"upper\".joint.axis",
        "zero axis",
    );
    refused(
        &format!("{axis}\n"),
        "",
        "[link.joint]",
        "link \"upper\".joint",
        "missing field `axis`",
    );
    let fixed = "type = \"fixed\"\naxis = [0.0, 0.0, 1.0]";
    refused(
        &format!("type = \"revolute\"\n{axis}"),
        fixed,
        "axis",
        "link \"upper\".joint.axis",
        "no axis",
    );
}

#[test]
fn world_settings_are_checked() {
    refused(
        "dt = 0.016666666666666666",
        "dt = 0.0",
        "dt = 0.0",
        "world.dt",
        "> 0",
    );
    refused(
        "dt = 0.016666666666666666",
        "dt = -0.01",
        "dt = -0.01",
        "world.dt",
        "> 0",
    );
    refused(
        "duration = 60.0",
        "duration = 0.0",
        "duration = 0.0",
        "world.duration",
        "> 0",
    );
    refused(
        "integrator = \"semi-implicit-euler\"",
        "integrator = \"leapfrog\"",
        "leapfrog",
        "world.integrator",
        "unknown integrator \"leapfrog\"",
    );
    refused(
        "dt = 0.016666666666666666\n",
        "",
        "[world]",
        "world",
        "missing field `dt`",
    );
}

#[test]
fn joint_parts_are_checked() {
    let q = "q = 0.7853981633974483";
    refused(
        q,
        "q = 0.78\ndamping = -1.0",
        "damping",
        "link \"upper\".joint.damping",
        "≥ 0",
    );
    refused(
        q,
        "q = 0.78\nrest = 0.5",
        "rest",
        "link \"upper\".joint.rest",
        "rest without stiffness",
    );
    refused(
        q,
        "q = 0.78\narmature = -0.1",
        "armature",
        "link \"upper\".joint.armature",
        "≥ 0",
    );
    refused(
        q,
        "q = 0.78\nlower = 1.0\nupper = -1.0",
        "lower",
        "link \"upper\".joint.lower",
        "lower (1) must be ≤ upper (-1)",
    );
    refused(
        q,
        "q = 0.78\nlimit_stiffness = 5.0",
        "limit_stiffness",
        "link \"upper\".joint.limit_stiffness",
        "limit_stiffness without lower or upper",
    );
    refused(
        q,
        "q = 0.78\nupper = 1.0\nlimit_damping = -1.0",
        "limit_damping",
        "link \"upper\".joint.limit_damping",
        "≥ 0",
    );
    refused(
        q,
        "q = 0.78\neffort = -2.0",
        "effort",
        "link \"upper\".joint.effort",
        "must be > 0 (got -2)",
    );
    refused(
        q,
        "mimic = { joint = \"elbow\" }",
        "mimic",
        "link \"upper\".joint.mimic.joint",
        "no link \"elbow\"",
    );
    refused(
        q,
        "mimic = { joint = \"lower\", multiplier = inf }",
        "mimic",
        "link \"upper\".joint.mimic.multiplier",
        "not finite",
    );
    refused(
        q,
        "q = 0.78\nmimic = { joint = \"lower\" }",
        "q = 0.78",
        "link \"upper\".joint.q",
        "a mimic joint has no q of its own",
    );
    refused(
        q,
        "mimic = { joint = \"lower\", gain = 2.0 }",
        "gain",
        "link \"upper\".joint.mimic.gain",
        "unknown field `gain`",
    );
    refused(
        "type = \"revolute\"",
        "type = \"ball\"",
        "ball",
        "link \"upper\".joint.type",
        "unknown variant `ball`",
    );
}

#[test]
fn shapes_are_checked() {
    let b = "box = [1.0, 1.0, 1.0]";
    refused(
        b,
        "box = [1.0, 0.0, 1.0]",
        "box = [1.0, 0.0",
        "link \"upper\".shape.box",
        "> 0",
    );
    refused(
        b,
        "capsule = { radius = -0.1, length = 1.0 }",
        "capsule",
        "link \"upper\".shape.capsule",
        "radius",
    );
    refused(
        b,
        "box = [1.0, 1.0, 1.0]\ncapsule = { radius = 0.1, length = 1.0 }",
        "[link.shape]",
        "link \"upper\".shape",
        "not both",
    );
    refused(
        b,
        "box = [1.0, 1.0, 1.0]\ncolor = [2.0, 0.0, 0.0, 1.0]",
        "color",
        "link \"upper\".shape.color",
        "[0, 1]",
    );
}

#[test]
fn toml_syntax_errors_have_a_line() {
    refused("[world]", "[world\n", "[world", "(syntax)", "");
}

#[test]
fn a_scene_needs_a_link() {
    let err = Scene::from_toml_str(
        "empty.toml",
        "[world]\ngravity = [0.0, 0.0, 0.0]\ndt = 0.1\nduration = 1.0\n",
    )
    .unwrap_err();
    assert_eq!(err.path(), Some("link"));
    assert_eq!(err.line(), Some(1));
}

#[test]
fn a_missing_file_is_a_read_error() {
    let err = Scene::load("/nonexistent/scene.toml").unwrap_err();
    assert!(matches!(err, SceneError::Read { .. }));
    assert!(
        err.to_string()
            .starts_with("/nonexistent/scene.toml: cannot read"),
        "{err}"
    );
}

#[test]
fn an_inertia_no_real_body_has_is_simulated_with_a_note() {
    // Principal moments 0.1, 0.1, 0.3 break I₁ + I₂ ≥ I₃, but the matrix is positive
    // definite: the dynamics are defined (Pinocchio accepts it too), so the scene loads
    // and its notes say where and what.
    let flat = "inertia = [0.1, 0.1, 0.3, 0.0, 0.0, 0.0]";
    let text = GOOD.replacen(UPPER_INERTIA, flat, 1);
    let scene = Scene::from_toml_str("double.toml", &text).unwrap();
    let line = 1 + text[..text.find(flat).unwrap()].matches('\n').count();
    assert_eq!(scene.notes.len(), 1, "{:?}", scene.notes);
    let note = &scene.notes[0];
    assert!(
        note.starts_with(&format!("line {line}: link \"upper\".inertia: principal moments 1.0000e-1, 1.0000e-1, 3.0000e-1")),
        "{note}"
    );
    assert!(note.contains("triangle inequality"), "{note}");
    assert!(Scene::from_toml_str("double.toml", GOOD)
        .unwrap()
        .notes
        .is_empty());
}
