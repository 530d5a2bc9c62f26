//! Unit quaternions q = (w, x, y, z) = (cos θ/2, sin θ/2 · e), lecture 2.3.2.3.
//!
//! q and −q describe the same rotation; [`slerp`] applies the lecture's hemisphere check
//! (negate one quaternion when q₁ᵀq₂ < 0) so that it always takes the shortest path.
//!
//! Quaternions computed from a rotation, and slerp results, are *canonical*: w ≥ 0, and for
//! w = 0 the first non-zero of x, y, z positive — what SciPy's `as_quat(canonical=True)` and
//! the Robotics Toolbox's `r2q` return. Only the sign of the output is chosen; the hemisphere
//! check still decides the interpolation path, so canonical output does not change it.

use super::{MathError, Real, Rotation, Vec3};

/// A unit quaternion (stored as x, y, z, w by nalgebra; always read and written as w, x, y, z here).
pub type Quaternion = nalgebra::UnitQuaternion<Real>;

/// Quaternion from (w, x, y, z); normalised. Zero length or non-finite input is an error.
pub fn quat_from_wxyz(w: Real, x: Real, y: Real, z: Real) -> Result<Quaternion, MathError> {
    let q = nalgebra::Quaternion::new(w, x, y, z);
    if !q.coords.iter().all(|c| c.is_finite()) {
        return Err(MathError::NotFinite { what: "quaternion" });
    }
    if q.norm() < 1e-12 {
        return Err(MathError::ZeroQuaternion);
    }
    Ok(Quaternion::from_quaternion(q))
}

/// The components (w, x, y, z).
pub fn quat_to_wxyz(q: &Quaternion) -> [Real; 4] {
    [q.w, q.i, q.j, q.k]
}

/// Quaternion of a rotation matrix (numerically robust branch selection, as Shepperd),
/// canonical ([`canonical`]).
pub fn quat_from_rotation(r: &Rotation) -> Quaternion {
    canonical(&Quaternion::from_rotation_matrix(r))
}

/// The one of q and −q with w > 0; for w = 0 the one whose first non-zero of (x, y, z) is
/// positive (SciPy's canonical form).
pub fn canonical(q: &Quaternion) -> Quaternion {
    let [w, x, y, z] = quat_to_wxyz(q);
    let first = [w, x, y, z].into_iter().find(|c| *c != 0.0).unwrap_or(1.0);
    if first < 0.0 {
        Quaternion::new_unchecked(-q.into_inner())
    } else {
        *q
    }
}

/// Rotation matrix of a unit quaternion.
pub fn rotation_from_quat(q: &Quaternion) -> Rotation {
    q.to_rotation_matrix()
}

/// Quaternion of a rotation by `angle` about `axis` (normalised; zero length is an error).
pub fn quat_from_axis_angle(axis: &Vec3, angle: Real) -> Result<Quaternion, MathError> {
    let n = axis.norm();
    if !(n.is_finite() && angle.is_finite()) {
        return Err(MathError::NotFinite { what: "axis-angle" });
    }
    if n < 1e-12 {
        return Err(MathError::ZeroAxis);
    }
    let (s, c) = (angle / 2.0).sin_cos();
    let e = axis / n * s;
    quat_from_wxyz(c, e.x, e.y, e.z)
}

/// Whether two unit quaternions describe the same rotation within `tol`, treating q and −q
/// as equal.
pub fn same_rotation(a: &Quaternion, b: &Quaternion, tol: Real) -> bool {
    let (a, b) = (a.as_ref().coords, b.as_ref().coords);
    (a - b).norm().min((a + b).norm()) <= tol
}

