//! Shared test helpers.

use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use gpuevo::config::{PlumeModelKind, Preset};
use gpuevo::gpu::GpuContext;
use gpuevo::plume::PlumeModel;

/// The GPU context for tests, leased to one test at a time: software
/// adapters allowed. The adapter is looked for once; where wgpu finds none
/// every GPU test fails (never skips) with one message naming what to
/// install (`gpu::INSTALL_SOFTWARE_ADAPTER`). Tests run in parallel threads,
/// but GL's adapter context is one lock that wgpu gives up on after a few
/// seconds; on a loaded machine a long llvmpipe dispatch in one test would
/// make another test's call panic, so GPU tests take turns (CPU tests still
/// run beside them).
#[track_caller]
pub fn gpu() -> GpuLease {
    static CTX: OnceLock<Result<Arc<GpuContext>, String>> = OnceLock::new();
    static TURN: Mutex<()> = Mutex::new(());
    let guard = TURN.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    let ctx = CTX.get_or_init(|| {
        let ctx = GpuContext::new(true).map_err(|e| e.to_string())?;
        eprintln!("GPU tests run on {}", ctx.describe());
        Ok(Arc::new(ctx))
    });
    match ctx {
        Ok(ctx) => GpuLease {
            ctx: ctx.clone(),
            _turn: guard,
        },
        Err(e) => panic!("this GPU test needs a wgpu adapter (a software one is enough): {e}"),
    }
}

/// The shared GPU context while a test holds its turn.
pub struct GpuLease {
    ctx: Arc<GpuContext>,
    _turn: MutexGuard<'static, ()>,
}

impl std::ops::Deref for GpuLease {
    type Target = Arc<GpuContext>;
    fn deref(&self) -> &Arc<GpuContext> {
        &self.ctx
    }
}

/// A preset's model shortened to `frames` frames.
pub fn short_model(preset: &str, seed: u64, frames: u32) -> PlumeModel {
    let mut p =
        Preset::builtin(gpuevo::config::PresetKind::from_name(preset).expect("a built-in preset"))
            .unwrap();
    p.plume.frames = frames;
    PlumeModel::new(&p, seed)
}

/// The built-in preset `preset` with plume model `model` (the default, or
/// its twin in `configs/<preset>-filaments.toml`).
pub fn preset_with(preset: &str, model: PlumeModelKind) -> Preset {
    let kind = gpuevo::config::PresetKind::from_name(preset).expect("a built-in preset");
    Preset::builtin_with_model(kind, model).unwrap()
}

/// [`short_model`] with plume model `model`.
pub fn short_model_with(preset: &str, model: PlumeModelKind, seed: u64, frames: u32) -> PlumeModel {
    let mut p = preset_with(preset, model);
    p.plume.frames = frames;
    PlumeModel::new(&p, seed)
}

/// A parity case: [`short_model_with`] after a spin-up of `spinup_s`
/// instead of the preset's 150 s. The GPU runs the spin-up too, and on a
/// software adapter every step of the field model costs tens of
/// milliseconds (the filaments' steps cost little until frames are
/// rastered), so its parity tests spin up only until the plume has crossed
/// most of the recorded area (the wind is ~1 m/s): the kernels, the
/// presets' parameters and the tolerances are the same, the tests do less
/// of the same work.
pub fn parity_model(
    preset: &str,
    model: PlumeModelKind,
    seed: u64,
    spinup_s: f32,
    frames: u32,
) -> PlumeModel {
    let mut p = preset_with(preset, model);
    p.plume.frames = frames;
    p.plume.spinup_s = spinup_s;
    PlumeModel::new(&p, seed)
}

/// Both plume models.
pub const MODELS: [PlumeModelKind; 2] = [PlumeModelKind::Field, PlumeModelKind::Filaments];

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

/// A hand-written moth parameter file (no checksum, as a user would write it).
pub fn write_moth_file(path: &std::path::Path, preset: &str) {
    std::fs::write(
        path,
        serde_json::json!({"format": "gpuevo-moth", "version": 1, "preset": preset,
            "params": {"t_m": 1.0, "v": 0.5, "c_m": 10.0, "turn_deg_s": 20.0},
            "train_d_t_mean": 0.0, "generations": 0, "seed": 0})
        .to_string(),
    )
    .unwrap();
}
