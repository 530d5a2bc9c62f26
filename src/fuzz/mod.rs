//! An in-process fuzzer for robosim's inputs, on the stable toolchain (no `cargo fuzz`):
//! structure-aware mutation of a seed corpus of real inputs (the shipped robot, scene,
//! points and script files, meshes and recordings made on the spot), every input run in
//! the same process under `catch_unwind`, so that hundreds of thousands of inputs fit in
//! minutes.
//!
//! A [`Target`] names itself, gives its seeds and runs one input; the runner
//! ([`fuzz`]) mutates, runs, and collects what went wrong into a [`Report`]: panics (with the
//! input and the message) and slow inputs (longer than the target's time budget: a hang in
//! the making). Targets for robosim's own readers are in [`targets`]; another module adds
//! one by implementing [`Target`] and listing it in [`targets::all`] (the URDF reader, say).
//!
//! The mutations ([`Mutator`]) know the shape of the inputs without a grammar: in text they
//! find numbers, quoted strings, brackets and lines and replace them with the values that
//! break parsers and numerics (`1e308`, `nan`, `-0`, `2^63`, `"../../etc/passwd"`, very long
//! strings), duplicate array elements, splice lines from other seeds; in binary files they
//! overwrite 8-byte little-endian fields with lengths such as 2⁶⁴−1, 2⁶³, 2⁴⁰ and the file
//! size, flip bits and truncate. Everything is deterministic in the seed of the run.
//!
//! How to run it is in `docs/hardening.md`: a short run of every target is part of
//! `cargo test`; `cargo run --release --example fuzz -- --target scene --seconds 600` runs
//! one target (or `all`) for as long as asked.

pub mod targets;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

/// A small, fast, deterministic generator (SplitMix64).
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (0 when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next_u64() % n as u64) as usize
        }
    }

    pub fn chance(&mut self, one_in: usize) -> bool {
        self.below(one_in) == 0
    }

    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Numbers that break parsers, unit conversions and geometry.
pub const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "0.5",
    "2",
    "3",
    "4",
    "7",
    "64",
    "65",
    "1000",
    "1e6",
    "1e7",
    "1e9",
    "1e29",
    "1e100",
    "1e155",
    "1e300",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e-300",
    "5e-324",
    "1e-9",
    "nan",
    "inf",
    "-inf",
    "+inf",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551615",
    "4294967296",
    "2147483647",
    "1099511627776",
    "100000",
    "99999",
    "10001",
    "0.0001",
    "360",
    "-360",
    "1e-6",
    "3.141592653589793",
];

/// Strings that break path handling, lookups and formatting.
pub const STRINGS: &[&str] = &[
    "",
    " ",
    "../../etc/passwd",
    "/etc/passwd",
    "/dev/zero",
    "/dev/stdin",
    "..",
    ".",
    "a/../../b",
    "C:\\x",
    "nul\u{0}byte",
    "ur5",
    "ur5.toml",
    "cell.scene.toml",
    "pick_place.points.toml",
    "x.mcap",
    "front up noflip",
    "back down flip",
    "box",
    "sphere",
    "mesh",
    "mm",
    "m",
    "deg",
    "rad",
    "Rz",
    "Tx",
    "scurve",
    "stop",
    "warn",
    "é∂ƒ漢字",
];

/// 8-byte little-endian values that break length handling.
pub const LENGTHS: &[u64] = &[
    u64::MAX,
    1 << 63,
    1 << 40,
    1 << 32,
    (1 << 32) - 1,
    0,
    1,
    8,
    9,
    255,
    65535,
    1 << 20,
    (1 << 28) + 1,
];

/// Structure-aware mutations of text and bytes (see the module doc).
pub struct Mutator<'a> {
    /// Other inputs of the same kind, for splicing.
    pub corpus: &'a [Vec<u8>],
    /// Extra words for this kind of input (function names of the script API, keys of a
    /// file format) to insert and substitute.
    pub words: &'a [&'a str],
}

/// Byte ranges `(start, end)` of tokens of one kind.
type Spans = Vec<(usize, usize)>;

