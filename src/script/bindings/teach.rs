//! Teach-in commands: jogging (one joint, or the TCP along / about the axes of the world,
//! base or tool frame), re-teaching, a points table, the status line, trying a move, undo
//! and `help("name")`. They drive the same controller as the motion commands (a jog is a
//! `move_ptp_rel` or `move_lin_rel`), so `robosim run` and `robosim repl` share them.
//!
//! Units as everywhere: metres and radians (`jog_lin("z", mm(10))`, `jog_joint(1, deg(5))`).
//! Joints are numbered from 1 like a pendant's axes A1…A6, or named (`"shoulder_pan"`).

use super::advice::jog_warning;
use super::controller::{with_controller, SharedCell};
use super::display::{fixed, fixed_angle};
use super::{fail, lift, num, Fallible};
use crate::controller::{Controller, MoveOptions, RelFrame, Target};
use crate::math::{pose_from_parts, rot_axis, ypr_from_rotation, Axis, Pose, Real, Rotation};
use crate::script::journal::SharedJournal;
use rhai::{Dynamic, Engine, NativeCallContext};

/// The frame a jog is given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JogFrame {
    World,
    Base,
    Tool,
}

fn jog_frame(s: &str) -> Fallible<JogFrame> {
    match s {
        "world" => Ok(JogFrame::World),
        "base" => Ok(JogFrame::Base),
        "tool" => Ok(JogFrame::Tool),
        other => Err(fail(format!(
            "jog frame {other:?}: expected \"world\", \"base\" or \"tool\""
        ))),
    }
}

fn axis(s: &str) -> Fallible<Axis> {
    match s.to_ascii_lowercase().as_str() {
        "x" => Ok(Axis::X),
        "y" => Ok(Axis::Y),
        "z" => Ok(Axis::Z),
        other => Err(fail(format!(
            "jog axis {other:?}: expected \"x\", \"y\" or \"z\""
        ))),
    }
}

