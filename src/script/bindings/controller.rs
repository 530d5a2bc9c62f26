//! The controller for scripts: motion commands, speeds, tool and base, taught points,
//! trajectory recording and cycle time, as global functions on the program's one robot
//! (like a KRL, RAPID or URScript program runs on its controller's robot).
//!
//! The controller is created by `use_robot("ur5")`, or on the first motion command from the
//! robot given with `--robot`. Controller errors become script errors (catchable with
//! `try { } catch (e) { }`) at the position of the command; the robot stays at its last
//! valid state.

use super::{fail, float_array, lift, num, num_vec, reg, type_label, Fallible, Robot};
use crate::capture::{Capture, CaptureObserver, SharedCapture};
use crate::controller::{Controller, MoveOptions, Origin, RelFrame, Speeds, Target, TaughtPoint};
use crate::kinematics::ik::Config;
use crate::log::{LogError, RecordRate, Recorder, RecorderOptions};
use crate::math::{Pose, Real};
use crate::motion::ProfileKind;
use crate::script::sandbox::RobotFiles;
use rhai::{Array, Dynamic, Engine, Map, NativeCallContext};
use std::cell::RefCell;
use std::path::PathBuf;
use std::rc::Rc;

/// The program's controller (created on first use) and where its files may live.
pub struct Cell {
    pub controller: Option<Controller>,
    files: Rc<RobotFiles>,
    /// Directory of the running program: points and recording files live only here.
    program_dir: Option<PathBuf>,
    /// The recording in progress, if any (shared with the controller's observer).
    pub log: SharedCapture,
    /// The current controller has a [`CaptureObserver`] on `log`.
    observed: bool,
    /// The robot file of the current controller (for the recording's metadata).
    robot_file: String,
    /// Rates for recordings started by `start_log`.
    pub log_rate: RecordRate,
    /// The program's name, for the recording's metadata.
    pub origin: String,
    /// The program's simulated-time limit (s), given to every controller it creates.
    pub max_sim_time: Real,
}

pub type SharedCell = Rc<RefCell<Cell>>;

impl Cell {
    pub fn new(files: Rc<RobotFiles>, program_dir: Option<PathBuf>) -> SharedCell {
        Rc::new(RefCell::new(Cell {
            controller: None,
            files,
            program_dir,
            log: Rc::new(RefCell::new(None)),
            observed: false,
            robot_file: String::new(),
            log_rate: RecordRate::default(),
            origin: String::new(),
            max_sim_time: crate::script::DEFAULT_MAX_SIM_TIME,
        }))
    }

    pub(super) fn controller(&mut self) -> Fallible<&mut Controller> {
        if self.controller.is_none() {
            let path = self.files.given().map_err(|_| {
                fail("no robot: call use_robot(\"name\") first, or run the program with --robot FILE")
            })?;
            let model = lift(crate::model::load_robot(&path))?;
            self.start(model, &path)?;
        }
        self.controller.as_mut().ok_or_else(|| fail("no robot"))
    }

    /// A new controller for `model`, in the `--scene` cell if one was given.
    fn start(
        &mut self,
        model: crate::model::RobotModel,
        robot_file: &std::path::Path,
    ) -> Fallible<()> {
        let mut c = Controller::new(model);
        lift(c.set_time_limit(self.max_sim_time))?;
        if let Some(scene) = &self.files.scene {
            let world = lift(crate::world::load_scene(scene))?;
            lift(c.set_world(Some(world)))?;
        }
        self.install(c, robot_file);
        Ok(())
    }

    /// Makes `c` the program's controller; a recording in progress follows the new robot.
    fn install(&mut self, c: Controller, robot_file: &std::path::Path) {
        self.controller = Some(c);
        self.observed = false;
        self.robot_file = robot_file.display().to_string();
        self.attach_log();
    }