/// Spherical linear interpolation from `q1` (t = 0) to `q2` (t = 1) along the shortest
/// path: if q₁ᵀq₂ < 0, q₂ is negated first (the lecture's hemisphere check). The result is
/// canonical ([`canonical`]).
pub fn slerp(q1: &Quaternion, q2: &Quaternion, t: Real) -> Quaternion {
    let a = q1.as_ref().coords;
    let mut b = q2.as_ref().coords;
    let mut dot = a.dot(&b);
    if dot < 0.0 {
        b = -b;
        dot = -dot;
    }
    let c = if dot > 1.0 - 1e-12 {
        // Nearly identical: linear interpolation is exact to rounding here.
        a * (1.0 - t) + b * t
    } else {
        let theta = dot.min(1.0).acos();
        let s = theta.sin();
        a * (((1.0 - t) * theta).sin() / s) + b * ((t * theta).sin() / s)
    };
    canonical(&Quaternion::new_normalize(nalgebra::Quaternion::from(c)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{rot_x, PI};

    #[test]
    fn quaternion_of_axis_angle_has_unit_length() {
        // The lecture's exercise: cos²(θ/2) + sin²(θ/2)|e|² = 1.
        let q = quat_from_axis_angle(&Vec3::new(1.0, 2.0, 3.0), 2.0).unwrap();
        let c = quat_to_wxyz(&q);
        let n2: Real = c.iter().map(|x| x * x).sum();
        assert!((n2 - 1.0).abs() < 1e-15);
    }

    #[test]
    fn negated_quaternion_is_the_same_rotation() {
        let q = quat_from_axis_angle(&Vec3::new(0.0, 1.0, 1.0), 0.7).unwrap();
        let [w, x, y, z] = quat_to_wxyz(&q);
        let m = quat_from_wxyz(-w, -x, -y, -z).unwrap();
        assert!(same_rotation(&q, &m, 1e-15));
        let d = rotation_from_quat(&q).matrix() - rotation_from_quat(&m).matrix();
        assert!(d.abs().max() < 1e-15);
    }

    #[test]
    fn slerp_takes_the_short_way_around() {
        let q1 = quat_from_axis_angle(&Vec3::x(), 0.1).unwrap();
        let q2 = quat_from_axis_angle(&Vec3::x(), 0.3).unwrap();
        let [w, x, y, z] = quat_to_wxyz(&q2);
        let q2n = quat_from_wxyz(-w, -x, -y, -z).unwrap();
        let mid = slerp(&q1, &q2n, 0.5);
        let r = rotation_from_quat(&mid);
        assert!((r.matrix() - rot_x(0.2).matrix()).abs().max() < 1e-14);
        let _ = PI;
    }

    #[test]
    fn quaternions_of_rotations_have_a_non_negative_w() {
        // Rz(270°) = Rz(−90°): (cos 135°, 0, 0, sin 135°) negated is (0.707, 0, 0, −0.707).
        let q = quat_from_rotation(&crate::math::rot_z(1.5 * PI));
        let [w, x, y, z] = quat_to_wxyz(&q);
        let h = 0.5f64.sqrt();
        assert!((w - h).abs() < 1e-15 && x == 0.0 && y == 0.0 && (z + h).abs() < 1e-15);
        let q = quat_from_rotation(&rot_x(PI));
        assert!(q.w >= 0.0 && (q.i.abs() - 1.0).abs() < 1e-15);
        // w = 0 exactly (180° about −y): the first non-zero component is made positive.
        let q = canonical(&quat_from_wxyz(0.0, 0.0, -1.0, 0.0).unwrap());
        assert_eq!(quat_to_wxyz(&q), [0.0, 0.0, 1.0, 0.0]);
    }

    #[test]
    fn slerp_output_is_canonical_without_changing_the_path() {
        // From Rz(170°) to Rz(−170°) the short way is 20° through 180°: at t = 0.75 the
        // rotation is Rz(185°) = Rz(−175°), whose quaternion has w < 0 before the sign choice.
        let q1 = quat_from_axis_angle(&Vec3::z(), 170f64.to_radians()).unwrap();
        let q2 = quat_from_axis_angle(&Vec3::z(), -170f64.to_radians()).unwrap();
        let q = slerp(&q1, &q2, 0.75);
        assert!(q.w >= 0.0);
        let r = rotation_from_quat(&q);
        let expect = crate::math::rot_z(185f64.to_radians());
        assert!((r.matrix() - expect.matrix()).abs().max() < 1e-14);
    }

    #[test]
    fn zero_quaternion_is_an_error() {
        assert_eq!(
            quat_from_wxyz(0.0, 0.0, 0.0, 0.0),
            Err(MathError::ZeroQuaternion)
        );
    }
}
