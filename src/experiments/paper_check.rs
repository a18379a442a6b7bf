//! The paper check: every quantitative result of the paper (its Tables 1
//! and 2 row by row, the best robot from plume starts, the moth, the FSMs,
//! the bootstrap, the sensed fractions and every number of its analyses in
//! sections 3.2, 3.3 and 4.2), our value beside it, the tolerance used and
//! the verdict (matched / differs / missing). The paper's numbers come from
//! `crate::paper`; ours from a reproduction's report
//! (`experiments::report::PresetReport`), read directly: one short function
//! per section of the paper, each row built from the section's source and
//! note (`Rows::at`).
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

use serde::Serialize;

use crate::analysis::replace::PaperTest;
use crate::analysis::suite::{Numbers, Spread, TimedNumbers};
use crate::config::PresetKind;
use crate::cost::{Distances, Reading};
use crate::paper::{implied_concentrations, paper, ImpliedConcentration, Paper, TableRow};
use crate::table::{short, Num, Table};

pub use super::report::{Check, Verdict};
use super::report::{EvolutionRow, PresetReport};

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

impl EvolutionRow {
    /// C under a reading of Eq. 12: as printed (what evolution minimised)
    /// or without the bonuses B1, B2.
    pub fn cost_under(&self, r: Reading) -> f64 {
        match r {
            Reading::Printed => self.cost_mean,
            Reading::NoBonuses => self.cost_mean - self.balance.passed - self.balance.ended,
        }
    }
}

struct Rows(Vec<Check>);

/// The rows of one place in the paper: they share its source and a note.
struct At<'a> {
    rows: &'a mut Rows,
    source: String,
    note: String,
}

impl Rows {
    /// Rows from `source`, each noted with `note` (what ours is).
    fn at(&mut self, source: impl Into<String>, note: impl Into<String>) -> At<'_> {
        At {
            rows: self,
            source: source.into(),
            note: note.into(),
        }
    }

    fn push(
        &mut self,
        source: &str,
        quantity: &str,
        paper: f64,
        printed: Option<String>,
    ) -> Pending<'_> {
        Pending {
            rows: self,
            source: source.into(),
            quantity: quantity.into(),
            paper,
            printed,
        }
    }
}

/// A row that waits for our value and its tolerance.
struct Pending<'a> {
    rows: &'a mut Rows,
    source: String,
    quantity: String,
    paper: f64,
    printed: Option<String>,
}

impl Pending<'_> {
    fn ours(self, ours: Option<f64>, tol: Tol, note: &str) {
        let ours = ours.filter(|x| x.is_finite());
        let verdict = match ours {
            None => Verdict::Missing,
            Some(o) if tol.holds(self.paper, o) => Verdict::Matched,
            Some(_) => Verdict::Differs,
        };
        self.rows.0.push(Check {
            source: self.source,
            quantity: self.quantity,
            paper: self.printed.unwrap_or_else(|| short(self.paper)),
            ours,
            tolerance: tol.describe(),
            verdict,
            reading: None,
            note: note.into(),
        });
    }
}

