//! Forward kinematics, rotations, slerp and transforms against the independent reference data
//! (`tests/fixtures/kinematics-reference.json`, computed with SciPy, the Robotics Toolbox for
//! Python and friends; none of it comes from robosim), plus hand-built checks of the
//! robot-file row conventions.

use crate::util::{
    array, assert_close, assert_pose_close, fixture, mat3, mat4, num, nums, pose, robot,
};
use robosim::kinematics::{forward_kinematics, tcp_pose, FkData};
use robosim::math::{
    euler_from_rotation, inverse_block, quat_from_rotation, quat_from_wxyz, quat_to_wxyz, rot_x,
    rot_z, rotation_from_euler, rotation_from_matrix, rotation_from_quat, rotation_from_rotvec,
    rotation_from_ypr, rotvec_from_rotation, slerp, wrap_angle, ypr_from_rotation, EulerSeq, Mat3,
    Mat4, Pose, Real, Rotation, Vec3, PI,
};
use robosim::model::{parse_robot, RobotModel};
use serde_json::Value;

/// Element tolerance for the reference data (metres, radians, matrix elements).
const TOL: Real = 1e-9;

fn cases<'a>(section: &str, list: &str) -> &'a [Value] {
    fixture()[section][list]
        .as_array()
        .unwrap_or_else(|| panic!("fixture has no list {section}.{list}"))
}

fn id(case: &Value) -> &str {
    case["id"].as_str().unwrap_or("?")
}

fn rotation(v: &Value) -> Rotation {
    rotation_from_matrix(&mat3(v)).unwrap_or_else(|e| panic!("{e}"))
}

fn tcp(model: &RobotModel, q: &[Real]) -> Pose {
    tcp_pose(model, q).unwrap_or_else(|e| panic!("{e}"))
}

fn fk(model: &RobotModel, q: &[Real]) -> FkData {
    let mut data = FkData::new(model);
    forward_kinematics(model, &mut data, q).unwrap_or_else(|e| panic!("{e}"));
    data
}

// ---------------------------------------------------------------------------------------------
// Forward kinematics of the robot files
// ---------------------------------------------------------------------------------------------

#[test]
fn ur5_joint_table_matches_the_dh_reference() {
    let model = robot("ur5");
    let all = cases("ur5_fk", "cases");
    assert_eq!(all.len(), 50);
    for case in all {
        let q = nums(&case["q"]);
        let expected = pose(&case["T"]);
        assert_pose_close(&tcp(&model, &q), &expected, TOL, id(case));
        let data = fk(&model, &q);
        assert_pose_close(&data.world_from_flange, &expected, TOL, id(case));
        assert_pose_close(&data.world_from_tcp, &expected, TOL, id(case));
    }
}

#[test]
fn ur5_zero_configuration_puts_the_flange_at_the_published_point() {
    let model = robot("ur5");
    let zero = model
        .configuration("zero")
        .expect("ur5 has a zero configuration");
    let t = tcp(&model, zero);
    assert_pose_close(
        &t,
        &pose(&fixture()["ur5_fk"]["zero_config_T"]),
        TOL,
        "ur5 zero",
    );
    let mm = t.translation.vector * 1000.0;
    assert_close(
        &mm,
        &Vec3::new(-817.25, -191.45, -5.491),
        1e-9,
        "ur5 zero (mm)",
    );
    assert!(model.configuration("home").is_some());
}

