//! What can be stored as a component, and how bundles and queries list their
//! component types.

use std::any::TypeId;

/// A value that can be stored in a [`Registry`](super::Registry).
///
/// Implemented for every `'static + Send + Sync` type; a component's identity
/// is its Rust type, so an entity holds at most one value of each type.
pub trait Component: 'static + Send + Sync {}

impl<T: 'static + Send + Sync> Component for T {}

/// Receives the component types of a [`Bundle`](super::Bundle) or
/// [`Query`](super::Query), one call per type, in declaration order.
///
/// Implemented inside the ECS; users only name it when implementing those
/// traits, which the provided tuple impls make unnecessary.
pub trait TypeVisitor {
    /// Called once for each component type `T`.
    fn visit<T: Component>(&mut self);
}

/// A component type's id together with its name for error messages.
#[derive(Copy, Clone, Debug)]
pub(crate) struct TypeInfo {
    /// The type's id.
    pub(crate) id: TypeId,
    /// The type's name, from [`std::any::type_name`].
    pub(crate) name: &'static str,
}

impl TypeInfo {
    /// The info of `T`.
    pub(crate) fn of<T: Component>() -> Self {
        Self {
            id: TypeId::of::<T>(),
            name: std::any::type_name::<T>(),
        }
    }
}

/// Collects the [`TypeInfo`] of every visited type, in visiting order.
#[derive(Default)]
pub(crate) struct CollectTypes(pub(crate) Vec<TypeInfo>);

impl TypeVisitor for CollectTypes {
    fn visit<T: Component>(&mut self) {
        self.0.push(TypeInfo::of::<T>());
    }
}

/// Panics if `types` names a type twice; `what` says whose list it is.
pub(crate) fn assert_distinct(types: &[TypeInfo], what: &str) {
    for (i, a) in types.iter().enumerate() {
        if let Some(b) = types[i + 1..].iter().find(|b| b.id == a.id) {
            panic!("{what} names the component type `{}` twice", b.name);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn collects_in_order() {
        let mut types = CollectTypes::default();
        types.visit::<u8>();
        types.visit::<String>();
        let ids: Vec<TypeId> = types.0.iter().map(|t| t.id).collect();
        assert_eq!(ids, [TypeId::of::<u8>(), TypeId::of::<String>()]);
        assert_distinct(&types.0, "test");
    }

    #[test]
    #[should_panic(expected = "names the component type `u8` twice")]
    fn repeated_type_panics() {
        assert_distinct(&[TypeInfo::of::<u8>(), TypeInfo::of::<u8>()], "test");
    }
}
