//! The teach journal: what a REPL session did to the robot, written out as a program that
//! `robosim run` replays to the same taught points and the same final joints.
//!
//! The journal does not record source text (a typed line may use variables, loops and
//! functions the program would not have); it records *what happened*, seen by a
//! [`JournalObserver`] on the controller and by the session between lines:
//!
//! * every motion (PTP, LIN, CIRC, jogs, moves to points, undo) as the same kind of move to the
//!   joint values it reached; a move stopped by an error is written up to where it stopped; a
//!   blended move is written to its target with its zone (`#{ zone: mm(20) }`), so the replay
//!   blends the same corner;
//! * teach / re-teach (with speed, zone and parameters), deleted points, loaded points files;
//! * tool, base, speed and cycle changes, found by comparing the controller before and after
//!   each line (written before that line's motions);
//! * `wait(s)`.
//!
//! Each line that did something is preceded by the typed text as a `// >` comment. The
//! program ends with assertions that the taught points and the final joints were reached.
//!
//! **Literals a person would write.** A target that is a taught point (as taught at that
//! place in the program) or a named configuration of the robot is written by its name
//! (`move_lin("P1")`); other joint values in degrees and millimetres through `deg()` and
//! `mm()`, each the shortest decimal that lands within [`LITERAL_TOLERANCE`] (1e-10 rad or m)
//! of the value the session reached (`deg(15)`, `deg(-88.894512377)`); tool and base frames
//! as `pose(mm(..), .., ypr(deg(..), ..))` when that is as close, else the exact matrix.
//! Motions are absolute, so the rounding does not add up: the replay ends within about 1e-10
//! of the session, well inside the 1e-9 of the program's own final assertions.

use crate::controller::{Controller, CycleObserver, Event, Sample};
use crate::math::{pose_to_matrix, Pose, Real};
use std::cell::RefCell;
use std::collections::{BTreeMap, VecDeque};
use std::fmt::Write;
use std::rc::Rc;

/// The journal shared by the session, the observer and the teach bindings.
pub type SharedJournal = Rc<RefCell<Journal>>;

/// The kind of a journaled motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotionKind {
    Ptp,
    Lin,
    Circ,
}

/// One step of the program the journal writes.
#[derive(Debug, Clone, PartialEq)]
pub enum Entry {
    /// A typed line (shown as `// > line`).
    Typed(String),
    /// A free comment.
    Note(String),
    /// `use_robot("name")`, or a comment when the robot comes from `--robot`; what the
    /// writer needs of the robot: which joints are revolute and its named configurations.
    Robot {
        name: String,
        bare: Option<String>,
        robot: RobotInfo,
    },
    /// A motion to joints `to` (and through `via` for CIRC), from `from`.
    Motion {
        kind: MotionKind,
        from: Vec<Real>,
        via: Option<Vec<Real>>,
        to: Vec<Real>,
        /// The error that stopped it early, if any.
        stopped: Option<String>,
        /// This motion undid an earlier one.
        undo: bool,
        /// A move with a zone: the radius asked for (m) and the target it blended towards
        /// (written instead of `to`, so the replay rounds the same corner).
        zone: Option<(Real, Vec<Real>)>,
    },
    Teach {
        name: String,
        speed: Option<Real>,
        zone: Option<Real>,
        params: BTreeMap<String, toml::Value>,
    },
    Delete(String),
    /// Points replaced by a points file's text (written next to the program), and their
    /// names and joints.
    LoadPoints {
        text: String,
        points: Vec<(String, Vec<Real>)>,
    },
    Tool(Pose),
    Base(Pose),
    Override(Real),
    PtpSpeed(Real),
    LinSpeed(Real, Real),
    Cycle(Real),
    Wait(Real),
}

/// A motion `undo()` can take back: where it started and where it ended.
pub type UndoStep = (Vec<Real>, Vec<Real>);

/// A move the observer saw start and not yet finish.
#[derive(Debug)]
struct Open {
    command: &'static str,
    from: Vec<Real>,
    /// The planned target joints and the zone asked for.
    target: Vec<Real>,
    zone: Option<Real>,
    /// Joints of every cycle (CIRC only: its via point is the middle one).
    cycles: Vec<Vec<Real>>,
}

