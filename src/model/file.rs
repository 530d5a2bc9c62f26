//! The robot definition file (TOML): parsing, unit conversion and validation.
//!
//! Every error names the file, line and column and says what was expected. The format is
//! documented in the README ("Robot files"); in short:
//!
//! ```toml
//! [robot]
//! name = "planar_2r"
//! units = { length = "m", angle = "deg" }   # required: "mm" | "m", "deg" | "rad"
//! kinematics = "joint_table"                # or "dh" (standard) or "modified_dh" (Craig)
//!
//! [base]                       # optional row WCS → K1: translation, then Rx·Ry·Rz
//! tr = [0, 0, 0]
//! r = [0, 0, 0]
//!
//! [[joint]]                    # one row per joint (joint_table form)
//! name = "shoulder"
//! motion = "Rz"                # Rx Ry Rz Tx Ty Tz
//! tr = [1.0, 0, 0]             # constant transform to the next frame
//! r = [0, 0, 0]
//! limits = [-170, 170]         # angle unit (revolute) or length unit (prismatic)
//! max_velocity = 180           # unit per second (optional: motions need it, kinematics not)
//! max_acceleration = 600       # unit per second squared (optional, likewise)
//!
//! [tool]                       # optional row flange → TCP
//! tr = [0, 0, 0]
//!
//! [[tool.shape]]               # optional tool geometry, pose in the flange frame
//! shape = "box"                # box | sphere | cylinder | capsule | mesh
//! size = [60, 60, 100]
//! tr = [0, 0, 50]
//!
//! [collision]                  # optional
//! link_radius = [50, 40]       # generated capsule radius per link
//! allowed_pairs = [["j1", "tool"]]
//!
//! [[collision.shape]]          # explicit geometry replacing link j2's capsule
//! link = "j2"                  # pose in the link frame (after the joint's motion)
//! shape = "mesh"
//! file = "meshes/j2.stl"       # relative to the robot file
//! unit = "mm"                  # the mesh file's length unit (default: the file's); scale = 1
//!
//! [configurations]             # named joint vectors in the file's units
//! zero = [0, 0]
//! ```

use super::dh::{self, DhConvention, DhRow};
use super::{row_transform, CollisionSpec, Joint, Motion, Range, RobotModel};
use crate::geometry::{check_coordinate, PlacedShape, Shape, MAX_COORDINATE};
use crate::math::{fmt_real, Pose, Real, Vec3};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::BTreeMap;
use std::ops::Range as ByteRange;
use std::path::Path;
use toml::Spanned;

/// Exactly `N` finite numbers in a file (`tr = [x, y, z]`, `limits = [min, max]`): a 4th
/// element in `tr` or a `nan` is an error the TOML reader reports at the array, with its
/// line and column. Robot, scene and points files use it for every fixed-length list.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Numbers<const N: usize>(pub [Real; N]);

impl<'de, const N: usize> Deserialize<'de> for Numbers<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let v: Vec<Real> = Vec::deserialize(d)?;
        if v.len() != N {
            return Err(D::Error::custom(format!(
                "expected {N} numbers, got {}",
                v.len()
            )));
        }
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(D::Error::custom(format!(
                "expected finite numbers, got {x}"
            )));
        }
        let mut out = [0.0; N];
        out.copy_from_slice(&v);
        Ok(Numbers(out))
    }
}

impl<const N: usize> Serialize for Numbers<N> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

/// Most joints a robot may have (a robot file with more is an error).
pub const MAX_JOINTS: usize = 64;

/// An error in a robot file, or reading it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    #[error("{path}: cannot read robot file: {message}")]
    Io { path: String, message: String },
    #[error("{path}:{line}:{column}: {message}")]
    At {
        path: String,
        line: usize,
        column: usize,
        message: String,
    },
}

