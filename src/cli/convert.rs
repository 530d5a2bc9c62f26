//! `robosim convert ROBOT [--tip LINK] [--package-path DIR] [-o FILE]`: writes a robot — a
//! URDF, a URDF wrapper, or any TOML robot — as the lecture's joint table (TOML, millimetres
//! and degrees) that loads to the same model.
//!
//! What is written: the base row, one row per joint (its motion, a negative axis as `-Rz`,
//! then the constant transform as `tr` and `r` with `Trans · Rx · Ry · Rz`), the tool row,
//! the limits and speeds, the collision shapes (meshes by file name), the allowed collision
//! pairs and the named configurations. Numbers are rounded to 1e-10 mm and 1e-11°, so the
//! file reloads to the model within 1e-13 m and 1e-13 rad. A DH offset is folded into its
//! row (the joint-table zero is the table itself). What a joint table cannot hold is said in
//! a comment: visual geometry (drawing only) and mesh shapes whose scale is not one positive
//! number. Mesh names obey the path rule of robot files (inside the file's directory): with
//! `-o FILE`, meshes outside `FILE`'s directory are copied into `STEM-meshes/` beside it.

use super::RobotArgs;
use anyhow::Context;
use robosim::geometry::{PlacedShape, Shape};
use robosim::kinematics::ik::AnalyticIk;
use robosim::math::{euler_from_rotation, Axis, EulerKind, EulerSeq, Pose, Real};
use robosim::model::urdf::DEFAULT_ACCELERATION_TIME;
use robosim::model::{load_robot_file, CollisionSpec, RobotModel};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

pub fn convert(robot: &str, args: &RobotArgs, output: Option<&Path>) -> anyhow::Result<ExitCode> {
    let path = super::robot_path(robot)?;
    let opts = robosim::model::LoadOptions {
        visuals: false,
        ..args.load_options(false)
    };
    let model = load_robot_file(&path, &opts)?;
    for w in &model.warnings {
        eprintln!("warning: {w}");
    }
    // Mesh names in a robot file lie inside its directory (the path rule of
    // `robosim::files`): relative to the output's directory, meshes outside it copied into
    // `STEM-meshes/` beside it; on standard output, relative to the current directory.
    let mesh_dir = match output {
        Some(o) => o
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
        None => PathBuf::from("."),
    };
    let mut model = model;
    if let Some(o) = output {
        copy_outside_meshes(&mut model, o, &mesh_dir)?;
    }
    let (text, notes) = joint_table(&model, Some(&mesh_dir));
    for n in &notes {
        eprintln!("warning: {n}");
    }
    match output {
        Some(o) => {
            std::fs::write(o, text).with_context(|| format!("cannot write {}", o.display()))?
        }
        None => print!("{text}"),
    }
    Ok(ExitCode::SUCCESS)
}

/// Copies the collision meshes that lie outside `dir` (the output's directory) into
/// `dir/STEM-meshes/` and points the model's mesh sources at the copies.
fn copy_outside_meshes(model: &mut RobotModel, output: &Path, dir: &Path) -> anyhow::Result<()> {
    let base = dir
        .canonicalize()
        .with_context(|| format!("cannot open the directory {}", dir.display()))?;
    let stem = output
        .file_stem()
        .map_or_else(|| "robot".into(), |s| s.to_string_lossy().into_owned());
    let copies = base.join(format!("{stem}-meshes"));
    let mut taken: Vec<(PathBuf, PathBuf)> = Vec::new();
    for src in &mut model.collision.mesh_sources {
        let abs = src.file.canonicalize().unwrap_or_else(|_| src.file.clone());
        if abs.starts_with(&base) {
            continue;
        }
        if let Some((_, copy)) = taken.iter().find(|(from, _)| *from == abs) {
            src.file = copy.clone();
            continue;
        }
        let name = abs
            .file_name()
            .map_or_else(|| "mesh".into(), |n| n.to_string_lossy().into_owned());
        let mut copy = copies.join(&name);
        let mut n = 2;
        while taken.iter().any(|(_, c)| *c == copy) {
            copy = copies.join(format!("{n}-{name}"));
            n += 1;
        }
        std::fs::create_dir_all(&copies)
            .with_context(|| format!("cannot create {}", copies.display()))?;
        std::fs::copy(&abs, &copy)
            .with_context(|| format!("cannot copy {} to {}", abs.display(), copy.display()))?;
        taken.push((abs, copy.clone()));
        src.file = copy;
    }
    if !taken.is_empty() {
        eprintln!(
            "copied {} mesh file(s) into {} (a robot file's meshes lie inside its directory)",
            taken.len(),
            copies.display()
        );
    }
    Ok(())
}

