//! The field plume model's physics (`plume::field`): mass conservation,
//! diffusion at the stated diffusivity, advection at the wind speed,
//! positivity, the stability limit and bad parameters refused.

use gpuevo::config::{
    FieldAdvection, FieldBoundary, FieldParams, PlumeModelKind, PlumeParams, Preset, PresetKind,
};
use gpuevo::plume::field::{self, CpuField, FieldStatic};
use gpuevo::plume::PlumeModel;

use crate::common::{assert_user_error, gpuevo};

const SCHEMES: [FieldAdvection; 2] = [FieldAdvection::Upwind, FieldAdvection::Mc];

fn field_params(adv: FieldAdvection, boundary: FieldBoundary) -> FieldParams {
    FieldParams {
        diffusivity_along: 0.1,
        diffusivity_cross: 0.3,
        decay_per_s: 0.0,
        release_mass: 3000.0,
        release_sigma: 0.4,
        substeps: 8,
        speed_cap: 3.0,
        boundary,
        advection: adv,
    }
}

/// The low preset's geometry and wind with the field model `f`.
fn plume(f: FieldParams) -> PlumeParams {
    let mut p = Preset::builtin(PresetKind::Low).unwrap().plume;
    p.model = PlumeModelKind::Field;
    p.field = Some(f);
    p.frames = 10;
    p
}

/// A Gaussian blob of std `sigma` (m) around (x, y) on the field grid.
fn blob(fs: &FieldStatic, x: f32, y: f32, sigma: f32) -> Vec<f32> {
    let mut c = vec![0f32; (fs.fnx * fs.fny) as usize];
    for j in 0..fs.fny {
        for i in 0..fs.fnx {
            let cx = fs.fx0 + (i as f32 + 0.5) * fs.cell;
            let cy = fs.fy0 + (j as f32 + 0.5) * fs.cell;
            let d2 = (cx - x).powi(2) + (cy - y).powi(2);
            c[(j * fs.fnx + i) as usize] = 100.0 * (-d2 / (2.0 * sigma * sigma)).exp();
        }
    }
    c
}

/// Mass, centroid and variance (per axis) of a field, in f64.
fn moments(fs: &FieldStatic, c: &[f32]) -> (f64, [f64; 2], [f64; 2]) {
    let (mut m, mut sx, mut sy, mut sxx, mut syy) = (0f64, 0f64, 0f64, 0f64, 0f64);
    for j in 0..fs.fny {
        for i in 0..fs.fnx {
            let v = c[(j * fs.fnx + i) as usize] as f64;
            let x = fs.fx0 as f64 + (i as f64 + 0.5) * fs.cell as f64;
            let y = fs.fy0 as f64 + (j as f64 + 0.5) * fs.cell as f64;
            m += v;
            sx += v * x;
            sy += v * y;
            sxx += v * x * x;
            syy += v * y * y;
        }
    }
    let (cx, cy) = (sx / m, sy / m);
    let a = (fs.cell as f64).powi(2);
    (m * a, [cx, cy], [sxx / m - cx * cx, syy / m - cy * cy])
}

/// Runs `steps` sub-steps of the field under a fixed velocity field.
fn run(fs: &FieldStatic, mut c: Vec<f32>, vel: &[[f32; 2]], steps: usize) -> Vec<f32> {
    let uv = (
        vel.iter().map(|v| v[0]).collect::<Vec<_>>(),
        vel.iter().map(|v| v[1]).collect::<Vec<_>>(),
    );
    let mut out = vec![0f32; c.len()];
    let (mut fx, mut fy) = (Vec::new(), Vec::new());
    for _ in 0..steps {
        field::substep(fs, &c, vel, &uv, &mut out, &mut fx, &mut fy);
        std::mem::swap(&mut c, &mut out);
    }
    c
}

/// Inside closed boundaries and without decay, the field holds exactly the
/// mass of the releases (to f32 rounding), however the eddies stir it.
#[test]
fn mass_is_conserved_in_closed_boundaries() {
    for adv in SCHEMES {
        let p = plume(field_params(adv, FieldBoundary::Closed));
        let m = PlumeModel::from_params("low", &p, 11);
        let stamp: f64 = m
            .field
            .as_ref()
            .unwrap()
            .stamp
            .iter()
            .map(|e| e.amount as f64)
            .sum::<f64>()
            * (p.cell as f64).powi(2);
        let mut sim = CpuField::new(&m);
        let mut released = 0u32;
        for _ in 0..240 {
            released += sim.advance().release;
            let want = released as f64 * stamp;
            let got = sim.mass();
            assert!(
                (got - want).abs() <= 1e-4 * want,
                "{adv:?} step {}: mass {got}, released {want}",
                sim.step
            );
        }
        assert_eq!(released, 20);
        assert!(sim.c.iter().all(|v| v.is_finite() && *v >= 0.0));
    }
}

