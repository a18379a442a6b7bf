//! The paper check: every quantitative result of the paper (its Tables 1
//! and 2 row by row, the best robot from plume starts, the moth, the FSMs,
//! the bootstrap, the sensed fractions and every number of its analyses in
//! sections 3.2, 3.3 and 4.2), our value beside it, the tolerance used and
//! the verdict (matched / differs / missing). The paper's numbers come from
//! `crate::paper`; ours from a reproduction ([`Ours`], filled by
//! `gpuevo reproduce`).
//!
//! The tolerances are fixed here, before any number is seen, by what a
//! number is: a probability from 1000 runs +-0.05; a mean distance
//! +-max(2 m, 30%); a cost +-25% (it carries 2 c_mean, which depends on the
//! plume model); I/H +-0.1; an angle +-15 deg; a standard deviation of an
//! angle +-max(5 deg, 50%); a largest distance within a factor of 2; a
//! duration of the interval tests within a factor of 2; a bound ("p <
//! 0.001") as printed. A number the paper measured on one run (the
//! correlations, the typical run's times, the replacement run's I/H) is
//! matched when it lies within the 10-90% range of the same number over
//! our pool of successful runs (`analysis::typical`). Tables 1-2 are
//! compared by rank: the paper's row of rank k by C beside our evolution of
//! rank k (evolutions are independent, their order means nothing), and
//! beside that as sets (`set_checks`: our k-th lowest against the paper's
//! k-th lowest of each column).
//!
//! A Table row's C is checked under both readings of Eq. 12
//! (`cost::Reading`: as printed, and without the bonuses B1 and B2); its
//! verdict names the reading(s) it matches. A row that neither reading
//! can produce with a non-negative mean concentration
//! (`paper::implied_concentrations`) is `Inconsistent` (in the paper): it
//! is listed, and left out of the matched share ([`Counts::share`]).

use std::fmt::Write as _;

use serde::Serialize;

use crate::analysis::replace::PaperTest;
use crate::analysis::suite::{Numbers, Spread};
use crate::config::PresetKind;
use crate::cost::Reading;
use crate::paper::{implied_concentrations, paper, Distances, ImpliedConcentration, TableRow};

/// How close ours must be.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tol {
    /// |ours - paper| <= t.
    Abs(f64),
    /// |ours - paper| <= f |paper|.
    Rel(f64),
    /// ours < bound (the paper prints "p < bound").
    Below(f64),
    /// ours > bound.
    Above(f64),
    /// paper / f <= ours <= paper f.
    Factor(f64),
    /// lo <= ours <= hi (the paper gives a range).
    Within(f64, f64),
    /// The paper's one-run value lies in our sample's [lo, hi] (10-90%).
    PaperIn(f64, f64),
}

impl Tol {
    pub fn holds(self, paper: f64, ours: f64) -> bool {
        match self {
            Tol::Abs(t) => (ours - paper).abs() <= t + 1e-12,
            Tol::Rel(f) => (ours - paper).abs() <= f * paper.abs() + 1e-12,
            Tol::Below(b) => ours < b,
            Tol::Above(b) => ours > b,
            Tol::Factor(f) => ours >= paper / f && ours <= paper * f,
            Tol::Within(lo, hi) => (lo..=hi).contains(&ours),
            Tol::PaperIn(lo, hi) => (lo..=hi).contains(&paper),
        }
    }

    pub fn describe(self) -> String {
        let g = |x: f64| {
            let t = format!("{x:.3}");
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        };
        match self {
            Tol::Abs(t) => format!("+-{}", g(t)),
            Tol::Rel(f) => format!("+-{}%", g(100.0 * f)),
            Tol::Below(b) => format!("< {}", g(b)),
            Tol::Above(b) => format!("> {}", g(b)),
            Tol::Factor(f) => format!("within x{}", g(f)),
            Tol::Within(lo, hi) => format!("in [{}, {}]", g(lo), g(hi)),
            Tol::PaperIn(lo, hi) => format!("paper in our 10-90% [{}, {}]", g(lo), g(hi)),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    Matched,
    Differs,
    /// We have no number for it (a stage or analysis did not give one).
    Missing,
    /// The paper's own row cannot hold (a Table row's C that neither
    /// reading of Eq. 12 produces with c >= 0): left out of the share.
    Inconsistent,
}

/// One row of the check.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Check {
    /// Where the paper states it ("Table 1", "3.2.1", "Fig. 20", ...).
    pub source: String,
    pub quantity: String,
    /// The paper's value as printed.
    pub paper: String,
    pub ours: Option<f64>,
    pub tolerance: String,
    pub verdict: Verdict,
    /// For a cost: the reading(s) of Eq. 12 it was checked under, and
    /// (when matched) the one(s) it matches, e.g. `without B1, B2`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reading: Option<String>,
    /// What ours is (which run, which sample).
    pub note: String,
}

/// One evolution's test results (random starts, R = 1000).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvoNumbers {
    pub evolution: u32,
    /// C as printed (what evolution minimised) and without B1, B2.
    pub cost: f64,
    pub cost_no_bonuses: f64,
    pub cost_std: f64,
    pub d_t: f64,
    pub d_t_std: f64,
    pub p: f64,
    pub mi: f64,
    pub mi_std: f64,
}

