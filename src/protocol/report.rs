//! Output files of `evolve` (all written atomically): `generations.csv`,
//! `best_per_generation.jsonl`, `champion.json` (+ `champion_e<K>.json`),
//! `results.json`, `results.md`, `fitness.png`.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use super::evolve::EvoResult;
use super::state::RunState;
use crate::ctrnn::Genome;
use crate::error::{Error, Result};
use crate::figures::{line_plot, Series};
use crate::io::write_atomic;
use crate::provenance::Provenance;

pub const GEN_CSV_HEADER: &str =
    "evolution,generation,best_cost,mean_cost,worst_cost,best_d_T,best_c_mean,best_p_passed,best_p_within_6m,best_mi_norm";

pub fn write_generations_csv(dir: &Path, state: &RunState) -> Result<()> {
    write_atomic(
        &dir.join(GENERATIONS_CSV),
        generations_csv(state).as_bytes(),
    )
}

pub const GENERATIONS_CSV: &str = "generations.csv";
pub const BESTS_JSONL: &str = "best_per_generation.jsonl";
pub const MANIFEST: &str = "manifest.json";

/// The text of `generations.csv` for a checkpoint's state.
pub fn generations_csv(state: &RunState) -> String {
    let mut s = String::from(GEN_CSV_HEADER);
    s.push('\n');
    let n = state
        .evolutions
        .iter()
        .map(|e| e.rows.len())
        .max()
        .unwrap_or(0);
    for g in 0..n {
        for e in &state.evolutions {
            if let Some(r) = e.rows.get(g) {
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{},{},{},{},{}",
                    r.evolution,
                    r.generation,
                    r.best_cost,
                    r.mean_cost,
                    r.worst_cost,
                    r.best_d_t,
                    r.best_c_mean,
                    r.best_p_passed,
                    r.best_p_within_6m,
                    r.best_mi_norm
                );
            }
        }
    }
    s
}

/// The text of `best_per_generation.jsonl` for a checkpoint's state.
pub fn bests_jsonl(state: &RunState) -> String {
    let mut s = String::new();
    for e in &state.evolutions {
        for b in &e.bests {
            s.push_str(&serde_json::to_string(b).expect("serialises"));
            s.push('\n');
        }
    }
    s
}

pub fn write_bests_jsonl(dir: &Path, state: &RunState) -> Result<()> {
    write_atomic(&dir.join(BESTS_JSONL), bests_jsonl(state).as_bytes())
}

/// Checks every file `manifest.json` lists against its recorded size and
/// CRC-32. A file that differs is an error naming it, unless
/// `accept(name, bytes)` says its content is fine anyway (e.g. a file the
/// checkpoint regenerates). A folder without a manifest passes.
pub fn verify_manifest(dir: &Path, accept: &dyn Fn(&str, &[u8]) -> bool) -> Result<()> {
    let path = dir.join(MANIFEST);
    if !path.exists() {
        return Ok(());
    }
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    let doc: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Error::format(&path, format!("not a gpuevo manifest: {e}")))?;
    if doc.get("format").and_then(|f| f.as_str()) != Some("gpuevo-manifest") {
        return Err(Error::format(&path, "not a gpuevo manifest"));
    }
    let files = doc
        .get("files")
        .and_then(|f| f.as_object())
        .ok_or_else(|| Error::format(&path, "the manifest lists no files"))?;
    for (name, entry) in files {
        if name.contains('/') || name.contains('\\') || name.starts_with('.') {
            return Err(Error::format(&path, format!("bad file name {name:?}")));
        }
        let file = dir.join(name);
        let bytes = std::fs::read(&file).map_err(|e| Error::io(&file, e))?;
        let size = entry.get("bytes").and_then(|b| b.as_u64());
        let crc = entry.get("crc32").and_then(|c| c.as_str());
        let matches =
            size == Some(bytes.len() as u64) && crc == Some(crate::io::crc32_hex(&bytes).as_str());
        if !matches && !accept(name, &bytes) {
            return Err(Error::format(
                &file,
                format!(
                    "does not match {MANIFEST} (size or CRC-32 differ): it was edited or is corrupt"
                ),
            ));
        }
    }
    Ok(())
}