/// Byte ranges of the tokens in a text: numbers, quoted strings, words.
fn tokens(text: &[u8]) -> (Spans, Spans, Spans) {
    let (mut nums, mut strs, mut words) = (Vec::new(), Vec::new(), Vec::new());
    let mut i = 0;
    while i < text.len() {
        let c = text[i];
        if c == b'"' {
            let start = i + 1;
            let mut j = start;
            while j < text.len() && text[j] != b'"' && text[j] != b'\n' {
                j += 1;
            }
            strs.push((start, j));
            i = j + 1;
        } else if c.is_ascii_digit()
            || ((c == b'-' || c == b'.') && text.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            let start = i;
            let mut j = i + 1;
            while j < text.len()
                && (text[j].is_ascii_alphanumeric() || b".+-_".contains(&text[j]))
                && (text[j] != b'-' || matches!(text[j - 1], b'e' | b'E'))
            {
                j += 1;
            }
            nums.push((start, j));
            i = j;
        } else if c.is_ascii_alphabetic() || c == b'_' {
            let start = i;
            let mut j = i + 1;
            while j < text.len() && (text[j].is_ascii_alphanumeric() || text[j] == b'_') {
                j += 1;
            }
            words.push((start, j));
            i = j;
        } else {
            i += 1;
        }
    }
    (nums, strs, words)
}

fn replace(input: &mut Vec<u8>, (a, b): (usize, usize), with: &[u8]) {
    input.splice(a..b, with.iter().copied());
}

/// Line start offsets (each line includes its `\n`).
fn lines(input: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, c) in input.iter().enumerate() {
        if *c == b'\n' {
            out.push((start, i + 1));
            start = i + 1;
        }
    }
    if start < input.len() {
        out.push((start, input.len()));
    }
    out
}

impl Mutator<'_> {
    /// One to a few mutations of `input`, in place.
    pub fn mutate(&self, rng: &mut Rng, input: &mut Vec<u8>) {
        let rounds = 1 + rng.below(3);
        for _ in 0..rounds {
            self.once(rng, input);
        }
        // Keep inputs small: what matters is their structure.
        if input.len() > 1 << 20 {
            input.truncate(1 << 20);
        }
    }

    fn once(&self, rng: &mut Rng, input: &mut Vec<u8>) {
        let binary = input.iter().take(512).any(|c| *c == 0 || *c > 0x7f);
        if binary {
            return self.binary(rng, input);
        }
        let (nums, strs, words) = tokens(input);
        match rng.below(14) {
            0..=2 if !nums.is_empty() => {
                let t = *rng.pick(&nums);
                let with = if rng.chance(4) {
                    format!("{}", rng.next_u64() as i64 as f64 * 1e-3)
                } else {
                    rng.pick(NUMBERS).to_string()
                };
                replace(input, t, with.as_bytes());
            }
            3 if !strs.is_empty() => {
                let t = *rng.pick(&strs);
                let with = if rng.chance(8) {
                    "x".repeat(1 + rng.below(5000))
                } else {
                    rng.pick(STRINGS).to_string()
                };
                replace(input, t, with.as_bytes());
            }
            4 if !words.is_empty() && !self.words.is_empty() => {
                let t = *rng.pick(&words);
                replace(input, t, rng.pick(self.words).as_bytes());
            }
            5 => {
                // Duplicate an array element: `[a, b]` → `[a, b, b]` (a 4th element in `tr`).
                let closes: Vec<usize> = (0..input.len()).filter(|i| input[*i] == b']').collect();
                if !closes.is_empty() {
                    let at = *rng.pick(&closes);
                    let with = format!(", {}", rng.pick(NUMBERS));
                    input.splice(at..at, with.bytes());
                }
            }
            6 | 7 => {
                let ls = lines(input);
                if !ls.is_empty() {
                    let (a, b) = *rng.pick(&ls);
                    match rng.below(3) {
                        0 => {
                            input.drain(a..b);
                        }
                        1 => {
                            let l: Vec<u8> = input[a..b].to_vec();
                            input.splice(b..b, l);
                        }
                        _ => {
                            // A line repeated many times (a loop body, a list of objects).
                            let l: Vec<u8> = input[a..b].to_vec();
                            let n = 1 + rng.below(50);
                            let many: Vec<u8> =
                                l.iter().copied().cycle().take(l.len() * n).collect();
                            input.splice(b..b, many);
                        }
                    }
                }
            }
            8 if !self.corpus.is_empty() => {
                // Splice a line of another seed in.
                let other = rng.pick(self.corpus);
                let ls = lines(other);
                if !ls.is_empty() {
                    let (a, b) = *rng.pick(&ls);
                    let at = lines(input)
                        .get(rng.below(lines(input).len() + 1))
                        .map(|l| l.0)
                        .unwrap_or(input.len());
                    input.splice(at..at, other[a..b].iter().copied());
                }
            }
            9 if !self.words.is_empty() => {
                // A new line with a word of the format (an API call, a key).
                let w = rng.pick(self.words);
                let line = format!("\n{w}({}, {});\n", rng.pick(NUMBERS), rng.pick(NUMBERS));
                let at = rng.below(input.len() + 1);
                let at = (0..=at)
                    .rev()
                    .find(|i| *i == 0 || input[i - 1] == b'\n')
                    .unwrap_or(0);
                input.splice(at..at, line.bytes());
            }
            10 => {
                if !input.is_empty() {
                    let at = rng.below(input.len());
                    input.truncate(at);
                }
            }
            11 => {
                let at = rng.below(input.len() + 1);
                let c = *rng.pick(b"[](){}\"'#=,.;:\n\\/0-e");
                input.insert(at, c);
            }
            _ => self.binary(rng, input),
        }
    }

    fn binary(&self, rng: &mut Rng, input: &mut Vec<u8>) {
        if input.is_empty() {
            input.extend_from_slice(b"\x89MCAP0\r\n");
            return;
        }
        match rng.below(6) {
            0 | 1 => {
                // An 8-byte little-endian field (a length) set to a value that breaks it.
                let at = rng.below(input.len());
                let v = if rng.chance(3) {
                    (input.len() as u64)
                        .wrapping_add(rng.below(64) as u64)
                        .wrapping_sub(32)
                } else {
                    *rng.pick(LENGTHS)
                };
                for (k, b) in v.to_le_bytes().iter().enumerate() {
                    if let Some(x) = input.get_mut(at + k) {
                        *x = *b;
                    }
                }
            }
            2 => {
                let at = rng.below(input.len());
                input[at] ^= 1 << rng.below(8);
            }
            3 => {
                let at = rng.below(input.len());
                input.truncate(at);
            }
            4 => {
                let at = rng.below(input.len());
                let n = 1 + rng.below(16);
                for k in 0..n {
                    if let Some(x) = input.get_mut(at + k) {
                        *x = rng.next_u64() as u8;
                    }
                }
            }
            _ => {
                // Splice a piece of another seed in.
                if let Some(other) = (!self.corpus.is_empty()).then(|| rng.pick(self.corpus)) {
                    if !other.is_empty() {
                        let a = rng.below(other.len());
                        let b = (a + 1 + rng.below(256)).min(other.len());
                        let at = rng.below(input.len());
                        input.splice(at..at, other[a..b].iter().copied());
                    }
                }
            }
        }
    }
}

