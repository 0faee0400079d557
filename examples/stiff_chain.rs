//! A stiff chain at 60 Hz with backward Euler: `scenes/stress/chain_1000.toml` (a
//! 10 m, 1 kg rope of 1000 links released from horizontal, joint modes up to
//! ~2000 rad/s, so ω·dt ≈ 33) over its 2 s, or any scene given, with the integrator
//! given (`implicit-euler` by default). Prints wall time per simulated second, the
//! largest joint rate seen (the stability report calls a run over 1e4 rad/s diverged)
//! and the energy at the start and the end (backward Euler's numerical damping takes
//! some).
//!
//! `cargo run --release --example stiff_chain [-- SCENE [INTEGRATOR [STEPS]]]`

use plume::Integrator;
use plume_scene::Scene;
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .unwrap_or_else(|| "scenes/stress/chain_1000.toml".into());
    let integrator: Integrator = args
        .next()
        .unwrap_or_else(|| "implicit-euler".into())
        .parse()
        .unwrap_or_else(|e| panic!("{e}"));
    let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let steps = args
        .next()
        .map(|s| s.parse().expect("STEPS: a whole number"))
        .unwrap_or((scene.duration / scene.dt).round() as usize);
    let (mut world, id) = scene.build().expect("a valid scene");
    world.set_integrator(integrator);
    let e0 = world.energy(id).total();
    let (mut wall, mut max_qd) = (0.0, 0.0f64);
    for k in 0..steps {
        let start = Instant::now();
        if let Err(e) = world.step(scene.dt) {
            println!("{}: step {k} failed: {e}", integrator.name());
            return;
        }
        wall += start.elapsed().as_secs_f64();
        max_qd = world.qd(id).iter().fold(max_qd, |m, x| m.max(x.abs()));
    }
    let simulated = steps as f64 * scene.dt;
    let e = world.energy(id).total();
    println!(
        "{path}, {} at dt = {:.5} s: {steps} steps ({simulated:.2} s) in {wall:.2} s of wall \
         time, {:.2} s per simulated second; max |q̇| {max_qd:.1} rad/s; energy {e0:.4} → \
         {e:.4} J",
        integrator.name(),
        scene.dt,
        wall / simulated,
    );
}
