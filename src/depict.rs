//! The adapters from robots, cells and trajectories into [`crate::picture`]'s plain data, as
//! [`crate::capture`] adapts the controller for [`crate::log`]. One place, so `robosim draw`
//! and a script's `draw()` show a robot the same way.
//!
//! * [`robot_scene`]: a robot at joint values, with its link and tool shapes (as the
//!   collision checker sees them), the cell's obstacles, the held object and taught points.
//! * [`trajectory_of_samples`]: the controller's in-memory recording (`record(true)`) as
//!   joint and TCP series; the TCP speed is the finite difference of the recorded positions.

use crate::controller::{RecordedSample, TaughtPoint};
use crate::kinematics::{forward_kinematics, FkData, KinematicsError};
use crate::math::{Pose, Real};
use crate::model::RobotModel;
use crate::picture::{
    BodyKind, JointSeries, JointValue, LinkFrame, RobotScene, SceneBody, Trajectory,
};
use crate::world::{Owner, RobotShape, World};

/// The scene of `model` at joints `q` with the active tool `flange_from_tcp`: `shapes` are the
/// robot's collision shapes ([`crate::world::Checker::shapes`]), `world` the cell (its free
/// objects and the object the tool holds), `points` the taught points (their TCP poses are in
/// their own base frame).
pub fn robot_scene(
    model: &RobotModel,
    q: &[Real],
    flange_from_tcp: &Pose,
    shapes: &[RobotShape],
    world: Option<&World>,
    points: &[TaughtPoint],
) -> Result<RobotScene, KinematicsError> {
    let mut fk = FkData::new(model);
    forward_kinematics(model, &mut fk, q)?;
    let world_from_tcp = fk.world_from_flange * flange_from_tcp;
    let links = model
        .joints
        .iter()
        .zip(&fk.world_from_link)
        .map(|(j, pose)| LinkFrame {
            name: j.name.clone(),
            world_from_link: *pose,
            axis: j.motion.axis().unit(),
            revolute: j.motion.is_revolute(),
        })
        .collect();
    let mut bodies: Vec<SceneBody> = shapes
        .iter()
        .filter_map(|s| {
            let (frame, kind) = match s.owner {
                Owner::Link(i) => (fk.world_from_link.get(i)?, BodyKind::Link),
                Owner::Tool => (&fk.world_from_flange, BodyKind::Tool),
            };
            Some(SceneBody {
                name: s.name.clone(),
                kind,
                world_from_shape: frame * s.frame_from_shape,
                shape: s.shape.clone(),
            })
        })
        .collect();
    if let Some(w) = world {
        bodies.extend(w.objects().map(|o| SceneBody {
            name: o.name.clone(),
            kind: BodyKind::Obstacle,
            world_from_shape: o.world_from_object,
            shape: o.shape.clone(),
        }));
        if let Some(g) = &w.grasp {
            bodies.push(SceneBody {
                name: g.body.object.name.clone(),
                kind: BodyKind::Held,
                world_from_shape: world_from_tcp * g.tcp_from_object,
                shape: g.body.object.shape.clone(),
            });
        }
    }
    Ok(RobotScene {
        robot: model.name.clone(),
        joints: model
            .joints
            .iter()
            .zip(q)
            .map(|(j, v)| JointValue {
                name: j.name.clone(),
                value: *v,
                revolute: j.motion.is_revolute(),
            })
            .collect(),
        world_from_base: model.base,
        links,
        world_from_flange: fk.world_from_flange,
        world_from_tcp,
        bodies,
        points: points
            .iter()
            .map(|p| (p.name.clone(), p.base * p.pose))
            .collect(),
    })
}

/// The joint series of `model` with its limits, from per-sample vectors.
pub fn joint_series(
    model: &RobotModel,
    position: Vec<Vec<Real>>,
    velocity: Vec<Vec<Real>>,
    acceleration: Vec<Vec<Real>>,
) -> Vec<JointSeries> {
    model
        .joints
        .iter()
        .zip(
            position
                .into_iter()
                .zip(velocity.into_iter().zip(acceleration)),
        )
        .map(|(j, (p, (v, a)))| JointSeries {
            name: j.name.clone(),
            revolute: j.motion.is_revolute(),
            limits: Some((j.limits.min, j.limits.max)),
            max_velocity: Some(j.max_velocity),
            max_acceleration: Some(j.max_acceleration),
            position: p,
            velocity: v,
            acceleration: a,
        })
        .collect()
}

/// The controller's recorded cycles as a [`Trajectory`]: joints with the model's limits, the
/// TCP in the base frame the samples were recorded in, its speed by finite differences of
/// consecutive positions (the first sample's speed is that of the first step), and the taught
/// points whose base is the world or that base. No move boundaries: the in-memory recording
/// has none (a recording file's plot has them).
pub fn trajectory_of_samples(
    model: &RobotModel,
    samples: &[RecordedSample],
    world_from_base: &Pose,
    points: &[TaughtPoint],
    title: &str,
) -> Trajectory {
    let n = model.dof();
    let mut pos = vec![Vec::with_capacity(samples.len()); n];
    let mut vel = vec![Vec::with_capacity(samples.len()); n];
    let mut acc = vec![Vec::with_capacity(samples.len()); n];
    for s in samples {
        for j in 0..n {
            pos[j].push(s.q.get(j).copied().unwrap_or(Real::NAN));
            vel[j].push(s.qd.get(j).copied().unwrap_or(Real::NAN));
            acc[j].push(s.qdd.get(j).copied().unwrap_or(Real::NAN));
        }
    }
    let time: Vec<Real> = samples.iter().map(|s| s.time).collect();
    let tcp_position: Vec<_> = samples.iter().map(|s| s.tcp.translation.vector).collect();
    let mut tcp_speed: Vec<Real> = tcp_position
        .windows(2)
        .zip(time.windows(2))
        .map(|(p, t)| {
            let dt = t[1] - t[0];
            if dt > 0.0 {
                (p[1] - p[0]).norm() / dt
            } else {
                0.0
            }
        })
        .collect();
    if let Some(first) = tcp_speed.first().copied() {
        tcp_speed.insert(0, first);
    } else if !samples.is_empty() {
        tcp_speed.push(0.0);
    }
    let base_inv = world_from_base.inverse();
    Trajectory {
        title: title.to_string(),
        joints: joint_series(model, pos, vel, acc),
        tcp_time: time.clone(),
        time,
        tcp_position,
        tcp_speed,
        frame: "base".into(),
        moves: Vec::new(),
        points: points
            .iter()
            .map(|p| {
                (
                    p.name.clone(),
                    (base_inv * p.base * p.pose).translation.vector,
                )
            })
            .collect(),
        zones: Vec::new(),
    }
}
