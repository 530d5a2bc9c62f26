//! The Robotics Toolbox's trajectory functions (`jtraj`, `quintic`, `trapezoidal`, `mtraj`,
//! `ctraj`) against the toolbox's own samples in the reference data and closed forms derived
//! here; and the controller's recorded velocities and accelerations against finite
//! differences of the recorded positions at the same sample time.

use crate::util::{fixture, num, nums, robot, run_script};
use robosim::controller::{Controller, MoveOptions, RelFrame, Target};
use robosim::math::{pose_from_parts, rot_z, translation, Pose, Real, Vec3, PI};
use robosim::motion::traj::{self, Shape, Times};
use serde_json::Value;

const TOL: Real = 1e-9;

fn cases(list: &str) -> &'static [Value] {
    fixture()["trajectories"][list].as_array().unwrap()
}

fn rows(v: &Value) -> Vec<Vec<Real>> {
    v.as_array().unwrap().iter().map(nums).collect()
}

#[track_caller]
fn close(a: Real, b: Real, tol: Real, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b}");
}

#[test]
fn jtraj_matches_the_toolbox_at_every_sample_and_axis() {
    for case in cases("quintic_cases") {
        let id = case["id"].as_str().unwrap();
        let (q0, q1) = (nums(&case["q0"]), nums(&case["q1"]));
        let (qd0, qd1) = (nums(&case["qd0"]), nums(&case["qd1"]));
        let t = nums(&case["t"]);
        let j = traj::jtraj(&q0, &q1, &Times::At(t.clone()), Some(&qd0), Some(&qd1)).unwrap();
        assert_eq!(j.t, t);
        for (name, got, want) in [
            ("q", &j.q, rows(&case["q"])),
            ("qd", &j.qd, rows(&case["qd"])),
            ("qdd", &j.qdd, rows(&case["qdd"])),
        ] {
            assert_eq!(got.len(), want.len());
            for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                for (i, (a, b)) in g.iter().zip(w).enumerate() {
                    close(*a, *b, TOL, &format!("{id} {name}[{k}][{i}]"));
                }
            }
        }
    }
}

#[test]
fn trapezoidal_and_mtraj_match_the_toolbox() {
    for case in cases("trapezoid_cases") {
        let id = case["id"].as_str().unwrap();
        let t = nums(&case["t"]);
        let v = case["V_requested"].as_f64();
        if case["q0"].is_array() {
            let (q0, q1) = (nums(&case["q0"]), nums(&case["qf"]));
            let m = traj::mtraj(Shape::Trapezoidal, &q0, &q1, &Times::At(t.clone())).unwrap();
            for (name, got, want) in [
                ("q", &m.q, rows(&case["q"])),
                ("qd", &m.qd, rows(&case["qd"])),
                ("qdd", &m.qdd, rows(&case["qdd"])),
            ] {
                for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                    for (i, (a, b)) in g.iter().zip(w).enumerate() {
                        close(*a, *b, TOL, &format!("{id} {name}[{k}][{i}]"));
                    }
                }
            }
            continue;
        }
        let (s, blend, speed) =
            traj::trapezoidal(num(&case["q0"]), num(&case["qf"]), &Times::At(t), v).unwrap();
        close(blend, num(&case["t_blend"]), TOL, id);
        close(speed, num(&case["V_linear_segment"]), TOL, id);
        for (name, got, want) in [
            ("q", &s.q, nums(&case["q"])),
            ("qd", &s.qd, nums(&case["qd"])),
            ("qdd", &s.qdd, nums(&case["qdd"])),
        ] {
            for (k, (a, b)) in got.iter().zip(&want).enumerate() {
                close(*a, *b, TOL, &format!("{id} {name}[{k}]"));
            }
        }
    }
}

