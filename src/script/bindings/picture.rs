//! Pictures from scripts: `draw(file)` draws the robot and its cell as they are now,
//! `plot_trajectory(file)` plots the cycles recorded since `record(true)` (or the last
//! `clear_trajectory()`).
//!
//! ```text
//! draw("cell.svg")                           // iso view, 900 × 720 px
//! draw("cell.png", #{ view: "top", width: 1200, height: 900 })
//! record(true); move_ptp(...); ...
//! plot_trajectory("moves.svg")               // joints: position, velocity, acceleration
//! plot_trajectory("speed.svg", "tcp")        // TCP speed; "path": the TCP path in 3 views
//! ```
//!
//! Files are written next to the program under the rule of every file a script writes (a bare
//! name, letters, digits, `.`, `_`, `-`, here ending in `.svg` or `.png`), whole or not at all.

use super::controller::{with_controller, SharedCell};
use super::{fail, lift, num, Fallible};
use crate::picture::{draw_robot, save, DrawOptions, PlotKind, View};
use rhai::{Engine, Map};
use std::path::{Path, PathBuf};

/// A picture file next to the program: the rule of `save_points`, with a picture extension.
fn picture_file(program_dir: Option<&Path>, name: &str) -> Fallible<PathBuf> {
    let Some(dir) = program_dir else {
        return Err(fail(
            "picture files can only be written by a program run from a file",
        ));
    };
    let lower = name.to_ascii_lowercase();
    let ok = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c))
        && !name.starts_with('.')
        && (lower.ends_with(".svg") || lower.ends_with(".png"));
    if !ok {
        return Err(fail(format!(
            "picture file {name:?} refused: give a bare file name ending in .svg or .png (letters, digits, '.', '_', '-'); it lives next to the program"
        )));
    }
    // The one path rule of every file a script writes: inside the program's directory, never
    // through a symbolic link (a downloaded program can contain links).
    crate::files::resolve(dir, name, crate::files::Access::Write)
        .map_err(|e| fail(format!("picture file {name:?} refused: {e}")))
}

fn draw_options(m: &Map) -> Fallible<DrawOptions> {
    let mut o = DrawOptions::default();
    for (k, v) in m {
        match k.as_str() {
            "view" => {
                let s = v
                    .clone()
                    .into_string()
                    .map_err(|_| fail("view: expected \"iso\", \"front\", \"side\" or \"top\""))?;
                o.view = lift(View::parse(&s))?;
            }
            "width" | "height" => {
                let px = num(v, k)?;
                if !(200.0..=8000.0).contains(&px) || px.fract() != 0.0 {
                    return Err(fail(format!(
                        "{k}: expected a whole number of pixels from 200 to 8000, got {px}"
                    )));
                }
                if k.as_str() == "width" {
                    o.width = px as u32;
                } else {
                    o.height = px as u32;
                }
            }
            other => {
                return Err(fail(format!(
                    "unknown draw option {other:?}: expected view, width, height"
                )))
            }
        }
    }
    Ok(o)
}

fn draw_to(cell: &SharedCell, dir: Option<&Path>, file: &str, opts: &DrawOptions) -> Fallible<()> {
    let path = picture_file(dir, file)?;
    let canvas = with_controller!(cell, |ctl| {
        lift(ctl.flush())?;
        let scene = lift(crate::depict::robot_scene(
            ctl.model(),
            ctl.joints(),
            &ctl.tool(),
            ctl.checker().shapes(),
            ctl.world(),
            ctl.points(),
        ))?;
        Fallible::Ok(draw_robot(&scene, opts))
    })?;
    lift(save(&canvas, &path))
}

fn plot_to(cell: &SharedCell, dir: Option<&Path>, file: &str, what: &str) -> Fallible<()> {
    let kind = lift(PlotKind::parse(what))?;
    let path = picture_file(dir, file)?;
    let origin = cell
        .try_borrow()
        .map(|g| g.origin.clone())
        .unwrap_or_default();
    let canvas = with_controller!(cell, |ctl| {
        lift(ctl.flush())?;
        if ctl.recorded().is_empty() {
            return Err(fail(
                "plot_trajectory: nothing recorded: call record(true) before the moves to plot",
            ));
        }
        let title = if origin.is_empty() {
            format!("{}: moves since record(true)", ctl.model().name)
        } else {
            format!(
                "{} — {}: moves since record(true)",
                origin,
                ctl.model().name
            )
        };
        let t = crate::depict::trajectory_of_samples(
            ctl.model(),
            ctl.recorded(),
            &ctl.base(),
            ctl.points(),
            &title,
        );
        lift(kind.plot(&t))
    })?;
    lift(save(&canvas, &path))
}

pub fn register(engine: &mut Engine, cell: SharedCell, program_dir: Option<PathBuf>) {
    let dir = std::rc::Rc::new(program_dir);
    let (c, d) = (cell.clone(), dir.clone());
    super::reg!(
        engine,
        "draw",
        ["file: string (.svg|.png)", "()"],
        move |file: &str| { draw_to(&c, d.as_deref(), file, &DrawOptions::default()) }
    );
    let (c, d) = (cell.clone(), dir.clone());
    super::reg!(
        engine,
        "draw",
        [
            "file: string (.svg|.png)",
            "opts: map (view, width, height)",
            "()"
        ],
        move |file: &str, o: Map| draw_to(&c, d.as_deref(), file, &draw_options(&o)?)
    );
    let (c, d) = (cell.clone(), dir.clone());
    super::reg!(
        engine,
        "plot_trajectory",
        ["file: string (.svg|.png)", "()"],
        move |file: &str| plot_to(&c, d.as_deref(), file, "joints")
    );
    let (c, d) = (cell, dir);
    super::reg!(
        engine,
        "plot_trajectory",
        [
            "file: string (.svg|.png)",
            "what: \"joints\"|\"tcp\"|\"path\"",
            "()"
        ],
        move |file: &str, what: &str| plot_to(&c, d.as_deref(), file, what)
    );
}