#[test]
fn puma560_matches_the_reference_cases_and_named_configurations() {
    let model = robot("puma560");
    let all = cases("puma560_fk", "cases");
    assert_eq!(all.len(), 53);
    for case in all {
        let q = nums(&case["q"]);
        let expected = pose(&case["T"]);
        assert_pose_close(&tcp(&model, &q), &expected, TOL, id(case));
        assert_pose_close(&fk(&model, &q).world_from_tcp, &expected, TOL, id(case));
    }
    // The file's named configurations are the toolbox's, and their FK is the reference's.
    let named = &fixture()["puma560_fk"]["model"]["named_configurations"];
    for name in ["qr", "qs", "qn"] {
        let expected_q = nums(&named[name]);
        let ours = model
            .configuration(name)
            .unwrap_or_else(|| panic!("puma560 lacks {name}"));
        for (a, b) in ours.iter().zip(&expected_q) {
            assert!((a - b).abs() < 1e-15, "{name}: {ours:?} vs {expected_q:?}");
        }
        let case = all
            .iter()
            .find(|c| id(c) == format!("puma_named_{name}"))
            .unwrap_or_else(|| panic!("fixture lacks puma_named_{name}"));
        assert_pose_close(&tcp(&model, ours), &pose(&case["T"]), TOL, name);
    }
    let zero = model.configuration("qz").expect("qz");
    assert_pose_close(&tcp(&model, zero), &pose(&all[0]["T"]), TOL, "qz");
}

#[test]
fn puma560_limits_are_the_reference_qlim() {
    let model = robot("puma560");
    let table = fixture()["puma560_fk"]["model"]["dh_table"]
        .as_array()
        .expect("dh_table");
    assert_eq!(table.len(), model.dof());
    for (joint, row) in model.joints.iter().zip(table) {
        let [lo, hi] = array::<2>(&row["qlim"]);
        assert!((joint.limits.min - lo).abs() < 1e-15, "{}", joint.name);
        assert!((joint.limits.max - hi).abs() < 1e-15, "{}", joint.name);
    }
}

#[test]
fn panda_flange_and_tcp_match_the_reference() {
    let model = robot("panda");
    let all = cases("panda_fk", "cases");
    assert_eq!(all.len(), 31);
    let hand_from_flange = Pose::from_parts(Default::default(), rot_z(-PI / 4.0));
    for case in all {
        let q = nums(&case["q"]);
        model
            .check_limits(&q)
            .unwrap_or_else(|e| panic!("{}: {e}", id(case)));
        let data = fk(&model, &q);
        assert_pose_close(
            &data.world_from_flange,
            &pose(&case["T_flange"]),
            TOL,
            id(case),
        );
        assert_pose_close(&data.world_from_tcp, &pose(&case["T_tcp"]), TOL, id(case));
        assert_pose_close(
            &(data.world_from_flange * hand_from_flange),
            &pose(&case["T_hand"]),
            TOL,
            id(case),
        );
        assert_pose_close(&tcp(&model, &q), &pose(&case["T_tcp"]), TOL, id(case));
    }
    let ready = model.configuration("ready").expect("panda has ready");
    let qr = nums(&fixture()["panda_fk"]["model"]["named_configurations"]["qr"]);
    assert_eq!(ready, qr.as_slice());
    assert!(
        model.configuration("zero").is_none(),
        "q = 0 violates joint 4's limits"
    );
}

#[test]
fn panda_limits_are_the_reference_qlim() {
    let model = robot("panda");
    let qlim = &fixture()["panda_fk"]["model"]["qlim"];
    let (lower, upper) = (nums(&qlim["lower"]), nums(&qlim["upper"]));
    for (i, joint) in model.joints.iter().enumerate() {
        assert_eq!(
            (joint.limits.min, joint.limits.max),
            (lower[i], upper[i]),
            "{}",
            joint.name
        );
    }
}

#[test]
fn denso_joint_table_matches_the_reference_in_millimetres() {
    let model = robot("denso_vp6242");
    let all = cases("denso_table", "cases");
    assert_eq!(all.len(), 31);
    for case in all {
        let q: Vec<Real> = nums(&case["q_deg"])
            .iter()
            .map(|d| d.to_radians())
            .collect();
        let t = tcp(&model, &q);
        let expected = mat4(&case["T_mm"]);
        let mut ours = t.to_homogeneous();
        for r in 0..3 {
            ours[(r, 3)] *= 1000.0;
        }
        // Translation in mm to 1e-6 mm; the rotation block is dimensionless (also ≤ 1e-6 here).
        assert_close(&ours, &expected, 1e-6, id(case));
    }
}

