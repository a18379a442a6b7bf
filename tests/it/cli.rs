//! The binary: main commands work, bad input gives a clear message and exit
//! code 2 without a panic.

use std::process::{Command, Output};

fn gpuevo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gpuevo"))
        .args(args)
        .env("GPUEVO_BACKEND", "cpu")
        .output()
        .unwrap()
}

fn assert_user_error(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "expected exit 2, stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    assert!(
        err.to_lowercase().contains(&needle.to_lowercase()),
        "message lacks '{needle}': {err}"
    );
}

#[test]
fn generate_stats_render_roundtrip() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.scn");
    let fs = f.to_str().unwrap();
    let out = gpuevo(&[
        "plume", "generate", "--preset", "high", "--seed", "5", "--frames", "30", "--out", fs,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = gpuevo(&["plume", "stats", fs, "--threshold", "20", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["frames"], 30);
    assert_eq!(v["nx"], 160);
    assert_eq!(v["cell_m"], 0.5);
    assert_eq!(v["threshold"], 20);
    let sf = v["sensed_fraction"].as_f64().unwrap();
    assert!(sf > 0.0 && sf < 0.2, "{sf}");
    assert!(v["mean_wind"][0].as_f64().unwrap() > 0.3);
    let png = dir.path().join("f.png");
    let out = gpuevo(&[
        "plume",
        "render",
        fs,
        "--out",
        png.to_str().unwrap(),
        "--frame",
        "29",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(&std::fs::read(&png).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
    let gif = dir.path().join("a.gif");
    let out = gpuevo(&[
        "plume",
        "render",
        fs,
        "--out",
        gif.to_str().unwrap(),
        "--gif",
        "--every",
        "5",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(&std::fs::read(&gif).unwrap()[..6], b"GIF89a");
}

#[test]
fn bad_input_exits_2_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.scn");
    let fs = f.to_str().unwrap();
    assert_user_error(
        &gpuevo(&["plume", "generate", "--preset", "medium", "--out", fs]),
        "unknown preset 'medium'",
    );
    assert_user_error(
        &gpuevo(&["plume", "generate", "--seed", "-3", "--out", fs]),
        "-3",
    );
    assert_user_error(
        &gpuevo(&["plume", "generate", "--seed", "abc", "--out", fs]),
        "invalid value",
    );
    assert_user_error(
        &gpuevo(&[
            "plume",
            "generate",
            "--out",
            "/nonexistent-gpuevo-dir/x.scn",
            "--frames",
            "5",
        ]),
        "does not exist",
    );
    let out = gpuevo(&["plume", "generate", "--frames", "10", "--out", fs]);
    assert!(out.status.success());
    assert_user_error(
        &gpuevo(&[
            "plume",
            "render",
            fs,
            "--out",
            "/tmp/x.png",
            "--frame",
            "10",
        ]),
        "out of range",
    );
    assert_user_error(
        &gpuevo(&["plume", "stats", "/nonexistent-gpuevo.scn"]),
        "no such file",
    );
    let junk = dir.path().join("junk.scn");
    std::fs::write(&junk, b"definitely not a scenario").unwrap();
    assert_user_error(
        &gpuevo(&["plume", "stats", junk.to_str().unwrap()]),
        "not a gpuevo scenario",
    );
    let bad_cfg = dir.path().join("bad.toml");
    std::fs::write(&bad_cfg, "name = 3").unwrap();
    assert_user_error(
        &gpuevo(&[
            "plume",
            "generate",
            "--config",
            bad_cfg.to_str().unwrap(),
            "--out",
            fs,
        ]),
        "invalid configuration",
    );
    assert_user_error(
        &gpuevo(&["plume", "generate", "--backend", "tpu", "--out", fs]),
        "invalid value",
    );
}
