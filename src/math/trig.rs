//! A faster `atan2` for the closed-form IK's hot loop.
//!
//! glibc's `atan2` is correctly rounded, and that costs: it was about 37 % of a closed-form
//! 6R solve (20 calls per target), roughly 35–45 ns a call on the 2-core machine. This one
//! reduces to an angle in [0, π/8] and evaluates one polynomial, without branches but
//! for non-finite or zero arguments: about 14 ns, and within
//! 2 ulp of glibc's result over the tests' samples (see the tests below).
//!
//! The reduction: with `a = min(|y|, |x|)` and `b = max(|y|, |x|)`, `atan(a/b)` is
//! `atan(u)` with `u = a/b` when `a/b ≤ tan(π/8)`, else `π/4 + atan(u)` with
//! `u = (a − b)/(a + b)` (one division either way), so `|u| ≤ tan(π/8)`. Then
//! `atan(u) = u + u·z·P(z)` with `z = u²`, where `P` is the degree-10 Chebyshev interpolant of
//! `(atan(√z)/√z − 1)/z` on `[0, tan²(π/8)]`, computed with mpmath at 60 digits
//! (`mpmath.chebyfit(P, [0, tan(pi/8)**2], 11)`); its error in `atan(u)` is below 2.3e-18, far
//! under half an ulp of the result. The octant is undone with `π − r`, `π/2 − r` or `π/2 + r`,
//! each constant split into a double and its rounding error.

use super::Real;

/// Coefficients of `P(z)`, highest degree first (see the module doc).
const P: [Real; 11] = [
    -0.01917688711906226,
    0.03923165829558719,
    -0.0508544973794026,
    0.0585814891280221,
    -0.06664511447381948,
    0.07692183190826087,
    -0.09090904578123903,
    0.11111111015256361,
    -0.14285714284666542,
    0.1999999999999552,
    -0.3333333333333333,
];

/// tan(π/8) = √2 − 1.
const TAN_PI_8: Real = 0.414_213_562_373_095_03;
/// π/4, π/2 and π as doubles, and what the doubles of π/2 and π leave out.
const PI_4: Real = std::f64::consts::FRAC_PI_4;
const PI_2_HI: Real = std::f64::consts::FRAC_PI_2;
const PI_2_LO: Real = 6.123_233_995_736_766e-17;
const PI_HI: Real = std::f64::consts::PI;
const PI_LO: Real = 1.224_646_799_147_353_2e-16;

/// The octant's `atan2 = HI + SIGN·r + LO` by (|y| > |x|, x negative): r, π − r, π/2 − r
/// and π/2 + r (π − (π/2 − r) in one rounding), the constants split into a double and what
/// it leaves out. A table rather than branches: IK angles fall in every octant.
const OCTANT_HI: [Real; 4] = [0.0, PI_HI, PI_2_HI, PI_2_HI];
const OCTANT_LO: [Real; 4] = [0.0, PI_LO, PI_2_LO, PI_2_LO];
const OCTANT_SIGN: [Real; 4] = [1.0, -1.0, -1.0, 1.0];

