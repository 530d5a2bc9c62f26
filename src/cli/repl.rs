//! `robosim repl`: the teach-in REPL (see [`robosim::repl`]). Ctrl-C stops the running input
//! through the script layer's interrupt flag, as for `robosim run`.

use robosim::repl::ReplOptions;
use robosim::script::ScriptOptions;
use std::path::PathBuf;
use std::process::ExitCode;

pub fn repl(script: ScriptOptions, points: Option<PathBuf>) -> anyhow::Result<ExitCode> {
    // At the prompt the line editor reads Ctrl-C as a key (it clears the line); while an
    // input runs the terminal is cooked, SIGINT arrives here and stops the input.
    let _ = ctrlc::set_handler(|| {
        robosim::script::interrupt_flag().store(true, std::sync::atomic::Ordering::Relaxed);
    });
    let opts = ReplOptions {
        script,
        points,
        history: None,
    };
    match robosim::repl::run(&opts) {
        Ok(code) => Ok(ExitCode::from(code)),
        Err(e) => {
            eprintln!("error: {e}");
            Ok(ExitCode::from(2))
        }
    }
}