    /// Connects the recording in the slot (if any) to the controller (if any).
    pub fn attach_log(&mut self) {
        let Some(c) = self.controller.as_mut() else {
            return;
        };
        {
            let Ok(mut slot) = self.log.try_borrow_mut() else {
                return;
            };
            let Some(capture) = slot.as_mut() else {
                return;
            };
            capture.attach(c.model(), &self.robot_file, c.time());
        }
        if !self.observed {
            c.add_observer(Box::new(CaptureObserver(self.log.clone())));
            self.observed = true;
        }
        self.log_robot_geometry();
    }

    /// Draws the robot's collision geometry in the recording (on attaching, and after the
    /// tool changed).
    pub fn log_robot_geometry(&mut self) {
        let (Some(c), Ok(mut slot)) = (self.controller.as_ref(), self.log.try_borrow_mut()) else {
            return;
        };
        if let Some(capture) = slot.as_mut() {
            capture.robot_geometry(c.model(), c.checker().shapes(), c.time());
        }
    }

    /// Starts recording to `recorder` (finishing a recording in progress).
    pub fn start_log(&mut self, recorder: Recorder) -> Result<(), LogError> {
        let old = self
            .log
            .borrow_mut()
            .replace(Capture::new(recorder, &self.origin));
        self.attach_log();
        match old {
            Some(c) => c.finish(),
            None => Ok(()),
        }
    }

    /// Finishes the recording in progress, if any.
    pub fn stop_log(&mut self) -> Result<(), LogError> {
        let old = self.log.borrow_mut().take();
        match old {
            Some(c) => c.finish(),
            None => Ok(()),
        }
    }

    /// A file of the program's directory, resolved by the one rule of [`crate::files`]
    /// (relative, inside the directory, no link out, regular files), with extension `ext`.
    /// `what` names the file in errors (`points file`, `recording file`, `scene file`).
    pub(super) fn program_path(
        &self,
        name: &str,
        ext: &str,
        what: &str,
        access: crate::files::Access,
    ) -> Fallible<PathBuf> {
        let Some(dir) = &self.program_dir else {
            return Err(fail(format!(
                "{what}s can only be used by a program run from a file"
            )));
        };
        let refused = |why: String| {
            fail(format!(
                "{what} {name:?} refused: {why}; give a name ending in .{ext}, relative to the program's directory"
            ))
        };
        let has_ext = std::path::Path::new(name)
            .extension()
            .is_some_and(|e| e == ext);
        if !has_ext {
            return Err(refused(format!("it does not end in .{ext}")));
        }
        crate::files::resolve(dir, name, access).map_err(refused)
    }
}

fn options(m: &Map) -> Fallible<MoveOptions> {
    let mut o = MoveOptions::default();
    for (k, v) in m {
        match k.as_str() {
            "speed" => o.speed = Some(num(v, "speed")?),
            "accel" | "acceleration" => o.acceleration = Some(num(v, "accel")?),
            "zone" => o.zone = Some(num(v, "zone")?),
            "profile" => {
                let s = v
                    .clone()
                    .into_string()
                    .map_err(|_| fail("profile: expected \"trapezoid\" or \"scurve\""))?;
                o.profile = Some(match s.as_str() {
                    "trapezoid" => ProfileKind::Trapezoid,
                    "scurve" => ProfileKind::SCurve {
                        jerk: m
                            .get("jerk")
                            .map(|j| num(j, "jerk"))
                            .transpose()?
                            .unwrap_or(DEFAULT_JERK),
                    },
                    other => {
                        return Err(fail(format!(
                            "profile {other:?}: expected \"trapezoid\" or \"scurve\""
                        )))
                    }
                });
            }
            "jerk" => {}
            other => {
                return Err(fail(format!(
                    "unknown move option {other:?}: expected speed, accel, zone, profile, jerk"
                )))
            }
        }
    }
    Ok(o)
}

/// Jerk limit of the normalised path parameter when a script asks for "scurve" without one.
pub const DEFAULT_JERK: Real = 50.0;

