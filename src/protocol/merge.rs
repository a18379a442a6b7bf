//! `gpuevo merge`: finished `evolve` run folders (a sweep's job array, or
//! islands beside independent evolutions) into one summary table, one row
//! per run and evolution (island).
//!
//! A run folder is read only when it is finished and intact: its
//! `manifest.json` lists `results.json`, and every file the manifest lists
//! has the recorded size and CRC-32. The outputs (`--out DIR`):
//! `merged.csv` (plain CSV for pandas), `merged.md` (the printed table),
//! `merged.json` (format `gpuevo-merge`, version, the runs with their
//! manifests' CRC-32, the rows) and `manifest.json` (sizes and CRC-32 of
//! the three), each written atomically.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::migration::Migration;
use super::run_dir;
use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::table::{Num, Table};

pub const FORMAT: &str = "gpuevo-merge";
pub const VERSION: u32 = 1;
pub const CSV: &str = "merged.csv";
pub const MARKDOWN: &str = "merged.md";
pub const JSON: &str = "merged.json";

/// One evolution (island) of one run.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Row {
    /// The run folder as given.
    pub run: String,
    pub preset: String,
    /// This evolution's seed (the run's seed + its index).
    pub seed: u64,
    pub evolution: u32,
    /// Evolutions (islands) in the run.
    pub evolutions: u32,
    /// The migration schedule; `None`: independent evolutions.
    pub migration: Option<Migration>,
    pub generations: usize,
    pub pop: usize,
    pub runs: u32,
    pub crn: bool,
    pub champion_generation: u32,
    pub post_cost_mean: f64,
    /// Test scenario, random starts.
    pub test_runs: usize,
    pub cost_mean: f64,
    pub d_t_mean: f64,
    pub d_t_std: f64,
    pub p_within_6m: f64,
    pub mi_norm_mean: f64,
    /// Test scenario, starts inside the plume.
    pub plume_d_t_mean: f64,
    pub plume_p_within_6m: f64,
}

/// A finished, verified run folder.
pub struct Run {
    pub dir: PathBuf,
    /// CRC-32 of its `manifest.json`.
    pub manifest_crc32: String,
    pub rows: Vec<Row>,
}

/// Reads and verifies one finished run folder.
pub fn read_run(dir: &Path) -> Result<Run> {
    let res = run_dir::read_results(dir)?;
    let cfg = run_dir::read_config(dir)?;
    let rpath = dir.join(run_dir::RESULTS_JSON);
    if res.evolutions.len() != cfg.evolutions as usize {
        return Err(Error::format(
            &rpath,
            format!(
                "holds {} evolutions but config.toml has {}",
                res.evolutions.len(),
                cfg.evolutions
            ),
        ));
    }
    let mpath = dir.join(run_dir::MANIFEST);
    let mbytes = std::fs::read(&mpath).map_err(|e| Error::io(&mpath, e))?;
    let shown = dir.display();
    let rows = res
        .evolutions
        .iter()
        .map(|e| Row {
            run: shown.to_string(),
            preset: res.preset.clone(),
            seed: e.seed,
            evolution: e.evolution,
            evolutions: cfg.evolutions,
            migration: cfg.migration,
            generations: res.generations,
            pop: res.pop,
            runs: res.runs,
            crn: cfg.crn,
            champion_generation: e.champion_generation,
            post_cost_mean: e.post_cost_mean,
            test_runs: e.test_random.runs,
            cost_mean: e.test_random.cost_mean,
            d_t_mean: e.test_random.d_t_mean,
            d_t_std: e.test_random.d_t_std,
            p_within_6m: e.test_random.p_within_6m,
            mi_norm_mean: e.test_random.mi_norm_mean,
            plume_d_t_mean: e.test_plume.d_t_mean,
            plume_p_within_6m: e.test_plume.p_within_6m,
        })
        .collect();
    Ok(Run {
        dir: dir.to_path_buf(),
        manifest_crc32: crate::io::crc32_hex(&mbytes),
        rows,
    })
}

/// Reads and verifies the run folders `dirs`; the same folder given twice
/// (by any path) is refused: it would count its evolutions twice.
pub fn read_runs(dirs: &[PathBuf]) -> Result<Vec<Run>> {
    let mut seen: Vec<(PathBuf, &PathBuf)> = Vec::new();
    for d in dirs {
        let canon = std::fs::canonicalize(d).unwrap_or_else(|_| d.clone());
        if let Some((_, first)) = seen.iter().find(|(c, _)| *c == canon) {
            return Err(Error::Input(format!(
                "{} and {} are the same run folder: give each run once (it would count its evolutions twice)",
                first.display(),
                d.display()
            )));
        }
        seen.push((canon, d));
    }
    dirs.iter().map(|d| read_run(d)).collect()
}

/// A CSV field: quoted when it holds a comma, quote or line break.
fn schedule(m: &Option<Migration>) -> (String, String, String) {
    match m {
        Some(m) => (
            m.every.to_string(),
            m.migrants.to_string(),
            m.topology.to_string(),
        ),
        None => (String::new(), String::new(), String::new()),
    }
}

pub const CSV_HEADER: &str = "run,preset,seed,evolution,evolutions,islands,migrate_every,migrants,topology,\
generations,pop,runs,crn,champion_generation,post_cost_mean,test_runs,cost_mean,d_T_mean_m,d_T_std_m,\
p_within_6m,mi_norm_mean,plume_d_T_mean_m,plume_p_within_6m";