/// With no wind a Gaussian's variance grows as 2 D t along each axis (D
/// along x and across y differ), within 2%; its mass and centre stay.
#[test]
fn variance_grows_as_2_d_t() {
    for adv in SCHEMES {
        let f = field_params(adv, FieldBoundary::Closed);
        let m = PlumeModel::from_params("low", &plume(f.clone()), 1);
        let fs = m.field.as_ref().unwrap().stat;
        let c0 = blob(&fs, 40.0, 40.0, 1.5);
        let vel = vec![[0f32; 2]; c0.len()];
        let (m0, x0, v0) = moments(&fs, &c0);
        let steps = 8 * 40; // 20 s
        let t = steps as f64 * 0.5 / 8.0;
        let c = run(&fs, c0, &vel, steps);
        let (m1, x1, v1) = moments(&fs, &c);
        for (axis, d) in [(0, f.diffusivity_along), (1, f.diffusivity_cross)] {
            let want = 2.0 * d as f64 * t;
            let got = v1[axis] - v0[axis];
            assert!(
                (got - want).abs() <= 0.02 * want,
                "{adv:?} axis {axis}: variance grew by {got}, 2 D t = {want}"
            );
        }
        assert!((m1 - m0).abs() < 1e-4 * m0, "{m0} -> {m1}");
        assert!((x1[0] - x0[0]).abs() < 1e-3 && (x1[1] - x0[1]).abs() < 1e-3);
    }
}

/// In a constant wind a blob's centroid moves at the wind speed (within 1%
/// of the distance travelled), for both schemes.
#[test]
fn blob_moves_at_the_wind_speed() {
    for adv in SCHEMES {
        let mut f = field_params(adv, FieldBoundary::Outflow);
        f.diffusivity_along = 0.0;
        f.diffusivity_cross = 0.0;
        let m = PlumeModel::from_params("low", &plume(f), 1);
        let fs = m.field.as_ref().unwrap().stat;
        let c0 = blob(&fs, 20.0, 50.0, 1.5);
        let (u, v) = (0.9f32, -0.35f32);
        let vel = vec![[u, v]; c0.len()];
        let steps = 8 * 60; // 30 s
        let t = 30.0;
        let (_, x0, _) = moments(&fs, &c0);
        let c = run(&fs, c0, &vel, steps);
        let (_, x1, _) = moments(&fs, &c);
        let (dx, dy) = (x1[0] - x0[0], x1[1] - x0[1]);
        let dist = ((u as f64 * t).powi(2) + (v as f64 * t).powi(2)).sqrt();
        let err = ((dx - u as f64 * t).powi(2) + (dy - v as f64 * t).powi(2)).sqrt();
        assert!(
            err <= 0.01 * dist,
            "{adv:?}: moved ({dx}, {dy}), wind x t = ({}, {})",
            u * 30.0,
            v * 30.0
        );
    }
}

/// The concentration never goes negative, in the full model with eddies,
/// gusts and decay, for both schemes and boundaries.
#[test]
fn concentration_is_never_negative() {
    for adv in SCHEMES {
        for b in [FieldBoundary::Outflow, FieldBoundary::Closed] {
            let mut f = field_params(adv, b);
            f.decay_per_s = 0.02;
            let mut p = plume(f);
            p.eddy_sigma = 0.8;
            p.gust_sigma = 0.3;
            let m = PlumeModel::from_params("low", &p, 3);
            let mut sim = CpuField::new(&m);
            let mut seen = 0f32;
            for _ in 0..200 {
                sim.advance();
                for &v in &sim.c {
                    assert!(v.is_finite() && v >= 0.0, "{adv:?} {b:?}: {v}");
                    seen = seen.max(v);
                }
            }
            assert!(seen > 10.0, "no plume to check ({seen})");
        }
    }
}

