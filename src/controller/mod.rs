//! The simulated teach-in controller: state, motion commands, taught points, cycle time.
//!
//! Plain Rust, no knowledge of Rhai. Modelled on KUKA KRL, ABB RAPID and URScript:
//!
//! * **State**: joints with velocities and accelerations, the active tool (flange → TCP) and
//!   base (world → base) frames, program speeds, a speed override in percent, and a simulated
//!   clock that advances in interpolation cycles (default 4 ms).
//! * **Moves** are planned cycle by cycle before they start and checked at every cycle:
//!   PTP (all joints start and stop together on one synchronised profile), LIN (straight TCP
//!   line, orientation by slerp, IK every cycle on one configuration branch), CIRC (arc
//!   through a via point). A failure stops the robot at its last valid cycle and reports
//!   what, where on the path (fraction and time) and the values involved.
//! * **Zones** (approximate positioning, KRL's C_DIS, RAPID's zonedata, UR's blend radius):
//!   a move with a zone ends early, when its TCP enters the zone sphere, and the next move is
//!   superposed on its remaining part so the robot rounds the corner without stopping; the
//!   blended path stays inside the sphere. With no zone the robot stops exactly.
//! * **Time**: a move occupies a whole number of cycles: its time-optimal profile is
//!   stretched to end on a cycle (as real controllers do), so `duration` is a multiple of the
//!   cycle time and `profile_duration` is the closed-form time-optimal value.
//! * **Output**: every cycle goes to the registered [`CycleObserver`]s (the logger), and
//!   optionally into an in-memory recording a script can inspect.

mod error;
mod outbox;
mod plan;
mod points;

pub use crate::world::{Body, Contact};
pub use error::{ControllerError, PathPoint};
pub use plan::SINGULARITY_WARNING;
pub use points::{points_from_toml, points_to_toml, PointsError, TaughtPoint};

use crate::kinematics::ik::{AnalyticIk, Config, Expand, IkSolution};
use crate::kinematics::{forward_kinematics, FkData};
use crate::math::{Pose, Real};
use crate::model::RobotModel;
use crate::motion::ProfileKind;
use crate::world::{Checker, Clearance, World};
use std::collections::BTreeMap;

/// Default check step (m) along motions: no point of the robot moves more than this between
/// two collision checks. It is at most twice the smallest link radius of the shipped robots,
/// so a link cannot pass through even an infinitely thin obstacle between two checks.
pub const DEFAULT_COLLISION_STEP: Real = 0.005;

/// What the controller does when a planned cycle collides (or violates the minimum clearance).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CollisionMode {
    /// Stop at the last collision-free cycle and report an error (default).
    #[default]
    Stop,
    /// Keep moving; the contact is kept as a warning ([`Controller::take_warnings`]).
    Warn,
    /// No checks.
    Off,
}

/// Default interpolation cycle (s).
pub const DEFAULT_CYCLE_TIME: Real = 0.004;

/// Most interpolation cycles one move may take (1000 s at the default 4 ms cycle): a
/// longer move (a speed of nearly 0, a move of days) is an error before anything is planned
/// or allocated.
pub const MAX_MOVE_CYCLES: usize = 250_000;
/// Most cycles kept in memory by [`Controller::set_recording`] (400 s at 4 ms); a move or
/// wait that would pass it is an error (clear or stop the recording first).
pub const MAX_RECORDED_CYCLES: usize = 100_000;
/// Most taught points one controller keeps.
pub const MAX_POINTS: usize = 10_000;
/// Lowest speed override (%): KUKA's smallest override step.
pub const MIN_OVERRIDE_PERCENT: Real = 1.0;
/// Lowest PTP velocity and acceleration fraction of the joints' maxima.
pub const MIN_PTP_FRACTION: Real = 1e-3;
/// Lowest LIN/CIRC speed (m/s) and acceleration (m/s²), and orientation speed (rad/s) and
/// acceleration (rad/s²): 0.1 mm/s, 0.1 mm/s², 1e-4 rad/s (0.006°/s), 1e-4 rad/s².
pub const MIN_CARTESIAN_RATE: Real = 1e-4;

/// Program speeds, changed by `speed(...)`-style commands.
#[derive(Debug, Clone, PartialEq)]
pub struct Speeds {
    /// Speed override in percent (1..=100): scales every motion's time, so velocities scale by
    /// p/100 and accelerations by (p/100)² (the path is unchanged).
    pub override_percent: Real,
    /// PTP velocity as a fraction (0, 1] of each joint's maximum (KRL `$VEL_AXIS`).
    pub ptp_velocity: Real,
    /// PTP acceleration as a fraction (0, 1] of each joint's maximum.
    pub ptp_acceleration: Real,
    /// LIN/CIRC TCP speed (m/s) and acceleration (m/s²): URScript `movel` defaults.
    pub lin_velocity: Real,
    pub lin_acceleration: Real,
    /// LIN/CIRC orientation speed (rad/s) and acceleration (rad/s²).
    pub rot_velocity: Real,
    pub rot_acceleration: Real,
    /// Profile used when a move does not ask for one.
    pub profile: ProfileKind,
}

impl Default for Speeds {
    fn default() -> Self {
        Speeds {
            override_percent: 100.0,
            ptp_velocity: 1.0,
            ptp_acceleration: 1.0,
            lin_velocity: 0.25,
            lin_acceleration: 1.2,
            rot_velocity: std::f64::consts::FRAC_PI_2,
            rot_acceleration: 2.0 * std::f64::consts::PI,
            profile: ProfileKind::Trapezoid,
        }
    }
}

/// Per-move options (all optional; the program speeds apply otherwise).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MoveOptions {
    /// LIN/CIRC: TCP speed in m/s. PTP: fraction (0, 1] of the joints' maximum velocity.
    pub speed: Option<Real>,
    /// LIN/CIRC: TCP acceleration in m/s². PTP: fraction (0, 1] of the joints' maximum.
    pub acceleration: Option<Real>,
    /// Zone radius (m) around the target inside which the robot may round the corner.
    pub zone: Option<Real>,
    pub profile: Option<ProfileKind>,
    /// The least duration (s) of the move: a faster profile is stretched in time to last
    /// this long (URScript's `t`; synchronised moves of several robots use it to end together).
    pub duration: Option<Real>,
    /// Path triggers: each fires an [`Event::Trigger`] at the first cycle that reaches its
    /// place on the path (KRL `TRIGGER WHEN`, RAPID `TriggIO`).
    pub triggers: Vec<PathTrigger>,
}

