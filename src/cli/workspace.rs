//! `robosim workspace ROBOT [--plane xz|xy] [--cells N] [-o FILE]`: a map of the reachable
//! and dexterous workspace (lecture 3.2.1) in a plane through the robot, with its zero pose
//! drawn on top.
//!
//! **The plane** passes through the TCP of the zero pose: `xz` (the default; `xy` for planar
//! arms, which move in it) at the zero TCP's y, or `xy` at its z. It is divided into N × N
//! square cells (default 100) over the robot's sampled reach around axis 1.
//!
//! **A cell** (its centre p) is
//! * *reachable* if the TCP can be at p with at least one orientation: a closed-form solution
//!   inside the joint limits for one of the sampled orientations whose FK lands on p, or
//!   (robots without a closed form) a converged position-only numeric solution; and also
//!   every cell that one of 100 000 random in-limit configurations puts its TCP in (within
//!   half a cell of the plane);
//! * *dexterous* if every sampled orientation has a solution inside the limits whose FK
//!   reproduces the whole pose (1 µm; rotation matrices equal to 1e-6 in every element).
//!
//! **Orientations**: for a planar arm, 36 turns about its joint axis (10° apart); otherwise 96
//! (32 tool directions spread evenly over the sphere, Fibonacci lattice, × 3 turns about each),
//! 24 for robots solved numerically (to bound the time). Both regions are estimates from
//! below: a position reachable only in an orientation not sampled is missed, so the reachable
//! region's edge can fall short by up to about a cell; the dexterous one means "every sampled
//! orientation". For planar arms the closed-form reachable rings of
//! [`robosim::kinematics::workspace`] are drawn dashed for comparison (not its dexterous ring:
//! for a 3R arm with l3 > |l1 − l2| it gives only the disc r ≤ l3 − |l1 − l2| and misses the
//! ring l3 + |l1 − l2| ≤ r ≤ l1 + l2 − l3, which the sampled map shows).

use anyhow::Context;
use robosim::kinematics::ik::{
    ik_numeric, AnalyticIk, Expand, IkSolution, NumericIkData, NumericIkOptions, ZeroGeometry,
};
use robosim::kinematics::{forward_kinematics, tcp_pose, workspace, FkData};
use robosim::math::{
    pose_from_parts, rot_z, rotation_from_axis_angle, rotation_from_matrix, Mat3, Pose, Real,
    Rotation, Vec3,
};
use robosim::model::{load_robot, RobotModel};
use robosim::picture::{draw_workspace, save, Format, Plane, WorkspaceMap, DEXTEROUS, REACHABLE};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Position and orientation tolerance of a verified solution (m, rad).
const POSE_TOL: Real = 1e-6;
/// Random configurations whose TCP marks cells reachable.
const FK_SAMPLES: usize = 100_000;

pub fn workspace_cmd(
    robot: &str,
    plane: Option<&str>,
    cells: usize,
    output: Option<&Path>,
) -> anyhow::Result<ExitCode> {
    let plane = plane.map(Plane::parse).transpose()?;
    if !(4..=1000).contains(&cells) {
        anyhow::bail!("--cells {cells}: expected 4 to 1000 cells along a side");
    }
    let model = load_robot(&super::robot_path(robot)?)?;
    let planar = workspace::planar(&model);
    let plane = plane.unwrap_or(if planar.is_some() {
        Plane::Xy
    } else {
        Plane::Xz
    });
    let out = output
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(format!("{}-workspace-{}.svg", model.name, plane.name())));
    Format::of_path(&out)?;
    let map = compute(&model, plane, cells)?;
    let canvas = draw_workspace(&map)?;
    save(&canvas, &out)?;
    let count = |c: u8| map.cells.iter().filter(|v| **v >= c).count();
    super::output::outln!(
        "wrote {} ({} cells reachable, {} of them dexterous)",
        out.display(),
        count(REACHABLE),
        count(DEXTEROUS)
    );
    Ok(ExitCode::SUCCESS)
}

/// The zero pose: `zero` if the file names it, else every joint nearest 0 in its limits.
fn zero_of(model: &RobotModel) -> Vec<Real> {
    model
        .configuration("zero")
        .map(<[Real]>::to_vec)
        .unwrap_or_else(|| model.nearest_zero())
}