pub fn write_fitness_png(dir: &Path, state: &RunState) -> Result<()> {
    let palette = [
        [31, 119, 180],
        [214, 39, 40],
        [44, 160, 44],
        [148, 103, 189],
        [140, 86, 75],
        [23, 190, 207],
    ];
    // one line per evolution for its best; the population mean is one line
    // (averaged over the evolutions), so the legend names every line
    let k = state.evolutions.len();
    let n = state
        .evolutions
        .iter()
        .map(|e| e.rows.len())
        .min()
        .unwrap_or(0);
    let mean: Vec<(f64, f64)> = (0..n)
        .map(|g| {
            let m = state
                .evolutions
                .iter()
                .map(|e| e.rows[g].mean_cost)
                .sum::<f64>()
                / k as f64;
            (state.evolutions[0].rows[g].generation as f64, m)
        })
        .collect();
    let mut series = vec![Series {
        label: if k > 1 {
            format!("population mean (average of {k} evolutions)")
        } else {
            "population mean".into()
        },
        color: [170, 170, 170],
        points: mean,
    }];
    for (i, e) in state.evolutions.iter().enumerate() {
        series.push(Series {
            label: if k > 1 {
                format!("best of the generation (its runs), evolution {i}")
            } else {
                "best of the generation (its runs)".into()
            },
            color: palette[i % palette.len()],
            points: e
                .rows
                .iter()
                .map(|r| (r.generation as f64, r.best_cost))
                .collect(),
        });
    }
    line_plot(
        "Cost per generation (lower is better)",
        "generation",
        "cost C = d_T - 2 c_mean - 50 B1 - 50 B2 - 150 I/H",
        &series,
        &dir.join("fitness.png"),
    )
}

#[derive(Serialize)]
pub struct Results<'a> {
    pub format: &'static str,
    pub version: u32,
    pub preset: &'a str,
    pub seed: u64,
    pub generations: usize,
    pub pop: usize,
    pub runs: u32,
    /// The island model's migration schedule (absent: independent evolutions).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub migration: Option<super::migration::Migration>,
    pub backend: String,
    #[serde(flatten)]
    pub provenance: Provenance,
    /// Evolution whose champion has the lowest post-evaluation cost.
    pub best_evolution: u32,
    pub evolutions: &'a [EvoResult],
    pub timing_s: Timing,
    pub robot_steps: u64,
}

#[derive(Serialize, Clone, Copy, Default)]
pub struct Timing {
    pub scenarios: f64,
    pub evolution: f64,
    pub post_and_test: f64,
}

/// Writes the per-generation files from a checkpoint's state.
pub fn write_progress_files(dir: &Path, state: &RunState) -> Result<()> {
    write_generations_csv(dir, state)?;
    write_bests_jsonl(dir, state)?;
    write_manifest(dir)
}

pub fn best_evolution(res: &[EvoResult]) -> usize {
    let mut b = 0;
    for (i, r) in res.iter().enumerate() {
        if r.post_cost_mean < res[b].post_cost_mean {
            b = i;
        }
    }
    b
}

fn champion_doc(state: &RunState, r: &EvoResult) -> Result<serde_json::Value> {
    let g = Genome::new(r.genes.clone()).map_err(|m| Error::Input(format!("champion: {m}")))?;
    Ok(g.to_json(serde_json::json!({
        "preset": state.config.preset.name,
        "evolution": r.evolution,
        "seed": r.seed,
        "generation": r.champion_generation,
        "post_cost_mean": r.post_cost_mean,
        "post_runs": r.post_runs,
    })))
}

/// Writes champions, results.json and results.md.
pub fn write_results(
    dir: &Path,
    state: &RunState,
    res: &[EvoResult],
    backend: &str,
    provenance: Provenance,
    timing: Timing,
) -> Result<()> {
    let b = best_evolution(res);
    for r in res {
        let doc = serde_json::to_string_pretty(&champion_doc(state, r)?).expect("serialises");
        write_atomic(
            &dir.join(format!("champion_e{}.json", r.evolution)),
            doc.as_bytes(),
        )?;
    }
    let doc = serde_json::to_string_pretty(&champion_doc(state, &res[b])?).expect("serialises");
    write_atomic(&dir.join("champion.json"), doc.as_bytes())?;
    let c = &state.config;
    let out = Results {
        format: "gpuevo-results",
        version: 1,
        preset: &c.preset.name,
        seed: c.seed,
        generations: c.ga.generations,
        pop: c.ga.pop,
        runs: c.runs,
        migration: c.migration,
        backend: backend.to_string(),
        provenance,
        best_evolution: b as u32,
        evolutions: res,
        timing_s: timing,
        robot_steps: state.robot_steps,
    };
    write_atomic(
        &dir.join("results.json"),
        serde_json::to_string_pretty(&out)
            .expect("serialises")
            .as_bytes(),
    )?;
    write_atomic(
        &dir.join("results.md"),
        table_markdown(state, res).as_bytes(),
    )?;
    write_atomic(&dir.join(RESULTS_CSV), results_csv(res).as_bytes())
}

pub const RESULTS_CSV: &str = "results.csv";

