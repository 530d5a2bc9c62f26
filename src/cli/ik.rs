//! `robosim ik ROBOT (--pose-json M | --xyz X,Y,Z [--ypr A,B,C]) [--all] [--near q1,...]
//! [--deg] [--json]`: every closed-form IK solution of a target pose, labelled, or the
//! numeric solver's result for robots without a closed form.
//!
//! `--xyz` and `--ypr` are in the units the robot file states (`[robot] units`), millimetres
//! and degrees when it states none (a URDF file, say); the text output repeats the target
//! with its units. `--pose-json` is a 4×4 matrix in metres.
//!
//! Exit status: 0 solved; 1 the target is unreachable (the reason on stderr); 2 bad input
//! (robot file, JSON, a matrix that is not a homogeneous transform, `--near` values).

use super::joints::joint_vector;
use super::output::outln;
use anyhow::{bail, Context};
use robosim::kinematics::ik::{
    abb_quadrant, ik_numeric, joint_distance, kuka_turn, turn_of, AnalyticIk, Config, Expand,
    IkError, IkSolution, NumericIk, NumericIkData, NumericIkOptions,
};
use robosim::math::{pose_from_matrix, Mat4, Pose};
use robosim::model::RobotModel;
use serde_json::{json, Value};
use std::process::ExitCode;

/// The parsed `ik` arguments.
pub struct IkArgs<'a> {
    pub model: &'a RobotModel,
    pub pose_json: Option<&'a str>,
    pub xyz: Option<&'a str>,
    pub ypr: Option<&'a str>,
    pub all: bool,
    pub near: Option<&'a str>,
    pub deg: bool,
    pub json: bool,
}

pub fn ik(args: &IkArgs) -> anyhow::Result<ExitCode> {
    let model = args.model;
    let target = match (args.pose_json, args.xyz) {
        (Some(m), _) => parse_pose(m)?,
        (None, Some(xyz)) => {
            let units = FileUnits::of_model(model);
            let p = xyz_ypr_pose(xyz, args.ypr.unwrap_or("0,0,0"), &units)?;
            if let Some(w) = metres_given_as_mm(xyz, &units) {
                eprintln!("warning: {w}");
            }
            if !args.json {
                println!("target {}", units.describe(&p));
            }
            p
        }
        (None, None) => bail!("give the target as --pose-json MATRIX or --xyz X,Y,Z [--ypr A,B,C]"),
    };
    let near = args
        .near
        .map(|s| joint_vector(model, "--near", s, args.deg))
        .transpose()?;
    match AnalyticIk::new(model) {
        Ok(solver) => {
            let expand = if args.all {
                Expand::AllTurns
            } else {
                Expand::OnePerBranch
            };
            let mut solutions = Vec::new();
            if let Err(e) = solver.solve(model, &target, expand, &mut solutions) {
                eprintln!("error: {e}");
                return Ok(ExitCode::from(1));
            }
            if let Some(reference) = &near {
                sort_nearest_first(&mut solutions, reference);
            }
            let header = format!("closed form ({})", solver.structure.name());
            if args.json {
                let list: Vec<Value> = solutions.iter().map(solution_json).collect();
                let out = json!({ "solver": solver.structure.name(), "solutions": list });
                outln!("{out}");
            } else {
                print_table(model, &header, &solutions);
            }
            Ok(ExitCode::SUCCESS)
        }
        Err(IkError::NoClosedForm { .. }) => numeric(model, &target, near, args.json),
        Err(e) => Err(e.into()),
    }
}

/// Numeric IK from `--near`, else the `home` configuration, else zeros clamped to the limits.
fn numeric(
    model: &RobotModel,
    target: &Pose,
    near: Option<Vec<f64>>,
    json: bool,
) -> anyhow::Result<ExitCode> {
    let seed = near.unwrap_or_else(|| model.default_configuration());
    let mut data = NumericIkData::new(model);
    let result = ik_numeric(
        model,
        &mut data,
        target,
        &seed,
        &NumericIkOptions::default(),
    )?;
    let solution = numeric_solution(model, &result);
    if json {
        let mut s = solution_json(&solution);
        s["converged"] = json!(result.converged);
        s["iterations"] = json!(result.iterations);
        s["attempts"] = json!(result.attempts);
        s["position_error"] = json!(result.position_error);
        s["orientation_error"] = json!(result.orientation_error);
        outln!("{}", json!({ "solver": "numeric", "solutions": [s] }));
    } else {
        let state = if result.converged {
            "converged"
        } else {
            "NOT converged"
        };
        let header = format!(
            "numeric ({state} after {} iterations, {} attempts; residual {:.3e} m, {:.3e} rad)",
            result.iterations, result.attempts, result.position_error, result.orientation_error
        );
        print_table(model, &header, std::slice::from_ref(&solution));
    }
    match &result.reason {
        Some(reason) => {
            eprintln!("error: {reason}");
            Ok(ExitCode::from(1))
        }
        None => Ok(ExitCode::SUCCESS),
    }
}

