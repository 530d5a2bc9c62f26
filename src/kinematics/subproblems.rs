//! Paden–Kahan subproblems: the geometric building blocks of the analytic IK solvers.
//!
//! Rotations are about unit axes through the origin; callers subtract a point on the axis
//! first. Each solver returns its roots and, where no exact root exists, says so (the
//! caller reports the target unreachable). Notation follows Elias & Wen, *IK-Geo: Unified
//! robot inverse kinematics using subproblem decomposition* (2022):
//!
//! * SP1: θ with `R(k, θ) p1 = p2`
//! * SP2: θ1, θ2 with `R(k1, θ1) p1 = R(k2, θ2) p2`
//! * SP3: θ with `‖R(k, θ) p1 − p2‖ = d`
//! * SP4: θ with `hᵀ R(k, θ) p = d`
//!
//! The solvers exist twice: returning angles (`sp1`, `sp3`, ...) and returning [`Rotor`]s,
//! `(cos θ, sin θ)` pairs (`sp1_rotor`, `sp3_rotors`, ...). The analytic IK chains
//! subproblems: each intermediate angle is only ever used to rotate vectors, so keeping it
//! as a rotor skips a sin/cos per use and an atan2/acos per root; only the joint values
//! that are reported are turned into angles, once each.

use crate::math::{atan2, Real, Vec3};

/// A rotation angle θ held as `(cos θ, sin θ)` (unit length): applying, inverting and
/// solving for rotations needs no trigonometric call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotor {
    pub c: Real,
    pub s: Real,
}

impl Rotor {
    /// θ = 0.
    pub const IDENTITY: Rotor = Rotor { c: 1.0, s: 0.0 };

    /// The rotor of angle `theta` (rad).
    #[inline]
    pub fn of(theta: Real) -> Rotor {
        let (s, c) = theta.sin_cos();
        Rotor { c, s }
    }

    /// The angle in [−π, π].
    #[inline]
    pub fn angle(self) -> Real {
        atan2(self.s, self.c)
    }

    /// −θ.
    #[inline]
    pub fn inv(self) -> Rotor {
        Rotor {
            c: self.c,
            s: -self.s,
        }
    }

    /// The unit rotor along `(x, y)` = (r cos θ, r sin θ); θ = 0 when both are 0 (as atan2).
    #[inline]
    fn from_xy(x: Real, y: Real) -> Rotor {
        let r2 = x * x + y * y;
        if r2 > 0.0 {
            let inv = 1.0 / r2.sqrt();
            Rotor {
                c: x * inv,
                s: y * inv,
            }
        } else {
            Rotor::IDENTITY
        }
    }
}

/// Roots of `a cos θ + b sin θ = c`: none, one (tangent, or degenerate 0 = 0 → θ = 0) or two.
/// Also returns the excess `|c| − hypot(a, b)` (> 0 when there is no root).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Roots {
    pub n: usize,
    pub theta: [Real; 2],
    /// How far the equation is from having a root (0 when it has one).
    pub excess: Real,
}

/// Relative tolerance within which a tangent (double) root is accepted.
const TANGENT_TOL: Real = 1e-10;

/// Solves `a cos θ + b sin θ = c`.
pub fn trig_roots(a: Real, b: Real, c: Real) -> Roots {
    let r = a.hypot(b);
    if r < 1e-14 {
        // Every θ satisfies 0 = c when c = 0: a singular family; the lecture's choice θ = 0.
        return if c.abs() < 1e-12 {
            Roots {
                n: 1,
                theta: [0.0, 0.0],
                excess: 0.0,
            }
        } else {
            Roots {
                n: 0,
                theta: [0.0, 0.0],
                excess: c.abs(),
            }
        };
    }
    let phi = atan2(b, a);
    let ratio = c / r;
    if ratio.abs() > 1.0 + TANGENT_TOL {
        return Roots {
            n: 0,
            theta: [phi, phi],
            excess: c.abs() - r,
        };
    }
    let delta = ratio.clamp(-1.0, 1.0).acos();
    if delta < 1e-12 {
        Roots {
            n: 1,
            theta: [phi, phi],
            excess: 0.0,
        }
    } else {
        Roots {
            n: 2,
            theta: [phi + delta, phi - delta],
            excess: 0.0,
        }
    }
}

