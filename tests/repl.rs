//! `robosim repl`: a teach-in session driven through a pseudo-terminal (rexpect), piped
//! sessions, and the saved program replayed by `robosim run`.
//!
//! Expected values are hand-derived (jog increments, frame rotations) or come from a second,
//! independent run: the program `:save` writes is run by `robosim run`, and its taught points
//! and final TCP are compared with what the session itself saved and printed.

use crate::util::{repo_path, stderr, stdout};
use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};

fn repl_command(dir: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_robosim"));
    c.arg("repl")
        .arg("--robot")
        .arg(repo_path("robots/ur5.toml"))
        .arg("--robots-dir")
        .arg(repo_path("robots"))
        .args(extra)
        .current_dir(dir)
        .env("XDG_DATA_HOME", dir.join("data"))
        .env("TERM", "xterm");
    c
}

/// Runs a piped session (standard input is not a terminal).
fn piped(dir: &Path, input: &str) -> Output {
    piped_with(dir, &[], input)
}

fn piped_with(dir: &Path, extra: &[&str], input: &str) -> Output {
    let mut child = repl_command(dir, extra)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("robosim repl starts");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(input.as_bytes())
        .expect("write stdin");
    child.wait_with_output().expect("robosim repl ends")
}

fn run_program(dir: &Path, program: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_robosim"))
        .arg("run")
        .arg(program)
        .arg("--robots-dir")
        .arg(repo_path("robots"))
        .current_dir(dir)
        .output()
        .expect("robosim run")
}

/// Every number in `text` (after `key`, if given).
fn numbers(text: &str) -> Vec<f64> {
    text.split(|c: char| !(c.is_ascii_digit() || "+-.e".contains(c)))
        .filter_map(|s| s.parse::<f64>().ok())
        .collect()
}

/// The joints (degrees, as written) of every point of a points file, by name.
fn points_file(path: &Path) -> Vec<(String, Vec<f64>)> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let v: toml::Value = toml::from_str(&text).expect("points file parses");
    v["point"]
        .as_array()
        .expect("points")
        .iter()
        .map(|p| {
            let q = p["joints"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)).unwrap())
                .collect();
            (p["name"].as_str().unwrap().to_string(), q)
        })
        .collect()
}

/// Points files agree: the same names in the same order, joints within `tol_rad`.
fn assert_same_points(a: &Path, b: &Path, tol_rad: f64) {
    let (pa, pb) = (points_file(a), points_file(b));
    assert_eq!(
        pa.iter().map(|p| &p.0).collect::<Vec<_>>(),
        pb.iter().map(|p| &p.0).collect::<Vec<_>>()
    );
    for ((name, qa), (_, qb)) in pa.iter().zip(&pb) {
        for (x, y) in qa.iter().zip(qb) {
            assert!(
                (x - y).to_radians().abs() <= tol_rad,
                "{name}: {x}° vs {y}° differ by more than {tol_rad} rad"
            );
        }
    }
}

/// Appends `extra` to a copy of the saved program and runs it.
fn replay_with(dir: &Path, program: &str, extra: &str) -> Output {
    let text = std::fs::read_to_string(dir.join(program)).expect("saved program");
    std::fs::write(dir.join("replay.rhai"), format!("{text}\n{extra}\n")).unwrap();
    run_program(dir, "replay.rhai")
}

/// The numbers printed on the line that starts with `tag`.
fn tagged(out: &str, tag: &str) -> Vec<f64> {
    let line = out
        .lines()
        .find(|l| l.starts_with(tag))
        .unwrap_or_else(|| panic!("no line starting with {tag:?} in:\n{out}"));
    numbers(&line[tag.len()..])
}

const START: &str = "move_joints([0, deg(-90), deg(90), deg(-90), deg(-90), 0])";