/// The journal and the observer's view of the robot.
#[derive(Debug, Default)]
pub struct Journal {
    pub entries: Vec<Entry>,
    /// Joints after the last cycle seen.
    q: Vec<Real>,
    open: VecDeque<Open>,
    /// Start and end joints of the motions that `undo()` can take back.
    undo_stack: Vec<UndoStep>,
    /// Set by `undo()` while its move back runs: the motion it undoes.
    pub(crate) undoing: Option<UndoStep>,
    /// Motions seen so far (the session compares counts to know whether a line moved).
    pub motions: usize,
    /// Teach events seen so far.
    pub teaches: usize,
    /// Motion errors seen so far.
    pub errors: usize,
    /// Motions started so far (also those that found the robot at their target).
    pub started: usize,
}

impl Journal {
    pub fn new() -> SharedJournal {
        Rc::new(RefCell::new(Journal::default()))
    }

    /// Starts observing `c`: the journal's view of the joints is the controller's.
    pub fn watch(&mut self, c: &Controller) {
        self.q = c.joints().to_vec();
        self.open.clear();
        self.undo_stack.clear();
        self.undoing = None;
    }

    /// The motion `undo()` would take back: its start and end joints.
    pub fn pop_undo(&mut self) -> Option<UndoStep> {
        self.undo_stack.pop()
    }

    /// Puts an undo step back (its move back failed before moving).
    pub fn push_undo(&mut self, step: UndoStep) {
        self.undo_stack.push(step);
    }

    /// How many motions can be undone.
    pub fn undo_depth(&self) -> usize {
        self.undo_stack.len()
    }

    fn finish_motion(&mut self, open: Open, stopped: Option<String>) {
        let kind = match open.command {
            "move_ptp" => MotionKind::Ptp,
            "move_lin" => MotionKind::Lin,
            "move_circ" => MotionKind::Circ,
            _ => return,
        };
        let to = self.q.clone();
        if to == open.from && stopped.is_none() {
            return; // Already there: nothing moved.
        }
        // A zone move that left its path before the target blended into the next move: it
        // is written to its target with the zone. One that stopped at its target (the next
        // input's status line completed it, or the blend was not possible) is an exact stop.
        let zone = match (open.zone, &stopped) {
            (Some(z), None) if open.target.len() == to.len() && open.target != to => {
                Some((z, open.target.clone()))
            }
            _ => None,
        };
        self.motions += 1;
        let via = (kind == MotionKind::Circ)
            .then(|| open.cycles.get(open.cycles.len() / 2).cloned())
            .flatten();
        // A CIRC stopped before it had a middle cycle is a short arc: a LIN is as good.
        let kind = if kind == MotionKind::Circ && via.is_none() {
            MotionKind::Lin
        } else {
            kind
        };
        if let Some((u_from, u_to)) = self.undoing.take() {
            // The move back of undo(): if the undone motion is still the journal's last
            // entry, both disappear (the program never made them), with the typed line
            // that made it when nothing else of that line is left; else the move back
            // stays, marked.
            let undone_is_last = matches!(self.entries.last(),
                Some(Entry::Motion { from, to: t, undo: false, .. })
                    if *from == u_from && *t == u_to);
            if stopped.is_none() && undone_is_last && to == u_from {
                self.entries.pop();
                if matches!(self.entries.last(), Some(Entry::Typed(_))) {
                    self.entries.pop();
                }
                return;
            }
            self.entries.push(Entry::Motion {
                kind,
                from: open.from,
                via,
                to,
                stopped,
                undo: true,
                zone,
            });
            return;
        }
        self.undo_stack.push((open.from.clone(), to.clone()));
        self.entries.push(Entry::Motion {
            kind,
            from: open.from,
            via,
            to,
            stopped,
            undo: false,
            zone,
        });
    }
}

/// Feeds the journal from the controller's cycles and events. `token` tells the session
/// whether the current controller still carries it (a new robot has no observer).
pub struct JournalObserver {
    pub journal: SharedJournal,
    pub token: Rc<()>,
}