/// Where on a move's path a trigger fires.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TriggerAt {
    /// This far (m) along the TCP's path from the move's start.
    DistanceFromStart(Real),
    /// This far (m) along the TCP's path before the move's target.
    DistanceFromEnd(Real),
    /// This fraction [0, 1] of the TCP's path length (of the cycles, if the TCP stands still).
    Fraction(Real),
    /// This long (s) after the move's start.
    TimeFromStart(Real),
    /// This long (s) before the move's end.
    TimeFromEnd(Real),
}

/// A path trigger: an id the caller chose (the controller only reports it) and its place.
///
/// It fires at the end of the first cycle whose TCP has reached the place (so at most one
/// cycle late); a place beyond the path fires at its last cycle. Distances are measured
/// along the planned path of this move (a blend into the next move counts as this move's
/// remaining part, whose cycles it replaces one for one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathTrigger {
    pub id: u32,
    pub at: TriggerAt,
}

/// Where a move goes.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// Joint values (rad / m).
    Joints(Vec<Real>),
    /// A TCP pose in the active base frame, optionally with the configuration to arrive in.
    Pose { pose: Pose, config: Option<Config> },
}

/// The frame a relative move's offset is given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RelFrame {
    /// Translation along the base axes, rotation about base axes through the TCP.
    Base,
    /// The offset is post-multiplied: along and about the tool's own axes.
    Tool,
}

/// One interpolation cycle, as given to observers.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Simulated time (s) at the end of the cycle.
    pub time: Real,
    pub q: &'a [Real],
    pub qd: &'a [Real],
    pub qdd: &'a [Real],
    /// TCP (with the active tool) in the world.
    pub world_from_tcp: Pose,
    /// The active base (user) frame in the world.
    pub world_from_base: Pose,
    /// The cell, if any (observers cache against [`World::revision`]).
    pub world: Option<&'a World>,
    /// Every link frame of this cycle (the forward kinematics `world_from_tcp` came from;
    /// its `world_from_tcp` is without the tool correction), `None` if it failed.
    pub fk: Option<&'a FkData>,
}

/// Where in a program a command was given: plain data the caller fills in (the script
/// layer from its call position), carried into the events of the command's motion.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Origin {
    /// The program file (or other source name); empty if unknown.
    pub file: String,
    /// 1-based line and column of the call.
    pub line: u32,
    pub column: u32,
}

/// Things that happen, for logs.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    MoveStarted {
        command: &'static str,
        description: String,
        time: Real,
        /// Where the command was given ([`Controller::set_origin`]), if known.
        origin: Option<Origin>,
        /// The joints the move is planned to end at (a blended move leaves its path before).
        target: Vec<Real>,
        /// The zone radius asked for (m), if any.
        zone: Option<Real>,
    },
    MoveFinished {
        command: &'static str,
        time: Real,
        duration: Real,
        /// The origin of the command whose motion finished (a blended move finishes during
        /// the next command, and keeps its own).
        origin: Option<Origin>,
    },
    Error {
        message: String,
        time: Real,
    },
    Taught {
        name: String,
        time: Real,
    },
    /// A planned cycle touches the cell (or violates the minimum clearance): the contact and
    /// the simulated time (s) at which the robot would reach it. In stop mode the robot halts
    /// before that time; in warn mode it moves through.
    Contact {
        command: &'static str,
        contact: Contact,
        time: Real,
    },
    /// A path trigger of a move ([`MoveOptions::triggers`]) fired at the end of this cycle.
    Trigger {
        id: u32,
        time: Real,
    },
}

/// Receives every cycle and event (the MCAP logger, tests).
pub trait CycleObserver {
    fn cycle(&mut self, sample: &Sample<'_>);
    fn event(&mut self, _event: &Event) {}
    /// The stop input, asked after every cycle of a motion: `true` stops the robot at that
    /// cycle, as releasing a pendant's enable switch would. It then stands there at rest
    /// and the command fails with [`ControllerError::Stopped`]. Never, by default.
    fn hold(&mut self) -> bool {
        false
    }
}

/// Something worth telling the user that is not an error: the command went ahead. The
/// controller only collects notes ([`Controller::take_notes`]); the front end words them.
#[derive(Debug, Clone, PartialEq)]
pub enum Note {
    /// A revolute joint target beyond one turn (|q| > 2π rad): most likely degrees given
    /// where radians are expected. Targets equal to a taught point or a named configuration
    /// are not noted.
    ImplausibleAngle {
        command: &'static str,
        /// 1-based joint number and name.
        index: usize,
        joint: String,
        /// The target (rad).
        value: Real,
    },
    /// Collision checks are on, but the active tool has no collision shapes although its TCP
    /// is `offset` (m, more than [`TOOL_SHAPE_NOTE_DISTANCE`]) from the flange: the tool
    /// passes through the cell unchecked. Noted once per tool.
    ToolWithoutShapes { offset: Real },
}

/// A tool whose TCP is farther than this from the flange (m) should have collision shapes.
pub const TOOL_SHAPE_NOTE_DISTANCE: Real = 0.001;

/// What a finished move did.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveReport {
    pub command: &'static str,
    /// Executed duration (s): a whole number of cycles (for a blended move: until the next
    /// move took over).
    pub duration: Real,
    /// The time-optimal duration of its profile (s), before stretching to whole cycles.
    pub profile_duration: Real,
    /// Cycles executed.
    pub cycles: usize,
    /// The zone radius actually used (m), after clipping to half the move's length.
    pub zone: Option<Real>,
    /// What was executed, resolved: targets, speeds, frames (for export and logs).
    pub spec: MoveSpec,
}