#[test]
fn a_terminal_session_jogs_teaches_recovers_and_saves_a_program_run_replays() {
    let dir = tempfile::tempdir().unwrap();
    let mut cmd = repl_command(dir.path(), &["--max-operations", "4000000000"]);
    cmd.env("COLUMNS", "200");
    let mut p = rexpect::session::spawn_command(cmd, Some(60_000)).expect("spawn repl in a pty");
    p.exp_string("ur5> ").unwrap();

    // Jog: 10° on joint 1 from the start pose; the status line shows it in degrees.
    p.send_line(START).unwrap();
    p.exp_string("front up").unwrap();
    p.send_line("jog_joint(1, deg(10))").unwrap();
    p.exp_string("q [10.00, -90.00, 90.00, -90.00, -90.00, 0.00]")
        .unwrap();
    p.send_line("teach(\"P1\")").unwrap();
    p.exp_string("taught P1").unwrap();
    // 50 mm straight up in the base frame: only z changes.
    p.send_line("let t0 = tcp();").unwrap();
    p.send_line("jog_lin(\"z\", mm(50))").unwrap();
    p.exp_string("tcp (").unwrap();
    p.send_line("print(`dz ${(tcp().z - t0.z) * 1000.0} dx ${(tcp().x - t0.x) * 1000.0}`)")
        .unwrap();
    let (_, m) = p.exp_regex(r"dz [-0-9.e]+ dx [-0-9.e]+").unwrap();
    let v = numbers(&m);
    assert!((v[0] - 50.0).abs() < 1e-6 && v[1].abs() < 1e-6, "{m}");
    p.send_line("teach(\"Pick\")").unwrap();
    p.exp_string("taught Pick").unwrap();

    // Move between the two points.
    p.send_line("move_ptp(\"P1\")").unwrap();
    p.exp_string("q [10.00, -90.00, 90.00, -90.00, -90.00, 0.00]")
        .unwrap();

    // A bad line: the error points at the column in the line just typed; nothing is lost.
    p.send_line("move_lin(P9)").unwrap();
    p.exp_string("^ Variable not found: P9 (line 1, column 10)")
        .unwrap();
    p.send_line("print(`still ${points()} dz0 ${t0.z > 0.0}`)")
        .unwrap();
    p.exp_string("still [\"P1\", \"Pick\"] dz0 true").unwrap();

    // Tab completes the point name inside the string: "Pi" → "Pick".
    p.send("move_lin(\"Pi").unwrap();
    p.flush().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(200));
    p.send("\t").unwrap();
    p.flush().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(200));
    p.send("\")\r").unwrap();
    p.flush().unwrap();
    p.exp_string("tcp (").unwrap();
    p.send_line("assert_near(joints(), point(\"Pick\").joints, 1e-9); print(\"at Pick\")")
        .unwrap();
    p.exp_string("at Pick").unwrap();

    // Ctrl-C during a long loop stops it; the loop's variable and the robot stay.
    p.send_line("let n = 0; loop { n += 1; }").unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    p.send_control('c').unwrap();
    p.exp_string("interrupted").unwrap();
    p.send_line("print(`n ${n > 0} pick ${point(\"Pick\").name}`)")
        .unwrap();
    p.exp_string("n true pick Pick").unwrap();

    // Ctrl-C at the prompt clears the line: the half-typed text never runs.
    p.exp_string("ur5> ").unwrap();
    p.send("this is not rhai").unwrap();
    p.flush().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(200));
    p.send_control('c').unwrap();
    // (Keys sent in the same instant as the Ctrl-C would be read with it and dropped.)
    std::thread::sleep(std::time::Duration::from_millis(500));
    p.send_line("print(\"cleared\")").unwrap();
    p.exp_string("cleared").unwrap();

    // A multi-line function definition that persists.
    p.send_line("fn lift(d) {").unwrap();
    p.send_line("  jog_lin(\"z\", d)").unwrap();
    p.send_line("}").unwrap();
    p.send_line("lift(mm(20))").unwrap();
    p.exp_string("tcp (").unwrap();
    // Control keys go to the line editor only once it shows its prompt again (in between,
    // the terminal is cooked and the kernel would take Ctrl-D as end-of-file).
    p.exp_string("ur5> ").unwrap();

    // Ctrl-D with unsaved points asks first; "n" keeps the session.
    p.send_control('d').unwrap();
    p.exp_string("not saved: P1, Pick").unwrap();
    p.send_line("n").unwrap();
    p.send_line("save_points(\"session.toml\")").unwrap();
    p.send_line("let f = tcp(); print(`final ${f.matrix()}`)")
        .unwrap();
    let (_, fin) = p.exp_regex(r"final \[\[[^\n]*\]\]").unwrap();
    p.send_line(":save prog.rhai").unwrap();
    p.exp_string("saved prog.rhai").unwrap();
    p.exp_string("ur5> ").unwrap();
    p.send_control('d').unwrap();
    p.exp_eof().unwrap();

    // The history file is in the data directory.
    let history = std::fs::read_to_string(dir.path().join("data/robosim/history")).unwrap();
    assert!(history.contains("jog_joint(1, deg(10))"), "{history}");

    // `robosim run` replays the program: its own assertions (points and joints to 1e-9)
    // pass, and the points it ends with and its final TCP are the session's.
    let out = run_program(dir.path(), "prog.rhai");
    assert!(out.status.success(), "{}{}", stdout(&out), stderr(&out));
    let out = replay_with(
        dir.path(),
        "prog.rhai",
        "save_points(\"replayed.toml\"); let f = tcp(); print(`final ${f.matrix()}`);",
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert_same_points(
        &dir.path().join("session.toml"),
        &dir.path().join("replayed.toml"),
        1e-9,
    );
    let a = numbers(&fin["final ".len()..]);
    let b = tagged(&stdout(&out), "final ");
    assert_eq!(a.len(), 16);
    assert_eq!(b.len(), 16);
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 1e-9, "final TCP {a:?} vs {b:?}");
    }
}

