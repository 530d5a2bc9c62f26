//! The Robotics Toolbox's trajectory generators, sampled: `jtraj`, `quintic`, `trapezoidal`,
//! `mtraj` and `ctraj` (Corke, *Robotics, Vision and Control*, ch. 3; `roboticstoolbox`
//! `tools/trajectory.py`). Each returns positions, velocities and accelerations at the
//! requested instants, evaluated in closed form from the polynomial or the trapezoid (not by
//! differencing neighbouring samples).
//!
//! The time argument follows the toolbox exactly, including where its functions differ:
//!
//! | function       | `Times::Steps(n)`                                    | `Times::At(t)`                  |
//! |----------------|------------------------------------------------------|---------------------------------|
//! | `jtraj`        | normalised time `t = k/(n−1)`, duration 1            | `T = max(t)`, derivatives per s |
//! | `quintic`, `trapezoidal`, `mtraj` | step numbers `t = 0, 1, …, n−1`, derivatives per step | `T = max(t)`, per s |
//! | `ctraj`        | `s = trapezoidal(0, 1, n)` over the steps            | `s = trapezoidal(0, 1, t/max(t))` |
//!
//! Times must be finite, non-negative and non-decreasing with a positive maximum; `n ≥ 2`.
//! `ctraj` interpolates the orientation by slerp along the shortest rotation (the lecture's
//! hemisphere check); the toolbox's `SE3.interp` does not check the hemisphere, so for two
//! orientations more than 180° apart in quaternion space the toolbox takes the long way.

use super::{Directed, MotionError, Quintic, Timed, Trapezoid};
use crate::math::{pose_translation, Pose, Real, Vec3};

/// The independent variable of a trajectory: a number of steps, or the sample times (s).
#[derive(Debug, Clone, PartialEq)]
pub enum Times {
    Steps(usize),
    At(Vec<Real>),
}

impl Times {
    /// The sample instants when `Steps` mean step numbers `0 … n−1` (and the total `T`).
    fn instants(&self) -> Result<(Vec<Real>, Real), MotionError> {
        match self {
            Times::Steps(n) => {
                check_steps(*n)?;
                Ok(((0..*n).map(|k| k as Real).collect(), (*n - 1) as Real))
            }
            Times::At(t) => {
                let tf = check_times(t)?;
                Ok((t.clone(), tf))
            }
        }
    }

    /// Whether the samples are times in seconds (else step numbers or normalised time).
    pub fn is_time(&self) -> bool {
        matches!(self, Times::At(_))
    }
}

fn check_steps(n: usize) -> Result<(), MotionError> {
    if n < 2 {
        return Err(MotionError::BadTimes {
            reason: format!("{n} steps: a trajectory needs at least 2"),
        });
    }
    Ok(())
}

/// Checks a time vector; returns its maximum.
fn check_times(t: &[Real]) -> Result<Real, MotionError> {
    let bad = |reason: String| Err(MotionError::BadTimes { reason });
    if t.is_empty() {
        return bad("the time vector is empty".into());
    }
    for (k, &x) in t.iter().enumerate() {
        if !(x.is_finite() && x >= 0.0) {
            return bad(format!(
                "time {k} is {x}: times must be finite and non-negative (s)"
            ));
        }
        if k > 0 && x < t[k - 1] {
            return bad(format!(
                "time {k} ({x} s) is before time {} ({} s): times must not decrease",
                k - 1,
                t[k - 1]
            ));
        }
    }
    let tf = t[t.len() - 1];
    if tf <= 0.0 {
        return bad("the last time is 0: a trajectory needs a positive duration".into());
    }
    Ok(tf)
}

fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), MotionError> {
    if expected == got {
        Ok(())
    } else {
        Err(MotionError::LengthMismatch {
            what,
            expected,
            got,
        })
    }
}

/// A sampled 1-D trajectory: RTB's `Trajectory` of one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Scalar {
    /// The sample instants: times (s) or step numbers / normalised time (see the module doc).
    pub t: Vec<Real>,
    pub q: Vec<Real>,
    pub qd: Vec<Real>,
    pub qdd: Vec<Real>,
}

/// A sampled multi-axis trajectory: one row per sample, one column per axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub t: Vec<Real>,
    pub q: Vec<Vec<Real>>,
    pub qd: Vec<Vec<Real>>,
    pub qdd: Vec<Vec<Real>>,
}

