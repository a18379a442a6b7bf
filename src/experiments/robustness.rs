//! Robustness over seeds (`gpuevo reproduce --seeds A,B,...`): the paper's
//! whole protocol ([`crate::experiments::reproduce::run`]) once per master seed, each in
//! `DIR/seed-<S>/`, then one table (`DIR/seeds.md`, `seeds.json`,
//! `seeds.csv`): per seed and preset the six evolutions' P, I/H, mean
//! concentration and plume-start P, the champion, its bootstrap p against
//! the optimised moth, the moth and FSM rows; and per preset the spread
//! over seeds beside the targets of a reproduction.
//!
//! The moth's optimisation does not depend on the master seed (it runs
//! with `OPTIMIZE_DEFAULTS.seed` on the training scenarios), so it runs for
//! the first seed only and the later seeds' folders get a copy of its
//! `moth.json` (verified when read, as a finished stage).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::experiments::reproduce::{self, Observer, Opts, PresetReport, Report};
use crate::table::{Num, Table};

/// The folder of seed `s` inside a multi-seed reproduction.
pub fn seed_dir(out: &Path, s: u64) -> PathBuf {
    out.join(format!("seed-{s}"))
}

/// One seed's row of one preset.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SeedRow {
    pub seed: u64,
    pub preset: String,
    /// Per evolution (test scenario, random starts): P(d_T <= 6 m), I/H,
    /// mean concentration, and P from plume starts.
    pub p: Vec<f64>,
    pub mi_norm: Vec<f64>,
    pub c_mean: Vec<f64>,
    pub plume_p: Vec<f64>,
    /// The champion (lowest post-evaluation cost).
    pub champion: u32,
    pub champion_cost: f64,
    pub champion_p: f64,
    pub champion_plume_p: f64,
    pub champion_mi_norm: f64,
    pub champion_c_mean: f64,
    pub p_value_ctrnn_vs_moth: f64,
    pub moth_p: Option<f64>,
    #[serde(rename = "moth_d_T_mean")]
    pub moth_d_t_mean: Option<f64>,
    pub moth_paper_params_p: f64,
    pub fsm_p: Option<f64>,
    /// |circular mean| of the wind angle during plume search (deg): the
    /// world is mirror-symmetric, so its sign is a coin flip per evolution.
    pub wind_angle_abs_deg: Option<f64>,
    /// The paper check: matched rows over the consistent ones (rows the
    /// paper's own numbers cannot satisfy left out), and its share.
    pub paper_check_matched: usize,
    pub paper_check_consistent: usize,
    pub paper_check_share: f64,
}

impl SeedRow {
    fn of(seed: u64, preset: &str, r: &PresetReport) -> SeedRow {
        let champ = r
            .evolutions
            .iter()
            .find(|e| e.evolution == r.best.evolution);
        SeedRow {
            seed,
            preset: preset.to_string(),
            p: r.evolutions.iter().map(|e| e.dist.p_within_6m).collect(),
            mi_norm: r.evolutions.iter().map(|e| e.mi_norm_mean).collect(),
            c_mean: r.evolutions.iter().map(|e| e.c_mean_mean).collect(),
            plume_p: r.evolutions.iter().map(|e| e.plume_p_within_6m).collect(),
            champion: r.best.evolution,
            champion_cost: r.best.cost_mean,
            champion_p: r.best.dist.p_within_6m,
            champion_plume_p: r.best_plume.p_within_6m,
            champion_mi_norm: r.best.mi_norm_mean,
            champion_c_mean: champ.map_or(f64::NAN, |e| e.c_mean_mean),
            p_value_ctrnn_vs_moth: r.p_value_ctrnn_vs_moth,
            moth_p: r.moth.map(|m| m.dist.p_within_6m),
            moth_d_t_mean: r.moth.map(|m| m.dist.d_t_mean),
            moth_paper_params_p: r.moth_paper_params.dist.p_within_6m,
            fsm_p: r.fsm.map(|m| m.dist.p_within_6m),
            wind_angle_abs_deg: r.wind_angle_mean_deg.map(f64::abs),
            paper_check_matched: r.paper_check_matched,
            paper_check_consistent: r.paper_check.len() - r.paper_check_inconsistent,
            paper_check_share: r.paper_check_share,
        }
    }
}

