//! Placeholder: the archetype ECS is being written.
