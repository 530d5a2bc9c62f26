//! How script values print: readable, with units. `to_string` (used by `print` and string
//! interpolation) rounds for people; `to_debug` (used by `debug` and in assertion messages)
//! shows every digit so that tiny differences stay visible.

use super::{Frames, Robot};
use crate::math::{quat_to_wxyz, ypr_from_rotation, Pose, Quaternion, Real, Rotation, Vec3};
use rhai::Engine;

/// How many digits to show.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Detail {
    /// Rounded for reading (`to_string`).
    Short,
    /// Every digit (`to_debug`).
    Full,
}

/// `x` with `decimals` fixed decimals, never printing "-0.000".
pub fn fixed(x: Real, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// An angle in degrees with `decimals` fixed decimals, ±180 written as 180 (the two are the
/// same angle; which sign rounding noise gives is meaningless).
pub fn fixed_angle(deg: Real, decimals: usize) -> String {
    let s = fixed(deg, decimals);
    match s.strip_prefix('-') {
        Some(rest) if rest == fixed(180.0, decimals) => rest.to_string(),
        _ => s,
    }
}

/// `x` rounded to 6 decimals with trailing zeros removed (`0.3`, `0`, `-1.25`).
pub fn short(x: Real) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    let s = fixed(x, 6);
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".to_string()
    } else {
        s
    }
}

/// A number for people (`Short`) or every digit (`Full`).
pub fn number(x: Real, d: Detail) -> String {
    match d {
        Detail::Short => short(x),
        Detail::Full => {
            if x == 0.0 {
                "0".to_string()
            } else {
                format!("{x}")
            }
        }
    }
}

pub fn vec3(v: &Vec3, d: Detail) -> String {
    format!(
        "vec3({}, {}, {})",
        number(v.x, d),
        number(v.y, d),
        number(v.z, d)
    )
}

fn degrees(r: &Rotation, d: Detail) -> String {
    let a = ypr_from_rotation(r).map(|x| x.to_degrees());
    match d {
        Detail::Short => format!(
            "{}°, {}°, {}°",
            fixed_angle(a[0], 3),
            fixed_angle(a[1], 3),
            fixed_angle(a[2], 3)
        ),
        Detail::Full => format!(
            "{}°, {}°, {}°",
            number(a[0], d),
            number(a[1], d),
            number(a[2], d)
        ),
    }
}

pub fn rotation(r: &Rotation, d: Detail) -> String {
    match d {
        Detail::Short => format!("rotation(ypr = ({}))", degrees(r, d)),
        Detail::Full => {
            let m = r.matrix();
            let row = |i: usize| {
                format!(
                    "[{}, {}, {}]",
                    number(m[(i, 0)], d),
                    number(m[(i, 1)], d),
                    number(m[(i, 2)], d)
                )
            };
            format!(
                "rotation([{}, {}, {}], ypr = ({}))",
                row(0),
                row(1),
                row(2),
                degrees(r, d)
            )
        }
    }
}

pub fn quat(q: &Quaternion, d: Detail) -> String {
    let [w, x, y, z] = quat_to_wxyz(q);
    format!(
        "quat({}, {}, {}, {})",
        number(w, d),
        number(x, d),
        number(y, d),
        number(z, d)
    )
}

pub fn pose(p: &Pose, d: Detail) -> String {
    let t = p.translation.vector;
    let t = match d {
        Detail::Short => format!("{}, {}, {}", fixed(t.x, 6), fixed(t.y, 6), fixed(t.z, 6)),
        Detail::Full => format!("{}, {}, {}", number(t.x, d), number(t.y, d), number(t.z, d)),
    };
    format!("pose(t = ({t}) m, ypr = ({}))", degrees(&p.rotation, d))
}

pub fn robot(r: &Robot) -> String {
    format!("robot {} ({} joints)", r.model.name, r.model.dof())
}

pub fn frames(f: &Frames) -> String {
    format!("frames({})", f.names().join(", "))
}

pub fn register(engine: &mut Engine) {
    engine
        .register_fn("to_string", |v: &mut Vec3| vec3(v, Detail::Short))
        .register_fn("to_debug", |v: &mut Vec3| vec3(v, Detail::Full))
        .register_fn("to_string", |r: &mut Rotation| rotation(r, Detail::Short))
        .register_fn("to_debug", |r: &mut Rotation| rotation(r, Detail::Full))
        .register_fn("to_string", |q: &mut Quaternion| quat(q, Detail::Short))
        .register_fn("to_debug", |q: &mut Quaternion| quat(q, Detail::Full))
        .register_fn("to_string", |p: &mut Pose| pose(p, Detail::Short))
        .register_fn("to_debug", |p: &mut Pose| pose(p, Detail::Full))
        .register_fn("to_string", |r: &mut Robot| robot(r))
        .register_fn("to_debug", |r: &mut Robot| robot(r))
        .register_fn("to_string", |f: &mut Frames| frames(f))
        .register_fn("to_debug", |f: &mut Frames| frames(f));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{pose_from_parts, rot_y, PI};

    #[test]
    fn numbers_print_without_noise() {
        assert_eq!(short(0.3), "0.3");
        assert_eq!(short(-0.0000001), "0");
        assert_eq!(short(2.0), "2");
        assert_eq!(fixed(-0.0000001, 3), "0.000");
        assert_eq!(fixed_angle(-179.99999, 1), "180.0");
        assert_eq!(fixed_angle(-179.9, 1), "-179.9");
    }

    #[test]
    fn pose_prints_metres_and_degrees() {
        let p = pose_from_parts(rot_y(PI / 2.0), Vec3::new(0.28, 0.0, 0.565));
        assert_eq!(
            pose(&p, Detail::Short),
            "pose(t = (0.280000, 0.000000, 0.565000) m, ypr = (0.000°, 90.000°, 0.000°))"
        );
        assert_eq!(
            vec3(&Vec3::new(0.3, 0.3, 0.0), Detail::Short),
            "vec3(0.3, 0.3, 0)"
        );
    }
}
