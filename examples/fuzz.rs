//! The long fuzzing run: `cargo run --release --example fuzz -- --target scene --seconds 600`
//! (`--target all` runs every target in turn, `--seed N` picks the generator seed; the
//! targets are in `src/fuzz/targets.rs`). Prints executions and findings per target and
//! exits with status 1 if any input panicked or was slow. See docs/hardening.md.

use std::process::ExitCode;
use std::time::Duration;

fn main() -> ExitCode {
    let mut target = "all".to_string();
    let mut seconds = 60.0;
    let mut seed = 1u64;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let value = args.next();
        let parsed = match (a.as_str(), value) {
            ("--target", Some(v)) => {
                target = v;
                true
            }
            ("--seconds", Some(v)) => v.parse().map(|s| seconds = s).is_ok(),
            ("--seed", Some(v)) => v.parse().map(|s| seed = s).is_ok(),
            _ => false,
        };
        if !parsed {
            eprintln!("usage: fuzz [--target NAME|all] [--seconds S] [--seed N]");
            return ExitCode::from(2);
        }
    }
    let mut targets = robosim::fuzz::targets::all();
    if target != "all" {
        targets.retain(|t| t.name() == target);
        if targets.is_empty() {
            let names: Vec<&str> = robosim::fuzz::targets::all()
                .iter()
                .map(|t| t.name())
                .collect();
            eprintln!("no fuzz target {target:?} (targets: {})", names.join(", "));
            return ExitCode::from(2);
        }
    }
    let mut clean = true;
    for t in &mut targets {
        let report =
            robosim::fuzz::fuzz(t.as_mut(), Duration::from_secs_f64(seconds), u64::MAX, seed);
        println!("{}", report.describe());
        clean &= report.clean();
    }
    if clean {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
