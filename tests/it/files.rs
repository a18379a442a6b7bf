//! Scenario files: round trip, atomic write, and every kind of damage is
//! reported with its own message.

use gpuevo::plume::{self, Scenario};
use gpuevo::Error;

use crate::common::short_model;

fn small() -> Scenario {
    plume::cpu::generate(&short_model("low", 3, 20), |_| {})
}

fn load_err(bytes: &[u8]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("x.scn");
    std::fs::write(&p, bytes).unwrap();
    match Scenario::load(&p) {
        Err(e @ Error::Format { .. }) => e.to_string(),
        Err(e) => panic!("wrong error kind: {e}"),
        Ok(_) => panic!("damaged file loaded"),
    }
}

#[test]
fn roundtrip_and_atomic_write() {
    let s = small();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("a.scn");
    s.save(&p).unwrap();
    let back = Scenario::load(&p).unwrap();
    assert_eq!(back, s);
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "temporary files left behind: {names:?}");
    assert_eq!(back.info.frames, 20);
    assert_eq!(back.info.nx, 160);
}

#[test]
fn corrupt_truncated_and_foreign_files_are_rejected() {
    let bytes = small().to_bytes();
    let mut flipped = bytes.clone();
    let mid = bytes.len() / 2;
    flipped[mid] ^= 0x40;
    assert!(load_err(&flipped).contains("checksum mismatch"));
    assert!(load_err(&bytes[..bytes.len() - 100]).contains("truncated"));
    assert!(load_err(&bytes[..30]).contains("truncated"));
    assert!(
        load_err(b"hello, this is not a scenario file at all").contains("not a gpuevo scenario")
    );
    let mut v2 = bytes.clone();
    v2[16] = 99;
    assert!(load_err(&v2).contains("version 99"));
}

#[test]
fn missing_folder_is_an_io_error() {
    let s = small();
    let e = s
        .save(std::path::Path::new("/nonexistent-dir-gpuevo/x.scn"))
        .unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e}");
}
