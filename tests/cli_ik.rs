//! `robosim ik` and `robosim jacobian` against the independent reference data: solution sets,
//! Jacobians, unreachable targets, `--near` ordering and input errors.

use crate::util::{fixture, num, nums, robosim, stderr, stdout};
use robosim::math::wrap_angle;
use serde_json::Value;

/// Runs the binary, expects success and parses its JSON output.
#[track_caller]
fn json_of(args: &[&str]) -> Value {
    let o = robosim(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    serde_json::from_str(&stdout(&o)).unwrap_or_else(|e| panic!("{args:?}: {e}"))
}

fn solutions(v: &Value) -> Vec<Vec<f64>> {
    v["solutions"]
        .as_array()
        .expect("a solutions list")
        .iter()
        .map(|s| nums(&s["joints"]))
        .collect()
}

fn same_mod_2pi(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| wrap_angle(x - y).abs() < tol)
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

#[test]
fn ik_ur5_json_returns_the_reference_solution_sets() {
    for case in fixture()["ur5_ik"]["cases"].as_array().unwrap() {
        let id = case["id"].as_str().unwrap();
        let target = case["T"].to_string();
        let v = json_of(&["ik", "ur5", "--pose-json", &target, "--json"]);
        let got = solutions(&v);
        let expected: Vec<Vec<f64>> = case["solutions"]
            .as_array()
            .unwrap()
            .iter()
            .map(nums)
            .collect();
        assert_eq!(got.len(), expected.len(), "{id}: {got:?}");
        for e in &expected {
            assert!(
                got.iter().any(|g| same_mod_2pi(g, e, 1e-6)),
                "{id}: reference solution {e:?} missing from {got:?}"
            );
        }
        for s in v["solutions"].as_array().unwrap() {
            assert_eq!(s["within_limits"], Value::Bool(true), "{id}: {s}");
            let label = s["config"].as_str().unwrap();
            assert_eq!(label.split(' ').count(), 3, "{id}: {label:?}");
            assert!(s["kuka_status"].as_u64().unwrap() < 8, "{id}: {s}");
            assert_eq!(s["abb_conf"].as_array().unwrap().len(), 4, "{id}: {s}");
        }
    }
}

#[test]
fn ik_all_lists_every_turn_inside_the_limits() {
    // UR5 joints range over ±360°: every joint has two 2π-equivalents inside the limits.
    let case = &fixture()["ur5_ik"]["cases"][0];
    let target = case["T"].to_string();
    let branches = solutions(&json_of(&["ik", "ur5", "--pose-json", &target, "--json"]));
    let all = solutions(&json_of(&[
        "ik",
        "ur5",
        "--pose-json",
        &target,
        "--all",
        "--json",
    ]));
    assert_eq!(all.len(), branches.len() * 64);
    for b in &branches {
        assert_eq!(
            all.iter().filter(|a| same_mod_2pi(a, b, 1e-9)).count(),
            64,
            "{b:?}"
        );
    }
}

#[test]
fn ik_near_puts_the_closest_solution_first() {
    let case = &fixture()["ur5_ik"]["cases"][3];
    let target = case["T"].to_string();
    let reference: Vec<f64> = nums(&case["solutions"][2])
        .iter()
        .map(|q| q + 0.05)
        .collect();
    let near = reference
        .iter()
        .map(|q| q.to_string())
        .collect::<Vec<_>>()
        .join(",");
    for extra in [None, Some("--all")] {
        let mut args = vec![
            "ik",
            "ur5",
            "--pose-json",
            &target,
            "--near",
            &near,
            "--json",
        ];
        args.extend(extra);
        let got = solutions(&json_of(&args));
        let d: Vec<f64> = got.iter().map(|q| distance(q, &reference)).collect();
        assert!(d.windows(2).all(|w| w[0] <= w[1]), "{extra:?}: {d:?}");
        assert!(
            same_mod_2pi(&got[0], &nums(&case["solutions"][2]), 1e-6),
            "{extra:?}: {:?}",
            got[0]
        );
        // With --all the first is the exact reference branch, not merely a 2π-equivalent.
        assert!(d[0] < 6.0 * 0.05 * 0.05 + 1e-9, "{extra:?}: {}", d[0]);
    }
}

#[test]
fn ik_near_deg_converts_only_the_near_values() {
    let case = &fixture()["ur5_ik"]["cases"][3];
    let target = case["T"].to_string();
    let want = nums(&case["solutions"][5]);
    let near_deg = want
        .iter()
        .map(|q| q.to_degrees().to_string())
        .collect::<Vec<_>>()
        .join(",");
    let v = json_of(&[
        "ik",
        "ur5",
        "--pose-json",
        &target,
        "--near",
        &near_deg,
        "--deg",
        "--json",
    ]);
    assert!(same_mod_2pi(&solutions(&v)[0], &want, 1e-6));
}

#[test]
fn ik_unreachable_2r_exits_1_and_says_how_far() {
    for case in fixture()["planar"]["planar2R_cases"].as_array().unwrap() {
        if case["reachable"].as_bool().unwrap() {
            continue;
        }
        let id = case["id"].as_str().unwrap();
        let xy = nums(&case["target_xy"]);
        let target = format!("[[1,0,0,{}],[0,1,0,{}],[0,0,1,0],[0,0,0,1]]", xy[0], xy[1]);
        let o = robosim(&["ik", "planar_2r", "--pose-json", &target]);
        assert_eq!(o.status.code(), Some(1), "{id}");
        let e = stderr(&o);
        let mm = format!("{:.1} mm", num(&case["closest_distance"]) * 1e3);
        assert!(e.contains(&mm) && e.contains("planar_2r"), "{id}: {e}");
        assert!(stdout(&o).is_empty(), "{id}");
    }
}

#[test]
fn ik_unreachable_message_reads_as_documented() {
    let target = "[[1,0,0,1.8124],[0,1,0,0],[0,0,1,0],[0,0,0,1]]";
    let o = robosim(&["ik", "planar_2r", "--pose-json", target]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o).trim(),
        "error: target is 112.4 mm beyond the reach of planar_2r (max 1700.0 mm)"
    );
}

