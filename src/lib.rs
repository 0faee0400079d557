pub use plume_core::*;