impl CycleObserver for JournalObserver {
    fn cycle(&mut self, sample: &Sample<'_>) {
        let Ok(mut j) = self.journal.try_borrow_mut() else {
            return;
        };
        j.q.clear();
        j.q.extend_from_slice(sample.q);
        let q = j.q.clone();
        for o in j.open.iter_mut().filter(|o| o.command == "move_circ") {
            o.cycles.push(q.clone());
        }
    }

    fn event(&mut self, event: &Event) {
        let Ok(mut j) = self.journal.try_borrow_mut() else {
            return;
        };
        match event {
            Event::MoveStarted {
                command,
                target,
                zone,
                ..
            } => {
                j.started += 1;
                let from = j.q.clone();
                j.open.push_back(Open {
                    command,
                    from,
                    target: target.clone(),
                    zone: *zone,
                    cycles: Vec::new(),
                });
            }
            Event::MoveFinished {
                command, duration, ..
            } => {
                if let Some(i) = j.open.iter().position(|o| o.command == *command) {
                    if let Some(o) = j.open.remove(i) {
                        j.finish_motion(o, None);
                    }
                } else if *command == "wait" && *duration > 0.0 {
                    j.entries.push(Entry::Wait(*duration));
                }
            }
            Event::Error { message, .. } => {
                j.errors += 1;
                if let Some(o) = j.open.pop_back() {
                    j.finish_motion(o, Some(message.clone()));
                }
            }
            Event::Taught { name, .. } => {
                j.teaches += 1;
                j.entries.push(Entry::Teach {
                    name: name.clone(),
                    speed: None,
                    zone: None,
                    params: BTreeMap::new(),
                });
            }
            #[allow(unreachable_patterns)]
            _ => {}
        }
    }
}

/// A float that reads back as the same `f64` (Rust's shortest round-trip form), always with
/// a decimal point or exponent so Rhai reads it as a float.
pub fn float(x: Real) -> String {
    let s = format!("{x:?}");
    if s.contains(['.', 'e', 'E']) || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

/// `[a, b, c]` with round-trip floats.
pub fn float_list(xs: &[Real]) -> String {
    let parts: Vec<String> = xs.iter().map(|x| float(*x)).collect();
    format!("[{}]", parts.join(", "))
}

/// `pose([[...], [...], [...], [...]])`: the exact 4×4 matrix.
pub fn pose_literal(p: &Pose) -> String {
    let m = pose_to_matrix(p);
    let rows: Vec<String> = (0..4)
        .map(|r| float_list(&[m[(r, 0)], m[(r, 1)], m[(r, 2)], m[(r, 3)]]))
        .collect();
    format!("pose([{}])", rows.join(", "))
}

/// A string literal Rhai reads back unchanged.
pub fn string_literal(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A TOML value as a Rhai literal (process parameters of taught points).
fn toml_literal(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => string_literal(s),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(f) => float(*f),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::Datetime(d) => string_literal(&d.to_string()),
        toml::Value::Array(a) => {
            let parts: Vec<String> = a.iter().map(toml_literal).collect();
            format!("[{}]", parts.join(", "))
        }
        toml::Value::Table(t) => {
            let parts: Vec<String> = t
                .iter()
                .map(|(k, v)| format!("{}: {}", string_literal(k), toml_literal(v)))
                .collect();
            format!("#{{{}}}", parts.join(", "))
        }
    }
}

/// The final state a saved program is checked against.
#[derive(Debug, Clone, PartialEq)]
pub struct FinalState {
    /// Taught points at the end: name and joints.
    pub points: Vec<(String, Vec<Real>)>,
    /// Joints at the end.
    pub joints: Vec<Real>,
}

/// How far a literal the program writes may land from the value the session reached
/// (rad for angles, m for lengths): see the module doc.
pub const LITERAL_TOLERANCE: Real = 1e-10;

/// The shortest decimal text of `x` (0 to 15 decimals) whose value, passed through
/// `convert`, lands within `tol` of `target`; `None` if none does.
fn shortest(x: Real, target: Real, convert: impl Fn(Real) -> Real, tol: Real) -> Option<String> {
    if !x.is_finite() {
        return None;
    }
    for d in 0..=15 {
        let s = format!("{x:.d$}");
        let v: Real = s.parse().ok()?;
        if (convert(v) - target).abs() <= tol {
            let s = if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.').to_string()
            } else {
                s
            };
            return Some(if s == "-0" { "0".to_string() } else { s });
        }
    }
    None
}