/// Roots of `a cos θ + b sin θ = c` as rotors, the same roots as [`trig_roots`] without
/// trigonometric calls: with `r = hypot(a, b)`, θ = φ ± δ where `(cos φ, sin φ) = (a, b) / r`
/// and `cos δ = c / r`, `sin δ = √(1 − (c/r)²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorRoots {
    pub n: usize,
    pub rotors: [Rotor; 2],
    /// How far the equation is from having a root (0 when it has one).
    pub excess: Real,
}

/// Solves `a cos θ + b sin θ = c` for rotors (see [`RotorRoots`]).
pub fn trig_rotors(a: Real, b: Real, c: Real) -> RotorRoots {
    let none = |excess| RotorRoots {
        n: 0,
        rotors: [Rotor::IDENTITY; 2],
        excess,
    };
    // √(a² + b²) without hypot's library call: a and b are products of lengths of a
    // robot (metres²), far from overflow or underflow.
    let r = (a * a + b * b).sqrt();
    if r < 1e-14 {
        // Every θ satisfies 0 = c when c = 0: a singular family; the lecture's choice θ = 0.
        return if c.abs() < 1e-12 {
            RotorRoots {
                n: 1,
                rotors: [Rotor::IDENTITY; 2],
                excess: 0.0,
            }
        } else {
            none(c.abs())
        };
    }
    let ratio = c / r;
    if ratio.abs() > 1.0 + TANGENT_TOL {
        return none(c.abs() - r);
    }
    let (cp, sp) = (a / r, b / r);
    let cd = ratio.clamp(-1.0, 1.0);
    if cd == 1.0 {
        // δ = acos(1) = 0: a tangent (double) root.
        let phi = Rotor { c: cp, s: sp };
        return RotorRoots {
            n: 1,
            rotors: [phi; 2],
            excess: 0.0,
        };
    }
    let sd = ((1.0 - cd) * (1.0 + cd)).sqrt();
    RotorRoots {
        n: 2,
        rotors: [
            Rotor {
                c: cp * cd - sp * sd,
                s: sp * cd + cp * sd,
            },
            Rotor {
                c: cp * cd + sp * sd,
                s: sp * cd - cp * sd,
            },
        ],
        excess: 0.0,
    }
}

/// SP3 of a fixed pair of vectors, `‖R(k, θ) p1 − p2‖ = d` with only `d` changing between
/// solves (the elbow of a 6R arm): `a cos θ + b sin θ = c0 − d²/2` where `a`, `b`, `c0`
/// and the phase `φ = atan2(b, a)` are computed once, so a solve costs one square root and
/// one `atan2` (δ) for both roots θ = φ ± δ. Same roots, order and tolerances as
/// [`sp3_rotors`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sp3Fixed {
    r: Real,
    phase: Rotor,
    phase_angle: Real,
    c0: Real,
}

/// Roots of [`Sp3Fixed::solve`]: rotors with their angles (`angles[i]` is `rotors[i]`'s
/// angle, not wrapped: in (−2π, 2π]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleRoots {
    pub n: usize,
    pub rotors: [Rotor; 2],
    pub angles: [Real; 2],
    /// How far the equation is from having a root (0 when it has one).
    pub excess: Real,
}

impl Sp3Fixed {
    /// The equation of `‖R(k, θ) p1 − p2‖ = d` for unit `k`.
    pub fn new(k: &Vec3, p1: &Vec3, p2: &Vec3) -> Sp3Fixed {
        let (a, b, c0) = sp3_coefficients(k, p1, p2, 0.0);
        let r = a.hypot(b);
        let phase = if r > 0.0 {
            Rotor { c: a / r, s: b / r }
        } else {
            Rotor::IDENTITY
        };
        Sp3Fixed {
            r,
            phase,
            phase_angle: phase.angle(),
            c0,
        }
    }

