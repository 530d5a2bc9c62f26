//! `robosim log info FILE`, `robosim log export FILE --topic T --csv [OUT]` and
//! `robosim log recover IN OUT`.

use anyhow::Context;
use std::io::{ErrorKind, Write};
use std::path::Path;
use std::process::ExitCode;

/// Standard output for listings: once the reader has gone (`robosim log info F | head -1`)
/// the rest is dropped quietly, where `println!` would panic on the broken pipe. Other
/// write errors stay errors.
struct Quiet<W> {
    inner: W,
    closed: bool,
}

impl<W: Write> Quiet<W> {
    fn new(inner: W) -> Quiet<W> {
        Quiet {
            inner,
            closed: false,
        }
    }

    fn settle<T>(&mut self, r: std::io::Result<T>, gone: T) -> std::io::Result<T> {
        match r {
            Err(e) if e.kind() == ErrorKind::BrokenPipe => {
                self.closed = true;
                Ok(gone)
            }
            r => r,
        }
    }
}

impl<W: Write> Write for Quiet<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.closed {
            return Ok(buf.len());
        }
        let r = self.inner.write(buf);
        self.settle(r, buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        if self.closed {
            return Ok(());
        }
        let r = self.inner.flush();
        self.settle(r, ())
    }
}

fn stdout() -> Quiet<std::io::StdoutLock<'static>> {
    Quiet::new(std::io::stdout().lock())
}

pub fn info(file: &Path) -> anyhow::Result<ExitCode> {
    let info = robosim::log::info(file)?;
    print_info(&mut stdout(), file, &info).context("cannot write to standard output")?;
    Ok(ExitCode::SUCCESS)
}

fn print_info(
    out: &mut impl Write,
    file: &Path,
    info: &robosim::log::FileInfo,
) -> std::io::Result<()> {
    writeln!(out, "file      {}", file.display())?;
    writeln!(
        out,
        "state     {}",
        if info.complete {
            "complete"
        } else {
            "cut short (no summary): `robosim log recover` rewrites it"
        }
    )?;
    for (name, m) in &info.metadata {
        let pairs: Vec<String> = m.iter().map(|(k, v)| format!("{k}={v}")).collect();
        writeln!(out, "metadata  {name}: {}", pairs.join(", "))?;
    }
    match info.time_range {
        Some((a, b)) => writeln!(
            out,
            "time      {:.3} s .. {:.3} s (duration {:.3} s, simulated)",
            a as f64 * 1e-9,
            b as f64 * 1e-9,
            (b - a) as f64 * 1e-9
        )?,
        None => writeln!(out, "time      no messages")?,
    }
    writeln!(out, "messages  {}", info.messages)?;
    writeln!(out, "channels  {}", info.channels.len())?;
    let width = info
        .channels
        .iter()
        .map(|c| c.topic.len())
        .max()
        .unwrap_or(0);
    for c in &info.channels {
        writeln!(
            out,
            "  {:<width$}  {:>9} msgs  {} ({} / {})",
            c.topic, c.messages, c.schema, c.schema_encoding, c.message_encoding
        )?;
    }
    out.flush()
}

pub fn export(file: &Path, topic: &str, out: Option<&Path>) -> anyhow::Result<ExitCode> {
    let rows = match out {
        Some(path) => {
            let f = std::fs::File::create(path)
                .with_context(|| format!("cannot create {}", path.display()))?;
            let mut w = std::io::BufWriter::new(f);
            let n = robosim::log::export_csv(file, topic, &mut w)?;
            w.flush()
                .with_context(|| format!("cannot write {}", path.display()))?;
            eprintln!("{n} rows of {topic} written to {}", path.display());
            n
        }
        None => {
            let mut w = std::io::BufWriter::new(stdout());
            robosim::log::export_csv(file, topic, &mut w)?
        }
    };
    let _ = rows;
    Ok(ExitCode::SUCCESS)
}

pub fn recover(input: &Path, output: &Path) -> anyhow::Result<ExitCode> {
    let r = robosim::log::recover(input, output)?;
    writeln!(
        stdout(),
        "{} messages written to {}{}",
        r.messages,
        output.display(),
        if r.was_truncated {
            " (the input was cut short)"
        } else {
            " (the input was complete)"
        }
    )
    .context("cannot write to standard output")?;
    Ok(ExitCode::SUCCESS)
}