#[test]
fn piped_input_runs_line_by_line_and_a_bad_line_keeps_the_session() {
    let dir = tempfile::tempdir().unwrap();
    let input = format!(
        "{START}\nlet a = 2;\nfn twice(x) {{\n  x * 2\n}}\nmove_lin(P9)\nprint(twice(a))\n\
         jog_joint(\"shoulder_pan\", deg(-5))\nprint(joints()[0] == deg(-5))\n\
         fn f() {{ 1 }}\nfn f() {{ 2 }}\nprint(`f ${{f()}}`)\nlet z = 5; nope()\nprint(`z ${{z}}`)\n"
    );
    let out = piped(dir.path(), &input);
    let (o, e) = (stdout(&out), stderr(&out));
    // No prompt or banner on piped output.
    assert!(!o.contains("ur5>") && !o.contains(":help"), "{o}");
    // The bad line is on stdin line 6, column 10 of that line.
    assert!(e.contains("error in stdin line 6:"), "{e}");
    assert!(
        e.contains("  move_lin(P9)\n           ^ Variable not found: P9 (line 1, column 10)"),
        "{e}"
    );
    // Variables and functions from before the error are still there.
    assert!(o.lines().any(|l| l == "4"), "{o}");
    assert!(o.lines().any(|l| l == "true"), "{o}");
    // A later definition replaces an earlier one; a variable defined before the error of
    // the same input stays.
    assert!(o.lines().any(|l| l == "f 2"), "{o}");
    assert!(o.lines().any(|l| l == "z 5"), "{o}");
    assert!(e.contains("function not found: nope ()"), "{e}");
    assert_eq!(
        out.status.code(),
        Some(1),
        "a failed input makes the exit status 1"
    );
}

#[test]
fn jogs_move_along_and_about_the_world_base_and_tool_axes() {
    // Joint 1 of the UR5 turns about the base z axis through the origin: the TCP position
    // rotates by Rz(15°). Then the base frame turned 90° about world z: world +x is base −y (Rz(−90°)·x̂), world z is
    // base z. Tool z is the TCP's own third column.
    let dir = tempfile::tempdir().unwrap();
    let input = format!(
        "{START}\n\
         let t0 = tcp(); jog_joint(1, deg(15));\n\
         assert_near(tcp().translation, rot_z(deg(15)) * t0.translation, 1e-9); print(\"joint 1 ok\");\n\
         set_base(pose(rot_z(deg(90))))\n\
         let t0 = tcp(); jog_lin(\"x\", 0.01, \"world\"); let d = tcp().translation - t0.translation;\n\
         assert_near(d, vec3(0.0, -0.01, 0.0), 1e-9); print(\"world ok\");\n\
         let t0 = tcp(); jog_lin(\"x\", 0.01); let d = tcp().translation - t0.translation;\n\
         assert_near(d, vec3(0.01, 0.0, 0.0), 1e-9); print(\"base ok\");\n\
         let t0 = tcp(); jog_lin(\"z\", 0.01, \"tool\"); let d = tcp().translation - t0.translation;\n\
         assert_near(d, t0.rotation * vec3(0.0, 0.0, 0.01), 1e-9); print(\"tool ok\");\n\
         let t0 = tcp(); jog_rot(\"z\", deg(10), \"world\");\n\
         assert_near(tcp().rotation, rot_z(deg(10)) * t0.rotation, 1e-9);\n\
         assert_near(tcp().translation, t0.translation, 1e-9); print(\"rot world ok\");\n\
         let t0 = tcp(); jog_rot(\"x\", deg(-5), \"tool\");\n\
         assert_near(tcp().rotation, t0.rotation * rot_x(deg(-5)), 1e-9); print(\"rot tool ok\");\n\
         let q0 = joints(); jog_joint(6, deg(3)); undo();\n\
         assert_near(joints(), q0, 1e-12); print(\"undo ok\");\n\
         undo(); undo(); undo(); undo(); undo(); undo(); undo(); undo(); print(\"too many undos\");\n"
    );
    let out = piped(dir.path(), &input);
    let o = stdout(&out);
    for ok in [
        "joint 1 ok",
        "world ok",
        "base ok",
        "tool ok",
        "rot world ok",
        "rot tool ok",
        "undo ok",
    ] {
        assert!(
            o.lines().any(|l| l == ok),
            "{ok} missing:\n{o}\n{}",
            stderr(&out)
        );
    }
    // START and six jogs (the last jog_joint was undone): the eighth undo has nothing left.
    assert!(
        stderr(&out).contains("undo: no motion to undo"),
        "{}",
        stderr(&out)
    );
    assert!(!o.contains("too many undos"));
}

