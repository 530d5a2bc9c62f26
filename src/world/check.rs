//! Robot link geometry and the collision queries, Model/Data style: a [`Checker`] is built
//! once per robot (link shapes, the pairs to test, reach bounds) and owns every buffer a
//! check needs, so checking a configuration allocates nothing (a found contact allocates its
//! two names).
//!
//! * **Links**: by default link i is a capsule from joint i's frame origin to joint i+1's (the
//!   last to the flange), radius from the robot file's `[collision] link_radius` or
//!   [`DEFAULT_LINK_RADIUS`]. A link with explicit shapes (`[[collision.shape]]`) is those
//!   shapes instead, placed in the link frame. Links are named after their joints; the last
//!   link carries the flange.
//! * **Tool**: the shapes of `[[tool.shape]]` (or set later with
//!   [`Checker::set_tool_shapes`]), placed in the flange frame; one body named `tool`.
//! * **Pairs**: every robot shape against the world (through the world's BVH: candidates are
//!   the obstacles whose boxes overlap the shape's box); body pairs at least two apart that
//!   the robot file does not allow (the tool counts as body n, after the last link, so it is
//!   checked against every link but the last); a grasped object against the world and every
//!   link but the last (not against the tool, which holds it).
//! * **Motion bound**: between joint vectors `qa` and `qb` interpolated linearly, no point of
//!   the robot moves more than `Σ_j |Δq_j|·reach_j` (revolute) or `|Δq_j|` (prismatic), where
//!   `reach_j` bounds the distance of any robot point beyond joint j from joint j's axis.

use super::{from_parry_point, to_parry, to_pvec, World, WorldError};
use crate::geometry::{PlacedShape, Shape as GeoShape};
use crate::kinematics::{forward_kinematics, FkData, KinematicsError};
use crate::math::{Pose, Real, Vec3};
use crate::model::{CollisionSpec, RobotModel, DEFAULT_LINK_RADIUS};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::math::Pose as PPose;
use parry3d_f64::query;
use parry3d_f64::shape::{Capsule, Shape, SharedShape};

/// One link's generated capsule (the joint-table skeleton), in the link's frame (metres).
/// A link with explicit shapes is not checked as this capsule: see [`Checker::shapes`].
#[derive(Debug, Clone, PartialEq)]
pub struct LinkGeometry {
    pub name: String,
    pub start: Vec3,
    pub end: Vec3,
    pub radius: Real,
}

/// A body taking part in a contact.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Body {
    /// A robot link (named after its joint).
    Link(String),
    /// A free scene object.
    Object(String),
    /// The object the tool holds.
    Grasped(String),
    /// The tool's own geometry (`[[tool.shape]]`).
    Tool,
}

impl Body {
    /// The link's or object's name; `tool` for the tool.
    pub fn name(&self) -> &str {
        match self {
            Body::Link(n) | Body::Object(n) | Body::Grasped(n) => n,
            Body::Tool => "tool",
        }
    }
}

impl std::fmt::Display for Body {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Body::Link(n) => write!(f, "link {n}"),
            Body::Object(n) => write!(f, "object {n}"),
            Body::Grasped(n) => write!(f, "grasped object {n}"),
            Body::Tool => write!(f, "tool"),
        }
    }
}

/// Two bodies closer than the required clearance.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    pub a: Body,
    pub b: Body,
    /// Signed distance (m): negative is the penetration depth, positive a clearance below
    /// the required minimum.
    pub distance: Real,
    /// Witness points in the world (m).
    pub point_a: Vec3,
    pub point_b: Vec3,
}

/// The minimum clearance of a configuration and where it is.
pub type Clearance = Contact;

/// The robot body a shape belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Owner {
    /// Link i (0-based, named after joint i); its frame is FK's `world_from_link[i]`.
    Link(usize),
    /// The tool; its frame is the flange.
    Tool,
}

/// One collision shape of the robot as checked, for drawing: its body, its pose in that
/// body's frame (link i's frame, or the flange for the tool) and its geometry. World pose:
/// `world_from_link[i] · frame_from_shape` (tool: `world_from_flange · frame_from_shape`).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotShape {
    pub owner: Owner,
    /// The link's (joint's) name, or `tool`.
    pub name: String,
    pub frame_from_shape: Pose,
    pub shape: GeoShape,
    /// Whether this is the capsule generated from the joint table (the link has no explicit
    /// shapes).
    pub generated: bool,
}