/// A number for the file: the shortest decimal within half a `step` of `x` (what a person
/// would write: 89.159, not 89.15899999999999).
fn num(x: Real, step: Real) -> String {
    let mut digits = 0;
    let s = loop {
        let s = format!("{x:.digits$}");
        let back: Real = s.parse().unwrap_or(x);
        if (back - x).abs() <= step / 2.0 || digits > 17 {
            break s;
        }
        digits += 1;
    };
    if s.contains('.') {
        let t = s.trim_end_matches('0').trim_end_matches('.');
        if t == "-0" {
            "0".into()
        } else {
            t.to_string()
        }
    } else if s == "-0" {
        "0".into()
    } else {
        s
    }
}

const MM: Real = 1e-10;
const DEG: Real = 1e-11;

fn mm(x: Real) -> String {
    num(x * 1000.0, MM)
}

fn deg(x: Real) -> String {
    num(x.to_degrees(), DEG)
}

/// The joint-table `tr` and `r` of a pose: `Trans(tr) · Rx(r.x) · Ry(r.y) · Rz(r.z)`.
fn tr_r(p: &Pose) -> (String, String) {
    let t = p.translation.vector;
    let seq = EulerSeq {
        axes: [Axis::X, Axis::Y, Axis::Z],
        kind: EulerKind::Intrinsic,
    };
    let [a, b, c] = euler_from_rotation(seq, &p.rotation);
    (
        format!("[{}, {}, {}]", mm(t.x), mm(t.y), mm(t.z)),
        format!("[{}, {}, {}]", deg(a), deg(b), deg(c)),
    )
}

fn row(out: &mut String, p: &Pose) {
    let (tr, r) = tr_r(p);
    let _ = writeln!(out, "tr = {tr}");
    let _ = writeln!(out, "r = {r}");
}

fn quoted(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| format!("{s:?}"))
}

