//! MCAP recording: read back with the mcap crate's reader (schemas, topics, counts, times,
//! TCP = FK of the logged joints), determinism, and what survives an error, Ctrl-C and a
//! hard kill (with `robosim log recover`).

use crate::util::{repo_path, robosim, robot, stderr, stdout};
use robosim::log::RecordRate;
use robosim::script::{run_file, PrintSink, ScriptOptions};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::rc::Rc;
use std::time::{Duration, Instant};

/// A short program: three PTP moves, a LIN, a taught point and a print.
const SHORT: &str = r#"
use_robot("ur5");
move_joints([0.3, -1.9, 1.9, -1.57, -1.57, 0.0]);
print("at work");
teach("work");
move_lin_rel(pose(0.0, 0.0, 0.1), "base");
move_joints([-0.4, -1.6, 1.5, -1.4, -1.57, 0.6]);
move_ptp("work");
"#;

/// A program that runs for minutes (simulated hours).
const LONG: &str = r#"
use_robot("ur5");
for i in 0..100000 {
    move_joints([0.3, -1.9, 1.9, -1.57, -1.57, 0.0]);
    move_joints([-0.4, -1.6, 1.5, -1.4, -1.57, 0.6]);
}
"#;

fn script_in(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Writes `STEM.rhai` into `dir`, runs it recording at the default rate, and returns the
/// path of `STEM.mcap`.
fn record(dir: &Path, stem: &str, text: &str) -> PathBuf {
    let script = script_in(dir, &format!("{stem}.rhai"), text);
    let log = dir.join(format!("{stem}.mcap"));
    run_file(&script, &options(&log, RecordRate::default()), quiet()).unwrap();
    log
}

fn options(log: &Path, rate: RecordRate) -> ScriptOptions {
    ScriptOptions {
        robots_dir: repo_path("robots"),
        log: Some(log.to_path_buf()),
        log_rate: rate,
        ..Default::default()
    }
}

fn quiet() -> PrintSink {
    Rc::new(|_: &str| {})
}

/// Every message of a complete file, read with the summary-checking reader.
fn messages(path: &Path) -> Vec<(String, String, u64, Value)> {
    let bytes = std::fs::read(path).unwrap();
    assert!(
        mcap::read::Summary::read(&bytes).unwrap().is_some(),
        "{} has a summary",
        path.display()
    );
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            let schema = m.channel.schema.as_ref().unwrap().name.clone();
            let v: Value = serde_json::from_slice(&m.data).unwrap();
            (m.channel.topic.clone(), schema, m.log_time, v)
        })
        .collect()
}

fn counts(msgs: &[(String, String, u64, Value)]) -> BTreeMap<String, usize> {
    let mut c = BTreeMap::new();
    for (t, ..) in msgs {
        *c.entry(t.clone()).or_insert(0) += 1;
    }
    c
}

