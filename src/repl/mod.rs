//! `robosim repl`: the teach-in REPL. The only module that names rustyline.
//!
//! It is a front end to a [`Session`] (the script layer's engine, scope and controller, built
//! like `robosim run`'s), adding what a terminal needs:
//!
//! * a line editor with history in the user's data directory
//!   (`$XDG_DATA_HOME/robosim/history`, else `~/.local/share/robosim/history`; the directory
//!   is created when missing; no history when neither variable is set), tab completion of
//!   functions, variables, taught points and robot names ([`input::complete`]), hints (the
//!   history, or a function's parameters after `name(`), bracket highlighting, and
//!   multi-line input: an input with an open bracket, string or comment continues on the
//!   next line ([`input::is_complete`]);
//! * after each input: its value, or for inputs that moved the robot the status line
//!   (joints, TCP, configuration, clearance), and `taught P1` / `re-taught P1`;
//! * errors with a caret under the position in the input just typed; the session goes on;
//! * Ctrl-C while an input runs stops it at its next operation (the robot stays where the
//!   last completed cycle left it); with a paced live view (`--live`) it stops the robot in
//!   the middle of a move, at the cycle the view shows, like releasing a pendant's enable
//!   switch, and says so; Ctrl-C at the prompt clears the line; Ctrl-D (or
//!   `:quit`) leaves, asking first when taught points are not saved;
//! * meta commands ([`input::META`]).
//!
//! When standard input is not a terminal the same loop reads it line by line with no prompt
//! or decorations (so sessions can be scripted); errors go to standard error with the input's
//! line number, and the exit status is 1 if any input failed.

pub mod input;

use crate::script::session::render_error;
use crate::script::{PrintSink, ScriptError, ScriptOptions, Session};
use input::Names;
use rustyline::completion::{Completer, Pair};
use rustyline::error::ReadlineError;
use rustyline::highlight::{CmdKind, Highlighter, MatchingBracketHighlighter};
use rustyline::hint::{Hinter, HistoryHinter};
use rustyline::history::{DefaultHistory, History};
use rustyline::validate::{ValidationContext, ValidationResult, Validator};
use rustyline::{Context, Editor, Helper};
use std::borrow::Cow;
use std::cell::RefCell;
use std::io::{BufRead, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// How the REPL starts.
#[derive(Debug, Clone, Default)]
pub struct ReplOptions {
    /// Robot, scene, robots directory, operation limit, recording: as for `robosim run`.
    pub script: ScriptOptions,
    /// A points file to load at the start.
    pub points: Option<PathBuf>,
    /// History file; `None`: [`default_history_path`].
    pub history: Option<PathBuf>,
}

/// `$XDG_DATA_HOME/robosim/history`, else `$HOME/.local/share/robosim/history`.
pub fn default_history_path() -> Option<PathBuf> {
    let data = std::env::var_os("XDG_DATA_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME")
                .filter(|v| !v.is_empty())
                .map(|h| PathBuf::from(h).join(".local/share"))
        })?;
    Some(data.join("robosim").join("history"))
}

/// The line editor's helper: completion, hints, highlighting, validation.
pub struct ReplHelper {
    pub names: Rc<RefCell<Names>>,
    history: HistoryHinter,
    brackets: MatchingBracketHighlighter,
}

impl ReplHelper {
    pub fn new(names: Rc<RefCell<Names>>) -> ReplHelper {
        ReplHelper {
            names,
            history: HistoryHinter::new(),
            brackets: MatchingBracketHighlighter::new(),
        }
    }
}

impl Completer for ReplHelper {
    type Candidate = Pair;
    fn complete(
        &self,
        line: &str,
        pos: usize,
        _ctx: &Context<'_>,
    ) -> rustyline::Result<(usize, Vec<Pair>)> {
        let (start, v) = input::complete(&self.names.borrow(), line, pos);
        Ok((
            start,
            v.into_iter()
                .map(|s| Pair {
                    display: s.clone(),
                    replacement: s,
                })
                .collect(),
        ))
    }
}

impl Hinter for ReplHelper {
    type Hint = String;
    fn hint(&self, line: &str, pos: usize, ctx: &Context<'_>) -> Option<String> {
        self.history
            .hint(line, pos, ctx)
            .or_else(|| input::signature_hint(&self.names.borrow(), line, pos))
    }
}

