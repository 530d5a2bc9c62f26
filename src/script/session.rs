//! A script session: one engine, one scope and one controller kept across inputs, for the
//! REPL. It is built by the same [`build_engine`](super::build_engine) as `robosim run`, so
//! the bindings, the sandbox and the limits are the same; only the program arrives in pieces.
//!
//! * Variables live in one [`Scope`]; `fn` definitions are merged into one function-only
//!   [`AST`] that every later input runs with (Rhai's `eval_with_scope` would forget them).
//! * Each input is compiled on its own, so error positions are relative to the input just
//!   typed (`line 1, column 10`). An input that fails to compile or stops with an error
//!   changes nothing it had not already done: variables, functions, the robot and the taught
//!   points stay.
//! * The operation limit applies to each input separately.
//! * A [`JournalObserver`] on the controller feeds the teach [`journal`](super::journal);
//!   [`Session::program`] writes it out.

use super::bindings::{self, teach, SharedCell};
use super::error::{self, Limits};
use super::journal::{self, Entry, FinalState, JournalObserver, SharedJournal};
use super::{interrupt_flag, PrintSink, ScriptError, ScriptOptions};
use crate::log::{Recorder, RecorderOptions};
use crate::math::{Pose, Real};
use rhai::{Dynamic, Engine, Scope, AST};
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::sync::atomic::Ordering;

/// Error messages of motion commands start with one of these.
const MOTION_COMMANDS: [&str; 3] = ["move_", "jog_", "undo"];

/// Name of typed input in error messages.
pub const INPUT_ORIGIN: &str = "input";

/// What one input did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LineOutcome {
    /// The value of the input, for display (`None` for `()`, and for inputs that moved or
    /// taught: those show the status line instead of their move report).
    pub value: Option<String>,
    /// A motion command ran (the robot moved, or was already at the target): the REPL shows
    /// the status line.
    pub moved: bool,
    /// Points taught by the input: (name, was already taught before).
    pub taught: Vec<(String, bool)>,
}

/// Controller settings the journal tracks between inputs.
#[derive(Debug, Clone, PartialEq)]
struct Settings {
    tool: Pose,
    base: Pose,
    override_percent: Real,
    ptp_velocity: Real,
    lin: (Real, Real),
    cycle: Real,
}

/// A REPL session.
pub struct Session {
    engine: Engine,
    cell: SharedCell,
    journal: SharedJournal,
    /// Held by the observer on the current controller; alone (count 1) when the controller
    /// was replaced (or never observed).
    token: Option<Rc<()>>,
    scope: Scope<'static>,
    functions: AST,
    limits: Limits,
    /// What `print` and `debug` wrote in the current input (the output limit is per input).
    budget: Rc<super::OutputBudget>,
    opts: ScriptOptions,
    /// Point names the journal knows of.
    known_points: Vec<String>,
    settings: Option<Settings>,
    /// The points text at the last save or load (what Ctrl-D compares against).
    saved_points: String,
    /// The last input failed in a motion ([`Session::failed_motion`]).
    failed_motion: bool,
}

impl Session {
    /// A session with the options of `robosim run` (robot, scene, robots directory, limits,
    /// recording). Points files and imports are read from and written to `dir`; the
    /// `--robot` controller is created at once.
    pub fn new(opts: &ScriptOptions, dir: &Path, print: PrintSink) -> Result<Session, ScriptError> {
        let plain = |message: String| ScriptError {
            origin: INPUT_ORIGIN.into(),
            line: None,
            column: None,
            message,
        };
        opts.check().map_err(plain)?;
        let (engine, cell, journal, budget) =
            super::build_engine_with_budget(Some(dir.to_path_buf()), None, opts, print);
        {
            let mut g = cell.borrow_mut();
            g.origin = "robosim repl".into();
            g.log_rate = opts.log_rate;
            if let Some(view) = &opts.live {
                g.start_live(view);
            }
            if let Some(path) = &opts.log {
                let rec = Recorder::create(
                    path,
                    RecorderOptions {
                        rate: opts.log_rate,
                        ..Default::default()
                    },
                )
                .map_err(|e| plain(e.to_string()))?;
                g.start_log(rec).map_err(|e| plain(e.to_string()))?;
            }
        }
        // A teach session starts its robot where a first jog works: the robot file's `home`
        // unless it is singular (see `regular_start`).
        cell.borrow_mut().regular_start = true;
        if opts.robot.is_some() {
            teach::ensure_controller(&cell).map_err(|e| plain(e.to_string()))?;
        }
        let mut s = Session {
            engine,
            cell,
            journal,
            token: None,
            scope: Scope::new(),
            functions: AST::empty(),
            limits: Limits {
                max_operations: opts.max_operations,
            },
            budget,
            opts: opts.clone(),
            known_points: Vec::new(),
            settings: None,
            saved_points: String::new(),
            failed_motion: false,
        };
        s.observe();
        Ok(s)
    }

