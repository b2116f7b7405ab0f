//! Files from outside are hostile: every file the tools write goes through [`write()`] (a
//! temporary file in the target folder, renamed into place, never through a link or onto a
//! device or FIFO), every folder they write into through [`ensure_dir`], appends through
//! [`open_append`], and every file they read through [`read`] / [`read_string`] (regular files
//! only, bounded before and while reading, so `/dev/zero` or a FIFO fail at once).
//!
//! A crate of its own so that `dynamics-gen` (build scripts), `sweep` and the command line
//! share one implementation without an import against the data flow.

use std::fs::{self, File, Metadata, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// What a refused or failed read or write was.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The path names a symbolic link; nothing is written through it.
    #[error("{}: is a symbolic link; refusing to write through it (remove it or choose another path)", path.display())]
    Link { path: PathBuf },
    /// The path names something other than a regular file (a folder, FIFO, device, socket).
    #[error("{}: is {what}, not a regular file", path.display())]
    NotRegular { path: PathBuf, what: &'static str },
    /// A folder to write into is a link or not a folder.
    #[error("{}: {why}", path.display())]
    BadDir { path: PathBuf, why: String },
    /// The file is larger than the limit of what is read.
    #[error("{}: the file has {size} bytes; the limit is {limit} bytes", path.display())]
    TooLarge {
        path: PathBuf,
        size: u64,
        limit: u64,
    },
    /// An I/O error (said once, with the path).
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl Error {
    fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
        move |source| Error::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// Whether the file was not there (reading a file that may be missing).
    pub fn is_not_found(&self) -> bool {
        matches!(self, Error::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound)
    }
}

/// What a file that is not regular is, for messages.
fn kind(m: &Metadata) -> &'static str {
    let t = m.file_type();
    if t.is_dir() {
        return "a folder";
    }
    if t.is_file() {
        return "a regular file";
    }
    if t.is_symlink() {
        return "a symbolic link";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "not a regular file"
}

/// Checks that a write destination is absent or a regular file (not a link).
fn check_destination(path: &Path) -> Result<(), Error> {
    match fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => Err(Error::Link { path: path.into() }),
        Ok(m) if !m.file_type().is_file() => Err(Error::NotRegular {
            path: path.into(),
            what: kind(&m),
        }),
        Ok(_) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(Error::io(path)(e)),
    }
}

/// The folder a file is written into (`.` for a bare file name).
fn parent(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Creates `dir` (and missing parents) for writing into, refusing when `dir` or a folder it
/// creates into is a symbolic link or not a folder. Folders above the first one that exists
/// are the caller's choice and are not checked.
pub fn ensure_dir(dir: &Path) -> Result<(), Error> {
    let mut missing = Vec::new();
    let mut at = dir;
    loop {
        match fs::symlink_metadata(at) {
            Ok(m) => {
                if m.file_type().is_symlink() {
                    // The folder itself, or one we create into, may not be a link.
                    return Err(Error::BadDir {
                        path: at.into(),
                        why: "is a symbolic link; refusing to write into it (give the real folder)"
                            .into(),
                    });
                }
                if !m.is_dir() {
                    return Err(Error::BadDir {
                        path: at.into(),
                        why: format!("is {}, not a folder", kind(&m)),
                    });
                }
                break;
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                missing.push(at);
                match at.parent() {
                    Some(p) if !p.as_os_str().is_empty() => at = p,
                    _ => break,
                }
            }
            Err(e) => return Err(Error::io(at)(e)),
        }
    }
    for d in missing.into_iter().rev() {
        match fs::create_dir(d) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(Error::io(d)(e)),
        }
        let m = fs::symlink_metadata(d).map_err(Error::io(d))?;
        if !m.is_dir() {
            return Err(Error::BadDir {
                path: d.into(),
                why: format!("is {}, not a folder", kind(&m)),
            });
        }
    }
    Ok(())
}

/// Writes `bytes` to `path`: into a new temporary file in the same folder, synced, then
/// renamed over `path`. Refuses when `path` is a link or exists and is not a regular file,
/// and when its folder is a link.
pub fn write(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    write_with(path, |f| f.write_all(bytes))
}

/// [`write()`], with the content produced by `fill` into the temporary file (for writers that
/// want a `Write`).
pub fn write_with(
    path: &Path,
    fill: impl FnOnce(&mut File) -> std::io::Result<()>,
) -> Result<(), Error> {
    let dir = parent(path);
    ensure_dir(dir)?;
    check_destination(path)?;
    let mut tmp = builder("").tempfile_in(dir).map_err(Error::io(dir))?;
    fill(tmp.as_file_mut()).map_err(Error::io(path))?;
    tmp.as_file().sync_data().map_err(Error::io(path))?;
    // Checked again just before the rename: rename replaces a link rather than following
    // it, but a folder or device that appeared in between is still refused.
    check_destination(path)?;
    tmp.persist(path).map_err(|e| Error::io(path)(e.error))?;
    Ok(())
}

/// A temporary file beside the destination, with the permissions a plain create gives
/// (0666 less the umask) rather than the temporary file's 0600.
fn builder(suffix: &str) -> tempfile::Builder<'static, '_> {
    let mut b = tempfile::Builder::new();
    b.prefix(".tmp-").suffix(suffix);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        b.permissions(fs::Permissions::from_mode(0o666));
    }
    b
}

