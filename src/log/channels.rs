//! The channels, defined once: topic, schema and units of each, in one table that every sink
//! is built from — the MCAP file ([`super::Recorder::create`]) and the live WebSocket view
//! ([`super::LiveServer`]). Nothing else names a topic or a schema, so the two cannot drift
//! apart.
//!
//! Every schema but one is a Foxglove well-known type, taken as published by the official SDK
//! (`foxglove::messages::*::get_schema()`: a protobuf `FileDescriptorSet`, byte for byte what
//! the SDK's own writer stores). The TCP's state has no well-known type; `robosim.TcpState`
//! is a protobuf message built here from the SDK's `foxglove.Pose` and `foxglove.Vector3`,
//! with its units in the descriptor's comments.

use foxglove::messages as fx;
use foxglove::Encode;
use prost::Message;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{
    DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet, SourceCodeInfo,
};
use std::collections::BTreeMap;
use std::sync::OnceLock;

/// The channels, in the order of [`channels`] (and of the channel ids in a file).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Topic {
    JointStates = 0,
    Tcp = 1,
    Tf = 2,
    Scene = 3,
    SceneStatic = 4,
    Log = 5,
}

impl Topic {
    pub const ALL: [Topic; 6] = [
        Topic::JointStates,
        Topic::Tcp,
        Topic::Tf,
        Topic::Scene,
        Topic::SceneStatic,
        Topic::Log,
    ];

    pub fn index(self) -> usize {
        self as usize
    }

    /// The definition of this channel.
    pub fn def(self) -> &'static ChannelDef {
        &channels()[self.index()]
    }
}

/// What a live client that subscribes late is sent at once (see [`super::LiveServer`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Latch {
    /// Nothing: only what comes after.
    None,
    /// The last message (the robot's state now, the complete static scene).
    Last,
    /// The last messages, up to this many (the TCP path, one segment per message).
    Recent(usize),
}

/// One channel: what the file's Schema and Channel records and the live server's
/// advertisement say.
#[derive(Debug, Clone)]
pub struct ChannelDef {
    pub topic: &'static str,
    pub schema_name: String,
    /// `protobuf`: `schema_data` is a binary `FileDescriptorSet`.
    pub schema_encoding: String,
    pub schema_data: Vec<u8>,
    /// `protobuf`.
    pub message_encoding: &'static str,
    /// Stored with the channel (MCAP channel metadata, the live advertisement): the units.
    pub metadata: BTreeMap<String, String>,
    pub latch: Latch,
}

fn def<T: Encode>(topic: &'static str, units: &str, latch: Latch) -> ChannelDef {
    let schema = T::get_schema().expect("every well-known type has a schema");
    ChannelDef {
        topic,
        schema_name: schema.name,
        schema_encoding: schema.encoding,
        schema_data: schema.data.into_owned(),
        message_encoding: "protobuf",
        metadata: BTreeMap::from([("units".to_string(), units.to_string())]),
        latch,
    }
}

/// The six channels, built once.
pub fn channels() -> &'static [ChannelDef; 6] {
    static CHANNELS: OnceLock<[ChannelDef; 6]> = OnceLock::new();
    CHANNELS.get_or_init(|| {
        [
            def::<fx::JointStates>(
                "/joint_states",
                "position rad (revolute joints) or m (prismatic); velocity rad/s or m/s; acceleration rad/s² or m/s²",
                Latch::Last,
            ),
            ChannelDef {
                topic: "/tcp",
                schema_name: TCP_STATE.to_string(),
                schema_encoding: "protobuf".to_string(),
                schema_data: tcp_state_descriptor(),
                message_encoding: "protobuf",
                metadata: BTreeMap::from([(
                    "units".to_string(),
                    "pose in frame_id (world): position m, orientation unit quaternion; speed and linear_velocity m/s; angular_speed and angular_velocity rad/s (world axes)".to_string(),
                )]),
                latch: Latch::Last,
            },
            def::<fx::FrameTransforms>(
                "/tf",
                "translation m, rotation unit quaternion; each frame relative to its parent",
                Latch::Last,
            ),
            def::<fx::SceneUpdate>(
                "/scene",
                "m; the TCP path, one line strip per message",
                Latch::Recent(PATH_SEGMENTS_LATCHED),
            ),
            def::<fx::SceneUpdate>(
                "/scene/static",
                "m; a complete snapshot of the cell per message",
                Latch::Last,
            ),
            def::<fx::Log>("/log", "time: simulated", Latch::None),
        ]
    })
}

/// TCP path segments a late live client gets (10 per simulated second at the default rate:
/// the last five minutes of motion).
pub const PATH_SEGMENTS_LATCHED: usize = 3000;

/// The schema name of the `/tcp` messages.
pub const TCP_STATE: &str = "robosim.TcpState";