/// The index (0-based) of a joint given by 1-based number or by name.
fn joint_index(c: &Controller, j: &Dynamic) -> Fallible<usize> {
    let joints = &c.model().joints;
    let names = || {
        joints
            .iter()
            .map(|j| j.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    if let Ok(i) = j.as_int() {
        if i >= 1 && (i as usize) <= joints.len() {
            return Ok(i as usize - 1);
        }
        return Err(fail(format!(
            "jog_joint: joint {i} does not exist: {} has joints 1 to {} ({})",
            c.model().name,
            joints.len(),
            names()
        )));
    }
    if let Some(s) = j.read_lock::<rhai::ImmutableString>() {
        return joints
            .iter()
            .position(|jt| jt.name == s.as_str())
            .ok_or_else(|| {
                fail(format!(
                    "jog_joint: no joint named {:?} (joints: {})",
                    s.as_str(),
                    names()
                ))
            });
    }
    Err(fail(format!(
        "jog_joint: expected a joint number (1 to {}) or name, got {}",
        joints.len(),
        super::type_label(j)
    )))
}

/// A TCP jog as a relative LIN: translation `d` (m) along `axis`, or a rotation by `d` (rad)
/// about `axis` through the TCP, in `frame`.
fn jog_cartesian(
    c: &mut Controller,
    axis: Axis,
    d: Real,
    frame: JogFrame,
    rotate: bool,
) -> Result<crate::controller::MoveReport, crate::controller::ControllerError> {
    let mut v = crate::math::Vec3::zeros();
    v[axis.index()] = 1.0;
    let r_base = c.base().rotation;
    let (offset, rel) = match (frame, rotate) {
        (JogFrame::Tool, false) => (pose_from_parts(Rotation::identity(), v * d), RelFrame::Tool),
        (JogFrame::Tool, true) => (
            pose_from_parts(rot_axis(axis, d), crate::math::Vec3::zeros()),
            RelFrame::Tool,
        ),
        (JogFrame::Base, false) => (pose_from_parts(Rotation::identity(), v * d), RelFrame::Base),
        (JogFrame::Base, true) => (
            pose_from_parts(rot_axis(axis, d), crate::math::Vec3::zeros()),
            RelFrame::Base,
        ),
        // World axes seen from the base frame: v_base = R_wbᵀ v_world; a rotation about a
        // world axis is R_wbᵀ R R_wb in base coordinates.
        (JogFrame::World, false) => (
            pose_from_parts(Rotation::identity(), r_base.inverse() * (v * d)),
            RelFrame::Base,
        ),
        (JogFrame::World, true) => (
            pose_from_parts(
                r_base.inverse() * rot_axis(axis, d) * r_base,
                crate::math::Vec3::zeros(),
            ),
            RelFrame::Base,
        ),
    };
    c.move_lin_rel(&offset, rel, &MoveOptions::default())
}

fn fmt_joints(c: &Controller, q: &[Real]) -> String {
    let parts: Vec<String> = c
        .model()
        .joints
        .iter()
        .zip(q)
        .map(|(j, v)| {
            if j.motion.is_revolute() {
                fixed(v.to_degrees(), 2)
            } else {
                format!("{} mm", fixed(v * 1e3, 2))
            }
        })
        .collect();
    format!("[{}]°", parts.join(", "))
}

fn fmt_pose(p: &Pose) -> String {
    let t = p.translation.vector * 1e3;
    let [a, b, g] = ypr_from_rotation(&p.rotation).map(|x| fixed_angle(x.to_degrees(), 1));
    format!(
        "({}, {}, {}) mm ypr ({a}, {b}, {g})°",
        fixed(t.x, 1),
        fixed(t.y, 1),
        fixed(t.z, 1)
    )
}

/// The compact status line: joints (°, mm for prismatic), TCP in the base frame, the
/// configuration, and the clearance when a cell is loaded.
pub fn status_line(c: &mut Controller) -> String {
    let _ = c.flush();
    let q = c.joints().to_vec();
    let mut s = format!("q {}  tcp {}", fmt_joints(c, &q), fmt_pose(&c.tcp()));
    let label = c.config_of(&q).label();
    if !label.is_empty() {
        s.push_str(&format!("  {label}"));
    }
    if c.world().is_some_and(|w| !w.is_empty()) {
        if let Ok(Some(cl)) = c.clearance() {
            s.push_str(&format!(
                "  clearance {:.1} mm ({} – {})",
                cl.distance * 1e3,
                cl.a,
                cl.b
            ));
        }
    }
    s
}

/// A state as `where()` returns it, for people: like the status line, plus the time.
pub fn state_line(c: &Controller, q: &[Real], tcp: &Pose, config: &str, time: Real) -> String {
    let mut s = format!("q {}  tcp {}", fmt_joints(c, q), fmt_pose(tcp));
    if !config.is_empty() {
        s.push_str(&format!("  {config}"));
    }
    s.push_str(&format!("  t {} s", fixed(time, 3)));
    s
}

/// The taught points as a table: name, joints, TCP pose, configuration.
pub fn points_table(c: &Controller) -> String {
    if c.points().is_empty() {
        return "no taught points".to_string();
    }
    let width = c.points().iter().map(|p| p.name.len()).max().unwrap_or(0);
    c.points()
        .iter()
        .map(|p| {
            format!(
                "{:width$}  q {}  tcp {}  {}",
                p.name,
                fmt_joints(c, &p.joints),
                fmt_pose(&p.pose),
                p.config
            )
            .trim_end()
            .to_string()
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// One-line descriptions for `help("name")`, beside the registered signatures.
pub const HELP: &[(&str, &str)] = &[
    ("move_ptp", "point-to-point move: all joints on one synchronised profile; target = joints array, Pose, taught point name or target(pose, \"config\"); opts #{speed, accel, zone, profile} (fractions of the joints' maxima)"),
    ("move_lin", "straight TCP line to the target (orientation by slerp), opts #{speed (m/s), accel (m/s²), zone (m), profile}"),
    ("move_circ", "arc from the TCP through the via point's position to the target"),
    ("move_joints", "absolute joint PTP (rad / m)"),
    ("move_ptp_rel", "relative joint PTP by the given offsets (rad / m)"),
    ("move_lin_rel", "relative LIN by an offset Pose along the \"base\" or \"tool\" axes"),
    ("jog_joint", "jog one joint (number 1…n or name) by an increment (rad, m for prismatic joints): a PTP"),
    ("jog_lin", "jog the TCP along axis \"x\"|\"y\"|\"z\" by a distance (m) in the \"world\", \"base\" (default) or \"tool\" frame: a LIN"),
    ("jog_rot", "rotate the TCP about axis \"x\"|\"y\"|\"z\" through the TCP by an angle (rad) in the \"world\", \"base\" (default) or \"tool\" frame: a LIN"),
    ("teach", "teach (or re-teach) a point at the current joints; #{speed, zone, params} optional"),
    ("reteach", "re-teach an existing point at the current joints (an error if it does not exist)"),
    ("delete_point", "delete a taught point"),
    ("point", "a taught point: #{name, joints, pose, config, tool, base, speed, zone, params}"),
    ("points", "the names of the taught points"),
    ("list_points", "the taught points as a table: joints (°), TCP (mm, ypr °), configuration"),
    ("where", "the current state: #{joints, tcp, config, time}"),
    ("status", "the status line: joints, TCP, configuration, clearance when a cell is loaded"),
    ("try_move", "try a move to a target (PTP, or \"lin\"): () when it arrived, else the error message; the robot stays where it stopped (undo() returns)"),
    ("undo", "take back the last motion: a PTP back to the joints before it (REPL sessions only)"),
    ("save_points", "write the taught points to a points file (bare *.toml name, next to the program or in the REPL's directory)"),
    ("load_points", "replace the taught points by those of a points file"),
    ("help", "help(\"name\"): the signatures and description of a command"),
    ("use_robot", "the robot the program drives, by name in the robots directory"),
    ("set_tool", "the active tool (flange → TCP)"),
    ("set_base", "the active base frame (world → base); Cartesian targets are given in it"),
    ("speed", "speed override in percent (0, 100]"),
    ("clearance", "the smallest distance between the robot and the cell at the current joints"),
    ("default_tool_shapes", "collision shapes for the active tool: a 20 mm-radius cylinder from the flange to the TCP (set_tool(tool(), default_tool_shapes()))"),
    ("jtraj", "Robotics Toolbox jtraj(q0, q1, n | times[, qd0, qd1]): quintic joint trajectory, #{t, q, qd, qdd} (n steps: normalised time 0…1)"),
    ("mtraj", "mtraj(\"quintic\"|\"trapezoidal\", q0, q1, n | times): a 1-D generator on every axis, #{t, q, qd, qdd}"),
    ("trapezoidal", "trapezoidal(q0, q1, n | times[, #{v}]): scalar trapezoid (RTB), #{t, q, qd, qdd, t_blend, v}"),
    ("quintic", "quintic(q0, q1, n | times[, qd0, qd1]): scalar quintic (RTB), #{t, q, qd, qdd}"),
    ("ctraj", "ctraj(T0, T1, n | times): Cartesian straight line with a trapezoid, #{t, pose, s, sd, sdd, velocity, angular_velocity, acceleration, angular_acceleration}"),
    ("fmt", "fmt(x, decimals): a number (or array of numbers) as text with that many decimals, for printing"),
    ("round_to", "round_to(x, decimals): x rounded to that many decimals"),
];

/// `help()`: the commands with their one-line descriptions, and how to learn more.
pub fn command_list() -> String {
    let mut s = String::from("commands (help(\"name\") shows one with its signatures):\n");
    for (name, d) in HELP {
        s.push_str(&format!("  {name:20} {d}\n"));
    }
    s.push_str("  and the rest of the scripting API: docs/scripting.md (units: metres and radians; deg() and mm() convert)");
    s
}

/// `help("name")`: the registered signatures of `name` and its description.
pub fn help_text(engine: &Engine, name: &str) -> String {
    let sigs = crate::script::error::signatures_named(engine, name);
    let desc = HELP.iter().find(|(n, _)| *n == name).map(|(_, d)| *d);
    if sigs.is_empty() && desc.is_none() {
        let hint = crate::script::error::suggest_function(engine, name)
            .map(|s| format!("; did you mean {s}?"))
            .unwrap_or_default();
        return format!("no function named {name:?}{hint}; help() lists the commands");
    }
    let mut out = sigs
        .iter()
        .map(|s| s.replace("types::dynamic::Dynamic", "Dynamic"))
        .collect::<Vec<_>>()
        .join("\n");
    if let Some(d) = desc {
        if !out.is_empty() {
            out.push('\n');
        }
        out.push_str("  ");
        out.push_str(d);
    }
    out
}

/// Warns about an implausibly large Cartesian jog (see [`jog_warning`]).
fn jog_warn(cell: &SharedCell, call: &str, d: Real, angle: bool) {
    if let (Ok(g), Some(text)) = (cell.try_borrow(), jog_warning(call, d, angle)) {
        (g.warn)(&text);
    }
}

/// Creates the program's controller now (from `--robot`), if it does not exist yet.
pub fn ensure_controller(cell: &SharedCell) -> Fallible<()> {
    let mut g = cell.try_borrow_mut().map_err(|_| fail("controller busy"))?;
    g.controller()?;
    Ok(())
}

/// Registers the teach-in functions; `journal` keeps the motions `undo()` can take back.
pub fn register(engine: &mut Engine, cell: SharedCell, journal: SharedJournal) {
    use super::reg;
    let c = cell.clone();
    reg!(
        engine,
        "jog_joint",
        ["joint: number|string", "delta: number", "()"],
        move |j: Dynamic, d: Dynamic| -> Fallible<()> {
            let d = num(&d, "jog_joint: increment")?;
            let warn = c.try_borrow().map(|g| g.warn.clone()).ok();
            with_controller!(c, |ctl| {
                let i = joint_index(ctl, &j)?;
                let revolute = ctl.model().joints[i].motion.is_revolute();
                let call = match j.read_lock::<rhai::ImmutableString>() {
                    Some(name) => format!("jog_joint({:?}, {{}})", name.as_str()),
                    None => format!("jog_joint({}, {{}})", i + 1),
                };
                let warned = jog_warning(&call, d, revolute);
                if let (Some(w), Some(text)) = (&warn, &warned) {
                    w(text);
                }
                let mut dq = vec![0.0; ctl.model().dof()];
                dq[i] = d;
                let r = ctl.move_ptp_rel(&dq, &MoveOptions::default());
                // A target beyond a turn that follows from a warned increment is not warned
                // about again.
                let notes = ctl.take_notes();
                if let Some(w) = &warn {
                    for n in &notes {
                        let angle = matches!(n, crate::controller::Note::ImplausibleAngle { .. });
                        if !(angle && warned.is_some()) {
                            w(&super::advice::note_text(n));
                        }
                    }
                }
                lift(r.map_err(|e| e.in_command("jog_joint")))?;
                Ok(())
            })
        }
    );
    for (name, rotate) in [("jog_lin", false), ("jog_rot", true)] {
        let what = if rotate {
            "angle: number"
        } else {
            "distance: number"
        };
        let c = cell.clone();
        reg!(
            engine,
            name,
            ["axis: string", what, "()"],
            move |a: &str, d: Dynamic| -> Fallible<()> {
                let call = format!("{name}({a:?}, {{}})");
                let (a, d) = (axis(a)?, num(&d, name)?);
                jog_warn(&c, &call, d, rotate);
                with_controller!(c, |ctl| {
                    lift(
                        jog_cartesian(ctl, a, d, JogFrame::Base, rotate)
                            .map_err(|e| e.in_command(name)),
                    )?;
                    Ok(())
                })
            }
        );
        let c = cell.clone();
        reg!(
            engine,
            name,
            ["axis: string", what, "frame: string", "()"],
            move |a: &str, d: Dynamic, f: &str| -> Fallible<()> {
                let call = format!("{name}({a:?}, {{}}, {f:?})");
                let (a, d, f) = (axis(a)?, num(&d, name)?, jog_frame(f)?);
                jog_warn(&c, &call, d, rotate);
                with_controller!(c, |ctl| {
                    lift(jog_cartesian(ctl, a, d, f, rotate).map_err(|e| e.in_command(name)))?;
                    Ok(())
                })
            }
        );
    }
    let c = cell.clone();
    reg!(
        engine,
        "reteach",
        ["name: string", "()"],
        move |name: &str| -> Fallible<()> {
            with_controller!(c, |ctl| {
                let old = lift(ctl.point(name))?.clone();
                lift(ctl.teach(name, old.speed, old.zone, old.params))?;
                Ok(())
            })
        }
    );
    let c = cell.clone();
    reg!(
        engine,
        "list_points",
        ["string"],
        move || -> Fallible<String> { with_controller!(c, |ctl| Ok(points_table(ctl))) }
    );
    let c = cell.clone();
    reg!(engine, "status", ["string"], move || -> Fallible<String> {
        with_controller!(c, |ctl| Ok(status_line(ctl)))
    });
    for kinds in [false, true] {
        let c = cell.clone();
        let run = move |t: Dynamic, kind: &str| -> Fallible<Dynamic> {
            with_controller!(c, |ctl| {
                let target = super::controller::target(ctl, &t)?;
                let o = MoveOptions::default();
                let r = match kind {
                    "ptp" => ctl.move_ptp(&target, &o),
                    "lin" => ctl.move_lin(&target, &o),
                    other => {
                        return Err(fail(format!(
                            "try_move: kind {other:?}: expected \"ptp\" or \"lin\""
                        )))
                    }
                };
                Ok(match r {
                    Ok(_) => Dynamic::UNIT,
                    Err(e) => Dynamic::from(e.to_string()),
                })
            })
        };
        if kinds {
            reg!(
                engine,
                "try_move",
                ["target: joints|Pose|string", "kind: string", "() or string"],
                run
            );
        } else {
            reg!(
                engine,
                "try_move",
                ["target: joints|Pose|string", "() or string"],
                move |t: Dynamic| run(t, "ptp")
            );
        }
    }
    let c = cell.clone();
    let j = journal;
    reg!(engine, "undo", ["()"], move || -> Fallible<()> {
        let step = j.try_borrow_mut().ok().and_then(|mut j| j.pop_undo());
        let Some((from, to)) = step else {
            return Err(fail(
                "undo: no motion to undo (undo() takes back the motions of a robosim repl session)",
            ));
        };
        if let Ok(mut g) = j.try_borrow_mut() {
            g.undoing = Some((from.clone(), to.clone()));
        }
        let back = || -> Fallible<Result<_, crate::controller::ControllerError>> {
            with_controller!(c, |ctl| Ok(
                ctl.move_ptp(&Target::Joints(from.clone()), &MoveOptions::default())
            ))
        };
        let r = back();
        let failed_before_moving = match &r {
            Ok(Err(_)) => j.try_borrow().map(|g| g.undoing.is_some()).unwrap_or(false),
            Err(_) => true,
            Ok(Ok(_)) => false,
        };
        if let Ok(mut g) = j.try_borrow_mut() {
            if failed_before_moving {
                g.undoing = None;
                g.push_undo((from, to));
            }
            g.undoing = None;
        }
        lift(r?)?;
        Ok(())
    });
    reg!(
        engine,
        "help",
        ["name: string", "string"],
        |ctx: NativeCallContext, name: &str| -> String { help_text(ctx.engine(), name) }
    );
    reg!(engine, "help", ["string"], || -> String { command_list() });
}
