//! End-to-end: the `plume` binary on every shipped scene, on bad input, on a run that
//! diverges and on a run interrupted by SIGINT. Traces are read back with the `mcap`
//! crate's reader (plume-trace's `tests/support`). Long scenes run with a small
//! `--steps` so that every test stays fast in a debug build.

#[path = "../../plume-trace/tests/support/mod.rs"]
mod support;

use plume_scene::Scene;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};
use support::{floats, Trace};

const PLUME: &str = env!("CARGO_BIN_EXE_plume");

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scene_path(name: &str) -> PathBuf {
    repo().join("scenes").join(name)
}

fn plume(args: &[&str], cwd: &Path) -> Output {
    Command::new(PLUME)
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .output()
        .unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

const SHIPPED: [(&str, u64); 15] = [
    ("pendulum_0.toml", 30),
    ("pendulum_45.toml", 30),
    ("pendulum_135.toml", 30),
    ("double_pendulum_0.toml", 30),
    ("double_pendulum_45.toml", 30),
    ("double_pendulum_135.toml", 30),
    ("double_pendulum_135_dt240.toml", 30),
    ("motorised_arm.toml", 30),
    ("chain_64.toml", 10),
    ("tree.toml", 30),
    ("pendulum_stop.toml", 30),
    ("pendulum_effort.toml", 30),
    ("arm.urdf", 30),
    ("panda.urdf", 30),
    ("panda_grip.toml", 30),
];

#[test]
fn every_shipped_scene_checks_and_runs() {
    let dir = tempfile::tempdir().unwrap();
    for (name, steps) in SHIPPED {
        let path = scene_path(name);
        let path = path.to_str().unwrap();
        let check = plume(&["check", path], dir.path());
        assert_eq!(
            check.status.code(),
            Some(0),
            "{name}: {}",
            text(&check.stderr)
        );
        let report = text(&check.stdout);
        assert!(
            report.contains("dof") && report.contains("└─") && report.contains("JointPosition"),
            "{report}"
        );

        let out = dir.path().join(format!("{name}.mcap"));
        let run = plume(
            &[
                "run",
                path,
                "--steps",
                &steps.to_string(),
                "--quiet",
                "--out",
                out.to_str().unwrap(),
            ],
            dir.path(),
        );
        assert_eq!(run.status.code(), Some(0), "{name}: {}", text(&run.stderr));
        assert!(run.stdout.is_empty(), "--quiet prints no summary");
        let trace = Trace::read(&out);
        assert_eq!(trace.frames() as u64, steps + 1, "{name}");
        assert_eq!(trace.on("/scene").count(), 1);
        assert_eq!(trace.status(), "completed");
    }
}

#[test]
fn a_run_prints_its_summary_and_writes_the_default_trace_here() {
    let dir = tempfile::tempdir().unwrap();
    let path = scene_path("double_pendulum_45.toml");
    let run = plume(
        &["run", path.to_str().unwrap(), "--duration", "1"],
        dir.path(),
    );
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    let summary = text(&run.stdout);
    for line in [
        "steps             60 of 60",
        "simulated time",
        "wall time",
        "real-time factor",
        "energy            start",
        "max energy drift",
    ] {
        assert!(summary.contains(line), "{line:?} missing from\n{summary}");
    }
    let trace = Trace::read(&dir.path().join("double_pendulum_45.mcap"));
    assert_eq!(trace.frames(), 61);
}

#[test]
fn the_first_message_holds_the_initial_state_and_its_forward_dynamics() {
    let dir = tempfile::tempdir().unwrap();
    let path = scene_path("motorised_arm.toml");
    let out = dir.path().join("arm.mcap");
    let run = plume(
        &[
            "run",
            path.to_str().unwrap(),
            "--steps",
            "5",
            "-q",
            "-o",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));

    let scene = Scene::load(&path).unwrap();
    let (mut world, id) = scene.build().unwrap();
    world.forward().unwrap();
    let trace = Trace::read(&out);
    let first = trace.on("/joint_states").next().unwrap();
    assert_eq!(first["t"], 0.0);
    // Exact: the same engine on the same numbers, and JSON keeps every bit.
    assert_eq!(floats(&first["acceleration"]), world.qdd(id));
    assert_eq!(floats(&first["position"]), world.q(id));
    assert_eq!(floats(&first["effort"]), world.tau(id));
}

#[test]
fn log_every_thins_the_trace_but_keeps_the_ends() {
    let dir = tempfile::tempdir().unwrap();
    let path = scene_path("pendulum_45.toml");
    let out = dir.path().join("p.mcap");
    let args = [
        "run",
        path.to_str().unwrap(),
        "--steps",
        "95",
        "--log-every",
        "10",
        "-q",
        "-o",
        out.to_str().unwrap(),
    ];
    assert_eq!(plume(&args, dir.path()).status.code(), Some(0));
    let times: Vec<f64> = Trace::read(&out)
        .on("/joint_states")
        .map(|m| m["t"].as_f64().unwrap())
        .collect();
    assert_eq!(
        times.len(),
        11,
        "t = 0, every 10th step, and the last: {times:?}"
    );
    // The message's timestamp is whole nanoseconds: within 0.5 ns of 95/60 s, plus
    // the round-off of sec + nsec·1e-9.
    assert!((times[10] - 95.0 / 60.0).abs() < 1e-9);
}

#[test]
fn command_line_overrides_are_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let path = scene_path("pendulum_45.toml");
    let out = dir.path().join("p.mcap");
    let args = [
        "run",
        path.to_str().unwrap(),
        "--steps",
        "4",
        "--dt",
        "0.01",
        "--integrator",
        "rk4",
        "-q",
        "-o",
    ];
    let run = plume(&[&args[..], &[out.to_str().unwrap()]].concat(), dir.path());
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    let trace = Trace::read(&out);
    assert_eq!(trace.metadata["plume"]["integrator"], "rk4");
    assert_eq!(trace.metadata["plume"]["dt"], "0.01");
    let last = trace.on("/joint_states").last().unwrap();
    assert!((last["t"].as_f64().unwrap() - 0.04).abs() < 1e-9); // whole nanoseconds
}