/// Our side of the check.
pub struct Ours<'a> {
    pub evolutions: Vec<EvoNumbers>,
    /// Index of the champion in `evolutions`.
    pub champion: usize,
    /// The champion from plume starts.
    pub plume: Distances,
    pub moth_paper_params: Distances,
    pub moth_optimised: Option<Distances>,
    pub fsm_p: Option<f64>,
    pub p_value: f64,
    /// Sensed fraction of the test scenario over the plume area and over
    /// the world (border included).
    pub sensed_area: Option<f64>,
    pub sensed_world: Option<f64>,
    pub analyses: Option<&'a Numbers>,
}

struct Rows(Vec<Check>);

impl EvoNumbers {
    fn cost_under(&self, r: Reading) -> f64 {
        match r {
            Reading::Printed => self.cost,
            Reading::NoBonuses => self.cost_no_bonuses,
        }
    }
}

impl Rows {
    #[allow(clippy::too_many_arguments)]
    fn add(
        &mut self,
        source: &str,
        quantity: &str,
        paper: f64,
        printed: Option<String>,
        ours: Option<f64>,
        tol: Tol,
        note: &str,
    ) {
        let ours = ours.filter(|x| x.is_finite());
        let verdict = match ours {
            None => Verdict::Missing,
            Some(o) if tol.holds(paper, o) => Verdict::Matched,
            Some(_) => Verdict::Differs,
        };
        self.0.push(Check {
            source: source.into(),
            quantity: quantity.into(),
            paper: printed.unwrap_or_else(|| short(paper)),
            ours,
            tolerance: tol.describe(),
            verdict,
            reading: None,
            note: note.into(),
        });
    }

    /// A Table row's C: ours under each reading of Eq. 12 against the
    /// paper's C (`ours_under(r)`), among the readings under which the
    /// paper's row is consistent (`implied`); `Inconsistent` when it is
    /// under neither.
    fn cost(
        &mut self,
        source: &str,
        paper: f64,
        implied: Option<&ImpliedConcentration>,
        ours_under: Option<&dyn Fn(Reading) -> f64>,
        note: &str,
    ) {
        let tol = Tol::Rel(0.25);
        let consistent: Vec<Reading> = Reading::BOTH
            .into_iter()
            .filter(|&r| implied.is_none_or(|i| i.consistent_under(r)))
            .collect();
        let ours = |r| ours_under.map(|f| f(r)).filter(|x| x.is_finite());
        let matched: Vec<Reading> = consistent
            .iter()
            .copied()
            .filter(|&r| ours(r).is_some_and(|o| tol.holds(paper, o)))
            .collect();
        let verdict = if consistent.is_empty() {
            Verdict::Inconsistent
        } else if ours(Reading::Printed).is_none() {
            Verdict::Missing
        } else if matched.is_empty() {
            Verdict::Differs
        } else {
            Verdict::Matched
        };
        let labels = |v: &[Reading]| match v {
            [_, _] => "both readings".to_string(),
            [r] => r.label().to_string(),
            _ => "neither reading".to_string(),
        };
        let reading = match verdict {
            Verdict::Matched => labels(&matched),
            _ => format!("checked under {}", labels(&consistent)),
        };
        // ours as the reading it matches (the printed one otherwise)
        let shown = matched.first().copied().unwrap_or(Reading::Printed);
        let both = ours_under.map_or(String::new(), |f| {
            format!(
                "; ours {} as printed, {} without B1, B2",
                short(f(Reading::Printed)),
                short(f(Reading::NoBonuses))
            )
        });
        let imp = implied.map_or(String::new(), |i| {
            format!(
                "; the paper's row implies c {}..{} as printed, {} without B1, B2",
                short(i.passed_all),
                short(i.passed_ended),
                short(i.no_bonuses)
            )
        });
        self.0.push(Check {
            source: source.into(),
            quantity: "C mean".into(),
            paper: short(paper),
            ours: ours(shown),
            tolerance: tol.describe(),
            verdict,
            reading: Some(reading),
            note: format!("{note}{both}{imp}"),
        });
    }

    /// A one-run number of the paper against our sample's spread.
    fn spread(&mut self, source: &str, quantity: &str, paper: f64, s: Option<&Spread>, note: &str) {
        match s.and_then(|s| s.q10.zip(s.q90).map(|b| (s, b))) {
            Some((s, (lo, hi))) => self.add(
                source,
                quantity,
                paper,
                None,
                s.median,
                Tol::PaperIn(lo, hi),
                &format!("{note}; ours: the median of {} runs", s.n),
            ),
            None => self.add(
                source,
                quantity,
                paper,
                None,
                None,
                Tol::PaperIn(f64::NAN, f64::NAN),
                note,
            ),
        }
    }
}

/// A number as the paper would print it (up to 3 significant decimals).
fn short(x: f64) -> String {
    let t = format!("{x:.3}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    if t == "-0" {
        "0".into()
    } else {
        t.into()
    }
}

fn dist_tol(paper: f64) -> Tol {
    Tol::Abs((0.3 * paper).max(2.0))
}

