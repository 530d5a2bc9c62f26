//! robosim: a teach-in industrial robot controller simulator, programmed in Rhai.
//!
//! | module         | what it does                                                         |
//! |----------------|----------------------------------------------------------------------|
//! | [`math`]       | rotations, quaternions, Euler angles, poses, frame trees (f64, SI)   |
//! | [`geometry`]   | plain shapes in metres (the one shape type) and STL/OBJ mesh reading |
//! | [`model`]      | immutable robot models: joint tables, DH rows, limits, robot files   |
//! | [`kinematics`] | FK, Jacobians, IK, singularities, workspaces over `(model, data, q)` |
//! | [`motion`]     | time profiles (trapezoid, S-curve, quintic) and LIN/CIRC paths       |
//! | [`world`]      | the robot cell: scene files, link capsules, collision queries (parry3d) |
//! | [`controller`] | the teach-in controller: moves, zones, taught points, cycle observers  |
//! | [`cell`]       | several robots on one clock: signals, devices, triggers, barriers, zones |
//! | [`export`]     | executed programs written as robot languages and read back (above `cell`) |
//! | [`log`]        | MCAP recording and the live Foxglove view, info, CSV export, recovery, samples (the only layer naming mcap and the Foxglove SDK) |
//! | [`record`]     | the controller observer that feeds recordings and the live view (FK of every frame, pacing) |
//! | [`picture`]    | headless SVG/PNG drawings and plots from plain data (the only layer naming tiny-skia) |
//! | [`depict`]     | robots, cells and trajectories turned into `picture`'s plain data     |
//! | [`script`]     | the sandboxed Rhai engine and its bindings (the only layer naming rhai) |
//! | [`repl`]       | `robosim repl`, the teach-in REPL (the only layer naming rustyline)  |
//! | [`cli`]        | the `robosim` command line                                           |
//! | [`files`]      | which files a script or data file may reach, size caps, safe outputs |
//! | [`interrupt`]  | the process-wide stop request (Ctrl-C) long computations check       |
//! | [`fuzz`]       | the in-process fuzzer of every reader and the script API (dev tool)  |
//!
//! Dependencies point downwards: `math` ← `geometry` ← `model` ← `kinematics` ← `script` ← `cli`;
//! `cell` owns controllers and sits between `controller` (which knows one robot) and `script`;
//! `motion` uses `math` only (plain math on time and paths); `log` sees plain data (`math`
//! types) only, and `record` connects it to the `controller`.
//! Nothing below `cli` prints or reads the terminal.

pub mod cell;
pub mod controller;
pub mod depict;
pub mod export;
pub mod files;
pub mod fuzz;
pub mod geometry;
pub mod interrupt;
pub mod kinematics;
pub mod log;
pub mod math;
pub mod model;
pub mod motion;
pub mod picture;
pub mod record;
pub mod repl;
pub mod script;
pub mod world;
