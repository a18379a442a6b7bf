//! Records the git commit the binary is built from (`GPUEVO_COMMIT`), for
//! the provenance of every results file; "unknown" outside a git checkout.

use std::process::Command;

fn main() {
    let commit = Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=GPUEVO_COMMIT={commit}");
    println!("cargo:rerun-if-changed=build.rs");
    // rebuild the stamp when HEAD moves (a commit, a checkout)
    // (only files that exist: cargo reruns the script on every build for a
    // missing one, and the crate is then compiled again each time, e.g.
    // in a checkout without .git/packed-refs, or by the Python extension's
    // build after `cargo build`)
    let watch = |path: String| {
        if std::path::Path::new(&path).exists() {
            println!("cargo:rerun-if-changed={path}");
        }
    };
    watch(".git/HEAD".into());
    if let Ok(head) = std::fs::read_to_string(".git/HEAD") {
        if let Some(r) = head.trim().strip_prefix("ref: ") {
            watch(format!(".git/{r}"));
        }
    }
    watch(".git/packed-refs".into());
}