    /// Runs one input (one or more lines). Errors carry positions inside `src`.
    pub fn eval(&mut self, src: &str) -> Result<LineOutcome, ScriptError> {
        interrupt_flag().store(false, Ordering::Relaxed);
        self.budget.used.set(0);
        let start = self.journal.borrow().entries.len();
        let (motions, teaches, errors, started) = {
            let j = self.journal.borrow();
            (j.motions, j.teaches, j.errors, j.started)
        };
        let before = self.known_points.clone();
        let result = self.run(src);
        let controller_replaced = self.observe();
        self.after_input(src, start, controller_replaced, result.is_ok());
        let j = self.journal.borrow();
        let moved = j.motions > motions || j.started > started;
        let mut seen = before;
        let mut taught: Vec<(String, bool)> = Vec::new();
        for e in &j.entries[start.min(j.entries.len())..] {
            if let Entry::Teach { name, .. } = e {
                taught.push((name.clone(), seen.contains(name)));
                seen.push(name.clone());
            }
        }
        let did = moved || j.teaches > teaches;
        let motion_error = j.errors > errors;
        drop(j);
        self.failed_motion = match &result {
            Ok(_) => false,
            Err(e) => {
                moved || motion_error || MOTION_COMMANDS.iter().any(|c| e.message.starts_with(c))
            }
        };
        let value = result?;
        Ok(LineOutcome {
            value: if did { None } else { value },
            moved,
            taught,
        })
    }

    fn run(&mut self, src: &str) -> Result<Option<String>, ScriptError> {
        let mut ast = self
            .engine
            .compile_with_scope(&self.scope, src)
            .map_err(|e| error::from_parse(&e, INPUT_ORIGIN))?;
        ast.set_source(INPUT_ORIGIN);
        let combined = self.functions.merge(&ast);
        // Functions defined by this input stay, even if it stops with an error later.
        self.functions = combined.clone_functions_only();
        let value = self
            .engine
            .eval_ast_with_scope::<Dynamic>(&mut self.scope, &combined)
            .map_err(|e| {
                let hints = bindings::hints(&self.cell, src);
                error::from_eval(&e, INPUT_ORIGIN, &self.engine, &self.limits, &hints)
            })?;
        Ok(self.display(value))
    }

    /// The value as `print` would show it; `None` for `()`.
    fn display(&self, v: Dynamic) -> Option<String> {
        if v.is_unit() {
            return None;
        }
        if let Some(s) = v.read_lock::<rhai::ImmutableString>() {
            return Some(s.to_string());
        }
        // A move's report (a move that did not move): the status line says more.
        if let Some(m) = v.read_lock::<rhai::Map>() {
            if ["command", "duration", "cycles"]
                .iter()
                .all(|k| m.contains_key(*k))
            {
                return None;
            }
            // where(): degrees and millimetres like the status line (the map keeps radians).
            if let Some(line) = self.where_line(&m) {
                return Some(line);
            }
        }
        let mut scope = Scope::new();
        scope.push_dynamic("__value", v.clone());
        self.engine
            .eval_with_scope::<String>(&mut scope, "`${__value}`")
            .ok()
            .or_else(|| Some(v.to_string()))
    }

    /// The map `where()` returns, as a line for people; `None` for other maps.
    fn where_line(&self, m: &rhai::Map) -> Option<String> {
        if m.len() != 4 {
            return None;
        }
        let q = m.get("joints")?.read_lock::<rhai::Array>()?.clone();
        let q: Vec<Real> = q.iter().map(|v| v.as_float().ok()).collect::<Option<_>>()?;
        let tcp = *m.get("tcp")?.read_lock::<Pose>()?;
        let config = m.get("config")?.clone().into_string().ok()?;
        let time = m.get("time")?.as_float().ok()?;
        let g = self.cell.try_borrow().ok()?;
        let c = g.controller_ref()?;
        (c.model().dof() == q.len()).then(|| teach::state_line(c, &q, &tcp, &config, time))
    }

    /// Whether the last input failed in (or at the start of) a motion: the REPL then shows
    /// where the robot is.
    pub fn failed_motion(&self) -> bool {
        self.failed_motion
    }