/// One preset over all seeds, beside the targets.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PresetSpread {
    pub preset: String,
    pub seeds: usize,
    pub champion_p_mean: f64,
    pub champion_p_best: f64,
    pub champion_p_worst: f64,
    /// The lowest P of any evolution of any seed.
    pub evolution_p_min: f64,
    /// Evolutions of all seeds with P below 0.3 and below the paper's
    /// worst low evolution (0.889).
    pub evolutions_below_0_3: usize,
    pub evolutions_below_0_889: usize,
    /// Evolutions below 0.5, and at or above the paper's worst high
    /// evolution (0.407).
    pub evolutions_below_0_5: usize,
    pub evolutions_at_least_0_407: usize,
    pub evolutions: usize,
    /// Seeds whose champion beats the optimised moth with p < 0.001.
    pub seeds_p_below_0_001: usize,
    /// Mean over seeds of the number of evolutions with I/H >= 0.3.
    pub mi_at_least_0_3_per_seed: f64,
    /// Seeds whose champion has plume-start P >= random-start P (and by
    /// at least 0.03).
    pub seeds_plume_p_at_least_random: usize,
    pub seeds_plume_p_above_random_0_03: usize,
    /// The paper check's share of consistent rows matched: worst and mean
    /// over seeds.
    pub paper_check_share_worst: f64,
    pub paper_check_share_mean: f64,
    pub champion_c_mean_min: f64,
    pub champion_c_mean_max: f64,
    pub evolution_c_mean_min: f64,
    pub evolution_c_mean_max: f64,
    pub champion_cost_best: f64,
    pub champion_mi_norm_mean: f64,
}

fn spread(preset: &str, rows: &[&SeedRow]) -> PresetSpread {
    let n = rows.len().max(1) as f64;
    let all_p = || rows.iter().flat_map(|r| r.p.iter().copied());
    let all_c = || rows.iter().flat_map(|r| r.c_mean.iter().copied());
    let fold = |it: &mut dyn Iterator<Item = f64>, min: bool| {
        it.fold(
            if min {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            },
            |a, b| {
                if min {
                    a.min(b)
                } else {
                    a.max(b)
                }
            },
        )
    };
    PresetSpread {
        preset: preset.to_string(),
        seeds: rows.len(),
        champion_p_mean: rows.iter().map(|r| r.champion_p).sum::<f64>() / n,
        champion_p_best: fold(&mut rows.iter().map(|r| r.champion_p), false),
        champion_p_worst: fold(&mut rows.iter().map(|r| r.champion_p), true),
        evolution_p_min: fold(&mut all_p(), true),
        evolutions_below_0_3: all_p().filter(|&p| p < 0.3).count(),
        evolutions_below_0_889: all_p().filter(|&p| p < 0.889).count(),
        evolutions_below_0_5: all_p().filter(|&p| p < 0.5).count(),
        evolutions_at_least_0_407: all_p().filter(|&p| p >= 0.407).count(),
        evolutions: all_p().count(),
        seeds_p_below_0_001: rows
            .iter()
            .filter(|r| r.p_value_ctrnn_vs_moth < 0.001)
            .count(),
        mi_at_least_0_3_per_seed: rows
            .iter()
            .map(|r| r.mi_norm.iter().filter(|&&m| m >= 0.3).count() as f64)
            .sum::<f64>()
            / n,
        seeds_plume_p_at_least_random: rows
            .iter()
            .filter(|r| r.champion_plume_p >= r.champion_p)
            .count(),
        seeds_plume_p_above_random_0_03: rows
            .iter()
            .filter(|r| r.champion_plume_p >= r.champion_p + 0.03)
            .count(),
        paper_check_share_worst: fold(&mut rows.iter().map(|r| r.paper_check_share), true),
        paper_check_share_mean: rows.iter().map(|r| r.paper_check_share).sum::<f64>() / n,
        champion_c_mean_min: fold(&mut rows.iter().map(|r| r.champion_c_mean), true),
        champion_c_mean_max: fold(&mut rows.iter().map(|r| r.champion_c_mean), false),
        evolution_c_mean_min: fold(&mut all_c(), true),
        evolution_c_mean_max: fold(&mut all_c(), false),
        champion_cost_best: fold(&mut rows.iter().map(|r| r.champion_cost), true),
        champion_mi_norm_mean: rows.iter().map(|r| r.champion_mi_norm).sum::<f64>() / n,
    }
}

/// `DIR/seeds.json`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SeedsReport {
    pub format: String,
    pub version: u32,
    pub seeds: Vec<u64>,
    pub rows: Vec<SeedRow>,
    pub spread: Vec<PresetSpread>,
    /// Each seed's `report.json` wall time (s).
    pub wall_s: BTreeMap<String, f64>,
}

