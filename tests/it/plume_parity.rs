//! CPU twin vs WGSL kernels on the same seed, and determinism per backend,
//! for both plume models (the built-in presets use the field model, their
//! twins in `configs/*-filaments.toml` the filaments).
//!
//! Filament tolerances: the wind grid must agree within 1e-4 m/s (its kernel only
//! interpolates host-made noise and adds exactly reproducible RNG draws, so
//! differences are rounding, e.g. fused multiply-adds on the GPU). Filament
//! positions then differ by rounding too, and exp/log differ by an ulp or two
//! between libm and the GPU, so a cell's sum can land on the other side of a
//! .5 rounding boundary: u8 frames must agree within +-1 on >= 99.9% of cells
//! over 100 frames after the presets' spin-up (2.6 M cells, of which a
//! tenth of a percent is 2600), and never differ by more than a few units.
//!
//! The field kernels use only +, -, *, / and min/max on the software
//! adapters' IEEE arithmetic, so there the frames are held to >= 99.99%
//! exact cells, none off by more than 1. What a hardware adapter must meet
//! is chosen by its device type ([`FrameTolerance::of`], beside the tests):
//! the share of cells within +-1. No test is skipped on either.

use gpuevo::plume::{self, PlumeModel, Scenario};

use gpuevo::config::PlumeModelKind;

use crate::common::{gpu, parity_model, short_model_with, MODELS};

/// What the GPU's u8 frames must meet against the CPU twin's, by the
/// adapter's device type.
#[derive(Clone, Copy, Debug)]
struct FrameTolerance {
    /// Field model: least share of exactly equal cells (None: not asked).
    field_exact: Option<f64>,
    /// Least share of cells within +-1 (both models).
    field_within1: f64,
    filaments_within1: f64,
    /// Largest |difference| of one cell.
    field_max: i32,
    filaments_max: i32,
}

impl FrameTolerance {
    /// Software adapters (`DeviceType::Cpu`): the field model's frames at
    /// least 99.99% exact and never off by more than 1 (its kernels are the
    /// twin's expressions in the twin's order), the filaments' at least
    /// 99.9% within +-1 (exp/log differ from libm by an ulp or two), at most 8
    /// apart. Hardware adapters: fused multiply-adds and the GPU's own
    /// exp/log move values across a .5 rounding boundary more often, and a
    /// field's difference is carried to later frames (diffusion damps it,
    /// it does not grow): >= 99.9% of the field's cells and >= 99.8% of the
    /// filaments' within +-1, at most 4 (field) and 8 (filaments) apart.
    fn of(t: wgpu::DeviceType) -> FrameTolerance {
        match t {
            wgpu::DeviceType::Cpu => FrameTolerance {
                field_exact: Some(0.9999),
                field_within1: 1.0,
                filaments_within1: 0.999,
                field_max: 1,
                filaments_max: 8,
            },
            wgpu::DeviceType::DiscreteGpu
            | wgpu::DeviceType::IntegratedGpu
            | wgpu::DeviceType::VirtualGpu
            | wgpu::DeviceType::Other => FrameTolerance {
                field_exact: None,
                field_within1: 0.999,
                filaments_within1: 0.998,
                field_max: 4,
                filaments_max: 8,
            },
        }
    }
}

/// (share of exactly equal cells, share within +-1, largest |difference|).
fn frame_agreement(a: &[u8], b: &[u8]) -> (f64, f64, i32) {
    assert_eq!(a.len(), b.len());
    let (mut exact, mut within1, mut max_diff) = (0usize, 0usize, 0i32);
    for (x, y) in a.iter().zip(b) {
        let d = (*x as i32 - *y as i32).abs();
        exact += (d == 0) as usize;
        within1 += (d <= 1) as usize;
        max_diff = max_diff.max(d);
    }
    let n = a.len() as f64;
    (exact as f64 / n, within1 as f64 / n, max_diff)
}

/// The field model's frames on the GPU against the CPU twin's, as the
/// adapter's tolerance asks.
fn assert_field_frames(what: &str, tol: FrameTolerance, cpu: &[u8], gpu: &[u8]) {
    let (exact, within1, max_diff) = frame_agreement(cpu, gpu);
    eprintln!("field {what}: {exact:.6} exact, {within1:.6} within +-1, max |diff| {max_diff}");
    if let Some(e) = tol.field_exact {
        assert!(exact >= e, "{what}: only {exact} exact");
    }
    assert!(
        within1 >= tol.field_within1,
        "{what}: only {within1} within +-1"
    );
    assert!(
        max_diff <= tol.field_max,
        "{what}: max u8 difference {max_diff}"
    );
}