pub(super) fn target(c: &Controller, v: &Dynamic) -> Fallible<Target> {
    if let Some(a) = v.read_lock::<Array>() {
        return Ok(Target::Joints(num_vec(&a, "joints")?));
    }
    if let Some(p) = v.read_lock::<Pose>() {
        return Ok(Target::Pose {
            pose: *p,
            config: None,
        });
    }
    if let Some(name) = v.read_lock::<rhai::ImmutableString>() {
        return lift(c.point_target(name.as_str()));
    }
    if let Some(m) = v.read_lock::<Map>() {
        if let Some(j) = m.get("joints") {
            let a = j
                .read_lock::<Array>()
                .ok_or_else(|| fail("target.joints: expected an array of numbers"))?;
            return Ok(Target::Joints(num_vec(&a, "joints")?));
        }
        if let Some(p) = m.get("pose") {
            let pose = *p
                .read_lock::<Pose>()
                .ok_or_else(|| fail("target.pose: expected a Pose"))?;
            let config = match m.get("config") {
                Some(s) if !s.is_unit() => {
                    let s = s.clone().into_string().map_err(|_| {
                        fail("target.config: expected a label such as \"front up noflip\"")
                    })?;
                    Some(Config::parse(&s).map_err(fail)?)
                }
                _ => None,
            };
            return Ok(Target::Pose { pose, config });
        }
    }
    Err(fail(format!(
        "expected a target: joint values (array), a Pose, a taught point (its name or the map point() returns) or target(pose, \"config\"); got {}",
        type_label(v)
    )))
}

fn point_map(p: &TaughtPoint) -> Map {
    let mut m = Map::new();
    m.insert("name".into(), p.name.clone().into());
    m.insert(
        "joints".into(),
        Dynamic::from_array(float_array(p.joints.iter().copied())),
    );
    m.insert("pose".into(), Dynamic::from(p.pose));
    m.insert("config".into(), p.config.clone().into());
    m.insert("tool".into(), Dynamic::from(p.tool));
    m.insert("base".into(), Dynamic::from(p.base));
    m.insert(
        "speed".into(),
        p.speed.map(Dynamic::from_float).unwrap_or(Dynamic::UNIT),
    );
    m.insert(
        "zone".into(),
        p.zone.map(Dynamic::from_float).unwrap_or(Dynamic::UNIT),
    );
    let mut params = Map::new();
    for (k, v) in &p.params {
        params.insert(k.as_str().into(), toml_to_dynamic(v));
    }
    m.insert("params".into(), params.into());
    m
}

fn toml_to_dynamic(v: &toml::Value) -> Dynamic {
    match v {
        toml::Value::String(s) => s.clone().into(),
        toml::Value::Integer(i) => Dynamic::from_int(*i),
        toml::Value::Float(f) => Dynamic::from_float(*f),
        toml::Value::Boolean(b) => Dynamic::from_bool(*b),
        toml::Value::Array(a) => Dynamic::from_array(a.iter().map(toml_to_dynamic).collect()),
        toml::Value::Table(t) => {
            let m: Map = t
                .iter()
                .map(|(k, v)| (k.as_str().into(), toml_to_dynamic(v)))
                .collect();
            m.into()
        }
        toml::Value::Datetime(d) => d.to_string().into(),
    }
}