    /// The roots θ for the squared distance `d2 = d²`.
    pub fn solve(&self, d2: Real) -> AngleRoots {
        let c = self.c0 - 0.5 * d2;
        let none = |excess| AngleRoots {
            n: 0,
            rotors: [Rotor::IDENTITY; 2],
            angles: [0.0; 2],
            excess,
        };
        let r = self.r;
        if r < 1e-14 {
            // As trig_rotors: every θ when 0 = c (θ = 0 chosen), else none.
            return if c.abs() < 1e-12 {
                AngleRoots {
                    n: 1,
                    rotors: [Rotor::IDENTITY; 2],
                    angles: [0.0; 2],
                    excess: 0.0,
                }
            } else {
                none(c.abs())
            };
        }
        let ratio = c / r;
        if ratio.abs() > 1.0 + TANGENT_TOL {
            return none(c.abs() - r);
        }
        let (cp, sp) = (self.phase.c, self.phase.s);
        let cd = ratio.clamp(-1.0, 1.0);
        if cd == 1.0 {
            return AngleRoots {
                n: 1,
                rotors: [self.phase; 2],
                angles: [self.phase_angle; 2],
                excess: 0.0,
            };
        }
        let sd = ((1.0 - cd) * (1.0 + cd)).sqrt();
        let delta = atan2(sd, cd);
        AngleRoots {
            n: 2,
            rotors: [
                Rotor {
                    c: cp * cd - sp * sd,
                    s: sp * cd + cp * sd,
                },
                Rotor {
                    c: cp * cd + sp * sd,
                    s: sp * cd - cp * sd,
                },
            ],
            angles: [self.phase_angle + delta, self.phase_angle - delta],
            excess: 0.0,
        }
    }
}

/// Rotates `p` about unit axis `k` by θ (Rodrigues).
#[inline]
pub fn rotate(k: &Vec3, theta: Real, p: &Vec3) -> Vec3 {
    rotate_by(k, Rotor::of(theta), p)
}

/// Rotates `p` about unit axis `k` by the rotor `r` (Rodrigues).
#[inline]
pub fn rotate_by(k: &Vec3, r: Rotor, p: &Vec3) -> Vec3 {
    p * r.c + k.cross(p) * r.s + k * (k.dot(p) * (1.0 - r.c))
}

/// SP1 as a rotor: the rotation that best turns `p1` onto `p2` about `k` (see [`sp1`]).
#[inline]
pub fn sp1_rotor(k: &Vec3, p1: &Vec3, p2: &Vec3) -> Rotor {
    let a = p1 - k * k.dot(p1);
    let b = p2 - k * k.dot(p2);
    Rotor::from_xy(a.dot(&b), k.dot(&a.cross(&b)))
}

/// SP3 as rotors: θ with `‖R(k, θ) p1 − p2‖ = d`.
pub fn sp3_rotors(k: &Vec3, p1: &Vec3, p2: &Vec3, d: Real) -> RotorRoots {
    let (a, b, c) = sp3_coefficients(k, p1, p2, d);
    trig_rotors(a, b, c)
}

/// SP4 as rotors: θ with `hᵀ R(k, θ) p = d`.
pub fn sp4_rotors(h: &Vec3, k: &Vec3, p: &Vec3, d: Real) -> RotorRoots {
    let (a, b, c) = sp4_coefficients(h, k, p, d);
    trig_rotors(a, b, c)
}

/// SP2 as rotors: (θ1, θ2) with `R(k1, θ1) p1 = R(k2, θ2) p2` (see [`sp2`]).
pub fn sp2_rotors(k1: &Vec3, k2: &Vec3, p1: &Vec3, p2: &Vec3) -> (usize, [(Rotor, Rotor); 2]) {
    sp2_with(
        k1,
        k2,
        p1,
        p2,
        sp1_rotor,
        (Rotor::IDENTITY, Rotor::IDENTITY),
    )
}

/// SP1: the θ that best rotates `p1` onto `p2` about `k` (exact when their components
/// along k and their distances from k agree). Degenerate (p1 on the axis) gives 0.
pub fn sp1(k: &Vec3, p1: &Vec3, p2: &Vec3) -> Real {
    let a = p1 - k * k.dot(p1);
    let b = p2 - k * k.dot(p2);
    atan2(k.dot(&a.cross(&b)), a.dot(&b))
}

/// SP3: θ with `‖R(k, θ) p1 − p2‖ = d`.
pub fn sp3(k: &Vec3, p1: &Vec3, p2: &Vec3, d: Real) -> Roots {
    let (a, b, c) = sp3_coefficients(k, p1, p2, d);
    trig_roots(a, b, c)
}

