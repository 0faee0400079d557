//! Display shapes: what a link looks like in a viewer. They never touch the dynamics,
//! which come from each link's mass, centre of mass and inertia alone.
//!
//! A scene may give a link a box or a capsule (`[link.shape]`); a link without one is
//! drawn as a thin capsule from its joint to its centre of mass, so every link is
//! visible and its mass distribution roughly readable.

use glam::{DMat3, DQuat, DVec3};
use plume_core::{Body, Placement};

/// The geometry of a display shape, centred on its pose's origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShapeKind {
    /// A box with these edge lengths along the pose's x, y, z axes.
    Box {
        /// Edge lengths in m.
        size: DVec3,
    },
    /// A capsule along the pose's z axis: a cylinder of `length` capped by two
    /// half-spheres of `radius`.
    Capsule {
        /// Radius in m.
        radius: f64,
        /// Length of the cylindrical part in m (0 gives a sphere).
        length: f64,
    },
}

/// A link's display shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shape {
    /// Box or capsule.
    pub kind: ShapeKind,
    /// The shape's centre and orientation in the link frame.
    pub pose: Placement,
    /// RGBA, each in [0, 1].
    pub color: [f64; 4],
}

/// Colours given to links in turn when a scene names none.
const PALETTE: [[f64; 4]; 6] = [
    [0.22, 0.49, 0.72, 1.0],
    [0.89, 0.47, 0.10, 1.0],
    [0.30, 0.69, 0.29, 1.0],
    [0.84, 0.15, 0.16, 1.0],
    [0.58, 0.40, 0.74, 1.0],
    [0.55, 0.34, 0.29, 1.0],
];

impl Shape {
    /// The default colour of the `index`-th link.
    pub fn palette(index: usize) -> [f64; 4] {
        PALETTE[index % PALETTE.len()]
    }

    /// The shape drawn for a link that has none: a capsule from the joint (the link
    /// frame's origin) to the centre of mass, as thin as a tenth of that distance but
    /// between 1 cm and 5 cm; a 5 cm ball when the com sits on the joint.
    pub fn joint_to_com(body: &Body, color: [f64; 4]) -> Shape {
        let length = body.com.length();
        if length < 1e-9 {
            let kind = ShapeKind::Capsule {
                radius: 0.05,
                length: 0.0,
            };
            return Shape {
                kind,
                pose: Placement::IDENTITY,
                color,
            };
        }
        let radius = (0.1 * length).clamp(0.01, 0.05);
        let turn = DQuat::from_rotation_arc(DVec3::Z, body.com / length);
        let pose = Placement {
            rotation: DMat3::from_quat(turn),
            translation: body.com * 0.5,
        };
        Shape {
            kind: ShapeKind::Capsule { radius, length },
            pose,
            color,
        }
    }
}
