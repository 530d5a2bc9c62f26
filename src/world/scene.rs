//! The scene file (TOML): named frames and objects with explicit units.
//!
//! ```toml
//! units = { length = "mm", angle = "deg" }   # required: "mm" | "m", "deg" | "rad"
//!
//! [[frame]]                 # optional named frames; parent "world" unless given
//! name = "table"
//! tr = [600, 0, 0]          # translation, then rotations Rx·Ry·Rz (as in robot files)
//! r = [0, 0, 90]
//!
//! [[object]]
//! name = "top"
//! frame = "table"           # the frame tr/r are given in (default "world")
//! shape = "box"             # box | sphere | cylinder | capsule | mesh
//! size = [800, 600, 40]     # box: full edge lengths
//! tr = [0, 0, -20]
//!
//! [[object]]
//! name = "post"
//! shape = "cylinder"        # cylinder / capsule along the object's z axis
//! radius = 40
//! height = 500              # capsule: distance between the hemisphere centres
//!
//! [[object]]
//! name = "part"
//! shape = "mesh"
//! file = "part.stl"         # STL (binary or ASCII) or OBJ, next to the scene file,
//!                           # coordinates in the scene's length unit
//! ```

use super::{Object, World, WorldError};
use crate::geometry::{check_pose, mesh, Shape};
use crate::math::{Pose, Real, Vec3};
use crate::model::Numbers;
use serde::Deserialize;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    units: Spanned<RawUnits>,
    #[serde(default)]
    frame: Vec<Spanned<RawFrame>>,
    #[serde(default)]
    object: Vec<Spanned<RawObject>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawUnits {
    length: Spanned<String>,
    angle: Spanned<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFrame {
    name: Spanned<String>,
    parent: Option<Spanned<String>>,
    tr: Option<Spanned<Numbers<3>>>,
    r: Option<Spanned<Numbers<3>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawObject {
    name: Spanned<String>,
    frame: Option<Spanned<String>>,
    shape: Spanned<String>,
    size: Option<Spanned<Numbers<3>>>,
    radius: Option<Spanned<Real>>,
    height: Option<Spanned<Real>>,
    file: Option<Spanned<String>>,
    tr: Option<Spanned<Numbers<3>>>,
    r: Option<Spanned<Numbers<3>>>,
}

/// `tr` or `r` as numbers (zeros when absent).
fn triple(v: &Option<Spanned<Numbers<3>>>) -> [Real; 3] {
    v.as_ref().map(|x| x.get_ref().0).unwrap_or([0.0; 3])
}

/// Reads a scene file; mesh files are looked up next to it.
pub fn load_scene(path: &Path) -> Result<World, WorldError> {
    let text = crate::files::read_text(path).map_err(|e| WorldError::Io {
        path: path.display().to_string(),
        what: "scene file",
        message: e.to_string(),
    })?;
    parse_scene(
        &text,
        &path.display().to_string(),
        Some(crate::model::parent_dir(path)),
    )
}

/// Parses a scene file's text; `origin` names it in errors, `dir` resolves mesh files.
pub fn parse_scene(text: &str, origin: &str, dir: Option<&Path>) -> Result<World, WorldError> {
    let err = |span: Range<usize>, message: String| {
        let (line, column) = crate::model::line_column(text, span.start);
        WorldError::At {
            path: origin.to_string(),
            line,
            column,
            message,
        }
    };
    let raw: RawScene = toml::from_str(text)
        .map_err(|e| err(e.span().unwrap_or(0..0), e.message().trim_end().to_string()))?;
    build_scene(text, origin, dir, &raw.units, &raw.frame, &raw.object).map(|s| s.world)
}

/// A scene as built from its file: the world, the named frames and the units' factors.
pub(crate) struct BuiltScene {
    pub world: World,
    pub frames: Vec<(String, Pose)>,
    /// Metres per length unit, radians per angle unit.
    pub length: Real,
    pub angle: Real,
}

/// Builds the frames and objects of a scene (or of a cell file, which contains one).
pub(crate) fn build_scene(
    text: &str,
    origin: &str,
    dir: Option<&Path>,
    units: &Spanned<RawUnits>,
    frame: &[Spanned<RawFrame>],
    object: &[Spanned<RawObject>],
) -> Result<BuiltScene, WorldError> {
    let err = |span: Range<usize>, message: String| {
        let (line, column) = crate::model::line_column(text, span.start);
        WorldError::At {
            path: origin.to_string(),
            line,
            column,
            message,
        }
    };
    let u = units.get_ref();
    let length = match u.length.get_ref().as_str() {
        "mm" => 0.001,
        "m" => 1.0,
        other => {
            return Err(err(
                u.length.span(),
                format!("unknown length unit {other:?}: expected \"mm\" or \"m\""),
            ))
        }
    };
    let angle = match u.angle.get_ref().as_str() {
        "deg" => std::f64::consts::PI / 180.0,
        "rad" => 1.0,
        other => {
            return Err(err(
                u.angle.span(),
                format!("unknown angle unit {other:?}: expected \"deg\" or \"rad\""),
            ))
        }
    };
    let pose = |tr: &[Real; 3], r: &[Real; 3]| {
        crate::model::row_transform(
            Vec3::new(tr[0], tr[1], tr[2]) * length,
            Vec3::new(r[0], r[1], r[2]) * angle,
        )
    };
    let mut frames: Vec<(String, Pose)> = vec![("world".to_string(), Pose::identity())];
    let find = |frames: &[(String, Pose)], name: &Spanned<String>| {
        frames
            .iter()
            .find(|(n, _)| n == name.get_ref())
            .map(|(_, p)| *p)
            .ok_or_else(|| {
                err(
                    name.span(),
                    format!(
                        "unknown frame {:?}: expected one defined above ({})",
                        name.get_ref(),
                        frames
                            .iter()
                            .map(|(n, _)| n.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })
    };
    for f in frame {
        let f = f.get_ref();
        if frames.iter().any(|(n, _)| n == f.name.get_ref()) {
            return Err(err(
                f.name.span(),
                format!("duplicate frame name {:?}", f.name.get_ref()),
            ));
        }
        let parent = match &f.parent {
            Some(p) => find(&frames, p)?,
            None => Pose::identity(),
        };
        let world_from_frame = parent * pose(&triple(&f.tr), &triple(&f.r));
        check_pose(&world_from_frame, &format!("frame {:?}", f.name.get_ref()))
            .map_err(|m| err(f.tr.as_ref().map(|t| t.span()).unwrap_or(f.name.span()), m))?;
        frames.push((f.name.get_ref().clone(), world_from_frame));
    }
    let mut world = World::new();
    for so in object {
        let o = so.get_ref();
        let (frame_name, world_from_frame) = match &o.frame {
            Some(f) => (f.get_ref().clone(), find(&frames, f)?),
            None => ("world".to_string(), Pose::identity()),
        };
        let name = o.name.get_ref();
        let kind = o.shape.get_ref().as_str();
        let wanted: &[&str] = match kind {
            "box" => &["size"],
            "sphere" => &["radius"],
            "cylinder" | "capsule" => &["radius", "height"],
            "mesh" => &["file"],
            other => {
                return Err(err(
                    o.shape.span(),
                    format!(
                        "unknown shape {other:?}: expected box, sphere, cylinder, capsule or mesh"
                    ),
                ))
            }
        };
        // A key of another shape (`size` on a sphere) is a mistake, not something to ignore.
        for (key, span) in [
            ("size", o.size.as_ref().map(|v| v.span())),
            ("radius", o.radius.as_ref().map(|v| v.span())),
            ("height", o.height.as_ref().map(|v| v.span())),
            ("file", o.file.as_ref().map(|v| v.span())),
        ] {
            if let (Some(span), false) = (span, wanted.contains(&key)) {
                return Err(err(
                    span,
                    format!(
                        "object {name:?}: key `{key}` does not belong to a {kind} (it takes {})",
                        wanted.join(", ")
                    ),
                ));
            }
        }
        let need = |v: &Option<Spanned<Real>>, what: &str| -> Result<Real, WorldError> {
            match v {
                Some(x) => Ok(*x.get_ref() * length),
                None => Err(err(
                    so.span(),
                    format!("object {name:?}: a {kind} needs `{what}`"),
                )),
            }
        };
        // Where a bad number is reported: the value itself where there is one.
        let at = o
            .size
            .as_ref()
            .map(|v| v.span())
            .or(o.radius.as_ref().map(|v| v.span()))
            .or(o.file.as_ref().map(|v| v.span()))
            .unwrap_or(o.shape.span());
        let shape = match kind {
            "box" => match &o.size {
                Some(s) => Shape::Box {
                    size: Vec3::from(s.get_ref().0) * length,
                },
                None => {
                    return Err(err(
                        so.span(),
                        format!("object {name:?}: a box needs `size = [x, y, z]`"),
                    ))
                }
            },
            "sphere" => Shape::Sphere {
                radius: need(&o.radius, "radius")?,
            },
            "cylinder" => Shape::Cylinder {
                radius: need(&o.radius, "radius")?,
                height: need(&o.height, "height")?,
            },
            "capsule" => Shape::Capsule {
                radius: need(&o.radius, "radius")?,
                height: need(&o.height, "height")?,
            },
            _ => {
                let Some(file) = &o.file else {
                    return Err(err(
                        so.span(),
                        format!("object {name:?}: a mesh needs `file`"),
                    ));
                };
                let Some(dir) = dir else {
                    return Err(err(
                        file.span(),
                        format!("object {name:?}: a scene given as text has no directory to find mesh {:?} in; load it from a file", file.get_ref()),
                    ));
                };
                let (vertices, triangles) = mesh::load_mesh(dir, file.get_ref(), length)
                    .map_err(|m| err(file.span(), format!("object {name:?}: {m}")))?;
                Shape::Mesh {
                    vertices,
                    triangles,
                }
            }
        };
        shape
            .validate()
            .map_err(|m| err(at, format!("object {name:?}: {m}")))?;
        let world_from_object = world_from_frame * pose(&triple(&o.tr), &triple(&o.r));
        check_pose(&world_from_object, &format!("object {name:?}: position"))
            .map_err(|m| err(o.tr.as_ref().map(|t| t.span()).unwrap_or(o.name.span()), m))?;
        let object = Object {
            name: o.name.get_ref().clone(),
            shape,
            frame: frame_name,
            world_from_object,
        };
        world
            .add(object)
            .map_err(|e| err(o.name.span(), e.to_string()))?;
    }
    Ok(BuiltScene {
        world,
        frames,
        length,
        angle,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_compose_and_units_convert() {
        let w = parse_scene(
            "units = { length = \"mm\", angle = \"deg\" }\n[[frame]]\nname = \"t\"\ntr = [1000, 0, 0]\nr = [0, 0, 90]\n[[object]]\nname = \"b\"\nframe = \"t\"\nshape = \"box\"\nsize = [10, 20, 30]\ntr = [100, 0, 0]\n",
            "s",
            None,
        )
        .unwrap();
        let p = w.object("b").unwrap().world_from_object.translation.vector;
        assert!((p - Vec3::new(1.0, 0.1, 0.0)).norm() < 1e-12, "{p}");
    }

    #[test]
    fn errors_carry_line_and_column() {
        let e = parse_scene("units = { length = \"mm\", angle = \"deg\" }\n[[object]]\nname = \"b\"\nshape = \"cone\"\n", "s.toml", None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.toml:4:9: unknown shape \"cone\": expected box, sphere, cylinder, capsule or mesh"
        );
    }
}