impl At<'_> {
    /// `quantity`: the paper's `paper` against `ours` within `tol`.
    fn num(&mut self, quantity: &str, paper: f64, ours: Option<f64>, tol: Tol) -> &mut Self {
        self.rows
            .push(&self.source, quantity, paper, None)
            .ours(ours, tol, &self.note);
        self
    }

    /// The same, where the paper prints its value as `printed`.
    fn printed(
        &mut self,
        quantity: &str,
        paper: f64,
        printed: impl Into<String>,
        ours: Option<f64>,
        tol: Tol,
    ) -> &mut Self {
        self.rows
            .push(&self.source, quantity, paper, Some(printed.into()))
            .ours(ours, tol, &self.note);
        self
    }

    /// `what`'s d_T mean, its standard deviation and P(d_T <= 6 m): the
    /// paper's against ours.
    fn distances(&mut self, what: &str, paper: &Distances, ours: &Distances) -> &mut Self {
        self.num(
            &format!("{what}: d_T mean (m)"),
            paper.d_t_mean,
            Some(ours.d_t_mean),
            dist_tol(paper.d_t_mean),
        )
        .num(
            &format!("{what}: std of d_T (m)"),
            paper.d_t_std,
            Some(ours.d_t_std),
            dist_tol(paper.d_t_std),
        )
        .num(
            &format!("{what}: P(d_T <= 6 m)"),
            paper.p_within_6m,
            Some(ours.p_within_6m),
            Tol::Abs(0.05),
        )
    }

    /// The following rows' note.
    fn note(&mut self, note: impl Into<String>) -> &mut Self {
        self.note = note.into();
        self
    }

    /// A one-run number of the paper against our sample's spread.
    fn spread(&mut self, quantity: &str, paper: f64, s: Option<&Spread>) -> &mut Self {
        match s.and_then(|s| s.q10.zip(s.q90).map(|b| (s, b))) {
            Some((s, (lo, hi))) => {
                let note = format!("{}; ours: the median of {} runs", self.note, s.n);
                self.rows.push(&self.source, quantity, paper, None).ours(
                    s.median,
                    Tol::PaperIn(lo, hi),
                    &note,
                );
            }
            None => {
                self.rows.push(&self.source, quantity, paper, None).ours(
                    None,
                    Tol::PaperIn(f64::NAN, f64::NAN),
                    &self.note,
                );
            }
        }
        self
    }

    /// A Table row's C: ours under each reading of Eq. 12 against the
    /// paper's C (`ours_under(r)`), among the readings under which the
    /// paper's row is consistent (`implied`); `Inconsistent` when it is
    /// under neither.
    fn cost(
        &mut self,
        paper: f64,
        implied: Option<&ImpliedConcentration>,
        ours_under: Option<&dyn Fn(Reading) -> f64>,
    ) -> &mut Self {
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
        self.rows.0.push(Check {
            source: self.source.clone(),
            quantity: "C mean".into(),
            paper: short(paper),
            ours: ours(shown),
            tolerance: tol.describe(),
            verdict,
            reading: Some(reading),
            note: format!("{}{both}{imp}", self.note),
        });
        self
    }
}

fn dist_tol(paper: f64) -> Tol {
    Tol::Abs((0.3 * paper).max(2.0))
}

/// The name of the preset's table in the paper.
fn table_name(kind: PresetKind) -> &'static str {
    match kind {
        PresetKind::Low => "Table 1",
        PresetKind::High => "Table 2",
    }
}

/// What every section reads: the preset, the paper's numbers, ours.
struct Ctx<'a> {
    kind: PresetKind,
    p: Paper,
    r: &'a PresetReport,
}

impl Ctx<'_> {
    fn pick<T>(&self, low: T, high: T) -> T {
        match self.kind {
            PresetKind::Low => low,
            PresetKind::High => high,
        }
    }

    /// The champion's row (the best evolution by post-evaluation cost).
    fn champion(&self) -> Option<&EvolutionRow> {
        let r = self.r;
        let i = r
            .evolutions
            .iter()
            .position(|e| e.evolution == r.best.evolution)
            .unwrap_or(0);
        r.evolutions.get(i)
    }

    fn analyses(&self) -> &Numbers {
        &self.r.analyses
    }
}

/// Every check of preset `kind` on its report `r` (the report's own
/// `paper_check` rows are not read).
pub fn checks(kind: PresetKind, r: &PresetReport) -> Vec<Check> {
    let c = Ctx {
        kind,
        p: paper(kind),
        r,
    };
    let mut rows = Rows(Vec::new());
    let sections: [fn(&Ctx, &mut Rows); 14] = [
        tables_by_rank,
        best_robot,
        strategies,
        sensed,
        typical_run,
        plume_search,
        gradient,
        grid_maps,
        correlations,
        static_plume,
        identification,
        replacements,
        intervals,
        puffs,
    ];
    for section in sections {
        section(&c, &mut rows);
    }
    rows.0
}