/// Reads and validates a robot file.
pub fn load_robot(path: &Path) -> Result<RobotModel, ModelError> {
    let text = crate::files::read_text(path).map_err(|e| ModelError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    let mut model = parse_robot_in(&text, &path.display().to_string(), Some(parent_dir(path)))?;
    model.path = Some(path.to_path_buf());
    Ok(model)
}

/// Parses a robot file's text; `origin` names it in error messages. Mesh files cannot be
/// resolved without a directory: use [`parse_robot_in`] (or [`load_robot`]) for robots with
/// mesh shapes.
pub fn parse_robot(text: &str, origin: &str) -> Result<RobotModel, ModelError> {
    parse_robot_in(text, origin, None)
}

/// Parses a robot file's text; mesh `file`s are relative to `dir` (the robot file's
/// directory); without one, a mesh shape is an error.
pub fn parse_robot_in(
    text: &str,
    origin: &str,
    dir: Option<&Path>,
) -> Result<RobotModel, ModelError> {
    let ctx = Ctx { text, origin, dir };
    let raw: RawFile = toml::from_str(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        ctx.err(span, e.message().trim_end_matches('\n'))
    })?;
    ctx.build(raw)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    robot: Spanned<RawRobot>,
    base: Option<RawRow>,
    #[serde(default)]
    joint: Vec<Spanned<RawJoint>>,
    flange: Option<Spanned<RawDhFixed>>,
    tool: Option<RawTool>,
    #[serde(default)]
    configurations: BTreeMap<String, Spanned<Vec<Spanned<Real>>>>,
    collision: Option<Spanned<RawCollision>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCollision {
    #[serde(default)]
    link_radius: Option<Spanned<Vec<Real>>>,
    #[serde(default)]
    allowed_pairs: Vec<Spanned<[String; 2]>>,
    #[serde(default)]
    shape: Vec<Spanned<RawShape>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTool {
    tr: Option<Spanned<Numbers<3>>>,
    r: Option<Spanned<Numbers<3>>>,
    #[serde(default)]
    shape: Vec<Spanned<RawShape>>,
}

/// One explicit shape of a link (`[[collision.shape]]`) or of the tool (`[[tool.shape]]`).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawShape {
    link: Option<Spanned<String>>,
    frame: Option<Spanned<String>>,
    shape: Spanned<String>,
    size: Option<Spanned<Numbers<3>>>,
    radius: Option<Spanned<Real>>,
    height: Option<Spanned<Real>>,
    file: Option<Spanned<String>>,
    unit: Option<Spanned<String>>,
    scale: Option<Spanned<Real>>,
    tr: Option<Spanned<Numbers<3>>>,
    r: Option<Spanned<Numbers<3>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    name: Spanned<String>,
    #[serde(default)]
    description: String,
    #[serde(default)]
    source: String,
    units: Spanned<RawUnits>,
    kinematics: Option<Spanned<String>>,
    ik: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawUnits {
    length: Spanned<String>,
    angle: Spanned<String>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawRow {
    tr: Option<Spanned<Numbers<3>>>,
    r: Option<Spanned<Numbers<3>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoint {
    name: Spanned<String>,
    // joint_table form
    motion: Option<Spanned<String>>,
    tr: Option<Spanned<Numbers<3>>>,
    r: Option<Spanned<Numbers<3>>>,
    // DH forms
    #[serde(rename = "type")]
    kind: Option<Spanned<String>>,
    d: Option<Spanned<Real>>,
    a: Option<Spanned<Real>>,
    alpha: Option<Spanned<Real>>,
    theta: Option<Spanned<Real>>,
    // common
    limits: Spanned<Numbers<2>>,
    // Optional: a file for kinematics only needs neither (stored as 0, see `Joint`).
    max_velocity: Option<Spanned<Real>>,
    max_acceleration: Option<Spanned<Real>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDhFixed {
    #[serde(default)]
    d: Real,
    #[serde(default)]
    a: Real,
    #[serde(default)]
    alpha: Real,
    #[serde(default)]
    theta: Real,
}

#[derive(Clone, Copy, PartialEq)]
enum Form {
    Table,
    Dh(DhConvention),
}

struct Units {
    length: Real,
    angle: Real,
}

struct Ctx<'a> {
    text: &'a str,
    origin: &'a str,
    dir: Option<&'a Path>,
}

impl Ctx<'_> {
    /// An error at a byte span of the file.
    fn err(&self, span: ByteRange<usize>, message: impl Into<String>) -> ModelError {
        let (line, column) = line_column(self.text, span.start);
        ModelError::At {
            path: self.origin.to_string(),
            line,
            column,
            message: message.into(),
        }
    }

    fn finite<T>(&self, v: &Spanned<T>, values: &[Real], what: &str) -> Result<(), ModelError> {
        if values.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(self.err(v.span(), format!("{what} must be a finite number")))
        }
    }

    /// Lengths (metres, after the unit) must lie within ±[`MAX_COORDINATE`] m.
    fn lengths<T>(&self, v: &Spanned<T>, metres: &[Real], what: &str) -> Result<(), ModelError> {
        for x in metres {
            check_coordinate(*x, what).map_err(|m| self.err(v.span(), m))?;
        }
        Ok(())
    }

    fn build(&self, raw: RawFile) -> Result<RobotModel, ModelError> {
        let robot_span = raw.robot.span();
        let robot = raw.robot.into_inner();
        let units = self.units(&robot.units)?;
        let form = match &robot.kinematics {
            None => Form::Table,
            Some(k) => match k.get_ref().as_str() {
                "joint_table" => Form::Table,
                "dh" => Form::Dh(DhConvention::Standard),
                "modified_dh" => Form::Dh(DhConvention::Modified),
                other => {
                    return Err(self.err(
                        k.span(),
                        format!("unknown kinematics {other:?}: expected \"joint_table\", \"dh\" or \"modified_dh\""),
                    ))
                }
            },
        };
        let name = robot.name.get_ref().trim().to_string();
        if name.is_empty() {
            return Err(self.err(robot.name.span(), "robot name must not be empty"));
        }
        let ik = match &robot.ik {
            None => None,
            Some(k) if super::IK_STRUCTURES.contains(&k.get_ref().as_str()) => {
                Some(k.get_ref().clone())
            }
            Some(k) => {
                return Err(self.err(
                    k.span(),
                    format!(
                        "unknown ik structure {:?}: expected one of {}",
                        k.get_ref(),
                        super::IK_STRUCTURES.join(", ")
                    ),
                ))
            }
        };
        if raw.joint.is_empty() {
            return Err(self.err(
                robot_span,
                "the robot has no joints: expected at least one [[joint]] row",
            ));
        }
        if raw.joint.len() > MAX_JOINTS {
            return Err(self.err(
                raw.joint[MAX_JOINTS].span(),
                format!(
                    "the robot has {} joints; a robot may have at most {MAX_JOINTS}",
                    raw.joint.len()
                ),
            ));
        }

        let mut base = match &raw.base {
            Some(row) => self.row(row, &units, "base")?,
            None => Pose::identity(),
        };
        let mut joints: Vec<Joint> = Vec::with_capacity(raw.joint.len());
        for sj in &raw.joint {
            let j = sj.get_ref();
            let jname = j.name.get_ref().trim().to_string();
            if jname.is_empty() {
                return Err(self.err(j.name.span(), "joint name must not be empty"));
            }
            if joints.iter().any(|o| o.name == jname) {
                return Err(self.err(j.name.span(), format!("duplicate joint name {jname:?}")));
            }
            let (before, motion, offset, after) = match form {
                Form::Table => self.table_joint(j, &units)?,
                Form::Dh(conv) => self.dh_joint(conv, j, &units)?,
            };
            match joints.last_mut() {
                Some(prev) => prev.after *= before,
                None => base *= before,
            }
            let scale = if motion.is_revolute() {
                units.angle
            } else {
                units.length
            };
            let unit_name = if motion.is_revolute() {
                "angle"
            } else {
                "length"
            };
            let [lo, hi] = j.limits.get_ref().0;
            if (lo * scale).abs() > MAX_COORDINATE || (hi * scale).abs() > MAX_COORDINATE {
                return Err(self.err(
                    j.limits.span(),
                    format!(
                        "joint {jname:?}: limits [{}, {}] reach beyond ±{} (metres or radians)",
                        fmt_real(lo),
                        fmt_real(hi),
                        fmt_real(MAX_COORDINATE)
                    ),
                ));
            }
            if lo > hi {
                return Err(self.err(
                    j.limits.span(),
                    format!("joint {jname:?}: limit min {lo} is greater than max {hi} (expected [min, max] in the file's {unit_name} unit)"),
                ));
            }
            let positive = |v: &Spanned<Real>, what: &str| -> Result<Real, ModelError> {
                let x = *v.get_ref();
                if x.is_finite() && x > 0.0 {
                    Ok(x * scale)
                } else {
                    Err(self.err(
                        v.span(),
                        format!("joint {jname:?}: {what} must be a positive number, got {x}"),
                    ))
                }
            };
            let max_velocity = j
                .max_velocity
                .as_ref()
                .map_or(Ok(0.0), |v| positive(v, "max_velocity"))?;
            let max_acceleration = j
                .max_acceleration
                .as_ref()
                .map_or(Ok(0.0), |v| positive(v, "max_acceleration"))?;
            joints.push(Joint {
                name: jname,
                motion,
                offset,
                after,
                limits: Range {
                    min: lo * scale,
                    max: hi * scale,
                },
                max_velocity,
                max_acceleration,
            });
        }
        if let (Some(f), Form::Dh(conv), Some(last)) = (&raw.flange, form, joints.last_mut()) {
            let r = f.get_ref();
            self.finite(f, &[r.d, r.a, r.alpha, r.theta], "a flange parameter")?;
            let row = DhRow {
                prismatic: false,
                d: r.d * units.length,
                a: r.a * units.length,
                alpha: r.alpha * units.angle,
                theta: r.theta * units.angle,
            };
            last.after *= dh::fixed_row(conv, &row);
        } else if let Some(f) = &raw.flange {
            return Err(self.err(
                f.span(),
                "[flange] is a fixed DH row and needs kinematics = \"dh\" or \"modified_dh\"; in a joint table the last row reaches the flange",
            ));
        }
        let tool = match &raw.tool {
            Some(t) => {
                let (tr, r) = self.tr_r(t.tr.as_ref(), t.r.as_ref(), &units)?;
                row_transform(tr, r)
            }
            None => Pose::identity(),
        };

        let mut configurations = Vec::new();
        // The TOML table arrives sorted by name; keep the order the file lists them in.
        let mut listed: Vec<_> = raw.configurations.iter().collect();
        listed.sort_by_key(|(_, values)| values.span().start);
        for (cname, values) in listed {
            if values.get_ref().len() != joints.len() {
                return Err(self.err(
                    values.span(),
                    format!(
                        "configuration {cname:?} has {} values, expected {} (one per joint)",
                        values.get_ref().len(),
                        joints.len()
                    ),
                ));
            }
            let mut q = Vec::with_capacity(joints.len());
            for (v, joint) in values.get_ref().iter().zip(&joints) {
                self.finite(v, &[*v.get_ref()], "a configuration value")?;
                let scale = if joint.motion.is_revolute() {
                    units.angle
                } else {
                    units.length
                };
                let x = *v.get_ref() * scale;
                if !joint.limits.contains(x) {
                    let rev = joint.motion.is_revolute();
                    return Err(self.err(
                        v.span(),
                        format!(
                            "configuration {cname:?}: joint {:?} value {} is outside its limits [{}, {}]",
                            joint.name,
                            super::fmt_joint(x, rev),
                            super::fmt_joint(joint.limits.min, rev),
                            super::fmt_joint(joint.limits.max, rev)
                        ),
                    ));
                }
                q.push(x);
            }
            configurations.push((cname.clone(), q));
        }

        let mut collision = match &raw.collision {
            None => CollisionSpec::default(),
            Some(c) => self.collision(c.get_ref(), &joints, &units)?,
        };
        for s in raw.tool.iter().flat_map(|t| &t.shape) {
            let sh = s.get_ref();
            if let Some(l) = &sh.link {
                return Err(self.err(
                    l.span(),
                    "a [[tool.shape]] belongs to the tool: `link` goes in [[collision.shape]]",
                ));
            }
            let mut placed = self.shape(s, &units)?;
            match sh.frame.as_ref().map(|f| (f, f.get_ref().as_str())) {
                None | Some((_, "flange")) => {}
                Some((_, "tcp")) => placed.frame_from_shape = tool * placed.frame_from_shape,
                Some((f, other)) => {
                    return Err(self.err(
                        f.span(),
                        format!("unknown tool shape frame {other:?}: expected \"flange\" (default) or \"tcp\""),
                    ))
                }
            }
            collision.tool_shapes.push(placed);
        }
        Ok(RobotModel {
            collision,
            name,
            description: robot.description,
            source: robot.source,
            base,
            joints,
            tool,
            configurations,
            ik,
            path: None,
            compiled: Default::default(),
        })
    }

    fn collision(
        &self,
        c: &RawCollision,
        joints: &[Joint],
        units: &Units,
    ) -> Result<CollisionSpec, ModelError> {
        let mut spec = CollisionSpec::default();
        if let Some(r) = &c.link_radius {
            if r.get_ref().len() != joints.len() {
                return Err(self.err(
                    r.span(),
                    format!(
                        "link_radius has {} values, expected {} (one per link, in the file's length unit)",
                        r.get_ref().len(),
                        joints.len()
                    ),
                ));
            }
            if let Some(bad) = r
                .get_ref()
                .iter()
                .find(|v| !(v.is_finite() && **v >= 0.0 && **v * units.length <= MAX_COORDINATE))
            {
                return Err(self.err(
                    r.span(),
                    format!(
                        "link_radius must be non-negative numbers up to {} m, got {}",
                        fmt_real(MAX_COORDINATE),
                        fmt_real(*bad)
                    ),
                ));
            }
            spec.link_radius = r.get_ref().iter().map(|v| v * units.length).collect();
        }
        for pair in &c.allowed_pairs {
            let [a, b] = pair.get_ref();
            let index = |n: &str| {
                let tool = (n == "tool").then_some(CollisionSpec::tool_index(joints.len()));
                joints.iter().position(|j| j.name == n).or(tool).ok_or_else(|| {
                    self.err(
                        pair.span(),
                        format!(
                            "allowed_pairs names unknown link {n:?}: expected joint names or \"tool\" ({})",
                            joints
                                .iter()
                                .map(|j| j.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    )
                })
            };
            let (i, j) = (index(a)?, index(b)?);
            spec.allowed_pairs.push((i.min(j), i.max(j)));
        }
        for s in &c.shape {
            let sh = s.get_ref();
            let Some(link) = &sh.link else {
                return Err(self.err(
                    s.span(),
                    "a [[collision.shape]] needs `link = \"joint name\"` (tool geometry goes in [[tool.shape]])",
                ));
            };
            let Some(i) = joints.iter().position(|j| j.name == *link.get_ref()) else {
                return Err(self.err(
                    link.span(),
                    format!(
                        "unknown link {:?}: expected a joint name ({}); tool geometry goes in [[tool.shape]]",
                        link.get_ref(),
                        joints
                            .iter()
                            .map(|j| j.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            };
            if let Some(f) = &sh.frame {
                return Err(self.err(
                    f.span(),
                    "a link shape's pose is always in its link frame: `frame` belongs in [[tool.shape]]",
                ));
            }
            let placed = self.shape(s, units)?;
            spec.link_shapes.resize(joints.len(), Vec::new());
            spec.link_shapes[i].push(placed);
        }
        Ok(spec)
    }

    /// An explicit shape: its kind, dimensions (length unit, positive), mesh file and pose
    /// (`tr` in the length unit, `r` in the angle unit, `Trans · Rx · Ry · Rz`).
    fn shape(&self, s: &Spanned<RawShape>, units: &Units) -> Result<PlacedShape, ModelError> {
        let sh = s.get_ref();
        let kind = sh.shape.get_ref().as_str();
        let keys: [(&str, Option<ByteRange<usize>>); 5] = [
            ("size", sh.size.as_ref().map(|x| x.span())),
            ("radius", sh.radius.as_ref().map(|x| x.span())),
            ("height", sh.height.as_ref().map(|x| x.span())),
            ("file", sh.file.as_ref().map(|x| x.span())),
            ("unit", sh.unit.as_ref().map(|x| x.span())),
        ];
        let wanted: &[&str] = match kind {
            "box" => &["size"],
            "sphere" => &["radius"],
            "cylinder" | "capsule" => &["radius", "height"],
            "mesh" => &["file", "unit"],
            other => {
                return Err(self.err(
                    sh.shape.span(),
                    format!(
                        "unknown shape {other:?}: expected box, sphere, cylinder, capsule or mesh"
                    ),
                ))
            }
        };
        for (k, span) in &keys {
            if let (Some(span), false) = (span, wanted.contains(k)) {
                return Err(self.err(
                    span.clone(),
                    format!(
                        "key `{k}` does not belong to a {kind} (it takes {})",
                        wanted.join(", ")
                    ),
                ));
            }
        }
        if let (Some(sc), false) = (&sh.scale, kind == "mesh") {
            return Err(self.err(
                sc.span(),
                format!("key `scale` does not belong to a {kind}"),
            ));
        }
        let positive = |v: &Option<Spanned<Real>>, what: &str, zero_ok: bool| {
            let Some(v) = v else {
                return Err(self.err(
                    sh.shape.span(),
                    format!("a {kind} needs `{what}` (in the file's length unit)"),
                ));
            };
            let x = *v.get_ref();
            if x.is_finite() && (x > 0.0 || (zero_ok && x == 0.0)) {
                Ok(x * units.length)
            } else {
                let need = if zero_ok { "non-negative" } else { "positive" };
                Err(self.err(
                    v.span(),
                    format!("{kind} {what} must be a {need} number, got {x}"),
                ))
            }
        };
        let geometry = match kind {
            "box" => {
                let Some(size) = &sh.size else {
                    return Err(self.err(
                        sh.shape.span(),
                        "a box needs `size = [x, y, z]` (full edge lengths, in the file's length unit)",
                    ));
                };
                if let Some(bad) = size
                    .get_ref()
                    .0
                    .iter()
                    .find(|v| !(v.is_finite() && **v > 0.0))
                {
                    return Err(self.err(
                        size.span(),
                        format!("box size must be three positive numbers, got {bad}"),
                    ));
                }
                Shape::Box {
                    size: Vec3::from(size.get_ref().0) * units.length,
                }
            }
            "sphere" => Shape::Sphere {
                radius: positive(&sh.radius, "radius", false)?,
            },
            "cylinder" => Shape::Cylinder {
                radius: positive(&sh.radius, "radius", false)?,
                height: positive(&sh.height, "height", false)?,
            },
            "capsule" => Shape::Capsule {
                radius: positive(&sh.radius, "radius", false)?,
                height: positive(&sh.height, "height", true)?,
            },
            _ => self.mesh(sh, units)?,
        };
        let (t, r) = self.tr_r(sh.tr.as_ref(), sh.r.as_ref(), units)?;
        let placed = PlacedShape {
            frame_from_shape: row_transform(t, r),
            shape: geometry,
        };
        // The one check of every shape entering the world (sizes, mesh vertices and caps).
        let at = sh
            .file
            .as_ref()
            .map(|f| f.span())
            .unwrap_or_else(|| s.span());
        placed.validate().map_err(|m| self.err(at, m))?;
        Ok(placed)
    }

    /// A mesh shape: the file (relative to the robot file), its length unit and scale.
    fn mesh(&self, sh: &RawShape, units: &Units) -> Result<Shape, ModelError> {
        let Some(file) = &sh.file else {
            return Err(self.err(
                sh.shape.span(),
                "a mesh needs `file = \"name.stl\"` (STL or OBJ, relative to the robot file)",
            ));
        };
        let unit = match &sh.unit {
            None => units.length,
            Some(u) => match u.get_ref().as_str() {
                "m" => 1.0,
                "mm" => 1e-3,
                other => {
                    return Err(self.err(
                        u.span(),
                        format!("unknown mesh unit {other:?}: expected \"m\" or \"mm\""),
                    ))
                }
            },
        };
        let scale = match &sh.scale {
            None => 1.0,
            Some(s) if s.get_ref().is_finite() && *s.get_ref() > 0.0 => *s.get_ref(),
            Some(s) => {
                return Err(self.err(
                    s.span(),
                    format!("mesh scale must be a positive number, got {}", s.get_ref()),
                ))
            }
        };
        let Some(dir) = self.dir else {
            return Err(self.err(
                file.span(),
                format!(
                    "mesh {:?}: a robot given as text has no directory to find its mesh files in; load it from a file",
                    file.get_ref()
                ),
            ));
        };
        let (vertices, triangles) =
            crate::geometry::mesh::load_mesh(dir, file.get_ref(), unit * scale)
                .map_err(|m| self.err(file.span(), m))?;
        Ok(Shape::Mesh {
            vertices,
            triangles,
        })
    }

    fn units(&self, u: &Spanned<RawUnits>) -> Result<Units, ModelError> {
        let u = u.get_ref();
        let length = match u.length.get_ref().as_str() {
            "m" => 1.0,
            "mm" => 1e-3,
            other => {
                return Err(self.err(
                    u.length.span(),
                    format!("unknown length unit {other:?}: expected \"m\" or \"mm\""),
                ))
            }
        };
        let angle = match u.angle.get_ref().as_str() {
            "rad" => 1.0,
            "deg" => std::f64::consts::PI / 180.0,
            other => {
                return Err(self.err(
                    u.angle.span(),
                    format!("unknown angle unit {other:?}: expected \"deg\" or \"rad\""),
                ))
            }
        };
        Ok(Units { length, angle })
    }

    /// A base or tool row: `Trans(tr) · Rx · Ry · Rz(r)`.
    fn row(&self, row: &RawRow, units: &Units, _what: &str) -> Result<Pose, ModelError> {
        let (t, r) = self.tr_r(row.tr.as_ref(), row.r.as_ref(), units)?;
        Ok(row_transform(t, r))
    }

    fn tr_r(
        &self,
        tr: Option<&Spanned<Numbers<3>>>,
        r: Option<&Spanned<Numbers<3>>>,
        units: &Units,
    ) -> Result<(Vec3, Vec3), ModelError> {
        let mut t = Vec3::zeros();
        if let Some(tr) = tr {
            t = Vec3::from(tr.get_ref().0) * units.length;
            self.lengths(tr, t.as_slice(), "a translation")?;
        }
        let mut rot = Vec3::zeros();
        if let Some(r) = r {
            rot = Vec3::from(r.get_ref().0) * units.angle;
        }
        Ok((t, rot))
    }

    fn reject_keys(
        &self,
        j: &RawJoint,
        form: &str,
        keys: &[(&str, Option<ByteRange<usize>>)],
    ) -> Result<(), ModelError> {
        for (k, span) in keys {
            if let Some(span) = span {
                return Err(self.err(
                    span.clone(),
                    format!(
                        "joint {:?}: key `{k}` does not belong in a {form} row",
                        j.name.get_ref()
                    ),
                ));
            }
        }
        Ok(())
    }

    fn table_joint(
        &self,
        j: &RawJoint,
        units: &Units,
    ) -> Result<(Pose, Motion, Real, Pose), ModelError> {
        let s = |v: &Option<Spanned<Real>>| v.as_ref().map(|x| x.span());
        self.reject_keys(
            j,
            "joint_table",
            &[
                ("type", j.kind.as_ref().map(|x| x.span())),
                ("d", s(&j.d)),
                ("a", s(&j.a)),
                ("alpha", s(&j.alpha)),
                ("theta", s(&j.theta)),
            ],
        )?;
        let Some(m) = &j.motion else {
            return Err(self.err(
                j.name.span(),
                format!(
                    "joint {:?}: missing `motion` (one of Rx, Ry, Rz, Tx, Ty, Tz)",
                    j.name.get_ref()
                ),
            ));
        };
        let motion = Motion::parse(m.get_ref()).ok_or_else(|| {
            self.err(
                m.span(),
                format!(
                    "unknown motion {:?}: expected one of Rx, Ry, Rz, Tx, Ty, Tz",
                    m.get_ref()
                ),
            )
        })?;
        let (t, r) = self.tr_r(j.tr.as_ref(), j.r.as_ref(), units)?;
        Ok((Pose::identity(), motion, 0.0, row_transform(t, r)))
    }

    fn dh_joint(
        &self,
        conv: DhConvention,
        j: &RawJoint,
        units: &Units,
    ) -> Result<(Pose, Motion, Real, Pose), ModelError> {
        let form = match conv {
            DhConvention::Standard => "dh",
            DhConvention::Modified => "modified_dh",
        };
        self.reject_keys(
            j,
            form,
            &[
                ("motion", j.motion.as_ref().map(|x| x.span())),
                ("tr", j.tr.as_ref().map(|x| x.span())),
                ("r", j.r.as_ref().map(|x| x.span())),
            ],
        )?;
        let prismatic = match &j.kind {
            None => false,
            Some(k) => match k.get_ref().as_str() {
                "revolute" => false,
                "prismatic" => true,
                other => {
                    return Err(self.err(
                        k.span(),
                        format!(
                            "unknown joint type {other:?}: expected \"revolute\" or \"prismatic\""
                        ),
                    ))
                }
            },
        };
        let get =
            |v: &Option<Spanned<Real>>, scale: Real, what: &str| -> Result<Real, ModelError> {
                match v {
                    None => Ok(0.0),
                    Some(x) => {
                        self.finite(x, &[*x.get_ref()], what)?;
                        let v = *x.get_ref() * scale;
                        if scale == units.length {
                            self.lengths(x, &[v], what)?;
                        }
                        Ok(v)
                    }
                }
            };
        let row = DhRow {
            prismatic,
            d: get(&j.d, units.length, "d")?,
            a: get(&j.a, units.length, "a")?,
            alpha: get(&j.alpha, units.angle, "alpha")?,
            theta: get(&j.theta, units.angle, "theta")?,
        };
        let p = dh::split(conv, &row);
        Ok((p.before, p.motion, p.offset, p.after))
    }
}

/// The directory of a file (`.` for a bare file name): where the files it names are looked up.
pub fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// 1-based line and column (in characters) of a byte offset into a file's text; used by
/// every file format that reports `file:line:column` (robot, scene and points files).
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
[robot]
name = "t"
units = { length = "mm", angle = "deg" }

[[joint]]
name = "j1"
motion = "Rz"
tr = [1000, 0, 0]
limits = [-90, 90]
max_velocity = 180
max_acceleration = 360

[configurations]
home = [45]
"#;

    fn err_of(text: &str) -> (usize, usize, String) {
        match parse_robot(text, "t.toml").unwrap_err() {
            ModelError::At {
                line,
                column,
                message,
                ..
            } => (line, column, message),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn units_convert_to_si() {
        let m = parse_robot(GOOD, "t.toml").unwrap();
        assert_eq!(
            m.joints[0].after.translation.vector,
            Vec3::new(1.0, 0.0, 0.0)
        );
        assert!((m.joints[0].limits.max - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((m.joints[0].max_velocity - std::f64::consts::PI).abs() < 1e-15);
        assert!((m.configuration("home").unwrap()[0] - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
    }

    #[test]
    fn syntax_error_names_line_and_column() {
        let (line, col, msg) =
            err_of("[robot]\nname = \"t\"\nunits = { length = \"mm\", angle = \"deg\" \n");
        assert_eq!(line, 3);
        assert!(col > 1, "{col}");
        assert!(!msg.is_empty());
    }

    #[test]
    fn unknown_motion_points_at_the_value() {
        let (line, col, msg) = err_of(&GOOD.replace("\"Rz\"", "\"Rq\""));
        assert_eq!((line, col), (8, 10));
        assert!(msg.contains("Rx, Ry, Rz"), "{msg}");
    }

    #[test]
    fn missing_unit_is_an_error() {
        let (line, _, msg) = err_of(&GOOD.replace(", angle = \"deg\"", ""));
        assert_eq!(line, 4);
        assert!(msg.contains("angle"), "{msg}");
    }

    #[test]
    fn min_greater_than_max_is_an_error() {
        let (line, col, msg) = err_of(&GOOD.replace("[-90, 90]", "[90, -90]"));
        assert_eq!((line, col), (10, 10));
        assert!(msg.contains("greater than max"), "{msg}");
    }

    #[test]
    fn non_numeric_value_is_an_error() {
        let (line, _, msg) = err_of(&GOOD.replace("max_velocity = 180", "max_velocity = \"fast\""));
        assert_eq!(line, 11);
        assert!(msg.contains("invalid type"), "{msg}");
    }

    #[test]
    fn configuration_outside_limits_is_an_error() {
        let (line, _, msg) = err_of(&GOOD.replace("home = [45]", "home = [120]"));
        assert_eq!(line, 15);
        assert!(msg.contains("outside its limits"), "{msg}");
    }

    #[test]
    fn configurations_keep_file_order() {
        let text = GOOD.replace("home = [45]", "zz = [1]\nhome = [45]\naa = [2]");
        let m = parse_robot(&text, "t.toml").unwrap();
        let names: Vec<&str> = m.configurations.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["zz", "home", "aa"]);
    }

    #[test]
    fn wrong_configuration_length_is_an_error() {
        let (_, _, msg) = err_of(&GOOD.replace("home = [45]", "home = [45, 0]"));
        assert!(msg.contains("expected 1"), "{msg}");
    }

    #[test]
    fn dh_keys_in_a_table_row_are_rejected() {
        let (line, _, msg) = err_of(&GOOD.replace("motion = \"Rz\"", "motion = \"Rz\"\nd = 3"));
        assert_eq!(line, 9);
        assert!(msg.contains("`d`"), "{msg}");
    }

    #[test]
    fn unknown_key_is_an_error() {
        let (line, _, msg) = err_of(&GOOD.replace("motion = \"Rz\"", "motoin = \"Rz\""));
        assert_eq!(line, 8);
        assert!(msg.contains("motoin"), "{msg}");
    }
}