/// Write `edit(good scene)` to a file, run and check it, and expect exit 2 with
/// `file:line: path` on stderr and no trace left behind.
fn bad_scene(case: &str, from: &str, to: &str, line: usize, path: &str) {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(scene_path("double_pendulum_45.toml")).unwrap();
    assert!(good.contains(from), "{case}: base scene has {from:?}");
    let file = dir.path().join(format!("{case}.toml"));
    std::fs::write(&file, good.replacen(from, to, 1)).unwrap();
    let name = file.to_str().unwrap();
    for cmd in ["run", "check"] {
        let out = plume(&[cmd, name], dir.path());
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{case} ({cmd}): {stderr}");
        assert!(
            stderr.contains(&format!("{name}:{line}: {path}: ")),
            "{case} ({cmd}): {stderr}"
        );
    }
    assert!(
        !dir.path().join(format!("{case}.mcap")).exists(),
        "{case}: bad input leaves no trace"
    );
}

#[test]
fn a_robot_file_checks_and_runs_with_and_without_a_floating_base() {
    let dir = tempfile::tempdir().unwrap();
    let arm = scene_path("arm.urdf");
    let arm = arm.to_str().unwrap();
    for (flags, first, dof) in [
        (&[][..], "base_yaw", "4 dof"),
        (&["--floating-base"][..], "base_link: free", "10 dof"),
    ] {
        let check = plume(&[&["check", arm][..], flags].concat(), dir.path());
        let report = text(&check.stdout);
        assert!(check.status.success(), "{flags:?}: {}", text(&check.stderr));
        assert!(
            report.contains(first) && report.contains(dof),
            "{flags:?}: {report}"
        );
        let run = plume(
            &[&["run", arm, "--steps", "5", "--quiet"][..], flags].concat(),
            dir.path(),
        );
        assert!(run.status.success(), "{flags:?}: {}", text(&run.stderr));
    }
}

