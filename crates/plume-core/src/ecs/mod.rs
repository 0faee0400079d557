//! A small archetype ECS: entities, their components, and chunked queries.
//!
//! This module knows nothing of dynamics; it only stores plain values by type.
//!
//! # Why this storage
//!
//! The code that reads components (the dynamics passes) walks many entities
//! with the same few component types, every step, while the set of entities
//! and their component types changes rarely (scene set-up, an occasional
//! attach or detach). So the layout favours iteration over structural change:
//!
//! - **Archetypes.** All entities with exactly the same set of component types
//!   share one table, an *archetype*, with one column per type. A query visits
//!   only the archetypes whose type set contains the query's, and reads each
//!   column front to back. Adding or removing a component moves the entity to
//!   the neighbouring archetype; these moves are cached as edges, so repeating
//!   one skips the type-set lookup.
//! - **Chunked, dense columns.** Each column is a list of chunks of at most
//!   [`CHUNK_CAPACITY`] rows, each allocated once with that capacity, so growing
//!   a column never moves existing rows and a query hands out one chunk at a
//!   time as plain slices of equal length. Rows stay dense: removing a row
//!   swaps the archetype's last row into the hole, and the registry patches the
//!   one entity that moved.
//! - **Typed columns, no `unsafe`.** A column is a `Vec<Vec<T>>` behind a small
//!   type-erased trait; typed access goes through [`std::any::Any`]
//!   downcasting. Queries get disjoint `&mut` columns by walking an
//!   archetype's columns once with `iter_mut`, so there are no runtime borrow
//!   flags either: the borrow checker sees the whole `&mut Registry` borrowed.
//! - **Generational ids.** An [`Entity`] is an index plus a generation, so an id
//!   kept past its entity's despawn fails cleanly ([`NoSuchEntity`]) instead of
//!   reaching a newer entity in the same slot. Internal row locations are
//!   stale after any structural change and never leave the module.
//! - **A structure version.** [`Registry::structure_version`] changes exactly
//!   when the structure does, so callers can cache anything derived from it
//!   (say, a flattened chain) and rebuild only when the number moves.
//!
//! # Example
//! ```
//! use plume_core::ecs::Registry;
//!
//! struct Mass(f64);
//! struct Speed(f64);
//!
//! let mut registry = Registry::new();
//! let e = registry.spawn((Mass(2.0), Speed(3.0)));
//! registry.spawn((Mass(1.0),));
//!
//! let version = registry.structure_version();
//! for (_entities, (masses, speeds)) in registry.query::<(&Mass, &mut Speed)>() {
//!     for (m, s) in masses.iter().zip(speeds) {
//!         s.0 /= m.0;
//!     }
//! }
//! assert_eq!(registry.get::<Speed>(e).map(|s| s.0), Some(1.5));
//! assert_eq!(registry.structure_version(), version);
//! assert_eq!(registry.count_with::<Mass>(), 2);
//! ```

// The storage is safe Rust throughout; keep it so.
#![forbid(unsafe_code)]

mod archetype;
mod bundle;
mod column;
mod component;
mod entity;
mod query;
mod query_state;
mod registry;
#[cfg(test)]
mod tests;

pub use bundle::{Bundle, ValueVisitor};
pub use column::CHUNK_CAPACITY;
pub use component::{Component, TypeVisitor};
pub use entity::{Entity, NoSuchEntity};
pub use query::{Query, ReadOnlyQuery, ZipChunks};
pub use query_state::QueryState;
pub use registry::Registry;
