//! [`ScriptError`]: one error type for everything that can stop a script, with the script
//! position kept, and the translation of Rhai's errors into plain words (which limit was hit
//! and its value; which signatures exist when a function is called with the wrong types).

use rhai::{Engine, EvalAltResult, ParseError, ParseErrorType, Position};

/// A script failed: where (file, line, column when known) and why.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{origin}{}: {message}", position_suffix(*.line, *.column))]
pub struct ScriptError {
    pub origin: String,
    pub line: Option<usize>,
    pub column: Option<usize>,
    pub message: String,
}

fn position_suffix(line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!(":{l}:{c}"),
        (Some(l), None) => format!(":{l}"),
        _ => String::new(),
    }
}

/// The limits a run was started with, for the messages.
pub struct Limits {
    pub max_operations: u64,
}

/// What the program had when it failed, for suggestions: an unknown variable that is the
/// name of a taught point or a named configuration was most likely meant as a string.
#[derive(Debug, Clone, Default)]
pub struct Hints {
    /// Taught point names and the robot's named configurations.
    pub names: Vec<String>,
    /// The program text (to name the call around an unknown variable).
    pub source: String,
}

fn at(origin: &str, pos: Position, message: String) -> ScriptError {
    ScriptError {
        origin: origin.to_string(),
        line: pos.line(),
        column: pos.position(),
        message,
    }
}

/// A syntax error.
pub fn from_parse(err: &ParseError, origin: &str) -> ScriptError {
    at(origin, err.position(), parse_message(err.err_type()))
}

fn parse_message(t: &ParseErrorType) -> String {
    match t {
        ParseErrorType::ExprTooDeep => format!(
            "syntax error: expression nested too deeply (more than {} levels at the top level, {} inside functions)",
            super::MAX_EXPR_DEPTHS.0,
            super::MAX_EXPR_DEPTHS.1
        ),
        ParseErrorType::LiteralTooLarge(what, max) => {
            format!("syntax error: {} is longer than the limit of {max}", what.to_lowercase())
        }
        ParseErrorType::Reserved(s) if s == "eval" => {
            "syntax error: `eval` is disabled in robosim scripts".to_string()
        }
        other => format!("syntax error: {other}"),
    }
}

/// A runtime error, with the position where it happened in `origin`.
pub fn from_eval(
    err: &EvalAltResult,
    origin: &str,
    engine: &Engine,
    limits: &Limits,
    hints: &Hints,
) -> ScriptError {
    let mut context = Vec::new();
    let (message, pos) = describe(err, origin, engine, limits, &mut context);
    let message = match innermost(err) {
        EvalAltResult::ErrorVariableNotFound(name, _) if hints.names.contains(name) => {
            let call = enclosing_call(&hints.source, pos)
                .map(|f| format!("{f}(\"{name}\")"))
                .unwrap_or_else(|| format!("\"{name}\""));
            format!("{message}: did you mean {call}? ({name} is a taught point or named configuration; names are strings)")
        }
        _ => message,
    };
    let mut message = message;
    for c in context {
        message.push('\n');
        message.push_str(&c);
    }
    at(origin, pos, message)
}

/// The error at the bottom of a chain of function-call and module errors.
fn innermost(err: &EvalAltResult) -> &EvalAltResult {
    match err {
        EvalAltResult::ErrorInFunctionCall(_, _, inner, _)
        | EvalAltResult::ErrorInModule(_, inner, _) => innermost(inner),
        other => other,
    }
}

/// The name of the function whose argument list contains `pos` in `source`: `move_lin` for
/// the `P1` of `move_lin(P1)`.
fn enclosing_call(source: &str, pos: Position) -> Option<String> {
    let line = source.lines().nth(pos.line()?.checked_sub(1)?)?;
    let col = pos.position()?.saturating_sub(1);
    let before: String = line.chars().take(col).collect();
    let mut depth = 0usize;
    let open = before.char_indices().rev().find_map(|(i, c)| {
        match c {
            ')' => depth += 1,
            '(' if depth == 0 => return Some(i),
            '(' => depth -= 1,
            _ => {}
        }
        None
    })?;
    let head = before[..open].trim_end();
    let name: String = head
        .chars()
        .rev()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect();
    (!name.is_empty()).then_some(name)
}

