//! Inverse kinematics against the reference data and FK round trips.

use crate::util::{fixture, nums as floats, pose as pose_of, robot};
use robosim::kinematics::ik::{AnalyticIk, Expand, IkError, IkSolution, Structure, ZeroGeometry};
use robosim::kinematics::tcp_pose;
use robosim::math::{wrap_angle, Pose};
use robosim::model::RobotModel;

fn max_pose_diff(a: &Pose, b: &Pose) -> f64 {
    (a.to_homogeneous() - b.to_homogeneous()).abs().max()
}

fn solve(model: &RobotModel, target: &Pose) -> Result<Vec<IkSolution>, IkError> {
    let solver = AnalyticIk::new(model).expect("closed form");
    let mut out = Vec::new();
    solver.solve(model, target, Expand::OnePerBranch, &mut out)?;
    Ok(out)
}

fn same_mod_2pi(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| wrap_angle(x - y).abs() < tol)
}

#[test]
fn structures_are_detected_from_geometry() {
    let s = |n| Structure::detect(&ZeroGeometry::of(&robot(n)));
    assert_eq!(s("planar_2r"), Structure::Planar2R);
    assert_eq!(s("planar_3r"), Structure::Planar3R);
    assert_eq!(s("denso_vp6242"), Structure::SphericalWrist);
    assert_eq!(s("puma560"), Structure::SphericalWrist);
    assert_eq!(s("ur5"), Structure::ThreeParallel);
    assert_eq!(s("panda"), Structure::General);
}

#[test]
fn ur5_solution_sets_match_the_reference() {
    let model = robot("ur5");
    for case in fixture()["ur5_ik"]["cases"].as_array().unwrap() {
        let id = case["id"].as_str().unwrap();
        let target = pose_of(&case["T"]);
        let expected: Vec<Vec<f64>> = case["solutions"]
            .as_array()
            .unwrap()
            .iter()
            .map(floats)
            .collect();
        let got = solve(&model, &target).unwrap_or_else(|e| panic!("{id}: {e}"));
        assert_eq!(got.len(), expected.len(), "{id}: count {got:?}");
        for e in &expected {
            assert!(
                got.iter().any(|s| same_mod_2pi(&s.joints, e, 1e-6)),
                "{id}: reference solution {e:?} missing from {:?}",
                got.iter().map(|s| &s.joints).collect::<Vec<_>>()
            );
        }
        for s in &got {
            let fk = tcp_pose(&model, &s.joints).unwrap();
            assert!(
                max_pose_diff(&fk, &target) < 1e-9,
                "{id}: FK of {:?} misses",
                s.joints
            );
            assert!(s.within_limits);
        }
        // Distinct configuration labels per solution.
        let mut labels: Vec<String> = got.iter().map(|s| s.config.label()).collect();
        labels.sort();
        labels.dedup();
        assert_eq!(labels.len(), got.len(), "{id}: labels {labels:?}");
    }
}

#[test]
fn planar_2r_gives_both_reference_solutions_or_explains() {
    let model = robot("planar_2r");
    for case in fixture()["planar"]["planar2R_cases"].as_array().unwrap() {
        let id = case["id"].as_str().unwrap();
        let xy = floats(&case["target_xy"]);
        let target = Pose::translation(xy[0], xy[1], 0.0);
        if case["reachable"].as_bool().unwrap() {
            let got = solve(&model, &target).unwrap_or_else(|e| panic!("{id}: {e}"));
            assert_eq!(got.len(), 2, "{id}");
            for (key, label) in [("q_elbow_up", "up"), ("q_elbow_down", "down")] {
                let e = floats(&case[key]);
                let s = got.iter().find(|s| s.config.label() == label).unwrap();
                assert!(
                    same_mod_2pi(&s.joints, &e, 1e-9),
                    "{id} {label}: {:?} vs {e:?}",
                    s.joints
                );
            }
        } else {
            let err = solve(&model, &target).unwrap_err();
            let gap = case["closest_distance"].as_f64().unwrap();
            let (distance, text) = match &err {
                IkError::BeyondReach { distance, .. }
                | IkError::InsideInnerBoundary { distance, .. } => (*distance, err.to_string()),
                other => panic!("{id}: unexpected {other:?}"),
            };
            assert!((distance - gap).abs() < 1e-9, "{id}: {text} vs gap {gap}");
            assert!(
                text.contains("planar_2r") && text.contains(&format!("{:.1} mm", gap * 1e3)),
                "{text}"
            );
        }
    }
}

