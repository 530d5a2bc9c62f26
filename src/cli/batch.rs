//! The worker pool of `robosim check --jobs N`: scripts run in parallel, each in its own
//! engine, and no job can keep the others from finishing.
//!
//! * **Threads, not rayon.** A Rhai engine is not `Send` (no `sync` feature), so each job
//!   builds its engine inside the worker that runs it. Building one costs about a millisecond
//!   against tens of milliseconds for a typical exercise, so a plain pool of `std` threads
//!   taking the next index from an atomic counter is enough, and it allows what rayon does
//!   not: abandoning a worker that is stuck and starting a replacement.
//! * **What "hangs" means.** A script in a loop is stopped by the engine itself: by the
//!   operation limit, or by the `--timeout` deadline it checks every 1024 operations
//!   (`ScriptOptions::timeout`). A script can also sit inside one native call (a very long
//!   motion, a numeric solve) where the engine checks nothing. The supervisor (the calling
//!   thread) watches every worker: a job still running [`GRACE`] after its deadline is
//!   reported as not finished, its worker is abandoned (it exits as soon as the call
//!   returns, without reporting) and a new worker takes its place, so the other jobs finish
//!   with the full number of workers. The process exits without waiting for abandoned
//!   threads.
//! * **Panics** in robosim's own code are caught per job (`catch_unwind`); the message and
//!   location are kept for the report instead of being printed by the default hook.
//! * **Ctrl-C** sets the flag every engine polls: running jobs stop at their next operation,
//!   no new job starts.
//!
//! Results come back in the order jobs finish; the caller orders them.

use robosim::script::{run_file, PrintSink, RunReport, ScriptError, ScriptOptions};
use std::cell::RefCell;
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How long past its deadline a job may take to stop by itself before its worker is
/// abandoned (the engine checks its deadline every 1024 operations, well within this).
pub const GRACE: Duration = Duration::from_secs(2);

/// Most bytes of printed output kept per job; the rest is counted and dropped.
pub const MAX_OUTPUT: usize = 1 << 20;

/// Stack of a worker thread: the engine's recursion limits were set for the main thread's
/// 8 MiB; debug builds need more.
const WORKER_STACK: usize = 64 << 20;

/// One script run.
#[derive(Debug, Clone)]
pub struct Job {
    /// How reports name it (the path, or the manifest's name and row).
    pub label: String,
    pub script: PathBuf,
    pub opts: ScriptOptions,
}

/// How a job ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Ran to its end.
    Passed,
    /// Stopped with its own error: a failed assertion, a script error, a limit of the engine.
    Failed,
    /// Did not finish: stopped by `--timeout`.
    TimedOut,
    /// Did not finish: robosim panicked while running it (a bug in robosim).
    Crashed,
    /// Did not finish: stopped by Ctrl-C.
    Interrupted,
}

impl Status {
    /// Whether the job ran to an end of its own (passed or failed).
    pub fn finished(self) -> bool {
        matches!(self, Status::Passed | Status::Failed)
    }

    /// The name in `--format jsonl`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Passed => "passed",
            Status::Failed => "failed",
            Status::TimedOut => "timeout",
            Status::Crashed => "crashed",
            Status::Interrupted => "interrupted",
        }
    }
}

/// What a job did.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub status: Status,
    /// Wall time (s).
    pub seconds: f64,
    /// Why it failed or did not finish.
    pub error: Option<ScriptError>,
    /// Robot and cycle time of a script that ran to its end.
    pub report: Option<RunReport>,
    /// What it printed (at most [`MAX_OUTPUT`] bytes, then a note).
    pub output: String,
}

/// Printed output shared between the job's engine (writing) and the supervisor (reading
/// what an abandoned job printed).
#[derive(Default)]
struct Output {
    text: String,
    dropped: usize,
}

impl Output {
    fn push_line(&mut self, s: &str) {
        if self.text.len() + s.len() < MAX_OUTPUT {
            self.text.push_str(s);
            self.text.push('\n');
        } else {
            self.dropped += s.len() + 1;
        }
    }

