//! The paper's numbers (de Croon et al. 2013; test scenario, R = 1000), in
//! one place: every row of Tables 1 and 2, the best evolved robot from
//! random starts and from inside the plume, the optimised moth and its
//! parameters, the FSM, the bootstrap's bound, the sensed fractions, and
//! the numbers of the analyses (sections 3.2, 3.3, 4.2: wind angle,
//! gradient, grid maps, correlations, sensor replacements, puffs, static
//! plume, the typical runs' times), with the row of Table 1 as the paper
//! prints it (its own precision). Everything that sets our results beside
//! the paper's reads them here.

use serde::{Deserialize, Serialize};

use crate::config::PresetKind;
use crate::strategies::moth::MothParams;

pub use crate::cost::Distances;

/// A row of Table 1 or 2: mean (std) of C, d_T and I/H, and P.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TableRow {
    /// The paper's robot number (1-6).
    pub robot: u32,
    pub cost: f64,
    pub cost_std: f64,
    #[serde(rename = "d_T_mean")]
    pub d_t_mean: f64,
    #[serde(rename = "d_T_std")]
    pub d_t_std: f64,
    pub p_within_6m: f64,
    pub mi_norm_mean: f64,
    pub mi_norm_std: f64,
}

#[allow(clippy::too_many_arguments)]
const fn row(
    robot: u32,
    cost: f64,
    cost_std: f64,
    d_t_mean: f64,
    d_t_std: f64,
    p_within_6m: f64,
    mi_norm_mean: f64,
    mi_norm_std: f64,
) -> TableRow {
    TableRow {
        robot,
        cost,
        cost_std,
        d_t_mean,
        d_t_std,
        p_within_6m,
        mi_norm_mean,
        mi_norm_std,
    }
}

/// The analyses' numbers of one preset (`None`: the paper gives none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Analyses {
    /// The wind angle's standard deviation during plume search (deg).
    pub wind_angle_sd_deg: f64,
    /// Fraction of the environment where odor can be sensed (22.0% low at
    /// C_thr 0, 1.99% high at C_thr 20).
    pub sensed_fraction: f64,
    /// The grid map on the toroid: the largest d_T (m), the starts that
    /// do not end at the source (of 6400).
    pub grid_toroid_d_t_max: f64,
    pub grid_toroid_failures: Option<u32>,
    /// The grid map with one plume in an infinite world: the largest d_T.
    pub grid_infinite_d_t_max: Option<f64>,
    /// Heading vs gradient: the peak's range of |psi_c| (deg), low (Fig. 9).
    pub gradient_peak_deg: Option<(f64, f64)>,
    /// r(s_i, o_j) for (s1,o1), (s1,o2), (s2,o1), (s2,o2), (s3,o1), (s3,o2).
    pub correlations: Option<[f64; 6]>,
    /// The run of the replacement tests: its I/H, and I/H with s1 = -1
    /// below 1.5, with s2 = -1, with s3, s4 delayed by 500 s after 700 s.
    pub replace_normal: f64,
    pub replace_s1_baseline: f64,
    pub replace_s2_low: f64,
    pub replace_wind_delayed: Option<f64>,
    /// The shortest replacement that has an effect on o4 (s): of s1 / s2
    /// (low: "longer than 2.5 s"), of the wind inputs (high: "1 s").
    pub interval_s1_s2_s: Option<f64>,
    pub interval_wind_s: Option<f64>,
    /// The timed puffs (Fig. 20, high): the turn rate at the first puff,
    /// at the onset of the first loop (rad/s), the loops, the effect's
    /// duration (s).
    pub puff_turn_max: Option<f64>,
    pub puff_turn_min: Option<f64>,
    pub puff_loops: Option<f64>,
    pub puff_effect_s: Option<f64>,
    /// The isoline level followed on a static plume (Fig. 10, low).
    pub static_level: Option<f64>,
    /// The typical run (Figs. 6, 17): first odor, first entry into 6 m (s).
    pub typical_first_odor_s: f64,
    pub typical_first_near_s: Option<f64>,
    /// Evolutions (of six) with good identification (high: 2, I/H >= 0.3).
    pub good_identifiers: Option<u32>,
}

