//! `robosim check [PATH...]`: runs every exercise script, each in a fresh engine, one line
//! per script and the closing line `N passed, N failed`. A failing script's printed output
//! is shown below its error. Ctrl-C stops the running scripts at their next operation; the
//! check then ends with `interrupted` and exit status 1 (the scripts not yet run are not
//! counted).
//!
//! For courses and sweeps (`docs/batch-grading.md`): `--jobs N` runs scripts in parallel
//! ([`super::batch`]), `--shard I/N` runs the I-th of N deterministic slices of the list,
//! `--format junit|jsonl` writes reports for CI systems and graders, `--timeout S` bounds
//! each script's wall time, `--manifest FILE` reads the jobs (script, robot, cell,
//! parameters) from a CSV file ([`super::manifest`]). Whatever the number of workers, the
//! report lists the scripts in the order of the list, each script's lines together.

use super::batch::{run_jobs, Job, Outcome, Status};
use super::run::render_error;
use anyhow::Context;
use robosim::script::{Constant, ScriptOptions};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// The report format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// One line per script (`ok` / `FAILED`), then `N passed, N failed`.
    Text,
    /// A JUnit XML document (CI systems display it); the summary goes to stderr.
    Junit,
    /// One JSON object per line and script; the summary goes to stderr.
    Jsonl,
}

/// Options of `check` beyond those shared with `run`.
#[derive(clap::Args, Clone, Debug)]
pub struct CheckArgs {
    /// Scripts run in parallel, each in its own engine [default: the number of cores].
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
    /// Run only the I-th of N deterministic slices of the script list (1 ≤ I ≤ N): script k
    /// (counting from 0 in list order) belongs to slice k mod N + 1.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Report format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    format: Format,
    /// Wall-clock limit per script in seconds, on top of the operation limit; 0: none.
    #[arg(
        long,
        value_name = "S",
        default_value = "300",
        allow_hyphen_values = true
    )]
    timeout: String,
    /// Read the jobs from a CSV file (script, robot, cell, parameters) instead of PATHs.
    #[arg(long, value_name = "FILE", conflicts_with = "paths")]
    manifest: Option<PathBuf>,
}

/// A slice `index/count` of the job list (1-based index).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Parses `I/N` with 1 ≤ I ≤ N.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let bad =
            |why: &str| format!("bad --shard {s:?}: {why} (expected I/N with 1 ≤ I ≤ N, e.g. 2/4)");
        let (i, n) = s.split_once('/').ok_or_else(|| bad("no '/'"))?;
        let index: usize = i
            .trim()
            .parse()
            .map_err(|_| bad("I is not a whole number"))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number"))?;
        if count == 0 {
            return Err(bad("N must be at least 1"));
        }
        if index == 0 {
            return Err(bad("slices count from 1"));
        }
        if index > count {
            return Err(bad(&format!("slice {index} of {count} does not exist")));
        }
        Ok(Shard { index, count })
    }

    /// Whether job `k` (0-based, in list order) belongs to this slice.
    pub fn holds(&self, k: usize) -> bool {
        k % self.count == self.index - 1
    }
}

/// Parses `--timeout`: seconds, 0 for none.
fn parse_timeout(s: &str) -> anyhow::Result<Option<Duration>> {
    let t: f64 = s.trim().parse().map_err(|_| {
        anyhow::anyhow!(
            "bad --timeout {s:?}: expected seconds as a number, e.g. --timeout 30 (0: no limit)"
        )
    })?;
    if !t.is_finite() || t < 0.0 {
        anyhow::bail!(
            "bad --timeout {s:?}: expected a non-negative number of seconds (0: no limit)"
        );
    }
    if t > 1e9 {
        anyhow::bail!("bad --timeout {s:?}: at most 1e9 seconds (0: no limit)");
    }
    Ok((t > 0.0).then(|| Duration::from_secs_f64(t)))
}

