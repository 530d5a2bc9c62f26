//! The Robotics Toolbox's trajectory functions for scripts: `jtraj`, `quintic`,
//! `trapezoidal`, `mtraj` and `ctraj` (see [`crate::motion::traj`] for the time conventions).
//! They compute samples only; nothing moves.
//!
//! Each returns a map like the toolbox's `Trajectory`: `t` (the sample instants), `q`, `qd`
//! and `qdd` (one row per sample; plain numbers for the 1-D `quintic` and `trapezoidal`),
//! exact at the sample instants. `ctraj` returns `pose` (an array of Poses) with `s`, `sd`,
//! `sdd` and the frame's `velocity`, `acceleration`, `angular_velocity` and
//! `angular_acceleration` (Vec3, world axes).
//!
//! The time argument is a number of steps (an integer) or an array of times in seconds.

use super::{fail, float_array, lift, num, num_vec, reg, type_label, Fallible};
use crate::math::{Pose, Real};
use crate::motion::traj::{self, Shape, Times};
use rhai::{Array, Dynamic, Engine, Map};

fn times(v: &Dynamic, what: &str) -> Fallible<Times> {
    if let Ok(n) = v.as_int() {
        if n < 2 {
            return Err(fail(format!(
                "{what}: {n} steps: a trajectory needs at least 2 (or give an array of times in s)"
            )));
        }
        return Ok(Times::Steps(n as usize));
    }
    if let Some(a) = v.read_lock::<Array>() {
        return Ok(Times::At(num_vec(&a, &format!("{what}: t"))?));
    }
    Err(fail(format!(
        "{what}: the time argument is a number of steps (integer) or an array of times (s), got {}",
        type_label(v)
    )))
}

fn rows(r: &[Vec<Real>]) -> Dynamic {
    Dynamic::from_array(
        r.iter()
            .map(|row| Dynamic::from_array(float_array(row.iter().copied())))
            .collect(),
    )
}

fn joint_map(j: traj::Joint) -> Map {
    let mut m = Map::new();
    m.insert("t".into(), Dynamic::from_array(float_array(j.t)));
    m.insert("q".into(), rows(&j.q));
    m.insert("qd".into(), rows(&j.qd));
    m.insert("qdd".into(), rows(&j.qdd));
    m
}

fn scalar_map(s: traj::Scalar) -> Map {
    let mut m = Map::new();
    m.insert("t".into(), Dynamic::from_array(float_array(s.t)));
    m.insert("q".into(), Dynamic::from_array(float_array(s.q)));
    m.insert("qd".into(), Dynamic::from_array(float_array(s.qd)));
    m.insert("qdd".into(), Dynamic::from_array(float_array(s.qdd)));
    m
}

fn vectors(v: &[crate::math::Vec3]) -> Dynamic {
    Dynamic::from_array(v.iter().map(|x| Dynamic::from(*x)).collect())
}

/// A function's error with its name in front.
fn named<T>(what: &str, r: Result<T, crate::motion::MotionError>) -> Fallible<T> {
    lift(r.map_err(|e| format!("{what}: {e}")))
}

fn jtraj(q0: &Array, q1: &Array, t: &Dynamic, v: Option<(&Array, &Array)>) -> Fallible<Map> {
    let (q0, q1) = (num_vec(q0, "jtraj: q0")?, num_vec(q1, "jtraj: q1")?);
    let t = times(t, "jtraj")?;
    let v = match v {
        Some((a, b)) => Some((num_vec(a, "jtraj: qd0")?, num_vec(b, "jtraj: qd1")?)),
        None => None,
    };
    let (qd0, qd1) = match &v {
        Some((a, b)) => (Some(a.as_slice()), Some(b.as_slice())),
        None => (None, None),
    };
    Ok(joint_map(named(
        "jtraj",
        traj::jtraj(&q0, &q1, &t, qd0, qd1),
    )?))
}