/// One preset's numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Paper {
    /// The best evolved robot from random starts: C mean, d_T, P, I/H.
    pub cost: f64,
    pub random: Distances,
    pub mi_norm_mean: f64,
    /// The same robot started inside the plume.
    pub plume: Distances,
    /// The optimised moth, started inside the plume, and its parameters.
    pub moth: Distances,
    pub moth_params: MothParams,
    /// P(d_T <= 6 m) of the FSM re-implementation, random starts.
    pub fsm_p_within_6m: f64,
    /// Circular mean of the wind angle during plume search (deg, Fig. 8).
    pub wind_angle_deg: f64,
    /// Table 1's row for the best robot, as the paper prints it.
    pub table_row: &'static str,
    /// What the paper reports of its other evolutions.
    pub evolutions_note: &'static str,
    /// Every row of the preset's table (Table 1 low, Table 2 high), in the
    /// paper's order.
    pub table: [TableRow; 6],
    /// The bootstrap test's bound: "p < 0.001" on both presets.
    pub p_value_below: f64,
    pub analyses: Analyses,
}

/// The paper's numbers of `kind`.
pub fn paper(kind: PresetKind) -> Paper {
    match kind {
        PresetKind::Low => Paper {
            cost: -289.0,
            random: Distances {
                d_t_mean: 2.60,
                d_t_std: 8.68,
                p_within_6m: 0.974,
            },
            mi_norm_mean: 0.731,
            plume: Distances {
                d_t_mean: 1.5,
                d_t_std: 2.6,
                p_within_6m: 0.998,
            },
            moth: Distances {
                d_t_mean: 6.9,
                d_t_std: 11.0,
                p_within_6m: 0.794,
            },
            moth_params: MothParams {
                t_m: 5.01,
                v: 0.07,
                c_m: 8.66,
                turn_deg_s: 10.94,
            },
            fsm_p_within_6m: 0.953,
            wind_angle_deg: -51.9,
            table_row: "| paper (low, robot 2) | | -289 | 2.60 (+-8.68) | 0.974 | 0.731 | 1.5 (+-2.6) | 0.998 |",
            evolutions_note: "the paper's six: 0.889-0.985",
            table: [
                row(1, -262.0, 60.2, 1.36, 4.96, 0.985, 0.558, 0.166),
                row(2, -289.0, 75.8, 2.60, 8.68, 0.974, 0.731, 0.158),
                row(3, -198.0, 96.6, 5.15, 11.8, 0.889, 0.577, 0.253),
                row(4, -272.0, 42.0, 3.19, 12.3, 0.953, 0.693, 0.198),
                row(5, -262.0, 83.2, 3.22, 9.46, 0.958, 0.631, 0.180),
                row(6, -283.0, 80.8, 2.52, 8.59, 0.968, 0.674, 0.159),
            ],
            p_value_below: 0.001,
            analyses: Analyses {
                wind_angle_sd_deg: 5.0,
                sensed_fraction: 0.220,
                grid_toroid_d_t_max: 13.8,
                grid_toroid_failures: Some(2),
                grid_infinite_d_t_max: Some(484.0),
                gradient_peak_deg: Some((80.0, 110.0)),
                correlations: Some([0.23, -0.52, 0.91, -0.17, 0.17, 0.22]),
                replace_normal: 0.76,
                replace_s1_baseline: 0.00,
                replace_s2_low: 0.00,
                replace_wind_delayed: None,
                interval_s1_s2_s: Some(2.5),
                interval_wind_s: None,
                puff_turn_max: None,
                puff_turn_min: None,
                puff_loops: None,
                puff_effect_s: None,
                static_level: Some(20.0),
                typical_first_odor_s: 117.0,
                typical_first_near_s: Some(275.0),
                good_identifiers: None,
            },
        },
        PresetKind::High => Paper {
            cost: -137.0,
            random: Distances {
                d_t_mean: 7.85,
                d_t_std: 17.3,
                p_within_6m: 0.843,
            },
            mi_norm_mean: 0.439,
            plume: Distances {
                d_t_mean: 4.3,
                d_t_std: 12.7,
                p_within_6m: 0.933,
            },
            moth: Distances {
                d_t_mean: 13.6,
                d_t_std: 16.6,
                p_within_6m: 0.574,
            },
            moth_params: MothParams {
                t_m: 0.07,
                v: 0.83,
                c_m: 20.0,
                turn_deg_s: 47.4,
            },
            fsm_p_within_6m: 0.699,
            wind_angle_deg: -59.0,
            table_row: "| paper (high, robot 1) | | -137 | 7.85 (+-17.3) | 0.843 | 0.439 | 4.3 (+-12.7) | 0.933 |",
            evolutions_note: "the paper's best: 0.843",
            table: [
                row(1, -137.0, 103.0, 7.85, 17.3, 0.843, 0.439, 0.268),
                row(2, -69.0, 66.1, 10.1, 19.5, 0.774, 0.0, 0.0),
                row(3, -35.8, 62.3, 12.3, 19.1, 0.706, 0.057, 0.079),
                row(4, -1.31, 60.0, 15.6, 20.4, 0.407, 0.016, 0.030),
                row(5, -30.8, 64.6, 13.4, 22.8, 0.746, 0.05, 0.073),
                row(6, -71.5, 124.0, 22.0, 29.4, 0.523, 0.308, 0.333),
            ],
            p_value_below: 0.001,
            analyses: Analyses {
                wind_angle_sd_deg: 15.7,
                sensed_fraction: 0.0199,
                grid_toroid_d_t_max: 52.0,
                grid_toroid_failures: None,
                grid_infinite_d_t_max: None,
                gradient_peak_deg: None,
                correlations: None,
                replace_normal: 0.46,
                replace_s1_baseline: 0.00,
                replace_s2_low: 0.00,
                replace_wind_delayed: Some(0.19),
                interval_s1_s2_s: Some(2.5),
                interval_wind_s: Some(1.0),
                puff_turn_max: Some(0.50),
                puff_turn_min: Some(-0.22),
                puff_loops: Some(2.0),
                puff_effect_s: Some(125.0),
                static_level: None,
                typical_first_odor_s: 400.0,
                typical_first_near_s: None,
                good_identifiers: Some(2),
            },
        },
    }
}

