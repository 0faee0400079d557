//! The optional joint inputs a link carries: external forces, damping, springs,
//! limits, effort limits and armature.

use super::{finite, non_negative, EffortClamp, World};
use crate::components::{
    Body, EffortLimit, ExternalForce, JointArmature, JointDamping, JointLimit, JointPosition,
    JointSpring, Mimic,
};
use crate::ecs::Entity;
use crate::error::StateError;
use glam::DVec3;

impl World {
    /// Hold a force and torque on `link`, both world-frame vectors, the force acting
    /// at `point` in the link frame (`None`: the link's centre of mass), until changed
    /// or cleared. Adding the first external force to an articulation is a structural
    /// change (its chains are rebuilt at the next step); changing one is not.
    ///
    /// ```
    /// use plume_core::{ArticulationSpec, Body, Joint, LinkSpec, World};
    /// use glam::{DMat3, DVec3};
    ///
    /// let mut world = World::new(DVec3::ZERO);
    /// let body = Body::new(2.0, DVec3::ZERO, DMat3::from_diagonal(DVec3::splat(0.1)));
    /// let id = world
    ///     .add_articulation(&ArticulationSpec::new().link(LinkSpec::new("box", body, Joint::free())))
    ///     .unwrap();
    /// let link = world.link_by_name(id, "box").unwrap();
    /// world.set_external_force(link, DVec3::new(4.0, 0.0, 0.0), DVec3::ZERO, None).unwrap();
    /// world.forward().unwrap();
    /// assert!((world.qdd(id)[0] - 2.0).abs() < 1e-12); // a = F/m
    /// ```
    pub fn set_external_force(
        &mut self,
        link: Entity,
        force: DVec3,
        torque: DVec3,
        point: Option<DVec3>,
    ) -> Result<(), StateError> {
        let Some(body) = self.registry.get::<Body>(link).copied() else {
            return Err(StateError::NotFound(format!("{link:?} is not a link")));
        };
        for (quantity, v) in [
            ("force", force),
            ("torque", torque),
            ("point", point.unwrap_or_default()),
        ] {
            if let Some(index) = v.to_array().iter().position(|x| !x.is_finite()) {
                return Err(StateError::NonFinite {
                    quantity,
                    index,
                    value: v[index],
                });
            }
        }
        let point = point.unwrap_or(body.com);
        self.insert(
            link,
            ExternalForce {
                force,
                torque,
                point,
            },
        );
        Ok(())
    }

    /// Remove every external force of the world.
    pub fn clear_external_forces(&mut self) {
        let links: Vec<Entity> = self
            .articulations
            .iter()
            .flatten()
            .copied()
            .filter(|&e| self.registry.has::<ExternalForce>(e))
            .collect();
        for e in links {
            self.set_optional::<ExternalForce>(e, None);
        }
    }

    pub(super) fn moving_link(&self, link: Entity) -> Result<(), StateError> {
        if self.registry.has::<JointPosition>(link) {
            Ok(())
        } else {
            let name = self.name_of(link);
            let link = match name.as_str() {
                "" => format!("{link:?}"),
                _ => format!("link \"{name}\""),
            };
            Err(StateError::NotFound(format!(
                "{link} is not a link with a moving 1-dof joint"
            )))
        }
    }

    pub(super) fn set_optional<T: crate::ecs::Component>(
        &mut self,
        link: Entity,
        value: Option<T>,
    ) {
        match value {
            Some(v) => self.insert(link, v),
            None => {
                self.sync();
                self.forget_newton();
                self.ecs_written = true;
                self.registry.remove::<T>(link).expect("checked alive");
            }
        }
    }

    /// Set (`Some`) or remove (`None`) a link's viscous joint damping (≥ 0).
    pub fn set_damping(&mut self, link: Entity, damping: Option<f64>) -> Result<(), StateError> {
        self.moving_link(link)?;
        if let Some(c) = damping {
            non_negative("damping", c)?;
        }
        self.set_optional(link, damping.map(JointDamping));
        Ok(())
    }

    /// Set or remove a link's joint spring (stiffness ≥ 0, finite rest).
    pub fn set_spring(
        &mut self,
        link: Entity,
        spring: Option<JointSpring>,
    ) -> Result<(), StateError> {
        self.moving_link(link)?;
        if let Some(s) = spring {
            non_negative("stiffness", s.stiffness)?;
            finite("rest", s.rest)?;
        }
        self.set_optional(link, spring);
        Ok(())
    }

    /// Set or remove a link's joint limit (1-dof joints; `lower ≤ upper`, stop
    /// stiffness and damping ≥ 0; see [`JointLimit`]).
    pub fn set_limit(&mut self, link: Entity, limit: Option<JointLimit>) -> Result<(), StateError> {
        self.moving_link(link)?;
        if let Some(l) = limit {
            crate::articulation::check_limit(l)
                .map_err(|(quantity, message)| StateError::Invalid { quantity, message })?;
        }
        self.set_optional(link, limit);
        // Replacing a limit in place is no structural change: rebuild the stops anyway.
        self.limit_inertia.remove(&link);
        self.built_version = None;
        Ok(())
    }

    /// Set or remove a link's effort limit (1-dof joints; `> 0`, `+∞` for none; see
    /// [`EffortLimit`]).
    pub fn set_effort_limit(
        &mut self,
        link: Entity,
        effort: Option<f64>,
    ) -> Result<(), StateError> {
        self.moving_link(link)?;
        if effort.is_some() && self.registry.has::<Mimic>(link) {
            return Err(StateError::Invalid {
                quantity: "effort",
                message: "a mimic joint applies no τ of its own: it has no effort limit".into(),
            });
        }
        if let Some(e) = effort {
            crate::articulation::check_effort(e)
                .map_err(|(quantity, message)| StateError::Invalid { quantity, message })?;
        }
        self.set_optional(link, effort.map(EffortLimit));
        // Replacing a limit in place is no structural change: rebuild the rows anyway.
        self.built_version = None;
        Ok(())
    }

    /// How many commanded joint forces have been clamped to their [`EffortLimit`]: one
    /// per joint each time the world reads a τ beyond its limit out of the ECS. It does
    /// so before the first step after any write to the ECS (of τ or of anything else,
    /// such as `set_q`) or rebuild, so a τ set anew before every step counts once per
    /// step, and a τ held while nothing is written counts once.
    pub fn effort_clamps(&self) -> u64 {
        self.effort_clamps
    }

    /// The first joint force clamped to its [`EffortLimit`], if any was.
    pub fn first_effort_clamp(&self) -> Option<EffortClamp> {
        self.first_effort_clamp
    }

    /// Set or remove a link's armature (≥ 0).
    pub fn set_armature(&mut self, link: Entity, armature: Option<f64>) -> Result<(), StateError> {
        self.moving_link(link)?;
        if let Some(a) = armature {
            non_negative("armature", a)?;
        }
        self.set_optional(link, armature.map(JointArmature));
        if self.registry.has::<JointLimit>(link) {
            // The default stop is scaled by M_ii, which holds the armature.
            self.limit_inertia.remove(&link);
            self.built_version = None;
        }
        Ok(())
    }
}
