//! Which instruction set and lane width the passes run with, chosen at run time.
//!
//! The default release build has no `target-cpu` flag; the passes are compiled once
//! for the baseline x86-64 target and again with AVX2 + FMA and with AVX-512, and each
//! group of articulations runs the widest one the CPU has (or the one a [`World`] is
//! told to use: [`World::set_simd`], or the `PLUME_SIMD` environment variable).
//!
//! What holds, bit for bit: within one multiply-add mode, every lane width gives each
//! member exactly the q̈ the one-at-a-time passes give it ([`Simd::Scalar`],
//! [`Simd::Avx2`] and [`Simd::Avx512`] all fuse multiply-adds, so they agree with
//! each other to the bit). [`Simd::Baseline`] does not fuse, so it agrees with the
//! others only to rounding.
//!
//! [`World`]: crate::World
//! [`World::set_simd`]: crate::World::set_simd

use std::sync::OnceLock;

/// A code path of the passes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Simd {
    /// The baseline x86-64 build: one articulation at a time, multiply and add
    /// rounded separately. What a CPU without AVX2 and FMA runs.
    Baseline,
    /// One articulation at a time, with fused multiply-adds (the passes of a single
    /// articulation on AVX2 and AVX-512 CPUs). Needs AVX2 and FMA: elsewhere a world
    /// asked for it runs [`Simd::Baseline`].
    Scalar,
    /// AVX2 + FMA: four same-shape articulations at once in 256-bit registers, the
    /// rest one at a time.
    Avx2,
    /// AVX-512: eight at once in 512-bit registers, then four, then one at a time.
    Avx512,
}

impl Simd {
    /// Every path, narrowest first.
    pub const ALL: [Simd; 4] = [Simd::Baseline, Simd::Scalar, Simd::Avx2, Simd::Avx512];

    /// The name `PLUME_SIMD` takes: `baseline`, `scalar`, `avx2`, `avx512`.
    pub fn name(self) -> &'static str {
        match self {
            Simd::Baseline => "baseline",
            Simd::Scalar => "scalar",
            Simd::Avx2 => "avx2",
            Simd::Avx512 => "avx512",
        }
    }

    /// The path called `name` (see [`Simd::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The widest path this CPU runs.
    pub fn detected() -> Simd {
        static DETECTED: OnceLock<Simd> = OnceLock::new();
        *DETECTED.get_or_init(detect)
    }

    /// The path a new [`crate::World`] starts with: `PLUME_SIMD` if it is set (and no
    /// wider than the CPU allows), else [`Simd::detected`]. A value that names no path
    /// is reported once on stderr and ignored, so that a typo in an A/B run is seen
    /// rather than silently measuring the default path.
    pub fn default_for_process() -> Simd {
        static DEFAULT: OnceLock<Simd> = OnceLock::new();
        *DEFAULT.get_or_init(|| match std::env::var("PLUME_SIMD") {
            Ok(name) => match Simd::from_name(name.trim()) {
                Some(s) => s.min(Simd::detected()),
                None => {
                    eprintln!(
                        "plume: PLUME_SIMD={name:?} names no path (baseline, scalar, avx2, \
                         avx512); using {}",
                        Simd::detected()
                    );
                    Simd::detected()
                }
            },
            Err(_) => Simd::detected(),
        })
    }

    /// The widest lane count this path uses (1, 4 or 8).
    pub fn lanes(self) -> usize {
        match self {
            Simd::Baseline | Simd::Scalar => 1,
            Simd::Avx2 => 4,
            Simd::Avx512 => 8,
        }
    }
}

impl std::fmt::Display for Simd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

fn detect() -> Simd {
    #[cfg(target_arch = "x86_64")]
    {
        let avx2 = std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
        if avx2 && std::is_x86_feature_detected!("avx512f") {
            return Simd::Avx512;
        }
        if avx2 {
            return Simd::Avx2;
        }
    }
    Simd::Baseline
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_paths_widen_in_order() {
        for s in Simd::ALL {
            assert_eq!(Simd::from_name(s.name()), Some(s));
        }
        assert_eq!(Simd::from_name("avx1024"), None);
        let lanes: Vec<usize> = Simd::ALL.iter().map(|s| s.lanes()).collect();
        assert_eq!(lanes, [1, 1, 4, 8]);
        // A world never runs wider than the CPU, whatever it asks for.
        let mut world = crate::World::new(glam::DVec3::ZERO);
        for s in Simd::ALL {
            assert_eq!(world.set_simd(s), s.min(Simd::detected()));
        }
        assert!(Simd::default_for_process() <= Simd::detected());
    }
}
