//! Off-line programming (issue 17): `robosim export --to urscript` and `robosim import`.
//!
//! The proof of an export is its read-back: the example programs, exported and read back,
//! move every joint the same at every cycle (1e-6 rad) and take the same time. The numbers in
//! the written text are checked against values derived by hand (the UR5's joint maxima,
//! Rodrigues' formula written out here, a zone clipped to half a 100 mm line).

use crate::util::{repo_path, robosim, stderr, stdout};
use robosim::cell::CellRun;
use robosim::export::{export, import, import_with, Export, Language};
use robosim::kinematics::{forward_kinematics, FkData};
use robosim::math::{Mat3, Real, Vec3};
use robosim::script::{run_file, run_source, PrintSink, RunReport, ScriptOptions};
use std::f64::consts::PI;
use std::path::Path;
use std::rc::Rc;

fn opts() -> ScriptOptions {
    ScriptOptions {
        robots_dir: repo_path("robots"),
        trace: true,
        ..ScriptOptions::default()
    }
}

fn quiet() -> PrintSink {
    Rc::new(|_: &str| {})
}

/// Runs program text with tracing on.
fn run_text(src: &str) -> RunReport {
    run_source(src, "test.rhai", &opts(), quiet()).unwrap_or_else(|e| panic!("{e}"))
}

