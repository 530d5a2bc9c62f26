//! The cell file (TOML): a scene file (units, frames, objects) plus robots, signals,
//! devices and shared zones. Lengths and angles in the file's `units`; times in seconds,
//! speeds in length units per second. Errors name file:line:column.
//!
//! ```toml
//! units = { length = "mm", angle = "deg" }
//!
//! [[frame]]                  # as in a scene file; [[object]] too
//! name = "left_base"
//! tr = [0, -500, 0]
//!
//! [[robot]]
//! name = "left"
//! model = "ur5"              # a robot file: robots/ur5.toml (or the --robot directory)
//! frame = "left_base"        # its base in the world (or tr / r)
//! tool = { tr = [0, 0, 150] }  # flange → TCP (default: the robot file's tool)
//! joints = [0, -90, 90, -90, -90, 0]   # start joints (angle unit), optional
//! program = "left.rhai"      # optional: its task's program, next to the cell file
//!
//! [[signal]]
//! name = "part_ready"
//! kind = "do"                # di | do | ai | ao
//! owner = "left"             # cell (default): any task writes an output; a robot: only its task
//! initial = 0                # 0/1 or true/false for digital, a number for analog
//! port = 3                   # the controller I/O number, for export
//!
//! [[gripper]]
//! name = "g"                 # signals g_close (do), g_closed, g_holding (di) unless named
//! robot = "left"
//! close_time = 0.2           # s (open_time likewise)
//! jaws = [40, 30, 40]        # the box between the jaws, full edge lengths
//! jaw_tr = [0, 0, 0]         # its centre in the TCP frame
//! empty = "error"            # or "ok": closing on nothing only leaves g_holding off
//!
//! [[conveyor]]
//! name = "belt"
//! tr = [600, -800, 700]      # start of the belt surface's centre line; x runs along it
//! r = [0, 0, 90]
//! length = 1600
//! width = 300
//! speed = 200                # length unit per second
//! run = "belt_on"            # optional digital output that runs it
//! barrier = { signal = "part_at_end", at = 1500, height = 20 }
//!
//! [[sensor]]
//! name = "height"
//! signal = "height_mm"       # analog input (distance, m); with `threshold` a digital one
//! robot = "left"             # mounted on its flange (else in the world: tr / r, or frame)
//! tr = [0, 50, 0]
//! range = 500
//!
//! [[part_source]]
//! name = "feeder"
//! request = "new_part"       # digital output: a rising edge asks for a part
//! shape = "box"              # as an object: size / radius / height
//! size = [50, 50, 50]
//! tr = [600, -800, 725]      # where parts appear (on the conveyor above, they are carried)
//!
//! [[zone]]
//! name = "middle"            # a mutex for enter_zone / leave_zone
//! size = [400, 400, 1000]    # optional box (with tr / r): a TCP inside without holding it stops
//! tr = [600, 0, 500]
//! ```

use super::devices::GripState;
use super::{Conveyor, Gripper, LightBarrier, Mount, PartSource, Sensor, Signal, SignalKind};
use crate::geometry::Shape;
use crate::math::{Pose, Real, Vec3};
use crate::world::{build_scene, RawFrame, RawObject, RawUnits, World, WorldError};
use serde::Deserialize;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCell {
    units: Spanned<RawUnits>,
    #[serde(default)]
    frame: Vec<Spanned<RawFrame>>,
    #[serde(default)]
    object: Vec<Spanned<RawObject>>,
    #[serde(default)]
    robot: Vec<Spanned<RawRobot>>,
    #[serde(default)]
    signal: Vec<Spanned<RawSignal>>,
    #[serde(default)]
    gripper: Vec<Spanned<RawGripper>>,
    #[serde(default)]
    conveyor: Vec<Spanned<RawConveyor>>,
    #[serde(default)]
    sensor: Vec<Spanned<RawSensor>>,
    #[serde(default)]
    part_source: Vec<Spanned<RawSource>>,
    #[serde(default)]
    zone: Vec<Spanned<RawZone>>,
}

