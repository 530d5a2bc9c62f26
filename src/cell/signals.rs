//! Named I/O signals: digital and analog inputs and outputs, who may write them, and the
//! record of every change (the I/O timeline).
//!
//! * **Outputs** are written by programs (`set_out`, `pulse`, path triggers). An output owned
//!   by a robot is written only by that robot's task; one owned by the cell by any task.
//! * **Inputs** are written by the cell's devices (a gripper's `closed`, a light barrier, a
//!   distance sensor); a program reads them and may not write them.
//! * Any signal can be read and waited for (reading an output is allowed, as on a real
//!   controller), which is how tasks signal each other.
//!
//! Digital values are stored as 0.0 / 1.0 so both kinds share one representation.

use super::CellError;
use crate::math::Real;

/// The four kinds of signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SignalKind {
    DigitalIn,
    DigitalOut,
    AnalogIn,
    AnalogOut,
}

impl SignalKind {
    pub fn is_input(self) -> bool {
        matches!(self, SignalKind::DigitalIn | SignalKind::AnalogIn)
    }
    pub fn is_digital(self) -> bool {
        matches!(self, SignalKind::DigitalIn | SignalKind::DigitalOut)
    }
    /// The name used in cell files and messages.
    pub fn name(self) -> &'static str {
        match self {
            SignalKind::DigitalIn => "digital input",
            SignalKind::DigitalOut => "digital output",
            SignalKind::AnalogIn => "analog input",
            SignalKind::AnalogOut => "analog output",
        }
    }
    /// Parses `di`, `do`, `ai`, `ao` (or the long names).
    pub fn parse(s: &str) -> Option<SignalKind> {
        Some(match s {
            "di" | "digital_in" | "digital input" => SignalKind::DigitalIn,
            "do" | "digital_out" | "digital output" => SignalKind::DigitalOut,
            "ai" | "analog_in" | "analog input" => SignalKind::AnalogIn,
            "ao" | "analog_out" | "analog output" => SignalKind::AnalogOut,
            _ => return None,
        })
    }
}

/// A signal's declaration and current value.
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    pub name: String,
    pub kind: SignalKind,
    /// Who writes it: `cell` (any task), a robot's name (its task only) or a device's name.
    pub owner: String,
    pub value: Real,
    /// The controller I/O number it maps to when a program is exported, if given.
    pub port: Option<u32>,
}

/// One change of a signal's value: the I/O timeline.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalChange {
    /// Simulated time (s).
    pub time: Real,
    pub signal: String,
    pub value: Real,
    pub digital: bool,
    /// Who set it: a task (robot) name, a device name, or `cell`.
    pub who: String,
    /// The script line that caused it (0 for a device or a declaration).
    pub line: u32,
}

/// The signal table.
#[derive(Debug, Clone, Default)]
pub struct Signals {
    list: Vec<Signal>,
    changes: Vec<SignalChange>,
}

impl Signals {
    pub fn declare(&mut self, s: Signal) -> Result<(), CellError> {
        if s.name.trim().is_empty() {
            return Err(CellError::Invalid("a signal needs a non-empty name".into()));
        }
        if let Some(old) = self.list.iter().find(|o| o.name == s.name) {
            return Err(CellError::Invalid(format!(
                "signal {:?} is already declared (a {} owned by {})",
                s.name,
                old.kind.name(),
                old.owner
            )));
        }
        if !s.value.is_finite() {
            return Err(CellError::Invalid(format!(
                "signal {:?}: initial value {} is not a number",
                s.name, s.value
            )));
        }
        let mut s = s;
        if s.kind.is_digital() {
            s.value = if s.value != 0.0 { 1.0 } else { 0.0 };
        }
        self.list.push(s);
        Ok(())
    }

    pub fn list(&self) -> &[Signal] {
        &self.list
    }