/// Which parry shape a pair member is (internal, allocation free).
#[derive(Clone, Copy)]
pub(super) enum Who {
    /// Index into the robot's parts.
    Part(usize),
    Object(usize),
    Grasped,
}

/// A robot shape ready for parry.
#[derive(Clone)]
struct Part {
    /// Body index: 0 … n−1 the links, n the tool.
    body: usize,
    shape: SharedShape,
    frame_from_part: PPose,
    /// `frame_from_part` is not the identity.
    offset: bool,
}

/// Link geometry plus preallocated buffers for checking one robot against a world.
#[derive(Clone)]
pub struct Checker {
    links: Vec<LinkGeometry>,
    /// Every checked robot shape, described (same order as `parts`).
    shapes: Vec<RobotShape>,
    parts: Vec<Part>,
    /// Self-collision body pairs (i < j; n is the tool), adjacent and allowed pairs excluded.
    pairs: Vec<(usize, usize)>,
    /// The same as pairs of part indices.
    part_pairs: Vec<(usize, usize)>,
    /// Parts checked against a grasped object: every link but the last, not the tool.
    grasp_parts: Vec<usize>,
    /// Per joint: bound on the distance of robot points beyond it (tool shapes included) from
    /// its axis, without the TCP offset and grasped object (added at run time).
    reach: Vec<Real>,
    revolute: Vec<bool>,
    /// Smallest half-thickness of any robot shape (m).
    thickness: Real,
    has_tool: bool,
    fk: FkData,
    /// Per body (links, then the flange): its frame in the world, in parry's form.
    frames: Vec<PPose>,
    poses: Vec<PPose>,
    aabbs: Vec<Aabb>,
    grasp_pose: PPose,
    grasp_aabb: Aabb,
    q: Vec<Real>,
}

/// The generated capsule of a link as a [`GeoShape`] (centred, along z) and its pose.
fn capsule_description(l: &LinkGeometry) -> (Pose, GeoShape) {
    let d = l.end - l.start;
    let len = d.norm();
    let rot = if len < 1e-12 {
        nalgebra::UnitQuaternion::identity()
    } else {
        nalgebra::UnitQuaternion::rotation_between(&Vec3::z(), &d).unwrap_or_else(|| {
            // Antiparallel to z: half a turn about x.
            nalgebra::UnitQuaternion::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI)
        })
    };
    let pose = crate::math::pose_from_parts(rot.to_rotation_matrix(), (l.start + l.end) / 2.0);
    (
        pose,
        GeoShape::Capsule {
            radius: l.radius,
            height: len,
        },
    )
}

/// Half the smallest thickness of a shape (m): a motion step of twice it cannot carry the
/// shape across a thin obstacle. Meshes: half the smallest edge of their bounding box (an
/// estimate; exact for boxes).
fn half_thickness(s: &GeoShape) -> Real {
    match s {
        GeoShape::Box { size } => size.min() / 2.0,
        GeoShape::Sphere { radius } | GeoShape::Capsule { radius, .. } => *radius,
        GeoShape::Cylinder { radius, height } => radius.min(height / 2.0),
        GeoShape::Mesh { vertices, .. } => {
            let mut lo = Vec3::repeat(Real::INFINITY);
            let mut hi = Vec3::repeat(Real::NEG_INFINITY);
            for v in vertices {
                lo = lo.inf(v);
                hi = hi.sup(v);
            }
            ((hi - lo).min() / 2.0).max(0.0)
        }
    }
}

impl Checker {
    /// Link shapes from the model's joint table and `[collision]` data, tool shapes from its
    /// `[[tool.shape]]`. Robot files are validated on load, so their shapes always build; a
    /// model built by hand with an invalid shape (a negative size, an empty mesh) falls back
    /// to the generated capsules and no tool shapes: use [`Checker::try_new`] to see the error.
    pub fn new(model: &RobotModel) -> Checker {
        Checker::try_new(model).unwrap_or_else(|_| {
            let spec = CollisionSpec {
                link_radius: model.collision.link_radius.clone(),
                allowed_pairs: model.collision.allowed_pairs.clone(),
                ..CollisionSpec::default()
            };
            Checker::build(model, &spec).unwrap_or_else(|_| Checker::build_capsules_only(model))
        })
    }

    /// As [`Checker::new`], with the error of an explicit shape that does not build.
    pub fn try_new(model: &RobotModel) -> Result<Checker, WorldError> {
        Checker::build(model, &model.collision)
    }

