//! Reading recordings back: a summary for `robosim log info`, CSV export (decoding the
//! protobuf messages), and recovery of a file cut short by a hard kill.
//!
//! Every reader here streams the data section and does not need the summary, so it works on
//! complete and on truncated files alike: it reads every message of the completed chunks and
//! stops at the first record it cannot parse (the unterminated last chunk).

use super::channels::{TcpState, TCP_STATE};
use super::LogError;
use foxglove::messages as fx;
use mcap::sans_io::LinearReaderOptions;
use prost::Message;
use std::collections::BTreeMap;
use std::io::{BufReader, BufWriter, Write};
use std::path::Path;

/// One channel of a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    pub topic: String,
    pub schema: String,
    pub schema_encoding: String,
    pub message_encoding: String,
    pub messages: u64,
}

/// What `robosim log info` prints.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FileInfo {
    /// Channels by id order.
    pub channels: Vec<ChannelInfo>,
    pub messages: u64,
    /// First and last log time (ns), if there are messages.
    pub time_range: Option<(u64, u64)>,
    /// The file ends with a summary and footer (false: cut short; `log recover` repairs it).
    pub complete: bool,
    /// The Metadata records (name → key → value).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
}

pub(super) fn rerr(path: &Path, e: impl std::fmt::Display) -> LogError {
    LogError::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn lenient_reader(
    path: &Path,
) -> Result<mcap::io::MessageReader<BufReader<std::fs::File>>, LogError> {
    let file = std::fs::File::open(path).map_err(|e| rerr(path, e))?;
    Ok(mcap::io::MessageReader::new_with_options(
        BufReader::new(file),
        LinearReaderOptions::default().with_skip_end_magic(true),
    ))
}

/// Every message that can be read, in file order, until the first damaged record; returns
/// whether reading stopped early.
pub(super) fn for_each_message(
    path: &Path,
    mut f: impl FnMut(&mcap::Message<'static>) -> Result<(), LogError>,
) -> Result<bool, LogError> {
    for m in lenient_reader(path)? {
        match m {
            Ok(m) => f(&m)?,
            Err(_) => return Ok(true),
        }
    }
    Ok(false)
}

/// The Metadata records before the first damaged record.
pub(super) fn metadata(bytes: &[u8]) -> BTreeMap<String, BTreeMap<String, String>> {
    let mut out = BTreeMap::new();
    let Ok(reader) = mcap::read::LinearReader::new_with_options(
        bytes,
        mcap::read::Options::IgnoreEndMagic.into(),
    ) else {
        return out;
    };
    for record in reader {
        match record {
            Ok(mcap::records::Record::Metadata(m)) => {
                out.insert(m.name.clone(), m.metadata.clone());
            }
            Ok(_) => {}
            Err(_) => break,
        }
    }
    out
}

/// Channels, schemas, message counts, time range and metadata of the recording at `path`.
pub fn info(path: &Path) -> Result<FileInfo, LogError> {
    let bytes = std::fs::read(path).map_err(|e| rerr(path, e))?;
    let complete = matches!(mcap::read::Summary::read(&bytes), Ok(Some(_)));
    let mut channels: BTreeMap<u16, ChannelInfo> = BTreeMap::new();
    let mut info = FileInfo {
        complete,
        metadata: metadata(&bytes),
        ..Default::default()
    };
    let mut range: Option<(u64, u64)> = None;
    let stopped = for_each_message(path, |m| {
        let c = channels.entry(m.channel.id).or_insert_with(|| ChannelInfo {
            topic: m.channel.topic.clone(),
            schema: m
                .channel
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default(),
            schema_encoding: m
                .channel
                .schema
                .as_ref()
                .map(|s| s.encoding.clone())
                .unwrap_or_default(),
            message_encoding: m.channel.message_encoding.clone(),
            messages: 0,
        });
        c.messages += 1;
        range = Some(match range {
            None => (m.log_time, m.log_time),
            Some((a, b)) => (a.min(m.log_time), b.max(m.log_time)),
        });
        Ok(())
    })?;
    if stopped && complete {
        return Err(rerr(path, "a damaged record inside a complete file"));
    }
    info.channels = channels.into_values().collect();
    info.messages = info.channels.iter().map(|c| c.messages).sum();
    info.time_range = range;
    Ok(info)
}

/// Writes the messages of `topic` as CSV to `out`: a `time` column (s, the log time), then
/// one column per field of the decoded message, numbers at full precision (the shortest text
/// that reads back as the same `f64`):
///
/// * `foxglove.JointStates`: `position.NAME`, `velocity.NAME`, `acceleration.NAME` per joint
///   (rad or m, per second, per second squared);
/// * `robosim.TcpState`: `position.x` … `orientation.w`, `speed`, `angular_speed`,
///   `linear_velocity.x` …, `angular_velocity.x` … (m, m/s, rad/s; world axes);
/// * `foxglove.FrameTransforms`: `CHILD.translation.x` … `CHILD.rotation.w` per frame;
/// * `foxglove.Log`: `level`, `name`, `file`, `line`, `message` (text quoted).
///
/// Columns come from the first message; later messages fill them by name (a cell a message
/// does not have stays empty). Returns the number of rows.
pub fn export_csv(path: &Path, topic: &str, out: &mut dyn Write) -> Result<usize, LogError> {
    let mut header: Option<Vec<String>> = None;
    let mut index: BTreeMap<String, usize> = BTreeMap::new();
    let mut topics = std::collections::BTreeSet::new();
    let mut rows = 0;
    let mut row: Vec<Cell> = Vec::new();
    let mut cells: Vec<(String, Cell)> = Vec::new();
    let werr = |e: std::io::Error| LogError::Write {
        path: "CSV output".into(),
        message: e.to_string(),
    };
    for_each_message(path, |m| {
        topics.insert(m.channel.topic.clone());
        if m.channel.topic != topic {
            return Ok(());
        }
        let schema = m
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.as_str())
            .unwrap_or("");
        cells.clear();
        decode_cells(schema, &m.data, &mut cells).map_err(|e| {
            rerr(
                path,
                format!(
                    "{topic}: cannot decode a {schema} message at {} ns: {e}",
                    m.log_time
                ),
            )
        })?;
        if header.is_none() {
            let mut h = vec!["time".to_string()];
            h.extend(cells.iter().map(|(n, _)| n.clone()));
            index = h
                .iter()
                .enumerate()
                .skip(1)
                .map(|(i, n)| (n.clone(), i - 1))
                .collect();
            writeln!(out, "{}", h.join(",")).map_err(werr)?;
            header = Some(h);
        }
        row.clear();
        row.resize(index.len(), Cell::Empty);
        for (name, c) in cells.drain(..) {
            if let Some(&i) = index.get(&name) {
                row[i] = c;
            }
        }
        let mut line = format!("{:.9}", m.log_time as f64 * 1e-9);
        for c in &row {
            line.push(',');
            c.write(&mut line);
        }
        writeln!(out, "{line}").map_err(werr)?;
        rows += 1;
        Ok(())
    })?;
    if header.is_none() && !topics.contains(topic) {
        return Err(LogError::NoSuchTopic {
            path: path.to_path_buf(),
            topic: topic.to_string(),
            known: topics.into_iter().collect::<Vec<_>>().join(", "),
        });
    }
    out.flush().map_err(werr)?;
    Ok(rows)
}

/// One CSV cell.
#[derive(Debug, Clone, PartialEq)]
enum Cell {
    Empty,
    Number(f64),
    Int(i64),
    Text(String),
}

impl Cell {
    fn write(&self, out: &mut String) {
        use std::fmt::Write as _;
        match self {
            Cell::Empty => {}
            // Rust's `{}` for f64 is the shortest text that parses back to the same value;
            // non-finite values are left empty (CSV readers disagree on spelling them).
            Cell::Number(x) if x.is_finite() => {
                let _ = write!(out, "{x}");
            }
            Cell::Number(_) => {}
            Cell::Int(i) => {
                let _ = write!(out, "{i}");
            }
            Cell::Text(t) => {
                out.push('"');
                out.push_str(&t.replace('"', "\"\""));
                out.push('"');
            }
        }
    }
}

fn vec_cells(prefix: &str, v: &Option<fx::Vector3>, cells: &mut Vec<(String, Cell)>) {
    let v = (*v).unwrap_or_default();
    for (k, x) in [("x", v.x), ("y", v.y), ("z", v.z)] {
        cells.push((format!("{prefix}.{k}"), Cell::Number(x)));
    }
}

fn quat_cells(prefix: &str, q: &Option<fx::Quaternion>, cells: &mut Vec<(String, Cell)>) {
    let q = (*q).unwrap_or_default();
    for (k, x) in [("x", q.x), ("y", q.y), ("z", q.z), ("w", q.w)] {
        cells.push((format!("{prefix}.{k}"), Cell::Number(x)));
    }
}

/// The cells of one message of schema `schema`.
fn decode_cells(schema: &str, data: &[u8], cells: &mut Vec<(String, Cell)>) -> Result<(), String> {
    let num = |x: Option<f64>| x.map(Cell::Number).unwrap_or(Cell::Empty);
    match schema {
        "foxglove.JointStates" => {
            let m = fx::JointStates::decode(data).map_err(|e| e.to_string())?;
            for (what, pick) in [("position", 0usize), ("velocity", 1), ("acceleration", 2)] {
                for j in &m.joints {
                    let v = [j.position, j.velocity, j.acceleration][pick];
                    cells.push((format!("{what}.{}", j.name), num(v)));
                }
            }
        }
        TCP_STATE => {
            let m = TcpState::decode(data).map_err(|e| e.to_string())?;
            let pose = m.pose.unwrap_or_default();
            vec_cells("position", &pose.position, cells);
            quat_cells("orientation", &pose.orientation, cells);
            cells.push(("speed".to_string(), Cell::Number(m.speed)));
            cells.push(("angular_speed".to_string(), Cell::Number(m.angular_speed)));
            vec_cells("linear_velocity", &m.linear_velocity, cells);
            vec_cells("angular_velocity", &m.angular_velocity, cells);
        }
        "foxglove.FrameTransforms" => {
            let m = fx::FrameTransforms::decode(data).map_err(|e| e.to_string())?;
            for t in &m.transforms {
                vec_cells(
                    &format!("{}.translation", t.child_frame_id),
                    &t.translation,
                    cells,
                );
                quat_cells(
                    &format!("{}.rotation", t.child_frame_id),
                    &t.rotation,
                    cells,
                );
            }
        }
        "foxglove.Log" => {
            let m = fx::Log::decode(data).map_err(|e| e.to_string())?;
            cells.push(("level".to_string(), Cell::Int(i64::from(m.level))));
            cells.push(("name".to_string(), Cell::Text(m.name)));
            cells.push(("file".to_string(), Cell::Text(m.file)));
            cells.push(("line".to_string(), Cell::Int(i64::from(m.line))));
            cells.push(("message".to_string(), Cell::Text(m.message)));
        }
        other => {
            return Err(format!(
                "{other} does not export as CSV (joint states, the TCP, frames and the log do)"
            ))
        }
    }
    Ok(())
}

/// What [`recover`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct Recovered {
    pub messages: u64,
    /// The input was cut short (false: it was complete and is copied as it is).
    pub was_truncated: bool,
}