    /// Puts a journal observer on the current controller if it has none (a new robot);
    /// true when that happened after the first.
    fn observe(&mut self) -> bool {
        if self.token.as_ref().is_some_and(|t| Rc::strong_count(t) > 1) {
            return false;
        }
        let mut g = self.cell.borrow_mut();
        let Some(c) = g.controller_mut() else {
            return false;
        };
        let replaced = self.token.is_some();
        let name = c.model().name.clone();
        let bare = self.bare_robot_name(&name);
        let token = Rc::new(());
        c.add_observer(Box::new(JournalObserver {
            journal: self.journal.clone(),
            token: token.clone(),
        }));
        self.token = Some(token);
        let mut j = self.journal.borrow_mut();
        j.watch(c);
        j.entries.push(Entry::Robot {
            name,
            bare,
            robot: journal::RobotInfo::of(c),
        });
        self.known_points = c.points().iter().map(|p| p.name.clone()).collect();
        self.saved_points = c.points_text();
        self.settings = Some(settings_of(c));
        replaced
    }

    /// The name `use_robot` finds this robot by, if the robots directory has it (and it is
    /// the `--robot` file, when one was given).
    fn bare_robot_name(&self, name: &str) -> Option<String> {
        let file = self.opts.robots_dir.join(format!("{name}.toml"));
        let real = file.canonicalize().ok()?;
        match &self.opts.robot {
            Some(given) if self.token.is_none() => {
                (given.canonicalize().ok()? == real).then(|| name.to_string())
            }
            _ => Some(name.to_string()),
        }
    }

    /// Journals what the controller state shows after an input: settings changes (before
    /// the input's motions), deleted and loaded points, teach options, the typed text.
    fn after_input(&mut self, src: &str, start: usize, replaced: bool, ok: bool) {
        let g = self.cell.borrow();
        let Some(c) = g.controller_ref() else {
            return;
        };
        let mut j = self.journal.borrow_mut();
        let start = start.min(j.entries.len());
        // Settings (not across a robot change: the new controller starts from defaults).
        let now = settings_of(c);
        if let (Some(old), false) = (&self.settings, replaced) {
            let mut changes = Vec::new();
            if old.tool != now.tool {
                changes.push(Entry::Tool(now.tool));
            }
            if old.base != now.base {
                changes.push(Entry::Base(now.base));
            }
            if old.override_percent != now.override_percent {
                changes.push(Entry::Override(now.override_percent));
            }
            if old.ptp_velocity != now.ptp_velocity {
                changes.push(Entry::PtpSpeed(now.ptp_velocity));
            }
            if old.lin != now.lin {
                changes.push(Entry::LinSpeed(now.lin.0, now.lin.1));
            }
            if old.cycle != now.cycle {
                changes.push(Entry::Cycle(now.cycle));
            }
            for (k, e) in changes.into_iter().enumerate() {
                j.entries.insert(start + k, e);
            }
        }
        self.settings = Some(now);
        // Teach options, from the points as they are now.
        for e in &mut j.entries[start..] {
            if let Entry::Teach {
                name,
                speed,
                zone,
                params,
            } = e
            {
                if let Ok(p) = c.point(name) {
                    *speed = p.speed;
                    *zone = p.zone;
                    params.clone_from(&p.params);
                }
            }
        }
        // Points that vanished or appeared without a teach.
        let names: Vec<String> = c.points().iter().map(|p| p.name.clone()).collect();
        let mut expected = self.known_points.clone();
        for e in &j.entries[start..] {
            if let Entry::Teach { name, .. } = e {
                if !expected.contains(name) {
                    expected.push(name.clone());
                }
            }
        }
        let appeared = names.iter().any(|n| !expected.contains(n));
        if appeared || (ok && src.contains("load_points")) {
            j.entries.push(load_entry(c));
        } else {
            for n in expected.iter().filter(|n| !names.contains(n)) {
                j.entries.push(Entry::Delete(n.clone()));
            }
        }
        self.known_points = names;
        if ok && (src.contains("save_points") || src.contains("load_points")) {
            self.saved_points = c.points_text();
        }
        if j.entries.len() > start && !replaced {
            j.entries
                .insert(start, Entry::Typed(src.trim_end().to_string()));
        } else if replaced {
            let at = j.entries[start..]
                .iter()
                .rposition(|e| matches!(e, Entry::Robot { .. }))
                .map_or(start, |i| start + i);
            j.entries
                .insert(at, Entry::Typed(src.trim_end().to_string()));
        }
    }

    /// The status line (joints, TCP, configuration, clearance), if there is a robot.
    pub fn status(&mut self) -> Option<String> {
        let mut g = self.cell.try_borrow_mut().ok()?;
        let c = g.controller_mut()?;
        Some(teach::status_line(c))
    }