/// A move as executed, with every default resolved: what a robot program would have to say
/// to repeat it.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveSpec {
    /// The joint target reached (rad / m).
    pub goal: Vec<Real>,
    /// The TCP target in the active base frame (for PTP: of `goal`).
    pub target: Pose,
    /// CIRC: the via point's TCP pose in the base frame.
    pub via: Option<Pose>,
    /// PTP: fractions (0, 1] of the joints' maxima; LIN/CIRC: m/s and m/s². Before override.
    pub speed: Real,
    pub acceleration: Real,
    /// The speed override (%) in force.
    pub override_percent: Real,
    /// The zone asked for (m), before clipping (`None`: exact stop).
    pub zone: Option<Real>,
    pub profile: ProfileKind,
    /// The least duration asked for (s), if any.
    pub duration: Option<Real>,
    /// The active tool (flange → TCP) and base (world → base).
    pub tool: Pose,
    pub base: Pose,
    pub triggers: Vec<PathTrigger>,
}

impl Default for MoveSpec {
    fn default() -> Self {
        MoveSpec {
            goal: Vec::new(),
            target: Pose::identity(),
            via: None,
            speed: 0.0,
            acceleration: 0.0,
            override_percent: 100.0,
            zone: None,
            profile: ProfileKind::Trapezoid,
            duration: None,
            tool: Pose::identity(),
            base: Pose::identity(),
            triggers: Vec::new(),
        }
    }
}

/// The controller.
pub struct Controller {
    model: RobotModel,
    ik: Option<AnalyticIk>,
    cycle_time: Real,
    q: Vec<Real>,
    qd: Vec<Real>,
    qdd: Vec<Real>,
    tool: Pose,
    tool_correction: Pose,
    base: Pose,
    speeds: Speeds,
    time: Real,
    cycle_start: Real,
    points: Vec<TaughtPoint>,
    observers: Vec<Box<dyn CycleObserver>>,
    recording: Option<Vec<RecordedSample>>,
    last_move: Option<MoveReport>,
    pending: Option<plan::Pending>,
    fk: FkData,
    ik_out: Vec<IkSolution>,
    num: crate::kinematics::ik::NumericIkData,
    world: Option<World>,
    checker: Checker,
    collision_mode: CollisionMode,
    min_clearance: Real,
    collision_step: Real,
    warnings: Vec<ControllerError>,
    /// Where the commands now being given come from ([`Controller::set_origin`]).
    origin: Option<Origin>,
    /// Notes since the last [`Controller::take_notes`].
    notes: Vec<Note>,
    /// The tool without shapes was noted already (reset when the tool changes).
    tool_noted: bool,
    /// Index of each taught point in `points`, by name.
    point_index: std::collections::HashMap<String, usize>,
    /// The simulated time (s) no move or wait may pass ([`Controller::set_time_limit`]).
    time_limit: Real,
    /// Deferred delivery ([`Controller::set_deferred`]) and its outbox.
    deferred: bool,
    outbox: outbox::Outbox,
}

/// A recorded cycle (owned), for scripts and tests.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedSample {
    pub time: Real,
    pub q: Vec<Real>,
    pub qd: Vec<Real>,
    pub qdd: Vec<Real>,
    /// TCP in the active base frame.
    pub tcp: Pose,
}

impl Controller {
    /// A controller for `model`, at its `home` configuration (else `zero`, else all joints at
    /// the value nearest 0 inside their limits), with the model's tool and the world as base.
    pub fn new(model: RobotModel) -> Controller {
        let q0 = model.default_configuration();
        let n = model.dof();
        let ik = AnalyticIk::new(&model).ok();
        let fk = FkData::new(&model);
        let tool = model.tool;
        Controller {
            ik,
            cycle_time: DEFAULT_CYCLE_TIME,
            q: q0,
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
            tool,
            tool_correction: Pose::identity(),
            base: Pose::identity(),
            speeds: Speeds::default(),
            time: 0.0,
            cycle_start: 0.0,
            points: Vec::new(),
            observers: Vec::new(),
            recording: None,
            last_move: None,
            pending: None,
            fk,
            ik_out: Vec::new(),
            num: crate::kinematics::ik::NumericIkData::new(&model),
            world: None,
            checker: Checker::new(&model),
            collision_mode: CollisionMode::Stop,
            min_clearance: 0.0,
            collision_step: DEFAULT_COLLISION_STEP,
            warnings: Vec::new(),
            origin: None,
            notes: Vec::new(),
            tool_noted: false,
            point_index: std::collections::HashMap::new(),
            time_limit: Real::INFINITY,
            deferred: false,
            outbox: outbox::Outbox::default(),
            model,
        }
    }

    /// Puts the robot at rest at joints `q` without a motion (a simulator's start state, as
    /// if it had been left there): no cycles, no time. Only before the first move; `q` must
    /// be inside the limits.
    pub fn place_at(&mut self, q: &[Real]) -> Result<(), ControllerError> {
        if q.len() != self.model.dof() {
            return Err(ControllerError::Kinematics(
                crate::kinematics::KinematicsError::WrongJointCount {
                    robot: self.model.name.clone(),
                    expected: self.model.dof(),
                    got: q.len(),
                },
            ));
        }
        if self.time != 0.0 || self.pending.is_some() {
            return Err(invalid(
                "place_at",
                "the robot can only be placed before its first motion".into(),
            ));
        }
        if let Some(v) = self.model.limit_violations(q).next() {
            return Err(invalid("place_at", v.to_string()));
        }
        self.q.copy_from_slice(q);
        self.halt();
        Ok(())
    }

    /// The notes collected since the last call (oldest first).
    pub fn take_notes(&mut self) -> Vec<Note> {
        std::mem::take(&mut self.notes)
    }

    /// Notes made since `mark` (a length of the list) are reported under `command`, the
    /// command as given (`move_joints` rather than the `move_ptp` it is carried out as).
    pub(super) fn relabel_notes(&mut self, mark: usize, command: &'static str) {
        for n in self.notes.iter_mut().skip(mark) {
            if let Note::ImplausibleAngle { command: c, .. } = n {
                *c = command;
            }
        }
    }