/// Parameters that break the stability limit, and negative diffusivities or
/// decay rates, are refused with a message that says what to change; the
/// CLI exits 2 on them.
#[test]
fn unstable_or_negative_parameters_are_refused() {
    let text = Preset::builtin(PresetKind::Low).unwrap().to_toml();
    let mut p: Preset = toml::from_str(&text).unwrap();
    p.plume.model = PlumeModelKind::Field;
    p.plume.field = Some(field_params(FieldAdvection::Mc, FieldBoundary::Outflow));
    p.plume.field.as_mut().unwrap().substeps = 2;
    let e = p.validate().unwrap_err();
    assert!(
        e.contains("stability limit") && e.contains("substeps >= "),
        "{e}"
    );
    let need = p.plume.field.as_ref().unwrap().min_substeps(0.5, 0.5);
    p.plume.field.as_mut().unwrap().substeps = need;
    p.validate().unwrap();
    for (field, value) in [
        ("diffusivity_along", -0.1f32),
        ("diffusivity_cross", -1.0),
        ("decay_per_s", -0.01),
    ] {
        let mut q = p.clone();
        let f = q.plume.field.as_mut().unwrap();
        match field {
            "diffusivity_along" => f.diffusivity_along = value,
            "diffusivity_cross" => f.diffusivity_cross = value,
            _ => f.decay_per_s = value,
        }
        let e = q.validate().unwrap_err();
        assert!(e.contains(field) && e.contains(">= 0"), "{e}");
    }
    // the binary: exit 2 with the message, for a preset file
    let dir = tempfile::tempdir().unwrap();
    let mut bad = p.clone();
    bad.plume.field.as_mut().unwrap().substeps = 1;
    let path = dir.path().join("unstable.toml");
    std::fs::write(&path, bad.to_toml()).unwrap();
    let out = gpuevo(&[
        "plume",
        "generate",
        "--config",
        path.to_str().unwrap(),
        "--out",
        dir.path().join("x.scn").to_str().unwrap(),
    ]);
    assert_user_error(&out, "stability limit");
    let mut neg = p.clone();
    neg.plume.field.as_mut().unwrap().decay_per_s = -1.0;
    std::fs::write(&path, neg.to_toml()).unwrap();
    let out = gpuevo(&["plume", "calibrate", "--config", path.to_str().unwrap()]);
    assert_user_error(&out, "decay_per_s");
}

/// The cache names a scenario by model and version as well as preset, seed
/// and parameters, and never hands out a file of another model: a filament
/// scenario planted under the field scenario's name is regenerated.
#[test]
fn cache_never_reuses_another_models_scenario() {
    use gpuevo::plume::cache;
    let mut fil = Preset::builtin(PresetKind::Low).unwrap();
    fil.plume.model = PlumeModelKind::Filaments;
    fil.plume.field = None;
    fil.plume.frames = 4;
    fil.plume.spinup_s = 10.0;
    let mut fld = fil.clone();
    fld.plume.model = PlumeModelKind::Field;
    fld.plume.field = Some(field_params(FieldAdvection::Upwind, FieldBoundary::Outflow));
    let (a, b) = (
        cache::file_name("low", 7, &fil.plume),
        cache::file_name("low", 7, &fld.plume),
    );
    assert_ne!(a, b);
    assert!(
        a.starts_with(&format!("low-filaments-v{}-7-", cache::MODEL_VERSION)),
        "{a}"
    );
    assert!(
        b.starts_with(&format!("low-field-v{}-7-", cache::FIELD_MODEL_VERSION)),
        "{b}"
    );
    assert_ne!(
        cache::params_hash(&fil.plume),
        cache::params_hash(&fld.plume)
    );
    let dir = tempfile::tempdir().unwrap();
    let planted = gpuevo::plume::cpu::generate(&PlumeModel::new(&fil, 7), |_| {});
    planted.save(&dir.path().join(&b)).unwrap();
    let got = cache::load_or_generate(dir.path(), &fld, 7, &gpuevo::gpu::Backend::Cpu, |_, _| {})
        .unwrap();
    assert_eq!(got.info.params.model, PlumeModelKind::Field);
    assert_ne!(got.conc, planted.conc);
    // and the regenerated file is what the cache now holds
    let again = gpuevo::plume::Scenario::load(&dir.path().join(&b)).unwrap();
    assert_eq!(again.info.params, fld.plume);
}