impl Highlighter for ReplHelper {
    fn highlight<'l>(&self, line: &'l str, pos: usize) -> Cow<'l, str> {
        self.brackets.highlight(line, pos)
    }
    fn highlight_hint<'h>(&self, hint: &'h str) -> Cow<'h, str> {
        Cow::Owned(format!("\x1b[2m{hint}\x1b[0m"))
    }
    fn highlight_char(&self, line: &str, pos: usize, kind: CmdKind) -> bool {
        self.brackets.highlight_char(line, pos, kind)
    }
}

impl Validator for ReplHelper {
    fn validate(&self, ctx: &mut ValidationContext) -> rustyline::Result<ValidationResult> {
        Ok(if input::is_complete(ctx.input()) {
            ValidationResult::Valid(None)
        } else {
            ValidationResult::Incomplete
        })
    }
}

impl Helper for ReplHelper {}

/// Where output goes: the terminal, or (piped) standard output and error.
struct Out {
    piped: bool,
}

/// A line to standard output; a reader that hung up (`robosim repl < in | head -1`) ends
/// the output quietly instead of panicking as `println!` would, and the session goes on.
fn say(s: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{s}").and_then(|_| out.flush());
}

impl Out {
    fn info(&self, s: &str) {
        say(s);
    }
    fn error(&self, s: &str) {
        if self.piped {
            eprintln!("{s}");
        } else {
            say(s);
        }
    }
}

/// What the loop does after an input.
enum Next {
    Continue,
    Quit,
}

struct Repl {
    session: Session,
    names: Rc<RefCell<Names>>,
    out: Out,
    failed: usize,
}

impl Repl {
    fn refresh_names(&self) {
        let mut n = self.names.borrow_mut();
        n.functions = self.session.function_names();
        n.variables = self.session.variable_names();
        n.points = self.session.point_names();
        if n.robots.is_empty() {
            n.robots = self.session.robot_names();
        }
        if n.signatures.is_empty() {
            n.signatures = self.session.function_hints();
        }
    }

    fn prompt(&self) -> String {
        match self.session.robot_name() {
            Some(r) => format!("{r}> "),
            None => "robosim> ".to_string(),
        }
    }

    /// Runs one input; `where_` names it in piped error messages.
    fn handle(&mut self, text: &str, where_: &str) -> Next {
        let t = text.trim();
        if t.is_empty() {
            return Next::Continue;
        }
        if t.starts_with(':') {
            return self.meta(t);
        }
        match self.session.eval(text) {
            Ok(o) => {
                for (name, again) in &o.taught {
                    self.out.info(&format!(
                        "{} {name}",
                        if *again { "re-taught" } else { "taught" }
                    ));
                }
                if let Some(v) = o.value {
                    self.out.info(&v);
                }
                if o.moved {
                    if let Some(s) = self.session.status() {
                        self.out.info(&s);
                    }
                }
            }
            Err(e) => {
                self.failed += 1;
                self.report(&e, text, where_);
            }
        }
        Next::Continue
    }

    fn report(&mut self, e: &ScriptError, text: &str, where_: &str) {
        let held = e.message.contains("stopped by the operator");
        let interrupted = held || e.message.contains("script stopped: interrupted");
        if held {
            // Ctrl-C during a paced live move: the controller holds at the cycle the view
            // shows.
            self.out.error(&format!(
                "stopped: the robot holds where the live view shows it (the last streamed cycle{})",
                self.session
                    .time()
                    .map(|t| format!(", t = {t:.3} s"))
                    .unwrap_or_default()
            ));
        } else if interrupted {
            self.out
                .error("interrupted: the robot stays where the last completed cycle left it");
        } else {
            let head = if self.out.piped {
                format!("error in {where_}:\n")
            } else {
                String::new()
            };
            self.out.error(&format!("{head}{}", render_error(e, text)));
        }
        // Interrupted or stopped in a motion: show where the robot is now.
        if interrupted || self.session.failed_motion() {
            if let Some(s) = self.session.status() {
                self.out.info(&s);
            }
        }
    }