/// The innermost message and the best position inside `origin`; call and module context
/// (outermost last) is pushed to `context`.
fn describe(
    err: &EvalAltResult,
    origin: &str,
    engine: &Engine,
    limits: &Limits,
    context: &mut Vec<String>,
) -> (String, Position) {
    match err {
        EvalAltResult::ErrorInFunctionCall(name, src, inner, pos) => {
            let (msg, inner_pos) = describe(inner, origin, engine, limits, context);
            let same_file = src.is_empty() || src == origin;
            let name = if name.starts_with("anon$") {
                "a closure"
            } else {
                name.as_str()
            };
            if same_file {
                context.push(format!("  in call to {name}{}", line_note(*pos)));
                (msg, if inner_pos.is_none() { *pos } else { inner_pos })
            } else {
                context.push(format!(
                    "  in {name} of module '{src}'{}",
                    line_note(inner_pos)
                ));
                (msg, *pos)
            }
        }
        EvalAltResult::ErrorInModule(name, inner, pos) => {
            let (msg, inner_pos) = describe(inner, origin, engine, limits, context);
            context.push(format!("  in module '{name}'{}", line_note(inner_pos)));
            (msg, *pos)
        }
        EvalAltResult::ErrorParsing(t, pos) => (parse_message(t), *pos),
        other => (message(other, engine, limits), other.position()),
    }
}

fn line_note(pos: Position) -> String {
    match (pos.line(), pos.position()) {
        (Some(l), Some(c)) => format!(" (line {l}, column {c})"),
        (Some(l), None) => format!(" (line {l})"),
        _ => String::new(),
    }
}

/// The message of a leaf error, without Rhai's position suffix.
fn message(err: &EvalAltResult, engine: &Engine, limits: &Limits) -> String {
    match err {
        EvalAltResult::ErrorRuntime(d, _) => match d.clone().into_immutable_string() {
            Ok(s) if !s.is_empty() => s.to_string(),
            Ok(_) => "runtime error".to_string(),
            Err(_) => format!("thrown: {d}"),
        },
        EvalAltResult::ErrorTooManyOperations(_) => format!(
            "script stopped: more than {} operations (a runaway loop?)",
            limits.max_operations
        ),
        EvalAltResult::ErrorStackOverflow(_) => format!(
            "script stopped: more than {} nested function calls (runaway recursion?)",
            super::MAX_CALL_LEVELS
        ),
        EvalAltResult::ErrorTooManyModules(_) => {
            format!(
                "script stopped: more than {} modules imported",
                super::MAX_MODULES
            )
        }
        EvalAltResult::ErrorDataTooLarge(what, _) => {
            let what = what.to_lowercase();
            let limit = if what.contains("string") {
                format!(
                    "a string longer than {} bytes (1 MiB)",
                    super::MAX_STRING_SIZE
                )
            } else if what.contains("array") {
                format!("an array with more than {} elements", super::MAX_ARRAY_SIZE)
            } else if what.contains("map") {
                format!(
                    "an object map with more than {} entries",
                    super::MAX_MAP_SIZE
                )
            } else {
                format!("{what} too large")
            };
            format!("script stopped: {limit}")
        }
        // The reason travels as the token (`ScriptOptions::timeout`, the output cap); Ctrl-C
        // sends none.
        EvalAltResult::ErrorTerminated(token, _) => match token.clone().into_immutable_string() {
            Ok(reason) if reason.as_str() == super::STOP_OUTPUT => format!(
                "script stopped: more than {} of output from print and debug",
                crate::files::fmt_bytes(super::MAX_OUTPUT_BYTES as u64)
            ),
            Ok(reason) => format!("script stopped: {reason}"),
            Err(_) => "script stopped: interrupted".to_string(),
        },
        EvalAltResult::ErrorFunctionNotFound(sig, _) => {
            let mut msg = format!("function not found: {}", tidy_call(sig));
            let available = signatures_named(engine, fn_name(sig));
            if available.is_empty() {
                if let Some(s) = suggest_function(engine, fn_name(sig)) {
                    msg.push_str(&format!("; did you mean {s}?"));
                }
            } else {
                msg.push_str("\navailable:");
                for s in available {
                    msg.push_str("\n  ");
                    msg.push_str(&s);
                }
                msg.push_str("\n(integers are accepted wherever a number is expected)");
            }
            msg
        }
        other => {
            let text = other.to_string();
            let suffix = format!(" ({})", other.position());
            match text.strip_suffix(&suffix) {
                Some(t) if !other.position().is_none() => t.to_string(),
                _ => text,
            }
        }
    }
}