#[test]
fn denso_zero_configuration_is_the_lecture_tcp() {
    let model = robot("denso_vp6242");
    let t = tcp(&model, model.configuration("zero").expect("zero"));
    assert_close(
        &(t.translation.vector * 1000.0),
        &Vec3::new(280.0, 0.0, 565.0),
        1e-9,
        "denso zero",
    );
    let ry90 = Mat3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0);
    assert_close(t.rotation.matrix(), &ry90, 1e-15, "denso zero rotation");
}

#[test]
fn planar_3r_matches_the_reference_tip_and_orientation() {
    let model = robot("planar_3r");
    for case in cases("planar", "planar3R_cases") {
        let q = nums(&case["q"]);
        let t = tcp(&model, &q);
        let p = t.translation.vector;
        let m = t.rotation.matrix();
        let phi = m[(1, 0)].atan2(m[(0, 0)]);
        assert!((p.x - num(&case["x"])).abs() < TOL, "{}", id(case));
        assert!((p.y - num(&case["y"])).abs() < TOL, "{}", id(case));
        assert!(p.z.abs() < TOL, "{}", id(case));
        assert!(
            wrap_angle(phi - num(&case["phi"])).abs() < TOL,
            "{}",
            id(case)
        );
        let se2 = mat3(&case["T_se2"]);
        let ours = Mat3::new(
            m[(0, 0)],
            m[(0, 1)],
            p.x,
            m[(1, 0)],
            m[(1, 1)],
            p.y,
            0.0,
            0.0,
            1.0,
        );
        assert_close(&ours, &se2, TOL, id(case));
    }
}

#[test]
fn planar_2r_reaches_every_reference_target_with_both_elbows() {
    let model = robot("planar_2r");
    let reach = tcp(&model, &[0.0, 0.0]).translation.vector.x;
    let inner = tcp(&model, &[0.0, PI]).translation.vector.x;
    for case in cases("planar", "planar2R_cases") {
        let [x, y] = array::<2>(&case["target_xy"]);
        let target = Vec3::new(x, y, 0.0);
        if case["reachable"].as_bool() == Some(false) {
            let r = target.norm();
            assert!(
                r > reach || r < inner,
                "{}: radius {r} is inside the ring",
                id(case)
            );
            let gap = (r - reach).max(inner - r);
            assert!(
                (gap - num(&case["closest_distance"])).abs() < TOL,
                "{}",
                id(case)
            );
            continue;
        }
        for (key, elbow) in [
            ("q_elbow_up", "elbow_xy_up"),
            ("q_elbow_down", "elbow_xy_down"),
        ] {
            let q = nums(&case[key]);
            model
                .check_limits(&q)
                .unwrap_or_else(|e| panic!("{} {key}: {e}", id(case)));
            let data = fk(&model, &q);
            assert_close(
                &data.world_from_tcp.translation.vector,
                &target,
                TOL,
                id(case),
            );
            // The second joint sits at the elbow.
            let [ex, ey] = array::<2>(&case[elbow]);
            let e = data.world_from_link[1].translation.vector;
            assert_close(&e, &Vec3::new(ex, ey, 0.0), TOL, id(case));
        }
    }
}

