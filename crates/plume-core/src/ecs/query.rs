//! Queries: chunk-by-chunk iteration over every archetype that has a given
//! set of component types.
//!
//! A query is a type: `&T`, `&mut T`, or a tuple of queries (1 to 8
//! elements). For each matching archetype and each of its chunks, a query
//! yields the chunk's entity slice together with one slice per element, all
//! of the same length: `(&A, &mut B)` yields `(&[A], &mut [B])`.
//!
//! Disjoint `&mut` slices come out without `unsafe`: the archetype's columns
//! are walked once with `iter_mut`, each requested column is put into the
//! slot of its query element, and each element downcasts its own column and
//! splits it into per-chunk slices with `iter_mut`.

use std::any::{Any, TypeId};
use std::iter::Zip;

use super::archetype::Archetype;
use super::column::{ChunkIter, ChunkIterMut, Column};
use super::component::{Component, TypeInfo, TypeVisitor};
use super::entity::Entity;

/// A set of component types to iterate over, and how each is borrowed.
///
/// Implemented for `&T`, `&mut T` and tuples of 1 to 8 queries; the columns
/// it receives are of a type private to the ECS, so other implementations
/// are not possible in practice. A query must not name a component type
/// twice; [`Registry::query`](super::Registry::query) panics if it does.
pub trait Query {
    /// What one chunk yields: `&'a [T]`, `&'a mut [T]`, or a tuple of these.
    type Chunk<'a>;

    /// Iterator over the chunks of one archetype.
    type Chunks<'a>: Iterator<Item = Self::Chunk<'a>> + 'a;

    /// Calls `visitor.visit::<T>()` for each component type, in order.
    fn visit_types<V: TypeVisitor>(visitor: &mut V);

    /// Splits one archetype's columns into chunks. `columns` yields the
    /// archetype's column of each type in [`Self::visit_types`] order.
    fn chunks_mut<'a>(columns: &mut dyn Iterator<Item = &'a mut dyn Any>) -> Self::Chunks<'a>;
}

/// A [`Query`] that only reads, so it can run on a shared registry.
///
/// `&T` and tuples of read-only queries qualify; `&mut T` does not:
/// ```compile_fail
/// # use plume_core::ecs::Registry;
/// let registry = Registry::new();
/// registry.query_ref::<&mut u32>().count();
/// ```
pub trait ReadOnlyQuery: Query {
    /// Like [`Query::chunks_mut`], from shared columns.
    fn chunks<'a>(columns: &mut dyn Iterator<Item = &'a dyn Any>) -> Self::Chunks<'a>;
}

const MISSING: &str = "the registry passes one column per query type";
const WRONG_TYPE: &str = "the registry passes columns in query order";

impl<T: Component> Query for &T {
    type Chunk<'a> = &'a [T];
    type Chunks<'a> = ChunkIter<'a, T>;

    fn visit_types<V: TypeVisitor>(visitor: &mut V) {
        visitor.visit::<T>();
    }

    fn chunks_mut<'a>(columns: &mut dyn Iterator<Item = &'a mut dyn Any>) -> Self::Chunks<'a> {
        let column: &'a Column<T> = columns
            .next()
            .expect(MISSING)
            .downcast_mut()
            .expect(WRONG_TYPE);
        column.chunks()
    }
}

impl<T: Component> ReadOnlyQuery for &T {
    fn chunks<'a>(columns: &mut dyn Iterator<Item = &'a dyn Any>) -> Self::Chunks<'a> {
        let column: &'a Column<T> = columns
            .next()
            .expect(MISSING)
            .downcast_ref()
            .expect(WRONG_TYPE);
        column.chunks()
    }
}

impl<T: Component> Query for &mut T {
    type Chunk<'a> = &'a mut [T];
    type Chunks<'a> = ChunkIterMut<'a, T>;

    fn visit_types<V: TypeVisitor>(visitor: &mut V) {
        visitor.visit::<T>();
    }

    fn chunks_mut<'a>(columns: &mut dyn Iterator<Item = &'a mut dyn Any>) -> Self::Chunks<'a> {
        let column: &'a mut Column<T> = columns
            .next()
            .expect(MISSING)
            .downcast_mut()
            .expect(WRONG_TYPE);
        column.chunks_mut()
    }
}

