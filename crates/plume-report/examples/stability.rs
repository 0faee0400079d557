//! The full default stability report on every scene in `scenes/stress/`: every
//! integrator and rapier3d-f64 at dt ∈ {1/15, 1/60, 1/240} s (and each scene's own dt)
//! over each scene's horizon. Writes `stability.csv`, `stability.md`, `stability.svg`
//! and `stability.png` into DIR and prints the markdown.
//!
//! `cargo run --release -p plume-report --example stability -- DIR [SCENES_DIR]`
//!
//! SCENES_DIR defaults to the repository's `scenes/stress`.

use plume_report::{load_stress_scenes, stability, Progress, StabilityOptions};
use std::path::{Path, PathBuf};

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(out) = args.next().map(PathBuf::from) else {
        eprintln!("usage: stability DIR [SCENES_DIR]");
        std::process::exit(2);
    };
    let scenes_dir = args.next().map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/stress"),
        PathBuf::from,
    );
    let start = std::time::Instant::now();
    let scenes = load_stress_scenes(&scenes_dir).unwrap_or_else(|e| panic!("{e}"));
    let options = StabilityOptions {
        progress: Progress::Bar,
        ..StabilityOptions::default()
    };
    let report = stability(&scenes, &options).unwrap_or_else(|e| panic!("{e}"));
    let written = report.write(&out).unwrap_or_else(|e| panic!("{e}"));
    println!("{}", report.markdown());
    for path in written {
        eprintln!("wrote {}", path.display());
    }
    eprintln!(
        "{} scenes, {} runs in {:.1} s",
        scenes.len(),
        report.rows.len(),
        start.elapsed().as_secs_f64()
    );
}