    fn build_capsules_only(model: &RobotModel) -> Checker {
        // Generated capsules only build parry capsules, which cannot fail.
        match Checker::build(model, &CollisionSpec::default()) {
            Ok(c) => c,
            Err(_) => unreachable!("generated capsules always build"),
        }
    }

    fn build(model: &RobotModel, spec: &CollisionSpec) -> Result<Checker, WorldError> {
        let n = model.dof();
        let links: Vec<LinkGeometry> = model
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| LinkGeometry {
                name: j.name.clone(),
                start: Vec3::zeros(),
                end: j.after.translation.vector,
                radius: spec
                    .link_radius
                    .get(i)
                    .copied()
                    .unwrap_or(DEFAULT_LINK_RADIUS),
            })
            .collect();
        let mut shapes = Vec::new();
        let mut parts = Vec::new();
        let explicit = |parts: &mut Vec<Part>,
                        shapes: &mut Vec<RobotShape>,
                        body: usize,
                        owner: Owner,
                        name: &str,
                        p: &PlacedShape| {
            let shape = p.shape.clone();
            crate::geometry::check_pose(&p.frame_from_shape, &format!("{name}: shape position"))
                .map_err(|message| WorldError::InvalidShape {
                    what: shape.kind(),
                    message,
                })?;
            let built = super::build_shape(&shape)?;
            let mut frame_from_part = to_parry(&p.frame_from_shape);
            let corrected = super::parry_offset(&shape);
            if let Some(o) = &corrected {
                frame_from_part *= *o;
            }
            parts.push(Part {
                body,
                shape: built,
                frame_from_part,
                offset: corrected.is_some() || p.frame_from_shape != Pose::identity(),
            });
            shapes.push(RobotShape {
                owner,
                name: name.to_string(),
                frame_from_shape: p.frame_from_shape,
                shape,
                generated: false,
            });
            Ok::<(), WorldError>(())
        };
        for (i, l) in links.iter().enumerate() {
            let own = spec.shapes_of(i);
            if own.is_empty() {
                let (pose, shape) = capsule_description(l);
                parts.push(Part {
                    body: i,
                    shape: SharedShape::new(Capsule::new(
                        to_pvec(&l.start),
                        to_pvec(&l.end),
                        l.radius,
                    )),
                    frame_from_part: PPose::IDENTITY,
                    offset: false,
                });
                shapes.push(RobotShape {
                    owner: Owner::Link(i),
                    name: l.name.clone(),
                    frame_from_shape: pose,
                    shape,
                    generated: true,
                });
            } else {
                for p in own {
                    explicit(&mut parts, &mut shapes, i, Owner::Link(i), &l.name, p)?;
                }
            }
        }
        for p in &spec.tool_shapes {
            explicit(&mut parts, &mut shapes, n, Owner::Tool, "tool", p)?;
        }
        let has_tool = !spec.tool_shapes.is_empty();
        let bodies = if has_tool { n + 1 } else { n };
        let mut pairs = Vec::new();
        for i in 0..bodies {
            for j in i + 2..bodies {
                if !spec.allowed_pairs.contains(&(i, j)) {
                    pairs.push((i, j));
                }
            }
        }
        let mut part_pairs = Vec::new();
        for &(i, j) in &pairs {
            for (a, _) in parts.iter().enumerate().filter(|(_, p)| p.body == i) {
                for (b, _) in parts.iter().enumerate().filter(|(_, p)| p.body == j) {
                    part_pairs.push((a, b));
                }
            }
        }
        let last = n.saturating_sub(1);
        let grasp_parts = (0..parts.len()).filter(|&k| parts[k].body < last).collect();
        // Reach: how far a point of body i can be from its frame origin, then summed along
        // the chain (joint j's axis passes through its frame origin).
        let extent = |body: usize| {
            shapes
                .iter()
                .zip(&parts)
                .filter(|(_, p)| p.body == body)
                .map(|(s, _)| {
                    s.frame_from_shape.translation.vector.norm() + s.shape.bounding_radius()
                })
                .fold(0.0, Real::max)
        };
        let mut reach = vec![0.0; n];
        let mut beyond = extent(n); // the tool, from the flange
        for i in (0..n).rev() {
            beyond = (links[i].end.norm() + beyond).max(extent(i));
            reach[i] = beyond;
        }
        let thickness = shapes
            .iter()
            .map(|s| half_thickness(&s.shape))
            .fold(Real::INFINITY, Real::min);
        let np = parts.len();
        Ok(Checker {
            shapes,
            parts,
            pairs,
            part_pairs,
            grasp_parts,
            reach,
            revolute: model
                .joints
                .iter()
                .map(|j| j.motion.is_revolute())
                .collect(),
            thickness,
            has_tool,
            fk: FkData::new(model),
            frames: vec![PPose::IDENTITY; n + 1],
            poses: vec![PPose::IDENTITY; np],
            aabbs: vec![Aabb::new_invalid(); np],
            grasp_pose: PPose::IDENTITY,
            grasp_aabb: Aabb::new_invalid(),
            q: vec![0.0; n],
            links,
        })
    }

    /// Replaces the tool's shapes (poses in the flange frame; empty: no tool geometry),
    /// keeping the links of `model`. Nothing changes on an error.
    pub fn set_tool_shapes(
        &mut self,
        model: &RobotModel,
        shapes: &[PlacedShape],
    ) -> Result<(), WorldError> {
        let spec = CollisionSpec {
            tool_shapes: shapes.to_vec(),
            ..model.collision.clone()
        };
        *self = Checker::build(model, &spec)?;
        Ok(())
    }

    /// The generated capsule of every link (the joint-table skeleton), whether or not the
    /// link has explicit shapes; what is checked is [`Checker::shapes`].
    pub fn links(&self) -> &[LinkGeometry] {
        &self.links
    }

    /// Every robot shape that is checked, with its body and its pose in the body's frame:
    /// the generated capsule of a link without explicit shapes, else the link's shapes, then
    /// the tool's. For drawing the robot's collision geometry.
    pub fn shapes(&self) -> &[RobotShape] {
        &self.shapes
    }

    /// Whether the robot has tool geometry.
    pub fn has_tool_shapes(&self) -> bool {
        self.has_tool
    }

    /// The self-collision pairs checked, by body index (links 0 … n−1, the tool n).
    pub fn self_pairs(&self) -> &[(usize, usize)] {
        &self.pairs
    }

    /// Half the smallest thickness of any robot shape (m; a link capsule's radius): the
    /// motion step must not exceed twice it.
    pub fn min_radius(&self) -> Real {
        self.thickness
    }

    /// Places the robot's shapes (and a grasped object) for joints `q` and active tool
    /// `flange_from_tcp`.
    pub fn place(
        &mut self,
        model: &RobotModel,
        world: &mut World,
        q: &[Real],
        flange_from_tcp: &Pose,
    ) -> Result<(), KinematicsError> {
        world.refresh();
        forward_kinematics(model, &mut self.fk, q)?;
        let n = self.fk.world_from_link.len();
        for i in 0..n {
            self.frames[i] = to_parry(&self.fk.world_from_link[i]);
        }
        if self.has_tool {
            self.frames[n] = to_parry(&self.fk.world_from_flange);
        }
        for (k, part) in self.parts.iter().enumerate() {
            let frame = &self.frames[part.body];
            self.poses[k] = if part.offset {
                *frame * part.frame_from_part
            } else {
                *frame
            };
            self.aabbs[k] = part.shape.compute_aabb(&self.poses[k]);
        }
        if let Some(g) = &mut world.grasp {
            let world_from_object = self.fk.world_from_flange * flange_from_tcp * g.tcp_from_object;
            g.body.place(world_from_object);
            self.grasp_pose = g.body.pose;
            self.grasp_aabb = g.body.aabb;
        }
        Ok(())
    }

    /// Bound (m) on how far any robot point (tool shapes and a grasped object included)
    /// moves between joint vectors `qa` and `qb` interpolated linearly.
    pub fn motion_bound(
        &self,
        world: &World,
        flange_from_tcp: &Pose,
        qa: &[Real],
        qb: &[Real],
    ) -> Real {
        let extra = flange_from_tcp.translation.vector.norm() + world.grasp_reach();
        qa.iter()
            .zip(qb)
            .enumerate()
            .map(|(j, (a, b))| {
                let d = (b - a).abs();
                if self.revolute[j] {
                    d * (self.reach[j] + extra)
                } else {
                    d
                }
            })
            .sum()
    }

    /// The first pair of bodies closer than `margin` (m; 0: touching or penetrating) at the
    /// placed configuration, or `None`.
    pub fn first_contact(&self, world: &World, margin: Real) -> Option<Contact> {
        let bodies = &world.bodies;
        for (k, part) in self.parts.iter().enumerate() {
            let query_box = self.aabbs[k].loosened(margin);
            for leaf in world.bvh.intersect_aabb(&query_box) {
                // The BVH is rebuilt by `place` (World::refresh): every leaf is a body.
                let Some(b) = bodies.get(leaf as usize) else {
                    continue;
                };
                if hit(
                    &self.poses[k],
                    part.shape.as_ref(),
                    &b.pose,
                    b.shape.as_ref(),
                    margin,
                ) {
                    return Some(self.contact(
                        world,
                        Who::Part(k),
                        Who::Object(leaf as usize),
                        margin,
                    ));
                }
            }
        }
        for &(a, b) in &self.part_pairs {
            if self.aabbs[a].loosened(margin).intersects(&self.aabbs[b])
                && hit(
                    &self.poses[a],
                    self.parts[a].shape.as_ref(),
                    &self.poses[b],
                    self.parts[b].shape.as_ref(),
                    margin,
                )
            {
                return Some(self.contact(world, Who::Part(a), Who::Part(b), margin));
            }
        }
        if let Some(g) = &world.grasp {
            let query_box = self.grasp_aabb.loosened(margin);
            for leaf in world.bvh.intersect_aabb(&query_box) {
                // The BVH is rebuilt by `place` (World::refresh): every leaf is a body.
                let Some(b) = bodies.get(leaf as usize) else {
                    continue;
                };
                if hit(
                    &g.body.pose,
                    g.body.shape.as_ref(),
                    &b.pose,
                    b.shape.as_ref(),
                    margin,
                ) {
                    return Some(self.contact(
                        world,
                        Who::Grasped,
                        Who::Object(leaf as usize),
                        margin,
                    ));
                }
            }
            for &k in &self.grasp_parts {
                if query_box.intersects(&self.aabbs[k])
                    && hit(
                        &self.poses[k],
                        self.parts[k].shape.as_ref(),
                        &g.body.pose,
                        g.body.shape.as_ref(),
                        margin,
                    )
                {
                    return Some(self.contact(world, Who::Part(k), Who::Grasped, margin));
                }
            }
        }
        None
    }

    /// Whether any pair's boxes, grown by `grow` (m), overlap: if not, no pair can come closer
    /// than `grow` minus the margin while the robot moves less than that.
    fn any_candidate(&self, world: &World, grow: Real) -> bool {
        for a in &self.aabbs {
            if world.bvh.intersect_aabb(&a.loosened(grow)).next().is_some() {
                return true;
            }
        }
        for &(a, b) in &self.part_pairs {
            if self.aabbs[a]
                .loosened(2.0 * grow)
                .intersects(&self.aabbs[b])
            {
                return true;
            }
        }
        if world.grasp.is_some() {
            let g = self.grasp_aabb.loosened(grow);
            if world.bvh.intersect_aabb(&g).next().is_some() {
                return true;
            }
            if self
                .grasp_parts
                .iter()
                .any(|&k| self.aabbs[k].loosened(grow).intersects(&g))
            {
                return true;
            }
        }
        false
    }

    /// Checks joints `q`: the first contact closer than `margin`.
    pub fn check(
        &mut self,
        model: &RobotModel,
        world: &mut World,
        q: &[Real],
        flange_from_tcp: &Pose,
        margin: Real,
    ) -> Result<Option<Contact>, KinematicsError> {
        self.place(model, world, q, flange_from_tcp)?;
        Ok(self.first_contact(world, margin))
    }

    /// Checks the linear joint motion from `qa` (assumed checked) to `qb` with the required
    /// clearance `margin` (m) and a check `step` (m), so that no point
    /// moves more than `step` (m) between two checked configurations. Returns the fraction
    /// of the segment at the first failing check and the contact. The step is capped at twice
    /// the smallest half-thickness of the robot's shapes (and at least 0.1 mm). When no pair's
    /// boxes come within the motion bound of each other the segment is cleared by one
    /// broad-phase pass.
    pub fn check_segment(
        &mut self,
        model: &RobotModel,
        world: &mut World,
        qa: &[Real],
        qb: &[Real],
        flange_from_tcp: &Pose,
        (margin, step): (Real, Real),
    ) -> Result<Option<(Real, Contact)>, KinematicsError> {
        // A shape of half-thickness r cannot jump over an obstacle if it moves at most 2r per check.
        let step = step.min(2.0 * self.min_radius()).max(1e-4);
        self.place(model, world, qb, flange_from_tcp)?;
        let d = self.motion_bound(world, flange_from_tcp, qa, qb);
        if d <= step {
            return Ok(self.first_contact(world, margin).map(|c| (1.0, c)));
        }
        if !self.any_candidate(world, margin + d) {
            return Ok(None);
        }
        let n = (d / step).ceil() as usize;
        for k in 1..=n {
            // A robot with huge shapes or a huge joint step needs many checks: Ctrl-C stops them.
            if k % 1024 == 0 && crate::interrupt::requested() {
                return Err(KinematicsError::Interrupted);
            }
            let s = k as Real / n as Real;
            for (o, (a, b)) in self.q.iter_mut().zip(qa.iter().zip(qb)) {
                *o = a + (b - a) * s;
            }
            let q = std::mem::take(&mut self.q);
            let placed = self.place(model, world, &q, flange_from_tcp);
            self.q = q;
            placed?;
            if let Some(c) = self.first_contact(world, margin) {
                return Ok(Some((s, c)));
            }
        }
        Ok(None)
    }

    /// The smallest distance between any checked pair at joints `q` (negative: penetration)
    /// with the two bodies and witness points; `None` for a robot with nothing to compare.
    /// Robot–world pairs go through the world's BVH, best first (branches whose boxes are
    /// farther than the best distance so far are never opened).
    pub fn clearance(
        &mut self,
        model: &RobotModel,
        world: &mut World,
        q: &[Real],
        flange_from_tcp: &Pose,
    ) -> Result<Option<Clearance>, KinematicsError> {
        self.place(model, world, q, flange_from_tcp)?;
        let mut best: Option<(Real, Who, Who, Vec3, Vec3)> = None;
        let bound = |best: &Option<(Real, Who, Who, Vec3, Vec3)>| {
            best.as_ref().map(|b| b.0).unwrap_or(Real::INFINITY)
        };
        // Against the world: best-first through the BVH per robot body.
        let nearest_object = |best: &mut Option<(Real, Who, Who, Vec3, Vec3)>,
                              who: Who,
                              pose: &PPose,
                              shape: &dyn Shape,
                              aabb: &Aabb| {
            let found = world.bvh.find_best(
                bound(best),
                |node, _| {
                    let gap = aabb_gap(&node.aabb(), aabb);
                    // Overlapping boxes: any penetration depth is possible.
                    if gap > 0.0 {
                        gap
                    } else {
                        -1e300
                    }
                },
                |leaf, best_cost| {
                    let o = &world.bodies[leaf as usize];
                    signed_distance(pose, shape, &o.pose, o.shape.as_ref(), best_cost)
                },
            );
            if let Some((leaf, (d, (pa, pb)))) = found {
                if d < bound(best) {
                    *best = Some((d, who, Who::Object(leaf as usize), pa, pb));
                }
            }
        };
        for (k, part) in self.parts.iter().enumerate() {
            nearest_object(
                &mut best,
                Who::Part(k),
                &self.poses[k],
                part.shape.as_ref(),
                &self.aabbs[k],
            );
        }
        if let Some(g) = &world.grasp {
            nearest_object(
                &mut best,
                Who::Grasped,
                &g.body.pose,
                g.body.shape.as_ref(),
                &g.body.aabb,
            );
        }
        // Robot against itself (and the grasped object): few pairs, pruned by their boxes.
        let mut consider = |a: Who, b: Who| {
            let (pa, ga, ba) = self.placed(world, a);
            let (pb, gb, bb) = self.placed(world, b);
            let limit = bound(&best);
            // Separate boxes bound the distance from below; overlapping ones (gap 0) may hide
            // any penetration depth, so they are never pruned.
            if aabb_gap(ba, bb) > limit.max(0.0) {
                return;
            }
            if let Some((d, (wa, wb))) = signed_distance(pa, ga, pb, gb, limit) {
                if d < limit {
                    best = Some((d, a, b, wa, wb));
                }
            }
        };
        for &(a, b) in &self.part_pairs {
            consider(Who::Part(a), Who::Part(b));
        }
        if world.grasp.is_some() {
            for &k in &self.grasp_parts {
                consider(Who::Part(k), Who::Grasped);
            }
        }
        Ok(best.map(|(d, a, b, pa, pb)| Contact {
            a: self.body(world, a),
            b: self.body(world, b),
            distance: d,
            point_a: pa,
            point_b: pb,
        }))
    }

    /// Brute force over every pair, without the broad phase (for benchmarks and tests):
    /// whether anything is closer than `margin`.
    pub fn any_contact_brute_force(&self, world: &World, margin: Real) -> bool {
        for (k, part) in self.parts.iter().enumerate() {
            for b in &world.bodies {
                if hit(
                    &self.poses[k],
                    part.shape.as_ref(),
                    &b.pose,
                    b.shape.as_ref(),
                    margin,
                ) {
                    return true;
                }
            }
        }
        self.part_pairs.iter().any(|&(a, b)| {
            hit(
                &self.poses[a],
                self.parts[a].shape.as_ref(),
                &self.poses[b],
                self.parts[b].shape.as_ref(),
                margin,
            )
        })
    }

    /// The placed parts' boxes (after [`Checker::place`]).
    pub(super) fn placed_aabbs(&self) -> &[Aabb] {
        &self.aabbs
    }

    /// Every placed shape of the robot, then the object `own` holds.
    pub(super) fn placed_iter<'a>(
        &'a self,
        own: &'a World,
    ) -> impl Iterator<Item = (Who, &'a PPose, &'a dyn Shape, &'a Aabb)> + 'a {
        (0..self.parts.len())
            .map(move |k| {
                (
                    Who::Part(k),
                    &self.poses[k],
                    self.parts[k].shape.as_ref(),
                    &self.aabbs[k],
                )
            })
            .chain(own.grasp.iter().map(|g| {
                (
                    Who::Grasped,
                    &g.body.pose,
                    g.body.shape.as_ref(),
                    &g.body.aabb,
                )
            }))
    }

    pub(super) fn body_of(&self, own: &World, w: Who) -> Body {
        self.body(own, w)
    }

    fn placed<'a>(&'a self, world: &'a World, w: Who) -> (&'a PPose, &'a dyn Shape, &'a Aabb) {
        match w {
            Who::Part(k) => (&self.poses[k], self.parts[k].shape.as_ref(), &self.aabbs[k]),
            Who::Object(k) => {
                let b = &world.bodies[k];
                (&b.pose, b.shape.as_ref(), &b.aabb)
            }
            Who::Grasped => match &world.grasp {
                Some(g) => (&g.body.pose, g.body.shape.as_ref(), &g.body.aabb),
                None => (&self.poses[0], self.parts[0].shape.as_ref(), &self.aabbs[0]),
            },
        }
    }

    fn body(&self, world: &World, w: Who) -> Body {
        match w {
            Who::Part(k) => match self.shapes[k].owner {
                Owner::Link(i) => Body::Link(self.links[i].name.clone()),
                Owner::Tool => Body::Tool,
            },
            Who::Object(k) => Body::Object(world.bodies[k].object.name.clone()),
            Who::Grasped => Body::Grasped(world.attached().unwrap_or("").to_string()),
        }
    }

    /// The contact details of a pair found colliding.
    fn contact(&self, world: &World, a: Who, b: Who, margin: Real) -> Contact {
        let (pa, ga, _) = self.placed(world, a);
        let (pb, gb, _) = self.placed(world, b);
        let (distance, point_a, point_b) =
            match query::contact(pa, ga, pb, gb, margin.max(0.0) + 1e-9) {
                Ok(Some(c)) => (
                    c.dist,
                    from_parry_point(c.point1),
                    from_parry_point(c.point2),
                ),
                _ => (0.0, Vec3::zeros(), Vec3::zeros()),
            };
        Contact {
            a: self.body(world, a),
            b: self.body(world, b),
            distance,
            point_a,
            point_b,
        }
    }
}

