//! The Rust side of `bench/bench_step.py`: the same stepping the Python bindings do,
//! with no Python in the loop, so that the bindings' overhead can be measured against
//! it from the same release build.
//!
//! ```sh
//! cargo run --release -p plume-py --example batch_rust -- scenes/double_pendulum_45.toml 4096 20 0.001 5
//! cargo run --release -p plume-py --example batch_rust -- scenes/double_pendulum_45.toml 4096 1000 0.001 3 rollout
//! ```
//!
//! With `rollout` each step also copies q and q̇ of every copy into buffers allocated
//! up front, as `Batch.rollout(tau, steps, record=("q", "qd"))` does
//! (`bench/bench_rollout.py` compares the two).
//!
//! Builds a world with `count` copies of the scene exactly as `plume.Batch` does (one
//! articulation per copy; plume-core groups them into one chain group), or as
//! `plume.World` does for `count` = 1, then times `runs` runs of `steps` steps of `dt`,
//! each from a fresh world, and prints the best as `<count> <ns per world step>`. The
//! cost of a step does not depend on dt; a small dt keeps long runs of the chaotic
//! double pendulum far from divergence.
//!
//! Times are the thread's CPU time (Linux `CLOCK_THREAD_CPUTIME_ID`, the clock of
//! Python's `time.thread_time`), so that on a shared machine the time the thread
//! spent preempted does not count; elsewhere, wall time.

use plume_core::{StateField, World};
use plume_scene::Scene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (args, rollout) = match args.as_slice() {
        [head @ .., last] if last == "rollout" => (head, true),
        all => (all, false),
    };
    let [path, count, steps, dt, runs] = args else {
        return Err("usage: batch_rust SCENE COUNT STEPS DT RUNS [rollout]".into());
    };
    let scene = Scene::load(path)?;
    let count: usize = count.parse()?;
    let (steps, dt, runs): (u32, f64, u32) = (steps.parse()?, dt.parse()?, runs.parse()?);

    let mut best = f64::INFINITY;
    for _ in 0..runs {
        let mut world = World::new(scene.gravity);
        world.set_integrator(scene.integrator);
        for _ in 0..count {
            world.add_articulation(&scene.spec)?;
        }
        world.step(dt)?; // builds the chain groups, outside the timing
        let ids: Vec<_> = world.articulation_ids().collect();
        let started = cpu_time();
        if rollout {
            // What `Batch.rollout` does: q and q̇ of every copy into buffers allocated
            // up front, row 0 and one row per step.
            let (nq, nv) = (
                world.rows_len(&ids, StateField::Q),
                world.rows_len(&ids, StateField::Qd),
            );
            let rows = steps as usize + 1;
            let (mut q, mut qd) = (vec![0.0; rows * nq], vec![0.0; rows * nv]);
            world.read_rows(&ids, StateField::Q, &mut q[..nq])?;
            world.read_rows(&ids, StateField::Qd, &mut qd[..nv])?;
            for t in 1..rows {
                world.step(dt)?;
                world.read_rows(&ids, StateField::Q, &mut q[t * nq..(t + 1) * nq])?;
                world.read_rows(&ids, StateField::Qd, &mut qd[t * nv..(t + 1) * nv])?;
            }
            std::hint::black_box((&q, &qd));
        } else {
            for _ in 0..steps {
                world.step(dt)?;
            }
        }
        best = best.min((cpu_time() - started) * 1e9 / f64::from(steps));
    }
    println!("{count} {best:.1}");
    Ok(())
}

/// The calling thread's CPU time in s.
#[cfg(target_os = "linux")]
fn cpu_time() -> f64 {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut t = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid, writable timespec (two 64-bit fields on 64-bit Linux).
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

/// Wall time in s since the first call (no portable thread clock in std).
#[cfg(not(target_os = "linux"))]
fn cpu_time() -> f64 {
    use std::sync::OnceLock;
    use std::time::Instant;
    static START: OnceLock<Instant> = OnceLock::new();
    START.get_or_init(Instant::now).elapsed().as_secs_f64()
}
