//! Taught points: what `teach("P1")` stores, and the human-readable points file (TOML) next
//! to a program.
//!
//! A taught point keeps the joints (authoritative), the TCP pose in the active base frame,
//! the configuration label, the tool and base frames active when it was taught, and optional
//! speed, zone and free-form process parameters. The file states its units; joints are
//! written in degrees (millimetres for prismatic joints), positions in millimetres:
//!
//! ```toml
//! robot = "ur5"
//! dof = 6
//! units = { length = "mm", angle = "deg" }
//!
//! [[point]]
//! name = "P1"
//! joints = [0.0, -90.0, 90.0, -90.0, -90.0, 0.0]
//! xyz = [-486.5, -109.15, 432.1]     # TCP in the base frame (checked against the joints)
//! ypr = [180.0, 0.0, 180.0]
//! config = "front up noflip"
//! tool = { xyz = [0, 0, 0], ypr = [0, 0, 0] }
//! base = { xyz = [0, 0, 0], ypr = [0, 0, 0] }
//! speed = 0.25                        # optional, m/s
//! zone = 10.0                         # optional, mm
//! params = { gripper = "open" }       # optional, free-form
//! ```

use crate::math::{pose_from_parts, rotation_from_ypr, ypr_from_rotation, Pose, Real, Vec3};
use crate::model::{Numbers, RobotModel};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use toml::Spanned;

/// One taught point.
#[derive(Debug, Clone, PartialEq)]
pub struct TaughtPoint {
    pub name: String,
    /// Joint values (rad / m): what a PTP to the point reproduces exactly.
    pub joints: Vec<Real>,
    /// TCP pose in the base frame active when taught (`base_from_tcp`).
    pub pose: Pose,
    /// Configuration label (`front up noflip`), empty when the robot has no closed form.
    pub config: String,
    /// Tool (flange → TCP) active when taught.
    pub tool: Pose,
    /// Base frame (world → base) active when taught.
    pub base: Pose,
    /// Optional speed (m/s for LIN moves).
    pub speed: Option<Real>,
    /// Optional zone radius (m).
    pub zone: Option<Real>,
    /// Free-form process parameters.
    pub params: BTreeMap<String, toml::Value>,
}

