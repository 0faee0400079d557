//! What one trace frame costs, per link, from 10 to 1000 links: `write_frame` only (the
//! step between frames is not timed), into an MCAP file in a temporary folder. A flat
//! cost per link is the writer being O(n) in the links.
//!
//! `cargo bench -p plume-trace --bench frame`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use plume_scene::Scene;
use plume_trace::TraceWriter;
use std::fmt::Write;
use std::time::{Duration, Instant};

/// Frames between rebuilds of the world (10 s of simulated time at 1/240 s).
const FRESH: u32 = 2400;

/// scenes/chain_64.toml's chain at `n` links: thin rods end to end, axes alternating
/// between z and x, the top joint at 0.5 rad. It swings (so that frames differ, as in
/// a real run: protobuf leaves zeros out and zstd squeezes repeats); the bench rebuilds
/// it every [`FRESH`] frames, long before it could run away.
fn chain(n: usize) -> String {
    let mut s = String::from(
        "[world]\ngravity = [0.0, -9.81, 0.0]\ndt = 0.004166666666666667\nduration = 1.0\n",
    );
    for i in 0..n {
        let parent = if i == 0 {
            "world".to_owned()
        } else {
            format!("rod{:04}", i - 1)
        };
        let axis = if i % 2 == 0 {
            "[0.0, 0.0, 1.0]"
        } else {
            "[1.0, 0.0, 0.0]"
        };
        let q = if i == 0 { 0.5 } else { 0.0 };
        let xyz = if i == 0 {
            "[0.0, 0.0, 0.0]"
        } else {
            "[0.0, -0.25, 0.0]"
        };
        write!(
            s,
            "[[link]]\nname = \"rod{i:04}\"\nparent = \"{parent}\"\nmass = 0.1\n\
             com = [0.0, -0.125, 0.0]\n\
             inertia = [0.0005208333333333333, 1e-05, 0.0005208333333333333, 0.0, 0.0, 0.0]\n\
             [link.joint]\ntype = \"revolute\"\naxis = {axis}\nxyz = {xyz}\nq = {q:?}\n\
             [link.shape]\ncapsule = {{ radius = 0.02, length = 0.25 }}\n\n"
        )
        .unwrap();
    }
    s
}

fn frame(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let mut group = c.benchmark_group("trace_frame");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for n in [10, 100, 1000] {
        let scene = Scene::from_toml_str(&format!("chain_{n}.toml"), &chain(n)).unwrap();
        let (mut world, id) = scene.build().unwrap();
        let path = dir.path().join(format!("chain_{n}.mcap"));
        let mut trace = TraceWriter::create(&path, &scene).unwrap();
        group.throughput(Throughput::Elements(n as u64));
        group.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter_custom(|iters| {
                let mut spent = Duration::ZERO;
                for _ in 0..iters {
                    if world.steps() % u64::from(FRESH) == u64::from(FRESH) - 1 {
                        // Time starts over; the writer keeps writing (log times in an
                        // MCAP file need not increase).
                        world = scene.build().unwrap().0;
                    }
                    world.step(scene.dt).unwrap();
                    let started = Instant::now();
                    trace.write_frame(&world, id).unwrap();
                    spent += started.elapsed();
                }
                spent
            })
        });
        trace.finish().unwrap();
    }
    group.finish();
}

criterion_group!(benches, frame);
criterion_main!(benches);
