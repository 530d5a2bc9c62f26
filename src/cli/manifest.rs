//! `robosim check --manifest jobs.csv`: one job per row, for parameter sweeps and graders.
//!
//! The format (documented for users in `docs/batch-grading.md`): CSV (RFC 4180: commas,
//! fields in double quotes may hold commas, quotes as `""` and line breaks), UTF-8, a header
//! row, then one row per job; lines starting with `#` and blank lines are skipped.
//!
//! | column | meaning |
//! |---|---|
//! | `script` (required) | the script, relative to the manifest's directory |
//! | `robot` | a robot file (relative to the manifest), or a bare name looked up in `--robots-dir` as `NAME.toml`: what the script gets with `robot()`, as `--robot` |
//! | `cell` | a scene file (relative to the manifest), as `--scene` |
//! | `name` | the job's name in reports (default: the script path and the row's line) |
//! | any other | a parameter: a constant of that name in the script |
//!
//! A parameter header is a Rhai identifier, optionally followed by its unit in brackets:
//! `speed [mm/s]`. A value with a unit becomes a float in SI units (mm → m, deg → rad, ...);
//! never guessing, a number without a unit stays as written: an integer (`3`) becomes an
//! integer, a decimal or exponent (`0.5`, `1e-3`) a float, `true`/`false` a boolean, anything
//! else a string. An empty cell leaves the constant undefined for that row.
//!
//! A hand-written reader of 60 lines instead of the `csv` crate: it needs no dependency and
//! knows the line and column of every field, which the errors name.

use robosim::script::Constant;
use std::path::{Path, PathBuf};

/// One row: a job.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The line the row starts on (1-based).
    pub line: usize,
    pub script: PathBuf,
    pub robot: Option<PathBuf>,
    pub cell: Option<PathBuf>,
    pub name: Option<String>,
    /// Parameters in column order, as they are passed to the script.
    pub constants: Vec<(String, Constant)>,
    /// The parameter cells as written, for reports (`speed [mm/s]=250`).
    pub written: Vec<String>,
}

/// A manifest error: `file:line:column: message`.
#[derive(Debug, thiserror::Error)]
#[error("{file}:{line}:{column}: {message}")]
pub struct ManifestError {
    pub file: String,
    pub line: usize,
    pub column: usize,
    pub message: String,
}

/// Units a parameter header may name, with their factor to SI.
pub const UNITS: [(&str, f64); 19] = [
    ("m", 1.0),
    ("mm", 1e-3),
    ("cm", 1e-2),
    ("rad", 1.0),
    ("deg", std::f64::consts::PI / 180.0),
    ("s", 1.0),
    ("ms", 1e-3),
    ("m/s", 1.0),
    ("mm/s", 1e-3),
    ("rad/s", 1.0),
    ("deg/s", std::f64::consts::PI / 180.0),
    ("m/s^2", 1.0),
    ("mm/s^2", 1e-3),
    ("rad/s^2", 1.0),
    ("deg/s^2", std::f64::consts::PI / 180.0),
    ("m/s^3", 1.0),
    ("rad/s^3", 1.0),
    ("1", 1.0),
    ("%", 0.01),
];

/// A field and where it starts (1-based line and column).
struct Field {
    text: String,
    line: usize,
    column: usize,
}

/// Splits CSV text into records of fields with their positions. Blank lines and lines
/// starting with `#` (outside quotes) are skipped.
fn records(text: &str) -> Result<Vec<Vec<Field>>, (usize, usize, String)> {
    let mut out = Vec::new();
    let mut chars = text.chars().peekable();
    let (mut line, mut column) = (1, 1);
    loop {
        // Start of a record.
        match chars.peek() {
            None => break,
            Some('\n') | Some('\r') => {
                let c = chars.next();
                if c == Some('\r') && chars.peek() == Some(&'\n') {
                    chars.next();
                }
                line += 1;
                column = 1;
                continue;
            }
            Some('#') => {
                for c in chars.by_ref() {
                    if c == '\n' {
                        break;
                    }
                }
                line += 1;
                column = 1;
                continue;
            }
            _ => {}
        }
        let mut record = Vec::new();
        loop {
            let (fl, fc) = (line, column);
            let mut field = String::new();
            if chars.peek() == Some(&'"') {
                chars.next();
                column += 1;
                loop {
                    match chars.next() {
                        None => return Err((fl, fc, "a quoted field is not closed".into())),
                        Some('"') if chars.peek() == Some(&'"') => {
                            chars.next();
                            column += 2;
                            field.push('"');
                        }
                        Some('"') => {
                            column += 1;
                            break;
                        }
                        Some('\n') => {
                            line += 1;
                            column = 1;
                            field.push('\n');
                        }
                        Some(c) => {
                            column += 1;
                            field.push(c);
                        }
                    }
                }
                match chars.peek() {
                    None | Some(',') | Some('\n') | Some('\r') => {}
                    Some(_) => return Err((
                        line,
                        column,
                        "text after a closing quote (write a quote inside a quoted field as \"\")"
                            .into(),
                    )),
                }
            } else {
                while let Some(&c) = chars.peek() {
                    if c == ',' || c == '\n' || c == '\r' {
                        break;
                    }
                    chars.next();
                    column += 1;
                    field.push(c);
                }
            }
            record.push(Field {
                text: field,
                line: fl,
                column: fc,
            });
            match chars.next() {
                Some(',') => column += 1,
                Some('\r') => {
                    if chars.peek() == Some(&'\n') {
                        chars.next();
                    }
                    line += 1;
                    column = 1;
                    break;
                }
                Some('\n') => {
                    line += 1;
                    column = 1;
                    break;
                }
                _ => break,
            }
        }
        out.push(record);
    }
    Ok(out)
}

