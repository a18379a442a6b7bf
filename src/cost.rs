//! The cost of a run (paper Eq. 8-12, minimised) and its components, from
//! the accumulators a robot carries: final position, summed concentration,
//! whether it ever came within 6 m, and the per-step counts of (Q, O4).

use serde::{Deserialize, Serialize};

use crate::config::CostParams;

/// Everything a report needs about one run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    pub cost: f64,
    /// Distance to the source at t = T (m).
    pub d_t: f64,
    /// Mean sensed concentration over the run's steps (threshold applied).
    pub c_mean: f64,
    /// B1: ever within the radius.
    pub passed: bool,
    /// B2: within the radius at t = T.
    pub ended: bool,
    /// I(Q; O4) / H(Q), 0 when H(Q) = 0.
    pub mi_norm: f64,
}

/// Mutual information I(Q; O) in bits from counts `n[q * 2 + o]`.
pub fn mutual_information(n: [u32; 4]) -> f64 {
    let total: f64 = n.iter().map(|&v| v as f64).sum();
    if total == 0.0 {
        return 0.0;
    }
    let p = n.map(|v| v as f64 / total);
    let pq = [p[0] + p[1], p[2] + p[3]];
    let po = [p[0] + p[2], p[1] + p[3]];
    let mut i = 0.0;
    for q in 0..2 {
        for o in 0..2 {
            let pj = p[q * 2 + o];
            if pj > 0.0 {
                i += pj * (pj / (pq[q] * po[o])).log2();
            }
        }
    }
    i.max(0.0)
}

/// Entropy H(Q) in bits from the same counts.
pub fn entropy_q(n: [u32; 4]) -> f64 {
    let total: f64 = n.iter().map(|&v| v as f64).sum();
    if total == 0.0 {
        return 0.0;
    }
    let mut h = 0.0;
    for q in 0..2 {
        let p = (n[q * 2] + n[q * 2 + 1]) as f64 / total;
        if p > 0.0 {
            h -= p * p.log2();
        }
    }
    h
}

/// I(Q; O4) / H(Q) with 0/0 = 0.
pub fn mi_normalised(n: [u32; 4]) -> f64 {
    let h = entropy_q(n);
    if h <= 0.0 {
        0.0
    } else {
        (mutual_information(n) / h).clamp(0.0, 1.0)
    }
}

/// The two readings of Eq. 12 that the paper's tables leave open: the
/// cost as printed (`C_r = w_d d_T - w_c c - B1 - B2 - w_s I/H`), and the
/// same without the bonuses B1 and B2. Five of Table 2's six rows cannot
/// satisfy the printed form with a non-negative mean concentration
/// (`paper::implied_concentrations`); without the bonuses all twelve rows
/// of Tables 1-2 can. Evolution always minimises the printed form.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Reading {
    /// Eq. 12 as printed, bonuses included (what evolution minimises).
    Printed,
    /// Eq. 12 without B1 and B2.
    NoBonuses,
}

impl Reading {
    pub const BOTH: [Reading; 2] = [Reading::Printed, Reading::NoBonuses];

    /// How a report names the reading.
    pub fn label(self) -> &'static str {
        match self {
            Reading::Printed => "Eq. 12 as printed",
            Reading::NoBonuses => "without B1, B2",
        }
    }
}

/// The run's cost from its components.
pub fn cost(p: &CostParams, d_t: f64, c_mean: f64, passed: bool, ended: bool, mi_norm: f64) -> f64 {
    p.w_d as f64 * d_t
        - p.w_c as f64 * c_mean
        - if passed { p.b1 as f64 } else { 0.0 }
        - if ended { p.b2 as f64 } else { 0.0 }
        - p.w_s as f64 * mi_norm
}

impl RunResult {
    /// The run's cost under a reading of Eq. 12 (`cost` is the printed one).
    pub fn cost_under(&self, p: &CostParams, r: Reading) -> f64 {
        match r {
            Reading::Printed => self.cost,
            Reading::NoBonuses => {
                self.cost
                    + if self.passed { p.b1 as f64 } else { 0.0 }
                    + if self.ended { p.b2 as f64 } else { 0.0 }
            }
        }
    }
}

