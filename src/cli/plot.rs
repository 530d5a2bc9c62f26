//! `robosim plot RECORDING.mcap [--what joints|tcp|path] [--robot FILE] [-o FILE.svg|png]`:
//! joint position, velocity and acceleration against time, the TCP speed, or the TCP path in
//! three views, from a recording.
//!
//! The recording is read back by [`robosim::log::read_samples`] (every `/joint_states` cycle
//! with its `/tcp`, the move spans from `/log`, the taught points from `/scene/static`) and
//! turned into the plot's plain data by [`robosim::depict::trajectory_of_recording`].
//!
//! **Limits** come from a robot file: `--robot FILE` (or a name in `robots/`), else the
//! `robot_file` the recording's metadata names, looked up as written, then beside the
//! recording, then as `robots/NAME.toml` for the recorded robot name. A robot file is only
//! taken when it has every recorded joint by name. The TCP speed and path plots need no robot
//! file.

use anyhow::{bail, Context};
use robosim::log::{read_samples, Samples};
use robosim::model::{load_robot, RobotModel};
use robosim::picture::{save, Format, PlotKind};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The robot file of `--robot`, or the candidates the recording's metadata points at.
fn robot_candidates(
    recording: &Path,
    samples: &Samples,
    robot: Option<&str>,
) -> anyhow::Result<Vec<PathBuf>> {
    if let Some(r) = robot {
        return Ok(vec![super::robot_path(r)?]);
    }
    let info = robosim::log::info(recording)?;
    let meta = info.metadata.get("robosim");
    let mut out = Vec::new();
    if let Some(file) = meta
        .and_then(|m| m.get("robot_file"))
        .filter(|s| !s.is_empty())
    {
        let file = PathBuf::from(file);
        out.push(file.clone());
        if file.is_relative() {
            if let Some(dir) = recording.parent() {
                out.push(dir.join(&file));
            }
        }
    }
    if let Some(name) = &samples.robot {
        // A name the robots directory lacks is still tried (and listed when none exists).
        out.push(
            super::robot_path(name)
                .unwrap_or_else(|_| super::robots_dir(None).join(format!("{name}.toml"))),
        );
    }
    let mut unique: Vec<PathBuf> = Vec::new();
    for p in out {
        if !unique.contains(&p) {
            unique.push(p);
        }
    }
    Ok(unique)
}

/// The robot model whose joints the recording has, from the first candidate that exists.
fn robot_of(
    recording: &Path,
    samples: &Samples,
    robot: Option<&str>,
) -> anyhow::Result<RobotModel> {
    let candidates = robot_candidates(recording, samples, robot)?;
    let Some(file) = candidates.iter().find(|p| p.is_file()) else {
        if let Some(r) = robot {
            bail!("--robot {r}: no such robot file");
        }
        let tried: Vec<String> = candidates.iter().map(|p| p.display().to_string()).collect();
        bail!(
            "{}: cannot find the robot file of the recording (tried {}); give one with --robot FILE",
            recording.display(),
            if tried.is_empty() {
                "none: the metadata names no robot".to_string()
            } else {
                tried.join(", ")
            }
        );
    };
    let model = load_robot(file).with_context(|| {
        format!(
            "robot file {} for the limits (use --robot FILE to give another)",
            file.display()
        )
    })?;
    Ok(model)
}

pub fn plot(
    recording: &Path,
    what: &str,
    robot: Option<&str>,
    output: Option<&Path>,
) -> anyhow::Result<ExitCode> {
    let kind = PlotKind::parse(what)?;
    let out = output.map(Path::to_path_buf).unwrap_or_else(|| {
        let stem = recording
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "recording".into());
        recording.with_file_name(format!("{stem}-{}.svg", kind.name()))
    });
    Format::of_path(&out)?;
    if !recording.is_file() {
        bail!(
            "{}: cannot read recording: no such file",
            recording.display()
        );
    }
    let name = recording.display().to_string();
    let mut magic = [0u8; 8];
    let read = std::fs::File::open(recording)
        .and_then(|mut f| std::io::Read::read(&mut f, &mut magic))
        .with_context(|| format!("{name}: cannot read recording"))?;
    if read < magic.len() || &magic != b"\x89MCAP0\r\n" {
        bail!("{name}: not an MCAP recording (it does not start with the MCAP magic bytes)");
    }
    let samples = read_samples(recording)?;
    if samples.cycles.is_empty() || samples.joint_names.is_empty() {
        bail!("{name}: the recording has no joint states (/joint_states) to plot");
    }
    // Only the joint plot needs the robot file (its limits).
    let model = match kind {
        PlotKind::Joints => Some(robot_of(recording, &samples, robot)?),
        _ => None,
    };
    let t = robosim::depict::trajectory_of_recording(model.as_ref(), &samples, &name)
        .with_context(|| {
            format!("{name}: the robot file does not fit (give one with --robot FILE)")
        })?;
    let canvas = kind.plot(&t)?;
    save(&canvas, &out)?;
    super::output::outln!("wrote {}", out.display());
    Ok(ExitCode::SUCCESS)
}