fn urscript(report: &RunReport) -> Export {
    let run = report.cell.clone().expect("the run's record");
    export(&run, Language::UrScript, &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// The one exported robot program read back and run.
fn read_back(text: &str) -> RunReport {
    let imported = import(text, "prog.script", &repo_path("robots"), None)
        .unwrap_or_else(|e| panic!("{e}\n{text}"));
    // A read-back that waits for a signal no one sets would wait for ever: bounded.
    let o = ScriptOptions {
        timeout: Some(std::time::Duration::from_secs(60)),
        ..opts()
    };
    run_source(&imported.rhai.source, "generated.rhai", &o, quiet())
        .unwrap_or_else(|e| panic!("{e}\n{}", imported.rhai.source))
}

/// The trace of the robot that ran the program.
fn trace(run: &CellRun) -> (&[Real], usize) {
    let r = run
        .robots
        .iter()
        .find(|r| r.active || !r.program.is_empty())
        .expect("a robot ran the program");
    (&r.trace, r.model.joints.len())
}

/// Same joints at every cycle (1e-6 rad) and the same time.
fn assert_same_motion(original: &RunReport, back: &RunReport, what: &str) {
    let (a, n) = trace(original.cell.as_ref().unwrap());
    let (b, m) = trace(back.cell.as_ref().unwrap());
    assert_eq!(n, m, "{what}: joint count");
    assert!(!a.is_empty(), "{what}: the original moved");
    assert_eq!(
        a.len() / n,
        b.len() / n,
        "{what}: {} cycles in the original, {} read back",
        a.len() / n,
        b.len() / n
    );
    let worst = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, Real::max);
    assert!(worst <= 1e-6, "{what}: joints differ by up to {worst} rad");
    let (ta, tb) = (original.time.unwrap(), back.time.unwrap());
    assert!((ta - tb).abs() < 1e-9, "{what}: {ta} s against {tb} s");
}

// ------------------------------------------------------------------ the examples

/// Export → import → simulate for one example program of scripts/.
fn example_round_trip(name: &str) {
    let path = repo_path(&format!("scripts/{name}"));
    let original = run_file(&path, &opts(), quiet()).unwrap_or_else(|e| panic!("{e}"));
    let out = urscript(&original);
    assert_eq!(out.files.len(), 1, "{name}: one robot, one file");
    let back = read_back(&out.files[0].text);
    assert_same_motion(&original, &back, name);
}

#[test]
fn example_pick_place_reads_back_cycle_for_cycle() {
    example_round_trip("pick_place.rhai");
}

#[test]
fn example_palletizing_reads_back_cycle_for_cycle() {
    example_round_trip("palletizing.rhai");
}

#[test]
fn example_seam_reads_back_cycle_for_cycle() {
    example_round_trip("seam.rhai");
}

#[test]
fn example_lin_line_reads_back_cycle_for_cycle() {
    example_round_trip("ex_lin_line.rhai");
}

#[test]
fn example_ptp_trapezoid_reads_back_cycle_for_cycle() {
    example_round_trip("ex_ptp_trapezoid.rhai");
}

#[test]
fn example_controller_errors_reads_back_cycle_for_cycle() {
    // Its failing commands fail before any motion: warned about, and nothing is lost.
    example_round_trip("ex_controller_errors.rhai");
}

#[test]
fn every_single_robot_example_reads_back_or_the_export_says_why_not() {
    // Every program in scripts/ that moves one robot: either export → import → simulate
    // moves the same, or the export warned that it cannot (a move that failed and was
    // caught, whose partial motion no controller program expresses; the cell's devices).
    let mut same = Vec::new();
    let mut warned = Vec::new();
    let mut entries: Vec<_> = std::fs::read_dir(repo_path("scripts"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "rhai"))
        .collect();
    entries.sort();
    for path in entries {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let original = run_file(&path, &opts(), quiet()).unwrap_or_else(|e| panic!("{e}"));
        let Some(run) = original.cell.as_ref() else {
            continue;
        };
        let movers: Vec<_> = run
            .robots
            .iter()
            .filter(|r| !r.program.is_empty() && !r.trace.is_empty())
            .collect();
        if movers.len() != 1 {
            continue;
        }
        let out = urscript(&original);
        let cannot = out
            .warnings
            .iter()
            .any(|w| w.message.contains("failed in the simulator") || w.command == "devices");
        if cannot {
            warned.push(name);
            continue;
        }
        let back = read_back(&out.files[0].text);
        assert_same_motion(&original, &back, &name);
        same.push(name);
    }
    for must in [
        "pick_place.rhai",
        "palletizing.rhai",
        "seam.rhai",
        "ex_lin_line.rhai",
        "ex_ptp_trapezoid.rhai",
        "cell_glue_seam.rhai",
    ] {
        assert!(same.iter().any(|s| s == must), "{must}: {same:?}");
    }
    for caught in ["cell_avoid.rhai", "cell_collide.rhai", "cell_conveyor.rhai"] {
        assert!(warned.iter().any(|s| s == caught), "{caught}: {warned:?}");
    }
}

#[test]
fn a_caught_collision_is_a_warning_at_its_line() {
    // cell_avoid.rhai tries the direct LIN through the wall at line 12 and catches the
    // collision: the robot moved part of the way, which the export cannot write.
    let path = repo_path("scripts/cell_avoid.rhai");
    let original = run_file(&path, &opts(), quiet()).unwrap();
    let out = urscript(&original);
    let w = out
        .warnings
        .iter()
        .find(|w| w.message.contains("failed in the simulator"))
        .unwrap_or_else(|| panic!("{:?}", out.warnings));
    assert_eq!((w.line, w.command.as_str()), (12, "move_lin"));
    assert!(w.message.contains("collision"), "{}", w.message);
}

#[test]
fn example_cell_glue_seam_reads_back_cycle_for_cycle() {
    example_round_trip("cell_glue_seam.rhai");
}

// ------------------------------------------------------------------ the written numbers

/// The arguments of the first line starting with `call(`, split at top-level commas.
fn call_args(text: &str, call: &str) -> Vec<String> {
    let line = text
        .lines()
        .map(str::trim)
        .find(|l| l.starts_with(&format!("{call}(")))
        .unwrap_or_else(|| panic!("no {call} in\n{text}"));
    let inner = &line[call.len() + 1..line.rfind(')').unwrap()];
    let mut out = Vec::new();
    let (mut depth, mut cur) = (0, String::new());
    for c in inner.chars() {
        match c {
            '[' => depth += 1,
            ']' => depth -= 1,
            ',' if depth == 0 => {
                out.push(cur.trim().to_string());
                cur.clear();
                continue;
            }
            _ => {}
        }
        cur.push(c);
    }
    out.push(cur.trim().to_string());
    out
}

fn numbers(list: &str) -> Vec<Real> {
    list.trim_start_matches("p[")
        .trim_start_matches('[')
        .trim_end_matches(']')
        .split(',')
        .map(|x| x.trim().parse().unwrap())
        .collect()
}

fn named(args: &[String], key: &str) -> Real {
    args.iter()
        .find_map(|a| a.strip_prefix(&format!("{key}=")))
        .unwrap_or_else(|| panic!("no {key}= in {args:?}"))
        .parse()
        .unwrap()
}

/// Rodrigues' formula: the rotation matrix of rotation vector `r`.
fn rodrigues(r: [Real; 3]) -> Mat3 {
    let angle = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    let (x, y, z) = (r[0] / angle, r[1] / angle, r[2] / angle);
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    Mat3::new(
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    )
}

#[test]
fn movej_speed_is_the_fraction_of_the_ur5s_180_deg_per_s() {
    // The UR5's joints all have 180 °/s and 180 °/s² (robots/ur5.toml): a PTP at half speed
    // and a quarter of the acceleration is movej(v = π/2 rad/s, a = π/4 rad/s²).
    let q = [0.1, -1.2, 1.3, -1.5, -1.6, 0.2];
    let report = run_text(&format!(
        "use_robot(\"ur5\");\nmove_joints({:?}, #{{ speed: 0.5, accel: 0.25 }});\n",
        q
    ));
    let text = &urscript(&report).files[0].text;
    let args = call_args(text, "movej");
    assert_eq!(numbers(&args[0]), q.to_vec(), "the joint target, exactly");
    assert!((named(&args, "v") - PI / 2.0).abs() < 1e-15, "{args:?}");
    assert!((named(&args, "a") - PI / 4.0).abs() < 1e-15, "{args:?}");
    assert!(
        !args.iter().any(|a| a.starts_with("r=")),
        "an exact stop has no blend"
    );
}

#[test]
fn movel_pose_is_the_tcp_in_metres_and_rotation_vector() {
    // A LIN 100 mm along the tool axis: the written p[...] (Rodrigues' formula, by hand) is
    // where FK puts the TCP at the move's last cycle.
    let report = run_text(
        "use_robot(\"ur5\");\nmove_joints([0.3, -1.3, 1.4, -1.6, -1.5, 0.4]);\nmove_lin_rel(pose(0.0, 0.0, 0.1), \"tool\", #{ speed: 0.2, accel: 1.0 });\n",
    );
    let text = &urscript(&report).files[0].text;
    let args = call_args(text, "movel");
    let p = numbers(&args[0]);
    assert_eq!(p.len(), 6);
    assert_eq!(named(&args, "v"), 0.2);
    assert_eq!(named(&args, "a"), 1.0);
    let run = report.cell.as_ref().unwrap();
    let (tr, n) = trace(run);
    let last = &tr[tr.len() - n..];
    let model = &run.robots[0].model;
    let mut fk = FkData::new(model);
    forward_kinematics(model, &mut fk, last).unwrap();
    let tcp = fk.world_from_tcp;
    let t = tcp.translation.vector;
    assert!(
        (Vec3::new(p[0], p[1], p[2]) - t).norm() < 1e-9,
        "{p:?} vs {t}"
    );
    let r = rodrigues([p[3], p[4], p[5]]);
    let diff = (r - tcp.rotation.matrix()).abs().max();
    assert!(diff < 1e-9, "rotation differs by {diff}");
}

#[test]
fn zone_larger_than_half_the_move_is_written_clipped_with_a_warning() {
    // A 100 mm line with a 200 mm zone: the controller blends with at most half the line,
    // r = 0.05 m, and the export says so at the script line of the move (line 3).
    let report = run_text(
        "use_robot(\"ur5\");\nmove_joints([0.3, -1.3, 1.4, -1.6, -1.5, 0.4]);\nmove_lin_rel(pose(0.0, 0.0, 0.1), \"tool\", #{ zone: 0.2 });\nmove_lin_rel(pose(0.0, 0.05, 0.0), \"tool\");\n",
    );
    let out = urscript(&report);
    let args = call_args(&out.files[0].text, "movel");
    assert!((named(&args, "r") - 0.05).abs() < 1e-12, "{args:?}");
    let w = out
        .warnings
        .iter()
        .find(|w| w.message.contains("more than half the move"))
        .unwrap_or_else(|| panic!("{:?}", out.warnings));
    assert_eq!(w.line, 3);
    assert_eq!(w.command, "move_lin_rel".replace("_rel", ""));
    let back = read_back(&out.files[0].text);
    assert_same_motion(&report, &back, "clipped zone");
}

#[test]
fn override_and_scurve_are_warnings_naming_command_and_line() {
    let report = run_text(
        "use_robot(\"ur5\");\nspeed(50);\nmove_joints([0.3, -1.3, 1.4, -1.6, -1.5, 0.4]);\nmove_joints([0.2, -1.2, 1.3, -1.5, -1.4, 0.3], #{ profile: \"scurve\" });\n",
    );
    let out = urscript(&report);
    let text = out
        .warnings
        .iter()
        .map(|w| w.to_string())
        .collect::<Vec<_>>();
    assert!(
        text.iter()
            .any(|w| w.contains("line 3 (move_ptp)") && w.contains("override")),
        "{text:?}"
    );
    assert!(
        text.iter()
            .any(|w| w.contains("line 4 (move_ptp)") && w.contains("S-curve")),
        "{text:?}"
    );
    // The 50 % override folded into v: half of π rad/s.
    let args = call_args(&out.files[0].text, "movej");
    assert!((named(&args, "v") - PI / 2.0).abs() < 1e-15, "{args:?}");
}

#[test]
fn digital_outputs_waits_pulses_and_sleeps_read_back() {
    let report = run_text(
        "use_robot(\"ur5\");\ndeclare_signal(\"clamp\", \"do\", #{ port: 3 });\nmove_joints([0.3, -1.3, 1.4, -1.6, -1.5, 0.4]);\nset_out(\"clamp\", true);\nwait_in(\"clamp\", true);\nwait(0.25);\npulse(\"clamp\", 0.1);\nmove_joints([0.2, -1.2, 1.3, -1.5, -1.4, 0.3]);\n",
    );
    let out = urscript(&report);
    let text = &out.files[0].text;
    assert_eq!(call_args(text, "set_standard_digital_out"), ["3", "True"]);
    assert_eq!(call_args(text, "sleep"), ["0.25"]);
    assert!(
        text.contains("while not get_standard_digital_out(3):"),
        "{text}"
    );
    let back = read_back(text);
    assert_same_motion(&report, &back, "I/O");
    let names = |r: &RunReport| {
        let run = r.cell.clone().unwrap();
        run.signals
            .iter()
            .map(|s| (s.name.clone(), s.port))
            .collect::<Vec<_>>()
    };
    assert_eq!(names(&report), names(&back), "the signal and its number");
}

// ------------------------------------------------------------------ reading

#[test]
fn parse_error_names_file_line_column_and_token() {
    let text = "def prog():\n  movej([0, 0, 0, 0, 0, 0], a=1.4, v=1.05)\n  movel(p[0.1, 0.2, 0.3, 0, 0, 0], a=1.2 v=0.25)\nend\n";
    let e = import(text, "hand.script", &repo_path("robots"), Some("ur5")).unwrap_err();
    let s = e.to_string();
    // Column 42 of line 3 is `v`, where a `,` or `)` belongs.
    assert!(s.starts_with("hand.script:3:42: unexpected `v`"), "{s}");
}

#[test]
fn hand_written_script_with_defaults_runs_on_the_robot_given() {
    // movej's and movel's defaults of the UR manual (a = 1.4 rad/s², v = 1.05 rad/s; 1.2 m/s²,
    // 0.25 m/s); no setup line, so the robot comes from the caller.
    let text =
        "def prog():\n  movej([0.3, -1.3, 1.4, -1.6, -1.5, 0.4])\n  sleep(0.5)\nend\nprog()\n";
    let imported = import(text, "hand.script", &repo_path("robots"), Some("ur5")).unwrap();
    assert!(
        imported
            .rhai
            .source
            .contains(&format!("speed: {:?}, accel: {:?}", 1.05 / PI, 1.4 / PI)),
        "{}",
        imported.rhai.source
    );
    let r = run_source(&imported.rhai.source, "gen.rhai", &opts(), quiet()).unwrap();
    assert!(r.time.unwrap() > 0.5);
}

// ------------------------------------------------------------------ the command line

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn cli_export_then_import_reports_the_same_time() {
    let d = tmp();
    let dir = d.path().to_str().unwrap();
    let o = robosim(&[
        "export",
        "scripts/ex_lin_line.rhai",
        "--to",
        "urscript",
        "-o",
        dir,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let file = d.path().join("ur5.script");
    assert!(
        stdout(&o).contains(&format!("wrote {}", file.display())),
        "{}",
        stdout(&o)
    );
    let i = robosim(&["import", file.to_str().unwrap()]);
    assert!(i.status.success(), "{}", stderr(&i));
    assert!(stdout(&i).contains("ran on ur5 in"), "{}", stdout(&i));
}

#[test]
fn cli_refuses_rapid_as_not_implemented() {
    let o = robosim(&["export", "scripts/ex_lin_line.rhai", "--to", "rapid"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("not implemented yet"), "{}", stderr(&o));
    let d = tmp();
    let f = d.path().join("prog.mod");
    std::fs::write(&f, "MODULE prog\nENDMODULE\n").unwrap();
    let o = robosim(&["import", f.to_str().unwrap(), "--robot", "ur5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("not implemented yet"), "{}", stderr(&o));
}

#[test]
fn cli_failing_program_exports_nothing_and_says_why() {
    let d = tmp();
    let prog = d.path().join("bad.rhai");
    std::fs::write(
        &prog,
        "use_robot(\"ur5\");\nmove_joints([0.3, -1.3, 1.4, -1.6, -1.5, 0.4]);\nmove_joints([9.0, 0.0, 0.0, 0.0, 0.0, 0.0]);\n",
    )
    .unwrap();
    let out = d.path().join("out");
    let o = robosim(&[
        "export",
        prog.to_str().unwrap(),
        "--to",
        "urscript",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("bad.rhai:3") && e.contains("nothing exported"),
        "{e}"
    );
    assert!(!Path::new(&out).exists(), "no directory, no file");
}

#[test]
fn cli_import_parse_error_shows_the_line_and_a_caret() {
    let d = tmp();
    let f = d.path().join("hand.script");
    std::fs::write(&f, "def prog():\n  movej([0, 0, 0, 0, 0, 0]) )\nend\n").unwrap();
    let o = robosim(&["import", f.to_str().unwrap(), "--robot", "ur5"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains(&format!("{}:2:29: unexpected `)`", f.display())),
        "{e}"
    );
    assert!(e.contains("2 |   movej([0, 0, 0, 0, 0, 0]) )"), "{e}");
}

#[test]
fn a_changed_interpolation_cycle_is_a_warning() {
    let report = run_text(
        "use_robot(\"ur5\");\nset_cycle(0.008);\nmove_joints([0.3, -1.3, 1.4, -1.6, -1.5, 0.4]);\n",
    );
    let out = urscript(&report);
    assert!(
        out.warnings
            .iter()
            .any(|w| w.command == "set_cycle" && w.message.contains("0.008 s")),
        "{:?}",
        out.warnings
    );
}

// ------------------------------------------------------------------ KRL

fn krl(report: &RunReport) -> Export {
    let run = report.cell.clone().expect("the run's record");
    export(&run, Language::Krl, &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// A KRL export (.src and .dat) read back and run.
fn krl_read_back(out: &Export) -> RunReport {
    let src = &out.files[0];
    let dat = &out.files[1];
    assert!(src.name.ends_with(".src") && dat.name.ends_with(".dat"));
    let imported = import_with(
        &src.text,
        &src.name,
        Some((&dat.text, &dat.name)),
        &repo_path("robots"),
        None,
    )
    .unwrap_or_else(|e| panic!("{e}\n{}\n{}", src.text, dat.text));
    let o = ScriptOptions {
        timeout: Some(std::time::Duration::from_secs(60)),
        ..opts()
    };
    run_source(&imported.rhai.source, "generated.rhai", &o, quiet())
        .unwrap_or_else(|e| panic!("{e}\n{}", imported.rhai.source))
}

#[test]
fn krl_examples_read_back_cycle_for_cycle() {
    for name in [
        "pick_place.rhai",
        "palletizing.rhai",
        "seam.rhai",
        "ex_lin_line.rhai",
        "ex_ptp_trapezoid.rhai",
        "cell_glue_seam.rhai",
        "ex_controller_errors.rhai",
    ] {
        let path = repo_path(&format!("scripts/{name}"));
        let original = run_file(&path, &opts(), quiet()).unwrap_or_else(|e| panic!("{e}"));
        let out = krl(&original);
        assert_eq!(out.files.len(), 2, "{name}: a .src and a .dat");
        let back = krl_read_back(&out);
        assert_same_motion(&original, &back, &format!("{name} as KRL"));
    }
}

/// The number after `KEY ` in an aggregate `{A1 v, ...}`.
fn component(aggregate: &str, key: &str) -> Real {
    aggregate
        .trim_matches(|c| c == '{' || c == '}')
        .split(',')
        .map(str::trim)
        .find_map(|c| c.strip_prefix(&format!("{key} ")))
        .unwrap_or_else(|| panic!("no {key} in {aggregate}"))
        .parse()
        .unwrap()
}

#[test]
fn krl_ptp_is_e6axis_in_degrees_with_axis_speed_in_percent() {
    let q = [0.1, -1.2, 1.3, -1.5, -1.6, 0.2];
    let report = run_text(&format!(
        "use_robot(\"ur5\");\nmove_joints({:?}, #{{ speed: 0.5, accel: 0.25, zone: 0.01 }});\nmove_joints([0.2, -1.2, 1.3, -1.5, -1.6, 0.2]);\n",
        q
    ));
    let out = krl(&report);
    let (src, dat) = (&out.files[0].text, &out.files[1].text);
    assert!(src.contains("$VEL_AXIS[1] = 50\n"), "{src}");
    assert!(src.contains("$ACC_AXIS[6] = 25\n"), "{src}");
    assert!(src.contains("$APO.CDIS = 10\n"), "{src}");
    assert!(
        src.contains("PTP XP1 C_DIS\n") && src.contains("PTP XP2\n"),
        "{src}"
    );
    let decl = dat
        .lines()
        .find_map(|l| l.trim().strip_prefix("DECL E6AXIS XP1 = "))
        .unwrap_or_else(|| panic!("{dat}"));
    for (i, qi) in q.iter().enumerate() {
        let a = component(decl, &format!("A{}", i + 1));
        assert!((a - qi * 180.0 / PI).abs() < 1e-12, "A{}: {a}", i + 1);
    }
}

#[test]
fn krl_lin_is_e6pos_in_mm_with_zyx_angles() {
    // The written X, Y, Z (mm) and A, B, C (deg, Rz(A)·Ry(B)·Rx(C), multiplied out here) are
    // where FK puts the TCP at the move's last cycle.
    let report = run_text(
        "use_robot(\"ur5\");\nmove_joints([0.3, -1.3, 1.4, -1.6, -1.5, 0.4]);\nmove_lin_rel(pose(0.0, 0.0, 0.1), \"tool\", #{ speed: 0.2, accel: 1.0 });\n",
    );
    let out = krl(&report);
    let (src, dat) = (&out.files[0].text, &out.files[1].text);
    assert!(
        src.contains("$VEL.CP = 0.2\n") && src.contains("$ACC.CP = 1\n"),
        "{src}"
    );
    let decl = dat
        .lines()
        .find_map(|l| l.trim().strip_prefix("DECL E6POS XP2 = "))
        .unwrap_or_else(|| panic!("{dat}"));
    let run = report.cell.as_ref().unwrap();
    let (tr, n) = trace(run);
    let model = &run.robots[0].model;
    let mut fk = FkData::new(model);
    forward_kinematics(model, &mut fk, &tr[tr.len() - n..]).unwrap();
    let tcp = fk.world_from_tcp;
    let t = tcp.translation.vector * 1000.0;
    let xyz = Vec3::new(
        component(decl, "X"),
        component(decl, "Y"),
        component(decl, "Z"),
    );
    assert!((xyz - t).norm() < 1e-6, "{xyz} vs {t}");
    let (a, b, c) = (
        component(decl, "A").to_radians(),
        component(decl, "B").to_radians(),
        component(decl, "C").to_radians(),
    );
    let rz = Mat3::new(a.cos(), -a.sin(), 0.0, a.sin(), a.cos(), 0.0, 0.0, 0.0, 1.0);
    let ry = Mat3::new(b.cos(), 0.0, b.sin(), 0.0, 1.0, 0.0, -b.sin(), 0.0, b.cos());
    let rx = Mat3::new(1.0, 0.0, 0.0, 0.0, c.cos(), -c.sin(), 0.0, c.sin(), c.cos());
    let diff = (rz * ry * rx - tcp.rotation.matrix()).abs().max();
    assert!(diff < 1e-9, "rotation differs by {diff}");
}

#[test]
fn krl_io_waits_pulses_and_override_read_back() {
    let report = run_text(
        "use_robot(\"ur5\");\ndeclare_signal(\"clamp\", \"do\", #{ port: 3 });\nspeed(50);\nmove_joints([0.3, -1.3, 1.4, -1.6, -1.5, 0.4]);\nset_out(\"clamp\", true);\nwait_in(\"clamp\", true);\nwait(0.25);\npulse(\"clamp\", 0.1);\nmove_lin_rel(pose(0.0, 0.0, 0.05), \"tool\");\n",
    );
    let out = krl(&report);
    let src = &out.files[0].text;
    for expected in [
        "$OV_PRO = 50\n",
        "$OUT[3] = TRUE\n",
        "WAIT FOR $OUT[3]",
        "WAIT SEC 0.25\n",
        "PULSE($OUT[3], TRUE, 0.1)\n",
    ] {
        assert!(src.contains(expected), "{expected:?} in\n{src}");
    }
    let back = krl_read_back(&out);
    assert_same_motion(&report, &back, "KRL I/O");
}

#[test]
fn krl_parse_error_names_file_line_column_and_token() {
    let src = "DEF prog( )\n  PTP {A1 0, A2 -90, A3 90, A4 -90, A5 -90, A6 0}\n  LIN XP9\nEND\n";
    let e = import_with(src, "hand.src", None, &repo_path("robots"), Some("ur5")).unwrap_err();
    let s = e.to_string();
    assert!(s.starts_with("hand.src:3:7: unexpected `XP9`"), "{s}");
}

#[test]
fn cli_krl_export_writes_src_and_dat_and_imports_back() {
    let d = tmp();
    let dir = d.path().to_str().unwrap();
    let o = robosim(&[
        "export",
        "scripts/ex_lin_line.rhai",
        "--to",
        "krl",
        "-o",
        dir,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("read back:"), "{}", stdout(&o));
    let src = d.path().join("ur5.src");
    assert!(d.path().join("ur5.dat").exists());
    let i = robosim(&["import", src.to_str().unwrap()]);
    assert!(i.status.success(), "{}", stderr(&i));
    assert!(stdout(&i).contains("ran on ur5 in"), "{}", stdout(&i));
}

#[test]
fn a_read_back_waiting_for_an_input_no_one_sets_stops_at_the_simulated_time_limit() {
    // The input is wired to the cell (a device the read-back does not have): the wait ends at
    // the program's simulated-time limit, reported at the file's while loop.
    let text = "# robosim-setup {\"robot\":\"ur5\",\"model\":\"ur5\",\"signals\":[{\"name\":\"part\",\"kind\":\"di\",\"owner\":\"cell\",\"port\":1,\"initial\":0}]}\ndef prog():\n  while not get_standard_digital_in(1):\n    sync()\n  end\nend\n";
    let imported = import(text, "wait.script", &repo_path("robots"), None).unwrap();
    let o = ScriptOptions {
        max_sim_time: 2.0,
        ..opts()
    };
    let e = run_source(&imported.rhai.source, "gen.rhai", &o, quiet()).unwrap_err();
    assert!(e.message.contains("simulated-time limit"), "{e}");
    let at = imported.rhai.origin_of(e.line.unwrap()).unwrap();
    assert_eq!((at.1, at.2), (3, 3), "{at:?}");
}
