//! `robosim jacobian ROBOT --joints q1,... [--deg] [--tool] [--json]`: the 6×n geometric
//! Jacobian (rows vx vy vz wx wy wz), manipulability, condition number and singularities.

use super::joints::{joint_vector, warn_outside_limits};
use super::output::outln;
use robosim::kinematics::singularity::singularities;
use robosim::kinematics::{
    condition_number, jacobian, manipulability, JacobianData, JacobianFrame,
};
use robosim::model::load_robot;
use serde_json::json;
use std::process::ExitCode;

/// Tolerance of the singularity measures (sine of an angle, metres, relative σ_min).
const SINGULARITY_TOL: f64 = 1e-6;

const ROW_NAMES: [&str; 6] = ["vx", "vy", "vz", "wx", "wy", "wz"];

pub fn jacobian_cmd(
    robot: &str,
    joints: &str,
    deg: bool,
    tool: bool,
    json: bool,
) -> anyhow::Result<ExitCode> {
    let model = load_robot(&super::robot_path(robot)?)?;
    let q = joint_vector(&model, "--joints", joints, deg)?;
    warn_outside_limits(&model, &q);
    let frame = if tool {
        JacobianFrame::Tool
    } else {
        JacobianFrame::Base
    };
    let frame_name = if tool { "tool" } else { "base" };
    let mut data = JacobianData::new(&model);
    jacobian(&model, &mut data, &q, frame)?;
    let j = &data.j;
    let w = manipulability(j);
    let cond = condition_number(j);
    let found = singularities(&model, &q, SINGULARITY_TOL)?;
    if json {
        let rows: Vec<Vec<f64>> = (0..6)
            .map(|r| (0..j.ncols()).map(|c| j[(r, c)]).collect())
            .collect();
        let sing: Vec<_> = found
            .iter()
            .map(|s| {
                json!({ "kind": s.kind.name(), "measure": s.measure, "description": s.description })
            })
            .collect();
        // JSON has no infinity: a singular Jacobian's condition number prints as null.
        let cond = if cond.is_finite() {
            json!(cond)
        } else {
            json!(null)
        };
        let out = json!({
            "jacobian": rows,
            "frame": frame_name,
            "manipulability": w,
            "condition_number": cond,
            "singularities": sing,
        });
        outln!("{out}");
    } else {
        outln!(
            "robot  {} ({} joints), Jacobian in the {frame_name} frame (linear rows m/s per unit, angular rows rad/s per unit)",
            model.name,
            model.dof()
        );
        let mut head = String::from("    ");
        for c in 0..j.ncols() {
            head.push_str(&format!(" {:>10}", format!("q{}", c + 1)));
        }
        outln!("{head}");
        for (r, name) in ROW_NAMES.iter().enumerate() {
            let mut line = format!("{name:>4}");
            for c in 0..j.ncols() {
                line.push_str(&format!(" {:>10.6}", j[(r, c)]));
            }
            outln!("{line}");
        }
        outln!("manipulability   {w:.6e}");
        outln!("condition number {cond:.6e}");
        if found.is_empty() {
            outln!("singularities    none");
        }
        for s in &found {
            outln!(
                "singularity      {} (measure {:.3e}): {}",
                s.kind.name(),
                s.measure,
                s.description
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
