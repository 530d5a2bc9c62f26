//! A small hand-written JSON writer for the messages written every cycle (`/joint_states`,
//! `/tcp`, `/tf`): no serde on the hot path, and numbers rounded to
//! [`DECIMALS`] decimal places (1 µm, 1 µrad, 1 µm/s ...) written as plain decimals with
//! trailing zeros dropped. The colder messages (`/scene`, `/log`) keep serde.
//!
//! Why fixed precision: a full-precision `f64` is 17 significant digits of noise beyond what
//! a plot or a 3D view can show; six decimals halve the bytes to compress (the recorder's
//! main cost) and are far finer than a robot's repeatability (≈ 0.03 mm for the UR5).
//!
//! Every function appends to a `Vec<u8>`; the caller writes the punctuation between fields,
//! so the output is exactly what the literal fragments say (tested against serde_json).

use crate::math::{quat_from_rotation, Real, Rotation, Vec3};

/// Decimal places of every number on the hot channels: 1e-6 of the SI unit. [`float`]
/// writes them as three digit pairs, so this is fixed.
pub const DECIMALS: u32 = 6;
const SCALE: Real = 1e6;
const _: () = assert!(DECIMALS == 6 && SCALE == 1e6);
/// Beyond this magnitude the scaled value would not fit the integer path.
const FIXED_LIMIT: Real = 1e12;

/// Appends `v` rounded to [`DECIMALS`] places as a JSON number (`-1.570796`, `0.25`, `3`,
/// `0`); magnitudes ≥ 1e12 in the shortest round-trip form; `null` if it is not finite
/// (JSON has no NaN or infinity; serde_json writes `null` too).
///
/// This runs about 35 times per recorded cycle, so it avoids library calls and loops over
/// digits: rounding by truncation (`as i64`) with an exact remainder instead of `f64::round`
/// (a libm call on baseline x86-64), and the six decimals as three digit pairs into a slot
/// of fixed size at the end of `out`, cut to length afterwards.
#[inline]
pub fn float(out: &mut Vec<u8>, v: Real) {
    if !v.is_finite() {
        out.extend_from_slice(b"null");
        return;
    }
    if v.abs() >= FIXED_LIMIT {
        let mut b = zmij::Buffer::new();
        out.extend_from_slice(b.format_finite(v).as_bytes());
        return;
    }
    let n = round_half_away(v * SCALE);
    if n < 0 {
        out.push(b'-');
    }
    let a = n.unsigned_abs();
    let int = a / 1_000_000;
    // |v| < 1e12: at most 12 integer digits, then '.' and 6 decimals.
    let start = out.len();
    out.resize(start + 19, b'0');
    let slot = &mut out[start..start + 19];
    let mut k = if int < 10 {
        slot[0] = b'0' + int as u8;
        1
    } else {
        digits_into(slot, int)
    };
    let frac = (a % 1_000_000) as u32;
    if frac != 0 {
        let d = &mut slot[k..k + 7];
        d[0] = b'.';
        d[1..3].copy_from_slice(pair(frac / 10_000));
        d[3..5].copy_from_slice(pair(frac / 100 % 100));
        d[5..7].copy_from_slice(pair(frac % 100));
        // Trailing zeros dropped (frac ≠ 0, so a nonzero decimal ends the scan).
        let mut len = 7;
        while d[len - 1] == b'0' {
            len -= 1;
        }
        k += len;
    }
    out.truncate(start + k);
}

/// The two decimal digits of `v` < 100.
#[inline]
fn pair(v: u32) -> &'static [u8] {
    const PAIRS: &[u8; 200] = b"0001020304050607080910111213141516171819\
        2021222324252627282930313233343536373839\
        4041424344454647484950515253545556575859\
        6061626364656667686970717273747576777879\
        8081828384858687888990919293949596979899";
    let i = 2 * v as usize;
    &PAIRS[i..i + 2]
}

/// Writes the decimal digits of `v` at the start of `slot`; returns how many.
fn digits_into(slot: &mut [u8], v: u64) -> usize {
    let (buf, start) = digits(v);
    let n = buf.len() - start;
    slot[..n].copy_from_slice(&buf[start..]);
    n
}

/// The decimal digits of `v`: they are `buf[start..]` of the returned `(buf, start)`.
#[inline]
fn digits(mut v: u64) -> ([u8; 20], usize) {
    let mut buf = [0u8; 20];
    let mut i = buf.len();
    loop {
        i -= 1;
        buf[i] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    (buf, i)
}

/// `x` rounded to the nearest integer, halves away from zero (what `f64::round` does), for
/// |x| < 1e18. Exact: for |x| < 2⁵² the remainder `x − trunc(x)` is representable, and above
/// that every `f64` is already an integer.
#[inline]
fn round_half_away(x: Real) -> i64 {
    let t = x as i64;
    let rest = x - t as Real;
    if rest >= 0.5 {
        t + 1
    } else if rest <= -0.5 {
        t - 1
    } else {
        t
    }
}

/// Appends an unsigned integer.
#[inline]
pub fn uint(out: &mut Vec<u8>, v: u64) {
    let (buf, start) = digits(v);
    out.extend_from_slice(&buf[start..]);
}

/// Appends a JSON string with the escapes JSON requires (`"`, `\`, control characters).
pub fn string(out: &mut Vec<u8>, s: &str) {
    out.push(b'"');
    let bytes = s.as_bytes();
    let mut start = 0;
    for (i, &c) in bytes.iter().enumerate() {
        let esc: &[u8] = match c {
            b'"' => b"\\\"",
            b'\\' => b"\\\\",
            b'\n' => b"\\n",
            b'\r' => b"\\r",
            b'\t' => b"\\t",
            0..=0x1f => b"",
            _ => continue,
        };
        out.extend_from_slice(&bytes[start..i]);
        if esc.is_empty() {
            out.extend_from_slice(format!("\\u{c:04x}").as_bytes());
        } else {
            out.extend_from_slice(esc);
        }
        start = i + 1;
    }
    out.extend_from_slice(&bytes[start..]);
    out.push(b'"');
}

/// `{"sec":S,"nsec":N}` for a time in nanoseconds.
#[inline]
pub fn stamp(out: &mut Vec<u8>, t: u64) {
    out.extend_from_slice(b"{\"sec\":");
    uint(out, t / 1_000_000_000);
    out.extend_from_slice(b",\"nsec\":");
    uint(out, t % 1_000_000_000);
    out.push(b'}');
}

/// `[a,b,...]`.
#[inline]
pub fn floats(out: &mut Vec<u8>, v: &[Real]) {
    out.push(b'[');
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        float(out, *x);
    }
    out.push(b']');
}

