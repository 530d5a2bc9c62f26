//! Recording to MCAP, the only module that names `mcap`. It sees plain data only: times in
//! simulated seconds, frame names with world poses, joint arrays and log lines; the adapter
//! that feeds it from the controller lives in [`crate::capture`].
//!
//! | topic           | schema (JSON-schema encoding) | what                                         |
//! |-----------------|-------------------------------|----------------------------------------------|
//! | `/joint_states` | `robosim.JointState`          | names, positions, velocities, accelerations  |
//! | `/tcp`          | `robosim.TcpState`            | TCP pose in the world, speed, angular speed  |
//! | `/tf`           | `foxglove.FrameTransforms`    | world → base → joints → flange → tcp, user base, points |
//! | `/scene`        | `foxglove.SceneUpdate`        | the TCP path (one line strip per update)     |
//! | `/scene/static` | `foxglove.SceneUpdate`        | links, obstacles, attached object, points, collision markers |
//! | `/log`          | `foxglove.Log`                | print output, move events, errors            |
//!
//! **Time**: log time = publish time = the controller clock in nanoseconds. Nothing in a
//! file depends on the wall clock, so the same program gives the same bytes.
//!
//! **Rate** ([`RecordRate`]): joint states and `/tcp` every cycle by default (plots want every
//! interpolator step), `/tf` every 10th cycle (40 ms at the default 4 ms cycle, 25 Hz) and the
//! TCP path on `/scene` every 25th (100 ms): frames are what a 3D view animates, 25 Hz is
//! video rate, and they are the bulky messages. `/scene/static` holds complete snapshots of
//! what moves only with `/tf` or not at all (robot links frame-locked to their frames,
//! obstacles, the attached object, taught points, collision markers), written when they
//! change. Numbers on the per-cycle channels are rounded to 6 decimals (1 µm, 1 µrad).
//!
//! **Threads**: messages are encoded here, on the caller's thread, and written by a thread
//! that owns the [`mcap::Writer`] (see [`writer`]); the bytes do not depend on it.
//!
//! **Crash safety**: the current chunk is closed and written out ([`mcap::Writer::flush`])
//! whenever half a simulated second has passed since the last flush, and by the writer when a
//! chunk exceeds [`RecorderOptions::chunk_bytes`]; with the writer thread's queue (see
//! [`writer`]) a hard kill loses at most the last 1.125 simulated seconds. Dropping the
//! recorder finishes the file (summary, footer) and waits for the thread, so an error, a
//! panic or a caught Ctrl-C leave a complete file; after a hard kill [`recover`] rewrites the
//! completed chunks into a complete file.

mod json;
mod read;
mod schemas;
mod writer;

pub use read::{
    describe_error, export_csv, export_csv_to, info, recover, ChannelInfo, Damage, Exported,
    FileInfo, Recovered, Skipped, MAX_RECORD_BYTES,
};

use crate::geometry::Shape;
use crate::math::{quat_from_rotation, Pose, Real, Rotation, Vec3};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use writer::{Background, Batch, Op};

/// Errors of the recording layer.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error("{path}: cannot create recording: {source}")]
    Create {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: cannot write recording: {message}")]
    Write { path: PathBuf, message: String },
    #[error("{path}: cannot read recording: {message}")]
    Read { path: PathBuf, message: String },
    /// An output that would destroy an input (it is the input, also through a link).
    #[error("{path}: refused: {message}")]
    Refused { path: PathBuf, message: String },
    #[error("{path}: no channel with topic {topic:?} (topics: {known})")]
    NoSuchTopic {
        path: PathBuf,
        topic: String,
        known: String,
    },
}

/// How often each kind of message is written, in controller cycles (each at least 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordRate {
    /// `/joint_states` and `/tcp`.
    pub joints_every: u32,
    /// `/tf`.
    pub tf_every: u32,
    /// `/scene` (robot links and the TCP path; taught points are written when taught).
    pub scene_every: u32,
}

impl Default for RecordRate {
    fn default() -> Self {
        RecordRate {
            joints_every: 1,
            tf_every: 10,
            scene_every: 25,
        }
    }
}

/// Recorder settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderOptions {
    pub rate: RecordRate,
    /// Simulated seconds after which the current chunk is closed and written out. After a
    /// hard kill at most 2.25 times this is lost (see [`writer`]): 0.5 s by default, so
    /// 1.125 s.
    pub flush_every: Real,
    /// Uncompressed chunk size (bytes) after which the writer starts a new chunk.
    pub chunk_bytes: u64,
    pub compression: Compression,
}