#[test]
fn a_number_of_steps_means_what_it_means_in_the_toolbox() {
    // jtraj(q0, q1, n): normalised time k/(n−1), duration 1. At τ = ½ a rest-to-rest quintic
    // is half way at 15/8 of its mean speed with zero acceleration; the acceleration peaks at
    // τ = ½ − √3/6 with 10√3/3 · Δ (the quintic 6τ⁵ − 15τ⁴ + 10τ³ differentiated twice).
    let j = traj::jtraj(&[0.0, 1.0], &[2.0, -1.0], &Times::Steps(5), None, None).unwrap();
    assert_eq!(j.t, vec![0.0, 0.25, 0.5, 0.75, 1.0]);
    close(j.q[2][0], 1.0, 1e-15, "q half way");
    close(j.qd[2][0], 15.0 / 8.0 * 2.0, 1e-14, "qd half way");
    close(j.qd[2][1], 15.0 / 8.0 * -2.0, 1e-14, "qd half way");
    close(j.qdd[2][0], 0.0, 1e-13, "qdd half way");
    let tau = 0.5 - 3f64.sqrt() / 6.0;
    let q = traj::quintic(0.0, 2.0, &Times::At(vec![tau, 1.0]), 0.0, 0.0).unwrap();
    close(
        q.qdd[0],
        10.0 * 3f64.sqrt() / 3.0 * 2.0,
        1e-12,
        "peak acceleration",
    );
    // trapezoidal(q0, q1, n): steps 0 … n−1, so T = n − 1 = 4; V = 1.5·Δ/T = 0.75; blends of
    // T − Δ/V = 4/3 at V/t_b = 0.5625 per step².
    let (s, blend, v) = traj::trapezoidal(0.0, 2.0, &Times::Steps(5), None).unwrap();
    assert_eq!(s.t, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
    close(v, 0.75, 1e-15, "V");
    close(blend, 4.0 / 3.0, 1e-15, "blend");
    close(s.q[1], 0.5 * 0.5625, 1e-15, "q(1) in the blend");
    close(s.qd[2], 0.75, 1e-15, "cruise");
    close(s.q[2], 1.0, 1e-15, "half way");
    close(s.q[4], 2.0, 1e-15, "the end");
    // mtraj with the quintic uses steps too (RTB's quintic, not jtraj's normalised time).
    let m = traj::mtraj(Shape::Quintic, &[0.0], &[4.0], &Times::Steps(5)).unwrap();
    close(
        m.qd[2][0],
        15.0 / 8.0 * 4.0 / 4.0,
        1e-14,
        "mtraj quintic per step",
    );
}

/// `T0 · (ΔT)` with a translation Δp and a rotation about the world z axis by `angle`.
fn poses() -> (Pose, Pose, Vec3, Real) {
    let t0 = pose_from_parts(rot_z(0.3), Vec3::new(0.4, -0.1, 0.3));
    let dp = Vec3::new(-0.2, 0.5, 0.1);
    let angle = PI / 2.0;
    let t1 = pose_from_parts(rot_z(0.3 + angle), Vec3::new(0.4, -0.1, 0.3) + dp);
    (t0, t1, dp, angle)
}

#[test]
fn ctraj_is_a_straight_line_timed_by_a_trapezoid() {
    let (t0, t1, dp, angle) = poses();
    let times: Vec<Real> = (0..=40).map(|k| k as Real * 0.05).collect();
    let c = traj::ctraj(&t0, &t1, &Times::At(times.clone())).unwrap();
    // s(t) is RTB's trapezoidal(0, 1, t/T) with T = 2 s: V = 1.5 per unit of normalised time,
    // blends of 1/3 of it, a = 4.5; per second divide by T and T².
    let tf = 2.0;
    for (k, &t) in times.iter().enumerate() {
        let u = t / tf;
        let (s, sd) = if u <= 1.0 / 3.0 {
            (2.25 * u * u, 4.5 * u)
        } else if u <= 2.0 / 3.0 {
            (1.5 * u - 0.25, 1.5)
        } else {
            (1.0 - 2.25 * (1.0 - u) * (1.0 - u), 4.5 * (1.0 - u))
        };
        let what = format!("t = {t}");
        close(c.s[k], s, 1e-14, &what);
        close(c.sd[k], sd / tf, 1e-14, &what);
        let p = c.pose[k];
        let want = pose_from_parts(rot_z(0.3 + angle * s), Vec3::new(0.4, -0.1, 0.3) + dp * s);
        crate::util::assert_pose_close(&p, &want, 1e-14, &what);
        assert!((c.velocity[k] - dp * (sd / tf)).norm() < 1e-14, "{what}");
        let w = Vec3::new(0.0, 0.0, angle * sd / tf);
        assert!((c.angular_velocity[k] - w).norm() < 1e-14, "{what}");
    }
    // Velocities are the derivative of the positions: central differences at the samples
    // inside the phases (a quadratic there, so the difference is exact to rounding).
    for (k, &t) in times.iter().enumerate().take(times.len() - 1).skip(1) {
        let u = t / tf;
        if ((u - 1.0 / 3.0).abs() < 0.03) || ((u - 2.0 / 3.0).abs() < 0.03) {
            continue;
        }
        let d = (c.pose[k + 1].translation.vector - c.pose[k - 1].translation.vector) / 0.1;
        assert!((d - c.velocity[k]).norm() < 1e-12, "t = {t}");
    }
    // A number of steps: s over the steps 0 … n−1 (velocities per step).
    let c = traj::ctraj(&t0, &t1, &Times::Steps(11)).unwrap();
    assert_eq!(c.t.len(), 11);
    close(c.s[5], 0.5, 1e-15, "half way");
    close(c.sd[5], 1.5 / 10.0, 1e-15, "V per step");
}

#[test]
fn the_script_functions_return_the_samples() {
    let src = r#"
        let j = jtraj([0, 0], [deg(90), -1], 5);
        assert_near(j.t, [0.0, 0.25, 0.5, 0.75, 1.0], 0.0);
        assert_near(j.q[2], [deg(45), -0.5], 1e-15);
        assert_near(j.qd[2], [15.0 / 8.0 * deg(90), 15.0 / 8.0 * -1.0], 1e-14);
        let v = jtraj([0], [1], [0.0, 1.0, 2.0], [0.5], [0.0]);
        assert_near(v.qd[0], [0.5], 1e-15, "start velocity");
        assert_near(v.qdd[2], [0.0], 1e-14, "zero end acceleration");
        let t = trapezoidal(0, 2, 5, #{ v: 0.75 });
        assert_near(t.q, [0.0, 0.28125, 1.0, 1.71875, 2.0], 1e-15);
        assert(t.v == 0.75 && (t.t_blend - 4.0 / 3.0).abs() < 1e-15, `${t.v} ${t.t_blend}`);
        let m = mtraj("trapezoidal", [0, 1], [2, 0], [0.0, 2.0, 4.0]);
        assert_near(m.q[1], [1.0, 0.5], 1e-15);
        let q = quintic(0, 1, [0.0, 0.5, 1.0]);
        assert_near(q.q, [0.0, 0.5, 1.0], 1e-15);
        let c = ctraj(pose(0, 0, 0), pose(0.2, 0, 0), 3);
        assert_near(c.pose[1].translation, vec3(0.1, 0, 0), 1e-15);
        assert_near(c.velocity[1], vec3(0.2 * 0.75, 0, 0), 1e-15);
        print("ok");
    "#;
    let (lines, r) = run_script(src, "traj.rhai", &Default::default());
    r.unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(lines, vec!["ok"]);
    let (_, r) = run_script("jtraj([0], [1], 1);", "t.rhai", &Default::default());
    assert!(r.unwrap_err().message.contains("at least 2"));
    let (_, r) = run_script(
        "trapezoidal(0, 1, 5, #{ v: 0.1 });",
        "t.rhai",
        &Default::default(),
    );
    let m = r.unwrap_err().message;
    assert!(
        m.starts_with("trapezoidal: cruise speed 0.1 is outside"),
        "{m}"
    );
}

/// Central first and second differences of recorded joint `i` at sample `k`.
fn differences(q: &[Vec<Real>], k: usize, i: usize, dt: Real) -> (Real, Real) {
    (
        (q[k + 1][i] - q[k - 1][i]) / (2.0 * dt),
        (q[k + 1][i] - 2.0 * q[k][i] + q[k - 1][i]) / (dt * dt),
    )
}

/// The UR5 at a regular working pose, recording.
fn ur5() -> Controller {
    let mut c = Controller::new(robot("ur5"));
    c.move_joints(
        &[0.3, -1.9, 1.9, -1.57, -1.57, 0.0],
        &MoveOptions::default(),
    )
    .unwrap();
    c.set_recording(true);
    c
}

#[test]
fn a_ptp_records_its_profile_rates_without_the_half_cycle_lag() {
    let mut c = ur5();
    c.move_joints(&[0.8, -1.5, 1.6, -1.2, -1.2, 0.5], &MoveOptions::default())
        .unwrap();
    let r = c.recorded();
    let dt = c.interpolation_cycle();
    let q: Vec<Vec<Real>> = r.iter().map(|s| s.q.clone()).collect();
    // A trapezoid is piecewise quadratic: central differences are exact inside each phase,
    // so the recorded rates must agree with them there; a backward difference lags by half a
    // cycle, dt/2 · q̈, in the blends.
    let (mut checked, mut lagging) = (0, 0);
    for k in 1..r.len() - 1 {
        let (v, a) = differences(&q, k, 0, dt);
        let smooth = (r[k - 1].qdd[0] - r[k + 1].qdd[0]).abs() < 1e-9;
        if !smooth {
            continue;
        }
        checked += 1;
        close(r[k].qd[0], v, 1e-9, &format!("qd at cycle {k}"));
        close(r[k].qdd[0], a, 1e-6, &format!("qdd at cycle {k}"));
        let backward = (q[k][0] - q[k - 1][0]) / dt;
        if (backward - r[k].qd[0]).abs() > 1e-4 {
            lagging += 1;
        }
    }
    assert!(checked > r.len() / 2, "{checked} of {}", r.len());
    assert!(
        lagging > 10,
        "the test must be able to see a lag ({lagging})"
    );
    // It ends at rest, exactly.
    assert!(r.last().unwrap().qd.iter().all(|v| *v == 0.0));
}

#[test]
fn a_lin_records_the_joint_rates_of_its_path() {
    let mut c = ur5();
    c.move_lin_rel(
        &translation(0.0, 0.0, -0.15),
        RelFrame::Base,
        &MoveOptions::default(),
    )
    .unwrap();
    let r = c.recorded();
    let dt = c.interpolation_cycle();
    let q: Vec<Vec<Real>> = r.iter().map(|s| s.q.clone()).collect();
    // The joint path is smooth inside each phase of the trapezoid: the five-point difference
    // (−q₊₂ + 8q₊₁ − 8q₋₁ + q₋₂)/(12 dt) agrees to O(dt⁴); the half-cycle lag of a backward
    // difference would be about dt/2 · q̈.
    let mut worst: Real = 0.0;
    let mut lag: Real = 0.0;
    for k in 2..r.len() - 2 {
        let same_phase = (0..6).all(|i| (r[k - 2].qdd[i] - r[k + 2].qdd[i]).abs() < 0.05);
        if !same_phase {
            continue;
        }
        for (i, &qd) in r[k].qd.iter().enumerate().take(6) {
            let v =
                (-q[k + 2][i] + 8.0 * q[k + 1][i] - 8.0 * q[k - 1][i] + q[k - 2][i]) / (12.0 * dt);
            worst = worst.max((qd - v).abs());
            lag = lag.max(((q[k][i] - q[k - 1][i]) / dt - qd).abs());
        }
    }
    assert!(
        worst < 1e-6,
        "recorded qd vs five-point differences: {worst:.2e}"
    );
    assert!(lag > 1e-3, "a backward difference lags visibly ({lag:.2e})");
    // The TCP cruises at the default LIN speed 0.25 m/s (accel 1.2 m/s²), slowed by the
    // stretch that ends the move on a cycle: T = L/v + v/a = 0.6 + 0.2083 s for L = 0.15 m,
    // 203 cycles of 4 ms, so v·T/(203·dt). Read from the recorded TCP around the middle sample.
    let t = 0.15 / 0.25 + 0.25 / 1.2;
    let cycles = (t / dt).ceil();
    assert_eq!(r.len(), cycles as usize);
    let k = r.len() / 2;
    let v = (r[k + 1].tcp.translation.vector - r[k - 1].tcp.translation.vector).norm() / (2.0 * dt);
    close(v, 0.25 * t / (cycles * dt), 1e-9, "cruise speed");
    // The same from the recorded rates: the TCP velocity is J·q̇ (finite differences of the
    // TCP over ±1e-6 s of the joints moving at q̇).
    let model = c.model().clone();
    let tcp = |q: &[Real]| {
        robosim::kinematics::tcp_pose(&model, q)
            .unwrap()
            .translation
            .vector
    };
    let h = 1e-6;
    let ahead: Vec<Real> = r[k]
        .q
        .iter()
        .zip(&r[k].qd)
        .map(|(q, v)| q + h * v)
        .collect();
    let back: Vec<Real> = r[k]
        .q
        .iter()
        .zip(&r[k].qd)
        .map(|(q, v)| q - h * v)
        .collect();
    let v_rates = (tcp(&ahead) - tcp(&back)) / (2.0 * h);
    close(v_rates.norm(), 0.25 * t / (cycles * dt), 1e-7, "J·q̇");
    close(v_rates.z, -0.25 * t / (cycles * dt), 1e-7, "straight down");
}

#[test]
fn a_blended_corner_records_the_sum_of_both_moves_rates() {
    let mut c = ur5();
    let zone = MoveOptions {
        zone: Some(0.05),
        ..Default::default()
    };
    c.move_ptp(
        &Target::Joints(vec![0.8, -1.7, 1.7, -1.4, -1.4, 0.2]),
        &zone,
    )
    .unwrap();
    c.move_ptp(
        &Target::Joints(vec![1.2, -1.5, 1.5, -1.2, -1.2, 0.4]),
        &MoveOptions::default(),
    )
    .unwrap();
    let r = c.recorded();
    let dt = c.interpolation_cycle();
    let q: Vec<Vec<Real>> = r.iter().map(|s| s.q.clone()).collect();
    // It rounded the corner: never at rest between the start and the end.
    assert!(r[1..r.len() - 1]
        .iter()
        .all(|s| s.qd.iter().any(|v| v.abs() > 1e-6)));
    let mut checked = 0;
    for k in 1..r.len() - 1 {
        let smooth = (0..6).all(|i| (r[k - 1].qdd[i] - r[k + 1].qdd[i]).abs() < 1e-9);
        if !smooth {
            continue;
        }
        for i in 0..6 {
            let (v, _) = differences(&q, k, i, dt);
            close(r[k].qd[i], v, 1e-9, &format!("joint {i} cycle {k}"));
        }
        checked += 1;
    }
    assert!(checked > r.len() / 2, "{checked} of {}", r.len());
}
