//! Cached queries for systems that run every step.
//!
//! [`Registry::query`](super::Registry::query) re-plans on every call: it lists the
//! query's types, sorts them and tests every archetype. That is fine now and then, but
//! a system that streams the same components every step should not pay it each time.
//! A [`QueryState`] remembers which archetypes match and where each queried column
//! sits in them. Archetypes are never removed and their column order never changes, so
//! the cache stays right; only archetypes created since the last call are examined.
//! Iteration is by closure, chunk by chunk, so no iterator state is built or moved.

use std::any::Any;
use std::marker::PhantomData;

use super::archetype::Archetype;
use super::entity::Entity;
use super::query::{Plan, Query, ReadOnlyQuery, MAX_TYPES};
use super::registry::Registry;

/// One matching archetype: its index and, per query slot, its column index.
#[derive(Clone, Copy, Debug)]
struct Matched {
    archetype: usize,
    columns: [usize; MAX_TYPES],
    /// `(column, slot)` pairs sorted by column, to hand out disjoint `&mut` columns
    /// in one forward walk.
    by_column: [(usize, usize); MAX_TYPES],
}

/// A query whose archetype matching is cached across calls.
///
/// ```
/// use plume_core::ecs::{QueryState, Registry};
/// struct Mass(f64);
/// struct Speed(f64);
/// let mut registry = Registry::new();
/// registry.spawn((Mass(2.0), Speed(3.0)));
/// let mut speeds = QueryState::<(&Mass, &mut Speed)>::new();
/// speeds.for_each_mut(&mut registry, |_entities, (m, s)| {
///     for (m, s) in m.iter().zip(s) {
///         s.0 /= m.0;
///     }
/// });
/// let mut total = 0.0;
/// QueryState::<&Speed>::new().for_each(&registry, |_, s| total += s.iter().map(|s| s.0).sum::<f64>());
/// assert_eq!(total, 1.5);
/// ```
#[derive(Debug)]
pub struct QueryState<Q: Query> {
    plan: Plan,
    /// The registry the cache describes (`None` before the first call).
    registry: Option<u64>,
    /// How many of that registry's archetypes have been examined.
    seen: usize,
    matched: Vec<Matched>,
    _query: PhantomData<fn() -> Q>,
}

impl<Q: Query> Default for QueryState<Q> {
    fn default() -> Self {
        Self::new()
    }
}

impl<Q: Query> QueryState<Q> {
    /// A query state with an empty cache.
    ///
    /// # Panics
    /// If `Q` names a component type twice.
    pub fn new() -> Self {
        Self {
            plan: Plan::of::<Q>(),
            registry: None,
            seen: 0,
            matched: Vec::new(),
            _query: PhantomData,
        }
    }

    /// Bring the cache up to date with `reg` (a different registry starts it over).
    fn update(&mut self, reg: &Registry) {
        if self.registry != Some(reg.id()) {
            self.registry = Some(reg.id());
            self.seen = 0;
            self.matched.clear();
        }
        let archetypes = reg.archetypes();
        for (index, arch) in archetypes.iter().enumerate().skip(self.seen) {
            if let Some(columns) = self.columns_in(arch) {
                let mut by_column = [(0, 0); MAX_TYPES];
                for (slot, &column) in columns[..self.plan.len].iter().enumerate() {
                    by_column[slot] = (column, slot);
                }
                by_column[..self.plan.len].sort_unstable();
                self.matched.push(Matched {
                    archetype: index,
                    columns,
                    by_column,
                });
            }
        }
        self.seen = archetypes.len();
    }

    /// Per slot, the index of the queried column in `arch`, if it has them all.
    fn columns_in(&self, arch: &Archetype) -> Option<[usize; MAX_TYPES]> {
        let (_, types, _) = arch.split();
        let mut columns = [0; MAX_TYPES];
        for (slot, ty) in self.plan.order[..self.plan.len].iter().enumerate() {
            columns[slot] = types.iter().position(|t| t == ty)?;
        }
        Some(columns)
    }

    /// Call `f` on every chunk of every matching archetype, with mutable access.
    pub fn for_each_mut<F>(&mut self, reg: &mut Registry, mut f: F)
    where
        F: FnMut(&[Entity], Q::Chunk<'_>),
    {
        self.update(reg);
        let len = self.plan.len;
        let archetypes = reg.archetypes_mut();
        for m in &self.matched {
            let arch = &mut archetypes[m.archetype];
            if arch.len() == 0 {
                continue;
            }
            let (entities, _, columns) = arch.split_mut();
            let mut slots: [Option<&mut dyn Any>; MAX_TYPES] = Default::default();
            let mut walk = columns.iter_mut();
            let mut next = 0;
            for &(column, slot) in &m.by_column[..len] {
                let col = walk.nth(column - next).expect("cached column index");
                next = column + 1;
                slots[slot] = Some(col.as_any_mut());
            }
            let mut picked = slots
                .into_iter()
                .take(len)
                .map(|c| c.expect("cached column"));
            for (e, chunk) in entities.chunks().zip(Q::chunks_mut(&mut picked)) {
                f(e, chunk);
            }
        }
    }
}

impl<Q: ReadOnlyQuery> QueryState<Q> {
    /// Call `f` on every chunk of every matching archetype, reading only.
    pub fn for_each<'r, F>(&mut self, reg: &'r Registry, mut f: F)
    where
        F: FnMut(&'r [Entity], Q::Chunk<'r>),
    {
        self.update(reg);
        let len = self.plan.len;
        let archetypes = reg.archetypes();
        for m in &self.matched {
            let arch = &archetypes[m.archetype];
            if arch.len() == 0 {
                continue;
            }
            let (entities, _, columns) = arch.split();
            let mut picked = m.columns[..len].iter().map(|&c| columns[c].as_any());
            for (e, chunk) in entities.chunks().zip(Q::chunks(&mut picked)) {
                f(e, chunk);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct A(u32);
    struct B(u32);

    #[test]
    fn sees_archetypes_created_after_the_first_call_and_survives_moves() {
        let mut reg = Registry::new();
        let e = reg.spawn((A(1),));
        let mut q = QueryState::<&A>::new();
        let count = |q: &mut QueryState<&A>, reg: &Registry| {
            let mut n = 0;
            q.for_each(reg, |e, a| {
                assert_eq!(e.len(), a.len());
                n += a.len();
            });
            n
        };
        assert_eq!(count(&mut q, &reg), 1);
        reg.insert(e, B(2)).unwrap(); // a new archetype (A, B)
        reg.spawn((B(3),));
        assert_eq!(count(&mut q, &reg), 1);
        reg.spawn((B(4), A(5)));
        assert_eq!(count(&mut q, &reg), 2);
        let mut both = QueryState::<(&mut A, &B)>::new();
        both.for_each_mut(&mut reg, |_, (a, b)| {
            for (a, b) in a.iter_mut().zip(b) {
                a.0 += b.0;
            }
        });
        assert_eq!(reg.get::<A>(e).map(|a| a.0), Some(3));
        // A cache built on one registry is not used on another.
        let other = Registry::new();
        assert_eq!(count(&mut q, &other), 0);
    }
}
