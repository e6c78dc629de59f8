//! Writing reports safely: files through a temporary file beside them, devices and FIFOs
//! in place, and no output over an input or over another output.
//!
//! A regular file (or a path that does not exist yet) is written into a temporary file in
//! the same directory, created with a random name and `O_EXCL` ([`tempfile`]), then
//! renamed over the target: an error leaves neither a partial file nor a damaged old one,
//! and nobody can plant a symbolic link at a guessable temporary name. An existing target
//! that is not a regular file (`/dev/null`, `/dev/full`, a FIFO, a link to
//! `/proc/self/fd/1`) is opened and written in place, never renamed over.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// A write to a stream or a FIFO whose reader has gone (`| head -1`) is done, not failed:
/// the reader took what it wanted.
fn closed_pipe_is_done(written: std::io::Result<()>) -> std::io::Result<()> {
    match written {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => other,
    }
}

/// Writes `contents` to `path`: atomically for a regular or new file, in place for a
/// device or a FIFO. A symbolic link to a regular file keeps the link and replaces the
/// file it points to; a dangling one is replaced by the file.
///
/// Every failure (a missing directory, no space left, a directory at `path`) is an
/// [`Error::Output`] naming the path.
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("report.json");
/// vmitune::output::write_atomic(&path, b"{}\n")?;
/// assert_eq!(std::fs::read(&path).unwrap(), b"{}\n");
/// # Ok::<(), vmitune::Error>(())
/// ```
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    write_atomic_with(path, |w| w.write_all(contents))
}

/// [`write_atomic`] of what `write` writes, through a buffer: a large output (a trace of
/// millions of rows) is streamed to its file, not built in memory first. `write` is
/// called once; its error fails the write as a write's would.
///
/// ```
/// use std::io::Write;
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("rows.csv");
/// vmitune::output::write_atomic_with(&path, |w| {
///     for i in 0..3 {
///         writeln!(w, "{i}")?;
///     }
///     Ok(())
/// })?;
/// assert_eq!(std::fs::read_to_string(&path).unwrap(), "0\n1\n2\n");
/// # Ok::<(), vmitune::Error>(())
/// ```
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let err = |e: std::io::Error| Error::Output {
        path: path.to_path_buf(),
        message: describe(&e),
    };
    // `/dev/stdout`, `/dev/fd/2`, `/proc/self/fd/1`: the process's own stream, whatever it
    // leads to. Written through the stream itself: replacing the regular file behind it
    // (`--trace /dev/stdout > run.txt`) would lose what else is printed, and clobber a
    // log that stderr appends to (`--trace /dev/stderr 2>> log`).
    if let Some(stream) = std_stream(path) {
        let written = match stream {
            StdStream::Out => buffered(std::io::stdout().lock(), write),
            StdStream::Err => buffered(std::io::stderr().lock(), write),
        };
        return closed_pipe_is_done(written).map_err(err);
    }
    let existing = match std::fs::metadata(path) {
        Ok(m) => Some(m),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(err(e)),
    };
    let target: PathBuf = match &existing {
        Some(m) if m.is_dir() => {
            return Err(Error::Output {
                path: path.to_path_buf(),
                message: "is a directory".into(),
            });
        }
        Some(m) if !m.is_file() => {
            return closed_pipe_is_done(write_in_place(path, write)).map_err(err);
        }
        // A link to a regular file: the file it names is replaced, the link stays.
        Some(_) if is_symlink(path) => std::fs::canonicalize(path).map_err(err)?,
        _ => path.to_path_buf(),
    };
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = target.file_name().ok_or_else(|| Error::Output {
        path: path.to_path_buf(),
        message: "not a file name".into(),
    })?;
    let prefix = format!(".{}.", name.to_string_lossy());
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    #[cfg(unix)]
    {
        // As `File::create` would: readable by whoever the umask lets read it (tempfile's
        // own default is 0600).
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(&dir).map_err(err)?;
    buffered(tmp.as_file_mut(), write).map_err(err)?;
    if let Some(m) = &existing {
        tmp.as_file()
            .set_permissions(m.permissions())
            .map_err(err)?;
    }
    tmp.as_file().sync_all().map_err(err)?;
    // On failure the temporary file is removed when `PersistError` drops it.
    tmp.persist(&target).map_err(|e| err(e.error))?;
    Ok(())
}

/// Standard output or standard error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum StdStream {
    Out,
    Err,
}

/// Which of the process's own streams `path` names, following its chain of symbolic
/// links (`/dev/stdout` → `/proc/self/fd/1` → …) until one link is a stream's name.
fn std_stream(path: &Path) -> Option<StdStream> {
    let pid = std::process::id();
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        let name = p.to_str().unwrap_or("");
        for (stream, fd) in [(StdStream::Out, 1), (StdStream::Err, 2)] {
            let names = [
                format!("/dev/fd/{fd}"),
                format!("/proc/self/fd/{fd}"),
                format!("/proc/{pid}/fd/{fd}"),
                format!("/proc/thread-self/fd/{fd}"),
            ];
            let std_name = if fd == 1 {
                "/dev/stdout"
            } else {
                "/dev/stderr"
            };
            if name == std_name || names.iter().any(|n| n == name) {
                return Some(stream);
            }
        }
        let next = std::fs::read_link(&p).ok()?;
        p = if next.is_absolute() {
            next
        } else {
            p.parent().unwrap_or(Path::new("/")).join(next)
        };
    }
    None
}