/// The joint-table text of `model`, and what could not be written. Mesh paths are written
/// relative to `mesh_dir` when given (with `..` where they lie outside it), else absolute.
pub fn joint_table(model: &RobotModel, mesh_dir: Option<&Path>) -> (String, Vec<String>) {
    let mut out = String::new();
    let mut notes = Vec::new();
    let from_urdf = model.source.starts_with("URDF ");
    let _ = writeln!(
        out,
        "# {}: written by `robosim convert` from {}.",
        model.name,
        model
            .path
            .as_ref()
            .map_or("a robot model".into(), |p| p.display().to_string())
    );
    if from_urdf {
        let _ = writeln!(out, "# Source: {}.", model.source);
        let _ = writeln!(out, "# {}.", model.description);
    }
    out.push_str(
        "# The lecture's joint table: each row is the joint's motion, then the constant transform\n\
         # to the next frame, Trans(tr) · Rx · Ry · Rz(r) (handout chapter 3).\n\
         # Units: lengths in millimetres, angles in degrees (speeds per second, accelerations per\n\
         # second squared).\n",
    );
    if from_urdf || !model.visuals.is_empty() {
        out.push_str(
            "# Not written: the visual geometry (drawing only; a joint table has none).\n",
        );
    }
    out.push('\n');
    let _ = writeln!(out, "[robot]");
    let _ = writeln!(out, "name = {}", quoted(&model.name));
    let _ = writeln!(out, "description = {}", quoted(&model.description));
    let _ = writeln!(out, "source = {}", quoted(&model.source));
    out.push_str("units = { length = \"mm\", angle = \"deg\" }\n");
    if let Some(ik) = &model.ik {
        let _ = writeln!(out, "ik = {}", quoted(ik));
    } else if let Ok(solver) = AnalyticIk::new(model) {
        let _ = writeln!(
            out,
            "# ik: detected from the geometry as {} (closed form)",
            solver.structure.name()
        );
    }
    if model.base != Pose::identity() {
        out.push_str("\n[base]                       # world → K1\n");
        row(&mut out, &model.base);
    }
    // A DH offset is folded into its row, so link i's frame turns by it; link shapes follow.
    let folded: Vec<Pose> = model
        .joints
        .iter()
        .map(|j| j.motion.transform(j.offset))
        .collect();
    for (j, fold) in model.joints.iter().zip(&folded) {
        out.push_str("\n[[joint]]\n");
        let _ = writeln!(out, "name = {}", quoted(&j.name));
        let _ = writeln!(out, "motion = \"{}\"", j.motion.name());
        if j.offset != 0.0 {
            let _ = writeln!(
                out,
                "# the offset {} is folded into this row",
                if j.motion.is_revolute() {
                    format!("{}°", deg(j.offset))
                } else {
                    format!("{} mm", mm(j.offset))
                }
            );
        }
        row(&mut out, &(fold * j.after));
        let f: fn(Real) -> String = if j.motion.is_revolute() { deg } else { mm };
        let _ = writeln!(out, "limits = [{}, {}]", f(j.limits.min), f(j.limits.max));
        let _ = writeln!(out, "max_velocity = {}", f(j.max_velocity));
        let chosen = from_urdf
            && (j.max_acceleration - j.max_velocity / DEFAULT_ACCELERATION_TIME).abs()
                <= 1e-12 * j.max_velocity.abs().max(1.0);
        let _ = writeln!(
            out,
            "max_acceleration = {}{}",
            f(j.max_acceleration),
            if chosen {
                format!("   # chosen: the URDF gives none (velocity limit in {DEFAULT_ACCELERATION_TIME} s)")
            } else {
                String::new()
            }
        );
        if let Some(jerk) = j.max_jerk {
            let _ = writeln!(out, "max_jerk = {}", f(jerk));
        }
    }
    if model.tool != Pose::identity() {
        out.push_str("\n[tool]                       # flange → TCP\n");
        row(&mut out, &model.tool);
    }
    let c = &model.collision;
    for (k, s) in c.tool_shapes.iter().enumerate() {
        let mut block = String::from("\n[[tool.shape]]\n");
        if shape(
            &mut block,
            s,
            &Pose::identity(),
            c,
            None,
            k,
            mesh_dir,
            &mut notes,
            "tool",
        ) {
            out.push_str(&block);
        }
    }
    if !c.link_radius.is_empty() || !c.allowed_pairs.is_empty() {
        out.push_str("\n[collision]\n");
        if !c.link_radius.is_empty() {
            let r: Vec<String> = c.link_radius.iter().map(|r| mm(*r)).collect();
            let _ = writeln!(out, "link_radius = [{}]", r.join(", "));
        }
        if !c.allowed_pairs.is_empty() {
            let name = |i: usize| {
                model
                    .joints
                    .get(i)
                    .map_or("tool".to_string(), |j| j.name.clone())
            };
            let pairs: Vec<String> = c
                .allowed_pairs
                .iter()
                .map(|&(a, b)| format!("[{}, {}]", quoted(&name(a)), quoted(&name(b))))
                .collect();
            let _ = writeln!(out, "allowed_pairs = [{}]", pairs.join(", "));
        }
    }
    for (i, (j, fold)) in model.joints.iter().zip(&folded).enumerate() {
        for (k, s) in c.shapes_of(i).iter().enumerate() {
            let mut block = String::from("\n[[collision.shape]]\n");
            let _ = writeln!(block, "link = {}", quoted(&j.name));
            let link_from_shape = fold.inverse();
            if shape(
                &mut block,
                s,
                &link_from_shape,
                c,
                Some(i),
                k,
                mesh_dir,
                &mut notes,
                &j.name,
            ) {
                out.push_str(&block);
            }
        }
    }
    if !model.configurations.is_empty() {
        out.push_str("\n[configurations]\n");
        for (name, q) in &model.configurations {
            let v: Vec<String> = q
                .iter()
                .zip(&model.joints)
                .map(|(v, j)| {
                    if j.motion.is_revolute() {
                        deg(*v)
                    } else {
                        mm(*v)
                    }
                })
                .collect();
            let _ = writeln!(out, "{} = [{}]", quoted(name), v.join(", "));
        }
    }
    (out, notes)
}