/// `atan2(y, x)` in [−π, π], the same conventions as [`f64::atan2`] (signed zeros, the
/// quadrants, ±π for a negative `x` with a zero `y`); infinite or NaN arguments and
/// `x = y = 0` are handed to [`f64::atan2`]. Within 2 ulp of it elsewhere.
#[inline]
pub fn atan2(y: Real, x: Real) -> Real {
    let (ay, ax) = (y.abs(), x.abs());
    let (a, b) = (ay.min(ax), ay.max(ax));
    // b > 0 and both finite (min and max drop a NaN, the sum keeps it; a sum that
    // overflows goes to the library too): the polynomial path.
    if !(b > 0.0 && ay + ax < Real::INFINITY) {
        return y.atan2(x);
    }
    // Selects, not branches (see OCTANT_HI): u = a/b, or (a − b)/(a + b) with π/4 added.
    let small = a <= TAN_PI_8 * b;
    let num = if small { a } else { a - b };
    let den = if small { b } else { a + b };
    let base = if small { 0.0 } else { PI_4 };
    let u = num / den;
    let z = u * u;
    // P(z) by Estrin's scheme (a shorter dependency chain than Horner's); c(i) is the
    // coefficient of z^i.
    let c = |i: usize| P[10 - i];
    let (z2, z4) = (z * z, z * z * (z * z));
    let z8 = z4 * z4;
    let (a0, a1) = (c(0) + c(1) * z, c(2) + c(3) * z);
    let (a2, a3) = (c(4) + c(5) * z, c(6) + c(7) * z);
    let a4 = c(8) + c(9) * z;
    let (b0, b1, b2) = (a0 + a1 * z2, a2 + a3 * z2, a4 + c(10) * z2);
    let p = (b0 + b1 * z4) + b2 * z8;
    let r = base + (u + u * z * p);
    let i = (((ay > ax) as usize) << 1) | x.is_sign_negative() as usize;
    ((OCTANT_HI[i] + OCTANT_SIGN[i] * r) + OCTANT_LO[i]).copysign(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place between two finite doubles of the same sign.
    fn ulps(a: Real, b: Real) -> u64 {
        if a == b {
            return 0;
        }
        assert_eq!(a.is_sign_negative(), b.is_sign_negative(), "{a} vs {b}");
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn within_two_ulp_of_the_correctly_rounded_atan2() {
        // A fixed-seed LCG over every quadrant and 12 decades of |y/x|.
        let mut s = 0x5eed_a7a2_u64;
        let mut unit = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as Real / (1u64 << 53) as Real
        };
        let mut worst = 0;
        for _ in 0..1_000_000 {
            let y = (2.0 * unit() - 1.0) * 10f64.powf(12.0 * unit() - 6.0);
            let x = (2.0 * unit() - 1.0) * 10f64.powf(12.0 * unit() - 6.0);
            let (ours, std) = (atan2(y, x), y.atan2(x));
            let d = ulps(ours, std);
            assert!(
                d <= 2,
                "atan2({y:e}, {x:e}) = {ours:e}, std {std:e}: {d} ulp"
            );
            worst = worst.max(d);
        }
        // The reduction's seams (|y| = tan(π/8)|x|, |y| = |x|) and the axes.
        for (y, x) in [
            (TAN_PI_8, 1.0),
            (TAN_PI_8 * (1.0 + 1e-15), 1.0),
            (1.0, 1.0),
            (1.0, -1.0),
            (-1.0, -1.0),
            (1.0, 1.0 + 1e-15),
            (1e-300, 1.0),
            (1.0, 1e-300),
            (1.0, -1e-300),
            (-1e-300, -1.0),
            (3.0, 4.0),
        ] {
            assert!(ulps(atan2(y, x), y.atan2(x)) <= 2, "atan2({y:e}, {x:e})");
        }
        assert!(worst <= 2);
    }

    #[test]
    fn special_values_as_std() {
        let inf = Real::INFINITY;
        for (y, x) in [
            (0.0, 1.0),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (0.0, 0.0),
            (-0.0, -0.0),
            (0.0, -0.0),
            (1.0, 0.0),
            (-1.0, -0.0),
            (inf, inf),
            (-inf, 1.0),
            (1.0, -inf),
        ] {
            let (ours, std) = (atan2(y, x), y.atan2(x));
            assert!(
                ours == std && ours.is_sign_negative() == std.is_sign_negative(),
                "atan2({y}, {x}) = {ours}, std {std}"
            );
        }
        assert!(atan2(Real::NAN, 1.0).is_nan() && atan2(1.0, Real::NAN).is_nan());
        // Exact values: π/4 and π at the quadrant seams.
        assert_eq!(atan2(1.0, 1.0), PI_4);
        assert_eq!(atan2(0.0, -2.0), PI_HI);
    }
}
