//! Pacing the live view in wall-clock time, and the stop input.
//!
//! With `--live` a move plays at its real speed: the capture waits before it streams each
//! cycle until the wall clock reaches that cycle's time (`--live-rate F`: F times faster;
//! `max`: no waiting). Waits are measured from an anchor (a wall-clock instant and the
//! simulated time it stands for), so sleeping late never accumulates into drift; when the
//! simulation falls more than [`RESYNC`] behind (the REPL waited for input, a long plan) the
//! anchor moves to now, so the next move starts at once instead of hurrying.
//!
//! The stop input is a flag the command line sets on Ctrl-C. While a paced move waits for
//! its next cycle the flag cuts the wait short; the capture streams that cycle and then holds
//! the controller there ([`crate::controller::CycleObserver::hold`]), so the robot stops where
//! the view shows it.

use crate::log::LiveServer;
use crate::math::Real;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How fast the live view plays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pace {
    /// Simulated seconds per wall-clock second (1: real time).
    Rate(Real),
    /// As fast as the simulation runs.
    Max,
}

/// A rate is a positive finite number ([`Pace::parse`] admits nothing else), so equality is
/// total.
impl Eq for Pace {}

impl Pace {
    /// `"max"`, or a positive number.
    pub fn parse(s: &str) -> Result<Pace, String> {
        if s.eq_ignore_ascii_case("max") {
            return Ok(Pace::Max);
        }
        match s.parse::<Real>() {
            Ok(f) if f.is_finite() && f > 0.0 => Ok(Pace::Rate(f)),
            _ => Err(format!(
                "live rate {s:?}: expected a positive factor (1 = real time, 2 = twice as fast) or \"max\""
            )),
        }
    }
}

/// A live view to run with: the server and how fast to play.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LiveView {
    pub server: LiveServer,
    pub pace: Pace,
}

/// Behind by more than this (wall-clock seconds), the pacer starts afresh from now.
pub const RESYNC: Real = 0.05;
/// The longest single sleep: the stop flag is looked at least this often.
const SLICE: Duration = Duration::from_millis(10);

/// Keeps the live view in wall-clock time (see the module doc).
#[derive(Debug)]
pub struct Pacer {
    pace: Pace,
    stop: &'static AtomicBool,
    /// A wall-clock instant and the simulated time (s) it stands for.
    anchor: Option<(Instant, Real)>,
}

impl Pacer {
    /// A pacer at `pace`; `stop` is the stop input (set by the command line on Ctrl-C).
    pub fn new(pace: Pace, stop: &'static AtomicBool) -> Pacer {
        Pacer {
            pace,
            stop,
            anchor: None,
        }
    }

    pub fn pace(&self) -> Pace {
        self.pace
    }

    /// Whether the stop input is set.
    pub fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Waits until the wall clock reaches the time of the cycle that ends at `time` (s) and
    /// lasted `dt` (s), or the stop input is set.
    pub fn wait_for(&mut self, time: Real, dt: Real) {
        let Pace::Rate(rate) = self.pace else {
            return;
        };
        let now = Instant::now();
        let (wall, sim) = match self.anchor {
            Some((wall, sim)) if time >= sim => {
                let due = wall + Duration::from_secs_f64((time - sim) / rate);
                if now.saturating_duration_since(due).as_secs_f64() > RESYNC {
                    (now, time - dt)
                } else {
                    (wall, sim)
                }
            }
            _ => (now, time - dt),
        };
        self.anchor = Some((wall, sim));
        let due = wall + Duration::from_secs_f64(((time - sim) / rate).max(0.0));
        loop {
            if self.stop_requested() {
                return;
            }
            let now = Instant::now();
            if now >= due {
                return;
            }
            std::thread::sleep((due - now).min(SLICE));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_parse_and_bad_ones_say_what_is_expected() {
        assert_eq!(Pace::parse("max"), Ok(Pace::Max));
        assert_eq!(Pace::parse("2.5"), Ok(Pace::Rate(2.5)));
        for bad in ["0", "-1", "fast", "inf", "NaN"] {
            let e = Pace::parse(bad).unwrap_err();
            assert!(e.contains("positive factor"), "{bad}: {e}");
        }
    }

    /// A set stop input cuts a wait short (a 10 s cycle returns at once).
    #[test]
    fn the_stop_input_ends_a_wait() {
        static STOP: AtomicBool = AtomicBool::new(true);
        let mut p = Pacer::new(Pace::Rate(1.0), &STOP);
        let start = Instant::now();
        p.wait_for(10.0, 10.0);
        assert!(start.elapsed() < Duration::from_secs(5));
        assert!(p.stop_requested());
    }
}