    fn meta(&mut self, t: &str) -> Next {
        let (cmd, arg) = match t.split_once(char::is_whitespace) {
            Some((c, a)) => (c, a.trim()),
            None => (t, ""),
        };
        match cmd {
            ":help" | ":h" => {
                if arg.is_empty() {
                    let mut s = String::from("meta commands:\n");
                    for (_, d) in input::META {
                        s.push_str(&format!("  {d}\n"));
                    }
                    s.push_str("teach-in commands (help(\"name\") or :help NAME for details):\n");
                    for (name, d) in crate::script::teach_help() {
                        s.push_str(&format!("  {name:13} {d}\n"));
                    }
                    s.push_str("Tab completes functions, variables, point and robot names; an open bracket continues on the next line; Ctrl-C stops a running input; Ctrl-D quits.");
                    self.out.info(&s);
                } else {
                    self.out.info(&self.session.help(arg));
                }
            }
            ":save" => self.save(arg),
            ":load" => self.load(arg),
            ":points" => self.out.info(&self.session.points_table()),
            ":journal" => {
                let (text, _) = self.session.program("session");
                self.out.info(text.trim_end());
            }
            ":robot" => {
                if arg.is_empty() {
                    match self.session.robot_name() {
                        Some(r) => {
                            self.out.info(&format!("robot {r}"));
                            if let Some(s) = self.session.status() {
                                self.out.info(&s);
                            }
                        }
                        None => self.out.info(
                            "no robot yet: :robot NAME, use_robot(\"name\") or start with --robot FILE",
                        ),
                    }
                } else {
                    let line = format!(
                        "use_robot({});",
                        crate::script::journal::string_literal(arg)
                    );
                    self.handle(&line, ":robot");
                    if let Some(s) = self.session.status() {
                        self.out.info(&s);
                    }
                }
            }
            ":quit" | ":q" | ":exit" => return Next::Quit,
            other => {
                self.failed += 1;
                self.out.error(&format!(
                    "unknown command {other}: the meta commands are {}",
                    input::META
                        .iter()
                        .map(|(m, _)| *m)
                        .collect::<Vec<_>>()
                        .join(" ")
                ))
            }
        }
        Next::Continue
    }

    fn save(&mut self, arg: &str) {
        if arg.is_empty() {
            self.failed += 1;
            self.out.error(
                ":save FILE.rhai (the session as a program) or :save FILE.toml (the points)",
            );
            return;
        }
        let path = Path::new(arg);
        let r = if arg.ends_with(".toml") {
            self.session
                .save_points_file(path)
                .map(|n| format!("saved {n} points to {arg}"))
        } else {
            self.session.save_program(path).map(|files| {
                let names: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
                format!("saved {}", names.join(", "))
            })
        };
        match r {
            Ok(m) => self.out.info(&m),
            Err(e) => {
                self.failed += 1;
                self.out.error(&format!("error: {e}"));
            }
        }
    }

    fn load(&mut self, arg: &str) {
        let path = Path::new(arg);
        if arg.ends_with(".toml") {
            match self.session.load_points_file(path) {
                Ok(n) => self.out.info(&format!("loaded {n} points from {arg}")),
                Err(e) => {
                    self.failed += 1;
                    self.out.error(&format!("error: {e}"));
                }
            }
        } else if arg.ends_with(".rhai") {
            match std::fs::read_to_string(path) {
                Ok(text) => {
                    self.handle(&text, arg);
                }
                Err(e) => {
                    self.failed += 1;
                    self.out.error(&format!("error: {arg}: cannot read: {e}"));
                }
            }
        } else {
            self.failed += 1;
            self.out
                .error(":load FILE.toml (a points file) or :load FILE.rhai (a script)");
        }
    }
}

/// Runs the REPL until `:quit`, Ctrl-D or the end of piped input; returns the exit status
/// (0, or 1 when an input of a piped session failed).
pub fn run(opts: &ReplOptions) -> Result<u8, String> {
    let piped = !std::io::stdin().is_terminal();
    let sink: PrintSink = Rc::new(|s: &str| {
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "{s}");
    });
    let session = Session::new(&opts.script, Path::new("."), sink).map_err(|e| e.to_string())?;
    let mut repl = Repl {
        session,
        names: Rc::new(RefCell::new(Names::default())),
        out: Out { piped },
        failed: 0,
    };
    if let Some(p) = &opts.points {
        let n = repl.session.load_points_file(p)?;
        if !piped {
            repl.out
                .info(&format!("loaded {n} points from {}", p.display()));
        }
    }
    let status = if piped {
        run_piped(&mut repl)
    } else {
        run_terminal(&mut repl, opts)
    };
    repl.session.finish()?;
    status
}