/// `merged.csv`: one row per run and evolution; the migration columns are
/// empty for independent evolutions.
pub fn csv(rows: &[Row]) -> String {
    let mut t = Table::uniform(CSV_HEADER.split(','), Num::Plain);
    for r in rows {
        let (every, migrants, topology) = schedule(&r.migration);
        t.push(vec![
            r.run.as_str().into(),
            r.preset.as_str().into(),
            r.seed.into(),
            r.evolution.into(),
            r.evolutions.into(),
            r.migration.is_some().into(),
            every.into(),
            migrants.into(),
            topology.into(),
            r.generations.into(),
            r.pop.into(),
            r.runs.into(),
            r.crn.into(),
            r.champion_generation.into(),
            r.post_cost_mean.into(),
            r.test_runs.into(),
            r.cost_mean.into(),
            r.d_t_mean.into(),
            r.d_t_std.into(),
            r.p_within_6m.into(),
            r.mi_norm_mean.into(),
            r.plume_d_t_mean.into(),
            r.plume_p_within_6m.into(),
        ]);
    }
    t.csv()
}

/// How a row's evolutions ran: `no` (independent) or the archipelago.
fn islands(r: &Row) -> String {
    match &r.migration {
        Some(m) => format!(
            "{} ({}, every {}, {} migrant{})",
            r.evolutions,
            m.topology,
            m.every,
            m.migrants,
            if m.migrants == 1 { "" } else { "s" }
        ),
        None => "no".to_string(),
    }
}

/// The printed table: every row, then per run the best and the mean over
/// its evolutions of P(d_T <= 6 m) and I/H (test scenario, random starts).
pub fn markdown(runs: &[Run]) -> String {
    let f3 = Num::Fixed(3);
    let mut rows = Table::new([
        ("run", Num::Plain),
        ("preset", Num::Plain),
        ("seed", Num::Plain),
        ("evolution", Num::Plain),
        ("islands", Num::Plain),
        ("C mean", Num::Fixed(1)),
        ("d_T", Num::Plain),
        ("P(d_T <= 6 m)", f3),
        ("I/H", f3),
        ("P (plume start)", f3),
    ]);
    for r in runs.iter().flat_map(|run| &run.rows) {
        rows.push(vec![
            r.run.as_str().into(),
            r.preset.as_str().into(),
            r.seed.into(),
            r.evolution.into(),
            islands(r).into(),
            r.cost_mean.into(),
            Num::Fixed(2).pm(r.d_t_mean, r.d_t_std).into(),
            r.p_within_6m.into(),
            r.mi_norm_mean.into(),
            r.plume_p_within_6m.into(),
        ]);
    }
    let mut per_run = Table::new([
        ("run", Num::Plain),
        ("preset", Num::Plain),
        ("evolutions", Num::Plain),
        ("islands", Num::Plain),
        ("best P(d_T <= 6 m)", f3),
        ("mean P", f3),
        ("best I/H", f3),
        ("mean I/H", f3),
    ]);
    for run in runs {
        let Some(first) = run.rows.first() else {
            continue;
        };
        let n = run.rows.len() as f64;
        let best = |f: fn(&Row) -> f64| run.rows.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
        let mean = |f: fn(&Row) -> f64| run.rows.iter().map(f).sum::<f64>() / n;
        per_run.push(vec![
            first.run.as_str().into(),
            first.preset.as_str().into(),
            run.rows.len().into(),
            islands(first).into(),
            best(|r| r.p_within_6m).into(),
            mean(|r| r.p_within_6m).into(),
            best(|r| r.mi_norm_mean).into(),
            mean(|r| r.mi_norm_mean).into(),
        ]);
    }
    format!("{}\n{}", rows.markdown(), per_run.markdown())
}

#[derive(Serialize)]
struct MergedRun<'a> {
    dir: String,
    manifest_crc32: &'a str,
    evolutions: usize,
}

#[derive(Serialize)]
struct Merged<'a> {
    format: &'static str,
    version: u32,
    runs: Vec<MergedRun<'a>>,
    rows: Vec<&'a Row>,
}

/// The files `merge` writes into its folder.
pub const FILES: [&str; 4] = [CSV, MARKDOWN, JSON, run_dir::MANIFEST];

/// Writes the merged table into `out` (created; it may hold only files
/// an earlier merge wrote, which are replaced).
pub fn write(out: &Path, runs: &[Run]) -> Result<()> {
    crate::io::check_dir_writable(out)?;
    for e in std::fs::read_dir(out)
        .map_err(|e| Error::io(out, e))?
        .flatten()
    {
        let name = e.file_name().to_string_lossy().to_string();
        if !FILES.contains(&name.as_str()) && !name.starts_with('.') {
            return Err(Error::Input(format!(
                "{} holds {name}, which gpuevo merge did not write: choose an empty or new --out folder",
                out.display()
            )));
        }
    }
    let rows: Vec<Row> = runs.iter().flat_map(|r| r.rows.iter().cloned()).collect();
    write_atomic(&out.join(CSV), csv(&rows).as_bytes())?;
    write_atomic(&out.join(MARKDOWN), markdown(runs).as_bytes())?;
    let doc = Merged {
        format: FORMAT,
        version: VERSION,
        runs: runs
            .iter()
            .map(|r| MergedRun {
                dir: r.dir.display().to_string(),
                manifest_crc32: &r.manifest_crc32,
                evolutions: r.rows.len(),
            })
            .collect(),
        rows: rows.iter().collect(),
    };
    write_atomic(
        &out.join(JSON),
        serde_json::to_string_pretty(&doc)
            .expect("serialises")
            .as_bytes(),
    )?;
    run_dir::write_manifest(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_with_commas_are_quoted() {
        let mut t = Table::uniform(["run"], Num::Plain);
        for run in ["runs/a", "a,b", "a\"b", "a\rb"] {
            t.push(vec![run.into()]);
        }
        assert_eq!(t.csv(), "run\nruns/a\n\"a,b\"\n\"a\"\"b\"\n\"a\rb\"\n");
    }
}