/// An I/O error's message without the temporary file's name that [`tempfile`] appends
/// (`… at path "dir/.name.XXXXXX.tmp"`): the user named the output, not that file.
fn describe(e: &std::io::Error) -> String {
    let text = e.to_string();
    match text.find(" at path ") {
        Some(i) => text[..i].to_string(),
        None => text,
    }
}

/// Whether `path` itself is a symbolic link.
fn is_symlink(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink())
}

/// Writes into an existing non-regular file (device, FIFO) without creating or renaming.
fn write_in_place(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    buffered(std::fs::OpenOptions::new().write(true).open(path)?, write)
}

/// `write` into `out` through a buffer, flushed at its end.
fn buffered<W: Write>(
    out: W,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::with_capacity(1 << 16, out);
    write(&mut out)?;
    out.flush()
}

/// Whether a path given to a command is read or written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// A file the command reads (a problem file, a report read back).
    Input,
    /// A file the command writes.
    Output,
}

/// One path of a command with the flag that named it, e.g. `("--output", path, Output)`.
pub type NamedPath<'a> = (&'a str, &'a Path, Role);

/// Refuses any output that is the same file as an input or as another output, by file
/// identity (device and inode on Unix), not by spelling: `in.json`, `./in.json` and a
/// link to it are one file. Outputs that do not exist yet are compared by their
/// directory's canonical path and their name. Existing devices and FIFOs (`/dev/null`
/// twice) are not files that an output could clobber and are let through.
///
/// ```
/// use std::path::Path;
/// use vmitune::output::{Role, check_distinct};
/// let a = Path::new("problems/paper-fig5.json");
/// let b = Path::new("./problems/../problems/paper-fig5.json");
/// let err = check_distinct(&[("--problem", a, Role::Input), ("--output", b, Role::Output)]);
/// assert!(err.unwrap_err().to_string().contains("--output and --problem"));
/// ```
pub fn check_distinct(paths: &[NamedPath<'_>]) -> Result<()> {
    let ids: Vec<Option<Identity>> = paths.iter().map(|(_, p, _)| identity(p)).collect();
    for (j, (flag_j, path_j, role_j)) in paths.iter().enumerate() {
        if *role_j != Role::Output {
            continue;
        }
        for (i, (flag_i, _, _)) in paths.iter().enumerate().take(j) {
            if let (Some(a), Some(b)) = (&ids[i], &ids[j])
                && a == b
            {
                return Err(Error::SameFile {
                    first: flag_j.to_string(),
                    second: flag_i.to_string(),
                    path: path_j.to_path_buf(),
                });
            }
        }
    }
    Ok(())
}

/// What makes two paths one file; `None` for what is never clobbered (devices, FIFOs)
/// or cannot be resolved (its directory is missing: writing it fails anyway).
#[derive(Debug, PartialEq, Eq)]
enum Identity {
    /// An existing regular file (or directory).
    #[cfg(unix)]
    Inode(u64, u64),
    /// An existing file where inodes are not available.
    #[cfg(not(unix))]
    Canonical(PathBuf),
    /// A file to be created: its directory's canonical path and its name.
    New(PathBuf),
}

fn identity(path: &Path) -> Option<Identity> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() || m.is_dir() => {
            #[cfg(unix)]
            {
                use std::os::unix::fs::MetadataExt;
                Some(Identity::Inode(m.dev(), m.ino()))
            }
            #[cfg(not(unix))]
            {
                std::fs::canonicalize(path).ok().map(Identity::Canonical)
            }
        }
        Ok(_) => None,
        Err(_) => {
            let name = path.file_name()?;
            let dir = match path.parent() {
                Some(d) if !d.as_os_str().is_empty() => d,
                _ => Path::new("."),
            };
            std::fs::canonicalize(dir)
                .ok()
                .map(|d| Identity::New(d.join(name)))
        }
    }
}

/// How writing to standard output ended.
#[derive(Debug)]
pub enum StdoutError {
    /// The reader went away (`vmitune … | head -1`): not an error, the command ends
    /// quietly with success, as a Unix filter does.
    BrokenPipe,
    /// Any other failure (no space left on `/dev/full`): reported, exit 2.
    Failed(Error),
}

/// Writes `text` to standard output and flushes it, telling a closed pipe apart from a
/// failed write.
pub fn print_stdout(text: &str) -> std::result::Result<(), StdoutError> {
    print_stdout_parts(&[text])
}

/// [`print_stdout`] of the concatenation of `parts`, written one after the other.
pub fn print_stdout_parts<S: AsRef<str>>(parts: &[S]) -> std::result::Result<(), StdoutError> {
    print_stdout_streamed(|write| Ok(parts.iter().try_for_each(|p| write(p.as_ref()))))
}

/// [`print_stdout`] of text that `produce` makes a part at a time, handing each to the
/// writer it is given (e.g. [`crate::SweepReport::write_json`]): `produce`'s own error is
/// [`StdoutError::Failed`]; the writer's, as for [`print_stdout`].
pub fn print_stdout_streamed(
    produce: impl FnOnce(
        &mut dyn FnMut(&str) -> std::io::Result<()>,
    ) -> crate::error::Result<std::io::Result<()>>,
) -> std::result::Result<(), StdoutError> {
    let mut out = std::io::stdout().lock();
    let written = produce(&mut |p| out.write_all(p.as_bytes())).map_err(StdoutError::Failed)?;
    written.and_then(|()| out.flush()).map_err(|e| {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            StdoutError::BrokenPipe
        } else {
            StdoutError::Failed(Error::Output {
                path: PathBuf::from("standard output"),
                message: e.to_string(),
            })
        }
    })
}