fn run_gpu(model: &PlumeModel) -> (Scenario, FrameTolerance) {
    let ctx = gpu();
    let g = plume::gpu::generate(&ctx, model, |_| {}).expect("GPU plume generation");
    // the plume passes' device time is reported exactly when the device
    // has timestamp queries
    assert_eq!(g.kernel_seconds.is_some(), ctx.timestamps);
    assert!(g.kernel_seconds.is_none_or(|k| k > 0.0));
    (
        g.download(&ctx).expect("download"),
        FrameTolerance::of(ctx.info.device_type),
    )
}

fn compare(preset: &str, seed: u64, frames: u32) {
    // the presets' spin-up (the filaments' steps cost little on the GPU
    // until frames are rastered): every recorded frame is a grown plume
    let model = short_model_with(preset, PlumeModelKind::Filaments, seed, frames);
    let cpu = plume::cpu::generate(&model, |_| {});
    let (gpu, tol) = run_gpu(&model);
    let (exact, frac1, max_diff) = frame_agreement(&cpu.conc, &gpu.conc);
    let n = cpu.conc.len() as f64;
    let mut wind_max = 0f32;
    for (a, b) in cpu.wind.iter().zip(&gpu.wind) {
        wind_max = wind_max.max((a[0] - b[0]).abs()).max((a[1] - b[1]).abs());
    }
    eprintln!(
        "{preset} seed {seed}, {frames} frames: {exact:.5} exact, {frac1:.6} within +-1, max |diff| {max_diff}, wind max |diff| {wind_max:.2e}"
    );
    assert!(
        frac1 >= tol.filaments_within1,
        "{preset}: only {frac1} of cells within +-1"
    );
    assert!(
        max_diff <= tol.filaments_max,
        "{preset}: max u8 difference {max_diff}"
    );
    assert!(wind_max <= 1e-4, "{preset}: wind differs by {wind_max}");
    // The plume is not empty: parity of two blank fields would prove nothing.
    let nonzero = cpu.conc.iter().filter(|&&c| c > 0).count() as f64 / n;
    assert!(nonzero > 0.01, "{preset}: plume nearly empty ({nonzero})");
}

#[test]
fn filaments_gpu_matches_cpu_low() {
    compare("low", 101, 100);
}

#[test]
fn filaments_gpu_matches_cpu_high() {
    compare("high", 201, 100);
}

/// The field kernels of the built-in presets (upwind low, MC high) give the
/// CPU twin's frames: on the software adapter >= 99.99% of the u8 cells
/// equal, none off by more than 1 (see `field_gpu_matches_cpu`); on
/// hardware as [`FrameTolerance`] says.
#[test]
fn field_presets_gpu_matches_cpu() {
    for (preset, seed) in [("low", 101u64), ("high", 201)] {
        let model = parity_model(preset, PlumeModelKind::Field, seed, 30.0, 120);
        let cpu = plume::cpu::generate(&model, |_| {});
        let (gpu, tol) = run_gpu(&model);
        let n = cpu.conc.len() as f64;
        let nonzero = cpu
            .conc
            .iter()
            .filter(|&&c| c >= 20 || (preset == "low" && c > 0))
            .count() as f64
            / n;
        eprintln!("field {preset}: {nonzero:.4} sensed");
        assert!(nonzero > 0.005, "{preset}: plume nearly empty ({nonzero})");
        assert_field_frames(preset, tol, &cpu.conc, &gpu.conc);
    }
}

#[test]
fn cpu_is_deterministic() {
    for model in MODELS {
        let m = short_model_with("high", model, 7, 120);
        let a = plume::cpu::generate(&m, |_| {}).to_bytes();
        let b = plume::cpu::generate(&m, |_| {}).to_bytes();
        assert!(a == b, "{model}: two CPU runs with the same seed differ");
        let other = plume::cpu::generate(&short_model_with("high", model, 8, 120), |_| {});
        assert_ne!(
            other.conc,
            plume::cpu::generate(&m, |_| {}).conc,
            "{model}: different seeds gave the same plume"
        );
    }
}

