//! Plain shapes in metres, the one shape type of robosim, and mesh reading.
//!
//! A [`Shape`] is numbers only, centred on its own frame: the robot file's link and tool
//! shapes (`model`), the cell's objects and their collision queries (`world`, which turns a
//! shape into parry geometry), the recording's scene (`log`) and pictures all describe
//! geometry with it. This layer uses `math` only and names no geometry or drawing library.
//!
//! | file      | what it holds                                                       |
//! |-----------|---------------------------------------------------------------------|
//! | `mod.rs`  | [`Shape`], [`PlacedShape`]                                           |
//! | `mesh.rs` | STL (binary, ASCII) and Wavefront OBJ readers into vertices/triangles |

pub mod mesh;

use crate::math::{Pose, Real, Vec3};

/// A shape as plain numbers (metres), centred on its own frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A box with full edge lengths along x, y, z.
    Box {
        size: Vec3,
    },
    Sphere {
        radius: Real,
    },
    /// A cylinder along the frame's z axis.
    Cylinder {
        radius: Real,
        height: Real,
    },
    /// A capsule along the frame's z axis; `height` is the length of the segment between the
    /// two hemisphere centres.
    Capsule {
        radius: Real,
        height: Real,
    },
    /// A triangle mesh, vertices in metres in the shape's frame.
    Mesh {
        vertices: Vec<Vec3>,
        triangles: Vec<[u32; 3]>,
    },
}

impl Shape {
    /// A short name of the kind of shape: `box`, `sphere`, `cylinder`, `capsule` or `mesh`.
    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Box { .. } => "box",
            Shape::Sphere { .. } => "sphere",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Capsule { .. } => "capsule",
            Shape::Mesh { .. } => "mesh",
        }
    }

    /// Radius of a sphere about the shape frame's origin that contains the shape (m).
    pub fn bounding_radius(&self) -> Real {
        match self {
            Shape::Box { size } => size.norm() / 2.0,
            Shape::Sphere { radius } => *radius,
            Shape::Cylinder { radius, height } => (radius.powi(2) + (height / 2.0).powi(2)).sqrt(),
            Shape::Capsule { radius, height } => radius + height / 2.0,
            Shape::Mesh { vertices, .. } => vertices.iter().map(|v| v.norm()).fold(0.0, Real::max),
        }
    }
}

/// A shape and its pose in the frame it is attached to (a link frame, the flange, the TCP).
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedShape {
    pub frame_from_shape: Pose,
    pub shape: Shape,
}