#[test]
fn a_piped_session_saved_with_points_files_replays_to_the_same_points() {
    let dir = tempfile::tempdir().unwrap();
    // A points file made by a first session and loaded with --points by the second, then
    // taught, re-taught and deleted points, a tool change, a CIRC and a LIN.
    let out = piped(
        dir.path(),
        &format!("{START}\nteach(\"Start\")\nsave_points(\"seed.toml\")\n"),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let input = "\
move_ptp(\"Start\")
jog_joint(1, deg(30))
set_tool(pose(0, 0, 0.05))
jog_lin(\"y\", mm(30))
teach(\"A\", #{speed: 0.2, zone: 0.005, params: #{gripper: \"open\", n: 3}})
jog_lin(\"x\", mm(-40))
teach(\"B\")
jog_lin(\"z\", mm(60))
teach(\"B\")
teach(\"C\")
delete_point(\"C\")
move_ptp(\"Start\")
move_circ(\"A\", \"B\")
speed(50)
move_lin(\"A\")
save_points(\"session.toml\")
:save prog.rhai
";
    let out = piped_with(dir.path(), &["--points", "seed.toml"], input);
    assert!(out.status.success(), "{}\n{}", stdout(&out), stderr(&out));
    assert!(stdout(&out).contains("re-taught B"), "{}", stdout(&out));
    let program = std::fs::read_to_string(dir.path().join("prog.rhai")).unwrap();
    assert!(
        program.contains("load_points(\"prog.points1.toml\");"),
        "{program}"
    );
    assert!(program.contains("delete_point(\"C\");"), "{program}");
    assert!(program.contains("move_circ(["), "{program}");
    assert!(
        program.contains(
            "teach(\"A\", #{speed: 0.2, zone: mm(5), params: #{\"gripper\": \"open\", \"n\": 3}});"
        ),
        "{program}"
    );
    let out = replay_with(dir.path(), "prog.rhai", "save_points(\"replayed.toml\");");
    assert!(out.status.success(), "{}", stderr(&out));
    assert_same_points(
        &dir.path().join("session.toml"),
        &dir.path().join("replayed.toml"),
        1e-9,
    );
    // The replayed points keep the tool they were taught with and their options.
    let text = std::fs::read_to_string(dir.path().join("replayed.toml")).unwrap();
    assert!(text.contains("xyz = [0.0, 0.0, 50.0]"), "{text}");
    assert!(text.contains("gripper = \"open\""), "{text}");
}

#[test]
fn try_move_reports_instead_of_failing_and_reteach_needs_an_existing_point() {
    let dir = tempfile::tempdir().unwrap();
    // 5 m away is beyond the UR5's reach (0.82 m): try_move returns the reason as text.
    let input = format!(
        "{START}\nlet q0 = joints(); let r = try_move(pose(5.0, 0.0, 0.0)); print(`try ${{r.contains(\"beyond the reach\")}}`);\n\
         assert_near(joints(), q0, 0.0); print(`back ${{try_move(q0) == ()}}`);\n\
         teach(\"R\"); jog_joint(2, deg(1)); reteach(\"R\"); assert_near(point(\"R\").joints, joints(), 0.0); print(\"reteach ok\");\n\
         reteach(\"nope\")\n"
    );
    let out = piped(dir.path(), &input);
    let (o, e) = (stdout(&out), stderr(&out));
    for want in ["try true", "back true", "reteach ok", "re-taught R"] {
        assert!(o.lines().any(|l| l == want), "{want} missing:\n{o}\n{e}");
    }
    assert!(e.contains("no taught point named \"nope\""), "{e}");
}

#[test]
fn help_shows_signatures_and_descriptions() {
    let dir = tempfile::tempdir().unwrap();
    let out = piped(
        dir.path(),
        "print(help(\"jog_lin\"))\n:help move_lin\n:help\n",
    );
    let o = stdout(&out);
    assert!(
        o.contains("jog_lin(axis: string, distance: number, frame: string)"),
        "{o}"
    );
    assert!(o.contains("straight TCP line"), "{o}");
    // The motion commands name their parameters (not `_: Dynamic`).
    assert!(
        o.contains("move_lin(target: joints|Pose|point|target(), opts: map) -> map"),
        "{o}"
    );
    assert!(!o.contains("_: "), "{o}");
    assert!(o.contains(":save FILE.rhai"), "{o}");
    assert!(out.status.success());
}