/// The paper's Table 1 (low, C_thr 0) or Table 2 (high, C_thr 20) as printed.
pub fn table(kind: PresetKind) -> [TableRow; 6] {
    paper(kind).table
}

/// The mean sensed concentration that Eq. 12 implies for a row, given the
/// share of runs that passed within 6 m (B1), which the paper does not
/// report: c = (w_d d_T - C - B1 passed - B2 P - w_s I/H) / w_c, with the
/// means of a row (Eq. 11-12 are linear in the components).
pub fn implied_c_mean(r: &TableRow, p_passed: f64, w: &crate::config::CostParams) -> f64 {
    (w.w_d as f64 * r.d_t_mean
        - r.cost
        - w.b1 as f64 * p_passed
        - w.b2 as f64 * r.p_within_6m
        - w.w_s as f64 * r.mi_norm_mean)
        / w.w_c as f64
}

/// The mean concentration that Eq. 12 without the bonuses (`cost::Reading::NoBonuses`)
/// implies for a row: c = (w_d d_T - C - w_s I/H) / w_c.
pub fn implied_c_mean_no_bonuses(r: &TableRow, w: &crate::config::CostParams) -> f64 {
    (w.w_d as f64 * r.d_t_mean - r.cost - w.w_s as f64 * r.mi_norm_mean) / w.w_c as f64
}