/// One shape's keys; `false` (with a note) when a joint table cannot express it.
#[allow(clippy::too_many_arguments)]
fn shape(
    out: &mut String,
    s: &PlacedShape,
    pre: &Pose,
    c: &CollisionSpec,
    link: Option<usize>,
    k: usize,
    mesh_dir: Option<&Path>,
    notes: &mut Vec<String>,
    owner: &str,
) -> bool {
    match &s.shape {
        Shape::Box { size } => {
            let _ = writeln!(
                out,
                "shape = \"box\"\nsize = [{}, {}, {}]",
                mm(size.x),
                mm(size.y),
                mm(size.z)
            );
        }
        Shape::Sphere { radius } => {
            let _ = writeln!(out, "shape = \"sphere\"\nradius = {}", mm(*radius));
        }
        Shape::Cylinder { radius, height } => {
            let _ = writeln!(
                out,
                "shape = \"cylinder\"\nradius = {}\nheight = {}",
                mm(*radius),
                mm(*height)
            );
        }
        Shape::Capsule { radius, height } => {
            let _ = writeln!(
                out,
                "shape = \"capsule\"\nradius = {}\nheight = {}",
                mm(*radius),
                mm(*height)
            );
        }
        Shape::Mesh { .. } => {
            let Some(src) = c
                .mesh_sources
                .iter()
                .find(|m| m.link == link && m.shape == k)
            else {
                notes.push(format!(
                    "{owner}: a mesh shape whose file is not known is left out"
                ));
                out.push_str("# (a mesh whose file is not known is left out)\n");
                return false;
            };
            let sc = src.scale;
            if !(sc.x > 0.0 && sc.x == sc.y && sc.y == sc.z) {
                notes.push(format!(
                    "{owner}: mesh {} has the scale ({}, {}, {}); a joint table takes one positive scale, so it is left out",
                    src.file.display(),
                    sc.x,
                    sc.y,
                    sc.z
                ));
                return false;
            }
            let abs = src.file.canonicalize().unwrap_or_else(|_| src.file.clone());
            let file = match mesh_dir {
                Some(d) => relative(&abs, d),
                None => abs,
            };
            let _ = writeln!(
                out,
                "shape = \"mesh\"\nfile = {}\nunit = \"m\"",
                quoted(&file.to_string_lossy())
            );
            if sc.x != 1.0 {
                let _ = writeln!(out, "scale = {}", sc.x);
            }
        }
    }
    let (tr, r) = tr_r(&(pre * s.frame_from_shape));
    let _ = writeln!(out, "tr = {tr}\nr = {r}");
    true
}

/// `path` relative to the directory `base` (both made absolute), with `..` as needed.
fn relative(path: &Path, base: &Path) -> PathBuf {
    let base = base.canonicalize().unwrap_or_else(|_| base.to_path_buf());
    let p: Vec<_> = path.components().collect();
    let b: Vec<_> = base.components().collect();
    let common = p.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return path.to_path_buf();
    }
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &p[common..] {
        out.push(c);
    }
    out
}