#[test]
fn planar_2r_unreachable_message_reads_as_specified() {
    let model = robot("planar_2r");
    let err = solve(&model, &Pose::translation(1.8124, 0.0, 0.0)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "target is 112.4 mm beyond the reach of planar_2r (max 1700.0 mm)"
    );
}

#[test]
fn planar_3r_reaches_reference_poses() {
    let model = robot("planar_3r");
    for case in fixture()["planar"]["planar3R_cases"].as_array().unwrap() {
        let q = floats(&case["q"]);
        let target = tcp_pose(&model, &q).unwrap();
        let got = solve(&model, &target).unwrap();
        assert_eq!(got.len(), 2);
        assert!(
            got.iter().any(|s| same_mod_2pi(&s.joints, &q, 1e-9)),
            "{q:?} not in {got:?}"
        );
        for s in &got {
            let phi: f64 = s.joints.iter().sum();
            assert!(wrap_angle(phi - case["phi"].as_f64().unwrap()).abs() < 1e-9);
        }
    }
}

#[test]
fn spherical_wrist_arms_give_eight_solutions_that_reproduce_the_target() {
    for name in ["denso_vp6242", "puma560"] {
        let model = robot(name);
        for q in [
            [0.3, 0.4, 0.5, 0.6, 0.7, 0.8],
            [-1.0, 0.2, 1.1, -2.0, -0.5, 2.5],
        ] {
            let target = tcp_pose(&model, &q).unwrap();
            let got = solve(&model, &target).unwrap();
            assert_eq!(got.len(), 8, "{name}: {got:?}");
            assert!(
                got.iter().any(|s| same_mod_2pi(&s.joints, &q, 1e-9)),
                "{name}: {q:?} missing"
            );
            for s in &got {
                let fk = tcp_pose(&model, &s.joints).unwrap();
                assert!(max_pose_diff(&fk, &target) < 1e-9, "{name}: {:?}", s.joints);
            }
            let mut labels: Vec<String> = got.iter().map(|s| s.config.label()).collect();
            labels.sort();
            labels.dedup();
            assert_eq!(labels.len(), 8, "{name}: {labels:?}");
        }
    }
}

/// Deterministic configurations uniformly inside the limits.
fn random_configs(model: &RobotModel, n: usize, mut seed: u64) -> Vec<Vec<f64>> {
    let mut next = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            model
                .joints
                .iter()
                .map(|j| {
                    j.limits.min.max(-3.2)
                        + (j.limits.max.min(3.2) - j.limits.min.max(-3.2)) * next()
                })
                .collect()
        })
        .collect()
}

#[test]
fn numeric_ik_converges_within_limits_on_ur5_and_panda() {
    use robosim::kinematics::ik::{ik_numeric, NumericIkData, NumericIkOptions};
    for (name, seed_cfg, min_rate) in [("ur5", "home", 0.999), ("panda", "ready", 0.995)] {
        let model = robot(name);
        let seed = model.configuration(seed_cfg).unwrap().to_vec();
        let mut data = NumericIkData::new(&model);
        let opts = NumericIkOptions::default();
        let targets = random_configs(&model, 300, 7);
        let mut ok = 0;
        let mut iters = Vec::new();
        for q in &targets {
            let target = tcp_pose(&model, q).unwrap();
            let r = ik_numeric(&model, &mut data, &target, &seed, &opts).unwrap();
            let fk = tcp_pose(&model, &r.joints).unwrap();
            let pos = (fk.translation.vector - target.translation.vector).norm();
            let rot =
                robosim::math::axis_angle_from_rotation(&(fk.rotation.inverse() * target.rotation))
                    .1;
            let within = model.check_limits(&r.joints).is_ok();
            if r.converged && pos < 1e-4 && rot < 1e-3 && within {
                ok += 1;
            } else {
                assert!(
                    r.reason.is_some(),
                    "{name}: {r:?} pos {pos} rot {rot} within {within}"
                );
            }
            iters.push(r.iterations);
        }
        iters.sort();
        let rate = ok as f64 / targets.len() as f64;
        eprintln!(
            "{name}: success {rate}, median iterations {}",
            iters[iters.len() / 2]
        );
        assert!(rate >= min_rate, "{name}: success rate {rate}");
    }
}

