//! Shared test helpers.

use std::sync::{Arc, OnceLock};

use gpuevo::config::Preset;
use gpuevo::gpu::GpuContext;
use gpuevo::plume::PlumeModel;

/// The GPU context for tests: software adapters allowed. When wgpu finds
/// none at all this panics, so every GPU test fails loudly.
pub fn gpu() -> Arc<GpuContext> {
    static CTX: OnceLock<Arc<GpuContext>> = OnceLock::new();
    CTX.get_or_init(|| {
        let ctx = GpuContext::new(true).unwrap_or_else(|e| {
            panic!(
                "GPU tests need a wgpu adapter; a software one is enough (Mesa llvmpipe via GL, or \
                 lavapipe: apt-get install -y mesa-vulkan-drivers libvulkan1). {e}"
            )
        });
        eprintln!("GPU tests run on {}", ctx.describe());
        Arc::new(ctx)
    })
    .clone()
}

/// A preset's model shortened to `frames` frames.
pub fn short_model(preset: &str, seed: u64, frames: u32) -> PlumeModel {
    let mut p = Preset::builtin(gpuevo::config::PresetKind::from_name(preset).expect("a built-in preset")).unwrap();
    p.plume.frames = frames;
    PlumeModel::new(&p, seed)
}

/// Runs the binary on the CPU backend.
pub fn gpuevo(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_gpuevo"))
        .args(args)
        .env("GPUEVO_BACKEND", "cpu")
        .output()
        .unwrap()
}

/// Asserts a user error: exit code 2, no panic, a message containing `needle`.
pub fn assert_user_error(out: &std::process::Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "expected exit 2, stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    assert!(
        err.to_lowercase().contains(&needle.to_lowercase()),
        "message lacks '{needle}': {err}"
    );
}
