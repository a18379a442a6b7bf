//! The paper's analyses of a controller (sections 3.2 and 4.2): what it
//! does along one run and why it works. Each analysis is a pure function of
//! a setup, a controller and its options and returns a serialisable report;
//! `write` functions put its PNG, CSV and JSON into a folder, and each
//! module's `run` does both: the one function `gpuevo analyze` and
//! [`suite`] (`gpuevo reproduce`) call. Every run is
//! the scalar runner's (`strategies::run_one`, with its switches: odor off,
//! puffs, constant wind, infinite world, a record of every step).
//!
//! * [`trace`] — one run: `trace.csv`, `trajectory.png`, `activations.png`
//!   (paper Figs. 6, 12, 17, 25, 26).
//! * [`wind_angle`] — heading relative to the wind without odor (Fig. 8).
//! * [`gradient`] — heading relative to the concentration gradient (Figs. 9, 19).
//! * [`grid`] — generalisation map: P(d_T <= 6 m) per start cell.
//! * [`typical`] — the stated rule that picks the typical successful run
//!   and the pool of successful runs the single-run tests also use.
//! * [`replace`] — sensory inputs replaced on a shadow network (3.2.3, 4.2.3).
//! * [`interval_replace`] — the same for a time interval only (3.3, 4.2.3).
//! * [`puffs`] — artificial puffs without a plume: at fixed times (Fig. 20)
//!   and around an artificial source (Fig. 21).
//! * [`correlations`] — inputs against outputs at the same step (3.2.2).
//! * [`static_plume`] — runs on a plume held still (Fig. 10).
//! * [`o4_hist`] — o4 inside and outside 6 m of the source (Figs. 15, 24).
//! * [`animate`] — a run as an animated GIF over the moving plume.
//! * [`subject`] — the controller an analysis command runs on (a run's
//!   champion, a genome, the moth, an FSM), its setup and label, and the
//!   run `gpuevo trace` records.
//! * [`suite`] — every analysis of one champion with the defaults, as
//!   `gpuevo reproduce` runs them, and the numbers the paper check reads.

pub mod animate;
pub mod correlations;
pub mod gradient;
pub mod grid;
pub mod interval_replace;
pub mod o4_hist;
pub mod puffs;
pub mod replace;
pub mod static_plume;
pub mod subject;
pub mod suite;
pub mod trace;
pub mod typical;
pub mod wind_angle;

use std::path::Path;

use serde::Serialize;

use crate::error::Result;
use crate::table::{Num, Table};

/// Wraps an angle to (-pi, pi].
pub fn wrap_pi(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let mut x = a.rem_euclid(t);
    if x > std::f64::consts::PI {
        x -= t;
    }
    x
}

/// Circular mean and circular standard deviation sqrt(-2 ln R) of angles
/// (radians in, degrees out); (NaN, NaN) for no samples.
pub fn circular_stats_deg(angles: &[f64]) -> (f64, f64) {
    if angles.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let (s, c) = angles
        .iter()
        .fold((0.0, 0.0), |(s, c), a| (s + a.sin(), c + a.cos()));
    let n = angles.len() as f64;
    let r = ((s / n).powi(2) + (c / n).powi(2)).sqrt().min(1.0);
    (
        s.atan2(c).to_degrees(),
        (-2.0 * r.max(1e-300).ln()).sqrt().to_degrees(),
    )
}

/// Counts of angles (radians) in `bins` equal bins over [-180, 180) degrees.
pub fn angle_histogram(angles: &[f64], bins: usize) -> Vec<f64> {
    let mut h = vec![0.0; bins];
    let w = 360.0 / bins as f64;
    for a in angles {
        let d = wrap_pi(*a).to_degrees();
        let i = (((d + 180.0) / w).floor() as isize).clamp(0, bins as isize - 1) as usize;
        h[i] += 1.0;
    }
    h
}

/// `bin_lo_deg,bin_hi_deg,count` rows.
pub fn histogram_csv(counts: &[f64]) -> String {
    let w = 360.0 / counts.len() as f64;
    let mut t = Table::uniform(["bin_lo_deg", "bin_hi_deg", "count"], Num::Plain);
    for (i, &c) in counts.iter().enumerate() {
        let lo = -180.0 + w * i as f64;
        t.push(vec![lo.into(), (lo + w).into(), c.into()]);
    }
    t.csv()
}

/// Writes an analysis result as JSON, with the provenance of its runs
/// (the scalar CPU runner) under `provenance` (`table::write_json`).
pub fn write_json(path: &Path, v: &impl Serialize) -> Result<()> {
    crate::table::write_json(
        path,
        v,
        &crate::provenance::Provenance::now("cpu", crate::strategies::runner::SCALAR_RUNNER),
    )
}

/// NaN as JSON null.
pub fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The `q` quantile (0..=1, linear interpolation) of the finite values of
/// `v`; `None` when there are none.
pub fn quantile(v: &[f64], q: f64) -> Option<f64> {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return None;
    }
    s.sort_by(|a, b| a.total_cmp(b));
    let x = q.clamp(0.0, 1.0) * (s.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    let j = (i + 1).min(s.len() - 1);
    Some(s[i] + (s[j] - s[i]) * f)
}
