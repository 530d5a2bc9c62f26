//! The limits robosim adds to Rhai's own: the output budget of `print` and `debug`, and the
//! watch on values that Rhai's data-size checks miss.
//!
//! Rhai checks string, array and map sizes when a value is built, returned or changed by a
//! call, but not when `m[key] = value` adds an entry to a map (or `m.inner[key] = value` to
//! a nested one), and it has no limit on how deeply arrays and maps nest (`a = [a]` in a
//! loop builds a value whose printing or comparison overflows the native stack). The
//! [`ValueWatch`] runs on every variable access (Rhai's `on_var` hook):
//!
//! * the accessed value's own length is checked every time (O(1)): a map with more than
//!   [`super::MAX_MAP_SIZE`] entries is an error at the next access after the insertion;
//! * its nested content (map entries at any depth, and the nesting depth) is measured by an
//!   iterative walk, not on every access but after `nodes / 4 + 16` accesses of that
//!   variable (`nodes`: what the last walk visited), or at every access once it is nested
//!   more than half of [`super::MAX_VALUE_NESTING`]. An entry needs an access, so a nested
//!   map can pass the limit by at most a quarter of the value's size before the walk sees
//!   it, and the work stays proportional to the accesses (no quadratic cost).

use rhai::{Dynamic, EvalAltResult, Position};
use std::cell::{Cell, RefCell};
use std::collections::HashMap;

/// What `print` and `debug` have written in the current run (or REPL input), shared by the
/// print hooks and the progress hook.
#[derive(Default)]
pub(crate) struct OutputBudget {
    pub(crate) used: Cell<usize>,
}

impl OutputBudget {
    /// Counts `n` more bytes; `false` once the run's output passes [`super::MAX_OUTPUT_BYTES`].
    pub(crate) fn spend(&self, n: usize) -> bool {
        let used = self.used.get().saturating_add(n);
        self.used.set(used);
        used <= super::MAX_OUTPUT_BYTES
    }

    pub(crate) fn exceeded(&self) -> bool {
        self.used.get() > super::MAX_OUTPUT_BYTES
    }
}

/// Per variable name: accesses since the last walk, and how many are allowed before the next.
#[derive(Default)]
pub(crate) struct ValueWatch {
    debt: RefCell<HashMap<String, (usize, usize)>>,
}

/// What a walk found.
struct Measure {
    map_entries: usize,
    nodes: usize,
    depth: usize,
}

fn too_large(what: &str) -> Box<EvalAltResult> {
    Box::new(EvalAltResult::ErrorDataTooLarge(
        what.into(),
        Position::NONE,
    ))
}

fn too_deep() -> Box<EvalAltResult> {
    Box::new(EvalAltResult::ErrorRuntime(
        format!(
            "script stopped: a value nested more than {} levels deep (arrays or maps inside each other)",
            super::MAX_VALUE_NESTING
        )
        .into(),
        Position::NONE,
    ))
}

/// Walks `v` (recursion bounded by the nesting limit: deeper is an error before the next
/// level is entered), stopping with an error as soon as the nesting passes the limit or the
/// map entries pass theirs.
fn measure(v: &Dynamic, depth: usize, m: &mut Measure) -> Result<(), Box<EvalAltResult>> {
    m.nodes += 1;
    if let Some(a) = v.read_lock::<rhai::Array>() {
        m.depth = m.depth.max(depth);
        if depth > super::MAX_VALUE_NESTING {
            return Err(too_deep());
        }
        m.nodes += a.len();
        for e in a
            .iter()
            .filter(|e| e.is_array() || e.is_map() || e.is_shared())
        {
            measure(e, depth + 1, m)?;
        }
    } else if let Some(map) = v.read_lock::<rhai::Map>() {
        m.depth = m.depth.max(depth);
        if depth > super::MAX_VALUE_NESTING {
            return Err(too_deep());
        }
        m.nodes += map.len();
        m.map_entries += map.len();
        if m.map_entries > super::MAX_MAP_SIZE {
            return Err(too_large("Size of object map"));
        }
        for e in map
            .values()
            .filter(|e| e.is_array() || e.is_map() || e.is_shared())
        {
            measure(e, depth + 1, m)?;
        }
    }
    Ok(())
}

impl ValueWatch {
    /// Checks the variable `name` holding `v` (see the module doc).
    pub(crate) fn check(&self, name: &str, v: &Dynamic) -> Result<(), Box<EvalAltResult>> {
        let is_container = v.is_array() || v.is_map() || v.is_shared();
        if !is_container {
            return Ok(());
        }
        if let Some(m) = v.read_lock::<rhai::Map>() {
            if m.len() > super::MAX_MAP_SIZE {
                return Err(too_large("Size of object map"));
            }
        } else if !v.is_array() && !v.is_map() {
            // A shared value holding something else.
            if v.read_lock::<rhai::Array>().is_none() {
                return Ok(());
            }
        }
        let mut debt = self.debt.borrow_mut();
        let due = match debt.get_mut(name) {
            Some((since, allowed)) => {
                *since += 1;
                *since > *allowed
            }
            None => true,
        };
        if !due {
            return Ok(());
        }
        let mut m = Measure {
            map_entries: 0,
            nodes: 0,
            depth: 0,
        };
        measure(v, 1, &mut m)?;
        let allowed = if 2 * m.depth > super::MAX_VALUE_NESTING {
            0
        } else {
            m.nodes / 4 + 16
        };
        debt.insert(name.to_string(), (0, allowed));
        Ok(())
    }
}