    pub fn names(&self) -> Vec<String> {
        self.list.iter().map(|s| s.name.clone()).collect()
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    fn index(&self, name: &str) -> Result<usize, CellError> {
        self.list
            .iter()
            .position(|s| s.name == name)
            .ok_or_else(|| CellError::NoSuchSignal {
                name: name.to_string(),
                known: self.names(),
            })
    }

    pub fn get(&self, name: &str) -> Result<&Signal, CellError> {
        self.index(name).map(|i| &self.list[i])
    }

    pub fn value(&self, name: &str) -> Result<Real, CellError> {
        self.get(name).map(|s| s.value)
    }

    /// Every change since the start.
    pub fn changes(&self) -> &[SignalChange] {
        &self.changes
    }

    /// Sets a value without any permission check (devices and the cell itself); records a
    /// change when the value differs. Returns whether it changed.
    pub(super) fn force(
        &mut self,
        name: &str,
        value: Real,
        time: Real,
        who: &str,
        line: u32,
    ) -> Result<bool, CellError> {
        let i = self.index(name)?;
        let s = &mut self.list[i];
        let value = if s.kind.is_digital() {
            if value != 0.0 {
                1.0
            } else {
                0.0
            }
        } else {
            value
        };
        if s.value == value {
            return Ok(false);
        }
        s.value = value;
        self.changes.push(SignalChange {
            time,
            signal: name.to_string(),
            value,
            digital: s.kind.is_digital(),
            who: who.to_string(),
            line,
        });
        Ok(true)
    }

    /// Checks that task `task` may write `name` with a value of the given kind.
    pub(super) fn check_write(
        &self,
        name: &str,
        task: &str,
        digital: bool,
        value: Real,
    ) -> Result<(), CellError> {
        let s = self.get(name)?;
        if s.kind.is_input() {
            return Err(CellError::WriteInput {
                name: name.to_string(),
                owner: s.owner.clone(),
            });
        }
        if s.owner != "cell" && s.owner != task {
            return Err(CellError::Invalid(format!(
                "output {name:?} belongs to robot {:?}; task {task:?} may not set it",
                s.owner
            )));
        }
        if s.kind.is_digital() != digital {
            return Err(CellError::Invalid(format!(
                "{name:?} is a {}: set it with {}",
                s.kind.name(),
                if s.kind.is_digital() {
                    "true or false"
                } else {
                    "a number"
                }
            )));
        }
        if !value.is_finite() {
            return Err(CellError::Invalid(format!(
                "{name:?}: value {value} is not a number"
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sig(name: &str, kind: SignalKind, owner: &str) -> Signal {
        Signal {
            name: name.into(),
            kind,
            owner: owner.into(),
            value: 0.0,
            port: None,
        }
    }

    #[test]
    fn changes_are_recorded_once_per_change() {
        let mut s = Signals::default();
        s.declare(sig("a", SignalKind::DigitalOut, "cell")).unwrap();
        assert!(s.force("a", 1.0, 0.1, "left", 3).unwrap());
        assert!(!s.force("a", 5.0, 0.2, "left", 4).unwrap());
        assert!(s.force("a", 0.0, 0.3, "right", 5).unwrap());
        let c = s.changes();
        assert_eq!(c.len(), 2);
        assert_eq!((c[0].time, c[0].value, c[0].line), (0.1, 1.0, 3));
        assert_eq!((c[1].who.as_str(), c[1].value), ("right", 0.0));
    }

    #[test]
    fn writes_are_checked() {
        let mut s = Signals::default();
        s.declare(sig("in", SignalKind::DigitalIn, "gripper"))
            .unwrap();
        s.declare(sig("mine", SignalKind::DigitalOut, "left"))
            .unwrap();
        s.declare(sig("level", SignalKind::AnalogOut, "cell"))
            .unwrap();
        assert!(matches!(
            s.check_write("in", "left", true, 1.0),
            Err(CellError::WriteInput { .. })
        ));
        assert!(s.check_write("mine", "right", true, 1.0).is_err());
        assert!(s.check_write("mine", "left", true, 1.0).is_ok());
        assert!(s.check_write("level", "left", true, 1.0).is_err());
        let e = s.check_write("nope", "left", true, 1.0).unwrap_err();
        assert!(e.to_string().contains("in, mine, level"), "{e}");
        assert!(s
            .declare(sig("in", SignalKind::DigitalOut, "cell"))
            .is_err());
    }
}