    /// How many notes are waiting (a mark for [`Controller::relabel_notes`]).
    pub(super) fn note_mark(&self) -> usize {
        self.notes.len()
    }

    /// Notes revolute joint targets beyond one turn, unless `q` is a taught point's or a
    /// named configuration's joints (those are deliberate).
    pub(super) fn note_joint_target(&mut self, command: &'static str, q: &[Real]) {
        let known = self.points.iter().any(|p| p.joints == q)
            || self.model.configurations.iter().any(|(_, c)| c == q);
        if known {
            return;
        }
        for (i, (j, v)) in self.model.joints.iter().zip(q).enumerate() {
            if j.motion.is_revolute() && v.abs() > 2.0 * std::f64::consts::PI + 1e-9 {
                self.notes.push(Note::ImplausibleAngle {
                    command,
                    index: i + 1,
                    joint: j.name.clone(),
                    value: *v,
                });
            }
        }
    }

    /// Notes (once per tool) a tool without collision shapes whose TCP is away from the
    /// flange, when collision checks are on.
    pub(super) fn note_tool_shapes(&mut self) {
        let checking = self.collision_mode != CollisionMode::Off
            && self.world.as_ref().is_some_and(|w| !w.is_empty());
        let offset = self.tool.translation.vector.norm();
        if checking
            && !self.tool_noted
            && !self.checker.has_tool_shapes()
            && offset > TOOL_SHAPE_NOTE_DISTANCE
        {
            self.tool_noted = true;
            self.notes.push(Note::ToolWithoutShapes { offset });
        }
    }

    /// The joints without a `max_velocity` or `max_acceleration` in the robot file (a file
    /// meant for kinematics only): motion commands refuse to plan with them.
    pub(super) fn check_motion_limits(&self, command: &'static str) -> Result<(), ControllerError> {
        let missing: Vec<String> = self
            .model
            .joints
            .iter()
            .filter(|j| !j.has_motion_limits())
            .map(|j| {
                let what = match (j.max_velocity > 0.0, j.max_acceleration > 0.0) {
                    (false, false) => "max_velocity and max_acceleration",
                    (false, true) => "max_velocity",
                    _ => "max_acceleration",
                };
                format!("{} ({what})", j.name)
            })
            .collect();
        if missing.is_empty() {
            return Ok(());
        }
        let file = self
            .model
            .path
            .as_ref()
            .map(|p| format!(" {}", p.display()))
            .unwrap_or_default();
        Err(invalid(
            command,
            format!(
                "{} cannot move: the robot file{file} gives no speed limits for joint{} {}; motion commands need max_velocity and max_acceleration for every joint",
                self.model.name,
                if missing.len() == 1 { "" } else { "s" },
                missing.join(", ")
            ),
        ))
    }

    /// Sets the simulated time (s since the controller started) that no move or wait may
    /// pass: one that would is an error before it starts, and the robot stays where it is.
    /// Unlimited ([`Real::INFINITY`]) unless set; the script layer sets the program's limit.
    pub fn set_time_limit(&mut self, seconds: Real) -> Result<(), ControllerError> {
        if seconds.is_nan() || seconds <= 0.0 {
            return Err(invalid(
                "time limit",
                format!(
                    "the simulated-time limit must be a positive number of seconds, got {seconds}"
                ),
            ));
        }
        self.time_limit = seconds;
        Ok(())
    }

    /// The simulated-time limit (s); [`Real::INFINITY`] when unlimited.
    pub fn time_limit(&self) -> Real {
        self.time_limit
    }