/// Rotations to try at each cell.
fn orientations(model: &RobotModel, planar: bool, count: usize) -> Vec<Rotation> {
    if planar {
        let g = ZeroGeometry::of(model);
        let axis = g.h.first().copied().unwrap_or_else(Vec3::z);
        return (0..36)
            .filter_map(|k| rotation_from_axis_angle(&axis, k as Real * 10f64.to_radians()).ok())
            .collect();
    }
    let dirs = count / 3;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let mut out = Vec::with_capacity(count);
    for i in 0..dirs {
        let z = 1.0 - 2.0 * (i as Real + 0.5) / dirs as Real;
        let r = (1.0 - z * z).sqrt();
        let d = Vec3::new(
            r * (golden * i as Real).cos(),
            r * (golden * i as Real).sin(),
            z,
        );
        let helper = if d.x.abs() < 0.9 {
            Vec3::x()
        } else {
            Vec3::y()
        };
        let x = (helper - d * d.dot(&helper)).normalize();
        let y = d.cross(&x);
        let Ok(frame) = rotation_from_matrix(&Mat3::from_columns(&[x, y, d])) else {
            continue;
        };
        for k in 0..3 {
            out.push(frame * rot_z(k as Real * 120f64.to_radians()));
        }
    }
    out
}

/// Solves one pose: does a solution inside the limits reproduce the position (and, with
/// `full`, the orientation)?
struct Solver<'a> {
    model: &'a RobotModel,
    analytic: Option<AnalyticIk>,
    out: Vec<IkSolution>,
    fk: FkData,
    numeric: NumericIkData,
    seed: Vec<Real>,
}

impl Solver<'_> {
    fn verified(&mut self, target: &Pose, full: bool) -> anyhow::Result<bool> {
        let Some(ik) = &self.analytic else {
            return self.numeric_solve(target, full);
        };
        if ik
            .solve(self.model, target, Expand::OnePerBranch, &mut self.out)
            .is_err()
        {
            return Ok(false);
        }
        for s in self.out.iter().filter(|s| s.within_limits) {
            forward_kinematics(self.model, &mut self.fk, &s.joints)?;
            let got = &self.fk.world_from_tcp;
            let dp = (got.translation.vector - target.translation.vector).norm();
            if dp <= POSE_TOL
                && (!full
                    || (got.rotation.matrix() - target.rotation.matrix())
                        .abs()
                        .max()
                        <= POSE_TOL)
            {
                return Ok(true);
            }
        }
        Ok(false)
    }

    fn numeric_solve(&mut self, target: &Pose, full: bool) -> anyhow::Result<bool> {
        let opts = NumericIkOptions {
            restarts: 2,
            max_iterations: 40,
            mask: if full {
                [1.0; 6]
            } else {
                [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]
            },
            ..NumericIkOptions::default()
        };
        let r = ik_numeric(self.model, &mut self.numeric, target, &self.seed, &opts)?;
        if r.converged {
            self.seed.clone_from(&r.joints);
        }
        Ok(r.converged)
    }
}

