//! An archetype: the table of all entities that have exactly one set of
//! component types.
//!
//! Each archetype keeps its type set sorted by [`TypeId`], one chunked column
//! per type in the same order, and an entity list chunked the same way, so row
//! `r` of every column belongs to entity `r` of the list. Rows are dense:
//! removal swaps the last row into the hole and reports the entity that moved,
//! so the registry can patch that one entity's location.

use std::any::TypeId;
use std::collections::HashMap;

use super::column::{Column, ErasedColumn};
use super::entity::Entity;

/// Index of an archetype in its registry.
///
/// Archetypes are never removed, so an id stays valid for the registry's
/// lifetime; an entity's archetype id, though, is stale after any insert or
/// remove that moves that entity.
#[derive(Copy, Clone, PartialEq, Eq, Hash, Debug)]
pub(crate) struct ArchetypeId(pub(crate) u32);

impl ArchetypeId {
    /// The id as an index into the registry's archetype list.
    pub(crate) fn index(self) -> usize {
        self.0 as usize
    }
}

/// Index of a row within an archetype.
///
/// Stale after any structural change to that archetype: a swap-remove moves
/// the last row into the removed one.
#[derive(Copy, Clone, PartialEq, Eq, Debug)]
pub(crate) struct Row(pub(crate) u32);

impl Row {
    /// The row as an index into the columns.
    pub(crate) fn index(self) -> usize {
        self.0 as usize
    }

    fn from_index(index: usize) -> Self {
        Row(u32::try_from(index).expect("more than u32::MAX rows in an archetype"))
    }
}

/// The storage of all entities with one set of component types.
pub(crate) struct Archetype {
    /// The component types, sorted and distinct.
    types: Vec<TypeId>,
    /// `columns[i]` stores the values of `types[i]`.
    columns: Vec<Box<dyn ErasedColumn>>,
    /// `entities[r]` owns row `r` of every column.
    entities: Column<Entity>,
    /// Cache: the archetype reached by adding a component type.
    pub(crate) add_edges: HashMap<TypeId, ArchetypeId>,
    /// Cache: the archetype reached by removing a component type.
    pub(crate) remove_edges: HashMap<TypeId, ArchetypeId>,
}

impl Archetype {
    /// An empty archetype over the given columns, which must have distinct
    /// types and no rows; they may come in any order.
    pub(crate) fn new(mut columns: Vec<(TypeId, Box<dyn ErasedColumn>)>) -> Self {
        columns.sort_unstable_by_key(|(id, _)| *id);
        debug_assert!(columns.windows(2).all(|w| w[0].0 != w[1].0));
        debug_assert!(columns.iter().all(|(_, c)| c.len() == 0));
        let (types, columns) = columns.into_iter().unzip();
        Self {
            types,
            columns,
            entities: Column::new(),
            add_edges: HashMap::new(),
            remove_edges: HashMap::new(),
        }
    }

    /// Number of entities (rows).
    pub(crate) fn len(&self) -> usize {
        self.entities.len()
    }

    /// The position of `ty` in [`Self::types`], if present.
    fn position(&self, ty: TypeId) -> Option<usize> {
        self.types.binary_search(&ty).ok()
    }

    /// Whether the archetype stores `ty`.
    pub(crate) fn contains(&self, ty: TypeId) -> bool {
        self.position(ty).is_some()
    }

    /// Whether the archetype stores every type of `sorted`, a sorted list.
    pub(crate) fn contains_all(&self, sorted: &[TypeId]) -> bool {
        let mut mine = self.types.iter();
        sorted.iter().all(|ty| mine.any(|m| m == ty))
    }

