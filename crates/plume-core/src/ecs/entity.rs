//! Entity ids and the generational allocator that hands them out.
//!
//! An [`Entity`] is a slot index plus a generation. Despawning frees the slot
//! and bumps its generation, so every copy of the old id stops matching and
//! fails cleanly instead of reaching whatever entity reuses the slot.

use super::archetype::{ArchetypeId, Row};

/// A handle to an entity in a [`Registry`](super::Registry).
///
/// The id stays valid until the entity is despawned; after that it is stale
/// for good: every lookup with it fails, even once its slot is reused, because
/// the reused slot carries a new generation.
#[derive(Copy, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Entity {
    index: u32,
    generation: u32,
}

impl Entity {
    /// The slot index. Unique among live entities; reused after a despawn.
    pub fn index(self) -> u32 {
        self.index
    }

    /// How many times this slot had been freed when the id was handed out.
    pub fn generation(self) -> u32 {
        self.generation
    }

    /// An id from its parts, for tests that need ids without an allocator.
    #[cfg(test)]
    pub(crate) fn from_raw_parts(index: u32, generation: u32) -> Self {
        Self { index, generation }
    }
}

/// The error for an operation on an entity that is not alive.
#[derive(Debug, thiserror::Error, PartialEq, Eq, Clone, Copy)]
#[error("entity {0:?} does not exist (despawned or never spawned)")]
pub struct NoSuchEntity(pub Entity);

/// Where a live entity's components are stored.
///
/// Stale after any structural change of the registry (spawn, despawn, or an
/// insert or remove that moves an entity): swap-removal moves other rows.
#[derive(Copy, Clone, PartialEq, Eq, Debug)]
pub(crate) struct Location {
    /// The archetype holding the entity.
    pub(crate) archetype: ArchetypeId,
    /// The entity's row within that archetype.
    pub(crate) row: Row,
}

/// One slot of the allocator.
#[derive(Debug)]
struct Slot {
    /// The generation of the id that owns the slot now, or of the next id to
    /// be handed out if the slot is free.
    generation: u32,
    /// `Some` while the slot's entity is alive.
    location: Option<Location>,
}

/// Generational index allocator with a free list, plus each live entity's
/// [`Location`].
#[derive(Debug, Default)]
pub(crate) struct Entities {
    slots: Vec<Slot>,
    /// Indices of free slots, reused last-freed first.
    free: Vec<u32>,
    /// Number of live entities.
    live: usize,
}

impl Entities {
    /// Number of live entities.
    pub(crate) fn len(&self) -> usize {
        self.live
    }

    /// Hands out a new id located at `location`, reusing a free slot if any.
    pub(crate) fn alloc(&mut self, location: Location) -> Entity {
        self.live += 1;
        if let Some(index) = self.free.pop() {
            let slot = &mut self.slots[index as usize];
            slot.location = Some(location);
            return Entity {
                index,
                generation: slot.generation,
            };
        }
        let index = u32::try_from(self.slots.len()).expect("more than u32::MAX entities");
        self.slots.push(Slot {
            generation: 0,
            location: Some(location),
        });
        Entity {
            index,
            generation: 0,
        }
    }

    /// Frees `e` and returns where it was stored.
    pub(crate) fn free(&mut self, e: Entity) -> Result<Location, NoSuchEntity> {
        let slot = self
            .slots
            .get_mut(e.index as usize)
            .filter(|slot| slot.generation == e.generation)
            .ok_or(NoSuchEntity(e))?;
        let location = slot.location.take().ok_or(NoSuchEntity(e))?;
        self.live -= 1;
        // A slot whose generation would wrap is retired rather than reused, so
        // an old id can never match again.
        if let Some(next) = slot.generation.checked_add(1) {
            slot.generation = next;
            self.free.push(e.index);
        }
        Ok(location)
    }

    /// Where `e` is stored, or `None` if it is not alive.
    pub(crate) fn location(&self, e: Entity) -> Option<Location> {
        let slot = self.slots.get(e.index as usize)?;
        if slot.generation == e.generation {
            slot.location
        } else {
            None
        }
    }

    /// Records that the live entity `e` now lives at `location`.
    ///
    /// # Panics
    /// If `e` is not alive.
    pub(crate) fn set_location(&mut self, e: Entity, location: Location) {
        let slot = &mut self.slots[e.index as usize];
        assert!(
            slot.generation == e.generation && slot.location.is_some(),
            "set_location on dead entity {e:?}"
        );
        slot.location = Some(location);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(row: u32) -> Location {
        Location {
            archetype: ArchetypeId(0),
            row: Row(row),
        }
    }

    #[test]
    fn ids_are_distinct_and_located() {
        let mut entities = Entities::default();
        let a = entities.alloc(at(0));
        let b = entities.alloc(at(1));
        assert_ne!(a, b);
        assert_eq!(entities.len(), 2);
        assert_eq!(entities.location(b), Some(at(1)));
        entities.set_location(b, at(0));
        assert_eq!(entities.location(b), Some(at(0)));
    }

    #[test]
    fn a_freed_slot_is_reused_with_a_new_generation() {
        let mut entities = Entities::default();
        let old = entities.alloc(at(0));
        assert_eq!(entities.free(old), Ok(at(0)));
        assert_eq!(entities.free(old), Err(NoSuchEntity(old)));
        let new = entities.alloc(at(0));
        assert_eq!(new.index(), old.index());
        assert_eq!(new.generation(), old.generation() + 1);
        assert_eq!(entities.location(old), None);
        assert_eq!(entities.free(old), Err(NoSuchEntity(old)));
        assert_eq!(entities.len(), 1);
    }

    #[test]
    fn a_slot_about_to_wrap_is_retired() {
        let mut entities = Entities::default();
        let e = entities.alloc(at(0));
        entities.slots[0].generation = u32::MAX;
        let e = Entity {
            generation: u32::MAX,
            ..e
        };
        entities.free(e).unwrap();
        assert_ne!(entities.alloc(at(0)).index(), e.index());
    }

    #[test]
    fn error_message_names_the_entity() {
        let e = Entity {
            index: 7,
            generation: 2,
        };
        let message = NoSuchEntity(e).to_string();
        assert!(message.contains("index: 7") && message.contains("generation: 2"));
    }
}
