//! `robosim fk ROBOT --joints q1,q2,... [--deg] [--json]`.

use super::joints::{joint_vector, warn_outside_limits};
use super::output::outln;
use robosim::kinematics::{forward_kinematics, FkData};
use robosim::math::{pose_to_matrix, quat_from_rotation, quat_to_wxyz, ypr_from_rotation, Pose};
use robosim::model::{fmt_joint, load_robot};
use std::process::ExitCode;

pub fn fk(robot: &str, joints: &str, deg: bool, json: bool) -> anyhow::Result<ExitCode> {
    let model = load_robot(&super::robot_path(robot)?)?;
    let q = joint_vector(&model, "--joints", joints, deg)?;
    warn_outside_limits(&model, &q);
    let mut data = FkData::new(&model);
    forward_kinematics(&model, &mut data, &q)?;
    if json {
        let frames: Vec<_> = data
            .frames(&model)
            .map(|(name, pose)| serde_json::json!({ "name": name, "pose": rows(&pose) }))
            .collect();
        let out = serde_json::json!({ "tcp": rows(&data.world_from_tcp), "frames": frames });
        outln!("{out}");
    } else {
        print_text(&model, &q, &data.world_from_tcp);
    }
    Ok(ExitCode::SUCCESS)
}

fn rows(p: &Pose) -> Vec<[f64; 4]> {
    let m = pose_to_matrix(p);
    (0..4)
        .map(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)], m[(r, 3)]])
        .collect()
}

fn print_text(model: &robosim::model::RobotModel, q: &[f64], tcp: &Pose) {
    outln!("robot  {} ({} joints)", model.name, model.dof());
    let joints: Vec<String> = model
        .joints
        .iter()
        .zip(q)
        .map(|(j, v)| format!("{}={}", j.name, fmt_joint(*v, j.motion.is_revolute())))
        .collect();
    outln!("joints {}", joints.join(" "));
    let t = tcp.translation.vector;
    outln!(
        "tcp    x = {:.6} m, y = {:.6} m, z = {:.6} m   ({:.3}, {:.3}, {:.3}) mm",
        t.x,
        t.y,
        t.z,
        t.x * 1e3,
        t.y * 1e3,
        t.z * 1e3
    );
    let [a, b, c] = ypr_from_rotation(&tcp.rotation);
    outln!(
        "       yaw-pitch-roll Rz·Ry·Rx = ({:.4}°, {:.4}°, {:.4}°)",
        a.to_degrees(),
        b.to_degrees(),
        c.to_degrees()
    );
    let [w, x, y, z] = quat_to_wxyz(&quat_from_rotation(&tcp.rotation));
    outln!("       quaternion (w, x, y, z) = ({w:.6}, {x:.6}, {y:.6}, {z:.6})");
    let m = tcp.rotation.matrix();
    for r in 0..3 {
        outln!(
            "       [{:9.6} {:9.6} {:9.6}]",
            m[(r, 0)],
            m[(r, 1)],
            m[(r, 2)]
        );
    }
}