pub fn register(engine: &mut Engine) {
    reg!(
        engine,
        "jtraj",
        ["q0: array", "q1: array", "t: steps|times (s)", "map"],
        |q0: Array, q1: Array, t: Dynamic| jtraj(&q0, &q1, &t, None)
    );
    reg!(
        engine,
        "jtraj",
        [
            "q0: array",
            "q1: array",
            "t: steps|times (s)",
            "qd0: array",
            "qd1: array",
            "map"
        ],
        |q0: Array, q1: Array, t: Dynamic, qd0: Array, qd1: Array| jtraj(
            &q0,
            &q1,
            &t,
            Some((&qd0, &qd1))
        )
    );
    reg!(
        engine,
        "quintic",
        ["q0: number", "q1: number", "t: steps|times (s)", "map"],
        |q0: Dynamic, q1: Dynamic, t: Dynamic| -> Fallible<Map> {
            let (a, b) = (num(&q0, "quintic: q0")?, num(&q1, "quintic: q1")?);
            let t = times(&t, "quintic")?;
            Ok(scalar_map(named(
                "quintic",
                traj::quintic(a, b, &t, 0.0, 0.0),
            )?))
        }
    );
    reg!(
        engine,
        "quintic",
        [
            "q0: number",
            "q1: number",
            "t: steps|times (s)",
            "qd0: number",
            "qd1: number",
            "map"
        ],
        |q0: Dynamic, q1: Dynamic, t: Dynamic, qd0: Dynamic, qd1: Dynamic| -> Fallible<Map> {
            let (a, b) = (num(&q0, "quintic: q0")?, num(&q1, "quintic: q1")?);
            let (va, vb) = (num(&qd0, "quintic: qd0")?, num(&qd1, "quintic: qd1")?);
            let t = times(&t, "quintic")?;
            Ok(scalar_map(named(
                "quintic",
                traj::quintic(a, b, &t, va, vb),
            )?))
        }
    );
    let trapezoidal = |q0: &Dynamic, q1: &Dynamic, t: &Dynamic, o: Option<&Map>| -> Fallible<Map> {
        let (a, b) = (num(q0, "trapezoidal: q0")?, num(q1, "trapezoidal: q1")?);
        let t = times(t, "trapezoidal")?;
        let mut v = None;
        for (k, x) in o.into_iter().flatten() {
            match k.as_str() {
                "v" | "V" => v = Some(num(x, "trapezoidal: v")?),
                other => {
                    return Err(fail(format!(
                        "trapezoidal: unknown option {other:?}: expected v (the speed of the linear segment)"
                    )))
                }
            }
        }
        let (s, blend, speed) = named("trapezoidal", traj::trapezoidal(a, b, &t, v))?;
        let mut m = scalar_map(s);
        m.insert("t_blend".into(), Dynamic::from_float(blend));
        m.insert("v".into(), Dynamic::from_float(speed));
        Ok(m)
    };
    reg!(
        engine,
        "trapezoidal",
        ["q0: number", "q1: number", "t: steps|times (s)", "map"],
        move |q0: Dynamic, q1: Dynamic, t: Dynamic| trapezoidal(&q0, &q1, &t, None)
    );
    reg!(
        engine,
        "trapezoidal",
        [
            "q0: number",
            "q1: number",
            "t: steps|times (s)",
            "opts: #{v}",
            "map"
        ],
        move |q0: Dynamic, q1: Dynamic, t: Dynamic, o: Map| trapezoidal(&q0, &q1, &t, Some(&o))
    );
    reg!(
        engine,
        "mtraj",
        [
            "shape: \"quintic\"|\"trapezoidal\"",
            "q0: array",
            "q1: array",
            "t: steps|times (s)",
            "map"
        ],
        |shape: &str, q0: Array, q1: Array, t: Dynamic| -> Fallible<Map> {
            let shape = match shape {
                "quintic" => Shape::Quintic,
                "trapezoidal" => Shape::Trapezoidal,
                other => {
                    return Err(fail(format!(
                        "mtraj: unknown shape {other:?}: expected \"quintic\" or \"trapezoidal\""
                    )))
                }
            };
            let (q0, q1) = (num_vec(&q0, "mtraj: q0")?, num_vec(&q1, "mtraj: q1")?);
            let t = times(&t, "mtraj")?;
            Ok(joint_map(named("mtraj", traj::mtraj(shape, &q0, &q1, &t))?))
        }
    );
    reg!(
        engine,
        "ctraj",
        ["T0: Pose", "T1: Pose", "t: steps|times (s)", "map"],
        |t0: Pose, t1: Pose, t: Dynamic| -> Fallible<Map> {
            let t = times(&t, "ctraj")?;
            let c = named("ctraj", traj::ctraj(&t0, &t1, &t))?;
            let mut m = Map::new();
            m.insert("t".into(), Dynamic::from_array(float_array(c.t)));
            m.insert("s".into(), Dynamic::from_array(float_array(c.s)));
            m.insert("sd".into(), Dynamic::from_array(float_array(c.sd)));
            m.insert("sdd".into(), Dynamic::from_array(float_array(c.sdd)));
            m.insert(
                "pose".into(),
                Dynamic::from_array(c.pose.into_iter().map(Dynamic::from).collect()),
            );
            m.insert("velocity".into(), vectors(&c.velocity));
            m.insert("acceleration".into(), vectors(&c.acceleration));
            m.insert("angular_velocity".into(), vectors(&c.angular_velocity));
            m.insert(
                "angular_acceleration".into(),
                vectors(&c.angular_acceleration),
            );
            Ok(m)
        }
    );
}