/// What a column holds.
enum Column {
    Script,
    Robot,
    Cell,
    Name,
    Parameter { name: String, unit: Option<f64> },
}

fn is_identifier(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(x) if x.is_ascii_alphabetic() || x == '_')
        && c.all(|x| x.is_ascii_alphanumeric() || x == '_')
}

fn column_of(header: &str) -> Result<Column, String> {
    let h = header.trim();
    match h {
        "script" => return Ok(Column::Script),
        "robot" => return Ok(Column::Robot),
        "cell" => return Ok(Column::Cell),
        "name" => return Ok(Column::Name),
        _ => {}
    }
    let (name, unit) = match h.split_once('[') {
        Some((n, rest)) => {
            let Some(u) = rest.trim_end().strip_suffix(']') else {
                return Err(format!(
                    "column header {h:?}: a unit goes in brackets at the end, e.g. \"speed [mm/s]\""
                ));
            };
            let u = u.trim().replace('²', "^2").replace('³', "^3");
            let Some(&(_, factor)) = UNITS.iter().find(|(n, _)| *n == u) else {
                let known: Vec<&str> = UNITS.iter().map(|(n, _)| *n).collect();
                return Err(format!(
                    "column header {h:?}: unknown unit {u:?} (known: {})",
                    known.join(", ")
                ));
            };
            (n.trim(), Some(factor))
        }
        None => (h, None),
    };
    if !is_identifier(name) {
        return Err(format!(
            "column header {h:?}: a parameter name is a script identifier (letters, digits, _; not starting with a digit)"
        ));
    }
    Ok(Column::Parameter {
        name: name.to_string(),
        unit,
    })
}

/// The value of a parameter cell (see the module doc).
fn value_of(text: &str, unit: Option<f64>) -> Result<Constant, String> {
    let t = text.trim();
    if let Some(factor) = unit {
        return match t.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(Constant::Float(x * factor)),
            _ => Err(format!(
                "{t:?} is not a finite number (the column states a unit)"
            )),
        };
    }
    if t == "true" || t == "false" {
        return Ok(Constant::Bool(t == "true"));
    }
    if let Ok(i) = t.parse::<i64>() {
        return Ok(Constant::Int(i));
    }
    let numeric = t
        .chars()
        .all(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '+' | '-'))
        && t.chars().any(|c| c.is_ascii_digit());
    if numeric {
        return match t.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(Constant::Float(x)),
            _ => Err(format!("{t:?} is not a finite number")),
        };
    }
    Ok(Constant::Text(text.to_string()))
}