#[test]
fn a_run_says_once_that_an_effort_limit_clamped_a_joint_force() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(scene_path("double_pendulum_45.toml")).unwrap();
    let q = "q = 0.7853981633974483";
    assert!(good.contains(q));
    let file = dir.path().join("weak.toml");
    let weak = good.replacen(q, &format!("{q}\ntau = 5.0\neffort = 1.5"), 1);
    std::fs::write(&file, &weak).unwrap();
    let name = file.to_str().unwrap();
    let out = plume(&["check", name], dir.path());
    assert!(
        text(&out.stdout).contains("effort ≤ 1.5") && text(&out.stdout).contains("EffortLimit"),
        "{}",
        text(&out.stdout)
    );
    let out = plume(&["run", name, "--steps", "30"], dir.path());
    let stderr = text(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let note = format!(
        "note: {name}: link \"upper\": tau = 5 clamped to its effort limit ±1.5 from t = 0 s"
    );
    assert_eq!(stderr.matches(&note).count(), 1, "{stderr}");
    // Within its limit, nothing is said.
    std::fs::write(&file, weak.replace("tau = 5.0", "tau = 1.0")).unwrap();
    let out = plume(&["run", name, "--steps", "30"], dir.path());
    assert!(out.status.success());
    assert!(
        !text(&out.stderr).contains("effort"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn a_noted_scene_runs_and_strict_refuses_it() {
    // An inertia that breaks the triangle inequality is simulated with a note (line 16
    // holds upper's inertia); --strict turns that note into an error.
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(scene_path("double_pendulum_45.toml")).unwrap();
    let inertia =
        "inertia = [0.16666666666666666, 0.16666666666666666, 0.16666666666666666, 0.0, 0.0, 0.0]";
    let file = dir.path().join("flat.toml");
    std::fs::write(
        &file,
        good.replacen(inertia, "inertia = [0.1, 0.1, 0.3, 0.0, 0.0, 0.0]", 1),
    )
    .unwrap();
    let name = file.to_str().unwrap();
    let note = format!("{name}: line 16: link \"upper\".inertia: principal moments");
    let out = plume(&["check", name], dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("note: line 16: link \"upper\".inertia: principal moments"),
        "{}",
        text(&out.stdout)
    );
    let out = plume(&["run", name, "--steps", "3"], dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains(&format!("note: {note}")),
        "{}",
        text(&out.stderr)
    );
    for cmd in ["run", "check"] {
        let out = plume(&[cmd, name, "--strict"], dir.path());
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{cmd}: {stderr}");
        assert!(
            stderr.contains(&format!("error: {note}")) && stderr.contains("--strict"),
            "{cmd}: {stderr}"
        );
    }
    // A scene without notes is not refused by --strict.
    let out = plume(
        &[
            "check",
            scene_path("double_pendulum_45.toml").to_str().unwrap(),
            "--strict",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
}

#[test]
fn each_bad_scene_exits_2_and_names_its_field_and_line() {
    // Lines of the base scene: 14 = upper's mass, 15 = com, 16 = inertia, 19 = axis,
    // 27 = lower's parent, 26 = lower's name, 7 = dt.
    bad_scene(
        "unknown_key",
        "mass = 1.0\n",
        "mass = 1.0\nmasss = 1.0\n",
        15,
        "link \"upper\".masss",
    );
    bad_scene(
        "bad_parent",
        "parent = \"upper\"",
        "parent = \"uper\"",
        27,
        "link \"lower\".parent",
    );
    bad_scene(
        "duplicate",
        "name = \"lower\"",
        "name = \"upper\"",
        26,
        "link \"upper\".name",
    );
    bad_scene(
        "non_finite",
        "com = [0.0, -0.7071067811865476",
        "com = [0.0, nan",
        15,
        "link \"upper\".com[1]",
    );
    bad_scene(
        "mass",
        "mass = 1.0\n",
        "mass = 0.0\n",
        14,
        "link \"upper\".mass",
    );
    let inertia =
        "inertia = [0.16666666666666666, 0.16666666666666666, 0.16666666666666666, 0.0, 0.0, 0.0]";
    bad_scene(
        "not_pd",
        inertia,
        "inertia = [0.1, 0.1, 0.1, 0.3, 0.0, 0.0]",
        16,
        "link \"upper\".inertia",
    );
    bad_scene(
        "zero_axis",
        "axis = [0.0, 0.0, 1.0]",
        "axis = [0.0, 0.0, 0.0]",
        19,
        "link \"upper\".joint.axis",
    );
    bad_scene("dt", "dt = 0.016666666666666666", "dt = 0.0", 7, "world.dt");
}

#[test]
fn bad_command_line_values_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_path("pendulum_45.toml");
    let scene = scene.to_str().unwrap();
    let cases: [(&[&str], &str); 7] = [
        (&["run", scene, "--dt", "0"], "--dt"),
        (&["run", scene, "--dt", "nan"], "--dt"),
        (&["run", scene, "--duration", "-1"], "--duration"),
        (
            &["run", scene, "--integrator", "rk5"],
            "--integrator: unknown integrator \"rk5\"",
        ),
        (&["run", scene, "--log-every", "0"], "--log-every"),
        (
            &["run", scene, "--steps", "3", "--duration", "1"],
            "cannot be used with",
        ),
        (
            &["run", "no/such/scene.toml"],
            "no/such/scene.toml: cannot read",
        ),
    ];
    for (args, needle) in cases {
        let out = plume(args, dir.path());
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
    for bad in ["0", "two", "-1", ""] {
        let out = Command::new(PLUME)
            .args(["run", scene, "--steps", "3"])
            .env("PLUME_THREADS", bad)
            .current_dir(dir.path())
            .stdin(Stdio::null())
            .output()
            .unwrap();
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "PLUME_THREADS={bad}: {stderr}");
        let needle = format!("PLUME_THREADS: must be a whole number ≥ 1 (got \"{bad}\")");
        assert!(stderr.contains(&needle), "PLUME_THREADS={bad}: {stderr}");
    }
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "bad input leaves no trace"
    );
}

#[test]
fn an_unsupported_urdf_joint_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = std::fs::read_to_string(scene_path("arm.urdf")).unwrap();
    let file = dir.path().join("planar.urdf");
    std::fs::write(
        &file,
        urdf.replace("type=\"continuous\"", "type=\"planar\""),
    )
    .unwrap();
    let out = plume(&["check", file.to_str().unwrap()], dir.path());
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    let line = 1 + urdf[..urdf.find("<joint name=\"elbow\"").unwrap()]
        .matches('\n')
        .count();
    assert!(
        stderr.contains(&format!(
            ":{line}: joint \"elbow\".type: planar joints are not supported"
        )),
        "{stderr}"
    );
}

#[test]
fn divergence_exits_3_and_the_trace_ends_at_the_last_finite_state() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_path("double_pendulum_135.toml");
    let scene = scene.to_str().unwrap();
    // dt = 0.5 s is far too coarse: q̈ runs away within a few steps. Once through the
    // q̈ bound, once (bound lifted) until a value is NaN or infinite.
    for (extra, needle) in [
        (None, "exceeds the limit 1000000 (--max-qdd)"),
        (Some("1e300"), "is not finite"),
    ] {
        let out = dir.path().join("div.mcap");
        let mut args = vec![
            "run",
            scene,
            "--dt",
            "0.5",
            "--steps",
            "100000",
            "-o",
            out.to_str().unwrap(),
        ];
        if let Some(bound) = extra {
            args.extend(["--max-qdd", bound]);
        }
        let run = plume(&args, dir.path());
        let stderr = text(&run.stderr);
        assert_eq!(run.status.code(), Some(3), "{stderr}");
        assert!(
            stderr.contains("diverged: step ")
                && stderr.contains("link \"")
                && stderr.contains(needle),
            "{stderr}"
        );
        let trace = Trace::read(&out);
        assert_eq!(trace.status(), "diverged");
        assert!(trace.frames() >= 2);
        for m in trace.on("/joint_states") {
            for key in ["position", "velocity", "acceleration"] {
                assert!(floats(&m[key]).iter().all(|x| x.is_finite()), "{m}");
            }
        }
    }
}

#[test]
fn sigint_during_a_long_run_leaves_a_readable_trace() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("long.mcap");
    let scene = scene_path("chain_64.toml");
    let mut child = Command::new(PLUME)
        .args([
            "run",
            scene.to_str().unwrap(),
            "--steps",
            "100000000",
            "--log-every",
            "10",
            "-q",
            "-o",
        ])
        .arg(&out)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the run is under way (the trace exists), then let it write a little.
    let start = Instant::now();
    while !out.exists() && start.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(400));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    let mut stderr = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut stderr).unwrap();
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    let trace = Trace::read(&out);
    assert_eq!(trace.status(), "interrupted");
    assert!(
        trace.frames() >= 2,
        "the initial state and the state at the interrupt"
    );
}

