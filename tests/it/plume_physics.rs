//! The plume has the properties paper section 2.1 asks for, and the presets
//! hit their calibration targets: the sensed fraction and the near-source
//! reading on shortened scenarios, the paper's moth parameters on the full
//! test scenarios (the full figures are in `configs/*.toml`).

use gpuevo::plume::{self, stats, Scenario};

use crate::common::short_model;

fn scenario(preset: &str, seed: u64, frames: u32) -> Scenario {
    plume::cpu::generate(&short_model(preset, seed, frames), |_| {})
}

#[test]
fn calibration_low_preset() {
    for seed in [101, 102] {
        let s = scenario("low", seed, 600);
        let f = stats::compute(&s, 0).sensed_fraction;
        eprintln!("low seed {seed}: sensed fraction at C_thr=0 over 600 frames: {f:.4}");
        assert!(
            (0.16..=0.28).contains(&f),
            "low seed {seed}: {f} outside 16-28%"
        );
    }
}

#[test]
fn calibration_high_preset() {
    for seed in [201, 202] {
        let s = scenario("high", seed, 600);
        let f = stats::compute(&s, 20).sensed_fraction;
        eprintln!("high seed {seed}: sensed fraction at C_thr=20 over 600 frames: {f:.4}");
        assert!(
            (0.01..=0.03).contains(&f),
            "high seed {seed}: {f} outside 1-3%"
        );
    }
}

/// Paper Table 1 implies a mean reading of about 40-60 where a robot stays
/// within 6 m of the source (the low preset, C_thr 0): the downwind half of
/// the 6 m disk. Measured over 2400 frames of the test scenario: 43.3 (whole
/// disk 23.7, non-zero readings 65.9); before the recalibration 75 (40, 111).
#[test]
fn calibration_low_near_source() {
    let s = scenario("low", 104, 600);
    let n = stats::near(&s, 0, 6.0);
    eprintln!("low seed 104, 600 frames, within 6 m: {n:?}");
    assert!(
        (35.0..=60.0).contains(&n.mean_reading_downwind),
        "downwind mean reading within 6 m {}",
        n.mean_reading_downwind
    );
    assert!(n.mean_nonzero_reading < 90.0, "{n:?}");
}

/// The paper's optimised moth parameters give the paper's results on our
/// plumes, within 0.1 in P(d_T <= 6 m), from starts inside the plume on the
/// full test scenario (paper: low 0.794, high 0.574). Measured with 1000
/// runs (`gpuevo moth eval`): low 0.812, high 0.595.
#[test]
fn calibration_paper_moth() {
    use gpuevo::config::Preset;
    use gpuevo::eval::{EvalSetup, RunPlan, StartMode};
    use gpuevo::strategies::moth::{Moth, MothParams};
    use gpuevo::strategies::{run_plan, Controller};
    for (preset, p, paper) in [
        (
            "low",
            MothParams {
                t_m: 5.01,
                v: 0.07,
                c_m: 8.66,
                turn_deg_s: 10.94,
            },
            0.794,
        ),
        (
            "high",
            MothParams {
                t_m: 0.07,
                v: 0.83,
                c_m: 20.0,
                turn_deg_s: 47.4,
            },
            0.574,
        ),
    ] {
        let pr = Preset::builtin(gpuevo::config::PresetKind::from_name(preset).unwrap()).unwrap();
        let s = plume::cpu::generate(&plume::PlumeModel::new(&pr, pr.test_seed), |_| {});
        let setup = EvalSetup::new(&pr, vec![s]).unwrap();
        let key = gpuevo::rng::key_from_seed(2013);
        let plan = RunPlan::round_robin(key, 0, 1, &[0], 500, StartMode::Plume, &setup.robot);
        let r = run_plan(&setup, &plan, &|_| {
            Box::new(Moth::new(p)) as Box<dyn Controller>
        });
        let pw = r.iter().filter(|x| x.ended).count() as f64 / r.len() as f64;
        eprintln!("{preset}: paper moth P(d_T <= 6 m) = {pw:.3} (paper {paper})");
        assert!(
            (pw - paper).abs() <= 0.1,
            "{preset}: P {pw} vs paper {paper}"
        );
    }
}

/// Puffs travel down the plume: frame k+4 (2 s later) matches frame k best
/// when shifted downwind by about mean wind x 2 s.
#[test]
fn puffs_travel_downwind() {
    let s = scenario("low", 103, 200);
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
                    acc +=
                        a[(y * nx + x) as usize] as f64 * b[(y * nx + x + shift) as usize] as f64;
                }
            }
            score[si] += acc;
        }
    }
    let best = (0..17)
        .max_by(|&i, &j| score[i].partial_cmp(&score[j]).unwrap())
        .unwrap() as i64
        - 8;
    let expect = (s.info.params.wind_mean * lag as f32 * s.info.dt / s.info.cell).round() as i64;
    eprintln!("best downwind shift over 2 s: {best} cells (mean wind predicts {expect})");
    assert!(
        best >= 2 && best <= expect + 3,
        "pattern moved by {best} cells, expected about {expect}"
    );
}

/// The concentration gradient does not always point to the source, and the
/// plume has many odor-free holes.
#[test]
fn gradient_misleads_and_plume_has_holes() {
    for (preset, seed, thr) in [("low", 104, 0u8), ("high", 204, 20u8)] {
        let s = scenario(preset, seed, 300);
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
        eprintln!("{preset}: gradient points away from the source at {frac_away:.3} of cells; envelope holes {holes:.3}");
        assert!(
            frac_away > 0.15,
            "{preset}: gradient nearly always points to the source ({frac_away})"
        );
        assert!(holes > 0.2, "{preset}: few holes in the plume ({holes})");
    }
}

/// Outside the plume area the concentration reads 0 while the wind goes on;
/// the wind varies in time.
#[test]
fn border_and_wind() {
    let s = scenario("high", 205, 200);
    // The odor reaches the downwind edge of the area; just beyond it, in the
    // border, a robot reads 0 (the edge cell is not clamped into the border).
    let low = scenario("low", 206, 200);
    let i = &low.info;
    let mut p = gpuevo::config::Preset::builtin(gpuevo::config::PresetKind::Low).unwrap();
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
    assert!(
        (st.mean_wind[0] - 1.0).abs() < 0.3,
        "mean wind {:?}",
        st.mean_wind
    );
    assert!(
        st.wind_direction_std_deg > 3.0,
        "wind direction hardly varies: {}",
        st.wind_direction_std_deg
    );
}
