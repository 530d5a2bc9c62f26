//! The collision benchmark. (1) One full check of the UR5 (six link capsules against a
//! 100-obstacle cell through the BVH, plus self-collision) beside a brute-force loop over all
//! pairs in the same run (target ≤ 4 µs per check). (2) The 1-hour controller program of
//! `benches/controller.rs` with collision checks on against the same cell (target ≥ 1000×
//! real time). (3) The full check of `robots/ur5_gripper.toml` (explicit wrist cylinder and
//! three gripper shapes on the tool) against the same cell, for the cost of explicit shapes.
//!
//! Run: `cargo bench --bench world`.

#[path = "hour_program.rs"]
mod hour_program;
use hour_program::program;

use criterion::{criterion_group, criterion_main, Criterion};
use robosim::controller::Controller;
use robosim::geometry::Shape;
use robosim::math::{pose_from_parts, rot_z, translation, Real, Vec3};
use robosim::model::{load_robot, RobotModel};
use robosim::world::{Checker, Object, World};
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

const HOUR: f64 = 3600.0;
use hour_program::WORK;

fn ur5() -> RobotModel {
    load_robot(&Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/ur5.toml")).expect("ur5")
}

fn ur5_gripper() -> RobotModel {
    load_robot(&Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/ur5_gripper.toml"))
        .expect("ur5_gripper")
}

/// 100 obstacles: 60 boxes and cylinders on a ring of radius 1.1 m (just beyond the arm's
/// reach) at three heights, and a 6 × 7 grid of 40 small boxes on the floor 0.3 m below the
/// base, under the arm's working area.
fn cell() -> World {
    let mut w = World::new();
    for k in 0..60 {
        let a = k as Real / 60.0 * std::f64::consts::TAU;
        let z = [0.0, 0.4, 0.8][k % 3];
        let shape = if k % 2 == 0 {
            Shape::Box {
                size: Vec3::new(0.08, 0.08, 0.3),
            }
        } else {
            Shape::Cylinder {
                radius: 0.04,
                height: 0.3,
            }
        };
        w.add(Object {
            name: format!("ring{k}"),
            shape,
            frame: "world".into(),
            world_from_object: pose_from_parts(
                rot_z(a),
                Vec3::new(1.1 * a.cos(), 1.1 * a.sin(), z),
            ),
        })
        .unwrap();
    }
    for k in 0..40 {
        let (i, j) = (k % 8, k / 8);
        w.add(Object {
            name: format!("floor{k}"),
            shape: Shape::Box {
                size: Vec3::new(0.05, 0.05, 0.05),
            },
            frame: "world".into(),
            world_from_object: translation(-0.8 + 0.2 * i as Real, -0.4 + 0.2 * j as Real, -0.3),
        })
        .unwrap();
    }
    assert_eq!(w.len(), 100);
    w
}

fn bench_world(c: &mut Criterion) {
    let model = ur5();
    let mut world = cell();
    let mut checker = Checker::new(&model);
    let tool = model.tool;
    assert!(checker
        .check(&model, &mut world, &WORK, &tool, 0.0)
        .unwrap()
        .is_none());

    // Both figures once outside criterion's loop, so the note can quote them.
    let n = 200_000;
    let t = Instant::now();
    for _ in 0..n {
        black_box(
            checker
                .check(&model, &mut world, black_box(&WORK), &tool, 0.0)
                .unwrap(),
        );
    }
    let bvh = t.elapsed().as_secs_f64() / n as f64;
    let t = Instant::now();
    for _ in 0..n / 10 {
        checker
            .place(&model, &mut world, black_box(&WORK), &tool)
            .unwrap();
        black_box(checker.any_contact_brute_force(&world, 0.0));
    }
    let brute = t.elapsed().as_secs_f64() / (n / 10) as f64;
    eprintln!(
        "one full check, UR5 vs 100 obstacles + self-collision: BVH {:.2} µs, brute force {:.2} µs",
        bvh * 1e6,
        brute * 1e6
    );

    let mut group = c.benchmark_group("world");
    group.bench_function("full_check_ur5_100_obstacles_bvh", |b| {
        b.iter(|| {
            checker
                .check(&model, &mut world, black_box(&WORK), &tool, 0.0)
                .unwrap()
        })
    });
    group.bench_function("full_check_ur5_100_obstacles_brute_force", |b| {
        b.iter(|| {
            checker
                .place(&model, &mut world, black_box(&WORK), &tool)
                .unwrap();
            checker.any_contact_brute_force(&world, 0.0)
        })
    });
    let gripper = ur5_gripper();
    let mut gripper_checker = Checker::new(&gripper);
    let gripper_tool = gripper.tool;
    assert_eq!(gripper_checker.shapes().len(), 9);
    assert!(gripper_checker
        .check(&gripper, &mut world, &WORK, &gripper_tool, 0.0)
        .unwrap()
        .is_none());
    group.bench_function("full_check_ur5_gripper_100_obstacles_bvh", |b| {
        b.iter(|| {
            gripper_checker
                .check(&gripper, &mut world, black_box(&WORK), &gripper_tool, 0.0)
                .unwrap()
        })
    });
    group.finish();

    let mut ctl = Controller::new(ur5());
    ctl.set_world(Some(cell())).unwrap();
    let start = Instant::now();
    let moves = program(&mut ctl, HOUR);
    let wall = start.elapsed().as_secs_f64();
    eprintln!(
        "one hour program with collision checks (100 obstacles): {moves} moves, {:.0} s of robot time in {wall:.3} s wall clock = {:.0}× real time",
        ctl.time(),
        ctl.time() / wall
    );
    let mut group = c.benchmark_group("controller_with_cell");
    group.sample_size(10);
    group.bench_function("one_hour_program_ur5_100_obstacles", |b| {
        b.iter(|| {
            let mut ctl = Controller::new(ur5());
            ctl.set_world(Some(cell())).unwrap();
            program(&mut ctl, HOUR)
        })
    });
    group.finish();
}

criterion_group!(benches, bench_world);
criterion_main!(benches);