/// `robosim.TcpState`, as protobuf: the TCP's pose and speeds in one message per cycle.
#[derive(Clone, PartialEq, Message)]
pub struct TcpState {
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<fx::Timestamp>,
    /// The frame the pose and velocities are given in (`world`).
    #[prost(string, tag = "2")]
    pub frame_id: String,
    #[prost(message, optional, tag = "3")]
    pub pose: Option<fx::Pose>,
    /// m/s
    #[prost(double, tag = "4")]
    pub speed: f64,
    /// rad/s
    #[prost(double, tag = "5")]
    pub angular_speed: f64,
    /// m/s, world axes
    #[prost(message, optional, tag = "6")]
    pub linear_velocity: Option<fx::Vector3>,
    /// rad/s, world axes
    #[prost(message, optional, tag = "7")]
    pub angular_velocity: Option<fx::Vector3>,
}

/// The `FileDescriptorSet` of `robosim/TcpState.proto` and the files it imports (taken from
/// the SDK's own descriptors of `foxglove.Pose` and `foxglove.FrameTransform`).
fn tcp_state_descriptor() -> Vec<u8> {
    let mut files: Vec<FileDescriptorProto> = Vec::new();
    for set in [
        fx::Pose::get_schema(),
        fx::Vector3::get_schema(),
        fx::FrameTransform::get_schema(),
    ] {
        let set = set.expect("schema");
        let set = FileDescriptorSet::decode(&*set.data).expect("the SDK's descriptors decode");
        for f in set.file {
            if f.name() != "foxglove/FrameTransform.proto"
                && !files.iter().any(|g| g.name == f.name)
            {
                files.push(f);
            }
        }
    }
    let field = |name: &str, number: i32, ty: Type, type_name: Option<&str>| FieldDescriptorProto {
        name: Some(name.to_string()),
        number: Some(number),
        label: Some(Label::Optional as i32),
        r#type: Some(ty as i32),
        type_name: type_name.map(str::to_string),
        json_name: Some(name.to_string()),
        ..Default::default()
    };
    let fields = vec![
        field(
            "timestamp",
            1,
            Type::Message,
            Some(".google.protobuf.Timestamp"),
        ),
        field("frame_id", 2, Type::String, None),
        field("pose", 3, Type::Message, Some(".foxglove.Pose")),
        field("speed", 4, Type::Double, None),
        field("angular_speed", 5, Type::Double, None),
        field(
            "linear_velocity",
            6,
            Type::Message,
            Some(".foxglove.Vector3"),
        ),
        field(
            "angular_velocity",
            7,
            Type::Message,
            Some(".foxglove.Vector3"),
        ),
    ];
    let comments = [
        "Simulated time of the controller cycle",
        "Frame the pose and the velocities are given in (world)",
        "TCP pose in frame_id: position in m, orientation as a unit quaternion",
        "TCP speed in m/s",
        "TCP angular speed in rad/s",
        "TCP linear velocity in m/s, axes of frame_id",
        "TCP angular velocity in rad/s, axes of frame_id",
    ];
    let mut locations = vec![prost_types::source_code_info::Location {
        path: vec![4, 0],
        leading_comments: Some(
            " The tool centre point of a robosim controller at one interpolation cycle\n"
                .to_string(),
        ),
        ..Default::default()
    }];
    for (i, c) in comments.iter().enumerate() {
        locations.push(prost_types::source_code_info::Location {
            path: vec![4, 0, 2, i as i32],
            leading_comments: Some(format!(" {c}\n")),
            ..Default::default()
        });
    }
    files.push(FileDescriptorProto {
        name: Some("robosim/TcpState.proto".to_string()),
        package: Some("robosim".to_string()),
        dependency: vec![
            "foxglove/Pose.proto".to_string(),
            "foxglove/Vector3.proto".to_string(),
            "google/protobuf/timestamp.proto".to_string(),
        ],
        message_type: vec![DescriptorProto {
            name: Some("TcpState".to_string()),
            field: fields,
            ..Default::default()
        }],
        source_code_info: Some(SourceCodeInfo {
            location: locations,
        }),
        syntax: Some("proto3".to_string()),
        ..Default::default()
    });
    FileDescriptorSet { file: files }.encode_to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The TCP descriptor names every file it imports, and the imports are in the set: a
    /// reader can resolve `robosim.TcpState` from the file alone.
    #[test]
    fn the_tcp_descriptor_is_self_contained() {
        let set = FileDescriptorSet::decode(&*tcp_state_descriptor()).unwrap();
        let names: Vec<&str> = set.file.iter().map(|f| f.name()).collect();
        let ours = set.file.last().unwrap();
        assert_eq!(ours.name(), "robosim/TcpState.proto");
        for dep in &ours.dependency {
            assert!(
                names.contains(&dep.as_str()),
                "{dep} missing from {names:?}"
            );
        }
        assert!(names.contains(&"foxglove/Quaternion.proto"), "{names:?}");
        // Each imported file appears once.
        let mut sorted = names.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len());
    }

    #[test]
    fn topics_index_the_table() {
        for t in Topic::ALL {
            assert_eq!(channels()[t.index()].topic, t.def().topic);
        }
        assert_eq!(Topic::Tcp.def().schema_name, TCP_STATE);
        assert_eq!(Topic::Tf.def().schema_name, "foxglove.FrameTransforms");
    }
}
