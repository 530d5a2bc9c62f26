//! The JSON schemas of the channels. Foxglove recognises its well-known schemas by name
//! (`foxglove.FrameTransforms`, ...); the bodies list the fields this recorder writes, with
//! the field names of Foxglove's published JSON schemas.

/// `{sec, nsec}` as Foxglove's JSON schemas spell a time.
const TIME: &str = r#"{"type":"object","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}}"#;
const VEC3: &str = r#"{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}}"#;
const QUAT: &str = r#"{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}"#;
const COLOR: &str = r#"{"type":"object","properties":{"r":{"type":"number"},"g":{"type":"number"},"b":{"type":"number"},"a":{"type":"number"}}}"#;

fn fill(template: &str) -> String {
    let pose =
        format!(r#"{{"type":"object","properties":{{"position":{VEC3},"orientation":{QUAT}}}}}"#);
    template
        .replace("$TIME", TIME)
        .replace("$VEC3", VEC3)
        .replace("$QUAT", QUAT)
        .replace("$COLOR", COLOR)
        .replace("$POSE", &pose)
}

/// `foxglove.FrameTransforms`.
pub fn frame_transforms() -> String {
    fill(
        r#"{"title":"foxglove.FrameTransforms","type":"object","properties":{"transforms":{"type":"array","items":{"title":"foxglove.FrameTransform","type":"object","properties":{"timestamp":$TIME,"parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":$VEC3,"rotation":$QUAT}}}}}"#,
    )
}

/// `foxglove.SceneUpdate` with the primitives used here: cubes, cylinders, spheres, lines
/// and triangle lists.
pub fn scene_update() -> String {
    fill(
        r#"{"title":"foxglove.SceneUpdate","type":"object","properties":{"deletions":{"type":"array","items":{"type":"object","properties":{"timestamp":$TIME,"type":{"type":"integer","description":"0 matching id, 1 all"},"id":{"type":"string"}}}},"entities":{"type":"array","items":{"title":"foxglove.SceneEntity","type":"object","properties":{"timestamp":$TIME,"frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":$TIME,"frame_locked":{"type":"boolean"},"cubes":{"type":"array","items":{"type":"object","properties":{"pose":$POSE,"size":$VEC3,"color":$COLOR}}},"cylinders":{"type":"array","items":{"type":"object","properties":{"pose":$POSE,"size":$VEC3,"bottom_scale":{"type":"number"},"top_scale":{"type":"number"},"color":$COLOR}}},"spheres":{"type":"array","items":{"type":"object","properties":{"pose":$POSE,"size":$VEC3,"color":$COLOR}}},"lines":{"type":"array","items":{"type":"object","properties":{"type":{"type":"integer"},"pose":$POSE,"thickness":{"type":"number"},"scale_invariant":{"type":"boolean"},"points":{"type":"array","items":$VEC3},"color":$COLOR}}},"triangles":{"type":"array","items":{"type":"object","properties":{"pose":$POSE,"points":{"type":"array","items":$VEC3},"color":$COLOR,"indices":{"type":"array","items":{"type":"integer","minimum":0}}}}}}}}}}"#,
    )
}

/// `foxglove.Log`.
pub fn log() -> String {
    fill(
        r#"{"title":"foxglove.Log","type":"object","properties":{"timestamp":$TIME,"level":{"type":"integer","description":"0 unknown, 1 debug, 2 info, 3 warning, 4 error, 5 fatal"},"message":{"type":"string"},"name":{"type":"string"},"file":{"type":"string"},"line":{"type":"integer","minimum":0}}}"#,
    )
}

/// `robosim.JointState`: one value per joint, in the robot file's joint order.
pub fn joint_state() -> String {
    fill(
        r#"{"title":"robosim.JointState","type":"object","properties":{"timestamp":$TIME,"name":{"type":"array","items":{"type":"string"},"description":"joint names, in the first message after the robot is attached (and not repeated)"},"position":{"type":"array","items":{"type":"number"},"description":"rad or m"},"velocity":{"type":"array","items":{"type":"number"},"description":"rad/s or m/s"},"acceleration":{"type":"array","items":{"type":"number"},"description":"rad/s² or m/s²"}}}"#,
    )
}

/// `robosim.TcpState`: the TCP pose in the world and its speeds.
pub fn tcp_state() -> String {
    fill(
        r#"{"title":"robosim.TcpState","type":"object","properties":{"timestamp":$TIME,"frame_id":{"type":"string"},"position":$VEC3,"orientation":$QUAT,"speed":{"type":"number","description":"m/s"},"angular_speed":{"type":"number","description":"rad/s"}}}"#,
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn schemas_are_valid_json() {
        for s in [
            super::frame_transforms(),
            super::scene_update(),
            super::log(),
            super::joint_state(),
            super::tcp_state(),
        ] {
            let v: serde_json::Value = serde_json::from_str(&s).expect("valid JSON");
            assert!(v["title"].is_string());
        }
    }
}