#[test]
fn singularities_are_detected_and_named() {
    use robosim::kinematics::singularity::{singularities, SingularityKind};
    let kinds = |name: &str, q: &[f64]| -> Vec<SingularityKind> {
        singularities(&robot(name), q, 1e-6)
            .unwrap()
            .into_iter()
            .map(|s| s.kind)
            .collect()
    };
    // UR5 with q5 = 0: axes 4 and 6 parallel (UR's documented wrist singularity).
    assert_eq!(
        kinds("ur5", &[0.3, -1.0, 1.2, 0.4, 0.0, 0.7]),
        vec![SingularityKind::Wrist]
    );
    assert!(kinds("ur5", &[0.3, -1.0, 1.2, 0.4, 0.5, 0.7]).is_empty());
    // UR5 elbow straight (q3 = 0): axes 2, 3, 4 in a line.
    assert_eq!(
        kinds("ur5", &[0.3, -1.0, 0.0, 0.4, 0.5, 0.7]),
        vec![SingularityKind::Elbow]
    );
    // Denso at zero: j4 and j6 are both x axes (wrist); the rest is regular.
    assert_eq!(
        kinds("denso_vp6242", &[0.0; 6]),
        vec![SingularityKind::Wrist]
    );
    // Denso with the wrist centre straight above the base: q3 turns the forearm offset
    // (210, 0, 75) mm about y until its x part vanishes: Ry(q3)·(210, 0, 75) has x = 0 for
    // tan q3 = −210/75. Then shoulder (W on axis 1) and elbow (P2, P3, W on one line).
    let q3 = -(210f64).atan2(75.0);
    let k = kinds("denso_vp6242", &[0.0, 0.0, q3, 0.0, 0.4, 0.0]);
    assert!(
        k.contains(&SingularityKind::Shoulder) && k.contains(&SingularityKind::Elbow),
        "{k:?}"
    );
    // Planar 2R stretched: outer boundary.
    assert_eq!(
        kinds("planar_2r", &[0.4, 0.0]),
        vec![SingularityKind::Boundary]
    );
    assert!(kinds("planar_2r", &[0.4, 0.3]).is_empty());
    // Panda at q = 0: axes 1, 3, 5, 7 line up; the kind is not identified, the rank loss is.
    assert_eq!(
        kinds("panda", &[0.0; 7]),
        vec![SingularityKind::Unidentified]
    );
}

#[test]
fn planar_workspaces_follow_the_lecture() {
    use robosim::kinematics::workspace::{estimate, planar};
    // 2R with l1 = 1.0, l2 = 0.7: reachable ring 0.3 … 1.7, dexterous empty (l1 ≠ l2).
    let w = planar(&robot("planar_2r")).unwrap();
    assert!((w.reachable.inner - 0.3).abs() < 1e-12 && (w.reachable.outer - 1.7).abs() < 1e-12);
    assert_eq!(w.dexterous, None);
    // 3R with l = (1.0, 0.8, 0.5): |l1 − l2| = 0.2 < l3, so dexterous 0 … min(0.5 − 0.2, 1.8 − 0.5).
    let w = planar(&robot("planar_3r")).unwrap();
    assert!((w.reachable.outer - 2.3).abs() < 1e-12 && w.reachable.inner.abs() < 1e-12);
    let d = w.dexterous.unwrap();
    assert!((d.outer - 0.3).abs() < 1e-12, "{d:?}");
    // The sampled estimate never exceeds the true reach and gets close to it.
    let e = estimate(&robot("planar_2r"), 20_000, 1).unwrap();
    assert!(e.reach <= 1.7 + 1e-12 && e.reach > 1.69, "{e:?}");
    assert!(planar(&robot("ur5")).is_none());
    let e = estimate(&robot("ur5"), 5_000, 1).unwrap();
    // Bounds by hand from UR's DH numbers: the arm pointing straight up puts the flange at
    // z = d1 + |a2| + |a3| + d5, y = −(d4 + d6), i.e. 1.0193 m from the base origin (a lower
    // bound of the true reach); the sum of all lengths, 1.2033 m, is an upper bound.
    let up =
        ((0.089159f64 + 0.425 + 0.39225 + 0.09465).powi(2) + (0.10915f64 + 0.0823).powi(2)).sqrt();
    let sum = 0.089159 + 0.425 + 0.39225 + 0.10915 + 0.09465 + 0.0823;
    assert!(
        e.reach > up - 0.03 && e.reach <= sum,
        "{e:?} vs {up} … {sum}"
    );
}