#[test]
fn ik_bad_matrix_or_json_is_a_usage_error() {
    let cases = [
        (
            "[[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]",
            "matrix is not a rotation",
        ),
        (
            "[[1,0,0,0],[0,-1,0,0],[0,0,1,0],[0,0,0,1]]",
            "determinant is negative",
        ),
        ("[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0.5,1]]", "bottom row"),
        ("[[1,0,0,0],[0,1,0,0],[0,0,1,0]]", "has 3 rows"),
        ("[[1,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]", "row 1 has 3"),
        ("[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]", "not valid JSON"),
    ];
    for (matrix, expected) in cases {
        let o = robosim(&["ik", "ur5", "--pose-json", matrix]);
        assert_eq!(o.status.code(), Some(2), "{matrix}");
        let e = stderr(&o);
        assert!(
            e.contains("--pose-json") && e.contains(expected),
            "{matrix}: {e}"
        );
    }
}

#[test]
fn ik_text_table_is_in_degrees_with_labels_and_limits() {
    // Planar 2R (l = 1.0, 0.7) at (0.7, 1): elbow up q = (90°, −90°), elbow down
    // q = (2·atan2(1, 0.7) − 90°, 90°) = (20.0160°, 90°).
    let target = "[[1,0,0,0.7],[0,1,0,1],[0,0,1,0],[0,0,0,1]]";
    let o = robosim(&["ik", "planar_2r", "--pose-json", target]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    assert!(s.contains("2 solutions") && s.contains("limits"), "{s}");
    let row = |label: &str| -> Vec<String> {
        s.lines()
            .map(|l| l.split_whitespace().map(str::to_string).collect::<Vec<_>>())
            .find(|cells| cells.get(1).map(String::as_str) == Some(label))
            .unwrap_or_else(|| panic!("no {label} row in\n{s}"))
    };
    assert_eq!(row("up")[2..], ["90.0000°", "-90.0000°", "ok"], "{s}");
    assert_eq!(row("down")[2..], ["20.0160°", "90.0000°", "ok"], "{s}");
}

#[test]
fn ik_without_closed_form_uses_the_numeric_solver() {
    // A Panda pose from FK of its `ready` configuration, seeded near it.
    let ready = "0,-0.3,0,-2.2,0,2.0,0.7853981633974483";
    let fk = json_of(&["fk", "panda", "--joints", ready, "--json"]);
    let target = fk["tcp"].to_string();
    let v = json_of(&[
        "ik",
        "panda",
        "--pose-json",
        &target,
        "--near",
        "0.1,-0.2,0.1,-2.0,0.1,1.9,0.7",
        "--json",
    ]);
    assert_eq!(v["solver"], "numeric");
    let s = &v["solutions"][0];
    assert_eq!(s["converged"], Value::Bool(true), "{v}");
    assert!(num(&s["position_error"]) < 1e-9 && num(&s["orientation_error"]) < 1e-9);
    assert!(s["iterations"].as_u64().is_some());
    // The solution reproduces the target.
    let q = nums(&s["joints"])
        .iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(",");
    let back = json_of(&["fk", "panda", "--joints", &q, "--json"]);
    for r in 0..3 {
        for c in 0..4 {
            assert!(
                (num(&back["tcp"][r][c]) - num(&fk["tcp"][r][c])).abs() < 1e-8,
                "{back}"
            );
        }
    }
}

#[test]
fn jacobian_ur5_json_equals_the_reference_j0() {
    for case in fixture()["ur5_fk"]["cases"].as_array().unwrap() {
        let id = case["id"].as_str().unwrap();
        let q = nums(&case["q"])
            .iter()
            .map(|x| format!("{x:e}"))
            .collect::<Vec<_>>()
            .join(",");
        let v = json_of(&["jacobian", "ur5", "--joints", &q, "--json"]);
        assert_eq!(v["frame"], "base");
        let rows = v["jacobian"].as_array().unwrap();
        assert_eq!(rows.len(), 6, "{id}");
        for (r, row) in rows.iter().enumerate() {
            let (got, want) = (nums(row), nums(&case["J0"][r]));
            assert_eq!(got.len(), 6, "{id}");
            for (a, b) in got.iter().zip(&want) {
                assert!((a - b).abs() < 1e-9, "{id} row {r}: {got:?} vs {want:?}");
            }
        }
        assert!(num(&v["manipulability"]) >= 0.0, "{id}");
        assert!(v["singularities"].is_array(), "{id}");
    }
}

#[test]
fn jacobian_at_home_reports_singularities_and_no_condition_number() {
    let v = json_of(&[
        "jacobian",
        "ur5",
        "--joints",
        "0,-90,0,-90,0,0",
        "--deg",
        "--json",
    ]);
    assert!(num(&v["manipulability"]).abs() < 1e-12, "{v}");
    assert!(v["condition_number"].is_null(), "{v}");
    let kinds: Vec<&str> = v["singularities"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["kind"].as_str().unwrap())
        .collect();
    assert!(kinds.contains(&"wrist"), "{kinds:?}");
    for s in v["singularities"].as_array().unwrap() {
        assert!(
            s["measure"].is_number() && s["description"].is_string(),
            "{s}"
        );
    }
}

#[test]
fn jacobian_tool_frame_rotates_both_halves_by_the_tcp_rotation() {
    let q = "0.3,-1.1,0.9,-0.4,0.7,0.2";
    let base = json_of(&["jacobian", "ur5", "--joints", q, "--json"]);
    let tool = json_of(&["jacobian", "ur5", "--joints", q, "--tool", "--json"]);
    let fk = json_of(&["fk", "ur5", "--joints", q, "--json"]);
    assert_eq!(tool["frame"], "tool");
    let r = |i: usize, k: usize| num(&fk["tcp"][i][k]);
    for c in 0..6 {
        for half in [0, 3] {
            for i in 0..3 {
                // tool = Rᵀ · base, per column and half.
                let expect: f64 = (0..3)
                    .map(|k| r(k, i) * num(&base["jacobian"][half + k][c]))
                    .sum();
                let got = num(&tool["jacobian"][half + i][c]);
                assert!((got - expect).abs() < 1e-12, "col {c} row {}", half + i);
            }
        }
    }
}

#[test]
fn jacobian_wrong_joint_count_is_a_usage_error() {
    let o = robosim(&["jacobian", "ur5", "--joints", "0,0"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("6 joints") && e.contains("got 2"), "{e}");
}

#[test]
fn jacobian_text_names_rows_and_measures() {
    let o = robosim(&["jacobian", "planar_2r", "--joints", "0,90", "--deg"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    for word in [
        "vx",
        "wz",
        "manipulability",
        "condition number",
        "singularities",
    ] {
        assert!(s.contains(word), "{word}: {s}");
    }
}

#[test]
fn ik_takes_a_position_and_yaw_pitch_roll_in_the_robot_files_units() {
    // The UR5 file states mm and degrees: x, y, z = 400, 100, 300 mm and ypr = (0°, 180°, 0°)
    // is Rz(0)·Ry(180°)·Rx(0) = diag(−1, 1, −1) — the same target as this matrix in metres.
    let by_matrix = json_of(&[
        "ik",
        "ur5",
        "--pose-json",
        "[[-1,0,0,0.4],[0,1,0,0.1],[0,0,-1,0.3],[0,0,0,1]]",
        "--json",
    ]);
    let by_xyz = json_of(&[
        "ik",
        "ur5",
        "--xyz",
        "400,100,300",
        "--ypr",
        "0,180,0",
        "--json",
    ]);
    let (a, b) = (solutions(&by_matrix), solutions(&by_xyz));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert!(same_mod_2pi(x, y, 1e-9), "{x:?} vs {y:?}");
    }
    // planar_2r states metres and degrees: --xyz in metres; --ypr defaults to 0,0,0.
    let o = robosim(&["ik", "planar_2r", "--xyz", "1.2,0.5,0"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.starts_with("target x = 1.2 m, y = 0.5 m, z = 0 m"),
        "{text}"
    );
    // Metres given where the file says millimetres: a warning with the values in mm; the
    // solve itself goes on with what was given (0.4 mm from the base: unreachable).
    let o = robosim(&["ik", "ur5", "--xyz", "0.4,0.1,0.3", "--ypr", "0,180,0"]);
    assert!(
        stderr(&o).contains("warning: --xyz 0.4,0.1,0.3 is in millimetres")
            && stderr(&o).contains("if you meant metres, write --xyz 400,100,300"),
        "{}",
        stderr(&o)
    );
    let o = robosim(&["ik", "ur5", "--xyz", "400,100,300", "--ypr", "0,180,0"]);
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    // A wrong count names the flag and the unit.
    let o = robosim(&["ik", "ur5", "--xyz", "400,100"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--xyz takes 3 values in mm"),
        "{}",
        stderr(&o)
    );
    // Not both forms at once.
    let o = robosim(&["ik", "ur5", "--xyz", "400,100,300", "--pose-json", "[]"]);
    assert_eq!(o.status.code(), Some(2));
}
