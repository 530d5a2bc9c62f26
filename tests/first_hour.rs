//! A newcomer's first hour (issue 16): units and names that cannot bite. Each test is a
//! mistake a new user made: a radian value that was meant in degrees, an error naming a
//! command the user never typed, mm and m in one message, a start in a singularity, a typo,
//! a bare point name, a tool that passes through the table, a program written back with
//! 17-digit radians, a robot file without speeds, an unknown robot name.
//!
//! Expected values are derived by hand here (5 rad = 286.48°, the degrees of a `deg()`
//! literal, the robots in `robots/`), not copied from robosim's output.

use crate::util::{repo_path, run_script, stderr, stdout};
use robosim::script::ScriptOptions;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};

/// A piped REPL session in `dir` with `args`.
fn repl(dir: &Path, args: &[&str], input: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_robosim"))
        .arg("repl")
        .args(args)
        .current_dir(dir)
        .env("XDG_DATA_HOME", dir.join("data"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("robosim repl starts");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    child.wait_with_output().expect("robosim repl ends")
}

/// A piped session on the UR5 from the checkout.
fn ur5(input: &str) -> Output {
    let dir = tempfile::tempdir().unwrap();
    let robot = repo_path("robots/ur5.toml");
    let robots = repo_path("robots");
    repl(
        dir.path(),
        &[
            "--robot",
            robot.to_str().unwrap(),
            "--robots-dir",
            robots.to_str().unwrap(),
        ],
        input,
    )
}

fn script(
    src: &str,
) -> (
    Vec<String>,
    Result<robosim::script::RunReport, robosim::script::ScriptError>,
) {
    run_script(src, "first_hour.rhai", &ScriptOptions::default())
}

#[test]
fn a_jog_of_five_radians_warns_with_degrees_and_the_deg_form() {
    let out = ur5("jog_joint(2, 5)\njog_joint(2, deg(5))\n");
    let text = stdout(&out);
    // 5 rad · 180/π = 286.4789°.
    assert!(
        text.contains("warning: jog_joint(2, 5): 5 rad = 286.48° is more than a quarter turn"),
        "{text}"
    );
    assert!(text.contains("write jog_joint(2, deg(5))"), "{text}");
    assert_eq!(
        text.matches("warning:").count(),
        1,
        "deg(5) is plausible: {text}"
    );
    // A target beyond a full turn (7 rad = 401.07°) warns too, also when the limits then stop
    // it (the UR5's are ±360°) ...
    let (lines, r) =
        script("use_robot(\"ur5\"); move_joints([7, deg(-90), deg(90), deg(-90), deg(-90), 0]);");
    assert!(
        r.unwrap_err()
            .message
            .starts_with("move_joints: joint shoulder_pan would be at 401.0705°"),
        "{lines:?}"
    );
    assert!(
        lines[0].starts_with("warning: move_joints: joint 1 (shoulder_pan) target 7 rad = 401.07°"),
        "{lines:?}"
    );
    assert!(lines[0].contains("write deg(7)"), "{lines:?}");
    // ... and the move runs when the limits allow it (a joint with ±720°).
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("turntable.toml");
    std::fs::write(
        &file,
        "[robot]\nname = \"turntable\"\nunits = { length = \"m\", angle = \"deg\" }\n\
         [[joint]]\nname = \"table\"\nmotion = \"Rz\"\ntr = [0.5, 0, 0]\nlimits = [-720, 720]\nmax_velocity = 90\nmax_acceleration = 180\n",
    )
    .unwrap();
    let opts = ScriptOptions {
        robot: Some(file),
        ..Default::default()
    };
    let (lines, r) = run_script(
        "move_joints([7]);\nprint(`at ${joints()[0]}`);",
        "t.rhai",
        &opts,
    );
    r.unwrap();
    assert!(
        lines[0].starts_with("warning: move_joints: joint 1 (table) target 7 rad = 401.07°"),
        "{lines:?}"
    );
    assert_eq!(lines[1], "at 7.0");
    // A taught point or a named configuration is deliberate: no warning.
    let (lines, r) = script("use_robot(\"ur5\"); move_ptp(\"home\"); move_ptp(\"zero\");");
    r.unwrap();
    assert!(lines.is_empty(), "{lines:?}");
}

#[test]
fn errors_name_the_command_typed_and_one_unit_per_quantity() {
    let out = ur5("jog_joint(1, 10)\njog_lin(\"z\", -100)\n");
    let err = stderr(&out);
    // 10 rad from the start: shoulder_pan would be at 572.9578° > 360°.
    assert!(
        err.contains("jog_joint: joint shoulder_pan would be at 572.9578° outside its limits [-360.0000°, 360.0000°]"),
        "{err}"
    );
    assert!(!err.contains("move_ptp"), "{err}");
    let line = err
        .lines()
        .find(|l| l.contains("beyond the reach"))
        .unwrap_or_else(|| panic!("{err}"));
    assert!(line.contains("jog_lin: target unreachable"), "{line}");
    // Both distances in mm: "… mm beyond the reach of ur5 (max 817.3 mm)" (a2 + a3 + d5 … is
    // not checked here, only the unit).
    assert!(line.contains(" mm beyond the reach of ur5 (max "), "{line}");
    assert!(line.contains(" mm) (line 1, column 1)"), "{line}");
    assert!(!line.contains(" m)"), "{line}");
    // The relative moves of a script, too.
    let (_, r) = script("use_robot(\"ur5\"); move_ptp_rel([10, 0, 0, 0, 0, 0]);");
    assert!(r
        .unwrap_err()
        .message
        .starts_with("move_ptp_rel: joint shoulder_pan"));
}

#[test]
fn the_repl_starts_where_a_first_jog_lin_works_and_home_is_a_target() {
    // The UR5's home (upright, q5 = 0) is singular; the REPL starts at `ready` instead.
    let out = ur5("print(`start ${joints().map(|q| to_deg(q))}`)\njog_lin(\"z\", mm(10))\nmove_ptp(\"home\")\nprint(`home ${joints().map(|q| to_deg(q))}`)\n");
    assert!(out.status.success(), "{}{}", stdout(&out), stderr(&out));
    let text = stdout(&out);
    assert!(
        text.contains("start [0.0, -90.0, 90.0, -90.0, -90.0, 0.0]"),
        "{text}"
    );
    assert!(
        text.contains("home [0.0, -90.0, 0.0, -90.0, 0.0, 0.0]"),
        "{text}"
    );
    // `robosim run` keeps starting at home.
    let (lines, r) = script("use_robot(\"ur5\"); print(`${joints().map(|q| to_deg(q))}`);");
    r.unwrap();
    assert_eq!(lines, vec!["[0.0, -90.0, 0.0, -90.0, 0.0, 0.0]"]);
}

#[test]
fn after_a_failed_move_the_repl_shows_where_the_robot_is() {
    // Turning the tool by 10 rad about its y axis: the wrist cannot follow half way (a joint
    // speed limit); the status line after the error shows where it stopped, not the start.
    // An unreachable target stops before moving: the status line shows the robot unmoved.
    let out = ur5("jog_rot(\"y\", 10, \"tool\")\njog_lin(\"z\", 0.9)\n");
    let (text, err) = (stdout(&out), stderr(&out));
    assert!(err.contains("jog_rot: joint wrist_1 would need"), "{err}");
    assert!(err.contains("jog_lin: target unreachable"), "{err}");
    let status: Vec<&str> = text.lines().filter(|l| l.starts_with("q [")).collect();
    assert_eq!(status.len(), 2, "a status line after each error: {text}");
    assert!(
        !status[0].starts_with("q [0.00, -90.00, 90.00, -90.00, -90.00, 0.00]"),
        "{text}"
    );
    assert_eq!(status[0], status[1], "{text}");
}

#[test]
fn typos_suggest_the_command_meant() {
    let e = |src: &str| {
        script(&format!("use_robot(\"ur5\");\n{src}"))
            .1
            .unwrap_err()
            .message
    };
    let m = e("move_ln(\"home\");");
    assert!(
        m.starts_with("function not found: move_ln (string); did you mean `move_lin`?"),
        "{m}"
    );
    assert!(!m.contains("ImmutableString"), "{m}");
    for (typed, ours) in [
        ("movej", "move_ptp"),
        ("MoveJ", "move_ptp"),
        ("PTP", "move_ptp"),
        ("movel", "move_lin"),
        ("MoveL", "move_lin"),
        ("LIN", "move_lin"),
    ] {
        let m = e(&format!("{typed}(\"home\");"));
        assert!(
            m.contains(&format!(
                "did you mean `{ours}` (robosim's name for {typed})?"
            )),
            "{m}"
        );
    }
    // A bare taught point name: the string form, with the call it was typed in.
    let m = e("teach(\"P1\");\nmove_lin(P1);");
    assert!(
        m.starts_with("Variable not found: P1: did you mean move_lin(\"P1\")?"),
        "{m}"
    );
    let m = e("move_ptp(home);");
    assert!(m.contains("did you mean move_ptp(\"home\")?"), "{m}");
    // help() with no argument lists the commands.
    let (lines, r) = script("print(help());");
    r.unwrap();
    let text = lines.join("\n");
    for name in ["move_ptp", "jog_joint", "jtraj", "fmt", "teach"] {
        assert!(text.contains(&format!("  {name} ")), "{name}: {text}");
    }
}

#[test]
fn numbers_for_people_are_rounded_and_values_stay_exact() {
    let (lines, r) = script(
        "let t = 17.979999999999816;\nprint(`cycle time ${fmt(t, 2)} s`);\nprint(fmt([-0.001, 1.5], 2));\nprint(`${round_to(t, 2) == 17.98} ${t == 17.979999999999816}`);",
    );
    r.unwrap();
    assert_eq!(
        lines,
        vec!["cycle time 17.98 s", "[0.00, 1.50]", "true true"]
    );
    // The shipped example prints its cycle time for people.
    let out = Command::new(env!("CARGO_BIN_EXE_robosim"))
        .args(["run", "scripts/pick_place.rhai"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let text = stdout(&out);
    let line = text
        .lines()
        .find(|l| l.starts_with("pick and place:"))
        .unwrap();
    let secs: Vec<&str> = line
        .split_whitespace()
        .filter(|w| w.contains('.'))
        .collect();
    assert!(
        secs.iter()
            .all(|w| w.trim_start_matches('(').split('.').nth(1).unwrap().len() == 2),
        "{line}"
    );
    // where() in the REPL: degrees and millimetres like the status line, the time in s; the
    // map itself keeps radians (printed by the script).
    let out = ur5("where()\nprint(where().joints[1] == deg(-90))\n");
    let text = stdout(&out);
    assert!(
        text.contains("q [0.00, -90.00, 90.00, -90.00, -90.00, 0.00]°  tcp ("),
        "{text}"
    );
    assert!(text.contains(" t 0.000 s"), "{text}");
    assert!(text.contains("true"), "{text}");
    assert!(!text.contains("-0.00"), "{text}");
}

#[test]
fn a_tool_without_shapes_in_a_cell_is_reported_once_with_a_default_shape() {
    let src = "use_robot(\"ur5\");\n\
        add_box(\"table\", pose(0, 0, -0.5), vec3(1.0, 1.0, 0.02));\n\
        set_tool(pose(0, 0, 0.15));\n\
        move_ptp(\"zero\"); move_ptp(\"home\");\n\
        set_tool(tool(), default_tool_shapes());\n\
        let s = tool_shapes();\n\
        print(`${s.len()} ${s[0].shape} ${s[0].radius} ${s[0].height}`);\n\
        move_ptp(\"zero\");";
    let (lines, r) = script(src);
    r.unwrap();
    let warnings: Vec<&String> = lines.iter().filter(|l| l.starts_with("warning:")).collect();
    assert_eq!(warnings.len(), 1, "{lines:?}");
    assert!(
        warnings[0].contains("no collision shapes, but its TCP is 150.00 mm from the flange"),
        "{lines:?}"
    );
    assert!(
        warnings[0].contains("set_tool(tool(), default_tool_shapes())"),
        "{lines:?}"
    );
    // One cylinder, 20 mm radius, flange to TCP (150 mm).
    assert!(
        lines.contains(&"1 cylinder 0.02 0.15".to_string()),
        "{lines:?}"
    );
    // Without a cell nothing is checked and nothing is said.
    let (lines, r) = script("use_robot(\"ur5\"); set_tool(pose(0, 0, 0.15)); move_ptp(\"zero\");");
    r.unwrap();
    assert!(lines.is_empty(), "{lines:?}");
}

#[test]
fn a_saved_program_reads_like_one_a_person_wrote_and_still_replays() {
    let dir = tempfile::tempdir().unwrap();
    let robot = repo_path("robots/ur5.toml");
    let robots = repo_path("robots");
    let args = [
        "--robot",
        robot.to_str().unwrap(),
        "--robots-dir",
        robots.to_str().unwrap(),
    ];
    let session = "jog_joint(1, deg(15))\nteach(\"P1\")\njog_lin(\"z\", mm(80))\nteach(\"P2\")\n\
        move_lin(\"P1\", #{ zone: mm(20) }); move_ptp(\"P2\")\nmove_lin(\"P1\")\n:save prog.rhai\n";
    let out = repl(dir.path(), &args, session);
    assert!(out.status.success(), "{}{}", stdout(&out), stderr(&out));
    let prog = std::fs::read_to_string(dir.path().join("prog.rhai")).unwrap();
    // The start (ready, since home is singular), the jog in degrees, points by name, the
    // blended move with its zone.
    assert!(prog.contains("move_ptp(\"ready\");"), "{prog}");
    assert!(
        prog.contains("move_ptp([deg(15), deg(-90), deg(90), deg(-90), deg(-90), deg(0)]);"),
        "{prog}"
    );
    assert!(
        prog.contains("move_lin(\"P1\", #{ zone: mm(20) });"),
        "{prog}"
    );
    assert!(prog.contains("move_ptp(\"P2\");"), "{prog}");
    // No 17-digit radians anywhere.
    assert!(
        !prog
            .split(|c: char| !(c.is_ascii_digit() || c == '.'))
            .any(|w| w.len() > 16),
        "{prog}"
    );
    // `robosim run` replays it: its own final assertions (1e-9) pass.
    let out = Command::new(env!("CARGO_BIN_EXE_robosim"))
        .args(["run", "prog.rhai", "--robots-dir", robots.to_str().unwrap()])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}{}\n{prog}",
        stdout(&out),
        stderr(&out)
    );
}

#[test]
fn a_kinematics_only_robot_file_needs_no_speeds_until_it_moves() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("arm.toml");
    std::fs::write(
        &file,
        "[robot]\nname = \"arm\"\nunits = { length = \"m\", angle = \"deg\" }\n\
         [[joint]]\nname = \"a\"\nmotion = \"Rz\"\ntr = [1, 0, 0]\nlimits = [-180, 180]\n\
         [[joint]]\nname = \"b\"\nmotion = \"Rz\"\ntr = [1, 0, 0]\nlimits = [-180, 180]\nmax_velocity = 90\nmax_acceleration = 90\n",
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_robosim"))
        .args(["fk", f, "--joints", "90,0", "--deg"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stdout(&out).contains("y = 2.000000 m"), "{}", stdout(&out));
    let opts = ScriptOptions {
        robot: Some(file.clone()),
        ..Default::default()
    };
    let (_, r) = run_script("move_joints([0.1, 0.0]);", "k.rhai", &opts);
    let m = r.unwrap_err().message;
    assert!(m.starts_with("move_joints: arm cannot move"), "{m}");
    assert!(
        m.contains("joint a (max_velocity and max_acceleration)"),
        "{m}"
    );
}

#[test]
fn robot_names_resolve_and_unknown_ones_list_the_robots() {
    // An unknown name lists what robots/ has (read here, independently).
    let mut names: Vec<String> = std::fs::read_dir(repo_path("robots"))
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "toml")
                .then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    let out = Command::new(env!("CARGO_BIN_EXE_robosim"))
        .args(["fk", "ur6", "--joints", "0,0,0,0,0,0"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(err.contains("no robot named \"ur6\""), "{err}");
    assert!(err.contains(&names.join(", ")), "{err}");
    // `repl --robot ur5` takes a name, from any directory (the robots directory of the
    // checkout robosim was built from).
    let dir = tempfile::tempdir().unwrap();
    let out = repl(
        dir.path(),
        &["--robot", "ur5"],
        "print(`robot ${robot().name}`)\n",
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stdout(&out).contains("robot ur5"), "{}", stdout(&out));
    let out = repl(dir.path(), &["--robot", "ur6"], "");
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("no robot named \"ur6\""),
        "{}",
        stderr(&out)
    );
}

#[test]
fn run_checks_the_robot_file_before_the_script_starts() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.toml"), "[robot]\nname = \"x\"\n").unwrap();
    std::fs::write(
        dir.path().join("p.rhai"),
        "print(\"started\");\nmove_joints([0]);\n",
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_robosim"))
        .args(["run", "p.rhai", "--robot", "bad.toml"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!stdout(&out).contains("started"), "{}", stdout(&out));
    let err = stderr(&out);
    assert!(err.starts_with("error: --robot: bad.toml:1:1:"), "{err}");
}