/// The numeric result as a solution: no shoulder/elbow/wrist label (no closed form names
/// the branches), turns from the joint values.
fn numeric_solution(model: &RobotModel, r: &NumericIk) -> IkSolution {
    IkSolution {
        config: Config {
            turns: r.joints.iter().map(|v| turn_of(*v)).collect(),
            ..Config::default()
        },
        within_limits: model.check_limits(&r.joints).is_ok(),
        joints: r.joints.clone(),
    }
}

/// Solutions inside the limits first, each group by joint distance to `reference`.
fn sort_nearest_first(solutions: &mut [IkSolution], reference: &[f64]) {
    solutions.sort_by(|a, b| {
        (!a.within_limits).cmp(&!b.within_limits).then_with(|| {
            joint_distance(&a.joints, reference, None)
                .total_cmp(&joint_distance(&b.joints, reference, None))
        })
    });
}

/// The length and angle units a robot file states (`[robot] units`), mm and degrees when it
/// states none or cannot be read as TOML.
pub struct FileUnits {
    pub length: &'static str,
    pub angle: &'static str,
}

impl FileUnits {
    /// The units of the file the model was loaded from (mm and degrees without one).
    pub fn of_model(model: &RobotModel) -> FileUnits {
        match &model.path {
            Some(p) => FileUnits::of(p),
            None => FileUnits::of(std::path::Path::new("")),
        }
    }

    pub fn of(path: &std::path::Path) -> FileUnits {
        let units = std::fs::read_to_string(path)
            .ok()
            .and_then(|t| t.parse::<toml::Table>().ok())
            .and_then(|t| t.get("robot")?.get("units").cloned());
        let get = |k: &str| {
            units
                .as_ref()
                .and_then(|u| u.get(k))
                .and_then(|v| v.as_str().map(str::to_string))
        };
        FileUnits {
            length: if get("length").as_deref() == Some("m") {
                "m"
            } else {
                "mm"
            },
            angle: if get("angle").as_deref() == Some("rad") {
                "rad"
            } else {
                "deg"
            },
        }
    }

    fn metres(&self, v: f64) -> f64 {
        if self.length == "m" {
            v
        } else {
            v / 1000.0
        }
    }

    fn radians(&self, v: f64) -> f64 {
        if self.angle == "rad" {
            v
        } else {
            v.to_radians()
        }
    }

    /// The pose in these units: `x = 400 mm, ... yaw-pitch-roll (0°, 180°, 0°)`.
    fn describe(&self, p: &Pose) -> String {
        let t = p.translation.vector;
        let l = |v: f64| {
            if self.length == "m" {
                format!("{v} m")
            } else {
                format!("{} mm", (v * 1e3 * 1e9).round() / 1e9)
            }
        };
        let a = |v: f64| {
            if self.angle == "rad" {
                format!("{v} rad")
            } else {
                format!("{}°", (v.to_degrees() * 1e9).round() / 1e9)
            }
        };
        let [y, pi, r] = robosim::math::ypr_from_rotation(&p.rotation);
        format!(
            "x = {}, y = {}, z = {}, yaw-pitch-roll Rz·Ry·Rx = ({}, {}, {})",
            l(t.x),
            l(t.y),
            l(t.z),
            a(y),
            a(pi),
            a(r)
        )
    }
}

/// A warning when `--xyz` in millimetres looks like metres: every value under 10 mm and not
/// all zero (a target a few millimetres from the base frame's origin, where no arm reaches),
/// with the values a thousand times larger as the suggestion.
fn metres_given_as_mm(xyz: &str, units: &FileUnits) -> Option<String> {
    if units.length != "mm" {
        return None;
    }
    let v = super::joints::parse_joints("--xyz", xyz).ok()?;
    let largest = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if largest == 0.0 || largest >= 10.0 {
        return None;
    }
    let metres: Vec<String> = v
        .iter()
        .map(|x| robosim::math::fmt_real((x * 1e6).round() / 1e3))
        .collect();
    Some(format!(
        "--xyz {xyz} is in millimetres (the robot file's unit): a target within {} mm of the base frame's origin; if you meant metres, write --xyz {}",
        robosim::math::fmt_real(largest),
        metres.join(",")
    ))
}

/// The pose of `--xyz X,Y,Z --ypr A,B,C` in the robot file's units.
fn xyz_ypr_pose(xyz: &str, ypr: &str, units: &FileUnits) -> anyhow::Result<Pose> {
    let three = |flag: &str, s: &str, unit: &str| -> anyhow::Result<[f64; 3]> {
        let v = super::joints::parse_joints(flag, s)?;
        <[f64; 3]>::try_from(v.as_slice()).map_err(|_| {
            anyhow::anyhow!("{flag} takes 3 values in {unit}, got {} in {s:?}", v.len())
        })
    };
    let [x, y, z] = three("--xyz", xyz, units.length)?;
    let [a, b, c] = three("--ypr", ypr, units.angle)?;
    let r = robosim::math::rotation_from_ypr(units.radians(a), units.radians(b), units.radians(c));
    Ok(robosim::math::pose_from_parts(
        r,
        robosim::math::Vec3::new(units.metres(x), units.metres(y), units.metres(z)),
    ))
}

