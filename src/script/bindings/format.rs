//! Numbers for people: `fmt(x, decimals)` gives text with a fixed number of decimals (never
//! `-0.00`), for a number or an array of numbers; `round_to(x, decimals)` gives the rounded
//! number. Values the API returns are never rounded: a script rounds what it prints.
//!
//! ```rhai
//! print(`cycle time ${fmt(cycle_time(), 2)} s`);        // cycle time 17.98 s
//! print(`joints ${fmt(joints().map(|q| to_deg(q)), 1)}°`); // joints [0.0, -90.0, ...]°
//! ```

use super::display::fixed;
use super::{fail, num, reg, Fallible};
use crate::math::Real;
use rhai::{Array, Dynamic, Engine, INT};

/// Decimals accepted by `fmt` and `round_to`.
const MAX_DECIMALS: INT = 15;

fn decimals(d: INT, what: &str) -> Fallible<usize> {
    if (0..=MAX_DECIMALS).contains(&d) {
        Ok(d as usize)
    } else {
        Err(fail(format!(
            "{what}: {d} decimals: expected 0 to {MAX_DECIMALS}"
        )))
    }
}

/// `x` with `d` decimals; non-finite values as Rust prints them (`inf`, `NaN`).
fn text(x: Real, d: usize) -> String {
    if x.is_finite() {
        fixed(x, d)
    } else {
        x.to_string()
    }
}

pub fn register(engine: &mut Engine) {
    reg!(
        engine,
        "fmt",
        ["x: number", "decimals: int", "string"],
        |x: Dynamic, d: INT| -> Fallible<String> { Ok(text(num(&x, "fmt")?, decimals(d, "fmt")?)) }
    );
    reg!(
        engine,
        "fmt",
        ["xs: array of numbers", "decimals: int", "string"],
        |xs: Array, d: INT| -> Fallible<String> {
            let d = decimals(d, "fmt")?;
            let parts = xs
                .iter()
                .enumerate()
                .map(|(i, x)| Ok(text(num(x, &format!("fmt: element {i}"))?, d)))
                .collect::<Fallible<Vec<_>>>()?;
            Ok(format!("[{}]", parts.join(", ")))
        }
    );
    reg!(
        engine,
        "round_to",
        ["x: number", "decimals: int", "f64"],
        |x: Dynamic, d: INT| -> Fallible<Real> {
            let x = num(&x, "round_to")?;
            let d = decimals(d, "round_to")?;
            // Through the decimal text, so 2.675 rounds as it prints (the nearest double).
            Ok(text(x, d).parse().unwrap_or(x))
        }
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_rounds_and_drops_the_sign_of_zero() {
        assert_eq!(text(17.979999999999816, 2), "17.98");
        assert_eq!(text(-0.001, 2), "0.00");
        assert_eq!(text(Real::INFINITY, 2), "inf");
    }
}
