//! Which files robosim reads and writes on behalf of a script or a data file, and how: the
//! one place that resolves such paths, so that a program downloaded with symbolic links in it
//! cannot reach anything outside its own directory.
//!
//! **The rule** ([`resolve`]), used for every path a script or a data file names — script
//! imports, points files (`save_points` / `load_points`), recordings started by a script
//! (`start_log`), scene files (`load_scene`), mesh files named by scene and robot files,
//! robot files loaded by name (`load_robot`), and future outputs such as `draw("cell.svg")`:
//!
//! 1. the name is relative and made of plain components only: no absolute path, no `..`,
//!    no backslash, drive letter (`:`) or NUL;
//! 2. it is taken relative to the *allowed directory* (the script's directory, the robot
//!    file's or scene file's directory, the robots directory), and the result is
//!    canonicalised: every symbolic link is followed, and the real path must still lie inside
//!    the (canonicalised) allowed directory — a link may point elsewhere inside it, never out;
//! 3. reading: the file must exist and be a regular file (no FIFO, device or directory), and
//!    it is read up to a size cap ([`read_regular`]); writing: the parent directory must lie
//!    inside the allowed directory, an existing file must be a regular file and not a
//!    symbolic link (also not a dangling one), and it is replaced by renaming a temporary
//!    file into place ([`write_atomic`]) — a half-written file never appears and a link at
//!    the destination is replaced, not followed.
//!
//! Files given on the command line (`--robot`, `--scene`, the script itself, `log` inputs)
//! are the user's choice and are not confined, but they are still read with
//! [`read_regular`] (regular files only, size cap) and outputs are never the input
//! ([`same_file`]). Recordings written while a program runs stay in place and are locked
//! ([`create_locked`]) rather than renamed at the end: a recording cut short by `kill -9`
//! must still be on disk to be recovered.
//!
//! A picture or plot output (`draw("cell.svg")`) is meant to use the same two calls:
//! `resolve(program_dir, name, Access::Write)` then [`write_atomic`].
//!
//! This module uses the standard library only and knows nothing of scripts or robots.

use std::fs::{File, OpenOptions};
use std::io::{self, Read, Write};
use std::path::{Component, Path, PathBuf};

/// Largest text data file (robot, scene, points file, script, module) read: 16 MiB.
pub const MAX_TEXT_FILE_BYTES: u64 = 16 << 20;
/// Largest mesh file read: 64 MiB (about 1.3 million binary STL triangles).
pub const MAX_MESH_FILE_BYTES: u64 = 64 << 20;

/// What a resolved path is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// An existing regular file to read.
    Read,
    /// A file to create or replace.
    Write,
}

/// Checks a name before any file is touched: relative, plain components only.
pub fn check_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("the file name is empty".into());
    }
    if name.contains('\\') || name.contains(':') || name.contains('\0') {
        return Err("file names may not contain `\\`, `:` or NUL".into());
    }
    let p = Path::new(name);
    if p.is_absolute() || name.starts_with('/') {
        return Err(
            "absolute paths are not allowed (give a name relative to the directory)".into(),
        );
    }
    for c in p.components() {
        match c {
            Component::Normal(_) | Component::CurDir => {}
            _ => return Err("`..` is not allowed (the file must lie inside the directory)".into()),
        }
    }
    Ok(())
}