pub fn check(
    paths: &[PathBuf],
    opts: &ScriptOptions,
    args: &CheckArgs,
) -> anyhow::Result<ExitCode> {
    let shard = args
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()
        .map_err(anyhow::Error::msg)?;
    let timeout = parse_timeout(&args.timeout)?;
    let workers = match args.jobs {
        Some(0) => anyhow::bail!("bad --jobs 0: at least one script must run at a time"),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let base = ScriptOptions {
        timeout,
        ..opts.clone()
    };
    let all = match &args.manifest {
        Some(m) => manifest_jobs(m, &base)?,
        None => path_jobs(paths, &base)?,
    };
    let total = all.len();
    let jobs: Vec<Job> = match shard {
        Some(s) => all
            .into_iter()
            .enumerate()
            .filter(|(k, _)| s.holds(*k))
            .map(|(_, j)| j)
            .collect(),
        None => all,
    };
    if jobs.is_empty() {
        if let Some(s) = shard {
            eprintln!(
                "note: slice {}/{} holds none of the {total} scripts",
                s.index, s.count
            );
        }
    }
    // As in `run`: Ctrl-C sets the flag every engine polls; the scripts end with an error.
    let _ = ctrlc::set_handler(|| {
        robosim::script::interrupt_flag().store(true, std::sync::atomic::Ordering::Relaxed);
    });
    let mut report = Report::new(args.format, &jobs, shard);
    let bar = progress_bar(jobs.len());
    let started = Instant::now();
    let not_started = run_jobs(jobs.clone(), workers, |i, outcome| {
        report.finished(i, outcome, &bar);
    })
    .context("cannot start a worker thread")?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    report.end(not_started, started.elapsed().as_secs_f64())
}

/// The jobs of PATH arguments: every `*.rhai` under them, in order.
fn path_jobs(paths: &[PathBuf], opts: &ScriptOptions) -> anyhow::Result<Vec<Job>> {
    let roots = if paths.is_empty() {
        vec![PathBuf::from("scripts")]
    } else {
        paths.to_vec()
    };
    let mut scripts = Vec::new();
    for root in &roots {
        collect(root, &mut scripts).with_context(|| format!("cannot read {}", root.display()))?;
    }
    if scripts.is_empty() {
        anyhow::bail!("no *.rhai scripts found in {}", display_list(&roots));
    }
    Ok(scripts
        .into_iter()
        .map(|s| Job {
            label: s.display().to_string(),
            script: s,
            opts: opts.clone(),
        })
        .collect())
}

/// The jobs of a manifest, one per row.
fn manifest_jobs(path: &Path, opts: &ScriptOptions) -> anyhow::Result<Vec<Job>> {
    let rows = super::manifest::read(path, &opts.robots_dir)?;
    Ok(rows
        .into_iter()
        .map(|row| {
            let label = match &row.name {
                Some(n) => format!("{n} ({}:{})", path.display(), row.line),
                None if row.written.is_empty() => {
                    format!("{} ({}:{})", row.script.display(), path.display(), row.line)
                }
                None => format!(
                    "{} [{}] ({}:{})",
                    row.script.display(),
                    row.written.join(", "),
                    path.display(),
                    row.line
                ),
            };
            let mut o = opts.clone();
            if row.robot.is_some() {
                o.robot = row.robot.clone();
            }
            if row.cell.is_some() {
                o.scene = row.cell.clone();
            }
            o.constants = row.constants.clone();
            Job {
                label,
                script: row.script,
                opts: o,
            }
        })
        .collect())
}

/// A progress bar on stderr when it is a terminal; `None` otherwise.
fn progress_bar(n: usize) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() || n == 0 {
        return None;
    }
    let bar = indicatif::ProgressBar::new(n as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{bar:40} {pos}/{len} scripts, {elapsed} (about {eta} left) {msg}",
    ) {
        bar.set_style(style);
    }
    Some(bar)
}

/// Collects outcomes and writes them in list order as they become available.
struct Report<'a> {
    format: Format,
    jobs: &'a [Job],
    shard: Option<Shard>,
    outcomes: Vec<Option<Outcome>>,
    /// The first job not yet written (jobs start in list order, so every job before it
    /// has an outcome).
    next: usize,
    passed: usize,
    failed: usize,
    did_not_finish: usize,
    interrupted: Vec<usize>,
}