/// How chunks are compressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// zstd at level 1, single-threaded (the same bytes on every machine): files ≈ 0.6× the
    /// lz4 size, but slower to write.
    Zstd,
    /// lz4 at its default (fast) level: the default, the cheaper of the two per cycle in
    /// `cargo bench --bench controller` (see the README).
    #[default]
    Lz4,
    None,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        RecorderOptions {
            rate: RecordRate::default(),
            flush_every: 0.5,
            chunk_bytes: 1 << 20,
            compression: Compression::default(),
        }
    }
}

/// What the Metadata record `robosim` says about a recording.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RecordingInfo {
    pub script: String,
    pub robot: String,
    pub robot_file: String,
}

/// Severity of a `/log` line (Foxglove's `LogLevel` values).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    Debug = 1,
    Info = 2,
    Warning = 3,
    Error = 4,
}

/// A frame of the robot chain: its name and its pose in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedFrame {
    pub name: String,
    pub world_from_frame: Pose,
}

/// One controller cycle. `frames` is the kinematic chain in order (base first, TCP last);
/// each frame's parent in `/tf` is the one before it, the first one's is `world`.
#[derive(Debug, Clone, Copy)]
pub struct CycleData<'a> {
    /// Simulated time (s).
    pub time: Real,
    pub joint_names: &'a [String],
    pub q: &'a [Real],
    pub qd: &'a [Real],
    pub qdd: &'a [Real],
    pub frames: &'a [NamedFrame],
    /// TCP in the world.
    pub world_from_tcp: Pose,
    /// TCP speed (m/s) and angular speed (rad/s).
    pub speed: Real,
    pub angular_speed: Real,
    /// The controller's active base (user) frame in the world, `/tf` frame `user_base`.
    pub world_from_user_base: Pose,
}

/// An obstacle (`placement` = its pose in the world) or the object the tool holds
/// (`placement` = its pose in the `tcp` frame, drawn frame-locked to it).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject {
    pub name: String,
    pub shape: Shape,
    pub placement: Pose,
}

/// Batches handed to the writer thread per chunk flush (see [`writer`]).
const HAND_OVERS_PER_FLUSH: Real = 4.0;

/// The name of the fixed frame every other frame hangs from.
pub const WORLD_FRAME: &str = "world";
/// The `/tf` frame of the controller's active base (user) frame (`set_base`).
pub const USER_BASE_FRAME: &str = "user_base";

struct Channels {
    joints: u16,
    tcp: u16,
    tf: u16,
    scene: u16,
    scene_static: u16,
    log: u16,
}

/// Writes one MCAP file. Dropping it finishes the file.
pub struct Recorder {
    path: PathBuf,
    /// The thread that owns the mcap writer ([`writer`]).
    out: Background,
    /// What the thread gets next: the messages encoded since the last hand-over.
    batch: Batch,
    finished: bool,
    channels: Channels,
    opts: RecorderOptions,
    sequence: u32,
    cycles: u64,
    last_flush: Real,
    /// Simulated time of the last hand-over to the writer thread.
    last_hand_over: Real,
    last_time: u64,
    metadata_written: bool,
    /// TCP positions since the last scene message (the first is the previous segment's end).
    path_points: Vec<Vec3>,
    path_segments: u64,
    points: BTreeMap<String, Pose>,
    /// Per chain frame: the next frame's origin in this frame (what the link cylinder spans),
    /// as last written to `/scene/static`.
    links: Vec<(String, Vec3)>,
    /// The robot changed: its links are redrawn at the next scene update.
    robot_due: bool,
    /// The next `/joint_states` carries the joint names (the first after a robot change).
    names_due: bool,
    obstacles: Vec<SceneObject>,
    attached: Option<SceneObject>,
    /// The robot's explicit collision shapes: `name` is the frame each is drawn
    /// frame-locked to (a link's, or `flange`), `placement` its pose there.
    robot_geometry: Vec<SceneObject>,
    /// Collision markers: the contact point and the two bodies.
    contacts: Vec<(Vec3, String)>,
    /// Where the message being encoded starts in the batch's data.
    msg_start: usize,
}

fn ns(time: Real) -> u64 {
    if time.is_finite() && time > 0.0 {
        (time * 1e9).round() as u64
    } else {
        0
    }
}

#[derive(Serialize)]
struct Stamp {
    sec: u64,
    nsec: u64,
}

fn stamp(t: u64) -> Stamp {
    Stamp {
        sec: t / 1_000_000_000,
        nsec: t % 1_000_000_000,
    }
}