/// Tables 1-2 by rank of C: the paper's row of rank k beside our
/// evolution of rank k.
fn tables_by_rank(c: &Ctx, rows: &mut Rows) {
    let mut pt: Vec<TableRow> = c.p.table.to_vec();
    pt.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    let mut ev: Vec<&EvolutionRow> = c.r.evolutions.iter().collect();
    ev.sort_by(|a, b| a.cost_mean.total_cmp(&b.cost_mean));
    let implied = implied_concentrations(c.kind);
    for (k, row) in pt.iter().enumerate() {
        let e = ev.get(k).copied();
        let note = e.map_or("no evolution of this rank".into(), |e| {
            format!("rank {} by C: our evolution {}", k + 1, e.evolution)
        });
        let under = e.map(|e| move |rd| e.cost_under(rd));
        rows.at(format!("{}, robot {}", table_name(c.kind), row.robot), note)
            .cost(
                row.cost,
                implied.iter().find(|i| i.robot == row.robot),
                under.as_ref().map(|f| f as &dyn Fn(Reading) -> f64),
            )
            .num(
                "d_T mean (m)",
                row.d_t_mean,
                e.map(|e| e.dist.d_t_mean),
                dist_tol(row.d_t_mean),
            )
            .num(
                "P(d_T <= 6 m)",
                row.p_within_6m,
                e.map(|e| e.dist.p_within_6m),
                Tol::Abs(0.05),
            )
            .num(
                "I/H",
                row.mi_norm_mean,
                e.map(|e| e.mi_norm_mean),
                Tol::Abs(0.1),
            );
    }
}

/// The best robot's spreads over its test runs.
fn best_robot(c: &Ctx, rows: &mut Rows) {
    let p = &c.p;
    let best = c.champion();
    let paper_best = p.table.iter().find(|t| t.cost == p.cost);
    rows.at(
        format!("{}, best robot", table_name(c.kind)),
        "our champion (best post-evaluation cost)",
    )
    .num(
        "std of C",
        paper_best.map_or(f64::NAN, |t| t.cost_std),
        best.map(|b| b.cost_std),
        Tol::Rel(0.5),
    )
    .num(
        "std of d_T (m)",
        p.random.d_t_std,
        best.map(|b| b.dist.d_t_std),
        dist_tol(p.random.d_t_std),
    )
    .num(
        "std of I/H",
        paper_best.map_or(f64::NAN, |t| t.mi_norm_std),
        best.map(|b| b.mi_norm_std),
        Tol::Abs(0.1),
    );
}

/// The best robot from plume starts, the moth (the paper's parameters and
/// ours), the bootstrap and the FSM.
fn strategies(c: &Ctx, rows: &mut Rows) {
    let (p, r) = (&c.p, c.r);
    let (pl, mp) = (&r.best_plume, &r.moth_paper_params.dist);
    let opt = r.moth.map(|m| m.dist);
    let sec = c.pick("3.1", "4.2");
    rows.at(sec, "our champion from the plume box x 40-60, y 25-55")
        .distances("best robot from plume starts", &p.plume, pl)
        .note("the paper's moth parameters on our plume, plume starts")
        .distances("moth", &p.moth, mp)
        .note("the moth optimised by our GA on our plume, plume starts")
        .num(
            "optimised moth: d_T mean (m)",
            p.moth.d_t_mean,
            opt.map(|m| m.d_t_mean),
            dist_tol(p.moth.d_t_mean),
        )
        .num(
            "optimised moth: P(d_T <= 6 m)",
            p.moth.p_within_6m,
            opt.map(|m| m.p_within_6m),
            Tol::Abs(0.05),
        )
        .note("single-sided bootstrap, 10 000 resamples, plume starts")
        .printed(
            "bootstrap p (best robot closer than the optimised moth)",
            p.p_value_below,
            format!("< {}", short(p.p_value_below)),
            Some(r.p_value_ctrnn_vs_moth),
            Tol::Below(p.p_value_below),
        );
    let (fsec, fname) = c.pick(
        ("3.2.2, Fig. 11", "FSM-low"),
        ("4.2.2, Fig. 22", "FSM-high"),
    );
    rows.at(fsec, "random starts, R = 1000").num(
        &format!("{fname}: P(d_T <= 6 m)"),
        p.fsm_p_within_6m,
        r.fsm.map(|f| f.dist.p_within_6m),
        Tol::Abs(0.05),
    );
}