/// Resolves `name` inside the allowed directory `dir` by the rule of the module doc. The
/// error says why (without the file's content or size); callers add what they were doing.
pub fn resolve(dir: &Path, name: &str, access: Access) -> Result<PathBuf, String> {
    check_name(name)?;
    let base = dir
        .canonicalize()
        .map_err(|e| format!("cannot open the directory {}: {e}", dir.display()))?;
    let joined = base.join(name);
    match access {
        Access::Read => {
            let real = joined
                .canonicalize()
                .map_err(|e| format!("no file {} ({e})", joined.display()))?;
            if !real.starts_with(&base) {
                return Err(format!(
                    "{} leads outside {} (a symbolic link out of the directory)",
                    joined.display(),
                    base.display()
                ));
            }
            let meta = std::fs::metadata(&real).map_err(|e| format!("{}: {e}", real.display()))?;
            if !meta.is_file() {
                return Err(format!("{} is not a regular file", joined.display()));
            }
            Ok(real)
        }
        Access::Write => {
            let file_name = joined
                .file_name()
                .ok_or_else(|| format!("{name:?} names no file"))?
                .to_owned();
            let parent = joined.parent().unwrap_or(&base);
            let parent = parent
                .canonicalize()
                .map_err(|e| format!("cannot open the directory {}: {e}", parent.display()))?;
            if !parent.starts_with(&base) {
                return Err(format!(
                    "{} leads outside {} (a symbolic link out of the directory)",
                    joined.display(),
                    base.display()
                ));
            }
            let target = parent.join(file_name);
            check_writable(&target)?;
            Ok(target)
        }
    }
}

/// An existing output must be a regular file that is not a symbolic link (dangling or not)
/// and has no other hard links (writing it would change another name too).
fn check_writable(target: &Path) -> Result<(), String> {
    match std::fs::symlink_metadata(target) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(format!("{}: {e}", target.display())),
        Ok(m) if m.file_type().is_symlink() => Err(format!(
            "{} is a symbolic link; outputs are never written through links",
            target.display()
        )),
        Ok(m) if !m.is_file() => Err(format!("{} is not a regular file", target.display())),
        Ok(m) if hard_links(&m) > 1 => Err(format!(
            "{} has other hard links; writing it would change them too",
            target.display()
        )),
        Ok(_) => Ok(()),
    }
}

#[cfg(unix)]
fn hard_links(m: &std::fs::Metadata) -> u64 {
    std::os::unix::fs::MetadataExt::nlink(m)
}

#[cfg(not(unix))]
fn hard_links(_: &std::fs::Metadata) -> u64 {
    1
}

/// Reads a regular file, at most `max` bytes: a FIFO, device or directory is refused before
/// it is opened (so a FIFO cannot block and `/dev/zero` is not read), and a larger file is
/// an error naming the limit. The error is an `io::Error` whose message names no content.
pub fn read_regular(path: &Path, max: u64) -> io::Result<Vec<u8>> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "not a regular file (FIFOs, devices and directories are not read)",
        ));
    }
    if meta.len() > max {
        return Err(too_large(max));
    }
    let file = File::open(path)?;
    // The same check on the opened file, in case the name was swapped in between.
    if !file.metadata()?.is_file() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "not a regular file",
        ));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(max + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max {
        return Err(too_large(max));
    }
    Ok(bytes)
}

fn too_large(max: u64) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidData,
        format!("larger than the limit of {}", fmt_bytes(max)),
    )
}

/// `16 MiB`, `512 KiB`, `100 bytes`.
pub fn fmt_bytes(n: u64) -> String {
    if n >= 1 << 20 && n.is_multiple_of(1 << 20) {
        format!("{} MiB", n >> 20)
    } else if n >= 1 << 10 && n.is_multiple_of(1 << 10) {
        format!("{} KiB", n >> 10)
    } else {
        format!("{n} bytes")
    }
}

/// [`read_regular`] as UTF-8 text (capped at [`MAX_TEXT_FILE_BYTES`]).
pub fn read_text(path: &Path) -> io::Result<String> {
    let bytes = read_regular(path, MAX_TEXT_FILE_BYTES)?;
    String::from_utf8(bytes)
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, format!("not UTF-8 text ({e})")))
}

/// A temporary name next to `path`, unique per process and call.
fn temp_name(path: &Path) -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.{n}.tmp", std::process::id()))
}

/// An output written through a temporary file in the same directory, renamed into place by
/// [`AtomicFile::commit`]; dropped without commit, the temporary file is removed and the
/// destination is untouched.
pub struct AtomicFile {
    file: Option<io::BufWriter<File>>,
    temp: PathBuf,
    path: PathBuf,
}