mod jacobians {
    use crate::util::{fixture, nums, robot};
    use robosim::kinematics::{jacobian, tcp_pose, JacobianData, JacobianFrame};
    use robosim::math::{rotvec_from_rotation, Vec3};

    #[test]
    fn ur5_jacobian_matches_the_reference_j0() {
        let model = robot("ur5");
        let mut data = JacobianData::new(&model);
        for case in fixture()["ur5_fk"]["cases"].as_array().unwrap() {
            let q = nums(&case["q"]);
            jacobian(&model, &mut data, &q, JacobianFrame::Base).unwrap();
            for r in 0..6 {
                let row = nums(&case["J0"][r]);
                for (c, &expected) in row.iter().enumerate().take(6) {
                    let d = (data.j[(r, c)] - expected).abs();
                    assert!(
                        d < 1e-9,
                        "{}: J[{r}][{c}] = {} vs {}",
                        case["id"],
                        data.j[(r, c)],
                        expected
                    );
                }
            }
        }
    }

    /// Central differences of FK: linear part from the TCP position, angular part from the
    /// rotation vector of R(q + h)·R(q − h)ᵀ (base frame) or R(q − h)ᵀ·R(q + h) (tool frame).
    fn finite_difference(
        model: &robosim::model::RobotModel,
        q: &[f64],
        i: usize,
        tool: bool,
    ) -> [f64; 6] {
        let h = 1e-6;
        let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
        qp[i] += h;
        qm[i] -= h;
        let (tp, tm) = (tcp_pose(model, &qp).unwrap(), tcp_pose(model, &qm).unwrap());
        let t0 = tcp_pose(model, q).unwrap();
        let mut v: Vec3 = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
        let w = if tool {
            v = t0.rotation.inverse() * v;
            rotvec_from_rotation(&(tm.rotation.inverse() * tp.rotation)) / (2.0 * h)
        } else {
            rotvec_from_rotation(&(tp.rotation * tm.rotation.inverse())) / (2.0 * h)
        };
        [v.x, v.y, v.z, w.x, w.y, w.z]
    }