/// `deg(15)`: an angle (rad) in degrees, as short as [`LITERAL_TOLERANCE`] allows.
pub fn deg_literal(rad: Real) -> String {
    match shortest(rad.to_degrees(), rad, Real::to_radians, LITERAL_TOLERANCE) {
        Some(s) => format!("deg({s})"),
        None => float(rad),
    }
}

/// `mm(12.5)`: a length (m) in millimetres, as short as [`LITERAL_TOLERANCE`] allows.
pub fn mm_literal(m: Real) -> String {
    match shortest(m * 1000.0, m, |v| v / 1000.0, LITERAL_TOLERANCE) {
        Some(s) => format!("mm({s})"),
        None => float(m),
    }
}

/// A plain number (seconds, fractions, percent) as short as 1e-12 allows, read as a float.
fn plain(x: Real) -> String {
    match shortest(x, x, |v| v, 1e-12) {
        Some(s) if s.contains('.') => s,
        Some(s) => format!("{s}.0"),
        None => float(x),
    }
}

/// What the writer knows of the session's robot.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RobotInfo {
    /// Per joint: revolute (degrees) or prismatic (millimetres).
    pub revolute: Vec<bool>,
    /// The robot file's named configurations (SI).
    pub configurations: Vec<(String, Vec<Real>)>,
    /// The joints the session's robot started at, and the robot's default configuration
    /// (where `robosim run` starts it).
    pub start: Vec<Real>,
    pub default: Vec<Real>,
}

impl RobotInfo {
    pub fn of(c: &Controller) -> RobotInfo {
        let m = c.model();
        RobotInfo {
            revolute: m.joints.iter().map(|j| j.motion.is_revolute()).collect(),
            configurations: m.configurations.clone(),
            start: c.joints().to_vec(),
            default: m.default_configuration(),
        }
    }
}

fn close(a: &[Real], b: &[Real]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= LITERAL_TOLERANCE)
}

/// The writer's view of the program so far: the robot, its taught points, its joints.
#[derive(Default)]
struct Writer {
    robot: RobotInfo,
    points: Vec<(String, Vec<Real>)>,
    joints: Vec<Real>,
}

impl Writer {
    /// Joint values as `[deg(..), mm(..)]` (plain floats if the joint kinds are unknown).
    fn joints_literal(&self, q: &[Real]) -> String {
        if self.robot.revolute.len() != q.len() {
            return float_list(q);
        }
        let parts: Vec<String> = q
            .iter()
            .zip(&self.robot.revolute)
            .map(|(v, rev)| {
                if *rev {
                    deg_literal(*v)
                } else {
                    mm_literal(*v)
                }
            })
            .collect();
        format!("[{}]", parts.join(", "))
    }

    /// A target: a taught point's name, else a named configuration's (unless a taught point
    /// of that name shadows it), else the joint values.
    fn target(&self, q: &[Real]) -> String {
        if let Some((name, _)) = self.points.iter().rev().find(|(_, p)| close(p, q)) {
            return string_literal(name);
        }
        let shadowed = |n: &str| self.points.iter().any(|(p, _)| p == n);
        if let Some((name, _)) = self
            .robot
            .configurations
            .iter()
            .find(|(n, c)| close(c, q) && !shadowed(n))
        {
            return string_literal(name);
        }
        self.joints_literal(q)
    }

    fn teach(&mut self, name: &str) {
        let q = self.joints.clone();
        match self.points.iter_mut().find(|(n, _)| n == name) {
            Some(p) => p.1 = q,
            None => self.points.push((name.to_string(), q)),
        }
    }
}