/// The chunk iterator of a tuple query: advances one iterator per element in
/// lockstep and yields their items as a tuple.
#[derive(Debug)]
pub struct ZipChunks<T>(T);

macro_rules! impl_query {
    ($(($q:ident, $v:ident)),+) => {
        impl<$($q: Query),+> Query for ($($q,)+) {
            type Chunk<'a> = ($($q::Chunk<'a>,)+);
            type Chunks<'a> = ZipChunks<($($q::Chunks<'a>,)+)>;

            fn visit_types<V: TypeVisitor>(visitor: &mut V) {
                $($q::visit_types(visitor);)+
            }

            fn chunks_mut<'a>(
                columns: &mut dyn Iterator<Item = &'a mut dyn Any>,
            ) -> Self::Chunks<'a> {
                ZipChunks(($($q::chunks_mut(columns),)+))
            }
        }

        impl<$($q: ReadOnlyQuery),+> ReadOnlyQuery for ($($q,)+) {
            fn chunks<'a>(columns: &mut dyn Iterator<Item = &'a dyn Any>) -> Self::Chunks<'a> {
                ZipChunks(($($q::chunks(columns),)+))
            }
        }

        impl<$($q: Iterator),+> Iterator for ZipChunks<($($q,)+)> {
            type Item = ($($q::Item,)+);

            fn next(&mut self) -> Option<Self::Item> {
                let ($($v,)+) = &mut self.0;
                Some(($($v.next()?,)+))
            }
        }
    };
}

/// Implements [`Query`] for the given tuple and for every shorter suffix.
macro_rules! impl_queries {
    ($head:tt $(, $tail:tt)*) => {
        impl_query!($head $(, $tail)*);
        impl_queries!($($tail),*);
    };
    () => {};
}

impl_queries!(
    (A, a),
    (B, b),
    (C, c),
    (D, d),
    (E, e),
    (F, f),
    (G, g),
    (H, h)
);

/// The most component types one query may name (the largest tuple impl).
pub(super) const MAX_TYPES: usize = 8;

/// A query's component types, checked once per query call. Fixed-size arrays, so
/// that running a query allocates nothing: queries run every step.
#[derive(Debug)]
pub(super) struct Plan {
    /// In the query's order: slot `i` receives the column of `order[i]`.
    pub(super) order: [TypeId; MAX_TYPES],
    /// The same ids sorted, for the archetype superset check.
    sorted: [TypeId; MAX_TYPES],
    /// How many of the entries are used.
    pub(super) len: usize,
}

/// Records visited types into a [`Plan`], panicking on a repeat.
struct PlanBuilder(Plan);

impl TypeVisitor for PlanBuilder {
    fn visit<T: Component>(&mut self) {
        let plan = &mut self.0;
        let info = TypeInfo::of::<T>();
        if plan.order[..plan.len].contains(&info.id) {
            panic!("query names the component type `{}` twice", info.name);
        }
        assert!(
            plan.len < MAX_TYPES,
            "a query names at most {MAX_TYPES} types"
        );
        plan.order[plan.len] = info.id;
        plan.len += 1;
    }
}

impl Plan {
    /// # Panics
    /// If `Q` names a type twice.
    pub(super) fn of<Q: Query>() -> Self {
        let unused = TypeId::of::<()>();
        let mut builder = PlanBuilder(Plan {
            order: [unused; MAX_TYPES],
            sorted: [unused; MAX_TYPES],
            len: 0,
        });
        Q::visit_types(&mut builder);
        let mut plan = builder.0;
        plan.sorted = plan.order;
        plan.sorted[..plan.len].sort_unstable();
        plan
    }

    /// The sorted ids of the query's types.
    pub(super) fn sorted(&self) -> &[TypeId] {
        &self.sorted[..self.len]
    }

    /// The slot of `ty` in the query order, if the query names it.
    fn slot(&self, ty: TypeId) -> Option<usize> {
        self.order[..self.len].iter().position(|t| *t == ty)
    }
}