pub const SEEDS_FORMAT: &str = "gpuevo-seeds";
pub const SEEDS_VERSION: u32 = 1;

/// Runs (or continues) the reproduction `o` for every seed of `seeds`
/// (`o.seed` is ignored) and writes the table; returns it and its Markdown.
pub fn run(
    o: &Opts,
    seeds: &[u64],
    stop: &AtomicBool,
    obs: &mut dyn Observer,
) -> Result<(SeedsReport, String)> {
    if seeds.is_empty() {
        return Err(Error::Input("--seeds names no seed".into()));
    }
    let mut uniq = seeds.to_vec();
    uniq.sort_unstable();
    uniq.dedup();
    if uniq.len() != seeds.len() {
        return Err(Error::Input(format!(
            "--seeds names a seed twice: {seeds:?}"
        )));
    }
    crate::io::check_dir_writable(&o.out)?;
    let mut reports: Vec<(u64, Report)> = Vec::new();
    for (i, &s) in seeds.iter().enumerate() {
        obs.stage(&format!("=== seed {s} ({} of {})", i + 1, seeds.len()));
        let dir = seed_dir(&o.out, s);
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        // the moth does not depend on the seed: reuse the first seed's
        if let Some(&first) = seeds.first().filter(|&&f| f != s) {
            for p in &o.presets {
                let from = seed_dir(&o.out, first).join(p.name()).join("moth.json");
                let to_dir = dir.join(p.name());
                let to = to_dir.join("moth.json");
                if from.exists() && !to.exists() {
                    std::fs::create_dir_all(&to_dir).map_err(|e| Error::io(&to_dir, e))?;
                    let bytes = std::fs::read(&from).map_err(|e| Error::io(&from, e))?;
                    crate::io::write_atomic(&to, &bytes)?;
                }
            }
        }
        let so = Opts {
            seed: s,
            out: dir,
            ..o.clone()
        };
        let (rep, _) = reproduce::run(&so, stop, obs)?;
        reports.push((s, rep));
    }
    let mut rows = Vec::new();
    for (s, rep) in &reports {
        for (name, r) in &rep.presets {
            rows.push(SeedRow::of(*s, name, r));
        }
    }
    let spread: Vec<PresetSpread> = o
        .presets
        .iter()
        .map(|p| {
            let rs: Vec<&SeedRow> = rows.iter().filter(|r| r.preset == p.name()).collect();
            spread(p.name(), &rs)
        })
        .collect();
    let report = SeedsReport {
        format: SEEDS_FORMAT.into(),
        version: SEEDS_VERSION,
        seeds: seeds.to_vec(),
        rows,
        spread,
        wall_s: reports
            .iter()
            .map(|(s, r)| (s.to_string(), r.wall_s))
            .collect(),
    };
    let md = markdown(&report);
    let doc = serde_json::to_string_pretty(&report).expect("the table serialises");
    crate::io::write_atomic(&o.out.join("seeds.json"), format!("{doc}\n").as_bytes())?;
    crate::io::write_atomic(&o.out.join("seeds.md"), md.as_bytes())?;
    crate::io::write_atomic(&o.out.join("seeds.csv"), csv(&report).as_bytes())?;
    Ok((report, md))
}

