//! Whether typed text is a whole input or continues on the next line, and what a completion
//! at the cursor offers. Plain functions on strings, shared by the line editor's helper and
//! the piped-input loop, and tested without a terminal.

/// The names a completion can offer, refreshed after every input.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Names {
    /// Registered functions (robosim's, Rhai's) and the session's own `fn`s.
    pub functions: Vec<String>,
    /// Variables in the session's scope.
    pub variables: Vec<String>,
    /// Taught points.
    pub points: Vec<String>,
    /// Robot files in the robots directory (by bare name).
    pub robots: Vec<String>,
    /// For hints: a function name and the parameters of its first signature (`"target, opts) -> Map"`).
    pub signatures: Vec<(String, String)>,
}

/// Meta commands, for `:help` and completion.
pub const META: &[(&str, &str)] = &[
    (
        ":help",
        ":help [NAME]  this list, or the signatures and description of NAME",
    ),
    (
        ":save",
        ":save FILE.rhai  the session as a program (plus its points files); FILE.toml: the points",
    ),
    (
        ":load",
        ":load FILE.toml  load a points file; FILE.rhai: run a script in the session",
    ),
    (
        ":points",
        ":points  the taught points: joints, TCP pose, configuration",
    ),
    (
        ":robot",
        ":robot [NAME]  the robot and its state, or switch to robot NAME",
    ),
    (":journal", ":journal  the program :save would write"),
    (
        ":quit",
        ":quit  leave (asks first when taught points are not saved; also Ctrl-D)",
    ),
];

