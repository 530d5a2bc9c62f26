//! Inverse kinematics, Jacobians, singularities and workspaces for scripts: thin wrappers
//! over [`crate::kinematics`] that turn solutions into object maps and errors into script
//! errors. Nothing here solves anything itself.
//!
//! * `r.ik(T)` / `r.ik_all(T)` return one map per solution:
//!   `#{joints, config, within_limits, kuka_status, kuka_turn, turns, abb_conf}` (`abb_conf`
//!   only for 6-joint arms). An unreachable target raises the [`IkError`] message, which a
//!   script catches as a string: `try { r.ik(T) } catch (e) { e.contains("beyond") }`.
//! * `r.ik_numeric(T)` seeds the solver with the robot's `home` configuration when its file
//!   has one, else with zeros clamped into the joint limits.
//! * A native call cannot be stopped by the operation limit, so the work one call may do is
//!   bounded here: at most [`MAX_NUMERIC_ITERATIONS`] numeric iterations over all attempts
//!   and [`MAX_WORKSPACE_SAMPLES`] workspace samples.

use super::{fail, float_array, lift, num, num_vec, reg, type_label, Fallible, Robot};
use crate::kinematics::ik::{
    abb_quadrant, ik_numeric, kuka_turn, matching, turn_of, Config, Expand, IkError, IkSolution,
    NumericIk, NumericIkData, NumericIkOptions,
};
use crate::kinematics::singularity::singularities;
use crate::kinematics::{
    condition_number, jacobian, manipulability, workspace, JacobianData, JacobianFrame,
};
use crate::math::{Pose, Real};
use crate::model::RobotModel;
use rhai::{Array, Dynamic, Engine, Map, INT};

/// Tolerance of `r.singularities(q)` and `r.is_singular(q)` (sine of an angle, metres, or
/// relative singular value).
pub const DEFAULT_SINGULARITY_TOLERANCE: Real = 1e-6;
/// Most samples `r.reach_estimate(samples)` takes.
pub const MAX_WORKSPACE_SAMPLES: INT = 1_000_000;
/// Most numeric IK iterations one call may run: `(restarts + 1) · max_iterations`.
pub const MAX_NUMERIC_ITERATIONS: usize = 1_000_000;
/// Seed of the sampler behind `r.reach_estimate(samples)` (results are reproducible).
const WORKSPACE_SEED: u64 = 1;
/// Keys of the options map of `r.ik_numeric(T, seed, options)`.
const NUMERIC_OPTION_KEYS: &str = "mask, restarts, max_iterations, position_tolerance, orientation_tolerance, damping, random_seed";

/// Closed-form solutions for `target`, or the solver's error (no closed form, unreachable).
fn solutions(r: &Robot, target: &Pose, expand: Expand) -> Fallible<Vec<IkSolution>> {
    let solver = match r.analytic_ik() {
        Ok(s) => s,
        Err(e) => return Err(fail(e.to_string())),
    };
    let mut out = Vec::new();
    lift(solver.solve(&r.model, target, expand, &mut out))?;
    Ok(out)
}

fn int_array(xs: impl IntoIterator<Item = INT>) -> Array {
    xs.into_iter().map(Dynamic::from_int).collect()
}

/// One solution as a script map.
fn solution_map(s: &IkSolution) -> Map {
    let q = &s.joints;
    let mut m = Map::new();
    m.insert("joints".into(), float_array(q.iter().copied()).into());
    m.insert("config".into(), s.config.label().into());
    m.insert("within_limits".into(), s.within_limits.into());
    m.insert(
        "kuka_status".into(),
        Dynamic::from_int(s.config.kuka_status().into()),
    );
    m.insert("kuka_turn".into(), Dynamic::from_int(kuka_turn(q).into()));
    m.insert(
        "turns".into(),
        int_array(q.iter().map(|v| turn_of(*v).into())).into(),
    );
    if q.len() == 6 {
        let conf = [
            abb_quadrant(q[0]).into(),
            abb_quadrant(q[3]).into(),
            abb_quadrant(q[5]).into(),
            s.config.abb_cfx().into(),
        ];
        m.insert("abb_conf".into(), int_array(conf).into());
    }
    m
}

fn solution_maps(all: &[IkSolution]) -> Array {
    all.iter().map(|s| solution_map(s).into()).collect()
}

/// The robot's `home` configuration, else `zero`, else zeros clamped into the joint limits.
fn default_seed(model: &RobotModel) -> Vec<Real> {
    model.default_configuration()
}

/// A non-negative integer option.
fn count(v: &Dynamic, what: &str) -> Fallible<usize> {
    match v.as_int() {
        Ok(i) if i >= 0 => Ok(i as usize),
        Ok(i) => Err(fail(format!("{what} must not be negative, got {i}"))),
        Err(_) => Err(fail(format!(
            "{what}: expected an integer, got {}",
            type_label(v)
        ))),
    }
}

