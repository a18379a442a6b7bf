//! The plume has the properties paper section 2.1 asks for, with both plume
//! models, and the presets hit their calibration targets: the sensed
//! fraction, the readings near and beside the source on shortened scenarios,
//! the paper's moth parameters on the full test scenarios (the full figures
//! are in `configs/*.toml` and docs/CALIBRATION.md).

use gpuevo::config::PlumeModelKind;
use gpuevo::plume::{self, stats, Scenario};

use crate::common::{preset_with, short_model_with, MODELS};

fn scenario_with(preset: &str, model: PlumeModelKind, seed: u64, frames: u32) -> Scenario {
    plume::cpu::generate(&short_model_with(preset, model, seed, frames), |_| {})
}

fn scenario(preset: &str, seed: u64, frames: u32) -> Scenario {
    scenario_with(preset, PlumeModelKind::Field, seed, frames)
}

/// The sensed fraction of the plume area over 600 frames (measured: field
/// low 0.33, high 0.026; filaments low 0.24, high 0.017; paper 0.220 and
/// 0.0199 "of the environment", see docs/CALIBRATION.md for the reading).
#[test]
fn calibration_sensed_fraction() {
    for model in MODELS {
        for (preset, seed, thr, lo, hi) in [
            ("low", 101, 0u8, 0.16, 0.36),
            ("low", 102, 0, 0.16, 0.36),
            ("high", 201, 20, 0.01, 0.03),
            ("high", 202, 20, 0.01, 0.03),
        ] {
            let s = scenario_with(preset, model, seed, 600);
            let f = stats::compute(&s, thr).sensed_fraction;
            eprintln!("{model} {preset} seed {seed}: sensed fraction at C_thr={thr} over 600 frames: {f:.4}");
            assert!(
                (lo..=hi).contains(&f),
                "{model} {preset} seed {seed}: {f} outside {lo}-{hi}"
            );
        }
    }
}

/// Paper Table 1, inverted through Eq. 12, implies that its low champions
/// sensed a mean concentration of about 40 over a run (11-43), most of
/// which they spent parked near the source: where the field model's low
/// preset is read best within 6 m of the source, a parked robot reads
/// 55-100 on average (seeds 301-308 over 2400 frames: 75.9; before the
/// re-calibration about 195, saturated half the time, and the champions
/// sensed c ~130), and the disk as a whole much less (14 here). The
/// filament model: 40-60 over the downwind half (43 there, 24 over the disk).
#[test]
fn calibration_low_near_source() {
    let s = scenario("low", 104, 600);
    let n = stats::near(&s, 0, 6.0);
    eprintln!("field low seed 104, 600 frames, within 6 m: {n:?}");
    assert!(
        (55.0..=100.0).contains(&n.peak_mean_reading),
        "best spot's mean reading within 6 m {}",
        n.peak_mean_reading
    );
    assert!(
        n.peak_offset_m[0] >= 0.0 && n.peak_offset_m[0] <= 4.0,
        "the best spot lies just downwind of the source: {:?}",
        n.peak_offset_m
    );
    assert!(
        (8.0..=25.0).contains(&n.mean_reading),
        "mean reading within 6 m {}",
        n.mean_reading
    );
    let s = scenario_with("low", PlumeModelKind::Filaments, 104, 600);
    let n = stats::near(&s, 0, 6.0);
    eprintln!("filaments low seed 104, 600 frames, within 6 m: {n:?}");
    assert!(
        (35.0..=60.0).contains(&n.mean_reading_downwind),
        "downwind mean reading within 6 m {}",
        n.mean_reading_downwind
    );
    assert!(n.mean_nonzero_reading < 90.0, "{n:?}");
}

/// High turbulence (paper 4.2): "the probability of sensing a puff is
/// practically zero up-wind of the source, while considerable just
/// downwind": with the field model, above C_thr 20, under 1% of the
/// cell-frames in the box 1-6 m upwind, over 10% in the box 1-6 m downwind
/// (measured: 0.000 and 0.21).
#[test]
fn calibration_high_source_sides() {
    let s = scenario("high", 204, 600);
    let d = stats::source_sides(&s, 20);
    eprintln!("field high seed 204, 600 frames: {d:?}");
    assert!(d.upwind < 0.01, "{d:?}");
    assert!(d.downwind > 0.1, "{d:?}");
}