/// The sensed fractions of the test scenario, and (high) how many
/// evolutions identify the source.
fn sensed(c: &Ctx, rows: &mut Rows) {
    let (p, r) = (&c.p, c.r);
    let f = p.analyses.sensed_fraction;
    rows.at(
        c.pick("3", "4, Fig. 16"),
        "test scenario, 80 x 80 m plume area",
    )
    .num(
        "sensed fraction of the environment (plume area)",
        f,
        Some(r.sensed_fraction),
        Tol::Rel(0.3),
    )
    .note("test scenario, 120 x 120 m world (the SPEC's reading of the paper's denominator)")
    .num(
        "sensed fraction of the environment (world incl. border)",
        f,
        Some(r.sensed_fraction_world),
        Tol::Rel(0.3),
    );
    if c.kind == PresetKind::High {
        let good = r
            .evolutions
            .iter()
            .filter(|e| e.mi_norm_mean >= 0.3)
            .count() as f64;
        rows.at("4.1", "Table 2: robots 1 and 6 (I/H 0.439, 0.308)")
            .num(
                "evolutions (of six) with good identification (I/H >= 0.3)",
                p.analyses.good_identifiers.map_or(f64::NAN, |g| g as f64),
                Some(good),
                Tol::Abs(1.0),
            );
    }
}

/// The typical run's times against the pool of successful runs.
fn typical_run(c: &Ctx, rows: &mut Rows) {
    let (pa, a) = (c.p.analyses, c.analyses());
    let (fig, first) = c.pick(("Fig. 6", "3.1"), ("Fig. 17", "4.1"));
    let mut at = rows.at(format!("{first}, {fig}"), "pool of successful runs");
    at.spread(
        "typical run: first odor (s)",
        pa.typical_first_odor_s,
        Some(&a.typical.pool_first_odor_s),
    );
    if let Some(t) = pa.typical_first_near_s {
        at.spread(
            "typical run: first within 6 m (s)",
            t,
            Some(&a.typical.pool_first_near_s),
        );
    }
}

/// Plume search: the wind angle without odor.
fn plume_search(c: &Ctx, rows: &mut Rows) {
    let (p, a) = (&c.p, c.analyses());
    let wn = "the champion, 10 runs without odor, t > 200 s";
    let sd = p.analyses.wind_angle_sd_deg;
    rows.at(c.pick("3.2.1, Fig. 8", "4.2.1"), wn)
        .num(
            "wind angle while searching: circular mean (deg)",
            p.wind_angle_deg,
            a.wind_angle_mean_deg,
            Tol::Abs(15.0),
        )
        .note(format!("{wn} (the side of the wind left free)"))
        .num(
            "wind angle while searching: |circular mean| (deg)",
            p.wind_angle_deg.abs(),
            a.wind_angle_mean_deg.map(f64::abs),
            Tol::Abs(15.0),
        )
        .note(wn)
        .num(
            "wind angle while searching: standard deviation (deg)",
            sd,
            a.wind_angle_std_deg,
            Tol::Abs((0.5 * sd).max(5.0)),
        );
}

/// The heading against the concentration gradient.
fn gradient(c: &Ctx, rows: &mut Rows) {
    let a = c.analyses();
    match c.p.analyses.gradient_peak_deg {
        Some((lo, hi)) => {
            let t = Tol::Within(lo - 5.0, hi + 5.0);
            let range = format!("~{}-{}", short(lo), short(hi));
            rows.at(
                "3.2.2, Fig. 9",
                "30 runs; the centre of the fullest 10 deg bin (range +- half a bin)",
            )
            .printed(
                "heading vs gradient: peak of |psi_c| (deg), steps in odor",
                0.5 * (lo + hi),
                range.clone(),
                a.gradient_in_odor.peak_abs_deg,
                t,
            )
            .note("30 runs, every step at v > 0.01 m/s with a gradient")
            .printed(
                "heading vs gradient: peak of |psi_c| (deg), entire run",
                0.5 * (lo + hi),
                range,
                a.gradient_entire_run.peak_abs_deg,
                t,
            );
        }
        None => {
            rows.at("4.2.2, Fig. 19", "30 runs; R of psi_c (0: uniform)")
                .printed(
                    "heading vs gradient over the entire run: resultant length R",
                    0.0,
                    "close to uniform",
                    a.gradient_entire_run.resultant_length,
                    Tol::Below(0.15),
                );
        }
    }
}

