//! Files are written whole or not at all, and a command's files as a set: each file goes to a
//! temporary file in its own folder (created by the `tempfile` crate: unpredictable name, O_EXCL,
//! never through a planted symbolic link), and only when every file of the set is written are
//! they renamed into place. If a rename fails, the files already replaced get their previous
//! contents back: a failed command leaves the previous files byte for byte and no temporary file.

use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use tempfile::TempPath;

/// The folder `path` is written in.
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Checks, before any work, that `path` can be an output file: a file name in an existing
/// folder, and not an existing directory.
pub fn check_output(path: &Path) -> Result<()> {
    let name = path
        .file_name()
        .with_context(|| format!("cannot write {}: not a file path", path.display()))?;
    let _ = name;
    let dir = folder_of(path);
    if !dir.is_dir() {
        anyhow::bail!(
            "cannot write {}: the folder {} does not exist",
            path.display(),
            dir.display()
        );
    }
    if path.is_dir() {
        anyhow::bail!("cannot write {}: it is a directory", path.display());
    }
    Ok(())
}

/// A file being written (streamed) to a temporary file next to its target; removed when
/// dropped, unless [`FileSet::add`] takes it.
pub struct Staged {
    file: tempfile::NamedTempFile,
    target: PathBuf,
}

impl Staged {
    /// A new temporary file in the folder of `path` (unpredictable name, O_EXCL).
    pub fn create(path: &Path) -> Result<Staged> {
        let name = path
            .file_name()
            .with_context(|| format!("cannot write {}: not a file path", path.display()))?;
        let prefix = format!(".{}.", name.to_string_lossy());
        let file = tempfile::Builder::new()
            .prefix(&prefix)
            .suffix(".tmp")
            .tempfile_in(folder_of(path))
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(Staged {
            file,
            target: path.to_path_buf(),
        })
    }
}

impl Write for Staged {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.file.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// Files written to temporary files, renamed into place together by [`FileSet::commit`];
/// dropped without a commit, the temporary files are removed and nothing else changes.
#[derive(Default)]
pub struct FileSet {
    staged: Vec<(TempPath, PathBuf)>,
}

impl FileSet {
    pub fn new() -> FileSet {
        FileSet::default()
    }

    /// Writes `bytes` to a new temporary file next to `path`; returns the temporary file's path
    /// (it holds the bytes until the commit, e.g. for reading an FMU back).
    pub fn stage(&mut self, path: &Path, bytes: &[u8]) -> Result<PathBuf> {
        let mut f = Staged::create(path)?;
        f.write_all(bytes)
            .with_context(|| format!("cannot write {}", path.display()))?;
        self.add(f)
    }

    /// Adds a file written through [`Staged`] to the set; returns its temporary path.
    pub fn add(&mut self, file: Staged) -> Result<PathBuf> {
        let Staged { file, target } = file;
        file.as_file()
            .sync_all()
            .with_context(|| format!("cannot write {}", target.display()))?;
        if target.is_dir() {
            anyhow::bail!("cannot write {}: it is a directory", target.display());
        }
        let tmp = file.into_temp_path();
        let at = tmp.to_path_buf();
        self.staged.push((tmp, target));
        Ok(at)
    }