    fn finish(&self) -> String {
        let mut t = self.text.clone();
        if self.dropped > 0 {
            t.push_str(&format!(
                "[{} more bytes of output dropped: at most {} MiB are kept per script]\n",
                self.dropped,
                MAX_OUTPUT >> 20
            ));
        }
        t
    }
}

/// A running job: its index, when it started, its output so far.
type RunningJob = (usize, Instant, Arc<Mutex<Output>>);

/// A worker's state as the supervisor sees it.
#[derive(Default)]
struct Worker {
    /// The job it runs and when it started it.
    running: Mutex<Option<RunningJob>>,
    /// Set by the supervisor: the worker's current job has been reported; it must exit.
    abandoned: AtomicBool,
    /// Set by the worker when it has exited.
    done: AtomicBool,
}

thread_local! {
    /// Set in worker threads: a panic there is recorded here instead of printed.
    static PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
    static IN_WORKER: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Routes panics of worker threads into their job's report; other threads keep the default
/// hook. Installed once.
fn install_panic_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if IN_WORKER.with(|w| w.get()) {
                let msg = info
                    .payload()
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| info.payload().downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "(no message)".to_string());
                let at = info
                    .location()
                    .map(|l| format!(" at {}:{}:{}", l.file(), l.line(), l.column()))
                    .unwrap_or_default();
                PANIC.with(|p| *p.borrow_mut() = Some(format!("{msg}{at}")));
            } else {
                default(info);
            }
        }));
    });
}

fn plain_error(origin: &str, message: String) -> ScriptError {
    ScriptError {
        origin: origin.to_string(),
        line: None,
        column: None,
        message,
    }
}

/// What runs a job: [`run_file`] (unit tests pass others).
pub type Runner = fn(&Job, PrintSink) -> Result<RunReport, ScriptError>;

fn run_script(job: &Job, print: PrintSink) -> Result<RunReport, ScriptError> {
    run_file(&job.script, &job.opts, print)
}

/// Runs one job on this thread.
fn run_one(job: &Job, runner: Runner, output: &Arc<Mutex<Output>>) -> Outcome {
    let sink_out = output.clone();
    let sink: PrintSink = Rc::new(move |s: &str| {
        if let Ok(mut o) = sink_out.lock() {
            o.push_line(s);
        }
    });
    let start = Instant::now();
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| runner(job, sink)));
    let seconds = start.elapsed().as_secs_f64();
    let interrupted = robosim::script::interrupt_flag().load(Ordering::Relaxed);
    let timed_out = job.opts.timeout.is_some_and(|t| start.elapsed() >= t);
    let output = output.lock().map(|o| o.finish()).unwrap_or_default();
    let origin = job.script.display().to_string();
    let (status, error, report) = match result {
        Ok(Ok(report)) => (Status::Passed, None, Some(report)),
        Ok(Err(e)) if interrupted => (Status::Interrupted, Some(e), None),
        Ok(Err(e)) if timed_out && e.message.starts_with("script stopped: timeout") => {
            (Status::TimedOut, Some(e), None)
        }
        Ok(Err(e)) => (Status::Failed, Some(e), None),
        Err(_) => {
            let what = PANIC
                .with(|p| p.borrow_mut().take())
                .unwrap_or_else(|| "(no message)".to_string());
            let e = plain_error(
                &origin,
                format!(
                    "robosim crashed while running this script (panic: {what}); this is a bug in robosim, please report it with the script"
                ),
            );
            (Status::Crashed, Some(e), None)
        }
    };
    Outcome {
        status,
        seconds,
        error,
        report,
        output,
    }
}