/// One kind of input robosim reads.
pub trait Target {
    /// Short name (`robot`, `scene`, `mcap`, …), used to select the target.
    fn name(&self) -> &'static str;
    /// The seed corpus: real inputs of this kind.
    fn seeds(&self) -> Vec<Vec<u8>>;
    /// Words of the input's language to insert (API function names, file keys).
    fn words(&self) -> &'static [&'static str] {
        &[]
    }
    /// Runs one input. Errors are fine (they are the point); a panic is a finding, and so
    /// is taking longer than [`Target::budget`].
    fn run(&mut self, input: &[u8]);
    /// How long one input may take before it is reported as slow.
    fn budget(&self) -> Duration {
        Duration::from_secs(2)
    }
}

/// Something that went wrong with one input.
#[derive(Debug, Clone)]
pub struct Finding {
    pub input: Vec<u8>,
    /// The panic message, or `slow: N ms`.
    pub what: String,
}

/// What a run did.
#[derive(Debug, Clone, Default)]
pub struct Report {
    pub target: String,
    pub executions: u64,
    pub seconds: f64,
    pub panics: Vec<Finding>,
    pub slow: Vec<Finding>,
}

impl Report {
    pub fn clean(&self) -> bool {
        self.panics.is_empty() && self.slow.is_empty()
    }

    /// A summary and the first findings (inputs shown as text where they are text).
    pub fn describe(&self) -> String {
        let mut s = format!(
            "fuzz {}: {} executions in {:.1} s ({:.0}/s), {} panics, {} slow",
            self.target,
            self.executions,
            self.seconds,
            self.executions as f64 / self.seconds.max(1e-9),
            self.panics.len(),
            self.slow.len()
        );
        for f in self.panics.iter().chain(&self.slow).take(5) {
            let shown = String::from_utf8_lossy(&f.input[..f.input.len().min(2000)]);
            s.push_str(&format!("\n--- {}\n{shown}\n---", f.what));
        }
        s
    }
}