/// SP3 as `a cos θ + b sin θ = c`.
#[inline]
fn sp3_coefficients(k: &Vec3, p1: &Vec3, p2: &Vec3, d: Real) -> (Real, Real, Real) {
    let kp1 = k.dot(p1);
    let perp = p1 - k * kp1;
    let a = p2.dot(&perp);
    let b = p2.dot(&k.cross(p1));
    let c = 0.5 * (p1.norm_squared() + p2.norm_squared() - d * d) - kp1 * k.dot(p2);
    (a, b, c)
}

/// SP4: θ with `hᵀ R(k, θ) p = d`.
pub fn sp4(h: &Vec3, k: &Vec3, p: &Vec3, d: Real) -> Roots {
    let (a, b, c) = sp4_coefficients(h, k, p, d);
    trig_roots(a, b, c)
}

/// SP4 as `a cos θ + b sin θ = c`.
#[inline]
fn sp4_coefficients(h: &Vec3, k: &Vec3, p: &Vec3, d: Real) -> (Real, Real, Real) {
    let kp = k.dot(p);
    let perp = p - k * kp;
    let a = h.dot(&perp);
    let b = h.dot(&k.cross(p));
    let c = d - h.dot(k) * kp;
    (a, b, c)
}

/// SP2: (θ1, θ2) with `R(k1, θ1) p1 = R(k2, θ2) p2`, k1 and k2 not parallel and
/// |p1| = |p2|. Up to two solutions; `n = 0` when the cones do not meet.
pub fn sp2(k1: &Vec3, k2: &Vec3, p1: &Vec3, p2: &Vec3) -> (usize, [(Real, Real); 2]) {
    sp2_with(k1, k2, p1, p2, sp1, (0.0, 0.0))
}

