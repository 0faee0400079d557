//! Tests of the registry through the public API: each operation, how ids go
//! stale, and when the structure version moves. Query tests live in
//! `query.rs`, storage tests beside each storage type.

use std::sync::Arc;

use super::{Entity, NoSuchEntity, Registry};

#[derive(Debug, PartialEq)]
struct A(u32);
#[derive(Debug, PartialEq)]
struct B(f64);
#[derive(Debug, PartialEq)]
struct C(String);

#[test]
fn spawn_then_get() {
    let mut reg = Registry::new();
    assert!(reg.is_empty());
    let e = reg.spawn((A(1), B(2.0)));
    assert!(reg.is_alive(e));
    assert_eq!(reg.len(), 1);
    assert_eq!(reg.get::<A>(e), Some(&A(1)));
    assert_eq!(reg.get::<B>(e), Some(&B(2.0)));
    assert_eq!(reg.get::<C>(e), None);
    assert!(reg.has::<A>(e) && !reg.has::<C>(e));
    reg.get_mut::<A>(e).unwrap().0 = 5;
    assert_eq!(reg.get::<A>(e), Some(&A(5)));
}

#[test]
fn tuple_order_does_not_matter() {
    let mut reg = Registry::new();
    reg.spawn((A(1), B(2.0)));
    reg.spawn((B(3.0), A(4)));
    assert_eq!(reg.archetype_count(), 1);
    let empty = reg.spawn(());
    assert!(reg.is_alive(empty) && !reg.has::<A>(empty));
    assert_eq!(reg.archetype_count(), 2);
}

#[test]
fn despawn_patches_the_moved_entity() {
    let mut reg = Registry::new();
    let ids: Vec<Entity> = (0..3).map(|i| reg.spawn((A(i),))).collect();
    reg.despawn(ids[0]).unwrap();
    // ids[2] was swapped into row 0; its location must follow.
    assert_eq!(reg.get::<A>(ids[2]), Some(&A(2)));
    assert_eq!(reg.get::<A>(ids[1]), Some(&A(1)));
    assert_eq!(reg.despawn(ids[0]), Err(NoSuchEntity(ids[0])));
    reg.despawn(ids[2]).unwrap();
    assert_eq!(reg.get::<A>(ids[1]), Some(&A(1)));
    assert_eq!(reg.len(), 1);
}

#[test]
fn a_stale_id_fails_after_its_slot_is_reused() {
    let mut reg = Registry::new();
    let old = reg.spawn((A(1),));
    reg.despawn(old).unwrap();
    let new = reg.spawn((A(2),));
    assert_eq!(new.index(), old.index());
    assert_ne!(new.generation(), old.generation());
    assert!(!reg.is_alive(old));
    assert_eq!(reg.get::<A>(old), None);
    assert!(!reg.has::<A>(old));
    assert_eq!(reg.insert(old, B(1.0)), Err(NoSuchEntity(old)));
    assert_eq!(reg.remove::<A>(old), Err(NoSuchEntity(old)));
    assert_eq!(reg.despawn(old), Err(NoSuchEntity(old)));
    assert_eq!(reg.get::<A>(new), Some(&A(2)));
}

#[test]
fn insert_and_remove_move_between_archetypes() {
    let mut reg = Registry::new();
    let e = reg.spawn((A(1),));
    let other = reg.spawn((A(2),));
    assert_eq!(reg.insert(e, B(3.0)), Ok(None));
    assert_eq!(reg.archetype_count(), 2);
    assert_eq!(
        (reg.get::<A>(e), reg.get::<B>(e)),
        (Some(&A(1)), Some(&B(3.0)))
    );
    assert_eq!(reg.get::<A>(other), Some(&A(2)));
    assert_eq!(reg.insert(e, B(4.0)), Ok(Some(B(3.0))));
    assert_eq!(reg.remove::<A>(e), Ok(Some(A(1))));
    assert_eq!(reg.archetype_count(), 3);
    assert_eq!((reg.get::<A>(e), reg.get::<B>(e)), (None, Some(&B(4.0))));
    assert_eq!(reg.remove::<A>(e), Ok(None));
    assert_eq!(reg.remove::<B>(e), Ok(Some(B(4.0))));
    assert!(reg.is_alive(e) && !reg.has::<B>(e));
    assert_eq!(reg.archetype_count(), 4, "the empty archetype");
}

