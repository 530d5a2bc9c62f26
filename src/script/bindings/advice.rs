//! Warnings for values that are allowed but probably not meant, worded for scripts: a joint
//! target beyond a full turn or a jog beyond a quarter turn in radians (most likely degrees
//! given without `deg()`), a Cartesian jog of metres that look like millimetres, and a tool
//! without collision shapes in a cell with collision checks on. The command still runs.
//!
//! Warnings go to the program's output as `warning: ...` lines (in order with `print`) and
//! into a recording in progress at level warning. The thresholds:
//!
//! | what                                  | warned above         |
//! |---------------------------------------|----------------------|
//! | a revolute joint target (rad)         | 2π (a full turn)     |
//! | `jog_joint` / `jog_rot` increment (rad) | π/2 (a quarter turn) |
//! | `jog_lin` / prismatic `jog_joint` (m) | 1 m                  |
//! | tool without shapes, TCP from flange  | 1 mm (with a cell and checks on) |
//!
//! `default_tool_shapes()` offers shapes for such a tool: one cylinder of radius
//! [`DEFAULT_TOOL_RADIUS`] from the flange to the TCP, in the flange frame.

use super::controller::{Cell, SharedCell};
use super::display::short;
use super::{fail, Fallible};
use crate::controller::Note;
use crate::math::{pose_from_parts, Real, Rotation, Vec3};
use rhai::{Array, Dynamic, Engine, Map};
use std::rc::Rc;

/// Where warnings go: one message (without the `warning: ` prefix) a call.
pub type Warn = Rc<dyn Fn(&str)>;

/// The largest plausible jog increment of a revolute joint or a TCP rotation (rad).
pub const PLAUSIBLE_JOG_ANGLE: Real = std::f64::consts::FRAC_PI_2;
/// The largest plausible Cartesian or prismatic jog (m).
pub const PLAUSIBLE_JOG_LENGTH: Real = 1.0;
/// Radius of the cylinder [`default_tool_shapes`] puts between the flange and the TCP (m).
pub const DEFAULT_TOOL_RADIUS: Real = 0.02;

/// Passes the controller's notes on as warnings.
pub fn tell(cell: &mut Cell) {
    let Some(c) = cell.controller_mut() else {
        return;
    };
    let notes = c.take_notes();
    for n in &notes {
        (cell.warn)(&note_text(n));
    }
}

/// A note in script terms.
pub fn note_text(n: &Note) -> String {
    match n {
        Note::ImplausibleAngle {
            command,
            index,
            joint,
            value,
        } => format!(
            "{command}: joint {index} ({joint}) target {} rad = {}°, more than a full turn; joint values are radians: for {}° write deg({})",
            short(*value),
            fixed2(value.to_degrees()),
            short(*value),
            short(*value)
        ),
        Note::ToolWithoutShapes { offset } => format!(
            "the active tool has no collision shapes, but its TCP is {} mm from the flange: the tool is not checked against the cell; give it shapes with set_tool(tool(), default_tool_shapes()) (a {} mm-radius cylinder from the flange to the TCP) or set_tool(pose, [#{{ shape: ... }}])",
            fixed2(offset * 1e3),
            short(DEFAULT_TOOL_RADIUS * 1e3)
        ),
    }
}

fn fixed2(x: Real) -> String {
    super::display::fixed(x, 2)
}

/// The warning for an implausibly large jog, if it is one: `call` is the command as typed
/// with its argument replaced by `{}` (`jog_joint(2, {})`).
pub fn jog_warning(call: &str, value: Real, angle: bool) -> Option<String> {
    let with = |arg: String| call.replace("{}", &arg);
    if angle && value.abs() > PLAUSIBLE_JOG_ANGLE {
        Some(format!(
            "{}: {} rad = {}° is more than a quarter turn; angles are radians: for {}° write {}",
            with(short(value)),
            short(value),
            fixed2(value.to_degrees()),
            short(value),
            with(format!("deg({})", short(value)))
        ))
    } else if !angle && value.abs() > PLAUSIBLE_JOG_LENGTH {
        Some(format!(
            "{}: {} m = {} mm is a long way to jog; lengths are metres: for {} mm write {}",
            with(short(value)),
            short(value),
            short(value * 1e3),
            short(value),
            with(format!("mm({})", short(value)))
        ))
    } else {
        None
    }
}

/// One cylinder from the flange to the TCP of `tool` (flange → TCP), `None` when the TCP
/// is at the flange.
fn default_shape(tool: &crate::math::Pose) -> Option<Map> {
    let t = tool.translation.vector;
    let length = t.norm();
    if length <= crate::controller::TOOL_SHAPE_NOTE_DISTANCE {
        return None;
    }
    // The cylinder's z axis along flange → TCP, centred half way.
    let axis = Rotation::rotation_between(&Vec3::z(), &(t / length))
        .unwrap_or_else(|| Rotation::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI));
    let mut m = Map::new();
    m.insert("shape".into(), Dynamic::from("cylinder".to_string()));
    m.insert("radius".into(), Dynamic::from_float(DEFAULT_TOOL_RADIUS));
    m.insert("height".into(), Dynamic::from_float(length));
    m.insert("pose".into(), Dynamic::from(pose_from_parts(axis, t * 0.5)));
    Some(m)
}

pub fn register(engine: &mut Engine, cell: SharedCell) {
    super::reg!(
        engine,
        "default_tool_shapes",
        ["array"],
        move || -> Fallible<Array> {
            let mut g = cell.try_borrow_mut().map_err(|_| fail("controller busy"))?;
            let tool = g.controller()?.tool();
            default_shape(&tool)
                .map(|m| vec![Dynamic::from_map(m)])
                .ok_or_else(|| {
                    fail("default_tool_shapes: the TCP is at the flange; a tool needs a TCP away from it (set_tool(pose) first)")
                })
        }
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::translation;

    #[test]
    fn a_jog_of_five_radians_suggests_degrees() {
        let w = jog_warning("jog_joint(2, {})", 5.0, true).unwrap();
        assert!(w.starts_with("jog_joint(2, 5): 5 rad = 286.48°"), "{w}");
        assert!(w.ends_with("write jog_joint(2, deg(5))"), "{w}");
        assert_eq!(jog_warning("jog_joint(2, {})", 0.5, true), None);
        let w = jog_warning("jog_lin(\"z\", {})", -100.0, false).unwrap();
        assert!(w.contains("write jog_lin(\"z\", mm(-100))"), "{w}");
    }

    #[test]
    fn the_default_tool_shape_reaches_from_the_flange_to_the_tcp() {
        let m = default_shape(&translation(0.0, 0.3, 0.4)).unwrap();
        let p = m["pose"].clone_cast::<crate::math::Pose>();
        // The cylinder's ends: the centre ± half its height along its z axis.
        let h = m["height"].as_float().unwrap();
        assert!((h - 0.5).abs() < 1e-15);
        let end = p * nalgebra::Point3::new(0.0, 0.0, h / 2.0);
        let start = p * nalgebra::Point3::new(0.0, 0.0, -h / 2.0);
        assert!((end.coords - Vec3::new(0.0, 0.3, 0.4)).norm() < 1e-15);
        assert!(start.coords.norm() < 1e-15);
        assert!(default_shape(&translation(0.0, 0.0, 0.0005)).is_none());
    }
}