#[derive(Deserialize, Default, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct RawPlace {
    #[serde(default)]
    tr: [Real; 3],
    #[serde(default)]
    r: [Real; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    name: Spanned<String>,
    model: Spanned<String>,
    frame: Option<Spanned<String>>,
    #[serde(default)]
    tr: [Real; 3],
    #[serde(default)]
    r: [Real; 3],
    tool: Option<RawPlace>,
    joints: Option<Spanned<Vec<Real>>>,
    program: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSignal {
    name: Spanned<String>,
    kind: Spanned<String>,
    owner: Option<Spanned<String>>,
    initial: Option<Spanned<toml::Value>>,
    port: Option<u32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGripper {
    name: Spanned<String>,
    robot: Spanned<String>,
    close: Option<String>,
    closed: Option<String>,
    holding: Option<String>,
    close_time: Option<Spanned<Real>>,
    open_time: Option<Spanned<Real>>,
    jaws: Option<Spanned<[Real; 3]>>,
    #[serde(default)]
    jaw_tr: [Real; 3],
    #[serde(default)]
    jaw_r: [Real; 3],
    empty: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBarrier {
    signal: String,
    at: Spanned<Real>,
    #[serde(default)]
    height: Real,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConveyor {
    name: Spanned<String>,
    frame: Option<Spanned<String>>,
    #[serde(default)]
    tr: [Real; 3],
    #[serde(default)]
    r: [Real; 3],
    length: Spanned<Real>,
    width: Spanned<Real>,
    speed: Spanned<Real>,
    reach: Option<Spanned<Real>>,
    run: Option<String>,
    barrier: Option<RawBarrier>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSensor {
    name: Spanned<String>,
    signal: String,
    robot: Option<Spanned<String>>,
    frame: Option<Spanned<String>>,
    #[serde(default)]
    tr: [Real; 3],
    #[serde(default)]
    r: [Real; 3],
    range: Spanned<Real>,
    threshold: Option<Spanned<Real>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSource {
    name: Spanned<String>,
    request: String,
    prefix: Option<String>,
    shape: Spanned<String>,
    size: Option<[Real; 3]>,
    radius: Option<Real>,
    height: Option<Real>,
    frame: Option<Spanned<String>>,
    #[serde(default)]
    tr: [Real; 3],
    #[serde(default)]
    r: [Real; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawZone {
    name: Spanned<String>,
    size: Option<Spanned<[Real; 3]>>,
    frame: Option<Spanned<String>>,
    #[serde(default)]
    tr: [Real; 3],
    #[serde(default)]
    r: [Real; 3],
}

/// A robot as the cell file describes it; the script layer loads its model.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpec {
    pub name: String,
    /// The robot file as written (a name in the robots directory or a path).
    pub model: String,
    /// World → robot base.
    pub base: Pose,
    /// Flange → TCP, if the file sets one.
    pub tool: Option<Pose>,
    /// Start joints (rad / m), if given.
    pub joints: Option<Vec<Real>>,
    /// Its program file (next to the cell file).
    pub program: Option<PathBuf>,
    /// Where the entry is (line), for errors about it.
    pub line: usize,
}

/// Everything a cell file declares, in SI units.
pub struct CellFile {
    pub world: World,
    pub robots: Vec<RobotSpec>,
    pub signals: Vec<Signal>,
    pub grippers: Vec<Gripper>,
    pub conveyors: Vec<Conveyor>,
    pub sensors: Vec<Sensor>,
    pub sources: Vec<PartSource>,
    pub zones: Vec<(String, Option<(Pose, Vec3)>)>,
}

/// Reads a cell file; mesh and program files are looked up next to it.
pub fn load_cell(path: &Path) -> Result<CellFile, WorldError> {
    let text = std::fs::read_to_string(path).map_err(|e| WorldError::Io {
        path: path.display().to_string(),
        what: "cell file",
        message: e.to_string(),
    })?;
    parse_cell(&text, &path.display().to_string(), path.parent())
}

/// Parses a cell file's text; `origin` names it in errors, `dir` resolves files.
pub fn parse_cell(text: &str, origin: &str, dir: Option<&Path>) -> Result<CellFile, WorldError> {
    let err = |span: Range<usize>, message: String| {
        let (line, column) = crate::model::line_column(text, span.start);
        WorldError::At {
            path: origin.to_string(),
            line,
            column,
            message,
        }
    };
    let raw: RawCell = toml::from_str(text)
        .map_err(|e| err(e.span().unwrap_or(0..0), e.message().trim_end().to_string()))?;
    let scene = build_scene(text, origin, dir, &raw.units, &raw.frame, &raw.object)?;
    let (length, angle) = (scene.length, scene.angle);
    let pose = |tr: &[Real; 3], r: &[Real; 3]| {
        crate::model::row_transform(
            Vec3::new(tr[0], tr[1], tr[2]) * length,
            Vec3::new(r[0], r[1], r[2]) * angle,
        )
    };
    let frame = |f: &Option<Spanned<String>>| -> Result<Pose, WorldError> {
        match f {
            None => Ok(Pose::identity()),
            Some(name) => scene
                .frames
                .iter()
                .find(|(n, _)| n == name.get_ref())
                .map(|(_, p)| *p)
                .ok_or_else(|| {
                    err(
                        name.span(),
                        format!(
                            "unknown frame {:?}: expected one of the [[frame]] entries ({})",
                            name.get_ref(),
                            scene
                                .frames
                                .iter()
                                .map(|(n, _)| n.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    )
                }),
        }
    };
    let positive = |v: &Spanned<Real>, what: &str, scale: Real| -> Result<Real, WorldError> {
        let x = *v.get_ref();
        if x.is_finite() && x > 0.0 {
            Ok(x * scale)
        } else {
            Err(err(
                v.span(),
                format!("{what} must be a positive number, got {x}"),
            ))
        }
    };
    let line_of = |span: Range<usize>| crate::model::line_column(text, span.start).0;

    let mut robots = Vec::new();
    for sr in &raw.robot {
        let r = sr.get_ref();
        if robots
            .iter()
            .any(|o: &RobotSpec| &o.name == r.name.get_ref())
        {
            return Err(err(
                r.name.span(),
                format!("duplicate robot name {:?}", r.name.get_ref()),
            ));
        }
        let base = frame(&r.frame)? * pose(&r.tr, &r.r);
        let joints = r.joints.as_ref().map(|j| {
            // Joint values in the file's angle unit (prismatic joints: its length unit is not
            // distinguished here; the robots shipped are revolute).
            j.get_ref().iter().map(|v| v * angle).collect()
        });
        robots.push(RobotSpec {
            name: r.name.get_ref().clone(),
            model: r.model.get_ref().clone(),
            base,
            tool: r.tool.map(|t| pose(&t.tr, &t.r)),
            joints,
            program: r
                .program
                .as_ref()
                .map(|p| dir.unwrap_or(Path::new(".")).join(p.get_ref())),
            line: line_of(sr.span()),
        });
    }
    let robot_known = |name: &Spanned<String>| -> Result<String, WorldError> {
        if robots.iter().any(|r| &r.name == name.get_ref()) {
            Ok(name.get_ref().clone())
        } else {
            Err(err(
                name.span(),
                format!(
                    "no robot named {:?} in this cell file (robots: {})",
                    name.get_ref(),
                    robots
                        .iter()
                        .map(|r| r.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ))
        }
    };

    let mut signals = Vec::new();
    for ss in &raw.signal {
        let s = ss.get_ref();
        let kind = SignalKind::parse(s.kind.get_ref()).ok_or_else(|| {
            err(
                s.kind.span(),
                format!(
                    "unknown signal kind {:?}: expected di, do, ai or ao",
                    s.kind.get_ref()
                ),
            )
        })?;
        let owner = match &s.owner {
            Some(o) if o.get_ref() != "cell" => robot_known(o)?,
            _ => "cell".to_string(),
        };
        let value = match &s.initial {
            None => 0.0,
            Some(v) => match v.get_ref() {
                toml::Value::Boolean(b) if kind.is_digital() => *b as u8 as Real,
                toml::Value::Integer(i) if !kind.is_digital() || *i == 0 || *i == 1 => *i as Real,
                toml::Value::Float(f) if !kind.is_digital() => *f,
                other => {
                    return Err(err(
                        v.span(),
                        format!(
                            "initial value {other} does not fit a {} ({})",
                            kind.name(),
                            if kind.is_digital() {
                                "true, false, 0 or 1"
                            } else {
                                "a number"
                            }
                        ),
                    ))
                }
            },
        };
        if signals.iter().any(|o: &Signal| &o.name == s.name.get_ref()) {
            return Err(err(
                s.name.span(),
                format!("duplicate signal name {:?}", s.name.get_ref()),
            ));
        }
        signals.push(Signal {
            name: s.name.get_ref().clone(),
            kind,
            owner,
            value,
            port: s.port,
        });
    }

    let mut grippers = Vec::new();
    for sg in &raw.gripper {
        let g = sg.get_ref();
        let robot = robot_known(&g.robot)?;
        let name = g.name.get_ref().clone();
        let mut d = Gripper::new(&name, &robot);
        if let Some(s) = &g.close {
            d.close = s.clone();
        }
        if let Some(s) = &g.closed {
            d.closed = s.clone();
        }
        if let Some(s) = &g.holding {
            d.holding = s.clone();
        }
        if let Some(t) = &g.close_time {
            d.close_time = positive(t, "close_time (s)", 1.0)?;
        }
        if let Some(t) = &g.open_time {
            d.open_time = positive(t, "open_time (s)", 1.0)?;
        }
        if let Some(j) = &g.jaws {
            let s = j.get_ref();
            if s.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(err(j.span(), "jaws: three positive edge lengths".into()));
            }
            d.jaw_size = Vec3::new(s[0], s[1], s[2]) * length;
        }
        d.jaw_pose = pose(&g.jaw_tr, &g.jaw_r);
        if let Some(e) = &g.empty {
            d.empty_is_error = match e.get_ref().as_str() {
                "error" => true,
                "ok" => false,
                other => {
                    return Err(err(
                        e.span(),
                        format!("empty = {other:?}: expected \"error\" or \"ok\""),
                    ))
                }
            };
        }
        d.state = GripState::Open;
        grippers.push(d);
    }

    let mut conveyors = Vec::new();
    for sc in &raw.conveyor {
        let c = sc.get_ref();
        let len = positive(&c.length, "length", length)?;
        let speed = *c.speed.get_ref();
        if !(speed.is_finite() && speed >= 0.0) {
            return Err(err(
                c.speed.span(),
                format!("speed must be a non-negative number, got {speed}"),
            ));
        }
        let barrier = match &c.barrier {
            None => None,
            Some(b) => {
                let at = *b.at.get_ref() * length;
                if !(0.0..=len).contains(&at) {
                    return Err(err(
                        b.at.span(),
                        format!(
                            "the light barrier at {} lies off the belt (0 to {})",
                            b.at.get_ref(),
                            c.length.get_ref()
                        ),
                    ));
                }
                Some(LightBarrier {
                    signal: b.signal.clone(),
                    at,
                    height: b.height * length,
                })
            }
        };
        conveyors.push(Conveyor {
            name: c.name.get_ref().clone(),
            start: frame(&c.frame)? * pose(&c.tr, &c.r),
            length: len,
            width: positive(&c.width, "width", length)?,
            speed: speed * length,
            reach: match &c.reach {
                Some(r) => positive(r, "reach", length)?,
                None => 0.5,
            },
            run: c.run.clone(),
            barrier,
        });
    }

    let mut sensors = Vec::new();
    for ss in &raw.sensor {
        let s = ss.get_ref();
        let mount = match &s.robot {
            Some(r) => Mount::Robot(robot_known(r)?),
            None => Mount::World,
        };
        sensors.push(Sensor {
            name: s.name.get_ref().clone(),
            signal: s.signal.clone(),
            mount,
            pose: frame(&s.frame)? * pose(&s.tr, &s.r),
            range: positive(&s.range, "range", length)?,
            threshold: s
                .threshold
                .as_ref()
                .map(|t| positive(t, "threshold", length))
                .transpose()?,
        });
    }

    let mut sources = Vec::new();
    for ss in &raw.part_source {
        let s = ss.get_ref();
        let need = |v: Option<Real>, what: &str| {
            v.map(|x| x * length).ok_or_else(|| {
                err(
                    s.shape.span(),
                    format!("a {} part needs `{what}`", s.shape.get_ref()),
                )
            })
        };
        let shape = match s.shape.get_ref().as_str() {
            "box" => Shape::Box {
                size: s
                    .size
                    .map(|v| Vec3::new(v[0], v[1], v[2]) * length)
                    .ok_or_else(|| err(s.shape.span(), "a box part needs `size`".into()))?,
            },
            "sphere" => Shape::Sphere {
                radius: need(s.radius, "radius")?,
            },
            "cylinder" => Shape::Cylinder {
                radius: need(s.radius, "radius")?,
                height: need(s.height, "height")?,
            },
            other => {
                return Err(err(
                    s.shape.span(),
                    format!("part shape {other:?}: expected box, sphere or cylinder"),
                ))
            }
        };
        let mut p = PartSource::new(
            s.name.get_ref(),
            &s.request,
            shape,
            frame(&s.frame)? * pose(&s.tr, &s.r),
        );
        if let Some(prefix) = &s.prefix {
            p.prefix = prefix.clone();
        }
        sources.push(p);
    }

    let mut zones = Vec::new();
    for sz in &raw.zone {
        let z = sz.get_ref();
        let region = match &z.size {
            None => None,
            Some(s) => {
                let v = s.get_ref();
                if v.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
                    return Err(err(
                        s.span(),
                        "zone size: three positive edge lengths".into(),
                    ));
                }
                Some((
                    frame(&z.frame)? * pose(&z.tr, &z.r),
                    Vec3::new(v[0], v[1], v[2]) * length,
                ))
            }
        };
        zones.push((z.name.get_ref().clone(), region));
    }

    Ok(CellFile {
        world: scene.world,
        robots,
        signals,
        grippers,
        conveyors,
        sensors,
        sources,
        zones,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cell_file_converts_units_and_names_its_errors() {
        let text = r#"units = { length = "mm", angle = "deg" }
[[robot]]
name = "left"
model = "ur5"
tr = [0, -500, 0]
[[signal]]
name = "go"
kind = "do"
initial = true
[[conveyor]]
name = "belt"
tr = [1000, 0, 700]
length = 1600
width = 300
speed = 200
barrier = { signal = "end", at = 1500, height = 20 }
"#;
        let c = parse_cell(text, "c.toml", None).unwrap();
        assert_eq!(c.robots[0].base.translation.y, -0.5);
        assert_eq!(c.signals[0].value, 1.0);
        assert!((c.conveyors[0].speed - 0.2).abs() < 1e-15);
        assert!((c.conveyors[0].barrier.as_ref().unwrap().at - 1.5).abs() < 1e-15);
        let bad = text.replace("kind = \"do\"", "kind = \"dx\"");
        let e = parse_cell(&bad, "c.toml", None).err().unwrap().to_string();
        assert_eq!(
            e,
            "c.toml:8:8: unknown signal kind \"dx\": expected di, do, ai or ao"
        );
    }
}