fn dynamic_to_toml(v: &Dynamic, what: &str) -> Fallible<toml::Value> {
    if let Ok(i) = v.as_int() {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(f) = v.as_float() {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(b) = v.as_bool() {
        return Ok(toml::Value::Boolean(b));
    }
    if let Some(s) = v.read_lock::<rhai::ImmutableString>() {
        return Ok(toml::Value::String(s.to_string()));
    }
    if let Some(a) = v.read_lock::<Array>() {
        return Ok(toml::Value::Array(
            a.iter()
                .map(|x| dynamic_to_toml(x, what))
                .collect::<Fallible<_>>()?,
        ));
    }
    if let Some(m) = v.read_lock::<Map>() {
        let mut t = toml::map::Map::new();
        for (k, x) in m.iter() {
            t.insert(k.to_string(), dynamic_to_toml(x, what)?);
        }
        return Ok(toml::Value::Table(t));
    }
    Err(fail(format!(
        "{what}: process parameters may be numbers, booleans, strings, arrays and maps, not {}",
        type_label(v)
    )))
}

fn sample_map(s: &crate::controller::RecordedSample) -> Map {
    let mut m = Map::new();
    m.insert("t".into(), Dynamic::from_float(s.time));
    m.insert(
        "q".into(),
        Dynamic::from_array(float_array(s.q.iter().copied())),
    );
    m.insert(
        "qd".into(),
        Dynamic::from_array(float_array(s.qd.iter().copied())),
    );
    m.insert(
        "qdd".into(),
        Dynamic::from_array(float_array(s.qdd.iter().copied())),
    );
    m.insert("tcp".into(), Dynamic::from(s.tcp));
    m
}

fn report_map(r: &crate::controller::MoveReport) -> Map {
    let mut m = Map::new();
    m.insert("command".into(), r.command.into());
    m.insert("duration".into(), Dynamic::from_float(r.duration));
    m.insert(
        "profile_duration".into(),
        Dynamic::from_float(r.profile_duration),
    );
    m.insert("cycles".into(), Dynamic::from_int(r.cycles as rhai::INT));
    m.insert(
        "zone".into(),
        r.zone.map(Dynamic::from_float).unwrap_or(Dynamic::UNIT),
    );
    m
}

/// Runs `$body` with `$c` bound to the program's controller (created on first use from the
/// `--robot` file); a busy or missing controller is a script error.
macro_rules! with_controller {
    ($cell:expr, |$c:ident| $body:expr) => {{
        let mut guard = $cell
            .try_borrow_mut()
            .map_err(|_| $crate::script::bindings::fail("controller busy"))?;
        let $c = guard.controller()?;
        $body
    }};
}
pub(crate) use with_controller;

/// The script position of a native call, as the controller's plain [`Origin`].
fn origin_of(ctx: &NativeCallContext) -> Origin {
    let pos = ctx.call_position();
    Origin {
        file: ctx.call_source().unwrap_or_default().to_string(),
        line: pos.line().unwrap_or(0) as u32,
        column: pos.position().unwrap_or(0) as u32,
    }
}

/// [`with_controller!`] for a motion command: the controller gets the call's script
/// position ([`Controller::set_origin`]) for the events of this command's motion, cleared
/// again afterwards.
macro_rules! with_controller_at {
    ($cell:expr, $ctx:expr, |$c:ident| $body:expr) => {
        with_controller!($cell, |ctl| {
            ctl.set_origin(Some($crate::script::bindings::controller::origin_of(&$ctx)));
            let r = (|$c: &mut $crate::controller::Controller| $body)(&mut *ctl);
            ctl.set_origin(None);
            r
        })
    };
}

/// Registers the controller functions, all sharing `cell`.
pub fn register(engine: &mut Engine, cell: SharedCell) {
    let c = cell.clone();
    engine.register_fn("use_robot", move |name: &str| -> Fallible<Robot> {
        let mut g = c.try_borrow_mut().map_err(|_| fail("controller busy"))?;
        let path = g.files.by_name(name).map_err(fail)?;
        let model = lift(crate::model::load_robot(&path))?;
        g.start(model.clone(), &path)?;
        Ok(Robot::new(model))
    });
    let c = cell.clone();
    engine.register_fn("use_robot", move |r: Robot| -> Fallible<()> {
        let mut g = c.try_borrow_mut().map_err(|_| fail("controller busy"))?;
        let name = r.model.name.clone();
        g.start((*r.model).clone(), std::path::Path::new(&name))
    });

    // Recording.
    let c = cell.clone();
    engine.register_fn("start_log", move |file: &str| -> Fallible<()> {
        let mut g = c.try_borrow_mut().map_err(|_| fail("controller busy"))?;
        let path = g.program_path(file, "mcap", "recording file", crate::files::Access::Write)?;
        if let Some(ctl) = g.controller.as_mut() {
            lift(ctl.flush())?;
        }
        let opts = RecorderOptions {
            rate: g.log_rate,
            ..Default::default()
        };
        let rec = lift(Recorder::create(&path, opts))?;
        lift(g.start_log(rec))
    });
    let c = cell.clone();
    engine.register_fn("stop_log", move || -> Fallible<()> {
        let mut g = c.try_borrow_mut().map_err(|_| fail("controller busy"))?;
        if let Some(ctl) = g.controller.as_mut() {
            lift(ctl.flush())?;
        }
        lift(g.stop_log())
    });

    // Moves: target, optional options map.
    for (name, kind) in [("move_ptp", 0), ("move_lin", 1)] {
        let c = cell.clone();
        reg!(
            engine,
            name,
            ["target: joints|Pose|point|target()", "map"],
            move |ctx: NativeCallContext, t: Dynamic| -> Fallible<Map> {
                with_controller_at!(c, ctx, |ctl| {
                    let t = target(ctl, &t)?;
                    let r = if kind == 0 {
                        ctl.move_ptp(&t, &MoveOptions::default())
                    } else {
                        ctl.move_lin(&t, &MoveOptions::default())
                    };
                    Ok(report_map(&lift(r)?))
                })
            },
        );
        let c = cell.clone();
        reg!(
            engine,
            name,
            ["target: joints|Pose|point|target()", "opts: map", "map"],
            move |ctx: NativeCallContext, t: Dynamic, o: Map| -> Fallible<Map> {
                with_controller_at!(c, ctx, |ctl| {
                    let t = target(ctl, &t)?;
                    let o = options(&o)?;
                    let r = if kind == 0 {
                        ctl.move_ptp(&t, &o)
                    } else {
                        ctl.move_lin(&t, &o)
                    };
                    Ok(report_map(&lift(r)?))
                })
            },
        );
    }
    let c = cell.clone();
    reg!(
        engine,
        "move_joints",
        ["joints: array (rad, m)", "map"],
        move |ctx: NativeCallContext, q: Array| -> Fallible<Map> {
            with_controller_at!(c, ctx, |ctl| Ok(report_map(&lift(
                ctl.move_joints(&num_vec(&q, "joints")?, &MoveOptions::default())
            )?)))
        },
    );
    let c = cell.clone();
    reg!(
        engine,
        "move_joints",
        ["joints: array (rad, m)", "opts: map", "map"],
        move |ctx: NativeCallContext, q: Array, o: Map| -> Fallible<Map> {
            with_controller_at!(c, ctx, |ctl| Ok(report_map(&lift(
                ctl.move_joints(&num_vec(&q, "joints")?, &options(&o)?)
            )?)))
        },
    );
    let c = cell.clone();
    reg!(
        engine,
        "move_circ",
        [
            "via: joints|Pose|point",
            "target: joints|Pose|point|target()",
            "map"
        ],
        move |ctx: NativeCallContext, via: Dynamic, t: Dynamic| -> Fallible<Map> {
            with_controller_at!(c, ctx, |ctl| {
                let (via, t) = (target(ctl, &via)?, target(ctl, &t)?);
                Ok(report_map(&lift(ctl.move_circ(
                    &via,
                    &t,
                    &MoveOptions::default(),
                ))?))
            })
        },
    );
    let c = cell.clone();
    reg!(
        engine,
        "move_circ",
        [
            "via: joints|Pose|point",
            "target: joints|Pose|point|target()",
            "opts: map",
            "map"
        ],
        move |ctx: NativeCallContext, via: Dynamic, t: Dynamic, o: Map| -> Fallible<Map> {
            with_controller_at!(c, ctx, |ctl| {
                let (via, t) = (target(ctl, &via)?, target(ctl, &t)?);
                Ok(report_map(&lift(ctl.move_circ(&via, &t, &options(&o)?))?))
            })
        },
    );
    let rel = |s: &str| -> Fallible<RelFrame> {
        match s {
            "base" => Ok(RelFrame::Base),
            "tool" => Ok(RelFrame::Tool),
            other => Err(fail(format!(
                "frame {other:?}: expected \"base\" or \"tool\""
            ))),
        }
    };
    let c = cell.clone();
    reg!(
        engine,
        "move_lin_rel",
        ["offset: Pose", "frame: \"base\"|\"tool\"", "map"],
        move |ctx: NativeCallContext, offset: Pose, frame: &str| -> Fallible<Map> {
            let f = rel(frame)?;
            with_controller_at!(c, ctx, |ctl| Ok(report_map(&lift(ctl.move_lin_rel(
                &offset,
                f,
                &MoveOptions::default()
            ))?)))
        },
    );
    let c = cell.clone();
    reg!(
        engine,
        "move_lin_rel",
        [
            "offset: Pose",
            "frame: \"base\"|\"tool\"",
            "opts: map",
            "map"
        ],
        move |ctx: NativeCallContext, offset: Pose, frame: &str, o: Map| -> Fallible<Map> {
            let f = rel(frame)?;
            with_controller_at!(c, ctx, |ctl| Ok(report_map(&lift(ctl.move_lin_rel(
                &offset,
                f,
                &options(&o)?
            ))?)))
        },
    );
    let c = cell.clone();
    reg!(
        engine,
        "move_ptp_rel",
        ["offsets: array (rad, m)", "map"],
        move |ctx: NativeCallContext, dq: Array| -> Fallible<Map> {
            with_controller_at!(c, ctx, |ctl| Ok(report_map(&lift(
                ctl.move_ptp_rel(&num_vec(&dq, "offsets")?, &MoveOptions::default())
            )?)))
        },
    );
    engine.register_fn("target", |pose: Pose, config: &str| -> Fallible<Map> {
        Config::parse(config).map_err(fail)?;
        let mut m = Map::new();
        m.insert("pose".into(), Dynamic::from(pose));
        m.insert("config".into(), config.into());
        Ok(m)
    });

    // Time, speeds, frames.
    let c = cell.clone();
    reg!(
        engine,
        "wait",
        ["seconds: number", "()"],
        move |ctx: NativeCallContext, s: Dynamic| -> Fallible<()> {
            let s = num(&s, "wait: seconds")?;
            with_controller_at!(c, ctx, |ctl| lift(ctl.wait(s)))
        },
    );
    let c = cell.clone();
    engine.register_fn("sim_time_limit", move || -> Fallible<Real> {
        let g = c.try_borrow().map_err(|_| fail("controller busy"))?;
        Ok(g.controller
            .as_ref()
            .map(|ctl| ctl.time_limit())
            .unwrap_or(g.max_sim_time))
    });
    let c = cell.clone();
    reg!(
        engine,
        "set_sim_time_limit",
        ["seconds: number", "()"],
        move |s: Dynamic| -> Fallible<()> {
            let s = num(&s, "set_sim_time_limit: seconds")?;
            let max = c
                .try_borrow()
                .map_err(|_| fail("controller busy"))?
                .max_sim_time;
            if s > max {
                return Err(fail(format!(
                    "set_sim_time_limit({s} s): a program may lower its simulated-time limit, not raise it above {max} s (robosim run --max-sim-time)"
                )));
            }
            with_controller!(c, |ctl| lift(ctl.set_time_limit(s)))
        },
    );
    let c = cell.clone();
    engine.register_fn("speed", move |p: Dynamic| -> Fallible<()> {
        let p = num(&p, "speed: percent")?;
        with_controller!(c, |ctl| lift(ctl.set_override(p)))
    });
    let c = cell.clone();
    engine.register_fn("ptp_speed", move |f: Dynamic| -> Fallible<()> {
        let f = num(&f, "ptp_speed: fraction")?;
        with_controller!(c, |ctl| {
            let s = Speeds {
                ptp_velocity: f,
                ..ctl.speeds().clone()
            };
            lift(ctl.set_speeds(s))
        })
    });
    let c = cell.clone();
    engine.register_fn("lin_speed", move |v: Dynamic| -> Fallible<()> {
        let v = num(&v, "lin_speed: m/s")?;
        with_controller!(c, |ctl| {
            let s = Speeds {
                lin_velocity: v,
                ..ctl.speeds().clone()
            };
            lift(ctl.set_speeds(s))
        })
    });
    let c = cell.clone();
    engine.register_fn("lin_speed", move |v: Dynamic, a: Dynamic| -> Fallible<()> {
        let (v, a) = (num(&v, "lin_speed: m/s")?, num(&a, "lin_speed: m/s²")?);
        with_controller!(c, |ctl| {
            let s = Speeds {
                lin_velocity: v,
                lin_acceleration: a,
                ..ctl.speeds().clone()
            };
            lift(ctl.set_speeds(s))
        })
    });
    let c = cell.clone();
    engine.register_fn("set_tool", move |p: Pose| -> Fallible<()> {
        with_controller!(c, |ctl| lift(ctl.set_tool(p)))
    });
    let c = cell.clone();
    engine.register_fn("set_base", move |p: Pose| -> Fallible<()> {
        with_controller!(c, |ctl| lift(ctl.set_base(p)))
    });
    let c = cell.clone();
    engine.register_fn("tool", move || -> Fallible<Pose> {
        with_controller!(c, |ctl| Ok(ctl.tool()))
    });
    let c = cell.clone();
    engine.register_fn("base", move || -> Fallible<Pose> {
        with_controller!(c, |ctl| Ok(ctl.base()))
    });
    let c = cell.clone();
    engine.register_fn("where", move || -> Fallible<Map> {
        with_controller!(c, |ctl| {
            lift(ctl.flush())?;
            let q = ctl.joints().to_vec();
            let mut m = Map::new();
            m.insert(
                "joints".into(),
                Dynamic::from_array(float_array(q.iter().copied())),
            );
            m.insert("tcp".into(), Dynamic::from(ctl.tcp()));
            m.insert("config".into(), ctl.config_of(&q).label().into());
            m.insert("time".into(), Dynamic::from_float(ctl.time()));
            Ok(m)
        })
    });
    let c = cell.clone();
    engine.register_fn("joints", move || -> Fallible<Array> {
        with_controller!(c, |ctl| {
            lift(ctl.flush())?;
            Ok(float_array(ctl.joints().iter().copied()))
        })
    });
    let c = cell.clone();
    engine.register_fn("tcp", move || -> Fallible<Pose> {
        with_controller!(c, |ctl| {
            lift(ctl.flush())?;
            Ok(ctl.tcp())
        })
    });
    let c = cell.clone();
    engine.register_fn("cycle_time", move || -> Fallible<Real> {
        with_controller!(c, |ctl| {
            lift(ctl.flush())?;
            Ok(ctl.cycle_time())
        })
    });
    let c = cell.clone();
    engine.register_fn("reset_cycle_time", move || -> Fallible<()> {
        with_controller!(c, |ctl| {
            lift(ctl.flush())?;
            ctl.reset_cycle_time();
            Ok(())
        })
    });
    let c = cell.clone();
    engine.register_fn("move_duration", move || -> Fallible<Real> {
        with_controller!(c, |ctl| {
            lift(ctl.flush())?;
            Ok(ctl.last_move().map(|r| r.duration).unwrap_or(0.0))
        })
    });
    let c = cell.clone();
    engine.register_fn("set_cycle", move |dt: Dynamic| -> Fallible<()> {
        let dt = num(&dt, "set_cycle: seconds")?;
        with_controller!(c, |ctl| lift(ctl.set_interpolation_cycle(dt)))
    });
    let c = cell.clone();
    engine.register_fn("record", move |on: bool| -> Fallible<()> {
        with_controller!(c, |ctl| {
            ctl.set_recording(on);
            Ok(())
        })
    });
    let c = cell.clone();
    engine.register_fn("trajectory", move || -> Fallible<Array> {
        with_controller!(c, |ctl| {
            lift(ctl.flush())?;
            Ok(ctl
                .recorded()
                .iter()
                .map(|s| Dynamic::from_map(sample_map(s)))
                .collect())
        })
    });
    let c = cell.clone();
    engine.register_fn("clear_trajectory", move || -> Fallible<()> {
        with_controller!(c, |ctl| {
            ctl.clear_recording();
            Ok(())
        })
    });

    // Taught points.
    let c = cell.clone();
    engine.register_fn("teach", move |name: &str| -> Fallible<Map> {
        with_controller!(c, |ctl| Ok(point_map(lift(ctl.teach(
            name,
            None,
            None,
            Default::default()
        ))?)))
    });
    let c = cell.clone();
    engine.register_fn("teach", move |name: &str, extra: Map| -> Fallible<Map> {
        let mut speed = None;
        let mut zone = None;
        let mut params = std::collections::BTreeMap::new();
        for (k, v) in &extra {
            match k.as_str() {
                "speed" => speed = Some(num(v, "speed")?),
                "zone" => zone = Some(num(v, "zone")?),
                "params" => {
                    let m = v
                        .read_lock::<Map>()
                        .ok_or_else(|| fail("params: expected a map"))?;
                    for (pk, pv) in m.iter() {
                        params.insert(pk.to_string(), dynamic_to_toml(pv, pk)?);
                    }
                }
                other => {
                    return Err(fail(format!(
                        "unknown teach option {other:?}: expected speed, zone, params"
                    )))
                }
            }
        }
        with_controller!(c, |ctl| Ok(point_map(lift(
            ctl.teach(name, speed, zone, params)
        )?)))
    });
    let c = cell.clone();
    engine.register_fn("point", move |name: &str| -> Fallible<Map> {
        with_controller!(c, |ctl| Ok(point_map(lift(ctl.point(name))?)))
    });
    let c = cell.clone();
    engine.register_fn("points", move || -> Fallible<Array> {
        with_controller!(c, |ctl| Ok(ctl
            .points()
            .iter()
            .map(|p| Dynamic::from(p.name.clone()))
            .collect()))
    });
    let c = cell.clone();
    engine.register_fn("delete_point", move |name: &str| -> Fallible<()> {
        with_controller!(c, |ctl| {
            lift(ctl.remove_point(name))?;
            Ok(())
        })
    });
    let c = cell.clone();
    engine.register_fn("save_points", move |file: &str| -> Fallible<()> {
        let mut g = c.try_borrow_mut().map_err(|_| fail("controller busy"))?;
        let path = g.program_path(file, "toml", "points file", crate::files::Access::Write)?;
        let text = g.controller()?.points_text();
        crate::files::write_atomic(&path, text.as_bytes())
            .map_err(|e| fail(format!("{}: cannot write points file: {e}", path.display())))
    });
    let c = cell;
    engine.register_fn("load_points", move |file: &str| -> Fallible<rhai::INT> {
        let mut g = c.try_borrow_mut().map_err(|_| fail("controller busy"))?;
        let path = g.program_path(file, "toml", "points file", crate::files::Access::Read)?;
        let text = crate::files::read_text(&path)
            .map_err(|e| fail(format!("{}: cannot read points file: {e}", path.display())))?;
        let n = lift(
            g.controller()?
                .load_points_text(&text, &path.display().to_string()),
        )?;
        Ok(n as rhai::INT)
    });
}

/// Completes a pending blended move and reports the controller's cycle time.
pub fn finish(cell: &SharedCell) -> crate::script::RunReport {
    let Ok(mut g) = cell.try_borrow_mut() else {
        return Default::default();
    };
    match g.controller.as_mut() {
        Some(c) => {
            let _ = c.flush();
            crate::script::RunReport {
                robot: Some(c.model().name.clone()),
                cycle_time: Some(c.cycle_time()),
                time: Some(c.time()),
            }
        }
        None => Default::default(),
    }
}
