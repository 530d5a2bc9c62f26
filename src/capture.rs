//! The adapter between the controller and the recorder: a [`CycleObserver`] that takes
//! every link frame of each cycle from the controller's forward kinematics
//! ([`Sample::fk`]) and feeds plain data to [`crate::log::Recorder`] (only on the cycles
//! that write frames). It is the only module that knows both layers.
//!
//! A [`Capture`] lives in a shared slot ([`SharedCapture`]): the controller's observer, the
//! script's `print` hook and `stop_log()` all reach it there; emptying the slot drops the
//! recorder, which finishes the file.

use crate::controller::{CycleObserver, Event, Origin, Sample};
use crate::kinematics::{forward_kinematics, FkData};
use crate::log::{CycleData, Level, LogError, NamedFrame, Recorder, RecordingInfo, SceneObject};
use crate::math::{Pose, Real, Vec3};
use crate::model::RobotModel;
use crate::world::{Owner, RobotShape, World};
use std::cell::RefCell;
use std::rc::Rc;

struct Kinematics {
    model: RobotModel,
    fk: FkData,
    names: Vec<String>,
    frames: Vec<NamedFrame>,
}

/// A recording in progress.
pub struct Capture {
    recorder: Recorder,
    kin: Option<Kinematics>,
    info: RecordingInfo,
    /// Simulated time (s) of the last cycle seen.
    time: Real,
    last_tcp: Option<Pose>,
    dt: Real,
    /// The first write error; recording stops there.
    error: Option<LogError>,
    /// The world revision last written to `/scene/static` (`None`: no cell seen yet).
    cell_revision: Option<u64>,
    /// Contacts reported for a planned move, written when the robot gets there (or when the
    /// move stops short of them): time (s), point (world, m), the two bodies.
    pending_contacts: Vec<(Real, Vec3, String)>,
}

/// The slot a capture lives in, shared by the observer and the script bindings.
pub type SharedCapture = Rc<RefCell<Option<Capture>>>;

impl Capture {
    /// A capture writing to `recorder`; `script` names the program in the metadata.
    pub fn new(recorder: Recorder, script: &str) -> Capture {
        Capture {
            recorder,
            kin: None,
            info: RecordingInfo {
                script: script.to_string(),
                ..Default::default()
            },
            time: 0.0,
            last_tcp: None,
            dt: 0.0,
            error: None,
            cell_revision: None,
            pending_contacts: Vec::new(),
        }
    }

    /// The robot whose cycles follow (written to the metadata on first attach).
    pub fn attach(&mut self, model: &RobotModel, robot_file: &str, time: Real) {
        let mut names = vec!["base".to_string()];
        names.extend(model.joints.iter().map(|j| j.name.clone()));
        names.extend(["flange".to_string(), "tcp".to_string()]);
        let frames = names
            .iter()
            .map(|n| NamedFrame {
                name: n.clone(),
                world_from_frame: Pose::identity(),
            })
            .collect();
        self.kin = Some(Kinematics {
            fk: FkData::new(model),
            names: model.joints.iter().map(|j| j.name.clone()).collect(),
            model: model.clone(),
            frames,
        });
        self.info.robot = model.name.clone();
        self.info.robot_file = robot_file.to_string();
        self.time = time;
        self.last_tcp = None;
        self.cell_revision = None;
        self.recorder.robot_changed();
        let r = self.recorder.metadata(&self.info);
        self.keep(r);
    }

    /// The robot's explicit collision shapes (link shapes from the robot file and the
    /// tool's), drawn on `/scene/static` frame-locked to their link frame (the tool's to
    /// `flange`). The capsules generated from the joint table are left out: the link
    /// skeleton shows them.
    pub fn robot_geometry(&mut self, model: &RobotModel, shapes: &[RobotShape], time: Real) {
        if self.error.is_some() {
            return;
        }
        let objects = shapes
            .iter()
            .filter(|s| !s.generated)
            .map(|s| SceneObject {
                name: match s.owner {
                    Owner::Link(i) => model.joints[i].name.clone(),
                    Owner::Tool => "flange".to_string(),
                },
                shape: s.shape.clone(),
                placement: s.frame_from_shape,
            })
            .collect();
        let r = self.recorder.robot_geometry(time, objects);
        self.keep(r);
    }

    fn keep(&mut self, r: Result<(), LogError>) {
        if let Err(e) = r {
            self.error.get_or_insert(e);
        }
    }