#[test]
fn gpu_is_deterministic() {
    for model in MODELS {
        let m = parity_model("low", model, 9, 20.0, 40);
        let a = run_gpu(&m).0.to_bytes();
        let b = run_gpu(&m).0.to_bytes();
        assert!(a == b, "{model}: two GPU runs with the same seed differ");
    }
}

/// The tile-culling raster (`Raster::TileCull`) writes exactly the frames of
/// the plain raster on the same device, for both presets (the cull only
/// skips filaments that cannot reach any cell of a tile, and the survivors
/// are summed in slot order).
#[test]
fn tile_cull_raster_equals_plain_raster() {
    use gpuevo::plume::gpu::{generate_with, Raster};
    let ctx = gpu();
    for (preset, seed) in [("low", 5u64), ("high", 6)] {
        let model = short_model_with(preset, PlumeModelKind::Filaments, seed, 40);
        let all = generate_with(&ctx, &model, Raster::All, |_| {})
            .unwrap()
            .download(&ctx)
            .unwrap();
        let cull = generate_with(&ctx, &model, Raster::TileCull, |_| {})
            .unwrap()
            .download(&ctx)
            .unwrap();
        assert!(
            all.conc.iter().filter(|&&c| c > 0).count() > 100,
            "{preset}: no plume"
        );
        assert_eq!(all.conc.len(), cull.conc.len());
        let diff = all
            .conc
            .iter()
            .zip(&cull.conc)
            .filter(|(a, b)| a != b)
            .count();
        assert_eq!(diff, 0, "{preset}: {diff} cells differ");
        assert_eq!(all.wind, cull.wind);
    }
}

/// A field-model scenario (`plume::field`) of `frames` frames after a short
/// spin-up, with the low preset's wind and scheme `adv`, on a 40 m area with
/// a 10 m border (a quarter of the presets' cells: the kernels are the
/// same, a software adapter runs them in a quarter of the time).
fn field_model(adv: gpuevo::config::FieldAdvection, seed: u64, frames: u32) -> PlumeModel {
    use gpuevo::config::{FieldBoundary, FieldParams, PlumeModelKind, Preset, PresetKind};
    let mut p = Preset::builtin(PresetKind::Low).unwrap().plume;
    p.model = PlumeModelKind::Field;
    p.field = Some(FieldParams {
        diffusivity_along: 0.02,
        diffusivity_cross: 0.3,
        decay_per_s: 0.01,
        release_mass: 4000.0,
        release_sigma: 0.3,
        substeps: 7,
        speed_cap: 3.0,
        boundary: FieldBoundary::Outflow,
        advection: adv,
    });
    p.frames = frames;
    p.spinup_s = 20.0;
    p.area = 40.0;
    p.border = 10.0;
    p.source = [8.0, 20.0];
    PlumeModel::from_params("low", &p, seed)
}

/// The field kernels on the GPU give the CPU twin's frames: the kernels use
/// only +, -, *, / and min/max/abs/select in the twin's order (no exp or
/// log), so on the software adapter the u8 frames agree on >= 99.99% of the
/// cells and never by more than 1 (the one source of difference is the wind
/// grid's rounding, see above), for both advection schemes (on hardware as
/// [`FrameTolerance`] says); the GPU is deterministic too.
#[test]
fn field_gpu_matches_cpu() {
    use gpuevo::config::FieldAdvection;
    for adv in [FieldAdvection::Upwind, FieldAdvection::Mc] {
        let model = field_model(adv, 21, 60);
        let cpu = plume::cpu::generate(&model, |_| {});
        let (gpu, tol) = run_gpu(&model);
        let n = cpu.conc.len() as f64;
        let nonzero = cpu.conc.iter().filter(|&&c| c > 0).count() as f64 / n;
        eprintln!("field {adv:?}: {nonzero:.3} non-zero");
        assert!(nonzero > 0.05, "{adv:?}: plume nearly empty ({nonzero})");
        assert_field_frames(&format!("{adv:?}"), tol, &cpu.conc, &gpu.conc);
        assert_eq!(cpu.wind.len(), gpu.wind.len());
    }
    let m = field_model(FieldAdvection::Mc, 22, 20);
    assert!(
        run_gpu(&m).0.to_bytes() == run_gpu(&m).0.to_bytes(),
        "two GPU runs differ"
    );
}
