//! Issue 13, "no input panics, hangs, escapes the sandbox or loses a file": one regression
//! test per numbered item, named after what it guards. Each feeds robosim the input the
//! issue reported (through the binary where the issue used it) and checks the outcome a
//! user would see: the error, its position, the exit status, and that nothing was lost.

use crate::util::{repo_path, robosim, run_script, stderr, stdout};
use robosim::script::{run_file, PrintSink, ScriptError, ScriptOptions};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::rc::Rc;
use std::time::{Duration, Instant};

fn opts() -> ScriptOptions {
    ScriptOptions {
        robots_dir: repo_path("robots"),
        ..Default::default()
    }
}

fn quiet() -> PrintSink {
    Rc::new(|_: &str| {})
}

fn fails(src: &str) -> ScriptError {
    run_script(src, "t.rhai", &opts())
        .1
        .expect_err("the script should fail")
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    if let Some(d) = p.parent() {
        std::fs::create_dir_all(d).unwrap();
    }
    std::fs::write(&p, text).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A short recording made by the binary.
fn recording(dir: &Path) -> PathBuf {
    let script = write(
        dir,
        "rec.rhai",
        "use_robot(\"ur5\");\nmove_joints([0.5, -1.0, 1.0, 0.0, 0.3, 0.0]);\nmove_joints([0.0, -1.5, 1.5, 0.0, 0.0, 0.0]);\nmove_joints([0.5, -1.0, 1.0, 0.0, 0.3, 0.0]);\n",
    );
    let log = dir.join("rec.mcap");
    let o = robosim(&["run", s(&script), "--log", s(&log)]);
    assert!(o.status.success(), "{}", stderr(&o));
    log
}

// ---- 1. panics: tiny speeds -----------------------------------------------------------

#[test]
fn tiny_speeds_and_endless_moves_are_errors_not_allocations() {
    for (src, want) in [
        (
            "use_robot(\"ur5\");\nptp_speed(1e-300);\nmove_joints([0.1, 0, 0, 0, 0, 0]);",
            "PTP velocity fraction 1e-300 is outside [0.001, 1]",
        ),
        (
            "use_robot(\"ur5\");\nspeed(1e-9);\nmove_joints([0.1, 0, 0, 0, 0, 0]);",
            "override 1e-9 % is outside [1, 100] %",
        ),
        (
            "use_robot(\"ur5\");\nlin_speed(1e-12);",
            "LIN speed (m/s) must be a number of at least 0.0001, got 1e-12",
        ),
        (
            "use_robot(\"ur5\");\nmove_joints([0.1, 0, 0, 0, 0, 0], #{ speed: 1e-300 });",
            "PTP speed and acceleration",
        ),
    ] {
        let e = fails(src);
        assert!(e.message.contains(want), "{src}: {e}");
        assert!(e.line.is_some(), "{e}");
    }
    // The smallest allowed speeds on the finest cycle: a move of 2·10⁸ cycles is refused by
    // the cycle cap before anything is allocated.
    let e = fails(
        "use_robot(\"ur5\");\nset_cycle(0.0001);\nlin_speed(0.0001, 0.0001);\nmove_lin(pose(0.0, 0.0, -0.05) * tcp());",
    );
    assert!(e.message.contains("at most 250000 cycles"), "{e}");
    assert_eq!(e.line, Some(4), "{e}");
}

// ---- 2. panics: import cycles and deep values ------------------------------------------

#[test]
fn self_import_is_an_import_cycle_error_and_check_survives_it() {
    let dir = tempfile::tempdir().unwrap();
    let a = write(dir.path(), "a.rhai", "import \"a\" as a;\n");
    write(dir.path(), "b.rhai", "import \"c\" as c;\n");
    write(dir.path(), "c.rhai", "import \"b\" as b;\n");
    write(dir.path(), "ok.rhai", "assert(1 + 1 == 2);\n");
    let e = run_file(&a, &opts(), quiet()).unwrap_err();
    assert!(e.message.contains("import cycle: a.rhai → a.rhai"), "{e}");
    let e = run_file(&dir.path().join("b.rhai"), &opts(), quiet()).unwrap_err();
    assert!(e.message.contains("b.rhai → c.rhai → b.rhai"), "{e}");
    // `robosim check` over the directory reports the cycles and runs the other script.
    let o = robosim(&["check", s(dir.path())]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("FAILED") && out.contains("import cycle"),
        "{out}"
    );
    assert!(out.contains("1 passed, 3 failed"), "{out}");
}

#[test]
fn values_nested_deeper_than_the_limit_are_an_error() {
    for src in [
        "let a = [];\nfor i in 0..10000 { a = [a]; }\nprint(a);",
        "let m = #{};\nfor i in 0..10000 { m = #{ inner: m }; }\nprint(m);",
        "let a = [];\nfor i in 0..10000 { a = [a]; }\nprint(a == a);",
    ] {
        let e = fails(src);
        assert!(
            e.message.contains("nested more than 64 levels deep"),
            "{src}: {e}"
        );
        assert_eq!(e.line, Some(2), "{e}");
    }
    // 60 levels are fine and print.
    let (out, r) = run_script(
        "let a = [];\nfor i in 0..60 { a = [a]; }\nprint(a);",
        "t.rhai",
        &opts(),
    );
    r.unwrap();
    assert!(out[0].starts_with("[[[[") && out[0].ends_with("]]]]"));
}

// ---- 3. panics: numbers entering the world ---------------------------------------------

#[test]
fn huge_boxes_and_infinite_mesh_vertices_are_positioned_errors() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(
        dir.path(),
        "big.scene.toml",
        "units = { length = \"m\", angle = \"deg\" }\n[[object]]\nname = \"b\"\nshape = \"box\"\nsize = [1e308, 1e308, 1e308]\n",
    );
    let e = robosim::world::load_scene(&scene).unwrap_err().to_string();
    assert!(
        e.ends_with(
            "big.scene.toml:5:8: object \"b\": box size x 1e308 m is outside [1e-6, 1000000] m"
        ),
        "{e}"
    );
    std::fs::write(
        dir.path().join("inf.stl"),
        "solid x\nfacet normal 0 0 1\nouter loop\nvertex inf 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid x\n",
    )
    .unwrap();
    let scene = write(
        dir.path(),
        "mesh.scene.toml",
        "units = { length = \"m\", angle = \"deg\" }\n[[object]]\nname = \"m\"\nshape = \"mesh\"\nfile = \"inf.stl\"\n",
    );
    let e = robosim::world::load_scene(&scene).unwrap_err().to_string();
    assert!(e.contains("mesh.scene.toml:5:8:"), "{e}");
    assert!(
        e.contains("mesh vertex 1 (inf, 0, 0) m is not finite"),
        "{e}"
    );
    // The same checks for a script's objects and a robot file's tool mesh (±1e29 mm).
    let e =
        fails("use_robot(\"ur5\");\nadd_box(\"b\", pose(0.0, 0.0, 0.0), [1e308, 1e308, 1e308]);");
    assert!(e.message.contains("box size x 1e308 m is outside"), "{e}");
    assert_eq!(e.line, Some(2));
    let e = fails("use_robot(\"ur5\");\nadd_sphere(\"s\", pose(2e6, 0.0, 0.0), 0.1);");
    assert!(e.message.contains("object position x 2000000 m"), "{e}");
    std::fs::write(
        dir.path().join("far.stl"),
        "solid x\nfacet normal 0 0 1\nouter loop\nvertex -1e29 0 0\nvertex 1e29 0 0\nvertex 0 1e29 0\nendloop\nendfacet\nendsolid x\n",
    )
    .unwrap();
    let robot = std::fs::read_to_string(repo_path("robots/planar_2r.toml")).unwrap()
        + "\n[[tool.shape]]\nshape = \"mesh\"\nfile = \"far.stl\"\nunit = \"mm\"\n";
    let path = write(dir.path(), "r.toml", &robot);
    let e = robosim::model::load_robot(&path).unwrap_err().to_string();
    assert!(
        e.contains("r.toml:") && e.contains("not finite or not within ±1000000 m"),
        "{e}"
    );
}

