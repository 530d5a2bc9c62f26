//! `robosim plot RECORDING.mcap [--what joints|tcp|path] [--robot FILE] [-o FILE.svg|png]`:
//! joint position, velocity and acceleration against time, the TCP speed, or the TCP path in
//! three views, from a recording.
//!
//! **Reader.** [`RecordingReader`] is the small interface a plot needs: joint samples by name,
//! TCP positions and speeds. Today's implementation, [`CsvReader`], reads the JSON recording
//! through the log layer's existing CSV export (`log export --csv`, in memory). The recording
//! is being moved onto Foxglove's protobuf schemas (issue 11) with a reader of plain samples in
//! `log/`; this interface is where that reader plugs in. Until then a plot has no move
//! boundaries and no taught points (the CSV export drops the text of `/log` lines).
//!
//! **Limits** come from the robot file the recording names in its metadata (`robot_file`), or
//! from `--robot`; a file that cannot be read is an error (exit status 2).

use anyhow::{bail, Context};
use robosim::math::{Real, Vec3};
use robosim::model::load_robot;
use robosim::picture::{save, Format, PlotKind, Trajectory};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Joint samples of a recording: times (s) and, per joint name, position, velocity and
/// acceleration (SI).
pub struct JointSamples {
    pub time: Vec<Real>,
    pub names: Vec<String>,
    pub position: Vec<Vec<Real>>,
    pub velocity: Vec<Vec<Real>>,
    pub acceleration: Vec<Vec<Real>>,
}

/// TCP samples: times (s), positions in the world (m), speeds (m/s).
pub struct TcpSamples {
    pub time: Vec<Real>,
    pub position: Vec<Vec3>,
    pub speed: Vec<Real>,
}

/// What a plot reads from a recording.
pub trait RecordingReader {
    /// `None` when the recording has no joint states.
    fn joints(&self) -> anyhow::Result<Option<JointSamples>>;
    /// `None` when the recording has no TCP states.
    fn tcp(&self) -> anyhow::Result<Option<TcpSamples>>;
    /// The robot file named in the metadata, if any.
    fn robot_file(&self) -> anyhow::Result<Option<PathBuf>>;
}

/// Reads today's JSON recording through [`robosim::log::export_csv`].
pub struct CsvReader {
    pub path: PathBuf,
}

/// A topic as CSV columns (name → values); `None` if the topic is absent or empty.
fn columns(path: &Path, topic: &str) -> anyhow::Result<Option<HashMap<String, Vec<Real>>>> {
    let mut buf = Vec::new();
    match robosim::log::export_csv(path, topic, &mut buf) {
        Ok(0) | Err(robosim::log::LogError::NoSuchTopic { .. }) => return Ok(None),
        Ok(_) => {}
        Err(e) => return Err(e.into()),
    }
    let text = String::from_utf8_lossy(&buf);
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let mut cols: Vec<Vec<Real>> = vec![Vec::new(); header.len()];
    for line in lines {
        for (k, cell) in line.split(',').enumerate().take(header.len()) {
            cols[k].push(cell.parse().unwrap_or(Real::NAN));
        }
    }
    Ok(Some(
        header.into_iter().map(String::from).zip(cols).collect(),
    ))
}

impl RecordingReader for CsvReader {
    fn joints(&self) -> anyhow::Result<Option<JointSamples>> {
        let Some(mut c) = columns(&self.path, "/joint_states")? else {
            return Ok(None);
        };
        let time = c.remove("time").unwrap_or_default();
        let mut names: Vec<String> = c
            .keys()
            .filter_map(|k| k.strip_prefix("position.").map(String::from))
            .collect();
        // Column order of the recording is alphabetical; the robot file gives the joint order
        // (reordered by the caller). Keep a stable order here.
        names.sort();
        let mut take = |q: &str, n: &str| c.remove(&format!("{q}.{n}")).unwrap_or_default();
        let mut s = JointSamples {
            time,
            names: names.clone(),
            position: Vec::new(),
            velocity: Vec::new(),
            acceleration: Vec::new(),
        };
        for n in &names {
            s.position.push(take("position", n));
            s.velocity.push(take("velocity", n));
            s.acceleration.push(take("acceleration", n));
        }
        Ok((!s.names.is_empty()).then_some(s))
    }

    fn tcp(&self) -> anyhow::Result<Option<TcpSamples>> {
        let Some(mut c) = columns(&self.path, "/tcp")? else {
            return Ok(None);
        };
        let time = c.remove("time").unwrap_or_default();
        let (x, y, z) = (
            c.remove("position.x").unwrap_or_default(),
            c.remove("position.y").unwrap_or_default(),
            c.remove("position.z").unwrap_or_default(),
        );
        let position = x
            .iter()
            .zip(&y)
            .zip(&z)
            .map(|((a, b), c)| Vec3::new(*a, *b, *c))
            .collect();
        Ok(Some(TcpSamples {
            time,
            position,
            speed: c.remove("speed").unwrap_or_default(),
        }))
    }

    fn robot_file(&self) -> anyhow::Result<Option<PathBuf>> {
        let info = robosim::log::info(&self.path)?;
        Ok(info
            .metadata
            .get("robosim")
            .and_then(|m| m.get("robot_file"))
            .filter(|s| !s.is_empty())
            .map(PathBuf::from))
    }
}

/// The plain trajectory a plot shows, from a reader and the robot's model.
pub fn trajectory(
    reader: &dyn RecordingReader,
    robot: Option<&Path>,
    what: PlotKind,
    title: &str,
) -> anyhow::Result<Trajectory> {
    let mut t = Trajectory {
        title: title.to_string(),
        frame: "world".into(),
        ..Trajectory::default()
    };
    if what == PlotKind::Joints {
        let Some(j) = reader.joints()? else {
            bail!("{title}: the recording has no joint states (/joint_states) to plot");
        };
        let file = match robot {
            Some(p) => Some(p.to_path_buf()),
            None => reader.robot_file()?,
        };
        let Some(file) = file else {
            bail!("{title}: the recording names no robot file; give one with --robot FILE");
        };
        let model = load_robot(&file)
            .context("robot file of the recording (use --robot FILE to give another)")?;
        let index = |name: &str| j.names.iter().position(|n| n == name);
        let mut pos = Vec::new();
        let mut vel = Vec::new();
        let mut acc = Vec::new();
        for joint in &model.joints {
            let Some(i) = index(&joint.name) else {
                bail!(
                    "{title}: joint {} of {} is not in the recording (it has {})",
                    joint.name,
                    model.name,
                    j.names.join(", ")
                );
            };
            pos.push(j.position[i].clone());
            vel.push(j.velocity[i].clone());
            acc.push(j.acceleration[i].clone());
        }
        t.joints = robosim::depict::joint_series(&model, pos, vel, acc);
        t.time = j.time;
    } else {
        let Some(s) = reader.tcp()? else {
            bail!("{title}: the recording has no TCP states (/tcp) to plot");
        };
        t.tcp_time = s.time;
        t.tcp_position = s.position;
        t.tcp_speed = s.speed;
    }
    Ok(t)
}

pub fn plot(
    recording: &Path,
    what: &str,
    robot: Option<&Path>,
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
    let reader = CsvReader {
        path: recording.to_path_buf(),
    };
    let t = trajectory(&reader, robot, kind, &recording.display().to_string())?;
    let canvas = kind.plot(&t)?;
    save(&canvas, &out)?;
    println!("wrote {}", out.display());
    Ok(ExitCode::SUCCESS)
}