impl<'a> Report<'a> {
    fn new(format: Format, jobs: &'a [Job], shard: Option<Shard>) -> Report<'a> {
        Report {
            format,
            jobs,
            shard,
            outcomes: vec![None; jobs.len()],
            next: 0,
            passed: 0,
            failed: 0,
            did_not_finish: 0,
            interrupted: Vec::new(),
        }
    }

    fn finished(&mut self, i: usize, outcome: Outcome, bar: &Option<indicatif::ProgressBar>) {
        match outcome.status {
            Status::Passed => self.passed += 1,
            Status::Interrupted => self.interrupted.push(i),
            s => {
                self.failed += 1;
                if !s.finished() {
                    self.did_not_finish += 1;
                }
            }
        }
        self.outcomes[i] = Some(outcome);
        let mut text = String::new();
        while let Some(Some(o)) = self.outcomes.get(self.next) {
            text.push_str(&self.render(self.next, o));
            self.next += 1;
        }
        match bar {
            Some(b) => {
                b.inc(1);
                if self.failed > 0 {
                    b.set_message(format!("{} failed", self.failed));
                }
                if !text.is_empty() {
                    b.suspend(|| write_out(&text));
                }
            }
            None => write_out(&text),
        }
    }

    /// One job's lines in the streaming formats (text, jsonl); JUnit writes at the end.
    fn render(&self, i: usize, o: &Outcome) -> String {
        let job = &self.jobs[i];
        match self.format {
            Format::Junit => String::new(),
            Format::Jsonl => json_line(job, o),
            Format::Text => text_block(job, o),
        }
    }

    fn end(self, not_started: usize, seconds: f64) -> anyhow::Result<ExitCode> {
        let mut summary = format!("{} passed, {} failed", self.passed, self.failed);
        if self.did_not_finish > 0 {
            summary.push_str(&format!(" ({} did not finish)", self.did_not_finish));
        }
        if self.format == Format::Junit {
            write_out(&junit(self.jobs, &self.outcomes, self.shard, seconds));
        }
        let to_stdout = self.format == Format::Text;
        let say = |line: &str| {
            if to_stdout {
                write_out(&format!("{line}\n"));
            } else {
                eprintln!("{line}");
            }
        };
        let stopped = !self.interrupted.is_empty()
            || robosim::script::interrupt_flag().load(std::sync::atomic::Ordering::Relaxed);
        if stopped {
            say(&format!(
                "{summary}, interrupted ({not_started} of {} scripts not run)",
                self.jobs.len()
            ));
            eprintln!("error: interrupted (Ctrl-C)");
            return Ok(ExitCode::from(1));
        }
        say(&summary);
        Ok(if self.failed == 0 {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        })
    }
}

fn write_out(text: &str) {
    if text.is_empty() {
        return;
    }
    // Ends quietly on a closed pipe; another write error is reported when the command ends.
    let mut out = super::output::stdout();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        super::output::note(e);
    }
}

fn text_block(job: &Job, o: &Outcome) -> String {
    let ms = o.seconds * 1e3;
    match o.status {
        Status::Passed => format!("ok     {} ({ms:.0} ms)\n", job.label),
        Status::Interrupted => format!("INTERRUPTED {} ({ms:.0} ms)\n", job.label),
        s => {
            let note = if s.finished() { "" } else { ", did not finish" };
            let mut t = format!("FAILED {} ({ms:.0} ms{note})\n", job.label);
            if let Some(e) = &o.error {
                for line in render_error(e).lines() {
                    t.push_str(&format!("       {line}\n"));
                }
            }
            if !o.output.is_empty() {
                t.push_str("       output:\n");
                for line in o.output.lines() {
                    t.push_str(&format!("       | {line}\n"));
                }
            }
            t
        }
    }
}

fn constant_json(c: &Constant) -> serde_json::Value {
    match c {
        Constant::Int(i) => (*i).into(),
        Constant::Float(x) => (*x).into(),
        Constant::Bool(b) => (*b).into(),
        Constant::Text(t) => t.clone().into(),
    }
}

/// One `--format jsonl` line.
fn json_line(job: &Job, o: &Outcome) -> String {
    use serde_json::{json, Map, Value};
    let error = o.error.as_ref().map(|e| {
        json!({
            "message": e.message,
            "origin": e.origin,
            "line": e.line,
            "column": e.column,
        })
    });
    let params: Map<String, Value> = job
        .opts
        .constants
        .iter()
        .map(|(n, v)| (n.clone(), constant_json(v)))
        .collect();
    let report = o.report.as_ref();
    let v = json!({
        "name": job.label,
        "path": job.script.display().to_string(),
        "status": o.status.name(),
        "finished": o.status.finished(),
        "time": o.seconds,
        "robot": report.and_then(|r| r.robot.clone()),
        "cycle_time": report.and_then(|r| r.cycle_time),
        "error": error,
        "parameters": params,
        "output": o.output,
    });
    format!("{v}\n")
}