/// A pose as `pose(mm(x), mm(y), mm(z), ypr(deg(a), deg(b), deg(c)))` when those literals
/// rebuild it within [`LITERAL_TOLERANCE`] (every matrix entry), else the exact matrix.
fn readable_pose(p: &Pose) -> String {
    let t = p.translation.vector;
    let [a, b, c] = crate::math::ypr_from_rotation(&p.rotation);
    let num = |lit: &str, f: &str| -> Option<Real> {
        lit.strip_prefix(f)?.strip_suffix(')')?.parse().ok()
    };
    let (xs, ys, zs) = (mm_literal(t.x), mm_literal(t.y), mm_literal(t.z));
    let (as_, bs, cs) = (deg_literal(a), deg_literal(b), deg_literal(c));
    let rebuilt = (|| {
        let m = |s: &str| num(s, "mm(").map(|v| v / 1000.0);
        let d = |s: &str| num(s, "deg(").map(Real::to_radians);
        let r = crate::math::rotation_from_ypr(d(&as_)?, d(&bs)?, d(&cs)?);
        Some(crate::math::pose_from_parts(
            r,
            crate::math::Vec3::new(m(&xs)?, m(&ys)?, m(&zs)?),
        ))
    })();
    let same = rebuilt
        .is_some_and(|q| (pose_to_matrix(&q) - pose_to_matrix(p)).abs().max() <= LITERAL_TOLERANCE);
    if !same {
        return pose_literal(p);
    }
    if [&as_, &bs, &cs].iter().all(|s| s.as_str() == "deg(0)") {
        format!("pose({xs}, {ys}, {zs})")
    } else {
        format!("pose({xs}, {ys}, {zs}, ypr({as_}, {bs}, {cs}))")
    }
}