/// A points file that cannot be read, parsed or does not fit the robot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PointsError {
    #[error("{path}: cannot {action} points file: {message}")]
    Io {
        path: String,
        action: &'static str,
        message: String,
    },
    #[error("{path}:{line}:{column}: {message}")]
    At {
        path: String,
        line: usize,
        column: usize,
        message: String,
    },
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FilePoints {
    robot: Spanned<String>,
    dof: Spanned<usize>,
    units: Spanned<FileUnits>,
    #[serde(default)]
    point: Vec<Spanned<FilePoint>>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileUnits {
    length: String,
    angle: String,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileFrame {
    xyz: Numbers<3>,
    ypr: Numbers<3>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FilePoint {
    name: Spanned<String>,
    joints: Spanned<Vec<Real>>,
    xyz: Spanned<Numbers<3>>,
    ypr: Numbers<3>,
    #[serde(default = "no_label")]
    config: Spanned<String>,
    tool: FileFrame,
    base: FileFrame,
    #[serde(skip_serializing_if = "Option::is_none")]
    speed: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    zone: Option<Real>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    params: BTreeMap<String, toml::Value>,
}

const MM: Real = 1e-3;

fn no_label() -> Spanned<String> {
    Spanned::new(0..0, String::new())
}

/// Rounds for a readable file: 1e-9 of the unit (degrees or millimetres) is far below any
/// tolerance that matters (1e-9° = 1.7e-11 rad) and hides binary noise such as 29.999999999999996.
fn tidy(v: Real) -> Real {
    let r = (v * 1e9).round() / 1e9;
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

fn frame_to_file(p: &Pose) -> FileFrame {
    let t = p.translation.vector / MM;
    let [a, b, c] = ypr_from_rotation(&p.rotation).map(|x| tidy(x.to_degrees()));
    FileFrame {
        xyz: Numbers([tidy(t.x), tidy(t.y), tidy(t.z)]),
        ypr: Numbers([a, b, c]),
    }
}

fn frame_from_file(f: &FileFrame) -> Pose {
    let [a, b, c] = f.ypr.0.map(Real::to_radians);
    pose_from_parts(rotation_from_ypr(a, b, c), Vec3::from(f.xyz.0) * MM)
}

/// Writes `points` for `model` as TOML text.
pub fn points_to_toml(model: &RobotModel, points: &[TaughtPoint]) -> String {
    let point = points
        .iter()
        .map(|p| {
            let joints = p
                .joints
                .iter()
                .zip(&model.joints)
                .map(|(v, j)| {
                    if j.motion.is_revolute() {
                        tidy(v.to_degrees())
                    } else {
                        tidy(v / MM)
                    }
                })
                .collect();
            let pose = frame_to_file(&p.pose);
            Spanned::new(
                0..0,
                FilePoint {
                    name: Spanned::new(0..0, p.name.clone()),
                    joints: Spanned::new(0..0, joints),
                    xyz: Spanned::new(0..0, pose.xyz),
                    ypr: pose.ypr,
                    config: Spanned::new(0..0, p.config.clone()),
                    tool: frame_to_file(&p.tool),
                    base: frame_to_file(&p.base),
                    speed: p.speed,
                    zone: p.zone.map(|z| z / MM),
                    params: p.params.clone(),
                },
            )
        })
        .collect();
    let file = FilePoints {
        robot: Spanned::new(0..0, model.name.clone()),
        dof: Spanned::new(0..0, model.dof()),
        units: Spanned::new(
            0..0,
            FileUnits {
                length: "mm".into(),
                angle: "deg".into(),
            },
        ),
        point,
    };
    let body = toml::to_string(&file).unwrap_or_default();
    format!(
        "# robosim taught points for robot {}: joints in degrees (mm for prismatic joints),\n# TCP xyz in mm and yaw-pitch-roll Rz·Ry·Rx in degrees, in the base frame active when taught.\n# The joints are authoritative; xyz/ypr are checked against them on load.\n\n{body}",
        model.name
    )
}

/// Computes `base_from_tcp` from joints, tool and base (`None` when it cannot).
pub type PointFk<'a> = dyn Fn(&[Real], &Pose, &Pose) -> Option<Pose> + 'a;

/// The configuration label of joints (empty for robots without a closed form).
pub type PointLabel<'a> = dyn Fn(&[Real]) -> String + 'a;

/// Reads a points file's text for `model`; `origin` names it in errors. `fk` computes the
/// TCP in the base frame from joints, tool and base, to check the stored pose; `label` the
/// configuration label of the joints, to check the stored one.
pub fn points_from_toml(
    text: &str,
    origin: &str,
    model: &RobotModel,
    fk: &PointFk<'_>,
    label: &PointLabel<'_>,
) -> Result<Vec<TaughtPoint>, PointsError> {
    let err = |span: std::ops::Range<usize>, message: String| {
        let (line, column) = crate::model::line_column(text, span.start);
        PointsError::At {
            path: origin.to_string(),
            line,
            column,
            message,
        }
    };
    let file: FilePoints =
        toml::from_str(text).map_err(|e| err(e.span().unwrap_or(0..0), e.message().to_string()))?;
    if file.robot.get_ref() != &model.name {
        return Err(err(
            file.robot.span(),
            format!(
                "points were taught on robot {:?}, but the controller runs {:?}",
                file.robot.get_ref(),
                model.name
            ),
        ));
    }
    if *file.dof.get_ref() != model.dof() {
        return Err(err(
            file.dof.span(),
            format!(
                "points file has dof = {}, robot {} has {}",
                file.dof.get_ref(),
                model.name,
                model.dof()
            ),
        ));
    }
    let u = file.units.get_ref();
    if u.length != "mm" || u.angle != "deg" {
        return Err(err(
            file.units.span(),
            format!("points files use units = {{ length = \"mm\", angle = \"deg\" }}, got length = {:?}, angle = {:?}", u.length, u.angle),
        ));
    }
    if file.point.len() > super::MAX_POINTS {
        return Err(err(
            file.point[super::MAX_POINTS].span(),
            format!(
                "the file has {} points; a controller keeps at most {}",
                file.point.len(),
                super::MAX_POINTS
            ),
        ));
    }
    let mut out: Vec<TaughtPoint> = Vec::new();
    let mut names = std::collections::HashSet::new();
    for sp in &file.point {
        let p = sp.get_ref();
        let name = p.name.get_ref().clone();
        if name.trim().is_empty() {
            return Err(err(p.name.span(), "a point needs a non-empty name".into()));
        }
        if !names.insert(name.clone()) {
            return Err(err(
                p.name.span(),
                format!("point {name:?} is defined twice"),
            ));
        }
        let raw = p.joints.get_ref();
        if raw.len() != model.dof() {
            return Err(err(
                p.joints.span(),
                format!(
                    "point {name:?} has {} joint values, robot {} has {} joints",
                    raw.len(),
                    model.name,
                    model.dof()
                ),
            ));
        }
        if let Some(bad) = raw.iter().find(|v| !v.is_finite()) {
            return Err(err(
                p.joints.span(),
                format!("point {name:?}: joint values must be finite numbers, got {bad}"),
            ));
        }
        let joints: Vec<Real> = raw
            .iter()
            .zip(&model.joints)
            .map(|(v, j)| {
                if j.motion.is_revolute() {
                    v.to_radians()
                } else {
                    v * MM
                }
            })
            .collect();
        if let Err(v) = model.check_limits(&joints) {
            return Err(err(p.joints.span(), format!("point {name:?}: {v}")));
        }
        let tool = frame_from_file(&p.tool);
        let base = frame_from_file(&p.base);
        let stored = frame_from_file(&FileFrame {
            xyz: *p.xyz.get_ref(),
            ypr: p.ypr,
        });
        // The label must be one robosim writes (words front/back, up/down, noflip/flip), and
        // the one of the joints: the joints are authoritative, a label that disagrees means a
        // file edited by hand or taught on another robot.
        let stored_label = p.config.get_ref();
        if !stored_label.trim().is_empty() {
            let wanted = crate::kinematics::ik::Config::parse(stored_label).map_err(|why| {
                err(
                    p.config.span(),
                    format!("point {name:?}: config {stored_label:?}: {why}"),
                )
            })?;
            let actual = label(&joints);
            let matches = crate::kinematics::ik::Config::parse(&actual)
                .map(|a| a.matches(&wanted) && wanted.matches(&a))
                .unwrap_or(false);
            if !actual.is_empty() && !matches {
                return Err(err(
                    p.config.span(),
                    format!(
                        "point {name:?}: config {stored_label:?} is not the configuration of its joints ({actual:?})"
                    ),
                ));
            }
        }
        // The joints are authoritative: the pose is recomputed from them, after checking that
        // the file's pose agrees (catches a file edited by hand or taught on another robot).
        let pose = match fk(&joints, &tool, &base) {
            Some(pose) => {
                let d = (pose.translation.vector - stored.translation.vector).norm();
                if d > 1e-5 {
                    return Err(err(
                        p.xyz.span(),
                        format!("point {name:?}: stored xyz is {:.3} mm from where its joints put the TCP (file edited, or taught on another robot or tool?)", d / MM),
                    ));
                }
                pose
            }
            None => stored,
        };
        out.push(TaughtPoint {
            name,
            joints,
            pose,
            config: p.config.get_ref().clone(),
            tool,
            base,
            speed: p.speed,
            zone: p.zone.map(|z| z * MM),
            params: p.params.clone(),
        });
    }
    Ok(out)
}