/// The generalisation maps on the toroid and in an infinite world.
fn grid_maps(c: &Ctx, rows: &mut Rows) {
    let (pa, a) = (c.p.analyses, c.analyses());
    let gt = &a.grid_toroid;
    let runs = (gt.ends + gt.passes_only + gt.never) as f64;
    let mut at = rows.at(
        c.pick("3.1, Fig. 7", "4.1, Fig. 18"),
        "one start per 1 m cell, random headings",
    );
    if let Some(f) = pa.grid_toroid_failures {
        at.printed(
            "grid, toroid: fraction of the 6400 starts that end at the source",
            1.0 - f as f64 / 6400.0,
            format!("all but {f} of 6400"),
            Some(gt.ends as f64 / runs.max(1.0)),
            Tol::Abs(0.05),
        );
    }
    at.note("one start per 1 m cell").num(
        "grid, toroid: largest d_T (m)",
        pa.grid_toroid_d_t_max,
        Some(gt.d_t_max),
        Tol::Factor(2.0),
    );
    if let Some(m) = pa.grid_infinite_d_t_max {
        at.note("one start per 1 m cell, one plume, no wrap").num(
            "grid, infinite world: largest d_T (m)",
            m,
            Some(a.grid_infinite.d_t_max),
            Tol::Factor(2.0),
        );
    }
}

/// The correlations of inputs and outputs against the pool's spread.
fn correlations(c: &Ctx, rows: &mut Rows) {
    let (p, a) = (&c.p, c.analyses());
    let Some(cs) = p.analyses.correlations else {
        return;
    };
    let mirrored = a
        .wind_angle_mean_deg
        .is_some_and(|m| m.signum() != p.wind_angle_deg.signum());
    let cnote = if mirrored {
        "Pearson r over a run's steps, per run of the pool; our champion searches with upwind \
         on the other side (a mirror image of the paper's: o1 and o2 swap roles)"
    } else {
        "Pearson r over a run's steps, per run of the pool"
    };
    let mut at = rows.at("3.2.2", cnote);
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
        at.spread(&format!("r(s{}, o{})", i + 1, j + 1), pv, s.as_ref());
    }
}

/// The isoline level followed on a static plume.
fn static_plume(c: &Ctx, rows: &mut Rows) {
    let Some(l) = c.p.analyses.static_level else {
        return;
    };
    let mut at = rows.at(
        "3.2.2, Fig. 10",
        "median over 50 plume-box runs of each run's median reading while following",
    );
    for s in &c.analyses().static_plume {
        let kind = serde_json::to_value(s.plume).expect("serialises");
        at.printed(
            &format!(
                "static {} plume: isoline level followed",
                kind.as_str().unwrap_or("")
            ),
            l,
            format!("~{}", short(l)),
            s.pool_level_median,
            Tol::Rel(0.5),
        );
    }
}

/// o4 at the source.
fn identification(c: &Ctx, rows: &mut Rows) {
    rows.at(
        c.pick("3.3, Fig. 15", "4.2.3, Fig. 24"),
        "pooled steps of the pool of successes; our robots may learn either sign (I/H does not care)",
    )
    .printed(
        "o4 lower within 6 m than farther away: mean o4 outside - inside",
        0.0,
        "> 0 (o4 low at the source)",
        c.analyses().o4_pool.mean_gap,
        Tol::Above(0.0),
    );
}

/// The paper's replacements of inputs on the shadow network.
fn replacements(c: &Ctx, rows: &mut Rows) {
    let (pa, a) = (c.p.analyses, c.analyses());
    let rp = &a.replace_pool;
    let mut at = rows.at(c.pick("3.3", "4.2.3"), "per run of the pool of successes");
    at.spread(
        "I/H of the replacement test's run",
        pa.replace_normal,
        Some(&a.typical.pool_mi_norm),
    )
    .note(format!(
        "mean over the pool's {} runs, shadow network",
        rp.runs
    ))
    .num(
        "I/H with s1 = -1 where s1 < 1.5",
        pa.replace_s1_baseline,
        rp.mi(Some(PaperTest::S1Baseline)),
        Tol::Abs(0.1),
    )
    .num(
        "I/H with s2 = -1",
        pa.replace_s2_low,
        rp.mi(Some(PaperTest::S2Low)),
        Tol::Abs(0.1),
    );
    if let Some(wd) = pa.replace_wind_delayed {
        let ratio = rp
            .mi(Some(PaperTest::WindDelayed))
            .zip(rp.mi(None))
            .and_then(|(x, n)| (n > 0.0).then_some(x / n));
        at.printed(
            "I/H with s3, s4 delayed 500 s after 700 s, relative to normal",
            wd / pa.replace_normal,
            format!("{} / {}", short(wd), short(pa.replace_normal)),
            ratio,
            Tol::Abs(0.2),
        );
    }
}