/// Every check of preset `kind`.
pub fn checks(kind: PresetKind, o: &Ours) -> Vec<Check> {
    let p = paper(kind);
    let tname = match kind {
        PresetKind::Low => "Table 1",
        PresetKind::High => "Table 2",
    };
    let mut r = Rows(Vec::new());
    // Tables 1-2 by rank of C
    let mut pt: Vec<TableRow> = p.table.to_vec();
    pt.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    let mut ev = o.evolutions.clone();
    ev.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    let implied = implied_concentrations(kind);
    for (k, row) in pt.iter().enumerate() {
        let e = ev.get(k);
        let src = format!("{tname}, robot {}", row.robot);
        let note = e.map_or("no evolution of this rank".into(), |e| {
            format!("rank {} by C: our evolution {}", k + 1, e.evolution)
        });
        let under = e.map(|e| move |r| e.cost_under(r));
        r.cost(
            &src,
            row.cost,
            implied.iter().find(|i| i.robot == row.robot),
            under.as_ref().map(|f| f as &dyn Fn(Reading) -> f64),
            &note,
        );
        r.add(
            &src,
            "d_T mean (m)",
            row.d_t_mean,
            None,
            e.map(|e| e.d_t),
            dist_tol(row.d_t_mean),
            &note,
        );
        r.add(
            &src,
            "P(d_T <= 6 m)",
            row.p_within_6m,
            None,
            e.map(|e| e.p),
            Tol::Abs(0.05),
            &note,
        );
        r.add(
            &src,
            "I/H",
            row.mi_norm_mean,
            None,
            e.map(|e| e.mi),
            Tol::Abs(0.1),
            &note,
        );
    }
    // the best robot: spreads, plume starts
    let best = o.evolutions.get(o.champion);
    let bsrc = format!("{tname}, best robot");
    let bnote = "our champion (best post-evaluation cost)";
    r.add(
        &bsrc,
        "std of C",
        p.table
            .iter()
            .find(|t| t.cost == p.cost)
            .map_or(f64::NAN, |t| t.cost_std),
        None,
        best.map(|b| b.cost_std),
        Tol::Rel(0.5),
        bnote,
    );
    r.add(
        &bsrc,
        "std of d_T (m)",
        p.random.d_t_std,
        None,
        best.map(|b| b.d_t_std),
        dist_tol(p.random.d_t_std),
        bnote,
    );
    r.add(
        &bsrc,
        "std of I/H",
        p.table
            .iter()
            .find(|t| t.cost == p.cost)
            .map_or(f64::NAN, |t| t.mi_norm_std),
        None,
        best.map(|b| b.mi_std),
        Tol::Abs(0.1),
        bnote,
    );
    let sec = match kind {
        PresetKind::Low => "3.1",
        PresetKind::High => "4.2",
    };
    let pl = "our champion from the plume box x 40-60, y 25-55";
    r.add(
        sec,
        "best robot from plume starts: d_T mean (m)",
        p.plume.d_t_mean,
        None,
        Some(o.plume.d_t_mean),
        dist_tol(p.plume.d_t_mean),
        pl,
    );
    r.add(
        sec,
        "best robot from plume starts: std of d_T (m)",
        p.plume.d_t_std,
        None,
        Some(o.plume.d_t_std),
        dist_tol(p.plume.d_t_std),
        pl,
    );
    r.add(
        sec,
        "best robot from plume starts: P(d_T <= 6 m)",
        p.plume.p_within_6m,
        None,
        Some(o.plume.p_within_6m),
        Tol::Abs(0.05),
        pl,
    );
    let mn = "the paper's moth parameters on our plume, plume starts";
    r.add(
        sec,
        "moth: d_T mean (m)",
        p.moth.d_t_mean,
        None,
        Some(o.moth_paper_params.d_t_mean),
        dist_tol(p.moth.d_t_mean),
        mn,
    );
    r.add(
        sec,
        "moth: std of d_T (m)",
        p.moth.d_t_std,
        None,
        Some(o.moth_paper_params.d_t_std),
        dist_tol(p.moth.d_t_std),
        mn,
    );
    r.add(
        sec,
        "moth: P(d_T <= 6 m)",
        p.moth.p_within_6m,
        None,
        Some(o.moth_paper_params.p_within_6m),
        Tol::Abs(0.05),
        mn,
    );
    let on = "the moth optimised by our GA on our plume, plume starts";
    r.add(
        sec,
        "optimised moth: d_T mean (m)",
        p.moth.d_t_mean,
        None,
        o.moth_optimised.map(|m| m.d_t_mean),
        dist_tol(p.moth.d_t_mean),
        on,
    );
    r.add(
        sec,
        "optimised moth: P(d_T <= 6 m)",
        p.moth.p_within_6m,
        None,
        o.moth_optimised.map(|m| m.p_within_6m),
        Tol::Abs(0.05),
        on,
    );
    r.add(
        sec,
        "bootstrap p (best robot closer than the optimised moth)",
        p.p_value_below,
        Some(format!("< {}", short(p.p_value_below))),
        Some(o.p_value),
        Tol::Below(p.p_value_below),
        "single-sided bootstrap, 10 000 resamples, plume starts",
    );
    let (fsec, fname) = match kind {
        PresetKind::Low => ("3.2.2, Fig. 11", "FSM-low"),
        PresetKind::High => ("4.2.2, Fig. 22", "FSM-high"),
    };
    r.add(
        fsec,
        &format!("{fname}: P(d_T <= 6 m)"),
        p.fsm_p_within_6m,
        None,
        o.fsm_p,
        Tol::Abs(0.05),
        "random starts, R = 1000",
    );
    let ssec = match kind {
        PresetKind::Low => "3",
        PresetKind::High => "4, Fig. 16",
    };
    r.add(
        ssec,
        "sensed fraction of the environment (plume area)",
        p.analyses.sensed_fraction,
        None,
        o.sensed_area,
        Tol::Rel(0.3),
        "test scenario, 80 x 80 m plume area",
    );
    r.add(
        ssec,
        "sensed fraction of the environment (world incl. border)",
        p.analyses.sensed_fraction,
        None,
        o.sensed_world,
        Tol::Rel(0.3),
        "test scenario, 120 x 120 m world (the SPEC's reading of the paper's denominator)",
    );
    if kind == PresetKind::High {
        let good = o.evolutions.iter().filter(|e| e.mi >= 0.3).count() as f64;
        r.add(
            "4.1",
            "evolutions (of six) with good identification (I/H >= 0.3)",
            p.analyses.good_identifiers.map_or(f64::NAN, |g| g as f64),
            None,
            Some(good),
            Tol::Abs(1.0),
            "Table 2: robots 1 and 6 (I/H 0.439, 0.308)",
        );
    }
    let Some(a) = o.analyses else {
        return r.0;
    };
    let pa = p.analyses;
    // the typical run
    let (fig, first) = match kind {
        PresetKind::Low => ("Fig. 6", "3.1"),
        PresetKind::High => ("Fig. 17", "4.1"),
    };
    let src = format!("{first}, {fig}");
    r.spread(
        &src,
        "typical run: first odor (s)",
        pa.typical_first_odor_s,
        Some(&a.typical.pool_first_odor_s),
        "pool of successful runs",
    );
    if let Some(t) = pa.typical_first_near_s {
        r.spread(
            &src,
            "typical run: first within 6 m (s)",
            t,
            Some(&a.typical.pool_first_near_s),
            "pool of successful runs",
        );
    }
    // plume search
    let wsec = match kind {
        PresetKind::Low => "3.2.1, Fig. 8",
        PresetKind::High => "4.2.1",
    };
    let wn = "the champion, 10 runs without odor, t > 200 s";
    r.add(
        wsec,
        "wind angle while searching: circular mean (deg)",
        p.wind_angle_deg,
        None,
        a.wind_angle_mean_deg,
        Tol::Abs(15.0),
        wn,
    );
    r.add(
        wsec,
        "wind angle while searching: |circular mean| (deg)",
        p.wind_angle_deg.abs(),
        None,
        a.wind_angle_mean_deg.map(f64::abs),
        Tol::Abs(15.0),
        &format!("{wn} (the side of the wind left free)"),
    );
    r.add(
        wsec,
        "wind angle while searching: standard deviation (deg)",
        pa.wind_angle_sd_deg,
        None,
        a.wind_angle_std_deg,
        Tol::Abs((0.5 * pa.wind_angle_sd_deg).max(5.0)),
        wn,
    );
    // gradient
    match pa.gradient_peak_deg {
        Some((lo, hi)) => {
            let t = Tol::Within(lo - 5.0, hi + 5.0);
            r.add(
                "3.2.2, Fig. 9",
                "heading vs gradient: peak of |psi_c| (deg), steps in odor",
                0.5 * (lo + hi),
                Some(format!("~{}-{}", short(lo), short(hi))),
                a.gradient_in_odor.peak_abs_deg,
                t,
                "30 runs; the centre of the fullest 10 deg bin (range +- half a bin)",
            );
            r.add(
                "3.2.2, Fig. 9",
                "heading vs gradient: peak of |psi_c| (deg), entire run",
                0.5 * (lo + hi),
                Some(format!("~{}-{}", short(lo), short(hi))),
                a.gradient_entire_run.peak_abs_deg,
                t,
                "30 runs, every step at v > 0.01 m/s with a gradient",
            );
        }
        None => {
            r.add(
                "4.2.2, Fig. 19",
                "heading vs gradient over the entire run: resultant length R",
                0.0,
                Some("close to uniform".into()),
                a.gradient_entire_run.resultant_length,
                Tol::Below(0.15),
                "30 runs; R of psi_c (0: uniform)",
            );
        }
    }
    // grid maps
    let gsec = match kind {
        PresetKind::Low => "3.1, Fig. 7",
        PresetKind::High => "4.1, Fig. 18",
    };
    let gt = &a.grid_toroid;
    let runs = (gt.ends + gt.passes_only + gt.never) as f64;
    if let Some(f) = pa.grid_toroid_failures {
        let pf = 1.0 - f as f64 / 6400.0;
        r.add(
            gsec,
            "grid, toroid: fraction of the 6400 starts that end at the source",
            pf,
            Some(format!("all but {f} of 6400")),
            Some(gt.ends as f64 / runs.max(1.0)),
            Tol::Abs(0.05),
            "one start per 1 m cell, random headings",
        );
    }
    r.add(
        gsec,
        "grid, toroid: largest d_T (m)",
        pa.grid_toroid_d_t_max,
        None,
        Some(gt.d_t_max),
        Tol::Factor(2.0),
        "one start per 1 m cell",
    );
    if let Some(m) = pa.grid_infinite_d_t_max {
        r.add(
            gsec,
            "grid, infinite world: largest d_T (m)",
            m,
            None,
            Some(a.grid_infinite.d_t_max),
            Tol::Factor(2.0),
            "one start per 1 m cell, one plume, no wrap",
        );
    }
    // correlations
    if let Some(cs) = pa.correlations {
        let mirrored = a
            .wind_angle_mean_deg
            .is_some_and(|m| m.signum() != p.wind_angle_deg.signum());
        let cnote = if mirrored {
            "Pearson r over a run's steps, per run of the pool; our champion searches with upwind \
             on the other side (a mirror image of the paper's: o1 and o2 swap roles)"
        } else {
            "Pearson r over a run's steps, per run of the pool"
        };
        let pairs = [(0, 0), (0, 1), (1, 0), (1, 1), (2, 0), (2, 1)];
        for (&(i, j), &pv) in pairs.iter().zip(&cs) {
            let pair = a
                .correlations
                .iter()
                .find(|q| q.input == format!("s{}", i + 1) && q.output == format!("o{}", j + 1));
            let s = pair.map(|q| Spread {
                q10: q.r_q10,
                median: q.r_median,
                q90: q.r_q90,
                n: a.typical.pool_runs,
            });
            r.spread(
                "3.2.2",
                &format!("r(s{}, o{})", i + 1, j + 1),
                pv,
                s.as_ref(),
                cnote,
            );
        }
    }
    // static plume
    if let Some(l) = pa.static_level {
        for s in &a.static_plume {
            let kind = serde_json::to_value(s.plume).expect("serialises");
            r.add(
                "3.2.2, Fig. 10",
                &format!(
                    "static {} plume: isoline level followed",
                    kind.as_str().unwrap_or("")
                ),
                l,
                Some(format!("~{}", short(l))),
                s.pool_level_median,
                Tol::Rel(0.5),
                "median over 50 plume-box runs of each run's median reading while following",
            );
        }
    }
    // identification
    let isec = match kind {
        PresetKind::Low => "3.3, Fig. 15",
        PresetKind::High => "4.2.3, Fig. 24",
    };
    r.add(isec, "o4 lower within 6 m than farther away: mean o4 outside - inside", 0.0, Some("> 0 (o4 low at the source)".into()), a.o4_pool.mean_gap, Tol::Above(0.0), "pooled steps of the pool of successes; our robots may learn either sign (I/H does not care)");
    let rsec = match kind {
        PresetKind::Low => "3.3",
        PresetKind::High => "4.2.3",
    };
    r.spread(
        rsec,
        "I/H of the replacement test's run",
        pa.replace_normal,
        Some(&a.typical.pool_mi_norm),
        "per run of the pool of successes",
    );
    let rp = &a.replace_pool;
    let rnote = format!("mean over the pool's {} runs, shadow network", rp.runs);
    r.add(
        rsec,
        "I/H with s1 = -1 where s1 < 1.5",
        pa.replace_s1_baseline,
        None,
        rp.mi(Some(PaperTest::S1Baseline)),
        Tol::Abs(0.1),
        &rnote,
    );
    r.add(
        rsec,
        "I/H with s2 = -1",
        pa.replace_s2_low,
        None,
        rp.mi(Some(PaperTest::S2Low)),
        Tol::Abs(0.1),
        &rnote,
    );
    if let Some(wd) = pa.replace_wind_delayed {
        let ratio = rp
            .mi(Some(PaperTest::WindDelayed))
            .zip(rp.mi(None))
            .and_then(|(x, n)| (n > 0.0).then_some(x / n));
        r.add(
            rsec,
            "I/H with s3, s4 delayed 500 s after 700 s, relative to normal",
            wd / pa.replace_normal,
            Some(format!("{} / {}", short(wd), short(pa.replace_normal))),
            ratio,
            Tol::Abs(0.2),
            &rnote,
        );
    }
    if let Some(d) = pa.interval_s1_s2_s {
        for t in [PaperTest::S1Baseline, PaperTest::S2Low] {
            r.add(
                rsec,
                &format!("shortest replacement of {} that moves o4 (s)", t.name()),
                d,
                Some(format!("> {}", short(d))),
                a.interval_pool_s(t).map(|x| x as f64),
                Tol::Factor(2.0),
                "pool: the shortest D from which on >= half the onsets flip o4",
            );
        }
    }
    if let Some(d) = pa.interval_wind_s {
        r.add(
            rsec,
            &format!("a {} s wind replacement has an effect: fraction of onsets it flips", short(d)),
            d,
            Some(format!("{} s has an effect", short(d))),
            a.interval_pool_flipped(PaperTest::WindDelayed, d as f32),
            Tol::Above(0.1),
            "pool; s3, s4 from 500 s earlier for 1 s on the shadow copy; an effect: o4 leaves the source state in at least one onset in ten",
        );
    }
    // puffs (the high robot)
    if let (Some(tm), Some(normal)) = (pa.puff_turn_max, a.timed("normal")) {
        let pn = "median over 50 starts, no plume, puffs c = 30 at 200, 350, 380, 456 s";
        r.add(
            "4.2.2, Fig. 20",
            "first puff: largest turn rate in 10 s (rad/s)",
            tm,
            None,
            normal.turn_max_median,
            Tol::Abs(0.15),
            pn,
        );
        if let Some(v) = pa.puff_turn_min {
            r.add(
                "4.2.2, Fig. 20",
                "loops: smallest turn rate (rad/s)",
                v,
                None,
                normal.turn_min_median,
                Tol::Abs(0.1),
                pn,
            );
        }
        if let Some(v) = pa.puff_loops {
            r.add(
                "4.2.2, Fig. 20",
                "loops after the first puff (200-350 s)",
                v,
                None,
                normal.loops_median,
                Tol::Abs(0.75),
                pn,
            );
        }
        if let Some(v) = pa.puff_effect_s {
            r.add(
                "4.2.2, Fig. 20",
                "duration of the first puff's effect (s)",
                v,
                None,
                normal.effect_s_median,
                Tol::Rel(0.4),
                &format!("{pn}; runs whose search resumed before 350 s"),
            );
        }
        let moving = |v: &crate::analysis::suite::TimedNumbers| {
            v.moving_median.map_or(String::new(), |m| {
                format!(
                    "; the robot moves in {:.0}% of the steps (median)",
                    100.0 * m
                )
            })
        };
        if let (Some(cf), Some(n)) = (a.timed("c_f held at 0"), normal.turn_max_median) {
            r.add(
                "4.2.2, Fig. 20",
                "c_f held at 0: first puff's largest turn rate, relative to normal",
                1.0,
                Some("~1 (initial steering intact)".into()),
                cf.turn_max_median
                    .and_then(|x| (n.abs() > 1e-9).then(|| x / n)),
                Tol::Abs(0.3),
                pn,
            );
        }
        if let Some(cf) = a.timed("c_f held at 0") {
            r.add(
                "4.2.2, Fig. 20",
                "c_f held at 0: loops after the first puff",
                0.0,
                Some("~0 (circling removed)".into()),
                cf.loops_median,
                Tol::Below(0.5),
                &format!("{pn}; c_f at its floor from 200 s{}", moving(cf)),
            );
        }
        if let (Some(s2), Some(n)) = (a.timed("s2 clamped to 0"), normal.loops_median) {
            r.add(
                "4.2.2, Fig. 20",
                "s2 clamped to 0: change of the loops",
                0.0,
                Some("negligible".into()),
                s2.loops_median.map(|l| (l - n).abs()),
                Tol::Below(0.5),
                &format!("{pn}; s2 = 0 from 200 s{}", moving(s2)),
            );
        }
        for s in &a.puffs_source {
            r.add(
                "4.2.2, Fig. 21",
                &format!(
                    "artificial source, c = {}: runs still circling it at the end",
                    s.level
                ),
                1.0,
                Some("keeps circling it".into()),
                Some(s.p_circling),
                Tol::Above(0.5),
                &format!(
                    "fraction of 50 starts with a puff in the last 100 s (median final distance {:.1} m)",
                    s.final_distance_median.unwrap_or(f64::NAN)
                ),
            );
        }
    }
    r.0
}

