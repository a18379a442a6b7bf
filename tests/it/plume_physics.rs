//! The plume has the properties paper section 2.1 asks for, and the presets
//! hit their calibration targets (on shortened scenarios; the full figures
//! are in the README).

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