/// The replacements for an interval only.
fn intervals(c: &Ctx, rows: &mut Rows) {
    let (pa, a) = (c.p.analyses, c.analyses());
    let mut at = rows.at(
        c.pick("3.3", "4.2.3"),
        "pool: the shortest D from which on >= half the onsets flip o4",
    );
    if let Some(d) = pa.interval_s1_s2_s {
        for t in [PaperTest::S1Baseline, PaperTest::S2Low] {
            at.printed(
                &format!("shortest replacement of {} that moves o4 (s)", t.name()),
                d,
                format!("> {}", short(d)),
                a.interval_pool_s(t).map(|x| x as f64),
                Tol::Factor(2.0),
            );
        }
    }
    if let Some(d) = pa.interval_wind_s {
        at.note(
            "pool; s3, s4 from 500 s earlier for 1 s on the shadow copy; an effect: o4 leaves the \
             source state in at least one onset in ten",
        )
        .printed(
            &format!(
                "a {} s wind replacement has an effect: fraction of onsets it flips",
                short(d)
            ),
            d,
            format!("{} s has an effect", short(d)),
            a.interval_pool_flipped(PaperTest::WindDelayed, d as f32),
            Tol::Above(0.1),
        );
    }
}

/// The high robot's answers to artificial puffs (Figs. 20-21).
fn puffs(c: &Ctx, rows: &mut Rows) {
    let (pa, a) = (c.p.analyses, c.analyses());
    let (Some(tm), Some(normal)) = (pa.puff_turn_max, a.timed("normal")) else {
        return;
    };
    let pn = "median over 50 starts, no plume, puffs c = 30 at 200, 350, 380, 456 s";
    let mut at = rows.at("4.2.2, Fig. 20", pn);
    at.num(
        "first puff: largest turn rate in 10 s (rad/s)",
        tm,
        normal.turn_max_median,
        Tol::Abs(0.15),
    );
    if let Some(v) = pa.puff_turn_min {
        at.num(
            "loops: smallest turn rate (rad/s)",
            v,
            normal.turn_min_median,
            Tol::Abs(0.1),
        );
    }
    if let Some(v) = pa.puff_loops {
        at.num(
            "loops after the first puff (200-350 s)",
            v,
            normal.loops_median,
            Tol::Abs(0.75),
        );
    }
    if let Some(v) = pa.puff_effect_s {
        at.note(format!("{pn}; runs whose search resumed before 350 s"))
            .num(
                "duration of the first puff's effect (s)",
                v,
                normal.effect_s_median,
                Tol::Rel(0.4),
            )
            .note(pn);
    }
    puff_knockouts(a, normal, pn, &mut at);
    let mut at = rows.at("4.2.2, Fig. 21", "");
    for s in &a.puffs_source {
        at.note(format!(
            "fraction of 50 starts with a puff in the last 100 s (median final distance {:.1} m)",
            s.final_distance_median.unwrap_or(f64::NAN)
        ))
        .printed(
            &format!(
                "artificial source, c = {}: runs still circling it at the end",
                s.level
            ),
            1.0,
            "keeps circling it",
            Some(s.p_circling),
            Tol::Above(0.5),
        );
    }
}