/// Signed distance (negative: penetration depth) and witness points of two shapes, if it is
/// below `limit` (an infinite limit always answers).
fn signed_distance(
    p1: &PPose,
    g1: &dyn Shape,
    p2: &PPose,
    g2: &dyn Shape,
    limit: Real,
) -> Option<(Real, (Vec3, Vec3))> {
    let prediction = if limit.is_finite() {
        limit.max(0.0)
    } else {
        1e6
    };
    match query::contact(p1, g1, p2, g2, prediction) {
        Ok(Some(c)) if c.dist < limit => Some((
            c.dist,
            (from_parry_point(c.point1), from_parry_point(c.point2)),
        )),
        _ => None,
    }
}

/// Whether two shapes are closer than `margin` (touching counts at margin 0).
fn hit(p1: &PPose, g1: &dyn Shape, p2: &PPose, g2: &dyn Shape, margin: Real) -> bool {
    if margin <= 0.0 {
        query::intersection_test(p1, g1, p2, g2)
            .map(|r| r.intersecting)
            .unwrap_or(false)
    } else {
        query::distance(p1, g1, p2, g2)
            .map(|d| d.distance < margin)
            .unwrap_or(false)
    }
}

/// A lower bound on the distance between two boxes (0 if they overlap).
fn aabb_gap(a: &Aabb, b: &Aabb) -> Real {
    let dx = (a.mins.x - b.maxs.x).max(b.mins.x - a.maxs.x).max(0.0);
    let dy = (a.mins.y - b.maxs.y).max(b.mins.y - a.maxs.y).max(0.0);
    let dz = (a.mins.z - b.maxs.z).max(b.mins.z - a.maxs.z).max(0.0);
    (dx * dx + dy * dy + dz * dz).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{pose_from_parts, rot_x, rot_z};
    use crate::model::parse_robot;
    use crate::world::Object;

    /// The smallest signed distance over every checked pair, by exhaustive loop (no BVH, no
    /// box pruning): the yardstick for the best-first clearance.
    fn brute_clearance(c: &Checker, w: &World) -> Real {
        let mut best = Real::INFINITY;
        let mut take = |p1: &PPose, g1: &dyn Shape, p2: &PPose, g2: &dyn Shape| {
            if let Ok(Some(k)) = query::contact(p1, g1, p2, g2, 1e6) {
                best = best.min(k.dist);
            }
        };
        for (k, part) in c.parts.iter().enumerate() {
            for b in &w.bodies {
                take(&c.poses[k], part.shape.as_ref(), &b.pose, b.shape.as_ref());
            }
        }
        for &(a, b) in &c.part_pairs {
            take(
                &c.poses[a],
                c.parts[a].shape.as_ref(),
                &c.poses[b],
                c.parts[b].shape.as_ref(),
            );
        }
        best
    }

    #[test]
    fn best_first_clearance_equals_the_exhaustive_minimum() {
        let m = parse_robot(
            "[robot]\nname = \"t\"\nunits = { length = \"mm\", angle = \"deg\" }\n\
             [[joint]]\nname = \"a\"\nmotion = \"Rz\"\ntr = [0, 0, 300]\nr = [90, 0, 0]\nlimits = [-180, 180]\nmax_velocity = 90\nmax_acceleration = 90\n\
             [[joint]]\nname = \"b\"\nmotion = \"Rz\"\ntr = [400, 0, 0]\nlimits = [-180, 180]\nmax_velocity = 90\nmax_acceleration = 90\n\
             [[joint]]\nname = \"c\"\nmotion = \"Rz\"\ntr = [300, 0, 0]\nlimits = [-180, 180]\nmax_velocity = 90\nmax_acceleration = 90\n\
             [[tool.shape]]\nshape = \"box\"\nsize = [150, 40, 40]\ntr = [75, 0, 0]\n\
             [[collision.shape]]\nlink = \"b\"\nshape = \"cylinder\"\nradius = 40\nheight = 350\ntr = [200, 0, 0]\nr = [0, 90, 0]\n",
            "t.toml",
        )
        .unwrap();
        let mut w = World::new();
        // 40 obstacles of every primitive kind on a grid around the arm (deterministic).
        for k in 0..40 {
            let a = k as Real * 0.7;
            let r = 0.35 + 0.03 * (k % 9) as Real;
            let shape = match k % 4 {
                0 => GeoShape::Box {
                    size: Vec3::new(0.05, 0.08, 0.1),
                },
                1 => GeoShape::Sphere { radius: 0.04 },
                2 => GeoShape::Cylinder {
                    radius: 0.03,
                    height: 0.12,
                },
                _ => GeoShape::Capsule {
                    radius: 0.02,
                    height: 0.1,
                },
            };
            w.add(Object {
                name: format!("o{k}"),
                shape,
                frame: "world".into(),
                world_from_object: pose_from_parts(
                    rot_z(a) * rot_x(0.3 * k as Real),
                    Vec3::new(r * a.cos(), r * a.sin(), 0.05 * (k % 11) as Real),
                ),
            })
            .unwrap();
        }
        let mut c = Checker::new(&m);
        assert_eq!(c.shapes().len(), 4);
        let mut compared = 0;
        for k in 0..120 {
            let t = k as Real;
            let q = [
                (t * 0.37).sin() * 3.0,
                (t * 0.53).cos() * 2.5,
                (t * 0.71).sin() * 2.8,
            ];
            let cl = c.clearance(&m, &mut w, &q, &m.tool).unwrap().unwrap();
            let brute = brute_clearance(&c, &w);
            assert!(
                (cl.distance - brute).abs() < 1e-9,
                "q = {q:?}: best first {} vs exhaustive {brute}",
                cl.distance
            );
            compared += 1;
        }
        assert_eq!(compared, 120);
    }
}
