//! URDF benchmarks, in one run:
//!
//! * Loading: the UR5 URDF fixture (tests/fixtures/urdf, ROS-Industrial's `ur5_robot.urdf`,
//!   12.6 KB) from disk into a robot model without meshes (`LoadOptions::kinematics_only`,
//!   what `fk`/`ik`/`jacobian` use; target ≤ 5 ms), with its collision meshes (7 binary STL,
//!   267 KB), and the yardstick `robots/ur5.toml` (the same robot as a joint table).
//! * FK, IK and the Jacobian of the loaded URDF model against the same robot from TOML
//!   (`robots/ur5.toml`, the same `RobotModel` type; the two differ only by a constant base
//!   row): the target is the same speed, ratio ≈ 1. Also the Panda (numeric IK).
//!
//! Configurations: 64 in-limit ones (fixed-seed LCG), the same joint values for both models;
//! IK targets: FK of each model at those configurations.
//!
//! Run: `cargo bench --bench urdf -- --warm-up-time 1 --measurement-time 3`.

use criterion::{criterion_group, criterion_main, Criterion};
use robosim::kinematics::ik::{ik_numeric, AnalyticIk, Expand, NumericIkData, NumericIkOptions};
use robosim::kinematics::{jacobian, tcp_pose, JacobianData, JacobianFrame};
use robosim::math::Pose;
use robosim::model::{load_robot, load_robot_file, LoadOptions, RobotModel};
use std::hint::black_box;
use std::path::{Path, PathBuf};

const UR5_URDF: &str =
    "tests/fixtures/urdf/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf";
const PANDA_URDF: &str =
    "tests/fixtures/urdf/example-robot-data/robots/panda_description/urdf/panda.urdf";

fn path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn urdf(rel: &str, tip: &str) -> RobotModel {
    let opts = LoadOptions {
        tip: Some(tip.into()),
        ..LoadOptions::kinematics_only()
    };
    load_robot_file(&path(rel), &opts).unwrap_or_else(|e| panic!("{e}"))
}

fn toml(name: &str) -> RobotModel {
    load_robot(&path(&format!("robots/{name}.toml"))).unwrap_or_else(|e| panic!("{e}"))
}

/// 64 configurations uniform within the limits (Knuth's MMIX LCG, fixed seed).
fn configurations(model: &RobotModel, seed: u64) -> Vec<Vec<f64>> {
    let mut s = seed;
    let mut unit = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..64)
        .map(|_| {
            model
                .joints
                .iter()
                .map(|j| j.limits.min + (j.limits.max - j.limits.min) * unit())
                .collect()
        })
        .collect()
}

fn bench_load(c: &mut Criterion) {
    let mut g = c.benchmark_group("urdf_load");
    let ur5 = path(UR5_URDF);
    let kin = LoadOptions {
        tip: Some("tool0".into()),
        ..LoadOptions::kinematics_only()
    };
    let meshes = LoadOptions {
        visuals: false,
        ..LoadOptions {
            meshes: true,
            ..kin.clone()
        }
    };
    g.bench_function("ur5_urdf_no_meshes", |b| {
        b.iter(|| load_robot_file(black_box(&ur5), &kin).unwrap())
    });
    g.bench_function("ur5_urdf_collision_meshes", |b| {
        b.iter(|| load_robot_file(black_box(&ur5), &meshes).unwrap())
    });
    let toml = path("robots/ur5.toml");
    g.bench_function("ur5_toml", |b| {
        b.iter(|| load_robot(black_box(&toml)).unwrap())
    });
    g.finish();
}

fn bench_kinematics(c: &mut Criterion) {
    let pairs = [
        ("ur5", urdf(UR5_URDF, "tool0"), toml("ur5")),
        ("panda", urdf(PANDA_URDF, "panda_hand_tcp"), toml("panda")),
    ];
    let mut g = c.benchmark_group("urdf_fk_tcp");
    for (name, u, t) in &pairs {
        let qs = configurations(t, 7);
        for (kind, m) in [("urdf", u), ("toml", t)] {
            let mut i = 0;
            g.bench_function(format!("{name}_{kind}"), |b| {
                b.iter(|| {
                    i = (i + 1) % qs.len();
                    tcp_pose(black_box(m), black_box(&qs[i])).unwrap()
                })
            });
        }
    }
    g.finish();

    let mut g = c.benchmark_group("urdf_jacobian");
    for (name, u, t) in &pairs {
        let qs = configurations(t, 8);
        for (kind, m) in [("urdf", u), ("toml", t)] {
            let mut data = JacobianData::new(m);
            let mut i = 0;
            g.bench_function(format!("{name}_{kind}"), |b| {
                b.iter(|| {
                    i = (i + 1) % qs.len();
                    jacobian(m, &mut data, black_box(&qs[i]), JacobianFrame::Base).unwrap();
                    data.j[(0, 0)]
                })
            });
        }
    }
    g.finish();

    let mut g = c.benchmark_group("urdf_ik");
    let (_, u, t) = &pairs[0];
    let qs = configurations(t, 9);
    for (kind, m) in [("urdf", u), ("toml", t)] {
        let solver = AnalyticIk::new(m).unwrap();
        let targets: Vec<Pose> = qs.iter().map(|q| tcp_pose(m, q).unwrap()).collect();
        let mut out = Vec::with_capacity(8);
        let mut i = 0;
        g.bench_function(format!("ur5_analytic_{kind}"), |b| {
            b.iter(|| {
                i = (i + 1) % targets.len();
                solver
                    .solve(m, black_box(&targets[i]), Expand::OnePerBranch, &mut out)
                    .unwrap();
                out.len()
            })
        });
    }
    let (_, u, t) = &pairs[1];
    let qs = configurations(t, 10);
    for (kind, m) in [("urdf", u), ("toml", t)] {
        let targets: Vec<Pose> = qs.iter().map(|q| tcp_pose(m, q).unwrap()).collect();
        let seed = t.default_configuration();
        let mut data = NumericIkData::new(m);
        let opts = NumericIkOptions::default();
        let mut i = 0;
        g.bench_function(format!("panda_numeric_{kind}"), |b| {
            b.iter(|| {
                i = (i + 1) % targets.len();
                ik_numeric(m, &mut data, black_box(&targets[i]), &seed, &opts)
                    .unwrap()
                    .iterations
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_load, bench_kinematics);
criterion_main!(benches);