/// The timed puffs with c_f held at 0 and with s2 clamped to 0.
fn puff_knockouts(a: &Numbers, normal: &TimedNumbers, pn: &str, at: &mut At) {
    let moving = |v: &TimedNumbers| {
        v.moving_median.map_or(String::new(), |m| {
            format!(
                "; the robot moves in {:.0}% of the steps (median)",
                100.0 * m
            )
        })
    };
    if let (Some(cf), Some(n)) = (a.timed("c_f held at 0"), normal.turn_max_median) {
        at.printed(
            "c_f held at 0: first puff's largest turn rate, relative to normal",
            1.0,
            "~1 (initial steering intact)",
            cf.turn_max_median
                .and_then(|x| (n.abs() > 1e-9).then(|| x / n)),
            Tol::Abs(0.3),
        );
    }
    if let Some(cf) = a.timed("c_f held at 0") {
        at.note(format!("{pn}; c_f at its floor from 200 s{}", moving(cf)))
            .printed(
                "c_f held at 0: loops after the first puff",
                0.0,
                "~0 (circling removed)",
                cf.loops_median,
                Tol::Below(0.5),
            )
            .note(pn);
    }
    if let (Some(s2), Some(n)) = (a.timed("s2 clamped to 0"), normal.loops_median) {
        at.note(format!("{pn}; s2 = 0 from 200 s{}", moving(s2)))
            .printed(
                "s2 clamped to 0: change of the loops",
                0.0,
                "negligible",
                s2.loops_median.map(|l| (l - n).abs()),
                Tol::Below(0.5),
            )
            .note(pn);
    }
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
pub fn set_checks(kind: PresetKind, r: &PresetReport) -> Vec<Check> {
    let p = paper(kind);
    let src = format!("{} as sets", table_name(kind));
    let mut rows = Rows(Vec::new());
    set_costs(kind, r, &src, &mut rows);
    type Col = (
        &'static str,
        fn(&TableRow) -> f64,
        fn(&EvolutionRow) -> f64,
        fn(f64) -> Tol,
    );
    let cols: [Col; 3] = [
        (
            "d_T mean (m)",
            |t| t.d_t_mean,
            |e| e.dist.d_t_mean,
            dist_tol,
        ),
        (
            "P(d_T <= 6 m)",
            |t| t.p_within_6m,
            |e| e.dist.p_within_6m,
            |_| Tol::Abs(0.05),
        ),
        (
            "I/H",
            |t| t.mi_norm_mean,
            |e| e.mi_norm_mean,
            |_| Tol::Abs(0.1),
        ),
    ];
    for (name, paper_of, ours_of, tol) in cols {
        let ps = sorted(p.table.iter().map(paper_of).collect());
        let os = sorted(r.evolutions.iter().map(ours_of).collect());
        for (k, &pv) in ps.iter().enumerate() {
            rows.push(&src, &format!("{name}, {}", nth(k)), pv, None)
                .ours(
                    os.get(k).copied(),
                    tol(pv),
                    &format!("the paper's {} against our {}", nth(k), nth(k)),
                );
        }
    }
    rows.0
}

/// C as sets: the paper's rows sorted by C, with the readings they allow,
/// against ours sorted under each reading.
fn set_costs(kind: PresetKind, r: &PresetReport, src: &str, rows: &mut Rows) {
    let implied = implied_concentrations(kind);
    let mut pt: Vec<TableRow> = paper(kind).table.to_vec();
    pt.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    let ours_c: Vec<Vec<f64>> = Reading::BOTH
        .iter()
        .map(|&rd| sorted(r.evolutions.iter().map(|e| e.cost_under(rd)).collect()))
        .collect();
    for (k, row) in pt.iter().enumerate() {
        let under = (ours_c[0].len() > k).then(|| {
            let oc = &ours_c;
            move |rd: Reading| oc[(rd == Reading::NoBonuses) as usize][k]
        });
        rows.at(
            src,
            format!(
                "{} C (the paper's robot {}) against our {} under each reading",
                nth(k),
                row.robot,
                nth(k)
            ),
        )
        .cost(
            row.cost,
            implied.iter().find(|i| i.robot == row.robot),
            under.as_ref().map(|f| f as &dyn Fn(Reading) -> f64),
        );
        if let Some(c) = rows.0.last_mut() {
            c.quantity = format!("C mean, {}", nth(k));
        }
    }
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(|a, b| a.total_cmp(b));
    v
}

/// `lowest`, `2nd lowest`, ... for rank k (from 0).
fn nth(k: usize) -> String {
    match k {
        0 => "lowest".to_string(),
        k => format!("{} lowest", ordinal(k + 1)),
    }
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

/// A verdict as the report prints it, with its reading.
fn verdict_text(r: &Check) -> String {
    match (r.verdict, &r.reading) {
        (Verdict::Matched, Some(rd)) => format!("matched ({rd})"),
        (Verdict::Matched, None) => "matched".into(),
        (Verdict::Differs, Some(rd)) => format!("**differs** ({rd})"),
        (Verdict::Differs, None) => "**differs**".into(),
        (Verdict::Missing, _) => "missing".into(),
        (Verdict::Inconsistent, _) => "inconsistent in the paper".into(),
    }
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
    let mut t = Table::new([
        ("source", Num::Plain),
        ("quantity", Num::Plain),
        ("paper", Num::Plain),
        ("ours", Num::Adaptive),
        ("tolerance", Num::Plain),
        ("verdict", Num::Plain),
        ("ours is", Num::Plain),
    ]);
    for r in rows {
        t.push(vec![
            r.source.as_str().into(),
            r.quantity.as_str().into(),
            r.paper.as_str().into(),
            r.ours.into(),
            r.tolerance.as_str().into(),
            verdict_text(r).into(),
            r.note.as_str().into(),
        ]);
    }
    format!(
        "{} of {} consistent rows matched ({:.0}%; {} differ, {} missing{inconsistent}).\n\n{}",
        c.matched,
        c.consistent(),
        100.0 * c.share(),
        c.differs,
        c.missing,
        t.markdown()
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::report::Report;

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

    /// A report to change: the golden reproduction's (tests/golden).
    fn fixture(preset: &str) -> PresetReport {
        let r: Report =
            serde_json::from_str(include_str!("../../tests/golden/reproduce/report.json"))
                .expect("the golden report reads back");
        r.presets[preset].clone()
    }

    /// An evolution with C `cost` as printed and `no_bonuses` without B1, B2.
    fn evo(e: u32, cost: f64, no_bonuses: f64, d_t: f64, p: f64, mi: f64) -> EvolutionRow {
        let mut row = fixture("low").evolutions[0];
        row.evolution = e;
        row.cost_mean = cost;
        row.balance.passed = 0.5 * (cost - no_bonuses);
        row.balance.ended = 0.5 * (cost - no_bonuses);
        row.cost_std = 60.0;
        row.dist = Distances {
            d_t_mean: d_t,
            d_t_std: 15.0,
            p_within_6m: p,
        };
        row.mi_norm_mean = mi;
        row.mi_norm_std = 0.1;
        row
    }

    #[test]
    fn tables_are_compared_by_rank_and_missing_numbers_say_so() {
        let mut r = fixture("low");
        // evolution 1 is the best by C: it stands beside robot 2 (-289)
        r.evolutions = vec![
            evo(0, -200.0, -200.0 + 50.0 + 44.5, 2.5, 0.89, 0.7),
            evo(1, -290.0, -290.0 + 50.0 + 48.75, 2.5, 0.975, 0.7),
        ];
        r.best.evolution = 1;
        r.moth = None;
        r.p_value_ctrnn_vs_moth = 0.0001;
        let rows = checks(PresetKind::Low, &r);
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

    /// A Table 2 row's C is matched under the reading that produces it and
    /// says so; the other rows' C under neither differ, naming both.
    #[test]
    fn costs_are_checked_under_both_readings() {
        // rank 1 (robot 1, C -137): -230 as printed, -140 without the bonuses
        let mut r = fixture("high");
        r.evolutions = vec![
            evo(0, -230.0, -140.0, 7.0, 0.85, 0.45),
            evo(1, -100.0, -60.0, 10.0, 0.77, 0.0),
        ];
        let rows = checks(PresetKind::High, &r);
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
        r.at("Table X, robot 9", "test")
            .cost(-100.0, Some(&bad), Some(&f));
        r.at("x", "note")
            .num("P", 0.5, Some(0.9), Tol::Abs(0.05))
            .num("P", 0.5, Some(0.5), Tol::Abs(0.05));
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
        let mut r = fixture("high");
        r.evolutions = ps
            .iter()
            .enumerate()
            .map(|(k, &p)| evo(k as u32, -50.0 - k as f64, -20.0, 10.0, p + 0.01, 0.1))
            .rev()
            .collect();
        let rows = set_checks(PresetKind::High, &r);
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