/// The message of a caught panic.
fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-string payload".into()
    }
}

/// Runs `target` for `duration` (or `max_execs` inputs, whichever ends first) from the
/// generator seed `seed`: every seed once, then mutations of seeds and of inputs that were
/// new enough to keep (a short, bounded pool of recent inputs). Stops early after 20
/// findings.
pub fn fuzz(target: &mut dyn Target, duration: Duration, max_execs: u64, seed: u64) -> Report {
    let seeds = target.seeds();
    let words = target.words();
    let mut rng = Rng::new(seed ^ 0x5EED);
    let mut report = Report {
        target: target.name().to_string(),
        ..Default::default()
    };
    let start = Instant::now();
    let mut pool: Vec<Vec<u8>> = Vec::new();
    let budget = target.budget();
    let run_one = |target: &mut dyn Target, input: &[u8], report: &mut Report| {
        let t0 = Instant::now();
        let r = catch_unwind(AssertUnwindSafe(|| target.run(input)));
        let took = t0.elapsed();
        report.executions += 1;
        if let Err(p) = r {
            report.panics.push(Finding {
                input: input.to_vec(),
                what: format!("panic: {}", panic_message(p.as_ref())),
            });
        } else if took > budget {
            report.slow.push(Finding {
                input: input.to_vec(),
                what: format!("slow: {} ms", took.as_millis()),
            });
        }
    };
    for s in &seeds {
        run_one(target, s, &mut report);
    }
    let mutator = Mutator {
        corpus: &seeds,
        words,
    };
    while start.elapsed() < duration
        && report.executions < max_execs
        && report.panics.len() + report.slow.len() < 20
        && !seeds.is_empty()
    {
        let mut input = if !pool.is_empty() && rng.chance(3) {
            rng.pick(&pool).clone()
        } else {
            rng.pick(&seeds).clone()
        };
        mutator.mutate(&mut rng, &mut input);
        run_one(target, &input, &mut report);
        // Keep some mutants to mutate further (deeper structure changes).
        if rng.chance(8) {
            if pool.len() < 256 {
                pool.push(input);
            } else {
                let i = rng.below(pool.len());
                pool[i] = input;
            }
        }
    }
    report.seconds = start.elapsed().as_secs_f64();
    report
}

/// The fuzzing time per target inside `cargo test`: `ROBOSIM_FUZZ_SECONDS` if set, else
/// `default`.
pub fn test_duration(default: f64) -> Duration {
    let s = std::env::var("ROBOSIM_FUZZ_SECONDS")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(default);
    Duration::from_secs_f64(s.max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_find_numbers_strings_and_words() {
        let (n, s, w) = tokens(b"tr = [1.5, -2e-3, 4]\nname = \"a b\"");
        let text = b"tr = [1.5, -2e-3, 4]\nname = \"a b\"";
        let got: Vec<&[u8]> = n.iter().map(|(a, b)| &text[*a..*b]).collect();
        assert_eq!(got, [&b"1.5"[..], b"-2e-3", b"4"]);
        assert_eq!(&text[s[0].0..s[0].1], b"a b");
        assert!(w.iter().any(|(a, b)| &text[*a..*b] == b"name"));
    }

    #[test]
    fn mutations_are_deterministic_in_the_seed() {
        let corpus = vec![b"a = [1, 2, 3]\nb = \"x\"\n".to_vec()];
        let m = Mutator {
            corpus: &corpus,
            words: &["c"],
        };
        let run = |seed| {
            let mut rng = Rng::new(seed);
            let mut x = corpus[0].clone();
            for _ in 0..50 {
                m.mutate(&mut rng, &mut x);
            }
            x
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
    }

    /// The runner catches a panicking target and keeps the input.
    #[test]
    fn the_runner_reports_panics_with_their_input() {
        struct Boom;
        impl Target for Boom {
            fn name(&self) -> &'static str {
                "boom"
            }
            fn seeds(&self) -> Vec<Vec<u8>> {
                vec![b"x = 1".to_vec()]
            }
            fn run(&mut self, input: &[u8]) {
                if input.contains(&b'9') {
                    panic!("found a nine");
                }
            }
        }
        let r = fuzz(&mut Boom, Duration::from_secs(5), 20_000, 1);
        assert!(!r.panics.is_empty(), "{}", r.describe());
        assert!(r.panics[0].what.contains("found a nine"));
        assert!(r.panics[0].input.contains(&b'9'));
    }
}
