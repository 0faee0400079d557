//! How far an integrator's energy strays on the chaotic 135° double pendulum
//! (`scenes/double_pendulum_135.toml`): the worst |E − E₀| in each tenth of a long
//! run, in m·g·L (6.94 J), so that a bounded error (symmetric and symplectic schemes)
//! and a drifting one read apart. `gauss4` at dt = 1/60 s over 600 s by default.
//!
//! `cargo run --release --example energy_bound [-- INTEGRATOR [STEPS_PER_SECOND [SECONDS]]]`

use plume::Integrator;
use plume_scene::Scene;
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let integrator: Integrator = args
        .next()
        .unwrap_or_else(|| "gauss4".into())
        .parse()
        .unwrap_or_else(|e| panic!("{e}"));
    let rate: f64 = args
        .next()
        .map_or(60.0, |s| s.parse().expect("a rate in Hz"));
    let seconds: f64 = args.next().map_or(600.0, |s| s.parse().expect("seconds"));
    let scene = Scene::load("scenes/double_pendulum_135.toml").expect("the shipped scene");
    let (mut world, id) = scene.build().expect("a valid scene");
    world.set_integrator(integrator);
    let mgl = 9.81 * std::f64::consts::FRAC_1_SQRT_2; // upper link: 1 kg, com 0.7071 m
    let e0 = world.energy(id).total();
    let steps = (seconds * rate).round() as usize;
    let mut worst = [0.0f64; 10];
    let start = Instant::now();
    for k in 0..steps {
        if let Err(e) = world.step(1.0 / rate) {
            println!("{}: step {k} failed: {e}", integrator.name());
            return;
        }
        let de = ((world.energy(id).total() - e0) / mgl).abs();
        worst[k * 10 / steps] = worst[k * 10 / steps].max(de);
    }
    let tenths: Vec<String> = worst.iter().map(|x| format!("{x:.2e}")).collect();
    println!(
        "{} at 1/{rate} s over {seconds} s ({:.2} s of wall time): worst |E − E₀| per \
         tenth [m·g·L]: {}",
        integrator.name(),
        start.elapsed().as_secs_f64(),
        tenths.join(" ")
    );
}
