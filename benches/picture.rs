//! The picture benchmark. (1) A robot drawing: the UR5 with its gripper in the example cell
//! (`scripts/cell.scene.toml`), iso view, as SVG and as PNG (target ≤ 50 ms), beside the
//! adapter alone (FK and the scene's plain data) in the same run. (2) The joint plot of an
//! hour-long recording: the one-hour program of `benches/controller.rs` recorded in memory
//! (900 000 cycles of 6 joints), turned into series and plotted as SVG (target ≤ 2 s), beside
//! the yardstick every peak-keeping plot must pay: one min/max pass over each of the 18
//! series.
//!
//! Run: `cargo bench --bench picture`.

#[path = "hour_program.rs"]
mod hour_program;

use criterion::{criterion_group, criterion_main, Criterion};
use robosim::controller::Controller;
use robosim::model::load_robot;
use robosim::picture::{draw_robot, encode, plot_joints, DrawOptions, Format, View};
use std::hint::black_box;
use std::path::Path;

fn repo(p: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn drawing(c: &mut Criterion) {
    let model = load_robot(&repo("robots/ur5_gripper.toml")).expect("ur5_gripper");
    let world = robosim::world::load_scene(&repo("scripts/cell.scene.toml")).expect("cell");
    let ctl = Controller::new(model.clone());
    let q = model.default_configuration();
    let scene = || {
        robosim::depict::robot_scene(
            &model,
            &q,
            &model.tool,
            ctl.checker().shapes(),
            Some(&world),
            &[],
        )
        .expect("fk")
    };
    let opts = DrawOptions {
        view: View::Iso,
        ..DrawOptions::default()
    };
    let mut g = c.benchmark_group("robot drawing");
    g.bench_function("adapter only (FK, shapes, cell)", |b| {
        b.iter(|| black_box(scene()))
    });
    g.bench_function("SVG", |b| {
        b.iter(|| black_box(encode(&draw_robot(&scene(), &opts), Format::Svg).unwrap()))
    });
    g.bench_function("PNG", |b| {
        b.iter(|| black_box(encode(&draw_robot(&scene(), &opts), Format::Png).unwrap()))
    });
    g.finish();
}

fn hour_plot(c: &mut Criterion) {
    let model = load_robot(&repo("robots/ur5.toml")).expect("ur5");
    let mut ctl = Controller::new(model.clone());
    ctl.set_recording(true);
    hour_program::program(&mut ctl, 3600.0);
    let samples = ctl.recorded().to_vec();
    assert!(samples.len() >= 900_000, "{} cycles", samples.len());
    let traj =
        robosim::depict::trajectory_of_samples(&model, &samples, &ctl.base(), &[], "one hour");
    let mut g = c.benchmark_group("hour-long joint plot");
    g.sample_size(10);
    g.bench_function("yardstick: min/max of every series", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for j in &traj.joints {
                for s in [&j.position, &j.velocity, &j.acceleration] {
                    let (lo, hi) = s
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                            (a.min(*v), b.max(*v))
                        });
                    acc += hi - lo;
                }
            }
            black_box(acc)
        })
    });
    g.bench_function("series from the samples + plot + SVG", |b| {
        b.iter(|| {
            let t = robosim::depict::trajectory_of_samples(
                &model,
                &samples,
                &ctl.base(),
                &[],
                "one hour",
            );
            black_box(encode(&plot_joints(&t).unwrap(), Format::Svg).unwrap())
        })
    });
    g.bench_function("plot + SVG", |b| {
        b.iter(|| black_box(encode(&plot_joints(&traj).unwrap(), Format::Svg).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, drawing, hour_plot);
criterion_main!(benches);