fn compute(model: &RobotModel, plane: Plane, cells: usize) -> anyhow::Result<WorkspaceMap> {
    let planar = workspace::planar(model);
    let zero = zero_of(model);
    let mut fk = FkData::new(model);
    forward_kinematics(model, &mut fk, &zero).context("zero pose")?;
    let zero_tcp = fk.world_from_tcp.translation.vector;
    let offset = match plane {
        Plane::Xz => zero_tcp.y,
        Plane::Xy => zero_tcp.z,
    };
    let mut zero_pose: Vec<Vec3> = vec![model.base.translation.vector];
    zero_pose.extend(fk.world_from_link.iter().map(|p| p.translation.vector));
    zero_pose.push(fk.world_from_flange.translation.vector);
    zero_pose.push(zero_tcp);

    // The grid: a square around axis 1's base point, a little larger than the sampled reach.
    let est = workspace::estimate(model, 20_000, 7)?;
    let g = ZeroGeometry::of(model);
    let centre = g.p.first().copied().unwrap_or_else(Vec3::zeros);
    let (cu, cv) = plane.coords(&centre);
    let half = (est.reach * 1.08).max(0.05);
    let cell = 2.0 * half / cells as Real;
    let origin = (cu - half, cv - half);

    let analytic = AnalyticIk::new(model).ok();
    let numeric = analytic.is_none();
    let rots = orientations(model, planar.is_some(), if numeric { 24 } else { 96 });
    let mut solver = Solver {
        model,
        analytic,
        out: Vec::new(),
        fk: FkData::new(model),
        numeric: NumericIkData::new(model),
        seed: model.default_configuration(),
    };
    let mut grid = vec![0u8; cells * cells];

    // FK samples: every configuration whose TCP lies within half a cell of the plane.
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut q = vec![0.0; model.dof()];
    for _ in 0..FK_SAMPLES {
        for (v, j) in q.iter_mut().zip(&model.joints) {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (state >> 11) as Real / (1u64 << 53) as Real;
            *v = j.limits.min + (j.limits.max - j.limits.min) * u;
        }
        let p = tcp_pose(model, &q)?.translation.vector;
        let off = match plane {
            Plane::Xz => p.y,
            Plane::Xy => p.z,
        };
        if (off - offset).abs() > cell / 2.0 {
            continue;
        }
        let (u, v) = plane.coords(&p);
        let (i, k) = (
            ((u - origin.0) / cell).floor(),
            ((v - origin.1) / cell).floor(),
        );
        if i >= 0.0 && k >= 0.0 && (i as usize) < cells && (k as usize) < cells {
            grid[k as usize * cells + i as usize] = REACHABLE;
        }
    }

    for row in 0..cells {
        for col in 0..cells {
            let u = origin.0 + (col as Real + 0.5) * cell;
            let v = origin.1 + (row as Real + 0.5) * cell;
            let p = plane.point(u, v, offset);
            let slot = &mut grid[row * cells + col];
            if *slot < REACHABLE {
                let mut any = false;
                if numeric {
                    any = solver.verified(&pose_from_parts(Rotation::identity(), p), false)?;
                } else {
                    for r in &rots {
                        if solver.verified(&pose_from_parts(*r, p), false)? {
                            any = true;
                            break;
                        }
                    }
                }
                if !any {
                    continue;
                }
                *slot = REACHABLE;
            }
            let mut all = true;
            for r in &rots {
                if !solver.verified(&pose_from_parts(*r, p), true)? {
                    all = false;
                    break;
                }
            }
            if all {
                *slot = DEXTEROUS;
            }
        }
    }

    // Crop to the cells found and the zero pose, two cells around.
    let (mut c0, mut c1, mut r0, mut r1) = (cells, 0, cells, 0);
    let mut include = |col: isize, row: isize| {
        let col = col.clamp(0, cells as isize - 1) as usize;
        let row = row.clamp(0, cells as isize - 1) as usize;
        c0 = c0.min(col);
        c1 = c1.max(col);
        r0 = r0.min(row);
        r1 = r1.max(row);
    };
    for (k, v) in grid.iter().enumerate() {
        if *v != 0 {
            include((k % cells) as isize, (k / cells) as isize);
        }
    }
    for p in &zero_pose {
        let (u, v) = plane.coords(p);
        include(
            ((u - origin.0) / cell).floor() as isize,
            ((v - origin.1) / cell).floor() as isize,
        );
    }
    let (c0, r0) = (c0.saturating_sub(2), r0.saturating_sub(2));
    let (c1, r1) = ((c1 + 2).min(cells - 1), (r1 + 2).min(cells - 1));
    let (cols, rows) = (c1 - c0 + 1, r1 - r0 + 1);
    let cropped: Vec<u8> = (r0..=r1)
        .flat_map(|r| grid[r * cells + c0..=r * cells + c1].iter().copied())
        .collect();
    let origin = (origin.0 + c0 as Real * cell, origin.1 + r0 as Real * cell);

    let mut rings = Vec::new();
    if let Some(pw) = &planar {
        let (pu, pv) = plane.coords(&centre);
        rings.push((
            (pu, pv),
            pw.reachable.outer,
            "reachable, closed form".to_string(),
        ));
        if pw.reachable.inner > 0.0 {
            rings.push((
                (pu, pv),
                pw.reachable.inner,
                "reachable, closed form".to_string(),
            ));
        }
    }
    let solver_name = if numeric {
        "numeric IK (position only for reachable)"
    } else {
        "closed-form IK"
    };
    Ok(WorkspaceMap {
        robot: model.name.clone(),
        plane,
        offset,
        origin,
        cell,
        cols,
        rows,
        cells: cropped,
        zero_pose,
        rings,
        method: format!(
            "{cells} × {cells} cells of {:.1} mm (cropped); {solver_name} at {} orientations per cell, verified by FK; {FK_SAMPLES} random FK samples{}",
            cell * 1e3,
            rots.len(),
            if planar.is_some() { "; dashed: closed-form reachable rings" } else { "" }
        ),
    })
}
