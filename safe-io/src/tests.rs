use super::*;
use std::os::unix::fs::symlink;

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn write_replaces_a_regular_file_and_leaves_no_temporary() {
    let d = tmp();
    let p = d.path().join("a.txt");
    write(&p, b"one").unwrap();
    write(&p, b"two").unwrap();
    assert_eq!(fs::read(&p).unwrap(), b"two");
    assert_eq!(fs::read_dir(d.path()).unwrap().count(), 1);
}

#[test]
fn write_refuses_a_link_and_leaves_its_target() {
    let d = tmp();
    let target = d.path().join("victim");
    fs::write(&target, b"precious").unwrap();
    let p = d.path().join("out.json");
    symlink(&target, &p).unwrap();
    let e = write(&p, b"x").unwrap_err();
    assert!(matches!(e, Error::Link { .. }), "{e}");
    assert_eq!(fs::read(&target).unwrap(), b"precious");
    // A dangling link too.
    let q = d.path().join("dangling");
    symlink(d.path().join("nowhere"), &q).unwrap();
    assert!(matches!(write(&q, b"x"), Err(Error::Link { .. })));
    assert!(!d.path().join("nowhere").exists());
}

#[test]
fn write_refuses_a_folder_and_a_fifo() {
    let d = tmp();
    let sub = d.path().join("sub");
    fs::create_dir(&sub).unwrap();
    assert!(matches!(write(&sub, b"x"), Err(Error::NotRegular { .. })));
    let fifo = d.path().join("fifo");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    assert!(matches!(write(&fifo, b"x"), Err(Error::NotRegular { .. })));
    assert!(matches!(open_append(&fifo), Err(Error::NotRegular { .. })));
}

#[test]
fn ensure_dir_refuses_a_linked_folder_and_creates_missing_ones() {
    let d = tmp();
    let real = d.path().join("real");
    fs::create_dir(&real).unwrap();
    let link = d.path().join("link");
    symlink(&real, &link).unwrap();
    assert!(matches!(ensure_dir(&link), Err(Error::BadDir { .. })));
    assert!(matches!(
        ensure_dir(&link.join("new")),
        Err(Error::BadDir { .. })
    ));
    assert!(matches!(
        write(&link.join("f"), b"x"),
        Err(Error::BadDir { .. })
    ));
    assert_eq!(fs::read_dir(&real).unwrap().count(), 0);
    ensure_dir(&d.path().join("x/y/z")).unwrap();
    assert!(d.path().join("x/y/z").is_dir());
}

#[test]
fn open_append_refuses_a_link() {
    let d = tmp();
    let target = d.path().join("victim");
    fs::write(&target, b"precious").unwrap();
    let p = d.path().join("runs.csv");
    symlink(&target, &p).unwrap();
    assert!(matches!(open_append(&p), Err(Error::Link { .. })));
    assert!(matches!(open_rw(&p), Err(Error::Link { .. })));
    assert_eq!(fs::read(&target).unwrap(), b"precious");
}

#[test]
fn read_refuses_devices_fifos_and_large_files_at_once() {
    let t0 = std::time::Instant::now();
    assert!(matches!(
        read(Path::new("/dev/zero"), 1 << 20),
        Err(Error::NotRegular { .. })
    ));
    let d = tmp();
    let fifo = d.path().join("fifo");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    assert!(matches!(read(&fifo, 10), Err(Error::NotRegular { .. })));
    let big = d.path().join("big");
    fs::write(&big, vec![b'a'; 101]).unwrap();
    assert!(matches!(
        read(&big, 100),
        Err(Error::TooLarge { size: 101, .. })
    ));
    assert_eq!(read(&big, 101).unwrap().len(), 101);
    // Not a wall-clock benchmark: a FIFO read would block for ever, so finishing at all is
    // the check; the bound only turns a hang into a failure.
    assert!(t0.elapsed().as_secs() < 60);
}

#[test]
fn write_via_path_renames_what_the_renderer_wrote() {
    let d = tmp();
    let p = d.path().join("fig.svg");
    let r: Result<(), std::io::Error> = write_via_path(&p, |t| fs::write(t, b"<svg/>")).unwrap();
    r.unwrap();
    assert_eq!(fs::read(&p).unwrap(), b"<svg/>");
    assert_eq!(fs::read_dir(d.path()).unwrap().count(), 1);
    let q = d.path().join("link.svg");
    symlink(&p, &q).unwrap();
    assert!(write_via_path(&q, |t| fs::write(t, b"x")).is_err());
}

/// Issue 31, item 9: a regular file given as a folder was called "not a regular file, not a
/// folder".
#[test]
fn ensure_dir_of_a_regular_file_says_it_is_a_regular_file() {
    let d = tmp();
    let f = d.path().join("file");
    std::fs::write(&f, "x").unwrap();
    let e = ensure_dir(&f).unwrap_err().to_string();
    assert!(e.ends_with("is a regular file, not a folder"), "{e}");
}
