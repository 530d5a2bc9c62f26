//! Reading recordings back: a summary for `robosim log info`, CSV export, and recovery of a
//! file cut short by a hard kill.
//!
//! Every reader here streams the data section and does not need the summary, so it works on
//! complete and on truncated files alike: it reads every message of the completed chunks and
//! stops at the first record it cannot parse (the unterminated last chunk).

use super::LogError;
use mcap::sans_io::LinearReaderOptions;
use serde_json::Value;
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

fn rerr(path: &Path, e: impl std::fmt::Display) -> LogError {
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
fn for_each_message(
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
fn metadata(bytes: &[u8]) -> BTreeMap<String, BTreeMap<String, String>> {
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
/// one column per number in the JSON message (`position.shoulder_pan` style names where the
/// message lists joint names in `name`). Returns the number of rows.
pub fn export_csv(path: &Path, topic: &str, out: &mut dyn Write) -> Result<usize, LogError> {
    let mut header: Option<Vec<String>> = None;
    let mut topics = std::collections::BTreeSet::new();
    let mut rows = 0;
    let mut cells = Vec::new();
    let mut names = Vec::new();
    let mut joint_names: Vec<String> = Vec::new();
    let werr = |e: std::io::Error| LogError::Write {
        path: "CSV output".into(),
        message: e.to_string(),
    };
    for_each_message(path, |m| {
        topics.insert(m.channel.topic.clone());
        if m.channel.topic != topic {
            return Ok(());
        }
        let v: Value = serde_json::from_slice(&m.data).map_err(|e| {
            rerr(
                path,
                format!("{topic}: message is not JSON ({e}); only JSON channels export"),
            )
        })?;
        cells.clear();
        names.clear();
        // Joint names come in the first message after a robot is attached only.
        if let Some(a) = v.get("name").and_then(Value::as_array) {
            joint_names = a
                .iter()
                .filter_map(Value::as_str)
                .map(String::from)
                .collect();
        }
        flatten(&v, "", &joint_names, &mut names, &mut cells);
        if header.is_none() {
            let mut h = vec!["time".to_string()];
            h.extend(names.iter().cloned());
            writeln!(out, "{}", h.join(",")).map_err(werr)?;
            header = Some(h);
        }
        let mut line = format!("{:.9}", m.log_time as f64 * 1e-9);
        for c in &cells {
            line.push(',');
            line.push_str(c);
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

/// The numbers of a JSON value as (column name, text), depth first; `timestamp` and the
/// joint-name list are left out (time is the first column); top-level arrays as long as
/// `joint_names` are named after the joints.
fn flatten(
    v: &Value,
    prefix: &str,
    joint_names: &[String],
    names: &mut Vec<String>,
    cells: &mut Vec<String>,
) {
    let none: &[String] = &[];
    let jn = if prefix.is_empty() && !joint_names.is_empty() {
        Some(joint_names)
    } else {
        None
    };
    match v {
        Value::Object(map) => {
            for (k, x) in map {
                if prefix.is_empty() && (k == "timestamp" || k == "name") {
                    continue;
                }
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                match (x, jn) {
                    (Value::Array(a), Some(jn)) if a.len() == jn.len() => {
                        for (n, y) in jn.iter().zip(a) {
                            flatten(y, &format!("{key}.{n}"), none, names, cells);
                        }
                    }
                    _ => flatten(x, &key, none, names, cells),
                }
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                flatten(x, &format!("{prefix}.{i}"), none, names, cells);
            }
        }
        Value::Number(n) => {
            names.push(prefix.to_string());
            cells.push(n.to_string());
        }
        Value::Bool(b) => {
            names.push(prefix.to_string());
            cells.push(u8::from(*b).to_string());
        }
        Value::Null => {
            names.push(prefix.to_string());
            cells.push(String::new());
        }
        Value::String(_) => {}
    }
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