/// The flat table beside `results.json`: one row per evolution and start
/// kind (test scenario), for pandas. Distances in m; cost and c_mean in
/// the paper's units (cost points, u8 concentration).
pub fn results_csv(res: &[EvoResult]) -> String {
    let mut s = String::from(
        "evolution,seed,start,champion_generation,post_cost_mean,post_runs,runs,cost_mean,cost_std,\
         d_T_mean_m,d_T_std_m,c_mean_mean,p_passed,p_within_6m,mi_norm_mean,mi_norm_std\n",
    );
    for r in res {
        for (start, t) in [("random", &r.test_random), ("plume", &r.test_plume)] {
            let _ = writeln!(
                s,
                "{},{},{start},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                r.evolution,
                r.seed,
                r.champion_generation,
                r.post_cost_mean,
                r.post_runs,
                t.runs,
                t.cost_mean,
                t.cost_std,
                t.d_t_mean,
                t.d_t_std,
                t.c_mean_mean,
                t.p_passed,
                t.p_within_6m,
                t.mi_norm_mean,
                t.mi_norm_std
            );
        }
    }
    s
}

/// The paper's Table 1 columns, one row per evolution.
pub fn table_markdown(state: &RunState, res: &[EvoResult]) -> String {
    let c = &state.config;
    let n = c.test_runs;
    let mut s = format!(
        "# gpuevo evolve: {} turbulence, seed {}, {} generations, pop {}, R = {}\n\n\
         Test scenario (seed {}), R = {n} from random starts; the last two columns start inside the plume.\n\n\
         | evolution | champion gen | C mean | d_T | P(d_T <= 6 m) | I/H | d_T (plume start) | P (plume start) |\n\
         |---|---|---|---|---|---|---|---|\n",
        c.preset.name, c.seed, c.ga.generations, c.ga.pop, c.runs, c.preset.test_seed
    );
    for r in res {
        let (t, p) = (&r.test_random, &r.test_plume);
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} | {:.2} (+-{:.2}) | {:.3} | {:.3} (+-{:.3}) | {:.2} (+-{:.2}) | {:.3} |",
            r.evolution,
            r.champion_generation,
            t.cost_mean,
            t.d_t_mean,
            t.d_t_std,
            t.p_within_6m,
            t.mi_norm_mean,
            t.mi_norm_std,
            p.d_t_mean,
            p.d_t_std,
            p.p_within_6m
        );
    }
    let paper = if c.preset.name == "high" {
        "| paper (high, robot 1) | | -137 | 7.85 (+-17.3) | 0.843 | 0.439 | 4.3 (+-12.7) | 0.933 |"
    } else {
        "| paper (low, robot 2) | | -289 | 2.60 (+-8.68) | 0.974 | 0.731 | 1.5 (+-2.6) | 0.998 |"
    };
    let _ = writeln!(s, "{paper}");
    s
}

/// A plain-text version of the table for the terminal.
pub fn table_text(res: &[EvoResult]) -> String {
    let mut s = String::from("evo  gen   C mean        d_T (+-std)   P(d<=6)   I/H (+-std)      plume: d_T     P(d<=6)\n");
    for r in res {
        let (t, p) = (&r.test_random, &r.test_plume);
        let _ = writeln!(
            s,
            "{:>3} {:>4} {:>8.1} {:>7.2} (+-{:>5.2}) {:>8.3} {:>6.3} (+-{:.3}) {:>7.2} (+-{:>5.2}) {:>7.3}",
            r.evolution, r.champion_generation, t.cost_mean, t.d_t_mean, t.d_t_std, t.p_within_6m, t.mi_norm_mean, t.mi_norm_std, p.d_t_mean, p.d_t_std, p.p_within_6m
        );
    }
    s
}

/// Writes `DIR/manifest.json`: format, version and the size and CRC-32 of
/// every other file in DIR, so any output can be checked after the fact.
pub fn write_manifest(dir: &Path) -> Result<()> {
    let mut files = serde_json::Map::new();
    let mut names: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| crate::error::Error::io(dir, e))?
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_file())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n != "manifest.json" && !n.starts_with('.'))
        .collect();
    names.sort();
    for n in names {
        let p = dir.join(&n);
        let bytes = std::fs::read(&p).map_err(|e| crate::error::Error::io(&p, e))?;
        files.insert(
            n,
            serde_json::json!({"bytes": bytes.len(), "crc32": crate::io::crc32_hex(&bytes)}),
        );
    }
    let doc = serde_json::json!({"format": "gpuevo-manifest", "version": 1, "files": files});
    write_atomic(
        &dir.join("manifest.json"),
        serde_json::to_string_pretty(&doc)
            .expect("serialises")
            .as_bytes(),
    )
}