/// Escapes text for XML character data and attributes, dropping the characters XML 1.0
/// cannot hold (control characters other than tab and line breaks).
fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(c),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

/// The JUnit XML document: one `<testcase>` per script; a failed script has a `<failure>`,
/// one that did not finish an `<error>`, and what it printed goes to `<system-out>`.
fn junit(jobs: &[Job], outcomes: &[Option<Outcome>], shard: Option<Shard>, seconds: f64) -> String {
    let name = match shard {
        Some(s) => format!("robosim check (slice {}/{})", s.index, s.count),
        None => "robosim check".to_string(),
    };
    let (mut failures, mut errors, mut skipped) = (0, 0, 0);
    let mut cases = String::new();
    for (job, o) in jobs.iter().zip(outcomes) {
        let class = job
            .script
            .parent()
            .map(|p| p.display().to_string())
            .filter(|p| !p.is_empty())
            .unwrap_or_else(|| ".".into());
        let time = o.as_ref().map_or(0.0, |o| o.seconds);
        cases.push_str(&format!(
            "    <testcase name=\"{}\" classname=\"{}\" time=\"{time:.3}\"",
            xml_escape(&job.label),
            xml_escape(&class)
        ));
        let Some(o) = o else {
            skipped += 1;
            cases.push_str(
                ">\n      <skipped message=\"not run (interrupted)\"/>\n    </testcase>\n",
            );
            continue;
        };
        cases.push_str(">\n");
        let message = o.error.as_ref().map(|e| e.to_string()).unwrap_or_default();
        let detail = o.error.as_ref().map(render_error).unwrap_or_default();
        match o.status {
            Status::Passed => {}
            Status::Failed => {
                failures += 1;
                cases.push_str(&format!(
                    "      <failure message=\"{}\" type=\"script error\">{}</failure>\n",
                    xml_escape(&message),
                    xml_escape(&detail)
                ));
            }
            s => {
                errors += 1;
                cases.push_str(&format!(
                    "      <error message=\"{}\" type=\"{}\">{}</error>\n",
                    xml_escape(&message),
                    s.name(),
                    xml_escape(&detail)
                ));
            }
        }
        if !o.output.is_empty() {
            cases.push_str(&format!(
                "      <system-out>{}</system-out>\n",
                xml_escape(&o.output)
            ));
        }
        cases.push_str("    </testcase>\n");
    }
    let n = jobs.len();
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <testsuites name=\"{n_}\" tests=\"{n}\" failures=\"{failures}\" errors=\"{errors}\" skipped=\"{skipped}\" time=\"{seconds:.3}\">\n  \
         <testsuite name=\"{n_}\" tests=\"{n}\" failures=\"{failures}\" errors=\"{errors}\" skipped=\"{skipped}\" time=\"{seconds:.3}\">\n\
         {cases}  </testsuite>\n</testsuites>\n",
        n_ = xml_escape(&name)
    )
}

/// A file is taken as given; a directory is searched recursively for `*.rhai`, sorted.
fn collect(path: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    if path.is_file() {
        out.push(path.to_path_buf());
        return Ok(());
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(path)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            collect(&p, out)?;
        } else if p.extension().is_some_and(|e| e == "rhai") {
            out.push(p);
        }
    }
    Ok(())
}

fn display_list(paths: &[PathBuf]) -> String {
    paths
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_list() {
        for count in 1..6 {
            let shards: Vec<Shard> = (1..=count)
                .map(|i| Shard::parse(&format!("{i}/{count}")).unwrap())
                .collect();
            for k in 0..23 {
                assert_eq!(shards.iter().filter(|s| s.holds(k)).count(), 1, "{k}");
            }
        }
        for bad in ["3/2", "0/2", "1/0", "x/2", "2", "1/-1", ""] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        assert!(Shard::parse("3/2")
            .unwrap_err()
            .contains("slice 3 of 2 does not exist"));
    }

    #[test]
    fn xml_escape_keeps_text_and_drops_what_xml_cannot_hold() {
        assert_eq!(
            xml_escape("a<b & \"c\"\u{1}"),
            "a&lt;b &amp; &quot;c&quot;\u{FFFD}"
        );
    }
}
