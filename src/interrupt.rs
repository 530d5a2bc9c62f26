//! The process-wide stop request: set by the command line's Ctrl-C handler, read by every
//! computation that can run long inside one call (a move's planning and collision checks, a
//! wait, sampled workspaces, numeric IK restarts) and by the script engine between
//! operations. A stopped computation returns an error naming the interruption; nothing
//! half-done is applied.
//!
//! Plain `std`, no knowledge of scripts: the controller, kinematics and world layers check
//! it without knowing who sets it.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// The flag itself (the Ctrl-C handler stores `true`; a new REPL input stores `false`).
pub fn flag() -> &'static AtomicBool {
    &REQUESTED
}

/// Whether a stop was requested.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}
