//! The paper's numbers (de Croon et al. 2013; test scenario, R = 1000), in
//! one place: the best evolved robot of Table 1 from random starts and
//! from inside the plume, the optimised moth and its parameters, the FSM,
//! the wind angle of plume search (Fig. 8), and the row of Table 1 as the
//! paper prints it (its own precision). Everything that sets our results
//! beside the paper's reads them here.

use serde::Serialize;

use crate::config::PresetKind;
use crate::strategies::moth::MothParams;

/// A distance: mean and standard deviation (m), and P(d_T <= 6 m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Distances {
    #[serde(rename = "d_T_mean")]
    pub d_t_mean: f64,
    #[serde(rename = "d_T_std")]
    pub d_t_std: f64,
    pub p_within_6m: f64,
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
        },
    }
}