    /// The typed column of `T`, if the archetype stores `T`.
    pub(crate) fn column<T: 'static>(&self) -> Option<&Column<T>> {
        let column = &self.columns[self.position(TypeId::of::<T>())?];
        column.as_any().downcast_ref()
    }

    /// The typed column of `T`, mutably, if the archetype stores `T`.
    pub(crate) fn column_mut<T: 'static>(&mut self) -> Option<&mut Column<T>> {
        let i = self.position(TypeId::of::<T>())?;
        self.columns[i].as_any_mut().downcast_mut()
    }

    /// The entity list, the sorted types and the columns, borrowed apart so
    /// that a query can take several columns mutably at once.
    pub(crate) fn split_mut(
        &mut self,
    ) -> (&Column<Entity>, &[TypeId], &mut [Box<dyn ErasedColumn>]) {
        (&self.entities, &self.types, &mut self.columns)
    }

    /// The entity list, the sorted types and the columns, shared.
    pub(crate) fn split(&self) -> (&Column<Entity>, &[TypeId], &[Box<dyn ErasedColumn>]) {
        (&self.entities, &self.types, &self.columns)
    }

    /// The row the next pushed entity will get.
    pub(crate) fn next_row(&self) -> Row {
        Row::from_index(self.entities.len())
    }

    /// Appends `e` as a new row and returns the row. The caller must push one
    /// value onto every column before the next structural operation.
    pub(crate) fn push_entity(&mut self, e: Entity) -> Row {
        let row = self.next_row();
        self.entities.push(e);
        row
    }

    /// Removes `row`, dropping its values; returns the entity that moved into
    /// the row, if any (none when `row` was the last row).
    pub(crate) fn remove_row(&mut self, row: Row) -> Option<Entity> {
        for column in &mut self.columns {
            column.swap_remove_drop(row.index());
        }
        self.swap_remove_entity(row)
    }

    /// Moves the entity at `row` to the end of `target`: every column that
    /// `target` also has gives its value to `target`'s column.
    ///
    /// Columns that `target` lacks are left alone, so the caller must have
    /// swap-removed `row` from them already (see `Registry::remove`). Columns
    /// of `target` that `self` lacks are not pushed; the caller pushes them.
    /// Returns the entity's new row in `target` and the entity that moved into
    /// `row` here, if any.
    pub(crate) fn move_row(&mut self, row: Row, target: &mut Archetype) -> (Row, Option<Entity>) {
        for (ty, column) in self.types.iter().zip(&mut self.columns) {
            if let Some(j) = target.position(*ty) {
                column.swap_remove_into(row.index(), target.columns[j].as_mut());
            }
        }
        let e = *self.entities.get(row.index()).expect("row in bounds");
        let moved = self.swap_remove_entity(row);
        (target.push_entity(e), moved)
    }

    fn swap_remove_entity(&mut self, row: Row) -> Option<Entity> {
        self.entities.swap_remove(row.index());
        debug_assert!(self.columns.iter().all(|c| c.len() == self.len()));
        self.entities.get(row.index()).copied()
    }

    /// New, empty columns of this archetype's types, except `skip`.
    pub(crate) fn empty_columns(
        &self,
        skip: Option<TypeId>,
    ) -> Vec<(TypeId, Box<dyn ErasedColumn>)> {
        self.types
            .iter()
            .zip(&self.columns)
            .filter(|(ty, _)| Some(**ty) != skip)
            .map(|(ty, column)| (*ty, column.new_empty()))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn archetype_of<T: Send + Sync + 'static>() -> Archetype {
        Archetype::new(vec![(TypeId::of::<T>(), Box::new(Column::<T>::new()))])
    }

    fn fake(index: u32) -> Entity {
        Entity::from_raw_parts(index, 0)
    }

    fn spawn_u32(archetype: &mut Archetype, e: Entity, value: u32) -> Row {
        let row = archetype.push_entity(e);
        archetype.column_mut::<u32>().unwrap().push(value);
        row
    }

    #[test]
    fn remove_row_reports_the_moved_entity() {
        let mut arch = archetype_of::<u32>();
        let (a, b, c) = (fake(0), fake(1), fake(2));
        for (i, e) in [a, b, c].into_iter().enumerate() {
            assert_eq!(spawn_u32(&mut arch, e, i as u32), Row(i as u32));
        }
        assert_eq!(arch.remove_row(Row(0)), Some(c));
        assert_eq!(arch.column::<u32>().unwrap().get(0), Some(&2));
        assert_eq!(arch.remove_row(Row(1)), None);
        assert_eq!(arch.len(), 1);
    }

    #[test]
    fn move_row_carries_shared_columns() {
        let mut src = archetype_of::<u32>();
        let mut columns = src.empty_columns(None);
        columns.push((TypeId::of::<u8>(), Box::new(Column::<u8>::new())));
        let mut dst = Archetype::new(columns);
        let (a, b) = (fake(0), fake(1));
        spawn_u32(&mut src, a, 10);
        spawn_u32(&mut src, b, 11);
        let (row, moved) = src.move_row(Row(0), &mut dst);
        dst.column_mut::<u8>().unwrap().push(7);
        assert_eq!((row, moved), (Row(0), Some(b)));
        assert_eq!(dst.column::<u32>().unwrap().get(0), Some(&10));
        assert_eq!(dst.split().0.get(0), Some(&a));
        assert_eq!(src.column::<u32>().unwrap().get(0), Some(&11));
    }

    #[test]
    fn types_are_sorted_and_checked_as_a_set() {
        let mut columns = archetype_of::<u32>().empty_columns(None);
        columns.push((TypeId::of::<u8>(), Box::new(Column::<u8>::new())));
        columns.push((TypeId::of::<u64>(), Box::new(Column::<u64>::new())));
        let arch = Archetype::new(columns);
        assert!(arch.split().1.windows(2).all(|w| w[0] < w[1]));
        let mut query = vec![TypeId::of::<u64>(), TypeId::of::<u8>()];
        query.sort();
        assert!(arch.contains_all(&query));
        query.push(TypeId::of::<i8>());
        query.sort();
        assert!(!arch.contains_all(&query));
        assert!(arch.contains(TypeId::of::<u32>()));
        assert!(arch.column::<i8>().is_none());
    }
}
