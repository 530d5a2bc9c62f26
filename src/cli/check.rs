//! `robosim check [PATH...]`: runs every exercise script, each in a fresh engine, one line
//! per script and the closing line `N passed, N failed`. A failing script's printed output
//! is shown below its error. Ctrl-C stops the running script at its next operation; the
//! check then ends with `interrupted` and exit status 1 (the scripts not yet run are not
//! counted).

use super::output::outln;
use super::run::render_error;
use anyhow::Context;
use robosim::script::{run_file, PrintSink, ScriptOptions};
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::rc::Rc;
use std::time::Instant;

pub fn check(paths: &[PathBuf], opts: &ScriptOptions) -> anyhow::Result<ExitCode> {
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
    // As in `run`: Ctrl-C sets the flag the engine polls; the script ends with an error.
    let _ = ctrlc::set_handler(|| {
        robosim::script::interrupt_flag().store(true, std::sync::atomic::Ordering::Relaxed);
    });
    let interrupted =
        || robosim::script::interrupt_flag().load(std::sync::atomic::Ordering::Relaxed);
    let (mut passed, mut failed) = (0, 0);
    for (i, script) in scripts.iter().enumerate() {
        let output = Rc::new(RefCell::new(String::new()));
        let sink_buf = output.clone();
        let sink: PrintSink = Rc::new(move |s: &str| {
            let mut b = sink_buf.borrow_mut();
            b.push_str(s);
            b.push('\n');
        });
        let start = Instant::now();
        let result = run_file(script, opts, sink);
        let ms = start.elapsed().as_secs_f64() * 1e3;
        if interrupted() {
            outln!("INTERRUPTED {} ({ms:.0} ms)", script.display());
            outln!(
                "{passed} passed, {failed} failed, interrupted ({} of {} scripts not run)",
                scripts.len() - i - 1,
                scripts.len()
            );
            eprintln!("error: interrupted (Ctrl-C)");
            return Ok(ExitCode::from(1));
        }
        match result {
            Ok(_) => {
                passed += 1;
                outln!("ok     {} ({ms:.0} ms)", script.display());
            }
            Err(e) => {
                failed += 1;
                outln!("FAILED {} ({ms:.0} ms)", script.display());
                for line in render_error(&e).lines() {
                    outln!("       {line}");
                }
                let out = output.borrow();
                if !out.is_empty() {
                    outln!("       output:");
                    for line in out.lines() {
                        outln!("       | {line}");
                    }
                }
            }
        }
    }
    outln!("{passed} passed, {failed} failed");
    Ok(if failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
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