#[test]
fn a_recording_reads_back_with_schemas_counts_times_and_fk() {
    let dir = tempfile::tempdir().unwrap();
    let script = script_in(dir.path(), "short.rhai", SHORT);
    let log = dir.path().join("short.mcap");
    let rate = RecordRate {
        joints_every: 2,
        tf_every: 5,
        scene_every: 25,
    };
    let report = run_file(&script, &options(&log, rate), quiet()).unwrap();
    let cycles = (report.time.unwrap() / 0.004).round() as usize;
    let msgs = messages(&log);
    let schemas: BTreeMap<_, _> = msgs
        .iter()
        .map(|(t, s, ..)| (t.as_str(), s.as_str()))
        .collect();
    assert_eq!(
        schemas,
        BTreeMap::from([
            ("/joint_states", "robosim.JointState"),
            ("/log", "foxglove.Log"),
            ("/scene", "foxglove.SceneUpdate"),
            ("/scene/static", "foxglove.SceneUpdate"),
            ("/tcp", "robosim.TcpState"),
            ("/tf", "foxglove.FrameTransforms"),
        ])
    );
    let c = counts(&msgs);
    assert_eq!(c["/joint_states"], cycles / 2);
    assert_eq!(c["/tcp"], cycles / 2);
    assert_eq!(c["/tf"], cycles / 5);
    // The TCP path: one scene update per 25 cycles.
    assert_eq!(c["/scene"], cycles / 25);
    // Snapshots of what moves only with /tf or not at all: the robot's links at the first
    // scene update, again when the point is taught.
    assert_eq!(c["/scene/static"], 2);
    let snapshot = msgs.iter().rfind(|m| m.0 == "/scene/static").unwrap();
    let ids: Vec<&str> = snapshot.3["entities"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["id"].as_str().unwrap())
        .collect();
    // Nine chain frames (base, six joints, flange, tcp) span eight links, one entity each
    // in the frame it starts from; then the point.
    assert_eq!(ids.len(), 9, "{ids:?}");
    assert_eq!(ids[0], "robot/base");
    assert_eq!(ids[7], "robot/flange");
    assert_eq!(ids[8], "point/work");
    assert_eq!(
        snapshot.3["deletions"][0]["type"], 1,
        "a snapshot replaces all"
    );
    // Joint names are in the first /joint_states message only.
    let with_names = msgs
        .iter()
        .filter(|m| m.0 == "/joint_states" && m.3.get("name").is_some())
        .count();
    assert_eq!(with_names, 1);
    // Log times never go backwards and end at the controller clock.
    assert!(msgs.windows(2).all(|w| w[0].2 <= w[1].2));
    let last_joint = msgs.iter().rfind(|m| m.0 == "/joint_states").unwrap();
    assert!(last_joint.2 <= (report.time.unwrap() * 1e9).round() as u64);
    // /tcp equals FK of the /joint_states at the same time.
    let model = robot("ur5");
    let mut checked = 0;
    let joints: BTreeMap<u64, Vec<f64>> = msgs
        .iter()
        .filter(|m| m.0 == "/joint_states")
        .map(|m| {
            let q = m.3["position"].as_array().unwrap();
            (m.2, q.iter().map(|x| x.as_f64().unwrap()).collect())
        })
        .collect();
    for m in msgs.iter().filter(|m| m.0 == "/tcp") {
        let q = &joints[&m.2];
        let fk = robosim::kinematics::tcp_pose(&model, q).unwrap();
        let p = &m.3["position"];
        let t = fk.translation.vector;
        let d = (p["x"].as_f64().unwrap() - t.x)
            .abs()
            .max((p["y"].as_f64().unwrap() - t.y).abs())
            .max((p["z"].as_f64().unwrap() - t.z).abs());
        // Numbers are written to 6 decimals: each joint is off by ≤ 0.5 µrad, which moves
        // the TCP by ≤ 0.5 µm per metre of lever (the UR5 reaches < 1 m), and the logged
        // position itself by ≤ 0.5 µm: ≤ 6 × 0.5 + 0.5 = 3.5 µm. One cycle's motion is mm.
        assert!(d < 3.5e-6, "tcp at {} ns differs from FK by {d}", m.2);
        checked += 1;
    }
    assert_eq!(checked, cycles / 2);
    // The TF tree: world → base → six joints → flange → tcp, plus the taught point.
    let tf = msgs.iter().rfind(|m| m.0 == "/tf").unwrap();
    let children: Vec<&str> = tf.3["transforms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["child_frame_id"].as_str().unwrap())
        .collect();
    assert_eq!(children.len(), 11, "{children:?}");
    assert_eq!(children[0], "base");
    assert_eq!(children[8], "tcp");
    assert_eq!(children[9], "user_base");
    assert_eq!(children[10], "point/work");
    // Print output and move events are on /log.
    let logs: Vec<&str> = msgs
        .iter()
        .filter(|m| m.0 == "/log")
        .map(|m| m.3["message"].as_str().unwrap())
        .collect();
    assert!(logs.contains(&"at work"), "{logs:?}");
    assert!(logs.iter().any(|l| l.contains("started")), "{logs:?}");
    // Metadata names the script and the robot.
    let info = robosim::log::info(&log).unwrap();
    assert!(info.complete);
    assert_eq!(info.metadata["robosim"]["robot"], "ur5");
    assert!(info.metadata["robosim"]["script"].ends_with("short.rhai"));
}

/// Move events on `/log` name the command and the script line that gave it, in the text and
/// in `foxglove.Log`'s `file` and `line`; a blended move's "finished" (written while the next
/// command runs) keeps its own line.
#[test]
fn move_events_carry_the_script_line_of_their_command() {
    let dir = tempfile::tempdir().unwrap();
    // Hand-counted: move_joints on line 3, move_lin_rel (spanning two lines) on line 5,
    // move_ptp on line 7.
    let text = r#"// line 1
use_robot("ur5");
move_joints([0.3, -1.9, 1.9, -1.57, -1.57, 0.0]);
let up = pose(0.0, 0.0, 0.05);
move_lin_rel(up, "base",
             #{ zone: 0.01 });
move_ptp([-0.4, -1.6, 1.5, -1.4, -1.57, 0.6]);
"#;
    let log = record(dir.path(), "lines", text);
    let events: Vec<Value> = messages(&log)
        .into_iter()
        .filter(|m| m.0 == "/log" && m.3["name"] == "controller")
        .map(|m| m.3)
        .collect();
    let find = |what: &str| {
        events
            .iter()
            .find(|e| e["message"].as_str().unwrap().starts_with(what))
            .unwrap_or_else(|| panic!("no {what:?} in {events:?}"))
    };
    for (what, line) in [
        ("move_ptp (line 3) started: ", 3),
        ("move_ptp (line 3) finished after ", 3),
        ("move_lin (line 5) started: ", 5),
        ("move_lin (line 5) finished after ", 5),
        ("move_ptp (line 7) started: ", 7),
        ("move_ptp (line 7) finished after ", 7),
    ] {
        let e = find(what);
        assert_eq!(e["line"], line, "{e}");
        assert!(e["file"].as_str().unwrap().ends_with("lines.rhai"), "{e}");
        assert_eq!(e["level"], 2, "{e}");
    }
}

#[test]
fn the_same_program_gives_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let script = script_in(dir.path(), "short.rhai", SHORT);
    let (a, b) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"));
    run_file(&script, &options(&a, RecordRate::default()), quiet()).unwrap();
    run_file(&script, &options(&b, RecordRate::default()), quiet()).unwrap();
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

#[test]
fn a_script_error_leaves_a_complete_file_with_the_error() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("{SHORT}\nthrow \"conveyor jammed\";\n");
    let script = script_in(dir.path(), "fails.rhai", &text);
    let log = dir.path().join("fails.mcap");
    let e = run_file(&script, &options(&log, RecordRate::default()), quiet()).unwrap_err();
    assert!(e.message.contains("conveyor jammed"), "{e}");
    let msgs = messages(&log);
    let err = msgs
        .iter()
        .rfind(|m| m.0 == "/log")
        .expect("the error is logged");
    assert_eq!(err.3["level"], 4);
    assert!(err.3["message"]
        .as_str()
        .unwrap()
        .contains("conveyor jammed"));
}

#[test]
fn a_failed_move_is_logged_and_the_file_is_complete() {
    let dir = tempfile::tempdir().unwrap();
    let text = "use_robot(\"ur5\");\nmove_joints([0.3, -1.9, 1.9, -1.57, -1.57, 0.0]);\nmove_lin_rel(pose(5.0, 0.0, 0.0), \"base\");\n";
    let script = script_in(dir.path(), "unreachable.rhai", text);
    let log = dir.path().join("unreachable.mcap");
    assert!(run_file(&script, &options(&log, RecordRate::default()), quiet()).is_err());
    let msgs = messages(&log);
    let errors = msgs
        .iter()
        .filter(|m| m.0 == "/log" && m.3["level"] == 4)
        .count();
    assert!(errors >= 1);
}

#[test]
fn start_log_and_stop_log_record_part_of_a_program() {
    let dir = tempfile::tempdir().unwrap();
    let text = r#"
use_robot("ur5");
move_joints([0.3, -1.9, 1.9, -1.57, -1.57, 0.0]);
start_log("part.mcap");
move_joints([-0.4, -1.6, 1.5, -1.4, -1.57, 0.6]);
stop_log();
move_joints([0.3, -1.9, 1.9, -1.57, -1.57, 0.0]);
"#;
    let script = script_in(dir.path(), "part.rhai", text);
    let opts = ScriptOptions {
        robots_dir: repo_path("robots"),
        ..Default::default()
    };
    run_file(&script, &opts, quiet()).unwrap();
    let c = counts(&messages(&dir.path().join("part.mcap")));
    assert!(c["/joint_states"] > 10);
    // Refused: a path out of the program's directory (files::resolve).
    let bad = script_in(dir.path(), "bad.rhai", "start_log(\"../x.mcap\");");
    let e = run_file(&bad, &opts, quiet()).unwrap_err();
    assert!(
        e.message.contains("refused") && e.message.contains("`..` is not allowed"),
        "{e}"
    );
}

#[test]
fn an_unwritable_or_full_target_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let script = script_in(dir.path(), "short.rhai", SHORT);
    let s = script.to_str().unwrap();
    let o = robosim(&["run", s, "--log", "/nonexistent-dir/x.mcap"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("cannot create recording"),
        "{}",
        stderr(&o)
    );
    if Path::new("/dev/full").exists() {
        let o = robosim(&["run", s, "--log", "/dev/full"]);
        assert_eq!(o.status.code(), Some(1));
        assert!(
            stderr(&o).contains("cannot write recording"),
            "{}",
            stderr(&o)
        );
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    }
}

/// Starts `robosim run LONG --log FILE` and waits until FILE holds at least `bytes`.
fn start_long_run(dir: &Path, bytes: u64) -> (Child, PathBuf) {
    let script = script_in(dir, "long.rhai", LONG);
    let log = dir.join("long.mcap");
    let child = Command::new(env!("CARGO_BIN_EXE_robosim"))
        .args([
            "run",
            script.to_str().unwrap(),
            "--log",
            log.to_str().unwrap(),
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        let size = std::fs::metadata(&log).map(|m| m.len()).unwrap_or(0);
        if size >= bytes {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "recording grows"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    (child, log)
}

#[test]
fn after_sigkill_recover_restores_every_flushed_message() {
    let dir = tempfile::tempdir().unwrap();
    let (mut child, log) = start_long_run(dir.path(), 200_000);
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    let bytes = std::fs::read(&log).unwrap();
    assert!(
        mcap::read::Summary::read(&bytes).ok().flatten().is_none(),
        "a killed recording has no summary"
    );
    // What the completed chunks hold, read with the crate's lenient streaming reader.
    let mut flushed = 0usize;
    let mut last = 0;
    for m in mcap::io::MessageReader::new_with_options(
        std::io::Cursor::new(&bytes),
        mcap::sans_io::LinearReaderOptions::default().with_skip_end_magic(true),
    ) {
        match m {
            Ok(m) => {
                flushed += 1;
                last = m.log_time;
            }
            Err(_) => break,
        }
    }
    assert!(flushed > 1000, "{flushed} messages in completed chunks");
    let out = dir.path().join("recovered.mcap");
    let o = robosim(&[
        "log",
        "recover",
        log.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("cut short"), "{}", stdout(&o));
    let msgs = messages(&out);
    assert_eq!(msgs.len(), flushed);
    assert_eq!(msgs.last().unwrap().2, last);
    let info = robosim::log::info(&out).unwrap();
    assert!(info.complete);
    assert_eq!(info.metadata["robosim"]["robot"], "ur5");
}

#[test]
fn sigint_stops_the_run_and_leaves_a_complete_file() {
    let dir = tempfile::tempdir().unwrap();
    let (child, log) = start_long_run(dir.path(), 100_000);
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
    let msgs = messages(&log);
    let last = msgs.iter().rfind(|m| m.0 == "/log").unwrap();
    assert!(
        last.3["message"].as_str().unwrap().contains("interrupted"),
        "{}",
        last.3
    );
}

/// `robosim log info FILE | head -1` and `... export ... | head`: a reader that hangs up early
/// ends the listing quietly (exit 0, no panic), as `ls` or `cat` would.
#[test]
fn log_listings_stop_quietly_when_the_reader_hangs_up() {
    let dir = tempfile::tempdir().unwrap();
    let log = record(dir.path(), "short", SHORT);
    let l = log.to_str().unwrap();
    for args in [
        vec!["log", "info", l],
        vec!["log", "export", l, "--topic", "/joint_states", "--csv"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_robosim"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Close the read end before robosim has read the file: its first write meets a
        // broken pipe.
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn log_info_and_export_print_counts_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    let log = record(dir.path(), "short", SHORT);
    let l = log.to_str().unwrap();
    let o = robosim(&["log", "info", l]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for want in [
        "/joint_states",
        "foxglove.FrameTransforms",
        "duration",
        "complete",
    ] {
        assert!(text.contains(want), "{text}");
    }
    let csv = dir.path().join("joints.csv");
    let o = robosim(&[
        "log",
        "export",
        l,
        "--topic",
        "/joint_states",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(csv).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("time,"), "{header}");
    assert!(header.contains("position.shoulder_pan"), "{header}");
    let n = counts(&messages(&log))["/joint_states"];
    assert_eq!(csv.lines().count(), n + 1);
    let o = robosim(&["log", "export", l, "--topic", "/nope", "--csv"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("no channel with topic"),
        "{}",
        stderr(&o)
    );
}

/// A cell: a table below the TCP, a part attached to the tool, a LIN down into the table.
const CELL: &str = r#"
use_robot("ur5");
move_joints([0.0, deg(-90), deg(90), deg(-90), deg(-90), 0.0]);
let above = tcp();
add_box("table", pose(0.0, 0.0, -0.20) * above, [0.3, 0.3, 0.1]);
add_box("part", pose(0.0, 0.0, -0.07) * above, [0.04, 0.04, 0.04]);
attach("part");
let msg = "";
try { move_lin(pose(0.0, 0.0, -0.3) * above); } catch (e) { msg = e; }
assert(msg.contains("table"), msg);
move_lin(above);
set_base(pose(0.1, 0.2, 0.0));
move_joints([0.0, deg(-90), deg(90), deg(-90), deg(-90), 0.3]);
"#;

fn entity<'a>(snapshot: &'a Value, id_prefix: &str) -> &'a Value {
    snapshot["entities"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["id"].as_str().unwrap().starts_with(id_prefix))
        .unwrap_or_else(|| panic!("no entity {id_prefix}* in {snapshot}"))
}

fn xyz(v: &Value) -> [f64; 3] {
    [
        v["x"].as_f64().unwrap(),
        v["y"].as_f64().unwrap(),
        v["z"].as_f64().unwrap(),
    ]
}

#[test]
fn the_cell_attached_part_collision_marker_and_user_base_are_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let log = record(dir.path(), "cell", CELL);
    let msgs = messages(&log);
    // Where the TCP is, by FK of the joints the script moves to.
    let model = robot("ur5");
    let d = std::f64::consts::FRAC_PI_2;
    let above = robosim::kinematics::tcp_pose(&model, &[0.0, -d, d, -d, -d, 0.0]).unwrap();
    let a = above.translation.vector;
    let snapshot = &msgs.iter().rfind(|m| m.0 == "/scene/static").unwrap().3;
    // The table: a cube 0.2 m below the TCP, 0.3 × 0.3 × 0.1 m, in the world.
    let table = entity(snapshot, "object/table");
    assert_eq!(table["frame_id"], "world");
    let cube = &table["cubes"][0];
    let p = xyz(&cube["pose"]["position"]);
    for (got, want) in p.iter().zip([a.x, a.y, a.z - 0.2]) {
        assert!((got - want).abs() < 1e-6, "table at {p:?}");
    }
    assert_eq!(xyz(&cube["size"]), [0.3, 0.3, 0.1]);
    // The part moves with the tool: frame-locked to `tcp`, 70 mm below the TCP in the
    // world when it was attached, i.e. Rᵀ·(0, 0, −0.07) in the TCP frame.
    let part = entity(snapshot, "attached/part");
    assert_eq!(part["frame_id"], "tcp");
    assert_eq!(part["frame_locked"], true);
    let want = above.rotation.inverse() * robosim::math::Vec3::new(0.0, 0.0, -0.07);
    let p = xyz(&part["cubes"][0]["pose"]["position"]);
    for (got, want) in p.iter().zip([want.x, want.y, want.z]) {
        assert!((got - want).abs() < 1e-6, "part at {p:?}");
    }
    // The collision marker: red, on the table's top face (0.15 m below the TCP) within the
    // check step (5 mm), and above the table's footprint.
    let marker = entity(snapshot, "collision/");
    assert!(marker["id"].as_str().unwrap().contains("table"), "{marker}");
    let sphere = &marker["spheres"][0];
    assert_eq!(sphere["color"]["r"], 1.0);
    assert_eq!(sphere["color"]["g"], 0.0);
    let m = xyz(&sphere["pose"]["position"]);
    assert!(
        (m[2] - (a.z - 0.15)).abs() < 0.006,
        "marker at {m:?}, TCP at {a:?}"
    );
    assert!(
        (m[0] - a.x).abs() < 0.15 && (m[1] - a.y).abs() < 0.15,
        "{m:?}"
    );
    // The contact is on /log as a warning, and the failed move as an error.
    let levels: Vec<i64> = msgs
        .iter()
        .filter(|m| m.0 == "/log")
        .filter(|m| m.3["message"].as_str().unwrap().contains("table"))
        .map(|m| m.3["level"].as_i64().unwrap())
        .collect();
    assert!(levels.contains(&3) && levels.contains(&4), "{levels:?}");
    // The user base set at the end is on /tf.
    let tf = &msgs.iter().rfind(|m| m.0 == "/tf").unwrap().3;
    let ub = tf["transforms"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["child_frame_id"] == "user_base")
        .unwrap();
    assert_eq!(ub["parent_frame_id"], "world");
    assert_eq!(xyz(&ub["translation"]), [0.1, 0.2, 0.0]);
}

#[test]
fn ctrl_c_stops_robosim_check_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let script = script_in(dir.path(), "long.rhai", LONG);
    let child = Command::new(env!("CARGO_BIN_EXE_robosim"))
        .args(["check", script.to_str().unwrap()])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Long enough for the handler to be installed and the script to be running.
    std::thread::sleep(Duration::from_secs(3));
    let start = Instant::now();
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let o = child.wait_with_output().unwrap();
    assert!(start.elapsed() < Duration::from_secs(30), "no hang");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
    assert!(stdout(&o).contains("INTERRUPTED"), "{}", stdout(&o));
}

#[test]
fn the_robots_explicit_link_and_tool_shapes_are_drawn_in_their_frames() {
    let dir = tempfile::tempdir().unwrap();
    let log = record(
        dir.path(),
        "gripper",
        "use_robot(\"ur5_gripper\");\nmove_joints([0.3, -1.9, 1.9, -1.57, -1.57, 0.0]);\n",
    );
    let msgs = messages(&log);
    let snapshot = &msgs.iter().rfind(|m| m.0 == "/scene/static").unwrap().3;
    // robots/ur5_gripper.toml, by hand (mm → m): wrist_3's cylinder r 37.5, h 82.3 at
    // z 41.15 in its own frame; the gripper body r 40, h 100 at z 50 and the +x finger
    // 15 × 25 × 55 at (35, 0, 127.5) in the flange frame; the −x finger, given at
    // (−35, 0, −22.5) in the TCP frame (150 mm out along the flange's z), at
    // (−35, 0, 127.5) in the flange frame.
    let wrist = entity(snapshot, "robot/wrist_3/shape");
    assert_eq!(wrist["frame_id"], "wrist_3");
    assert_eq!(wrist["frame_locked"], true);
    let cyl = &wrist["cylinders"][0];
    let (p, s) = (xyz(&cyl["pose"]["position"]), xyz(&cyl["size"]));
    let close = |a: [f64; 3], b: [f64; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9);
    assert!(close(p, [0.0, 0.0, 0.04115]), "{p:?}");
    assert!(close(s, [0.075, 0.075, 0.0823]), "{s:?}");
    let tool: Vec<&Value> = snapshot["entities"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["id"].as_str().unwrap().starts_with("robot/flange/shape"))
        .collect();
    assert_eq!(tool.len(), 3, "{snapshot}");
    assert!(tool.iter().all(|e| e["frame_id"] == "flange"));
    let body = &tool[0]["cylinders"][0];
    assert!(close(xyz(&body["pose"]["position"]), [0.0, 0.0, 0.05]));
    assert!(close(xyz(&body["size"]), [0.08, 0.08, 0.1]));
    for (e, x) in tool[1..].iter().zip([0.035, -0.035]) {
        let cube = &e["cubes"][0];
        assert!(
            close(xyz(&cube["pose"]["position"]), [x, 0.0, 0.1275]),
            "{cube}"
        );
        assert!(close(xyz(&cube["size"]), [0.015, 0.025, 0.055]), "{cube}");
    }
    // The plain UR5 has no explicit shapes: only its skeleton (see the first test).
}
