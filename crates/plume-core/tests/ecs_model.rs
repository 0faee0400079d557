//! Model test of the ECS: random operation sequences replayed against
//! [`Registry`] and against a naive `BTreeMap<Entity, (Option<A>, Option<B>,
//! Option<C>)>`, comparing every observable after every operation.

use std::collections::BTreeMap;

use plume_core::ecs::{Entity, NoSuchEntity, Registry, CHUNK_CAPACITY};
use proptest::prelude::*;

#[derive(Debug, Clone, PartialEq)]
struct A(u32);
#[derive(Debug, Clone, PartialEq)]
struct B(f64);
#[derive(Debug, Clone, PartialEq)]
struct C(String);

/// The model of one entity: which components it has, with their values.
type Components = (Option<A>, Option<B>, Option<C>);
type Model = BTreeMap<Entity, Components>;

/// Which entity an operation targets: a live one (if any) or any ever spawned,
/// dead ones included; `index` is reduced modulo the candidates.
#[derive(Debug, Clone, Copy)]
struct Pick {
    live: bool,
    index: usize,
}

#[derive(Debug, Clone)]
enum Value {
    A(u32),
    B(f64),
    C(String),
}

#[derive(Debug, Clone, Copy)]
enum Kind {
    A,
    B,
    C,
}

#[derive(Debug, Clone)]
enum Op {
    /// Spawns `count` entities with the same components.
    Spawn(Components, usize),
    Despawn(Pick),
    Insert(Pick, Value),
    Remove(Pick, Kind),
    /// Changes every component of the entity through `get_mut`.
    Modify(Pick),
    /// `b += a` for every entity with both, through a `(&A, &mut B)` query.
    QueryWrite,
}

fn components() -> impl Strategy<Value = Components> {
    (
        proptest::option::of(any::<u32>().prop_map(A)),
        // Finite values only, so `==` is the right comparison.
        proptest::option::of((-1e6..1e6f64).prop_map(B)),
        proptest::option::of(text().prop_map(C)),
    )
}

/// Short lowercase strings; cheaper to generate than a regex strategy.
fn text() -> impl Strategy<Value = String> {
    prop::collection::vec(b'a'..=b'z', 0..4)
        .prop_map(|bytes| bytes.into_iter().map(char::from).collect())
}

fn pick() -> impl Strategy<Value = Pick> {
    (prop::bool::weighted(0.75), any::<usize>()).prop_map(|(live, index)| Pick { live, index })
}

fn op() -> impl Strategy<Value = Op> {
    let value = prop_oneof![
        any::<u32>().prop_map(Value::A),
        (-1e6..1e6f64).prop_map(Value::B),
        text().prop_map(Value::C),
    ];
    let kind = prop_oneof![Just(Kind::A), Just(Kind::B), Just(Kind::C)];
    prop_oneof![
        32 => components().prop_map(|c| Op::Spawn(c, 1)),
        // Rare batches (about one per sequence) push an archetype past one
        // chunk; every later check is then O(batch), so they stay rare.
        1 => (components(), 1..=CHUNK_CAPACITY + 16).prop_map(|(c, n)| Op::Spawn(c, n)),
        8 => pick().prop_map(Op::Despawn),
        12 => (pick(), value).prop_map(|(p, v)| Op::Insert(p, v)),
        8 => (pick(), kind).prop_map(|(p, k)| Op::Remove(p, k)),
        6 => pick().prop_map(Op::Modify),
        2 => Just(Op::QueryWrite),
    ]
}

fn spawn(reg: &mut Registry, (a, b, c): Components) -> Entity {
    match (a, b, c) {
        (None, None, None) => reg.spawn(()),
        (Some(a), None, None) => reg.spawn((a,)),
        (None, Some(b), None) => reg.spawn((b,)),
        (None, None, Some(c)) => reg.spawn((c,)),
        (Some(a), Some(b), None) => reg.spawn((a, b)),
        (Some(a), None, Some(c)) => reg.spawn((c, a)),
        (None, Some(b), Some(c)) => reg.spawn((b, c)),
        (Some(a), Some(b), Some(c)) => reg.spawn((a, b, c)),
    }
}