// ---- 4. panics: MCAP lengths ------------------------------------------------------------

#[test]
fn mcap_record_lengths_beyond_the_file_are_reported_not_crashes() {
    let dir = tempfile::tempdir().unwrap();
    let log = recording(dir.path());
    let bytes = std::fs::read(&log).unwrap();
    // The first record after the header record (magic 8 bytes, opcode 1, length, body).
    let header_len = u64::from_le_bytes(bytes[9..17].try_into().unwrap()) as usize;
    let first = 8 + 9 + header_len;
    for v in [u64::MAX, 1 << 63, 1 << 40] {
        let mut b = bytes.clone();
        b[first + 1..first + 9].copy_from_slice(&v.to_le_bytes());
        let bad = dir.path().join(format!("len{v}.mcap"));
        std::fs::write(&bad, &b).unwrap();
        let out = dir.path().join("out.mcap");
        for args in [
            vec!["log", "info", s(&bad)],
            vec!["log", "recover", s(&bad), s(&out)],
            vec![
                "log",
                "export",
                s(&bad),
                "--topic",
                "/tcp",
                "--csv",
                s(&out),
            ],
        ] {
            let o = robosim(&args);
            let err = stderr(&o);
            assert!(
                !err.contains("panicked") && !err.contains("memory allocation"),
                "{args:?}: {err}"
            );
            // Nothing after the bad length can be read: the file is reported as damaged
            // (exit 1), or the topic is not in what could be read (exit 2).
            assert!(
                matches!(o.status.code(), Some(1) | Some(2)),
                "{args:?}: {err}"
            );
            let all = stdout(&o) + err.as_str();
            assert!(
                all.contains(&format!("a record length of {v} bytes"))
                    || all.contains("no channel"),
                "{args:?}: {all}"
            );
        }
    }
}