fn list(v: &[f64], digits: usize) -> String {
    v.iter()
        .map(|x| format!("{x:.digits$}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The table as Markdown: one section per preset, a row per seed, then the
/// spread over seeds.
pub fn markdown(r: &SeedsReport) -> String {
    let mut s = String::from("# gpuevo reproduce over several seeds\n\n");
    let _ = writeln!(
        s,
        "Seeds {}; every number on the preset's test scenario (random starts unless named plume); \
         `c` is the mean reading over a run; the champion is the evolution with the lowest \
         post-evaluation cost; p is the single-sided bootstrap of the champion against the \
         optimised moth from plume starts. Each seed's full report is in `seed-<S>/report.md`.",
        r.seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    );
    for sp in &r.spread {
        let _ = write!(
            s,
            "\n## Preset {}\n\n{}",
            sp.preset,
            seeds_table(r.rows.iter().filter(|w| w.preset == sp.preset)).markdown()
        );
        let _ = write!(
            s,
            "\nOver {} seeds: champion P mean {:.3} (best {:.3}, worst {:.3}); lowest P of any of the {} evolutions {:.3} \
             ({} below 0.3, {} below 0.5, {} below 0.889, {} at or above 0.407); champion beats the optimised moth with \
             p < 0.001 on {} of {} seeds; evolutions with I/H >= 0.3: {:.2} per seed; champion's plume-start P >= \
             random-start P on {} of {} seeds (by >= 0.03 on {}); champion c {:.1}-{:.1} (every evolution {:.1}-{:.1}); \
             best champion C {:.1}; champion I/H mean {:.3}; paper check {:.0}% of the consistent rows matched on the \
             worst seed ({:.0}% on average).\n",
            sp.seeds,
            sp.champion_p_mean,
            sp.champion_p_best,
            sp.champion_p_worst,
            sp.evolutions,
            sp.evolution_p_min,
            sp.evolutions_below_0_3,
            sp.evolutions_below_0_5,
            sp.evolutions_below_0_889,
            sp.evolutions_at_least_0_407,
            sp.seeds_p_below_0_001,
            sp.seeds,
            sp.mi_at_least_0_3_per_seed,
            sp.seeds_plume_p_at_least_random,
            sp.seeds,
            sp.seeds_plume_p_above_random_0_03,
            sp.champion_c_mean_min,
            sp.champion_c_mean_max,
            sp.evolution_c_mean_min,
            sp.evolution_c_mean_max,
            sp.champion_cost_best,
            sp.champion_mi_norm_mean,
            100.0 * sp.paper_check_share_worst,
            100.0 * sp.paper_check_share_mean,
        );
    }
    s
}

/// A preset's rows of the Markdown table, one per seed.
fn seeds_table<'a>(rows: impl Iterator<Item = &'a SeedRow>) -> Table {
    let (f1, f3) = (Num::Fixed(1), Num::Fixed(3));
    let mut t = Table::new([
        ("seed", Num::Plain),
        ("six P", Num::Plain),
        ("six I/H", Num::Plain),
        ("six c", Num::Plain),
        ("six P, plume starts", Num::Plain),
        ("champion", Num::Plain),
        ("C", f1),
        ("P", f3),
        ("P plume", f3),
        ("c", f1),
        ("I/H", f3),
        ("p vs moth", Num::PFlagged),
        ("moth P (d_T)", Num::Plain),
        ("moth, paper's parameters: P", f3),
        ("FSM P", f3),
        ("\\|wind angle\\|", f1),
        ("paper check matched", Num::Plain),
    ]);
    for w in rows {
        t.push(vec![
            w.seed.into(),
            list(&w.p, 3).into(),
            list(&w.mi_norm, 3).into(),
            list(&w.c_mean, 0).into(),
            list(&w.plume_p, 3).into(),
            w.champion.into(),
            w.champion_cost.into(),
            w.champion_p.into(),
            w.champion_plume_p.into(),
            w.champion_c_mean.into(),
            w.champion_mi_norm.into(),
            w.p_value_ctrnn_vs_moth.into(),
            format!(
                "{} ({})",
                f3.opt(w.moth_p.filter(|v| v.is_finite())),
                Num::Fixed(2).opt(w.moth_d_t_mean.filter(|v| v.is_finite()))
            )
            .into(),
            w.moth_paper_params_p.into(),
            w.fsm_p.filter(|v| v.is_finite()).into(),
            w.wind_angle_abs_deg.filter(|v| v.is_finite()).into(),
            format!(
                "{} of {} ({:.0}%)",
                w.paper_check_matched,
                w.paper_check_consistent,
                100.0 * w.paper_check_share
            )
            .into(),
        ]);
    }
    t
}

/// One row per seed, preset and evolution, for pandas.
pub fn csv(r: &SeedsReport) -> String {
    let mut t = Table::uniform(
        [
            "seed",
            "preset",
            "evolution",
            "champion",
            "p_within_6m",
            "mi_norm_mean",
            "c_mean_mean",
            "plume_p_within_6m",
            "p_value_ctrnn_vs_moth",
            "moth_p_within_6m",
            "moth_paper_params_p_within_6m",
            "fsm_p_within_6m",
        ],
        Num::Plain,
    );
    for w in &r.rows {
        for e in 0..w.p.len() {
            t.push(vec![
                w.seed.into(),
                w.preset.as_str().into(),
                e.into(),
                (e as u32 == w.champion).into(),
                w.p[e].into(),
                w.mi_norm[e].into(),
                w.c_mean[e].into(),
                w.plume_p[e].into(),
                w.p_value_ctrnn_vs_moth.into(),
                w.moth_p.into(),
                w.moth_paper_params_p.into(),
                w.fsm_p.into(),
            ]);
        }
    }
    t.csv()
}