/// Rhai's description of a failed call with the type names scripts know: `move_ln (string)`.
fn tidy_call(sig: &str) -> String {
    sig.replace("&str | ImmutableString | String", "string")
        .replace("i64", "integer")
        .replace("f64", "float")
}

/// Other controllers' names for robosim's commands (URScript, KRL, RAPID, the teach pendant).
const ALIASES: &[(&[&str], &str)] = &[
    (
        &["movej", "ptp", "MoveJ", "PTP", "Ptp", "move_j", "moveJ"],
        "move_ptp",
    ),
    (
        &["movel", "lin", "MoveL", "LIN", "Lin", "move_l", "moveL"],
        "move_lin",
    ),
    (
        &["movec", "circ", "MoveC", "CIRC", "Circ", "move_c", "moveC"],
        "move_circ",
    ),
    (&["MoveAbsJ", "moveabsj", "PTP_AXIS"], "move_joints"),
    (
        &["sleep", "WaitTime", "WAIT_SEC", "wait_sec", "delay"],
        "wait",
    ),
    (&["set_tcp", "TOOL_DATA", "set_tool_frame"], "set_tool"),
    (&["textmsg", "TPWrite", "popup"], "print"),
];

/// The command meant by an unknown function name: another controller's name for it, else the
/// nearest registered name (at most two edits away, or one for short names), as `name(...)`.
pub(crate) fn suggest_function(engine: &Engine, name: &str) -> Option<String> {
    if let Some((_, ours)) = ALIASES.iter().find(|(names, _)| names.contains(&name)) {
        return Some(format!("`{ours}` (robosim's name for {name})"));
    }
    let known = |all: bool| -> Vec<String> {
        let mut v: Vec<String> = engine
            .gen_fn_signatures(all)
            .iter()
            .filter_map(|s| s.split('(').next().map(|n| n.trim().to_string()))
            .filter(|n| {
                !n.is_empty()
                    && !n.contains('$')
                    && n.chars().all(|c| c.is_alphanumeric() || c == '_')
            })
            .collect();
        v.sort();
        v.dedup();
        v
    };
    let max = if name.chars().count() <= 4 { 1 } else { 2 };
    let lower = name.to_lowercase();
    for all in [false, true] {
        let best = known(all)
            .into_iter()
            .map(|k| (edit_distance(&lower, &k.to_lowercase()), k))
            .filter(|(d, _)| *d <= max)
            .min();
        if let Some((_, k)) = best {
            return Some(format!("`{k}`"));
        }
    }
    None
}

/// Levenshtein distance counting an adjacent swap as one edit (optimal string alignment).
fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let mut d = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1)
                .min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = v;
        }
    }
    d[a.len()][b.len()]
}

/// The function name in Rhai's "name (types)" description of a failed call.
fn fn_name(sig: &str) -> &str {
    let end = sig.find([' ', '(']).unwrap_or(sig.len());
    sig[..end].trim()
}

/// Registered signatures of functions called `name` (ours first, then Rhai's standard ones).
pub(crate) fn signatures_named(engine: &Engine, name: &str) -> Vec<String> {
    if name.is_empty() {
        return Vec::new();
    }
    let prefix = format!("{name}(");
    let getter = format!("get${name}(");
    let matches = |all: Vec<String>| -> Vec<String> {
        let mut v: Vec<String> = all
            .into_iter()
            .filter(|s| s.starts_with(&prefix) || s.starts_with(&getter))
            .collect();
        v.sort();
        v.dedup();
        v
    };
    let tidy = |all: Vec<String>| {
        all.into_iter()
            .map(|s| tidy_signature(&s))
            .collect::<Vec<_>>()
    };
    let ours = matches(tidy(engine.gen_fn_signatures(false)));
    if !ours.is_empty() {
        return ours;
    }
    matches(tidy(engine.gen_fn_signatures(true)))
}

