//! Cartesian paths parameterised by s ∈ [0, 1]: the straight line ([`LinPath`], LIN) and the
//! circular arc through an intermediate point ([`CircPath`], CIRC). Positions follow the
//! geometry proportionally to s (constant speed along the path for constant s'), orientations
//! are slerped from the start to the end orientation along the shortest rotation, also
//! proportionally to s. A time profile of s (see [`Profile`](super::Profile)) and
//! [`path_limits`] turn a path into a motion.
//!
//! Both paths return the given start and end poses exactly at s = 0 and s = 1, and clamp s
//! to [0, 1].

use super::{check_distance, check_limit, MotionError};
use crate::math::{
    pose_from_parts, pose_rotation, pose_translation, quat_from_rotation, quat_to_wxyz,
    rotation_from_quat, slerp, Pose, Quaternion, Real, Vec3, PI,
};

/// Points closer than this (m) are coincident for [`CircPath::through`]; the via point is
/// collinear when its distance from the line start–end is below this times the longer chord.
pub const POINT_TOLERANCE: Real = 1e-9;

/// The rotation angle (rad, in [0, π]) between two orientations, the shortest way round:
/// `4·atan2(|a − b|, |a + b|)` for unit quaternions in the same hemisphere.
fn rotation_angle(a: &Quaternion, b: &Quaternion) -> Real {
    let (a, mut b) = (quat_to_wxyz(a), quat_to_wxyz(b));
    let dot: Real = a.iter().zip(&b).map(|(x, y)| x * y).sum();
    if dot < 0.0 {
        b = b.map(|x| -x);
    }
    let diff: Real = a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum();
    let sum: Real = a.iter().zip(&b).map(|(x, y)| (x + y).powi(2)).sum();
    4.0 * diff.sqrt().atan2(sum.sqrt())
}

/// The straight line from one pose to another (LIN).
#[derive(Debug, Clone, PartialEq)]
pub struct LinPath {
    start: Pose,
    end: Pose,
    q_start: Quaternion,
    q_end: Quaternion,
    length: Real,
    angle: Real,
}

impl LinPath {
    /// The line from `start` to `end`; orientation by slerp along the shortest rotation.
    pub fn new(start: Pose, end: Pose) -> LinPath {
        let q_start = quat_from_rotation(&pose_rotation(&start));
        let q_end = quat_from_rotation(&pose_rotation(&end));
        LinPath {
            length: (pose_translation(&end) - pose_translation(&start)).norm(),
            angle: rotation_angle(&q_start, &q_end),
            start,
            end,
            q_start,
            q_end,
        }
    }

    /// The pose at `s` (clamped to [0, 1]): `(1 − s)·p0 + s·p1`, `slerp(R0, R1, s)`.
    pub fn at(&self, s: Real) -> Pose {
        if s <= 0.0 {
            return self.start;
        }
        if s >= 1.0 {
            return self.end;
        }
        let p = pose_translation(&self.start) * (1.0 - s) + pose_translation(&self.end) * s;
        let q = slerp(&self.q_start, &self.q_end, s);
        pose_from_parts(rotation_from_quat(&q), p)
    }

    /// Length of the line in metres.
    pub fn length(&self) -> Real {
        self.length
    }

    /// Rotation angle from the start to the end orientation in radians, in [0, π].
    pub fn angle(&self) -> Real {
        self.angle
    }

    /// The start pose (s = 0).
    pub fn start(&self) -> &Pose {
        &self.start
    }

    /// The end pose (s = 1).
    pub fn end(&self) -> &Pose {
        &self.end
    }

    /// The TCP's linear velocity per unit s (m): constant, `p1 − p0`.
    pub fn linear_rate(&self) -> Vec3 {
        pose_translation(&self.end) - pose_translation(&self.start)
    }

    /// The angular velocity per unit s (rad, world axes) of the slerp: constant along the
    /// line (see [`slerp_rate`]).
    pub fn angular_rate(&self) -> Vec3 {
        slerp_rate(&self.q_start, &self.q_end)
    }
}

/// The world angular velocity per unit s of `slerp(q0, q1, s)` (shortest rotation): with
/// `q0* ⊗ q1 = (cos θ/2, sin θ/2 · k)` taken in the hemisphere slerp uses (its scalar part
/// is the 4-D dot product, made ≥ 0), `slerp = q0 ⊗ (q0* ⊗ q1)^s`, so the body rate is `k θ`
/// and the world rate `R0 · k θ`, the same at every s.
fn slerp_rate(q0: &Quaternion, q1: &Quaternion) -> Vec3 {
    let rel = q0.inverse() * q1;
    let (mut w, mut v) = (rel.w, Vec3::new(rel.i, rel.j, rel.k));
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    let sin_half = v.norm();
    if sin_half < 1e-300 {
        return Vec3::zeros();
    }
    let theta = 2.0 * sin_half.atan2(w);
    q0.transform_vector(&(v / sin_half * theta))
}