// ---- 5. panics: closed pipes ------------------------------------------------------------

#[test]
fn a_closed_pipe_ends_fk_ik_jacobian_and_check_quietly() {
    for args in [
        vec!["fk", "ur5", "--joints", "0,-90,0,-90,0,0", "--deg"],
        vec![
            "fk",
            "ur5",
            "--joints",
            "0,-90,0,-90,0,0",
            "--deg",
            "--json",
        ],
        vec![
            "ik",
            "ur5",
            "--pose-json",
            "[[1,0,0,0.3],[0,-1,0,0.2],[0,0,-1,0.3],[0,0,0,1]]",
            "--all",
        ],
        vec!["jacobian", "ur5", "--joints", "0,-90,90,-90,-90,0", "--deg"],
        vec!["check", "scripts/ex_quaternion.rhai", "scripts/ex_ypr.rhai"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_robosim"))
            .args(&args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Read 10 bytes (`| head -c 10`), then hang up.
        let mut head = [0u8; 10];
        let mut pipe = child.stdout.take().unwrap();
        let _ = pipe.read(&mut head);
        drop(pipe);
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert!(
            !err.contains("panicked") && !err.contains("Broken pipe"),
            "{args:?}: {err}"
        );
        assert!(o.status.success(), "{args:?}: {err}");
    }
}

// ---- 6. hangs: long waits, Ctrl-C, wall clock -------------------------------------------

#[test]
fn long_waits_pass_the_sim_time_limit_and_the_wall_clock_is_gone() {
    for (src, want) in [
        (
            "use_robot(\"ur5\");\nwait(1e300);",
            "1e300 s more would pass the program's simulated-time limit of 3600 s",
        ),
        (
            "use_robot(\"ur5\");\nwait(9223372036854775807);",
            "9.223372036854776e18 s more would pass",
        ),
        (
            "use_robot(\"ur5\");\nset_sim_time_limit(5);\nwait(4.0);\nwait(2.0);",
            "limit of 5 s",
        ),
        (
            "use_robot(\"ur5\");\nset_sim_time_limit(1e9);",
            "not raise it above 3600 s",
        ),
        // A signal wait whose timeout lies past the limit: refused before the clock runs.
        (
            "use_robot(\"ur5\");\ndeclare_signal(\"go\", \"di\");\nwait_in(\"go\", true, #{ timeout: 1e9 });",
            "wait_in: a timeout of 1e9 s would pass the program's simulated-time limit of 3600 s",
        ),
        (
            "use_robot(\"ur5\");\nwait_until(|| false, #{ timeout: 1e300 });",
            "wait_until: a timeout of 1e300 s would pass",
        ),
        // A task that waits for ever on the cell's clock while another runs: stops at the limit.
        (
            "use_robot(\"ur5\");\nset_sim_time_limit(50);\ndeclare_signal(\"go\", \"di\");\nwait_in(\"go\", true, #{ timeout: 60 });",
            "limit of 50 s",
        ),
        // One task waits for a signal nobody sets while another waits in a loop: no deadlock,
        // and the cell's clock stops at the limit.
        (
            "add_robot(\"left\", \"ur5\", #{ base: pose(0, -0.6, 0) });\nadd_robot(\"right\", \"ur5\", #{ base: pose(0, 0.6, 0) });\nset_sim_time_limit(5);\ndeclare_signal(\"go\", \"di\");\ntask(\"left\", || { wait_in(\"go\", true); });\ntask(\"right\", || { loop { wait(1.0); } });\nrun_tasks();",
            "at t = 5.000 s: the cell's clock reached the program's simulated-time limit of 5 s",
        ),
        ("sleep(1);", "sleep() is not available"),
        ("sleep(0.5);", "sleep() is not available"),
        ("let t = timestamp();", "timestamp() is not available"),
    ] {
        let e = fails(src);
        assert!(e.message.contains(want), "{src}: {e}");
        assert!(e.line.is_some(), "{e}");
    }
    let (out, r) = run_script("print(sim_time_limit());", "t.rhai", &opts());
    r.unwrap();
    assert_eq!(out, ["3600.0"]);
    // The limit is the CLI's --max-sim-time.
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "w.rhai", "use_robot(\"ur5\");\nwait(20.0);\n");
    let o = robosim(&["run", s(&p), "--max-sim-time", "10"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("limit of 10 s"), "{}", stderr(&o));
    let o = robosim(&["run", s(&p), "--max-sim-time", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn ctrl_c_stops_a_long_wait_inside_the_call() {
    // A day of waiting while recording: millions of recorded cycles in one native call.
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "w.rhai",
        "use_robot(\"ur5\");\nwait(86000.0);\n",
    );
    let log = dir.path().join("w.mcap");
    let child = Command::new(env!("CARGO_BIN_EXE_robosim"))
        .args(["run", s(&p), "--max-sim-time", "90000", "--log", s(&log)])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while std::fs::metadata(&log).map(|m| m.len()).unwrap_or(0) < 50_000 {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the wait records"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let sent = Instant::now();
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let o = child.wait_with_output().unwrap();
    let waited = sent.elapsed();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    // Stopped by the wait or by the cell's clock under it, at the wait's line.
    assert!(stderr(&o).contains(": interrupted"), "{}", stderr(&o));
    assert!(stderr(&o).contains("w.rhai:2:1"), "{}", stderr(&o));
    // Stopped at once (the wait itself would have taken minutes), and the file is complete.
    assert!(waited < Duration::from_secs(30), "{waited:?}");
    let info = robosim::log::info(&log).unwrap();
    assert!(info.complete, "{info:?}");
}

// ---- 7. hangs: meshes that are not files or are too large --------------------------------

#[cfg(unix)]
#[test]
fn fifo_device_and_oversized_meshes_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = |file: &str| {
        format!("units = {{ length = \"m\", angle = \"deg\" }}\n[[object]]\nname = \"m\"\nshape = \"mesh\"\nfile = \"{file}\"\n")
    };
    let made = Command::new("mkfifo")
        .arg(dir.path().join("fifo.stl"))
        .status()
        .unwrap();
    assert!(made.success());
    std::os::unix::fs::symlink("/dev/zero", dir.path().join("zero.stl")).unwrap();
    let mut huge = vec![0u8; 80];
    huge.extend_from_slice(&2_000_000_000u32.to_le_bytes());
    std::fs::write(dir.path().join("huge.stl"), &huge).unwrap();
    for (file, want) in [
        ("fifo.stl", "is not a regular file"),
        ("zero.stl", "leads outside"),
        ("/dev/zero", "absolute paths are not allowed"),
        ("huge.stl", "more than the limit of 1000000"),
    ] {
        let p = write(dir.path(), "s.scene.toml", &scene(file));
        let start = Instant::now();
        let e = robosim::world::load_scene(&p).unwrap_err().to_string();
        assert!(
            e.contains("s.scene.toml:5:8:") && e.contains(want),
            "{file}: {e}"
        );
        assert!(start.elapsed() < Duration::from_secs(5), "{file}");
    }
}

// ---- 8. hangs: joints, points and objects -----------------------------------------------

#[test]
fn joints_points_and_objects_are_capped() {
    let mut robot =
        String::from("[robot]\nname = \"long\"\nunits = { length = \"m\", angle = \"deg\" }\n");
    for i in 0..1000 {
        robot.push_str(&format!(
            "[[joint]]\nname = \"j{i}\"\nmotion = \"Rz\"\ntr = [0.01, 0, 0]\nlimits = [-90, 90]\nmax_velocity = 90\nmax_acceleration = 90\n"
        ));
    }
    let e = robosim::model::parse_robot(&robot, "long.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("has 1000 joints; a robot may have at most 64"),
        "{e}"
    );
    assert!(e.starts_with("long.toml:"), "{e}");
    let e = fails("use_robot(\"planar_2r\");\nfor i in 0..10001 { teach(\"P\" + i); }");
    assert!(e.message.contains("at most 10000 taught points"), "{e}");
    let e = fails(
        "use_robot(\"planar_2r\");\nfor i in 0..10001 { add_sphere(\"s\" + i, pose(5.0 + i, 0.0, 0.0), 0.1); }",
    );
    assert!(e.message.contains("at most 10000 objects"), "{e}");
    // With the name index, deleting and re-teaching keeps every lookup right.
    let (out, r) = run_script(
        "use_robot(\"planar_2r\");\nfor i in 0..500 { teach(\"P\" + i); }\nfor i in 0..250 { delete_point(\"P\" + (2 * i)); }\nteach(\"P3\");\nlet n = points();\nprint(n.len());\nprint(n[0]);\nprint(n[249]);\nprint(point(\"P499\").name);",
        "t.rhai",
        &opts(),
    );
    r.unwrap();
    assert_eq!(out, ["250", "P1", "P499", "P499"]);
}

// ---- 9. --max-operations 0 ---------------------------------------------------------------

#[test]
fn an_operation_limit_of_zero_is_rejected() {
    let o = robosim(&["run", "scripts/ex_ypr.rhai", "--max-operations", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--max-operations"), "{}", stderr(&o));
    let o = ScriptOptions {
        max_operations: 0,
        ..opts()
    };
    let e = run_script("print(1);", "t.rhai", &o).1.unwrap_err();
    assert!(e.message.contains("at least 1"), "{e}");
}

// ---- 10. wrong answers: IK far from the workspace ---------------------------------------

#[test]
fn ik_answers_satisfy_forward_kinematics_even_far_from_the_workspace() {
    use robosim::kinematics::ik::{AnalyticIk, Expand, IK_POSITION_TOLERANCE};
    use robosim::kinematics::tcp_pose;
    for name in ["ur5", "denso_vp6242", "puma560", "planar_2r", "planar_3r"] {
        let model = crate::util::robot(name);
        let solver = AnalyticIk::new(&model).unwrap();
        let mut out = Vec::new();
        let home = tcp_pose(&model, &model.default_configuration()).unwrap();
        for far in [1e155, 1e300, 1e10, 1e6, 50.0, 3.0, 1.0, 0.5, 0.2] {
            for dir in [
                robosim::math::Vec3::x(),
                robosim::math::Vec3::new(0.3, -0.5, 0.8).normalize(),
            ] {
                let mut target = home;
                target.translation.vector = home.translation.vector + dir * far;
                if name.starts_with("planar") {
                    target.translation.vector.z = home.translation.vector.z;
                }
                match solver.solve(&model, &target, Expand::OnePerBranch, &mut out) {
                    Err(e) => {
                        // Unreachable: a message with a finite distance.
                        let m = e.to_string();
                        assert!(
                            !m.contains("inf") && !m.contains("NaN"),
                            "{name} {far}: {m}"
                        );
                    }
                    Ok(()) => {
                        for sol in &out {
                            // Forward kinematics, not the solver, decides.
                            let got = tcp_pose(&model, &sol.joints).unwrap();
                            let d = (got.translation.vector - target.translation.vector).norm();
                            assert!(
                                d <= IK_POSITION_TOLERANCE,
                                "{name} at {far} m: FK misses by {d} m: {sol:?}"
                            );
                        }
                    }
                }
            }
        }
        let e = solver
            .solve(
                &model,
                &robosim::math::translation(f64::NAN, 0.0, 0.0),
                Expand::OnePerBranch,
                &mut out,
            )
            .unwrap_err();
        assert!(e.to_string().contains("not finite"), "{e}");
    }
    // Through the command line as the issue did.
    let o = robosim(&[
        "ik",
        "ur5",
        "--pose-json",
        "[[1,0,0,1e155],[0,1,0,0],[0,0,1,0],[0,0,0,1]]",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    assert!(
        stderr(&o).contains("target is 1.0e158 mm beyond the reach of ur5"),
        "{}",
        stderr(&o)
    );
}

// ---- 11. sandbox: symbolic links ---------------------------------------------------------

#[cfg(unix)]
#[test]
fn script_files_cannot_escape_the_program_directory_through_links() {
    use std::os::unix::fs::symlink;
    let dir = tempfile::tempdir().unwrap();
    let prog = dir.path().join("prog");
    std::fs::create_dir_all(&prog).unwrap();
    let secret = write(dir.path(), "secret.toml", "SECRET CONTENT\n");
    symlink(&secret, prog.join("out.toml")).unwrap();
    symlink(dir.path().join("nothing.mcap"), prog.join("dangling.mcap")).unwrap();
    symlink(&secret, prog.join("cell.svg")).unwrap();
    let points = std::fs::read_to_string(repo_path("scripts/pick_place.points.toml")).unwrap();
    let outside_points = write(dir.path(), "outside.points.toml", &points);
    symlink(&outside_points, prog.join("in.points.toml")).unwrap();
    let cases = [
        ("save_points(\"out.toml\");", "symbolic link"),
        ("start_log(\"dangling.mcap\");", "symbolic link"),
        ("load_points(\"in.points.toml\");", "outside"),
        ("draw(\"cell.svg\");", "symbolic link"),
        ("save_points(\"../x.toml\");", "`..` is not allowed"),
        (
            "save_points(\"/tmp/x.toml\");",
            "absolute paths are not allowed",
        ),
        (
            "load_scene(\"/etc/passwd.toml\");",
            "absolute paths are not allowed",
        ),
    ];
    for (call, want) in cases {
        let p = write(
            &prog,
            "p.rhai",
            &format!("use_robot(\"ur5\");\nteach(\"P\");\n{call}\n"),
        );
        let e = run_file(&p, &opts(), quiet()).unwrap_err();
        assert!(
            e.message.contains("refused") && e.message.contains(want),
            "{call}: {e}"
        );
        assert_eq!(e.line, Some(3), "{call}: {e}");
    }
    assert_eq!(
        std::fs::read_to_string(&secret).unwrap(),
        "SECRET CONTENT\n"
    );
    assert!(!dir.path().join("nothing.mcap").exists());
    // A scene's mesh path cannot reach the secret either, and its bytes never show.
    symlink(&secret, prog.join("m.stl")).unwrap();
    for file in ["../secret.toml", "m.stl", "/etc/passwd"] {
        let sc = write(
            &prog,
            "c.scene.toml",
            &format!("units = {{ length = \"m\", angle = \"deg\" }}\n[[object]]\nname = \"m\"\nshape = \"mesh\"\nfile = \"{file}\"\n"),
        );
        let e = robosim::world::load_scene(&sc).unwrap_err().to_string();
        assert!(
            e.contains("refused") && !e.contains("SECRET") && !e.contains("bytes"),
            "{file}: {e}"
        );
    }
    // A link inside the directory to a file inside it is fine.
    std::fs::copy(
        repo_path("tests/fixtures/unit_cube.stl"),
        prog.join("cube.stl"),
    )
    .unwrap();
    symlink(prog.join("cube.stl"), prog.join("alias.stl")).unwrap();
    let sc = write(
        &prog,
        "c.scene.toml",
        "units = { length = \"m\", angle = \"deg\" }\n[[object]]\nname = \"m\"\nshape = \"mesh\"\nfile = \"alias.stl\"\n",
    );
    robosim::world::load_scene(&sc).unwrap();
}

// ---- 12. limits on every path -------------------------------------------------------------

#[test]
fn map_size_recorded_cycles_and_output_are_capped() {
    for src in [
        "let m = #{};\nfor i in 0..250000 { m[\"k\" + i] = i; }",
        "let m = #{ inner: #{} };\nfor i in 0..250000 { m.inner[\"k\" + i] = i; }",
    ] {
        let e = fails(src);
        assert!(
            e.message
                .contains("an object map with more than 10000 entries"),
            "{src}: {e}"
        );
    }
    let e = fails(
        "use_robot(\"ur5\");\nrecord(true);\nfor i in 0..1000 { move_joints([1.0, -1, 1, 0, 0, 0]); move_joints([-1.0, -1, 1, 0, 0, 0]); }",
    );
    assert!(
        e.message
            .contains("record(true) keeps at most 100000 cycles"),
        "{e}"
    );
    // 1 MiB printed in a loop: the run stops at 16 MiB of output.
    let printed = Rc::new(std::cell::Cell::new(0usize));
    let p = printed.clone();
    let sink: PrintSink = Rc::new(move |s: &str| p.set(p.get() + s.len() + 1));
    let e = robosim::script::run_source(
        "let s = \"x\";\nfor i in 0..19 { s += s; }\nloop { print(s); }",
        "t.rhai",
        &opts(),
        sink,
    )
    .unwrap_err();
    assert!(e.message.contains("more than 16 MiB of output"), "{e}");
    assert!(printed.get() <= 16 << 20, "{}", printed.get());
}

// ---- 13. data loss: an output that is the input ---------------------------------------------

#[cfg(unix)]
#[test]
fn an_output_that_is_the_input_is_refused_also_through_links() {
    let dir = tempfile::tempdir().unwrap();
    let log = recording(dir.path());
    let before = std::fs::read(&log).unwrap();
    let link = dir.path().join("link.mcap");
    std::os::unix::fs::symlink(&log, &link).unwrap();
    let hard = dir.path().join("hard.mcap");
    std::fs::hard_link(&log, &hard).unwrap();
    for out in [&log, &link, &hard] {
        for args in [
            vec!["log", "recover", s(&log), s(out)],
            vec!["log", "export", s(&log), "--topic", "/tcp", "--csv", s(out)],
        ] {
            let o = robosim(&args);
            assert_eq!(o.status.code(), Some(2), "{args:?}");
            assert!(
                stderr(&o).contains("is the input"),
                "{args:?}: {}",
                stderr(&o)
            );
        }
    }
    assert_eq!(std::fs::read(&log).unwrap(), before);
    let script = dir.path().join("rec.rhai");
    let text = std::fs::read(&script).unwrap();
    let o = robosim(&["run", s(&script), "--log", s(&script)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("is the input"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&script).unwrap(), text);
    // A good output is written whole (through a temporary file renamed into place).
    let out = dir.path().join("ok.mcap");
    let o = robosim(&["log", "recover", s(&log), s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(robosim::log::info(&out).unwrap().complete);
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!names.iter().any(|n| n.ends_with(".tmp")), "{names:?}");
}

// ---- 14. data loss: two writers ------------------------------------------------------------

#[test]
fn two_runs_recording_to_one_file_do_not_corrupt_it() {
    let dir = tempfile::tempdir().unwrap();
    let long = write(
        dir.path(),
        "long.rhai",
        "use_robot(\"ur5\");\nfor i in 0..200 { move_joints([0.3, -1.9, 1.9, -1.57, -1.57, 0.0]); move_joints([-0.4, -1.6, 1.5, -1.4, -1.57, 0.6]); }\n",
    );
    let short = write(
        dir.path(),
        "short.rhai",
        "use_robot(\"ur5\");\nwait(0.1);\n",
    );
    let log = dir.path().join("same.mcap");
    let first = Command::new(env!("CARGO_BIN_EXE_robosim"))
        .args(["run", s(&long), "--log", s(&log)])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while std::fs::metadata(&log).map(|m| m.len()).unwrap_or(0) == 0 {
        assert!(start.elapsed() < Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(10));
    }
    let o = robosim(&["run", s(&short), "--log", s(&log)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("locked"), "{}", stderr(&o));
    let o = first.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let info = robosim::log::info(&log).unwrap();
    assert!(info.complete && !info.damage.data_skipped(), "{info:?}");
}

// ---- 15. data loss: damage and "not an MCAP file" ------------------------------------------

#[test]
fn damaged_recordings_say_what_was_lost_and_exit_non_zero() {
    let dir = tempfile::tempdir().unwrap();
    let log = recording(dir.path());
    let total = robosim::log::info(&log).unwrap().messages;
    let mut b = std::fs::read(&log).unwrap();
    let mid = b.len() / 3;
    for x in &mut b[mid..mid + 16] {
        *x ^= 0xA5;
    }
    let bad = dir.path().join("flipped.mcap");
    std::fs::write(&bad, &b).unwrap();
    let out = dir.path().join("out.mcap");
    let o = robosim(&["log", "recover", s(&bad), s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    let text = stdout(&o);
    let read = robosim::log::info(&out).unwrap().messages;
    assert!(read < total, "{read} of {total}");
    assert!(text.contains(&format!("{read} of {total}")), "{text}");
    assert!(!text.contains("the input was complete"), "{text}");
    assert!(
        stderr(&o).contains("damaged record skipped at byte"),
        "{}",
        stderr(&o)
    );
    let o = robosim(&[
        "log",
        "export",
        s(&bad),
        "--topic",
        "/joint_states",
        "--csv",
        s(&dir.path().join("j.csv")),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let o = robosim(&["log", "info", s(&bad)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout(&o).contains("damaged"), "{}", stdout(&o));
    let empty = write(dir.path(), "empty.mcap", "");
    for f in [empty.as_path(), Path::new("/etc/passwd")] {
        let o = robosim(&["log", "info", s(f)]);
        assert_eq!(o.status.code(), Some(2));
        assert!(stderr(&o).contains("not an MCAP file"), "{}", stderr(&o));
    }
}

// ---- 16. data loss: a full disk -------------------------------------------------------------

#[test]
fn a_full_disk_names_the_cause_and_the_file() {
    if !Path::new("/dev/full").exists() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "p.rhai",
        "use_robot(\"ur5\");\nmove_joints([0.5, -1.0, 1.0, 0.0, 0.3, 0.0]);\n",
    );
    let o = robosim(&["run", s(&p), "--log", "/dev/full"]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("/dev/full") && e.contains("No space left on device"),
        "{e}"
    );
}

// ---- 17. accepted silently ------------------------------------------------------------------

#[test]
fn silently_accepted_input_is_a_positioned_error() {
    let robot = std::fs::read_to_string(repo_path("robots/planar_2r.toml")).unwrap();
    let bad = robot.replacen("tr = [1.0, 0, 0]", "tr = [1.0, 0, 0, 5]", 1);
    assert_ne!(bad, robot);
    let e = robosim::model::parse_robot(&bad, "r.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("expected 3 numbers, got 4"), "{e}");
    assert!(
        e.starts_with("r.toml:") && e.matches(':').count() >= 3,
        "{e}"
    );
    let e = robosim::world::parse_scene(
        "units = { length = \"m\", angle = \"deg\" }\n[[object]]\nname = \"s\"\nshape = \"sphere\"\nradius = 0.1\nsize = [1, 2, 3]\n",
        "s.toml",
        None,
    )
    .unwrap_err()
    .to_string();
    assert_eq!(
        e,
        "s.toml:6:8: object \"s\": key `size` does not belong to a sphere (it takes radius)"
    );
    let points = std::fs::read_to_string(repo_path("scripts/pick_place.points.toml")).unwrap();
    let model = crate::util::robot("ur5");
    for (from, to, want) in [
        ("xyz = [-486.9,", "xyz = [nan,", "expected finite numbers"),
        (
            "config = \"front up flip\"",
            "config = \"front up sideways\"",
            "unknown configuration word \"sideways\"",
        ),
        (
            "config = \"front up flip\"",
            "config = \"back down noflip\"",
            "is not the configuration of its joints",
        ),
    ] {
        let text = points.replacen(from, to, 1);
        assert_ne!(text, points, "{from}");
        let mut c = robosim::controller::Controller::new(model.clone());
        let e = c.load_points_text(&text, "p.toml").unwrap_err().to_string();
        assert!(e.contains(want) && e.starts_with("p.toml:"), "{to}: {e}");
    }
    let o = robosim(&[
        "run",
        "scripts/ex_ypr.rhai",
        "--log",
        "/tmp/never.mcap",
        "--log-every",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--log-every"), "{}", stderr(&o));
    let o = robosim(&[
        "ik",
        "planar_2r",
        "--pose-json",
        "[[1,0,0,1e100],[0,1,0,0],[0,0,1,0],[0,0,0,1]]",
    ]);
    assert!(
        stderr(&o).contains("1.0e103 mm beyond the reach"),
        "{}",
        stderr(&o)
    );
}