impl AtomicFile {
    /// Starts writing `path` (refused if it exists and is a symbolic link, not a regular
    /// file, or hard-linked elsewhere).
    pub fn create(path: &Path) -> io::Result<AtomicFile> {
        check_writable(path).map_err(|m| io::Error::new(io::ErrorKind::InvalidInput, m))?;
        let temp = temp_name(path);
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temp)?;
        Ok(AtomicFile {
            file: Some(io::BufWriter::new(file)),
            temp,
            path: path.to_path_buf(),
        })
    }

    /// Flushes, syncs and renames the temporary file onto the destination.
    pub fn commit(mut self) -> io::Result<()> {
        let w = self
            .file
            .take()
            .ok_or_else(|| io::Error::other("already committed"))?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&self.temp, &self.path)
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match &mut self.file {
            Some(f) => f.write(buf),
            None => Err(io::Error::other("already committed")),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match &mut self.file {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

impl std::io::Seek for AtomicFile {
    fn seek(&mut self, pos: io::SeekFrom) -> io::Result<u64> {
        match &mut self.file {
            Some(f) => f.seek(pos),
            None => Err(io::Error::other("already committed")),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// Writes `bytes` to `path` through [`AtomicFile`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes)?;
    f.commit()
}

/// Opens a file that is written while the program runs (a recording) in place: created if
/// missing, refused if it is a symbolic link or hard-linked elsewhere, locked exclusively
/// (a second writer gets an error instead of corrupting it), and only then emptied. The
/// lock lasts as long as the `File` (the process) does. Anything other than a regular file
/// (`/dev/null`, `/dev/full`) is opened as it is, unlocked.
pub fn create_locked(path: &Path) -> io::Result<File> {
    let existing = match std::fs::symlink_metadata(path) {
        Ok(m) => Some(m),
        Err(e) if e.kind() == io::ErrorKind::NotFound => None,
        Err(e) => return Err(e),
    };
    if let Some(m) = &existing {
        if m.file_type().is_symlink() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "a symbolic link; recordings are never written through links",
            ));
        }
        if m.is_file() && hard_links(m) > 1 {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "the file has other hard links; writing it would change them too",
            ));
        }
        if !m.is_file() {
            return OpenOptions::new().write(true).open(path);
        }
    }
    let file = OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            return Err(io::Error::new(
                io::ErrorKind::WouldBlock,
                "another process is writing this file (it is locked)",
            ))
        }
        Err(std::fs::TryLockError::Error(e)) => return Err(e),
    }
    file.set_len(0)?;
    Ok(file)
}

/// Whether `a` and `b` are the same file: the same device and inode (so also through
/// symbolic and hard links); `false` when either does not exist.
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => same_inode(&x, &y),
        _ => false,
    }
}

#[cfg(unix)]
fn same_inode(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    a.dev() == b.dev() && a.ino() == b.ino()
}

#[cfg(not(unix))]
fn same_inode(_: &std::fs::Metadata, _: &std::fs::Metadata) -> bool {
    false
}

