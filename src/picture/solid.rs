//! Shapes as the painter draws them: each shape becomes facets (a polygon or a circle in
//! pixels, a depth and a shade), which the caller sorts far to near and paints.
//!
//! * box: its faces that look towards the viewer, each shaded by its normal;
//! * sphere: its outline circle (exact under an orthographic projection);
//! * cylinder: the convex hull of its two rims (its exact outline), and the cap that faces
//!   the viewer;
//! * capsule: the convex hull of its two end spheres' outline circles (exact);
//! * mesh: every triangle shaded by its normal (both sides, meshes need not be closed); above
//!   [`MAX_MESH_TRIANGLES`] only the convex outline of its vertices.

use super::canvas::P2;
use super::view::Projection;
use crate::geometry::Shape;
use crate::math::{transform_point, Pose, Real, Vec3};

/// Meshes with more triangles are drawn as their convex outline.
pub const MAX_MESH_TRIANGLES: usize = 20_000;

/// Samples on a circle (rims, outlines).
const CIRCLE_SAMPLES: usize = 36;

/// What a facet covers.
#[derive(Debug, Clone, PartialEq)]
pub enum Outline {
    Polygon(Vec<P2>),
    Circle(P2, Real),
}

/// One paintable piece of a shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Facet {
    pub outline: Outline,
    /// Depth of its centre (larger is nearer the viewer).
    pub depth: Real,
    /// Brightness factor 0..1 for its colour.
    pub shade: Real,
}

/// The light comes from over the viewer's right shoulder.
fn light(p: &Projection) -> Vec3 {
    (p.toward * 1.0 + p.up * 0.6 + p.right * 0.3).normalize()
}

fn shade_of(normal: &Vec3, p: &Projection) -> Real {
    0.62 + 0.38 * normal.dot(&light(p)).abs()
}

/// Convex hull of 2D points (Andrew's monotone chain), counter-clockwise in pixel axes.
pub fn convex_hull(mut pts: Vec<P2>) -> Vec<P2> {
    pts.retain(|p| p[0].is_finite() && p[1].is_finite());
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: P2, a: P2, b: P2| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut hull: Vec<P2> = Vec::with_capacity(pts.len() + 1);
    // Lower chain left to right, then upper chain right to left; the upper pass never pops
    // into the lower chain.
    for &p in &pts {
        while hull.len() >= 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
            hull.pop();
        }
        hull.push(p);
    }
    let lower = hull.len() + 1;
    for &p in pts.iter().rev().skip(1) {
        while hull.len() >= lower && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
            hull.pop();
        }
        hull.push(p);
    }
    hull.pop();
    hull
}

fn circle_points(c: P2, r: Real, out: &mut Vec<P2>) {
    for k in 0..CIRCLE_SAMPLES {
        let a = k as Real * std::f64::consts::TAU / CIRCLE_SAMPLES as Real;
        out.push([c[0] + r * a.cos(), c[1] + r * a.sin()]);
    }
}

/// The rim of a circle of radius `r` about the shape's z axis at height `z`, in the world.
fn rim(pose: &Pose, r: Real, z: Real) -> impl Iterator<Item = Vec3> + '_ {
    (0..CIRCLE_SAMPLES).map(move |k| {
        let a = k as Real * std::f64::consts::TAU / CIRCLE_SAMPLES as Real;
        transform_point(pose, &Vec3::new(r * a.cos(), r * a.sin(), z))
    })
}

