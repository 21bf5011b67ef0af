//! Reading the files a user or an FMU's resources folder provides (model.toml, design.json)
//! without ever blocking: only regular files are opened (checked before the open, and on the
//! opened descriptor, which must be the same file), the open is non-blocking (a FIFO swapped in
//! between the two checks cannot make `open` wait for a writer), and at most a capped number of
//! bytes is read (a file that grows while it is read, or a huge one, is refused).

use std::fs::{File, Metadata, OpenOptions};
use std::io::{self, Read};
use std::path::{Path, PathBuf};

/// Largest model or design file read: 64 MiB (the paper example is 2 KiB; a 1000-rule model with
/// n_x = 40 is about 40 MiB of text).
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// What a file that is not regular is, for the error message.
fn kind(m: &Metadata) -> &'static str {
    let t = m.file_type();
    if t.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
    }
    "not a regular file"
}

fn refuse(what: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, what)
}

fn not_regular(m: &Metadata) -> io::Error {
    match kind(m) {
        "not a regular file" => refuse("not a regular file".into()),
        k => refuse(format!("is {k}, not a regular file")),
    }
}

fn too_large(size: u64, max: u64) -> io::Error {
    refuse(format!(
        "is {size} bytes, more than the limit of {max} bytes"
    ))
}

#[cfg(unix)]
fn open_nonblocking(path: &Path) -> io::Result<File> {
    use std::os::unix::fs::OpenOptionsExt;
    OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY | libc::O_CLOEXEC)
        .open(path)
}

#[cfg(not(unix))]
fn open_nonblocking(path: &Path) -> io::Result<File> {
    OpenOptions::new().read(true).open(path)
}

#[cfg(unix)]
fn same_file(a: &Metadata, b: &Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    a.dev() == b.dev() && a.ino() == b.ino()
}

#[cfg(not(unix))]
fn same_file(_: &Metadata, _: &Metadata) -> bool {
    true
}

/// The bytes of the regular file at `path` (symbolic links to regular files are followed), at
/// most `max` bytes; anything else (FIFO, socket, device, directory, a file replaced between
/// the checks, a file larger than `max`) is an `InvalidInput` error saying what it is.
pub fn read_regular(path: &Path, max: u64) -> io::Result<Vec<u8>> {
    let before = std::fs::metadata(path)?;
    if !before.is_file() {
        return Err(not_regular(&before));
    }
    if before.len() > max {
        return Err(too_large(before.len(), max));
    }
    let file = open_nonblocking(path)?;
    let after = file.metadata()?;
    if !after.is_file() {
        return Err(not_regular(&after));
    }
    if !same_file(&before, &after) {
        return Err(refuse(
            "was replaced by another file while it was being opened".into(),
        ));
    }
    if after.len() > max {
        return Err(too_large(after.len(), max));
    }
    let mut bytes = Vec::with_capacity(after.len() as usize);
    file.take(max + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max {
        return Err(refuse(format!(
            "grew beyond the limit of {max} bytes while it was being read"
        )));
    }
    Ok(bytes)
}

/// [`read_regular`], as UTF-8 text.
pub fn read_regular_to_string(path: &Path, max: u64) -> io::Result<String> {
    String::from_utf8(read_regular(path, max)?).map_err(|e| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!(
                "is not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

/// A file of an FMU's resources folder that could not be read, with its path.
#[derive(Debug, thiserror::Error)]
#[error("cannot read {}: {source}", path.display())]
pub struct ReadError {
    /// The file.
    pub path: PathBuf,
    /// Why (an `InvalidData` error for text that is not UTF-8).
    pub source: io::Error,
}

/// The text of `dir/name` ([`read_regular`], at most [`MAX_FILE_BYTES`]): what an FMU reads
/// from its resources folder at fmi2Instantiate, where a FIFO must not hang the call.
pub fn read_resource_text(dir: &Path, name: &str) -> Result<String, ReadError> {
    let bytes = read_resource(dir, name)?;
    String::from_utf8(bytes).map_err(|e| ReadError {
        path: dir.join(name),
        source: io::Error::new(io::ErrorKind::InvalidData, e),
    })
}

/// The bytes of `dir/name`, as [`read_resource_text`] reads them.
pub fn read_resource(dir: &Path, name: &str) -> Result<Vec<u8>, ReadError> {
    let path = dir.join(name);
    read_regular(&path, MAX_FILE_BYTES).map_err(|source| ReadError { path, source })
}
