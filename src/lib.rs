#![doc = include_str!("../README.md")]
//!
//! This crate re-exports [`plume_core`], so the examples, tests and benchmarks at the
//! root of the repository run with plain `cargo test`, `cargo bench` and
//! `cargo run --example`.

pub use plume_core::*;
