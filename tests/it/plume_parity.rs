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
//! over >= 200 frames, and never differ by more than a few units.

use gpuevo::plume::{self, PlumeModel, Scenario};

use gpuevo::config::PlumeModelKind;

use crate::common::{gpu, short_model_with, MODELS};

fn run_gpu(model: &PlumeModel) -> Scenario {
    let ctx = gpu();
    let g = plume::gpu::generate(&ctx, model, |_| {}).expect("GPU plume generation");
    // the plume passes' device time is reported exactly when the device
    // has timestamp queries
    assert_eq!(g.kernel_seconds.is_some(), ctx.timestamps);
    assert!(g.kernel_seconds.is_none_or(|k| k > 0.0));
    g.download(&ctx).expect("download")
}

fn compare(preset: &str, seed: u64, frames: u32) {
    let model = short_model_with(preset, PlumeModelKind::Filaments, seed, frames);
    let cpu = plume::cpu::generate(&model, |_| {});
    let gpu = run_gpu(&model);
    assert_eq!(cpu.conc.len(), gpu.conc.len());
    let mut within1 = 0usize;
    let mut exact = 0usize;
    let mut max_diff = 0i32;
    for (a, b) in cpu.conc.iter().zip(&gpu.conc) {
        let d = (*a as i32 - *b as i32).abs();
        within1 += (d <= 1) as usize;
        exact += (d == 0) as usize;
        max_diff = max_diff.max(d);
    }
    let n = cpu.conc.len() as f64;
    let frac1 = within1 as f64 / n;
    let mut wind_max = 0f32;
    for (a, b) in cpu.wind.iter().zip(&gpu.wind) {
        wind_max = wind_max.max((a[0] - b[0]).abs()).max((a[1] - b[1]).abs());
    }
    eprintln!(
        "{preset} seed {seed}, {frames} frames: {:.5} exact, {frac1:.6} within +-1, max |diff| {max_diff}, wind max |diff| {wind_max:.2e}",
        exact as f64 / n
    );
    assert!(frac1 >= 0.999, "{preset}: only {frac1} of cells within +-1");
    assert!(max_diff <= 8, "{preset}: max u8 difference {max_diff}");
    assert!(wind_max <= 1e-4, "{preset}: wind differs by {wind_max}");
    // The plume is not empty: parity of two blank fields would prove nothing.
    let nonzero = cpu.conc.iter().filter(|&&c| c > 0).count() as f64 / n;
    assert!(nonzero > 0.01, "{preset}: plume nearly empty ({nonzero})");
}

#[test]
fn filaments_gpu_matches_cpu_low() {
    compare("low", 101, 240);
}

#[test]
fn filaments_gpu_matches_cpu_high() {
    compare("high", 201, 240);
}

/// The field kernels of the built-in presets (upwind low, MC high) give the
/// CPU twin's frames on the software adapter: >= 99.99% of the u8 cells
/// equal, none off by more than 1 (see `field_gpu_matches_cpu`).
#[test]
fn field_presets_gpu_matches_cpu() {
    for (preset, seed) in [("low", 101u64), ("high", 201)] {
        let model = short_model_with(preset, PlumeModelKind::Field, seed, 120);
        let cpu = plume::cpu::generate(&model, |_| {});
        let gpu = run_gpu(&model);
        let n = cpu.conc.len() as f64;
        let (mut exact, mut max_diff) = (0usize, 0i32);
        for (a, b) in cpu.conc.iter().zip(&gpu.conc) {
            let d = (*a as i32 - *b as i32).abs();
            exact += (d == 0) as usize;
            max_diff = max_diff.max(d);
        }
        let nonzero = cpu
            .conc
            .iter()
            .filter(|&&c| c >= 20 || (preset == "low" && c > 0))
            .count() as f64
            / n;
        eprintln!(
            "field {preset}: {:.6} exact, max |diff| {max_diff}, {nonzero:.4} sensed",
            exact as f64 / n
        );
        assert!(nonzero > 0.005, "{preset}: plume nearly empty ({nonzero})");
        assert!(
            exact as f64 / n >= 0.9999,
            "{preset}: only {} exact",
            exact as f64 / n
        );
        assert!(max_diff <= 1, "{preset}: max u8 difference {max_diff}");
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
        let m = short_model_with("low", model, 9, 60);
        let a = run_gpu(&m).to_bytes();
        let b = run_gpu(&m).to_bytes();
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
/// spin-up, with the low preset's wind and scheme `adv`.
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
    p.spinup_s = 40.0;
    PlumeModel::from_params("low", &p, seed)
}

/// The field kernels on the GPU give the CPU twin's frames: the kernels use
/// only +, -, *, / and min/max/abs/select in the twin's order (no exp or
/// log), so on the software adapter the u8 frames agree on >= 99.99% of the
/// cells and never by more than 1 (the one source of difference is the wind
/// grid's rounding, see above), for both advection schemes; the GPU is
/// deterministic too.
#[test]
fn field_gpu_matches_cpu() {
    use gpuevo::config::FieldAdvection;
    for adv in [FieldAdvection::Upwind, FieldAdvection::Mc] {
        let model = field_model(adv, 21, 80);
        let cpu = plume::cpu::generate(&model, |_| {});
        let gpu = run_gpu(&model);
        assert_eq!(cpu.conc.len(), gpu.conc.len());
        let n = cpu.conc.len() as f64;
        let (mut exact, mut max_diff) = (0usize, 0i32);
        for (a, b) in cpu.conc.iter().zip(&gpu.conc) {
            let d = (*a as i32 - *b as i32).abs();
            exact += (d == 0) as usize;
            max_diff = max_diff.max(d);
        }
        let nonzero = cpu.conc.iter().filter(|&&c| c > 0).count() as f64 / n;
        eprintln!(
            "field {adv:?}: {:.6} exact, max |diff| {max_diff}, {nonzero:.3} non-zero",
            exact as f64 / n
        );
        assert!(nonzero > 0.05, "{adv:?}: plume nearly empty ({nonzero})");
        assert!(
            exact as f64 / n >= 0.9999,
            "{adv:?}: only {} exact",
            exact as f64 / n
        );
        assert!(max_diff <= 1, "{adv:?}: max u8 difference {max_diff}");
        assert_eq!(cpu.wind.len(), gpu.wind.len());
    }
    let m = field_model(FieldAdvection::Mc, 22, 20);
    assert!(
        run_gpu(&m).to_bytes() == run_gpu(&m).to_bytes(),
        "two GPU runs differ"
    );
}
