//! plume-core (being written).
pub mod ecs;