/// The state of one replay.
#[derive(Default)]
struct Replay {
    reg: Registry,
    model: Model,
    /// Every entity ever spawned, in spawn order.
    ever: Vec<Entity>,
    /// Every entity despawned so far.
    dead: Vec<Entity>,
}

impl Replay {
    fn choose(&self, pick: Pick) -> Option<Entity> {
        if pick.live && !self.model.is_empty() {
            self.model
                .keys()
                .nth(pick.index % self.model.len())
                .copied()
        } else if !self.ever.is_empty() {
            Some(self.ever[pick.index % self.ever.len()])
        } else {
            None
        }
    }

    /// Applies `op` to both sides and returns how many structural changes
    /// the model says it made.
    fn apply(&mut self, op: Op) -> u64 {
        let reg = &mut self.reg;
        match op {
            Op::Spawn(components, count) => {
                for _ in 0..count {
                    let e = spawn(reg, components.clone());
                    assert!(self.model.insert(e, components.clone()).is_none());
                    self.ever.push(e);
                }
                count as u64
            }
            Op::QueryWrite => {
                for (entities, (a, b)) in reg.query::<(&A, &mut B)>() {
                    for ((e, a), b) in entities.iter().zip(a).zip(b) {
                        b.0 += f64::from(a.0);
                        let (_, mb, _) = self.model.get_mut(e).expect("live");
                        mb.as_mut().expect("has B").0 += f64::from(a.0);
                    }
                }
                0
            }
            Op::Despawn(p) | Op::Insert(p, _) | Op::Remove(p, _) | Op::Modify(p) => {
                let Some(e) = self.choose(p) else { return 0 };
                self.apply_to(e, op)
            }
        }
    }

    fn apply_to(&mut self, e: Entity, op: Op) -> u64 {
        let reg = &mut self.reg;
        let entry = self.model.get_mut(&e);
        let alive = entry.is_some();
        let dead = Err(NoSuchEntity(e));
        match (op, entry) {
            (Op::Despawn(_), _) => {
                assert_eq!(reg.despawn(e), if alive { Ok(()) } else { dead });
                if self.model.remove(&e).is_some() {
                    self.dead.push(e);
                }
                u64::from(alive)
            }
            (Op::Insert(..), None) => {
                assert_eq!(reg.insert(e, A(0)), Err(NoSuchEntity(e)));
                0
            }
            (Op::Insert(_, value), Some((ma, mb, mc))) => {
                let replaced = match value {
                    Value::A(v) => {
                        let old = ma.replace(A(v));
                        assert_eq!(reg.insert(e, A(v)), Ok(old.clone()));
                        old.is_some()
                    }
                    Value::B(v) => {
                        let old = mb.replace(B(v));
                        assert_eq!(reg.insert(e, B(v)), Ok(old.clone()));
                        old.is_some()
                    }
                    Value::C(v) => {
                        let old = mc.replace(C(v.clone()));
                        assert_eq!(reg.insert(e, C(v)), Ok(old.clone()));
                        old.is_some()
                    }
                };
                u64::from(!replaced)
            }
            (Op::Remove(..), None) => {
                assert_eq!(reg.remove::<B>(e), Err(NoSuchEntity(e)));
                0
            }
            (Op::Remove(_, kind), Some((ma, mb, mc))) => {
                let removed = match kind {
                    Kind::A => {
                        let old = ma.take();
                        assert_eq!(reg.remove::<A>(e), Ok(old.clone()));
                        old.is_some()
                    }
                    Kind::B => {
                        let old = mb.take();
                        assert_eq!(reg.remove::<B>(e), Ok(old.clone()));
                        old.is_some()
                    }
                    Kind::C => {
                        let old = mc.take();
                        assert_eq!(reg.remove::<C>(e), Ok(old.clone()));
                        old.is_some()
                    }
                };
                u64::from(removed)
            }
            (Op::Modify(_), entry) => {
                let (mut ma, mut mb, mut mc) = (None, None, None);
                if let Some((a, b, c)) = entry {
                    (ma, mb, mc) = (a.as_mut(), b.as_mut(), c.as_mut());
                }
                match (reg.get_mut::<A>(e), ma) {
                    (Some(a), Some(m)) => {
                        a.0 = a.0.wrapping_mul(3).wrapping_add(1);
                        m.0 = m.0.wrapping_mul(3).wrapping_add(1);
                    }
                    (a, m) => assert!(a.is_none() && m.is_none()),
                }
                match (reg.get_mut::<B>(e), mb) {
                    (Some(b), Some(m)) => (b.0, m.0) = (b.0 * 0.5, m.0 * 0.5),
                    (b, m) => assert!(b.is_none() && m.is_none()),
                }
                match (reg.get_mut::<C>(e), mc) {
                    (Some(c), Some(m)) => {
                        c.0.push('x');
                        m.0.push('x');
                    }
                    (c, m) => assert!(c.is_none() && m.is_none()),
                }
                0
            }
            (Op::Spawn(..) | Op::QueryWrite, _) => unreachable!("handled in apply"),
        }
    }

