//! `plume report accuracy`: the work-precision report of [`plume_report`] for a scene —
//! every integrator and rapier3d-f64 over a sweep of time steps — written as CSV,
//! charts and a markdown table. `plume report stability`: every stress scene under every integrator and
//! rapier. The sweeps live in the report crate; this only reads the scenes and says
//! where things went.

use crate::{ReportArgs, StabilityArgs, EXIT_BAD_INPUT, EXIT_FAILED};
use plume_report::{AccuracyOptions, Progress, StabilityOptions};
use plume_scene::Scene;

pub fn accuracy(args: &ReportArgs) -> u8 {
    let scene = match Scene::load(&args.scene) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    let defaults = AccuracyOptions::default();
    let options = AccuracyOptions {
        title: scene.file.clone(),
        horizon: args.horizon.unwrap_or(defaults.horizon),
        long_horizon: args.long_horizon.unwrap_or(defaults.long_horizon),
        rapier_substeps: if args.no_rapier {
            Vec::new()
        } else {
            defaults.rapier_substeps.clone()
        },
        progress: if args.quiet {
            Progress::Hidden
        } else {
            Progress::Bar
        },
        ..defaults
    };
    let report = match plume_report::accuracy(&scene.spec, scene.gravity, &options) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    let out = &args.out;
    let written = std::fs::create_dir_all(out)
        .map_err(|e| e.to_string())
        .and_then(|()| {
            report
                .write_csv(out.join("accuracy.csv"))
                .map_err(|e| e.to_string())
        })
        .and_then(|()| report.write_charts(out).map_err(|e| e.to_string()));
    match written {
        Ok(charts) => {
            print!("{}", report.markdown());
            if !args.quiet {
                eprintln!("wrote {}", out.join("accuracy.csv").display());
                for c in charts {
                    eprintln!("wrote {}", c.display());
                }
            }
            0
        }
        Err(e) => {
            eprintln!("error: writing the report into {}: {e}", out.display());
            EXIT_FAILED
        }
    }
}

pub fn stability(args: &StabilityArgs) -> u8 {
    let scenes = match plume_report::load_stress_scenes(&args.scenes) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    let options = StabilityOptions {
        progress: if args.quiet {
            Progress::Hidden
        } else {
            Progress::Bar
        },
        ..Default::default()
    };
    let report = match plume_report::stability(&scenes, &options) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    let written = std::fs::create_dir_all(&args.out)
        .map_err(|e| e.to_string())
        .and_then(|()| report.write(&args.out).map_err(|e| e.to_string()));
    match written {
        Ok(files) => {
            print!("{}", report.markdown_grid());
            if !args.quiet {
                for f in files {
                    eprintln!("wrote {}", f.display());
                }
            }
            0
        }
        Err(e) => {
            eprintln!("error: writing the report into {}: {e}", args.out.display());
            EXIT_FAILED
        }
    }
}
