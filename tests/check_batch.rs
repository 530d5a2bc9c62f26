//! `robosim check` at scale: `--jobs`, `--shard`, `--format junit|jsonl`, `--timeout`,
//! `--manifest`, the progress bar, and jobs that fail, hang or are missing.

use crate::util::{repo_path, stderr, stdout};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn check_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_robosim"))
        .arg("check")
        .args(args)
        .arg("--robots-dir")
        .arg(repo_path("robots"))
        .current_dir(dir)
        .output()
        .expect("robosim binary runs")
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The report without the timings `(12 ms)`, which differ run to run.
fn without_times(s: &str) -> String {
    s.lines()
        .map(|l| match l.rfind(" (") {
            Some(i) if l.ends_with(" ms)") || l.contains(" ms, did not finish)") => &l[..i],
            _ => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Twelve scripts: pass, fail with output, a syntax error; slow ones mixed in so that with
/// several workers they finish out of order.
fn course(dir: &Path) -> Vec<String> {
    let mut names = Vec::new();
    for i in 0..12 {
        let name = format!("s{i:02}.rhai");
        let text = match i % 4 {
            0 => "let s = 0; for i in 0..200000 { s += i; }\nassert(s > 0, \"sum\");\n".to_string(),
            1 => format!("print(\"student {i} here\");\nassert_near(1.0, 1.5, 1e-9, \"wrong on purpose\");\n"),
            2 => "let x = ;\n".to_string(),
            _ => "assert_near(deg(180), 3.141592653589793, 1e-15);\n".to_string(),
        };
        write(dir, &name, &text);
        names.push(name);
    }
    names
}

#[test]
fn parallel_output_is_the_serial_output_in_list_order_with_each_script_together() {
    let d = tempfile::tempdir().unwrap();
    course(d.path());
    let serial = check_in(d.path(), &[".", "--jobs", "1"]);
    let parallel = check_in(d.path(), &[".", "--jobs", "4"]);
    assert_eq!(serial.status.code(), Some(1));
    assert_eq!(parallel.status.code(), Some(1));
    let (s, p) = (stdout(&serial), stdout(&parallel));
    assert_eq!(
        without_times(&s),
        without_times(&p),
        "serial:\n{s}\nparallel:\n{p}"
    );
    // 3 passing in each group of four (the slow sum and the exact π), 1 + 1 failing.
    assert_eq!(s.lines().last(), Some("6 passed, 6 failed"), "{s}");
    // A failing script's block: its FAILED line, the error with the line, then its output.
    let block: Vec<&str> = p
        .lines()
        .skip_while(|l| !l.contains("s01.rhai"))
        .take(8)
        .collect();
    assert!(block[0].starts_with("FAILED ./s01.rhai"), "{block:?}");
    assert!(block[1].contains("s01.rhai:2:"), "{block:?}");
    assert!(
        block.iter().any(|l| l.contains("| student 1 here")),
        "{block:?}"
    );
    assert!(
        stderr(&parallel).is_empty(),
        "nothing extra when piped: {}",
        stderr(&parallel)
    );
}

#[test]
fn shards_split_the_list_into_disjoint_deterministic_slices() {
    let d = tempfile::tempdir().unwrap();
    let names = course(d.path());
    let mut seen = Vec::new();
    for i in 1..=3 {
        let shard = format!("{i}/3");
        let a = stdout(&check_in(
            d.path(),
            &[".", "--shard", &shard, "--jobs", "2"],
        ));
        let b = stdout(&check_in(d.path(), &[".", "--shard", &shard]));
        assert_eq!(
            without_times(&a),
            without_times(&b),
            "slice {shard} is deterministic"
        );
        let mine: Vec<String> = names
            .iter()
            .filter(|n| a.contains(n.as_str()))
            .cloned()
            .collect();
        // Round robin over the sorted list: script k goes to slice k mod 3 + 1.
        let expect: Vec<String> = names.iter().skip(i - 1).step_by(3).cloned().collect();
        assert_eq!(mine, expect, "slice {shard}:\n{a}");
        seen.extend(mine);
    }
    seen.sort();
    assert_eq!(seen, names, "every script in exactly one slice");
}

#[test]
fn a_bad_shard_or_jobs_or_timeout_is_a_usage_error() {
    let d = tempfile::tempdir().unwrap();
    course(d.path());
    for (args, says) in [
        (vec!["--shard", "3/2"], "slice 3 of 2 does not exist"),
        (vec!["--shard", "0/2"], "slices count from 1"),
        (vec!["--shard", "two"], "expected I/N"),
        (vec!["--jobs", "0"], "bad --jobs 0"),
        (vec!["--timeout", "5min"], "expected seconds"),
        (vec!["--timeout", "-1"], "non-negative"),
    ] {
        let mut a = vec!["."];
        a.extend(args.iter().copied());
        let o = check_in(d.path(), &a);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
        assert!(stdout(&o).is_empty(), "{args:?}: nothing run");
    }
}

#[test]
fn jsonl_has_one_line_per_script_with_status_the_failing_line_and_the_cycle_time() {
    let d = tempfile::tempdir().unwrap();
    // From home, joint 1 turns 90° at the UR5's 180°/s and 180°/s²: C1 = C2 = 0.5 s, so
    // C2 > C1² and the profile is a triangle of 2·sqrt(0.5) s = 1.41421 s, stretched to
    // whole 4 ms cycles: 354 cycles = 1.416 s.
    write(
        d.path(),
        "a_move.rhai",
        "use_robot(\"ur5\");\nlet q = joints();\nq[0] += deg(90);\nmove_joints(q);\n",
    );
    write(
        d.path(),
        "b_fail.rhai",
        "let a = 1;\nlet b = 2;\n\nassert(a == b, \"a equals b\");\n",
    );
    let o = check_in(d.path(), &[".", "--format", "jsonl"]);
    assert_eq!(o.status.code(), Some(1));
    let lines: Vec<serde_json::Value> = stdout(&o)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect();
    assert_eq!(lines.len(), 2, "{}", stdout(&o));
    let (a, b) = (&lines[0], &lines[1]);
    assert_eq!(a["path"], "./a_move.rhai");
    assert_eq!(a["status"], "passed");
    assert_eq!(a["robot"], "ur5");
    let ct = a["cycle_time"].as_f64().unwrap();
    assert!((ct - 1.416).abs() < 1e-9, "cycle time {ct}");
    assert!(a["time"].as_f64().unwrap() > 0.0);
    assert!(a["error"].is_null());
    assert_eq!(b["status"], "failed");
    assert_eq!(b["finished"], true);
    assert_eq!(b["error"]["line"], 4, "{b}");
    assert!(
        b["error"]["message"]
            .as_str()
            .unwrap()
            .contains("a equals b"),
        "{b}"
    );
    // The summary goes to stderr, so stdout stays one JSON object per line.
    assert_eq!(stderr(&o).trim(), "1 passed, 1 failed");
}

#[test]
fn junit_reports_failures_and_scripts_that_did_not_finish() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "a_ok.rhai", "print(\"<fine> & dandy\");\n");
    write(d.path(), "b_fail.rhai", "assert(1 == 2, \"one is two\");\n");
    write(d.path(), "c_loop.rhai", "let i = 0;\nloop { i += 1; }\n");
    let o = check_in(
        d.path(),
        &[
            ".",
            "--format",
            "junit",
            "--timeout",
            "0.5",
            "--max-operations",
            "1000000000000",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    let x = stdout(&o);
    assert!(
        x.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites "),
        "{x}"
    );
    assert!(
        x.contains("tests=\"3\" failures=\"1\" errors=\"1\" skipped=\"0\""),
        "{x}"
    );
    assert_eq!(x.matches("<testcase ").count(), 3, "{x}");
    // The failing assertion with its line, escaped; the loop as an error (not finished).
    assert!(x.contains("<failure message=\"./b_fail.rhai:1:"), "{x}");
    assert!(x.contains("one is two"), "{x}");
    assert!(x.contains("<error message=\"./c_loop.rhai:2:"), "{x}");
    assert!(x.contains("type=\"timeout\""), "{x}");
    assert!(
        x.contains("<system-out>&lt;fine&gt; &amp; dandy\n</system-out>"),
        "{x}"
    );
    assert!(x.trim_end().ends_with("</testsuites>"), "{x}");
    assert_eq!(stderr(&o).trim(), "1 passed, 2 failed (1 did not finish)");
}

#[test]
fn a_script_that_hangs_inside_one_call_is_stopped_and_the_others_finish() {
    let d = tempfile::tempdir().unwrap();
    // A wait of 11 days at the finest cycle, allowed by a raised simulated-time limit: one
    // native call of 10^10 cycles that does not return in any useful time (the engine cannot
    // poll its deadline inside it).
    write(
        d.path(),
        "a_hang.rhai",
        "use_robot(\"ur5\");\nset_cycle(0.0001);\nwait(1e6);\n",
    );
    // A Rhai loop: stopped by the engine at its deadline.
    write(d.path(), "b_loop.rhai", "loop { }\n");
    for i in 0..6 {
        write(d.path(), &format!("c{i}.rhai"), "assert(true);\n");
    }
    let start = Instant::now();
    let o = check_in(
        d.path(),
        &[
            ".",
            "--jobs",
            "2",
            "--timeout",
            "1",
            "--max-sim-time",
            "1e9",
            "--max-operations",
            "1000000000000",
        ],
    );
    let took = start.elapsed();
    let s = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{s}");
    assert_eq!(
        s.lines().last(),
        Some("6 passed, 2 failed (2 did not finish)"),
        "{s}"
    );
    assert!(s.contains("FAILED ./a_hang.rhai"), "{s}");
    assert!(s.contains("its worker was abandoned"), "{s}");
    assert!(s.contains("script stopped: timeout after 1 s"), "{s}");
    // 1 s timeout + 2 s grace, far from the move's own duration.
    assert!(took < Duration::from_secs(30), "{took:?}");
}

#[test]
fn a_manifest_passes_parameters_in_si_units_and_a_missing_script_fails_alone() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "sweep.rhai",
        "fn twice_speed() { global::speed * 2.0 }\n\
         assert_near(speed, expected_m_s, 1e-15, \"speed in m/s\");\n\
         assert_near(twice_speed(), 2.0 * expected_m_s, 1e-15, \"visible in functions\");\n\
         assert(n == 3 && type_of(n) == \"i64\", \"n stays an integer\");\n\
         assert(robot().name == \"panda\", \"the row's robot\");\n",
    );
    write(
        d.path(),
        "jobs.csv",
        "script,robot,speed [mm/s],expected_m_s,n\n\
         sweep.rhai,panda,250,0.25,3\n\
         # a comment line\n\
         sweep.rhai,panda,1000,1.0,3\n\
         missing.rhai,panda,1,0.001,3\n\
         sweep.rhai,panda,1000,0.5,3\n",
    );
    let o = check_in(d.path(), &["--manifest", "jobs.csv", "--jobs", "2"]);
    let s = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{s}");
    assert_eq!(s.lines().last(), Some("2 passed, 2 failed"), "{s}");
    let lines: Vec<&str> = s.lines().filter(|l| !l.starts_with(' ')).collect();
    assert!(
        lines[0].starts_with(
            "ok     ./sweep.rhai [speed [mm/s]=250, expected_m_s=0.25, n=3] (jobs.csv:2)"
        ),
        "{s}"
    );
    assert!(
        lines[1].starts_with("ok ") && lines[1].contains("(jobs.csv:4)"),
        "{s}"
    );
    assert!(
        lines[2].starts_with("FAILED ./missing.rhai") && lines[2].contains("(jobs.csv:5)"),
        "{s}"
    );
    assert!(s.contains("cannot read script"), "{s}");
    assert!(
        lines[3].starts_with("FAILED ./sweep.rhai") && lines[3].contains("(jobs.csv:6)"),
        "{s}"
    );
    assert!(s.contains("speed in m/s"), "{s}");
}

#[test]
fn a_bad_manifest_names_file_line_and_column() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "jobs.csv", "script,speed [mph]\na.rhai,1\n");
    let o = check_in(d.path(), &["--manifest", "jobs.csv"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("jobs.csv:1:8: column header \"speed [mph]\": unknown unit \"mph\""),
        "{}",
        stderr(&o)
    );
    let o = check_in(d.path(), &["--manifest", "nope.csv"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nope.csv"), "{}", stderr(&o));
}