    /// Compares every observable of the registry with the model.
    fn check(&mut self) {
        let (reg, model) = (&mut self.reg, &self.model);
        assert_eq!(reg.len(), model.len());
        assert_eq!(reg.is_empty(), model.is_empty());
        for e in &self.dead {
            assert!(!reg.is_alive(*e), "{e:?} was despawned");
        }
        // One pass over the model: values, and what the queries must visit.
        let mut counts = [0; 3];
        let mut expected_a = Vec::new();
        let mut expected_ab = Vec::new();
        for (e, (a, b, c)) in model {
            assert!(reg.is_alive(*e), "{e:?} is alive");
            assert_eq!(reg.get::<A>(*e), a.as_ref());
            assert_eq!(reg.get::<B>(*e), b.as_ref());
            assert_eq!(reg.get::<C>(*e), c.as_ref());
            assert_eq!(reg.has::<B>(*e), b.is_some());
            let has = [a.is_some(), b.is_some(), c.is_some()];
            for (count, has) in counts.iter_mut().zip(has) {
                *count += usize::from(has);
            }
            if let Some(a) = a {
                expected_a.push((*e, a));
                if let Some(b) = b {
                    expected_ab.push((*e, (a, b)));
                }
            }
        }
        let counted = [
            reg.count_with::<A>(),
            reg.count_with::<B>(),
            reg.count_with::<C>(),
        ];
        assert_eq!(counted, counts);

        // Visits are collected in a Vec and sorted: equality with the model's
        // (sorted, duplicate-free) list then also proves each entity was
        // visited exactly once.
        let mut seen_a = Vec::new();
        for (entities, (a,)) in reg.query_ref::<(&A,)>() {
            assert_eq!(entities.len(), a.len());
            assert!(!entities.is_empty() && entities.len() <= CHUNK_CAPACITY);
            seen_a.extend(entities.iter().copied().zip(a));
        }
        seen_a.sort_unstable_by_key(|(e, _)| *e);
        assert_eq!(seen_a, expected_a);

        let mut seen_ab = Vec::new();
        for (entities, (a, b)) in reg.query::<(&A, &mut B)>() {
            assert!(entities.len() == a.len() && a.len() == b.len());
            assert!(!entities.is_empty() && entities.len() <= CHUNK_CAPACITY);
            let b: &[B] = b;
            seen_ab.extend(entities.iter().copied().zip(a.iter().zip(b)));
        }
        seen_ab.sort_unstable_by_key(|(e, _)| *e);
        assert_eq!(seen_ab, expected_ab);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn registry_matches_a_naive_model(ops in prop::collection::vec(op(), 1..200)) {
        let mut replay = Replay::default();
        for op in ops {
            let before = replay.reg.structure_version();
            let structural = replay.apply(op.clone());
            let after = replay.reg.structure_version();
            prop_assert_eq!(after - before, structural, "structure_version after {:?}", op);
            replay.check();
        }
    }
}