fn spawn_worker(
    runner: Runner,
    jobs: Arc<Vec<Job>>,
    next: Arc<AtomicUsize>,
    tx: mpsc::Sender<(usize, Outcome)>,
) -> std::io::Result<Arc<Worker>> {
    let worker = Arc::new(Worker::default());
    let me = worker.clone();
    std::thread::Builder::new()
        .name("check-worker".into())
        .stack_size(WORKER_STACK)
        .spawn(move || {
            IN_WORKER.with(|w| w.set(true));
            loop {
                if robosim::script::interrupt_flag().load(Ordering::Relaxed) {
                    break;
                }
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(job) = jobs.get(i) else { break };
                let output = Arc::new(Mutex::new(Output::default()));
                if let Ok(mut r) = me.running.lock() {
                    *r = Some((i, Instant::now(), output.clone()));
                }
                let outcome = run_one(job, runner, &output);
                if me.abandoned.load(Ordering::Acquire) {
                    // The supervisor has reported this job and replaced this worker.
                    break;
                }
                if let Ok(mut r) = me.running.lock() {
                    *r = None;
                }
                if tx.send((i, outcome)).is_err() {
                    break;
                }
            }
            me.done.store(true, Ordering::Release);
        })?;
    Ok(worker)
}

/// Runs `jobs` on `workers` threads, each job with the timeout in its options; `on_done`
/// gets every job that was started, in the order they end (`(index, outcome)`). Returns
/// the number of jobs that were never started (after Ctrl-C).
pub fn run_jobs(
    jobs: Vec<Job>,
    workers: usize,
    on_done: impl FnMut(usize, Outcome),
) -> std::io::Result<usize> {
    run_jobs_with(run_script, jobs, workers, on_done)
}