/// [`write()`] through a closure that writes the file at a temporary path itself (libraries
/// such as plotters that take a path): `render` is called with a fresh temporary path in
/// `path`'s folder, whose result is then renamed over `path`.
pub fn write_via_path<T, E>(
    path: &Path,
    render: impl FnOnce(&Path) -> Result<T, E>,
) -> Result<Result<T, E>, Error> {
    let dir = parent(path);
    ensure_dir(dir)?;
    check_destination(path)?;
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    let tmp = builder(&ext).tempfile_in(dir).map_err(Error::io(dir))?;
    let value = match render(tmp.path()) {
        Ok(v) => v,
        Err(e) => return Ok(Err(e)),
    };
    // The renderer wrote to the path; the file must still be the one created (not replaced).
    let m = fs::symlink_metadata(tmp.path()).map_err(Error::io(tmp.path()))?;
    if !m.file_type().is_file() {
        return Err(Error::NotRegular {
            path: tmp.path().into(),
            what: kind(&m),
        });
    }
    check_destination(path)?;
    tmp.persist(path).map_err(|e| Error::io(path)(e.error))?;
    Ok(Ok(value))
}

/// Opens `path` for appending (created when missing), refusing a link or a file that is not
/// regular.
pub fn open_append(path: &Path) -> Result<File, Error> {
    ensure_dir(parent(path))?;
    check_destination(path)?;
    let mut o = OpenOptions::new();
    o.create(true).append(true);
    no_follow(&mut o);
    let f = o.open(path).map_err(Error::io(path))?;
    regular(path, &f)?;
    Ok(f)
}

/// Opens a regular file for reading and writing (cutting a torn line), refusing links.
pub fn open_rw(path: &Path) -> Result<File, Error> {
    check_destination(path)?;
    let mut o = OpenOptions::new();
    o.read(true).write(true);
    no_follow(&mut o);
    let f = o.open(path).map_err(Error::io(path))?;
    regular(path, &f)?;
    Ok(f)
}

#[cfg(unix)]
fn no_follow(o: &mut OpenOptions) {
    use std::os::unix::fs::OpenOptionsExt;
    o.custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK);
}

#[cfg(not(unix))]
fn no_follow(_: &mut OpenOptions) {}

#[cfg(unix)]
fn non_blocking(o: &mut OpenOptions) {
    use std::os::unix::fs::OpenOptionsExt;
    o.custom_flags(libc::O_NONBLOCK);
}

#[cfg(not(unix))]
fn non_blocking(_: &mut OpenOptions) {}

fn regular(path: &Path, f: &File) -> Result<Metadata, Error> {
    let m = f.metadata().map_err(Error::io(path))?;
    if !m.file_type().is_file() {
        return Err(Error::NotRegular {
            path: path.into(),
            what: kind(&m),
        });
    }
    Ok(m)
}

/// Reads at most `limit` bytes of the regular file `path` (links to one are followed: the
/// user named it). A file that is not regular (a FIFO, `/dev/zero`, a folder) is refused
/// before it is opened for reading; one larger than `limit` is refused from its metadata, and
/// the read itself stops at `limit + 1` bytes in case it grows.
pub fn read(path: &Path, limit: u64) -> Result<Vec<u8>, Error> {
    let m = fs::metadata(path).map_err(Error::io(path))?;
    if !m.file_type().is_file() {
        return Err(Error::NotRegular {
            path: path.into(),
            what: kind(&m),
        });
    }
    if m.len() > limit {
        return Err(Error::TooLarge {
            path: path.into(),
            size: m.len(),
            limit,
        });
    }
    let mut o = OpenOptions::new();
    o.read(true);
    non_blocking(&mut o);
    let f = o.open(path).map_err(Error::io(path))?;
    let m = regular(path, &f)?;
    let mut bytes = Vec::with_capacity(m.len().min(limit) as usize);
    f.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(Error::io(path))?;
    if bytes.len() as u64 > limit {
        return Err(Error::TooLarge {
            path: path.into(),
            size: bytes.len() as u64,
            limit,
        });
    }
    Ok(bytes)
}

/// [`read`] of a UTF-8 text file; invalid UTF-8 is an error that does not show the content.
pub fn read_string(path: &Path, limit: u64) -> Result<String, Error> {
    let bytes = read(path, limit)?;
    String::from_utf8(bytes).map_err(|e| Error::Io {
        path: path.into(),
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "not UTF-8 text (byte {} is invalid)",
                e.utf8_error().valid_up_to()
            ),
        ),
    })
}

#[cfg(test)]
mod tests;