/// The distance numbers of a set of runs, embedded (serde `flatten`) in
/// every result that reports them: d_T's mean and standard deviation (m)
/// and P(d_T <= 6 m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Distances {
    #[serde(rename = "d_T_mean")]
    pub d_t_mean: f64,
    #[serde(rename = "d_T_std")]
    pub d_t_std: f64,
    pub p_within_6m: f64,
}

/// The terms of Eq. 12 averaged over runs (Eq. 11), in cost points: what
/// each component adds to the mean cost. Eq. 11-12 are linear in the
/// components, so `total()` is the mean cost of the runs up to rounding.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Balance {
    /// w_d * mean d_T.
    pub distance: f64,
    /// -w_c * mean c.
    pub concentration: f64,
    /// -B1 * share of runs that passed within the radius.
    pub passed: f64,
    /// -B2 * share of runs that ended within it.
    pub ended: f64,
    /// -w_s * mean I(Q;O4)/H(Q).
    pub identification: f64,
}

impl Balance {
    /// The terms from the components' means.
    pub fn of(
        p: &CostParams,
        d_t_mean: f64,
        c_mean_mean: f64,
        p_passed: f64,
        p_ended: f64,
        mi_norm_mean: f64,
    ) -> Balance {
        Balance {
            distance: p.w_d as f64 * d_t_mean,
            concentration: -(p.w_c as f64) * c_mean_mean,
            passed: -(p.b1 as f64) * p_passed,
            ended: -(p.b2 as f64) * p_ended,
            identification: -(p.w_s as f64) * mi_norm_mean,
        }
    }

    /// Their sum: the mean cost.
    pub fn total(&self) -> f64 {
        self.distance + self.concentration + self.passed + self.ended + self.identification
    }

    /// The mean cost under a reading of Eq. 12: `total()` as printed, or
    /// without the bonus terms.
    pub fn total_under(&self, r: Reading) -> f64 {
        match r {
            Reading::Printed => self.total(),
            Reading::NoBonuses => self.distance + self.concentration + self.identification,
        }
    }
}

/// Mean and sample standard deviation.
pub fn mean_std(v: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = v.clone().count() as f64;
    if n == 0.0 {
        return (0.0, 0.0);
    }
    let m = v.clone().sum::<f64>() / n;
    let var = if n > 1.0 {
        v.map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, var.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mi_hand_values() {
        // O4 equals Q exactly, Q balanced: I = H = 1 bit.
        assert!((mutual_information([50, 0, 0, 50]) - 1.0).abs() < 1e-12);
        assert!((entropy_q([50, 0, 0, 50]) - 1.0).abs() < 1e-12);
        assert!((mi_normalised([50, 0, 0, 50]) - 1.0).abs() < 1e-12);
        // Independent: I = 0.
        assert!(mutual_information([25, 25, 25, 25]).abs() < 1e-12);
        // Never near the source: H(Q) = 0, 0/0 = 0.
        assert_eq!(mi_normalised([30, 70, 0, 0]), 0.0);
        // Always near: also 0.
        assert_eq!(mi_normalised([0, 0, 10, 90]), 0.0);
        // No steps at all.
        assert_eq!(mi_normalised([0, 0, 0, 0]), 0.0);
        // A hand-computed asymmetric case: n00=60, n01=10, n10=5, n11=25 (N=100).
        // p(q)=(.7,.3), p(o)=(.65,.35)
        let want = 0.6 * (0.6f64 / (0.7 * 0.65)).log2()
            + 0.1 * (0.1f64 / (0.7 * 0.35)).log2()
            + 0.05 * (0.05f64 / (0.3 * 0.65)).log2()
            + 0.25 * (0.25f64 / (0.3 * 0.35)).log2();
        assert!((mutual_information([60, 10, 5, 25]) - want).abs() < 1e-12);
        let hq = -(0.7f64 * 0.7f64.log2() + 0.3 * 0.3f64.log2());
        assert!((mi_normalised([60, 10, 5, 25]) - want / hq).abs() < 1e-12);
    }

    #[test]
    fn cost_components() {
        let p = CostParams::default();
        // d_T = 3, c_mean = 10, passed, ended, MI 0.5: 3 - 20 - 50 - 50 - 75 = -192
        assert!((cost(&p, 3.0, 10.0, true, true, 0.5) + 192.0).abs() < 1e-9);
        assert!((cost(&p, 40.0, 0.0, false, false, 0.0) - 40.0).abs() < 1e-9);
    }
}
