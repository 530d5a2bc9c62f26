//! Standard output for every command: a reader that hangs up early (`robosim fk ... | head
//! -c 10`, `robosim check | head -1`) ends the output quietly, where `println!` would panic
//! on the broken pipe. Nothing more is written after that; the command itself runs to its
//! end (a recording in progress is still finished). Any other write error (standard output
//! redirected to a full disk) is kept and reported when the command ends ([`finish`]).

use std::io::{ErrorKind, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// A reader hung up: further output is dropped.
static CLOSED: AtomicBool = AtomicBool::new(false);
/// The first write error other than a broken pipe.
static FAILED: Mutex<Option<String>> = Mutex::new(None);

/// A writer that turns a broken pipe into "output ends here" (other errors stay errors).
pub struct Quiet<W> {
    inner: W,
}

impl<W: Write> Quiet<W> {
    pub fn new(inner: W) -> Quiet<W> {
        Quiet { inner }
    }

    fn settle<T>(r: std::io::Result<T>, gone: T) -> std::io::Result<T> {
        match r {
            Err(e) if e.kind() == ErrorKind::BrokenPipe => {
                CLOSED.store(true, Ordering::Relaxed);
                Ok(gone)
            }
            r => r,
        }
    }
}

impl<W: Write> Write for Quiet<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if CLOSED.load(Ordering::Relaxed) {
            return Ok(buf.len());
        }
        let r = self.inner.write(buf);
        Self::settle(r, buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        if CLOSED.load(Ordering::Relaxed) {
            return Ok(());
        }
        let r = self.inner.flush();
        Self::settle(r, ())
    }
}

/// Standard output, locked, behind [`Quiet`].
pub fn stdout() -> Quiet<std::io::StdoutLock<'static>> {
    Quiet::new(std::io::stdout().lock())
}

/// Writes one line to standard output (what [`outln!`] expands to); never panics.
pub fn line(args: std::fmt::Arguments<'_>) {
    let mut out = stdout();
    if let Err(e) = writeln!(out, "{args}").and_then(|_| out.flush()) {
        note(e);
    }
}

/// Keeps the first write error for [`finish`].
pub fn note(e: std::io::Error) {
    if let Ok(mut f) = FAILED.lock() {
        f.get_or_insert_with(|| e.to_string());
    }
}

/// The first write error (not a broken pipe) of the command, if any.
pub fn finish() -> Option<String> {
    FAILED.lock().ok().and_then(|mut f| f.take())
}

/// `println!` for the commands: ends quietly on a closed pipe ([`line`]).
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::cli::output::line(format_args!($($t)*))
    };
}
pub(crate) use outln;