    /// An error if running `cycles` more cycles would pass the time limit or overfill the
    /// in-memory recording; `Interrupted` if a stop was requested.
    pub(super) fn check_budget(
        &self,
        command: &'static str,
        cycles: usize,
    ) -> Result<(), ControllerError> {
        if crate::interrupt::requested() {
            return Err(ControllerError::Interrupted { command });
        }
        let end = self.time + cycles as Real * self.cycle_time;
        if end > self.time_limit * (1.0 + 1e-12) {
            return Err(ControllerError::TimeLimit {
                command,
                needed: cycles as Real * self.cycle_time,
                time: self.time,
                limit: self.time_limit,
            });
        }
        if let Some(r) = &self.recording {
            if r.len() + cycles > MAX_RECORDED_CYCLES {
                return Err(invalid(
                    command,
                    format!(
                        "record(true) keeps at most {MAX_RECORDED_CYCLES} cycles in memory; {} are kept and this would add {cycles} (clear_trajectory() or record(false) first)",
                        r.len()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Sets where the following commands come from (a script line), or clears it: their
    /// [`Event::MoveStarted`] and [`Event::MoveFinished`] carry it. The controller only
    /// passes it on.
    pub fn set_origin(&mut self, origin: Option<Origin>) {
        self.origin = origin;
    }

    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// Current joints (rad / m). A pending blended move is *not* completed by this.
    pub fn joints(&self) -> &[Real] {
        &self.q
    }

    pub fn velocities(&self) -> &[Real] {
        &self.qd
    }

    pub fn accelerations(&self) -> &[Real] {
        &self.qdd
    }

    /// Simulated time (s) since the controller started.
    pub fn time(&self) -> Real {
        self.time
    }

    /// Seconds since the program (or the last [`Controller::reset_cycle_time`]) started.
    pub fn cycle_time(&self) -> Real {
        self.time - self.cycle_start
    }

    pub fn reset_cycle_time(&mut self) {
        self.cycle_start = self.time;
    }

    /// The interpolation cycle (s).
    pub fn interpolation_cycle(&self) -> Real {
        self.cycle_time
    }

    /// Sets the interpolation cycle (s), between 0.1 ms and 100 ms.
    pub fn set_interpolation_cycle(&mut self, dt: Real) -> Result<(), ControllerError> {
        if !(1e-4..=0.1).contains(&dt) {
            return Err(invalid(
                "set_cycle",
                format!("interpolation cycle {dt} s is outside [0.0001, 0.1] s"),
            ));
        }
        self.cycle_time = dt;
        Ok(())
    }

    pub fn speeds(&self) -> &Speeds {
        &self.speeds
    }

    /// Changes the program speeds (validated).
    pub fn set_speeds(&mut self, s: Speeds) -> Result<(), ControllerError> {
        let cmd = "speed";
        if !(s.override_percent >= MIN_OVERRIDE_PERCENT && s.override_percent <= 100.0) {
            return Err(invalid(
                cmd,
                format!(
                    "override {} % is outside [{MIN_OVERRIDE_PERCENT}, 100] %",
                    crate::math::fmt_real(s.override_percent)
                ),
            ));
        }
        for (what, v) in [
            ("PTP velocity fraction", s.ptp_velocity),
            ("PTP acceleration fraction", s.ptp_acceleration),
        ] {
            if !(MIN_PTP_FRACTION..=1.0).contains(&v) {
                return Err(invalid(
                    cmd,
                    format!(
                        "{what} {} is outside [{MIN_PTP_FRACTION}, 1]",
                        crate::math::fmt_real(v)
                    ),
                ));
            }
        }
        for (what, v) in [
            ("LIN speed (m/s)", s.lin_velocity),
            ("LIN acceleration (m/s²)", s.lin_acceleration),
            ("rotation speed (rad/s)", s.rot_velocity),
            ("rotation acceleration (rad/s²)", s.rot_acceleration),
        ] {
            if !(v.is_finite() && v >= MIN_CARTESIAN_RATE) {
                return Err(invalid(
                    cmd,
                    format!(
                        "{what} must be a number of at least {MIN_CARTESIAN_RATE}, got {}",
                        crate::math::fmt_real(v)
                    ),
                ));
            }
        }
        self.speeds = s;
        Ok(())
    }

    /// The speed override in percent (URScript's speed slider, KRL `$OV_PRO`).
    pub fn set_override(&mut self, percent: Real) -> Result<(), ControllerError> {
        let s = Speeds {
            override_percent: percent,
            ..self.speeds.clone()
        };
        self.set_speeds(s)
    }

    /// The active tool: pose of the TCP in the flange frame.
    pub fn tool(&self) -> Pose {
        self.tool
    }

    /// Sets the active tool (flange → TCP). Completes a pending blended move first.
    pub fn set_tool(&mut self, flange_from_tcp: Pose) -> Result<(), ControllerError> {
        self.flush()?;
        self.tool = flange_from_tcp;
        self.tool_correction = self.model.tool.inverse() * flange_from_tcp;
        self.tool_noted = false;
        Ok(())
    }

    /// Replaces the tool's collision shapes (poses in the flange frame; empty: none). The
    /// TCP set by [`Controller::set_tool`] is independent of them. Completes a pending blended
    /// move first.
    pub fn set_tool_shapes(
        &mut self,
        shapes: &[crate::geometry::PlacedShape],
    ) -> Result<(), ControllerError> {
        self.flush()?;
        self.checker.set_tool_shapes(&self.model, shapes)?;
        self.tool_noted = false;
        Ok(())
    }

    /// The collision checker: the robot's link and tool shapes ([`Checker::shapes`]).
    pub fn checker(&self) -> &Checker {
        &self.checker
    }

    /// The active base (user) frame: its pose in the world. Cartesian targets are given in it.
    pub fn base(&self) -> Pose {
        self.base
    }

    pub fn set_base(&mut self, world_from_base: Pose) -> Result<(), ControllerError> {
        self.flush()?;
        self.base = world_from_base;
        Ok(())
    }

    /// TCP (with the active tool) in the world for joints `q`.
    pub fn world_tcp_of(&mut self, q: &[Real]) -> Result<Pose, ControllerError> {
        forward_kinematics(&self.model, &mut self.fk, q)?;
        Ok(self.world_tcp_of_fk())
    }

    /// The TCP (with the active tool) in the world from the frames in `self.fk`.
    fn world_tcp_of_fk(&self) -> Pose {
        self.fk.world_from_tcp * self.tool_correction
    }

    /// TCP in the active base frame for joints `q`.
    pub fn tcp_of(&mut self, q: &[Real]) -> Result<Pose, ControllerError> {
        Ok(self.base.inverse() * self.world_tcp_of(q)?)
    }

    /// Current TCP in the active base frame.
    pub fn tcp(&mut self) -> Pose {
        let q = self.q.clone();
        self.tcp_of(&q).unwrap_or_else(|_| Pose::identity())
    }

    /// Configuration label of joints `q` (empty for robots without a closed-form solver).
    pub fn config_of(&mut self, q: &[Real]) -> Config {
        config_of(
            &self.model,
            self.ik.as_ref(),
            &mut self.fk,
            &mut self.ik_out,
            q,
        )
    }

    /// The last finished move.
    pub fn last_move(&self) -> Option<&MoveReport> {
        self.last_move.as_ref()
    }

    pub fn add_observer(&mut self, o: Box<dyn CycleObserver>) {
        self.observers.push(o);
    }

    /// Keeps every following cycle in memory (for scripts and tests), or stops keeping them.
    pub fn set_recording(&mut self, on: bool) {
        self.recording = if on { Some(Vec::new()) } else { None };
    }

    /// The cycles recorded since recording was switched on (or last cleared).
    pub fn recorded(&self) -> &[RecordedSample] {
        self.recording.as_deref().unwrap_or(&[])
    }

    pub fn clear_recording(&mut self) {
        if let Some(r) = &mut self.recording {
            r.clear();
        }
    }

    /// Completes a pending blended move (exact stop at its target); fails only when the
    /// stop input holds it ([`CycleObserver::hold`]).
    pub fn flush(&mut self) -> Result<(), ControllerError> {
        match self.pending.take() {
            Some(p) => self.run_tail(p),
            None => Ok(()),
        }
    }

    /// Waits `seconds` (rounded up to whole cycles) with the robot at rest.
    pub fn wait(&mut self, seconds: Real) -> Result<(), ControllerError> {
        let n = self.wait_begin(seconds)?;
        self.wait_cycles(0, n, n)?;
        self.wait_end(n);
        Ok(())
    }

    /// The first part of [`Controller::wait`]: checks `seconds` and the time limit, completes
    /// a pending blended move, brings the robot to rest; the number of cycles to wait. A
    /// caller that delivers the cycles as they are queued (a cell, in deferred mode) queues a
    /// long wait in parts with [`Controller::wait_cycles`] and ends it with
    /// [`Controller::wait_end`], so that the outbox never holds days of cycles.
    pub fn wait_begin(&mut self, seconds: Real) -> Result<usize, ControllerError> {
        if !(seconds.is_finite() && seconds >= 0.0) {
            return Err(invalid(
                "wait",
                format!(
                    "wait time must be a non-negative number of seconds, got {}",
                    crate::math::fmt_real(seconds)
                ),
            ));
        }
        if self.time + seconds > self.time_limit * (1.0 + 1e-12) {
            return Err(ControllerError::TimeLimit {
                command: "wait",
                needed: seconds,
                time: self.time,
                limit: self.time_limit,
            });
        }
        self.flush()?;
        let n = (seconds / self.cycle_time - 1e-9).ceil().max(0.0) as usize;
        self.check_budget("wait", n)?;
        self.qd.iter_mut().for_each(|v| *v = 0.0);
        self.qdd.iter_mut().for_each(|v| *v = 0.0);
        Ok(n)
    }

    /// Cycles `from .. from + k` of a wait of `n` cycles ([`Controller::wait_begin`]).
    pub fn wait_cycles(&mut self, from: usize, k: usize, n: usize) -> Result<(), ControllerError> {
        let q = self.q.clone();
        let zero = vec![0.0; q.len()];
        for c in from..from + k {
            // A long wait with observers (a recording) takes a while: Ctrl-C stops it.
            if c % 4096 == 4095 && crate::interrupt::requested() {
                return Err(ControllerError::Interrupted { command: "wait" });
            }
            if self.emit(&q, Some((&zero, &zero))) {
                return Err(self.stopped("wait", (c + 1) as Real / n as Real, c + 1));
            }
        }
        Ok(())
    }

    /// The end of a wait of `n` cycles: the event that it finished.
    pub fn wait_end(&mut self, n: usize) {
        let time = self.time;
        self.notify(&Event::MoveFinished {
            command: "wait",
            time,
            duration: n as Real * self.cycle_time,
            origin: self.origin.clone(),
        });
    }

    // ---------------------------------------------------------------- the cell

    /// Sets (or removes) the cell the robot works in; every following move is checked
    /// against it. Completes a pending blended move first.
    pub fn set_world(&mut self, world: Option<World>) -> Result<(), ControllerError> {
        self.flush()?;
        self.world = world;
        Ok(())
    }

    pub fn world(&self) -> Option<&World> {
        self.world.as_ref()
    }

    /// The cell, created empty if there is none yet. Completes a pending blended move first.
    pub fn world_mut(&mut self) -> Result<&mut World, ControllerError> {
        self.flush()?;
        Ok(self.world.get_or_insert_with(World::new))
    }

    pub fn collision_mode(&self) -> CollisionMode {
        self.collision_mode
    }

    pub fn set_collision_mode(&mut self, mode: CollisionMode) {
        self.collision_mode = mode;
    }

    /// A minimum clearance (m) that counts as a violation, or 0 for contact only.
    pub fn set_min_clearance(&mut self, metres: Real) -> Result<(), ControllerError> {
        if !(metres.is_finite() && metres >= 0.0) {
            return Err(invalid(
                "min_clearance",
                format!(
                    "a minimum clearance must be a non-negative distance in metres, got {metres}"
                ),
            ));
        }
        self.min_clearance = metres;
        Ok(())
    }

    pub fn min_clearance(&self) -> Real {
        self.min_clearance
    }

    /// The check step (m) along motions (see [`DEFAULT_COLLISION_STEP`]); at most twice the
    /// smallest link radius.
    pub fn set_collision_step(&mut self, metres: Real) -> Result<(), ControllerError> {
        let max = 2.0 * self.checker.min_radius();
        if !(metres > 0.0 && metres <= max) {
            return Err(invalid(
                "collision_step",
                format!("the check step must be in (0, {max}] m (twice the smallest link radius), got {metres}"),
            ));
        }
        self.collision_step = metres;
        Ok(())
    }

    /// Contacts found in warn mode since the last call.
    pub fn take_warnings(&mut self) -> Vec<ControllerError> {
        std::mem::take(&mut self.warnings)
    }

    /// The smallest distance between the robot (with a grasped object) and the cell or
    /// itself at the current joints; `None` without a cell... or anything to compare.
    pub fn clearance(&mut self) -> Result<Option<Clearance>, ControllerError> {
        self.flush()?;
        let q = self.q.clone();
        let world = self.world.get_or_insert_with(World::new);
        Ok(self.checker.clearance(&self.model, world, &q, &self.tool)?)
    }

    /// Fixes object `name` to the TCP: it moves with the tool and is checked with the robot.
    pub fn attach(&mut self, name: &str) -> Result<(), ControllerError> {
        self.flush()?;
        let q = self.q.clone();
        let tcp = self.world_tcp_of(&q)?;
        self.world_mut()?.attach(name, &tcp)?;
        Ok(())
    }

    /// Releases the attached object at its current pose; returns its name.
    pub fn detach(&mut self) -> Result<Option<String>, ControllerError> {
        self.flush()?;
        let q = self.q.clone();
        let tcp = self.world_tcp_of(&q)?;
        Ok(self.world.as_mut().and_then(|w| w.detach(&tcp)))
    }

    /// Checks the cycles of a move (joint vectors, `n` per cycle) from the current joints
    /// against the cell: the index of the first failing cycle and the error.
    pub(super) fn check_cycles(
        &mut self,
        command: &'static str,
        samples: &[Real],
    ) -> Option<(usize, ControllerError)> {
        if self.collision_mode == CollisionMode::Off {
            return None;
        }
        let world = self.world.as_mut()?;
        let n = self.model.dof();
        let cycles = samples.len() / n;
        let total: Real = (0..cycles)
            .map(|k| {
                let prev = if k == 0 {
                    &self.q[..]
                } else {
                    &samples[(k - 1) * n..k * n]
                };
                joint_step(prev, &samples[k * n..(k + 1) * n])
            })
            .sum();
        let mut done = 0.0;
        let mut hit = None;
        let mut contact_event = None;
        for k in 0..cycles {
            if k % 256 == 255 && crate::interrupt::requested() {
                return Some((k, ControllerError::Interrupted { command }));
            }
            let prev = if k == 0 {
                &self.q[..]
            } else {
                &samples[(k - 1) * n..k * n]
            };
            let q = &samples[k * n..(k + 1) * n];
            let step = joint_step(prev, q);
            let found = self.checker.check_segment(
                &self.model,
                world,
                prev,
                q,
                &self.tool,
                (self.min_clearance, self.collision_step),
            );
            if let Err(crate::kinematics::KinematicsError::Interrupted) = found {
                return Some((k, ControllerError::Interrupted { command }));
            }
            if let Ok(Some((s, c))) = found {
                let time = self.time + (k as Real + s) * self.cycle_time;
                let event = Event::Contact {
                    command,
                    contact: c.clone(),
                    time,
                };
                contact_event = Some(event);
                let fraction = if total > 0.0 {
                    (done + s * step) / total
                } else {
                    1.0
                };
                hit = Some((k, s, c, fraction));
                break;
            }
            done += step;
        }
        if let Some(e) = contact_event {
            self.notify(&e);
        }
        let (k, s, c, joint_fraction) = hit?;
        // LIN and CIRC: the fraction of the TCP's path (m), not of the joint-space path.
        let fraction = if command == "move_lin" || command == "move_circ" {
            self.tcp_path_fraction(samples, k, s)
                .unwrap_or(joint_fraction)
        } else {
            joint_fraction
        };
        let e = ControllerError::Collision {
            command,
            body_a: c.a.to_string(),
            body_b: c.b.to_string(),
            distance: c.distance,
            min_clearance: self.min_clearance,
            at: PathPoint {
                fraction,
                time: (k as Real + s) * self.cycle_time,
            },
        };
        if self.collision_mode == CollisionMode::Warn {
            self.warnings.push(e);
            return None;
        }
        Some((k, e))
    }

    /// Fraction of the TCP's path length (straight between cycles) reached at fraction `s`
    /// of cycle `k` of `samples` (starting from the current joints); `None` when the TCP
    /// does not move (a pure reorientation). Computed only when a collision is reported.
    fn tcp_path_fraction(&mut self, samples: &[Real], k: usize, s: Real) -> Option<Real> {
        let n = self.model.dof();
        let q0 = self.q.clone();
        let mut prev = self.world_tcp_of(&q0).ok()?.translation.vector;
        let (mut total, mut done) = (0.0, 0.0);
        for (i, q) in samples.chunks_exact(n).enumerate() {
            let p = self.world_tcp_of(q).ok()?.translation.vector;
            let d = (p - prev).norm();
            if i < k {
                done += d;
            } else if i == k {
                done += s * d;
            }
            total += d;
            prev = p;
        }
        (total > 1e-12).then(|| done / total)
    }

    // ---------------------------------------------------------------- taught points

    /// Teaches (or re-teaches) point `name` at the current state.
    pub fn teach(
        &mut self,
        name: &str,
        speed: Option<Real>,
        zone: Option<Real>,
        params: BTreeMap<String, toml::Value>,
    ) -> Result<&TaughtPoint, ControllerError> {
        if name.trim().is_empty() {
            return Err(invalid(
                "teach",
                "a point needs a non-empty name".to_string(),
            ));
        }
        if !self.point_index.contains_key(name) && self.points.len() >= MAX_POINTS {
            return Err(invalid(
                "teach",
                format!("a controller keeps at most {MAX_POINTS} taught points (delete_point() some first)"),
            ));
        }
        self.flush()?;
        let q = self.q.clone();
        let pose = self.tcp_of(&q)?;
        let config = self.config_of(&q).label();
        let p = TaughtPoint {
            name: name.to_string(),
            joints: q,
            pose,
            config,
            tool: self.tool,
            base: self.base,
            speed,
            zone,
            params,
        };
        let time = self.time;
        self.notify(&Event::Taught {
            name: name.to_string(),
            time,
        });
        let idx = match self.point_index.get(name) {
            Some(&i) => {
                self.points[i] = p;
                i
            }
            None => {
                self.points.push(p);
                let i = self.points.len() - 1;
                self.point_index.insert(name.to_string(), i);
                i
            }
        };
        Ok(&self.points[idx])
    }

    fn no_such_point(&self, name: &str) -> ControllerError {
        // The error lists the known names; a long list is cut (the count says how many).
        const SHOWN: usize = 20;
        let mut known: Vec<String> = self
            .points
            .iter()
            .take(SHOWN)
            .map(|p| p.name.clone())
            .collect();
        if self.points.len() > SHOWN {
            known.push(format!("… {} more", self.points.len() - SHOWN));
        }
        ControllerError::NoSuchPoint {
            name: name.to_string(),
            known,
            configurations: Vec::new(),
        }
    }

    pub fn point(&self, name: &str) -> Result<&TaughtPoint, ControllerError> {
        match self.point_index.get(name) {
            Some(&i) => Ok(&self.points[i]),
            None => Err(self.no_such_point(name)),
        }
    }

    pub fn points(&self) -> &[TaughtPoint] {
        &self.points
    }

    pub fn remove_point(&mut self, name: &str) -> Result<TaughtPoint, ControllerError> {
        let Some(i) = self.point_index.remove(name) else {
            return Err(self.no_such_point(name));
        };
        let p = self.points.remove(i);
        for (k, q) in self.points[i..].iter().enumerate() {
            self.point_index.insert(q.name.clone(), i + k);
        }
        Ok(p)
    }

    fn reindex_points(&mut self) {
        self.point_index = self
            .points
            .iter()
            .enumerate()
            .map(|(i, p)| (p.name.clone(), i))
            .collect();
    }

    /// The points as the text of a points file.
    pub fn points_text(&self) -> String {
        points_to_toml(&self.model, &self.points)
    }

    /// Replaces the taught points by those in a points file's text (checked against this
    /// robot: name, number of joints, limits, stored poses). On error nothing changes.
    pub fn load_points_text(&mut self, text: &str, origin: &str) -> Result<usize, ControllerError> {
        let model = self.model.clone();
        let fk = |q: &[Real], tool: &Pose, base: &Pose| -> Option<Pose> {
            let flange_tcp = crate::kinematics::tcp_pose(&model, q).ok()?;
            Some(base.inverse() * flange_tcp * model.tool.inverse() * tool)
        };
        let (mut data, mut out) = (FkData::new(&model), Vec::new());
        let label = std::cell::RefCell::new(|q: &[Real]| {
            config_of(&model, self.ik.as_ref(), &mut data, &mut out, q).label()
        });
        let label = |q: &[Real]| (label.borrow_mut())(q);
        let pts = points_from_toml(text, origin, &self.model, &fk, &label)?;
        let n = pts.len();
        self.points = pts;
        self.reindex_points();
        Ok(n)
    }

    /// A target by name: a taught point's joints (a PTP there arrives exactly as taught),
    /// else a named configuration of the robot file (`"home"`, `"zero"`). Taught points come
    /// first, as on a pendant, where the program's points shadow the robot's presets.
    pub fn point_target(&self, name: &str) -> Result<Target, ControllerError> {
        if let Some(p) = self.points.iter().find(|p| p.name == name) {
            return Ok(Target::Joints(p.joints.clone()));
        }
        if let Some(q) = self.model.configuration(name) {
            return Ok(Target::Joints(q.to_vec()));
        }
        Err(ControllerError::NoSuchPoint {
            name: name.to_string(),
            known: self.points.iter().map(|p| p.name.clone()).collect(),
            configurations: self
                .model
                .configurations
                .iter()
                .map(|(n, _)| n.clone())
                .collect(),
        })
    }

    // ---------------------------------------------------------------- internals

    fn notify(&mut self, e: &Event) {
        if self.deferred {
            self.queue_event(e);
            return;
        }
        for o in &mut self.observers {
            o.event(e);
        }
    }

    /// The stop input held the motion of `command` after `cycles` cycles (`fraction` of it):
    /// the robot stands there at rest; observers hear of it as an error.
    pub(super) fn stopped(
        &mut self,
        command: &'static str,
        fraction: Real,
        cycles: usize,
    ) -> ControllerError {
        self.halt();
        self.pending = None;
        let e = ControllerError::Stopped {
            command,
            at: PathPoint {
                fraction: fraction.clamp(0.0, 1.0),
                time: cycles as Real * self.cycle_time,
            },
        };
        let time = self.time;
        self.notify(&Event::Error {
            message: e.to_string(),
            time,
        });
        e
    }

    /// Advances one cycle to joints `q` with the planned velocities and accelerations
    /// `rates` (the profile's values at this cycle's time; `None`: backward differences),
    /// informing observers and the recording; true when an observer holds the motion here
    /// ([`CycleObserver::hold`]).
    fn emit(&mut self, q: &[Real], rates: Option<(&[Real], &[Real])>) -> bool {
        let dt = self.cycle_time;
        match rates {
            Some((qd, qdd)) => {
                self.q.copy_from_slice(q);
                self.qd.copy_from_slice(qd);
                self.qdd.copy_from_slice(qdd);
            }
            None => {
                for (i, &qi) in q.iter().enumerate() {
                    let v = (qi - self.q[i]) / dt;
                    self.qdd[i] = (v - self.qd[i]) / dt;
                    self.qd[i] = v;
                    self.q[i] = qi;
                }
            }
        }
        self.time += dt;
        if self.deferred {
            // The stop input is asked when the cell delivers the cycle.
            self.queue_cycle();
            return false;
        }
        if self.observers.is_empty() && self.recording.is_none() {
            return false;
        }
        // Taken out for the call (observers borrow the controller), put back after.
        let (q, qd, qdd) = (
            std::mem::take(&mut self.q),
            std::mem::take(&mut self.qd),
            std::mem::take(&mut self.qdd),
        );
        let hold = self.observe(self.time, &q, &qd, &qdd);
        (self.q, self.qd, self.qdd) = (q, qd, qdd);
        hold
    }

    /// Stops the robot dead (after a failed move): velocities and accelerations to zero.
    fn halt(&mut self) {
        self.qd.iter_mut().for_each(|v| *v = 0.0);
        self.qdd.iter_mut().for_each(|v| *v = 0.0);
    }
}

/// Configuration label of joints `q` by the closed form `ik` (empty without one): the label
/// of the solution nearest `q`, with `q`'s own turns.
fn config_of(
    model: &RobotModel,
    ik: Option<&AnalyticIk>,
    fk: &mut FkData,
    out: &mut Vec<IkSolution>,
    q: &[Real],
) -> Config {
    let Some(ik) = ik else {
        return Config::default();
    };
    let Ok(_) = forward_kinematics(model, fk, q) else {
        return Config::default();
    };
    let target = fk.world_from_tcp;
    if ik.solve(model, &target, Expand::OnePerBranch, out).is_err() {
        return Config::default();
    }
    out.iter()
        .min_by(|a, b| {
            plan::wrapped_distance(&a.joints, q).total_cmp(&plan::wrapped_distance(&b.joints, q))
        })
        .map(|s| Config {
            turns: q
                .iter()
                .map(|v| crate::kinematics::ik::turn_of(*v))
                .collect(),
            ..s.config.clone()
        })
        .unwrap_or_default()
}

/// Length of a joint-space step (rad / m, Euclidean): the path fraction of a collision is
/// measured along the move's joint-space path (exact for PTP, whose joints share one profile).
fn joint_step(a: &[Real], b: &[Real]) -> Real {
    a.iter()
        .zip(b)
        .map(|(x, y)| (y - x).powi(2))
        .sum::<Real>()
        .sqrt()
}

fn invalid(command: &'static str, message: String) -> ControllerError {
    ControllerError::InvalidArgument { command, message }
}