/// Refuses an output that is one of the inputs: `Err` names the input.
pub fn check_not_input(output: &Path, inputs: &[&Path]) -> Result<(), String> {
    for input in inputs {
        if same_file(output, input) {
            return Err(format!(
                "{} is the input {}; refusing to overwrite it (choose another output file)",
                output.display(),
                input.display()
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("robosim-files-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn names_must_be_relative_and_plain() {
        for ok in ["a.toml", "sub/a.toml", "./a.toml"] {
            assert!(check_name(ok).is_ok(), "{ok}");
        }
        for bad in [
            "",
            "/etc/passwd",
            "../x",
            "a/../../x",
            "C:\\x",
            "a\\b",
            "a\0b",
        ] {
            assert!(check_name(bad).is_err(), "{bad:?}");
        }
    }

    #[cfg(unix)]
    #[test]
    fn symlinks_out_of_the_directory_are_refused_for_reading_and_writing() {
        let d = temp_dir("links");
        let inside = d.join("prog");
        std::fs::create_dir_all(&inside).unwrap();
        std::fs::write(d.join("secret.toml"), "x").unwrap();
        std::fs::write(inside.join("ok.toml"), "y").unwrap();
        std::os::unix::fs::symlink(d.join("secret.toml"), inside.join("out.toml")).unwrap();
        std::os::unix::fs::symlink(inside.join("ok.toml"), inside.join("in.toml")).unwrap();
        std::os::unix::fs::symlink(d.join("missing.toml"), inside.join("dangling.toml")).unwrap();
        std::os::unix::fs::symlink(&d, inside.join("up")).unwrap();
        let e = resolve(&inside, "out.toml", Access::Read).unwrap_err();
        assert!(e.contains("outside"), "{e}");
        assert!(resolve(&inside, "in.toml", Access::Read).is_ok());
        let e = resolve(&inside, "up/secret.toml", Access::Read).unwrap_err();
        assert!(e.contains("outside"), "{e}");
        for name in ["out.toml", "in.toml", "dangling.toml"] {
            let e = resolve(&inside, name, Access::Write).unwrap_err();
            assert!(e.contains("symbolic link"), "{name}: {e}");
        }
        let e = resolve(&inside, "up/new.toml", Access::Write).unwrap_err();
        assert!(e.contains("outside"), "{e}");
        assert_eq!(
            resolve(&inside, "new.toml", Access::Write).unwrap(),
            inside.canonicalize().unwrap().join("new.toml")
        );
        let _ = std::fs::remove_dir_all(&d);
    }

    #[cfg(unix)]
    #[test]
    fn fifos_and_devices_are_not_read_and_sizes_are_capped() {
        let e = read_regular(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let d = temp_dir("fifo");
        let fifo = d.join("mesh.stl");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            // Would block forever if it were opened.
            let e = read_regular(&fifo, 1 << 20).unwrap_err();
            assert!(e.to_string().contains("not a regular file"), "{e}");
            let e = resolve(&d, "mesh.stl", Access::Read).unwrap_err();
            assert!(e.contains("not a regular file"), "{e}");
        }
        std::fs::write(d.join("big"), vec![b'x'; 2000]).unwrap();
        let e = read_regular(&d.join("big"), 1024).unwrap_err();
        assert!(e.to_string().contains("limit of 1 KiB"), "{e}");
        assert_eq!(read_regular(&d.join("big"), 2000).unwrap().len(), 2000);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn atomic_writes_replace_the_file_or_leave_it_alone() {
        let d = temp_dir("atomic");
        let p = d.join("out.csv");
        std::fs::write(&p, "old").unwrap();
        {
            let mut f = AtomicFile::create(&p).unwrap();
            f.write_all(b"half").unwrap();
            // Dropped without commit: the old content stays, no temporary file is left.
        }
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        write_atomic(&p, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[cfg(unix)]
    #[test]
    fn a_locked_recording_cannot_be_opened_twice_and_links_are_the_same_file() {
        let d = temp_dir("lock");
        let p = d.join("run.mcap");
        let first = create_locked(&p).unwrap();
        let e = create_locked(&p).unwrap_err();
        assert!(e.to_string().contains("locked"), "{e}");
        drop(first);
        create_locked(&p).unwrap();
        let link = d.join("link.mcap");
        std::os::unix::fs::symlink(&p, &link).unwrap();
        assert!(same_file(&p, &link));
        let e = create_locked(&link).unwrap_err();
        assert!(e.to_string().contains("symbolic link"), "{e}");
        let hard = d.join("hard.mcap");
        std::fs::hard_link(&p, &hard).unwrap();
        assert!(same_file(&p, &hard));
        assert!(check_not_input(&hard, &[&p])
            .unwrap_err()
            .contains("is the input"));
        assert!(check_not_input(&d.join("other.mcap"), &[&p]).is_ok());
        let _ = std::fs::remove_dir_all(&d);
    }
}