#[derive(Serialize)]
struct V3 {
    x: Real,
    y: Real,
    z: Real,
}

#[derive(Serialize)]
struct Q4 {
    x: Real,
    y: Real,
    z: Real,
    w: Real,
}

#[derive(Serialize, Clone, Copy)]
struct Color {
    r: Real,
    g: Real,
    b: Real,
    a: Real,
}

#[derive(Serialize)]
struct PoseMsg {
    position: V3,
    orientation: Q4,
}

fn v3(v: &Vec3) -> V3 {
    V3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

fn q4(r: &Rotation) -> Q4 {
    let q = quat_from_rotation(r);
    Q4 {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

fn pose_msg(p: &Pose) -> PoseMsg {
    PoseMsg {
        position: v3(&p.translation.vector),
        orientation: q4(&p.rotation),
    }
}

#[derive(Serialize)]
struct Cylinder {
    pose: PoseMsg,
    size: V3,
    bottom_scale: Real,
    top_scale: Real,
    color: Color,
}

#[derive(Serialize)]
struct Sphere {
    pose: PoseMsg,
    size: V3,
    color: Color,
}

#[derive(Serialize)]
struct Line {
    #[serde(rename = "type")]
    kind: u8,
    pose: PoseMsg,
    thickness: Real,
    scale_invariant: bool,
    points: Vec<V3>,
    color: Color,
}

#[derive(Serialize)]
struct Entity {
    timestamp: Stamp,
    frame_id: String,
    id: String,
    lifetime: Stamp,
    frame_locked: bool,
    cubes: Vec<Cube>,
    cylinders: Vec<Cylinder>,
    spheres: Vec<Sphere>,
    lines: Vec<Line>,
    triangles: Vec<Triangles>,
}

#[derive(Serialize)]
struct Cube {
    pose: PoseMsg,
    size: V3,
    color: Color,
}

#[derive(Serialize)]
struct Triangles {
    pose: PoseMsg,
    points: Vec<V3>,
    color: Color,
    indices: Vec<u32>,
}

#[derive(Serialize)]
struct Deletion {
    timestamp: Stamp,
    #[serde(rename = "type")]
    kind: u8,
    id: String,
}

/// The rotation taking z onto `d` (a cylinder's axis).
fn z_to(d: &Vec3) -> Rotation {
    Rotation::rotation_between(&Vec3::z(), d)
        .unwrap_or_else(|| Rotation::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI))
}

/// Adds the primitives of `shape` placed at `pose` (in the entity's frame).
fn add_shape(e: &mut Entity, shape: &Shape, pose: &Pose, color: Color) {
    let size = |x: Real, y: Real, z: Real| V3 { x, y, z };
    match shape {
        Shape::Box { size: s } => e.cubes.push(Cube {
            pose: pose_msg(pose),
            size: size(s.x, s.y, s.z),
            color,
        }),
        Shape::Sphere { radius } => e.spheres.push(Sphere {
            pose: pose_msg(pose),
            size: size(2.0 * radius, 2.0 * radius, 2.0 * radius),
            color,
        }),
        Shape::Cylinder { radius, height } => e.cylinders.push(Cylinder {
            pose: pose_msg(pose),
            size: size(2.0 * radius, 2.0 * radius, *height),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color,
        }),
        Shape::Capsule { radius, height } => {
            e.cylinders.push(Cylinder {
                pose: pose_msg(pose),
                size: size(2.0 * radius, 2.0 * radius, *height),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color,
            });
            for z in [-height / 2.0, height / 2.0] {
                e.spheres.push(Sphere {
                    pose: pose_msg(&(pose * crate::math::translation(0.0, 0.0, z))),
                    size: size(2.0 * radius, 2.0 * radius, 2.0 * radius),
                    color,
                });
            }
        }
        Shape::Mesh {
            vertices,
            triangles,
        } => e.triangles.push(Triangles {
            pose: pose_msg(pose),
            points: vertices.iter().map(v3).collect(),
            color,
            indices: triangles.iter().flatten().copied().collect(),
        }),
    }
}

impl Entity {
    fn new(t: u64, id: String) -> Entity {
        Entity {
            timestamp: stamp(t),
            frame_id: WORLD_FRAME.to_string(),
            id,
            lifetime: stamp(0),
            frame_locked: false,
            cubes: Vec::new(),
            cylinders: Vec::new(),
            spheres: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
        }
    }
}

#[derive(Serialize)]
struct SceneMsg {
    deletions: Vec<Deletion>,
    entities: Vec<Entity>,
}

#[derive(Serialize)]
struct LogMsg<'a> {
    timestamp: Stamp,
    level: u8,
    message: &'a str,
    name: &'a str,
    file: &'a str,
    line: u32,
}

/// The robot's explicit collision shapes: translucent, so the skeleton shows through.
const ROBOT_GEOMETRY_COLOR: Color = Color {
    r: 0.55,
    g: 0.65,
    b: 0.8,
    a: 0.45,
};
const LINK_COLOR: Color = Color {
    r: 1.0,
    g: 0.55,
    b: 0.1,
    a: 1.0,
};
const JOINT_COLOR: Color = Color {
    r: 0.3,
    g: 0.3,
    b: 0.35,
    a: 1.0,
};
const PATH_COLOR: Color = Color {
    r: 0.1,
    g: 0.6,
    b: 1.0,
    a: 1.0,
};
const POINT_COLOR: Color = Color {
    r: 0.2,
    g: 0.8,
    b: 0.2,
    a: 1.0,
};
const OBSTACLE_COLOR: Color = Color {
    r: 0.55,
    g: 0.57,
    b: 0.6,
    a: 0.8,
};
const ATTACHED_COLOR: Color = Color {
    r: 0.9,
    g: 0.8,
    b: 0.1,
    a: 1.0,
};
const CONTACT_COLOR: Color = Color {
    r: 1.0,
    g: 0.0,
    b: 0.0,
    a: 1.0,
};
/// Diameter of a collision marker (m).
const CONTACT_DIAMETER: Real = 0.03;
/// Diameter of the link cylinders and joint spheres (m).
const LINK_DIAMETER: Real = 0.06;

impl Recorder {
    /// Creates (truncates) the file at `path` and writes the header, schemas and channels.
    pub fn create(path: &Path, opts: RecorderOptions) -> Result<Recorder, LogError> {
        // Written in place (a hard kill leaves the completed chunks recoverable), locked so
        // that a second writer gets an error instead of corrupting it (crate::files).
        let file = crate::files::create_locked(path).map_err(|source| LogError::Create {
            path: path.to_path_buf(),
            source,
        })?;
        let werr = |e: mcap::McapError| LogError::Write {
            path: path.to_path_buf(),
            message: read::describe_error(&e),
        };
        let (compression, level) = match opts.compression {
            Compression::Zstd => (Some(mcap::Compression::Zstd), 1),
            Compression::Lz4 => (Some(mcap::Compression::Lz4), 0),
            Compression::None => (None, 0),
        };
        let mut writer = mcap::WriteOptions::new()
            .compression(compression)
            .compression_level(level)
            .compression_threads(0)
            // An LZ4 frame carries a checksum of its uncompressed content (xxHash32, checked
            // by liblz4 when it decompresses), so the chunk's own CRC of the same bytes would be a
            // second pass over them for nothing; zstd frames and plain chunks keep the CRC.
            .calculate_chunk_crcs(opts.compression != Compression::Lz4)
            .chunk_size(Some(opts.chunk_bytes))
            .profile("")
            .create(BufWriter::new(file))
            .map_err(werr)?;
        let mut channel = |topic: &str, name: &str, schema: String| -> Result<u16, LogError> {
            let id = writer
                .add_schema(name, "jsonschema", schema.as_bytes())
                .map_err(werr)?;
            writer
                .add_channel(id, topic, "json", &BTreeMap::new())
                .map_err(werr)
        };
        let channels = Channels {
            joints: channel(
                "/joint_states",
                "robosim.JointState",
                schemas::joint_state(),
            )?,
            tcp: channel("/tcp", "robosim.TcpState", schemas::tcp_state())?,
            tf: channel(
                "/tf",
                "foxglove.FrameTransforms",
                schemas::frame_transforms(),
            )?,
            scene: channel("/scene", "foxglove.SceneUpdate", schemas::scene_update())?,
            scene_static: channel(
                "/scene/static",
                "foxglove.SceneUpdate",
                schemas::scene_update(),
            )?,
            log: channel("/log", "foxglove.Log", schemas::log())?,
        };
        let mut opts = opts;
        let r = &mut opts.rate;
        r.joints_every = r.joints_every.max(1);
        r.tf_every = r.tf_every.max(1);
        r.scene_every = r.scene_every.max(1);
        let out = Background::spawn(writer).map_err(|source| LogError::Create {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Recorder {
            path: path.to_path_buf(),
            out,
            batch: Batch::default(),
            finished: false,
            channels,
            opts,
            sequence: 0,
            cycles: 0,
            last_flush: 0.0,
            last_hand_over: 0.0,
            last_time: 0,
            metadata_written: false,
            path_points: Vec::new(),
            path_segments: 0,
            points: BTreeMap::new(),
            links: Vec::new(),
            robot_due: true,
            names_due: true,
            obstacles: Vec::new(),
            robot_geometry: Vec::new(),
            attached: None,
            contacts: Vec::new(),
            msg_start: 0,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The settings in force (rates clamped to at least 1).
    pub fn options(&self) -> &RecorderOptions {
        &self.opts
    }

    fn werr(&self, e: impl std::fmt::Display) -> LogError {
        LogError::Write {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    /// Writes the Metadata record `robosim` (once; later calls do nothing).
    pub fn metadata(&mut self, info: &RecordingInfo) -> Result<(), LogError> {
        if self.metadata_written {
            return Ok(());
        }
        self.metadata_written = true;
        let mut m = BTreeMap::new();
        m.insert("script".to_string(), info.script.clone());
        m.insert("robot".to_string(), info.robot.clone());
        m.insert("robot_file".to_string(), info.robot_file.clone());
        m.insert(
            "robosim_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        );
        let record = mcap::records::Metadata {
            name: "robosim".to_string(),
            metadata: m,
        };
        self.check_open()?;
        self.batch.ops.push(Op::Metadata(record));
        Ok(())
    }

    fn check_open(&self) -> Result<(), LogError> {
        if self.finished {
            return Err(self.werr("the recording is finished"));
        }
        Ok(())
    }

    /// Starts a message: its data is what follows in the batch.
    fn begin(&mut self) {
        self.msg_start = self.batch.data.len();
    }

    /// Queues the bytes written to the batch since [`Recorder::begin`] as a message on
    /// `channel` at `time` (ns). Times never go backwards. A full batch (`chunk_bytes`) goes
    /// to the writer thread at once.
    fn put(&mut self, channel: u16, time: u64) -> Result<(), LogError> {
        if let Err(e) = self.check_open() {
            self.batch.data.truncate(self.msg_start);
            return Err(e);
        }
        let time = time.max(self.last_time);
        self.last_time = time;
        self.batch.ops.push(Op::Message {
            channel,
            sequence: self.sequence,
            time,
            len: self.batch.data.len() - self.msg_start,
        });
        self.sequence = self.sequence.wrapping_add(1);
        if self.batch.data.len() as u64 >= self.opts.chunk_bytes {
            self.hand_over()?;
        }
        Ok(())
    }

    /// Sends the batch to the writer thread (waiting while it writes the previous one).
    fn hand_over(&mut self) -> Result<(), LogError> {
        let next = self.out.spare().unwrap_or_else(|| Batch {
            ops: Vec::with_capacity(self.batch.ops.len()),
            data: Vec::with_capacity(self.batch.data.len()),
        });
        let batch = std::mem::replace(&mut self.batch, next);
        let r = self.out.send(batch);
        r.map_err(|e| self.werr(e))
    }

    fn encode<T: Serialize>(&mut self, msg: &T) -> Result<(), LogError> {
        self.begin();
        if let Err(e) = serde_json::to_writer(&mut self.batch.data, msg) {
            self.batch.data.truncate(self.msg_start);
            return Err(self.werr(e));
        }
        Ok(())
    }

    /// Whether the next [`Recorder::cycle`] writes `/tf` or `/scene` (and so needs frames).
    pub fn next_cycle_needs_frames(&self) -> bool {
        let k = self.cycles + 1;
        let r = self.opts.rate;
        k % u64::from(r.tf_every) == 0 || k % u64::from(r.scene_every) == 0
    }

    /// Records one controller cycle, at the rates of [`RecordRate`].
    pub fn cycle(&mut self, c: &CycleData<'_>) -> Result<(), LogError> {
        self.cycles += 1;
        let k = self.cycles;
        let rate = self.opts.rate;
        let t = ns(c.time);
        if k % u64::from(rate.joints_every) == 0 {
            self.write_joints(t, c)?;
            self.put(self.channels.joints, t)?;
            self.names_due = false;
            self.write_tcp(t, c);
            self.put(self.channels.tcp, t)?;
        }
        if k % u64::from(rate.tf_every) == 0 {
            self.write_tf(t, c.frames, &c.world_from_user_base);
            self.put(self.channels.tf, t)?;
            self.path_points.push(c.world_from_tcp.translation.vector);
        }
        if k % u64::from(rate.scene_every) == 0 {
            self.write_scene(t, c.frames)?;
        }
        if c.time - self.last_flush >= self.opts.flush_every {
            self.last_flush = c.time;
            self.last_hand_over = c.time;
            self.batch.ops.push(Op::Flush);
            self.hand_over()?;
        } else if c.time - self.last_hand_over >= self.opts.flush_every / HAND_OVERS_PER_FLUSH {
            // Smaller hand-overs between flushes keep both threads busy (the controller
            // plans a move without emitting cycles, and the writer would wait meanwhile).
            self.last_hand_over = c.time;
            self.hand_over()?;
        }
        Ok(())
    }

    /// `/joint_states` into the batch (hand-written JSON, see [`json`]).
    fn write_joints(&mut self, t: u64, c: &CycleData<'_>) -> Result<(), LogError> {
        self.begin();
        let b = &mut self.batch.data;
        b.extend_from_slice(b"{\"timestamp\":");
        json::stamp(b, t);
        if self.names_due {
            b.extend_from_slice(b",\"name\":[");
            for (i, n) in c.joint_names.iter().enumerate() {
                if i > 0 {
                    b.push(b',');
                }
                json::string(b, n);
            }
            b.push(b']');
        }
        b.extend_from_slice(b",\"position\":");
        json::floats(b, c.q);
        b.extend_from_slice(b",\"velocity\":");
        json::floats(b, c.qd);
        b.extend_from_slice(b",\"acceleration\":");
        json::floats(b, c.qdd);
        b.push(b'}');
        Ok(())
    }

    /// `/tcp` into the batch.
    fn write_tcp(&mut self, t: u64, c: &CycleData<'_>) {
        self.begin();
        let b = &mut self.batch.data;
        b.extend_from_slice(b"{\"timestamp\":");
        json::stamp(b, t);
        b.extend_from_slice(b",\"frame_id\":\"world\",\"position\":");
        json::vec3(b, &c.world_from_tcp.translation.vector);
        b.extend_from_slice(b",\"orientation\":");
        json::quat(b, &c.world_from_tcp.rotation);
        b.extend_from_slice(b",\"speed\":");
        json::float(b, c.speed);
        b.extend_from_slice(b",\"angular_speed\":");
        json::float(b, c.angular_speed);
        b.push(b'}');
    }

    /// `/tf` into the batch: the chain, each frame relative to the one before, then the
    /// taught points (and user frames) relative to the world.
    fn write_tf(&mut self, t: u64, frames: &[NamedFrame], user_base: &Pose) {
        self.begin();
        let b = &mut self.batch.data;
        b.extend_from_slice(b"{\"transforms\":[");
        let mut first = true;
        let mut one = |b: &mut Vec<u8>, parent: &str, child: &str, rel: &Pose| {
            if !first {
                b.push(b',');
            }
            first = false;
            b.extend_from_slice(b"{\"timestamp\":");
            json::stamp(b, t);
            b.extend_from_slice(b",\"parent_frame_id\":");
            json::string(b, parent);
            b.extend_from_slice(b",\"child_frame_id\":");
            json::string(b, child);
            b.extend_from_slice(b",\"translation\":");
            json::vec3(b, &rel.translation.vector);
            b.extend_from_slice(b",\"rotation\":");
            json::quat(b, &rel.rotation);
            b.push(b'}');
        };
        let mut parent: Option<&NamedFrame> = None;
        for f in frames {
            match parent {
                Some(p) => one(
                    b,
                    &p.name,
                    &f.name,
                    &(p.world_from_frame.inverse() * f.world_from_frame),
                ),
                None => one(b, WORLD_FRAME, &f.name, &f.world_from_frame),
            }
            parent = Some(f);
        }
        one(b, WORLD_FRAME, USER_BASE_FRAME, user_base);
        for (name, pose) in &self.points {
            one(b, WORLD_FRAME, name, pose);
        }
        b.extend_from_slice(b"]}");
    }

    /// `/scene`: the TCP path since the last update; `/scene/static` again when a link
    /// changed (a new robot or tool, a prismatic joint moved).
    fn write_scene(&mut self, t: u64, frames: &[NamedFrame]) -> Result<(), LogError> {
        let mut changed = self.robot_due || self.links.len() + 1 != frames.len();
        if !changed {
            for (pair, (name, d)) in frames.windows(2).zip(&self.links) {
                let rel = pair[0].world_from_frame.inverse() * pair[1].world_from_frame;
                if *name != pair[0].name || (rel.translation.vector - d).norm() > 1e-9 {
                    changed = true;
                    break;
                }
            }
        }
        if changed {
            self.robot_due = false;
            self.links = frames
                .windows(2)
                .map(|pair| {
                    let rel = pair[0].world_from_frame.inverse() * pair[1].world_from_frame;
                    (pair[0].name.clone(), rel.translation.vector)
                })
                .collect();
            self.write_static(t)?;
        }
        // The path by hand (it is written 10 times a second): the same fields serde writes
        // for an `Entity` with one line strip, points to 6 decimals.
        self.begin();
        let b = &mut self.batch.data;
        b.extend_from_slice(b"{\"deletions\":[],\"entities\":[{\"timestamp\":");
        json::stamp(b, t);
        b.extend_from_slice(b",\"frame_id\":\"world\",\"id\":\"tcp_path/");
        json::uint(b, self.path_segments);
        b.extend_from_slice(
            b"\",\"lifetime\":{\"sec\":0,\"nsec\":0},\"frame_locked\":false,\"cubes\":[],\
              \"cylinders\":[],\"spheres\":[],\"lines\":[{\"type\":0,\"pose\":{\"position\":\
              {\"x\":0,\"y\":0,\"z\":0},\"orientation\":{\"x\":0,\"y\":0,\"z\":0,\"w\":1}},\
              \"thickness\":2,\"scale_invariant\":true,\"points\":[",
        );
        for (i, p) in self.path_points.iter().enumerate() {
            if i > 0 {
                b.push(b',');
            }
            json::vec3(b, p);
        }
        b.extend_from_slice(b"],\"color\":{\"r\":");
        json::float(b, PATH_COLOR.r);
        b.extend_from_slice(b",\"g\":");
        json::float(b, PATH_COLOR.g);
        b.extend_from_slice(b",\"b\":");
        json::float(b, PATH_COLOR.b);
        b.extend_from_slice(b",\"a\":");
        json::float(b, PATH_COLOR.a);
        b.extend_from_slice(b"}}],\"triangles\":[]}]}");
        self.path_segments += 1;
        if let Some(&last) = self.path_points.last() {
            self.path_points.clear();
            self.path_points.push(last);
        }
        self.put(self.channels.scene, t)
    }

    /// `/scene/static`: one complete snapshot of everything that does not move or moves
    /// only with `/tf` (so Foxglove's "latest message" after a seek shows all of it):
    /// deletes everything, then the robot links (frame-locked to their `/tf` frames), the
    /// obstacles, the attached object (frame-locked to `tcp`), taught points and collision
    /// markers.
    fn write_static(&mut self, t: u64) -> Result<(), LogError> {
        let mut entities = Vec::new();
        for (name, d) in &self.links {
            let mut e = Entity::new(t, format!("robot/{name}"));
            e.frame_id = name.clone();
            e.frame_locked = true;
            e.spheres.push(Sphere {
                pose: pose_msg(&Pose::identity()),
                size: V3 {
                    x: LINK_DIAMETER * 1.3,
                    y: LINK_DIAMETER * 1.3,
                    z: LINK_DIAMETER * 1.3,
                },
                color: JOINT_COLOR,
            });
            let len = d.norm();
            if len >= 1e-6 {
                e.cylinders.push(Cylinder {
                    pose: PoseMsg {
                        position: v3(&(d * 0.5)),
                        orientation: q4(&z_to(d)),
                    },
                    size: V3 {
                        x: LINK_DIAMETER,
                        y: LINK_DIAMETER,
                        z: len,
                    },
                    bottom_scale: 1.0,
                    top_scale: 1.0,
                    color: LINK_COLOR,
                });
            }
            entities.push(e);
        }
        for (i, o) in self.robot_geometry.iter().enumerate() {
            let mut e = Entity::new(t, format!("robot/{}/shape{i}", o.name));
            e.frame_id = o.name.clone();
            e.frame_locked = true;
            add_shape(&mut e, &o.shape, &o.placement, ROBOT_GEOMETRY_COLOR);
            entities.push(e);
        }
        for o in &self.obstacles {
            let mut e = Entity::new(t, format!("object/{}", o.name));
            add_shape(&mut e, &o.shape, &o.placement, OBSTACLE_COLOR);
            entities.push(e);
        }
        if let Some(o) = &self.attached {
            let mut e = Entity::new(t, format!("attached/{}", o.name));
            e.frame_id = "tcp".to_string();
            e.frame_locked = true;
            add_shape(&mut e, &o.shape, &o.placement, ATTACHED_COLOR);
            entities.push(e);
        }
        for (name, pose) in &self.points {
            let mut e = Entity::new(t, name.clone());
            e.spheres.push(Sphere {
                pose: pose_msg(pose),
                size: V3 {
                    x: 0.02,
                    y: 0.02,
                    z: 0.02,
                },
                color: POINT_COLOR,
            });
            entities.push(e);
        }
        for (i, (p, what)) in self.contacts.iter().enumerate() {
            let mut e = Entity::new(t, format!("collision/{i}: {what}"));
            e.spheres.push(Sphere {
                pose: pose_msg(&crate::math::pose_from_parts(Rotation::identity(), *p)),
                size: V3 {
                    x: CONTACT_DIAMETER,
                    y: CONTACT_DIAMETER,
                    z: CONTACT_DIAMETER,
                },
                color: CONTACT_COLOR,
            });
            entities.push(e);
        }
        self.encode(&SceneMsg {
            deletions: vec![Deletion {
                timestamp: stamp(t),
                kind: 1,
                id: String::new(),
            }],
            entities,
        })?;
        self.put(self.channels.scene_static, t)
    }

    /// A new robot follows: its joint names go into the next `/joint_states` and its links
    /// are drawn anew.
    pub fn robot_changed(&mut self) {
        self.robot_due = true;
        self.names_due = true;
        self.links.clear();
    }

    /// The cell changed: `obstacles` in the world, `attached` in the `tcp` frame. Written to
    /// `/scene/static` at once.
    pub fn cell(
        &mut self,
        time: Real,
        obstacles: Vec<SceneObject>,
        attached: Option<SceneObject>,
    ) -> Result<(), LogError> {
        self.obstacles = obstacles;
        self.attached = attached;
        self.write_static(ns(time))
    }

    /// The robot's explicit collision geometry (link shapes and the tool's), each in the
    /// frame named by its `name`: drawn on `/scene/static` beside the link skeleton, at once
    /// when it changed (the same shapes again write nothing).
    pub fn robot_geometry(&mut self, time: Real, shapes: Vec<SceneObject>) -> Result<(), LogError> {
        if shapes == self.robot_geometry {
            return Ok(());
        }
        self.robot_geometry = shapes;
        self.write_static(ns(time))
    }

    /// A collision marker (red sphere) at `point` (world, m) on `/scene/static`; `what`
    /// names the two bodies.
    pub fn collision(&mut self, time: Real, point: Vec3, what: &str) -> Result<(), LogError> {
        self.contacts.push((point, what.to_string()));
        self.write_static(ns(time))
    }

    /// Records a taught point: a `/tf` frame `point/NAME` from then on and a sphere on
    /// `/scene/static`.
    pub fn taught_point(
        &mut self,
        time: Real,
        name: &str,
        world_from_point: Pose,
    ) -> Result<(), LogError> {
        self.points
            .insert(format!("point/{name}"), world_from_point);
        self.write_static(ns(time))
    }

    /// Writes a `/log` line at `time` (s); `name` says who speaks (`script`, `controller`).
    pub fn log(
        &mut self,
        time: Real,
        level: Level,
        name: &str,
        message: &str,
        file: &str,
        line: u32,
    ) -> Result<(), LogError> {
        let t = ns(time);
        self.encode(&LogMsg {
            timestamp: stamp(t),
            level: level as u8,
            message,
            name,
            file,
            line,
        })?;
        self.put(self.channels.log, t)
    }

    /// Finishes the file (summary, footer) and reports any write error. Dropping the
    /// recorder does the same, silently.
    pub fn finish(mut self) -> Result<(), LogError> {
        self.finish_inner()
    }

    fn finish_inner(&mut self) -> Result<(), LogError> {
        if self.finished {
            return Ok(());
        }
        if !self.metadata_written {
            self.metadata_written = true;
            let record = mcap::records::Metadata {
                name: "robosim".to_string(),
                metadata: BTreeMap::from([(
                    "robosim_version".to_string(),
                    env!("CARGO_PKG_VERSION").to_string(),
                )]),
            };
            self.batch.ops.push(Op::Metadata(record));
        }
        self.finished = true;
        let sent = if self.batch.is_empty() {
            Ok(())
        } else {
            let batch = std::mem::take(&mut self.batch);
            self.out.send(batch)
        };
        // The thread's own result (summary, footer, the file flushed) comes first: it names
        // the first write error.
        let done = self.out.finish();
        done.and(sent).map_err(|e| self.werr(e))
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        let _ = self.finish_inner();
    }
}