fn sample_all(p: &impl Timed, t: &[Real]) -> Scalar {
    let mut out = Scalar {
        t: t.to_vec(),
        q: Vec::with_capacity(t.len()),
        qd: Vec::with_capacity(t.len()),
        qdd: Vec::with_capacity(t.len()),
    };
    for &x in t {
        let (q, qd, qdd) = p.sample(x);
        out.q.push(q);
        out.qd.push(qd);
        out.qdd.push(qdd);
    }
    out
}

/// RTB `quintic(q0, qf, t, qd0, qdf)`: the fifth-order polynomial from `q0` (velocity `qd0`)
/// to `q1` (velocity `qd1`) with zero boundary accelerations, over `T = max(t)` (or `n − 1`
/// steps).
pub fn quintic(
    q0: Real,
    q1: Real,
    times: &Times,
    qd0: Real,
    qd1: Real,
) -> Result<Scalar, MotionError> {
    let (t, tf) = times.instants()?;
    Ok(sample_all(&Quintic::new(q0, q1, qd0, qd1, tf)?, &t))
}

/// RTB `trapezoidal(q0, qf, t, V)`: constant velocity with parabolic blends over
/// `T = max(t)` (or `n − 1` steps); cruise speed `V` (default `1.5·(q1 − q0)/T`, its sign
/// taken from the move) in `(|q1 − q0|/T, 2|q1 − q0|/T]`. Also returns the blend time and
/// the signed cruise speed.
pub fn trapezoidal(
    q0: Real,
    q1: Real,
    times: &Times,
    v: Option<Real>,
) -> Result<(Scalar, Real, Real), MotionError> {
    let (t, tf) = times.instants()?;
    let m = Directed::between(q0, q1, |d| {
        Trapezoid::with_duration(d, tf, v.map(Real::abs))
    })?;
    let sign = if q1 < q0 { -1.0 } else { 1.0 };
    let (blend, speed) = (m.profile().t_acc(), sign * m.profile().v_peak());
    Ok((sample_all(&m, &t), blend, speed))
}

/// RTB `jtraj(q0, qf, t, qd0, qd1)`: every joint on its quintic, all over the same duration
/// (`T = max(t)`; with a number of steps, normalised time `0 … 1`). Velocities default to 0.
pub fn jtraj(
    q0: &[Real],
    q1: &[Real],
    times: &Times,
    qd0: Option<&[Real]>,
    qd1: Option<&[Real]>,
) -> Result<Joint, MotionError> {
    check_len("q1", q0.len(), q1.len())?;
    let zeros = vec![0.0; q0.len()];
    let qd0 = qd0.unwrap_or(&zeros);
    let qd1 = qd1.unwrap_or(&zeros);
    check_len("qd0", q0.len(), qd0.len())?;
    check_len("qd1", q0.len(), qd1.len())?;
    let (t, tf) = match times {
        Times::Steps(n) => {
            check_steps(*n)?;
            let last = (*n - 1) as Real;
            ((0..*n).map(|k| k as Real / last).collect::<Vec<_>>(), 1.0)
        }
        Times::At(t) => (t.clone(), check_times(t)?),
    };
    let axes = (0..q0.len())
        .map(|i| {
            Ok(sample_all(
                &Quintic::new(q0[i], q1[i], qd0[i], qd1[i], tf)?,
                &t,
            ))
        })
        .collect::<Result<Vec<_>, MotionError>>()?;
    Ok(rows(t, &axes))
}

/// Which 1-D generator [`mtraj`] applies to every axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    Quintic,
    Trapezoidal,
}

/// RTB `mtraj(tfunc, q0, qf, t)`: the 1-D generator applied to each axis (step numbers
/// `0 … n−1` for a number of steps).
pub fn mtraj(shape: Shape, q0: &[Real], q1: &[Real], times: &Times) -> Result<Joint, MotionError> {
    check_len("q1", q0.len(), q1.len())?;
    let axes = q0
        .iter()
        .zip(q1)
        .map(|(&a, &b)| match shape {
            Shape::Quintic => quintic(a, b, times, 0.0, 0.0),
            Shape::Trapezoidal => trapezoidal(a, b, times, None).map(|(s, _, _)| s),
        })
        .collect::<Result<Vec<_>, MotionError>>()?;
    let t = match times {
        Times::Steps(n) => (0..*n).map(|k| k as Real).collect(),
        Times::At(t) => t.clone(),
    };
    Ok(rows(t, &axes))
}