/// How many rows of a check have each verdict.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Counts {
    pub matched: usize,
    pub differs: usize,
    pub missing: usize,
    pub inconsistent: usize,
}

impl Counts {
    /// The rows that count: every row but the paper's inconsistent ones.
    pub fn consistent(&self) -> usize {
        self.matched + self.differs + self.missing
    }

    /// Matched over the consistent rows.
    pub fn share(&self) -> f64 {
        self.matched as f64 / self.consistent().max(1) as f64
    }
}

/// The verdicts of `rows`.
pub fn counts(rows: &[Check]) -> Counts {
    let c = |v| rows.iter().filter(|r| r.verdict == v).count();
    Counts {
        matched: c(Verdict::Matched),
        differs: c(Verdict::Differs),
        missing: c(Verdict::Missing),
        inconsistent: c(Verdict::Inconsistent),
    }
}

/// Tables 1-2 as sets: for each column, our k-th lowest value beside the
/// paper's k-th lowest (k = 1..6), each within the column's tolerance of
/// the rank-paired check; C under both readings of Eq. 12 (ours sorted
/// under each), where the paper's k-th lowest C comes from a row that is
/// consistent under that reading.
pub fn set_checks(kind: PresetKind, o: &Ours) -> Vec<Check> {
    let p = paper(kind);
    let tname = match kind {
        PresetKind::Low => "Table 1",
        PresetKind::High => "Table 2",
    };
    let src = format!("{tname} as sets");
    let implied = implied_concentrations(kind);
    let mut r = Rows(Vec::new());
    let sorted = |mut v: Vec<f64>| {
        v.sort_by(|a, b| a.total_cmp(b));
        v
    };
    let nth = |k: usize| match k {
        0 => "lowest".to_string(),
        k => format!("{} lowest", ordinal(k + 1)),
    };
    // C: the paper's rows sorted by C, with the readings they allow
    let mut pt: Vec<TableRow> = p.table.to_vec();
    pt.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    let ours_c: Vec<Vec<f64>> = Reading::BOTH
        .iter()
        .map(|&rd| sorted(o.evolutions.iter().map(|e| e.cost_under(rd)).collect()))
        .collect();
    for (k, row) in pt.iter().enumerate() {
        let under = (ours_c[0].len() > k).then(|| {
            let oc = &ours_c;
            move |rd: Reading| oc[(rd == Reading::NoBonuses) as usize][k]
        });
        r.cost(
            &src,
            row.cost,
            implied.iter().find(|i| i.robot == row.robot),
            under.as_ref().map(|f| f as &dyn Fn(Reading) -> f64),
            &format!(
                "{} C (the paper's robot {}) against our {} under each reading",
                nth(k),
                row.robot,
                nth(k)
            ),
        );
        if let Some(c) = r.0.last_mut() {
            c.quantity = format!("C mean, {}", nth(k));
        }
    }
    type Col = (
        &'static str,
        fn(&TableRow) -> f64,
        fn(&EvoNumbers) -> f64,
        fn(f64) -> Tol,
    );
    let cols: [Col; 3] = [
        ("d_T mean (m)", |t| t.d_t_mean, |e| e.d_t, dist_tol),
        (
            "P(d_T <= 6 m)",
            |t| t.p_within_6m,
            |e| e.p,
            |_| Tol::Abs(0.05),
        ),
        ("I/H", |t| t.mi_norm_mean, |e| e.mi, |_| Tol::Abs(0.1)),
    ];
    for (name, paper_of, ours_of, tol) in cols {
        let ps = sorted(p.table.iter().map(paper_of).collect());
        let os = sorted(o.evolutions.iter().map(ours_of).collect());
        for (k, &pv) in ps.iter().enumerate() {
            r.add(
                &src,
                &format!("{name}, {}", nth(k)),
                pv,
                None,
                os.get(k).copied(),
                tol(pv),
                &format!("the paper's {} against our {}", nth(k), nth(k)),
            );
        }
    }
    r.0
}