/// SP2 with the final SP1s done by `sp1` (angles or rotors).
#[inline]
fn sp2_with<T: Copy>(
    k1: &Vec3,
    k2: &Vec3,
    p1: &Vec3,
    p2: &Vec3,
    sp1: impl Fn(&Vec3, &Vec3, &Vec3) -> T,
    zero: (T, T),
) -> (usize, [(T, T); 2]) {
    let k12 = k1.dot(k2);
    let den = k12 * k12 - 1.0;
    let (a1, a2) = (k1.dot(p1), k2.dot(p2));
    let alpha = (k12 * a2 - a1) / den;
    let beta = (k12 * a1 - a2) / den;
    let n = k1.cross(k2);
    let n2 = n.norm_squared();
    let g2 = (p1.norm_squared() - alpha * alpha - beta * beta - 2.0 * alpha * beta * k12) / n2;
    let base = k1 * alpha + k2 * beta;
    let scale = p1.norm_squared().max(1e-300);
    if g2 < -TANGENT_TOL * scale {
        return (0, [zero; 2]);
    }
    if g2 <= 1e-24 * scale {
        let x = base;
        return (1, [(sp1(k1, p1, &x), sp1(k2, p2, &x)); 2]);
    }
    let g = g2.sqrt();
    let mut out = [zero; 2];
    for (slot, sign) in out.iter_mut().zip([1.0, -1.0]) {
        let x = base + n * (g * sign);
        *slot = (sp1(k1, p1, &x), sp1(k2, p2, &x));
    }
    (2, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: Real, y: Real, z: Real) -> Vec3 {
        Vec3::new(x, y, z)
    }

    #[test]
    fn sp1_recovers_the_angle() {
        let k = v(1.0, 2.0, -0.5).normalize();
        let p = v(0.3, -1.0, 2.0);
        for t in [-3.0, -0.4, 0.0, 1.2, 3.1] {
            assert!((sp1(&k, &p, &rotate(&k, t, &p)) - t).abs() < 1e-12, "{t}");
        }
    }

    #[test]
    fn sp3_roots_meet_the_distance() {
        let k = v(0.0, 0.0, 1.0);
        let (p1, p2) = (v(1.0, 0.0, 0.2), v(0.5, 0.5, -0.1));
        let r = sp3(&k, &p1, &p2, 1.0);
        assert_eq!(r.n, 2);
        for t in r.theta {
            assert!(((rotate(&k, t, &p1) - p2).norm() - 1.0).abs() < 1e-12);
        }
        assert_eq!(sp3(&k, &p1, &p2, 5.0).n, 0);
    }

    #[test]
    fn sp4_roots_meet_the_projection() {
        let (h, k, p) = (v(0.0, 1.0, 0.0), v(0.0, 0.0, 1.0), v(1.0, 0.5, 0.3));
        let r = sp4(&h, &k, &p, 0.7);
        assert_eq!(r.n, 2);
        for t in r.theta {
            assert!((h.dot(&rotate(&k, t, &p)) - 0.7).abs() < 1e-12);
        }
    }

    #[test]
    fn sp2_solutions_rotate_onto_each_other() {
        let (k1, k2) = (v(0.0, 0.0, 1.0), v(0.0, 1.0, 0.0));
        let p1 = v(0.2, -0.3, 0.9).normalize();
        let p2 = rotate(&k2, -0.6, &rotate(&k1, 0.8, &p1));
        let (n, sols) = sp2(&k1, &k2, &p1, &p2);
        assert_eq!(n, 2);
        for (t1, t2) in &sols[..n] {
            assert!((rotate(&k1, *t1, &p1) - rotate(&k2, *t2, &p2)).norm() < 1e-12);
        }
        assert!(sols
            .iter()
            .any(|(a, b)| (a - 0.8).abs() < 1e-9 && (b - 0.6).abs() < 1e-9));
    }

    #[test]
    fn fixed_sp3_roots_meet_the_distance() {
        // The defining equation, checked with Rodrigues' formula, and the same roots in the
        // same order as the general SP3.
        let k = v(0.3, -0.2, 0.9).normalize();
        let (p1, p2) = (v(1.0, 0.4, 0.2), v(0.5, -0.7, -0.1));
        let fixed = Sp3Fixed::new(&k, &p1, &p2);
        let mut two = 0;
        for d in [0.4, 0.9, 1.3, 1.7, 2.5, 9.0] {
            let r = fixed.solve(d * d);
            let g = sp3_rotors(&k, &p1, &p2, d);
            assert_eq!(r.n, g.n, "{d}");
            two += (r.n == 2) as usize;
            assert!((r.excess - g.excess).abs() < 1e-12, "{d}");
            for i in 0..r.n {
                let t = r.angles[i];
                assert!(
                    ((rotate(&k, t, &p1) - p2).norm() - d).abs() < 1e-12,
                    "{d} {t}"
                );
                assert!((r.rotors[i].c - t.cos()).abs() < 1e-14);
                assert!((r.rotors[i].s - t.sin()).abs() < 1e-14);
                assert!((r.rotors[i].c - g.rotors[i].c).abs() < 1e-14);
                assert!((r.rotors[i].s - g.rotors[i].s).abs() < 1e-14);
            }
        }
        assert!(two >= 2, "only {two} distances with two roots");
    }

    #[test]
    fn rotor_roots_are_the_angle_roots() {
        for (a, b, c) in [
            (1.0, 0.5, 0.3),
            (-0.2, 0.9, -0.7),
            (0.3, -0.4, 0.5),  // tangent: c = hypot(a, b)
            (0.3, -0.4, -0.5), // tangent on the other side
            (0.0, 0.0, 0.0),
            (1.0, 1.0, 3.0),
        ] {
            let (r, t) = (trig_rotors(a, b, c), trig_roots(a, b, c));
            assert_eq!(r.n, t.n, "{a} {b} {c}");
            assert_eq!(r.excess, t.excess);
            for (rot, th) in r.rotors.iter().zip(&t.theta).take(r.n) {
                assert!((rot.c - th.cos()).abs() < 1e-15 && (rot.s - th.sin()).abs() < 1e-15);
            }
        }
        let k = v(1.0, 2.0, -0.5).normalize();
        let (p1, p2) = (v(0.3, -1.0, 2.0), rotate(&k, 1.2, &v(0.3, -1.0, 2.0)));
        assert!((sp1_rotor(&k, &p1, &p2).angle() - sp1(&k, &p1, &p2)).abs() < 1e-15);
    }
}