    /// The taught points as a table.
    pub fn points_table(&self) -> String {
        let g = self.cell.borrow();
        match g.controller_ref() {
            Some(c) => teach::points_table(c),
            None => "no robot yet: use_robot(\"name\") or :robot NAME".to_string(),
        }
    }

    /// The controller's simulated time (s), if there is a controller.
    pub fn time(&self) -> Option<Real> {
        let g = self.cell.try_borrow().ok()?;
        g.controller_ref().map(|c| c.time())
    }

    /// The robot's name, if there is a controller.
    pub fn robot_name(&self) -> Option<String> {
        let g = self.cell.borrow();
        g.controller_ref().map(|c| c.model().name.clone())
    }

    /// `help("name")`.
    pub fn help(&self, name: &str) -> String {
        teach::help_text(&self.engine, name)
    }

    /// Every registered function name (robosim's and Rhai's) and the session's own.
    pub fn function_names(&self) -> Vec<String> {
        let mut v: Vec<String> = self
            .engine
            .gen_fn_signatures(true)
            .iter()
            .filter_map(|s| {
                let name = s.split('(').next()?.trim();
                let ok = !name.is_empty()
                    && name.chars().all(|c| c.is_alphanumeric() || c == '_')
                    && !name.starts_with("get$")
                    && !name.starts_with("set$");
                ok.then(|| name.to_string())
            })
            .chain(self.functions.iter_functions().map(|f| f.name.to_string()))
            .collect();
        v.sort();
        v.dedup();
        v
    }

    /// The session's variables.
    pub fn variable_names(&self) -> Vec<String> {
        let mut v: Vec<String> = self.scope.iter().map(|(n, _, _)| n.to_string()).collect();
        v.sort();
        v.dedup();
        v
    }

    /// The taught points' names.
    pub fn point_names(&self) -> Vec<String> {
        let g = self.cell.borrow();
        g.controller_ref()
            .map(|c| c.points().iter().map(|p| p.name.clone()).collect())
            .unwrap_or_default()
    }

    /// Robot names in the robots directory.
    pub fn robot_names(&self) -> Vec<String> {
        super::sandbox::RobotFiles {
            robot: None,
            robots_dir: self.opts.robots_dir.clone(),
            scene: None,
        }
        .available()
    }

    /// Taught points not saved since the last save or load (or `:save` of the program).
    pub fn unsaved_points(&self) -> Vec<String> {
        let g = self.cell.borrow();
        match g.controller_ref() {
            Some(c) if !c.points().is_empty() && c.points_text() != self.saved_points => {
                c.points().iter().map(|p| p.name.clone()).collect()
            }
            _ => Vec::new(),
        }
    }