/// Rewrites the recording `input` (complete, or cut short by a hard kill) into a complete
/// file `output`: every message of the completed chunks and the metadata, same channels.
pub fn recover(input: &Path, output: &Path) -> Result<Recovered, LogError> {
    let bytes = std::fs::read(input).map_err(|e| rerr(input, e))?;
    let was_truncated = !matches!(mcap::read::Summary::read(&bytes), Ok(Some(_)));
    let meta = metadata(&bytes);
    drop(bytes);
    let file = std::fs::File::create(output).map_err(|source| LogError::Create {
        path: output.to_path_buf(),
        source,
    })?;
    let werr = |e: mcap::McapError| LogError::Write {
        path: output.to_path_buf(),
        message: e.to_string(),
    };
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(1)
        .profile("")
        .create(BufWriter::new(file))
        .map_err(werr)?;
    for (name, m) in &meta {
        w.write_metadata(&mcap::records::Metadata {
            name: name.clone(),
            metadata: m.clone(),
        })
        .map_err(werr)?;
    }
    let mut messages = 0;
    for_each_message(input, |m| {
        messages += 1;
        w.write(m).map_err(werr)
    })?;
    w.finish().map_err(werr)?;
    w.into_inner().into_inner().map_err(|e| LogError::Write {
        path: output.to_path_buf(),
        message: e.error().to_string(),
    })?;
    Ok(Recovered {
        messages,
        was_truncated,
    })
}