/// The circular arc from a start pose through a via point to an end pose (CIRC).
#[derive(Debug, Clone, PartialEq)]
pub struct CircPath {
    start: Pose,
    end: Pose,
    q_start: Quaternion,
    q_end: Quaternion,
    centre: Vec3,
    radius: Real,
    /// Unit normal of the circle's plane; the arc turns positively (right-handed) about it.
    normal: Vec3,
    /// Unit vector from the centre to the start point.
    e1: Vec3,
    /// `normal × e1`: the direction of travel at the start.
    e2: Vec3,
    sweep: Real,
    via_angle: Real,
    angle: Real,
}

impl CircPath {
    /// The arc from `start` through the point `via` to `end` (the via's orientation, if it is
    /// a pose, plays no part: pass `pose_translation(&via)`). The orientation is slerped from
    /// the start to the end orientation. Coincident points (closer than [`POINT_TOLERANCE`])
    /// and collinear points are errors naming the points and their distances.
    pub fn through(start: Pose, via: Vec3, end: Pose) -> Result<CircPath, MotionError> {
        let p1 = pose_translation(&start);
        let p3 = pose_translation(&end);
        let a = via - p1;
        let b = p3 - p1;
        let (start_via, via_end, start_end) = (a.norm(), (p3 - via).norm(), b.norm());
        for (first, second, distance) in [
            ("start", "via", start_via),
            ("via", "end", via_end),
            ("start", "end", start_end),
        ] {
            // NaN (a non-finite pose) counts as coincident too.
            if distance.is_nan() || distance < POINT_TOLERANCE {
                return Err(MotionError::CoincidentPoints {
                    first,
                    second,
                    distance,
                });
            }
        }
        let axb = a.cross(&b);
        let deviation = axb.norm() / start_end;
        if deviation <= POINT_TOLERANCE * start_via.max(start_end) {
            return Err(MotionError::CollinearPoints {
                deviation,
                start_via,
                via_end,
                start_end,
            });
        }
        // Circumcentre of the triangle (start, via, end), relative to start.
        let centre = p1
            + (b * a.norm_squared() - a * b.norm_squared()).cross(&axb)
                * (0.5 / axb.norm_squared());
        let radius = (p1 - centre).norm();
        // start → via → end turns positively about a × b.
        let normal = axb.normalize();
        let e1 = (p1 - centre) / radius;
        let e2 = normal.cross(&e1);
        let angle_of = |p: Vec3| {
            let r = p - centre;
            r.dot(&e2).atan2(r.dot(&e1)).rem_euclid(2.0 * PI)
        };
        let q_start = quat_from_rotation(&pose_rotation(&start));
        let q_end = quat_from_rotation(&pose_rotation(&end));
        Ok(CircPath {
            sweep: angle_of(p3),
            via_angle: angle_of(via),
            angle: rotation_angle(&q_start, &q_end),
            start,
            end,
            q_start,
            q_end,
            centre,
            radius,
            normal,
            e1,
            e2,
        })
    }

    /// The pose at `s` (clamped to [0, 1]): at the arc angle `s·sweep` from the start,
    /// orientation `slerp(R0, R1, s)`.
    pub fn at(&self, s: Real) -> Pose {
        if s <= 0.0 {
            return self.start;
        }
        if s >= 1.0 {
            return self.end;
        }
        let (sin, cos) = (s * self.sweep).sin_cos();
        let p = self.centre + (self.e1 * cos + self.e2 * sin) * self.radius;
        let q = slerp(&self.q_start, &self.q_end, s);
        pose_from_parts(rotation_from_quat(&q), p)
    }

    /// Arc length in metres, `radius · sweep`.
    pub fn length(&self) -> Real {
        self.radius * self.sweep
    }

    /// Rotation angle from the start to the end orientation in radians, in [0, π].
    pub fn angle(&self) -> Real {
        self.angle
    }

    /// Centre of the circle.
    pub fn centre(&self) -> Vec3 {
        self.centre
    }

    /// Radius of the circle in metres.
    pub fn radius(&self) -> Real {
        self.radius
    }

    /// Unit normal of the circle's plane; the arc runs counter-clockwise about it.
    pub fn normal(&self) -> Vec3 {
        self.normal
    }

    /// Angle swept from start to end about the normal, in (0, 2π).
    pub fn sweep(&self) -> Real {
        self.sweep
    }

    /// The parameter s at which the arc passes the via point, in (0, 1).
    pub fn s_via(&self) -> Real {
        self.via_angle / self.sweep
    }