/// True when `text` is a complete input: every bracket closed, no string, character
/// literal or block comment left open. Text starting with `:` (a meta command) is always
/// complete. Surplus closing brackets count as complete (the parser reports them).
pub fn is_complete(text: &str) -> bool {
    if text.trim_start().starts_with(':') {
        return true;
    }
    let mut depth: i64 = 0;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' | '`' | '\'' => {
                let quote = c;
                let mut closed = false;
                while let Some(d) = chars.next() {
                    if d == '\\' {
                        chars.next();
                    } else if d == quote {
                        closed = true;
                        break;
                    }
                }
                if !closed {
                    return false;
                }
            }
            '/' if chars.peek() == Some(&'/') => {
                for d in chars.by_ref() {
                    if d == '\n' {
                        break;
                    }
                }
            }
            '/' if chars.peek() == Some(&'*') => {
                chars.next();
                let mut nest = 1;
                let mut prev = ' ';
                for d in chars.by_ref() {
                    if prev == '*' && d == '/' {
                        nest -= 1;
                        prev = ' ';
                        if nest == 0 {
                            break;
                        }
                        continue;
                    }
                    if prev == '/' && d == '*' {
                        nest += 1;
                        prev = ' ';
                        continue;
                    }
                    prev = d;
                }
                if nest > 0 {
                    return false;
                }
            }
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => depth -= 1,
            _ => {}
        }
    }
    depth <= 0
}

fn is_word(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// Inside a string literal at byte `pos`: the byte offset just after its opening quote.
fn string_start(line: &str, pos: usize) -> Option<usize> {
    let mut open = None;
    let mut escaped = false;
    for (i, c) in line[..pos].char_indices() {
        if escaped {
            escaped = false;
            continue;
        }
        match (c, open) {
            ('\\', Some(_)) => escaped = true,
            ('"', None) => open = Some(i + 1),
            ('"', Some(_)) => open = None,
            _ => {}
        }
    }
    open
}

/// What to complete at byte `pos` of `line`: the byte offset where the replaced word starts
/// and the candidates, sorted. Inside a string: taught points and robot names; after `:`:
/// meta commands (then robots after `:robot `); elsewhere functions and variables. An empty
/// word outside a string offers nothing (not hundreds of functions).
pub fn complete(names: &Names, line: &str, pos: usize) -> (usize, Vec<String>) {
    let pos = pos.min(line.len());
    let trimmed = line.trim_start();
    let lead = line.len() - trimmed.len();
    if trimmed.starts_with(':') {
        let head = &line[lead..pos];
        if !head.contains(' ') {
            let mut v: Vec<String> = META
                .iter()
                .map(|(m, _)| m.to_string())
                .filter(|m| m.starts_with(head))
                .collect();
            v.sort();
            return (lead, v);
        }
        if let Some(rest) = head.strip_prefix(":robot ") {
            let start = pos - rest.len();
            return (start, filtered(&names.robots, rest));
        }
        if let Some(rest) = head.strip_prefix(":help ") {
            let start = pos - rest.len();
            return (start, filtered(&names.functions, rest));
        }
        return (pos, Vec::new());
    }
    if let Some(start) = string_start(line, pos) {
        let word = &line[start..pos];
        let mut v = filtered(&names.points, word);
        v.extend(filtered(&names.robots, word));
        v.sort();
        v.dedup();
        return (start, v);
    }
    let start = line[..pos]
        .char_indices()
        .rev()
        .take_while(|(_, c)| is_word(*c))
        .last()
        .map_or(pos, |(i, _)| i);
    let word = &line[start..pos];
    if word.is_empty() || word.chars().next().is_some_and(|c| c.is_ascii_digit()) {
        return (pos, Vec::new());
    }
    let mut v = filtered(&names.functions, word);
    v.extend(filtered(&names.variables, word));
    v.sort();
    v.dedup();
    (start, v)
}

fn filtered(list: &[String], prefix: &str) -> Vec<String> {
    list.iter()
        .filter(|n| n.starts_with(prefix))
        .cloned()
        .collect()
}

/// A hint at the end of the line: after `name(` the parameters of `name`.
pub fn signature_hint(names: &Names, line: &str, pos: usize) -> Option<String> {
    if pos != line.len() {
        return None;
    }
    let before = line.strip_suffix('(')?;
    let start = before
        .char_indices()
        .rev()
        .take_while(|(_, c)| is_word(*c))
        .last()
        .map(|(i, _)| i)?;
    let name = &before[start..];
    names
        .signatures
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, rest)| rest.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Names {
        Names {
            functions: vec![
                "jog_joint".into(),
                "jog_lin".into(),
                "move_lin".into(),
                "move_ptp".into(),
            ],
            variables: vec!["home_q".into(), "jog_step".into()],
            points: vec!["P1".into(), "P2".into(), "Pick".into()],
            robots: vec!["panda".into(), "ur5".into()],
            signatures: vec![("move_lin".into(), "target, opts) -> Map".into())],
        }
    }

    #[test]
    fn open_brackets_strings_and_comments_continue_the_input() {
        for incomplete in [
            "fn f(x) {",
            "for i in 0..3 {\n  move_ptp(\"P1\");",
            "move_lin(pose(0.1,",
            "let a = [1, 2,",
            "print(\"abc",
            "/* a comment",
            "let s = `multi\nline",
        ] {
            assert!(!is_complete(incomplete), "{incomplete:?}");
        }
        for complete in [
            "",
            "move_ptp(\"P1\")",
            "fn f(x) { x + 1 }",
            "print(\"{ not a bracket\")",
            "let a = 1; // ( in a comment",
            "/* ( */ let b = 2;",
            "let c = '(';",
            "x)",
            ":save prog.rhai",
            "print(\"a \\\" quote (\")",
        ] {
            assert!(is_complete(complete), "{complete:?}");
        }
    }

    #[test]
    fn a_point_name_completes_inside_a_string() {
        let line = "move_ptp(\"P";
        let (start, v) = complete(&names(), line, line.len());
        assert_eq!(start, 10);
        assert_eq!(v, vec!["P1", "P2", "Pick"]);
        let line = "teach(\"Pi\")";
        let (start, v) = complete(&names(), line, 9);
        assert_eq!((start, v), (7, vec!["Pick".to_string()]));
        // Robot names too.
        let line = "use_robot(\"u";
        assert_eq!(complete(&names(), line, line.len()).1, vec!["ur5"]);
    }

    #[test]
    fn functions_and_variables_complete_outside_strings() {
        let line = "let x = jog";
        let (start, v) = complete(&names(), line, line.len());
        assert_eq!(start, 8);
        assert_eq!(v, vec!["jog_joint", "jog_lin", "jog_step"]);
        assert_eq!(complete(&names(), "move_l", 6).1, vec!["move_lin"]);
        // Nothing for an empty word or a number.
        assert!(complete(&names(), "x = ", 4).1.is_empty());
        assert!(complete(&names(), "x = 12", 6).1.is_empty());
    }

    #[test]
    fn meta_commands_and_their_arguments_complete() {
        assert_eq!(complete(&names(), ":sa", 3), (0, vec![":save".to_string()]));
        assert_eq!(
            complete(&names(), ":robot p", 8),
            (7, vec!["panda".to_string()])
        );
    }

    #[test]
    fn an_open_call_hints_its_parameters() {
        assert_eq!(
            signature_hint(&names(), "x = move_lin(", 13).as_deref(),
            Some("target, opts) -> Map")
        );
        assert_eq!(signature_hint(&names(), "move_ptp(", 9), None);
        assert_eq!(signature_hint(&names(), "move_lin", 8), None);
    }
}