    /// Loads a points file (any path) into the controller, journaled.
    pub fn load_points_file(&mut self, path: &Path) -> Result<usize, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read points file: {e}", path.display()))?;
        let mut g = self.cell.borrow_mut();
        let c = g.controller_mut().ok_or_else(|| {
            "no robot: load points after use_robot(\"name\") or with --robot".to_string()
        })?;
        let n = c
            .load_points_text(&text, &path.display().to_string())
            .map_err(|e| e.to_string())?;
        self.known_points = c.points().iter().map(|p| p.name.clone()).collect();
        self.saved_points = c.points_text();
        let mut j = self.journal.borrow_mut();
        j.entries
            .push(Entry::Typed(format!("load points file {}", path.display())));
        j.entries.push(load_entry(c));
        drop(j);
        g.log_points();
        Ok(n)
    }

    /// Writes the taught points to `path` (any path).
    pub fn save_points_file(&mut self, path: &Path) -> Result<usize, String> {
        let g = self.cell.borrow();
        let c = g
            .controller_ref()
            .ok_or_else(|| "no robot, no points".to_string())?;
        let text = c.points_text();
        std::fs::write(path, &text)
            .map_err(|e| format!("{}: cannot write points file: {e}", path.display()))?;
        let n = c.points().len();
        drop(g);
        self.saved_points = text;
        Ok(n)
    }

    /// The journal as program text, with the points files it loads, for a program named
    /// `stem` (`stem.rhai`).
    pub fn program(&mut self, stem: &str) -> (String, Vec<(String, String)>) {
        let end = {
            let mut g = self.cell.borrow_mut();
            g.controller_mut().map(|c| {
                let _ = c.flush();
                FinalState {
                    points: c
                        .points()
                        .iter()
                        .map(|p| (p.name.clone(), p.joints.clone()))
                        .collect(),
                    joints: c.joints().to_vec(),
                }
            })
        };
        let j = self.journal.borrow();
        journal::program(&j.entries, stem, end.as_ref())
    }

    /// Writes the journal to `path` (a `.rhai` file) and its points files beside it; returns
    /// every file written. The points count as saved afterwards.
    pub fn save_program(&mut self, path: &Path) -> Result<Vec<PathBuf>, String> {
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .filter(|s| {
                !s.is_empty()
                    && s.chars()
                        .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c))
            })
            .ok_or_else(|| {
                format!(
                    "{}: a program name needs letters, digits, '.', '_' or '-' only (its points files are named after it)",
                    path.display()
                )
            })?
            .to_string();
        let (text, files) = self.program(&stem);
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let mut written = Vec::new();
        for (name, body) in files {
            let p = dir.join(name);
            std::fs::write(&p, body)
                .map_err(|e| format!("{}: cannot write points file: {e}", p.display()))?;
            written.push(p);
        }
        std::fs::write(path, text)
            .map_err(|e| format!("{}: cannot write program: {e}", path.display()))?;
        written.insert(0, path.to_path_buf());
        if let Some(c) = self.cell.borrow().controller_ref() {
            self.saved_points = c.points_text();
        }
        Ok(written)
    }

    /// The journal's entries (for tests and `:journal`).
    pub fn journal_len(&self) -> usize {
        self.journal.borrow().entries.len()
    }

    /// Completes a pending move and finishes a recording in progress (and the live view's
    /// part).
    pub fn finish(&mut self) -> Result<(), String> {
        let _ = bindings::finish(&self.cell);
        self.cell
            .borrow_mut()
            .stop_capture()
            .map_err(|e| e.to_string())
    }

    /// For hints: each robosim function and the parameters of its first signature, from
    /// `(` on (`"axis: string, distance: number)"`).
    pub fn function_hints(&self) -> Vec<(String, String)> {
        let mut v: Vec<(String, String)> = self
            .engine
            .gen_fn_signatures(false)
            .into_iter()
            .filter_map(|s| {
                let (name, rest) = s.split_once('(')?;
                let rest = match rest.find(") -> ") {
                    Some(i) => rest[..i + 1].to_string(),
                    None => rest.to_string(),
                };
                Some((
                    name.trim().to_string(),
                    rest.replace("types::dynamic::Dynamic", "Dynamic"),
                ))
            })
            .collect();
        v.sort();
        v.dedup_by(|a, b| a.0 == b.0);
        v
    }
}

/// The journal entry of points just loaded: the file's text and the points.
fn load_entry(c: &crate::controller::Controller) -> Entry {
    Entry::LoadPoints {
        text: c.points_text(),
        points: c
            .points()
            .iter()
            .map(|p| (p.name.clone(), p.joints.clone()))
            .collect(),
    }
}

fn settings_of(c: &crate::controller::Controller) -> Settings {
    let s = c.speeds();
    Settings {
        tool: c.tool(),
        base: c.base(),
        override_percent: s.override_percent,
        ptp_velocity: s.ptp_velocity,
        lin: (s.lin_velocity, s.lin_acceleration),
        cycle: c.interpolation_cycle(),
    }
}

/// The typed input with a caret under the error's column and the message:
///
/// ```text
///   move_lin(P9)
///            ^ variable not found: P9 (line 1, column 10)
/// ```
pub fn render_error(e: &ScriptError, src: &str) -> String {
    let (Some(line), Some(col)) = (e.line, e.column) else {
        return format!("error: {}", e.message);
    };
    let Some(text) = src.lines().nth(line.saturating_sub(1)) else {
        return format!("error: {} (line {line}, column {col})", e.message);
    };
    let pad: String = text
        .chars()
        .take(col.saturating_sub(1))
        .map(|c| if c == '\t' { '\t' } else { ' ' })
        .collect();
    let mut msg = e.message.lines();
    let first = msg.next().unwrap_or("");
    let mut out = format!("  {text}\n  {pad}^ {first} (line {line}, column {col})");
    for rest in msg {
        out.push_str("\n  ");
        out.push_str(rest);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_caret_points_at_the_column_of_the_typed_line() {
        let e = ScriptError {
            origin: INPUT_ORIGIN.into(),
            line: Some(2),
            column: Some(5),
            message: "variable not found: P9".into(),
        };
        let r = render_error(&e, "let a = 1;\nfoo(P9)");
        assert_eq!(
            r,
            "  foo(P9)\n      ^ variable not found: P9 (line 2, column 5)"
        );
    }
}