fn ordinal(n: usize) -> String {
    let suffix = match (n % 10, n % 100) {
        (1, 11) | (2, 12) | (3, 13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

/// The check as a Markdown table with a count line.
pub fn markdown(rows: &[Check]) -> String {
    let c = counts(rows);
    let inconsistent = if c.inconsistent > 0 {
        format!(
            "; {} more inconsistent in the paper, left out of the share",
            c.inconsistent
        )
    } else {
        String::new()
    };
    let mut s = format!(
        "{} of {} consistent rows matched ({:.0}%; {} differ, {} missing{inconsistent}).\n\n| source | quantity | paper | ours | tolerance | verdict | ours is |\n|---|---|---|---|---|---|---|\n",
        c.matched,
        c.consistent(),
        100.0 * c.share(),
        c.differs,
        c.missing,
    );
    for r in rows {
        let ours = r.ours.map_or("-".into(), |v| {
            if v.abs() >= 100.0 || v == v.round() {
                format!("{v:.1}")
            } else if v.abs() >= 0.01 || v == 0.0 {
                format!("{v:.3}")
            } else {
                format!("{v:.4}")
            }
        });
        let v = match (r.verdict, &r.reading) {
            (Verdict::Matched, Some(rd)) => format!("matched ({rd})"),
            (Verdict::Matched, None) => "matched".into(),
            (Verdict::Differs, Some(rd)) => format!("**differs** ({rd})"),
            (Verdict::Differs, None) => "**differs**".into(),
            (Verdict::Missing, _) => "missing".into(),
            (Verdict::Inconsistent, _) => "inconsistent in the paper".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {ours} | {} | {v} | {} |",
            r.source, r.quantity, r.paper, r.tolerance, r.note
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerances_decide_as_described() {
        assert!(Tol::Abs(0.05).holds(0.974, 0.93));
        assert!(!Tol::Abs(0.05).holds(0.974, 0.92));
        assert!(Tol::Rel(0.25).holds(-289.0, -350.0));
        assert!(!Tol::Rel(0.25).holds(-289.0, -449.0));
        assert!(Tol::Below(0.001).holds(0.001, 0.0001));
        assert!(!Tol::Below(0.001).holds(0.001, 0.001));
        assert!(Tol::Factor(2.0).holds(13.8, 27.0) && !Tol::Factor(2.0).holds(13.8, 6.0));
        assert!(Tol::PaperIn(100.0, 300.0).holds(117.0, 250.0));
        assert!(!Tol::PaperIn(150.0, 300.0).holds(117.0, 117.0));
        assert_eq!(Tol::Rel(0.25).describe(), "+-25%");
        assert_eq!(Tol::Below(0.001).describe(), "< 0.001");
    }

    #[test]
    fn tables_are_compared_by_rank_and_missing_numbers_say_so() {
        let evo = |e: u32, cost: f64, p: f64| EvoNumbers {
            evolution: e,
            cost,
            cost_no_bonuses: cost + 50.0 + 50.0 * p,
            cost_std: 70.0,
            d_t: 2.5,
            d_t_std: 8.0,
            p,
            mi: 0.7,
            mi_std: 0.15,
        };
        let d = Distances {
            d_t_mean: 1.6,
            d_t_std: 2.5,
            p_within_6m: 0.99,
        };
        let ours = Ours {
            // evolution 1 is the best by C: it stands beside robot 2 (-289)
            evolutions: vec![evo(0, -200.0, 0.89), evo(1, -290.0, 0.975)],
            champion: 1,
            plume: d,
            moth_paper_params: d,
            moth_optimised: None,
            fsm_p: Some(0.95),
            p_value: 0.0001,
            sensed_area: None,
            sensed_world: None,
            analyses: None,
        };
        let rows = checks(PresetKind::Low, &ours);
        let first: Vec<&Check> = rows
            .iter()
            .filter(|r| r.source == "Table 1, robot 2")
            .collect();
        assert_eq!(first.len(), 4);
        assert!(first[0].note.contains("our evolution 1"));
        assert_eq!(first[0].verdict, Verdict::Matched);
        // robots of ranks 3-6 have no evolution beside them
        let rank6 = rows
            .iter()
            .find(|r| r.source == "Table 1, robot 3")
            .unwrap();
        assert_eq!(rank6.verdict, Verdict::Missing);
        let boot = rows
            .iter()
            .find(|r| r.quantity.starts_with("bootstrap"))
            .unwrap();
        assert_eq!(boot.paper, "< 0.001");
        assert_eq!(boot.verdict, Verdict::Matched);
        assert!(rows
            .iter()
            .any(|r| r.quantity.starts_with("optimised moth") && r.verdict == Verdict::Missing));
        let md = markdown(&rows);
        assert!(md.contains(
            "| Table 1, robot 2 | C mean | -289 | -290.0 | +-25% | matched (Eq. 12 as printed) |"
        ));
    }

    fn high_ours(evos: Vec<EvoNumbers>) -> Ours<'static> {
        let d = Distances {
            d_t_mean: 5.0,
            d_t_std: 10.0,
            p_within_6m: 0.9,
        };
        Ours {
            evolutions: evos,
            champion: 0,
            plume: d,
            moth_paper_params: d,
            moth_optimised: None,
            fsm_p: None,
            p_value: 0.5,
            sensed_area: None,
            sensed_world: None,
            analyses: None,
        }
    }

    fn evo(e: u32, cost: f64, no_bonuses: f64, d_t: f64, p: f64, mi: f64) -> EvoNumbers {
        EvoNumbers {
            evolution: e,
            cost,
            cost_no_bonuses: no_bonuses,
            cost_std: 60.0,
            d_t,
            d_t_std: 15.0,
            p,
            mi,
            mi_std: 0.1,
        }
    }

    /// A Table 2 row's C is matched under the reading that produces it and
    /// says so; the other rows' C under neither differ, naming both.
    #[test]
    fn costs_are_checked_under_both_readings() {
        // rank 1 (robot 1, C -137): -230 as printed, -140 without the bonuses
        let ours = high_ours(vec![
            evo(0, -230.0, -140.0, 7.0, 0.85, 0.45),
            evo(1, -100.0, -60.0, 10.0, 0.77, 0.0),
        ]);
        let rows = checks(PresetKind::High, &ours);
        let c = |robot: u32| {
            rows.iter()
                .find(|r| r.source == format!("Table 2, robot {robot}") && r.quantity == "C mean")
                .unwrap()
        };
        let r1 = c(1);
        assert_eq!(r1.verdict, Verdict::Matched);
        assert_eq!(r1.reading.as_deref(), Some("without B1, B2"));
        assert_eq!(r1.ours, Some(-140.0));
        assert!(
            r1.note.contains("-230 as printed, -140 without B1, B2"),
            "{}",
            r1.note
        );
        // rank 2 (robot 6, C -71.5): -100 as printed is off by more than 25%, -60 within
        let r6 = c(6);
        assert_eq!(r6.verdict, Verdict::Matched, "{r6:?}");
        assert_eq!(r6.reading.as_deref(), Some("without B1, B2"));
        // rank 3 has no evolution: missing
        assert_eq!(c(2).verdict, Verdict::Missing);
        let n = counts(&rows);
        assert_eq!(n.inconsistent, 0, "every row holds without the bonuses");
        assert!((n.share() - n.matched as f64 / n.consistent() as f64).abs() < 1e-12);
        let md = markdown(&rows);
        assert!(
            md.contains(
                "| Table 2, robot 1 | C mean | -137 | -140.0 | +-25% | matched (without B1, B2) |"
            ),
            "{md}"
        );
    }

    /// A row that neither reading allows is inconsistent, listed and left
    /// out of the share.
    #[test]
    fn inconsistent_rows_leave_the_share() {
        let mut r = Rows(Vec::new());
        let bad = ImpliedConcentration {
            robot: 9,
            passed_all: -20.0,
            passed_ended: -10.0,
            consistent: false,
            no_bonuses: -1.0,
            consistent_no_bonuses: false,
        };
        let f = |_: Reading| -100.0;
        r.cost("Table X, robot 9", -100.0, Some(&bad), Some(&f), "test");
        r.add("x", "P", 0.5, None, Some(0.9), Tol::Abs(0.05), "");
        r.add("x", "P", 0.5, None, Some(0.5), Tol::Abs(0.05), "");
        assert_eq!(r.0[0].verdict, Verdict::Inconsistent);
        let n = counts(&r.0);
        assert_eq!(
            (n.matched, n.differs, n.inconsistent, n.consistent()),
            (1, 1, 1, 2)
        );
        assert_eq!(n.share(), 0.5);
        assert!(markdown(&r.0).contains("1 of 2 consistent rows matched (50%; 1 differ, 0 missing; 1 more inconsistent in the paper"));
    }

    /// As sets: our k-th lowest against the paper's k-th lowest, whatever
    /// the evolutions' order.
    #[test]
    fn tables_as_sets_sort_both_sides() {
        // the paper's Table 2 P sorted: 0.407 0.523 0.706 0.746 0.774 0.843
        let ps = [0.843, 0.774, 0.706, 0.407, 0.746, 0.523];
        let evos = ps
            .iter()
            .enumerate()
            .map(|(k, &p)| evo(k as u32, -50.0 - k as f64, -20.0, 10.0, p + 0.01, 0.1))
            .rev()
            .collect();
        let rows = set_checks(PresetKind::High, &high_ours(evos));
        let p: Vec<&Check> = rows
            .iter()
            .filter(|r| r.quantity.starts_with("P(d_T"))
            .collect();
        assert_eq!(p.len(), 6);
        assert!(p.iter().all(|r| r.verdict == Verdict::Matched), "{p:?}");
        assert_eq!(p[0].quantity, "P(d_T <= 6 m), lowest");
        assert_eq!(p[0].paper, "0.407");
        assert_eq!(p[1].quantity, "P(d_T <= 6 m), 2nd lowest");
        assert_eq!(
            rows.iter()
                .filter(|r| r.quantity.starts_with("C mean"))
                .count(),
            6
        );
        assert_eq!(rows.len(), 24);
    }
}