/// A positive number option.
fn positive(v: &Dynamic, what: &str) -> Fallible<Real> {
    let x = num(v, what)?;
    if x > 0.0 && x.is_finite() {
        Ok(x)
    } else {
        Err(fail(format!("{what} must be a positive number, got {x}")))
    }
}

/// The options map of `ik_numeric` over the defaults of [`NumericIkOptions`].
fn numeric_options(m: &Map) -> Fallible<NumericIkOptions> {
    let mut o = NumericIkOptions::default();
    for (key, v) in m {
        let what = format!("ik_numeric option {key}");
        match key.as_str() {
            "mask" => {
                let a = v.read_lock::<Array>().ok_or_else(|| {
                    fail(format!(
                        "{what}: expected an array of 6 numbers, got {}",
                        type_label(v)
                    ))
                })?;
                let w = num_vec(&a, &what)?;
                o.mask = w.as_slice().try_into().map_err(|_| {
                    fail(format!(
                        "{what}: expected 6 weights [x, y, z, rx, ry, rz], got {}",
                        w.len()
                    ))
                })?;
                if o.mask.iter().any(|x| *x < 0.0 || !x.is_finite()) {
                    return Err(fail(format!(
                        "{what}: weights must be finite and not negative, got {w:?}"
                    )));
                }
            }
            "restarts" => o.restarts = count(v, &what)?,
            "max_iterations" => o.max_iterations = count(v, &what)?,
            "position_tolerance" => o.position_tolerance = positive(v, &what)?,
            "orientation_tolerance" => o.orientation_tolerance = positive(v, &what)?,
            "damping" => o.damping = positive(v, &what)?,
            "random_seed" => o.random_seed = count(v, &what)? as u64,
            other => {
                return Err(fail(format!(
                    "ik_numeric has no option {other:?} (options: {NUMERIC_OPTION_KEYS})"
                )))
            }
        }
    }
    let work = (o.restarts.saturating_add(1)).saturating_mul(o.max_iterations);
    if work > MAX_NUMERIC_ITERATIONS {
        return Err(fail(format!(
            "ik_numeric: (restarts + 1) · max_iterations = {work} is more than the limit of {MAX_NUMERIC_ITERATIONS}"
        )));
    }
    Ok(o)
}

fn run_numeric(
    r: &Robot,
    target: &Pose,
    seed: &[Real],
    opts: &NumericIkOptions,
) -> Fallible<NumericIk> {
    let mut data = NumericIkData::new(&r.model);
    lift(ik_numeric(&r.model, &mut data, target, seed, opts))
}

fn numeric_map(n: NumericIk) -> Map {
    let mut m = Map::new();
    m.insert("joints".into(), float_array(n.joints).into());
    m.insert("converged".into(), n.converged.into());
    m.insert("iterations".into(), Dynamic::from_int(n.iterations as INT));
    m.insert("attempts".into(), Dynamic::from_int(n.attempts as INT));
    m.insert("position_error".into(), n.position_error.into());
    m.insert("orientation_error".into(), n.orientation_error.into());
    m.insert(
        "reason".into(),
        n.reason.map_or(Dynamic::UNIT, Dynamic::from),
    );
    m
}

/// The joints of the solution closest to `reference`: closed form expanded over all turns
/// when the robot has one, numeric IK seeded at `reference` otherwise (the weights only
/// rank closed-form solutions; the numeric solver has no ranking to apply them to).
fn ik_closest(
    r: &Robot,
    target: &Pose,
    reference: &Array,
    weights: Option<&Array>,
) -> Fallible<Array> {
    let reference = r.joints(reference)?;
    let weights = match weights {
        Some(w) => {
            let w = num_vec(w, &format!("{}: weights", r.model.name))?;
            if w.len() != r.model.dof() {
                return Err(fail(format!(
                    "{} has {} joints, got {} weights",
                    r.model.name,
                    r.model.dof(),
                    w.len()
                )));
            }
            Some(w)
        }
        None => None,
    };
    if let Err(IkError::NoClosedForm { .. }) = r.analytic_ik() {
        let n = run_numeric(r, target, &reference, &NumericIkOptions::default())?;
        return match n.reason {
            None => Ok(float_array(n.joints)),
            Some(why) => Err(fail(format!(
                "{} has no closed-form IK and the numeric solver found no solution: {why}",
                r.model.name
            ))),
        };
    }
    // The same pick as `closest` over every 2π-equivalent, without listing them.
    let solver = match r.analytic_ik() {
        Ok(s) => s,
        Err(e) => return Err(fail(e.to_string())),
    };
    let mut best = IkSolution::default();
    lift(solver.solve_closest(&r.model, target, &reference, weights.as_deref(), &mut best))?;
    Ok(float_array(best.joints.iter().copied()))
}