/// Rhai spells fallible return types and some custom types as full Rust paths; shorten
/// them to the names scripts see.
fn tidy_signature(sig: &str) -> String {
    use crate::math::{Pose, Quaternion, Rotation, Vec3};
    let mut s = sig.to_string();
    let result = std::any::type_name::<Result<(), ()>>();
    let result_prefix = result.split('<').next().unwrap_or("Result");
    let error_suffix = format!(",{}>", std::any::type_name::<Box<EvalAltResult>>());
    if let Some(i) = s.find(&format!("-> {result_prefix}<")) {
        if s.ends_with(&error_suffix) {
            let inner_start = i + 3 + result_prefix.len() + 1;
            let inner_end = s.len() - error_suffix.len();
            if let (Some(head), Some(inner)) = (s.get(..i), s.get(inner_start..inner_end)) {
                s = format!("{head}-> {inner}");
            }
        }
    }
    for (full, short) in [
        (std::any::type_name::<Pose>(), "Pose"),
        (std::any::type_name::<Rotation>(), "Rotation"),
        (std::any::type_name::<Quaternion>(), "Quat"),
        (std::any::type_name::<Vec3>(), "Vec3"),
        (std::any::type_name::<rhai::Array>(), "array"),
        (std::any::type_name::<rhai::Map>(), "map"),
        (
            std::any::type_name::<crate::script::bindings::Robot>(),
            "Robot",
        ),
        (
            std::any::type_name::<crate::script::bindings::Frames>(),
            "Frames",
        ),
        (std::any::type_name::<rhai::Dynamic>(), "value"),
    ] {
        // Rhai removes the spaces from type names when it formats them.
        s = s
            .replace(&full.replace(' ', ""), short)
            .replace(full, short);
    }
    let s = s.trim_end_matches(" -> ()").to_string();
    // A property getter `get$name(_: &mut T) -> R` reads better as `T.name -> R`.
    if let Some(rest) = s.strip_prefix("get$") {
        if let Some((name, tail)) = rest.split_once("(_: &mut ") {
            if let Some((ty, ret)) = tail.split_once(')') {
                return format!("{ty}.{name}{ret} (property)");
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_omits_unknown_positions() {
        let e = ScriptError {
            origin: "a.rhai".into(),
            line: Some(3),
            column: Some(7),
            message: "boom".into(),
        };
        assert_eq!(e.to_string(), "a.rhai:3:7: boom");
        let e = ScriptError {
            line: None,
            column: None,
            ..e
        };
        assert_eq!(e.to_string(), "a.rhai: boom");
    }

    #[test]
    fn edit_distance_counts_swaps_as_one() {
        assert_eq!(edit_distance("move_ln", "move_lin"), 1);
        assert_eq!(edit_distance("mvoe_lin", "move_lin"), 1);
        assert_eq!(edit_distance("abc", "xyz"), 3);
        assert_eq!(edit_distance("", "ab"), 2);
    }

    #[test]
    fn the_call_around_a_position_is_found() {
        let p = |l, c| Position::new(l, c);
        assert_eq!(
            enclosing_call("move_lin(P1)", p(1, 10)),
            Some("move_lin".into())
        );
        assert_eq!(
            enclosing_call("let a = 1;\nmove_ptp(P1, #{ zone: mm(5) })", p(2, 10)),
            Some("move_ptp".into())
        );
        assert_eq!(
            enclosing_call("try_move(f(x), P2)", p(1, 16)),
            Some("try_move".into())
        );
        assert_eq!(enclosing_call("P1", p(1, 1)), None);
    }

    #[test]
    fn function_name_is_taken_from_rhai_description() {
        assert_eq!(fn_name("pose (i64, i64)"), "pose");
        assert_eq!(fn_name("fk (Robot, string)"), "fk");
        assert_eq!(fn_name("*"), "*");
    }
}