/// Parses a 4×4 row-major homogeneous matrix (metres) given as JSON.
fn parse_pose(text: &str) -> anyhow::Result<Pose> {
    const SHAPE: &str = "a 4×4 matrix: a list of 4 rows of 4 numbers, row-major, metres";
    let v: Value = serde_json::from_str(text)
        .with_context(|| format!("--pose-json is not valid JSON (expected {SHAPE})"))?;
    let rows = match v.as_array() {
        Some(rows) if rows.len() == 4 => rows,
        Some(rows) => bail!("--pose-json has {} rows, expected {SHAPE}", rows.len()),
        None => bail!("--pose-json is not a list, expected {SHAPE}"),
    };
    let mut m = Mat4::zeros();
    for (r, row) in rows.iter().enumerate() {
        let row = match row.as_array() {
            Some(row) if row.len() == 4 => row,
            Some(row) => bail!(
                "--pose-json row {} has {} elements, expected {SHAPE}",
                r + 1,
                row.len()
            ),
            None => bail!("--pose-json row {} is not a list, expected {SHAPE}", r + 1),
        };
        for (c, x) in row.iter().enumerate() {
            m[(r, c)] = x.as_f64().with_context(|| {
                format!(
                    "--pose-json element ({}, {}) = {x} is not a number",
                    r + 1,
                    c + 1
                )
            })?;
        }
    }
    pose_from_matrix(&m).context("--pose-json")
}

fn solution_json(s: &IkSolution) -> Value {
    let q = &s.joints;
    let quadrant = |i: usize| q.get(i).map(|v| abb_quadrant(*v));
    json!({
        "joints": q,
        "config": s.config.label(),
        "turns": s.config.turns,
        "within_limits": s.within_limits,
        "kuka_status": s.config.kuka_status(),
        "kuka_turn": kuka_turn(q),
        "abb_conf": [quadrant(0), quadrant(3), quadrant(5), s.config.abb_cfx()],
    })
}

/// A table in degrees (millimetres for prismatic joints) with labels and a limits column.
fn print_table(model: &RobotModel, header: &str, solutions: &[IkSolution]) {
    let n = solutions.len();
    outln!(
        "robot  {} ({} joints), {header}: {n} solution{}",
        model.name,
        model.dof(),
        if n == 1 { "" } else { "s" }
    );
    let names: Vec<String> = model
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| format!("q{} = {}", i + 1, j.name))
        .collect();
    outln!("joints {}", names.join(", "));
    let width = solutions
        .iter()
        .map(|s| s.config.label().len())
        .max()
        .unwrap_or(0)
        .max("config".len());
    let mut head = format!("{:>3}  {:<width$}", "#", "config");
    for i in 0..model.dof() {
        head.push_str(&format!(" {:>11}", format!("q{}", i + 1)));
    }
    outln!("{head}  limits");
    for (k, s) in solutions.iter().enumerate() {
        let mut line = format!("{:>3}  {:<width$}", k + 1, s.config.label());
        for (j, v) in model.joints.iter().zip(&s.joints) {
            let cell = if j.motion.is_revolute() {
                format!("{:.4}°", v.to_degrees())
            } else {
                format!("{:.3}mm", v * 1e3)
            };
            line.push_str(&format!(" {cell:>11}"));
        }
        let limits = if s.within_limits {
            "ok".to_string()
        } else {
            let outside: Vec<String> = model
                .limit_violations(&s.joints)
                .map(|v| format!("q{}", v.index))
                .collect();
            format!("outside ({})", outside.join(", "))
        };
        outln!("{line}  {limits}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_json_errors_name_the_problem() {
        let e = |s: &str| format!("{:#}", parse_pose(s).unwrap_err());
        assert!(e("[[1,0,0,0]").contains("not valid JSON"));
        assert!(e("[[1,0,0,0],[0,1,0,0],[0,0,1,0]]").contains("has 3 rows"));
        assert!(e("[[1,0,0,0],[0,1,0],[0,0,1,0],[0,0,0,1]]").contains("row 2 has 3 elements"));
        assert!(e("[[1,0,0,0],[0,1,0,0],[0,0,1,\"a\"],[0,0,0,1]]").contains("element (3, 4)"));
        assert!(e("[[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]").contains("not a rotation"));
        assert!(e("[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1,1]]").contains("bottom row"));
        let p = parse_pose("[[1,0,0,0.5],[0,1,0,0],[0,0,1,0.25],[0,0,0,1]]").unwrap();
        assert_eq!(p.translation.vector.x, 0.5);
    }
}
