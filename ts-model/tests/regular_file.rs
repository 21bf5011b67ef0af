//! Defect 1 of issue 12: model and design files are read only when they are regular files,
//! without blocking, with a size cap. A FIFO given as a model file used to block in open()
//! forever (waiting for a writer); every case here runs under a timeout so that a regression
//! fails instead of hanging the suite.
#![cfg(unix)]

use fmi2_testkit::mkfifo;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use ts_model::regular_file::{read_regular, read_regular_to_string, MAX_FILE_BYTES};

const LIMIT: Duration = Duration::from_secs(10);

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ts-model-regular-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `f` on another thread; fails (without waiting further) if it takes longer than LIMIT.
fn within_limit<T: Send + 'static>(
    what: &str,
    f: impl FnOnce() -> T + Send + 'static,
) -> (T, Duration) {
    let (tx, rx) = mpsc::channel();
    let t0 = Instant::now();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(LIMIT) {
        Ok(v) => (v, t0.elapsed()),
        Err(_) => panic!("{what}: still blocked after {LIMIT:?}"),
    }
}

fn refused(path: &Path, words: &[&str]) {
    let p = path.to_path_buf();
    let (r, took) = within_limit(&path.display().to_string(), move || {
        read_regular(&p, MAX_FILE_BYTES)
    });
    let e = r.expect_err("must be refused");
    let msg = e.to_string();
    for w in words {
        assert!(msg.contains(w), "{msg:?} lacks {w:?}");
    }
    assert!(!msg.contains('\n'), "{msg:?}");
    assert!(took < Duration::from_secs(2), "took {took:?}");
}

#[test]
fn fifo_is_refused_without_blocking() {
    let d = scratch("fifo");
    let fifo = d.join("model.toml");
    mkfifo(&fifo);
    refused(&fifo, &["FIFO", "not a regular file"]);
    // Also through load_model, as `tsfmu design FIFO` calls it.
    let f = fifo.clone();
    let (r, _) = within_limit("load_model(FIFO)", move || ts_model::file::load_model(&f));
    let e = r.expect_err("a FIFO is not a model file");
    assert_eq!(e.field, "file");
    assert!(e.to_string().contains("FIFO"), "{e}");
    // A symbolic link to a FIFO is a FIFO.
    let link = d.join("link.toml");
    std::os::unix::fs::symlink(&fifo, &link).unwrap();
    refused(&link, &["FIFO"]);
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn devices_directories_and_sockets_are_refused() {
    refused(Path::new("/dev/zero"), &["character device"]);
    refused(Path::new("/dev/null"), &["character device"]);
    let d = scratch("dir");
    refused(&d, &["directory"]);
    let sock = d.join("s.sock");
    let _l = std::os::unix::net::UnixListener::bind(&sock).unwrap();
    refused(&sock, &["socket"]);
    let e = read_regular(&d.join("missing.toml"), MAX_FILE_BYTES).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::NotFound);
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn size_cap() {
    let d = scratch("cap");
    let p = d.join("big.toml");
    std::fs::write(&p, vec![b'#'; 1001]).unwrap();
    let e = read_regular(&p, 1000).unwrap_err();
    assert!(e.to_string().contains("1001 bytes"), "{e}");
    assert!(e.to_string().contains("limit of 1000 bytes"), "{e}");
    assert_eq!(read_regular(&p, 1001).unwrap().len(), 1001);
    // A sparse file larger than the default cap is refused before anything is read.
    let sparse = d.join("sparse.toml");
    let f = std::fs::File::create(&sparse).unwrap();
    f.set_len(MAX_FILE_BYTES + 1).unwrap();
    let e = read_regular(&sparse, MAX_FILE_BYTES).unwrap_err();
    assert!(e.to_string().contains("more than the limit"), "{e}");
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn regular_files_and_links_to_them_are_read() {
    let d = scratch("ok");
    let p = d.join("m.toml");
    std::fs::write(&p, "name = \"x\"\n").unwrap();
    assert_eq!(
        read_regular_to_string(&p, MAX_FILE_BYTES).unwrap(),
        "name = \"x\"\n"
    );
    let link = d.join("l.toml");
    std::os::unix::fs::symlink(&p, &link).unwrap();
    assert_eq!(
        read_regular(&link, MAX_FILE_BYTES).unwrap(),
        b"name = \"x\"\n"
    );
    std::fs::write(&p, [0xff, 0xfe]).unwrap();
    let e = read_regular_to_string(&p, MAX_FILE_BYTES).unwrap_err();
    assert!(e.to_string().contains("not UTF-8"), "{e}");
    let _ = std::fs::remove_dir_all(d);
}
