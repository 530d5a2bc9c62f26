//! The controller benchmarks' program, shared by `benches/controller.rs`, `benches/world.rs`
//! and `benches/cell.rs`: a loop of LIN (10 mm zones), CIRC and PTP moves on the UR5.

use robosim::controller::{Controller, MoveOptions, Target};
use robosim::math::{pose_from_parts, Vec3};

/// The UR5 working pose the program starts from (elbow bent, tool down).
pub const WORK: [f64; 6] = [0.3, -1.9, 1.9, -1.57, -1.57, 0.0];

/// What runs the program: a controller on its own, or one robot of a cell (whose clock
/// must run after each command: `settle`).
#[allow(dead_code)]
pub trait Drive {
    fn controller(&mut self) -> &mut Controller;
    fn settle(&mut self);
}

impl Drive for Controller {
    fn controller(&mut self) -> &mut Controller {
        self
    }
    fn settle(&mut self) {}
}

/// Runs the program until `seconds` of robot time have passed; returns the moves made.
pub fn program(c: &mut Controller, seconds: f64) -> usize {
    program_with(c, seconds)
}

/// [`program`] on anything that drives a controller.
pub fn program_with(d: &mut impl Drive, seconds: f64) -> usize {
    let other = [-0.4, -1.6, 1.5, -1.4, -1.57, 0.6];
    d.controller()
        .move_joints(&WORK, &MoveOptions::default())
        .expect("reachable");
    d.settle();
    let p0 = d.controller().tcp();
    let at = |dx: f64, dy: f64, dz: f64| Target::Pose {
        pose: pose_from_parts(p0.rotation, p0.translation.vector + Vec3::new(dx, dy, dz)),
        config: None,
    };
    let zone = MoveOptions {
        zone: Some(0.01),
        ..Default::default()
    };
    let exact = MoveOptions::default();
    let mut moves = 1;
    while d.controller().time() < seconds {
        d.controller()
            .move_lin(&at(0.0, 0.0, 0.1), &zone)
            .expect("lin up");
        d.settle();
        d.controller()
            .move_lin(&at(-0.1, 0.0, 0.1), &zone)
            .expect("lin across");
        d.settle();
        d.controller()
            .move_circ(&at(-0.15, 0.05, 0.1), &at(-0.1, 0.1, 0.1), &zone)
            .expect("circ");
        d.settle();
        d.controller()
            .move_lin(&at(0.0, 0.1, 0.0), &exact)
            .expect("lin back");
        d.settle();
        d.controller().move_joints(&other, &zone).expect("ptp away");
        d.settle();
        d.controller().move_joints(&WORK, &exact).expect("ptp back");
        d.settle();
        moves += 6;
    }
    d.controller().flush().expect("flush");
    d.settle();
    moves
}