#[test]
fn report_accuracy_writes_csv_charts_and_a_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rep");
    let scene = scene_path("pendulum_45.toml");
    let o = plume(
        &[
            "report",
            "accuracy",
            scene.to_str().unwrap(),
            "--horizon",
            "0.5",
            "--long-horizon",
            "1",
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let table = text(&o.stdout);
    for name in plume_core::Integrator::ALL.map(|i| i.name()) {
        assert!(
            table.contains(&format!("| {name} |")),
            "{name} missing:\n{table}"
        );
    }
    for name in ["rapier-f64", "rapier-f64-x4"] {
        assert!(
            table.contains(&format!("| {name} |")),
            "{name} missing:\n{table}"
        );
    }
    let csv = std::fs::read_to_string(out.join("accuracy.csv")).unwrap();
    // A header plus one row per engine (the integrators and rapier with 1 and 4
    // substeps) and dt (nine of them).
    let rows = (plume_core::Integrator::ALL.len() + 2) * 9;
    assert_eq!(csv.lines().count(), 1 + rows, "{csv}");
    for chart in ["accuracy.svg", "accuracy.png", "energy.svg", "energy.png"] {
        let bytes = std::fs::read(out.join(chart)).unwrap();
        assert!(bytes.len() > 1000, "{chart} is {} bytes", bytes.len());
    }
    let bad = plume(&["report", "accuracy", "no/such.toml"], dir.path());
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn compare_prints_both_engines_and_traces_both_runs() {
    let dir = tempfile::tempdir().unwrap();
    let path = scene_path("pendulum_45.toml");
    let o = plume(
        &["compare", path.to_str().unwrap(), "--duration", "2"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let table = text(&o.stdout);
    for needle in [
        "plume vs rapier3d-f64",
        "max |q_plume − q_rapier|",
        "energy drift",
        "  plume ",
        "  rapier ",
        "ratio",
        "(rapier / plume)",
    ] {
        assert!(table.contains(needle), "{needle:?} missing from\n{table}");
    }

    let scene = Scene::load(&path).unwrap();
    let trace = Trace::read(&dir.path().join("pendulum_45-compare.mcap"));
    // 2 s at h = 1/60: t = 0 and 120 steps, for each engine.
    for engine in ["plume", "rapier"] {
        for topic in ["joint_states", "energy", "tf"] {
            let topic = format!("/{engine}/{topic}");
            assert_eq!(trace.on(&topic).count(), 121, "{topic}");
        }
        let (joint_states, tf) = (format!("/{engine}/joint_states"), format!("/{engine}/tf"));
        let first = trace.on(&joint_states).next().unwrap();
        assert_eq!(first["t"], 0.0);
        // Exact: both engines start from the scene's q, and JSON keeps every bit.
        assert_eq!(floats(&first["position"]), scene.links()[0].q, "{engine}");
        let tf = trace.on(&tf).next().unwrap();
        let frame = &tf["transforms"][0];
        assert_eq!(frame["parent_frame_id"], "world");
        assert_eq!(frame["child_frame_id"], format!("{engine}/cube"));
    }
    assert!(trace.on("/joint_states").next().is_none(), "prefixed only");
    let scenes: Vec<&Value> = trace.on("/scene").collect();
    assert_eq!(scenes.len(), 1);
    let ids: Vec<&str> = scenes[0]["entities"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["frame_id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, ["plume/cube", "rapier/cube"]);
    let meta = &trace.metadata["plume"];
    assert_eq!(meta["scene"], scene.source);
    assert_eq!(meta["integrator"], "semi-implicit-euler");
    assert_eq!(meta["dt"], format!("{:?}", scene.dt));
    assert_eq!(meta["engines"], "plume,rapier");
    assert_eq!(meta["rapier_substeps"], "1");
    assert!(meta.contains_key("plume_version"));
    assert_eq!(trace.status(), "completed");
}

#[test]
fn compare_runs_a_free_body_and_names_its_coordinates_in_the_trace() {
    // scenes/tumbling_box.toml: one free joint, so q has 7 entries and q̇ 6; the trace
    // names both, as `plume run` does.
    let dir = tempfile::tempdir().unwrap();
    let path = scene_path("tumbling_box.toml");
    let o = plume(
        &["compare", path.to_str().unwrap(), "--duration", "0.05"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let table = text(&o.stdout);
    assert!(table.contains("6 dof"), "{table}");
    assert!(table.contains("box.rotation"), "{table}");
    let trace = Trace::read(&dir.path().join("tumbling_box-compare.mcap"));
    for engine in ["plume", "rapier"] {
        let topic = format!("/{engine}/joint_states");
        assert_eq!(trace.on(&topic).count(), 51, "{topic}");
        let first = trace.on(&topic).next().unwrap();
        let names: Vec<&str> = first["name"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap())
            .collect();
        assert_eq!(
            names,
            ["box.vx", "box.vy", "box.vz", "box.wx", "box.wy", "box.wz"]
        );
        assert_eq!(first["position_name"].as_array().unwrap().len(), 7);
        assert_eq!(
            floats(&first["position"]),
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
        );
        assert_eq!(floats(&first["velocity"]), [0.0, 0.0, 0.0, 0.01, 5.0, 0.01]);
    }
    assert_eq!(trace.status(), "completed");
}

#[test]
fn compare_on_bad_input_exits_2_and_leaves_no_trace() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(scene_path("pendulum_45.toml")).unwrap();
    let bad = dir.path().join("massless.toml");
    std::fs::write(&bad, good.replacen("mass = 1.0", "mass = 0.0", 1)).unwrap();
    let bad = bad.to_str().unwrap();
    let scene = scene_path("pendulum_45.toml");
    let cases: [(&[&str], &str); 3] = [
        (&["compare", bad], "link \"cube\".mass"),
        (&["compare", "no/such/scene.toml"], "cannot read"),
        (
            &["compare", scene.to_str().unwrap(), "--duration", "-1"],
            "--duration",
        ),
    ];
    for (args, needle) in cases {
        let out = plume(args, dir.path());
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["massless.toml"], "bad input leaves no trace");
}

#[test]
fn compare_exits_3_when_an_engine_diverges_and_traces_only_finite_states() {
    let dir = tempfile::tempdir().unwrap();
    // dt = 0.5 s is far too coarse: both engines run away within a few steps.
    let good = std::fs::read_to_string(scene_path("double_pendulum_135.toml")).unwrap();
    let file = dir.path().join("coarse.toml");
    std::fs::write(
        &file,
        good.replacen("dt = 0.016666666666666666", "dt = 0.5", 1),
    )
    .unwrap();
    let o = plume(
        &["compare", file.to_str().unwrap(), "--duration", "20"],
        dir.path(),
    );
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("plume stopped early"), "{stderr}");
    let trace = Trace::read(&dir.path().join("coarse-compare.mcap"));
    assert_eq!(trace.status(), "diverged");
    for engine in ["plume", "rapier"] {
        let states = format!("/{engine}/joint_states");
        assert!(trace.on(&states).count() >= 2, "{engine}");
        // `floats` unwraps every number: a NaN or ∞ would have been written as null.
        for m in trace.on(&states) {
            for key in ["position", "velocity", "acceleration"] {
                assert!(floats(&m[key]).iter().all(|x| x.is_finite()), "{m}");
            }
        }
        for m in trace.on(&format!("/{engine}/energy")) {
            assert!(m["total"].as_f64().unwrap().is_finite(), "{m}");
        }
    }
}