    /// Records one cycle (nothing before a robot is attached or after a write error).
    pub fn cycle(&mut self, s: &Sample<'_>) {
        if self.error.is_some() {
            return;
        }
        if self.kin.is_none() {
            return;
        }
        match s.world {
            Some(w) if self.cell_revision != Some(w.revision()) => {
                self.cell_revision = Some(w.revision());
                let (obstacles, attached) = cell_objects(w);
                let r = self.recorder.cell(s.time, obstacles, attached);
                self.keep(r);
            }
            None if self.cell_revision.is_some() => {
                self.cell_revision = None;
                let r = self.recorder.cell(s.time, Vec::new(), None);
                self.keep(r);
            }
            _ => {}
        }
        let Some(k) = self.kin.as_mut() else {
            return;
        };
        // Link frames only for the cycles that write /tf or /scene: the controller's own
        // forward kinematics of this cycle, else computed here.
        if self.recorder.next_cycle_needs_frames() {
            let fk = match s.fk {
                Some(fk) => fk,
                None => {
                    if forward_kinematics(&k.model, &mut k.fk, s.q).is_err() {
                        return;
                    }
                    &k.fk
                }
            };
            let n = k.frames.len();
            k.frames[0].world_from_frame = k.model.base;
            for (f, p) in k.frames[1..n - 2].iter_mut().zip(&fk.world_from_link) {
                f.world_from_frame = *p;
            }
            k.frames[n - 2].world_from_frame = fk.world_from_flange;
            k.frames[n - 1].world_from_frame = s.world_from_tcp;
        }
        let dt = s.time - self.time;
        if dt > 0.0 {
            self.dt = dt;
        }
        let (speed, angular_speed) = match (self.last_tcp, self.dt > 0.0) {
            (Some(prev), true) => {
                let d = prev.inverse() * s.world_from_tcp;
                (
                    (s.world_from_tcp.translation.vector - prev.translation.vector).norm()
                        / self.dt,
                    d.rotation.angle() / self.dt,
                )
            }
            _ => (0.0, 0.0),
        };
        self.time = s.time;
        self.last_tcp = Some(s.world_from_tcp);
        let data = CycleData {
            time: s.time,
            joint_names: &k.names,
            q: s.q,
            qd: s.qd,
            qdd: s.qdd,
            frames: &k.frames,
            world_from_tcp: s.world_from_tcp,
            speed,
            angular_speed,
            world_from_user_base: s.world_from_base,
        };
        let r = self.recorder.cycle(&data);
        self.keep(r);
        if !self.pending_contacts.is_empty() {
            self.write_contacts(Some(s.time));
        }
    }

    /// Writes the pending collision markers due by `until` (all of them for `None`).
    fn write_contacts(&mut self, until: Option<Real>) {
        let due = |t: Real| until.is_none_or(|u| t <= u + 1e-12);
        let (now, later): (Vec<_>, Vec<_>) = std::mem::take(&mut self.pending_contacts)
            .into_iter()
            .partition(|c| due(c.0));
        self.pending_contacts = later;
        for (_, point, what) in now {
            let r = self.recorder.collision(self.time, point, &what);
            self.keep(r);
        }
    }

    /// Records a controller event on `/log` (a taught point also on `/tf` and `/scene`).
    pub fn event(&mut self, e: &Event) {
        if self.error.is_some() {
            return;
        }
        if matches!(e, Event::Error { .. } | Event::MoveFinished { .. }) {
            self.write_contacts(None);
        }
        let r = match e {
            Event::Contact {
                command,
                contact,
                time,
            } => {
                // The marker sits between the two witness points (equal for a touch).
                let point = (contact.point_a + contact.point_b) * 0.5;
                let what = format!("{} / {}", contact.a, contact.b);
                self.pending_contacts.push((*time, point, what.clone()));
                self.recorder.log(
                    self.time,
                    Level::Warning,
                    "controller",
                    &format!(
                        "{command}: contact {what} at ({:.1}, {:.1}, {:.1}) mm, distance {:.1} mm, at t = {time:.3} s",
                        point.x * 1e3,
                        point.y * 1e3,
                        point.z * 1e3,
                        contact.distance * 1e3
                    ),
                    "",
                    0,
                )
            }
            Event::MoveStarted {
                command,
                description,
                time,
                origin,
                ..
            } => self.log_command(*time, origin.as_ref(), |at| {
                format!("{command}{at} started: {description}")
            }),
            Event::MoveFinished {
                command,
                time,
                duration,
                origin,
            } => self.log_command(*time, origin.as_ref(), |at| {
                format!("{command}{at} finished after {duration:.3} s")
            }),
            Event::Error { message, time } => {
                self.recorder
                    .log(*time, Level::Error, "controller", message, "", 0)
            }
            Event::Taught { name, time } => {
                let pose = self.last_tcp.unwrap_or_else(|| {
                    self.kin
                        .as_ref()
                        .map(|k| k.frames[k.frames.len() - 1].world_from_frame)
                        .unwrap_or_else(Pose::identity)
                });
                let r = self.recorder.taught_point(*time, name, pose);
                r.and_then(|_| {
                    self.recorder.log(
                        *time,
                        Level::Info,
                        "controller",
                        &format!("taught point {name}"),
                        "",
                        0,
                    )
                })
            }
        };
        self.keep(r);
    }

