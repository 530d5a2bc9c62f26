//! Controller errors: what a real controller reports, with names, values and where on the
//! path (fraction and time since the move started). The script layer adds the script line.

use crate::kinematics::ik::IkError;
use crate::math::{fmt_fixed, fmt_real, Real};
use crate::model::fmt_joint;

/// Where on a move something happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// Path fraction in [0, 1].
    pub fraction: Real,
    /// Seconds since the move started.
    pub time: Real,
}

impl std::fmt::Display for PathPoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "at {:.1} % of the path, {:.3} s into the move",
            self.fraction * 100.0,
            self.time
        )
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControllerError {
    #[error("{command}: target unreachable: {reason}")]
    Unreachable {
        command: &'static str,
        reason: IkError,
    },
    #[error("{command}: joint {joint} would be at {} outside its limits [{}, {}]{}", fmt_joint(*.value, *.revolute), fmt_joint(*.min, *.revolute), fmt_joint(*.max, *.revolute), at_suffix(.at))]
    JointLimit {
        command: &'static str,
        joint: String,
        value: Real,
        min: Real,
        max: Real,
        revolute: bool,
        at: Option<PathPoint>,
    },
    #[error("{command}: joint {joint} would need {} per second, above its limit {} per second, {at}", fmt_joint(*.needed, *.revolute), fmt_joint(*.limit, *.revolute))]
    VelocityLimit {
        command: &'static str,
        joint: String,
        needed: Real,
        limit: Real,
        revolute: bool,
        at: PathPoint,
    },
    #[error("{command}: the path runs through (or too close to) a {kind} singularity {at}: {description}")]
    Singularity {
        command: &'static str,
        kind: &'static str,
        description: String,
        at: PathPoint,
    },
    #[error("{command}: the path requires a configuration change from \"{from}\" to \"{to}\" {at}; use move_ptp to change configuration")]
    ConfigurationChange {
        command: &'static str,
        from: String,
        to: String,
        at: PathPoint,
    },
    #[error("{command}: target configuration \"{wanted}\" differs from the current \"{current}\"; a {command} cannot change configuration (use move_ptp)")]
    TargetConfiguration {
        command: &'static str,
        wanted: String,
        current: String,
    },
    #[error("{command}: the inverse kinematics lost the path {at}: {reason}")]
    PathLost {
        command: &'static str,
        reason: String,
        at: PathPoint,
    },
    /// The motion was held by the stop input ([`super::CycleObserver::hold`]: an enable
    /// switch released, Ctrl-C in a paced live view): the robot stands at the last cycle
    /// it reached, at rest.
    #[error("{command}: stopped by the operator {at}; the robot holds where it stopped")]
    Stopped {
        command: &'static str,
        at: PathPoint,
    },
    #[error("{command}: invalid zone {zone}: {reason}")]
    InvalidZone {
        command: &'static str,
        zone: String,
        reason: String,
    },
    #[error("{command}: {message}")]
    InvalidArgument {
        command: &'static str,
        message: String,
    },
    #[error("{command}: {source}")]
    Motion {
        command: &'static str,
        source: crate::motion::MotionError,
    },
    #[error("{}", no_such_point(.name, .known, .configurations))]
    NoSuchPoint {
        name: String,
        known: Vec<String>,
        /// The robot's named configurations, when they would have been accepted too (a
        /// motion target); empty otherwise.
        configurations: Vec<String>,
    },
    #[error("{command}: collision between {body_a} and {body_b} ({}) {at}", fmt_gap(*.distance, *.min_clearance))]
    Collision {
        command: &'static str,
        /// The robot-side body (`link elbow`, `grasped object part`).
        body_a: String,
        /// The other body (`object wall`, `link shoulder_pan`).
        body_b: String,
        /// Signed distance (m): negative is the penetration depth.
        distance: Real,
        /// The required minimum clearance (m), 0 without one.
        min_clearance: Real,
        at: PathPoint,
    },
    #[error("{command}: interrupted")]
    Interrupted { command: &'static str },
    #[error("{command}: {} s more would pass the program's simulated-time limit of {} s (the clock is at {} s); raise it with --max-sim-time", fmt_real(*.needed), fmt_real(*.limit), fmt_fixed(*.time, 3))]
    TimeLimit {
        command: &'static str,
        /// Simulated seconds the command needed.
        needed: Real,
        /// The clock when it was given (s).
        time: Real,
        limit: Real,
    },
    #[error("{0}")]
    World(#[from] crate::world::WorldError),
    #[error("{0}")]
    Points(#[from] super::points::PointsError),
    #[error("{0}")]
    Kinematics(#[from] crate::kinematics::KinematicsError),
}

fn no_such_point(name: &str, known: &[String], configurations: &[String]) -> String {
    let mut s = if configurations.is_empty() {
        format!("no taught point named {name:?}")
    } else {
        format!("no taught point or named configuration {name:?}")
    };
    let mut lists = Vec::new();
    if !known.is_empty() {
        lists.push(format!("taught: {}", known.join(", ")));
    }
    if !configurations.is_empty() {
        lists.push(format!("configurations: {}", configurations.join(", ")));
    }
    if !lists.is_empty() {
        s.push_str(&format!(" ({})", lists.join("; ")));
    }
    s
}

impl ControllerError {
    /// The same error reported under `command`, the command the user gave (`jog_joint`,
    /// `move_joints`) rather than the motion it was carried out as (`move_ptp`).
    pub fn in_command(mut self, command: &'static str) -> ControllerError {
        use ControllerError::*;
        match &mut self {
            Unreachable { command: c, .. }
            | JointLimit { command: c, .. }
            | VelocityLimit { command: c, .. }
            | Singularity { command: c, .. }
            | ConfigurationChange { command: c, .. }
            | TargetConfiguration { command: c, .. }
            | PathLost { command: c, .. }
            | InvalidZone { command: c, .. }
            | InvalidArgument { command: c, .. }
            | Motion { command: c, .. }
            | Collision { command: c, .. }
            | Stopped { command: c, .. }
            | Interrupted { command: c }
            | TimeLimit { command: c, .. } => *c = command,
            NoSuchPoint { .. } | World(_) | Points(_) | Kinematics(_) => {}
        }
        self
    }
}

fn fmt_gap(distance: Real, min: Real) -> String {
    if distance < 0.0 {
        format!("penetration {:.3} mm", -distance * 1000.0)
    } else if min > 0.0 {
        format!(
            "clearance {:.3} mm below the minimum {:.3} mm",
            distance * 1000.0,
            min * 1000.0
        )
    } else {
        format!("touching, distance {:.3} mm", distance * 1000.0)
    }
}

fn at_suffix(at: &Option<PathPoint>) -> String {
    match at {
        Some(p) => format!(" {p}"),
        None => String::new(),
    }
}