#[test]
fn every_robot_file_loads_with_units_source_and_limits() {
    for name in [
        "planar_2r",
        "planar_3r",
        "denso_vp6242",
        "ur5",
        "puma560",
        "panda",
    ] {
        let model = robot(name);
        assert!(!model.source.trim().is_empty(), "{name} has no source");
        assert!(
            model.configuration("home").is_some() || model.configuration("ready").is_some(),
            "{name}"
        );
        for (cname, q) in &model.configurations {
            model
                .check_limits(q)
                .unwrap_or_else(|e| panic!("{name} {cname}: {e}"));
        }
        let text = std::fs::read_to_string(crate::util::repo_path(&format!("robots/{name}.toml")))
            .expect("read");
        assert!(
            text.starts_with('#'),
            "{name}: the file must open with comments citing its numbers"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Robot-file row conventions, built by hand
// ---------------------------------------------------------------------------------------------

fn h_rx(a: Real) -> Mat4 {
    let (s, c) = a.sin_cos();
    Mat4::new(
        1.0, 0.0, 0.0, 0.0, 0.0, c, -s, 0.0, 0.0, s, c, 0.0, 0.0, 0.0, 0.0, 1.0,
    )
}

fn h_ry(a: Real) -> Mat4 {
    let (s, c) = a.sin_cos();
    Mat4::new(
        c, 0.0, s, 0.0, 0.0, 1.0, 0.0, 0.0, -s, 0.0, c, 0.0, 0.0, 0.0, 0.0, 1.0,
    )
}

fn h_rz(a: Real) -> Mat4 {
    let (s, c) = a.sin_cos();
    Mat4::new(
        c, -s, 0.0, 0.0, s, c, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    )
}

fn h_trans(x: Real, y: Real, z: Real) -> Mat4 {
    Mat4::new(
        1.0, 0.0, 0.0, x, 0.0, 1.0, 0.0, y, 0.0, 0.0, 1.0, z, 0.0, 0.0, 0.0, 1.0,
    )
}

fn parse(text: &str) -> RobotModel {
    parse_robot(text, "inline.toml").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn row_with_two_rotations_is_trans_then_rx_then_ry() {
    for (rx, ry) in [(90.0_f64, 90.0_f64), (30.0, 45.0)] {
        let text = format!(
            r#"
[robot]
name = "two_rotations"
units = {{ length = "mm", angle = "deg" }}

[[joint]]
name = "j1"
motion = "Rz"
tr = [100, 200, 300]
r = [{rx}, {ry}, 0]
limits = [-180, 180]
max_velocity = 90
max_acceleration = 90
"#
        );
        let model = parse(&text);
        let (rx, ry): (Real, Real) = (rx.to_radians(), ry.to_radians());
        for q in [0.0, 0.7, -2.0] {
            let expected = h_rz(q) * h_trans(0.1, 0.2, 0.3) * h_rx(rx) * h_ry(ry);
            let ours = tcp(&model, &[q]).to_homogeneous();
            assert_close(
                &ours,
                &expected,
                1e-15,
                &format!("r = ({rx}, {ry}), q = {q}"),
            );
            // The other order is a different matrix.
            let wrong = h_rz(q) * h_trans(0.1, 0.2, 0.3) * h_ry(ry) * h_rx(rx);
            assert!(crate::util::max_diff(&ours, &wrong) > 0.1);
        }
    }
    // r = (90°, 90°, 0): Rx(90°)·Ry(90°) = [[0,0,1],[1,0,0],[0,1,0]], written out.
    let m = h_rx(PI / 2.0) * h_ry(PI / 2.0);
    let by_hand = Mat4::new(
        0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    );
    assert_close(&m, &by_hand, 1e-15, "Rx(90)·Ry(90)");
}

#[test]
fn ur5_file_equals_the_same_numbers_written_as_standard_dh() {
    let dh = parse(
        r#"
[robot]
name = "ur5_dh"
units = { length = "mm", angle = "deg" }
kinematics = "dh"

[[joint]]
name = "shoulder_pan"
d = 89.159
alpha = 90
limits = [-360, 360]
max_velocity = 180
max_acceleration = 180

[[joint]]
name = "shoulder_lift"
a = -425
limits = [-360, 360]
max_velocity = 180
max_acceleration = 180

[[joint]]
name = "elbow"
a = -392.25
limits = [-360, 360]
max_velocity = 180
max_acceleration = 180

[[joint]]
name = "wrist_1"
d = 109.15
alpha = 90
limits = [-360, 360]
max_velocity = 180
max_acceleration = 180

[[joint]]
name = "wrist_2"
d = 94.65
alpha = -90
limits = [-360, 360]
max_velocity = 180
max_acceleration = 180

[[joint]]
name = "wrist_3"
d = 82.3
limits = [-360, 360]
max_velocity = 180
max_acceleration = 180
"#,
    );
    let table = robot("ur5");
    assert_eq!(dh.dof(), table.dof());
    for case in cases("ur5_fk", "cases") {
        let q = nums(&case["q"]);
        let (a, b) = (fk(&table, &q), fk(&dh, &q));
        assert_pose_close(&a.world_from_tcp, &b.world_from_tcp, 1e-12, id(case));
        for (i, (x, y)) in a.world_from_link.iter().zip(&b.world_from_link).enumerate() {
            assert_pose_close(x, y, 1e-12, &format!("{} link {}", id(case), i + 1));
        }
    }
}

#[test]
fn modified_dh_prismatic_joint_is_the_craig_product() {
    // Craig: T_i = Rx(α_{i−1}) · Tx(a_{i−1}) · Rz(θ_i) · Tz(d_i), prismatic joints add to d.
    let model = parse(
        r#"
[robot]
name = "mdh_prismatic"
units = { length = "mm", angle = "deg" }
kinematics = "modified_dh"

[[joint]]
name = "turn"
a = 100
alpha = 30
d = 200
theta = 10
limits = [-180, 180]
max_velocity = 90
max_acceleration = 90

[[joint]]
name = "slide"
type = "prismatic"
a = 300
alpha = -45
theta = 20
d = 50
limits = [0, 500]
max_velocity = 250
max_acceleration = 1000

[flange]
d = 70
alpha = 15

[tool]
tr = [0, 0, 25]
"#,
    );
    assert!(!model.joints[1].motion.is_revolute());
    assert!((model.joints[1].limits.max - 0.5).abs() < 1e-15);
    let deg = |x: Real| x.to_radians();
    for (q1, q2) in [(0.0, 0.0), (0.4, 0.123), (-1.3, 0.45)] {
        let expected = h_rx(deg(30.0))
            * h_trans(0.1, 0.0, 0.0)
            * h_rz(deg(10.0) + q1)
            * h_trans(0.0, 0.0, 0.2)
            * h_rx(deg(-45.0))
            * h_trans(0.3, 0.0, 0.0)
            * h_rz(deg(20.0))
            * h_trans(0.0, 0.0, 0.05 + q2)
            * h_rx(deg(15.0))
            * h_trans(0.0, 0.0, 0.07)
            * h_trans(0.0, 0.0, 0.025);
        let ours = tcp(&model, &[q1, q2]).to_homogeneous();
        assert_close(&ours, &expected, 1e-15, &format!("q = ({q1}, {q2})"));
    }
}

// ---------------------------------------------------------------------------------------------
// Rotations
// ---------------------------------------------------------------------------------------------

fn rotation_cases(kind: &str) -> impl Iterator<Item = &'static Value> + '_ {
    fixture()["rotations"]["cases"]
        .as_array()
        .expect("rotations.cases")
        .iter()
        .filter(move |c| c["kind"] == kind)
}

fn same_up_to_sign(a: [Real; 4], b: [Real; 4], tol: Real) -> bool {
    let plus = a.iter().zip(&b).all(|(x, y)| (x - y).abs() < tol);
    let minus = a.iter().zip(&b).all(|(x, y)| (x + y).abs() < tol);
    plus || minus
}

#[test]
fn random_rotations_convert_like_scipy() {
    let mut n = 0;
    for case in rotation_cases("random") {
        n += 1;
        let what = id(case);
        let m = mat3(&case["matrix"]);
        let r = rotation(&case["matrix"]);
        assert_close(r.matrix(), &m, TOL, what);

        let wxyz = array::<4>(&case["quat_wxyz"]);
        let q = quat_from_rotation(&r);
        assert!(
            same_up_to_sign(quat_to_wxyz(&q), wxyz, TOL),
            "{what}: {:?} vs {wxyz:?}",
            quat_to_wxyz(&q)
        );
        let [w, x, y, z] = wxyz;
        let from_q = rotation_from_quat(&quat_from_wxyz(w, x, y, z).expect("unit quaternion"));
        assert_close(from_q.matrix(), &m, TOL, what);

        let rotvec = Vec3::from(array::<3>(&case["rotvec"]));
        assert_close(&rotvec_from_rotation(&r), &rotvec, TOL, what);
        assert_close(
            rotation_from_rotvec(&rotvec).expect("rotvec").matrix(),
            &m,
            TOL,
            what,
        );

        let euler = case["euler"].as_object().expect("euler");
        assert_eq!(euler.len(), 24, "{what}");
        for seq in EulerSeq::all() {
            let key = seq.to_string();
            let expected = array::<3>(&euler[&key]);
            let ours = euler_from_rotation(seq, &r);
            for (a, b) in ours.iter().zip(&expected) {
                assert!(
                    (a - b).abs() < TOL,
                    "{what} {key}: {ours:?} vs scipy {expected:?}"
                );
            }
            assert_close(
                rotation_from_euler(seq, expected).matrix(),
                &m,
                TOL,
                &format!("{what} {key}"),
            );
        }
    }
    assert_eq!(n, 40);
}

#[test]
fn gimbal_locked_rotations_give_finite_angles_that_reproduce_the_matrix() {
    let mut n = 0;
    for case in rotation_cases("gimbal") {
        n += 1;
        let seq = EulerSeq::parse(case["seq"].as_str().expect("seq")).expect("sequence");
        let m = mat3(&case["matrix"]);
        let angles = euler_from_rotation(seq, &rotation(&case["matrix"]));
        assert!(
            angles.iter().all(|a| a.is_finite()),
            "{}: {angles:?}",
            id(case)
        );
        assert_close(rotation_from_euler(seq, angles).matrix(), &m, TOL, id(case));
        assert!(
            (angles[1] - num(&case["middle_angle"])).abs() < 1e-6,
            "{}: {angles:?}",
            id(case)
        );
    }
    assert_eq!(n, 48);
}

#[test]
fn elementary_products_match_the_reference() {
    let mut n = 0;
    for case in rotation_cases("product") {
        n += 1;
        let ours = match case["expression"].as_str() {
            Some("Rx(pi/2)*Rz(pi/2)") => rot_x(PI / 2.0) * rot_z(PI / 2.0),
            Some("Rz(pi/2)*Rx(pi/2)") => rot_z(PI / 2.0) * rot_x(PI / 2.0),
            other => panic!("unknown product {other:?}"),
        };
        assert_close(ours.matrix(), &mat3(&case["matrix"]), TOL, id(case));
        assert_close(
            ours.matrix(),
            &mat3(&case["matrix_rounded"]),
            1e-15,
            id(case),
        );
    }
    assert_eq!(n, 2);
}

#[test]
fn yaw_pitch_roll_matches_the_reference() {
    let mut n = 0;
    for case in rotation_cases("ypr") {
        n += 1;
        let (a, b, c) = (
            num(&case["yaw_a"]),
            num(&case["pitch_b"]),
            num(&case["roll_c"]),
        );
        let r = rotation_from_ypr(a, b, c);
        assert_close(r.matrix(), &mat3(&case["matrix"]), TOL, id(case));
        let back = ypr_from_rotation(&rotation(&case["matrix"]));
        for (x, y) in back.iter().zip([a, b, c]) {
            assert!(
                (x - y).abs() < TOL,
                "{}: {back:?} vs {:?}",
                id(case),
                [a, b, c]
            );
        }
    }
    assert_eq!(n, 10);
}

// ---------------------------------------------------------------------------------------------
// Slerp and transforms
// ---------------------------------------------------------------------------------------------

#[test]
fn slerp_follows_the_shortest_path_at_every_t() {
    let all = cases("slerp", "cases");
    assert_eq!(all.len(), 20);
    let mut opposite = 0;
    for case in all {
        let quat = |key: &str| {
            let [w, x, y, z] = array::<4>(&case[key]);
            quat_from_wxyz(w, x, y, z).expect("unit quaternion")
        };
        let (q1, q2) = (quat("q1_wxyz"), quat("q2_wxyz"));
        let ts = nums(&case["t"]);
        let matrices = case["matrices"].as_array().expect("matrices");
        let quats = case["quats_wxyz"].as_array().expect("quats");
        let long = case
            .get("long_path_matrices_NOT_expected")
            .and_then(Value::as_array);
        if long.is_some() {
            opposite += 1;
        }
        for (k, &t) in ts.iter().enumerate() {
            let what = format!("{} t = {t}", id(case));
            let q = slerp(&q1, &q2, t);
            let m = *rotation_from_quat(&q).matrix();
            assert_close(&m, &mat3(&matrices[k]), TOL, &what);
            assert!(
                same_up_to_sign(quat_to_wxyz(&q), array::<4>(&quats[k]), TOL),
                "{what}"
            );
            if let Some(long) = long {
                if t > 0.0 && t < 1.0 {
                    let d = crate::util::max_diff(&m, &mat3(&long[k]));
                    assert!(
                        d > 1e-3,
                        "{what}: slerp took the long way (difference {d:.1e})"
                    );
                }
            }
        }
    }
    assert_eq!(opposite, 5);
}

#[test]
fn block_inverse_matches_the_reference() {
    let all = cases("transforms", "inverse_cases");
    assert_eq!(all.len(), 20);
    for case in all {
        let t = pose(&case["T"]);
        let inv = inverse_block(&t);
        assert_close(&inv.to_homogeneous(), &mat4(&case["T_inv"]), TOL, id(case));
        assert_close(
            &(t * inv).to_homogeneous(),
            &Mat4::identity(),
            TOL,
            id(case),
        );
        assert_close(
            &(inv * t).to_homogeneous(),
            &Mat4::identity(),
            TOL,
            id(case),
        );
    }
}

#[test]
fn pose_products_match_the_reference() {
    let all = cases("transforms", "product_cases");
    assert_eq!(all.len(), 20);
    for case in all {
        let ab = pose(&case["A"]) * pose(&case["B"]);
        assert_close(&ab.to_homogeneous(), &mat4(&case["AB"]), TOL, id(case));
        // The same product on raw matrices.
        assert_close(
            &(mat4(&case["A"]) * mat4(&case["B"])),
            &mat4(&case["AB"]),
            TOL,
            id(case),
        );
    }
}

/// The canonical sign of a quaternion (w ≥ 0; for w = 0 the first non-zero of x, y, z
/// positive), applied to the reference values here, as SciPy's `as_quat(canonical=True)`.
fn canonical_wxyz(q: [Real; 4]) -> [Real; 4] {
    let first = q.iter().copied().find(|c| c.abs() > 1e-15).unwrap_or(1.0);
    if first < 0.0 {
        q.map(|c| -c)
    } else {
        q
    }
}

#[test]
fn quaternions_from_rotations_and_slerp_are_canonical_as_scipy_returns_them() {
    let mut n = 0;
    for case in rotation_cases("random") {
        let r = rotation(&case["matrix"]);
        let want = canonical_wxyz(array::<4>(&case["quat_wxyz"]));
        let got = quat_to_wxyz(&quat_from_rotation(&r));
        for (a, b) in got.iter().zip(&want) {
            assert!((a - b).abs() < TOL, "{}: {got:?} vs {want:?}", id(case));
        }
        n += 1;
    }
    assert!(n > 0);
    for case in cases("slerp", "cases") {
        let quat = |key: &str| {
            let [w, x, y, z] = array::<4>(&case[key]);
            quat_from_wxyz(w, x, y, z).expect("unit quaternion")
        };
        let (q1, q2) = (quat("q1_wxyz"), quat("q2_wxyz"));
        let quats = case["quats_wxyz"].as_array().expect("quats");
        for (k, &t) in nums(&case["t"]).iter().enumerate() {
            let got = quat_to_wxyz(&slerp(&q1, &q2, t));
            let want = canonical_wxyz(array::<4>(&quats[k]));
            for (a, b) in got.iter().zip(&want) {
                assert!(
                    (a - b).abs() < TOL,
                    "{} t = {t}: {got:?} vs {want:?}",
                    id(case)
                );
            }
        }
    }
}