fn run_piped(repl: &mut Repl) -> Result<u8, String> {
    let stdin = std::io::stdin();
    let mut buffer = String::new();
    let mut first_line = 0;
    for (i, line) in stdin.lock().lines().enumerate() {
        let line = line.map_err(|e| format!("cannot read standard input: {e}"))?;
        if buffer.is_empty() {
            first_line = i + 1;
        }
        buffer.push_str(&line);
        buffer.push('\n');
        if input::is_complete(&buffer) {
            let text = std::mem::take(&mut buffer);
            if let Next::Quit = repl.handle(&text, &format!("stdin line {first_line}")) {
                return Ok(finish_status(repl));
            }
        }
    }
    if !buffer.trim().is_empty() {
        let text = std::mem::take(&mut buffer);
        repl.handle(
            &text,
            &format!("stdin line {first_line} (unfinished at the end)"),
        );
    }
    Ok(finish_status(repl))
}

fn finish_status(repl: &Repl) -> u8 {
    let unsaved = repl.session.unsaved_points();
    if !unsaved.is_empty() {
        eprintln!(
            "warning: taught points not saved: {} (:save FILE)",
            unsaved.join(", ")
        );
    }
    u8::from(repl.failed > 0)
}

fn run_terminal(repl: &mut Repl, opts: &ReplOptions) -> Result<u8, String> {
    let config = rustyline::Config::builder()
        .auto_add_history(false)
        .history_ignore_space(true)
        .completion_type(rustyline::CompletionType::List)
        .max_history_size(10_000)
        .map_err(|e| e.to_string())?
        .build();
    let mut rl: Editor<ReplHelper, DefaultHistory> =
        Editor::with_config(config).map_err(|e| format!("cannot start the line editor: {e}"))?;
    rl.set_helper(Some(ReplHelper::new(repl.names.clone())));
    let history = opts.history.clone().or_else(default_history_path);
    if let Some(h) = &history {
        if h.exists() {
            let _ = rl.load_history(h);
        }
    }
    say(&format!(
        "robosim repl: :help lists the commands, Tab completes, Ctrl-D quits{}",
        repl.session
            .robot_name()
            .map(|r| format!(" (robot {r})"))
            .unwrap_or_default()
    ));
    loop {
        repl.refresh_names();
        match rl.readline(&repl.prompt()) {
            Ok(line) => {
                if !line.trim().is_empty() {
                    let _ = rl.add_history_entry(line.as_str());
                }
                if let Next::Quit = repl.handle(&line, "input") {
                    if confirm_quit(repl, &mut rl) {
                        break;
                    }
                }
            }
            Err(ReadlineError::Interrupted) => continue,
            Err(ReadlineError::Eof) => {
                if confirm_quit(repl, &mut rl) {
                    break;
                }
            }
            Err(e) => return Err(format!("cannot read input: {e}")),
        }
    }
    if let Some(h) = &history {
        if let Some(dir) = h.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        if let Err(e) = rl.history_mut().save(h) {
            eprintln!("warning: cannot write history {}: {e}", h.display());
        }
    }
    Ok(0)
}

/// True to quit: no unsaved points, or the user says yes (Ctrl-D again also quits).
fn confirm_quit(repl: &Repl, rl: &mut Editor<ReplHelper, DefaultHistory>) -> bool {
    let unsaved = repl.session.unsaved_points();
    if unsaved.is_empty() {
        return true;
    }
    let q = format!(
        "taught points not saved: {} — quit anyway? [y/N] ",
        unsaved.join(", ")
    );
    match rl.readline(&q) {
        Ok(a) => matches!(a.trim(), "y" | "Y" | "yes"),
        Err(ReadlineError::Eof) => true,
        Err(_) => false,
    }
}
