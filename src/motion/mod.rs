//! Motion: plain math on time and paths, knowing nothing of robot files, the controller or
//! Rhai. It answers two questions: *how far along* a move is at time t (1-D profiles of a path
//! parameter) and *where* a Cartesian path is at parameter s (LIN and CIRC geometry).
//!
//! | file           | what it holds                                                            |
//! |----------------|--------------------------------------------------------------------------|
//! | `trapezoid.rs` | trapezoidal velocity (time-optimal, or RTB `trapezoidal` with a duration) |
//! | `scurve.rs`    | the jerk-limited double-S profile (Biagiotti & Melchiorri, sec. 3.4)       |
//! | `quintic.rs`   | fifth-order polynomial with boundary velocities (RTB `jtraj`, one axis)    |
//! | `profile.rs`   | [`Profile`] over the rest-to-rest kinds, signed moves, multi-axis sync   |
//! | `path.rs`      | [`LinPath`], [`CircPath`] parameterised by s ∈ [0, 1], [`path_limits`]   |
//! | `traj.rs`      | the Robotics Toolbox's sampled generators: `jtraj`, `mtraj`, `ctraj` ... |
//!
//! Conventions. Times in seconds; a profile's position is whatever its distance is measured
//! in (rad for a joint, m for a path length, 1 for a normalised parameter s). A rest-to-rest
//! profile runs from 0 to its distance `d ≥ 0`; a move in the negative direction is the same
//! profile mirrored, see [`Directed`]. Every `sample(t)` returns `(pos, vel, acc)` and clamps
//! outside `[0, T]` (at rest at the start before 0, at rest at the end after T). Profiles are
//! small `Copy` values; sampling allocates nothing.

mod path;
mod profile;
mod quintic;
mod scurve;
pub mod traj;
mod trapezoid;

pub use path::{path_limits, CircPath, LinPath, POINT_TOLERANCE};
pub use profile::{synchronized, Directed, Profile, ProfileKind, Timed};
pub use quintic::Quintic;
pub use scurve::SCurve;
pub use trapezoid::Trapezoid;

use crate::math::Real;

/// Errors of the motion layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MotionError {
    #[error("distance must be finite and non-negative, got {value}")]
    BadDistance { value: Real },
    #[error("{name} must be positive and finite, got {value}")]
    BadLimit { name: &'static str, value: Real },
    #[error("duration must be positive and finite, got {value}")]
    BadDuration { value: Real },
    #[error("{name} must be finite, got {value}")]
    NotFinite { name: &'static str, value: Real },
    #[error("cruise speed {v} is outside ({min}, {max}] for distance {distance} in {duration} s")]
    CruiseSpeedOutOfRange {
        v: Real,
        min: Real,
        max: Real,
        distance: Real,
        duration: Real,
    },
    #[error("{reason}")]
    BadTimes { reason: String },
    #[error("{what} has {got} values, expected {expected} (one per axis)")]
    LengthMismatch {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("{distances} distances but {v_max} speed limits and {a_max} acceleration limits")]
    AxisCountMismatch {
        distances: usize,
        v_max: usize,
        a_max: usize,
    },
    #[error("circle points {first} and {second} coincide (distance {distance:.3e} m)")]
    CoincidentPoints {
        first: &'static str,
        second: &'static str,
        distance: Real,
    },
    #[error(
        "circle points are collinear: via is {deviation:.3e} m from the line start–end \
         (start–via {start_via} m, via–end {via_end} m, start–end {start_end} m)"
    )]
    CollinearPoints {
        deviation: Real,
        start_via: Real,
        via_end: Real,
        start_end: Real,
    },
}

/// `Ok(x)` if `x ≥ 0` and finite (a distance), else [`MotionError::BadDistance`].
fn check_distance(x: Real) -> Result<Real, MotionError> {
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else {
        Err(MotionError::BadDistance { value: x })
    }
}

/// `Ok(x)` if `x > 0` and finite (a limit), else [`MotionError::BadLimit`] naming it.
fn check_limit(name: &'static str, x: Real) -> Result<Real, MotionError> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(MotionError::BadLimit { name, value: x })
    }
}

/// `Ok(x)` if `x > 0` and finite (a duration), else [`MotionError::BadDuration`].
fn check_duration(x: Real) -> Result<Real, MotionError> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(MotionError::BadDuration { value: x })
    }
}

/// `Ok(x)` if `x` is finite, else [`MotionError::NotFinite`] naming it.
fn check_finite(name: &'static str, x: Real) -> Result<Real, MotionError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(MotionError::NotFinite { name, value: x })
    }
}