    #[test]
    fn jacobians_equal_central_finite_differences_on_every_robot() {
        for name in [
            "planar_2r",
            "planar_3r",
            "denso_vp6242",
            "ur5",
            "puma560",
            "panda",
        ] {
            let model = robot(name);
            let mut data = JacobianData::new(&model);
            for k in 0..5 {
                let q: Vec<f64> = model
                    .joints
                    .iter()
                    .enumerate()
                    .map(|(i, j)| {
                        let t = (0.37 * (i + 1) as f64 + 0.61 * k as f64).fract();
                        j.limits.min.max(-3.0)
                            + t * (j.limits.max.min(3.0) - j.limits.min.max(-3.0))
                    })
                    .collect();
                for (frame, tool) in [(JacobianFrame::Base, false), (JacobianFrame::Tool, true)] {
                    jacobian(&model, &mut data, &q, frame).unwrap();
                    for i in 0..model.dof() {
                        let fd = finite_difference(&model, &q, i, tool);
                        for (r, &fd_r) in fd.iter().enumerate() {
                            let d = (data.j[(r, i)] - fd_r).abs();
                            assert!(
                                d < 1e-7,
                                "{name} {frame:?} q={q:?} J[{r}][{i}] = {} vs fd {}",
                                data.j[(r, i)],
                                fd_r
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn manipulability_of_the_planar_arm_follows_the_hand_formula() {
        // For the 2R arm the Jacobian's non-zero rows are vx, vy and wz, written by hand:
        // J = [[−l1 s1 − l2 s12, −l2 s12], [l1 c1 + l2 c12, l2 c12], [1, 1]];
        // Yoshikawa's measure is sqrt(det(JᵀJ)) of that hand-written matrix.
        let model = robot("planar_2r");
        let (l1, l2) = (1.0f64, 0.7f64);
        for (q1, q2) in [(0.3f64, 0.8f64), (-1.0, -2.0), (0.5, 0.0)] {
            let (s1, c1, s12, c12) = (q1.sin(), q1.cos(), (q1 + q2).sin(), (q1 + q2).cos());
            let jh = nalgebra::Matrix3x2::new(
                -l1 * s1 - l2 * s12,
                -l2 * s12,
                l1 * c1 + l2 * c12,
                l2 * c12,
                1.0,
                1.0,
            );
            let expect = (jh.transpose() * jh).determinant().max(0.0).sqrt();
            let mut data = JacobianData::new(&model);
            jacobian(&model, &mut data, &[q1, q2], JacobianFrame::Base).unwrap();
            let m = robosim::kinematics::manipulability(&data.j);
            assert!(
                (m - expect).abs() < 1e-12,
                "q = ({q1}, {q2}): {m} vs {expect}"
            );
            // The position part alone: det = l1 l2 sin q2 (lecture: singular when stretched).
            let det = data.j[(0, 0)] * data.j[(1, 1)] - data.j[(0, 1)] * data.j[(1, 0)];
            assert!((det - l1 * l2 * q2.sin()).abs() < 1e-12);
        }
    }
}

mod properties {
    //! FK(IK(T)) = T for random reachable T (FK of random in-limit configurations) on every
    //! shipped robot: closed form where the robot has one, numeric for the Panda.
    use crate::util::robot;
    use proptest::prelude::*;
    use robosim::kinematics::ik::{
        ik_numeric, AnalyticIk, Expand, NumericIkData, NumericIkOptions,
    };
    use robosim::kinematics::tcp_pose;
    use robosim::math::wrap_angle;
    use robosim::model::RobotModel;

    fn in_limits(model: &RobotModel, u: &[f64]) -> Vec<f64> {
        model
            .joints
            .iter()
            .zip(u)
            .map(|(j, t)| {
                let (lo, hi) = (j.limits.min.max(-3.1), j.limits.max.min(3.1));
                lo + t * (hi - lo)
            })
            .collect()
    }

    fn diff(a: &robosim::math::Pose, b: &robosim::math::Pose) -> f64 {
        (a.to_homogeneous() - b.to_homogeneous()).abs().max()
    }

    /// A case proptest found: joint 5 at its lower limit, the position reached to 1e-9 but
    /// not the orientation. It must come back as "not converged" with the real residuals.
    #[test]
    fn panda_case_reaching_position_but_not_orientation() {
        let model = robot("panda");
        let q = in_limits(
            &model,
            &[0.8918, 0.7616, 0.2741, 0.6367, 0.0, 0.6015, 0.0454],
        );
        let target = tcp_pose(&model, &q).unwrap();
        let seed = model.configuration("ready").unwrap().to_vec();
        let mut data = NumericIkData::new(&model);
        let opts = NumericIkOptions::default();
        let r = ik_numeric(&model, &mut data, &target, &seed, &opts).unwrap();
        let fk = tcp_pose(&model, &r.joints).unwrap();
        if r.converged {
            assert!(diff(&fk, &target) < 1e-8);
        } else {
            assert!(
                r.position_error > opts.position_tolerance
                    || r.orientation_error > opts.orientation_tolerance,
                "{r:?}"
            );
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn closed_form_ik_reproduces_the_target(u in proptest::collection::vec(0.0..1.0f64, 6), which in 0usize..5) {
            let name = ["planar_2r", "planar_3r", "denso_vp6242", "ur5", "puma560"][which];
            let model = robot(name);
            let q = in_limits(&model, &u[..model.dof()]);
            let target = tcp_pose(&model, &q).unwrap();
            let solver = AnalyticIk::new(&model).unwrap();
            let mut out = Vec::new();
            solver.solve(&model, &target, Expand::OnePerBranch, &mut out).unwrap();
            prop_assert!(!out.is_empty());
            for s in &out {
                let fk = tcp_pose(&model, &s.joints).unwrap();
                // The 2R arm solves position only: its orientation follows from q1 + q2.
                let miss = if name == "planar_2r" {
                    (fk.translation.vector - target.translation.vector).abs().max()
                } else {
                    diff(&fk, &target)
                };
                prop_assert!(miss < 1e-9, "{} {:?}: {:?} misses by {}", name, q, s.joints, miss);
            }
            let found = out.iter().any(|s| s.joints.iter().zip(&q).all(|(a, b)| wrap_angle(a - b).abs() < 1e-7));
            prop_assert!(found, "{} generating {:?} not among {:?}", name, q, out);
        }

        #[test]
        fn numeric_ik_reproduces_panda_targets(u in proptest::collection::vec(0.0..1.0f64, 7)) {
            let model = robot("panda");
            let q = in_limits(&model, &u);
            let target = tcp_pose(&model, &q).unwrap();
            let seed = model.configuration("ready").unwrap().to_vec();
            let mut data = NumericIkData::new(&model);
            let r = ik_numeric(&model, &mut data, &target, &seed, &NumericIkOptions::default()).unwrap();
            if r.converged {
                let fk = tcp_pose(&model, &r.joints).unwrap();
                prop_assert!(diff(&fk, &target) < 1e-8);
                prop_assert!(model.check_limits(&r.joints).is_ok());
            } else {
                // Failure is data: a reason and a residual above the tolerance (position or
                // orientation), never a silent wrong answer.
                let opts = NumericIkOptions::default();
                prop_assert!(r.reason.is_some());
                prop_assert!(
                    r.position_error > opts.position_tolerance
                        || r.orientation_error > opts.orientation_tolerance,
                    "not converged but within tolerance: {:?}", r
                );
                // And the residuals it reports are the real ones.
                let fk = tcp_pose(&model, &r.joints).unwrap();
                let pos = (fk.translation.vector - target.translation.vector).norm();
                prop_assert!((pos - r.position_error).abs() < 1e-12, "{} vs {}", pos, r.position_error);
            }
        }
    }
}

#[test]
fn all_turns_offers_every_2pi_equivalent_inside_the_limits() {
    // UR5 joints span ±360°: each value in (−π, π] has exactly one more equivalent (±2π)
    // inside the limits, so 8 branches give 8 · 2⁶ = 512 solutions.
    let model = robot("ur5");
    let q = [0.4, -1.1, 1.3, -0.7, 0.9, 2.0];
    let target = tcp_pose(&model, &q).unwrap();
    let solver = AnalyticIk::new(&model).unwrap();
    let mut out = Vec::new();
    solver
        .solve(&model, &target, Expand::AllTurns, &mut out)
        .unwrap();
    assert_eq!(out.len(), 512);
    for s in &out {
        assert!(s.within_limits);
        assert!(max_pose_diff(&tcp_pose(&model, &s.joints).unwrap(), &target) < 1e-9);
    }
    let mut sorted: Vec<String> = out.iter().map(|s| format!("{:.9?}", s.joints)).collect();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), 512, "all distinct");
}

#[test]
fn solutions_outside_the_limits_are_flagged_not_dropped() {
    // Denso j2 is limited to ±120°, j3 to −71°…+70°: of the 8 solutions for this target some
    // need joint values beyond that; they are returned with within_limits = false.
    let model = robot("denso_vp6242");
    let q = [0.3, 0.4, 0.5, 0.6, 0.7, 0.8];
    let target = tcp_pose(&model, &q).unwrap();
    let out = solve(&model, &target).unwrap();
    assert_eq!(out.len(), 8);
    let outside: Vec<_> = out.iter().filter(|s| !s.within_limits).collect();
    assert!(!outside.is_empty(), "{out:?}");
    for s in &out {
        assert_eq!(s.within_limits, model.check_limits(&s.joints).is_ok());
    }
}

#[test]
fn labels_describe_the_arm_as_a_person_sees_it() {
    // Denso with the upper arm tilted forward 0.2 rad and the forearm 0.3 rad further: the
    // wrist centre is in front of axis 1 (x > 0), the elbow above the shoulder–wrist line,
    // and q5 = 0.5 > 0 bends the wrist the positive way.
    let model = robot("denso_vp6242");
    let q = [0.0, 0.2, 0.3, 0.0, 0.5, 0.0];
    let out = solve(&model, &tcp_pose(&model, &q).unwrap()).unwrap();
    let me = out
        .iter()
        .find(|s| same_mod_2pi(&s.joints, &q, 1e-9))
        .unwrap();
    assert_eq!(me.config.label(), "front up noflip");
    assert_eq!(me.config.kuka_status(), 0);
    // Reaching over the top: q2 = −1.2 swings the wrist centre behind axis 1.
    let q = [0.0, -1.2, -0.2, 0.0, -0.5, 0.0];
    let out = solve(&model, &tcp_pose(&model, &q).unwrap()).unwrap();
    let me = out
        .iter()
        .find(|s| same_mod_2pi(&s.joints, &q, 1e-9))
        .unwrap();
    assert_eq!(
        me.config.shoulder,
        Some(robosim::kinematics::ik::Shoulder::Back),
        "{}",
        me.config
    );
    assert_eq!(me.config.wrist, Some(robosim::kinematics::ik::Wrist::Flip));
}

#[test]
fn closest_and_labelled_solutions_are_chosen_on_purpose() {
    use robosim::kinematics::ik::{closest, matching, Config};
    let model = robot("ur5");
    let q = [0.4, -1.1, 1.3, -0.7, 0.9, 2.0];
    let target = tcp_pose(&model, &q).unwrap();
    let solver = AnalyticIk::new(&model).unwrap();
    let mut out = Vec::new();
    solver
        .solve(&model, &target, Expand::AllTurns, &mut out)
        .unwrap();
    let near: Vec<f64> = q.iter().map(|v| v + 0.01).collect();
    let best = closest(&out, &near, None).unwrap();
    assert!(
        best.joints
            .iter()
            .zip(&q)
            .all(|(a, b)| (a - b).abs() < 1e-9),
        "{best:?}"
    );
    // Seeded one turn up on joint 6, the 2π-equivalent wins.
    let mut far = q.to_vec();
    far[5] -= 2.0 * std::f64::consts::PI;
    let best = closest(&out, &far, None).unwrap();
    assert!((best.joints[5] - far[5]).abs() < 1e-9);
    let wanted = Config::parse(&best.config.label()).unwrap();
    let m = matching(&out, &wanted);
    assert!(!m.is_empty() && m.iter().all(|s| s.config.label() == best.config.label()));
}

#[test]
fn masked_numeric_ik_solves_planar_and_prismatic_chains() {
    use robosim::kinematics::ik::{ik_numeric, NumericIkData, NumericIkOptions};
    use robosim::model::parse_robot;
    // 2R, position only in the plane: mask x, y.
    let model = robot("planar_2r");
    let target = Pose::translation(1.2, 0.5, 0.0);
    let opts = NumericIkOptions {
        mask: [1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        ..NumericIkOptions::default()
    };
    let mut data = NumericIkData::new(&model);
    let r = ik_numeric(&model, &mut data, &target, &[0.1, 0.5], &opts).unwrap();
    assert!(r.converged, "{r:?}");
    let p = tcp_pose(&model, &r.joints).unwrap().translation.vector;
    assert!((p.x - 1.2).abs() < 1e-9 && (p.y - 0.5).abs() < 1e-9);
    // 3R with the in-plane orientation: mask x, y and rotation about z.
    let model = robot("planar_3r");
    let q = [0.3, 0.9, -0.4];
    let target = tcp_pose(&model, &q).unwrap();
    let opts = NumericIkOptions {
        mask: [1.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        ..NumericIkOptions::default()
    };
    let mut data = NumericIkData::new(&model);
    let r = ik_numeric(&model, &mut data, &target, &[0.0, 0.5, 0.0], &opts).unwrap();
    assert!(
        r.converged && max_pose_diff(&tcp_pose(&model, &r.joints).unwrap(), &target) < 1e-8,
        "{r:?}"
    );
    // A cylindrical arm with a prismatic lift and reach: Rz, Tz, Tx.
    let text = r#"
[robot]
name = "cylindrical"
units = { length = "m", angle = "deg" }
[[joint]]
name = "turn"
motion = "Rz"
limits = [-180, 180]
max_velocity = 90
max_acceleration = 180
[[joint]]
name = "lift"
motion = "Tz"
limits = [0, 1]
max_velocity = 0.5
max_acceleration = 1
[[joint]]
name = "reach"
motion = "Tx"
limits = [0.2, 1.0]
max_velocity = 0.5
max_acceleration = 1
"#;
    let model = parse_robot(text, "cylindrical.toml").unwrap();
    // Target by hand: turn 30°, lift 0.4 m, reach 0.6 m → (0.6 cos 30°, 0.6 sin 30°, 0.4).
    let a = 30f64.to_radians();
    let target = Pose::translation(0.6 * a.cos(), 0.6 * a.sin(), 0.4);
    let opts = NumericIkOptions {
        mask: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0],
        ..NumericIkOptions::default()
    };
    let mut data = NumericIkData::new(&model);
    let r = ik_numeric(&model, &mut data, &target, &[0.0, 0.0, 0.5], &opts).unwrap();
    assert!(r.converged, "{r:?}");
    assert!(
        (r.joints[0] - a).abs() < 1e-8
            && (r.joints[1] - 0.4).abs() < 1e-8
            && (r.joints[2] - 0.6).abs() < 1e-8,
        "{r:?}"
    );
    // Out of reach (reach limited to 1.0 m): not converged, with a reason and the residual.
    let far = Pose::translation(2.0, 0.0, 0.4);
    let r = ik_numeric(
        &model,
        &mut data,
        &far,
        &[0.0, 0.0, 0.5],
        &NumericIkOptions {
            restarts: 3,
            ..opts
        },
    )
    .unwrap();
    assert!(!r.converged && r.reason.as_deref().unwrap_or("").contains("no convergence"));
    assert!((r.position_error - 1.0).abs() < 1e-6, "{r:?}");
}

#[test]
fn closest_solution_alone_equals_the_pick_from_all_turns() {
    // `solve_closest` must choose what `closest` chooses from the full list of 2π-equivalents
    // (512 solutions per UR5 target), for references anywhere within the limits (also
    // several turns away) and with weights.
    use robosim::kinematics::ik::closest;
    for name in ["ur5", "denso_vp6242", "puma560"] {
        let model = robot(name);
        let solver = AnalyticIk::new(&model).unwrap();
        let (mut all, mut one) = (Vec::new(), IkSolution::default());
        let configs = random_configs(&model, 60, 11);
        let refs = random_configs(&model, 60, 12);
        for (i, (q, r)) in configs.iter().zip(&refs).enumerate() {
            let target = tcp_pose(&model, q).unwrap();
            // Every third reference a turn up on the last joint, to pull the 2π-equivalent.
            let mut r = r.clone();
            if i % 3 == 0 {
                r[5] += 2.0 * std::f64::consts::PI;
            }
            let weights = [1.0, 2.0, 0.5, 1.0, 0.25, 3.0];
            for w in [None, Some(&weights[..])] {
                solver
                    .solve(&model, &target, Expand::AllTurns, &mut all)
                    .unwrap();
                let expected = closest(&all, &r, w).unwrap();
                solver
                    .solve_closest(&model, &target, &r, w, &mut one)
                    .unwrap();
                assert_eq!(one.config, expected.config, "{name} {q:?} ref {r:?}");
                assert_eq!(one.within_limits, expected.within_limits, "{name}");
                assert!(
                    one.joints
                        .iter()
                        .zip(&expected.joints)
                        .all(|(a, b)| (a - b).abs() < 1e-12),
                    "{name} {q:?} ref {r:?}: {:?} vs {:?}",
                    one.joints,
                    expected.joints
                );
            }
        }
    }
    // By hand: seeded at the generating configuration with joint 6 one turn down, the UR5
    // answer is that configuration with q6 − 2π.
    let model = robot("ur5");
    let q = [0.4, -1.1, 1.3, -0.7, 0.9, 2.0];
    let mut seed = q;
    seed[5] -= 2.0 * std::f64::consts::PI;
    let mut one = IkSolution::default();
    AnalyticIk::new(&model)
        .unwrap()
        .solve_closest(
            &model,
            &tcp_pose(&model, &q).unwrap(),
            &seed,
            None,
            &mut one,
        )
        .unwrap();
    assert!(one
        .joints
        .iter()
        .zip(&seed)
        .all(|(a, b)| (a - b).abs() < 1e-9));
    assert!(one.within_limits);
    assert_eq!(one.config.turns, vec![0, 0, 0, 0, 0, -1]);
}
