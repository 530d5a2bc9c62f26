//! `robosim draw ROBOT [--joints q1,..] [--deg] [--scene FILE] [--points FILE]
//! [--view iso|front|side|top] [-o FILE.svg|FILE.png]`: the robot at the given joints (default:
//! its `home`, else `zero` configuration, as a controller starts), in its cell, as a picture.
//!
//! The view and the output format are checked before anything is loaded; errors (unknown
//! view, robot file error, unwritable path) exit with status 2 and leave no file behind.

use super::joints::{joint_vector, warn_outside_limits};
use anyhow::Context;
use robosim::controller::Controller;
use robosim::model::load_robot;
use robosim::picture::{draw_robot, save, DrawOptions, Format, View};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

pub struct DrawArgs<'a> {
    pub robot: &'a str,
    pub joints: Option<&'a str>,
    pub deg: bool,
    pub scene: Option<&'a Path>,
    pub points: Option<&'a Path>,
    pub view: &'a str,
    pub output: Option<&'a Path>,
    pub size: (u32, u32),
}

pub fn draw(a: &DrawArgs<'_>) -> anyhow::Result<ExitCode> {
    let view = View::parse(a.view)?;
    let model = load_robot(&super::robot_path(a.robot)?)?;
    let out = a
        .output
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(format!("{}-{}.svg", model.name, view.name())));
    Format::of_path(&out)?;
    let q = match a.joints {
        Some(s) => joint_vector(&model, "--joints", s, a.deg)?,
        None => model.default_configuration(),
    };
    warn_outside_limits(&model, &q);
    let world = a.scene.map(robosim::world::load_scene).transpose()?;
    let mut controller = Controller::new(model.clone());
    if let Some(p) = a.points {
        let text = std::fs::read_to_string(p)
            .with_context(|| format!("{}: cannot read points file", p.display()))?;
        controller.load_points_text(&text, &p.display().to_string())?;
    }
    let scene = robosim::depict::robot_scene(
        &model,
        &q,
        &model.tool,
        controller.checker().shapes(),
        world.as_ref(),
        controller.points(),
    )?;
    let canvas = draw_robot(
        &scene,
        &DrawOptions {
            view,
            width: a.size.0,
            height: a.size.1,
        },
    );
    save(&canvas, &out)?;
    super::output::outln!("wrote {}", out.display());
    Ok(ExitCode::SUCCESS)
}
