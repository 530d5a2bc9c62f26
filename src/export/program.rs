//! A controller program read back: one robot's instructions in SI units (m, rad, s), each
//! with the file position it came from. The readers of the three languages produce it;
//! [`super::rhai::to_rhai`] turns it into a robosim program.

use crate::math::{Pose, Real};

/// An instruction and where it is in its file (1-based line and column).
#[derive(Debug, Clone, PartialEq)]
pub struct Stmt {
    pub line: u32,
    pub column: u32,
    pub instr: Instr,
}

/// A signal as a program names it.
#[derive(Debug, Clone, PartialEq)]
pub enum IoRef {
    /// By name (RAPID's signals).
    Name(String),
    /// By number: an output or input, digital or analog (`$OUT[3]`, `get_standard_digital_in(2)`).
    Port { output: bool, digital: bool, n: u32 },
}

impl std::fmt::Display for IoRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            IoRef::Name(n) => write!(f, "{n}"),
            IoRef::Port { output, digital, n } => write!(
                f,
                "{} {} {n}",
                if *digital { "digital" } else { "analog" },
                if *output { "output" } else { "input" }
            ),
        }
    }
}

/// Where a path trigger fires.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrigAt {
    /// Metres along the path from the start / before the end.
    DistanceFromStart(Real),
    DistanceFromEnd(Real),
    /// Seconds after the start / before the end.
    TimeFromStart(Real),
    TimeFromEnd(Real),
}

/// A path trigger: switch `io` to `value` (for `pulse` s) at a place on the move.
#[derive(Debug, Clone, PartialEq)]
pub struct Trig {
    pub at: TrigAt,
    pub io: IoRef,
    pub value: Real,
    pub pulse: Option<Real>,
}

/// A PTP target.
#[derive(Debug, Clone, PartialEq)]
pub enum PtpTarget {
    /// Joint values (rad / m).
    Joints(Vec<Real>),
    /// A TCP pose in the active base frame; the controller picks the solution closest to
    /// where the robot is (URScript's `movej(p[...])`, a KRL FRAME).
    Pose(Pose),
    /// A pose with KUKA Status and Turn.
    Kuka { pose: Pose, status: u32, turn: u32 },
    /// A pose with ABB confdata [cf1, cf4, cf6, cfx].
    Abb { pose: Pose, conf: [i32; 4] },
}

/// Motion parameters: PTP speed and acceleration are fractions (0, 1] of the joints'
/// maxima; LIN and CIRC speeds m/s and m/s². `zone`: m (`None`: exact stop).
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    pub speed: Real,
    pub accel: Real,
    pub zone: Option<Real>,
    pub triggers: Vec<Trig>,
}

/// One instruction.
#[derive(Debug, Clone, PartialEq)]
pub enum Instr {
    /// The tool (flange → TCP).
    Tool(Pose),
    /// The base (user) frame relative to the robot's placement.
    Base(Pose),
    /// The speed override (%).
    Override(Real),
    Ptp {
        target: PtpTarget,
        motion: Motion,
    },
    Lin {
        target: Pose,
        motion: Motion,
    },
    Circ {
        via: Pose,
        target: Pose,
        motion: Motion,
    },
    /// A dwell (s).
    Wait(Real),
    Set {
        io: IoRef,
        value: Real,
    },
    Pulse {
        io: IoRef,
        seconds: Real,
    },
    /// Wait until `io` has `value`; at most `timeout` s (an error then, or with `flag` the
    /// program goes on).
    WaitIn {
        io: IoRef,
        value: Real,
        timeout: Option<Real>,
        flag: bool,
    },
    /// A barrier with the tasks named (robot names).
    Sync {
        name: String,
        tasks: Vec<String>,
    },
    SyncMovesOn {
        name: String,
        tasks: Vec<String>,
    },
    SyncMovesOff,
}

/// The setup a file states (its `robosim-setup` line), all optional for hand-written files.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Setup {
    pub robot: Option<String>,
    /// A robot file name (`ur5`) or path.
    pub model: Option<String>,
    /// Where the robot stands in the cell.
    pub base: Option<Pose>,
    pub joints: Option<Vec<Real>>,
    pub signals: Vec<SignalSetup>,
}

/// A signal the setup line declares.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalSetup {
    pub name: String,
    /// `di`, `do`, `ai`, `ao`.
    pub kind: String,
    pub owner: String,
    pub port: u32,
    pub initial: Real,
}

/// One robot's program, read from `origin`.
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    pub origin: String,
    pub language: super::Language,
    pub setup: Setup,
    pub body: Vec<Stmt>,
    /// What was read but means nothing to the simulator (a comment naming a barrier a
    /// language cannot express, a message), with its line: reported, not run.
    pub ignored: Vec<(u32, String)>,
}

/// A file that cannot be read: where and what, with the offending token.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}:{line}:{column}: {message}")]
pub struct ParseError {
    pub origin: String,
    pub line: u32,
    pub column: u32,
    pub message: String,
}

/// Parses the JSON of a `robosim-setup` comment.
pub fn parse_setup(json: &str) -> Result<Setup, String> {
    let v: serde_json::Value =
        serde_json::from_str(json).map_err(|e| format!("robosim-setup: {e}"))?;
    let mut s = Setup {
        robot: v["robot"].as_str().map(str::to_string),
        model: v["model"].as_str().map(str::to_string),
        ..Default::default()
    };
    if let Some(b) = v["base"].as_array() {
        let n: Vec<Real> = b.iter().filter_map(|x| x.as_f64()).collect();
        if n.len() != 7 {
            return Err("robosim-setup: base needs [x, y, z, qw, qx, qy, qz]".into());
        }
        let q = crate::math::quat_from_wxyz(n[3], n[4], n[5], n[6]).map_err(|e| e.to_string())?;
        s.base = Some(crate::math::pose_from_parts(
            crate::math::rotation_from_quat(&q),
            crate::math::Vec3::new(n[0], n[1], n[2]),
        ));
    }
    if let Some(j) = v["joints"].as_array() {
        let q: Option<Vec<Real>> = j.iter().map(|x| x.as_f64()).collect();
        s.joints = Some(q.ok_or("robosim-setup: joints must be numbers (rad)")?);
    }
    if let Some(list) = v["signals"].as_array() {
        for x in list {
            s.signals.push(SignalSetup {
                name: x["name"]
                    .as_str()
                    .ok_or("robosim-setup: a signal needs a name")?
                    .to_string(),
                kind: x["kind"].as_str().unwrap_or("do").to_string(),
                owner: x["owner"].as_str().unwrap_or("cell").to_string(),
                port: x["port"].as_u64().unwrap_or(0) as u32,
                initial: x["initial"].as_f64().unwrap_or(0.0),
            });
        }
    }
    Ok(s)
}