/// What Eq. 12 says of a row's mean concentration, under each reading
/// (`cost::Reading`). As printed: its value if every run passed within
/// 6 m (`passed_all`, the largest B1 and so the smallest c), and if only
/// the runs that ended there did (`passed_ended`: passed = P, the largest
/// c); a row whose `passed_ended` is negative cannot satisfy the printed
/// Eq. 12 with a non-negative concentration under any share passed
/// (`consistent` false). Without the bonuses: one value (`no_bonuses`),
/// consistent when it is non-negative.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImpliedConcentration {
    /// The paper's robot (evolution) number, 1-6.
    pub robot: u32,
    pub passed_all: f64,
    pub passed_ended: f64,
    pub consistent: bool,
    pub no_bonuses: f64,
    pub consistent_no_bonuses: bool,
}

impl ImpliedConcentration {
    /// Whether the row can hold under reading `r` with c >= 0.
    pub fn consistent_under(&self, r: crate::cost::Reading) -> bool {
        match r {
            crate::cost::Reading::Printed => self.consistent,
            crate::cost::Reading::NoBonuses => self.consistent_no_bonuses,
        }
    }
}

/// [`ImpliedConcentration`] of every row of the preset's table.
pub fn implied_concentrations(kind: PresetKind) -> Vec<ImpliedConcentration> {
    let w = crate::config::CostParams::default();
    table(kind)
        .iter()
        .map(|r| {
            let passed_all = implied_c_mean(r, 1.0, &w);
            let passed_ended = implied_c_mean(r, r.p_within_6m, &w);
            let no_bonuses = implied_c_mean_no_bonuses(r, &w);
            ImpliedConcentration {
                robot: r.robot,
                passed_all,
                passed_ended,
                consistent: passed_ended >= 0.0,
                no_bonuses,
                consistent_no_bonuses: no_bonuses >= 0.0,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_one_implies_the_concentrations_of_spec() {
        // SPEC.md: about 40, 42, 11, 37, 36, 43 (every run passed)
        let want = [40.0, 42.0, 11.0, 37.0, 36.0, 43.0];
        for (c, w) in implied_concentrations(PresetKind::Low).iter().zip(want) {
            assert!((c.passed_all - w).abs() < 1.0, "{c:?} against {w}");
            assert!(c.consistent);
        }
        // the best row of each table is the paper's robot
        assert_eq!(table(PresetKind::Low)[1].cost, paper(PresetKind::Low).cost);
        assert_eq!(
            table(PresetKind::High)[0].cost,
            paper(PresetKind::High).cost
        );
    }

    #[test]
    fn table_two_rows_that_cannot_satisfy_eq_12() {
        let c = implied_concentrations(PresetKind::High);
        let bad: Vec<u32> = c
            .iter()
            .filter(|c| !c.consistent)
            .map(|c| c.robot)
            .collect();
        // robot 1: 7.85 + 137 - 50 * 0.843 - 50 * 0.843 - 150 * 0.439 < 0
        assert_eq!(bad, vec![1, 3, 4, 5, 6]);
        assert!(c[1].passed_ended >= 0.0 && c[1].passed_all < 0.0);
    }

    #[test]
    fn without_the_bonuses_every_table_row_is_consistent() {
        // robot 1 of Table 2: (7.85 + 137 - 150 * 0.439) / 2 = 39.5
        let high = implied_concentrations(PresetKind::High);
        assert!((high[0].no_bonuses - 39.5).abs() < 0.01, "{:?}", high[0]);
        for kind in PresetKind::ALL {
            for c in implied_concentrations(kind) {
                assert!(c.consistent_no_bonuses, "{kind} {c:?}");
                // the bonuses only lower c: c without them is the largest
                assert!(c.no_bonuses > c.passed_ended);
            }
        }
        // high: c of about 7-40 without the bonuses; low: about 58-92
        let range = |k| {
            let v: Vec<f64> = implied_concentrations(k)
                .iter()
                .map(|c| c.no_bonuses)
                .collect();
            (
                v.iter().cloned().fold(f64::MAX, f64::min),
                v.iter().cloned().fold(f64::MIN, f64::max),
            )
        };
        let (lo, hi) = range(PresetKind::High);
        assert!(lo > 6.0 && hi < 41.0, "{lo} {hi}");
        let (lo, hi) = range(PresetKind::Low);
        assert!(lo > 57.0 && hi < 93.0, "{lo} {hi}");
    }
}