/// The joints of the first solution inside the limits whose label matches `label`.
fn ik_config(r: &Robot, target: &Pose, label: &str) -> Fallible<Array> {
    let all = solutions(r, target, Expand::OnePerBranch)?;
    let labels = |within: bool| {
        let mut v: Vec<String> = Vec::new();
        for s in all.iter().filter(|s| s.within_limits == within) {
            let l = s.config.label();
            if !v.contains(&l) {
                v.push(l);
            }
        }
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    let wanted = Config::parse(label).map_err(|e| {
        fail(format!(
            "ik_config: {e} (labels of the solutions inside the limits: {})",
            labels(true)
        ))
    })?;
    if let Some(s) = matching(&all, &wanted)
        .into_iter()
        .find(|s| s.within_limits)
    {
        return Ok(float_array(s.joints.iter().copied()));
    }
    Err(fail(format!(
        "{} has no solution labelled {label:?} inside its joint limits for this target (available: {}; outside the limits: {})",
        r.model.name,
        labels(true),
        labels(false)
    )))
}

/// The 6×n Jacobian as an array of rows `[vx, vy, vz, wx, wy, wz]`.
fn jacobian_of(r: &Robot, q: &Array, frame: JacobianFrame) -> Fallible<JacobianData> {
    let q = r.joints(q)?;
    let mut data = JacobianData::new(&r.model);
    lift(jacobian(&r.model, &mut data, &q, frame))?;
    Ok(data)
}

fn jacobian_rows(r: &Robot, q: &Array, frame: JacobianFrame) -> Fallible<Array> {
    let j = jacobian_of(r, q, frame)?.j;
    Ok((0..6)
        .map(|row| float_array((0..j.ncols()).map(|c| j[(row, c)])).into())
        .collect())
}

fn singularity_maps(r: &Robot, q: &Array, tol: Real) -> Fallible<Array> {
    if !(tol >= 0.0 && tol.is_finite()) {
        return Err(fail(format!(
            "singularities: the tolerance must be a finite number ≥ 0, got {tol}"
        )));
    }
    let q = r.joints(q)?;
    let found = lift(singularities(&r.model, &q, tol))?;
    Ok(found
        .into_iter()
        .map(|s| {
            let mut m = Map::new();
            m.insert("kind".into(), s.kind.name().into());
            m.insert("measure".into(), s.measure.into());
            m.insert("description".into(), s.description.into());
            m.into()
        })
        .collect())
}

fn ring(inner: Real, outer: Real) -> Dynamic {
    float_array([inner, outer]).into()
}

pub fn register(engine: &mut Engine) {
    register_ik(engine);
    register_jacobians(engine);
    register_workspace(engine);
}

fn register_ik(engine: &mut Engine) {
    reg!(
        engine,
        "ik",
        ["r: &mut Robot", "target: Pose", "array"],
        |r: &mut Robot, t: Pose| -> Fallible<Array> {
            Ok(solution_maps(&solutions(r, &t, Expand::OnePerBranch)?))
        }
    );
    reg!(
        engine,
        "ik_all",
        ["r: &mut Robot", "target: Pose", "array"],
        |r: &mut Robot, t: Pose| -> Fallible<Array> {
            Ok(solution_maps(&solutions(r, &t, Expand::AllTurns)?))
        }
    );
    reg!(
        engine,
        "ik_closest",
        ["r: &mut Robot", "target: Pose", "q_ref: array", "array"],
        |r: &mut Robot, t: Pose, q: Array| ik_closest(r, &t, &q, None)
    );
    reg!(
        engine,
        "ik_closest",
        [
            "r: &mut Robot",
            "target: Pose",
            "q_ref: array",
            "weights: array",
            "array"
        ],
        |r: &mut Robot, t: Pose, q: Array, w: Array| ik_closest(r, &t, &q, Some(&w))
    );
    reg!(
        engine,
        "ik_config",
        ["r: &mut Robot", "target: Pose", "label: &str", "array"],
        |r: &mut Robot, t: Pose, label: &str| ik_config(r, &t, label)
    );
    reg!(
        engine,
        "ik_numeric",
        ["r: &mut Robot", "target: Pose", "map"],
        |r: &mut Robot, t: Pose| -> Fallible<Map> {
            let seed = default_seed(&r.model);
            let n = run_numeric(r, &t, &seed, &NumericIkOptions::default())?;
            Ok(numeric_map(n))
        }
    );
    reg!(
        engine,
        "ik_numeric",
        ["r: &mut Robot", "target: Pose", "seed: array", "map"],
        |r: &mut Robot, t: Pose, seed: Array| -> Fallible<Map> {
            let seed = r.joints(&seed)?;
            let n = run_numeric(r, &t, &seed, &NumericIkOptions::default())?;
            Ok(numeric_map(n))
        }
    );
    reg!(
        engine,
        "ik_numeric",
        [
            "r: &mut Robot",
            "target: Pose",
            "seed: array",
            "options: map",
            "map"
        ],
        |r: &mut Robot, t: Pose, seed: Array, options: Map| -> Fallible<Map> {
            let seed = r.joints(&seed)?;
            let opts = numeric_options(&options)?;
            Ok(numeric_map(run_numeric(r, &t, &seed, &opts)?))
        }
    );
    reg!(
        engine,
        "ik_structure",
        ["r: &mut Robot", "string"],
        |r: &mut Robot| -> Fallible<String> {
            match r.analytic_ik() {
                Ok(s) => Ok(s.structure.name().to_string()),
                Err(IkError::NoClosedForm { .. }) => Ok("numeric".to_string()),
                Err(e) => Err(fail(e.to_string())),
            }
        }
    );
}

fn register_jacobians(engine: &mut Engine) {
    reg!(
        engine,
        "jacobian",
        ["r: &mut Robot", "q: array", "array"],
        |r: &mut Robot, q: Array| jacobian_rows(r, &q, JacobianFrame::Base)
    );
    reg!(
        engine,
        "jacobian_tool",
        ["r: &mut Robot", "q: array", "array"],
        |r: &mut Robot, q: Array| jacobian_rows(r, &q, JacobianFrame::Tool)
    );
    reg!(
        engine,
        "manipulability",
        ["r: &mut Robot", "q: array", "f64"],
        |r: &mut Robot, q: Array| -> Fallible<Real> {
            Ok(manipulability(&jacobian_of(r, &q, JacobianFrame::Base)?.j))
        }
    );
    reg!(
        engine,
        "condition",
        ["r: &mut Robot", "q: array", "f64"],
        |r: &mut Robot, q: Array| -> Fallible<Real> {
            Ok(condition_number(
                &jacobian_of(r, &q, JacobianFrame::Base)?.j,
            ))
        }
    );
    reg!(
        engine,
        "singularities",
        ["r: &mut Robot", "q: array", "array"],
        |r: &mut Robot, q: Array| singularity_maps(r, &q, DEFAULT_SINGULARITY_TOLERANCE)
    );
    reg!(
        engine,
        "singularities",
        ["r: &mut Robot", "q: array", "tol: number", "array"],
        |r: &mut Robot, q: Array, tol: Dynamic| -> Fallible<Array> {
            singularity_maps(r, &q, num(&tol, "singularities: tol")?)
        }
    );
    reg!(
        engine,
        "is_singular",
        ["r: &mut Robot", "q: array", "bool"],
        |r: &mut Robot, q: Array| -> Fallible<bool> {
            Ok(!singularity_maps(r, &q, DEFAULT_SINGULARITY_TOLERANCE)?.is_empty())
        }
    );
}

fn register_workspace(engine: &mut Engine) {
    reg!(
        engine,
        "workspace",
        ["r: &mut Robot", "map"],
        |r: &mut Robot| -> Fallible<Map> {
            let w = workspace::planar(&r.model).ok_or_else(|| {
                fail(format!(
                    "{} is not a planar arm: its workspace has no closed form here (use reach_estimate(samples))",
                    r.model.name
                ))
            })?;
            let mut m = Map::new();
            m.insert(
                "reachable".into(),
                ring(w.reachable.inner, w.reachable.outer),
            );
            m.insert(
                "dexterous".into(),
                w.dexterous
                    .map_or(Dynamic::UNIT, |d| ring(d.inner, d.outer)),
            );
            m.insert("links".into(), float_array(w.links).into());
            Ok(m)
        }
    );
    reg!(
        engine,
        "reach_estimate",
        ["r: &mut Robot", "samples: i64", "map"],
        |r: &mut Robot, samples: INT| -> Fallible<Map> {
            if !(1..=MAX_WORKSPACE_SAMPLES).contains(&samples) {
                return Err(fail(format!(
                    "reach_estimate: samples must be between 1 and {MAX_WORKSPACE_SAMPLES}, got {samples}"
                )));
            }
            let e = lift(workspace::estimate(
                &r.model,
                samples as usize,
                WORKSPACE_SEED,
            ))?;
            let mut m = Map::new();
            m.insert("samples".into(), Dynamic::from_int(samples));
            m.insert("reach".into(), e.reach.into());
            m.insert("min_reach".into(), e.min_reach.into());
            m.insert("bbox_min".into(), Dynamic::from(e.bbox_min));
            m.insert("bbox_max".into(), Dynamic::from(e.bbox_max));
            Ok(m)
        }
    );
}