#[test]
fn repeated_moves_reuse_archetypes_through_edges() {
    let mut reg = Registry::new();
    let ids: Vec<Entity> = (0..10).map(|i| reg.spawn((A(i),))).collect();
    for round in 0..3 {
        for &e in &ids {
            reg.insert(e, C(format!("{round}"))).unwrap();
        }
        for &e in ids.iter().step_by(2) {
            reg.remove::<C>(e).unwrap();
        }
        for &e in ids.iter().skip(1).step_by(2) {
            reg.remove::<C>(e).unwrap();
        }
    }
    assert_eq!(reg.archetype_count(), 2);
    for (i, &e) in ids.iter().enumerate() {
        assert_eq!(reg.get::<A>(e), Some(&A(i as u32)));
    }
}

#[test]
fn structure_version_counts_structural_changes_only() {
    let mut reg = Registry::new();
    let v = |reg: &Registry| reg.structure_version();
    let e = reg.spawn((A(1),));
    assert_eq!(v(&reg), 1);
    reg.insert(e, A(2)).unwrap(); // replacement
    reg.get_mut::<A>(e).unwrap().0 = 3;
    reg.query::<&mut A>().for_each(|(_, a)| a[0].0 = 4);
    assert_eq!(reg.remove::<B>(e), Ok(None));
    assert_eq!(v(&reg), 1);
    reg.insert(e, B(1.0)).unwrap();
    assert_eq!(v(&reg), 2);
    reg.remove::<B>(e).unwrap();
    assert_eq!(v(&reg), 3);
    reg.despawn(e).unwrap();
    assert_eq!(v(&reg), 4);
    assert!(reg.despawn(e).is_err() && reg.insert(e, B(0.0)).is_err());
    assert_eq!(v(&reg), 4);
}

#[test]
fn has_column_and_count_with() {
    let mut reg = Registry::new();
    assert!(!reg.has_column::<A>());
    let e = reg.spawn((A(1), B(1.0)));
    reg.spawn((A(2),));
    reg.spawn((B(3.0),));
    assert_eq!((reg.count_with::<A>(), reg.count_with::<B>()), (2, 2));
    assert_eq!(reg.count_with::<C>(), 0);
    reg.despawn(e).unwrap();
    assert_eq!(reg.count_with::<A>(), 1);
    // The (A, B) archetype is empty now but still has both columns.
    assert!(reg.has_column::<A>() && reg.has_column::<B>() && !reg.has_column::<C>());
}

#[test]
fn components_are_dropped_exactly_once() {
    let token = Arc::new(());
    let mut reg = Registry::new();
    let e = reg.spawn((Arc::clone(&token), A(0)));
    let f = reg.spawn((Arc::clone(&token),));
    reg.insert(f, A(1)).unwrap();
    reg.insert(e, B(0.0)).unwrap();
    assert_eq!(Arc::strong_count(&token), 3);
    reg.despawn(e).unwrap();
    assert_eq!(Arc::strong_count(&token), 2);
    let taken = reg.remove::<Arc<()>>(f).unwrap();
    assert_eq!(Arc::strong_count(&token), 2);
    drop(taken);
    reg.insert(f, Arc::clone(&token)).unwrap();
    drop(reg);
    assert_eq!(Arc::strong_count(&token), 1);
}

#[test]
#[should_panic(expected = "bundle names the component type")]
fn a_bundle_repeating_a_type_panics() {
    Registry::new().spawn((A(1), B(1.0), A(2)));
}

#[test]
fn registry_is_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<Registry>();
    let reg = Registry::new();
    assert!(format!("{reg:?}").contains("structure_version: 0"));
}
