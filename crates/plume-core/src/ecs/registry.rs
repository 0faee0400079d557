//! The registry: the ECS world that owns every entity and component.

use std::any::TypeId;
use std::collections::HashMap;
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};

use super::archetype::{Archetype, ArchetypeId};
use super::bundle::{Bundle, EmptyColumns, PushValues};
use super::column::{Column, ErasedColumn};
use super::component::{assert_distinct, CollectTypes, Component};
use super::entity::{Entities, Entity, Location, NoSuchEntity};
use super::query::{self, Query, ReadOnlyQuery};

/// The ECS world: entities, their components, and the archetypes that store
/// them.
///
/// Every operation that changes which components an entity has, or which
/// entities exist, is a *structural change* and bumps
/// [`structure_version`](Self::structure_version).
pub struct Registry {
    entities: Entities,
    /// Indexed by [`ArchetypeId`]; archetypes are never removed.
    archetypes: Vec<Archetype>,
    /// Sorted component type set to its archetype.
    by_types: HashMap<Box<[TypeId]>, ArchetypeId>,
    /// Cache: a bundle type to the archetype it spawns into.
    by_bundle: HashMap<TypeId, ArchetypeId>,
    structure_version: u64,
    /// Distinguishes registries, so a [`QueryState`](super::QueryState) can tell
    /// which one its cached archetype indices belong to.
    id: u64,
}

impl Default for Registry {
    fn default() -> Self {
        Self::new()
    }
}

