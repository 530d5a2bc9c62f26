//! The teach journal: what a REPL session did to the robot, written out as a program that
//! `robosim run` replays to the same taught points and the same final joints.
//!
//! The journal does not record source text (a typed line may use variables, loops and
//! functions the program would not have); it records *what happened*, seen by a
//! [`JournalObserver`] on the controller and by the session between lines:
//!
//! * every motion (PTP, LIN, CIRC, jogs, moves to points, undo) as the same kind of move to the
//!   joint values it reached, written with round-trip precision (`{:?}` of `f64`), so a PTP
//!   replays bit for bit and a LIN or CIRC ends on the inverse kinematics of the same pose
//!   (≈ 1e-15 rad); a move stopped by an error is written up to where it stopped; a blended
//!   move is written as an exact stop where the next move took over;
//! * teach / re-teach (with speed, zone and parameters), deleted points, loaded points files;
//! * tool, base, speed and cycle changes, found by comparing the controller before and after
//!   each line (written before that line's motions);
//! * `wait(s)`.
//!
//! Each line that did something is preceded by the typed text as a `// >` comment. The
//! program ends with assertions that the taught points and the final joints were reached.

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
    /// `use_robot("name")`, or a comment when the robot comes from `--robot`.
    Robot {
        name: String,
        bare: Option<String>,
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
    },
    Teach {
        name: String,
        speed: Option<Real>,
        zone: Option<Real>,
        params: BTreeMap<String, toml::Value>,
    },
    Delete(String),
    /// Points replaced by a points file's text (written next to the program).
    LoadPoints(String),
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
            Event::MoveStarted { command, .. } => {
                let from = j.q.clone();
                j.open.push_back(Open {
                    command,
                    from,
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

/// The program text of `entries`; `stem` names the points files written beside it (returned
/// as (file name, text) pairs for [`Entry::LoadPoints`]).
pub fn program(
    entries: &[Entry],
    stem: &str,
    end: Option<&FinalState>,
) -> (String, Vec<(String, String)>) {
    let mut out = String::new();
    let mut files = Vec::new();
    let _ = writeln!(
        out,
        "// Teach-in program written by `robosim repl` (:save). Run it with `robosim run {stem}.rhai`."
    );
    let _ = writeln!(
        out,
        "// Motions are written as the joint values they reached (rad; m for prismatic joints,"
    );
    let _ = writeln!(
        out,
        "// with round-trip precision); `// >` lines are the commands typed in the session."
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
            Entry::Robot { name, bare } => match bare {
                Some(b) => {
                    let _ = writeln!(out, "use_robot({});", string_literal(b));
                }
                None => {
                    let _ = writeln!(
                        out,
                        "// robot {name}: run with --robot FILE (the robot file of the session)"
                    );
                }
            },
            Entry::Motion {
                kind,
                via,
                to,
                stopped,
                undo,
                ..
            } => {
                if *undo {
                    let _ = writeln!(out, "// undo: back to the joints before an earlier motion");
                }
                if let Some(why) = stopped {
                    let first = why.lines().next().unwrap_or("");
                    let _ = writeln!(out, "// stopped early in the session: {first}");
                }
                let line = match (kind, via) {
                    (MotionKind::Ptp, _) => format!("move_ptp({});", float_list(to)),
                    (MotionKind::Circ, Some(v)) => {
                        format!("move_circ({}, {});", float_list(v), float_list(to))
                    }
                    (MotionKind::Lin, _) | (MotionKind::Circ, None) => {
                        format!("move_lin({});", float_list(to))
                    }
                };
                let _ = writeln!(out, "{line}");
            }
            Entry::Teach {
                name,
                speed,
                zone,
                params,
            } => {
                let mut extra = Vec::new();
                if let Some(s) = speed {
                    extra.push(format!("speed: {}", float(*s)));
                }
                if let Some(z) = zone {
                    extra.push(format!("zone: {}", float(*z)));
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
            }
            Entry::Delete(name) => {
                let _ = writeln!(out, "delete_point({});", string_literal(name));
            }
            Entry::LoadPoints(text) => {
                let file = format!("{stem}.points{}.toml", files.len() + 1);
                let _ = writeln!(out, "load_points({});", string_literal(&file));
                files.push((file, text.clone()));
            }
            Entry::Tool(p) => {
                let _ = writeln!(out, "set_tool({});", pose_literal(p));
            }
            Entry::Base(p) => {
                let _ = writeln!(out, "set_base({});", pose_literal(p));
            }
            Entry::Override(p) => {
                let _ = writeln!(out, "speed({});", float(*p));
            }
            Entry::PtpSpeed(f) => {
                let _ = writeln!(out, "ptp_speed({});", float(*f));
            }
            Entry::LinSpeed(v, a) => {
                let _ = writeln!(out, "lin_speed({}, {});", float(*v), float(*a));
            }
            Entry::Cycle(dt) => {
                let _ = writeln!(out, "set_cycle({});", float(*dt));
            }
            Entry::Wait(s) => {
                let _ = writeln!(out, "wait({});", float(*s));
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
                float_list(q),
                string_literal(&format!("taught point {name}"))
            );
        }
        if !end.joints.is_empty() {
            let _ = writeln!(
                out,
                "assert_near(joints(), {}, 1e-9, \"final joints\");",
                float_list(&end.joints)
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
        let entries = vec![
            Entry::Robot {
                name: "ur5".into(),
                bare: Some("ur5".into()),
            },
            Entry::Typed("jog_joint(1, deg(10))".into()),
            Entry::Motion {
                kind: MotionKind::Ptp,
                from: vec![0.0],
                via: None,
                to: vec![0.17453292519943295],
                stopped: None,
                undo: false,
            },
            Entry::Teach {
                name: "P1".into(),
                speed: Some(0.5),
                zone: None,
                params: BTreeMap::from([("gripper".to_string(), toml::Value::from("open"))]),
            },
            Entry::LoadPoints("robot = \"ur5\"".into()),
        ];
        let (text, files) = program(&entries, "prog", None);
        assert!(text.contains("use_robot(\"ur5\");\n"));
        assert!(text.contains("// > jog_joint(1, deg(10))\nmove_ptp([0.17453292519943295]);\n"));
        assert!(text.contains("teach(\"P1\", #{speed: 0.5, params: #{\"gripper\": \"open\"}});"));
        assert!(text.contains("load_points(\"prog.points1.toml\");"));
        assert_eq!(
            files,
            vec![(
                "prog.points1.toml".to_string(),
                "robot = \"ur5\"".to_string()
            )]
        );
    }
}