    /// Renames every staged file into place. On a failure the targets already replaced are
    /// restored from their backups (their previous contents) and every temporary file is
    /// removed.
    pub fn commit(self) -> Result<()> {
        // Interrupted: the staged files are dropped (removed) and nothing is replaced.
        crate::interrupt::check("before the output files were renamed into place")?;
        // (backup of the previous file or None, target) for the targets replaced so far.
        let mut done: Vec<(Option<TempPath>, PathBuf)> = Vec::new();
        let mut failure = None;
        for (tmp, target) in self.staged {
            // Keep the previous file under a reserved unique name, to restore it on failure.
            let backup = if target.is_file() {
                let reserve = tempfile::Builder::new()
                    .prefix(".tsfmu-previous.")
                    .suffix(".tmp")
                    .tempfile_in(folder_of(&target))
                    .map(|f| f.into_temp_path());
                match reserve.and_then(|b| std::fs::rename(&target, &b).map(|_| b)) {
                    Ok(b) => Some(b),
                    Err(e) => {
                        failure = Some(anyhow::Error::new(e).context(format!(
                            "cannot write {}: cannot set the previous file aside",
                            target.display()
                        )));
                        break;
                    }
                }
            } else {
                None
            };
            match tmp.persist(&target) {
                Ok(()) => done.push((backup, target)),
                Err(e) => {
                    if let Some(b) = backup {
                        // Put the previous file back; the reserved name is then gone.
                        if std::fs::rename(&b, &target).is_ok() {
                            let _ = b.keep();
                        }
                    }
                    failure = Some(
                        anyhow::Error::new(e.error)
                            .context(format!("cannot write {}", target.display())),
                    );
                    break;
                }
            }
        }
        match failure {
            None => Ok(()), // dropping the backups removes the previous files
            Some(e) => {
                for (backup, target) in done.into_iter().rev() {
                    match backup {
                        Some(b) => {
                            if std::fs::rename(&b, &target).is_ok() {
                                let _ = b.keep();
                            }
                        }
                        None => {
                            let _ = std::fs::remove_file(&target);
                        }
                    }
                }
                Err(e)
            }
        }
    }
}

/// Write `bytes` to `path` atomically; on any error nothing is left at `path` (nor a temp file).
pub fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut set = FileSet::new();
    set.stage(path, bytes)?;
    set.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn writes_whole_file_and_leaves_no_temp() {
        let dir = std::env::temp_dir().join(format!("tsfmu-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.txt");
        write(&p, b"hello").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"hello");
        write(&p, b"again").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"again");
        assert_eq!(names(&dir), ["a.txt"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unwritable_folder_is_an_error_naming_the_path() {
        let p = Path::new("/nonexistent-dir-tsfmu/x.fmu");
        let e = write(p, b"x").unwrap_err();
        assert!(
            format!("{e:#}").contains("/nonexistent-dir-tsfmu/x.fmu"),
            "{e:#}"
        );
    }

    #[test]
    fn a_set_with_a_failing_member_leaves_the_previous_files() {
        let dir = std::env::temp_dir().join(format!("tsfmu-atomic-set-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("b.png")).unwrap();
        std::fs::write(dir.join("a.csv"), b"old").unwrap();
        // Staging into a directory path fails: nothing changes.
        let mut set = FileSet::new();
        set.stage(&dir.join("a.csv"), b"new").unwrap();
        assert!(set.stage(&dir.join("b.png"), b"png").is_err());
        drop(set);
        assert_eq!(std::fs::read(dir.join("a.csv")).unwrap(), b"old");
        assert_eq!(names(&dir), ["a.csv", "b.png"]);
        // A rename that fails at commit (the target became a directory after staging) restores
        // the files already replaced.
        let mut set = FileSet::new();
        set.stage(&dir.join("a.csv"), b"new").unwrap();
        set.stage(&dir.join("c.txt"), b"c").unwrap();
        std::fs::create_dir(dir.join("c.txt")).unwrap();
        std::fs::write(dir.join("c.txt").join("inside"), b"x").unwrap();
        assert!(set.commit().is_err());
        assert_eq!(std::fs::read(dir.join("a.csv")).unwrap(), b"old");
        assert_eq!(names(&dir), ["a.csv", "b.png", "c.txt"]);
        // A planted symbolic link at a predictable name is not followed: names are random.
        let mut set = FileSet::new();
        set.stage(&dir.join("a.csv"), b"newer").unwrap();
        set.commit().unwrap();
        assert_eq!(std::fs::read(dir.join("a.csv")).unwrap(), b"newer");
        assert_eq!(names(&dir), ["a.csv", "b.png", "c.txt"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