impl fmt::Debug for Registry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Registry")
            .field("len", &self.len())
            .field("archetype_count", &self.archetype_count())
            .field("structure_version", &self.structure_version)
            .finish_non_exhaustive()
    }
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        static NEXT_ID: AtomicU64 = AtomicU64::new(0);
        Self {
            entities: Entities::default(),
            archetypes: Vec::new(),
            by_types: HashMap::new(),
            by_bundle: HashMap::new(),
            structure_version: 0,
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
        }
    }

    /// Identifies this registry among all registries of the process.
    pub(crate) fn id(&self) -> u64 {
        self.id
    }

    /// The archetypes, indexed by [`ArchetypeId`]; never shrinks.
    pub(crate) fn archetypes(&self) -> &[Archetype] {
        &self.archetypes
    }

    /// The archetypes, mutably (their set is not changed through this).
    pub(crate) fn archetypes_mut(&mut self) -> &mut [Archetype] {
        &mut self.archetypes
    }

    /// Creates an entity with the components of `bundle`.
    ///
    /// # Panics
    /// If `bundle` repeats a component type, e.g. `(1u32, 2u32)`.
    pub fn spawn<B: Bundle>(&mut self, bundle: B) -> Entity {
        let archetype = self.bundle_archetype::<B>();
        let arch = &mut self.archetypes[archetype.index()];
        let row = arch.next_row();
        let e = self.entities.alloc(Location { archetype, row });
        arch.push_entity(e);
        bundle.visit_values(&mut PushValues(arch));
        self.structure_version += 1;
        e
    }

    /// Destroys `e` and drops its components.
    pub fn despawn(&mut self, e: Entity) -> Result<(), NoSuchEntity> {
        let location = self.entities.free(e)?;
        let arch = &mut self.archetypes[location.archetype.index()];
        if let Some(moved) = arch.remove_row(location.row) {
            self.entities.set_location(moved, location);
        }
        self.structure_version += 1;
        Ok(())
    }

    /// Whether `e` is alive: spawned and not yet despawned.
    pub fn is_alive(&self, e: Entity) -> bool {
        self.entities.location(e).is_some()
    }

    /// Number of live entities.
    pub fn len(&self) -> usize {
        self.entities.len()
    }

    /// Whether no entity is alive.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Gives `e` the component `value`.
    ///
    /// If `e` already has a `T`, the value is replaced in place and the old
    /// one returned; that is not a structural change. Otherwise `e` moves to
    /// the archetype with `T` added and `Ok(None)` is returned.
    pub fn insert<T: Component>(&mut self, e: Entity, value: T) -> Result<Option<T>, NoSuchEntity> {
        let old = self.location(e)?;
        let source = &mut self.archetypes[old.archetype.index()];
        if let Some(column) = source.column_mut::<T>() {
            let slot = column.get_mut(old.row.index()).expect("a live row");
            return Ok(Some(std::mem::replace(slot, value)));
        }
        let target = self.add_edge::<T>(old.archetype);
        let (src, dst) = two_mut(&mut self.archetypes, old.archetype, target);
        let (row, moved) = src.move_row(old.row, dst);
        dst.column_mut::<T>().expect("the target has T").push(value);
        self.relocate(
            e,
            old,
            Location {
                archetype: target,
                row,
            },
            moved,
        );
        Ok(None)
    }

    /// Takes the component `T` away from `e` and returns it, moving `e` to
    /// the archetype without `T`; `Ok(None)`, with no structural change, if
    /// `e` has no `T`.
    pub fn remove<T: Component>(&mut self, e: Entity) -> Result<Option<T>, NoSuchEntity> {
        let old = self.location(e)?;
        let source = &mut self.archetypes[old.archetype.index()];
        let Some(column) = source.column_mut::<T>() else {
            return Ok(None);
        };
        // `T`'s column gives up the row first; `move_row` then leaves it alone
        // because the target has no `T`.
        let value = column.swap_remove(old.row.index());
        let target = self.remove_edge::<T>(old.archetype);
        let (src, dst) = two_mut(&mut self.archetypes, old.archetype, target);
        let (row, moved) = src.move_row(old.row, dst);
        self.relocate(
            e,
            old,
            Location {
                archetype: target,
                row,
            },
            moved,
        );
        Ok(Some(value))
    }

    /// `e`'s component `T`, if `e` is alive and has one.
    pub fn get<T: Component>(&self, e: Entity) -> Option<&T> {
        let location = self.entities.location(e)?;
        let arch = &self.archetypes[location.archetype.index()];
        arch.column::<T>()?.get(location.row.index())
    }

    /// `e`'s component `T`, mutably, if `e` is alive and has one. Changing the
    /// value is not a structural change.
    pub fn get_mut<T: Component>(&mut self, e: Entity) -> Option<&mut T> {
        let location = self.entities.location(e)?;
        let arch = &mut self.archetypes[location.archetype.index()];
        arch.column_mut::<T>()?.get_mut(location.row.index())
    }

    /// Whether `e` is alive and has a component `T`.
    pub fn has<T: Component>(&self, e: Entity) -> bool {
        self.entities.location(e).is_some_and(|location| {
            self.archetypes[location.archetype.index()].contains(TypeId::of::<T>())
        })
    }

    /// A counter that increments on every structural change: each spawn, each
    /// despawn, each insert of a component type the entity did not have, and
    /// each remove that took a component away. Replacing a value, `get_mut`
    /// and queries leave it unchanged, so a cache of anything derived from
    /// the registry's structure stays valid while this number does.
    pub fn structure_version(&self) -> u64 {
        self.structure_version
    }

    /// Whether some archetype stores a column of `T`, even an empty one.
    pub fn has_column<T: Component>(&self) -> bool {
        let ty = TypeId::of::<T>();
        self.archetypes.iter().any(|arch| arch.contains(ty))
    }

    /// Number of live entities that have a component `T`.
    pub fn count_with<T: Component>(&self) -> usize {
        let ty = TypeId::of::<T>();
        self.archetypes
            .iter()
            .filter(|arch| arch.contains(ty))
            .map(Archetype::len)
            .sum()
    }

    /// Number of archetypes created so far (they are never removed).
    pub fn archetype_count(&self) -> usize {
        self.archetypes.len()
    }

    /// Iterates, chunk by chunk, over every entity that has all of `Q`'s
    /// component types. Each item is a chunk's entities and `Q`'s slices for
    /// that chunk, all of one length of at most
    /// [`CHUNK_CAPACITY`](super::CHUNK_CAPACITY).
    ///
    /// # Panics
    /// If `Q` names a component type twice, e.g. `(&A, &mut A)`.
    pub fn query<Q: Query>(&mut self) -> impl Iterator<Item = (&[Entity], Q::Chunk<'_>)> + '_ {
        query::run_mut::<Q>(&mut self.archetypes)
    }

    /// Like [`query`](Self::query), for queries that only read.
    ///
    /// # Panics
    /// If `Q` names a component type twice.
    pub fn query_ref<Q: ReadOnlyQuery>(
        &self,
    ) -> impl Iterator<Item = (&[Entity], Q::Chunk<'_>)> + '_ {
        query::run::<Q>(&self.archetypes)
    }

    fn location(&self, e: Entity) -> Result<Location, NoSuchEntity> {
        self.entities.location(e).ok_or(NoSuchEntity(e))
    }

    /// Records a move of `e` from `old` to `new`; `moved` is the entity that
    /// took `e`'s old row. Counts as one structural change.
    fn relocate(&mut self, e: Entity, old: Location, new: Location, moved: Option<Entity>) {
        self.entities.set_location(e, new);
        if let Some(moved) = moved {
            self.entities.set_location(moved, old);
        }
        self.structure_version += 1;
    }

    /// The archetype `B` spawns into, created on first use.
    fn bundle_archetype<B: Bundle>(&mut self) -> ArchetypeId {
        if let Some(&id) = self.by_bundle.get(&TypeId::of::<B>()) {
            return id;
        }
        let mut types = CollectTypes::default();
        B::visit_types(&mut types);
        assert_distinct(&types.0, "bundle");
        let mut columns = EmptyColumns::default();
        B::visit_types(&mut columns);
        let id = self.archetype_with(columns.0);
        self.by_bundle.insert(TypeId::of::<B>(), id);
        id
    }

    /// The archetype reached from `source` by adding `T`.
    fn add_edge<T: Component>(&mut self, source: ArchetypeId) -> ArchetypeId {
        let ty = TypeId::of::<T>();
        if let Some(&id) = self.archetypes[source.index()].add_edges.get(&ty) {
            return id;
        }
        let mut columns = self.archetypes[source.index()].empty_columns(None);
        columns.push((ty, Box::new(Column::<T>::new())));
        let target = self.archetype_with(columns);
        self.link(source, target, ty);
        target
    }

    /// The archetype reached from `source` by removing `T`.
    fn remove_edge<T: Component>(&mut self, source: ArchetypeId) -> ArchetypeId {
        let ty = TypeId::of::<T>();
        if let Some(&id) = self.archetypes[source.index()].remove_edges.get(&ty) {
            return id;
        }
        let columns = self.archetypes[source.index()].empty_columns(Some(ty));
        let target = self.archetype_with(columns);
        self.link(target, source, ty);
        target
    }

    /// Caches that adding `ty` to `without` gives `with`, and the reverse.
    fn link(&mut self, without: ArchetypeId, with: ArchetypeId, ty: TypeId) {
        self.archetypes[without.index()].add_edges.insert(ty, with);
        self.archetypes[with.index()]
            .remove_edges
            .insert(ty, without);
    }

    /// The archetype over exactly these columns' types, created from the
    /// (empty) columns if it does not exist yet.
    fn archetype_with(&mut self, columns: Vec<(TypeId, Box<dyn ErasedColumn>)>) -> ArchetypeId {
        let mut key: Vec<TypeId> = columns.iter().map(|(ty, _)| *ty).collect();
        key.sort_unstable();
        if let Some(&id) = self.by_types.get(key.as_slice()) {
            return id;
        }
        let index = u32::try_from(self.archetypes.len()).expect("more than u32::MAX archetypes");
        let id = ArchetypeId(index);
        self.archetypes.push(Archetype::new(columns));
        self.by_types.insert(key.into_boxed_slice(), id);
        id
    }
}

/// Two distinct archetypes, both mutably.
fn two_mut(
    archetypes: &mut [Archetype],
    a: ArchetypeId,
    b: ArchetypeId,
) -> (&mut Archetype, &mut Archetype) {
    let (a, b) = (a.index(), b.index());
    assert_ne!(a, b, "an archetype cannot move rows into itself");
    if a < b {
        let (low, high) = archetypes.split_at_mut(b);
        (&mut low[a], &mut high[0])
    } else {
        let (low, high) = archetypes.split_at_mut(a);
        (&mut high[0], &mut low[b])
    }
}