    /// A controller event of the command given at `origin` on `/log`: `foxglove.Log`'s `file`
    /// and `line` are the origin's (the recording's script if the origin names no file; none
    /// without a line), and `text` gets the message's " (line N)" (empty without a line).
    fn log_command(
        &mut self,
        time: Real,
        origin: Option<&Origin>,
        text: impl FnOnce(&str) -> String,
    ) -> Result<(), LogError> {
        let (file, line, at) = match origin {
            Some(o) if o.line > 0 => {
                let file = if o.file.is_empty() {
                    self.info.script.clone()
                } else {
                    o.file.clone()
                };
                (file, o.line, format!(" (line {})", o.line))
            }
            _ => (String::new(), 0, String::new()),
        };
        self.recorder
            .log(time, Level::Info, "controller", &text(&at), &file, line)
    }

    /// A line of script output (or an error) at the current simulated time.
    pub fn message(&mut self, level: Level, name: &str, text: &str, file: &str, line: u32) {
        if self.error.is_some() {
            return;
        }
        let r = self.recorder.log(self.time, level, name, text, file, line);
        self.keep(r);
    }

    /// Finishes the file; the first error met while recording, if any.
    pub fn finish(self) -> Result<(), LogError> {
        let Capture {
            recorder, error, ..
        } = self;
        let finished = recorder.finish();
        match error {
            Some(e) => Err(e),
            None => finished,
        }
    }
}

/// The cell's free objects (world poses) and the attached one (its pose in the TCP frame).
fn cell_objects(w: &World) -> (Vec<SceneObject>, Option<SceneObject>) {
    let obstacles = w
        .objects()
        .map(|o| SceneObject {
            name: o.name.clone(),
            shape: o.shape.clone(),
            placement: o.world_from_object,
        })
        .collect();
    let attached = w.grasp.as_ref().map(|g| SceneObject {
        name: g.body.object.name.clone(),
        shape: g.body.object.shape.clone(),
        placement: g.tcp_from_object,
    });
    (obstacles, attached)
}

/// The controller's observer: forwards to the capture in the slot, if there is one.
pub struct CaptureObserver(pub SharedCapture);

impl CycleObserver for CaptureObserver {
    fn cycle(&mut self, sample: &Sample<'_>) {
        if let Ok(mut slot) = self.0.try_borrow_mut() {
            if let Some(c) = slot.as_mut() {
                c.cycle(sample);
            }
        }
    }

    fn event(&mut self, event: &Event) {
        if let Ok(mut slot) = self.0.try_borrow_mut() {
            if let Some(c) = slot.as_mut() {
                c.event(event);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::{Controller, MoveOptions};
    use crate::log::RecorderOptions;

    /// A panic while a recording is in progress unwinds through the recorder's `Drop`, which
    /// finishes the file: it has a summary and every message written before the panic.
    #[test]
    fn a_panic_during_a_recording_leaves_a_complete_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("panic.mcap");
        let model = crate::model::load_robot(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/ur5.toml"),
        )
        .unwrap();
        let opts = RecorderOptions::default();
        let result = std::panic::catch_unwind(|| {
            let mut ctl = Controller::new(model);
            let slot: SharedCapture = Rc::new(RefCell::new(None));
            let mut capture = Capture::new(Recorder::create(&path, opts).unwrap(), "panic test");
            capture.attach(ctl.model(), "robots/ur5.toml", 0.0);
            *slot.borrow_mut() = Some(capture);
            ctl.add_observer(Box::new(CaptureObserver(slot.clone())));
            let r = ctl
                .move_joints(
                    &[0.3, -1.9, 1.9, -1.57, -1.57, 0.0],
                    &MoveOptions::default(),
                )
                .unwrap();
            if r.cycles > 0 {
                panic!("deliberate panic after {} cycles", r.cycles);
            }
            r.cycles
        });
        let payload = result.expect_err("the closure panics");
        let text = payload.downcast_ref::<String>().unwrap();
        let cycles: usize = text
            .strip_prefix("deliberate panic after ")
            .and_then(|t| t.strip_suffix(" cycles"))
            .unwrap()
            .parse()
            .unwrap();
        // `complete`: the summary and footer were written.
        let info = crate::log::info(&path).unwrap();
        assert!(info.complete);
        let joints = info
            .channels
            .iter()
            .find(|c| c.topic == "/joint_states")
            .unwrap();
        // Every cycle of the move up to the panic: joint states at every cycle by default.
        assert_eq!(joints.messages as usize, cycles);
        assert_eq!(info.metadata["robosim"]["robot"], "ur5");
    }
}
