use glam::{DMat3, DVec3};
use plume::{ArticulationSpec, Body, Joint, LinkSpec, World};
fn main() {
    let n: usize = std::env::args().nth(1).map_or(1, |s| s.parse().unwrap());
    let cube = Body::new(1.0, DVec3::new(0.0, -0.7071, 0.0), DMat3::from_diagonal(DVec3::splat(1.0 / 6.0)));
    let mut spec = ArticulationSpec::new();
    for i in 0..n {
        let mut l = LinkSpec::new(format!("l{i}"), cube, Joint::revolute(DVec3::Z).at(DVec3::new(0.0, if i == 0 { 0.0 } else { -1.4142 }, 0.0), DVec3::ZERO)).q(0.1);
        if i > 0 { l = l.parent(format!("l{}", i - 1)); }
        spec = spec.link(l);
    }
    let mut w = World::new(DVec3::new(0.0, -9.81, 0.0));
    w.add_articulation(&spec).unwrap();
    let t = std::time::Instant::now();
    let steps: usize = std::env::args().nth(2).map_or(2_000_000 / n, |s| s.parse().unwrap());
    for _ in 0..steps { let _ = w.step(1e-4); }
    println!("{:.1} ns/step", t.elapsed().as_nanos() as f64 / steps as f64);
}