/// Reads a manifest. Paths in it are relative to its directory; a bare robot name is looked
/// up in `robots_dir`.
pub fn read(path: &Path, robots_dir: &Path) -> Result<Vec<Row>, ManifestError> {
    let file = path.display().to_string();
    let err = |line, column, message: String| ManifestError {
        file: file.clone(),
        line,
        column,
        message,
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| err(0, 0, format!("cannot read manifest: {e}")))?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let records = records(&text).map_err(|(l, c, m)| err(l, c, m))?;
    let mut records = records.into_iter();
    let Some(header) = records.next() else {
        return Err(err(
            1,
            1,
            "empty manifest: expected a header row such as \"script,robot,speed [mm/s]\"".into(),
        ));
    };
    let mut columns = Vec::new();
    for f in &header {
        let c = column_of(&f.text).map_err(|m| err(f.line, f.column, m))?;
        let key = match &c {
            Column::Parameter { name, .. } => name.clone(),
            _ => f.text.trim().to_string(),
        };
        if columns.iter().any(|(k, _): &(String, Column)| *k == key) {
            return Err(err(
                f.line,
                f.column,
                format!("column {key:?} appears twice"),
            ));
        }
        columns.push((key, c));
    }
    if !columns.iter().any(|(_, c)| matches!(c, Column::Script)) {
        return Err(err(
            header[0].line,
            1,
            "the header has no \"script\" column".into(),
        ));
    }
    let mut rows = Vec::new();
    for record in records {
        let line = record[0].line;
        if record.len() != columns.len() {
            return Err(err(
                line,
                1,
                format!(
                    "row has {} fields, the header {} (one per column)",
                    record.len(),
                    columns.len()
                ),
            ));
        }
        let mut row = Row {
            line,
            script: PathBuf::new(),
            robot: None,
            cell: None,
            name: None,
            constants: Vec::new(),
            written: Vec::new(),
        };
        for ((key, column), f) in columns.iter().zip(&record) {
            let t = f.text.trim();
            match column {
                Column::Script if t.is_empty() => {
                    return Err(err(f.line, f.column, "the script cell is empty".into()))
                }
                Column::Script => row.script = dir.join(t),
                Column::Robot if t.is_empty() => {}
                Column::Robot => {
                    row.robot = Some(if t.contains('/') || t.ends_with(".toml") {
                        dir.join(t)
                    } else {
                        robots_dir.join(format!("{t}.toml"))
                    })
                }
                Column::Cell if t.is_empty() => {}
                Column::Cell => row.cell = Some(dir.join(t)),
                Column::Name if t.is_empty() => {}
                Column::Name => row.name = Some(t.to_string()),
                Column::Parameter { .. } if t.is_empty() => {}
                Column::Parameter { name, unit } => {
                    let v = value_of(&f.text, *unit)
                        .map_err(|m| err(f.line, f.column, format!("column {key:?}: {m}")))?;
                    row.constants.push((name.clone(), v));
                    let header = header
                        .iter()
                        .zip(&columns)
                        .find(|(_, (k, _))| k == key)
                        .map_or(key.as_str(), |(h, _)| h.text.trim());
                    row.written.push(format!("{header}={t}"));
                }
            }
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(err(
            header[0].line + 1,
            1,
            "the manifest has a header but no job rows".into(),
        ));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Vec<Row>, ManifestError> {
        static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("robosim-manifest-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(format!("jobs{n}.csv"));
        std::fs::write(&p, text).unwrap();
        read(&p, Path::new("robots"))
    }

    #[test]
    fn units_convert_to_si_and_plain_values_keep_their_type() {
        let rows = parse(
            "# a sweep\nscript,robot,speed [mm/s],angle [deg],n,k,label,flag\n\
             a.rhai,ur5,250,90,3,0.5,\"x, y\",true\n",
        )
        .unwrap();
        let r = &rows[0];
        assert_eq!(r.line, 3);
        assert_eq!(r.robot.as_deref(), Some(Path::new("robots/ur5.toml")));
        assert_eq!(
            r.constants,
            vec![
                ("speed".to_string(), Constant::Float(0.25)),
                (
                    "angle".to_string(),
                    Constant::Float(std::f64::consts::FRAC_PI_2)
                ),
                ("n".to_string(), Constant::Int(3)),
                ("k".to_string(), Constant::Float(0.5)),
                ("label".to_string(), Constant::Text("x, y".into())),
                ("flag".to_string(), Constant::Bool(true)),
            ]
        );
    }

    #[test]
    fn errors_name_line_and_column() {
        let e = parse("script,speed [mph]\na.rhai,3\n").unwrap_err();
        assert_eq!((e.line, e.column), (1, 8), "{e}");
        assert!(e.message.contains("unknown unit \"mph\""), "{e}");
        let e = parse("script,speed [mm/s]\na.rhai,3\nb.rhai,fast\n").unwrap_err();
        assert_eq!((e.line, e.column), (3, 8), "{e}");
        assert!(e.message.contains("\"fast\" is not a finite number"), "{e}");
        let e = parse("script,x\na.rhai\n").unwrap_err();
        assert!(e.message.contains("row has 1 fields, the header 2"), "{e}");
        let e = parse("robot\nur5\n").unwrap_err();
        assert!(e.message.contains("no \"script\" column"), "{e}");
        let e = parse("script,2x\na.rhai,1\n").unwrap_err();
        assert!(e.message.contains("script identifier"), "{e}");
        let e = parse("script,x\n\"a.rhai,1\n").unwrap_err();
        assert!(e.message.contains("not closed"), "{e}");
    }
}