/// [`run_jobs`] with another runner than [`run_file`].
pub fn run_jobs_with(
    runner: Runner,
    jobs: Vec<Job>,
    workers: usize,
    mut on_done: impl FnMut(usize, Outcome),
) -> std::io::Result<usize> {
    install_panic_hook();
    let n = jobs.len();
    let jobs = Arc::new(jobs);
    let next = Arc::new(AtomicUsize::new(0));
    let (tx, rx) = mpsc::channel();
    let mut pool = Vec::new();
    for _ in 0..workers.clamp(1, n.max(1)) {
        pool.push(spawn_worker(
            runner,
            jobs.clone(),
            next.clone(),
            tx.clone(),
        )?);
    }
    let mut reported = vec![false; n];
    let mut count = 0;
    loop {
        match rx.recv_timeout(Duration::from_millis(50)) {
            Ok((i, outcome)) => {
                if !reported[i] {
                    reported[i] = true;
                    count += 1;
                    on_done(i, outcome);
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
        // Jobs past their deadline and the grace: report them, replace their workers.
        let mut replacements = 0;
        for w in &pool {
            if w.abandoned.load(Ordering::Relaxed) {
                continue;
            }
            let stuck = {
                let Ok(r) = w.running.lock() else { continue };
                match &*r {
                    Some((i, start, out)) => {
                        let timeout = jobs[*i].opts.timeout;
                        match timeout {
                            Some(t) if start.elapsed() > t + GRACE && !reported[*i] => {
                                Some((*i, start.elapsed(), t, out.clone()))
                            }
                            _ => None,
                        }
                    }
                    None => None,
                }
            };
            if let Some((i, elapsed, t, out)) = stuck {
                w.abandoned.store(true, Ordering::Release);
                reported[i] = true;
                count += 1;
                let job = &jobs[i];
                let output = out.lock().map(|o| o.finish()).unwrap_or_default();
                on_done(
                    i,
                    Outcome {
                        status: Status::TimedOut,
                        seconds: elapsed.as_secs_f64(),
                        error: Some(plain_error(
                            &job.script.display().to_string(),
                            format!(
                                "script stopped: timeout after {} s, and it did not stop within {} s more (busy inside one call into robosim); its worker was abandoned",
                                t.as_secs_f64(),
                                GRACE.as_secs()
                            ),
                        )),
                        report: None,
                        output,
                    },
                );
                replacements += 1;
            }
        }
        for _ in 0..replacements {
            pool.push(spawn_worker(
                runner,
                jobs.clone(),
                next.clone(),
                tx.clone(),
            )?);
        }
        let all_reported = count == n;
        let live = pool
            .iter()
            .any(|w| !w.abandoned.load(Ordering::Relaxed) && !w.done.load(Ordering::Acquire));
        if all_reported || !live {
            // Drain what finished workers sent after the last poll.
            while let Ok((i, outcome)) = rx.try_recv() {
                if !reported[i] {
                    reported[i] = true;
                    count += 1;
                    on_done(i, outcome);
                }
            }
            break;
        }
    }
    Ok(n - count)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(label: &str, timeout: Option<f64>) -> Job {
        Job {
            label: label.to_string(),
            script: PathBuf::from(label),
            opts: ScriptOptions {
                timeout: timeout.map(Duration::from_secs_f64),
                ..Default::default()
            },
        }
    }

    /// Stands in for the engine: the label says what the job does.
    fn pretend(job: &Job, print: PrintSink) -> Result<RunReport, ScriptError> {
        print(&format!("running {}", job.label));
        match job.label.as_str() {
            // Busy inside one call, never polling its deadline (as a native call would).
            "hang" => loop {
                std::thread::sleep(Duration::from_millis(10));
            },
            "panic" => panic!("deliberate test panic"),
            "fail" => Err(plain_error("fail", "assertion failed".into())),
            _ => {
                std::thread::sleep(Duration::from_millis(20));
                Ok(RunReport::default())
            }
        }
    }

    fn run(jobs: Vec<Job>, workers: usize) -> (Vec<Option<Outcome>>, usize, Duration) {
        let n = jobs.len();
        let mut out = vec![None; n];
        let start = Instant::now();
        let not_started = run_jobs_with(pretend, jobs, workers, |i, o| {
            assert!(out[i].is_none(), "job {i} reported twice");
            out[i] = Some(o);
        })
        .unwrap();
        (out, not_started, start.elapsed())
    }

    #[test]
    fn a_job_stuck_in_a_call_is_reported_and_the_others_finish() {
        // One worker: the ten jobs behind the stuck one only run if it is replaced.
        let mut jobs = vec![job("hang", Some(0.2))];
        jobs.extend((0..10).map(|i| job(&format!("ok{i}"), Some(5.0))));
        let (out, not_started, took) = run(jobs, 1);
        assert_eq!(not_started, 0);
        let hang = out[0].as_ref().unwrap();
        assert_eq!(hang.status, Status::TimedOut);
        let msg = &hang.error.as_ref().unwrap().message;
        assert!(
            msg.contains("timeout after 0.2 s") && msg.contains("abandoned"),
            "{msg}"
        );
        assert_eq!(
            hang.output, "running hang\n",
            "what it printed before it hung"
        );
        for o in &out[1..] {
            assert_eq!(o.as_ref().unwrap().status, Status::Passed);
        }
        // 0.2 s + the grace + ten 20 ms jobs; far less than forever.
        assert!(took < Duration::from_secs(10), "{took:?}");
    }

    #[test]
    fn a_panic_fails_its_job_with_the_message_and_the_others_finish() {
        let jobs = vec![
            job("ok", None),
            job("panic", None),
            job("fail", None),
            job("ok2", None),
        ];
        let (out, _, _) = run(jobs, 2);
        let statuses: Vec<Status> = out.iter().map(|o| o.as_ref().unwrap().status).collect();
        assert_eq!(
            statuses,
            [
                Status::Passed,
                Status::Crashed,
                Status::Failed,
                Status::Passed
            ]
        );
        let msg = &out[1].as_ref().unwrap().error.as_ref().unwrap().message;
        assert!(
            msg.contains("deliberate test panic") && msg.contains("batch.rs"),
            "{msg}"
        );
    }

    #[test]
    fn output_beyond_the_cap_is_counted_not_kept() {
        let mut o = Output::default();
        let line = "x".repeat(1000);
        for _ in 0..2000 {
            o.push_line(&line);
        }
        let text = o.finish();
        assert!(text.len() < MAX_OUTPUT + 200);
        assert!(
            text.contains("bytes of output dropped"),
            "{}",
            &text[text.len() - 100..]
        );
    }
}
