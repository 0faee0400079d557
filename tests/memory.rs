//! Memory per link of a large same-shape batch: everything the world holds for it —
//! ECS components, chain constants, state, saved state, scratch and integrator
//! buffers — counted as live heap bytes by a counting global allocator (so the
//! number is exact, unlike a process's resident size).

use glam::{DMat3, DVec3};
use plume::{ArticulationSpec, Body, Joint, LinkSpec, World};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering};

/// The system allocator, counting the bytes it has handed out and not got back.
struct Counting;

static LIVE: AtomicIsize = AtomicIsize::new(0);
/// The most `LIVE` has been since the last reset.
static PEAK: AtomicIsize = AtomicIsize::new(0);

fn grew(bytes: isize) {
    let now = LIVE.fetch_add(bytes, Ordering::Relaxed) + bytes;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

// SAFETY: every call forwards to `System` with the caller's arguments unchanged;
// the counter only observes sizes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        grew(layout.size() as isize);
        // SAFETY: the caller upholds `alloc`'s contract, which `System` shares.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as isize, Ordering::Relaxed);
        // SAFETY: `ptr` came from `alloc` above with this `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        grew(new_size as isize - layout.size() as isize);
        // SAFETY: as for `dealloc`, and `new_size` is the caller's valid size.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn thesis_double_pendulum() -> ArticulationSpec {
    let cube = Body::new(
        1.0,
        DVec3::new(0.0, -std::f64::consts::FRAC_1_SQRT_2, 0.0),
        DMat3::from_diagonal(DVec3::splat(1.0 / 6.0)),
    );
    ArticulationSpec::new()
        .link(LinkSpec::new("link1", cube, Joint::revolute(DVec3::Z)).q(0.785))
        .link(
            LinkSpec::new(
                "link2",
                cube,
                Joint::revolute(DVec3::Z)
                    .at(DVec3::new(0.0, -std::f64::consts::SQRT_2, 0.0), DVec3::ZERO),
            )
            .parent("link1"),
        )
}

#[test]
fn a_batch_of_double_pendulums_takes_at_most_a_kibibyte_per_link() {
    let copies = 100_000;
    let links = (2 * copies) as f64;
    let spec = thesis_double_pendulum();
    let before = LIVE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let per_link = |bytes: isize| (bytes - before) as f64 / links;
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    for _ in 0..copies {
        world.add_articulation(&spec).unwrap();
    }
    let ecs = per_link(LIVE.load(Ordering::Relaxed));
    world.step(1.0 / 60.0).unwrap(); // builds the chains, sizes every buffer
    let _ = world.q(world.articulation_ids().next().unwrap()); // syncs the ECS
    let held = per_link(LIVE.load(Ordering::Relaxed));
    let peak = per_link(PEAK.load(Ordering::Relaxed));
    println!(
        "{copies} double pendulums: {held:.0} bytes per link held ({ecs:.0} of them the ECS), \
         {peak:.0} at the peak of building"
    );
    assert!(held <= 1024.0, "{held:.0} bytes per link");
    // What the allocator keeps from building shows in a process's resident size.
    assert!(peak <= 1024.0, "{peak:.0} bytes per link at the peak");
    drop(world);
}
