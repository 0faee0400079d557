//! Bundles: the tuples of components an entity is spawned with.

use std::any::TypeId;

use super::archetype::Archetype;
use super::column::{Column, ErasedColumn};
use super::component::{Component, TypeVisitor};

/// A set of components to spawn an entity with: implemented for `()` and for
/// tuples of 1 to 12 components, e.g. `(Position(p), Velocity(v))`.
///
/// The order of the tuple does not matter: `(A, B)` and `(B, A)` spawn into
/// the same archetype. A bundle must not repeat a component type;
/// [`Registry::spawn`](super::Registry::spawn) panics if it does.
pub trait Bundle: 'static + Send + Sync {
    /// Calls `visitor.visit::<T>()` for each component type, in tuple order.
    fn visit_types<V: TypeVisitor>(visitor: &mut V);

    /// Hands each component value to `visitor`, in tuple order.
    fn visit_values<V: ValueVisitor>(self, visitor: &mut V);
}

/// Receives the component values of a [`Bundle`], one call per component.
///
/// Implemented inside the ECS; users only name it when implementing
/// [`Bundle`], which the provided tuple impls make unnecessary.
pub trait ValueVisitor {
    /// Called once for each component, with its value.
    fn visit<T: Component>(&mut self, value: T);
}

impl Bundle for () {
    fn visit_types<V: TypeVisitor>(_visitor: &mut V) {}

    fn visit_values<V: ValueVisitor>(self, _visitor: &mut V) {}
}

macro_rules! impl_bundle {
    ($(($ty:ident, $value:ident)),+) => {
        impl<$($ty: Component),+> Bundle for ($($ty,)+) {
            fn visit_types<V: TypeVisitor>(visitor: &mut V) {
                $(visitor.visit::<$ty>();)+
            }

            fn visit_values<V: ValueVisitor>(self, visitor: &mut V) {
                let ($($value,)+) = self;
                $(visitor.visit($value);)+
            }
        }
    };
}

/// Implements [`Bundle`] for the given tuple and for every shorter suffix.
macro_rules! impl_bundles {
    ($head:tt $(, $tail:tt)*) => {
        impl_bundle!($head $(, $tail)*);
        impl_bundles!($($tail),*);
    };
    () => {};
}

impl_bundles!(
    (A, a),
    (B, b),
    (C, c),
    (D, d),
    (E, e),
    (F, f),
    (G, g),
    (H, h),
    (I, i),
    (J, j),
    (K, k),
    (L, l)
);

/// Builds an empty column for each visited type.
#[derive(Default)]
pub(crate) struct EmptyColumns(pub(crate) Vec<(TypeId, Box<dyn ErasedColumn>)>);

impl TypeVisitor for EmptyColumns {
    fn visit<T: Component>(&mut self) {
        self.0
            .push((TypeId::of::<T>(), Box::new(Column::<T>::new())));
    }
}

/// Pushes each visited value onto its column of an archetype.
pub(crate) struct PushValues<'a>(pub(crate) &'a mut Archetype);

impl ValueVisitor for PushValues<'_> {
    fn visit<T: Component>(&mut self, value: T) {
        self.0
            .column_mut::<T>()
            .expect("the archetype was chosen for this bundle")
            .push(value);
    }
}

#[cfg(test)]
mod tests {
    use super::super::component::CollectTypes;
    use super::*;

    #[test]
    fn visits_types_and_values_in_tuple_order() {
        let mut types = CollectTypes::default();
        <(u8, String, u64)>::visit_types(&mut types);
        let ids: Vec<TypeId> = types.0.iter().map(|t| t.id).collect();
        let expected = [
            TypeId::of::<u8>(),
            TypeId::of::<String>(),
            TypeId::of::<u64>(),
        ];
        assert_eq!(ids, expected);

        struct Names(Vec<&'static str>);
        impl ValueVisitor for Names {
            fn visit<T: Component>(&mut self, _value: T) {
                self.0.push(std::any::type_name::<T>());
            }
        }
        let mut names = Names(Vec::new());
        (1u8, 2u64).visit_values(&mut names);
        assert_eq!(names.0, ["u8", "u64"]);
    }

    #[test]
    fn twelve_components_and_unit_are_bundles() {
        let mut types = CollectTypes::default();
        <(u8, u16, u32, u64, i8, i16, i32, i64, f32, f64, bool, char)>::visit_types(&mut types);
        assert_eq!(types.0.len(), 12);
        let mut none = CollectTypes::default();
        <()>::visit_types(&mut none);
        assert!(none.0.is_empty());
    }
}