/// The paper's optimised moth parameters give the paper's P(d_T <= 6 m)
/// within 0.1 from starts inside the plume on the full test scenario
/// (paper: low 0.794, high 0.574), and with the field model its spread of
/// final distances too (paper: std 11.0 and 16.6 m; the filament model
/// holds no robot far away and lost none near: std 3 m). Measured with
/// 1000 runs (`gpuevo moth eval`): see docs/CALIBRATION.md.
#[test]
fn calibration_paper_moth() {
    use gpuevo::eval::{EvalSetup, RunPlan, StartMode};
    use gpuevo::strategies::moth::Moth;
    use gpuevo::strategies::{run_plan, Controller};
    for model in MODELS {
        for preset in ["low", "high"] {
            let pr = preset_with(preset, model);
            let paper = gpuevo::paper::paper(pr.kind().unwrap());
            let p = paper.moth_params;
            let s = plume::cpu::generate(&plume::PlumeModel::new(&pr, pr.test_seed), |_| {});
            let setup = EvalSetup::new(&pr, vec![s]).unwrap();
            let key = gpuevo::rng::key_from_seed(2013);
            let plan = RunPlan::single(key, 500, StartMode::Plume, &setup.robot);
            let r = run_plan(&setup, &plan, &|_| {
                Box::new(Moth::new(p)) as Box<dyn Controller>
            });
            let sm = gpuevo::eval::summarize(&r);
            eprintln!(
                "{model} {preset}: paper moth P(d_T <= 6 m) = {:.3}, d_T {:.2} +- {:.2} m (paper {} / {} +- {})",
                sm.p_within_6m, sm.d_t_mean, sm.d_t_std, paper.moth.p_within_6m, paper.moth.d_t_mean, paper.moth.d_t_std
            );
            assert!(
                (sm.p_within_6m - paper.moth.p_within_6m).abs() <= 0.1,
                "{model} {preset}: P {} vs paper {}",
                sm.p_within_6m,
                paper.moth.p_within_6m
            );
            if model == PlumeModelKind::Field {
                let want = if preset == "low" { 6.0 } else { 9.0 };
                assert!(
                    sm.d_t_std >= want,
                    "{preset}: d_T std {} < {want} m",
                    sm.d_t_std
                );
            }
        }
    }
}

/// Puffs travel down the plume: frame k+4 (2 s later) matches frame k best
/// when shifted downwind by about mean wind x 2 s.
#[test]
fn puffs_travel_downwind() {
    for model in MODELS {
        let s = scenario_with("low", model, 103, 200);
        let (nx, ny) = (s.info.nx as i64, s.info.ny as i64);
        let lag = 4u32;
        let mut score = [0f64; 17];
        for k in (0..s.info.frames - lag).step_by(10) {
            let a = s.frame(k);
            let b = s.frame(k + lag);
            for (si, shift) in (-8i64..=8).enumerate() {
                let mut acc = 0f64;
                for y in 0..ny {
                    for x in 8..nx - 8 {
                        acc += a[(y * nx + x) as usize] as f64
                            * b[(y * nx + x + shift) as usize] as f64;
                    }
                }
                score[si] += acc;
            }
        }
        let best = (0..17)
            .max_by(|&i, &j| score[i].partial_cmp(&score[j]).unwrap())
            .unwrap() as i64
            - 8;
        let expect =
            (s.info.params.wind_mean * lag as f32 * s.info.dt / s.info.cell).round() as i64;
        eprintln!(
            "{model}: best downwind shift over 2 s: {best} cells (mean wind predicts {expect})"
        );
        assert!(
            best >= 2 && best <= expect + 3,
            "{model}: pattern moved by {best} cells, expected about {expect}"
        );
    }
}

