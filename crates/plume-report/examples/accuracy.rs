//! The default accuracy sweep on the thesis double pendulum (two unit cubes hung
//! corner to corner) started at 45° and at 135°: writes `accuracy.csv`,
//! `accuracy.{svg,png}`, `energy.{svg,png}` and `accuracy.md` into
//! `DIR/pendulum2_045deg/` and `DIR/pendulum2_135deg/`, and prints the tables.
//!
//! `cargo run --release -p plume-report --example accuracy -- DIR`

use glam::{DMat3, DVec3};
use plume_core::{ArticulationSpec, Body, Joint, LinkSpec};
use plume_report::{accuracy, AccuracyOptions, Progress};
use std::f64::consts::{FRAC_1_SQRT_2, SQRT_2};
use std::path::PathBuf;

/// The thesis double pendulum with its first joint at `q1` (rad).
fn double_pendulum(q1: f64) -> ArticulationSpec {
    let cube = Body::new(
        1.0,
        DVec3::new(0.0, -FRAC_1_SQRT_2, 0.0),
        DMat3::from_diagonal(DVec3::splat(1.0 / 6.0)),
    );
    let elbow = Joint::revolute(DVec3::Z).at(DVec3::new(0.0, -SQRT_2, 0.0), DVec3::ZERO);
    ArticulationSpec::new()
        .link(LinkSpec::new("upper", cube, Joint::revolute(DVec3::Z)).q(q1))
        .link(LinkSpec::new("lower", cube, elbow).parent("upper"))
}

fn main() {
    let Some(dir) = std::env::args().nth(1).map(PathBuf::from) else {
        eprintln!("usage: accuracy DIR");
        std::process::exit(2);
    };
    let gravity = DVec3::new(0.0, -9.81, 0.0);
    for degrees in [45.0f64, 135.0] {
        let name = format!("pendulum2_{degrees:03}deg");
        let options = AccuracyOptions {
            title: format!("double pendulum from {degrees}°"),
            progress: Progress::Bar,
            ..AccuracyOptions::default()
        };
        let start = std::time::Instant::now();
        let report = accuracy(&double_pendulum(degrees.to_radians()), gravity, &options)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let out = dir.join(&name);
        report.write_charts(&out).expect("charts");
        report.write_csv(out.join("accuracy.csv")).expect("csv");
        let table = report.markdown();
        std::fs::write(out.join("accuracy.md"), &table).expect("markdown");
        println!("{table}");
        eprintln!(
            "{name}: {:.1} s, written to {}",
            start.elapsed().as_secs_f64(),
            out.display()
        );
    }
}