    /// The TCP's first and second derivative with respect to s at `s` (m): tangent
    /// `r·φ·(−sin(φs)·e1 + cos(φs)·e2)` and centripetal `−r·φ²·(cos(φs)·e1 + sin(φs)·e2)`,
    /// φ the sweep.
    pub fn linear_rates(&self, s: Real) -> (Vec3, Vec3) {
        let s = s.clamp(0.0, 1.0);
        let (sin, cos) = (s * self.sweep).sin_cos();
        let (r, phi) = (self.radius, self.sweep);
        (
            (self.e2 * cos - self.e1 * sin) * (r * phi),
            (self.e1 * cos + self.e2 * sin) * (-r * phi * phi),
        )
    }

    /// The angular velocity per unit s (rad, world axes) of the orientation's slerp.
    pub fn angular_rate(&self) -> Vec3 {
        slerp_rate(&self.q_start, &self.q_end)
    }

    /// The start pose (s = 0).
    pub fn start(&self) -> &Pose {
        &self.start
    }

    /// The end pose (s = 1).
    pub fn end(&self) -> &Pose {
        &self.end
    }
}

/// Limits `(v_s, a_s)` of the path parameter s ∈ [0, 1] of a path with `length` (m) and
/// rotation `angle` (rad) such that the Cartesian speed stays ≤ `v_lin` (m/s), the linear
/// acceleration ≤ `a_lin` (m/s²), the rotational speed ≤ `w_rot` (rad/s) and the rotational
/// acceleration ≤ `a_rot` (rad/s²): `v_s = min(v_lin/length, w_rot/angle)` and likewise for
/// `a_s`. A part of length (or angle) 0 imposes nothing, so a pure rotation is limited by its
/// rotational part alone; a path that neither moves nor turns gives `(∞, ∞)`, which the caller
/// should treat as "nothing to do".
pub fn path_limits(
    length: Real,
    angle: Real,
    v_lin: Real,
    a_lin: Real,
    w_rot: Real,
    a_rot: Real,
) -> Result<(Real, Real), MotionError> {
    let length = check_distance(length)?;
    let angle = check_distance(angle)?;
    let v_lin = check_limit("linear speed limit", v_lin)?;
    let a_lin = check_limit("linear acceleration limit", a_lin)?;
    let w_rot = check_limit("rotational speed limit", w_rot)?;
    let a_rot = check_limit("rotational acceleration limit", a_rot)?;
    let (mut v_s, mut a_s) = (Real::INFINITY, Real::INFINITY);
    if length > 0.0 {
        v_s = v_s.min(v_lin / length);
        a_s = a_s.min(a_lin / length);
    }
    if angle > 0.0 {
        v_s = v_s.min(w_rot / angle);
        a_s = a_s.min(a_rot / angle);
    }
    Ok((v_s, a_s))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{rot_z, translation};

    #[test]
    fn rotation_angle_takes_the_short_way() {
        let a = quat_from_rotation(&rot_z(0.1));
        let b = quat_from_rotation(&rot_z(-0.3));
        assert!((rotation_angle(&a, &b) - 0.4).abs() < 1e-15);
        let c = quat_from_rotation(&rot_z(PI - 0.1));
        let d = quat_from_rotation(&rot_z(-PI + 0.1));
        assert!((rotation_angle(&c, &d) - 0.2).abs() < 1e-14);
    }

    #[test]
    fn quarter_circle_has_the_expected_geometry() {
        let via = Vec3::new(1.0 / 2f64.sqrt(), 1.0 / 2f64.sqrt(), 0.0);
        let c =
            CircPath::through(translation(1.0, 0.0, 0.0), via, translation(0.0, 1.0, 0.0)).unwrap();
        assert!(c.centre().norm() < 1e-15);
        assert!((c.radius() - 1.0).abs() < 1e-15);
        assert!((c.sweep() - PI / 2.0).abs() < 1e-15);
        assert!((c.normal() - Vec3::z()).norm() < 1e-15);
        assert!((c.s_via() - 0.5).abs() < 1e-15);
    }

    #[test]
    fn degenerate_circles_say_which_points() {
        let p = translation(1.0, 0.0, 0.0);
        let e = CircPath::through(p, Vec3::new(1.0, 0.0, 0.0), translation(0.0, 1.0, 0.0));
        assert_eq!(
            e.unwrap_err().to_string(),
            "circle points start and via coincide (distance 0.000e0 m)"
        );
        let e = CircPath::through(p, Vec3::new(2.0, 0.0, 0.0), translation(3.0, 0.0, 0.0));
        assert!(matches!(e, Err(MotionError::CollinearPoints { .. })));
    }

    #[test]
    fn path_limits_take_the_tighter_part() {
        assert_eq!(path_limits(2.0, 0.5, 1.0, 4.0, 1.0, 1.0), Ok((0.5, 2.0)));
        assert_eq!(path_limits(0.0, 0.5, 1.0, 4.0, 1.0, 1.0), Ok((2.0, 2.0)));
        assert_eq!(
            path_limits(0.0, 0.0, 1.0, 1.0, 1.0, 1.0),
            Ok((Real::INFINITY, Real::INFINITY))
        );
    }
}