/// `{"x":..,"y":..,"z":..}`.
#[inline]
pub fn vec3(out: &mut Vec<u8>, v: &Vec3) {
    out.extend_from_slice(b"{\"x\":");
    float(out, v.x);
    out.extend_from_slice(b",\"y\":");
    float(out, v.y);
    out.extend_from_slice(b",\"z\":");
    float(out, v.z);
    out.push(b'}');
}

/// `{"x":..,"y":..,"z":..,"w":..}`: the rotation as a unit quaternion.
#[inline]
pub fn quat(out: &mut Vec<u8>, r: &Rotation) {
    let q = quat_from_rotation(r);
    out.extend_from_slice(b"{\"x\":");
    float(out, q.i);
    out.extend_from_slice(b",\"y\":");
    float(out, q.j);
    out.extend_from_slice(b",\"z\":");
    float(out, q.k);
    out.extend_from_slice(b",\"w\":");
    float(out, q.w);
    out.push(b'}');
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    fn text(f: impl FnOnce(&mut Vec<u8>)) -> String {
        let mut b = Vec::new();
        f(&mut b);
        String::from_utf8(b).unwrap()
    }

    #[test]
    fn floats_are_rounded_to_six_decimals() {
        // (value, text written): rounding half away from zero, trailing zeros dropped.
        let cases = [
            (0.0, "0"),
            (-0.0, "0"),
            (1.0, "1"),
            (0.1, "0.1"),
            (-std::f64::consts::FRAC_PI_2, "-1.570796"),
            (std::f64::consts::PI, "3.141593"),
            (2.5e-7, "0"),
            (7.5e-7, "0.000001"),
            (-0.0000126, "-0.000013"),
            (0.000_012_34, "0.000012"),
            (123456.0000004, "123456"),
            (-987654.32109876, "-987654.321099"),
            (0.30000000000000004, "0.3"),
        ];
        for (v, want) in cases {
            assert_eq!(text(|b| float(b, v)), want, "{v}");
        }
        // Large magnitudes keep their value (shortest round-trip form).
        for v in [1e12, -3.5e15, f64::MAX] {
            let s = text(|b| float(b, v));
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
        }
        assert_eq!(text(|b| float(b, f64::NAN)), "null");
        assert_eq!(text(|b| float(b, f64::INFINITY)), "null");
    }

    #[test]
    fn rounding_error_is_at_most_half_a_micro_unit() {
        // A deterministic sweep over many magnitudes: |parsed − v| ≤ 0.5e-6 (+ float noise).
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let mantissa = (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let v = mantissa * 10f64.powi((x % 14) as i32 - 4);
            let s = text(|b| float(b, v));
            let back: f64 = s.parse().unwrap();
            assert!(
                (back - v).abs() <= 0.5e-6 * (1.0 + 1e-9) + v.abs() * 1e-15,
                "{v} → {s}"
            );
        }
    }

    #[test]
    fn rounding_matches_f64_round() {
        let mut x: u64 = 0x2545_F491_4F6C_DD1D;
        let mut cases = vec![
            0.5,
            -0.5,
            1.5,
            -2.5,
            0.49999999999999994,
            4503599627370495.5,
            1e17,
        ];
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 10f64.powi((x % 19) as i32);
            cases.push(v);
            // Exact halves at many magnitudes.
            cases.push((v * 2.0).trunc() / 2.0);
        }
        for v in cases {
            assert_eq!(round_half_away(v), v.round() as i64, "{v}");
        }
    }

    #[test]
    fn integers_are_plain_digits() {
        for v in [0, 7, 10, 1_000_000_000, u64::MAX] {
            assert_eq!(text(|b| uint(b, v)), v.to_string());
        }
    }

    #[test]
    fn strings_escape_like_serde_json() {
        for s in [
            "plain",
            "a \"quoted\" \\ path",
            "tab\tnew\nline\r",
            "\u{1}\u{1f}",
            "ünï",
        ] {
            let mine = text(|b| string(b, s));
            assert_eq!(mine, serde_json::to_string(s).unwrap());
        }
    }

    #[test]
    fn composite_values_parse_to_the_same_numbers() {
        let s = text(|b| {
            b.push(b'[');
            stamp(b, 12_004_000_001);
            b.push(b',');
            vec3(b, &Vec3::new(0.1, -0.2, 3.0));
            b.push(b',');
            floats(b, &[1.0, 2.5]);
            b.push(b',');
            quat(b, &Rotation::identity());
            b.push(b']');
        });
        let v: Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v[0]["sec"], 12);
        assert_eq!(v[0]["nsec"], 4_000_001);
        assert_eq!(v[1]["y"], -0.2);
        assert_eq!(v[2][1], 2.5);
        assert_eq!(v[3]["w"], 1.0);
        assert_eq!(v[3]["x"], 0.0);
    }
}