/// Runs `Q` over `archetypes` with mutable access.
pub(crate) fn run_mut<'a, Q: Query>(
    archetypes: &'a mut [Archetype],
) -> impl Iterator<Item = (&'a [Entity], Q::Chunk<'a>)> + 'a {
    QueryIter {
        archetypes: archetypes.iter_mut(),
        plan: Plan::of::<Q>(),
        open: open_mut::<Q>,
        current: None,
    }
}

/// Runs the read-only `Q` over `archetypes`.
pub(crate) fn run<'a, Q: ReadOnlyQuery>(
    archetypes: &'a [Archetype],
) -> impl Iterator<Item = (&'a [Entity], Q::Chunk<'a>)> + 'a {
    QueryIter {
        archetypes: archetypes.iter(),
        plan: Plan::of::<Q>(),
        open: open::<Q>,
        current: None,
    }
}

/// The chunks of one archetype: its entity chunks zipped with the query's.
type ArchetypeChunks<'a, Q> = Zip<ChunkIter<'a, Entity>, <Q as Query>::Chunks<'a>>;

/// Splits `arch` into `Q`'s chunks, or `None` if it lacks one of `Q`'s types.
fn open_mut<'a, Q: Query>(plan: &Plan, arch: &'a mut Archetype) -> Option<ArchetypeChunks<'a, Q>> {
    if arch.len() == 0 || !arch.contains_all(plan.sorted()) {
        return None;
    }
    let (entities, types, columns) = arch.split_mut();
    let mut slots: [Option<&'a mut dyn Any>; MAX_TYPES] = Default::default();
    for (ty, column) in types.iter().zip(columns.iter_mut()) {
        if let Some(slot) = plan.slot(*ty) {
            slots[slot] = Some(column.as_any_mut());
        }
    }
    let mut picked = slots
        .into_iter()
        .take(plan.len)
        .map(|c| c.expect("a matched archetype"));
    Some(entities.chunks().zip(Q::chunks_mut(&mut picked)))
}

/// Like [`open_mut`], for a read-only query on a shared archetype.
fn open<'a, Q: ReadOnlyQuery>(plan: &Plan, arch: &'a Archetype) -> Option<ArchetypeChunks<'a, Q>> {
    if arch.len() == 0 || !arch.contains_all(plan.sorted()) {
        return None;
    }
    let (entities, types, columns) = arch.split();
    let mut slots: [Option<&'a dyn Any>; MAX_TYPES] = Default::default();
    for (ty, column) in types.iter().zip(columns) {
        if let Some(slot) = plan.slot(*ty) {
            slots[slot] = Some(column.as_any());
        }
    }
    let mut picked = slots
        .into_iter()
        .take(plan.len)
        .map(|c| c.expect("a matched archetype"));
    Some(entities.chunks().zip(Q::chunks(&mut picked)))
}

/// Walks archetypes `A`, opening each matching one into chunks `C`.
///
/// Generic over the chunk iterator rather than the query, so its type (the
/// registry's `impl Iterator`) depends on the query's types only through
/// `C`, which outlives the registry borrow by [`Query::Chunks`]' bound.
struct QueryIter<A: Iterator, C> {
    archetypes: A,
    plan: Plan,
    open: fn(&Plan, A::Item) -> Option<C>,
    current: Option<C>,
}

impl<A: Iterator, C: Iterator> Iterator for QueryIter<A, C> {
    type Item = C::Item;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(item) = self.current.as_mut().and_then(Iterator::next) {
                return Some(item);
            }
            let arch = self.archetypes.next()?;
            self.current = (self.open)(&self.plan, arch);
        }
    }
}

#[cfg(test)]
mod tests {
    use std::collections::HashSet;

    use super::super::{Registry, CHUNK_CAPACITY};
    use super::*;

    #[derive(Debug, PartialEq)]
    struct A(u32);
    #[derive(Debug, PartialEq)]
    struct B(f64);
    struct C;