/// The program text of `entries`; `stem` names the points files written beside it (returned
/// as (file name, text) pairs for [`Entry::LoadPoints`]).
pub fn program(
    entries: &[Entry],
    stem: &str,
    end: Option<&FinalState>,
) -> (String, Vec<(String, String)>) {
    let mut out = String::new();
    let mut files = Vec::new();
    let mut w = Writer::default();
    let _ = writeln!(
        out,
        "// Teach-in program written by `robosim repl` (:save). Run it with `robosim run {stem}.rhai`."
    );
    let _ = writeln!(
        out,
        "// Targets are taught points by name or joint values in degrees (mm for prismatic joints);"
    );
    let _ = writeln!(
        out,
        "// `// >` lines are the commands typed in the session."
    );
    for e in entries {
        match e {
            Entry::Typed(text) => {
                out.push('\n');
                for l in text.lines() {
                    let _ = writeln!(out, "// > {l}");
                }
            }
            Entry::Note(text) => {
                let _ = writeln!(out, "// {text}");
            }
            Entry::Robot { name, bare, robot } => {
                match bare {
                    Some(b) => {
                        let _ = writeln!(out, "use_robot({});", string_literal(b));
                    }
                    None => {
                        let _ = writeln!(
                            out,
                            "// robot {name}: run with --robot FILE (the robot file of the session)"
                        );
                    }
                }
                w = Writer {
                    robot: robot.clone(),
                    points: Vec::new(),
                    joints: robot.start.clone(),
                };
                if !close(&robot.start, &robot.default) {
                    let _ = writeln!(
                        out,
                        "move_ptp({});   // where the session started: not the default configuration, which is singular",
                        w.target(&robot.start)
                    );
                }
            }
            Entry::Motion {
                kind,
                via,
                to,
                stopped,
                undo,
                zone,
                ..
            } => {
                if *undo {
                    let _ = writeln!(out, "// undo: back to the joints before an earlier motion");
                }
                if let Some(why) = stopped {
                    let first = why.lines().next().unwrap_or("");
                    let _ = writeln!(out, "// stopped early in the session: {first}");
                }
                let (target, opts) = match zone {
                    Some((z, corner)) => (
                        w.target(corner),
                        format!(", #{{ zone: {} }}", mm_literal(*z)),
                    ),
                    None => (w.target(to), String::new()),
                };
                let line = match (kind, via) {
                    (MotionKind::Ptp, _) => format!("move_ptp({target}{opts});"),
                    (MotionKind::Circ, Some(v)) => {
                        format!("move_circ({}, {target}{opts});", w.joints_literal(v))
                    }
                    (MotionKind::Lin, _) | (MotionKind::Circ, None) => {
                        format!("move_lin({target}{opts});")
                    }
                };
                let _ = writeln!(out, "{line}");
                w.joints = to.clone();
            }
            Entry::Teach {
                name,
                speed,
                zone,
                params,
            } => {
                let mut extra = Vec::new();
                if let Some(s) = speed {
                    extra.push(format!("speed: {}", plain(*s)));
                }
                if let Some(z) = zone {
                    extra.push(format!("zone: {}", mm_literal(*z)));
                }
                if !params.is_empty() {
                    let t: toml::map::Map<String, toml::Value> =
                        params.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
                    extra.push(format!("params: {}", toml_literal(&toml::Value::Table(t))));
                }
                if extra.is_empty() {
                    let _ = writeln!(out, "teach({});", string_literal(name));
                } else {
                    let _ = writeln!(
                        out,
                        "teach({}, #{{{}}});",
                        string_literal(name),
                        extra.join(", ")
                    );
                }
                w.teach(name);
            }
            Entry::Delete(name) => {
                let _ = writeln!(out, "delete_point({});", string_literal(name));
                w.points.retain(|(n, _)| n != name);
            }
            Entry::LoadPoints { text, points } => {
                let file = format!("{stem}.points{}.toml", files.len() + 1);
                let _ = writeln!(out, "load_points({});", string_literal(&file));
                files.push((file, text.clone()));
                w.points.clone_from(points);
            }
            Entry::Tool(p) => {
                let _ = writeln!(out, "set_tool({});", readable_pose(p));
            }
            Entry::Base(p) => {
                let _ = writeln!(out, "set_base({});", readable_pose(p));
            }
            Entry::Override(p) => {
                let _ = writeln!(out, "speed({});", plain(*p));
            }
            Entry::PtpSpeed(f) => {
                let _ = writeln!(out, "ptp_speed({});", plain(*f));
            }
            Entry::LinSpeed(v, a) => {
                let _ = writeln!(out, "lin_speed({}, {});", plain(*v), plain(*a));
            }
            Entry::Cycle(dt) => {
                let _ = writeln!(out, "set_cycle({});", plain(*dt));
            }
            Entry::Wait(s) => {
                let _ = writeln!(out, "wait({});", plain(*s));
            }
        }
    }
    if let Some(end) = end {
        out.push('\n');
        let _ = writeln!(
            out,
            "// The session ended with these taught points and joints (checked to 1e-9)."
        );
        for (name, q) in &end.points {
            let _ = writeln!(
                out,
                "assert_near(point({}).joints, {}, 1e-9, {});",
                string_literal(name),
                w.joints_literal(q),
                string_literal(&format!("taught point {name}"))
            );
        }
        if !end.joints.is_empty() {
            let _ = writeln!(
                out,
                "assert_near(joints(), {}, 1e-9, \"final joints\");",
                w.joints_literal(&end.joints)
            );
        }
    }
    (out, files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_read_back_exactly() {
        for x in [
            0.1,
            -1.234_567_890_123_456_7,
            1e-300,
            123456789.0,
            2.0f64.sqrt(),
            -0.0,
            1.0 / 3.0,
        ] {
            let s = float(x);
            assert!(s.contains(['.', 'e']), "{s} must read as a float");
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{s}");
        }
        assert_eq!(float(2.0), "2.0");
        assert_eq!(float_list(&[1.0, -0.5]), "[1.0, -0.5]");
    }

    #[test]
    fn strings_are_escaped() {
        assert_eq!(string_literal("P1"), "\"P1\"");
        assert_eq!(string_literal("a\"b\\c\n"), "\"a\\\"b\\\\c\\n\"");
    }

    fn obs(j: &SharedJournal) -> JournalObserver {
        JournalObserver {
            journal: j.clone(),
            token: Rc::new(()),
        }
    }

    fn cycle(o: &mut JournalObserver, q: &[Real]) {
        let zero = vec![0.0; q.len()];
        o.cycle(&Sample {
            time: 0.0,
            q,
            qd: &zero,
            qdd: &zero,
            world_from_tcp: Pose::identity(),
            world_from_base: Pose::identity(),
            world: None,
            fk: None,
        });
    }

    fn started(command: &'static str) -> Event {
        Event::MoveStarted {
            command,
            description: String::new(),
            time: 0.0,
            origin: None,
            target: Vec::new(),
            zone: None,
        }
    }

    fn finished(command: &'static str) -> Event {
        Event::MoveFinished {
            command,
            time: 0.0,
            duration: 0.1,
            origin: None,
        }
    }

    #[test]
    fn motions_are_journaled_with_the_joints_they_reached() {
        let j = Journal::new();
        let mut o = obs(&j);
        o.event(&started("move_ptp"));
        cycle(&mut o, &[0.1, 0.2]);
        cycle(&mut o, &[0.3, 0.4]);
        o.event(&finished("move_ptp"));
        // A move that did not move is not a step of the program.
        o.event(&started("move_lin"));
        o.event(&finished("move_lin"));
        // A failed LIN is written up to where it stopped.
        o.event(&started("move_lin"));
        cycle(&mut o, &[0.5, 0.6]);
        o.event(&Event::Error {
            message: "joint j2 outside its limits".into(),
            time: 0.0,
        });
        let e = &j.borrow().entries;
        assert_eq!(e.len(), 2);
        assert!(
            matches!(&e[0], Entry::Motion { kind: MotionKind::Ptp, to, from, .. }
            if to == &vec![0.3, 0.4] && from.is_empty())
        );
        assert!(
            matches!(&e[1], Entry::Motion { kind: MotionKind::Lin, to, stopped: Some(s), .. }
            if to == &vec![0.5, 0.6] && s.contains("limits"))
        );
        assert_eq!(j.borrow().motions, 2);
    }

    #[test]
    fn a_circ_keeps_its_middle_cycle_as_via_point() {
        let j = Journal::new();
        let mut o = obs(&j);
        o.event(&started("move_circ"));
        for k in 1..=5 {
            cycle(&mut o, &[k as Real]);
        }
        o.event(&finished("move_circ"));
        let e = &j.borrow().entries;
        // Cycles 1..5: the middle one (index 2) is 3.
        assert!(
            matches!(&e[0], Entry::Motion { kind: MotionKind::Circ, via: Some(v), to, .. }
            if v == &vec![3.0] && to == &vec![5.0])
        );
    }

    #[test]
    fn undo_of_the_last_motion_removes_it_from_the_program() {
        let j = Journal::new();
        let mut o = obs(&j);
        cycle(&mut o, &[0.0]);
        o.event(&started("move_ptp"));
        cycle(&mut o, &[1.0]);
        o.event(&finished("move_ptp"));
        let step = j.borrow_mut().pop_undo().unwrap();
        assert_eq!(step, (vec![0.0], vec![1.0]));
        j.borrow_mut().undoing = Some(step);
        o.event(&started("move_ptp"));
        cycle(&mut o, &[0.0]);
        o.event(&finished("move_ptp"));
        assert!(j.borrow().entries.is_empty());
        // Undo after a teach: the motion stays and the move back is written, marked.
        o.event(&started("move_ptp"));
        cycle(&mut o, &[2.0]);
        o.event(&finished("move_ptp"));
        o.event(&Event::Taught {
            name: "P1".into(),
            time: 0.0,
        });
        let step = j.borrow_mut().pop_undo().unwrap();
        assert_eq!(step.0, vec![0.0]);
        j.borrow_mut().undoing = Some(step);
        o.event(&started("move_ptp"));
        cycle(&mut o, &[0.0]);
        o.event(&finished("move_ptp"));
        let e = &j.borrow().entries;
        assert_eq!(e.len(), 3);
        assert!(matches!(&e[2], Entry::Motion { undo: true, to, .. } if to == &vec![0.0]));
    }

    #[test]
    fn the_program_reads_as_commented_rhai() {
        let robot = RobotInfo {
            revolute: vec![true, false],
            configurations: vec![("home".into(), vec![0.0, 0.1])],
            start: vec![0.0, 0.1],
            default: vec![0.0, 0.1],
        };
        let entries = vec![
            Entry::Robot {
                name: "arm".into(),
                bare: Some("arm".into()),
                robot,
            },
            Entry::Typed("jog_joint(1, deg(10))".into()),
            Entry::Motion {
                kind: MotionKind::Ptp,
                from: vec![0.0, 0.1],
                via: None,
                // deg(10) = 10·π/180 exactly as the script computes it; 0.1 m = mm(100).
                to: vec![10f64.to_radians(), 0.1],
                stopped: None,
                undo: false,
                zone: None,
            },
            Entry::Teach {
                name: "P1".into(),
                speed: Some(0.5),
                zone: Some(0.02),
                params: BTreeMap::from([("gripper".to_string(), toml::Value::from("open"))]),
            },
            Entry::Motion {
                kind: MotionKind::Lin,
                from: vec![10f64.to_radians(), 0.1],
                via: None,
                to: vec![0.0, 0.1],
                stopped: None,
                undo: false,
                zone: None,
            },
            Entry::Motion {
                kind: MotionKind::Ptp,
                from: vec![0.0, 0.1],
                via: None,
                to: vec![0.1, 0.1],
                stopped: None,
                undo: false,
                // Blended towards P1 with a 20 mm zone.
                zone: Some((0.02, vec![10f64.to_radians(), 0.1])),
            },
            Entry::LoadPoints {
                text: "robot = \"arm\"".into(),
                points: vec![],
            },
        ];
        let (text, files) = program(&entries, "prog", None);
        assert!(text.contains("use_robot(\"arm\");\n"), "{text}");
        assert!(
            text.contains("// > jog_joint(1, deg(10))\nmove_ptp([deg(10), mm(100)]);\n"),
            "{text}"
        );
        assert!(
            text.contains(
                "teach(\"P1\", #{speed: 0.5, zone: mm(20), params: #{\"gripper\": \"open\"}});"
            ),
            "{text}"
        );
        // Back to the named configuration, then the blended move to the taught point.
        assert!(text.contains("move_lin(\"home\");\n"), "{text}");
        assert!(
            text.contains("move_ptp(\"P1\", #{ zone: mm(20) });\n"),
            "{text}"
        );
        assert!(text.contains("load_points(\"prog.points1.toml\");"));
        assert_eq!(
            files,
            vec![(
                "prog.points1.toml".to_string(),
                "robot = \"arm\"".to_string()
            )]
        );
    }

    #[test]
    fn literals_are_the_shortest_that_land_within_the_tolerance() {
        assert_eq!(deg_literal(15f64.to_radians()), "deg(15)");
        assert_eq!(deg_literal(-(90f64.to_radians())), "deg(-90)");
        assert_eq!(deg_literal(0.0), "deg(0)");
        assert_eq!(mm_literal(0.02), "mm(20)");
        assert_eq!(mm_literal(-0.0125), "mm(-12.5)");
        // A value from a computation: a few decimals more, within 1e-10 rad of it.
        let x = -1.551_468_372_339_417_f64;
        let lit = deg_literal(x);
        let d: f64 = lit[4..lit.len() - 1].parse().unwrap();
        assert!((d.to_radians() - x).abs() <= LITERAL_TOLERANCE, "{lit}");
        assert!(lit.len() < "deg(-88.8925706364917)".len(), "{lit}");
        assert_eq!(plain(0.30000000000000004), "0.3");
        assert_eq!(plain(50.0), "50.0");
        assert_eq!(
            readable_pose(&crate::math::translation(0.0, 0.0, 0.15)),
            "pose(mm(0), mm(0), mm(150))"
        );
        let p = crate::math::pose_from_parts(
            crate::math::rotation_from_ypr(
                30f64.to_radians(),
                20f64.to_radians(),
                10f64.to_radians(),
            ),
            crate::math::Vec3::new(0.1, 0.0, 0.0),
        );
        assert_eq!(
            readable_pose(&p),
            "pose(mm(100), mm(0), mm(0), ypr(deg(30), deg(20), deg(10)))"
        );
    }
}