/// The concentration gradient does not always point to the source, and the
/// plume has many odor-free holes.
#[test]
fn gradient_misleads_and_plume_has_holes() {
    for model in MODELS {
        for (preset, seed, thr) in [("low", 104, 0u8), ("high", 204, 20u8)] {
            let s = scenario_with(preset, model, seed, 300);
            let (nx, ny) = (s.info.nx as usize, s.info.ny as usize);
            let (sx, sy) = (s.info.source[0], s.info.source[1]);
            let (mut away, mut total) = (0usize, 0usize);
            let mut seen = vec![0u32; nx * ny];
            for k in 0..s.info.frames {
                let f = s.frame(k);
                for y in 1..ny - 1 {
                    for x in 1..nx - 1 {
                        let i = y * nx + x;
                        if stats::reading(f[i], thr) > 0 {
                            seen[i] += 1;
                        }
                        let gx = f[i + 1] as f32 - f[i - 1] as f32;
                        let gy = f[i + nx] as f32 - f[i - nx] as f32;
                        if f[i] > 0 && (gx != 0.0 || gy != 0.0) {
                            let cx = (x as f32 + 0.5) * s.info.cell;
                            let cy = (y as f32 + 0.5) * s.info.cell;
                            let dot = gx * (sx - cx) + gy * (sy - cy);
                            total += 1;
                            away += (dot < 0.0) as usize;
                        }
                    }
                }
            }
            let frac_away = away as f64 / total as f64;
            // envelope: cells sensed in at least 5% of frames; hole fraction: share of
            // envelope cells reading zero, averaged over frames
            let env: Vec<usize> = (0..nx * ny)
                .filter(|&i| seen[i] as f64 >= 0.05 * s.info.frames as f64)
                .collect();
            let mut holes = 0f64;
            for k in 0..s.info.frames {
                let f = s.frame(k);
                holes += env
                    .iter()
                    .filter(|&&i| stats::reading(f[i], thr) == 0)
                    .count() as f64
                    / env.len() as f64;
            }
            holes /= s.info.frames as f64;
            eprintln!("{model} {preset}: gradient points away from the source at {frac_away:.3} of cells; envelope holes {holes:.3}");
            assert!(
                frac_away > 0.15,
                "{model} {preset}: gradient nearly always points to the source ({frac_away})"
            );
            assert!(
                holes > 0.2,
                "{model} {preset}: few holes in the plume ({holes})"
            );
        }
    }
}

/// Outside the plume area the concentration reads 0 while the wind goes on;
/// the wind varies in time.
#[test]
fn border_and_wind() {
    for model in MODELS {
        let s = scenario_with("high", model, 205, 200);
        // The odor reaches the downwind edge of the area; just beyond it, in the
        // border, a robot reads 0 (the edge cell is not clamped into the border;
        // the field model's field goes on into the border).
        let low = scenario_with("low", model, 206, 200);
        let i = &low.info;
        let mut p = preset_with("low", model);
        p.robot.steps = 200;
        let rs = gpuevo::eval::EvalSetup::new(&p, vec![low.clone()])
            .unwrap()
            .robot_static();
        let edge_x = i.area - 0.5 * i.cell;
        let mut edge_hits = 0;
        for k in (0..200).step_by(10) {
            for row in 0..i.ny {
                let y = (row as f32 + 0.5) * i.cell;
                if low.conc_at(k, edge_x, y) > 0 {
                    edge_hits += 1;
                    let frame = low.frame(k);
                    assert!(gpuevo::robot::sense_reading(&rs, frame, edge_x, y) > 0);
                    for x in [i.area + 0.01, i.area + 5.0, -0.01, -5.0] {
                        assert_eq!(low.conc_at(k, x, y), 0, "border at x = {x}");
                        assert_eq!(gpuevo::robot::sense_reading(&rs, frame, x, y), 0);
                    }
                }
            }
        }
        assert!(
            edge_hits > 10,
            "odor at the downwind edge in only {edge_hits} rows: the check would prove little"
        );
        for k in [0, 100, 199] {
            let w = s.wind_at(k, -15.0, 95.0);
            assert!(w[0].is_finite() && w[0] > 0.0, "border wind {w:?}");
        }
        let st = stats::compute(&s, 0);
        let want = preset_with("high", model).plume.wind_mean as f64;
        assert!(
            (st.mean_wind[0] - want).abs() < 0.3 * want,
            "mean wind {:?} against the preset's {want}",
            st.mean_wind
        );
        assert!(
            st.wind_direction_std_deg > 3.0,
            "wind direction hardly varies: {}",
            st.wind_direction_std_deg
        );
    }
}