    #[test]
    fn chunks_span_correctly_past_one_chunk() {
        let mut reg = Registry::new();
        let n = 2 * CHUNK_CAPACITY + 44;
        let ids: Vec<Entity> = (0..n as u32).map(|i| reg.spawn((A(i), B(0.0)))).collect();
        let lens: Vec<usize> = reg.query_ref::<&A>().map(|(e, _)| e.len()).collect();
        assert_eq!(lens, [CHUNK_CAPACITY, CHUNK_CAPACITY, 44]);
        for (entities, (a, b)) in reg.query::<(&A, &mut B)>() {
            assert!(entities.len() == a.len() && a.len() == b.len());
            for ((e, a), b) in entities.iter().zip(a).zip(b) {
                assert_eq!(*e, ids[a.0 as usize]);
                b.0 = f64::from(a.0);
            }
        }
        for &e in ids.iter().step_by(3) {
            reg.despawn(e).unwrap();
        }
        let mut seen = 0;
        for (entities, (a, b)) in reg.query_ref::<(&A, &B)>() {
            assert!(entities.len() <= CHUNK_CAPACITY);
            for ((e, a), b) in entities.iter().zip(a).zip(b) {
                assert_eq!(reg.get::<A>(*e), Some(a));
                assert_eq!(b.0, f64::from(a.0));
                seen += 1;
            }
        }
        assert_eq!(seen, reg.len());
    }

    #[test]
    fn every_matching_entity_is_seen_exactly_once() {
        let mut reg = Registry::new();
        let mut expected = HashSet::new();
        for i in 0..300u32 {
            let e = match i % 4 {
                0 => reg.spawn((A(i),)),
                1 => reg.spawn((A(i), B(1.0))),
                2 => reg.spawn((B(1.0), C, A(i))),
                _ => reg.spawn((B(1.0),)),
            };
            if i % 4 != 3 {
                expected.insert(e);
            }
        }
        let mut seen = HashSet::new();
        for (entities, a) in reg.query::<&A>() {
            for (e, a) in entities.iter().zip(a) {
                assert!(seen.insert(*e), "{e:?} seen twice");
                assert!(a.0 % 4 != 3);
            }
        }
        assert_eq!(seen, expected);
        let with_b = reg
            .query_ref::<(&B, &A)>()
            .map(|(e, _)| e.len())
            .sum::<usize>();
        assert_eq!(with_b, 150);
    }

    #[test]
    fn query_order_need_not_match_storage_order() {
        let mut reg = Registry::new();
        let e = reg.spawn((A(2), B(0.5), C));
        for (_, (_c, b, a)) in reg.query::<(&C, &mut B, &mut A)>() {
            b[0].0 *= 4.0;
            a[0].0 += 1;
        }
        assert_eq!(
            (reg.get::<A>(e), reg.get::<B>(e)),
            (Some(&A(3)), Some(&B(2.0)))
        );
        let nested: Vec<_> = reg.query_ref::<(&A, (&B, &C))>().collect();
        assert_eq!(nested.len(), 1);
        assert_eq!((nested[0].1).0, [A(3)]);
    }

    #[test]
    fn eight_element_queries_work() {
        let mut reg = Registry::new();
        reg.spawn((1u8, 2u16, 3u32, 4u64, 5i8, 6i16, 7i32, 8i64));
        let q = reg.query::<(&u8, &u16, &u32, &u64, &i8, &i16, &i32, &mut i64)>();
        let sums: Vec<i64> = q.map(|(_, (.., h))| h.iter().sum()).collect();
        assert_eq!(sums, [8]);
    }

    #[test]
    fn no_match_yields_nothing() {
        let mut reg = Registry::new();
        assert_eq!(reg.query::<&A>().count(), 0);
        let e = reg.spawn((A(1),));
        reg.despawn(e).unwrap();
        assert_eq!(
            reg.query_ref::<&A>().count(),
            0,
            "empty archetypes yield no chunk"
        );
        assert_eq!(reg.query_ref::<(&A, &B)>().count(), 0);
    }

    #[test]
    #[should_panic(expected = "query names the component type")]
    fn a_query_naming_a_type_twice_panics() {
        Registry::new().query::<(&A, &mut A)>().count();
    }
}