/// Appends the facets of `shape` placed at `world_from_shape`.
pub fn facets(shape: &Shape, world_from_shape: &Pose, p: &Projection, out: &mut Vec<Facet>) {
    let centre = world_from_shape.translation.vector;
    match shape {
        Shape::Box { size } => {
            let h = size / 2.0;
            for axis in 0..3 {
                for sign in [-1.0, 1.0] {
                    let mut n_local = Vec3::zeros();
                    n_local[axis] = sign;
                    let n = world_from_shape.rotation * n_local;
                    if n.dot(&p.toward) <= 1e-9 {
                        continue;
                    }
                    let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
                    let corners: Vec<Vec3> = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                        .iter()
                        .map(|(sa, sb)| {
                            let mut v = Vec3::zeros();
                            v[axis] = sign * h[axis];
                            v[a] = sa * h[a];
                            v[b] = sb * h[b];
                            transform_point(world_from_shape, &v)
                        })
                        .collect();
                    let mid = corners.iter().sum::<Vec3>() / 4.0;
                    out.push(Facet {
                        outline: Outline::Polygon(corners.iter().map(|c| p.px(c)).collect()),
                        depth: p.depth(&mid),
                        shade: shade_of(&n, p),
                    });
                }
            }
        }
        Shape::Sphere { radius } => out.push(Facet {
            outline: Outline::Circle(p.px(&centre), radius * p.scale),
            depth: p.depth(&centre),
            shade: 0.9,
        }),
        Shape::Cylinder { radius, height } => {
            let pts: Vec<P2> = rim(world_from_shape, *radius, -height / 2.0)
                .chain(rim(world_from_shape, *radius, height / 2.0))
                .map(|v| p.px(&v))
                .collect();
            let axis = world_from_shape.rotation * Vec3::z();
            out.push(Facet {
                outline: Outline::Polygon(convex_hull(pts)),
                depth: p.depth(&centre),
                shade: 0.8,
            });
            let facing = axis.dot(&p.toward);
            if facing.abs() > 1e-6 {
                let z = facing.signum() * height / 2.0;
                let cap: Vec<P2> = rim(world_from_shape, *radius, z)
                    .map(|v| p.px(&v))
                    .collect();
                let n = axis * facing.signum();
                out.push(Facet {
                    outline: Outline::Polygon(cap),
                    depth: p.depth(&(centre + axis * z)),
                    shade: shade_of(&n, p),
                });
            }
        }
        Shape::Capsule { radius, height } => {
            let axis = world_from_shape.rotation * Vec3::z();
            let mut pts = Vec::with_capacity(2 * CIRCLE_SAMPLES);
            for e in [-0.5, 0.5] {
                circle_points(
                    p.px(&(centre + axis * (e * height))),
                    radius * p.scale,
                    &mut pts,
                );
            }
            out.push(Facet {
                outline: Outline::Polygon(convex_hull(pts)),
                depth: p.depth(&centre),
                shade: 0.85,
            });
        }
        Shape::Mesh {
            vertices,
            triangles,
        } => {
            let world: Vec<Vec3> = vertices
                .iter()
                .map(|v| transform_point(world_from_shape, v))
                .collect();
            if triangles.len() > MAX_MESH_TRIANGLES {
                let pts = world.iter().map(|v| p.px(v)).collect();
                out.push(Facet {
                    outline: Outline::Polygon(convex_hull(pts)),
                    depth: p.depth(&centre),
                    shade: 0.8,
                });
                return;
            }
            for t in triangles {
                let (Some(a), Some(b), Some(c)) = (
                    world.get(t[0] as usize),
                    world.get(t[1] as usize),
                    world.get(t[2] as usize),
                ) else {
                    continue;
                };
                let n = (b - a).cross(&(c - a));
                let n = if n.norm() > 0.0 {
                    n.normalize()
                } else {
                    p.toward
                };
                out.push(Facet {
                    outline: Outline::Polygon(vec![p.px(a), p.px(b), p.px(c)]),
                    depth: p.depth(&((a + b + c) / 3.0)),
                    shade: shade_of(&n, p),
                });
            }
        }
    }
}

/// Points on the shape's bounding box in the world (for fitting a view around it).
pub fn bounding_points(shape: &Shape, world_from_shape: &Pose) -> Vec<Vec3> {
    let half = match shape {
        Shape::Box { size } => size / 2.0,
        Shape::Sphere { radius } => Vec3::repeat(*radius),
        Shape::Cylinder { radius, height } => Vec3::new(*radius, *radius, height / 2.0),
        Shape::Capsule { radius, height } => Vec3::new(*radius, *radius, height / 2.0 + radius),
        Shape::Mesh { vertices, .. } => {
            return vertices
                .iter()
                .map(|v| transform_point(world_from_shape, v))
                .collect();
        }
    };
    let mut out = Vec::with_capacity(8);
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                let v = Vec3::new(sx * half.x, sy * half.y, sz * half.z);
                out.push(transform_point(world_from_shape, &v));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::picture::view::View;

    #[test]
    fn hull_of_a_square_with_an_inner_point() {
        let h = convex_hull(vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.5],
        ]);
        assert_eq!(h.len(), 4);
        assert!(!h.contains(&[0.5, 0.5]));
    }

    #[test]
    fn a_box_seen_from_the_front_shows_one_face_of_its_true_size() {
        let p = Projection::fit(
            View::Front,
            &[Vec3::zeros(), Vec3::new(1.0, 0.0, 1.0)],
            0.0,
            0.0,
            100.0,
            100.0,
        );
        let mut f = Vec::new();
        facets(
            &Shape::Box {
                size: Vec3::new(0.2, 0.4, 0.6),
            },
            &Pose::identity(),
            &p,
            &mut f,
        );
        assert_eq!(f.len(), 1, "only the −y face looks at a viewer on −y");
        let Outline::Polygon(pts) = &f[0].outline else {
            panic!()
        };
        let xs: Vec<f64> = pts.iter().map(|q| q[0]).collect();
        let ys: Vec<f64> = pts.iter().map(|q| q[1]).collect();
        let w = xs.iter().cloned().fold(f64::MIN, f64::max)
            - xs.iter().cloned().fold(f64::MAX, f64::min);
        let h = ys.iter().cloned().fold(f64::MIN, f64::max)
            - ys.iter().cloned().fold(f64::MAX, f64::min);
        assert!((w - 0.2 * p.scale).abs() < 1e-9 && (h - 0.6 * p.scale).abs() < 1e-9);
    }
}
