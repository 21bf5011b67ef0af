//! Folders for tests: temporary folders, file URIs, special files, snapshots of a folder, and
//! fmi2Instantiate of a resources folder under a time limit.

use crate::api::Api;
use crate::inst::Inst;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// A fresh temporary folder for this test process and `tag`.
pub fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tsfmu-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// file:// URI of an absolute path (no characters that need escaping in the test paths).
pub fn file_uri(p: &Path) -> String {
    format!("file://{}", p.display())
}

/// How long one fmi2Instantiate may take before the test fails instead of hanging the suite.
pub const INSTANTIATE_LIMIT: Duration = Duration::from_secs(20);

/// A FIFO at `p` (mkfifo(1)).
pub fn mkfifo(p: &Path) {
    let st = Command::new("mkfifo").arg(p).status().unwrap();
    assert!(st.success(), "mkfifo {}", p.display());
}

/// fmi2Instantiate of `api` on the resources folder `dir`, in another thread: the messages when
/// it returned NULL, and how long it took; panics when it blocks for [`INSTANTIATE_LIMIT`].
pub fn instantiate_on(api: &Api, guid: &str, dir: &Path) -> (Result<(), Vec<String>>, Duration) {
    let (tx, rx) = mpsc::channel();
    let (api, guid, uri) = (*api, guid.to_string(), file_uri(dir));
    let t0 = Instant::now();
    std::thread::spawn(move || {
        let _ = tx.send(Inst::try_new(&api, &guid, Some(&uri)).map(drop));
    });
    match rx.recv_timeout(INSTANTIATE_LIMIT) {
        Ok(r) => (r, t0.elapsed()),
        Err(_) => panic!(
            "fmi2Instantiate on {} blocked for {INSTANTIATE_LIMIT:?}",
            dir.display()
        ),
    }
}

/// The resources folder `dir` instantiates; with its file `name` replaced by what `make` puts
/// there, fmi2Instantiate returns NULL within 5 s and logs a message naming `name` and `words`.
/// Removes `dir`.
pub fn assert_resource_refused(
    api: &Api,
    guid: &str,
    dir: &Path,
    name: &str,
    make: impl Fn(&Path),
    words: &[&str],
) {
    assert!(instantiate_on(api, guid, dir).0.is_ok());
    let p = dir.join(name);
    std::fs::remove_file(&p).unwrap();
    make(&p);
    let (r, took) = instantiate_on(api, guid, dir);
    let msgs = r.expect_err("fmi2Instantiate must return NULL");
    assert!(
        msgs.iter()
            .any(|m| m.contains(name) && words.iter().all(|w| m.contains(w))),
        "{msgs:?} lacks {name} and {words:?}"
    );
    assert!(took < Duration::from_secs(5), "took {took:?}");
    let _ = std::fs::remove_dir_all(dir);
}

/// Every entry under `dir` (not following links): a file's bytes, `<dir>` for a folder,
/// `<special>` for anything else; for "this run left the folder as it was" checks.
pub fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let p = e.path();
            let t = e.file_type().unwrap();
            if t.is_dir() {
                out.insert(p.clone(), b"<dir>".to_vec());
                todo.push(p);
            } else if t.is_file() {
                out.insert(p.clone(), std::fs::read(&p).unwrap());
            } else {
                out.insert(p.clone(), b"<special>".to_vec());
            }
        }
    }
    out
}

/// `dir` holds what `before` (its [`snapshot`]) held, and nothing more; `what` names the run.
pub fn assert_unchanged(dir: &Path, before: &BTreeMap<PathBuf, Vec<u8>>, what: &str) {
    let after = snapshot(dir);
    let added: Vec<_> = after.keys().filter(|k| !before.contains_key(*k)).collect();
    assert!(added.is_empty(), "{what} left {added:?}");
    for (p, b) in before {
        assert!(
            after.get(p) == Some(b),
            "{what} changed or removed {}",
            p.display()
        );
    }
}

/// The one non-blank line of a tool's `stderr`: it starts with `prefix` and names every `want`.
pub fn one_line(stderr: &str, prefix: &str, want: &[&str], what: &str) -> String {
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{what}: want one line, got:\n{stderr}");
    let line = lines[0];
    assert!(line.starts_with(prefix), "{what}: {line}");
    for w in want {
        assert!(line.contains(w), "{what}: {line:?} does not mention {w:?}");
    }
    line.to_string()
}

/// The `tsfmu: warning: ` lines of a tool run that must have succeeded (else its stderr is the
/// panic message).
pub fn warning_lines(out: &std::process::Output) -> Vec<String> {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    err.lines()
        .filter(|l| l.starts_with("tsfmu: warning: "))
        .map(str::to_string)
        .collect()
}

/// Writes `text` with its first `from` replaced by `to` as `dir/name`; `text` must contain
/// `from` (else the file would not be the edited one).
pub fn write_edited(dir: &Path, name: &str, text: &str, (from, to): (&str, &str)) {
    assert!(
        text.contains(from),
        "{from:?} is not in the text for {name}"
    );
    std::fs::write(dir.join(name), text.replacen(from, to, 1)).unwrap();
}

/// fmi2Instantiate of `guid` on the resources folder `dir` returns NULL and logs a message that
/// names every one of `words`.
pub fn assert_instantiate_refused(api: &Api, guid: &str, dir: &Path, words: &[&str]) {
    let msgs = Inst::try_new(api, guid, Some(&file_uri(dir)))
        .err()
        .expect("fmi2Instantiate must return NULL");
    assert!(
        msgs.iter().any(|m| words.iter().all(|w| m.contains(w))),
        "{msgs:?} lacks {words:?}"
    );
}