/// Per-axis samples to one row per sample.
fn rows(t: Vec<Real>, axes: &[Scalar]) -> Joint {
    let pick = |f: fn(&Scalar) -> &Vec<Real>| -> Vec<Vec<Real>> {
        (0..t.len())
            .map(|k| axes.iter().map(|a| f(a)[k]).collect())
            .collect()
    };
    Joint {
        q: pick(|a| &a.q),
        qd: pick(|a| &a.qd),
        qdd: pick(|a| &a.qdd),
        t,
    }
}

/// A sampled Cartesian trajectory: poses and the TCP's linear and angular velocity and
/// acceleration in the world (per second, or per step for a number of steps).
#[derive(Debug, Clone, PartialEq)]
pub struct Cartesian {
    pub t: Vec<Real>,
    /// The path parameter s ∈ [0, 1] and its derivatives.
    pub s: Vec<Real>,
    pub sd: Vec<Real>,
    pub sdd: Vec<Real>,
    pub pose: Vec<Pose>,
    /// Linear velocity (m/s) and acceleration (m/s²) of the frame origin.
    pub velocity: Vec<Vec3>,
    pub acceleration: Vec<Vec3>,
    /// Angular velocity (rad/s) and acceleration (rad/s²), world axes.
    pub angular_velocity: Vec<Vec3>,
    pub angular_acceleration: Vec<Vec3>,
}

/// RTB `ctraj(T0, T1, t)`: the straight line from `T0` to `T1` (orientation by slerp) with
/// `s(t)` a trapezoid from 0 to 1: over the steps `0 … n−1` for a number of steps, over
/// `t/max(t)` for a time vector (as the toolbox does; the derivatives are then per unit of
/// normalised time, divided here by `max(t)` to give per-second values).
pub fn ctraj(start: &Pose, end: &Pose, times: &Times) -> Result<Cartesian, MotionError> {
    let (s_traj, scale, t) = match times {
        Times::Steps(n) => {
            let (s, _, _) = trapezoidal(0.0, 1.0, times, None)?;
            (s, 1.0, (0..*n).map(|k| k as Real).collect::<Vec<_>>())
        }
        Times::At(t) => {
            let tf = check_times(t)?;
            let normalised: Vec<Real> = t.iter().map(|x| x / tf).collect();
            let (s, _, _) = trapezoidal(0.0, 1.0, &Times::At(normalised), None)?;
            (s, tf, t.clone())
        }
    };
    let path = super::LinPath::new(*start, *end);
    let dp = pose_translation(end) - pose_translation(start);
    let w = path.angular_rate();
    let n = t.len();
    let mut out = Cartesian {
        t,
        s: Vec::with_capacity(n),
        sd: Vec::with_capacity(n),
        sdd: Vec::with_capacity(n),
        pose: Vec::with_capacity(n),
        velocity: Vec::with_capacity(n),
        acceleration: Vec::with_capacity(n),
        angular_velocity: Vec::with_capacity(n),
        angular_acceleration: Vec::with_capacity(n),
    };
    for k in 0..n {
        let s = s_traj.q[k];
        let sd = s_traj.qd[k] / scale;
        let sdd = s_traj.qdd[k] / (scale * scale);
        out.s.push(s);
        out.sd.push(sd);
        out.sdd.push(sdd);
        out.pose.push(path.at(s));
        out.velocity.push(dp * sd);
        out.acceleration.push(dp * sdd);
        out.angular_velocity.push(w * sd);
        out.angular_acceleration.push(w * sdd);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_times_are_errors_that_say_why() {
        let e = |t: &Times| {
            jtraj(&[0.0], &[1.0], t, None, None)
                .unwrap_err()
                .to_string()
        };
        assert!(
            e(&Times::Steps(1)).contains("at least 2"),
            "{}",
            e(&Times::Steps(1))
        );
        assert!(e(&Times::At(vec![])).contains("empty"));
        assert!(e(&Times::At(vec![0.0, 2.0, 1.0])).contains("must not decrease"));
        assert!(e(&Times::At(vec![0.0, Real::NAN])).contains("finite"));
        assert!(e(&Times::At(vec![0.0, 0.0])).contains("positive duration"));
        let m = jtraj(&[0.0, 1.0], &[1.0], &Times::Steps(3), None, None).unwrap_err();
        assert_eq!(m.to_string(), "q1 has 1 values, expected 2 (one per axis)");
    }
}
